//! The Radau IIA stepper of [`Method::Radau`](super::Method::Radau) (Hairer's `radau`,
//! Hairer & Wanner, *Solving ODEs II*, §IV.8): one trial step of the 5-stage collocation
//! method by simplified Newton, split by the real block diagonalisation of `A⁻¹` into one
//! real and two complex `d × d` systems, with the Jacobian at the predicted middle stage; the
//! filtered error estimate and predictive step control; steps that end on the zeros of
//! [`DelaySystem::switching`] (kinks of `f`); steps longer than a delay, whose stages take
//! the delayed values inside the step from the step's own polynomial (Guglielmi & Hairer,
//! RADAR5). The tableau is [`crate::radau::RadauTableau`].

// Index loops over stages and components read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::{Integrator, Options, Trial, Vec2};
use crate::history::dense_value;
use crate::linalg::{inverse3, inverse3_complex, lu_factor, lu_solve};
use crate::radau::RadauTableau;
use dde::DelaySystem;

/// Tableau, iteration matrices and controller memory of the Radau IIA stepper.
pub(super) struct RadauState {
    tab: &'static RadauTableau,
    /// Stage increments `z_i = Y_i − y` (`s d`), kept as the next step's starting values.
    z: Vec<f64>,
    /// The trial step's collocation polynomial (8 d coefficients).
    dense: Vec<f64>,
    /// The delayed states at the stage times (`s` blocks of `K d`).
    xd_stages: Vec<f64>,
    /// Newton residual in z, and its transform / the increment `ΔW` (`s d`).
    rp: Vec<f64>,
    w: Vec<f64>,
    /// `1 / (atol + rtol |y_q|)` for the Newton norm.
    inv_sc: Vec<f64>,
    /// LU of `γ̂/h I − J` (also the error filter) and its pivots.
    lu_r: Vec<f64>,
    piv_r: Vec<usize>,
    /// The explicit 3 × 3 inverses below are in use for this trial.
    explicit: bool,
    /// For d = 3: the inverses of `γ̂/h I − J` and (as re, im) of each `(α + iβ)/h I − J`.
    inv_r: [f64; 9],
    inv_c: Vec<([f64; 9], [f64; 9])>,
    /// LUs of the real `2d × 2d` forms of `(α + iβ)/h I − J`, one per complex pair.
    lu_c: Vec<f64>,
    piv_c: Vec<usize>,
    err: Vec<f64>,
    /// Newton's convergence-rate memory `θ/(1 − θ)` (Hairer's `FACCON`), damped between
    /// steps.
    newton_rate: f64,
    /// Newton stopping bound in units of the tolerance.
    newton_tol: f64,
    /// This step was already shortened to a predicted kink.
    shortened: bool,
    /// The step size proposed before the step was shortened to a kink (0: not shortened).
    h_unshortened: f64,
    /// Steps above this made Newton fail recently (grows again after easy steps).
    h_newton: f64,
    /// Previous accepted step size (for the extrapolated starting values and Gustafsson's
    /// controller); 0: none.
    h_prev: f64,
    /// No step accepted since the start or the last restart: the predictive controller has
    /// nothing to predict from.
    first_step: bool,
    /// `ln max(err, 1e-2)` of the last accepted step (Gustafsson's controller).
    ln_err_prev: f64,
}

/// `ln(1e-2)`, the floor of the error memory of the predictive controller.
const LN_1E_2: f64 = -4.605_170_185_988_091;

/// Radau IIA stages of [`Method::Radau`].
const RADAU_STAGES: usize = 5;
/// Newton iterations per trial step (Hairer's 7 rejected too many large steps on LuGre runs
/// that converge linearly at θ ≈ 0.1).
const RADAU_MAXIT: usize = 10;

impl<S: DelaySystem> Integrator<S> {
    /// One Radau IIA trial step of size `h` from `(t, y)` (Hairer's `radau5` generalised to
    /// `s` stages): simplified Newton on `(I − h A ⊗ J) Δz = −z + h (A ⊗ I) F(z)` from the
    /// extrapolated previous collocation polynomial, at most [`RADAU_MAXIT`] iterations with
    /// the convergence-rate test; error `(I − h γ0 J)^{−1} (γ0 h f0 + Σ e_j z_j)`, predictive
    /// (Gustafsson) control with exponent `1/(s + 1)`. The Jacobian (at the predicted middle
    /// stage) and the block factorisations are new in every trial; a trial that would
    /// straddle a zero of the switching function is shortened to end just past it. Same
    /// contract as [`Self::rosenbrock_step`].
    pub(super) fn radau_step(&mut self, h: f64) -> Trial {
        let mut ra = self
            .radau
            .take()
            .expect("Radau state exists with Method::Radau");
        let trial = if self.d == 3 && ra.tab.s == 5 {
            self.radau_trial::<5, 3>(&mut ra, h)
        } else {
            self.radau_trial::<0, 0>(&mut ra, h)
        };
        self.radau = Some(ra);
        trial
    }

