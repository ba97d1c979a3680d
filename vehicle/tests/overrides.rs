//! Field-path overrides of scenario values (command-line `--set`, sweeps):
//! applied before validation, so an overridden value is checked like the
//! file's own, and a bad path or value is an error naming the override.

use std::path::Path;

use vehicle::scenario::schema::{ContactMethod, SegmentSpec};
use vehicle::scenario::{Override, read_scenario_with};

fn bogie() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/bogie_r1000.toml")
}

#[test]
fn overrides_reach_tables_arrays_and_named_entries() {
    let o = [
        Override::parse("motion.speed_m_s=15").unwrap(),
        Override::parse("track.segment[2].radius_m = 300").unwrap(),
        Override::parse("body[front_wheelset].y_mm=2.5").unwrap(),
        Override::parse("contact.method=\"elastic-2\"").unwrap(),
        Override::parse("scenario.end_time_s=2").unwrap(),
    ];
    let s = read_scenario_with(&bogie(), &o).expect("valid");
    assert_eq!(s.motion.speed_m_s, 15.0);
    assert!(
        matches!(s.track.segments[2], SegmentSpec::Curve { radius_m, .. } if radius_m == 300.0)
    );
    assert_eq!(s.bodies[0].name, "front_wheelset");
    assert_eq!(s.bodies[0].y_mm, 2.5);
    assert_eq!(s.contact.method, ContactMethod::Elastic);
    // The preset's Table 3 values win over the file's k_h = 1e10.
    assert_eq!(s.contact.k_h, 1e12);
    assert_eq!(s.end_time_s, 2.0);
}

/// A table the file leaves out is created by an override of one of its fields.
#[test]
fn an_override_creates_a_missing_table() {
    let text = std::fs::read_to_string(bogie()).unwrap();
    let cut = text
        .find("[output]")
        .expect("the shipped bogie has [output]");
    let without = &text[..cut];
    let p = bogie();
    let s = vehicle::scenario::parse_scenario_with(
        &p,
        without,
        &[Override::new("output.interval_s", "0.002")],
    )
    .expect("valid");
    assert_eq!(s.output.interval_s, 0.002);
}

#[test]
fn an_overridden_value_is_validated_like_the_files() {
    let d = read_scenario_with(&bogie(), &[Override::new("motion.speed_m_s", "-3")]).unwrap_err();
    assert!(d.iter().any(|x| x.field.contains("speed_m_s")), "{d:?}");
    // The file's 8 s at 10 m/s fits the 330 m track; 40 s does not.
    let d =
        read_scenario_with(&bogie(), &[Override::new("scenario.end_time_s", "40")]).unwrap_err();
    assert!(d.iter().any(|x| x.message.contains("would reach")), "{d:?}");
    // A shortened run keeps the file's check consistent with the new time.
    assert!(read_scenario_with(&bogie(), &[Override::new("scenario.end_time_s", "0.5")]).is_ok());
}

#[test]
fn bad_paths_and_values_name_the_override() {
    for (path, value, expect) in [
        ("motion.speed", "3", "speed"),
        ("nosuch.key", "1", "unknown"),
        ("nosuch[0].key", "1", "no list `nosuch`"),
        ("body[7].y_mm", "1", "out of range"),
        ("body[nobody].y_mm", "1", "no `body` entry named"),
        ("body.y_mm", "1", "list of tables"),
        ("contact.method", "elastic-1", "not a TOML value"),
    ] {
        let d = read_scenario_with(&bogie(), &[Override::new(path, value)]).unwrap_err();
        let text: Vec<String> = d.iter().map(|x| x.to_string()).collect();
        assert!(
            text.iter().any(|t| t.contains(expect)),
            "{path}={value}: expected \"{expect}\" in {text:?}"
        );
    }
    assert!(Override::parse("no equals sign").is_err());
}
