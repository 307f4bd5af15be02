//! The second Lyapunov coefficient `l2` at a generalized Hopf (Bautin) point of a DDE with
//! discrete delays, by the characteristic-matrix form of the centre-manifold normal-form
//! reduction: the DDE version of Kuznetsov's ODE formulas ("Elements of Applied Bifurcation
//! Theory", 3rd ed., §8.3, the coefficients `h20, h11, h30, h21, h31, h22` and `c2`), as
//! derived by Bosschaert, Janssens & Kuznetsov, "Switching to nonhyperbolic cycles from
//! codimension two bifurcations of equilibria of delay differential equations", SIAM J. Appl.
//! Dyn. Syst. 19 (2020), and implemented in DDE-BIFTOOL's `nmfm_genh.m`.
//!
//! On the centre manifold `x_t = H(z, z̄)`, `H = zφ + z̄φ̄ + Σ h_jk z^j z̄^k / (j! k!)`, the
//! normal form is `z' = iω z + c1 z|z|² + c2 z|z|⁴ + O(|z|⁶)`. Each `h_jk` is an
//! exponential polynomial in `θ ∈ [−τ_max, 0]`; it enters the derivatives of `f` through its
//! *stacked* values `(h(0), h(−τ_1), …, h(−τ_K))`. With `λ = iω` and the normalisation of
//! [`crate::first_lyapunov`] (`Δ(λ)q = 0`, `|q|₂ = 1`, `pΔ(λ) = 0`, `pΔ'(λ)q = 1`):
//!
//! ```text
//! φ(θ)   = q e^{λθ}
//! h20    = Δ(2λ)⁻¹ B(φ,φ) e^{2λθ},   h11 = Δ(0)⁻¹ B(φ,φ̄)
//! c1     = ½ p H21,    H21 = B(φ̄,h20) + 2B(φ,h11) + C(φ,φ,φ̄)
//! h30    = Δ(3λ)⁻¹ [3B(φ,h20) + C(φ,φ,φ)] e^{3λθ}
//! h21    = e^{λθ} (v21 + θ w21),    w21 = 2c1 q,
//!          Δ(λ) v21 = H21 − Δ'(λ) w21   (solvable: p·rhs = 0 by the choice of c1),
//!          pΔ'(λ) v21 + ½ pΔ''(λ) w21 = 0   (no component along φ: the bordered inverse)
//! h31    = e^{2λθ} (v31 + θ w31),   w31 = 6c1 h20(0),
//!          v31 = Δ(2λ)⁻¹ [H31 − Δ'(2λ) w31],
//!          H31 = B(φ̄,h30) + 3B(φ,h21) + 3B(h20,h11) + 3C(φ,φ̄,h20) + 3C(φ,φ,h11) + D(φ,φ,φ,φ̄)
//! h22    = Δ(0)⁻¹ [2B(φ̄,h21) + 2B(h11,h11) + 2B(φ,h̄21) + B(h20,h̄20)
//!                  + C(φ̄,φ̄,h20) + C(φ,φ,h̄20) + 4C(φ,φ̄,h11) + D(φ,φ,φ̄,φ̄)]
//! c2     = (1/12) p [6B(h11,h21) + 3B(h̄21,h20) + B(h̄20,h30) + 3B(φ,h22) + 2B(φ̄,h31)
//!                  + 6C(φ̄,h20,h11) + 6C(φ,h11,h11) + 3C(φ,h20,h̄20) + 6C(φ,φ̄,h21)
//!                  + 3C(φ,φ,h̄21) + C(φ̄,φ̄,h30)
//!                  + 6D(φ,φ,φ̄,h11) + 3D(φ,φ̄,φ̄,h20) + D(φ,φ,φ,h̄20) + E(φ,φ,φ,φ̄,φ̄)]
//! l2     = Re(c2) / ω
//! ```
//!
//! `B, C, D, E` are the second to fifth derivatives of `f` at the equilibrium
//! ([`DdeHigherDerivatives`]). The `θ e^{λθ}` parts come from the resonant terms: the
//! normal-form flow `z(θ) = e^{iωθ}(z + c1 θ z|z|² + …)` enters `x_t(θ) = W(z(θ))`; with
//! `L[θ e^{μθ} w] = −(Δ'(μ) − I) w` the boundary condition of `v e^{μθ} + θ w e^{μθ}` is
//! `Δ(μ) v + Δ'(μ) w = rhs`. Terms proportional to `Re c1` (a `θ` part of `h22`, and
//! `Re c1 h11` in its right-hand side) are dropped, as in Kuznetsov's §8.3 and `nmfm_genh`:
//! `c2` is the normal-form coefficient at a point with `l1 = 0`. Elsewhere on a Hopf curve it
//! is the continuous extension of that formula; near the Bautin point it differs from the
//! value there by `O(l1)`.
//!
//! **Normalisation and scaling.** Scaling `q` by `s` (and `p` by `1/s`) scales `c1` by
//! `|s|²` and `c2` by `|s|⁴`; a complex unit `s` changes neither. The `φ`-component of `h21`
//! is fixed by the spectral projection (`pΔ'v21 + ½pΔ''w21 = 0`, Janssens' normalisation,
//! `nmfm_binv`); the `c2` formula relies on it (it omits the terms that this choice makes
//! vanish). At a Bautin point `Re c2`, hence `l2`, is a normal-form invariant: it does not
//! change under smooth changes of the state coordinates that keep `q`, and a near-identity
//! change `z ↦ z + σ z|z|²` shifts `c2` only by the imaginary `c1 σ̄ − c̄1 σ`.
//!
//! **Meaning of the sign.** With `β1 = Re λ(α)` (the signed distance to the Hopf curve,
//! positive where the equilibrium is unstable) and `β2` the (rescaled) first Lyapunov
//! coefficient, the Bautin normal form in polar coordinates is
//! `r' = r (β1 + β2 r² + l2 r⁴)`, up to a positive time scale. Cycles solve
//! `β1 + β2 r² + l2 r⁴ = 0`; they fold where `β2² = 4 l2 β1`, at `r² = −β2 / (2 l2)`. So the
//! fold of cycles leaves the Bautin point on the side where `l1` has the sign *opposite* to
//! `l2`, and on the side of the Hopf curve where `β1` has the sign of `l2`:
//!
//! * `l2 < 0`: the fold lies where `l1 > 0` (subcritical Hopf) and `β1 < 0` (stable
//!   equilibrium). Between the Hopf curve and the fold curve a stable equilibrium, a small
//!   unstable cycle and a large stable cycle coexist: bistability, hysteresis.
//! * `l2 > 0`: the fold lies where `l1 < 0` and `β1 > 0`: a small stable cycle around the
//!   unstable equilibrium coexists with a larger unstable cycle, beyond which orbits escape
//!   the neighbourhood.

