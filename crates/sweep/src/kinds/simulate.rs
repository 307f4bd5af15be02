//! `simulate`: the nonlinear DDE, eq. (7), from a perturbed sliding equilibrium with an
//! optional piecewise-constant parameter schedule (the paper's Fig. 6), summarised over the
//! window [settle, t_end], via `model::simulation::simulate`. Side tables: `timeseries/`
//! (sampled τ, x, u, z with `output_interval`) and `segments/` (one summary per stretch of
//! constant parameters with `segment_settle`).

use super::{Kind, kv};
use crate::config::{Check, ConfigError, KindCx, param_check, quoted};
use crate::plot::FigureFn;
use crate::table::{Head, Output, SideTable, TableSpec};
use model::simulation::{
    HistorySnapshot, InitialHistory, Method, ScheduleChange, Simulation, SimulationError,
    SimulationOptions, simulate, validate_inputs,
};
use model::{PARAM_NAMES, Param, Params};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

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
    /// The time stepper.
    pub method: Method,
    /// Step budget.
    pub max_steps: u64,
    /// |vr| ≤ stick_tol counts as sticking.
    pub stick_tol: f64,
    /// Constant perturbation of (x, u, z) added to the equilibrium history.
    pub perturbation: [f64; 3],
    /// Sampling interval of the time series; `None` for none.
    pub output_interval: Option<f64>,
    /// Parameter changes (time, name, value), sorted by time.
    pub schedule: Vec<(f64, Param, f64)>,
    /// Summarise each stretch of constant parameters after this settling time into the
    /// `segments/` table; `None` for none.
    pub segment_settle: Option<f64>,
}

/// The raw `[simulate]` section.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawSimulate {
    t_end: Option<Spanned<f64>>,
    settle: Option<Spanned<f64>>,
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    method: Option<Spanned<String>>,
    max_steps: Option<Spanned<i64>>,
    stick_tol: Option<Spanned<f64>>,
    perturbation: Option<Spanned<Vec<f64>>>,
    /// `output_interval` (refused by `continuation`).
    pub output_interval: Option<Spanned<f64>>,
    /// `segment_settle` (refused by `continuation`).
    pub segment_settle: Option<Spanned<f64>>,
    /// `[[simulate.schedule]]`.
    pub schedule: Vec<Spanned<crate::config::raw::RawChange>>,
}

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
            method: d.method,
            max_steps: d.max_steps,
            stick_tol: d.stick_tol,
            perturbation,
            output_interval: d.output_interval,
            schedule: Vec::new(),
            segment_settle: None,
        }
    }
}

crate::record! {
    /// The steady-state summary columns (main table and `segments/`).
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct SummaryCells {
        /// (max x − min x)/2 over the window.
        pub amplitude: Option<f64>,
        /// max x.
        pub x_max: Option<f64>,
        /// min x.
        pub x_min: Option<f64>,
        /// max u.
        pub u_max: Option<f64>,
        /// min u.
        pub u_min: Option<f64>,
        /// Mean period; null if not oscillating.
        pub period: Option<f64>,
        /// Whether the block sticks.
        pub stick: Option<bool>,
        /// Share of the window spent sticking.
        pub stick_fraction: Option<f64>,
        /// Decays to the sliding equilibrium, by the envelope heuristic (docs/config.md).
        pub decayed: Option<bool>,
    }
}

impl SummaryCells {
    /// The summary's cells; all null unless `ok`.
    fn of(ok: bool, s: &model::simulation::Summary) -> Self {
        let g = |v: f64| ok.then_some(v);
        Self {
            amplitude: g(s.amplitude),
            x_max: g(s.x_max),
            x_min: g(s.x_min),
            u_max: g(s.u_max),
            u_min: g(s.u_min),
            period: if ok { s.period } else { None },
            stick: ok.then_some(s.stick),
            stick_fraction: g(s.stick_fraction),
            decayed: ok.then_some(s.decayed),
        }
    }
}

crate::record! {
    /// amplitude … decayed, then method, steps, rejected, rhs_evals, jac_evals.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct SimRow {
        /// The summary over [settle, t_end].
        pub summary: SummaryCells,
        /// The method that ran.
        pub method: Option<String>,
        /// Accepted steps.
        pub steps: Option<u64>,
        /// Rejected steps.
        pub rejected: Option<u64>,
        /// Right-hand-side evaluations.
        pub rhs_evals: Option<u64>,
        /// Jacobian evaluations.
        pub jac_evals: Option<u64>,
    }
}

