//! Online contact detection: every separate contact zone of each wheel and
//! its point of maximum interpenetration (paper Sect. 7.3's "fully 3D elastic
//! contact", after Pombo et al., paper ref. \[5\]).
//!
//! # Problem
//!
//! For one wheel, the point of maximum interpenetration is where the two
//! surfaces' normals are parallel and the wheel point lies on the rail normal
//! through the rail point. With the wheel parameters `(y_w, theta)` and the
//! rail parameter `y_r` ([`crate::geometry`]; the rail's longitudinal
//! parameter drops out because the rail is locally a cylinder along X), the
//! three conditions are
//!
//! ```text
//! F1 = (P - Q) . t_r    = 0   (P on the rail normal through Q)
//! F2 = dP/dy_w . n_r    = 0   (wheel tangent plane parallel to the rail's)
//! F3 = dP/dtheta . n_r  = 0
//! ```
//!
//! with `t_r = dQ/dy_r` and `n_r` the rail normal (out of the rail). They are
//! solved by Newton's method with the exact 3x3 Jacobian (second derivatives
//! of both profiles); the penetration is `delta = -(P - Q) . n_r / |n_r|`
//! (positive when the surfaces overlap, negative: the gap of a separated
//! zone). The same conditions hold for a separated zone, so approaching zones
//! (e.g. a flange a few millimetres from the gauge face) are tracked with a
//! negative delta before they touch.
//!
//! # Zones: coarse scan
//!
//! A coarse scan over the wheel's lateral parameter `y_w` (step
//! [`SearchSettings::scan_step`]) evaluates, for each wheel circle, its point
//! closest to the rail in the vertical direction (closed form for the circle
//! against the local rail tangent, refined once with the rail slope below the
//! point). Every interior local minimum of this vertical gap below
//! [`SearchSettings::candidate_gap`] starts a zone, refined by Newton; zones
//! that converge to the same point are merged. Tread and flange are separate
//! minima, so each gets its own zone.
//!
//! Steep stretches: where the local rail slope exceeds 45 deg at either end
//! of a scan interval and either end's vertical gap is below 3 mm, the
//! interval is resampled at [`SearchSettings::steep_scan_step`] (0.1 mm).
//! The S1002 70 deg flank against the UIC60 gauge corner has a vertical-gap
//! valley a few tenths of a millimetre wide next to the gauge face, and on
//! the 1 mm grid the sampled gap fell monotonically from the gauge face into
//! the root zone: the flank zone was found only when 16-124 um deep, its
//! force appearing as a step of up to several kN (the R = 100 m wheelset,
//! issue 6). Minima of the gap scaled by the cosine of the rail inclination
//! (the normal gap of a locally flat rail) are seeded as well, so a root
//! zone next to a deeper, steeper flank overlap is not hidden by it either
//! (only on a wheel with such a steep interval; a failed Newton iteration
//! from such an extra seed is not an error).
//!
//! # Warm start and rescan policy
//!
//! By default ([`SearchSettings::rescan_interval`] = 0) every search is a
//! coarse scan, so the zones are a function of the pose alone. With a
//! positive interval, between scans each wheel's zones are re-solved by
//! Newton from their last solution (2-3 iterations for integrator-sized
//! changes of the pose); warm and cold results can then differ on conformal
//! stretches. [`ContactSearch::search_in_place`] stores its result as the
//! next search's start; [`ContactSearch::search_from_stored_in_place`] runs
//! the same search on a copy of the stored state and keeps nothing. The
//! engine force element stores at accepted steps only and searches
//! read-only at every other evaluation, so its forces depend on the pose and
//! the last accepted step, not on the evaluation history (before, the
//! R = 100 m wheelset run changed with the output interval;
//! docs/assumptions.md, "Elastic contact: warm start from the accepted
//! step"). A coarse scan of both wheels is made when
//!
//! * there is no previous solution, or a tracked zone fails to converge, or
//!   leaves the profiles, or two zones merge;
//! * the pose has moved since the last scan by more than
//!   [`SearchSettings::rescan_distance`] (y or z) or
//!   [`SearchSettings::rescan_angle`] (roll or yaw);
//! * [`SearchSettings::rescan_interval`] searches have passed;
//!
//! Conformal stretches get a local scan at every search: where the
//! profiles are within 1 mm of each other with a relative curvature (wheel +
//! rail) below [`SearchSettings::conformal_curvature`] the gap is flat, and a
//! new minimum can split off an existing zone under an arbitrarily small
//! pose change (S1002's flange root and UIC60's gauge corner are both 13 mm
//! arcs). The last full scan records that stretch of the wheel profile, and
//! every warm search rescans it (plus two grid points each side) for new
//! touching minima. [`SearchSettings::conformal_min_rail_curvature`]
//! restricts the stretches to a curved part of the rail (the gauge corner),
//! where the flange root's zones are born and fold.
//!
//! A new zone cannot be missed (given a scan that resolves its gap
//! valley, see steep stretches above): away from conformal stretches a zone only
//! enters contact by its gap falling from `candidate_gap` (5 mm; then it is
//! tracked) to zero, since a new gap minimum can only appear through an
//! inflection of the gap, i.e. where the relative curvature vanishes. The gap of
//! a wheel-rail zone changes with the pose at a rate below
//! `tan(gamma_max) + r0 |yaw|`-ish per metre of lateral motion (about 4.3 for
//! the 77 deg S1002 flange), so closing 5 mm takes more than 1 mm of lateral
//! motion, during which the pose-change rule has rescanned at least twice.
//! A test marches the wheelset across the flange jump and compares every
//! warm-started result with a cold search.
//!
//! # Persistence: zones minus saddles
//!
//! Each zone is a local maximum of the wheel's penetration `D(u)` along its
//! lateral parameter `u` (theta and the rail point eliminated, [`ContactSearch`]'s
//! `at_u`; `phi = -dD/du`). On S1002/UIC60 two neighbouring maxima
//! (two tread zones, tread and flange root) are separated by a minimum of
//! `D`, the saddle, that is often itself inside the overlap (0.29 mm deep
//! between 0.33 mm deep tread and root zones under a coach). When a zone and
//! its saddle merge (a fold) the zone disappears at a finite penetration;
//! with one Hertz force `k_h D^1.5` per zone its force (28 kN under a coach,
//! issue 16) dropped out in one step. So the force does not use the zone's
//! raw depth but an effective depth ([`ContactGeometry::effective_penetration`]):
//!
//! * between every two neighbouring touching zones `L`, `R` the saddle is
//!   refined: the minimum of `D` on `(u_R, u_L)`, by a safeguarded Newton
//!   iteration on `phi = 0` with the bracket `phi(lo) > 0 > phi(hi)`
//!   (bisection when the step leaves it; the same inner solve as a zone);
//! * a saddle with penetration `s > 0` (the two overlaps connected) is
//!   subtracted from both zones, shared by their heights above it
//!   `p_L = D_L - s`, `p_R = D_R - s`: `e_L = D_L - s p_R / (p_L + p_R)`,
//!   `e_R = D_R - s p_L / (p_L + p_R)`; a saddle with `s <= 0` leaves the
//!   zones independent (`e = D`).
//!
//! A zone that folds into its saddle (`p -> 0`) takes the whole saddle and
//! its effective depth goes to zero, as it does when a zone is born by a fold
//! or by first touch; the other zone gets back its full depth. `e_L + e_R =
//! D_L + D_R - s` at any split. The sum over a connected pair, as in
//! 0-dimensional persistence (the deeper zone keeps `D`, the other gets
//! `D - s`), is continuous, but the persistence pairing is not smooth where
//! the two depths cross: each zone's force then jumps between `F(D)` and
//! `F(D - s)`, and with the tread and root normals 10 deg apart that was a
//! 9.8 kN step of the lateral force, on which the coach's elastic-1 run
//! locked (steps of 1e-8 s at t = 1.78 s). The shared split has no such
//! switch: the per-zone depths are smooth wherever `p_L + p_R > 0`. The
//! share becomes ill-conditioned only where both zones and the saddle meet
//! at once (a flat-topped overlap, where the two zones also coincide in
//! place); a zone between two connected saddles that folds takes its whole
//! folding saddle but keeps its share of the other (then `e` is clipped at
//! zero: a residual step, not seen on the test sweeps).
//!
//! Value and derivatives are consistent: the effective depth is linearised
//! in the raw depths it is made of ([`EffectiveDepth`]: the zone, its
//! neighbour, the saddle, weights from the split), each of which is a
//! stationary point of the penetration (zone: maximum, saddle: minimum in
//! `u`, both stationary in theta and on the rail normal), so by the envelope
//! theorem its pose derivatives are `-n . dP/dpose` and its rate the
//! approach `-n . v(P)` of the wheel's material point. This is a
//! regularisation of the multi-zone Hertz model (docs/assumptions.md).
//! Tests: contact-elastic/tests/continuity.rs.
//!
//! # Counters
//!
//! [`SearchCounters`]: searches (one per wheelset evaluation), coarse scans,
//! surface evaluations (one wheel or rail profile evaluation each),
//! Newton iterations (zones and saddles) and saddle refinements. One Newton iteration evaluates the three contact
//! conditions of one zone and their Jacobian; this is what the paper's Table
//! 5 counts as "contact constraints evaluations" for its elastic model.

