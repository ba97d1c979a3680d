//! Kalker's linear creep coefficients C11, C22, C23, C33 for a Hertzian
//! (elliptical) contact, interpolated in the axis ratio a/b and Poisson's
//! ratio, and Kalker's linear creep-force law.
//!
//! # Data
//!
//! Kalker (1990), Table E.3, at nu = 0, 0.25, 0.5 for g = a/b = 0.1..1 and
//! g = b/a = 0.1..1 (a: semi-axis in the rolling direction, b: lateral).
//! The numbers and their provenance are in `wheel-rail/data/kalker_table_e3.csv`,
//! which is read at compile time (tests check the parse against `str::parse`
//! and against values printed in the table).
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
/// nu index 0, 1, 2 is nu = 0, 0.25, 0.5. Read at compile time from the
/// cited data file (a malformed file is a compile error); each entry is the
/// `f64` nearest the printed decimal, as a literal would be.
const TABLE: [[[f64; NODES]; 3]; 4] = parse_table(include_str!("../../data/kalker_table_e3.csv"));

/// Parses `wheel-rail/data/kalker_table_e3.csv` (module docs): `#` comment
/// lines, the header line (`case,...`), then one row per axis ratio, `case`
/// (`a/b` or `b/a`), `g` and the 12 coefficients C11, C22, C23, C33 at nu =
/// 0, 0.25, 0.5. Every node must appear exactly once.
const fn parse_table(csv: &str) -> [[[f64; NODES]; 3]; 4] {
    let b = csv.as_bytes();
    let mut table = [[[0.0; NODES]; 3]; 4];
    let mut seen = [false; NODES];
    let mut i = 0;
    while i < b.len() {
        let end = line_end(b, i);
        if end > i && b[i] != b'#' && b[i] != b'c' {
            // `a/b` or `b/a`, then g in tenths.
            assert!(end - i > 4 && b[i + 1] == b'/' && b[i + 3] == b',');
            let small_a = b[i] == b'a' && b[i + 2] == b'b';
            assert!(small_a || (b[i] == b'b' && b[i + 2] == b'a'));
            let (m, k, mut j) = decimal(b, i + 4, end);
            assert!(k <= 1);
            let tenths = if k == 0 { m * 10 } else { m } as usize;
            assert!(tenths >= 1 && tenths <= 10);
            let node = if small_a {
                tenths - 1
            } else {
                assert!(tenths < 10, "a/b = 1 is an a/b row");
                NODES - tenths
            };
            assert!(!seen[node], "a node appears twice");
            seen[node] = true;
            let mut col = 0;
            while col < 12 {
                assert!(j < end && b[j] == b',');
                let (m, k, next) = decimal(b, j + 1, end);
                table[col / 3][col % 3][node] = m as f64 / pow10(k);
                j = next;
                col += 1;
            }
            assert!(j == end, "13 values a row");
        }
        i = end + 1;
    }
    let mut n = 0;
    while n < NODES {
        assert!(seen[n], "a node is missing");
        n += 1;
    }
    table
}

/// Index of the end of the line starting at `i` (its `\n`, or the end).
const fn line_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && b[i] != b'\n' {
        i += 1;
    }
    i
}

/// The unsigned decimal `d.ddd` at `b[i..end]` up to the next comma: its
/// digits as an integer `m` and the number of decimals `k` (value `m /
/// 10^k`), and the index after it.
const fn decimal(b: &[u8], mut i: usize, end: usize) -> (u64, u32, usize) {
    let (mut m, mut k, mut point) = (0u64, 0u32, false);
    let start = i;
    while i < end && b[i] != b',' && b[i] != b'\r' {
        if b[i] == b'.' {
            assert!(!point);
            point = true;
        } else {
            assert!(b[i].is_ascii_digit());
            m = m * 10 + (b[i] - b'0') as u64;
            k += point as u32;
        }
        i += 1;
    }
    assert!(i > start && m < (1 << 53));
    if i < end && b[i] == b'\r' {
        i += 1;
    }
    (m, k, i)
}

/// `10^k`, exact for the table's few decimals: `m / 10^k` of two exact
/// doubles is then the double nearest `m / 10^k`, which is what Rust's
/// literal (and `str::parse`) gives.
const fn pow10(k: u32) -> f64 {
    assert!(k <= 22);
    let mut p = 1.0;
    let mut n = 0;
    while n < k {
        p *= 10.0;
        n += 1;
    }
    p
}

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
                    *invj = 1.0 / pchip(&TABLE[k][j], &SLOPES[k][j], i, x);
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

/// `x_{j+1} - x_j` of the nodes `x_i = ln(a/b)_i`.
const fn node_step(j: usize) -> f64 {
    LN_A_OVER_B[j + 1] - LN_A_OVER_B[j]
}

/// The divided difference of `y` on the interval `[x_j, x_{j+1}]`.
const fn node_delta(y: &[f64; NODES], j: usize) -> f64 {
    (y[j + 1] - y[j]) / node_step(j)
}

