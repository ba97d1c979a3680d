//! `railkec clt` end to end: the CSV columns, the plot, profile files and
//! clear errors for bad input.

mod common;

use std::path::PathBuf;

use common::railkec;
use predicates::prelude::*;

const COLUMNS: &str = "y_mm,z_mm,roll_mrad,delta_r_mm,left_wheel_y_mm,left_rail_y_mm,left_radius_mm,left_angle_rad,left_gap2_mm,left_wheel_y2_mm,right_wheel_y_mm,right_rail_y_mm,right_radius_mm,right_angle_rad,right_gap2_mm,right_wheel_y2_mm";

fn tmp(name: &str) -> PathBuf {
    common::scratch("clt_cli").join(name)
}

#[test]
fn default_table_and_plot() {
    let csv = tmp("default/clt.csv");
    let png = tmp("default/clt.png");
    let _ = std::fs::remove_file(&csv);
    let _ = std::fs::remove_file(&png);
    railkec()
        .args(["clt", "--out"])
        .arg(&csv)
        .arg("--plot")
        .arg(&png)
        .assert()
        .success()
        .stderr(predicate::str::contains("481 samples").and(predicate::str::contains("jump")));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(COLUMNS), "header {header}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 481);
    assert!((rows[0][0] + 12.0).abs() < 1e-9 && (rows[480][0] - 12.0).abs() < 1e-9);
    // Centred row: z about -0.18 mm, no roll, delta r 0, mirror contact angles.
    let mid = &rows[240];
    assert!(
        mid[0].abs() < 1e-9
            && (mid[1] + 0.18).abs() < 0.01
            && mid[2].abs() < 1e-9
            && mid[3].abs() < 1e-9
    );
    assert!((mid[7] - mid[13]).abs() < 1e-9);
    let png_bytes = std::fs::read(&png).unwrap();
    assert!(
        png_bytes.len() > 20_000 && png_bytes.starts_with(b"\x89PNG"),
        "png {} bytes",
        png_bytes.len()
    );
}

#[test]
fn placement_options_and_profile_files() {
    // Write the built-in pair's shapes as files (a coarse copy of S1002 via the library).
    let wheel = wheel_rail::builtin::s1002();
    let rail = wheel_rail::builtin::uic60();
    let mut w = String::from("# test wheel\n# z: down\ny_mm,z_mm\n");
    for i in 0..=1290 {
        let y = -0.0645 + 0.0001 * i as f64;
        w.push_str(&format!("{:.6},{:.6}\n", y * 1e3, -wheel.height(y) * 1e3));
    }
    let mut r = String::new();
    for i in 0..=740 {
        let y = -0.037 + 0.0001 * i as f64;
        r.push_str(&format!("{:.6} {:.6}\n", y * 1e3, rail.height(y) * 1e3));
    }
    let (wf, rf) = (tmp("files/wheel.csv"), tmp("files/rail.txt"));
    std::fs::create_dir_all(wf.parent().unwrap()).unwrap();
    std::fs::write(&wf, w).unwrap();
    std::fs::write(&rf, r).unwrap();
    let out = tmp("files/clt.csv");
    railkec()
        .args([
            "clt",
            "--y-min",
            "-2",
            "--y-max",
            "2",
            "--dy",
            "0.5",
            "--rail-z",
            "up",
            "--cant",
            "1:20",
            "--gauge-mm",
            "1437",
        ])
        .arg("--wheel")
        .arg(&wf)
        .arg("--rail")
        .arg(&rf)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 1 + 9);
    // The rail file states no z direction: without --rail-z it is an error naming the file.
    railkec()
        .args(["clt", "--y-min", "0", "--y-max", "0"])
        .arg("--rail")
        .arg(&rf)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("rail.txt")
                .and(predicate::str::contains("z direction not stated")),
        );
}

#[test]
fn malformed_profile_is_a_clear_error() {
    let f = tmp("bad/wheel.csv");
    std::fs::create_dir_all(f.parent().unwrap()).unwrap();
    let mut text = String::from("# z: down\ny_mm,z_mm\n");
    for i in 0..20 {
        if i == 7 {
            text.push_str("-3.0,not_a_number\n");
        } else {
            text.push_str(&format!("{},{}\n", -10.0 + i as f64, 0.01 * i as f64));
        }
    }
    std::fs::write(&f, text).unwrap();
    railkec()
        .args(["clt", "--wheel"])
        .arg(&f)
        .assert()
        .failure()
        .code(1)
        .stderr(
            predicate::str::contains("wheel.csv:10:")
                .and(predicate::str::contains("not a number"))
                .and(predicate::str::contains("panicked").not()),
        );
    // Unsorted lateral positions.
    std::fs::write(
        &f,
        "# z: down\n0,0\n1,0\n2,0\n1.5,0\n3,0\n4,0\n5,0\n6,0\n7,0\n8,0\n9,0\n",
    )
    .unwrap();
    railkec()
        .args(["clt", "--wheel"])
        .arg(&f)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("wheel.csv:5:")
                .and(predicate::str::contains("strictly increase")),
        );
    // Neither a built-in nor a file.
    railkec()
        .args(["clt", "--rail", "no_such_rail"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("neither a built-in"));
    // Bad ranges and cant.
    railkec()
        .args(["clt", "--dy", "0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--dy"));
    railkec()
        .args(["clt", "--cant", "40"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("1:N"));
}
