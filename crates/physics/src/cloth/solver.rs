//! A symmetric positive definite matrix of 3×3 blocks with a fixed sparsity
//! pattern, and its sparse Cholesky factorisation with `faer`.
//!
//! The pattern (which vertex pairs couple) is fixed when the matrix is built:
//! the vertex pairs of every triangle and of every bending stencil, and the
//! contact pairs the cloth asks for. The symbolic analysis (elimination tree,
//! supernodes) is done then; each implicit step only refills the values and
//! refactors numerically, reusing the value buffer and the scratch memory, so
//! the hot loop does not allocate.
//!
//! The fill-reducing ordering (AMD) is computed on the graph of the vertices,
//! not of the scalar unknowns: nine times smaller, it keeps a vertex's three
//! unknowns together. The matrix is stored already in that order, as the
//! lower triangle faer's supernodal factorisation reads, so a factorisation
//! does not first permute the matrix (5–7 % of a hold when faer did it).
//! The callers see vertex indices only; a vertex's place in the order is
//! applied on the way in and out.
//!
//! Within a scalar column `3j + k` the rows of block `(i, j)` are contiguous,
//! so a block is addressed by the value index of its first row in each of its
//! three columns.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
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

/// Where block `(row, col)` (row ≥ col, in the factorisation order) lives in
/// the value array.
#[derive(Clone, Copy, Debug)]
struct BlockSlot {
    /// Value index of the block's first stored row in each of its three
    /// columns.
    first: [usize; 3],
    diagonal: bool,
}

/// A handle to a stored block, returned by [`BlockSpd::slot`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    index: usize,
    /// The stored block is the transpose of the one asked for.
    transposed: bool,
}

/// An SPD block matrix with a fixed pattern, its symbolic Cholesky analysis
/// and reusable numeric storage.
pub struct BlockSpd {
    n_blocks: usize,
    /// Each vertex's place in the factorisation order.
    position: Vec<usize>,
    /// The caller's scalar index of each stored scalar row.
    external: Vec<usize>,
    pattern: SymbolicSparseColMat<usize>,
    /// Sorted `(row, col)` block pairs with `row ≥ col`, in the
    /// factorisation order, and their slots.
    keys: Vec<(usize, usize)>,
    /// Where each block column starts in `keys` (its diagonal block).
    column_start: Vec<usize>,
    slots: Vec<BlockSlot>,
    /// Matrix values (lower triangle, CSC order).
    pub(crate) values: Vec<Real>,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<Real>,
    scratch: MemBuffer,
    /// The right-hand side in the factorisation order.
    permuted: Vec<Real>,
    factored: bool,
}

/// The symbolic Cholesky analysis of a block pattern (lower triangle), and
/// scratch for its factorisation and solves.
fn analyse(
    pattern: &SymbolicSparseColMat<usize>,
) -> Result<(SymbolicCholesky<usize>, MemBuffer), SolverError> {
    // In the identity order faer analyses the pattern as the upper
    // triangle, whatever the side: give it the transpose.
    let symbolic = factorize_symbolic_cholesky(
        transpose(pattern).as_ref(),
        Side::Upper,
        SymmetricOrdering::Identity,
        // faer picks the simplicial factorisation for a small cloth
        // (~500 vertices), which took twice as long as the supernodal
        // one there: a lift at a 3.5 cm edge, 3.4 s against 1.8 s.
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        },
    )
    .map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
    let req = symbolic
        .factorize_numeric_llt_scratch::<Real>(Par::Seq, Default::default())
        .or(symbolic.solve_in_place_scratch::<Real>(1, Par::Seq));
    let scratch = MemBuffer::try_new(req).map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
    Ok((symbolic, scratch))
}

