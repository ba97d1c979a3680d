//! The runs behind the report: one case (scenario file) with one contact
//! model, outputs in its own folder, typed results kept.

use std::path::{Path, PathBuf};

use anyhow::Result;
use validation::checks::CaseResult;
use vehicle::scenario::{Override, Scenario};

use crate::cmd::run::{RunOutcome, load_with, run_scenario};

/// A finished run of one case with one contact model.
pub struct CaseRun {
    /// Its typed result for the checks.
    pub case: CaseResult,
    /// Outputs (typed result, plots), if it ran.
    pub outcome: Option<RunOutcome>,
    /// Its output folder.
    pub dir: PathBuf,
}

impl CaseRun {
    /// The contact model preset.
    pub fn contact(&self) -> &str {
        &self.case.contact
    }
}

/// Runs `scenario` with `contact` for `end` s (the file's time if `None`)
/// and `extra` overrides; outputs in `out/<stem>_<tag>`.
pub fn run_case(
    scenario: &Path,
    contact: &str,
    end: Option<f64>,
    extra: &[Override],
    out: &Path,
    tag: &str,
) -> CaseRun {
    let dir = out.join(format!(
        "{}_{}",
        scenario
            .file_stem()
            .map_or("case".into(), |s| s.to_string_lossy().to_string()),
        tag
    ));
    let res = (|| -> Result<(Scenario, RunOutcome)> {
        let mut o = crate::cmd::run::overrides(Some(contact), end, &[])?;
        o.extend_from_slice(extra);
        let s = load_with(scenario, &o)?;
        let outcome = run_scenario(&s, &dir, true)?;
        Ok((s, outcome))
    })();
    match res {
        Ok((_, o)) => CaseRun {
            case: CaseResult {
                contact: contact.to_string(),
                summary: Some(o.result.summary.clone()),
                error: o.failure(),
            },
            outcome: Some(o),
            dir,
        },
        Err(e) => CaseRun {
            case: CaseResult {
                contact: contact.to_string(),
                summary: None,
                error: Some(format!("{e:#}")),
            },
            outcome: None,
            dir,
        },
    }
}