    #[inline(never)]
    fn radau_trial<const NS: usize, const D: usize>(
        &mut self,
        ra: &mut RadauState,
        h: f64,
    ) -> Trial {
        // NS, D: stage count and dimension fixed at compile time (0: from the data)
        let (d, t) = (if D == 0 { self.d } else { D }, self.t);
        let s = if NS == 0 { ra.tab.s } else { NS };
        let n = s * d;
        // starting values: the previous collocation polynomial extrapolated (when the step
        // ratio is moderate), else the explicit Euler guess z_i = c_i h f
        let extrapolated = ra.h_prev > 0.0 && h <= 2.5 * ra.h_prev;
        if extrapolated {
            for i in 0..s {
                let theta = 1.0 + ra.tab.c[i] * h / ra.h_prev;
                for q in 0..d {
                    ra.z[i * d + q] = dense_value(&self.dense, d, q, theta) - self.y[q];
                }
            }
        } else {
            for i in 0..s {
                for q in 0..d {
                    ra.z[i * d + q] = ra.tab.c[i] * h * self.f[q];
                }
            }
        }
        // a kink predicted by the starting values: shorten the step to end just past it
        // before any Newton work (once per step; the check after Newton still applies)
        if extrapolated
            && !ra.shortened
            && let Some(theta) = self.radau_kink(ra, h, true)
        {
            ra.shortened = true;
            ra.h_unshortened = ra.h_unshortened.max(h);
            self.stats.kinks += 1;
            self.h = theta * h;
            self.h_exact = true;
            return Trial::Shortened;
        }
        // the delayed arguments of the stages that lie in the computed solution: the
        // same for every Newton iteration, looked up once
        let kd = self.xd.len();
        if ra.xd_stages.len() != s * kd {
            ra.xd_stages = vec![0.0; s * kd];
        }
        for i in 0..s {
            self.delayed_at(t + ra.tab.c[i] * h);
            ra.xd_stages[i * kd..(i + 1) * kd].copy_from_slice(&self.xd);
        }
        // a step longer than the smallest delay: the delayed arguments of the stages with
        // c_i h > τ_k lie inside this step, on its own collocation polynomial (the
        // overlapping of Guglielmi & Hairer's RADAR5), taken from the current iterate and
        // renewed after every Newton iteration
        let overlap = h > self.tau_min;
        if overlap {
            let w = self.dense.len();
            collocation_polynomial::<NS, D>(
                s,
                d,
                &ra.tab.dense,
                &ra.z,
                &self.y,
                &mut ra.dense[..w],
            );
            overlap_delayed(
                &ra.tab.c[..s],
                h,
                &self.delays,
                &self.delayed_idx,
                d,
                &ra.dense[..w],
                &mut ra.xd_stages,
            );
        }
        {
            // the Jacobian at the predicted middle stage, not at t: half the variation along
            // the step, so the simplified Newton iteration contracts faster (measured on the
            // LuGre benchmark: 40 % fewer evaluations at rtol = 1e-7)
            let m = s / 2;
            for q in 0..d {
                self.ytmp[q] = self.y[q] + ra.z[m * d + q];
            }
            let tm = t + ra.tab.c[m] * h;
            let xd = &ra.xd_stages[m * kd..(m + 1) * kd];
            self.sys
                .jacobians(tm, &self.ytmp, xd, &mut self.jx, &mut self.jd);
            self.stats.jac_evals += 1;
        }
        {
            // (the Jacobian is new in every trial, and so are these)
            // γ̂/h I − J and, per complex pair α ± iβ, the real 2d × 2d form of
            // (α + iβ)/h I − J: [[α/h I − J, −β/h I], [β/h I, α/h I − J]]
            let g = ra.tab.gamma_hat / h;
            for r in 0..d {
                for q in 0..d {
                    let diag = if r == q { g } else { 0.0 };
                    ra.lu_r[r * d + q] = diag - self.jx[r * d + q];
                }
            }
            // d = 3: explicit inverses of the 3 × 3 blocks (solves become nine multiply-adds),
            // unless one is nearly singular (γ̂/h or α + iβ over h close to an eigenvalue of J,
            // e.g. in a blow-up): then LU with pivoting, as for other dimensions
            ra.explicit =
                d == 3 && radau_inverses3(&self.jx, h, ra.tab, &mut ra.inv_r, &mut ra.inv_c);
            let mut ok = ra.explicit || factor_small(d, &mut ra.lu_r, &mut ra.piv_r);
            let (d2, m2) = (2 * d, 4 * d * d);
            for (p, &(al, be)) in ra.tab.pairs.iter().enumerate() {
                if ra.explicit {
                    break;
                }
                let m = &mut ra.lu_c[p * m2..(p + 1) * m2];
                let (al, be) = (al / h, be / h);
                for r in 0..d {
                    for q in 0..d {
                        let diag = if r == q { al } else { 0.0 };
                        let jrq = self.jx[r * d + q];
                        m[r * d2 + q] = diag - jrq;
                        m[(d + r) * d2 + d + q] = diag - jrq;
                        m[r * d2 + d + q] = if r == q { -be } else { 0.0 };
                        m[(d + r) * d2 + q] = if r == q { be } else { 0.0 };
                    }
                }
                ok &= factor_small(d2, m, &mut ra.piv_c[p * d2..(p + 1) * d2]);
            }
            self.stats.lu_decompositions += 1;
            if !ok {
                // a singular iteration matrix: a smaller step moves h/γ̂ off the eigenvalue
                self.h = 0.5 * h;
                self.last_rejected = true;
                return Trial::Rejected;
            }
        }
        // simplified Newton, block-diagonalised by T (Λ = T⁻¹ A⁻¹ T):
        // (Λ/h ⊗ I − I ⊗ J) ΔW = (T⁻¹ ⊗ I) (F(z) − (A⁻¹ ⊗ I) z / h), Δz = (T ⊗ I) ΔW.
        // Every buffer is re-sliced to its exact length so that, with `s` and `d` known at
        // compile time, the index arithmetic below needs no bounds checks and unrolls; the
        // three Kronecker products are [`kron_apply`] on arrays of `d` values (on the LuGre
        // benchmark runs about 22 % fewer instructions per job than loops over single entries,
        // with the same sums in the same order, so the same bits).
        let npairs = (s - 1) / 2;
        let t_mat = &ra.tab.t[..s * s];
        let tinv = &ra.tab.tinv[..s * s];
        let ainv = &ra.tab.ainv[..s * s];
        let c = &ra.tab.c[..s];
        let z = &mut ra.z[..n];
        let w = &mut ra.w[..n];
        let rp = &mut ra.rp[..n];
        let inv_sc = &mut ra.inv_sc[..d];
        for q in 0..d {
            inv_sc[q] = 1.0 / (self.opts.atol + self.opts.rtol * self.y[q].abs());
        }
        let hinv = 1.0 / h;
        let mut newton_rate = ra.newton_rate;
        let mut dynold = 0.0;
        let mut iterations = 0;
        loop {
            if iterations == RADAU_MAXIT {
                return self.radau_newton_failed(ra, h);
            }
            let xd_stages = &ra.xd_stages[..s * kd];
            for i in 0..s {
                for q in 0..d {
                    self.ytmp[q] = self.y[q] + z[i * d + q];
                }
                self.stats.rhs_evals += 1;
                self.sys.rhs(
                    t + c[i] * h,
                    &self.ytmp,
                    &xd_stages[i * kd..(i + 1) * kd],
                    &mut self.k[i * d..(i + 1) * d],
                );
            }
            // (a non-finite stage value makes the increment norm below non-finite)
            let f = &self.k[..n];
            // right-hand side G = T⁻¹ (F − (A⁻¹ ⊗ I) z / h) (the residual formed in z, where
            // its cancellation costs cond(A) ≈ 55 roundings, not cond(T) ≈ 180)
            kron_apply::<NS, D>(s, d, ainv, z, w);
            for m in 0..n {
                w[m] = f[m] - w[m] * hinv;
            }
            kron_apply::<NS, D>(s, d, tinv, w, rp);
            if ra.explicit {
                let m = &ra.inv_r;
                let b: [f64; 3] = [rp[0], rp[1], rp[2]];
                for r in 0..3 {
                    rp[r] = m[r * 3] * b[0] + m[r * 3 + 1] * b[1] + m[r * 3 + 2] * b[2];
                }
                for p in 0..npairs {
                    let (ir, ii) = &ra.inv_c[p];
                    let (a0, b0) = ((1 + 2 * p) * 3, (2 + 2 * p) * 3);
                    let ga: [f64; 3] = [rp[a0], rp[a0 + 1], rp[a0 + 2]];
                    let gb: [f64; 3] = [rp[b0], rp[b0 + 1], rp[b0 + 2]];
                    for r in 0..3 {
                        let (mut xr, mut xi) = (0.0, 0.0);
                        for q in 0..3 {
                            let (cr, ci) = (ir[r * 3 + q], ii[r * 3 + q]);
                            xr += cr * ga[q] - ci * gb[q];
                            xi += cr * gb[q] + ci * ga[q];
                        }
                        rp[a0 + r] = xr;
                        rp[b0 + r] = xi;
                    }
                }
            } else {
                solve_small(d, &ra.lu_r, &ra.piv_r, &mut rp[..d]);
                let d2 = 2 * d;
                for p in 0..npairs {
                    let m = &ra.lu_c[p * d2 * d2..(p + 1) * d2 * d2];
                    let piv = &ra.piv_c[p * d2..(p + 1) * d2];
                    solve_small(d2, m, piv, &mut rp[(1 + 2 * p) * d..(3 + 2 * p) * d]);
                }
            }
            // z += Δz = T ΔW, ‖Δz‖
            let mut sum = 0.0f64;
            kron_apply::<NS, D>(s, d, t_mat, rp, w);
            for i in 0..s {
                for q in 0..d {
                    let acc = w[i * d + q];
                    let r = acc * inv_sc[q];
                    sum += r * r;
                    z[i * d + q] += acc;
                }
            }
            let dyno = (sum / n as f64).sqrt();
            if !dyno.is_finite() {
                return Trial::NotFinite;
            }
            iterations += 1;
            if iterations > 1 {
                let theta = dyno / dynold;
                if theta >= 0.99 {
                    return self.radau_newton_failed(ra, h);
                }
                newton_rate = theta / (1.0 - theta);
            }
            dynold = dyno.max(f64::EPSILON);
            // (with stages past the delay, the first iteration ran on delayed values from the
            // starting guess: its rate is not the remembered one, so it is measured)
            if newton_rate * dyno <= ra.newton_tol && !(overlap && iterations < 2) {
                break;
            }
            // the next iteration's delayed values inside the step, from the new iterate
            if overlap {
                let w = self.dense.len();
                collocation_polynomial::<NS, D>(
                    s,
                    d,
                    &ra.tab.dense,
                    z,
                    &self.y,
                    &mut ra.dense[..w],
                );
                overlap_delayed(
                    c,
                    h,
                    &self.delays,
                    &self.delayed_idx,
                    d,
                    &ra.dense[..w],
                    &mut ra.xd_stages,
                );
            }
        }
        // Hairer damps the rate memory as `FACCON^0.8`; ^0.75 = √x ∜x costs two square roots
        let fc = newton_rate.max(f64::EPSILON).sqrt();
        ra.newton_rate = fc * fc.sqrt();
        // the trial's collocation polynomial in the nested basis (the history if accepted)
        let w = self.dense.len();
        collocation_polynomial::<NS, D>(s, d, &ra.tab.dense, &ra.z, &self.y, &mut ra.dense[..w]);
        // a kink of f inside the step (sign change of the switching function at the nodes):
        // retry with the step ending just past it
        if let Some(theta) = self.radau_kink(ra, h, false) {
            ra.h_unshortened = ra.h_unshortened.max(h);
            self.stats.kinks += 1;
            self.h = theta * h;
            self.h_exact = true;
            return Trial::Rejected;
        }
        // solution (stiffly accurate) and the filtered error estimate
        for q in 0..d {
            self.y1[q] = self.y[q] + ra.z[(s - 1) * d + q];
        }
        // (I − h γ0 J)⁻¹ v = (γ̂/h I − J)⁻¹ v γ̂/h
        let hg = h * ra.tab.gamma0;
        let ghh = ra.tab.gamma_hat / h;
        let estimate = |ra: &mut RadauState, f0: &[f64]| {
            for q in 0..d {
                let mut acc = hg * f0[q];
                for j in 0..s {
                    acc += ra.tab.e[j] * ra.z[j * d + q];
                }
                ra.err[q] = acc * ghh;
            }
            if ra.explicit {
                let b: [f64; 3] = [ra.err[0], ra.err[1], ra.err[2]];
                for r in 0..3 {
                    let m = &ra.inv_r[r * 3..r * 3 + 3];
                    ra.err[r] = m[0] * b[0] + m[1] * b[1] + m[2] * b[2];
                }
            } else {
                solve_small(d, &ra.lu_r, &ra.piv_r, &mut ra.err);
            }
        };
        estimate(ra, &self.f);
        let mut err = self.weighted_norm(&ra.err);
        if err >= 1.0 && (ra.first_step || self.last_rejected) {
            // Hairer's second filtering: f at y + err instead of f0
            for q in 0..d {
                self.ytmp[q] = self.y[q] + ra.err[q];
            }
            self.eval_rhs(t, Vec2::TmpToK(s));
            let f1 = self.k[s * d..(s + 1) * d].to_vec();
            estimate(ra, &f1);
            err = self.weighted_norm(&ra.err);
        }
        if !err.is_finite() || !self.y1.iter().all(|v| v.is_finite()) {
            return Trial::NotFinite;
        }
        // safety factor 0.7 (Hairer: 0.9): measured on the LuGre runs, fewer rejected trials
        // (0–333 instead of 339–775 on the pure-slip run) outweigh the smaller steps
        const SAFE: f64 = 0.7;
        // x^(1/(s + 1)) as exp(ln x/(s + 1)), one logarithm for both controllers (cheaper
        // than `powf` and the soft `cbrt`)
        let expo = 1.0 / (s as f64 + 1.0);
        let lerr = err.max(1e-10).ln();
        // Hairer's safety factor falls with the Newton iterations used (his NIT = 7 here:
        // with 10 the controller was measurably too bold on the LuGre runs)
        const NIT: usize = 7;
        let fac = SAFE.min(SAFE * (1 + 2 * NIT) as f64 / (iterations + 2 * NIT) as f64);
        let mut quot = ((expo * lerr).exp() / fac).clamp(0.125, 5.0);
        if err < 1.0 {
            if !ra.first_step {
                // (err² / err_prev)^expo from the logarithms
                let facgus = (ra.h_prev / h * (expo * (2.0 * lerr - ra.ln_err_prev)).exp() / SAFE)
                    .clamp(0.125, 5.0);
                quot = quot.max(facgus);
            }
            ra.first_step = false;
            ra.ln_err_prev = lerr.max(LN_1E_2);
            let mut hnew = h / quot;
            if self.last_rejected {
                hnew = hnew.min(h);
            }
            // where Newton failed, approach that step size again only slowly (10 % per step
            // that converged in ≤ 3 iterations, 2 % per slower one, so the cap cannot ratchet
            // down for good where Newton is always slow): fewer failed trials at large steps
            hnew = hnew.min(ra.h_newton);
            ra.h_newton *= if iterations <= 3 { 1.1 } else { 1.02 };
            self.last_rejected = false;
            // a step shortened to land on a kink says nothing about the step size after it:
            // continue with the size proposed before the shortening (if not larger)
            if ra.h_unshortened > h {
                hnew = hnew.max(ra.h_unshortened.min(hnew * 8.0)).min(ra.h_newton);
            }
            ra.h_unshortened = 0.0;
            ra.shortened = false;
            // dense output: the collocation polynomial
            let w = self.dense.len();
            self.dense.copy_from_slice(&ra.dense[..w]);
            ra.h_prev = h;
            self.h = hnew;
            Trial::Accepted
        } else {
            self.h = if ra.first_step { 0.1 * h } else { h / quot };
            self.last_rejected = true;
            Trial::Rejected
        }
    }

