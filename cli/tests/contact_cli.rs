//! `railkec contact` through its CSV output, against independent references:
//! Hertz's classical table of m, n (a cylindrical wheel on crowned rails of
//! chosen radii, so the curvature ratio hits a table entry), the
//! cylinder-on-plane line-contact limit, `railkec clt`'s contact points at
//! zero yaw, the equal-load and free-rolling conditions recomputed from the
//! per-patch forces, Kalker's linear theory at small creepage and Coulomb
//! saturation of Polach; and the command's error handling.

mod common;

use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use common::railkec;
use predicates::prelude::*;
use wheel_rail::creep::KalkerCoefficients;

/// The issue's fixed leading columns.
const ISSUE_COLUMNS: &str = "y_mm,yaw_mrad,wheel,patch,track_y_mm,wheel_y_mm,rail_y_mm,angle_rad,radius_mm,approach_mm,fn_n,a_mm,b_mm,pmax_mpa,cx,cy,spin_rad_per_m,fx_n,fy_n,mz_nm";

/// Benchmark material: G = 82 GPa, nu = 0.28, E = 2 G (1 + nu);
/// E* = E / (2 (1 - nu^2)) for two equal bodies.
const G: f64 = 82e9;
const NU: f64 = 0.28;

fn e_star() -> f64 {
    let e = 2.0 * G * (1.0 + NU);
    e / (2.0 * (1.0 - NU * NU))
}

fn tmp(name: &str) -> PathBuf {
    common::scratch("contact_cli").join(name)
}

/// A cylindrical wheel profile (z = 0 over the whole width), mm, z up.
fn cylinder_wheel() -> PathBuf {
    let p = tmp("cylinder_wheel.csv");
    let mut s = String::from("# z: up\n# units: mm\ny_mm,z_mm\n");
    for i in 0..=1300 {
        s.push_str(&format!("{:.4},0\n", -70.0 + 0.1 * i as f64));
    }
    common::write_atomic(&p, s);
    p
}

/// A rail head crowned with radius `r_mm` over |y| <= 30 mm, then falling
/// away (continuous slope) to the sides down to 20 mm below the top.
fn crowned_rail(r_mm: f64) -> PathBuf {
    let p = tmp(&format!("crowned_rail_{r_mm:.3}.csv"));
    let mut s = String::from("# z: up\n# units: mm\ny_mm,z_mm\n");
    let yc = 30.0_f64;
    let crown = |y: f64| -(r_mm - (r_mm * r_mm - y * y).sqrt());
    let zc = crown(yc);
    let sc = -yc / (r_mm * r_mm - yc * yc).sqrt();
    for i in 0..=800 {
        let y = -40.0 + 0.1 * i as f64;
        let d = y.abs() - yc;
        let z = if d <= 0.0 {
            crown(y)
        } else {
            zc + sc * d - d * d
        };
        s.push_str(&format!("{y:.4},{z:.12}\n"));
    }
    common::write_atomic(&p, s);
    p
}

/// Rows of a CSV as maps from column name to text.
fn read_csv(path: &Path) -> (String, Vec<HashMap<String, String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let names: Vec<String> = header.split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| {
            names
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect();
    (header, rows)
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("column {col} = {:?}", row[col]))
}

fn contact(args: &[&str], out: &Path) -> Vec<HashMap<String, String>> {
    railkec()
        .arg("contact")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .assert()
        .success();
    let (header, rows) = read_csv(out);
    assert!(
        header.starts_with(ISSUE_COLUMNS),
        "CSV header must start with the issue's columns: {header}"
    );
    rows
}

/// `railkec contact` of the cylindrical wheel on a rail crowned with radius
/// `r_mm` (no cant, centred, 10 kN per wheel) with `extra` options; the
/// rows of its CSV `name`.
fn on_crown(r_mm: f64, extra: &[&str], name: &str) -> Vec<HashMap<String, String>> {
    let (wheel, rail) = (cylinder_wheel(), crowned_rail(r_mm));
    let mut args = vec![
        "--wheel",
        wheel.to_str().unwrap(),
        "--rail",
        rail.to_str().unwrap(),
        "--cant",
        "0",
        "--y",
        "0",
        "--load-n",
        "10000",
    ];
    args.extend_from_slice(extra);
    contact(&args, &tmp(name))
}

/// Timoshenko & Goodier's table (Sect. 140) at theta = 60 deg:
/// m = 1.486 (long semi-axis), n = 0.717 (short), printed to 3 decimals
/// (the entry railkec reproduces, wheel-rail/tests/hertz_tables.rs).
const M60: f64 = 1.486;
const N60: f64 = 0.717;

