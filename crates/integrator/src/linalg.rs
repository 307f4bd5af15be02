//! LU factorisation with partial pivoting of the small dense iteration matrix
//! `I/(γh) − J` of the Rosenbrock method (d = 3 for LuGre, so no BLAS).

// Index loops over stages and components read like the tableaux they implement.
#![allow(clippy::needless_range_loop)]

/// In-place LU of the row-major `n × n` matrix `a` with row pivots `piv`.
/// Returns `false` if a pivot is zero or not finite (singular matrix).
pub(crate) fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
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
pub(crate) fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64]) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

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
            prop_assert!(lu_factor(3, &mut a, &mut piv));
            let mut x = b.clone();
            lu_solve(3, &a, &piv, &mut x);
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
        assert!(!lu_factor(2, &mut a, &mut piv));
    }
}
