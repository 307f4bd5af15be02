//! Criticality of the Hopf points of the sliding equilibrium: the first Lyapunov coefficient
//! `l1` of eq. (7) at the Hopf points in the belt velocity vb.
//!
//! The generic reduction is [`normal_form::first_lyapunov`] (characteristic-matrix normal form,
//! Janssens 2010 / DDE-BIFTOOL `nmfm_hopf`); the LuGre derivatives up to third order are exact,
//! by forward-mode AD of [`crate::lugre_ad::LuGreAd`]. Convention (`docs/perf/l1-normalisation.md`):
//! `|q|₂ = 1` for the right null vector of `Δ(iω)` in the state `(x, u, z)`, `p Δ'(iω) q = 1`,
//! `l1 = Re(c1)/ω`. `l1 > 0`: subcritical (unstable cycles around the stable side, hysteresis),
//! `l1 < 0`: supercritical (small stable cycles).
//!
//! The seed paper infers criticality from bifurcation diagrams: the uncontrolled system and
//! `kc1 = 1` subcritical, supercritical "from kc1 ≈ 8" at `t1 = 0.75`. [`supercritical_gain`]
//! finds that gain by root-finding on `l1` along the upper Hopf point: `kc1* = 7.4029` at
//! `t1 = 0.75` (between the paper's sampled gains 7 and 8), `6.7202` at `t1 = 1`
//! (`docs/perf/criticality.md`).
//!
//! ```
//! use model::Params;
//! use model::criticality::{upper_hopf_criticality, CriticalityOptions, UpperHopfOptions};
//! let p = Params { kc1: 9.0, t1: 0.75, ..Params::paper() };
//! let h = upper_hopf_criticality(&p, &UpperHopfOptions::default(), &CriticalityOptions::default())
//!     .unwrap();
//! assert_eq!(h.criticality.as_str(), "supercritical");
//! assert_eq!(h.branch.as_str(), "upper");
//! ```

use crate::charts::{ChartError, CriticalVelocityOptions, Crossing, critical_velocities};
use crate::linearization::Linearization;
use crate::lugre_ad::lugre_derivatives;
use crate::{ParamError, Params};
use normal_form::{HopfNormalForm, NormalFormError};
use num_complex::Complex64;

/// Why a criticality computation failed (a row status + message in a sweep).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CriticalityError {
    /// A parameter was out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// Locating the Hopf points failed.
    #[error(transparent)]
    Chart(#[from] ChartError),
    /// The normal-form reduction failed (not a root, not simple, resonance, zero-Hopf).
    #[error(transparent)]
    NormalForm(#[from] NormalFormError),
    /// An option was out of range.
    #[error("option `{name}` = {value} is out of range: must be {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range in words.
        allowed: &'static str,
    },
    /// No Hopf point where one was looked for.
    #[error("no Hopf point: {0}")]
    NoHopfPoint(String),
    /// A Newton iteration or continuation step did not converge.
    #[error("no convergence: {0}")]
    NoConvergence(String),
}

impl CriticalityError {
    /// The failure class, as a sweep's `status` column spells it (a chart error keeps its
    /// own class).
    pub fn class(&self) -> &'static str {
        match self {
            CriticalityError::Param(_) => "invalid_param",
            CriticalityError::Chart(c) => c.class(),
            CriticalityError::NormalForm(_) => "normal_form",
            CriticalityError::InvalidOption { .. } => "invalid_option",
            CriticalityError::NoHopfPoint(_) => "no_hopf_point",
            CriticalityError::NoConvergence(_) => "no_convergence",
        }
    }
}

/// The `criticality` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criticality {
    /// `l1 > tol`: unstable cycles bifurcate on the stable side (hard loss of stability).
    Subcritical,
    /// `l1 < −tol`: stable cycles bifurcate on the unstable side (soft loss of stability).
    Supercritical,
    /// `|l1| ≤ tol`: a Bautin (generalised Hopf) point within rounding; `l2` decides.
    Degenerate,
}

impl Criticality {
    /// `"subcritical"`, `"supercritical"` or `"degenerate"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Criticality::Subcritical => "subcritical",
            Criticality::Supercritical => "supercritical",
            Criticality::Degenerate => "degenerate",
        }
    }

    /// Classify `l1` against the scale-aware tolerance `rel_tol · l1_scale`, where `l1_scale`
    /// is the size of the terms whose sum is `l1` ([`HopfNormalForm::l1_scale`]).
    pub fn classify(l1: f64, l1_scale: f64, rel_tol: f64) -> Self {
        if l1.abs() <= rel_tol * l1_scale {
            Criticality::Degenerate
        } else if l1 > 0.0 {
            Criticality::Subcritical
        } else {
            Criticality::Supercritical
        }
    }
}

