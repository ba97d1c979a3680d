//! Force elements: everything that acts on bodies through forces and torques
//! (gravity, point forces, bushings; creep forces and elastic contact in other
//! crates). Force elements couple bodies only through forces, so they never
//! enlarge a constraint cluster; their [`ForceElement::bodies`] gives the
//! Jacobian sparsity.

use nalgebra::{Matrix3, Vector3};
use wheel_rail::track::Track;

use crate::body::{BodyHandle, BodyKinematics, Coord, RigidBody, body_coords};
use crate::constraint::ConstraintHandle;
use crate::error::EngineError;
use crate::suspension::{Attachment, BushingParameters, GeneralBushing};

/// Index of a force element in its [`crate::System`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ForceHandle(pub usize);

/// Name and unit of one scalar output of an element (for the time series).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputName {
    /// Column name (the system prefixes the element name).
    pub name: String,
    /// SI unit (`"N"`, `"m"`, ...).
    pub unit: String,
}

impl OutputName {
    /// A named output with unit.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
        }
    }
}

/// What a force element may read at one evaluation.
pub struct ForceContext<'a> {
    pub(crate) t: f64,
    pub(crate) q: &'a [f64],
    pub(crate) qdot: &'a [f64],
    pub(crate) bodies: &'a [RigidBody],
    pub(crate) kin: &'a [BodyKinematics],
    pub(crate) track: &'a Track,
    pub(crate) reactions: &'a [f64],
    pub(crate) reaction_offsets: &'a [usize],
    /// Whether each multiplier's equation is active (same layout as `reactions`).
    pub(crate) row_active: &'a [bool],
    pub(crate) extra_offsets: &'a [usize],
    /// The internal states of the element being evaluated (see
    /// [`ForceElement::num_states`]); empty for elements without any.
    pub(crate) states: &'a [f64],
    /// Whether this is an evaluation for outputs (see [`Self::for_output`]).
    pub(crate) for_output: bool,
}

impl<'a> ForceContext<'a> {
    /// Time, s.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Whether the state is evaluated for outputs (at an interpolated output
    /// time, an event or a restart) rather than for the integrator. Such an
    /// evaluation must leave no trace that later evaluations read: an
    /// element that keeps a history-dependent cache (one whose content
    /// changes what a later evaluation computes, like a cached Hertz shape
    /// reused within a tolerance) reads it without updating it here, so the
    /// output interval does not change the dynamics.
    pub fn for_output(&self) -> bool {
        self.for_output
    }
    /// Full coordinate vector (6 per body, then constraint extras).
    pub fn q(&self) -> &[f64] {
        self.q
    }
    /// Full velocity vector, same layout as [`Self::q`].
    pub fn qdot(&self) -> &[f64] {
        self.qdot
    }
    /// The six coordinates of a body.
    pub fn body_q(&self, b: BodyHandle) -> &[f64] {
        &self.q[body_coords(b.0)]
    }
    /// The six velocities of a body.
    pub fn body_qdot(&self, b: BodyHandle) -> &[f64] {
        &self.qdot[body_coords(b.0)]
    }
    /// The body's parameters.
    pub fn body(&self, b: BodyHandle) -> &RigidBody {
        &self.bodies[b.0]
    }
    /// The body's kinematic state (positions, rotations, velocities in global
    /// and track frame).
    pub fn kinematics(&self, b: BodyHandle) -> &BodyKinematics {
        &self.kin[b.0]
    }
    /// Global position of a body-fixed point (body frame offset from the centre of mass, m).
    pub fn point_position(&self, b: BodyHandle, local: &Vector3<f64>) -> Vector3<f64> {
        self.kin[b.0].point_position(local)
    }
    /// Global velocity of a body-fixed point, m/s.
    pub fn point_velocity(&self, b: BodyHandle, local: &Vector3<f64>) -> Vector3<f64> {
        self.kin[b.0].point_velocity(local)
    }
    /// The track.
    pub fn track(&self) -> &Track {
        self.track
    }
    /// The extra coordinates of a constraint (e.g. KEC surface parameters), current values.
    pub fn extras(&self, c: ConstraintHandle) -> &[f64] {
        &self.q[self.extra_offsets[c.0]..self.extra_offsets[c.0 + 1]]
    }
    /// Rates of the extra coordinates of a constraint.
    pub fn extras_dot(&self, c: ConstraintHandle) -> &[f64] {
        &self.qdot[self.extra_offsets[c.0]..self.extra_offsets[c.0 + 1]]
    }
    /// Lagrange multipliers of a constraint at the last accepted step (paper
    /// Sect. 6: reactions for creep forces come from the previous step). Units
    /// are those of the constraint's equations' duals (N for a position
    /// constraint in m).
    pub fn reactions(&self, c: ConstraintHandle) -> &[f64] {
        &self.reactions[self.reaction_offsets[c.0]..self.reaction_offsets[c.0 + 1]]
    }
    /// Whether equation `row` of constraint `c` is active (a released
    /// unilateral row, [`crate::Constraint::unilateral_rows`], is not; its
    /// multiplier is then 0).
    pub fn row_active(&self, c: ConstraintHandle, row: usize) -> bool {
        self.row_active[self.reaction_offsets[c.0] + row]
    }
    /// The current values of the evaluated element's own internal states
    /// ([`ForceElement::num_states`] of them, in the element's units).
    pub fn states(&self) -> &[f64] {
        self.states
    }
}

