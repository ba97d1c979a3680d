//! The typed, SI vehicle builder: bodies, wheelsets with their contact as
//! one unit, suspension and other force elements, the track, the contact
//! model and the integrator settings.

use std::sync::Arc;

use contact_kec::{KecConstraint, KecCreepForce, KecWheelset, NewtonOptions, RailIrregularity};
use engine::{
    BodyHandle, Coord, ForceElement, ForceHandle, Gravity, PrescribedCoordinate, RigidBody,
    SimulationOptions, SolverChoice, SystemBuilder,
};
use integrators::SolverOptions;
use nalgebra::Vector3;
use wheel_rail::track::Track;

use crate::VehicleError;
use crate::contact::{ContactModel, CreepLaw, KecSettings, WheelRail};
use crate::guard::{DerailmentGuard, DerailmentLimits};
use crate::model::{BodyInfo, VehicleModel, WheelsetInfo};

/// Builder-style setters: each `name(arg: T => field)` is a method
/// `pub fn name(mut self, arg: T) -> Self` storing `arg` in `field` (a path
/// such as `simulation.end_time`; several `arg => field` pairs set several
/// fields), with the doc comment written before it.
macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident($($arg:ident: $ty:ty => $($field:ident).+),+);)+) => {
        $(
            $(#[$doc])*
            pub fn $name(mut self, $($arg: $ty),+) -> Self {
                $(self.$($field).+ = $arg;)+
                self
            }
        )+
    };
}

/// A rigid body (bogie frame, car body, ...): SI, track frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Unique name (used in outputs, e.g. `bogie_frame.y`).
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia about body x (roll), y (pitch), z (yaw), kg m^2.
    pub inertia: [f64; 3],
    /// Longitudinal position of the centre of mass ahead of the vehicle reference, m.
    pub x: f64,
    /// Height of the centre of mass above the plane of the rail tops, m.
    pub height: f64,
    /// Initial lateral displacement (track frame, + left), m.
    pub y: f64,
    /// Initial yaw angle, rad.
    pub yaw: f64,
}

impl Body {
    /// A body of `mass` (kg) and principal `inertia` (kg m^2) whose centre
    /// of mass is `height` (m) above the rail tops, at the vehicle reference.
    pub fn new(name: impl Into<String>, mass: f64, inertia: [f64; 3], height: f64) -> Self {
        Self {
            name: name.into(),
            mass,
            inertia,
            x: 0.0,
            height,
            y: 0.0,
            yaw: 0.0,
        }
    }

    setters! {
        /// Places the centre of mass `x` m ahead of the vehicle reference.
        at(x: f64 => x);
        /// Starts with lateral displacement `y` (m, + left) and yaw `yaw` (rad).
        displaced(y: f64 => y, yaw: f64 => yaw);
    }
}

/// A wheelset: a rigid body rolling on the rails through the vehicle's
/// wheel-rail pair, with its contact (constraint or elastic element, creep
/// forces, outputs, derailment guard) added as one unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Wheelset {
    /// Unique name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia (roll, pitch = spin axis, yaw), kg m^2.
    pub inertia: [f64; 3],
    /// Longitudinal position ahead of the vehicle reference, m.
    pub x: f64,
    /// Initial lateral displacement (track frame, + left), m.
    pub y: f64,
    /// Initial yaw angle, rad.
    pub yaw: f64,
    /// Nominal centre height above the rail tops, m (`None`: the pair's r0).
    pub height: Option<f64>,
    /// Contact model of this wheelset (`None`: the vehicle's).
    pub contact: Option<ContactModel>,
}

impl Wheelset {
    /// A wheelset of `mass` (kg) and principal `inertia` (kg m^2) at the
    /// vehicle reference, centred.
    pub fn new(name: impl Into<String>, mass: f64, inertia: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            mass,
            inertia,
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            height: None,
            contact: None,
        }
    }

    setters! {
        /// Places the wheelset `x` m ahead of the vehicle reference.
        at(x: f64 => x);
        /// Starts with lateral displacement `y` (m, + left) and yaw `yaw` (rad).
        displaced(y: f64 => y, yaw: f64 => yaw);
    }

    /// Uses `model` for this wheelset instead of the vehicle's.
    pub fn with_contact(mut self, model: ContactModel) -> Self {
        self.contact = Some(model);
        self
    }
}

