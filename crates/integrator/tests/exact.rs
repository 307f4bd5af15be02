//! `x' = −x(t − 1)`, `x = 1` on `[−1, 0]`, against the method-of-steps polynomial on [0, 10]:
//! accuracy at default and tight tolerances, convergence orders, parameter switches.

mod common;

use common::{Exact, scalar};
use integrator::{InitialFunction, Integrator, Method, Options, Problem, solve};

/// l∞ error over every step end and every step's dense output at θ = ¼, ½, ¾.
fn linf_error(opts: &Options, exact: &Exact, t_end: f64, switch: Option<(f64, f64)>) -> f64 {
    let mut it = Integrator::new(
        scalar(1.0),
        0.0,
        InitialFunction::Constant(vec![1.0]),
        opts.clone(),
    );
    let mut err = 0.0f64;
    let mut obs = |s: &integrator::StepView| {
        for q in 1..=4 {
            let t = s.t_prev + (s.t - s.t_prev) * q as f64 / 4.0;
            err = err.max((s.value(t, 0) - exact.at(t)).abs());
        }
    };
    if let Some((ts, a)) = switch {
        assert!(it.advance_to(ts, &mut obs).is_ok());
        it.set_system(scalar(a));
    }
    let st = it.advance_to(t_end, &mut obs);
    assert!(st.is_ok(), "{st}");
    eprintln!(
        "{:?} rtol {:e}: linf error {err:e}, {:?}",
        opts.method,
        opts.rtol,
        it.stats()
    );
    err
}

fn opts(method: Method, rtol: f64, atol: f64) -> Options {
    Options {
        method,
        rtol,
        atol,
        ..Options::default()
    }
}

#[test]
fn default_tolerances_meet_3e_5() {
    let exact = Exact::new(10.0, |_| 1.0);
    for m in [
        Method::Explicit,
        Method::Rosenbrock,
        Method::Auto,
        Method::Explicit8,
        Method::Auto8,
        Method::Radau,
    ] {
        let e = linf_error(
            &Options {
                method: m,
                ..Options::default()
            },
            &exact,
            10.0,
            None,
        );
        assert!(e <= 3e-5, "{m:?}: {e:e}");
    }
}

#[test]
fn tight_tolerances_meet_1e_10() {
    let exact = Exact::new(10.0, |_| 1.0);
    let e = linf_error(&opts(Method::Explicit, 1e-12, 1e-12), &exact, 10.0, None);
    assert!(e <= 1e-10, "explicit: {e:e}");
    let e = linf_error(&opts(Method::Rosenbrock, 1e-12, 1e-12), &exact, 10.0, None);
    assert!(e <= 1e-10, "rosenbrock: {e:e}");
    let e = linf_error(&opts(Method::Explicit8, 1e-12, 1e-12), &exact, 10.0, None);
    assert!(e <= 1e-10, "explicit8: {e:e}");
    let e = linf_error(&opts(Method::Radau, 1e-12, 1e-12), &exact, 10.0, None);
    assert!(e <= 1e-10, "radau: {e:e}");
}

/// Fixed steps h = 1/n (tolerances so loose that no step is rejected or changed) on
/// `x' = e·x(t − 1)` with history `e^t`, whose solution `e^t` is smooth (no breakpoints help):
/// the relative error at t = 5 falls like h^p; the fitted slope must match the method's order.
fn measured_order(method: Method, ns: &[u32]) -> f64 {
    let mut pts = Vec::new();
    for &n in ns {
        let h = 1.0 / n as f64;
        let o = Options {
            method,
            rtol: 1e6,
            atol: 1e6,
            h_init: Some(h),
            h_max: h,
            ..Options::default()
        };
        let history =
            InitialFunction::Function(std::sync::Arc::new(|t: f64, x: &mut [f64]| x[0] = t.exp()));
        let p = Problem::new(scalar(-std::f64::consts::E), 0.0, 5.0, history);
        let sol = solve(&p, &o);
        assert!(sol.status.is_ok());
        assert_eq!(sol.stats.steps, 5 * n as u64);
        let e = (sol.y[0] / 5f64.exp() - 1.0).abs();
        pts.push((h.ln(), e.ln()));
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / m, sy / m);
    let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    eprintln!("{method:?}: (ln h, ln err) = {pts:?}");
    num / den
}