/// PCHIP derivative at node `i` of data `y` on the nodes `x_i = ln(a/b)_i`.
/// Evaluated at compile time into [`SLOPES`] (IEEE arithmetic there as at
/// run time: a test checks the bits against a run-time evaluation).
const fn pchip_slope(y: &[f64; NODES], i: usize) -> f64 {
    if i == 0 || i == NODES - 1 {
        // One-sided three-point estimate, shape-preserving (SciPy `_edge_case`).
        let (h0, h1, d0, d1) = if i == 0 {
            (
                node_step(0),
                node_step(1),
                node_delta(y, 0),
                node_delta(y, 1),
            )
        } else {
            (
                node_step(NODES - 2),
                node_step(NODES - 3),
                node_delta(y, NODES - 2),
                node_delta(y, NODES - 3),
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
        let (hm, hp) = (node_step(i - 1), node_step(i));
        let (dm, dp) = (node_delta(y, i - 1), node_delta(y, i));
        if dm * dp <= 0.0 {
            0.0
        } else {
            let w1 = 2.0 * hp + hm;
            let w2 = hp + 2.0 * hm;
            (w1 + w2) / (w1 / dm + w2 / dp)
        }
    }
}

/// The PCHIP slopes of every coefficient and nu column of [`TABLE`] at
/// every node (`[coefficient][nu index][node]`, as [`TABLE`]): they depend
/// on the table only, so [`KalkerCoefficients::interpolate`] reads them
/// instead of solving 24 of them per call (the same values).
const SLOPES: [[[f64; NODES]; 3]; 4] = {
    let mut out = [[[0.0; NODES]; 3]; 4];
    let mut k = 0;
    while k < 4 {
        let mut j = 0;
        while j < 3 {
            let mut i = 0;
            while i < NODES {
                out[k][j][i] = pchip_slope(&TABLE[k][j], i);
                i += 1;
            }
            j += 1;
        }
        k += 1;
    }
    out
};

/// PCHIP value on interval `i` at `x` of data `y` with node slopes `m`
/// ([`SLOPES`]).
fn pchip(y: &[f64; NODES], m: &[f64; NODES], i: usize, x: f64) -> f64 {
    let x0 = node_x(i);
    let hh = node_x(i + 1) - x0;
    let t = ((x - x0) / hh).clamp(0.0, 1.0);
    let (m0, m1) = (m[i], m[i + 1]);
    let [h00, h10, h01, h11] = crate::hermite::basis(t);
    h00 * y[i] + h10 * hh * m0 + h01 * y[i + 1] + h11 * hh * m1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The compile-time parse of the data file equals `str::parse` of
    /// every entry (the nearest `f64` to each printed decimal).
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

    /// Entries as printed in Kalker (1990), Table E.3, at the corners and
    /// the middle of the table, and the C23 entry whose misprint the data
    /// file notes.
    #[test]
    fn table_has_published_values() {
        let nu0 = 0;
        let (nu25, nu5) = (1, 2);
        // [coefficient][nu][node]; node 0: a/b = 0.1, 9: a/b = 1, 18: b/a = 0.1.
        assert_eq!(TABLE[0][nu0][0], 2.51);
        assert_eq!(TABLE[0][nu5][18], 12.9);
        assert_eq!(TABLE[1][nu5][18], 16.0);
        assert_eq!(TABLE[1][nu25][9], 3.67);
        assert_eq!(TABLE[2][nu0][0], 0.334);
        assert_eq!(TABLE[2][nu25][7], 1.25);
        assert_eq!(TABLE[3][nu0][0], 6.42);
        assert_eq!(TABLE[3][nu5][18], 0.228);
        assert_eq!(TABLE[3][nu25][12], 0.965);
    }

    /// At nu = 0 the longitudinal and lateral problems are the same
    /// (Kalker 1967): C11 = C22 at every axis ratio, while for nu > 0 they
    /// differ at every node.
    #[test]
    fn c11_equals_c22_at_zero_poisson_ratio() {
        assert_eq!(TABLE[0][0], TABLE[1][0]);
        for j in 1..3 {
            assert!(TABLE[0][j].iter().zip(&TABLE[1][j]).all(|(a, b)| a != b));
        }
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

    /// The compile-time slopes are bit for bit the run-time evaluation of
    /// the same formula (and not all zero).
    #[test]
    fn compile_time_slopes_match_run_time() {
        let mut nonzero = 0;
        for k in 0..4 {
            for j in 0..3 {
                let y = std::hint::black_box(TABLE[k][j]);
                for i in 0..NODES {
                    let run = pchip_slope(&y, std::hint::black_box(i));
                    assert_eq!(SLOPES[k][j][i].to_bits(), run.to_bits(), "{k} {j} {i}");
                    nonzero += usize::from(run != 0.0);
                }
            }
        }
        assert!(nonzero > 100, "{nonzero} non-zero slopes");
    }

    #[test]
    fn interval_search() {
        assert_eq!(interval(0.1_f64.ln()), 0);
        assert_eq!(interval(0.15_f64.ln()), 0);
        assert_eq!(interval(10.0_f64.ln()), NODES - 2);
        assert_eq!(interval(1.05_f64.ln()), 9);
    }
}
