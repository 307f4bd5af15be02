//! The right-hand side of eq. (7), written once for any [`normal_form::Scalar`], so that
//! forward-mode AD ([`normal_form::AutoDiff`]) gives its exact first, second and third
//! derivatives. Same equations, same delay convention as [`crate::LuGre`] (which stays the
//! `f64` system with hand-written Jacobians); tests check that the two agree.

use crate::{ParamError, Params};
use normal_form::{AutoDiff, GenericRhs, Scalar};

/// Eq. (7) generic over the number type: state `(x, u, z)`, one delay `t1` (none if `t1 = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct LuGreAd {
    params: Params,
    delays: Vec<f64>,
}

impl LuGreAd {
    /// The system at `params` (validated first).
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.validate()?;
        let delays = if params.t1 > 0.0 {
            vec![params.t1]
        } else {
            Vec::new()
        };
        Ok(Self { params, delays })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
}

impl GenericRhs for LuGreAd {
    fn dim(&self) -> usize {
        3
    }

    fn delays(&self) -> &[f64] {
        &self.delays
    }

    fn rhs_generic<T: Scalar>(&self, x: &[T], xd: &[T], dx: &mut [T]) {
        let p = &self.params;
        let (pos, u, z) = (x[0], x[1], x[2]);
        let vr = -u + p.vb;
        // g(vr) = μk + (μs − μk) e^{−(vr/vs)²}   (eq. 6)
        let r = vr / p.vs;
        let g = (-(r * r)).exp() * (p.mu_s - p.mu_k) + p.mu_k;
        // z' = vr − σ0 z |vr| / g   (eq. 5), f = σ0 z + σ1 z' + σ2 vr   (eq. 4)
        let zdot = vr - z * vr.abs() / g * p.sigma0;
        let f = z * p.sigma0 + zdot * p.sigma1 + vr * p.sigma2;
        // N = n0 + kc1 (x(τ − t1) − x); with t1 = 0 the feedback vanishes
        let normal = if self.delays.is_empty() {
            T::cst(p.n0)
        } else {
            (xd[0] - pos) * p.kc1 + p.n0
        };
        dx[0] = u;
        dx[1] = -(u * (2.0 * p.xi)) - pos + normal * f;
        dx[2] = zdot;
    }
}

/// The LuGre system with exact derivatives of every order up to three.
pub type LuGreDerivatives = AutoDiff<LuGreAd>;

/// [`LuGreAd`] wrapped for AD: a [`dde::DelaySystem`] and a [`normal_form::DdeDerivatives`].
pub fn lugre_derivatives(params: Params) -> Result<LuGreDerivatives, ParamError> {
    LuGreAd::new(params).map(AutoDiff)
}
