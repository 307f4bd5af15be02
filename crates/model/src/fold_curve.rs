//! Fold-of-cycles curves of eq. (7) in two parameters (e.g. `(vb, kc1)` at fixed `t1`): the
//! boundary of the bistable region where the sliding equilibrium coexists with a large cycle.
//!
//! For the base parameters, [`fold_curves`] computes the one-parameter branches of periodic
//! orbits in `p1` ([`crate::periodic_orbit::periodic_orbit_branches`]), takes every refined
//! fold on them, and continues each as a curve in `(p1, p2)` both ways with
//! [`periodic::continue_fold`] (minimally augmented collocation system, exact second
//! derivatives of eq. (7) by hyper-dual AD of [`eq7_generic`], `|vr|` smoothed to
//! `sqrt(vr² + ε²)`). A curve direction ends at a generalized Hopf (Bautin) point, a cusp, the
//! box, the point limit or a failure (a class for a status column). At a generalized Hopf end
//! the Hopf point of the equilibrium in `p1` at the extrapolated `p2` is located, and `l1`
//! (≈ 0 there) and `l2` ([`crate::bautin::second_lyapunov`]) are computed.
//!
//! ```no_run
//! use model::Params;
//! use model::fold_curve::{FoldCurveOptions, fold_curves};
//! let p = Params { kc1: 5.0, t1: 0.75, ..Params::paper() };
//! for c in fold_curves(&p, &FoldCurveOptions::default()).unwrap() {
//!     println!("curve {}: {} points, ends {} / {}", c.id, c.points.len(),
//!              c.ends[0].class(), c.ends[1].class());
//! }
//! ```

use crate::criticality::Branch as HopfSide;
use crate::lugre_ad::{check_smoothing, eq7_generic};
use crate::periodic_orbit::HopfInRange;
use crate::periodic_orbit::{
    PeriodicOrbitError, PeriodicOrbitOptions, hopf_points, periodic_orbit_branches,
};
use crate::{PARAM_NAMES, Params};
use normal_form::Scalar;
use num_complex::Complex64;
use periodic::{FoldEnd, FoldOptions, GenericProblem2, Orbit, SpecialKind};

/// Eq. (7) with two continued parameters, as a fold-curve problem.
#[derive(Clone, Debug, PartialEq)]
pub struct LuGreFold {
    params: Params,
    index: [usize; 2],
    smoothing: f64,
}

impl LuGreFold {
    /// `params` (validated) with `p1` (the branch parameter) and `p2` continued, smoothing
    /// `ε ≥ 0`.
    pub fn new(
        params: Params,
        p1: &str,
        p2: &str,
        smoothing: f64,
    ) -> Result<Self, PeriodicOrbitError> {
        params.validate()?;
        check_smoothing(smoothing)?;
        let find = |name: &str| {
            PARAM_NAMES
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| PeriodicOrbitError::UnknownParam(name.to_string()))
        };
        let index = [find(p1)?, find(p2)?];
        if index[0] == index[1] {
            return Err(PeriodicOrbitError::InvalidOption {
                name: "curve_param",
                value: f64::NAN,
                allowed: "a parameter other than the branch parameter",
            });
        }
        Ok(Self {
            params,
            index,
            smoothing,
        })
    }

    /// The parameters with the two continued ones set.
    pub fn params_at(&self, p1: f64, p2: f64) -> Params {
        let mut p = self.params;
        p.set(PARAM_NAMES[self.index[0]], p1);
        p.set(PARAM_NAMES[self.index[1]], p2);
        p
    }

    fn t1_index(&self) -> Option<usize> {
        self.index.iter().position(|&i| PARAM_NAMES[i] == "t1")
    }
}

impl GenericProblem2 for LuGreFold {
    fn dim(&self) -> usize {
        3
    }
    fn n_delays(&self) -> usize {
        usize::from(self.t1_index().is_some() || self.params.t1 > 0.0)
    }
    fn delays_generic<T: Scalar>(&self, p: [T; 2], tau: &mut [T]) {
        if tau.is_empty() {
            return;
        }
        tau[0] = match self.t1_index() {
            Some(k) => p[k],
            None => T::cst(self.params.t1),
        };
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: [T; 2], f: &mut [T]) {
        let vals = self.params.values();
        let q: [T; 11] = std::array::from_fn(|i| {
            if i == self.index[0] {
                p[0]
            } else if i == self.index[1] {
                p[1]
            } else {
                T::cst(vals[i])
            }
        });
        eq7_generic(&q, self.smoothing, self.n_delays() > 0, x, xd, f);
    }
    fn delayed_components(&self) -> Vec<bool> {
        vec![true, false, false]
    }
}

