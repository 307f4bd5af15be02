//! Branches of periodic orbits of eq. (7) from the Hopf points of the sliding equilibrium:
//! the paper's Figs. 4–5 (limit-cycle amplitude against a parameter, stable and unstable, with
//! folds), by collocation and continuation ([`periodic`]).
//!
//! [`LuGrePeriodic`] is eq. (7) as a [`periodic::GenericProblem`] with any one of the eleven
//! parameters continued (exact derivatives by forward-mode AD of [`eq7_generic`], the delay
//! `t1` itself included), optionally with `|vr|` smoothed to `sqrt(vr² + ε²)`.
//! [`periodic_orbit_branches`] finds the Hopf points in the range (vb: [`critical_velocities`];
//! other parameters: [`stability::rightmost_crossings`] on the same linearisation), starts a
//! branch at each requested one (first guess `x* + ε Re(q e^{2πis})` with the critical vector
//! `q` of the normal form, `|q| = 1`) and summarises every branch point.
//!
//! ```no_run
//! use model::Params;
//! use model::periodic_orbit::{PeriodicOrbitOptions, periodic_orbit_branches};
//! let p = Params { kc1: 9.0, t1: 0.75, ..Params::paper() };
//! let branches = periodic_orbit_branches(&p, &PeriodicOrbitOptions::default()).unwrap();
//! for b in &branches {
//!     println!("{} Hopf point at vb = {}: {} points, end {}", b.start.as_str(), b.hopf_param,
//!              b.points.len(), b.branch.end.class());
//! }
//! ```

use crate::charts::{ChartError, CriticalVelocityOptions, Crossing, critical_velocities};
use crate::criticality::Branch as HopfSide;
use crate::linearization::Linearization;
use crate::lugre_ad::{LuGreAd, check_smoothing, eq7_generic};
use crate::{PARAM_NAMES, ParamError, Params};
use normal_form::{AutoDiff, Scalar};
use num_complex::Complex64;
use periodic::{AutoDiffProblem, GenericProblem, HopfStart, PeriodicError};

/// Eq. (7) with one continued parameter, as a periodic-orbit problem.
#[derive(Clone, Debug, PartialEq)]
pub struct LuGrePeriodic {
    params: Params,
    index: usize,
    smoothing: f64,
}

