//! Stability charts of the LuGre oscillator: the rightmost characteristic roots of the sliding
//! equilibrium (linearisation eq. 8, characteristic function eq. 12), the Hopf curves in the
//! `(t1, kc1)` plane (Fig. 2, from the corrected eq. 15 in [`crate::hopf`]) and the critical
//! belt velocities (Fig. 3).
//!
//! The spectral work is done by `crates/stability` (Chebyshev discretisation of the generator,
//! Breda–Maset–Vermiglio 2005, Newton-refined); this module only knows how to turn LuGre
//! parameters into a [`dde::LinearDde`] ([`Linearization::linear_dde`]) and how to sample the
//! closed-form boundary.
//!//! The module is split along its seams: this file holds the errors, the spectral options and
//! the scratch space; `point` the rightmost roots at one point, `hopf_curve` the closed-form
//! curves and `critical_velocity` the search in vb. Everything is re-exported here.

use crate::hopf::hopf_point;
use crate::linearization::Linearization;
use crate::{ParamError, Params};
use num_complex::Complex64;
use stability::{
    CrossingOptions, Direction, Options, Spectrum, StabilityError, Workspace, check_hopf,
    rightmost_crossings, rightmost_roots_with,
};

mod critical_velocity;
mod hopf_curve;
mod point;

pub use critical_velocity::{
    CriticalVelocity, CriticalVelocityOptions, Crossing, critical_velocities,
};
pub use hopf_curve::{HopfCurveOptions, HopfCurvePoint, hopf_curves};
pub use point::{PointStability, point_stability, point_stability_with};
/// The range of [`SpectralOptions::tol`] (`stability::Options::tol`).
pub use stability::{TOL_MAX as SPECTRAL_TOL_MAX, TOL_MIN as SPECTRAL_TOL_MIN};

/// Why a chart computation failed (becomes a row status + message in a sweep).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChartError {
    /// A parameter was out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// An option was out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
    /// The spectral method or a Newton refinement did not reach the requested accuracy.
    #[error("no convergence: {0}")]
    NoConvergence(String),
}

impl ChartError {
    /// The failure class, as a sweep's `status` column spells it.
    pub fn class(&self) -> &'static str {
        match self {
            ChartError::Param(_) => "invalid_param",
            ChartError::InvalidOption { .. } => "invalid_option",
            ChartError::NoConvergence(_) => "no_convergence",
        }
    }
}

/// Options of the spectral eigenvalue computation.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectralOptions {
    /// Fixed number of Chebyshev nodes N; `None` chooses N from `tol`.
    pub nodes: Option<usize>,
    /// Requested accuracy of the rightmost roots (absolute), default 1e-10.
    pub tol: f64,
    /// Largest N tried when choosing N adaptively, default 200.
    pub max_nodes: usize,
    /// Number of rightmost roots reported (all unstable ones are reported too), default 2.
    pub roots: usize,
}

impl Default for SpectralOptions {
    fn default() -> Self {
        Self {
            nodes: None,
            tol: 1e-10,
            max_nodes: 200,
            roots: 2,
        }
    }
}

impl SpectralOptions {
    /// The options of `crates/stability` (its other options at their defaults).
    pub fn to_stability(&self) -> Options {
        let d = Options::default();
        Options {
            nodes: self.nodes,
            tol: self.tol,
            max_nodes: self.max_nodes,
            min_nodes: d.min_nodes.min(self.max_nodes.max(2)),
            roots: self.roots,
            ..d
        }
    }
}

impl From<StabilityError> for ChartError {
    fn from(e: StabilityError) -> Self {
        match e {
            StabilityError::InvalidOption {
                name,
                value,
                allowed,
            } => ChartError::InvalidOption {
                name,
                value,
                allowed,
            },
            other => ChartError::NoConvergence(other.to_string()),
        }
    }
}

/// Reusable scratch for [`point_stability_with`] (one per worker thread).
#[derive(Debug, Default)]
pub struct ChartWorkspace {
    ws: Workspace,
    sp: Spectrum,
}

impl ChartWorkspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }
}

