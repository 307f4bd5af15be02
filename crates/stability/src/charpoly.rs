//! The characteristic polynomial of the reduced generator when exactly one state component is
//! delayed (`m = 1`, e.g. only `x` in the LuGre linearisation), a guarded half-plane zero count
//! (Routh), and a zero finder (Laguerre with implicit deflation): the ingredients of the
//! certified fast path of [`crate::rightmost_roots_with`] that avoids the dense eigenvalue
//! solve.
//!
//! ## The polynomial
//!
//! Let component `j` be the only delayed one, `a_k = A_k e_j` (column `j` of `A_k`), and
//! `x_k = 1 − 2τ_k/τ` the Chebyshev abscissa of `θ = −τ_k` (`τ = τ_max`). Work in the scaled
//! variable `w = sτ/2`, in which the history rows of the reduced generator `X`
//! ([`crate::generator`]) are parameter-free: an eigenvector `(φ_0, h)` of `X` with eigenvalue
//! `s` satisfies
//!
//! ```text
//! s φ_0   = A_0 φ_0 + Σ_k a_k p(x_k)                   (row 0, p: the interpolant of (φ_{0,j}, h))
//! w p(x_i) = p'(x_i),  i = 1..N                        (history rows, D = d/dx on the nodes)
//! ```
//!
//! so `p' − w p`, a polynomial of degree `N`, vanishes at the nodes `x_1, …, x_N`:
//! `p' − w p = C ω` with `ω(x) = Π_{i=1}^{N} (x − x_i)`. Its polynomial solution is
//! `p = −C Σ_{i=0}^{N} ω^{(i)} / w^{i+1}` (check: `p' − w p = C ω`), hence with `p(1) = φ_{0,j}`
//!
//! ```text
//! p(x_k) = r_k(w) φ_{0,j},    r_k(w) = n_k(w) / δ(w),    n_k(w) = Σ_{i=0}^{N} ω^{(i)}(x_k) w^{N−i},
//!                                                         δ(w)  = n(w) at x = 1.
//! ```
//!
//! `r_k` is the collocation's rational approximation of `e^{−2w τ_k/τ} = e^{−sτ_k}`; `δ` is,
//! up to the factor `ω(1)`, `det(wI − D_{1..N,1..N})`, the denominator cached per `N`, and so is
//! `n_k` for `τ_k = τ` (`x_k = −1`, the LuGre case); other abscissae cost `O(N²)` per call. The
//! derivatives `ω^{(i)}(x) = i! · [t^i] Π (t + x − x_i)` come from the Taylor coefficients of the
//! product, multiplied out factor by factor.
//!
//! Row 0 then reads `(sI − A_0 − Σ_k a_k r_k e_jᵀ) φ_0 = 0`, a rank-one update of `sI − A_0`, and
//! the matrix determinant lemma gives, with `Ã = (τ/2) A_0`, `ã_k = (τ/2) a_k`,
//!
//! ```text
//! P_N(w) = p̃(w) δ(w) − Σ_k ũ_k(w) n_k(w),   p̃ = det(wI − Ã),   ũ_k = e_jᵀ adj(wI − Ã) ã_k,
//! ```
//!
//! of degree `d + N` (leading coefficient `ω(1) > 0`): its zeros are exactly the eigenvalues of
//! the reduced generator, `s = 2w/τ` (`det(sI − X) ∝ P_N`, by the Schur complement on the history
//! block). `p̃` and `adj(wI − Ã) = Σ B_i w^{d−1−i}` come from the Faddeev–LeVerrier recursion
//! (`d` is small; it is only used for `d ≤ 8`). Building `P_N` costs `O(d⁴ + dN + N²)` instead of
//! the `O((d+N)³)` of a dense eigenvalue solve. The tests below check it against the
//! characteristic polynomial of the generator matrix.
//!
//! ## Rounding-error bounds and the guarded count
//!
//! Every coefficient is computed a second time by the same straight-line program on absolute
//! values (`|Ã|`, `|x − x_i|`, no subtraction); for a program of depth `L` the computed
//! coefficient then differs from the exact one by at most `γ_L` times that value
//! (`γ_L = Lu/(1 − Lu)`, Higham, *Accuracy and Stability*, §3). The Taylor shift to a line
//! `Re w = σ` (repeated synthetic division) is bounded the same way. The number of zeros right
//! of the line is the number of sign changes in the first column of the Routh array of the
//! shifted polynomial (Routh 1877; Gantmacher, *Theory of Matrices* II, ch. XV); every entry
//! carries a first-order running error bound (Higham §3.3), and the count is reported only if
//! each first-column entry exceeds its bound a hundredfold — so the count is that of every
//! polynomial within the coefficient error bounds. Otherwise (a zero close to the line, or the
//! Routh array's notorious error growth for larger `N`) the answer is "unknown" and the caller
//! falls back to the dense eigenvalue solve.

use crate::chebyshev::nodes_into;
use dde::{Complex64, LinearDde};

/// Unit roundoff.
const U: f64 = f64::EPSILON / 2.0;

/// Largest state dimension for which the Faddeev–LeVerrier recursion is used.
pub(crate) const MAX_DIM: usize = 8;

/// `γ_L = L u / (1 − L u)`.
fn gamma(l: usize) -> f64 {
    let lu = l as f64 * U;
    lu / (1.0 - lu)
}

