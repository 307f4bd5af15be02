//! Fold-of-cycles curves of eq. (7) in (vb, kc1) at t1 = 0.75: a curve point against the
//! independently refined fold of a one-parameter branch, the curve's end against the
//! generalized Hopf point of `model::bautin`, the test function's gradient against finite
//! differences, and bad options.
//!
//! The mesh is uniform (no adaptation) with 40 intervals of degree 4, so that the curve and
//! the one-parameter branches solve the same discrete equations and the debug profile runs it
//! in seconds; the L = 80 figures are in docs/perf/periodic.md
//! (`cargo run --release -p model --example fold_curve`).

use model::Params;
use model::bautin::{BautinOptions, bautin_point};
use model::fold_curve::{CurveEnd, FoldCurveOptions, Leg, LuGreFold, LuGreFoldCurve, fold_curves};
use model::periodic_orbit::{PeriodicOrbitOptions, Start, periodic_orbit_branches};
use periodic::{FoldEnd, FoldOptions, SpecialKind};
use std::sync::OnceLock;

/// The exact law: `bautin_point` is computed for it, and these pure-slip folds need no
/// smoothing (ε = 1e-4 moves the generalized Hopf point by 1e-5 in kc1).
const EPS: f64 = 0.0;

fn paper(kc1: f64) -> Params {
    Params {
        kc1,
        t1: 0.75,
        ..Params::paper()
    }
}

fn numerics() -> periodic::Options {
    periodic::Options {
        intervals: 40,
        adapt: false,
        multipliers: false,
        max_points: 200,
        ..Default::default()
    }
}

fn branch_options() -> PeriodicOrbitOptions {
    PeriodicOrbitOptions {
        range: (0.12, 0.2),
        start: Start::Upper,
        smoothing: EPS,
        numerics: numerics(),
        ..Default::default()
    }
}

fn options() -> FoldCurveOptions {
    FoldCurveOptions {
        branch: branch_options(),
        curve_param: "kc1".into(),
        curve_range: (3.9, 9.0),
        numerics: numerics(),
        ..Default::default()
    }
}

/// The curves through the upper fold at kc1 = 5 (computed once for all tests).
fn curves() -> &'static Vec<LuGreFoldCurve> {
    static C: OnceLock<Vec<LuGreFoldCurve>> = OnceLock::new();
    C.get_or_init(|| {
        let t = std::time::Instant::now();
        let c = fold_curves(&paper(5.0), &options()).unwrap();
        eprintln!("fold curves at kc1 = 5: {:.2} s", t.elapsed().as_secs_f64());
        c
    })
}

/// The refined upper fold of the one-parameter branch at `kc1`.
fn one_parameter_fold(kc1: f64) -> f64 {
    let b = periodic_orbit_branches(&paper(kc1), &branch_options()).unwrap();
    let f = b[0]
        .branch
        .special
        .iter()
        .find(|s| s.kind == SpecialKind::Fold && s.refined)
        .expect("a refined fold");
    f.param
}

