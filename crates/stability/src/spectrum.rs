//! Rightmost characteristic roots: eigenvalues of the discretised generator
//! ([`crate::generator`]) refined by Newton's method on `det Δ(s) = 0`.
//!
//! 1. Build the (reduced) generator `A_N` and compute all its eigenvalues with a dense
//!    solver (the built-in Francis QR up to dimension 64, faer's above; sequentially:
//!    the callers run many points in parallel) — or, with one delayed component, only the
//!    rightmost ones, certified, by the fast route below.
//! 2. Take the candidates with `Im ≥ 0` (one per conjugate pair), rightmost first, and refine
//!    each by Newton on `det Δ(s)` (derivative by Jacobi's formula, `dde`). A candidate is kept
//!    if Newton converges (last step `≤ tol·max(1, |s|)`) with a relative residual
//!    `|det Δ(s)| / scale(s) ≤ residual_tol` ([`dde::LinearDde::determinant_scale`]); it is
//!    dropped as *spurious* if Newton fails, the residual stays large, or it lands on a root
//!    already found. Refinement stops once `roots` roots are kept and the remaining candidates
//!    lie left of both the line `Re s = −settle_tol` (a coarse level may put an unstable
//!    root just left of the axis) and every kept root.
//! 3. Adaptive `N` (`Options::nodes = None`): `N = min_nodes, ⌈1.5 N⌉, …` until every
//!    reported root lies in the resolved disc `|s| τ_max ≤ resolution·N`, at least `roots`
//!    roots were found, and either every reported root has *settled* (the discretisation
//!    eigenvalue it came from is within `settle_tol·max(1, |s|)` of its Newton limit: the
//!    discretisation has converged there) or
//!    two consecutive resolutions give the same refined roots (to `tol·max(1, |s|)`) and the
//!    same unstable count; and no root right of the last reported one is missing: where the
//!    bound of [`crate::reach`] lets such a root lie outside the resolved disc, the argument
//!    principle counts the roots there, and a count above the reported ones asks for the `N`
//!    whose disc reaches the bound (for a line just right of the rightmost root instead where
//!    that `N` exceeds `max_nodes`; no check where it does for both, or where the count
//!    exceeds its budget). The result reports the last `N`. Because every reported root is
//!    Newton-refined, its accuracy is that of Newton (≈ machine precision times its
//!    condition), not that of the discretisation; `N` only has to be large enough for no
//!    rightmost root to be missing. At `max_nodes` the resolved prefix of the roots is kept,
//!    and the status is `NoConvergence` only if not even the rightmost root is resolved.
//!
//! The fast route (one delayed component, [`Options::fast`]) is in `fast_route`, next to
//! [`crate::charpoly`].
//!
//! Known limits: a multiple root is reported once (its extra copies count as spurious), and
//! `n_unstable` counts it once per conjugate pair member.

use crate::StabilityError;
use crate::fast_route::FastRoute;
use crate::generator::{Discretisation, GeneratorScratch, generator_dim};
use crate::reach::RootReach;
use dde::{Complex64, LinearDde, Status, complex_det, complex_det_and_derivative};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Col, Mat, Par};

/// Smallest [`Options::tol`]: Newton's last step cannot be trusted to fall below about
/// 1e-15 · |s| in double precision (at 1e-15 the rightmost roots of some LuGre points were
/// dropped as unconverged and a stable root reported in their place), so a safety factor of
/// a thousand.
pub const TOL_MIN: f64 = 1e-12;
/// Largest [`Options::tol`]: beyond it the adaptive N stops at too coarse a discretisation
/// and roots with `|Im s| ≤ tol |s|` are made real (at tol = 1 unstable LuGre points were
/// reported stable).
pub const TOL_MAX: f64 = 1e-4;