/// Options of [`fold_curves`].
#[derive(Clone, Debug, PartialEq)]
pub struct FoldCurveOptions {
    /// The one-parameter branches the folds are found on: `branch.param` is `p1` (default
    /// `vb`), `branch.range` its range and the box of the curves in `p1`, `branch.smoothing`
    /// the `ε` of both the branches and the curves.
    pub branch: PeriodicOrbitOptions,
    /// The second parameter `p2` (default `kc1`); its value in the base parameters is the
    /// start of every curve.
    pub curve_param: String,
    /// The box in `p2` (default `[0.05, 20]`).
    pub curve_range: (f64, f64),
    /// The end at a generalized Hopf point: orbit size (largest half range of a component)
    /// below this (default 0: 5 % of the size at the start fold).
    pub end_amplitude: f64,
    /// Collocation and continuation options of the curves (mesh, tolerances, steps,
    /// `max_points`, `multipliers`; default as [`periodic::FoldOptions`], 400 points); its
    /// `range` is overwritten by `branch.range`.
    pub numerics: periodic::Options,
    /// Options of the normal forms at generalized Hopf ends.
    pub normal_form: normal_form::Options,
    /// Most threads for the legs (two per fold, independent of each other once the
    /// branches are known); 1 computes them in turn. The curves do not depend on it.
    pub threads: usize,
}

impl Default for FoldCurveOptions {
    fn default() -> Self {
        Self {
            branch: PeriodicOrbitOptions::default(),
            curve_param: "kc1".into(),
            curve_range: (0.05, 20.0),
            end_amplitude: 0.0,
            numerics: periodic::Options {
                max_points: 400,
                ..FoldOptions::default().numerics
            },
            normal_form: normal_form::Options::default(),
            threads: 1,
        }
    }
}

/// Which way along a curve from its start fold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leg {
    /// Towards decreasing `p2` (the start point is not in it).
    Down = 0,
    /// Towards increasing `p2` (the start point first).
    Up = 1,
}

impl Leg {
    /// `down`, `up`.
    pub fn as_str(self) -> &'static str {
        match self {
            Leg::Down => "down",
            Leg::Up => "up",
        }
    }
}

/// One point of a fold curve.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldCurvePoint {
    /// The branch parameter `p1`.
    pub p1: f64,
    /// The second parameter `p2`.
    pub p2: f64,
    /// The period of the cycle at the fold.
    pub period: f64,
    /// `(x_max − x_min)/2`.
    pub amplitude: f64,
    /// Largest velocity.
    pub u_max: f64,
    /// Smallest velocity.
    pub u_min: f64,
    /// The cycle reaches `vr ≤ 0` (stick–slip): `u_max ≥ vb`.
    pub stick: bool,
    /// The dominant nontrivial Floquet multiplier (NaN when not computed).
    pub mu: Complex64,
    /// Nontrivial multipliers outside the unit circle (0 when not computed).
    pub n_unstable: usize,
    /// Which leg of the curve it is on (its end is `ends[leg as usize]`).
    pub leg: Leg,
}

/// How one leg of a curve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveEnd {
    /// The continuation ended regularly.
    Ended(FoldEnd),
    /// The start fold could not be corrected or the leg could not start.
    Failed {
        /// The error class (as [`periodic::PeriodicError::class`]).
        class: &'static str,
        /// The message.
        message: String,
    },
}

impl CurveEnd {
    /// The end class for a status column: `generalized_hopf`, `cusp`, `left_box`,
    /// `max_points`, `step_too_small`, or the failure class.
    pub fn class(&self) -> &'static str {
        match self {
            CurveEnd::Ended(e) => e.class(),
            CurveEnd::Failed { class, .. } => class,
        }
    }
}

/// A generalized Hopf point at the end of a curve leg.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneralizedHopf {
    /// Which leg of the curve ends there.
    pub leg: Leg,
    /// `p1` at the generalized Hopf point: the Hopf point of the equilibrium where `l1` = 0,
    /// refined along the Hopf curve from the curve's end.
    pub p1: f64,
    /// `p2` there.
    pub p2: f64,
    /// The Hopf frequency there.
    pub omega: f64,
    /// `p1` of the fold curve's end, extrapolated to amplitude 0.
    pub curve_p1: f64,
    /// `p2` of the fold curve's end.
    pub curve_p2: f64,
    /// `2π/T` at the fold curve's end.
    pub curve_omega: f64,
    /// The Hopf point of the equilibrium in `p1` at `curve_p2` nearest to `curve_p1` (NaN if
    /// none): how close the curve's end lies to the Hopf curve.
    pub hopf_p1: f64,
    /// Its frequency.
    pub hopf_omega: f64,
    /// Upper or lower Hopf point.
    pub side: Option<HopfSide>,
    /// `l1` there (≈ 0 at a generalized Hopf point; NaN if not computed).
    pub l1: f64,
    /// The size of the terms of `l1` (`|l1| / l1_scale` is the relative check).
    pub l1_scale: f64,
    /// The second Lyapunov coefficient there (NaN if not computed).
    pub l2: f64,
    /// `ok`, or why the Hopf point or the normal form failed.
    pub status: String,
}

