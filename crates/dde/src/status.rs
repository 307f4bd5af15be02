//! How a numerical computation ended. A failed integration or eigenvalue solve is data, not a panic.

use std::fmt;

/// Outcome of a solver run. Variants carry the values that explain the outcome.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Finished as asked.
    Ok,
    /// The step budget ran out at time `t`.
    MaxSteps {
        /// Time reached.
        t: f64,
        /// The budget.
        max_steps: u64,
    },
    /// The step size fell below what floating point can resolve at time `t`.
    StepTooSmall {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// The state or the right-hand side stopped being finite at time `t`.
    NotFinite {
        /// Time at which a non-finite value appeared.
        t: f64,
    },
    /// An iteration (Newton, accuracy loop) did not converge.
    NoConvergence {
        /// What did not converge.
        what: String,
    },
}

impl Status {
    /// True for [`Status::Ok`].
    pub fn is_ok(&self) -> bool {
        matches!(self, Status::Ok)
    }

    /// A short machine-friendly class name: `ok`, `max_steps`, `step_too_small`,
    /// `not_finite`, `no_convergence` (the `status` column of the datasets).
    pub fn class(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::MaxSteps { .. } => "max_steps",
            Status::StepTooSmall { .. } => "step_too_small",
            Status::NotFinite { .. } => "not_finite",
            Status::NoConvergence { .. } => "no_convergence",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Ok => write!(f, "ok"),
            Status::MaxSteps { t, max_steps } => {
                write!(f, "step budget of {max_steps} exhausted at t = {t}")
            }
            Status::StepTooSmall { t, h } => write!(f, "step size {h:e} too small at t = {t}"),
            Status::NotFinite { t } => write!(f, "non-finite state at t = {t}"),
            Status::NoConvergence { what } => write!(f, "no convergence: {what}"),
        }
    }
}
