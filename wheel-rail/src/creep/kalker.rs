//! Kalker's linear creep coefficients C11, C22, C23, C33 for a Hertzian
//! (elliptical) contact, interpolated in the axis ratio a/b and Poisson's
//! ratio, and Kalker's linear creep-force law.
//!
//! # Data
//!
//! Kalker (1990), Table E.3, at nu = 0, 0.25, 0.5 for g = a/b = 0.1..1 and
//! g = b/a = 0.1..1 (a: semi-axis in the rolling direction, b: lateral).
//! The numbers and their provenance are in `wheel-rail/data/kalker_table_e3.csv`
//! (a test checks that the table below equals that file).
//!
//! # Interpolation scheme
//!
//! * **In the axis ratio:** the 19 distinct nodes are placed on the single
//!   variable `x = ln(a/b)` in [ln 0.1, ln 10], so that the two halves of the
//!   table join smoothly at a = b. Each coefficient and each nu column is
//!   interpolated by a monotone piecewise-cubic Hermite interpolant (PCHIP,
//!   Fritsch and Carlson 1980, with the Fritsch-Butland harmonic-mean
//!   derivatives for uneven spacing, as in SciPy's `PchipInterpolator`). It is
//!   C1, reproduces the nodes exactly, and on every interval stays between the
//!   two neighbouring table values (no overshoot).
//! * **In Poisson's ratio:** the reciprocal `1/C` is interpolated by the
//!   quadratic through nu = 0, 0.25, 0.5 (the scheme of CONTACT's `linrol`),
//!   which is exact at the three table columns.
//! * **Outside the table** (a/b < 0.1 or a/b > 10) Kalker's asymptotic
//!   expressions (as coded in CONTACT's `linrol`) give the shape, scaled so
//!   that they meet the table value at the end node (continuous at g = 0.1).
//!   For C33 with a/b > 10 no asymptote is used: the value is held at a/b = 10
//!   (C33 varies slowly there; it only feeds the approximate spin moment).
//!
//! # Linear law (Kalker 1967), forces on the wheel, patch axes
//!
//! With `c = sqrt(a b)`, creepages `xi`, `eta` and spin `phi` (rad/m) of the
//! wheel relative to the rail ([`super::Creepages`]):
//!
//! ```text
//! Fx = -G c^2 C11 xi
//! Fy = -G c^2 (C22 eta + c C23 phi)
//! Mz = -G c^3 (-C23 eta + c C33 phi)
//! ```
//!
//! # References
//!
//! * J. J. Kalker, Three-Dimensional Elastic Bodies in Rolling Contact, Kluwer 1990, Table E.3 and App. E.
//! * J. J. Kalker, On the rolling contact of two elastic bodies in the presence of dry friction, thesis, Delft 1967.
//! * F. N. Fritsch, R. E. Carlson, Monotone piecewise cubic interpolation, SIAM J. Numer. Anal. 17 (1980) 238-246.
//! * E. A. H. Vollebregt, CONTACT user guide and source (`linrol`), Vtech CMCC.

use super::{Creepages, TangentialForces};
use crate::error::WheelRailError;
use std::f64::consts::{LN_2, LN_10, PI};

/// Number of distinct axis-ratio nodes of Table E.3.
const NODES: usize = 19;

