//! The on-line steady-state summary over an analysis window (extremes, period, sticking,
//! decay), accumulated step by step from the dense output.

use integrator::StepView;
use integrator::root::itp;

/// Steady-state summary over an analysis window `[a, b]`.
///
/// Extremes are exact up to the dense output: interior extrema of `x` and `u` are located as
/// sign changes of the dense derivative and bracketed to about 1e-15 of the step by the ITP
/// method ([`integrator::root::itp`]). The stick fraction is the measure of
/// `{|vr| ≤ stick_tol}`: on 8 sub-intervals per step, the part of a sub-interval up to the
/// band's edge where `|vr| − stick_tol` changes sign across it (the edge bracketed by ITP),
/// else the whole sub-interval if its midpoint lies in the band; the mean of `x` integrates
/// the dense polynomials exactly.
///
/// `period`: upward crossings of `x` through its window mean `m` are detected on line against
/// the running mean `m(t)` of `x` over `[a, t]` and moved to the final mean along the cubic
/// Taylor model of the dense output there, `t_c += d` with `x'd + x''d²/2 + x'''d³/6 =
/// m − m(t_c)` (Newton from the linear shift; the linear shift itself where that fails, none
/// where the slope is not positive; on a settled cycle whose first counted crossing lay 0.19
/// time units from the final mean's, the period was 2e-3 off with the linear shift, 7e-5 with
/// the cubic). A crossing where the running mean was still far from the final one, `|m − m(t_c)| > amplitude / 10` (at the start of the window the running mean
/// follows `x` itself), is not a crossing of `m` and is dropped, as is one whose corrected time
/// leaves the window (with a small slope there the Newton step would throw it anywhere; the
/// last crossings moved past the window's end are just not counted); the
/// period is (last − first)/(n − 1) over the n ≥ 2 crossings after the last dropped one (so
/// that no interval is missing from the count), `None` with fewer or when the amplitude is
/// below `1e-6 max(1, |x_s|)`.
///
/// `decayed` (a heuristic for "decays to the sliding equilibrium `x_s`", not a proof): with `D_1, D_2, D_3` the largest
/// `|x − x_s|` on the three thirds of the window, the motion has decayed if it never sticks
/// and either `D_3 ≤ 1e-6 max(1, |x_s|)`, or `D_1 > D_2 > D_3` and the envelope extrapolates to
/// zero: Aitken's limit `(D_1 D_3 − D_2²)/(D_1 + D_3 − 2 D_2)` of the geometric sequence is
/// below `0.05 D_3` (a motion settling onto a limit cycle of amplitude `A > 0` extrapolates to
/// `A`, not to 0). A denominator ≤ 0 (decrements not shrinking: faster than geometric, or a
/// near-constant envelope with rounding noise) counts as decayed only if `D_3 < D_1 / 2`, and
/// an envelope that shrinks by less than 10 % over the window (`D_3 ≥ 0.9 D_1`) never does.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// (max x − min x)/2.
    pub amplitude: f64,
    /// max x.
    pub x_max: f64,
    /// min x.
    pub x_min: f64,
    /// max u.
    pub u_max: f64,
    /// min u.
    pub u_min: f64,
    /// Mean time between upward crossings of x through its window mean; `None` if not oscillating.
    pub period: Option<f64>,
    /// Whether vr = vb − u reached 0 within `stick_tol` (at a sample, at an extremum of u, or
    /// by changing sign between samples).
    pub stick: bool,
    /// Share of the window with |vr| ≤ stick_tol.
    pub stick_fraction: f64,
    /// The envelope heuristic of the type docs says the motion decays to the sliding
    /// equilibrium.
    pub decayed: bool,
}

