//! The linear constant-coefficient DDE `x'(t) = A_0 x(t) + Σ_k A_k x(t − τ_k)` and its
//! characteristic matrix `Δ(s) = s I − A_0 − Σ_k A_k e^{−s τ_k}`.
//!
//! Solutions `x = c e^{s t}` exist exactly when `det Δ(s) = 0` (the characteristic equation);
//! the equilibrium is asymptotically stable iff every root has `Re s < 0`.

use crate::{DelaySystem, Matrix, complex_det, complex_det_and_derivative};
use num_complex::Complex64;

/// One delayed term `A_k x(t − τ_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayTerm {
    /// The delay `τ_k > 0`.
    pub tau: f64,
    /// The coefficient matrix `A_k`.
    pub a: Matrix,
}

/// `x'(t) = A_0 x(t) + Σ_k A_k x(t − τ_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearDde {
    a0: Matrix,
    terms: Vec<DelayTerm>,
    taus: Vec<f64>,
}

/// Why a [`LinearDde`] could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinearDdeError {
    /// A delay was negative or not finite.
    #[error("delay #{index} is {tau}; delays must be finite and >= 0")]
    InvalidDelay {
        /// Position of the delay in the input.
        index: usize,
        /// Its value.
        tau: f64,
    },
    /// A matrix had the wrong dimension.
    #[error("matrix #{index} is {got}x{got}; expected {expected}x{expected}")]
    DimensionMismatch {
        /// Position of the matrix (0 = A_0).
        index: usize,
        /// Its dimension.
        got: usize,
        /// The dimension of A_0.
        expected: usize,
    },
    /// A matrix entry was not finite.
    #[error("matrix #{index} has a non-finite entry")]
    NotFinite {
        /// Position of the matrix (0 = A_0).
        index: usize,
    },
}

impl LinearDde {
    /// Build `x' = A_0 x + Σ A_k x(t − τ_k)`. Terms with `τ_k = 0` are folded into `A_0`;
    /// all-zero delayed matrices are dropped.
    pub fn new(a0: Matrix, terms: Vec<(f64, Matrix)>) -> Result<Self, LinearDdeError> {
        let d = a0.dim();
        if !a0.is_finite() {
            return Err(LinearDdeError::NotFinite { index: 0 });
        }
        let mut a0 = a0;
        let mut kept = Vec::new();
        for (k, (tau, a)) in terms.into_iter().enumerate() {
            if !(tau.is_finite() && tau >= 0.0) {
                return Err(LinearDdeError::InvalidDelay { index: k, tau });
            }
            if a.dim() != d {
                return Err(LinearDdeError::DimensionMismatch {
                    index: k + 1,
                    got: a.dim(),
                    expected: d,
                });
            }
            if !a.is_finite() {
                return Err(LinearDdeError::NotFinite { index: k + 1 });
            }
            if a.max_abs() == 0.0 {
                continue;
            }
            if tau == 0.0 {
                for (x, y) in a0.as_mut_slice().iter_mut().zip(a.as_slice()) {
                    *x += y;
                }
            } else {
                kept.push(DelayTerm { tau, a });
            }
        }
        let taus = kept.iter().map(|t| t.tau).collect();
        Ok(Self {
            a0,
            terms: kept,
            taus,
        })
    }

    /// State dimension `d`.
    pub fn dim(&self) -> usize {
        self.a0.dim()
    }

    /// `A_0`.
    pub fn a0(&self) -> &Matrix {
        &self.a0
    }

    /// The delayed terms (all with `τ_k > 0`).
    pub fn terms(&self) -> &[DelayTerm] {
        &self.terms
    }

    /// The largest delay, 0 for an ODE.
    pub fn tau_max(&self) -> f64 {
        self.taus.iter().fold(0.0, |m: f64, &t| m.max(t))
    }

    /// Components `j` that enter delayed (column `j` of some `A_k` non-zero).
    pub fn delayed_mask(&self) -> Vec<bool> {
        (0..self.dim())
            .map(|j| self.terms.iter().any(|t| !t.a.column_is_zero(j)))
            .collect()
    }

