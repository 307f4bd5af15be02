//! Folds of periodic orbits continued in two parameters `(p1, p2)`: the fold-of-cycles curve,
//! by a minimally augmented system (Govaerts 2000, *Numerical Methods for Bifurcations of
//! Dynamical Equilibria*, SIAM, ch. 4; Doedel, Govaerts & Kuznetsov 2003, SIAM J. Numer. Anal.
//! 41, 401–435, for periodic orbits; MATCONT's `LPC`).
//!
//! With `y = (u, T, p1)` and the one-parameter collocation Jacobian (rows: collocation and
//! periodicity `F`, the phase condition `Ψ`; columns `u, T, p1`) bordered by a row `c`,
//!
//! ```text
//! M(y, p2) = [ F_u  F_T  F_p1 ]      M t = e_last,      g(y, p2) = t_p1,
//!            [ Ψ    0    0    ]
//!            [ c_u  c_T  c_p1 ]
//! ```
//!
//! `t` is the tangent of the one-parameter branch in `p1` scaled to `c·t = 1`, so `g`, its
//! `p1` component, vanishes exactly at the folds (turning points in `p1`). `M` is the Newton
//! matrix of the one-parameter continuation with `c` as its arclength row (same assembly, same
//! sparse LU), regular at a nondegenerate fold; `c` is the weighted unit tangent of the last
//! point (updated every Newton iteration: all `c` give the same zero set, and `g` only changes
//! by a smooth positive factor). The fold curve solves `F = 0`, `Ψ = 0`, `g = 0` in
//! `(u, T, p1, p2)` with pseudo-arclength. The gradient of `g` is exact:
//! `∂g/∂z = −sᵀ (∂M/∂z) t` with `Mᵀ s = e_last`, and since only the `F` rows of `M` depend on
//! the unknowns, `∂g/∂z = −∂/∂z [ s_Fᵀ F'(y, p2) t ]`: a second directional derivative, taken
//! per collocation point on hyper-dual numbers (one infinitesimal along `t`, eight at a time
//! along the local unknowns: the nodes of the point's own interval and of its delayed
//! intervals, `T`, `p1`, `p2`), with the position of the delayed points `(c − τ(p)/T) mod 1`
//! differentiated through the Lagrange basis. No finite differences enter the Newton matrix.
//!
//! Why minimally augmented rather than the standard augmented system (the null vector as
//! unknowns): the standard system doubles the sparse system and its factor, while this one
//! factorises the same matrix as one step of the one-parameter continuation. The Newton step
//! of the fold system needs no factorisation of its own: with `δ(u, T, p1) = z_r − δp2 z_2 +
//! γ t` (`M z_r = (−F, −Ψ, 0)`, `M z_2 = (F_p2, 0, 0)`) the `g` row and the arclength row
//! leave a 2 × 2 system for `(δp2, γ)` (block elimination with a nonsingular bordered matrix).
//! Per Newton iteration: one assembly, one sparse LU, four solves (one transposed), one
//! hyper-dual pass. Newton stops when its step is below [`Options::tol`] (relative), or when
//! the quadratic-convergence estimate of the next step, `δ_k³/δ_{k−1}²` (with `δ_k ≤ δ_{k−1}/10`),
//! is a hundred times below it, and the residual of `(F, Ψ)` is below it: the factorisation
//! that would only confirm convergence is saved (the numeric LU is three quarters of the cost).
//!
//! Ends of a curve: the orbit's size falls below [`FoldOptions::end_amplitude`] while
//! decreasing (the curve approaches a generalized Hopf (Bautin) point on a Hopf curve; the
//! parameters there are extrapolated quadratically in the squared size, to which both are
//! smooth functions near that point); a cusp (the `p2` component of the tangent changes sign:
//! with the transversality `F_p1 ∉ range F_(u,T)` the `p1` component vanishes there too, the
//! one-parameter fold degenerates and two folds in `p1` merge); leaving the box; the point
//! limit; a step below `step_min`.

use crate::branch::{
    Corrector, Extra, Orbit, Stats, check_options, check_orbit, next_step_by_newton, remesh,
};
use crate::colloc::{Layout, wrap};
use crate::floquet::Floquet;
use crate::mesh::Mesh;
use crate::problem::{AutoDiffProblem, FixedSecond, GenericProblem2};
use crate::{Options, PeriodicError};
use normal_form::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Options of the fold-curve continuation.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldOptions {
    /// Collocation, Newton, step control, mesh adaptation and `max_points` as for branches;
    /// `numerics.range` is the box in `p1`, `numerics.multipliers` computes Floquet
    /// multipliers at every curve point (default false here: an eigenvalue problem per point,
    /// not needed to follow the curve), and `numerics.step_max` is 0.05 (the points of a curve are the line a chart
    /// draws; a branch's default is larger).
    pub numerics: Options,
    /// The box in `p2` (default `(−1e300, 1e300)`).
    pub range2: (f64, f64),
    /// The curve ends at a generalized Hopf point when the orbit's size (largest half range of
    /// a component) falls below this while decreasing (default 0: 5 % of the size of the
    /// first point).
    pub end_amplitude: f64,
}

