//! Periodic orbits of eq. (7): branches from the Hopf points of the sliding equilibrium,
//! checked against the normal form (amplitude ~ sqrt of the distance), long simulations,
//! the time integrator's monodromy, and the defining properties of a fold.

use dde::DelaySystem;
use integrator::{InitialFunction, Integrator, Method, Options as IntOptions};
use model::criticality::{Branch as Side, CriticalityOptions, classify_hopf_point};
use model::periodic_orbit::{
    LuGreBranch, LuGrePeriodic, PeriodicOrbitError, PeriodicOrbitOptions, Start,
    periodic_orbit_branches,
};
use model::simulation::{HistorySnapshot, InitialHistory, SimulationOptions, simulate};
use model::{LuGre, Params};
use num_complex::Complex64;
use std::sync::Arc;

fn paper(kc1: f64) -> Params {
    Params {
        kc1,
        t1: 0.75,
        ..Params::paper()
    }
}

/// The upper branch of `kc1` in `range`, exact law (`ε = 0`), a mesh of `intervals`.
/// The continuation's default largest step.
fn default_step_max() -> f64 {
    periodic::Options::default().step_max
}

fn upper_branch(kc1: f64, range: (f64, f64), intervals: usize, max_points: usize) -> LuGreBranch {
    upper_branch_with(kc1, range, intervals, max_points, default_step_max())
}

fn upper_branch_with(
    kc1: f64,
    range: (f64, f64),
    intervals: usize,
    max_points: usize,
    step_max: f64,
) -> LuGreBranch {
    upper_branch_at(&paper(kc1), range, intervals, max_points, step_max)
}

