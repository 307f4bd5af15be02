//! The core of the time stepper for `x' = f(t, x(t), x(t − τ_1), …)`: time, state, history,
//! breakpoints, work statistics and the step loop, shared by the steppers in the submodules
//! (Dormand–Prince 5(4) in `dopri5`, DOP853 in `dop853`, Rodas4 in `rodas4`, Radau IIA in
//! `radau_step`; the switch between explicit and Rodas4 steps in `stiffness`).
//!
//! * Delayed arguments come from the dense [`History`](crate::history); the step size is
//!   limited to `h ≤ τ_min`, so every stage's delayed time `t_n + c_i h − τ_k ≤ t_n` lies in
//!   the already computed solution — no iteration on overlapping stages is needed (the
//!   "limit the step" strategy of Bellen & Zennaro, *Numerical Methods for DDEs*, §4.1).
//! * Discontinuities: the initial point `t0` and every switch of the system (see
//!   [`Integrator::set_system`]) are jump points of a derivative; their propagations
//!   `t_s + Σ_k n_k τ_k` with `1 ≤ Σ n_k ≤ 5` are breakpoints that steps end on exactly, so no
//!   step (and no stage's delayed argument) straddles a low-order discontinuity (for DOP853,
//!   order 8, the jumps of derivatives 6–8 are not hit: their local error is `O(h^7)` or
//!   smaller, below the tolerances in use).
//! * Error control: `err = ‖e / (atol + rtol max(|x_n|, |x_{n+1}|))‖_rms`; each stepper
//!   proposes the next step size (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4; Hairer &
//!   Wanner, *Solving ODEs II*, §IV.8) and the loop here clips it to `h_max`, the next
//!   breakpoint and, except for Radau, `τ_min`.

// Index loops over components read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

mod dop853;
mod dopri5;
mod radau_step;
mod rodas4;
mod stiffness;

use crate::history::{History, InitialFunction, dense_value};
use dde::{DelaySystem, Status};
use radau_step::RadauState;

/// Which time stepper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand–Prince while it is not stiffness-limited, Rodas4 while it is.
    Auto,
    /// Dormand–Prince 5(4) only.
    Explicit,
    /// Rodas4 only.
    Rosenbrock,
    /// DOP853 only: explicit Runge–Kutta of order 8 (error estimators of orders 5 and 3)
    /// with the order-7 continuous extension as the history (3 more evaluations per step).
    Explicit8,
    /// DOP853 while it is not stiffness-limited, Rodas4 while it is.
    Auto8,
    /// Radau IIA with 5 stages: implicit collocation of order 9 (stage order 5), L-stable
    /// and stiffly accurate, simplified Newton on the analytic Jacobian; the collocation
    /// polynomial (degree 5) is the history. Large steps at tight tolerances on stiff and
    /// non-stiff runs alike (Hairer's `radau`, Hairer & Wanner §IV.8). The default: the
    /// fastest method at equal error over the parameter ranges of the LuGre sweeps at errors
    /// of 1e-6 and below, and within 1.5× of the fastest at 1e-5
    /// (docs/perf/integrator.md).
    #[default]
    Radau,
}

impl Method {
    /// Every method, in the order configs list them.
    pub const ALL: [Method; 6] = [
        Method::Auto,
        Method::Explicit,
        Method::Rosenbrock,
        Method::Explicit8,
        Method::Auto8,
        Method::Radau,
    ];

    /// The name in configs: "auto", "explicit", "rosenbrock", "explicit8", "auto8", "radau".
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Explicit => "explicit",
            Method::Rosenbrock => "rosenbrock",
            Method::Explicit8 => "explicit8",
            Method::Auto8 => "auto8",
            Method::Radau => "radau",
        }
    }

    /// Whether this stepper (or one it may switch to) stores order-7 dense output.
    fn uses_dop853(self) -> bool {
        matches!(self, Method::Explicit8 | Method::Auto8)
    }

    /// Whether the history needs 8 coefficient vectors per step (DOP853's order-7 or the
    /// Radau collocation polynomial of degree 5) instead of 5.
    fn wide_history(self) -> bool {
        self.uses_dop853() || self == Method::Radau
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// A method name that is none of [`Method::ALL`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownMethod(pub String);

impl std::fmt::Display for UnknownMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list: Vec<String> = Method::ALL.iter().map(|m| format!("\"{m}\"")).collect();
        write!(
            f,
            "unknown method `{}`: allowed are {}",
            self.0,
            list.join(", ")
        )
    }
}