impl Default for FoldOptions {
    fn default() -> Self {
        Self {
            numerics: Options {
                multipliers: false,
                step_max: 0.05,
                ..Options::default()
            },
            range2: (-1e300, 1e300),
            end_amplitude: 0.0,
        }
    }
}

/// One point of a fold curve.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldPoint {
    /// The periodic orbit at the fold (its `param` is `p1`).
    pub orbit: Orbit,
    /// The second parameter `p2`.
    pub param2: f64,
    /// `(p1, p2)` components of the unit tangent of the curve (weighted norm).
    pub tangent: (f64, f64),
    /// The test function `g` at the last Newton iterate (0 at a fold; the Newton residual).
    pub test: f64,
    /// Newton iterations used.
    pub newton_iterations: usize,
    /// Floquet multipliers (when [`Options::multipliers`] is set).
    pub floquet: Option<Floquet>,
}

/// Why one direction of a fold curve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum FoldEnd {
    /// The orbit shrank to zero: a generalized Hopf point, extrapolated.
    GeneralizedHopf {
        /// `p1` there.
        param: f64,
        /// `p2` there.
        param2: f64,
        /// The period there (`2π/ω` of the Hopf point).
        period: f64,
    },
    /// The curve turned in `p2`: a cusp of folds (linear interpolation of the zero of the
    /// tangent's `p2` component).
    Cusp {
        /// `p1` there.
        param: f64,
        /// `p2` there.
        param2: f64,
    },
    /// The next point would leave the box.
    LeftBox {
        /// `p1` of the first point outside.
        param: f64,
        /// `p2` of the first point outside.
        param2: f64,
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

impl FoldEnd {
    /// `generalized_hopf`, `cusp`, `left_box`, `max_points`, `step_too_small`.
    pub fn class(&self) -> &'static str {
        match self {
            FoldEnd::GeneralizedHopf { .. } => "generalized_hopf",
            FoldEnd::Cusp { .. } => "cusp",
            FoldEnd::LeftBox { .. } => "left_box",
            FoldEnd::MaxPoints => "max_points",
            FoldEnd::StepTooSmall { .. } => "step_too_small",
        }
    }
}

/// One direction of a fold curve.
#[derive(Clone, Debug, PartialEq)]
pub struct FoldCurve {
    /// The points in curve order, the corrected start first.
    pub points: Vec<FoldPoint>,
    /// Why it ended.
    pub end: FoldEnd,
    /// Work statistics.
    pub stats: Stats,
}

/// The test function `g` and its exact gradient at one point (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct FoldTest {
    /// `g = t_p1` with `M t = e_last`.
    pub value: f64,
    /// `∂g/∂(u, T, p1, p2)`, profile first (node-major), then `T`, `p1`, `p2`.
    pub gradient: Vec<f64>,
}

/// Number of second-order directions per hyper-dual evaluation.
const HD: usize = 8;

/// `v + ε a + Σ_i η_i b_i + Σ_i ε η_i c_i` with `ε² = η_i η_j = 0`: evaluating `f` at
/// `y + ε t + Σ η_i e_i` gives `Df(y) t` in `a`, `Df(y) e_i` in `b_i` and `D²f(y)[t, e_i]` in
/// `c_i`, exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Hyper {
    v: f64,
    a: f64,
    b: [f64; HD],
    c: [f64; HD],
}

impl Hyper {
    #[inline]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        Self {
            v: f0,
            a: f1 * self.a,
            b: self.b.map(|x| f1 * x),
            c: std::array::from_fn(|i| f1 * self.c[i] + f2 * self.a * self.b[i]),
        }
    }
}