/// Which Hopf point in vb (a sweep's `hopf` column): the paper's `(v_bo)_h` or `(v_bo)_l`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Branch {
    /// The paper's `(v_bo)_h`: the equilibrium becomes stable as vb increases through it (the
    /// stability limit at high belt speed; [`Crossing::Stabilising`]).
    Upper,
    /// The paper's `(v_bo)_l`: the equilibrium becomes unstable as vb increases through it
    /// ([`Crossing::Destabilising`]).
    Lower,
}

impl Branch {
    /// `"upper"` or `"lower"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Branch::Upper => "upper",
            Branch::Lower => "lower",
        }
    }

    /// The branch of a crossing found by [`critical_velocities`].
    pub fn from_crossing(c: Crossing) -> Self {
        match c {
            Crossing::Stabilising => Branch::Upper,
            Crossing::Destabilising => Branch::Lower,
        }
    }
}

/// Options of the criticality computations.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalityOptions {
    /// `|l1| ≤ degenerate_rel_tol · l1_scale` counts as degenerate. Default `1e-6`: rounding
    /// alone gives ~1e-13 of the scale; the rest is the margin for a Hopf point located to
    /// ~1e-10 relative.
    pub degenerate_rel_tol: f64,
    /// Options of the normal-form reduction.
    pub normal_form: normal_form::Options,
}

impl Default for CriticalityOptions {
    fn default() -> Self {
        Self {
            degenerate_rel_tol: 1e-6,
            normal_form: normal_form::Options::default(),
        }
    }
}

/// One row of the criticality job: a Hopf point in vb and its first Lyapunov coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfCriticality {
    /// The critical belt velocity.
    pub vb_crit: f64,
    /// The Hopf frequency ω.
    pub omega: f64,
    /// The first Lyapunov coefficient `Re(c1)/ω` (normalisation `|q|₂ = 1`, `pΔ'q = 1`).
    pub l1: f64,
    /// The normal-form coefficient `c1`.
    pub c1: Complex64,
    /// The size of the terms of `l1` (for the degenerate test).
    pub l1_scale: f64,
    /// Sub-, supercritical or degenerate.
    pub criticality: Criticality,
    /// Upper or lower Hopf point.
    pub branch: Branch,
    /// `dλ/dvb` of the critical root at the Hopf point (its real part is the crossing speed).
    pub root_speed: Complex64,
    /// `|q_x|`, the position component of the normalised null vector (for amplitudes).
    pub q_position: f64,
}

impl HopfCriticality {
    /// Predicted position amplitude (half peak-to-peak, first order) of the bifurcating cycle
    /// at belt velocity `vb`: `A = 2 |q_x| sqrt(−Re λ'(vb_c) (vb − vb_c) / Re c1)`, `None` on the
    /// side without a cycle.
    pub fn predicted_amplitude(&self, vb: f64) -> Option<f64> {
        let r2 = -self.root_speed.re * (vb - self.vb_crit) / self.c1.re;
        (r2 > 0.0 && r2.is_finite()).then(|| 2.0 * self.q_position * r2.sqrt())
    }

    /// The first-order amplitude coefficient `A_x / sqrt(|vb − vb_c|) =
    /// 2 |q_x| sqrt(|Re λ'(vb_c) / Re c1|)` (the `amplitude_coeff` column): independent of the
    /// normalisation of the null vector `q` (`q → s q` scales `Re c1` by `|s|²`), so comparable
    /// across tools. The cycle exists on the side where `vb − vb_c` has the sign of
    /// `−Re λ'(vb_c)/Re c1` ([`Self::predicted_amplitude`]).
    pub fn amplitude_coeff(&self) -> f64 {
        2.0 * self.q_position * (self.root_speed.re / self.c1.re).abs().sqrt()
    }
}

/// The normal form of eq. (7) at the Hopf point `iω` of its sliding equilibrium at `p`
/// (`iω` must be a root of [`Linearization::characteristic`]; [`crate::hopf::hopf_point`]
/// gives `(kc1, t1)` for a given ω).
pub fn first_lyapunov(p: &Params, omega: f64) -> Result<HopfNormalForm, CriticalityError> {
    first_lyapunov_with(p, omega, &normal_form::Options::default())
}

