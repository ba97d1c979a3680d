//! A run that derails stops with a message saying when, where and why, exits
//! non-zero, and still writes the outputs computed up to that time.

mod common;

use std::path::{Path, PathBuf};

use common::railkec;

#[test]
fn derailment_keeps_partial_outputs() {
    let input =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-input/derailment_lift_off.toml");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("run_failure");
    let _ = std::fs::remove_dir_all(&out);
    let res = railkec()
        .args(["run", "--no-plots", "--out"])
        .arg(&out)
        .arg(&input)
        .output()
        .unwrap();
    assert!(!res.status.success());
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert!(
        stderr.contains("derailment")
            && stderr.contains("s = ")
            && stderr.contains("wheelset.derailment"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], serde_json::json!(false));
    // The stop time the message names is the summary's, and the file's
    // end time (8 s) was not reached.
    let t = summary["simulated_s"].as_f64().unwrap();
    let named: f64 = stderr
        .split("t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no stop time in: {stderr}"));
    // The message's time is that of the step being attempted, at most one
    // maximum step (0.5 ms) after the last accepted time the summary gives
    // (which summary.json rounds to 1e-6 s: +-5e-7).
    assert!(
        named >= t - 5e-7 && named - t <= 5e-4 + 5e-7,
        "message t = {named} s, summary {t} s"
    );
    assert!(t < 8.0, "stopped at {t} s, after the end time");
    // Everything computed until the stop is kept: rows up to within one
    // output interval (0.01 s) of the stop, and the summary gives the state
    // at the stop (the last row), not a mean.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let t_last = last[0];
    assert!(
        t_last <= t + 1e-9 && t - t_last <= 0.01 + 1e-9,
        "last row at {t_last} s, stop at {t} s"
    );
    assert_eq!(summary["final_is"], "state at the stop");
    assert!((summary["final_time_s"].as_f64().unwrap() - t_last).abs() < 1e-6);
    let jy = head.iter().position(|h| *h == "wheelset.y_mm").unwrap();
    let y = summary["final"]["wheelset"]["y_mm"].as_f64().unwrap();
    assert!(
        (y - last[jy]).abs() < 1e-5,
        "summary y {y} mm, last row {} mm",
        last[jy]
    );
}
