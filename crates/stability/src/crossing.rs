//! Chart helpers for one-parameter families `p ↦ x' = A_0(p) x + Σ A_k(p) x(t − τ_k(p))`:
//! the parameter values where the rightmost real part crosses zero, and checks of candidate
//! Hopf points. Nothing here knows what the parameter means.
//!
//! **Crossings.** The spectral abscissa `r(p)` (real part of the rightmost root) and the
//! number `n(p)` of roots with positive real part are evaluated on a user grid; every sign
//! change of `r` between neighbours brackets a crossing. One crossing changes `n` by at most 2
//! (a pair) and changes it together with the sign of `r` when it changes stability, so a cell
//! whose `n` changes by more than 2, or changes while `r` keeps its sign, holds several
//! crossings: it is bisected (to [`SUBDIVISIONS`] levels) and the halves are examined the same
//! way, which finds a stability window hidden inside one cell (the equilibrium regaining and
//! losing stability between two unstable neighbours). Two crossings that leave `n` unchanged
//! (losing and regaining stability between two stable neighbours) stay invisible. The crossing is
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
    /// The bracket `[p_a, p_b]` the crossing was found in: a grid cell, or a part of one
    /// after subdivision.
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

/// Bisection levels of a grid cell whose unstable count needs several crossings: a hidden
/// stability window wider than `2^-SUBDIVISIONS` of the cell is found; at most
/// `2^SUBDIVISIONS − 1` extra spectral evaluations per cell, about `SUBDIVISIONS` in the common
/// case (one pair crossing while the equilibrium is unstable anyway).
pub const SUBDIVISIONS: usize = 6;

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
        Ok(self.rightmost_count(p)?.0)
    }

    /// The rightmost root and the number of unstable roots at `p`.
    fn rightmost_count(&mut self, p: f64) -> Result<(Complex64, usize), StabilityError> {
        let dde = self.dde(p)?;
        rightmost_roots_with(&dde, &self.opts.spectral, &mut self.ws, &mut self.sp)?;
        let s = self.sp.rightmost().ok_or(StabilityError::NoRoots { p })?;
        Ok((s, self.sp.n_unstable))
    }

    /// The crossings of the stability boundary in the cell `[a.0, b.0]` (ends with their
    /// rightmost root and unstable count): refined where the sign of the rightmost real part
    /// differs, after bisecting the cell while its count change needs several crossings.
    fn cell(
        &mut self,
        a: (f64, Complex64, usize),
        b: (f64, Complex64, usize),
        depth: usize,
        out: &mut Vec<AxisCrossing>,
    ) -> Result<(), StabilityError> {
        let sign_change = (a.1.re < 0.0) != (b.1.re < 0.0);
        let several = a.2.abs_diff(b.2) > 2 || (!sign_change && a.2 != b.2);
        if several && depth < SUBDIVISIONS {
            let mid = 0.5 * (a.0 + b.0);
            let (s, n) = self.rightmost_count(mid)?;
            self.cell(a, (mid, s, n), depth + 1, out)?;
            self.cell((mid, s, n), b, depth + 1, out)
        } else {
            if sign_change {
                out.push(self.refine(a.0, b.0, a.1, b.1)?);
            }
            Ok(())
        }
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
/// the brackets). Cells whose unstable count needs several crossings are subdivided (module
/// docs); a crossing and its return within one cell between two stable neighbours are not
/// seen: the grid must resolve the features of interest.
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
    let mut prev: Option<(f64, Complex64, usize)> = None;
    let mut out = Vec::new();
    for &p in grid {
        let (s, n) = ctx.rightmost_count(p)?;
        if let Some(a) = prev {
            ctx.cell(a, (p, s, n), 0, &mut out)?;
        }
        prev = Some((p, s, n));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dde::Matrix;

    /// Three uncoupled oscillators `x' = (a_k(p) ± i ω_k) x`, `ω_k = 1, 2, 3` (an ODE: exact
    /// roots `a_k(p) ± i ω_k`).
    fn oscillators(re: [fn(f64) -> f64; 3]) -> impl Fn(f64) -> Option<LinearDde> {
        move |p: f64| {
            let mut rows = vec![vec![0.0; 6]; 6];
            for (k, f) in re.iter().enumerate() {
                let (a, w) = (f(p), (k + 1) as f64);
                let i = 2 * k;
                (
                    rows[i][i],
                    rows[i][i + 1],
                    rows[i + 1][i],
                    rows[i + 1][i + 1],
                ) = (a, -w, w, a);
            }
            let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
            LinearDde::new(Matrix::from_rows(&refs), vec![]).ok()
        }
    }

    fn check(re: [fn(f64) -> f64; 3], grid: &[f64], want: &[(f64, f64, Direction)]) {
        let got = rightmost_crossings(&oscillators(re), grid, &CrossingOptions::default()).unwrap();
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, &(p, w, d)) in got.iter().zip(want) {
            assert!(
                (g.p - p).abs() <= 1e-9 && (g.omega - w).abs() <= 1e-9,
                "{g:?}"
            );
            assert_eq!(g.direction, d, "{g:?}");
            assert!(g.bracket.0 <= g.p && g.p <= g.bracket.1, "{g:?}");
        }
    }

    #[test]
    fn a_stability_window_inside_one_cell_is_found_by_the_unstable_count() {
        // p = 0: the ω = 1 pair unstable (2 unstable roots); p = 1: the ω = 2, 3 pairs (4).
        // Both ends unstable, no sign change, but the count changes: the stable window
        // (0.3, 0.5) inside the single cell [0, 1] is found by subdivision.
        let both = [
            (0.3, 1.0, Direction::Stabilising),
            (0.5, 2.0, Direction::Destabilising),
        ];
        check([|p| 0.3 - p, |p| p - 0.5, |p| p - 0.6], &[0.0, 1.0], &both);
        // the same on a grid that resolves the window: the same crossings
        let fine: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
        check([|p| 0.3 - p, |p| p - 0.5, |p| p - 0.6], &fine, &both);
    }

    #[test]
    fn two_pairs_crossing_in_one_cell_give_the_one_stability_change() {
        // 0 → 4 unstable roots in one cell: the ω = 1 pair at 0.3 changes stability, the ω = 2
        // pair at 0.6 crosses while the equilibrium is already unstable (not reported)
        check(
            [|p| p - 0.3, |p| p - 0.6, |_| -1.0],
            &[0.0, 1.0],
            &[(0.3, 1.0, Direction::Destabilising)],
        );
        // a pair crossing in an unstable cell without a window: nothing reported
        check([|_| 0.5, |p| p - 0.6, |_| -1.0], &[0.0, 1.0], &[]);
    }
}
