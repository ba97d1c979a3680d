//! Contact forces of one wheelset (both wheels) and the engine force element.
//!
//! Per contact zone with a positive effective penetration ([`crate::search`],
//! "Persistence: zones minus saddles"):
//!
//! 1. effective penetration `delta` (the zone's depth less its share of any
//!    connected saddle) and its rate `delta_dot`, the same combination of
//!    the approaches `-n . v_w(P)` of the zone's and the saddles' points, with
//!    `v_w(P)` the velocity of the wheel's material point there (the rail is
//!    fixed to the ground; by the envelope theorem the motion of the points
//!    over the surfaces does not enter);
//! 2. normal force from paper Eq. 14 ([`NormalLaw`]), along the rail normal;
//! 3. Hertz ellipse for that force from the two surfaces' principal
//!    curvatures ([`wheel_rail::hertz`]): wheel `cos(gamma)/r` (Meusnier,
//!    exact for the yawed wheel through the normal's axle component) and its
//!    profile curvature, rail profile curvature, rail longitudinal curvature 0
//!    (local straight rail, [`crate::geometry`]);
//! 4. creepages from the wheel's rigid-body motion at the deepest wheel
//!    point, i.e. on the undeformed wheel surface ([`Creepages`], patch frame
//!    from the rail normal and the track X direction), and Polach forces
//!    ([`wheel_rail::creep::PolachCreep`] through the shared [`PatchLaw`]).
//!    Not at the mid-point: its radius r - delta/2 would
//!    add a longitudinal creepage delta/(2r) (~1e-4 at elastic-1) that
//!    differs between the wheels with their loads; that coupling made a
//!    free wheelset on straight track unstable (tests/curve_run.rs);
//! 5. all applied to the wheelset at the contact point (midway between the
//!    deepest wheel point and the rail surface).
//!
//! [`ElasticWheelsetContact::evaluate_in_place`] does this for a prescribed
//! pose and motion (the library call behind `railkec contact`), and the
//! [`ForceElement`] implementation feeds it from the engine's state.

use engine::{BodyHandle, BodyWrenches, ForceContext, ForceElement, ForceResult, OutputName};
use nalgebra::Vector3;
use wheel_rail::creep::{ContactFrame, CreepSettings, Creepages, PatchLaw, TangentialForces};
use wheel_rail::hertz::{HertzContact, PrincipalCurvatures};
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use crate::geometry::{ElasticGeometry, WheelsetPose3d};
use crate::hertz_table::HertzTable;
use crate::search::{
    ContactGeometry, ContactSearch, MAX_ZONES, SearchCounters, SearchSettings, WheelsetZones,
};
use crate::{ElasticError, NormalLaw};

/// All settings of the elastic contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticContactSettings {
    /// Normal-force law (paper Eq. 14).
    pub normal: NormalLaw,
    /// Hertz ellipse and creep forces (the settings every contact model
    /// shares).
    pub creep: CreepSettings,
    /// Contact search.
    pub search: SearchSettings,
    /// Merge touching zones of one wheel that form one connected overlap
    /// (only the deepest carries force), e.g. the two ends of the conformal
    /// S1002 flange root on the UIC60 gauge corner (default false;
    /// docs/assumptions.md).
    pub merge_connected: bool,
}

impl ElasticContactSettings {
    /// Settings of a named preset (`elastic-1`, `elastic-2`, paper Table 3)
    /// with default creep and search settings.
    pub fn preset(name: &str) -> Result<Self, ElasticError> {
        Ok(Self {
            normal: NormalLaw::preset(name)?,
            creep: CreepSettings::default(),
            search: SearchSettings::default(),
            merge_connected: false,
        })
    }
}

/// Absolute motion of the wheelset (relative to the ground, in which the
/// rails are fixed), track-frame components.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetMotion {
    /// Velocity of the wheelset centre, track axes, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity of the wheelset, track axes, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl WheelsetMotion {
    /// Pure rolling at forward speed `speed` (m/s) on wheels of radius `r0`
    /// (m): velocity `(V, 0, 0)`, angular velocity `(0, V/r0, 0)`, so that the
    /// lowest point of a wheel of radius r0, `V e_x + omega x (-r0 e_z)`, is at rest.
    pub fn rolling(speed: f64, r0: f64) -> Self {
        Self {
            velocity: Vector3::new(speed, 0.0, 0.0),
            angular_velocity: Vector3::new(0.0, speed / r0, 0.0),
        }
    }
}