#[test]
fn hertz_cylinder_on_crowned_rail_matches_classical_table() {
    let r0 = 0.46;
    let a_exp = 0.5 / r0;
    // (rail crown radius mm, expected B, expected table (m, n) or circle).
    // B/A = 1/3 and 3 both give cos(theta) = |B - A|/(A + B) = 1/2, theta = 60 deg;
    // B = A is the circle (m = n = 1).
    let cases = [
        (3.0 * r0 * 1e3, a_exp / 3.0, (M60, N60)),
        (r0 * 1e3 / 3.0, 3.0 * a_exp, (M60, N60)),
        (r0 * 1e3, a_exp, (1.0, 1.0)),
    ];
    for (k, &(r_mm, b_exp, (m_tab, n_tab))) in cases.iter().enumerate() {
        let rows = on_crown(
            r_mm,
            &["--min-lateral-curvature", "1e-6"],
            &format!("hertz_{k}.csv"),
        );
        assert_eq!(rows.len(), 2, "one patch per wheel on crown {r_mm} mm");
        for row in &rows {
            let (a_c, b_c) = (num(row, "a_coef_1pm"), num(row, "b_coef_1pm"));
            assert!(
                (a_c / a_exp - 1.0).abs() < 1e-6,
                "A = {a_c}, expected 1/(2 r0) = {a_exp}"
            );
            assert!(
                (b_c / b_exp - 1.0).abs() < 2e-3,
                "crown {r_mm} mm: B = {b_c}, expected {b_exp}"
            );
            let fn_ = num(row, "fn_n");
            assert!((fn_ / 1e4 - 1.0).abs() < 1e-6, "Fn = {fn_}");
            // Hertz length scale from the reported curvatures.
            let l = (3.0 * fn_ / (4.0 * e_star() * (a_c + b_c))).cbrt();
            let (a, b) = (num(row, "a_mm") * 1e-3, num(row, "b_mm") * 1e-3);
            // Long axis across the smaller relative curvature.
            let (long, short) = if b_c < a_c { (b, a) } else { (a, b) };
            let (m, n) = (long / l, short / l);
            eprintln!("crown {r_mm:.1} mm: m = {m:.5} (table {m_tab}), n = {n:.5} (table {n_tab})");
            assert!(
                (m - m_tab).abs() <= 2e-3 && (n - n_tab).abs() <= 2e-3,
                "crown {r_mm} mm: m = {m}, n = {n}, table {m_tab}, {n_tab}"
            );
            let p0 = num(row, "pmax_mpa") * 1e6;
            let p0_tab = 3.0 * fn_ / (2.0 * PI * m_tab * n_tab * l * l);
            assert!(
                (p0 / p0_tab - 1.0).abs() < 5e-3,
                "p0 = {p0}, from the table {p0_tab}"
            );
            // Hertz normal model: the approach is the penetration.
            let (app, pen) = (num(row, "approach_mm"), num(row, "penetration_mm"));
            assert!(
                (app / pen - 1.0).abs() < 1e-9,
                "approach {app} vs penetration {pen}"
            );
        }
    }
}

#[test]
fn hertz_cylinder_on_plane_tends_to_line_contact() {
    // Cylinder of radius r0 on a plane: a line contact with half-width a and
    // p0 = E* a / (2 r0) (Johnson 1985, Eq. 4.45). The flat rail is a 1 km
    // crown, so B/A = 4.6e-4 and the ellipse is ~100 times longer than wide.
    let rows = on_crown(1e6, &["--min-lateral-curvature", "1e-9"], "plane.csv");
    let row = rows
        .iter()
        .filter(|r| r["wheel"] == "left")
        .min_by(|p, q| {
            num(p, "rail_y_mm")
                .abs()
                .total_cmp(&num(q, "rail_y_mm").abs())
        })
        .unwrap();
    let (a, b) = (num(row, "a_mm") * 1e-3, num(row, "b_mm") * 1e-3);
    assert!(b > 50.0 * a, "long axis must be lateral: a = {a}, b = {b}");
    let ratio = num(row, "pmax_mpa") * 1e6 * 2.0 * 0.46 / (e_star() * a);
    eprintln!(
        "cylinder on plane: p0 2 r0 / (E* a) = {ratio:.5} (line contact: 1), b/a = {:.1}",
        b / a
    );
    assert!((ratio - 1.0).abs() < 5e-3, "p0 2R/(E* a) = {ratio}");
}

/// Runs `railkec clt` at `y_mm` and returns its row.
fn clt_row(y_mm: f64) -> HashMap<String, String> {
    let out = tmp(&format!("clt_{y_mm}.csv"));
    let y = format!("{y_mm}");
    railkec()
        .args(["clt", "--y-min", &y, "--y-max", &y, "--dy", "1", "--out"])
        .arg(&out)
        .assert()
        .success();
    read_csv(&out).1.remove(0)
}

