//! The Hopf curves in the `(t1, kc1)` plane (Fig. 2), sampled from the corrected eq. (15).
//!
//! **Which ω to sample for the Hopf curves.** With `x = ω²`, `P = a0 − α2 x`,
//! `Q = ω(x − α1)`, `B = α1 − a0 α2`, the gain is `K = b0 kc1 = (P² + Q²)/(2(x² − Bx − a0²))`.
//! Its denominator has exactly one positive root `x_p = (B + √(B² + 4a0²))/2` (the product of
//! the roots is `−a0² < 0`): that is the pole of the gain formula, where the curves run off to
//! `kc1 → ±∞`; below it `K < 0`, above it `K > 0`. A point with `|kc1| ≤ kc1_max` has
//! `P² + Q² ≤ 2 K_max |x² − Bx − a0²|`, `K_max = b0 kc1_max`: on either side of the pole a
//! cubic inequality in `x` with leading coefficient 1, so `x` is at most the largest root
//! `x*` of the two cubics. Hence every curve point with `|kc1| ≤ kc1_max` has
//! `ω ≤ ω_hi = √x*` ([`omega_upper_bound`]). Branch `n` has `t1 ≥ 2πn/ω`, so it
//! needs `ω ≥ 2πn / t1_max`, which bounds the number of branches. The interval
//! `(0, ω_hi]` is scanned on a fine grid (`50 × samples` points) for the pieces of each branch
//! with `0 < t1 ≤ t1_max` and `|kc1| ≤ kc1_max` (a piece ends at a pole, at `t1 = t1_max`, at
//! `|kc1| = kc1_max`, or where the phase `θ0` wraps through 0, i.e. where `kc1` passes 0);
//! the ends of each piece are refined by bisection and `samples` points are spread over it,
//! uniformly in ω; where two neighbours are further apart than `2/samples` of the plotted box
//! (`hypot(Δt1/t1_max, Δkc1/kc1_max)`: near a pole `t1` and `kc1` move fast in ω), midpoints
//! are inserted, at most `3 × samples` per piece. Each point carries its `piece` index, so a
//! plot can draw each piece as one line without joining pieces across a gap, and pieces on
//! the two sides of the pole are never joined. Where the uncontrolled system has a root close
//! to the imaginary axis, `kc1` dips towards 0 over a band of ω narrower than the scan; the
//! scan is refined there ([`dip_frequencies`]). Other pieces narrower than the scan spacing
//! can be missed.

use super::*;

/// Options for sampling the Hopf curves in the (t1, kc1) plane.
#[derive(Clone, Debug, PartialEq)]
pub struct HopfCurveOptions {
    /// Largest delay t1 on the curves.
    pub t1_max: f64,
    /// Largest gain kc1 kept (points above are dropped).
    pub kc1_max: f64,
    /// Number of frequency samples per curve.
    pub samples: usize,
    /// Spectral options for the on-boundary check.
    pub spectral: SpectralOptions,
}

impl Default for HopfCurveOptions {
    fn default() -> Self {
        Self {
            t1_max: 3.0,
            kc1_max: 20.0,
            samples: 200,
            spectral: SpectralOptions::default(),
        }
    }
}

/// One sample of a Hopf curve (eq. 15).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopfCurvePoint {
    /// Branch n = 0, 1, … of the delay.
    pub branch: u32,
    /// Index of the continuous piece of this branch the point lies on (0, 1, … in ω order);
    /// consecutive points of one piece are neighbours on the curve.
    pub piece: u32,
    /// Frequency ω of the imaginary root.
    pub omega: f64,
    /// Gain on the curve.
    pub kc1: f64,
    /// Delay on the curve.
    pub t1: f64,
    /// True when every other root lies in the open left half-plane (the point is on the
    /// true stability boundary).
    pub on_boundary: bool,
    /// Largest real part of the other reported roots (the margin of `on_boundary`).
    pub others_abscissa: f64,
}

