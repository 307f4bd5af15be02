//! `hopf_curve`: the closed-form Hopf curves (corrected eq. 15) in the (t1, kc1) plane at
//! fixed (vb, n0, …), with a spectral check of which samples lie on the true stability
//! boundary (the paper's Fig. 2), via `model::charts::hopf_curves`.

use super::{chart_failure, eigen, f};
use crate::table::{Cell, Column, DataType, JobOutput};
use model::Params;
use model::charts::{HopfCurveOptions, hopf_curves};

/// `[hopf_curve]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Largest delay t1 on the curves.
    pub t1_max: f64,
    /// Largest gain kept.
    pub kc1_max: f64,
    /// Frequency samples per curve.
    pub samples: usize,
    /// Spectral settings of the on-boundary check.
    pub spectral: eigen::Settings,
}

impl Default for Settings {
    fn default() -> Self {
        let d = HopfCurveOptions::default();
        Self {
            t1_max: d.t1_max,
            kc1_max: d.kc1_max,
            samples: d.samples,
            spectral: eigen::Settings::default(),
        }
    }
}

/// branch, piece, omega, on_boundary (kc1 and t1 are the parameter columns: the curve's point).
pub fn columns() -> Vec<Column> {
    vec![
        Column::new("branch", DataType::U32),
        Column::new("piece", DataType::U32),
        Column::new("omega", DataType::F64),
        Column::new("on_boundary", DataType::Bool),
    ]
}

/// One row per curve sample; a point without curves gives one row with null `branch`.
#[allow(clippy::needless_update)] // forward-compatible with fields the model adds
pub fn run(s: &Settings, job_id: u64, p: &Params) -> JobOutput {
    let opts = HopfCurveOptions {
        t1_max: s.t1_max,
        kc1_max: s.kc1_max,
        samples: s.samples,
        spectral: s.spectral.options(),
        // fields the model may add keep their defaults
        ..Default::default()
    };
    match hopf_curves(p, &opts) {
        Ok(points) if points.is_empty() => JobOutput::single(
            job_id,
            p,
            vec![
                Cell::U32(None),
                Cell::U32(None),
                Cell::F64(None),
                Cell::Bool(None),
            ],
        ),
        Ok(points) => {
            let mut out = JobOutput::empty(job_id);
            for c in &points {
                let mut q = *p;
                q.kc1 = c.kc1;
                q.t1 = c.t1;
                out.push_ok(
                    &q,
                    vec![
                        Cell::U32(Some(c.branch)),
                        Cell::U32(Some(c.piece)),
                        f(c.omega),
                        Cell::Bool(Some(c.on_boundary)),
                    ],
                );
            }
            out
        }
        Err(e) => {
            let (class, msg) = chart_failure(&e);
            JobOutput::failed(job_id, p, class, msg, columns().len())
        }
    }
}
