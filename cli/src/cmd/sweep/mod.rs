//! `railkec sweep`: many runs of one base scenario with overrides by field
//! path (a grid and/or a list of cases), in parallel on one machine
//! (`--jobs`), in deterministic slices across machines (`--shard K/N`,
//! combined by `railkec sweep merge`), resumable.
//!
//! Phases: [`plan`] reads the sweep file, expands and checks every case
//! before anything runs; [`runner`] runs a list of scenarios on a rayon pool
//! with shared wheel-rail set-up (also used by `railkec validate`);
//! [`outputs`] writes the per-case records, `sweep.csv`, `sweep.json` and
//! the plots. Format and workflow: `docs/sweep.md`.

pub mod outputs;
pub mod plan;
pub mod runner;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use outputs::{
    CaseRecord, PLAN_FILE, SweepHead, collect_records, plan_json, read_plan_file, read_record,
    record_of, write_atomic, write_record, write_tables,
};
use plan::{SweepPlan, parse_shard, read_plan, resolved_text};
use runner::{RunJob, RunnerOptions, jobs_or_all, run_jobs};

/// Options of `railkec sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `merge`: combine shard folders.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Sweep file (TOML; format in docs/sweep.md), e.g. scenarios/sweeps/bogie_radius_contact.toml.
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output folder: one folder per case, plan.json, sweep.csv, sweep.json, plots.
    /// Rerunning into the same folder skips the cases already finished there.
    #[arg(long, required_unless_present = "check")]
    pub out: Option<PathBuf>,
    /// Cases run at once (worker threads); default: every core.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only the K-th of N deterministic slices of the cases (every N-th
    /// case from the K-th), e.g. --shard 2/8; combine with `railkec sweep merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Skip the PNG plots (per case and of the sweep).
    #[arg(long)]
    pub no_plots: bool,
    /// Read and check the sweep and list its cases without running.
    #[arg(long)]
    pub check: bool,
}

/// Subcommands of `railkec sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Combine the folders of the shards of one sweep into one sweep.csv /
    /// sweep.json (identical to an unsharded run's), read from the per-case
    /// records.
    Merge(MergeArgs),
}

/// Options of `railkec sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output folders of the shards (each with plan.json and case folders).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged sweep.csv, sweep.json, plan.json and plots go (may be one of DIRS).
    #[arg(long)]
    pub out: PathBuf,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// `railkec sweep` and `railkec sweep merge`.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge(m)) = &args.command {
        return merge(m);
    }
    let Some(file) = &args.sweep else {
        bail!("usage: railkec sweep SWEEP.toml --out DIR [--jobs N] [--shard K/N]");
    };
    let jobs = jobs_or_all(args.jobs)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let plan = read_plan(file)?;
    if args.check {
        println!(
            "{}: ok, {} case(s) over {}",
            file.display(),
            plan.cases.len(),
            plan.parameters.join(", ")
        );
        println!("base scenario: {}", plan.scenario.display());
        for c in &plan.cases {
            println!("  {} ({})", c.name, c.hash);
        }
        return Ok(());
    }
    let Some(out) = &args.out else {
        bail!("--out DIR is needed to run the sweep");
    };
    run_plan(&plan, out, jobs, shard, !args.no_plots)
}

