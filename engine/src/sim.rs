//! The simulation driver: consistent start, integration to an end time,
//! interpolated outputs at a fixed interval, time series of coordinates,
//! velocities, reactions and element outputs, and errors that keep the
//! partial result.

use std::time::Instant;

use integrators::{DormandPrince, Integrator, IntegratorError, Ndf, SolverOptions, Stats};

use crate::body::BodyHandle;
use crate::error::EngineError;
use crate::system::{EngineStats, System};

/// Which integrator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverChoice {
    /// Explicit Dormand-Prince 5(4) (ode45).
    #[default]
    DormandPrince,
    /// Variable-order NDF/BDF (ode15s) for stiff systems.
    Ndf,
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// Integrator.
    pub solver: SolverChoice,
    /// Integrator options (tolerances, max step, ...).
    pub solver_options: SolverOptions,
    /// Start time, s.
    pub t0: f64,
    /// End time, s.
    pub t_end: f64,
    /// Output interval, s (outputs at `t0 + k * interval`, and at `t_end`).
    pub output_interval: f64,
}

impl SimulationOptions {
    /// Dormand-Prince from 0 to `t_end` with outputs every `output_interval` (s).
    pub fn new(t_end: f64, output_interval: f64, solver_options: SolverOptions) -> Self {
        Self {
            solver: SolverChoice::DormandPrince,
            solver_options,
            t0: 0.0,
            t_end,
            output_interval,
        }
    }
}

/// Recorded time series (row-major: one row per output time).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    /// Output times, s.
    pub t: Vec<f64>,
    /// Coordinate names and units (columns of `q` and `qdot`).
    pub coordinate_names: Vec<(String, String)>,
    /// Multiplier names (columns of `lambda`).
    pub multiplier_names: Vec<String>,
    /// Element output names and units (columns of `outputs`).
    pub output_names: Vec<(String, String)>,
    /// Coordinates, `t.len() x n_q` row-major, SI.
    pub q: Vec<f64>,
    /// Velocities, same layout, SI.
    pub qdot: Vec<f64>,
    /// Lagrange multipliers, `t.len() x n_lambda`.
    pub lambda: Vec<f64>,
    /// Element outputs, `t.len() x n_outputs`.
    pub outputs: Vec<f64>,
}

impl TimeSeries {
    /// Number of output rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Coordinates at row `i`.
    pub fn q_row(&self, i: usize) -> &[f64] {
        row(&self.q, self.coordinate_names.len(), i)
    }
    /// Velocities at row `i`.
    pub fn qdot_row(&self, i: usize) -> &[f64] {
        row(&self.qdot, self.coordinate_names.len(), i)
    }
    /// Multipliers at row `i`.
    pub fn lambda_row(&self, i: usize) -> &[f64] {
        row(&self.lambda, self.multiplier_names.len(), i)
    }
    /// Element outputs at row `i`.
    pub fn outputs_row(&self, i: usize) -> &[f64] {
        row(&self.outputs, self.output_names.len(), i)
    }
    /// A coordinate's time series by name (`"body.y"`).
    pub fn coordinate(&self, name: &str) -> Option<Vec<f64>> {
        let n = self.coordinate_names.len();
        let j = self.coordinate_names.iter().position(|(c, _)| c == name)?;
        Some((0..self.len()).map(|i| self.q[i * n + j]).collect())
    }
    /// An element output's time series by name (`"element.fy"`).
    pub fn output(&self, name: &str) -> Option<Vec<f64>> {
        let n = self.output_names.len();
        let j = self.output_names.iter().position(|(c, _)| c == name)?;
        Some((0..self.len()).map(|i| self.outputs[i * n + j]).collect())
    }
}

/// A finished (or partial) run.
pub struct SimulationResult {
    /// The recorded time series.
    pub series: TimeSeries,
    /// Engine counters.
    pub engine_stats: EngineStats,
    /// Integrator counters.
    pub integrator_stats: Stats,
    /// Wall-clock time of the integration, s.
    pub wall_time: f64,
    /// Time reached, s.
    pub t_reached: f64,
    /// The system in its final state (`None` only if the integrator failed
    /// while starting, which consumes it).
    pub system: Option<System>,
}

/// A failed run: the error (with simulated time and the failing body,
/// element or constraint) and everything computed before it.
pub struct SimulationFailure {
    /// What failed.
    pub error: EngineError,
    /// The partial result up to the failure.
    pub partial: SimulationResult,
}

impl std::fmt::Debug for SimulationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "SimulationFailure({}, {} rows)",
            self.error,
            self.partial.series.len()
        )
    }
}

