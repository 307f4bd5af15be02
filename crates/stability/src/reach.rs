//! Where the characteristic roots right of a line can lie, and how many lie in a rectangle:
//! the check of [`crate::rightmost_roots_with`]'s adaptive `N` that no root right of the
//! reported ones lies outside the disc the discretisation resolves.
//!
//! **The reach.** Let `A_0 = V Λ V⁻¹` (diagonalisable), `E(s) = Σ_k A_k e^{−s τ_k}`, and
//! `Re s ≥ c`, `|s| = R`. Then `|s − λ_i| ≥ δ_i(R) = max(R − |λ_i|, c − Re λ_i)`, which grows
//! with `R`.
//!
//! * One delayed component `j` (`A_k = a_k e_jᵀ`, LuGre's delayed position): by the matrix
//!   determinant lemma (as in [`crate::charpoly`]) `det Δ(s) = p(s) − Σ_k e^{−s τ_k} q_k(s)`
//!   with `p(s) = det(sI − A_0)
//!   = Π_i (s − λ_i)` and `q_k(s) = p(s) e_jᵀ (sI − A_0)⁻¹ a_k = Σ_i w_ik Π_{l≠i} (s − λ_l)`,
//!   `w_ik = (e_jᵀ v_i)(V⁻¹ a_k)_i`. A root satisfies `|p(s)| ≤ Σ_k e^{−c τ_k} |q_k(s)|`, so
//!   `Π_i δ_i(R) ≤ num(R) = Σ_k e^{−c τ_k} Σ_m |q_km| R^m`. Both sides grow with `R`, so on
//!   `[a, b]` a root needs `num(b) ≥ Π_i δ_i(a)`; above `R_top = max_i (|λ_i| + (c − Re λ_i)⁺)`
//!   every `δ_i` is `R − |λ_i|` and the ratio falls (`deg q_k < d`). Keeping `q_k` as a
//!   polynomial keeps the cancellation between a conjugate pair of poles: a root far out
//!   needs `|s|^2 ≈ |q| e^{−cτ}` rather than `|s| ≈ 2 |w| e^{−cτ}`.
//! * Otherwise (Bauer & Fike 1960, kept entrywise): `(sI − Λ)⁻¹ V⁻¹ E(s) V` has the
//!   eigenvalue 1, so its induced 1-norm is at least 1: for some column `l`,
//!   `Σ_i C_il(c) / δ_i(R) ≥ 1` with `C(c) = Σ_k e^{−c τ_k} |V⁻¹ A_k V|` entrywise; the left
//!   side falls with `R`.
//!
//! A stiff eigenvalue far left of the line (the bristle mode) enters only through
//! `c − Re λ_i` and costs the bounds nothing. The eigenvalues come from [`crate::hqr`], the
//! eigenvectors from a null vector of `A_0 − λ_i I` each (Gaussian elimination with complete
//! pivoting): a few hundred operations for `d = 3`.
//!
//! **The count.** The number of roots in a rectangle is the winding of `det Δ` along its
//! boundary (the argument principle), summed in steps whose change of argument stays below
//! π/4 ([`RootReach::count_others`]).

use crate::hqr;
use dde::{Complex64, LinearDde, complex_det};

/// What the eigen-decomposition of `A_0` says about where roots can lie.
pub(crate) struct RootReach {
    /// The eigenvalues `λ_i` of `A_0`.
    lambda: Vec<Complex64>,
    /// `|λ_i|`.
    modulus: Vec<f64>,
    bound: Bound,
}

enum Bound {
    /// One delayed component: the coefficients of `p` (ascending, `d + 1`), and per delay
    /// `(τ_k, q_km)`, `m = 0 … d − 1`.
    Polynomial(Vec<f64>, Vec<(f64, Vec<f64>)>),
    /// Per delay `(τ_k, |V⁻¹ A_k V|)` row-major.
    Entrywise(Vec<(f64, Vec<f64>)>),
}