/// The fold curve from the kc1 = 5 fold, corrected at kc1 = 4, 4.4 (down leg), 6 and 7 (up
/// leg) from the curve point nearest to each (kc1 fixed), against the refined fold of the
/// one-parameter branch there (an independent route: a branch in vb from the Hopf point);
/// they agree to rounding (≤ 1e-15 in vb).
#[test]
fn curve_points_match_the_one_parameter_folds() {
    let c = &curves()[0];
    assert!(
        matches!(c.ends[0], CurveEnd::Ended(FoldEnd::LeftBox { param2, .. }) if param2 < 3.9),
        "{:?}",
        c.ends[0]
    );
    let prob = LuGreFold::new(paper(5.0), "vb", "kc1", EPS).unwrap();
    let fo = FoldOptions {
        numerics: numerics(),
        ..FoldOptions::default()
    };
    // at gains on both legs: the curve corrected from its nearest point to that gain
    for (leg, kc1) in [(0, 4.0), (0, 4.4), (1, 6.0), (1, 7.0)] {
        let pts = &c.legs[leg].as_ref().unwrap().points;
        let near = pts
            .iter()
            .min_by(|a, b| (a.param2 - kc1).abs().total_cmp(&(b.param2 - kc1).abs()))
            .unwrap();
        let at = periodic::correct_fold(&prob, &near.orbit, kc1, &fo).unwrap();
        let want = one_parameter_fold(kc1);
        eprintln!(
            "kc1 = {kc1}: curve vb {:.12} (from kc1 = {:.6}), one-parameter fold {want:.12}, diff {:e}",
            at.orbit.param,
            near.param2,
            at.orbit.param - want
        );
        assert!((at.orbit.param - want).abs() < 1e-8, "kc1 = {kc1}");
    }
    // and the start of the curve is the one-parameter fold at kc1 = 5
    let start = c
        .points
        .iter()
        .find(|p| p.leg == Leg::Up)
        .expect("the start point");
    assert_eq!(start.p2, 5.0);
    assert!(
        (start.p1 - c.start_p1).abs() < 1e-8,
        "{} {}",
        start.p1,
        c.start_p1
    );
    // vb decreases with kc1 along the curve, as for the one-parameter folds
    assert!(
        c.points
            .windows(2)
            .all(|w| w[1].p2 > w[0].p2 && w[1].p1 < w[0].p1)
    );
}

/// The legs computed on several threads are the same curves, bit for bit.
#[test]
fn threads_do_not_change_the_curves() {
    let serial = curves();
    let parallel = fold_curves(
        &paper(5.0),
        &FoldCurveOptions {
            threads: 3,
            ..options()
        },
    )
    .unwrap();
    assert_eq!(serial.len(), parallel.len());
    for (a, b) in serial.iter().zip(&parallel) {
        // Debug text: the multipliers not computed are NaN, which PartialEq never equals
        assert_eq!(format!("{:?}", a.points), format!("{:?}", b.points));
        assert_eq!(format!("{:?}", a.ends), format!("{:?}", b.ends));
    }
}

/// Towards larger kc1 the curve ends at the generalized Hopf point of `bautin_point`: the
/// amplitude goes to zero and the end, extrapolated, lies on the upper Hopf curve where
/// l1 = 0, with l2 < 0.
#[test]
fn curve_ends_at_the_generalized_hopf_point() {
    let c = &curves()[0];
    let CurveEnd::Ended(FoldEnd::GeneralizedHopf { param, param2, .. }) = c.ends[1] else {
        panic!("up end {:?}", c.ends[1]);
    };
    assert_eq!(c.ends[1].class(), "generalized_hopf");
    assert_eq!(
        c.end_of(c.points.last().unwrap()).class(),
        "generalized_hopf"
    );
    assert_eq!(c.end_of(&c.points[0]).class(), "left_box");
    let b = bautin_point(&paper(5.0), &BautinOptions::default()).unwrap();
    let gh = &c.generalized_hopf[0];
    eprintln!(
        "GH end: kc1 {param2:.8} vb {param:.9} ω {:.8}; bautin_point kc1 {:.8} vb {:.9} ω {:.8}; \
         diffs {:.1e} {:.1e} {:.1e}; Hopf vb at the end {:.9}, l1 {:.2e} (scale {:.2e}), l2 {:.4e} \
         (bautin {:.4e}); last amplitude {:.2e}",
        gh.omega,
        b.kc1,
        b.vb,
        b.omega,
        param2 - b.kc1,
        param - b.vb,
        gh.omega - b.omega,
        gh.hopf_p1,
        gh.l1,
        gh.l1_scale,
        gh.l2,
        b.l2,
        c.points.last().unwrap().amplitude,
    );
    assert_eq!(gh.status, "ok");
    assert!((param2 - b.kc1).abs() < 1e-6);
    assert!((param - b.vb).abs() < 1e-9);
    assert!((gh.omega - b.omega).abs() < 1e-7);
    assert!((gh.hopf_p1 - param).abs() < 1e-8);
    assert!(
        gh.l1.abs() < 1e-8 * gh.l1_scale,
        "{} {}",
        gh.l1,
        gh.l1_scale
    );
    assert!(gh.l2 < 0.0 && (gh.l2 - b.l2).abs() < 1e-2 * b.l2.abs());
    // the amplitude decreases monotonically towards the end
    let up: Vec<_> = c.points.iter().filter(|p| p.leg == Leg::Up).collect();
    assert!(up.windows(2).all(|w| w[1].amplitude < w[0].amplitude));
    assert!(up.iter().all(|p| !p.stick));
}

