//! The cubic Hermite basis on the unit interval, shared by every piecewise
//! cubic Hermite interpolant of the workspace (the KEC equivalent profiles,
//! Kalker's coefficient table, the elastic contact's Hertz shape table).
//!
//! On `[x0, x0 + h]` with `t = (x - x0) / h`, values `y0`, `y1` and slopes
//! `m0`, `m1` (per unit of x), the interpolant is
//!
//! ```text
//! p(t) = h00(t) y0 + h10(t) h m0 + h01(t) y1 + h11(t) h m1
//! h00 = 2t^3 - 3t^2 + 1,  h10 = t^3 - 2t^2 + t,  h01 = -2t^3 + 3t^2,  h11 = t^3 - t^2
//! ```
//!
//! (e.g. Fritsch and Carlson, SIAM J. Numer. Anal. 17 (1980) 238-246).
//! Each caller combines the weights with its own data layout.

/// The four basis weights `[h00, h10, h01, h11]` at `t` (module docs).
#[inline]
pub fn basis(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    ]
}

/// The first derivatives d/dt of the weights of [`basis`] at `t`.
#[inline]
pub fn basis_d1(t: f64) -> [f64; 4] {
    let t2 = t * t;
    [
        6.0 * t2 - 6.0 * t,
        3.0 * t2 - 4.0 * t + 1.0,
        -6.0 * t2 + 6.0 * t,
        3.0 * t2 - 2.0 * t,
    ]
}

/// The second derivatives d^2/dt^2 of the weights of [`basis`] at `t`.
#[inline]
pub fn basis_d2(t: f64) -> [f64; 4] {
    [
        12.0 * t - 6.0,
        6.0 * t - 4.0,
        -12.0 * t + 6.0,
        6.0 * t - 2.0,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights interpolate the end values and slopes (the defining
    /// conditions), reproduce any cubic, and the derivative weights are the
    /// central differences of the weights.
    #[test]
    fn basis_meets_the_hermite_conditions_and_its_derivatives() {
        assert_eq!(basis(0.0), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(basis(1.0), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(basis_d1(0.0), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(basis_d1(1.0), [0.0, 0.0, 0.0, 1.0]);
        // p(t) = 1 - 2t + 3t^2 - 0.5 t^3 on [0, 1]: y0 = 1, y1 = 1.5, m0 = -2, m1 = 2.5.
        let p = |t: f64| 1.0 - 2.0 * t + 3.0 * t * t - 0.5 * t * t * t;
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let w = basis(t);
            let v = w[0] + w[1] * -2.0 + w[2] * 1.5 + w[3] * 2.5;
            assert!((v - p(t)).abs() < 1e-15, "t = {t}");
            let e = 1e-6;
            let (a, b) = (basis(t - e), basis(t + e));
            let (d1, d2) = (basis_d1(t), basis_d2(t));
            let (c, d) = (basis_d1(t - e), basis_d1(t + e));
            for i in 0..4 {
                assert!(((b[i] - a[i]) / (2.0 * e) - d1[i]).abs() < 1e-8);
                assert!(((d[i] - c[i]) / (2.0 * e) - d2[i]).abs() < 1e-7);
            }
        }
    }
}
