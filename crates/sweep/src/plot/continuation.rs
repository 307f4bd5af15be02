//! `continuation`: oscillation amplitude against the continued parameter (v_b), the up branch
//! and the down branch, one panel per job (gain K_c1) — the paper's Figs. 4–5. Filled markers
//! are stick-slip runs (`stick`), hollow ones pure slip; crosses mark the Hopf points, from a
//! `critical_velocity` dataset given with `--with`, else where `decayed` flips along a branch.
//! An up/down difference is hysteresis (coexisting attractors: a subcritical Hopf point).

use super::{PlotError, Table, distinct, num, with_kind};
use crate::kinds::Task;
use figures::{Figure, Series, SeriesStyle};

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    let cv = with_kind(with, "critical_velocity")?;
    let param = match t.plan().map(|p| p.task) {
        Some(Task::Continuation(c)) => c.param.name(),
        _ => "vb",
    };
    let pname = super::eigen::symbol(param)
        .split(' ')
        .next()
        .unwrap_or(param)
        .to_string();
    let job = t.f64("job_id")?;
    let (kc1, t1) = (t.f64("kc1")?, t.f64("t1")?);
    let p = t.f64(param)?;
    let amp = t.f64("amplitude")?;
    let dir = t.str("direction")?;
    let stick = t.bool("stick")?;
    let decayed = t.bool("decayed")?;
    let ok = t.ok()?;
    let hopf_cv = match cv {
        Some(c) => Some((c.f64("kc1")?, c.f64("t1")?, c.f64("vb_crit")?, c.ok()?)),
        None => None,
    };
    let jobs = distinct(&job);
    let mut panels = Vec::new();
    for &j in &jobs {
        let rows: Vec<usize> = (0..job.len()).filter(|&i| job[i] == j).collect();
        let (k, tt) = (kc1[rows[0]], t1[rows[0]]);
        let mut series = Vec::new();
        for (c, d) in ["up", "down"].iter().enumerate() {
            let mut r: Vec<usize> = rows.iter().copied().filter(|&i| dir[i] == *d).collect();
            r.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
            let line: Vec<(f64, f64)> = r
                .iter()
                .map(|&i| (p[i], if ok[i] { amp[i] } else { f64::NAN }))
                .collect();
            let style = if c == 0 {
                SeriesStyle::Line
            } else {
                SeriesStyle::Dashed
            };
            series.push(Series::line(d, line, c).with_style(style));
            let pick = |want: bool| -> Vec<(f64, f64)> {
                r.iter()
                    .filter(|&&i| ok[i] && (stick[i] == Some(true)) == want)
                    .map(|&i| (p[i], amp[i]))
                    .collect()
            };
            series.push(Series::points("", pick(true), c).unlabelled());
            series.push(
                Series::points("", pick(false), c)
                    .with_style(SeriesStyle::HollowPoints)
                    .unlabelled(),
            );
        }
        series.push(Series::points("stick-slip", vec![], 6));
        series.push(Series::points("pure slip", vec![], 6).with_style(SeriesStyle::HollowPoints));
        // Hopf points
        let (hopf, how): (Vec<(f64, f64)>, &str) = match &hopf_cv {
            Some((ck, ct, cvb, cok)) => {
                // the delay of the critical_velocity grid nearest to this T1
                let same_k = |i: usize| (ck[i] - k).abs() <= 1e-12 * k.abs().max(1.0);
                let near = (0..ck.len())
                    .filter(|&i| same_k(i) && ct[i].is_finite())
                    .map(|i| ct[i])
                    .min_by(|a, b| (a - tt).abs().total_cmp(&(b - tt).abs()));
                let pts: Vec<(f64, f64)> = match near {
                    Some(t_near) if (t_near - tt).abs() <= 0.02 * tt.abs().max(1.0) => (0..ck
                        .len())
                        .filter(|&i| same_k(i) && ct[i] == t_near && cok[i] && cvb[i].is_finite())
                        .map(|i| (cvb[i], 0.0))
                        .collect(),
                    _ => Vec::new(),
                };
                (pts, "Hopf point (linear)")
            }
            None => {
                let mut r: Vec<usize> = rows
                    .iter()
                    .copied()
                    .filter(|&i| dir[i] == "up" && ok[i] && decayed[i].is_some())
                    .collect();
                r.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
                (
                    r.windows(2)
                        .filter(|w| decayed[w[0]] != decayed[w[1]])
                        .map(|w| (0.5 * (p[w[0]] + p[w[1]]), 0.0))
                        .collect(),
                    "decay flips (≈ Hopf)",
                )
            }
        };
        if !hopf.is_empty() {
            series.push(Series::points(how, hopf, 3).with_style(SeriesStyle::Crosses));
        }
        if series
            .iter()
            .all(|s| s.points.iter().all(|q| !q.1.is_finite()))
        {
            continue;
        }
        panels.push(super::amplitude_panel(
            series,
            format!("K_c1 = {}, T₁ = {}", num(k), num(tt)),
            &pname,
        ));
    }
    if panels.is_empty() {
        return Err(t.no_data("no ok continuation rows"));
    }
    Ok(super::panel_grid(panels))
}
