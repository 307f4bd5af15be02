//! A zero of a continuous function on a bracket by the ITP method (Interpolate, Truncate,
//! Project: Oliveira & Takahashi, *ACM Trans. Math. Softw.* 47, 2020): the regula falsi point,
//! moved toward the midpoint by a truncation `κ₁ w^κ₂` and projected into a ball around the
//! midpoint whose radius shrinks so that the bracket never needs more than a few evaluations
//! beyond bisection's count, whatever the function (a multiple zero, a flat stretch), while
//! on a simple zero of a smooth function it converges superlinearly (order up to
//! `κ₂ = 2`, here about 1.6). On the dense-output polynomials the zero is bracketed to 1e-14
//! with about 10 evaluations instead of bisection's 45–50.
//!
//! Used where the dense output of a step is searched for a sign change: the kinks of the
//! right-hand side that Radau steps land on, and the extrema and crossings of the on-line
//! summaries of `model`.

/// Evaluations allowed beyond bisection's count (the method's `n₀`): room for regula falsi
/// steps that do not halve the bracket before the superlinear phase.
pub const ITP_SLACK: i32 = 4;

/// A zero of `f` in `[a, b]`, given `fa = f(a)` and `fb = f(b)` of opposite signs (neither 0),
/// as the bracket `(lo, hi)` around it: `f(lo)` has the sign of `fa`, `f(hi)` is 0 or has the
/// sign of `fb`, and `hi − lo ≤ width` (or no float lies strictly between the ends), after at
/// most [`ITP_SLACK`] evaluations more than bisection would need. `f` returning `None` stops the
/// search (the caller's reason to give up) and is passed on.
pub fn itp(
    mut f: impl FnMut(f64) -> Option<f64>,
    (mut lo, mut f_lo): (f64, f64),
    (mut hi, mut f_hi): (f64, f64),
    width: f64,
) -> Option<(f64, f64)> {
    let positive_lo = f_lo > 0.0;
    let eps = 0.5 * width;
    let w0 = hi - lo;
    // (a NaN width or bracket: nothing to search)
    if w0.partial_cmp(&width) != Some(std::cmp::Ordering::Greater) {
        return Some((lo, hi));
    }
    // bisection's count for the half-width eps, plus the slack N0
    let n_max = (w0 / width).log2().ceil().max(0.0) as i32 + ITP_SLACK;
    let kappa1 = 0.2 / w0;
    for j in 0.. {
        let w = hi - lo;
        if w <= width {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        // interpolation: the regula falsi point; truncation toward the midpoint
        let falsi = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let toward = (mid - falsi).signum();
        let delta = kappa1 * w * w;
        let trunc = if delta <= (mid - falsi).abs() {
            falsi + toward * delta
        } else {
            mid
        };
        // projection onto the ball around the midpoint that keeps the worst case
        let radius = (eps * 2f64.powi(n_max - j) - 0.5 * w).max(0.0);
        let mut m = if (trunc - mid).abs() <= radius {
            trunc
        } else {
            mid - toward * radius
        };
        if !(m > lo && m < hi) {
            m = mid;
        }
        let fm = f(m)?;
        if fm == 0.0 {
            return Some((lo, m));
        }
        if (fm > 0.0) == positive_lo {
            lo = m;
            f_lo = fm;
        } else {
            hi = m;
            f_hi = fm;
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bisection_evals(mut lo: f64, mut hi: f64, width: f64, f: impl Fn(f64) -> f64) -> usize {
        let (mut n, flo) = (0, f(lo));
        while hi - lo > width {
            let m = 0.5 * (lo + hi);
            n += 1;
            if (f(m) > 0.0) == (flo > 0.0) {
                lo = m
            } else {
                hi = m
            }
        }
        n
    }

    #[test]
    fn brackets_the_zero_of_smooth_functions_in_a_few_evaluations() {
        // (function, bracket start, bracket end, zero): polynomials of the dense-output
        // kind, a triple zero, and functions on which regula falsi keeps one end fixed
        type Case = (fn(f64) -> f64, f64, f64, f64);
        let cases: [Case; 5] = [
            (|x| x * x - 2.0, 0.0, 2.0, 2f64.sqrt()),
            (|x| (x - 0.3) * (1.0 + 5.0 * x * x * x), 0.0, 1.0, 0.3),
            (|x| x.exp() - 10.0, 0.0, 5.0, 10f64.ln()),
            (|x| (x - 0.7).powi(3), 0.0, 1.0, 0.7),
            (|x| x.powi(10) - 0.5, 0.0, 1.0, 0.933_032_991_536_807_4),
        ];
        for (k, (f, a, b, zero)) in cases.into_iter().enumerate() {
            let mut evals = 0;
            let (lo, hi) = itp(
                |x| {
                    evals += 1;
                    Some(f(x))
                },
                (a, f(a)),
                (b, f(b)),
                1e-14,
            )
            .unwrap();
            assert!(
                hi - lo <= 1e-14 || f(hi) == 0.0,
                "case {k}: bracket {lo}..{hi}"
            );
            assert!(
                lo <= zero + 1e-14 && zero - 1e-14 <= hi,
                "case {k}: {lo}..{hi}"
            );
            assert!(
                (f(lo) > 0.0) == (f(a) > 0.0),
                "case {k}: low end changed side"
            );
            assert!(f(hi) == 0.0 || (f(hi) > 0.0) == (f(b) > 0.0), "case {k}");
            let bisect = bisection_evals(a, b, 1e-14, f);
            // the triple zero: never more than the slack beyond bisection
            let bound = if k == 3 {
                bisect + ITP_SLACK as usize
            } else {
                bisect / 2
            };
            assert!(
                evals <= bound,
                "case {k}: {evals} evaluations, bisection {bisect}"
            );
        }
    }

    #[test]
    fn gives_up_when_the_function_does() {
        let mut calls = 0;
        let none = itp(
            |_| {
                calls += 1;
                None
            },
            (0.0, -1.0),
            (1.0, 1.0),
            1e-14,
        );
        assert_eq!((none, calls), (None, 1));
    }

    #[test]
    fn an_exact_zero_ends_the_search_as_the_upper_end() {
        let (lo, hi) = itp(|x| Some(x - 0.5), (0.0, -0.5), (1.0, 0.5), 1e-14).unwrap();
        assert_eq!(hi, 0.5);
        assert!(lo < 0.5);
    }
}
