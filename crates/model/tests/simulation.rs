//! The nonlinear LuGre simulation: the paper's Fig. 6 schedule, decay rates against the
//! rightmost characteristic root, stiff bristles, continuation and input validation.

use model::Params;
use model::linearization::Linearization;
use model::simulation::{
    InitialHistory, Method, ScheduleChange, Simulation, SimulationOptions, simulate,
};
use num_complex::Complex64;

fn fig6_schedule() -> Vec<ScheduleChange> {
    [(150.0, 2.0), (300.0, 4.0), (450.0, 4.2), (600.0, 5.0)]
        .iter()
        .map(|&(t, v)| ScheduleChange {
            t,
            name: "kc1".into(),
            value: v,
        })
        .collect()
}

fn run_fig6(rtol: f64, atol: f64, method: Method) -> Simulation {
    let p = Params::paper(); // t1 = 0.75, vb = 0.18, kc1 = 0
    let opts = SimulationOptions {
        t_end: 750.0,
        settle: 600.0,
        rtol,
        atol,
        method,
        segment_settle: Some(100.0),
        ..SimulationOptions::default()
    };
    simulate(&p, &fig6_schedule(), &opts)
}

/// Fig. 6: stick-slip for kc1 = 0 and 2, pure slip for 4 and 4.2, decay for 5 (each judged
/// on the last 50 time units of its 150-unit segment).
#[test]
fn fig6_schedule_reproduces_the_paper() {
    for method in [Method::Auto, Method::Auto8, Method::Radau] {
        fig6_with(method);
    }
}

fn fig6_with(method: Method) {
    let sim = run_fig6(1e-6, 1e-9, method);
    assert!(sim.status.is_ok(), "{method:?}: {}", sim.status);
    assert_eq!(sim.segments.len(), 5);
    for s in &sim.segments {
        eprintln!(
            "kc1 = {}: [{}, {}] {:?}",
            s.params.kc1, s.t_start, s.t_end, s.summary
        );
    }
    let kind = |k: usize| {
        let s = &sim.segments[k].summary;
        (s.stick, s.decayed)
    };
    assert_eq!(kind(0), (true, false), "{method:?}: kc1 = 0 sticks");
    assert_eq!(kind(1), (true, false), "{method:?}: kc1 = 2 sticks");
    for k in [2, 3] {
        let s = &sim.segments[k].summary;
        assert!(
            !s.stick && !s.decayed && s.period.is_some(),
            "{method:?}: kc1 = {}: pure slip",
            sim.segments[k].params.kc1
        );
        assert_eq!(s.stick_fraction, 0.0);
    }
    assert_eq!(kind(4), (false, true), "{method:?}: kc1 = 5 decays");
    // the whole-run window [600, 750] is the kc1 = 5 segment
    assert!(sim.summary.decayed);
}

/// Rightmost root of the closed-form characteristic function (eq. 12) by Newton from a grid
/// of starts in `Re s ∈ [−2, 1], Im s ∈ [0, 4]` (independent of the `stability` crate).
fn rightmost_root(p: &Params) -> Complex64 {
    let lin = Linearization::new(p).unwrap();
    let mut best: Option<Complex64> = None;
    for i in 0..=12 {
        for j in 0..=16 {
            let mut s = Complex64::new(-2.0 + 0.25 * i as f64, 0.25 * j as f64);
            for _ in 0..60 {
                let step = lin.characteristic(s) / lin.characteristic_derivative(s);
                s -= step;
                if !(s.re.is_finite() && s.im.is_finite()) || step.norm() < 1e-14 * (1.0 + s.norm())
                {
                    break;
                }
            }
            let residual = lin.characteristic(s).norm() / lin.characteristic_scale(s);
            if residual < 1e-12 && best.is_none_or(|b| s.re > b.re) {
                best = Some(s);
            }
        }
    }
    best.expect("a root")
}