/// Table E.3 as `[C11, C22, C23, C33][nu index][node]`, nodes ordered by
/// increasing a/b: 0.1, 0.2, .., 1.0, 1/0.9, 1/0.8, .., 1/0.1.
/// nu index 0, 1, 2 is nu = 0, 0.25, 0.5. (3.14 here is a table entry, not pi.)
#[allow(clippy::approx_constant)]
const TABLE: [[[f64; NODES]; 3]; 4] = [
    // C11
    [
        [
            2.51, 2.59, 2.68, 2.78, 2.88, 2.98, 3.09, 3.19, 3.29, 3.40, 3.51, 3.65, 3.82, 4.06,
            4.37, 4.84, 5.57, 6.96, 10.7,
        ],
        [
            3.31, 3.37, 3.44, 3.53, 3.62, 3.72, 3.81, 3.91, 4.01, 4.12, 4.22, 4.36, 4.54, 4.78,
            5.10, 5.57, 6.34, 7.78, 11.7,
        ],
        [
            4.85, 4.81, 4.80, 4.82, 4.83, 4.91, 4.97, 5.05, 5.12, 5.20, 5.30, 5.42, 5.58, 5.80,
            6.11, 6.57, 7.34, 8.82, 12.9,
        ],
    ],
    // C22
    [
        [
            2.51, 2.59, 2.68, 2.78, 2.88, 2.98, 3.09, 3.19, 3.29, 3.40, 3.51, 3.65, 3.82, 4.06,
            4.37, 4.84, 5.57, 6.96, 10.7,
        ],
        [
            2.52, 2.63, 2.75, 2.88, 3.01, 3.14, 3.28, 3.41, 3.54, 3.67, 3.81, 3.99, 4.21, 4.50,
            4.90, 5.48, 6.40, 8.14, 12.8,
        ],
        [
            2.53, 2.66, 2.81, 2.98, 3.14, 3.31, 3.48, 3.65, 3.82, 3.98, 4.16, 4.39, 4.67, 5.04,
            5.56, 6.31, 7.51, 9.79, 16.0,
        ],
    ],
    // C23
    [
        [
            0.334, 0.483, 0.607, 0.720, 0.827, 0.930, 1.03, 1.13, 1.23, 1.33, 1.44, 1.58, 1.76,
            2.01, 2.35, 2.88, 3.79, 5.72, 12.2,
        ],
        [
            0.473, 0.603, 0.715, 0.823, 0.929, 1.03, 1.14, 1.25, 1.36, 1.47, 1.59, 1.75, 1.95,
            2.23, 2.62, 3.24, 4.32, 6.63, 14.6,
        ],
        [
            0.731, 0.809, 0.889, 0.977, 1.07, 1.18, 1.29, 1.40, 1.51, 1.63, 1.77, 1.94, 2.18, 2.50,
            2.96, 3.70, 5.01, 7.89, 18.0,
        ],
    ],
    // C33
    [
        [
            6.42, 3.46, 2.49, 2.02, 1.74, 1.56, 1.43, 1.34, 1.27, 1.21, 1.16, 1.10, 1.05, 1.01,
            0.958, 0.912, 0.868, 0.828, 0.795,
        ],
        [
            8.28, 4.27, 2.96, 2.32, 1.93, 1.68, 1.50, 1.37, 1.27, 1.19, 1.11, 1.04, 0.965, 0.892,
            0.819, 0.747, 0.674, 0.601, 0.526,
        ],
        [
            11.7, 5.66, 3.72, 2.77, 2.22, 1.86, 1.60, 1.42, 1.27, 1.16, 1.06, 0.954, 0.852, 0.751,
            0.650, 0.549, 0.446, 0.341, 0.228,
        ],
    ],
];

/// The table's a/b node values in increasing order.
pub const TABLE_A_OVER_B: [f64; NODES] = [
    0.1,
    0.2,
    0.3,
    0.4,
    0.5,
    0.6,
    0.7,
    0.8,
    0.9,
    1.0,
    1.0 / 0.9,
    1.0 / 0.8,
    1.0 / 0.7,
    1.0 / 0.6,
    1.0 / 0.5,
    1.0 / 0.4,
    1.0 / 0.3,
    1.0 / 0.2,
    1.0 / 0.1,
];

/// The table's Poisson's ratio columns.
pub const TABLE_NU: [f64; 3] = [0.0, 0.25, 0.5];

/// Kalker's linear creep coefficients at one axis ratio and Poisson's ratio,
/// dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalkerCoefficients {
    /// Longitudinal creepage coefficient C11.
    pub c11: f64,
    /// Lateral creepage coefficient C22.
    pub c22: f64,
    /// Spin-lateral coupling coefficient C23 (= -C32).
    pub c23: f64,
    /// Spin coefficient C33.
    pub c33: f64,
}

impl KalkerCoefficients {
    /// Coefficients for `a_over_b` (> 0, a along the rolling direction) and
    /// Poisson's ratio `poisson_ratio` (0 <= nu <= 0.5), checked.
    pub fn new(a_over_b: f64, poisson_ratio: f64) -> Result<Self, WheelRailError> {
        if !(a_over_b.is_finite() && a_over_b > 0.0) {
            return Err(WheelRailError::InvalidInput {
                field: "a_over_b".into(),
                message: format!("expected a positive finite semi-axis ratio, found {a_over_b}"),
            });
        }
        if !(poisson_ratio.is_finite() && (0.0..=0.5).contains(&poisson_ratio)) {
            return Err(WheelRailError::InvalidInput {
                field: "poisson_ratio".into(),
                message: format!("expected 0 <= nu <= 0.5, found {poisson_ratio}"),
            });
        }
        Ok(Self::interpolate(a_over_b, poisson_ratio))
    }

