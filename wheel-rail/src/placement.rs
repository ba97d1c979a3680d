//! Where the wheel and rail profiles sit in the track cross-section.
//!
//! Frames (all SI):
//!
//! * **track frame**: Y lateral to the left, Z up, origin on the track centre
//!   line, Z = 0 on the plane through the two (canted) rail tops;
//! * **wheelset frame**: origin at the wheelset centre (axle axis), Y along the
//!   axle to the left, Z up; at the nominal pose (y = z = roll = 0) it sits at
//!   track (0, r0);
//! * **profile frames**: each profile's own (y, z) with y toward the field side
//!   and z up (see [`crate::profile`]). The left wheel and left rail map their
//!   y to +Y, the right ones are mirrored (y to -Y).
//!
//! Wheel: the tape circle (wheel y = 0) of the left wheel is at wheelset
//! Y = `b0` = back_to_back / 2 - flange_back_y, radius r0; a wheel point
//! (y_w, z_w) is at wheelset (sigma (b0 + y_w), -r0 + z_w) with sigma = +1 left,
//! -1 right.
//!
//! Rail: the left rail is rotated by the cant angle theta about X (its top
//! inclined toward the track centre) and translated so that its highest point
//! is at Z = 0 and its gauge point (on the gauge side, `gauge_depth` below the
//! top) is at Y = gauge / 2: a rail point (y_r, z_r) is at track
//! (sigma (Yc + cos(theta) y_r - sin(theta) z_r), Zc + sin(theta) y_r + cos(theta) z_r).

use crate::WheelRailError;
use crate::profile::Profile;

/// A wheelset side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// Left (+Y).
    Left,
    /// Right (-Y).
    Right,
}

impl Side {
    /// +1 for left, -1 for right: the sign mapping profile y to track Y.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Side::Left => "left",
            Side::Right => "right",
        })
    }
}

/// Placement parameters of a wheelset on a track (SI). Defaults are the
/// Manchester contact benchmark's (S1002 on UIC60 1:40).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacementParams {
    /// Nominal rolling radius at the tape circle, m.
    pub r0: f64,
    /// Wheel back-to-back distance (inner faces of the two flange backs), m.
    pub back_to_back: f64,
    /// Lateral position of the flange back in the wheel profile's own
    /// coordinate, m (negative: toward the flange). S1002: -0.070.
    pub flange_back_y: f64,
    /// Track gauge, m.
    pub gauge: f64,
    /// Depth below the top of the canted rail at which the gauge is measured, m.
    pub gauge_depth: f64,
    /// Rail cant (inclination of the rail toward the track centre), rad.
    pub cant: f64,
}

impl Default for PlacementParams {
    fn default() -> Self {
        Self {
            r0: 0.460,
            back_to_back: 1.360,
            flange_back_y: -0.070,
            gauge: 1.435,
            gauge_depth: 0.014,
            cant: (1.0_f64 / 40.0).atan(),
        }
    }
}

/// A rigid planar pose of the wheelset relative to the track frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelsetPose {
    /// Lateral displacement of the wheelset centre, track frame, m (positive left).
    pub y: f64,
    /// Rise of the wheelset centre above its nominal height r0, track frame, m.
    pub z: f64,
    /// Roll angle about X, rad (positive: left side up).
    pub roll: f64,
}

/// Resolved placement: the transforms from profile coordinates to the
/// wheelset and track frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    params: PlacementParams,
    b0: f64,
    rail_y: f64,
    rail_z: f64,
    cos_cant: f64,
    sin_cant: f64,
    rail_top_y: f64,
    gauge_point_y: f64,
}

