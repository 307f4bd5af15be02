//! [`simulate`]: integrate eq. (7) through the schedule and summarise on line.

use super::options::*;
use super::summary::*;
use crate::linearization::Linearization;
use crate::{LuGre, Params};
use dde::Status;
use integrator::{InitialFunction, Integrator, Options, StepView};
use std::sync::Arc;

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
    /// Jacobian evaluations (Rodas4 steps).
    pub jac_evals: u64,
    /// Per-segment summaries (when [`SimulationOptions::segment_settle`] is set).
    pub segments: Vec<SegmentSummary>,
}

/// Summary of one stretch of constant parameters of the schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentSummary {
    /// Start of the segment (a switch time, or 0).
    pub t_start: f64,
    /// End of the segment.
    pub t_end: f64,
    /// The parameters in force.
    pub params: Params,
    /// Summary over `[t_start + segment_settle, t_end]`.
    pub summary: Summary,
}

/// Interpolate a snapshot at `s`: quartic Lagrange through the group of five samples
/// `4g..4g+4` that contains `s` (the layout written by [`simulate`], which reproduces the
/// dense output), linear when fewer than five samples; constant outside the sampled range.
pub(super) fn snapshot_eval(snap: &HistorySnapshot, s: f64, out: &mut [f64]) {
    let t = &snap.times;
    let n = t.len();
    if s <= t[0] {
        out.copy_from_slice(&snap.states[0]);
        return;
    }
    if s >= t[n - 1] {
        out.copy_from_slice(&snap.states[n - 1]);
        return;
    }
    let i = t.partition_point(|&a| a <= s).saturating_sub(1);
    if n < 5 {
        let w = (s - t[i]) / (t[i + 1] - t[i]);
        for (j, o) in out.iter_mut().enumerate() {
            *o = (1.0 - w) * snap.states[i][j] + w * snap.states[i + 1][j];
        }
        return;
    }
    let base = ((i / 4) * 4).min(n - 5);
    out.fill(0.0);
    for a in base..base + 5 {
        let mut l = 1.0;
        for b in base..base + 5 {
            if a != b {
                l *= (s - t[b]) / (t[a] - t[b]);
            }
        }
        for (j, o) in out.iter_mut().enumerate() {
            *o += l * snap.states[a][j];
        }
    }
}

pub(super) fn failed(status: Status) -> Simulation {
    Simulation {
        status,
        summary: empty_summary(),
        method: String::new(),
        steps: 0,
        rejected: 0,
        rhs_evals: 0,
        timeseries: Vec::new(),
        final_history: HistorySnapshot::default(),
        jac_evals: 0,
        segments: Vec::new(),
    }
}

/// Simulate eq. (7) at `p` with the piecewise-constant `schedule` (changes sorted by time;
/// changes at the same time apply together, changes at `t = 0` before the start, changes at or
/// after `t_end` never). Invalid inputs give `Status::NoConvergence { what: "invalid input:
/// …" }` (see [`validate_inputs`] to check them first); the run itself never panics.
///
/// The initial history starts at τ = 0; the equilibrium of
/// [`InitialHistory::Equilibrium`] is that of `p` (before any change at `t = 0`).
pub fn simulate(p: &Params, schedule: &[ScheduleChange], opts: &SimulationOptions) -> Simulation {
    let segments = match validate_inputs(p, schedule, opts) {
        Ok(s) => s,
        Err(e) => {
            return failed(Status::NoConvergence {
                what: format!("invalid input: {e}"),
            });
        }
    };
    let equilibrium = |q: &Params| {
        Linearization::new(q)
            .map(|l| l.equilibrium())
            .expect("validated parameters")
    };
    let initial = match &opts.initial {
        InitialHistory::Equilibrium { perturbation } => {
            let e = equilibrium(p).state();
            InitialFunction::Constant((0..3).map(|i| e[i] + perturbation[i]).collect())
        }
        InitialHistory::Previous(snap) => {
            let snap = snap.clone();
            InitialFunction::Function(Arc::new(move |s, out: &mut [f64]| {
                snapshot_eval(&snap, s, out)
            }))
        }
    };
    let span = segments
        .iter()
        .map(|(_, q)| q.t1)
        .fold(opts.history_span, f64::max);
    let iopts = Options {
        rtol: opts.rtol,
        atol: opts.atol,
        method: opts.method,
        max_steps: opts.max_steps,
        history_span: span,
        ..Options::default()
    };
    let system = |q: &Params| LuGre::new(*q).expect("validated parameters");
    let mut it = Integrator::new(system(&segments[0].1), 0.0, initial, iopts);

    let last = segments[segments.len() - 1].1;
    let mut global = Accumulator::new(
        opts.settle,
        opts.t_end,
        last.vb,
        opts.stick_tol,
        equilibrium(&last).x,
    );
    // one allocation for the samples (20 000 per 1000 time units at the bench's 0.05)
    let mut timeseries = Vec::with_capacity(opts.output_interval.map_or(0, |dt| {
        ((opts.t_end / dt).clamp(0.0, 1e7) as usize).saturating_add(2)
    }));
    let mut next_sample = 0u64;
    let mut seg_summaries = Vec::new();
    for (k, (start, q)) in segments.iter().enumerate() {
        let end = segments.get(k + 1).map_or(opts.t_end, |s| s.0);
        if k > 0 {
            it.set_system(system(q));
        }
        global.set_vb(q.vb);
        let mut seg_acc = opts.segment_settle.map(|ss| {
            Accumulator::new(
                (start + ss).min(end),
                end,
                q.vb,
                opts.stick_tol,
                equilibrium(q).x,
            )
        });
        let mut observer = |step: &StepView| {
            global.observe(step);
            if let Some(acc) = seg_acc.as_mut() {
                acc.observe(step);
            }
            if let Some(dt) = opts.output_interval {
                loop {
                    let s = next_sample as f64 * dt;
                    // a sample a few ulps past the step's end belongs to it: k·dt rounding
                    // past t_end (3 · 0.1 > 0.3), or a stage the solver ended without another
                    // step because its last one stopped a few ulps short (a breakpoint just
                    // below); it is written at its time (at most t_end), evaluated at the end
                    let slack = 16.0 * f64::EPSILON * step.t.abs().max(1.0);
                    if s > step.t + slack || s > opts.t_end + slack {
                        break;
                    }
                    if s >= step.t_prev || next_sample == 0 {
                        let s = s.max(step.t_prev).min(opts.t_end);
                        let at = s.min(step.t);
                        timeseries.push([
                            s,
                            step.value(at, 0),
                            step.value(at, 1),
                            step.value(at, 2),
                        ]);
                    }
                    next_sample += 1;
                }
            }
        };
        let st = it.advance_to(end, &mut observer);
        if let Some(acc) = seg_acc {
            seg_summaries.push(SegmentSummary {
                t_start: *start,
                t_end: end,
                params: *q,
                summary: acc.finish(),
            });
        }
        if !st.is_ok() {
            break;
        }
    }
    let stats = it.stats();
    let (times, states) = it.history_samples(span);
    let t_last = it.time();
    Simulation {
        status: it.status().clone(),
        summary: global.finish(),
        method: stats.methods_used().to_string(),
        steps: stats.steps,
        rejected: stats.rejected,
        rhs_evals: stats.rhs_evals,
        timeseries,
        final_history: HistorySnapshot {
            times: times.iter().map(|t| t - t_last).collect(),
            states: states.iter().map(|s| [s[0], s[1], s[2]]).collect(),
        },
        jac_evals: stats.jac_evals,
        segments: seg_summaries,
    }
}
