//! LU factorisation with partial pivoting of the small dense iteration matrices
//! (`I/(γh) − J` of the Rosenbrock method, the real and complex blocks of Radau IIA; d = 3
//! for LuGre, so no BLAS), and explicit 3 × 3 inverses (real and complex, by the adjugate)
//! for the Radau blocks, whose solves then are nine multiply-adds.

// Index loops over stages and components read like the tableaux they implement.
#![allow(clippy::needless_range_loop)]

/// In-place LU of the row-major `n × n` matrix `a` with row pivots `piv`.
/// Returns `false` if a pivot is zero or not finite (singular matrix).
/// `N` is the dimension when known at compile time (`0`: use `n`).
#[inline]
pub(crate) fn lu_factor<const N: usize>(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    let n = if N == 0 { n } else { N };
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let inv = 1.0 / a[k * n + k];
        for i in k + 1..n {
            let l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solve `LU x = P b` in place (`b` becomes `x`), with the factors of [`lu_factor`].
/// `N` as in [`lu_factor`].
#[inline]
pub(crate) fn lu_solve<const N: usize>(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64]) {
    let n = if N == 0 { n } else { N };
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s / lu[i * n + i];
    }
}

/// The inverse of the real 3 × 3 matrix `m` (row-major) by the adjugate; `None` if the
/// determinant is not finite or below 1e-12 of Hadamard's bound `∏ ‖row_i‖` (a scale-
/// invariant test: the matrix is then numerically singular for the adjugate formula, and
/// callers fall back to LU with pivoting).
#[inline]
pub(crate) fn inverse3(m: &[f64; 9]) -> Option<[f64; 9]> {
    let c = [
        m[4] * m[8] - m[5] * m[7],
        m[5] * m[6] - m[3] * m[8],
        m[3] * m[7] - m[4] * m[6],
    ];
    let det = m[0] * c[0] + m[1] * c[1] + m[2] * c[2];
    let row = |i: usize| (m[3 * i].powi(2) + m[3 * i + 1].powi(2) + m[3 * i + 2].powi(2)).sqrt();
    if !(det.is_finite() && det.abs() > 1e-12 * row(0) * row(1) * row(2)) {
        return None;
    }
    let r = 1.0 / det;
    Some([
        c[0] * r,
        (m[2] * m[7] - m[1] * m[8]) * r,
        (m[1] * m[5] - m[2] * m[4]) * r,
        c[1] * r,
        (m[0] * m[8] - m[2] * m[6]) * r,
        (m[2] * m[3] - m[0] * m[5]) * r,
        c[2] * r,
        (m[1] * m[6] - m[0] * m[7]) * r,
        (m[0] * m[4] - m[1] * m[3]) * r,
    ])
}

/// A complex number as `(re, im)`, for [`inverse3_complex`].
type C = (f64, f64);

#[inline(always)]
fn cmul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

#[inline(always)]
fn csub(a: C, b: C) -> C {
    (a.0 - b.0, a.1 - b.1)
}

