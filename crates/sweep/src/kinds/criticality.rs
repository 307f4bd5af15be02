//! `criticality`: the first Lyapunov coefficient `l1` at every Hopf point of the sliding
//! equilibrium in a vb range (issue 7): sub- or supercritical, answered directly instead of
//! from bifurcation diagrams (the paper, Figs. 4–5). The Hopf points come from
//! `model::charts::critical_velocities` (as in the `critical_velocity` kind), `l1` from the
//! characteristic-matrix normal form `model::criticality::classify_hopf_point`
//! (normalisation: `docs/schema.md`, `docs/perf/l1-normalisation.md`).

use super::{chart_failure, critical_velocity, f};
use crate::table::{Cell, Column, DataType, JobOutput};
use model::Params;
use model::charts::{CriticalVelocityOptions, critical_velocities};
use model::criticality::{Branch, CriticalityError, CriticalityOptions, classify_hopf_point};

/// `[criticality]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The Hopf-point search in vb (same keys and defaults as `[critical_velocity]`).
    pub search: critical_velocity::Settings,
    /// `|l1| ≤ degenerate_rel_tol · l1_scale` is `degenerate`.
    pub degenerate_rel_tol: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            search: critical_velocity::Settings::default(),
            degenerate_rel_tol: CriticalityOptions::default().degenerate_rel_tol,
        }
    }
}

/// vb_crit, omega, l1, l1_scale, criticality, branch.
pub fn columns() -> Vec<Column> {
    vec![
        Column::new("vb_crit", DataType::F64),
        Column::new("omega", DataType::F64),
        Column::new("l1", DataType::F64),
        Column::new("l1_scale", DataType::F64),
        Column::new("criticality", DataType::Str),
        Column::new("branch", DataType::Str),
    ]
}

/// Failure class and message of a criticality error.
fn failure(e: &CriticalityError) -> (&'static str, String) {
    let class = match e {
        CriticalityError::Chart(c) => return chart_failure(c),
        CriticalityError::Param(_) => "invalid_param",
        CriticalityError::InvalidOption { .. } => "invalid_option",
        CriticalityError::NoConvergence(_) => "no_convergence",
        CriticalityError::NormalForm(_) => "normal_form",
        CriticalityError::NoHopfPoint(_) => "no_hopf_point",
        #[allow(unreachable_patterns)]
        _ => "error",
    };
    (class, e.to_string())
}

fn branch_cell(b: Branch) -> Cell {
    Cell::Str(Some(b.as_str().to_string()))
}

/// One row per Hopf point in `[vb_min, vb_max]`, in increasing `vb_crit`; one row with null
/// kind columns when there is none. A Hopf point whose normal form fails gives a failure row
/// that keeps its `vb_crit`, `omega` and `branch`; a failed search gives one failure row.
#[allow(clippy::needless_update)] // forward-compatible with fields the model adds
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let cv = CriticalVelocityOptions {
        vb_min: s.search.vb_min,
        vb_max: s.search.vb_max,
        points: s.search.points,
        tol: s.search.tol,
        spectral: s.search.spectral.options(),
        ..Default::default()
    };
    let opts = CriticalityOptions {
        degenerate_rel_tol: s.degenerate_rel_tol,
        ..Default::default()
    };
    let list = match critical_velocities(p, &cv) {
        Ok(list) => list,
        Err(e) => {
            let (class, msg) = chart_failure(&e);
            return JobOutput::failed(job_id, p, class, msg, columns().len());
        }
    };
    if list.is_empty() {
        return JobOutput::single(job_id, p, vec![Cell::Null; columns().len()]);
    }
    let mut out = JobOutput::empty(job_id);
    for c in list {
        let branch = Branch::from_crossing(c.crossing);
        let at = Params {
            vb: c.vb_crit,
            ..*p
        };
        match classify_hopf_point(&at, c.omega, branch, &opts) {
            Ok(h) => out.push_ok(
                p,
                vec![
                    f(h.vb_crit),
                    f(h.omega),
                    f(h.l1),
                    f(h.l1_scale),
                    Cell::Str(Some(h.criticality.as_str().to_string())),
                    branch_cell(h.branch),
                ],
            ),
            Err(e) => {
                let (class, msg) = failure(&e);
                out.push(
                    p,
                    class,
                    format!(
                        "Hopf point vb_crit = {}, omega = {}: {msg}",
                        c.vb_crit, c.omega
                    ),
                    vec![
                        f(c.vb_crit),
                        f(c.omega),
                        Cell::Null,
                        Cell::Null,
                        Cell::Str(None),
                        branch_cell(branch),
                    ],
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> Settings {
        Settings {
            search: critical_velocity::Settings {
                vb_min: 0.02,
                vb_max: 0.5,
                points: 40,
                tol: 1e-10,
                ..critical_velocity::Settings::default()
            },
            ..Settings::default()
        }
    }

    fn cell_str(c: &Cell) -> Option<&str> {
        match c {
            Cell::Str(Some(s)) => Some(s),
            _ => None,
        }
    }

    fn cell_f(c: &Cell) -> Option<f64> {
        match c {
            Cell::F64(v) => *v,
            _ => None,
        }
    }

    /// The upper row's `l1` sign at t1 = 0.75 around the paper's transition gain.
    fn upper_l1(kc1: f64) -> (f64, String) {
        let p = Params {
            kc1,
            t1: 0.75,
            ..Params::paper()
        };
        let out = run(&settings(), 0, &p);
        assert!(out.is_ok(), "{:?}", out.rows);
        let up = out
            .rows
            .iter()
            .filter(|r| cell_str(&r.cells[5]) == Some("upper"))
            .max_by(|a, b| {
                cell_f(&a.cells[0])
                    .unwrap()
                    .total_cmp(&cell_f(&b.cells[0]).unwrap())
            })
            .expect("an upper Hopf point");
        (
            cell_f(&up.cells[2]).unwrap(),
            cell_str(&up.cells[4]).unwrap().to_string(),
        )
    }

    #[test]
    fn upper_point_turns_supercritical_between_the_papers_gains_7_and_8() {
        let (l7, c7) = upper_l1(7.0);
        let (l8, c8) = upper_l1(8.0);
        assert!(l7 > 0.0 && c7 == "subcritical", "{l7} {c7}");
        assert!(l8 < 0.0 && c8 == "supercritical", "{l8} {c8}");
    }

    #[test]
    fn rows_are_sorted_and_in_range_and_the_width_matches() {
        let p = Params {
            kc1: 4.0,
            t1: 0.75,
            ..Params::paper()
        };
        let s = settings();
        let out = run(&s, 3, &p);
        let vbs: Vec<f64> = out
            .rows
            .iter()
            .map(|r| {
                assert_eq!(r.cells.len(), columns().len());
                cell_f(&r.cells[0]).unwrap()
            })
            .collect();
        assert!(!vbs.is_empty());
        assert!(vbs.windows(2).all(|w| w[0] < w[1]), "{vbs:?}");
        assert!(
            vbs.iter()
                .all(|v| (s.search.vb_min..=s.search.vb_max).contains(v))
        );
    }

    #[test]
    fn an_invalid_search_range_is_a_failure_row() {
        let mut s = settings();
        s.search.vb_min = -1.0;
        let out = run(&s, 0, &Params::paper());
        assert_eq!(out.rows.len(), 1);
        assert_eq!(out.rows[0].status, "invalid_option");
        assert!(!out.rows[0].message.is_empty());
    }
}
