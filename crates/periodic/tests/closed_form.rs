//! A DDE whose periodic solution is known in closed form, and whose Floquet multipliers are
//! the exponentials of the roots of a scalar characteristic equation:
//!
//! ```text
//! x' = J R(τ) x(t − τ) − p (|x|² − 1) x,     J = [[0, −1], [1, 0]],  R(τ) rotation by τ,
//! ```
//!
//! has `x(t) = (cos t, sin t)`, `T = 2π`, for every delay `τ` (also `τ > T`). In the rotating
//! frame `x = e^{it}(1 + w)` the variational equation is autonomous,
//! `a' = −(b(t − τ) − b) − 2p a`, `b' = a(t − τ) − a`, so the multipliers are `e^{2πλ}` with
//! `λ(λ + 2p) + (e^{−λτ} − 1)² = 0`.

use normal_form::Scalar;
use num_complex::Complex64;
use periodic::{
    AutoDiffProblem, GenericProblem, Mesh, Options, Orbit, PeriodicError, continue_orbit, correct,
    floquet,
};
use std::f64::consts::PI;

struct Circle {
    tau: f64,
    /// the radial term `p(1 − p) − |x|²` of [`isola`] instead of `−p(|x|² − 1)`
    isola: bool,
}

/// `x' = J R(τ) x(t − τ) + (p(1 − p) − |x|²) x`: circles of radius `sqrt(p(1 − p))`, `T = 2π`,
/// between the Hopf points `p = 0` and `p = 1`.
fn isola(tau: f64) -> Circle {
    Circle { tau, isola: true }
}

impl GenericProblem for Circle {
    fn dim(&self) -> usize {
        2
    }
    fn n_delays(&self) -> usize {
        1
    }
    fn delays(&self, _p: f64, tau: &mut [f64], dt: &mut [f64]) {
        tau[0] = self.tau;
        dt[0] = 0.0;
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
        let (c, s) = (self.tau.cos(), self.tau.sin());
        let r2 = x[0] * x[0] + x[1] * x[1];
        let r = if self.isola {
            r2 - p * (-p + 1.0)
        } else {
            (r2 - 1.0) * p
        };
        f[0] = -(xd[0] * s + xd[1] * c) - r * x[0];
        f[1] = xd[0] * c - xd[1] * s - r * x[1];
    }
}

fn guess(mesh: &Mesh, p: f64) -> Orbit {
    let profile = (0..mesh.nodes())
        .flat_map(|g| {
            let t = 2.0 * PI * mesh.node_time(g) + 0.3;
            [1.05 * t.cos(), 0.95 * t.sin()]
        })
        .collect();
    Orbit {
        mesh: mesh.clone(),
        profile,
        dim: 2,
        period: 6.0,
        param: p,
    }
}

/// Max error of the corrected profile against (cos(2πs + φ), sin(2πs + φ)) on a fine grid,
/// and the period error.
fn errors(o: &Orbit) -> (f64, f64) {
    let mut x = [0.0; 2];
    o.eval(0.0, &mut x);
    let phi = x[1].atan2(x[0]);
    let mut e: f64 = 0.0;
    for k in 0..=997 {
        let s = k as f64 / 997.0;
        o.eval(s, &mut x);
        let t = 2.0 * PI * s + phi;
        e = e.max((x[0] - t.cos()).abs()).max((x[1] - t.sin()).abs());
    }
    (e, (o.period - 2.0 * PI).abs())
}

fn solve(tau: f64, intervals: usize, degree: usize) -> Orbit {
    let prob = AutoDiffProblem(Circle { tau, isola: false });
    let mesh = Mesh::uniform(intervals, degree);
    correct(&prob, &guess(&mesh, 1.0), &Options::default())
        .unwrap()
        .orbit
}