/// One fold curve through a refined fold of a one-parameter branch.
#[derive(Clone, Debug, PartialEq)]
pub struct LuGreFoldCurve {
    /// Its number among the curves of one call (branch order, then fold order).
    pub id: usize,
    /// The index of the branch (in the order of the Hopf points) the start fold lies on.
    pub branch: usize,
    /// `p1` of the start fold (from the one-parameter refinement).
    pub start_p1: f64,
    /// The points: the down leg from its far end to the start, then the up leg from the start.
    pub points: Vec<FoldCurvePoint>,
    /// How the down (`[0]`) and up (`[1]`) legs ended.
    pub ends: [CurveEnd; 2],
    /// Generalized Hopf points at the leg ends.
    pub generalized_hopf: Vec<GeneralizedHopf>,
    /// The two legs as computed (orbits, tangents, statistics; `None` for a failed leg).
    pub legs: [Option<periodic::FoldCurve>; 2],
}

impl LuGreFoldCurve {
    /// How the leg of a point ended (the `end` column of its row).
    pub fn end_of(&self, point: &FoldCurvePoint) -> &CurveEnd {
        &self.ends[point.leg as usize]
    }
}

/// Why [`fold_curves`] could not run (failures along a curve are [`CurveEnd::Failed`]).
pub type FoldCurveError = PeriodicOrbitError;

fn check_options(p: &Params, opts: &FoldCurveOptions) -> Result<(), FoldCurveError> {
    let Some(range) = Params::range_of(&opts.curve_param) else {
        return Err(PeriodicOrbitError::UnknownParam(opts.curve_param.clone()));
    };
    if opts.curve_param == opts.branch.param {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "curve_param",
            value: f64::NAN,
            allowed: "a parameter other than the branch parameter",
        });
    }
    let (lo, hi) = opts.curve_range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "curve_range",
            value: hi - lo,
            allowed: "finite with curve_range[0] < curve_range[1]",
        });
    }
    for (x, name) in [(lo, "curve_range[0]"), (hi, "curve_range[1]")] {
        if !range.contains(x) {
            return Err(PeriodicOrbitError::InvalidOption {
                name,
                value: x,
                allowed: "inside the parameter's allowed range",
            });
        }
    }
    if opts.curve_param == "t1" && lo <= 0.0 {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "curve_range[0]",
            value: lo,
            allowed: "> 0 (a curve continued in t1 needs a positive delay)",
        });
    }
    let v = p.get(&opts.curve_param).unwrap_or(f64::NAN);
    if !(v >= lo && v <= hi) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "curve_param value",
            value: v,
            allowed: "inside curve_range",
        });
    }
    if !(opts.end_amplitude.is_finite() && opts.end_amplitude >= 0.0) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "end_amplitude",
            value: opts.end_amplitude,
            allowed: "finite and >= 0",
        });
    }
    Ok(())
}

fn summarise(problem: &LuGreFold, pt: &periodic::FoldPoint, leg: Leg) -> FoldCurvePoint {
    let o = &pt.orbit;
    let (x_min, x_max) = o.extrema(0);
    let (u_min, u_max) = o.extrema(1);
    let vb = problem.params_at(o.param, pt.param2).vb;
    let (mu, n_unstable) = match &pt.floquet {
        Some(f) => (f.dominant, f.n_unstable),
        None => (Complex64::new(f64::NAN, f64::NAN), 0),
    };
    FoldCurvePoint {
        p1: o.param,
        p2: pt.param2,
        period: o.period,
        amplitude: 0.5 * (x_max - x_min),
        u_max,
        u_min,
        stick: u_max >= vb,
        mu,
        n_unstable,
        leg,
    }
}