/// Per-body accumulated force (global, at the centre of mass) and torque
/// (global, about the centre of mass), N and N m, plus generalised forces
/// added directly to a body coordinate's equation, and the rates of the
/// evaluated element's internal states.
#[derive(Debug, Clone, Default)]
pub struct BodyWrenches {
    pub(crate) force: Vec<Vector3<f64>>,
    pub(crate) torque: Vec<Vector3<f64>>,
    pub(crate) generalized: Vec<[f64; 6]>,
    pub(crate) kin_rot: Vec<Matrix3<f64>>,
    /// Rates of all internal states of all elements.
    pub(crate) state_rates: Vec<f64>,
    /// The evaluated element's range in `state_rates`.
    pub(crate) state_range: std::ops::Range<usize>,
}

impl BodyWrenches {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            force: vec![Vector3::zeros(); n],
            torque: vec![Vector3::zeros(); n],
            generalized: vec![[0.0; 6]; n],
            kin_rot: vec![Matrix3::identity(); n],
            state_rates: Vec::new(),
            state_range: 0..0,
        }
    }
    pub(crate) fn clear(&mut self) {
        for f in &mut self.force {
            *f = Vector3::zeros();
        }
        for t in &mut self.torque {
            *t = Vector3::zeros();
        }
        for g in &mut self.generalized {
            *g = [0.0; 6];
        }
        self.state_rates.fill(0.0);
    }
    /// Adds a generalised force `value` directly to the equation of body
    /// coordinate `c` (N for `s`, `y`, `z`; N m for the angles): the
    /// virtual-work share of a force that does not act through the body's
    /// rigid-body point kinematics (e.g. an axle box that does not spin with
    /// its wheelset, [`crate::suspension::Anchor::AxleBox`]).
    pub fn add_generalized_force(&mut self, b: BodyHandle, c: Coord, value: f64) {
        self.generalized[b.0][c.index()] += value;
    }
    /// The rates (time derivatives) of the evaluated element's internal
    /// states, to be written by elements with [`ForceElement::num_states`] > 0
    /// (zero on entry).
    pub fn state_rates_mut(&mut self) -> &mut [f64] {
        &mut self.state_rates[self.state_range.clone()]
    }
    /// Adds a force (global, N) acting at the centre of mass.
    pub fn add_force(&mut self, b: BodyHandle, f: &Vector3<f64>) {
        self.force[b.0] += f;
    }
    /// Adds a torque (global, N m).
    pub fn add_torque(&mut self, b: BodyHandle, t: &Vector3<f64>) {
        self.torque[b.0] += t;
    }
    /// Adds a force `f` (global, N) acting at the body-fixed point `local`
    /// (body frame offset from the centre of mass, m).
    pub fn add_force_at_body_point(
        &mut self,
        b: BodyHandle,
        local: &Vector3<f64>,
        f: &Vector3<f64>,
    ) {
        let arm = self.kin_rot[b.0] * local;
        self.force[b.0] += f;
        self.torque[b.0] += arm.cross(f);
    }
    /// Adds a force `f` (global, N) at a point given by its offset `arm` from
    /// the centre of mass in global components (m).
    #[inline]
    pub fn add_force_at_offset(&mut self, b: BodyHandle, arm: &Vector3<f64>, f: &Vector3<f64>) {
        self.force[b.0] += f;
        self.torque[b.0] += arm.cross(f);
    }
    /// Total force on a body accumulated so far (global, N).
    pub fn force(&self, b: BodyHandle) -> Vector3<f64> {
        self.force[b.0]
    }
    /// Total torque on a body accumulated so far (global, N m).
    pub fn torque(&self, b: BodyHandle) -> Vector3<f64> {
        self.torque[b.0]
    }
}

