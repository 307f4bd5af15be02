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
    for m in [Method::Explicit, Method::Rosenbrock, Method::Explicit8] {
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