    /// Unchecked interpolation (hot path; inputs as for [`KalkerCoefficients::new`],
    /// checked only in debug builds). Allocation-free.
    pub fn interpolate(a_over_b: f64, poisson_ratio: f64) -> Self {
        debug_assert!(a_over_b > 0.0 && (0.0..=0.5).contains(&poisson_ratio));
        let nu = poisson_ratio;
        let x = a_over_b.ln();
        let x_lo = node_x(0);
        let x_hi = node_x(NODES - 1);
        let mut c = [0.0; 4];
        if x < x_lo {
            let g = a_over_b;
            let g0 = TABLE_A_OVER_B[0];
            for (k, ck) in c.iter_mut().enumerate() {
                let end = nu_interp(k, 0, nu);
                *ck = end * asymptote_small_a(k, g, nu) / asymptote_small_a(k, g0, nu);
            }
        } else if x > x_hi {
            let g = 1.0 / a_over_b;
            let g0 = 1.0 / TABLE_A_OVER_B[NODES - 1];
            for (k, ck) in c.iter_mut().enumerate() {
                let end = nu_interp(k, NODES - 1, nu);
                *ck = if k == 3 {
                    end
                } else {
                    end * asymptote_small_b(k, g, nu) / asymptote_small_b(k, g0, nu)
                };
            }
        } else {
            let i = interval(x);
            for (k, ck) in c.iter_mut().enumerate() {
                let mut inv = [0.0; 3];
                for (j, invj) in inv.iter_mut().enumerate() {
                    *invj = 1.0 / pchip(&TABLE[k][j], i, x);
                }
                *ck = 1.0 / quadratic_in_nu(inv, nu);
            }
        }
        Self {
            c11: c[0],
            c22: c[1],
            c23: c[2],
            c33: c[3],
        }
    }

    /// Kalker's linear creep forces and spin moment on the wheel (patch axes;
    /// N, N, N m) for shear modulus `shear_modulus` (Pa), semi-axes `a`
    /// (rolling) and `b` (lateral) in m, and the creepages. See module docs.
    pub fn linear_forces(
        &self,
        shear_modulus: f64,
        a: f64,
        b: f64,
        creepages: &Creepages,
    ) -> TangentialForces {
        let c2 = a * b;
        let c = c2.sqrt();
        let g = shear_modulus;
        let Creepages {
            longitudinal: xi,
            lateral: eta,
            spin: phi,
        } = *creepages;
        TangentialForces {
            fx: -g * c2 * self.c11 * xi,
            fy: -g * c2 * (self.c22 * eta + c * self.c23 * phi),
            mz: -g * c2 * c * (-self.c23 * eta + c * self.c33 * phi),
        }
    }
}

/// 1/C interpolated quadratically through nu = 0, 0.25, 0.5 (Lagrange).
fn quadratic_in_nu(inv: [f64; 3], nu: f64) -> f64 {
    (nu - 0.25) * (nu - 0.5) * 8.0 * inv[0] - nu * (nu - 0.5) * 16.0 * inv[1]
        + nu * (nu - 0.25) * 8.0 * inv[2]
}

/// Coefficient `k` at table node `i`, interpolated in nu.
fn nu_interp(k: usize, i: usize, nu: f64) -> f64 {
    let inv = [
        1.0 / TABLE[k][0][i],
        1.0 / TABLE[k][1][i],
        1.0 / TABLE[k][2][i],
    ];
    1.0 / quadratic_in_nu(inv, nu)
}

/// Kalker's asymptotes for a << b, g = a/b -> 0 (CONTACT `linrol`; C33 from
/// Kalker 1990, App. E).
fn asymptote_small_a(k: usize, g: f64, nu: f64) -> f64 {
    match k {
        0 => PI * PI / (4.0 * (1.0 - nu)),
        1 => PI * PI / 4.0,
        2 => PI * g.sqrt() / (3.0 * (1.0 - nu)) * (1.0 + nu * ((16.0 / g).ln() - 5.0)),
        _ => PI * PI / (16.0 * (1.0 - nu) * g),
    }
}

/// Kalker's asymptotes for a >> b, g = b/a -> 0 (CONTACT `linrol`); not used for C33.
fn asymptote_small_b(k: usize, g: f64, nu: f64) -> f64 {
    let al = (16.0 / (g * g)).ln();
    let l4 = 4.0_f64.ln();
    match k {
        0 => 2.0 * PI / ((al - 2.0 * nu) * g) * (1.0 + (3.0 - l4) / (al - 2.0 * nu)),
        1 => {
            let d = (1.0 - nu) * al + 2.0 * nu;
            2.0 * PI / g * (1.0 + (1.0 - nu) * (3.0 - l4) / d) / d
        }
        _ => 2.0 * PI / (3.0 * g.powf(1.5) * ((1.0 - nu) * al - 2.0 + 4.0 * nu)),
    }
}

