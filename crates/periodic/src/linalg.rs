//! Sparse LU of the collocation Jacobian (faer's supernodal LU with COLAMD ordering and partial
//! pivoting). The symbolic factorisation is kept and reused as long as the pattern of the
//! assembled entries is unchanged (same mesh, same intervals of the delayed points); the numeric
//! factors and the scratch memory of the factorisation are reused across factorisations.
//!
//! The supernodal variant is forced: each collocation row couples to the interval one delay
//! earlier, which fills the factors into dense blocks that the supernodal kernels (dense
//! matrix products on the supernodes) handle several times faster than the column-by-column
//! simplicial LU that faer's automatic choice picks for these matrices.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{
    LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu,
};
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
    symbolic: Option<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    /// whether `numeric` holds the factors of the last matrix
    factored: bool,
    /// scratch of the numeric factorisation
    mem: Option<MemBuffer>,
    /// scratch of a one-column solve
    solve_mem: std::cell::RefCell<Option<MemBuffer>>,
    /// symbolic factorisations computed (statistics)
    pub symbolic_count: usize,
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
        let symbolic = self.symbolic.as_ref().ok_or(Singular)?;
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(sym, &self.val);
        let mem = self.mem.as_mut().ok_or(Singular)?;
        symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                mat,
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
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(sym, params).map_err(|_| Singular)?;
        self.symbolic_count += 1;
        let req = symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
        self.mem = Some(MemBuffer::try_new(req).map_err(|_| Singular)?);
        let req = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        *self.solve_mem.borrow_mut() = Some(MemBuffer::try_new(req).map_err(|_| Singular)?);
        self.symbolic = Some(symbolic);
        Ok(())
    }

    fn lu(&self) -> Option<LuRef<'_, usize, f64>> {
        let symbolic = self.symbolic.as_ref()?;
        self.factored
            .then(|| LuRef::new_unchecked(symbolic, &self.numeric))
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
        let Some(lu) = self.lu() else {
            return;
        };
        let req = lu
            .symbolic()
            .solve_in_place_scratch::<f64>(b.ncols(), Par::Seq);
        let Ok(mut mem) = MemBuffer::try_new(req) else {
            return;
        };
        let stack = MemStack::new(&mut mem);
        if transpose {
            lu.solve_transpose_in_place_with_conj(Conj::No, b.as_mut(), Par::Seq, stack);
        } else {
            lu.solve_in_place_with_conj(Conj::No, b.as_mut(), Par::Seq, stack);
        }
    }

    /// Solve `A x = b` for one right-hand side, in place.
    pub fn solve_vec(&self, b: &mut [f64]) {
        let Some(lu) = self.lu() else {
            return;
        };
        let mut mem = self.solve_mem.borrow_mut();
        let Some(mem) = mem.as_mut() else {
            return;
        };
        let n = b.len();
        let x = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        lu.solve_in_place_with_conj(Conj::No, x, Par::Seq, MemStack::new(mem));
    }
}
