//! The discretisation itself: the reduced generator against the full one, geometric
//! convergence in N, and the spurious-root trap.

mod common;
use common::{lambert_roots, lugre_like, paper_dde, scalar};
use dde::{Complex64, LinearDde, Matrix, complex_det};
use faer::Mat;
use proptest::prelude::*;
use stability::{Discretisation, Options, generator_matrix, rightmost_roots};

/// `det(A − λ I)` of a real dense matrix, by complex LU.
fn det_shifted(a: &Mat<f64>, lambda: Complex64) -> Complex64 {
    let n = a.nrows();
    let mut m = vec![Complex64::new(0.0, 0.0); n * n];
    for i in 0..n {
        for j in 0..n {
            m[i * n + j] =
                Complex64::new(a[(i, j)], 0.0) - if i == j { lambda } else { 0.0.into() };
        }
    }
    complex_det(n, &mut m)
}

/// Frobenius condition number ‖M‖_F ‖M⁻¹‖_F of `M = A − λI` (Gauss–Jordan with partial
/// pivoting): an LU determinant has relative rounding error of order n ε κ(M).
fn condition_shifted(a: &Mat<f64>, lambda: Complex64) -> f64 {
    let n = a.nrows();
    let zero = Complex64::new(0.0, 0.0);
    let mut m = vec![zero; n * n];
    let mut inv = vec![zero; n * n];
    for i in 0..n {
        for j in 0..n {
            m[i * n + j] = Complex64::new(a[(i, j)], 0.0) - if i == j { lambda } else { zero };
        }
        inv[i * n + i] = Complex64::new(1.0, 0.0);
    }
    let norm_m = m.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&x, &y| m[x * n + k].norm().total_cmp(&m[y * n + k].norm()))
            .unwrap();
        if m[p * n + k].norm() == 0.0 {
            return f64::INFINITY;
        }
        for j in 0..n {
            m.swap(k * n + j, p * n + j);
            inv.swap(k * n + j, p * n + j);
        }
        let piv = m[k * n + k];
        for j in 0..n {
            m[k * n + j] /= piv;
            inv[k * n + j] /= piv;
        }
        for i in 0..n {
            if i != k {
                let f = m[i * n + k];
                if f != zero {
                    for j in 0..n {
                        let (mk, ik) = (m[k * n + j], inv[k * n + j]);
                        m[i * n + j] -= f * mk;
                        inv[i * n + j] -= f * ik;
                    }
                }
            }
        }
    }
    norm_m * inv.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
}

fn eigenvalues(a: &Mat<f64>) -> Vec<Complex64> {
    a.eigenvalues()
        .unwrap()
        .into_iter()
        .map(|c| Complex64::new(c.re, c.im))
        .collect()
}

/// The block Z = (2/τ) D_{1..N,1..N} of a non-delayed component (generator of a scalar
/// "DDE" whose delayed term is zero would be folded away, so build it from a 1-d system with
/// a delay on a dummy: take the full generator of x' = 0·x + 1·x(t−τ) and drop row/col 0).
fn z_block(n: usize, tau: f64) -> Mat<f64> {
    let dde = LinearDde::new(Matrix::zeros(1), vec![(tau, Matrix::from_rows(&[&[1.0]]))]).unwrap();
    let g = generator_matrix(&dde, n, Discretisation::Full);
    Mat::from_fn(n, n, |i, j| g[(i + 1, j + 1)])
}

proptest! {
    /// σ(full) = σ(reduced) ∪ (d − m) × σ(Z), checked on characteristic polynomials
    /// det(A − λ) at random λ (exact identity of the block-triangular structure, free of the
    /// ill-conditioning of individual eigenvalues of Z).
    #[test]
    fn full_is_reduced_times_history_blocks(
        a in proptest::collection::vec(-3.0..3.0f64, 11),
        tau in 0.2..4.0f64, n in 2usize..16,
        lre in -3.0..3.0f64, lim in -3.0..3.0f64,
    ) {
        prop_assume!(a[9] != 0.0 || a[10] != 0.0);
        let dde = lugre_like(&a, tau);
        let full = generator_matrix(&dde, n, Discretisation::Full);
        let red = generator_matrix(&dde, n, Discretisation::Reduced);
        prop_assert_eq!(full.nrows(), 3 * (n + 1));
        prop_assert_eq!(red.nrows(), 3 + n);
        let lambda = Complex64::new(lre, lim);
        let z = z_block(n, tau);
        let lhs = det_shifted(&full, lambda);
        let rhs = det_shifted(&red, lambda) * det_shifted(&z, lambda).powi(2);
        // an LU determinant has relative rounding error ~ n ε κ: allow 10 n ε κ per factor
        let kappa = condition_shifted(&full, lambda)
            + condition_shifted(&red, lambda)
            + 2.0 * condition_shifted(&z, lambda);
        let rel = (1e-12f64).max(10.0 * full.nrows() as f64 * f64::EPSILON * kappa);
        prop_assert!((lhs - rhs).norm() <= rel * lhs.norm().max(rhs.norm()), "{lhs} vs {rhs} (κ {kappa:e})");
    }

    /// And the refined rightmost roots from both discretisations agree.
    #[test]
    fn full_and_reduced_give_the_same_roots(
        a in proptest::collection::vec(-3.0..3.0f64, 11), tau in 0.2..4.0f64,
    ) {
        prop_assume!(a[9] != 0.0 || a[10] != 0.0);
        let dde = lugre_like(&a, tau);
        let red = rightmost_roots(&dde, &Options::default()).unwrap();
        let full = rightmost_roots(&dde, &Options { discretisation: Discretisation::Full, ..Options::default() }).unwrap();
        prop_assert!(red.status.is_ok() && full.status.is_ok());
        prop_assert_eq!(red.n_unstable, full.n_unstable);
        let s = red.roots[0].value;
        let t = full.roots[0].value;
        prop_assert!((s - t).norm() <= 1e-10 * s.norm().max(1.0), "{s} vs {t}");
    }
}