impl Placement {
    /// Places the rail so that its top is at Z = 0 and its gauge point is at
    /// Y = gauge / 2 (left; mirrored right).
    ///
    /// Errors: non-physical parameters, or a rail profile that does not reach
    /// `gauge_depth` below its top on the gauge side.
    pub fn new(params: PlacementParams, rail: &Profile) -> Result<Self, WheelRailError> {
        let bad = |field: &str, message: String| WheelRailError::InvalidInput {
            field: field.to_string(),
            message,
        };
        let p = params;
        for (name, v) in [
            ("r0", p.r0),
            ("back_to_back", p.back_to_back),
            ("gauge", p.gauge),
            ("gauge_depth", p.gauge_depth),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, format!("must be positive and finite, got {v}")));
            }
        }
        if !p.flange_back_y.is_finite() {
            return Err(bad("flange_back_y", "must be finite".into()));
        }
        if !(p.cant.is_finite() && p.cant.abs() < 0.2) {
            return Err(bad(
                "cant",
                format!("must be a small angle in rad, got {}", p.cant),
            ));
        }
        let b0 = p.back_to_back / 2.0 - p.flange_back_y;
        if b0 <= 0.0 {
            return Err(bad(
                "back_to_back",
                format!("tape circles at {b0} m from the centre"),
            ));
        }
        let (sc, cc) = p.cant.sin_cos();
        // Highest point of the canted rail: maximise sin*y + cos*z(y).
        let height = |y: f64| sc * y + cc * rail.height(y);
        let (ya, yb) = rail.y_range();
        let n = ((yb - ya) / 1e-4).ceil() as usize;
        let mut best = (ya, f64::NEG_INFINITY);
        for i in 0..=n {
            let y = ya + (yb - ya) * i as f64 / n as f64;
            let h = height(y);
            if h > best.1 {
                best = (y, h);
            }
        }
        // Refine the stationary point d/dy = sin + cos z' = 0 by Newton.
        let mut yt = best.0;
        for _ in 0..50 {
            let e = rail.eval(yt);
            let f = sc + cc * e.dz;
            let df = cc * e.d2z;
            if df >= 0.0 || !df.is_finite() {
                break;
            }
            let step = f / df;
            let yn = (yt - step).clamp(ya, yb);
            if (yn - yt).abs() < 1e-15 {
                yt = yn;
                break;
            }
            yt = yn;
        }
        let top = height(yt).max(best.1);
        let rail_z = -top;
        // Gauge point: on the gauge side (y < yt) where the canted rail is gauge_depth below the top.
        let target = top - p.gauge_depth;
        let mut prev = yt;
        let mut found = None;
        let step = 1e-4;
        let mut y = yt;
        while y > ya {
            y = (y - step).max(ya);
            if height(y) <= target {
                found = Some((y, prev));
                break;
            }
            prev = y;
        }
        let Some((mut lo, mut hi)) = found else {
            return Err(WheelRailError::InvalidInput {
                field: format!("rail profile {}", rail.name()),
                message: format!(
                    "does not reach {:.3} mm below its top on the gauge side, so the gauge cannot be measured",
                    p.gauge_depth * 1e3
                ),
            });
        };
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if height(m) <= target {
                lo = m;
            } else {
                hi = m;
            }
        }
        let yg = 0.5 * (lo + hi);
        let zg = rail.height(yg);
        let rail_y = p.gauge / 2.0 - (cc * yg - sc * zg);
        Ok(Self {
            params: p,
            b0,
            rail_y,
            rail_z,
            cos_cant: cc,
            sin_cant: sc,
            rail_top_y: yt,
            gauge_point_y: yg,
        })
    }

    /// The parameters this placement was built from.
    pub fn params(&self) -> &PlacementParams {
        &self.params
    }

    /// Nominal rolling radius r0, m.
    pub fn r0(&self) -> f64 {
        self.params.r0
    }

    /// Lateral position of the tape circle (wheel y = 0) in the wheelset
    /// frame, left side, m (b0 = back_to_back / 2 - flange_back_y).
    pub fn tape_circle_y(&self) -> f64 {
        self.b0
    }

    /// Track-frame lateral position of the left rail profile's origin (rail
    /// y = 0 on the head centre line, before cant about it), m.
    pub fn rail_origin_y(&self) -> f64 {
        self.rail_y
    }

    /// Track-frame height of the rail profile's origin (top of the untilted
    /// head, after cant), m.
    pub fn rail_origin_z(&self) -> f64 {
        self.rail_z
    }

    /// Rail profile coordinate (m) of the highest point of the canted rail.
    pub fn rail_top_profile_y(&self) -> f64 {
        self.rail_top_y
    }

    /// Rail profile coordinate (m) of the gauge measuring point.
    pub fn gauge_point_profile_y(&self) -> f64 {
        self.gauge_point_y
    }

    /// `(cos, sin)` of the cant angle.
    pub fn cant_cos_sin(&self) -> (f64, f64) {
        (self.cos_cant, self.sin_cant)
    }

    /// Wheel profile point (y_w, z_w) (m, wheel profile frame) to the
    /// wheelset frame (Y, Z), m.
    #[inline]
    pub fn wheel_to_wheelset(&self, side: Side, y_w: f64, z_w: f64) -> [f64; 2] {
        [side.sign() * (self.b0 + y_w), -self.params.r0 + z_w]
    }

    /// Wheel profile direction (dy, dz) to the wheelset frame.
    #[inline]
    pub fn wheel_dir_to_wheelset(&self, side: Side, dy: f64, dz: f64) -> [f64; 2] {
        [side.sign() * dy, dz]
    }

    /// Wheelset-frame point (Y, Z) to the track frame for a pose, m.
    #[inline]
    pub fn wheelset_to_track(&self, pose: &WheelsetPose, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = pose.roll.sin_cos();
        [
            pose.y + c * p[0] - s * p[1],
            self.params.r0 + pose.z + s * p[0] + c * p[1],
        ]
    }

    /// Wheelset-frame direction to the track frame for a pose.
    #[inline]
    pub fn wheelset_dir_to_track(&self, pose: &WheelsetPose, d: [f64; 2]) -> [f64; 2] {
        let (s, c) = pose.roll.sin_cos();
        [c * d[0] - s * d[1], s * d[0] + c * d[1]]
    }

    /// Wheel profile point to the track frame for a pose, m.
    #[inline]
    pub fn wheel_to_track(&self, side: Side, pose: &WheelsetPose, y_w: f64, z_w: f64) -> [f64; 2] {
        self.wheelset_to_track(pose, self.wheel_to_wheelset(side, y_w, z_w))
    }

    /// Rail profile point (y_r, z_r) (m, rail profile frame, untilted) to the
    /// track cross-section (Y, Z), m: cant applied, right rail mirrored.
    #[inline]
    pub fn rail_to_track(&self, side: Side, y_r: f64, z_r: f64) -> [f64; 2] {
        [
            side.sign() * (self.rail_y + self.cos_cant * y_r - self.sin_cant * z_r),
            self.rail_z + self.sin_cant * y_r + self.cos_cant * z_r,
        ]
    }

    /// Rail profile direction (dy, dz) to the track frame.
    #[inline]
    pub fn rail_dir_to_track(&self, side: Side, dy: f64, dz: f64) -> [f64; 2] {
        [
            side.sign() * (self.cos_cant * dy - self.sin_cant * dz),
            self.sin_cant * dy + self.cos_cant * dz,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;

    #[test]
    fn default_placement_of_uic60_matches_the_documented_numbers() {
        let rail = builtin::uic60();
        let pl = Placement::new(PlacementParams::default(), &rail).unwrap();
        // README section 4: rail centre lines at +-753.03 mm, top at local y = +7.49.
        assert!(
            (pl.rail_origin_y() * 1e3 - 753.03).abs() < 0.01,
            "{}",
            pl.rail_origin_y()
        );
        assert!(
            (pl.rail_top_profile_y() * 1e3 - 7.49).abs() < 0.02,
            "{}",
            pl.rail_top_profile_y()
        );
        assert!((pl.tape_circle_y() - 0.75).abs() < 1e-15);
        // Top at Z = 0, gauge point at Y = 0.7175, Z = -0.014 on both rails.
        for side in Side::BOTH {
            let t = pl.rail_to_track(
                side,
                pl.rail_top_profile_y(),
                rail.height(pl.rail_top_profile_y()),
            );
            assert!(t[1].abs() < 1e-15);
            let yg = pl.gauge_point_profile_y();
            let g = pl.rail_to_track(side, yg, rail.height(yg));
            assert!(
                (g[0].abs() - 0.7175).abs() < 1e-12 && (g[1] + 0.014).abs() < 1e-12,
                "{g:?}"
            );
        }
        // Rotation keeps lengths.
        let d = pl.rail_dir_to_track(Side::Right, 0.3, 0.4);
        assert!((d[0].hypot(d[1]) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let rail = builtin::uic60();
        let p = PlacementParams {
            gauge: -1.0,
            ..Default::default()
        };
        assert!(Placement::new(p, &rail).is_err());
        let p = PlacementParams {
            gauge_depth: 0.05,
            ..Default::default()
        };
        assert!(Placement::new(p, &rail).is_err());
    }
}