use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use crate::ElasticError;
use crate::geometry::{ElasticGeometry, PoseFrame, RailPoint, WheelPoint, WheelsetPose3d};

/// Most zones tracked per wheel.
pub const MAX_ZONES: usize = 4;

/// Vertical gap below which a steep scan interval is resampled, and
/// normal-scaled gap below which a minimum of the latter is an extra seed, m.
const STEEP_NEAR_GAP: f64 = 1e-3;

/// Vertical gap at either end of a steep scan interval below which it is
/// resampled, m. On a flank of slope up to tan(77 deg) = 4.3 the grid point
/// nearest a touching zone's valley (at most half a 1 mm step away) can have
/// a vertical gap of 2.2 mm; with 1 mm here the R = 100 m wheelset at 51 mrad
/// yaw lost an 80 um deep (7.2 kN) flank zone between two poses 1e-8 m
/// apart, and its run stalled (issue 16).
const STEEP_RESAMPLE_GAP: f64 = 3e-3;

/// Settings of the contact search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Step of the coarse scan in the wheel profile coordinate, m (default 1 mm).
    pub scan_step: f64,
    /// Largest vertical gap of a scan minimum that is tracked as a zone, m (default 5 mm).
    pub candidate_gap: f64,
    /// Step of the scan on steep stretches, m (default 0.1 mm): a scan
    /// interval with the local rail slope above 45 deg at either end and
    /// either end's vertical gap below 3 mm is sampled at this step (module
    /// docs, "steep stretches").
    pub steep_scan_step: f64,
    /// Rescan after this many updating searches (default 0: every search is
    /// a full scan, so the contact force is a function of the pose alone).
    /// With a warm start (e.g. 200) the engine element updates at accepted
    /// steps only, so this counts accepted steps and the force is a function
    /// of the pose and the last accepted step; warm and cold searches
    /// disagree on conformal stretches (on the R = 100 m wheelset's flange
    /// root enough to change the run unless the gauge-corner stretch is
    /// rescanned, [`Self::conformal_min_rail_curvature`]: docs/assumptions.md,
    /// "Elastic contact: warm start from the accepted step").
    pub rescan_interval: u32,
    /// Rescan when y or z has moved by more than this since the last scan, m (default 0.5 mm).
    pub rescan_distance: f64,
    /// Rescan when roll or yaw has moved by more than this since the last scan, rad (default 1 mrad).
    pub rescan_angle: f64,
    /// Relative profile curvature (wheel + rail, 1/m) below which a stretch
    /// of the profiles within 1 mm of contact counts as conformal and is
    /// rescanned locally at every search (module docs). Default 0 (off):
    /// with S1002/UIC60 the near-conformal tread makes the local rescans cost
    /// 3x the warm search; 1 1/m turns them on.
    pub conformal_curvature: f64,
    /// Smallest rail profile curvature magnitude of a conformal stretch,
    /// 1/m (default 0: any). With 30 1/m only the UIC60 gauge corner (R13,
    /// 77 1/m) qualifies, not the head's R300 and R80 arcs (3.3 and 12.5
    /// 1/m): the local rescans then cover the S1002 flange root on the gauge
    /// corner, where new zones are born between scans (the R = 100 m
    /// wheelset), and skip the near-conformal tread, where they cost most
    /// (docs/assumptions.md, "Elastic contact: warm start from the accepted
    /// step").
    pub conformal_min_rail_curvature: f64,
    /// Newton convergence tolerance on the step of the surface parameters, m (theta scaled by r0).
    pub newton_tolerance: f64,
    /// Newton iteration limit per zone.
    pub max_newton_iterations: u32,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            scan_step: 1e-3,
            candidate_gap: 5e-3,
            steep_scan_step: 1e-4,
            rescan_interval: 0,
            rescan_distance: 0.5e-3,
            rescan_angle: 1e-3,
            conformal_curvature: 0.0,
            conformal_min_rail_curvature: 0.0,
            newton_tolerance: 1e-11,
            max_newton_iterations: 30,
        }
    }
}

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

/// One raw depth (a zone's or a saddle's) in the linearisation of an
/// effective penetration: its weight, and the point and normal whose
/// approach is the raw depth's rate, with its pose derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthTerm {
    /// d(effective penetration)/d(this raw depth).
    pub weight: f64,
    /// Wheel point of the raw depth (zone or saddle), track frame, m.
    pub wheel_point: Vector3<f64>,
    /// Unit rail normal there, track frame.
    pub normal: Vector3<f64>,
    /// d(raw depth)/d(y, z, roll, yaw).
    pub dpen: [f64; 4],
}

impl DepthTerm {
    fn of_zone(z: &ContactGeometry) -> Self {
        Self {
            weight: 1.0,
            wheel_point: z.wheel_point,
            normal: z.normal,
            dpen: [z.dpen_dy, z.dpen_dz, z.dpen_droll, z.dpen_dyaw],
        }
    }

    fn of_saddle(s: &Saddle) -> Self {
        Self {
            weight: 1.0,
            wheel_point: s.wheel_point,
            normal: s.normal,
            dpen: [s.dpen_dy, s.dpen_dz, s.dpen_droll, s.dpen_dyaw],
        }
    }