/// Which bodies move along the track at the prescribed speed
/// (`s = s0 + V t` as a driving constraint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Drive {
    /// The wheelsets (the rest follows through the suspension).
    #[default]
    Wheelsets,
    /// Every body.
    All,
    /// None (the vehicle coasts from its initial speed).
    None,
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Variable-order NDF (ode15s's default).
    #[default]
    Ndf,
    /// Variable-order BDF (ode15s with `BDF` on).
    Bdf,
    /// Explicit Dormand-Prince 5(4) (ode45).
    DormandPrince,
}

/// How to integrate and what to record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationSettings {
    /// Simulated time, s (no default: set it).
    pub end_time: f64,
    /// Integrator.
    pub method: Method,
    /// Relative tolerance (default 1e-3, ode15s's).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-6, ode15s's).
    pub atol: f64,
    /// Maximum step, s (default 5e-4, the paper's Sect. 7.5).
    pub max_step: f64,
    /// Maximum order 1..5 (NDF/BDF).
    pub max_order: usize,
    /// Initial step, s (`None`: automatic).
    pub initial_step: Option<f64>,
    /// Output interval of the time series, s (default 0.01).
    pub output_interval: f64,
    /// Averaging window at the end of a completed run for the summary's
    /// stationary values, s (default 1.0).
    pub summary_window: f64,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            end_time: f64::NAN,
            method: Method::Ndf,
            rtol: 1e-3,
            atol: 1e-6,
            max_step: 5e-4,
            max_order: 5,
            initial_step: None,
            output_interval: 0.01,
            summary_window: 1.0,
        }
    }
}

impl SimulationSettings {
    /// The engine's simulation options.
    pub fn engine_options(&self) -> SimulationOptions {
        let mut so = SolverOptions::with_tolerances(self.rtol, self.atol);
        so.max_step = self.max_step;
        so.max_order = self.max_order;
        so.initial_step = self.initial_step;
        so.ndf = self.method != Method::Bdf;
        let mut o = SimulationOptions::new(self.end_time, self.output_interval, so);
        o.solver = if self.method == Method::DormandPrince {
            SolverChoice::DormandPrince
        } else {
            SolverChoice::Ndf
        };
        o
    }
}

/// What a checked number must be.
#[derive(Clone, Copy)]
enum Valid {
    /// Finite.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// In (0, 1).
    BelowOne,
}

impl Valid {
    fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Valid::Finite => true,
                Valid::Positive => v > 0.0,
                Valid::NonNegative => v >= 0.0,
                Valid::BelowOne => v > 0.0 && v < 1.0,
            }
    }
}

/// The first of the checks `(field, value, rule, expected)` that fails, as
/// [`VehicleError::InvalidField`].
fn first_invalid<F: Into<String>, const N: usize>(
    checks: [(F, f64, Valid, &str); N],
) -> Result<(), VehicleError> {
    match checks.into_iter().find(|(_, v, rule, _)| !rule.holds(*v)) {
        Some((field, v, _, expected)) => Err(VehicleError::invalid(field, v, expected)),
        None => Ok(()),
    }
}

enum Part {
    Rigid(Body),
    Wheelset(Wheelset),
}

/// What bodies and wheelsets have alike: mass, kg; principal inertia, kg
/// m^2; position ahead of the vehicle reference, m; initial lateral
/// displacement, m, and yaw, rad.
struct Rigid {
    mass: f64,
    inertia: [f64; 3],
    x: f64,
    y: f64,
    yaw: f64,
}

impl Part {
    fn name(&self) -> &str {
        match self {
            Part::Rigid(b) => &b.name,
            Part::Wheelset(w) => &w.name,
        }
    }

    /// "body" or "wheelset", for messages.
    fn kind(&self) -> &'static str {
        match self {
            Part::Rigid(_) => "body",
            Part::Wheelset(_) => "wheelset",
        }
    }

    fn rigid(&self) -> Rigid {
        match self {
            Part::Rigid(b) => Rigid {
                mass: b.mass,
                inertia: b.inertia,
                x: b.x,
                y: b.y,
                yaw: b.yaw,
            },
            Part::Wheelset(w) => Rigid {
                mass: w.mass,
                inertia: w.inertia,
                x: w.x,
                y: w.y,
                yaw: w.yaw,
            },
        }
    }
}

