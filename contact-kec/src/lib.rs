//! Knife-edge equivalent contact (KEC) method (paper Sects. 3-5, Eqs. 8-12).
//!
//! # From problem to solution
//!
//! 1. **Kinematics of the real profiles** ([`table`]): a [`KinematicTable`]
//!    y -> (zbar, roll) with the real contact point of each wheel, either
//!    given or sampled from a [`KinematicSource`] with every jump of the
//!    contact point located by bisection.
//! 2. **Equivalent profiles** ([`profile`]): Eq. 8 solved with y, zbar, roll
//!    as inputs gives f^lk(s^lk), f^rk(s^rk) (Sect. 3.3) and the Eq. 10
//!    correspondences; f^k is stored piecewise between jumps and each slope
//!    kink is rounded so the allowed motion has no velocity jump.
//! 3. **Two-point regularisation** ([`regularization`]): the piecewise-linear
//!    correspondence of Sect. 5.1 / Fig. 10 with lengths Delta-bar s and
//!    Delta-hat s (Table 2).
//! 4. **Constraint** ([`constraint`]): Eq. 9 and its warm-started Newton
//!    solution for (zbar, roll, s^lk, s^rk) given y, with the Jacobian and
//!    evaluation counters.
//! 5. **Normal forces** ([`forces`]): Eq. 11 from the generalised reactions,
//!    Eq. 12 split onto tread and flange, the moment error (Fig. 19) and the
//!    lateral error, and a split that reproduces the whole reaction
//!    ([`TwoPointSplit::Reaction`]).
//! 6. **Output** ([`output`]): the profiles and correspondences as CSV.
//!    Wheel lift-off and landing ([`lift`]): the constraint's vertical rows
//!    are unilateral ([`LiftSettings`]); [`wheel_lifts`] lists the flights.
//! 7. **Engine elements** ([`element`]): [`KecConstraint`] (Eq. 9 as an
//!    `engine::Constraint`, dependent z, roll, s^lk, s^rk) and
//!    [`KecCreepForce`] (Polach forces at the real points with normal forces
//!    from the previous step's multipliers). Adapters from `wheel-rail`'s
//!    planar solver and CLT are in [`planar`]; model problems with known
//!    answers in [`test_models`].
//!
//! ```
//! use contact_kec::{EquivalentProfile, EquivalentProfileOptions, KecWheelset, KinematicTable,
//!     NewtonOptions, RailIrregularity, Side, test_models::ConeOnKnifeEdge, JumpSearch};
//! let src = ConeOnKnifeEdge { conicity: 0.05, r0: 0.46, lateral_datum: 0.75 };
//! let table = KinematicTable::from_source(&src, -8e-3, 8e-3, 161, JumpSearch::default()).unwrap();
//! let opts = EquivalentProfileOptions::default();
//! let ws = KecWheelset::new(
//!     EquivalentProfile::build(&table, Side::Left, &opts).unwrap(),
//!     EquivalentProfile::build(&table, Side::Right, &opts).unwrap(),
//! ).unwrap();
//! let mut x = ws.initial_guess(3e-3);
//! ws.solve_in_place(3e-3, &RailIrregularity::default(), &mut x, &NewtonOptions::default()).unwrap();
//! assert!(x.roll > 0.0); // moved left: the left wheel runs on a larger radius
//! ```
//!
//! # Frames and datums
//!
//! Track frame y left, z up; zbar = z - r0 above the knife-edge level; the
//! lateral datum L = L^w = L^r. See [`table`] for the full statement.
//!
//! # References
//!
//! * J. L. Escalona et al., "Analysis of the two-point wheel-rail contact
//!   scenario using the knife-edge-equivalent contact constraint method"
//!   (the project's paper), Sects. 3-5.
//! * J. L. Escalona, H. Sugiyama, A. A. Shabana et al., the original KEC
//!   method (paper ref. \[13\]).

pub mod constraint;
pub mod element;
pub mod error;
pub mod forces;
mod hermite;
pub mod lift;
pub mod output;
pub mod planar;
pub mod profile;
pub mod regularization;
pub mod table;
pub mod test_models;

pub use constraint::{
    KecCounts, KecState, KecWheelset, NewtonInfo, NewtonOptions, RailIrregularity,
};
pub use element::{
    KecConstraint, KecContactState, KecCreepForce, LIFT_ROWS, LiftSettings, PointCreep,
};
pub use error::KecError;
pub use forces::{
    KecNormalForces, TwoPointSplit, WheelNormalForces, WheelsetReaction,
    normal_forces_from_reactions, split_two_point,
};
pub use lift::{WheelLift, wheel_lifts};
pub use output::{write_profiles_csv, write_profiles_csv_file};
pub use profile::{
    ContactJump, EquivalentProfile, EquivalentProfileOptions, ProfileKink, ProfilePoint,
    RealContact, RealPoint,
};
pub use regularization::{TwoPointRegularization, TwoPointZone};
pub use table::{
    ContactPointSample, JumpSearch, KinematicSample, KinematicSource, KinematicTable, TableJump,
};
/// The material and creep-law settings of the creep force (the one type of
/// every contact model, from `wheel-rail`).
pub use wheel_rail::creep::CreepSettings;

/// Which wheel of a wheelset (the one definition, from `wheel-rail`).
pub use wheel_rail::placement::Side;
