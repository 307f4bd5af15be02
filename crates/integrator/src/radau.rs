//! The Radau IIA collocation tableau with `s` stages (order `2s − 1`, stage order `s`,
//! L-stable and stiffly accurate), computed in `f64` at construction, with the pieces that
//! Hairer's `radau5` / `radau` (Hairer & Wanner, *Solving ODEs II*, §IV.8) build on it:
//!
//! * nodes `c_i`: the zeros of `P_s(2c − 1) − P_{s−1}(2c − 1)` (Legendre polynomials),
//!   `c_s = 1`;
//! * `a_ij = ∫_0^{c_i} ℓ_j(τ) dτ` (Lagrange basis on the nodes), so `b_j = a_sj`;
//! * the embedded estimator: `ŷ1 = y0 + h (γ0 f(t0, y0) + Σ b̂_j f(Y_j))` of order `s`, with
//!   `γ0` the real eigenvalue of `A` (odd `s`), so `ŷ1 − y1 = γ0 h f0 + Σ e_j z_j` with
//!   `e = A^{−T} (b̂ − b)` (Hairer & Wanner eq. IV.8.19–8.20); the error used is
//!   `(I − h γ0 J)^{−1} (ŷ1 − y1)`, which filters the stiff components;
//! * the continuous extension: the collocation polynomial through `(0, y0)` and
//!   `(c_i, y0 + z_i)`, written in the nested basis of [`crate::history`]
//!   (`1, θ, θ(1 − θ), θ²(1 − θ), …`), uniformly of order `s + 1`;
//! * the real block diagonalisation `T⁻¹ A⁻¹ T = diag(γ̂, [α₁ −β₁; β₁ α₁], …)` that splits the
//!   Newton system `(A⁻¹/h ⊗ I − I ⊗ J) Δz = …` into one real and `(s − 1)/2` complex `d × d`
//!   systems (Hairer & Wanner §IV.8, "Linear algebra routines"). The eigenvalues of `A⁻¹` are
//!   the zeros of the `(s − 1, s)` Padé denominator of `e^z`,
//!   `Q(z) = Σ_j (2s − 1 − j)! s! / ((2s − 1)! j! (s − j)!) (−z)^j`.

// Index loops over stages and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::linalg::{lu_factor, lu_solve};

/// Radau IIA coefficients for `s` stages (`s` odd, `1 ≤ s ≤ 7`).
#[derive(Clone, Debug)]
pub(crate) struct RadauTableau {
    /// Number of stages.
    pub s: usize,
    /// Nodes `c_1 < … < c_s = 1`.
    pub c: Vec<f64>,
    /// `A`, row-major `s × s` (the stepper works with `A⁻¹`; kept for the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    pub a: Vec<f64>,
    /// The real eigenvalue of `A`.
    pub gamma0: f64,
    /// Error weights `e_j` on the stage increments `z_j`.
    pub e: Vec<f64>,
    /// Nested-basis coefficients of the collocation polynomial: `r_k = Σ_j dense[(k−1) s + j] z_j`
    /// for `k = 1..=s` (`r_0 = y0`).
    pub dense: Vec<f64>,
    /// `A⁻¹`, row-major.
    pub ainv: Vec<f64>,
    /// `T` and `T⁻¹` (row-major `s × s`), columns of `T`: the real eigenvector, then
    /// `(t_a, t_b)` per complex pair.
    pub t: Vec<f64>,
    /// `T⁻¹`.
    pub tinv: Vec<f64>,
    /// The real eigenvalue `γ̂ = 1/γ0` of `A⁻¹`.
    pub gamma_hat: f64,
    /// `(α, β)` of each complex pair `α ± iβ` of `A⁻¹`, `β > 0`, in the order of `T`.
    pub pairs: Vec<(f64, f64)>,
}

