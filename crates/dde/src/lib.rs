//! # dde — the vocabulary of delay differential equations with constant delays
//!
//! Every numerical crate of stickslip speaks in these types:
//!
//! * [`DelaySystem`] — a right-hand side `x'(t) = f(t, x(t), x(t − τ_1), …, x(t − τ_K))`
//!   with constant delays `τ_k > 0`, with its Jacobians with respect to the current and the
//!   delayed states (analytic where the implementor knows them, central differences otherwise).
//! * [`LinearDde`] — the linear constant-coefficient DDE
//!   `x'(t) = A_0 x(t) + Σ_k A_k x(t − τ_k)`, its characteristic matrix
//!   `Δ(s) = s I − A_0 − Σ_k A_k e^{−s τ_k}` and the characteristic function `det Δ(s)`.
//! * [`Matrix`] — a small dense row-major real matrix (the systems here have d = 3).
//! * [`Status`] — how a numerical computation ended; a failure is a value, never a panic.
//!
//! The crate knows nothing of friction, of files or of threads.
//!
//! ```
//! use dde::{LinearDde, Matrix};
//! use num_complex::Complex64;
//! // x' = −x(t − 1): Δ(s) = s + e^{−s}
//! let dde = LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-1.0]]))]).unwrap();
//! let s = Complex64::new(0.3, 0.7);
//! let d = dde.characteristic_determinant(s);
//! assert!((d - (s + (-s).exp())).norm() < 1e-14);
//! ```
#![warn(missing_docs)]

mod linear;
mod matrix;
mod status;
mod system;

pub use linear::{DelayTerm, LinearDde, LinearDdeError};
pub use matrix::{Matrix, complex_det, complex_det_and_derivative};
pub use status::Status;
pub use system::{DelaySystem, fd_jacobians};

/// Complex numbers used throughout (re-exported from `num-complex`).
pub use num_complex::Complex64;