/// Builds a [`VehicleModel`]: add bodies and wheelsets (each returns the
/// [`BodyHandle`] that force elements refer to), suspension elements and
/// other force elements, then [`VehicleBuilder::build`].
///
/// The builder chooses the initial contact pose of every wheelset for its
/// contact model, which coordinates settle in the initial quasi-static
/// equilibrium (rigid bodies: z, roll, pitch; elastic wheelsets: z, roll;
/// KEC wheelsets: none, theirs are dependent) and adds a derailment guard
/// per wheelset.
pub struct VehicleBuilder {
    name: String,
    track: Track,
    wheel_rail: Arc<WheelRail>,
    contact: ContactModel,
    creep: CreepLaw,
    gravity: f64,
    speed: f64,
    start_s: f64,
    drive: Drive,
    limits: DerailmentLimits,
    simulation: SimulationSettings,
    parts: Vec<Part>,
    forces: Vec<Box<dyn ForceElement>>,
}

impl VehicleBuilder {
    /// A vehicle named `name` on `track` with the profile pair `wheel_rail`,
    /// KEC contact with Table 2's settings, Polach with mu = 0.3, gravity
    /// 9.81 m/s^2, wheelsets driven at `speed` (m/s) from s = 0.
    pub fn new(
        name: impl Into<String>,
        track: Track,
        wheel_rail: Arc<WheelRail>,
        speed: f64,
    ) -> Self {
        Self {
            name: name.into(),
            track,
            wheel_rail,
            contact: ContactModel::kec(),
            creep: CreepLaw::default(),
            gravity: 9.81,
            speed,
            start_s: 0.0,
            drive: Drive::Wheelsets,
            limits: DerailmentLimits::default(),
            simulation: SimulationSettings::default(),
            parts: Vec::new(),
            forces: Vec::new(),
        }
    }

    setters! {
        /// The contact model of every wheelset that does not set its own.
        contact(model: ContactModel => contact);
        /// The creep law (friction, Polach parameters, material).
        creep(law: CreepLaw => creep);
        /// Gravitational acceleration, m/s^2 (downward).
        gravity(g: f64 => gravity);
        /// Arc length of the vehicle reference at t = 0, m.
        start_at(s0: f64 => start_s);
        /// Which bodies are driven at the prescribed speed.
        drive(drive: Drive => drive);
        /// Derailment limits of every wheelset's guard.
        derailment_limits(limits: DerailmentLimits => limits);
        /// Integrator and output settings.
        simulation(settings: SimulationSettings => simulation);
        /// Simulated time, s.
        end_time(t: f64 => simulation.end_time);
    }

    /// The settings as they stand.
    pub fn simulation_settings(&self) -> &SimulationSettings {
        &self.simulation
    }

    /// The shared wheel-rail set-up.
    pub fn wheel_rail(&self) -> &Arc<WheelRail> {
        &self.wheel_rail
    }

    /// Adds a rigid body; its handle for force elements.
    pub fn add_body(&mut self, body: Body) -> BodyHandle {
        self.parts.push(Part::Rigid(body));
        BodyHandle(self.parts.len() - 1)
    }

    /// Adds a wheelset with its contact; its handle for force elements.
    pub fn add_wheelset(&mut self, wheelset: Wheelset) -> BodyHandle {
        self.parts.push(Part::Wheelset(wheelset));
        BodyHandle(self.parts.len() - 1)
    }

    /// The handle of the body or wheelset named `name`.
    pub fn body(&self, name: &str) -> Option<BodyHandle> {
        self.parts
            .iter()
            .position(|p| p.name() == name)
            .map(BodyHandle)
    }

    /// Adds a suspension or other force element (a bushing, damper, ...)
    /// between bodies of this vehicle (handles from [`Self::add_body`] /
    /// [`Self::add_wheelset`]) or a body and the track.
    pub fn add_force(&mut self, element: impl ForceElement + 'static) {
        self.forces.push(Box::new(element));
    }

    /// As [`Self::add_force`] for an element already boxed.
    pub fn add_force_boxed(&mut self, element: Box<dyn ForceElement>) {
        self.forces.push(element);
    }