/// Options of the spectral computation. Defaults in brackets.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Fixed number of Chebyshev intervals `N`; `None` chooses `N` adaptively [None].
    pub nodes: Option<usize>,
    /// Accuracy of the reported roots, absolute for `|s| ≤ 1` and relative above [1e-10].
    pub tol: f64,
    /// Largest relative residual `|det Δ(s)| / scale(s)` of a kept root [1e-8].
    pub residual_tol: f64,
    /// First `N` of the adaptive sequence [8].
    pub min_nodes: usize,
    /// Largest `N` of the adaptive sequence [200].
    pub max_nodes: usize,
    /// Number of rightmost roots reported (every root with `Re > 0` is reported as well) [2].
    pub roots: usize,
    /// Newton iterations per candidate [40].
    pub max_newton: usize,
    /// Reduced or full generator [`Discretisation::Reduced`].
    pub discretisation: Discretisation,
    /// Dense eigenvalue solver [`Eigensolver::Auto`].
    pub eigensolver: Eigensolver,
    /// Adaptive `N` is accepted at the first resolution (with at least `roots` roots found)
    /// where every reported root lies within
    /// `settle_tol·max(1, |s|)` of the discretisation eigenvalue it was refined from (the
    /// discretisation has converged there), or where two consecutive resolutions agree
    /// [1e-4].
    pub settle_tol: f64,
    /// Adaptive `N` also requires every reported root to lie in the disc the discretisation
    /// resolves, `|s| τ_max ≤ resolution · N` (Chebyshev interpolation of `e^{sθ}` on an
    /// interval of length `τ_max` needs about `e|s|τ_max/4` nodes) [1.0].
    pub resolution: f64,
    /// Try the certified characteristic-polynomial route before the dense eigenvalue solve
    /// [true]: with exactly one delayed component, the reduced `Discretisation` and
    /// `Eigensolver::Auto`, the rightmost eigenvalues of the generator are found as zeros of its
    /// characteristic polynomial and certified complete by a half-plane zero count
    /// ([`crate::charpoly`] docs); when the count cannot be established the dense solve runs
    /// as before. The result has the same meaning either way.
    pub fast: bool,
    /// Starting points for the fast route's zero search, e.g. the roots at a neighbouring
    /// parameter point of a sweep (warm start) [none]. They change the speed, not the result:
    /// the zeros found are certified complete whatever the starts.
    pub guesses: Vec<Complex64>,
}

/// Which dense eigenvalue solver computes the spectrum of the generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Eigensolver {
    /// The built-in Francis QR up to dimension 64, faer above [default].
    #[default]
    Auto,
    /// faer's dense real eigenvalue decomposition (`Par::Seq`).
    Faer,
    /// The built-in balancing + Hessenberg + Francis double-shift QR (EISPACK `hqr`).
    Francis,
}

/// Largest generator dimension [`Eigensolver::Auto`] hands to the built-in QR.
pub const FRANCIS_MAX_DIM: usize = 64;

impl Default for Options {
    fn default() -> Self {
        Self {
            nodes: None,
            tol: 1e-10,
            residual_tol: 1e-8,
            min_nodes: 8,
            max_nodes: 200,
            roots: 2,
            max_newton: 40,
            discretisation: Discretisation::Reduced,
            eigensolver: Eigensolver::Auto,
            settle_tol: 1e-4,
            resolution: 1.0,
            fast: true,
            guesses: Vec::new(),
        }
    }
}

impl Options {
    /// Check every option; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), StabilityError> {
        let bad = |name: &'static str, value: f64, allowed: &'static str| {
            Err(StabilityError::InvalidOption {
                name,
                value,
                allowed,
            })
        };
        if !(TOL_MIN..=TOL_MAX).contains(&self.tol) {
            return bad("tol", self.tol, "in [1e-12, 1e-4]");
        }
        if !(self.residual_tol.is_finite() && self.residual_tol > 0.0) {
            return bad("residual_tol", self.residual_tol, "finite and > 0");
        }
        if !(self.settle_tol.is_finite() && self.settle_tol >= 0.0) {
            return bad("settle_tol", self.settle_tol, "finite and >= 0");
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return bad("resolution", self.resolution, "finite and > 0");
        }
        if self.min_nodes < 2 {
            return bad("min_nodes", self.min_nodes as f64, ">= 2");
        }
        if self.max_nodes < self.min_nodes {
            return bad("max_nodes", self.max_nodes as f64, ">= min_nodes");
        }
        if let Some(n) = self.nodes
            && n < 1
        {
            return bad("nodes", n as f64, ">= 1");
        }
        if self.roots < 1 {
            return bad("roots", self.roots as f64, ">= 1");
        }
        if self.max_newton < 1 {
            return bad("max_newton", self.max_newton as f64, ">= 1");
        }
        if let Some(g) = self
            .guesses
            .iter()
            .find(|g| !(g.re.is_finite() && g.im.is_finite()))
        {
            return bad(
                "guesses",
                if g.re.is_finite() { g.im } else { g.re },
                "finite",
            );
        }
        Ok(())
    }
}