/// A force element. Implementations must not allocate in
/// [`ForceElement::add_forces_in_place`]. [`crate::element_identity!`]
/// writes [`ForceElement::name`] and [`ForceElement::bodies`] (every element
/// of the workspace uses it).
pub trait ForceElement: Send {
    /// Name for outputs and errors.
    fn name(&self) -> &str;
    /// The bodies it acts on (its Jacobian coupling).
    fn bodies(&self) -> &[BodyHandle];
    /// Adds its forces and torques into `out`.
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult;
    /// Named counters of the work this element has done so far (e.g.
    /// `("contact_searches", n)`), read after a run for statistics
    /// (allocates; not for hot paths). Default: none.
    fn work_counters(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }
    /// Names and units of its scalar outputs (called at set-up).
    fn output_names(&self) -> Vec<OutputName> {
        Vec::new()
    }
    /// Writes its outputs (as many as [`Self::output_names`]) for the state in `ctx`.
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let _ = (ctx, out);
    }
    /// Elastic energy stored in the element at the state in `ctx`, J (for
    /// energy checks: the element's conservative forces are `-dV/dq`).
    /// Default: zero.
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        let _ = ctx;
        0.0
    }
    /// Number of first-order internal states the element owns (e.g. the
    /// deflection of the damper in a series spring-damper). The system
    /// integrates them with the body states (they follow the body velocities
    /// in the integrator's state vector) and includes them in the Jacobian;
    /// the element reads them with [`ForceContext::states`] and writes their
    /// rates with [`BodyWrenches::state_rates_mut`] in
    /// [`Self::add_forces_in_place`]. Default: none.
    fn num_states(&self) -> usize {
        0
    }
    /// Names and units of the internal states (as many as [`Self::num_states`]).
    fn state_names(&self) -> Vec<OutputName> {
        Vec::new()
    }
    /// The internal states at rest for the configuration in `ctx` (the
    /// quasi-static value, used at the start and during the static
    /// equilibrium). Default: zeros.
    fn initial_states_in_place(&self, ctx: &ForceContext, states: &mut [f64]) {
        let _ = ctx;
        states.fill(0.0);
    }
    /// Whether the element wants [`Self::step_accepted`] calls. The system
    /// asks once, when it is built; with no element answering `true` it does
    /// no work for the hook at all. Default: `false`.
    fn uses_step_accepted(&self) -> bool {
        false
    }
    /// Called once for every new accepted state of the run, with that
    /// state's context: after the initial state ([`crate::System::initial_state`]),
    /// after every step the integrator accepts (after its error test and any
    /// projection of the state), and when the accepted state is replaced
    /// ([`crate::System::accept_state`]: an integrator restart at a track
    /// joint or a unilateral switch). Never for the trial states of the
    /// integrator's Newton iteration, its finite-difference Jacobians or
    /// rejected steps, nor for output evaluations at interpolated times.
    ///
    /// `ctx` is exactly the accepted state (coordinates, velocities,
    /// kinematics, internal states at `ctx.t()`; reactions of that step). If
    /// the integrator's last evaluation was not exactly there (its final
    /// corrector iterate differs from the accepted state by the last Newton
    /// update), the system solves the dependent coordinates and velocities and
    /// updates the body kinematics at the accepted state for this call (no
    /// forces or accelerations; counted in
    /// [`crate::EngineStats::hook_evaluations`]).
    ///
    /// What it is for: state an element keeps between evaluations that must
    /// depend only on accepted states, e.g. the start of a contact search
    /// (warm start from the last accepted contact point), so that the forces
    /// of one step do not depend on the order of the trial evaluations within
    /// it. Called only if [`Self::uses_step_accepted`] is `true`. Must not
    /// allocate. Default: nothing.
    fn step_accepted(&mut self, ctx: &ForceContext) {
        let _ = ctx;
    }
}