#[test]
fn dormand_prince_converges_with_order_5() {
    let p = measured_order(Method::Explicit, &[2, 4, 8, 16, 32]);
    assert!((4.7..5.5).contains(&p), "order {p}");
}

#[test]
fn rodas4_converges_with_order_4() {
    let p = measured_order(Method::Rosenbrock, &[4, 8, 16, 32, 64]);
    assert!((3.7..4.5).contains(&p), "order {p}");
}

#[test]
fn a_switch_of_the_system_is_exact() {
    // a = 1 until t = 2.5, then a = 2: the switch and its propagations 3.5, 4.5, … are
    // breakpoints; the method-of-steps solution has the same pieces.
    let exact = Exact::new(10.0, |k| if k < 5 { 1.0 } else { 2.0 });
    for m in [
        Method::Explicit,
        Method::Rosenbrock,
        Method::Explicit8,
        Method::Radau,
    ] {
        let e = linf_error(&opts(m, 1e-10, 1e-10), &exact, 10.0, Some((2.5, 2.0)));
        assert!(e <= 1e-8, "{m:?}: {e:e}");
    }
}

#[test]
fn sampled_output_follows_the_exact_solution() {
    let exact = Exact::new(10.0, |_| 1.0);
    let mut p = Problem::new(scalar(1.0), 0.0, 10.0, InitialFunction::Constant(vec![1.0]));
    p.output_interval = Some(0.1);
    let sol = solve(&p, &opts(Method::Explicit, 1e-10, 1e-10));
    assert_eq!(sol.times.len(), 101);
    for (t, x) in sol.times.iter().zip(&sol.states) {
        assert!((x[0] - exact.at(*t)).abs() < 1e-8, "t = {t}");
    }
}

/// DOP853 with fixed steps h = 1, ½, ⅓, ¼, ⅙ (h ≤ τ = 1): order 8 needs the order-7 dense
/// history as well as the order-8 step.
#[test]
fn dop853_converges_with_order_8() {
    let p = measured_order(Method::Explicit8, &[1, 2, 3, 4, 6]);
    assert!((7.5..8.7).contains(&p), "order {p}");
}

/// Radau IIA with 5 stages at fixed steps h = 1, ½, ⅓, ¼ on the smooth problem of
/// [`measured_order`]: the step is of order 2s − 1 = 9 at the mesh points, the collocation
/// polynomial that serves as the history only of order s + 1 = 6 in between; with the delay
/// a multiple of h (a constrained mesh) the delayed arguments fall on earlier collocation
/// nodes, where the superconvergence survives, so the measured order is 9 (8.8 measured).
#[test]
fn radau_converges_with_order_9_on_a_constrained_mesh() {
    let p = measured_order(Method::Radau, &[1, 2, 3, 4]);
    assert!((8.3..9.7).contains(&p), "order {p}");
}

/// A stiff DDE with a known solution: `x' = λ (x − sin t) + cos t + (x(t − 1) − sin(t − 1))`,
/// λ = −10⁴, history `sin t`, has the solution `sin t`. Here `J = λ ≠ 0`, so the simplified
/// Newton iteration really iterates; an explicit method would need h ≤ 3.3e-4 (≥ 60 000
/// steps on [0, 20]), Radau takes the steps the accuracy allows.
#[test]
fn radau_on_a_stiff_linear_dde_is_accurate_at_large_steps() {
    use dde::{DelaySystem, Status};
    #[derive(Clone)]
    struct Stiff;
    impl DelaySystem for Stiff {
        fn dim(&self) -> usize {
            1
        }
        fn delays(&self) -> &[f64] {
            &[1.0]
        }
        fn rhs(&self, t: f64, x: &[f64], xd: &[f64], dx: &mut [f64]) {
            let lam = -1e4;
            dx[0] = lam * x[0] - lam * t.sin() + t.cos() + (xd[0] - (t - 1.0).sin());
        }
        fn jacobians(&self, _t: f64, _x: &[f64], _xd: &[f64], jx: &mut [f64], jd: &mut [f64]) {
            jx[0] = -1e4;
            jd[0] = 1.0;
        }
    }
    let history =
        InitialFunction::Function(std::sync::Arc::new(|t: f64, x: &mut [f64]| x[0] = t.sin()));
    let p = Problem::new(Stiff, 0.0, 20.0, history);
    let sol = solve(&p, &opts(Method::Radau, 1e-9, 1e-9));
    assert_eq!(sol.status, Status::Ok);
    assert_eq!(sol.method_used, "radau");
    assert!(
        (sol.y[0] - 20f64.sin()).abs() < 1e-8,
        "{} vs {}",
        sol.y[0],
        20f64.sin()
    );
    eprintln!("{:?}", sol.stats);
    assert!(sol.stats.steps < 150, "{:?}", sol.stats);
}

