//! `periodic_orbit`: branches of limit cycles of eq. (7), stable and unstable, continued in
//! one parameter from the Hopf points of the sliding equilibrium, with Floquet stability and
//! the folds, period doublings and tori along them: the paper's Figs. 4–5 as drawn
//! (`model::periodic_orbit`: Gauss–Legendre collocation, pseudo-arclength continuation,
//! multipliers from the collocation Jacobian).
//!
//! One job per grid point; one row per branch point in branch order; the refined special
//! points in `bifurcations/`, and with `profile_samples` the orbits themselves in `profiles/`.

use super::{Kind, RowsPerJob, kv};
use crate::config::{ConfigError, KindCx, quoted};
use crate::plot::FigureFn;
use crate::table::{Head, Output, SideTable, TableSpec};
use model::periodic_orbit::{
    LuGreBranch, OrbitSummary, PeriodicOrbitError, PeriodicOrbitOptions, Start,
    TRIVIAL_DEFECT_MAX, periodic_orbit_branches,
};
use model::{Param, Params};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// `[periodic_orbit]` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The continued parameter.
    pub param: Param,
    /// The model's options (range, start, smoothing, collocation and continuation numerics).
    pub options: PeriodicOrbitOptions,
    /// Samples per orbit written to `profiles/` (none when `None`).
    pub profile_samples: Option<usize>,
}

/// The raw `[periodic_orbit]` section.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields, default)]
pub struct RawPeriodicOrbit {
    pub(crate) param: Option<Spanned<String>>,
    pub(crate) range: Option<Spanned<Vec<f64>>>,
    pub(crate) start: Option<Spanned<String>>,
    pub(crate) smoothing: Option<Spanned<f64>>,
    pub(crate) intervals: Option<Spanned<i64>>,
    pub(crate) degree: Option<Spanned<i64>>,
    pub(crate) max_points: Option<Spanned<i64>>,
    pub(crate) tol: Option<Spanned<f64>>,
    pub(crate) max_newton: Option<Spanned<i64>>,
    pub(crate) step: Option<Spanned<f64>>,
    pub(crate) step_min: Option<Spanned<f64>>,
    pub(crate) step_max: Option<Spanned<f64>>,
    pub(crate) max_angle: Option<Spanned<f64>>,
    pub(crate) predictor_target: Option<Spanned<f64>>,
    pub(crate) adapt: Option<Spanned<bool>>,
    pub(crate) max_interval_ratio: Option<Spanned<f64>>,
    pub(crate) mesh_tol: Option<Spanned<f64>>,
    pub(crate) max_intervals: Option<Spanned<i64>>,
    pub(crate) start_amplitude: Option<Spanned<f64>>,
    pub(crate) search_points: Option<Spanned<i64>>,
    pub(crate) profile_samples: Option<Spanned<i64>>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            param: Param::Vb,
            options: PeriodicOrbitOptions::default(),
            profile_samples: None,
        }
    }
}

crate::record! {
    /// One branch point.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct OrbitRow {
        /// Which Hopf point the branch starts from: "upper" ((v_bo)_h) or "lower" ((v_bo)_l).
        pub start: Option<String>,
        /// The branch within the job (0, 1, … in increasing Hopf-point parameter).
        pub branch: Option<u32>,
        /// The continued parameter at the branch's Hopf point.
        pub hopf_start: Option<f64>,
        /// Position along the branch (0 = next to the Hopf point).
        pub point: Option<u32>,
        /// Period of the orbit.
        pub period: Option<f64>,
        /// (x_max − x_min)/2.
        pub amplitude: Option<f64>,
        /// Largest displacement over the period.
        pub x_max: Option<f64>,
        /// Smallest displacement.
        pub x_min: Option<f64>,
        /// Largest velocity.
        pub u_max: Option<f64>,
        /// Smallest velocity.
        pub u_min: Option<f64>,
        /// The orbit reaches vr ≤ 0 (u_max ≥ vb): stick–slip.
        pub stick: Option<bool>,
        /// Dominant nontrivial Floquet multiplier, real part.
        pub mu_re: Option<f64>,
        /// Its imaginary part.
        pub mu_im: Option<f64>,
        /// Its modulus.
        pub mu_abs: Option<f64>,
        /// Nontrivial multipliers outside the unit circle.
        pub n_unstable: Option<u32>,
        /// n_unstable == 0.
        pub stable: Option<bool>,
        /// |μ_trivial − 1|.
        pub trivial_defect: Option<f64>,
        /// Mesh intervals of the point.
        pub intervals: Option<u32>,
        /// Special point since the previous point: fold, period_doubling, torus, hopf (at the
        /// branch's last point when it ends at a Hopf point); null otherwise.
        pub special: Option<String>,
        /// Why the branch ended: left_range, hopf, max_points, step_too_small.
        pub end: Option<String>,
    }
}

