//! The scalar equation `x' = −b x(t − τ)`: roots `W_k(−bτ)/τ` (Lambert W), stability lost at
//! `bτ = π/2` with `ω = π/(2τ)`.

mod common;
use common::{lambert_roots, lambert_w, scalar};
use dde::Complex64;
use stability::{CrossingOptions, Direction, Options, rightmost_crossings, rightmost_roots};
use std::f64::consts::PI;

#[test]
fn our_lambert_w_solves_its_equation_on_many_branches() {
    for z in [-0.2, -1.0, -PI / 2.0, -5.0, -30.0] {
        let z = Complex64::new(z, 0.0);
        for k in -4..=4 {
            let w = lambert_w(z, k).expect("converges");
            assert!((w * w.exp() - z).norm() < 1e-12 * z.norm().max(1.0));
        }
    }
    // W_0(−π/2) = iπ/2
    let w = lambert_w(Complex64::new(-PI / 2.0, 0.0), 0).unwrap();
    assert!((w - Complex64::new(0.0, PI / 2.0)).norm() < 1e-14);
}

fn check(b: f64, tau: f64) {
    let sp = rightmost_roots(
        &scalar(b, tau),
        &Options {
            roots: 4,
            ..Options::default()
        },
    )
    .unwrap();
    assert!(sp.status.is_ok(), "b {b} τ {tau}: {}", sp.status);
    let exact = lambert_roots(b, tau, 8);
    assert!(sp.roots.len() >= 3, "b {b} τ {tau}: {:?}", sp.roots);
    for (i, r) in sp.roots.iter().enumerate() {
        let s = r.value;
        let best = exact
            .iter()
            .map(|e| (e - s).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            best <= 1e-10 * s.norm().max(1.0),
            "b {b} τ {tau}: root {s} off by {best}"
        );
        // and in the same order as the Lambert roots
        assert!(
            (exact[i] - s).norm() <= 1e-10 * s.norm().max(1.0),
            "b {b} τ {tau}: #{i} {s} vs {}",
            exact[i]
        );
    }
    let unstable: usize = exact
        .iter()
        .filter(|s| s.re > 0.0)
        .map(|s| if s.im == 0.0 { 1 } else { 2 })
        .sum();
    assert_eq!(sp.n_unstable, unstable, "b {b} τ {tau}");
}

#[test]
fn rightmost_roots_are_lambert_w_branches() {
    for tau in [0.3, 1.0, 4.0] {
        for bt in [0.2, 1.0, PI / 2.0 - 0.01, PI / 2.0 + 0.01, 3.0, 10.0] {
            check(bt / tau, tau);
        }
    }
}

#[test]
fn stability_is_lost_at_b_tau_half_pi() {
    for tau in [0.5, 1.0, 3.0] {
        let family = |b: f64| Some(scalar(b, tau));
        let grid: Vec<f64> = (0..30).map(|i| (0.1 + 0.1 * i as f64) / tau).collect();
        let c = rightmost_crossings(&family, &grid, &CrossingOptions::default()).unwrap();
        assert_eq!(c.len(), 1, "τ {tau}: {c:?}");
        let b_star = PI / (2.0 * tau);
        assert!(
            (c[0].p - b_star).abs() <= 1e-10,
            "τ {tau}: {} vs {b_star}",
            c[0].p
        );
        assert!(
            (c[0].omega - b_star).abs() <= 1e-10,
            "τ {tau}: ω {}",
            c[0].omega
        );
        assert_eq!(c[0].direction, Direction::Destabilising);
    }
}

