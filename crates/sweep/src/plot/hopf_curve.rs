//! `hopf_curve`: the Hopf curves (eq. 15, one per delay branch) in the (T₁, K_c1) plane of the
//! control parameters, one colour per job (belt velocity, normal load…) — the paper's Fig. 2.
//! Samples on the true stability boundary (`on_boundary`) are drawn solid, the rest of each
//! curve faint. With an `eigen` grid (`--with`), its stable cells are shaded.

use super::{PlotError, Table, distinct, num, with_kind};
use crate::kinds::Task;
use figures::{Band, Corner, Figure, Panel, Series, SeriesStyle, XyChart};

/// Job-level parameters that may label a curve family.
const LABELLED: [(&str, &str); 9] = [
    ("vb", "v_b"),
    ("n0", "N₀"),
    ("xi", "ξ"),
    ("sigma0", "σ₀"),
    ("sigma1", "σ₁"),
    ("sigma2", "σ₂"),
    ("mu_s", "μ_s"),
    ("mu_k", "μ_k"),
    ("vs", "v_s"),
];

/// One continuous piece of a Hopf curve: its (delay branch, piece) and samples
/// (t1, kc1, on_boundary), in row order.
type Curve = ((f64, f64), Vec<(f64, f64, bool)>);

struct Job {
    id: f64,
    params: Vec<f64>,
    /// ((branch, piece), points with on_boundary)
    curves: Vec<Curve>,
}

/// The figure.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    let eig = with_kind(with, "eigen")?;
    let (job, kc1, t1) = (t.f64("job_id")?, t.f64("kc1")?, t.f64("t1")?);
    let branch = t.f64("branch")?;
    let piece = t.f64("piece")?;
    let on = t.bool("on_boundary")?;
    let ok = t.ok()?;
    let pcols: Vec<Vec<f64>> = LABELLED
        .iter()
        .map(|(p, _)| t.f64(p))
        .collect::<Result<_, _>>()?;
    let mut jobs: Vec<Job> = Vec::new();
    for i in 0..job.len() {
        if jobs.last().is_none_or(|j| j.id != job[i]) {
            jobs.push(Job {
                id: job[i],
                params: pcols.iter().map(|c| c[i]).collect(),
                curves: Vec::new(),
            });
        }
        if !(ok[i] && branch[i].is_finite() && kc1[i].is_finite() && t1[i].is_finite()) {
            continue;
        }
        let j = jobs.last_mut().expect("pushed above");
        let key = (branch[i], piece[i]);
        if j.curves.last().is_none_or(|c| c.0 != key) {
            j.curves.push((key, Vec::new()));
        }
        if let Some(c) = j.curves.last_mut() {
            c.1.push((t1[i], kc1[i], on[i] == Some(true)));
        }
    }
    if jobs.iter().all(|j| j.curves.is_empty()) {
        return Err(t.no_data("no Hopf curve samples (all kind columns null)"));
    }
    // which job-level parameters vary: they label the families
    let varied: Vec<usize> = (0..LABELLED.len())
        .filter(|&k| distinct(&jobs.iter().map(|j| j.params[k]).collect::<Vec<_>>()).len() > 1)
        .collect();
    let label = |j: &Job| {
        let parts: Vec<String> = varied
            .iter()
            .map(|&k| format!("{} = {}", LABELLED[k].1, num(j.params[k])))
            .collect();
        if parts.is_empty() {
            format!("job {}", j.id)
        } else {
            parts.join(", ")
        }
    };
    // Fig. 2's two families: (a) vb varies at the common N0, (b) N0 varies at one vb
    let (vbk, n0k) = (0, 1);
    let groups: Vec<(String, Vec<usize>)> = if varied == [vbk, n0k] {
        let n0s: Vec<f64> = jobs.iter().map(|j| j.params[n0k]).collect();
        let common = mode(&n0s);
        let a: Vec<usize> = (0..jobs.len()).filter(|&i| n0s[i] == common).collect();
        let rest: Vec<f64> = (0..jobs.len())
            .filter(|i| !a.contains(i))
            .map(|i| jobs[i].params[vbk])
            .collect();
        let vb_b = mode(&rest);
        let b: Vec<usize> = (0..jobs.len())
            .filter(|&i| jobs[i].params[vbk] == vb_b)
            .collect();
        vec![
            (format!("(a) N₀ = {}", num(common)), a),
            (format!("(b) v_b = {}", num(vb_b)), b),
        ]
    } else {
        vec![(String::new(), (0..jobs.len()).collect())]
    };
    let (t1_max, kc1_max) = match t.plan().map(|p| p.task) {
        Some(Task::HopfCurve(s)) => (Some(s.t1_max), Some(s.kc1_max)),
        _ => (None, None),
    };
    let stable = match eig {
        Some(e) => Some(stable_cells(e)?),
        None => None,
    };
    let mut panels = Vec::new();
    for (g, (name, members)) in groups.iter().enumerate() {
        let mut series = Vec::new();
        for (c, &ji) in members.iter().enumerate() {
            let j = &jobs[ji];
            let mut first = true;
            for (_, pts) in &j.curves {
                let faint: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
                series.push(
                    Series::line("", faint, c)
                        .with_style(SeriesStyle::Faint)
                        .unlabelled(),
                );
                let solid: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|p| {
                        if p.2 {
                            (p.0, p.1)
                        } else {
                            (f64::NAN, f64::NAN)
                        }
                    })
                    .collect();
                let s = Series::line(&label(j), solid, c);
                series.push(if first { s } else { s.unlabelled() });
                first = false;
            }
        }
        let mut title = if name.is_empty() {
            "Hopf curves (solid: stability boundary)".to_string()
        } else {
            format!("{name}: Hopf curves (solid: stability boundary)")
        };
        let mut bands = Vec::new();
        if let (0, Some((bs, what))) = (g, &stable) {
            bands = bs.clone();
            title = format!("{title}; green: stable ({what})");
        }
        panels.push(Panel::Xy(XyChart {
            title,
            x_label: "T₁ (delay)".into(),
            y_label: "K_c1 (feedback gain)".into(),
            series,
            bands,
            x_range: t1_max.map(|m| (0.0, m)),
            y_range: kc1_max.map(|m| (0.0, m)),
            legend: Corner::UpperRight,
            ..XyChart::default()
        }));
    }
    Ok(if panels.len() == 1 {
        Figure::single(panels.remove(0))
    } else {
        Figure::row(panels)
    })
}