/// `ln(TABLE_A_OVER_B)`, precomputed (a test checks it against `ln`).
const LN_A_OVER_B: [f64; NODES] = [
    -LN_10,
    -1.6094379124341003,
    -1.2039728043259361,
    -0.916290731874155,
    -LN_2,
    -0.5108256237659907,
    -0.35667494393873245,
    -0.2231435513142097,
    -0.10536051565782628,
    0.0,
    0.10536051565782635,
    0.22314355131420976,
    0.3566749439387324,
    0.5108256237659907,
    LN_2,
    0.9162907318741551,
    1.2039728043259361,
    1.6094379124341003,
    LN_10,
];

#[inline]
fn node_x(i: usize) -> f64 {
    LN_A_OVER_B[i]
}

/// Index `i` of the interval [x_i, x_{i+1}] containing `x` (clamped).
fn interval(x: f64) -> usize {
    let mut i = 0;
    while i + 2 < NODES && x > node_x(i + 1) {
        i += 1;
    }
    i
}

/// PCHIP derivative at node `i` of data `y` on the nodes `x_i = ln(a/b)_i`.
fn pchip_slope(y: &[f64; NODES], i: usize) -> f64 {
    let h = |j: usize| node_x(j + 1) - node_x(j);
    let delta = |j: usize| (y[j + 1] - y[j]) / h(j);
    if i == 0 || i == NODES - 1 {
        // One-sided three-point estimate, shape-preserving (SciPy `_edge_case`).
        let (h0, h1, d0, d1) = if i == 0 {
            (h(0), h(1), delta(0), delta(1))
        } else {
            (
                h(NODES - 2),
                h(NODES - 3),
                delta(NODES - 2),
                delta(NODES - 3),
            )
        };
        let d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if d.signum() != d0.signum() || d0 == 0.0 {
            0.0
        } else if d0.signum() != d1.signum() && d.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            d
        }
    } else {
        let (hm, hp) = (h(i - 1), h(i));
        let (dm, dp) = (delta(i - 1), delta(i));
        if dm * dp <= 0.0 {
            0.0
        } else {
            let w1 = 2.0 * hp + hm;
            let w2 = hp + 2.0 * hm;
            (w1 + w2) / (w1 / dm + w2 / dp)
        }
    }
}

/// PCHIP value on interval `i` at `x`.
fn pchip(y: &[f64; NODES], i: usize, x: f64) -> f64 {
    let x0 = node_x(i);
    let hh = node_x(i + 1) - x0;
    let t = ((x - x0) / hh).clamp(0.0, 1.0);
    let (m0, m1) = (pchip_slope(y, i), pchip_slope(y, i + 1));
    let [h00, h10, h01, h11] = crate::hermite::basis(t);
    h00 * y[i] + h10 * hh * m0 + h01 * y[i + 1] + h11 * hh * m1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Rust table equals the cited data file.
    #[test]
    fn table_matches_data_file() {
        let csv = include_str!("../../data/kalker_table_e3.csv");
        let mut rows = 0;
        for line in csv
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("case") && !l.is_empty())
        {
            let f: Vec<&str> = line.split(',').collect();
            let g: f64 = f[1].parse().unwrap();
            let node = if f[0] == "a/b" {
                (g * 10.0).round() as usize - 1
            } else {
                assert_eq!(f[0], "b/a");
                NODES - (g * 10.0).round() as usize
            };
            for k in 0..4 {
                for j in 0..3 {
                    let v: f64 = f[2 + 3 * k + j].parse().unwrap();
                    assert_eq!(v, TABLE[k][j][node], "row {line}, coef {k}, nu col {j}");
                }
            }
            rows += 1;
        }
        assert_eq!(
            rows, NODES,
            "10 a/b rows and 9 b/a rows (a/b = 1 appears once)"
        );
    }

    #[test]
    fn precomputed_logs() {
        for i in 0..NODES {
            assert!(
                (LN_A_OVER_B[i] - TABLE_A_OVER_B[i].ln()).abs() < 1e-15,
                "node {i}"
            );
        }
    }

    #[test]
    fn interval_search() {
        assert_eq!(interval(0.1_f64.ln()), 0);
        assert_eq!(interval(0.15_f64.ln()), 0);
        assert_eq!(interval(10.0_f64.ln()), NODES - 2);
        assert_eq!(interval(1.05_f64.ln()), 9);
    }
}