    /// Where the switching function `σ` of the system changes sign inside the trial step
    /// (checked at `t` and the stage nodes `y + z_i`, bracketed to 1e-14 by
    /// [`crate::root::itp`] on the trial polynomial `ra.dense`, or with `predicted` on the
    /// previous step's polynomial extrapolated, which gave the starting values `z_i`): the
    /// fraction `θ ∈ (0, 1)` of the step just past the first zero, or `None` if there is none
    /// or it lies within `1e-4 h` of either end (the previous step landed on it, or the kink
    /// is too close to the end to matter).
    fn radau_kink(&mut self, ra: &RadauState, h: f64, predicted: bool) -> Option<f64> {
        let (d, t, s) = (self.d, self.t, ra.tab.s);
        let sig0 = self.sys.switching(t, &self.y)?;
        if predicted {
            // the prediction only needs to catch the common case, a sign change between the
            // ends (the check after Newton looks at every node)
            for q in 0..d {
                self.ytmp[q] = self.y[q] + ra.z[(s - 1) * d + q];
            }
            if sig0 * self.sys.switching(t + h, &self.ytmp)? >= 0.0 {
                return None;
            }
        }
        let mut lo = (0.0, sig0);
        let mut bracket = None;
        for i in 0..s {
            for q in 0..d {
                self.ytmp[q] = self.y[q] + ra.z[i * d + q];
            }
            let c = ra.tab.c[i];
            let si = self.sys.switching(t + c * h, &self.ytmp)?;
            if lo.1 * si < 0.0 {
                bracket = Some((lo, (c, si)));
                break;
            }
            lo = (c, si);
        }
        let (lo, hi) = bracket?;
        // the state at the fraction m of the step: on the trial's polynomial, or (predicted)
        // on the previous step's, extrapolated
        let (dense, off, scale) = if predicted {
            (&self.dense[..], 1.0, h / ra.h_prev)
        } else {
            (&ra.dense[..self.dense.len()], 0.0, 1.0)
        };
        super::kink_fraction(&self.sys, dense, (off, scale), t, h, lo, hi, &mut self.ytmp)
    }