impl Add for Hyper {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            a: self.a + o.a,
            b: std::array::from_fn(|i| self.b[i] + o.b[i]),
            c: std::array::from_fn(|i| self.c[i] + o.c[i]),
        }
    }
}
impl Sub for Hyper {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}
impl Neg for Hyper {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self * -1.0
    }
}
impl Mul for Hyper {
    type Output = Self;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            a: self.a * o.v + self.v * o.a,
            b: std::array::from_fn(|i| self.b[i] * o.v + self.v * o.b[i]),
            c: std::array::from_fn(|i| {
                self.c[i] * o.v + self.a * o.b[i] + self.b[i] * o.a + self.v * o.c[i]
            }),
        }
    }
}
impl Div for Hyper {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let r = 1.0 / o.v;
        self * o.chain(r, -r * r, 2.0 * r * r * r)
    }
}
crate::problem::f64_shift_ops!(Hyper);
impl Mul<f64> for Hyper {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Self {
            v: self.v * o,
            a: self.a * o,
            b: self.b.map(|x| x * o),
            c: self.c.map(|x| x * o),
        }
    }
}
impl Scalar for Hyper {
    #[inline]
    fn cst(v: f64) -> Self {
        Self {
            v,
            a: 0.0,
            b: [0.0; HD],
            c: [0.0; HD],
        }
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    #[inline]
    fn abs(self) -> Self {
        if self.v > 0.0 {
            self
        } else if self.v < 0.0 {
            -self
        } else {
            Self::cst(0.0)
        }
    }
}

/// Scratch memory of [`second_order`].
struct SecondScratch {
    cols: Vec<usize>,
    vals: Vec<f64>,
    tloc: Vec<f64>,
    z: Vec<Hyper>,
    x: Vec<Hyper>,
    du: Vec<Hyper>,
    xd: Vec<Hyper>,
    f: Vec<Hyper>,
    l: Vec<Hyper>,
    tau: Vec<Hyper>,
    tau0: Vec<f64>,
}

/// At `(u, T, p1, p2)` and for the one-parameter tangent `t` (over `u, T, p1`) and collocation
/// multipliers `s` (one per row of `F`): the column `∂F/∂p2` into `fp2` and
/// `∇_(u,T,p1,p2) [ s·(F'(y) t) ]` into `grad` (length `n_profile + 3`).
#[allow(clippy::too_many_arguments)]
fn second_order<G: GenericProblem2>(
    prob: &G,
    mesh: &Mesh,
    lay: Layout,
    y: &[f64],
    p2: f64,
    t: &[f64],
    s: &[f64],
    fp2: &mut [f64],
    grad: &mut [f64],
) -> Result<(), PeriodicError> {
    let d = lay.d;
    let k = prob.n_delays();
    let m = mesh.degree();
    let np = lay.n_profile;
    let (period, p1) = (y[np], y[np + 1]);
    let delayed: Vec<usize> = prob
        .delayed_components()
        .iter()
        .enumerate()
        .filter_map(|(c, on)| on.then_some(c))
        .collect();
    let nloc = (m + 1) * (d + k * delayed.len()) + 3;
    let mut sc = SecondScratch {
        cols: vec![0; nloc],
        vals: vec![0.0; nloc],
        tloc: vec![0.0; nloc],
        z: vec![Hyper::cst(0.0); nloc],
        x: vec![Hyper::cst(0.0); d],
        du: vec![Hyper::cst(0.0); d],
        xd: vec![Hyper::cst(0.0); d * k],
        f: vec![Hyper::cst(0.0); d],
        l: vec![Hyper::cst(0.0); m + 1],
        tau: vec![Hyper::cst(0.0); k],
        tau0: vec![0.0; k],
    };
    prob.delays_generic([p1, p2], &mut sc.tau0);
    if sc.tau0.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(PeriodicError::NotFinite);
    }
    fp2.fill(0.0);
    grad.fill(0.0);
    let b = &mesh.basis;
    // (interval, offset c − w − t_id) of each delayed point
    let mut where_k = vec![(0usize, 0.0f64); k];
    for i in 0..mesh.intervals() {
        let h = mesh.h(i);
        let t0 = mesh.points()[i];
        for q in 0..m {
            let c = t0 + h * b.gauss[q];
            let lq = &b.l_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            let dlq = &b.dl_gauss[q * (m + 1)..(q + 1) * (m + 1)];
            // the local unknowns: own nodes, delayed nodes (delayed components), T, p1, p2
            let mut n = 0;
            for j in 0..=m {
                for cc in 0..d {
                    sc.cols[n] = (i * m + j) * d + cc;
                    n += 1;
                }
            }
            for (kk, wk) in where_k.iter_mut().enumerate() {
                let (sm, w) = wrap(c - sc.tau0[kk] / period);
                let (id, _) = mesh.locate(sm);
                *wk = (id, c - w - mesh.points()[id]);
                for j in 0..=m {
                    for &cc in &delayed {
                        sc.cols[n] = (id * m + j) * d + cc;
                        n += 1;
                    }
                }
            }
            sc.cols[n] = np;
            sc.cols[n + 1] = np + 1;
            sc.cols[n + 2] = np + 2;
            for z in 0..nloc {
                let col = sc.cols[z];
                sc.vals[z] = if col < np + 2 { y[col] } else { p2 };
                sc.tloc[z] = if col < np + 2 { t[col] } else { 0.0 };
            }
            let row0 = (i * m + q) * d;
            let srow = &s[row0..row0 + d];
            let mut start = 0;
            while start < nloc {
                for z in 0..nloc {
                    let mut hz = Hyper::cst(sc.vals[z]);
                    hz.a = sc.tloc[z];
                    if z >= start && z < start + HD {
                        hz.b[z - start] = 1.0;
                    }
                    sc.z[z] = hz;
                }
                // current state and derivative
                for cc in 0..d {
                    let (mut xv, mut dv) = (Hyper::cst(0.0), Hyper::cst(0.0));
                    for j in 0..=m {
                        let zz = sc.z[j * d + cc];
                        xv = xv + zz * lq[j];
                        dv = dv + zz * (dlq[j] / h);
                    }
                    sc.x[cc] = xv;
                    sc.du[cc] = dv;
                }
                let (tz, pz) = (sc.z[nloc - 3], [sc.z[nloc - 2], sc.z[nloc - 1]]);
                prob.delays_generic(pz, &mut sc.tau);
                let mut off = (m + 1) * d;
                for (kk, &(id, base)) in where_k.iter().enumerate() {
                    let theta = (Hyper::cst(base) - sc.tau[kk] / tz) / mesh.h(id);
                    b.eval_generic(theta, &mut sc.l);
                    for cc in 0..d {
                        sc.xd[kk * d + cc] = Hyper::cst(0.0);
                    }
                    // components that do not enter delayed: their values, no derivatives
                    for cc in 0..d {
                        if !delayed.contains(&cc) {
                            let mut v = 0.0;
                            for j in 0..=m {
                                v += sc.l[j].v * y[(id * m + j) * d + cc];
                            }
                            sc.xd[kk * d + cc] = Hyper::cst(v);
                        }
                    }
                    for j in 0..=m {
                        for &cc in &delayed {
                            sc.xd[kk * d + cc] = sc.xd[kk * d + cc] + sc.l[j] * sc.z[off];
                            off += 1;
                        }
                    }
                }
                prob.rhs_generic(&sc.x, &sc.xd, pz, &mut sc.f);
                for cc in 0..d {
                    let r = sc.du[cc] - tz * sc.f[cc];
                    if !(r.v.is_finite() && r.c.iter().all(|v| v.is_finite())) {
                        return Err(PeriodicError::NotFinite);
                    }
                    for dir in 0..HD.min(nloc - start) {
                        let z = start + dir;
                        let col = sc.cols[z];
                        if col == np + 2 {
                            fp2[row0 + cc] += r.b[dir];
                        }
                        grad[col] += srow[cc] * r.c[dir];
                    }
                }
                start += HD;
            }
        }
    }
    Ok(())
}