/// Peaks of x − x_s of a small perturbation decay like e^{Re λ t}, λ the rightmost root.
fn measured_decay_rate(p: &Params, t_from: f64, t_end: f64) -> f64 {
    let opts = SimulationOptions {
        t_end,
        settle: 0.0,
        rtol: 1e-10,
        atol: 1e-14,
        output_interval: Some(0.01),
        initial: InitialHistory::Equilibrium {
            perturbation: [1e-5, 0.0, 0.0],
        },
        ..SimulationOptions::default()
    };
    let sim = simulate(p, &[], &opts);
    assert!(sim.status.is_ok(), "{}", sim.status);
    let xs = Linearization::new(p).unwrap().equilibrium().x;
    let ts = &sim.timeseries;
    let mut peaks = Vec::new();
    for w in ts.windows(3) {
        let (a, b, c) = (w[0][1] - xs, w[1][1] - xs, w[2][1] - xs);
        if w[1][0] >= t_from && b > a && b >= c && b > 0.0 {
            // parabola through the three samples
            let h = w[1][0] - w[0][0];
            let den = a - 2.0 * b + c;
            let dt = 0.5 * h * (a - c) / den;
            let peak = b - 0.25 * (a - c) * dt / h;
            peaks.push((w[1][0] + dt, peak.ln()));
        }
    }
    assert!(peaks.len() >= 4, "{peaks:?}");
    let n = peaks.len() as f64;
    let (mx, my) = peaks
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let num: f64 = peaks.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = peaks.iter().map(|p| (p.0 - mx).powi(2)).sum();
    num / den
}

#[test]
fn decay_rate_matches_the_rightmost_root() {
    for kc1 in [5.0, 7.0] {
        let p = Params {
            kc1,
            ..Params::paper()
        };
        let root = rightmost_root(&p);
        assert!(root.re < 0.0, "kc1 = {kc1}: {root}");
        // fit while the perturbation (1e-5) stays above 1e-5 of itself: far above atol
        let rate = measured_decay_rate(&p, 20.0, 20.0 + 10.0 / root.re.abs());
        eprintln!("kc1 = {kc1}: rightmost root {root}, measured rate {rate}");
        assert!(
            ((rate - root.re) / root.re).abs() < 0.01,
            "kc1 = {kc1}: {rate} vs {root}"
        );
    }
}

/// Realistic bristle stiffness σ0 = 1e5 (bristle eigenvalue ≈ −σ0 vb/g(vb) ≈ −1.7e5): the run
/// finishes with a modest number of steps because Auto (and Auto8) switch to Rodas4 (Radau is
/// implicit throughout), and its summary agrees with a tight-tolerance Rodas4 reference.
#[test]
fn stiff_bristles_sigma0_1e5() {
    for (kc1, method) in [
        (2.0, Method::Auto),
        (5.0, Method::Auto),
        (2.0, Method::Auto8),
        (2.0, Method::Radau),
        (5.0, Method::Radau),
    ] {
        let p = Params {
            sigma0: 1e5,
            kc1,
            ..Params::paper()
        };
        let opts = SimulationOptions {
            t_end: 200.0,
            settle: 100.0,
            method,
            ..SimulationOptions::default()
        };
        let sim = simulate(&p, &[], &opts);
        let reference = simulate(
            &p,
            &[],
            &SimulationOptions {
                method: Method::Rosenbrock,
                rtol: 1e-10,
                atol: 1e-13,
                ..opts.clone()
            },
        );
        eprintln!(
            "kc1 = {kc1} {method:?}: {} steps {} rhs {} rejected {}: {:?}",
            sim.method, sim.steps, sim.rhs_evals, sim.rejected, sim.summary
        );
        eprintln!(
            "   reference: {} steps: {:?}",
            reference.steps, reference.summary
        );
        assert!(sim.status.is_ok() && reference.status.is_ok());
        let implicit = if method == Method::Radau {
            "radau"
        } else {
            "rosenbrock"
        };
        assert!(sim.method.contains(implicit), "{}", sim.method);
        assert!(sim.steps < 200_000, "{}", sim.steps);
        let (a, b) = (&sim.summary, &reference.summary);
        assert_eq!((a.stick, a.decayed), (b.stick, b.decayed));
        for (x, y) in [
            (a.x_max, b.x_max),
            (a.x_min, b.x_min),
            (a.u_max, b.u_max),
            (a.u_min, b.u_min),
        ] {
            assert!((x - y).abs() <= 1e-3 * (1.0 + y.abs()), "{x} vs {y}");
        }
        if let (Some(x), Some(y)) = (a.period, b.period) {
            assert!((x - y).abs() <= 1e-3 * y, "{x} vs {y}");
        }
    }
}

