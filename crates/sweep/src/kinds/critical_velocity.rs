//! `critical_velocity`: the belt velocities at which the sliding equilibrium changes stability
//! (Hopf points in vb, the paper's Fig. 3), via `model::charts::critical_velocities`.

use super::{chart_failure, eigen, f};
use crate::table::{Cell, Column, DataType, JobOutput};
use model::Params;
use model::charts::{CriticalVelocityOptions, critical_velocities};

/// `[critical_velocity]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Lower end of the vb search range.
    pub vb_min: f64,
    /// Upper end.
    pub vb_max: f64,
    /// Bracketing grid points.
    pub points: usize,
    /// Tolerance of the refined vb.
    pub tol: f64,
    /// Spectral settings.
    pub spectral: eigen::Settings,
}

impl Default for Settings {
    fn default() -> Self {
        let d = CriticalVelocityOptions::default();
        Self {
            vb_min: d.vb_min,
            vb_max: d.vb_max,
            points: d.points,
            tol: d.tol,
            spectral: eigen::Settings::default(),
        }
    }
}

/// vb_crit, omega, crossing.
pub fn columns() -> Vec<Column> {
    vec![
        Column::new("vb_crit", DataType::F64),
        Column::new("omega", DataType::F64),
        Column::new("crossing", DataType::Str),
    ]
}

/// One row per crossing; one row with null `vb_crit` when there is none.
#[allow(clippy::needless_update)] // forward-compatible with fields the model adds
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let opts = CriticalVelocityOptions {
        vb_min: s.vb_min,
        vb_max: s.vb_max,
        points: s.points,
        tol: s.tol,
        spectral: s.spectral.options(),
        // fields the model may add keep their defaults
        ..Default::default()
    };
    match critical_velocities(p, &opts) {
        Ok(list) if list.is_empty() => JobOutput::single(
            job_id,
            p,
            vec![Cell::F64(None), Cell::F64(None), Cell::Str(None)],
        ),
        Ok(list) => {
            let rows = list
                .iter()
                .map(|c| {
                    vec![
                        f(c.vb_crit),
                        f(c.omega),
                        Cell::Str(Some(c.crossing.as_str().to_string())),
                    ]
                })
                .collect();
            JobOutput::many(job_id, p, rows)
        }
        Err(e) => {
            let (class, msg) = chart_failure(&e);
            JobOutput::failed(job_id, p, class, msg, columns().len())
        }
    }
}
