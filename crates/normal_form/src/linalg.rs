//! Small dense complex linear algebra: LU with complete pivoting, solves and null vectors.
//!
//! The matrices are characteristic matrices of size `d` (3 for LuGre); complete pivoting makes
//! the last pivot the one that vanishes at an eigenvalue, and the pivot ratio
//! `min |u_ii| / max |u_ii|` a cheap reciprocal-condition estimate.
#![allow(clippy::needless_range_loop)] // index-heavy dense kernels read better with indices

use num_complex::Complex64;

/// `P M Q = L U` of a row-major `n × n` matrix (unit lower `L` and `U` stored in `lu`).
pub(crate) struct FullLu {
    n: usize,
    lu: Vec<Complex64>,
    /// row `i` of `PM` is row `rows[i]` of `M`
    rows: Vec<usize>,
    /// column `j` of `MQ` is column `cols[j]` of `M`
    cols: Vec<usize>,
}

impl FullLu {
    pub(crate) fn new(n: usize, m: &[Complex64]) -> Self {
        let mut lu = m.to_vec();
        let mut rows: Vec<usize> = (0..n).collect();
        let mut cols: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let (mut pi, mut pj, mut best) = (k, k, -1.0);
            for i in k..n {
                for j in k..n {
                    let v = lu[i * n + j].norm();
                    if v > best {
                        (pi, pj, best) = (i, j, v);
                    }
                }
            }
            if pi != k {
                for j in 0..n {
                    lu.swap(k * n + j, pi * n + j);
                }
                rows.swap(k, pi);
            }
            if pj != k {
                for i in 0..n {
                    lu.swap(i * n + k, i * n + pj);
                }
                cols.swap(k, pj);
            }
            let piv = lu[k * n + k];
            if piv.norm() == 0.0 {
                continue;
            }
            for i in k + 1..n {
                let f = lu[i * n + k] / piv;
                lu[i * n + k] = f;
                for j in k + 1..n {
                    let ukj = lu[k * n + j];
                    lu[i * n + j] -= f * ukj;
                }
            }
        }
        Self { n, lu, rows, cols }
    }

    /// `|u_kk|`, in decreasing order (complete pivoting).
    pub(crate) fn pivot(&self, k: usize) -> f64 {
        self.lu[k * self.n + k].norm()
    }

    /// `min |u_ii| / max |u_ii|` (0 for a singular matrix, 1 for `n = 0`).
    pub(crate) fn pivot_ratio(&self) -> f64 {
        if self.n == 0 {
            return 1.0;
        }
        let max = self.pivot(0);
        if max == 0.0 {
            0.0
        } else {
            self.pivot(self.n - 1) / max
        }
    }

    /// Solve `M x = b`.
    pub(crate) fn solve(&self, b: &[Complex64]) -> Vec<Complex64> {
        let n = self.n;
        let mut y: Vec<Complex64> = self.rows.iter().map(|&r| b[r]).collect();
        for i in 0..n {
            for j in 0..i {
                let l = self.lu[i * n + j];
                let yj = y[j];
                y[i] -= l * yj;
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                let u = self.lu[i * n + j];
                let yj = y[j];
                y[i] -= u * yj;
            }
            y[i] /= self.lu[i * n + i];
        }
        let mut x = vec![Complex64::new(0.0, 0.0); n];
        for (j, &c) in self.cols.iter().enumerate() {
            x[c] = y[j];
        }
        x
    }

    /// A right null vector of `M` assuming the last pivot vanishes: `U y = 0` with `y_{n−1} = 1`
    /// (the last pivot itself is ignored), then `x = Q y`.
    pub(crate) fn null_vector(&self) -> Vec<Complex64> {
        let n = self.n;
        let mut y = vec![Complex64::new(0.0, 0.0); n];
        if n == 0 {
            return y;
        }
        y[n - 1] = Complex64::new(1.0, 0.0);
        for i in (0..n - 1).rev() {
            let mut s = Complex64::new(0.0, 0.0);
            for j in i + 1..n {
                s += self.lu[i * n + j] * y[j];
            }
            y[i] = -s / self.lu[i * n + i];
        }
        let mut x = vec![Complex64::new(0.0, 0.0); n];
        for (j, &c) in self.cols.iter().enumerate() {
            x[c] = y[j];
        }
        x
    }
}

/// `y = M x` for row-major `n × n` `M`.
pub(crate) fn mat_vec(n: usize, m: &[Complex64], x: &[Complex64]) -> Vec<Complex64> {
    (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum())
        .collect()
}

/// `Mᵀ` of a row-major `n × n` matrix.
pub(crate) fn transpose(n: usize, m: &[Complex64]) -> Vec<Complex64> {
    let mut t = m.to_vec();
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = m[i * n + j];
        }
    }
    t
}

/// Euclidean norm.
pub(crate) fn norm(x: &[Complex64]) -> f64 {
    x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
}

/// Largest absolute entry.
pub(crate) fn max_abs(m: &[Complex64]) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.norm()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    #[test]
    fn solve_and_null_vector() {
        let m = vec![c(1.0, 1.0), c(2.0, 0.0), c(0.0, -1.0), c(3.0, 0.5)];
        let lu = FullLu::new(2, &m);
        let b = vec![c(1.0, 0.0), c(-2.0, 3.0)];
        let x = lu.solve(&b);
        let r = mat_vec(2, &m, &x);
        assert!((r[0] - b[0]).norm() + (r[1] - b[1]).norm() < 1e-14);
        // rank one: rows proportional
        let s = vec![c(1.0, 2.0), c(3.0, -1.0), c(2.0, 4.0), c(6.0, -2.0)];
        let lu = FullLu::new(2, &s);
        assert!(lu.pivot_ratio() < 1e-15);
        let q = lu.null_vector();
        assert!(norm(&mat_vec(2, &s, &q)) < 1e-14 * norm(&q));
        assert!(norm(&q) > 0.5);
    }
}
