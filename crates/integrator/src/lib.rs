//! # integrator — adaptive time stepping for delay differential equations
//!
//! Solves `x'(t) = f(t, x(t), x(t − τ_1), …, x(t − τ_K))` for any [`dde::DelaySystem`] from an
//! initial function on `[t0 − τmax, t0]`:
//!
//! * [`Method::Explicit`] — Dormand–Prince 5(4), FSAL, PI step control, with the order-4
//!   continuous extension serving as the history;
//! * [`Method::Rosenbrock`] — Rodas4, L-stable and stiffly accurate, linearly implicit with the
//!   analytic Jacobian `∂f/∂x(t)`, delayed terms explicit through the history;
//! * [`Method::Auto`] — Dormand–Prince, switching to Rodas4 while Hairer's stiffness test says
//!   the explicit method is stability-limited, and back.
//! * [`Method::Explicit8`] — DOP853, order 8 with the order-7 continuous extension (`contd8`,
//!   three more evaluations per step) as the history; [`Method::Auto8`] — DOP853 switching to
//!   Rodas4 like `Auto`. Fewer steps at tight tolerances where the explicit method is
//!   accuracy-limited, no gain where it is stability-limited (docs/perf/integrator.md).
//! * [`Method::Radau`] (default) — Radau IIA collocation with 5 stages (order 9, stage order 5,
//!   L-stable, stiffly accurate; Hairer's `radau`): simplified Newton with the analytic
//!   Jacobian, split by the real block diagonalisation of `A⁻¹` into one real and two complex
//!   `d × d` systems; the degree-5 collocation polynomial is the history. On the 1000-unit
//!   LuGre benchmark runs the fastest of the methods at equal error, at tolerances from 1e-4
//!   to 1e-10 (docs/perf/integrator.md).
//!
//! [`Method::Radau`], [`Method::Explicit`] and [`Method::Explicit8`] end their steps just past
//! the zeros of [`dde::DelaySystem::switching`] (kinks of `f`, LuGre: `vr = 0`): an explicit
//! step across a sign change is redone to end there, Radau shortens its trial before or after
//! the Newton iteration. Rodas4 and the switching methods step across them (landing did not
//! reduce Rodas4's error and cost `Auto` and `Auto8` 10–12 % more evaluations).
//!
//! The steps of the explicit methods and Rodas4 are limited to the smallest delay, so their
//! stages never reach into the unknown part of the solution. Radau's may be longer: the
//! stages whose delayed arguments fall inside the step take them from the step's own
//! collocation polynomial, renewed after every Newton iteration (the overlapping of Guglielmi
//! & Hairer's RADAR5), so that small delays do not cap the step (on `x' = −x(t − 0.003)`, 43
//! steps over [0, 5] at 1e-10 instead of 1667). The history is a ring buffer over
//! `[t − τmax, t]`; the derivative jumps at
//! `t0` and at system switches are propagated by the delays (up to order 5) and hit exactly.
//! Failures (step budget, step-size underflow, non-finite values) are a [`dde::Status`].
//!
//! Two levels: [`solve`] (Problem → Solution) and [`Integrator`], which can be advanced to a
//! time, given a new system there (piecewise-constant parameter schedules) and observed step by
//! step through the dense output ([`StepView`]).
//!
//! ```
//! use integrator::{InitialFunction, Options, Problem, solve};
//! use dde::{LinearDde, Matrix};
//! // x' = −x(t − 1), x = 1 on [−1, 0]; on [1, 2]: x = 1 − t + (t − 1)²/2.
//! let sys = LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-1.0]]))]).unwrap();
//! let problem = Problem::new(sys, 0.0, 2.0, InitialFunction::Constant(vec![1.0]));
//! let sol = solve(&problem, &Options::default());
//! assert!(sol.status.is_ok());
//! assert!((sol.y[0] - (-0.5)).abs() < 1e-6);
//! assert_eq!(sol.method_used, "radau");
//! ```
#![warn(missing_docs)]

mod history;
mod linalg;
mod radau;
pub mod root;
mod solver;
mod tableau;

pub use history::{InitialFunction, StateFn};
pub use solver::{Integrator, Method, Options, Stats, StepView, UnknownMethod};

use dde::{DelaySystem, Status};

/// A DDE initial-value problem on `[t0, t_end]`.
#[derive(Clone, Debug)]
pub struct Problem<S> {
    /// The right-hand side.
    pub system: S,
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t_end: f64,
    /// The initial function on `[t0 − τmax, t0]`.
    pub history: InitialFunction,
    /// Output times: the solution is sampled every `output_interval` from `t0` (`None`: no
    /// samples, only the final state).
    pub output_interval: Option<f64>,
}

impl<S> Problem<S> {
    /// A problem without sampled output.
    pub fn new(system: S, t0: f64, t_end: f64, history: InitialFunction) -> Self {
        Self {
            system,
            t0,
            t_end,
            history,
            output_interval: None,
        }
    }
}

/// The outcome of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// How the run ended.
    pub status: Status,
    /// The time reached (`t_end` when the status is ok).
    pub t: f64,
    /// The state at `t`.
    pub y: Vec<f64>,
    /// Work statistics.
    pub stats: Stats,
    /// Which methods ran (see [`Stats::methods_used`]).
    pub method_used: &'static str,
    /// Sample times (when `output_interval` was set).
    pub times: Vec<f64>,
    /// Sampled states, one per sample time.
    pub states: Vec<Vec<f64>>,
}

/// Solve `problem` with `options`.
pub fn solve<S: DelaySystem + Clone>(problem: &Problem<S>, options: &Options) -> Solution {
    let mut it = Integrator::new(
        problem.system.clone(),
        problem.t0,
        problem.history.clone(),
        options.clone(),
    );
    let mut times = Vec::new();
    let mut states = Vec::new();
    let d = problem.system.dim();
    if let Some(dt) = problem
        .output_interval
        .filter(|dt| *dt > 0.0 && dt.is_finite())
    {
        times.push(problem.t0);
        states.push(it.state().to_vec());
        let mut n = 1u64;
        it.advance_to(problem.t_end, &mut |step| {
            loop {
                let s = problem.t0 + n as f64 * dt;
                if s > step.t || s > problem.t_end {
                    break;
                }
                let mut v = vec![0.0; d];
                step.eval(s, &mut v);
                times.push(s);
                states.push(v);
                n += 1;
            }
        });
    } else {
        it.advance_to(problem.t_end, &mut |_| {});
    }
    let stats = it.stats();
    Solution {
        status: it.status().clone(),
        t: it.time(),
        y: it.state().to_vec(),
        stats,
        method_used: stats.methods_used(),
        times,
        states,
    }
}