/// `ω^{(i)}(x)`, `i = 0..=N`, into `h` (so that `h` holds `n(w)` highest power first), and the
/// same program on absolute values into `h_abs`. `diff(i)` is `x − x_i`.
fn taylor_into(n: usize, diff: impl Fn(usize) -> f64, h: &mut [f64], h_abs: &mut [f64]) {
    // lowest-first Taylor coefficients of Π (t + x − x_i)
    h[..=n].fill(0.0);
    h_abs[..=n].fill(0.0);
    h[0] = 1.0;
    h_abs[0] = 1.0;
    for i in 1..=n {
        let c = diff(i);
        let ca = c.abs();
        // multiply by (t + c): degree i
        for k in (1..=i).rev() {
            h[k] = h[k - 1] + c * h[k];
            h_abs[k] = h_abs[k - 1] + ca * h_abs[k];
        }
        h[0] *= c;
        h_abs[0] *= ca;
    }
    let mut f = 1.0;
    for k in 1..=n {
        f *= k as f64;
        h[k] *= f;
        h_abs[k] *= f;
    }
}

/// The nodes and the `N`-only polynomials `δ`, `n` at `x = −1` of one `N`.
#[derive(Clone, Debug, Default)]
struct PerN {
    n: usize,
    nodes: Vec<f64>,
    delta: Vec<f64>,
    delta_abs: Vec<f64>,
    end: Vec<f64>,
    end_abs: Vec<f64>,
}

/// The Faddeev–LeVerrier recursion on a `d × d` matrix `A`: `B_0 = I`,
/// `c_k = −tr(A B_{k−1})/k`, `B_k = A B_{k−1} + c_k I`, so that
/// `det(wI − A) = w^d + Σ_k c_k w^{d−k}` and `adj(wI − A) = Σ_{i<d} B_i w^{d−1−i}`; every
/// value also by the same program on absolute values (the rounding-error bounds). Only row
/// `j` of each `B_i` is kept (the delayed component's).
#[derive(Clone, Debug, Default)]
pub(crate) struct Adjugate {
    b: Vec<f64>,
    b_abs: Vec<f64>,
    ab: Vec<f64>,
    ab_abs: Vec<f64>,
    /// Row `j` of `B_i` at `i·d`.
    pub(crate) rows: Vec<f64>,
    pub(crate) rows_abs: Vec<f64>,
    /// `1, c_1, …, c_d`: `det(wI − A)`, highest power first.
    pub(crate) p: Vec<f64>,
    pub(crate) p_abs: Vec<f64>,
}

impl Adjugate {
    /// The recursion on the row-major `a`, keeping rows `j`.
    pub(crate) fn compute(&mut self, a: &[f64], d: usize, j: usize) {
        for v in [&mut self.b, &mut self.b_abs, &mut self.ab, &mut self.ab_abs] {
            v.resize(d * d, 0.0);
        }
        self.rows.resize(d * d, 0.0);
        self.rows_abs.resize(d * d, 0.0);
        self.p.resize(d + 1, 0.0);
        self.p_abs.resize(d + 1, 0.0);
        self.b.fill(0.0);
        self.b_abs.fill(0.0);
        for i in 0..d {
            self.b[i * d + i] = 1.0;
            self.b_abs[i * d + i] = 1.0;
        }
        self.p[0] = 1.0;
        self.p_abs[0] = 1.0;
        for k in 1..=d {
            // row j of B_{k−1}
            let r = (k - 1) * d;
            self.rows[r..r + d].copy_from_slice(&self.b[j * d..j * d + d]);
            self.rows_abs[r..r + d].copy_from_slice(&self.b_abs[j * d..j * d + d]);
            for i in 0..d {
                for l in 0..d {
                    let (mut v, mut va) = (0.0, 0.0);
                    for m in 0..d {
                        v += a[i * d + m] * self.b[m * d + l];
                        va += a[i * d + m].abs() * self.b_abs[m * d + l];
                    }
                    self.ab[i * d + l] = v;
                    self.ab_abs[i * d + l] = va;
                }
            }
            let (mut tr, mut tra) = (0.0, 0.0);
            for i in 0..d {
                tr += self.ab[i * d + i];
                tra += self.ab_abs[i * d + i];
            }
            let c = -tr / k as f64;
            let ca = tra / k as f64;
            self.p[k] = c;
            self.p_abs[k] = ca;
            if k < d {
                self.b.copy_from_slice(&self.ab);
                self.b_abs.copy_from_slice(&self.ab_abs);
                for i in 0..d {
                    self.b[i * d + i] += c;
                    self.b_abs[i * d + i] += ca;
                }
            }
        }
    }
}

