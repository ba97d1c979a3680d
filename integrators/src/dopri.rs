//! Explicit Dormand-Prince 5(4) with dense output (the ode45 analogue).
//!
//! # References
//! * J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
//!   J. Comput. Appl. Math. 6 (1980) 19-26.
//! * E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential
//!   Equations I*, 2nd ed., Springer 1993, II.4-II.6 (step control, initial
//!   step, the continuous extension of DOPRI5).

use crate::error::IntegratorError;
use crate::integrator::{
    Integrator, StepOutcome, check_len, count_failure, eval_rhs, hairer_initial_step,
};
use crate::options::SolverOptions;
use crate::problem::{OdeProblem, RhsError};
use crate::stats::Stats;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Difference of the 5th- and 4th-order weights (error estimate).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense-output weights (Hairer, Norsett, Wanner I, II.6, DOPRI5 `contd5`).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

/// Dormand-Prince 5(4) with FSAL, error control on `rtol`/`atol`, maximum
/// step, and 4th-order dense output. All work arrays are allocated in
/// [`DormandPrince::new`]; a step allocates nothing.
#[derive(Debug, Clone)]
pub struct DormandPrince<P> {
    problem: P,
    opts: SolverOptions,
    n: usize,
    t: f64,
    t_prev: f64,
    h: f64,
    x: Vec<f64>,
    /// `k[0]` holds f at the current point (FSAL); `k[6]` the new one.
    k: [Vec<f64>; 7],
    x_new: Vec<f64>,
    x_stage: Vec<f64>,
    atol: Vec<f64>,
    /// Dense-output coefficients of the last step (`rcont1..5`).
    rcont: [Vec<f64>; 5],
    t_stop: Option<f64>,
    rejected_last: bool,
    stats: Stats,
}

impl<P: OdeProblem> DormandPrince<P> {
    /// Sets up the integration of `problem` from `(t0, x0)`; evaluates `f(t0, x0)`
    /// and chooses the first step unless [`SolverOptions::initial_step`] is given.
    pub fn new(
        problem: P,
        t0: f64,
        x0: &[f64],
        opts: SolverOptions,
    ) -> Result<Self, IntegratorError> {
        let n = problem.dim();
        opts.validate(n)?;
        check_len("x0", n, x0.len())?;
        let z = || vec![0.0; n];
        let mut s = Self {
            atol: opts.atol.to_vec(n),
            problem,
            opts,
            n,
            t: t0,
            t_prev: t0,
            h: 0.0,
            x: x0.to_vec(),
            k: [z(), z(), z(), z(), z(), z(), z()],
            x_new: z(),
            x_stage: z(),
            rcont: [z(), z(), z(), z(), z()],
            t_stop: None,
            rejected_last: false,
            stats: Stats::default(),
        };
        s.start(t0)?;
        Ok(s)
    }

    /// Gives the problem back.
    pub fn into_problem(self) -> P {
        self.problem
    }

    /// The options in force.
    pub fn options(&self) -> &SolverOptions {
        &self.opts
    }

    fn start(&mut self, t0: f64) -> Result<(), IntegratorError> {
        if !t0.is_finite() {
            return Err(IntegratorError::NonFiniteInitialCondition {
                what: format!("t0 = {t0}"),
            });
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            return Err(IntegratorError::NonFiniteInitialCondition {
                what: format!("x0[{i}] = {}", self.x[i]),
            });
        }
        self.t = t0;
        self.t_prev = t0;
        if let Err(reason) = eval_rhs(
            &mut self.problem,
            &mut self.stats,
            t0,
            &self.x,
            &mut self.k[0],
        )? {
            return Err(IntegratorError::Rhs {
                t: t0,
                source: RhsError::Fatal {
                    reason: format!("initial point: {reason}"),
                },
            });
        }
        for i in 0..self.n {
            self.rcont[0][i] = self.x[i];
            self.rcont[1][i] = 0.0;
            self.rcont[2][i] = 0.0;
            self.rcont[3][i] = 0.0;
            self.rcont[4][i] = 0.0;
        }
        self.h = match self.opts.initial_step {
            Some(h0) => h0.min(self.opts.max_step),
            None => {
                let scale = &mut self.x_stage;
                for i in 0..self.n {
                    scale[i] = self.atol[i] + self.opts.rtol * self.x[i].abs();
                }
                let [k0, k1, k2, ..] = &mut self.k;
                hairer_initial_step(
                    &mut self.problem,
                    &mut self.stats,
                    t0,
                    &self.x,
                    k0,
                    scale,
                    5,
                    self.opts.max_step,
                    k1,
                    k2,
                )?
            }
        };
        Ok(())
    }

