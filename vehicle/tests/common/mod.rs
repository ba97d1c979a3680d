//! Helpers shared by the vehicle crate's integration tests (each test
//! binary uses some).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use vehicle::scenario::{Override, read_scenario_with};

/// The shipped scenarios' folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// Runs the shipped scenario `file` (in `scenarios/`) with the overrides
/// `o`, asserting that it builds and completes.
pub fn run_shipped(file: &str, o: &[Override]) -> vehicle::RunResult {
    let s = read_scenario_with(&scenarios().join(file), o).expect("scenario");
    let r = vehicle::scenario::vehicle(&s)
        .and_then(|b| b.build())
        .expect("model")
        .run();
    assert!(r.failure.is_none(), "{file}: {:?}", r.failure);
    r
}
