//! `critical_velocity`: the critical belt velocities (Hopf points of the sliding equilibrium
//! in vb) against the delay T₁, one colour per gain K_c1 — the paper's Fig. 3. Between a
//! destabilising crossing and the next stabilising one the equilibrium is unstable (region B,
//! shaded in the gain's colour); elsewhere it is stable (region A).

use super::{PlotError, Table, distinct, no_with, num};
use crate::kinds::Task;
use figures::{Band, Corner, Figure, Note, Panel, Series, XyChart};

/// Crossings of one (kc1, t1) job: (vb_crit, destabilising), by vb.
type Crossings = Vec<(f64, bool)>;

/// Unstable vb intervals from sorted crossings; `top` closes an open interval.
pub(crate) fn unstable_intervals(c: &Crossings, top: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    // unstable below the first crossing if it is a stabilising one
    let mut from = match c.first() {
        Some(&(_, false)) => Some(0.0),
        _ => None,
    };
    for &(v, destab) in c {
        match (destab, from) {
            (true, None) => from = Some(v),
            (false, Some(a)) => {
                out.push((a, v));
                from = None;
            }
            _ => {}
        }
    }
    if let Some(a) = from {
        out.push((a, top));
    }
    out
}

/// Cell edges around sorted centres.
pub(crate) fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => Vec::new(),
        1 => vec![c[0] - 0.01, c[0] + 0.01],
        n => {
            let mut e = vec![c[0]];
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(c[n - 1]);
            e
        }
    }
}

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    no_with(with)?;
    let (kc1, t1) = (t.f64("kc1")?, t.f64("t1")?);
    let vb = t.f64("vb_crit")?;
    let crossing = t.str("crossing")?;
    let ok = t.ok()?;
    let vb_max = match t.plan().map(|p| p.task) {
        Some(Task::CriticalVelocity(s)) => s.vb_max,
        _ => vb
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max),
    };
    let gains = distinct(&kc1);
    let mut series = Vec::new();
    let mut bands = Vec::new();
    let mut notes = Vec::new();
    for (g, &k) in gains.iter().enumerate() {
        let mut t1s: Vec<f64> = (0..kc1.len())
            .filter(|&i| kc1[i] == k)
            .map(|i| t1[i])
            .collect();
        t1s = distinct(&t1s);
        t1s.sort_by(f64::total_cmp);
        let per_t1: Vec<Crossings> = t1s
            .iter()
            .map(|&tt| {
                let mut c: Crossings = (0..kc1.len())
                    .filter(|&i| kc1[i] == k && t1[i] == tt && ok[i] && vb[i].is_finite())
                    .map(|i| (vb[i], crossing[i] == "destabilising"))
                    .collect();
                c.sort_by(|a, b| a.0.total_cmp(&b.0));
                c
            })
            .collect();
        let ranks = per_t1.iter().map(Vec::len).max().unwrap_or(0);
        for r in 0..ranks {
            // a rank's line breaks where the number of crossings changes (no false joins)
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for (j, (&tt, c)) in t1s.iter().zip(&per_t1).enumerate() {
                if j > 0 && per_t1[j - 1].len() != c.len() {
                    pts.push((f64::NAN, f64::NAN));
                }
                pts.push((tt, c.get(r).map_or(f64::NAN, |x| x.0)));
            }
            let s = Series::line(&format!("K_c1 = {}", num(k)), pts.clone(), g);
            series.push(if r == 0 { s } else { s.unlabelled() });
            if t1s.len() < 10 {
                // too few delays for a line to show: mark the points too
                series.push(Series::points("", pts, g).unlabelled());
            }
        }
        let e = edges(&t1s);
        for (j, c) in per_t1.iter().enumerate() {
            for (a, b) in unstable_intervals(c, vb_max) {
                bands.push(Band {
                    x0: e[j],
                    x1: e[j + 1],
                    y0: a,
                    y1: b,
                    color: g,
                    opacity: 0.10,
                });
            }
        }
        if g == 0 && !t1s.is_empty() {
            let j = t1s.len() / 3;
            if let Some(&(a, b)) = unstable_intervals(&per_t1[j], vb_max).first() {
                notes.push(Note {
                    x: t1s[j],
                    y: 0.5 * (a + b),
                    text: "B (unstable)".into(),
                });
                if b < vb_max {
                    notes.push(Note {
                        x: t1s[j],
                        y: b + 0.5 * (vb_max.min(2.0 * b) - b).max(0.0) + 0.02 * vb_max,
                        text: "A (stable)".into(),
                    });
                }
            }
        }
    }
    if series.is_empty()
        || bands.is_empty()
            && series
                .iter()
                .all(|s| s.points.iter().all(|p| !p.1.is_finite()))
    {
        return Err(t.no_data("no critical velocity found (every vb_crit is null)"));
    }
    Ok(Figure::single(Panel::Xy(XyChart {
        title: "Critical belt velocity; shaded: unstable equilibrium (B)".into(),
        x_label: "T₁ (delay)".into(),
        y_label: "critical v_b".into(),
        series,
        bands,
        notes,
        legend: Corner::UpperRight,
        ..XyChart::default()
    })))
}

#[cfg(test)]
mod tests {
    use super::unstable_intervals;

    #[test]
    fn unstable_between_destabilising_and_stabilising() {
        let c = vec![(0.01, true), (0.2, false)];
        assert_eq!(unstable_intervals(&c, 1.0), vec![(0.01, 0.2)]);
        assert_eq!(
            unstable_intervals(&vec![(0.3, false)], 1.0),
            vec![(0.0, 0.3)]
        );
        assert_eq!(
            unstable_intervals(&vec![(0.3, true)], 1.0),
            vec![(0.3, 1.0)]
        );
        assert!(unstable_intervals(&vec![], 1.0).is_empty());
    }
}