/// One refined characteristic root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// The root `s` (`Im s ≥ 0`; its conjugate is a root too).
    pub value: Complex64,
    /// Relative residual `|det Δ(s)| / scale(s)`.
    pub residual: f64,
    /// Size of the last Newton step (an estimate of the error in `s`).
    pub error: f64,
    /// Distance from the discretisation eigenvalue it was refined from.
    pub moved: f64,
}

/// The rightmost characteristic roots of a linear DDE.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Rightmost roots, one per conjugate pair (`Im ≥ 0`), real part descending.
    pub roots: Vec<Root>,
    /// Number of roots with `Re > 0` (a non-real pair counts twice).
    pub n_unstable: usize,
    /// Chebyshev `N` of the last discretisation (0 for an ODE: no history to discretise).
    pub nodes: usize,
    /// Largest relative residual over the reported roots.
    pub residual: f64,
    /// Candidates refined and dropped as spurious (in the last discretisation).
    pub spurious: usize,
    /// Discretisations evaluated (one per `N` tried), by either route.
    pub solves: usize,
    /// Of `solves`, those that needed the dense eigenvalue solve (the fast route was not
    /// applicable or could not certify its zeros).
    pub dense_solves: usize,
    /// `Ok`, or `NoConvergence` if the adaptive `N` reached `max_nodes` without the rightmost
    /// roots settling (the roots of the last `N` are still reported).
    pub status: Status,
}

impl Default for Spectrum {
    fn default() -> Self {
        Self {
            roots: Vec::new(),
            n_unstable: 0,
            nodes: 0,
            residual: 0.0,
            spurious: 0,
            solves: 0,
            dense_solves: 0,
            status: Status::Ok,
        }
    }
}

impl Spectrum {
    /// The rightmost root, if any was found.
    pub fn rightmost(&self) -> Option<Complex64> {
        self.roots.first().map(|r| r.value)
    }

    /// Real part of the rightmost root (`−∞` if none was found).
    pub fn spectral_abscissa(&self) -> f64 {
        self.rightmost().map_or(f64::NEG_INFINITY, |s| s.re)
    }
}

/// Reusable memory for [`rightmost_roots_with`]: after the first few points of a loop no call
/// allocates (buffers only grow when a larger `N` than ever before is needed).
pub struct Workspace {
    gen_scratch: GeneratorScratch,
    mat: Mat<f64>,
    re: Col<f64>,
    im: Col<f64>,
    stack: Option<MemBuffer>,
    stack_bytes: usize,
    cand: Vec<Complex64>,
    prev: Vec<Root>,
    dense: Vec<f64>,
    wr: Vec<f64>,
    wi: Vec<f64>,
    det_m: Vec<Complex64>,
    det_dm: Vec<Complex64>,
    det_scratch: Vec<Complex64>,
    pub(crate) fast: FastRoute,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("capacity", &self.mat.nrows())
            .field("stack_bytes", &self.stack_bytes)
            .finish()
    }
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            gen_scratch: GeneratorScratch::default(),
            mat: Mat::zeros(0, 0),
            re: Col::zeros(0),
            im: Col::zeros(0),
            stack: None,
            stack_bytes: 0,
            cand: Vec::new(),
            prev: Vec::new(),
            dense: Vec::new(),
            wr: Vec::new(),
            wi: Vec::new(),
            det_m: Vec::new(),
            det_dm: Vec::new(),
            det_scratch: Vec::new(),
            fast: FastRoute::default(),
        }
    }
}

impl Workspace {
    /// An empty workspace (grows on first use).
    pub fn new() -> Self {
        Self::default()
    }

