//! Wheel and rail surfaces in the local track frame.
//!
//! # Frames
//!
//! Everything is expressed in the **local track frame** at the wheelset's arc
//! length `s` (X forward, Y left, Z up, the engine's track frame: track cant
//! included, origin on the centre line). The wheelset centre is at
//! `c = (0, y, z)` (`z` is the engine's vertical coordinate: the axle height
//! above the track plane, nominally r0).
//!
//! * **Wheel**: the surface of revolution of the wheel profile about the
//!   axle. A point has the surface parameters `(y_w, theta)`: `y_w` the wheel
//!   profile coordinate (m, toward the field side), `theta` the angle about
//!   the axle from the lowest point (rad, positive forward). In the wheelset
//!   frame (axle along Y) the point is
//!   `p = (rho sin(theta), sigma (b0 + y_w), -rho cos(theta))` with
//!   `rho = r0 - z_w(y_w)` and `sigma = +1` left, `-1` right
//!   ([`wheel_rail::placement`]). The wheelset frame is `R = Rz(yaw) Rx(roll)`
//!   from the track frame; pitch turns the wheel about its own axis of
//!   symmetry and leaves the surface unchanged, so it does not enter the
//!   geometry (it enters the material velocity through the angular velocity).
//! * **Rail**: the rail profile extruded along the local X axis, placed by
//!   [`Placement`] (rail inclination, gauge, mirroring) and offset by the rail
//!   irregularities at `s` (lateral and vertical, per rail). The rail
//!   parameter is the rail profile coordinate `y_r`; the longitudinal
//!   parameter drops out because the surface is a cylinder along X.
//!
//! **Straight local rail.** The rail is curved with the track, but contact
//! points lie within a few centimetres of the wheelset's `s` (the flange lead
//! of the yawed wheelset is ~ r tan(gamma) tan(psi) <= 15 mm at 10 mrad). Over
//! such an offset `x` a rail of radius R departs from its tangent by
//! `x^2 / (2R)`: 1.1 um at x = 15 mm, R = 100 m, against penetrations of
//! 14 um (elastic-2) to 0.3 mm (elastic-1) at 50 kN, and its direction turns
//! by `x/R` = 0.15 mrad. Irregularities are taken constant over the same
//! offset (their slope is typically below 1e-3, i.e. < 15 um lateral at 15
//! mm). docs/assumptions.md ("Elastic contact") lists these errors.

use nalgebra::{Matrix3, Vector3};
use wheel_rail::canted::{CantedRail, InversionOptions};
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::{Placement, PlacementParams, Side};
use wheel_rail::profile::Profile;

use crate::ElasticError;

/// A wheelset pose relative to the local track frame at its arc length.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetPose3d {
    /// Lateral offset of the wheelset centre, track frame, m (positive left).
    pub y: f64,
    /// Height of the wheelset centre (axle) above the track plane, track frame, m
    /// (nominally r0).
    pub z: f64,
    /// Roll angle about the yawed X axis, rad (positive: left wheel up).
    pub roll: f64,
    /// Yaw angle about the track Z axis, rad (positive: nose to the left).
    pub yaw: f64,
}

impl WheelsetPose3d {
    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        self.y.is_finite() && self.z.is_finite() && self.roll.is_finite() && self.yaw.is_finite()
    }
}

/// The transform of one wheelset pose, precomputed once per evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseFrame {
    /// Wheelset centre, track frame, m.
    pub c: Vector3<f64>,
    /// Wheelset -> track rotation `Rz(yaw) Rx(roll)`.
    pub r: Matrix3<f64>,
    /// Yawed X axis (roll axis), track frame.
    pub roll_axis: Vector3<f64>,
}

impl PoseFrame {
    pub fn new(pose: &WheelsetPose3d) -> Self {
        let (sr, cr) = pose.roll.sin_cos();
        let (sy, cy) = pose.yaw.sin_cos();
        // Rz(yaw) * Rx(roll)
        let r = Matrix3::new(cy, -sy * cr, sy * sr, sy, cy * cr, -cy * sr, 0.0, sr, cr);
        Self {
            c: Vector3::new(0.0, pose.y, pose.z),
            r,
            roll_axis: Vector3::new(cy, sy, 0.0),
        }
    }
}

/// A wheel surface point with its first and second derivatives with respect
/// to the surface parameters `(y_w, theta)`, track frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WheelPoint {
    pub p: Vector3<f64>,
    pub p_y: Vector3<f64>,
    pub p_t: Vector3<f64>,
    pub p_yy: Vector3<f64>,
    pub p_yt: Vector3<f64>,
    pub p_tt: Vector3<f64>,
    /// Radius r0 - z_w, m.
    pub rho: f64,
    /// Wheel profile curvature (convex toward the rail positive), 1/m.
    pub curvature: f64,
}

/// A rail cross-section point with its derivatives with respect to `y_r`
/// (track frame, X component zero).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RailPoint {
    /// (Y, Z), m.
    pub q: [f64; 2],
    /// d(Y, Z)/dy_r.
    pub t: [f64; 2],
    /// d2(Y, Z)/dy_r2, 1/m.
    pub tt: [f64; 2],
    /// Rail profile curvature (convex toward the wheel positive), 1/m.
    pub curvature: f64,
}

/// Wheel and rail profiles placed in the track: the geometry of the 3D
/// elastic contact (module docs).
#[derive(Debug, Clone)]
pub struct ElasticGeometry {
    wheel: Profile,
    /// The rail with its cant over the whole profile (the inversion shared
    /// with the planar geometry, [`wheel_rail::canted`]).
    canted: CantedRail,
    placement: Placement,
    wheel_range: (f64, f64),
}

