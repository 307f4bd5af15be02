//! The closed-form Hopf boundary (eq. 15), corrected.
//!
//! On the boundary `s = iω` (ω > 0) is a root of `Δ(s) = p(s) + K (s + a0)(1 − e^{−s t1})`
//! with `p(s) = s³ + α2 s² + α1 s + a0` and `K = b0 kc1`. Write `P = a0 − α2 ω²`,
//! `Q = ω³ − α1 ω` (so `p(iω) = P − iQ`) and `E = 1 − e^{−iω t1}`. Then
//! `E = −p(iω) / (K (iω + a0))`, and `|E − 1| = 1` fixes the gain (the `K²` terms cancel):
//!
//! ```text
//! K = (P² + Q²) / (2 (ω⁴ − (α1 − a0 α2) ω² − a0²)),     kc1 = K / b0,
//! ```
//!
//! which is the paper's `K_c1o`. The delay follows from `E = 2 sin(θ/2) e^{i(π/2 − θ/2)}`,
//! `θ = ω t1`: `θ = π − 2 arg E` (mod 2π), i.e. in the paper's half-angle form
//!
//! ```text
//! t1 = (2/ω) [ atan( (ω⁴ + (a0 α2 − α1) ω² − a0²) / ((a0 − α2) ω³ + a0 (1 − α1) ω) ) + nπ ],
//! ```
//!
//! for every integer `n` with `t1 > 0` (the paper prints `−(a0 α1 + α2) ω` in the
//! denominator and `+ 2nπ` inside the bracket, which skips every other branch).
//! Here branch `n = 0, 1, 2, …` is `t1_n = (θ_0 + 2πn)/ω` with `θ_0 ∈ (0, 2π)`.

use crate::linearization::CharacteristicCoefficients;
use num_complex::Complex64;
use std::f64::consts::PI;

/// A point of the Hopf boundary at frequency `omega`: the gain and the delays (one per branch)
/// at which `iω` is a characteristic root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfPoint {
    /// The frequency ω > 0.
    pub omega: f64,
    /// The gain `kc1(ω)`.
    pub kc1: f64,
    /// `θ_0 = ω t1_0 ∈ (0, 2π)`: the phase of the first branch.
    pub theta0: f64,
}

impl HopfPoint {
    /// The delay of branch `n` (`n = 0, 1, …`): `t1_n = (θ_0 + 2πn)/ω`.
    pub fn delay(&self, branch: u32) -> f64 {
        (self.theta0 + 2.0 * PI * f64::from(branch)) / self.omega
    }

    /// `(branch, t1)` for every branch with `t1 ≤ t1_max`.
    pub fn delays_up_to(&self, t1_max: f64) -> impl Iterator<Item = (u32, f64)> + '_ {
        (0u32..)
            .map(|n| (n, self.delay(n)))
            .take_while(move |&(_, t)| t <= t1_max && t.is_finite())
    }
}

/// The gain `K = b0 kc1` at which `iω` can be a root, or `None` where the denominator
/// vanishes (the Hopf curve goes to infinity in kc1) or `ω ≤ 0`.
pub fn hopf_gain(c: &CharacteristicCoefficients, omega: f64) -> Option<f64> {
    if !(omega > 0.0 && omega.is_finite()) {
        return None;
    }
    let w2 = omega * omega;
    let p = c.a0 - c.alpha2 * w2;
    let q = omega * (w2 - c.alpha1);
    let den = 2.0 * (w2 * w2 - (c.alpha1 - c.a0 * c.alpha2) * w2 - c.a0 * c.a0);
    let num = p * p + q * q;
    let k = num / den;
    (den != 0.0 && k.is_finite()).then_some(k)
}

/// The Hopf point at frequency `omega`: `kc1(ω)` and the phase of the first delay branch.
///
/// `None` if the gain is undefined ([`hopf_gain`]) or zero (then `iω` is a root of the
/// uncontrolled system and every delay works).
pub fn hopf_point(c: &CharacteristicCoefficients, omega: f64) -> Option<HopfPoint> {
    let k = hopf_gain(c, omega)?;
    if k == 0.0 {
        return None;
    }
    let s = Complex64::new(0.0, omega);
    // E = 1 − e^{−iθ} = −p(iω) / (K (iω + a0))
    let e = -c.uncontrolled(s) / (k * (s + c.a0));
    let theta0 = PI - 2.0 * e.im.atan2(e.re);
    let theta0 = theta0.rem_euclid(2.0 * PI);
    (theta0 > 0.0).then_some(HopfPoint {
        omega,
        kc1: k / c.b0,
        theta0,
    })
}