/// The fixed extra equation of a fold-curve Newton step.
enum Extra2<'a> {
    /// `⟨a, Y − Y0⟩ = 0` (pseudo-arclength; `a` weighted).
    Arclength { a: &'a [f64], y0: &'a [f64] },
    /// `p2 = value`.
    FixParam2(f64),
}

/// The solves with the bordered matrix `M` at one point.
struct Bordered {
    /// `M⁻¹ e_last` (over `u, T, p1`).
    t: Vec<f64>,
    /// `∇g` over `(u, T, p1, p2)`.
    grad: Vec<f64>,
    /// `∂F/∂p2`.
    fp2: Vec<f64>,
}

/// What one converged Newton correction of the fold system leaves for the tangent.
struct Last {
    /// `M⁻¹ e_last` (unnormalised one-parameter tangent).
    t: Vec<f64>,
    /// `M⁻¹ (F_p2, 0, 0)`.
    z2: Vec<f64>,
    /// `∇g`.
    grad: Vec<f64>,
    /// `g`.
    g: f64,
}

/// The fold-curve machinery on one mesh: a one-parameter corrector of the problem at the
/// current `p2` plus the border vector.
struct FoldCorrector<'v, 'p, G: GenericProblem2> {
    c: Corrector<'v, AutoDiffProblem<FixedSecond<'p, G>>>,
    view: &'v AutoDiffProblem<FixedSecond<'p, G>>,
    /// the unit one-parameter null direction (over `u, T, p1`) that borders `M`
    null: Vec<f64>,
}

impl<'v, 'p, G: GenericProblem2> FoldCorrector<'v, 'p, G> {
    fn n1(&self) -> usize {
        self.c.lay.n()
    }

    fn dot_w2(&self, a: &[f64], b: &[f64]) -> f64 {
        let n1 = self.n1();
        self.c.dot_w(&a[..n1], &b[..n1]) + a[n1] * b[n1]
    }

    fn weighted2(&self, v: &[f64]) -> Vec<f64> {
        let n1 = self.n1();
        let mut a = self.c.weighted(&v[..n1]);
        a.push(v[n1]);
        a
    }

