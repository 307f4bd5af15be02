//! `fold_curve`: the safe-operation chart in (`curve_param`, `param`) — e.g. (K_c1, v_b) at a
//! fixed T₁, one panel per job. Drawn: the Hopf curve of the sliding equilibrium from
//! `hopf_points/` (solid where l1 < 0, supercritical; dashed where l1 > 0, subcritical), the
//! fold-of-cycles curves of the main table (blue where the cycle at the fold is pure slip,
//! pink where it sticks) and the generalized Hopf points of `generalized_hopf/` (squares).
//! Shaded, column by column of the Hopf samples: **equilibrium unstable** (between a lower and
//! the next upper Hopf point: the system always vibrates) and **bistable** (from a subcritical
//! Hopf point to the nearest fold-of-cycles crossing on the side where the equilibrium is
//! stable: sliding and a cycle coexist, a disturbance can start the vibration). Unshaded:
//! sliding is the only attractor found.

use super::{PlotError, Table, distinct, num};
use crate::kinds::Task;
use figures::{Band, Figure, Panel, Series, SeriesStyle, XyChart};

const HOPF: usize = 6;
const FOLD_SLIP: usize = 0;
const FOLD_STICK: usize = 3;
const GH: usize = 2;
const UNSTABLE: usize = 1;
const BISTABLE: usize = 4;

