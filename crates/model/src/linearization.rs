//! The sliding equilibrium, the linearisation (eqs. 8–10) and the characteristic function
//! (eqs. 11–12), all corrected (see `docs/paper-notes.md`).
//!
//! With `vr = vb > 0` at rest (`u = 0`), `z' = 0` gives `z_s = g(vb)/σ0` (the paper prints
//! `−g/σ0`), so `f_s = g(vb) + σ2 vb =: b0` and `x_s = n0 b0`. With `a0 = σ0 vb/g(vb)` and
//! `c = vb g'(vb)/g(vb)`:
//!
//! ```text
//!     ⎡ 0              1                          0                 ⎤        ⎡ 0      0 0 ⎤
//! L = ⎢ −1 − kc1 b0    −2ξ − n0 (σ1 c + σ2)       n0 (σ0 − σ1 a0)   ⎥,  R =  ⎢ kc1 b0 0 0 ⎥
//!     ⎣ 0              −c                         −a0               ⎦        ⎣ 0      0 0 ⎦
//! ```
//!
//! (the paper prints `L33 = +a0`). The characteristic function is
//! `Δ(s) = det(sI − L − R e^{−s t1}) = s³ + α2 s² + α1 s + a0 + b0 kc1 (s + a0)(1 − e^{−s t1})`
//! with `α2 = 2ξ + a0 + n0 (σ2 + σ1 c)` and `α1 = 1 + 2ξ a0 + a0 n0 (σ2 + g'(vb))`
//! (eq. 12 as printed, which is consistent with the corrected `L33`).

use crate::friction::{stribeck, stribeck_derivative};
use crate::{ParamError, Params};
use dde::{LinearDde, Matrix};
use num_complex::Complex64;

/// The sliding equilibrium `(x_s, 0, z_s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    /// Position `x_s = n0 (g(vb) + σ2 vb)`.
    pub x: f64,
    /// Velocity `u_s = 0`.
    pub u: f64,
    /// Bristle deflection `z_s = g(vb)/σ0`.
    pub z: f64,
}

impl Equilibrium {
    /// As a state vector `[x, u, z]`.
    pub fn state(&self) -> [f64; 3] {
        [self.x, self.u, self.z]
    }
}

/// The coefficients of the characteristic function (eq. 12); none depends on `kc1` or `t1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharacteristicCoefficients {
    /// `a0 = σ0 vb / g(vb)`.
    pub a0: f64,
    /// `b0 = g(vb) + σ2 vb` (the steady friction).
    pub b0: f64,
    /// `α1 = 1 + 2ξ a0 + a0 n0 (σ2 + g'(vb))`.
    pub alpha1: f64,
    /// `α2 = 2ξ + a0 + n0 (σ2 + σ1 vb g'(vb)/g(vb))`.
    pub alpha2: f64,
}

impl CharacteristicCoefficients {
    /// `p(s) = s³ + α2 s² + α1 s + a0`, the uncontrolled characteristic polynomial.
    #[inline]
    pub fn uncontrolled(&self, s: Complex64) -> Complex64 {
        ((s + self.alpha2) * s + self.alpha1) * s + self.a0
    }
}

/// Everything linear about the sliding equilibrium at one parameter point.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    params: Params,
    equilibrium: Equilibrium,
    coefficients: CharacteristicCoefficients,
    l: Matrix,
    r: Matrix,
}

