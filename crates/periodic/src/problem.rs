//! The problem a periodic solution solves: `x'(t) = f(x(t), x(t − τ_1(p)), …, x(t − τ_K(p)), p)`
//! with constant delays that may depend on the continued parameter `p`, and exact first
//! derivatives of `f` (with respect to the current state, the delayed states and `p`).
//!
//! Write the right-hand side once over a generic [`normal_form::Scalar`] ([`GenericProblem`])
//! and wrap it in [`AutoDiffProblem`]: its derivatives then come from one evaluation on
//! [`Dual`] numbers (eight directions at a time), exact to rounding.

use normal_form::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A DDE with constant delays and one distinguished (continued) parameter `p`.
///
/// Delayed states come stacked as in `dde::DelaySystem`: `xd[k·d..(k+1)·d] = x(t − τ_k)`.
pub trait Problem {
    /// State dimension `d ≥ 1`.
    fn dim(&self) -> usize;
    /// Number of delays `K ≥ 0`.
    fn n_delays(&self) -> usize;
    /// The delays `τ_k(p) > 0` and their derivatives `dτ_k/dp` (zero unless `p` is a delay).
    fn delays(&self, p: f64, tau: &mut [f64], dtau_dp: &mut [f64]);
    /// `f = f(x, xd, p)`.
    fn rhs(&self, x: &[f64], xd: &[f64], p: f64, f: &mut [f64]);
    /// `f` with its exact first derivatives: `jx = ∂f/∂x` (`d × d` row-major), `jd` the `K`
    /// blocks `∂f/∂x(t − τ_k)` (`d × d` row-major each, one after the other), `jp = ∂f/∂p`
    /// (at fixed delayed states; the delays' own dependence on `p` is [`Problem::delays`]).
    #[allow(clippy::too_many_arguments)]
    fn derivatives(
        &self,
        x: &[f64],
        xd: &[f64],
        p: f64,
        f: &mut [f64],
        jx: &mut [f64],
        jd: &mut [f64],
        jp: &mut [f64],
    );
    /// Which components enter delayed (`true` at `j` if some `∂f/∂x_j(t − τ_k) ≠ 0`). The
    /// default says all; knowing better shrinks the Floquet eigenvalue problem.
    fn delayed_components(&self) -> Vec<bool> {
        vec![true; self.dim()]
    }
}

/// A right-hand side written once over any [`Scalar`], parameter included, so that
/// [`AutoDiffProblem`] can differentiate it exactly.
pub trait GenericProblem {
    /// State dimension `d`.
    fn dim(&self) -> usize;
    /// Number of delays `K`.
    fn n_delays(&self) -> usize;
    /// `τ_k(p)` and `dτ_k/dp`, as [`Problem::delays`].
    fn delays(&self, p: f64, tau: &mut [f64], dtau_dp: &mut [f64]);
    /// `f = f(x, xd, p)` over any scalar type.
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]);
    /// As [`Problem::delayed_components`].
    fn delayed_components(&self) -> Vec<bool> {
        vec![true; self.dim()]
    }
}

/// `+ f64`, `− f64` (on the value) and `/ f64` (as `· (1/f64)`) for a dual-number type with a
/// value field `v` and a `Mul<f64>`.
macro_rules! f64_shift_ops {
    ($t:ty) => {
        impl std::ops::Add<f64> for $t {
            type Output = Self;
            #[inline]
            fn add(mut self, o: f64) -> Self {
                self.v += o;
                self
            }
        }
        impl std::ops::Sub<f64> for $t {
            type Output = Self;
            #[inline]
            fn sub(mut self, o: f64) -> Self {
                self.v -= o;
                self
            }
        }
        impl std::ops::Div<f64> for $t {
            type Output = Self;
            #[inline]
            fn div(self, o: f64) -> Self {
                self * (1.0 / o)
            }
        }
    };
}
pub(crate) use f64_shift_ops;

/// Number of simultaneous directions of a [`Dual`].
pub const DUAL_DIRECTIONS: usize = 8;

/// A dual number with [`DUAL_DIRECTIONS`] infinitesimal parts `ε_i` (`ε_i ε_j = 0`): evaluating
/// `f` at `y + Σ ε_i e_i` gives `f(y)` and the directional derivatives `Df(y) e_i` exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// The derivative parts.
    pub d: [f64; DUAL_DIRECTIONS],
}

impl Dual {
    /// `v + ε_i` (`i < DUAL_DIRECTIONS`), or the constant `v` when `i` is `None`.
    pub fn variable(v: f64, i: Option<usize>) -> Self {
        let mut d = [0.0; DUAL_DIRECTIONS];
        if let Some(i) = i {
            d[i] = 1.0;
        }
        Self { v, d }
    }

    #[inline]
    fn scale_add(self, a: f64) -> Self {
        Self {
            v: self.v,
            d: self.d.map(|x| x * a),
        }
    }
}

