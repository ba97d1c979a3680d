//! Track centreline geometry: tangents, clothoid transitions and circular
//! curves, with superelevation (cant), evaluated exactly at any arc length.
//!
//! # Frames and conventions
//!
//! * Global frame: X, Y horizontal, Z up. The centreline lies in the plane
//!   Z = 0 (no vertical alignment in this model).
//! * Track frame at arc length `s`: origin on the centreline, X tangent
//!   forward, Y to the left, Z up, then rotated by the **cant angle** about X.
//!   Its rotation is `A_t(s) = Rz(heading(s)) * Rx(cant(s))`.
//! * Curvature is signed: positive turns left (heading increases).
//! * Cant is the signed roll of the track frame about its X axis (right-hand
//!   rule, rad): positive raises the **left** rail. A left curve with
//!   superelevation therefore has a negative cant angle; the builder's
//!   [`CurveDirection`] helpers take a positive superelevation angle and
//!   apply the sign.
//!
//! In a transition (clothoid) curvature and cant vary linearly with arc
//! length; in a circular curve both are constant. Positions are exact: circles
//! in closed form, clothoids from nodes every
//! [`TRANSITION_NODE_SPACING`] metres at most (pre-integrated by
//! Gauss-Legendre quadrature of `(cos heading, sin heading)`), then by an
//! exactly integrated power series of the phase from the nearest node, which
//! needs no trigonometric call (error far below 1e-12 m, see the tests
//! against the Fresnel series). Outside `[0, length]` the track continues with
//! the boundary curvature and cant held constant.

use nalgebra::{Matrix3, Vector3};

use crate::WheelRailError;
use crate::irregularity::{RailIrregularities, RailIrregularitySample};

/// Largest spacing of the pre-integrated nodes inside a transition, m
/// (smaller where the curvature exceeds 1/80 1/m).
pub const TRANSITION_NODE_SPACING: f64 = 2.0;

/// Direction of a curve, seen travelling towards increasing `s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveDirection {
    /// Curve to the left (positive curvature; right rail raised by cant).
    Left,
    /// Curve to the right (negative curvature; left rail raised by cant).
    Right,
}

impl CurveDirection {
    /// Signed curvature (1/m) of a curve of radius `radius` (m); an infinite
    /// radius gives 0.
    pub fn curvature(self, radius: f64) -> f64 {
        let k = if radius.is_infinite() {
            0.0
        } else {
            1.0 / radius
        };
        match self {
            CurveDirection::Left => k,
            CurveDirection::Right => -k,
        }
    }

    /// Signed track-frame roll (rad, about track X) for a superelevation angle
    /// `superelevation` (rad, positive raises the outer rail).
    pub fn cant(self, superelevation: f64) -> f64 {
        match self {
            CurveDirection::Left => -superelevation,
            CurveDirection::Right => superelevation,
        }
    }
}

/// Superelevation angle (rad) from the height difference `height` (m) of the
/// rails over the distance `rail_distance` (m) between their running points
/// (commonly 1.5 m for standard gauge).
pub fn superelevation_angle(height: f64, rail_distance: f64) -> f64 {
    (height / rail_distance).asin()
}

/// The kind of a track segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// Straight track, zero curvature, constant cant.
    Tangent,
    /// Clothoid transition: curvature and cant linear in arc length.
    Transition,
    /// Circular curve: constant curvature and cant.
    Curve,
}

/// One segment of a [`Track`].
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Segment type.
    pub kind: SegmentKind,
    /// Arc length at the segment start, m.
    pub s_start: f64,
    /// Segment length, m.
    pub length: f64,
    /// Heading at the start (angle of the tangent from global X), rad.
    pub heading_start: f64,
    /// Signed curvature at the start, 1/m (positive: left).
    pub curvature_start: f64,
    /// Signed curvature at the end, 1/m.
    pub curvature_end: f64,
    /// Cant (track-frame roll about X, positive raises the left rail) at the start, rad.
    pub cant_start: f64,
    /// Cant at the end, rad.
    pub cant_end: f64,
    /// Global (x, y) of the centreline at the start, m.
    pub position_start: [f64; 2],
    /// `heading_start.sin_cos()`, computed once (a tangent's position needs
    /// it at every lookup).
    heading_start_sin_cos: (f64, f64),
    /// Transition only: node spacing, m.
    node_spacing: f64,
    /// Transition only: `[x, y, cos heading, sin heading]` at the nodes `s_start + k * node_spacing`.
    nodes: Vec<[f64; 4]>,
}