/// Forces of one contact patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPatch {
    /// The wheel.
    pub side: Side,
    /// Geometry at the point of maximum interpenetration.
    pub geometry: ContactGeometry,
    /// Rate of the effective penetration, m/s (positive: approaching).
    pub penetration_rate: f64,
    /// Normal force (paper Eq. 14), N.
    pub normal_force: f64,
    /// d(normal force)/dz of the wheelset at fixed velocity, N/m.
    pub dfn_dz: f64,
    /// d(normal force)/d(roll) at fixed velocity, N/rad.
    pub dfn_droll: f64,
    /// Hertz ellipse for the normal force (`None` without force or creep).
    pub hertz: Option<HertzContact>,
    /// Patch axes, track frame.
    pub frame: ContactFrame,
    /// Rolling speed used for the creepages, m/s.
    pub speed: f64,
    /// Creepages of the wheel relative to the rail.
    pub creepages: Creepages,
    /// Creep forces and spin moment on the wheel, patch axes.
    pub tangential: TangentialForces,
    /// Total force on the wheel at the contact point, track axes, N.
    pub force: Vector3<f64>,
    /// Spin moment on the wheel about the contact point, track axes, N m.
    pub moment: Vector3<f64>,
}

/// Result of one wheelset contact evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelsetContactForces {
    /// Every tracked zone (touching or not) of both wheels.
    pub zones: WheelsetZones,
    patches: [Option<ContactPatch>; 2 * MAX_ZONES],
    n_patches: usize,
    /// Resultant force on the wheelset, track axes, N.
    pub force: Vector3<f64>,
    /// Resultant torque on the wheelset about its centre, track axes, N m.
    pub torque: Vector3<f64>,
}

impl Default for WheelsetContactForces {
    fn default() -> Self {
        Self {
            zones: WheelsetZones::default(),
            patches: [None; 2 * MAX_ZONES],
            n_patches: 0,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }
}

impl WheelsetContactForces {
    /// The patches in contact, left wheel first, each wheel tread first.
    pub fn patches(&self) -> impl Iterator<Item = &ContactPatch> {
        self.patches[..self.n_patches].iter().flatten()
    }

    /// The patches of one wheel.
    pub fn side_patches(&self, side: Side) -> impl Iterator<Item = &ContactPatch> {
        self.patches().filter(move |p| p.side == side)
    }

    /// Sum of the normal-force magnitudes on one wheel, N.
    pub fn side_normal_force(&self, side: Side) -> f64 {
        self.side_patches(side).map(|p| p.normal_force).sum()
    }
}

/// Counters of an [`ElasticWheelsetContact`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ElasticCounters {
    /// Contact evaluations (one per force-element call or library call).
    pub evaluations: u64,
    /// Searches at accepted states ([`ElasticWheelsetContact::accept_pose`],
    /// the engine's `step_accepted` with the warm start on; no forces).
    pub accepted_searches: u64,
    /// Patches whose forces were computed.
    pub patches: u64,
    /// The search's counters.
    pub search: SearchCounters,
}

/// The 3D elastic wheel-rail contact of one wheelset (both wheels): a
/// force element for the engine and a prescribed-pose library call.
#[derive(Debug, Clone)]
pub struct ElasticWheelsetContact {
    name: String,
    bodies: [BodyHandle; 1],
    search: ContactSearch,
    settings: ElasticContactSettings,
    law: PatchLaw,
    last: WheelsetContactForces,
    evaluations: u64,
    accepted_searches: u64,
    patch_count: u64,
    hertz: &'static HertzTable,
}