    fn scaled(&self, w: f64) -> Self {
        Self {
            weight: self.weight * w,
            ..*self
        }
    }
}

/// Most raw depths in one effective penetration (the zone, and per
/// neighbouring saddle the neighbour and the saddle, plus the zone again).
pub const MAX_DEPTH_TERMS: usize = 7;

/// An effective penetration's linearisation: `d e = sum_k weight_k d D_k`
/// over raw depths `D_k` whose rate is the approach `-n_k . v(P_k)` of the
/// wheel's material point `P_k` along `n_k` (the envelope theorem at each
/// stationary point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveDepth {
    terms: [DepthTerm; MAX_DEPTH_TERMS],
    len: usize,
}

impl Default for EffectiveDepth {
    fn default() -> Self {
        let t = DepthTerm {
            weight: 0.0,
            wheel_point: Vector3::zeros(),
            normal: Vector3::z(),
            dpen: [0.0; 4],
        };
        Self {
            terms: [t; MAX_DEPTH_TERMS],
            len: 0,
        }
    }
}

impl EffectiveDepth {
    fn of_zone(z: &ContactGeometry) -> Self {
        let mut e = Self::default();
        e.push(DepthTerm::of_zone(z));
        e
    }

    fn push(&mut self, t: DepthTerm) {
        if t.weight != 0.0 && self.len < MAX_DEPTH_TERMS {
            self.terms[self.len] = t;
            self.len += 1;
        }
    }

    /// The terms.
    pub fn terms(&self) -> &[DepthTerm] {
        &self.terms[..self.len]
    }

    /// Pose derivatives `[d/dy, d/dz, d/droll, d/dyaw]`.
    pub fn dpen(&self) -> [f64; 4] {
        let mut d = [0.0; 4];
        for t in self.terms() {
            for (dk, tk) in d.iter_mut().zip(t.dpen) {
                *dk += t.weight * tk;
            }
        }
        d
    }

    /// Rate, m/s (positive: approaching), for the wheelset velocity `v` of
    /// its centre `c` and angular velocity `omega` (track frame).
    pub fn rate(&self, c: &Vector3<f64>, v: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
        self.terms()
            .iter()
            .map(|t| -t.weight * t.normal.dot(&(v + omega.cross(&(t.wheel_point - c)))))
            .sum()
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

/// The saddle of the gap between two zones of one wheel: the local minimum
/// of the penetration `D(u)` (maximised over theta and the rail point at a
/// fixed wheel profile coordinate `u`) between two local maxima (module docs,
/// "Persistence: zones minus saddles"). Track frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saddle {
    /// Wheel lateral surface parameter, m.
    pub wheel_y: f64,
    /// Wheel angular surface parameter, rad.
    pub theta: f64,
    /// Rail lateral surface parameter, m.
    pub rail_y: f64,
    /// Penetration at the saddle, m (positive: the two zones' overlaps are connected).
    pub penetration: f64,
    /// Wheel point at the saddle, track frame, m.
    pub wheel_point: Vector3<f64>,
    /// Unit rail normal at the saddle, out of the rail, track frame.
    pub normal: Vector3<f64>,
    /// d(penetration)/dy at the saddle (envelope theorem), m/m.
    pub dpen_dy: f64,
    /// d(penetration)/dz, m/m.
    pub dpen_dz: f64,
    /// d(penetration)/d(roll), m/rad.
    pub dpen_droll: f64,
    /// d(penetration)/d(yaw), m/rad.
    pub dpen_dyaw: f64,
    /// Iterations of the saddle refinement (each one [`ContactSearch`] inner solve).
    pub iterations: u32,
}

impl Default for ContactGeometry {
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

/// The zones of one wheel, ordered from the field side to the flange
/// (decreasing `wheel_y`: tread first).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideZones {
    zones: [ContactGeometry; MAX_ZONES],
    len: usize,
}

impl SideZones {
    /// All tracked zones, touching or not.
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

    fn clear(&mut self) {
        self.len = 0;
    }

    fn push(&mut self, z: ContactGeometry) -> bool {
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
    pub fn side(&self, side: Side) -> &SideZones {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    fn side_mut(&mut self, side: Side) -> &mut SideZones {
        match side {
            Side::Left => &mut self.left,
            Side::Right => &mut self.right,
        }
    }
}

/// Work counters of a [`ContactSearch`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SearchCounters {
    /// Wheelset searches (both wheels).
    pub searches: u64,
    /// Coarse scans (both wheels count one).
    pub coarse_scans: u64,
    /// Wheel or rail profile evaluations.
    pub surface_evaluations: u64,
    /// Newton iterations on the contact conditions (all zones).
    pub newton_iterations: u64,
    /// Zones whose Newton iteration failed (each triggers a rescan).
    pub newton_failures: u64,
    /// Saddle refinements (one per pair of neighbouring touching zones).
    pub saddle_searches: u64,
    /// Saddle refinements that failed (the zone then keeps its full penetration).
    pub saddle_failures: u64,
}

/// Hints and the rail slope carried from one scan sample to the next.
#[derive(Debug, Clone, Copy)]
struct ScanState {
    whint: usize,
    rhint: usize,
    rail_guess: f64,
    slope: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Seed {
    wheel_y: f64,
    /// sin and cos of the wheel angular parameter theta (the scan has them
    /// without the angle; [`Seed::theta`] for a Newton start).
    sin_t: f64,
    cos_t: f64,
    rail_y: f64,
    /// Vertical gap, m.
    gap: f64,
    /// The vertical gap times the cosine of the rail inclination there (the
    /// normal gap of a locally flat rail), m.
    ngap: f64,
}

impl Seed {
    fn theta(&self) -> f64 {
        self.sin_t.atan2(self.cos_t)
    }
}

/// The warm-start state of a [`ContactSearch`]: everything a search reads
/// from earlier searches (module docs, "Warm start and rescan policy").
/// Small and `Copy`, so a read-only search
/// ([`ContactSearch::search_from_stored_in_place`]) runs on a copy.
#[derive(Debug, Clone, Copy, Default)]
struct WarmStart {
    /// Per wheel, the zones' surface parameters of the last search.
    seeds: [[Seed; MAX_ZONES]; 2],
    n_seeds: [usize; 2],
    /// Pose of the last coarse scan (`None`: the next search scans).
    scan_pose: Option<WheelsetPose3d>,
    /// Searches since that scan.
    since_scan: u32,
    /// Per wheel, the conformal stretch of the last scan (grid indices).
    conformal: [Option<(usize, usize)>; 2],
}

/// The online contact search of one wheelset, with its warm-start state.
#[derive(Debug, Clone)]
pub struct ContactSearch {
    geometry: ElasticGeometry,
    settings: SearchSettings,
    warm: WarmStart,
    counters: SearchCounters,
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl ContactSearch {
    /// A search over `geometry` with `settings`. Errors: non-positive or
    /// non-finite settings.
    pub fn new(geometry: ElasticGeometry, settings: SearchSettings) -> Result<Self, ElasticError> {
        let bad = |field: &str, v: f64| ElasticError::InvalidInput {
            field: field.into(),
            message: format!("expected a positive finite value, found {v}"),
        };
        let s = settings;
        for (name, v) in [
            ("scan_step", s.scan_step),
            ("candidate_gap", s.candidate_gap),
            ("steep_scan_step", s.steep_scan_step),
            ("rescan_distance", s.rescan_distance),
            ("rescan_angle", s.rescan_angle),
            ("newton_tolerance", s.newton_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v));
            }
        }
        let (a, b) = geometry.wheel_range();
        if s.scan_step > 0.25 * (b - a) {
            return Err(ElasticError::InvalidInput {
                field: "scan_step".into(),
                message: format!(
                    "{} m is too coarse for a {} m wide wheel profile",
                    s.scan_step,
                    b - a
                ),
            });
        }
        for (name, v) in [
            ("conformal_curvature", s.conformal_curvature),
            (
                "conformal_min_rail_curvature",
                s.conformal_min_rail_curvature,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ElasticError::InvalidInput {
                    field: name.into(),
                    message: format!("expected a non-negative finite curvature in 1/m, found {v}"),
                });
            }
        }
        if s.max_newton_iterations == 0 {
            return Err(bad("max_newton_iterations", 0.0));
        }
        Ok(Self {
            geometry,
            settings,
            warm: WarmStart::default(),
            counters: SearchCounters::default(),
        })
    }

