//! `railkec critical-speed`: the nonlinear critical speed of a vehicle on
//! tangent track.
//!
//! The scenario is run at a grid of speeds from its initial lateral
//! perturbation (the file's `y_mm`/`yaw_mrad`, or `--offset-mm` on every
//! wheelset). Each run is classified from the lateral displacement of its
//! wheelsets over the last seconds:
//!
//! * the amplitude `A` of a window is half the peak-to-peak of `y` (peaks
//!   refined by a parabola through the sample and its neighbours), the
//!   largest over the wheelsets;
//! * the envelope's rate `sigma = ln(A_last / A_prev) / window` compares the
//!   last window with the one before;
//! * **decaying** if `A_last < --min-amplitude-mm` or `sigma < -decay_rate`;
//!   **sustained** otherwise (a limit cycle, or a growing oscillation); a
//!   run that stops early (derailment, a wheel leaving its profile,
//!   non-convergence) counts as unstable (**failed**);
//! * a sustained oscillation faster than `--max-frequency-hz` (mean-crossing
//!   frequency) is a **vibration** (e.g. a wheelset bouncing on a stiff
//!   contact), not hunting, and counts as stable.
//!
//! The critical speed lies between the highest decaying speed below the
//! first unstable one and that unstable speed; the bracket is refined by
//! bisection (with `--jobs N > 1`, by (N+1)-section: N speeds a round, run in
//! parallel on a rayon pool) down to `--tol`. Speeds reach the scenario
//! through [`vehicle::scenario::Override`] of `motion.speed_m_s`, checked as
//! the file's own value. A run that would leave the track before its end
//! time is refused up front.
//!
//! Outputs in `--out`: `critical_speed.csv` (one row per run),
//! `critical_speed.json` (result and settings) and `critical_speed.png`
//! (limit-cycle amplitude against speed).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use serde_json::json;
use vehicle::scenario::schema::{BodyKind, SegmentSpec};
use vehicle::scenario::{Override, Scenario};

use crate::cmd::run::{ScenarioOverrides, load_with};
use crate::plot::{LineStyle, Panel, Series, draw_panels};

/// Options of `railkec critical-speed`.
#[derive(Debug, Args)]
pub struct CriticalSpeedArgs {
    /// Scenario file on tangent track (e.g. scenarios/manchester_vehicle1_tangent.toml).
    pub scenario: PathBuf,
    /// Lowest speed of the grid, m/s.
    #[arg(long, default_value_t = 20.0)]
    pub v_min: f64,
    /// Highest speed of the grid, m/s.
    #[arg(long, default_value_t = 100.0)]
    pub v_max: f64,
    /// Number of grid speeds from v_min to v_max (>= 2).
    #[arg(long, default_value_t = 9)]
    pub steps: usize,
    /// Width of the final bracket, m/s.
    #[arg(long, default_value_t = 0.5)]
    pub tol: f64,
    /// Runs in parallel (rayon pool size); default: the available cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Length of each of the two windows at the end of a run that the
    /// amplitude and its rate are measured over, s.
    #[arg(long, default_value_t = 2.0)]
    pub window: f64,
    /// Amplitude below which a run counts as decayed, mm.
    #[arg(long, default_value_t = 0.05)]
    pub min_amplitude_mm: f64,
    /// Envelope decay rate above which a run counts as decaying, 1/s
    /// (amplitude falling by more than this fraction per second).
    #[arg(long, default_value_t = 0.05)]
    pub decay_rate: f64,
    /// Frequency above which a sustained oscillation counts as a vibration
    /// (stable), not hunting, Hz.
    #[arg(long, default_value_t = 25.0)]
    pub max_frequency_hz: f64,
    /// Initial lateral offset of every wheelset, mm (default: the file's y_mm).
    #[arg(long, allow_negative_numbers = true)]
    pub offset_mm: Option<f64>,
    /// Output interval of the runs, s (peaks are measured on it).
    #[arg(long, default_value_t = 0.005)]
    pub output_interval: f64,
    /// Output folder.
    #[arg(long, default_value = "critical_speed")]
    pub out: PathBuf,
    /// Overrides of the file's fields (as `railkec run`).
    #[command(flatten)]
    pub overrides: ScenarioOverrides,
    /// Skip the PNG plot.
    #[arg(long)]
    pub no_plots: bool,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Class {
    /// The oscillation decays (or has decayed below the amplitude threshold).
    Decaying,
    /// A sustained (limit cycle) or growing oscillation.
    Sustained,
    /// The run stopped early (kind: derailment, lift-off, ...): unstable.
    Failed(String),
    /// A sustained oscillation above the hunting frequency range: stable
    /// with respect to hunting.
    Vibration,
}

impl Class {
    /// Whether the speed counts as above the critical speed.
    pub fn unstable(&self) -> bool {
        matches!(self, Class::Sustained | Class::Failed(_))
    }
    /// A word for tables.
    pub fn word(&self) -> String {
        match self {
            Class::Decaying => "decaying".into(),
            Class::Sustained => "sustained".into(),
            Class::Failed(k) => format!("failed:{k}"),
            Class::Vibration => "vibration".into(),
        }
    }
}

/// Classification thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Window length, s.
    pub window: f64,
    /// Amplitude below which a run has decayed, m.
    pub min_amplitude: f64,
    /// Envelope decay rate above which a run is decaying, 1/s.
    pub decay_rate: f64,
    /// Frequency above which a sustained oscillation is a vibration, not
    /// hunting, Hz.
    pub max_frequency: f64,
}