#[test]
fn zero_yaw_patch_positions_match_clt() {
    for y_mm in [1.0, 2.5, 4.0, -3.0] {
        let c = clt_row(y_mm);
        // Same pose, pressed 0.5 um into the rails: the deepest points are
        // the rigid contact points.
        let z = format!("{}", num(&c, "z_mm") - 5e-4);
        let roll = format!("{}", num(&c, "roll_mrad"));
        let y = format!("{y_mm}");
        let out = tmp(&format!("zero_yaw_{y_mm}.csv"));
        let rows = contact(
            &[
                "--y",
                &y,
                "--z-mm",
                &z,
                "--roll-mrad",
                &roll,
                "--normal",
                "hertz",
            ],
            &out,
        );
        for side in ["left", "right"] {
            let row = rows
                .iter()
                .filter(|r| r["wheel"] == side)
                .max_by(|p, q| num(p, "penetration_mm").total_cmp(&num(q, "penetration_mm")))
                .unwrap_or_else(|| panic!("no {side} patch at y = {y_mm}"));
            for (mine, theirs, tol) in [
                // Measured: <= 1.2e-4 mm, 1.3e-5 mm, 8.5e-7 rad.
                ("wheel_y_mm", format!("{side}_wheel_y_mm"), 2e-3),
                ("rail_y_mm", format!("{side}_rail_y_mm"), 2e-3),
                ("radius_mm", format!("{side}_radius_mm"), 2e-4),
                ("angle_rad", format!("{side}_angle_rad"), 1e-5),
            ] {
                let (m, t) = (num(row, mine), num(&c, &theirs));
                assert!(
                    (m - t).abs() < tol,
                    "y = {y_mm}, {side}: {mine} = {m}, clt {theirs} = {t}"
                );
            }
        }
    }
}

/// Per (y, wheel): the sum of a column over the wheel's patches.
fn per_wheel(rows: &[HashMap<String, String>], col: &str) -> HashMap<(String, String), f64> {
    let mut m = HashMap::new();
    for r in rows {
        *m.entry((r["y_mm"].clone(), r["wheel"].clone()))
            .or_insert(0.0) += num(r, col);
    }
    m
}

#[test]
fn equal_load_free_rolling_benchmark_sweep() {
    // Manchester-style case: y 0..10 mm (and the mirror), yaw 2.4 mrad/mm,
    // 10 kN per wheel, V = 2 m/s, mu = 0.3, free rolling.
    let out = tmp("benchmark_sweep.csv");
    let rows = contact(
        &[
            "--y-min",
            "-10",
            "--y-max",
            "10",
            "--dy",
            "2.5",
            "--yaw-per-mm",
            "2.4",
            "--load-n",
            "10000",
            "--equal-load",
            "--free-rolling",
        ],
        &out,
    );
    let fz = per_wheel(&rows, "force_z_n");
    assert_eq!(fz.len(), 2 * 9, "both wheels in contact at all 9 poses");
    for ((y, side), f) in &fz {
        assert!(
            (f / 1e4 - 1.0).abs() < 1e-3,
            "y = {y}, {side}: vertical load {f} N, expected 10 kN to 0.1 %"
        );
    }
    // Free rolling: the moment of all contact forces about the axle vanishes
    // (axle direction (-sin psi cos phi, cos psi cos phi, sin phi)).
    let mut by_y: HashMap<String, Vec<&HashMap<String, String>>> = HashMap::new();
    for r in &rows {
        by_y.entry(r["y_mm"].clone()).or_default().push(r);
    }
    for (y, rs) in &by_y {
        let psi = num(rs[0], "yaw_mrad") * 1e-3;
        let phi = num(rs[0], "roll_mrad") * 1e-3;
        let axle = [-psi.sin() * phi.cos(), psi.cos() * phi.cos(), phi.sin()];
        let mut m = 0.0;
        for side in ["left", "right"] {
            let r = rs.iter().find(|r| r["wheel"] == side).unwrap();
            m += axle[0] * num(r, "wheel_mx_nm")
                + axle[1] * num(r, "wheel_my_nm")
                + axle[2] * num(r, "wheel_mz_nm");
        }
        assert!(m.abs() < 1e-2, "y = {y}: moment about the axle {m} N m");
    }
    // Polach never exceeds Coulomb's limit.
    for r in &rows {
        let f = num(r, "fx_n").hypot(num(r, "fy_n"));
        let lim = 0.3 * num(r, "fn_n");
        assert!(f <= lim * (1.0 + 1e-9), "|F| = {f} > mu Fn = {lim}");
    }
}

fn cylinder_case(extra: &[&str], name: &str) -> HashMap<String, String> {
    on_crown(153.333_333_333, extra, name)
        .into_iter()
        .find(|r| r["wheel"] == "left")
        .unwrap()
}

