//! `critical_velocity`: the belt velocities at which the sliding equilibrium changes stability
//! (Hopf points in vb, the paper's Fig. 3), via `model::charts::critical_velocities`.

use super::{Kind, RowsPerJob, eigen, kv};
use crate::config::{ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::Output;
use model::{Param, Params};
use model::charts::{ChartError, CriticalVelocityOptions, critical_velocities};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// `[critical_velocity]` settings (also the Hopf-point search of `criticality`).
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

/// The raw `[critical_velocity]` section.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawCritical {
    vb_min: Option<Spanned<f64>>,
    vb_max: Option<Spanned<f64>>,
    points: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    spectral: Option<Spanned<eigen::RawSpectral>>,
}

/// The vb-search keys shared by `[critical_velocity]` and `[criticality]`.
pub struct VbSearch<'a> {
    /// `vb_min`.
    pub vb_min: &'a Option<Spanned<f64>>,
    /// `vb_max`.
    pub vb_max: &'a Option<Spanned<f64>>,
    /// `points`.
    pub points: &'a Option<Spanned<i64>>,
    /// `tol`.
    pub tol: &'a Option<Spanned<f64>>,
    /// `[<section>.spectral]`.
    pub spectral: Option<&'a Spanned<eigen::RawSpectral>>,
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

impl Settings {
    /// Validate the vb-search keys of `section` (spanning `span`).
    pub fn from_search(
        cx: &KindCx<'_>,
        r: &VbSearch,
        span: Range<usize>,
        section: &str,
    ) -> Result<Self, ConfigError> {
        let d = Self::default();
        let value = |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());
        let s = Self {
            vb_min: value(r.vb_min, d.vb_min),
            vb_max: value(r.vb_max, d.vb_max),
            // bounded here (not by the model) so that a job's bracket grid stays small
            points: cx.int(
                r.points,
                &format!("{section}.points"),
                d.points as u64,
                2,
                1_000_000,
            )? as usize,
            tol: value(r.tol, d.tol),
            spectral: d.spectral,
        };
        // the ranges are the model's: its error is reported at the key
        if let Err(ChartError::InvalidOption {
            name,
            value,
            allowed,
        }) = s.options().validate()
        {
            let key = match name {
                "vb_min" => r.vb_min,
                "vb_max" => r.vb_max.as_ref().map_or(r.vb_min, |_| r.vb_max),
                "tol" => r.tol,
                _ => &None,
            };
            let message = if name == "vb_max" && value.is_finite() && value <= s.vb_min {
                format!("vb_max = {value} must be > vb_min = {}", s.vb_min)
            } else {
                format!("{value} is not allowed: must be {allowed}")
            };
            return Err(cx.err(
                key.as_ref().map_or(span, |s| s.span()),
                &format!("{section}.{name}"),
                message,
            ));
        }
        Ok(Self {
            spectral: eigen::Settings::from_raw(
                cx,
                r.spectral,
                &format!("{section}.spectral"),
                eigen::Settings::default(),
            )?,
            ..s
        })
    }

    /// The model's options.
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    pub fn options(&self) -> CriticalVelocityOptions {
        CriticalVelocityOptions {
            vb_min: self.vb_min,
            vb_max: self.vb_max,
            points: self.points,
            tol: self.tol,
            spectral: self.spectral.options(),
            // fields the model may add keep their defaults
            ..Default::default()
        }
    }

    /// "~44 spectral solves (24 bracketing points + refinement, N = 16)".
    pub fn describe_cost(&self) -> String {
        format!(
            "~{} spectral solves ({} bracketing points + refinement, {})",
            self.points + 20,
            self.points,
            self.spectral.describe_nodes()
        )
    }

    /// (key, value) pairs under `prefix`.
    pub fn describe_as(&self, prefix: &str) -> Vec<(String, String)> {
        let mut v = vec![
            kv(format!("{prefix}vb_min"), self.vb_min),
            kv(format!("{prefix}vb_max"), self.vb_max),
            kv(format!("{prefix}points"), self.points),
            kv(format!("{prefix}tol"), self.tol),
        ];
        v.extend(self.spectral.describe_as(&format!("{prefix}spectral.")));
        v
    }
}

crate::record! {
    /// vb_crit, omega, crossing.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct CriticalRow {
        /// Belt velocity of the crossing.
        pub vb_crit: Option<f64>,
        /// Frequency of the crossing root pair.
        pub omega: Option<f64>,
        /// Direction of the crossing in increasing vb.
        pub crossing: Option<String>,
    }
}

impl Kind for Settings {
    const NAME: &'static str = "critical_velocity";
    const SECTIONS: &'static [&'static str] = &["critical_velocity"];
    type Section = RawCritical;
    type Row = CriticalRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        cx.forbid_axis(
            Param::Vb,
            "it is searched over [critical_velocity] vb_min … vb_max",
        )?;
        let Some(raw) = cx.raw.critical_velocity.as_ref() else {
            return Ok(Self::default());
        };
        let r = raw.get_ref();
        let keys = VbSearch {
            vb_min: &r.vb_min,
            vb_max: &r.vb_max,
            points: &r.points,
            tol: &r.tol,
            spectral: r.spectral.as_ref(),
        };
        Self::from_search(cx, &keys, raw.span(), "critical_velocity")
    }

    /// One row per crossing; one row with null `vb_crit` when there is none.
    fn run(&self, p: &Params) -> Output<CriticalRow> {
        match critical_velocities(p, &self.options()) {
            Ok(list) if list.is_empty() => Output::single(p, CriticalRow::default()),
            Ok(list) => {
                let mut out = Output::new();
                for c in &list {
                    out.push_ok(
                        p,
                        CriticalRow {
                            vb_crit: Some(c.vb_crit),
                            omega: Some(c.omega),
                            crossing: Some(c.crossing.as_str().to_string()),
                        },
                    );
                }
                out
            }
            Err(e) => Output::failed(p, e.class(), e.to_string()),
        }
    }

    fn cost_per_job(&self) -> String {
        self.describe_cost()
    }

    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::AtLeastOne("crossing")
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::critical_velocity::figure);

    fn describe(&self) -> Vec<(String, String)> {
        self.describe_as("")
    }
}
