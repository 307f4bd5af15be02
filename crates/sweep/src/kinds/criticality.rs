//! `criticality`: the first Lyapunov coefficient `l1` at the Hopf points of the sliding
//! equilibrium in a vb range: sub- or supercritical, answered directly instead of from
//! bifurcation diagrams (the paper, Figs. 4–5). The Hopf points come from
//! `model::charts::critical_velocities` (as in the `critical_velocity` kind), `l1` from the
//! characteristic-matrix normal form `model::criticality::classify_hopf_point`
//! (normalisation: `docs/schema.md`, `docs/perf/l1-normalisation.md`).

use super::critical_velocity::{self, VbSearch};
use super::{Kind, RowsPerJob, eigen, kv};
use crate::config::{Check, ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::Output;
use model::{Param, Params};
use model::charts::critical_velocities;
use model::criticality::{Branch, CriticalityOptions, classify_hopf_point};
use serde::Deserialize;
use toml::Spanned;

/// `[criticality]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The Hopf-point search in vb (same keys and defaults as `[critical_velocity]`).
    pub search: critical_velocity::Settings,
    /// `|l1| ≤ degenerate_rel_tol · l1_scale` is `degenerate`.
    pub degenerate_rel_tol: f64,
}

/// The raw `[criticality]` section: the `[critical_velocity]` keys and `degenerate_rel_tol`.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawCriticality {
    vb_min: Option<Spanned<f64>>,
    vb_max: Option<Spanned<f64>>,
    points: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    spectral: Option<Spanned<eigen::RawSpectral>>,
    degenerate_rel_tol: Option<Spanned<f64>>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            search: critical_velocity::Settings::default(),
            degenerate_rel_tol: CriticalityOptions::default().degenerate_rel_tol,
        }
    }
}

crate::record! {
    /// vb_crit, omega, l1, l1_scale, amplitude_coeff, dre_lambda_dvb, criticality, hopf.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct CriticalityRow {
        /// Belt velocity of the Hopf point.
        pub vb_crit: Option<f64>,
        /// Its frequency.
        pub omega: Option<f64>,
        /// First Lyapunov coefficient.
        pub l1: Option<f64>,
        /// Its scale (for the degenerate test).
        pub l1_scale: Option<f64>,
        /// First-order cycle amplitude in x over sqrt(|vb − vb_crit|) (normalisation free).
        pub amplitude_coeff: Option<f64>,
        /// Re dλ/dvb of the critical root at vb_crit.
        pub dre_lambda_dvb: Option<f64>,
        /// "subcritical", "supercritical" or "degenerate".
        pub criticality: Option<String>,
        /// "upper" (the paper's (v_bo)_h) or "lower" ((v_bo)_l).
        pub hopf: Option<String>,
    }
}