/// The Hopf curves at fixed (vb, n0, …) of `p`, every branch up to `opts.t1_max`; sorted by
/// branch, then by ω. `p.kc1` and `p.t1` are ignored.
pub fn hopf_curves(p: &Params, opts: &HopfCurveOptions) -> Result<Vec<HopfCurvePoint>, ChartError> {
    p.validate()?;
    check_range("t1_max", opts.t1_max, opts.t1_max > 0.0, "finite and > 0")?;
    check_range(
        "kc1_max",
        opts.kc1_max,
        opts.kc1_max > 0.0,
        "finite and > 0",
    )?;
    check_range("samples", opts.samples as f64, opts.samples >= 2, ">= 2")?;
    let spectral = Options {
        roots: opts.spectral.roots.max(2),
        ..opts.spectral.to_stability()
    };
    spectral.validate()?;
    let lin = Linearization::new(p)?;
    let c = lin.coefficients();
    let omega_hi = omega_upper_bound(c.a0, c.alpha1, c.alpha2, c.b0 * opts.kc1_max);
    // a piece never runs across the pole of the gain, where kc1 passes ±∞ outside the box:
    // scan points on its two sides are never joined, however few lie in between
    let below_pole = {
        let omega_pole = pole_frequency(c.a0, c.alpha1, c.alpha2);
        move |w: f64| w < omega_pole
    };
    let two_pi = 2.0 * std::f64::consts::PI;
    let max_branch = (omega_hi * opts.t1_max / two_pi).floor() as u32;
    let scan = 50 * opts.samples;
    let omega_lo = 1e-6 * omega_hi;
    let mut grid: Vec<f64> = (0..=scan)
        .map(|i| omega_lo + (omega_hi - omega_lo) * i as f64 / scan as f64)
        .collect();
    let spacing = (omega_hi - omega_lo) / scan as f64;
    grid.extend(
        dip_frequencies(c.a0, c.alpha1, c.alpha2, spacing)
            .into_iter()
            .filter(|w| (omega_lo..=omega_hi).contains(w)),
    );
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let keep = |omega: f64, n: u32| -> Option<(f64, f64, f64)> {
        let h = hopf_point(&c, omega)?;
        let t1 = h.delay(n);
        (t1 > 0.0 && t1 <= opts.t1_max && h.kc1.abs() <= opts.kc1_max)
            .then_some((h.kc1, t1, h.theta0))
    };
    let mut out = Vec::new();
    let mut ws = Workspace::new();
    let mut sp = Spectrum::default();
    for n in 0..=max_branch {
        // pieces: maximal runs of kept scan points without a phase wrap
        let mut pieces: Vec<(f64, f64)> = Vec::new();
        let mut run: Option<(usize, usize)> = None;
        let mut last_theta = f64::NAN;
        for (i, &w) in grid.iter().enumerate() {
            match keep(w, n) {
                Some((_, _, theta)) => {
                    let wrap = (theta - last_theta).abs() > std::f64::consts::PI
                        || (i > 0 && below_pole(grid[i - 1]) != below_pole(w));
                    run = match run {
                        Some((a, b)) if b + 1 == i && !wrap => Some((a, i)),
                        Some(r) => {
                            pieces.push(refine_piece(&grid, r, &keep, n, &below_pole));
                            Some((i, i))
                        }
                        None => Some((i, i)),
                    };
                    last_theta = theta;
                }
                None => {
                    if let Some(r) = run.take() {
                        pieces.push(refine_piece(&grid, r, &keep, n, &below_pole));
                    }
                    last_theta = f64::NAN;
                }
            }
        }
        if let Some(r) = run.take() {
            pieces.push(refine_piece(&grid, r, &keep, n, &below_pole));
        }
        for (piece, (wa, wb)) in pieces.into_iter().enumerate() {
            for w in piece_samples(wa, wb, n, &keep, opts) {
                let Some((kc1, t1, _)) = keep(w, n) else {
                    continue;
                };
                let q = Params { kc1, t1, ..*p };
                let dde = Linearization::new(&q)?.linear_dde();
                let check = check_hopf(&dde, w, &spectral, &mut ws, &mut sp)?;
                out.push(HopfCurvePoint {
                    branch: n,
                    piece: piece as u32,
                    omega: w,
                    kc1,
                    t1,
                    on_boundary: check.on_boundary && sp.status.is_ok(),
                    others_abscissa: check.others_abscissa,
                });
            }
        }
    }
    Ok(out)
}