    /// The geometry.
    pub fn geometry(&self) -> &ElasticGeometry {
        &self.geometry
    }

    /// The settings.
    pub fn settings(&self) -> &SearchSettings {
        &self.settings
    }

    /// Work counters since construction or [`Self::reset_counters`].
    pub fn counters(&self) -> SearchCounters {
        self.counters
    }

    /// Zeroes the counters.
    pub fn reset_counters(&mut self) {
        self.counters = SearchCounters::default();
    }

    /// Forgets the warm-start state (the next search scans).
    pub fn reset_warm_start(&mut self) {
        self.warm.scan_pose = None;
        self.warm.n_seeds = [0; 2];
    }

    fn needs_scan(&self, pose: &WheelsetPose3d) -> bool {
        let Some(p) = self.warm.scan_pose else {
            return true;
        };
        let s = &self.settings;
        self.warm.since_scan >= s.rescan_interval
            || (pose.y - p.y).abs() > s.rescan_distance
            || (pose.z - p.z).abs() > s.rescan_distance
            || (pose.roll - p.roll).abs() > s.rescan_angle
            || (pose.yaw - p.yaw).abs() > s.rescan_angle
    }

    /// Finds every contact zone of both wheels for `pose` with rail
    /// irregularity offsets `rails`, writing them to `out`. Allocation-free.
    ///
    /// Errors: non-finite pose (fatal); a penetrating scan minimum whose
    /// Newton iteration fails (recoverable).
    pub fn search_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        if !pose.is_finite() {
            return Err(ElasticError::NonFinite {
                what: "wheelset pose",
            });
        }
        self.counters.searches += 1;
        let frame = PoseFrame::new(pose);
        let mut scan = self.needs_scan(pose);
        if !scan {
            for side in Side::BOTH {
                if !self.track_side(side, &frame, rails, out.side_mut(side)) {
                    scan = true;
                    break;
                }
                self.scan_side(side, pose, &frame, rails, out.side_mut(side), true)?;
            }
        }
        if scan {
            self.counters.coarse_scans += 1;
            for side in Side::BOTH {
                self.scan_side(side, pose, &frame, rails, out.side_mut(side), false)?;
            }
            self.warm.scan_pose = Some(*pose);
            self.warm.since_scan = 0;
        } else {
            self.warm.since_scan += 1;
        }
        for side in Side::BOTH {
            self.persistence(side, &frame, rails, out.side_mut(side));
        }
        Ok(())
    }

