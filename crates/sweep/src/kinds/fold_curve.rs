//! `fold_curve`: the boundary of the bistable region in two parameters — the fold-of-cycles
//! curves through the folds of the one-parameter branches of periodic orbits, continued both
//! ways until a generalized Hopf (Bautin) point, a cusp, the box or a failure
//! (`model::fold_curve`, minimally augmented collocation system) — with the Hopf curve of the
//! sliding equilibrium and the sign of its `l1` along the box, so that one dataset draws the
//! safe-operation chart (`plot/fold_curve.rs`).
//!
//! One job per grid point (e.g. a list of delays); the curves start at the value of
//! `curve_param` in the job's parameters. Main rows: the curve points. Side tables:
//! `generalized_hopf/` (the Bautin points at curve ends, with `l1` ≈ 0 and `l2`) and
//! `hopf_points/` (the Hopf points of the equilibrium in `param` at `hopf_samples` values of
//! `curve_param`, with `l1`).

use super::periodic_orbit::{RawPeriodicOrbit, from_raw as branch_from_raw};
use super::{Kind, RowsPerJob, kv};
use crate::config::{Check, ConfigError, KindCx};
use crate::plot::FigureFn;
use crate::table::{Head, Output, SideTable, TableSpec};
use model::criticality::{CriticalityOptions, classify_hopf_point};
use model::fold_curve::{FoldCurveOptions, LuGreFoldCurve, fold_curves};
use model::periodic_orbit::{PeriodicOrbitOptions, Start, hopf_points};
use model::{Param, Params};
use serde::Deserialize;
use toml::Spanned;


/// The default `curve_step_max` is at least `curve_range`'s width over this many steps.
const CURVE_STEPS_ACROSS: f64 = 400.0;
/// Most Hopf-curve samples per job.
const MAX_HOPF_SAMPLES: i64 = 10_000;

/// `[fold_curve]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The branch parameter `param` (p1).
    pub param: Param,
    /// The second parameter `curve_param` (p2).
    pub curve_param: Param,
    /// The model's options.
    pub options: FoldCurveOptions,
    /// Values of `curve_param` at which the Hopf points are tabulated (`hopf_points/`).
    pub hopf_samples: usize,
}

/// The raw `[fold_curve]` section: the `[periodic_orbit]` keys of the one-parameter branches
/// (their `max_points` is `branch_points` here) and the curves' own.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawFoldCurve {
    param: Option<Spanned<String>>,
    range: Option<Spanned<Vec<f64>>>,
    start: Option<Spanned<String>>,
    smoothing: Option<Spanned<f64>>,
    intervals: Option<Spanned<i64>>,
    degree: Option<Spanned<i64>>,
    branch_points: Option<Spanned<i64>>,
    tol: Option<Spanned<f64>>,
    max_newton: Option<Spanned<i64>>,
    step: Option<Spanned<f64>>,
    step_min: Option<Spanned<f64>>,
    step_max: Option<Spanned<f64>>,
    max_angle: Option<Spanned<f64>>,
    predictor_target: Option<Spanned<f64>>,
    adapt: Option<Spanned<bool>>,
    max_interval_ratio: Option<Spanned<f64>>,
    mesh_tol: Option<Spanned<f64>>,
    max_intervals: Option<Spanned<i64>>,
    start_amplitude: Option<Spanned<f64>>,
    search_points: Option<Spanned<i64>>,
    curve_param: Option<Spanned<String>>,
    curve_range: Option<Spanned<Vec<f64>>>,
    max_points: Option<Spanned<i64>>,
    curve_step_max: Option<Spanned<f64>>,
    end_amplitude: Option<Spanned<f64>>,
    multipliers: Option<Spanned<bool>>,
    hopf_samples: Option<Spanned<i64>>,
}