/// The frequencies sampled on the piece `[wa, wb]` of branch `n`: `opts.samples` uniform in ω,
/// then midpoints wherever neighbours are more than `2/samples` of the plotted box apart, at
/// most `3 × samples` extra points (module docs).
fn piece_samples<K>(wa: f64, wb: f64, n: u32, keep: &K, opts: &HopfCurveOptions) -> Vec<f64>
where
    K: Fn(f64, u32) -> Option<(f64, f64, f64)>,
{
    let m = opts.samples;
    let point = |w: f64| keep(w, n).map(|(kc1, t1, _)| (t1 / opts.t1_max, kc1 / opts.kc1_max));
    let gap = |a: Option<(f64, f64)>, b: Option<(f64, f64)>| match (a, b) {
        (Some(a), Some(b)) => (a.0 - b.0).hypot(a.1 - b.1),
        _ => 0.0,
    };
    let max_gap = 2.0 / m as f64;
    let mut ws: Vec<(f64, Option<(f64, f64)>)> = (0..m)
        .map(|k| {
            // the last sample exactly at the refined end: `wa + (wb − wa)` can round past it,
            // and near a pole of the gain one ulp in ω moves kc1 out of the box
            let w = if k + 1 == m {
                wb
            } else {
                wa + (wb - wa) * k as f64 / (m - 1) as f64
            };
            (w, point(w))
        })
        .collect();
    let mut budget = 3 * m;
    while budget > 0 {
        let mut refined = Vec::with_capacity(ws.len());
        let mut inserted = false;
        for (i, &(w, pt)) in ws.iter().enumerate() {
            refined.push((w, pt));
            if let Some(&(w2, pt2)) = ws.get(i + 1)
                && budget > 0
                && gap(pt, pt2) > max_gap
                && w2 - w > 1e-14 * w2.abs()
            {
                let mid = 0.5 * (w + w2);
                refined.push((mid, point(mid)));
                budget -= 1;
                inserted = true;
            }
        }
        ws = refined;
        if !inserted {
            break;
        }
    }
    ws.into_iter().map(|(w, _)| w).collect()
}

/// Frequencies added to the scan around a narrow dip of `|p(iω)|² = P² + Q²` (the uncontrolled
/// characteristic polynomial on the imaginary axis), where `kc1 ∝ P² + Q²` comes close to 0
/// and `θ0` turns by about π: an uncontrolled root close to the axis, whose curve pieces
/// (small gains, all delays) can be narrower than the scan. `g(x) = P² + Q²` is a cubic in
/// `x = ω²` with `g' = 3x² + (2α2² − 4α1) x + α1² − 2 a0 α2`; at its local minimum `x_m`
/// the dip's half-width in ω is `Δω = √(2 g(x_m)/g''(x_m)) / (2 ω_m)`. Where `Δω` is below
/// ten scan spacings, points `ω_m ± Δω 10^(j/20)` from `Δω/100` out to twenty spacings (or
/// at most `10¹⁰ Δω`) resolve it.
fn dip_frequencies(a0: f64, alpha1: f64, alpha2: f64, spacing: f64) -> Vec<f64> {
    let (qa, qb, qc) = (
        3.0,
        2.0 * alpha2 * alpha2 - 4.0 * alpha1,
        alpha1 * alpha1 - 2.0 * a0 * alpha2,
    );
    let disc = qb * qb - 4.0 * qa * qc;
    if disc.is_nan() || disc <= 0.0 {
        return Vec::new();
    }
    // the larger root of g' (g' > 0 beyond it: the local minimum), without cancellation
    let x_m = if qb < 0.0 {
        (-qb + disc.sqrt()) / (2.0 * qa)
    } else {
        2.0 * qc / (-qb - disc.sqrt())
    };
    if x_m.is_nan() || x_m <= 0.0 {
        return Vec::new();
    }
    let g = (a0 - alpha2 * x_m).powi(2) + x_m * (x_m - alpha1).powi(2);
    let g2 = 6.0 * x_m + 2.0 * alpha2 * alpha2 - 4.0 * alpha1;
    let w_m = x_m.sqrt();
    let dw = (2.0 * g.max(0.0) / g2).sqrt() / (2.0 * w_m);
    if dw.is_nan() || dw >= 10.0 * spacing {
        return Vec::new();
    }
    let dw = dw.max(1e-12 * w_m);
    let mut out = vec![w_m];
    for j in -40..=200 {
        let o = dw * 10f64.powf(j as f64 / 20.0);
        if o > 20.0 * spacing {
            break;
        }
        out.push(w_m - o);
        out.push(w_m + o);
    }
    out
}