    /// As [`Self::search_in_place`] (same rescan policy, same tracking from
    /// the stored seeds, same saddles and effective depths), but read-only
    /// in its warm-start state: the search runs on a copy of the stored
    /// state (seeds, scan pose, searches since the scan, conformal
    /// stretches), which is then dropped. Its result is a function of `pose`,
    /// `rails` and the state stored by the last [`Self::search_in_place`]
    /// alone, whatever read-only searches came in between. Only the counters
    /// change. The engine force element stores the state at accepted steps
    /// and searches read-only at every trial, Jacobian and output evaluation
    /// ([`crate::ElasticWheelsetContact`], `step_accepted`).
    pub fn search_from_stored_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        let stored = self.warm;
        let res = self.search_in_place(pose, rails, out);
        self.warm = stored;
        res
    }

    /// Effective penetrations of one wheel's zones (module docs,
    /// "Persistence: zones minus saddles"): the saddle between each pair of
    /// neighbouring touching zones is refined ([`Self::saddle`]); a saddle
    /// with positive penetration `s` between zones `L` and `R` (heights above
    /// it `p_L = D_L - s`, `p_R = D_R - s`) is subtracted from both, `L`
    /// taking the share `p_R / (p_L + p_R)` of `s` and `R` the rest.
    fn persistence(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        zones: &mut SideZones,
    ) {
        let n = zones.len;
        zones.zones[..n].sort_by(|a, b| b.wheel_y.total_cmp(&a.wheel_y));
        for z in zones.zones[..n].iter_mut() {
            z.effective_penetration = z.penetration;
            z.saddle = None;
            z.effective = EffectiveDepth::of_zone(z);
        }
        if n < 2 {
            return;
        }
        for i in 0..n - 1 {
            let (a, b) = (zones.zones[i], zones.zones[i + 1]);
            if !(a.penetration > 0.0 && b.penetration > 0.0) {
                continue;
            }
            self.counters.saddle_searches += 1;
            let Some(s) = self.saddle(side, frame, rails, &a, &b) else {
                self.counters.saddle_failures += 1;
                continue;
            };
            if s.penetration <= 0.0 {
                continue;
            }
            let pa = (a.penetration - s.penetration).max(0.0);
            let pb = (b.penetration - s.penetration).max(0.0);
            let sum = pa + pb;
            // Shares of the saddle and their gradients with respect to
            // (D_a, D_b, s): phi_a = p_b / (p_a + p_b).
            let (phi_a, dphi) = if sum > 0.0 {
                let q = 1.0 / (sum * sum);
                let dpa = if a.penetration > s.penetration {
                    1.0
                } else {
                    0.0
                };
                let dpb = if b.penetration > s.penetration {
                    1.0
                } else {
                    0.0
                };
                // d phi_a = (p_a dp_b - p_b dp_a) / sum^2, dp = dD - ds.
                let d_da = -pb * dpa * q;
                let d_db = pa * dpb * q;
                let d_ds = (-pa * dpb + pb * dpa) * q;
                (pb / sum, [d_da, d_db, d_ds])
            } else {
                (0.5, [0.0; 3])
            };
            let ss = s.penetration;
            let terms_s = DepthTerm::of_saddle(&s);
            // Zone a: e_a -= phi_a s; d(phi_a s) = phi_a ds + s dphi_a.
            // Zone b: e_b -= (1 - phi_a) s; d = (1 - phi_a) ds - s dphi_a.
            let ta = DepthTerm::of_zone(&a);
            let tb = DepthTerm::of_zone(&b);
            for (k, sign, share) in [(i, 1.0, phi_a), (i + 1, -1.0, 1.0 - phi_a)] {
                let z = &mut zones.zones[k];
                z.effective_penetration -= share * ss;
                z.effective.push(ta.scaled(-sign * ss * dphi[0]));
                z.effective.push(tb.scaled(-sign * ss * dphi[1]));
                z.effective
                    .push(terms_s.scaled(-share - sign * ss * dphi[2]));
                if z.saddle.is_none_or(|o| s.penetration > o.penetration) {
                    z.saddle = Some(s);
                }
            }
        }
    }

    /// The saddle between zones `a` (larger `wheel_y`) and `b` of one wheel:
    /// the minimum of `D(u)` on `(b.wheel_y, a.wheel_y)`, where `phi = -dD/du`
    /// ([`Self::at_u`]) falls through zero. Safeguarded Newton on `phi` with
    /// the bracket `phi(lo) > 0 > phi(hi)` (both ends are maxima of D),
    /// bisection when the Newton step leaves it or points to a maximum, and
    /// the step halved back toward the last solved point where the inner
    /// solve fails. `None` when no point of the interval solves.
    fn saddle(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        a: &ContactGeometry,
        b: &ContactGeometry,
    ) -> Option<Saddle> {
        let tol = self.settings.newton_tolerance;
        let (mut lo, mut hi) = (b.wheel_y, a.wheel_y);
        if hi - lo <= tol {
            return None;
        }
        // Start at the middle, the surface parameters interpolated; if that
        // does not solve, at the quarter points from the nearer zone.
        let mut start = None;
        let mut hints = (0, 0);
        for (f, from) in [(0.5, None), (0.25, Some(b)), (0.75, Some(a))] {
            let u = lo + f * (hi - lo);
            let (th0, v0) = match from {
                None => (
                    b.theta + f * (a.theta - b.theta),
                    b.rail_y + f * (a.rail_y - b.rail_y),
                ),
                Some(z) => (z.theta, z.rail_y),
            };
            hints = (
                self.geometry.wheel().locate(u),
                self.geometry.rail().locate(v0),
            );
            if let Some(x) = self.at_u(side, frame, rails, u, th0, v0, &mut hints) {
                start = Some((u, x));
                break;
            }
        }
        let (mut u, (mut th, mut v, mut w, mut r, mut phi, mut dphi)) = start?;
        let max_it = self.settings.max_newton_iterations * 3;
        for it in 1..=max_it {
            if phi > 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            let newton = u - phi / dphi;
            let un = if dphi < 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if phi == 0.0 || (un - u).abs() <= tol || hi - lo <= tol || it == max_it {
                let g = finish(side, frame, u, th, v, &w, &r, it);
                return Some(Saddle {
                    wheel_y: u,
                    theta: th,
                    rail_y: v,
                    penetration: g.penetration,
                    wheel_point: g.wheel_point,
                    normal: g.normal,
                    dpen_dy: g.dpen_dy,
                    dpen_dz: g.dpen_dz,
                    dpen_droll: g.dpen_droll,
                    dpen_dyaw: g.dpen_dyaw,
                    iterations: it,
                });
            }
            let mut trial = un;
            loop {
                if let Some(x) = self.at_u(side, frame, rails, trial, th, v, &mut hints) {
                    u = trial;
                    (th, v, w, r, phi, dphi) = x;
                    break;
                }
                // Shrink the bracket past the failed point (it is on the
                // side of the step) and back off toward the solved one.
                if trial > u {
                    hi = hi.min(trial);
                } else {
                    lo = lo.max(trial);
                }
                trial = u + 0.5 * (trial - u);
                if (trial - u).abs() <= tol {
                    return None;
                }
            }
        }
        None
    }

    /// Cold search: forgets the warm start, then [`Self::search_in_place`].
    pub fn search_cold_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        self.reset_warm_start();
        self.search_in_place(pose, rails, out)
    }

    /// Newton from each stored seed; false if any fails or two merge.
    fn track_side(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        out: &mut SideZones,
    ) -> bool {
        let k = side_index(side);
        let n = self.warm.n_seeds[k];
        if n == 0 {
            return false;
        }
        out.clear();
        for i in 0..n {
            let s = self.warm.seeds[k][i];
            match self.newton(side, frame, rails, s.wheel_y, s.theta(), s.rail_y) {
                Some(z) => {
                    if z.penetration < -self.settings.candidate_gap || is_duplicate(out, &z) {
                        return false;
                    }
                    out.push(z);
                }
                None => {
                    self.counters.newton_failures += 1;
                    return false;
                }
            }
        }
        self.store_seeds(side, out);
        true
    }

    fn store_seeds(&mut self, side: Side, zones: &mut SideZones) {
        let k = side_index(side);
        zones.zones[..zones.len].sort_by(|a, b| b.wheel_y.total_cmp(&a.wheel_y));
        for (i, z) in zones.all().iter().enumerate() {
            let (sin_t, cos_t) = z.theta.sin_cos();
            self.warm.seeds[k][i] = Seed {
                wheel_y: z.wheel_y,
                sin_t,
                cos_t,
                rail_y: z.rail_y,
                gap: -z.penetration,
                ngap: -z.penetration,
            };
        }
        self.warm.n_seeds[k] = zones.len;
    }

    /// Coarse scan of one wheel. `local`: only the conformal stretch found
    /// by the last full scan (plus two grid points each side), adding new
    /// touching zones to `out` without disturbing the tracked ones.
    fn scan_side(
        &mut self,
        side: Side,
        pose: &WheelsetPose3d,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        out: &mut SideZones,
        local: bool,
    ) -> Result<(), ElasticError> {
        let g = &self.geometry;
        let h = self.settings.scan_step;
        let (wa, wb) = g.wheel_range();
        let n = ((wb - wa) / h).floor() as usize;
        let y0 = wa + 0.5 * ((wb - wa) - n as f64 * h);
        let (i_start, i_end) = if local {
            match self.warm.conformal[side_index(side)] {
                Some((a, b)) => (a.saturating_sub(2), (b + 2).min(n)),
                None => return Ok(()),
            }
        } else {
            (0, n)
        };
        let mut st = ScanState {
            whint: g.wheel().locate(y0 + h * i_start as f64),
            rhint: 0,
            rail_guess: 0.0,
            slope: 0.0,
        };
        let mut evals = 0u64;
        // Candidates: lowest `MAX_ZONES` local minima of the vertical gap
        // and, separately, of the normal-scaled gap.
        let mut cand = [Seed::default(); MAX_ZONES];
        let mut n_cand = 0usize;
        let mut cand_n = [Seed::default(); MAX_ZONES];
        let mut n_cand_n = 0usize;
        let mut prev2 = Seed {
            gap: f64::INFINITY,
            ngap: f64::INFINITY,
            ..Seed::default()
        };
        let mut prev1 = prev2;
        let limit = self.settings.candidate_gap;
        let mut feed = |cur: Seed, prev1: &mut Seed, prev2: &mut Seed| {
            if prev1.gap < prev2.gap && prev1.gap <= cur.gap && prev1.gap < limit {
                insert_candidate(&mut cand, &mut n_cand, *prev1, |s| s.gap);
            }
            if prev1.ngap < prev2.ngap && prev1.ngap <= cur.ngap && prev1.ngap < limit {
                insert_candidate(&mut cand_n, &mut n_cand_n, *prev1, |s| s.ngap);
            }
            *prev2 = *prev1;
            *prev1 = cur;
        };
        let mut conformal: Option<(usize, usize)> = None;
        let n_sub = (h / self.settings.steep_scan_step).ceil().max(1.0) as usize;
        let mut last: Option<(Seed, f64)> = None;
        let mut steep_near = false;
        for i in i_start..=i_end {
            let y_w = y0 + h * i as f64;
            let saved = st;
            let (mut cur, mut slope, mut conf) =
                self.scan_sample(side, frame, rails, y_w, &mut st, &mut evals);
            // Steep stretch near contact (the flange flank against the
            // gauge corner): the vertical-gap valley of a zone there is a
            // fraction of a millimetre wide, so the interval is resampled
            // at the fine step, in order.
            if let Some((lp, ls)) = last
                && n_sub > 1
                && (ls.abs() > 1.0 || slope.abs() > 1.0)
                && lp.gap.min(cur.gap) < STEEP_RESAMPLE_GAP
            {
                steep_near = true;
                st = saved;
                for k in 1..n_sub {
                    let y_k = y_w - h + h * k as f64 / n_sub as f64;
                    let (s_k, _, _) =
                        self.scan_sample(side, frame, rails, y_k, &mut st, &mut evals);
                    feed(s_k, &mut prev1, &mut prev2);
                }
                (cur, slope, conf) = self.scan_sample(side, frame, rails, y_w, &mut st, &mut evals);
            }
            if conf {
                conformal = Some(match conformal {
                    Some((a, _)) => (a, i),
                    None => (i, i),
                });
            }
            feed(cur, &mut prev1, &mut prev2);
            last = Some((cur, slope));
        }
        self.counters.surface_evaluations += evals;
        // Minima of the normal-scaled gap that the vertical gap does not
        // have (a zone whose valley the other zone's steeper overlap hides
        // in the vertical gap, e.g. the root next to a deep flank zone):
        // extra seeds, whose Newton failure is not an error.
        let mut extra = [Seed::default(); MAX_ZONES];
        let mut n_extra = 0usize;
        // Only next to a steep stretch near contact (flange contact; on
        // the tread the two gaps have the same minima) and within the same
        // 1 mm of contact.
        let n_cand_n = if steep_near { n_cand_n } else { 0 };
        for c in cand_n[..n_cand_n]
            .iter()
            .filter(|c| c.ngap < STEEP_NEAR_GAP)
        {
            if !cand[..n_cand]
                .iter()
                .any(|v| (v.wheel_y - c.wheel_y).abs() <= 1.5 * h)
            {
                extra[n_extra] = *c;
                n_extra += 1;
            }
        }
        if local {
            let mut added = false;
            for (k, c) in cand[..n_cand]
                .iter()
                .chain(extra[..n_extra].iter())
                .enumerate()
                .filter(|(_, c)| c.gap < 0.0)
            {
                let is_extra = k >= n_cand;
                if out
                    .all()
                    .iter()
                    .any(|z| (z.wheel_y - c.wheel_y).abs() <= 2.0 * h)
                {
                    continue;
                }
                match self.newton(side, frame, rails, c.wheel_y, c.theta(), c.rail_y) {
                    Some(z) if !is_duplicate(out, &z) => {
                        added |= out.push(z);
                    }
                    Some(_) => {}
                    None => {
                        self.counters.newton_failures += 1;
                        if !is_extra {
                            self.warm.scan_pose = None;
                        }
                    }
                }
            }
            if added {
                self.store_seeds(side, out);
            }
            return Ok(());
        }
        self.warm.conformal[side_index(side)] = conformal;
        out.clear();
        for (k, c) in cand[..n_cand]
            .iter()
            .chain(extra[..n_extra].iter())
            .enumerate()
        {
            let is_extra = k >= n_cand;
            match self.newton(side, frame, rails, c.wheel_y, c.theta(), c.rail_y) {
                // A zone may converge far from its scan minimum where the
                // gap is flat (conformal stretch); duplicates are dropped.
                Some(z) => {
                    if !is_duplicate(out, &z) {
                        out.push(z);
                    }
                }
                _ => {
                    self.counters.newton_failures += 1;
                    if c.gap < 0.0 && !is_extra {
                        return Err(ElasticError::SearchFailed {
                            side,
                            y_m: pose.y,
                            yaw_rad: pose.yaw,
                            reason: format!(
                                "Newton did not converge from the scan minimum at wheel y = {:.3} mm (vertical gap {:.3e} m)",
                                c.wheel_y * 1e3,
                                c.gap
                            ),
                        });
                    }
                }
            }
        }
        self.store_seeds(side, out);
        Ok(())
    }

    /// One sample of the coarse scan at wheel profile coordinate `y_w`: the
    /// wheel circle's lowest point against the local rail slope (refined
    /// once with the rail slope below it) and its vertical gap. Returns the
    /// sample, the rail slope there and whether it is on a conformal stretch.
    fn scan_sample(
        &self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        y_w: f64,
        st: &mut ScanState,
        evals: &mut u64,
    ) -> (Seed, f64, bool) {
        let g = &self.geometry;
        let e1 = frame.r.column(0).into_owned();
        let e3 = frame.r.column(2).into_owned();
        let sg = side.sign();
        let b0 = g.placement().tape_circle_y();
        let r0 = g.placement().r0();
        let (cc, sc) = g.placement().cant_cos_sin();
        let w = g.wheel().eval_with_hint(y_w, &mut st.whint);
        *evals += 1;
        let rho = r0 - w.z;
        let axial = frame.c + frame.r * Vector3::new(0.0, sg * (b0 + y_w), 0.0);
        let mut cur = Seed {
            wheel_y: y_w,
            gap: f64::INFINITY,
            ngap: f64::INFINITY,
            ..Seed::default()
        };
        let mut conformal = false;
        for _ in 0..2 {
            let a = e1.z - st.slope * e1.y;
            let b = e3.z - st.slope * e3.y;
            // theta = atan2(-a, b): the lowest point of the circle against
            // the rail slope.
            let r_ab = (a * a + b * b).sqrt();
            let (s_t, c_t) = (-a / r_ab, b / r_ab);
            let p = axial + (e1 * s_t - e3 * c_t) * rho;
            match g.rail_below(side, rails, p.y, st.rail_guess, &mut st.rhint, evals) {
                Some((y_r, r)) => {
                    let (_, vert) = ElasticGeometry::rail_offsets(side, rails);
                    let zr = g.placement().rail_origin_z() + sc * y_r + cc * r.z + vert;
                    let ty = sg * (cc - sc * r.dz);
                    let tz = sc + cc * r.dz;
                    st.slope = tz / ty;
                    st.rail_guess = y_r;
                    // (Curvatures only when conformal rescans are on: they
                    // cost a pow each.)
                    conformal |= self.settings.conformal_curvature > 0.0
                        && p.z - zr < 1e-3
                        && (w.curvature() - r.curvature()).abs()
                            < self.settings.conformal_curvature
                        && r.curvature().abs() >= self.settings.conformal_min_rail_curvature;
                    cur = Seed {
                        wheel_y: y_w,
                        sin_t: s_t,
                        cos_t: c_t,
                        rail_y: y_r,
                        gap: p.z - zr,
                        ngap: (p.z - zr) / (1.0 + st.slope * st.slope).sqrt(),
                    };
                }
                None => {
                    st.slope = 0.0;
                    cur.gap = f64::INFINITY;
                    cur.ngap = f64::INFINITY;
                    break;
                }
            }
        }
        (cur, st.slope, conformal)
    }

    /// Whether two zones of one wheel (wheel profile coordinates `u1`, `u2`)
    /// belong to one connected overlap: the vertical gap of the wheel circles
    /// (lowest point against the local rail slope, as in the coarse scan) is
    /// negative at 8 evenly spaced points between them (used by
    /// [`crate::ElasticContactSettings::merge_connected`]).
    pub fn zones_connected(
        &mut self,
        side: Side,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        u1: f64,
        u2: f64,
    ) -> bool {
        let frame = PoseFrame::new(pose);
        let mut st = ScanState {
            whint: self.geometry.wheel().locate(u1),
            rhint: 0,
            rail_guess: 0.0,
            slope: 0.0,
        };
        let mut evals = 0u64;
        let mut connected = true;
        for k in 1..=8 {
            let y_w = u1 + (u2 - u1) * k as f64 / 9.0;
            // Each sample starts from a flat rail (the scan carries the slope on).
            st.slope = 0.0;
            let (cur, _, _) = self.scan_sample(side, &frame, rails, y_w, &mut st, &mut evals);
            if cur.gap.is_nan() || cur.gap >= 0.0 {
                connected = false;
                break;
            }
        }
        self.counters.surface_evaluations += evals;
        connected
    }

    /// Closest rail point to the wheel point `w`: Newton on F1(y_r) = 0 from
    /// `v0` with a 2 mm step limit.
    #[inline]
    fn inner(
        &mut self,
        side: Side,
        rails: &RailIrregularitySample,
        w: &WheelPoint,
        v0: f64,
        hint: &mut usize,
    ) -> Option<(f64, RailPoint)> {
        let g = &self.geometry;
        let (ra, rb) = g.rail_range();
        let mut v = v0;
        for _ in 0..40 {
            let r = g.rail_eval(side, rails, v, hint);
            self.counters.surface_evaluations += 1;
            let dy = w.p.y - r.q[0];
            let dz = w.p.z - r.q[1];
            let f = dy * r.t[0] + dz * r.t[1];
            let df = -(r.t[0] * r.t[0] + r.t[1] * r.t[1]) + dy * r.tt[0] + dz * r.tt[1];
            let mut dv = if df < 0.0 { f / df } else { -f.signum() * 2e-3 };
            dv = dv.clamp(-2e-3, 2e-3);
            if dv.abs() <= 1e-14 {
                return Some((v, r));
            }
            v -= dv;
            if !(v > ra && v < rb) {
                return None;
            }
        }
        None
    }

    /// Solves F3 = 0 (and F1 = 0 by [`Self::inner`]) for `theta` at a fixed
    /// wheel parameter `u`, by Newton with the total derivative along F1 = 0.
    /// Returns the point and `phi = F2 / |n|` with `d phi / du` along the
    /// manifold F1 = F3 = 0.
    #[allow(clippy::type_complexity)]
    fn at_u(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        u: f64,
        th0: f64,
        v0: f64,
        hints: &mut (usize, usize),
    ) -> Option<(f64, f64, WheelPoint, RailPoint, f64, f64)> {
        let sg = side.sign();
        let r0 = self.geometry.placement().r0();
        let tol = self.settings.newton_tolerance;
        let (mut th, mut v) = (th0, v0);
        for _ in 0..self.settings.max_newton_iterations {
            self.counters.newton_iterations += 1;
            let w = self.geometry.wheel_eval(side, frame, u, th, &mut hints.0);
            self.counters.surface_evaluations += 1;
            let (vn, r) = self.inner(side, rails, &w, v, &mut hints.1)?;
            v = vn;
            let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
            let t = Vector3::new(0.0, r.t[0], r.t[1]);
            let tt = Vector3::new(0.0, r.tt[0], r.tt[1]);
            let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
            let nn = Vector3::new(0.0, -sg * r.tt[1], sg * r.tt[0]);
            let (j1u, j1t, j1v) = (w.p_y.dot(&t), w.p_t.dot(&t), -t.dot(&t) + d.dot(&tt));
            let (j2u, j2t, j2v) = (w.p_yy.dot(&nr), w.p_yt.dot(&nr), w.p_y.dot(&nn));
            let (j3u, j3t, j3v) = (j2t, w.p_tt.dot(&nr), w.p_t.dot(&nn));
            let f3 = w.p_t.dot(&nr);
            if j1v == 0.0 {
                return None;
            }
            let d3 = j3t - j3v * j1t / j1v;
            if !(d3.is_finite() && d3 != 0.0) {
                return None;
            }
            let dth = (f3 / d3).clamp(-0.1, 0.1);
            if r0 * dth.abs() <= tol || f3 == 0.0 {
                // d(theta, v)/du along F1 = F3 = 0.
                let det = j1t * j3v - j1v * j3t;
                let (dtdu, dvdu) = if det != 0.0 {
                    (
                        (-j1u * j3v + j1v * j3u) / det,
                        (-j1t * j3u + j3t * j1u) / det,
                    )
                } else {
                    (0.0, -j1u / j1v)
                };
                // phi = F2 / |n|, and |n| varies with the rail point:
                // d|n|/dv = n . dn/dv / |n| (zero effect at phi = 0 only).
                let nrm = nr.norm();
                let phi = w.p_y.dot(&nr) / nrm;
                let dnrm_dv = nr.dot(&nn) / nrm;
                let dphi = (j2u + j2t * dtdu + j2v * dvdu - phi * dnrm_dv * dvdu) / nrm;
                return Some((th, v, w, r, phi, dphi));
            }
            th -= dth;
            if th.abs() >= 1.2 {
                return None;
            }
        }
        None
    }

    /// The point of maximum interpenetration of one zone from `(u0, th0,
    /// v0)`. With theta and the rail point eliminated ([`Self::at_u`]), the
    /// remaining condition `phi(u) = F2/|n| = 0` (`phi = -dD/du` for the
    /// penetration D) is solved by a safeguarded Newton iteration that keeps
    /// a bracket `phi(lo) < 0 < phi(hi)` around a maximum of D, expanding it
    /// in 0.5 mm steps when Newton points to a minimum. This is needed where
    /// the profiles are conformal: the S1002 flange root and the UIC60 gauge
    /// corner have the same 13 mm radius, so D is flat there and its maximum
    /// sits at a curvature jump of the profiles.
    fn newton(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        u0: f64,
        th0: f64,
        v0: f64,
    ) -> Option<ContactGeometry> {
        let (wa, wb) = self.geometry.wheel_range();
        let tol = self.settings.newton_tolerance;
        let mut hints = (
            self.geometry.wheel().locate(u0),
            self.geometry.rail().locate(v0),
        );
        let mut u = u0;
        let (mut th, mut v, mut w, mut r, mut phi, mut dphi) =
            self.at_u(side, frame, rails, u, th0, v0, &mut hints)?;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut expand = 5e-4;
        for it in 1..=self.settings.max_newton_iterations * 3 {
            if phi == 0.0 {
                return Some(finish(side, frame, u, th, v, &w, &r, it));
            }
            if phi < 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            let newton = u - phi / dphi;
            let bracketed = lo.is_finite() && hi.is_finite();
            let un = if dphi > 0.0 && newton > lo && newton < hi && (newton - u).abs() <= 3e-3 {
                newton
            } else if bracketed {
                0.5 * (lo + hi)
            } else {
                let step = if phi < 0.0 { expand } else { -expand };
                expand *= 1.5;
                u + step
            };
            if (un - u).abs() <= tol || (bracketed && hi - lo <= tol) {
                return Some(finish(side, frame, u, th, v, &w, &r, it));
            }
            if !(un > wa && un < wb) {
                return None;
            }
            // Where theta or the rail point cannot be solved at the trial
            // point (e.g. a Newton step from the conformal root onto the
            // flange flank), back off toward the last solved point instead
            // of giving up: the step is halved until the point solves.
            let mut trial = un;
            loop {
                if let Some(x) = self.at_u(side, frame, rails, trial, th, v, &mut hints) {
                    u = trial;
                    (th, v, w, r, phi, dphi) = x;
                    break;
                }
                trial = u + 0.5 * (trial - u);
                if (trial - u).abs() <= tol {
                    return None;
                }
            }
        }
        None
    }
}

