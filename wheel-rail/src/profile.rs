//! Wheel and rail cross-section profiles as smooth single-valued curves z(y).
//!
//! A [`Profile`] is a piecewise polynomial in the profile's own lateral
//! coordinate `y` (m, positive toward the field side) giving the height `z`
//! (m, **positive up**, i.e. away from the rail for a rail and into the wheel
//! body for a wheel), the slope `dz/dy` and the second derivative. Each
//! interval between knots carries a polynomial of degree at most five:
//!
//! * [`Profile::from_points`] builds a natural cubic interpolating spline
//!   through measured points (C2 everywhere, zero curvature at both ends);
//! * [`Profile::from_hermite_nodes`] builds a quintic Hermite spline from exact
//!   values, slopes and curvatures at the nodes (used by the built-in profiles,
//!   which sample their section formulas, see [`crate::builtin`]). Such a
//!   spline is C2 inside each formula section and reproduces the formulas'
//!   values, slopes and one-sided curvatures at the section joins.
//!
//! Evaluation at a lateral position costs a binary search over the knots
//! (O(log n)) or O(1) with a hint ([`Profile::eval_with_hint`]); evaluation at
//! an arc-length parameter ([`Profile::eval_at_arc_length`]) costs a binary
//! search plus a few Newton steps on a Gauss-Legendre arc-length integral.
//! Nothing allocates after construction.
//!
//! **Non-monotonic profiles.** A profile is a function z(y): its lateral
//! positions must strictly increase. Where a real profile turns vertical (the
//! S1002 flange back at y = -70 mm) the usable part is clipped before the
//! vertical tangent (the built-in S1002 stops at y = -69.5 mm, slope 77 deg);
//! a rail side face steeper than vertical cannot be represented and would be
//! rejected on loading. The arc-length parametrisation is provided for
//! consumers that march along the curve (3D contact search) and is exact to
//! the same representation.

use crate::WheelRailError;

/// Minimum number of points of a profile built from points.
pub const MIN_POINTS: usize = 10;

/// Height, slope and second derivative of a profile at one lateral position
/// (profile's own frame, z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfilePoint {
    /// Height z, m (positive up).
    pub z: f64,
    /// Slope dz/dy, dimensionless.
    pub dz: f64,
    /// Second derivative d2z/dy2, 1/m.
    pub d2z: f64,
}

impl ProfilePoint {
    /// Signed curvature of the curve (y, z(y)), 1/m:
    /// `d2z / (1 + dz^2)^(3/2)`, positive where the curve bends upward
    /// (concave seen from above).
    pub fn curvature(&self) -> f64 {
        // (1 + dz^2)^(3/2) as s sqrt(s): a tenth of `powf`'s cost (the
        // elastic search evaluates it twice per scan sample on conformal
        // stretches).
        let s = 1.0 + self.dz * self.dz;
        self.d2z / (s * s.sqrt())
    }

    /// Inclination of the tangent, `atan(dz/dy)`, rad.
    pub fn tangent_angle(&self) -> f64 {
        self.dz.atan()
    }
}

/// A profile point located by arc length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcPoint {
    /// Lateral position y, m (profile frame).
    pub y: f64,
    /// Height z, m (profile frame, up).
    pub z: f64,
    /// Tangent inclination atan(dz/dy), rad.
    pub tangent_angle: f64,
    /// Signed curvature, 1/m (see [`ProfilePoint::curvature`]).
    pub curvature: f64,
}

/// One node of a quintic Hermite profile (profile frame, SI, z up).
///
/// The second derivative may differ on the two sides of the node (a section
/// join where two formulas meet with different curvature).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HermiteNode {
    /// Lateral position, m.
    pub y: f64,
    /// Height, m.
    pub z: f64,
    /// Slope dz/dy.
    pub dz: f64,
    /// d2z/dy2 on the left side of the node (used by the interval ending here), 1/m.
    pub d2z_left: f64,
    /// d2z/dy2 on the right side of the node (used by the interval starting here), 1/m.
    pub d2z_right: f64,
}

