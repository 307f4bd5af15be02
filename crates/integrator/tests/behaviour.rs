//! Stiffness switching, failures as values, bounded history, decay rates against the
//! Lambert-W root, and work statistics (snapshotted so that a change of work shows).

mod common;

use common::scalar;
use dde::{DelaySystem, LinearDde, Matrix, Status};
use integrator::{InitialFunction, Integrator, Method, Options, Problem, solve};
use num_complex_free::lambert_rightmost;

/// Rightmost root of `λ + b e^{−λτ} = 0` by Newton from the principal Lambert-W start
/// `λ = W0(−bτ)/τ` (for bτ > 1/e the root is complex; Newton on the complex equation).
mod num_complex_free {
    pub fn lambert_rightmost(b: f64, tau: f64) -> (f64, f64) {
        // start: asymptotic guess for W0 of a negative argument below −1/e, refined by Newton
        let (mut re, mut im) = (-0.3, 1.3);
        for _ in 0..100 {
            // F = λ + b e^{−λτ}, F' = 1 − bτ e^{−λτ}
            let e = (-re * tau).exp();
            let (c, s) = ((im * tau).cos(), (im * tau).sin());
            let (er, ei) = (e * c, -e * s);
            let (fr, fi) = (re + b * er, im + b * ei);
            let (dr, di) = (1.0 - b * tau * er, -b * tau * ei);
            let den = dr * dr + di * di;
            let (qr, qi) = ((fr * dr + fi * di) / den, (fi * dr - fr * di) / den);
            re -= qr;
            im -= qi;
            if qr.abs() + qi.abs() < 1e-15 {
                break;
            }
        }
        (re, im)
    }
}

#[test]
fn lambert_w_reference_is_a_root() {
    // W0(−1) = −0.318131505204764 + 1.337235701430689 i (x' = −x(t − 1))
    let (re, im) = lambert_rightmost(1.0, 1.0);
    assert!((re + 0.318131505204764).abs() < 1e-12, "{re}");
    assert!((im - 1.337235701430689).abs() < 1e-12, "{im}");
}

/// Peaks of x (dense output, refined by bisection on the slope) give the envelope
/// `e^{Re λ t}`; its fitted rate matches the rightmost root within 1 %.
#[test]
fn decay_rate_matches_the_rightmost_root() {
    for (b, tau) in [(1.0, 1.0), (0.6, 2.0)] {
        let (re, _) = lambert_rightmost(b, tau);
        let sys =
            LinearDde::new(Matrix::zeros(1), vec![(tau, Matrix::from_rows(&[&[-b]]))]).unwrap();
        for method in [
            Method::Explicit,
            Method::Rosenbrock,
            Method::Explicit8,
            Method::Radau,
        ] {
            let o = Options {
                method,
                rtol: 1e-10,
                atol: 1e-14,
                ..Options::default()
            };
            let mut it =
                Integrator::new(sys.clone(), 0.0, InitialFunction::Constant(vec![1e-3]), o);
            let mut peaks: Vec<(f64, f64)> = Vec::new();
            it.advance_to(60.0, &mut |s| {
                if s.t_prev < 15.0 || !(s.slope(s.t_prev, 0) > 0.0 && s.slope(s.t, 0) <= 0.0) {
                    return;
                }
                let (mut a, mut c) = (s.t_prev, s.t);
                for _ in 0..60 {
                    let m = 0.5 * (a + c);
                    if s.slope(m, 0) > 0.0 { a = m } else { c = m }
                }
                peaks.push((a, s.value(a, 0).ln()));
            });
            assert!(it.status().is_ok());
            assert!(peaks.len() >= 4, "{peaks:?}");
            let n = peaks.len() as f64;
            let (mx, my) = peaks
                .iter()
                .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
            let num: f64 = peaks.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let den: f64 = peaks.iter().map(|p| (p.0 - mx).powi(2)).sum();
            let rate = num / den;
            assert!(
                ((rate - re) / re).abs() < 0.01,
                "b {b} τ {tau} {method:?}: {rate} vs {re}"
            );
        }
    }
}

/// A stiff linear DDE: x1' = −k x1 + x2(t − 1), x2' = −x2(t − 1).
fn stiff(k: f64) -> LinearDde {
    LinearDde::new(
        Matrix::from_rows(&[&[-k, 0.0], &[0.0, 0.0]]),
        vec![(1.0, Matrix::from_rows(&[&[0.0, 1.0], &[0.0, -1.0]]))],
    )
    .unwrap()
}