impl RawFoldCurve {
    /// The branch keys as a `[periodic_orbit]` section.
    fn branch(&self) -> RawPeriodicOrbit {
        RawPeriodicOrbit {
            param: self.param.clone(),
            range: self.range.clone(),
            start: self.start.clone(),
            smoothing: self.smoothing.clone(),
            intervals: self.intervals.clone(),
            degree: self.degree.clone(),
            max_points: self.branch_points.clone(),
            tol: self.tol.clone(),
            max_newton: self.max_newton.clone(),
            step: self.step.clone(),
            step_min: self.step_min.clone(),
            step_max: self.step_max.clone(),
            max_angle: self.max_angle.clone(),
            predictor_target: self.predictor_target.clone(),
            adapt: self.adapt.clone(),
            max_interval_ratio: self.max_interval_ratio.clone(),
            mesh_tol: self.mesh_tol.clone(),
            max_intervals: self.max_intervals.clone(),
            start_amplitude: self.start_amplitude.clone(),
            search_points: self.search_points.clone(),
            profile_samples: None,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            param: Param::Vb,
            curve_param: Param::Kc1,
            options: FoldCurveOptions::default(),
            hopf_samples: 100,
        }
    }
}

crate::record! {
    /// One point of a fold-of-cycles curve.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct FoldRow {
        /// Which curve of the job (0, 1, … in the order of their start folds).
        pub curve: Option<u32>,
        /// The one-parameter branch the start fold lies on.
        pub branch: Option<u32>,
        /// `param` at the start fold.
        pub start_param: Option<f64>,
        /// "down" (decreasing `curve_param` from the start fold) or "up".
        pub leg: Option<String>,
        /// Position along the curve (the down leg from its far end, then the up leg).
        pub point: Option<u32>,
        /// Period of the cycle at the fold.
        pub period: Option<f64>,
        /// Its (x_max − x_min)/2.
        pub amplitude: Option<f64>,
        /// Its largest velocity.
        pub u_max: Option<f64>,
        /// Its smallest velocity.
        pub u_min: Option<f64>,
        /// The cycle reaches vr ≤ 0 (stick–slip).
        pub stick: Option<bool>,
        /// Modulus of the dominant nontrivial Floquet multiplier of the cycle at the fold: 1
        /// (the fold's own multiplier) unless another one is larger, which makes the cycle
        /// unstable in a second direction too (null unless `multipliers` is set).
        pub mu_abs: Option<f64>,
        /// Why the leg ended: generalized_hopf, cusp, left_box, max_points, step_too_small, or
        /// a failure class.
        pub end: Option<String>,
    }
}

crate::record! {
    /// A generalized Hopf point at the end of a curve leg.
    #[derive(Clone, Debug, PartialEq)]
    pub struct GeneralizedHopfRow {
        /// The parameters at the generalized Hopf point (the Hopf point where l1 = 0, refined
        /// along the Hopf curve from the curve's end), status (ok, or why the Hopf point or
        /// the normal form failed), message.
        pub head: Head,
        /// The curve.
        pub curve: Option<u32>,
        /// Its leg.
        pub leg: Option<String>,
        /// The Hopf frequency there.
        pub omega: Option<f64>,
        /// `param` at the fold curve's end, extrapolated to amplitude 0.
        pub extrapolated_param: Option<f64>,
        /// `curve_param` there.
        pub extrapolated_curve_param: Option<f64>,
        /// The Hopf point of the equilibrium in `param` at the extrapolated `curve_param`.
        pub hopf_param: Option<f64>,
        /// Its frequency.
        pub hopf_omega: Option<f64>,
        /// upper ((v_bo)_h) or lower ((v_bo)_l).
        pub hopf: Option<String>,
        /// l1 at the generalized Hopf point (≈ 0).
        pub l1: Option<f64>,
        /// The size of the terms of l1.
        pub l1_scale: Option<f64>,
        /// The second Lyapunov coefficient.
        pub l2: Option<f64>,
    }
}

crate::record! {
    /// A Hopf point of the sliding equilibrium (the chart's Hopf curve).
    #[derive(Clone, Debug, PartialEq)]
    pub struct HopfPointRow {
        /// The parameters at the Hopf point (`param` at its value, `curve_param` at the
        /// sample), status, message (ok, or why l1 failed).
        pub head: Head,
        /// upper ((v_bo)_h) or lower ((v_bo)_l).
        pub hopf: Option<String>,
        /// Its frequency.
        pub omega: Option<f64>,
        /// First Lyapunov coefficient (as in `criticality`).
        pub l1: Option<f64>,
        /// subcritical, supercritical, degenerate.
        pub criticality: Option<String>,
    }
}