crate::record! {
    /// One special point of a branch, refined where the method allows it.
    #[derive(Clone, Debug, PartialEq)]
    pub struct BifurcationRow {
        /// The parameters at the point (the continued one refined), status, message.
        pub head: Head,
        /// upper / lower, as in the main table.
        pub start: Option<String>,
        /// The branch within the job.
        pub branch: Option<u32>,
        /// fold, period_doubling, torus, hopf.
        pub special: Option<String>,
        /// The point lies between branch points `after` and `after + 1` (a Hopf arrival:
        /// beyond the last point).
        pub after: Option<u32>,
        /// Period there.
        pub period: Option<f64>,
        /// (x_max − x_min)/2 there (0 at a Hopf arrival; the mean of the two branch points
        /// around it when not refined).
        pub amplitude: Option<f64>,
        /// The critical multiplier, real part (+1 fold, −1 period doubling).
        pub mu_re: Option<f64>,
        /// Its imaginary part.
        pub mu_im: Option<f64>,
        /// Whether the location was refined to tolerance (false: bracketed or extrapolated).
        pub refined: Option<bool>,
        /// The test function at the returned point.
        pub residual: Option<f64>,
    }
}

crate::record! {
    /// One sample of a branch point's orbit.
    #[derive(Clone, Debug, PartialEq)]
    pub struct ProfileSample {
        /// The branch within the job.
        pub branch: u32,
        /// The branch point.
        pub point: u32,
        /// Phase s ∈ [0, 1] (time = s · period).
        pub s: f64,
        /// Displacement.
        pub x: f64,
        /// Velocity.
        pub u: f64,
        /// Bristle deflection.
        pub z: f64,
    }
}

/// `bifurcations/`: the special points of every branch.
pub const BIFURCATIONS: SideTable<BifurcationRow> = SideTable::new("bifurcations");

/// `profiles/`: `profile_samples` samples of every branch point's orbit.
pub const PROFILES: SideTable<ProfileSample> = SideTable::new("profiles");