/// On-line summary over a window `[a, b]`.
pub(super) struct Accumulator {
    a: f64,
    b: f64,
    vb: f64,
    stick_tol: f64,
    x_s: f64,
    x_max: f64,
    x_min: f64,
    u_max: f64,
    u_min: f64,
    stick: bool,
    stick_time: f64,
    integral: f64,
    elapsed: f64,
    /// (crossing time, running mean then, Taylor coefficients x', x''/2, x'''/6 there)
    crossings: Vec<(f64, f64, [f64; 3])>,
    dev: [f64; 3],
    seen: bool,
    /// Whether the last sample of x was below the running mean (`None` before the first).
    below: Option<bool>,
}

pub(super) const MAX_CROSSINGS: usize = 1 << 20;

impl Accumulator {
    pub(super) fn new(a: f64, b: f64, vb: f64, stick_tol: f64, x_s: f64) -> Self {
        Self {
            a,
            b,
            vb,
            stick_tol,
            x_s,
            x_max: f64::NEG_INFINITY,
            x_min: f64::INFINITY,
            u_max: f64::NEG_INFINITY,
            u_min: f64::INFINITY,
            stick: false,
            stick_time: 0.0,
            integral: 0.0,
            elapsed: 0.0,
            crossings: Vec::new(),
            dev: [0.0; 3],
            seen: false,
            below: None,
        }
    }

    /// The belt velocity of the schedule stage the next steps belong to: `vr = vb − u` and so
    /// the stick tests use the vb in force at each time.
    pub(super) fn set_vb(&mut self, vb: f64) {
        self.vb = vb;
    }

    pub(super) fn third(&self, s: f64) -> usize {
        (((s - self.a) / (self.b - self.a) * 3.0).floor().max(0.0) as usize).min(2)
    }

    pub(super) fn note_x(&mut self, s: f64, x: f64) {
        self.x_max = self.x_max.max(x);
        self.x_min = self.x_min.min(x);
        let k = self.third(s);
        self.dev[k] = self.dev[k].max((x - self.x_s).abs());
    }

    pub(super) fn note_u(&mut self, u: f64) {
        self.u_max = self.u_max.max(u);
        self.u_min = self.u_min.min(u);
        if (self.vb - u).abs() <= self.stick_tol {
            self.stick = true;
        }
    }

    /// Whether the panel loop of [`Self::observe`] can change anything on a step with the
    /// monomial coefficients `px`, `pu` (θ ∈ [0, 1]) and running mean `m`. It cannot when, by
    /// the bound `|p(θ) − a0| ≤ Σ_{k≥1} |a_k|` (with a rounding margin): `|vr|` stays above
    /// the stick tolerance (no stick time, no sign change of `vr`), `u` stays inside the
    /// extrema seen so far, and `x` stays on one side of `m` without an upward crossing at
    /// the first panel end. Most steps of a long run are of this kind.
    pub(super) fn panels_needed<const N: usize>(
        &self,
        px: &[f64; N],
        pu: &[f64; N],
        m: f64,
    ) -> bool {
        let (rx, ru) = (abs_sum(px), abs_sum(pu));
        let ex = 1e-12 * (px[0].abs() + rx + m.abs());
        let eu = 1e-12 * (pu[0].abs() + ru + self.vb.abs());
        let (u_lo, u_hi) = (pu[0] - ru - eu, pu[0] + ru + eu);
        let no_stick = u_hi < self.vb - self.stick_tol || u_lo > self.vb + self.stick_tol;
        let u_inside = u_lo >= self.u_min && u_hi <= self.u_max;
        let x_below = px[0] + rx + ex < m;
        let x_above = px[0] - rx - ex > m;
        let x_quiet = x_below || (x_above && self.below != Some(true));
        !(no_stick && u_inside && x_quiet)
    }

    pub(super) fn observe(&mut self, step: &StepView) {
        let (px, pu) = (step.poly(0), step.poly(1));
        if px[5..].iter().chain(&pu[5..]).all(|&a| a == 0.0) {
            // quartic dense output (Dormand–Prince, Rodas4): the same arithmetic on five
            // coefficients as before DOP853's degree 7 came
            let q = |p: &Poly| -> [f64; 5] { std::array::from_fn(|k| p[k]) };
            self.observe_poly(step.t_prev, step.t, &q(&px), &q(&pu));
        } else {
            self.observe_poly(step.t_prev, step.t, &px, &pu);
        }
    }

