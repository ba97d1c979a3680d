//! A precomputed table of the Hertz ellipse shape, for the hot path.
//!
//! [`HertzGeometry::new`] solves Hertz's transcendental equation for the
//! axis ratio (Illinois iteration with elliptic integrals, about 0.9 us);
//! the elastic contact needs it for every patch at every evaluation, the KEC
//! for every new real-point shape. The
//! shape depends only on the curvature ratio `rho = max(A,B)/min(A,B)`, so
//! the axis ratio `g` and the elliptic integrals `K(e)`, `E(e)` are
//! tabulated once on `x = ln(rho)` in [0, ln 1e4] (step 0.01) and
//! interpolated by cubic Hermite polynomials with five-point slopes. Interpolation error below 1e-9 relative (tested);
//! ratios beyond the table fall back to the exact solution. One table
//! serves every contact model of a process ([`HertzTable::shared`]).

use std::f64::consts::PI;
use std::sync::OnceLock;

use crate::error::WheelRailError;
use crate::hertz::HertzGeometry;

const X_MAX: f64 = 9.210_340_371_976_184; // ln 1e4
const DX: f64 = 0.01;

/// The tabulated Hertz shape functions.
#[derive(Debug, Clone)]
pub struct HertzTable {
    /// Per node: value and slope d/dx of [g, K, E].
    nodes: Vec<[[f64; 2]; 3]>,
}

fn exact(x: f64) -> Result<[f64; 3], WheelRailError> {
    let g = HertzGeometry::new(1.0, x.exp())?;
    Ok([1.0 / g.a_over_b, g.elliptic_k, g.elliptic_e])
}

impl HertzTable {
    /// The process's one table, built on first use.
    pub fn shared() -> &'static HertzTable {
        static TABLE: OnceLock<HertzTable> = OnceLock::new();
        TABLE.get_or_init(|| {
            HertzTable::new().expect("the Hertz table's curvature ratios are valid")
        })
    }

    /// Builds the table (about 1000 exact solutions, ~3 ms).
    pub fn new() -> Result<Self, WheelRailError> {
        let n = (X_MAX / DX).round() as usize;
        // Two extra nodes at the end for the slopes' five-point stencil.
        let vals = (0..=n + 4)
            .map(|j| exact(j as f64 * DX))
            .collect::<Result<Vec<_>, _>>()?;
        let mut nodes = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let j = i;
            let mut node = [[0.0; 2]; 3];
            for k in 0..3 {
                let slope = if i < 2 {
                    // One-sided five-point stencil near the circle.
                    (-25.0 * vals[j][k] + 48.0 * vals[j + 1][k] - 36.0 * vals[j + 2][k]
                        + 16.0 * vals[j + 3][k]
                        - 3.0 * vals[j + 4][k])
                        / (12.0 * DX)
                } else {
                    (vals[j - 2][k] - 8.0 * vals[j - 1][k] + 8.0 * vals[j + 1][k] - vals[j + 2][k])
                        / (12.0 * DX)
                };
                node[k] = [vals[j][k], slope];
            }
            nodes.push(node);
        }
        Ok(Self { nodes })
    }

    /// The Hertz geometry for relative curvatures `a_coef` (x, rolling) and
    /// `b_coef` (y), 1/m, both positive: as [`HertzGeometry::new`].
    #[inline]
    pub fn geometry(&self, a_coef: f64, b_coef: f64) -> Result<HertzGeometry, WheelRailError> {
        if !(a_coef.is_finite() && b_coef.is_finite() && a_coef > 0.0 && b_coef > 0.0) {
            return HertzGeometry::new(a_coef, b_coef);
        }
        let (lo, hi) = if a_coef <= b_coef {
            (a_coef, b_coef)
        } else {
            (b_coef, a_coef)
        };
        let x = (hi / lo).ln();
        if x >= X_MAX {
            return HertzGeometry::new(a_coef, b_coef);
        }
        let i = ((x / DX) as usize).min(self.nodes.len() - 2);
        let t = (x - i as f64 * DX) / DX;
        let (p, q) = (&self.nodes[i], &self.nodes[i + 1]);
        let [h00, h10, h01, h11] = crate::hermite::basis(t);
        let f = |k: usize| h00 * p[k][0] + h10 * DX * p[k][1] + h01 * q[k][0] + h11 * DX * q[k][1];
        let (g, kk, ee) = (f(0).min(1.0), f(1), f(2));
        let m = (2.0 * ee / (PI * g * g)).cbrt();
        Ok(HertzGeometry {
            a_coef,
            b_coef,
            a_over_b: if a_coef <= b_coef { 1.0 / g } else { g },
            eccentricity: ((1.0 - g) * (1.0 + g)).sqrt(),
            m,
            n: g * m,
            r: 2.0 * kk / (PI * m),
            elliptic_k: kk,
            elliptic_e: ee,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_the_exact_hertz_solution() {
        let t = HertzTable::new().unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            // Curvature ratios from 1 to ~8000, both orientations.
            let rho = (i as f64 * 0.00449).exp();
            for (a, b) in [(2.17, 2.17 * rho), (2.17 * rho, 2.17)] {
                let ex = HertzGeometry::new(a, b).unwrap().contact(5e4, 1.15e11);
                let tb = t.geometry(a, b).unwrap().contact(5e4, 1.15e11);
                for (u, v) in [(ex.a, tb.a), (ex.b, tb.b), (ex.approach, tb.approach)] {
                    worst = worst.max((u / v - 1.0).abs());
                }
            }
        }
        assert!(worst < 1e-9, "worst relative error {worst:e}");
        // Outside the table and for invalid input: the exact path.
        assert!(t.geometry(1.0, 2e4).is_ok());
        assert!(t.geometry(-1.0, 2.0).is_err());
    }
}
