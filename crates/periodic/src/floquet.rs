//! Floquet multipliers of a periodic solution from its collocation Jacobian: the discretised
//! monodromy operator (Engelborghs, Luzyanina, in 't Hout & Roose 2000, SIAM J. Sci. Comput.
//! 22; DDE-BIFTOOL's `mult_app`).
//!
//! The variational equation `y' = T (A(s) y(s) + Σ_k B_k(s) y(s − τ_k/T))` is collocated on the
//! period `[0, 1]` with the same mesh, but the delayed values that fall into earlier periods
//! (wrap `w = −1, −2, …`) are taken from a history `Φ_1, Φ_2, …` (profiles of the previous
//! periods), and `y(0) = Φ_1(1)` replaces periodicity:
//!
//! ```text
//! J1 Y + Σ_j J0_j Φ_j = 0,      Y = −J1⁻¹ Σ_j J0_j Φ_j,     (Φ_1, Φ_2, …) ↦ (Y, Φ_1, …).
//! ```
//!
//! `J0_j` has nonzero columns only at the nodes that delayed points of period `−j` reach (and,
//! for `j = 1`, the end node), so the nonzero spectrum of the monodromy equals that of its
//! restriction to those nodes (`eig(U Vᵀ) \ {0} = eig(Vᵀ U) \ {0}`), the reduced monodromy
//! `M`, of the size of the referenced history (for LuGre at 80 intervals, degree 4: ~50 at
//! `τ/T ≈ 0.13`, ~550 at `τ/T ≈ 1.7`). One product `M v` is one solve with `J1`.
//!
//! The dominant multipliers come from Arnoldi's method on `M` (Saad, *Numerical Methods for
//! Large Eigenvalue Problems*, 2011, ch. 6): a Krylov basis from a fixed pseudo-random start,
//! orthogonalised twice by modified Gram–Schmidt, grown by 8 vectors at a time until every
//! Ritz value of modulus above [`ARNOLDI_RADIUS`] (0.25), and the next four below it, has a
//! residual `|h_{k+1,k} y_k| ≤ 1e-12 max(1, |θ|)`; those above the radius are the result.
//! Stability, the trivial and dominant multipliers and the crossings of the unit circle need
//! no more. A basis that becomes invariant gives all nonzero multipliers. The dense route —
//! `M` built with one solve per referenced node, all its eigenvalues by faer's QR — serves
//! reduced monodromies of at most 16 states, and is the fallback where Arnoldi does not
//! converge within 160 vectors or finds more than 32 Ritz values above the radius (a delay
//! of several periods with weak damping puts many multipliers near the unit circle). On
//! LuGre branches at t1 = 0.3 … 10 (4800 points) the two routes agree to 5e-11 on every
//! multiplier above the radius, none missed; at t1 = 10 (`M` of 491–548 states) the kc1 = 1
//! upper branch costs 0.15 s instead of 2.7 s (`docs/perf/periodic.md`).
//!
//! `J1` needs no sparse LU: its delayed points of wrap 0 lie earlier in the same period, so in
//! the node order it is block lower triangular, one diagonal block of `m·d` rows per interval
//! (the interval's collocation rows and its nodes after the first; the first block is the
//! initial condition). The solves are block forward substitution, interval by interval like
//! a time step of the collocation method, with a dense LU (partial pivoting) of each diagonal
//! block, all right-hand sides at once.

use crate::colloc::Entry;
use crate::mesh::Mesh;
use num_complex::Complex64;