/// The oscillation measures of one lateral history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Amplitude over the last window, m.
    pub amplitude: f64,
    /// Amplitude over the window before, m.
    pub amplitude_prev: f64,
    /// Envelope rate ln(A_last / A_prev) / window, 1/s.
    pub growth_rate: f64,
    /// Mean frequency of the mean-crossings over both windows, Hz (NaN
    /// without two crossings).
    pub frequency: f64,
}

/// Local extremum of samples `y[i-1], y[i], y[i+1]` (equally spaced) refined
/// by the parabola through them.
fn parabola_peak(a: f64, b: f64, c: f64) -> f64 {
    let den = a - 2.0 * b + c;
    if den.abs() < 1e-300 {
        return b;
    }
    let d = 0.5 * (a - c) / den;
    b - 0.25 * (a - c) * d
}

/// Half the peak-to-peak of `y` over samples with `t` in `[t0, t1]`, m;
/// extrema inside the window are refined by a parabola (exact for a sine
/// to O(h^4)). `None` with fewer than three samples.
pub fn window_amplitude(t: &[f64], y: &[f64], t0: f64, t1: f64) -> Option<f64> {
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= t0 && t[i] <= t1).collect();
    if idx.len() < 3 {
        return None;
    }
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for &i in &idx {
        let v = y[i];
        if !v.is_finite() {
            continue;
        }
        let mut p = v;
        if i > 0 && i + 1 < y.len() && i > idx[0] && i < idx[idx.len() - 1] {
            let (a, c) = (y[i - 1], y[i + 1]);
            if (v >= a && v >= c) || (v <= a && v <= c) {
                p = parabola_peak(a, v, c);
            }
        }
        hi = hi.max(p);
        lo = lo.min(p);
    }
    (hi >= lo).then_some(0.5 * (hi - lo))
}

/// Mean frequency of the upward crossings of the mean over `[t0, t1]`, Hz.
pub fn crossing_frequency(t: &[f64], y: &[f64], t0: f64, t1: f64) -> f64 {
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= t0 && t[i] <= t1).collect();
    if idx.len() < 3 {
        return f64::NAN;
    }
    let mean = idx.iter().map(|&i| y[i]).sum::<f64>() / idx.len() as f64;
    let mut cross = Vec::new();
    for w in idx.windows(2) {
        let (a, b) = (y[w[0]] - mean, y[w[1]] - mean);
        if a < 0.0 && b >= 0.0 {
            cross.push(t[w[0]] + (t[w[1]] - t[w[0]]) * (-a) / (b - a));
        }
    }
    if cross.len() < 2 {
        return f64::NAN;
    }
    (cross.len() - 1) as f64 / (cross[cross.len() - 1] - cross[0])
}

