//! `railkec run` and `railkec check`: scenario files to runs and outputs.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use vehicle::scenario::{Override, Scenario, read_scenario_with};
use vehicle::{RunResult, WheelRail};

use crate::report;

/// Options of `railkec run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML; schema in docs/scenario.md), e.g. scenarios/wheelset_r100.toml.
    pub scenario: PathBuf,
    /// Output folder: timeseries.csv (units in the header), summary.json, PNG plots.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Overrides of the file's fields.
    #[command(flatten)]
    pub overrides: ScenarioOverrides,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Print run statistics (wall time, steps, evaluations per step) to stderr.
    #[arg(long)]
    pub stats: bool,
}

/// The options that override a scenario file's fields (`--contact`,
/// `--end-time`, `--set`), shared by `railkec run` and `railkec
/// critical-speed`.
#[derive(Debug, Args)]
pub struct ScenarioOverrides {
    /// Contact model, overriding the file's `[contact]` method:
    /// kec | elastic-1 | elastic-2 (paper Table 3 presets) | elastic (the file's k_h, c_h).
    #[arg(long)]
    pub contact: Option<String>,
    /// Simulated time in s, overriding the file's end_time_s.
    #[arg(long)]
    pub end_time: Option<f64>,
    /// Any other field, as PATH=VALUE (TOML value), e.g. --set motion.speed_m_s=15
    /// --set `'body[wheelset].y_mm=2'` --set contact.friction=0.2; repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
}

impl ScenarioOverrides {
    /// The overrides these options give ([`overrides`]).
    pub fn to_overrides(&self) -> Result<Vec<Override>> {
        overrides(self.contact.as_deref(), self.end_time, &self.set)
    }
}

/// Options of `railkec check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scenario files to validate (every problem of every file is listed).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
}

/// The overrides of the command-line options `--contact`, `--end-time` and `--set`.
pub fn overrides(
    contact: Option<&str>,
    end_time: Option<f64>,
    set: &[String],
) -> Result<Vec<Override>> {
    let mut o = Vec::new();
    if let Some(c) = contact {
        if !["kec", "elastic-1", "elastic-2", "elastic"].contains(&c) {
            bail!("--contact: found \"{c}\", expected kec, elastic-1, elastic-2 or elastic");
        }
        o.push(Override::new("contact.method", format!("\"{c}\"")));
    }
    if let Some(t) = end_time {
        if !(t.is_finite() && t > 0.0) {
            bail!("--end-time: found {t}, expected a simulated time in s > 0");
        }
        o.push(Override::new("scenario.end_time_s", format!("{t:?}")));
    }
    for s in set {
        o.push(Override::parse(s).map_err(|e| anyhow!("--set {e}"))?);
    }
    Ok(o)
}

/// Reads a scenario with `overrides` applied, turning the list of problems
/// into one error message.
pub fn load_with(path: &Path, overrides: &[Override]) -> Result<Scenario> {
    read_scenario_with(path, overrides).map_err(|d| {
        anyhow!(
            "{} problem(s) in the scenario:\n  {}",
            d.len(),
            d.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("\n  ")
        )
    })
}

/// Reads a scenario as the file says.
pub fn load(path: &Path) -> Result<Scenario> {
    load_with(path, &[])
}

/// What a run produced.
pub struct RunOutcome {
    /// The typed result (time series, summary, failure).
    pub result: RunResult,
    /// The `summary.json` content.
    pub summary_json: serde_json::Value,
    /// Plot files written (relative to the output folder).
    pub plots: Vec<String>,
}

impl RunOutcome {
    /// The failure message, if the run stopped early.
    pub fn failure(&self) -> Option<String> {
        self.result.failure.as_ref().map(|f| f.to_string())
    }
}

/// Runs a scenario and writes its outputs to `out`; a failed simulation
/// still writes everything computed up to the failure.
pub fn run_scenario(s: &Scenario, out: &Path, plots: bool) -> Result<RunOutcome> {
    let wr = vehicle::scenario::build::wheel_rail(s)?;
    run_scenario_with(s, wr, out, plots, true)
}

/// As [`run_scenario`] with the wheel-rail set-up `wr` shared between runs
/// (`railkec sweep`, `railkec validate`); `progress` shows the per-run
/// progress bar (off when several runs share the terminal).
pub fn run_scenario_with(
    s: &Scenario,
    wr: Arc<WheelRail>,
    out: &Path,
    plots: bool,
    progress: bool,
) -> Result<RunOutcome> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let model = vehicle::scenario::vehicle_with(s, wr)?.build()?;
    let mut bar = Progress::new(s.end_time_s, &format!("{} ({})", s.name, s.contact.preset));
    let result = if progress {
        let r = model.run_with_progress(&mut |t| bar.update(t));
        bar.finish();
        r
    } else {
        model.run()
    };
    let nominal = |body: &str| -> Option<f64> {
        result
            .bodies
            .iter()
            .find(|b| b.name == body)
            .map(|b| b.nominal_z)
    };
    let cols = report::columns(&result.series, &nominal);
    report::write_csv(&out.join("timeseries.csv"), &cols)?;
    let summary_json = report::summary_json(&result.summary);
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary_json)? + "\n",
    )
    .with_context(|| format!("writing {}", out.join("summary.json").display()))?;
    let bodies: Vec<String> = result.bodies.iter().map(|b| b.name.clone()).collect();
    let ws_pairs: Vec<(String, String)> = result
        .wheelsets
        .iter()
        .map(|w| (w.name.clone(), w.contact_element.clone()))
        .collect();
    let files = if plots && s.output.plots && result.series.len() > 1 {
        report::plots(
            out,
            &cols,
            &bodies,
            &ws_pairs,
            &format!("{}, {}", s.name, result.summary.contact),
            result.nadal_limit,
        )?
    } else {
        Vec::new()
    };
    Ok(RunOutcome {
        result,
        summary_json,
        plots: files,
    })
}

