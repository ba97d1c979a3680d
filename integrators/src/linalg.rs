//! Linear solvers: a dense LU with partial pivoting on column-major storage,
//! as free functions on caller-owned buffers (the engine's per-cluster
//! constraint and reduced-mass solves) and as [`DenseLu`] for the Newton
//! iteration matrix `M = I - c J` of small systems (with blocked solves), and
//! faer's sparse LU with a symbolic factorisation computed once (large sparse
//! systems). None allocates when refactored or solved.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

use crate::problem::SparsityPattern;

/// Factors the `n x n` column-major matrix `a` in place (`a = P L U`, unit
/// lower `L` below the diagonal, `U` on and above). Returns the index of a
/// zero (or non-finite) pivot column on failure.
/// A pivot counts as zero if it is not above `1e-14` times the largest
/// entry of `a` (or not finite). Sizes 1 to 8 run the fixed-size kernel
/// [`lu_factor_fixed`] (same pivoting and arithmetic, same bits).
/// Inlined: where `n` is a constant at the call site (the engine's
/// fixed-size cluster kernels) the dispatch folds to that one kernel.
#[inline(always)]
pub fn lu_factor_in_place(a: &mut [f64], n: usize, piv: &mut [usize]) -> Result<(), usize> {
    match n {
        1 => lu_factor_fixed::<1>(a, piv),
        2 => lu_factor_fixed::<2>(a, piv),
        3 => lu_factor_fixed::<3>(a, piv),
        4 => lu_factor_fixed::<4>(a, piv),
        5 => lu_factor_fixed::<5>(a, piv),
        6 => lu_factor_fixed::<6>(a, piv),
        7 => lu_factor_fixed::<7>(a, piv),
        8 => lu_factor_fixed::<8>(a, piv),
        _ => {
            let scale = a[..n * n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            factor_impl(a, n, piv, scale * 1e-14)
        }
    }
}

/// [`lu_factor_in_place`] for a size `N` known at compile time: the same
/// kernel with the size a constant, inlined into its caller (the loops
/// unroll and their bounds checks fold): meant for the engine's cluster
/// kernels whose sizes are constants.
#[inline(always)]
pub fn lu_factor_fixed<const N: usize>(a: &mut [f64], piv: &mut [usize]) -> Result<(), usize> {
    let scale = a[..N * N].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    factor_impl(a, N, piv, scale * 1e-14)
}

/// The LU kernel: partial pivoting, column-oriented on column-major
/// storage (Golub and Van Loan, Alg. 3.4.1); fails at the first pivot not
/// above `tiny` (or not finite). Inlined so that a constant `n` (the
/// fixed-size entry points, the size dispatch) specialises it.
#[inline(always)]
fn factor_impl(a: &mut [f64], n: usize, piv: &mut [usize], tiny: f64) -> Result<(), usize> {
    let a = &mut a[..n * n];
    let piv = &mut piv[..n];
    for k in 0..n {
        let (p, best) =
            a[k * n + k..k * n + n]
                .iter()
                .enumerate()
                .fold((0, -1.0f64), |(bi, bv), (i, v)| {
                    if v.abs() > bv { (i, v.abs()) } else { (bi, bv) }
                });
        let p = p + k;
        // Also catches NaN (then `best > tiny` is false) and infinity.
        if best.partial_cmp(&tiny) != Some(std::cmp::Ordering::Greater) || !best.is_finite() {
            return Err(k);
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k + j * n, p + j * n);
            }
        }
        let (left, right) = a.split_at_mut((k + 1) * n);
        let colk = &mut left[k * n..];
        let d = 1.0 / colk[k];
        for v in &mut colk[k + 1..n] {
            *v *= d;
        }
        let lk = &colk[k + 1..n];
        for colj in right.chunks_exact_mut(n) {
            let akj = colj[k];
            if akj != 0.0 {
                for (x, l) in colj[k + 1..n].iter_mut().zip(lk) {
                    *x -= l * akj;
                }
            }
        }
    }
    Ok(())
}

