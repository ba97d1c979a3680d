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