/// The paper's printed eq. (15) delay formula, kept only to test that it is wrong:
/// `T = (2/ω)[atan(N/D_printed) + 2nπ]` with `D_printed = (a0 − α2) ω³ − (a0 α1 + α2) ω`.
#[doc(hidden)]
pub fn printed_delay(c: &CharacteristicCoefficients, omega: f64, n: u32) -> f64 {
    let w2 = omega * omega;
    let num = w2 * w2 + (c.a0 * c.alpha2 - c.alpha1) * w2 - c.a0 * c.a0;
    let den = (c.a0 - c.alpha2) * w2 * omega - (c.a0 * c.alpha1 + c.alpha2) * omega;
    2.0 / omega * ((num / den).atan() + 2.0 * f64::from(n) * PI)
}

/// The corrected half-angle form, as written in `docs/paper-notes.md`:
/// `t1 = (2/ω)[atan(N/D) + nπ]`, `D = (a0 − α2) ω³ + a0 (1 − α1) ω`, for integer `n`.
#[doc(hidden)]
pub fn half_angle_delay(c: &CharacteristicCoefficients, omega: f64, n: i32) -> f64 {
    let w2 = omega * omega;
    let num = w2 * w2 + (c.a0 * c.alpha2 - c.alpha1) * w2 - c.a0 * c.a0;
    let den = (c.a0 - c.alpha2) * w2 * omega + c.a0 * (1.0 - c.alpha1) * omega;
    2.0 / omega * ((num / den).atan() + f64::from(n) * PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;
    use crate::linearization::Linearization;
    use proptest::prelude::*;

    /// The shared strategy with the Hopf formula's free parameters fixed (kc1, t1 are outputs).
    fn params_strategy() -> impl Strategy<Value = Params> {
        crate::test_support::params_strategy().prop_map(|p| Params {
            kc1: 0.0,
            t1: 1.0,
            ..p
        })
    }

    /// |Δ(iω)| relative to the size of its terms at the Hopf point's (kc1, t1).
    fn residual(p: &Params, kc1: f64, t1: f64, omega: f64) -> f64 {
        let lin = Linearization::new(&Params { kc1, t1, ..*p }).unwrap();
        let s = Complex64::new(0.0, omega);
        lin.characteristic(s).norm() / lin.characteristic_scale(s)
    }

    proptest! {
        #[test]
        fn every_branch_is_a_root_on_the_imaginary_axis(p in params_strategy(), omega in 0.01..30.0f64) {
            let c = Linearization::new(&p).unwrap().coefficients();
            let Some(h) = hopf_point(&c, omega) else { return Ok(()) };
            for (n, t1) in h.delays_up_to(50.0).take(8) {
                prop_assert!(t1 > 0.0);
                let r = residual(&p, h.kc1, t1, omega);
                prop_assert!(r <= 1e-9, "branch {n}: t1 {t1}, kc1 {}, residual {r}", h.kc1);
            }
        }

        #[test]
        fn half_angle_form_gives_the_same_delays(p in params_strategy(), omega in 0.01..30.0f64) {
            let c = Linearization::new(&p).unwrap().coefficients();
            let Some(h) = hopf_point(&c, omega) else { return Ok(()) };
            // the set {(2/ω)(atan(N/D) + nπ) > 0} equals {t1_n}
            let mut ours: Vec<f64> = (-2..12).map(|n| half_angle_delay(&c, omega, n))
                .filter(|&t| t > 1e-12).collect();
            ours.sort_by(f64::total_cmp);
            for (k, t) in ours.iter().take(6).enumerate() {
                let expected = h.delay(k as u32);
                prop_assert!((t - expected).abs() <= 1e-9 * expected.max(1.0), "{t} vs {expected}");
            }
        }
    }

    #[test]
    fn printed_delay_formula_misses_the_root() {
        // At the paper's parameters the printed eq. (15) delay is not a root for most ω.
        let p = Params::paper();
        let c = Linearization::new(&p).unwrap().coefficients();
        let mut wrong = 0;
        let mut tried = 0;
        for i in 1..200 {
            let omega = 0.05 * i as f64;
            let Some(h) = hopf_point(&c, omega) else {
                continue;
            };
            tried += 1;
            let t = printed_delay(&c, omega, 0);
            if t > 0.0 && residual(&p, h.kc1, t, omega) > 1e-3 {
                wrong += 1;
            }
            assert!(residual(&p, h.kc1, h.delay(0), omega) < 1e-9);
        }
        assert!(
            tried > 100 && 3 * wrong > tried,
            "printed formula wrong at {wrong}/{tried} ω"
        );
    }
}
