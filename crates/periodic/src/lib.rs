//! # periodic — periodic solutions of delay differential equations and their branches
//!
//! For `x'(t) = f(x(t), x(t − τ_1(p)), …, x(t − τ_K(p)), p)` with constant delays (which may
//! depend on the continued parameter `p`, and may exceed the period):
//!
//! * [`mesh`] / collocation — the periodic solution as a continuous piecewise polynomial of
//!   degree `m` on `L` intervals of `[0, 1]` (time scaled by the period `T`), collocated at
//!   Gauss–Legendre points, delayed values from the same periodic polynomial at
//!   `(s − τ/T) mod 1`, periodicity and an integral phase condition (DDE-BIFTOOL's `psol`;
//!   Engelborghs, Luzyanina, in 't Hout & Roose 2000, SIAM J. Sci. Comput. 22, 1593–1609);
//! * [`correct`] — Newton at a fixed parameter; [`continue_from_hopf`] / [`continue_orbit`] —
//!   pseudo-arclength continuation in `p` with the exact sparse Jacobian (faer's sparse LU,
//!   symbolic factorisation reused while the pattern is unchanged, its column order across
//!   pattern changes; a continuation step factorises once, at its tangent prediction, and
//!   takes chord steps; the step aims the prediction error and the tangent angle at targets);
//! * [`floquet`](crate::floquet()) — Floquet multipliers from the same collocation Jacobian
//!   (the discretised monodromy operator; the dominant ones by Arnoldi, dense fallback);
//! * special points along a branch: folds, period doublings, tori, the arrival at a Hopf
//!   point; folds and period doublings refined as roots of test functions;
//! * [`fold`] — folds of cycles continued in two parameters ([`GenericProblem2`],
//!   [`continue_fold`], [`correct_fold`]) up to a generalized Hopf point, a cusp or the box.
//!
//! The Newton matrix is assembled exactly (one AD evaluation per collocation point) and
//! factorised by faer's supernodal sparse LU; the two dense rows (phase and arclength
//! conditions) enter as chains of partial sums over the intervals, so the LU's column ordering
//! keeps the factor sparse. The fill that remains comes from the delay itself: a collocation
//! row couples its interval to the interval `τ/T` of a period earlier, which gives the factor
//! a band of that width. The Floquet step needs no sparse LU (its matrix is block lower
//! triangular over the intervals). Measured (release, 2-core machine at load ≈ 1, LuGre at
//! L = 80, m = 4, ε = 1e-4, multipliers at every point): 6–11 ms per branch point; see
//! `crates/model/examples/periodic_branches.rs` and `docs/perf/periodic.md`.
//!
//! The crate knows nothing of friction. A problem implements [`Problem`] (exact first
//! derivatives), or [`GenericProblem`] once over a generic scalar and is wrapped in
//! [`AutoDiffProblem`].
//!
//! ```
//! use periodic::{AutoDiffProblem, GenericProblem, Mesh, Options, Orbit, correct};
//! use normal_form::Scalar;
//! // x' = J R(τ) x(t − τ) + (1 − |x|²) x has the solution x = (cos t, sin t), T = 2π.
//! struct Circle { tau: f64 }
//! impl GenericProblem for Circle {
//!     fn dim(&self) -> usize { 2 }
//!     fn n_delays(&self) -> usize { 1 }
//!     fn delays(&self, _p: f64, tau: &mut [f64], dt: &mut [f64]) { tau[0] = self.tau; dt[0] = 0.0; }
//!     fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
//!         let (c, s) = (self.tau.cos(), self.tau.sin());
//!         let r = (x[0] * x[0] + x[1] * x[1] - 1.0) * p;
//!         f[0] = -(xd[0] * s + xd[1] * c) - r * x[0];
//!         f[1] = xd[0] * c - xd[1] * s - r * x[1];
//!     }
//! }
//! let prob = AutoDiffProblem(Circle { tau: 0.5 });
//! let mesh = Mesh::uniform(10, 4);
//! let profile = (0..mesh.nodes())
//!     .flat_map(|g| {
//!         let t = 2.0 * std::f64::consts::PI * mesh.node_time(g);
//!         [1.1 * t.cos(), 1.1 * t.sin()]
//!     })
//!     .collect();
//! let guess = Orbit { mesh, profile, dim: 2, period: 6.0, param: 1.0 };
//! let sol = correct(&prob, &guess, &Options::default()).unwrap();
//! assert!((sol.orbit.period - 2.0 * std::f64::consts::PI).abs() < 1e-6);
//! ```
#![warn(missing_docs)]

mod branch;
mod colloc;
pub mod floquet;
pub mod fold;
mod linalg;
pub mod mesh;
mod problem;

