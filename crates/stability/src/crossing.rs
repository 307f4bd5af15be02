//! Chart helpers for one-parameter families `p ↦ x' = A_0(p) x + Σ A_k(p) x(t − τ_k(p))`:
//! the parameter values where the rightmost real part crosses zero, and checks of candidate
//! Hopf points. Nothing here knows what the parameter means.
//!
//! **Crossings.** The spectral abscissa `r(p)` (real part of the rightmost root) is evaluated
//! on a user grid; every sign change between neighbours brackets a crossing. The crossing is
//! refined by Newton on `F(ω, p) = det Δ(iω; p) = 0` (one complex = two real equations in the
//! two unknowns), with `∂F/∂ω = i (d/ds) det Δ` exact (Jacobi's formula) and `∂F/∂p` by a
//! central difference (the family is a black box). Iterations stop when the steps fall below
//! `tol`; a Newton iterate leaving the bracket falls back to bisection of `r(p)` (spectral)
//! and a restart. A real root crossing (`ω = 0`, both ends' rightmost roots real) is refined in
//! `p` alone on the real function `det Δ(0; p)`. The direction follows from the implicit
//! function theorem, `ds/dp = −(∂F/∂p)/(∂F/∂s)`: `Re ds/dp > 0` is destabilising.
//! Finally the refined point is checked to be the rightmost crossing: the spectrum at `p*`
//! has its rightmost root at `iω*` ([`check_hopf`]).

use crate::StabilityError;
use crate::spectrum::{Options, Spectrum, Workspace, rightmost_roots_with};
use dde::{Complex64, LinearDde};

/// Options of [`rightmost_crossings`].
#[derive(Clone, Debug, PartialEq)]
pub struct CrossingOptions {
    /// Absolute accuracy of the crossing parameter `p` and of `ω` (relative above 1) [1e-10].
    pub tol: f64,
    /// Newton iterations [50].
    pub max_newton: usize,
    /// Bisection steps of the spectral abscissa before a Newton restart [40].
    pub bisections: usize,
    /// Spectral options for the grid and the checks (`roots ≥ 2`) [`Options::default`].
    pub spectral: Options,
}

impl Default for CrossingOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_newton: 50,
            bisections: 40,
            spectral: Options::default(),
        }
    }
}

/// Direction of a crossing as the parameter increases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// The root (pair) moves into the right half-plane.
    Destabilising,
    /// The root (pair) moves into the left half-plane.
    Stabilising,
}

/// A parameter value at which the rightmost root lies on the imaginary axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisCrossing {
    /// The parameter value.
    pub p: f64,
    /// The frequency `ω ≥ 0` of the root `iω` (0 for a real root).
    pub omega: f64,
    /// Direction of the crossing as `p` increases.
    pub direction: Direction,
    /// `Re ds/dp` at the crossing.
    pub speed: f64,
    /// Relative residual `|det Δ(iω; p)| / scale` at the refined point.
    pub residual: f64,
    /// The grid bracket `[p_a, p_b]` the crossing was found in.
    pub bracket: (f64, f64),
}

/// Result of [`check_hopf`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfCheck {
    /// Relative residual `|det Δ(iω)| / scale(iω)`.
    pub residual: f64,
    /// The spectral root nearest to `iω`.
    pub nearest: Complex64,
    /// `|nearest − iω|`.
    pub distance: f64,
    /// Largest real part among the other reported roots (`−∞` if none).
    pub others_abscissa: f64,
    /// `iω` is a root (a spectral root within `1e-6·max(1, ω)`) and every other root has
    /// `Re < 0`: the point lies on the stability boundary.
    pub on_boundary: bool,
}