    fn normalise2(&self, v: &mut [f64]) {
        let n = self.dot_w2(v, v).sqrt();
        for x in v.iter_mut() {
            *x /= n;
        }
    }

    /// Factorise `M` at `Y` and return `g`, `∇g`, `t`, and the residual rows `(F, Ψ)`.
    fn test(
        &mut self,
        yy: &[f64],
        prow: &[f64],
        pref: f64,
        border: &[f64],
        full: &mut Vec<f64>,
    ) -> Result<Bordered, PeriodicError> {
        let n1 = self.n1();
        let np = self.c.lay.n_profile;
        let na = self.c.n_aug();
        self.view.0.p2.set(yy[n1]);
        self.c.system(
            &yy[..n1],
            prow,
            pref,
            &Extra::Arclength {
                wv: border,
                y0: &yy[..n1],
            },
            true,
            full,
        )?;
        self.c
            .solver
            .factor(na, &self.c.triplets)
            .map_err(|_| PeriodicError::Singular)?;
        self.c.iterations += 1;
        let mut ts = faer::Mat::<f64>::zeros(na, 1);
        ts[(n1 - 1, 0)] = 1.0;
        self.c.solver.solve_in_place(&mut ts);
        let mut ss = faer::Mat::<f64>::zeros(na, 1);
        ss[(n1 - 1, 0)] = 1.0;
        self.c.solver.solve_transpose_in_place(&mut ss);
        let t: Vec<f64> = (0..n1).map(|i| ts[(i, 0)]).collect();
        let s: Vec<f64> = (0..np).map(|i| ss[(i, 0)]).collect();
        if t.iter().chain(&s).any(|v| !v.is_finite()) {
            return Err(PeriodicError::Singular);
        }
        let mut fp2 = vec![0.0; np];
        let mut grad = vec![0.0; n1 + 1];
        second_order(
            self.view.0.problem,
            &self.c.mesh,
            self.c.lay,
            &yy[..n1],
            yy[n1],
            &t,
            &s,
            &mut fp2,
            &mut grad,
        )?;
        for v in grad.iter_mut() {
            *v = -*v;
        }
        Ok(Bordered { t, grad, fp2 })
    }

    /// Newton on `(F, Ψ, g, extra) = 0` from `yy`, phase against `(prow, pref)`.
    fn newton(
        &mut self,
        yy: &mut [f64],
        prow: &[f64],
        pref: f64,
        extra: &Extra2,
    ) -> Result<(usize, Last), PeriodicError> {
        let n1 = self.n1();
        let np = self.c.lay.n_profile;
        let na = self.c.n_aug();
        let mut full = Vec::with_capacity(n1);
        let mut prev_step = f64::INFINITY;
        for it in 1..=self.c.max_newton {
            let border = self.c.weighted(&self.null);
            let Bordered { t, grad, fp2 } = self.test(yy, prow, pref, &border, &mut full)?;
            let g = t[n1 - 1];
            let mut rhs = faer::Mat::<f64>::zeros(na, 2);
            for r in 0..=np {
                rhs[(r, 0)] = -full[r];
            }
            for (r, v) in fp2.iter().enumerate() {
                rhs[(r, 1)] = *v;
            }
            self.c.solver.solve_in_place(&mut rhs);
            let zr: Vec<f64> = (0..n1).map(|i| rhs[(i, 0)]).collect();
            let z2: Vec<f64> = (0..n1).map(|i| rhs[(i, 1)]).collect();
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let gz = &grad[..n1];
            let (a11, a12, b1) = (grad[n1] - dot(gz, &z2), dot(gz, &t), -g - dot(gz, &zr));
            let (a21, a22, b2) = match extra {
                Extra2::Arclength { a, y0 } => {
                    let ra: f64 = a
                        .iter()
                        .zip(yy.iter().zip(y0.iter()))
                        .map(|(w, (p, q))| w * (p - q))
                        .sum();
                    (
                        a[n1] - dot(&a[..n1], &z2),
                        dot(&a[..n1], &t),
                        -ra - dot(&a[..n1], &zr),
                    )
                }
                Extra2::FixParam2(v) => (1.0, 0.0, -(yy[n1] - v)),
            };
            let det = a11 * a22 - a12 * a21;
            if !(det.is_finite() && det != 0.0) {
                return Err(PeriodicError::Singular);
            }
            let dp2 = (b1 * a22 - a12 * b2) / det;
            let gam = (a11 * b2 - a21 * b1) / det;
            let mut smax = dp2.abs();
            for i in 0..n1 {
                let dz = zr[i] - dp2 * z2[i] + gam * t[i];
                if !dz.is_finite() {
                    return Err(PeriodicError::Singular);
                }
                yy[i] += dz;
                smax = smax.max(dz.abs());
            }
            yy[n1] += dp2;
            // the new one-parameter null direction borders the next M
            let mut nt = t.clone();
            self.c.normalise(&mut nt);
            self.null = nt;
            let ymax = yy.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let tol = self.c.tol * (1.0 + ymax);
            // the step is below tolerance, or quadratic convergence (δ_{k+1} ≈ δ_k³/δ_{k−1}²)
            // puts the next one a hundred times below it
            let next = smax * (smax / prev_step).powi(2);
            let converged = smax <= tol || (smax <= 0.1 * prev_step && next <= 0.01 * tol);
            prev_step = smax;
            if converged {
                self.view.0.p2.set(yy[n1]);
                self.c.system(
                    &yy[..n1],
                    prow,
                    pref,
                    &Extra::FixParam(yy[n1 - 1]),
                    false,
                    &mut full,
                )?;
                let r = full[..=np].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if r <= tol {
                    return Ok((it, Last { t, z2, grad, g }));
                }
            }
            if smax > 1e6 * (1.0 + ymax) {
                break;
            }
        }
        Err(PeriodicError::NoConvergence {
            what: format!("fold Newton within {} iterations", self.c.max_newton),
        })
    }

