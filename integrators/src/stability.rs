//! Absolute stability of the NDF/BDF formulas on the modes of the Jacobian,
//! for a stability-aware order choice (see [`crate::ndf`]).
//!
//! Orders 1 and 2 are A-stable; orders 3-5 are only A(α)-stable (NDF: α =
//! 80°, 66°, 51°, Shampine and Reichelt 1997, Table 1): a lightly damped
//! oscillatory mode `λ = -ζω ± iω` with small `ζ` lies, at `z = hλ`, in a
//! bounded region of the left half-plane where the formula *amplifies* the
//! mode although the exact solution decays. A stiff, lightly damped mode that
//! the step does not resolve (the Hertzian contact of the elastic-2 preset:
//! `λ ≈ -54 + 2373i` 1/s, `ζ = 0.023`, `hλ = -0.027 + 1.19i` at 0.5 ms: NDF3
//! amplifies it by 1.078 per step) then grows until the error test rejects the
//! step, and the step size settles at the order's stability boundary instead
//! of the accuracy the smooth components need.
//!
//! For the test equation `y' = λ y` the NDF of order `k` (Shampine and
//! Reichelt, Eq. 2.3 in the form `Σ_{m=1..k} ∇^m y_{n+1} / m - κ_k γ_k
//! ∇^{k+1} y_{n+1} = h f_{n+1}`) gives the characteristic equation, with
//! `ζ` the amplification per step and `w = 1 - 1/ζ`,
//!
//! `Σ_{m=1..k} w^m / m - κ_k γ_k w^{k+1} - z = 0`,
//!
//! a polynomial of degree `k + 1` in `ζ` after multiplication by `ζ^{k+1}`.
//! The formula is absolutely stable at `z` when every root lies strictly
//! inside the unit circle, decided without computing the roots by the
//! Schur-Cohn (Lehmer-Schur) reduction.

use nalgebra::Complex;

/// Largest polynomial degree handled (order 5 gives degree 6).
const MAX_DEGREE: usize = 6;

type C = Complex<f64>;

/// Coefficients (constant term first) of `ζ^{k+1}` times the characteristic
/// function of the order-`k` formula with `κ_k = kappa` at `z = hλ`.
fn characteristic_polynomial(k: usize, kappa: f64, z: C) -> [C; MAX_DEGREE + 1] {
    assert!((1..MAX_DEGREE).contains(&k), "order {k} out of range");
    let d = k + 1;
    let gamma: f64 = (1..=k).map(|m| 1.0 / m as f64).sum();
    let mut c = [C::new(0.0, 0.0); MAX_DEGREE + 1];
    // w^m ζ^{k+1} = (ζ - 1)^m ζ^{k+1-m}: binomial coefficients of (ζ - 1)^m,
    // shifted by k + 1 - m.
    let mut add_power = |m: usize, weight: f64| {
        let mut binom = 1.0;
        for j in 0..=m {
            // (ζ - 1)^m = Σ_j C(m, j) ζ^j (-1)^{m-j}
            let sign = if (m - j).is_multiple_of(2) { 1.0 } else { -1.0 };
            c[j + d - m].re += weight * binom * sign;
            binom = binom * (m - j) as f64 / (j + 1) as f64;
        }
    };
    for m in 1..=k {
        add_power(m, 1.0 / m as f64);
    }
    add_power(k + 1, -kappa * gamma);
    c[d] -= z;
    c
}

/// Whether every root of the polynomial `a[0] + a[1] ζ + ... + a[d] ζ^d`
/// lies strictly inside the unit circle (Schur-Cohn: with `p*` the reciprocal
/// polynomial, `|a_0| < |a_d|` and `(conj(a_d) p - a_0 p*) / ζ` has the same
/// property, recursively).
fn roots_inside_unit_circle(a: &[C; MAX_DEGREE + 1], degree: usize) -> bool {
    let mut p = *a;
    let mut d = degree;
    while d > 0 {
        let (a0, ad) = (p[0], p[d]);
        if a0.norm_sqr() >= ad.norm_sqr() {
            return false;
        }
        let mut q = [C::new(0.0, 0.0); MAX_DEGREE + 1];
        for j in 0..d {
            q[j] = ad.conj() * p[j + 1] - a0 * p[d - j - 1].conj();
        }
        p = q;
        d -= 1;
    }
    true
}

/// Whether the order-`k` formula (`κ_k = kappa`) is absolutely stable at `z`.
pub fn is_stable(k: usize, kappa: f64, z: C) -> bool {
    roots_inside_unit_circle(&characteristic_polynomial(k, kappa, z), k + 1)
}

