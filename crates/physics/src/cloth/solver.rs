//! A symmetric positive definite matrix of 3×3 blocks with a fixed sparsity
//! pattern, and its sparse Cholesky factorisation with `faer`.
//!
//! The pattern (which vertex pairs couple) is fixed when the cloth is built:
//! the vertex pairs of every triangle and of every bending stencil. The
//! symbolic analysis (fill-reducing AMD ordering, elimination tree,
//! supernodes) is done once in [`BlockSpd::new`]; each implicit step only
//! refills the values and refactors numerically, reusing the value buffer and
//! the scratch memory, so the hot loop does not allocate.
//!
//! Only the upper triangle is stored (CSC, `Side::Upper`). Within a scalar
//! column `3j + k` the rows of block `(i, j)` are contiguous, so a block is
//! addressed by the value index of its first row in each of its three columns.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use drape_geom::{Matrix3, Real};

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The matrix was not positive definite (a bug in the Hessian projection,
    /// or non-finite input).
    #[error("the implicit system matrix is not positive definite (non-finite positions?)")]
    NotPositiveDefinite,
    /// faer refused the structure (out of memory).
    #[error("sparse Cholesky analysis failed: {0}")]
    Analysis(String),
}

/// Where block `(row, col)` (row ≤ col) lives in the value array.
#[derive(Clone, Copy, Debug)]
struct BlockSlot {
    /// Value index of the block's first row in each of its three columns.
    first: [usize; 3],
    diagonal: bool,
}

/// A handle to a stored block, returned by [`BlockSpd::slot`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    index: usize,
    /// The caller asked for `(i, j)` with `i > j`: the stored block is the
    /// transpose.
    transposed: bool,
}

/// An SPD block matrix with a fixed pattern, its symbolic Cholesky analysis
/// and reusable numeric storage.
pub struct BlockSpd {
    n_blocks: usize,
    pattern: SymbolicSparseColMat<usize>,
    /// Sorted `(row, col)` block pairs with `row ≤ col`, and their slots.
    keys: Vec<(usize, usize)>,
    slots: Vec<BlockSlot>,
    /// Matrix values (upper triangle, CSC order).
    pub(crate) values: Vec<Real>,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<Real>,
    scratch: MemBuffer,
    factored: bool,
}

impl BlockSpd {
    /// The pattern with every diagonal block and the given off-diagonal block
    /// pairs (either order, duplicates allowed).
    pub fn new(
        n_blocks: usize,
        pairs: impl IntoIterator<Item = (usize, usize)>,
    ) -> Result<Self, SolverError> {
        let mut keys: Vec<(usize, usize)> = (0..n_blocks).map(|i| (i, i)).collect();
        keys.extend(pairs.into_iter().map(|(a, b)| (a.min(b), a.max(b))));
        // Column-major order: by column block, then row block.
        keys.sort_unstable_by_key(|&(r, c)| (c, r));
        keys.dedup();
        let n = 3 * n_blocks;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut slots = vec![
            BlockSlot {
                first: [0; 3],
                diagonal: false
            };
            keys.len()
        ];
        col_ptr.push(0);
        let mut start = 0;
        for c in 0..n_blocks {
            let end = start + keys[start..].iter().take_while(|k| k.1 == c).count();
            for k in 0..3 {
                for (s, &(r, _)) in keys[start..end].iter().enumerate() {
                    slots[start + s].first[k] = row_idx.len();
                    slots[start + s].diagonal = r == c;
                    let rows = if r == c { k + 1 } else { 3 };
                    row_idx.extend((0..rows).map(|q| 3 * r + q));
                }
                col_ptr.push(row_idx.len());
            }
            start = end;
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Upper,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
        let req = symbolic
            .factorize_numeric_llt_scratch::<Real>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<Real>(1, Par::Seq));
        let scratch =
            MemBuffer::try_new(req).map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
        let nnz = pattern.row_idx().len();
        Ok(BlockSpd {
            n_blocks,
            factor: vec![0.0; symbolic.len_val()],
            values: vec![0.0; nnz],
            pattern,
            keys,
            slots,
            symbolic,
            scratch,
            factored: false,
        })
    }

    /// Number of 3×3 block rows (vertices).
    pub fn n_blocks(&self) -> usize {
        self.n_blocks
    }

    /// The slot of block `(i, j)`; `None` if it is not in the pattern.
    pub fn slot(&self, i: usize, j: usize) -> Option<Slot> {
        let key = (i.min(j), i.max(j));
        self.keys
            .binary_search_by_key(&(key.1, key.0), |&(r, c)| (c, r))
            .ok()
            .map(|index| Slot {
                index,
                transposed: i > j,
            })
    }

    /// Sets every value to zero.
    pub fn clear(&mut self) {
        self.values.fill(0.0);
        self.factored = false;
    }

    /// Adds `block` at `slot` (the block as seen at the position the slot was
    /// asked for). For a diagonal block only the upper triangle is read.
    #[inline]
    pub fn add(&mut self, slot: Slot, block: &Matrix3) {
        let s = self.slots[slot.index];
        for k in 0..3 {
            let rows = if s.diagonal { k + 1 } else { 3 };
            for r in 0..rows {
                let v = if slot.transposed {
                    block[(k, r)]
                } else {
                    block[(r, k)]
                };
                self.values[s.first[k] + r] += v;
            }
        }
    }

