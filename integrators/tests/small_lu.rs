//! The fixed-size LU kernels (`lu_factor_fixed`, `lu_solve_fixed`,
//! `lu_solve_transpose_fixed`) and the run-time-size entry points that
//! dispatch to them, against an independent factorisation: nalgebra's LU
//! (partial pivoting as well), compared factor by factor (`P`, `L`, `U`) and
//! through the solutions of `A x = b` and `A^T x = b`, at every size 1-8
//! and on matrices that force row interchanges at every step.

use integrators::linalg::{
    lu_factor_fixed, lu_factor_in_place, lu_solve_fixed, lu_solve_in_place,
    lu_solve_transpose_fixed, lu_solve_transpose_in_place,
};
use nalgebra::DMatrix;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
}

/// Test matrices of size `n` (column-major): random; random with the
/// diagonal zeroed (a swap at the first step at least); rows scaled by
/// `1, 10, 100, ...` (the last remaining row is the pivot at every step);
/// a row-reversed diagonally dominant matrix (pivot far below the diagonal).
fn cases(n: usize, seed: &mut u64) -> Vec<(&'static str, Vec<f64>)> {
    let random: Vec<f64> = (0..n * n).map(|_| lcg(seed)).collect();
    let mut zero_diag = random.clone();
    for i in 0..n {
        zero_diag[i + i * n] = 0.0;
    }
    let mut graded = random.clone();
    for j in 0..n {
        for i in 0..n {
            graded[i + j * n] *= 10f64.powi(i as i32);
        }
    }
    let mut reversed = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let v = lcg(seed) + if i == j { 4.0 } else { 0.0 };
            reversed[(n - 1 - i) + j * n] = v;
        }
    }
    let mut out = vec![
        ("random", random),
        ("graded rows", graded),
        ("reversed rows", reversed),
    ];
    if n > 1 {
        out.push(("zero diagonal", zero_diag));
    }
    out
}

/// `P^T L U` of our factors (column-major `lu`, interchanges `piv`) as a matrix.
fn reassemble(lu: &[f64], piv: &[usize], n: usize) -> DMatrix<f64> {
    let l = DMatrix::from_fn(n, n, |i, j| match i.cmp(&j) {
        std::cmp::Ordering::Greater => lu[i + j * n],
        std::cmp::Ordering::Equal => 1.0,
        std::cmp::Ordering::Less => 0.0,
    });
    let u = DMatrix::from_fn(n, n, |i, j| if i <= j { lu[i + j * n] } else { 0.0 });
    let mut m = l * u;
    for k in (0..n).rev() {
        m.swap_rows(k, piv[k]);
    }
    m
}

fn check<const N: usize>(seed: &mut u64) {
    for (name, a) in cases(N, seed) {
        let m = DMatrix::from_column_slice(N, N, &a);
        let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        // Ours, fixed size and through the run-time-size entry point.
        let (mut lu, mut piv) = (a.clone(), vec![0usize; N]);
        lu_factor_fixed::<N>(&mut lu, &mut piv).expect("regular");
        let (mut lu2, mut piv2) = (a.clone(), vec![0usize; N]);
        lu_factor_in_place(&mut lu2, N, &mut piv2).expect("regular");
        assert_eq!(piv, piv2, "n = {N} {name}");
        assert!(lu.iter().zip(&lu2).all(|(x, y)| x.to_bits() == y.to_bits()));
        // P^T L U = A.
        let back = reassemble(&lu, &piv, N);
        let err = (&back - &m).abs().max();
        assert!(err <= 1e-13 * scale, "n = {N} {name}: |PLU - A| = {err:e}");
        // Against nalgebra's factors: same pivots (no ties in these
        // matrices), so the same L and U to round-off.
        let nl = m.clone().lu();
        let mut p = DMatrix::<f64>::identity(N, N);
        nl.p().permute_rows(&mut p);
        let mut ours_p = DMatrix::<f64>::identity(N, N);
        for k in 0..N {
            ours_p.swap_rows(k, piv[k]);
        }
        assert_eq!(p, ours_p, "n = {N} {name}: row interchanges differ");
        let (l, u) = (nl.l(), nl.u());
        for j in 0..N {
            for i in 0..N {
                let ours = if i > j {
                    lu[i + j * N]
                } else if i == j {
                    1.0
                } else {
                    0.0
                };
                assert!(
                    (ours - l[(i, j)]).abs() <= 1e-12,
                    "n = {N} {name}: L({i},{j})"
                );
                let ours = if i <= j { lu[i + j * N] } else { 0.0 };
                assert!(
                    (ours - u[(i, j)]).abs() <= 1e-12 * scale,
                    "n = {N} {name}: U({i},{j}) {ours} vs {}",
                    u[(i, j)]
                );
            }
        }
        // Solutions of A x = b and A^T x = b against nalgebra's.
        let b: Vec<f64> = (0..N).map(|_| lcg(seed)).collect();
        let bv = nalgebra::DVector::from_column_slice(&b);
        let x_ref = nl.solve(&bv).expect("regular");
        let xt_ref = m.transpose().lu().solve(&bv).expect("regular");
        let tol = 1e-9 * (1.0 + x_ref.amax().max(xt_ref.amax()));
        let (mut x, mut xt) = (b.clone(), b.clone());
        lu_solve_fixed::<N>(&lu, &piv, &mut x);
        lu_solve_transpose_fixed::<N>(&lu, &piv, &mut xt);
        let (mut x2, mut xt2) = (b.clone(), b.clone());
        lu_solve_in_place(&lu, N, &piv, &mut x2);
        lu_solve_transpose_in_place(&lu, N, &piv, &mut xt2);
        for i in 0..N {
            assert!((x[i] - x_ref[i]).abs() <= tol, "n = {N} {name}: x[{i}]");
            assert!((xt[i] - xt_ref[i]).abs() <= tol, "n = {N} {name}: x^T[{i}]");
            assert_eq!(x[i].to_bits(), x2[i].to_bits());
            assert_eq!(xt[i].to_bits(), xt2[i].to_bits());
        }
    }
}

#[test]
fn fixed_size_lu_matches_nalgebra_at_sizes_1_to_8() {
    let mut seed = 2026;
    for _ in 0..20 {
        check::<1>(&mut seed);
        check::<2>(&mut seed);
        check::<3>(&mut seed);
        check::<4>(&mut seed);
        check::<5>(&mut seed);
        check::<6>(&mut seed);
        check::<7>(&mut seed);
        check::<8>(&mut seed);
    }
}

#[test]
fn fixed_size_lu_reports_the_failing_pivot() {
    // Second column a multiple of the first: fails at pivot 1.
    let mut a = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 5.0];
    assert_eq!(lu_factor_fixed::<3>(&mut a, &mut [0; 3]), Err(1));
    // A zero column fails at its own step; NaN and infinity fail too.
    let mut z = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    assert_eq!(lu_factor_fixed::<3>(&mut z, &mut [0; 3]), Err(1));
    let mut nan = [f64::NAN, 0.0, 0.0, 1.0];
    assert_eq!(lu_factor_fixed::<2>(&mut nan, &mut [0; 2]), Err(0));
    let mut inf = [f64::INFINITY, 1.0, 1.0, 1.0];
    assert!(lu_factor_fixed::<2>(&mut inf, &mut [0; 2]).is_err());
    // Tiny relative to the largest entry (below 1e-14 of it): singular.
    let mut tiny = [1.0, 0.0, 0.0, 1e-15];
    assert_eq!(lu_factor_fixed::<2>(&mut tiny, &mut [0; 2]), Err(1));
}
