//! `points`: enumerate the grid without computing anything (check a design, join tables).

use crate::table::JobOutput;
use model::Params;

/// One `ok` row with the parameters.
pub fn run(job_id: u64, p: &Params) -> JobOutput {
    JobOutput::single(job_id, p, Vec::new())
}