/// [`first_lyapunov`] with explicit options.
pub fn first_lyapunov_with(
    p: &Params,
    omega: f64,
    opts: &normal_form::Options,
) -> Result<HopfNormalForm, CriticalityError> {
    let lin = Linearization::new(p)?;
    let sys = lugre_derivatives(*p)?;
    Ok(normal_form::first_lyapunov(
        &sys,
        &lin.equilibrium().state(),
        omega,
        opts,
    )?)
}

/// `∂Δ/∂vb` of the closed-form characteristic function at `s` (five-point difference of the
/// smooth closed form, step `10⁻³ vb`; truncation ~`h⁴`).
fn dchar_dvb(p: &Params, s: Complex64) -> Result<Complex64, CriticalityError> {
    let h = 1e-3 * p.vb;
    let f = |dv: f64| -> Result<Complex64, CriticalityError> {
        Ok(Linearization::new(&Params {
            vb: p.vb + dv,
            ..*p
        })?
        .characteristic(s))
    };
    Ok((f(-2.0 * h)? - 8.0 * f(-h)? + 8.0 * f(h)? - f(2.0 * h)?) / (12.0 * h))
}

/// `dλ/dvb = −(∂Δ/∂vb)/(∂Δ/∂λ)` of the root `λ = iω` at `p`.
pub fn root_speed(p: &Params, omega: f64) -> Result<Complex64, CriticalityError> {
    let lin = Linearization::new(p)?;
    let s = Complex64::new(0.0, omega);
    Ok(-dchar_dvb(p, s)? / lin.characteristic_derivative(s))
}

/// Classify the Hopf point `(p.vb, ω)` (`p.vb` is the critical belt velocity).
pub fn classify_hopf_point(
    p: &Params,
    omega: f64,
    branch: Branch,
    opts: &CriticalityOptions,
) -> Result<HopfCriticality, CriticalityError> {
    let nf = first_lyapunov_with(p, omega, &opts.normal_form)?;
    let scale = nf.l1_scale();
    Ok(HopfCriticality {
        vb_crit: p.vb,
        omega,
        l1: nf.l1,
        c1: nf.c1,
        l1_scale: scale,
        criticality: Criticality::classify(nf.l1, scale, opts.degenerate_rel_tol),
        branch,
        root_speed: root_speed(p, omega)?,
        q_position: nf.q[0].norm(),
    })
}

/// The Hopf points in `[cv.vb_min, cv.vb_max]` that [`critical_velocities`] finds (the changes
/// of stability its grid resolves) with their `l1`,
/// for the other parameters of `p` (its vb is ignored), sorted by vb.
pub fn criticality_along_vb(
    p: &Params,
    cv: &CriticalVelocityOptions,
    opts: &CriticalityOptions,
) -> Result<Vec<HopfCriticality>, CriticalityError> {
    critical_velocities(p, cv)?
        .into_iter()
        .map(|c| {
            classify_hopf_point(
                &Params {
                    vb: c.vb_crit,
                    ..*p
                },
                c.omega,
                Branch::from_crossing(c.crossing),
                opts,
            )
        })
        .collect()
}

/// A Hopf point in vb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfLocation {
    /// The critical belt velocity.
    pub vb: f64,
    /// The frequency of the imaginary root pair.
    pub omega: f64,
}

/// Options of the self-contained upper-Hopf-point search ([`upper_hopf_point`]), which does not
/// need the spectral method.
#[derive(Clone, Debug, PartialEq)]
pub struct UpperHopfOptions {
    /// Lower end of the vb scan for the uncontrolled Hopf point (> 0). Default `1e-3`.
    pub vb_min: f64,
    /// Upper end of the scan. Default `2.0`.
    pub vb_max: f64,
    /// Scan points. Default `400`.
    pub points: usize,
    /// Largest continuation step in kc1. Default `0.25`.
    pub kc1_step: f64,
    /// Relative tolerance of the Newton corrections in (vb, ω). Default `1e-12`.
    pub tol: f64,
}

impl Default for UpperHopfOptions {
    fn default() -> Self {
        Self {
            vb_min: 1e-3,
            vb_max: 2.0,
            points: 400,
            kc1_step: 0.25,
            tol: 1e-12,
        }
    }
}