crate::record! {
    /// A sample of the time series.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Sample {
        /// Time τ.
        pub tau: f64,
        /// Displacement.
        pub x: f64,
        /// Velocity.
        pub u: f64,
        /// Bristle deflection.
        pub z: f64,
    }
}

crate::record! {
    /// The summary of one stretch of constant parameters, at the parameters in force.
    #[derive(Clone, Debug, PartialEq)]
    pub struct SegmentRow {
        /// The parameters in force, status, message.
        pub head: Head,
        /// Index of the stretch (0 before the first change).
        pub segment: Option<u32>,
        /// Its start.
        pub t_start: Option<f64>,
        /// Its end.
        pub t_end: Option<f64>,
        /// Its summary over [t_start + segment_settle, t_end].
        pub summary: SummaryCells,
    }
}

/// `timeseries/`: (τ, x, u, z) every `output_interval`.
pub const TIMESERIES: SideTable<Sample> = SideTable::series("timeseries", "tau");

/// `segments/`: one summary per stretch of constant parameters.
pub const SEGMENTS: SideTable<SegmentRow> = SideTable::new("segments");

/// A finished simulation, reduced to what rows need (keeps `model` types inside this layer).
pub(crate) struct Run {
    pub cells: SimRow,
    pub status: &'static str,
    pub message: String,
    pub simulation: Simulation,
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
            method: self.method,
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
                name: name.name().to_string(),
                value,
            })
            .collect()
    }

    /// Run from the equilibrium (`previous = None`) or from a previous run's final history.
    pub(crate) fn run_from(
        &self,
        p: &Params,
        previous: Option<HistorySnapshot>,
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
        let ok = sim.status.is_ok();
        Run {
            cells: SimRow {
                summary: SummaryCells::of(ok, &sim.summary),
                method: Some(sim.method.clone()),
                steps: Some(sim.steps),
                rejected: Some(sim.rejected),
                rhs_evals: Some(sim.rhs_evals),
                jac_evals: Some(sim.jac_evals),
            },
            status: sim.status.class(),
            message: if ok {
                String::new()
            } else {
                sim.status.to_string()
            },
            simulation: sim,
        }
    }

    /// Validate a `[simulate]` section.
    pub fn from_raw(
        cx: &KindCx<'_>,
        raw: Option<&Spanned<RawSimulate>>,
    ) -> Result<Self, ConfigError> {
        let d = Self::default();
        let Some(raw) = raw else { return Ok(d) };
        let r = raw.get_ref();
        let value = |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());
        let t_end = value(&r.t_end, d.t_end);
        let settle = value(
            &r.settle,
            if d.settle < t_end {
                d.settle
            } else {
                0.8 * t_end
            },
        );
        let (rtol, atol, stick_tol) = (
            value(&r.rtol, d.rtol),
            value(&r.atol, d.atol),
            value(&r.stick_tol, d.stick_tol),
        );
        let output_interval = r.output_interval.as_ref().map(|s| *s.get_ref());
        let segment_settle = r.segment_settle.as_ref().map(|s| *s.get_ref());
        // The ranges of the options are the model's (`validate_inputs`): its error is reported
        // at the key.
        let probe = SimulationOptions {
            t_end,
            settle,
            rtol,
            atol,
            stick_tol,
            output_interval,
            segment_settle,
            ..SimulationOptions::default()
        };
        if let Err(SimulationError::Option {
            name,
            value,
            allowed,
        }) = validate_inputs(&Params::paper(), &[], &probe)
        {
            let key = match name {
                "t_end" => &r.t_end,
                "settle" => r.settle.as_ref().map_or(&r.t_end, |_| &r.settle),
                "rtol" => &r.rtol,
                "atol" => &r.atol,
                "stick_tol" => &r.stick_tol,
                "output_interval" => &r.output_interval,
                "segment_settle" => &r.segment_settle,
                _ => &None,
            };
            let why = if name == "settle" {
                format!(" (t_end = {t_end}: summaries use [settle, t_end])")
            } else {
                String::new()
            };
            return Err(cx.err(
                key.as_ref().map_or(raw.span(), |s| s.span()),
                &format!("simulate.{name}"),
                format!("{value} is not allowed: must be {allowed}{why}"),
            ));
        }
        let method = match &r.method {
            None => d.method,
            Some(m) => m
                .get_ref()
                .parse::<Method>()
                .map_err(|e| cx.err(m.span(), "simulate.method", e.to_string()))?,
        };
        let perturbation = match &r.perturbation {
            None => d.perturbation,
            Some(p) => {
                let v = p.get_ref();
                match v.as_slice() {
                    [a, b, c] if v.iter().all(|x| x.is_finite()) => [*a, *b, *c],
                    _ => {
                        return Err(cx.err(
                            p.span(),
                            "simulate.perturbation",
                            "must be three finite numbers [dx, du, dz]",
                        ));
                    }
                }
            }
        };
        let output_interval = match output_interval {
            None => None,
            Some(h) => {
                if t_end / h > 1e8 {
                    return Err(cx.err(
                        r.output_interval.as_ref().map_or(raw.span(), |s| s.span()),
                        "simulate.output_interval",
                        format!("{h} gives more than 10^8 samples per job over t_end = {t_end}"),
                    ));
                }
                if h > t_end {
                    return Err(cx.err(
                        r.output_interval.as_ref().map_or(raw.span(), |s| s.span()),
                        "simulate.output_interval",
                        format!(
                            "{h} is longer than the run: must be <= t_end = {t_end} (the series would hold the sample at 0 only)"
                        ),
                    ));
                }
                Some(h)
            }
        };
        let mut schedule = Vec::new();
        let mut last_t = 0.0;
        for (k, c) in r.schedule.iter().enumerate() {
            let path = format!("simulate.schedule[{k}]");
            let ch = c.get_ref();
            let Some(t) = &ch.t else {
                return Err(cx.err(
                    c.span(),
                    &path,
                    "missing `t`: each change is { t = switch time, <param> = new value, … }",
                ));
            };
            let tv = cx.float(&ch.t, &format!("{path}.t"), 0.0, Check::NonNegative)?;
            if tv < last_t || tv > t_end {
                return Err(cx.err(t.span(), &format!("{path}.t"), format!("t = {tv} must lie in [{last_t}, t_end = {t_end}]: changes are sorted by time")));
            }
            if k > 0 && tv == last_t {
                return Err(cx.err(
                    t.span(),
                    &format!("{path}.t"),
                    format!(
                        "t = {tv} is the time of the change before: set every parameter that \
                         changes at one time in one change"
                    ),
                ));
            }
            last_t = tv;
            let mut any = false;
            for (name, v) in ch.params() {
                let Some(v) = v else { continue };
                let x = *v.get_ref();
                if let Err(allowed) = param_check(name, x) {
                    return Err(cx.err(
                        v.span(),
                        &format!("{path}.{name}"),
                        format!("{x} is out of range: `{name}` must be {allowed}"),
                    ));
                }
                schedule.push((tv, name, x));
                any = true;
            }
            if !any {
                return Err(cx.err(
                    c.span(),
                    &path,
                    format!(
                        "a schedule change sets no parameter: add one of {}",
                        quoted(&PARAM_NAMES)
                    ),
                ));
            }
        }
        let segment_settle = match (&r.segment_settle, segment_settle) {
            (Some(s), Some(x)) => {
                segment_settle_fits(cx, x, s.span(), &schedule, t_end)?;
                Some(x)
            }
            _ => None,
        };
        Ok(Self {
            t_end,
            settle,
            rtol,
            atol,
            method,
            max_steps: cx.int(&r.max_steps, "simulate.max_steps", d.max_steps, 1, i64::MAX)?,
            stick_tol,
            perturbation,
            output_interval,
            schedule,
            segment_settle,
        })
    }
}

