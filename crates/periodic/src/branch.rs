//! Newton correction of one periodic solution and pseudo-arclength continuation of a branch:
//! tangent predictor, Newton corrector (relative tolerance on the step and on the residual;
//! one factorisation per point, chord steps from it), step control from the distance between
//! the prediction and the corrected point and from the angle between successive tangents,
//! halving on failure; Floquet multipliers at every point; folds, period doublings, tori and the arrival
//! at a Hopf point detected between points, folds and period doublings refined as roots of
//! test functions along the branch (the parameter component of the exact tangent; the real
//! multiplier nearest −1) by the Illinois method in the arclength.

use crate::colloc::{AssembleError, Entry, Layout, Scratch, assemble, phase_row};
use crate::floquet::{Floquet, from_entries};
use crate::linalg::SparseSolver;
use crate::mesh::Mesh;
use crate::problem::Problem;
use crate::{Options, PeriodicError};
use num_complex::Complex64;

/// A periodic solution: profile on `[0, 1]` (time scaled by the period), period, parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Orbit {
    /// The mesh and degree.
    pub mesh: Mesh,
    /// Node values, node-major (`profile[g·d + c]`).
    pub profile: Vec<f64>,
    /// State dimension `d`.
    pub dim: usize,
    /// The period `T`.
    pub period: f64,
    /// The parameter `p`.
    pub param: f64,
}

impl Orbit {
    /// The state at scaled time `s ∈ [0, 1]`.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        self.mesh.eval(&self.profile, self.dim, s, out);
    }

    /// `(min, max)` of component `c` over the period.
    pub fn extrema(&self, c: usize) -> (f64, f64) {
        self.mesh.extrema(&self.profile, self.dim, c)
    }

    /// Half the peak-to-peak range of component `c`.
    pub fn amplitude(&self, c: usize) -> f64 {
        let (lo, hi) = self.extrema(c);
        0.5 * (hi - lo)
    }

    /// The largest half range over all components (the size of the orbit used to detect the
    /// arrival at a Hopf point).
    pub fn size(&self) -> f64 {
        (0..self.dim).map(|c| self.amplitude(c)).fold(0.0, f64::max)
    }

    pub(crate) fn to_vec(&self) -> Vec<f64> {
        let mut y = self.profile.clone();
        y.push(self.period);
        y.push(self.param);
        y
    }

    pub(crate) fn with(&self, y: &[f64]) -> Self {
        // from the mesh, not the profile: the template's mesh may have gained intervals
        let n = self.mesh.nodes() * self.dim;
        Self {
            mesh: self.mesh.clone(),
            profile: y[..n].to_vec(),
            dim: self.dim,
            period: y[n],
            param: y[n + 1],
        }
    }
}

/// Kinds of special points along a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecialKind {
    /// Turning point in the parameter (a real multiplier through +1).
    Fold,
    /// A real multiplier through −1.
    PeriodDoubling,
    /// A complex pair of multipliers through the unit circle (Neimark–Sacker).
    Torus,
    /// The amplitude tends to zero: the branch arrives at a Hopf point of an equilibrium.
    Hopf,
}

impl SpecialKind {
    /// `fold`, `period_doubling`, `torus`, `hopf`.
    pub fn as_str(self) -> &'static str {
        match self {
            SpecialKind::Fold => "fold",
            SpecialKind::PeriodDoubling => "period_doubling",
            SpecialKind::Torus => "torus",
            SpecialKind::Hopf => "hopf",
        }
    }
}

/// One special point, refined where the method allows it.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecialPoint {
    /// What it is.
    pub kind: SpecialKind,
    /// It lies between branch points `after` and `after + 1` (for a Hopf arrival: beyond the
    /// last point).
    pub after: usize,
    /// The refined (or, for a Hopf arrival, extrapolated) parameter value.
    pub param: f64,
    /// The period there.
    pub period: f64,
    /// The orbit there (`None` for a Hopf arrival).
    pub orbit: Option<Orbit>,
    /// The critical multiplier (`+1`, `−1`, a complex pair member; `0` when not computed).
    pub multiplier: Complex64,
    /// Whether the location was refined to tolerance (`false`: detected and bracketed only,
    /// or extrapolated).
    pub refined: bool,
    /// The test-function value at the returned point (fold: the parameter component of the unit
    /// tangent; period doubling: `μ + 1`).
    pub residual: f64,
}

/// Why a branch ended.
#[derive(Clone, Debug, PartialEq)]
pub enum EndReason {
    /// The next point would leave the parameter range.
    LeftRange {
        /// The parameter of the first point outside.
        param: f64,
    },
    /// A Hopf point of the equilibrium: the amplitude fell below [`Options::hopf_amplitude`],
    /// or the branch passed through zero amplitude (a turn across which the orbit reverses).
    Hopf {
        /// The extrapolated parameter of the Hopf point.
        param: f64,
    },
    /// [`Options::max_points`] points were computed.
    MaxPoints,
    /// The step fell below [`Options::step_min`] without a converged point.
    StepTooSmall {
        /// The last step tried.
        step: f64,
        /// What failed at that step.
        why: String,
    },
}

impl EndReason {
    /// `left_range`, `hopf`, `max_points`, `step_too_small`.
    pub fn class(&self) -> &'static str {
        match self {
            EndReason::LeftRange { .. } => "left_range",
            EndReason::Hopf { .. } => "hopf",
            EndReason::MaxPoints => "max_points",
            EndReason::StepTooSmall { .. } => "step_too_small",
        }
    }
}

/// One point of a branch.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchPoint {
    /// The periodic solution.
    pub orbit: Orbit,
    /// Parameter component of the unit tangent (in the weighted norm of the continuation);
    /// its sign changes at folds.
    pub tangent_param: f64,
    /// Newton iterations used.
    pub newton_iterations: usize,
    /// Floquet multipliers (when [`Options::multipliers`] is set and they could be computed).
    pub floquet: Option<Floquet>,
    /// A special point detected between the previous point and this one.
    pub special: Option<SpecialKind>,
}

/// Work statistics of a branch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Newton iterations (each one assembly and one sparse LU).
    pub newton_iterations: usize,
    /// Rejected steps (failed Newton or too large a tangent angle).
    pub rejected_steps: usize,
    /// Symbolic factorisations (the pattern changes when a delayed point changes interval).
    pub symbolic_factorisations: usize,
    /// Newton corrections done while refining special points.
    pub refinement_corrections: usize,
    /// Mesh adaptations (equidistributions).
    pub mesh_adaptations: usize,
    /// Raises of the number of intervals ([`Options::mesh_tol`]).
    pub mesh_refinements: usize,
}

/// A computed branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// The points in branch order.
    pub points: Vec<BranchPoint>,
    /// The special points.
    pub special: Vec<SpecialPoint>,
    /// Why the branch ended.
    pub end: EndReason,
    /// Work statistics.
    pub stats: Stats,
}

/// The result of correcting one orbit at a fixed parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Corrected {
    /// The corrected orbit.
    pub orbit: Orbit,
    /// Newton iterations.
    pub iterations: usize,
    /// Final residual (max norm).
    pub residual: f64,
}

/// The Hopf point a branch starts from.
#[derive(Clone, Debug, PartialEq)]
pub struct HopfStart {
    /// The equilibrium `x*` at the Hopf point.
    pub equilibrium: Vec<f64>,
    /// The parameter value of the Hopf point.
    pub param: f64,
    /// The Hopf frequency `ω > 0`.
    pub omega: f64,
    /// The critical eigenvector `q` (`Δ(iω) q = 0`).
    pub q: Vec<Complex64>,
    /// The amplitude `ε` of the first guess `x* + ε Re(q e^{2πis})` (relative to `q`; from
    /// `l1` when known).
    pub amplitude: f64,
}

pub(crate) enum Extra<'a> {
    /// `⟨W v, y − y0⟩ = 0`
    Arclength { wv: &'a [f64], y0: &'a [f64] },
    /// `p = p0`
    FixParam(f64),
}

