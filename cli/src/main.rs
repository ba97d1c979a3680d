//! The `railkec` command-line tool.
//!
//! Each subcommand lives in its own module under [`cmd`] with a clap `Args`
//! struct and a `run` function; adding one means adding a variant to
//! [`Command`] and a match arm in [`run`]. Shared option groups (profiles,
//! placement) are in [`cmd::common`]; PNG plotting is in [`plot`].

use railkec::cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// railkec: railway vehicle dynamics with knife-edge equivalent (KEC) wheel-rail contact.
#[derive(Debug, Parser)]
#[command(name = "railkec", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Build the planar contact lookup table (CLT) of a wheel-rail pair
    /// (paper Sect. 3.1/3.3): z, roll, rolling-radius difference and contact
    /// points against the wheelset lateral displacement.
    Clt(cmd::clt::CltArgs),
    /// Write the KEC equivalent wheel profiles and the real-contact
    /// correspondences (paper Sects. 3.3 and 5.1, Eq. 10) as CSV.
    KecProfile(cmd::kec_profile::KecProfileArgs),
    /// Run a scenario file: time series CSV, summary.json and PNG plots.
    Run(cmd::run::RunArgs),
    /// Run the paper's case studies with every contact model and write
    /// REPORT.md / report.json against the published tables.
    Validate(cmd::validate::ValidateArgs),
    /// Validate scenario files and list every problem without running.
    Check(cmd::run::CheckArgs),
    /// One wheelset's elastic wheel-rail contact at a prescribed pose or a
    /// sweep (Manchester benchmark style): per patch position, angle, normal
    /// force, Hertz ellipse, creepages and Polach forces (docs/contact.md).
    Contact(cmd::contact::ContactArgs),
    /// Nonlinear critical speed on tangent track: runs a scenario at a range
    /// of speeds from its initial lateral perturbation, classifies each as
    /// decaying or sustained, refines by bisection; CSV, JSON and a plot of
    /// limit-cycle amplitude against speed.
    CriticalSpeed(cmd::critical_speed::CriticalSpeedArgs),
    /// Run a sweep: a base scenario over a grid or list of overrides, cases
    /// in parallel (--jobs), sharded across machines (--shard K/N, then
    /// `sweep merge`), resumable; sweep.csv, sweep.json, plots (docs/sweep.md).
    Sweep(cmd::sweep::SweepArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Clt(args) => cmd::clt::run(&args),
        Command::KecProfile(args) => cmd::kec_profile::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Check(args) => cmd::run::check(&args),
        Command::Validate(args) => cmd::validate::run(&args),
        Command::Contact(args) => cmd::contact::run(&args),
        Command::CriticalSpeed(args) => cmd::critical_speed::run(&args),
        Command::Sweep(args) => cmd::sweep::run(&args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Each cause once: lower-layer errors often repeat their source's text.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let t = cause.to_string();
                if !msg.contains(&t) {
                    msg.push_str(": ");
                    msg.push_str(&t);
                }
            }
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}