/// The exact gradient of the LuGre test function against central differences, at a fold
/// point perturbed off the fold.
#[test]
fn lugre_test_function_gradient_matches_finite_differences() {
    let c = &curves()[0];
    let pt = &c.legs[1].as_ref().unwrap().points[2];
    let prob = LuGreFold::new(paper(5.0), "vb", "kc1", EPS).unwrap();
    let mut base = pt.orbit.clone();
    base.param += 1e-3;
    let np = base.profile.len();
    let border: Vec<f64> = (0..np + 2)
        .map(|i| 1.0 / (np as f64) * (1.0 + 0.5 * (i as f64 * 0.37).sin()))
        .collect();
    let g = |o: &periodic::Orbit, q: f64| {
        periodic::fold_test(&prob, o, q, &pt.orbit, &border)
            .unwrap()
            .value
    };
    let exact = periodic::fold_test(&prob, &base, pt.param2, &pt.orbit, &border).unwrap();
    let dir: Vec<f64> = (0..np).map(|i| 1e-3 * (i as f64 * 0.91).cos()).collect();
    for k in 0..4 {
        let h = [1e-5, 1e-6, 1e-6, 1e-5][k];
        let shift = |s: f64| {
            let mut o = base.clone();
            let mut q = pt.param2;
            match k {
                0 => o
                    .profile
                    .iter_mut()
                    .zip(&dir)
                    .for_each(|(v, d)| *v += s * d),
                1 => o.period += s,
                2 => o.param += s,
                _ => q += s,
            }
            (o, q)
        };
        let ((op, qp), (om, qm)) = (shift(h), shift(-h));
        let fd = (g(&op, qp) - g(&om, qm)) / (2.0 * h);
        let ex = match k {
            0 => exact.gradient[..np]
                .iter()
                .zip(&dir)
                .map(|(a, b)| a * b)
                .sum::<f64>(),
            _ => exact.gradient[np + k - 1],
        };
        eprintln!("direction {k}: exact {ex:.9e} fd {fd:.9e}");
        assert!(
            (ex - fd).abs() < 1e-5 * ex.abs().max(fd.abs()),
            "direction {k}: {ex:e} vs {fd:e}"
        );
    }
}

/// Bad options are typed errors before any work.
#[test]
fn bad_fold_curve_options_are_errors() {
    let p = paper(5.0);
    let cases: Vec<(FoldCurveOptions, &str)> = vec![
        (
            FoldCurveOptions {
                curve_param: "gain".into(),
                ..options()
            },
            "unknown parameter `gain`",
        ),
        (
            FoldCurveOptions {
                curve_param: "vb".into(),
                ..options()
            },
            "curve_param",
        ),
        (
            FoldCurveOptions {
                curve_range: (9.0, 3.0),
                ..options()
            },
            "curve_range",
        ),
        (
            FoldCurveOptions {
                curve_range: (6.0, 9.0),
                ..options()
            },
            "curve_param value",
        ),
        (
            FoldCurveOptions {
                end_amplitude: -1.0,
                ..options()
            },
            "end_amplitude",
        ),
        (
            FoldCurveOptions {
                curve_param: "t1".into(),
                curve_range: (0.0, 1.0),
                ..options()
            },
            "curve_range",
        ),
    ];
    for (o, want) in cases {
        let e = fold_curves(&p, &o).expect_err(want);
        assert!(e.to_string().contains(want), "{want}: {e}");
        assert_eq!(e.class(), "invalid_option");
    }
    assert!(LuGreFold::new(p, "vb", "vb", 0.0).is_err());
    assert!(LuGreFold::new(p, "vb", "kc1", -1.0).is_err());
}