/// The upper branch of the parameters `p` (any delay), exact law.
fn upper_branch_at(
    p: &Params,
    range: (f64, f64),
    intervals: usize,
    max_points: usize,
    step_max: f64,
) -> LuGreBranch {
    let opts = PeriodicOrbitOptions {
        range,
        start: Start::Upper,
        smoothing: 0.0,
        numerics: periodic::Options {
            intervals,
            max_points,
            step: step_max.min(0.01),
            step_max,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut b = periodic_orbit_branches(p, &opts).unwrap();
    assert_eq!(b.len(), 1);
    b.remove(0)
}

/// The branches of `p` from the Hopf points `start` in `range`, |vr| smoothed with ε = 1e-4
/// (stick–slip orbits), on `intervals` intervals.
fn smoothed_branches(
    p: &Params,
    start: Start,
    range: (f64, f64),
    intervals: usize,
) -> Vec<LuGreBranch> {
    let opts = PeriodicOrbitOptions {
        range,
        start,
        smoothing: 1e-4,
        numerics: periodic::Options {
            intervals,
            ..Default::default()
        },
        ..Default::default()
    };
    periodic_orbit_branches(p, &opts).unwrap()
}

/// The parameter values of a branch's special points of `kind`, in increasing order.
fn special_params(b: &LuGreBranch, kind: periodic::SpecialKind) -> Vec<f64> {
    let mut v: Vec<f64> = b
        .branch
        .special
        .iter()
        .filter(|s| s.kind == kind)
        .map(|s| s.param)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// kc1 = 9, t1 = 0.75 is supercritical at the upper Hopf point: the amplitude of the small
/// cycles is `2 |q_x| sqrt(−Re λ'(vb_c)(vb − vb_c)/Re c1)` to first order, so the ratio to it
/// tends to 1 as the amplitude falls: the relative error is O(A²), i.e. `err / A²` stays
/// bounded (measured 130–145 over A = 6e-4 … 1e-2) while A² changes by 250×.
#[test]
fn amplitude_grows_like_the_normal_form_predicts() {
    let b = upper_branch_with(9.0, (0.1, 0.2), 40, 14, 0.002);
    let h = classify_hopf_point(
        &Params {
            vb: b.hopf_param,
            ..paper(9.0)
        },
        b.omega,
        Side::Upper,
        &CriticalityOptions::default(),
    )
    .unwrap();
    let mut ratios = Vec::new();
    for s in b.points.iter().filter(|s| s.amplitude < 0.01) {
        let pred = h
            .predicted_amplitude(s.param)
            .expect("a cycle on this side");
        let err = (s.amplitude / pred - 1.0).abs();
        ratios.push((s.amplitude, err / (s.amplitude * s.amplitude)));
        // the `amplitude_coeff` column is the limit of A / sqrt(|vb − vb_c|) along the branch
        let coeff = s.amplitude / (s.param - b.hopf_param).abs().sqrt();
        let rel = (coeff / h.amplitude_coeff() - 1.0).abs();
        assert!(
            rel < 300.0 * s.amplitude * s.amplitude,
            "A {}: {rel}",
            s.amplitude
        );
    }
    eprintln!("(A, err/A²): {ratios:?}");
    let checked = ratios.len();
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(l, h), r| {
        (l.min(r.1), h.max(r.1))
    });
    assert!(
        hi < 300.0 && hi < 1.5 * lo,
        "err/A² not bounded: {ratios:?}"
    );
    let span = ratios.iter().map(|r| r.0).fold(0.0, f64::max)
        / ratios.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
    assert!(span > 5.0, "amplitudes span only {span}x: {ratios:?}");
    assert!(checked >= 4, "only {checked} small-amplitude points");
}

/// Stable pure-slip orbits match long simulations of the same vb in amplitude and period.
#[test]
fn stable_pure_slip_orbits_match_simulations() {
    stable_pure_slip_orbits_match_simulations_at(&paper(9.0), (0.1, 0.2), 60);
}

/// The same at other delays and gains: t1 = 1.5 (kc1 = 3 and 6: periods 5.2 and 4.1, the
/// delay a third of the period) and t1 = 0.3 with kc1 = 9.
#[test]
fn stable_pure_slip_orbits_match_simulations_at_other_delays() {
    for (t1, kc1) in [(1.5, 3.0), (1.5, 6.0), (0.3, 9.0)] {
        let p = Params {
            kc1,
            t1,
            ..Params::paper()
        };
        stable_pure_slip_orbits_match_simulations_at(&p, (0.05, 1.0), 80);
    }
}

fn stable_pure_slip_orbits_match_simulations_at(
    base: &Params,
    range: (f64, f64),
    max_points: usize,
) {
    let b = upper_branch_at(base, range, 40, max_points, default_step_max());
    let mut checked = 0;
    for (s, pt) in b
        .points
        .iter()
        .zip(&b.branch.points)
        .filter(|(s, _)| !s.stick && s.stable && s.mu.norm() < 0.5 && s.amplitude > 0.03)
        .step_by(4)
        .take(2)
    {
        let p = Params {
            vb: s.param,
            ..*base
        };
        // start on the orbit (600 samples over a delay or a period, whichever is longer): a
        // stable cycle past a fold coexists with the stable equilibrium
        let span = p.t1.max(pt.orbit.period);
        let times: Vec<f64> = (0..=600).map(|k| span * (k as f64 / 600.0 - 1.0)).collect();
        let states = times
            .iter()
            .map(|&t| {
                let mut y = [0.0; 3];
                pt.orbit.eval((t / pt.orbit.period).rem_euclid(1.0), &mut y);
                y
            })
            .collect();
        let sim = simulate(
            &p,
            &[],
            &SimulationOptions {
                t_end: 300.0,
                settle: 200.0,
                rtol: 1e-11,
                atol: 1e-13,
                initial: InitialHistory::Previous(HistorySnapshot { times, states }),
                ..SimulationOptions::default()
            },
        );
        assert!(sim.status.is_ok(), "{}", sim.status);
        let period = sim.summary.period.expect("oscillating");
        assert!(
            (sim.summary.amplitude - s.amplitude).abs() <= 1e-5 * s.amplitude,
            "vb {}: amplitude {} vs simulated {}",
            s.param,
            s.amplitude,
            sim.summary.amplitude
        );
        assert!(
            (period - s.period).abs() <= 1e-5 * s.period,
            "vb {}: period {} vs simulated {period}",
            s.param,
            s.period
        );
        assert!((sim.summary.u_max - s.u_max).abs() <= 1e-5 * s.u_max.abs().max(1e-2));
        checked += 1;
    }
    assert!(
        checked >= 1,
        "no stable pure-slip point checked at kc1 {} t1 {}",
        base.kc1,
        base.t1
    );
}

/// The dominant multipliers against the monodromy of the integrator's flow map: the state of
/// eq. (7) is `(x on [−t1, 0], u(0), z(0))` (only x enters delayed); x-histories are
/// Chebyshev interpolants on `n` points, each basis function (and u(0), z(0)) is perturbed by
/// `±δ`, eq. (7) integrated over one period (Radau, rtol 1e-13), and the new state sampled at
/// the same points: central differences give the `(n + 2)²` matrix.
#[test]
fn multipliers_match_the_integrators_monodromy() {
    multipliers_match_the_monodromy_at(&paper(9.0), (0.1, 0.2), 30, 0.03, 14, 0.05);
}

/// The same with the delay longer than the period (t1 = 8, kc1 = 1.5: T ≈ 5.5, an unstable
/// pure-slip orbit, the history a Chebyshev interpolant on 60 points) and at t1 = 1.5: the
/// multipliers of modulus > 0.1 (at t1 = 8 one of modulus 0.06 differs by 2.4e-6, where the
/// trivial multiplier of the difference quotients is off by 7e-7).
#[test]
fn multipliers_match_the_integrators_monodromy_at_other_delays() {
    for (t1, kc1, n) in [(8.0, 1.5, 60), (1.5, 6.0, 20)] {
        let p = Params {
            kc1,
            t1,
            ..Params::paper()
        };
        multipliers_match_the_monodromy_at(&p, (0.05, 1.0), 30, 0.01, n, 0.1);
    }
}

fn multipliers_match_the_monodromy_at(
    base: &Params,
    range: (f64, f64),
    max_points: usize,
    min_amplitude: f64,
    n: usize,
    min_modulus: f64,
) {
    let b = upper_branch_at(base, range, 40, max_points, default_step_max());
    let pt = b
        .branch
        .points
        .iter()
        .rev()
        .find(|pt| {
            pt.orbit.amplitude(0) > min_amplitude && pt.orbit.extrema(1).1 < pt.orbit.param - 0.01
        })
        .expect("a pure-slip point");
    let orbit = pt.orbit.clone();
    let fl = pt.floquet.clone().unwrap();
    let p = Params {
        vb: orbit.param,
        ..*base
    };
    let (t1, period) = (p.t1, orbit.period);
    eprintln!(
        "kc1 {} t1 {t1}: vb {} period {period} amplitude {}",
        p.kc1,
        p.vb,
        orbit.amplitude(0)
    );
    let nodes: Vec<f64> = (0..n)
        .map(|j| -0.5 * t1 * (1.0 - (std::f64::consts::PI * j as f64 / (n - 1) as f64).cos()))
        .collect(); // from 0 down to −t1
    let lagrange = {
        let nodes = nodes.clone();
        move |j: usize, s: f64| -> f64 {
            nodes
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != j)
                .map(|(_, &tk)| (s - tk) / (nodes[j] - tk))
                .product()
        }
    };
    let orbit_at = {
        let orbit = orbit.clone();
        move |t: f64, out: &mut [f64]| {
            let s = (t / orbit.period).rem_euclid(1.0);
            orbit.eval(s, out);
        }
    };
    let sys = LuGre::new(p).unwrap();
    let flow = |k: usize, delta: f64| -> Vec<f64> {
        let orbit_at = orbit_at.clone();
        let lagrange = lagrange.clone();
        let phi = move |s: f64, out: &mut [f64]| {
            orbit_at(s, out);
            if k < n {
                out[0] += delta * lagrange(k, s);
            } else {
                out[k - n + 1] += delta;
            }
        };
        let opts = IntOptions {
            rtol: 1e-13,
            atol: 1e-15,
            method: Method::Radau,
            ..IntOptions::default()
        };
        let mut it = Integrator::new(
            sys.clone(),
            0.0,
            InitialFunction::Function(Arc::new(phi)),
            opts,
        );
        let st = it.advance_to(period, &mut |_| {});
        assert!(st.is_ok(), "{st}");
        let mut out = Vec::with_capacity(n + 2);
        let mut y = [0.0; 3];
        for &tj in &nodes {
            it.history_at(period + tj, &mut y);
            out.push(y[0]);
        }
        out.push(it.state()[1]);
        out.push(it.state()[2]);
        out
    };
    let delta = 1e-5;
    let dim = n + 2;
    let mut m = faer::Mat::<f64>::zeros(dim, dim);
    for k in 0..dim {
        let (a, b) = (flow(k, delta), flow(k, -delta));
        for r in 0..dim {
            m[(r, k)] = (a[r] - b[r]) / (2.0 * delta);
        }
    }
    let _ = sys.dim();
    let mut fd: Vec<Complex64> = m
        .as_ref()
        .eigenvalues()
        .unwrap()
        .into_iter()
        .map(|c| Complex64::new(c.re, c.im))
        .collect();
    fd.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    // the collocation multipliers of modulus > min_modulus each have a partner in the FD set
    let mut checked = 0;
    for mu in fl.multipliers.iter().filter(|m| m.norm() > min_modulus) {
        let best = fd
            .iter()
            .map(|f| (f - mu).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            best < 1e-6,
            "multiplier {mu} has no FD partner within 1e-6 ({best:e}); fd {:?}",
            &fd[..4]
        );
        checked += 1;
    }
    assert!(checked >= 2, "{:?}", fl.multipliers);
}

/// kc1 = 1 (subcritical): the unstable pure-slip cycles from the upper Hopf point turn at a
/// fold. The refined fold is a turning point of the parameter to 1e-8 (no branch point lies
/// beyond it, the tangent's parameter component vanishes) and has a second multiplier at +1.
#[test]
fn refined_fold_is_a_turning_point_with_multiplier_one() {
    let b = upper_branch(1.0, (0.15, 0.45), 40, 45);
    let fold = b
        .branch
        .special
        .iter()
        .find(|s| s.kind == periodic::SpecialKind::Fold)
        .expect("a fold");
    assert!(fold.refined);
    assert!(
        fold.residual.abs() < 1e-8,
        "tangent component {}",
        fold.residual
    );
    let pmax = b.points.iter().map(|s| s.param).fold(f64::MIN, f64::max);
    assert!(
        pmax <= fold.param + 1e-8,
        "a point at {pmax} beyond the fold {}",
        fold.param
    );
    // the points next to the fold approach it quadratically in the arclength: the two nearest
    // lie within 1e-4
    assert!(fold.param - pmax < 1e-4, "{} vs {pmax}", fold.param);
    let orbit = fold.orbit.as_ref().unwrap();
    let prob = periodic::AutoDiffProblem(
        model::periodic_orbit::LuGrePeriodic::new(paper(1.0), "vb", 0.0).unwrap(),
    );
    let f = periodic::floquet(&prob, orbit).unwrap();
    eprintln!(
        "fold multipliers {:?} defect {:e}",
        f.multipliers.iter().take(4).collect::<Vec<_>>(),
        f.trivial_defect
    );
    let near_one = f.closest(Complex64::new(1.0, 0.0)).unwrap();
    // the double multiplier at 1 (a Jordan block) splits like the square root of the
    // discretisation and rounding errors, into a real or a complex pair
    assert!(
        (near_one - 1.0).norm() < 1e-4,
        "second multiplier {near_one}"
    );
    assert!(f.trivial_defect < 1e-4);
    eprintln!(
        "fold at vb = {:.10}, period {:.6}, multiplier {near_one}, trivial defect {:e}",
        fold.param, fold.period, f.trivial_defect
    );
}

/// kc1 = 9 (pure slip, so the exact law converges): two period doublings on the branch from
/// the upper Hopf point. Each refined one has a multiplier at −1 to 1e-8 (the residual), the
/// multipliers recomputed independently at the refined orbit put one at −1 to 1e-6, the branch
/// points on either side have their multiplier nearest −1 on opposite sides of it (a
/// crossing), and the locations agree with DDE-BIFTOOL's (ε = 1e-4, L = 80: 0.054689641 and
/// 0.08953 ± 2e-5) to the 1e-3 the mesh allows.
#[test]
fn refined_period_doublings_have_a_multiplier_at_minus_one() {
    let b = upper_branch(9.0, (0.045, 0.2), 40, 400);
    let pds: Vec<_> = b
        .branch
        .special
        .iter()
        .filter(|s| s.kind == periodic::SpecialKind::PeriodDoubling)
        .collect();
    assert_eq!(pds.len(), 2, "{:?}", b.branch.special);
    let prob = periodic::AutoDiffProblem(
        model::periodic_orbit::LuGrePeriodic::new(paper(9.0), "vb", 0.0).unwrap(),
    );
    let near_minus_one = |o: &periodic::Orbit| -> f64 {
        let f = periodic::floquet(&prob, o).unwrap();
        f.closest_real(-1.0).expect("a real multiplier near -1")
    };
    let mut at = Vec::new();
    for pd in &pds {
        assert!(pd.refined, "{pd:?}");
        assert!(pd.residual.abs() < 1e-8, "mu + 1 = {}", pd.residual);
        let m = near_minus_one(pd.orbit.as_ref().unwrap());
        assert!((m + 1.0).abs() < 1e-6, "recomputed multiplier {m}");
        let (a, c) = (&b.branch.points[pd.after], &b.branch.points[pd.after + 1]);
        let (ma, mc) = (near_minus_one(&a.orbit), near_minus_one(&c.orbit));
        assert!(
            (ma + 1.0) * (mc + 1.0) < 0.0,
            "no crossing of -1 between {} ({ma}) and {} ({mc})",
            a.orbit.param,
            c.orbit.param
        );
        let (lo, hi) = (
            a.orbit.param.min(c.orbit.param),
            a.orbit.param.max(c.orbit.param),
        );
        assert!(
            pd.param >= lo && pd.param <= hi,
            "{} not in [{lo}, {hi}]",
            pd.param
        );
        eprintln!(
            "period doubling at vb = {:.9}, recomputed mu {m:.12}",
            pd.param
        );
        at.push(pd.param);
    }
    at.sort_by(f64::total_cmp);
    assert!((at[0] - 0.054689641).abs() < 1e-3, "{at:?}");
    assert!((at[1] - 0.08953).abs() < 1e-3, "{at:?}");
}

/// Stick–slip period doublings (kc1 = 4, ε = 1e-4): there a real multiplier crosses −1 within
/// a step in which two other real ones below −1 meet and leave as a complex pair, so the test
/// function of the multiplier nearest −1 shows no sign change over the step. Every period
/// doubling is still refined (a recomputed multiplier at −1 to 1e-6), the meeting pair is
/// not reported as a crossing (no torus), and the doublings agree between L = 40 and L = 60
/// to 1e-8 (measured: 0.0247765595 at L = 40, 60 and 80, to 1.2e-10).
#[test]
fn stick_slip_period_doublings_are_refined_on_any_mesh() {
    let prob = periodic::AutoDiffProblem(
        model::periodic_orbit::LuGrePeriodic::new(paper(4.0), "vb", 1e-4).unwrap(),
    );
    let mut low = Vec::new();
    for intervals in [40, 60] {
        let mut bs = smoothed_branches(&paper(4.0), Start::Upper, (0.02, 0.6), intervals);
        assert_eq!(bs.len(), 1);
        let b = bs.remove(0);
        assert!(
            b.branch
                .special
                .iter()
                .all(|s| s.kind != periodic::SpecialKind::Torus),
            "L = {intervals}: {:?}",
            b.branch.special
        );
        let pds: Vec<_> = b
            .branch
            .special
            .iter()
            .filter(|s| s.kind == periodic::SpecialKind::PeriodDoubling)
            .collect();
        assert_eq!(pds.len(), 2, "L = {intervals}: {:?}", b.branch.special);
        for pd in &pds {
            assert!(pd.refined, "L = {intervals}: {pd:?}");
            let f = periodic::floquet(&prob, pd.orbit.as_ref().unwrap()).unwrap();
            let m = f.closest_real(-1.0).expect("a real multiplier near -1");
            assert!(
                (m + 1.0).abs() < 1e-6,
                "L = {intervals}: recomputed multiplier {m}"
            );
        }
        let at = pds.iter().map(|p| p.param).fold(f64::INFINITY, f64::min);
        eprintln!(
            "L = {intervals}: period doublings {:?}",
            pds.iter().map(|p| p.param).collect::<Vec<_>>()
        );
        low.push(at);
    }
    assert!((low[0] - low[1]).abs() < 1e-8, "{low:?}");
    assert!((low[0] - 0.0247765595).abs() < 1e-8, "{low:?}");
}

/// Another delay, both Hopf points (t1 = 0.3, kc1 = 6, ε = 1e-4, L = 40): the branch from the
/// lower Hopf point and the one from the upper Hopf point are the same curve run both ways, so
/// their refined period doublings must agree. At the one near vb = 0.01756 the correction at
/// half the bracketing step needs more than chord steps from one LU; every period doubling is
/// refined to a multiplier −1 (to 1e-7; measured 4.9e-8 where the test function is steep and
/// the parameter converged to 1e-10) and the two runs agree to 2e-6 (measured 2.5e-9 and
/// 1.8e-6: the mesh adapts along each run's own path).
#[test]
fn period_doublings_agree_between_the_branches_from_both_hopf_points() {
    both_way_doublings(0.3, 6.0, 40, 2, 2e-6);
}

/// A random point of the sweep box (t1 = 0.213, kc1 = 2.45, n0 = 0.457, σ0 = 42.9, σ1 = 14.6,
/// ξ = 0.0376) at the config defaults (exact law, L = 80, mesh adaptation): its two branches
/// are one curve run both ways and must give the same period doublings. Branch 1 steps 4.6e-3
/// in vb past the one near vb = 0.02662, and refined on the mesh adapted to the orbit before
/// the step it came out at 0.0266086 against branch 0's 0.0266152 (an independent RK4 shooting
/// gives 0.0266151); refined again on a mesh for the refined orbit the two agree to 1e-8.
#[test]
fn period_doublings_after_a_long_step_are_refined_on_a_mesh_for_their_orbit() {
    let p = Params {
        kc1: 2.44741,
        t1: 0.212683,
        n0: 0.457365,
        sigma0: 42.8973,
        sigma1: 14.5712,
        xi: 0.0375802,
        ..Params::paper()
    };
    let opts = PeriodicOrbitOptions {
        range: (0.005, 1.0),
        start: Start::All,
        numerics: periodic::Options {
            max_points: 400,
            ..Default::default()
        },
        ..Default::default()
    };
    let bs = periodic_orbit_branches(&p, &opts).unwrap();
    assert_eq!(bs.len(), 2);
    let pd = periodic::SpecialKind::PeriodDoubling;
    let at: Vec<Vec<f64>> = bs.iter().map(|b| special_params(b, pd)).collect();
    eprintln!("period doublings {at:?}");
    assert_eq!(at[0].len(), 2, "{at:?}");
    assert_eq!(at[1].len(), 2, "{at:?}");
    for (a, b) in at[0].iter().zip(&at[1]) {
        assert!((a - b).abs() < 1e-7, "{at:?}");
    }
    assert!((at[0][1] - 0.0266151).abs() < 1e-6, "{at:?}");
}

/// The branches from both Hopf points of `paper(kc1)` at `t1` (ε = 1e-4, `intervals`), the
/// same curve run both ways: each has `count` period doublings, every one refined to a
/// multiplier −1 (1e-7), and they agree between the two runs to `tol`.
fn both_way_doublings(
    t1: f64,
    kc1: f64,
    intervals: usize,
    count: usize,
    tol: f64,
) -> Vec<LuGreBranch> {
    let p = Params { t1, ..paper(kc1) };
    let bs = smoothed_branches(&p, Start::All, (0.005, 1.0), intervals);
    assert_eq!(bs.len(), 2);
    let pd = periodic::SpecialKind::PeriodDoubling;
    for s in bs.iter().flat_map(|b| &b.branch.special) {
        assert!(
            s.kind != pd || (s.refined && s.residual.abs() < 1e-7),
            "{s:?}"
        );
    }
    let at: Vec<Vec<f64>> = bs.iter().map(|b| special_params(b, pd)).collect();
    eprintln!("t1 {t1}, kc1 {kc1}: period doublings {at:?}");
    assert_eq!(at[0].len(), count, "{at:?}");
    assert_eq!(at[1].len(), count, "{at:?}");
    for (a, b) in at[0].iter().zip(&at[1]) {
        assert!((a - b).abs() < tol, "{at:?}");
    }
    bs
}

/// The branch from the lower Hopf point at t1 = 0.3, kc1 = 1 (ε = 1e-4, L = 40 and 80) runs up
/// through the fold near vb = 0.4614 and down to the upper Hopf point, where it passes through
/// zero amplitude (the parameter turns there, and the orbit comes back reversed): it ends at
/// that Hopf point of the smoothed law, reports it as such and not as a fold (to 1e-9;
/// measured 1.6e-11 and 1.3e-12), and has the folds of the branch from the upper Hopf point
/// (to 1e-6; measured 4.9e-8). At L = 80 the turn falls on the step into the smallest orbit
/// (7e-4), whose refinement does not converge; the reversal of the orbit's deviation from its
/// mean across the turn shows the passage on either mesh.
#[test]
fn a_branch_ends_where_it_passes_through_the_other_hopf_point() {
    let p = Params {
        t1: 0.3,
        ..paper(1.0)
    };
    for l in [40, 80] {
        let bs = smoothed_branches(&p, Start::All, (0.005, 1.0), l);
        assert_eq!(bs.len(), 2);
        let (lower, upper) = if bs[0].hopf_param < bs[1].hopf_param {
            (&bs[0], &bs[1])
        } else {
            (&bs[1], &bs[0])
        };
        let periodic::EndReason::Hopf { param } = lower.branch.end else {
            panic!("L {l}: end {:?}", lower.branch.end);
        };
        eprintln!(
            "L {l}: lower branch: {} points, ends at {param} (upper Hopf point {}); folds {:?} / {:?}",
            lower.branch.points.len(),
            upper.hopf_param,
            special_params(lower, periodic::SpecialKind::Fold),
            special_params(upper, periodic::SpecialKind::Fold)
        );
        assert!(
            (param - upper.hopf_param).abs() < 1e-9,
            "L {l}: {param} vs {}",
            upper.hopf_param
        );
        let (fl, fu) = (
            special_params(lower, periodic::SpecialKind::Fold),
            special_params(upper, periodic::SpecialKind::Fold),
        );
        assert_eq!(fl.len(), fu.len(), "L {l}: {fl:?} vs {fu:?}");
        for (a, b) in fl.iter().zip(&fu) {
            assert!((a - b).abs() < 1e-6, "L {l}: {fl:?} vs {fu:?}");
        }
        assert!(
            lower.branch.points.len() < 2 * upper.branch.points.len(),
            "L {l}: the branch ran on past the Hopf point: {} points against {}",
            lower.branch.points.len(),
            upper.branch.points.len()
        );
    }
}

#[test]
fn bad_options_are_errors() {
    let p = paper(1.0);
    let check = |opts: PeriodicOrbitOptions, class: &str| {
        let e = periodic_orbit_branches(&p, &opts).unwrap_err();
        assert_eq!(e.class(), class, "{e}");
    };
    let mut o = PeriodicOrbitOptions::default();
    o.numerics.degree = 0;
    check(o, "invalid_option");
    check(
        PeriodicOrbitOptions {
            smoothing: -1e-4,
            ..Default::default()
        },
        "invalid_option",
    );
    check(
        PeriodicOrbitOptions {
            param: "speed".into(),
            ..Default::default()
        },
        "invalid_option",
    );
    check(
        PeriodicOrbitOptions {
            range: (0.5, 0.9),
            ..Default::default()
        },
        "no_hopf_point",
    );
    check(
        PeriodicOrbitOptions {
            range: (0.2, 0.1),
            ..Default::default()
        },
        "invalid_option",
    );
    assert!(matches!(
        periodic_orbit_branches(
            &Params { mu_s: -1.0, ..p },
            &PeriodicOrbitOptions::default()
        ),
        Err(PeriodicOrbitError::Param(_))
    ));
}

/// ε = 0 evaluates eq. (7) bit for bit as without the option; ε > 0 only through |vr|.
#[test]
fn smoothing_zero_is_the_exact_law() {
    let p = paper(4.0);
    let a = LuGre::new(p).unwrap();
    let b = LuGre::with_smoothing(p, 0.0).unwrap();
    let c = LuGre::with_smoothing(p, 1e-3).unwrap();
    for (x, u, z, xd) in [
        (0.1, 0.0, 0.002, 0.12),
        (0.2, 0.18, -0.001, 0.1),
        (0.0, 0.5, 0.003, 0.0),
    ] {
        let (mut fa, mut fb, mut fc) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        a.rhs(0.0, &[x, u, z], &[xd, 0.0, 0.0], &mut fa);
        b.rhs(0.0, &[x, u, z], &[xd, 0.0, 0.0], &mut fb);
        c.rhs(0.0, &[x, u, z], &[xd, 0.0, 0.0], &mut fc);
        assert_eq!(fa, fb);
        let vr: f64 = p.vb - u;
        let g = model::friction::stribeck(&p, vr);
        let dz = -p.sigma0 * z * ((vr * vr + 1e-6).sqrt() - vr.abs()) / g;
        assert!((fc[2] - fa[2] - dz).abs() < 1e-14);
        let (mut ja, mut jd, mut fx, mut fdd) = ([0.0; 9], [0.0; 9], [0.0; 9], [0.0; 9]);
        c.jacobians(0.0, &[x, u, z], &[xd, 0.0, 0.0], &mut ja, &mut jd);
        dde::fd_jacobians(&c, 0.0, &[x, u, z], &[xd, 0.0, 0.0], &mut fx, &mut fdd);
        for i in 0..9 {
            assert!(
                (ja[i] - fx[i]).abs() < 1e-6 * (1.0 + fx[i].abs()),
                "{i}: {} {}",
                ja[i],
                fx[i]
            );
        }
    }
    assert!(LuGre::with_smoothing(p, -1.0).is_err());
    assert!(LuGre::with_smoothing(p, f64::NAN).is_err());
}

/// The AD derivatives of the continued-parameter problem match central differences, for
/// every parameter, smoothing on and off.
#[test]
fn continued_parameter_derivatives_match_differences() {
    use periodic::Problem;
    let p = paper(4.0);
    for name in model::PARAM_NAMES {
        for eps in [0.0, 1e-3] {
            let prob = periodic::AutoDiffProblem(
                model::periodic_orbit::LuGrePeriodic::new(p, name, eps).unwrap(),
            );
            let pv = p.get(name).unwrap();
            let (x, xd) = ([0.11, 0.05, 0.0021], [0.09, 0.0, 0.0]);
            let (mut f, mut jx, mut jd, mut jp) = ([0.0; 3], [0.0; 9], [0.0; 9], [0.0; 3]);
            prob.derivatives(&x, &xd, pv, &mut f, &mut jx, &mut jd, &mut jp);
            let h = 1e-6 * pv.abs().max(1e-2);
            let (mut fp, mut fm) = ([0.0; 3], [0.0; 3]);
            prob.rhs(&x, &xd, pv + h, &mut fp);
            prob.rhs(&x, &xd, pv - h, &mut fm);
            for i in 0..3 {
                let fdv = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (jp[i] - fdv).abs() < 1e-6 * (1.0 + fdv.abs()),
                    "{name} eps {eps} [{i}]: {} vs {fdv}",
                    jp[i]
                );
            }
            let mut ff = [0.0; 3];
            prob.rhs(&x, &xd, pv, &mut ff);
            assert_eq!(f, ff);
        }
    }
}

