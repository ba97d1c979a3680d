//! Tangential rolling contact: creepages, Kalker's linear theory and
//! Polach's creep-force law with spin.
//!
//! The pieces, in the order a contact model uses them:
//!
//! 1. [`Creepages::from_relative_motion`]: longitudinal, lateral and spin
//!    creepage from the rigid-body relative motion at a contact point
//!    (conventions on [`Creepages`] and [`ContactFrame`]).
//! 2. [`KalkerCoefficients`]: C11, C22, C23, C33 from Kalker's table,
//!    interpolated in a/b and Poisson's ratio (with the Hertz semi-axes from
//!    [`crate::hertz`]).
//! 3. [`PolachCreep::forces`]: saturated creep forces Fx, Fy and an
//!    approximate spin moment Mz on the wheel (paper Sect. 4.2: the KEC method
//!    evaluates them at the real contact points; paper ref. \[26\] is Polach).
//! 4. [`PatchLaw`]: the whole patch pipeline of every contact model
//!    (curvature floor, Hertz ellipse, Polach) with its [`CreepSettings`].
//!
//! ```
//! use wheel_rail::creep::{Creepages, PolachCreep, PolachInput, PolachParameters};
//! let law = PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap();
//! let input = PolachInput {
//!     normal_force: 50e3, a: 6e-3, b: 5e-3,
//!     creepages: Creepages { longitudinal: 1e-3, lateral: 0.0, spin: 0.0 },
//!     speed: 20.0, shear_modulus: 82e9, poisson_ratio: 0.28,
//! };
//! let (f, _info) = law.forces(&input);
//! assert!(f.fx < 0.0 && f.fx.abs() <= 0.3 * 50e3);
//! ```

mod creepage;
mod kalker;
mod patch;
mod polach;

pub use creepage::{ContactFrame, Creepages, TangentialForces};
pub use kalker::{KalkerCoefficients, TABLE_A_OVER_B, TABLE_NU};
pub use patch::{CreepSettings, PatchLaw, PatchShape};
pub use polach::{PolachCreep, PolachInfo, PolachInput, PolachParameters, PolachShape};