/// The multipliers of one periodic solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Floquet {
    /// The multipliers of the discretised monodromy operator of modulus above
    /// [`ARNOLDI_RADIUS`] (all nonzero ones where the dense route or an invariant Krylov
    /// basis gives them; see the module doc), by decreasing modulus.
    pub multipliers: Vec<Complex64>,
    /// Index (into `multipliers`) of the trivial multiplier: the one closest to 1.
    pub trivial: usize,
    /// `|μ_trivial − 1|`: a measure of the discretisation error.
    pub trivial_defect: f64,
    /// The nontrivial multiplier of largest modulus; NaN where none was computed (every
    /// nontrivial multiplier lies inside [`ARNOLDI_RADIUS`], which Arnoldi does not resolve).
    pub dominant: Complex64,
    /// Nontrivial multipliers with `|μ| > 1 + threshold`, `threshold = max(trivial_defect,
    /// 1e-9)`: a multiplier closer to the circle than the trivial one's own error is not
    /// counted. (Ten times that error would count as stable the stick–slip orbits of the smoke
    /// config at L = 20 whose dominant multiplier lies 1.1–6.4 % outside the circle; at
    /// L = 160 every one of them is unstable.)
    pub n_unstable: usize,
}

impl Floquet {
    /// Stable: no nontrivial multiplier outside the unit circle (see [`Floquet::n_unstable`]).
    pub fn is_stable(&self) -> bool {
        self.n_unstable == 0
    }

    /// The nontrivial multipliers (all but the trivial one), by decreasing modulus.
    pub fn nontrivial(&self) -> impl Iterator<Item = Complex64> + '_ {
        self.multipliers
            .iter()
            .enumerate()
            .filter(move |(i, _)| *i != self.trivial)
            .map(|(_, m)| *m)
    }

    /// The nontrivial multiplier closest to `target` (real or complex).
    pub fn closest(&self, target: Complex64) -> Option<Complex64> {
        self.nontrivial()
            .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
    }

    /// The real nontrivial multiplier closest to `target` (`±1`), if any real one exists.
    /// "Real" means `|Im μ| ≤ 1e-9 max(1, |μ|)`.
    pub fn closest_real(&self, target: f64) -> Option<f64> {
        self.nontrivial()
            .filter(|m| m.im.abs() <= 1e-9 * m.norm().max(1.0))
            .map(|m| m.re)
            .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
    }
}

/// Multipliers from the collocation entries (with their wrap counts) of the solution: the
/// dense eigenvalues of the reduced monodromy when it is small, else Arnoldi (dense fallback).
pub(crate) fn from_entries(mesh: &Mesh, d: usize, entries: &[Entry]) -> Option<Floquet> {
    from_entries_by(mesh, d, entries, Route::Auto)
}

/// How the eigenvalues of the reduced monodromy are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Route {
    /// Dense up to [`DENSE_MAX`] states, else Arnoldi with the dense route as fallback.
    Auto,
    /// All eigenvalues of the dense matrix.
    #[cfg_attr(not(test), allow(dead_code))]
    Dense,
    /// Arnoldi only (`None` where it does not converge).
    #[cfg_attr(not(test), allow(dead_code))]
    Arnoldi,
}

pub(crate) fn from_entries_by(
    mesh: &Mesh,
    d: usize,
    entries: &[Entry],
    route: Route,
) -> Option<Floquet> {
    let op = Monodromy::new(mesh, d, entries)?;
    let mu = match route {
        Route::Dense => op.dense()?,
        Route::Arnoldi => op.arnoldi()?,
        Route::Auto if op.ns <= DENSE_MAX => op.dense()?,
        Route::Auto => match op.arnoldi() {
            Some(mu) => mu,
            None => op.dense()?,
        },
    };
    classify(mu)
}

/// Reduced monodromies up to this size are solved densely (all eigenvalues).
const DENSE_MAX: usize = 16;
/// Arnoldi returns every multiplier of modulus above this (the unit circle decides
/// stability; this leaves a margin for the ones that approach it).
pub const ARNOLDI_RADIUS: f64 = 0.25;
/// Ritz values below the radius that must converge too before the ones above are trusted.
const ARNOLDI_GUARD: usize = 4;
/// Relative residual of a converged Ritz pair.
const ARNOLDI_TOL: f64 = 1e-12;
/// Largest Krylov basis before the dense fallback.
const ARNOLDI_MAX: usize = 160;
/// More Ritz values above the radius than this (long delays with weak damping put many
/// multipliers near the unit circle): the dense route is cheaper.
const ARNOLDI_WANTED_MAX: usize = 32;