    fn ensure(&mut self, n: usize, d: usize, faer: bool) {
        let z = Complex64::new(0.0, 0.0);
        for v in [&mut self.det_m, &mut self.det_dm, &mut self.det_scratch] {
            v.resize(d * d, z);
        }
        if self.mat.nrows() < n {
            self.mat = Mat::zeros(n, n);
            self.re = Col::zeros(n);
            self.im = Col::zeros(n);
        }
        if !faer {
            self.dense.resize(n * n, 0.0);
            self.wr.resize(n, 0.0);
            self.wi.resize(n, 0.0);
            return;
        }
        let req = evd::evd_scratch::<f64>(
            n,
            ComputeEigenvectors::No,
            ComputeEigenvectors::No,
            Par::Seq,
            Default::default(),
        );
        let bytes = req.size_bytes() + req.align_bytes();
        if self.stack.is_none() || self.stack_bytes < bytes {
            self.stack = Some(MemBuffer::new(req));
            self.stack_bytes = bytes;
        }
    }

    /// `det Δ(s)` and its derivative, without allocating.
    pub fn determinant(&mut self, dde: &LinearDde, s: Complex64) -> (Complex64, Complex64) {
        let d = dde.dim();
        let z = Complex64::new(0.0, 0.0);
        for v in [&mut self.det_m, &mut self.det_dm, &mut self.det_scratch] {
            v.resize(d * d, z);
        }
        dde.characteristic_matrix_into(s, &mut self.det_m);
        dde.characteristic_matrix_derivative_into(s, &mut self.det_dm);
        complex_det_and_derivative(d, &self.det_m, &self.det_dm, &mut self.det_scratch)
    }

    /// `det Δ(s)` alone (for the residual of a converged root), without allocating.
    fn det_only(&mut self, dde: &LinearDde, s: Complex64) -> Complex64 {
        let d = dde.dim();
        self.det_m.resize(d * d, Complex64::new(0.0, 0.0));
        dde.characteristic_matrix_into(s, &mut self.det_m);
        complex_det(d, &mut self.det_m)
    }

    /// Eigenvalues (`Im ≥ 0`, rightmost first) of the generator with `n` nodes into `self.cand`.
    fn eigenvalues(
        &mut self,
        dde: &LinearDde,
        n: usize,
        kind: Discretisation,
        solver: Eigensolver,
    ) -> Result<(), StabilityError> {
        let dim = generator_dim(dde, n, kind);
        let use_faer = match solver {
            Eigensolver::Auto => dim > FRANCIS_MAX_DIM,
            Eigensolver::Faer => true,
            Eigensolver::Francis => false,
        };
        self.ensure(dim, dde.dim(), use_faer);
        self.gen_scratch.build(
            dde,
            n,
            kind,
            self.mat.as_mut().submatrix_mut(0, 0, dim, dim),
        );
        self.cand.clear();
        if !use_faer {
            // row-major copy of Aᵀ (same eigenvalues)
            for j in 0..dim {
                for i in 0..dim {
                    self.dense[j * dim + i] = self.mat[(i, j)];
                }
            }
            crate::hqr::eigenvalues(
                dim,
                &mut self.dense[..dim * dim],
                &mut self.wr,
                &mut self.wi,
            )
            .map_err(|()| StabilityError::Eigenvalues { dim })?;
            for i in 0..dim {
                let (re, im) = (self.wr[i], self.wi[i]);
                if im >= 0.0 && re.is_finite() && im.is_finite() {
                    self.cand.push(Complex64::new(re, im));
                }
            }
            self.cand.sort_by(|a, b| b.re.total_cmp(&a.re));
            return Ok(());
        }
        let Some(buf) = self.stack.as_mut() else {
            return Err(StabilityError::Eigenvalues { dim });
        };
        let stack = MemStack::new(buf);
        evd::evd_real::<f64>(
            self.mat.as_ref().submatrix(0, 0, dim, dim),
            self.re.as_mut().subrows_mut(0, dim).as_diagonal_mut(),
            self.im.as_mut().subrows_mut(0, dim).as_diagonal_mut(),
            None,
            None,
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|_| StabilityError::Eigenvalues { dim })?;
        for i in 0..dim {
            let (re, im) = (self.re[i], self.im[i]);
            if im >= 0.0 && re.is_finite() && im.is_finite() {
                self.cand.push(Complex64::new(re, im));
            }
        }
        self.cand.sort_by(|a, b| b.re.total_cmp(&a.re));
        Ok(())
    }