/// The Hopf point of the equilibrium in `p1` nearest to `p1` at `(p1, p2)` (searched within
/// 5 % of the branch range around it) and its `l1`.
fn hopf_near(
    problem: &LuGreFold,
    opts: &FoldCurveOptions,
    p1: f64,
    p2: f64,
) -> Result<(HopfInRange, Params, normal_form::HopfNormalForm), String> {
    let at = problem.params_at(p1, p2);
    let (lo, hi) = opts.branch.range;
    let w = 0.05 * (hi - lo);
    let search = PeriodicOrbitOptions {
        range: ((p1 - w).max(lo), (p1 + w).min(hi)),
        search_points: 40,
        ..opts.branch.clone()
    };
    let found = hopf_points(&at, &search).map_err(|e| format!("hopf point: {e}"))?;
    let h = found
        .into_iter()
        .min_by(|a, b| (a.param - p1).abs().total_cmp(&(b.param - p1).abs()))
        .ok_or_else(|| "no Hopf point near the end".to_string())?;
    let mut hp = at;
    hp.set(&opts.branch.param, h.param);
    let nf = crate::criticality::first_lyapunov_with(&hp, h.omega, &opts.normal_form)
        .map_err(|e| format!("normal form: {e}"))?;
    Ok((h, hp, nf))
}

/// The generalized Hopf point near the curve's extrapolated end `(p1, p2, ω)`: the root of
/// `l1` along the Hopf curve (secant iteration in `p2`, each iterate the Hopf point in `p1`
/// there), then `l2` at it. The curve's end is kept in `curve_p1`, `curve_p2`, `curve_omega`.
fn generalized_hopf(
    problem: &LuGreFold,
    opts: &FoldCurveOptions,
    leg: Leg,
    (p1, p2, omega): (f64, f64, f64),
) -> GeneralizedHopf {
    let mut gh = GeneralizedHopf {
        leg,
        p1,
        p2,
        omega,
        curve_p1: p1,
        curve_p2: p2,
        curve_omega: omega,
        hopf_p1: f64::NAN,
        hopf_omega: f64::NAN,
        side: None,
        l1: f64::NAN,
        l1_scale: f64::NAN,
        l2: f64::NAN,
        status: "ok".into(),
    };
    let (mut h, mut hp, mut nf) = match hopf_near(problem, opts, p1, p2) {
        Ok(x) => x,
        Err(e) => {
            gh.status = e;
            return gh;
        }
    };
    gh.hopf_p1 = h.param;
    gh.hopf_omega = h.omega;
    // secant on l1(p2) along the Hopf curve, from the extrapolated end
    let (r_lo, r_hi) = opts.curve_range;
    let mut x0 = p2;
    let mut f0 = nf.l1;
    let mut x1 = (p2 + 1e-3 * (1.0 + p2.abs())).clamp(r_lo, r_hi);
    let mut converged = false;
    for _ in 0..30 {
        let (h1, hp1, nf1) = match hopf_near(problem, opts, h.param, x1) {
            Ok(x) => x,
            Err(e) => {
                gh.status = e;
                return gh;
            }
        };
        (h, hp, nf) = (h1, hp1, nf1);
        let f1 = nf.l1;
        if f1 == 0.0 || (x1 - x0).abs() <= 1e-12 * (1.0 + x1.abs()) {
            converged = true;
            break;
        }
        if f1 == f0 {
            break;
        }
        let x2 = (x1 - f1 * (x1 - x0) / (f1 - f0)).clamp(r_lo, r_hi);
        (x0, f0, x1) = (x1, f1, x2);
    }
    if !converged {
        // the point stays the curve's extrapolated end
        gh.status = format!(
            "the root of l1 along the Hopf curve did not converge from {} = {p2} (last l1 {:e})",
            opts.curve_param, nf.l1
        );
        return gh;
    }
    gh.p2 = x1;
    gh.p1 = h.param;
    gh.omega = h.omega;
    gh.side = Some(h.side);
    match crate::bautin::second_lyapunov(&hp, h.omega, &opts.normal_form) {
        Ok(nf) => {
            gh.l1 = nf.hopf.l1;
            gh.l1_scale = nf.hopf.l1_scale();
            gh.l2 = nf.l2;
        }
        Err(e) => gh.status = format!("normal form: {e}"),
    }
    gh
}

/// A leg of a curve (none when it failed at its first point) and how it ended.
type LegResult = (Option<periodic::FoldCurve>, CurveEnd);