#[test]
fn auto_switches_to_rodas4_when_stiff_and_saves_work() {
    for (auto, explicit) in [
        (Method::Auto, Method::Explicit),
        (Method::Auto8, Method::Explicit8),
    ] {
        auto_against_explicit(auto, explicit);
    }
}

fn auto_against_explicit(auto: Method, explicit: Method) {
    let p = Problem::new(
        stiff(1e4),
        0.0,
        20.0,
        InitialFunction::Constant(vec![0.0, 1.0]),
    );
    let with = |method| Options {
        method,
        ..Options::default()
    };
    let (auto, expl) = (solve(&p, &with(auto)), solve(&p, &with(explicit)));
    assert!(auto.status.is_ok() && expl.status.is_ok());
    assert!(
        auto.method_used.contains("rosenbrock"),
        "{}",
        auto.method_used
    );
    assert!(
        expl.method_used.starts_with("explicit"),
        "{}",
        expl.method_used
    );
    assert!(!expl.method_used.contains("rosenbrock"));
    assert!(
        auto.stats.rhs_evals * 5 < expl.stats.rhs_evals,
        "{:?} vs {:?}",
        auto.stats,
        expl.stats
    );
    let tight = solve(
        &p,
        &Options {
            method: Method::Rosenbrock,
            rtol: 1e-11,
            atol: 1e-13,
            ..Options::default()
        },
    );
    for i in 0..2 {
        assert!(
            (auto.y[i] - tight.y[i]).abs() < 1e-5,
            "{:?} vs {:?}",
            auto.y,
            tight.y
        );
    }
}

#[test]
fn failures_are_values() {
    let p = Problem::new(
        scalar(1.0),
        0.0,
        100.0,
        InitialFunction::Constant(vec![1.0]),
    );
    let s = solve(
        &p,
        &Options {
            max_steps: 10,
            ..Options::default()
        },
    );
    assert!(
        matches!(s.status, Status::MaxSteps { max_steps: 10, .. }),
        "{}",
        s.status
    );
    assert!(s.t < 100.0);
    // x' = 30 x(t − 0.1) grows like e^{10.4 t}: before t = 100 it overflows.
    let p = Problem::new(
        scalar(-30.0),
        0.0,
        100.0,
        InitialFunction::Constant(vec![1.0]),
    );
    let p = Problem {
        system: LinearDde::new(Matrix::zeros(1), vec![(0.1, Matrix::from_rows(&[&[30.0]]))])
            .unwrap(),
        ..p
    };
    for method in [Method::Auto, Method::Explicit8, Method::Auto8] {
        let s = solve(
            &p,
            &Options {
                method,
                ..Options::default()
            },
        );
        assert!(
            matches!(
                s.status,
                Status::NotFinite { .. } | Status::StepTooSmall { .. }
            ),
            "{method:?}: {}",
            s.status
        );
    }
    let p = Problem::new(
        scalar(1.0),
        0.0,
        1.0,
        InitialFunction::Constant(vec![f64::NAN]),
    );
    assert!(matches!(solve(&p, &Options::default()).status, Status::NotFinite { t } if t == 0.0));
    let mut it = Integrator::new(
        scalar(1.0),
        0.0,
        InitialFunction::Constant(vec![1.0]),
        Options::default(),
    );
    assert!(matches!(
        it.advance_to(f64::NAN, &mut |_| {}),
        Status::NoConvergence { .. }
    ));
}

#[test]
fn history_memory_is_bounded_by_the_delay() {
    for method in [Method::Auto, Method::Explicit8] {
        let mut it = Integrator::new(
            scalar(0.5),
            0.0,
            InitialFunction::Constant(vec![1.0]),
            Options {
                h_max: 0.01,
                method,
                ..Options::default()
            },
        );
        it.advance_to(200.0, &mut |_| {});
        assert!(it.status().is_ok());
        assert!(it.stats().steps >= 20_000);
        // τ = 1 and h = 0.01: about 100 steps, never O(t)
        assert!(it.history_len() <= 102, "{method:?}: {}", it.history_len());
    }
}