/// Scratch and result of [`CharPoly::build`].
#[derive(Clone, Debug, Default)]
pub(crate) struct CharPoly {
    cached_n: usize,
    cache: Vec<PerN>,
    nodes: Vec<f64>,
    delta: Vec<f64>,
    delta_abs: Vec<f64>,
    end: Vec<f64>,
    end_abs: Vec<f64>,
    nk: Vec<f64>,
    nk_abs: Vec<f64>,
    at: Vec<f64>,
    /// `p̃ = det(wI − Ã)` and the rows `j` of `adj(wI − Ã)`.
    adj: Adjugate,
    u: Vec<f64>,
    u_abs: Vec<f64>,
    /// `ũ_k` of every delay term, `d` coefficients each.
    u_terms: Vec<f64>,
    /// `P_N`, highest power first (degree `d + N`).
    pub(crate) coef: Vec<f64>,
    /// The same program on absolute values (rounding error ≤ `γ_depth · bound`).
    pub(crate) bound: Vec<f64>,
    /// Depth of the straight-line program that computed `coef`.
    pub(crate) depth: usize,
    /// `τ/2`: `w = scale · s`.
    pub(crate) scale: f64,
    shifted: Vec<f64>,
    sharp: SharpScratch,
    shifted_abs: Vec<f64>,
    rows: [Vec<f64>; 3],
    errs: [Vec<f64>; 3],
}

/// Principal square root without the polar form (no `atan2`/`hypot`/`sincos`).
fn csqrt(z: Complex64) -> Complex64 {
    let r = z.norm_sqr().sqrt();
    if r == 0.0 {
        return z;
    }
    let t = (0.5 * (r + z.re.abs())).sqrt();
    if z.re >= 0.0 {
        Complex64::new(t, 0.5 * z.im / t)
    } else {
        Complex64::new(0.5 * z.im.abs() / t, t.copysign(z.im))
    }
}

/// A double-double number `hi + lo` (Dekker 1971; Hida–Li–Bailey's QD algorithms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Dd(f64, f64);

impl Dd {
    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd(s, (a - (s - bb)) + (b - bb))
    }
    fn quick(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd(s, b - (s - a))
    }
    fn add(self, o: Dd) -> Dd {
        let Dd(s, e) = Dd::two_sum(self.0, o.0);
        Dd::quick(s, e + self.1 + o.1)
    }
    fn sub(self, o: Dd) -> Dd {
        self.add(Dd(-o.0, -o.1))
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let e = self.0.mul_add(o.0, -p);
        Dd::quick(p, e + self.0 * o.1 + self.1 * o.0)
    }
    fn mul_f(self, b: f64) -> Dd {
        let p = self.0 * b;
        let e = self.0.mul_add(b, -p);
        Dd::quick(p, e + self.1 * b)
    }
    fn div(self, o: Dd) -> Dd {
        let q1 = self.0 / o.0;
        let r = self.sub(o.mul_f(q1));
        let q2 = r.0 / o.0;
        let r = r.sub(o.mul_f(q2));
        let q3 = r.0 / o.0;
        Dd::quick(q1, q2).add(Dd(q3, 0.0))
    }
}

/// Scratch of [`CharPoly::count_right_sharp`].
#[derive(Clone, Debug, Default)]
struct SharpScratch {
    a: Vec<Dd>,
    ea: Vec<f64>,
    e_in: Vec<f64>,
    v: [Vec<Dd>; 3],
    o: [Vec<f64>; 3],
    g: [Vec<f64>; 3],
    dq: Vec<f64>,
}

/// The single delayed component of `dde`, if exactly one is delayed.
pub(crate) fn single_delayed(dde: &LinearDde) -> Option<usize> {
    let d = dde.dim();
    let mut found = None;
    for c in 0..d {
        if dde.terms().iter().any(|t| !t.a.column_is_zero(c)) {
            if found.is_some() {
                return None;
            }
            found = Some(c);
        }
    }
    found
}

impl CharPoly {
    /// Make the nodes and the `N`-only polynomials those of `n`: from the cache of recently
    /// used `N` (an adaptive sequence alternates between a few), or computed.
    fn switch_nodes(&mut self, n: usize) {
        if self.cached_n != 0 {
            self.cache.push(PerN {
                n: self.cached_n,
                nodes: std::mem::take(&mut self.nodes),
                delta: std::mem::take(&mut self.delta),
                delta_abs: std::mem::take(&mut self.delta_abs),
                end: std::mem::take(&mut self.end),
                end_abs: std::mem::take(&mut self.end_abs),
            });
            if self.cache.len() > 8 {
                self.cache.remove(0);
            }
        }
        self.cached_n = n;
        if let Some(pos) = self.cache.iter().position(|c| c.n == n) {
            let c = self.cache.remove(pos);
            (
                self.nodes,
                self.delta,
                self.delta_abs,
                self.end,
                self.end_abs,
            ) = (c.nodes, c.delta, c.delta_abs, c.end, c.end_abs);
            return;
        }
        self.nodes.resize(n + 1, 0.0);
        nodes_into(n, &mut self.nodes);
        for v in [
            &mut self.delta,
            &mut self.delta_abs,
            &mut self.end,
            &mut self.end_abs,
        ] {
            v.resize(n + 1, 0.0);
        }
        let h = std::f64::consts::PI / (2.0 * n as f64);
        // x_0 − x_i and x_N − x_i to full relative accuracy (as the differentiation matrix)
        let nd = |a: usize, i: usize| {
            2.0 * (h * (i + a) as f64).sin() * (h * (i as f64 - a as f64)).sin()
        };
        taylor_into(n, |i| nd(0, i), &mut self.delta, &mut self.delta_abs);
        taylor_into(n, |i| nd(n, i), &mut self.end, &mut self.end_abs);
    }

