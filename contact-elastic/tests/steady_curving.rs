//! Does a steady curving state of the free elastic-1 wheelset on R = 100 m
//! exist (issue 6)? Quasi-static map with the full steady motion. Answer:
//! no, not for yaw 0 to -50 mrad; the runs' yaw drift is the yaw rate that
//! balances the yaw moment instead.
//!
//! A steady state of scenarios/wheelset_r100.toml (no suspension, s driven
//! at V, every other coordinate free) is a pose (y, z, roll, yaw) and a pitch
//! rate w, constant in the track frame, with the absolute yaw rate V/R. Its
//! conditions, with the contact force F and torque T about the wheelset
//! centre (track axes) evaluated with that motion, creep included:
//!
//! * vertical: F_z = m g;
//! * lateral: F_y = m V^2 (R - y) / R^2 (centripetal, towards +Y of the
//!   left curve);
//! * torque = dH/dt = Omega e_z x H with H = I_y w a + I_x (Omega e_z -
//!   (Omega e_z . a) a) + I_y (Omega e_z . a) a, a the rolled and yawed
//!   axle: zero along the axle (free rolling), the gyroscopic
//!   Omega (I_y w + (I_y - I_x) Omega sin roll) cos roll (about 133 N m)
//!   about the horizontal e_z x a, zero about e_z (yaw balance).
//!
//! For a given (y, yaw) [`solve`] finds (z, roll, w) from the vertical,
//! gyroscopic and free-rolling conditions (damped Newton, central-difference
//! Jacobian); [`lateral_roots`] scans y in fine steps at one yaw, bisects
//! every sign change of the lateral balance to 1 nm and reports the yaw
//! moment T_z there. An equilibrium is a sign change of T_z along that
//! lateral-balance curve.
//!
//! Map (`steady_curving_map`, y = -5.0..-6.8 mm in 2 um steps, one balance
//! per yaw; the search fix of tests/search.rs's flank regression makes F_y
//! continuous in y):
//!
//! | yaw mrad | y mm | T_z N m | right wheel |
//! | ---: | ---: | ---: | --- |
//! | 0 | -5.643 | -2093 | root -29.9 mm (0.35 rad), 6.06 kN |
//! | -5 | -6.289 | -349 | root -33.5 mm (0.60 rad), 6.46 kN |
//! | -10 | -6.231 | -218 | root 5.47 kN + flank -38.45 mm (1.22 rad, lead 13 mm) 1.19 kN |
//! | -15 | -6.199 | -158 | root 5.12 kN + flank (lead 19 mm) 1.61 kN |
//! | -20 | -6.150 | -128 | root 4.85 kN + flank (lead 26 mm) 1.95 kN |
//! | -30 | -6.003 | -93 | root 4.47 kN + flank (lead 39 mm) 2.44 kN |
//! | -40 | -5.792 | -69 | root 4.25 kN + flank (lead 52 mm) 2.76 kN |
//! | -45 | -5.666 | -63 | |
//! | -50 | -5.528 | -63 | tread -17.0 mm 2.75 kN + root 1.00 kN + flank (lead 65 mm) 3.60 kN |
//!
//! At -55 and -60 mrad no (z, roll, w) balance converges at any y. Positive
//! yaw has no balance in y = -5.0..-6.8 mm. The yaw moment approaches zero
//! from below as the saturated lateral creep (eta ~ -yaw) takes the
//! longitudinal creep force's share of mu N, but does not cross it: the
//! flank's rolling radius (472-476 mm) and lead do not make up for the
//! rolling-radius deficit of the real profiles (tests/kec_pose.rs). With the
//! yaw rate 15.9 mrad/s below V/R the moment at yaw -15 mrad vanishes
//! at y = -6.199 mm: the runs' state (`the_runs_yaw_drift_...`, computed).

mod common;

use contact_elastic::{ElasticWheelsetContact, NormalLaw, WheelsetMotion, WheelsetPose3d};
use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

const V: f64 = common::R100_SPEED;
const RADIUS: f64 = common::R100_RADIUS;
const MASS: f64 = common::R100_MASS;
const G: f64 = 9.81;
const I_X: f64 = 605.9;
const I_Y: f64 = 61.6;
/// Absolute yaw rate of a steady state, rad/s.
const OMEGA: f64 = V / RADIUS;