impl std::error::Error for UnknownMethod {}

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, UnknownMethod> {
        Method::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

/// Numerical options, with documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-9).
    pub atol: f64,
    /// Stepper (default [`Method::Radau`]).
    pub method: Method,
    /// Budget of accepted plus rejected steps (default 10 000 000).
    pub max_steps: u64,
    /// Initial step size; `None` chooses one (Hairer's `hinit`).
    pub h_init: Option<f64>,
    /// Largest step (default ∞; except with Radau, steps are also limited to the smallest
    /// delay).
    pub h_max: f64,
    /// How far back the history must reach (default 0 = the largest delay). Set it to the
    /// largest delay that any later [`Integrator::set_system`] will bring.
    pub history_span: f64,
    /// The right-hand side depends on `t` explicitly (default `false`): Rodas4 then adds a
    /// difference quotient in `t` to `∂f/∂t` (one more evaluation per step).
    pub explicit_time: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            method: Method::default(),
            max_steps: 10_000_000,
            h_init: None,
            h_max: f64::INFINITY,
            history_span: 0.0,
            explicit_time: false,
        }
    }
}

/// Work statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// LU factorisations (Radau: one per trial for all its blocks, LU or explicit inverses).
    pub lu_decompositions: u64,
    /// Accepted Dormand–Prince steps.
    pub explicit_steps: u64,
    /// Accepted Rodas4 steps.
    pub rosenbrock_steps: u64,
    /// Accepted DOP853 steps.
    pub explicit8_steps: u64,
    /// Accepted Radau IIA steps.
    pub radau_steps: u64,
    /// Switches between the two methods.
    pub switches: u64,
    /// Trial steps shortened to end just past a zero of the system's switching function
    /// (a kink of the right-hand side, [`DelaySystem::switching`]; Radau, and Dormand–Prince
    /// and DOP853 as [`Method::Explicit`] and [`Method::Explicit8`]).
    pub kinks: u64,
}

impl Stats {
    /// Which methods ran: `"explicit"` (Dormand–Prince), `"explicit8"` (DOP853),
    /// `"rosenbrock"`, `"radau"`, combinations joined by `+` (e.g. `"explicit+rosenbrock"`), or
    /// `"none"`.
    pub fn methods_used(&self) -> &'static str {
        if self.radau_steps > 0 {
            // Radau never switches
            return "radau";
        }
        match (
            self.explicit_steps > 0,
            self.explicit8_steps > 0,
            self.rosenbrock_steps > 0,
        ) {
            (true, false, true) => "explicit+rosenbrock",
            (true, false, false) => "explicit",
            (false, false, true) => "rosenbrock",
            (false, true, false) => "explicit8",
            (false, true, true) => "explicit8+rosenbrock",
            (true, true, false) => "explicit+explicit8",
            (true, true, true) => "explicit+explicit8+rosenbrock",
            (false, false, false) => "none",
        }
    }
}

/// One accepted step `[t_prev, t]`, with its dense output, handed to observers.
pub struct StepView<'a> {
    /// Start of the step.
    pub t_prev: f64,
    /// End of the step.
    pub t: f64,
    /// State at `t`.
    pub y: &'a [f64],
    /// The method that made the step.
    pub method: Method,
    coef: &'a [f64],
}

impl StepView<'_> {
    /// State dimension.
    pub fn dim(&self) -> usize {
        self.y.len()
    }

    /// Component `i` of the dense output at `s ∈ [t_prev, t]`.
    #[inline]
    pub fn value(&self, s: f64, i: usize) -> f64 {
        let theta = (s - self.t_prev) / (self.t - self.t_prev);
        dense_value(self.coef, self.y.len(), i, theta)
    }

    /// The dense output at `s ∈ [t_prev, t]` into `out`.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value(s, i);
        }
    }

    /// Monomial coefficients `[a0, …, a7]` of component `i` of the dense output in
    /// `θ = (s − t_prev)/(t − t_prev)`: `x_i = a0 + a1 θ + … + a7 θ⁷` (degree 4 for
    /// Dormand–Prince and Rodas4, whose higher coefficients are zero, 7 for DOP853).
    #[inline]
    pub fn poly(&self, i: usize) -> [f64; 8] {
        crate::history::dense_monomials(self.coef, self.y.len(), i)
    }

    /// Component `i` of the derivative of the dense output at `s`.
    #[inline]
    pub fn slope(&self, s: f64, i: usize) -> f64 {
        let h = self.t - self.t_prev;
        crate::history::dense_slope(self.coef, self.y.len(), i, (s - self.t_prev) / h) / h
    }
}