    /// Build `P_N` for `dde` (one delayed component `j`) with `n` Chebyshev intervals.
    pub(crate) fn build(&mut self, dde: &LinearDde, n: usize, j: usize) {
        let d = dde.dim();
        let tau = dde.tau_max();
        self.scale = 0.5 * tau;
        if self.cached_n != n {
            self.switch_nodes(n);
        }
        self.nk.resize(n + 1, 0.0);
        self.nk_abs.resize(n + 1, 0.0);
        // Faddeev–LeVerrier on Ã = (τ/2) A_0
        let s = self.scale;
        self.at.resize(d * d, 0.0);
        for (x, &a) in self.at.iter_mut().zip(dde.a0().as_slice()) {
            *x = s * a;
        }
        self.adj.compute(&self.at, d, j);
        let deg = d + n;
        self.coef.clear();
        self.coef.resize(deg + 1, 0.0);
        self.bound.clear();
        self.bound.resize(deg + 1, 0.0);
        // p̃ δ
        for (a, (&p, &pa)) in self.adj.p.iter().zip(&self.adj.p_abs).enumerate() {
            for (b, (&q, &qa)) in self.delta.iter().zip(&self.delta_abs).enumerate() {
                self.coef[a + b] += p * q;
                self.bound[a + b] += pa * qa;
            }
        }
        // − Σ_k ũ_k n_k, ũ_k highest first of degree d − 1: ũ_k[i] = (B_i ã_k)_j
        self.u.resize(d, 0.0);
        self.u_abs.resize(d, 0.0);
        let nodes = &self.nodes;
        self.u_terms.clear();
        for term in dde.terms() {
            for i in 0..d {
                let (mut v, mut va) = (0.0, 0.0);
                for m in 0..d {
                    let a = s * term.a.get(m, j);
                    v += self.adj.rows[i * d + m] * a;
                    va += self.adj.rows_abs[i * d + m] * a.abs();
                }
                self.u[i] = v;
                self.u_abs[i] = va;
            }
            self.u_terms.extend_from_slice(&self.u);
            let (nk, nk_abs): (&[f64], &[f64]) = if term.tau == tau {
                (&self.end, &self.end_abs)
            } else {
                let x = 1.0 - 2.0 * term.tau / tau;
                taylor_into(n, |i| x - nodes[i], &mut self.nk, &mut self.nk_abs);
                (&self.nk, &self.nk_abs)
            };
            for (a, (&p, &pa)) in self.u.iter().zip(&self.u_abs).enumerate() {
                for (b, (&q, &qa)) in nk.iter().zip(nk_abs).enumerate() {
                    self.coef[1 + a + b] -= p * q;
                    self.bound[1 + a + b] += pa * qa;
                }
            }
        }
        // depth: Faddeev–LeVerrier (d steps of a d-term dot product, a trace, a division),
        // the Taylor products (N + 1), the products and sums of the convolutions
        self.depth = d * (2 * d + 3) + (n + 2) + 2 * (d + n + 2) + 2 * dde.terms().len() + 8;
    }

    /// `det Δ(s)` up to the constant factor `(τ/2)^d`, and its derivative, from the
    /// Faddeev–LeVerrier coefficients of the last [`CharPoly::build`] (for `dde`):
    /// `det Δ(s) = det(sI − A_0) − Σ_k e_jᵀ adj(sI − A_0) a_k e^{−sτ_k}` (the matrix
    /// determinant lemma, `Δ(s) = sI − A_0 − Σ_k a_k e_jᵀ e^{−sτ_k}` being a rank-one update)
    /// `= (τ/2)^{−d} (p̃(w) − Σ_k ũ_k(w) e^{−sτ_k})`, `w = sτ/2`.
    pub(crate) fn det(&self, dde: &LinearDde, s: Complex64) -> (Complex64, Complex64) {
        let zero = Complex64::new(0.0, 0.0);
        let w = s * self.scale;
        let horner = |c: &[f64]| {
            let (mut p, mut dp) = (zero, zero);
            for &a in c {
                dp = dp * w + p;
                p = p * w + a;
            }
            (p, dp)
        };
        let (mut f, dp) = horner(&self.adj.p);
        let mut df = dp * self.scale;
        let d = self.adj.p.len() - 1;
        for (term, u) in dde.terms().iter().zip(self.u_terms.chunks_exact(d)) {
            let e = (-s * term.tau).exp();
            let (uw, duw) = horner(u);
            f -= uw * e;
            df += (term.tau * uw - self.scale * duw) * e;
        }
        (f, df)
    }

    /// `(τ/2)^{−d}`: [`CharPoly::det`] times this is `det Δ`.
    pub(crate) fn det_factor(&self) -> f64 {
        self.scale
            .powi(-(self.adj.p.len().saturating_sub(1) as i32))
    }

    /// Degree of the last built polynomial.
    pub(crate) fn degree(&self) -> usize {
        self.coef.len() - 1
    }

    /// `P_N(w)`, `P_N'(w)`, `P_N''(w)` by Horner.
    pub(crate) fn eval2(&self, w: Complex64) -> (Complex64, Complex64, Complex64) {
        let zero = Complex64::new(0.0, 0.0);
        let (mut p, mut dp, mut ddp) = (Complex64::new(self.coef[0], 0.0), zero, zero);
        for &c in &self.coef[1..] {
            ddp = ddp * w + dp;
            dp = dp * w + p;
            p = p * w + c;
        }
        (p, dp, 2.0 * ddp)
    }