/// Most frequent value (first in ties).
fn mode(v: &[f64]) -> f64 {
    let d = distinct(v);
    let count = |x: f64| v.iter().filter(|&&y| y == x).count();
    d.iter()
        .copied()
        .fold((f64::NAN, 0), |(m, n), x| {
            let c = count(x);
            if c > n { (x, c) } else { (m, n) }
        })
        .0
}

/// Shaded stable cells of an eigen grid over (t1, kc1), with a description.
fn stable_cells(e: &Table) -> Result<(Vec<Band>, String), PlotError> {
    let (kc1, t1, vb) = (e.f64("kc1")?, e.f64("t1")?, e.f64("vb")?);
    let stable = e.bool("stable")?;
    let vb0 = distinct(&vb).first().copied().unwrap_or(f64::NAN);
    let mut ks = distinct(&kc1);
    let mut ts = distinct(&t1);
    ks.sort_by(f64::total_cmp);
    ts.sort_by(f64::total_cmp);
    if ks.len() < 2 || ts.len() < 2 {
        return Err(PlotError::With {
            dir: e.dir.clone(),
            why: "the eigen grid must vary both kc1 and t1".into(),
        });
    }
    let (ek, et) = (cell_edges(&ks), cell_edges(&ts));
    let mut bands = Vec::new();
    for i in 0..kc1.len() {
        if vb[i] != vb0 || stable[i] != Some(true) {
            continue;
        }
        let (Some(a), Some(b)) = (
            ts.iter().position(|&x| x == t1[i]),
            ks.iter().position(|&x| x == kc1[i]),
        ) else {
            continue;
        };
        bands.push(Band {
            x0: et[a],
            x1: et[a + 1],
            y0: ek[b],
            y1: ek[b + 1],
            color: 2,
            opacity: 0.25,
        });
    }
    let more = if distinct(&vb).len() > 1 {
        ", first of several vb"
    } else {
        ""
    };
    Ok((bands, format!("eigen grid, v_b = {}{more}", num(vb0))))
}

fn cell_edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}