fn axle(roll: f64, yaw: f64) -> Vector3<f64> {
    Vector3::new(-yaw.sin() * roll.cos(), yaw.cos() * roll.cos(), roll.sin())
}

/// Steady curving motion: centre velocity along the track at the wheelset's
/// radius (R - y), spin `w` about the axle, absolute yaw rate `omega` (V/R
/// for a steady state; lower for the runs' drifting states).
fn motion(y: f64, roll: f64, yaw: f64, w: f64, omega: f64) -> WheelsetMotion {
    WheelsetMotion {
        velocity: Vector3::new(V * (1.0 - y / RADIUS), 0.0, 0.0),
        angular_velocity: axle(roll, yaw) * w + Vector3::new(0.0, 0.0, omega),
    }
}

/// Lateral demand m V^2 (R - y) / R^2, N.
fn demand(y: f64) -> f64 {
    MASS * V * V * (RADIUS - y) / (RADIUS * RADIUS)
}

/// One patch of a steady state.
#[derive(Debug, Clone, Copy)]
#[allow(dead_code)]
struct Patch {
    side: Side,
    wheel_y: f64,
    angle: f64,
    radius: f64,
    lead: f64,
    normal: f64,
    xi: f64,
    eta: f64,
    phi: f64,
    /// Total force on the wheel, track axes.
    force: Vector3<f64>,
    /// Tangential force along the patch's rolling and lateral axes.
    fx: f64,
    fy: f64,
}

#[derive(Debug, Clone)]
struct Steady {
    y: f64,
    yaw: f64,
    z: f64,
    roll: f64,
    w: f64,
    force: Vector3<f64>,
    torque: Vector3<f64>,
    patches: Vec<Patch>,
}

impl Steady {
    fn lateral_excess(&self) -> f64 {
        self.force.y - demand(self.y)
    }
    fn describe(&self) -> String {
        let mut s = format!(
            "y {:.4} mm yaw {:.1} mrad z-r0 {:.4} mm roll {:.3} mrad w {:.4}: Fy-dem {:.0} N Tz {:.0} N m Fx {:.0} N |",
            self.y * 1e3,
            self.yaw * 1e3,
            (self.z - 0.46) * 1e3,
            self.roll * 1e3,
            self.w,
            self.lateral_excess(),
            self.torque.z,
            self.force.x
        );
        for p in &self.patches {
            s += &format!(
                " {}{:.2}mm g{:.3} r{:.2} x{:.2} N{:.0} xi{:.2e} eta{:.2e} phi{:.2} F({:.0},{:.0},{:.0}) |",
                if p.side == Side::Left { "L" } else { "R" },
                p.wheel_y * 1e3,
                p.angle,
                p.radius * 1e3,
                p.lead * 1e3,
                p.normal,
                p.xi,
                p.eta,
                p.phi,
                p.force.x,
                p.force.y,
                p.force.z
            );
        }
        s
    }
}

/// Residuals of the vertical, gyroscopic-roll and free-rolling conditions
/// (scaled by m g and m g r0) with force and torque.
fn residual(
    c: &mut ElasticWheelsetContact,
    (y, yaw, om): (f64, f64, f64),
    x: [f64; 3],
) -> ([f64; 3], Vector3<f64>, Vector3<f64>) {
    let [z, roll, w] = x;
    let pose = WheelsetPose3d { y, z, roll, yaw };
    let r = c
        .evaluate_in_place(
            &pose,
            &RailIrregularitySample::default(),
            &motion(y, roll, yaw, w, om),
        )
        .unwrap();
    let a = axle(roll, yaw);
    let e = Vector3::z().cross(&a);
    let gyro = om * (I_Y * w + (I_Y - I_X) * om * roll.sin());
    let wg = MASS * G;
    (
        [
            (r.force.z - wg) / wg,
            (r.torque.dot(&e) - gyro * e.norm()) / (wg * 0.46),
            r.torque.dot(&a) / (wg * 0.46),
        ],
        r.force,
        r.torque,
    )
}

