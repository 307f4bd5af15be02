//! The solution history `x(s)` for `s ≤ t`: the initial function on `[t0 − τmax, t0]` followed
//! by the dense-output polynomials of the accepted steps, kept in a ring buffer that spans only
//! `[t − span, t]` (`span ≥ τmax`), so memory is `O(span / h)`, never `O(t)`.
//!
//! Every step stores `w` coefficient vectors `r1..r_w` (`w` = 5, or 8 when DOP853 may run or
//! with Radau IIA) of the polynomial in Hairer's nested form
//! `x(t_n + θh) = r1 + θ (r2 + (1−θ) (r3 + θ (r4 + (1−θ) (r5 + θ (r6 + (1−θ) (r7 + θ r8))))))`:
//! `contd5` for Dormand–Prince (order 4, `r6.. = 0`), the order-3 dense output of Rodas4
//! (`r5.. = 0`), `contd8` for DOP853 (order 7, all eight) and the collocation polynomial of
//! Radau IIA (degree 5, `r7.. = 0`).

use std::fmt;
use std::sync::Arc;

/// A function `φ(s, out)` writing a state into `out`.
pub type StateFn = Arc<dyn Fn(f64, &mut [f64]) + Send + Sync>;

/// The initial function `φ(s)`, `s ≤ t0`; also gives the initial state `φ(t0)`.
#[derive(Clone)]
pub enum InitialFunction {
    /// A constant state.
    Constant(Vec<f64>),
    /// A function `φ(s, out)` that writes the state at `s ≤ t0` into `out` (length `d`).
    Function(StateFn),
}

impl fmt::Debug for InitialFunction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitialFunction::Constant(v) => f.debug_tuple("Constant").field(v).finish(),
            InitialFunction::Function(_) => f.write_str("Function(..)"),
        }
    }
}

impl InitialFunction {
    /// `φ(s)` into `out`.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        match self {
            InitialFunction::Constant(v) => out.copy_from_slice(&v[..out.len()]),
            InitialFunction::Function(f) => f(s, out),
        }
    }

    /// `φ'(s)` into `out` (zero for a constant; central differences for a function).
    pub fn eval_derivative(&self, s: f64, out: &mut [f64], scratch: &mut [f64]) {
        match self {
            InitialFunction::Constant(_) => out.fill(0.0),
            InitialFunction::Function(f) => {
                let h = f64::EPSILON.cbrt() * s.abs().max(1.0);
                f(s + h, out);
                f(s - h, scratch);
                for (o, m) in out.iter_mut().zip(scratch.iter()) {
                    *o = (*o - m) / (2.0 * h);
                }
            }
        }
    }
}

/// `x(t_n + θ h)` of one step's dense polynomial, component `i`; `coef` holds `w` vectors of
/// length `d` (`w = coef.len() / d`, 5 or 8).
#[inline(always)]
pub(crate) fn dense_value(coef: &[f64], d: usize, i: usize, theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    if coef.len() == 5 * d {
        let r = [
            coef[i],
            coef[d + i],
            coef[2 * d + i],
            coef[3 * d + i],
            coef[4 * d + i],
        ];
        r[0] + theta * (r[1] + t1 * (r[2] + theta * (r[3] + t1 * r[4])))
    } else {
        // one bounds check for the eight look-ups (none where `d` and `i < d` are known)
        let coef = &coef[..8 * d];
        let r: [f64; 8] = std::array::from_fn(|k| coef[k * d + i]);
        r[0] + theta
            * (r[1]
                + t1 * (r[2]
                    + theta * (r[3] + t1 * (r[4] + theta * (r[5] + t1 * (r[6] + theta * r[7]))))))
    }
}