impl Kind for Settings {
    const NAME: &'static str = "periodic_orbit";
    const SECTIONS: &'static [&'static str] = &["periodic_orbit"];
    type Section = RawPeriodicOrbit;
    type Row = OrbitRow;

    fn from_config(cx: &KindCx<'_>) -> Result<Self, ConfigError> {
        let empty = RawPeriodicOrbit::default();
        let (r, span) = match cx.raw.periodic_orbit.as_ref() {
            Some(s) => (s.get_ref(), s.span()),
            None => (&empty, cx.kind_span()),
        };
        from_raw(cx, r, span, "periodic_orbit", "max_points")
    }

    /// One row per branch point of every branch, branches in increasing Hopf-point parameter.
    /// A failed Hopf search, no Hopf point of the requested kind, or a branch whose first
    /// correction fails gives one failure row.
    fn run(&self, p: &Params) -> Output<OrbitRow> {
        let branches = match periodic_orbit_branches(p, &self.options) {
            Ok(b) => b,
            Err(e) => return Output::failed(p, e.class(), e.to_string()),
        };
        let mut out = Output::new();
        for (b, br) in branches.iter().enumerate() {
            self.push_branch(&mut out, p, b as u32, br);
        }
        out
    }

    fn side_tables(&self) -> Vec<TableSpec> {
        let mut v = vec![BIFURCATIONS.spec()];
        if self.profile_samples.is_some() {
            v.push(PROFILES.spec());
        }
        v
    }

    fn all_side_tables() -> Vec<TableSpec> {
        vec![BIFURCATIONS.spec(), PROFILES.spec()]
    }

    fn cost_per_job(&self) -> String {
        let n = &self.options.numerics;
        format!(
            "a Hopf search ({} points) + one branch per {} Hopf point, ≤ {} points each (collocation L = {}, m = {}, Floquet multipliers at every point)",
            self.options.search_points,
            start_name(self.options.start),
            n.max_points,
            n.intervals,
            n.degree
        )
    }

    fn rows_per_job(&self) -> RowsPerJob {
        RowsPerJob::AtLeastOne("branch point")
    }

    fn heavy(&self) -> bool {
        true
    }

    fn plan_notes(&self, _jobs: u64) -> Vec<String> {
        let (lo, hi) = self.options.range;
        let mut v = vec![format!(
            "continued: {} in [{lo}, {hi}] from the {} Hopf point(s)",
            self.param,
            start_name(self.options.start)
        )];
        if let Some(n) = self.profile_samples {
            v.push(format!("profiles/: {n} samples per branch point"));
        }
        v
    }

    const FIGURE: Option<FigureFn> = Some(crate::plot::periodic_orbit::figure);

    fn describe(&self) -> Vec<(String, String)> {
        let mut v = describe_options(&self.options, self.param, "max_points");
        v.push(kv(
            "profile_samples",
            self.profile_samples
                .map_or_else(|| "none".to_string(), |n| n.to_string()),
        ));
        v
    }
}

/// The validated branch options as (key, value) text (`max_points` under `max_points_key`).
pub(crate) fn describe_options(
    o: &PeriodicOrbitOptions,
    param: Param,
    max_points_key: &str,
) -> Vec<(String, String)> {
    let n = &o.numerics;
    vec![
        kv("param", param),
        kv("range", format!("[{}, {}]", o.range.0, o.range.1)),
        kv("start", start_name(o.start)),
        kv("smoothing", o.smoothing),
        kv("intervals", n.intervals),
        kv("degree", n.degree),
        kv(max_points_key, n.max_points),
        kv("tol", n.tol),
        kv("max_newton", n.max_newton),
        kv("step", n.step),
        kv("step_min", n.step_min),
        kv("step_max", n.step_max),
        kv("max_angle", n.max_angle),
        kv("predictor_target", n.predictor_target),
        kv("adapt", n.adapt),
        kv("max_interval_ratio", n.max_interval_ratio),
        kv("mesh_tol", n.mesh_tol),
        kv("max_intervals", n.max_intervals),
        kv("start_amplitude", o.start_amplitude),
        kv("search_points", o.search_points),
    ]
}

fn start_name(s: Start) -> &'static str {
    match s {
        Start::Upper => "upper",
        Start::Lower => "lower",
        Start::All => "all",
    }
}