/// Smallest `|z|` sampled along a ray, relative to the ray's direction.
const RAY_MIN: f64 = 1e-4;
/// Largest `|z|` sampled: the unstable regions of orders 3-5 lie within
/// `|z| < 10` (their boundary loci).
const RAY_MAX: f64 = 50.0;
/// Ratio of successive samples along the ray.
const RAY_RATIO: f64 = 1.03;

/// Largest `r` such that the order-`k` formula is stable at `z = r e^{iφ}`
/// for all `0 < r' <= r`, where `e^{iφ}` is the direction of `lambda`
/// (`f64::INFINITY` when it is stable on the whole ray up to `r_max`, at
/// most `RAY_MAX` = 50). Rays are sampled geometrically (3 % apart) from
/// `RAY_MIN` = 1e-4 and the first loss of stability is bisected; an
/// unstable stretch narrower than the sampling is not seen.
pub fn stable_radius(k: usize, kappa: f64, lambda: C, r_max: f64) -> f64 {
    let r_max = r_max.min(RAY_MAX);
    let dir = lambda / lambda.norm();
    // The polynomial at z = 0 once per ray: only its `ζ^{k+1}` coefficient
    // depends on z (`- z`), so each sample subtracts z from it, the same
    // operations as [`is_stable`]'s fresh polynomial (the same bits).
    let base = characteristic_polynomial(k, kappa, C::new(0.0, 0.0));
    let stable = |r: f64| {
        let mut c = base;
        c[k + 1] -= dir * r;
        roots_inside_unit_circle(&c, k + 1)
    };
    if !stable(RAY_MIN) {
        return 0.0;
    }
    let mut lo = RAY_MIN;
    while lo < r_max {
        let hi = lo * RAY_RATIO;
        if !stable(hi) {
            let (mut a, mut b) = (lo, hi);
            for _ in 0..40 {
                let m = 0.5 * (a + b);
                if stable(m) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return a;
        }
        lo = hi;
    }
    f64::INFINITY
}

/// Damping ratios `-Re λ / |λ|` below this are treated as undamped modes and
/// left to the error control: every formula of order >= 3 amplifies an
/// undamped mode at any step, and an eigenvalue of a finite-difference
/// Jacobian has a real part uncertain at about this level of `|λ|`.
pub const MIN_DAMPING_RATIO: f64 = 1e-6;

/// Half-angles (radians, from the negative real axis) of sectors inside the
/// stability region of order `k` for the NDF and the BDF alike: the A(α)
/// angles (NDF 80°, 66°, 51°; BDF 86°, 73°, 51.8°; Shampine and Reichelt,
/// Table 1) less a margin. A mode inside the sector sets no limit, which
/// spares the ray search for the well-damped modes (checked by a test).
const STABLE_SECTOR_DEG: [f64; 6] = [90.0, 90.0, 90.0, 79.0, 65.0, 50.0];

/// Largest step `h` at which the order-`k` formula is stable on every
/// damped oscillatory eigenvalue in `eigenvalues` (those with `Im λ > 0` and
/// damping ratio above [`MIN_DAMPING_RATIO`]; real and growing modes set no
/// limit), `f64::INFINITY` if none limits it up to `h_max` (the largest
/// step the integrator may take; the search stops there).
pub fn stable_step(k: usize, kappa: f64, h_max: f64, eigenvalues: impl Iterator<Item = C>) -> f64 {
    let mut h = f64::INFINITY;
    for lambda in eigenvalues {
        let norm = lambda.norm();
        if !(lambda.im > 0.0 && norm.is_finite() && -lambda.re > MIN_DAMPING_RATIO * norm) {
            continue;
        }
        if lambda.im.atan2(-lambda.re) <= STABLE_SECTOR_DEG[k].to_radians() {
            continue;
        }
        // A little beyond h_max, so that a limit just above it reads finite.
        h = h.min(stable_radius(k, kappa, lambda, 1.1 * h_max * norm) / norm);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    const KAPPA_NDF: [f64; 6] = [0.0, -37.0 / 200.0, -1.0 / 9.0, -0.0823, -0.0415, 0.0];

    /// The boundary locus `z(θ) = Σ w^m/m - κγ w^{k+1}`, `w = 1 - e^{-iθ}`:
    /// the points where a root has modulus one.
    fn locus(k: usize, kappa: f64, theta: f64) -> C {
        let w = C::new(1.0, 0.0) - C::from_polar(1.0, -theta);
        let gamma: f64 = (1..=k).map(|m| 1.0 / m as f64).sum();
        let mut z = C::new(0.0, 0.0);
        for m in 1..=k {
            z += w.powu(m as u32) / m as f64;
        }
        z - w.powu(k as u32 + 1) * (kappa * gamma)
    }

    #[test]
    fn orders_one_and_two_are_a_stable() {
        for k in 1..=2 {
            for &(re, im) in &[(-1e-3, 1.0), (-0.05, 30.0), (-2.0, 0.5), (-1.0, 0.0)] {
                let lambda = C::new(re, im);
                assert_eq!(
                    stable_radius(k, KAPPA_NDF[k], lambda, RAY_MAX),
                    f64::INFINITY
                );
            }
        }
    }

    #[test]
    fn real_negative_axis_is_stable_for_every_order() {
        for k in 1..=5 {
            for r in [1e-3, 0.1, 1.0, 10.0, 1e3] {
                assert!(is_stable(k, KAPPA_NDF[k], C::new(-r, 0.0)));
                assert!(is_stable(k, 0.0, C::new(-r, 0.0)));
            }
        }
    }

    /// At the computed stability radius the ray meets the boundary locus
    /// (an independent description of where a root crosses the unit circle).
    #[test]
    fn stable_radius_lies_on_the_boundary_locus() {
        for (k, kappa) in [
            (3, KAPPA_NDF[3]),
            (4, KAPPA_NDF[4]),
            (5, KAPPA_NDF[5]),
            (3, 0.0),
            (4, 0.0),
        ] {
            // Directions beyond the A(α) sector of the order (BDF3: 86°).
            let wide = if k >= 4 { 3 } else { 2 };
            let lambdas = [C::new(-54.2, 2373.2), C::new(-0.05, 1.0), C::new(-1.0, 4.0)];
            for &lambda in &lambdas[..wide] {
                let r = stable_radius(k, kappa, lambda, RAY_MAX);
                assert!(r.is_finite() && r > 0.0, "k {k} lambda {lambda}: {r}");
                let z = lambda / lambda.norm() * r;
                let mut best = f64::INFINITY;
                let n = 400_000;
                for i in 1..n {
                    let th = std::f64::consts::PI * i as f64 / n as f64;
                    best = best.min((locus(k, kappa, th) - z).norm());
                }
                assert!(best < 1e-4 * r.max(1.0), "k {k} lambda {lambda}: {best}");
            }
        }
    }

    /// The sectors that [`stable_step`] skips are inside the stability
    /// region: whole rays at their edge are stable.
    #[test]
    fn skipped_sectors_are_stable() {
        for k in 3..=5 {
            for kappa in [KAPPA_NDF[k], 0.0] {
                let a = STABLE_SECTOR_DEG[k].to_radians();
                let edge = C::from_polar(1.0, std::f64::consts::PI - a);
                assert_eq!(
                    stable_radius(k, kappa, edge, RAY_MAX),
                    f64::INFINITY,
                    "k {k}"
                );
            }
            // Two degrees beyond the NDF's A(α) angle a ray is not.
            let a = STABLE_SECTOR_DEG[k].to_radians() + 3f64.to_radians();
            let beyond = C::from_polar(1.0, std::f64::consts::PI - a);
            assert!(
                stable_radius(k, KAPPA_NDF[k], beyond, RAY_MAX).is_finite(),
                "k {k}"
            );
        }
    }

    /// The elastic-2 contact mode of the bogie (`ζ = 0.023`, 2373 rad/s):
    /// NDF3 is unstable at 0.5 ms and stable at 0.21 ms (the amplification
    /// factors 1.078 and 0.996 computed from the roots of the characteristic
    /// polynomial by a separate root finder).
    #[test]
    fn elastic_2_contact_mode() {
        let lambda = C::new(-54.2, 2373.2);
        assert!(!is_stable(3, KAPPA_NDF[3], lambda * 5e-4));
        assert!(is_stable(3, KAPPA_NDF[3], lambda * 2.1e-4));
        let h3 = stable_step(3, KAPPA_NDF[3], 5e-4, [lambda, lambda.conj()].into_iter());
        // Beyond the largest step the search stops.
        assert_eq!(
            stable_step(3, KAPPA_NDF[3], 2e-4, [lambda].into_iter()),
            f64::INFINITY
        );
        assert!(h3 > 2.1e-4 && h3 < 3e-4, "{h3}");
        let h2 = stable_step(2, KAPPA_NDF[2], f64::INFINITY, [lambda].into_iter());
        assert_eq!(h2, f64::INFINITY);
        // A real or undamped eigenvalue sets no limit.
        let others = [C::new(-1e4, 0.0), C::new(0.0, 2000.0), C::new(5.0, 100.0)];
        assert_eq!(
            stable_step(5, 0.0, f64::INFINITY, others.into_iter()),
            f64::INFINITY
        );
    }
}
