//! The KEC contact of one wheelset as engine elements (paper Sects. 4-6):
//!
//! * [`KecConstraint`]: the four equations of Eq. 9 (with the track's rail
//!   irregularities at the wheelset's `s`) as an [`engine::Constraint`] whose
//!   dependent coordinates are the wheelset's `z` and `roll` and its two extra
//!   coordinates `s^lk`, `s^rk`.
//! * [`KecCreepForce`]: the tangential (creep) forces at the real contact
//!   points: Eq. 10 correspondence (regularised), normal forces from the
//!   previous accepted step's multipliers (Eq. 11, split by Eq. 12 in a
//!   two-point zone, or by [`TwoPointSplit::Reaction`]), a Hertz ellipse
//!   from the real profile curvatures at each real point (tread and flange
//!   each their own), creepages from the wheelset's motion, and Polach's
//!   law with spin.
//!
//! Vertical datum: the wheelset's body coordinate `z` is its centre height
//! above the track frame origin; the knife edges (the plane of the rail tops)
//! are at `rail_level` in that frame, so `zbar = z - r0 - rail_level`.
//!
//! Outputs: besides the Eq. 11/12 forces, the total force the dynamics
//! apply to each wheel (the constraint's reaction plus creep), whose sums
//! over a vehicle obey its lateral and vertical balance
//! ([`KecCreepForce`]'s `output_names`).
//!
//! Sign of the reactions: the engine's Eq. 13 reads `M qdd + C_q^T lambda =
//! Q`, so the generalised contact reaction is `-C_q^T lambda`; its z and roll
//! components are Eq. 11's `Q_z`, `Q_roll`.

use std::sync::Arc;

use engine::{
    BodyHandle, BodyKinematics, BodyWrenches, Constraint, ConstraintContext, ConstraintHandle,
    ConstraintScratch, Coord, EngineError, ForceContext, ForceElement, ForceResult, LocalCoord,
    OutputName, UnilateralLaw,
};
use nalgebra::Vector3;

use wheel_rail::creep::{
    ContactFrame, CreepSettings, Creepages, PatchLaw, PatchShape, TangentialForces,
};
use wheel_rail::irregularity::RailIrregularitySample;

use crate::constraint::{KecState, KecWheelset, RailIrregularity};
use crate::forces::{KecNormalForces, TwoPointSplit, WheelsetReaction};
use crate::profile::{ProfilePoint, RealPoint};

const EMPTY_POINT: ProfilePoint = ProfilePoint {
    f: f64::NAN,
    df: f64::NAN,
    ddf: f64::NAN,
};
use crate::{KecError, Side};

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

fn irregularity(s: &RailIrregularitySample) -> RailIrregularity {
    RailIrregularity {
        y_left: s.left_lateral,
        z_left: s.left_vertical,
        y_right: s.right_lateral,
        z_right: s.right_vertical,
    }
}

/// Local coordinate layout of [`KecConstraint`]: body [s, y, z, roll, pitch,
/// yaw], then the extras s^lk, s^rk.
const S: usize = 0;
const Y: usize = 1;
const Z: usize = 2;
const ROLL: usize = 3;
const SL: usize = 6;
const SR: usize = 7;

/// The rows of Eq. 9 that are unilateral: C2 (left wheel, vertical) and C4
/// (right wheel, vertical). Each is the vertical gap between the wheel's
/// equivalent profile and its knife edge at the knife edge's lateral
/// position (positive: wheel above the rail); its multiplier is minus the
/// wheel's vertical reaction (negative: compressive).
pub const LIFT_ROWS: [usize; 2] = [1, 3];

/// How a KEC wheel lifts off and lands (paper Sect. 2: a constraint that is
/// deleted when its reaction pulls and added back with an impact law when
/// the wheel lands). Defaults in docs/assumptions.md.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftSettings {
    /// Tension of a wheel's vertical reaction (from the constraint's own
    /// multipliers) at which its rows are released, N (default
    /// [`LIFT_OFF_FORCE`] = 500 N: a hysteresis, so a wheel that has just
    /// landed plastically is not released again by round-off).
    pub release_tension: f64,
    /// Coefficient of restitution of a landing, 0..1 (default 0: plastic,
    /// the paper's Sect. 2 suggestion).
    pub restitution: f64,
    /// Rebound speed below which a landing is plastic whatever the
    /// restitution, m/s (default 0.01: ends a bouncing sequence).
    pub min_rebound_speed: f64,
}

impl Default for LiftSettings {
    fn default() -> Self {
        Self {
            release_tension: LIFT_OFF_FORCE,
            restitution: 0.0,
            min_rebound_speed: 0.01,
        }
    }
}