/// `d/dθ` of [`dense_value`] (inside out: `v_k = r_k + φ_k v_{k+1}` with `φ_k = θ` for even
/// `k`, `1 − θ` for odd `k`, so `v_k' = ±v_{k+1} + φ_k v_{k+1}'`).
#[inline]
pub(crate) fn dense_slope(coef: &[f64], d: usize, i: usize, theta: f64) -> f64 {
    let w = coef.len() / d;
    if w == 5 {
        // closed form of the quartic (as before DOP853 came: identical rounding)
        let t1 = 1.0 - theta;
        return coef[d + i]
            + (1.0 - 2.0 * theta) * coef[2 * d + i]
            + theta * (2.0 - 3.0 * theta) * coef[3 * d + i]
            + 2.0 * theta * t1 * (1.0 - 2.0 * theta) * coef[4 * d + i];
    }
    let (mut v, mut dv) = (coef[(w - 1) * d + i], 0.0);
    for k in (0..w - 1).rev() {
        let (phi, dphi) = if k % 2 == 0 {
            (theta, 1.0)
        } else {
            (1.0 - theta, -1.0)
        };
        dv = dphi * v + phi * dv;
        v = coef[k * d + i] + phi * v;
    }
    dv
}

/// Monomial coefficients `[a0, …, a7]` (`x = Σ a_k θ^k`) of component `i` of the nested form.
#[inline]
pub(crate) fn dense_monomials(coef: &[f64], d: usize, i: usize) -> [f64; 8] {
    let w = coef.len() / d;
    if w == 5 {
        // the quartic, expanded by hand (the rounding of the code before DOP853)
        let r = |k: usize| coef[k * d + i];
        return [
            r(0),
            r(1) + r(2),
            -r(2) + r(3) + r(4),
            -r(3) - 2.0 * r(4),
            r(4),
            0.0,
            0.0,
            0.0,
        ];
    }
    if w == 8 {
        // the width of Radau and DOP853: the loops below unroll
        return nested_to_monomials::<8>(coef, d, i);
    }
    nested_to_monomials::<0>(coef, d, i)
}

/// [`dense_monomials`] for `W` nested coefficients (0: `coef.len() / d`), by Horner's scheme
/// on the nested form: `p ← r_k + φ_k p` with `φ_k = θ` (even `k`) or `1 − θ` (odd `k`), so a
/// shift of `p` up by one degree or `p_m − p_{m−1}` (the top coefficient of `p` is 0 at each
/// stage, its degree being below 7).
#[inline]
fn nested_to_monomials<const W: usize>(coef: &[f64], d: usize, i: usize) -> [f64; 8] {
    let w = if W == 0 { coef.len() / d } else { W };
    let mut p = [0.0; 8];
    p[0] = coef[(w - 1) * d + i];
    for k in (0..w - 1).rev() {
        if k % 2 == 0 {
            for m in (1..8).rev() {
                p[m] = p[m - 1];
            }
            p[0] = 0.0;
        } else {
            for m in (1..8).rev() {
                p[m] -= p[m - 1];
            }
        }
        p[0] += coef[k * d + i];
    }
    p
}

/// The ring buffer of dense steps after the initial function: `cap` slots of start time,
/// step size and `w d` coefficients, the live ones being `head, head + 1, …` (mod `cap`).
#[derive(Clone, Debug)]
pub(crate) struct History {
    d: usize,
    /// Coefficient vectors per step (5 or 8).
    w: usize,
    t0: f64,
    initial: InitialFunction,
    cap: usize,
    head: usize,
    len: usize,
    starts: Vec<f64>,
    steps: Vec<f64>,
    coefs: Vec<f64>,
    hint: usize,
    scratch: Vec<f64>,
}

impl History {
    pub(crate) fn new(d: usize, w: usize, t0: f64, initial: InitialFunction) -> Self {
        let cap = 64;
        Self {
            d,
            w,
            t0,
            initial,
            cap,
            head: 0,
            len: 0,
            starts: vec![0.0; cap],
            steps: vec![0.0; cap],
            coefs: vec![0.0; cap * w * d],
            hint: 0,
            scratch: vec![0.0; d],
        }
    }

    /// Physical slot of logical step `i`.
    #[inline]
    fn slot(&self, i: usize) -> usize {
        let p = self.head + i;
        if p >= self.cap { p - self.cap } else { p }
    }

    #[inline]
    fn start(&self, i: usize) -> f64 {
        self.starts[self.slot(i)]
    }