/// faer's analysis is not `Clone`: a clone analyses the same pattern again
/// (deterministic, so the factor's layout is the same) and copies the values.
impl Clone for BlockSpd {
    fn clone(&self) -> Self {
        let (symbolic, scratch) =
            analyse(&self.pattern).expect("a pattern analysed once analyses again");
        BlockSpd {
            n_blocks: self.n_blocks,
            position: self.position.clone(),
            external: self.external.clone(),
            pattern: self.pattern.clone(),
            keys: self.keys.clone(),
            column_start: self.column_start.clone(),
            slots: self.slots.clone(),
            values: self.values.clone(),
            symbolic,
            factor: self.factor.clone(),
            scratch,
            permuted: self.permuted.clone(),
            factored: self.factored,
        }
    }
}

impl BlockSpd {
    /// The pattern with every diagonal block and the given off-diagonal block
    /// pairs (either order, duplicates allowed), ordered to reduce fill.
    pub fn new(
        n_blocks: usize,
        pairs: impl IntoIterator<Item = (usize, usize)>,
    ) -> Result<Self, SolverError> {
        let pairs: Vec<(usize, usize)> = pairs.into_iter().collect();
        let position = minimum_degree_order(n_blocks, &pairs)?;
        let at = &position;
        let mut keys: Vec<(usize, usize)> = (0..n_blocks).map(|i| (i, i)).collect();
        keys.extend(pairs.iter().map(|&(a, b)| {
            let (a, b) = (at[a], at[b]);
            (a.max(b), a.min(b))
        }));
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
        let mut column_start = Vec::with_capacity(n_blocks + 1);
        let mut start = 0;
        for c in 0..n_blocks {
            column_start.push(start);
            let end = start + keys[start..].iter().take_while(|k| k.1 == c).count();
            for k in 0..3 {
                for (s, &(r, _)) in keys[start..end].iter().enumerate() {
                    slots[start + s].first[k] = row_idx.len();
                    slots[start + s].diagonal = r == c;
                    let first_row = if r == c { k } else { 0 };
                    row_idx.extend((first_row..3).map(|q| 3 * r + q));
                }
                col_ptr.push(row_idx.len());
            }
            start = end;
        }
        column_start.push(start);
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let (symbolic, scratch) = analyse(&pattern)?;
        let mut external = vec![0; n];
        for (vertex, &p) in at.iter().enumerate() {
            for k in 0..3 {
                external[3 * p + k] = 3 * vertex + k;
            }
        }
        let nnz = pattern.row_idx().len();
        Ok(BlockSpd {
            n_blocks,
            position,
            external,
            factor: vec![0.0; symbolic.len_val()],
            values: vec![0.0; nnz],
            pattern,
            keys,
            column_start,
            slots,
            symbolic,
            scratch,
            permuted: vec![0.0; n],
            factored: false,
        })
    }

    /// Number of 3×3 block rows (vertices).
    pub fn n_blocks(&self) -> usize {
        self.n_blocks
    }

    /// The slot of block `(i, j)`; `None` if it is not in the pattern.
    pub fn slot(&self, i: usize, j: usize) -> Option<Slot> {
        let (pi, pj) = (self.position[i], self.position[j]);
        let (row, col) = (pi.max(pj), pi.min(pj));
        // A column holds a vertex's few later neighbours: a scan is quicker
        // than a search of the whole pattern.
        let column = self.column_start[col]..self.column_start[col + 1];
        self.keys[column.clone()]
            .iter()
            .position(|&(r, _)| r == row)
            .map(|k| Slot {
                index: column.start + k,
                transposed: pi < pj,
            })
    }

    /// Sets every value to zero.
    pub fn clear(&mut self) {
        self.values.fill(0.0);
        self.factored = false;
    }

    /// Adds `block` at `slot` (the block as seen at the position the slot was
    /// asked for). For a diagonal block only the lower triangle is read.
    #[inline]
    pub fn add(&mut self, slot: Slot, block: &Matrix3) {
        let s = self.slots[slot.index];
        for k in 0..3 {
            let first_row = if s.diagonal { k } else { 0 };
            for r in first_row..3 {
                let v = if slot.transposed {
                    block[(k, r)]
                } else {
                    block[(r, k)]
                };
                self.values[s.first[k] + r - first_row] += v;
            }
        }
    }