impl LuGrePeriodic {
    /// `params` (validated) with the parameter `name` continued and smoothing `ε ≥ 0`.
    pub fn new(params: Params, name: &str, smoothing: f64) -> Result<Self, PeriodicOrbitError> {
        params.validate()?;
        check_smoothing(smoothing)?;
        let index = PARAM_NAMES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| PeriodicOrbitError::UnknownParam(name.to_string()))?;
        Ok(Self {
            params,
            index,
            smoothing,
        })
    }

    /// The continued parameter's name.
    pub fn param_name(&self) -> &'static str {
        PARAM_NAMES[self.index]
    }

    /// The parameters with the continued one set to `value`.
    pub fn params_at(&self, value: f64) -> Params {
        let mut p = self.params;
        p.set(PARAM_NAMES[self.index], value);
        p
    }

    fn is_t1(&self) -> bool {
        PARAM_NAMES[self.index] == "t1"
    }

    /// The sliding equilibrium `(x, u, z)` of the (smoothed) law at `value` of the continued
    /// parameter: `u = 0`, `z = vb g(vb) / (σ0 sqrt(vb² + ε²))`, `x = n0 (σ0 z + σ2 vb)`.
    pub fn equilibrium(&self, value: f64) -> [f64; 3] {
        let q = self.params_at(value);
        let g = crate::friction::stribeck(&q, q.vb);
        let z = q.vb * g / (q.sigma0 * (q.vb * q.vb + self.smoothing * self.smoothing).sqrt());
        [q.n0 * (q.sigma0 * z + q.sigma2 * q.vb), 0.0, z]
    }

    /// The Hopf point of this problem's law near `h`, a Hopf point of the exact law (ε = 0,
    /// where the smoothing changes nothing, `h` itself): `det Δ(iω; p) = 0` for the
    /// characteristic matrix `Δ(λ) = λI − A − B e^{−λτ}` of the equilibrium, `A` and `B` the
    /// exact (AD) derivatives of eq. (7) in the state and the delayed state there, solved for
    /// `(p, ω)` by Newton (`∂/∂ω` exact, `∂/∂p` by a central difference) to 1e-13. The
    /// smoothing moves the Hopf points of the paper's gains, for ε = 1e-4, by 2–3e-8 at the
    /// upper ones, 1.2–6.5e-6 at the lower ones near vb = 0.02–0.04 (kc1 = 4 … 9) and 1.1e-4
    /// at the lower one of kc1 = 1 (vb ≈ 0.0084); at low vb with a stiff bristle far more
    /// (kc1 0.372 → 0.139 at vb = 0.0055, σ0 = 13 830). Newton from `h` is taken where it
    /// lands within 10 % of it; else the point is followed from ε = 0 to this ε in 16 steps
    /// uniform in ε² (the shift grows like ε²), Newton from the last point at each, so that
    /// the point returned is the one connected to `h`. `h` unchanged where that fails too.
    pub fn hopf_near(&self, h: &HopfInRange) -> HopfInRange {
        if self.smoothing == 0.0 {
            return *h;
        }
        let at = |(param, omega): (f64, f64)| HopfInRange {
            param,
            omega,
            side: h.side,
        };
        let near = |(p, w): (f64, f64)| {
            (p - h.param).abs() <= 0.1 * h.param.abs().max(1e-3)
                && (w - h.omega).abs() <= 0.1 * h.omega.abs()
        };
        if let Some(x) = self.hopf_newton(h.param, h.omega)
            && near(x)
        {
            return at(x);
        }
        const STEPS: u32 = 16;
        let mut x = (h.param, h.omega);
        for k in 1..=STEPS {
            let eps = self.smoothing * (f64::from(k) / f64::from(STEPS)).sqrt();
            let q = Self {
                smoothing: eps,
                ..self.clone()
            };
            match q.hopf_newton(x.0, x.1) {
                Some(y) => x = y,
                None => return *h,
            }
        }
        at(x)
    }

    /// Newton on `det Δ(iω; p) = 0` from `(p, w)` ([`Self::hopf_near`]); `None` where it
    /// does not converge to 1e-13 within 30 iterations.
    fn hopf_newton(&self, p0: f64, w0: f64) -> Option<(f64, f64)> {
        let ad = AutoDiffProblem(self.clone());
        let nd = self.n_delays();
        let one = Complex64::new(1.0, 0.0);
        // det Δ(iω; p) and its ω derivative
        let det = |p: f64, w: f64| -> (Complex64, Complex64) {
            let x = self.equilibrium(p);
            let xd: Vec<f64> = (0..nd).flat_map(|_| x).collect();
            let (mut f, mut jx, mut jd, mut jp) = ([0.0; 3], [0.0; 9], vec![0.0; 9 * nd], [0.0; 3]);
            periodic::Problem::derivatives(&ad, &x, &xd, p, &mut f, &mut jx, &mut jd, &mut jp);
            let (mut tau, mut dt) = (vec![0.0; nd], vec![0.0; nd]);
            self.delays(p, &mut tau, &mut dt);
            let lam = Complex64::new(0.0, w);
            let mut m = [[Complex64::new(0.0, 0.0); 3]; 3];
            let mut dm = [[Complex64::new(0.0, 0.0); 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    let id = if r == c {
                        one
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                    m[r][c] = lam * id - jx[3 * r + c];
                    dm[r][c] = Complex64::new(0.0, 1.0) * id;
                    for k in 0..nd {
                        let e = (-lam * tau[k]).exp() * jd[9 * k + 3 * r + c];
                        m[r][c] -= e;
                        dm[r][c] += Complex64::new(0.0, tau[k]) * e;
                    }
                }
            }
            let det3 = |a: &[[Complex64; 3]; 3]| {
                a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                    - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                    + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
            };
            // d det / dω: the sum over columns of det with that column differentiated
            let mut dd = Complex64::new(0.0, 0.0);
            for c in 0..3 {
                let mut a = m;
                for r in 0..3 {
                    a[r][c] = dm[r][c];
                }
                dd += det3(&a);
            }
            (det3(&m), dd)
        };
        let (mut p, mut w) = (p0, w0);
        for _ in 0..30 {
            let (f, fw) = det(p, w);
            let hp = 1e-6 * p.abs().max(1e-3);
            let fp = (det(p + hp, w).0 - det(p - hp, w).0) / (2.0 * hp);
            // [Re fp, Re fw; Im fp, Im fw] (dp, dw) = −(Re f, Im f)
            let jac = fp.re * fw.im - fw.re * fp.im;
            if !(jac.is_finite() && jac != 0.0) {
                return None;
            }
            let dp = -(f.re * fw.im - fw.re * f.im) / jac;
            let dw = -(fp.re * f.im - f.re * fp.im) / jac;
            p += dp;
            w += dw;
            if !(p.is_finite() && w.is_finite()) {
                return None;
            }
            if dp.abs() <= 1e-13 * p.abs().max(1e-3) && dw.abs() <= 1e-13 * w.abs() {
                return Some((p, w));
            }
        }
        None
    }
}