impl ElasticGeometry {
    /// Places `wheel` and `rail` with `params` (see [`Placement::new`]).
    /// Errors: invalid placement, or a rail too steep for its inclination to
    /// stay a function of the track Y.
    pub fn new(
        wheel: Profile,
        rail: Profile,
        params: PlacementParams,
    ) -> Result<Self, ElasticError> {
        let placement = Placement::new(params, &rail)?;
        let (c, s) = placement.cant_cos_sin();
        let (a, b) = rail.y_range();
        for k in 0..=2000 {
            let y = a + (b - a) * k as f64 / 2000.0;
            if c - s * rail.slope(y) <= 0.0 {
                return Err(ElasticError::InvalidInput {
                    field: format!("rail profile {}", rail.name()),
                    message: format!(
                        "slope {:.3} at y = {:.3} mm is too steep for the rail inclination",
                        rail.slope(y),
                        y * 1e3
                    ),
                });
            }
        }
        let canted = CantedRail::new(rail, &placement, (a, b))?;
        Ok(Self {
            wheel_range: wheel.y_range(),
            wheel,
            canted,
            placement,
        })
    }

    /// The wheel profile (wheel profile frame).
    pub fn wheel(&self) -> &Profile {
        &self.wheel
    }

    /// The rail profile (rail profile frame, untilted).
    pub fn rail(&self) -> &Profile {
        self.canted.profile()
    }

    /// The placement.
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// Lateral extent of the wheel profile, wheel profile coordinate, m.
    pub fn wheel_range(&self) -> (f64, f64) {
        self.wheel_range
    }

    /// Lateral extent of the rail profile, rail profile coordinate, m.
    pub fn rail_range(&self) -> (f64, f64) {
        self.canted.range()
    }

    /// Wheel surface point at `(y_w, theta)` for a pose, track frame, m
    /// (allocating-free convenience for tests and reports).
    pub fn wheel_point(
        &self,
        side: Side,
        pose: &WheelsetPose3d,
        y_w: f64,
        theta: f64,
    ) -> Vector3<f64> {
        let mut hint = self.wheel.locate(y_w);
        self.wheel_eval(side, &PoseFrame::new(pose), y_w, theta, &mut hint)
            .p
    }

    /// Rail cross-section point `(Y, Z)` (track frame, m) at rail profile
    /// coordinate `y_r`, with the irregularity offsets `rails`.
    pub fn rail_point(&self, side: Side, rails: &RailIrregularitySample, y_r: f64) -> [f64; 2] {
        let mut hint = self.rail().locate(y_r);
        self.rail_eval(side, rails, y_r, &mut hint).q
    }

    #[inline]
    pub(crate) fn wheel_eval(
        &self,
        side: Side,
        f: &PoseFrame,
        y_w: f64,
        theta: f64,
        hint: &mut usize,
    ) -> WheelPoint {
        let w = self.wheel.eval_with_hint(y_w, hint);
        let sg = side.sign();
        let rho = self.placement.r0() - w.z;
        let (st, ct) = theta.sin_cos();
        let b0 = self.placement.tape_circle_y();
        let r = &f.r;
        let pb = Vector3::new(rho * st, sg * (b0 + y_w), -rho * ct);
        WheelPoint {
            p: f.c + r * pb,
            p_y: r * Vector3::new(-w.dz * st, sg, w.dz * ct),
            p_t: r * Vector3::new(rho * ct, 0.0, rho * st),
            p_yy: r * Vector3::new(-w.d2z * st, 0.0, w.d2z * ct),
            p_yt: r * Vector3::new(-w.dz * ct, 0.0, -w.dz * st),
            p_tt: r * Vector3::new(-rho * st, 0.0, rho * ct),
            rho,
            curvature: w.curvature(),
        }
    }

    #[inline]
    pub(crate) fn rail_offsets(side: Side, rails: &RailIrregularitySample) -> (f64, f64) {
        match side {
            Side::Left => (rails.left_lateral, rails.left_vertical),
            Side::Right => (rails.right_lateral, rails.right_vertical),
        }
    }

    #[inline]
    pub(crate) fn rail_eval(
        &self,
        side: Side,
        rails: &RailIrregularitySample,
        y_r: f64,
        hint: &mut usize,
    ) -> RailPoint {
        let r = self.rail().eval_with_hint(y_r, hint);
        let pl = &self.placement;
        let q = pl.rail_to_track(side, y_r, r.z);
        let (lat, vert) = Self::rail_offsets(side, rails);
        RailPoint {
            q: [q[0] + lat, q[1] + vert],
            t: pl.rail_dir_to_track(side, 1.0, r.dz),
            tt: pl.rail_dir_to_track(side, 0.0, r.d2z),
            curvature: -r.curvature(),
        }
    }

    /// Rail profile coordinate of the rail point at track lateral position
    /// `y_track` (m), or `None` where the rail has no surface there. Newton
    /// from `guess`, safeguarded by bisection ([`CantedRail::invert`] with
    /// the [`InversionOptions::ELASTIC`] tolerances), after removing the
    /// rail's lateral irregularity.
    #[inline]
    pub(crate) fn rail_below(
        &self,
        side: Side,
        rails: &RailIrregularitySample,
        y_track: f64,
        guess: f64,
        hint: &mut usize,
        evals: &mut u64,
    ) -> Option<(f64, wheel_rail::profile::ProfilePoint)> {
        let (lat, _) = Self::rail_offsets(side, rails);
        let u = self.canted.u_at(side, y_track - lat);
        self.canted
            .invert(u, guess, hint, &InversionOptions::ELASTIC, evals)
    }
}
