//! `simulate`: the nonlinear DDE, eq. (7), from a perturbed sliding equilibrium with an
//! optional piecewise-constant parameter schedule (the paper's Fig. 6), summarised over the
//! window [settle, t_end], via `model::simulation::simulate`.

use crate::table::{Cell, Column, DataType, JobOutput, Row};
use model::Params;
use model::simulation::{
    InitialHistory, Method, ScheduleChange, Simulation, SimulationOptions, simulate,
};

/// `[simulate]` settings (also used by `continuation`).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// End time τ_end.
    pub t_end: f64,
    /// Start of the analysis window.
    pub settle: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// "auto", "explicit", "rosenbrock", "explicit8", "auto8" or "radau".
    pub method: &'static str,
    /// Step budget.
    pub max_steps: u64,
    /// |vr| ≤ stick_tol counts as sticking.
    pub stick_tol: f64,
    /// Constant perturbation of (x, u, z) added to the equilibrium history.
    pub perturbation: [f64; 3],
    /// Sampling interval of the time series; `None` for none.
    pub output_interval: Option<f64>,
    /// Parameter changes (time, name, value), sorted by time.
    pub schedule: Vec<(f64, &'static str, f64)>,
    /// Summarise each stretch of constant parameters after this settling time into the
    /// `segments/` table; `None` for none.
    pub segment_settle: Option<f64>,
}

/// Method names accepted in configs.
pub const METHODS: [&str; 6] = [
    "auto",
    "explicit",
    "rosenbrock",
    "explicit8",
    "auto8",
    "radau",
];

impl Default for Settings {
    fn default() -> Self {
        let d = SimulationOptions::default();
        let perturbation = match d.initial {
            InitialHistory::Equilibrium { perturbation } => perturbation,
            _ => [0.01, 0.0, 0.0],
        };
        Self {
            t_end: d.t_end,
            settle: d.settle,
            rtol: d.rtol,
            atol: d.atol,
            method: "auto",
            max_steps: d.max_steps,
            stick_tol: d.stick_tol,
            perturbation,
            output_interval: d.output_interval,
            schedule: Vec::new(),
            segment_settle: None,
        }
    }
}

/// A finished simulation, reduced to what rows need (keeps `model` types inside this layer).
pub(crate) struct Run {
    pub cells: Vec<Cell>,
    pub status: &'static str,
    pub message: String,
    pub timeseries: Vec<[f64; 4]>,
    pub history: model::simulation::HistorySnapshot,
    pub segments: Vec<Row>,
}

impl Settings {
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    fn options(
        &self,
        initial: InitialHistory,
        with_series: bool,
        history_span: f64,
    ) -> SimulationOptions {
        SimulationOptions {
            t_end: self.t_end,
            settle: self.settle,
            rtol: self.rtol,
            atol: self.atol,
            method: match self.method {
                "explicit" => Method::Explicit,
                "rosenbrock" => Method::Rosenbrock,
                "explicit8" => Method::Explicit8,
                "auto8" => Method::Auto8,
                "radau" => Method::Radau,
                _ => Method::Auto,
            },
            max_steps: self.max_steps,
            stick_tol: self.stick_tol,
            output_interval: if with_series {
                self.output_interval
            } else {
                None
            },
            initial,
            segment_settle: if with_series {
                self.segment_settle
            } else {
                None
            },
            history_span,
            // fields the model may add keep their defaults
            ..Default::default()
        }
    }

    fn schedule(&self) -> Vec<ScheduleChange> {
        self.schedule
            .iter()
            .map(|&(t, name, value)| ScheduleChange {
                t,
                name: name.to_string(),
                value,
            })
            .collect()
    }

    /// Run from the equilibrium (`previous = None`) or from a previous run's final history.
    pub(crate) fn run_from(
        &self,
        p: &Params,
        previous: Option<model::simulation::HistorySnapshot>,
        with_series: bool,
        history_span: f64,
    ) -> Run {
        let initial = match previous {
            None => InitialHistory::Equilibrium {
                perturbation: self.perturbation,
            },
            Some(h) => InitialHistory::Previous(h),
        };
        let sim = simulate(
            p,
            &self.schedule(),
            &self.options(initial, with_series, history_span),
        );
        summarise(sim)
    }
}

fn summary_cells(ok: bool, s: &model::simulation::Summary) -> Vec<Cell> {
    let g = |v: f64| Cell::F64(ok.then_some(v));
    vec![
        g(s.amplitude),
        g(s.x_max),
        g(s.x_min),
        g(s.u_max),
        g(s.u_min),
        Cell::F64(if ok { s.period } else { None }),
        Cell::Bool(ok.then_some(s.stick)),
        g(s.stick_fraction),
        Cell::Bool(ok.then_some(s.decayed)),
    ]
}

fn summarise(sim: Simulation) -> Run {
    let ok = sim.status.is_ok();
    let s = &sim.summary;
    // per-segment summaries only of runs that finished
    let segments = sim
        .segments
        .iter()
        .filter(|_| ok)
        .enumerate()
        .map(|(k, seg)| {
            let mut cells = vec![
                Cell::U32(Some(k as u32)),
                Cell::F64(Some(seg.t_start)),
                Cell::F64(Some(seg.t_end)),
            ];
            cells.extend(summary_cells(true, &seg.summary));
            Row {
                params: seg.params.values(),
                status: "ok",
                message: String::new(),
                cells,
            }
        })
        .collect();
    let mut cells = summary_cells(ok, s);
    cells.extend([
        Cell::Str(Some(sim.method.clone())),
        Cell::U64(Some(sim.steps)),
        Cell::U64(Some(sim.rejected)),
        Cell::U64(Some(sim.rhs_evals)),
        Cell::U64(Some(sim.jac_evals)),
    ]);
    let message = if ok {
        String::new()
    } else {
        sim.status.to_string()
    };
    Run {
        cells,
        status: sim.status.class(),
        message,
        timeseries: sim.timeseries,
        history: sim.final_history,
        segments,
    }
}

/// amplitude … steps, rejected, rhs_evals, jac_evals.
pub fn columns() -> Vec<Column> {
    use DataType::*;
    vec![
        Column::new("amplitude", F64),
        Column::new("x_max", F64),
        Column::new("x_min", F64),
        Column::new("u_max", F64),
        Column::new("u_min", F64),
        Column::new("period", F64),
        Column::new("stick", Bool),
        Column::new("stick_fraction", F64),
        Column::new("decayed", Bool),
        Column::new("method", Str),
        Column::new("steps", U64),
        Column::new("rejected", U64),
        Column::new("rhs_evals", U64),
        Column::new("jac_evals", U64),
    ]
}

/// One row (and the time series when asked for).
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let r = s.run_from(p, None, true, 0.0);
    let mut out = JobOutput::empty(job_id);
    out.push(p, r.status, r.message, r.cells);
    out.timeseries = r.timeseries;
    out.segments = r.segments;
    out
}

/// Columns of the `segments/` table (after job_id, the parameters in force, status, message).
pub fn segment_columns() -> Vec<Column> {
    use DataType::*;
    let mut c = vec![
        Column::new("segment", U32),
        Column::new("t_start", F64),
        Column::new("t_end", F64),
    ];
    c.extend(columns().into_iter().take(9));
    c
}
