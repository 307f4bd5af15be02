//! Fold-of-cycles curves of constructed DDEs whose periodic orbits are the circles
//! `x = r (cos t, sin t)`, `T = 2π`, with the radial law `r' = r h(r²)`:
//!
//! ```text
//! x' = J x + x (h(|x|²) + κ (|x(t − τ(p))|² − |x|²)),      τ(p) = 0.5 + 0.2 p2 + 0.3 p1²,
//! ```
//!
//! (the delayed term vanishes on every circle, so the delay, which depends on both parameters,
//! changes the multipliers but not the orbits). The folds of cycles are the double roots
//! `ρ = r²` of `h`:
//!
//! * Bautin normal form `h = p1 + p2 ρ − ρ²` (l2 < 0): folds on `p1 = −p2²/4`, `ρ = p2/2`,
//!   ending at the generalized Hopf point `(0, 0)` as `ρ → 0`;
//! * cusp `h = p1 + p2 (ρ − 1) − (ρ − 1)³`: folds on `(p1, p2) = (−2s³, 3s²)`, `ρ = 1 + s`, a
//!   cusp at `(0, 0)` where the curve turns in `p2`.

use normal_form::Scalar;
use periodic::{
    FoldEnd, FoldOptions, GenericProblem2, Mesh, Options, Orbit, PeriodicError, continue_fold,
    correct_fold, fold_test,
};
use std::f64::consts::PI;

struct Circles {
    cusp: bool,
    kappa: f64,
}

impl GenericProblem2 for Circles {
    fn dim(&self) -> usize {
        2
    }
    fn n_delays(&self) -> usize {
        1
    }
    fn delays_generic<T: Scalar>(&self, p: [T; 2], tau: &mut [T]) {
        tau[0] = p[1] * 0.2 + p[0] * p[0] * 0.3 + 0.5;
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: [T; 2], f: &mut [T]) {
        let rho = x[0] * x[0] + x[1] * x[1];
        let h = if self.cusp {
            let s = rho - 1.0;
            p[0] + p[1] * s - s * s * s
        } else {
            p[0] + p[1] * rho - rho * rho
        };
        let e = (xd[0] * xd[0] + xd[1] * xd[1] - rho) * self.kappa;
        f[0] = -x[1] + x[0] * (h + e);
        f[1] = x[0] + x[1] * (h + e);
    }
}

fn circle(mesh: &Mesh, r: f64, p1: f64, wobble: f64) -> Orbit {
    let profile = (0..mesh.nodes())
        .flat_map(|g| {
            let t = 2.0 * PI * mesh.node_time(g);
            [r * (1.0 + wobble) * t.cos(), r * (1.0 - wobble) * t.sin()]
        })
        .collect();
    Orbit {
        mesh: mesh.clone(),
        profile,
        dim: 2,
        period: 2.0 * PI * (1.0 + wobble),
        param: p1,
    }
}

fn opts(intervals: usize) -> FoldOptions {
    FoldOptions {
        numerics: Options {
            intervals,
            degree: 5,
            multipliers: false,
            step: 0.02,
            step_max: 0.1,
            ..Options::default()
        },
        ..FoldOptions::default()
    }
}

/// The radius of a circle orbit: the mean of |x| over the nodes.
fn radius(o: &Orbit) -> f64 {
    let n = o.mesh.nodes();
    (0..n)
        .map(|g| o.profile[2 * g].hypot(o.profile[2 * g + 1]))
        .sum::<f64>()
        / n as f64
}

