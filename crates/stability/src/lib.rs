//! # stability — characteristic roots of linear DDEs with constant delays
//!
//! For `x'(t) = A_0 x(t) + Σ_k A_k x(t − τ_k)` ([`dde::LinearDde`]) this crate computes the
//! rightmost roots of `det Δ(s) = det(s I − A_0 − Σ_k A_k e^{−s τ_k}) = 0` by the Chebyshev
//! pseudospectral discretisation of the infinitesimal generator (Breda, Maset, Vermiglio,
//! SIAM J. Sci. Comput. 27, 2005 — the method of TRACE-DDE and DDE-BIFTOOL), with every
//! eigenvalue refined by Newton's method on `det Δ` and spurious ones dropped.
//!
//! * [`generator`] — the full `d(N+1)` and the reduced `d + N·m` discretisation (only the `m`
//!   delayed components carry a history; derivation in the module docs).
//! * [`charpoly`] — with one delayed component, the characteristic polynomial of the reduced
//!   generator, a rounding-guarded half-plane zero count and a zero finder: the fast route
//!   that certifies the rightmost eigenvalues without a dense eigenvalue solve
//!   ([`Options::fast`]; the dense solve is the fallback).
//! * [`rightmost_roots`] / [`rightmost_roots_with`] — the one-call and the allocation-free
//!   entry points; [`Options`] (documented defaults), [`Spectrum`] (roots, `n_unstable`,
//!   `N`, residual, spurious count, status).
//! * [`rightmost_crossings`], [`check_hopf`] — generic chart helpers for one-parameter
//!   families: where the rightmost real part crosses zero, and whether a candidate Hopf point
//!   lies on the stability boundary.
//!
//! Dense eigenvalues: generators up to dimension [`FRANCIS_MAX_DIM`] (64) go to a built-in
//! balance + Hessenberg + Francis double-shift QR (EISPACK `hqr`), which at these sizes is
//! 2–3× faster than faer's general solver (measured in `docs/perf/stability.md`); larger ones,
//! or any with [`Eigensolver::Faer`], go to faer, always sequentially (`Par::Seq`: callers run
//! points in parallel and faer must not nest its own parallelism).
//!
//! It knows nothing of friction, files or threads.
//!
//! ```
//! use dde::{LinearDde, Matrix};
//! use stability::{Options, Workspace, Spectrum, rightmost_roots_with};
//! // x' = −b x(t − 1) loses stability at b = π/2
//! let mut ws = Workspace::new();
//! let mut sp = Spectrum::default();
//! for (b, unstable) in [(1.5, 0), (1.65, 2)] {
//!     let dde = LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-b]]))]).unwrap();
//!     rightmost_roots_with(&dde, &Options::default(), &mut ws, &mut sp).unwrap();
//!     assert_eq!(sp.n_unstable, unstable);
//!     assert!(sp.status.is_ok() && sp.residual < 1e-12);
//! }
//! ```
#![warn(missing_docs)]

pub mod charpoly;
mod chebyshev;
mod crossing;
mod fast_route;
pub mod generator;
mod hqr;
mod reach;
mod spectrum;

pub use crossing::{
    AxisCrossing, CrossingOptions, Direction, HopfCheck, SUBDIVISIONS, check_hopf,
    rightmost_crossings,
};
pub use generator::{Discretisation, generator_dim, generator_matrix};
pub use spectrum::{
    Eigensolver, FRANCIS_MAX_DIM, Options, Root, Spectrum, TOL_MAX, TOL_MIN, Workspace,
    dense_eigenvalues, rightmost_roots, rightmost_roots_with,
};

/// Why a spectral computation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// An option was out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
    /// The dense eigenvalue solver did not converge (or met a non-finite entry).
    #[error("eigenvalue solver failed on the {dim}x{dim} generator")]
    Eigenvalues {
        /// Generator dimension.
        dim: usize,
    },
    /// The family was undefined at a parameter value.
    #[error("the family is undefined at p = {p}")]
    FamilyUndefined {
        /// The parameter value.
        p: f64,
    },
    /// No characteristic root survived refinement.
    #[error("no characteristic root found at p = {p}")]
    NoRoots {
        /// The parameter value.
        p: f64,
    },
    /// A bracketed crossing could not be refined.
    #[error("crossing in [{lo}, {hi}] did not converge")]
    CrossingNotConverged {
        /// Bracket start.
        lo: f64,
        /// Bracket end.
        hi: f64,
    },
}