    /// The number of zeros of `P_N` with `Re w > sigma`, or `None` if rounding errors could
    /// change it (a zero too close to the line, or the Routh array lost too much accuracy).
    pub(crate) fn count_right(&mut self, sigma: f64) -> Option<usize> {
        let n = self.degree();
        if n == 0 {
            return Some(0);
        }
        // Taylor shift q(v) = P(v + σ) and the same on |P|, |σ|
        self.shifted.clear();
        self.shifted.extend_from_slice(&self.coef);
        self.shifted_abs.clear();
        self.shifted_abs.extend_from_slice(&self.bound);
        let sa = sigma.abs();
        for i in 0..n {
            for k in 1..=n - i {
                self.shifted[k] += sigma * self.shifted[k - 1];
                self.shifted_abs[k] += sa * self.shifted_abs[k - 1];
            }
        }
        let g = gamma(self.depth + 2 * n + 2);
        // Routh array, rows r_0 = (q_0, q_2, …), r_1 = (q_1, q_3, …), with error bounds
        const SAFETY: f64 = 100.0;
        let len0 = n / 2 + 1;
        let len1 = n.div_ceil(2);
        let [r0, r1, r2] = &mut self.rows;
        let [e0, e1, e2] = &mut self.errs;
        r0.clear();
        e0.clear();
        r1.clear();
        e1.clear();
        for k in 0..len0 {
            r0.push(self.shifted[2 * k]);
            e0.push(g * self.shifted_abs[2 * k]);
        }
        for k in 0..len1 {
            r1.push(self.shifted[2 * k + 1]);
            e1.push(g * self.shifted_abs[2 * k + 1]);
        }
        let certain = |v: f64, e: f64| v.is_finite() && v.abs() > SAFETY * e;
        if !certain(r0[0], e0[0]) || !certain(r1[0], e1[0]) {
            return None;
        }
        let mut changes = usize::from((r0[0] > 0.0) != (r1[0] > 0.0));
        for _ in 0..n - 1 {
            let q = r0[0] / r1[0];
            let dq = q.abs() * (e0[0] / r0[0].abs() + e1[0] / r1[0].abs() + U);
            r2.clear();
            e2.clear();
            for k in 0..r0.len() - 1 {
                let x = r0[k + 1];
                let (y, ey) = if k + 1 < r1.len() {
                    (r1[k + 1], e1[k + 1])
                } else {
                    (0.0, 0.0)
                };
                let qy = q * y;
                r2.push(x - qy);
                e2.push(e0[k + 1] + q.abs() * ey + y.abs() * dq + 2.0 * U * (x.abs() + qy.abs()));
            }
            if r2.is_empty() || !certain(r2[0], e2[0]) {
                return None;
            }
            changes += usize::from((r1[0] > 0.0) != (r2[0] > 0.0));
            std::mem::swap(r0, r1);
            std::mem::swap(r1, r2);
            std::mem::swap(e0, e1);
            std::mem::swap(e1, e2);
        }
        Some(changes)
    }