impl LiftSettings {
    /// Checks the settings, naming the field.
    pub fn validate(&self) -> Result<(), KecError> {
        let checks: [(&'static str, f64, bool, &'static str); 3] = [
            (
                "release_tension",
                self.release_tension,
                self.release_tension >= 0.0,
                "a non-negative force in N",
            ),
            (
                "restitution",
                self.restitution,
                (0.0..=1.0).contains(&self.restitution),
                "a coefficient of restitution in 0..1",
            ),
            (
                "min_rebound_speed",
                self.min_rebound_speed,
                self.min_rebound_speed >= 0.0,
                "a non-negative speed in m/s",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !(ok && value.is_finite()) {
                return Err(KecError::InvalidParameter {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// The wheelset's body coordinate `coord` as a local coordinate.
const fn body(coord: Coord) -> LocalCoord {
    LocalCoord::Body { slot: 0, coord }
}
/// Dependent coordinates with both wheels on the rails (the paper's layout):
/// z, roll, s^lk, s^rk.
const DEP_BOTH: [LocalCoord; 4] = [
    body(Coord::Z),
    body(Coord::Roll),
    LocalCoord::Extra(0),
    LocalCoord::Extra(1),
];
/// Dependent coordinates with one wheel lifted (rows C1, C3 and the other
/// wheel's vertical row): s^lk, s^rk and z; the roll becomes independent.
const DEP_ONE: [LocalCoord; 3] = [LocalCoord::Extra(0), LocalCoord::Extra(1), body(Coord::Z)];

/// Paper Eq. 9 for one wheelset as an engine constraint.
#[derive(Debug)]
pub struct KecConstraint {
    name: String,
    bodies: [BodyHandle; 1],
    dep: [LocalCoord; 4],
    ws: Arc<KecWheelset>,
    /// Height of the knife-edge (rail-top) plane above the track frame origin, m.
    pub rail_level: f64,
    initial: KecState,
    /// The last profile evaluation of each side, `(s^k, point)`: the
    /// engine evaluates the residual, Jacobian and gamma at the same
    /// converged state, so one evaluation serves all three (NaN = empty).
    points: [(f64, ProfilePoint); 2],
    /// The rail irregularities of the last evaluation, `(s bits, sample)`:
    /// residual, Jacobian and gamma are evaluated at the same `s`, so one
    /// track lookup serves all three (None = empty).
    irregularity: Option<(u64, RailIrregularitySample)>,
    /// Whether the left and right wheels are on their rails (rows C2, C4 active).
    on_rail: [bool; 2],
    /// The dependent coordinates of the active rows (first `n_dep`).
    dep_now: [LocalCoord; 4],
    n_dep: usize,
    lift: LiftSettings,
}

impl KecConstraint {
    /// The KEC contact of `wheelset` (a body) with the profiles of `ws`.
    /// `y0` (m) is the initial lateral displacement used to guess the extras.
    pub fn new(
        name: impl Into<String>,
        wheelset: BodyHandle,
        ws: Arc<KecWheelset>,
        y0: f64,
    ) -> Self {
        let mut initial = ws.initial_guess(y0);
        // A failed guess is harmless: the engine's Newton starts from it anyway.
        let _ = ws.solve_in_place(
            y0,
            &RailIrregularity::default(),
            &mut initial,
            &crate::NewtonOptions::default(),
        );
        Self {
            name: name.into(),
            bodies: [wheelset],
            dep: DEP_BOTH,
            ws,
            rail_level: 0.0,
            initial,
            points: [(f64::NAN, EMPTY_POINT); 2],
            irregularity: None,
            on_rail: [true; 2],
            dep_now: DEP_BOTH,
            n_dep: 4,
            lift: LiftSettings::default(),
        }
    }

    /// Uses `lift` for the wheels' lift-off and landing.
    pub fn with_lift(mut self, lift: LiftSettings) -> Self {
        self.lift = lift;
        self
    }

    /// The lift-off and landing settings.
    pub fn lift(&self) -> &LiftSettings {
        &self.lift
    }

    /// Whether the `side` wheel is on its rail (its vertical row of Eq. 9 active).
    pub fn on_rail(&self, side: Side) -> bool {
        self.on_rail[side_index(side)]
    }

    /// The profile points at `x.s_left`, `x.s_right`, evaluated only when
    /// `s^k` changed (bit-for-bit) since the last call.
    fn profile_points(&mut self, x: &KecState) -> (ProfilePoint, ProfilePoint) {
        if self.points[0].0.to_bits() != x.s_left.to_bits()
            || self.points[1].0.to_bits() != x.s_right.to_bits()
        {
            // Through the wheelset's shared cache, which the creep force's
            // Eq. 11 split then finds at the same converged s^k.
            let (pl, pr) = self.ws.profile_points_cached(x.s_left, x.s_right);
            self.points = [(x.s_left, pl), (x.s_right, pr)];
        }
        (self.points[0].1, self.points[1].1)
    }

    /// The track's rail irregularities at `s` (m), looked up only when `s`
    /// changed (bit-for-bit) since the last call (one constraint belongs to
    /// one system and so to one track).
    fn irregularity_at(&mut self, ctx: &ConstraintContext, s: f64) -> RailIrregularitySample {
        match self.irregularity {
            Some((bits, sample)) if bits == s.to_bits() => sample,
            _ => {
                let sample = ctx.track.irregularities().at(s);
                self.irregularity = Some((s.to_bits(), sample));
                sample
            }
        }
    }

    /// The wheelset's profiles.
    pub fn wheelset(&self) -> &Arc<KecWheelset> {
        &self.ws
    }

    /// Body z (m, track frame) of a KEC state: `r0 + zbar + rail_level`.
    pub fn body_z(&self, x: &KecState) -> f64 {
        self.ws.r0() + x.zbar + self.rail_level
    }

    /// The KEC state (zbar, roll, s^lk, s^rk) in a local coordinate vector.
    pub fn state(&self, q: &[f64]) -> KecState {
        KecState {
            zbar: q[Z] - self.ws.r0() - self.rail_level,
            roll: q[ROLL],
            s_left: q[SL],
            s_right: q[SR],
        }
    }
}

impl Constraint for KecConstraint {
    fn name(&self) -> &str {
        &self.name
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn num_equations(&self) -> usize {
        4
    }
    fn num_extras(&self) -> usize {
        2
    }
    fn initial_extras(&self, out: &mut [f64]) {
        out[0] = self.initial.s_left;
        out[1] = self.initial.s_right;
    }
    fn extra_names(&self) -> Vec<(String, String)> {
        vec![("s_lk".into(), "m".into()), ("s_rk".into(), "m".into())]
    }
    fn dependent(&self) -> &[LocalCoord] {
        &self.dep_now[..self.n_dep]
    }
    fn unilateral_rows(&self) -> &[usize] {
        &LIFT_ROWS
    }
    fn is_row_active(&self, row: usize) -> bool {
        match row {
            1 => self.on_rail[0],
            3 => self.on_rail[1],
            _ => true,
        }
    }
    fn set_row_active(&mut self, row: usize, active: bool) {
        match row {
            1 => self.on_rail[0] = active,
            3 => self.on_rail[1] = active,
            _ => return,
        }
        let (dep, n): (&[LocalCoord], usize) = match self.on_rail {
            [true, true] => (&self.dep, 4),
            [true, false] | [false, true] => (&DEP_ONE, 3),
            [false, false] => (&DEP_ONE[..2], 2),
        };
        self.dep_now[..n].copy_from_slice(dep);
        self.n_dep = n;
    }
    fn unilateral_law(&self, _row: usize) -> UnilateralLaw {
        UnilateralLaw {
            release_tension: self.lift.release_tension,
            restitution: self.lift.restitution,
            min_rebound_speed: self.lift.min_rebound_speed,
        }
    }
    fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]) {
        let irr = irregularity(&self.irregularity_at(ctx, ctx.q[S]));
        let mut r = [0.0; 4];
        let x = self.state(ctx.q);
        let (pl, pr) = self.profile_points(&x);
        self.ws
            .residual_at_points_in_place(ctx.q[Y], &x, &irr, &pl, &pr, &mut r);
        c[..4].copy_from_slice(&r);
    }
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
        let irr = self.irregularity_at(ctx, ctx.q[S]);
        let mut j4 = nalgebra::Matrix4::zeros();
        let x = self.state(ctx.q);
        let (pl, pr) = self.profile_points(&x);
        self.ws.jacobian_at_points_in_place(&x, &pl, &pr, &mut j4);
        jac[..32].fill(0.0);
        let m = 4;
        for i in 0..4 {
            jac[i + S * m] = -irr.d_ds[i];
            jac[i + Z * m] = j4[(i, 0)];
            jac[i + ROLL * m] = j4[(i, 1)];
            jac[i + SL * m] = j4[(i, 2)];
            jac[i + SR * m] = j4[(i, 3)];
        }
        jac[Y * m] = 1.0;
        jac[2 + Y * m] = 1.0;
    }
    fn gamma_in_place(
        &mut self,
        ctx: &ConstraintContext,
        _scratch: &mut ConstraintScratch,
        gamma: &mut [f64],
    ) {
        let irr = self.irregularity_at(ctx, ctx.q[S]);
        let x = self.state(ctx.q);
        let xd = KecState {
            zbar: ctx.qdot[Z],
            roll: ctx.qdot[ROLL],
            s_left: ctx.qdot[SL],
            s_right: ctx.qdot[SR],
        };
        let mut quad = [0.0; 4];
        let (pl, pr) = self.profile_points(&x);
        self.ws
            .quadratic_velocity_terms_at_points_in_place(&x, &xd, &pl, &pr, &mut quad);
        let sd2 = ctx.qdot[S] * ctx.qdot[S];
        for i in 0..4 {
            // C contains -irregularity(s): its second derivative adds -irr'' sdot^2.
            gamma[i] = -quad[i] + irr.d2_ds2[i] * sd2;
        }
    }
}

/// The creep forces of one wheel contact point (for outputs and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCreep {
    /// The real point (wheelset-intermediate frame).
    pub point: RealPoint,
    /// Normal force, N.
    pub normal_force: f64,
    /// Creepages.
    pub creepages: Creepages,
    /// Forces on the wheel, patch axes.
    pub forces: TangentialForces,
    /// Contact frame, global axes.
    pub frame: ContactFrame,
    /// Offset of the point from the wheelset centre, global axes, m.
    pub arm: Vector3<f64>,
}

/// Everything [`KecCreepForce`] computes for one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KecContactState {
    /// The KEC state.
    pub kec: KecState,
    /// Normal forces (Eq. 11/12) and moment error.
    pub normal: KecNormalForces,
    /// The constraint's multipliers of Eq. 9 (rows C1..C4) the state was
    /// evaluated with (the previous accepted step's, paper Sect. 6; zeros
    /// before the first step). The constraint applies `-lambda[0]`,
    /// `-lambda[1]` to the left wheel (track y, z, N) and `-lambda[2]`,
    /// `-lambda[3]` to the right wheel.
    pub multipliers: [f64; 4],
    /// Left wheel: tread point, flange point (None outside a two-point zone).
    pub left: [Option<PointCreep>; 2],
    /// Right wheel: tread point, flange point.
    pub right: [Option<PointCreep>; 2],
}

/// Polach creep forces at the real contact points of a KEC wheelset.
#[derive(Debug)]
pub struct KecCreepForce {
    name: String,
    bodies: [BodyHandle; 1],
    ws: Arc<KecWheelset>,
    constraint: ConstraintHandle,
    /// The patch pipeline (curvature floor, Hertz, Polach) of the settings.
    law: PatchLaw,
    /// How a two-point zone's normal force is shared between tread and
    /// flange (default: the paper's Eq. 11/12).
    split: TwoPointSplit,
    /// Height of the knife-edge (rail-top) plane above the track frame origin, m
    /// (must equal the constraint's).
    pub rail_level: f64,
    checked: bool,
    /// Hertz shape and Kalker coefficients of the last evaluation of each
    /// real point (`[side][tread, flange]`), reused while the point stays
    /// within [`SHAPE_CACHE_TOLERANCE`] on both profiles: the shape depends
    /// only on the profile curvatures there, so within one step (where the
    /// normal force is the previous step's, paper Sect. 6) it is solved once.
    /// Kept with the normal forces of the last RHS evaluation, written in
    /// place there, and boxed: the RHS path takes the box out for the call
    /// (a pointer move, not a copy of the structs) and reads the shapes by
    /// reference. Allocated at construction.
    scratch: Option<Box<RhsScratch>>,
}

/// The Hertz shapes kept per real point, `[side][tread, flange]`.
type ShapeCache = [[Option<CachedShape>; 2]; 2];

/// What [`KecCreepForce`]'s RHS evaluation keeps between calls.
#[derive(Debug, Clone, Copy)]
struct RhsScratch {
    /// The shape of each real point (see [`KecCreepForce`]'s `scratch`).
    shapes: ShapeCache,
    /// The normal forces of the last evaluation (overwritten by each).
    normal: KecNormalForces,
}

/// Where [`KecCreepForce`]'s contact evaluation hands the creep of each
/// real point as it is computed.
trait PointSink {
    /// The creep `pc` of wheel `side` (0 left, 1 right) at point `slot` (0
    /// tread, 1 flange).
    fn point(&mut self, side: usize, slot: usize, pc: &PointCreep);
}

/// The RHS path's sink: adds each point's creep force and spin moment to
/// the wheelset's wrench (inlined into the evaluation, so the fields of
/// [`PointCreep`] it does not read are never stored).
struct WrenchSink<'a> {
    out: &'a mut BodyWrenches,
    body: BodyHandle,
}

impl PointSink for WrenchSink<'_> {
    #[inline(always)]
    fn point(&mut self, _side: usize, _slot: usize, pc: &PointCreep) {
        let (f, m) = pc.forces.to_common_frame(&pc.frame);
        self.out.add_force_at_offset(self.body, &pc.arm, &f);
        self.out.add_torque(self.body, &m);
    }
}

/// [`KecCreepForce::evaluate`]'s sink: collects the points,
/// `[side][slot]`.
struct CollectSink([[Option<PointCreep>; 2]; 2]);

impl PointSink for CollectSink {
    fn point(&mut self, side: usize, slot: usize, pc: &PointCreep) {
        self.0[side][slot] = Some(*pc);
    }
}

/// Default tension of a wheel's vertical reaction (the KEC multipliers of
/// its vertical row) at which the wheel's constraint rows are released
/// ([`LiftSettings::release_tension`]), N. Unilateral contact cannot pull;
/// the small tolerance is a hysteresis against releasing a freshly landed
/// wheel on round-off.
pub const LIFT_OFF_FORCE: f64 = 500.0;

/// Largest move of a real contact point (on wheel and rail, m) over which a
/// cached Hertz shape is reused. 0.1 um: the curvature changes by far less
/// than the tabulation error of the profiles over that distance.
pub const SHAPE_CACHE_TOLERANCE: f64 = 1e-7;

#[derive(Debug, Clone, Copy)]
struct CachedShape {
    wheel_y: f64,
    rail_y: f64,
    shape: PatchShape,
}

impl KecCreepForce {
    /// Creep forces on `wheelset` for the KEC `constraint` (its extras
    /// s^lk, s^rk and its reactions are read through the engine's
    /// [`ForceContext`]), with the paper's two-point split
    /// ([`Self::with_split`] for another).
    pub fn new(
        name: impl Into<String>,
        wheelset: BodyHandle,
        ws: Arc<KecWheelset>,
        constraint: ConstraintHandle,
        settings: CreepSettings,
    ) -> Self {
        Self {
            name: name.into(),
            bodies: [wheelset],
            ws,
            constraint,
            law: PatchLaw::new(settings),
            split: TwoPointSplit::Paper,
            rail_level: 0.0,
            checked: false,
            scratch: Some(Box::new(RhsScratch {
                shapes: [[None; 2]; 2],
                normal: KecNormalForces::empty(),
            })),
        }
    }

