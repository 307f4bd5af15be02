//! Sparse LU of the collocation Jacobian (faer's supernodal LU with partial pivoting, column
//! order by COLAMD). The symbolic factorisation is kept and reused as long as the pattern of
//! the assembled entries is unchanged (same mesh, same intervals of the delayed points); the
//! numeric factors and the scratch memory of the factorisation are reused across
//! factorisations. When the pattern changes (a delayed point moves to another interval, the
//! mesh is adapted) at the same size, the column order is kept too and only the elimination
//! tree and the supernodal structure are recomputed: a fresh COLAMD order is computed when the
//! size changes or when the kept order would give a factor more than 10 % larger (by the
//! column counts of the Cholesky factor of `AᵀA`, which bound those of `L + U`) than the
//! order it came from did.
//!
//! The supernodal variant is forced: each collocation row couples to the interval one delay
//! earlier, which fills the factors into dense blocks that the supernodal kernels (dense
//! matrix products on the supernodes) handle several times faster than the column-by-column
//! simplicial LU.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::lu::supernodal::{
    SupernodalLu, SymbolicSupernodalLu, factorize_supernodal_numeric_lu,
    factorize_supernodal_numeric_lu_scratch, factorize_supernodal_symbolic_lu,
    factorize_supernodal_symbolic_lu_scratch, solve_in_place_scratch,
};
use faer::sparse::linalg::{colamd, qr};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par};

/// A factorisation failure (a numerically singular matrix).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Singular;

/// Assembles `(row, col, value)` triplets into CSC with a cached pattern and factorises.
#[derive(Default)]
pub(crate) struct SparseSolver {
    keys: Vec<(u32, u32)>,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// position in `val` of each triplet
    slot: Vec<usize>,
    val: Vec<f64>,
    /// the transpose (CSC of `Aᵀ`) and the position in it of each entry of `val`
    t_col_ptr: Vec<usize>,
    t_row_idx: Vec<usize>,
    t_pos: Vec<usize>,
    t_val: Vec<f64>,
    /// the column order (COLAMD) and its inverse, for matrices of size `order_n`
    col_fwd: Vec<usize>,
    col_inv: Vec<usize>,
    order_n: usize,
    /// the factor size estimate of the pattern the order was computed for
    order_fill: usize,
    symbolic: Option<SymbolicSupernodalLu<usize>>,
    numeric: SupernodalLu<usize, f64>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    /// whether `numeric` holds the factors of the last matrix
    factored: bool,
    /// scratch of the numeric factorisation
    mem: Option<MemBuffer>,
    /// scratch of a one-column solve
    solve_mem: std::cell::RefCell<Option<MemBuffer>>,
    /// symbolic factorisations computed (statistics)
    pub symbolic_count: usize,
    /// COLAMD orders computed (statistics)
    pub order_count: usize,
}

impl SparseSolver {
    /// Factorise the `n × n` matrix given by `triplets` (duplicates are summed).
    pub fn factor(&mut self, n: usize, triplets: &[(u32, u32, f64)]) -> Result<(), Singular> {
        self.factored = false;
        let same = n == self.n
            && self.keys.len() == triplets.len()
            && self
                .keys
                .iter()
                .zip(triplets)
                .all(|(k, t)| k.0 == t.0 && k.1 == t.1);
        if !same {
            self.build_pattern(n, triplets)?;
        }
        self.val.fill(0.0);
        for (t, &s) in triplets.iter().zip(&self.slot) {
            self.val[s] += t.2;
        }
        if self.val.iter().any(|v| !v.is_finite()) {
            return Err(Singular);
        }
        for (k, &t) in self.t_pos.iter().enumerate() {
            self.t_val[t] = self.val[k];
        }
        let symbolic = self.symbolic.as_ref().ok_or(Singular)?;
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(sym, &self.val);
        let tsym =
            SymbolicSparseColMatRef::new_checked(n, n, &self.t_col_ptr, None, &self.t_row_idx);
        let tmat = SparseColMatRef::new(tsym, &self.t_val);
        let mem = self.mem.as_mut().ok_or(Singular)?;
        self.row_fwd.resize(n, 0);
        self.row_inv.resize(n, 0);
        let col_perm = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
        factorize_supernodal_numeric_lu(
            &mut self.row_fwd,
            &mut self.row_inv,
            &mut self.numeric,
            mat,
            tmat,
            col_perm,
            symbolic,
            Par::Seq,
            MemStack::new(mem),
            Default::default(),
        )
        .map_err(|_| Singular)?;
        self.factored = true;
        Ok(())
    }