    /// The unit tangent of the fold curve from the last Newton quantities: the null vector of
    /// `(F, Ψ, g)'` with `⟨a, ·⟩ = 1`, oriented along `prev` (in the weighted norm).
    fn tangent(&self, last: &Last, a: &[f64], prev: &[f64]) -> Result<Vec<f64>, PeriodicError> {
        let n1 = self.n1();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
        let gz = &last.grad[..n1];
        let (a11, a12) = (last.grad[n1] - dot(gz, &last.z2), dot(gz, &last.t));
        let (a21, a22) = (a[n1] - dot(&a[..n1], &last.z2), dot(&a[..n1], &last.t));
        let det = a11 * a22 - a12 * a21;
        if !(det.is_finite() && det != 0.0) {
            return Err(PeriodicError::Singular);
        }
        let dp2 = -a12 / det;
        let gam = a11 / det;
        let mut v: Vec<f64> = (0..n1)
            .map(|i| -dp2 * last.z2[i] + gam * last.t[i])
            .collect();
        v.push(dp2);
        if v.iter().any(|x| !x.is_finite()) {
            return Err(PeriodicError::Singular);
        }
        self.normalise2(&mut v);
        if self.dot_w2(&v, prev) < 0.0 {
            for x in v.iter_mut() {
                *x = -*x;
            }
        }
        Ok(v)
    }

    /// Correct the prediction `base + h v` (arclength along `v`, phase against `base`).
    fn step(
        &mut self,
        base: &[f64],
        v: &[f64],
        h: f64,
    ) -> Result<(Vec<f64>, Vec<f64>, usize, f64), PeriodicError> {
        let ypred: Vec<f64> = base.iter().zip(v).map(|(a, b)| a + h * b).collect();
        let a = self.weighted2(v);
        let (prow, pref) = self.c.phase(base);
        let mut y = ypred.clone();
        let saved = self.null.clone();
        let res = self.newton(
            &mut y,
            &prow,
            pref,
            &Extra2::Arclength { a: &a, y0: &ypred },
        );
        let (it, last) = match res {
            Ok(r) => r,
            Err(e) => {
                self.null = saved;
                return Err(e);
            }
        };
        let t = self.tangent(&last, &a, v)?;
        Ok((y, t, it, last.g))
    }

    fn point(
        &mut self,
        template: &Orbit,
        y: &[f64],
        tangent: &[f64],
        it: usize,
        g: f64,
        multipliers: bool,
    ) -> FoldPoint {
        let n1 = self.n1();
        self.view.0.p2.set(y[n1]);
        let floquet = multipliers.then(|| self.c.floquet(&y[..n1])).flatten();
        let mut orbit = template.with(&y[..n1]);
        orbit.mesh = self.c.mesh.clone();
        FoldPoint {
            orbit,
            param2: y[n1],
            tangent: (tangent[n1 - 1], tangent[n1]),
            test: g,
            newton_iterations: it,
            floquet,
        }
    }
}

fn check_fold_options(opts: &FoldOptions) -> Result<(), PeriodicError> {
    check_options(&opts.numerics)?;
    let (a, b) = opts.range2;
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(PeriodicError::InvalidOption {
            name: "range2",
            value: b - a,
            allowed: "finite with range2.0 < range2.1",
        });
    }
    if !(opts.end_amplitude.is_finite() && opts.end_amplitude >= 0.0) {
        return Err(PeriodicError::InvalidOption {
            name: "end_amplitude",
            value: opts.end_amplitude,
            allowed: "finite and >= 0",
        });
    }
    Ok(())
}