#[test]
fn work_statistics() {
    let mut snap = String::new();
    let p = Problem::new(scalar(1.0), 0.0, 10.0, InitialFunction::Constant(vec![1.0]));
    for m in [
        Method::Explicit,
        Method::Rosenbrock,
        Method::Explicit8,
        Method::Radau,
    ] {
        let s = solve(
            &p,
            &Options {
                method: m,
                ..Options::default()
            },
        );
        snap += &format!("x' = -x(t-1), {m:?}: {:?}\n", s.stats);
    }
    let p = Problem::new(
        stiff(1e4),
        0.0,
        20.0,
        InitialFunction::Constant(vec![0.0, 1.0]),
    );
    let s = solve(
        &p,
        &Options {
            method: Method::Auto,
            ..Options::default()
        },
    );
    snap += &format!("stiff k = 1e4, Auto ({}): {:?}\n", s.method_used, s.stats);
    let s = solve(
        &p,
        &Options {
            method: Method::Auto8,
            ..Options::default()
        },
    );
    snap += &format!("stiff k = 1e4, Auto8 ({}): {:?}\n", s.method_used, s.stats);
    let s = solve(
        &p,
        &Options {
            method: Method::Radau,
            ..Options::default()
        },
    );
    snap += &format!("stiff k = 1e4, Radau ({}): {:?}\n", s.method_used, s.stats);
    insta::assert_snapshot!(snap);
}

/// Stops and switches closer than the smallest resolvable step are reached, not failures.
#[test]
fn nearly_coincident_stops_are_reached() {
    let mut it = Integrator::new(
        scalar(1.0),
        0.0,
        InitialFunction::Constant(vec![1.0]),
        Options::default(),
    );
    assert!(it.advance_to(1.0, &mut |_| {}).is_ok());
    it.set_system(scalar(2.0));
    assert!(it.advance_to(1.0 + 1e-15, &mut |_| {}).is_ok());
    it.set_system(scalar(1.0));
    // the propagated breakpoints of the two switches (2, 2 + 1e-15, …) nearly coincide
    assert!(it.advance_to(5.0, &mut |_| {}).is_ok(), "{}", it.status());
    assert_eq!(it.time(), 5.0);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Three independent methods agree on random scalar DDEs x' = a x + b x(t − τ) with a
        /// non-constant history, at tight tolerances, to a tolerance-scaled bound.
        #[test]
        fn dormand_prince_rodas4_and_dop853_agree(
            a in -2.0..0.5f64, b in -2.0..2.0f64, tau in 0.2..2.0f64, w in 0.5..3.0f64,
        ) {
            let sys = LinearDde::new(Matrix::from_rows(&[&[a]]), vec![(tau, Matrix::from_rows(&[&[b]]))]).unwrap();
            let history = InitialFunction::Function(std::sync::Arc::new(move |t: f64, x: &mut [f64]| x[0] = (w * t).cos()));
            let mut p = Problem::new(sys, 0.0, 5.0, history);
            p.output_interval = Some(0.25);
            let tight = |m| Options { method: m, rtol: 1e-10, atol: 1e-12, ..Options::default() };
            let e = solve(&p, &tight(Method::Explicit));
            let r = solve(&p, &tight(Method::Rosenbrock));
            let e8 = solve(&p, &tight(Method::Explicit8));
            let ra = solve(&p, &tight(Method::Radau));
            prop_assert!(e.status.is_ok() && r.status.is_ok() && e8.status.is_ok() && ra.status.is_ok());
            prop_assert_eq!(e.times.len(), r.times.len());
            prop_assert_eq!(e.times.len(), e8.times.len());
            prop_assert_eq!(e.times.len(), ra.times.len());
            let scale = e.states.iter().map(|x| x[0].abs()).fold(1.0, f64::max);
            for (((x, y), z), w) in e.states.iter().zip(&r.states).zip(&e8.states).zip(&ra.states) {
                prop_assert!((x[0] - y[0]).abs() <= 1e-7 * scale, "{} vs {}", x[0], y[0]);
                prop_assert!((x[0] - z[0]).abs() <= 1e-7 * scale, "{} vs {}", x[0], z[0]);
                prop_assert!((x[0] - w[0]).abs() <= 1e-7 * scale, "radau {} vs {}", x[0], w[0]);
            }
        }

        /// Radau with steps longer than the delays (its stages take the delayed values inside
        /// the step from the step's own polynomial) against DOP853, whose steps stay below
        /// the smallest delay: random two-dimensional DDEs with two small delays,
        /// x' = A x + B1 x(t − τ1) + B2 x(t − τ2), only x_0 entering delayed.
        #[test]
        fn radau_past_small_delays_agrees_with_dop853(
            a in proptest::array::uniform4(-1.5..0.5f64),
            b1 in proptest::array::uniform2(-1.5..1.5f64),
            b2 in proptest::array::uniform2(-1.5..1.5f64),
            tau1 in 0.004..0.05f64, tau2 in 0.004..0.05f64, w in 0.5..3.0f64,
        ) {
            let m = |r: [f64; 4]| Matrix::from_rows(&[&[r[0], r[1]], &[r[2], r[3]]]);
            let sys = LinearDde::new(
                m(a),
                vec![(tau1, m([b1[0], 0.0, b1[1], 0.0])), (tau2, m([b2[0], 0.0, b2[1], 0.0]))],
            ).unwrap();
            let history = InitialFunction::Function(std::sync::Arc::new(move |t: f64, x: &mut [f64]| {
                x[0] = (w * t).cos();
                x[1] = (w * t).sin();
            }));
            let mut p = Problem::new(sys, 0.0, 5.0, history);
            p.output_interval = Some(0.25);
            let tight = |m| Options { method: m, rtol: 1e-10, atol: 1e-12, ..Options::default() };
            let e8 = solve(&p, &tight(Method::Explicit8));
            // at 1e-6 the previous step's polynomial extrapolated into the step would be off
            // by about 1e-3 (radau_steps_longer_than_the_delay_are_accurate)
            let ra = solve(&p, &Options { method: Method::Radau, rtol: 1e-6, atol: 1e-6, ..Options::default() });
            prop_assert!(e8.status.is_ok() && ra.status.is_ok());
            prop_assert_eq!(e8.times.len(), ra.times.len());
            // fewer steps than 5/τ_min: some of them go past the smaller delay
            prop_assert!((ra.stats.steps as f64) < 5.0 / tau1.min(tau2), "{:?}", ra.stats);
            // the global error of a run at rtol = atol = 1e-6 over 5 time units: a few times the
            // tolerance (1.5e-6 seen on a random system), far below the 1e-3 of extrapolation
            let scale = e8.states.iter().flatten().map(|v| v.abs()).fold(1.0, f64::max);
            for (x, y) in e8.states.iter().zip(&ra.states) {
                for i in 0..2 {
                    prop_assert!((x[i] - y[i]).abs() <= 5e-6 * scale, "{} vs {}", x[i], y[i]);
                }
            }
        }
    }
}