pub use branch::{
    Branch, BranchPoint, Corrected, EndReason, HopfStart, Orbit, SpecialKind, SpecialPoint, Stats,
    continue_from_hopf, continue_orbit, correct, floquet, hopf_guess,
};
pub use floquet::{ARNOLDI_RADIUS, Floquet};
pub use fold::{
    FoldCurve, FoldEnd, FoldOptions, FoldPoint, FoldTest, continue_fold, correct_fold, fold_test,
};
pub use mesh::Mesh;
pub use problem::{
    AutoDiffProblem, DUAL_DIRECTIONS, Dual, GenericProblem, GenericProblem2, Problem,
};

/// Numerical options of the collocation and the continuation, with documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Polynomial degree `m` per interval (default 4; 1..=12).
    pub degree: usize,
    /// Mesh intervals `L` (default 80; ≥ 2).
    pub intervals: usize,
    /// Newton tolerance, relative, on both the step and the residual (default 1e-10).
    pub tol: f64,
    /// Newton iterations per correction (default 10).
    pub max_newton: usize,
    /// First continuation step in the weighted arclength (default 0.01).
    pub step: f64,
    /// Smallest step: below it the branch ends with [`EndReason::StepTooSmall`] (default 1e-6).
    pub step_min: f64,
    /// Largest step (default 0.4; 0.05 in [`FoldOptions`]).
    pub step_max: f64,
    /// The distance (weighted, like the step) between a tangent prediction and its corrected
    /// point that the step control of a branch aims at (default 1e-3; it grows like the step
    /// squared); see `max_angle` for the other bound. Fold curves step by their Newton count.
    pub predictor_target: f64,
    /// Largest angle between successive unit tangents, in radians (default 0.1); a larger one
    /// halves the step.
    pub max_angle: f64,
    /// Branch points at most (default 2000).
    pub max_points: usize,
    /// The parameter range; the branch ends when it would leave it (default `(−∞…)`:
    /// `(-1e300, 1e300)`).
    pub range: (f64, f64),
    /// The branch ends at a Hopf point when the orbit's size (largest half range of a
    /// component) falls below this and is decreasing (default 0: half the size of the first
    /// point).
    pub hopf_amplitude: f64,
    /// Compute Floquet multipliers at every point (default true).
    pub multipliers: bool,
    /// Parameter tolerance of the refined special points (default 1e-10).
    pub special_tol: f64,
    /// Adapt the mesh along the branch (default true): after a point whose error indicators
    /// `h_i ρ_i` have max/mean above `adapt_threshold`, the mesh is re-equidistributed.
    pub adapt: bool,
    /// See `adapt` (default 2).
    pub adapt_threshold: f64,
    /// Largest ratio of neighbouring interval lengths of an adapted mesh (default 4).
    pub max_interval_ratio: f64,
    /// Raise `L` along a branch while the estimated relative interpolation error of the
    /// profile ([`Mesh::error_estimate`]) exceeds this after equidistribution (default 0: keep
    /// `L`). Needs `adapt`.
    pub mesh_tol: f64,
    /// The largest `L` that `mesh_tol` may raise the mesh to (default 0: four times
    /// `intervals`).
    pub max_intervals: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            degree: 4,
            intervals: 80,
            tol: 1e-10,
            max_newton: 10,
            step: 0.01,
            step_min: 1e-6,
            step_max: 0.4,
            predictor_target: 1e-3,
            max_angle: 0.1,
            max_points: 2000,
            range: (-1e300, 1e300),
            hopf_amplitude: 0.0,
            multipliers: true,
            special_tol: 1e-10,
            adapt: true,
            adapt_threshold: 2.0,
            max_interval_ratio: 4.0,
            mesh_tol: 0.0,
            max_intervals: 0,
        }
    }
}

impl Options {
    /// Check every option's range (the error names the option and the allowed values); the
    /// computations call this before any work.
    pub fn validate(&self) -> Result<(), PeriodicError> {
        branch::check_options(self)
    }
}

/// Why a periodic-orbit computation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PeriodicError {
    /// An option or input value was out of range.
    #[error("`{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed values in words.
        allowed: &'static str,
    },
    /// A vector had the wrong length.
    #[error("`{name}` has length {got}; expected {expected}")]
    DimensionMismatch {
        /// The input.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// Newton did not converge.
    #[error("no convergence: {what}")]
    NoConvergence {
        /// What did not converge.
        what: String,
    },
    /// The right-hand side or a delay was not finite.
    #[error("non-finite right-hand side or delay")]
    NotFinite,
    /// The collocation Jacobian was numerically singular.
    #[error(
        "singular collocation Jacobian (a mesh too coarse for the orbit, few intervals of low degree, is a common cause)"
    )]
    Singular,
}

impl PeriodicError {
    /// A short class name: `invalid_option`, `dimension_mismatch`, `no_convergence`,
    /// `not_finite`, `singular`.
    pub fn class(&self) -> &'static str {
        match self {
            PeriodicError::InvalidOption { .. } => "invalid_option",
            PeriodicError::DimensionMismatch { .. } => "dimension_mismatch",
            PeriodicError::NoConvergence { .. } => "no_convergence",
            PeriodicError::NotFinite => "not_finite",
            PeriodicError::Singular => "singular",
        }
    }
}