fn check_start<G: GenericProblem2>(
    view: &AutoDiffProblem<FixedSecond<'_, G>>,
    orbit: &Orbit,
    param2: f64,
) -> Result<(), PeriodicError> {
    check_orbit(view, orbit)?;
    if !param2.is_finite() {
        return Err(PeriodicError::NotFinite);
    }
    Ok(())
}

/// A first border: the one-parameter tangent direction from `M` bordered by the period and
/// mean-profile direction, improved once.
fn initial_null<G: GenericProblem2>(
    fc: &mut FoldCorrector<'_, '_, G>,
    yy: &[f64],
) -> Result<(), PeriodicError> {
    let n1 = fc.n1();
    let np = fc.c.lay.n_profile;
    let mut null = vec![1.0; n1];
    null[np + 1] = 0.0;
    fc.c.normalise(&mut null);
    fc.null = null;
    let (prow, pref) = fc.c.phase(yy);
    let mut full = Vec::new();
    for _ in 0..2 {
        let border = fc.c.weighted(&fc.null);
        let mut t = fc.test(yy, &prow, pref, &border, &mut full)?.t;
        fc.c.normalise(&mut t);
        fc.null = t;
    }
    Ok(())
}

/// The test function `g` and its exact gradient at `(orbit, param2)`, with `M` bordered by
/// `border` (over `u, T, p1`; any vector not orthogonal to the one-parameter tangent) and the
/// phase condition against `reference` (same mesh). For checks of the derivatives.
pub fn fold_test<G: GenericProblem2>(
    prob: &G,
    orbit: &Orbit,
    param2: f64,
    reference: &Orbit,
    border: &[f64],
) -> Result<FoldTest, PeriodicError> {
    let view = AutoDiffProblem(FixedSecond {
        problem: prob,
        p2: std::cell::Cell::new(param2),
    });
    check_start(&view, orbit, param2)?;
    check_orbit(&view, reference)?;
    let opts = Options::default();
    let c = Corrector::new(&view, orbit.mesh.clone(), &opts);
    let n1 = c.lay.n();
    if border.len() != n1 || reference.mesh != orbit.mesh {
        return Err(PeriodicError::DimensionMismatch {
            name: "border / reference mesh",
            got: border.len(),
            expected: n1,
        });
    }
    let mut fc = FoldCorrector {
        c,
        view: &view,
        null: vec![0.0; n1],
    };
    let (prow, pref) = fc.c.phase(&reference.to_vec());
    let mut yy = orbit.to_vec();
    yy.push(param2);
    let mut full = Vec::new();
    let b = fc.test(&yy, &prow, pref, border, &mut full)?;
    Ok(FoldTest {
        value: b.t[n1 - 1],
        gradient: b.grad,
    })
}

/// Correct a fold of cycles at a fixed `param2`: `guess` (e.g. a refined fold of a
/// one-parameter branch in `p1`, its `param` being `p1`) is corrected with `p1` free to
/// `F = 0`, `Ψ = 0`, `g = 0`. Only the mesh of `guess` is used.
pub fn correct_fold<G: GenericProblem2>(
    prob: &G,
    guess: &Orbit,
    param2: f64,
    opts: &FoldOptions,
) -> Result<FoldPoint, PeriodicError> {
    check_fold_options(opts)?;
    let view = AutoDiffProblem(FixedSecond {
        problem: prob,
        p2: std::cell::Cell::new(param2),
    });
    check_start(&view, guess, param2)?;
    let c = Corrector::new(&view, guess.mesh.clone(), &opts.numerics);
    let n1 = c.lay.n();
    let mut fc = FoldCorrector {
        c,
        view: &view,
        null: vec![0.0; n1],
    };
    let (y, it, last) = start(&mut fc, guess, param2)?;
    let mut e = vec![0.0; n1 + 1];
    e[n1] = 1.0;
    let t = fc.tangent(&last, &e, &e)?;
    Ok(fc.point(guess, &y, &t, it, last.g, opts.numerics.multipliers))
}

fn start<G: GenericProblem2>(
    fc: &mut FoldCorrector<'_, '_, G>,
    guess: &Orbit,
    param2: f64,
) -> Result<(Vec<f64>, usize, Last), PeriodicError> {
    let mut y = guess.to_vec();
    y.push(param2);
    initial_null(fc, &y)?;
    let (prow, pref) = fc.c.phase(&y);
    let (it, last) = fc.newton(&mut y, &prow, pref, &Extra2::FixParam2(param2))?;
    Ok((y, it, last))
}

