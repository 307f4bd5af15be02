//! The Stribeck curve (eq. 6) and the LuGre friction law (eqs. 4–5).
//!
//! `g(v) = μk + (μs − μk) e^{−(v/vs)²}`, `g'(v) = −2 v/vs² (μs − μk) e^{−(v/vs)²}`.
//!
//! The bristle equation (5) contains `sgn(vr)`; since `vr · sgn(vr) = |vr|` it is evaluated
//! as `z' = vr − σ0 z |vr| / g(vr)`, which is exact for every `vr`, including `vr = 0`
//! (where `z' = 0`). The friction per unit normal load is `f = σ0 z + σ1 z' + σ2 vr` (eq. 4).

use crate::Params;

/// The Stribeck curve `g(v)` (eq. 6).
#[inline]
pub fn stribeck(p: &Params, v: f64) -> f64 {
    let r = v / p.vs;
    p.mu_k + (p.mu_s - p.mu_k) * (-r * r).exp()
}

/// `g'(v) = dg/dv`.
#[inline]
pub fn stribeck_derivative(p: &Params, v: f64) -> f64 {
    let r = v / p.vs;
    -2.0 * r / p.vs * (p.mu_s - p.mu_k) * (-r * r).exp()
}

/// `g''(v) = d²g/dv²`.
#[inline]
pub fn stribeck_second_derivative(p: &Params, v: f64) -> f64 {
    let r = v / p.vs;
    (p.mu_s - p.mu_k) * (-r * r).exp() * (4.0 * r * r - 2.0) / (p.vs * p.vs)
}

/// The LuGre friction state at relative velocity `vr` and bristle deflection `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LuGreFriction {
    /// Bristle rate `z'` (eq. 5).
    pub zdot: f64,
    /// Friction per unit normal load `f` (eq. 4).
    pub f: f64,
}

/// Evaluate eqs. (4)–(5): `z' = vr − σ0 z |vr| / g(vr)`, `f = σ0 z + σ1 z' + σ2 vr`.
#[inline]
pub fn lugre(p: &Params, vr: f64, z: f64) -> LuGreFriction {
    let zdot = vr - p.sigma0 * z * vr.abs() / stribeck(p, vr);
    LuGreFriction {
        zdot,
        f: p.sigma0 * z + p.sigma1 * zdot + p.sigma2 * vr,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn stribeck_limits() {
        let p = Params::paper();
        assert!((stribeck(&p, 0.0) - p.mu_s).abs() < 1e-15);
        assert!((stribeck(&p, 100.0) - p.mu_k).abs() < 1e-15);
        assert!((stribeck(&p, -0.1) - stribeck(&p, 0.1)).abs() < 1e-15);
    }

    #[test]
    fn sticking_bristles_do_not_move() {
        // vr = 0 exactly: z' = 0 whatever z (sgn(0)·0 = 0), f = σ0 z.
        let p = Params::paper();
        let fr = lugre(&p, 0.0, 0.002);
        assert_eq!(fr.zdot, 0.0);
        assert!((fr.f - p.sigma0 * 0.002).abs() < 1e-15);
    }

    #[test]
    fn steady_sliding_friction_is_the_stribeck_curve() {
        // z' = 0 at z = sgn(vr) g(vr)/σ0, and then f = sgn(vr) g(vr) + σ2 vr.
        let mut p = Params::paper();
        p.sigma2 = 0.05;
        for vr in [-0.3f64, -0.01, 0.02, 0.18, 1.0] {
            let z = vr.signum() * stribeck(&p, vr) / p.sigma0;
            let fr = lugre(&p, vr, z);
            assert!(fr.zdot.abs() < 1e-15);
            assert!((fr.f - (vr.signum() * stribeck(&p, vr) + p.sigma2 * vr)).abs() < 1e-14);
        }
    }

    proptest! {
        #[test]
        fn derivatives_match_finite_differences(v in -1.0..1.0f64, vs in 0.02..1.0f64,
                                                mu_s in 0.05..1.0f64, mu_k in 0.05..1.0f64) {
            let p = Params { vs, mu_s, mu_k, ..Params::paper() };
            let h = 1e-6 * vs;
            let fd1 = (stribeck(&p, v + h) - stribeck(&p, v - h)) / (2.0 * h);
            let fd2 = (stribeck_derivative(&p, v + h) - stribeck_derivative(&p, v - h)) / (2.0 * h);
            let s1 = (mu_s - mu_k).abs() / vs;
            prop_assert!((stribeck_derivative(&p, v) - fd1).abs() <= 1e-7 * s1.max(1e-3));
            prop_assert!((stribeck_second_derivative(&p, v) - fd2).abs() <= 1e-6 * (s1 / vs).max(1e-3));
        }
    }
}