use crate::hopf::{
    DdeDerivatives, HopfNormalForm, Linear, NormalFormError, Options, check_inputs, first_lyapunov,
    first_lyapunov_with_vector,
};
use crate::linalg::{FullLu, mat_vec};
use dde::DelaySystem;
use num_complex::Complex64;

/// A DDE whose right-hand side has known derivatives up to order five, as complex
/// multilinear forms.
///
/// Directions are stacked as in [`DdeDerivatives`]; `dirs.len() = k` selects
/// `D^k f(x, xd)[dirs[0], …, dirs[k−1]]`, the complex-multilinear extension of the real
/// symmetric form. [`crate::AutoDiff`] implements it with [`crate::HyperDual5`] numbers (one
/// evaluation per form).
pub trait DdeHigherDerivatives: DelaySystem {
    /// `out = D^k f(x, xd)[dirs]` for `k = dirs.len() ∈ 1..=5` (`out` has length `d`). Other
    /// `k` fill `out` with NaN.
    fn multilinear(&self, x: &[f64], xd: &[f64], dirs: &[&[Complex64]], out: &mut [Complex64]);
}

/// The normal form `z' = iω z + c1 z|z|² + c2 z|z|⁴` at a (generalized) Hopf point.
#[derive(Clone, Debug, PartialEq)]
pub struct BautinNormalForm {
    /// The Hopf part: `ω, c1, l1, q, p, h20, h11` exactly as [`crate::first_lyapunov`] gives
    /// them.
    pub hopf: HopfNormalForm,
    /// The coefficient `c2` (normalisation `|q|₂ = 1`, `pΔ'(iω)q = 1`, `Re c1` terms dropped).
    pub c2: Complex64,
    /// The second Lyapunov coefficient `l2 = Re(c2)/ω`.
    pub l2: f64,
    /// `h30(0) = Δ(3iω)⁻¹ [3B(φ,h20) + C(φ,φ,φ)]` (`h30(θ) = h30(0) e^{3iωθ}`).
    pub h30: Vec<Complex64>,
    /// `[v21, w21]` of `h21(θ) = e^{iωθ} (v21 + θ w21)`.
    pub h21: [Vec<Complex64>; 2],
    /// `[v31, w31]` of `h31(θ) = e^{2iωθ} (v31 + θ w31)`.
    pub h31: [Vec<Complex64>; 2],
    /// `h22` (constant in θ).
    pub h22: Vec<Complex64>,
    /// The contributions to `12 c2` by order of the derivative: `[B terms, C terms, D terms,
    /// E term]`.
    pub terms: [Complex64; 4],
}

impl BautinNormalForm {
    /// The size of the terms whose sum is `l2`: `Σ |terms| / (12 ω)`. `|l2|` at the level of
    /// rounding times this is indistinguishable from zero.
    pub fn l2_scale(&self) -> f64 {
        self.terms.iter().map(|t| t.norm()).sum::<f64>() / (12.0 * self.hopf.omega)
    }

    /// The squared normal-form amplitude `r² = −l1 / (2 l2)` of the fold of cycles of the
    /// truncated normal form `r' = r(β1 + l1 r² + l2 r⁴)` (time scaled by ω) for a nearby
    /// Hopf point with first Lyapunov coefficient `l1`, `None` if `l1 / l2 ≥ 0` (no fold on
    /// that side). The state amplitude is about `2 |q_j| r` in component `j`.
    pub fn fold_amplitude_squared(&self, l1: f64) -> Option<f64> {
        let r2 = -l1 / (2.0 * self.l2);
        (r2 > 0.0 && r2.is_finite()).then_some(r2)
    }

    /// The parameter offset of that fold from the Hopf point, at first order: the double root
    /// of `β1 + l1 r² + l2 r⁴` is at `β1 = l1² / (4 l2)`, `β1 = Re λ(μ)/ω`, so
    /// `μ_fold − μ_Hopf = ω l1² / (4 l2 Re λ'(μ))` for a parameter `μ` whose critical root
    /// moves at speed `Re λ'(μ) = root_speed`. `None` where there is no fold (`l1 l2 ≥ 0`) or
    /// `root_speed = 0`.
    pub fn fold_parameter_offset(&self, l1: f64, root_speed: f64) -> Option<f64> {
        self.fold_amplitude_squared(l1)?;
        let dmu = self.hopf.omega * l1 * l1 / (4.0 * self.l2 * root_speed);
        dmu.is_finite().then_some(dmu)
    }
}

/// An exponential polynomial `θ ↦ Σ_j v_j θ^{t_j} e^{μ_j θ}` (`t_j ∈ {0, 1}`).
struct ExpPoly<'a> {
    terms: Vec<(Complex64, u32, &'a [Complex64])>,
}

impl ExpPoly<'_> {
    /// `(h(0), h(−τ_1), …, h(−τ_K))`.
    fn stack(&self, lin: &Linear) -> Vec<Complex64> {
        let d = lin.d;
        let mut out = vec![Complex64::new(0.0, 0.0); d * (1 + lin.taus.len())];
        for &(mu, t, v) in &self.terms {
            for (j, theta) in std::iter::once(0.0)
                .chain(lin.taus.iter().map(|&tau| -tau))
                .enumerate()
            {
                let f = (mu * theta).exp() * theta.powi(t as i32);
                for (o, vi) in out[j * d..(j + 1) * d].iter_mut().zip(v) {
                    *o += f * vi;
                }
            }
        }
        out
    }
}

fn conj(v: &[Complex64]) -> Vec<Complex64> {
    v.iter().map(|c| c.conj()).collect()
}

/// The second Lyapunov coefficient at the Hopf point `iω` of the equilibrium `x_eq` of `sys`
/// (meant for a point with `l1 = 0`; see the module docs), with the normalisation of
/// [`first_lyapunov`] (`|q|₂ = 1`, largest component of `q` real and positive,
/// `pΔ'(iω)q = 1`).
///
/// Errors as [`first_lyapunov`], and [`NormalFormError::SingularDelta3`] at a 1:3
/// resonance.
pub fn second_lyapunov<S: DdeDerivatives + DdeHigherDerivatives + ?Sized>(
    sys: &S,
    x_eq: &[f64],
    omega: f64,
    opts: &Options,
) -> Result<BautinNormalForm, NormalFormError> {
    let hopf = first_lyapunov(sys, x_eq, omega, opts)?;
    extend(sys, x_eq, hopf, opts)
}