    /// Newton on `det Δ(s) = 0` from `s0`; `Some(root)` if it converged (before the residual
    /// test).
    pub fn newton(
        &mut self,
        dde: &LinearDde,
        s0: Complex64,
        tol: f64,
        max_iter: usize,
    ) -> Option<Root> {
        self.newton_impl(dde, s0, tol, max_iter, false)
    }

    /// [`Workspace::newton`]; with `fast`, the iterations run on the scalar form of
    /// `det Δ` from the last built characteristic polynomial ([`crate::charpoly`], a few
    /// Horner steps instead of a complex LU per evaluation) until they converge, and the
    /// final steps (which decide convergence and the reported error) on the full `det Δ`
    /// (with the scalar form's derivative: only the value decides where Newton ends).
    pub(crate) fn newton_impl(
        &mut self,
        dde: &LinearDde,
        s0: Complex64,
        tol: f64,
        max_iter: usize,
        fast: bool,
    ) -> Option<Root> {
        let mut s = s0;
        let mut last = f64::INFINITY;
        // 0: scalar form; 1: full det Δ with the scalar form's derivative; 2: full det Δ and
        // derivative (the dense route)
        // (the scalar form's derivative needs the factor (τ/2)^{−d} to be representable)
        let factor = if fast {
            self.fast.poly.det_factor()
        } else {
            1.0
        };
        let mut phase = if fast && factor.is_normal() { 0 } else { 2 };
        // |z|: the dense route keeps `hypot`; the fast route skips its cost (no overflow
        // concern at |z| < 1e150)
        let abs = |z: Complex64| {
            if fast { z.norm_sqr().sqrt() } else { z.norm() }
        };
        for _ in 0..max_iter {
            let (f, df) = match phase {
                0 => self.fast.poly.det(dde, s),
                1 => {
                    let f = self.det_only(dde, s);
                    (f, self.fast.poly.det(dde, s).1 * factor)
                }
                _ => self.determinant(dde, s),
            };
            if f == Complex64::new(0.0, 0.0) {
                if phase == 0 {
                    phase = 1;
                    continue;
                }
                last = 0.0;
                break;
            }
            if abs(df).is_nan() || abs(df) == 0.0 {
                return None;
            }
            let mut step = f / df;
            let lim = 0.5 * abs(s).max(1.0);
            if abs(step) > lim {
                step *= lim / abs(step);
            }
            let size = abs(step);
            s -= step;
            if !(s.re.is_finite() && s.im.is_finite()) {
                return None;
            }
            let scale = abs(s).max(1.0);
            // converged, or at the rounding floor (a step no longer shrinking once tiny)
            let stalled = size <= tol * scale && size >= 0.5 * last;
            last = size;
            if size <= 1e-3 * tol * scale || stalled {
                if phase == 0 {
                    // polish and decide on the full determinant
                    phase = 1;
                    last = f64::INFINITY;
                    continue;
                }
                break;
            }
        }
        if last.is_nan() || last > tol * s.norm().max(1.0) {
            return None;
        }
        if s.im < 0.0 {
            s = s.conj();
        }
        if s.im.abs() <= tol * s.norm().max(1.0) {
            s.im = 0.0;
        }
        let residual = self.det_only(dde, s).norm() / dde.determinant_scale(s);
        Some(Root {
            value: s,
            residual,
            error: last,
            moved: (s - s0).norm(),
        })
    }

    /// Refine the candidates of the last dense eigenvalue solve into `out`.
    fn refine(&mut self, dde: &LinearDde, opts: &Options, out: &mut Spectrum) {
        let cand = std::mem::take(&mut self.cand);
        refine_core(&cand, opts, out, &mut |k| {
            self.newton(dde, cand[k], opts.tol, opts.max_newton)
        });
        finish(opts, out);
        self.cand = cand;
    }