    fn grow(&mut self) {
        let (w, cap) = (self.w * self.d, self.cap);
        let new_cap = 2 * cap;
        let mut starts = vec![0.0; new_cap];
        let mut steps = vec![0.0; new_cap];
        let mut coefs = vec![0.0; new_cap * w];
        for i in 0..self.len {
            let p = self.slot(i);
            starts[i] = self.starts[p];
            steps[i] = self.steps[p];
            coefs[i * w..(i + 1) * w].copy_from_slice(&self.coefs[p * w..(p + 1) * w]);
        }
        self.starts = starts;
        self.steps = steps;
        self.coefs = coefs;
        self.cap = new_cap;
        self.head = 0;
    }

    /// Append the step `[t, t + h]` with coefficients `coef` (`w d`) and drop the steps that
    /// end before `t + h − span`.
    pub(crate) fn push(&mut self, t: f64, h: f64, coef: &[f64], span: f64) {
        if self.len == self.cap {
            self.grow();
        }
        let p = self.slot(self.len);
        let w = self.w * self.d;
        self.starts[p] = t;
        self.steps[p] = h;
        self.coefs[p * w..(p + 1) * w].copy_from_slice(coef);
        self.len += 1;
        let horizon = t + h - span;
        while self.len > 1 && self.start(1) <= horizon {
            self.head = self.slot(1);
            self.len -= 1;
            self.hint = self.hint.saturating_sub(1);
        }
    }