    /// Adds `value` to the diagonal entry of scalar row `3 * block + axis`.
    #[inline]
    pub fn add_diagonal(&mut self, block: usize, axis: usize, value: Real) {
        let s = self.slots[self.diagonal_slot(block)];
        self.values[s.first[axis] + axis] += value;
    }

    fn diagonal_slot(&self, block: usize) -> usize {
        self.keys
            .binary_search_by_key(&(block, block), |&(r, c)| (c, r))
            .expect("every diagonal block is in the pattern")
    }

    /// Replaces the rows and columns of `block` by the identity (a fixed
    /// vertex: its update is zero when its right-hand side is zero).
    pub fn fix_block(&mut self, block: usize) {
        let lo = self.keys.partition_point(|&(_, c)| c < block);
        let hi = self.keys.partition_point(|&(_, c)| c <= block);
        for s in lo..hi {
            let slot = self.slots[s];
            for k in 0..3 {
                let rows = if slot.diagonal { k + 1 } else { 3 };
                for r in 0..rows {
                    self.values[slot.first[k] + r] =
                        if slot.diagonal && r == k { 1.0 } else { 0.0 };
                }
            }
        }
        // Blocks of the same row in later columns.
        for (s, &(r, c)) in self.keys.iter().enumerate() {
            if r == block && c != block {
                for k in 0..3 {
                    let f = self.slots[s].first[k];
                    self.values[f..f + 3].fill(0.0);
                }
            }
        }
    }

    /// `y = A x` using the stored upper triangle (for tests and residuals).
    pub fn multiply(&self, x: &[Real], y: &mut [Real]) {
        y.fill(0.0);
        let col_ptr = self.pattern.col_ptr();
        let row_idx = self.pattern.row_idx();
        for c in 0..3 * self.n_blocks {
            for p in col_ptr[c]..col_ptr[c + 1] {
                let r = row_idx[p];
                let a = self.values[p];
                y[r] += a * x[c];
                if r != c {
                    y[c] += a * x[r];
                }
            }
        }
    }

    /// Numeric Cholesky factorisation of the current values.
    pub fn factorize(&mut self) -> Result<(), SolverError> {
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let stack = MemStack::new(&mut self.scratch);
        self.symbolic
            .factorize_numeric_llt::<Real>(
                &mut self.factor,
                a,
                Side::Upper,
                Default::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|_| SolverError::NotPositiveDefinite)?;
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = rhs` in place with the last factorisation.
    pub fn solve_in_place(&mut self, rhs: &mut [Real]) {
        assert!(self.factored, "factorize before solving");
        let n = rhs.len();
        let llt = LltRef::<usize, Real>::new(&self.symbolic, &self.factor);
        let stack = MemStack::new(&mut self.scratch);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            stack,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small SPD block system solved against a dense reference.
    #[test]
    fn solves_block_tridiagonal_system() {
        let n = 5;
        let mut a = BlockSpd::new(n, (0..n - 1).map(|i| (i + 1, i))).unwrap();
        let diag = Matrix3::new(4.0, 1.0, 0.0, 1.0, 5.0, 0.5, 0.0, 0.5, 6.0);
        let off = Matrix3::new(-1.0, 0.2, 0.0, 0.1, -1.0, 0.0, 0.3, 0.0, -1.0);
        let mut dense = nalgebra::DMatrix::<Real>::zeros(3 * n, 3 * n);
        for i in 0..n {
            a.add(a.slot(i, i).unwrap(), &diag);
            dense.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&diag);
            if i + 1 < n {
                // Add as (i+1, i) to exercise the transposed path.
                a.add(a.slot(i + 1, i).unwrap(), &off.transpose());
                dense.view_mut((3 * i, 3 * i + 3), (3, 3)).copy_from(&off);
                dense
                    .view_mut((3 * i + 3, 3 * i), (3, 3))
                    .copy_from(&off.transpose());
            }
        }
        let b: Vec<Real> = (0..3 * n).map(|i| (i as Real).sin() + 1.0).collect();
        let mut y = vec![0.0; 3 * n];
        let x_ref = dense
            .clone()
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b.clone()));
        a.multiply(x_ref.as_slice(), &mut y);
        for i in 0..3 * n {
            assert!((y[i] - b[i]).abs() < 1e-10);
        }
        a.factorize().unwrap();
        let mut x = b.clone();
        a.solve_in_place(&mut x);
        for i in 0..3 * n {
            assert!((x[i] - x_ref[i]).abs() < 1e-10);
        }
    }

    #[test]
    fn fixed_block_gets_zero_update() {
        let mut a = BlockSpd::new(3, [(0, 1), (1, 2)]).unwrap();
        for i in 0..3 {
            a.add(a.slot(i, i).unwrap(), &(Matrix3::identity() * 3.0));
        }
        a.add(a.slot(0, 1).unwrap(), &(Matrix3::identity() * -1.0));
        a.add(a.slot(1, 2).unwrap(), &(Matrix3::identity() * -1.0));
        a.fix_block(1);
        a.factorize().unwrap();
        let mut x = vec![1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0];
        a.solve_in_place(&mut x);
        assert!(x[3..6].iter().all(|v| v.abs() < 1e-14));
        assert!((x[0] - 1.0 / 3.0).abs() < 1e-12 && (x[6] - 2.0 / 3.0).abs() < 1e-12);
    }
}