/// Runs the cases of `plan` (of one shard, if given) into `out`, skipping
/// cases already finished there with the same hash, then writes the tables
/// of every plan case finished in `out`.
pub fn run_plan(
    plan: &SweepPlan,
    out: &Path,
    jobs: usize,
    shard: Option<(usize, usize)>,
    plots: bool,
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(
        &out.join(PLAN_FILE),
        &(serde_json::to_string_pretty(&plan_json(plan))? + "\n"),
    )?;
    let mine = match shard {
        Some((k, n)) => plan.shard(k, n),
        None => plan.cases.iter().collect(),
    };
    let (done, todo): (Vec<&plan::Case>, Vec<&plan::Case>) = mine.iter().partition(|c| {
        read_record(&out.join(&c.name)).is_some_and(|r| r.hash == c.hash && r.is_finished())
    });
    eprintln!(
        "sweep {}: {} case(s){}, {} already finished in {}, {} to run on {} thread(s)",
        plan.name,
        mine.len(),
        shard.map_or(String::new(), |(k, n)| format!(
            " in shard {k}/{n} of {}",
            plan.cases.len()
        )),
        done.len(),
        out.display(),
        todo.len(),
        jobs
    );
    let run_list: Vec<RunJob> = todo
        .iter()
        .map(|c| RunJob {
            label: format!("case {}", c.name),
            scenario: plan.scenario.clone(),
            overrides: c.overrides.clone(),
            out: out.join(&c.name),
            plots,
        })
        .collect();
    let finish = |f: runner::Finished<'_>| -> Result<CaseRecord> {
        let c = todo
            .iter()
            .find(|c| out.join(&c.name) == f.job.out)
            .expect("every job is one of the cases");
        let record = record_of(&c.name, c.index, &c.hash, &c.values, &f.outcome);
        write_record(&f.job.out, &record, &resolved_text(&c.scenario))?;
        eprintln!(
            "case {}: {}{}",
            c.name,
            record.status,
            record
                .quantities
                .iter()
                .find(|(k, _)| k == "wall_s")
                .map_or(String::new(), |(_, w)| format!(" ({w:.1} s wall)"))
        );
        Ok(record)
    };
    let opts = RunnerOptions {
        jobs,
        progress_bar: true,
        announce: false,
    };
    let results = run_jobs(&run_list, &opts, &finish)?;
    for r in &results {
        if let Err(e) = r {
            bail!("{e:#}");
        }
    }
    // The tables of every plan case finished here (all of them for an
    // unsharded run; for shards sharing one folder, as many as are done).
    let present: Vec<(String, String)> = plan
        .cases
        .iter()
        .filter(|c| read_record(&out.join(&c.name)).is_some_and(|r| r.hash == c.hash))
        .map(|c| (c.name.clone(), c.hash.clone()))
        .collect();
    let records = collect_records(&[out], &present)?;
    let head = SweepHead {
        name: &plan.name,
        scenario: &plan.scenario_text,
        set: &plan.set,
        parameters: &plan.parameters,
    };
    let files = write_tables(out, head, &records, plots)?;
    let count = |s: &str| records.iter().filter(|r| r.status == s).count();
    println!(
        "wrote {} ({} of {} case(s): {} completed, {} stopped early, {} did not run){}",
        out.join("sweep.csv").display(),
        records.len(),
        plan.cases.len(),
        count("completed"),
        records.len() - count("completed") - count("error"),
        count("error"),
        if files.is_empty() {
            String::new()
        } else {
            format!("; plots {}", files.join(", "))
        }
    );
    Ok(())
}

/// `railkec sweep merge`: every shard folder must hold the same plan; each
/// case's record is taken from whichever folder has it finished with the
/// plan's hash.
pub fn merge(args: &MergeArgs) -> Result<()> {
    let plans = args
        .dirs
        .iter()
        .map(|d| read_plan_file(d))
        .collect::<Result<Vec<_>>>()?;
    let first = &plans[0];
    for (d, p) in args.dirs.iter().zip(&plans).skip(1) {
        if p.value != first.value {
            bail!(
                "{} holds another sweep's plan than {} (different cases, values or hashes): merge shards of one sweep",
                d.display(),
                args.dirs[0].display()
            );
        }
    }
    let dirs: Vec<&Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let records = collect_records(&dirs, &first.cases)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_atomic(
        &args.out.join(PLAN_FILE),
        &(serde_json::to_string_pretty(&first.value)? + "\n"),
    )?;
    let head = SweepHead {
        name: &first.name,
        scenario: &first.scenario,
        set: &first.set,
        parameters: &first.parameters,
    };
    write_tables(&args.out, head, &records, !args.no_plots)?;
    println!(
        "merged {} case(s) from {} folder(s) into {}",
        records.len(),
        dirs.len(),
        args.out.join("sweep.csv").display()
    );
    Ok(())
}