#[test]
fn polach_equals_kalker_linear_at_small_creepage_and_saturates() {
    // Cylindrical wheel on a crowned rail at zero contact angle: no spin.
    // Pure longitudinal: a pitch rate 3e-5 below pure rolling of the radius
    // r0 (the contact is at r0 on the cylinder): cx = 3e-5, cy = 0.
    let pitch = format!("{}", 2.0 / 0.46 * (1.0 - 3e-5));
    let r = cylinder_case(&["--pitch-rate", &pitch], "kalker_x.csv");
    let spin = num(&r, "spin_rad_per_m");
    assert!(spin.abs() < 1e-9, "no spin expected, got {spin}");
    let cx = num(&r, "cx");
    assert!((cx / 3e-5 - 1.0).abs() < 1e-6, "cx = {cx}");
    assert_eq!(num(&r, "cy"), 0.0);
    let (a, b) = (num(&r, "a_mm") * 1e-3, num(&r, "b_mm") * 1e-3);
    let k = KalkerCoefficients::new(a / b, NU).unwrap();
    let fx_lin = -G * a * b * k.c11 * cx;
    let fx = num(&r, "fx_n");
    eprintln!("pure longitudinal cx = {cx:.3e}: fx {fx:.5} vs Kalker {fx_lin:.5}");
    assert!(
        (fx / fx_lin - 1.0).abs() < 1e-3,
        "fx = {fx}, Kalker {fx_lin}"
    );

    // Pure lateral: pure rolling (cx = 0) and a lateral velocity of 2e-5 m/s
    // at V = 2 m/s (cy = 1e-5).
    let r = cylinder_case(&["--lateral-velocity", "2e-5"], "kalker_y.csv");
    let (cx, cy) = (num(&r, "cx"), num(&r, "cy"));
    assert!(cx.abs() < 1e-9, "cx = {cx}");
    assert!((cy / 1e-5 - 1.0).abs() < 1e-3, "cy = {cy}");
    let (a, b) = (num(&r, "a_mm") * 1e-3, num(&r, "b_mm") * 1e-3);
    let k = KalkerCoefficients::new(a / b, NU).unwrap();
    let fy_lin = -G * a * b * k.c22 * cy;
    let fy = num(&r, "fy_n");
    eprintln!("pure lateral cy = {cy:.3e}: fy {fy:.5} vs Kalker {fy_lin:.5}");
    assert!(
        (fy / fy_lin - 1.0).abs() < 1e-3,
        "fy = {fy}, Kalker {fy_lin}"
    );

    // Large creepage: cy = 0.25 saturates at mu Fn.
    for mu in ["0.3", "0.15"] {
        let r = cylinder_case(&["--lateral-velocity", "0.5", "--mu", mu], "saturated.csv");
        let f = num(&r, "fx_n").hypot(num(&r, "fy_n"));
        let lim: f64 = mu.parse::<f64>().unwrap() * num(&r, "fn_n");
        eprintln!("saturation mu = {mu}: |F| / (mu Fn) = {:.5}", f / lim);
        assert!(
            f <= lim * (1.0 + 1e-12) && f > 0.99 * lim,
            "mu = {mu}: |F| = {f}, mu Fn = {lim}"
        );
    }
}

#[test]
fn sweep_writes_one_row_per_patch_and_a_table() {
    let out = tmp("sweep.csv");
    railkec()
        .args([
            "contact",
            "--y-min",
            "0",
            "--y-max",
            "4",
            "--dy",
            "1",
            "--equal-load",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("y = +4.000 mm"))
        .stdout(predicate::str::contains("total (track axes, on the wheel)"));
    let (_, rows) = read_csv(&out);
    let ys: std::collections::BTreeSet<String> = rows.iter().map(|r| r["y_mm"].clone()).collect();
    assert_eq!(ys.len(), 5, "five poses");
    for r in &rows {
        assert!(num(r, "fn_n") > 0.0 && num(r, "a_mm") > 0.0 && num(r, "b_mm") > 0.0);
        assert!(r["wheel"] == "left" || r["wheel"] == "right");
    }
}

#[test]
fn bad_options_give_clear_errors() {
    let cases: [(&[&str], &str); 6] = [
        (&["--y", "1", "--y-min", "0"], "either --y"),
        (&["--y-min", "0", "--y-max", "4"], "--dy"),
        (
            &["--y", "1", "--load-n", "-5"],
            "--load-n must be a positive",
        ),
        (&["--y", "1", "--mu", "0"], "--mu must be positive"),
        (&["--y", "1", "--normal", "kelvin"], "invalid value"),
        (
            &["--y", "1", "--wheel", "no_such_profile"],
            "neither a built-in",
        ),
    ];
    for (args, msg) in cases {
        railkec()
            .arg("contact")
            .args(args)
            .assert()
            .failure()
            .stderr(predicate::str::contains(msg));
    }
}