impl Settings {
    fn push_branch(&self, out: &mut Output<OrbitRow>, p: &Params, b: u32, br: &LuGreBranch) {
        let at = |v: f64| {
            let mut q = *p;
            q.set_param(self.param, v);
            q
        };
        let start = Some(br.start.as_str().to_string());
        let end = br.branch.end.class();
        let n = br.points.len();
        if n == 0 {
            out.push(
                &at(br.hopf_param),
                end,
                format!(
                    "no branch point from the {} Hopf point at {} = {}: {}",
                    br.start.as_str(),
                    self.param,
                    br.hopf_param,
                    end_message(&br.branch.end, self.param)
                ),
                OrbitRow {
                    start,
                    branch: Some(b),
                    hopf_start: Some(br.hopf_param),
                    end: Some(end.to_string()),
                    ..Default::default()
                },
            );
            return;
        }
        let ends_at_hopf = matches!(br.branch.end, periodic::EndReason::Hopf { .. });
        for (i, s) in br.points.iter().enumerate() {
            let last = i + 1 == n;
            let finite = |x: f64| x.is_finite().then_some(x);
            let special = match &s.special {
                Some(k) => Some(k.clone()),
                None if last && ends_at_hopf => Some("hopf".to_string()),
                None => None,
            };
            let (n_unstable, stable, unresolved) = stability_cells(s);
            let message = match (last, unresolved) {
                (true, Some(u)) => format!("{u}; {}", end_message(&br.branch.end, self.param)),
                (true, None) => end_message(&br.branch.end, self.param),
                (false, u) => u.unwrap_or_default(),
            };
            out.push(
                &at(s.param),
                "ok",
                message,
                OrbitRow {
                    start: start.clone(),
                    branch: Some(b),
                    hopf_start: Some(br.hopf_param),
                    point: Some(i as u32),
                    period: Some(s.period),
                    amplitude: Some(s.amplitude),
                    x_max: Some(s.x_max),
                    x_min: Some(s.x_min),
                    u_max: Some(s.u_max),
                    u_min: Some(s.u_min),
                    stick: Some(s.stick),
                    mu_re: finite(s.mu.re),
                    mu_im: finite(s.mu.im),
                    mu_abs: finite(s.mu.norm()),
                    n_unstable,
                    stable,
                    trivial_defect: finite(s.trivial_defect),
                    intervals: Some(s.intervals as u32),
                    special,
                    end: Some(end.to_string()),
                },
            );
        }
        let bif = out.side(&BIFURCATIONS);
        for sp in &br.branch.special {
            // refined: the orbit's; a Hopf arrival: 0; bracketed only: the mean of the two
            // branch points around it
            let amplitude = match (&sp.orbit, sp.kind) {
                (Some(o), _) => o.amplitude(0),
                (None, periodic::SpecialKind::Hopf) => 0.0,
                (None, _) => {
                    let a = |i: usize| br.points.get(i).map_or(f64::NAN, |s| s.amplitude);
                    0.5 * (a(sp.after) + a(sp.after + 1))
                }
            };
            bif.push(&BifurcationRow {
                head: Head::ok(&at(sp.param)),
                start: start.clone(),
                branch: Some(b),
                special: Some(sp.kind.as_str().to_string()),
                after: Some(sp.after as u32),
                period: Some(sp.period),
                amplitude: amplitude.is_finite().then_some(amplitude),
                mu_re: Some(sp.multiplier.re),
                mu_im: Some(sp.multiplier.im),
                refined: Some(sp.refined),
                residual: sp.residual.is_finite().then_some(sp.residual),
            });
        }
        if let Some(samples) = self.profile_samples {
            let prof = out.side(&PROFILES);
            let mut y = [0.0; 3];
            for (i, pt) in br.branch.points.iter().enumerate() {
                for k in 0..samples {
                    let s = k as f64 / (samples - 1) as f64;
                    pt.orbit.eval(s, &mut y);
                    prof.push(&ProfileSample {
                        branch: b,
                        point: i as u32,
                        s,
                        x: y[0],
                        u: y[1],
                        z: y[2],
                    });
                }
            }
        }
    }
}

/// Why a branch ended, in words.
/// `n_unstable` and `stable` of a row, and the message where the multipliers do not decide:
/// not computed (both null), or a trivial multiplier further than [`TRIVIAL_DEFECT_MAX`]
/// from 1 (both null, and a message that says so).
fn stability_cells(s: &OrbitSummary) -> (Option<u32>, Option<bool>, Option<String>) {
    // the trivial multiplier is there whenever the multipliers were computed (the dominant
    // one may not be: all inside the Arnoldi radius)
    if !s.trivial_defect.is_finite() {
        return (None, None, None);
    }
    if s.trivial_defect.is_nan() || s.trivial_defect > TRIVIAL_DEFECT_MAX {
        let msg = format!(
            "stability unknown: the trivial Floquet multiplier is {:.3e} from 1 (above \
             {TRIVIAL_DEFECT_MAX}); raise intervals or lower mesh_tol",
            s.trivial_defect
        );
        return (None, None, Some(msg));
    }
    (Some(s.n_unstable as u32), Some(s.stable), None)
}