    /// [`Self::observe`] with the monomial coefficients of x and u on the step
    /// `[t_prev, t]` (in θ = (s − t_prev)/(t − t_prev) ∈ [0, 1]).
    pub(super) fn observe_poly<const N: usize>(
        &mut self,
        t_prev: f64,
        t: f64,
        px: &[f64; N],
        pu: &[f64; N],
    ) {
        let lo = t_prev.max(self.a);
        let hi = t.min(self.b);
        if hi <= lo && !(hi == lo && lo == self.a && !self.seen) {
            return;
        }
        self.seen = true;
        let h = t - t_prev;
        let at = |s: f64| (s - t_prev) / h;
        let (th_lo, th_hi) = (at(lo), at(hi));
        // endpoints and interior extrema of x (where x' changes sign) and u (where u' does)
        for (s, th) in [(lo, th_lo), (hi, th_hi)] {
            self.note_x(s, horner(px, th));
            self.note_u(horner(pu, th));
        }
        if let Some(th) = slope_root(px, th_lo, th_hi) {
            self.note_x(t_prev + th * h, horner(px, th));
        }
        if let Some(th) = slope_root(pu, th_lo, th_hi) {
            self.note_u(horner(pu, th));
        }
        if hi <= lo {
            return;
        }
        // stick fraction (8 panels, edges of the band located), mean crossings on the panel ends
        const N: usize = 8;
        let w = (th_hi - th_lo) / N as f64;
        let m = if self.elapsed > 0.0 {
            self.integral / self.elapsed
        } else {
            horner(px, th_lo)
        };
        if !self.panels_needed(px, pu, m) {
            // nothing in the panel loop below can happen on this step; only the side of the
            // mean is carried on (the same on every panel end)
            self.below = Some(px[0] + abs_sum(px) < m);
            self.integral += h * (antiderivative(px, th_hi) - antiderivative(px, th_lo));
            self.elapsed += hi - lo;
            return;
        }
        let mut prev_th = th_lo;
        let mut prev_vr = self.vb - horner(pu, th_lo);
        // g ≥ 0 on the stick set {|vr| ≤ stick_tol}
        let (vb, stick_tol) = (self.vb, self.stick_tol);
        let g = |th: f64| stick_tol - (vb - horner(pu, th)).abs();
        let mut g_prev = g(th_lo);
        for q in 0..N {
            let th_mid = th_lo + (q as f64 + 0.5) * w;
            let th_end = th_lo + (q + 1) as f64 * w;
            let u_mid = horner(pu, th_mid);
            let g_end = g(th_end);
            let inside = |v: f64| v >= 0.0;
            if inside(g_prev) != inside(g_end) {
                // a panel the boundary of the stick set crosses: the part inside, to the zero
                // of g bracketed by ITP (the midpoint rule would count all or nothing)
                let (a, b) = (prev_th, th_end);
                let f = |th: f64| Some(g(th));
                let root = if g_prev == 0.0 {
                    a
                } else if g_end == 0.0 {
                    b
                } else {
                    let (l, r) = itp(f, (a, g_prev), (b, g_end), w * STICK_EDGE_WIDTH)
                        .unwrap_or((th_mid, th_mid));
                    0.5 * (l + r)
                };
                let part = if inside(g_prev) { root - a } else { b - root };
                self.stick_time += part * h;
            } else if (vb - u_mid).abs() <= stick_tol {
                self.stick_time += w * h;
            }
            g_prev = g_end;
            self.note_u(u_mid);
            // vr changing sign between samples has passed through 0: that is sticking too
            let vr_end = self.vb - horner(pu, th_end);
            if (prev_vr > 0.0 && vr_end < 0.0) || (prev_vr < 0.0 && vr_end > 0.0) {
                self.stick = true;
            }
            prev_vr = vr_end;
            // upward crossing of the running mean: the side of the mean is remembered from
            // sample to sample, so a drift of the mean between steps cannot hide a crossing
            let below = horner(px, th_end) < m;
            if self.below == Some(true) && !below && self.crossings.len() < MAX_CROSSINGS {
                let mut l = prev_th;
                if horner(px, l) >= m {
                    l = th_lo;
                }
                let th = match (horner(px, l) - m, horner(px, th_end) - m) {
                    // x − m rises from below the mean to 0 exactly at the panel end
                    (_, 0.0) => th_end,
                    (fl, fr) if fl < 0.0 => {
                        let width = (th_end - l) * ROOT_WIDTH;
                        let f = |th| Some(horner(px, th) - m);
                        let (l, r) = itp(f, (l, fl), (th_end, fr), width).unwrap_or((l, th_end));
                        0.5 * (l + r)
                    }
                    // x at the step start already on or above the mean (the mean moved
                    // since the last sample below it): the crossing is no later than there
                    _ => l,
                };
                self.crossings
                    .push((t_prev + th * h, m, taylor3(px, th, h)));
            }
            self.below = Some(below);
            prev_th = th_end;
        }
        self.integral += h * (antiderivative(px, th_hi) - antiderivative(px, th_lo));
        self.elapsed += hi - lo;
    }