/// The oscillation measures of `y(t)` over the two windows ending at the
/// last sample. `None` when the history is shorter than two windows.
pub fn oscillation(t: &[f64], y: &[f64], window: f64) -> Option<Oscillation> {
    let t_end = *t.last()?;
    if t_end - t.first()? < 2.0 * window - 1e-9 {
        return None;
    }
    let a = window_amplitude(t, y, t_end - window, t_end)?;
    let p = window_amplitude(t, y, t_end - 2.0 * window, t_end - window)?;
    let growth_rate = if a > 0.0 && p > 0.0 {
        (a / p).ln() / window
    } else if a > 0.0 {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    };
    Some(Oscillation {
        amplitude: a,
        amplitude_prev: p,
        growth_rate,
        frequency: crossing_frequency(t, y, t_end - 2.0 * window, t_end),
    })
}

/// The class of a completed run's oscillation.
pub fn classify(o: &Oscillation, c: &Criteria) -> Class {
    if o.amplitude < c.min_amplitude || o.growth_rate < -c.decay_rate {
        Class::Decaying
    } else if o.frequency > c.max_frequency {
        Class::Vibration
    } else {
        Class::Sustained
    }
}

/// One run of the search.
#[derive(Debug, Clone)]
pub struct SpeedRun {
    /// Speed, m/s.
    pub speed: f64,
    /// Search round (0 = grid, k = k-th refinement).
    pub round: usize,
    /// Classification.
    pub class: Class,
    /// Measures of the wheelset with the largest last-window amplitude (for
    /// a run that stopped before two windows: the amplitude of its whole
    /// history, the rest NaN).
    pub oscillation: Option<Oscillation>,
    /// That wheelset.
    pub body: String,
    /// Simulated time reached, s.
    pub simulated: f64,
    /// Failure message of a run that stopped early.
    pub failure: Option<String>,
    /// Wall time of the run, s.
    pub wall_s: f64,
}

/// Where the search ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Critical speed in `(lo, hi]`, m/s.
    Bracket {
        /// Highest decaying speed below `hi`.
        lo: f64,
        /// Lowest unstable speed.
        hi: f64,
    },
    /// Every grid speed decays: the critical speed is above v_max.
    AboveRange,
    /// Already the lowest speed is unstable: the critical speed is below v_min.
    BelowRange,
}

/// What the search needs to run one speed.
pub struct Search {
    /// The scenario file.
    pub path: PathBuf,
    /// Overrides of every run (contact, end time, offsets, output interval, `--set`).
    pub base: Vec<Override>,
    /// The wheel-rail set-up shared by every run (KEC tables built once).
    pub wheel_rail: Arc<vehicle::WheelRail>,
    /// Wheelset names (their `y` is measured).
    pub wheelsets: Vec<String>,
    /// Classification thresholds.
    pub criteria: Criteria,
    /// Output interval of the runs, s (set on the read scenario: a file
    /// without an `[output]` table has nothing to override).
    pub output_interval: f64,
}

