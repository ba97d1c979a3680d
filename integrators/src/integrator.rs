//! The common interface of the integrators, so that a driver can choose the
//! method at run time.

use crate::error::IntegratorError;
use crate::problem::{OdeProblem, RhsError};
use crate::stats::Stats;

/// What one call of [`Integrator::step`] achieved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// One step was accepted; integration can go on.
    Continue,
    /// One step was accepted and it ended exactly on the stop time set by
    /// [`Integrator::set_stop_time`] (which is then cleared).
    ReachedStop,
}

/// A one-step-at-a-time integrator of an [`OdeProblem`] (forward in time).
pub trait Integrator<P: OdeProblem> {
    /// Takes one accepted step (retrying internally after rejections).
    fn step(&mut self) -> Result<StepOutcome, IntegratorError>;

    /// Current time (end of the last accepted step).
    fn t(&self) -> f64;

    /// State at [`Integrator::t`] (after any correction by `step_accepted`).
    fn state(&self) -> &[f64];

    /// Start of the last accepted step (equals `t()` before the first step).
    fn t_previous(&self) -> f64;

    /// Size of the next step to be attempted (units of `t`).
    fn next_step_size(&self) -> f64;

    /// Current order of the method (5 for Dormand-Prince).
    fn order(&self) -> usize;

    /// Writes the interpolated state at `t` (within the last accepted step,
    /// `t_previous() <= t <= t()`) into `out`, without allocating.
    fn interpolate_in_place(&self, t: f64, out: &mut [f64]) -> Result<(), IntegratorError>;

    /// Allocating twin of [`Integrator::interpolate_in_place`].
    fn interpolate(&self, t: f64) -> Result<Vec<f64>, IntegratorError> {
        let mut out = vec![0.0; self.state().len()];
        self.interpolate_in_place(t, &mut out)?;
        Ok(out)
    }

    /// Counters so far.
    fn stats(&self) -> &Stats;

    /// The problem being integrated.
    fn problem(&self) -> &P;

    /// The problem being integrated, mutable. If you change its dynamics
    /// discontinuously, call [`Integrator::reinit`] afterwards.
    fn problem_mut(&mut self) -> &mut P;

    /// Steps will not pass `t_stop`; the step that reaches it ends on it
    /// exactly and returns [`StepOutcome::ReachedStop`]. `None` clears it.
    fn set_stop_time(&mut self, t_stop: Option<f64>) -> Result<(), IntegratorError>;

    /// Restarts from `(t, x)` (order 1, new initial step, fresh Jacobian),
    /// keeping the counters. Use after a discontinuity of the state or model.
    fn reinit(&mut self, t: f64, x: &[f64]) -> Result<(), IntegratorError>;

    /// Steps until `t() == t_end` exactly (the last step is clipped).
    fn advance_to(&mut self, t_end: f64) -> Result<(), IntegratorError> {
        if t_end == self.t() {
            return Ok(());
        }
        self.set_stop_time(Some(t_end))?;
        loop {
            match self.step() {
                Ok(StepOutcome::ReachedStop) => return Ok(()),
                Ok(StepOutcome::Continue) => {}
                Err(e) => {
                    self.set_stop_time(None)?;
                    return Err(e);
                }
            }
        }
    }
}

/// Result of one guarded RHS evaluation: `Ok(Err(reason))` is a recoverable failure.
pub(crate) type EvalResult = Result<Result<(), String>, IntegratorError>;

/// Evaluates the RHS, counts it, checks it is finite and separates recoverable
/// from fatal failures.
#[inline]
pub(crate) fn eval_rhs<P: OdeProblem>(
    problem: &mut P,
    stats: &mut Stats,
    t: f64,
    x: &[f64],
    dxdt: &mut [f64],
) -> EvalResult {
    stats.rhs_evals += 1;
    match problem.rhs_in_place(t, x, dxdt) {
        Ok(()) => {}
        Err(RhsError::Recoverable { reason }) => return Ok(Err(reason)),
        Err(source @ RhsError::Fatal { .. }) => return Err(IntegratorError::Rhs { t, source }),
    }
    check_finite(t, dxdt)?;
    Ok(Ok(()))
}

/// Error naming the first non-finite component, if any.
#[inline]
pub(crate) fn check_finite(t: f64, v: &[f64]) -> Result<(), IntegratorError> {
    // x * 0 is NaN exactly for NaN and infinities; four independent sums keep
    // the test vectorisable and off the add-latency chain.
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            acc[l] += c[l] * 0.0;
        }
    }
    for (l, x) in rest.iter().enumerate() {
        acc[l] += x * 0.0;
    }
    if (acc[0] + acc[1] + acc[2] + acc[3]).is_nan() {
        let (component, &value) = v
            .iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite())
            .expect("non-finite entry");
        return Err(IntegratorError::NonFiniteRhs {
            t,
            component,
            value,
        });
    }
    Ok(())
}

