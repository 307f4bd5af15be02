//! A small dense row-major real matrix and complex determinants by LU with partial pivoting.
//!
//! The systems of stickslip are tiny (d = 3), so this is plain data with no BLAS behind it.

use num_complex::Complex64;

/// Dense square real matrix stored row-major: entry `(i, j)` is `data[i * n + j]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    n: usize,
    data: Vec<f64>,
}

impl Matrix {
    /// The `n × n` zero matrix.
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            data: vec![0.0; n * n],
        }
    }

    /// The `n × n` identity.
    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n);
        for i in 0..n {
            m.data[i * n + i] = 1.0;
        }
        m
    }

    /// Build from rows; every row must have as many entries as there are rows.
    ///
    /// # Panics
    /// If the rows do not form a square matrix (a programming error, not user input).
    pub fn from_rows(rows: &[&[f64]]) -> Self {
        let n = rows.len();
        let mut data = Vec::with_capacity(n * n);
        for r in rows {
            assert_eq!(
                r.len(),
                n,
                "Matrix::from_rows: rows must form a square matrix"
            );
            data.extend_from_slice(r);
        }
        Self { n, data }
    }

    /// Build from a row-major slice of length `n²`; `None` if the length is wrong.
    pub fn from_row_major(n: usize, data: &[f64]) -> Option<Self> {
        (data.len() == n * n).then(|| Self {
            n,
            data: data.to_vec(),
        })
    }

    /// The dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Entry `(i, j)`.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.n + j]
    }

    /// Set entry `(i, j)`.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.data[i * self.n + j] = v;
    }

    /// The row-major entries.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// Mutable row-major entries.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            *yi = self.data[i * self.n..(i + 1) * self.n]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum();
        }
    }

    /// `y += A x`.
    pub fn mul_vec_add(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            *yi += self.data[i * self.n..(i + 1) * self.n]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
    }

    /// True if column `j` is identically zero.
    pub fn column_is_zero(&self, j: usize) -> bool {
        (0..self.n).all(|i| self.get(i, j) == 0.0)
    }

    /// Largest absolute entry (max norm).
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// True if every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }
}

/// Determinant of a complex `n × n` row-major matrix by LU with partial pivoting.
/// The input is overwritten by its LU factors.
pub fn complex_det(n: usize, a: &mut [Complex64]) -> Complex64 {
    debug_assert_eq!(a.len(), n * n);
    let mut det = Complex64::new(1.0, 0.0);
    for k in 0..n {
        let (p, pmax) = (k..n)
            .map(|i| (i, a[i * n + k].norm_sqr()))
            .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
        if pmax == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            det = -det;
        }
        let piv = a[k * n + k];
        det *= piv;
        for i in k + 1..n {
            let m = a[i * n + k] / piv;
            if m != Complex64::new(0.0, 0.0) {
                for j in k + 1..n {
                    let akj = a[k * n + j];
                    a[i * n + j] -= m * akj;
                }
            }
            a[i * n + k] = m;
        }
    }
    det
}

/// `det M` and `d/ds det M(s)` from `M` and `M' = dM/ds` by Jacobi's formula
/// `d det M = tr(adj(M) M')`, evaluated as the sum over columns `j` of `det` of `M` with
/// column `j` replaced by column `j` of `M'` (exact also when `M` is singular).
/// `m` and `dm` are row-major `n × n`; `scratch` needs `n²` entries.
pub fn complex_det_and_derivative(
    n: usize,
    m: &[Complex64],
    dm: &[Complex64],
    scratch: &mut [Complex64],
) -> (Complex64, Complex64) {
    let scratch = &mut scratch[..n * n];
    scratch.copy_from_slice(m);
    let det = complex_det(n, scratch);
    let mut ddet = Complex64::new(0.0, 0.0);
    for j in 0..n {
        scratch.copy_from_slice(m);
        for i in 0..n {
            scratch[i * n + j] = dm[i * n + j];
        }
        ddet += complex_det(n, scratch);
    }
    (det, ddet)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn det_of_known_matrix() {
        // det [[2,1,0],[1,3,1],[0,1,4]] = 2(12-1) - 1(4-0) = 18
        let mut a: Vec<Complex64> = [2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0]
            .iter()
            .map(|&v| Complex64::new(v, 0.0))
            .collect();
        assert!((complex_det(3, &mut a) - Complex64::new(18.0, 0.0)).norm() < 1e-13);
    }

    #[test]
    fn det_needs_pivoting() {
        // [[0,1],[1,0]] has det −1; without pivoting the first pivot is zero.
        let mut a = vec![
            Complex64::new(0.0, 0.0),
            Complex64::new(1.0, 0.0),
            Complex64::new(1.0, 0.0),
            Complex64::new(0.0, 0.0),
        ];
        assert!((complex_det(2, &mut a) + 1.0).norm() < 1e-15);
    }

    #[test]
    fn jacobi_formula_matches_finite_difference() {
        // M(s) = [[s, 1+s^2],[exp(s), 3 - s]]
        let mm = |s: Complex64| vec![s, 1.0 + s * s, s.exp(), 3.0 - s];
        let dmm = |s: Complex64| {
            vec![
                Complex64::new(1.0, 0.0),
                2.0 * s,
                s.exp(),
                Complex64::new(-1.0, 0.0),
            ]
        };
        let s = Complex64::new(0.4, -0.9);
        let mut scratch = vec![Complex64::new(0.0, 0.0); 4];
        let (d, dd) = complex_det_and_derivative(2, &mm(s), &dmm(s), &mut scratch);
        let h = 1e-6;
        let mut a = mm(s + h);
        let mut b = mm(s - h);
        let fd = (complex_det(2, &mut a) - complex_det(2, &mut b)) / (2.0 * h);
        let exact = s * (3.0 - s) - (1.0 + s * s) * s.exp();
        assert!((d - exact).norm() < 1e-13);
        assert!((dd - fd).norm() < 1e-8 * dd.norm().max(1.0));
    }
}