impl Segment {
    fn curvature_rate(&self) -> f64 {
        (self.curvature_end - self.curvature_start) / self.length
    }
    fn cant_rate(&self) -> f64 {
        (self.cant_end - self.cant_start) / self.length
    }
    /// Heading at local arc length `u` (m from the segment start), rad.
    fn heading(&self, u: f64) -> f64 {
        self.heading_start + self.curvature_start * u + 0.5 * self.curvature_rate() * u * u
    }
    /// Exact position at local arc length `u` in `[0, length]` (or beyond, with
    /// the segment's own law).
    fn position(&self, u: f64) -> [f64; 2] {
        let [x0, y0] = self.position_start;
        match self.kind {
            SegmentKind::Tangent => {
                let (s, c) = self.heading_start_sin_cos;
                [x0 + u * c, y0 + u * s]
            }
            SegmentKind::Curve => arc(
                self.position_start,
                self.heading_start,
                self.curvature_start,
                u,
            ),
            SegmentKind::Transition => {
                let k =
                    ((u / self.node_spacing).floor().max(0.0) as usize).min(self.nodes.len() - 1);
                let u0 = k as f64 * self.node_spacing;
                let [xn, yn, c, s] = self.nodes[k];
                let d = u - u0;
                if d.abs() > 2.0 * self.node_spacing {
                    // Far outside the table (extension): quadrature.
                    let [dx, dy] = gauss_heading_integral(|v| self.heading(v), u0, u);
                    return [xn + dx, yn + dy];
                }
                let kappa = self.curvature_start + self.curvature_rate() * u0;
                let (re, im) = phase_integral(kappa * d, 0.5 * self.curvature_rate() * d * d);
                [xn + d * (c * re - s * im), yn + d * (s * re + c * im)]
            }
        }
    }
}

/// Position on a circular arc (constant curvature `k`) after arc length `u`,
/// in a form that stays exact as `k -> 0`.
fn arc(p0: [f64; 2], heading: f64, k: f64, u: f64) -> [f64; 2] {
    let half = 0.5 * k * u;
    let sinc = if half.abs() < 1e-4 {
        1.0 - half * half / 6.0 + half.powi(4) / 120.0
    } else {
        half.sin() / half
    };
    let (s, c) = (heading + half).sin_cos();
    [p0[0] + u * sinc * c, p0[1] + u * sinc * s]
}

/// `(1/d) ∫_0^d exp(i (k v + a v^2 / 2)) dv` as `(re, im)`, with `x = k d`
/// and `y = a d^2 / 2`: the power series `sum_n i^n / n! ∫_0^1 (x t + y
/// t^2)^n dt`, each term expanded binomially and integrated exactly. Terms are
/// summed until the remainder bound `z^(n+1) / (n+1)!` (`z = |x| + |y|`) is
/// below 1e-17; the nodes keep `z <= 0.05`, so a handful of terms suffice and
/// no trigonometric function is evaluated.
fn phase_integral(x: f64, y: f64) -> (f64, f64) {
    let z = x.abs() + y.abs();
    let (mut re, mut im) = (1.0, 0.0);
    let mut inv_fact = 1.0;
    let mut bound = 1.0;
    let mut xn = 1.0; // x^n
    for n in 1..40usize {
        inv_fact /= n as f64;
        bound *= z / n as f64;
        xn *= x;
        // P_n = sum_j C(n, j) x^(n-j) y^j / (n + j + 1), by the recurrence
        // x^(n-j-1) y^(j+1) = x^(n-j) y^j * (y / x) when x != 0.
        let p = if x != 0.0 {
            let ratio = y / x;
            let mut p = 0.0;
            let mut term = xn; // C(n, j) x^(n-j) y^j
            for j in 0..=n {
                p += term * RECIP[n + j + 1];
                term *= ratio * (n - j) as f64 * RECIP[j + 1];
            }
            p
        } else {
            y.powi(n as i32) * RECIP[2 * n + 1]
        };
        let t = p * inv_fact;
        match n % 4 {
            0 => re += t,
            1 => im += t,
            2 => re -= t,
            _ => im -= t,
        }
        if bound * z / (n + 1) as f64 <= 1e-17 {
            break;
        }
    }
    (re, im)
}

