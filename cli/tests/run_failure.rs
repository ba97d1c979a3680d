//! A run that derails stops with a message saying when, where and why, exits
//! non-zero, and still writes the outputs computed up to that time.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

#[test]
fn derailment_keeps_partial_outputs() {
    let input =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-input/derailment_lift_off.toml");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("run_failure");
    let _ = std::fs::remove_dir_all(&out);
    let res = Command::cargo_bin("railkec")
        .unwrap()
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
    let t = summary["simulated_s"].as_f64().unwrap();
    assert!(t > 0.3 && t < 8.0, "stopped at {t} s");
    let rows = std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 30, "only {rows} rows kept");
}
