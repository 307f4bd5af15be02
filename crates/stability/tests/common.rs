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

/// A LuGre-like DDE from 11 numbers: `A_0` row-major (9), then the delayed column of `x`
/// (rows u and z); only `x` (component 0) is delayed, as in the LuGre linearisation.
pub fn lugre_like(a: &[f64], tau: f64) -> LinearDde {
    let a0 = Matrix::from_row_major(3, &a[..9]).unwrap();
    let mut a1 = Matrix::zeros(3);
    a1.set(1, 0, a[9]);
    a1.set(2, 0, a[10]);
    LinearDde::new(a0, vec![(tau, a1)]).unwrap()
}

/// The LuGre linearisation (corrected eq. 8) at the paper's parameters (μs 0.3, μk 0.1,
/// vs 0.1, ξ 0.05, n0 1, σ0 100, σ1 10, σ2 0, vb 0.18) with gain `kc1` and delay `t1`,
/// written out by hand: `stability` must not depend on `model`.
pub fn paper_dde(kc1: f64, t1: f64) -> LinearDde {
    let (mu_s, mu_k, vs, xi, n0, sigma0, sigma1, vb) = (
        0.3f64, 0.1f64, 0.1f64, 0.05f64, 1.0f64, 100.0f64, 10.0f64, 0.18f64,
    );
    let e = (-(vb / vs) * (vb / vs)).exp();
    let g = mu_k + (mu_s - mu_k) * e;
    let dg = -2.0 * vb / (vs * vs) * (mu_s - mu_k) * e;
    let a0 = sigma0 * vb / g;
    let c = vb * dg / g;
    let l = Matrix::from_rows(&[
        &[0.0, 1.0, 0.0],
        &[
            -1.0 - kc1 * g,
            -2.0 * xi - n0 * sigma1 * c,
            n0 * (sigma0 - sigma1 * a0),
        ],
        &[0.0, -c, -a0],
    ]);
    let mut r = Matrix::zeros(3);
    r.set(1, 0, kc1 * g);
    LinearDde::new(l, vec![(t1, r)]).unwrap()
}