impl GenericProblem for LuGrePeriodic {
    fn dim(&self) -> usize {
        3
    }
    fn n_delays(&self) -> usize {
        usize::from(self.is_t1() || self.params.t1 > 0.0)
    }
    fn delays(&self, p: f64, tau: &mut [f64], dtau_dp: &mut [f64]) {
        if tau.is_empty() {
            return;
        }
        if self.is_t1() {
            tau[0] = p;
            dtau_dp[0] = 1.0;
        } else {
            tau[0] = self.params.t1;
            dtau_dp[0] = 0.0;
        }
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
        let vals = self.params.values();
        let q: [T; 11] = std::array::from_fn(|i| if i == self.index { p } else { T::cst(vals[i]) });
        eq7_generic(&q, self.smoothing, self.n_delays() > 0, x, xd, f);
    }
    fn delayed_components(&self) -> Vec<bool> {
        vec![true, false, false]
    }
}

/// Which Hopf points start a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The Hopf points where the equilibrium turns stable as the parameter increases.
    Upper,
    /// The Hopf points where it turns unstable.
    Lower,
    /// Every Hopf point in the range.
    All,
}

/// Options of [`periodic_orbit_branches`].
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicOrbitOptions {
    /// The continued parameter (one of [`PARAM_NAMES`]; default `vb`).
    pub param: String,
    /// Its range: Hopf points are searched in it and the branches stay inside (default
    /// `[0.005, 1.0]`).
    pub range: (f64, f64),
    /// Which Hopf points start a branch (default [`Start::Upper`]).
    pub start: Start,
    /// `ε` of `sqrt(vr² + ε²)` (default 1e-4; 0 is the exact law).
    pub smoothing: f64,
    /// Amplitude `ε` of the first guess along the unit critical vector (default 1e-3).
    pub start_amplitude: f64,
    /// Grid points of the Hopf-point search (default 200).
    pub search_points: usize,
    /// The collocation and continuation options (mesh, tolerances, steps, `max_points`);
    /// its `range` is overwritten by [`PeriodicOrbitOptions::range`].
    pub numerics: periodic::Options,
}

impl Default for PeriodicOrbitOptions {
    fn default() -> Self {
        Self {
            param: "vb".into(),
            range: (0.005, 1.0),
            start: Start::Upper,
            smoothing: 1e-4,
            start_amplitude: 1e-3,
            search_points: 200,
            numerics: periodic::Options::default(),
        }
    }
}

impl PeriodicOrbitOptions {
    /// Check every option's range, the numerics' included (with [`Self::range`] as their
    /// range): the error names the option and the allowed values.
    pub fn validate(&self) -> Result<(), PeriodicOrbitError> {
        check_options(self)?;
        periodic::Options {
            range: self.range,
            ..self.numerics.clone()
        }
        .validate()?;
        Ok(())
    }
}

/// Largest `trivial_defect` (`|μ_trivial − 1|`) at which the Floquet multipliers still decide
/// stability. Beyond it the trivial multiplier, exactly 1 for the orbit, is off by more than a
/// tenth: the discretisation does not resolve the monodromy (a coarse mesh on a layer of a
/// stick–slip or canard-like orbit), and the stability of the orbit is unknown.
pub const TRIVIAL_DEFECT_MAX: f64 = 0.1;