/// Ratio of the cells of [`RootReach::beyond`]'s scan.
const CELL: f64 = 1.05;

impl RootReach {
    /// `None` where `A_0` is not (numerically) diagonalisable or its eigenvalues fail.
    pub(crate) fn new(dde: &LinearDde) -> Option<Self> {
        let d = dde.dim();
        let mut a = dde.a0().as_slice().to_vec();
        let (mut wr, mut wi) = (vec![0.0; d], vec![0.0; d]);
        hqr::eigenvalues(d, &mut a, &mut wr, &mut wi).ok()?;
        let lambda: Vec<Complex64> = wr
            .iter()
            .zip(&wi)
            .map(|(&re, &im)| Complex64::new(re, im))
            .collect();
        let bound = match crate::charpoly::single_delayed(dde) {
            Some(j) => {
                let (p, q) = adjugate_terms(dde, j);
                Bound::Polynomial(p, q)
            }
            None => Bound::Entrywise(entrywise_terms(dde, &lambda)?),
        };
        let finite = match &bound {
            Bound::Polynomial(_, t) | Bound::Entrywise(t) => {
                t.iter().all(|(_, b)| b.iter().all(|x| x.is_finite()))
            }
        } && lambda.iter().all(|l| l.re.is_finite() && l.im.is_finite());
        let modulus = lambda.iter().map(|l| l.norm()).collect();
        finite.then_some(Self {
            lambda,
            modulus,
            bound,
        })
    }

    /// Whether a root with `Re s ≥ c` can lie outside the disc `|s| ≤ disc`: `None` if not;
    /// else `Some(R)`, a bound on `|s|` over those roots (infinite: none found).
    pub(crate) fn beyond(&self, c: f64, disc: f64) -> Option<f64> {
        let delta = |i: usize, r: f64| (r - self.modulus[i]).max(c - self.lambda[i].re).max(0.0);
        match &self.bound {
            Bound::Polynomial(_, terms) => {
                // Σ_k e^{−c τ_k} |q_k|, one polynomial; |λ_i| and (c − Re λ_i)⁺
                let d = self.lambda.len();
                let mut q = [0.0f64; 16];
                let mut qv;
                let q: &mut [f64] = if d <= q.len() {
                    &mut q[..d]
                } else {
                    qv = vec![0.0; d];
                    &mut qv
                };
                for (tau, qk) in terms {
                    let e = (-c * tau).exp();
                    q.iter_mut().zip(qk).for_each(|(a, &b)| *a += e * b.abs());
                }
                let num = |r: f64| q.iter().rev().fold(0.0, |a, &x| a * r + x);
                let den = |r: f64| (0..d).map(|i| delta(i, r)).product::<f64>();
                let top = (0..d)
                    .map(|i| self.modulus[i] + (c - self.lambda[i].re).max(0.0))
                    .fold(0.0, f64::max);
                // cells [a, b] up to R_top: a root needs num(b) ≥ den(a). Where num(a) <
                // den(a) the cell can reach b = a (den(a)/num(a))^{1/(d−1)}, since num, of
                // degree < d with coefficients ≥ 0, grows at most like (b/a)^{d−1}.
                let power = 1.0 / (d.max(2) - 1) as f64;
                let mut hit = None;
                let mut a = disc;
                while a < top {
                    let (na, da) = (num(a), den(a));
                    let stretch = if na < da {
                        (0.999 * (da / na).powf(power)).max(CELL)
                    } else {
                        CELL
                    };
                    let b = (a * stretch).min(top);
                    if num(b) >= da {
                        hit = Some(b);
                    }
                    a = b;
                }
                // above R_top the ratio falls
                let from = disc.max(top);
                if num(from) >= den(from) {
                    hit = Some(last_true(from, |r| num(r) >= den(r)));
                }
                hit
            }
            Bound::Entrywise(terms) => {
                let d = self.lambda.len();
                let mut weight = vec![0.0; d * d];
                for (tau, b) in terms {
                    let e = (-c * tau).exp();
                    for (w, &x) in weight.iter_mut().zip(b) {
                        *w += e * x;
                    }
                }
                let bad = |r: f64| {
                    (0..d).any(|l| {
                        let sum: f64 = self
                            .lambda
                            .iter()
                            .enumerate()
                            .filter(|&(i, _)| weight[i * d + l] != 0.0)
                            .map(|(i, _)| weight[i * d + l] / delta(i, r))
                            .sum();
                        sum >= 1.0
                    })
                };
                // an eigenvalue of A_0 right of the line may itself be a root (a mode the
                // delays do not reach)
                let mode = self
                    .lambda
                    .iter()
                    .filter(|l| l.re >= c && l.norm() > disc)
                    .map(|l| l.norm())
                    .reduce(f64::max);
                match (bad(disc), mode) {
                    (true, m) => Some(last_true(disc, bad).max(m.unwrap_or(0.0))),
                    (false, m) => m,
                }
            }
        }
    }
}

