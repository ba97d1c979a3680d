//! `railkec validate` end to end on shortened cases (the README's main job):
//! the report, its JSON twin and their sections are written, every check has
//! a verdict, and the regularisation-sensitivity runs are recorded.

mod common;

use std::path::PathBuf;

#[test]
fn shortened_validation_writes_the_report_and_its_json() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("validate_cli");
    let _ = std::fs::remove_dir_all(&out);
    common::validate("kec", "1.5", "1.0", &out)
        .assert()
        .success();
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for section in [
        "Table 2",
        "Table 4",
        "Table 5",
        "Sensitivity to the regularisation length",
        "Sensitivity to the kink rounding window",
        "wheel-rail forces add up",
    ] {
        assert!(md.contains(section), "REPORT.md lacks '{section}'");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let checks = json["checks"].as_array().expect("checks");
    assert!(!checks.is_empty());
    for c in checks {
        assert!(
            c["what"].is_string() && c["criterion"].is_string(),
            "check without text: {c}"
        );
    }
    let sens = json["regularisation_sensitivity"]
        .as_array()
        .expect("sensitivity rows");
    assert_eq!(sens.len(), 4 + 3, "{sens:?}");
    for row in sens {
        let (field, v) = (
            row["field"].as_str().unwrap(),
            row["value"].as_f64().unwrap(),
        );
        assert!(v > 0.0);
        // A 1.5 s run is still on the tangent (the transition starts at
        // 2 s): every setting runs through it and the wheelset stays centred.
        assert_eq!(row["completed"], true, "{field} = {v}: {row}");
        let y = row["y_mm"].as_f64().unwrap();
        assert!(y.abs() < 0.01, "{field} = {v}: y = {y} mm on the tangent");
    }
    // The KEC bogie ran and its summary is in the JSON.
    assert_eq!(
        json["bogie"]["kec"]["completed"], true,
        "{}",
        json["bogie"]["kec"]
    );
}