/// `generalized_hopf/`: the Bautin points at curve ends.
pub const GENERALIZED_HOPF: SideTable<GeneralizedHopfRow> = SideTable::new("generalized_hopf");

/// `hopf_points/`: the Hopf curve of the equilibrium over the box.
pub const HOPF_POINTS: SideTable<HopfPointRow> = SideTable::new("hopf_points");

impl Kind for Settings {
    const NAME: &'static str = "fold_curve";
    const SECTIONS: &'static [&'static str] = &["fold_curve"];
    type Section = RawFoldCurve;
    type Row = FoldRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        let empty = RawFoldCurve::default();
        let (r, span) = match cx.raw.fold_curve.as_ref() {
            Some(s) => (s.get_ref(), s.span()),
            None => (&empty, cx.kind_span()),
        };
        let key = |k: &str| format!("fold_curve.{k}");
        let mut branch =
            branch_from_raw(cx, &r.branch(), span.clone(), "fold_curve", "branch_points")?;
        // the branches only supply their folds (found from the tangent): no multipliers
        branch.options.numerics.multipliers = false;
        let curve_param: Param = match &r.curve_param {
            None => Param::Kc1,
            Some(s) => s.get_ref().parse().map_err(|e: model::UnknownParam| {
                cx.err(s.span(), &key("curve_param"), e.to_string())
            })?,
        };
        if curve_param == branch.param {
            let at = r.curve_param.as_ref().map_or(span.clone(), |s| s.span());
            return Err(cx.err(
                at,
                &key("curve_param"),
                format!("`{curve_param}` is also `param`: the two continued parameters must differ"),
            ));
        }
        cx.forbid_axis(
            curve_param,
            "the curves are continued in it ([fold_curve] curve_param; its value in [params] is where they start)",
        )?;
        let d = FoldCurveOptions::default();
        let curve_range = match &r.curve_range {
            Some(s) => match s.get_ref().as_slice() {
                &[lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
                &[lo, hi] => {
                    return Err(cx.err(
                        s.span(),
                        &key("curve_range"),
                        format!("[{lo}, {hi}] is not allowed: must be two finite numbers with low < high"),
                    ));
                }
                other => {
                    return Err(cx.err(
                        s.span(),
                        &key("curve_range"),
                        format!("{} values given: must be two numbers [low, high]", other.len()),
                    ));
                }
            },
            None if curve_param == Param::Kc1 => d.curve_range,
            None => {
                return Err(cx.err(
                    span,
                    &key("curve_range"),
                    format!("missing: the range [low, high] of `{curve_param}` (only kc1 has a default range)"),
                ));
            }
        };
        for (x, which) in [(curve_range.0, "low"), (curve_range.1, "high")] {
            if let Err(allowed) = crate::config::param_check(curve_param, x) {
                let at = r.curve_range.as_ref().map_or(span.clone(), |s| s.span());
                return Err(cx.err(
                    at,
                    &key("curve_range"),
                    format!("the {which} end {x} is not allowed: `{curve_param}` must be {allowed}"),
                ));
            }
        }
        if curve_param == Param::T1 && curve_range.0 <= 0.0 {
            let at = r.curve_range.as_ref().map_or(span.clone(), |s| s.span());
            return Err(cx.err(
                at,
                &key("curve_range"),
                format!(
                    "the low end {} is not allowed: a curve continued in t1 needs t1 > 0",
                    curve_range.0
                ),
            ));
        }
        let dn = &d.numerics;
        let bn = &branch.options.numerics;
        // the default step lets a leg cross a wide box within CURVE_STEPS_ACROSS steps: the
        // arclength counts the curve parameter in its own units, so a curve in σ0 over
        // [30, 1e4] at 0.05 a step ended at max_points after 80–120
        let across = (curve_range.1 - curve_range.0) / CURVE_STEPS_ACROSS;
        let curve_step_max = cx.float(
            &r.curve_step_max,
            &key("curve_step_max"),
            dn.step_max.max(bn.step).max(across),
            Check::Positive,
        )?;
        if curve_step_max < bn.step {
            let at = r.curve_step_max.as_ref().map_or(span.clone(), |s| s.span());
            return Err(cx.err(
                at,
                &key("curve_step_max"),
                format!(
                    "{curve_step_max} is not allowed: must be ≥ `step` ({}), the first step of the curves too",
                    bn.step
                ),
            ));
        }
        let numerics = periodic::Options {
            step_max: curve_step_max,
            max_points: cx.int(&r.max_points, &key("max_points"), dn.max_points as u64, 1, 1_000_000)?
                as usize,
            multipliers: r.multipliers.as_ref().is_some_and(|s| *s.get_ref()),
            ..branch.options.numerics.clone()
        };
        let options = FoldCurveOptions {
            branch: branch.options,
            curve_param: curve_param.name().to_string(),
            curve_range,
            end_amplitude: cx.float(
                &r.end_amplitude,
                &key("end_amplitude"),
                d.end_amplitude,
                Check::NonNegative,
            )?,
            numerics,
            normal_form: d.normal_form,
            threads: 1,
        };
        Ok(Settings {
            param: branch.param,
            curve_param,
            options,
            hopf_samples: cx.int(&r.hopf_samples, &key("hopf_samples"), 100, 2, MAX_HOPF_SAMPLES)?
                as usize,
        })
    }

    /// The curve points (one failure row when the branches cannot be computed), the
    /// generalized Hopf points at their ends and the Hopf curve of the equilibrium.
    fn run(&self, p: &Params) -> Output<FoldRow> {
        let mut out = Output::new();
        // the Hopf curve on a thread of its own while the branches and the curves are computed
        let (curves, hopf) = if self.options.threads > 1 {
            std::thread::scope(|s| {
                let h = s.spawn(|| self.hopf_curve(p));
                let c = fold_curves(p, &self.options);
                (c, h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            })
        } else {
            (fold_curves(p, &self.options), self.hopf_curve(p))
        };
        match curves {
            Ok(curves) if curves.is_empty() => out.push(
                p,
                "no_fold",
                format!(
                    "no fold of cycles on the branches in {} at {} = {}: no bistable window to follow there",
                    self.param,
                    self.curve_param,
                    p.param(self.curve_param)
                ),
                FoldRow::default(),
            ),
            Ok(curves) => {
                for c in &curves {
                    self.push_curve(&mut out, p, c);
                }
            }
            Err(e) => out.push(p, e.class(), e.to_string(), FoldRow::default()),
        }
        let table = out.side(&HOPF_POINTS);
        for row in &hopf {
            table.push(row);
        }
        out
    }

    fn set_job_threads(&mut self, threads: usize) {
        self.options.threads = threads;
    }

    fn side_tables(&self) -> Vec<TableSpec> {
        vec![GENERALIZED_HOPF.spec(), HOPF_POINTS.spec()]
    }

    fn all_side_tables() -> Vec<TableSpec> {
        vec![GENERALIZED_HOPF.spec(), HOPF_POINTS.spec()]
    }

    fn cost_per_job(&self) -> String {
        let n = &self.options.numerics;
        format!(
            "one-parameter branches in {} + a fold curve per fold (≤ {} points each way, L = {}, m = {}) + {} Hopf searches with l1",
            self.param, n.max_points, n.intervals, n.degree, self.hopf_samples
        )
    }

    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::AtLeastOne("fold-curve point")
    }

    fn heavy(&self) -> bool {
        true
    }

    fn plan_notes(&self, _jobs: u64) -> Vec<String> {
        let (a, b) = self.options.branch.range;
        let (c, d) = self.options.curve_range;
        vec![format!(
            "fold curves in ({}, {}) ∈ [{a}, {b}] × [{c}, {d}]; Hopf curve at {} values of {}",
            self.param, self.curve_param, self.hopf_samples, self.curve_param
        )]
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::fold_curve::figure);

    fn describe(&self) -> Vec<(String, String)> {
        let o = &self.options;
        let mut v = super::periodic_orbit::describe_options(&o.branch, self.param, "branch_points");
        v.extend([
            kv("curve_param", self.curve_param),
            kv("curve_range", format!("[{}, {}]", o.curve_range.0, o.curve_range.1)),
            kv("max_points", o.numerics.max_points),
            kv("curve_step_max", o.numerics.step_max),
            kv("end_amplitude", o.end_amplitude),
            kv("multipliers", o.numerics.multipliers),
            kv("hopf_samples", self.hopf_samples),
        ]);
        v
    }
}

