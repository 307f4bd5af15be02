//! Chebyshev–Lobatto nodes, the differentiation matrix and barycentric interpolation weights
//! (Trefethen, *Spectral Methods in MATLAB*, ch. 6; Berrut–Trefethen 2004 for the weights).
//!
//! Nodes `x_j = cos(jπ/N)`, `j = 0..=N`, run from `x_0 = 1` to `x_N = −1`. The differentiation
//! matrix is `D_ij = (c_i/c_j) (−1)^{i+j} / (x_i − x_j)` for `i ≠ j` (`c_0 = c_N = 2`, else 1)
//! with the diagonal from the negative-sum trick `D_ii = −Σ_{j≠i} D_ij` (exact on constants).
//! Differences of nodes are formed as `x_i − x_j = 2 sin(π(j+i)/2N) sin(π(j−i)/2N)`, which
//! keeps full relative accuracy near the ends.

use std::f64::consts::PI;

/// `x_i − x_j` for Chebyshev–Lobatto nodes of degree `n`, to full relative accuracy.
#[inline]
fn node_difference(n: usize, i: usize, j: usize) -> f64 {
    let h = PI / (2.0 * n as f64);
    2.0 * (h * (j + i) as f64).sin() * (h * (j as f64 - i as f64)).sin()
}

/// Fill `x` (length `n + 1`) with `cos(jπ/n)`; `n ≥ 1`.
pub(crate) fn nodes_into(n: usize, x: &mut [f64]) {
    for (j, xj) in x.iter_mut().enumerate().take(n + 1) {
        // sin form is symmetric and exact at the centre
        *xj = (PI * (n as f64 - 2.0 * j as f64) / (2.0 * n as f64)).sin();
    }
}

/// Fill `d` (row-major `(n+1) × (n+1)`) with the Chebyshev differentiation matrix on `[−1, 1]`.
pub(crate) fn differentiation_into(n: usize, d: &mut [f64]) {
    let m = n + 1;
    let c = |i: usize| if i == 0 || i == n { 2.0 } else { 1.0 };
    for i in 0..m {
        let mut diag = 0.0;
        for j in 0..m {
            if i == j {
                continue;
            }
            let sign = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
            let v = c(i) / c(j) * sign / node_difference(n, i, j);
            d[i * m + j] = v;
            diag -= v;
        }
        d[i * m + i] = diag;
    }
}

/// Fill `l` (length `n + 1`) with the Lagrange basis values `ℓ_j(x)` at `x ∈ [−1, 1]`
/// (barycentric formula of the second kind with weights `(−1)^j δ_j`, `δ_0 = δ_N = 1/2`).
/// `nodes` are the Chebyshev nodes of degree `n`.
pub(crate) fn interpolation_weights_into(n: usize, nodes: &[f64], x: f64, l: &mut [f64]) {
    let m = n + 1;
    for (j, &xj) in nodes.iter().enumerate().take(m) {
        if x == xj {
            l[..m].fill(0.0);
            l[j] = 1.0;
            return;
        }
    }
    let mut sum = 0.0;
    for j in 0..m {
        let delta = if j == 0 || j == n { 0.5 } else { 1.0 };
        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
        let v = sign * delta / (x - nodes[j]);
        l[j] = v;
        sum += v;
    }
    for v in &mut l[..m] {
        *v /= sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differentiates_polynomials_exactly() {
        for n in [1usize, 2, 5, 12, 30] {
            let m = n + 1;
            let mut x = vec![0.0; m];
            let mut d = vec![0.0; m * m];
            nodes_into(n, &mut x);
            differentiation_into(n, &mut d);
            // p(x) = x^k, k ≤ n, p' = k x^{k−1}
            for k in 0..=n.min(6) {
                for i in 0..m {
                    let dp: f64 = (0..m).map(|j| d[i * m + j] * x[j].powi(k as i32)).sum();
                    let exact = if k == 0 {
                        0.0
                    } else {
                        k as f64 * x[i].powi(k as i32 - 1)
                    };
                    let scale = (n * n) as f64 * f64::EPSILON * 50.0 * (1.0 + k as f64);
                    assert!(
                        (dp - exact).abs() <= scale,
                        "n {n} k {k} i {i}: {dp} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn interpolates_polynomials_exactly() {
        let n = 9;
        let mut x = vec![0.0; n + 1];
        let mut l = vec![0.0; n + 1];
        nodes_into(n, &mut x);
        let p = |t: f64| 1.0 - 2.0 * t + 0.5 * t.powi(5) - t.powi(9);
        for &t in &[-1.0, -0.73, 0.0, 0.31, 1.0, x[3]] {
            interpolation_weights_into(n, &x, t, &mut l);
            let v: f64 = (0..=n).map(|j| l[j] * p(x[j])).sum();
            assert!((v - p(t)).abs() < 1e-14, "{t}: {v} vs {}", p(t));
        }
    }
}