/// Solves `A x = b` in place with the factors of [`lu_factor_in_place`]
/// (sizes 1 to 8 through [`lu_solve_fixed`]).
#[inline(always)]
pub fn lu_solve_in_place(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    match n {
        1 => lu_solve_fixed::<1>(lu, piv, b),
        2 => lu_solve_fixed::<2>(lu, piv, b),
        3 => lu_solve_fixed::<3>(lu, piv, b),
        4 => lu_solve_fixed::<4>(lu, piv, b),
        5 => lu_solve_fixed::<5>(lu, piv, b),
        6 => lu_solve_fixed::<6>(lu, piv, b),
        7 => lu_solve_fixed::<7>(lu, piv, b),
        8 => lu_solve_fixed::<8>(lu, piv, b),
        _ => solve_impl(lu, n, piv, b),
    }
}

/// [`lu_solve_in_place`] for a size `N` known at compile time (the same
/// kernel with a constant size, inlined; see [`lu_factor_fixed`]).
#[inline(always)]
pub fn lu_solve_fixed<const N: usize>(lu: &[f64], piv: &[usize], b: &mut [f64]) {
    solve_impl(lu, N, piv, b)
}

#[inline(always)]
fn solve_impl(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    let lu = &lu[..n * n];
    let b = &mut b[..n];
    let piv = &piv[..n];
    for k in 0..n {
        let p = piv[k];
        if p != k {
            b.swap(k, p);
        }
    }
    // Forward (unit lower), then backward (upper), column-oriented.
    for j in 0..n {
        let bj = b[j];
        if bj != 0.0 {
            let col = &lu[j * n..j * n + n];
            for i in j + 1..n {
                b[i] -= col[i] * bj;
            }
        }
    }
    for j in (0..n).rev() {
        let col = &lu[j * n..j * n + n];
        let bj = b[j] / col[j];
        b[j] = bj;
        for i in 0..j {
            b[i] -= col[i] * bj;
        }
    }
}

/// Solves `A^T x = b` in place with the factors of [`lu_factor_in_place`]
/// (sizes 1 to 8 through [`lu_solve_transpose_fixed`]).
#[inline(always)]
pub fn lu_solve_transpose_in_place(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    match n {
        1 => lu_solve_transpose_fixed::<1>(lu, piv, b),
        2 => lu_solve_transpose_fixed::<2>(lu, piv, b),
        3 => lu_solve_transpose_fixed::<3>(lu, piv, b),
        4 => lu_solve_transpose_fixed::<4>(lu, piv, b),
        5 => lu_solve_transpose_fixed::<5>(lu, piv, b),
        6 => lu_solve_transpose_fixed::<6>(lu, piv, b),
        7 => lu_solve_transpose_fixed::<7>(lu, piv, b),
        8 => lu_solve_transpose_fixed::<8>(lu, piv, b),
        _ => solve_t_impl(lu, n, piv, b),
    }
}

/// [`lu_solve_transpose_in_place`] for a size `N` known at compile time
/// (the same kernel with a constant size, inlined; see [`lu_factor_fixed`]).
#[inline(always)]
pub fn lu_solve_transpose_fixed<const N: usize>(lu: &[f64], piv: &[usize], b: &mut [f64]) {
    solve_t_impl(lu, N, piv, b)
}

#[inline(always)]
fn solve_t_impl(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64]) {
    // A = P L U  =>  A^T = U^T L^T P^T.
    let lu = &lu[..n * n];
    let b = &mut b[..n];
    for (j, col) in lu.chunks_exact(n).enumerate() {
        let s: f64 = col[..j].iter().zip(&b[..j]).map(|(u, x)| u * x).sum();
        b[j] = (b[j] - s) / col[j];
    }
    for (j, col) in lu.chunks_exact(n).enumerate().rev() {
        let s: f64 = col[j + 1..]
            .iter()
            .zip(&b[j + 1..])
            .map(|(l, x)| l * x)
            .sum();
        b[j] -= s;
    }
    for k in (0..n).rev() {
        b.swap(k, piv[k]);
    }
}

/// Dense LU factorisation `P M = L U` in place (Golub and Van Loan, Alg. 3.4.1,
/// column-oriented for column-major storage).
#[derive(Debug, Clone)]
pub struct DenseLu {
    n: usize,
    /// Column-major factors (`L` unit lower below the diagonal, `U` on and above).
    lu: Vec<f64>,
    /// Row interchanges: at step `k` row `k` was swapped with `piv[k]`.
    piv: Vec<usize>,
    /// Reciprocals of the diagonal of `U`.
    inv_diag: Vec<f64>,
}