/// What [`ForceElement::add_forces_in_place`] returns: nothing, or the
/// engine error that stops the evaluation (as `std::fmt::Result` for
/// `Display::fmt`).
pub type ForceResult = Result<(), EngineError>;

/// The identity items of a [`ForceElement`] impl, [`ForceElement::name`] and
/// [`ForceElement::bodies`], written once for every element:
///
/// - `element_identity!()` reads the element's own fields `name` (a
///   `String`) and `bodies` (a `Vec<BodyHandle>` or an array of them);
/// - `element_identity!(part)` asks the field `part` (anything with methods
///   `name(&self) -> &str` and `bodies(&self) -> &[BodyHandle]`, e.g. a
///   [`crate::Rod`] or a wrapped element) for both.
///
/// ```
/// use engine::{BodyHandle, BodyWrenches, ForceContext, ForceElement, ForceResult};
/// use nalgebra::Vector3;
///
/// /// A constant lateral push on one body.
/// struct Push {
///     name: String,
///     bodies: [BodyHandle; 1],
/// }
///
/// impl ForceElement for Push {
///     engine::element_identity!();
///     fn add_forces_in_place(&mut self, _: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
///         out.add_force(self.bodies[0], &Vector3::new(0.0, 100.0, 0.0));
///         Ok(())
///     }
/// }
///
/// let p = Push { name: "push".into(), bodies: [BodyHandle(0)] };
/// assert_eq!((p.name(), p.bodies()), ("push", &[BodyHandle(0)][..]));
/// ```
#[macro_export]
macro_rules! element_identity {
    () => {
        fn name(&self) -> &str {
            &self.name
        }
        fn bodies(&self) -> &[$crate::BodyHandle] {
            &self.bodies
        }
    };
    ($part:ident) => {
        fn name(&self) -> &str {
            self.$part.name()
        }
        fn bodies(&self) -> &[$crate::BodyHandle] {
            self.$part.bodies()
        }
    };
}

/// Uniform gravity on a set of bodies.
#[derive(Debug, Clone)]
pub struct Gravity {
    name: String,
    bodies: Vec<BodyHandle>,
    /// Gravitational acceleration, global, m/s^2 (e.g. `[0, 0, -9.81]`).
    pub g: Vector3<f64>,
}

impl Gravity {
    /// Gravity `g` (global, m/s^2) on `bodies`.
    pub fn new(bodies: Vec<BodyHandle>, g: Vector3<f64>) -> Self {
        Self {
            name: "gravity".into(),
            bodies,
            g,
        }
    }
    /// Standard gravity 9.81 m/s^2 downwards (global -Z) on `bodies`.
    pub fn standard(bodies: Vec<BodyHandle>) -> Self {
        Self::new(bodies, Vector3::new(0.0, 0.0, -9.81))
    }
}

