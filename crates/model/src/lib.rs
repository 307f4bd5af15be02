//! # model — the LuGre friction oscillator with delayed position feedback
//!
//! The physics of the seed paper ("Controlling the nature of bifurcation in friction-induced
//! vibrations with a dynamic (LuGre) friction model by delayed position feedback"), in its
//! nondimensional form, eq. (7):
//!
//! ```text
//! x' = u
//! u' = −2ξu − x + (n0 + kc1 (x(τ − t1) − x)) (σ0 z + σ1 z' + σ2 vr)
//! z' = vr − σ0 z |vr| / g(vr),      vr = vb − u,
//! g(v) = μk + (μs − μk) e^{−(v/vs)²}
//! ```
//!
//! * [`Params`] — the eleven parameters with validation ([`ParamError`] names the field, its
//!   value and the allowed range).
//! * [`friction`] — the Stribeck curve `g`, `g'` and the LuGre friction law (eqs. 4–6).
//! * [`LuGre`] — the right-hand side of eq. (7) as a [`dde::DelaySystem`] with analytic
//!   Jacobians.
//! * [`linearization`] — the sliding equilibrium, the matrices `L`, `R` of eq. (8), the
//!   linear DDE and the closed-form characteristic function (eq. 12).
//! * [`hopf`] — the closed-form Hopf boundary (eq. 15), corrected.
//!
//! Several printed formulas of the paper are wrong; every correction is derived and tested,
//! and listed in `docs/paper-notes.md`.
//!
//! ```
//! use model::{Params, linearization::Linearization};
//! let p = Params::paper();
//! let lin = Linearization::new(&p).unwrap();
//! // the equilibrium is a zero of the right-hand side
//! let eq = lin.equilibrium();
//! assert!(eq.x > 0.0 && eq.u == 0.0 && eq.z > 0.0);
//! ```
#![warn(missing_docs)]

pub mod bautin;
pub mod charts;
pub mod criticality;
pub mod fold_curve;
pub mod friction;
pub mod hopf;
pub mod linearization;
pub mod lugre_ad;
mod params;
pub mod periodic_orbit;
pub mod simulation;
mod system;
#[cfg(test)]
mod test_support;

pub use params::{PARAM_MAX, PARAM_MIN, PARAM_NAMES, Param, ParamError, Params, UnknownParam};
pub use system::LuGre;
