//! `hopf_curve`: the closed-form Hopf curves (corrected eq. 15) in the (t1, kc1) plane at
//! fixed (vb, n0, …), with a spectral check of which samples lie on the true stability
//! boundary (the paper's Fig. 2), via `model::charts::hopf_curves`.

use super::{Kind, RowsPerJob, eigen, kv};
use crate::config::{Check, ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::Output;
use model::{Param, Params};
use model::charts::{HopfCurveOptions, hopf_curves};
use serde::Deserialize;
use toml::Spanned;

/// Largest `[hopf_curve] t1_max`.
const MAX_T1_MAX: f64 = 1e3;
/// Largest `[hopf_curve] kc1_max`.
const MAX_KC1_MAX: f64 = 1e6;
/// Largest `[hopf_curve] samples` (the scan holds 50 × samples frequencies).
const MAX_HOPF_SAMPLES: i64 = 100_000;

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

/// The raw `[hopf_curve]` section.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawHopf {
    t1_max: Option<Spanned<f64>>,
    kc1_max: Option<Spanned<f64>>,
    samples: Option<Spanned<i64>>,
    spectral: Option<Spanned<eigen::RawSpectral>>,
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

/// From this `t1_max` on, a job counts as heavy (about 20 ms at the paper's parameters).
const T1_MAX_HEAVY: f64 = 10.0;

/// From this `t1_max` on, `stickslip plan` says what a job will cost.
const T1_MAX_COSTLY: f64 = 20.0;

/// The cost of a job with a long `t1_max`, which grows about like `t1_max⁴` (more branches,
/// and a larger N for the on-boundary check of each sample): measured 1.7 s at 30 and 13 s
/// at 50 on one core at the paper's parameters (docs/config.md).
fn t1_max_cost_note(t1_max: f64) -> Option<String> {
    (t1_max >= T1_MAX_COSTLY).then(|| {
        let seconds = 1.7 * (t1_max / 30.0).powi(4);
        format!(
            "t1_max = {t1_max}: the cost grows about like t1_max^4, roughly {} per job on one core",
            fmt_seconds(seconds)
        )
    })
}

/// `s` rounded for a plan line: about two significant figures, in s, min or h.
fn fmt_seconds(s: f64) -> String {
    if s < 10.0 {
        format!("{s:.1} s")
    } else if s < 60.0 {
        format!("{s:.0} s")
    } else if s < 3600.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

crate::record! {
    /// branch, piece, omega, on_boundary (kc1 and t1 are the parameter columns: the curve's
    /// point).
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct HopfRow {
        /// Delay branch of the curve.
        pub branch: Option<u32>,
        /// Piece of the branch (between poles).
        pub piece: Option<u32>,
        /// Frequency at the point.
        pub omega: Option<f64>,
        /// Whether the spectral check puts the point on the stability boundary.
        pub on_boundary: Option<bool>,
    }
}

impl Kind for Settings {
    const NAME: &'static str = "hopf_curve";
    const SECTIONS: &'static [&'static str] = &["hopf_curve"];
    type Section = RawHopf;
    type Row = HopfRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        cx.forbid_axis(Param::Kc1, "the curves are traced in the (t1, kc1) plane")?;
        cx.forbid_axis(Param::T1, "the curves are traced in the (t1, kc1) plane")?;
        let d = Self::default();
        let Some(raw) = cx.raw.hopf_curve.as_ref() else {
            return Ok(d);
        };
        let r = raw.get_ref();
        Ok(Self {
            // bounded so that the scan (50 × samples frequencies, one branch per 2π/(ω_hi t1_max))
            // stays finite and in memory
            t1_max: cx.float(
                &r.t1_max,
                "hopf_curve.t1_max",
                d.t1_max,
                Check::PositiveUpTo(MAX_T1_MAX),
            )?,
            kc1_max: cx.float(
                &r.kc1_max,
                "hopf_curve.kc1_max",
                d.kc1_max,
                Check::PositiveUpTo(MAX_KC1_MAX),
            )?,
            samples: cx.int(
                &r.samples,
                "hopf_curve.samples",
                d.samples as u64,
                2,
                MAX_HOPF_SAMPLES,
            )? as usize,
            spectral: eigen::Settings::from_raw(
                cx,
                r.spectral.as_ref(),
                "hopf_curve.spectral",
                eigen::Settings::default(),
            )?,
        })
    }

    /// One row per curve sample; a point without curves gives one row with null `branch`.
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    fn run(&self, p: &Params) -> Output<HopfRow> {
        let opts = HopfCurveOptions {
            t1_max: self.t1_max,
            kc1_max: self.kc1_max,
            samples: self.samples,
            spectral: self.spectral.options(),
            // fields the model may add keep their defaults
            ..Default::default()
        };
        match hopf_curves(p, &opts) {
            Ok(points) if points.is_empty() => Output::single(p, HopfRow::default()),
            Ok(points) => {
                let mut out = Output::new();
                for c in &points {
                    let q = Params {
                        kc1: c.kc1,
                        t1: c.t1,
                        ..*p
                    };
                    out.push_ok(
                        &q,
                        HopfRow {
                            branch: Some(c.branch),
                            piece: Some(c.piece),
                            omega: Some(c.omega),
                            on_boundary: Some(c.on_boundary),
                        },
                    );
                }
                out
            }
            Err(e) => Output::failed(p, e.class(), e.to_string()),
        }
    }

    fn cost_per_job(&self) -> String {
        format!(
            "{} closed-form curve samples per branch + 1 spectral check each ({})",
            self.samples,
            self.spectral.describe_nodes()
        )
    }

    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::AtLeastOne("curve sample")
    }

    fn plan_notes(&self, _jobs: u64) -> Vec<String> {
        t1_max_cost_note(self.t1_max).into_iter().collect()
    }

    /// From `t1_max` = 10 on a job takes tens of milliseconds to minutes: the writer then
    /// runs none itself, so a stop is answered within the grace period (a writer inside a
    /// minutes-long job could not answer it).
    fn heavy(&self) -> bool {
        self.t1_max >= T1_MAX_HEAVY
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::hopf_curve::figure);

    fn describe(&self) -> Vec<(String, String)> {
        let mut v = vec![
            kv("t1_max", self.t1_max),
            kv("kc1_max", self.kc1_max),
            kv("samples", self.samples),
        ];
        v.extend(self.spectral.describe_as("spectral."));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_t1_max_makes_a_heavy_job() {
        let with = |t1_max| Settings {
            t1_max,
            ..Settings::default()
        };
        assert!(!with(3.0).heavy());
        assert!(!with(9.9).heavy());
        assert!(with(10.0).heavy());
        assert!(with(60.0).heavy());
    }

    #[test]
    fn long_t1_max_gets_a_cost_note_that_grows_like_its_fourth_power() {
        assert_eq!(t1_max_cost_note(3.0), None);
        assert_eq!(t1_max_cost_note(19.9), None);
        let at = |t: f64| t1_max_cost_note(t).expect("a note from t1_max = 20 on");
        assert!(at(30.0).ends_with("roughly 1.7 s per job on one core"), "{}", at(30.0));
        assert!(at(50.0).ends_with("roughly 13 s per job on one core"), "{}", at(50.0));
        // 1.7 s · (100/30)^4 = 210 s, 1.7 s · (1000/30)^4 = 583 h
        assert!(at(100.0).contains("roughly 3.5 min"), "{}", at(100.0));
        assert!(at(1000.0).contains("roughly 583.0 h"), "{}", at(1000.0));
    }
}