impl ForceElement for Gravity {
    crate::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        for &b in &self.bodies {
            out.add_force(b, &(self.g * ctx.body(b).mass));
        }
        Ok(())
    }
}

/// A frame in which a force, bushing or output is expressed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElementFrame {
    /// Global frame.
    Global,
    /// The frame of a body.
    Body(BodyHandle),
    /// The track frame at a body's arc length.
    TrackAt(BodyHandle),
    /// A body's frame without its pitch rotation
    /// ([`BodyKinematics::rotation_without_pitch`]): the non-rotating
    /// axle-box frame of a wheelset.
    AxleBox(BodyHandle),
}

impl ElementFrame {
    /// The frame's rotation (frame -> global) for the state in `ctx`.
    pub fn rotation(&self, ctx: &ForceContext) -> Matrix3<f64> {
        match *self {
            ElementFrame::Global => Matrix3::identity(),
            ElementFrame::Body(b) => ctx.kinematics(b).rotation,
            ElementFrame::TrackAt(b) => ctx.kinematics(b).track_rotation,
            ElementFrame::AxleBox(b) => ctx.kinematics(b).rotation_without_pitch,
        }
    }
    /// The body the frame moves with, if any (`TrackAt` moves with a body's
    /// arc length but is not fixed to it: `None`).
    pub fn body(&self) -> Option<BodyHandle> {
        match *self {
            ElementFrame::Body(b) | ElementFrame::AxleBox(b) => Some(b),
            ElementFrame::Global | ElementFrame::TrackAt(_) => None,
        }
    }
}

/// A force (and torque) of constant components in `frame`, applied at a body point.
#[derive(Debug, Clone)]
pub struct PointForce {
    name: String,
    bodies: [BodyHandle; 1],
    /// Application point, body frame offset from the centre of mass, m.
    pub point: Vector3<f64>,
    /// Force components in `frame`, N.
    pub force: Vector3<f64>,
    /// Torque components in `frame`, N m.
    pub torque: Vector3<f64>,
    /// Frame of `force` and `torque`.
    pub frame: ElementFrame,
}

impl PointForce {
    /// A force `force` (N, components in `frame`) at body point `point` (m, body frame).
    pub fn new(
        name: impl Into<String>,
        body: BodyHandle,
        point: Vector3<f64>,
        force: Vector3<f64>,
        frame: ElementFrame,
    ) -> Self {
        Self {
            name: name.into(),
            bodies: [body],
            point,
            force,
            torque: Vector3::zeros(),
            frame,
        }
    }
    /// Adds a torque (N m, components in the element's frame).
    pub fn with_torque(mut self, torque: Vector3<f64>) -> Self {
        self.torque = torque;
        self
    }
}

impl ForceElement for PointForce {
    crate::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let r = self.frame.rotation(ctx);
        let b = self.bodies[0];
        out.add_force_at_body_point(b, &self.point, &(r * self.force));
        out.add_torque(b, &(r * self.torque));
        Ok(())
    }
}

/// Where the second end of a [`Bushing`] is attached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BushingEnd {
    /// A body-fixed point (body frame offset from the centre of mass, m).
    Body(BodyHandle, Vector3<f64>),
    /// A point fixed in the track frame at the first body's arc length
    /// (track-frame offset from the centreline, m): a suspension to "ground"
    /// that travels with the body.
    Track(Vector3<f64>),
    /// A point of a wheelset's non-rotating axle box (the body frame without
    /// its pitch angle, offset from the centre of mass, m).
    AxleBox(BodyHandle, Vector3<f64>),
}