    /// Uses `split` to share a two-point zone's normal force between tread
    /// and flange (a `[contact] split` scenario field).
    pub fn with_split(mut self, split: TwoPointSplit) -> Self {
        self.split = split;
        self
    }

    /// The material and creep-law settings.
    pub fn settings(&self) -> &CreepSettings {
        self.law.settings()
    }

    /// The KEC state (zbar, roll, s^lk, s^rk) this element reads from `ctx`.
    #[inline]
    fn kec_state(&self, ctx: &ForceContext) -> KecState {
        let q = ctx.body_q(self.bodies[0]);
        let extras = ctx.extras(self.constraint);
        KecState {
            zbar: q[Z] - self.ws.r0() - self.rail_level,
            roll: q[ROLL],
            s_left: extras[0],
            s_right: extras[1],
        }
    }

    /// Eq. 9 residual at the coordinates this element reads: a constraint
    /// handle of another wheelset or a wrong `rail_level` shows as a residual
    /// far above the constraint tolerance.
    fn consistency_residual(&self, ctx: &ForceContext) -> f64 {
        let q = ctx.body_q(self.bodies[0]);
        let x = self.kec_state(ctx);
        let irr = irregularity(&ctx.track().irregularities().at(q[S]));
        let mut r = [0.0; 4];
        self.ws.residual_in_place(q[Y], &x, &irr, &mut r);
        (0..4)
            .filter(|&i| ctx.row_active(self.constraint, i))
            .fold(0.0f64, |m, i| m.max(r[i].abs()))
    }