impl DenseLu {
    /// Storage for an `n x n` factorisation.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            lu: vec![0.0; n * n],
            piv: vec![0; n],
            inv_diag: vec![0.0; n],
        }
    }

    /// Column-major matrix to factor; fill it, then call [`DenseLu::factor_in_place`].
    pub fn matrix_mut(&mut self) -> &mut [f64] {
        &mut self.lu
    }

    /// Factors the matrix held in [`DenseLu::matrix_mut`]. Returns `false` if
    /// it is singular (a zero or non-finite pivot).
    pub fn factor_in_place(&mut self) -> bool {
        let n = self.n;
        if factor_impl(&mut self.lu, n, &mut self.piv, 0.0).is_err() {
            return false;
        }
        for k in 0..n {
            self.inv_diag[k] = 1.0 / self.lu[k + k * n];
        }
        true
    }

    /// Solves `M x = b` in place with the last factorisation. Four columns
    /// of `L` and `U` are applied per sweep over `b` (a quarter of the loads,
    /// stores and loop overhead at n ~ 30), and the diagonal of `U` is
    /// applied through its stored reciprocals.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.lu[..n * n];
        let b = &mut b[..n];
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                b.swap(k, p);
            }
        }
        // Forward: L (unit lower), blocks of four columns, then singles.
        let mut j = 0;
        while j + 4 <= n {
            let c0 = &a[j * n..(j + 1) * n];
            let c1 = &a[(j + 1) * n..(j + 2) * n];
            let c2 = &a[(j + 2) * n..(j + 3) * n];
            let c3 = &a[(j + 3) * n..(j + 4) * n];
            let b0 = b[j];
            let b1 = b[j + 1] - c0[j + 1] * b0;
            let b2 = b[j + 2] - c0[j + 2] * b0 - c1[j + 2] * b1;
            let b3 = b[j + 3] - c0[j + 3] * b0 - c1[j + 3] * b1 - c2[j + 3] * b2;
            b[j + 1] = b1;
            b[j + 2] = b2;
            b[j + 3] = b3;
            let r = j + 4..n;
            for ((((x, l0), l1), l2), l3) in b[r.clone()]
                .iter_mut()
                .zip(&c0[r.clone()])
                .zip(&c1[r.clone()])
                .zip(&c2[r.clone()])
                .zip(&c3[r])
            {
                *x -= (l0 * b0 + l1 * b1) + (l2 * b2 + l3 * b3);
            }
            j += 4;
        }
        while j < n {
            let bj = b[j];
            for (x, l) in b[j + 1..].iter_mut().zip(&a[j * n + j + 1..(j + 1) * n]) {
                *x -= l * bj;
            }
            j += 1;
        }
        // Backward: U, blocks of four columns from the right, then singles.
        let d = &self.inv_diag[..n];
        let mut j = n;
        while j >= 4 {
            let j0 = j - 4;
            let c0 = &a[j0 * n..(j0 + 1) * n];
            let c1 = &a[(j0 + 1) * n..(j0 + 2) * n];
            let c2 = &a[(j0 + 2) * n..(j0 + 3) * n];
            let c3 = &a[(j0 + 3) * n..(j0 + 4) * n];
            let x3 = b[j0 + 3] * d[j0 + 3];
            let x2 = (b[j0 + 2] - c3[j0 + 2] * x3) * d[j0 + 2];
            let x1 = (b[j0 + 1] - c2[j0 + 1] * x2 - c3[j0 + 1] * x3) * d[j0 + 1];
            let x0 = (b[j0] - c1[j0] * x1 - c2[j0] * x2 - c3[j0] * x3) * d[j0];
            b[j0] = x0;
            b[j0 + 1] = x1;
            b[j0 + 2] = x2;
            b[j0 + 3] = x3;
            for ((((x, u0), u1), u2), u3) in b[..j0]
                .iter_mut()
                .zip(&c0[..j0])
                .zip(&c1[..j0])
                .zip(&c2[..j0])
                .zip(&c3[..j0])
            {
                *x -= (u0 * x0 + u1 * x1) + (u2 * x2 + u3 * x3);
            }
            j = j0;
        }
        while j > 0 {
            j -= 1;
            let xj = b[j] * d[j];
            b[j] = xj;
            for (x, u) in b[..j].iter_mut().zip(&a[j * n..j * n + j]) {
                *x -= u * xj;
            }
        }
    }
}