    /// Fill `m` (row-major `d × d`) with `Δ(s) = s I − A_0 − Σ_k A_k e^{−s τ_k}`.
    pub fn characteristic_matrix_into(&self, s: Complex64, m: &mut [Complex64]) {
        let d = self.dim();
        for i in 0..d {
            for j in 0..d {
                let mut v = Complex64::new(-self.a0.get(i, j), 0.0);
                if i == j {
                    v += s;
                }
                m[i * d + j] = v;
            }
        }
        for t in &self.terms {
            let e = (-s * t.tau).exp();
            for (mij, &aij) in m.iter_mut().zip(t.a.as_slice()) {
                if aij != 0.0 {
                    *mij -= aij * e;
                }
            }
        }
    }

    /// Fill `dm` with `Δ'(s) = I + Σ_k τ_k A_k e^{−s τ_k}`.
    pub fn characteristic_matrix_derivative_into(&self, s: Complex64, dm: &mut [Complex64]) {
        let d = self.dim();
        for i in 0..d {
            for j in 0..d {
                dm[i * d + j] = Complex64::new(if i == j { 1.0 } else { 0.0 }, 0.0);
            }
        }
        for t in &self.terms {
            let e = t.tau * (-s * t.tau).exp();
            for (mij, &aij) in dm.iter_mut().zip(t.a.as_slice()) {
                if aij != 0.0 {
                    *mij += aij * e;
                }
            }
        }
    }

    /// `Δ(s)` as a new row-major vector.
    pub fn characteristic_matrix(&self, s: Complex64) -> Vec<Complex64> {
        let d = self.dim();
        let mut m = vec![Complex64::new(0.0, 0.0); d * d];
        self.characteristic_matrix_into(s, &mut m);
        m
    }

    /// The characteristic function `det Δ(s)`.
    pub fn characteristic_determinant(&self, s: Complex64) -> Complex64 {
        let d = self.dim();
        let mut m = self.characteristic_matrix(s);
        complex_det(d, &mut m)
    }

    /// `det Δ(s)` and its derivative `d/ds det Δ(s)` (Jacobi's formula).
    pub fn characteristic_determinant_and_derivative(
        &self,
        s: Complex64,
    ) -> (Complex64, Complex64) {
        let d = self.dim();
        let z = Complex64::new(0.0, 0.0);
        let mut m = vec![z; d * d];
        let mut dm = vec![z; d * d];
        let mut scratch = vec![z; d * d];
        self.characteristic_matrix_into(s, &mut m);
        self.characteristic_matrix_derivative_into(s, &mut dm);
        complex_det_and_derivative(d, &m, &dm, &mut scratch)
    }

    /// A scale of the terms of `det Δ(s)`: `Π_i (|s| + Σ_j |A_0|_{ij} + Σ_k Σ_j |A_k|_{ij}
    /// |e^{−sτ_k}|)`, used to make residuals relative (a root has `|det Δ| / scale ≈ ε`).
    pub fn determinant_scale(&self, s: Complex64) -> f64 {
        let d = self.dim();
        let mut scale = 1.0;
        for i in 0..d {
            let mut row = s.norm();
            for j in 0..d {
                row += self.a0.get(i, j).abs();
                for t in &self.terms {
                    row += t.a.get(i, j).abs() * (-s.re * t.tau).exp();
                }
            }
            scale *= row.max(f64::MIN_POSITIVE);
        }
        scale
    }
}

impl DelaySystem for LinearDde {
    fn dim(&self) -> usize {
        self.a0.dim()
    }

    fn delays(&self) -> &[f64] {
        &self.taus
    }

    fn rhs(&self, _t: f64, x: &[f64], xd: &[f64], dx: &mut [f64]) {
        let d = self.dim();
        self.a0.mul_vec(x, dx);
        for (k, term) in self.terms.iter().enumerate() {
            term.a.mul_vec_add(&xd[k * d..(k + 1) * d], dx);
        }
    }

    fn jacobians(&self, _t: f64, _x: &[f64], _xd: &[f64], jx: &mut [f64], jd: &mut [f64]) {
        let d = self.dim();
        jx[..d * d].copy_from_slice(self.a0.as_slice());
        for (k, term) in self.terms.iter().enumerate() {
            jd[k * d * d..(k + 1) * d * d].copy_from_slice(term.a.as_slice());
        }
    }