/// All sums `Σ n_k τ_k` with `1 ≤ Σ n_k ≤ order`, sorted and deduplicated.
pub(crate) fn delay_combinations(delays: &[f64], order: usize) -> Vec<f64> {
    let mut level = vec![0.0];
    let mut out = Vec::new();
    for _ in 0..order {
        let mut next = Vec::new();
        for &s in &level {
            for &tau in delays {
                next.push(s + tau);
            }
        }
        next.sort_by(f64::total_cmp);
        next.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * b.abs().max(1.0));
        out.extend_from_slice(&next);
        level = next;
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * b.abs().max(1.0));
    out
}

/// How a trial step ended.
#[derive(PartialEq, Eq)]
enum Trial {
    Accepted,
    Rejected,
    /// Shortened before any work (Radau: a kink predicted inside): retry, not a rejection.
    Shortened,
    NotFinite,
}

/// A DDE integrator that can be advanced piecewise and given a new system at a switch time.
///
/// ```
/// use integrator::{InitialFunction, Integrator, Options};
/// use dde::{LinearDde, Matrix, Status};
/// // x' = −x(t − 1), x = 1 on [−1, 0]; on [0, 1] the exact solution is 1 − t.
/// let sys = LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-1.0]]))]).unwrap();
/// let mut it = Integrator::new(sys, 0.0, InitialFunction::Constant(vec![1.0]), Options::default());
/// assert_eq!(it.advance_to(1.0, &mut |_| {}), Status::Ok);
/// assert!((it.state()[0] - 0.0).abs() < 1e-12);
/// ```
pub struct Integrator<S: DelaySystem> {
    sys: S,
    opts: Options,
    d: usize,
    delays: Vec<f64>,
    /// Indices of the components that enter delayed.
    delayed_idx: Vec<usize>,
    tau_min: f64,
    span: f64,
    t: f64,
    y: Vec<f64>,
    f: Vec<f64>,
    f_valid: bool,
    h: f64,
    history: History,
    breakpoints: Vec<f64>,
    bp_next: usize,
    mode: Method,
    status: Status,
    stats: Stats,
    // controller state
    /// `max(err, 1e-4)^β` of the last accepted explicit step: the memory of the PI
    /// controller of Dormand–Prince and DOP853 (`facold^β` in `dopri5`).
    err_prev_beta: f64,
    /// The last trial step was rejected (the next accepted step may not grow).
    last_rejected: bool,
    /// No Rodas4 step accepted since the start or the last switch: the predictive controller
    /// has nothing to predict from.
    rodas_first_step: bool,
    /// Size of the last accepted Rodas4 step.
    rodas_h_prev: f64,
    /// `max(err, 1e-2)` of the last accepted Rodas4 step.
    rodas_err_prev: f64,
    /// Accepted explicit steps in a row judged stiff by the stiffness test.
    stiff_steps: u32,
    /// Accepted explicit steps judged non-stiff since the last stiff one.
    nonstiff_steps: u32,
    /// Rodas4 steps in a row inside the explicit method's stability interval.
    calm_steps: u32,
    // scratch
    /// Stage vectors, `k[j d .. (j + 1) d]` (Dormand–Prince `k_j`, Rodas4 `g_j`).
    k: Vec<f64>,
    ytmp: Vec<f64>,
    y1: Vec<f64>,
    xd: Vec<f64>,
    hist_tmp: Vec<f64>,
    dense: Vec<f64>,
    jx: Vec<f64>,
    jd: Vec<f64>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    dfdt: Vec<f64>,
    /// Radau IIA state (only with [`Method::Radau`]).
    radau: Option<Box<RadauState>>,
    /// `h` was set to end a step exactly at a point (just past a kink): not to be stretched.
    h_exact: bool,
    /// The step size the controller proposed before an explicit step was shortened to land on
    /// a kink (0: none; Radau keeps its own).
    h_unshortened: f64,
}