fn check_range(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), ChartError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ChartError::InvalidOption {
            name,
            value,
            allowed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::params_strategy;
    use proptest::prelude::*;
    use stability::{Discretisation, Eigensolver, dense_eigenvalues, generator_matrix};

    /// Independent route: eigenvalues of the *full* d(N+1) generator at a larger N from faer,
    /// each refined by Newton on the closed-form eq. (12) (not on the determinant of `dde`).
    fn independent_roots(p: &Params, nodes: usize) -> Vec<Complex64> {
        let lin = Linearization::new(p).unwrap();
        let a = generator_matrix(&lin.linear_dde(), nodes, Discretisation::Full);
        let eigs = dense_eigenvalues(a.as_ref(), Eigensolver::Faer).unwrap();
        let mut roots: Vec<Complex64> = Vec::new();
        for e in eigs.into_iter().filter(|e| e.im >= 0.0) {
            let mut s = e;
            let mut ok = false;
            for _ in 0..60 {
                let step = lin.characteristic(s) / lin.characteristic_derivative(s);
                s -= step;
                if !(s.re.is_finite() && s.im.is_finite()) {
                    break;
                }
                if step.norm() <= 1e-14 * s.norm().max(1.0) {
                    ok = true;
                    break;
                }
            }
            let rel = lin.characteristic(s).norm() / lin.characteristic_scale(s);
            if ok && rel <= 1e-10 {
                let mut s = if s.im < 0.0 { s.conj() } else { s };
                if s.im.abs() <= 1e-10 * s.norm().max(1.0) {
                    s.im = 0.0;
                }
                if !roots
                    .iter()
                    .any(|r| (r - s).norm() <= 1e-8 * s.norm().max(1.0))
                {
                    roots.push(s);
                }
            }
        }
        roots.sort_by(|a, b| b.re.total_cmp(&a.re));
        roots
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(
            if std::env::var_os("STICKSLIP_SLOW").is_some() { 1000 } else { 64 }
        ))]
        /// Rightmost roots agree with the independent route to 1e-10 for t1 ≤ 4 (64 cases,
        /// 1000 with `STICKSLIP_SLOW=1`).
        #[test]
        fn rightmost_roots_agree_with_an_independent_route(p in params_strategy()) {
            let ps = point_stability(&p, &SpectralOptions::default()).unwrap();
            let ind = independent_roots(&p, 2 * ps.nodes.max(8) + 16);
            prop_assert!(!ind.is_empty());
            let s = ps.roots[0];
            // the independent rightmost root, and ours among the independent ones
            prop_assert!((s.re - ind[0].re).abs() <= 1e-10, "ours {s}, independent {}", ind[0]);
            for r in &ps.roots {
                let d = ind.iter().map(|q| (q - r).norm()).fold(f64::INFINITY, f64::min);
                prop_assert!(d <= 1e-10 * r.norm().max(1.0), "root {r} off by {d}; {ind:?}");
            }
            let unstable: usize = ind.iter().filter(|q| q.re > 0.0)
                .map(|q| if q.im == 0.0 { 1 } else { 2 }).sum();
            prop_assert_eq!(ps.n_unstable, unstable);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(
            if std::env::var_os("STICKSLIP_SLOW").is_some() { 400 } else { 24 }
        ))]
        /// Long delays, t1 ∈ [4, 10], where the coarse levels resolve only |s| ≤ N / t1 and a
        /// rightmost pair at a higher frequency can lie beyond that disc: the two reported
        /// roots and the unstable count agree with the independent route at N = 64.
        #[test]
        fn rightmost_roots_agree_at_long_delays(p in params_strategy(), t1 in 4.0..10.0f64) {
            let p = Params { t1, ..p };
            let ps = point_stability(&p, &SpectralOptions::default()).unwrap();
            let ind = independent_roots(&p, 64.max(2 * ps.nodes + 16));
            prop_assert!(ind.len() >= 2);
            for (k, r) in ps.roots.iter().take(2).enumerate() {
                prop_assert!((r - ind[k]).norm() <= 1e-9 * r.norm().max(1.0),
                    "root {k}: ours {r}, independent {}; N = {}; {ind:?}", ind[k], ps.nodes);
            }
            let unstable: usize = ind.iter().filter(|q| q.re > 0.0)
                .map(|q| if q.im == 0.0 { 1 } else { 2 }).sum();
            prop_assert_eq!(ps.n_unstable, unstable);
        }
    }

    /// A random point of the sweep box with t1 = 9.35 whose rightmost pair, −0.0331 ±
    /// 1.2366i, lies outside the disc the first level (N = 8) resolves, |s| t1 ≤ 8: that level
    /// settles on −0.0340 ± 0.6251i, and only the check that no root right of it lies beyond
    /// the disc (argument principle) finds the pair. The independent route (a full generator
    /// at N = 80, Newton on eq. (12)) gives the roots.
    #[test]
    fn a_rightmost_pair_beyond_the_coarse_disc_is_found() {
        let p = Params {
            kc1: 6.741648164267271,
            t1: 9.347376663775245,
            vb: 0.07194970513439065,
            n0: 2.9774214618319386,
            xi: 0.10372078494859466,
            sigma0: 499.60770843546345,
            sigma1: 0.0,
            sigma2: 0.6397905574684127,
            mu_s: 0.6038766423215287,
            mu_k: 0.27992811747894736,
            vs: 0.013241978103232466,
        };
        let ind = independent_roots(&p, 80);
        assert!((ind[0].re + 0.0331).abs() < 1e-4 && (ind[0].im - 1.2366).abs() < 1e-4);
        let ps = point_stability(&p, &SpectralOptions::default()).unwrap();
        for (k, r) in ps.roots.iter().take(2).enumerate() {
            assert!(
                (r - ind[k]).norm() <= 1e-9,
                "root {k}: {r} against {}",
                ind[k]
            );
        }
        // the coarse level alone sees the slower pair first
        let coarse = SpectralOptions {
            nodes: Some(8),
            ..SpectralOptions::default()
        };
        let c = point_stability(&p, &coarse).unwrap();
        assert!((c.roots[0].im - 0.6251).abs() < 1e-3, "{c:?}");
    }

    /// A random point of the sweep box with a long delay, whose third root pair lies just
    /// right of the axis (2.8e-5 + 0.9956i): the coarsest level (N = 8) puts its eigenvalue
    /// at −3.0e-5 + 0.9955i, left of the axis, and the count must still include it. The
    /// independent route (a larger full generator, Newton on eq. (12)) gives the count.
    #[test]
    fn an_unstable_pair_just_right_of_the_axis_is_counted() {
        let p = Params {
            kc1: -14.61506354805119,
            t1: 6.416492658847624,
            vb: 0.6787861546352015,
            n0: 2.6762792690404518,
            xi: 0.07865100881999379,
            sigma0: 24.7640280076027,
            sigma1: 3.299284857882435,
            sigma2: 0.0014026101430601235,
            mu_s: 0.29463710645058616,
            mu_k: 0.1033543528111153,
            vs: 0.1981133764185008,
        };
        let ind = independent_roots(&p, 120);
        let unstable: usize = ind
            .iter()
            .filter(|q| q.re > 0.0)
            .map(|q| if q.im == 0.0 { 1 } else { 2 })
            .sum();
        assert_eq!(unstable, 4, "{ind:?}");
        let near_axis = ind
            .iter()
            .find(|q| q.re > 0.0 && q.re < 1e-4)
            .expect("the pair just right of the axis");
        assert!((near_axis.im - 0.99564).abs() < 1e-4, "{near_axis}");
        let ps = point_stability(&p, &SpectralOptions::default()).unwrap();
        assert_eq!(ps.n_unstable, unstable, "{ps:?}");
        // and at the coarsest level alone
        let coarse = SpectralOptions {
            nodes: Some(8),
            ..SpectralOptions::default()
        };
        assert_eq!(point_stability(&p, &coarse).unwrap().n_unstable, unstable);
    }

    #[test]
    fn lower_and_upper_critical_velocities_without_control() {
        // kc1 = 0: the Hopf condition is Routh–Hurwitz α1 α2 = a0 with ω² = α1
        let p = Params::paper();
        let cv = critical_velocities(&p, &CriticalVelocityOptions::default()).unwrap();
        assert_eq!(cv.len(), 2, "{cv:?}");
        let (lo, hi) = (cv[0], cv[1]);
        assert!(lo.vb_crit > 0.001 && lo.vb_crit < 0.01, "{lo:?}");
        assert!(hi.vb_crit > lo.vb_crit, "{hi:?}");
        assert_eq!(lo.crossing, Crossing::Destabilising);
        assert_eq!(hi.crossing, Crossing::Stabilising);
        for c in cv {
            let q = Params { vb: c.vb_crit, ..p };
            let k = Linearization::new(&q).unwrap().coefficients();
            let rh = k.alpha1 * k.alpha2 - k.a0;
            // |d(α1α2 − a0)/dvb| · 1e-10 bounds the residual of a vb accurate to 1e-10
            let h = 1e-6 * c.vb_crit;
            let kp = Linearization::new(&Params {
                vb: c.vb_crit + h,
                ..p
            })
            .unwrap()
            .coefficients();
            let slope = ((kp.alpha1 * kp.alpha2 - kp.a0) - rh).abs() / h;
            assert!(
                rh.abs() <= 2e-10 * slope + 1e-12 * k.a0,
                "{c:?}: α1α2 − a0 = {rh}, slope {slope}"
            );
            assert!(
                (c.omega * c.omega - k.alpha1).abs() <= 1e-8 * k.alpha1.abs(),
                "{c:?}"
            );
        }
    }

    #[test]
    fn critical_velocities_lie_on_closed_form_hopf_curves() {
        let p = Params {
            kc1: 2.0,
            ..Params::paper()
        };
        let cv = critical_velocities(&p, &CriticalVelocityOptions::default()).unwrap();
        assert!(!cv.is_empty());
        for c in cv {
            let q = Params { vb: c.vb_crit, ..p };
            let k = Linearization::new(&q).unwrap().coefficients();
            let h = hopf_point(&k, c.omega).expect("a Hopf point");
            assert!(
                (h.kc1 - p.kc1).abs() <= 1e-7,
                "{c:?}: closed-form kc1 {}",
                h.kc1
            );
            let t = h
                .delays_up_to(10.0)
                .map(|(_, t)| (t - p.t1).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(t <= 1e-7, "{c:?}: no branch at t1 (off by {t})");
        }
    }

    #[test]
    fn hopf_curve_pieces_are_continuous_and_finely_sampled() {
        // Fig. 2 (a) at vb = 0.18 and vb = 0.5: several branches, pieces ending at the pole and
        // at kc1 = 0, and t1 ∝ 1/ω running fast at small ω
        let mut pieces = 0;
        for vb in [0.18, 0.5] {
            let p = Params {
                vb,
                sigma2: 0.05,
                ..Params::paper()
            };
            let opts = HopfCurveOptions {
                samples: 60,
                ..HopfCurveOptions::default()
            };
            let pts = hopf_curves(&p, &opts).unwrap();
            let max_gap = 2.0 / opts.samples as f64;
            for w in pts.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                if (a.branch, a.piece) != (b.branch, b.piece) {
                    pieces += 1;
                    continue;
                }
                assert!(b.omega > a.omega, "{a:?} {b:?}: not in ω order");
                let gap = ((a.t1 - b.t1) / opts.t1_max).hypot((a.kc1 - b.kc1) / opts.kc1_max);
                assert!(gap <= max_gap, "vb {vb}: gap {gap} between {a:?} and {b:?}");
            }
            pieces_keep_the_sign_of_kc1(&pts);
        }
        assert!(pieces >= 1, "expected more than one piece");
    }

    /// kc1 keeps its sign on a piece: a piece ends where kc1 passes 0 or ±∞.
    fn pieces_keep_the_sign_of_kc1(pts: &[HopfCurvePoint]) {
        for w in pts.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if (a.branch, a.piece) == (b.branch, b.piece) {
                assert!(a.kc1 * b.kc1 >= 0.0, "{a:?} {b:?}");
            }
        }
    }

    /// A coarse scan (samples = 50) of a random point of the sweep box whose curve runs close
    /// to the pole of the gain at the box's edge: the scan points on the pole's two sides
    /// must not be joined into one piece (they were, from ω 0.986 and kc1 = −2.43 to ω 1.107
    /// and kc1 = +1.45, and the piece's run out to kc1 = −30 at t1 = 0.0375 was lost).
    #[test]
    fn hopf_curve_pieces_do_not_cross_the_pole() {
        let p = Params {
            vb: 0.5800773029558888,
            n0: 1.510217867962418,
            xi: 0.05772064319559319,
            sigma0: 14813.158741025447,
            sigma1: 25.744441013568515,
            sigma2: 0.0,
            mu_s: 0.35177846862012496,
            mu_k: 0.10259660176518033,
            vs: 0.13337762408367396,
            ..Params::paper()
        };
        let opts = HopfCurveOptions {
            t1_max: 4.0,
            kc1_max: 30.0,
            samples: 50,
            ..HopfCurveOptions::default()
        };
        let pts = hopf_curves(&p, &opts).unwrap();
        pieces_keep_the_sign_of_kc1(&pts);
        // the first piece of branch 0 reaches kc1 = −30 (at t1 ≈ 0.0375)
        let reach = pts
            .iter()
            .filter(|q| q.branch == 0 && q.kc1 < 0.0)
            .map(|q| q.kc1)
            .fold(0.0, f64::min);
        assert!((reach + 30.0).abs() < 1e-6, "{reach}");
    }

    /// Nearly critical uncontrolled systems: the curve pieces at small gains lie in a band of ω
    /// narrower than the scan (random point of the sweep box: ω ∈ [1.005657, 1.006387], kc1
    /// from 0.18 down to 0.0055, on the stability boundary; the paper's parameters at
    /// vb = 0.2106, 3e-5 above the upper critical velocity: the whole negative-gain piece).
    /// Both were missed at samples = 200 (and 1000) and found at 5000.
    #[test]
    fn hopf_curve_pieces_near_a_nearly_critical_root_are_found() {
        let near = Params {
            vb: 0.40136407761106524,
            n0: 1.048945522016606,
            xi: 0.13780076486562112,
            sigma0: 872.496910346526,
            sigma1: 25.803429277393935,
            sigma2: 0.10217777689330661,
            mu_s: 0.4582883582299791,
            mu_k: 0.10101585774825186,
            vs: 0.25395188087326487,
            ..Params::paper()
        };
        let opts = HopfCurveOptions {
            t1_max: 2.0,
            kc1_max: 20.0,
            samples: 200,
            ..HopfCurveOptions::default()
        };
        let pts = hopf_curves(&near, &opts).unwrap();
        let band: Vec<_> = pts
            .iter()
            .filter(|q| (1.0056..=1.0064).contains(&q.omega) && q.branch == 0)
            .collect();
        assert!(band.len() >= 10, "{} points in the band", band.len());
        assert!(band.iter().any(|q| q.kc1 < 0.01 && q.on_boundary));
        let paper = Params {
            vb: 0.2106,
            ..Params::paper()
        };
        let opts = HopfCurveOptions {
            t1_max: 3.0,
            ..opts
        };
        let pts = hopf_curves(&paper, &opts).unwrap();
        let most_negative = pts.iter().map(|q| q.kc1).fold(0.0, f64::min);
        assert!((most_negative + 20.0).abs() < 1e-6, "{most_negative}");
    }

    /// Every piece of every Hopf curve ends on the box (`|kc1| = kc1_max`, `t1 = t1_max`) or
    /// where the curve itself ends inside it (`kc1` passing 0, `t1` reaching 0): at its first
    /// and at its last point. On the first point below, a random point of the sweep box, a
    /// piece runs into the pole of the gain (kc1 from −0.36 to −15 over 7e-3 in ω): its last
    /// sample must be the refined end itself, one ulp past it kc1 is out of the box.
    #[test]
    fn hopf_curve_pieces_end_on_the_box() {
        let random = Params {
            vb: 0.006937208617126054,
            n0: 0.9567056542009011,
            xi: 0.0476391410080077,
            sigma0: 14558.861074464614,
            sigma1: 5.509473711085967,
            sigma2: 0.026970074472866448,
            mu_s: 0.2737477622908723,
            mu_k: 0.11486556200863897,
            vs: 0.1740726976196497,
            ..Params::paper()
        };
        let seed312 = Params {
            vb: 0.084277,
            n0: 1.72809,
            xi: 0.098626,
            sigma0: 4009.70,
            sigma1: 4.14680,
            sigma2: 0.059723,
            mu_s: 0.340504,
            mu_k: 0.053405,
            vs: 0.170541,
            ..Params::paper()
        };
        let cases = [
            (random, 10.0, 15.0, 100),
            (random, 3.0, 20.0, 200),
            (seed312, 3.0, 20.0, 200),
            (
                Params {
                    vb: 0.18,
                    sigma2: 0.05,
                    ..Params::paper()
                },
                3.0,
                20.0,
                60,
            ),
            (
                Params {
                    vb: 0.5,
                    ..Params::paper()
                },
                10.0,
                40.0,
                50,
            ),
        ];
        for (p, t1_max, kc1_max, samples) in cases {
            let opts = HopfCurveOptions {
                t1_max,
                kc1_max,
                samples,
                ..HopfCurveOptions::default()
            };
            let pts = hopf_curves(&p, &opts).unwrap();
            let on_edge = |q: &HopfCurvePoint| {
                (q.kc1.abs() - kc1_max).abs() <= 1e-6 * kc1_max
                    || (q.t1 - t1_max).abs() <= 1e-6 * t1_max
                    || q.kc1.abs() <= 1e-6 * kc1_max
                    || q.t1 <= 1e-6 * t1_max
            };
            let mut ends = 0;
            for (i, q) in pts.iter().enumerate() {
                let first = i == 0 || (pts[i - 1].branch, pts[i - 1].piece) != (q.branch, q.piece);
                let last = i + 1 == pts.len()
                    || (pts[i + 1].branch, pts[i + 1].piece) != (q.branch, q.piece);
                if first || last {
                    ends += 1;
                    assert!(
                        on_edge(q),
                        "{p:?} {opts:?}: a piece ends inside the box at {q:?}"
                    );
                }
            }
            assert!(ends >= 2);
        }
    }

    #[test]
    fn hopf_curve_points_are_spectral_roots_and_match_the_velocity_solver() {
        let p = Params::paper();
        let opts = HopfCurveOptions {
            samples: 40,
            t1_max: 10.0,
            kc1_max: 40.0,
            ..HopfCurveOptions::default()
        };
        let pts = hopf_curves(&p, &opts).unwrap();
        assert!(pts.iter().any(|q| q.on_boundary), "no boundary point");
        assert!(
            pts.iter().any(|q| !q.on_boundary),
            "every point on the boundary?"
        );
        let mut ws = ChartWorkspace::new();
        for q in &pts {
            assert!(q.t1 > 0.0 && q.t1 <= opts.t1_max && q.kc1.abs() <= opts.kc1_max);
            let ps = point_stability_with(
                &Params {
                    kc1: q.kc1,
                    t1: q.t1,
                    ..p
                },
                &SpectralOptions::default(),
                &mut ws,
            )
            .unwrap();
            if q.on_boundary {
                // the rightmost root is iω, and nothing is unstable beyond rounding
                let s = ps.roots[0];
                assert!(
                    (s - Complex64::new(0.0, q.omega)).norm() <= 1e-8,
                    "{q:?}: {s}"
                );
            }
        }
        // the velocity solver, started from a boundary point's (kc1, t1), finds vb = 0.18 there
        let q = pts
            .iter()
            .find(|q| q.on_boundary && q.kc1.abs() > 0.5)
            .expect("a boundary point");
        let cv = critical_velocities(
            &Params {
                kc1: q.kc1,
                t1: q.t1,
                ..p
            },
            &CriticalVelocityOptions {
                vb_min: 0.05,
                vb_max: 0.5,
                ..CriticalVelocityOptions::default()
            },
        )
        .unwrap();
        let hit = cv
            .iter()
            .find(|c| (c.vb_crit - p.vb).abs() < 1e-3)
            .expect("vb = 0.18 found");
        assert!((hit.vb_crit - p.vb).abs() <= 1e-8, "{hit:?}");
        assert!((hit.omega - q.omega).abs() <= 1e-8, "{hit:?} vs {q:?}");
    }

    #[test]
    fn zero_delay_is_the_uncontrolled_system() {
        let p = Params {
            kc1: 5.0,
            t1: 0.0,
            ..Params::paper()
        };
        let ps = point_stability(&p, &SpectralOptions::default()).unwrap();
        assert_eq!(ps.nodes, 0);
        let lin = Linearization::new(&p).unwrap();
        for s in ps.roots {
            assert!(lin.characteristic(s).norm() <= 1e-12 * lin.characteristic_scale(s));
        }
    }

    #[test]
    fn options_are_validated() {
        let p = Params::paper();
        let e = hopf_curves(
            &p,
            &HopfCurveOptions {
                t1_max: -1.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(
            e,
            ChartError::InvalidOption { name: "t1_max", .. }
        ));
        let e = critical_velocities(
            &p,
            &CriticalVelocityOptions {
                vb_min: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(
            e,
            ChartError::InvalidOption { name: "vb_min", .. }
        ));
        let e = point_stability(
            &p,
            &SpectralOptions {
                tol: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, ChartError::InvalidOption { name: "tol", .. }));
    }
}