    /// As [`CharPoly::count_right`], with a sharper guard, about ten times the cost: the
    /// shift and the Routh array in double-double arithmetic (their own rounding, bounded by
    /// the running analysis with `u² `, is then negligible), and the effect of the coefficient
    /// errors bounded through the exact first-order sensitivities of each first-column entry
    /// (forward-mode derivatives with respect to the shifted coefficients) instead of the
    /// compounding running bound, which overestimates the actual error by many orders of
    /// magnitude at degree ≳ 12.
    pub(crate) fn count_right_sharp(&mut self, sigma: f64) -> Option<usize> {
        let n = self.degree();
        if n == 0 {
            return Some(0);
        }
        let sc = &mut self.sharp;
        let m = n + 1;
        // shift in double-double; the input error bound shifted on absolute values
        sc.a.clear();
        sc.a.extend(self.coef.iter().map(|&c| Dd(c, 0.0)));
        sc.ea.clear();
        sc.ea.extend_from_slice(&self.bound);
        let sa = sigma.abs();
        for i in 0..n {
            for k in 1..=n - i {
                sc.a[k] = sc.a[k].add(sc.a[k - 1].mul_f(sigma));
                sc.ea[k] += sa * sc.ea[k - 1];
            }
        }
        // own rounding of the shift and of the array: u² (double-double) times the absolute
        // values, propagated by the running analysis
        let g_in = gamma(self.depth + 2 * n + 2);
        let g_own = 8.0 * (2 * n + 4) as f64 * U * U;
        const SAFETY: f64 = 100.0;
        // rows: values (dd), own-rounding bounds, gradients (m per entry)
        let len0 = n / 2 + 1;
        let len1 = n.div_ceil(2);
        let [v0, v1, v2] = &mut sc.v;
        let [o0, o1, o2] = &mut sc.o;
        let [g0, g1, g2] = &mut sc.g;
        let dq = &mut sc.dq;
        v0.clear();
        o0.clear();
        g0.clear();
        v1.clear();
        o1.clear();
        g1.clear();
        for (k, (&a, &e)) in sc.a.iter().zip(&sc.ea).enumerate() {
            let (v, o, g) = if k % 2 == 0 {
                (&mut *v0, &mut *o0, &mut *g0)
            } else {
                (&mut *v1, &mut *o1, &mut *g1)
            };
            v.push(a);
            o.push(g_own * e);
            let base = g.len();
            g.resize(base + m, 0.0);
            g[base + k] = 1.0;
        }
        debug_assert!(v0.len() == len0 && v1.len() == len1);
        // input error of the shifted coefficients
        sc.e_in.clear();
        sc.e_in.extend(sc.ea.iter().map(|&e| g_in * e));
        let e_in = &sc.e_in;
        let bound = |g: &[f64], own: f64| -> f64 {
            g.iter().zip(e_in).map(|(d, e)| d.abs() * e).sum::<f64>() + own
        };
        let certain = |v: Dd, e: f64| v.0.is_finite() && v.0.abs() > SAFETY * e;
        if !certain(v0[0], bound(&g0[..m], o0[0])) || !certain(v1[0], bound(&g1[..m], o1[0])) {
            return None;
        }
        let mut changes = usize::from((v0[0].0 > 0.0) != (v1[0].0 > 0.0));
        for _ in 0..n - 1 {
            let q = v0[0].div(v1[0]);
            let qh = q.0;
            let inv1 = 1.0 / v1[0].0;
            let dq_own =
                qh.abs() * (o0[0] / v0[0].0.abs() + o1[0] / v1[0].0.abs()) + 4.0 * U * U * qh.abs();
            v2.clear();
            o2.clear();
            g2.clear();
            // dq = (d r0 − q d r1) / r1 (gradient of q)
            dq.clear();
            dq.extend(
                g0[..m]
                    .iter()
                    .zip(&g1[..m])
                    .map(|(&a, &b)| (a - qh * b) * inv1),
            );
            for k in 0..v0.len() - 1 {
                let x = v0[k + 1];
                let (y, oy) = if k + 1 < v1.len() {
                    (v1[k + 1], o1[k + 1])
                } else {
                    (Dd(0.0, 0.0), 0.0)
                };
                let qy = q.mul(y);
                v2.push(x.sub(qy));
                o2.push(
                    o0[k + 1]
                        + qh.abs() * oy
                        + y.0.abs() * dq_own
                        + 8.0 * U * U * (x.0.abs() + qy.0.abs()),
                );
                // d(x − q y) = dx − q dy − y dq
                let yh = y.0;
                let gx = &g0[(k + 1) * m..(k + 2) * m];
                if k + 1 < v1.len() {
                    let gy = &g1[(k + 1) * m..(k + 2) * m];
                    g2.extend(
                        gx.iter()
                            .zip(gy)
                            .zip(dq.iter())
                            .map(|((&a, &b), &c)| a - qh * b - yh * c),
                    );
                } else {
                    g2.extend(gx.iter().zip(dq.iter()).map(|(&a, &c)| a - yh * c));
                }
            }
            if v2.is_empty() || !certain(v2[0], bound(&g2[..m], o2[0])) {
                return None;
            }
            changes += usize::from((v1[0].0 > 0.0) != (v2[0].0 > 0.0));
            std::mem::swap(v0, v1);
            std::mem::swap(v1, v2);
            std::mem::swap(o0, o1);
            std::mem::swap(o1, o2);
            std::mem::swap(g0, g1);
            std::mem::swap(g1, g2);
        }
        Some(changes)
    }

    /// A zero of `P_N(w) / Π_{z ∈ known} (w − z)` by Newton's method from `w0` (which
    /// stays near `w0` when it starts close to a zero, unlike Laguerre's larger steps):
    /// `None` unless it converges within `max_iter` steps.
    pub(crate) fn newton_deflated(
        &self,
        known: &[Complex64],
        w0: Complex64,
        max_iter: usize,
    ) -> Option<Complex64> {
        let mut w = w0;
        for _ in 0..max_iter {
            let (p, dp, _) = self.eval2(w);
            if p == Complex64::new(0.0, 0.0) {
                return Some(w);
            }
            let mut g = dp / p;
            for &z in known {
                g -= (w - z).inv();
            }
            if g.norm_sqr() == 0.0 {
                return None;
            }
            let step = g.inv();
            w -= step;
            if !(w.re.is_finite() && w.im.is_finite()) {
                return None;
            }
            if step.norm_sqr() <= 1e-20 * w.norm_sqr().max(1e-300) {
                return Some(w);
            }
        }
        None
    }

