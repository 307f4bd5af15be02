//! Shared helpers of the integration tests.
#![allow(dead_code)]

use dde::{Complex64, LinearDde, Matrix};

/// `x' = −b x(t − τ)`.
pub fn scalar(b: f64, tau: f64) -> LinearDde {
    LinearDde::new(Matrix::zeros(1), vec![(tau, Matrix::from_rows(&[&[-b]]))]).unwrap()
}

/// Halley iteration for `w e^w = z` from `w`.
fn halley(z: Complex64, mut w: Complex64) -> Option<Complex64> {
    for _ in 0..100 {
        let ew = w.exp();
        let f = w * ew - z;
        let denom = ew * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0);
        let step = f / denom;
        w -= step;
        if !(w.re.is_finite() && w.im.is_finite()) {
            return None;
        }
        if step.norm() <= 1e-15 * w.norm().max(1.0) {
            break;
        }
    }
    ((w * w.exp() - z).norm() <= 1e-13 * z.norm().max(1.0)).then_some(w)
}

/// Lambert W, branch `k`, at `z ≠ 0`: Halley from the branch-point series (k = 0, −1 near
/// −1/e) or the asymptotic `log z + 2πik − log(log z + 2πik)`.
pub fn lambert_w(z: Complex64, k: i32) -> Option<Complex64> {
    let e = std::f64::consts::E;
    let two_pi_i = Complex64::new(0.0, 2.0 * std::f64::consts::PI);
    let guess = if (k == 0 || k == -1) && (z + 1.0 / e).norm() < 0.3 {
        let p = (2.0 * (e * z + 1.0)).sqrt();
        let p = if k == 0 { p } else { -p };
        -1.0 + p - p * p / 3.0 + 11.0 / 72.0 * p * p * p
    } else if k == 0 && z.norm() < 0.5 {
        z
    } else {
        let l = z.ln() + two_pi_i * f64::from(k);
        l - l.ln()
    };
    halley(z, guess)
}

/// Roots of `s + b e^{−sτ} = 0` from Lambert W branches `|k| ≤ kmax` (and, for real
/// `−bτ ∈ (−1/e, 0)`, the two real ones), canonicalised to `Im ≥ 0`, deduplicated, real part
/// descending.
pub fn lambert_roots(b: f64, tau: f64, kmax: i32) -> Vec<Complex64> {
    let z = Complex64::new(-b * tau, 0.0);
    let mut out: Vec<Complex64> = Vec::new();
    let mut push = |w: Complex64| {
        let mut s = w / tau;
        if s.im < 0.0 {
            s = s.conj();
        }
        if s.im.abs() < 1e-13 {
            s.im = 0.0;
        }
        if !out
            .iter()
            .any(|r| (r - s).norm() < 1e-9 * s.norm().max(1.0))
        {
            out.push(s);
        }
    };
    for k in -kmax..=kmax {
        if let Some(w) = lambert_w(z, k) {
            push(w);
        }
    }
    let x = -b * tau;
    if x > -1.0 / std::f64::consts::E && x < 0.0 {
        // real branches W_0 and W_−1
        for g in [x, (-x).ln() - (-(-x).ln()).ln()] {
            if let Some(w) = halley(z, Complex64::new(g.min(-1e-3), 0.0)) {
                push(Complex64::new(w.re, 0.0));
            }
        }
    }
    out.sort_by(|a, b| b.re.total_cmp(&a.re));
    out
}