/// From this many samples per job `stickslip plan` says what a job's time series holds in
/// memory.
const SAMPLES_MEMORY_NOTE: u64 = 1_000_000;
/// Peak memory per time-series sample of a running job (samples, rows, Arrow buffers).
const BYTES_PER_SAMPLE: f64 = 71.0;

impl Kind for Settings {
    const NAME: &'static str = "simulate";
    const SECTIONS: &'static [&'static str] = &["simulate"];
    type Section = RawSimulate;
    type Row = SimRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        Self::from_raw(cx, cx.raw.simulate.as_ref())
    }

    /// One row, the time series and the segment summaries (of a run that finished).
    fn run(&self, p: &Params) -> Output<SimRow> {
        let r = self.run_from(p, None, true, 0.0);
        let ok = r.status == "ok";
        let mut out = Output::new();
        out.push(p, r.status, r.message, r.cells);
        let sim = r.simulation;
        if self.output_interval.is_some() {
            let ts = out.side(&TIMESERIES);
            ts.reserve(sim.timeseries.len());
            for &[tau, x, u, z] in &sim.timeseries {
                ts.push(&Sample { tau, x, u, z });
            }
        }
        if self.segment_settle.is_some() && ok {
            let seg = out.side(&SEGMENTS);
            for (k, s) in sim.segments.iter().enumerate() {
                seg.push(&SegmentRow {
                    head: Head::ok(&s.params),
                    segment: Some(k as u32),
                    t_start: Some(s.t_start),
                    t_end: Some(s.t_end),
                    summary: SummaryCells::of(true, &s.summary),
                });
            }
        }
        out
    }

    fn side_tables(&self) -> Vec<TableSpec> {
        let mut v = Vec::new();
        if self.output_interval.is_some() {
            v.push(TIMESERIES.spec());
        }
        if self.segment_settle.is_some() {
            v.push(SEGMENTS.spec());
        }
        v
    }

    fn all_side_tables() -> Vec<TableSpec> {
        vec![TIMESERIES.spec(), SEGMENTS.spec()]
    }

    fn cost_per_job(&self) -> String {
        format!("1 simulation over τ ∈ [0, {}]", self.t_end)
    }

    fn heavy(&self) -> bool {
        true
    }

    fn plan_notes(&self, jobs: u64) -> Vec<String> {
        match self.output_interval {
            Some(h) => {
                // the sample at t_end counts where k·h rounds a few ulps past it
                let per = (self.t_end / h * (1.0 + 16.0 * f64::EPSILON)).floor() as u64 + 1;
                let mut notes = vec![format!(
                    "time series: ~{per} samples per job, ~{} in all",
                    per.saturating_mul(jobs)
                )];
                // a job's samples stay in memory until its rows are written: about 71 bytes
                // each (measured: 1.42 GB peak for 2e7 samples in one job)
                if per >= SAMPLES_MEMORY_NOTE {
                    let mb = per as f64 * BYTES_PER_SAMPLE / 1e6;
                    notes.push(format!(
                        "a running job holds its time series in memory until it is written: \
                         about {mb:.0} MB per job, times the threads (--threads)"
                    ));
                }
                notes
            }
            None => Vec::new(),
        }
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::simulate::figure);

    fn describe(&self) -> Vec<(String, String)> {
        let opt = |v: Option<f64>| v.map_or("none".to_string(), |x| x.to_string());
        let mut v = vec![
            kv("t_end", self.t_end),
            kv("settle", self.settle),
            kv("rtol", self.rtol),
            kv("atol", self.atol),
            kv("method", self.method),
            kv("max_steps", self.max_steps),
            kv("stick_tol", self.stick_tol),
            kv(
                "perturbation",
                format!(
                    "[{}, {}, {}]",
                    self.perturbation[0], self.perturbation[1], self.perturbation[2]
                ),
            ),
            kv("output_interval", opt(self.output_interval)),
            kv("segment_settle", opt(self.segment_settle)),
        ];
        for (k, (t, name, value)) in self.schedule.iter().enumerate() {
            v.push(kv(
                format!("schedule[{k}]"),
                format!("t = {t}, {name} = {value}"),
            ));
        }
        v
    }
}