impl Search {
    /// Runs the scenario at `speed`.
    pub fn run(&self, speed: f64, round: usize) -> Result<SpeedRun> {
        let mut o = self.base.clone();
        o.push(Override::new("motion.speed_m_s", format!("{speed:?}")));
        let mut s = load_with(&self.path, &o)?;
        s.output.interval_s = self.output_interval;
        let model = vehicle::scenario::vehicle_with(&s, self.wheel_rail.clone())?
            .build()
            .with_context(|| format!("building the vehicle at {speed} m/s"))?;
        let res = model.run();
        let t = &res.series.t;
        let mut best: Option<(String, Oscillation)> = None;
        for w in &self.wheelsets {
            let y = res
                .series
                .coordinate(&format!("{w}.y"))
                .ok_or_else(|| anyhow!("no coordinate {w}.y in the run"))?;
            // A run that stopped early may be shorter than two windows: its
            // amplitude is then that of the whole history.
            let osc = oscillation(t, &y, self.criteria.window).or_else(|| {
                res.failure.as_ref()?;
                let (t0, t1) = (*t.first()?, *t.last()?);
                Some(Oscillation {
                    amplitude: window_amplitude(t, &y, t0, t1)?,
                    amplitude_prev: f64::NAN,
                    growth_rate: f64::NAN,
                    frequency: f64::NAN,
                })
            });
            if let Some(osc) = osc
                && best
                    .as_ref()
                    .is_none_or(|(_, b)| osc.amplitude > b.amplitude)
            {
                best = Some((w.clone(), osc));
            }
        }
        let failure = res.failure.as_ref().map(|f| f.to_string());
        let class = match (&res.failure, &best) {
            (Some(f), _) => Class::Failed(f.kind().to_string()),
            (None, Some((_, o))) => classify(o, &self.criteria),
            (None, None) => bail!(
                "the run at {speed} m/s is shorter than two windows of {} s: raise end_time_s or lower --window",
                self.criteria.window
            ),
        };
        Ok(SpeedRun {
            speed,
            round,
            class,
            oscillation: best.as_ref().map(|b| b.1),
            body: best.map(|b| b.0).unwrap_or_default(),
            simulated: res.summary.simulated,
            failure,
            wall_s: res.summary.stats.wall_s,
        })
    }
}

/// Evenly spaced speeds from `lo` to `hi` (both included).
pub fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// The bracket of the first unstable speed in `runs` (sorted by speed):
/// `(highest decaying below it, it)`. `None` if none is unstable; the lower
/// end is `None` if the first is unstable.
pub fn first_unstable(runs: &[&SpeedRun]) -> Option<(Option<f64>, f64)> {
    let i = runs.iter().position(|r| r.class.unstable())?;
    Some((i.checked_sub(1).map(|j| runs[j].speed), runs[i].speed))
}

/// Runs a set of speeds for search round `round`.
pub type RunAll<'a> = dyn Fn(&[f64], usize) -> Result<Vec<SpeedRun>> + 'a;

/// The search: the grid, then refinement rounds of `jobs` speeds inside the
/// bracket until it is narrower than `tol`. `run_all` runs a set of speeds
/// (in parallel) for a round.
pub fn search(
    grid_speeds: &[f64],
    tol: f64,
    jobs: usize,
    run_all: &RunAll<'_>,
) -> Result<(Outcome, Vec<SpeedRun>)> {
    let mut all = run_all(grid_speeds, 0)?;
    let sorted = |all: &[SpeedRun]| {
        let mut v: Vec<SpeedRun> = all.to_vec();
        v.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        v
    };
    let g = sorted(&all);
    let refs: Vec<&SpeedRun> = g.iter().collect();
    let (mut lo, mut hi) = match first_unstable(&refs) {
        None => return Ok((Outcome::AboveRange, all)),
        Some((None, _)) => return Ok((Outcome::BelowRange, all)),
        Some((Some(lo), hi)) => (lo, hi),
    };
    let mut round = 1;
    while hi - lo > tol {
        let n = jobs.max(1);
        let pts: Vec<f64> = (1..=n)
            .map(|k| lo + (hi - lo) * k as f64 / (n + 1) as f64)
            .collect();
        let mut res = run_all(&pts, round)?;
        res.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        let refs: Vec<&SpeedRun> = res.iter().collect();
        match first_unstable(&refs) {
            None => lo = pts[n - 1],
            Some((l, h)) => {
                hi = h;
                if let Some(l) = l {
                    lo = l;
                }
            }
        }
        all.extend(res);
        round += 1;
    }
    Ok((Outcome::Bracket { lo, hi }, all))
}

/// Length of a scenario's track, m, and whether every segment is a tangent.
fn track_length(s: &Scenario) -> (f64, bool) {
    let mut len = 0.0;
    let mut tangent = true;
    for seg in &s.track.segments {
        match seg {
            SegmentSpec::Tangent { length_m } => len += length_m,
            SegmentSpec::Transition { length_m } | SegmentSpec::Curve { length_m, .. } => {
                tangent = false;
                len += length_m
            }
        }
    }
    (len, tangent)
}