/// Compressed-sparse-column structure of a square matrix: the Jacobian's
/// pattern with the diagonal added.
#[derive(Debug, Clone)]
pub struct CscPattern {
    /// Dimension.
    pub n: usize,
    /// Column pointers, length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Sorted row indices per column.
    pub row_idx: Vec<usize>,
    /// Position of the diagonal entry of each column in `row_idx`.
    pub diag_pos: Vec<usize>,
}

impl CscPattern {
    /// Pattern of `I - c J` for the given Jacobian pattern.
    pub fn from_pattern(p: &SparsityPattern) -> Self {
        let n = p.n;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(p.nnz() + n);
        let mut diag_pos = Vec::with_capacity(n);
        col_ptr.push(0);
        for (j, rows) in p.col_rows.iter().enumerate() {
            let mut rows: Vec<usize> = rows.iter().copied().filter(|&i| i < n).collect();
            rows.push(j);
            rows.sort_unstable();
            rows.dedup();
            let start = row_idx.len();
            diag_pos.push(start + rows.iter().position(|&i| i == j).expect("diagonal present"));
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        Self {
            n,
            col_ptr,
            row_idx,
            diag_pos,
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of `(i, j)` in the value array, if structurally present.
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let r = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
        r.binary_search(&i).ok().map(|k| self.col_ptr[j] + k)
    }
}

/// Sparse LU of a matrix with a fixed [`CscPattern`] (faer, supernodal or
/// simplicial as faer decides; COLAMD ordering computed once).
pub struct SparseLu {
    pattern: CscPattern,
    vals: Vec<f64>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    mem: MemBuffer,
    factored: bool,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.pattern.n)
            .field("nnz", &self.pattern.nnz())
            .field("factored", &self.factored)
            .finish()
    }
}

impl SparseLu {
    /// Symbolic analysis of the pattern (allocates; once per integrator).
    pub fn new(pattern: CscPattern) -> Result<Self, String> {
        let n = pattern.n;
        let sym =
            SymbolicSparseColMatRef::new_checked(n, n, &pattern.col_ptr, None, &pattern.row_idx);
        let symbolic =
            factorize_symbolic_lu(sym, Default::default()).map_err(|e| format!("{e:?}"))?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mem = MemBuffer::try_new(req).map_err(|e| format!("{e:?}"))?;
        Ok(Self {
            vals: vec![0.0; pattern.nnz()],
            pattern,
            symbolic,
            numeric: NumericLu::new(),
            mem,
            factored: false,
        })
    }

    /// The pattern.
    pub fn pattern(&self) -> &CscPattern {
        &self.pattern
    }