impl std::fmt::Display for SimulationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (partial result: {} output rows up to t = {} s)",
            self.error,
            self.partial.series.len(),
            self.partial.t_reached
        )
    }
}

impl std::error::Error for SimulationFailure {}

fn record(
    sys: &mut System,
    t: f64,
    x: &[f64],
    ts: &mut TimeSeries,
    out: &mut [f64],
) -> Result<(), EngineError> {
    sys.evaluate_for_output(t, x)?;
    ts.t.push(t);
    ts.q.extend_from_slice(sys.q());
    ts.qdot.extend_from_slice(sys.qdot());
    ts.lambda.extend_from_slice(sys.lambda());
    sys.outputs_in_place(out);
    ts.outputs.extend_from_slice(out);
    Ok(())
}

fn integrator_error(sys: &mut System, e: IntegratorError, t: f64) -> EngineError {
    // The system's structured error explains RHS failures; otherwise wrap the integrator's.
    match (&e, sys.take_error()) {
        (IntegratorError::Rhs { .. }, Some(se)) => se,
        (
            IntegratorError::TooManyFailures { .. } | IntegratorError::StepSizeUnderflow { .. },
            Some(se),
        ) => EngineError::Integrator {
            time: t,
            reason: format!("{e}; last model failure: {se}"),
        },
        _ => EngineError::Integrator {
            time: t,
            reason: e.to_string(),
        },
    }
}

/// Runs `system` as `opts` says: consistent initialisation at `opts.t0`, then
/// integration with outputs every `opts.output_interval`.
pub fn simulate(
    system: System,
    opts: &SimulationOptions,
) -> Result<SimulationResult, Box<SimulationFailure>> {
    simulate_with_progress(system, opts, &mut |_| {})
}