impl ElasticWheelsetContact {
    /// The contact of wheelset body `body` with geometry `geometry`.
    /// Errors: invalid settings.
    pub fn new(
        name: impl Into<String>,
        body: BodyHandle,
        geometry: ElasticGeometry,
        settings: ElasticContactSettings,
    ) -> Result<Self, ElasticError> {
        NormalLaw::new(settings.normal.k_h, settings.normal.c_h)?;
        settings.creep.validate()?;
        Ok(Self {
            name: name.into(),
            bodies: [body],
            search: ContactSearch::new(geometry, settings.search)?,
            law: PatchLaw::new(settings.creep),
            settings,
            last: WheelsetContactForces::default(),
            evaluations: 0,
            accepted_searches: 0,
            patch_count: 0,
            hertz: HertzTable::shared(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ElasticContactSettings {
        &self.settings
    }

    /// The geometry.
    pub fn geometry(&self) -> &ElasticGeometry {
        self.search.geometry()
    }

    /// The result of the last evaluation.
    pub fn last(&self) -> &WheelsetContactForces {
        &self.last
    }

    /// Counters since construction or [`Self::reset_counters`].
    pub fn counters(&self) -> ElasticCounters {
        ElasticCounters {
            evaluations: self.evaluations,
            accepted_searches: self.accepted_searches,
            patches: self.patch_count,
            search: self.search.counters(),
        }
    }

    /// Zeroes the counters.
    pub fn reset_counters(&mut self) {
        self.evaluations = 0;
        self.accepted_searches = 0;
        self.patch_count = 0;
        self.search.reset_counters();
    }

    /// Forgets the warm start of the search.
    pub fn reset_warm_start(&mut self) {
        self.search.reset_warm_start();
    }

    /// Whether the search warm-starts: [`SearchSettings::rescan_interval`]
    /// above zero. The engine element then stores the warm start at accepted
    /// states only ([`Self::accept_pose`], called by `step_accepted`) and
    /// evaluates read-only from it ([`Self::evaluate_from_accepted_in_place`]).
    pub fn warm_start(&self) -> bool {
        self.settings.search.rescan_interval > 0
    }

    /// Stores the warm start of the search at an accepted pose: a search
    /// in updating mode ([`ContactSearch::search_in_place`]: tracks or
    /// rescans by the rescan policy and stores the zones as the seeds of the
    /// next searches). No forces. On a failed search the warm start is
    /// forgotten (the next evaluation scans) and the error returned.
    /// Allocation-free.
    pub fn accept_pose(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
    ) -> Result<(), ElasticError> {
        self.accepted_searches += 1;
        let mut zones = WheelsetZones::default();
        let res = self.search.search_in_place(pose, rails, &mut zones);
        if res.is_err() {
            self.search.reset_warm_start();
        }
        res
    }

    /// As [`Self::evaluate_in_place`], but the search starts from the warm
    /// start stored by the last [`Self::accept_pose`] and does not update it
    /// ([`ContactSearch::search_from_stored_in_place`]): the result depends
    /// only on the arguments and that accepted pose, not on evaluations in
    /// between. With the warm start off (`rescan_interval = 0`) it is the
    /// cold search, as [`Self::evaluate_in_place`].
    pub fn evaluate_from_accepted_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        motion: &WheelsetMotion,
    ) -> Result<&WheelsetContactForces, ElasticError> {
        self.evaluate(pose, rails, motion, false)
    }

    /// Contact forces for a prescribed pose (local track frame at the
    /// wheelset's `s`), rail irregularity offsets and wheelset motion.
    /// Allocation-free; the result is also kept as [`Self::last`]. With the
    /// warm start on, this call updates it (every call seeds the next:
    /// a marching library user's warm start); the engine element uses
    /// [`Self::accept_pose`] and [`Self::evaluate_from_accepted_in_place`].
    pub fn evaluate_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        motion: &WheelsetMotion,
    ) -> Result<&WheelsetContactForces, ElasticError> {
        self.evaluate(pose, rails, motion, true)
    }

    fn evaluate(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        motion: &WheelsetMotion,
        update: bool,
    ) -> Result<&WheelsetContactForces, ElasticError> {
        if !(motion.velocity.iter().all(|v| v.is_finite())
            && motion.angular_velocity.iter().all(|v| v.is_finite()))
        {
            return Err(ElasticError::NonFinite {
                what: "wheelset velocity",
            });
        }
        self.evaluations += 1;
        // Written in place: the forces are a few kB (8 patch slots), and a
        // fresh value moved into `self.last` was 13 % of an elastic-1 run's
        // instructions in memcpy (issue 14).
        let res = &mut self.last;
        res.zones = WheelsetZones::default();
        if update {
            self.search.search_in_place(pose, rails, &mut res.zones)?;
        } else {
            self.search
                .search_from_stored_in_place(pose, rails, &mut res.zones)?;
        }
        let law = PatchContext {
            settings: &self.settings,
            hertz: self.hertz,
            law: &self.law,
        };
        let c = Vector3::new(0.0, pose.y, pose.z);
        let speed = motion.velocity.x.abs().max(self.settings.creep.min_speed);
        res.force = Vector3::zeros();
        res.torque = Vector3::zeros();
        res.n_patches = 0;
        let mut k = 0;
        for side in Side::BOTH {
            let zones = res.zones.side(side);
            for z in zones.carrying() {
                if law.settings.merge_connected
                    && zones.carrying().any(|o| {
                        o.penetration > z.penetration
                            && self
                                .search
                                .zones_connected(side, pose, rails, z.wheel_y, o.wheel_y)
                    })
                {
                    continue;
                }
                let p = law.patch(side, z, &c, motion, speed)?;
                res.force += p.force;
                res.torque += (p.geometry.point - c).cross(&p.force) + p.moment;
                res.patches[k] = Some(p);
                k += 1;
            }
        }
        // Unused slots empty, so the value equals a freshly built one.
        for slot in res.patches.iter_mut().skip(k) {
            *slot = None;
        }
        res.n_patches = k;
        self.patch_count += k as u64;
        Ok(&self.last)
    }
}

/// What a patch's forces need of the element: the normal and creep laws.
struct PatchContext<'a> {
    settings: &'a ElasticContactSettings,
    hertz: &'a HertzTable,
    law: &'a PatchLaw,
}

impl PatchContext<'_> {
    fn patch(
        &self,
        side: Side,
        z: &ContactGeometry,
        c: &Vector3<f64>,
        motion: &WheelsetMotion,
        speed: f64,
    ) -> Result<ContactPatch, ElasticError> {
        let n = z.normal;
        let w = &motion.angular_velocity;
        // Rate of the effective penetration: of the zone's and the saddles'
        // depths it is made of (each the approach of the wheel's material
        // point along its normal).
        let rate = z.effective.rate(c, &motion.velocity, w);
        let (fn_, dfd, _) = self
            .settings
            .normal
            .force_and_derivatives(z.effective_penetration, rate);
        let deff = z.effective_dpen();
        let frame = ContactFrame::from_normal_and_rolling(&n, &Vector3::x())?;
        let v_c = motion.velocity + w.cross(&(z.wheel_point - c));
        let creepages = Creepages::from_relative_motion_unchecked(&v_c, w, &frame, speed);
        let (hertz, tangential) = if fn_ > 0.0 && self.law.settings().enabled {
            let curv = PrincipalCurvatures {
                wheel_longitudinal: z.wheel_longitudinal_curvature,
                wheel_lateral: z.wheel_lateral_curvature,
                rail_longitudinal: 0.0,
                rail_lateral: z.rail_lateral_curvature,
            };
            let (a_coef, b_coef) = self.law.relative_curvatures(&curv);
            let geo = self.hertz.geometry(a_coef, b_coef)?;
            let (hc, f) = self.law.forces_once(&geo, fn_, creepages, speed);
            (Some(hc), f)
        } else {
            (None, TangentialForces::default())
        };
        let (ft, moment) = tangential.to_common_frame(&frame);
        Ok(ContactPatch {
            side,
            geometry: *z,
            penetration_rate: rate,
            normal_force: fn_,
            dfn_dz: dfd * deff[1],
            dfn_droll: dfd * deff[2],
            hertz,
            frame,
            speed,
            creepages,
            tangential,
            force: n * fn_ + ft,
            moment,
        })
    }
}