/// One summarised branch point.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitSummary {
    /// The continued parameter's value.
    pub param: f64,
    /// The period.
    pub period: f64,
    /// `(x_max − x_min)/2`.
    pub amplitude: f64,
    /// Largest position over the period.
    pub x_max: f64,
    /// Smallest position.
    pub x_min: f64,
    /// Largest velocity.
    pub u_max: f64,
    /// Smallest velocity.
    pub u_min: f64,
    /// The orbit reaches `vr ≤ 0` (stick–slip): `u_max ≥ vb`.
    pub stick: bool,
    /// The dominant nontrivial Floquet multiplier (NaN if not computed).
    pub mu: Complex64,
    /// Nontrivial multipliers outside the unit circle.
    pub n_unstable: usize,
    /// `n_unstable == 0`.
    pub stable: bool,
    /// `|μ_trivial − 1|`.
    pub trivial_defect: f64,
    /// Mesh intervals.
    pub intervals: usize,
    /// Special points detected since the previous point (`fold`, `period_doubling`, `torus`;
    /// several in one step joined by commas in the order found, e.g. `fold,period_doubling`).
    pub special: Option<String>,
}

/// A branch from one Hopf point.
#[derive(Clone, Debug, PartialEq)]
pub struct LuGreBranch {
    /// Which Hopf point it starts from.
    pub start: HopfSide,
    /// The parameter value of that Hopf point, of the smoothed law
    /// ([`LuGrePeriodic::hopf_near`]).
    pub hopf_param: f64,
    /// Its frequency.
    pub omega: f64,
    /// Per-point summaries, in branch order.
    pub points: Vec<OrbitSummary>,
    /// The full branch (profiles, multipliers, refined special points, end reason).
    pub branch: periodic::Branch,
}

/// Why the periodic-orbit computation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PeriodicOrbitError {
    /// A parameter was out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No parameter of that name.
    #[error(
        "unknown parameter `{0}`: must be one of kc1, t1, vb, n0, xi, sigma0, sigma1, sigma2, mu_s, mu_k, vs"
    )]
    UnknownParam(String),
    /// An option was out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed values in words.
        allowed: &'static str,
    },
    /// The Hopf-point search failed.
    #[error(transparent)]
    Chart(#[from] ChartError),
    /// No Hopf point of the requested kind in the range.
    #[error("no {kind}Hopf point of `{param}` in [{lo}, {hi}]")]
    NoHopfPoint {
        /// upper / lower / any.
        kind: &'static str,
        /// The parameter.
        param: String,
        /// Range start.
        lo: f64,
        /// Range end.
        hi: f64,
    },
    /// The normal form (critical vector) failed.
    #[error("normal form: {0}")]
    NormalForm(String),
    /// The collocation or continuation failed.
    #[error(transparent)]
    Periodic(#[from] PeriodicError),
}

impl PeriodicOrbitError {
    /// A short class for the `status` column.
    pub fn class(&self) -> &'static str {
        match self {
            PeriodicOrbitError::Param(_) => "invalid_param",
            PeriodicOrbitError::UnknownParam(_) | PeriodicOrbitError::InvalidOption { .. } => {
                "invalid_option"
            }
            PeriodicOrbitError::Chart(_) => "hopf_search_failed",
            PeriodicOrbitError::NoHopfPoint { .. } => "no_hopf_point",
            PeriodicOrbitError::NormalForm(_) => "normal_form_failed",
            PeriodicOrbitError::Periodic(e) => e.class(),
        }
    }
}

/// A Hopf point in the continued parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfInRange {
    /// The parameter value.
    pub param: f64,
    /// The frequency.
    pub omega: f64,
    /// Upper (stabilising as the parameter increases) or lower.
    pub side: HopfSide,
}

/// The Hopf points of the sliding equilibrium in `opts.range` of `opts.param` where its
/// stability changes, as far as the search grid of `opts.search_points` resolves them, sorted.
pub fn hopf_points(
    p: &Params,
    opts: &PeriodicOrbitOptions,
) -> Result<Vec<HopfInRange>, PeriodicOrbitError> {
    check_options(opts)?;
    let (lo, hi) = opts.range;
    if opts.param == "vb" {
        let cv = CriticalVelocityOptions {
            vb_min: lo,
            vb_max: hi,
            points: opts.search_points,
            ..CriticalVelocityOptions::default()
        };
        return Ok(critical_velocities(p, &cv)?
            .into_iter()
            .map(|c| HopfInRange {
                param: c.vb_crit,
                omega: c.omega,
                side: match c.crossing {
                    Crossing::Stabilising => HopfSide::Upper,
                    Crossing::Destabilising => HopfSide::Lower,
                },
            })
            .collect());
    }
    let name = opts.param.as_str();
    let n = opts.search_points;
    let grid: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let family = |v: f64| {
        let mut q = *p;
        q.set(name, v);
        Linearization::new(&q).ok().map(|l| l.linear_dde())
    };
    let found = stability::rightmost_crossings(&family, &grid, &Default::default())
        .map_err(|e| ChartError::NoConvergence(e.to_string()))?;
    Ok(found
        .into_iter()
        .map(|c| HopfInRange {
            param: c.p,
            omega: c.omega,
            side: match c.direction {
                stability::Direction::Stabilising => HopfSide::Upper,
                stability::Direction::Destabilising => HopfSide::Lower,
            },
        })
        .collect())
}