/// Restarting from a run's final history continues it: 0..150 then 150..300 agrees with
/// 0..300 in one go.
#[test]
fn continuation_from_the_final_history() {
    let p = Params {
        kc1: 4.0,
        ..Params::paper()
    };
    let base = SimulationOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..SimulationOptions::default()
    };
    let whole = simulate(
        &p,
        &[],
        &SimulationOptions {
            t_end: 300.0,
            settle: 250.0,
            ..base.clone()
        },
    );
    let first = simulate(
        &p,
        &[],
        &SimulationOptions {
            t_end: 150.0,
            settle: 100.0,
            ..base.clone()
        },
    );
    assert!(first.final_history.times[0] <= -p.t1);
    let second = simulate(
        &p,
        &[],
        &SimulationOptions {
            t_end: 150.0,
            settle: 100.0,
            initial: InitialHistory::Previous(first.final_history.clone()),
            ..base.clone()
        },
    );
    assert!(whole.status.is_ok() && second.status.is_ok());
    let (a, b) = (&whole.summary, &second.summary);
    for (x, y) in [(a.x_max, b.x_max), (a.x_min, b.x_min), (a.u_max, b.u_max)] {
        assert!((x - y).abs() < 1e-6, "{x} vs {y}");
    }
    let n = whole.final_history.states.len();
    let m = second.final_history.states.len();
    for i in 0..3 {
        let (x, y) = (
            whole.final_history.states[n - 1][i],
            second.final_history.states[m - 1][i],
        );
        assert!((x - y).abs() < 1e-6, "component {i}: {x} vs {y}");
    }
}

/// `check(schedule, options, expected words)`: invalid input is a status naming the problem.
fn check_invalid(schedule: &[ScheduleChange], opts: &SimulationOptions, words: &str) {
    let sim = simulate(&Params::paper(), schedule, opts);
    match &sim.status {
        dde::Status::NoConvergence { what } => {
            assert!(
                what.contains("invalid input") && what.contains(words),
                "{what}"
            )
        }
        s => panic!("expected an invalid-input status, got {s}"),
    }
}

#[test]
fn invalid_inputs_are_statuses() {
    let ch = |t: f64, name: &str, value: f64| ScheduleChange {
        t,
        name: name.into(),
        value,
    };
    let o = SimulationOptions::default();
    check_invalid(&[ch(10.0, "kc2", 1.0)], &o, "kc2");
    check_invalid(&[ch(10.0, "kc1", f64::NAN)], &o, "not finite");
    check_invalid(&[ch(20.0, "kc1", 1.0), ch(10.0, "kc1", 2.0)], &o, "before");
    check_invalid(&[ch(10.0, "sigma0", -1.0)], &o, "sigma0");
    check_invalid(&[ch(-1.0, "kc1", 1.0)], &o, "time");
    check_invalid(
        &[],
        &SimulationOptions {
            settle: 600.0,
            ..o.clone()
        },
        "settle",
    );
    check_invalid(
        &[],
        &SimulationOptions {
            rtol: 0.0,
            ..o.clone()
        },
        "rtol",
    );
    // tolerances that accept errors of the solution's size
    for (rtol, atol, name) in [
        (1.0, 1e-9, "rtol"),
        (1e-15, 1e-9, "rtol"),
        (1e-6, 0.5, "atol"),
    ] {
        check_invalid(
            &[],
            &SimulationOptions {
                rtol,
                atol,
                ..o.clone()
            },
            name,
        );
    }
    check_invalid(
        &[],
        &SimulationOptions {
            initial: InitialHistory::Previous(Default::default()),
            ..o.clone()
        },
        "snapshot",
    );
}