/// The inverse of the complex 3 × 3 matrix `re + i im` (row-major) by the adjugate, as
/// `(re, im)`; `None` under the conditions of [`inverse3`].
#[inline]
pub(crate) fn inverse3_complex(re: &[f64; 9], im: &[f64; 9]) -> Option<([f64; 9], [f64; 9])> {
    let m: [C; 9] = std::array::from_fn(|k| (re[k], im[k]));
    let minor = |a: usize, b: usize, c: usize, d: usize| csub(cmul(m[a], m[b]), cmul(m[c], m[d]));
    // adjugate (transposed cofactors), row-major
    let adj = [
        minor(4, 8, 5, 7),
        minor(2, 7, 1, 8),
        minor(1, 5, 2, 4),
        minor(5, 6, 3, 8),
        minor(0, 8, 2, 6),
        minor(2, 3, 0, 5),
        minor(3, 7, 4, 6),
        minor(1, 6, 0, 7),
        minor(0, 4, 1, 3),
    ];
    let det = {
        let t = [cmul(m[0], adj[0]), cmul(m[1], adj[3]), cmul(m[2], adj[6])];
        (t[0].0 + t[1].0 + t[2].0, t[0].1 + t[1].1 + t[2].1)
    };
    // Hadamard's bound as in [`inverse3`], compared in squares
    let row2 = |i: usize| {
        (0..3)
            .map(|j| m[3 * i + j].0.powi(2) + m[3 * i + j].1.powi(2))
            .sum::<f64>()
    };
    let dn2 = det.0 * det.0 + det.1 * det.1;
    if !(dn2.is_finite() && dn2 > 1e-24 * row2(0) * row2(1) * row2(2)) {
        return None;
    }
    let r = (det.0 / dn2, -det.1 / dn2);
    let mut out = ([0.0; 9], [0.0; 9]);
    for k in 0..9 {
        let v = cmul(adj[k], r);
        out.0[k] = v.0;
        out.1[k] = v.1;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// `m · inverse3(m) = I` and the complex inverse against the real 6 × 6 form
        /// `[[re, −im], [im, re]]` solved by LU.
        #[test]
        fn explicit_inverses_invert(
            re in proptest::collection::vec(-1.0..1.0f64, 9),
            im in proptest::collection::vec(-1.0..1.0f64, 9),
            shift in 0.5..50.0f64,
        ) {
            let mut a: [f64; 9] = re.clone().try_into().unwrap();
            for i in 0..3 { a[i * 3 + i] += shift; }
            let inv = inverse3(&a).unwrap();
            for i in 0..3 {
                for j in 0..3 {
                    let v: f64 = (0..3).map(|k| a[i * 3 + k] * inv[k * 3 + j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((v - want).abs() < 1e-12, "{v}");
                }
            }
            let b: [f64; 9] = im.clone().try_into().unwrap();
            let (ir, ii) = inverse3_complex(&a, &b).unwrap();
            // the real form of (a + i b) x = e_j, solved by LU, for each column j
            let mut big = vec![0.0; 36];
            for r in 0..3 {
                for q in 0..3 {
                    big[r * 6 + q] = a[r * 3 + q];
                    big[(r + 3) * 6 + q + 3] = a[r * 3 + q];
                    big[r * 6 + q + 3] = -b[r * 3 + q];
                    big[(r + 3) * 6 + q] = b[r * 3 + q];
                }
            }
            let mut piv = [0usize; 6];
            prop_assert!(lu_factor::<0>(6, &mut big, &mut piv));
            for j in 0..3 {
                let mut x = vec![0.0; 6];
                x[j] = 1.0;
                lu_solve::<0>(6, &big, &piv, &mut x);
                for r in 0..3 {
                    prop_assert!((x[r] - ir[r * 3 + j]).abs() < 1e-11);
                    prop_assert!((x[r + 3] - ii[r * 3 + j]).abs() < 1e-11);
                }
            }
        }
    }

    /// Badly scaled but well-conditioned matrices (rows of very different size, as in
    /// `γ̂/h I − J` with a stiff and a slow mode) are inverted, not reported singular.
    #[test]
    fn explicit_inverses_accept_badly_scaled_matrices() {
        for big in [1e4, 1e8, 1e12] {
            let a = [big, 1.0, 0.0, 0.5, 1.0, 0.2, 0.0, 0.1, 1e-3];
            let inv = inverse3(&a).expect("well conditioned after row scaling");
            for i in 0..3 {
                for j in 0..3 {
                    let v: f64 = (0..3).map(|k| a[i * 3 + k] * inv[k * 3 + j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((v - want).abs() < 1e-9, "big {big}: {v}");
                }
            }
            let im = [0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 2e-3];
            assert!(inverse3_complex(&a, &im).is_some(), "big {big}");
        }
    }

    #[test]
    fn explicit_inverse_reports_singular_matrices() {
        assert!(inverse3(&[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0]).is_none());
        let z = [0.0; 9];
        assert!(inverse3_complex(&[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0], &z).is_none());
    }

    proptest! {
        #[test]
        fn solves_diagonally_dominant_systems(
            m in proptest::collection::vec(-1.0..1.0f64, 9),
            b in proptest::collection::vec(-1.0..1.0f64, 3),
        ) {
            let mut a = m.clone();
            for i in 0..3 { a[i * 3 + i] += 4.0; }
            let a0 = a.clone();
            let mut piv = [0usize; 3];
            prop_assert!(lu_factor::<0>(3, &mut a, &mut piv));
            let mut x = b.clone();
            lu_solve::<0>(3, &a, &piv, &mut x);
            // the compile-time-dimension versions give the same bits
            let (mut a3, mut piv3, mut x3) = (a0.clone(), [0usize; 3], b.clone());
            prop_assert!(lu_factor::<3>(3, &mut a3, &mut piv3));
            lu_solve::<3>(3, &a3, &piv3, &mut x3);
            prop_assert_eq!(&x3, &x);
            for i in 0..3 {
                let r: f64 = (0..3).map(|j| a0[i * 3 + j] * x[j]).sum::<f64>() - b[i];
                prop_assert!(r.abs() < 1e-13);
            }
        }
    }

    #[test]
    fn singular_is_reported() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut piv = [0usize; 2];
        assert!(!lu_factor::<0>(2, &mut a, &mut piv));
    }
}