    /// Newton did not converge (or would not in time): halve the step and remember where
    /// it failed.
    fn radau_newton_failed(&mut self, ra: &mut RadauState, h: f64) -> Trial {
        self.h = 0.5 * h;
        self.last_rejected = true;
        ra.newton_rate = 1.0;
        ra.h_newton = 0.9 * h;
        Trial::Rejected
    }
}

impl RadauState {
    /// Forget the controller and Newton memory and the previous polynomial (a new system
    /// from a parameter switch: its derivative jumps, the old polynomial predicts nothing).
    pub(super) fn restart(&mut self) {
        self.first_step = true;
        self.newton_rate = 1.0;
        self.h_prev = 0.0;
        self.h_newton = f64::INFINITY;
        self.shortened = false;
        self.h_unshortened = 0.0;
    }

    pub(super) fn new(d: usize, opts: &Options) -> Self {
        let tab = RadauTableau::cached(RADAU_STAGES);
        let n = tab.s * d;
        let pairs = tab.pairs.len();
        // Newton stops when its predicted remaining error is below 0.005 of the tolerance
        // (tighter than `radau5`'s 0.03: the order-9 solution is far more accurate than the
        // order-5 estimate says; on the LuGre benchmark runs 0.01–0.04 let the Newton error
        // dominate and made the error erratic in the tolerance), and not below rounding
        let newton_tol = (10.0 * f64::EPSILON / opts.rtol.max(1e-300)).max(0.005);
        Self {
            z: vec![0.0; n],
            dense: vec![0.0; 8 * d],
            xd_stages: Vec::new(),
            rp: vec![0.0; n],
            w: vec![0.0; n],
            inv_sc: vec![0.0; d],
            lu_r: vec![0.0; d * d],
            piv_r: vec![0; d],
            explicit: false,
            inv_r: [0.0; 9],
            inv_c: vec![([0.0; 9], [0.0; 9]); pairs],
            lu_c: vec![0.0; pairs * 4 * d * d],
            piv_c: vec![0; pairs * 2 * d],
            err: vec![0.0; d],
            newton_rate: 1.0,
            newton_tol,
            h_prev: 0.0,
            h_newton: f64::INFINITY,
            shortened: false,
            h_unshortened: 0.0,
            first_step: true,
            ln_err_prev: 0.0,
            tab,
        }
    }
}

