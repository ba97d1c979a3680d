//! The shared runner of `railkec sweep` and `railkec validate`: a list of
//! (scenario, overrides, output folder) run on a rayon pool, one run per
//! task, with the wheel-rail set-up shared between runs of the same pair.
//!
//! Every scenario is read (with its overrides) before any run starts; runs
//! with the same resolved `[wheel_rail]` spec share one
//! `Arc<vehicle::WheelRail>`, so the contact lookup table and the KEC
//! equivalent profiles of one KEC setting are built once for all of them
//! (the first run that needs them builds them under the pair's lock, the
//! others wait and reuse). A run that fails, at set-up or in the
//! simulation, or panics, is handed to the caller as an error; it never
//! stops the others.

use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Result, anyhow};
use rayon::prelude::*;
use vehicle::WheelRail;
use vehicle::scenario::{Override, Scenario};

use crate::cmd::run::{RunOutcome, load_with, run_scenario_with};

/// One run: a scenario file, the overrides applied to it, where its outputs go.
#[derive(Debug, Clone)]
pub struct RunJob {
    /// Label in progress messages (e.g. the sweep's case name).
    pub label: String,
    /// The scenario file.
    pub scenario: PathBuf,
    /// Overrides applied before validation, in order.
    pub overrides: Vec<Override>,
    /// Output folder of the run (timeseries.csv, summary.json, plots).
    pub out: PathBuf,
    /// Whether the run draws its PNG plots.
    pub plots: bool,
}

/// How the runs are scheduled and shown.
#[derive(Debug, Clone)]
pub struct RunnerOptions {
    /// Worker threads (>= 1); one run per task.
    pub jobs: usize,
    /// A progress bar over runs on stderr (drawn only on a terminal).
    pub progress_bar: bool,
    /// A line on stderr when a run starts (`label ...`).
    pub announce: bool,
}

/// The number of worker threads for `--jobs`: the given number, or every
/// core the machine reports.
pub fn jobs_or_all(jobs: Option<usize>) -> Result<usize> {
    match jobs {
        Some(0) => Err(anyhow!("--jobs: found 0, expected at least 1")),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// The key under which runs share a wheel-rail set-up: the resolved
/// `[wheel_rail]` spec and the folder its relative profile paths resolve in.
pub fn wheel_rail_key(s: &Scenario) -> String {
    format!(
        "{:?} in {}",
        s.wheel_rail,
        s.file.parent().unwrap_or(Path::new(".")).display()
    )
}

/// What the runner hands to the caller for one job: the resolved scenario
/// (if it read) and the run's outcome or why it did not run or stopped
/// before writing its outputs.
pub struct Finished<'a> {
    /// The job.
    pub job: &'a RunJob,
    /// The resolved scenario, if it read.
    pub scenario: Option<&'a Scenario>,
    /// The outcome (a simulation that stopped early is an `Ok` with its
    /// failure inside), or the error that kept it from running.
    pub outcome: Result<RunOutcome>,
}

/// Runs `jobs` on a pool of `opts.jobs` threads. `finish` is called on the
/// worker thread as soon as a run ends (so a sweep records each case when it
/// is done); the time series is dropped afterwards unless `finish` keeps it.
/// Results come back in the order of `jobs`.
pub fn run_jobs<T: Send>(
    jobs: &[RunJob],
    opts: &RunnerOptions,
    finish: &(dyn Fn(Finished<'_>) -> T + Sync),
) -> Result<Vec<T>> {
    // Read every scenario first (cheap) and build one wheel-rail pair per key.
    let scenarios: Vec<Result<Scenario, String>> = jobs
        .iter()
        .map(|j| load_with(&j.scenario, &j.overrides).map_err(|e| format!("{e:#}")))
        .collect();
    let mut pairs: HashMap<String, Result<Arc<WheelRail>, String>> = HashMap::new();
    for s in scenarios.iter().flatten() {
        pairs.entry(wheel_rail_key(s)).or_insert_with(|| {
            vehicle::scenario::build::wheel_rail(s).map_err(|e| crate::cmd::run::error_chain(&e))
        });
    }
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    if opts.progress_bar {
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_prefix("sweep");
        bar.enable_steady_tick(std::time::Duration::from_millis(500));
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| anyhow!("cannot start {} worker threads: {e}", opts.jobs))?;
    let out = pool.install(|| {
        jobs.par_iter()
            .zip(scenarios.par_iter())
            .with_max_len(1)
            .map(|(job, s)| {
                if opts.announce {
                    bar.suspend(|| eprintln!("{} ...", job.label));
                }
                let outcome = match s {
                    Err(e) => Err(anyhow!("{e}")),
                    Ok(s) => match &pairs[&wheel_rail_key(s)] {
                        Err(e) => Err(anyhow!("wheel_rail: {e}")),
                        Ok(wr) => run_guarded(s, wr.clone(), &job.out, job.plots),
                    },
                };
                // Lines `finish` prints do not tear the progress bar.
                let t = bar.suspend(|| {
                    finish(Finished {
                        job,
                        scenario: s.as_ref().ok(),
                        outcome,
                    })
                });
                bar.inc(1);
                t
            })
            .collect::<Vec<T>>()
    });
    bar.finish_and_clear();
    Ok(out)
}

/// One run with a panic turned into an error naming it.
fn run_guarded(s: &Scenario, wr: Arc<WheelRail>, out: &Path, plots: bool) -> Result<RunOutcome> {
    std::panic::catch_unwind(AssertUnwindSafe(|| {
        run_scenario_with(s, wr, out, plots, false)
    }))
    .unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown panic".into());
        Err(anyhow!("the run panicked: {msg}"))
    })
}