    /// Number of stored steps (the memory footprint is `w d + 2` floats per step).
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Logical index of the step containing `s` (`s ≥ t0`, history not empty), searched from
    /// the previous hit: the delayed arguments move forward with the steps.
    #[inline]
    fn locate(&mut self, s: f64) -> usize {
        let n = self.len;
        let mut i = self.hint.min(n - 1);
        if self.start(i) <= s {
            // forward scan a few steps, then bisect
            let mut tries = 0;
            while i + 1 < n && self.start(i + 1) <= s {
                i += 1;
                tries += 1;
                if tries == 4 {
                    let (mut lo, mut hi) = (i, n);
                    while hi - lo > 1 {
                        let mid = (lo + hi) / 2;
                        if self.start(mid) <= s {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    i = lo;
                    break;
                }
            }
        } else {
            let (mut lo, mut hi) = (0, i);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                if self.start(mid) <= s {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            i = lo;
        }
        self.hint = i;
        i
    }

    /// `x(s)` into `out`.
    #[inline]
    pub(crate) fn eval(&mut self, s: f64, out: &mut [f64]) {
        if s < self.t0 || self.len == 0 {
            self.initial.eval(s, out);
            return;
        }
        let d = self.d;
        let i = self.locate(s);
        let p = self.slot(i);
        let theta = (s - self.starts[p]) / self.steps[p];
        let c = &self.coefs[p * self.w * d..(p + 1) * self.w * d];
        for (j, o) in out.iter_mut().enumerate().take(d) {
            *o = dense_value(c, d, j, theta);
        }
    }

    /// Component `j` of `x(s)`.
    #[inline]
    pub(crate) fn component(&mut self, s: f64, j: usize) -> f64 {
        if s < self.t0 || self.len == 0 {
            self.initial.eval(s, &mut self.scratch);
            return self.scratch[j];
        }
        let d = self.d;
        let i = self.locate(s);
        let p = self.slot(i);
        let theta = (s - self.starts[p]) / self.steps[p];
        let c = &self.coefs[p * self.w * d..(p + 1) * self.w * d];
        dense_value(c, d, j, theta)
    }

    /// `x_j(s)` for the components `j` listed in `which` into `out[j]`; the other entries of
    /// `out` are left as they are (the integrator keeps them zero).
    #[inline]
    pub(crate) fn eval_components(&mut self, s: f64, which: &[usize], out: &mut [f64]) {
        if s < self.t0 || self.len == 0 {
            self.initial.eval(s, &mut self.scratch);
            for &j in which {
                out[j] = self.scratch[j];
            }
            return;
        }
        let d = self.d;
        let i = self.locate(s);
        let p = self.slot(i);
        let theta = (s - self.starts[p]) / self.steps[p];
        let c = &self.coefs[p * self.w * d..(p + 1) * self.w * d];
        for &j in which {
            out[j] = dense_value(c, d, j, theta);
        }
    }

    /// `x'(s)` into `out`.
    pub(crate) fn eval_derivative(&mut self, s: f64, out: &mut [f64]) {
        if s < self.t0 || self.len == 0 {
            self.initial.eval_derivative(s, out, &mut self.scratch);
            return;
        }
        let d = self.d;
        let i = self.locate(s);
        let p = self.slot(i);
        let h = self.steps[p];
        let theta = (s - self.starts[p]) / h;
        let c = &self.coefs[p * self.w * d..(p + 1) * self.w * d];
        for (j, o) in out.iter_mut().enumerate().take(d) {
            *o = dense_slope(c, d, j, theta) / h;
        }
    }

    /// Samples of the stored stretch from `from` on: each step's nodes θ = 0, ¼, ½, ¾ and
    /// the final point, so that quartic interpolation through consecutive groups of five
    /// samples reproduces the dense output exactly.
    pub(crate) fn samples(&self, from: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
        let d = self.d;
        let mut times = Vec::new();
        let mut states = Vec::new();
        let n = self.len;
        for i in 0..n {
            let p = self.slot(i);
            let (a, h) = (self.starts[p], self.steps[p]);
            if a + h < from && i + 1 < n {
                continue;
            }
            let coef = &self.coefs[p * self.w * d..(p + 1) * self.w * d];
            let last = if i + 1 == n { 5 } else { 4 };
            for q in 0..last {
                let theta = q as f64 / 4.0;
                times.push(if q == 4 { a + h } else { a + theta * h });
                states.push((0..d).map(|j| dense_value(coef, d, j, theta)).collect());
            }
        }
        (times, states)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nested form, its monomial expansion and its derivative agree (expansion evaluated
    /// by Horner, derivative against a central difference), for 5 and 8 coefficient vectors.
    #[test]
    fn nested_form_monomials_and_slope_agree() {
        let d = 2;
        for w in [5, 8] {
            let coef: Vec<f64> = (0..w * d)
                .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0)
                .collect();
            for i in 0..d {
                let m = dense_monomials(&coef, d, i);
                assert!(
                    m[w..].iter().all(|&a| a == 0.0),
                    "degree {} for w = {w}",
                    m.len()
                );
                for q in 0..=10 {
                    let th = q as f64 / 10.0;
                    let v = dense_value(&coef, d, i, th);
                    let horner = m.iter().rev().fold(0.0, |acc, &c| acc * th + c);
                    assert!(
                        (v - horner).abs() <= 1e-12 * 100.0,
                        "w {w} θ {th}: {v} vs {horner}"
                    );
                    let e = 1e-6;
                    let fd = (dense_value(&coef, d, i, th + e) - dense_value(&coef, d, i, th - e))
                        / (2.0 * e);
                    let sl = dense_slope(&coef, d, i, th);
                    assert!(
                        (sl - fd).abs() <= 1e-6 * (1.0 + sl.abs()),
                        "w {w} θ {th}: {sl} vs {fd}"
                    );
                }
            }
        }
    }

    /// Pushing many steps keeps only the last `span`, across ring wrap-arounds and growth,
    /// and evaluation finds the right step (here: piecewise linear x = t).
    #[test]
    fn ring_buffer_keeps_the_span_and_finds_steps() {
        let mut h = History::new(1, 5, 0.0, InitialFunction::Constant(vec![0.0]));
        let dt = 0.01;
        for k in 0..10_000 {
            let t = k as f64 * dt;
            // x(t + θ dt) = t + θ dt: r1 = t, r2 = dt
            h.push(t, dt, &[t, dt, 0.0, 0.0, 0.0], 1.0);
            if k % 997 == 0 && t > 2.0 {
                let mut out = [0.0];
                for s in [t - 0.999, t - 0.5, t + 0.5 * dt, t - 0.25] {
                    h.eval(s, &mut out);
                    assert!((out[0] - s).abs() < 1e-12, "{s}: {}", out[0]);
                }
            }
        }
        assert!(h.len() <= 102, "{}", h.len());
    }
}