impl<S: DelaySystem> Integrator<S> {
    /// Start at `t0` from the initial function `initial` (the state is `φ(t0)`).
    pub fn new(sys: S, t0: f64, initial: InitialFunction, opts: Options) -> Self {
        let d = sys.dim();
        let mut y = vec![0.0; d];
        initial.eval(t0, &mut y);
        let mode = match opts.method {
            Method::Rosenbrock => Method::Rosenbrock,
            Method::Radau => Method::Radau,
            Method::Explicit8 | Method::Auto8 => Method::Explicit8,
            _ => Method::Explicit,
        };
        // coefficient vectors per step of the dense output / history
        let w = if opts.method.wide_history() { 8 } else { 5 };
        let mut it = Self {
            d,
            delays: Vec::new(),
            delayed_idx: Vec::new(),
            tau_min: f64::INFINITY,
            span: 0.0,
            t: t0,
            y,
            f: vec![0.0; d],
            f_valid: false,
            h: opts.h_init.unwrap_or(0.0),
            history: History::new(d, w, t0, initial),
            breakpoints: Vec::new(),
            bp_next: 0,
            mode,
            status: Status::Ok,
            stats: Stats::default(),
            err_prev_beta: 1e-4f64.powf(0.04),
            last_rejected: false,
            rodas_first_step: true,
            rodas_h_prev: 0.0,
            rodas_err_prev: 1.0,
            stiff_steps: 0,
            nonstiff_steps: 0,
            calm_steps: 0,
            k: vec![0.0; 16 * d],
            ytmp: vec![0.0; d],
            y1: vec![0.0; d],
            xd: Vec::new(),
            hist_tmp: vec![0.0; d],
            dense: vec![0.0; w * d],
            jx: vec![0.0; d * d],
            jd: Vec::new(),
            lu: vec![0.0; d * d],
            piv: vec![0; d],
            dfdt: vec![0.0; d],
            radau: (opts.method == Method::Radau).then(|| Box::new(RadauState::new(d, &opts))),
            h_exact: false,
            h_unshortened: 0.0,
            sys,
            opts,
        };
        if !it.y.iter().all(|v| v.is_finite()) {
            it.status = Status::NotFinite { t: t0 };
        }
        it.install_system_shape();
        it.add_discontinuity(t0);
        it
    }

    fn install_system_shape(&mut self) {
        let d = self.d;
        self.delays = self.sys.delays().to_vec();
        self.delayed_idx = (self.sys.delayed_components().iter().enumerate())
            .filter_map(|(j, &m)| m.then_some(j))
            .collect();
        self.tau_min = self.delays.iter().copied().fold(f64::INFINITY, f64::min);
        let tau_max = self.delays.iter().copied().fold(0.0, f64::max);
        self.span = self.span.max(tau_max).max(self.opts.history_span);
        self.xd = vec![0.0; self.delays.len() * d];
        self.jd = vec![0.0; self.delays.len() * d * d];
    }

    /// Replace the system from the current time on (a parameter switch). The switch time is a
    /// discontinuity of the derivative; it and its propagations by the new delays become
    /// breakpoints. The dimension must stay the same.
    pub fn set_system(&mut self, sys: S) {
        if sys.dim() != self.d {
            self.status = Status::NoConvergence {
                what: format!(
                    "set_system: dimension changed from {} to {}",
                    self.d,
                    sys.dim()
                ),
            };
            return;
        }
        self.sys = sys;
        self.install_system_shape();
        self.f_valid = false;
        self.stiff_steps = 0;
        self.nonstiff_steps = 0;
        self.rodas_first_step = true;
        self.h_unshortened = 0.0;
        if let Some(ra) = self.radau.as_mut() {
            ra.restart();
        }
        let t = self.t;
        self.add_discontinuity(t);
    }

    /// Declare a derivative discontinuity at `s` (e.g. of the initial function): `s` and its
    /// propagations `s + Σ n_k τ_k` (`Σ n_k ≤ 5`) become breakpoints.
    pub fn add_discontinuity(&mut self, s: f64) {
        let mut new: Vec<f64> = delay_combinations(&self.delays, 5)
            .into_iter()
            .map(|c| s + c)
            .collect();
        new.push(s);
        let t = self.t;
        let mut all: Vec<f64> = self.breakpoints[self.bp_next..]
            .iter()
            .copied()
            .chain(new)
            .filter(|&b| b > t)
            .collect();
        all.sort_by(f64::total_cmp);
        all.dedup_by(|a, b| (*a - *b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0));
        self.breakpoints = all;
        self.bp_next = 0;
    }