/// The collocation error falls like `h^{m+1}` (uniform error of the piecewise polynomial of
/// degree m; the mesh-point superconvergence `h^{2m}` is not what a fine grid sees), measured
/// from L = 4 → 8 → 16.
#[test]
fn closed_form_solution_and_convergence_order() {
    for (tau, degree) in [(0.5, 3), (0.5, 4), (7.3, 4)] {
        let errs: Vec<f64> = [4, 8, 16]
            .iter()
            .map(|&l| {
                let o = solve(tau, l, degree);
                let (e, et) = errors(&o);
                e.max(et)
            })
            .collect();
        let order1 = (errs[0] / errs[1]).log2();
        let order2 = (errs[1] / errs[2]).log2();
        let want = degree as f64 + 1.0;
        assert!(
            order2 > want - 0.5 && order1 > want - 1.0,
            "tau {tau} m {degree}: errors {errs:?}, orders {order1:.2} {order2:.2}, want {want}"
        );
        assert!(errs[2] < 1e-4, "{errs:?}");
        eprintln!("tau {tau} m {degree}: errors {errs:?}, orders {order1:.2} {order2:.2}");
    }
    // a fine mesh is exact to ~1e-12
    let (e, et) = errors(&solve(0.5, 40, 5));
    assert!(e < 1e-10 && et < 1e-10, "{e} {et}");
}

/// Roots of `λ(λ + 2p) + (e^{−λτ} − 1)² = 0` by Newton from a start value.
fn char_root(tau: f64, p: f64, mut l: Complex64) -> Option<Complex64> {
    for _ in 0..100 {
        let e = (-l * tau).exp();
        let f = l * (l + 2.0 * p) + (e - 1.0) * (e - 1.0);
        let df = 2.0 * l + 2.0 * p - 2.0 * tau * e * (e - 1.0);
        let step = f / df;
        l -= step;
        if step.norm() < 1e-15 * l.norm().max(1.0) {
            return Some(l);
        }
    }
    None
}

