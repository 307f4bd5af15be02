//! `continuation`: hysteresis by natural-parameter continuation of simulations (the stable
//! branches of the paper's Figs. 4–5). The continued parameter is swept up through its values,
//! then down through the same values in reverse; every run starts from the final history of
//! the previous run (the first from the perturbed equilibrium). When the delay `t1` is the
//! continued parameter, every run keeps its history back to the longest delay of the chain.

use super::simulate;
use crate::grid::Values;
use crate::table::{Cell, Column, DataType, JobOutput};
use model::Params;

/// `[continuation]` settings with the `[simulate]` settings of each run.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The continued parameter.
    pub param: &'static str,
    /// Its values, strictly increasing ("up" order).
    pub values: Values,
    /// Settings of each simulation.
    pub sim: simulate::Settings,
}

/// The simulate columns, then direction and step.
pub fn columns() -> Vec<Column> {
    let mut c = simulate::columns();
    c.push(Column::new("direction", DataType::Str));
    c.push(Column::new("step", DataType::U32));
    c
}

/// 2 × len rows: up (step 0 … n−1), then down (step 0 … n−1 over the values reversed).
/// After a failed run, the rest of the chain is not run: those rows have status `skipped`.
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let n = s.values.len();
    let order = (0..n)
        .map(|i| ("up", i, s.values.get(i)))
        .chain((0..n).map(|i| ("down", i, s.values.get(n - 1 - i))));
    let mut out = JobOutput::empty(job_id);
    let mut previous = None;
    let mut failed_at: Option<String> = None;
    let width = simulate::columns().len();
    // continuing in the delay: every run keeps history back to the longest delay of the chain,
    // so the next run's initial function is the solution, not a constant extension
    let history_span = if s.param == "t1" {
        (0..n).map(|i| s.values.get(i)).fold(0.0, f64::max)
    } else {
        0.0
    };
    for (direction, step, value) in order {
        let mut q = *p;
        q.set(s.param, value);
        let tail = [
            Cell::Str(Some(direction.to_string())),
            Cell::U32(Some(step as u32)),
        ];
        if let Some(at) = &failed_at {
            let mut cells = vec![Cell::Null; width];
            cells.extend(tail);
            out.push(&q, "skipped", format!("not run: {at}"), cells);
            continue;
        }
        let r = s.sim.run_from(&q, previous.take(), false, history_span);
        if r.status != "ok" {
            failed_at = Some(format!(
                "the run at {} = {value} ({direction}, step {step}) failed",
                s.param
            ));
        }
        previous = Some(r.history);
        let mut cells = r.cells;
        cells.extend(tail);
        out.push(&q, r.status, r.message, cells);
    }
    out
}