fn check_args(a: &CriticalSpeedArgs) -> Result<()> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(a.v_min) {
        bail!("--v-min: found {}, expected a speed in m/s > 0", a.v_min);
    }
    if !(a.v_max.is_finite() && a.v_max > a.v_min) {
        bail!(
            "--v-max: found {}, expected a speed above --v-min ({})",
            a.v_max,
            a.v_min
        );
    }
    if a.steps < 2 {
        bail!("--steps: found {}, expected at least 2", a.steps);
    }
    if !pos(a.tol) {
        bail!(
            "--tol: found {}, expected a bracket width in m/s > 0",
            a.tol
        );
    }
    if a.jobs == Some(0) {
        bail!("--jobs: found 0, expected at least 1");
    }
    if !pos(a.window) {
        bail!("--window: found {}, expected a time in s > 0", a.window);
    }
    if !(a.min_amplitude_mm.is_finite() && a.min_amplitude_mm >= 0.0) {
        bail!(
            "--min-amplitude-mm: found {}, expected >= 0",
            a.min_amplitude_mm
        );
    }
    if !pos(a.max_frequency_hz) {
        bail!(
            "--max-frequency-hz: found {}, expected a frequency in Hz > 0",
            a.max_frequency_hz
        );
    }
    if !(a.decay_rate.is_finite() && a.decay_rate >= 0.0) {
        bail!(
            "--decay-rate: found {}, expected a rate in 1/s >= 0",
            a.decay_rate
        );
    }
    if !pos(a.output_interval) {
        bail!(
            "--output-interval: found {}, expected a time in s > 0",
            a.output_interval
        );
    }
    if let Some(y) = a.offset_mm
        && !y.is_finite()
    {
        bail!("--offset-mm: found {y}, expected a lateral offset in mm");
    }
    Ok(())
}