/// The Newton machinery for one mesh.
pub(crate) struct Corrector<'p, P: Problem + ?Sized> {
    prob: &'p P,
    pub mesh: Mesh,
    pub lay: Layout,
    scratch: Scratch,
    entries: Vec<Entry>,
    /// the point (and mesh) of `entries`, so that the multipliers at the point just corrected
    /// reuse its Jacobian
    entries_at: Option<(Vec<f64>, Mesh)>,
    pub triplets: Vec<(u32, u32, f64)>,
    res: Vec<f64>,
    pub solver: SparseSolver,
    pub tol: f64,
    pub max_newton: usize,
    /// weights of the continuation inner product
    pub w: Vec<f64>,
    pub iterations: usize,
}

impl<'p, P: Problem + ?Sized> Corrector<'p, P> {
    pub fn new(prob: &'p P, mesh: Mesh, opts: &Options) -> Self {
        let d = prob.dim();
        let lay = Layout::new(&mesh, d);
        let nodes = mesh.nodes() as f64;
        let mut w = vec![1.0 / nodes; lay.n_profile];
        w.push(1.0);
        w.push(1.0);
        Self {
            prob,
            scratch: Scratch::new(d, prob.n_delays(), mesh.degree()),
            mesh,
            lay,
            entries: Vec::new(),
            entries_at: None,
            triplets: Vec::new(),
            res: vec![0.0; lay.n_profile],
            solver: SparseSolver::default(),
            tol: opts.tol,
            max_newton: opts.max_newton,
            w,
            iterations: 0,
        }
    }

    pub fn set_mesh(&mut self, mesh: Mesh) {
        self.mesh = mesh;
    }

    /// A mesh of another number of intervals: the layout, the residual and the weights of the
    /// inner product follow (the solver sees the new pattern at its next factorisation).
    pub fn set_layout(&mut self, mesh: Mesh) {
        let d = self.prob.dim();
        self.lay = Layout::new(&mesh, d);
        let nodes = mesh.nodes() as f64;
        self.w = vec![1.0 / nodes; self.lay.n_profile];
        self.w.push(1.0);
        self.w.push(1.0);
        self.res = vec![0.0; self.lay.n_profile];
        self.mesh = mesh;
    }