#[test]
fn timeseries_rows_are_on_the_output_grid() {
    let opts = SimulationOptions {
        t_end: 20.0,
        settle: 10.0,
        output_interval: Some(0.5),
        ..SimulationOptions::default()
    };
    let sim = simulate(&Params::paper(), &[], &opts);
    assert!(sim.status.is_ok());
    assert_eq!(sim.timeseries.len(), 41);
    for (k, row) in sim.timeseries.iter().enumerate() {
        assert!((row[0] - 0.5 * k as f64).abs() < 1e-12, "{row:?}");
    }
    let xs = Linearization::new(&Params::paper())
        .unwrap()
        .equilibrium()
        .x;
    assert!((sim.timeseries[0][1] - (xs + 0.01)).abs() < 1e-15);
    // a last sample whose k·dt rounds past t_end (3 · 0.1 = 0.30000000000000004) is kept, at
    // t_end; one a whole interval past it is not
    for (t_end, dt, n) in [
        (0.3, 0.1, 4),
        (0.7, 0.1, 8),
        (60.0, 0.25, 241),
        (0.35, 0.1, 4),
    ] {
        let opts = SimulationOptions {
            t_end,
            settle: 0.0,
            output_interval: Some(dt),
            ..SimulationOptions::default()
        };
        let sim = simulate(&Params::paper(), &[], &opts);
        assert_eq!(sim.timeseries.len(), n, "t_end {t_end}, interval {dt}");
        let last = sim.timeseries[n - 1][0];
        assert!(
            last <= t_end && (last - (n - 1) as f64 * dt).abs() < 1e-15,
            "{last}"
        );
    }
    // a schedule change at 0.7 with t1 = 0.1 puts a breakpoint at 0.7 + 0.1 =
    // 0.7999999999999999, a few ulps below a stage end at 0.8 (the solver then ends the stage
    // without another step): the sample at 0.8 is still written, at the end of the run and
    // between two stages
    let p = Params {
        t1: 0.1,
        ..Params::paper()
    };
    let change = |t: f64, value: f64| ScheduleChange {
        t,
        name: "kc1".into(),
        value,
    };
    for (t_end, schedule) in [
        (0.8, vec![change(0.7, 1.0)]),
        (1.0, vec![change(0.7, 1.0), change(0.8, 2.0)]),
    ] {
        let opts = SimulationOptions {
            t_end,
            settle: 0.0,
            output_interval: Some(0.1),
            ..SimulationOptions::default()
        };
        let sim = simulate(&p, &schedule, &opts);
        assert!(sim.status.is_ok(), "{}", sim.status);
        let taus: Vec<f64> = sim.timeseries.iter().map(|r| r[0]).collect();
        assert_eq!(
            taus.len(),
            (t_end * 10.0_f64).round() as usize + 1,
            "{taus:?}"
        );
        for (k, t) in taus.iter().enumerate() {
            assert!((t - 0.1 * k as f64).abs() < 1e-15, "{taus:?}");
        }
    }
}

/// Work of the Fig. 6 run at the default tolerances (Auto, Auto8 and the default method) and
/// of a stiff run with the default method (a change shows).
#[test]
fn work_statistics() {
    let sim = run_fig6(1e-6, 1e-9, Method::Auto);
    let sim8 = run_fig6(1e-6, 1e-9, Method::Auto8);
    let sim_default = run_fig6(1e-6, 1e-9, Method::default());
    let p = Params {
        sigma0: 1e5,
        kc1: 2.0,
        ..Params::paper()
    };
    let stiff = simulate(
        &p,
        &[],
        &SimulationOptions {
            t_end: 100.0,
            settle: 50.0,
            ..SimulationOptions::default()
        },
    );
    let line = |name: &str, s: &Simulation| {
        format!(
            "{name}: {} steps {} rejected {} rhs {} jac {}\n",
            s.method, s.steps, s.rejected, s.rhs_evals, s.jac_evals
        )
    };
    insta::assert_snapshot!(
        line("fig6", &sim)
            + &line("fig6 Auto8", &sim8)
            + &line("fig6 default", &sim_default)
            + &line("sigma0=1e5 kc1=2, default", &stiff)
    );
}

