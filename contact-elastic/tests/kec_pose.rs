//! Why the unsuspended wheelset of scenarios/wheelset_r100.toml settles with
//! the KEC (y = -5.524 mm) but not with the elastic contact (issue 6).
//!
//! The elastic forces are evaluated at prescribed poses with the steady
//! curving motion (V = 10 m/s, yaw rate V/R about track Z, spin about the
//! rolled and yawed axle) and compared with the rigid planar contact
//! (`wheel_rail::planar`, an independent solver of the same profiles) and
//! with the kinematic rolling requirement r_R - r_L = 2 b r0 / R.

mod common;

use contact_elastic::{ElasticWheelsetContact, NormalLaw, WheelsetMotion, WheelsetPose3d};
use nalgebra::Vector3;
use wheel_rail::builtin;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::{PlacementParams, Side};
use wheel_rail::planar::WheelRailPair;

const V: f64 = common::R100_SPEED;
const RADIUS: f64 = common::R100_RADIUS;
const MASS: f64 = common::R100_MASS;
/// Pose copied from a run (an input of these tests, not an expected
/// value): the KEC's stationary lateral offset in `railkec run
/// scenarios/wheelset_r100.toml` (summary `final.wheelset.y_mm` = -5.523889
/// with main 7d96fd5, 2026-12-18; contact-kec/tests/wheelset_r100.rs checks
/// that the KEC settles between the root and flank jumps). The elastic
/// contact is examined at this pose; the conclusions below hold over the
/// whole root branch (`yaw_moment_turns_the_nose_outward...`), so a KEC
/// change that moves the run's y by a few um leaves them valid.
const KEC_Y: f64 = -5.524e-3;
/// The same run's stationary yaw (`final.wheelset.yaw_mrad` = 0.061999), rad.
const KEC_YAW: f64 = 0.062e-3;
/// Start of the secant on the free-rolling pitch rate: V / r0, rad/s.
const PITCH_RATE_START: f64 = V / 0.46;

/// Steady curving motion: spin `pitch_rate` about the rolled, yawed axle
/// plus the yaw rate V/R of the track frame.
fn motion(roll: f64, yaw: f64, pitch_rate: f64) -> WheelsetMotion {
    let axle = Vector3::new(-yaw.sin() * roll.cos(), yaw.cos() * roll.cos(), roll.sin());
    WheelsetMotion {
        velocity: Vector3::new(V, 0.0, 0.0),
        angular_velocity: axle * pitch_rate + Vector3::new(0.0, 0.0, V / RADIUS),
    }
}

/// Quasi-static pose (z, roll carrying the weight with zero roll moment) at
/// (y, yaw), then the free-rolling pitch rate (zero contact moment about the
/// axle, as in the run where pitch is free). Returns (roll, pitch rate,
/// force, torque, right-wheel patches as (wheel_y, angle, rolling radius,
/// normal force, longitudinal creepage)).
struct Steady {
    roll: f64,
    force: Vector3<f64>,
    torque: Vector3<f64>,
    right: Vec<(f64, f64, f64, f64, f64)>,
    left_radius: f64,
    /// Y/Q of the right (outer) wheel: lateral force of the rail toward the
    /// track centre over the vertical force.
    right_y_over_q: f64,
}

fn steady(
    c: &mut ElasticWheelsetContact,
    y: f64,
    yaw: f64,
    start: (f64, f64),
) -> Option<(Steady, f64, f64)> {
    let rails = RailIrregularitySample::default();
    let (z, roll) = common::try_equilibrium(c, y, yaw, MASS * 9.81, start.0, start.1)?;
    let pose = WheelsetPose3d { y, z, roll, yaw };
    let axle = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let mut my = |w: f64| {
        let r = c
            .evaluate_in_place(&pose, &rails, &motion(roll, yaw, w))
            .unwrap();
        r.torque.dot(&axle)
    };
    // Secant on the pitch rate from the nominal V / r0.
    let (mut w0, mut w1) = (PITCH_RATE_START, PITCH_RATE_START + 1e-3);
    let (mut m0, mut m1) = (my(w0), my(w1));
    for _ in 0..40 {
        if m1.abs() < 1e-3 || m1 == m0 {
            break;
        }
        let w2 = w1 - m1 * (w1 - w0) / (m1 - m0);
        (w0, m0) = (w1, m1);
        w1 = w2;
        m1 = my(w1);
    }
    if m1.abs() >= 1e-3 {
        // No free-rolling pitch rate found: not a steady pose.
        return None;
    }
    let r = c
        .evaluate_in_place(&pose, &rails, &motion(roll, yaw, w1))
        .unwrap();
    let right = r
        .side_patches(Side::Right)
        .map(|p| {
            (
                p.geometry.wheel_y,
                p.geometry.angle,
                p.geometry.rolling_radius,
                p.normal_force,
                p.creepages.longitudinal,
            )
        })
        .collect();
    let tot = r
        .side_patches(Side::Right)
        .fold(Vector3::zeros(), |a, p| a + p.force);
    let right_y_over_q = tot.y / tot.z;
    let left_radius = r
        .side_patches(Side::Left)
        .map(|p| p.geometry.rolling_radius)
        .next()
        .unwrap_or(f64::NAN);
    Some((
        Steady {
            roll,
            force: r.force,
            torque: r.torque,
            right,
            left_radius,
            right_y_over_q,
        },
        z,
        roll,
    ))
}