/// Trivial multiplier, dominant one and stability from the multipliers.
fn classify(mut mu: Vec<Complex64>) -> Option<Floquet> {
    if mu.is_empty() {
        return None;
    }
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    let one = Complex64::new(1.0, 0.0);
    let trivial = (0..mu.len())
        .min_by(|&a, &b| (mu[a] - one).norm().total_cmp(&(mu[b] - one).norm()))
        .unwrap_or(0);
    let trivial_defect = (mu[trivial] - one).norm();
    let threshold = trivial_defect.max(1e-9);
    let mut f = Floquet {
        dominant: Complex64::new(0.0, 0.0),
        n_unstable: 0,
        multipliers: mu,
        trivial,
        trivial_defect,
    };
    let dominant = f
        .nontrivial()
        .next()
        .unwrap_or(Complex64::new(f64::NAN, f64::NAN));
    let n_unstable = f
        .nontrivial()
        .filter(|m| m.norm() > 1.0 + threshold)
        .count();
    f.dominant = dominant;
    f.n_unstable = n_unstable;
    Some(f)
}

/// The reduced monodromy operator: the state is the history at the referenced nodes of the
/// periods `−1 … −kmax`; one application is one block forward substitution with `J1`.
struct Monodromy {
    /// `np`: the profile unknowns
    np: usize,
    /// `ns`: the size of the reduced state
    ns: usize,
    /// `J0` entries as `(row, state index, value)`
    j0: Vec<(usize, usize, f64)>,
    /// the state indices that `J0` touches
    touched: Vec<bool>,
    /// `(profile row, state index)` of the period-`−1` history nodes (the new profile)
    newest: Vec<(usize, usize)>,
    /// `(from, to)`: history of period `−j` becomes that of period `−j − 1`
    shift: Vec<(usize, usize)>,
    blocks: BlockLowerTriangular,
}

impl Monodromy {
    fn new(mesh: &Mesh, d: usize, entries: &[Entry]) -> Option<Self> {
        let np = mesh.nodes() * d;
        let last = mesh.nodes() - 1;
        let coll_rows = mesh.intervals() * mesh.degree() * d;
        // J1 triplets (rows: d initial-condition rows, then the collocation rows)
        let mut j1: Vec<(u32, u32, f64)> = Vec::with_capacity(entries.len() + d);
        // J0_j entries: (j, row, col, val)
        let mut j0: Vec<(usize, u32, u32, f64)> = Vec::new();
        for c in 0..d {
            j1.push((c as u32, c as u32, 1.0));
            j0.push((1, c as u32, (last * d + c) as u32, -1.0));
        }
        for e in entries {
            if (e.row as usize) >= coll_rows || (e.col as usize) >= np {
                continue;
            }
            let row = e.row + d as u32;
            if e.wrap == 0 {
                j1.push((row, e.col, e.val));
            } else {
                j0.push(((-e.wrap) as usize, row, e.col, e.val));
            }
        }
        let kmax = j0.iter().map(|e| e.0).max().unwrap_or(1);
        // referenced history nodes per period, closed under the shift
        let mut refs: Vec<Vec<bool>> = vec![vec![false; np]; kmax + 1];
        for e in &j0 {
            refs[e.0][e.2 as usize] = true;
        }
        for j in (1..kmax).rev() {
            let (head, tail) = refs.split_at_mut(j + 1);
            for (r, next) in head[j].iter_mut().zip(&tail[0]) {
                *r |= *next;
            }
        }
        // state index of (j, col)
        let mut index: Vec<Vec<usize>> = vec![vec![usize::MAX; np]; kmax + 1];
        let mut ns = 0;
        for j in 1..=kmax {
            for c in 0..np {
                if refs[j][c] {
                    index[j][c] = ns;
                    ns += 1;
                }
            }
        }
        if ns == 0 {
            return None;
        }
        let mut touched = vec![false; ns];
        let j0: Vec<(usize, usize, f64)> = j0
            .iter()
            .map(|e| {
                let s = index[e.0][e.2 as usize];
                touched[s] = true;
                (e.1 as usize, s, e.3)
            })
            .collect();
        let newest = (0..np)
            .filter(|&r| index[1][r] != usize::MAX)
            .map(|r| (r, index[1][r]))
            .collect();
        let mut shift = Vec::new();
        for pair in index[1..].windows(2) {
            for (&from, &to) in pair[0].iter().zip(&pair[1]) {
                if from != usize::MAX && to != usize::MAX {
                    shift.push((from, to));
                }
            }
        }
        let blocks = BlockLowerTriangular::new(mesh, d, &j1)?;
        Some(Self {
            np,
            ns,
            j0,
            touched,
            newest,
            shift,
            blocks,
        })
    }