    pub fn dot_w(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.w)
            .map(|((a, b), w)| a * b * w)
            .sum()
    }

    pub fn normalise(&self, v: &mut [f64]) {
        let n = self.dot_w(v, v).sqrt();
        for x in v.iter_mut() {
            *x /= n;
        }
    }

    /// Assemble `F(y)` (all `n` rows) and, when `jac`, the triplets of `F'(y)`.
    pub fn system(
        &mut self,
        y: &[f64],
        prow: &[f64],
        pref: f64,
        extra: &Extra,
        jac: bool,
        full: &mut Vec<f64>,
    ) -> Result<(), PeriodicError> {
        let lay = self.lay;
        let np = lay.n_profile;
        assemble(
            self.prob,
            &self.mesh,
            &y[..np],
            y[lay.col_t()],
            y[lay.col_p()],
            &mut self.res,
            jac.then_some(&mut self.entries),
            &mut self.scratch,
        )
        .map_err(|e| match e {
            AssembleError::NotFinite => PeriodicError::NotFinite,
            AssembleError::BadPeriod => PeriodicError::NoConvergence {
                what: "the period left (0, ∞)".into(),
            },
        })?;
        self.note_entries(jac, y);
        full.clear();
        full.extend_from_slice(&self.res);
        let phase: f64 = prow.iter().zip(&y[..np]).map(|(a, b)| a * b).sum::<f64>() - pref;
        full.push(phase);
        match extra {
            Extra::Arclength { wv, y0 } => full.push(
                wv.iter()
                    .zip(y.iter().zip(y0.iter()))
                    .map(|(w, (a, b))| w * (a - b))
                    .sum(),
            ),
            Extra::FixParam(p0) => full.push(y[lay.col_p()] - p0),
        }
        if jac {
            // The two dense rows (phase, arclength) would make the column ordering of the
            // sparse LU see a dense AᵀA (fill-in to a dense factor). They are written as
            // chains of partial sums over the intervals instead, with auxiliary unknowns
            // a_i = a_{i−1} + Σ_{block i} row·u: every row is then sparse, and eliminating
            // the auxiliary unknowns gives back the original rows exactly.
            self.triplets.clear();
            self.triplets
                .extend(self.entries.iter().map(|e| (e.row, e.col, e.val)));
            let n = lay.n() as u32;
            let nl = self.mesh.intervals();
            let m = self.mesh.degree();
            let d = lay.d;
            let block = |col: usize| ((col / d) / m).min(nl - 1) as u32;
            let (a0, b0) = (n, n + nl as u32);
            let (ra, rb) = (n, n + nl as u32);
            for i in 0..nl as u32 {
                self.triplets.push((ra + i, a0 + i, 1.0));
                self.triplets.push((rb + i, b0 + i, 1.0));
                if i > 0 {
                    self.triplets.push((ra + i, a0 + i - 1, -1.0));
                    self.triplets.push((rb + i, b0 + i - 1, -1.0));
                }
            }
            for (g, v) in prow.iter().enumerate() {
                if *v != 0.0 {
                    self.triplets.push((ra + block(g), g as u32, -*v));
                }
            }
            let rp = np as u32;
            self.triplets.push((rp, a0 + nl as u32 - 1, 1.0));
            let re = rp + 1;
            match extra {
                Extra::Arclength { wv, .. } => {
                    for (g, v) in wv[..np].iter().enumerate() {
                        if *v != 0.0 {
                            self.triplets.push((rb + block(g), g as u32, -*v));
                        }
                    }
                    self.triplets.push((re, b0 + nl as u32 - 1, 1.0));
                    self.triplets
                        .push((re, lay.col_t() as u32, wv[lay.col_t()]));
                    self.triplets
                        .push((re, lay.col_p() as u32, wv[lay.col_p()]));
                }
                Extra::FixParam(_) => self.triplets.push((re, lay.col_p() as u32, 1.0)),
            }
        }
        Ok(())
    }

    /// Factorise the sparse system of the last [`Corrector::system`] with the Jacobian.
    pub fn factor(&mut self) -> Result<(), PeriodicError> {
        let na = self.n_aug();
        self.solver
            .factor(na, &self.triplets)
            .map_err(|_| PeriodicError::Singular)
    }

    /// Size of the sparse system: the unknowns plus the two chains of partial sums.
    pub fn n_aug(&self) -> usize {
        self.lay.n() + 2 * self.mesh.intervals()
    }

    /// Newton on `F(y) = 0` from `y`, the Jacobian factorised at the first `factorised`
    /// iterates only: later steps reuse the last factorisation (chord steps), and whenever
    /// such a step contracts by less than a factor 4 the Jacobian is factorised anew at the
    /// new iterate. A continuation step starts at a tangent prediction close enough for
    /// chord steps from its one factorisation (`factorised = 1`; the step control keeps the
    /// prediction error at [`Options::predictor_target`]); a correction from a guess
    /// factorises at its first two iterates. Returns the iterations and the final residual.
    ///
    /// Converged when the step is below [`Options::tol`] (relative) or when quadratic
    /// convergence (`δ_{k+1} ≈ δ_k³/δ_{k−1}²`, with `δ_k ≤ δ_{k−1}/10`) puts the next step a
    /// hundred times below it, and the residual at the new point is below it. The second case
    /// saves the step that would only confirm convergence; it is still counted in the
    /// returned iterations, not in the factorisation count `iterations`. The Jacobian at the
    /// final point is left in `triplets` for [`Corrector::tangent`].
    fn newton(
        &mut self,
        y: &mut [f64],
        prow: &[f64],
        pref: f64,
        extra: &Extra,
        factorised: usize,
    ) -> Result<(usize, f64), PeriodicError> {
        let n = self.lay.n();
        let na = self.n_aug();
        let mut full = Vec::with_capacity(n);
        let mut step = vec![0.0; na];
        let mut prev_step = f64::INFINITY;
        let mut lus = 0;
        // whether `full` (and `triplets`) are already those at `y`
        let mut have = false;
        let mut refactor = false;
        for it in 1..=self.max_newton {
            if lus < factorised || refactor {
                if !have {
                    self.system(y, prow, pref, extra, true, &mut full)?;
                }
                self.factor()?;
                self.iterations += 1;
                lus += 1;
            } else if !have {
                self.system(y, prow, pref, extra, false, &mut full)?;
            }
            // a step after the last planned factorisation (a chord step, or a Newton step after
            // a slow one)
            let late = !(lus <= factorised && (it <= factorised || refactor));
            refactor = false;
            have = false;
            step[n..].fill(0.0);
            for (s, f) in step.iter_mut().zip(&full) {
                *s = -f;
            }
            self.solver.solve_vec(&mut step);
            if step.iter().any(|v| !v.is_finite()) {
                return Err(PeriodicError::Singular);
            }
            for (a, s) in y.iter_mut().zip(&step) {
                *a += s;
            }
            let ymax = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let smax = step[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let tol = self.tol * (1.0 + ymax);
            let next = smax * (smax / prev_step).powi(2);
            let small = smax <= tol;
            let quadratic = smax <= 0.1 * prev_step && next <= 0.01 * tol;
            let slow = late && smax > 0.25 * prev_step;
            prev_step = smax;
            if small || quadratic {
                self.system(y, prow, pref, extra, true, &mut full)?;
                have = true;
                let r = full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if r <= tol {
                    return Ok((if small { it } else { it + 1 }, r));
                }
            }
            if smax > 1e6 * (1.0 + ymax) {
                break;
            }
            if slow {
                if !have {
                    self.system(y, prow, pref, extra, true, &mut full)?;
                    have = true;
                }
                refactor = true;
            }
        }
        Err(PeriodicError::NoConvergence {
            what: format!("Newton within {} iterations", self.max_newton),
        })
    }

    /// The unit tangent at the last point, oriented along `prev` (rows: `F'` and
    /// `⟨W prev, ·⟩ = 1`). The factorisation may be of the Jacobian at the start of the
    /// (chord) Newton iteration (see [`Corrector::newton`]); iterative refinement against the
    /// Jacobian at the point (`triplets`), until the correction falls below 1e-13 of the
    /// solution or stops contracting, makes the tangent that of the point.
    fn tangent(&self, prev: &[f64]) -> Result<Vec<f64>, PeriodicError> {
        let n = self.lay.n();
        let na = self.n_aug();
        let mut e = vec![0.0; na];
        e[n - 1] = 1.0;
        let mut v = e.clone();
        self.solver.solve_vec(&mut v);
        let mut r = vec![0.0; na];
        let mut last = f64::INFINITY;
        for _ in 0..12 {
            r.copy_from_slice(&e);
            for &(i, j, a) in &self.triplets {
                r[i as usize] -= a * v[j as usize];
            }
            self.solver.solve_vec(&mut r);
            for (x, d) in v.iter_mut().zip(&r) {
                *x += d;
            }
            let dmax = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if !(dmax > 1e-13 * vmax && dmax < 0.5 * last) {
                break;
            }
            last = dmax;
        }
        v.truncate(n);
        if v.iter().any(|x| !x.is_finite()) {
            return Err(PeriodicError::Singular);
        }
        self.normalise(&mut v);
        if self.dot_w(&v, prev) < 0.0 {
            for x in v.iter_mut() {
                *x = -*x;
            }
        }
        Ok(v)
    }

    pub fn weighted(&self, v: &[f64]) -> Vec<f64> {
        v.iter().zip(&self.w).map(|(a, w)| a * w).collect()
    }

    /// After an assembly at `y` (with the Jacobian when `jac`): remember where `entries` are.
    fn note_entries(&mut self, jac: bool, y: &[f64]) {
        if !jac {
            return;
        }
        match &mut self.entries_at {
            Some((v, mesh)) => {
                v.clear();
                v.extend_from_slice(y);
                if *mesh != self.mesh {
                    *mesh = self.mesh.clone();
                }
            }
            None => self.entries_at = Some((y.to_vec(), self.mesh.clone())),
        }
    }

    /// Floquet multipliers at `y` (the Jacobian with wrap counts: the last assembled one when
    /// it is at `y` on the current mesh, else assembled here).
    pub fn floquet(&mut self, y: &[f64]) -> Option<Floquet> {
        let lay = self.lay;
        let np = lay.n_profile;
        if let Some((v, mesh)) = &self.entries_at
            && v.as_slice() == y
            && *mesh == self.mesh
        {
            return from_entries(&self.mesh, lay.d, &self.entries);
        }
        self.entries_at = None;
        assemble(
            self.prob,
            &self.mesh,
            &y[..np],
            y[lay.col_t()],
            y[lay.col_p()],
            &mut self.res,
            Some(&mut self.entries),
            &mut self.scratch,
        )
        .ok()?;
        from_entries(&self.mesh, lay.d, &self.entries)
    }

    pub fn phase(&self, reference: &[f64]) -> (Vec<f64>, f64) {
        let np = self.lay.n_profile;
        let prow = phase_row(&self.mesh, self.lay.d, &reference[..np]);
        let pref = prow.iter().zip(&reference[..np]).map(|(a, b)| a * b).sum();
        (prow, pref)
    }

    /// Correct the prediction `y0 + s v` (arclength condition along `v`, phase against `base`),
    /// returning the point, its tangent and the Newton count.
    fn step(
        &mut self,
        base: &[f64],
        v: &[f64],
        s: f64,
    ) -> Result<(Vec<f64>, Vec<f64>, usize), PeriodicError> {
        self.step_with(base, v, s, 1)
    }

    /// [`Corrector::step`] with the Jacobian factorised at the first `factorised` Newton
    /// iterates.
    fn step_with(
        &mut self,
        base: &[f64],
        v: &[f64],
        s: f64,
        factorised: usize,
    ) -> Result<(Vec<f64>, Vec<f64>, usize), PeriodicError> {
        let ypred: Vec<f64> = base.iter().zip(v).map(|(a, b)| a + s * b).collect();
        let wv = self.weighted(v);
        let (prow, pref) = self.phase(base);
        let mut y = ypred.clone();
        let (it, _) = self.newton(
            &mut y,
            &prow,
            pref,
            &Extra::Arclength {
                wv: &wv,
                y0: &ypred,
            },
            factorised,
        )?;
        let t = self.tangent(v)?;
        Ok((y, t, it))
    }
}

pub(crate) fn check_options(opts: &Options) -> Result<(), PeriodicError> {
    let bad = |name: &'static str, value: f64, allowed: &'static str| {
        Err(PeriodicError::InvalidOption {
            name,
            value,
            allowed,
        })
    };
    if opts.degree == 0 || opts.degree > 12 {
        return bad("degree", opts.degree as f64, "an integer in 1..=12");
    }
    if opts.intervals < 2 {
        return bad("intervals", opts.intervals as f64, "an integer >= 2");
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0 && opts.tol < 1.0) {
        return bad("tol", opts.tol, "in (0, 1)");
    }
    if opts.max_newton == 0 {
        return bad("max_newton", 0.0, ">= 1");
    }
    if !(opts.step_min.is_finite() && opts.step_min > 0.0) {
        return bad("step_min", opts.step_min, "finite and > 0");
    }
    if !(opts.step_max.is_finite() && opts.step_max >= opts.step_min) {
        return bad("step_max", opts.step_max, "finite and >= step_min");
    }
    if !(opts.step.is_finite() && opts.step >= opts.step_min && opts.step <= opts.step_max) {
        return bad("step", opts.step, "in [step_min, step_max]");
    }
    if !(opts.predictor_target.is_finite() && opts.predictor_target > 0.0) {
        return bad("predictor_target", opts.predictor_target, "finite and > 0");
    }
    if !(opts.max_angle.is_finite() && opts.max_angle > 0.0) {
        return bad("max_angle", opts.max_angle, "finite and > 0");
    }
    let (a, b) = opts.range;
    if !(a.is_finite() && b.is_finite() && a < b) {
        return bad("range", b - a, "finite with range.0 < range.1");
    }
    if !(opts.hopf_amplitude.is_finite() && opts.hopf_amplitude >= 0.0) {
        return bad("hopf_amplitude", opts.hopf_amplitude, "finite and >= 0");
    }
    if !(opts.adapt_threshold.is_finite() && opts.adapt_threshold >= 1.0) {
        return bad("adapt_threshold", opts.adapt_threshold, "finite and >= 1");
    }
    if !(opts.max_interval_ratio.is_finite() && opts.max_interval_ratio >= 1.1) {
        return bad(
            "max_interval_ratio",
            opts.max_interval_ratio,
            "finite and >= 1.1",
        );
    }
    if !(opts.special_tol.is_finite() && opts.special_tol > 0.0) {
        return bad("special_tol", opts.special_tol, "finite and > 0");
    }
    if !(opts.mesh_tol.is_finite() && opts.mesh_tol >= 0.0 && opts.mesh_tol < 1.0) {
        return bad("mesh_tol", opts.mesh_tol, "in [0, 1)");
    }
    if opts.mesh_tol > 0.0 && opts.max_intervals != 0 && opts.max_intervals < opts.intervals {
        return bad(
            "max_intervals",
            opts.max_intervals as f64,
            "0 (four times intervals) or >= intervals",
        );
    }
    Ok(())
}

