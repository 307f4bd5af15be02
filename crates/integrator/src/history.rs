//! The solution history `x(s)` for `s ≤ t`: the initial function on `[t0 − τmax, t0]` followed
//! by the dense-output polynomials of the accepted steps, kept in a ring buffer that spans only
//! `[t − span, t]` (`span ≥ τmax`), so memory is `O(span / h)`, never `O(t)`.
//!
//! Every step stores five coefficient vectors `r1..r5` of the quartic
//! `x(t_n + θh) = r1 + θ (r2 + (1−θ) (r3 + θ (r4 + (1−θ) r5)))` — Hairer's `contd5` form for
//! Dormand–Prince (order 4), and with `r5 = 0` the order-3 dense output of Rodas4.

use std::collections::VecDeque;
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

/// `x(t_n + θ h)` of one step's dense polynomial, component `i`.
#[inline]
pub(crate) fn dense_value(coef: &[f64], d: usize, i: usize, theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    coef[i]
        + theta
            * (coef[d + i]
                + t1 * (coef[2 * d + i] + theta * (coef[3 * d + i] + t1 * coef[4 * d + i])))
}

/// `d/dθ` of [`dense_value`].
#[inline]
pub(crate) fn dense_slope(coef: &[f64], d: usize, i: usize, theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    coef[d + i]
        + (1.0 - 2.0 * theta) * coef[2 * d + i]
        + theta * (2.0 - 3.0 * theta) * coef[3 * d + i]
        + 2.0 * theta * t1 * (1.0 - 2.0 * theta) * coef[4 * d + i]
}

/// The ring buffer of dense steps after the initial function.
#[derive(Clone, Debug)]
pub(crate) struct History {
    d: usize,
    t0: f64,
    initial: InitialFunction,
    starts: VecDeque<f64>,
    steps: VecDeque<f64>,
    coefs: VecDeque<f64>,
    scratch: Vec<f64>,
}

impl History {
    pub(crate) fn new(d: usize, t0: f64, initial: InitialFunction) -> Self {
        Self {
            d,
            t0,
            initial,
            starts: VecDeque::new(),
            steps: VecDeque::new(),
            coefs: VecDeque::new(),
            scratch: vec![0.0; d],
        }
    }

    /// Append the step `[t, t + h]` with coefficients `coef` (`5d`) and drop the steps that
    /// end before `t + h − span`.
    pub(crate) fn push(&mut self, t: f64, h: f64, coef: &[f64], span: f64) {
        self.starts.push_back(t);
        self.steps.push_back(h);
        self.coefs.extend(coef.iter().copied());
        let horizon = t + h - span;
        while self.starts.len() > 1 && self.starts[1] <= horizon {
            self.starts.pop_front();
            self.steps.pop_front();
            self.coefs.drain(..5 * self.d);
        }
    }

    /// Number of stored steps (the memory footprint is `5d` floats per step).
    pub(crate) fn len(&self) -> usize {
        self.starts.len()
    }

    /// Index of the step containing `s` (`s ≥ t0`) and its θ.
    #[inline]
    fn locate(&self, s: f64) -> (usize, f64) {
        let n = self.starts.len();
        let i = self
            .starts
            .partition_point(|&a| a <= s)
            .saturating_sub(1)
            .min(n - 1);
        (i, (s - self.starts[i]) / self.steps[i])
    }

    /// `x(s)` for the components in `mask` (`None` for all) into `out`.
    pub(crate) fn eval(&mut self, s: f64, mask: Option<&[bool]>, out: &mut [f64]) {
        if s < self.t0 || self.starts.is_empty() {
            self.initial.eval(s, out);
            return;
        }
        let d = self.d;
        let (i, theta) = self.locate(s);
        let t1 = 1.0 - theta;
        let base = 5 * d * i;
        let c = &self.coefs;
        for j in 0..d {
            if mask.is_some_and(|m| !m[j]) {
                out[j] = 0.0;
                continue;
            }
            out[j] = c[base + j]
                + theta
                    * (c[base + d + j]
                        + t1 * (c[base + 2 * d + j]
                            + theta * (c[base + 3 * d + j] + t1 * c[base + 4 * d + j])));
        }
    }

    /// `x'(s)` into `out`.
    pub(crate) fn eval_derivative(&mut self, s: f64, out: &mut [f64]) {
        if s < self.t0 || self.starts.is_empty() {
            self.initial.eval_derivative(s, out, &mut self.scratch);
            return;
        }
        let d = self.d;
        let (i, theta) = self.locate(s);
        let base = 5 * d * i;
        let h = self.steps[i];
        let coef: Vec<f64> = (0..5 * d).map(|k| self.coefs[base + k]).collect();
        for (j, o) in out.iter_mut().enumerate().take(d) {
            *o = dense_slope(&coef, d, j, theta) / h;
        }
    }

    /// Samples of the stored stretch `[t − span, t]`: each step's nodes θ = 0, ¼, ½, ¾ and
    /// the final point, so that quartic interpolation through consecutive groups of five
    /// samples reproduces the dense output exactly.
    pub(crate) fn samples(&self, from: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
        let d = self.d;
        let mut times = Vec::new();
        let mut states = Vec::new();
        let n = self.starts.len();
        let mut coef = vec![0.0; 5 * d];
        for i in 0..n {
            let (a, h) = (self.starts[i], self.steps[i]);
            if a + h < from && i + 1 < n {
                continue;
            }
            for (k, c) in coef.iter_mut().enumerate() {
                *c = self.coefs[5 * d * i + k];
            }
            let last = if i + 1 == n { 5 } else { 4 };
            for q in 0..last {
                let theta = q as f64 / 4.0;
                times.push(if q == 4 { a + h } else { a + theta * h });
                states.push((0..d).map(|j| dense_value(&coef, d, j, theta)).collect());
            }
        }
        (times, states)
    }
}