/// Regression (smoke simulate job 1): kc1 = 5 (decaying) switched to 2 at τ = 20, window
/// [20, 40]. The oscillation grows from ≈ 1e-3 with the rightmost root's frequency; the first
/// upward crossing of the running mean at the window start (where the running mean is x
/// itself) must not be "corrected" by a Newton step with a tiny slope to τ ≈ 37, which gives a
/// period of 0.86. The period must be 2π/Im λ of the rightmost root at kc1 = 2 (within 2 %).
#[test]
fn period_right_after_a_switch_is_that_of_the_growing_mode() {
    let p = Params {
        kc1: 5.0,
        vb: 0.18,
        t1: 0.75,
        ..Params::paper()
    };
    let o = SimulationOptions {
        t_end: 40.0,
        settle: 20.0,
        ..SimulationOptions::default()
    };
    let sim = simulate(
        &p,
        &[ScheduleChange {
            t: 20.0,
            name: "kc1".into(),
            value: 2.0,
        }],
        &o,
    );
    assert!(sim.status.is_ok(), "{}", sim.status);
    let period = sim.summary.period.expect("oscillating");
    let root = rightmost_root(&Params { kc1: 2.0, ..p });
    let want = 2.0 * std::f64::consts::PI / root.im;
    assert!(
        (period / want - 1.0).abs() < 0.02,
        "period {period}, 2π/Im λ = {want}"
    );
}

/// With a vb schedule the window's stick tests use the belt velocity of each stage: over a
/// window made of two stages, `stick` is that of either stage's segment and `stick_fraction`
/// their time-weighted mean (each segment summary has one stage's vb throughout). A stick-slip
/// stage at vb = 0.03 followed by a fast belt, vb = 1, that never sticks.
#[test]
fn stick_over_a_vb_schedule_uses_the_belt_velocity_of_each_stage() {
    let p = Params {
        vb: 0.03,
        ..Params::paper()
    };
    let o = SimulationOptions {
        t_end: 80.0,
        settle: 0.0,
        segment_settle: Some(0.0),
        ..SimulationOptions::default()
    };
    let sim = simulate(
        &p,
        &[ScheduleChange {
            t: 70.0,
            name: "vb".into(),
            value: 1.0,
        }],
        &o,
    );
    assert!(sim.status.is_ok(), "{}", sim.status);
    let [slow, fast] = [&sim.segments[0].summary, &sim.segments[1].summary];
    assert!(slow.stick && slow.stick_fraction > 1e-3, "{slow:?}");
    assert!(!fast.stick && fast.stick_fraction == 0.0, "{fast:?}");
    assert!(sim.summary.stick);
    let want = (70.0 * slow.stick_fraction + 10.0 * fast.stick_fraction) / 80.0;
    assert!(
        (sim.summary.stick_fraction - want).abs() < 1e-12,
        "{} against {want}",
        sim.summary.stick_fraction
    );
}