/// As [`simulate`], calling `progress(t)` with the simulated time after
/// every accepted step (for progress bars; keep it cheap).
pub fn simulate_with_progress(
    mut system: System,
    opts: &SimulationOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationResult, Box<SimulationFailure>> {
    let mut ts = TimeSeries {
        coordinate_names: system.coordinate_names(),
        multiplier_names: system.multiplier_names(),
        output_names: system
            .output_names()
            .into_iter()
            .map(|o| (o.name, o.unit))
            .collect(),
        ..TimeSeries::default()
    };
    let fail = |error: EngineError,
                ts: TimeSeries,
                system: Option<System>,
                t: f64,
                stats: Stats,
                wall: f64| {
        Box::new(SimulationFailure {
            error,
            partial: SimulationResult {
                series: ts,
                engine_stats: system.as_ref().map(|s| *s.stats()).unwrap_or_default(),
                integrator_stats: stats,
                wall_time: wall,
                t_reached: t,
                system,
            },
        })
    };
    if !(opts.output_interval > 0.0
        && opts.t_end > opts.t0
        && opts.t_end.is_finite()
        && opts.t0.is_finite())
    {
        let e = EngineError::InvalidModel {
            field: "simulation times".into(),
            message: format!(
                "need t_end > t0 and output_interval > 0, got t0 = {}, t_end = {}, interval = {}",
                opts.t0, opts.t_end, opts.output_interval
            ),
        };
        return Err(fail(e, ts, Some(system), opts.t0, Stats::default(), 0.0));
    }
    let mut out = vec![0.0; ts.output_names.len()];
    let x0 = match system.initial_state(opts.t0) {
        Ok(x) => x,
        Err(e) => return Err(fail(e, ts, Some(system), opts.t0, Stats::default(), 0.0)),
    };
    if let Err(e) = record(&mut system, opts.t0, &x0, &mut ts, &mut out) {
        return Err(fail(e, ts, Some(system), opts.t0, Stats::default(), 0.0));
    }
    system.reset_stats();
    let start = Instant::now();
    if let Err(e) = opts.solver_options.validate(x0.len()) {
        let e = EngineError::Integrator {
            time: opts.t0,
            reason: e.to_string(),
        };
        return Err(fail(e, ts, Some(system), opts.t0, Stats::default(), 0.0));
    }
    let start_err = |e: IntegratorError| EngineError::Integrator {
        time: opts.t0,
        reason: e.to_string(),
    };
    let mut system = Some(system);
    let mut t = opts.t0;
    let mut x = x0;
    let mut k: u64 = 1;
    let mut stats = Stats::default();
    let mut guard = ZenoGuard::default();
    loop {
        let sys = system.take().expect("the system between segments");
        // (system, integrator stats, t reached, result)
        let started = match opts.solver {
            SolverChoice::DormandPrince => new_segment(
                DormandPrince::new(sys, t, &x, opts.solver_options.clone()),
                DormandPrince::into_problem,
                opts,
                &mut ts,
                &mut out,
                &mut k,
                progress,
            ),
            SolverChoice::Ndf => new_segment(
                Ndf::new(sys, t, &x, opts.solver_options.clone()),
                Ndf::into_problem,
                opts,
                &mut ts,
                &mut out,
                &mut k,
                progress,
            ),
        };
        let (sys, seg_stats, t_seg, res) = match started {
            Ok((sys, stats, t, res)) => (Some(sys), stats, t, res),
            Err(e) => (None, Stats::default(), t, Err(start_err(e))),
        };
        stats += &seg_stats;
        match res {
            Ok(SegmentEnd::Finished) => {
                let wall = start.elapsed().as_secs_f64();
                let system = sys.expect("a finished run returns its system");
                return Ok(SimulationResult {
                    series: ts,
                    engine_stats: *system.stats(),
                    integrator_stats: stats,
                    wall_time: wall,
                    t_reached: t_seg,
                    system: Some(system),
                });
            }
            Ok(SegmentEnd::Switch { t: te, x: xe, row }) => {
                let mut sys = sys.expect("a segment that ends at an event returns its system");
                let r = guard
                    .check(te)
                    .and_then(|_| sys.switch_unilateral(te, &xe, row));
                match r {
                    Ok(xn) => {
                        x = xn;
                        t = te;
                        system = Some(sys);
                    }
                    Err(e) => {
                        let wall = start.elapsed().as_secs_f64();
                        return Err(fail(e, ts, Some(sys), te, stats, wall));
                    }
                }
            }
            Err(e) => {
                let wall = start.elapsed().as_secs_f64();
                return Err(fail(e, ts, sys, t_seg, stats, wall));
            }
        }
    }
}

/// Sums the counters of consecutive integrator segments.
/// Unilateral switches closer together than [`ZenoGuard::WINDOW`] in a row
/// more than [`ZenoGuard::MAX`] times stop the run (a contact chattering
/// without time advancing).
#[derive(Debug, Default)]
struct ZenoGuard {
    last: Option<f64>,
    count: usize,
}

impl ZenoGuard {
    const WINDOW: f64 = 1e-9;
    const MAX: usize = 50;
    fn check(&mut self, t: f64) -> Result<(), EngineError> {
        if self.last.is_some_and(|l| t - l < Self::WINDOW) {
            self.count += 1;
        } else {
            self.count = 0;
        }
        self.last = Some(t);
        if self.count > Self::MAX {
            return Err(EngineError::Integrator {
                time: t,
                reason: format!(
                    "{} unilateral contact switches within {} s of each other: the contact chatters \
                     (Zeno); try a positive release tension or a larger restitution threshold",
                    Self::MAX,
                    Self::WINDOW
                ),
            });
        }
        Ok(())
    }
}

/// Row `i` of a row-major table `v` of rows of `width` values.
fn row(v: &[f64], width: usize, i: usize) -> &[f64] {
    &v[i * width..(i + 1) * width]
}

/// The system after a segment, the integrator's stats, the time reached and
/// how the segment ended.
type SegmentRun = (System, Stats, f64, Result<SegmentEnd, EngineError>);

/// A segment run by a newly started integrator ([`run_segment`]): the system
/// back (`into_problem`), the integrator's stats, the time reached and how
/// the segment ended; the integrator's start error if it did not start (the
/// system is then gone with it).
fn new_segment<I: Integrator<System>>(
    started: Result<I, IntegratorError>,
    into_problem: fn(I) -> System,
    opts: &SimulationOptions,
    ts: &mut TimeSeries,
    out: &mut [f64],
    k: &mut u64,
    progress: &mut dyn FnMut(f64),
) -> Result<SegmentRun, IntegratorError> {
    let (integ, res) = run_segment(started?, opts, ts, out, k, progress);
    let (t, stats) = (integ.t(), *integ.stats());
    Ok((into_problem(integ), stats, t, res))
}

/// Why a segment of integration (one integrator, one state layout) ended.
enum SegmentEnd {
    /// At the end time.
    Finished,
    /// At a unilateral event at `t` (state `x` in the segment's layout) of
    /// the unilateral row `row` ([`System::pending_unilateral`]).
    Switch { t: f64, x: Vec<f64>, row: usize },
}

/// Earliest crossing of a track joint by any body in `(t_prev, t_now]`,
/// located by bisection on the dense output: `(time, body)`.
fn find_joint_crossing<I: Integrator<System>>(
    integ: &mut I,
    s_prev: &[f64],
    s_now: &[f64],
    x: &mut [f64],
) -> Result<Option<(f64, usize)>, EngineError> {
    let joints = integ.problem().track_joints().to_vec();
    if joints.is_empty() {
        return Ok(None);
    }
    let nb = s_prev.len();
    let mut best: Option<(f64, usize)> = None;
    for b in 0..nb {
        let s1 = s_now[b];
        let s0 = s_prev[b];
        let crossed = joints
            .iter()
            .copied()
            .find(|&j| (s0 < j && j <= s1) || (s1 <= j && j < s0));
        let Some(sj) = crossed else { continue };
        let dir = if s1 >= s0 { 1.0 } else { -1.0 };
        let hi = bisect_last_step(integ, x, |sys| dir * (sys.q()[6 * b] - sj) >= 0.0)?;
        if best.is_none_or(|(tb, _)| hi < tb) {
            best = Some((hi, b));
        }
    }
    Ok(best)
}

fn record_until<I: Integrator<System>>(
    integ: &mut I,
    opts: &SimulationOptions,
    k: &mut u64,
    t_upto: f64,
    x: &mut [f64],
    ts: &mut TimeSeries,
    out: &mut [f64],
) -> Result<(), EngineError> {
    let next = |k: u64| (opts.t0 + k as f64 * opts.output_interval).min(opts.t_end);
    while ts.t.last().is_none_or(|&l| l < opts.t_end) && next(*k) <= t_upto {
        let tk = next(*k);
        integ
            .interpolate_in_place(tk, x)
            .map_err(|e| EngineError::Integrator {
                time: t_upto,
                reason: e.to_string(),
            })?;
        record(integ.problem_mut(), tk, x, ts, out)?;
        *k += 1;
    }
    Ok(())
}

/// Steps any integrator of a [`System`] to `opts.t_end`, recording outputs
/// at `opts.t0 + k * opts.output_interval` (interpolated) and at `t_end`.
///
/// Track joints where the track frame's rate jumps (cant rate, curvature)
/// are events: the crossing time of each body is located on the dense output,
/// the body's coordinate velocities are remapped so that its absolute
/// velocity is continuous (the system's `cross_track_joint_in_place`) and the
/// integrator restarts there.
///
/// A unilateral switch ([`System::switch_unilateral`]) changes the state's
/// dimension, which one integrator cannot follow: this function stops there
/// with an error; [`simulate`] restarts a new integrator at each switch.
pub fn run_integrator<I: Integrator<System>>(
    integ: I,
    opts: &SimulationOptions,
    ts: &mut TimeSeries,
    out: &mut [f64],
    progress: &mut dyn FnMut(f64),
) -> (I, Result<(), EngineError>) {
    let mut k: u64 = 1;
    let (integ, res) = run_segment(integ, opts, ts, out, &mut k, progress);
    let res = match res {
        Ok(SegmentEnd::Finished) => Ok(()),
        Ok(SegmentEnd::Switch { t, .. }) => Err(EngineError::Integrator {
            time: t,
            reason:
                "a unilateral constraint row switches here, which changes the state's dimension: \
                     run the system with engine::simulate"
                    .into(),
        }),
        Err(e) => Err(e),
    };
    (integ, res)
}

/// The earliest time in the last step at which a unilateral row must switch
/// (the system's indicator turns positive), by bisection on the dense
/// output, and that row. Call when the accepted state has a pending switch.
fn locate_unilateral<I: Integrator<System>>(
    integ: &mut I,
    x: &mut [f64],
    row_now: usize,
) -> Result<(f64, usize), EngineError> {
    let mut row = row_now;
    let hi = bisect_last_step(integ, x, |sys| match sys.pending_unilateral() {
        Some(u) => {
            row = u;
            true
        }
        None => false,
    })?;
    Ok((hi, row))
}

/// Bisection on the dense output of the last step `(t_previous, t]` for
/// the earliest time at which `passed` holds (it holds at `t`, not at
/// `t_previous`): the system is evaluated at each midpoint
/// ([`System::evaluate_for_output`]) and `passed` is asked there; at most 60
/// halvings, fewer when the interval reaches round-off. Returns the upper
/// end of the final interval (where `passed` holds); `x` holds the last
/// midpoint's state.
fn bisect_last_step<I: Integrator<System>>(
    integ: &mut I,
    x: &mut [f64],
    mut passed: impl FnMut(&mut System) -> bool,
) -> Result<f64, EngineError> {
    let (mut lo, mut hi) = (integ.t_previous(), integ.t());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        integ
            .interpolate_in_place(mid, x)
            .map_err(|e| EngineError::Integrator {
                time: mid,
                reason: e.to_string(),
            })?;
        integ.problem_mut().evaluate_for_output(mid, x)?;
        if passed(integ.problem_mut()) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}

/// [`run_integrator`]'s loop, ending at the end time or at the first
/// unilateral switch; `k` is the index of the next output time.
fn run_segment<I: Integrator<System>>(
    mut integ: I,
    opts: &SimulationOptions,
    ts: &mut TimeSeries,
    out: &mut [f64],
    k: &mut u64,
    progress: &mut dyn FnMut(f64),
) -> (I, Result<SegmentEnd, EngineError>) {
    let mut x = vec![0.0; integ.state().len()];
    let nb = integ.problem().bodies().len();
    let mut s_prev: Vec<f64> = (0..nb).map(|b| integ.problem().q()[6 * b]).collect();
    // Reused every step (no allocation per step).
    let mut s_now = vec![0.0; nb];
    let unilateral = integ.problem().has_unilateral();
    if let Err(e) = integ.set_stop_time(Some(opts.t_end)) {
        let t = integ.t();
        let err = integrator_error(integ.problem_mut(), e, t);
        return (integ, Err(err));
    }
    loop {
        let outcome = match integ.step() {
            Ok(o) => o,
            Err(e) => {
                let t = integ.t();
                let err = integrator_error(integ.problem_mut(), e, t);
                return (integ, Err(err));
            }
        };
        let t_now = integ.t();
        // The system holds the accepted state after `step_accepted`.
        for (b, s) in s_now.iter_mut().enumerate() {
            *s = integ.problem().q()[6 * b];
        }
        let pending = if unilateral {
            integ.problem_mut().pending_unilateral()
        } else {
            None
        };
        let crossing = match find_joint_crossing(&mut integ, &s_prev, &s_now, &mut x) {
            Ok(c) => c,
            Err(e) => return (integ, Err(e)),
        };
        if let Some(u) = pending {
            let (te, row) = match locate_unilateral(&mut integ, &mut x, u) {
                Ok(r) => r,
                Err(e) => return (integ, Err(e)),
            };
            if crossing.is_none_or(|(tc, _)| te < tc) {
                if let Err(e) = record_until(&mut integ, opts, k, te, &mut x, ts, out) {
                    return (integ, Err(e));
                }
                if let Err(e) = integ.interpolate_in_place(te, &mut x) {
                    return (
                        integ,
                        Err(EngineError::Integrator {
                            time: te,
                            reason: e.to_string(),
                        }),
                    );
                }
                progress(te);
                return (integ, Ok(SegmentEnd::Switch { t: te, x, row }));
            }
        }
        if let Some((tc, b)) = crossing {
            if let Err(e) = record_until(&mut integ, opts, k, tc, &mut x, ts, out) {
                return (integ, Err(e));
            }
            let r = integ
                .interpolate_in_place(tc, &mut x)
                .map_err(|e| EngineError::Integrator {
                    time: tc,
                    reason: e.to_string(),
                })
                .and_then(|_| {
                    integ
                        .problem_mut()
                        .cross_track_joint_in_place(tc, &mut x, BodyHandle(b))
                });
            if let Err(e) = r {
                return (integ, Err(e));
            }
            let r = integ
                .reinit(tc, &x)
                .and_then(|_| integ.set_stop_time(Some(opts.t_end)));
            if let Err(e) = r {
                let err = integrator_error(integ.problem_mut(), e, tc);
                return (integ, Err(err));
            }
            if let Err(e) = integ.problem_mut().accept_state(tc, &x) {
                return (integ, Err(e));
            }
            for (b, s) in s_prev.iter_mut().enumerate() {
                *s = integ.problem().q()[6 * b];
            }
            continue;
        }
        if unilateral {
            // The bisection above did not run: the system still holds the
            // accepted state.
            integ.problem_mut().track_unilateral_gaps();
        }
        std::mem::swap(&mut s_prev, &mut s_now);
        if let Err(e) = record_until(&mut integ, opts, k, t_now, &mut x, ts, out) {
            return (integ, Err(e));
        }
        progress(t_now);
        if matches!(outcome, integrators::StepOutcome::ReachedStop) || t_now >= opts.t_end {
            return (integ, Ok(SegmentEnd::Finished));
        }
    }
}