impl Settings {
    fn at(&self, p: &Params, p1: f64, p2: f64) -> Params {
        let mut q = *p;
        q.set_param(self.param, p1);
        q.set_param(self.curve_param, p2);
        q
    }

    fn push_curve(&self, out: &mut Output<FoldRow>, p: &Params, c: &LuGreFoldCurve) {
        let curve = Some(c.id as u32);
        for (i, pt) in c.points.iter().enumerate() {
            let end = c.ends[pt.leg as usize].class();
            let mu = pt.mu.norm();
            out.push(
                &self.at(p, pt.p1, pt.p2),
                "ok",
                String::new(),
                FoldRow {
                    curve,
                    branch: Some(c.branch as u32),
                    start_param: Some(c.start_p1),
                    leg: Some(pt.leg.as_str().to_string()),
                    point: Some(i as u32),
                    period: Some(pt.period),
                    amplitude: Some(pt.amplitude),
                    u_max: Some(pt.u_max),
                    u_min: Some(pt.u_min),
                    stick: Some(pt.stick),
                    mu_abs: mu.is_finite().then_some(mu),
                    end: Some(end.to_string()),
                },
            );
        }
        // a leg that failed before its first point: one row saying why
        for (k, e) in c.ends.iter().enumerate() {
            if let model::fold_curve::CurveEnd::Failed { class, message } = e
                && !c.points.iter().any(|pt| pt.leg as usize == k)
            {
                out.push(
                    &self.at(p, c.start_p1, p.param(self.curve_param)),
                    class,
                    format!("curve {} ({}): {message}", c.id, ["down", "up"][k]),
                    FoldRow {
                        curve,
                        branch: Some(c.branch as u32),
                        start_param: Some(c.start_p1),
                        leg: Some(["down", "up"][k].to_string()),
                        end: Some(class.to_string()),
                        ..Default::default()
                    },
                );
            }
        }
        let gh = out.side(&GENERALIZED_HOPF);
        for g in &c.generalized_hopf {
            let finite = |x: f64| x.is_finite().then_some(x);
            let status: &'static str = if g.status == "ok" { "ok" } else { "normal_form" };
            gh.push(&GeneralizedHopfRow {
                head: Head::new(
                    &self.at(p, g.p1, g.p2),
                    status,
                    if status == "ok" { String::new() } else { g.status.clone() },
                ),
                curve,
                leg: Some(g.leg.as_str().to_string()),
                omega: finite(g.omega),
                extrapolated_param: finite(g.curve_p1),
                extrapolated_curve_param: finite(g.curve_p2),
                hopf_param: finite(g.hopf_p1),
                hopf_omega: finite(g.hopf_omega),
                hopf: g.side.map(|s| s.as_str().to_string()),
                l1: finite(g.l1),
                l1_scale: finite(g.l1_scale),
                l2: finite(g.l2),
            });
        }
    }