    pub(super) fn finish(&self) -> Summary {
        let amplitude = (self.x_max - self.x_min) / 2.0;
        let floor = 1e-6 * self.x_s.abs().max(1.0);
        let mean = if self.elapsed > 0.0 {
            self.integral / self.elapsed
        } else {
            f64::NAN
        };
        // each crossing moved to the final mean (None where it is dropped), and whether it
        // was moved past the window's end
        let mut corrected: Vec<(Option<f64>, bool)> = self
            .crossings
            .iter()
            .map(|&(tc, m, c)| {
                // the cubic model's shift, else (its Newton failed) the linear one, else none
                let shift = cubic_shift(c, mean - m)
                    .or((c[0] > 0.0).then(|| (mean - m) / c[0]))
                    .unwrap_or(0.0);
                let t = tc + shift;
                let kept = (mean - m).abs() <= 0.1 * amplitude && (self.a..=self.b).contains(&t);
                (kept.then_some(t), t > self.b)
            })
            .collect();
        // the last crossings, moved past the window's end, are not counted: they leave no
        // interval out (one moved past it between kept ones would, and breaks the run)
        while corrected.last().is_some_and(|&(_, past_end)| past_end) {
            corrected.pop();
        }
        let corrected: Vec<Option<f64>> = corrected.into_iter().map(|(t, _)| t).collect();
        // the period from the unbroken run of crossings after the last dropped one: a
        // crossing dropped between kept ones would make (last − first)/(n − 1) count one
        // interval too few
        let run_start = corrected
            .iter()
            .rposition(Option::is_none)
            .map_or(0, |i| i + 1);
        let run: Vec<f64> = corrected[run_start..].iter().flatten().copied().collect();
        let period = if run.len() >= 2 && amplitude > floor {
            let n = run.len();
            Some((run[n - 1] - run[0]) / (n - 1) as f64)
        } else {
            None
        };
        let decayed = !self.stick && envelope_decays(self.dev, floor);
        Summary {
            amplitude,
            x_max: self.x_max,
            x_min: self.x_min,
            u_max: self.u_max,
            u_min: self.u_min,
            period,
            stick: self.stick,
            stick_fraction: if self.elapsed > 0.0 {
                self.stick_time / self.elapsed
            } else {
                f64::NAN
            },
            decayed,
        }
    }
}