    fn delayed_components(&self) -> Vec<bool> {
        self.delayed_mask()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scalar(b: f64, tau: f64) -> LinearDde {
        LinearDde::new(Matrix::zeros(1), vec![(tau, Matrix::from_rows(&[&[-b]]))]).unwrap()
    }

    #[test]
    fn scalar_characteristic_function() {
        let dde = scalar(2.0, 0.5);
        let s = Complex64::new(-0.2, 1.3);
        let exact = s + 2.0 * (-s * 0.5).exp();
        assert!((dde.characteristic_determinant(s) - exact).norm() < 1e-14);
    }

    #[test]
    fn zero_delay_folds_into_a0() {
        let dde =
            LinearDde::new(Matrix::zeros(1), vec![(0.0, Matrix::from_rows(&[&[-3.0]]))]).unwrap();
        assert!(dde.terms().is_empty());
        assert_eq!(dde.a0().get(0, 0), -3.0);
        assert!(DelaySystem::delays(&dde).is_empty());
    }

    #[test]
    fn rejects_bad_delays_and_shapes() {
        let e = LinearDde::new(Matrix::zeros(2), vec![(-1.0, Matrix::zeros(2))]).unwrap_err();
        assert!(matches!(e, LinearDdeError::InvalidDelay { index: 0, .. }));
        let e = LinearDde::new(Matrix::zeros(2), vec![(f64::NAN, Matrix::zeros(2))]).unwrap_err();
        assert!(matches!(e, LinearDdeError::InvalidDelay { .. }));
        let e = LinearDde::new(Matrix::zeros(2), vec![(1.0, Matrix::zeros(3))]).unwrap_err();
        assert!(matches!(
            e,
            LinearDdeError::DimensionMismatch {
                index: 1,
                got: 3,
                expected: 2
            }
        ));
    }

    #[test]
    fn delayed_mask_sees_nonzero_columns() {
        let a1 = Matrix::from_rows(&[&[0.0, 0.0, 0.0], &[2.0, 0.0, 0.0], &[0.0, 0.0, 0.0]]);
        let dde = LinearDde::new(Matrix::identity(3), vec![(1.0, a1)]).unwrap();
        assert_eq!(dde.delayed_mask(), vec![true, false, false]);
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let a0 = Matrix::from_rows(&[&[0.1, 1.0], &[-2.0, 0.3]]);
        let a1 = Matrix::from_rows(&[&[0.0, 0.5], &[1.5, 0.0]]);
        let dde = LinearDde::new(a0, vec![(0.7, a1)]).unwrap();
        let (x, xd) = ([0.3, -0.2], [1.1, 0.4]);
        let (mut jx, mut jd, mut fx, mut fd) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        dde.jacobians(0.0, &x, &xd, &mut jx, &mut jd);
        fd_jacobians_for(&dde, &x, &xd, &mut fx, &mut fd);
        for i in 0..4 {
            assert!((jx[i] - fx[i]).abs() < 1e-9);
            assert!((jd[i] - fd[i]).abs() < 1e-9);
        }
    }

    fn fd_jacobians_for(d: &LinearDde, x: &[f64], xd: &[f64], jx: &mut [f64], jd: &mut [f64]) {
        crate::fd_jacobians(d, 0.0, x, xd, jx, jd);
    }

    proptest! {
        #[test]
        fn derivative_matches_finite_difference(
            re in -2.0..2.0f64, im in -5.0..5.0f64,
            a in proptest::collection::vec(-3.0..3.0f64, 8),
            tau in 0.1..3.0f64,
        ) {
            let a0 = Matrix::from_row_major(2, &a[..4]).unwrap();
            let a1 = Matrix::from_row_major(2, &a[4..]).unwrap();
            let dde = LinearDde::new(a0, vec![(tau, a1)]).unwrap();
            let s = Complex64::new(re, im);
            let (_, dd) = dde.characteristic_determinant_and_derivative(s);
            let h = 1e-5;
            let fd = (dde.characteristic_determinant(s + h) - dde.characteristic_determinant(s - h))
                / (2.0 * h);
            let scale = dde.determinant_scale(s) / (1.0 + s.norm());
            prop_assert!((dd - fd).norm() <= 1e-7 * scale.max(1.0), "dd {dd} fd {fd}");
        }
    }
}