/// Root-mean-square norm of `v / scale`.
#[inline]
pub(crate) fn rms_norm(v: &[f64], scale: &[f64]) -> f64 {
    let mut s = 0.0;
    for (a, b) in v.iter().zip(scale) {
        let r = a / b;
        s += r * r;
    }
    (s / v.len().max(1) as f64).sqrt()
}

/// Root-mean-square norm of `v * w` (`w` the inverse error weights), with
/// four independent partial sums.
#[inline]
pub(crate) fn wrms_norm(v: &[f64], w: &[f64]) -> f64 {
    let n = v.len().min(w.len());
    let (v, w) = (&v[..n], &w[..n]);
    let mut acc = [0.0f64; 4];
    let (vc, wc) = (v.chunks_exact(4), w.chunks_exact(4));
    let (vr, wr) = (vc.remainder(), wc.remainder());
    for (a, b) in vc.zip(wc) {
        for l in 0..4 {
            let r = a[l] * b[l];
            acc[l] += r * r;
        }
    }
    for (l, (a, b)) in vr.iter().zip(wr).enumerate() {
        let r = a * b;
        acc[l] += r * r;
    }
    (((acc[0] + acc[1]) + (acc[2] + acc[3])) / n.max(1) as f64).sqrt()
}

/// Checks `x` has the problem's length.
/// The checks every integrator's constructor makes: the options against the
/// problem's dimension and the length of the initial state. Returns the
/// dimension.
pub(crate) fn check_start<P: OdeProblem>(
    problem: &P,
    x0: &[f64],
    opts: &crate::options::SolverOptions,
) -> Result<usize, IntegratorError> {
    let n = problem.dim();
    opts.validate(n)?;
    check_len("x0", n, x0.len())?;
    Ok(n)
}

pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), IntegratorError> {
    if expected != found {
        return Err(IntegratorError::DimensionMismatch {
            what,
            expected,
            found,
        });
    }
    Ok(())
}

/// Hairer-Norsett-Wanner automatic initial step (II.4, "Starting step size")
/// for a method of order `order`, with `f0 = f(t0, x0)` given. Uses two
/// scratch vectors of length `n`. Returns `Ok(Err(..))` on a recoverable failure.
pub(crate) fn hairer_initial_step<P: OdeProblem>(
    problem: &mut P,
    stats: &mut Stats,
    t0: f64,
    x0: &[f64],
    f0: &[f64],
    scale: &[f64],
    order: usize,
    max_step: f64,
    x1: &mut [f64],
    f1: &mut [f64],
) -> Result<f64, IntegratorError> {
    let d0 = rms_norm(x0, scale);
    let d1 = rms_norm(f0, scale);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(max_step);
    for i in 0..x0.len() {
        x1[i] = x0[i] + h0 * f0[i];
    }
    let d2 = match eval_rhs(problem, stats, t0 + h0, x1, f1)? {
        Ok(()) => {
            let mut s = 0.0;
            for i in 0..x0.len() {
                let r = (f1[i] - f0[i]) / scale[i];
                s += r * r;
            }
            (s / x0.len().max(1) as f64).sqrt() / h0
        }
        // A failing trial point: be cautious.
        Err(_) => return Ok(h0.min(max_step)),
    };
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (1e-6f64).max(h0 * 1e-3)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / (order as f64 + 1.0))
    };
    Ok((100.0 * h0).min(h1).min(max_step))
}

/// Validates a stop time for [`Integrator::set_stop_time`]: it must lie
/// strictly after the current time `t` (shared by every method).
pub(crate) fn checked_stop_time(
    t: f64,
    t_stop: Option<f64>,
) -> Result<Option<f64>, IntegratorError> {
    match t_stop {
        Some(ts) if ts.is_nan() || ts <= t => {
            Err(IntegratorError::TargetBehind { t, t_target: ts })
        }
        other => Ok(other),
    }
}

/// Counts one more consecutive failed attempt of the step from `t`: an
/// error once `failures` reaches `max` (shared by every method).
pub(crate) fn count_failure(failures: &mut u32, max: u32, t: f64) -> Result<(), IntegratorError> {
    *failures += 1;
    if *failures >= max {
        return Err(IntegratorError::TooManyFailures {
            t,
            failures: *failures,
        });
    }
    Ok(())
}

/// The [`Integrator`] methods that every method implements alike over its
/// fields `stats`, `problem`, `t` and `t_stop`: [`Integrator::stats`],
/// [`Integrator::problem`], [`Integrator::problem_mut`] and
/// [`Integrator::set_stop_time`]. Invoked inside an `impl Integrator<P>`.
macro_rules! shared_integrator_accessors {
    () => {
        fn stats(&self) -> &Stats {
            &self.stats
        }

        fn problem(&self) -> &P {
            &self.problem
        }

        fn problem_mut(&mut self) -> &mut P {
            &mut self.problem
        }

        fn set_stop_time(&mut self, t_stop: Option<f64>) -> Result<(), IntegratorError> {
            self.t_stop = crate::integrator::checked_stop_time(self.t, t_stop)?;
            Ok(())
        }
    };
}
pub(crate) use shared_integrator_accessors;