    fn build_pattern(&mut self, n: usize, triplets: &[(u32, u32, f64)]) -> Result<(), Singular> {
        self.symbolic = None;
        self.n = n;
        self.keys = triplets.iter().map(|t| (t.0, t.1)).collect();
        // triplet indices by column (counting sort), then by row within each column
        let mut start = vec![0usize; n + 1];
        for t in triplets {
            start[t.1 as usize + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut order = vec![0usize; triplets.len()];
        let mut next = start.clone();
        for (i, t) in triplets.iter().enumerate() {
            order[next[t.1 as usize]] = i;
            next[t.1 as usize] += 1;
        }
        for c in 0..n {
            order[start[c]..start[c + 1]].sort_unstable_by_key(|&i| triplets[i].0);
        }
        self.col_ptr = vec![0; n + 1];
        self.row_idx.clear();
        self.slot = vec![0; triplets.len()];
        let mut last: Option<(u32, u32)> = None;
        for &i in &order {
            let key = (triplets[i].1, triplets[i].0);
            if last != Some(key) {
                self.row_idx.push(key.1 as usize);
                self.col_ptr[key.0 as usize + 1] += 1;
                last = Some(key);
            }
            self.slot[i] = self.row_idx.len() - 1;
        }
        for c in 0..n {
            self.col_ptr[c + 1] += self.col_ptr[c];
        }
        self.val = vec![0.0; self.row_idx.len()];
        // the transpose: entries of column c land in rows in increasing c (sorted)
        let nnz = self.row_idx.len();
        self.t_col_ptr = vec![0; n + 1];
        for &r in &self.row_idx {
            self.t_col_ptr[r + 1] += 1;
        }
        for r in 0..n {
            self.t_col_ptr[r + 1] += self.t_col_ptr[r];
        }
        let mut next = self.t_col_ptr.clone();
        self.t_row_idx = vec![0; nnz];
        self.t_pos = vec![0; nnz];
        for c in 0..n {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[k];
                self.t_row_idx[next[r]] = c;
                self.t_pos[k] = next[r];
                next[r] += 1;
            }
        }
        self.t_val = vec![0.0; nnz];
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let tsym =
            SymbolicSparseColMatRef::new_checked(n, n, &self.t_col_ptr, None, &self.t_row_idx);
        let req = StackReq::any_of(&[
            colamd::order_scratch::<usize>(n, n, nnz),
            StackReq::all_of(&[
                StackReq::new::<usize>(n).array(4),
                StackReq::any_of(&[
                    qr::col_etree_scratch::<usize>(n, n),
                    qr::postorder_scratch::<usize>(n),
                    qr::column_counts_aat_scratch::<usize>(n, n),
                    factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
                ]),
            ]),
        ]);
        let mut buf = MemBuffer::try_new(req).map_err(|_| Singular)?;
        let mut fresh = self.order_n != n;
        let (mut etree, mut post) = (vec![0usize; n], vec![0usize; n]);
        let (mut col_counts, mut min_col) = (vec![0usize; n], vec![0usize; n]);
        let symbolic = loop {
            if fresh {
                self.col_fwd = vec![0; n];
                self.col_inv = vec![0; n];
                colamd::order(
                    &mut self.col_fwd,
                    &mut self.col_inv,
                    sym,
                    colamd::Control::default(),
                    MemStack::new(&mut buf),
                )
                .map_err(|_| Singular)?;
                self.order_count += 1;
            }
            let col_perm = PermRef::new_checked(&self.col_fwd, &self.col_inv, n);
            let tree = qr::col_etree(sym, Some(col_perm), &mut etree, MemStack::new(&mut buf));
            qr::postorder(&mut post, tree, MemStack::new(&mut buf));
            qr::column_counts_ata(
                &mut col_counts,
                &mut min_col,
                tsym,
                Some(col_perm),
                tree,
                &post,
                MemStack::new(&mut buf),
            );
            let fill: usize = col_counts.iter().sum();
            if !fresh && 10 * fill > 11 * self.order_fill {
                fresh = true;
                continue;
            }
            if fresh {
                self.order_fill = fill;
                self.order_n = n;
            }
            break factorize_supernodal_symbolic_lu(
                sym,
                Some(col_perm),
                &min_col,
                tree,
                &col_counts,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|_| Singular)?;
        };
        self.symbolic_count += 1;
        let req =
            factorize_supernodal_numeric_lu_scratch::<usize, f64>(&symbolic, Default::default());
        self.mem = Some(MemBuffer::try_new(req).map_err(|_| Singular)?);
        let req = solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq);
        *self.solve_mem.borrow_mut() = Some(MemBuffer::try_new(req).map_err(|_| Singular)?);
        self.symbolic = Some(symbolic);
        Ok(())
    }

    fn perms(&self) -> Option<(PermRef<'_, usize>, PermRef<'_, usize>)> {
        let n = self.n;
        self.factored.then(|| {
            (
                PermRef::new_checked(&self.row_fwd, &self.row_inv, n),
                PermRef::new_checked(&self.col_fwd, &self.col_inv, n),
            )
        })
    }

    /// Solve `A x = b` in place for the columns of `b`.
    pub fn solve_in_place(&self, b: &mut Mat<f64>) {
        self.solve_impl(b, false);
    }

    /// Solve `Aᵀ x = b` in place for the columns of `b`.
    pub fn solve_transpose_in_place(&self, b: &mut Mat<f64>) {
        self.solve_impl(b, true);
    }

    fn solve_impl(&self, b: &mut Mat<f64>, transpose: bool) {
        let Some((row, col)) = self.perms() else {
            return;
        };
        let req = solve_in_place_scratch::<usize, f64>(self.n, b.ncols(), Par::Seq);
        let Ok(mut mem) = MemBuffer::try_new(req) else {
            return;
        };
        let stack = MemStack::new(&mut mem);
        if transpose {
            self.numeric.solve_transpose_in_place_with_conj(
                row,
                col,
                Conj::No,
                b.as_mut(),
                Par::Seq,
                stack,
            );
        } else {
            self.numeric
                .solve_in_place_with_conj(row, col, Conj::No, b.as_mut(), Par::Seq, stack);
        }
    }

    /// Solve `A x = b` for one right-hand side, in place.
    pub fn solve_vec(&self, b: &mut [f64]) {
        let Some((row, col)) = self.perms() else {
            return;
        };
        let mut mem = self.solve_mem.borrow_mut();
        let Some(mem) = mem.as_mut() else {
            return;
        };
        let n = b.len();
        let x = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        self.numeric
            .solve_in_place_with_conj(row, col, Conj::No, x, Par::Seq, MemStack::new(mem));
    }
}