pub(crate) fn check_orbit<P: Problem + ?Sized>(
    prob: &P,
    orbit: &Orbit,
) -> Result<(), PeriodicError> {
    let d = prob.dim();
    if orbit.dim != d {
        return Err(PeriodicError::DimensionMismatch {
            name: "orbit.dim",
            got: orbit.dim,
            expected: d,
        });
    }
    if orbit.profile.len() != orbit.mesh.nodes() * d {
        return Err(PeriodicError::DimensionMismatch {
            name: "orbit.profile",
            got: orbit.profile.len(),
            expected: orbit.mesh.nodes() * d,
        });
    }
    if !(orbit.period.is_finite() && orbit.period > 0.0) {
        return Err(PeriodicError::InvalidOption {
            name: "period",
            value: orbit.period,
            allowed: "finite and > 0",
        });
    }
    if orbit.profile.iter().any(|v| !v.is_finite()) || !orbit.param.is_finite() {
        return Err(PeriodicError::NotFinite);
    }
    Ok(())
}

/// Correct `guess` to a periodic solution at its (fixed) parameter: Newton on the collocation
/// equations, periodicity and the phase condition against `guess` itself. Only the mesh of
/// `guess` is used (`opts.degree`, `opts.intervals` are ignored here).
pub fn correct<P: Problem + ?Sized>(
    prob: &P,
    guess: &Orbit,
    opts: &Options,
) -> Result<Corrected, PeriodicError> {
    check_options(opts)?;
    check_orbit(prob, guess)?;
    let mut c = Corrector::new(prob, guess.mesh.clone(), opts);
    let mut y = guess.to_vec();
    let (prow, pref) = c.phase(&y);
    let (iterations, residual) = c.newton(&mut y, &prow, pref, &Extra::FixParam(guess.param), 2)?;
    Ok(Corrected {
        orbit: guess.with(&y),
        iterations,
        residual,
    })
}

/// Floquet multipliers of a periodic solution (see [`crate::floquet`](mod@crate::floquet)).
pub fn floquet<P: Problem + ?Sized>(prob: &P, orbit: &Orbit) -> Result<Floquet, PeriodicError> {
    check_orbit(prob, orbit)?;
    let mut c = Corrector::new(prob, orbit.mesh.clone(), &Options::default());
    c.floquet(&orbit.to_vec()).ok_or(PeriodicError::Singular)
}

/// The first guess of a branch from a Hopf point: `x* + ε Re(q e^{2πis})`, `T = 2π/ω`.
pub fn hopf_guess(start: &HopfStart, mesh: &Mesh) -> Orbit {
    let d = start.equilibrium.len();
    let mut profile = Vec::with_capacity(mesh.nodes() * d);
    for g in 0..mesh.nodes() {
        let s = mesh.node_time(g);
        let e = Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * s);
        for c in 0..d {
            profile.push(start.equilibrium[c] + start.amplitude * (start.q[c] * e).re);
        }
    }
    Orbit {
        mesh: mesh.clone(),
        profile,
        dim: d,
        period: 2.0 * std::f64::consts::PI / start.omega,
        param: start.param,
    }
}

/// Continue the branch of periodic solutions that starts at a Hopf point: the first point is
/// the guess [`hopf_guess`] corrected with the parameter free and its projection on the
/// amplitude direction `Re(q e^{2πis})` fixed; the branch then moves towards larger amplitude.
pub fn continue_from_hopf<P: Problem + ?Sized>(
    prob: &P,
    start: &HopfStart,
    opts: &Options,
) -> Result<Branch, PeriodicError> {
    check_options(opts)?;
    let d = prob.dim();
    if start.equilibrium.len() != d || start.q.len() != d {
        return Err(PeriodicError::DimensionMismatch {
            name: "equilibrium / q",
            got: start.equilibrium.len().min(start.q.len()),
            expected: d,
        });
    }
    let qn: f64 = start.q.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    if !(start.omega.is_finite() && start.omega > 0.0) {
        return Err(PeriodicError::InvalidOption {
            name: "omega",
            value: start.omega,
            allowed: "finite and > 0",
        });
    }
    if !(qn.is_finite() && qn > 0.0) {
        return Err(PeriodicError::InvalidOption {
            name: "|q|",
            value: qn,
            allowed: "finite and > 0",
        });
    }
    if !(start.amplitude.is_finite() && start.amplitude > 0.0) {
        return Err(PeriodicError::InvalidOption {
            name: "amplitude",
            value: start.amplitude,
            allowed: "finite and > 0",
        });
    }
    if !(start.param >= opts.range.0 && start.param <= opts.range.1) {
        return Err(PeriodicError::InvalidOption {
            name: "start parameter",
            value: start.param,
            allowed: "inside the parameter range",
        });
    }
    let mesh = Mesh::uniform(opts.intervals, opts.degree);
    let guess = hopf_guess(start, &mesh);
    let mut c = Corrector::new(prob, mesh.clone(), opts);
    let y0 = guess.to_vec();
    // amplitude direction
    let mut v0 = vec![0.0; y0.len()];
    for g in 0..mesh.nodes() {
        let e = Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * mesh.node_time(g));
        for cc in 0..d {
            v0[g * d + cc] = (start.q[cc] * e).re;
        }
    }
    c.normalise(&mut v0);
    let wv = c.weighted(&v0);
    let (prow, pref) = c.phase(&y0);
    let mut y = y0.clone();
    let (it, _) = c.newton(
        &mut y,
        &prow,
        pref,
        &Extra::Arclength { wv: &wv, y0: &y0 },
        2,
    )?;
    let t = c.tangent(&v0)?;
    run(c, guess.with(&y), y, t, it, opts)
}

/// Continue from a known periodic solution `orbit` (corrected first at its parameter), in the
/// direction of increasing (`direction > 0`) or decreasing parameter.
pub fn continue_orbit<P: Problem + ?Sized>(
    prob: &P,
    orbit: &Orbit,
    direction: f64,
    opts: &Options,
) -> Result<Branch, PeriodicError> {
    check_options(opts)?;
    check_orbit(prob, orbit)?;
    let first = correct(prob, orbit, opts)?;
    let mut c = Corrector::new(prob, first.orbit.mesh.clone(), opts);
    let y = first.orbit.to_vec();
    let n = y.len();
    // tangent: factorise at y with the extra row e_p
    let mut e = vec![0.0; n];
    e[n - 1] = if direction >= 0.0 { 1.0 } else { -1.0 };
    let (prow, pref) = c.phase(&y);
    let mut full = Vec::new();
    c.system(
        &y,
        &prow,
        pref,
        &Extra::FixParam(first.orbit.param),
        true,
        &mut full,
    )?;
    c.solver
        .factor(c.n_aug(), &c.triplets)
        .map_err(|_| PeriodicError::Singular)?;
    let t = c.tangent(&e)?;
    let t = if t[n - 1] * e[n - 1] < 0.0 {
        t.iter().map(|v| -v).collect()
    } else {
        t
    };
    run(c, first.orbit.clone(), y, t, first.iterations, opts)
}