/// The zone's geometry at a converged point.
fn finish(
    side: Side,
    frame: &PoseFrame,
    u: f64,
    th: f64,
    v: f64,
    w: &WheelPoint,
    r: &RailPoint,
    it: u32,
) -> ContactGeometry {
    let sg = side.sign();
    let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
    let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
    let n = nr / nr.norm();
    let pen = -d.dot(&n);
    let arm = w.p - frame.c;
    let na = n.dot(&frame.r.column(1));
    ContactGeometry {
        wheel_y: u,
        theta: th,
        rail_y: v,
        penetration: pen,
        wheel_point: w.p,
        rail_point: Vector3::new(w.p.x, r.q[0], r.q[1]),
        point: w.p + n * (0.5 * pen),
        normal: n,
        angle: (-sg * n.y).atan2(n.z),
        rolling_radius: w.rho,
        longitudinal_offset: w.rho * th.sin(),
        wheel_longitudinal_curvature: (1.0 - na * na).max(0.0).sqrt() / w.rho,
        wheel_lateral_curvature: w.curvature,
        rail_lateral_curvature: r.curvature,
        dpen_dy: -n.y,
        dpen_dz: -n.z,
        dpen_droll: -n.dot(&frame.roll_axis.cross(&arm)),
        dpen_dyaw: -n.dot(&Vector3::z().cross(&arm)),
        newton_iterations: it,
        effective_penetration: pen,
        saddle: None,
        effective: EffectiveDepth::default(),
    }
}

