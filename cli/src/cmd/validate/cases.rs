//! The runs behind the report: one case (scenario file) with one contact
//! model, outputs in its own folder, typed results kept. All cases of the
//! report run through the sweep's shared runner
//! ([`crate::cmd::sweep::runner`]) on `--jobs` threads.

use std::path::{Path, PathBuf};

use anyhow::Result;
use validation::checks::CaseResult;
use vehicle::scenario::Override;

use crate::cmd::run::RunOutcome;
use crate::cmd::sweep::runner::{Finished, RunJob, RunnerOptions, run_jobs};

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

/// One case to run: `scenario` with `contact` for `end` s (the file's time
/// if `None`) and `extra` overrides; outputs in `out/<stem>_<tag>`.
pub struct CaseSpec<'a> {
    /// Progress label, e.g. `wheelset_r100 with kec`.
    pub label: String,
    /// Scenario file.
    pub scenario: &'a Path,
    /// Contact model preset.
    pub contact: String,
    /// Simulated time, s (`None`: the file's).
    pub end: Option<f64>,
    /// Further overrides.
    pub extra: Vec<Override>,
    /// Output folder tag.
    pub tag: String,
}

impl<'a> CaseSpec<'a> {
    /// The case `name with CONTACT` of `scenario` with contact model
    /// `contact` simulated for `end`, no further override (tag: the contact).
    pub fn with_contact(name: &str, scenario: &'a Path, contact: &str, end: Option<f64>) -> Self {
        Self {
            label: format!("{name} with {contact}"),
            scenario,
            contact: contact.to_string(),
            end,
            extra: Vec::new(),
            tag: contact.to_string(),
        }
    }
}

fn case_dir(scenario: &Path, out: &Path, tag: &str) -> PathBuf {
    out.join(format!(
        "{}_{}",
        scenario
            .file_stem()
            .map_or("case".into(), |s| s.to_string_lossy().to_string()),
        tag
    ))
}

fn failed(contact: &str, dir: PathBuf, e: &anyhow::Error) -> CaseRun {
    CaseRun {
        case: CaseResult {
            contact: contact.to_string(),
            summary: None,
            error: Some(format!("{e:#}")),
        },
        outcome: None,
        dir,
    }
}

/// Runs `specs` on `jobs` threads (results in the order of `specs`); a case
/// that cannot run is a [`CaseRun`] with its error.
pub fn run_cases(specs: &[CaseSpec<'_>], out: &Path, jobs: usize) -> Result<Vec<CaseRun>> {
    let mut run_list = Vec::new();
    let mut early: Vec<Option<CaseRun>> = Vec::new();
    for c in specs {
        let dir = case_dir(c.scenario, out, &c.tag);
        match crate::cmd::run::overrides(Some(&c.contact), c.end, &[]) {
            Ok(mut o) => {
                o.extend_from_slice(&c.extra);
                run_list.push(RunJob {
                    label: format!("validate: {}", c.label),
                    scenario: c.scenario.to_path_buf(),
                    overrides: o,
                    out: dir,
                    plots: true,
                });
                early.push(None);
            }
            Err(e) => early.push(Some(failed(&c.contact, dir, &e))),
        }
    }
    let contact_of = |job: &RunJob| -> String {
        specs
            .iter()
            .find(|c| case_dir(c.scenario, out, &c.tag) == job.out)
            .map_or(String::new(), |c| c.contact.clone())
    };
    let finish = |f: Finished<'_>| -> CaseRun {
        let contact = contact_of(f.job);
        match f.outcome {
            Ok(o) => CaseRun {
                case: CaseResult {
                    contact,
                    summary: Some(o.result.summary.clone()),
                    error: o.failure(),
                },
                outcome: Some(o),
                dir: f.job.out.clone(),
            },
            Err(e) => failed(&contact, f.job.out.clone(), &e),
        }
    };
    let opts = RunnerOptions {
        jobs,
        progress_bar: false,
        announce: true,
    };
    let mut ran = run_jobs(&run_list, &opts, &finish)?.into_iter();
    Ok(early
        .into_iter()
        .map(|e| e.unwrap_or_else(|| ran.next().expect("one result per job")))
        .collect())
}
