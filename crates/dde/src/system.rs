//! The delay-system trait: `x'(t) = f(t, x(t), x(t − τ_1), …, x(t − τ_K))` with constant delays.

/// A system of delay differential equations with constant delays `τ_k > 0`.
///
/// Delayed states are passed as one slice `xd` of length `K·d`, where
/// `xd[k·d .. (k+1)·d] = x(t − τ_k)`. A system with no delays (an ODE) returns an empty
/// [`delays`](DelaySystem::delays) slice and receives an empty `xd`.
pub trait DelaySystem {
    /// State dimension `d`.
    fn dim(&self) -> usize;

    /// The constant delays `τ_1, …, τ_K`, each finite and `> 0`.
    fn delays(&self) -> &[f64];

    /// Evaluate `dx = f(t, x, xd)`.
    fn rhs(&self, t: f64, x: &[f64], xd: &[f64], dx: &mut [f64]);

    /// The Jacobians `jx = ∂f/∂x` (`d × d`, row-major) and `jd = [∂f/∂x(t − τ_k)]_k`
    /// (`K` blocks of `d × d`, row-major, one after the other).
    ///
    /// The default uses central differences ([`fd_jacobians`]); implementors that know the
    /// derivatives analytically should override it.
    fn jacobians(&self, t: f64, x: &[f64], xd: &[f64], jx: &mut [f64], jd: &mut [f64]) {
        fd_jacobians(self, t, x, xd, jx, jd);
    }

    /// Which state components enter delayed: `true` at `j` if `∂f/∂x_j(t − τ_k) ≠ 0` for some
    /// `k`. The default says every component; systems that know better (LuGre: only the
    /// position) let the spectral method discretise a smaller history.
    fn delayed_components(&self) -> Vec<bool> {
        vec![true; self.dim()]
    }

    /// A scalar function `σ(t, x)` whose zero set is where the right-hand side is not smooth
    /// in `x(t)` (LuGre: `vr = vb − u`, where `|vr|` has its kink), or `None` (the default: `f`
    /// is smooth). Integrators that honour it end a step on each sign change of `σ` along the
    /// solution, so no step straddles the kink.
    fn switching(&self, _t: f64, _x: &[f64]) -> Option<f64> {
        None
    }
}

/// Central-difference Jacobians of any [`DelaySystem`], with step `h_j = ε^{1/3} max(1, |v_j|)`.
pub fn fd_jacobians<S: DelaySystem + ?Sized>(
    sys: &S,
    t: f64,
    x: &[f64],
    xd: &[f64],
    jx: &mut [f64],
    jd: &mut [f64],
) {
    let d = sys.dim();
    let eps = f64::EPSILON.cbrt();
    let mut fp = vec![0.0; d];
    let mut fm = vec![0.0; d];
    let mut xp = x.to_vec();
    for j in 0..d {
        let h = eps * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        sys.rhs(t, &xp, xd, &mut fp);
        xp[j] = x[j] - h;
        sys.rhs(t, &xp, xd, &mut fm);
        xp[j] = x[j];
        for i in 0..d {
            jx[i * d + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut xdp = xd.to_vec();
    for k in 0..sys.delays().len() {
        for j in 0..d {
            let idx = k * d + j;
            let h = eps * xd[idx].abs().max(1.0);
            xdp[idx] = xd[idx] + h;
            sys.rhs(t, x, &xdp, &mut fp);
            xdp[idx] = xd[idx] - h;
            sys.rhs(t, x, &xdp, &mut fm);
            xdp[idx] = xd[idx];
            for i in 0..d {
                jd[k * d * d + i * d + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
    }
}