/// A fold corrected at fixed p2 from a perturbed circle lands on `p1 = −p2²/4`, `r² = p2/2`,
/// `T = 2π`, with the error of the collocation (degree 5, 24 intervals: measured ≤ 3e-11).
#[test]
fn bautin_fold_corrected_at_fixed_p2() {
    let prob = Circles {
        cusp: false,
        kappa: 0.7,
    };
    let mesh = Mesh::uniform(24, 5);
    for p2 in [0.5, 0.2] {
        let r = (p2 / 2.0f64).sqrt();
        let guess = circle(&mesh, 1.02 * r, -p2 * p2 / 4.0 + 1e-3, 0.01);
        let f = correct_fold(&prob, &guess, p2, &opts(24)).unwrap();
        let e1 = (f.orbit.param + p2 * p2 / 4.0).abs();
        let er = (radius(&f.orbit).powi(2) - p2 / 2.0).abs();
        let et = (f.orbit.period - 2.0 * PI).abs();
        eprintln!(
            "p2 {p2}: p1 error {e1:e}, r² error {er:e}, T error {et:e}, g {:e}, {} its",
            f.test, f.newton_iterations
        );
        assert!(e1 < 1e-9 && er < 1e-9 && et < 1e-9, "{e1:e} {er:e} {et:e}");
        // the test function at the corrected point, bordered by the radial direction (the
        // one-parameter tangent of the circle family there)
        let mut border: Vec<f64> = f.orbit.profile.iter().map(|v| v / 121.0).collect();
        border.extend([0.0, 0.0]);
        let g = fold_test(&prob, &f.orbit, p2, &f.orbit, &border)
            .unwrap()
            .value;
        eprintln!("g at the corrected fold {g:e} (last iterate {:e})", f.test);
        assert!(g.abs() < 1e-9, "{g:e}");
        assert_eq!(f.param2, p2);
    }
}

/// Continued towards smaller p2 the curve stays on `p1 = −p2²/4` and ends at the generalized
/// Hopf point (0, 0) (extrapolated); towards larger p2 it leaves the box.
#[test]
fn bautin_fold_curve_ends_at_the_generalized_hopf_point() {
    let prob = Circles {
        cusp: false,
        kappa: 0.7,
    };
    let mesh = Mesh::uniform(24, 5);
    let p2 = 0.5;
    let guess = circle(&mesh, 0.5, -0.0625, 0.0);
    let mut o = opts(24);
    o.range2 = (-1.0, 0.8);
    let down = continue_fold(&prob, &guess, p2, -1.0, &o).unwrap();
    let mut worst: f64 = 0.0;
    for pt in &down.points {
        let q = pt.param2;
        worst = worst
            .max((pt.orbit.param + q * q / 4.0).abs())
            .max((radius(&pt.orbit).powi(2) - q / 2.0).abs());
    }
    eprintln!(
        "{} points, worst error {worst:e}, end {:?}, stats {:?}",
        down.points.len(),
        down.end,
        down.stats
    );
    assert!(worst < 1e-7, "{worst:e}");
    assert!(down.points.len() > 5);
    let FoldEnd::GeneralizedHopf {
        param,
        param2,
        period,
    } = down.end
    else {
        panic!("end {:?}", down.end);
    };
    assert!(
        param.abs() < 1e-9 && param2.abs() < 1e-9,
        "{param} {param2}"
    );
    assert!((period - 2.0 * PI).abs() < 1e-6);
    assert_eq!(down.end.class(), "generalized_hopf");
    let up = continue_fold(&prob, &guess, p2, 1.0, &o).unwrap();
    let last = up.points.last().unwrap();
    assert!(matches!(up.end, FoldEnd::LeftBox { param2, .. } if param2 > 0.8));
    assert!(last.param2 <= 0.8 && last.param2 > 0.5);
}

/// The cusp family: the curve through `s = 0.3` towards smaller p2 ends at the cusp (0, 0),
/// and its points lie on `(−2s³, 3s²)` with `s = r² − 1`.
#[test]
fn cusp_of_folds_is_detected() {
    let prob = Circles {
        cusp: true,
        kappa: 0.3,
    };
    let mesh = Mesh::uniform(24, 5);
    let s0 = 0.3f64;
    let guess = circle(&mesh, (1.0 + s0).sqrt(), -2.0 * s0.powi(3), 0.0);
    let curve = continue_fold(&prob, &guess, 3.0 * s0 * s0, -1.0, &opts(24)).unwrap();
    let mut worst: f64 = 0.0;
    for pt in &curve.points {
        let s = radius(&pt.orbit).powi(2) - 1.0;
        worst = worst
            .max((pt.orbit.param + 2.0 * s.powi(3)).abs())
            .max((pt.param2 - 3.0 * s * s).abs());
    }
    eprintln!(
        "{} points, worst {worst:e}, end {:?}",
        curve.points.len(),
        curve.end
    );
    assert!(worst < 1e-7, "{worst:e}");
    let FoldEnd::Cusp { param, param2 } = curve.end else {
        panic!("end {:?}", curve.end);
    };
    // linear interpolation of the tangent's zero between the two points around it
    let h = curve
        .points
        .windows(2)
        .last()
        .map(|w| {
            (w[1].param2 - w[0].param2)
                .abs()
                .max((w[1].orbit.param - w[0].orbit.param).abs())
        })
        .unwrap();
    assert!(
        param.abs() < h && param2.abs() < h,
        "{param} {param2} (step {h})"
    );
    assert_eq!(curve.end.class(), "cusp");
}