/// The collocation multipliers agree with `e^{2πλ}` of the characteristic roots: each of the
/// dominant nontrivial multipliers is refined by Newton on the characteristic equation from
/// `ln(μ)/2π`, and must be its own root's exponential to 1e-7 (absolute: the unit circle is
/// the scale that decides stability); the trivial one is
/// 1 to the collocation error.
#[test]
fn floquet_multipliers_match_the_characteristic_equation() {
    for (tau, p) in [(0.5, 0.05), (1.5, 0.1), (7.3, 0.2)] {
        let prob = AutoDiffProblem(Circle { tau, isola: false });
        let mesh = Mesh::uniform(40, 4);
        let o = correct(&prob, &guess(&mesh, p), &Options::default())
            .unwrap()
            .orbit;
        let f = floquet(&prob, &o).unwrap();
        assert!(
            f.trivial_defect < 1e-9,
            "trivial defect {}",
            f.trivial_defect
        );
        let mut checked = 0;
        for mu in f.nontrivial().take(6) {
            if mu.norm() < 1e-4 {
                break;
            }
            let l0 = mu.ln() / (2.0 * PI);
            // the branch of the logarithm: the root near one of ln(μ)/2π + ik
            let mut best = f64::INFINITY;
            for k in -40..=40 {
                let start = l0 + Complex64::new(0.0, k as f64);
                if let Some(l) = char_root(tau, p, start).filter(|l| (l - start).norm() < 1e-3) {
                    let m = (l * 2.0 * PI).exp();
                    best = best.min((m - mu).norm());
                }
            }
            assert!(best < 1e-7, "tau {tau} p {p}: mu {mu} off by {best:e}");
            checked += 1;
        }
        assert!(checked >= 1, "only {checked} multipliers checked");
        eprintln!(
            "tau {tau} p {p}: {:?}",
            f.multipliers.iter().take(5).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_branch_in_the_damping_parameter_keeps_the_circle() {
    // the circle solves the DDE for every p: continuation in p keeps T = 2π and the profile
    let prob = AutoDiffProblem(Circle {
        tau: 0.5,
        isola: false,
    });
    let mesh = Mesh::uniform(20, 4);
    let opts = Options {
        range: (0.5, 2.0),
        max_points: 50,
        step: 0.05,
        step_max: 0.2,
        ..Options::default()
    };
    let b = continue_orbit(&prob, &guess(&mesh, 1.0), 1.0, &opts).unwrap();
    assert_eq!(b.end.class(), "left_range", "{:?}", b.end);
    assert!(b.points.len() > 5);
    for pt in &b.points {
        let (e, et) = errors(&pt.orbit);
        assert!(e < 1e-6 && et < 1e-6, "p {}: {e} {et}", pt.orbit.param);
        assert!(pt.floquet.as_ref().is_some_and(|f| f.is_stable()));
    }
    let last = b.points.last().unwrap().orbit.param;
    assert!(last > 1.8 && last <= 2.0, "{last}");
}

#[test]
fn bad_options_are_errors() {
    let prob = AutoDiffProblem(Circle {
        tau: 0.5,
        isola: false,
    });
    let mesh = Mesh::uniform(8, 4);
    let g = guess(&mesh, 1.0);
    for opts in [
        Options {
            degree: 0,
            ..Options::default()
        },
        Options {
            intervals: 1,
            ..Options::default()
        },
        Options {
            tol: -1.0,
            ..Options::default()
        },
        Options {
            step: 0.0,
            ..Options::default()
        },
        Options {
            range: (1.0, 0.0),
            ..Options::default()
        },
        Options {
            range: (f64::NAN, 0.0),
            ..Options::default()
        },
    ] {
        let e = continue_orbit(&prob, &g, 1.0, &opts).unwrap_err();
        assert_eq!(e.class(), "invalid_option", "{e}");
    }
    let mut bad = g.clone();
    bad.profile.pop();
    assert!(matches!(
        correct(&prob, &bad, &Options::default()),
        Err(PeriodicError::DimensionMismatch { .. })
    ));
    let mut bad = g.clone();
    bad.period = -1.0;
    assert!(correct(&prob, &bad, &Options::default()).is_err());
    let mut bad = g;
    bad.profile[3] = f64::NAN;
    assert!(matches!(
        correct(&prob, &bad, &Options::default()),
        Err(PeriodicError::NotFinite)
    ));
}

/// A branch from p = 0.5 towards the Hopf point p = 1 ends there, the Hopf point extrapolated
/// from the orbits nearest it by inverse quadratic interpolation in a²: where the branch
/// passes through zero amplitude (the parameter turns at a minimum of the size, 0.0104 here)
/// to 1e-9, and where the size falls below `hopf_amplitude` = 0.05 to 2e-7 (the error is of
/// the order of the product of the nodes' a²; at L = 40 measured 5e-11 and 6.8e-8).
#[test]
fn a_branch_ends_at_the_hopf_point_it_runs_into() {
    let prob = AutoDiffProblem(isola(0.7));
    let mesh = Mesh::uniform(40, 4);
    let mut g = guess(&mesh, 0.5);
    g.profile.iter_mut().for_each(|v| *v *= 0.5);
    g.period = 2.0 * PI;
    for (hopf_amplitude, tol, passage) in [(1e-7, 1e-9, true), (0.05, 2e-7, false)] {
        let opts = Options {
            range: (-0.5, 1.5),
            step: 0.05,
            step_max: 0.2,
            hopf_amplitude,
            ..Options::default()
        };
        let b = continue_orbit(&prob, &g, 1.0, &opts).unwrap();
        let sp = b.special.last().expect("a special point");
        assert_eq!(sp.kind, periodic::SpecialKind::Hopf, "{:?}", b.special);
        assert!(matches!(b.end, periodic::EndReason::Hopf { param } if param == sp.param));
        assert!(
            (sp.param - 1.0).abs() < tol,
            "amplitude {hopf_amplitude}: Hopf point at {} (size {})",
            sp.param,
            sp.residual
        );
        // which rule ended it: the passage at a size minimum (0.0104) far above the threshold,
        // or the size below the threshold with the parameter still rising
        let rising = b
            .points
            .windows(2)
            .all(|w| w[1].orbit.param > w[0].orbit.param);
        if passage {
            assert!(sp.residual > 1e-3, "{}", sp.residual);
        } else {
            assert!(sp.residual < hopf_amplitude && rising, "{}", sp.residual);
        }
        // every orbit on the way is the circle of radius sqrt(p (1 - p))
        for pt in &b.points {
            let p = pt.orbit.param;
            let r = (p * (1.0 - p)).max(0.0).sqrt();
            assert!(
                (pt.orbit.size() - r).abs() < 1e-6,
                "p {p}: {} vs {r}",
                pt.orbit.size()
            );
        }
    }
}