/// Linear spring-damper between two points, with axial and shear stiffness and
/// damping in a chosen frame (the paper's primary suspension, Sect. 7.3): a
/// [`GeneralBushing`] with `K = diag(k_shear, k_shear, k_axial)` (axial
/// along the frame's Z, see [`Bushing::with_axial_axis`]), unit axes and
/// [`FrameTerms::Omitted`](crate::suspension::FrameTerms::Omitted).
///
/// With `d = p2 - p1` (global) and `v = v2 - v1`, the frame components are
/// `d_f = R^T d - undeformed`, `v_f = R^T v`; the force on body 1 is
/// `R (K d_f + C v_f + preload)` and the opposite force acts on end 2. The
/// force is zero where `d_f = 0`, i.e. where the two points are `undeformed`
/// apart (by default where they coincide), not in whatever configuration the
/// run starts from.
#[derive(Debug, Clone)]
pub struct Bushing {
    inner: GeneralBushing,
    axial_axis: usize,
    k_axial: f64,
    k_shear: f64,
    c_axial: f64,
    c_shear: f64,
}

impl Bushing {
    /// A bushing between `point1` on `body1` and `end2`, axial along `frame`'s Z.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: impl Into<String>,
        body1: BodyHandle,
        point1: Vector3<f64>,
        end2: BushingEnd,
        frame: ElementFrame,
        k_axial: f64,
        k_shear: f64,
        c_axial: f64,
        c_shear: f64,
    ) -> Self {
        let end2 = match end2 {
            BushingEnd::Body(b, p) => Attachment::body(b, p),
            BushingEnd::Track(p) => Attachment::track(body1, p),
            BushingEnd::AxleBox(b, p) => Attachment::axle_box(b, p),
        };
        let mut s = Self {
            inner: GeneralBushing::new_unchecked(
                name.into(),
                Attachment::body(body1, point1),
                end2,
                frame,
                BushingParameters::default(),
            ),
            axial_axis: 2,
            k_axial,
            k_shear,
            c_axial,
            c_shear,
        };
        s.set_axes();
        s
    }

    fn set_axes(&mut self) {
        let p = &mut self.inner.params;
        p.stiffness = Vector3::repeat(self.k_shear);
        p.damping = Vector3::repeat(self.c_shear);
        p.stiffness[self.axial_axis] = self.k_axial;
        p.damping[self.axial_axis] = self.c_axial;
        self.inner.refresh();
    }

    /// Sets the axial axis (0 = X, 1 = Y, 2 = Z of the frame).
    pub fn with_axial_axis(mut self, axis: usize) -> Self {
        self.axial_axis = axis.min(2);
        self.set_axes();
        self
    }

    /// Sets the first end to a point of body 1's non-rotating axle box
    /// (for a wheelset as body 1).
    pub fn with_axle_box_end1(mut self) -> Self {
        let e = self.inner.end1;
        self.inner.end1 = Attachment::axle_box(e.anchor.handle(), e.point);
        self
    }

    /// Sets the undeformed relative displacement (frame components, m).
    pub fn with_undeformed(mut self, d: Vector3<f64>) -> Self {
        self.inner.params.free_offset = d;
        self
    }

    /// Sets a constant preload force on body 1 (frame components, N).
    pub fn with_preload(mut self, f: Vector3<f64>) -> Self {
        self.inner.params.preload = f;
        self
    }

    /// The general bushing this one is.
    pub fn general(&self) -> &GeneralBushing {
        &self.inner
    }

    /// Converts into the general bushing.
    pub fn into_general(self) -> GeneralBushing {
        self.inner
    }
}

impl ForceElement for Bushing {
    crate::element_identity!(inner);
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        self.inner.add_forces_in_place(ctx, out)
    }
    fn output_names(&self) -> Vec<OutputName> {
        self.inner.output_names()
    }
    /// Force on body 1 in the bushing frame, N.
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        self.inner.outputs_in_place(ctx, out)
    }
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        self.inner.potential_energy(ctx)
    }
}