/// A wheel or rail cross-section profile: a piecewise polynomial z(y).
///
/// Frame: the profile's own lateral coordinate `y` (m, positive toward the
/// field side) and height `z` (m, positive up). For a wheel, z = 0 at the
/// tape circle and the local radius is `r0 - z(y)`; for a rail, z = 0 at the
/// top of the untilted head and y = 0 on its centre line.
#[derive(Clone, Debug)]
pub struct Profile {
    name: String,
    knots: Vec<f64>,
    coef: Vec<[f64; 6]>,
    arc: Vec<f64>,
}

const GL5_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
const GL5_W: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

impl Profile {
    /// Natural cubic interpolating spline through points `(y[i], z[i])`
    /// (m, profile frame, z up). C2 everywhere; zero second derivative at
    /// both ends.
    ///
    /// Errors: fewer than [`MIN_POINTS`] points, lengths differ, non-finite
    /// values, or lateral positions not strictly increasing (the error names
    /// the 0-based point index in `field`).
    pub fn from_points(name: &str, y: &[f64], z: &[f64]) -> Result<Self, WheelRailError> {
        validate_points(name, y, z)?;
        let n = y.len();
        // Tridiagonal system for the knot second derivatives m[i] (natural ends).
        let mut m = vec![0.0; n];
        let mut c_prime = vec![0.0; n];
        let mut d_prime = vec![0.0; n];
        for i in 1..n - 1 {
            let h0 = y[i] - y[i - 1];
            let h1 = y[i + 1] - y[i];
            let a = h0 / 6.0;
            let b = (h0 + h1) / 3.0;
            let c = h1 / 6.0;
            let d = (z[i + 1] - z[i]) / h1 - (z[i] - z[i - 1]) / h0;
            let denom = b - a * c_prime[i - 1];
            c_prime[i] = c / denom;
            d_prime[i] = (d - a * d_prime[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            m[i] = d_prime[i] - c_prime[i] * m[i + 1];
        }
        let mut coef = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let h = y[i + 1] - y[i];
            let c1 = (z[i + 1] - z[i]) / h - h * (2.0 * m[i] + m[i + 1]) / 6.0;
            coef.push([
                z[i],
                c1,
                m[i] / 2.0,
                (m[i + 1] - m[i]) / (6.0 * h),
                0.0,
                0.0,
            ]);
        }
        Ok(Self::assemble(name, y.to_vec(), coef))
    }

    /// Quintic Hermite spline through nodes with given value, slope and
    /// one-sided second derivatives (profile frame, SI, z up). C1 at every
    /// node, C2 where `d2z_left == d2z_right`.
    ///
    /// Errors: fewer than two nodes, non-finite data, or node positions not
    /// strictly increasing.
    pub fn from_hermite_nodes(name: &str, nodes: &[HermiteNode]) -> Result<Self, WheelRailError> {
        if nodes.len() < 2 {
            return Err(WheelRailError::InvalidInput {
                field: format!("profile {name}"),
                message: format!("needs at least 2 Hermite nodes, got {}", nodes.len()),
            });
        }
        for (i, nd) in nodes.iter().enumerate() {
            if ![nd.y, nd.z, nd.dz, nd.d2z_left, nd.d2z_right]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(WheelRailError::InvalidInput {
                    field: format!("profile {name} node {i}"),
                    message: "non-finite value".into(),
                });
            }
            if i > 0 && nd.y <= nodes[i - 1].y {
                return Err(WheelRailError::InvalidInput {
                    field: format!("profile {name} node {i}"),
                    message: format!(
                        "lateral positions must strictly increase ({} after {})",
                        nd.y,
                        nodes[i - 1].y
                    ),
                });
            }
        }
        let knots: Vec<f64> = nodes.iter().map(|n| n.y).collect();
        let coef = nodes
            .windows(2)
            .map(|w| {
                quintic_hermite(
                    w[1].y - w[0].y,
                    (w[0].z, w[0].dz, w[0].d2z_right),
                    (w[1].z, w[1].dz, w[1].d2z_left),
                )
            })
            .collect();
        Ok(Self::assemble(name, knots, coef))
    }