#[test]
fn raw_eigenvalue_error_decreases_geometrically_with_n() {
    // x' = −x(t − 1.5) and x' = −3 x(t − 1): rightmost root W_0(−bτ)/τ
    for (b, tau) in [(1.0, 1.5), (3.0, 1.0)] {
        let exact = lambert_roots(b, tau, 2)[0];
        let dde = scalar(b, tau);
        let err = |n: usize| {
            eigenvalues(&generator_matrix(&dde, n, Discretisation::Reduced))
                .iter()
                .map(|e| (e - exact).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let errs: Vec<(usize, f64)> = (2..=20).step_by(2).map(|n| (n, err(n))).collect();
        let floor = 1e-13 * exact.norm().max(1.0);
        let mut shrinking = 0;
        for w in errs.windows(2) {
            let ((_, e0), (_, e1)) = (w[0], w[1]);
            if e0 > 1e3 * floor {
                // at least a factor 4 per two more nodes while above the rounding floor
                assert!(e1 <= 0.25 * e0, "b {b} τ {tau}: {errs:?}");
                shrinking += 1;
            }
        }
        assert!(shrinking >= 3, "b {b} τ {tau}: {errs:?}");
        assert!(errs.last().unwrap().1 <= 1e-11, "b {b} τ {tau}: {errs:?}");
    }
}

#[test]
fn spurious_root_trap_reports_nothing_right_of_minus_one() {
    // x' = −x + y(t − 20), y' = −y: det Δ = (s + 1)², the only root is −1 (double)
    let a0 = Matrix::from_rows(&[&[-1.0, 0.0], &[0.0, -1.0]]);
    let a1 = Matrix::from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let dde = LinearDde::new(a0, vec![(20.0, a1)]).unwrap();
    // the trap is real: the discretisation has eigenvalues right of −1
    let raw = eigenvalues(&generator_matrix(&dde, 20, Discretisation::Full));
    assert!(raw.iter().any(|e| e.re > -0.9), "{raw:?}");
    // a double root is only resolved to about sqrt(ε)
    let tol = 1e-6;
    for opts in [
        Options::default(),
        Options {
            nodes: Some(10),
            ..Options::default()
        },
        Options {
            nodes: Some(40),
            ..Options::default()
        },
        Options {
            discretisation: Discretisation::Full,
            ..Options::default()
        },
    ] {
        let sp = rightmost_roots(&dde, &opts).unwrap();
        assert!(sp.spurious > 0, "{sp:?}");
        assert_eq!(sp.n_unstable, 0);
        assert!(!sp.roots.is_empty());
        for r in &sp.roots {
            assert!(r.value.re <= -1.0 + tol, "{opts:?}: {:?}", sp.roots);
            assert!((r.value + 1.0).norm() <= tol, "{opts:?}: {:?}", sp.roots);
        }
    }
}

/// A coarse first resolution may resolve only the rightmost root; it must not be accepted as
/// "settled" with fewer roots than requested. LuGre linearisation at the paper's parameters
/// (kc1 = 2, t1 = 0.75, `common::paper_dde`): at N = 4 only the first of the two
/// rightmost roots (the second is −7.41) is in reach.
#[test]
fn coarse_start_still_reports_the_requested_number_of_roots() {
    let dde = paper_dde(2.0, 0.75);
    let reference = rightmost_roots(&dde, &Options::default()).unwrap();
    assert_eq!(reference.roots.len(), 2);
    for min_nodes in 2..=8 {
        let sp = rightmost_roots(
            &dde,
            &Options {
                min_nodes,
                ..Options::default()
            },
        )
        .unwrap();
        assert_eq!(sp.roots.len(), 2, "min_nodes = {min_nodes}: {sp:?}");
        for (x, y) in sp.roots.iter().zip(&reference.roots) {
            let d = (x.value - y.value).norm();
            assert!(
                d <= 1e-10 * y.value.norm().max(1.0),
                "min_nodes = {min_nodes}: {x:?} vs {y:?}"
            );
        }
        assert_eq!(sp.n_unstable, reference.n_unstable);
    }
}
