//! Scenario files (TOML; `docs/scenario.md`): schema, span-aware reading
//! and validation that lists every problem at once, and the mapping onto a
//! [`crate::VehicleBuilder`].

pub mod build;
pub mod reader;
pub mod schema;
pub mod suspension;

pub use build::{vehicle, vehicle_with};
pub use reader::{Diagnostic, Override};
pub use schema::{
    Scenario, parse_scenario, parse_scenario_with, read_scenario, read_scenario_with,
};

/// Scenario texts and checks shared by the unit tests of the scenario modules.
#[cfg(test)]
pub(crate) mod test_support {
    /// A wheelset alone on the paper's R = 100 m track (tangent, transition,
    /// curve), every other field at its default.
    pub(crate) const WHEELSET: &str = r#"
[scenario]
name = "wheelset_r100"
end_time_s = 33.0

[track]
[[track.segment]]
type = "tangent"
length_m = 20.0
[[track.segment]]
type = "transition"
length_m = 10.0
[[track.segment]]
type = "curve"
length_m = 300.0
radius_m = 100.0
direction = "left"

[[body]]
name = "wheelset"
type = "wheelset"
mass_kg = 1109.0
inertia_kg_m2 = [605.9, 61.6, 605.9]

[motion]
speed_m_s = 10.0
"#;

    /// A bogie frame to append to [`WHEELSET`] (suspension elements between
    /// the two, or to the track).
    pub(crate) const FRAME: &str = r#"
[[body]]
name = "frame"
mass_kg = 2000.0
inertia_kg_m2 = [1000.0, 1500.0, 2000.0]
height_m = 0.6
"#;

    /// Panics unless one of `messages` contains both `field` and `says`
    /// (listing them all).
    pub(crate) fn assert_reported(messages: &[String], field: &str, says: &str) {
        assert!(
            messages
                .iter()
                .any(|m| m.contains(field) && m.contains(says)),
            "no message with {field:?} and {says:?} in {messages:#?}"
        );
    }
}
