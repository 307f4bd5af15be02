//! The fast route of [`crate::rightmost_roots_with`] (one delayed component): the rightmost
//! eigenvalues of the reduced generator as certified zeros of its characteristic polynomial
//! ([`crate::charpoly`]) instead of a dense eigenvalue solve. The options, the result types,
//! the dense route, the Newton refinement and the adaptive choice of `N` are in
//! `spectrum`; this module decides per level whether the zeros it found are complete where the
//! refinement needs them (a Routh count, Routh 1877; Gantmacher, *Theory of Matrices* II,
//! ch. XV; with the rounding guards of [`crate::charpoly`]).
//!
//! Step 1 of the driver (`spectrum`) needs every eigenvalue only to hand step 2, the Newton
//! refinement, its candidates in order of real part, and step 2 stops at the first candidate left of `T = min(0, leftmost kept root, Re c_q)`
//! (`c_q`: the candidate whose root was the `roots`-th kept). So it is enough to know every
//! eigenvalue with real part `≥ T`, in order. With exactly one delayed component
//! ([`crate::charpoly`]) the eigenvalues are the zeros of a polynomial `P_N` of degree
//! `d + N` built in `O(d⁴ + dN + N²)`, and the number of its zeros right of a line
//! `Re s = σ` is a Routh count guarded against rounding errors (the answer is exact or
//! "unknown"). Per level `N` ([`Options::fast`], reduced discretisation, `Eigensolver::Auto`,
//! `N ≤ 28`, `d ≤ 8`):
//!
//! 1. build `P_N`; find zeros one at a time by Laguerre's method with implicit deflation,
//!    from [`Options::guesses`], then the previous level's zeros, then 0;
//! 2. keep a line `σ` right of which *all* zeros are known (certified by a count equal to
//!    the number of known zeros right of it), refine (step 2, same code as the dense route)
//!    only the certified prefix, and move the line left — below `T` once `roots` roots are
//!    kept, else below the next known zero — finding more zeros while the count exceeds
//!    the known ones; done when `T` lies right of the line, or when all `d + N` zeros are
//!    known and distinct (complete by the degree: the case of a coarse level that resolves
//!    fewer roots than requested, where step 2 looks at every candidate);
//! 3. if a count is unknown at two line positions or contradicts the known zeros, if no
//!    further zero can be found, or if a zero lies within `1e-6` (relative) of another or
//!    of its own conjugate (a multiple zero or a nearly real pair, which the dense solve may
//!    return as one complex or two real candidates), the level is solved by the dense route
//!    instead ([`Spectrum::dense_solves`]).
//!
//! A certified level hands step 2 exactly the candidates the dense route would (the same
//! eigenvalues, to rounding), so the spectrum has the same meaning either way; the Newton
//! iterations of the fast route run on the scalar rank-one form of `det Δ`
//! ([`crate::charpoly`]), with the last step and the residual on the full determinant.
//! The adaptive sequence of `N` and its acceptance tests are the same on both routes.

use crate::charpoly::CharPoly;
use crate::spectrum::{Options, Root, Spectrum, Stop, Workspace, refine_core};
use dde::{Complex64, LinearDde};

/// Memory of the fast route inside a [`Workspace`].
#[derive(Default)]
pub(crate) struct FastRoute {
    /// The characteristic polynomial of the last level (its scalar form of `det Δ` also
    /// serves the Newton iterations of [`Workspace::newton`] on this route).
    pub(crate) poly: CharPoly,
    /// The zeros found at this level as `s` with `Im ≥ 0`, real part descending.
    zeros: Vec<Complex64>,
    /// The Newton limit of each zero in `zeros` once computed.
    memo: Vec<Option<Option<Root>>>,
    /// The zeros found, as `w = s · scale`, with their conjugates.
    known: Vec<Complex64>,
    /// Starting points from the previous level: its zeros, or its rightmost dense eigenvalues.
    prev_zeros: Vec<Complex64>,
}

impl FastRoute {
    /// Whether the fast route is tried at level `n`: `Some(j)`, the one delayed component,
    /// with [`Options::fast`], the reduced discretisation, `Eigensolver::Auto`,
    /// `n ≤ FAST_MAX_NODES` and `d ≤ 8`.
    pub(crate) fn applies(dde: &LinearDde, n: usize, opts: &Options) -> Option<usize> {
        let fast = opts.fast
            && opts.discretisation == crate::Discretisation::Reduced
            && opts.eigensolver == crate::Eigensolver::Auto
            && n <= FAST_MAX_NODES
            && dde.dim() <= crate::charpoly::MAX_DIM
            && !dde.terms().is_empty();
        if fast {
            crate::charpoly::single_delayed(dde)
        } else {
            None
        }
    }