/// The code specialised for small dimensions (Rodas4 with d fixed at compile time for d ≤ 3)
/// and the generic code (any d) compute the same thing: a 3-dimensional DDE with a stiff-ish
/// mode and the 6-dimensional system of two uncoupled copies of it (generic path) agree to
/// within the tolerance, for every method.
#[test]
fn fixed_dimension_and_generic_steppers_agree() {
    let a: [[f64; 3]; 3] = [[0.0, 1.0, 0.0], [-1.0, -0.1, 0.5], [0.3, 0.0, -50.0]];
    let b: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.0, 0.2, 0.0]];
    let block = |m: &[[f64; 3]; 3], copies: usize| {
        let n = 3 * copies;
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i / 3 == j / 3 { m[i % 3][j % 3] } else { 0.0 })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        Matrix::from_rows(&refs)
    };
    let system =
        |copies| LinearDde::new(block(&a, copies), vec![(0.75, block(&b, copies))]).unwrap();
    let x0 = [1.0, 0.0, 0.5];
    let tol = 1e-8;
    for method in [
        Method::Explicit,
        Method::Rosenbrock,
        Method::Auto,
        Method::Radau,
    ] {
        let opts = Options {
            rtol: tol,
            atol: tol,
            method,
            ..Options::default()
        };
        let small = solve(
            &Problem::new(system(1), 0.0, 20.0, InitialFunction::Constant(x0.to_vec())),
            &opts,
        );
        let x0_big: Vec<f64> = x0.iter().chain(&x0).copied().collect();
        let big = solve(
            &Problem::new(system(2), 0.0, 20.0, InitialFunction::Constant(x0_big)),
            &opts,
        );
        assert!(small.status.is_ok() && big.status.is_ok(), "{method:?}");
        for copy in 0..2 {
            for i in 0..3 {
                let (s, g) = (small.y[i], big.y[3 * copy + i]);
                assert!(
                    (s - g).abs() <= 10.0 * tol * s.abs().max(1.0),
                    "{method:?} component {i}: {s} vs {g}"
                );
            }
        }
    }
}