/// At the KEC's stationary pose the elastic contact sits where the rigid
/// planar contact of the real profiles sits (right wheel on the S1002 root
/// at -29.6 mm, r = 463.8 mm), whose rolling-radius difference (4.0 mm) is
/// far below the 2 b r0 / R = 6.9 mm that pure rolling on R = 100 m needs;
/// the outer wheel then slips (xi ~ +3e-3 at free rolling), and
/// the longitudinal creep forces give a yaw moment of about -2.0 kN m
/// (measured -2027 N m on 2026-12-18; asserted below -1 kN m)
/// turning the nose outward. The KEC's contact points at that y are on its
/// equivalent profile (right wheel -34.4 / -38.4 mm), not on the real one.
#[test]
fn kec_stationary_pose_has_the_rigid_rolling_radius_deficit() {
    let rigid = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
    .solve(KEC_Y)
    .unwrap();
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    let (s, _, _) = steady(&mut c, KEC_Y, KEC_YAW, (0.46 - 1e-4, -0.47e-3)).unwrap();
    assert_eq!(s.right.len(), 1, "right-wheel patches {:?}", s.right);
    let (wy, _, r_right, _, xi_right) = s.right[0];
    let rr = &rigid.right;
    assert!(
        (wy - rr.wheel_y).abs() < 0.5e-3 && (r_right - rr.rolling_radius).abs() < 0.1e-3,
        "elastic right contact at {:.2} mm r {:.3} mm, rigid {:.2} mm r {:.3} mm",
        wy * 1e3,
        r_right * 1e3,
        rr.wheel_y * 1e3,
        rr.rolling_radius * 1e3
    );
    let b = 0.75;
    let needed = 2.0 * b * 0.46 / RADIUS;
    let dr = r_right - s.left_radius;
    assert!(
        needed - dr > 2.5e-3,
        "rolling-radius difference {:.2} mm against {:.2} mm needed",
        dr * 1e3,
        needed * 1e3
    );
    // Free rolling: the pitch rate averages the two wheels' needs, so each
    // wheel misses by about half the deficit: xi_R ~ (needed - dr) / (2 r0).
    let xi_expected = (needed - dr) / (2.0 * 0.46);
    assert!(
        (xi_right - xi_expected).abs() < 0.2 * xi_expected,
        "right longitudinal creepage {xi_right:.3e}, deficit estimate {xi_expected:.3e}"
    );
    assert!(
        s.torque.z < -1.0e3,
        "yaw moment {:.0} N m (expected about -2.0 kN m, nose outward)",
        s.torque.z
    );
    eprintln!(
        "KEC pose: roll {:.3} mrad dr {:.2} mm (needed {:.2}) xi_R {:.2e} (est. {:.2e}) Fy {:.0} N Tz {:.0} N m",
        s.roll * 1e3,
        dr * 1e3,
        needed * 1e3,
        xi_right,
        xi_expected,
        s.force.y,
        s.torque.z
    );
}

