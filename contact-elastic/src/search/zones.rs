//! What a search finds: the geometry of one zone, and the zones of one
//! wheel and of a wheelset (module docs of [`crate::search`], "Problem").

use nalgebra::Vector3;
use wheel_rail::placement::Side;

use super::MAX_ZONES;
use super::persistence::{EffectiveDepth, Saddle};

/// Geometry of one contact zone at its point of maximum interpenetration
/// (or, for a separated zone, of closest approach). Track frame unless stated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Wheel lateral surface parameter: wheel profile coordinate, m.
    pub wheel_y: f64,
    /// Wheel angular surface parameter about the axle from the lowest point, rad
    /// (positive: ahead of the axle).
    pub theta: f64,
    /// Rail lateral surface parameter: rail profile coordinate, m.
    pub rail_y: f64,
    /// Interpenetration along the normal, m (positive: overlap; negative: gap).
    pub penetration: f64,
    /// Deepest wheel point, track frame, m.
    pub wheel_point: Vector3<f64>,
    /// Rail point on the normal through it, track frame, m.
    pub rail_point: Vector3<f64>,
    /// Contact point (midway between the two), track frame, m.
    pub point: Vector3<f64>,
    /// Unit normal out of the rail into the wheel, track frame.
    pub normal: Vector3<f64>,
    /// Contact angle from the track vertical, rad, positive when the normal
    /// leans toward the track centre (flange), on either side (as `railkec clt`).
    pub angle: f64,
    /// Wheel radius at the contact, r0 - z_w(wheel_y), m.
    pub rolling_radius: f64,
    /// Longitudinal offset of the contact from the wheel's axle plane,
    /// wheelset frame (`rolling_radius * sin(theta)`), m: the lead (> 0) or lag.
    pub longitudinal_offset: f64,
    /// Wheel principal curvature in the rolling direction, 1/m (convex positive).
    pub wheel_longitudinal_curvature: f64,
    /// Wheel profile curvature across the rolling direction, 1/m (convex positive).
    pub wheel_lateral_curvature: f64,
    /// Rail profile curvature, 1/m (convex positive).
    pub rail_lateral_curvature: f64,
    /// d(penetration)/dy at fixed surface parameters (envelope theorem), m/m.
    pub dpen_dy: f64,
    /// d(penetration)/dz, m/m.
    pub dpen_dz: f64,
    /// d(penetration)/d(roll), m/rad.
    pub dpen_droll: f64,
    /// d(penetration)/d(yaw), m/rad.
    pub dpen_dyaw: f64,
    /// Newton iterations spent on this zone in this search.
    pub newton_iterations: u32,
    /// Penetration that carries the normal force, m: the zone's persistence
    /// (module docs, "Persistence: zones minus saddles"). The deepest zone of
    /// a wheel, and any zone whose merge saddle is separated, keep
    /// `penetration`; every other zone has `penetration -
    /// saddle.penetration`. Equal to `penetration` when `saddle` is `None`.
    pub effective_penetration: f64,
    /// The deepest saddle with positive penetration next to this zone, when
    /// one is subtracted (module docs, "Persistence").
    pub saddle: Option<Saddle>,
    /// [`Self::effective_penetration`] linearised in the raw depths it is
    /// made of (the zone's, its neighbours' and the saddles'), for its pose
    /// derivatives and its rate.
    pub effective: EffectiveDepth,
}

impl Default for ContactGeometry {
    #[inline]
    fn default() -> Self {
        Self {
            wheel_y: 0.0,
            theta: 0.0,
            rail_y: 0.0,
            penetration: f64::NEG_INFINITY,
            wheel_point: Vector3::zeros(),
            rail_point: Vector3::zeros(),
            point: Vector3::zeros(),
            normal: Vector3::z(),
            angle: 0.0,
            rolling_radius: 0.0,
            longitudinal_offset: 0.0,
            wheel_longitudinal_curvature: 0.0,
            wheel_lateral_curvature: 0.0,
            rail_lateral_curvature: 0.0,
            dpen_dy: 0.0,
            dpen_dz: 0.0,
            dpen_droll: 0.0,
            dpen_dyaw: 0.0,
            newton_iterations: 0,
            effective_penetration: f64::NEG_INFINITY,
            saddle: None,
            effective: EffectiveDepth::default(),
        }
    }
}

impl ContactGeometry {
    /// Pose derivatives of [`Self::effective_penetration`]: `[d/dy, d/dz,
    /// d/droll, d/dyaw]` (m/m, m/rad), from its linearisation (the envelope
    /// theorem holds at every zone and saddle).
    pub fn effective_dpen(&self) -> [f64; 4] {
        self.effective.dpen()
    }
}

/// The zones of one wheel, ordered from the field side to the flange
/// (decreasing `wheel_y`: tread first).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideZones {
    zones: [ContactGeometry; MAX_ZONES],
    len: usize,
}

impl SideZones {
    /// All tracked zones, touching or not.
    #[inline]
    pub fn all(&self) -> &[ContactGeometry] {
        &self.zones[..self.len]
    }

    /// Zones in contact (penetration > 0).
    pub fn touching(&self) -> impl Iterator<Item = &ContactGeometry> {
        self.all().iter().filter(|z| z.penetration > 0.0)
    }

    /// Number of zones in contact.
    pub fn touching_count(&self) -> usize {
        self.touching().count()
    }

    /// Zones that carry force: effective penetration > 0 (module docs,
    /// "Persistence: zones minus saddles"). A touching zone whose overlap is
    /// connected to a deeper zone's through a saddle at least as deep as the
    /// zone itself carries none.
    pub fn carrying(&self) -> impl Iterator<Item = &ContactGeometry> {
        self.all().iter().filter(|z| z.effective_penetration > 0.0)
    }

    /// The zone of largest penetration, if any zone is tracked.
    pub fn deepest(&self) -> Option<&ContactGeometry> {
        self.all()
            .iter()
            .max_by(|a, b| a.penetration.total_cmp(&b.penetration))
    }

    /// The zones, mutable.
    #[inline]
    pub(super) fn all_mut(&mut self) -> &mut [ContactGeometry] {
        &mut self.zones[..self.len]
    }

    /// Sorts the zones into their documented order, from the field side to
    /// the flange (decreasing `wheel_y`).
    #[inline]
    pub(super) fn sort_field_to_flange(&mut self) {
        self.all_mut()
            .sort_by(|a, b| b.wheel_y.total_cmp(&a.wheel_y));
    }

    #[inline]
    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    #[inline]
    pub(super) fn push(&mut self, z: ContactGeometry) -> bool {
        if self.len == MAX_ZONES {
            return false;
        }
        self.zones[self.len] = z;
        self.len += 1;
        true
    }
}

/// The zones of both wheels of a wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetZones {
    /// Left wheel.
    pub left: SideZones,
    /// Right wheel.
    pub right: SideZones,
}

impl WheelsetZones {
    /// Zones of one wheel.
    #[inline]
    pub fn side(&self, side: Side) -> &SideZones {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    #[inline]
    pub(super) fn side_mut(&mut self, side: Side) -> &mut SideZones {
        match side {
            Side::Left => &mut self.left,
            Side::Right => &mut self.right,
        }
    }
}

/// Whether `zones` already has a zone at the surface parameters of `z`.
#[inline]
pub(super) fn is_duplicate(zones: &SideZones, z: &ContactGeometry) -> bool {
    zones
        .all()
        .iter()
        .any(|o| (o.wheel_y - z.wheel_y).abs() < 1e-6 && (o.rail_y - z.rail_y).abs() < 1e-6)
}