/// Continue one leg; a failure becomes the leg's end.
fn leg(problem: &LuGreFold, fold: &Orbit, p2: f64, dir: Leg, fo: &FoldOptions) -> LegResult {
    let sign = if dir == Leg::Up { 1.0 } else { -1.0 };
    match periodic::continue_fold(problem, fold, p2, sign, fo) {
        Ok(c) => {
            let end = CurveEnd::Ended(c.end.clone());
            (Some(c), end)
        }
        Err(e) => (
            None,
            CurveEnd::Failed {
                class: e.class(),
                message: e.to_string(),
            },
        ),
    }
}

/// The points of a leg (none for a failed one).
fn pts(c: &Option<periodic::FoldCurve>) -> &[periodic::FoldPoint] {
    c.as_ref().map(|c| c.points.as_slice()).unwrap_or_default()
}

/// Fold-of-cycles curves through every refined fold on the one-parameter branches of `p`
/// (in `opts.branch.param`), continued both ways in `(p1, opts.curve_param)`.
pub fn fold_curves(
    p: &Params,
    opts: &FoldCurveOptions,
) -> Result<Vec<LuGreFoldCurve>, FoldCurveError> {
    check_options(p, opts)?;
    let branches = periodic_orbit_branches(p, &opts.branch)?;
    let p2 = p.get(&opts.curve_param).unwrap_or(f64::NAN);
    let problem = LuGreFold::new(
        *p,
        &opts.branch.param,
        &opts.curve_param,
        opts.branch.smoothing,
    )?;
    let fo = FoldOptions {
        numerics: periodic::Options {
            range: opts.branch.range,
            ..opts.numerics.clone()
        },
        range2: opts.curve_range,
        end_amplitude: opts.end_amplitude,
    };
    let folds: Vec<(usize, f64, &Orbit)> = branches
        .iter()
        .enumerate()
        .flat_map(|(bi, b)| {
            b.branch
                .special
                .iter()
                .filter_map(move |sp| match (sp.kind, &sp.orbit) {
                    // (a fold only detected, e.g. in the last step before a branch arrives at
                    // its Hopf point, is no start: the fold system does not converge from it)
                    (SpecialKind::Fold, Some(orbit)) if sp.refined => Some((bi, sp.param, orbit)),
                    _ => None,
                })
        })
        .collect();
    let tasks: Vec<(&Orbit, Leg)> = folds
        .iter()
        .flat_map(|&(_, _, o)| [(o, Leg::Down), (o, Leg::Up)])
        .collect();
    let run = |&(o, l): &(&Orbit, Leg)| leg(&problem, o, p2, l, &fo);
    let mut legs: Vec<LegResult> = Vec::with_capacity(tasks.len());
    if opts.threads <= 1 || tasks.len() <= 1 {
        legs.extend(tasks.iter().map(run));
    } else {
        // tasks taken in order by `threads` scoped workers; results put back by index
        let next = std::sync::atomic::AtomicUsize::new(0);
        let mut slots: Vec<Option<LegResult>> = (0..tasks.len()).map(|_| None).collect();
        let done: Vec<Vec<(usize, LegResult)>> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..opts.threads.min(tasks.len()))
                .map(|_| {
                    s.spawn(|| {
                        let mut mine = Vec::new();
                        loop {
                            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(t) = tasks.get(i) else { break };
                            mine.push((i, run(t)));
                        }
                        mine
                    })
                })
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        });
        for (i, r) in done.into_iter().flatten() {
            slots[i] = Some(r);
        }
        legs.extend(slots.into_iter().flatten());
    }
    let mut legs = legs.into_iter();
    let mut out = Vec::new();
    for &(bi, start_p1, _) in &folds {
        let (Some((down, end_down)), Some((up, end_up))) = (legs.next(), legs.next()) else {
            break;
        };
        let mut points: Vec<FoldCurvePoint> = pts(&down)
            .iter()
            .skip(1)
            .rev()
            .map(|pt| summarise(&problem, pt, Leg::Down))
            .collect();
        points.extend(pts(&up).iter().map(|pt| summarise(&problem, pt, Leg::Up)));
        let ends = [end_down, end_up];
        let generalized_hopf = [Leg::Down, Leg::Up]
            .iter()
            .filter_map(|&l| match &ends[l as usize] {
                CurveEnd::Ended(FoldEnd::GeneralizedHopf {
                    param,
                    param2,
                    period,
                }) => Some(generalized_hopf(
                    &problem,
                    opts,
                    l,
                    (*param, *param2, 2.0 * std::f64::consts::PI / period),
                )),
                _ => None,
            })
            .collect();
        out.push(LuGreFoldCurve {
            id: out.len(),
            branch: bi,
            start_p1,
            points,
            ends,
            generalized_hopf,
            legs: [down, up],
        });
    }
    Ok(out)
}