/// Monomial coefficients `p0..p7` of a step's dense output in `θ ∈ [0, 1]` (degree 4 for
/// Dormand–Prince and Rodas4, 7 for DOP853).
pub(super) type Poly = [f64; 8];

/// `Σ_{k≥1} |a_k|`: a bound of `|p(θ) − a0|` on `θ ∈ [0, 1]`.
pub(super) fn abs_sum<const N: usize>(p: &[f64; N]) -> f64 {
    p[1..].iter().map(|a| a.abs()).sum()
}

/// `p(θ) = p0 + p1 θ + … + p_{N−1} θ^{N−1}`.
#[inline]
pub(super) fn horner<const N: usize>(p: &[f64; N], th: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &c| acc * th + c)
}

/// `p'(θ)`.
#[inline]
pub(super) fn horner_slope<const N: usize>(p: &[f64; N], th: f64) -> f64 {
    (1..N).rev().fold(0.0, |acc, k| acc * th + k as f64 * p[k])
}

/// The Taylor coefficients `[x', x''/2, x'''/6]` in time units of the step polynomial `p(θ)`
/// at `θ`, on a step of length `h`.
fn taylor3<const N: usize>(p: &[f64; N], th: f64, h: f64) -> [f64; 3] {
    // repeated synthetic division by (θ' − θ): q becomes the coefficients of p(θ + d) in d,
    // of which the first four are needed
    let mut q = *p;
    for k in 0..N.min(4) {
        for j in (k + 1..N).rev() {
            q[j - 1] += th * q[j];
        }
    }
    let c = |k: usize| if k < N { q[k] } else { 0.0 };
    [c(1) / h, c(2) / (h * h), c(3) / (h * h * h)]
}

/// The time shift `d` that moves an upward crossing of the running mean to the final mean,
/// `c₁ d + c₂ d² + c₃ d³ = δ` (the crossing's cubic Taylor model, `c` from [`taylor3`]), by
/// Newton from the linear shift `δ / c₁`; `None` where the slope is not positive, the cubic
/// is not increasing at a Newton iterate or Newton does not converge.
fn cubic_shift(c: [f64; 3], delta: f64) -> Option<f64> {
    let [c1, c2, c3] = c;
    if c1.is_nan() || c1 <= 0.0 {
        return None;
    }
    let mut d = delta / c1;
    for _ in 0..20 {
        let f = d * (c1 + d * (c2 + d * c3)) - delta;
        let fp = c1 + d * (2.0 * c2 + 3.0 * c3 * d);
        if fp.is_nan() || fp <= 0.0 {
            return None;
        }
        let step = f / fp;
        d -= step;
        if step.abs() <= 1e-14 * (d.abs() + delta.abs() / c1) {
            return d.is_finite().then_some(d);
        }
    }
    None
}

/// `∫_0^θ p`.
#[inline]
pub(super) fn antiderivative<const N: usize>(p: &[f64; N], th: f64) -> f64 {
    (0..N)
        .rev()
        .fold(0.0, |acc, k| acc * th + p[k] / (k + 1) as f64)
        * th
}

/// A root of `p'` in `[lo, hi]` where it changes sign: the midpoint of its bracket by
/// [`integrator::root::itp`].
pub(super) fn slope_root<const N: usize>(p: &[f64; N], lo: f64, hi: f64) -> Option<f64> {
    let (fl, fh) = (horner_slope(p, lo), horner_slope(p, hi));
    if hi <= lo || fl == 0.0 || fl.signum() == fh.signum() {
        return None;
    }
    let (l, r) = itp(
        |th| Some(horner_slope(p, th)),
        (lo, fl),
        (hi, fh),
        (hi - lo) * ROOT_WIDTH,
    )?;
    Some(0.5 * (l + r))
}

/// Relative width to which the roots on a step are bracketed (what 50 bisections give).
const ROOT_WIDTH: f64 = 1.0 / (1u64 << 50) as f64;

