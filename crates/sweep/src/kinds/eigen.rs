//! `eigen`: the rightmost characteristic roots of the sliding equilibrium (spectral method of
//! Breda–Maset–Vermiglio 2005 with Newton refinement, in `model::charts::point_stability`).

use super::{chart_failure, f};
use crate::table::{Cell, Column, DataType, JobOutput};
use model::Params;
use model::charts::{ChartWorkspace, SpectralOptions, point_stability_with};
use std::cell::RefCell;

thread_local! {
    /// Scratch of the spectral method, one per worker thread: the hot loop does not allocate it
    /// per job.
    static WORKSPACE: RefCell<ChartWorkspace> = RefCell::new(ChartWorkspace::new());
}

/// Spectral accuracy settings (`[eigen]`, `[critical_velocity.spectral]`, `[hopf_curve.spectral]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Fixed number of Chebyshev nodes; `None` chooses it from `tol`.
    pub nodes: Option<usize>,
    /// Requested absolute accuracy of the rightmost roots.
    pub tol: f64,
    /// Largest N tried adaptively.
    pub max_nodes: usize,
}

impl Default for Settings {
    fn default() -> Self {
        let d = SpectralOptions::default();
        Self {
            nodes: d.nodes,
            tol: d.tol,
            max_nodes: d.max_nodes,
        }
    }
}

impl Settings {
    /// The model's options.
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    pub fn options(&self) -> SpectralOptions {
        SpectralOptions {
            nodes: self.nodes,
            tol: self.tol,
            max_nodes: self.max_nodes,
            // fields the model may add keep their defaults
            ..Default::default()
        }
    }

    /// "N = 20" or "N ≤ 200 adaptive to tol 1e-10".
    pub fn describe_nodes(&self) -> String {
        match self.nodes {
            Some(n) => format!("N = {n}"),
            None => format!("N ≤ {} adaptive to tol {:e}", self.max_nodes, self.tol),
        }
    }
}

/// re1, im1, re2, im2, n_unstable, stable, nodes, residual.
pub fn columns() -> Vec<Column> {
    use DataType::*;
    vec![
        Column::new("re1", F64),
        Column::new("im1", F64),
        Column::new("re2", F64),
        Column::new("im2", F64),
        Column::new("n_unstable", U32),
        Column::new("stable", Bool),
        Column::new("nodes", U32),
        Column::new("residual", F64),
    ]
}

/// One row.
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let result = WORKSPACE.with(|ws| point_stability_with(p, &s.options(), &mut ws.borrow_mut()));
    match result {
        Ok(r) => {
            let root = |k: usize| r.roots.get(k).copied();
            let re = |k: usize| Cell::F64(root(k).map(|z| z.re));
            let im = |k: usize| Cell::F64(root(k).map(|z| z.im));
            let cells = vec![
                re(0),
                im(0),
                re(1),
                im(1),
                Cell::U32(Some(r.n_unstable as u32)),
                Cell::Bool(Some(r.n_unstable == 0)),
                Cell::U32(Some(r.nodes as u32)),
                f(r.residual),
            ];
            JobOutput::single(job_id, p, cells)
        }
        Err(e) => {
            let (class, msg) = chart_failure(&e);
            JobOutput::failed(job_id, p, class, msg, columns().len())
        }
    }
}