/// Where on the wheel a patch is, by its contact angle (from the track
/// vertical, positive toward the flange: [`ContactGeometry::angle`]); the
/// classes every contact model's outputs share. A label for outputs only;
/// it does not enter the forces.
pub type PatchClass = wheel_rail::zone::ContactClass;

/// The wheelset pose (local track frame at its `s`) and the rail
/// irregularity offsets there, for the state in `ctx`.
fn pose_of(ctx: &ForceContext, b: BodyHandle) -> (WheelsetPose3d, RailIrregularitySample) {
    let q = ctx.body_q(b);
    let pose = WheelsetPose3d {
        y: q[1],
        z: q[2],
        roll: q[3],
        yaw: q[5],
    };
    (pose, ctx.track().irregularity_at(q[0]))
}

const OUTPUT_SLOTS: usize = 2;
/// Outputs shared with the KEC contact (same names, so runs compare column
/// by column): per wheel `fn` total normal force, `tread_fn` (patches with
/// a contact angle below 15 deg, [`PatchClass`]), `flange_fn` (15 deg and
/// above: flange root and flank), `fx`, `fy` creep force sum (track axes),
/// `wheel_y` (the most loaded tread patch, or the most loaded patch without
/// one), `flange_wheel_y` (the most loaded flange patch, or `wheel_y`) wheel
/// profile coordinates, `qy` total lateral force of the rail on the wheel toward the
/// track centre, `qz` vertical, `y`, `q` the same total force in the track
/// frame (lateral positive left, vertical up: the force the dynamics apply),
/// `y_over_q` (Y/Q, Y toward the track centre), `tgamma` wear number. Per
/// wheelset (after both wheels): `track_shifting`, the sum of `y` of both
/// wheels (N, positive left), and `lateral_error` (0 here: the KEC's
/// real-point minus applied lateral force).
const COMMON_FIELDS: [(&str, &str); 13] = [
    ("fn", "N"),
    ("tread_fn", "N"),
    ("flange_fn", "N"),
    ("fx", "N"),
    ("fy", "N"),
    ("wheel_y", "m"),
    ("flange_wheel_y", "m"),
    ("qy", "N"),
    ("qz", "N"),
    ("y", "N"),
    ("q", "N"),
    ("y_over_q", "1"),
    ("tgamma", "N"),
];
const SLOT_FIELDS: [(&str, &str); 5] = [
    ("fn", "N"),
    ("delta", "m"),
    ("wheel_y", "m"),
    ("x", "m"),
    ("angle", "rad"),
];

