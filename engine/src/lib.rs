//! Newton-Euler multibody core in track (trajectory) coordinates (paper
//! Sect. 6, Eq. 13: `M qddot + C_q^T lambda = Q`, `C(q) = 0`).
//!
//! A tour from problem to solution:
//!
//! 1. A [`Track`](wheel_rail::track::Track) gives the centreline and the
//!    track frame at any arc length.
//! 2. [`RigidBody`]s live in trajectory coordinates `[s, y, z, roll, pitch,
//!    yaw]` relative to the track frame at their own `s`
//!    ([`body`] states the rotation sequence and the exact kinematics).
//! 3. [`ForceElement`]s ([`Gravity`], [`PointForce`], the [`suspension`]
//!    elements, creep and elastic contact in other crates) add forces and
//!    torques; they couple bodies only through forces, and may own
//!    first-order internal states (a series spring-damper's damper
//!    deflection) that the system integrates with the body states. An
//!    element may also ask to be told every accepted state
//!    ([`ForceElement::step_accepted`], e.g. to warm-start a contact search
//!    from the last accepted step only, never from trial evaluations).
//! 4. [`Constraint`]s (the driving constraint [`PrescribedCoordinate`], KEC
//!    contact in `contact-kec`) state their dependent coordinates and may own
//!    inertia-free extra coordinates; bodies linked by constraints form
//!    clusters solved on their own.
//! 5. A [`SystemBuilder`] assembles a [`System`], which implements the
//!    integrators' [`OdeProblem`](integrators::OdeProblem) with coordinate
//!    partitioning (or the full index-1 form).
//! 6. [`simulate`] runs it with an integrator (Dormand-Prince or NDF), handles
//!    track-joint velocity events, and records time series ([`TimeSeries`]);
//!    a failure returns the error with the partial result ([`SimulationFailure`]).
//! 7. [`test_models`] holds model systems shared by tests and benchmarks.
//!
//! ```
//! use engine::{SystemBuilder, RigidBody, Gravity, Bushing, BushingEnd, ElementFrame};
//! use integrators::OdeProblem;
//! use nalgebra::Vector3;
//! use wheel_rail::track::Track;
//!
//! let mut b = SystemBuilder::new(Track::straight());
//! let body = b.add_body(RigidBody::new("mass", 100.0, [1.0, 1.0, 1.0]), [0.0; 6], [0.0; 6]);
//! b.add_force(Gravity::standard(vec![body]));
//! b.add_force(Bushing::new("spring", body, Vector3::zeros(), BushingEnd::Track(Vector3::zeros()),
//!     ElementFrame::TrackAt(body), 1e5, 1e5, 0.0, 0.0));
//! let mut sys = b.build().unwrap();
//! let x0 = sys.initial_state(0.0).unwrap();
//! let mut dx = vec![0.0; sys.dim()];
//! sys.rhs_in_place(0.0, &x0, &mut dx).unwrap();
//! assert!((dx[6 + 2] + 9.81).abs() < 1e-12); // z acceleration = -g
//! ```

pub mod body;
pub mod constraint;
pub mod error;
pub mod force;
pub mod sim;
pub mod suspension;
pub mod system;
pub mod test_models;

pub use body::{BodyHandle, BodyKinematics, Coord, RigidBody};
pub use constraint::{
    Constraint, ConstraintContext, ConstraintHandle, ConstraintScratch, LocalCoord,
    PrescribedCoordinate, UnilateralLaw, finite_difference_gamma,
};
pub use error::EngineError;
pub use force::{
    BodyWrenches, Bushing, BushingEnd, ElementFrame, ForceContext, ForceElement, ForceHandle,
    ForceResult, Gravity, OutputName, PointForce,
};
pub use sim::{
    SimulationFailure, SimulationOptions, SimulationResult, SolverChoice, TimeSeries,
    run_integrator, simulate, simulate_with_progress,
};
pub use suspension::{
    Anchor, AntiRollBar, Attachment, BumpStop, BumpStopSides, BushingParameters, ForceTable,
    FrameTerms, GeneralBushing, Rod, SeriesSpringDamper, TractionLink,
};
pub use system::{
    EngineStats, Formulation, GAP_TOLERANCE, System, SystemBuilder, SystemOptions, UnilateralEvent,
    UnilateralEventKind,
};