/// `x_p` of the module docs, the one positive root of the gain's denominator
/// `x² − Bx − a0²`, written without cancellation: for `B < 0` (where `−B ≫ a0` at large σ0 or
/// vb, and `(B + √(B² + 4a0²))/2` would lose every digit) as `2a0²/(√(B² + 4a0²) − B)`.
fn pole_x(a0: f64, alpha1: f64, alpha2: f64) -> f64 {
    let b = alpha1 - a0 * alpha2;
    let r = b.hypot(2.0 * a0);
    if b > 0.0 {
        0.5 * (b + r)
    } else {
        2.0 * a0 * a0 / (r - b)
    }
}

/// `√x_p`: the frequency where the Hopf curves run off to `kc1 → ±∞`.
fn pole_frequency(a0: f64, alpha1: f64, alpha2: f64) -> f64 {
    pole_x(a0, alpha1, alpha2).sqrt()
}

/// `ω_hi` of the module docs: no Hopf point with `|b0 kc1| ≤ k_max` has `ω > ω_hi`.
///
/// With `D(x) = x² − Bx − a0²` (negative below the pole `x_p`, positive above), a point with
/// `|K| ≤ k_max` has `h(x) = P² + Q² ∓ 2 k_max D(x) ≤ 0` (− above the pole, + below), a cubic in
/// `x` with leading coefficient 1 ([`cubic_reach`]): points above the pole lie at or below
/// the largest root of the one, points below it at or below the largest root of the other.
/// Both lie below the larger root of `(x − α1)² = 2 k_max (x + |B|)`, the bound from `Q²` alone
/// with `|D|` bounded by `x² + |B| x`, and can be far below it: at σ0 vb ≫ 1 the dropped
/// `P² ≈ α2² x²` is the larger term (at vb = 1e12 that bound is about 4e30 where the root is
/// about 4), and with a pole at a huge frequency (σ1 or n0 = 1e12: ω_p ≈ 9e6) no gain in the
/// box lies near it. The 1 % margin in ω covers the rounding of `h` near its roots.
fn omega_upper_bound(a0: f64, alpha1: f64, alpha2: f64, k_max: f64) -> f64 {
    let b = alpha1 - a0 * alpha2;
    let x_pole = pole_x(a0, alpha1, alpha2);
    // sign = −1: above the pole (K > 0); +1: below it (K < 0)
    let reach = |sign: f64, floor: f64| {
        let h = move |x: f64| {
            (a0 - alpha2 * x).powi(2)
                + x * (x - alpha1).powi(2)
                + sign * 2.0 * k_max * (x * x - b * x - a0 * a0)
        };
        let c2 = alpha2 * alpha2 - 2.0 * alpha1 + sign * 2.0 * k_max;
        let c1 = alpha1 * alpha1 - 2.0 * a0 * alpha2 - sign * 2.0 * k_max * b;
        cubic_reach(h, c2, c1, floor)
    };
    let above = reach(-1.0, x_pole);
    let below = reach(1.0, 0.0).map(|x| x.min(x_pole));
    let x_max = above.into_iter().chain(below).fold(0.0, f64::max);
    x_max.sqrt() * 1.01 + 1e-12
}