/// Check a candidate Hopf point: is `iω` a characteristic root of `dde`, and do all other
/// roots lie in the open left half-plane?
pub fn check_hopf(
    dde: &LinearDde,
    omega: f64,
    opts: &Options,
    ws: &mut Workspace,
    out: &mut Spectrum,
) -> Result<HopfCheck, StabilityError> {
    let opts2;
    let opts = if opts.roots < 2 {
        opts2 = Options {
            roots: 2,
            ..opts.clone()
        };
        &opts2
    } else {
        opts
    };
    rightmost_roots_with(dde, opts, ws, out)?;
    let target = Complex64::new(0.0, omega.abs());
    let (f, _) = ws.determinant(dde, target);
    let residual = f.norm() / dde.determinant_scale(target);
    let mut best = None;
    for (i, r) in out.roots.iter().enumerate() {
        let dist = (r.value - target).norm();
        if best.is_none_or(|(_, b)| dist < b) {
            best = Some((i, dist));
        }
    }
    let Some((ib, distance)) = best else {
        return Ok(HopfCheck {
            residual,
            nearest: Complex64::new(f64::NAN, f64::NAN),
            distance: f64::INFINITY,
            others_abscissa: f64::NEG_INFINITY,
            on_boundary: false,
        });
    };
    let others_abscissa = out
        .roots
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != ib)
        .fold(f64::NEG_INFINITY, |m, (_, r)| m.max(r.value.re));
    let is_root = distance <= 1e-6 * omega.abs().max(1.0);
    Ok(HopfCheck {
        residual,
        nearest: out.roots[ib].value,
        distance,
        others_abscissa,
        on_boundary: is_root && others_abscissa < 0.0,
    })
}

struct Ctx<'a, F> {
    family: &'a F,
    opts: &'a CrossingOptions,
    ws: Workspace,
    sp: Spectrum,
}

impl<F: Fn(f64) -> Option<LinearDde>> Ctx<'_, F> {
    fn dde(&self, p: f64) -> Result<LinearDde, StabilityError> {
        (self.family)(p).ok_or(StabilityError::FamilyUndefined { p })
    }

    fn rightmost(&mut self, p: f64) -> Result<Complex64, StabilityError> {
        let dde = self.dde(p)?;
        rightmost_roots_with(&dde, &self.opts.spectral, &mut self.ws, &mut self.sp)?;
        self.sp.rightmost().ok_or(StabilityError::NoRoots { p })
    }

    fn det(&mut self, p: f64, s: Complex64) -> Result<(Complex64, Complex64, f64), StabilityError> {
        let dde = self.dde(p)?;
        let (f, df) = self.ws.determinant(&dde, s);
        Ok((f, df, dde.determinant_scale(s)))
    }

    /// Newton in (ω, p) (or in p alone when `real`), staying inside `[lo, hi]`.
    fn newton(
        &mut self,
        mut omega: f64,
        mut p: f64,
        lo: f64,
        hi: f64,
        real: bool,
    ) -> Result<Option<(f64, f64)>, StabilityError> {
        let width = hi - lo;
        let tol = self.opts.tol;
        for _ in 0..self.opts.max_newton {
            let s = Complex64::new(0.0, omega);
            let h = (1e-6 * width)
                .max(1e-7 * p.abs().max(1e-3))
                .min(0.25 * width.max(1e-300));
            let (f, df, _) = self.det(p, s)?;
            let (fp, _, _) = self.det(p + h, s)?;
            let (fm, _, _) = self.det(p - h, s)?;
            let dfp = (fp - fm) / (2.0 * h);
            let (dw, dp) = if real {
                if dfp.re == 0.0 {
                    return Ok(None);
                }
                (0.0, -f.re / dfp.re)
            } else {
                // F_ω = i F_s
                let fw = Complex64::new(0.0, 1.0) * df;
                let det = fw.re * dfp.im - dfp.re * fw.im;
                if det == 0.0 || !det.is_finite() {
                    return Ok(None);
                }
                (
                    (-f.re * dfp.im + dfp.re * f.im) / det,
                    (-fw.re * f.im + fw.im * f.re) / det,
                )
            };
            omega += dw;
            p += dp;
            if !(p.is_finite() && omega.is_finite()) || p < lo - 0.5 * width || p > hi + 0.5 * width
            {
                return Ok(None);
            }
            if dp.abs() <= 0.1 * tol && dw.abs() <= 0.1 * tol * omega.abs().max(1.0) {
                return Ok(
                    (p >= lo - 1e-3 * width && p <= hi + 1e-3 * width).then_some((omega.abs(), p))
                );
            }
        }
        Ok(None)
    }

    fn refine(
        &mut self,
        pa: f64,
        pb: f64,
        sa: Complex64,
        sb: Complex64,
    ) -> Result<AxisCrossing, StabilityError> {
        let (mut lo, mut hi, mut slo, mut shi) = (pa, pb, sa, sb);
        let mut found = None;
        for attempt in 0..2 {
            let t = slo.re / (slo.re - shi.re);
            let p0 = lo + t * (hi - lo);
            let w0 = slo.im + t * (shi.im - slo.im);
            let real = slo.im == 0.0 && shi.im == 0.0;
            if let Some((w, p)) = self.newton(w0, p0, lo, hi, real)? {
                // the refined root must be the rightmost one at p
                let s = self.rightmost(p)?;
                if (s - Complex64::new(0.0, w)).norm() <= 1e-6 * w.max(1.0) {
                    found = Some((w, p));
                    break;
                }
            }
            if attempt == 1 {
                break;
            }
            // bisection of the spectral abscissa, then one more Newton
            for _ in 0..self.opts.bisections {
                let mid = 0.5 * (lo + hi);
                let sm = self.rightmost(mid)?;
                if (sm.re < 0.0) == (slo.re < 0.0) {
                    lo = mid;
                    slo = sm;
                } else {
                    hi = mid;
                    shi = sm;
                }
            }
        }
        let Some((omega, p)) = found else {
            return Err(StabilityError::CrossingNotConverged { lo: pa, hi: pb });
        };
        let s = Complex64::new(0.0, omega);
        let h = (1e-6 * (pb - pa)).max(1e-9);
        let (f, ds, scale) = self.det(p, s)?;
        let (fp, _, _) = self.det(p + h, s)?;
        let (fm, _, _) = self.det(p - h, s)?;
        let speed = (-(fp - fm) / (2.0 * h) / ds).re;
        let direction = if speed > 0.0 || (speed == 0.0 && sb.re > sa.re) {
            Direction::Destabilising
        } else {
            Direction::Stabilising
        };
        Ok(AxisCrossing {
            p,
            omega,
            direction,
            speed,
            residual: f.norm() / scale,
            bracket: (pa, pb),
        })
    }
}