    /// Replaces the rows and columns of `block` by the identity (a fixed
    /// vertex: its update is zero when its right-hand side is zero).
    pub fn fix_block(&mut self, block: usize) {
        let p = self.position[block];
        let (lo, hi) = (self.column_start[p], self.column_start[p + 1]);
        for s in lo..hi {
            let slot = self.slots[s];
            for k in 0..3 {
                let first_row = if slot.diagonal { k } else { 0 };
                for r in first_row..3 {
                    self.values[slot.first[k] + r - first_row] =
                        if slot.diagonal && r == k { 1.0 } else { 0.0 };
                }
            }
        }
        // Blocks of the same row in earlier columns.
        for (s, &(r, c)) in self.keys[..lo].iter().enumerate() {
            if r == p && c != p {
                for k in 0..3 {
                    let f = self.slots[s].first[k];
                    self.values[f..f + 3].fill(0.0);
                }
            }
        }
    }

    /// `y = A x` using the stored lower triangle (for residuals and the
    /// contact coupling's conjugate gradients).
    pub fn multiply(&self, x: &[Real], y: &mut [Real]) {
        y.fill(0.0);
        let col_ptr = self.pattern.col_ptr();
        let row_idx = self.pattern.row_idx();
        for c in 0..3 * self.n_blocks {
            let xc = x[self.external[c]];
            let mut yc = 0.0;
            for p in col_ptr[c]..col_ptr[c + 1] {
                let r = row_idx[p];
                let a = self.values[p];
                let er = self.external[r];
                y[er] += a * xc;
                if r != c {
                    yc += a * x[er];
                }
            }
            y[self.external[c]] += yc;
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
                Side::Lower,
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
        for (p, &e) in self.permuted.iter_mut().zip(&self.external) {
            *p = rhs[e];
        }
        let n = rhs.len();
        let llt = LltRef::<usize, Real>::new(&self.symbolic, &self.factor);
        let stack = MemStack::new(&mut self.scratch);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.permuted, n, 1),
            Par::Seq,
            stack,
        );
        for (&p, &e) in self.permuted.iter().zip(&self.external) {
            rhs[e] = p;
        }
    }
}

/// The pattern of the transpose of `pattern` (square), rows sorted.
fn transpose(pattern: &SymbolicSparseColMat<usize>) -> SymbolicSparseColMat<usize> {
    let n = pattern.ncols();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    let mut t_ptr = vec![0; n + 1];
    for &r in row_idx {
        t_ptr[r + 1] += 1;
    }
    for c in 0..n {
        t_ptr[c + 1] += t_ptr[c];
    }
    let mut next = t_ptr.clone();
    let mut t_rows = vec![0; row_idx.len()];
    // Columns in increasing order, so each transposed column's rows come
    // out sorted.
    for c in 0..n {
        for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
            t_rows[next[r]] = c;
            next[r] += 1;
        }
    }
    SymbolicSparseColMat::new_checked(n, n, t_ptr, None, t_rows)
}