    /// The system in use.
    pub fn system(&self) -> &S {
        &self.sys
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The status so far (a failure is sticky: later calls do nothing).
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// Work statistics so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The method currently stepping.
    pub fn current_method(&self) -> Method {
        self.mode
    }

    /// Number of steps held in the history ring buffer.
    pub fn history_len(&self) -> usize {
        self.history.len()
    }

    /// The solution at `s` in `[t − span, t]` (or the initial function before `t0`).
    pub fn history_at(&mut self, s: f64, out: &mut [f64]) {
        self.history.eval(s, out);
    }

    /// Samples of the history over `[t − back, t]`: per step the nodes θ = 0, ¼, ½, ¾, plus the
    /// final point (quartic interpolation through each group of five reproduces the dense
    /// output). Times are absolute.
    pub fn history_samples(&self, back: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
        self.history.samples(self.t - back)
    }

    /// The delayed states `x(s − τ_k)` into `xd`: only the components that enter delayed are
    /// written, the others stay zero.
    #[inline]
    fn delayed_at(&mut self, s: f64) {
        if let ([tau], [j]) = (&self.delays[..], &self.delayed_idx[..]) {
            // one delay, one delayed component (LuGre: x(t − t1)): a single look-up
            let (tau, j) = (*tau, *j);
            self.xd[j] = self.history.component(s - tau, j);
            return;
        }
        let d = self.d;
        for (tau, xd) in self.delays.iter().zip(self.xd.chunks_exact_mut(d)) {
            self.history.eval_components(s - tau, &self.delayed_idx, xd);
        }
    }

    #[inline]
    fn eval_rhs(&mut self, s: f64, which: Vec2) {
        self.delayed_at(s);
        self.stats.rhs_evals += 1;
        let d = self.d;
        let (x, out) = match which {
            Vec2::YtoF => (&self.y[..], &mut self.f[..]),
            Vec2::TmpToK(i) => (&self.ytmp[..], &mut self.k[i * d..(i + 1) * d]),
            Vec2::Y1ToK(i) => (&self.y1[..], &mut self.k[i * d..(i + 1) * d]),
        };
        self.sys.rhs(s, x, &self.xd, out);
    }

    fn weighted_norm(&self, e: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.d {
            let sc = self.opts.atol + self.opts.rtol * self.y[i].abs().max(self.y1[i].abs());
            let r = e[i] / sc;
            s += r * r;
        }
        (s / self.d as f64).sqrt()
    }

    fn initial_step(&mut self) -> f64 {
        let d = self.d;
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..d {
            let sc = self.opts.atol + self.opts.rtol * self.y[i].abs();
            dnf += (self.f[i] / sc).powi(2);
            dny += (self.y[i] / sc).powi(2);
        }
        let cap = self.opts.h_max.min(self.tau_min);
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(cap);
        for i in 0..d {
            self.ytmp[i] = self.y[i] + h * self.f[i];
        }
        let s = self.t + h;
        self.eval_rhs(s, Vec2::TmpToK(1));
        let mut der2 = 0.0;
        for i in 0..d {
            let sc = self.opts.atol + self.opts.rtol * self.y[i].abs();
            der2 += ((self.k[d + i] - self.f[i]) / sc).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(cap)
    }

    /// Integrate up to `t_end` exactly, calling `observer` after every accepted step.
    /// Returns the status (also kept in [`Integrator::status`]).
    pub fn advance_to(&mut self, t_end: f64, observer: &mut dyn FnMut(&StepView)) -> Status {
        if !self.status.is_ok() {
            return self.status.clone();
        }
        if !t_end.is_finite() {
            self.status = Status::NoConvergence {
                what: format!("advance_to: end time {t_end} is not finite"),
            };
            return self.status.clone();
        }
        if !self.f_valid {
            let t = self.t;
            self.eval_rhs(t, Vec2::YtoF);
            if !self.f.iter().all(|v| v.is_finite()) {
                self.status = Status::NotFinite { t };
                return self.status.clone();
            }
            self.f_valid = true;
        }
        if self.h.is_nan() || self.h <= 0.0 {
            self.h = self.initial_step();
        }
        let mut nonfinite_streak = false;
        while self.t < t_end {
            if self.stats.steps + self.stats.rejected >= self.opts.max_steps {
                self.status = Status::MaxSteps {
                    t: self.t,
                    max_steps: self.opts.max_steps,
                };
                break;
            }
            // breakpoints closer than the smallest resolvable step count as reached
            let hmin = 16.0 * f64::EPSILON * self.t.abs().max(1.0);
            while self.bp_next < self.breakpoints.len()
                && self.breakpoints[self.bp_next] <= self.t + hmin
            {
                self.bp_next += 1;
            }
            if t_end - self.t <= hmin {
                self.t = t_end;
                break;
            }
            let mut stop = t_end;
            if let Some(&b) = self.breakpoints.get(self.bp_next) {
                stop = stop.min(b);
            }
            // steps are limited to the smallest delay (stages never reach into the unknown
            // part of the solution), except Radau's, whose stages take such delayed values
            // from their own collocation polynomial
            let cap = if self.mode == Method::Radau {
                self.opts.h_max
            } else {
                self.opts.h_max.min(self.tau_min)
            };
            let mut h = self.h.min(cap);
            let rem = stop - self.t;
            // a step size set to land on a kink is exact: stretching it to a stop within 10 %
            // would put the kink back inside the step (and repeat the same trial forever)
            let hit = if std::mem::take(&mut self.h_exact) {
                rem <= h
            } else {
                rem <= 1.1 * h && rem <= cap
            };
            if hit {
                h = rem;
            }
            if h < hmin || !h.is_finite() {
                self.status = if nonfinite_streak {
                    Status::NotFinite { t: self.t }
                } else {
                    Status::StepTooSmall { t: self.t, h }
                };
                break;
            }
            // Rodas4 for small dimensions with the dimension fixed at compile time (unrolled
            // LU and solves), `0` is the generic one. (Dormand–Prince specialised the same way,
            // with stack arrays, was measured 17 % slower than the generic code: not done.)
            let trial = match (self.mode, self.d) {
                (Method::Rosenbrock, 2) => self.rosenbrock_step::<2>(h),
                (Method::Rosenbrock, 3) => self.rosenbrock_step::<3>(h),
                (Method::Rosenbrock, _) => self.rosenbrock_step::<0>(h),
                (Method::Explicit8, _) => self.dop853_step(h),
                (Method::Radau, _) => self.radau_step(h),
                _ => self.dopri_step(h),
            };
            // the explicit methods land on kinks too (Radau does inside its trial): an
            // accepted trial across which the switching function changes sign is redone,
            // ending just past the zero. Not Rodas4 (it did not reduce its error) nor the
            // explicit phases of `Auto` / `Auto8` (10–12 % more evaluations over the sweep
            // ranges, at no better error): docs/perf/integrator.md.
            let explicit = matches!(self.opts.method, Method::Explicit | Method::Explicit8);
            let trial = if trial == Trial::Accepted && explicit {
                if let Some(b) = self.kink_in_trial(h) {
                    self.stats.kinks += 1;
                    self.h_unshortened = self.h_unshortened.max(self.h);
                    self.h = b * h;
                    self.h_exact = true;
                    Trial::Rejected
                } else {
                    if self.h_unshortened > h {
                        self.h = self.h.max(self.h_unshortened.min(8.0 * self.h));
                    }
                    self.h_unshortened = 0.0;
                    trial
                }
            } else {
                trial
            };
            match trial {
                Trial::Accepted => {
                    nonfinite_streak = false;
                    let t_prev = self.t;
                    let t_new = if hit { stop } else { self.t + h };
                    self.history
                        .push(t_prev, t_new - t_prev, &self.dense, self.span);
                    std::mem::swap(&mut self.y, &mut self.y1);
                    self.t = t_new;
                    self.stats.steps += 1;
                    let view = StepView {
                        t_prev,
                        t: t_new,
                        y: &self.y,
                        method: self.mode,
                        coef: &self.dense,
                    };
                    observer(&view);
                    if self.mode == Method::Rosenbrock {
                        self.stats.rosenbrock_steps += 1;
                        // FSAL for Rodas4: f at the new point.
                        let t = self.t;
                        self.eval_rhs(t, Vec2::YtoF);
                        self.maybe_leave_rosenbrock();
                    } else if self.mode == Method::Radau {
                        self.stats.radau_steps += 1;
                        // f at the new point (the error estimate of the next step needs it)
                        let t = self.t;
                        self.eval_rhs(t, Vec2::YtoF);
                    } else if self.mode == Method::Explicit8 {
                        self.stats.explicit8_steps += 1;
                        let d = self.d;
                        self.f.copy_from_slice(&self.k[12 * d..13 * d]);
                    } else {
                        self.stats.explicit_steps += 1;
                        let d = self.d;
                        self.f.copy_from_slice(&self.k[6 * d..7 * d]);
                    }
                    self.f_valid = true;
                    if !self.f.iter().all(|v| v.is_finite()) {
                        self.status = Status::NotFinite { t: self.t };
                        break;
                    }
                }
                Trial::Rejected => {
                    nonfinite_streak = false;
                    self.stats.rejected += 1;
                }
                Trial::Shortened => {}
                Trial::NotFinite => {
                    nonfinite_streak = true;
                    self.stats.rejected += 1;
                    self.h = h * 0.1;
                    self.last_rejected = true;
                }
            }
        }
        self.status.clone()
    }

    /// Where the switching function changes sign between the ends of the trial step (`y` at
    /// `t`, `y1` at `t + h`), bracketed to 1e-14 of the step by ITP on its dense output:
    /// the fraction just past the zero, or `None` (no change, or within 1e-4 of either end).
    fn kink_in_trial(&mut self, h: f64) -> Option<f64> {
        let t = self.t;
        let s0 = self.sys.switching(t, &self.y)?;
        let s1 = self.sys.switching(t + h, &self.y1)?;
        if s0 * s1 >= 0.0 {
            return None;
        }
        let (lo, hi) = ((0.0, s0), (1.0, s1));
        kink_fraction(
            &self.sys,
            &self.dense,
            (0.0, 1.0),
            t,
            h,
            lo,
            hi,
            &mut self.ytmp,
        )
    }
}

/// The zero of the switching function between the fractions `lo.0 < hi.0` of the step
/// `[t, t + h]` (with its values `lo.1`, `hi.1` of opposite signs there), the state at the
/// fraction `m` being the polynomial `dense` at `θ = off + m·scale` (`(0, 1)`: the step's own;
/// `(1, h/h_prev)`: the previous step's, extrapolated): bracketed to 1e-14 of the step by
/// [`crate::root::itp`], the fraction just past it, or `None` if it lies within 1e-4 of
/// either end. Such a kink changes the step's polynomial by `O((1e-4 h)²)`, not worth a
/// step, and one at the very start is the one the last step landed on.
#[allow(clippy::too_many_arguments)]
fn kink_fraction<S: DelaySystem>(
    sys: &S,
    dense: &[f64],
    (off, scale): (f64, f64),
    t: f64,
    h: f64,
    lo: (f64, f64),
    hi: (f64, f64),
    ytmp: &mut [f64],
) -> Option<f64> {
    let d = ytmp.len();
    let switching_at = |m: f64| {
        for q in 0..d {
            ytmp[q] = dense_value(dense, d, q, off + m * scale);
        }
        sys.switching(t + m * h, ytmp)
    };
    let (_, b) = crate::root::itp(switching_at, lo, hi, 1e-14)?;
    let tiny = 64.0 * f64::EPSILON * t.abs().max(1.0);
    (b * h > tiny && (1e-4..=1.0 - 1e-4).contains(&b)).then_some(b)
}

/// `ln(1e-4)`, the floor of `ln err` in the PI controller's memory (`dopri5`).
const LN_1E_4: f64 = -9.210_340_371_976_182;

/// Which vectors `eval_rhs` reads and writes.
#[derive(Clone, Copy)]
enum Vec2 {
    YtoF,
    TmpToK(usize),
    Y1ToK(usize),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_of_one_delay_are_its_multiples() {
        let c = delay_combinations(&[0.75], 5);
        assert_eq!(c.len(), 5);
        for (k, v) in c.iter().enumerate() {
            assert!((v - 0.75 * (k + 1) as f64).abs() < 1e-14);
        }
    }

    #[test]
    fn combinations_of_two_delays() {
        // sums n1 + 2 n2 with 1 ≤ n1 + n2 ≤ 2: 1, 2, 3, 4 (2 = 1+1 = 2·1 once)
        let c = delay_combinations(&[1.0, 2.0], 2);
        assert_eq!(c, vec![1.0, 2.0, 3.0, 4.0]);
    }
}
