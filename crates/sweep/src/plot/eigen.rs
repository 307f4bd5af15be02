//! `eigen`: a heat map of re1, the real part of the rightmost characteristic root of the
//! linearisation (paper eqs. 10–12), over the two varied grid axes, with its zero contour —
//! the stability boundary (Hopf curves) of the sliding equilibrium.

use super::{PlotError, Table, distinct, no_with, num};
use figures::{Figure, Heatmap, Panel};

/// Paper symbol of a parameter, for axis labels.
pub(crate) fn symbol(p: &str) -> &'static str {
    match p {
        "kc1" => "K_c1 (feedback gain)",
        "t1" => "T₁ (delay)",
        "vb" => "v_b (belt velocity)",
        "n0" => "N₀ (normal load)",
        "xi" => "ξ",
        "sigma0" => "σ₀",
        "sigma1" => "σ₁",
        "sigma2" => "σ₂",
        "mu_s" => "μ_s",
        "mu_k" => "μ_k",
        "vs" => "v_s",
        _ => "?",
    }
}

/// The heat map of re1.
pub fn figure(t: &Table, with: Option<&Table>) -> Result<Figure, PlotError> {
    no_with(with)?;
    let re1 = t.f64("re1")?;
    let ok = t.ok()?;
    // the varied axes, in the grid's order (slowest first)
    let mut cols = Vec::new();
    let mut varied = Vec::new();
    for &p in model::PARAM_NAMES.iter() {
        let c = t.f64(p)?;
        if distinct(&c).len() > 1 {
            varied.push(p);
        }
        cols.push((p, c));
    }
    if varied.len() < 2 {
        return Err(PlotError::Unfit {
            dir: t.dir.clone(),
            why: format!(
                "an eigen heat map needs two varied grid axes; this dataset varies {}",
                if varied.is_empty() {
                    "none".into()
                } else {
                    varied.join(", ")
                }
            ),
        });
    }
    let col = |p: &str| &cols.iter().find(|(n, _)| *n == p).expect("a parameter").1;
    let (yname, xname) = (varied[0], varied[1]);
    let mut note = String::new();
    // further varied axes: keep their first value
    let mut keep = vec![true; re1.len()];
    for &p in &varied[2..] {
        let c = col(p);
        let v0 = distinct(c)[0];
        for (k, &x) in keep.iter_mut().zip(c) {
            *k &= x == v0;
        }
        note.push_str(&format!(", {p} = {}", num(v0)));
    }
    let (xc, yc) = (col(xname), col(yname));
    let mut xs = distinct(xc);
    let mut ys = distinct(yc);
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    let mut values = vec![f64::NAN; xs.len() * ys.len()];
    for i in 0..re1.len() {
        if !(keep[i] && ok[i]) {
            continue;
        }
        let (Some(ix), Some(iy)) = (
            xs.iter().position(|&x| x == xc[i]),
            ys.iter().position(|&y| y == yc[i]),
        ) else {
            continue;
        };
        values[iy * xs.len() + ix] = re1[i];
    }
    if values.iter().all(|v| !v.is_finite()) {
        return Err(t.no_data("no ok row with a finite re1"));
    }
    let title = if varied.len() > 2 {
        format!(
            "Rightmost root over ({xname}, {yname}) (first two varied axes of {}{note})",
            varied.join(", ")
        )
    } else {
        "Rightmost root: stable where re1 < 0 (blue)".to_string()
    };
    Ok(Figure::single(Panel::Heatmap(Heatmap {
        title,
        x_label: symbol(xname).into(),
        y_label: symbol(yname).into(),
        xs,
        ys,
        values,
        value_label: "re1".into(),
        zero_contour: true,
        overlay: vec![],
    })))
}
