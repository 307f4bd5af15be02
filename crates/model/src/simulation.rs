//! Simulation of the nonlinear LuGre DDE with steady-state summaries — CONTRACT SKELETON
//! (filled by the integrator issue with `crates/integrator`).

use crate::Params;
use dde::Status;

/// Which time stepper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Explicit while not stiffness-limited, switching to the implicit method when it is.
    Auto,
    /// Explicit Runge–Kutta 5(4) with a continuous extension.
    Explicit,
    /// L-stable Rosenbrock (linearly implicit) method.
    Rosenbrock,
}

/// One change of the parameter schedule: from time `t` on, parameter `name` takes `value`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleChange {
    /// Switch time τ.
    pub t: f64,
    /// Parameter name (one of [`crate::PARAM_NAMES`]).
    pub name: String,
    /// New value.
    pub value: f64,
}

/// The initial function on [−τmax, 0].
#[derive(Clone, Debug, PartialEq)]
pub enum InitialHistory {
    /// The sliding equilibrium plus a constant perturbation of (x, u, z).
    Equilibrium {
        /// Perturbation added to (x, u, z).
        perturbation: [f64; 3],
    },
    /// A previous run's final history (continuation): samples (τ relative to the end, state)
    /// covering at least one delay, interpolated.
    Previous(HistorySnapshot),
}

/// The last stretch of a solution, enough to restart from it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HistorySnapshot {
    /// Times relative to the end (≤ 0), increasing.
    pub times: Vec<f64>,
    /// States (x, u, z) at those times.
    pub states: Vec<[f64; 3]>,
}

/// Options of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationOptions {
    /// End time.
    pub t_end: f64,
    /// Start of the analysis window (summaries use [settle, t_end]).
    pub settle: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Stepper.
    pub method: Method,
    /// Step budget.
    pub max_steps: u64,
    /// |vr| ≤ stick_tol counts as sticking.
    pub stick_tol: f64,
    /// Sample the solution every `output_interval` (for plots); `None` for no time series.
    pub output_interval: Option<f64>,
    /// Initial history.
    pub initial: InitialHistory,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            t_end: 500.0,
            settle: 400.0,
            rtol: 1e-6,
            atol: 1e-9,
            method: Method::Auto,
            max_steps: 10_000_000,
            stick_tol: 1e-4,
            output_interval: None,
            initial: InitialHistory::Equilibrium {
                perturbation: [0.01, 0.0, 0.0],
            },
        }
    }
}

/// Steady-state summary over the analysis window.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// (max x − min x)/2.
    pub amplitude: f64,
    /// max x.
    pub x_max: f64,
    /// min x.
    pub x_min: f64,
    /// max u.
    pub u_max: f64,
    /// min u.
    pub u_min: f64,
    /// Mean time between upward crossings of x through its window mean; `None` if not oscillating.
    pub period: Option<f64>,
    /// Whether vr = vb − u reached 0 within `stick_tol`.
    pub stick: bool,
    /// Share of the window with |vr| ≤ stick_tol.
    pub stick_fraction: f64,
    /// Converged to the sliding equilibrium.
    pub decayed: bool,
}

/// Result of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// How the run ended.
    pub status: Status,
    /// Summary (meaningful when status is ok).
    pub summary: Summary,
    /// The method that ran ("explicit", "rosenbrock", or "explicit+rosenbrock").
    pub method: String,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Sampled (τ, x, u, z) when an output interval was asked for.
    pub timeseries: Vec<[f64; 4]>,
    /// Final history, for continuation.
    pub final_history: HistorySnapshot,
}

/// Simulate eq. (7) at `p` with the piecewise-constant `schedule` (changes sorted by time).
pub fn simulate(p: &Params, schedule: &[ScheduleChange], opts: &SimulationOptions) -> Simulation {
    let _ = (p, schedule, opts);
    Simulation {
        status: Status::NoConvergence {
            what: "simulate is not implemented yet".into(),
        },
        summary: Summary {
            amplitude: f64::NAN,
            x_max: f64::NAN,
            x_min: f64::NAN,
            u_max: f64::NAN,
            u_min: f64::NAN,
            period: None,
            stick: false,
            stick_fraction: f64::NAN,
            decayed: false,
        },
        method: String::new(),
        steps: 0,
        rejected: 0,
        rhs_evals: 0,
        timeseries: Vec::new(),
        final_history: HistorySnapshot::default(),
    }
}