    /// All nonzero eigenvalues of the dense reduced monodromy (one solve with `J1` per state
    /// element that `J0` touches).
    fn dense(&self) -> Option<Vec<Complex64>> {
        let (np, ns) = (self.np, self.ns);
        // right-hand sides −J0_j[:, c], one per state element that J0 touches
        let mut rhs = faer::Mat::<f64>::zeros(np, ns);
        for &(r, s, v) in &self.j0 {
            rhs[(r, s)] -= v;
        }
        self.blocks.solve_in_place(&mut rhs)?;
        let mut m = faer::Mat::<f64>::zeros(ns, ns);
        for &(r, t) in &self.newest {
            for s in 0..ns {
                if self.touched[s] {
                    m[(t, s)] = rhs[(r, s)];
                }
            }
        }
        for &(from, to) in &self.shift {
            m[(to, from)] = 1.0;
        }
        let eig = m.as_ref().eigenvalues().ok()?;
        Some(
            eig.into_iter()
                .map(|c| Complex64::new(c.re, c.im))
                .filter(|c| c.norm() > 0.0)
                .collect(),
        )
    }

    /// `out ← M v` (`work`: `np` scratch); `None` if the result is not finite.
    fn apply(&self, v: &[f64], out: &mut [f64], work: &mut [f64]) -> Option<()> {
        work.fill(0.0);
        for &(r, s, val) in &self.j0 {
            work[r] -= val * v[s];
        }
        self.blocks.solve_vec(work)?;
        out.fill(0.0);
        for &(r, t) in &self.newest {
            out[t] = work[r];
        }
        for &(from, to) in &self.shift {
            out[to] = v[from];
        }
        Some(())
    }