    /// Values of the matrix to factor, in the pattern's order.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.vals
    }

    /// Sets the values to `I - c J` for `jac` given in the pattern's order.
    pub fn set_shifted_in_place(&mut self, c: f64, jac: &[f64]) {
        for (a, j) in self.vals.iter_mut().zip(jac) {
            *a = -c * j;
        }
        for &k in &self.pattern.diag_pos {
            self.vals[k] += 1.0;
        }
    }

    /// Numeric factorisation of the values held in [`SparseLu::values_mut`].
    /// Returns `false` if it failed (singular).
    pub fn factor_in_place(&mut self) -> bool {
        let n = self.pattern.n;
        let sym = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        );
        let mat = SparseColMatRef::new(sym, &self.vals);
        let stack = MemStack::new(&mut self.mem);
        self.factored = self
            .symbolic
            .factorize_numeric_lu(&mut self.numeric, mat, Par::Seq, stack, Default::default())
            .is_ok();
        self.factored
    }

    /// Solves `M x = b` in place with the last factorisation.
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        debug_assert!(self.factored);
        let n = b.len();
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        let stack = MemStack::new(&mut self.mem);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_and_transposed_solves() {
        for n in 1..9 {
            let a: Vec<f64> = (0..n * n)
                .map(|k| {
                    let (i, j) = (k % n, k / n);
                    ((i * 7 + j * 3) % 5) as f64 - 2.0 + if i == j { 0.5 } else { 0.0 }
                })
                .collect();
            let x: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let mut b = vec![0.0; n];
            let mut bt = vec![0.0; n];
            for i in 0..n {
                for j in 0..n {
                    b[i] += a[i + j * n] * x[j];
                    bt[i] += a[j + i * n] * x[j];
                }
            }
            let mut lu = a.clone();
            let mut piv = vec![0; n];
            if lu_factor_in_place(&mut lu, n, &mut piv).is_err() {
                continue;
            }
            lu_solve_in_place(&lu, n, &piv, &mut b);
            lu_solve_transpose_in_place(&lu, n, &piv, &mut bt);
            for i in 0..n {
                assert!((b[i] - x[i]).abs() < 1e-10, "n={n} {b:?}");
                assert!((bt[i] - x[i]).abs() < 1e-10, "n={n} T {bt:?}");
            }
        }
        let mut z = vec![0.0; 4];
        assert!(lu_factor_in_place(&mut z, 2, &mut [0; 2]).is_err());
        let mut nan = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert!(lu_factor_in_place(&mut nan, 2, &mut [0; 2]).is_err());
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    /// P^-1 L U must reproduce A: checked through A x = b for random A, x.
    #[test]
    fn dense_lu_solves_random_systems() {
        let mut seed = 7;
        for n in [1usize, 2, 3, 7, 30, 64] {
            let a: Vec<f64> = (0..n * n).map(|_| lcg(&mut seed)).collect();
            let x: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
            let mut b = vec![0.0; n];
            for j in 0..n {
                for i in 0..n {
                    b[i] += a[i + j * n] * x[j];
                }
            }
            let mut lu = DenseLu::new(n);
            lu.matrix_mut().copy_from_slice(&a);
            assert!(lu.factor_in_place());
            lu.solve_in_place(&mut b);
            let err = b
                .iter()
                .zip(&x)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "n = {n}: error {err:e}");
            // Cross-check against nalgebra's LU.
            let m = nalgebra::DMatrix::from_column_slice(n, n, &a);
            let bb = &m * nalgebra::DVector::from_column_slice(&x);
            let xs = m.lu().solve(&bb).unwrap();
            let d = xs
                .iter()
                .zip(&x)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(d < 1e-9);
        }
    }

    #[test]
    fn dense_lu_reports_singular() {
        let mut lu = DenseLu::new(2);
        lu.matrix_mut().copy_from_slice(&[1.0, 2.0, 2.0, 4.0]);
        assert!(!lu.factor_in_place());
    }

    #[test]
    fn sparse_lu_matches_dense() {
        let n = 200;
        let p = SparsityPattern {
            n,
            col_rows: (0..n)
                .map(|j| {
                    (j.saturating_sub(2)..(j + 3).min(n))
                        .filter(|i| (i + j) % 3 != 1)
                        .collect()
                })
                .collect(),
        };
        let csc = CscPattern::from_pattern(&p);
        let mut sp = SparseLu::new(csc.clone()).unwrap();
        let mut seed = 3;
        let mut dense = vec![0.0; n * n];
        for j in 0..n {
            for k in csc.col_ptr[j]..csc.col_ptr[j + 1] {
                let i = csc.row_idx[k];
                let v = if i == j { 4.0 } else { lcg(&mut seed) };
                sp.values_mut()[k] = v;
                dense[i + j * n] = v;
            }
        }
        assert!(sp.factor_in_place());
        let b: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
        let mut x1 = b.clone();
        sp.solve_in_place(&mut x1);
        let mut dl = DenseLu::new(n);
        dl.matrix_mut().copy_from_slice(&dense);
        assert!(dl.factor_in_place());
        let mut x2 = b;
        dl.solve_in_place(&mut x2);
        let err = x1
            .iter()
            .zip(&x2)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "{err:e}");
    }
}