fn run<P: Problem + ?Sized>(
    mut c: Corrector<'_, P>,
    mut template: Orbit,
    y_first: Vec<f64>,
    t_first: Vec<f64>,
    it_first: usize,
    opts: &Options,
) -> Result<Branch, PeriodicError> {
    // the continued parameter is the last unknown (the vectors' length changes with `L`)
    let par = |v: &[f64]| v[v.len() - 1];
    let mut stats = Stats::default();
    let mut points: Vec<BranchPoint> = Vec::new();
    let mut special: Vec<SpecialPoint> = Vec::new();
    let mut tangents: Vec<Vec<f64>> = Vec::new();
    let mut states: Vec<Vec<f64>> = Vec::new();
    let first_orbit = template.with(&y_first);
    let size0 = first_orbit.size();
    let hopf_amp = if opts.hopf_amplitude > 0.0 {
        opts.hopf_amplitude
    } else {
        0.5 * size0
    };
    let fl = opts.multipliers.then(|| c.floquet(&y_first)).flatten();
    points.push(BranchPoint {
        orbit: first_orbit,
        tangent_param: par(&t_first),
        newton_iterations: it_first,
        floquet: fl,
        special: None,
    });
    tangents.push(t_first);
    states.push(y_first);
    if opts.adapt {
        adapt(
            &mut c,
            &mut template,
            &mut states,
            &mut tangents,
            opts,
            &mut stats,
        );
    }
    let mut h = opts.step;
    let end = loop {
        if points.len() >= opts.max_points {
            break EndReason::MaxPoints;
        }
        let (y, v) = (
            states.last().cloned().unwrap_or_default(),
            tangents.last().cloned().unwrap_or_default(),
        );
        let attempt = c.step(&y, &v, h);
        let (yn, tn, it) = match attempt {
            Ok(r) => r,
            Err(e) => {
                stats.rejected_steps += 1;
                h *= 0.5;
                if h < opts.step_min {
                    break EndReason::StepTooSmall {
                        step: h,
                        why: e.to_string(),
                    };
                }
                continue;
            }
        };
        let cosang = c.dot_w(&v, &tn).clamp(-1.0, 1.0);
        let angle = cosang.acos();
        if angle > opts.max_angle && h > opts.step_min * 2.0 {
            stats.rejected_steps += 1;
            h *= 0.5;
            continue;
        }
        let e = predictor_distance(&c, &y, &v, h, &yn);
        let p = par(&yn);
        if p < opts.range.0 || p > opts.range.1 {
            break EndReason::LeftRange { param: p };
        }
        let orbit = template.with(&yn);
        let fl = opts.multipliers.then(|| c.floquet(&yn)).flatten();
        let prev = points.last();
        let idx = points.len() - 1;
        // fold: sign change of the parameter component of the tangent; period doubling or
        // torus: what crossed the unit circle (both can happen within one step, next to a fold
        // of stick–slip cycles)
        let mut kinds = Vec::new();
        if let Some(prev) = prev {
            if prev.tangent_param * par(&tn) < 0.0 {
                kinds.push(SpecialKind::Fold);
            }
            if let (Some(fa), Some(fb)) = (&prev.floquet, &fl)
                && let Some(k) = crossing(fa, fb)
            {
                kinds.push(k);
            }
        }
        let kind = kinds.first().copied();
        // a turn across which the orbit's deviation from its mean changes sign is the branch
        // passing through zero amplitude (a Hopf point, whose orbits come back shifted by half
        // a period; the turn lies at the passage); a fold of cycles keeps the deviation's sign.
        // The branch ends at the Hopf point, extrapolated from the orbits around the turn.
        if kind == Some(SpecialKind::Fold) && deviation_product(&points[idx].orbit, &orbit) < 0.0 {
            let sp = extrapolated_hopf(
                idx,
                &turn_nodes(&points, idx, &orbit),
                points[idx].orbit.period,
            );
            let ph = sp.param;
            special.push(sp);
            break EndReason::Hopf { param: ph };
        }
        for k in kinds {
            let mut sp = refine(
                &mut c,
                &states[idx],
                &tangents[idx],
                h,
                k,
                &points[idx],
                opts,
                &mut stats,
            );
            sp.after = idx;
            special.push(sp);
        }
        let size = orbit.size();
        let prev_size = points.last().map(|p| p.orbit.size()).unwrap_or(size);
        points.push(BranchPoint {
            orbit,
            tangent_param: par(&tn),
            newton_iterations: it,
            floquet: fl,
            special: kind,
        });
        stats.newton_iterations = c.iterations;
        states.push(yn);
        tangents.push(tn);
        if opts.adapt {
            adapt(
                &mut c,
                &mut template,
                &mut states,
                &mut tangents,
                opts,
                &mut stats,
            );
        }
        if points.len() > 3 && size < hopf_amp && size < prev_size {
            let period = points.last().map(|p| p.orbit.period).unwrap_or(f64::NAN);
            // an orbit a thousand times smaller than the one before it has collapsed onto the
            // equilibrium (a solution at any parameter), not reached the Hopf point: the
            // three orbits before it are the nodes
            let n = points.len() - usize::from(size < 1e-3 * prev_size);
            let nodes: Vec<(f64, f64)> = points[n - 3..n]
                .iter()
                .map(|b| (b.orbit.param, b.orbit.size()))
                .collect();
            let sp = extrapolated_hopf(points.len() - 1, &nodes, period);
            let ph = sp.param;
            special.push(sp);
            break EndReason::Hopf { param: ph };
        }
        h = next_step(h, e, angle, opts);
    };
    stats.newton_iterations = c.iterations;
    stats.symbolic_factorisations = c.solver.symbolic_count;
    Ok(Branch {
        points,
        special,
        end,
        stats,
    })
}

/// What crossed the unit circle between two points, from their multipliers outside it: an odd
/// change in the number of real ones below −1 is a period doubling (one crossed at −1);
/// otherwise a change of the complex ones with an even nonzero change of the total is a
/// torus (a complex pair crossed). Two real multipliers outside the circle that meet and
/// leave as a complex pair change both counts by 2 and the total not at all: no crossing.
pub(crate) fn crossing(a: &Floquet, b: &Floquet) -> Option<SpecialKind> {
    let outside = |f: &Floquet| f.nontrivial().filter(|m| m.norm() > 1.0).count() as i64;
    let complex = |f: &Floquet| {
        f.nontrivial()
            .filter(|m| m.norm() > 1.0 && m.im.abs() > 1e-9 * m.norm())
            .count() as i64
    };
    let d_neg = real_below_minus_one(b) as i64 - real_below_minus_one(a) as i64;
    let d_all = outside(b) - outside(a);
    if d_neg % 2 != 0 {
        Some(SpecialKind::PeriodDoubling)
    } else if complex(b) != complex(a) && d_all != 0 && d_all % 2 == 0 {
        Some(SpecialKind::Torus)
    } else {
        None
    }
}

/// The number of nontrivial real multipliers below −1 (a period doubling changes it).
fn real_below_minus_one(f: &Floquet) -> usize {
    f.nontrivial()
        .filter(|m| m.norm() > 1.0 && m.im.abs() <= 1e-9 * m.norm() && m.re < 0.0)
        .count()
}

/// `(parameter, size)` of the accepted points `idx − 1`, `idx` and the new orbit around a turn,
/// without an orbit a thousand times smaller than the largest of them (one collapsed onto the
/// equilibrium, a solution at any parameter).
fn turn_nodes(points: &[BranchPoint], idx: usize, orbit: &Orbit) -> Vec<(f64, f64)> {
    let mut nodes: Vec<(f64, f64)> = points[idx.saturating_sub(1)..]
        .iter()
        .map(|b| (b.orbit.param, b.orbit.size()))
        .collect();
    nodes.push((orbit.param, orbit.size()));
    let big = nodes.iter().fold(0.0f64, |m, n| m.max(n.1));
    nodes.retain(|n| n.1 >= 1e-3 * big);
    nodes
}