/// As [`second_lyapunov`], with a caller-supplied right null vector `q` (any non-zero scaling;
/// `p` is normalised to `pΔ'(iω)q = 1`). Scaling `q` by `s` scales `c2` by `|s|⁴`.
pub fn second_lyapunov_with_vector<S: DdeDerivatives + DdeHigherDerivatives + ?Sized>(
    sys: &S,
    x_eq: &[f64],
    omega: f64,
    q: &[Complex64],
    opts: &Options,
) -> Result<BautinNormalForm, NormalFormError> {
    let hopf = first_lyapunov_with_vector(sys, x_eq, omega, q, opts)?;
    extend(sys, x_eq, hopf, opts)
}

fn extend<S: DdeDerivatives + DdeHigherDerivatives + ?Sized>(
    sys: &S,
    x_eq: &[f64],
    hopf: HopfNormalForm,
    opts: &Options,
) -> Result<BautinNormalForm, NormalFormError> {
    let lin = check_inputs(sys, x_eq, hopf.omega)?;
    let d = lin.d;
    let omega = hopf.omega;
    let lam = Complex64::new(0.0, omega);
    let zero = Complex64::new(0.0, 0.0);
    let xd: Vec<f64> = (0..lin.taus.len())
        .flat_map(|_| x_eq.iter().copied())
        .collect();
    let form = |dirs: &[&[Complex64]]| -> Vec<Complex64> {
        let mut out = vec![zero; d];
        sys.multilinear(x_eq, &xd, dirs, &mut out);
        out
    };
    let (q, p, c1) = (&hopf.q, &hopf.p, hopf.c1);
    let dot = |v: &[Complex64]| -> Complex64 { p.iter().zip(v).map(|(a, b)| a * b).sum() };
    let axpy = |acc: &mut Vec<Complex64>, a: f64, v: &[Complex64]| {
        for (o, vi) in acc.iter_mut().zip(v) {
            *o += a * vi;
        }
    };

    // stacked centre eigenfunction and the second-order coefficients
    let phi = lin.stack(q, lam);
    let phib = conj(&phi);
    let h20_0 = &hopf.h20;
    let h20 = lin.stack(h20_0, 2.0 * lam);
    let h20b = conj(&h20);
    let h11 = lin.stack(&hopf.h11, zero);

    let solve_at = |s: Complex64, rhs: &[Complex64]| -> Option<Vec<Complex64>> {
        let lu = FullLu::new(d, &lin.delta(s));
        let r = lu.pivot_ratio();
        (r.is_finite() && r >= opts.singular_tol).then(|| lu.solve(rhs))
    };

    // h30 = Δ(3λ)⁻¹ [3B(φ,h20) + C(φ,φ,φ)]
    let mut r30 = form(&[&phi, &h20]);
    r30.iter_mut().for_each(|c| *c *= 3.0);
    axpy(&mut r30, 1.0, &form(&[&phi, &phi, &phi]));
    let h30_0 = solve_at(3.0 * lam, &r30).ok_or_else(|| NormalFormError::SingularDelta3 {
        omega,
        rcond: FullLu::new(d, &lin.delta(3.0 * lam)).pivot_ratio(),
    })?;
    let h30 = lin.stack(&h30_0, 3.0 * lam);

    // h21 = e^{λθ}(v21 + θ w21): bordered solve of Δ(λ) v = H21 − Δ'(λ) w21
    let mut big_h21 = form(&[&phib, &h20]);
    axpy(&mut big_h21, 2.0, &form(&[&phi, &h11]));
    axpy(&mut big_h21, 1.0, &form(&[&phi, &phi, &phib]));
    let w21: Vec<Complex64> = q.iter().map(|c| 2.0 * c1 * c).collect();
    let dp1 = lin.delta_prime(lam);
    let mut rhs: Vec<Complex64> = big_h21.clone();
    for (r, t) in rhs.iter_mut().zip(mat_vec(d, &dp1, &w21)) {
        *r -= t;
    }
    let v21 = bordered_solve(&lin, lam, q, p, &rhs);
    let v21 = {
        // fix the φ-component: pΔ'(λ) v + ½ pΔ''(λ) w = 0 (pΔ'q = 1)
        let g = dot(&mat_vec(d, &dp1, &v21)) + 0.5 * dot(&mat_vec(d, &lin.delta_second(lam), &w21));
        v21.iter()
            .zip(q)
            .map(|(v, qi)| v - g * qi)
            .collect::<Vec<_>>()
    };
    let h21 = ExpPoly {
        terms: vec![(lam, 0, &v21), (lam, 1, &w21)],
    }
    .stack(&lin);
    let h21b = conj(&h21);

    // h31 = e^{2λθ}(v31 + θ w31), w31 = 6 c1 h20(0), Δ(2λ) v31 = H31 − Δ'(2λ) w31
    let mut big_h31 = form(&[&phib, &h30]);
    axpy(&mut big_h31, 3.0, &form(&[&phi, &h21]));
    axpy(&mut big_h31, 3.0, &form(&[&h20, &h11]));
    axpy(&mut big_h31, 3.0, &form(&[&phi, &phib, &h20]));
    axpy(&mut big_h31, 3.0, &form(&[&phi, &phi, &h11]));
    axpy(&mut big_h31, 1.0, &form(&[&phi, &phi, &phi, &phib]));
    let w31: Vec<Complex64> = h20_0.iter().map(|c| 6.0 * c1 * c).collect();
    for (r, t) in big_h31
        .iter_mut()
        .zip(mat_vec(d, &lin.delta_prime(2.0 * lam), &w31))
    {
        *r -= t;
    }
    let v31 = solve_at(2.0 * lam, &big_h31).ok_or_else(|| NormalFormError::SingularDelta2 {
        omega,
        rcond: FullLu::new(d, &lin.delta(2.0 * lam)).pivot_ratio(),
    })?;
    let h31 = ExpPoly {
        terms: vec![(2.0 * lam, 0, &v31), (2.0 * lam, 1, &w31)],
    }
    .stack(&lin);

    // h22 = Δ(0)⁻¹ H22
    let mut big_h22 = form(&[&phib, &h21]);
    big_h22.iter_mut().for_each(|c| *c *= 2.0);
    axpy(&mut big_h22, 2.0, &form(&[&h11, &h11]));
    axpy(&mut big_h22, 2.0, &form(&[&phi, &h21b]));
    axpy(&mut big_h22, 1.0, &form(&[&h20, &h20b]));
    axpy(&mut big_h22, 1.0, &form(&[&phib, &phib, &h20]));
    axpy(&mut big_h22, 1.0, &form(&[&phi, &phi, &h20b]));
    axpy(&mut big_h22, 4.0, &form(&[&phi, &phib, &h11]));
    axpy(&mut big_h22, 1.0, &form(&[&phi, &phi, &phib, &phib]));
    let h22_0 = solve_at(zero, &big_h22).ok_or_else(|| NormalFormError::SingularDelta0 {
        rcond: FullLu::new(d, &lin.delta(zero)).pivot_ratio(),
    })?;
    let h22 = lin.stack(&h22_0, zero);

    // 12 c2 = p H32
    let sum = |parts: &[(f64, Vec<Complex64>)]| -> Complex64 {
        parts.iter().map(|(a, v)| *a * dot(v)).sum()
    };
    let t_b = sum(&[
        (6.0, form(&[&h11, &h21])),
        (3.0, form(&[&h21b, &h20])),
        (1.0, form(&[&h20b, &h30])),
        (3.0, form(&[&phi, &h22])),
        (2.0, form(&[&phib, &h31])),
    ]);
    let t_c = sum(&[
        (6.0, form(&[&phib, &h20, &h11])),
        (6.0, form(&[&phi, &h11, &h11])),
        (3.0, form(&[&phi, &h20, &h20b])),
        (6.0, form(&[&phi, &phib, &h21])),
        (3.0, form(&[&phi, &phi, &h21b])),
        (1.0, form(&[&phib, &phib, &h30])),
    ]);
    let t_d = sum(&[
        (6.0, form(&[&phi, &phi, &phib, &h11])),
        (3.0, form(&[&phi, &phib, &phib, &h20])),
        (1.0, form(&[&phi, &phi, &phi, &h20b])),
    ]);
    let t_e = dot(&form(&[&phi, &phi, &phi, &phib, &phib]));
    let c2 = (t_b + t_c + t_d + t_e) / 12.0;
    if !(c2.re.is_finite() && c2.im.is_finite()) {
        return Err(NormalFormError::NotFinite);
    }
    Ok(BautinNormalForm {
        l2: c2.re / omega,
        c2,
        h30: h30_0,
        h21: [v21, w21],
        h31: [v31, w31],
        h22: h22_0,
        terms: [t_b, t_c, t_d, t_e],
        hopf,
    })
}