/// Continue the fold curve through the fold `fold` (an orbit at a fold in `p1` at
/// `p2 = param2`; corrected first) in the direction of increasing (`direction > 0`) or
/// decreasing `p2`, until one of the ends of [`FoldEnd`].
pub fn continue_fold<G: GenericProblem2>(
    prob: &G,
    fold: &Orbit,
    param2: f64,
    direction: f64,
    opts: &FoldOptions,
) -> Result<FoldCurve, PeriodicError> {
    check_fold_options(opts)?;
    let o = &opts.numerics;
    let view = AutoDiffProblem(FixedSecond {
        problem: prob,
        p2: std::cell::Cell::new(param2),
    });
    check_start(&view, fold, param2)?;
    for (name, v, (lo, hi)) in [
        ("start p1", fold.param, o.range),
        ("start p2", param2, opts.range2),
    ] {
        if !(v >= lo && v <= hi) {
            return Err(PeriodicError::InvalidOption {
                name,
                value: v,
                allowed: "inside the box",
            });
        }
    }
    let c = Corrector::new(&view, fold.mesh.clone(), o);
    let n1 = c.lay.n();
    let mut fc = FoldCorrector {
        c,
        view: &view,
        null: vec![0.0; n1],
    };
    let (mut y, it0, last) = start(&mut fc, fold, param2)?;
    let mut e = vec![0.0; n1 + 1];
    e[n1] = if direction >= 0.0 { 1.0 } else { -1.0 };
    let mut v = fc.tangent(&last, &e, &e)?;
    let mut template = fold.clone();
    let mut stats = Stats::default();
    let mut points = vec![fc.point(&template, &y, &v, it0, last.g, o.multipliers)];
    let size0 = points[0].orbit.size();
    let end_amp = if opts.end_amplitude > 0.0 {
        opts.end_amplitude
    } else {
        0.05 * size0
    };
    let mut h = o.step;
    let end = loop {
        if o.adapt {
            let mut null = fc.null.clone();
            if let Some(new) = remesh(&mut fc.c, o, &mut [&mut y, &mut v, &mut null]) {
                fc.normalise2(&mut v);
                fc.c.normalise(&mut null);
                fc.null = null;
                template.mesh = new;
                stats.mesh_adaptations += 1;
            }
        }
        if points.len() >= o.max_points {
            break FoldEnd::MaxPoints;
        }
        let (yn, tn, it, g) = match fc.step(&y, &v, h) {
            Ok(r) => r,
            Err(e) => {
                stats.rejected_steps += 1;
                h *= 0.5;
                if h < o.step_min {
                    break FoldEnd::StepTooSmall {
                        step: h,
                        why: e.to_string(),
                    };
                }
                continue;
            }
        };
        let angle = fc.dot_w2(&v, &tn).clamp(-1.0, 1.0).acos();
        if angle > o.max_angle && h > o.step_min * 2.0 {
            stats.rejected_steps += 1;
            h *= 0.5;
            continue;
        }
        let (p1, p2) = (yn[n1 - 1], yn[n1]);
        if p1 < o.range.0 || p1 > o.range.1 || p2 < opts.range2.0 || p2 > opts.range2.1 {
            break FoldEnd::LeftBox {
                param: p1,
                param2: p2,
            };
        }
        let pt = fc.point(&template, &yn, &tn, it, g, o.multipliers);
        let size = pt.orbit.size();
        let prev_size = points.last().map(|p| p.orbit.size()).unwrap_or(size);
        points.push(pt);
        if v[n1] * tn[n1] < 0.0 {
            let f = v[n1] / (v[n1] - tn[n1]);
            break FoldEnd::Cusp {
                param: y[n1 - 1] + f * (p1 - y[n1 - 1]),
                param2: y[n1] + f * (p2 - y[n1]),
            };
        }
        y = yn;
        v = tn;
        if points.len() > 3 && size < end_amp && size < prev_size {
            break generalized_hopf(&points);
        }
        h = next_step_by_newton(h, it, angle, o);
    };
    stats.newton_iterations = fc.c.iterations;
    stats.symbolic_factorisations = fc.c.solver.symbolic_count;
    Ok(FoldCurve { points, end, stats })
}

/// The end at a generalized Hopf point: `p1`, `p2` and the period as quadratics in the
/// squared orbit size through the last three points, at size 0.
fn generalized_hopf(points: &[FoldPoint]) -> FoldEnd {
    let last = &points[points.len() - 3..];
    let x: Vec<f64> = last.iter().map(|p| p.orbit.size().powi(2)).collect();
    let at0 = |f: &dyn Fn(&FoldPoint) -> f64| -> f64 {
        (0..3)
            .map(|i| {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                f(&last[i]) * x[j] * x[k] / ((x[i] - x[j]) * (x[i] - x[k]))
            })
            .sum()
    };
    FoldEnd::GeneralizedHopf {
        param: at0(&|p| p.orbit.param),
        param2: at0(&|p| p.param2),
        period: at0(&|p| p.orbit.period),
    }
}