/// `Σ_c ∫ (a_c(s) − ā_c)(b_c(s) − b̄_c) ds` over 64 points of the period (each orbit on its own
/// mesh): negative when `b`'s deviation from its mean is that of `a` reversed.
fn deviation_product(a: &Orbit, b: &Orbit) -> f64 {
    const K: usize = 64;
    let d = a.dim;
    let (mut xa, mut xb) = (vec![0.0; K * d], vec![0.0; K * d]);
    for k in 0..K {
        let s = k as f64 / K as f64;
        a.eval(s, &mut xa[k * d..(k + 1) * d]);
        b.eval(s, &mut xb[k * d..(k + 1) * d]);
    }
    let mut sum = 0.0;
    for c in 0..d {
        let ma = (0..K).map(|k| xa[k * d + c]).sum::<f64>() / K as f64;
        let mb = (0..K).map(|k| xb[k * d + c]).sum::<f64>() / K as f64;
        sum += (0..K)
            .map(|k| (xa[k * d + c] - ma) * (xb[k * d + c] - mb))
            .sum::<f64>();
    }
    sum
}

/// The arrival at a Hopf point after branch point `after`, extrapolated from the orbits
/// `(parameter, size)` nearest it (two or three): the amplitude squared `a²` is a smooth
/// function of the parameter there, linear at the Hopf point and the same on both sides of a
/// passage through it, so the parameter is interpolated as a polynomial in `a²` through the
/// nodes (inverse interpolation; nodes whose `a²` agree to 1e-6 count once) and evaluated at
/// `a² = 0`. With three nodes the error is of the order of the product of their `a²`.
fn extrapolated_hopf(after: usize, nodes: &[(f64, f64)], period: f64) -> SpecialPoint {
    let mut q: Vec<(f64, f64)> = nodes.iter().map(|&(p, a)| (a * a, p)).collect();
    q.sort_by(|x, y| x.0.total_cmp(&y.0));
    q.dedup_by(|later, earlier| (later.0 - earlier.0).abs() <= 1e-6 * later.0);
    let param = match q.as_slice() {
        [] => f64::NAN,
        [(_, p)] => *p,
        [(s0, p0), (s1, p1)] => p0 - s0 * (p1 - p0) / (s1 - s0),
        [(s0, p0), (s1, p1), (s2, p2), ..] => {
            let d01 = (p1 - p0) / (s1 - s0);
            let d12 = (p2 - p1) / (s2 - s1);
            let d012 = (d12 - d01) / (s2 - s0);
            p0 - s0 * d01 + s0 * s1 * d012
        }
    };
    SpecialPoint {
        kind: SpecialKind::Hopf,
        after,
        param,
        period,
        orbit: None,
        multiplier: Complex64::new(0.0, 0.0),
        refined: false,
        residual: q.first().map_or(f64::NAN, |n| n.0.sqrt()),
    }
}

/// The weighted distance `‖y − (y0 + h v)‖_W` of a corrected point `y` from its tangent
/// prediction.
pub(crate) fn predictor_distance<P: Problem + ?Sized>(
    c: &Corrector<'_, P>,
    y0: &[f64],
    v: &[f64],
    h: f64,
    y: &[f64],
) -> f64 {
    let d: Vec<f64> = y
        .iter()
        .zip(y0.iter().zip(v))
        .map(|(a, (b, t))| a - b - h * t)
        .collect();
    c.dot_w(&d, &d).sqrt()
}

/// The next step of a fold-of-cycles curve from the Newton count and the tangent angle of the
/// accepted one: ×1.5 (up to `step_max`) after an easy step, ×0.6 (down to `step_min`) after a
/// hard one. The full Newton of the minimally augmented system slows down as the curve nears
/// a generalized Hopf point, where its orbits shrink to the equilibrium; the count sees that
/// sooner than the prediction error does.
pub(crate) fn next_step_by_newton(h: f64, it: usize, angle: f64, opts: &Options) -> f64 {
    if it <= 3 && angle < 0.5 * opts.max_angle {
        (h * 1.5).min(opts.step_max)
    } else if it >= 6 {
        (h * 0.6).max(opts.step_min)
    } else {
        h
    }
}

/// The next step from the accepted one of length `h`, whose corrected point lay `e` from its
/// tangent prediction and whose tangent turned by `angle`: the prediction error grows like
/// `h²` and the angle like `h`, so the step that would put them at
/// [`Options::predictor_target`] and half [`Options::max_angle`] is
/// `h · min(√(e*/e), (θ*/2)/θ)`, taken within `[0.6 h, 1.5 h]` and
/// `[step_min, step_max]`. The rule is continuous in the converged points, so points that
/// agree to the Newton tolerance give steps that agree as closely, whatever the corrector did
/// to get there.
pub(crate) fn next_step(h: f64, e: f64, angle: f64, opts: &Options) -> f64 {
    let by_error = if e > 0.0 {
        (opts.predictor_target / e).sqrt()
    } else {
        f64::INFINITY
    };
    let by_angle = if angle > 0.0 {
        0.5 * opts.max_angle / angle
    } else {
        f64::INFINITY
    };
    (h * by_error.min(by_angle).clamp(0.6, 1.5)).clamp(opts.step_min, opts.step_max)
}

/// Equidistribute the mesh for the last point when its error indicators are uneven
/// (largest over mean above [`Options::adapt_threshold`]), and raise `L` when the error
/// estimate stays above [`Options::mesh_tol`]; the last point and its tangent are
/// interpolated onto the new mesh.
fn adapt<P: Problem + ?Sized>(
    c: &mut Corrector<'_, P>,
    template: &mut Orbit,
    states: &mut [Vec<f64>],
    tangents: &mut [Vec<f64>],
    opts: &Options,
    stats: &mut Stats,
) {
    let (Some(y), Some(t)) = (states.last_mut(), tangents.last_mut()) else {
        return;
    };
    let mut changed = None;
    if let Some(new) = remesh(c, opts, &mut [&mut *y, &mut *t]) {
        changed = Some(new);
        stats.mesh_adaptations += 1;
    }
    if let Some(new) = raise_intervals(c, opts, &mut [y, &mut *t]) {
        changed = Some(new);
        stats.mesh_refinements += 1;
    }
    if let Some(new) = changed {
        c.normalise(t);
        template.mesh = new;
    }
}

/// When [`Options::mesh_tol`] > 0 and the error estimate of the profile of `vectors[0]` on
/// the (equidistributed) mesh exceeds it, a mesh of more intervals (by the factor the error's
/// order `m + 1` asks for, ×1.1, within [1.25, 2], up to [`Options::max_intervals`]) that
/// equidistributes the same monitor; every vector's profile is interpolated onto it (their
/// length changes) and the corrector takes the new layout. Returns the new mesh.
fn raise_intervals<P: Problem + ?Sized>(
    c: &mut Corrector<'_, P>,
    opts: &Options,
    vectors: &mut [&mut Vec<f64>],
) -> Option<Mesh> {
    if opts.mesh_tol <= 0.0 || !opts.adapt {
        return None;
    }
    let max_l = if opts.max_intervals == 0 {
        4 * opts.intervals
    } else {
        opts.max_intervals
    };
    let np = c.lay.n_profile;
    let d = c.lay.d;
    let l = c.mesh.intervals();
    let est = c.mesh.error_estimate(&vectors.first()?[..np], d);
    if est.is_nan() || est <= opts.mesh_tol || l >= max_l {
        return None;
    }
    let order = c.mesh.degree() as f64 + 1.0;
    let factor = ((est / opts.mesh_tol).powf(1.0 / order) * 1.1).clamp(1.25, 2.0);
    let new_l = ((l as f64 * factor).ceil() as usize).min(max_l);
    let new = c
        .mesh
        .adapted_to(&vectors[0][..np], d, opts.max_interval_ratio, new_l);
    for v in vectors.iter_mut() {
        let mut nv = c.mesh.interpolate_onto(&v[..np], d, &new);
        nv.extend_from_slice(&v[np..]);
        **v = nv;
    }
    c.set_layout(new.clone());
    Some(new)
}