/// `u'' = −u` (u = cos t) and `y' = |u|`: the right-hand side has a kink wherever u = 0, and
/// `y = ∫|cos| = 2k + (−1)^k sin t`, k = ⌊(t + π/2)/π⌋, is only C¹ there; with
/// `announce_kinks` the switching function is σ = u.
#[derive(Clone)]
struct AbsCos {
    announce_kinks: bool,
}

impl dde::DelaySystem for AbsCos {
    fn dim(&self) -> usize {
        3
    }
    fn delays(&self) -> &[f64] {
        &[]
    }
    fn rhs(&self, _t: f64, x: &[f64], _xd: &[f64], dx: &mut [f64]) {
        dx[0] = -x[1];
        dx[1] = x[0];
        dx[2] = x[0].abs();
    }
    fn jacobians(&self, _t: f64, x: &[f64], _xd: &[f64], jx: &mut [f64], _jd: &mut [f64]) {
        jx.fill(0.0);
        jx[1] = -1.0;
        jx[3] = 1.0;
        jx[6] = x[0].signum();
    }
    fn switching(&self, _t: f64, x: &[f64]) -> Option<f64> {
        self.announce_kinks.then_some(x[0])
    }
}

/// [`AbsCos`] on [0, 10] with `method` at rtol = atol = `tol`: the largest error of y over
/// samples every 0.05, and the work.
fn abs_cos_run(method: Method, tol: f64, announce_kinks: bool) -> (f64, integrator::Stats) {
    let exact = |t: f64| {
        let k = ((t + std::f64::consts::FRAC_PI_2) / std::f64::consts::PI).floor();
        2.0 * k + if k as i64 % 2 == 0 { t.sin() } else { -t.sin() }
    };
    let mut p = Problem::new(
        AbsCos { announce_kinks },
        0.0,
        10.0,
        InitialFunction::Constant(vec![1.0, 0.0, 0.0]),
    );
    p.output_interval = Some(0.05);
    let sol = solve(&p, &opts(method, tol, tol));
    assert_eq!(sol.status, dde::Status::Ok);
    let err = sol
        .times
        .iter()
        .zip(&sol.states)
        .map(|(t, x)| (x[2] - exact(*t)).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{method:?} at {tol:e}, kinks announced {announce_kinks}: error {err:e}, {:?}",
        sol.stats
    );
    (err, sol.stats)
}

/// With the switching function σ = u of [`AbsCos`] the Radau steps end on the kinks, the
/// error stays at the tolerance, and the work is smaller than for the same system without σ
/// (whose steps straddle the kinks).
#[test]
fn radau_steps_end_on_the_kinks_of_the_right_hand_side() {
    let run = |announce_kinks| abs_cos_run(Method::Radau, 1e-10, announce_kinks);
    let (err, with) = run(true);
    let (err_blind, blind) = run(false);
    // u = cos t vanishes at π/2, 3π/2 and 5π/2 before t = 10
    assert!(with.kinks >= 3, "{with:?}");
    assert_eq!(blind.kinks, 0);
    assert!(err < 1e-10, "error {err:e} with the kinks announced");
    assert!(
        with.rhs_evals < blind.rhs_evals,
        "{} vs {} evaluations (error without: {err_blind:e})",
        with.rhs_evals,
        blind.rhs_evals
    );
}