/// `x' = −x(t − 1) + |t − k|` with the switching function `t − k`: for kinks anywhere in
/// the last tenth before the breakpoint t = 1 (where the step to the breakpoint would be
/// stretched), Radau and the explicit methods land on the kink and go on, rather than
/// retrying the same trial until the step budget runs out.
#[test]
fn kinks_just_before_a_breakpoint_are_landed_on() {
    #[derive(Clone)]
    struct KinkAt(f64);
    impl DelaySystem for KinkAt {
        fn dim(&self) -> usize {
            1
        }
        fn delays(&self) -> &[f64] {
            &[1.0]
        }
        fn rhs(&self, t: f64, _x: &[f64], xd: &[f64], dx: &mut [f64]) {
            dx[0] = -xd[0] + (t - self.0).abs();
        }
        fn jacobians(&self, _t: f64, _x: &[f64], _xd: &[f64], jx: &mut [f64], jd: &mut [f64]) {
            jx[0] = 0.0;
            jd[0] = -1.0;
        }
        fn switching(&self, t: f64, _x: &[f64]) -> Option<f64> {
            Some(t - self.0)
        }
    }
    for (method, i) in [Method::Radau, Method::Explicit, Method::Explicit8]
        .into_iter()
        .flat_map(|m| (0..100).map(move |i| (m, i)))
    {
        let k = 0.9 + 0.001 * i as f64;
        let o = Options {
            method,
            max_steps: 5000,
            ..Options::default()
        };
        let mut it = Integrator::new(KinkAt(k), 0.0, InitialFunction::Constant(vec![1.0]), o);
        // on [0, 1] x' = −1 + |t − k|, so x(1) = (k² + (1 − k)²)/2 (t = 1 is a breakpoint:
        // a step ends there)
        let mut x1 = f64::NAN;
        let st = it.advance_to(3.0, &mut |s| {
            if s.t == 1.0 {
                x1 = s.y[0];
            }
        });
        assert_eq!(st, Status::Ok, "{method:?}, kink at {k}: {:?}", it.stats());
        assert!(
            it.stats().steps < 200,
            "{method:?}, kink at {k}: {:?}",
            it.stats()
        );
        assert!(
            it.stats().kinks >= 1,
            "{method:?}, kink at {k}: {:?}",
            it.stats()
        );
        let exact = (k * k + (1.0 - k) * (1.0 - k)) / 2.0;
        assert!(
            (x1 - exact).abs() < 1e-8,
            "{method:?}, kink at {k}: {x1} vs {exact}"
        );
    }
}

/// A stiff and a slow mode (`x0' = −1e8 x0`, `x1' = −x1`, other components constant): with
/// d = 3 (explicit 3 × 3 block inverses) Radau needs about the work it needs with d = 2 or 4
/// (LU): the badly scaled iteration matrix is not taken for singular (once it was, and each
/// such trial cut the step tenfold).
#[test]
fn radau_explicit_inverses_do_not_fail_on_badly_scaled_jacobians() {
    let run = |d: usize| {
        let mut a = vec![vec![0.0; d]; d];
        a[0][0] = -1e8;
        a[1][1] = -1.0;
        let rows: Vec<&[f64]> = a.iter().map(|r| r.as_slice()).collect();
        // both modes decay from 1 to the equilibrium 0
        // a long (ineffective) delay, so that steps are not capped at 1
        let sys =
            LinearDde::new(Matrix::from_rows(&rows), vec![(200.0, Matrix::zeros(d))]).unwrap();
        let p = Problem::new(sys, 0.0, 100.0, InitialFunction::Constant(vec![1.0; d]));
        let o = Options {
            method: Method::Radau,
            rtol: 1e-6,
            atol: 1e-6,
            ..Options::default()
        };
        let sol = solve(&p, &o);
        assert_eq!(sol.status, Status::Ok, "d = {d}");
        sol.stats.steps + sol.stats.rejected
    };
    let (w2, w3, w4) = (run(2), run(3), run(4));
    eprintln!("trials: d = 2 {w2}, d = 3 {w3}, d = 4 {w4}");
    assert!(w3 <= 2 * w2.max(w4), "{w3} vs {w2} / {w4}");
}