/// When the error indicators of the profile of `vectors[0]` are uneven (largest over mean
/// above [`Options::adapt_threshold`]), equidistribute the corrector's mesh for it and
/// interpolate the profile part of every vector onto the new mesh; returns the new mesh.
pub(crate) fn remesh<P: Problem + ?Sized>(
    c: &mut Corrector<'_, P>,
    opts: &Options,
    vectors: &mut [&mut Vec<f64>],
) -> Option<Mesh> {
    let np = c.lay.n_profile;
    let d = c.lay.d;
    let y = vectors.first()?;
    if c.mesh.equidistribution_ratio(&y[..np], d) <= opts.adapt_threshold {
        return None;
    }
    let new = c.mesh.adapted(&y[..np], d, opts.max_interval_ratio);
    for v in vectors.iter_mut() {
        let nv = c.mesh.interpolate_onto(&v[..np], d, &new);
        v[..np].copy_from_slice(&nv);
    }
    c.set_mesh(new.clone());
    Some(new)
}

/// Refine a special point between `base` (tangent `v`) and the point at arclength `h`; with
/// mesh adaptation on, a period doubling a second time on a mesh equidistributed for the
/// refined orbit (the
/// corrector's mesh is the one adapted to `base`, which after a long step can be poor for the
/// special orbit: a period doubling of stick–slip cycles 4.6e-3 in vb past the last point
/// came out 6.5e-6 in vb from its place at L = 80, against 3e-8 on a mesh for that orbit).
/// The corrector's mesh is restored afterwards, for the branch's next step.
#[allow(clippy::too_many_arguments)]
fn refine<P: Problem + ?Sized>(
    c: &mut Corrector<'_, P>,
    base: &[f64],
    v: &[f64],
    h: f64,
    kind: SpecialKind,
    base_point: &BranchPoint,
    opts: &Options,
    stats: &mut Stats,
) -> SpecialPoint {
    let first = refine_on_mesh(c, base, v, h, kind, base_point, opts, stats);
    // (a fold is where the branch on the corrector's mesh turns, and the branches through
    // one fold agree to 1e-10 on it: only the multiplier's test function is re-evaluated)
    let again = first.refined && opts.adapt && kind == SpecialKind::PeriodDoubling;
    let Some(found) = first.orbit.as_ref().filter(|_| again) else {
        return first;
    };
    let (np, d) = (c.lay.n_profile, c.lay.d);
    let y = found.to_vec();
    let new = c.mesh.adapted(&y[..np], d, opts.max_interval_ratio);
    let onto = |x: &[f64]| {
        let mut nx = c.mesh.interpolate_onto(&x[..np], d, &new);
        nx.extend_from_slice(&x[np..]);
        nx
    };
    let (base2, mut v2) = (onto(base), onto(v));
    let saved = c.mesh.clone();
    c.set_mesh(new);
    c.normalise(&mut v2);
    let second = refine_on_mesh(c, &base2, &v2, h, kind, base_point, opts, stats);
    c.set_mesh(saved);
    if second.refined { second } else { first }
}

