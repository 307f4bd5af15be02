//! `criticality`: the nature of the Hopf bifurcation. With kc1 and t1 both varied, a map over
//! (kc1, t1) — two heat-map panels, the upper (the paper's (v_bo)_h) and the lower ((v_bo)_l)
//! Hopf point in vb; with one of them varied, `l1` of both points against it (a line chart with
//! the zero line, where the point turns from sub- to supercritical). The map's colour is
//! `sign(l1) · log10(1 + |l1|)` (positive: subcritical, hysteresis; negative: supercritical,
//! soft onset), so the traced zero contour is the curve `l1 = 0` where the bifurcation changes
//! nature (at t1 = 0.75 the upper point's kc1* = 7.40); blank cells have no such Hopf point in
//! the searched vb range (or a failed row). Where a grid point has several upper (lower)
//! points, the one with the largest (smallest) vb_crit is drawn: the stability limit at high
//! (low) belt speed; the line chart takes the same points.

use super::{PlotError, Table, no_with, num};
use figures::{Corner, Figure, Heatmap, Panel, Series, SeriesStyle, XyChart};

/// One ok row of a criticality dataset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MapRow {
    /// Gain.
    pub kc1: f64,
    /// Delay.
    pub t1: f64,
    /// Hopf point.
    pub vb_crit: f64,
    /// First Lyapunov coefficient.
    pub l1: f64,
    /// `true` for the upper Hopf point.
    pub upper: bool,
}

/// `sign(l1) log10(1 + |l1|)`: keeps the sign and the zero set, compresses the range.
pub(crate) fn signed_log(l1: f64) -> f64 {
    l1.signum() * l1.abs().ln_1p() / std::f64::consts::LN_10
}