    /// A zero of `P_N(w) / Π_{z ∈ known} (w − z)` by Laguerre's method from `w0`
    /// (implicit deflation: the iteration runs on `P_N` itself, so no accuracy is lost to
    /// deflated coefficients). `known` lists zeros with multiplicity, conjugates included.
    pub(crate) fn laguerre(
        &self,
        known: &[Complex64],
        w0: Complex64,
        max_iter: usize,
    ) -> Option<Complex64> {
        let deg = self.degree();
        if known.len() >= deg {
            return None;
        }
        let m = (deg - known.len()) as f64;
        let mut w = w0;
        let mut last = f64::INFINITY;
        for it in 0..max_iter {
            let (p, dp, ddp) = self.eval2(w);
            if p == Complex64::new(0.0, 0.0) {
                return Some(w);
            }
            let mut g = dp / p;
            let mut h = g * g - ddp / p;
            for &z in known {
                let inv = (w - z).inv();
                g -= inv;
                h -= inv * inv;
            }
            let sq = csqrt((m - 1.0) * (m * h - g * g));
            let (d1, d2) = (g + sq, g - sq);
            let den = if d1.norm_sqr() >= d2.norm_sqr() {
                d1
            } else {
                d2
            };
            let step = if den.norm_sqr() > 0.0 {
                m / den
            } else {
                Complex64::from_polar(1.0 + w.norm_sqr().sqrt(), it as f64)
            };
            // break rare limit cycles with a fractional step
            let step = if it > 0 && it % 10 == 0 {
                step * 0.5
            } else {
                step
            };
            let size = step.norm_sqr().sqrt();
            w -= step;
            if !(w.re.is_finite() && w.im.is_finite()) {
                return None;
            }
            let scale = w.norm_sqr().sqrt().max(1e-300);
            // cubic convergence: after a step of relative size 1e-8 the error is at the
            // rounding level
            if size <= 1e-8 * scale || size >= last && size <= 1e-5 * scale {
                return Some(w);
            }
            last = size;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_coefficients_are_derivatives_of_omega() {
        // ω(x) = (x − 0.5)(x + 0.25)(x − 1): ω(0.3) and its derivatives by hand
        let roots = [0.0, 0.5, -0.25, 1.0];
        let (mut h, mut ha) = (vec![0.0; 4], vec![0.0; 4]);
        let x = 0.3;
        taylor_into(3, |i| x - roots[i], &mut h, &mut ha);
        let w = |x: f64| (x - 0.5) * (x + 0.25) * (x - 1.0);
        let dw = |x: f64| 3.0 * x * x - 2.5 * x + 0.125;
        let ddw = |x: f64| 6.0 * x - 2.5;
        for (got, want) in h.iter().zip([w(x), dw(x), ddw(x), 6.0]) {
            assert!(
                (got - want).abs() <= 1e-15 * (1.0 + want.abs()),
                "{got} vs {want}"
            );
        }
        for (a, v) in ha.iter().zip(&h) {
            assert!(*a >= v.abs());
        }
    }

    /// (w − 1)(w + 2)(w² + 2w + 5) = w⁴ + 3w³ + 5w² + w − 10: zeros 1, −2, −1 ± 2i
    fn quartic() -> CharPoly {
        CharPoly {
            coef: vec![1.0, 3.0, 5.0, 1.0, -10.0],
            bound: vec![1.0, 3.0, 5.0, 1.0, 10.0],
            depth: 1,
            ..CharPoly::default()
        }
    }

    #[test]
    fn routh_counts_a_known_quartic() {
        let mut p = quartic();
        for (sigma, want) in [(2.0, 0), (0.5, 1), (-0.7, 1), (-1.5, 3), (-3.0, 4)] {
            assert_eq!(p.count_right(sigma), Some(want), "sigma {sigma}");
        }
        // σ = −0.5: zeros 1 and −2 lie symmetric about the line, a zero appears in the first
        // column of the Routh array (its singular case): unknown
        assert_eq!(p.count_right(-0.5), None);
        // on the line through −1 ± 2i: rounding decides, so unknown or right, never wrong
        assert!(matches!(p.count_right(-1.0), None | Some(1) | Some(3)));
    }

    #[test]
    fn laguerre_finds_every_zero_with_deflation() {
        let p = quartic();
        let mut known = Vec::new();
        while known.len() < 4 {
            let z = p.laguerre(&known, Complex64::new(0.0, 0.0), 80).unwrap();
            known.push(z);
        }
        for want in [
            Complex64::new(1.0, 0.0),
            Complex64::new(-2.0, 0.0),
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
        ] {
            assert!(
                known.iter().any(|z| (z - want).norm() < 1e-12),
                "{want} not in {known:?}"
            );
        }
    }

    use crate::generator::{Discretisation, generator_matrix};
    use crate::spectrum::{Eigensolver, dense_eigenvalues};
    use dde::{Matrix, complex_det};
    use proptest::prelude::*;

    /// A random DDE of dimension `d` with only component `j` delayed, one or two delays.
    fn one_delayed(d: usize, j: usize, a: &[f64], taus: &[f64]) -> LinearDde {
        let a0 = Matrix::from_row_major(d, &a[..d * d]).unwrap();
        let terms = taus
            .iter()
            .enumerate()
            .map(|(k, &tau)| {
                let mut ak = Matrix::zeros(d);
                for i in 0..d {
                    ak.set(i, j, a[d * d + k * d + i]);
                }
                (tau, ak)
            })
            .collect();
        LinearDde::new(a0, terms).unwrap()
    }

    /// `Σ bound_k |w|^{n−k}`: the size of the terms of `P_N(w)`.
    fn term_scale(p: &CharPoly, w: Complex64) -> f64 {
        p.bound.iter().fold(0.0, |acc, &b| acc * w.norm() + b)
    }

    proptest! {
        /// `P_N(w) = ω(1) det(wI − (τ/2) X)`, `X` the reduced generator, at random `w`:
        /// the zeros of `P_N` are the generator's eigenvalues in `w = sτ/2`.
        #[test]
        fn polynomial_is_the_generators_characteristic_polynomial(
            d in 1usize..=4, j in 0usize..4, two in proptest::bool::ANY,
            a in proptest::collection::vec(-3.0..3.0f64, 24),
            tau in 0.1..5.0f64, frac in 0.05..0.95f64, n in 1usize..=16,
            wre in -4.0..4.0f64, wim in -4.0..4.0f64,
        ) {
            let j = j % d;
            prop_assume!((0..d).any(|i| a[d * d + i] != 0.0));
            let taus = if two { vec![tau, frac * tau] } else { vec![tau] };
            let dde = one_delayed(d, j, &a, &taus);
            let mut p = CharPoly::default();
            p.build(&dde, n, j);
            prop_assert_eq!(p.degree(), d + n);
            let x = generator_matrix(&dde, n, Discretisation::Reduced);
            let dim = x.nrows();
            prop_assert_eq!(dim, d + n);
            let w = Complex64::new(wre, wim);
            let mut m: Vec<Complex64> = (0..dim * dim)
                .map(|k| {
                    let (r, c) = (k / dim, k % dim);
                    let v = Complex64::new(-0.5 * tau * x[(r, c)], 0.0);
                    if r == c { v + w } else { v }
                })
                .collect();
            let det = complex_det(dim, &mut m) * p.coef[0];
            let (pw, _, _) = p.eval2(w);
            // both sides carry rounding errors of a few ε times the size of their terms
            // (the LU one amplified by the conditioning of wI − τX/2, moderate at random w)
            let tol = 1e-10 * term_scale(&p, w);
            prop_assert!((pw - det).norm() <= tol, "P(w) = {pw}, ω(1) det = {det}, tol {tol:e}");
        }

        /// The guarded counts are right or unknown, never wrong: against the dense
        /// eigenvalues of the generator, at random lines and at lines through (or next to)
        /// the real part of an eigenvalue.
        #[test]
        fn counts_are_right_or_unknown(
            d in 1usize..=4, j in 0usize..4, two in proptest::bool::ANY,
            a in proptest::collection::vec(-3.0..3.0f64, 24),
            tau in 0.1..5.0f64, frac in 0.05..0.95f64, n in 1usize..=28,
            pick in 0usize..24, offset in prop_oneof![Just(0.0), -1e-6..1e-6f64, -1.0..1.0f64],
        ) {
            let j = j % d;
            prop_assume!((0..d).any(|i| a[d * d + i] != 0.0));
            let taus = if two { vec![tau, frac * tau] } else { vec![tau] };
            let dde = one_delayed(d, j, &a, &taus);
            let mut p = CharPoly::default();
            p.build(&dde, n, j);
            let x = generator_matrix(&dde, n, Discretisation::Reduced);
            let ev = dense_eigenvalues(x.as_ref(), Eigensolver::Faer).unwrap();
            let ws: Vec<Complex64> = ev.iter().map(|&s| s * p.scale).collect();
            let sigma = ws[pick % ws.len()].re + offset * ws[pick % ws.len()].norm().max(1.0);
            // eigenvalues within their own rounding error of the line may fall either side
            let fuzz = |z: &Complex64| 1e-7 * z.norm().max(1.0) * (n * n) as f64;
            let lo = ws.iter().filter(|z| z.re > sigma + fuzz(z)).count();
            let hi = ws.iter().filter(|z| z.re > sigma - fuzz(z)).count();
            for (name, c) in [("cheap", p.count_right(sigma)), ("sharp", p.count_right_sharp(sigma))] {
                if let Some(c) = c {
                    prop_assert!(lo <= c && c <= hi, "{name} count {c} at {sigma}, eigenvalues say {lo}..={hi}: {ws:?}");
                }
            }
        }
    }

    #[test]
    fn counts_are_known_at_well_separated_lines_of_a_lugre_like_point() {
        // the paper's point at kc1 = 2, t1 = 0.75 (as in the bench), N = 8 and 12
        let (e, kc1) = ((-3.24f64).exp(), 2.0);
        let g = 0.1 + 0.2 * e;
        let dg = -36.0 * 0.2 * e;
        let (a0, c) = (18.0 / g, 0.18 * dg / g);
        let l = Matrix::from_rows(&[
            &[0.0, 1.0, 0.0],
            &[-1.0 - kc1 * g, -0.1 - 10.0 * c, 100.0 - 10.0 * a0],
            &[0.0, -c, -a0],
        ]);
        let mut r = Matrix::zeros(3);
        r.set(1, 0, kc1 * g);
        let dde = LinearDde::new(l, vec![(0.75, r)]).unwrap();
        let mut p = CharPoly::default();
        for n in [8, 12] {
            p.build(&dde, n, 0);
            let x = generator_matrix(&dde, n, Discretisation::Reduced);
            let ev = dense_eigenvalues(x.as_ref(), Eigensolver::Faer).unwrap();
            let mut re: Vec<f64> = ev.iter().map(|s| s.re * p.scale).collect();
            re.sort_by(|a, b| b.total_cmp(a));
            // midpoints between distinct real parts among the rightmost eigenvalues
            for k in 0..6 {
                if re[k] - re[k + 1] < 1e-3 {
                    continue;
                }
                let sigma = 0.5 * (re[k] + re[k + 1]);
                let want = re.iter().filter(|&&v| v > sigma).count();
                let got = p.count_right(sigma).or_else(|| p.count_right_sharp(sigma));
                assert_eq!(got, Some(want), "N {n}, sigma {sigma}: {re:?}");
            }
        }
    }
}