/// The last `r ≥ from` where the test holds (it holds at `from` and fails for all large
/// `r`, once failed for good): doubling, then bisection to 1e-6; infinite if it holds
/// beyond 2^200 · from.
fn last_true(from: f64, holds: impl Fn(f64) -> bool) -> f64 {
    let mut lo = from;
    let mut hi = from.max(1e-300) * 2.0;
    let mut n = 0;
    while holds(hi) {
        lo = hi;
        hi *= 2.0;
        n += 1;
        if n > 200 || !hi.is_finite() {
            return f64::INFINITY;
        }
    }
    while hi - lo > 1e-6 * hi {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The coefficients of `p(s) = det(sI − A_0)` and, per delay, of `q_k(s) = e_jᵀ adj(sI − A_0)
/// a_k` for one delayed component `j`, ascending, by the Faddeev–LeVerrier recursion
/// ([`crate::charpoly::Adjugate`]).
fn adjugate_terms(dde: &LinearDde, j: usize) -> (Vec<f64>, Vec<(f64, Vec<f64>)>) {
    let d = dde.dim();
    let mut adj = crate::charpoly::Adjugate::default();
    adj.compute(dde.a0().as_slice(), d, j);
    let p = adj.p.iter().rev().copied().collect();
    let q = dde
        .terms()
        .iter()
        .map(|t| {
            // the coefficient of s^{d−1−i} is e_jᵀ B_i a_k
            let q = (0..d)
                .map(|e| {
                    let i = d - 1 - e;
                    (0..d)
                        .map(|k| adj.rows[i * d + k] * t.a.get(k, j))
                        .sum::<f64>()
                })
                .collect();
            (t.tau, q)
        })
        .collect();
    (p, q)
}

/// `|V⁻¹ A_k V|` per delay, `V` the unit eigenvectors of `A_0` (null vectors of
/// `A_0 − λ_i I`); `None` if they are not independent.
fn entrywise_terms(dde: &LinearDde, lambda: &[Complex64]) -> Option<Vec<(f64, Vec<f64>)>> {
    let d = dde.dim();
    let zero = Complex64::new(0.0, 0.0);
    let mut v = vec![zero; d * d];
    let mut m = vec![zero; d * d];
    let mut x = vec![zero; d];
    for (i, &l) in lambda.iter().enumerate() {
        for r in 0..d {
            for c in 0..d {
                m[r * d + c] =
                    Complex64::new(dde.a0().get(r, c), 0.0) - if r == c { l } else { zero };
            }
        }
        null_vector(d, &mut m, &mut x)?;
        for r in 0..d {
            v[r * d + i] = x[r];
        }
    }
    let vinv = inverse(d, &v)?;
    let terms = dde.terms().iter().map(|t| {
        let mut av = vec![zero; d * d];
        for r in 0..d {
            for c in 0..d {
                av[r * d + c] = (0..d).map(|k| t.a.get(r, k) * v[k * d + c]).sum();
            }
        }
        let mut b = vec![0.0; d * d];
        for r in 0..d {
            for c in 0..d {
                b[r * d + c] = (0..d)
                    .map(|k| vinv[r * d + k] * av[k * d + c])
                    .sum::<Complex64>()
                    .norm();
            }
        }
        (t.tau, b)
    });
    Some(terms.collect())
}

/// The unit null vector `x` of the nearly singular `d × d` matrix `m` (destroyed) by Gaussian
/// elimination with complete pivoting: the column of the last, smallest pivot is the free
/// variable. `None` if a second pivot is negligible too (a multiple eigenvalue).
fn null_vector(d: usize, m: &mut [Complex64], x: &mut [Complex64]) -> Option<()> {
    let mut perm: Vec<usize> = (0..d).collect();
    let scale = m.iter().fold(0.0f64, |a, z| a.max(z.norm()));
    if !(scale > 0.0 && scale.is_finite()) {
        // the zero matrix: any unit vector (d = 1, or A_0 = λI)
        x.iter_mut().for_each(|z| *z = Complex64::new(0.0, 0.0));
        (d == 1).then(|| x[0] = Complex64::new(1.0, 0.0))?;
        return Some(());
    }
    for k in 0..d.saturating_sub(1) {
        let (mut pr, mut pc, mut best) = (k, k, -1.0);
        for r in k..d {
            for c in k..d {
                let a = m[r * d + c].norm();
                if a > best {
                    (pr, pc, best) = (r, c, a);
                }
            }
        }
        if best <= 1e-12 * scale {
            return None;
        }
        for c in 0..d {
            m.swap(k * d + c, pr * d + c);
        }
        for r in 0..d {
            m.swap(r * d + k, r * d + pc);
        }
        perm.swap(k, pc);
        let p = m[k * d + k];
        for r in k + 1..d {
            let f = m[r * d + k] / p;
            for c in k..d {
                let sub = f * m[k * d + c];
                m[r * d + c] -= sub;
            }
        }
    }
    // y_{d−1} = 1, back substitution over the upper triangle
    let mut y = vec![Complex64::new(0.0, 0.0); d];
    y[d - 1] = Complex64::new(1.0, 0.0);
    for k in (0..d - 1).rev() {
        let s: Complex64 = (k + 1..d).map(|c| m[k * d + c] * y[c]).sum();
        y[k] = -s / m[k * d + k];
    }
    let norm = y.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    for (k, &col) in perm.iter().enumerate() {
        x[col] = y[k] / norm;
    }
    Some(())
}

/// The inverse of the row-major `d × d` complex matrix `a` (Gauss–Jordan, partial pivoting);
/// `None` if it is singular to working precision.
fn inverse(d: usize, a: &[Complex64]) -> Option<Vec<Complex64>> {
    let mut m = a.to_vec();
    let mut inv = vec![Complex64::new(0.0, 0.0); d * d];
    for i in 0..d {
        inv[i * d + i] = Complex64::new(1.0, 0.0);
    }
    for k in 0..d {
        let pr = (k..d).max_by(|&r, &s| m[r * d + k].norm().total_cmp(&m[s * d + k].norm()))?;
        let pivot = m[pr * d + k].norm();
        if pivot.is_nan() || pivot <= 1e-13 {
            return None;
        }
        for c in 0..d {
            m.swap(k * d + c, pr * d + c);
            inv.swap(k * d + c, pr * d + c);
        }
        let p = m[k * d + k];
        for c in 0..d {
            m[k * d + c] /= p;
            inv[k * d + c] /= p;
        }
        for r in 0..d {
            if r == k {
                continue;
            }
            let f = m[r * d + k];
            if f == Complex64::new(0.0, 0.0) {
                continue;
            }
            for c in 0..d {
                let (mk, ik) = (m[k * d + c], inv[k * d + c]);
                m[r * d + c] -= f * mk;
                inv[r * d + c] -= f * ik;
            }
        }
    }
    inv.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(inv)
}

impl RootReach {
    /// The number of roots in the rectangle `re.0 < Re s < re.1`, `|Im s| < im` other than
    /// `known` (roots with `Im ≥ 0`, each standing for itself and its conjugate, a real one
    /// — `|Im| ≤ 1e-12 |s|` — for itself): the
    /// winding of `det Δ(s) / Π (s − r)(s − r̄)` along its boundary ([`winding`]); dividing the known roots out
    /// removes their share of the winding and keeps the function smooth where the boundary
    /// passes close to one of them. On the scalar form `p(s) − Σ_k e^{−sτ_k} q_k(s)` of
    /// `det Δ` where there is one delayed component (a fifth of the determinant's cost).
    /// `None` also where the known roots do not all lie inside (a negative winding).
    pub(crate) fn count_others(
        &self,
        dde: &LinearDde,
        re: (f64, f64),
        im: f64,
        budget: usize,
        known: &[Complex64],
    ) -> Option<usize> {
        let divide = |s: Complex64, v: Complex64| {
            known.iter().fold(v, |v, r| {
                if r.im.abs() <= 1e-12 * r.norm().max(1.0) {
                    v / (s - r.re)
                } else {
                    v / ((s - r) * (s - r.conj()))
                }
            })
        };
        match &self.bound {
            Bound::Polynomial(p, terms) => {
                let horner = |c: &[f64], s: Complex64| {
                    c.iter()
                        .rev()
                        .fold(Complex64::new(0.0, 0.0), |a, &x| a * s + x)
                };
                // along an edge one of Re s, Im s is fixed: e^{−τ Re s} or the rotation
                // e^{−iτ Im s} is kept from the previous evaluation
                let mut last =
                    vec![(f64::NAN, 0.0, f64::NAN, Complex64::new(0.0, 0.0)); terms.len()];
                let f = |s: Complex64| {
                    let mut v = horner(p, s);
                    for ((tau, q), memo) in terms.iter().zip(last.iter_mut()) {
                        if memo.0 != s.re {
                            *memo = (s.re, (-tau * s.re).exp(), memo.2, memo.3);
                        }
                        if memo.2 != s.im {
                            let (sin, cos) = (-tau * s.im).sin_cos();
                            memo.2 = s.im;
                            memo.3 = Complex64::new(cos, sin);
                        }
                        v -= memo.1 * memo.3 * horner(q, s);
                    }
                    divide(s, v)
                };
                winding(f, dde.tau_max(), re, im, budget)
            }
            Bound::Entrywise(_) => {
                let d = dde.dim();
                let mut m = vec![Complex64::new(0.0, 0.0); d * d];
                let f = |s: Complex64| {
                    dde.characteristic_matrix_into(s, &mut m);
                    divide(s, complex_det(d, &mut m))
                };
                winding(f, dde.tau_max(), re, im, budget)
            }
        }
    }
}

/// The step bound of [`winding`]: a quarter of the delay's period in `Im s` (a step over
/// several periods of `e^{−sτ}` can turn the argument by a multiple of 2π and look like none),
/// at most 0.5.
fn step_max(tau: f64) -> f64 {
    (std::f64::consts::FRAC_PI_2 / tau.max(1e-3)).min(0.5)
}

/// The fewest evaluations a count over the rectangle `re.0 < Re s < re.1`, `|Im s| < im` can
/// take: the length of the upper half of its boundary over the largest step.
pub(crate) fn count_cost(tau: f64, re: (f64, f64), im: f64) -> f64 {
    (2.0 * im + (re.1 - re.0)) / step_max(tau)
}

/// The number of zeros of `f` (a characteristic function with delays up to `tau`, real on the
/// real axis) in the rectangle `re.0 < Re s < re.1`, `|Im s| < im`, by the argument
/// principle: the change of `arg f` along its boundary (twice that along its upper half), in steps whose argument change stays below π/4 (halved until
/// it does). `None` if that takes more than `budget` evaluations, a step shrinks below 1e-12
/// of the side (a zero on the boundary), or the winding is not close to a non-negative
/// integer.
fn winding(
    mut f: impl FnMut(Complex64) -> Complex64,
    tau: f64,
    re: (f64, f64),
    im: f64,
    budget: usize,
) -> Option<usize> {
    use std::f64::consts::{FRAC_PI_8, PI};
    // f is real on the real axis (f(s̄) = conj f(s)): the change of argument along the lower
    // half of the boundary equals that along the upper half, so only the upper half is
    // walked, from (re.1, 0) to (re.0, 0) counter-clockwise
    let corners = [
        Complex64::new(re.1, 0.0),
        Complex64::new(re.1, im),
        Complex64::new(re.0, im),
        Complex64::new(re.0, 0.0),
    ];
    let mut eval = |s: Complex64| {
        let v = f(s);
        (v.re.is_finite() && v.im.is_finite() && v != Complex64::new(0.0, 0.0)).then_some(v)
    };
    let h_max = step_max(tau);
    const E2: f64 = std::f64::consts::E * std::f64::consts::E;
    let mut evals = 0usize;
    let mut total = 0.0f64;
    for k in 0..3 {
        let (a, b) = (corners[k], corners[k + 1]);
        let len = (b - a).norm();
        if len == 0.0 {
            continue;
        }
        let mut fa = eval(a)?;
        evals += 1;
        // the edge parameter t ∈ [0, 1]; the step is doubled (up to h_max) after an easy step
        // (an argument change below π/8) and halved where the argument turns by more than
        // π/4 or the modulus changes by more than a factor e (a root close to the edge)
        let mut t = 0.0f64;
        let dt_max = (h_max / len).min(0.25);
        let mut dt = dt_max;
        while t < 1.0 {
            let t1 = (t + dt).min(1.0);
            let fb = eval(a + (b - a) * t1)?;
            evals += 1;
            if evals > budget {
                return None;
            }
            let q = fb / fa;
            // |arg q| ≤ π/4 and e^{−1} ≤ |q| ≤ e, without the logarithm
            let m2 = q.norm_sqr();
            if !(q.re >= q.im.abs() && m2 <= E2 && m2 * E2 >= 1.0) {
                dt *= 0.5;
                if dt < 1e-12 {
                    return None;
                }
                continue;
            }
            let step = q.arg();
            total += step;
            fa = fb;
            t = t1;
            if step.abs() < FRAC_PI_8 {
                dt = (dt * 2.0).min(dt_max);
            }
        }
    }
    let winding = 2.0 * total / (2.0 * PI);
    let k = winding.round();
    ((winding - k).abs() < 0.1 && k >= 0.0).then_some(k as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dde::Matrix;

    /// The number of roots of `det Δ` in the rectangle `re.0 < Re s < re.1`, `|Im s| < im`, by
    /// the argument principle: the change of `arg det Δ` along its boundary, in steps whose
    /// argument change stays below π/4 (halved until it does). `None` if that takes more than
    /// `budget` evaluations, a step shrinks below 1e-12 of the side (a root on the boundary), or
    /// the winding is not close to an integer.
    fn roots_in_rectangle(
        dde: &LinearDde,
        re: (f64, f64),
        im: f64,
        budget: usize,
    ) -> Option<usize> {
        let d = dde.dim();
        let mut m = vec![Complex64::new(0.0, 0.0); d * d];
        let det = |s: Complex64| {
            dde.characteristic_matrix_into(s, &mut m);
            complex_det(d, &mut m)
        };
        winding(det, dde.tau_max(), re, im, budget)
    }

    /// Roots of `x' = a x + b x(t − τ)` by brute force: the argument principle on a fine
    /// rectangle agrees with the Lambert-W roots, and the reach bounds every root found by
    /// Newton from a grid of starts.
    fn scalar(a: f64, b: f64, tau: f64) -> LinearDde {
        LinearDde::new(
            Matrix::from_rows(&[&[a]]),
            vec![(tau, Matrix::from_rows(&[&[b]]))],
        )
        .unwrap()
    }

    /// Newton on `det Δ` from a grid of starts: the distinct roots found in the box.
    fn roots_by_newton(dde: &LinearDde, re: (f64, f64), im: f64) -> Vec<Complex64> {
        let mut found: Vec<Complex64> = Vec::new();
        for i in 0..=40 {
            for j in 0..=40 {
                let mut s = Complex64::new(
                    re.0 + (re.1 - re.0) * i as f64 / 40.0,
                    -im + 2.0 * im * j as f64 / 40.0,
                );
                for _ in 0..60 {
                    let (f, df) = dde.characteristic_determinant_and_derivative(s);
                    let step = f / df;
                    s -= step;
                    if step.norm().is_nan() || step.norm() <= 1e-13 * s.norm().max(1.0) {
                        break;
                    }
                }
                let ok = dde.characteristic_determinant(s).norm()
                    <= 1e-9 * dde.determinant_scale(s)
                    && s.re > re.0
                    && s.re < re.1
                    && s.im.abs() < im;
                if ok
                    && found
                        .iter()
                        .all(|r| (r - s).norm() > 1e-7 * s.norm().max(1.0))
                {
                    found.push(s);
                }
            }
        }
        found
    }

    #[test]
    fn count_agrees_with_newton_roots_of_scalar_dde() {
        for &(a, b, tau) in &[
            (0.0, -1.0, 1.0),
            (-0.5, -2.0, 3.0),
            (0.3, -1.5, 0.7),
            (-2.0, 1.0, 5.0),
        ] {
            let dde = scalar(a, b, tau);
            let (re, im) = ((-1.5, 3.0), 12.0);
            let newton = roots_by_newton(&dde, re, im);
            let counted = roots_in_rectangle(&dde, re, im, 100_000).unwrap();
            assert_eq!(counted, newton.len(), "a {a} b {b} tau {tau}: {newton:?}");
        }
    }

    #[test]
    fn reach_bounds_every_root_right_of_the_line() {
        // a 3 × 3 system with one delayed component (LuGre-like: an oscillator, a stiff
        // mode) and a 2 × 2 system with two delays and a full delayed matrix
        let lugre = LinearDde::new(
            Matrix::from_rows(&[&[0.0, 1.0, 0.0], &[-2.5, -1.2, 80.0], &[0.0, -0.4, -60.0]]),
            vec![(6.0, {
                let mut r = Matrix::zeros(3);
                r.set(1, 0, 1.5);
                r
            })],
        )
        .unwrap();
        let two = LinearDde::new(
            Matrix::from_rows(&[&[-1.0, 2.0], &[-0.5, -0.3]]),
            vec![
                (1.3, Matrix::from_rows(&[&[0.2, -0.4], &[0.7, 0.1]])),
                (4.0, Matrix::from_rows(&[&[0.0, 0.3], &[-0.6, 0.0]])),
            ],
        )
        .unwrap();
        for dde in [&lugre, &two] {
            let reach = RootReach::new(dde).unwrap();
            for c in [-0.6, -0.3, -0.1, 0.0, 0.2] {
                let Some(r) = reach.beyond(c, 1e-3) else {
                    // no root right of the line beyond |s| = 1e-3
                    assert_eq!(roots_in_rectangle(dde, (c, 10.0), 10.0, 1_000_000), Some(0));
                    continue;
                };
                assert!(r.is_finite(), "c {c}");
                // no root right of the line lies beyond the bound: the count in the bound's
                // box equals the count in one twice as large, and every root Newton finds
                // in the box lies inside it
                let inner = roots_in_rectangle(dde, (c, r), r, 1_000_000).unwrap();
                assert_eq!(
                    reach.count_others(dde, (c, r), r, 1_000_000, &[]),
                    Some(inner)
                );
                let outer = roots_in_rectangle(dde, (c, 2.0 * r), 2.0 * r, 1_000_000).unwrap();
                assert_eq!(inner, outer, "c {c}: bound {r}");
                let roots = roots_by_newton(dde, (c, r), r);
                for s in &roots {
                    assert!(s.norm() <= r, "c {c}: root {s} beyond the bound {r}");
                }
                // dividing out the roots Newton found (with Im ≥ 0) leaves the others
                let upper: Vec<Complex64> = roots.iter().copied().filter(|s| s.im >= 0.0).collect();
                let share: usize = upper
                    .iter()
                    .map(|s| if s.im.abs() <= 1e-12 { 1 } else { 2 })
                    .sum();
                assert_eq!(
                    reach
                        .count_others(dde, (c, r), r, 1_000_000, &upper)
                        .map(|k| k + share),
                    Some(inner),
                    "c {c}: {upper:?}"
                );
                let largest = roots.iter().map(|s| s.norm()).fold(0.0, f64::max);
                eprintln!("c {c}: bound {r}, {inner} roots, largest found {largest}");
                // a disc beyond the bound needs no check
                assert_eq!(reach.beyond(c, 1.01 * r), None);
            }
        }
    }

    #[test]
    fn adjugate_polynomials_give_the_characteristic_function() {
        // det Δ(s) = Π_i (s − λ_i) − Σ_k e^{−s τ_k} q_k(s) for one delayed component
        let dde = LinearDde::new(
            Matrix::from_rows(&[&[0.0, 1.0, 0.0], &[-2.5, -1.2, 80.0], &[0.3, -0.4, -60.0]]),
            vec![
                (0.7, {
                    let mut r = Matrix::zeros(3);
                    r.set(1, 0, 1.5);
                    r.set(2, 0, -0.2);
                    r
                }),
                (2.0, {
                    let mut r = Matrix::zeros(3);
                    r.set(0, 0, 0.4);
                    r
                }),
            ],
        )
        .unwrap();
        let reach = RootReach::new(&dde).unwrap();
        let Bound::Polynomial(_, terms) = &reach.bound else {
            panic!("one delayed component")
        };
        for s in [
            Complex64::new(0.3, 1.1),
            Complex64::new(-2.0, 7.0),
            Complex64::new(5.0, -0.5),
        ] {
            let p: Complex64 = reach.lambda.iter().map(|l| s - l).product();
            let q: Complex64 = terms
                .iter()
                .map(|(tau, q)| {
                    (-s * tau).exp()
                        * q.iter()
                            .rev()
                            .fold(Complex64::new(0.0, 0.0), |a, &x| a * s + x)
                })
                .sum();
            let want = dde.characteristic_determinant(s);
            assert!(
                (p - q - want).norm() <= 1e-12 * dde.determinant_scale(s),
                "{s}: {} against {want}",
                p - q
            );
        }
    }

    #[test]
    fn null_vectors_and_inverse() {
        // A_0 with eigenvalues 1, 2, 3 in a non-orthogonal basis
        let dde = LinearDde::new(
            Matrix::from_rows(&[&[2.0, 1.0, 0.0], &[0.0, 1.0, 0.5], &[0.0, 0.0, 3.0]]),
            vec![(1.0, Matrix::identity(3))],
        )
        .unwrap();
        let reach = RootReach::new(&dde).unwrap();
        // V⁻¹ I V = I: the delayed term's matrix is the identity in any eigenbasis
        let Bound::Entrywise(terms) = &reach.bound else {
            panic!("three delayed components")
        };
        let (_, b) = &terms[0];
        for r in 0..3 {
            for c in 0..3 {
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((b[r * 3 + c] - want).abs() < 1e-12, "{b:?}");
            }
        }
        // a Jordan block has no eigenbasis
        let jordan = LinearDde::new(
            Matrix::from_rows(&[&[1.0, 1.0], &[0.0, 1.0]]),
            vec![(1.0, Matrix::identity(2))],
        )
        .unwrap();
        assert!(RootReach::new(&jordan).is_none());
    }
}