    /// One discretisation level with `n` intervals: the fast route if it applies and certifies,
    /// else the dense eigenvalue solve; then refinement into `out`.
    fn evaluate(
        &mut self,
        dde: &LinearDde,
        n: usize,
        opts: &Options,
        out: &mut Spectrum,
    ) -> Result<(), StabilityError> {
        out.solves += 1;
        out.nodes = n;
        if let Some(j) = FastRoute::applies(dde, n, opts)
            && self.fast_level(dde, n, j, opts, out)
        {
            finish(opts, out);
            self.fast.keep_zeros_as_starts();
            return Ok(());
        }
        out.dense_solves += 1;
        self.eigenvalues(dde, n, opts.discretisation, opts.eigensolver)?;
        self.refine(dde, opts, out);
        let k = self.cand.len().min(8);
        self.fast.set_starts(&self.cand[..k]);
        Ok(())
    }
}

/// Where [`refine_core`] stopped.
pub(crate) struct Stop {
    /// Smallest real part of the kept roots (`+∞` if none).
    pub(crate) leftmost: f64,
    /// Real part of the candidate whose root was the `roots`-th kept (`None`: fewer kept).
    pub(crate) filled: Option<f64>,
}

/// Refine candidates (`Im ≥ 0`, real part descending) in order into `out.roots` (unsorted,
/// untruncated): `root_of(k)` is the Newton limit of candidate `k`. A candidate is kept if
/// Newton converged with a small residual and it is not a root already kept; refinement stops
/// once `roots` roots are kept and the next candidate lies left of both the line
/// `Re s = −settle_tol` and every kept root. (Not the imaginary axis itself: a coarse level's
/// eigenvalue can lie just left of the axis for a root just right of it, e.g. −3.0e-5 +
/// 0.9955i at N = 8 for the root 2.8e-5 + 0.9956i, and the unstable count would miss it.)
pub(crate) fn refine_core(
    cand: &[Complex64],
    opts: &Options,
    out: &mut Spectrum,
    root_of: &mut dyn FnMut(usize) -> Option<Root>,
) -> Stop {
    out.roots.clear();
    out.spurious = 0;
    let mut leftmost_kept = f64::INFINITY;
    let mut filled = None;
    for (k, c) in cand.iter().enumerate() {
        if out.roots.len() >= opts.roots && c.re < -opts.settle_tol && c.re < leftmost_kept {
            return Stop {
                leftmost: leftmost_kept,
                filled,
            };
        }
        let root = root_of(k).filter(|r| r.residual <= opts.residual_tol);
        let Some(root) = root else {
            out.spurious += 1;
            continue;
        };
        let dup_tol = 1e-6 * root.value.norm().max(1.0);
        if out
            .roots
            .iter()
            .any(|r| (r.value - root.value).norm() <= dup_tol)
        {
            out.spurious += 1;
            continue;
        }
        leftmost_kept = leftmost_kept.min(root.value.re);
        out.roots.push(root);
        if out.roots.len() == opts.roots {
            filled = Some(c.re);
        }
    }
    Stop {
        leftmost: leftmost_kept,
        filled,
    }
}

/// Sort and truncate the refined roots, count the unstable ones.
pub(crate) fn finish(opts: &Options, out: &mut Spectrum) {
    out.roots.sort_by(|a, b| {
        b.value
            .re
            .total_cmp(&a.value.re)
            .then(a.value.im.total_cmp(&b.value.im))
    });
    let n_pos = out.roots.iter().filter(|r| r.value.re > 0.0).count();
    out.roots.truncate(opts.roots.max(n_pos));
    out.n_unstable = out
        .roots
        .iter()
        .filter(|r| r.value.re > 0.0)
        .map(|r| if r.value.im == 0.0 { 1 } else { 2 })
        .sum();
    out.residual = out.roots.iter().fold(0.0, |m, r| m.max(r.residual));
}

fn same_roots(a: &[Root], b: &Spectrum, n_unstable_a: usize, tol: f64) -> bool {
    n_unstable_a == b.n_unstable
        && a.len() == b.roots.len()
        && a.iter()
            .zip(&b.roots)
            .all(|(x, y)| (x.value - y.value).norm() <= tol * x.value.norm().max(1.0))
}