#[test]
fn zero_delay_is_an_eigenvalue_problem() {
    use dde::{LinearDde, Matrix};
    // x'' + 0.2 x' + 2 x = 0 written with the stiffness as a "delayed" term of zero delay
    let a0 = Matrix::from_rows(&[&[0.0, 1.0], &[0.0, -0.2]]);
    let a1 = Matrix::from_rows(&[&[0.0, 0.0], &[-2.0, 0.0]]);
    let dde = LinearDde::new(a0, vec![(0.0, a1)]).unwrap();
    let sp = rightmost_roots(&dde, &Options::default()).unwrap();
    assert_eq!(sp.nodes, 0);
    let exact = Complex64::new(-0.1, (2.0f64 - 0.01).sqrt());
    assert_eq!(sp.roots.len(), 1);
    assert!((sp.roots[0].value - exact).norm() < 1e-14);
    assert_eq!(sp.n_unstable, 0);
}

#[test]
fn hopf_check_at_the_scalar_crossing() {
    use stability::{Spectrum, Workspace, check_hopf};
    let (mut ws, mut sp) = (Workspace::new(), Spectrum::default());
    for tau in [0.5, 2.0] {
        let b = PI / (2.0 * tau);
        let opts = Options::default();
        let c = check_hopf(&scalar(b, tau), b, &opts, &mut ws, &mut sp).unwrap();
        assert!(c.on_boundary, "{c:?}");
        assert!(c.residual < 1e-14 && c.distance < 1e-12, "{c:?}");
        assert!(c.others_abscissa < 0.0);
        // a frequency that is not a root
        let c = check_hopf(&scalar(b, tau), 1.1 * b, &opts, &mut ws, &mut sp).unwrap();
        assert!(!c.on_boundary && c.residual > 1e-3, "{c:?}");
        // on the second branch (bτ = 5π/2) iω is a root but a pair is already unstable
        let b2 = 5.0 * PI / (2.0 * tau);
        let c = check_hopf(&scalar(b2, tau), b2, &opts, &mut ws, &mut sp).unwrap();
        assert!(c.residual < 1e-13, "{c:?}");
        assert!(!c.on_boundary && c.others_abscissa > 0.0, "{c:?}");
    }
}

#[test]
fn workspace_reuse_gives_identical_results() {
    use stability::{Spectrum, Workspace, rightmost_roots_with};
    let (mut ws, mut sp) = (Workspace::new(), Spectrum::default());
    let cases = [(1.0, 1.0), (10.0, 4.0), (0.3, 0.2), (2.0, 1.5)];
    for _ in 0..2 {
        for &(b, tau) in &cases {
            let dde = scalar(b, tau);
            rightmost_roots_with(&dde, &Options::default(), &mut ws, &mut sp).unwrap();
            let fresh = rightmost_roots(&dde, &Options::default()).unwrap();
            assert_eq!(sp, fresh);
        }
    }
}

/// Tolerances outside [`stability::TOL_MIN`, `stability::TOL_MAX`] are refused: below it
/// Newton cannot certify the roots in double precision (they were dropped and a root further
/// left reported as the rightmost), above it the adaptive N stops too coarse.
#[test]
fn tolerances_newton_cannot_meet_or_too_loose_are_refused() {
    let dde = common::scalar(1.0, 1.0);
    for tol in [1e-15, 1e-13, 1e-3, 1.0] {
        let opts = Options {
            tol,
            ..Options::default()
        };
        let r = rightmost_roots(&dde, &opts);
        assert!(
            matches!(
                r,
                Err(stability::StabilityError::InvalidOption { name: "tol", .. })
            ),
            "tol {tol}: {r:?}"
        );
    }
    for tol in [stability::TOL_MIN, 1e-10, stability::TOL_MAX] {
        let opts = Options {
            tol,
            ..Options::default()
        };
        let sp = rightmost_roots(&dde, &opts).unwrap();
        // x' = −x(t − 1): the rightmost pair is W_0(−1) = −0.3181 ± 1.3372i, Newton-refined
        // to the tolerance or better
        let w0 = Complex64::new(-0.318_131_505_204_764, 1.337_235_701_430_689);
        let err = (sp.roots[0].value - w0).norm();
        assert!(err <= 10.0 * tol, "{tol}: {err:e} {sp:?}");
    }
}