/// `out = (m ⊗ I_d) x` for the row-major `s × s` matrix `m` and `s` blocks of `d` values
/// (`out_i = Σ_j m_ij x_j`, summed in the order of `j`). With `NS`, `D` known at compile time
/// the blocks are arrays and every `m_ij` is loaded once for its `d` products.
#[inline(always)]
fn kron_apply<const NS: usize, const D: usize>(
    s: usize,
    d: usize,
    m: &[f64],
    x: &[f64],
    out: &mut [f64],
) {
    if NS != 0 && D != 0 {
        let (x, _) = x.as_chunks::<D>();
        let (out, _) = out.as_chunks_mut::<D>();
        let (x, out, m) = (&x[..NS], &mut out[..NS], &m[..NS * NS]);
        for i in 0..NS {
            let mut acc = [0.0; D];
            for j in 0..NS {
                let c = m[i * NS + j];
                for q in 0..D {
                    acc[q] += c * x[j][q];
                }
            }
            out[i] = acc;
        }
    } else {
        for i in 0..s {
            for q in 0..d {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += m[i * s + j] * x[j * d + q];
                }
                out[i * d + q] = acc;
            }
        }
    }
}

/// The trial's collocation polynomial in the nested basis of [`crate::history`] (the history
/// if the step is accepted): `r_0 = y`, `r_k = Σ_j dense_kj z_j` (k = 1..s), the rest of the
/// `dense.len() / d` slots zero.
#[inline(always)]
fn collocation_polynomial<const NS: usize, const D: usize>(
    s: usize,
    d: usize,
    tdense: &[f64],
    z: &[f64],
    y: &[f64],
    dense: &mut [f64],
) {
    dense[..d].copy_from_slice(&y[..d]);
    kron_apply::<NS, D>(
        s,
        d,
        &tdense[..s * s],
        &z[..s * d],
        &mut dense[d..(s + 1) * d],
    );
    dense[(s + 1) * d..].fill(0.0);
}