/// The upper Hopf point of the uncontrolled system (`kc1 = 0`, where the delay drops out):
/// the largest vb in the scan range at which the Routh–Hurwitz quantity `α1 α2 − a0` of
/// `s³ + α2 s² + α1 s + a0` changes sign from negative (unstable) to positive (stable);
/// there `ω² = α1`.
pub fn uncontrolled_upper_hopf(
    p: &Params,
    opts: &UpperHopfOptions,
) -> Result<HopfLocation, CriticalityError> {
    if !(opts.vb_min > 0.0 && opts.vb_max > opts.vb_min && opts.points >= 2) {
        return Err(CriticalityError::InvalidOption {
            name: "vb_min, vb_max, points",
            value: opts.vb_min,
            allowed: "0 < vb_min < vb_max and points >= 2",
        });
    }
    let h = |vb: f64| -> Result<(f64, f64), CriticalityError> {
        let c = Linearization::new(&Params { vb, kc1: 0.0, ..*p })?.coefficients();
        Ok((c.alpha1 * c.alpha2 - c.a0, c.alpha1))
    };
    let n = opts.points;
    let vbs: Vec<f64> = (0..n)
        .map(|i| opts.vb_min + (opts.vb_max - opts.vb_min) * i as f64 / (n - 1) as f64)
        .collect();
    let mut bracket = None;
    let mut prev = h(vbs[0])?.0;
    for w in vbs.windows(2) {
        let cur = h(w[1])?.0;
        if prev < 0.0 && cur >= 0.0 {
            bracket = Some((w[0], w[1]));
        }
        prev = cur;
    }
    let Some((mut lo, mut hi)) = bracket else {
        return Err(CriticalityError::NoHopfPoint(format!(
            "alpha1 alpha2 - a0 has no - to + sign change for vb in [{}, {}]",
            opts.vb_min, opts.vb_max
        )));
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if h(mid)?.0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    let vb = 0.5 * (lo + hi);
    let a1 = h(vb)?.1;
    if a1 <= 0.0 {
        return Err(CriticalityError::NoHopfPoint(format!(
            "alpha1 = {a1} <= 0 at vb = {vb}"
        )));
    }
    Ok(HopfLocation {
        vb,
        omega: a1.sqrt(),
    })
}

/// Newton's method on `Δ(iω; vb) = 0` (two real equations) from `guess`, at the other
/// parameters of `p`.
pub fn refine_hopf(
    p: &Params,
    guess: HopfLocation,
    tol: f64,
) -> Result<HopfLocation, CriticalityError> {
    let (mut vb, mut w) = (guess.vb, guess.omega);
    for _ in 0..60 {
        if !(vb > 0.0 && w > 0.0 && vb.is_finite() && w.is_finite()) {
            break;
        }
        let q = Params { vb, ..*p };
        let lin = Linearization::new(&q)?;
        let s = Complex64::new(0.0, w);
        let g = lin.characteristic(s);
        let gw = Complex64::i() * lin.characteristic_derivative(s);
        let gv = dchar_dvb(&q, s)?;
        let det = gw.re * gv.im - gv.re * gw.im;
        if det == 0.0 || !det.is_finite() {
            break;
        }
        let dw = -(g.re * gv.im - gv.re * g.im) / det;
        let dv = -(gw.re * g.im - g.re * gw.im) / det;
        // damp steps that would leave vb > 0
        let t = if vb + dv <= 0.0 {
            0.5 * vb / dv.abs()
        } else {
            1.0
        };
        vb += t * dv;
        w += t * dw;
        if dv.abs() <= tol * vb && dw.abs() <= tol * w {
            let lin = Linearization::new(&Params { vb, ..*p })?;
            let s = Complex64::new(0.0, w);
            let r = lin.characteristic(s).norm() / lin.characteristic_scale(s);
            if r <= 1e-10 {
                return Ok(HopfLocation { vb, omega: w });
            }
        }
    }
    Err(CriticalityError::NoConvergence(format!(
        "Newton on Δ(iω; vb) = 0 from vb = {}, ω = {} (kc1 = {}, t1 = {})",
        guess.vb, guess.omega, p.kc1, p.t1
    )))
}

/// Continue a Hopf point from gain `from.0` to `p.kc1` (at the other parameters of `p`), in
/// steps of at most `opts.kc1_step`, halved on failure.
fn continue_in_gain(
    p: &Params,
    from: (f64, HopfLocation),
    opts: &UpperHopfOptions,
) -> Result<HopfLocation, CriticalityError> {
    let (mut k, mut loc) = from;
    let target = p.kc1;
    let mut step = opts.kc1_step;
    while k != target {
        let next = if (target - k).abs() <= step {
            target
        } else {
            k + step * (target - k).signum()
        };
        match refine_hopf(&Params { kc1: next, ..*p }, loc, opts.tol) {
            Ok(l) => {
                (k, loc) = (next, l);
                step = (2.0 * step).min(opts.kc1_step);
            }
            Err(e) => {
                step *= 0.5;
                if step < 1e-6 * opts.kc1_step {
                    return Err(e);
                }
            }
        }
    }
    Ok(loc)
}

/// The upper Hopf point at `p.kc1`, `p.t1` (vb of `p` ignored): from the uncontrolled one
/// ([`uncontrolled_upper_hopf`]) by continuation in kc1 with Newton on `Δ(iω; vb) = 0`.
///
/// This follows one root pair; it does not check that no other root is unstable there (the
/// spectral method of `charts::critical_velocities` does).
pub fn upper_hopf_point(
    p: &Params,
    opts: &UpperHopfOptions,
) -> Result<HopfLocation, CriticalityError> {
    if !(opts.kc1_step > 0.0 && opts.tol > 0.0) {
        return Err(CriticalityError::InvalidOption {
            name: "kc1_step, tol",
            value: opts.kc1_step,
            allowed: "> 0",
        });
    }
    let start = uncontrolled_upper_hopf(p, opts)?;
    continue_in_gain(p, (0.0, start), opts)
}

/// The criticality of the upper Hopf point at `p.kc1`, `p.t1` ([`upper_hopf_point`]).
pub fn upper_hopf_criticality(
    p: &Params,
    opts: &UpperHopfOptions,
    copts: &CriticalityOptions,
) -> Result<HopfCriticality, CriticalityError> {
    let loc = upper_hopf_point(p, opts)?;
    classify_hopf_point(
        &Params { vb: loc.vb, ..*p },
        loc.omega,
        Branch::Upper,
        copts,
    )
}

/// The gain at which the upper Hopf point turns from sub- to supercritical.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRoot {
    /// `kc1*` with `l1 = 0`.
    pub kc1: f64,
    /// The upper Hopf point there.
    pub location: HopfLocation,
    /// `l1` at the last scan point below `kc1*` (> 0) and the first above (< 0).
    pub l1_bracket: (f64, f64),
}