/// `RECIP[k] = 1 / k` (`RECIP[0]` unused).
const RECIP: [f64; 82] = {
    let mut r = [0.0; 82];
    let mut k = 1;
    while k < 82 {
        r[k] = 1.0 / k as f64;
        k += 1;
    }
    r
};

/// Gauss-Legendre nodes and weights on [-1, 1], 6 points (exact to degree 11).
const GL6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_35),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_35),
];

/// `∫_a^b (cos h(v), sin h(v)) dv` by 6-point Gauss-Legendre, split into panels
/// short enough that the heading changes by little on each (the callers keep
/// `b - a <= TRANSITION_NODE_SPACING`, where railway headings change by
/// < 0.02 rad, so one panel suffices; longer spans are split).
fn gauss_heading_integral(h: impl Fn(f64) -> f64, a: f64, b: f64) -> [f64; 2] {
    let span = b - a;
    if span == 0.0 {
        return [0.0, 0.0];
    }
    // Bound the heading change per panel to 0.1 rad (error ~ 0.1^12 / 12! relative).
    let dh = (h(b) - h(a)).abs() + (h(0.5 * (a + b)) - h(a)).abs();
    let panels = ((dh / 0.1).ceil() as usize).clamp(1, 10_000);
    let w = span / panels as f64;
    let (mut sx, mut sy) = (0.0, 0.0);
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * w;
        for &(xi, wi) in &GL6 {
            let (s, c) = h(mid + 0.5 * w * xi).sin_cos();
            sx += wi * c;
            sy += wi * s;
        }
    }
    [0.5 * w * sx, 0.5 * w * sy]
}

/// The centreline state at one arc length: everything a body in trajectory
/// coordinates needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Arc length, m.
    pub s: f64,
    /// Centreline position, global frame, m.
    pub position: Vector3<f64>,
    /// Heading: angle of the tangent from global X about global Z, rad.
    pub heading: f64,
    /// Signed curvature `d heading / ds`, 1/m (positive: left).
    pub curvature: f64,
    /// `d curvature / ds`, 1/m^2.
    pub curvature_rate: f64,
    /// Cant: roll of the track frame about its X axis, rad (positive raises the left rail).
    pub cant: f64,
    /// `d cant / ds`, rad/m.
    pub cant_rate: f64,
    /// `d^2 cant / ds^2`, rad/m^2 (zero inside every segment type here).
    pub cant_rate2: f64,
}

impl TrackPoint {
    /// Rotation of the track frame, `A_t = Rz(heading) * Rx(cant)`: maps
    /// track-frame components to global ones.
    pub fn rotation(&self) -> Matrix3<f64> {
        let (sp, cp) = self.heading.sin_cos();
        let (sf, cf) = self.cant.sin_cos();
        Matrix3::new(cp, -sp * cf, sp * sf, sp, cp * cf, -cp * sf, 0.0, sf, cf)
    }

    /// Unit tangent (global), `d position / ds`.
    pub fn tangent(&self) -> Vector3<f64> {
        let (sp, cp) = self.heading.sin_cos();
        Vector3::new(cp, sp, 0.0)
    }

    /// Angular rate of the track frame per unit arc length, in track-frame
    /// components, rad/m: `A_t^T dA_t/ds = skew(omega)` with
    /// `omega = [cant_rate, curvature sin(cant), curvature cos(cant)]`.
    pub fn frame_rate(&self) -> Vector3<f64> {
        let (sf, cf) = self.cant.sin_cos();
        Vector3::new(self.cant_rate, self.curvature * sf, self.curvature * cf)
    }
}

/// A track centreline built from segments, with optional rail irregularities.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    segments: Vec<Segment>,
    irregularities: RailIrregularities,
}

impl Track {
    /// A straight track of infinite extent along global X (one tangent of length 1 m,
    /// extended at both ends).
    pub fn straight() -> Self {
        TrackBuilder::new()
            .tangent(1.0)
            .build()
            .expect("a unit tangent is a valid track")
    }

    /// The segments in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total length of the defined segments, m.
    pub fn length(&self) -> f64 {
        let last = self.segments.last().expect("a track has a segment");
        last.s_start + last.length
    }

    /// Rail irregularities (zero unless set).
    #[inline]
    pub fn irregularities(&self) -> &RailIrregularities {
        &self.irregularities
    }