/// `history_span` makes the final snapshot reach back beyond the run's own delay (for a
/// continuation into a longer delay), and the snapshot is the solution there: restarting a
/// run with t1 = 1.5 from it agrees with one continuous run better than restarting from a
/// snapshot that covers only the old delay 0.75 (extended as a constant).
#[test]
fn history_span_covers_a_longer_next_delay() {
    let p = Params {
        kc1: 2.0,
        vb: 0.18,
        t1: 0.75,
        ..Params::paper()
    };
    let base = SimulationOptions {
        t_end: 60.0,
        settle: 40.0,
        rtol: 1e-9,
        atol: 1e-12,
        ..SimulationOptions::default()
    };
    let short = simulate(&p, &[], &base);
    let long = simulate(
        &p,
        &[],
        &SimulationOptions {
            history_span: 1.5,
            ..base.clone()
        },
    );
    assert!(short.status.is_ok() && long.status.is_ok());
    let reach = |s: &Simulation| -s.final_history.times[0];
    assert!(
        reach(&short) >= 0.75 - 1e-12 && reach(&short) < 1.5,
        "{}",
        reach(&short)
    );
    assert!(reach(&long) >= 1.5 - 1e-12, "{}", reach(&long));
    // the same trajectory either way: the longer span only keeps more of it
    assert_eq!(short.summary, long.summary);
    // reference: one run of 60 + 5 time units, t1 switched to 1.5 at τ = 60
    let switched = simulate(
        &p,
        &[ScheduleChange {
            t: 60.0,
            name: "t1".into(),
            value: 1.5,
        }],
        &SimulationOptions {
            t_end: 65.0,
            settle: 60.0,
            ..base.clone()
        },
    );
    let restart = |snap: &Simulation| {
        simulate(
            &Params { t1: 1.5, ..p },
            &[],
            &SimulationOptions {
                t_end: 5.0,
                settle: 0.0,
                initial: InitialHistory::Previous(snap.final_history.clone()),
                ..base.clone()
            },
        )
    };
    let (a, b) = (restart(&long), restart(&short));
    assert!(a.status.is_ok() && b.status.is_ok());
    let err = |s: &Simulation| (s.summary.x_max - switched.summary.x_max).abs();
    assert!(
        err(&a) < 1e-6,
        "restart from the long snapshot: x_max {} vs {}",
        a.summary.x_max,
        switched.summary.x_max
    );
    assert!(err(&a) < err(&b), "long {} vs short {}", err(&a), err(&b));
}