fn check_options(opts: &PeriodicOrbitOptions) -> Result<(), PeriodicOrbitError> {
    let Some(range) = Params::range_of(&opts.param) else {
        return Err(PeriodicOrbitError::UnknownParam(opts.param.clone()));
    };
    check_smoothing(opts.smoothing).map_err(|e| PeriodicOrbitError::InvalidOption {
        name: "smoothing",
        value: e.value,
        allowed: e.allowed,
    })?;
    let (lo, hi) = opts.range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "range",
            value: hi - lo,
            allowed: "finite with range[0] < range[1]",
        });
    }
    if !range.contains(lo) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "range[0]",
            value: lo,
            allowed: "inside the parameter's allowed range",
        });
    }
    if opts.param == "t1" && lo <= 0.0 {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "range[0]",
            value: lo,
            allowed: "> 0 (a branch continued in t1 needs a positive delay)",
        });
    }
    if !range.contains(hi) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "range[1]",
            value: hi,
            allowed: "inside the parameter's allowed range",
        });
    }
    if !(opts.start_amplitude.is_finite() && opts.start_amplitude > 0.0) {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "start_amplitude",
            value: opts.start_amplitude,
            allowed: "finite and > 0",
        });
    }
    if opts.search_points < 2 {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "search_points",
            value: opts.search_points as f64,
            allowed: ">= 2",
        });
    }
    if opts.numerics.degree == 0 || opts.numerics.degree > 12 {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "degree",
            value: opts.numerics.degree as f64,
            allowed: "an integer in 1..=12",
        });
    }
    if opts.numerics.intervals < 2 {
        return Err(PeriodicOrbitError::InvalidOption {
            name: "intervals",
            value: opts.numerics.intervals as f64,
            allowed: "an integer >= 2",
        });
    }
    Ok(())
}

/// The start of a branch at the Hopf point `h` (equilibrium of the smoothed law, unit
/// critical vector from the normal form).
pub fn hopf_start(
    p: &Params,
    h: &HopfInRange,
    opts: &PeriodicOrbitOptions,
) -> Result<HopfStart, PeriodicOrbitError> {
    let mut ph = *p;
    ph.set(&opts.param, h.param);
    let lin = Linearization::new(&ph)?;
    let sys = AutoDiff(LuGreAd::new(ph)?);
    let eq = lin.equilibrium();
    let nf = normal_form::first_lyapunov(&sys, &eq.state(), h.omega, &Default::default())
        .map_err(|e| PeriodicOrbitError::NormalForm(e.to_string()))?;
    // the smoothed law moves the bristle equilibrium: z = vb g / (σ0 sqrt(vb² + ε²))
    let g = crate::friction::stribeck(&ph, ph.vb);
    let z = ph.vb * g / (ph.sigma0 * (ph.vb * ph.vb + opts.smoothing * opts.smoothing).sqrt());
    let x = ph.n0 * (ph.sigma0 * z + ph.sigma2 * ph.vb);
    Ok(HopfStart {
        equilibrium: vec![x, 0.0, z],
        param: h.param,
        omega: h.omega,
        q: nf.q,
        amplitude: opts.start_amplitude,
    })
}

/// The kinds of the special points detected between point `i − 1` and point `i` (a Hopf
/// arrival at the end of the branch is not one of them), joined by commas.
fn special_kinds(branch: &periodic::Branch, i: usize) -> Option<String> {
    let kinds: Vec<&str> = branch
        .special
        .iter()
        .filter(|sp| sp.after + 1 == i && sp.kind != periodic::SpecialKind::Hopf)
        .map(|sp| sp.kind.as_str())
        .collect();
    (!kinds.is_empty()).then(|| kinds.join(","))
}

