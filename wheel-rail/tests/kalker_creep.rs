//! Kalker's coefficients: table points, interpolation properties, limits and
//! Kalker's own identities.

use wheel_rail::creep::{Creepages, KalkerCoefficients, TABLE_A_OVER_B, TABLE_NU};

/// A few entries of Kalker (1990) Table E.3 typed independently of the data
/// file: (a/b, nu, C11, C22, C23, C33).
const SPOT: [(f64, f64, f64, f64, f64, f64); 6] = [
    (1.0, 0.0, 3.40, 3.40, 1.33, 1.21),
    (1.0, 0.25, 4.12, 3.67, 1.47, 1.19),
    (1.0, 0.5, 5.20, 3.98, 1.63, 1.16),
    (0.1, 0.25, 3.31, 2.52, 0.473, 8.28),
    (10.0, 0.5, 12.9, 16.0, 18.0, 0.228),
    (2.0, 0.25, 5.10, 4.90, 2.62, 0.819),
];

fn coef(k: &KalkerCoefficients, i: usize) -> f64 {
    [k.c11, k.c22, k.c23, k.c33][i]
}

#[test]
fn table_points_are_reproduced() {
    for &(g, nu, c11, c22, c23, c33) in &SPOT {
        let k = KalkerCoefficients::new(g, nu).unwrap();
        for (got, want) in [(k.c11, c11), (k.c22, c22), (k.c23, c23), (k.c33, c33)] {
            assert!(
                (got / want - 1.0).abs() < 1e-12,
                "a/b={g} nu={nu}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn nu_zero_identity_c11_equals_c22() {
    // Kalker's theory: for nu = 0, C11 = C22 for every ellipse.
    for i in 0..200 {
        let g = 0.05 * (400.0_f64).powf(i as f64 / 199.0); // 0.05 .. 20
        let k = KalkerCoefficients::new(g, 0.0).unwrap();
        assert!(
            (k.c11 / k.c22 - 1.0).abs() < 1e-12,
            "a/b={g}: {} {}",
            k.c11,
            k.c22
        );
    }
}

#[test]
fn interpolation_stays_between_neighbours() {
    for &nu in &TABLE_NU {
        for i in 0..TABLE_A_OVER_B.len() - 1 {
            let (g0, g1) = (TABLE_A_OVER_B[i], TABLE_A_OVER_B[i + 1]);
            let k0 = KalkerCoefficients::new(g0, nu).unwrap();
            let k1 = KalkerCoefficients::new(g1, nu).unwrap();
            for j in 1..40 {
                let g = g0 * (g1 / g0).powf(j as f64 / 40.0);
                let k = KalkerCoefficients::new(g, nu).unwrap();
                for c in 0..4 {
                    let (lo, hi) = {
                        let (a, b) = (coef(&k0, c), coef(&k1, c));
                        (a.min(b), a.max(b))
                    };
                    let v = coef(&k, c);
                    assert!(
                        v >= lo - 1e-12 && v <= hi + 1e-12,
                        "nu={nu} a/b={g:.4}: coef {c} = {v} outside [{lo}, {hi}]"
                    );
                }
            }
        }
    }
}

#[test]
fn interpolation_in_nu_between_columns() {
    // Where a coefficient is monotone in nu at a node, intermediate nu lie
    // between the neighbouring columns. Most coefficients are monotone in
    // nu; the count keeps the skip from emptying the test.
    let (mut checked, mut skipped) = (0usize, 0usize);
    for &g in &TABLE_A_OVER_B {
        let cols: Vec<KalkerCoefficients> = TABLE_NU
            .iter()
            .map(|&nu| KalkerCoefficients::new(g, nu).unwrap())
            .collect();
        for c in 0..4 {
            let v: Vec<f64> = cols.iter().map(|k| coef(k, c)).collect();
            let monotone = (v[1] - v[0]) * (v[2] - v[1]) >= 0.0;
            if !monotone {
                skipped += 1;
                continue;
            }
            checked += 1;
            for (nu, lo, hi) in [
                (0.1, v[0], v[1]),
                (0.2, v[0], v[1]),
                (0.3, v[1], v[2]),
                (0.45, v[1], v[2]),
            ] {
                let x = coef(&KalkerCoefficients::new(g, nu).unwrap(), c);
                let (l, h) = (lo.min(hi), lo.max(hi));
                assert!(
                    x >= l - 1e-12 && x <= h + 1e-12,
                    "a/b={g} nu={nu} coef {c}: {x} not in [{l}, {h}]"
                );
            }
        }
    }
    assert!(
        checked >= 3 * skipped && checked > 0,
        "only {checked} (a/b, coefficient) pairs checked, {skipped} skipped as not monotone in nu"
    );
}

#[test]
fn interpolation_is_continuous_and_c1() {
    // Value and slope (in ln a/b) continuous at every interior node,
    // including a = b where the two halves of the table meet.
    let nu = 0.28;
    for &g in &TABLE_A_OVER_B[1..TABLE_A_OVER_B.len() - 1] {
        let h = 1e-6_f64;
        let at = |x: f64| KalkerCoefficients::new(x, nu).unwrap();
        let (km, k0, kp) = (at(g * (-h).exp()), at(g), at(g * h.exp()));
        let (kmm, kpp) = (at(g * (-2.0 * h).exp()), at(g * (2.0 * h).exp()));
        for c in 0..4 {
            let v = coef(&k0, c);
            assert!((coef(&km, c) - v).abs() < 1e-4 * v && (coef(&kp, c) - v).abs() < 1e-4 * v);
            let left = (coef(&k0, c) - coef(&kmm, c)) / (2.0 * h);
            let right = (coef(&kpp, c) - coef(&k0, c)) / (2.0 * h);
            assert!(
                (left - right).abs() < 1e-3 * (1.0 + left.abs()),
                "a/b={g} coef {c}: slope {left} vs {right}"
            );
        }
    }
}

#[test]
fn asymptotic_limits() {
    let nu = 0.25;
    // Continuous where the asymptotes take over.
    for &g in &[0.1, 10.0] {
        let inside = KalkerCoefficients::new(g * (1.0 + 1e-9), nu).unwrap();
        let outside = KalkerCoefficients::new(g * (1.0 - 1e-9), nu).unwrap();
        for c in 0..4 {
            assert!(
                (coef(&inside, c) / coef(&outside, c) - 1.0).abs() < 1e-6,
                "a/b={g} coef {c}"
            );
        }
    }
    // a << b: C11, C22 tend to constants, C23 ~ sqrt(a/b) (up to a log), C33 ~ b/a.
    let k1 = KalkerCoefficients::new(0.01, nu).unwrap();
    let k2 = KalkerCoefficients::new(0.001, nu).unwrap();
    assert!((k1.c11 / k2.c11 - 1.0).abs() < 1e-12 && (k1.c22 / k2.c22 - 1.0).abs() < 1e-12);
    // Kalker: C23 ~ pi sqrt(g) / (3 (1 - nu)) (1 + nu (ln(16/g) - 5)), g = a/b.
    let shape = |g: f64| g.sqrt() * (1.0 + nu * ((16.0 / g).ln() - 5.0));
    let r23 = k1.c23 / k2.c23;
    assert!(
        (r23 / (shape(0.01) / shape(0.001)) - 1.0).abs() < 1e-12,
        "C23 ratio {r23}"
    );
    assert!((k2.c33 / k1.c33 - 10.0).abs() < 1e-9);
    // a >> b: C11, C22 grow like (a/b)/ln(a/b); C23 like (a/b)^1.5/ln.
    let k3 = KalkerCoefficients::new(100.0, nu).unwrap();
    let k4 = KalkerCoefficients::new(10.0, nu).unwrap();
    assert!(k3.c11 / k4.c11 > 4.0 && k3.c11 / k4.c11 < 10.0);
    assert!(k3.c23 / k4.c23 > 15.0 && k3.c23 / k4.c23 < 31.7);
    assert_eq!(k3.c33, k4.c33);
}

#[test]
fn bad_inputs_are_errors() {
    assert!(KalkerCoefficients::new(0.0, 0.3).is_err());
    assert!(KalkerCoefficients::new(1.0, 0.6).is_err());
    assert!(KalkerCoefficients::new(f64::NAN, 0.3).is_err());
}

#[test]
fn linear_forces_follow_kalker_signs() {
    let k = KalkerCoefficients::new(1.2, 0.28).unwrap();
    let (g, a, b) = (82e9, 6e-3, 5e-3);
    let f = k.linear_forces(
        g,
        a,
        b,
        &Creepages {
            longitudinal: 1e-4,
            lateral: 2e-4,
            spin: 0.01,
        },
    );
    let c = (a * b).sqrt();
    assert!((f.fx + g * a * b * k.c11 * 1e-4).abs() < 1e-9);
    assert!((f.fy + g * a * b * (k.c22 * 2e-4 + c * k.c23 * 0.01)).abs() < 1e-9);
    assert!((f.mz + g * a * b * c * (-k.c23 * 2e-4 + c * k.c33 * 0.01)).abs() < 1e-12);
}