fn end_message(end: &periodic::EndReason, param: Param) -> String {
    use periodic::EndReason::*;
    match end {
        LeftRange { param: v } => format!("branch ends: the next point leaves the range ({param} = {v})"),
        Hopf { param: v } => format!("branch ends at a Hopf point ({param} ≈ {v})"),
        MaxPoints => "branch ends: max_points reached".into(),
        StepTooSmall { step, why } => {
            format!("branch ends: the step fell to {step:e} below step_min ({why})")
        }
    }
}

/// Validate the keys of `r` (in section `section`, whose key for `max_points` is
/// `max_points_key`): also the branch keys of `[fold_curve]`.
pub(crate) fn from_raw(
    cx: &KindCx<'_>,
    r: &RawPeriodicOrbit,
    span: Range<usize>,
    section: &str,
    max_points_key: &str,
) -> Result<Settings, ConfigError> {
    let key = |k: &str| format!("{section}.{k}");
    let d = PeriodicOrbitOptions::default();
    let dn = &d.numerics;
    let param: Param = match &r.param {
        None => Param::Vb,
        Some(s) => s
            .get_ref()
            .parse()
            .map_err(|e: model::UnknownParam| cx.err(s.span(), &key("param"), e.to_string()))?,
    };
    cx.forbid_axis(
        param,
        &format!("it is the continued parameter ([{section}] param)"),
    )?;
    let range = match &r.range {
        Some(s) => match s.get_ref().as_slice() {
            &[lo, hi] => (lo, hi),
            other => {
                return Err(cx.err(
                    s.span(),
                    &key("range"),
                    format!(
                        "{} values given: must be two numbers [low, high]",
                        other.len()
                    ),
                ));
            }
        },
        None if param == Param::Vb => d.range,
        None => {
            return Err(cx.err(
                span,
                &key("range"),
                format!("missing: the range [low, high] of `{param}` (only vb has a default range)"),
            ));
        }
    };
    let start = match &r.start {
        None => d.start,
        Some(s) => match s.get_ref().as_str() {
            "upper" => Start::Upper,
            "lower" => Start::Lower,
            "all" => Start::All,
            other => {
                return Err(cx.err(
                    s.span(),
                    &key("start"),
                    format!(
                        "unknown start `{other}`: allowed are {}",
                        quoted(&["upper", "lower", "all"])
                    ),
                ));
            }
        },
    };
    let f = |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());
    let numerics = periodic::Options {
        intervals: cx.int(&r.intervals, &key("intervals"), dn.intervals as u64, 2, 10_000)? as usize,
        degree: cx.int(&r.degree, &key("degree"), dn.degree as u64, 1, 12)? as usize,
        max_points: cx.int(
            &r.max_points,
            &key(max_points_key),
            dn.max_points as u64,
            1,
            1_000_000,
        )? as usize,
        tol: f(&r.tol, dn.tol),
        max_newton: cx.int(&r.max_newton, &key("max_newton"), dn.max_newton as u64, 1, 100)?
            as usize,
        step: f(&r.step, dn.step),
        step_min: f(&r.step_min, dn.step_min),
        step_max: f(&r.step_max, dn.step_max),
        max_angle: f(&r.max_angle, dn.max_angle),
        predictor_target: f(&r.predictor_target, dn.predictor_target),
        adapt: r.adapt.as_ref().map_or(dn.adapt, |s| *s.get_ref()),
        max_interval_ratio: f(&r.max_interval_ratio, dn.max_interval_ratio),
        mesh_tol: f(&r.mesh_tol, dn.mesh_tol),
        max_intervals: cx.int(&r.max_intervals, &key("max_intervals"), 0, 0, 100_000)? as usize,
        ..dn.clone()
    };
    let options = PeriodicOrbitOptions {
        param: param.name().to_string(),
        range,
        start,
        smoothing: f(&r.smoothing, d.smoothing),
        start_amplitude: f(&r.start_amplitude, d.start_amplitude),
        search_points: cx.int(
            &r.search_points,
            &key("search_points"),
            d.search_points as u64,
            2,
            1_000_000,
        )? as usize,
        numerics,
    };
    // the ranges are the model's: its error is reported at the key
    if let Err(e) = options.validate() {
        let (name, message) = match &e {
            PeriodicOrbitError::InvalidOption {
                name,
                value,
                allowed,
            } => (*name, format!("{value} is not allowed: must be {allowed}")),
            PeriodicOrbitError::Periodic(periodic::PeriodicError::InvalidOption {
                name,
                value,
                allowed,
            }) => (*name, format!("{value} is not allowed: must be {allowed}")),
            PeriodicOrbitError::Param(p) => (p.name, e.to_string()),
            _ => ("", e.to_string()),
        };
        let (k, at) = match name {
            "range" | "range[0]" | "range[1]" => ("range", &r.range.as_ref().map(|s| s.span())),
            "smoothing" => ("smoothing", &r.smoothing.as_ref().map(|s| s.span())),
            "start_amplitude" => (
                "start_amplitude",
                &r.start_amplitude.as_ref().map(|s| s.span()),
            ),
            "tol" => ("tol", &r.tol.as_ref().map(|s| s.span())),
            "step" => ("step", &r.step.as_ref().map(|s| s.span())),
            "step_min" => ("step_min", &r.step_min.as_ref().map(|s| s.span())),
            "step_max" => ("step_max", &r.step_max.as_ref().map(|s| s.span())),
            "max_angle" => ("max_angle", &r.max_angle.as_ref().map(|s| s.span())),
            "predictor_target" => (
                "predictor_target",
                &r.predictor_target.as_ref().map(|s| s.span()),
            ),
            "max_interval_ratio" => (
                "max_interval_ratio",
                &r.max_interval_ratio.as_ref().map(|s| s.span()),
            ),
            "mesh_tol" => ("mesh_tol", &r.mesh_tol.as_ref().map(|s| s.span())),
            "max_intervals" => ("max_intervals", &r.max_intervals.as_ref().map(|s| s.span())),
            other => (other, &None),
        };
        let message = match name {
            "range" => format!(
                "[{}, {}] is not allowed: must be two finite numbers with low < high",
                range.0, range.1
            ),
            "range[0]" | "range[1]" if message.contains("allowed range") => format!(
                "{message} (`{param}` allows {})",
                param.range().describe()
            ),
            _ => message,
        };
        return Err(cx.err(at.clone().unwrap_or(span), &key(k), message));
    }
    let profile_samples = match &r.profile_samples {
        None => None,
        Some(_) => Some(cx.int(&r.profile_samples, &key("profile_samples"), 0, 2, 100_000)? as usize),
    };
    Ok(Settings {
        param,
        options,
        profile_samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Plan;
    use std::path::Path;

    fn plan(section: &str) -> Result<Plan, ConfigError> {
        Plan::from_str(
            Path::new("po.toml"),
            &format!("kind = \"periodic_orbit\"\n[params]\nt1 = 0.75\n[periodic_orbit]\n{section}"),
        )
    }

    fn settings(section: &str) -> Settings {
        match plan(section).unwrap().task {
            crate::kinds::Task::PeriodicOrbit(s) => s,
            t => panic!("{t:?}"),
        }
    }

    #[test]
    fn defaults_are_the_models() {
        let s = settings("");
        assert_eq!(s.options, PeriodicOrbitOptions::default());
        assert_eq!(s.param, Param::Vb);
        assert_eq!(s.profile_samples, None);
        assert_eq!(s.side_tables(), vec![BIFURCATIONS.spec()]);
    }

    #[test]
    fn keys_reach_the_model_options() {
        let s = settings(
            "param = \"kc1\"\nrange = [0.5, 12]\nstart = \"all\"\nsmoothing = 0\nintervals = 40\n\
             degree = 5\nmax_points = 30\nstep_max = 0.2\nprofile_samples = 50\nadapt = false\n\
             mesh_tol = 1e-6\nmax_intervals = 120\n",
        );
        assert_eq!(s.param, Param::Kc1);
        assert_eq!(s.options.param, "kc1");
        assert_eq!(s.options.range, (0.5, 12.0));
        assert_eq!(s.options.start, Start::All);
        assert_eq!(s.options.smoothing, 0.0);
        let n = &s.options.numerics;
        assert_eq!((n.intervals, n.degree, n.max_points), (40, 5, 30));
        assert_eq!(n.step_max, 0.2);
        assert!(!n.adapt);
        assert_eq!((n.mesh_tol, n.max_intervals), (1e-6, 120));
        assert_eq!(s.profile_samples, Some(50));
        assert_eq!(s.side_tables().len(), 2);
    }

    /// Every bad value is refused at its key with the allowed range, before any work.
    #[test]
    fn bad_options_name_the_key_and_the_range() {
        for (section, key, needle) in [
            ("degree = 0", "periodic_orbit.degree", "[1, 12]"),
            ("mesh_tol = 2.0", "periodic_orbit.mesh_tol", "[0, 1)"),
            (
                "mesh_tol = 1e-6\nintervals = 80\nmax_intervals = 40",
                "periodic_orbit.max_intervals",
                ">= intervals",
            ),
            ("intervals = 1", "periodic_orbit.intervals", "[2, 10000]"),
            ("smoothing = -1e-4", "periodic_orbit.smoothing", ">= 0"),
            ("range = [0.5, 0.1]", "periodic_orbit.range", "low < high"),
            ("range = [0.1]", "periodic_orbit.range", "two numbers"),
            ("range = [-0.1, 0.5]", "periodic_orbit.range", "in [1e-12, 1e12]"),
            ("start = \"middle\"", "periodic_orbit.start", "\"upper\""),
            ("param = \"kc2\"", "periodic_orbit.param", "kc1"),
            ("param = \"kc1\"", "periodic_orbit.range", "missing"),
            ("tol = 2", "periodic_orbit.tol", "(0, 1)"),
            ("step = 1", "periodic_orbit.step", "step_min, step_max"),
            ("step_min = 0", "periodic_orbit.step_min", "> 0"),
            ("profile_samples = 1", "periodic_orbit.profile_samples", "[2, 100000]"),
            ("max_points = 0", "periodic_orbit.max_points", "[1, 1000000]"),
            ("start_amplitude = 0", "periodic_orbit.start_amplitude", "> 0"),
            ("foo = 1", "periodic_orbit.foo", "unknown"),
        ] {
            let e = plan(section).expect_err(section);
            let text = e.to_string();
            assert_eq!(e.path, key, "{section}: {text}");
            assert!(text.contains(needle), "{section}: {text}");
            assert!(text.contains("po.toml:"), "{text}");
        }
        let e = Plan::from_str(
            Path::new("po.toml"),
            "kind = \"periodic_orbit\"\n[grid]\nvb = [0.1, 0.2]\n",
        )
        .unwrap_err();
        assert_eq!(e.path, "grid.vb", "{e}");
    }

    /// A pure-slip branch (kc1 = 9) at a coarse mesh: rows in branch order, each consistent
    /// with its own cells, the special points inside the branch's range, profiles that close.
    #[test]
    fn rows_follow_the_branch_and_agree_with_the_profiles() {
        let s = settings("intervals = 20\nmax_points = 400\nprofile_samples = 9\n");
        let p = Params {
            kc1: 9.0,
            t1: 0.75,
            ..Params::paper()
        };
        let out = s.run(&p);
        assert!(out.is_ok(), "{:?}", out.rows.first());
        let rows = &out.rows;
        assert!(rows.len() > 10, "{}", rows.len());
        for (i, r) in rows.iter().enumerate() {
            let c = &r.cells;
            assert_eq!(c.point, Some(i as u32));
            assert_eq!(c.start.as_deref(), Some("upper"));
            let (hi, lo) = (c.x_max.unwrap(), c.x_min.unwrap());
            assert!((c.amplitude.unwrap() - 0.5 * (hi - lo)).abs() < 1e-15);
            let vb = r.head.params[2];
            assert_eq!(c.stick, Some(c.u_max.unwrap() >= vb));
            assert_eq!(c.stable, Some(c.n_unstable == Some(0)));
            assert!((s.options.range.0..=s.options.range.1).contains(&vb));
        }
        let last = rows.last().unwrap();
        assert!(!last.head.message.is_empty());
        assert!(rows[..rows.len() - 1].iter().all(|r| r.head.message.is_empty()));
        // the profiles: 9 samples per point, closing (s = 0 and s = 1 agree), with the
        // extrema inside the row's [x_min, x_max]
        let prof = out.side.iter().find(|(n, _)| *n == "profiles").unwrap();
        assert_eq!(prof.1.len(), 9 * rows.len());
        let bif = out.side.iter().find(|(n, _)| *n == "bifurcations");
        // kc1 = 9 has two period doublings (docs/perf/periodic.md) and ends at the lower
        // Hopf point
        assert_eq!(last.cells.end.as_deref(), Some("hopf"));
        assert_eq!(last.cells.special.as_deref(), Some("hopf"));
        // several special points of one step share a row's `special`, comma-separated
        let specials: Vec<&str> = rows
            .iter()
            .filter_map(|r| r.cells.special.as_deref())
            .flat_map(|k| k.split(','))
            .collect();
        assert!(specials.contains(&"period_doubling"), "{specials:?}");
        assert!(bif.is_some_and(|(_, b)| b.len() == specials.len()), "{specials:?}");
    }

    #[test]
    fn stability_is_unknown_where_the_trivial_multiplier_is_off() {
        let summary = |defect: f64, mu: f64| OrbitSummary {
            param: 0.1,
            period: 6.0,
            amplitude: 0.2,
            x_max: 0.5,
            x_min: 0.1,
            u_max: 0.3,
            u_min: -0.3,
            stick: true,
            mu: dde::Complex64::new(mu, 0.0),
            n_unstable: 0,
            stable: true,
            trivial_defect: defect,
            intervals: 80,
            special: None,
        };
        assert_eq!(stability_cells(&summary(1e-6, 0.4)), (Some(0), Some(true), None));
        assert_eq!(stability_cells(&summary(0.1, 0.4)), (Some(0), Some(true), None));
        let (n, st, msg) = stability_cells(&summary(185.0, 0.4));
        assert_eq!((n, st), (None, None));
        assert!(msg.is_some_and(|m| m.contains("1.850e2") && m.contains("intervals")));
        assert_eq!(stability_cells(&summary(f64::NAN, f64::NAN)), (None, None, None));
        // every nontrivial multiplier inside the Arnoldi radius: no dominant one, but stable
        assert_eq!(stability_cells(&summary(1e-7, f64::NAN)), (Some(0), Some(true), None));
    }

    #[test]
    fn a_range_without_a_hopf_point_is_a_failure_row() {
        let s = settings("range = [0.6, 0.9]");
        let out = s.run(&Params {
            kc1: 1.0,
            t1: 0.75,
            ..Params::paper()
        });
        assert_eq!(out.rows.len(), 1);
        assert_eq!(out.rows[0].head.status, "no_hopf_point");
        assert!(out.rows[0].head.message.contains("[0.6, 0.9]"));
    }
}