    /// Replaces the rail irregularities.
    pub fn set_irregularities(&mut self, irregularities: RailIrregularities) {
        self.irregularities = irregularities;
    }

    /// Builder-style [`Track::set_irregularities`].
    pub fn with_irregularities(mut self, irregularities: RailIrregularities) -> Self {
        self.irregularities = irregularities;
        self
    }

    /// Rail irregularities at arc length `s` (m).
    pub fn irregularity_at(&self, s: f64) -> RailIrregularitySample {
        self.irregularities.at(s)
    }

    fn segment_index(&self, s: f64) -> usize {
        // partition_point: first segment whose start is > s.
        let i = self.segments.partition_point(|g| g.s_start <= s);
        i.saturating_sub(1)
    }

    /// Exact centreline state at arc length `s` (m). Allocation-free. At a
    /// segment joint this is the state of the segment that starts there (the
    /// right limit); see [`Track::point_before`].
    pub fn point(&self, s: f64) -> TrackPoint {
        self.point_in(self.segment_index(s), s)
    }

    /// Left limit of the centreline state at `s`: at a segment joint, the end
    /// state of the segment that ends there (curvature rate and cant rate may
    /// differ from [`Track::point`]); elsewhere identical to it.
    pub fn point_before(&self, s: f64) -> TrackPoint {
        let i = self
            .segments
            .partition_point(|g| g.s_start < s)
            .saturating_sub(1);
        self.point_in(i, s)
    }

    /// Arc lengths of the segment joints where the track frame's angular rate
    /// per unit `s` ([`TrackPoint::frame_rate`]: cant rate or curvature)
    /// jumps. A body in trajectory coordinates crossing such a joint keeps its
    /// absolute velocity only if its coordinate velocities jump (see the
    /// engine's track-joint handling).
    pub fn frame_rate_joints(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for w in self.segments.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if a.cant_rate() != b.cant_rate()
                || a.curvature_end != b.curvature_start
                || a.cant_end != b.cant_start
            {
                v.push(b.s_start);
            }
        }
        v
    }

    fn point_in(&self, i: usize, s: f64) -> TrackPoint {
        let g = &self.segments[i];
        let u = s - g.s_start;
        let last = i + 1 == self.segments.len();
        if u < 0.0 && i == 0 {
            // Before the track start: constant boundary curvature and cant.
            let p = arc(g.position_start, g.heading_start, g.curvature_start, u);
            return TrackPoint {
                s,
                position: Vector3::new(p[0], p[1], 0.0),
                heading: g.heading_start + g.curvature_start * u,
                curvature: g.curvature_start,
                curvature_rate: 0.0,
                cant: g.cant_start,
                cant_rate: 0.0,
                cant_rate2: 0.0,
            };
        }
        if last && u > g.length {
            let pe = g.position(g.length);
            let he = g.heading(g.length);
            let d = u - g.length;
            let p = arc(pe, he, g.curvature_end, d);
            return TrackPoint {
                s,
                position: Vector3::new(p[0], p[1], 0.0),
                heading: he + g.curvature_end * d,
                curvature: g.curvature_end,
                curvature_rate: 0.0,
                cant: g.cant_end,
                cant_rate: 0.0,
                cant_rate2: 0.0,
            };
        }
        let p = g.position(u);
        let kr = g.curvature_rate();
        let cr = g.cant_rate();
        TrackPoint {
            s,
            position: Vector3::new(p[0], p[1], 0.0),
            heading: g.heading(u),
            curvature: g.curvature_start + kr * u,
            curvature_rate: kr,
            cant: g.cant_start + cr * u,
            cant_rate: cr,
            cant_rate2: 0.0,
        }
    }
}

/// Builds a [`Track`] segment by segment. Each segment starts where the
/// previous one ended (position and heading continuous). Curvature and cant of
/// a transition start from the previous segment's end values; a tangent or
/// curve sets its own (a jump is allowed but is the user's choice).
#[derive(Debug, Clone, Default)]
pub struct TrackBuilder {
    specs: Vec<(SegmentKind, f64, f64, f64)>, // kind, length, curvature_end, cant_end
    heading: f64,
    start: [f64; 2],
}

impl TrackBuilder {
    /// Starts at the global origin heading along +X.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the start position (global x, y, m) and heading (rad).
    pub fn start(mut self, x: f64, y: f64, heading: f64) -> Self {
        self.start = [x, y];
        self.heading = heading;
        self
    }