impl ForceElement for ElasticWheelsetContact {
    engine::element_identity!();

    /// The forces at the state in `ctx`. With the warm start on
    /// ([`ElasticWheelsetContact::warm_start`]) the search starts from the
    /// last accepted state ([`Self::step_accepted`]) and stores nothing, so
    /// every trial, Jacobian and output evaluation within a step starts
    /// from the same state.
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let b = self.bodies[0];
        let kin = ctx.kinematics(b);
        let (pose, rails) = pose_of(ctx, b);
        let at = kin.track_rotation;
        let motion = WheelsetMotion {
            velocity: kin.velocity_track,
            angular_velocity: at.transpose() * kin.omega,
        };
        let t = ctx.t();
        let update = !self.warm_start();
        match self.evaluate(&pose, &rails, &motion, update) {
            Ok(res) => {
                let c = Vector3::new(0.0, pose.y, pose.z);
                for p in res.patches() {
                    let arm = at * (p.geometry.point - c);
                    out.add_force_at_offset(b, &arm, &(at * p.force));
                    out.add_torque(b, &(at * p.moment));
                }
                Ok(())
            }
            Err(e) => Err(engine::EngineError::ForceElement {
                time: t,
                element: self.name.clone(),
                reason: e.to_string(),
                recoverable: e.is_recoverable(),
            }),
        }
    }

    /// True with the warm start on ([`ElasticWheelsetContact::warm_start`]).
    fn uses_step_accepted(&self) -> bool {
        self.warm_start()
    }

    /// Stores the warm start at the accepted state
    /// ([`ElasticWheelsetContact::accept_pose`]); a failed search forgets it
    /// (the next evaluation scans, and reports the failure if it persists).
    fn step_accepted(&mut self, ctx: &ForceContext) {
        let (pose, rails) = pose_of(ctx, self.bodies[0]);
        let _ = self.accept_pose(&pose, &rails);
    }

    /// `contact_evaluations` (element calls), `accepted_searches`
    /// (warm-start searches at accepted states), `coarse_scans`,
    /// `surface_evaluations`, `newton_iterations` (our analogue of the
    /// paper's Table 5 "contact constraints evaluations"), `newton_failures`,
    /// `saddle_searches`, `saddle_failures` (search module docs, "Persistence"),
    /// `patches`.
    fn work_counters(&self) -> Vec<(&'static str, u64)> {
        let c = self.counters();
        vec![
            ("contact_evaluations", c.evaluations),
            ("accepted_searches", c.accepted_searches),
            ("coarse_scans", c.search.coarse_scans),
            ("surface_evaluations", c.search.surface_evaluations),
            ("newton_iterations", c.search.newton_iterations),
            ("newton_failures", c.search.newton_failures),
            ("saddle_searches", c.search.saddle_searches),
            ("saddle_failures", c.search.saddle_failures),
            ("patches", c.patches),
        ]
    }

    fn output_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for side in ["left", "right"] {
            for (n, u) in COMMON_FIELDS {
                v.push(OutputName::new(format!("{side}.{n}"), u));
            }
        }
        v.push(OutputName::new("track_shifting", "N"));
        v.push(OutputName::new("lateral_error", "N"));
        for side in ["left", "right"] {
            v.push(OutputName::new(format!("{side}_fn"), "N"));
            v.push(OutputName::new(format!("{side}_patches"), "-"));
            v.push(OutputName::new(format!("{side}_root_fn"), "N"));
            v.push(OutputName::new(format!("{side}_flank_fn"), "N"));
            for k in 0..OUTPUT_SLOTS {
                for (f, u) in SLOT_FIELDS {
                    v.push(OutputName::new(format!("{side}_p{k}_{f}"), u));
                }
            }
        }
        v
    }

    /// Outputs of the last evaluated state (the engine evaluates the state
    /// before asking): the common fields (`COMMON_FIELDS`), then per wheel
    /// the total normal force, the number of patches, the flange-root and
    /// flank normal forces (`root_fn`, `flank_fn`: contact angle 15-60 deg
    /// and from 60 deg, [`PatchClass`]; `flange_fn` is their sum), then for
    /// the first two patches (field side first) normal force, effective
    /// penetration (the one the force uses, [`ContactGeometry::effective_penetration`]),
    /// wheel profile coordinate, longitudinal offset from the axle plane and
    /// contact angle (zeros for a missing patch).
    fn outputs_in_place(&self, _ctx: &ForceContext, out: &mut [f64]) {
        let mut i = 0;
        let mut shifting = 0.0;
        for side in Side::BOTH {
            // Labels by contact angle (`PatchClass`); `wheel_y` is the
            // most loaded tread patch's (or the most loaded patch's without
            // tread contact), `flange_wheel_y` the most loaded flange patch's.
            let (mut fn_sum, mut flange_fn, mut tgamma) = (0.0, 0.0, 0.0);
            let mut creep = Vector3::zeros();
            let mut total = Vector3::zeros();
            let (mut tread_y, mut tread_max) = (f64::NAN, f64::NEG_INFINITY);
            let (mut flange_y, mut flange_max) = (f64::NAN, f64::NEG_INFINITY);
            for p in self.last.side_patches(side) {
                fn_sum += p.normal_force;
                let (f, _) = p.tangential.to_common_frame(&p.frame);
                creep += f;
                total += p.force;
                tgamma += (p.tangential.fx * p.creepages.longitudinal
                    + p.tangential.fy * p.creepages.lateral)
                    .abs();
                if PatchClass::of(p.geometry.angle) == PatchClass::Tread {
                    if p.normal_force > tread_max {
                        (tread_y, tread_max) = (p.geometry.wheel_y, p.normal_force);
                    }
                } else {
                    flange_fn += p.normal_force;
                    if p.normal_force > flange_max {
                        (flange_y, flange_max) = (p.geometry.wheel_y, p.normal_force);
                    }
                }
            }
            if tread_y.is_nan() {
                tread_y = flange_y;
            }
            let inward = if side == Side::Left { -1.0 } else { 1.0 };
            let (qy, qz) = (inward * total.y, total.z);
            shifting += total.y;
            out[i..i + COMMON_FIELDS.len()].copy_from_slice(&[
                fn_sum,
                fn_sum - flange_fn,
                flange_fn,
                creep.x,
                creep.y,
                tread_y,
                if flange_y.is_nan() { tread_y } else { flange_y },
                qy,
                qz,
                total.y,
                total.z,
                if qz > 0.0 { qy / qz } else { f64::NAN },
                tgamma,
            ]);
            i += COMMON_FIELDS.len();
        }
        out[i] = shifting;
        out[i + 1] = 0.0;
        i += 2;
        for side in Side::BOTH {
            out[i] = self.last.side_normal_force(side);
            out[i + 1] = self.last.side_patches(side).count() as f64;
            let class_fn = |c: PatchClass| -> f64 {
                self.last
                    .side_patches(side)
                    .filter(|p| PatchClass::of(p.geometry.angle) == c)
                    .map(|p| p.normal_force)
                    .sum()
            };
            out[i + 2] = class_fn(PatchClass::Root);
            out[i + 3] = class_fn(PatchClass::Flank);
            i += 4;
            let mut it = self.last.side_patches(side);
            for _ in 0..OUTPUT_SLOTS {
                match it.next() {
                    Some(p) => {
                        let g = &p.geometry;
                        out[i..i + 5].copy_from_slice(&[
                            p.normal_force,
                            g.effective_penetration,
                            g.wheel_y,
                            g.longitudinal_offset,
                            g.angle,
                        ]);
                    }
                    None => out[i..i + 5].fill(0.0),
                }
                i += 5;
            }
        }
    }
}