struct HopfRows {
    job: Vec<f64>,
    p1: Vec<f64>,
    p2: Vec<f64>,
    upper: Vec<bool>,
    sub: Vec<Option<bool>>,
}

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    super::no_with(with)?;
    let (p1n, p2n, range) = match t.plan().map(|p| p.task) {
        Some(Task::FoldCurve(s)) => (
            s.param.name(),
            s.curve_param.name(),
            Some(s.options.branch.range),
        ),
        _ => ("vb", "kc1", None),
    };
    let job = t.f64("job_id")?;
    let ok = t.ok()?;
    let (p1, p2) = (t.f64(p1n)?, t.f64(p2n)?);
    let curve = t.f64("curve")?;
    let point = t.f64("point")?;
    let stick = t.bool("stick")?;
    let t1 = t.f64("t1")?;
    let hopf = match Table::open_table(&t.dir, Some("hopf_points")) {
        Ok(h) => {
            let crit = h.str("criticality")?;
            HopfRows {
                job: h.f64("job_id")?,
                p1: h.f64(p1n)?,
                p2: h.f64(p2n)?,
                upper: h.str("hopf")?.iter().map(|s| s == "upper").collect(),
                sub: crit
                    .iter()
                    .map(|c| match c.as_str() {
                        "subcritical" => Some(true),
                        "supercritical" => Some(false),
                        _ => None,
                    })
                    .collect(),
            }
        }
        Err(PlotError::NoData { .. }) => HopfRows {
            job: vec![],
            p1: vec![],
            p2: vec![],
            upper: vec![],
            sub: vec![],
        },
        Err(e) => return Err(e),
    };
    let gh = match Table::open_table(&t.dir, Some("generalized_hopf")) {
        Ok(g) => Some((g.f64("job_id")?, g.f64(p1n)?, g.f64(p2n)?, g.f64("l2")?)),
        Err(PlotError::NoData { .. }) => None,
        Err(e) => return Err(e),
    };
    let mut jobs = distinct(&job);
    for j in distinct(&hopf.job) {
        if !jobs.contains(&j) {
            jobs.push(j);
        }
    }
    let mut panels = Vec::new();
    for &j in &jobs {
        let rows: Vec<usize> = (0..job.len()).filter(|&i| job[i] == j && ok[i]).collect();
        let hrows: Vec<usize> = (0..hopf.job.len()).filter(|&i| hopf.job[i] == j).collect();
        if rows.is_empty() && hrows.is_empty() {
            continue;
        }
        let mut series = Vec::new();
        let mut bands = Vec::new();
        // fold curves, as polylines in point order, coloured by stick
        let mut folds: Vec<Vec<(f64, f64)>> = Vec::new();
        for &c in &distinct(&rows.iter().map(|&i| curve[i]).collect::<Vec<_>>()) {
            let mut r: Vec<usize> = rows.iter().copied().filter(|&i| curve[i] == c).collect();
            r.sort_by(|&a, &b| point[a].total_cmp(&point[b]));
            folds.push(r.iter().map(|&i| (p2[i], p1[i])).collect());
            let mut start = 0;
            for k in 1..=r.len() {
                if k == r.len() || stick[r[k]] != stick[r[start]] {
                    let end = (k + 1).min(r.len());
                    let line: Vec<(f64, f64)> =
                        r[start..end].iter().map(|&i| (p2[i], p1[i])).collect();
                    let color = if stick[r[start]] == Some(true) {
                        FOLD_STICK
                    } else {
                        FOLD_SLIP
                    };
                    series.push(Series::line("", line, color).unlabelled());
                    start = k;
                }
            }
        }
        // the Hopf curve: per sample of curve_param, the points sorted in param; the k-th
        // upper (lower) point of consecutive samples joined
        let samples = {
            let mut v = distinct(&hrows.iter().map(|&i| hopf.p2[i]).collect::<Vec<_>>());
            v.sort_by(f64::total_cmp);
            v
        };
        let at_sample = |s: f64| -> Vec<usize> {
            let mut r: Vec<usize> = hrows.iter().copied().filter(|&i| hopf.p2[i] == s).collect();
            r.sort_by(|&a, &b| hopf.p1[a].total_cmp(&hopf.p1[b]));
            r
        };
        for upper in [true, false] {
            let rank = |s: f64, k: usize| {
                at_sample(s)
                    .into_iter()
                    .filter(|&i| hopf.upper[i] == upper)
                    .nth(k)
            };
            for k in 0..4 {
                // consecutive samples joined; runs of one style drawn as one polyline
                let mut run: Vec<(f64, f64)> = Vec::new();
                let mut run_sub = false;
                let mut prev: Option<usize> = None;
                let mut flush = |run: &mut Vec<(f64, f64)>, sub: bool| {
                    if run.len() >= 2 {
                        let style = if sub {
                            SeriesStyle::Dashed
                        } else {
                            SeriesStyle::Line
                        };
                        series.push(
                            Series::line("", std::mem::take(run), HOPF)
                                .with_style(style)
                                .unlabelled(),
                        );
                    }
                    run.clear();
                };
                for &s in &samples {
                    let cur = rank(s, k);
                    match (prev, cur) {
                        (Some(a), Some(b)) => {
                            let sub = hopf.sub[a] == Some(true) && hopf.sub[b] == Some(true);
                            if run.len() >= 2 && sub != run_sub {
                                let last = *run.last().unwrap_or(&(hopf.p2[a], hopf.p1[a]));
                                flush(&mut run, run_sub);
                                run.push(last);
                            }
                            if run.is_empty() {
                                run.push((hopf.p2[a], hopf.p1[a]));
                            }
                            run.push((hopf.p2[b], hopf.p1[b]));
                            run_sub = sub;
                        }
                        _ => flush(&mut run, run_sub),
                    }
                    prev = cur;
                }
                flush(&mut run, run_sub);
            }
        }
        // regions, one column per sample interval
        for w in samples.windows(2) {
            let (x0, x1) = (w[0], w[1]);
            let xm = 0.5 * (x0 + x1);
            let pts = at_sample(x0);
            let cross: Vec<f64> = folds
                .iter()
                .flat_map(|f| {
                    f.windows(2).filter_map(move |s| {
                        let ((a0, b0), (a1, b1)) = (s[0], s[1]);
                        ((a0 - xm) * (a1 - xm) <= 0.0 && a0 != a1)
                            .then(|| b0 + (b1 - b0) * (xm - a0) / (a1 - a0))
                    })
                })
                .collect();
            if let (Some(&first), Some((lo, _))) = (pts.first(), range)
                && hopf.upper[first]
            {
                // no lower Hopf point in range below it: unstable from the range's bottom
                bands.push(Band {
                    x0,
                    x1,
                    y0: lo,
                    y1: hopf.p1[first],
                    color: UNSTABLE,
                    opacity: 0.28,
                });
            }
            for (k, &i) in pts.iter().enumerate() {
                let h = hopf.p1[i];
                if !hopf.upper[i] {
                    // unstable from this lower point to the next upper one
                    if let Some(&u) = pts[k + 1..].iter().find(|&&u| hopf.upper[u]) {
                        bands.push(Band {
                            x0,
                            x1,
                            y0: h,
                            y1: hopf.p1[u],
                            color: UNSTABLE,
                            opacity: 0.28,
                        });
                    }
                }
                if hopf.sub[i] == Some(true) {
                    // the unstable cycle lies on the stable side: up from an upper point, down
                    // from a lower one, bounded by the next Hopf point
                    let limit = if hopf.upper[i] {
                        pts.get(k + 1).map_or(f64::INFINITY, |&n| hopf.p1[n])
                    } else if k > 0 {
                        hopf.p1[pts[k - 1]]
                    } else {
                        f64::NEG_INFINITY
                    };
                    let (lo, hi) = if hopf.upper[i] {
                        (h, limit)
                    } else {
                        (limit, h)
                    };
                    let fold = cross
                        .iter()
                        .copied()
                        .filter(|&c| c > lo && c < hi)
                        .min_by(|a, b| (a - h).abs().total_cmp(&(b - h).abs()));
                    if let Some(f) = fold {
                        bands.push(Band {
                            x0,
                            x1,
                            y0: h.min(f),
                            y1: h.max(f),
                            color: BISTABLE,
                            opacity: 0.35,
                        });
                    }
                }
            }
        }
        if let Some((gj, g1, g2, l2)) = &gh {
            let pts: Vec<(f64, f64)> = (0..gj.len())
                .filter(|&i| gj[i] == j && g1[i].is_finite() && g2[i].is_finite())
                .map(|i| (g2[i], g1[i]))
                .collect();
            let sign = (0..gj.len())
                .find(|&i| gj[i] == j && l2[i].is_finite())
                .map(|i| {
                    if l2[i] < 0.0 {
                        " (l2 < 0)"
                    } else {
                        " (l2 > 0)"
                    }
                })
                .unwrap_or("");
            if !pts.is_empty() {
                series.push(
                    Series::points(&format!("generalized Hopf{sign}"), pts, GH)
                        .with_style(SeriesStyle::Squares),
                );
            }
        }
        // legend entries
        series.push(Series::line("Hopf, supercritical", vec![], HOPF));
        series
            .push(Series::line("Hopf, subcritical", vec![], HOPF).with_style(SeriesStyle::Dashed));
        series.push(Series::line(
            "fold of cycles (pure slip)",
            vec![],
            FOLD_SLIP,
        ));
        series.push(Series::line(
            "fold of cycles (stick–slip)",
            vec![],
            FOLD_STICK,
        ));
        series.push(Series::points("bistable", vec![], BISTABLE));
        series.push(Series::points("equilibrium unstable", vec![], UNSTABLE));
        // every job has at least one main row (a failure row when no curve was found)
        let tt = (0..job.len())
            .find(|&i| job[i] == j)
            .map_or(f64::NAN, |i| t1[i]);
        panels.push(Panel::Xy(XyChart {
            title: format!("safe operation, T₁ = {}", num(tt)),
            x_label: super::eigen::symbol(p2n)
                .split(' ')
                .next()
                .unwrap_or(p2n)
                .to_string(),
            y_label: super::eigen::symbol(p1n)
                .split(' ')
                .next()
                .unwrap_or(p1n)
                .to_string(),
            series,
            bands,
            ..XyChart::default()
        }));
    }
    if panels.is_empty() {
        return Err(t.no_data("no ok fold_curve rows and no Hopf points"));
    }
    super::shared_legend(&mut panels);
    Ok(super::panel_grid(panels))
}