/// The smallest gain `kc1* ∈ (0, kc1_max]` (scanning in steps of `opts.kc1_step` at `p.t1`)
/// at which `l1` of the upper Hopf point changes sign from `+` to `−`, refined by bisection to
/// `1e-10 (1 + kc1*)`.
pub fn supercritical_gain(
    p: &Params,
    kc1_max: f64,
    opts: &UpperHopfOptions,
) -> Result<GainRoot, CriticalityError> {
    if !(kc1_max > 0.0 && kc1_max.is_finite()) {
        return Err(CriticalityError::InvalidOption {
            name: "kc1_max",
            value: kc1_max,
            allowed: "finite and > 0",
        });
    }
    let copts = CriticalityOptions::default();
    let l1_at = |k: f64, loc: HopfLocation| -> Result<f64, CriticalityError> {
        Ok(first_lyapunov_with(
            &Params {
                kc1: k,
                vb: loc.vb,
                ..*p
            },
            loc.omega,
            &copts.normal_form,
        )?
        .l1)
    };
    let base = Params { kc1: 0.0, ..*p };
    let mut loc = uncontrolled_upper_hopf(&base, opts)?;
    let mut k = 0.0;
    let mut l = l1_at(k, loc)?;
    while k < kc1_max {
        let kn = (k + opts.kc1_step).min(kc1_max);
        let locn = continue_in_gain(&Params { kc1: kn, ..*p }, (k, loc), opts)?;
        let ln = l1_at(kn, locn)?;
        if l > 0.0 && ln <= 0.0 {
            let bracket = (l, ln);
            let (mut a, mut b) = (k, kn);
            let (mut la, mut loc_a) = (l, loc);
            while b - a > 1e-10 * (1.0 + b) {
                let m = 0.5 * (a + b);
                let locm = refine_hopf(&Params { kc1: m, ..*p }, loc_a, opts.tol)?;
                let lm = l1_at(m, locm)?;
                if lm > 0.0 {
                    (a, la, loc_a) = (m, lm, locm);
                } else {
                    b = m;
                }
            }
            let _ = la;
            let kstar = 0.5 * (a + b);
            let location = refine_hopf(&Params { kc1: kstar, ..*p }, loc_a, opts.tol)?;
            return Ok(GainRoot {
                kc1: kstar,
                location,
                l1_bracket: bracket,
            });
        }
        (k, loc, l) = (kn, locn, ln);
    }
    Err(CriticalityError::NoHopfPoint(format!(
        "l1 of the upper Hopf point has no + to - sign change for kc1 in [0, {kc1_max}] at t1 = {}",
        p.t1
    )))
}