/// No steady curving position on the tread/root branch: at every sampled
/// pose (y = -5.0..-6.8 mm, yaw 0 to -20 mrad, nose outward as in the runs,
/// free rolling) where the lateral contact force does not exceed the steady
/// demand m V^2 / R, the yaw moment is negative (about -0.2 to -2 kN m, it
/// turns the nose further outward); it only becomes positive where the right
/// contact has run up the conformal R13 root (angle 0.6 -> 0.8 rad between
/// y = -6.30 and -6.35 mm at yaw 0) or onto the 70 deg flange (at -20 mrad)
/// and the lateral force is 3-10 kN above the demand. So the elastic wheelset
/// keeps yawing outward while it bounces on the root, which is what the runs
/// show (yaw -12 -> -20 mrad at y = -6.0..-6.5 mm over 2.0-2.5 s before the
/// climb). Poses where the (z, roll) equilibrium does not converge (the root
/// contact point jumps) are skipped and counted.
#[test]
fn yaw_moment_turns_the_nose_outward_wherever_the_lateral_balance_holds() {
    let demand = MASS * V * V / RADIUS;
    let yaws: Vec<f64> = std::env::var("KEC_POSE_YAWS")
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|_| vec![0.0, -5.0, -10.0, -20.0]);
    for yaw_mrad in yaws {
        let yaw: f64 = yaw_mrad * 1e-3;
        let mut c = common::contact(NormalLaw::ELASTIC_1, true);
        let mut start = (0.46 - 1e-4, -0.47e-3);
        let (mut balanced, mut skipped, mut worst) = (0, 0, f64::NEG_INFINITY);
        let mut max_tz = f64::NEG_INFINITY;
        for k in 0..=36 {
            let y = -5.0e-3 - 0.05e-3 * k as f64;
            let Some((s, z, roll)) = steady(&mut c, y, yaw, start) else {
                skipped += 1;
                continue;
            };
            start = (z, roll);
            if std::env::var("KEC_POSE_TRACE").is_ok() {
                eprintln!(
                    "  yaw {yaw_mrad} y {:.2} mm: Fy {:.0} Tz {:.0} Y/Q {:.2} right {:.3?}",
                    y * 1e3,
                    s.force.y,
                    s.torque.z,
                    s.right_y_over_q,
                    s.right
                );
            }
            max_tz = max_tz.max(s.torque.z);
            if s.force.y <= demand {
                balanced += 1;
                worst = worst.max(s.torque.z);
                assert!(
                    s.torque.z < 0.0,
                    "yaw {yaw_mrad} mrad, y {:.2} mm: Fy {:.0} N <= demand {demand:.0} N with yaw moment {:.0} N m",
                    y * 1e3,
                    s.force.y,
                    s.torque.z
                );
            }
        }
        assert!(
            balanced >= 1,
            "yaw {yaw_mrad} mrad: no pose with Fy <= demand"
        );
        eprintln!(
            "yaw {yaw_mrad:5.1} mrad: {balanced} poses with Fy <= {demand:.0} N, largest yaw moment among them {worst:.0} N m (over all poses {max_tz:.0} N m); {skipped} poses without z/roll equilibrium"
        );
    }
}

/// Regression (the cold search failed at 3 of these 3321 poses, stopping the
/// R = 100 m run at t = 0.904 s with a cold search at every step): from the
/// scan minimum on the conformal R13 root (wheel y = -38.25 mm) the Newton
/// step of the reduced problem went to -40.44 mm on the flange flank where
/// theta/rail point cannot be solved, and the search gave up. It now halves
/// the step until the trial point solves. Grid of (z, roll) around the run's
/// failing pose (y = -6.332 mm, yaw = -3.167 mrad).
#[test]
fn search_newton_backs_off_from_an_unsolvable_flange_step() {
    let rails = RailIrregularitySample::default();
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    let y = -0.00633213516119767;
    let yaw = -0.003167210384112877;
    let mut fails = Vec::new();
    let mut n = 0;
    for iz in -40..=40 {
        for ir in -20..=20 {
            let pose = WheelsetPose3d {
                y,
                z: 0.46 + 0.2e-3 + iz as f64 * 0.01e-3,
                roll: -0.7e-3 + ir as f64 * 0.05e-3,
                yaw,
            };
            c.reset_warm_start();
            n += 1;
            match c.evaluate_in_place(&pose, &rails, &motion(pose.roll, yaw, 21.6)) {
                Ok(r) => assert!(r.force.iter().all(|f| f.is_finite())),
                Err(e) => fails.push(format!("{pose:?}: {e}")),
            }
        }
    }
    assert!(
        fails.is_empty(),
        "{} of {n} cold searches fail, first: {}",
        fails.len(),
        fails[0]
    );
}