/// Summaries of the points of a computed branch.
pub fn summarise(problem: &LuGrePeriodic, branch: &periodic::Branch) -> Vec<OrbitSummary> {
    branch
        .points
        .iter()
        .enumerate()
        .map(|(i, pt)| {
            let o = &pt.orbit;
            let (x_min, x_max) = o.extrema(0);
            let (u_min, u_max) = o.extrema(1);
            let vb = problem.params_at(o.param).vb;
            let (mu, n_unstable, trivial_defect) = match &pt.floquet {
                Some(f) => (f.dominant, f.n_unstable, f.trivial_defect),
                None => (Complex64::new(f64::NAN, f64::NAN), 0, f64::NAN),
            };
            OrbitSummary {
                param: o.param,
                period: o.period,
                amplitude: 0.5 * (x_max - x_min),
                x_max,
                x_min,
                u_max,
                u_min,
                stick: u_max >= vb,
                mu,
                n_unstable,
                stable: pt.floquet.is_some() && n_unstable == 0,
                trivial_defect,
                intervals: o.mesh.intervals(),
                special: special_kinds(branch, i),
            }
        })
        .collect()
}

/// Branches of periodic orbits from the requested Hopf points of `p` in `opts.range` of
/// `opts.param` (the value of that parameter in `p` is ignored).
pub fn periodic_orbit_branches(
    p: &Params,
    opts: &PeriodicOrbitOptions,
) -> Result<Vec<LuGreBranch>, PeriodicOrbitError> {
    check_options(opts)?;
    let mut base = *p;
    base.set(&opts.param, opts.range.0);
    base.validate()?;
    let problem = LuGrePeriodic::new(base, &opts.param, opts.smoothing)?;
    let hopf: Vec<HopfInRange> = hopf_points(&base, opts)?
        .into_iter()
        .filter(|h| match opts.start {
            Start::Upper => h.side == HopfSide::Upper,
            Start::Lower => h.side == HopfSide::Lower,
            Start::All => true,
        })
        .collect();
    if hopf.is_empty() {
        return Err(PeriodicOrbitError::NoHopfPoint {
            kind: match opts.start {
                Start::Upper => "upper ",
                Start::Lower => "lower ",
                Start::All => "",
            },
            param: opts.param.clone(),
            lo: opts.range.0,
            hi: opts.range.1,
        });
    }
    let numerics = periodic::Options {
        range: opts.range,
        ..opts.numerics.clone()
    };
    let ad = AutoDiffProblem(problem.clone());
    let mut out = Vec::with_capacity(hopf.len());
    for h in hopf {
        // the branch starts at the Hopf point of the smoothed law, where its orbits emanate
        // (the critical vector from the exact law's normal form there is close enough)
        let mut start = hopf_start(&base, &h, opts)?;
        let h = problem.hopf_near(&h);
        start.param = h.param;
        start.omega = h.omega;
        start.equilibrium = problem.equilibrium(h.param).to_vec();
        let branch = periodic::continue_from_hopf(&ad, &start, &numerics)?;
        out.push(LuGreBranch {
            start: h.side,
            hopf_param: h.param,
            omega: h.omega,
            points: summarise(&problem, &branch),
            branch,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod special_tests {
    use super::*;
    use periodic::{Branch, EndReason, SpecialKind, SpecialPoint, Stats};

    fn special(kind: SpecialKind, after: usize) -> SpecialPoint {
        SpecialPoint {
            kind,
            after,
            param: 0.1,
            period: 5.0,
            orbit: None,
            multiplier: Complex64::new(-1.0, 0.0),
            refined: true,
            residual: 0.0,
        }
    }

    #[test]
    fn special_points_of_one_step_are_all_named() {
        let branch = Branch {
            points: Vec::new(),
            special: vec![
                special(SpecialKind::PeriodDoubling, 2),
                special(SpecialKind::Fold, 6),
                special(SpecialKind::PeriodDoubling, 6),
                special(SpecialKind::Hopf, 9),
            ],
            end: EndReason::Hopf { param: 0.2 },
            stats: Stats::default(),
        };
        assert_eq!(
            special_kinds(&branch, 3).as_deref(),
            Some("period_doubling")
        );
        assert_eq!(
            special_kinds(&branch, 7).as_deref(),
            Some("fold,period_doubling")
        );
        // a Hopf arrival lies beyond the last point and is not a point's special
        assert_eq!(special_kinds(&branch, 10), None);
        assert_eq!(special_kinds(&branch, 6), None);
    }
}