    /// Whether the left and right wheels are on their rails (the
    /// constraint's vertical rows active) in `ctx`.
    fn on_rail(&self, ctx: &ForceContext) -> [bool; 2] {
        LIFT_ROWS.map(|row| ctx.row_active(self.constraint, row))
    }

    /// The vertical gaps of the left and right wheels above their knife
    /// edges (rows C2, C4 of Eq. 9 at the state of `ctx`; 0 up to the
    /// constraint tolerance while on the rail), m.
    pub fn lift_heights(&self, ctx: &ForceContext) -> [f64; 2] {
        let q = ctx.body_q(self.bodies[0]);
        let x = self.kec_state(ctx);
        let irr = irregularity(&ctx.track().irregularities().at(q[S]));
        let (pl, pr) = self.ws.profile_points_cached(x.s_left, x.s_right);
        let mut r = [0.0; 4];
        self.ws
            .residual_at_points_in_place(q[Y], &x, &irr, &pl, &pr, &mut r);
        LIFT_ROWS.map(|row| r[row])
    }

    /// The creep of the real point `p` carrying `normal_force`, handed to
    /// `sink` as point `(side, slot)` (constructed in place, not moved out
    /// of a `Result`).
    #[allow(clippy::too_many_arguments)]
    fn point_creep(
        &self,
        kin: &BodyKinematics,
        p: &RealPoint,
        normal_force: f64,
        cache: &mut Option<CachedShape>,
        sink: &mut impl PointSink,
        side: usize,
        slot: usize,
    ) -> Result<(), KecError> {
        // A_t Rz(yaw) Rx(roll), from the engine's kinematics (no trigonometry here).
        let a_i = &kin.rotation_without_pitch;
        let arm = a_i * Vector3::new(0.0, p.position.x, p.position.y);
        let n = a_i * Vector3::new(0.0, p.normal.x, p.normal.y);
        let rolling = a_i * Vector3::x();
        let frame =
            ContactFrame::from_normal_and_rolling(&n, &rolling).map_err(|e| KecError::Source {
                y_m: p.y,
                reason: e.to_string(),
            })?;
        let v = kin.velocity + kin.omega.cross(&arm);
        let speed = kin
            .velocity_track
            .x
            .abs()
            .max(self.law.settings().min_speed);
        let creepages = Creepages::from_relative_motion_unchecked(&v, &kin.omega, &frame, speed);
        let forces = if normal_force > 0.0 {
            let shape = match cache {
                Some(c)
                    if (c.wheel_y - p.wheel_y).abs() <= SHAPE_CACHE_TOLERANCE
                        && (c.rail_y - p.rail_y).abs() <= SHAPE_CACHE_TOLERANCE =>
                {
                    &c.shape
                }
                _ => {
                    // The curvatures (and their contact angle) only feed the
                    // Hertz shape: computed on a cache miss only.
                    let curv = p.principal_curvatures();
                    let shape = self.law.shape_of(&curv).map_err(|e| KecError::Source {
                        y_m: p.y,
                        reason: e.to_string(),
                    })?;
                    &cache
                        .insert(CachedShape {
                            wheel_y: p.wheel_y,
                            rail_y: p.rail_y,
                            shape,
                        })
                        .shape
                }
            };
            self.law.forces(shape, normal_force, creepages, speed).1
        } else {
            TangentialForces::default()
        };
        sink.point(
            side,
            slot,
            &PointCreep {
                point: *p,
                normal_force,
                creepages,
                forces,
                frame,
                arm,
            },
        );
        Ok(())
    }