    /// Forget the starting points (a new DDE).
    pub(crate) fn forget_starts(&mut self) {
        self.prev_zeros.clear();
    }

    /// The zeros of this level become the next level's starting points.
    pub(crate) fn keep_zeros_as_starts(&mut self) {
        self.prev_zeros.clear();
        self.prev_zeros.extend_from_slice(&self.zeros);
    }

    /// The given dense eigenvalues become the next level's starting points.
    pub(crate) fn set_starts(&mut self, starts: &[Complex64]) {
        self.prev_zeros.clear();
        self.prev_zeros.extend_from_slice(starts);
    }

    /// One more zero of `P_N` (Laguerre with implicit deflation from the next start), added
    /// to `known` (with its conjugate) and, as `s = w/scale` with `Im ≥ 0`, to the sorted
    /// `zeros`. `false` if none could be found, or if it lies (nearly) on a known one or on
    /// the real axis without being real.
    fn find_zero(&mut self, opts: &Options, starts: &mut Starts, deg: usize, scale: f64) -> bool {
        loop {
            if self.known.len() >= deg {
                return false;
            }
            let (n_guess, n_prev) = (opts.guesses.len(), self.prev_zeros.len());
            let i = starts.next;
            starts.next += 1;
            let (w0, last_resort) = if i < n_guess {
                (opts.guesses[i] * scale, false)
            } else if i < n_guess + n_prev {
                (self.prev_zeros[i - n_guess] * scale, false)
            } else {
                (Complex64::new(0.0, 0.0), true)
            };
            // a start on a known zero would sit on a pole of the deflated function
            let w0 = if self
                .known
                .iter()
                .any(|z| (z - w0).norm_sqr() <= 1e-16 * w0.norm_sqr().max(1.0))
            {
                w0 + Complex64::new(1e-3, 1e-3) * w0.norm().max(1.0)
            } else {
                w0
            };
            let z = if last_resort {
                None
            } else {
                self.poly.newton_deflated(&self.known, w0, 8)
            };
            let Some(z) = z.or_else(|| self.poly.laguerre(&self.known, w0, 60)) else {
                if last_resort {
                    return false;
                }
                continue;
            };
            let z = if z.im.abs() <= 1e-9 * z.norm() {
                Complex64::new(z.re, 0.0)
            } else {
                z
            };
            // a (nearly) multiple zero, or a pair (nearly) on the real axis, is ambiguous:
            // the dense solve may return it as one complex candidate or as two real ones
            let tol = NEAR_MULTIPLE * z.norm_sqr().sqrt().max(1.0);
            if (z.im != 0.0 && 2.0 * z.im.abs() <= tol)
                || self.known.iter().any(|y| (z - y).norm_sqr() <= tol * tol)
            {
                return false;
            }
            self.known.push(z);
            if z.im != 0.0 {
                self.known.push(z.conj());
            }
            let s = Complex64::new(z.re, z.im.abs()) / scale;
            let pos = self.zeros.partition_point(|c| c.re >= s.re);
            self.zeros.insert(pos, s);
            self.memo.insert(pos, None);
            return true;
        }
    }
}