/// The rightmost roots of `dde` (one call; allocates a [`Workspace`]).
///
/// ```
/// use dde::{LinearDde, Matrix};
/// // x' = −x(t − 1): rightmost roots W_k(−1), the first ≈ −0.3181 + 1.3372i
/// let dde = LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-1.0]]))]).unwrap();
/// let sp = stability::rightmost_roots(&dde, &stability::Options::default()).unwrap();
/// let s = sp.roots[0].value;
/// assert!((s.re + 0.318131505204764).abs() < 1e-10 && (s.im - 1.337235701430689).abs() < 1e-10);
/// assert_eq!(sp.n_unstable, 0);
/// ```
pub fn rightmost_roots(dde: &LinearDde, opts: &Options) -> Result<Spectrum, StabilityError> {
    let mut ws = Workspace::new();
    let mut out = Spectrum::default();
    rightmost_roots_with(dde, opts, &mut ws, &mut out)?;
    Ok(out)
}

/// The rightmost roots of `dde` into `out`, with reusable scratch `ws` (allocation-free once
/// `ws` and `out` have grown to the sizes a loop needs).
pub fn rightmost_roots_with(
    dde: &LinearDde,
    opts: &Options,
    ws: &mut Workspace,
    out: &mut Spectrum,
) -> Result<(), StabilityError> {
    opts.validate()?;
    out.solves = 0;
    out.dense_solves = 0;
    out.status = Status::Ok;
    ws.fast.forget_starts();
    if dde.terms().is_empty() {
        ws.eigenvalues(dde, 1, opts.discretisation, opts.eigensolver)?;
        out.solves = 1;
        out.dense_solves = 1;
        out.nodes = 0;
        ws.refine(dde, opts, out);
        return Ok(());
    }
    if let Some(n) = opts.nodes {
        return ws.evaluate(dde, n, opts, out);
    }
    let mut n = opts.min_nodes;
    let mut prev_unstable = 0;
    ws.prev.clear();
    let mut reach: Option<Option<RootReach>> = None;
    loop {
        ws.evaluate(dde, n, opts, out)?;
        let tau = dde.tau_max();
        let resolved = |r: &Root| r.value.norm() * tau <= opts.resolution * n as f64;
        // neither test counts before as many roots as requested were found: a coarse
        // discretisation may resolve just the first (two coarse ones may agree on it). A DDE
        // with fewer roots (degenerate, `det Δ` free of `e^{−sτ}`) runs to `max_nodes` and
        // reports what it found.
        let enough = out.roots.len() >= opts.roots;
        let settled = enough
            && out
                .roots
                .iter()
                .all(|r| resolved(r) && r.moved <= opts.settle_tol * r.value.norm().max(1.0));
        let agree = enough
            && out.solves > 1
            && out.roots.iter().all(resolved)
            && same_roots(&ws.prev, out, prev_unstable, opts.tol);
        if settled || agree {
            // a coarse N can settle on the roots it sees and miss a pair at a higher frequency
            // further right (t1 = 9.35: N = 8 reported −0.0340 ± 0.625i where the rightmost
            // pair is −0.0331 ± 1.237i, |s| τ = 11.6): where a root right of the reported
            // ones may lie beyond the resolved disc ([`RootReach`]), the argument principle
            // counts them, and a root counted there asks for the N whose disc reaches them all
            let needed = reach
                .get_or_insert_with(|| RootReach::new(dde))
                .as_ref()
                .and_then(|reach| unresolved_reach(dde, out, reach, opts, n));
            match needed {
                None => return Ok(()),
                Some(m) => {
                    ws.prev.clear();
                    ws.prev.extend_from_slice(&out.roots);
                    prev_unstable = out.n_unstable;
                    n = m.max(n + n.div_ceil(2)).min(opts.max_nodes);
                    continue;
                }
            }
        }
        if n >= opts.max_nodes {
            // keep the resolved prefix; fail only if not even the rightmost root is resolved
            let k = out.roots.iter().take_while(|r| resolved(r)).count();
            if k == 0 {
                // the N that the resolution test asks of the rightmost root found
                let needed = out
                    .roots
                    .first()
                    .map(|r| (r.value.norm() * tau / opts.resolution).ceil());
                let hint = match needed {
                    Some(m) if m.is_finite() => format!(
                        "; the root found there, {:.6} + {:.6}i, asks N ≥ {m} (raise max_nodes)",
                        out.roots[0].value.re, out.roots[0].value.im
                    ),
                    _ => String::new(),
                };
                out.status = Status::NoConvergence {
                    what: format!(
                        "rightmost root unresolved at N = {n} (max_nodes = {}){hint}",
                        opts.max_nodes
                    ),
                };
            } else {
                out.roots.truncate(k);
            }
            return Ok(());
        }
        ws.prev.clear();
        ws.prev.extend_from_slice(&out.roots);
        prev_unstable = out.n_unstable;
        n = (n + n.div_ceil(2)).min(opts.max_nodes);
    }
}

