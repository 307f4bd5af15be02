//! The built-in Francis QR against faer's dense eigenvalue solver, on random matrices and on
//! generators, and the spectra both give after Newton refinement.

mod common;
use common::lugre_like;
use dde::Complex64;
use proptest::prelude::*;
use stability::{Discretisation, Eigensolver, Options, dense_eigenvalues, rightmost_roots};

proptest! {
    /// Same refined rightmost roots whichever dense solver produced the candidates.
    #[test]
    fn francis_and_faer_give_the_same_roots(
        a in proptest::collection::vec(-3.0..3.0f64, 11), tau in 0.2..4.0f64,
        n in 4usize..30,
    ) {
        let dde = lugre_like(&a, tau);
        for kind in [Discretisation::Reduced, Discretisation::Full] {
            let o = Options { nodes: Some(n), discretisation: kind, ..Options::default() };
            let x = rightmost_roots(&dde, &Options { eigensolver: Eigensolver::Francis, ..o.clone() }).unwrap();
            let y = rightmost_roots(&dde, &Options { eigensolver: Eigensolver::Faer, ..o }).unwrap();
            prop_assert_eq!(x.n_unstable, y.n_unstable);
            let (s, t) = (x.roots[0].value, y.roots[0].value);
            prop_assert!((s - t).norm() <= 1e-10 * s.norm().max(1.0), "{s} vs {t}");
        }
    }

    /// The built-in solver and faer's give the same eigenvalues of random dense matrices
    /// (well separated with probability one): matched one to one within 1e-8 ‖A‖.
    #[test]
    fn francis_eigenvalues_match_faer(n in 1usize..=24, seed in proptest::collection::vec(-1.0..1.0f64, 576)) {
        let m = faer::Mat::from_fn(n, n, |i, j| seed[i * n + j]);
        let mut theirs: Vec<Complex64> =
            m.eigenvalues().unwrap().into_iter().map(|c| Complex64::new(c.re, c.im)).collect();
        let ours = dense_eigenvalues(m.as_ref(), Eigensolver::Francis).unwrap();
        prop_assert_eq!(ours.len(), n);
        for e in &ours {
            let (k, d) = theirs.iter().enumerate().map(|(k, f)| (k, (f - e).norm()))
                .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
            prop_assert!(d <= 1e-8 * (n as f64), "{e} off by {d}");
            theirs.swap_remove(k);
        }
    }
}
