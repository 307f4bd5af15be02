//! What a simulation is asked to do: the method, the schedule, the initial history, the
//! options, and their validation.

use crate::{PARAM_NAMES, ParamError, Params};

/// Which time stepper: the integrator's methods, named in configs by [`Method::as_str`]
/// (`FromStr` / `Display`).
pub use integrator::{Method, UnknownMethod};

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
    /// Stepper (default [`Method::Radau`]).
    pub method: Method,
    /// Step budget.
    pub max_steps: u64,
    /// |vr| ≤ stick_tol counts as sticking.
    pub stick_tol: f64,
    /// Sample the solution every `output_interval` (for plots); `None` for no time series.
    pub output_interval: Option<f64>,
    /// Initial history.
    pub initial: InitialHistory,
    /// Per-segment summaries: for each stretch of constant parameters `[s_k, s_{k+1}]` of the
    /// schedule, summarise `[s_k + segment_settle, s_{k+1}]` into [`Simulation::segments`](super::Simulation::segments)
    /// (`None`: no per-segment summaries).
    pub segment_settle: Option<f64>,
    /// [`Simulation::final_history`](super::Simulation::final_history) covers at least this long before the end, beyond the
    /// largest delay of the run (a continuation that goes on to a longer delay needs that much
    /// history) (default 0).
    pub history_span: f64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            t_end: 500.0,
            settle: 400.0,
            rtol: 1e-6,
            atol: 1e-9,
            method: Method::default(),
            max_steps: 10_000_000,
            stick_tol: 1e-4,
            output_interval: None,
            initial: InitialHistory::Equilibrium {
                perturbation: [0.01, 0.0, 0.0],
            },
            segment_settle: None,
            history_span: 0.0,
        }
    }
}

/// Why a simulation could not start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// A parameter (initially or after a schedule change) is out of range.
    #[error("{context}: {source}")]
    Param {
        /// Where: "initial parameters" or "after the change at t = …".
        context: String,
        /// The violation.
        source: ParamError,
    },
    /// A schedule change names no parameter.
    #[error("schedule change #{index}: unknown parameter `{name}` (allowed: {allowed})")]
    UnknownParameter {
        /// Position in the schedule.
        index: usize,
        /// The name given.
        name: String,
        /// The allowed names.
        allowed: String,
    },
    /// A schedule change has a non-finite or negative time or a non-finite value, or the
    /// times are not sorted.
    #[error("schedule change #{index}: {what}")]
    Schedule {
        /// Position in the schedule.
        index: usize,
        /// What is wrong.
        what: String,
    },
    /// An option is out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    Option {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The continuation snapshot is unusable.
    #[error("initial history snapshot: {0}")]
    Snapshot(String),
}

/// Smallest `rtol`: a relative tolerance of a few roundings leaves no room for the error
/// estimate (about 1e-14 is where the methods' steps stall).
pub const RTOL_MIN: f64 = 1e-14;
/// Largest `rtol` and `atol`: looser tolerances let the error control accept steps whose
/// error is of the size of the solution (at rtol = atol = 1e3 the stick-slip run's x_max came
/// out as −5.88 where it is 0.41), which no summary should be computed from.
pub const TOL_MAX: f64 = 1e-2;

/// The stretches of constant parameters of a validated schedule: `(start time, params)`.
pub type Segments = Vec<(f64, Params)>;

/// Validate the inputs of [`simulate`](super::simulate) and return the parameter segments.
pub fn validate_inputs(
    p: &Params,
    schedule: &[ScheduleChange],
    opts: &SimulationOptions,
) -> Result<Segments, SimulationError> {
    p.validate().map_err(|source| SimulationError::Param {
        context: "initial parameters".into(),
        source,
    })?;
    let opt = |name, value: f64, ok: bool, allowed| {
        if ok {
            Ok(())
        } else {
            Err(SimulationError::Option {
                name,
                value,
                allowed,
            })
        }
    };
    opt(
        "t_end",
        opts.t_end,
        opts.t_end.is_finite() && opts.t_end > 0.0,
        "finite and > 0",
    )?;
    opt(
        "settle",
        opts.settle,
        opts.settle.is_finite() && opts.settle >= 0.0 && opts.settle < opts.t_end,
        "finite, >= 0 and < t_end",
    )?;
    opt(
        "rtol",
        opts.rtol,
        (RTOL_MIN..=TOL_MAX).contains(&opts.rtol),
        "in [1e-14, 0.01]",
    )?;
    opt(
        "atol",
        opts.atol,
        opts.atol > 0.0 && opts.atol <= TOL_MAX,
        "> 0 and <= 0.01",
    )?;
    opt(
        "stick_tol",
        opts.stick_tol,
        opts.stick_tol.is_finite() && opts.stick_tol >= 0.0,
        "finite and >= 0",
    )?;
    if let Some(dt) = opts.output_interval {
        opt(
            "output_interval",
            dt,
            dt.is_finite() && dt > 0.0,
            "finite and > 0",
        )?;
    }
    if let Some(s) = opts.segment_settle {
        opt(
            "segment_settle",
            s,
            s.is_finite() && s >= 0.0,
            "finite and >= 0",
        )?;
    }
    opt(
        "history_span",
        opts.history_span,
        opts.history_span.is_finite() && opts.history_span >= 0.0,
        "finite and >= 0",
    )?;
    if let InitialHistory::Previous(snap) = &opts.initial {
        check_snapshot(snap)?;
    }
    let mut segments: Segments = vec![(0.0, *p)];
    let mut last_t = 0.0f64;
    for (index, c) in schedule.iter().enumerate() {
        if !PARAM_NAMES.contains(&c.name.as_str()) {
            return Err(SimulationError::UnknownParameter {
                index,
                name: c.name.clone(),
                allowed: PARAM_NAMES.join(", "),
            });
        }
        if !(c.t.is_finite() && c.t >= 0.0) {
            return Err(SimulationError::Schedule {
                index,
                what: format!("time {} must be finite and >= 0", c.t),
            });
        }
        if !c.value.is_finite() {
            return Err(SimulationError::Schedule {
                index,
                what: format!("value {} of `{}` is not finite", c.value, c.name),
            });
        }
        if c.t < last_t {
            return Err(SimulationError::Schedule {
                index,
                what: format!("time {} is before the previous change at {last_t}", c.t),
            });
        }
        last_t = c.t;
        let mut q = segments[segments.len() - 1].1;
        q.set(&c.name, c.value);
        q.validate().map_err(|source| SimulationError::Param {
            context: format!("after the change at t = {}", c.t),
            source,
        })?;
        let n = segments.len();
        if segments[n - 1].0 == c.t {
            segments[n - 1].1 = q;
        } else if c.t < opts.t_end {
            segments.push((c.t, q));
        }
    }
    Ok(segments)
}

pub(super) fn check_snapshot(snap: &HistorySnapshot) -> Result<(), SimulationError> {
    let bad = |w: &str| Err(SimulationError::Snapshot(w.into()));
    if snap.times.is_empty() || snap.times.len() != snap.states.len() {
        return bad("times and states must be non-empty and of equal length");
    }
    if snap.times.iter().any(|t| !t.is_finite() || *t > 0.0) {
        return bad("times must be finite and <= 0");
    }
    if snap.times.windows(2).any(|w| w[1] <= w[0]) {
        return bad("times must increase");
    }
    if snap.states.iter().flatten().any(|v| !v.is_finite()) {
        return bad("states must be finite");
    }
    Ok(())
}