impl Linearization {
    /// Linearise eq. (7) about its sliding equilibrium. Parameters are validated first.
    pub fn new(params: &Params) -> Result<Self, ParamError> {
        params.validate()?;
        let p = params;
        let g = stribeck(p, p.vb);
        let dg = stribeck_derivative(p, p.vb);
        let b0 = g + p.sigma2 * p.vb;
        let a0 = p.sigma0 * p.vb / g;
        let c = p.vb * dg / g;
        let equilibrium = Equilibrium {
            x: p.n0 * b0,
            u: 0.0,
            z: g / p.sigma0,
        };
        let coefficients = CharacteristicCoefficients {
            a0,
            b0,
            alpha1: 1.0 + 2.0 * p.xi * a0 + a0 * p.n0 * (p.sigma2 + dg),
            alpha2: 2.0 * p.xi + a0 + p.n0 * (p.sigma2 + p.sigma1 * c),
        };
        let l = Matrix::from_rows(&[
            &[0.0, 1.0, 0.0],
            &[
                -1.0 - p.kc1 * b0,
                -2.0 * p.xi - p.n0 * (p.sigma1 * c + p.sigma2),
                p.n0 * (p.sigma0 - p.sigma1 * a0),
            ],
            &[0.0, -c, -a0],
        ]);
        let mut r = Matrix::zeros(3);
        r.set(1, 0, p.kc1 * b0);
        Ok(Self {
            params: *p,
            equilibrium,
            coefficients,
            l,
            r,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The sliding equilibrium.
    pub fn equilibrium(&self) -> Equilibrium {
        self.equilibrium
    }

    /// The coefficients of eq. (12).
    pub fn coefficients(&self) -> CharacteristicCoefficients {
        self.coefficients
    }

    /// `L` of eq. (8) (corrected eq. 9).
    pub fn l(&self) -> &Matrix {
        &self.l
    }

    /// `R` of eq. (8) (eq. 10).
    pub fn r(&self) -> &Matrix {
        &self.r
    }

    /// The linear DDE `x̃' = L x̃ + R x̃(τ − t1)`. With `t1 = 0` the two matrices fold into
    /// `L + R` (the feedback cancels).
    pub fn linear_dde(&self) -> LinearDde {
        LinearDde::new(self.l.clone(), vec![(self.params.t1, self.r.clone())])
            .expect("validated parameters give finite matrices and t1 >= 0")
    }

    /// The characteristic function in closed form (eq. 12):
    /// `Δ(s) = s³ + α2 s² + α1 s + a0 + b0 kc1 (s + a0)(1 − e^{−s t1})`.
    pub fn characteristic(&self, s: Complex64) -> Complex64 {
        let c = &self.coefficients;
        let e = (-s * self.params.t1).exp();
        c.uncontrolled(s) + c.b0 * self.params.kc1 * (s + c.a0) * (1.0 - e)
    }

    /// `dΔ/ds` of the closed form.
    pub fn characteristic_derivative(&self, s: Complex64) -> Complex64 {
        let c = &self.coefficients;
        let t1 = self.params.t1;
        let e = (-s * t1).exp();
        let k = c.b0 * self.params.kc1;
        (3.0 * s + 2.0 * c.alpha2) * s + c.alpha1 + k * ((1.0 - e) + (s + c.a0) * t1 * e)
    }

    /// Size of the terms of `Δ(s)`: `|s|³ + |α2||s|² + |α1||s| + |a0| + |b0 kc1| |s + a0|
    /// (1 + |e^{−s t1}|)`; residuals are measured relative to it.
    pub fn characteristic_scale(&self, s: Complex64) -> f64 {
        let c = &self.coefficients;
        let r = s.norm();
        let e = (-s.re * self.params.t1).exp();
        r.powi(3)
            + c.alpha2.abs() * r * r
            + c.alpha1.abs() * r
            + c.a0.abs()
            + (c.b0 * self.params.kc1).abs() * (s + c.a0).norm() * (1.0 + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LuGre;
    use crate::test_support::params_strategy;
    use dde::DelaySystem;
    use proptest::prelude::*;

    #[test]
    fn paper_equilibrium_by_hand() {
        // vb = 0.18, vs = 0.1: g = 0.1 + 0.2 e^{-3.24}
        let p = Params::paper();
        let lin = Linearization::new(&p).unwrap();
        let g = 0.1 + 0.2 * (-3.24f64).exp();
        let eq = lin.equilibrium();
        assert!((eq.x - g).abs() < 1e-15);
        assert!((eq.z - g / 100.0).abs() < 1e-17);
        assert!((lin.coefficients().a0 - 100.0 * 0.18 / g).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn equilibrium_zeroes_the_rhs(p in params_strategy()) {
            let lin = Linearization::new(&p).unwrap();
            let sys = LuGre::new(p).unwrap();
            let s = lin.equilibrium().state();
            let mut dx = [0.0; 3];
            sys.rhs(0.0, &s, &[s[0], s[1], s[2]], &mut dx);
            let scale = 1.0 + s[0].abs() + p.sigma0 * s[2].abs();
            for v in dx {
                prop_assert!(v.abs() <= 1e-13 * scale, "rhs {dx:?}");
            }
        }

        #[test]
        fn l_and_r_match_finite_differences_of_the_rhs(p in params_strategy()) {
            let p = Params { t1: p.t1.max(0.05), ..p };
            let lin = Linearization::new(&p).unwrap();
            let sys = LuGre::new(p).unwrap();
            let s = lin.equilibrium().state();
            let (mut jx, mut jd) = ([0.0; 9], [0.0; 9]);
            dde::fd_jacobians(&sys, 0.0, &s, &s, &mut jx, &mut jd);
            let scale = lin.l().max_abs().max(1.0);
            for i in 0..9 {
                prop_assert!((lin.l().as_slice()[i] - jx[i]).abs() <= 1e-6 * scale,
                    "L[{i}] = {} vs fd {}", lin.l().as_slice()[i], jx[i]);
                prop_assert!((lin.r().as_slice()[i] - jd[i]).abs() <= 1e-6 * scale,
                    "R[{i}] = {} vs fd {}", lin.r().as_slice()[i], jd[i]);
            }
        }

        #[test]
        fn closed_form_equals_the_determinant(p in params_strategy(),
                                              re in -3.0..3.0f64, im in -20.0..20.0f64) {
            let lin = Linearization::new(&p).unwrap();
            let s = Complex64::new(re, im);
            let closed = lin.characteristic(s);
            let det = lin.linear_dde().characteristic_determinant(s);
            let scale = lin.characteristic_scale(s);
            prop_assert!((closed - det).norm() <= 1e-12 * scale, "{closed} vs {det}");
        }

        #[test]
        fn derivative_matches_finite_difference(p in params_strategy(),
                                                re in -3.0..3.0f64, im in -20.0..20.0f64) {
            let lin = Linearization::new(&p).unwrap();
            let s = Complex64::new(re, im);
            // five-point stencil: error ~ h⁴ Δ⁽⁵⁾/30 + ε scale / h, with h below 1/t1 and 1/|s|
            let h = 1e-3 / (1.0 + p.t1 + s.norm());
            let f = |z: Complex64| lin.characteristic(z);
            let fd = (f(s - 2.0 * h) - 8.0 * f(s - h) + 8.0 * f(s + h) - f(s + 2.0 * h)) / (12.0 * h);
            let d = lin.characteristic_derivative(s);
            let scale = lin.characteristic_scale(s) / (1.0 + s.norm());
            prop_assert!((d - fd).norm() <= 1e-8 * scale.max(1.0), "{d} vs {fd}");
            // and the generic Jacobi-formula derivative of the determinant agrees
            let (_, dd) = lin.linear_dde().characteristic_determinant_and_derivative(s);
            prop_assert!((d - dd).norm() <= 1e-11 * scale.max(1.0), "{d} vs {dd}");
        }
    }
}