/// `mesh_tol`: on the kc1 = 1 branch (ε = 1e-4) from a coarse mesh of L = 16 the number of
/// intervals is raised where the error estimate stays above the tolerance after
/// equidistribution, up to `max_intervals`; the fold of cycles then moves towards the one of
/// a fine fixed mesh (L = 80), and the error estimate of the last orbit is within the
/// tolerance or the mesh is at its ceiling.
#[test]
fn mesh_tol_raises_the_intervals_and_the_fold_converges() {
    let run = |intervals: usize, mesh_tol: f64| {
        let opts = PeriodicOrbitOptions {
            range: (0.15, 0.45),
            start: Start::Upper,
            smoothing: 1e-4,
            numerics: periodic::Options {
                intervals,
                max_points: 400,
                multipliers: false,
                mesh_tol,
                max_intervals: 64,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut b = periodic_orbit_branches(&paper(1.0), &opts).unwrap();
        b.remove(0)
    };
    let fold = |b: &LuGreBranch| {
        b.branch
            .special
            .iter()
            .find(|s| s.kind == periodic::SpecialKind::Fold)
            .map(|s| s.param)
            .expect("a fold")
    };
    let fine = run(80, 0.0);
    let coarse = run(16, 0.0);
    let raised = run(16, 1e-7);
    let ls: Vec<usize> = raised
        .branch
        .points
        .iter()
        .map(|p| p.orbit.mesh.intervals())
        .collect();
    let (f80, f16, fr) = (fold(&fine), fold(&coarse), fold(&raised));
    let last = &raised.branch.points.last().unwrap().orbit;
    let est = last.mesh.error_estimate(&last.profile, 3);
    eprintln!(
        "fold: L = 80 {f80:.10}, L = 16 {f16:.10} ({:.1e}), raised {fr:.10} ({:.1e}); \
         intervals {} -> {}, {} raises; last error estimate {est:.2e}",
        f16 - f80,
        fr - f80,
        ls[0],
        ls[ls.len() - 1],
        raised.branch.stats.mesh_refinements
    );
    assert!(raised.branch.stats.mesh_refinements > 0);
    assert!(ls.windows(2).all(|w| w[1] >= w[0]), "L never falls: {ls:?}");
    assert!(*ls.last().unwrap() > 16 && *ls.last().unwrap() <= 64);
    assert!(est <= 1e-7 || *ls.last().unwrap() == 64, "{est}");
    // measured: 1.4e-10 against 1.3e-6 on the fixed coarse mesh
    assert!(
        (fr - f80).abs() < 1e-3 * (f16 - f80).abs(),
        "{fr} {f16} {f80}"
    );
    // without mesh_tol the mesh keeps its intervals
    assert!(
        coarse
            .branch
            .points
            .iter()
            .all(|p| p.orbit.mesh.intervals() == 16)
    );
}

/// The Hopf points of the smoothed law (`LuGrePeriodic::hopf_near`, the characteristic
/// equation at its equilibrium) are where the collocated branches of the other Hopf point end
/// (extrapolated from their orbits): two independent routes. At the lower Hopf points the
/// smoothing ε = 1e-4 moves them by more than 1e-6 from the exact law's, so the check
/// separates the two laws.
#[test]
fn branches_end_at_the_hopf_points_of_the_smoothed_law() {
    for kc1 in [4.0, 9.0] {
        let p = paper(kc1);
        let bs = smoothed_branches(&p, Start::All, (0.02, 0.6), 40);
        assert_eq!(bs.len(), 2, "kc1 {kc1}");
        let exact = model::periodic_orbit::hopf_points(
            &Params { vb: 0.02, ..p },
            &PeriodicOrbitOptions {
                range: (0.02, 0.6),
                ..Default::default()
            },
        )
        .unwrap();
        for (b, other) in [(&bs[0], &bs[1]), (&bs[1], &bs[0])] {
            let periodic::EndReason::Hopf { param } = b.branch.end else {
                panic!("kc1 {kc1}: end {:?}", b.branch.end);
            };
            let law = exact
                .iter()
                .map(|h| h.param)
                .min_by(|a, c| (a - param).abs().total_cmp(&(c - param).abs()))
                .unwrap();
            eprintln!(
                "kc1 {kc1}: branch from {:.12} ends at {param:.12}; smoothed Hopf {:.12}, exact law {law:.12}",
                b.hopf_param, other.hopf_param
            );
            assert!(
                (param - other.hopf_param).abs() < 1e-9,
                "kc1 {kc1}: {param} vs {}",
                other.hopf_param
            );
        }
        let lower = bs
            .iter()
            .map(|b| b.hopf_param)
            .fold(f64::INFINITY, f64::min);
        let law = exact.iter().map(|h| h.param).fold(f64::INFINITY, f64::min);
        assert!((lower - law).abs() > 1e-6, "kc1 {kc1}: {lower} vs {law}");
        // as ε → 0 the characteristic-equation Newton lands on the exact law's Hopf points
        // (the stability crate's critical velocities)
        let nearly_exact = LuGrePeriodic::new(Params { vb: 0.02, ..p }, "vb", 1e-9).unwrap();
        for h in &exact {
            let m = nearly_exact.hopf_near(h);
            assert!(
                (m.param - h.param).abs() < 1e-12 && (m.omega - h.omega).abs() < 1e-11,
                "kc1 {kc1}: {m:?} vs {h:?}"
            );
        }
    }
}

/// Next to the small hysteresis loops of stick–slip cycles a fold and a period doubling can
/// fall into one continuation step; both are refined. At t1 = 1.5, kc1 = 3 (ε = 1e-4, L = 80)
/// the branches from both Hopf points run over the same curve with its folds near vb = 0.0352
/// and 0.0372 and four period doublings; on the upper one the doubling at 0.03601 shares its
/// step with the fold at 0.03523. The two runs agree to 5e-5 (measured 3e-11, 3.1e-7, 1.6e-5,
/// 3.0e-6: the mesh adapts along each run's own path, and these stick–slip doublings move with
/// it).
#[test]
fn a_fold_and_a_period_doubling_in_one_step_are_both_refined() {
    let bs = both_way_doublings(1.5, 3.0, 80, 4, 5e-5);
    let pd = periodic::SpecialKind::PeriodDoubling;
    let same_step = bs
        .iter()
        .flat_map(|b| {
            let s = &b.branch.special;
            s.iter().filter(move |a| {
                a.kind == pd
                    && s.iter()
                        .any(|f| f.kind == periodic::SpecialKind::Fold && f.after == a.after)
            })
        })
        .count();
    assert!(same_step >= 1, "no period doubling in a fold's step");
}

/// At t1 = 3, kc1 = 1 (ε = 1e-4, L = 80) the stick–slip part of the upper branch has five
/// period doublings between its small folds; at the end of the step that brackets the one
/// near vb = 0.0242 no nontrivial multiplier above the Arnoldi radius is real (the one that
/// crosses −1 has just left as half of a complex pair), which the refinement must accept.
/// Every one is refined to a multiplier −1.
#[test]
fn stick_slip_period_doublings_at_a_long_delay_are_refined() {
    let p = Params {
        t1: 3.0,
        ..paper(1.0)
    };
    let bs = smoothed_branches(&p, Start::Upper, (0.005, 1.0), 80);
    let pd = periodic::SpecialKind::PeriodDoubling;
    let at = special_params(&bs[0], pd);
    eprintln!("period doublings {at:?}");
    assert!(at.len() >= 4, "{at:?}");
    for s in bs[0].branch.special.iter().filter(|s| s.kind == pd) {
        assert!(s.refined && s.residual.abs() < 1e-7, "{s:?}");
    }
}

/// The Hopf points of the smoothed law (ε = 1e-4) against DDE-BIFTOOL's Hopf system on the
/// same smoothed model (its halting accuracy 1e-9; `docs/perf/ddebiftool.md`), lower and upper,
/// kc1 = 1, 4, 5, 8, 9: to 3e-9 (measured ≤ 1.8e-9; the exact law's lower points are 1.2e-6
/// to 1.1e-4 away).
#[test]
fn smoothed_hopf_points_match_ddebiftool() {
    let peer = [
        (1.0, 0.008432369958, 0.195568647698),
        (4.0, 0.022770394297, 0.168028415422),
        (5.0, 0.027479086548, 0.160998358857),
        (8.0, 0.040282282433, 0.141994002733),
        (9.0, 0.043748313101, 0.135911640502),
    ];
    for (kc1, lower, upper) in peer {
        let p = Params {
            vb: 0.005,
            ..paper(kc1)
        };
        let opts = PeriodicOrbitOptions {
            range: (0.005, 0.6),
            ..Default::default()
        };
        let exact = model::periodic_orbit::hopf_points(&p, &opts).unwrap();
        assert_eq!(exact.len(), 2, "kc1 {kc1}: {exact:?}");
        let smoothed = LuGrePeriodic::new(p, "vb", 1e-4).unwrap();
        for (h, want) in exact.iter().zip([lower, upper]) {
            let got = smoothed.hopf_near(h).param;
            eprintln!(
                "kc1 {kc1}: {got:.12} vs DDE-BIFTOOL {want:.12} (exact law {:.12})",
                h.param
            );
            assert!((got - want).abs() < 3e-9, "kc1 {kc1}: {got} vs {want}");
        }
    }
}

/// A random point of the sweep box at low vb with a stiff bristle, continued in kc1: the
/// smoothing (ε = 1e-4) moves its Hopf point from the exact law's kc1 = 0.3717 to about 0.139,
/// where the smoothed branch emanates. The reported Hopf point is that one: the branch's
/// first points, extrapolated to zero amplitude (A² linear in kc1), land on it, and their
/// period on 2π/ω.
#[test]
fn a_hopf_point_moved_far_by_the_smoothing_is_where_the_branch_starts() {
    let p = Params {
        kc1: 0.0,
        t1: 0.3261,
        vb: 0.005454,
        n0: 1.207,
        xi: 0.03719,
        sigma0: 13830.0,
        sigma1: 11.17,
        sigma2: 0.06576,
        mu_s: 0.3286,
        mu_k: 0.09449,
        vs: 0.1263,
    };
    let exact = PeriodicOrbitOptions {
        param: "kc1".into(),
        range: (-2.0, 15.0),
        start: Start::All,
        smoothing: 0.0,
        numerics: periodic::Options {
            max_points: 3,
            ..Default::default()
        },
        ..Default::default()
    };
    let smoothed = PeriodicOrbitOptions {
        smoothing: 1e-4,
        numerics: periodic::Options {
            max_points: 6,
            ..Default::default()
        },
        ..exact.clone()
    };
    let hopf_exact: Vec<f64> = periodic_orbit_branches(&p, &exact)
        .unwrap()
        .iter()
        .map(|b| b.hopf_param)
        .collect();
    assert!(
        hopf_exact.iter().any(|h| (h - 0.37166).abs() < 1e-4),
        "{hopf_exact:?}"
    );
    let branches = periodic_orbit_branches(&p, &smoothed).unwrap();
    let b = branches
        .iter()
        .find(|b| b.hopf_param < 0.3)
        .unwrap_or_else(|| {
            panic!(
                "no smoothed Hopf point moved off the exact law's: {:?}",
                branches.iter().map(|b| b.hopf_param).collect::<Vec<_>>()
            )
        });
    let (a, c) = (&b.points[1], &b.points[2]);
    let slope = (c.amplitude.powi(2) - a.amplitude.powi(2)) / (c.param - a.param);
    let zero = a.param - a.amplitude.powi(2) / slope;
    assert!(
        (zero - b.hopf_param).abs() < 2e-3,
        "extrapolated {zero} against the reported {}",
        b.hopf_param
    );
    let period = 2.0 * std::f64::consts::PI / b.omega;
    assert!(
        (b.points[0].period - period).abs() < 1e-3 * period,
        "{} against 2π/ω = {period}",
        b.points[0].period
    );
}