    /// A tangent (straight) of `length` m with zero cant.
    pub fn tangent(self, length: f64) -> Self {
        self.tangent_canted(length, 0.0)
    }

    /// A tangent of `length` m with constant signed cant `cant` (rad, positive raises the left rail).
    pub fn tangent_canted(mut self, length: f64, cant: f64) -> Self {
        self.specs.push((SegmentKind::Tangent, length, 0.0, cant));
        self
    }

    /// A clothoid transition of `length` m to signed curvature `curvature_end`
    /// (1/m) and signed cant `cant_end` (rad), both linear in arc length from
    /// the previous segment's end values.
    pub fn transition_signed(mut self, length: f64, curvature_end: f64, cant_end: f64) -> Self {
        self.specs
            .push((SegmentKind::Transition, length, curvature_end, cant_end));
        self
    }

    /// A clothoid transition of `length` m into a `direction` curve of radius
    /// `radius_end` (m, `f64::INFINITY` for a transition back to tangent) with
    /// superelevation `superelevation_end` (rad, positive raises the outer rail).
    pub fn transition(
        self,
        length: f64,
        radius_end: f64,
        direction: CurveDirection,
        superelevation_end: f64,
    ) -> Self {
        let k = direction.curvature(radius_end);
        let c = direction.cant(superelevation_end);
        self.transition_signed(length, k, c)
    }

    /// A circular curve of `length` m, signed curvature `curvature` (1/m) and signed cant (rad).
    pub fn curve_signed(mut self, length: f64, curvature: f64, cant: f64) -> Self {
        self.specs
            .push((SegmentKind::Curve, length, curvature, cant));
        self
    }

    /// A circular `direction` curve of `length` m, radius `radius` (m) and
    /// superelevation `superelevation` (rad, positive raises the outer rail).
    pub fn curve(
        self,
        length: f64,
        radius: f64,
        direction: CurveDirection,
        superelevation: f64,
    ) -> Self {
        let k = direction.curvature(radius);
        let c = direction.cant(superelevation);
        self.curve_signed(length, k, c)
    }