/// Relative width to which an edge of the stick band is bracketed in its panel (what 30
/// bisections give): the stick time to 1e-9 of a panel per edge.
const STICK_EDGE_WIDTH: f64 = 1.0 / (1u64 << 30) as f64;

pub(super) fn empty_summary() -> Summary {
    Summary {
        amplitude: f64::NAN,
        x_max: f64::NAN,
        x_min: f64::NAN,
        u_max: f64::NAN,
        u_min: f64::NAN,
        period: None,
        stick: false,
        stick_fraction: f64::NAN,
        decayed: false,
    }
}

/// Whether the envelope maxima `d = [D_1, D_2, D_3]` of the three thirds of the analysis
/// window show convergence to the equilibrium (see [`Summary::decayed`]).
pub(super) fn envelope_decays(d: [f64; 3], floor: f64) -> bool {
    let [d1, d2, d3] = d;
    if d3 <= floor {
        return true;
    }
    // an envelope that shrinks by less than 10 % over the window cannot be extrapolated
    // reliably (Aitken's denominator is then rounding noise): not decayed
    if !(d1 > d2 && d2 > d3 && d3 < 0.9 * d1) {
        return false;
    }
    let den = d1 + d3 - 2.0 * d2;
    if den <= 0.0 {
        return d3 < 0.5 * d1;
    }
    (d1 * d3 - d2 * d2) / den < 0.05 * d3
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x with the monomial coefficients `x` on `[t_prev, t]`, u = 0 (far from vb = 10: no
    /// sticking anywhere).
    fn step(acc: &mut Accumulator, t_prev: f64, t: f64, x: [f64; 3]) {
        acc.observe_poly(t_prev, t, &x, &[0.0; 3]);
    }

    fn accumulator() -> Accumulator {
        Accumulator::new(0.0, 10.0, 10.0, 1e-6, 0.0)
    }

    /// The stick fraction is the exact measure of `{|vb − u| ≤ stick_tol}` where the band's
    /// edges fall inside the panels (the midpoint rule alone is off by up to a panel per
    /// edge: 0.125 instead of 0.2 in the first case): a linear and a quadratic u on one step.
    #[test]
    fn the_stick_fraction_measures_the_band_to_its_edges() {
        let (vb, tol) = (0.5, 0.01);
        for (c, len) in [(0.3, 1.0), (0.7, 3.0), (0.123, 0.5)] {
            let mut acc = Accumulator::new(0.0, len, vb, tol, 0.0);
            // u = vb + (θ − c)·0.1 on one step of length `len`: |vr| ≤ tol for
            // |θ − c| ≤ 0.1, i.e. a share 0.2 of the step (c ± 0.1 inside [0, 1])
            let pu = [vb - 0.1 * c, 0.1, 0.0];
            acc.observe_poly(0.0, len, &[0.0, 1.0, 0.0], &pu);
            let share = acc.stick_time / acc.elapsed;
            assert!((share - 0.2).abs() < 1e-9, "c = {c}: {share}");
            // a quadratic through the band: u = vb − tol + 0.2 (θ − c)²
            let mut acc = Accumulator::new(0.0, len, vb, tol, 0.0);
            let pu = [vb - tol + 0.2 * c * c, -0.4 * c, 0.2];
            acc.observe_poly(0.0, len, &[0.0, 1.0, 0.0], &pu);
            // inside where 0.2 (θ − c)² ≤ 2 tol: |θ − c| ≤ √0.1 (clipped to [0, 1])
            let r = 0.1f64.sqrt();
            let exact = ((c + r).min(1.0) - (c - r).max(0.0)).max(0.0);
            let share = acc.stick_time / acc.elapsed;
            assert!(
                (share - exact).abs() < 1e-9,
                "c = {c}: {share} against {exact}"
            );
        }
    }

    #[test]
    fn an_upward_crossing_inside_a_step_is_located_on_its_polynomial() {
        let mut acc = accumulator();
        // x = −θ on [0, 1]: below its starting value (the mean there) from the first panel
        step(&mut acc, 0.0, 1.0, [0.0, -1.0, 0.0]);
        assert!(acc.crossings.is_empty());
        assert_eq!(acc.below, Some(true));
        // running mean −1/2; x = −1 + 2θ on [1, 2] meets it at θ = 1/4
        step(&mut acc, 1.0, 2.0, [-1.0, 2.0, 0.0]);
        assert_eq!(acc.crossings.len(), 1);
        let (t, m, c) = acc.crossings[0];
        assert!((t - 1.25).abs() < 1e-13, "{t}");
        assert_eq!(m, -0.5);
        assert!((c[0] - 2.0).abs() < 1e-12 && c[1] == 0.0, "{c:?}");
    }

    /// A crossing dropped between kept ones (the running mean was still off there) must not
    /// shorten the count of intervals: the period is taken over the crossings after it. On a
    /// motion with three crossings per cycle, 12.30, 17.39 and 13.86 apart (t1 = 2.5, kc1 = 2,
    /// vb = 0.02), a dropped second crossing gave 15.20, 14.35 over the crossings after it.
    #[test]
    fn a_crossing_dropped_between_kept_ones_does_not_stretch_the_period() {
        let mut acc = accumulator();
        // window mean 0 and amplitude 1
        (acc.x_max, acc.x_min, acc.integral, acc.elapsed) = (1.0, -1.0, 0.0, 10.0);
        // crossings every 1.0 from t = 1; the one at t = 2 was found against a running mean
        // of 0.5, more than a tenth of the amplitude from the final 0: dropped
        let c = [1.0, 0.0, 0.0];
        acc.crossings = vec![
            (1.0, 0.0, c),
            (2.0, 0.5, c),
            (3.0, 0.0, c),
            (4.0, 0.0, c),
            (5.0, 0.0, c),
        ];
        let period = acc
            .finish()
            .period
            .expect("three crossings after the dropped one");
        assert!((period - 1.0).abs() < 1e-15, "{period}");
        // a dropped last crossing leaves nothing after it: no period
        acc.crossings.push((6.0, 0.5, c));
        assert_eq!(acc.finish().period, None);
        // with none dropped, all crossings count: (5 − 1)/4, the one at 2 kept (moved to 1.95)
        acc.crossings.pop();
        acc.crossings[1].1 = 0.05;
        let period = acc.finish().period.expect("five crossings");
        assert!((period - 1.0).abs() < 1e-15, "{period}");
        // a last crossing moved past the window's end (t = 10) is not counted, and leaves the
        // run before it whole; one moved past it between kept ones breaks the run
        acc.crossings.push((9.98, -0.05, c));
        let period = acc
            .finish()
            .period
            .expect("the last one past the end is left out");
        assert!((period - 1.0).abs() < 1e-15, "{period}");
        acc.crossings.insert(3, (3.5, -0.08, [0.01, 0.0, 0.0]));
        let period = acc.finish().period.expect("two crossings after the break");
        assert!((period - 1.0).abs() < 1e-15, "{period}");
        assert_eq!(acc.crossings.len(), 7);
    }

    /// The Taylor coefficients of a step polynomial against its derivatives in closed form:
    /// p(θ) = 1 + 2θ − 3θ² + 4θ³ + 5θ⁴ on a step of h = 0.5, at θ = 0.3.
    #[test]
    fn taylor_coefficients_are_the_scaled_derivatives() {
        let p = [1.0, 2.0, -3.0, 4.0, 5.0];
        let (th, h): (f64, f64) = (0.3, 0.5);
        let d1 = 2.0 - 6.0 * th + 12.0 * th * th + 20.0 * th.powi(3);
        let d2 = -6.0 + 24.0 * th + 60.0 * th * th;
        let d3 = 24.0 + 120.0 * th;
        let c = taylor3(&p, th, h);
        let want = [d1 / h, d2 / 2.0 / (h * h), d3 / 6.0 / h.powi(3)];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-12 * b.abs(), "{c:?} against {want:?}");
        }
        // a quadratic has no cubic term
        assert_eq!(taylor3(&[0.0, 1.0, 1.0], 0.5, 1.0)[2], 0.0);
    }

    /// The shift solves the cubic model; a falling or flat crossing has none.
    #[test]
    fn the_cubic_shift_solves_the_taylor_model() {
        let c = [0.8, -0.4, -0.15];
        for delta in [-0.1, -0.01, 0.0, 0.02, 0.12] {
            let d = cubic_shift(c, delta).expect("an increasing cubic near 0");
            let f = d * (c[0] + d * (c[1] + d * c[2]));
            assert!((f - delta).abs() < 1e-15, "{delta}: {d} gives {f}");
        }
        assert_eq!(cubic_shift([0.0, 1.0, 0.0], 0.1), None);
        assert_eq!(cubic_shift([-1.0, 0.0, 0.0], 0.1), None);
        // x rises from the crossing to a maximum below the level: no crossing of it
        assert_eq!(cubic_shift([1.0, -1.0, 0.0], 0.3), None);
    }

    /// A crossing found against a running mean 0.08 below the final one, on x = sin(t − 1)
    /// (amplitude 1): the cubic model moves it to asin(0.08) to 3e-8 (its error is d⁵/120),
    /// where the linear step alone is 8.5e-5 short.
    #[test]
    fn a_crossing_is_moved_to_the_final_mean_along_its_cubic_model() {
        let mut acc = accumulator();
        (acc.x_max, acc.x_min, acc.integral, acc.elapsed) = (1.0, -1.0, 0.8, 10.0);
        // Taylor coefficients of sin at its upward zero: 1, 0, −1/6
        let c = [1.0, 0.0, -1.0 / 6.0];
        let two_pi = 2.0 * std::f64::consts::PI;
        // the second crossing was found against the final mean itself
        acc.crossings = vec![(1.0, 0.0, c), (1.0 + two_pi + 0.08f64.asin(), 0.08, c)];
        let period = acc.finish().period.expect("two crossings");
        assert!((period - two_pi).abs() < 1e-7, "{period}");
        let linear = two_pi + 0.08f64.asin() - 0.08;
        assert!((linear - two_pi).abs() > 8e-5);
    }

    #[test]
    fn a_mean_that_fell_past_x_between_steps_gives_the_crossing_at_the_step_start() {
        let mut acc = accumulator();
        step(&mut acc, 0.0, 1.0, [0.0, 0.0, 0.0]);
        assert_eq!(acc.below, Some(false));
        // a deep dip below the mean 0, ending at x = −0.1: below at every panel end
        step(&mut acc, 1.0, 2.0, [0.0, -12.0, 11.9]);
        assert!(acc.crossings.is_empty());
        assert_eq!(acc.below, Some(true));
        let m = (-6.0 + 11.9 / 3.0) / 2.0;
        assert!((acc.integral / acc.elapsed - m).abs() < 1e-14);
        // the dip pulled the mean to m ≈ −1.02, below where x continues (−0.1 rising): x
        // was last seen below the old mean and starts this step above the new one
        step(&mut acc, 2.0, 3.0, [-0.1, 0.1, 0.0]);
        assert_eq!(acc.crossings.len(), 1);
        let (t, m_then, c) = acc.crossings[0];
        assert_eq!(t, 2.0);
        assert!((m_then - m).abs() < 1e-14);
        assert!((c[0] - 0.1).abs() < 1e-14, "{c:?}");
        assert_eq!((c[1], c[2]), (0.0, 0.0));
        // no second crossing while x stays above
        step(&mut acc, 3.0, 4.0, [0.0, 0.1, 0.0]);
        assert_eq!(acc.crossings.len(), 1);
    }
}