    /// The full contact evaluation for the state in `ctx` (no side effects).
    pub fn evaluate(&self, ctx: &ForceContext) -> Result<KecContactState, KecError> {
        let mut out = CollectSink([[None; 2]; 2]);
        let mut normal = KecNormalForces::empty();
        // A copy of the shape cache: an evaluation for outputs (or a test)
        // reads the shapes the dynamics kept but leaves them as they are, so
        // the output interval does not change the forces.
        let mut cache = self.scratch.as_ref().map_or([[None; 2]; 2], |s| s.shapes);
        let kec = self.kec_state(ctx);
        let multipliers = self.evaluate_with(ctx, kec, &mut cache, &mut normal, &mut out)?;
        Ok(KecContactState {
            kec,
            normal,
            multipliers,
            left: out.0[0],
            right: out.0[1],
        })
    }

    /// The contact evaluation with each real point's creep handed to
    /// `sink` ([`PointSink::point`]) as it is computed, instead of
    /// collected: the RHS path adds the wrenches directly without copying a
    /// [`KecContactState`]. `kec` is the
    /// KEC state of `ctx` ([`Self::kec_state`], which the caller has read
    /// already); returns the multipliers the normal forces were taken from.
    fn evaluate_with(
        &self,
        ctx: &ForceContext,
        kec: KecState,
        shape_cache: &mut ShapeCache,
        normal: &mut KecNormalForces,
        sink: &mut impl PointSink,
    ) -> Result<[f64; 4], KecError> {
        let b = self.bodies[0];
        let lambda = ctx.reactions(self.constraint);
        let mut multipliers = [0.0; 4];
        let mut reaction = WheelsetReaction::default();
        if lambda.len() == 4 {
            multipliers.copy_from_slice(lambda);
            let (pl, pr) = self.ws.profile_points_cached(kec.s_left, kec.s_right);
            // -C_q^T lambda, y, z and roll columns of Eq. 9.
            reaction = WheelsetReaction::from_multipliers(
                &multipliers,
                &kec,
                pl.f,
                pr.f,
                self.ws.r0(),
                self.ws.lateral_datum(),
            );
        }
        self.ws.normal_forces_on_rails_into(
            &kec,
            &reaction,
            self.split,
            self.on_rail(ctx),
            normal,
        )?;
        let kin = ctx.kinematics(b);
        for (k, w) in [&normal.left, &normal.right].into_iter().enumerate() {
            let [tread, flange] = &mut shape_cache[k];
            self.point_creep(kin, &w.tread_point, w.tread, tread, sink, k, 0)?;
            if w.two_point {
                self.point_creep(kin, &w.flange_point, w.flange, flange, sink, k, 1)?;
            }
        }
        Ok(multipliers)
    }
}

impl ForceElement for KecCreepForce {
    engine::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        if !self.checked {
            self.law
                .settings()
                .validate()
                .map_err(|e| EngineError::ForceElement {
                    time: ctx.t(),
                    element: self.name.clone(),
                    reason: e.to_string(),
                    recoverable: false,
                })?;
            let r = self.consistency_residual(ctx);
            if r.is_nan() || r >= 1e-6 {
                return Err(EngineError::ForceElement {
                    time: ctx.t(),
                    element: self.name.clone(),
                    reason: format!(
                        "the wheelset's coordinates and the constraint's s^lk, s^rk do not satisfy the KEC \
                         constraint (Eq. 9 residual {r:e} m): a constraint of another wheelset, or a rail_level \
                         other than the constraint's?"
                    ),
                    recoverable: false,
                });
            }
            self.checked = true;
        }
        let b = self.bodies[0];
        let kec = self.kec_state(ctx);
        for (side, s) in [(Side::Left, kec.s_left), (Side::Right, kec.s_right)] {
            let (lo, hi) = self.ws.profile(side).s_range();
            if !(lo..=hi).contains(&s) {
                let q = ctx.body_q(b);
                return Err(EngineError::ForceElement {
                    time: ctx.t(),
                    element: self.name.clone(),
                    reason: format!(
                        "derailment at s = {:.2} m (y = {:.1} mm, z = {:+.1} mm above the constraint's datum, \
                         roll = {:.1} mrad): the {side} wheel's contact parameter s^k = {:.2} mm left its \
                         equivalent profile [{:.2}, {:.2}] mm (the contact table's lateral range): the \
                         flange has climbed past the tabulated flank",
                        q[S],
                        q[Y] * 1e3,
                        (q[Z] - self.ws.r0() - self.rail_level) * 1e3,
                        q[ROLL] * 1e3,
                        s * 1e3,
                        lo * 1e3,
                        hi * 1e3
                    ),
                    recoverable: false,
                });
            }
        }
        // The wrenches go straight into `out` (a lifted wheel has no normal
        // force and so no creep force; the engine releases and re-attaches
        // the constraint's rows, see `LiftSettings`).
        let mut scratch = self.scratch.take().unwrap_or_else(|| {
            Box::new(RhsScratch {
                shapes: [[None; 2]; 2],
                normal: KecNormalForces::empty(),
            })
        });
        let RhsScratch { shapes, normal } = &mut *scratch;
        let mut sink = WrenchSink { out, body: b };
        let r = if ctx.for_output() {
            // An evaluation for outputs reads the shapes the dynamics kept
            // and leaves them as they are (a copy): the cache is reused
            // within a tolerance, so updating it there would let the output
            // interval change the later forces.
            let mut copy = *shapes;
            self.evaluate_with(ctx, kec, &mut copy, normal, &mut sink)
        } else {
            self.evaluate_with(ctx, kec, shapes, normal, &mut sink)
        };
        self.scratch = Some(scratch);
        r.map_err(|e| EngineError::ForceElement {
            time: ctx.t(),
            element: self.name.clone(),
            recoverable: e.is_recoverable(),
            reason: e.to_string(),
        })?;
        Ok(())
    }
    /// Per wheel (`left.`/`right.`): `fn` resultant F^n, `tread_fn` and
    /// `flange_fn` (N): the paper's Eq. 11/12 point forces (the forces that
    /// feed the creep law) classed by each point's contact angle as the
    /// elastic contact classes its patches, tread below 15 deg and flange
    /// (root and flank) from 15 deg
    /// ([`crate::forces::WheelNormalForces::tread_flange_by_angle`]: both Eq. 12 points of
    /// the 0.23 mm S1002/UIC60 tread jump are tread; a single point on the
    /// root is flange); `eq12_tread_fn`, `eq12_flange_fn` the paper's F^t,
    /// F^f themselves (Eq. 12 in a two-point zone, F^n as F^t in single-point
    /// contact; what the paper's Table 4 and Sect. 7.2 compare); `fx`, `fy` the creep force sum in the track frame (longitudinal,
    /// lateral positive left, N); `wheel_y`, `flange_wheel_y` the real wheel
    /// coordinates of the tread and flange points (m); `qy`, `qz` the lateral
    /// (toward the track centre) and vertical sums of the Eq. 11/12
    /// real-point normal forces plus creep (N; an estimate from the real
    /// contact geometry, not the applied force in a two-point zone, see
    /// [`crate::forces`]); `y`, `q` the total force the dynamics apply to
    /// the wheel, track frame (lateral positive left, vertical positive up,
    /// N): the constraint's own reaction (`-lambda` of the wheel's two rows
    /// of Eq. 9) plus the creep forces; `y_over_q` the derailment quotient
    /// Y/Q of these applied forces with Y toward the track centre (to
    /// compare with Nadal's limit); `tgamma` the wear number sum
    /// |Fx cx + Fy cy| over the points (N); `lift` the wheel's height above
    /// its knife edge (the gap of its vertical row of Eq. 9, m: 0 on the
    /// rail, positive while lifted) and `on_rail` 1 while the wheel's
    /// constraint rows are attached, 0 while released. Per wheelset: `track_shifting`
    /// the sum of `y` of both wheels (N, positive left: the lateral force of
    /// the rails on the wheelset), `lateral_error` the lateral sum of the
    /// real-point normal forces minus the constraint's lateral reaction (N,
    /// see [`crate::forces`]) and `moment_error` (dimensionless).
    ///
    /// The reactions are those of the previous accepted step (paper Sect. 6,
    /// [`ForceContext::reactions`]), as for the creep forces.
    fn output_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for side in [Side::Left, Side::Right] {
            for (n, u) in OUTPUT_FIELDS {
                v.push(OutputName::new(format!("{side}.{n}"), u));
            }
        }
        v.push(OutputName::new("track_shifting", "N"));
        v.push(OutputName::new("lateral_error", "N"));
        v.push(OutputName::new("moment_error", "1"));
        v
    }
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let Ok(st) = self.evaluate(ctx) else {
            out.fill(f64::NAN);
            return;
        };
        let at = ctx.kinematics(self.bodies[0]).track_rotation;
        let n = OUTPUT_FIELDS.len();
        let lift = self.lift_heights(ctx);
        let on_rail = self.on_rail(ctx);
        let mut shifting = 0.0;
        for (k, (w, pts)) in [(&st.normal.left, &st.left), (&st.normal.right, &st.right)]
            .into_iter()
            .enumerate()
        {
            let mut f_track = Vector3::zeros();
            let mut total_track = Vector3::zeros();
            let mut tgamma = 0.0;
            for pc in pts.iter().flatten() {
                let (f, _) = pc.forces.to_common_frame(&pc.frame);
                f_track += at.transpose() * f;
                total_track += at.transpose() * (f + pc.frame.normal * pc.normal_force);
                tgamma += (pc.forces.fx * pc.creepages.longitudinal
                    + pc.forces.fy * pc.creepages.lateral)
                    .abs();
            }
            let (fx, fy) = (f_track.x, f_track.y);
            // Y toward the track centre (the flange-climbing direction of the
            // wheel's force on the rail is the opposite), Q vertical.
            let inward = if k == 0 { -1.0 } else { 1.0 };
            let (qy, qz) = (inward * total_track.y, total_track.z);
            // Applied: the constraint's reaction on this wheel (its rows of
            // Eq. 9 have unit y and z derivatives) plus the creep forces.
            let y = -st.multipliers[2 * k] + f_track.y;
            let q = -st.multipliers[2 * k + 1] + f_track.z;
            shifting += y;
            let (tread_fn, flange_fn) = w.tread_flange_by_angle();
            let o = &mut out[n * k..n * k + n];
            o.copy_from_slice(&[
                w.resultant,
                tread_fn,
                flange_fn,
                w.tread,
                w.flange,
                fx,
                fy,
                w.tread_point.wheel_y,
                w.flange_point.wheel_y,
                qy,
                qz,
                y,
                q,
                if q > 0.0 { inward * y / q } else { f64::NAN },
                tgamma,
                lift[k],
                if on_rail[k] { 1.0 } else { 0.0 },
            ]);
        }
        out[2 * n] = shifting;
        out[2 * n + 1] = st.normal.lateral_error();
        out[2 * n + 2] = st.normal.moment_error();
    }
}