    fn check(&self) -> Result<(), VehicleError> {
        let st = &self.simulation;
        first_invalid([
            (
                "speed",
                self.speed,
                Valid::Positive,
                "a forward speed in m/s > 0",
            ),
            (
                "gravity",
                self.gravity,
                Valid::NonNegative,
                "a gravitational acceleration >= 0 in m/s^2",
            ),
            ("start_s", self.start_s, Valid::Finite, "an arc length in m"),
            (
                "simulation.end_time",
                st.end_time,
                Valid::Positive,
                "a simulated time in s > 0 (VehicleBuilder::end_time)",
            ),
            (
                "simulation.output_interval",
                st.output_interval,
                Valid::Positive,
                "an output interval in s > 0",
            ),
            (
                "simulation.summary_window",
                st.summary_window,
                Valid::Positive,
                "an averaging window in s > 0",
            ),
            (
                "simulation.max_step",
                st.max_step,
                Valid::Positive,
                "a maximum step in s > 0",
            ),
            (
                "simulation.atol",
                st.atol,
                Valid::Positive,
                "an absolute tolerance > 0",
            ),
            (
                "simulation.rtol",
                st.rtol,
                Valid::BelowOne,
                "a relative tolerance in (0, 1)",
            ),
        ])?;
        if !(1..=5).contains(&st.max_order) {
            return Err(VehicleError::invalid(
                "simulation.max_order",
                st.max_order,
                "1 to 5",
            ));
        }
        self.creep.polach_creep()?;
        if !self.parts.iter().any(|p| matches!(p, Part::Wheelset(_))) {
            return Err(VehicleError::Name {
                context: format!("vehicle \"{}\"", self.name),
                message: "has no wheelset; add one with VehicleBuilder::add_wheelset".into(),
            });
        }
        let length = self.track.length();
        for (i, p) in self.parts.iter().enumerate() {
            let name = p.name();
            if name.is_empty() || name == "track" {
                return Err(VehicleError::Name {
                    context: format!("body {i}"),
                    message: format!("\"{name}\" is not a usable body name (empty or reserved)"),
                });
            }
            if self.parts[..i].iter().any(|q| q.name() == name) {
                return Err(VehicleError::Name {
                    context: format!("body \"{name}\""),
                    message: "the name is used twice".into(),
                });
            }
            if let Part::Rigid(b) = p {
                first_invalid([(
                    format!("body \"{name}\": height"),
                    b.height,
                    Valid::Positive,
                    "a centre-of-mass height above the rail tops in m > 0",
                )])?;
            }
            let kind = p.kind();
            let Rigid {
                mass,
                inertia,
                x,
                y,
                yaw,
            } = p.rigid();
            let field = |f: &str| format!("{kind} \"{name}\": {f}");
            let moment = "a moment of inertia in kg m^2 > 0";
            first_invalid([
                (field("mass"), mass, Valid::Positive, "a mass in kg > 0"),
                (field("inertia[0]"), inertia[0], Valid::Positive, moment),
                (field("inertia[1]"), inertia[1], Valid::Positive, moment),
                (field("inertia[2]"), inertia[2], Valid::Positive, moment),
                (field("x"), x, Valid::Finite, "a position in m"),
                (field("y"), y, Valid::Finite, "a lateral displacement in m"),
                (field("yaw"), yaw, Valid::Finite, "a yaw angle in rad"),
            ])?;
            let s0 = self.start_s + x;
            let s_end = s0 + self.speed * st.end_time;
            if s0 < 0.0 || s_end > length {
                return Err(VehicleError::invalid(
                    format!("{kind} \"{name}\": track length"),
                    format!(
                        "s from {s0:.1} m to {s_end:.1} m in {} s at {} m/s",
                        st.end_time, self.speed
                    ),
                    format!(
                        "a run within the track's 0..{length:.1} m (shorten the run or lengthen the track)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Builds the model: initial contact poses, the engine system with every
    /// element, and the initial quasi-static equilibrium.
    pub fn build(self) -> Result<VehicleModel, VehicleError> {
        self.check()?;
        let wr = self.wheel_rail.clone();
        let r0 = wr.r0();
        let v = self.speed;
        let model_of = |p: &Part| match p {
            Part::Wheelset(w) => Some(w.contact.unwrap_or(self.contact)),
            Part::Rigid(_) => None,
        };
        // The KEC geometry of every wheelset that uses the KEC: one
        // `KecWheelset` per setting in this vehicle (its wheelsets share it),
        // made from the pair's tables, which are built once per setting and
        // shared between vehicles. Each vehicle has its own evaluation
        // counters and point cache, so runs of several vehicles on one pair,
        // one after another or at once (sweeps), count only their own work
        // and do not contend for one lock.
        let mut own: Vec<(KecSettings, Arc<KecWheelset>)> = Vec::new();
        let mut kec: Vec<Option<Arc<KecWheelset>>> = Vec::with_capacity(self.parts.len());
        for p in &self.parts {
            kec.push(match model_of(p) {
                Some(ContactModel::Kec(k)) => Some(match own.iter().find(|(s, _)| *s == k) {
                    Some((_, ws)) => ws.clone(),
                    None => {
                        let tables = wr.kec_geometry(&k)?;
                        let ws = Arc::new(
                            KecWheelset::new(tables.left().clone(), tables.right().clone())
                                .map_err(|source| VehicleError::Kec {
                                    what: "wheelset".into(),
                                    source,
                                })?,
                        );
                        own.push((k, ws.clone()));
                        ws
                    }
                }),
                _ => None,
            });
        }
        let mut b = SystemBuilder::new(self.track);
        // Bodies first: their coordinates come first in the system (6 each).
        let mut handles = Vec::with_capacity(self.parts.len());
        let mut bodies = Vec::with_capacity(self.parts.len());
        for (p, ws) in self.parts.iter().zip(&kec) {
            let name = p.name();
            let Rigid {
                mass,
                inertia,
                x,
                y: y0,
                yaw: yaw0,
            } = p.rigid();
            let s0 = self.start_s + x;
            let (height, z0, roll0, pitch_rate) = match p {
                Part::Rigid(b) => (b.height, b.height, 0.0, 0.0),
                Part::Wheelset(w) => {
                    let height = w.height.unwrap_or(r0);
                    let fail = |reason: String| VehicleError::InitialContact {
                        wheelset: w.name.clone(),
                        y_mm: y0 * 1e3,
                        reason,
                    };
                    let (zbar, roll) = match (ws, model_of(p)) {
                        (Some(ws), _) => {
                            let mut x = ws.initial_guess(y0);
                            ws.solve_in_place(
                                y0,
                                &RailIrregularity::default(),
                                &mut x,
                                &NewtonOptions::default(),
                            )
                            .map_err(|e| fail(e.to_string()))?;
                            (x.zbar, x.roll)
                        }
                        (None, Some(ContactModel::Elastic(e))) => {
                            let pc = wr.pair().solve(y0).map_err(|e| fail(e.to_string()))?;
                            // Start inside the rails by the Hertz penetration
                            // under the wheelset's own weight, (W / (2 k_h))^(2/3),
                            // so the equilibrium Newton has a non-zero stiffness.
                            let w = mass * self.gravity;
                            let delta = (0.5 * w / e.normal.k_h).powf(2.0 / 3.0);
                            (pc.pose.z - delta, pc.pose.roll)
                        }
                        _ => unreachable!("a wheelset has a contact model"),
                    };
                    (height, height + zbar, roll, v / r0)
                }
            };
            let h = b.add_body(
                RigidBody::new(name, mass, inertia),
                [s0, y0, z0, roll0, 0.0, yaw0],
                [v, 0.0, 0.0, 0.0, pitch_rate, 0.0],
            );
            debug_assert_eq!(h.0, handles.len());
            handles.push(h);
            bodies.push(BodyInfo {
                name: name.to_string(),
                handle: h,
                nominal_z: height,
                wheelset: matches!(p, Part::Wheelset(_)),
            });
        }
        // One gravity element per body: an element couples all of its
        // bodies in the Jacobian's sparsity pattern, and gravity on a body
        // depends on that body alone (so a long train keeps a banded pattern).
        for &h in &handles {
            b.add_force(Gravity::new(vec![h], Vector3::new(0.0, 0.0, -self.gravity)));
        }
        let n_bodies = handles.len();
        for f in self.forces {
            if let Some(bad) = f.bodies().iter().find(|h| h.0 >= n_bodies) {
                return Err(VehicleError::Name {
                    context: format!("force element \"{}\"", f.name()),
                    message: format!(
                        "refers to body handle {} but the vehicle has {n_bodies} bodies",
                        bad.0
                    ),
                });
            }
            b.add_force_boxed(f);
        }
        // Driving constraints (no extra coordinates), then contact constraints.
        for (p, h) in self.parts.iter().zip(&handles) {
            let driven = match self.drive {
                Drive::All => true,
                Drive::Wheelsets => matches!(p, Part::Wheelset(_)),
                Drive::None => false,
            };
            if driven {
                b.add_constraint(PrescribedCoordinate::new(
                    format!("{}.driving", p.name()),
                    *h,
                    Coord::S,
                    self.start_s + p.rigid().x,
                    v,
                ));
            }
        }
        let mut wheelsets = Vec::new();
        for ((p, h), ws) in self.parts.iter().zip(&handles).zip(&kec) {
            let Part::Wheelset(w) = p else { continue };
            let element = format!("{}.contact", w.name);
            let mut kec_constraint = None;
            let contact_handle: ForceHandle = match (ws, model_of(p)) {
                (Some(ws), Some(ContactModel::Kec(k))) => {
                    let lift = k.lift();
                    lift.validate().map_err(|e| {
                        VehicleError::invalid(
                            format!("wheelset \"{}\": KEC lift settings", w.name),
                            e.to_string(),
                            "lift_off_force >= 0 N, landing_restitution in 0..1",
                        )
                    })?;
                    let c = b.add_constraint(
                        KecConstraint::new(format!("{}.kec", w.name), *h, ws.clone(), w.y)
                            .with_lift(lift),
                    );
                    kec_constraint = Some(c);
                    b.add_force(
                        KecCreepForce::new(
                            element.clone(),
                            *h,
                            ws.clone(),
                            c,
                            self.creep.settings()?,
                        )
                        .with_split(k.split),
                    )
                }
                (None, Some(ContactModel::Elastic(e))) => {
                    let geometry = contact_elastic::ElasticGeometry::new(
                        wr.pair().wheel().clone(),
                        wr.pair().rail().clone(),
                        *wr.pair().placement().params(),
                    )
                    .map_err(|source| VehicleError::Elastic {
                        what: "geometry".into(),
                        source,
                    })?;
                    let settings = contact_elastic::ElasticContactSettings {
                        normal: e.normal,
                        creep: self.creep.settings()?,
                        search: e.search,
                        merge_connected: e.merge_connected,
                    };
                    b.add_force(
                        contact_elastic::ElasticWheelsetContact::new(
                            &element, *h, geometry, settings,
                        )
                        .map_err(|source| VehicleError::Elastic {
                            what: format!("wheelset \"{}\"", w.name),
                            source,
                        })?,
                    )
                }
                _ => unreachable!("a wheelset has a contact model"),
            };
            let nominal = w.height.unwrap_or(r0);
            b.add_force(DerailmentGuard::new(
                format!("{}.derailment", w.name),
                *h,
                nominal,
                self.limits,
            ));
            wheelsets.push(WheelsetInfo {
                name: w.name.clone(),
                body: *h,
                contact: model_of(p).expect("wheelset"),
                contact_element: element,
                contact_handle,
                kec: ws.clone(),
                kec_constraint,
            });
        }
        let mut system = b.build()?;
        // Start in quasi-static equilibrium: rigid bodies settle on their
        // suspension (z, roll, pitch) and elastically supported wheelsets on
        // their contact penetration (z, roll); KEC wheelsets' z and roll are
        // dependent.
        let mut eq_coords = Vec::new();
        for (p, h) in self.parts.iter().zip(&handles) {
            let coords: &[Coord] = match (p, model_of(p)) {
                (Part::Rigid(_), _) => &[Coord::Z, Coord::Roll, Coord::Pitch],
                (_, Some(ContactModel::Elastic(_))) => &[Coord::Z, Coord::Roll],
                _ => &[],
            };
            eq_coords.extend(coords.iter().map(|c| system.coordinate_index(*h, *c)));
        }
        if !eq_coords.is_empty() {
            let res = system.static_equilibrium(0.0, &eq_coords, 1e-6, 60)?;
            if res.is_nan() || res >= 1e-3 {
                return Err(VehicleError::Equilibrium { residual: res });
            }
        }
        let mu = self.creep.friction();
        Ok(VehicleModel {
            name: self.name,
            system,
            options: self.simulation.engine_options(),
            settings: self.simulation,
            bodies,
            wheelsets,
            contact: self.contact,
            nadal_limit: wr.nadal_limit(mu),
            wheel_rail: wr,
        })
    }
}