/// [`refine`] on the corrector's mesh as it is.
#[allow(clippy::too_many_arguments)]
fn refine_on_mesh<P: Problem + ?Sized>(
    c: &mut Corrector<'_, P>,
    base: &[f64],
    v: &[f64],
    h: f64,
    kind: SpecialKind,
    base_point: &BranchPoint,
    opts: &Options,
    stats: &mut Stats,
) -> SpecialPoint {
    let n = base.len();
    let ip = n - 1;
    // the test function, its multiplier and (period doublings) the number of real
    // multipliers below −1
    let test =
        |c: &mut Corrector<'_, P>, y: &[f64], t: &[f64]| -> Option<(f64, Complex64, usize)> {
            match kind {
                SpecialKind::Fold => Some((t[ip], Complex64::new(1.0, 0.0), 0)),
                SpecialKind::PeriodDoubling => {
                    let f = c.floquet(y)?;
                    // no real multiplier above the Arnoldi radius (all complex there): as if
                    // one were at 0, inside the circle
                    let m = f.closest_real(-1.0).unwrap_or(0.0);
                    Some((m + 1.0, Complex64::new(m, 0.0), real_below_minus_one(&f)))
                }
                SpecialKind::Torus | SpecialKind::Hopf => None,
            }
        };
    let template = &base_point.orbit;
    let unrefined = |y: &[f64]| SpecialPoint {
        kind,
        after: 0,
        param: y[ip],
        period: y[ip - 1],
        orbit: None,
        multiplier: Complex64::new(0.0, 0.0),
        refined: false,
        residual: f64::NAN,
    };
    let Some((ga, _, count_a)) = test(c, base, v) else {
        return unrefined(base);
    };
    let eval = |c: &mut Corrector<'_, P>, s: f64, stats: &mut Stats| {
        stats.refinement_corrections += 1;
        // chord steps from one LU, then (where those do not converge within the Newton
        // limit) a Newton that factorises at its first three iterates
        let (y, t, _) = c
            .step(base, v, s)
            .or_else(|_| c.step_with(base, v, s, 3))
            .ok()?;
        let (g, m, count) = test(c, &y, &t)?;
        Some((y, g, m, count))
    };
    let Some((yb, gb, mb, count_b)) = eval(c, h, stats) else {
        return unrefined(base);
    };
    let (mut sa, mut sb) = (0.0, h);
    let (mut fa, mut fb) = (ga, gb);
    let mut best = (yb, gb, mb);
    // A period doubling whose ends show no sign change of g (the real multiplier through −1
    // meets another real one inside the step and leaves as a complex pair, or the real
    // multiplier nearest −1 is another one at an end): halve the bracket, keeping the half
    // whose ends differ in the parity of the number of real multipliers below −1, until g
    // changes sign across it (at most 8 halvings, a bracket of h/256).
    if kind == SpecialKind::PeriodDoubling && fa * fb > 0.0 {
        let (mut ca, cb) = (count_a, count_b);
        for _ in 0..8 {
            if ca % 2 == cb % 2 {
                break;
            }
            let sm = 0.5 * (sa + sb);
            let Some((y, g, m, cm)) = eval(c, sm, stats) else {
                break;
            };
            if cm % 2 != ca % 2 {
                (sb, fb) = (sm, g);
                best = (y, g, m);
            } else {
                (sa, fa, ca) = (sm, g, cm);
            }
            if fa * fb <= 0.0 {
                break;
            }
        }
    }
    if fa * fb > 0.0 {
        let mut sp = unrefined(&best.0);
        sp.residual = best.1;
        return sp;
    }
    // Illinois on g(s), s ∈ [sa, sb]
    let mut side = 0;
    let mut refined = false;
    let mut s_prev = sb;
    for _ in 0..40 {
        let s = (sa * fb - sb * fa) / (fb - fa);
        let Some((y, g, m, _)) = eval(c, s, stats) else {
            break;
        };
        let dp = (y[ip] - best.0[ip]).abs();
        best = (y, g, m);
        if g * fb > 0.0 {
            sb = s;
            fb = g;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            sa = s;
            fa = g;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
        let ds = (s - s_prev).abs();
        s_prev = s;
        if g == 0.0 || (dp <= opts.special_tol && ds <= 1e-8 * h) {
            refined = true;
            break;
        }
    }
    // converged in the arclength onto a jump of the test function (another multiplier taking
    // over as the real one nearest −1) is no root
    let refined = refined && best.1.abs() <= 1e-6;
    let mut orbit = template.with(&best.0);
    orbit.mesh = c.mesh.clone();
    SpecialPoint {
        kind,
        after: 0,
        param: best.0[ip],
        period: best.0[ip - 1],
        orbit: Some(orbit),
        multiplier: best.2,
        refined,
        residual: best.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floquet(mu: &[(f64, f64)]) -> Floquet {
        let mut multipliers = vec![Complex64::new(1.0, 0.0)];
        multipliers.extend(mu.iter().map(|&(re, im)| Complex64::new(re, im)));
        Floquet {
            dominant: multipliers[1],
            n_unstable: 0,
            multipliers,
            trivial: 0,
            trivial_defect: 0.0,
        }
    }

    /// `x' = J R(τ) x(t − τ) − p (|x|² − 1) x` (`J` the rotation by π/2, `R(τ)` by τ):
    /// the circle `(cos t, sin t)` for every delay, stable for `p > 0`.
    struct Circle {
        tau: f64,
    }

    impl crate::GenericProblem for Circle {
        fn dim(&self) -> usize {
            2
        }
        fn n_delays(&self) -> usize {
            1
        }
        fn delays(&self, _p: f64, tau: &mut [f64], dt: &mut [f64]) {
            tau[0] = self.tau;
            dt[0] = 0.0;
        }
        fn rhs_generic<T: normal_form::Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
            let (c, s) = (self.tau.cos(), self.tau.sin());
            let r = (x[0] * x[0] + x[1] * x[1] - 1.0) * p;
            f[0] = -(xd[0] * s + xd[1] * c) - r * x[0];
            f[1] = xd[0] * c - xd[1] * s - r * x[1];
        }
    }

    /// Arnoldi on the reduced monodromy finds every multiplier of modulus above
    /// `ARNOLDI_RADIUS` that the dense eigenvalues find, to 1e-10, and no other, for delays
    /// shorter and longer than the period, stable and unstable circles; where a delay of two
    /// or three periods puts many multipliers near the unit circle (this equation's roots
    /// approach the imaginary axis like `−ln|λ|/τ`) it declines and the default route gives
    /// the dense multipliers.
    #[test]
    fn arnoldi_multipliers_are_the_dense_ones_outside_its_radius() {
        use crate::floquet::{ARNOLDI_RADIUS, Route, from_entries_by};
        let (mut compared, mut unstable) = (0, 0);
        let outside = |f: &Floquet| -> Vec<Complex64> {
            f.multipliers
                .iter()
                .copied()
                .filter(|m| m.norm() > ARNOLDI_RADIUS)
                .collect()
        };
        for (tau, p, declines) in [
            (0.5, 0.05, false),
            (1.5, -0.1, false),
            (7.3, 0.2, false),
            (12.9, -0.03, true),
        ] {
            let prob = crate::AutoDiffProblem(Circle { tau });
            let mesh = Mesh::uniform(40, 4);
            let profile = (0..mesh.nodes())
                .flat_map(|g| {
                    let t = 2.0 * std::f64::consts::PI * mesh.node_time(g);
                    [t.cos(), t.sin()]
                })
                .collect();
            let orbit = Orbit {
                mesh: mesh.clone(),
                profile,
                dim: 2,
                period: 2.0 * std::f64::consts::PI,
                param: p,
            };
            let mut c = Corrector::new(&prob, mesh.clone(), &Options::default());
            let auto = c.floquet(&orbit.to_vec()).expect("multipliers");
            let dense = from_entries_by(&mesh, 2, &c.entries, Route::Dense).expect("dense");
            let arnoldi = from_entries_by(&mesh, 2, &c.entries, Route::Arnoldi);
            assert_eq!(arnoldi.is_none(), declines, "tau {tau} p {p}");
            let got = arnoldi.unwrap_or_else(|| auto.clone());
            if declines {
                assert_eq!(auto, dense, "tau {tau} p {p}: the fallback");
            }
            let (d, a) = (outside(&dense), outside(&got));
            assert_eq!(d.len(), a.len(), "tau {tau} p {p}: {d:?} vs {a:?}");
            for m in &d {
                let err = a
                    .iter()
                    .map(|x| (x - m).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    err < 1e-10 * m.norm().max(1.0),
                    "tau {tau} p {p}: {m} off by {err:e}"
                );
            }
            assert_eq!(got.n_unstable, dense.n_unstable);
            assert_eq!(auto.n_unstable, dense.n_unstable);
            assert!(
                (got.dominant - dense.dominant).norm() < 1e-10 * dense.dominant.norm().max(1.0)
            );
            unstable += usize::from(dense.n_unstable > 0);
            compared += d.len();
        }
        assert!(compared >= 10, "{compared} multipliers compared");
        assert!(
            (1..4).contains(&unstable),
            "{unstable} of 4 circles unstable"
        );
    }

    #[test]
    fn crossings_of_the_unit_circle_are_classified_by_what_crossed() {
        let stable = floquet(&[(-0.9, 0.0), (0.5, 0.0), (0.1, 0.3), (0.1, -0.3)]);
        // a real multiplier through −1
        let pd = floquet(&[(-1.1, 0.0), (0.5, 0.0), (0.1, 0.3), (0.1, -0.3)]);
        assert_eq!(crossing(&stable, &pd), Some(SpecialKind::PeriodDoubling));
        assert_eq!(crossing(&pd, &stable), Some(SpecialKind::PeriodDoubling));
        // a complex pair through the circle
        let torus = floquet(&[(-0.9, 0.0), (0.5, 0.0), (0.6, 0.9), (0.6, -0.9)]);
        assert_eq!(crossing(&stable, &torus), Some(SpecialKind::Torus));
        // two real multipliers below −1 meet and leave as a complex pair: nothing crossed
        let two = floquet(&[(-1.3, 0.0), (-1.6, 0.0), (0.1, 0.3), (0.1, -0.3)]);
        let pair = floquet(&[(-1.4, 0.2), (-1.4, -0.2), (0.1, 0.3), (0.1, -0.3)]);
        assert_eq!(crossing(&two, &pair), None);
        assert_eq!(crossing(&pair, &two), None);
        // the same collision with a third real multiplier through −1 in the step
        let three = floquet(&[
            (-1.3, 0.0),
            (-1.6, 0.0),
            (-0.9, 0.0),
            (0.1, 0.3),
            (0.1, -0.3),
        ]);
        let pair_pd = floquet(&[
            (-1.4, 0.2),
            (-1.4, -0.2),
            (-1.05, 0.0),
            (0.1, 0.3),
            (0.1, -0.3),
        ]);
        assert_eq!(
            crossing(&three, &pair_pd),
            Some(SpecialKind::PeriodDoubling)
        );
        // moving inside or outside without crossing
        let moved = floquet(&[(-0.95, 0.0), (0.2, 0.0), (0.2, 0.5), (0.2, -0.5)]);
        assert_eq!(crossing(&stable, &moved), None);
    }

    #[test]
    fn the_step_aims_the_prediction_error_and_the_angle_at_their_targets() {
        let o = Options::default();
        let (t, a) = (o.predictor_target, o.max_angle);
        let h = 0.01;
        // on target: the same step; error ∝ h², angle ∝ h
        assert!((next_step(h, t, 0.0, &o) - h).abs() < 1e-15);
        assert!((next_step(h, 0.5 * t, 0.0, &o) - h * 2f64.sqrt()).abs() < 1e-15);
        assert!((next_step(h, t / 1.69, 0.1 * a, &o) - 1.3 * h).abs() < 1e-15);
        assert!((next_step(h, 1e-3 * t, 0.4 * a, &o) - 1.25 * h).abs() < 1e-15);
        // the smaller of the two proposals, within [0.6 h, 1.5 h] and the step bounds
        assert!((next_step(h, 0.81 * t, 0.5 * a / 0.95, &o) - 0.95 * h).abs() < 1e-15);
        assert_eq!(next_step(h, 100.0 * t, 0.0, &o), 0.6 * h);
        assert_eq!(next_step(h, 0.0, 0.0, &o), 1.5 * h);
        assert_eq!(next_step(0.9 * o.step_max, 0.0, 0.0, &o), o.step_max);
        assert_eq!(next_step(1.2 * o.step_min, 1e6 * t, 0.0, &o), o.step_min);
        // continuous in what the corrector converged to
        for e in [0.3 * t, t, 2.0 * t] {
            let d = next_step(h, e * (1.0 + 1e-10), 0.2 * a, &o) - next_step(h, e, 0.2 * a, &o);
            assert!(d.abs() <= 1e-10 * h, "{d:e}");
        }
    }
}