fn norm(r: &[f64; 3]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// (z, roll, w) of the steady state at (y, yaw) and yaw rate `om` from `guess`.
fn solve(
    c: &mut ElasticWheelsetContact,
    y: f64,
    yaw: f64,
    om: f64,
    guess: [f64; 3],
) -> Option<Steady> {
    let at = (y, yaw, om);
    let h = [1e-9, 1e-8, 1e-5];
    let mut x = guess;
    let (mut r, _, _) = residual(c, at, x);
    for _ in 0..60 {
        if norm(&r) < 1e-10 {
            let (_, force, torque) = residual(c, at, x);
            let patches = c
                .last()
                .patches()
                .map(|p| Patch {
                    side: p.side,
                    wheel_y: p.geometry.wheel_y,
                    angle: p.geometry.angle,
                    radius: p.geometry.rolling_radius,
                    lead: p.geometry.longitudinal_offset,
                    normal: p.normal_force,
                    xi: p.creepages.longitudinal,
                    eta: p.creepages.lateral,
                    phi: p.creepages.spin,
                    force: p.force,
                    fx: p.tangential.fx,
                    fy: p.tangential.fy,
                })
                .collect();
            return Some(Steady {
                y,
                yaw,
                z: x[0],
                roll: x[1],
                w: x[2],
                force,
                torque,
                patches,
            });
        }
        let mut j = nalgebra::Matrix3::zeros();
        for k in 0..3 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h[k];
            xm[k] -= h[k];
            let (rp, _, _) = residual(c, at, xp);
            let (rm, _, _) = residual(c, at, xm);
            for i in 0..3 {
                j[(i, k)] = (rp[i] - rm[i]) / (2.0 * h[k]);
            }
        }
        let d = j.lu().solve(&Vector3::from(r))?;
        // At most 20 um, 0.2 mrad, 0.05 rad/s per step; then halve while the
        // residual does not decrease.
        let s = (d[0].abs() / 2e-5)
            .max(d[1].abs() / 2e-4)
            .max(d[2].abs() / 5e-2)
            .max(1.0);
        let mut t = 1.0 / s;
        let mut accepted = false;
        for _ in 0..20 {
            let xn = [x[0] - t * d[0], x[1] - t * d[1], x[2] - t * d[2]];
            let (rn, _, _) = residual(c, at, xn);
            if norm(&rn) < norm(&r) {
                x = xn;
                r = rn;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}

/// Scans y from `y0` down to `y1` in steps `dy` at `yaw` (yaw rate `om`)
/// and returns every root of the lateral balance (bisection to 1 nm) and
/// the number of scan points where (z, roll, w) did not converge.
fn lateral_roots(
    c: &mut ElasticWheelsetContact,
    yaw: f64,
    om: f64,
    (y0, y1, dy): (f64, f64, f64),
    trace: bool,
) -> (Vec<Steady>, usize) {
    let mut guess = [0.46 - 1e-4, -0.5e-3, V / 0.46];
    let mut prev: Option<Steady> = None;
    let mut roots = Vec::new();
    let mut skipped = 0;
    let n = ((y0 - y1) / dy).round() as usize;
    for k in 0..=n {
        let y = y0 - dy * k as f64;
        let Some(s) = solve(c, y, yaw, om, guess) else {
            skipped += 1;
            if trace {
                eprintln!("  y {:.4} mm: no (z, roll, w) solution", y * 1e3);
            }
            continue;
        };
        guess = [s.z, s.roll, s.w];
        if trace {
            eprintln!("  {}", s.describe());
        }
        if let Some(p) = &prev
            && p.lateral_excess().signum() != s.lateral_excess().signum()
        {
            let (mut a, mut b) = (p.clone(), s.clone());
            while (a.y - b.y).abs() > 1e-9 {
                let ym = 0.5 * (a.y + b.y);
                let Some(m) = solve(c, ym, yaw, om, [a.z, a.roll, a.w]) else {
                    break;
                };
                if m.lateral_excess().signum() == a.lateral_excess().signum() {
                    a = m;
                } else {
                    b = m;
                }
            }
            roots.push(if a.lateral_excess().abs() < b.lateral_excess().abs() {
                a
            } else {
                b
            });
        }
        prev = Some(s);
    }
    (roots, skipped)
}

fn env_list(name: &str, default: &[f64]) -> Vec<f64> {
    std::env::var(name)
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|_| default.to_vec())
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// No steady curving state: along the lateral balance the yaw moment is
/// negative (nose further outward) at every yaw from 0 to -40 mrad, rising
/// from -2.1 kN m at 0 to -69 N m at -40 mrad (the full map in the module
/// docs). The bracket is found on a 10 um scan of y = -5.5..-6.5 mm and
/// bisected; with the flank zone found before it touches (tests/search.rs)
/// the lateral force is continuous in y, so no balance is jumped over.
#[test]
fn no_steady_curving_state_yaw_moment_stays_negative_under_lateral_balance() {
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    // (yaw mrad, largest admissible yaw moment N m): measured -2093, -218,
    // -128, -69.
    for (yaw_mrad, bound) in [
        (0.0, -1500.0),
        (-10.0, -150.0),
        (-20.0, -90.0),
        (-40.0, -40.0),
    ] {
        let (roots, _) = lateral_roots(
            &mut c,
            yaw_mrad * 1e-3,
            OMEGA,
            (-5.5e-3, -6.5e-3, 1e-5),
            false,
        );
        assert!(!roots.is_empty(), "yaw {yaw_mrad} mrad: no lateral balance");
        for r in &roots {
            assert!(
                r.lateral_excess().abs() < 1.0,
                "yaw {yaw_mrad} mrad: bisection stopped off the balance: {}",
                r.describe()
            );
            assert!(
                r.torque.z < bound,
                "yaw {yaw_mrad} mrad: yaw moment {:.0} N m >= {bound} N m at the lateral balance: {}",
                r.torque.z,
                r.describe()
            );
        }
        eprintln!("{}", roots[0].describe());
    }
}

/// What the runs do instead: the yaw moment vanishes on the lateral balance
/// when the absolute yaw rate is below V/R by a deficit computed here
/// (secant on the deficit, lateral balance bisected at each; 15.91 mrad/s
/// at yaw -15 mrad, y = -6.199 mm, on 2026-12-18), so the yaw relative to
/// the track ramps at that rate while y stays on the flange root. The
/// elastic-1 run (curve_run.rs, scenario layout) passes yaw -15 mrad at
/// 3.73 s drifting at -16.14 mrad/s at y = -6.193 mm: the pins in
/// tests/common, which this test and the run's test are both held to.
#[test]
fn the_runs_yaw_drift_is_the_yaw_rate_that_balances_the_yaw_moment() {
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    let yaw = -15e-3;
    let at = |c: &mut ElasticWheelsetContact, om: f64| {
        let (roots, _) = lateral_roots(c, yaw, om, (-6.10e-3, -6.30e-3, 1e-5), false);
        assert_eq!(roots.len(), 1, "yaw rate {om}: roots {roots:?}");
        roots[0].clone()
    };
    let steady = at(&mut c, OMEGA);
    eprintln!("{}", steady.describe());
    assert!(steady.torque.z < -100.0, "{}", steady.describe());
    // Secant on the yaw-rate deficit d (absolute yaw rate V/R - d) for a
    // zero yaw moment at the lateral balance.
    let (mut d0, mut d1) = (0.0, 0.02);
    let (mut m0, mut m1) = (steady.torque.z, at(&mut c, OMEGA - d1).torque.z);
    for _ in 0..20 {
        if m1.abs() < 1.0 {
            break;
        }
        let d2 = d1 - m1 * (d1 - d0) / (m1 - m0);
        (d0, m0) = (d1, m1);
        d1 = d2;
        m1 = at(&mut c, OMEGA - d1).torque.z;
    }
    let drifting = at(&mut c, OMEGA - d1);
    eprintln!("deficit {:.3} mrad/s: {}", d1 * 1e3, drifting.describe());
    assert!(drifting.torque.z.abs() < 1.0, "{}", drifting.describe());
    // The run: the same drift and lateral offset where its yaw passes
    // -15 mrad (pins measured by curve_run.rs, which checks the run).
    let (tol_rate, tol_y) = common::R100_ELASTIC_PIN_TOL;
    assert!(
        (-d1 - common::R100_ELASTIC_DRIFT_AT_15_MRAD).abs() < tol_rate,
        "balancing yaw rate {:.2} mrad/s relative to the track, the run's {:.2}",
        -d1 * 1e3,
        common::R100_ELASTIC_DRIFT_AT_15_MRAD * 1e3
    );
    assert!(
        (drifting.y - common::R100_ELASTIC_Y_AT_15_MRAD).abs() < tol_y,
        "balance at y = {:.4} mm, the run at {:.4} mm",
        drifting.y * 1e3,
        common::R100_ELASTIC_Y_AT_15_MRAD * 1e3
    );
}

/// The map: `STEADY_YAWS` (mrad, comma separated), `STEADY_Y0`, `STEADY_Y1`,
/// `STEADY_DY` (mm), `STEADY_YAW_RATE` (rad/s, default V/R), `STEADY_TRACE`.
#[test]
#[ignore = "map over yaw and fine y: about 10 s per yaw in release"]
fn steady_curving_map() {
    let yaws = env_list(
        "STEADY_YAWS",
        &(0..=10).map(|k| -5.0 * k as f64).collect::<Vec<_>>(),
    );
    let y0 = env_f64("STEADY_Y0", -5.0) * 1e-3;
    let y1 = env_f64("STEADY_Y1", -6.8) * 1e-3;
    let dy = env_f64("STEADY_DY", 0.002) * 1e-3;
    let om = env_f64("STEADY_YAW_RATE", OMEGA);
    let trace = std::env::var("STEADY_TRACE").is_ok();
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    for yaw_mrad in yaws {
        let (roots, skipped) = lateral_roots(&mut c, yaw_mrad * 1e-3, om, (y0, y1, dy), trace);
        eprintln!(
            "yaw {yaw_mrad:.1} mrad: {} lateral roots, {skipped} scan points without (z, roll, w)",
            roots.len()
        );
        for r in &roots {
            eprintln!("    {}", r.describe());
        }
    }
}

/// The creepages of every patch of a steady state with a flank contact
/// (yaw -15 mrad: the flank point leads the axle by 19 mm, spin 2 rad/m)
/// against an independent rigid-body computation: the wheel's material
/// point at the patch is moved through the steady motion (spin about the
/// axle in the track frame, the track frame turning about the curve centre
/// at V/R) and differentiated in time; the angular velocity comes from the
/// rotation matrices the same way. The rail is fixed, so these are the
/// creepages of the patch frame.
#[test]
fn flank_creepages_match_the_material_point_velocity() {
    use nalgebra::{Matrix3, Rotation3};
    let mut c = common::contact(NormalLaw::ELASTIC_1, true);
    let (y, yaw) = (-6.24e-3, -15e-3);
    let s = solve(&mut c, y, yaw, OMEGA, [0.46 + 0.19e-3, -0.67e-3, 21.605]).unwrap();
    let pose = WheelsetPose3d {
        y,
        z: s.z,
        roll: s.roll,
        yaw,
    };
    let m = motion(y, s.roll, yaw, s.w, OMEGA);
    let res = *c
        .evaluate_in_place(&pose, &RailIrregularitySample::default(), &m)
        .unwrap();
    let flank = res
        .patches()
        .find(|p| p.geometry.angle > 1.0)
        .expect("a flank patch");
    assert!(
        flank.geometry.longitudinal_offset > 0.015,
        "{:?}",
        flank.geometry
    );
    let centre = Vector3::new(0.0, y, s.z);
    let curve_centre = Vector3::new(0.0, RADIUS, 0.0);
    let a = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), s.roll);
    let rot = |t: f64| -> Matrix3<f64> {
        (Rotation3::from_axis_angle(&Vector3::z_axis(), OMEGA * t)
            * a
            * Rotation3::from_axis_angle(&Vector3::y_axis(), s.w * t))
        .into_inner()
    };
    let h = 1e-6;
    let dr = (rot(h) - rot(-h)) / (2.0 * h);
    let wx = dr * rot(0.0).transpose();
    let omega = Vector3::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]);
    let speed = m.velocity.x;
    for p in res.patches() {
        let body = a.inverse() * (p.geometry.wheel_point - centre);
        let x = |t: f64| {
            Rotation3::from_axis_angle(&Vector3::z_axis(), OMEGA * t) * (centre - curve_centre)
                + curve_centre
                + rot(t) * body
        };
        let v = (x(h) - x(-h)) / (2.0 * h);
        let f = &p.frame;
        let (xi, eta, phi) = (
            v.dot(&f.tangent_x) / speed,
            v.dot(&f.tangent_y) / speed,
            omega.dot(&f.normal) / speed,
        );
        let cr = &p.creepages;
        assert!(
            (xi - cr.longitudinal).abs() < 1e-7
                && (eta - cr.lateral).abs() < 1e-7
                && (phi - cr.spin).abs() < 1e-6,
            "patch at {:.2} mm: element ({:.4e}, {:.4e}, {:.4}) rigid body ({xi:.4e}, {eta:.4e}, {phi:.4})",
            p.geometry.wheel_y * 1e3,
            cr.longitudinal,
            cr.lateral,
            cr.spin
        );
    }
}