    fn assemble(name: &str, knots: Vec<f64>, coef: Vec<[f64; 6]>) -> Self {
        let mut arc = Vec::with_capacity(knots.len());
        arc.push(0.0);
        let mut s = 0.0;
        for (i, c) in coef.iter().enumerate() {
            s += interval_arc(c, knots[i + 1] - knots[i]);
            arc.push(s);
        }
        Self {
            name: name.to_string(),
            knots,
            coef,
            arc,
        }
    }

    /// Name given at construction (built-in name or file path).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Returns the same profile under another name.
    pub fn with_name(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// Lateral extent `(y_min, y_max)`, m (profile frame).
    pub fn y_range(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// Knot positions, m (profile frame).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Total arc length of the profile, m.
    pub fn arc_length(&self) -> f64 {
        self.arc[self.arc.len() - 1]
    }

    /// Whether `y` (m) lies inside the profile's lateral extent.
    pub fn contains(&self, y: f64) -> bool {
        let (a, b) = self.y_range();
        y >= a && y <= b
    }

    /// Index of the interval containing `y` (clamped to the end intervals). O(log n).
    #[inline]
    pub fn locate(&self, y: f64) -> usize {
        let k = self.knots.partition_point(|&t| t <= y);
        k.saturating_sub(1).min(self.coef.len() - 1)
    }

    /// Index of the interval containing `y`, searched from `hint` outward:
    /// O(1) when `y` moved by a few intervals since the last call.
    #[inline]
    pub fn locate_from(&self, y: f64, hint: usize) -> usize {
        let last = self.coef.len() - 1;
        let mut i = hint.min(last);
        for _ in 0..8 {
            if y < self.knots[i] {
                if i == 0 {
                    return 0;
                }
                i -= 1;
            } else if y >= self.knots[i + 1] {
                if i == last {
                    return last;
                }
                i += 1;
            } else {
                return i;
            }
        }
        self.locate(y)
    }

    /// Height, slope and second derivative at lateral position `y` (m).
    /// Outside the extent the end polynomial is extrapolated; check with
    /// [`Profile::contains`] where that matters. O(log n), no allocation.
    #[inline]
    pub fn eval(&self, y: f64) -> ProfilePoint {
        self.eval_interval(self.locate(y), y)
    }

    /// As [`Profile::eval`], searching from `*hint` and updating it (O(1) for
    /// a marching caller).
    #[inline]
    pub fn eval_with_hint(&self, y: f64, hint: &mut usize) -> ProfilePoint {
        *hint = self.locate_from(y, *hint);
        self.eval_interval(*hint, y)
    }

    /// Height z(y), m.
    #[inline]
    pub fn height(&self, y: f64) -> f64 {
        self.eval(y).z
    }

    /// Slope dz/dy at `y`.
    #[inline]
    pub fn slope(&self, y: f64) -> f64 {
        self.eval(y).dz
    }

    /// Signed curvature at `y`, 1/m (see [`ProfilePoint::curvature`]).
    #[inline]
    pub fn curvature(&self, y: f64) -> f64 {
        self.eval(y).curvature()
    }

    /// Height and slope at `y` (m), searching from `*hint` and updating it:
    /// [`Profile::eval_with_hint`] without the second derivative (the same
    /// values, bit for bit), inlined into marching scans.
    #[inline(always)]
    pub(crate) fn z_dz_with_hint(&self, y: f64, hint: &mut usize) -> (f64, f64) {
        let i = self.locate_near(y, *hint);
        *hint = i;
        let c = &self.coef[i];
        let t = y - self.knots[i];
        let z = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let dz = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        (z, dz)
    }

    /// Slope at `y` (m), searching from `*hint` and updating it (the slope
    /// of [`Profile::eval_with_hint`], bit for bit), inlined into marching scans.
    #[inline(always)]
    pub(crate) fn dz_with_hint(&self, y: f64, hint: &mut usize) -> f64 {
        let i = self.locate_near(y, *hint);
        *hint = i;
        let c = &self.coef[i];
        let t = y - self.knots[i];
        c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])))
    }

    /// [`Profile::locate_from`] with the common case (still in the hinted
    /// interval) inlined.
    #[inline(always)]
    fn locate_near(&self, y: f64, hint: usize) -> usize {
        let k = &self.knots;
        let last = self.coef.len() - 1;
        let mut i = hint.min(last);
        if y >= k[i] {
            // Marching forward: a few intervals at most, else search.
            for _ in 0..4 {
                if i == last || y < k[i + 1] {
                    return i;
                }
                i += 1;
            }
            if i == last || y < k[i + 1] {
                return i;
            }
        } else if i > 0 && y >= k[i - 1] {
            return i - 1;
        }
        self.locate(y)
    }

    /// Bounds over interval `i`: `[min dz, max dz, min d2z, max d2z, min z,
    /// max z]` (the value at the interval start plus or minus the sum of the
    /// absolute Taylor terms of its polynomial: rigorous, not tight).
    pub(crate) fn interval_derivative_bounds(&self, i: usize) -> [f64; 6] {
        let c = &self.coef[i];
        let h = self.knots[i + 1] - self.knots[i];
        let e0 = h
            * (c[1].abs()
                + h * (c[2].abs() + h * (c[3].abs() + h * (c[4].abs() + h * c[5].abs()))));
        let e1 = h
            * (2.0 * c[2].abs()
                + h * (3.0 * c[3].abs() + h * (4.0 * c[4].abs() + h * 5.0 * c[5].abs())));
        let e2 = h * (6.0 * c[3].abs() + h * (12.0 * c[4].abs() + h * 20.0 * c[5].abs()));
        [
            c[1] - e1,
            c[1] + e1,
            2.0 * c[2] - e2,
            2.0 * c[2] + e2,
            c[0] - e0,
            c[0] + e0,
        ]
    }

    /// [`Profile::interval_derivative_bounds`] gathered on uniform bins of
    /// width `w` (m) from `a`: `[min dz, max dz, min d2z, max d2z, min z,
    /// max z]` per bin. An interval counts for every bin it touches (with a
    /// margin of 1e-6 bin for the rounding of the bin index).
    pub(crate) fn derivative_bounds_on_bins(&self, a: f64, w: f64, n: usize) -> Vec<[f64; 6]> {
        let empty = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut out = vec![empty; n];
        for i in 0..self.coef.len() {
            let (k0, k1) = (self.knots[i], self.knots[i + 1]);
            if k1 < a {
                continue;
            }
            let d = self.interval_derivative_bounds(i);
            let lo_bin = ((k0 - a) / w - 1e-6).max(0.0) as usize;
            let hi_bin = (((k1 - a) / w + 1e-6).max(0.0) as usize).min(n.saturating_sub(1));
            for b in out.iter_mut().take(hi_bin + 1).skip(lo_bin) {
                *b = merge_bounds(*b, d);
            }
        }
        out
    }

    #[inline]
    pub(crate) fn eval_interval(&self, i: usize, y: f64) -> ProfilePoint {
        let c = &self.coef[i];
        let t = y - self.knots[i];
        let z = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let dz = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let d2z = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        ProfilePoint { z, dz, d2z }
    }

    /// Arc length from the profile's first point to lateral position `y`, m.
    pub fn arc_length_at(&self, y: f64) -> f64 {
        let i = self.locate(y);
        self.arc[i] + interval_arc(&self.coef[i], y - self.knots[i])
    }

    /// Lateral position (m) at arc length `s` from the first point
    /// (clamped to the profile). O(log n), no allocation.
    pub fn y_at_arc_length(&self, s: f64) -> f64 {
        let (y0, y1) = self.y_range();
        if s <= 0.0 {
            return y0;
        }
        if s >= self.arc_length() {
            return y1;
        }
        let k = self.arc.partition_point(|&a| a <= s);
        let i = k.saturating_sub(1).min(self.coef.len() - 1);
        let h = self.knots[i + 1] - self.knots[i];
        let target = s - self.arc[i];
        let seg = self.arc[i + 1] - self.arc[i];
        // Newton on the interval's arc-length function, safeguarded by bisection.
        let (mut lo, mut hi) = (0.0, h);
        let mut t = h * target / seg;
        for _ in 0..50 {
            let f = interval_arc(&self.coef[i], t) - target;
            if f.abs() < 1e-15 {
                break;
            }
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let p = self.eval_interval(i, self.knots[i] + t);
            let mut tn = t - f / (1.0 + p.dz * p.dz).sqrt();
            if !(tn > lo && tn < hi) {
                tn = 0.5 * (lo + hi);
            }
            if (tn - t).abs() < 1e-16 {
                t = tn;
                break;
            }
            t = tn;
        }
        self.knots[i] + t
    }

    /// Point, tangent angle and curvature at arc length `s` (m) from the first point.
    pub fn eval_at_arc_length(&self, s: f64) -> ArcPoint {
        let y = self.y_at_arc_length(s);
        let p = self.eval(y);
        ArcPoint {
            y,
            z: p.z,
            tangent_angle: p.tangent_angle(),
            curvature: p.curvature(),
        }
    }
}