/// Every parameter value in the span of `grid` (increasing) at which the rightmost real part
/// of `family(p)` changes sign, refined to `opts.tol`. `family` returns `None` where it is
/// undefined (an error if that happens on the grid or during refinement, which stays inside
/// the brackets). A crossing and its return within one grid cell are not seen: the grid must
/// resolve the features of interest.
pub fn rightmost_crossings<F>(
    family: &F,
    grid: &[f64],
    opts: &CrossingOptions,
) -> Result<Vec<AxisCrossing>, StabilityError>
where
    F: Fn(f64) -> Option<LinearDde>,
{
    opts.spectral.validate()?;
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(StabilityError::InvalidOption {
            name: "tol",
            value: opts.tol,
            allowed: "finite and > 0",
        });
    }
    if grid
        .windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        || grid.iter().any(|p| !p.is_finite())
    {
        return Err(StabilityError::InvalidOption {
            name: "grid",
            value: f64::NAN,
            allowed: "finite and strictly increasing",
        });
    }
    let mut ctx = Ctx {
        family,
        opts,
        ws: Workspace::new(),
        sp: Spectrum::default(),
    };
    let mut prev: Option<(f64, Complex64)> = None;
    let mut out = Vec::new();
    for &p in grid {
        let s = ctx.rightmost(p)?;
        if let Some((pa, sa)) = prev
            && (sa.re < 0.0) != (s.re < 0.0)
        {
            out.push(ctx.refine(pa, p, sa, s)?);
        }
        prev = Some((p, s));
    }
    Ok(out)
}