impl Add for Dual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}
impl Sub for Dual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}
impl Mul for Dual {
    type Output = Self;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
}
impl Div for Dual {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let r = 1.0 / o.v;
        let q = self.v * r;
        Self {
            v: q,
            d: std::array::from_fn(|i| (self.d[i] - q * o.d[i]) * r),
        }
    }
}
impl Neg for Dual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            v: -self.v,
            d: self.d.map(|x| -x),
        }
    }
}
f64_shift_ops!(Dual);
impl Mul<f64> for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Self {
            v: self.v * o,
            d: self.d.map(|x| x * o),
        }
    }
}
impl Scalar for Dual {
    #[inline]
    fn cst(v: f64) -> Self {
        Self {
            v,
            d: [0.0; DUAL_DIRECTIONS],
        }
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.v.exp();
        let mut r = self.scale_add(e);
        r.v = e;
        r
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

/// A [`GenericProblem`] with exact first derivatives by forward-mode AD on [`Dual`] numbers:
/// the `d (K + 1) + 1` input directions (state, delayed states, parameter) are seeded eight at
/// a time, so a `d = 3`, `K = 1` problem needs one evaluation for `f` and all its Jacobians.
#[derive(Clone, Debug, PartialEq)]
pub struct AutoDiffProblem<G>(pub G);

impl<G: GenericProblem> Problem for AutoDiffProblem<G> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn n_delays(&self) -> usize {
        self.0.n_delays()
    }
    fn delays(&self, p: f64, tau: &mut [f64], dtau_dp: &mut [f64]) {
        self.0.delays(p, tau, dtau_dp);
    }
    fn rhs(&self, x: &[f64], xd: &[f64], p: f64, f: &mut [f64]) {
        self.0.rhs_generic(x, xd, p, f);
    }
    fn derivatives(
        &self,
        x: &[f64],
        xd: &[f64],
        p: f64,
        f: &mut [f64],
        jx: &mut [f64],
        jd: &mut [f64],
        jp: &mut [f64],
    ) {
        let d = self.0.dim();
        let nd = xd.len();
        let total = d + nd + 1;
        let mut hx = vec![Dual::cst(0.0); d];
        let mut hd = vec![Dual::cst(0.0); nd];
        let mut out = vec![Dual::cst(0.0); d];
        let mut start = 0;
        while start < total {
            let dir = |j: usize| (j >= start && j < start + DUAL_DIRECTIONS).then(|| j - start);
            for (j, h) in hx.iter_mut().enumerate() {
                *h = Dual::variable(x[j], dir(j));
            }
            for (j, h) in hd.iter_mut().enumerate() {
                *h = Dual::variable(xd[j], dir(d + j));
            }
            let hp = Dual::variable(p, dir(d + nd));
            self.0.rhs_generic(&hx, &hd, hp, &mut out);
            for (i, o) in out.iter().enumerate() {
                f[i] = o.v;
                for j in start..(start + DUAL_DIRECTIONS).min(total) {
                    let v = o.d[j - start];
                    if j < d {
                        jx[i * d + j] = v;
                    } else if j < d + nd {
                        let (k, c) = ((j - d) / d, (j - d) % d);
                        jd[k * d * d + i * d + c] = v;
                    } else {
                        jp[i] = v;
                    }
                }
            }
            start += DUAL_DIRECTIONS;
        }
    }
    fn delayed_components(&self) -> Vec<bool> {
        self.0.delayed_components()
    }
}

/// A right-hand side with two parameters `p = (p1, p2)`, written once over any [`Scalar`]
/// (delays included), for the continuation of folds of periodic orbits in two parameters
/// ([`crate::fold`]): first and second derivatives with respect to the states and both
/// parameters come from evaluations on dual and hyper-dual numbers.
///
/// `p1` is the parameter of the one-parameter branches the folds lie on, `p2` the second
/// parameter of the fold curve.
pub trait GenericProblem2 {
    /// State dimension `d`.
    fn dim(&self) -> usize;
    /// Number of delays `K`.
    fn n_delays(&self) -> usize;
    /// The delays `τ_k(p1, p2)` over any scalar (constant ones as `T::cst`).
    fn delays_generic<T: Scalar>(&self, p: [T; 2], tau: &mut [T]);
    /// `f = f(x, xd, p1, p2)` over any scalar type.
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: [T; 2], f: &mut [T]);
    /// As [`Problem::delayed_components`].
    fn delayed_components(&self) -> Vec<bool> {
        vec![true; self.dim()]
    }
}

/// The one-parameter problem in `p1` of a [`GenericProblem2`] at a fixed `p2` (settable, so
/// one collocation corrector serves a whole fold curve).
pub(crate) struct FixedSecond<'a, G> {
    pub problem: &'a G,
    pub p2: std::cell::Cell<f64>,
}

impl<G: GenericProblem2> GenericProblem for FixedSecond<'_, G> {
    fn dim(&self) -> usize {
        self.problem.dim()
    }
    fn n_delays(&self) -> usize {
        self.problem.n_delays()
    }
    fn delays(&self, p: f64, tau: &mut [f64], dtau_dp: &mut [f64]) {
        let mut t = vec![Dual::cst(0.0); tau.len()];
        self.problem.delays_generic(
            [Dual::variable(p, Some(0)), Dual::cst(self.p2.get())],
            &mut t,
        );
        for ((a, b), v) in tau.iter_mut().zip(dtau_dp.iter_mut()).zip(&t) {
            *a = v.v;
            *b = v.d[0];
        }
    }
    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], p: T, f: &mut [T]) {
        self.problem
            .rhs_generic(x, xd, [p, T::cst(self.p2.get())], f);
    }
    fn delayed_components(&self) -> Vec<bool> {
        self.problem.delayed_components()
    }
}