/// The exact gradient of the test function against central differences, at a point off
/// the fold (so that g ≠ 0), in the directions of the profile, the period and both
/// parameters.
#[test]
fn test_function_gradient_matches_finite_differences() {
    let prob = Circles {
        cusp: false,
        kappa: 0.7,
    };
    let mesh = Mesh::uniform(12, 4);
    let base = circle(&mesh, 0.45, -0.06, 0.03);
    let n1 = base.profile.len() + 2;
    let border: Vec<f64> = (0..n1)
        .map(|i| 0.01 * (1.0 + (i as f64 * 0.37).sin()))
        .collect();
    let p2 = 0.45;
    let at = |o: &Orbit, q: f64| fold_test(&prob, o, q, &base, &border).unwrap();
    let g0 = at(&base, p2);
    assert!(g0.value.abs() > 1e-3);
    let dir_u: Vec<f64> = (0..base.profile.len())
        .map(|i| (i as f64 * 0.91).cos())
        .collect();
    let h = 1e-6;
    let mut checked = 0;
    for k in 0..4 {
        let shift = |s: f64| {
            let mut o = base.clone();
            let mut q = p2;
            match k {
                0 => o
                    .profile
                    .iter_mut()
                    .zip(&dir_u)
                    .for_each(|(v, d)| *v += s * d),
                1 => o.period += s,
                2 => o.param += s,
                _ => q += s,
            }
            (o, q)
        };
        let (op, qp) = shift(h);
        let (om, qm) = shift(-h);
        let fd = (at(&op, qp).value - at(&om, qm).value) / (2.0 * h);
        let exact = match k {
            0 => g0.gradient[..base.profile.len()]
                .iter()
                .zip(&dir_u)
                .map(|(a, b)| a * b)
                .sum::<f64>(),
            _ => g0.gradient[base.profile.len() + k - 1],
        };
        let scale = exact.abs().max(fd.abs()).max(1e-3);
        eprintln!("direction {k}: exact {exact:.10e}, fd {fd:.10e}");
        assert!(
            (exact - fd).abs() < 1e-6 * scale,
            "direction {k}: {exact:e} vs {fd:e}"
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
    let _ = n1;
}

/// Bad options and inputs give typed errors.
#[test]
fn bad_fold_options_are_errors() {
    let prob = Circles {
        cusp: false,
        kappa: 0.7,
    };
    let mesh = Mesh::uniform(12, 4);
    let guess = circle(&mesh, 0.5, -0.0625, 0.0);
    let base = opts(12);
    let cases: Vec<(FoldOptions, &str)> = vec![
        (
            FoldOptions {
                range2: (1.0, 0.0),
                ..base.clone()
            },
            "range2",
        ),
        (
            FoldOptions {
                end_amplitude: -1.0,
                ..base.clone()
            },
            "end_amplitude",
        ),
        (
            FoldOptions {
                end_amplitude: f64::NAN,
                ..base.clone()
            },
            "end_amplitude",
        ),
        (
            FoldOptions {
                numerics: Options {
                    degree: 0,
                    ..base.numerics.clone()
                },
                ..base.clone()
            },
            "degree",
        ),
        (
            FoldOptions {
                range2: (0.6, 0.9),
                ..base.clone()
            },
            "start p2",
        ),
    ];
    for (o, name) in cases {
        match continue_fold(&prob, &guess, 0.5, 1.0, &o) {
            Err(PeriodicError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let mut bad = guess.clone();
    bad.profile.pop();
    assert!(matches!(
        correct_fold(&prob, &bad, 0.5, &base),
        Err(PeriodicError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        correct_fold(&prob, &guess, f64::NAN, &base),
        Err(PeriodicError::NotFinite)
    ));
    assert!(fold_test(&prob, &guess, 0.5, &guess, &[1.0]).is_err());
}
