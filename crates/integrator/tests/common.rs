//! Shared helpers: the exact solution of `x' = −a(t) x(t − 1)` by the method of steps.

#![allow(dead_code)]

use dde::{LinearDde, Matrix};

/// `x' = −a x(t − 1)`.
pub fn scalar(a: f64) -> LinearDde {
    LinearDde::new(Matrix::zeros(1), vec![(1.0, Matrix::from_rows(&[&[-a]]))]).unwrap()
}

/// Exact solution of `x' = −a(t) x(t − 1)`, `x = 1` on `[−1, 0]`, with `a` constant on each
/// piece `[k/2, (k+1)/2]`: pieces are polynomials in the local variable `s = t − k/2`, and the
/// delayed argument of piece `k` is piece `k − 2` at the same `s` (method of steps).
pub struct Exact {
    pieces: Vec<Vec<f64>>,
}

impl Exact {
    /// `a_of(k)` is the coefficient on piece `k` (`t ∈ [k/2, (k+1)/2]`).
    pub fn new(t_end: f64, a_of: impl Fn(usize) -> f64) -> Self {
        let n = (2.0 * t_end).ceil() as usize;
        let mut pieces: Vec<Vec<f64>> = Vec::new();
        for k in 0..n {
            let delayed: Vec<f64> = if k < 2 {
                vec![1.0]
            } else {
                pieces[k - 2].clone()
            };
            let start = if k == 0 {
                1.0
            } else {
                eval(&pieces[k - 1], 0.5)
            };
            let a = a_of(k);
            let mut p = vec![start];
            for (j, c) in delayed.iter().enumerate() {
                p.push(-a * c / (j + 1) as f64);
            }
            pieces.push(p);
        }
        Self { pieces }
    }

    pub fn at(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 1.0;
        }
        let k = ((2.0 * t).floor() as usize).min(self.pieces.len() - 1);
        eval(&self.pieces[k], t - k as f64 / 2.0)
    }
}

fn eval(p: &[f64], s: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, c| acc * s + c)
}