/// The approximate minimum degree order of the graph whose edges are
/// `pairs`: each vertex's place in it.
fn minimum_degree_order(
    n_blocks: usize,
    pairs: &[(usize, usize)],
) -> Result<Vec<usize>, SolverError> {
    // The upper triangle, sorted by column then row.
    let mut upper: Vec<(usize, usize)> = pairs
        .iter()
        .filter(|(a, b)| a != b)
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    upper.sort_unstable_by_key(|&(r, c)| (c, r));
    upper.dedup();
    let mut col_ptr = vec![0; n_blocks + 1];
    for &(_, c) in &upper {
        col_ptr[c + 1] += 1;
    }
    for c in 0..n_blocks {
        col_ptr[c + 1] += col_ptr[c];
    }
    let row_idx: Vec<usize> = upper.iter().map(|&(r, _)| r).collect();
    let graph = SymbolicSparseColMat::new_checked(n_blocks, n_blocks, col_ptr, None, row_idx);
    let mut forward = vec![0; n_blocks];
    let mut position = vec![0; n_blocks];
    let mut scratch = MemBuffer::try_new(amd::order_scratch::<usize>(n_blocks, upper.len()))
        .map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
    amd::order(
        &mut forward,
        &mut position,
        graph.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut scratch),
    )
    .map_err(|e| SolverError::Analysis(format!("{e:?}")))?;
    Ok(position)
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

    /// A 5 × 4 grid of vertices coupled to their neighbours and diagonals,
    /// as a cloth's: the minimum degree order is not the identity, so this
    /// exercises the storage in the factorisation order.
    #[test]
    fn solves_a_grid_system_in_its_own_order() {
        let (w, h) = (5, 4);
        let n = w * h;
        let mut pairs = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if x + 1 < w {
                    pairs.push((i, i + 1));
                }
                if y + 1 < h {
                    pairs.push((i + w, i));
                    if x + 1 < w {
                        pairs.push((i, i + w + 1));
                    }
                }
            }
        }
        let mut a = BlockSpd::new(n, pairs.iter().copied()).unwrap();
        assert!(a.position.iter().enumerate().any(|(i, &p)| i != p));
        let mut dense = nalgebra::DMatrix::<Real>::zeros(3 * n, 3 * n);
        let block = |k: usize| {
            let t = k as Real;
            Matrix3::new(
                -0.5,
                0.1 * t.sin(),
                0.05,
                0.2 * t.cos(),
                -0.6,
                0.1,
                0.0,
                0.15 * t.sin(),
                -0.4,
            )
        };
        for (k, &(i, j)) in pairs.iter().enumerate() {
            a.add(a.slot(i, j).unwrap(), &block(k));
            dense.view_mut((3 * i, 3 * j), (3, 3)).copy_from(&block(k));
            dense
                .view_mut((3 * j, 3 * i), (3, 3))
                .copy_from(&block(k).transpose());
        }
        for i in 0..n {
            // Diagonally dominant, so positive definite.
            let d = Matrix3::new(9.0, 0.5, 0.2, 0.5, 8.0, 0.3, 0.2, 0.3, 10.0)
                * (1.0 + 0.1 * i as Real);
            a.add(a.slot(i, i).unwrap(), &d);
            dense.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&d);
        }
        let b: Vec<Real> = (0..3 * n).map(|i| (i as Real * 0.7).cos()).collect();
        let mut y = vec![0.0; 3 * n];
        a.multiply(&b, &mut y);
        let y_ref = &dense * nalgebra::DVector::from_vec(b.clone());
        let x_ref = dense
            .clone()
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b.clone()));
        a.factorize().unwrap();
        let mut x = b.clone();
        a.solve_in_place(&mut x);
        for i in 0..3 * n {
            assert!((y[i] - y_ref[i]).abs() < 1e-10);
            assert!((x[i] - x_ref[i]).abs() < 1e-10);
        }
        // A fixed vertex: its rows and columns become the identity's.
        let fixed = 7;
        a.fix_block(fixed);
        for k in 0..3 * n {
            for q in 3 * fixed..3 * fixed + 3 {
                dense[(k, q)] = if k == q { 1.0 } else { 0.0 };
                dense[(q, k)] = dense[(k, q)];
            }
        }
        let mut b = b;
        b[3 * fixed..3 * fixed + 3].fill(0.0);
        let x_ref = dense
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b.clone()));
        a.factorize().unwrap();
        let mut x = b;
        a.solve_in_place(&mut x);
        for i in 0..3 * n {
            assert!((x[i] - x_ref[i]).abs() < 1e-10);
        }
        assert!(x[3 * fixed..3 * fixed + 3].iter().all(|v| *v == 0.0));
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