fn is_duplicate(zones: &SideZones, z: &ContactGeometry) -> bool {
    zones
        .all()
        .iter()
        .any(|o| (o.wheel_y - z.wheel_y).abs() < 1e-6 && (o.rail_y - z.rail_y).abs() < 1e-6)
}

fn insert_candidate(
    cand: &mut [Seed; MAX_ZONES],
    n: &mut usize,
    s: Seed,
    key: impl Fn(&Seed) -> f64,
) {
    if *n < MAX_ZONES {
        cand[*n] = s;
        *n += 1;
        return;
    }
    // Replace the worst (largest gap) if this one is better.
    let (mut worst, mut wg) = (0, f64::NEG_INFINITY);
    for (i, c) in cand.iter().enumerate() {
        if key(c) > wg {
            worst = i;
            wg = key(c);
        }
    }
    if key(&s) < wg {
        cand[worst] = s;
    }
}

#[cfg(test)]
mod jacobian_tests {
    use super::*;
    use wheel_rail::{builtin, placement::PlacementParams};

    fn residual(g: &ElasticGeometry, side: Side, f: &PoseFrame, x: [f64; 3]) -> [f64; 3] {
        let rails = RailIrregularitySample::default();
        let sg = side.sign();
        let (mut h1, mut h2) = (0, 0);
        let w = g.wheel_eval(side, f, x[0], x[1], &mut h1);
        let r = g.rail_eval(side, &rails, x[2], &mut h2);
        let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
        let t = Vector3::new(0.0, r.t[0], r.t[1]);
        let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
        [d.dot(&t), w.p_y.dot(&nr), w.p_t.dot(&nr)]
    }

