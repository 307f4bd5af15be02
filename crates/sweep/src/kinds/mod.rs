//! The job kinds: the ONLY module that calls into `model`.
//!
//! Each kind has a settings struct (validated from its config section), a column list, and a
//! `run` that turns one parameter point into rows. Failures of the numerics become rows with a
//! failure `status` and a `message`; a panic inside the numerics is caught and becomes a row
//! with status `panic`. Adding a kind means: a module here, a
//! variant of [`Task`], one arm in [`Task::columns`] / [`Task::run`], and its config section.

pub mod continuation;
pub mod critical_velocity;
pub mod criticality;
pub mod eigen;
pub mod hopf_curve;
pub mod points;
pub mod simulate;

use crate::table::{Cell, Column, JobOutput};
use model::Params;

/// The validated work of a sweep: which kind, with its settings.
#[derive(Clone, Debug, PartialEq)]
pub enum Task {
    /// Enumerate the grid only.
    Points,
    /// Rightmost characteristic roots.
    Eigen(eigen::Settings),
    /// Critical belt velocities.
    CriticalVelocity(critical_velocity::Settings),
    /// First Lyapunov coefficient at every Hopf point in vb.
    Criticality(criticality::Settings),
    /// Hopf curves in the (t1, kc1) plane.
    HopfCurve(hopf_curve::Settings),
    /// Nonlinear simulation with summaries.
    Simulate(simulate::Settings),
    /// Up-and-down continuation of simulations along one parameter.
    Continuation(continuation::Settings),
}

impl Task {
    /// The kind's name as written in configs.
    pub fn kind(&self) -> &'static str {
        match self {
            Task::Points => "points",
            Task::Eigen(_) => "eigen",
            Task::CriticalVelocity(_) => "critical_velocity",
            Task::Criticality(_) => "criticality",
            Task::HopfCurve(_) => "hopf_curve",
            Task::Simulate(_) => "simulate",
            Task::Continuation(_) => "continuation",
        }
    }

    /// Kind-specific columns (after job_id, the eleven parameters, status, message).
    pub fn columns(&self) -> Vec<Column> {
        match self {
            Task::Points => Vec::new(),
            Task::Eigen(_) => eigen::columns(),
            Task::CriticalVelocity(_) => critical_velocity::columns(),
            Task::Criticality(_) => criticality::columns(),
            Task::HopfCurve(_) => hopf_curve::columns(),
            Task::Simulate(_) => simulate::columns(),
            Task::Continuation(_) => continuation::columns(),
        }
    }

    /// Whether the kind writes a `timeseries/` table.
    pub fn has_timeseries(&self) -> bool {
        matches!(self, Task::Simulate(s) if s.output_interval.is_some())
    }

    /// Run one job. Never panics: a panic in the numerics becomes a `panic` row.
    pub fn run(&self, job_id: u64, p: &Params) -> JobOutput {
        let width = self.columns().len();
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match self {
            Task::Points => points::run(job_id, p),
            Task::Eigen(s) => eigen::run(s, job_id, p),
            Task::CriticalVelocity(s) => critical_velocity::run(s, job_id, p),
            Task::Criticality(s) => criticality::run(s, job_id, p),
            Task::HopfCurve(s) => hopf_curve::run(s, job_id, p),
            Task::Simulate(s) => simulate::run(s, job_id, p),
            Task::Continuation(s) => continuation::run(s, job_id, p),
        }));
        caught.unwrap_or_else(|payload| {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            JobOutput::failed(
                job_id,
                p,
                "panic",
                format!("the job panicked: {msg}"),
                width,
            )
        })
    }

    /// Columns of the `segments/` table, for kinds that write one.
    pub fn segment_columns(&self) -> Option<Vec<Column>> {
        match self {
            Task::Simulate(s) if s.segment_settle.is_some() => Some(simulate::segment_columns()),
            _ => None,
        }
    }

    /// Rough work per job, in words, for `stickslip plan`.
    pub fn cost_per_job(&self) -> String {
        match self {
            Task::Points => "no computation".into(),
            Task::Eigen(s) => format!("1 spectral eigenvalue solve ({})", s.describe_nodes()),
            Task::CriticalVelocity(s) => format!(
                "~{} spectral solves ({} bracketing points + refinement, {})",
                s.points + 20,
                s.points,
                s.spectral.describe_nodes()
            ),
            Task::Criticality(s) => format!(
                "~{} spectral solves ({} bracketing points + refinement, {}) + 1 normal form per Hopf point",
                s.search.points + 20,
                s.search.points,
                s.search.spectral.describe_nodes()
            ),
            Task::HopfCurve(s) => format!(
                "{} closed-form curve samples per branch + 1 spectral check each ({})",
                s.samples,
                s.spectral.describe_nodes()
            ),
            Task::Simulate(s) => format!("1 simulation over τ ∈ [0, {}]", s.t_end),
            Task::Continuation(s) => format!(
                "{} chained simulations over τ ∈ [0, {}] each (up and down)",
                2 * s.values.len(),
                s.sim.t_end
            ),
        }
    }
}

/// Failure class and message of a chart error (the `status` and `message` columns).
pub(crate) fn chart_failure(e: &model::charts::ChartError) -> (&'static str, String) {
    use model::charts::ChartError as E;
    let class = match e {
        E::Param(_) => "invalid_param",
        E::InvalidOption { .. } => "invalid_option",
        E::NoConvergence(_) => "no_convergence",
        E::NotImplemented(_) => "not_implemented",
        #[allow(unreachable_patterns)]
        _ => "error",
    };
    (class, e.to_string())
}

/// `Some(v)` as an f64 cell.
pub(crate) fn f(v: f64) -> Cell {
    Cell::F64(Some(v))
}
