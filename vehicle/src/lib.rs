//! # vehicle: rail vehicles as a library
//!
//! The model layer of railkec: from "I have wheel and rail profiles and a
//! vehicle" to a simulated run with typed results. It owns the steps that
//! turn parts into a vehicle that runs: the profile pair and the set-up
//! derived from it (contact lookup table, KEC equivalent profiles: built
//! once, shared), the initial contact pose of every wheelset for its contact
//! model, which coordinates settle in the initial quasi-static equilibrium,
//! the derailment guard, Nadal's limit, and a typed [`RunSummary`].
//!
//! ## A tour
//!
//! 1. **Profiles** - [`WheelRail`]: a wheel and a rail profile
//!    (`wheel_rail::builtin::s1002()`, `uic60()`, or any file through
//!    `wheel_rail::io::load_profile`) placed by
//!    `wheel_rail::placement::PlacementParams` (r0, back-to-back, gauge, rail
//!    inclination). Share one `Arc<WheelRail>` between wheelsets, vehicles
//!    and runs: the KEC tables are built on first use and reused.
//! 2. **Track** - `wheel_rail::track::TrackBuilder`: tangents, clothoid
//!    transitions and curves with cant, plus irregularities.
//! 3. **Vehicle** - [`VehicleBuilder`]: [`Body`] and [`Wheelset`] parts (each
//!    returns the `engine::BodyHandle` that suspension elements refer to),
//!    suspension elements from `engine` (`Bushing`, ...) through
//!    [`VehicleBuilder::add_force`], the [`ContactModel`] (KEC with its
//!    regularisation, or elastic with k_h/c_h or a Table 3 preset) once per
//!    vehicle or per wheelset, the [`CreepLaw`] (Polach), the speed and the
//!    [`SimulationSettings`] (ode15s-like NDF by default, max step 5e-4 s as
//!    in the paper). Adding a wheelset adds its contact as one unit:
//!    constraint and creep forces (KEC) or the elastic element, their
//!    outputs, and a [`DerailmentGuard`].
//! 4. **Run** - [`VehicleBuilder::build`] gives a [`VehicleModel`] in its
//!    initial equilibrium; [`VehicleModel::run`] gives a [`RunResult`]: the
//!    time series (SI), a [`RunSummary`] (per body, per wheel: normal, tread
//!    and flange forces, creep forces, Y/Q and its maximum, wear number;
//!    counters) and, for a run that stopped early (derailment, lift-off,
//!    non-convergence), a [`RunFailure`] that says when and why, with
//!    everything computed until then kept.
//!
//! Scenario files (TOML, `docs/scenario.md`) map onto the same builder
//! through [`scenario`]; the `railkec` command line is that mapping plus
//! output files and plots.
//!
//! ## Example: the paper's single wheelset on a 100 m curve (Sect. 7.1)
//!
//! ```
//! use vehicle::{ContactModel, VehicleBuilder, WheelRail, Wheelset};
//! use wheel_rail::track::{CurveDirection, TrackBuilder};
//!
//! let wr = WheelRail::s1002_uic60()?;
//! let track = TrackBuilder::new()
//!     .tangent(20.0)
//!     .transition(10.0, 100.0, CurveDirection::Left, 0.0)
//!     .curve(300.0, 100.0, CurveDirection::Left, 0.0)
//!     .build()?;
//! let mut v = VehicleBuilder::new("wheelset_r100", track, wr, 10.0)
//!     .contact(ContactModel::kec())
//!     .start_at(2.0)
//!     .end_time(0.2); // the paper runs 33 s; 0.2 s keeps the doctest short
//! v.add_wheelset(Wheelset::new("wheelset", 1109.0, [605.9, 61.6, 605.9]));
//! let run = v.build()?.run();
//! assert!(run.failure.is_none());
//! let ws = run.summary.body("wheelset").unwrap();
//! assert!(ws.y.abs() < 1e-3); // still centred on the tangent
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `examples/coach.rs` builds a car body on two bogies with four KEC
//! wheelsets in Rust only; `examples/wheelset_r100.rs` runs the paper's case.

pub mod builder;
pub mod contact;
pub mod error;
pub mod guard;
pub mod model;
pub mod scenario;
pub mod summary;

pub use builder::{Body, Drive, Method, SimulationSettings, VehicleBuilder, Wheelset};
pub use contact::{
    ContactModel, CreepLaw, ELASTIC_RESCAN_INTERVAL, ElasticSettings, KecSettings, WheelRail,
};
pub use error::VehicleError;
pub use guard::{DerailmentGuard, DerailmentLimits, flank_angle, nadal_limit};
pub use model::{BodyInfo, RunFailure, RunResult, VehicleModel, WheelsetInfo};
pub use summary::{
    BodySummary, FinalState, LIFT_HEIGHT_FLOOR, RunStats, RunSummary, WheelLifts, WheelSummary,
};