/// Sorted distinct finite values.
fn axis(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// The two heat maps (upper, lower) from the rows; `Err(why)` when the rows do not span a
/// (kc1, t1) grid or no Hopf point has an `l1`.
pub(crate) fn panels(rows: &[MapRow], all: &[(f64, f64)]) -> Result<[Heatmap; 2], String> {
    let xs = axis(all.iter().map(|p| p.0));
    let ys = axis(all.iter().map(|p| p.1));
    if xs.len() < 2 || ys.len() < 2 {
        return Err(format!(
            "the map needs kc1 and t1 both varied (got {} kc1 and {} t1 values)",
            xs.len(),
            ys.len()
        ));
    }
    if rows.is_empty() {
        return Err("no Hopf point with an l1 (every row is null or failed)".into());
    }
    let (nx, ny) = (xs.len(), ys.len());
    let index = |v: &[f64], x: f64| v.binary_search_by(|a| a.total_cmp(&x)).ok();
    let mut best: [Vec<Option<(f64, f64)>>; 2] = [vec![None; nx * ny], vec![None; nx * ny]];
    for r in rows {
        let (Some(i), Some(j)) = (index(&xs, r.kc1), index(&ys, r.t1)) else {
            continue;
        };
        let b = if r.upper { 0 } else { 1 };
        let cell = &mut best[b][j * nx + i];
        let better = match cell {
            None => true,
            Some((vb, _)) => (r.upper && r.vb_crit > *vb) || (!r.upper && r.vb_crit < *vb),
        };
        if better && r.l1.is_finite() {
            *cell = Some((r.vb_crit, r.l1));
        }
    }
    let map = |b: usize, which: &str| Heatmap {
        title: format!("{which}: red subcritical, blue supercritical"),
        x_label: "K_c1 (gain)".into(),
        y_label: "T₁ (delay)".into(),
        xs: xs.clone(),
        ys: ys.clone(),
        values: best[b]
            .iter()
            .map(|c| c.map_or(f64::NAN, |(_, l1)| signed_log(l1)))
            .collect(),
        value_label: "sgn(l1) log10(1+|l1|)".into(),
        zero_contour: true,
        overlay: Vec::new(),
    };
    Ok([
        map(0, "upper Hopf point (v_bo)_h"),
        map(1, "lower Hopf point (v_bo)_l"),
    ])
}

/// `l1` of the upper and the lower Hopf point against the one varied parameter (kc1 or t1);
/// `Err(why)` unless exactly one of them varies or no Hopf point has an `l1`.
pub(crate) fn line(rows: &[MapRow], all: &[(f64, f64)]) -> Result<XyChart, String> {
    let xs = axis(all.iter().map(|p| p.0));
    let ys = axis(all.iter().map(|p| p.1));
    let (by_kc1, fixed) = match (xs.len(), ys.len()) {
        (n, 1) if n >= 2 => (true, ys[0]),
        (1, n) if n >= 2 => (false, xs[0]),
        (a, b) => {
            return Err(format!(
                "a line of l1 needs one of kc1, t1 varied (got {a} kc1 and {b} t1 values)"
            ));
        }
    };
    if rows.is_empty() {
        return Err("no Hopf point with an l1 (every row is null or failed)".into());
    }
    // the outermost point of each side at each value, as in the map
    let mut best: [Vec<(f64, f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for r in rows.iter().filter(|r| r.l1.is_finite()) {
        let x = if by_kc1 { r.kc1 } else { r.t1 };
        let b = &mut best[usize::from(!r.upper)];
        match b.iter_mut().find(|c| c.0 == x) {
            Some(c) => {
                if (r.upper && r.vb_crit > c.1) || (!r.upper && r.vb_crit < c.1) {
                    *c = (x, r.vb_crit, r.l1);
                }
            }
            None => b.push((x, r.vb_crit, r.l1)),
        }
    }
    let mut series = Vec::new();
    let (x0, x1) = (
        if by_kc1 { xs[0] } else { ys[0] },
        if by_kc1 {
            xs[xs.len() - 1]
        } else {
            ys[ys.len() - 1]
        },
    );
    series.push(
        Series::line("", vec![(x0, 0.0), (x1, 0.0)], 6)
            .with_style(SeriesStyle::Faint)
            .unlabelled(),
    );
    for (b, label) in [(0, "upper (v_bo)_h"), (1, "lower (v_bo)_l")] {
        let mut pts: Vec<(f64, f64)> = best[b].iter().map(|c| (c.0, c.2)).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if !pts.is_empty() {
            series.push(Series::line(label, pts.clone(), b));
            series.push(Series::points("", pts, b).unlabelled());
        }
    }
    Ok(XyChart {
        title: if by_kc1 {
            format!(
                "l1 at the Hopf points, T₁ = {}: > 0 subcritical, < 0 supercritical",
                num(fixed)
            )
        } else {
            format!(
                "l1 at the Hopf points, K_c1 = {}: > 0 subcritical, < 0 supercritical",
                num(fixed)
            )
        },
        x_label: if by_kc1 {
            "K_c1 (gain)".into()
        } else {
            "T₁ (delay)".into()
        },
        y_label: "l1 (first Lyapunov coefficient)".into(),
        series,
        legend: Corner::UpperRight,
        ..XyChart::default()
    })
}

/// The figure: the upper and the lower Hopf point side by side.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    no_with(with)?;
    let (kc1, t1) = (t.f64("kc1")?, t.f64("t1")?);
    let (vb, l1) = (t.f64("vb_crit")?, t.f64("l1")?);
    let hopf = t.str("hopf")?;
    let ok = t.ok()?;
    let all: Vec<(f64, f64)> = kc1.iter().copied().zip(t1.iter().copied()).collect();
    let rows: Vec<MapRow> = (0..kc1.len())
        .filter(|&i| ok[i] && vb[i].is_finite() && l1[i].is_finite())
        .filter(|&i| hopf[i] == "upper" || hopf[i] == "lower")
        .map(|i| MapRow {
            kc1: kc1[i],
            t1: t1[i],
            vb_crit: vb[i],
            l1: l1[i],
            upper: hopf[i] == "upper",
        })
        .collect();
    let unfit = |why| PlotError::Unfit {
        dir: t.dir.clone(),
        why,
    };
    let (nk, nt) = (
        axis(all.iter().map(|p| p.0)).len(),
        axis(all.iter().map(|p| p.1)).len(),
    );
    if nk >= 2 && nt >= 2 {
        let [up, low] = panels(&rows, &all).map_err(unfit)?;
        Ok(Figure::row(vec![Panel::Heatmap(up), Panel::Heatmap(low)]))
    } else {
        Ok(Figure::single(Panel::Xy(line(&rows, &all).map_err(unfit)?)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(kc1: f64, t1: f64, vb_crit: f64, l1: f64, upper: bool) -> MapRow {
        MapRow {
            kc1,
            t1,
            vb_crit,
            l1,
            upper,
        }
    }

    #[test]
    fn signed_log_keeps_sign_and_zero_and_is_monotone() {
        assert_eq!(signed_log(0.0), 0.0);
        assert!((signed_log(9.0) - 1.0).abs() < 1e-15);
        assert!((signed_log(-9.0) + 1.0).abs() < 1e-15);
        let xs = [-100.0, -3.0, -1e-3, 0.0, 1e-3, 3.0, 100.0];
        assert!(xs.windows(2).all(|w| signed_log(w[0]) < signed_log(w[1])));
    }

    #[test]
    fn cells_take_the_outermost_point_of_each_branch() {
        let all = [(0.0, 1.0), (1.0, 1.0), (0.0, 2.0), (1.0, 2.0)];
        let rows = [
            row(0.0, 1.0, 0.2, 15.0, true),
            row(0.0, 1.0, 0.4, -3.0, true), // the larger vb wins on the upper branch
            row(1.0, 2.0, 0.05, 2.0, false),
            row(1.0, 2.0, 0.01, -1.0, false), // the smaller vb wins on the lower branch
        ];
        let [up, low] = panels(&rows, &all).unwrap();
        assert_eq!(up.values.len(), 4);
        assert_eq!(up.values[0], signed_log(-3.0));
        assert!(up.values[1..].iter().all(|v| v.is_nan()));
        assert_eq!(low.values[3], signed_log(-1.0));
        assert!(low.values[..3].iter().all(|v| v.is_nan()));
    }

    #[test]
    fn a_one_axis_sweep_is_a_line_of_l1_against_the_varied_parameter() {
        let all = [(0.0, 0.75), (7.0, 0.75), (8.0, 0.75)];
        let rows = [
            row(0.0, 0.75, 0.21, 15.1, true),
            row(7.0, 0.75, 0.15, 4.0, true),
            row(7.0, 0.75, 0.10, -1.0, true), // a second upper point: the larger vb wins
            row(8.0, 0.75, 0.14, -6.7, true),
            row(8.0, 0.75, 0.01, -2.0, false),
        ];
        let c = line(&rows, &all).unwrap();
        assert_eq!(c.x_label, "K_c1 (gain)");
        assert!(c.title.contains("T₁ = 0.75"), "{}", c.title);
        let find = |l: &str| {
            c.series
                .iter()
                .find(|s| s.label.as_deref() == Some(l))
                .unwrap()
        };
        assert_eq!(
            find("upper (v_bo)_h").points,
            vec![(0.0, 15.1), (7.0, 4.0), (8.0, -6.7)]
        );
        assert_eq!(find("lower (v_bo)_l").points, vec![(8.0, -2.0)]);
        // along t1 at one gain
        let along_t1 = [(9.0, 0.5), (9.0, 0.75)];
        let c = line(&[row(9.0, 0.5, 0.2, 3.0, true)], &along_t1).unwrap();
        assert_eq!(c.x_label, "T₁ (delay)");
        // neither or both varied: not a line
        assert!(line(&rows, &[(0.0, 0.75)]).is_err());
        assert!(line(&rows, &[(0.0, 0.5), (1.0, 0.75)]).is_err());
        assert!(line(&[], &all).is_err());
    }

    #[test]
    fn a_map_needs_two_varied_axes_and_some_l1() {
        let line = [(0.0, 1.0), (1.0, 1.0)];
        assert!(panels(&[row(0.0, 1.0, 0.2, 1.0, true)], &line).is_err());
        let grid = [(0.0, 1.0), (1.0, 1.0), (0.0, 2.0), (1.0, 2.0)];
        assert!(panels(&[], &grid).is_err());
    }
}
