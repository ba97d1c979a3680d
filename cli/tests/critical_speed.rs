//! `railkec critical-speed` against the analytic case: a single wheelset
//! with conical wheels (conicity 0.05, on UIC60 at 1:40) on lateral and yaw
//! springs to a frame moving with it at constant speed (two bushings to the
//! `track` frame at y = +-1 m, 0.5 MN/m longitudinally and laterally, no
//! damping), from a 1 mm lateral offset.
//!
//! The independent prediction is Wickens' linear wheelset (the model of
//! contact-kec/tests/limit_cycle.rs): lateral and yaw equations with
//! Kalker's linear coefficients f11, f22 from the Hertz patch of the centred
//! contact, the equivalent conicity of the pair's contact lookup table at
//! 1 mm, the gravitational stiffness W d2z/dy2 of the table, no spin creep;
//! critical where the largest real part of the eigenvalues crosses zero.
//! Nothing of it comes from the simulation: the profiles go through
//! `wheel_rail` only.

mod common;

use std::path::{Path, PathBuf};

use common::railkec;
use nalgebra::Matrix4;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::creep::KalkerCoefficients;
use wheel_rail::hertz::{
    ElasticMaterial, HertzGeometry, PrincipalCurvatures, combined_creep_material, contact_modulus,
    wheel_longitudinal_curvature,
};
use wheel_rail::io::{ProfileFileOptions, load_profile};
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;

const MASS: f64 = 1109.0;
const IZ: f64 = 605.9;
const IY: f64 = 61.6;
const G: f64 = 9.81;
const K_SPRING: f64 = 0.5e6;
const Y_SPRING: f64 = 1.0;
const CONICITY: f64 = 0.05;
const MU: f64 = 0.3;
const POISSON: f64 = 0.3;