/// At another delay (t1 = 1) the curve from the upper fold at kc1 = 6.3 ends at the gain where
/// `criticality` finds l1 of the upper Hopf point changing sign (an independent route: a scan
/// in kc1 with bisection on l1, no periodic orbits), to 1e-4, at the Hopf point there.
#[test]
fn curve_end_at_t1_1_is_the_gain_where_l1_changes_sign() {
    let p = Params {
        kc1: 6.3,
        t1: 1.0,
        ..Params::paper()
    };
    let opts = FoldCurveOptions {
        curve_range: (6.0, 7.5),
        threads: 2,
        numerics: periodic::Options {
            max_points: 1000,
            ..numerics()
        },
        ..options()
    };
    let curves = fold_curves(&p, &opts).unwrap();
    let c = curves
        .iter()
        .find(|c| c.start_p1 > 0.12)
        .expect("the upper fold at kc1 = 6.3");
    let CurveEnd::Ended(FoldEnd::GeneralizedHopf { param, param2, .. }) = c.ends[1] else {
        let last = c.points.last().unwrap();
        panic!(
            "up end {:?} after {} points, last {last:?}",
            c.ends[1],
            c.points.len()
        );
    };
    let root = model::criticality::supercritical_gain(
        &p,
        12.0,
        &model::criticality::UpperHopfOptions::default(),
    )
    .unwrap();
    let gh = &c.generalized_hopf[0];
    eprintln!(
        "t1 = 1: curve end kc1 {param2:.7} vb {param:.8}; refined kc1 {:.9} vb {:.9}; \
         l1 root kc1 {:.9} vb {:.9}",
        gh.p2, gh.p1, root.kc1, root.location.vb
    );
    assert_eq!((gh.curve_p1, gh.curve_p2), (param, param2));
    // the curve's own end within 1e-2 (extrapolated from points that approach it
    // tangentially); the refined point to the bisection's accuracy
    assert!((param2 - root.kc1).abs() < 1e-2, "{param2} vs {}", root.kc1);
    assert!((gh.p2 - root.kc1).abs() < 1e-6, "{} vs {}", gh.p2, root.kc1);
    assert!((gh.p1 - root.location.vb).abs() < 1e-8);
    assert!(gh.l2 < 0.0 && gh.l1.abs() < 1e-9 * gh.l1_scale, "{gh:?}");
}

/// A random point of the sweep box (t1 = 0.797, n0 = 1.22, xi = 0.063, sigma0 = 135,
/// vs = 0.090 at kc1 = 5): its branch from the upper Hopf point detects a fold at
/// vb = 0.019288 in its last steps before it arrives at the lower Hopf point, too close to
/// it to be refined. Curves start at the refined folds only, and every leg of those runs.
#[test]
fn curves_start_at_the_refined_folds_only() {
    let p = Params {
        kc1: 5.0,
        t1: 0.7966002315733807,
        n0: 1.2154991019213366,
        xi: 0.06342265985065579,
        sigma0: 135.23227460987874,
        vs: 0.09002203424601336,
        ..Params::paper()
    };
    let branch = PeriodicOrbitOptions {
        range: (0.005, 0.6),
        ..Default::default()
    };
    let folds: Vec<(f64, bool)> = periodic_orbit_branches(&p, &branch)
        .unwrap()
        .iter()
        .flat_map(|b| b.branch.special.iter())
        .filter(|s| s.kind == SpecialKind::Fold)
        .map(|s| (s.param, s.refined))
        .collect();
    assert!(
        folds
            .iter()
            .any(|&(v, r)| !r && (v - 0.019288).abs() < 1e-5),
        "{folds:?}"
    );
    let refined: Vec<f64> = folds.iter().filter(|f| f.1).map(|f| f.0).collect();
    let opts = FoldCurveOptions {
        branch,
        curve_param: "kc1".into(),
        curve_range: (4.95, 5.05),
        ..Default::default()
    };
    let curves = fold_curves(&p, &opts).unwrap();
    let mut starts: Vec<f64> = curves.iter().map(|c| c.start_p1).collect();
    starts.sort_by(f64::total_cmp);
    let mut want = refined.clone();
    want.sort_by(f64::total_cmp);
    assert_eq!(starts, want);
    for c in &curves {
        for e in &c.ends {
            assert!(
                !matches!(e, CurveEnd::Failed { .. }),
                "curve {}: {e:?}",
                c.id
            );
        }
    }
}