/// A solution `v` of `Δ(λ) v = rhs` for `rhs` in the range of `Δ(λ)` (`p·rhs = 0`), from the
/// bordered system `[Δ(λ) p^H; q^H 0] [v; s] = [rhs; 0]`, which is regular at a simple root
/// (`p p^H > 0`, `q^H q > 0`) whatever `p q` is.
fn bordered_solve(
    lin: &Linear,
    lam: Complex64,
    q: &[Complex64],
    p: &[Complex64],
    rhs: &[Complex64],
) -> Vec<Complex64> {
    let d = lin.d;
    let n = d + 1;
    let m = lin.delta(lam);
    let mut b = vec![Complex64::new(0.0, 0.0); n * n];
    for i in 0..d {
        for j in 0..d {
            b[i * n + j] = m[i * d + j];
        }
        b[i * n + d] = p[i].conj();
        b[d * n + i] = q[i].conj();
    }
    let mut r = rhs.to_vec();
    r.push(Complex64::new(0.0, 0.0));
    let mut x = FullLu::new(n, &b).solve(&r);
    x.truncate(d);
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AutoDiff, GenericRhs, Scalar, complex_second, complex_third};
    use proptest::prelude::*;

    type C = Complex64;

    /// A complex number with [`Scalar`] parts.
    #[derive(Clone, Copy)]
    struct Cx<T> {
        re: T,
        im: T,
    }
    impl<T: Scalar> Cx<T> {
        fn add(self, o: Self) -> Self {
            Cx {
                re: self.re + o.re,
                im: self.im + o.im,
            }
        }
        fn mul(self, o: Self) -> Self {
            Cx {
                re: self.re * o.re - self.im * o.im,
                im: self.re * o.im + self.im * o.re,
            }
        }
        fn conj(self) -> Self {
            Cx {
                re: self.re,
                im: -self.im,
            }
        }
        fn scale(self, c: C) -> Self {
            Cx {
                re: self.re * c.re - self.im * c.im,
                im: self.re * c.im + self.im * c.re,
            }
        }
        fn abs2(self) -> T {
            self.re * self.re + self.im * self.im
        }
        fn times(self, t: T) -> Self {
            Cx {
                re: self.re * t,
                im: self.im * t,
            }
        }
    }

    /// The S¹-equivariant planar DDE, `Z = x_0 + i x_1`, `Z_τ = Z(t − τ)`:
    /// `Z' = (a + iω0) Z + b Z_τ + g1|Z|²Z + g2|Z|²Z_τ + g3 Z² Z̄_τ + g4|Z|⁴Z + g5|Z_τ|⁴Z_τ
    ///       + g6 |Z|² Z² Z̄_τ`
    /// (an ODE when `tau` is empty: then `Z_τ` is read as `Z`). Its rotating waves
    /// `Z = R e^{iΩt}` are exact periodic orbits.
    #[derive(Clone, Debug)]
    struct Rotor {
        tau: Vec<f64>,
        a: f64,
        w0: f64,
        b: C,
        g: [C; 6],
    }

    impl Rotor {
        fn field<T: Scalar>(&self, z: Cx<T>, zd: Cx<T>) -> Cx<T> {
            let (r2, rd2) = (z.abs2(), zd.abs2());
            let g = &self.g;
            let mut f = z.scale(C::new(self.a, self.w0)).add(zd.scale(self.b));
            f = f.add(z.times(r2).scale(g[0]));
            f = f.add(zd.times(r2).scale(g[1]));
            f = f.add(z.mul(z).mul(zd.conj()).scale(g[2]));
            f = f.add(z.times(r2 * r2).scale(g[3]));
            f = f.add(zd.times(rd2 * rd2).scale(g[4]));
            f = f.add(z.mul(z).mul(zd.conj()).times(r2).scale(g[5]));
            f
        }

        /// `E = e^{−iΩτ}` (1 for the ODE).
        fn e(&self, w: f64) -> C {
            match self.tau.first() {
                Some(&t) => C::new(0.0, -w * t).exp(),
                None => C::new(1.0, 0.0),
            }
        }
        fn tau(&self) -> f64 {
            self.tau.first().copied().unwrap_or(0.0)
        }
        /// `G(Ω)`, `G'(Ω)`, `K(Ω)`, `K'(Ω)`: the `R²` and `R⁴` coefficients of `F/Z` on
        /// `Z = R e^{iΩt}`.
        fn coeffs(&self, w: f64) -> [C; 4] {
            let (e, t, g) = (self.e(w), self.tau(), &self.g);
            let i = C::i();
            [
                g[0] + g[1] * e + g[2] * e.conj(),
                -i * t * g[1] * e + i * t * g[2] * e.conj(),
                g[3] + g[4] * e + g[5] * e.conj(),
                -i * t * g[4] * e + i * t * g[5] * e.conj(),
            ]
        }

        /// The system with a Hopf point at `iω` for `a = a0`: `ω0` and `a` from
        /// `iω = a + iω0 + b e^{−iωτ}`.
        fn with_hopf(tau: Vec<f64>, w: f64, b: C, g: [C; 6]) -> Self {
            let mut r = Rotor {
                tau,
                a: 0.0,
                w0: 0.0,
                b,
                g,
            };
            let be = b * r.e(w);
            r.a = -be.re;
            r.w0 = w - be.im;
            r
        }

        /// `Δc'(iω) = 1 + τ b e^{−iωτ}` of the scalar characteristic function
        /// `Δc(λ) = λ − a − iω0 − b e^{−λτ}`.
        fn dprime(&self, w: f64) -> C {
            1.0 + self.tau() * self.b * self.e(w)
        }

        /// `Re g1` that makes the `R²` term of `a(R)` on the rotating waves vanish:
        /// `Re(G(ω)/Δc') = 0`.
        fn tune_g1(&mut self, w: f64) {
            self.g[0].re = 0.0;
            let (g, dp) = (self.coeffs(w)[0], self.dprime(w));
            self.g[0].re = -(g / dp).re / (1.0 / dp).re;
        }

        /// By hand from the rotating waves (no centre manifold): `c1 = 2 G(ω)/Δc'` and, at
        /// `Re c1 = 0`, `Re c2 = 4 Re(M/Δc')` with `M = G'Ω2 + K − ½τ² b E Ω2²`,
        /// `Ω2 = G/(iΔc')`. (`a(R) = a0 + a4 R⁴ + …`, `ρ(a − a0) = −Re c2 r⁴`, `R² = 2r²`,
        /// `ρ = Re(1/Δc')`.) Also the sizes of the summands of `c1` and `Re c2` (the scales
        /// for rounding: `G` and `M` may cancel).
        fn by_hand(&self, w: f64) -> (C, f64, f64, f64) {
            let [g, gp, k, _] = self.coeffs(w);
            let dp = self.dprime(w);
            let e = self.e(w);
            let t = self.tau();
            let w2 = (g / (C::i() * dp)).re;
            let m = gp * w2 + k - 0.5 * t * t * self.b * e * w2 * w2;
            let gn: Vec<f64> = self.g.iter().map(|c| c.norm()).collect();
            let s1 = 2.0 * (gn[0] + gn[1] + gn[2]) / dp.norm();
            let s2 = 4.0
                * (t * (gn[1] + gn[2]) * w2.abs()
                    + gn[3]
                    + gn[4]
                    + gn[5]
                    + 0.5 * t * t * self.b.norm() * w2 * w2)
                / dp.norm();
            (2.0 * g / dp, 4.0 * (m / dp).re, s1, s2)
        }

        /// The rotating wave of squared radius `s = R²`: its frequency Ω (Newton from `w`)
        /// and the parameter `a` at which it exists.
        fn rotating_wave(&self, s: f64, w: f64) -> (f64, f64) {
            let rest = |w: f64| {
                let [g, _, k, _] = self.coeffs(w);
                self.b * self.e(w) + s * g + s * s * k
            };
            let mut om = w;
            for _ in 0..50 {
                let [_, gp, _, kp] = self.coeffs(om);
                let dr = -C::i() * self.tau() * self.b * self.e(om) + s * gp + s * s * kp;
                let f = om - self.w0 - rest(om).im;
                let step = f / (1.0 - dr.im);
                om -= step;
                if step.abs() < 1e-15 * om.abs() {
                    break;
                }
            }
            (om, -rest(om).re)
        }

        /// `Im(Φ_s/Φ_Ω)` on the rotating wave of squared radius `s`: zero at a fold of cycles
        /// (`da/ds = 0`).
        fn fold_function(&self, s: f64, w: f64) -> f64 {
            let (om, _) = self.rotating_wave(s, w);
            let [g, gp, k, kp] = self.coeffs(om);
            let phi_w = C::i() + C::i() * self.tau() * self.b * self.e(om) - s * gp - s * s * kp;
            let phi_s = -g - 2.0 * s * k;
            (phi_s / phi_w).im
        }
    }

    impl GenericRhs for Rotor {
        fn dim(&self) -> usize {
            2
        }
        fn delays(&self) -> &[f64] {
            &self.tau
        }
        fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], dx: &mut [T]) {
            let z = Cx { re: x[0], im: x[1] };
            let zd = if xd.is_empty() {
                z
            } else {
                Cx {
                    re: xd[0],
                    im: xd[1],
                }
            };
            let f = self.field(z, zd);
            dx[0] = f.re;
            dx[1] = f.im;
        }
    }

    /// `x = y + Q(y)` applied to a planar system: `y' = (I + DQ(y))⁻¹ f(y + Q(y), y_τ +
    /// Q(y_τ))`, with `Q = (α y0 y1 + β y1²/(1 + y0), δ(e^{y0} − 1 − y0) + ε y0 y1²)`
    /// (terms of every order, `DQ(0) = 0`).
    struct NearIdentity<S> {
        inner: S,
        c: [f64; 4],
    }

    impl<S> NearIdentity<S> {
        /// `I + DQ(y)`, row-major.
        fn jacobian<T: Scalar>(&self, y: &[T]) -> [T; 4] {
            let [al, be, de, ep] = self.c;
            let den = y[0] + 1.0;
            [
                y[1] * al - y[1] * y[1] / (den * den) * be + 1.0,
                y[0] * al + y[1] * 2.0 / den * be,
                (y[0].exp() - 1.0) * de + y[1] * y[1] * ep,
                y[0] * y[1] * (2.0 * ep) + 1.0,
            ]
        }

        fn q<T: Scalar>(&self, y: &[T]) -> [T; 2] {
            let [al, be, de, ep] = self.c;
            [
                y[0] * y[1] * al + y[1] * y[1] / (y[0] + 1.0) * be,
                (y[0].exp() - 1.0 - y[0]) * de + y[0] * y[1] * y[1] * ep,
            ]
        }
    }

    impl<S: GenericRhs> GenericRhs for NearIdentity<S> {
        fn dim(&self) -> usize {
            2
        }
        fn delays(&self) -> &[f64] {
            self.inner.delays()
        }
        fn rhs_generic<T: Scalar>(&self, y: &[T], yd: &[T], dy: &mut [T]) {
            let q = self.q(y);
            let x = [y[0] + q[0], y[1] + q[1]];
            let xd: Vec<T> = if yd.is_empty() {
                Vec::new()
            } else {
                let qd = self.q(yd);
                vec![yd[0] + qd[0], yd[1] + qd[1]]
            };
            let mut f = [T::cst(0.0); 2];
            self.inner.rhs_generic(&x, &xd, &mut f);
            let [m00, m01, m10, m11] = self.jacobian(y);
            let det = m00 * m11 - m01 * m10;
            dy[0] = (m11 * f[0] - m01 * f[1]) / det;
            dy[1] = (m00 * f[1] - m10 * f[0]) / det;
        }
    }

    /// `x = T y`: `y' = T⁻¹ f(T y, T y_τ)`.
    struct Linear2<S> {
        inner: S,
        t: [f64; 4],
    }

    impl<S: GenericRhs> GenericRhs for Linear2<S> {
        fn dim(&self) -> usize {
            2
        }
        fn delays(&self) -> &[f64] {
            self.inner.delays()
        }
        fn rhs_generic<T: Scalar>(&self, y: &[T], yd: &[T], dy: &mut [T]) {
            let t = self.t;
            let map = |v: &[T]| vec![v[0] * t[0] + v[1] * t[1], v[0] * t[2] + v[1] * t[3]];
            let x = map(y);
            let xd = if yd.is_empty() { Vec::new() } else { map(yd) };
            let mut f = [T::cst(0.0); 2];
            self.inner.rhs_generic(&x, &xd, &mut f);
            let det = t[0] * t[3] - t[1] * t[2];
            dy[0] = (f[0] * t[3] - f[1] * t[1]) / det;
            dy[1] = (f[1] * t[0] - f[0] * t[2]) / det;
        }
    }

    fn cplx(v: &[f64]) -> C {
        C::new(v[0], v[1])
    }

    fn gs(v: &[f64]) -> [C; 6] {
        std::array::from_fn(|k| cplx(&v[2 * k..2 * k + 2]))
    }

    fn close(a: C, b: C, scale: f64, tol: f64) -> bool {
        (a - b).norm() <= tol * scale.max(f64::MIN_POSITIVE)
    }
    fn closer(a: f64, b: f64, scale: f64, tol: f64) -> bool {
        close(C::new(a, 0.0), C::new(b, 0.0), scale, tol)
    }

    const O: [f64; 2] = [0.0, 0.0];

    /// The ODE `Z' = iωZ + C1 Z|Z|² + C2 Z|Z|⁴`.
    fn ode_normal_form(w: f64, c1: C, c2: C) -> Rotor {
        let z = C::new(0.0, 0.0);
        Rotor::with_hopf(vec![], w, z, [c1, z, z, c2, z, z])
    }

    proptest! {
        #[test]
        fn the_normal_form_itself_gives_its_coefficients(
            w in 0.2..5.0f64, c in proptest::collection::vec(-2.0..2.0f64, 4),
        ) {
            // with q = (1, −i)/√2 the normal-form coordinate is z = Z/√2: c1 = 2 C1, c2 = 4 C2,
            // for any C1 (the centre manifold is the plane, every h_jk vanishes at θ = 0)
            let (c1, c2) = (cplx(&c[0..2]), cplx(&c[2..4]));
            let sys = AutoDiff(ode_normal_form(w, c1, c2));
            let nf = second_lyapunov(&sys, &O, w, &Options::default()).unwrap();
            let s = 4.0 * (c1.norm() + c2.norm()) + 1e-3;
            prop_assert!(close(nf.hopf.c1, 2.0 * c1, s, 1e-14), "c1 {} vs {}", nf.hopf.c1, 2.0 * c1);
            prop_assert!(close(nf.c2, 4.0 * c2, s, 1e-13), "c2 {} vs {}", nf.c2, 4.0 * c2);
            prop_assert!(closer(nf.l2, 4.0 * c2.re / w, s / w, 1e-13));
        }

        #[test]
        fn l2_of_the_planar_ode_survives_a_nonlinear_change_of_coordinates(
            w in 0.3..4.0f64, c in proptest::collection::vec(-2.0..2.0f64, 3),
            q in proptest::collection::vec(-1.5..1.5f64, 4),
        ) {
            // Re C1 = 0 (a Bautin point); x = y + Q(y) changes every h_jk but not c1, Re c2
            let (c1, c2) = (C::new(0.0, c[0]), cplx(&c[1..3]));
            let x = AutoDiff(ode_normal_form(w, c1, c2));
            let y = AutoDiff(NearIdentity { inner: ode_normal_form(w, c1, c2), c: [q[0], q[1], q[2], q[3]] });
            let (nx, ny) = (
                second_lyapunov(&x, &O, w, &Options::default()).unwrap(),
                second_lyapunov(&y, &O, w, &Options::default()).unwrap(),
            );
            prop_assert!(close(nx.hopf.c1, ny.hopf.c1, 2.0 * ny.hopf.l1_scale() * w, 1e-12));
            let scale = ny.l2_scale();
            prop_assert!(closer(nx.l2, ny.l2, scale, 1e-12));
            prop_assert!(closer(ny.l2, 4.0 * c2.re / w, scale, 1e-12));
        }

        #[test]
        fn dde_rotating_waves_give_c1_and_l2_by_hand(
            w in 0.3..3.0f64, tau in 0.1..2.0f64,
            v in proptest::collection::vec(-1.5..1.5f64, 14),
        ) {
            let mut r = Rotor::with_hopf(vec![tau], w, cplx(&v[0..2]), gs(&v[2..14]));
            prop_assume!((1.0 / r.dprime(w)).re.abs() > 0.05);
            let opts = Options::default();
            // generic c1 by hand first
            let nf = match second_lyapunov(&AutoDiff(r.clone()), &O, w, &opts) {
                Ok(nf) => nf,
                Err(NormalFormError::SingularDelta0 { .. } | NormalFormError::SingularDelta2 { .. }
                    | NormalFormError::SingularDelta3 { .. }) => return Ok(()),
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let (c1, _, s1, _) = r.by_hand(w);
            prop_assert!(close(nf.hopf.c1, c1, s1.max(2.0 * nf.hopf.l1_scale() * w), 1e-12), "{} vs {c1}", nf.hopf.c1);
            // at the Bautin point
            r.tune_g1(w);
            let nf = second_lyapunov(&AutoDiff(r.clone()), &O, w, &opts).unwrap();
            let (c1, rc2, s1, s2) = r.by_hand(w);
            let s1 = s1.max(2.0 * nf.hopf.l1_scale() * w);
            prop_assert!(c1.re.abs() <= 1e-14 * s1);
            prop_assert!(closer(nf.hopf.l1, 0.0, s1 / w, 1e-12));
            prop_assert!(close(nf.hopf.c1, c1, s1, 1e-12));
            let scale = nf.l2_scale().max(s2 / w);
            prop_assert!(closer(nf.l2, rc2 / w, scale, 1e-12), "l2 {} vs by hand {}", nf.l2, rc2 / w);
        }

        #[test]
        fn dde_l2_survives_changes_of_coordinates(
            w in 0.3..3.0f64, tau in 0.1..2.0f64,
            v in proptest::collection::vec(-1.5..1.5f64, 14),
            q in proptest::collection::vec(-1.5..1.5f64, 4),
            t in proptest::collection::vec(-2.0..2.0f64, 4),
        ) {
            let mut r = Rotor::with_hopf(vec![tau], w, cplx(&v[0..2]), gs(&v[2..14]));
            prop_assume!((1.0 / r.dprime(w)).re.abs() > 0.05);
            let tm = [1.0 + t[0], t[1], t[2], 1.0 + t[3]];
            let det = tm[0] * tm[3] - tm[1] * tm[2];
            prop_assume!(det.abs() > 0.1);
            let opts = Options::default();
            // x = T y keeps c1 and c2 for any c1, with q_y = T⁻¹ q_x
            let nx = match second_lyapunov(&AutoDiff(r.clone()), &O, w, &opts) {
                Ok(nf) => nf,
                Err(NormalFormError::SingularDelta0 { .. } | NormalFormError::SingularDelta2 { .. }
                    | NormalFormError::SingularDelta3 { .. }) => return Ok(()),
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let qx = &nx.hopf.q;
            let qy = [(tm[3] * qx[0] - tm[1] * qx[1]) / det, (tm[0] * qx[1] - tm[2] * qx[0]) / det];
            let lin = AutoDiff(Linear2 { inner: r.clone(), t: tm });
            let ny = second_lyapunov_with_vector(&lin, &O, w, &qy, &opts).unwrap();
            let s2 = 12.0 * nx.l2_scale() * w;
            prop_assert!(close(ny.c2, nx.c2, s2, 1e-11), "{} vs {}", ny.c2, nx.c2);
            // x = y + Q(y) at the Bautin point keeps c1 and Re c2
            r.tune_g1(w);
            let r_star = r.clone();
            let nx = second_lyapunov(&AutoDiff(r.clone()), &O, w, &opts).unwrap();
            let ny = second_lyapunov(&AutoDiff(NearIdentity { inner: r, c: [q[0], q[1], q[2], q[3]] }), &O, w, &opts).unwrap();
            let (_, _, s1, s2) = r_star.by_hand(w);
            prop_assert!(close(nx.hopf.c1, ny.hopf.c1, s1.max(2.0 * ny.hopf.l1_scale() * w), 1e-11));
            let scale = nx.l2_scale().max(ny.l2_scale()).max(s2 / w);
            prop_assert!(closer(nx.l2, ny.l2, scale, 1e-11));
        }

        #[test]
        fn scaling_q_scales_c2_by_its_fourth_power(
            w in 0.3..3.0f64, tau in 0.1..2.0f64,
            v in proptest::collection::vec(-1.5..1.5f64, 14),
            q in proptest::collection::vec(-1.5..1.5f64, 4),
            sr in 0.1..10.0f64, sphase in 0.0..6.3f64,
        ) {
            let r = Rotor::with_hopf(vec![tau], w, cplx(&v[0..2]), gs(&v[2..14]));
            let sys = AutoDiff(NearIdentity { inner: r, c: [q[0], q[1], q[2], q[3]] });
            let opts = Options::default();
            let nf = match second_lyapunov(&sys, &O, w, &opts) {
                Ok(nf) => nf,
                Err(NormalFormError::SingularDelta0 { .. } | NormalFormError::SingularDelta2 { .. }
                    | NormalFormError::SingularDelta3 { .. }) => return Ok(()),
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let s = C::from_polar(sr, sphase);
            let qs: Vec<C> = nf.hopf.q.iter().map(|c| c * s).collect();
            let ns = second_lyapunov_with_vector(&sys, &O, w, &qs, &opts).unwrap();
            let f = sr.powi(4);
            prop_assert!(close(ns.c2, nf.c2 * f, 12.0 * nf.l2_scale() * w * f, 1e-12), "{} vs {}", ns.c2, nf.c2 * f);
            // a complex unit: the same c2
            let qu: Vec<C> = nf.hopf.q.iter().map(|c| c * C::from_polar(1.0, sphase)).collect();
            let nu = second_lyapunov_with_vector(&sys, &O, w, &qu, &opts).unwrap();
            prop_assert!(close(nu.c2, nf.c2, 12.0 * nf.l2_scale() * w, 1e-11));
        }

        #[test]
        fn complex_forms_of_hyperdual5_match_the_real_hyperdual(
            w in 0.3..3.0f64, tau in 0.1..2.0f64,
            v in proptest::collection::vec(-1.5..1.5f64, 14),
            q in proptest::collection::vec(-1.5..1.5f64, 4),
            dirs in proptest::collection::vec(-1.0..1.0f64, 24),
            y in proptest::collection::vec(-0.3..0.3f64, 4),
        ) {
            let r = Rotor::with_hopf(vec![tau], w, cplx(&v[0..2]), gs(&v[2..14]));
            let sys = AutoDiff(NearIdentity { inner: r, c: [q[0], q[1], q[2], q[3]] });
            let u: Vec<Vec<C>> = (0..3)
                .map(|k| (0..4).map(|j| C::new(dirs[8 * k + 2 * j], dirs[8 * k + 2 * j + 1])).collect())
                .collect();
            let (x, xd) = (&y[0..2], &y[2..4]);
            let mut b5 = vec![C::new(0.0, 0.0); 2];
            sys.multilinear(x, xd, &[&u[0], &u[1]], &mut b5);
            let b3 = complex_second(&sys, x, xd, &u[0], &u[1]);
            let mut c5 = vec![C::new(0.0, 0.0); 2];
            sys.multilinear(x, xd, &[&u[0], &u[1], &u[2]], &mut c5);
            let c3 = complex_third(&sys, x, xd, &u[0], &u[1], &u[2]);
            for i in 0..2 {
                prop_assert!(close(b5[i], b3[i], 1.0 + b3[i].norm(), 1e-12), "{} vs {}", b5[i], b3[i]);
                prop_assert!(close(c5[i], c3[i], 1.0 + c3[i].norm(), 1e-12), "{} vs {}", c5[i], c3[i]);
            }
        }

        #[test]
        fn fourth_and_fifth_forms_are_differences_of_lower_ones(
            w in 0.3..3.0f64, tau in 0.1..2.0f64,
            v in proptest::collection::vec(-1.5..1.5f64, 14),
            q in proptest::collection::vec(-1.5..1.5f64, 4),
            dirs in proptest::collection::vec(-1.0..1.0f64, 20),
            y in proptest::collection::vec(-0.3..0.3f64, 4),
        ) {
            // D^k f(y)[u1..uk] = d/dh D^{k−1} f(y + h uk)[u1..u_{k−1}] (central differences at
            // h and h/2, Richardson-extrapolated: truncation ~h⁴, far above rounding)
            let r = Rotor::with_hopf(vec![tau], w, cplx(&v[0..2]), gs(&v[2..14]));
            let sys = AutoDiff(NearIdentity { inner: r, c: [q[0], q[1], q[2], q[3]] });
            // away from where the change of coordinates folds (det(I + DQ) → 0 makes the
            // fifth derivatives ~ 1/det⁶ and the differences' h⁴ term ~ (h/det)⁴ of them)
            let m = sys.0.jacobian(&y[0..2]);
            prop_assume!((m[0] * m[3] - m[1] * m[2]).abs() > 0.3);
            let u: Vec<Vec<C>> = (0..5).map(|k| (0..4).map(|j| C::new(dirs[4 * k + j], 0.0)).collect()).collect();
            for k in [4usize, 5] {
                let dirs: Vec<&[C]> = u[..k].iter().map(|v| v.as_slice()).collect();
                let mut exact = vec![C::new(0.0, 0.0); 2];
                sys.multilinear(&y[0..2], &y[2..4], &dirs, &mut exact);
                let shifted = |h: f64| {
                    let ys: Vec<f64> = (0..4).map(|j| y[j] + h * u[k - 1][j].re).collect();
                    let mut o = vec![C::new(0.0, 0.0); 2];
                    sys.multilinear(&ys[0..2], &ys[2..4], &dirs[..k - 1], &mut o);
                    o
                };
                let central = |h: f64| {
                    let (p, m) = (shifted(h), shifted(-h));
                    [(p[0] - m[0]) / (2.0 * h), (p[1] - m[1]) / (2.0 * h)]
                };
                let h = 2e-4;
                let (d1, d2) = (central(h), central(0.5 * h));
                for i in 0..2 {
                    let fd = (4.0 * d2[i] - d1[i]) / 3.0;
                    prop_assert!(close(fd, exact[i], 1.0 + exact[i].norm(), 1e-7), "k={k}: fd {fd} ad {}", exact[i]);
                }
            }
        }
    }

    #[test]
    fn fold_of_rotating_waves_follows_the_amplitude_law() {
        // a two-parameter DDE (a, Re g1): the Hopf point a = a0 stays; l1 is affine in Re g1
        // and crosses zero; l2 there predicts the fold of cycles R_f² = 2 r_f² = −l1/l2 of the
        // exact rotating waves nearby
        let (w, tau) = (1.3, 0.8);
        let g = [
            C::new(0.0, 0.7),
            C::new(-0.4, 0.3),
            C::new(0.2, -0.5),
            C::new(-0.6, 0.2),
            C::new(0.3, 0.4),
            C::new(-0.2, -0.3),
        ];
        let base = Rotor::with_hopf(vec![tau], w, C::new(-0.5, 0.4), g);
        let opts = Options::default();
        let l1_at = |g1r: f64| {
            let mut r = base.clone();
            r.g[0].re = g1r;
            first_lyapunov(&AutoDiff(r), &O, w, &opts).unwrap().l1
        };
        // the zero of l1 by the secant method, against the closed form of tune_g1
        let (mut x0, mut x1) = (0.0, 1.0);
        let (mut f0, mut f1) = (l1_at(x0), l1_at(x1));
        for _ in 0..30 {
            let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
            (x0, f0, x1) = (x1, f1, x2);
            f1 = l1_at(x1);
            if (x1 - x0).abs() < 1e-14 {
                break;
            }
        }
        let mut star = base.clone();
        star.tune_g1(w);
        assert!(
            (x1 - star.g[0].re).abs() < 1e-12,
            "{x1} vs {}",
            star.g[0].re
        );
        let nf = second_lyapunov(&AutoDiff(star.clone()), &O, w, &opts).unwrap();
        assert!(nf.l2.is_finite() && nf.l2.abs() > 1e-3 * nf.l2_scale());
        let (mut errs, mut errs_a) = (Vec::new(), Vec::new());
        for eps in [2e-3, 1e-3, 5e-4] {
            // step off the Bautin point to the side where the fold exists (l1 l2 < 0)
            let mut r = star.clone();
            let dl1 = l1_at(star.g[0].re + 1.0) - l1_at(star.g[0].re);
            r.g[0].re = star.g[0].re - eps * (nf.l2 * dl1).signum();
            let l1 = l1_at(r.g[0].re);
            let predicted = 2.0 * nf.fold_amplitude_squared(l1).expect("fold side");
            // the fold of the exact rotating waves: Im(Φ_s/Φ_Ω) changes sign
            let (mut lo, mut hi) = (0.2 * predicted, 3.0 * predicted);
            let flo = r.fold_function(lo, w);
            assert!(flo * r.fold_function(hi, w) < 0.0, "no fold bracketed");
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if r.fold_function(mid, w) * flo > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let s_f = 0.5 * (lo + hi);
            // and at the fold, da/ds = 0: a is extremal, and offset from a0 as predicted
            let (_, a_f) = r.rotating_wave(s_f, w);
            let rho = (1.0 / r.dprime(w)).re;
            let da = nf.fold_parameter_offset(l1, rho).expect("fold side");
            let (_, a0) = r.rotating_wave(0.0, w);
            assert!((a0 - r.a).abs() <= 1e-14 * r.a.abs().max(1.0));
            errs_a.push(((a_f - a0 - da) / (a_f - a0)).abs());
            let (_, a_m) = r.rotating_wave(0.9 * s_f, w);
            let (_, a_p) = r.rotating_wave(1.1 * s_f, w);
            assert!((a_m - a_f) * (a_p - a_f) > 0.0, "not an extremum of a");
            errs.push(((s_f - predicted) / s_f).abs());
        }
        // first order in the distance to the Bautin point
        eprintln!("fold amplitude errors {errs:?}, fold parameter errors {errs_a:?}");
        for e in [&errs, &errs_a] {
            assert!(e[2] < 1e-3, "{e:?}");
            for k in 1..3 {
                let ratio = e[k - 1] / e[k];
                assert!((1.6..2.5).contains(&ratio), "{e:?}");
            }
        }
    }
}