    /// The solver's own derivatives against finite differences: at wheel
    /// parameters `u` around found zones (and off them, where phi != 0),
    /// [`ContactSearch::at_u`] (the inner Newton on F1 = F3 = 0 with the
    /// exact Jacobian) returns a point where F1 and F3 of the module docs
    /// (evaluated here by `residual`) vanish, `phi = F2 / |n|`, and the total
    /// derivative `dphi/du` it builds from its 3x3 Jacobian (the outer
    /// Newton's slope) matches a central difference of its own `phi`.
    #[test]
    fn newton_jacobian_matches_finite_differences() {
        let g = ElasticGeometry::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap();
        let rails = RailIrregularitySample::default();
        let mut search = ContactSearch::new(g.clone(), SearchSettings::default()).unwrap();
        let mut checked = 0;
        for pose in [
            WheelsetPose3d {
                y: 0.006,
                z: 0.4601,
                roll: 0.002,
                yaw: 0.01,
            },
            WheelsetPose3d {
                y: -0.003,
                z: 0.46,
                roll: -0.001,
                yaw: -0.02,
            },
        ] {
            let f = PoseFrame::new(&pose);
            let mut zones = WheelsetZones::default();
            search
                .search_cold_in_place(&pose, &rails, &mut zones)
                .unwrap();
            for side in Side::BOTH {
                for z in zones.side(side).all() {
                    for du in [0.0, 4e-4, -4e-4, 1.5e-3] {
                        let u = z.wheel_y + du;
                        let mut hints = (g.wheel().locate(u), g.rail().locate(z.rail_y));
                        let Some((th, v, _, _, phi, dphi)) =
                            search.at_u(side, &f, &rails, u, z.theta, z.rail_y, &mut hints)
                        else {
                            continue;
                        };
                        let res = residual(&g, side, &f, [u, th, v]);
                        assert!(
                            res[0].abs() < 1e-12 && res[2].abs() < 1e-10,
                            "{side:?} u = {u}: F1, F3 = {res:?} at the solved point"
                        );
                        let (mut h2, sg) = (0, side.sign());
                        let r = g.rail_eval(side, &rails, v, &mut h2);
                        let nrm = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]).norm();
                        assert!((phi - res[1] / nrm).abs() < 1e-12, "phi {phi} vs F2/|n|");
                        let h = 1e-6;
                        let mut at = |x: f64| {
                            let mut hints = (g.wheel().locate(x), g.rail().locate(v));
                            search
                                .at_u(side, &f, &rails, x, th, v, &mut hints)
                                .expect("at_u next to a solved point")
                                .4
                        };
                        let num = (at(u + h) - at(u - h)) / (2.0 * h);
                        assert!(
                            (num - dphi).abs() < 1e-5 * (1.0 + num.abs()),
                            "{side:?} u = {u}: dphi/du {dphi} vs {num}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 12, "only {checked} points checked");
    }
}