/// The delayed states of the stages whose delayed arguments lie inside the step
/// (`c_i h > τ_k`): `x_j(t + (c_i − τ_k/h) h)` on the trial polynomial `dense`, for the
/// components `idx` that enter delayed, into the stage blocks of `xd_stages` (`K d` values
/// per stage, as [`Integrator::delayed_at`] writes them).
fn overlap_delayed(
    c: &[f64],
    h: f64,
    delays: &[f64],
    idx: &[usize],
    d: usize,
    dense: &[f64],
    xd_stages: &mut [f64],
) {
    let kd = delays.len() * d;
    for (i, &ci) in c.iter().enumerate() {
        for (k, &tau) in delays.iter().enumerate() {
            let back = ci * h - tau;
            if back > 0.0 {
                for &j in idx {
                    xd_stages[i * kd + k * d + j] = dense_value(dense, d, j, back / h);
                }
            }
        }
    }
}

/// For d = 3: the inverses of `γ̂/h I − J` and of `(α + iβ)/h I − J` per complex pair of the
/// Radau tableau; `false` if one is singular.
fn radau_inverses3(
    jx: &[f64],
    h: f64,
    tab: &RadauTableau,
    inv_r: &mut [f64; 9],
    inv_c: &mut [([f64; 9], [f64; 9])],
) -> bool {
    let g = tab.gamma_hat / h;
    let m: [f64; 9] = std::array::from_fn(|k| (if k % 4 == 0 { g } else { 0.0 }) - jx[k]);
    let mut ok = inverse3(&m).map(|inv| *inv_r = inv).is_some();
    for (p, &(al, be)) in tab.pairs.iter().enumerate() {
        let re: [f64; 9] = std::array::from_fn(|k| (if k % 4 == 0 { al / h } else { 0.0 }) - jx[k]);
        let im: [f64; 9] = std::array::from_fn(|k| if k % 4 == 0 { be / h } else { 0.0 });
        ok &= inverse3_complex(&re, &im)
            .map(|inv| inv_c[p] = inv)
            .is_some();
    }
    ok
}

/// LU of a small matrix, unrolled for the LuGre sizes (3, and 6 for the complex blocks).
#[inline]
fn factor_small(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    match n {
        3 => lu_factor::<3>(n, a, piv),
        6 => lu_factor::<6>(n, a, piv),
        _ => lu_factor::<0>(n, a, piv),
    }
}

/// Solve with the factors of [`factor_small`].
#[inline]
fn solve_small(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64]) {
    match n {
        3 => lu_solve::<3>(n, lu, piv, b),
        6 => lu_solve::<6>(n, lu, piv, b),
        _ => lu_solve::<0>(n, lu, piv, b),
    }
}