impl Workspace {
    /// The fast route at one level. Zeros of the characteristic polynomial `P_N` of the
    /// reduced generator are found by Laguerre's method (from the guesses, the previous
    /// level's zeros, then 0) and certified complete right of a line `Re w = σ` by a Routh
    /// count; the refinement (`refine_core`, exactly as the dense route) runs on the
    /// certified prefix only and is extended line by line until it covers every candidate the
    /// dense route would refine. `false`: not certified (`out` is then overwritten by the
    /// dense route).
    pub(crate) fn fast_level(
        &mut self,
        dde: &LinearDde,
        n: usize,
        j: usize,
        opts: &Options,
        out: &mut Spectrum,
    ) -> bool {
        self.fast.poly.build(dde, n, j);
        let scale = self.fast.poly.scale;
        let deg = self.fast.poly.degree();
        self.fast.zeros.clear();
        self.fast.memo.clear();
        self.fast.known.clear();
        let mut starts = Starts::default();
        // every zero with Re w > `certified` is known
        let mut certified = f64::INFINITY;
        let mut try_cheap = true;
        loop {
            // all `deg` zeros found and distinct: the list is complete (by the degree)
            if certified > f64::NEG_INFINITY
                && self.fast.known.len() == deg
                && distinct(&self.fast.known)
            {
                certified = f64::NEG_INFINITY;
            }
            let k = self
                .fast
                .zeros
                .partition_point(|z| z.re * scale > certified);
            let stop = self.refine_prefix(dde, k, opts, out);
            if certified == f64::NEG_INFINITY {
                // every candidate was available to the refinement, as on the dense route
                return true;
            }
            // The dense route refines candidates in order of real part until `roots` roots
            // are kept (at candidate `q`), then stops at the first one with
            // `Re < min(−settle_tol, leftmost kept)`. If every eigenvalue with real part
            // `≥ T = min(−settle_tol, leftmost kept, Re c_q)` is known, it refines exactly
            // the candidates refined here: an unknown one (`Re < T`) would come after `c_q`
            // and stop it.
            let need = stop
                .filled
                .map(|f| stop.leftmost.min(-opts.settle_tol).min(f) * scale);
            if let Some(t) = need
                && t > certified
            {
                return true;
            }
            // the next line to certify: below T, or below the next known zero
            let hi = match need {
                Some(t) => t,
                None if k < self.fast.zeros.len() => self.fast.zeros[k].re * scale,
                None => {
                    // nothing known beyond the certified region: find a zero
                    if !self.fast.find_zero(opts, &mut starts, deg, scale) {
                        return false;
                    }
                    continue;
                }
            };
            let mut verdict = None;
            for width in [0.03, 0.1] {
                let sigma = gap_midpoint(&self.fast.known, hi, width * hi.abs().max(1.0));
                // the cheap guard, until it is inconclusive once at this level
                let cheap = if try_cheap {
                    self.fast.poly.count_right(sigma)
                } else {
                    None
                };
                try_cheap &= cheap.is_some();
                let count = cheap.or_else(|| self.fast.poly.count_right_sharp(sigma));
                if let Some(c) = count {
                    verdict = Some((sigma, c));
                    break;
                }
            }
            let Some((sigma, count)) = verdict else {
                return false;
            };
            let mut have = self.fast.known.iter().filter(|z| z.re > sigma).count();
            if count < have {
                return false;
            }
            // find the missing zeros right of the line
            while have < count {
                if !self.fast.find_zero(opts, &mut starts, deg, scale) {
                    return false;
                }
                have = self.fast.known.iter().filter(|z| z.re > sigma).count();
            }
            if have > count {
                return false;
            }
            certified = certified.min(sigma);
        }
    }

    /// `refine_core` on the first `k` zeros found, with memoised Newton.
    fn refine_prefix(
        &mut self,
        dde: &LinearDde,
        k: usize,
        opts: &Options,
        out: &mut Spectrum,
    ) -> Stop {
        let cand = std::mem::take(&mut self.fast.zeros);
        let mut memo = std::mem::take(&mut self.fast.memo);
        let stop = refine_core(&cand[..k], opts, out, &mut |i| {
            *memo[i].get_or_insert_with(|| {
                self.newton_impl(dde, cand[i], opts.tol, opts.max_newton, true)
            })
        });
        self.fast.zeros = cand;
        self.fast.memo = memo;
        stop
    }
}

/// Zeros closer than `NEAR_MULTIPLE · max(1, |w|)` make the fast route give up (a multiple
/// zero is resolved only to about `√ε`).
const NEAR_MULTIPLE: f64 = 1e-6;

/// No two zeros (with multiplicity, conjugates included) within `NEAR_MULTIPLE · max(1, |z|)`
/// of each other: a zero found twice (instead of a missing one) or a multiple zero would be.
fn distinct(known: &[Complex64]) -> bool {
    known.iter().enumerate().all(|(i, z)| {
        let tol = NEAR_MULTIPLE * z.norm_sqr().sqrt().max(1.0);
        known[i + 1..]
            .iter()
            .all(|y| (z - y).norm_sqr() > tol * tol)
    })
}

/// Position in the list of Laguerre starts (guesses, previous level's zeros, then 0).
#[derive(Default)]
struct Starts {
    next: usize,
}

/// A line `Re w = σ` in `[hi − width, hi)` as far as possible from the known zeros (the
/// midpoint of the widest gap between their real parts), so that the count is well
/// conditioned.
fn gap_midpoint(known: &[Complex64], hi: f64, width: f64) -> f64 {
    let lo = hi - width;
    let (mut best, mut best_gap) = (hi - 0.5 * width, -1.0);
    // the gaps are between consecutive points of {lo, hi} ∪ {Re z ∈ (lo, hi)}
    let mut upper = hi;
    loop {
        let next = known
            .iter()
            .map(|z| z.re)
            .filter(|&r| r > lo && r < upper)
            .fold(lo, f64::max);
        if upper - next > best_gap {
            best_gap = upper - next;
            best = 0.5 * (upper + next);
        }
        if next <= lo {
            return best;
        }
        upper = next;
    }
}

/// Largest `N` for which the fast route is tried. The Routh array loses accuracy as the
/// degree grows: on random LuGre-like DDEs the route certifies every level up to `N = 24`,
/// 298 / 300 at 28, 28 % at 32 and none at 36 (`docs/perf/stability.md`); above, a failed
/// attempt would mostly add its cost to the dense solve.
pub(crate) const FAST_MAX_NODES: usize = 28;