fn workdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railkec-cs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A conical wheel over the whole profile (no flange): radius r0 - lambda y.
fn write_cone(dir: &Path) -> PathBuf {
    let mut s =
        format!("# conical wheel, conicity {CONICITY}\n# z: down\n# units: mm\ny_mm,z_mm\n");
    let mut y = -70.0;
    while y <= 60.0 + 1e-9 {
        s.push_str(&format!("{y:.3},{:.6}\n", -CONICITY * y));
        y += 0.5;
    }
    let p = dir.join("cone.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn write_scenario(dir: &Path) -> PathBuf {
    write_cone(dir);
    let springs: String = [("left", 1.0), ("right", -1.0)]
        .iter()
        .map(|(n, y)| {
            let y = y * Y_SPRING;
            format!(
                r#"
[[suspension]]
name = "spring_{n}"
body1 = "wheelset"
point1_m = [0.0, {y}, 0.0]
body2 = "track"
point2_m = [0.0, {y}, 0.46]
kx_n_per_m = {K_SPRING}
ky_n_per_m = {K_SPRING}
kz_n_per_m = 0.0
"#
            )
        })
        .collect();
    let text = format!(
        r#"
[scenario]
name = "cone_on_springs"
end_time_s = 12.0

[track]
[[track.segment]]
type = "tangent"
length_m = 2500.0

[wheel_rail]
wheel = "cone.csv"
rail = "uic60"

[contact]
method = "kec"
friction = {MU}
poisson = {POISSON}

[[body]]
name = "wheelset"
type = "wheelset"
mass_kg = {MASS}
inertia_kg_m2 = [605.9, 61.6, {IZ}]
y_mm = 1.0
{springs}
[motion]
speed_m_s = 50.0
start_s_m = 2.0
"#
    );
    let p = dir.join("cone_on_springs.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Wheelset of Wickens: states (y, psi, y', psi'),
///
/// ```text
/// m y''     = -(k_y + k_g) y - 2 f22 (y'/V - psi)
/// I_z psi'' = -k_psi psi - 2 f11 (b lambda y / r0 + b^2 psi' / V)
/// ```
#[derive(Clone, Copy)]
struct Linear {
    /// Roll per lateral displacement of the allowed motion, rad/m (CLT).
    roll_per_y: f64,
    /// Whether the gyroscopic coupling of the spin with the kinematic roll
    /// is included.
    gyroscopic: bool,
    f11: f64,
    f22: f64,
    conicity: f64,
    k_g: f64,
    b: f64,
    r0: f64,
}

impl Linear {
    /// Largest real part of the eigenvalues (1/s) and its frequency (Hz) at `v`.
    fn growth(&self, v: f64) -> (f64, f64) {
        let (ky, kpsi) = (2.0 * K_SPRING, 2.0 * K_SPRING * Y_SPRING * Y_SPRING);
        // Spin angular momentum I_y V / r0 turned by the roll rate rho y'.
        let h = if self.gyroscopic {
            IY * v / self.r0 * self.roll_per_y
        } else {
            0.0
        };
        let a = Matrix4::new(
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -(ky + self.k_g) / MASS,
            2.0 * self.f22 / MASS,
            -2.0 * self.f22 / (MASS * v),
            h / MASS,
            -2.0 * self.f11 * self.b * self.conicity / (self.r0 * IZ),
            -kpsi / IZ,
            -h / IZ,
            -2.0 * self.f11 * self.b * self.b / (IZ * v),
        );
        let ev = a.complex_eigenvalues();
        let best = ev.iter().max_by(|p, q| p.re.total_cmp(&q.re)).unwrap();
        (best.re, best.im.abs() / std::f64::consts::TAU)
    }

    /// Speed where the largest real part equals `rate`, m/s (bisection).
    fn speed_at_rate(&self, rate: f64) -> f64 {
        let (mut lo, mut hi) = (1.0, 400.0);
        assert!(self.growth(lo).0 < rate && self.growth(hi).0 > rate);
        for _ in 0..80 {
            let m = 0.5 * (lo + hi);
            if self.growth(m).0 < rate {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    }
}

/// The linear model from the profiles alone.
fn linear_model(dir: &Path) -> Linear {
    let wheel = load_profile(&dir.join("cone.csv"), ProfileFileOptions::default()).unwrap();
    let pair = WheelRailPair::new(
        wheel,
        wheel_rail::builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap();
    let clt = ContactLookupTable::build(&pair, -4e-3, 4e-3, 0.02e-3).unwrap();
    let conicity = wheel_rail::conicity::equivalent_conicity_clt(&clt, 1e-3).unwrap();
    let c0 = clt.evaluate(0.0);
    let h = 0.2e-3;
    let k_g = MASS * G * (clt.evaluate(h).dz_dy - clt.evaluate(-h).dz_dy) / (2.0 * h);
    let p = c0.left;
    let steel = ElasticMaterial::new(210e9, POISSON).unwrap();
    let mut curv = PrincipalCurvatures {
        wheel_longitudinal: wheel_longitudinal_curvature(p.rolling_radius, p.angle),
        wheel_lateral: p.wheel_curvature,
        rail_longitudinal: 0.0,
        rail_lateral: p.rail_curvature,
    };
    // The creep law's floor on B (hertz_min_b_per_m, default 1/m).
    if 0.5 * (curv.wheel_lateral + curv.rail_lateral) < 1.0 {
        curv.rail_lateral = 2.0 - curv.wheel_lateral;
    }
    let geo = HertzGeometry::from_curvatures(&curv).unwrap();
    let normal = 0.5 * MASS * G / p.angle.cos();
    let hc = geo.contact(normal, contact_modulus(&steel, &steel));
    let (gm, nu) = combined_creep_material(&steel, &steel);
    let k = KalkerCoefficients::interpolate(hc.a / hc.b, nu);
    Linear {
        roll_per_y: c0.droll_dy,
        gyroscopic: true,
        f11: gm * hc.a * hc.b * k.c11,
        f22: gm * hc.a * hc.b * k.c22,
        conicity,
        k_g,
        b: 0.5 * (c0.left.point[0] - c0.right.point[0]),
        r0: p.rolling_radius,
    }
}

/// The command's critical speed of the cone wheelset is Wickens' linear
/// critical speed within 3 %, and the oscillation just above it has the
/// linear model's frequency within 5 %.
#[test]
fn cone_wheelset_critical_speed_is_wickens_linear_one() {
    let dir = workdir("cone");
    let scenario = write_scenario(&dir);
    let lin = linear_model(&dir);
    let vc = lin.speed_at_rate(0.0);
    let vc_plain = Linear {
        gyroscopic: false,
        ..lin
    }
    .speed_at_rate(0.0);
    eprintln!(
        "without the gyroscopic terms: {vc_plain:.2} m/s; roll per y {:.4} rad/m",
        lin.roll_per_y
    );
    let (_, f_lin) = lin.growth(vc);
    // The command calls a run decaying while its envelope falls faster than
    // 0.05 1/s: the speed where the linear model's rate is -0.05 1/s.
    let v_rate = lin.speed_at_rate(-0.05);
    eprintln!(
        "linear: conicity {:.4}, f11 {:.3e} N, f22 {:.3e} N, k_g {:.3e} N/m, b {:.4} m, r0 {:.4} m: V_crit {vc:.2} m/s at {f_lin:.2} Hz (rate -0.05 1/s at {v_rate:.2} m/s)",
        lin.conicity, lin.f11, lin.f22, lin.k_g, lin.b, lin.r0
    );
    let out = dir.join("out");
    let assert = railkec()
        .args(["critical-speed"])
        .arg(&scenario)
        .args([
            "--v-min",
            &format!("{}", (0.75 * vc).round()),
            "--v-max",
            &format!("{}", (1.25 * vc).round()),
            "--steps",
            "6",
            "--tol",
            "0.5",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
    eprintln!("{stdout}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("critical_speed.json")).unwrap())
            .unwrap();
    assert_eq!(j["status"], "found", "{j}");
    let v = j["critical_speed_m_s"].as_f64().unwrap();
    let hi = j["bracket_m_s"][1].as_f64().unwrap();
    eprintln!(
        "command: {v:.2} m/s, linear {vc:.2} m/s ({:+.2} %)",
        100.0 * (v / vc - 1.0)
    );
    assert!((v / vc - 1.0).abs() < 0.03, "{v} vs {vc}");
    // The frequency of the lowest unstable run.
    let csv = std::fs::read_to_string(out.join("critical_speed.csv")).unwrap();
    let row = csv
        .lines()
        .skip(1)
        .find(|l| {
            l.split(',')
                .next()
                .and_then(|s| s.parse::<f64>().ok())
                .is_some_and(|s| (s - hi).abs() < 1e-6)
        })
        .expect("the unstable end's row");
    let cols: Vec<&str> = row.split(',').collect();
    let f: f64 = cols[6].parse().unwrap();
    eprintln!(
        "frequency at {hi:.2} m/s: {f:.3} Hz (linear {:.3} Hz)",
        lin.growth(hi).1
    );
    assert!((f / lin.growth(hi).1 - 1.0).abs() < 0.05, "{f} Hz");
    assert!(out.join("critical_speed.png").exists());
}

/// Bad arguments and a track too short for the speeds are refused with the
/// option named, before any run.
#[test]
fn bad_arguments_and_short_track_are_named() {
    let dir = workdir("bad");
    let scenario = write_scenario(&dir);
    for (args, needle) in [
        (vec!["--v-min", "50", "--v-max", "40"], "--v-max"),
        (vec!["--steps", "1"], "--steps"),
        (vec!["--tol", "0"], "--tol"),
        (vec!["--jobs", "0"], "--jobs"),
        (vec!["--window", "7"], "--window"),
        (vec!["--v-max", "300"], "lengthen the tangent"),
        (vec!["--set", "motion.speed_m_s=-3"], "speed_m_s"),
        (vec!["--set", "body[wheelset].y_mm=0"], "--offset-mm"),
    ] {
        let a = railkec()
            .arg("critical-speed")
            .arg(&scenario)
            .args(&args)
            .arg("--out")
            .arg(dir.join("o"))
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