    /// The six stages after the first, into `k[1..7]` and `x_new`.
    /// Returns `Ok(Err(reason))` on a recoverable RHS failure.
    fn stages(&mut self, h: f64) -> Result<Result<(), String>, IntegratorError> {
        let n = self.n;
        let t = self.t;
        let x = &self.x;
        let xs = &mut self.x_stage;
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        macro_rules! eval {
            ($tt:expr, $out:expr) => {
                if let Err(r) = eval_rhs(&mut self.problem, &mut self.stats, $tt, xs, $out)? {
                    return Ok(Err(r));
                }
            };
        }
        for i in 0..n {
            xs[i] = x[i] + h * A21 * k1[i];
        }
        eval!(t + C2 * h, k2);
        for i in 0..n {
            xs[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        eval!(t + C3 * h, k3);
        for i in 0..n {
            xs[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        eval!(t + C4 * h, k4);
        for i in 0..n {
            xs[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        eval!(t + C5 * h, k5);
        for i in 0..n {
            xs[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        eval!(t + h, k6);
        for i in 0..n {
            self.x_new[i] =
                x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        let xs = &self.x_new;
        if let Err(r) = eval_rhs(&mut self.problem, &mut self.stats, t + h, xs, k7)? {
            return Ok(Err(r));
        }
        Ok(Ok(()))
    }

    fn error_norm(&self, h: f64) -> f64 {
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let mut s = 0.0;
        for i in 0..self.n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol[i] + self.opts.rtol * self.x[i].abs().max(self.x_new[i].abs());
            let r = e / sc;
            s += r * r;
        }
        (s / self.n.max(1) as f64).sqrt()
    }
}

impl<P: OdeProblem> Integrator<P> for DormandPrince<P> {
    fn step(&mut self) -> Result<StepOutcome, IntegratorError> {
        let mut failures = 0u32;
        loop {
            let t = self.t;
            let min_step = 16.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE);
            let mut h = self.h.min(self.opts.max_step);
            let mut hits_stop = false;
            if let Some(ts) = self.t_stop {
                // Stretch by up to 1% (never past max_step) rather than leave a sliver step.
                if t + h >= ts
                    || (t + 1.01 * h >= ts && ts - t <= self.opts.max_step * (1.0 + 1e-10))
                {
                    h = ts - t;
                    hits_stop = true;
                }
            }
            if h < min_step {
                return Err(IntegratorError::StepSizeUnderflow { t, h });
            }
            match self.stages(h)? {
                Err(_) => {
                    self.stats.recoverable_rhs_failures += 1;
                    self.stats.rejected_steps += 1;
                    self.h = 0.5 * h;
                    self.rejected_last = true;
                }
                Ok(()) => {
                    let err = self.error_norm(h);
                    if err <= 1.0 {
                        let t_new = if hits_stop {
                            self.t_stop.unwrap_or(t + h)
                        } else {
                            t + h
                        };
                        // Dense output of this step, before the state moves on.
                        {
                            let [k1, _, k3, k4, k5, k6, k7] = &self.k;
                            let [r1, r2, r3, r4, r5] = &mut self.rcont;
                            for i in 0..self.n {
                                let ydiff = self.x_new[i] - self.x[i];
                                let bspl = h * k1[i] - ydiff;
                                r1[i] = self.x[i];
                                r2[i] = ydiff;
                                r3[i] = bspl;
                                r4[i] = ydiff - h * k7[i] - bspl;
                                r5[i] = h
                                    * (D1 * k1[i]
                                        + D3 * k3[i]
                                        + D4 * k4[i]
                                        + D5 * k5[i]
                                        + D6 * k6[i]
                                        + D7 * k7[i]);
                            }
                        }
                        std::mem::swap(&mut self.x, &mut self.x_new);
                        // x_new now holds the old state; keep the new one for the hook.
                        self.x_new.copy_from_slice(&self.x);
                        match self.problem.step_accepted(t_new, &mut self.x) {
                            Ok(false) => {
                                self.k.swap(0, 6);
                            }
                            Ok(true) => {
                                self.stats.projections += 1;
                                // Blend the correction linearly into the dense output.
                                for i in 0..self.n {
                                    self.rcont[1][i] += self.x[i] - self.x_new[i];
                                }
                                let [k0, ..] = &mut self.k;
                                if let Err(reason) = eval_rhs(
                                    &mut self.problem,
                                    &mut self.stats,
                                    t_new,
                                    &self.x,
                                    k0,
                                )? {
                                    return Err(IntegratorError::Rhs {
                                        t: t_new,
                                        source: RhsError::Fatal {
                                            reason: format!("at the projected state: {reason}"),
                                        },
                                    });
                                }
                            }
                            Err(RhsError::Recoverable { .. }) => {
                                // Undo the step and retry smaller.
                                std::mem::swap(&mut self.x, &mut self.x_new);
                                let old = &self.rcont[0];
                                self.x.copy_from_slice(old);
                                self.stats.recoverable_rhs_failures += 1;
                                self.stats.rejected_steps += 1;
                                self.h = 0.5 * h;
                                self.rejected_last = true;
                                count_failure(
                                    &mut failures,
                                    self.opts.max_consecutive_failures,
                                    t,
                                )?;
                                continue;
                            }
                            Err(source @ RhsError::Fatal { .. }) => {
                                return Err(IntegratorError::Rhs { t: t_new, source });
                            }
                        }
                        self.t_prev = t;
                        self.t = t_new;
                        self.stats.steps += 1;
                        let mut factor = if err == 0.0 {
                            MAX_FACTOR
                        } else {
                            (SAFETY * err.powf(-0.2)).clamp(MIN_FACTOR, MAX_FACTOR)
                        };
                        if self.rejected_last {
                            factor = factor.min(1.0);
                        }
                        self.rejected_last = false;
                        // A clipped last step says nothing about the natural size.
                        let base = if hits_stop { self.h.max(h) } else { h };
                        self.h = (base * factor).min(self.opts.max_step);
                        if hits_stop {
                            self.t_stop = None;
                            return Ok(StepOutcome::ReachedStop);
                        }
                        return Ok(StepOutcome::Continue);
                    }
                    self.stats.rejected_steps += 1;
                    self.stats.error_test_failures += 1;
                    let factor = (SAFETY * err.powf(-0.2)).clamp(MIN_FACTOR, 1.0);
                    self.h = h * factor;
                    self.rejected_last = true;
                }
            }
            count_failure(&mut failures, self.opts.max_consecutive_failures, t)?;
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn state(&self) -> &[f64] {
        &self.x
    }

    fn t_previous(&self) -> f64 {
        self.t_prev
    }

    fn next_step_size(&self) -> f64 {
        self.h
    }

    fn order(&self) -> usize {
        5
    }

    fn interpolate_in_place(&self, t: f64, out: &mut [f64]) -> Result<(), IntegratorError> {
        check_len("out", self.n, out.len())?;
        let (a, b) = (self.t_prev, self.t);
        let span = b - a;
        let tol = 1e-12 * span.abs().max(f64::MIN_POSITIVE) + 4.0 * f64::EPSILON * b.abs();
        if !(t >= a - tol && t <= b + tol) {
            return Err(IntegratorError::InterpolationOutOfRange {
                t,
                t_min: a,
                t_max: b,
            });
        }
        if span == 0.0 {
            out.copy_from_slice(&self.x);
            return Ok(());
        }
        let th = (t - a) / span;
        let th1 = 1.0 - th;
        let [r1, r2, r3, r4, r5] = &self.rcont;
        for i in 0..self.n {
            out[i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])));
        }
        Ok(())
    }

    crate::integrator::shared_integrator_accessors!();

    fn reinit(&mut self, t: f64, x: &[f64]) -> Result<(), IntegratorError> {
        check_len("x", self.n, x.len())?;
        self.x.copy_from_slice(x);
        self.rejected_last = false;
        self.start(t)
    }
}