/// Radau (which ends its steps on the kinks of |vr|, 2 per stick-slip cycle) against a
/// Dormand–Prince run at rtol = atol = 1e-12 over 100 time units of the stick-slip benchmark
/// case (kc1 = 2, vb = 0.18): the sampled positions agree to 1e-7 at rtol = atol = 1e-8 (1.6e-8
/// measured) in a fifth of the reference's steps.
#[test]
fn radau_through_stick_slip_matches_a_tight_reference() {
    let p = Params {
        kc1: 2.0,
        vb: 0.18,
        ..Params::paper()
    };
    let opts = |method, tol| SimulationOptions {
        t_end: 100.0,
        settle: 50.0,
        rtol: tol,
        atol: tol,
        method,
        output_interval: Some(0.5),
        ..SimulationOptions::default()
    };
    let reference = simulate(&p, &[], &opts(Method::Explicit, 1e-12));
    let sim = simulate(&p, &[], &opts(Method::Radau, 1e-8));
    assert!(sim.status.is_ok() && reference.status.is_ok());
    assert!(sim.summary.stick, "{:?}", sim.summary);
    assert_eq!(sim.method, "radau");
    let err = sim
        .timeseries
        .iter()
        .zip(&reference.timeseries)
        .map(|(a, b)| (a[1] - b[1]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "radau 1e-8: {} steps, {} rhs, max |x err| {err:e}",
        sim.steps, sim.rhs_evals
    );
    assert!(err < 1e-7, "{err:e}");
    assert!(
        sim.steps * 5 < reference.steps,
        "{} vs {}",
        sim.steps,
        reference.steps
    );
}

/// Radau against a tight `Auto` run on 40 random parameter sets over wide ranges (σ0 from 10
/// to 1e5, kc1 from −3 to 12, t1 from 0.05 to 4, …): where both finish (blow-ups end both
/// with a failure status), the positions over t ≤ 20 agree to 1e-6 relative (worst of these 40
/// when this test was written: 9.3e-8; of 200 in a wider scan: 1.7e-7).
#[test]
fn radau_agrees_with_auto_on_random_parameters() {
    let mut seed: u64 = 12345;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut compared, mut both_failed, mut worst) = (0, 0, 0.0f64);
    for _ in 0..40 {
        let p = Params {
            kc1: -3.0 + 15.0 * rnd(),
            t1: 0.05 + 4.0 * rnd(),
            vb: 0.01 + 0.8 * rnd(),
            n0: 0.3 + 2.0 * rnd(),
            xi: 0.3 * rnd(),
            sigma0: 10f64.powf(1.0 + 4.0 * rnd()),
            sigma1: 20.0 * rnd(),
            sigma2: 0.2 * rnd(),
            mu_s: 0.2 + 0.4 * rnd(),
            mu_k: 0.05 + 0.15 * rnd(),
            vs: 0.02 + 0.4 * rnd(),
        };
        if p.validate().is_err() {
            continue;
        }
        let opts = |method, tol: f64| SimulationOptions {
            t_end: 20.0,
            settle: 10.0,
            rtol: tol,
            atol: tol * 1e-2,
            method,
            output_interval: Some(0.5),
            max_steps: 200_000,
            ..SimulationOptions::default()
        };
        let radau = simulate(&p, &[], &opts(Method::Radau, 1e-8));
        let auto = simulate(&p, &[], &opts(Method::Auto, 1e-10));
        match (radau.status.is_ok(), auto.status.is_ok()) {
            (true, true) => {}
            (false, false) => {
                both_failed += 1;
                continue;
            }
            _ => panic!("radau {} vs auto {} at {p:?}", radau.status, auto.status),
        }
        let scale = auto
            .timeseries
            .iter()
            .map(|x| x[1].abs())
            .fold(1e-3, f64::max);
        let err = radau
            .timeseries
            .iter()
            .zip(&auto.timeseries)
            .map(|(a, b)| (a[1] - b[1]).abs())
            .fold(0.0, f64::max)
            / scale;
        assert!(err < 1e-6, "relative error {err:e} at {p:?}");
        worst = worst.max(err);
        compared += 1;
    }
    eprintln!("compared {compared}, both failed {both_failed}, worst {worst:e}");
    assert!(compared >= 30, "{compared} compared");
}

/// A parameter set (kc1 < 0) whose solution blows up in finite time near τ = 59.4096: Radau
/// reports the failure there, like Auto, within a few thousand steps. (Its iteration matrix
/// turns singular on the way, γ̂/h meeting a positive eigenvalue of J; that once cost a
/// tenfold step cut per trial and a run through the whole step budget.)
#[test]
fn radau_reports_a_finite_time_blow_up_quickly() {
    let p = Params {
        kc1: -2.355045228134244,
        t1: 3.0159931644248217,
        vb: 0.7563492914615535,
        n0: 1.3330847999762538,
        xi: 0.22572596338551093,
        sigma0: 13.160787130943298,
        sigma1: 18.337611171635466,
        sigma2: 0.1065632704824917,
        mu_s: 0.23153852927234447,
        mu_k: 0.19091330148175367,
        vs: 0.3368846328029109,
    };
    let opts = |method| SimulationOptions {
        t_end: 60.0,
        settle: 30.0,
        rtol: 1e-8,
        atol: 1e-10,
        method,
        ..SimulationOptions::default()
    };
    let radau = simulate(&p, &[], &opts(Method::Radau));
    let auto = simulate(&p, &[], &opts(Method::Auto));
    let end = |s: &model::simulation::Simulation| match s.status {
        dde::Status::StepTooSmall { t, .. } | dde::Status::NotFinite { t } => t,
        ref other => panic!("expected a blow-up, got {other}"),
    };
    let (tr, ta) = (end(&radau), end(&auto));
    eprintln!(
        "radau {} at {tr} after {} steps, auto at {ta}",
        radau.status, radau.steps
    );
    assert!((tr - ta).abs() < 1e-3, "{tr} vs {ta}");
    assert!(
        radau.steps + radau.rejected < 20_000,
        "{} steps",
        radau.steps
    );
}