/// The zeros of the real polynomial `Σ q_j z^j` (degree `n = q.len() − 1`) by the
/// Durand–Kerner iteration, as `(re, im)`.
fn polynomial_zeros(q: &[f64]) -> Vec<(f64, f64)> {
    let n = q.len() - 1;
    let lead = q[n];
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: (f64, f64), b: (f64, f64)| {
        let m = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / m, (a.1 * b.0 - a.0 * b.1) / m)
    };
    let eval = |z: (f64, f64)| {
        q.iter().rev().fold((0.0, 0.0), |acc, &c| {
            let p = mul(acc, z);
            (p.0 + c, p.1)
        })
    };
    let radius = 1.0 + q[..n].iter().map(|c| (c / lead).abs()).fold(0.0, f64::max);
    let mut z: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let ang = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + 0.4;
            (0.5 * radius * ang.cos(), 0.5 * radius * ang.sin())
        })
        .collect();
    for _ in 0..500 {
        let mut change: f64 = 0.0;
        for i in 0..n {
            let mut den = (lead, 0.0);
            for j in 0..n {
                if j != i {
                    den = mul(den, (z[i].0 - z[j].0, z[i].1 - z[j].1));
                }
            }
            let step = div(eval(z[i]), den);
            z[i] = (z[i].0 - step.0, z[i].1 - step.1);
            change = change.max(step.0.hypot(step.1) / z[i].0.hypot(z[i].1).max(1e-300));
        }
        if change < 1e-15 {
            break;
        }
    }
    z
}

/// A unit vector (nearly) in the null space of the real `n × n` matrix `m` by inverse
/// iteration with a small shift.
fn null_vector(n: usize, m: &[f64]) -> Vec<f64> {
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1.0);
    let mut shifted = m.to_vec();
    for i in 0..n {
        shifted[i * n + i] += 1e-11 * scale;
    }
    let mut piv = vec![0; n];
    assert!(
        lu_factor::<0>(n, &mut shifted, &mut piv),
        "shifted matrix is regular"
    );
    let mut x: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * i as f64).collect();
    for _ in 0..4 {
        lu_solve::<0>(n, &shifted, &piv, &mut x);
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
    }
    x
}

fn mat_mul(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            for j in 0..n {
                c[i * n + j] += a[i * n + k] * b[k * n + j];
            }
        }
    }
    c
}

/// The inverse of the real `n × n` matrix `m`.
fn inverse(n: usize, m: &[f64]) -> Vec<f64> {
    let mut lu = m.to_vec();
    let mut piv = vec![0; n];
    assert!(lu_factor::<0>(n, &mut lu, &mut piv), "matrix is invertible");
    let mut inv = vec![0.0; n * n];
    for j in 0..n {
        let mut col: Vec<f64> = (0..n).map(|i| if i == j { 1.0 } else { 0.0 }).collect();
        lu_solve::<0>(n, &lu, &piv, &mut col);
        for i in 0..n {
            inv[i * n + j] = col[i];
        }
    }
    inv
}