/// Union of two `[min dz, max dz, min d2z, max d2z, min z, max z]` bounds.
#[inline]
pub(crate) fn merge_bounds(a: [f64; 6], b: [f64; 6]) -> [f64; 6] {
    [
        a[0].min(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].max(b[3]),
        a[4].min(b[4]),
        a[5].max(b[5]),
    ]
}

/// Arc length of interval polynomial `c` over local [0, t] (5-point Gauss-Legendre).
fn interval_arc(c: &[f64; 6], t: f64) -> f64 {
    let half = 0.5 * t;
    let mut s = 0.0;
    for k in 0..5 {
        let x = half * (1.0 + GL5_X[k]);
        let dz = c[1] + x * (2.0 * c[2] + x * (3.0 * c[3] + x * (4.0 * c[4] + x * 5.0 * c[5])));
        s += GL5_W[k] * (1.0 + dz * dz).sqrt();
    }
    s * half
}

/// Coefficients of the quintic on [0, h] matching value, slope and second
/// derivative at both ends.
pub(crate) fn quintic_hermite(
    h: f64,
    (p0, m0, a0): (f64, f64, f64),
    (p1, m1, a1): (f64, f64, f64),
) -> [f64; 6] {
    let h2 = h * h;
    let h3 = h2 * h;
    let dp = p1 - p0;
    let c3 = (20.0 * dp - (8.0 * m1 + 12.0 * m0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3);
    let c4 =
        (-30.0 * dp + (14.0 * m1 + 16.0 * m0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h);
    let c5 = (12.0 * dp - 6.0 * (m1 + m0) * h - (a0 - a1) * h2) / (2.0 * h3 * h2);
    [p0, m0, 0.5 * a0, c3, c4, c5]
}

fn validate_points(name: &str, y: &[f64], z: &[f64]) -> Result<(), WheelRailError> {
    if y.len() != z.len() {
        return Err(WheelRailError::InvalidInput {
            field: format!("profile {name}"),
            message: format!("{} lateral positions but {} heights", y.len(), z.len()),
        });
    }
    if y.len() < MIN_POINTS {
        return Err(WheelRailError::InvalidInput {
            field: format!("profile {name}"),
            message: format!("needs at least {MIN_POINTS} points, got {}", y.len()),
        });
    }
    for i in 0..y.len() {
        if !y[i].is_finite() || !z[i].is_finite() {
            return Err(WheelRailError::InvalidInput {
                field: format!("profile {name} point {i}"),
                message: format!("non-finite value (y = {}, z = {})", y[i], z[i]),
            });
        }
        if i > 0 && y[i] <= y[i - 1] {
            return Err(WheelRailError::InvalidInput {
                field: format!("profile {name} point {i}"),
                message: format!(
                    "lateral positions must strictly increase ({} after {})",
                    y[i],
                    y[i - 1]
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn quintic_hermite_reproduces_a_quintic() {
        let f = |x: f64| {
            0.3 - 1.2 * x + 0.7 * x * x + 2.0 * x.powi(3) - 4.0 * x.powi(4) + 1.5 * x.powi(5)
        };
        let df = |x: f64| -1.2 + 1.4 * x + 6.0 * x * x - 16.0 * x.powi(3) + 7.5 * x.powi(4);
        let d2f = |x: f64| 1.4 + 12.0 * x - 48.0 * x * x + 30.0 * x.powi(3);
        let nodes: Vec<HermiteNode> = [0.0, 0.4, 0.5, 1.1]
            .iter()
            .map(|&x| HermiteNode {
                y: x,
                z: f(x),
                dz: df(x),
                d2z_left: d2f(x),
                d2z_right: d2f(x),
            })
            .collect();
        let p = Profile::from_hermite_nodes("q", &nodes).unwrap();
        for k in 0..=110 {
            let x = k as f64 * 0.01;
            let e = p.eval(x);
            assert_relative_eq!(e.z, f(x), epsilon = 1e-12);
            assert_relative_eq!(e.dz, df(x), epsilon = 1e-11);
            assert_relative_eq!(e.d2z, d2f(x), epsilon = 1e-9);
        }
    }

    #[test]
    fn natural_spline_reproduces_a_line_and_interpolates() {
        let y: Vec<f64> = (0..20)
            .map(|i| i as f64 * 0.01 + (i as f64 * 0.3).sin() * 1e-3)
            .collect();
        let z: Vec<f64> = y.iter().map(|v| 0.5 - 2.0 * v).collect();
        let p = Profile::from_points("line", &y, &z).unwrap();
        for k in 0..100 {
            let x = y[0] + (y[19] - y[0]) * k as f64 / 99.0;
            assert_relative_eq!(p.height(x), 0.5 - 2.0 * x, epsilon = 1e-14);
            assert_relative_eq!(p.slope(x), -2.0, epsilon = 1e-10);
        }
        let zs: Vec<f64> = y.iter().map(|v| (40.0 * v).sin()).collect();
        let q = Profile::from_points("sin", &y, &zs).unwrap();
        for i in 0..20 {
            assert_relative_eq!(q.height(y[i]), zs[i], epsilon = 1e-14);
        }
    }

    #[test]
    fn arc_length_of_a_circle_arc() {
        // Upper half circle of radius 0.1 m sampled with exact Hermite data.
        let r = 0.1_f64;
        let nodes: Vec<HermiteNode> = (0..=200)
            .map(|k| {
                let y = -0.09 + 0.18 * k as f64 / 200.0;
                let w = (r * r - y * y).sqrt();
                HermiteNode {
                    y,
                    z: w,
                    dz: -y / w,
                    d2z_left: -r * r / w.powi(3),
                    d2z_right: -r * r / w.powi(3),
                }
            })
            .collect();
        let p = Profile::from_hermite_nodes("circle", &nodes).unwrap();
        let exact = 2.0 * r * (0.9_f64).asin();
        assert_relative_eq!(p.arc_length(), exact, epsilon = 1e-12);
        for k in 0..=20 {
            let s = exact * k as f64 / 20.0;
            let ap = p.eval_at_arc_length(s);
            let theta = -(0.9_f64).asin() + s / r; // angle from the top, signed
            assert_relative_eq!(ap.y, r * theta.sin(), epsilon = 1e-12);
            assert_relative_eq!(ap.curvature, -1.0 / r, max_relative = 1e-5);
            assert_relative_eq!(p.arc_length_at(ap.y), s, epsilon = 1e-12);
        }
    }

    #[test]
    fn hint_search_matches_binary_search() {
        let y: Vec<f64> = (0..50).map(|i| (i as f64).powf(1.3) * 1e-3).collect();
        let z: Vec<f64> = y.iter().map(|v| v * v).collect();
        let p = Profile::from_points("h", &y, &z).unwrap();
        let mut hint = 0;
        for k in 0..500 {
            let x = -0.001 + 0.17 * k as f64 / 499.0;
            let a = p.eval(x);
            let b = p.eval_with_hint(x, &mut hint);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn bad_points_are_errors() {
        let y: Vec<f64> = (0..12).map(|i| i as f64).collect();
        let z = vec![0.0; 12];
        assert!(Profile::from_points("ok", &y, &z).is_ok());
        assert!(Profile::from_points("short", &y[..5], &z[..5]).is_err());
        let mut yd = y.clone();
        yd[4] = yd[3];
        assert!(Profile::from_points("dup", &yd, &z).is_err());
        let mut zn = z.clone();
        zn[2] = f64::NAN;
        assert!(Profile::from_points("nan", &y, &zn).is_err());
    }
}