    /// Validates the segments and pre-integrates positions.
    pub fn build(self) -> Result<Track, WheelRailError> {
        if self.specs.is_empty() {
            return Err(WheelRailError::InvalidInput {
                field: "track".into(),
                message: "a track needs at least one segment".into(),
            });
        }
        if !(self.start[0].is_finite() && self.start[1].is_finite() && self.heading.is_finite()) {
            return Err(WheelRailError::InvalidInput {
                field: "track start".into(),
                message: "start position and heading must be finite".into(),
            });
        }
        let mut segments: Vec<Segment> = Vec::with_capacity(self.specs.len());
        let mut s = 0.0;
        let mut pos = self.start;
        let mut heading = self.heading;
        let mut kappa = 0.0;
        let mut cant = 0.0;
        for (i, &(kind, length, k_end, c_end)) in self.specs.iter().enumerate() {
            if !(length.is_finite() && length > 0.0) {
                return Err(WheelRailError::InvalidInput {
                    field: format!("track segment {i} length"),
                    message: format!("must be finite and > 0 m, got {length}"),
                });
            }
            if !(k_end.is_finite() && c_end.is_finite()) {
                return Err(WheelRailError::InvalidInput {
                    field: format!("track segment {i} curvature/cant"),
                    message: format!("must be finite, got curvature {k_end} 1/m, cant {c_end} rad"),
                });
            }
            if c_end.abs() >= std::f64::consts::FRAC_PI_2 {
                return Err(WheelRailError::InvalidInput {
                    field: format!("track segment {i} cant"),
                    message: format!("must be below 90 degrees, got {c_end} rad"),
                });
            }
            let (k0, c0) = match kind {
                SegmentKind::Transition => (kappa, cant),
                _ => (k_end, c_end),
            };
            let mut g = Segment {
                kind,
                s_start: s,
                length,
                heading_start: heading,
                curvature_start: k0,
                curvature_end: k_end,
                cant_start: c0,
                cant_end: c_end,
                position_start: pos,
                heading_start_sin_cos: heading.sin_cos(),
                node_spacing: 0.0,
                nodes: Vec::new(),
            };
            if kind == SegmentKind::Transition {
                // Keep |k| h <= 0.025 so that the phase series converges in a few terms.
                let kmax = k0.abs().max(k_end.abs());
                let h = if kmax > 0.0 {
                    TRANSITION_NODE_SPACING.min(0.025 / kmax)
                } else {
                    TRANSITION_NODE_SPACING
                };
                g.node_spacing = h;
                let n = (length / h).floor() as usize + 1;
                let mut p = pos;
                let (s0, c0) = g.heading(0.0).sin_cos();
                g.nodes.push([p[0], p[1], c0, s0]);
                for k in 1..n {
                    let a = (k - 1) as f64 * h;
                    let b = k as f64 * h;
                    let [dx, dy] = gauss_heading_integral(|v| g.heading(v), a, b);
                    p = [p[0] + dx, p[1] + dy];
                    let (sk, ck) = g.heading(b).sin_cos();
                    g.nodes.push([p[0], p[1], ck, sk]);
                }
            }
            pos = g.position(length);
            heading = g.heading(length);
            kappa = k_end;
            cant = c_end;
            s += length;
            segments.push(g);
        }
        Ok(Track {
            segments,
            irregularities: RailIrregularities::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Fresnel integrals by their power series (independent of the quadrature):
    /// C(x) = sum (-1)^n (pi/2)^(2n) x^(4n+1) / ((2n)! (4n+1)),
    /// S(x) = sum (-1)^n (pi/2)^(2n+1) x^(4n+3) / ((2n+1)! (4n+3)).
    fn fresnel(x: f64) -> (f64, f64) {
        let mut c = 0.0;
        let mut s = 0.0;
        let a = std::f64::consts::FRAC_PI_2 * x * x;
        // term_k = a^k / k!
        let mut term = 1.0;
        for k in 0..60 {
            if k > 0 {
                term *= a / k as f64;
            }
            let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
            let val = sign * term * x / (2 * k + 1) as f64;
            if k % 2 == 0 {
                c += val;
            } else {
                s += val;
            }
        }
        (c, s)
    }

    #[test]
    fn clothoid_matches_fresnel_series() {
        // Transition from tangent to R = 150 m over 120 m: strong clothoid.
        let r = 150.0;
        let l = 120.0;
        let track = TrackBuilder::new()
            .transition(l, r, CurveDirection::Left, 0.0)
            .build()
            .unwrap();
        let a = 1.0 / (r * l); // curvature rate
        for &u in &[0.0, 0.7, 13.3, 59.9, 100.0, 120.0] {
            // heading = a u^2 / 2 ; x = sqrt(pi/a) C(u sqrt(a/pi))
            let scale = (std::f64::consts::PI / a).sqrt();
            let (c, s) = fresnel(u / scale);
            let p = track.point(u);
            assert!(
                (p.position.x - scale * c).abs() < 1e-9,
                "x at {u}: {} vs {}",
                p.position.x,
                scale * c
            );
            assert!(
                (p.position.y - scale * s).abs() < 1e-9,
                "y at {u}: {} vs {}",
                p.position.y,
                scale * s
            );
            assert_relative_eq!(p.heading, 0.5 * a * u * u, epsilon = 1e-15);
        }
    }

    #[test]
    fn curve_is_a_circle_and_tangent_a_line() {
        let r = 500.0;
        let track = TrackBuilder::new()
            .tangent(50.0)
            .curve(300.0, r, CurveDirection::Right, 0.1)
            .build()
            .unwrap();
        let p = track.point(30.0);
        assert_relative_eq!(p.position.x, 30.0, epsilon = 1e-14);
        assert_eq!(p.position.y, 0.0);
        // Right curve: centre at (50, -r).
        for &u in &[0.0, 1.0, 100.0, 299.0, 400.0] {
            let p = track.point(50.0 + u);
            let d = ((p.position.x - 50.0).powi(2) + (p.position.y + r).powi(2)).sqrt();
            assert!((d - r).abs() < 1e-9, "distance to centre {d}");
            assert_relative_eq!(p.heading, -u / r, epsilon = 1e-14);
            assert_relative_eq!(p.cant, 0.1, epsilon = 1e-15);
            assert_relative_eq!(p.curvature, -1.0 / r, epsilon = 1e-15);
        }
    }

    #[test]
    fn position_derivative_is_tangent_and_heading_derivative_is_curvature() {
        let track = TrackBuilder::new()
            .tangent(20.0)
            .transition(60.0, 300.0, CurveDirection::Left, 0.1)
            .curve(80.0, 300.0, CurveDirection::Left, 0.1)
            .transition(60.0, f64::INFINITY, CurveDirection::Left, 0.0)
            .tangent(10.0)
            .build()
            .unwrap();
        let h = 1e-4;
        for k in 0..230 {
            let s = 0.37 + k as f64;
            let (a, b, p) = (track.point(s - h), track.point(s + h), track.point(s));
            let dp = (b.position - a.position) / (2.0 * h);
            assert!(
                (dp - p.tangent()).norm() < 1e-8,
                "s={s}: dp {dp:?} t {:?}",
                p.tangent()
            );
            assert!(((b.heading - a.heading) / (2.0 * h) - p.curvature).abs() < 1e-9);
            assert!(((b.cant - a.cant) / (2.0 * h) - p.cant_rate).abs() < 1e-9);
            assert!(((b.curvature - a.curvature) / (2.0 * h) - p.curvature_rate).abs() < 1e-9);
        }
        // Continuity of position at segment joints.
        for g in track.segments().iter().skip(1) {
            let a = track.point(g.s_start - 1e-9);
            let b = track.point(g.s_start);
            assert!((a.position - b.position).norm() < 1e-8);
        }
        // Left curve with superelevation: negative roll, right rail up.
        assert!(track.point(120.0).cant < 0.0);
        // Total heading change: L1/(2R) + L2/R + L3/(2R).
        let exp = 60.0 / 600.0 + 80.0 / 300.0 + 60.0 / 600.0;
        assert_relative_eq!(track.point(300.0).heading, exp, epsilon = 1e-13);
    }

    #[test]
    fn frame_rate_matches_rotation_derivative() {
        let track = TrackBuilder::new()
            .transition(40.0, 200.0, CurveDirection::Right, 0.12)
            .build()
            .unwrap();
        let h = 1e-5;
        let s = 17.3;
        let a = track.point(s);
        let da = (track.point(s + h).rotation() - track.point(s - h).rotation()) / (2.0 * h);
        let w = a.rotation().transpose() * da;
        let f = a.frame_rate();
        assert!((w[(2, 1)] - f.x).abs() < 1e-9);
        assert!((w[(0, 2)] - f.y).abs() < 1e-9);
        assert!((w[(1, 0)] - f.z).abs() < 1e-9);
        // Rotation is orthonormal.
        let r = a.rotation();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-15);
    }

    #[test]
    fn transition_limit_of_equal_curvatures_is_a_circle() {
        // A "transition" between equal curvatures is a circle: compare with a curve.
        let t1 = TrackBuilder::new()
            .curve(1.0, 250.0, CurveDirection::Left, 0.0)
            .transition(90.0, 250.0, CurveDirection::Left, 0.0)
            .build()
            .unwrap();
        let t2 = TrackBuilder::new()
            .curve(91.0, 250.0, CurveDirection::Left, 0.0)
            .build()
            .unwrap();
        for &s in &[5.0, 50.0, 91.0] {
            assert!((t1.point(s).position - t2.point(s).position).norm() < 1e-11);
        }
    }

    #[test]
    fn left_limits_and_joints() {
        let track = TrackBuilder::new()
            .tangent(10.0)
            .transition(20.0, 100.0, CurveDirection::Left, 0.1)
            .curve(30.0, 100.0, CurveDirection::Left, 0.1)
            .build()
            .unwrap();
        assert_eq!(track.frame_rate_joints(), vec![10.0, 30.0]);
        let a = track.point_before(30.0);
        let b = track.point(30.0);
        assert_relative_eq!(a.cant_rate, -0.1 / 20.0, epsilon = 1e-15);
        assert_eq!(b.cant_rate, 0.0);
        assert!((a.position - b.position).norm() < 1e-12);
        assert_relative_eq!(a.heading, b.heading, epsilon = 1e-14);
        assert_eq!(track.point_before(15.0), track.point(15.0));
    }

    #[test]
    fn bad_segments_are_errors() {
        assert!(TrackBuilder::new().build().is_err());
        assert!(TrackBuilder::new().tangent(-1.0).build().is_err());
        assert!(
            TrackBuilder::new()
                .curve_signed(10.0, f64::NAN, 0.0)
                .build()
                .is_err()
        );
        assert!(
            TrackBuilder::new()
                .tangent_canted(10.0, 2.0)
                .build()
                .is_err()
        );
    }
}