/// Every stretch between schedule changes (and 0, t_end) must be longer than
/// `segment_settle`, or its summary window would be empty.
fn segment_settle_fits(
    cx: &KindCx<'_>,
    x: f64,
    span: Range<usize>,
    schedule: &[(f64, Param, f64)],
    t_end: f64,
) -> Result<(), ConfigError> {
    let mut cuts: Vec<f64> = vec![0.0];
    cuts.extend(
        schedule
            .iter()
            .map(|c| c.0)
            .filter(|&t| t > 0.0 && t < t_end),
    );
    cuts.push(t_end);
    cuts.dedup();
    let (k, len) =
        cuts.windows(2)
            .map(|w| w[1] - w[0])
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |m, (k, l)| if l < m.1 { (k, l) } else { m },
            );
    if x >= len {
        return Err(cx.err(
            span,
            "simulate.segment_settle",
            format!(
                "{x} is not allowed: must be < the shortest stretch between schedule changes \
                 (segment {k}: [{}, {}], length {len}), or that segment's summary window is empty",
                cuts[k],
                cuts[k + 1]
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A long, finely sampled time series is held in memory by its job until written (1.42 GB
    /// peak for 2e7 samples in one job): `plan` says how much.
    #[test]
    fn plan_notes_say_what_a_long_time_series_holds_in_memory() {
        let long = Settings {
            t_end: 2000.0,
            output_interval: Some(1e-4),
            ..Settings::default()
        };
        let notes = long.plan_notes(3);
        assert!(notes[0].contains("20000001 samples per job"), "{notes:?}");
        assert!(notes[1].contains("1420 MB per job"), "{notes:?}");
        let short = Settings {
            t_end: 100.0,
            output_interval: Some(0.1),
            ..Settings::default()
        };
        assert_eq!(short.plan_notes(1).len(), 1);
    }
}