/// For the cubic `h(x) = x³ + c2 x² + c1 x + c0` (evaluated by `h`, accurately): a bound on
/// every `x ≥ floor` with `h(x) ≤ 0`, or `None` if there is none. Beyond the larger root of
/// `h' = 3x² + 2 c2 x + c1` the cubic increases, so its largest root is bracketed there and
/// bisected; where `h` is non-negative at that critical point, which lies above `floor`, the
/// critical point itself is the bound.
fn cubic_reach(h: impl Fn(f64) -> f64, c2: f64, c1: f64, floor: f64) -> Option<f64> {
    let disc = c2 * c2 - 3.0 * c1;
    // the larger root of h', without cancellation
    let x_crit = if disc.is_nan() || disc <= 0.0 {
        f64::NEG_INFINITY
    } else if c2 > 0.0 {
        -c1 / (c2 + disc.sqrt())
    } else {
        (disc.sqrt() - c2) / 3.0
    };
    // (a NaN of h counts as non-negative: it ends the search)
    let negative = |x: f64| h(x) < 0.0;
    let mut lo = floor.max(x_crit).max(0.0);
    if !negative(lo) {
        // h ≥ 0 from lo on, where it increases
        return (lo > floor).then_some(lo);
    }
    let mut hi = (2.0 * lo).max(1.0);
    for _ in 0..2100 {
        if !negative(hi) {
            break;
        }
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= 1e-13 * hi || mid <= lo || mid >= hi {
            break;
        }
        if negative(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

/// Extend a run of kept scan points `[a, b]` to the exact ends of its piece by bisection
/// against the neighbouring scan points that end it (rejected, past a phase wrap, or on the
/// other side of the pole).
fn refine_piece<K, S>(
    grid: &[f64],
    (a, b): (usize, usize),
    keep: &K,
    n: u32,
    below_pole: &S,
) -> (f64, f64)
where
    K: Fn(f64, u32) -> Option<(f64, f64, f64)>,
    S: Fn(f64) -> bool,
{
    let bisect = |mut inside: f64, mut outside: f64| {
        let theta_in = keep(inside, n).map_or(f64::NAN, |k| k.2);
        let side = below_pole(inside);
        for _ in 0..60 {
            let mid = 0.5 * (inside + outside);
            match keep(mid, n) {
                Some((_, _, th))
                    if (th - theta_in).abs() <= std::f64::consts::PI && below_pole(mid) == side =>
                {
                    inside = mid
                }
                _ => outside = mid,
            }
        }
        inside
    };
    let lo = if a > 0 {
        bisect(grid[a], grid[a - 1])
    } else {
        grid[a]
    };
    let hi = if b + 1 < grid.len() {
        bisect(grid[b], grid[b + 1])
    } else {
        grid[b]
    };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hopf::hopf_gain;
    use proptest::prelude::*;

    /// Points with extreme but allowed parameters, where `σ0 vb / g ≫ 1` or the damping is
    /// huge, beside the paper's.
    fn extreme_points() -> Vec<Params> {
        let paper = Params::paper();
        vec![
            paper,
            Params { vb: 1e12, ..paper },
            Params {
                sigma0: 1e12,
                ..paper
            },
            Params {
                sigma1: 1e12,
                ..paper
            },
            Params { n0: 1e12, ..paper },
            Params { xi: 1e12, ..paper },
            Params {
                sigma2: 1e12,
                ..paper
            },
            Params {
                vb: 1e12,
                sigma1: 1e12,
                n0: 1e12,
                ..paper
            },
            Params {
                sigma0: 1e5,
                vb: 1.0,
                ..paper
            },
        ]
    }

    /// No frequency above `ω_hi` has a gain in `[−kc1_max, kc1_max]`: checked on a geometric
    /// ladder from `ω_hi` up to `1e6 ω_hi`.
    fn no_gain_in_the_box_above_the_bound(p: &Params, kc1_max: f64) -> Result<f64, String> {
        let c = Linearization::new(p)
            .map_err(|e| e.to_string())?
            .coefficients();
        let w_hi = omega_upper_bound(c.a0, c.alpha1, c.alpha2, c.b0 * kc1_max);
        if !(w_hi.is_finite() && w_hi > 0.0) {
            return Err(format!("ω_hi = {w_hi}"));
        }
        for j in 0..=600 {
            let w = w_hi * 10f64.powf(j as f64 / 100.0);
            if let Some(k) = hopf_gain(&c, w)
                && (k / c.b0).abs() <= kc1_max
            {
                return Err(format!("ω = {w} > ω_hi = {w_hi} has kc1 = {}", k / c.b0));
            }
        }
        Ok(w_hi)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        #[test]
        fn the_frequency_bound_holds(p in crate::test_support::params_strategy(),
                                     kc1_max in 0.1..1e4f64) {
            no_gain_in_the_box_above_the_bound(&p, kc1_max).map_err(TestCaseError::fail)?;
        }
    }

    /// The bound holds at extreme parameters and is tight where the bound from `Q²` alone is
    /// not: at vb = 1e12 (a0 ≈ 1e15) it is ω ≈ 2 where that one gave 4.5e7 (some 2e7 branches
    /// at t1_max = 3 for the scan). At the paper's point (vb = 0.18, kc1_max = 15) it is 2.10
    /// against 16.5, so the scan is eight times finer there.
    #[test]
    fn the_frequency_bound_holds_and_stays_small_at_extreme_parameters() {
        for p in extreme_points() {
            for kc1_max in [1.0, 20.0, 1e6] {
                let w_hi = no_gain_in_the_box_above_the_bound(&p, kc1_max)
                    .unwrap_or_else(|e| panic!("{p:?}, kc1_max {kc1_max}: {e}"));
                if kc1_max == 20.0 && p.vb == 1e12 && p.sigma1 == Params::paper().sigma1 {
                    assert!(w_hi < 10.0, "{w_hi}");
                }
            }
        }
    }

    /// The pole is the positive root of `x² − Bx − a0²` to rounding where `−B ≫ a0` (the
    /// textbook root formula gave 0 at vb = 1e12 and lost six digits at σ0 = 1e5).
    #[test]
    fn the_pole_is_a_root_of_the_denominator_to_rounding() {
        for p in extreme_points() {
            let c = Linearization::new(&p).unwrap().coefficients();
            let x = pole_x(c.a0, c.alpha1, c.alpha2);
            let b = c.alpha1 - c.a0 * c.alpha2;
            assert!(x > 0.0, "{p:?}: {x}");
            // the residual against the size of the terms, with the product taken exactly
            let scale = x * x + (b * x).abs() + c.a0 * c.a0;
            let bx = b * x;
            let bx_err = b.mul_add(x, -bx);
            let res = (x * x - bx - c.a0 * c.a0) - bx_err;
            assert!(
                res.abs() <= 1e-14 * scale,
                "{p:?}: x_p = {x}, residual {res:e} of {scale:e}"
            );
        }
    }

    /// At extreme parameters the scan has few branches (some 2e7 at vb = 1e12 and 4e6 at
    /// σ1 = 1e12 with the bound from `Q²` alone: hours of scanning for one job).
    #[test]
    fn extreme_parameters_have_few_branches_to_scan() {
        let opts = HopfCurveOptions::default();
        for p in &extreme_points()[1..8] {
            let c = Linearization::new(p).unwrap().coefficients();
            let w_hi = omega_upper_bound(c.a0, c.alpha1, c.alpha2, c.b0 * opts.kc1_max);
            let branches = (w_hi * opts.t1_max / (2.0 * std::f64::consts::PI)).floor();
            assert!(branches < 1e3, "{p:?}: {branches} branches");
        }
    }
}