/// The explicit methods land on the kinks of [`AbsCos`] too: an accepted step across a sign
/// change of σ is redone, ending just past the zero. At every tolerance the error is a
/// fraction of the error of the steps that straddle the kinks (measured 24–1000× smaller),
/// for at most a few per cent more evaluations. Rodas4 and `auto` step across the kinks.
#[test]
fn explicit_steps_end_on_the_kinks_too() {
    for method in [Method::Explicit, Method::Explicit8] {
        for tol in [1e-6, 1e-8, 1e-10] {
            let (err, with) = abs_cos_run(method, tol, true);
            let (err_blind, blind) = abs_cos_run(method, tol, false);
            assert!(with.kinks >= 3, "{method:?} {tol:e}: {with:?}");
            assert_eq!(blind.kinks, 0);
            assert!(
                err < 0.1 * err_blind,
                "{method:?} {tol:e}: error {err:e} landing, {err_blind:e} across"
            );
            assert!(
                (with.rhs_evals as f64) < 1.1 * blind.rhs_evals as f64,
                "{method:?} {tol:e}: {} against {} evaluations",
                with.rhs_evals,
                blind.rhs_evals
            );
        }
    }
    for method in [Method::Rosenbrock, Method::Auto] {
        let (_, stats) = abs_cos_run(method, 1e-8, true);
        assert_eq!(stats.kinks, 0, "{method:?}: {stats:?}");
    }
}

/// `x' = −x(t − τ)`, `x = 1` for t ≤ 0, has the solution
/// `x(t) = Σ_{j ≥ 0, t > (j − 1)τ} (−1)^j (t − (j − 1)τ)^j / j!` (method of steps). For delays
/// far below the step the accuracy allows, Radau's stages take their delayed values from the
/// step's own collocation polynomial: the error stays at the tolerance (2e-12 to 3e-11 at
/// 1e-10, where the previous step's polynomial extrapolated gave 2.4e-10; 1.1e-8 at 1e-6
/// against 6.9e-4) and the steps are not capped at τ (43 instead of 5/τ = 1667 for
/// τ = 0.003).
#[test]
fn radau_steps_longer_than_the_delay_are_accurate() {
    let exact = |t: f64, tau: f64| {
        let mut sum = 1.0;
        let mut ln_fact = 0.0;
        let mut j = 1;
        while t > (j as f64 - 1.0) * tau {
            ln_fact += (j as f64).ln();
            let b = t - (j as f64 - 1.0) * tau;
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * (j as f64 * b.ln() - ln_fact).exp();
            j += 1;
        }
        sum
    };
    for (tau, tol, bound) in [
        (0.003, 1e-10, 1e-10),
        (0.02, 1e-10, 1e-10),
        (0.15, 1e-10, 1e-10),
        (0.003, 1e-6, 1e-7),
    ] {
        let (zero, a) = (dde::Matrix::zeros(1), dde::Matrix::from_rows(&[&[-1.0]]));
        let sys = dde::LinearDde::new(zero, vec![(tau, a)]).unwrap();
        let mut p = Problem::new(sys, 0.0, 5.0, InitialFunction::Constant(vec![1.0]));
        p.output_interval = Some(0.05);
        let sol = solve(&p, &opts(Method::Radau, tol, tol));
        assert_eq!(sol.status, dde::Status::Ok);
        let err = sol
            .times
            .iter()
            .zip(&sol.states)
            .map(|(t, x)| (x[0] - exact(*t, tau)).abs())
            .fold(0.0, f64::max);
        eprintln!("τ = {tau}, tol {tol:e}: error {err:e}, {:?}", sol.stats);
        assert!(err < bound, "τ = {tau}, tol {tol:e}: error {err:e}");
        if tau == 0.003 {
            assert!(sol.stats.steps < 300, "τ = {tau}: {:?}", sol.stats);
        }
    }
}