    /// The eigenvalues of modulus above [`ARNOLDI_RADIUS`] by Arnoldi's method (modified
    /// Gram–Schmidt, reorthogonalised, from a fixed pseudo-random start): the Ritz values of
    /// the growing Krylov basis are accepted when all of them above the radius and the next
    /// [`ARNOLDI_GUARD`] below it have relative residual `|h_{k+1,k} y_k| ≤ ARNOLDI_TOL`; all
    /// nonzero ones when the basis becomes invariant. `None` when the basis reaches
    /// [`ARNOLDI_MAX`] unconverged or more than [`ARNOLDI_WANTED_MAX`] Ritz values lie above
    /// the radius (the caller falls back to the dense route).
    fn arnoldi(&self) -> Option<Vec<Complex64>> {
        let n = self.ns;
        let kmax = n.min(ARNOLDI_MAX);
        let mut basis = vec![0.0; n * (kmax + 1)];
        let mut h = faer::Mat::<f64>::zeros(kmax + 1, kmax);
        // fixed start: splitmix64 in [−1, 1)
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        for x in &mut basis[..n] {
            seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            *x = (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
        }
        let norm0 = dot(&basis[..n], &basis[..n]).sqrt();
        basis[..n].iter_mut().for_each(|x| *x /= norm0);
        let mut work = vec![0.0; self.np];
        let mut next_check = 16.min(kmax);
        let mut hnorm2 = 0.0;
        for j in 0..kmax {
            let (done, rest) = basis.split_at_mut((j + 1) * n);
            let w = &mut rest[..n];
            self.apply(&done[j * n..], w, &mut work)?;
            for _ in 0..2 {
                for i in 0..=j {
                    let vi = &done[i * n..(i + 1) * n];
                    let c = dot(vi, w);
                    h[(i, j)] += c;
                    w.iter_mut().zip(vi).for_each(|(x, y)| *x -= c * y);
                }
            }
            let beta = dot(w, w).sqrt();
            hnorm2 += (0..=j).map(|i| h[(i, j)] * h[(i, j)]).sum::<f64>() + beta * beta;
            let k = j + 1;
            let invariant = beta <= 1e-14 * hnorm2.sqrt() || k == n;
            if !invariant {
                h[(k, j)] = beta;
                w.iter_mut().for_each(|x| *x /= beta);
            }
            if !(invariant || k >= next_check) {
                continue;
            }
            next_check = (k + 8).min(kmax);
            let hk = h.as_ref().submatrix(0, 0, k, k).to_owned();
            if invariant {
                let eig = hk.as_ref().eigenvalues().ok()?;
                return Some(
                    eig.into_iter()
                        .map(|c| Complex64::new(c.re, c.im))
                        .filter(|c| c.norm() > 0.0)
                        .collect(),
                );
            }
            let eig = hk.as_ref().eigen().ok()?;
            let (s, u) = (eig.S(), eig.U());
            let mut ritz: Vec<(Complex64, f64)> = (0..k)
                .map(|i| {
                    let col = u.col(i);
                    let norm = (0..k).map(|r| col[r].norm_sqr()).sum::<f64>().sqrt();
                    let theta = Complex64::new(s[i].re, s[i].im);
                    (theta, beta * col[k - 1].norm() / norm)
                })
                .collect();
            ritz.sort_by(|a, b| b.0.norm().total_cmp(&a.0.norm()));
            let wanted = ritz
                .iter()
                .take_while(|r| r.0.norm() > ARNOLDI_RADIUS)
                .count();
            if wanted > ARNOLDI_WANTED_MAX {
                return None;
            }
            let need = wanted + ARNOLDI_GUARD;
            if need < k
                && ritz[..need]
                    .iter()
                    .all(|r| r.1 <= ARNOLDI_TOL * r.0.norm().max(1.0))
            {
                return Some(ritz[..wanted].iter().map(|r| r.0).collect());
            }
        }
        None
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `J1` as block lower triangular: per interval, the dense diagonal block (LU with partial
/// pivoting) and the entries left of it.
struct BlockLowerTriangular {
    /// first row (= column) of each block, and the end
    starts: Vec<usize>,
    /// per block: LU factors (row-major, `s × s`) and the row permutation
    lu: Vec<(Vec<f64>, Vec<usize>)>,
    /// entries left of the diagonal blocks, `(row, col, val)`, by row
    lower: Vec<(usize, usize, f64)>,
    /// per block: the range of `lower` with rows in it
    lower_ranges: Vec<(usize, usize)>,
}

impl BlockLowerTriangular {
    /// `None` if an entry lies right of its diagonal block or a block is singular.
    fn new(mesh: &Mesh, d: usize, j1: &[(u32, u32, f64)]) -> Option<Self> {
        let m = mesh.degree();
        let nl = mesh.intervals();
        let mut starts = Vec::with_capacity(nl + 2);
        starts.push(0);
        for i in 0..=nl {
            starts.push((i * m + 1) * d);
        }
        let np = mesh.nodes() * d;
        debug_assert_eq!(starts[nl + 1], np);
        // block of each row
        let block_of = |r: usize| -> usize { if r < d { 0 } else { (r / d - 1) / m + 1 } };
        let nb = nl + 1;
        let mut dense: Vec<Vec<f64>> = (0..nb)
            .map(|b| {
                let s = starts[b + 1] - starts[b];
                vec![0.0; s * s]
            })
            .collect();
        let mut lower: Vec<(usize, usize, f64)> = Vec::with_capacity(j1.len());
        for &(r, c, v) in j1 {
            let (r, c) = (r as usize, c as usize);
            let b = block_of(r);
            let (lo, hi) = (starts[b], starts[b + 1]);
            if c >= hi {
                return None;
            }
            if c >= lo {
                let s = hi - lo;
                dense[b][(r - lo) * s + (c - lo)] += v;
            } else {
                lower.push((r, c, v));
            }
        }
        lower.sort_by_key(|e| e.0);
        let mut lower_ranges = Vec::with_capacity(nb);
        let mut k = 0;
        for b in 0..nb {
            let k0 = k;
            while k < lower.len() && lower[k].0 < starts[b + 1] {
                k += 1;
            }
            lower_ranges.push((k0, k));
        }
        let mut lu = Vec::with_capacity(nb);
        for (b, mut a) in dense.into_iter().enumerate() {
            let s = starts[b + 1] - starts[b];
            let perm = dense_lu(&mut a, s)?;
            lu.push((a, perm));
        }
        Some(Self {
            starts,
            lu,
            lower,
            lower_ranges,
        })
    }

    /// `X ← J1⁻¹ X`; `None` if the result is not finite.
    fn solve_in_place(&self, x: &mut faer::Mat<f64>) -> Option<()> {
        let (np, k) = (x.nrows(), x.ncols());
        // row-major copy: the updates are row operations over all right-hand sides
        let mut y = vec![0.0; np * k];
        for j in 0..k {
            for i in 0..np {
                y[i * k + j] = x[(i, j)];
            }
        }
        let mut tmp = vec![0.0; k];
        for (b, (a, perm)) in self.lu.iter().enumerate() {
            let lo = self.starts[b];
            let s = self.starts[b + 1] - lo;
            let (e0, e1) = self.lower_ranges[b];
            for &(r, c, v) in &self.lower[e0..e1] {
                let (head, tail) = y.split_at_mut(r * k);
                let src = &head[c * k..(c + 1) * k];
                for (t, u) in tail[..k].iter_mut().zip(src) {
                    *t -= v * u;
                }
            }
            let blk = &mut y[lo * k..(lo + s) * k];
            // row permutation
            for (i, &p) in perm.iter().enumerate() {
                if p != i {
                    let (ri, rp) = (i * k, p * k);
                    for j in 0..k {
                        blk.swap(ri + j, rp + j);
                    }
                }
            }
            // forward (unit lower), then backward (upper)
            for i in 0..s {
                for l in 0..i {
                    let f = a[i * s + l];
                    if f != 0.0 {
                        tmp.copy_from_slice(&blk[l * k..(l + 1) * k]);
                        for (t, u) in blk[i * k..(i + 1) * k].iter_mut().zip(&tmp) {
                            *t -= f * u;
                        }
                    }
                }
            }
            for i in (0..s).rev() {
                for l in i + 1..s {
                    let f = a[i * s + l];
                    if f != 0.0 {
                        tmp.copy_from_slice(&blk[l * k..(l + 1) * k]);
                        for (t, u) in blk[i * k..(i + 1) * k].iter_mut().zip(&tmp) {
                            *t -= f * u;
                        }
                    }
                }
                let piv = a[i * s + i];
                for t in &mut blk[i * k..(i + 1) * k] {
                    *t /= piv;
                }
            }
        }
        if y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        for j in 0..k {
            for i in 0..np {
                x[(i, j)] = y[i * k + j];
            }
        }
        Some(())
    }
}

impl BlockLowerTriangular {
    /// `x ← J1⁻¹ x` for one right-hand side; `None` if the result is not finite.
    fn solve_vec(&self, x: &mut [f64]) -> Option<()> {
        for (b, (a, perm)) in self.lu.iter().enumerate() {
            let lo = self.starts[b];
            let s = self.starts[b + 1] - lo;
            let (e0, e1) = self.lower_ranges[b];
            for &(r, c, v) in &self.lower[e0..e1] {
                x[r] -= v * x[c];
            }
            let blk = &mut x[lo..lo + s];
            for (i, &p) in perm.iter().enumerate() {
                blk.swap(i, p);
            }
            for i in 0..s {
                let row = &a[i * s..i * s + i];
                let t: f64 = row.iter().zip(&blk[..i]).map(|(f, y)| f * y).sum();
                blk[i] -= t;
            }
            for i in (0..s).rev() {
                let row = &a[i * s + i + 1..(i + 1) * s];
                let t: f64 = row.iter().zip(&blk[i + 1..]).map(|(f, y)| f * y).sum();
                blk[i] = (blk[i] - t) / a[i * s + i];
            }
        }
        x.iter().all(|v| v.is_finite()).then_some(())
    }
}

/// In-place LU with partial pivoting of the row-major `s × s` matrix `a` (unit lower factor
/// below the diagonal); returns the sequence of row swaps (`perm[i]`: the row swapped with
/// `i` at step `i`), `None` if a pivot is zero or not finite.
fn dense_lu(a: &mut [f64], s: usize) -> Option<Vec<usize>> {
    let mut perm = Vec::with_capacity(s);
    for i in 0..s {
        let p = (i..s)
            .max_by(|&x, &y| a[x * s + i].abs().total_cmp(&a[y * s + i].abs()))
            .unwrap_or(i);
        let piv = a[p * s + i];
        if !(piv.is_finite() && piv != 0.0) {
            return None;
        }
        if p != i {
            for j in 0..s {
                a.swap(i * s + j, p * s + j);
            }
        }
        perm.push(p);
        for r in i + 1..s {
            let f = a[r * s + i] / piv;
            a[r * s + i] = f;
            if f != 0.0 {
                for j in i + 1..s {
                    a[r * s + j] -= f * a[i * s + j];
                }
            }
        }
    }
    Some(perm)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    #[test]
    fn a_multiplier_outside_the_trivial_ones_error_is_unstable() {
        // the trivial multiplier off by 2e-3 (a coarse mesh): −1.01 lies five errors outside
        // the circle and counts (ten errors would have hidden it)
        let f = classify(vec![
            c(1.002, 0.0),
            c(-1.01, 0.0),
            c(0.3, 0.1),
            c(0.3, -0.1),
        ])
        .unwrap();
        assert!((f.trivial_defect - 2e-3).abs() < 1e-15);
        assert_eq!((f.n_unstable, f.is_stable()), (1, false));
        assert_eq!(f.dominant, c(-1.01, 0.0));
        // the trivial one is the multiplier closest to 1; 0.998 is inside the circle
        let g = classify(vec![c(0.998, 0.0), c(1.001, 0.0), c(0.5, 0.0)]).unwrap();
        assert_eq!(g.multipliers[g.trivial], c(1.001, 0.0));
        assert_eq!((g.n_unstable, g.is_stable()), (0, true));
        // an accurate trivial multiplier: anything beyond 1e-9 outside counts
        let h = classify(vec![c(1.0, 0.0), c(1.0 + 1e-7, 0.0), c(0.2, 0.0)]).unwrap();
        assert_eq!(h.n_unstable, 1);
    }
}