/// `railkec critical-speed`.
pub fn run(args: &CriticalSpeedArgs) -> Result<()> {
    check_args(args)?;
    let mut base = args.overrides.to_overrides()?;
    let s0 = load_with(&args.scenario, &base)?;
    let wheelsets: Vec<String> = s0
        .bodies
        .iter()
        .filter(|b| b.kind == BodyKind::Wheelset)
        .map(|b| b.name.clone())
        .collect();
    if let Some(y) = args.offset_mm {
        for w in &wheelsets {
            base.push(Override::new(format!("body[{w}].y_mm"), format!("{y:?}")));
        }
    }
    let s0 = load_with(&args.scenario, &base)?;
    let perturbed = s0
        .bodies
        .iter()
        .any(|b| b.kind == BodyKind::Wheelset && (b.y_mm != 0.0 || b.yaw_mrad != 0.0));
    if !perturbed && s0.track.irregularities.is_none() {
        bail!(
            "{}: no wheelset starts displaced (y_mm, yaw_mrad all 0) and the track is ideal, so every run stays centred: give --offset-mm or a wheelset's y_mm",
            args.scenario.display()
        );
    }
    let (length, tangent) = track_length(&s0);
    if !tangent {
        eprintln!(
            "warning: {}: the track has curves or transitions; the critical speed is meant on tangent track",
            args.scenario.display()
        );
    }
    let front = s0.bodies.iter().map(|b| b.x_m).fold(f64::MIN, f64::max);
    let reach = s0.motion.start_s_m + front + args.v_max * s0.end_time_s;
    if reach > length {
        bail!(
            "{}: at --v-max {} m/s the front body reaches s = {:.1} m by end_time_s = {} s, but the track is {:.1} m long: lengthen the tangent, or lower --v-max or --end-time",
            args.scenario.display(),
            args.v_max,
            reach,
            s0.end_time_s,
            length
        );
    }
    if s0.end_time_s < 2.0 * args.window {
        bail!(
            "--window {} s: two windows do not fit in end_time_s = {} s",
            args.window,
            s0.end_time_s
        );
    }
    let search_ctx = Search {
        path: args.scenario.clone(),
        base,
        wheel_rail: vehicle::scenario::build::wheel_rail(&s0)?,
        wheelsets,
        criteria: Criteria {
            window: args.window,
            min_amplitude: args.min_amplitude_mm * 1e-3,
            decay_rate: args.decay_rate,
            max_frequency: args.max_frequency_hz,
        },
        output_interval: args.output_interval,
    };
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("starting the rayon pool")?;
    let run_all = |speeds: &[f64], round: usize| -> Result<Vec<SpeedRun>> {
        use rayon::prelude::*;
        let res: Vec<Result<SpeedRun>> = pool.install(|| {
            speeds
                .par_iter()
                .map(|&v| {
                    let r = search_ctx.run(v, round);
                    if let Ok(r) = &r {
                        eprintln!("{}", describe(r));
                    }
                    r
                })
                .collect()
        });
        res.into_iter().collect()
    };
    let started = std::time::Instant::now();
    let (outcome, mut runs) = search(
        &grid(args.v_min, args.v_max, args.steps),
        args.tol,
        jobs,
        &run_all,
    )?;
    runs.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_csv(&args.out.join("critical_speed.csv"), &runs)?;
    let (status, critical, bracket) = match &outcome {
        Outcome::Bracket { lo, hi } => ("found", 0.5 * (lo + hi), vec![*lo, *hi]),
        Outcome::AboveRange => ("above_v_max", f64::NAN, vec![]),
        Outcome::BelowRange => ("below_v_min", f64::NAN, vec![]),
    };
    let j = json!({
        "scenario": s0.name,
        "contact": s0.contact.preset,
        "status": status,
        "critical_speed_m_s": if critical.is_finite() { json!(critical) } else { serde_json::Value::Null },
        "bracket_m_s": bracket,
        "runs": runs.len(),
        "wall_s": started.elapsed().as_secs_f64(),
        "settings": {
            "v_min_m_s": args.v_min, "v_max_m_s": args.v_max, "steps": args.steps,
            "tol_m_s": args.tol, "jobs": jobs, "window_s": args.window,
            "min_amplitude_mm": args.min_amplitude_mm, "decay_rate_1_s": args.decay_rate,
            "max_frequency_hz": args.max_frequency_hz,
            "offset_mm": args.offset_mm, "end_time_s": s0.end_time_s,
            "output_interval_s": args.output_interval,
        },
    });
    std::fs::write(
        args.out.join("critical_speed.json"),
        serde_json::to_string_pretty(&j)? + "\n",
    )
    .with_context(|| format!("writing {}", args.out.join("critical_speed.json").display()))?;
    if !args.no_plots {
        plot(
            &args.out.join("critical_speed.png"),
            &runs,
            &outcome,
            &format!("{} ({})", s0.name, s0.contact.preset),
        )?;
    }
    match outcome {
        Outcome::Bracket { lo, hi } => println!(
            "critical speed {:.2} m/s ({:.1} km/h): decaying at {lo:.3} m/s, unstable at {hi:.3} m/s ({} runs; {})",
            critical,
            critical * 3.6,
            runs.len(),
            args.out.join("critical_speed.csv").display()
        ),
        Outcome::AboveRange => println!(
            "no sustained oscillation up to --v-max {} m/s: the critical speed is above it ({} runs)",
            args.v_max,
            runs.len()
        ),
        Outcome::BelowRange => println!(
            "unstable already at --v-min {} m/s: the critical speed is below it ({} runs)",
            args.v_min,
            runs.len()
        ),
    }
    Ok(())
}

fn describe(r: &SpeedRun) -> String {
    let o = r.oscillation;
    format!(
        "  {:8.3} m/s: {:<20} amplitude {:8.4} mm (before {:8.4} mm), rate {:+.3} 1/s, {:.2} Hz, {} [{:.1} s wall]",
        r.speed,
        r.class.word(),
        o.map_or(f64::NAN, |o| o.amplitude * 1e3),
        o.map_or(f64::NAN, |o| o.amplitude_prev * 1e3),
        o.map_or(f64::NAN, |o| o.growth_rate),
        o.map_or(f64::NAN, |o| o.frequency),
        r.body,
        r.wall_s
    )
}