    /// The Hopf points in `param` at `hopf_samples` evenly spaced values of `curve_param`.
    fn hopf_curve(&self, p: &Params) -> Vec<HopfPointRow> {
        let mut rows = Vec::new();
        let (c0, c1) = self.options.curve_range;
        let n = self.hopf_samples;
        let search = PeriodicOrbitOptions {
            start: Start::All,
            ..self.options.branch.clone()
        };
        let nf = CriticalityOptions::default();
        for k in 0..n {
            let v = c0 + (c1 - c0) * k as f64 / (n - 1) as f64;
            let mut q = *p;
            q.set_param(self.curve_param, v);
            let Ok(list) = hopf_points(&q, &search) else {
                continue;
            };
            for h in list {
                let at = self.at(p, h.param, v);
                let side = Some(h.side.as_str().to_string());
                let row = match classify_hopf_point(&at, h.omega, h.side, &nf) {
                    Ok(c) => HopfPointRow {
                        head: Head::ok(&at),
                        hopf: side,
                        omega: Some(h.omega),
                        l1: Some(c.l1),
                        criticality: Some(c.criticality.as_str().to_string()),
                    },
                    Err(e) => HopfPointRow {
                        head: Head::new(&at, e.class(), e.to_string()),
                        hopf: side,
                        omega: Some(h.omega),
                        l1: None,
                        criticality: None,
                    },
                };
                rows.push(row);
            }
        }
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Plan;
    use std::path::Path;

    fn settings(section: &str) -> Settings {
        let plan = Plan::from_str(
            Path::new("fc.toml"),
            &format!("kind = \"fold_curve\"\n[params]\nt1 = 0.75\n[fold_curve]\n{section}"),
        )
        .unwrap();
        match plan.task {
            crate::kinds::Task::FoldCurve(s) => s,
            t => panic!("{t:?}"),
        }
    }

    #[test]
    fn defaults_and_keys_reach_the_model_options() {
        let s = settings("");
        let d = FoldCurveOptions::default();
        assert_eq!((s.param, s.curve_param), (Param::Vb, Param::Kc1));
        assert_eq!(s.options.curve_range, d.curve_range);
        assert_eq!(s.options.numerics.max_points, d.numerics.max_points);
        assert!(!s.options.numerics.multipliers);
        assert!(!s.options.branch.numerics.multipliers, "branches: folds only");
        assert_eq!(s.options.branch.numerics.max_points, 2000);
        assert_eq!(s.hopf_samples, 100);
        assert_eq!(s.options.numerics.step_max, 0.05, "curves");
        assert_eq!(
            s.options.branch.numerics.step_max,
            periodic::Options::default().step_max,
            "branches"
        );
        let s = settings("curve_step_max = 0.1\nstep_max = 0.3\n");
        assert_eq!(s.options.numerics.step_max, 0.1);
        assert_eq!(s.options.branch.numerics.step_max, 0.3);
        let s = settings(
            "range = [0.02, 0.5]\ncurve_param = \"t1\"\ncurve_range = [0.5, 1.0]\n\
             branch_points = 300\nmax_points = 50\nintervals = 40\nmultipliers = true\n\
             end_amplitude = 0.01\nhopf_samples = 7\n",
        );
        assert_eq!(s.curve_param, Param::T1);
        assert_eq!(s.options.curve_param, "t1");
        assert_eq!(s.options.curve_range, (0.5, 1.0));
        assert_eq!(s.options.branch.range, (0.02, 0.5));
        assert_eq!(s.options.branch.numerics.max_points, 300);
        assert_eq!(s.options.numerics.max_points, 50);
        assert_eq!(s.options.numerics.intervals, 40);
        assert_eq!(s.options.branch.numerics.intervals, 40);
        assert!(s.options.numerics.multipliers);
        assert_eq!(s.options.end_amplitude, 0.01);
        assert_eq!(s.hopf_samples, 7);
        assert_eq!(s.options.threads, 1, "set by the run loop, not the config");
    }

    /// The default largest curve step grows with a wide `curve_range` (σ0 over [30, 1e4]: its
    /// width over 400 steps), and stays 0.05 for the ranges of kc1, t1 or n0 up to 20 wide.
    #[test]
    fn the_default_curve_step_follows_a_wide_curve_range() {
        let s = settings("curve_param = \"sigma0\"\ncurve_range = [30.0, 10000.0]\n");
        assert_eq!(s.options.numerics.step_max, (10000.0 - 30.0) / 400.0);
        let s = settings("curve_param = \"sigma0\"\ncurve_range = [30.0, 10000.0]\ncurve_step_max = 0.2\n");
        assert_eq!(s.options.numerics.step_max, 0.2, "an explicit value stands");
        for section in ["", "curve_range = [0.05, 20.0]\n", "curve_param = \"n0\"\ncurve_range = [0.2, 3.0]\n"] {
            assert_eq!(settings(section).options.numerics.step_max, 0.05, "{section}");
        }
    }
}