impl Kind for Settings {
    const NAME: &'static str = "criticality";
    const SECTIONS: &'static [&'static str] = &["criticality"];
    type Section = RawCriticality;
    type Row = CriticalityRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        cx.forbid_axis(
            Param::Vb,
            "the Hopf points are searched over [criticality] vb_min … vb_max",
        )?;
        let d = Self::default();
        let Some(raw) = cx.raw.criticality.as_ref() else {
            return Ok(d);
        };
        let r = raw.get_ref();
        let keys = VbSearch {
            vb_min: &r.vb_min,
            vb_max: &r.vb_max,
            points: &r.points,
            tol: &r.tol,
            spectral: r.spectral.as_ref(),
        };
        Ok(Self {
            search: critical_velocity::Settings::from_search(cx, &keys, raw.span(), "criticality")?,
            degenerate_rel_tol: cx.float(
                &r.degenerate_rel_tol,
                "criticality.degenerate_rel_tol",
                d.degenerate_rel_tol,
                Check::Positive,
            )?,
        })
    }

    /// One row per Hopf point in `[vb_min, vb_max]`, in increasing `vb_crit`; one row with
    /// null kind columns when there is none. A Hopf point whose normal form fails gives a
    /// failure row that keeps its `vb_crit`, `omega` and `hopf`; a failed search gives one
    /// failure row.
    #[allow(clippy::needless_update)] // forward-compatible with fields the model adds
    fn run(&self, p: &Params) -> Output<CriticalityRow> {
        let opts = CriticalityOptions {
            degenerate_rel_tol: self.degenerate_rel_tol,
            ..Default::default()
        };
        let list = match critical_velocities(p, &self.search.options()) {
            Ok(list) => list,
            Err(e) => return Output::failed(p, e.class(), e.to_string()),
        };
        if list.is_empty() {
            return Output::single(p, CriticalityRow::default());
        }
        let mut out = Output::new();
        for c in list {
            let side = Branch::from_crossing(c.crossing);
            let at = Params {
                vb: c.vb_crit,
                ..*p
            };
            match classify_hopf_point(&at, c.omega, side, &opts) {
                Ok(h) => out.push_ok(
                    p,
                    CriticalityRow {
                        vb_crit: Some(h.vb_crit),
                        omega: Some(h.omega),
                        l1: Some(h.l1),
                        l1_scale: Some(h.l1_scale),
                        amplitude_coeff: Some(h.amplitude_coeff()),
                        dre_lambda_dvb: Some(h.root_speed.re),
                        criticality: Some(h.criticality.as_str().to_string()),
                        hopf: Some(h.branch.as_str().to_string()),
                    },
                ),
                Err(e) => out.push(
                    p,
                    e.class(),
                    format!(
                        "Hopf point vb_crit = {}, omega = {}: {e}",
                        c.vb_crit, c.omega
                    ),
                    CriticalityRow {
                        vb_crit: Some(c.vb_crit),
                        omega: Some(c.omega),
                        hopf: Some(side.as_str().to_string()),
                        ..Default::default()
                    },
                ),
            }
        }
        out
    }

    fn cost_per_job(&self) -> String {
        format!(
            "{} + 1 normal form per Hopf point",
            self.search.describe_cost()
        )
    }

    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::AtLeastOne("Hopf point")
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::criticality::figure);

    fn describe(&self) -> Vec<(String, String)> {
        let mut v = self.search.describe_as("");
        v.push(kv("degenerate_rel_tol", self.degenerate_rel_tol));
        v
    }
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

    /// The upper row's `l1` sign at t1 = 0.75 around the paper's transition gain.
    fn upper_l1(kc1: f64) -> (f64, String) {
        let p = Params {
            kc1,
            t1: 0.75,
            ..Params::paper()
        };
        let out = settings().run(&p);
        assert!(out.is_ok(), "{:?}", out.rows);
        let up = out
            .rows
            .iter()
            .filter(|r| r.cells.hopf.as_deref() == Some("upper"))
            .max_by(|a, b| {
                a.cells
                    .vb_crit
                    .unwrap()
                    .total_cmp(&b.cells.vb_crit.unwrap())
            })
            .expect("an upper Hopf point");
        (up.cells.l1.unwrap(), up.cells.criticality.clone().unwrap())
    }

    #[test]
    fn upper_point_turns_supercritical_between_the_papers_gains_7_and_8() {
        let (l7, c7) = upper_l1(7.0);
        let (l8, c8) = upper_l1(8.0);
        assert!(l7 > 0.0 && c7 == "subcritical", "{l7} {c7}");
        assert!(l8 < 0.0 && c8 == "supercritical", "{l8} {c8}");
    }

    #[test]
    fn rows_are_sorted_and_in_range() {
        let p = Params {
            kc1: 4.0,
            t1: 0.75,
            ..Params::paper()
        };
        let s = settings();
        let out = s.run(&p);
        let vbs: Vec<f64> = out.rows.iter().map(|r| r.cells.vb_crit.unwrap()).collect();
        assert!(!vbs.is_empty());
        assert!(vbs.windows(2).all(|w| w[0] < w[1]), "{vbs:?}");
        assert!(
            vbs.iter()
                .all(|v| (s.search.vb_min..=s.search.vb_max).contains(v))
        );
    }

    #[test]
    fn root_speed_and_amplitude_columns_match_independent_routes() {
        // dre_lambda_dvb against a central difference of the spectral abscissa (point_stability,
        // not the closed-form ∂Δ/∂vb of the model); amplitude_coeff against the model's
        // predicted amplitude over sqrt(δ) on the side of the cycle
        use model::charts::{SpectralOptions, point_stability};
        use model::criticality::classify_hopf_point;
        let p = Params {
            kc1: 9.0,
            t1: 0.75,
            ..Params::paper()
        };
        let out = settings().run(&p);
        assert!(out.is_ok() && out.rows.len() == 2, "{:?}", out.rows);
        for r in &out.rows {
            let c = &r.cells;
            let (vb, w) = (c.vb_crit.unwrap(), c.omega.unwrap());
            let abscissa = |vb: f64| {
                point_stability(&Params { vb, ..p }, &SpectralOptions::default()).unwrap().roots[0]
                    .re
            };
            let h = 1e-5 * vb;
            let fd = (abscissa(vb + h) - abscissa(vb - h)) / (2.0 * h);
            let speed = c.dre_lambda_dvb.unwrap();
            assert!((fd - speed).abs() <= 1e-4 * speed.abs(), "{speed} vs fd {fd}");
            let hopf = c.hopf.as_deref().unwrap();
            assert_eq!(speed < 0.0, hopf == "upper", "{c:?}");
            let side = if hopf == "upper" { Branch::Upper } else { Branch::Lower };
            let m = classify_hopf_point(&Params { vb, ..p }, w, side, &CriticalityOptions::default())
                .unwrap();
            let dv = 1e-4 * vb;
            let a = [vb - dv, vb + dv]
                .iter()
                .find_map(|&v| m.predicted_amplitude(v))
                .unwrap();
            let coeff = c.amplitude_coeff.unwrap();
            assert!((a / dv.sqrt() - coeff).abs() <= 1e-12 * coeff, "{a} {coeff}");
        }
    }

    #[test]
    fn a_job_without_a_hopf_point_is_one_ok_row_with_null_columns() {
        // kc1 = 0, t1 = 0.75: (v_bo)_h = 0.2106, so the equilibrium is stable on [0.3, 0.9]
        let mut s = settings();
        (s.search.vb_min, s.search.vb_max) = (0.3, 0.9);
        let out = s.run(&Params::paper());
        assert_eq!(out.rows.len(), 1);
        assert_eq!(out.rows[0].head.status, "ok");
        assert_eq!(out.rows[0].cells, CriticalityRow::default());
        // and the range that holds it finds it
        (s.search.vb_min, s.search.vb_max) = (0.1, 0.9);
        let out = s.run(&Params::paper());
        assert_eq!(out.rows.len(), 1);
        let c = &out.rows[0].cells;
        assert_eq!(c.hopf.as_deref(), Some("upper"));
        assert!((c.vb_crit.unwrap() - 0.2106).abs() < 1e-4, "{c:?}");
    }

    #[test]
    fn an_invalid_search_range_is_a_failure_row() {
        let mut s = settings();
        s.search.vb_min = -1.0;
        let out = s.run(&Params::paper());
        assert_eq!(out.rows.len(), 1);
        assert_eq!(out.rows[0].head.status, "invalid_option");
        assert!(!out.rows[0].head.message.is_empty());
    }
}
