//! `periodic_orbit`: limit-cycle amplitude against the continued parameter, one panel per job
//! (gain K_c1, delay T₁) — the paper's Figs. 4–5 as drawn. Stable orbits solid, unstable
//! dashed; pure-slip stretches blue, stick–slip ones orange; folds (triangles), period
//! doublings (squares), tori (hollow circles) from `bifurcations/`, Hopf points (crosses) at
//! zero amplitude. `--with CONTINUATION_DIR` overlays the up and down amplitudes that
//! simulations settle on (a `continuation` dataset in the same parameter); a delay that differs
//! from the panel's is named in the legend.

use super::{PlotError, Table, distinct, num, with_kind};
use crate::kinds::Task;
use figures::{Figure, Series, SeriesStyle};

/// Rows of one continuation dataset, by column.
struct Simulated {
    kc1: Vec<f64>,
    t1: Vec<f64>,
    p: Vec<f64>,
    amp: Vec<f64>,
    dir: Vec<String>,
    ok: Vec<bool>,
}

/// Special points of `bifurcations/`, by column.
struct Specials {
    job: Vec<f64>,
    branch: Vec<f64>,
    p: Vec<f64>,
    amp: Vec<f64>,
    kind: Vec<String>,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    let param = match t.plan().map(|p| p.task) {
        Some(Task::PeriodicOrbit(s)) => s.param.name(),
        _ => "vb",
    };
    let sim = match with_kind(with, "continuation")? {
        Some(w) => {
            let wp = match w.plan().map(|p| p.task) {
                Some(Task::Continuation(c)) => c.param.name(),
                _ => "vb",
            };
            if wp != param {
                return Err(PlotError::With {
                    dir: w.dir.clone(),
                    why: format!(
                        "continues `{wp}`; this periodic_orbit dataset continues `{param}`"
                    ),
                });
            }
            Some(Simulated {
                kc1: w.f64("kc1")?,
                t1: w.f64("t1")?,
                p: w.f64(param)?,
                amp: w.f64("amplitude")?,
                dir: w.str("direction")?,
                ok: w.ok()?,
            })
        }
        None => None,
    };
    let specials = match Table::open_table(&t.dir, Some("bifurcations")) {
        Ok(b) => Some(Specials {
            job: b.f64("job_id")?,
            branch: b.f64("branch")?,
            p: b.f64(param)?,
            amp: b.f64("amplitude")?,
            kind: b.str("special")?,
        }),
        Err(PlotError::NoData { .. }) => None,
        Err(e) => return Err(e),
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
    let branch = t.f64("branch")?;
    let point = t.f64("point")?;
    let hopf_start = t.f64("hopf_start")?;
    let stable = t.bool("stable")?;
    let stick = t.bool("stick")?;
    let special = t.str("special")?;
    let ok = t.ok()?;
    let mut panels = Vec::new();
    for &j in &distinct(&job) {
        let rows: Vec<usize> = (0..job.len()).filter(|&i| job[i] == j && ok[i]).collect();
        let Some(&first) = rows.first() else { continue };
        let (k, tt) = (kc1[first], t1[first]);
        // the simulated amplitudes first, so that the branches are drawn over them
        let mut series = Vec::new();
        if let Some(s) = &sim {
            overlay(&mut series, s, k, tt);
        }
        let mut hopf = Vec::new();
        let mut any_stick = false;
        for &b in &distinct(&rows.iter().map(|&i| branch[i]).collect::<Vec<_>>()) {
            let mut r: Vec<usize> = rows.iter().copied().filter(|&i| branch[i] == b).collect();
            r.sort_by(|&a, &c| point[a].total_cmp(&point[c]));
            hopf.push((hopf_start[r[0]], 0.0));
            if let Some(&l) = r.last()
                && special[l] == "hopf"
            {
                hopf.push((p[l], 0.0));
            }
            // stretches of equal (stable, stick), each joined to the next point so that the
            // line is unbroken where either changes
            let key = |i: usize| (stable[i] == Some(true), stick[i] == Some(true));
            let mut line: Vec<(f64, f64)> = vec![(hopf_start[r[0]], 0.0)];
            let mut state = key(r[0]);
            for &i in &r {
                if key(i) != state {
                    line.push((p[i], amp[i]));
                    push_stretch(&mut series, std::mem::take(&mut line), state);
                    state = key(i);
                }
                line.push((p[i], amp[i]));
                any_stick |= state.1;
            }
            push_stretch(&mut series, line, state);
        }
        // legend entries (the branch stretches are unlabelled)
        series.push(Series::line("stable", vec![], SLIP));
        series.push(Series::line("unstable", vec![], SLIP).with_style(SeriesStyle::Dashed));
        if any_stick {
            series.push(Series::line("stick–slip (u_max ≥ v_b)", vec![], STICK));
        }
        series.push(Series::points("Hopf point", hopf, 6).with_style(SeriesStyle::Crosses));
        if let Some(sp) = &specials {
            for (kind, label, style, color) in [
                ("fold", "fold", SeriesStyle::Triangles, 3),
                (
                    "period_doubling",
                    "period doubling",
                    SeriesStyle::Squares,
                    2,
                ),
                ("torus", "torus", SeriesStyle::HollowPoints, 4),
            ] {
                let pts: Vec<(f64, f64)> = (0..sp.job.len())
                    .filter(|&i| sp.job[i] == j && sp.kind[i] == kind && sp.branch[i].is_finite())
                    .map(|i| (sp.p[i], sp.amp[i]))
                    .collect();
                if !pts.is_empty() {
                    series.push(Series::points(label, pts, color).with_style(style));
                }
            }
        }
        panels.push(super::amplitude_panel(
            series,
            format!("K_c1 = {}, T₁ = {}", num(k), num(tt)),
            &pname,
        ));
    }
    if panels.is_empty() {
        return Err(t.no_data("no ok periodic_orbit rows"));
    }
    super::shared_legend(&mut panels);
    Ok(super::panel_grid(panels))
}

/// Palette index of pure-slip and of stick–slip stretches.
const SLIP: usize = 0;
const STICK: usize = 1;

fn push_stretch(series: &mut Vec<Series>, line: Vec<(f64, f64)>, (stable, stick): (bool, bool)) {
    let style = if stable {
        SeriesStyle::Line
    } else {
        SeriesStyle::Dashed
    };
    let color = if stick { STICK } else { SLIP };
    series.push(Series::line("", line, color).with_style(style).unlabelled());
}

/// The simulated up/down amplitudes at this gain, from the continuation's delay nearest to
/// `tt` (named in the legend when it is not `tt`).
fn overlay(series: &mut Vec<Series>, s: &Simulated, k: f64, tt: f64) {
    let at_k: Vec<usize> = (0..s.kc1.len())
        .filter(|&i| same(s.kc1[i], k) && s.ok[i] && s.t1[i].is_finite())
        .collect();
    let Some(t_near) = at_k
        .iter()
        .map(|&i| s.t1[i])
        .min_by(|a, b| (a - tt).abs().total_cmp(&(b - tt).abs()))
    else {
        return;
    };
    let note = if same(t_near, tt) {
        String::new()
    } else {
        format!(" (simulated at T₁ = {})", num(t_near))
    };
    for (d, style, color) in [
        ("up", SeriesStyle::Points, 5),
        ("down", SeriesStyle::HollowPoints, 6),
    ] {
        let pts: Vec<(f64, f64)> = at_k
            .iter()
            .copied()
            .filter(|&i| s.t1[i] == t_near && s.dir[i] == d && s.amp[i].is_finite())
            .map(|i| (s.p[i], s.amp[i]))
            .collect();
        if !pts.is_empty() {
            series.push(
                Series::points(&format!("simulation, {d}{note}"), pts, color).with_style(style),
            );
        }
    }
}