/// Largest count of [`unresolved_reach`] made, in evaluations of `det Δ` its contour needs at
/// the least ([`crate::reach::count_cost`]; about 10 µs): beyond it the line moves to the
/// rightmost root, or the check is not made. Where the last root lies far left of the delay's
/// scale the bound grows like `e^{−c τ}` and so does the contour (a box of |s| ≤ 100 for
/// `Re s ≥ −20` at τ = 0.5), for a check of a root that no one reads for stability.
const COUNT_EVALS_MAX: f64 = 150.0;

/// Evaluations a count may spend before it gives up (a contour that passes close to roots
/// halves its steps there).
const COUNT_BUDGET: usize = 1_200;

/// The `N` whose resolved disc reaches every root right of the reported ones, if such a root
/// may lie outside the disc of `n` ([`RootReach`]) and the argument principle counts roots
/// there other than the reported ones; `None` when the reported roots are complete. The line
/// is put just left of the last reported root (which certifies them all), or, where the
/// bound for that line asks more than `max_nodes` or a count costlier than
/// [`COUNT_EVALS_MAX`], just left of the rightmost one. No check is made where the bound, the
/// count or that `N` is out of reach for both.
fn unresolved_reach(
    dde: &LinearDde,
    out: &Spectrum,
    reach: &RootReach,
    opts: &Options,
    n: usize,
) -> Option<usize> {
    let tau = dde.tau_max();
    let disc = opts.resolution * n as f64 / tau;
    let anchors = [out.roots.last()?, out.roots.first()?];
    for anchor in anchors {
        // the line just left of the anchor, which is divided out of the count with the other
        // reported roots right of it
        let c = anchor.value.re - 1e-6 * anchor.value.norm().max(1.0);
        // 5 % for the rounding of the eigenvectors behind the bound
        let radius = 1.05 * reach.beyond(c, disc / 1.05)?;
        let m = (radius * tau / opts.resolution).ceil();
        if m.is_nan()
            || m > opts.max_nodes as f64
            || crate::reach::count_cost(tau, (c, radius), radius) > COUNT_EVALS_MAX
        {
            continue;
        }
        // the roots right of the line other than the reported ones
        let reported: Vec<Complex64> = out
            .roots
            .iter()
            .map(|r| r.value)
            .filter(|s| s.re >= anchor.value.re)
            .collect();
        let Some(others) = reach.count_others(dde, (c, radius), radius, COUNT_BUDGET, &reported)
        else {
            continue;
        };
        return (others > 0).then_some(m as usize);
    }
    None
}

/// All eigenvalues of a dense real matrix with the chosen solver (`Auto` as in [`Options`]).
/// A convenience for tests and comparisons; the solvers use their [`Workspace`].
pub fn dense_eigenvalues(
    a: faer::MatRef<'_, f64>,
    solver: Eigensolver,
) -> Result<Vec<Complex64>, StabilityError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(StabilityError::InvalidOption {
            name: "matrix",
            value: a.ncols() as f64,
            allowed: "square",
        });
    }
    let use_faer = match solver {
        Eigensolver::Auto => n > FRANCIS_MAX_DIM,
        Eigensolver::Faer => true,
        Eigensolver::Francis => false,
    };
    if use_faer {
        let e = a
            .eigenvalues()
            .map_err(|_| StabilityError::Eigenvalues { dim: n })?;
        return Ok(e.into_iter().map(|c| Complex64::new(c.re, c.im)).collect());
    }
    let mut dense: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
    let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
    crate::hqr::eigenvalues(n, &mut dense, &mut wr, &mut wi)
        .map_err(|()| StabilityError::Eigenvalues { dim: n })?;
    Ok(wr
        .into_iter()
        .zip(wi)
        .map(|(r, i)| Complex64::new(r, i))
        .collect())
}