fn write_csv(path: &Path, runs: &[SpeedRun]) -> Result<()> {
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            "nan".into()
        }
    };
    let mut s = String::from(
        "speed_m_s,round,class,amplitude_mm,amplitude_prev_mm,growth_rate_1_s,frequency_hz,wheelset,simulated_s,wall_s,failure\n",
    );
    for r in runs {
        let o = r.oscillation;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            f(r.speed),
            r.round,
            r.class.word(),
            f(o.map_or(f64::NAN, |o| o.amplitude * 1e3)),
            f(o.map_or(f64::NAN, |o| o.amplitude_prev * 1e3)),
            f(o.map_or(f64::NAN, |o| o.growth_rate)),
            f(o.map_or(f64::NAN, |o| o.frequency)),
            r.body,
            f(r.simulated),
            f(r.wall_s),
            r.failure.as_deref().unwrap_or("").replace('"', "'")
        ));
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn plot(path: &Path, runs: &[SpeedRun], outcome: &Outcome, title: &str) -> Result<()> {
    let pick = |f: &dyn Fn(&Class) -> bool| -> Vec<(f64, f64)> {
        runs.iter()
            .filter(|r| f(&r.class))
            .map(|r| {
                (
                    r.speed,
                    r.oscillation.map_or(f64::NAN, |o| o.amplitude * 1e3),
                )
            })
            .filter(|p| p.1.is_finite())
            .collect()
    };
    let palette = crate::plot::PALETTE;
    let mut series = vec![];
    for (label, pts, color) in [
        ("decaying", pick(&|c| *c == Class::Decaying), palette[0]),
        ("sustained", pick(&|c| *c == Class::Sustained), palette[1]),
        (
            "vibration (above --max-frequency-hz)",
            pick(&|c| *c == Class::Vibration),
            palette[4],
        ),
        (
            "failed (amplitude before the stop)",
            pick(&|c| matches!(c, Class::Failed(_))),
            palette[3],
        ),
    ] {
        if !pts.is_empty() {
            series.push(Series::new(label, pts, color).with_style(LineStyle::Points));
        }
    }
    if let Outcome::Bracket { lo, hi } = outcome {
        let top = runs
            .iter()
            .filter_map(|r| r.oscillation.map(|o| o.amplitude * 1e3))
            .filter(|a| a.is_finite())
            .fold(0.0, f64::max)
            .max(1e-3);
        let v = 0.5 * (lo + hi);
        series.push(
            Series::new(
                &format!("critical speed {v:.2} m/s"),
                vec![(v, 0.0), (v, top)],
                palette[2],
            )
            .with_style(LineStyle::Dashed),
        );
    }
    draw_panels(
        path,
        &[Panel {
            title: format!("Limit-cycle amplitude against speed ({title})"),
            x_label: "speed [m/s]".into(),
            y_label: "lateral amplitude, last window [mm]".into(),
            series,
        }],
        1,
        (1000, 650),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(f: impl Fn(f64) -> f64, t_end: f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let n = (t_end / dt).round() as usize;
        let t: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
        let y = t.iter().map(|&t| f(t)).collect();
        (t, y)
    }

    const C: Criteria = Criteria {
        window: 2.0,
        min_amplitude: 0.05e-3,
        decay_rate: 0.05,
        max_frequency: 25.0,
    };

    /// A sine of 3 mm at 5.7 Hz sampled every 5 ms: amplitude to 1e-4
    /// relative (the parabola through the samples at each peak), rate 0,
    /// frequency exact; sustained.
    #[test]
    fn steady_sine_is_sustained_with_its_amplitude_and_frequency() {
        let (t, y) = sampled(
            |t| 0.4e-3 + 3e-3 * (std::f64::consts::TAU * 5.7 * t + 0.3).sin(),
            10.0,
            0.005,
        );
        let o = oscillation(&t, &y, 2.0).unwrap();
        assert!((o.amplitude / 3e-3 - 1.0).abs() < 1e-4, "{o:?}");
        assert!(o.growth_rate.abs() < 1e-3, "{o:?}");
        assert!((o.frequency / 5.7 - 1.0).abs() < 1e-3, "{o:?}");
        assert_eq!(classify(&o, &C), Class::Sustained);
    }

    /// An envelope e^(sigma t): the measured rate is sigma to 2 %; a
    /// decay faster than the threshold is decaying, a slower one or a
    /// growth sustained, a tiny amplitude decaying whatever its rate.
    #[test]
    fn envelope_rate_is_measured_and_classified() {
        for (sigma, class) in [
            (-0.5, Class::Decaying),
            (-0.1, Class::Decaying),
            (-0.02, Class::Sustained),
            (0.3, Class::Sustained),
        ] {
            let (t, y) = sampled(
                |t| 2e-3 * (sigma * t).exp() * (std::f64::consts::TAU * 2.0 * t).sin(),
                10.0,
                0.005,
            );
            let o = oscillation(&t, &y, 2.0).unwrap();
            assert!(
                (o.growth_rate - sigma).abs() < 0.02 * sigma.abs().max(0.1),
                "sigma {sigma}: {o:?}"
            );
            assert_eq!(classify(&o, &C), class, "sigma {sigma}: {o:?}");
        }
        // A sustained 70 Hz oscillation (a wheelset on a stiff contact) is
        // a vibration, stable for the search.
        let (t, y) = sampled(
            |t| 0.1e-3 * (std::f64::consts::TAU * 70.0 * t).sin(),
            10.0,
            0.0025,
        );
        let o = oscillation(&t, &y, 2.0).unwrap();
        assert!((o.frequency / 70.0 - 1.0).abs() < 1e-3, "{o:?}");
        assert_eq!(classify(&o, &C), Class::Vibration);
        assert!(!Class::Vibration.unstable());
        let (t, y) = sampled(|t| 1e-5 * (6.0 * t).sin(), 10.0, 0.005);
        let o = oscillation(&t, &y, 2.0).unwrap();
        assert_eq!(classify(&o, &C), Class::Decaying);
        assert!(oscillation(&t, &y, 6.0).is_none());
    }

    fn fake(speed: f64, round: usize, critical: f64) -> SpeedRun {
        SpeedRun {
            speed,
            round,
            class: if speed >= critical {
                Class::Sustained
            } else {
                Class::Decaying
            },
            oscillation: None,
            body: String::new(),
            simulated: 0.0,
            failure: None,
            wall_s: 0.0,
        }
    }

    /// With a step classification at 61.3 m/s the search brackets it to
    /// within tol for one and for three jobs, and reports the ends of the
    /// range.
    #[test]
    fn search_brackets_a_step() {
        for jobs in [1, 3] {
            let run_all = |v: &[f64], round: usize| -> Result<Vec<SpeedRun>> {
                Ok(v.iter().map(|&s| fake(s, round, 61.3)).collect())
            };
            let (out, runs) = search(&grid(20.0, 100.0, 9), 0.25, jobs, &run_all).unwrap();
            match out {
                Outcome::Bracket { lo, hi } => {
                    assert!(lo < 61.3 && hi >= 61.3 && hi - lo <= 0.25, "{lo} {hi}")
                }
                o => panic!("{o:?}"),
            }
            assert!(runs.len() > 9);
        }
        let above = |v: &[f64], r: usize| -> Result<Vec<SpeedRun>> {
            Ok(v.iter().map(|&s| fake(s, r, 500.0)).collect())
        };
        assert_eq!(
            search(&grid(20.0, 100.0, 5), 0.5, 2, &above).unwrap().0,
            Outcome::AboveRange
        );
        let below = |v: &[f64], r: usize| -> Result<Vec<SpeedRun>> {
            Ok(v.iter().map(|&s| fake(s, r, 1.0)).collect())
        };
        assert_eq!(
            search(&grid(20.0, 100.0, 5), 0.5, 2, &below).unwrap().0,
            Outcome::BelowRange
        );
    }
}
