//! 3D multi-point Hertzian elastic wheel-rail contact, the paper's baseline
//! (paper Sects. 7.3-7.5, Eq. 14, Table 3).
//!
//! The wheel is the surface of revolution of its profile, the rail the rail
//! profile extruded along the track (locally straight at the wheelset's arc
//! length, inclined, gauge-placed and offset by the rail irregularities):
//! [`geometry`]. The surfaces may overlap; no constraint removes the
//! wheelset's vertical or roll freedom.
//!
//! A tour from problem to solution:
//!
//! 1. [`ElasticGeometry`] places a wheel and a rail profile
//!    ([`wheel_rail::profile::Profile`]) with a
//!    [`PlacementParams`](wheel_rail::placement::PlacementParams).
//! 2. [`ContactSearch`] finds, for any wheelset pose including yaw, every
//!    separate contact zone of each wheel (tread and flange), each at its
//!    point of maximum interpenetration: a coarse scan over the wheel's
//!    lateral parameter, then Newton on the three surface parameters, warm
//!    started from the previous solution ([`search`] has the equations and
//!    the rescan policy).
//! 3. [`NormalLaw`] is paper Eq. 14, `F = k_h delta^1.5 + c_h delta_dot |delta|`,
//!    with the presets `elastic-1` and `elastic-2` of Table 3.
//! 4. [`ElasticWheelsetContact`] computes, per patch, the Hertz ellipse,
//!    creepages and Polach forces (shared with the KEC from `wheel-rail`),
//!    applies everything at the contact points, and is an
//!    [`engine::ForceElement`] acting on the wheelset body alone (so the
//!    integrator's finite-difference Jacobian touches only its columns).
//!    [`ElasticWheelsetContact::evaluate_in_place`] is the same evaluation
//!    for a prescribed pose.
//!
//! ```
//! use contact_elastic::{ElasticContactSettings, ElasticGeometry, ElasticWheelsetContact,
//!     WheelsetMotion, WheelsetPose3d};
//! use engine::BodyHandle;
//! use wheel_rail::{builtin, irregularity::RailIrregularitySample, placement::PlacementParams};
//!
//! let geo = ElasticGeometry::new(builtin::s1002(), builtin::uic60(), PlacementParams::default()).unwrap();
//! let settings = ElasticContactSettings::preset("elastic-1").unwrap();
//! let mut contact = ElasticWheelsetContact::new("contact", BodyHandle(0), geo, settings).unwrap();
//! // Wheelset 3 mm to the left, 0.1 mm below the rigid contact height of the planar solver.
//! let rigid = wheel_rail::planar::WheelRailPair::new(
//!     builtin::s1002(), builtin::uic60(), PlacementParams::default()).unwrap().solve(0.003).unwrap();
//! let pose = WheelsetPose3d { y: 0.003, z: 0.46 + rigid.pose.z - 1e-4, roll: rigid.pose.roll, yaw: 0.0 };
//! let res = contact
//!     .evaluate_in_place(&pose, &RailIrregularitySample::default(), &WheelsetMotion::rolling(10.0, 0.46))
//!     .unwrap();
//! assert_eq!(res.patches().count(), 2); // one tread patch per wheel
//! assert!(res.force.z > 0.0);
//! ```
//!
//! Counters ([`ElasticCounters`], [`SearchCounters`]) count evaluations,
//! coarse scans, profile evaluations and Newton iterations; one Newton
//! iteration of one zone is our "contact constraints evaluation" of the
//! paper's Table 5.
//!
//! parry is not used: it represents neither surfaces of revolution nor
//! extruded profiles exactly (only triangle meshes and convex hulls), gives
//! faceted normals and no curvature, which Hertz theory needs; the exact
//! parametric surfaces above are cheaper than a mesh query as well
//! (docs/elastic.md).
//!
//! # References
//!
//! * J. Pombo, J. Ambrósio, M. Silva, A new wheel-rail contact model for
//!   railway dynamics, Vehicle System Dynamics 45 (2007) 165-189 (paper ref. \[5\]).
//! * A. A. Shabana, K. E. Zaazaa, H. Sugiyama, Railroad Vehicle Dynamics: A
//!   Computational Approach, CRC Press, 2008 (elastic contact with
//!   Eq. 14's force, paper ref. \[3\]).
//! * H. M. Lankarani, P. E. Nikravesh, A contact force model with hysteresis
//!   damping for impact analysis of multibody systems, J. Mech. Des. 112 (1990)
//!   369-376 (the `c delta_dot delta^n` damping form).

pub mod element;
pub mod error;
pub mod geometry;
pub mod hertz_table;
pub mod normal;
pub mod prescribed;
pub mod search;

pub use element::{
    ContactPatch, ElasticContactSettings, ElasticCounters, ElasticWheelsetContact, PatchClass,
    WheelsetContactForces, WheelsetMotion,
};
pub use error::ElasticError;
pub use geometry::{ElasticGeometry, WheelsetPose3d};
pub use normal::NormalLaw;
pub use prescribed::{
    NormalModel, PatchSolution, PitchSpec, PoseSolution, PoseSpec, PrescribedContact,
    PrescribedSettings, VerticalSpec, WheelTotals,
};
pub use search::{
    ContactGeometry, ContactSearch, DepthTerm, EffectiveDepth, MAX_DEPTH_TERMS, MAX_ZONES, Saddle,
    SearchCounters, SearchSettings, SideZones, WheelsetZones,
};
/// The material and creep-law settings of the patches (the one type of
/// every contact model, from `wheel-rail`).
pub use wheel_rail::creep::CreepSettings;
