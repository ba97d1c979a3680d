//! Random bytes and mutated scenarios into the scenario and profile parsers:
//! they must return errors, never panic.

use std::path::Path;

use proptest::prelude::*;
use vehicle::scenario::parse_scenario;
use wheel_rail::io::{ProfileFileOptions, parse_profile};

const BASE: &str = include_str!("../../scenarios/bogie_r1000.toml");

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn scenario_parser_never_panics_on_random_text(s in "\\PC{0,400}") {
        let _ = parse_scenario(Path::new("fuzz.toml"), &s);
    }

    #[test]
    fn scenario_parser_never_panics_on_mutations(pos in 0usize..BASE.len(), len in 0usize..40, junk in "[ -~\\n]{0,20}") {
        let mut s = BASE.to_string();
        let start = (0..=pos).rev().find(|p| s.is_char_boundary(*p)).unwrap_or(0);
        let mut end = (start + len).min(s.len());
        while !s.is_char_boundary(end) { end -= 1; }
        s.replace_range(start..end, &junk);
        let _ = parse_scenario(Path::new("fuzz.toml"), &s);
    }

    #[test]
    fn profile_parser_never_panics(s in "[-0-9eE.,;# a-z\\n\\t]{0,600}") {
        let _ = parse_profile(&s, Path::new("fuzz.csv"), ProfileFileOptions::default());
    }

    #[test]
    fn profile_parser_never_panics_on_numeric_rows(rows in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 0..40)) {
        let text: String = rows.iter().map(|(y, z)| format!("{y},{z}\n")).collect();
        let _ = parse_profile(&text, Path::new("fuzz.csv"), ProfileFileOptions::default());
    }
}