/// `railkec run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let o = args.overrides.to_overrides()?;
    let s = load_with(&args.scenario, &o)?;
    let outcome = run_scenario(&s, &args.out, !args.no_plots)?;
    if args.stats {
        let sm = &outcome.result.summary;
        let st = &sm.stats;
        eprintln!(
            "{} ({}): {} s simulated in {:.3} s wall; {} steps ({} rejected), {} RHS evaluations ({:.2} per step), {} Jacobians, {} contact evaluations ({:.2} per step)",
            s.name,
            sm.contact,
            sm.simulated,
            st.wall_s,
            st.steps,
            st.rejected_steps,
            st.rhs_evals,
            st.rhs_per_step(),
            st.jacobian_evals,
            st.contact_evals,
            st.contact_evals_per_step(),
        );
    }
    println!("wrote {}", args.out.join("summary.json").display());
    if let Some(f) = outcome.failure() {
        bail!(
            "{f} (outputs up to that time are in {})",
            args.out.display()
        );
    }
    Ok(())
}

/// `railkec check`: every file is read and its vehicle built (profiles,
/// tables, initial contact and equilibrium) without simulating, so that
/// `check` accepts exactly what `run` accepts.
pub fn check(args: &CheckArgs) -> Result<()> {
    let mut problems = Vec::new();
    for p in &args.scenarios {
        match read_scenario_with(p, &[]) {
            Ok(s) => match vehicle::scenario::vehicle(&s).and_then(|b| b.build()) {
                Ok(_) => println!(
                    "{}: ok ({} bodies, {} suspension elements, {} track segments, contact {})",
                    p.display(),
                    s.bodies.len(),
                    s.suspensions.len(),
                    s.track.segments.len(),
                    s.contact.preset
                ),
                Err(e) => problems.push(format!("{}: {}", p.display(), error_chain(&e))),
            },
            Err(d) => problems.extend(d.iter().map(|x| x.to_string())),
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    for d in &problems {
        eprintln!("{d}");
    }
    bail!("{} problem(s) found", problems.len())
}

/// An error with its sources, `outer: inner: ...`.
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        cur = c.source();
    }
    s
}

/// A progress bar on stderr for runs longer than a second: simulated time,
/// real-time factor and ETA (silent when stderr is not a terminal). A run
/// that slows to a crawl says so on stderr in any case: when the simulated
/// time advanced over the last [`CRAWL_WINDOW_S`] of wall time is less than
/// [`CRAWL_FRACTION`] of the run's average rate, with the mean step size.
struct Progress {
    start: std::time::Instant,
    t_end: f64,
    label: String,
    bar: Option<indicatif::ProgressBar>,
    last_check: u32,
    /// Wall time, simulated time and accepted steps at the start of the current crawl window.
    window: (f64, f64, u64),
    steps: u64,
    last_warning: f64,
}

/// Wall-time window over which a crawl is detected, s.
const CRAWL_WINDOW_S: f64 = 5.0;
/// A window whose simulated-time rate is below this fraction of the run's
/// average rate is a crawl.
const CRAWL_FRACTION: f64 = 0.05;

impl Progress {
    fn new(t_end: f64, label: &str) -> Self {
        Self {
            start: std::time::Instant::now(),
            t_end,
            label: label.to_string(),
            bar: None,
            last_check: 0,
            window: (0.0, 0.0, 0),
            steps: 0,
            last_warning: f64::NEG_INFINITY,
        }
    }

    fn update(&mut self, t: f64) {
        self.steps += 1;
        // Look at the clock every 64 steps only.
        self.last_check = self.last_check.wrapping_add(1);
        if !self.last_check.is_multiple_of(64) {
            return;
        }
        let wall = self.start.elapsed().as_secs_f64();
        let (w0, t0, n0) = self.window;
        if wall - w0 >= CRAWL_WINDOW_S {
            let rate = (t - t0) / (wall - w0);
            let average = t / wall;
            if rate < CRAWL_FRACTION * average && wall - self.last_warning > 6.0 * CRAWL_WINDOW_S {
                let steps = self.steps - n0;
                let msg = format!(
                    "{}: slowed to a crawl at t = {t:.4} s: {:.2e} s simulated in the last {:.0} s of wall \
                     ({steps} steps, mean step {:.2e} s; the run's average is {:.2e} s per wall second)",
                    self.label,
                    t - t0,
                    wall - w0,
                    (t - t0) / steps.max(1) as f64,
                    average
                );
                match &self.bar {
                    Some(b) => b.println(msg),
                    None => eprintln!("{msg}"),
                }
                self.last_warning = wall;
            }
            self.window = (wall, t, self.steps);
        }
        if self.bar.is_none() {
            if wall < 1.0 || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                return;
            }
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_prefix(self.label.clone());
            self.bar = Some(b);
        }
        if let Some(b) = &self.bar {
            let frac = (t / self.t_end).clamp(0.0, 1.0);
            let rtf = t / wall.max(1e-9);
            let eta = if frac > 0.0 {
                wall * (1.0 - frac) / frac
            } else {
                f64::NAN
            };
            b.set_position((frac * 1000.0) as u64);
            b.set_message(format!(
                "t = {t:.2} / {:.2} s, {rtf:.1}x real time, ETA {eta:.0} s",
                self.t_end
            ));
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