/// Per-wheel outputs of [`KecCreepForce`] (names and units; the same names
/// as `contact-elastic`'s, so runs compare column by column).
const OUTPUT_FIELDS: [(&str, &str); 17] = [
    ("fn", "N"),
    ("tread_fn", "N"),
    ("flange_fn", "N"),
    ("eq12_tread_fn", "N"),
    ("eq12_flange_fn", "N"),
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
    ("lift", "m"),
    ("on_rail", "1"),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::ConeOnKnifeEdge;
    use crate::{EquivalentProfile, EquivalentProfileOptions, JumpSearch, KinematicTable};
    use engine::ConstraintContext;
    use wheel_rail::track::Track;

    fn wheelset() -> Arc<KecWheelset> {
        let cone = ConeOnKnifeEdge {
            conicity: 0.05,
            r0: 0.46,
            lateral_datum: 0.75,
        };
        let table =
            KinematicTable::from_source(&cone, -12e-3, 12e-3, 241, JumpSearch::default()).unwrap();
        let o = EquivalentProfileOptions::default();
        Arc::new(
            KecWheelset::new(
                EquivalentProfile::build(&table, Side::Left, &o).unwrap(),
                EquivalentProfile::build(&table, Side::Right, &o).unwrap(),
            )
            .unwrap(),
        )
    }

    /// The cached profile points give bit-identical residuals and Jacobians
    /// to the uncached `KecWheelset` methods, whatever the order of states.
    #[test]
    fn profile_point_cache_matches_uncached_evaluation() {
        let ws = wheelset();
        let track = Track::straight();
        let mut c = KecConstraint::new("kec", BodyHandle(0), ws.clone(), 1e-3);
        let qd = [10.0, 0.05, 0.01, 0.02, 21.0, 0.03, -0.06, -0.04];
        let states = [
            [0.0, 1.2e-3, 0.46 + 1e-4, 2e-4, 0.3, 0.01, -2.1e-3, -1.9e-3],
            [0.0, 1.2e-3, 0.46 + 1e-4, 2e-4, 0.3, 0.01, -2.1e-3, -3.0e-3],
            [0.0, 1.2e-3, 0.46 + 1e-4, 2e-4, 0.3, 0.01, 4.0e-3, -3.0e-3],
            [0.0, 1.2e-3, 0.46 + 1e-4, 2e-4, 0.3, 0.01, -2.1e-3, -1.9e-3],
        ];
        for q in states.iter().chain(states.iter().rev()) {
            let ctx = ConstraintContext {
                t: 0.0,
                q,
                qdot: &qd,
                track: &track,
            };
            let x = c.state(q);
            let mut r = [0.0; 4];
            c.residual_in_place(&ctx, &mut r);
            assert_eq!(r, ws.residual(q[Y], &x, &RailIrregularity::default()));
            let mut jac = [0.0; 32];
            c.jacobian_in_place(&ctx, &mut jac);
            let mut j4 = nalgebra::Matrix4::zeros();
            ws.jacobian_in_place(&x, &mut j4);
            for i in 0..4 {
                assert_eq!(jac[i + Z * 4], j4[(i, 0)]);
                assert_eq!(jac[i + ROLL * 4], j4[(i, 1)]);
                assert_eq!(jac[i + SL * 4], j4[(i, 2)]);
                assert_eq!(jac[i + SR * 4], j4[(i, 3)]);
            }
        }
    }

    /// The cached irregularity lookup gives the residual, Jacobian and gamma
    /// of a fresh lookup at every `s`, in any order of evaluations.
    #[test]
    fn irregularity_cache_matches_fresh_lookups() {
        let ws = wheelset();
        let grid: Vec<f64> = (0..21).map(|i| i as f64).collect();
        let wave: Vec<f64> = grid.iter().map(|s| 1e-3 * (0.7 * s).sin()).collect();
        let irr = wheel_rail::irregularity::RailIrregularities::from_table(
            &grid,
            [Some(&wave), Some(&wave), None, Some(&wave)],
        )
        .unwrap();
        let mut track = Track::straight();
        track.set_irregularities(irr);
        let mut c = KecConstraint::new("kec", BodyHandle(0), ws.clone(), 1e-3);
        let mut fresh = KecConstraint::new("kec", BodyHandle(0), ws, 1e-3);
        let qd = [10.0, 0.05, 0.01, 0.02, 21.0, 0.03, -0.06, -0.04];
        for s in [3.2, 3.2, 7.9, 3.2, 11.05, 11.05] {
            let q = [s, 1.2e-3, 0.46 + 1e-4, 2e-4, 0.3, 0.01, -2.1e-3, -1.9e-3];
            let ctx = ConstraintContext {
                t: 0.0,
                q: &q,
                qdot: &qd,
                track: &track,
            };
            fresh.irregularity = None;
            let (mut r, mut rf) = ([0.0; 4], [0.0; 4]);
            c.residual_in_place(&ctx, &mut r);
            fresh.residual_in_place(&ctx, &mut rf);
            assert_eq!(r, rf);
            fresh.irregularity = None;
            let (mut j, mut jf) = ([0.0; 32], [0.0; 32]);
            c.jacobian_in_place(&ctx, &mut j);
            fresh.jacobian_in_place(&ctx, &mut jf);
            assert_eq!(j, jf);
            assert_ne!(j[0], 0.0, "the irregularity's slope enters the s column");
            fresh.irregularity = None;
            let mut scratch = ConstraintScratch::default();
            let (mut g, mut gf) = ([0.0; 4], [0.0; 4]);
            c.gamma_in_place(&ctx, &mut scratch, &mut g);
            fresh.gamma_in_place(&ctx, &mut scratch, &mut gf);
            assert_eq!(g, gf);
        }
    }

    /// The wheelset's shared point cache returns exactly `eval` for any
    /// sequence of `s^k`, through hits, misses and round-robin eviction
    /// (more distinct values than entries), for two interleaved users.
    #[test]
    fn shared_point_cache_is_exact_through_eviction() {
        let ws = wheelset();
        let (c, _) = ws.left().s_range();
        let values: Vec<f64> = (0..11).map(|i| c + 1e-3 * (i % 7) as f64).collect();
        for (i, &sl) in values.iter().enumerate() {
            let sr = values[(3 * i + 1) % values.len()] + 1e-4;
            for _ in 0..2 {
                let (pl, pr) = ws.profile_points_cached(sl, sr);
                assert_eq!(pl, ws.left().eval(sl));
                assert_eq!(pr, ws.right().eval(sr));
            }
        }
    }
}