/// Legendre polynomial `P_n(x)` by the three-term recurrence.
fn legendre(n: usize, x: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return 1.0;
    }
    for k in 1..n {
        let p2 = ((2 * k + 1) as f64 * x * p1 - k as f64 * p0) / (k + 1) as f64;
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// The `k`-th function of the nested basis of the dense output at `θ`:
/// `B_0 = 1`, `B_k = B_{k−1} · (θ if k is odd, 1 − θ if k is even)`.
pub(crate) fn nested_basis(k: usize, theta: f64) -> f64 {
    (1..=k).fold(1.0, |b, m| b * if m % 2 == 1 { theta } else { 1.0 - theta })
}

/// Solve the small dense system `m x = rhs` (row-major `n × n`), `None` if singular.
fn solve(n: usize, mut m: Vec<f64>, mut rhs: Vec<f64>) -> Option<Vec<f64>> {
    let mut piv = vec![0; n];
    lu_factor::<0>(n, &mut m, &mut piv).then(|| {
        lu_solve::<0>(n, &m, &piv, &mut rhs);
        rhs
    })
}

/// `det(A − λ I)` by LU with pivoting.
fn shifted_det(s: usize, a: &[f64], lambda: f64) -> f64 {
    let mut m = a.to_vec();
    for i in 0..s {
        m[i * s + i] -= lambda;
    }
    let mut piv = vec![0; s];
    if !lu_factor::<0>(s, &mut m, &mut piv) {
        return 0.0;
    }
    let mut det = 1.0;
    for k in 0..s {
        det *= m[k * s + k];
        if piv[k] != k {
            det = -det;
        }
    }
    det
}

/// Bisection for a sign change of `f` on `[lo, hi]` (`f(lo) f(hi) ≤ 0`).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `P_s(2c − 1) − P_{s−1}(2c − 1)`, whose zeros are the Radau IIA nodes.
fn node_polynomial(s: usize, c: f64) -> f64 {
    legendre(s, 2.0 * c - 1.0) - legendre(s - 1, 2.0 * c - 1.0)
}

/// Fine grid of the node search: each interior node is bisected in the interval
/// `[g, g + 1] / NODE_GRID` that brackets it.
const NODE_GRID: usize = 4000;
/// Grid points per coarse block of the search (0.01 wide; interior nodes are ≥ 0.1 apart
/// for `s ≤ 7`, so a block holds at most one).
const NODE_BLOCK: usize = 40;

/// The nodes `c_1 < … < c_s = 1`: the sign changes of [`node_polynomial`] on the intervals
/// `[g, g + 1] / NODE_GRID`, `g < NODE_GRID − 1`, each bisected, then `c_s = 1`. The blocks
/// of [`NODE_BLOCK`] intervals without a sign change at their ends are skipped and the
/// interval inside the others found by bisection on the grid, which gives the brackets (and
/// so the bits) of a scan of every interval with about a fiftieth of its evaluations.
fn radau_nodes(s: usize) -> Vec<f64> {
    let q = |c: f64| node_polynomial(s, c);
    let at = |g: usize| q(g as f64 / NODE_GRID as f64);
    let mut c = Vec::with_capacity(s);
    let mut g0 = 0;
    while g0 < NODE_GRID - 1 {
        // the block of intervals g0 .. g1 − 1 (the last interval ends before 1)
        let g1 = (g0 + NODE_BLOCK).min(NODE_GRID - 1);
        let (q0, q1) = (at(g0), at(g1));
        if g0 > 0 && q0 == 0.0 {
            // q vanishes at a grid point: that point is the node
            c.push(g0 as f64 / NODE_GRID as f64);
        } else if q0 * q1 < 0.0 {
            // bisection on the grid for the bracketing interval (or a zero at a grid point)
            let (mut lo, mut hi) = (g0, g1);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let qm = at(mid);
                if qm == 0.0 {
                    (lo, hi) = (mid, mid);
                } else if (qm > 0.0) == (q0 > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let (a, b) = (lo as f64 / NODE_GRID as f64, hi as f64 / NODE_GRID as f64);
            c.push(if lo == hi { a } else { bisect(q, a, b) });
        }
        // q1 = 0: the next block's first point (a node there is the next block's)
        g0 = g1;
    }
    c.push(1.0);
    c
}

impl RadauTableau {
    /// The tableau for `s` stages, computed once per process (runs of a sweep share it).
    pub(crate) fn cached(s: usize) -> &'static Self {
        use std::sync::OnceLock;
        static TABLES: [OnceLock<RadauTableau>; 4] = [const { OnceLock::new() }; 4];
        assert!(
            s % 2 == 1 && s <= 7,
            "Radau IIA with {s} stages is not provided"
        );
        TABLES[s / 2].get_or_init(|| Self::new(s))
    }

    /// The tableau for `s` stages. Panics unless `s` is odd and at most 7 (a programming
    /// error: the stage count is fixed in the code, not user input).
    pub(crate) fn new(s: usize) -> Self {
        assert!(
            s % 2 == 1 && s <= 7,
            "Radau IIA with {s} stages is not provided"
        );
        let c = radau_nodes(s);
        assert_eq!(c.len(), s, "Radau nodes not separated by the grid");
        // A: Σ_j a_ij c_j^{k−1} = c_i^k / k, k = 1..s  ⇔  Vᵀ a_i = rhs_i
        let vt: Vec<f64> = (0..s)
            .flat_map(|k| c.iter().map(move |cj| cj.powi(k as i32)))
            .collect();
        let mut a = vec![0.0; s * s];
        for i in 0..s {
            let rhs = (1..=s).map(|k| c[i].powi(k as i32) / k as f64).collect();
            let row = solve(s, vt.clone(), rhs).expect("Vandermonde of distinct nodes");
            a[i * s..(i + 1) * s].copy_from_slice(&row);
        }
        // the real eigenvalue of A (exactly one for odd s, in (0, 1))
        let gamma0 = bisect(|l| shifted_det(s, &a, l), 1e-6, 1.0);
        // b̂: γ0 [k = 1] + Σ b̂_j c_j^{k−1} = 1/k
        let rhs = (1..=s)
            .map(|k| 1.0 / k as f64 - if k == 1 { gamma0 } else { 0.0 })
            .collect();
        let bhat = solve(s, vt.clone(), rhs).expect("Vandermonde of distinct nodes");
        // e = A^{−T} (b̂ − b)
        let at: Vec<f64> = (0..s * s).map(|m| a[(m % s) * s + m / s]).collect();
        let diff = (0..s).map(|j| bhat[j] - a[(s - 1) * s + j]).collect();
        let e = solve(s, at, diff).expect("A is invertible");
        // nested coefficients: Σ_{k=1..s} r_k B_k(c_i) = z_i  ⇒  r = M^{−1} z
        let m: Vec<f64> = (0..s)
            .flat_map(|i| (1..=s).map(move |k| (i, k)))
            .map(|(i, k)| nested_basis(k, c[i]))
            .collect();
        let mut dense = vec![0.0; s * s];
        for j in 0..s {
            let unit = (0..s).map(|i| if i == j { 1.0 } else { 0.0 }).collect();
            let col = solve(s, m.clone(), unit).expect("nested basis is a basis");
            for k in 0..s {
                dense[k * s + j] = col[k];
            }
        }
        // block diagonalisation of A⁻¹ from the zeros of the Padé denominator
        let ainv = inverse(s, &a);
        let fact = |n: usize| (1..=n).fold(1.0, |p, k| p * k as f64);
        let q: Vec<f64> = (0..=s)
            .map(|j| {
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                sign * fact(2 * s - 1 - j) * fact(s) / (fact(2 * s - 1) * fact(j) * fact(s - j))
            })
            .collect();
        let zeros = polynomial_zeros(&q);
        let gamma_hat = zeros
            .iter()
            .min_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
            .expect("s ≥ 1")
            .0;
        let mut pairs: Vec<(f64, f64)> = zeros
            .iter()
            .filter(|z| z.1 > 1e-8)
            .map(|z| (z.0, z.1))
            .collect();
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        assert_eq!(1 + 2 * pairs.len(), s, "A⁻¹ has one real eigenvalue");
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(s);
        let mut shifted = ainv.clone();
        for i in 0..s {
            shifted[i * s + i] -= gamma_hat;
        }
        cols.push(null_vector(s, &shifted));
        for &(al, be) in &pairs {
            // the real invariant subspace: null space of (A⁻¹ − α)² + β²
            let mut m = ainv.clone();
            for i in 0..s {
                m[i * s + i] -= al;
            }
            let mut n2 = mat_mul(s, &m, &m);
            for i in 0..s {
                n2[i * s + i] += be * be;
            }
            let ta = null_vector(s, &n2);
            // t_b = (A⁻¹ − α) t_a / β, so that A⁻¹ t_a = α t_a + β t_b, A⁻¹ t_b = α t_b − β t_a
            let tb: Vec<f64> = (0..s)
                .map(|i| (0..s).map(|j| m[i * s + j] * ta[j]).sum::<f64>() / be)
                .collect();
            // any rotation (and common scaling) of (t_a, t_b) keeps the block [α −β; β α]:
            // make them orthogonal and of mean unit length, which keeps T well conditioned
            let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
            let (daa, dbb, dab) = (dot(&ta, &ta), dot(&tb, &tb), dot(&ta, &tb));
            let phi = 0.5 * (2.0 * dab).atan2(daa - dbb);
            let (c, sn) = (phi.cos(), phi.sin());
            let mut ra: Vec<f64> = (0..s).map(|i| c * ta[i] + sn * tb[i]).collect();
            let mut rb: Vec<f64> = (0..s).map(|i| -sn * ta[i] + c * tb[i]).collect();
            let scale = (0.5 * (dot(&ra, &ra) + dot(&rb, &rb))).sqrt();
            ra.iter_mut().chain(rb.iter_mut()).for_each(|v| *v /= scale);
            cols.push(ra);
            cols.push(rb);
        }
        let t: Vec<f64> = (0..s * s).map(|m| cols[m % s][m / s]).collect();
        let tinv = inverse(s, &t);
        Self {
            s,
            c,
            a,
            gamma0,
            e,
            dense,
            ainv,
            t,
            tinv,
            gamma_hat,
            pairs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_block_search_finds_the_nodes_of_the_full_scan_to_the_bit() {
        for s in [1, 3, 5, 7] {
            let q = |c: f64| node_polynomial(s, c);
            let mut full = Vec::new();
            for g in 0..NODE_GRID - 1 {
                let (lo, hi) = (
                    g as f64 / NODE_GRID as f64,
                    (g + 1) as f64 / NODE_GRID as f64,
                );
                if g > 0 && q(lo) == 0.0 {
                    full.push(lo);
                } else if q(lo) * q(hi) < 0.0 {
                    full.push(bisect(q, lo, hi));
                }
            }
            full.push(1.0);
            let fast = radau_nodes(s);
            assert_eq!(
                fast.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
                full.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
                "s = {s}"
            );
        }
    }

    #[test]
    fn three_stages_match_the_closed_form() {
        // Hairer & Wanner Table IV.5.6
        let t = RadauTableau::new(3);
        let r6 = 6f64.sqrt();
        let c = [(4.0 - r6) / 10.0, (4.0 + r6) / 10.0, 1.0];
        let a = [
            (88.0 - 7.0 * r6) / 360.0,
            (296.0 - 169.0 * r6) / 1800.0,
            (-2.0 + 3.0 * r6) / 225.0,
            (296.0 + 169.0 * r6) / 1800.0,
            (88.0 + 7.0 * r6) / 360.0,
            (-2.0 - 3.0 * r6) / 225.0,
            (16.0 - r6) / 36.0,
            (16.0 + r6) / 36.0,
            1.0 / 9.0,
        ];
        for i in 0..3 {
            assert!((t.c[i] - c[i]).abs() < 1e-15, "c{i}");
        }
        for m in 0..9 {
            assert!(
                (t.a[m] - a[m]).abs() < 1e-14,
                "a{m}: {} vs {}",
                t.a[m],
                a[m]
            );
        }
        // radau5: the real eigenvalue of A^{-1} is 3 + 3^{2/3} − 3^{1/3}
        let u1 = 3.0 + 3f64.powf(2.0 / 3.0) - 3f64.powf(1.0 / 3.0);
        assert!((t.gamma0 - 1.0 / u1).abs() < 1e-13);
    }

    #[test]
    fn quadrature_has_order_2s_minus_1_and_stages_order_s() {
        for s in [1, 3, 5, 7] {
            let t = RadauTableau::new(s);
            let b = &t.a[(s - 1) * s..];
            for k in 1..=2 * s - 1 {
                let q: f64 = (0..s).map(|j| b[j] * t.c[j].powi(k as i32 - 1)).sum();
                assert!((q - 1.0 / k as f64).abs() < 1e-13, "s={s} B({k}) {q}");
            }
            for i in 0..s {
                for k in 1..=s {
                    let q: f64 = (0..s)
                        .map(|j| t.a[i * s + j] * t.c[j].powi(k as i32 - 1))
                        .sum();
                    let want = t.c[i].powi(k as i32) / k as f64;
                    assert!((q - want).abs() < 1e-13, "s={s} C({k}) row {i}");
                }
            }
        }
    }

    #[test]
    fn gamma0_is_an_eigenvalue_and_the_estimator_has_order_s() {
        for s in [3, 5, 7] {
            let t = RadauTableau::new(s);
            assert!(shifted_det(s, &t.a, t.gamma0).abs() < 1e-12);
            // ŷ1 − y1 on y' = λ-free polynomial data: for f = k t^{k−1} (y = t^k) the
            // embedded solution is exact for k ≤ s, and z_j = c_j^k, f0 = [k = 1]
            for k in 1..=s {
                let z: Vec<f64> = t.c.iter().map(|c| c.powi(k as i32)).collect();
                let f0 = if k == 1 { 1.0 } else { 0.0 };
                let est = t.gamma0 * f0 + (0..s).map(|j| t.e[j] * z[j]).sum::<f64>();
                assert!(est.abs() < 1e-12, "s={s} k={k}: {est}");
            }
            // and not for k = s + 1
            let z: Vec<f64> = t.c.iter().map(|c| c.powi(s as i32 + 1)).collect();
            let est: f64 = (0..s).map(|j| t.e[j] * z[j]).sum();
            assert!(est.abs() > 1e-6, "s={s}: estimator exact one order too far");
        }
    }

    #[test]
    fn transformation_block_diagonalises_the_inverse() {
        for s in [3, 5, 7] {
            let t = RadauTableau::new(s);
            assert!((t.gamma_hat * t.gamma0 - 1.0).abs() < 1e-12, "s={s}");
            let lam = mat_mul(s, &t.tinv, &mat_mul(s, &t.ainv, &t.t));
            let mut want = vec![0.0; s * s];
            want[0] = t.gamma_hat;
            for (p, &(al, be)) in t.pairs.iter().enumerate() {
                let (a, b) = (1 + 2 * p, 2 + 2 * p);
                want[a * s + a] = al;
                want[b * s + b] = al;
                want[b * s + a] = be;
                want[a * s + b] = -be;
            }
            for m in 0..s * s {
                assert!(
                    (lam[m] - want[m]).abs() < 1e-10,
                    "s={s} entry {m}: {} vs {}",
                    lam[m],
                    want[m]
                );
            }
        }
        // radau5's published values: α ± iβ = (6 − 3^{1/3}·… ) — check via γ̂ and Σ eigenvalues = tr A⁻¹
        let t = RadauTableau::new(3);
        let tr: f64 = (0..3).map(|i| t.ainv[i * 3 + i]).sum();
        assert!((t.gamma_hat + 2.0 * t.pairs[0].0 - tr).abs() < 1e-12);
        assert!((t.pairs[0].0 - 2.681_082_873_627_752).abs() < 1e-12);
        assert!((t.pairs[0].1 - 3.050_430_199_247_411).abs() < 1e-12);
    }

    #[test]
    fn dense_coefficients_interpolate_the_stages() {
        for s in [3, 5, 7] {
            let t = RadauTableau::new(s);
            let z: Vec<f64> = (0..s).map(|j| (j as f64 + 0.3).sin()).collect();
            for i in 0..s {
                let val: f64 = (1..=s)
                    .map(|k| {
                        let r: f64 = (0..s).map(|j| t.dense[(k - 1) * s + j] * z[j]).sum();
                        r * nested_basis(k, t.c[i])
                    })
                    .sum();
                assert!((val - z[i]).abs() < 1e-12, "s={s} node {i}");
            }
        }
    }
}
