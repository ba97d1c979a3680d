//! Shared set-up of the integration tests.
#![allow(dead_code)]

use contact_elastic::{
    ElasticContactSettings, ElasticGeometry, ElasticWheelsetContact, NormalLaw, WheelsetMotion,
    WheelsetPose3d,
};
use engine::BodyHandle;
use wheel_rail::builtin;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;

/// The paper's single-wheelset case (Sect. 7.1, scenarios/wheelset_r100.toml):
/// forward speed, m/s.
pub const R100_SPEED: f64 = 10.0;
/// Its curve radius, m.
pub const R100_RADIUS: f64 = 100.0;
/// Its wheelset mass, kg.
pub const R100_MASS: f64 = 1109.0;

/// S1002 on UIC60 1:40, standard placement.
pub fn geometry() -> ElasticGeometry {
    ElasticGeometry::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
}

/// The same pair as a planar wheel-rail pair (its placement and CLT, for
/// the KEC-side references and the rail-below searches of the tests).
pub fn pair() -> WheelRailPair {
    WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
}

/// A contact with normal law `law`; creep forces off when `creep` is false.
pub fn contact(law: NormalLaw, creep: bool) -> ElasticWheelsetContact {
    let mut s = ElasticContactSettings::preset("elastic-1").unwrap();
    s.normal = law;
    s.creep.enabled = creep;
    ElasticWheelsetContact::new("contact", BodyHandle(0), geometry(), s).unwrap()
}

/// Quasi-static equilibrium at lateral offset `y` and yaw `yaw`: the height
/// and roll at which the contact carries the vertical load `load` (N) with
/// zero roll moment about the wheelset centre, at rest. Newton with a
/// central-difference Jacobian from `(z0, roll0)`. Returns `(z, roll)`.
pub fn equilibrium(
    c: &mut ElasticWheelsetContact,
    y: f64,
    yaw: f64,
    load: f64,
    z0: f64,
    roll0: f64,
) -> (f64, f64) {
    try_equilibrium(c, y, yaw, load, z0, roll0)
        .unwrap_or_else(|| panic!("no equilibrium at y = {y} m from z = {z0}, roll = {roll0}"))
}

/// As [`equilibrium`], `None` when Newton does not converge in 60 steps
/// (e.g. where the contact point jumps along a conformal stretch).
pub fn try_equilibrium(
    c: &mut ElasticWheelsetContact,
    y: f64,
    yaw: f64,
    load: f64,
    z0: f64,
    roll0: f64,
) -> Option<(f64, f64)> {
    let rails = RailIrregularitySample::default();
    let rest = WheelsetMotion::default();
    let mut eval = |z: f64, roll: f64| {
        let pose = WheelsetPose3d { y, z, roll, yaw };
        let r = c.evaluate_in_place(&pose, &rails, &rest).unwrap();
        [r.force.z - load, r.torque.x]
    };
    let (mut z, mut roll) = (z0, roll0);
    for _ in 0..60 {
        let f = eval(z, roll);
        if f[0].abs() < 1e-7 * load && f[1].abs() < 1e-7 * load {
            return Some((z, roll));
        }
        let (hz, hr) = (1e-8, 1e-7);
        let fz1 = eval(z + hz, roll);
        let fz0 = eval(z - hz, roll);
        let fr1 = eval(z, roll + hr);
        let fr0 = eval(z, roll - hr);
        let j = [
            [
                (fz1[0] - fz0[0]) / (2.0 * hz),
                (fr1[0] - fr0[0]) / (2.0 * hr),
            ],
            [
                (fz1[1] - fz0[1]) / (2.0 * hz),
                (fr1[1] - fr0[1]) / (2.0 * hr),
            ],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let mut dz = (f[0] * j[1][1] - f[1] * j[0][1]) / det;
        let mut dr = (j[0][0] * f[1] - j[1][0] * f[0]) / det;
        // Keep the iterate in contact: at most 0.1 mm and 0.5 mrad per step.
        let s = (dz.abs() / 1e-4).max(dr.abs() / 5e-4).max(1.0);
        dz /= s;
        dr /= s;
        z -= dz;
        roll -= dr;
    }
    None
}

/// Regression pin of the elastic-1 R = 100 m run (`curve_run.rs`,
/// `elastic_r100_run_drifts_outward_and_climbs`, the layout and tolerances
/// of scenarios/wheelset_r100.toml), measured on 2026-12-18 where its yaw
/// passes -15 mrad (t = 3.73 s): yaw rate relative to the track over
/// +-0.25 s, -16.14 mrad/s; rad/s. `steady_curving.rs` checks that this is
/// the yaw-rate deficit at which the yaw moment balances on the lateral
/// balance at yaw -15 mrad (computed there: 15.91 mrad/s).
pub const R100_ELASTIC_DRIFT_AT_15_MRAD: f64 = -16.1e-3;
/// The same run's mean lateral offset over that +-0.25 s (-6.193 mm); the
/// computed balance sits at -6.199 mm; m.
pub const R100_ELASTIC_Y_AT_15_MRAD: f64 = -6.19e-3;
/// Tolerances of the two comparisons with these pins: 1 mrad/s, 0.05 mm.
pub const R100_ELASTIC_PIN_TOL: (f64, f64) = (1e-3, 0.05e-3);
