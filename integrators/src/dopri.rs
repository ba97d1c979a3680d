//! Explicit Dormand-Prince 5(4) with dense output (the ode45 analogue).
//!
//! # References
//! * J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
//!   J. Comput. Appl. Math. 6 (1980) 19-26.
//! * E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential
//!   Equations I*, 2nd ed., Springer 1993, II.4-II.6 (step control, initial
//!   step, the continuous extension of DOPRI5).

use crate::error::{IntegratorError, Result};
use crate::integrator::{
    Integrator, StepOutcome, check_len, check_start, count_failure, eval_rhs, hairer_initial_step,
};
use crate::options::SolverOptions;
use crate::problem::{OdeProblem, RhsError};
use crate::stats::Stats;

/// The Butcher tableau of DOPRI5 (Dormand and Prince 1980; Hairer, Norsett,
/// Wanner I, Table II.5.2): nodes `c_s` and, in row `s - 1`, the coefficients
/// `a_{s,1..s}` of stage `s` (0-based; the last row is the 5th-order
/// solution's weights `b`, whose stage 7 is the next step's first, FSAL).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 6] = [
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Difference of the 5th- and 4th-order weights (error estimate), per stage.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights (Hairer, Norsett, Wanner I, II.6, DOPRI5 `contd5`), per stage.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// `out[i] = Σ_j w_j k_j[i]` over the stages given, in stage order.
fn combine(w: &[f64], k: &[Vec<f64>], out: &mut [f64]) {
    out.fill(0.0);
    for (wj, kj) in w.iter().zip(k) {
        for (o, v) in out.iter_mut().zip(kj) {
            *o += wj * v;
        }
    }
}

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
    pub fn new(problem: P, t0: f64, x0: &[f64], opts: SolverOptions) -> Result<Self> {
        let n = check_start(&problem, x0, &opts)?;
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

    fn start(&mut self, t0: f64) -> Result<()> {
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
    fn stages(&mut self, h: f64) -> Result<Result<(), String>> {
        let t = self.t;
        for stage in 1..7 {
            let (done, rest) = self.k.split_at_mut(stage);
            let xs = if stage < 6 {
                &mut self.x_stage
            } else {
                &mut self.x_new
            };
            combine(&A[stage - 1][..stage], done, xs);
            for (s, x) in xs.iter_mut().zip(&self.x) {
                *s = x + h * *s;
            }
            let xs: &[f64] = xs;
            if let Err(r) = eval_rhs(
                &mut self.problem,
                &mut self.stats,
                t + C[stage] * h,
                xs,
                &mut rest[0],
            )? {
                return Ok(Err(r));
            }
        }
        Ok(Ok(()))
    }

    fn error_norm(&self, h: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..self.n {
            let mut e = 0.0;
            for (w, k) in E.iter().zip(&self.k) {
                e += w * k[i];
            }
            let e = h * e;
            let sc = self.atol[i] + self.opts.rtol * self.x[i].abs().max(self.x_new[i].abs());
            let r = e / sc;
            s += r * r;
        }
        (s / self.n.max(1) as f64).sqrt()
    }
}

impl<P: OdeProblem> Integrator<P> for DormandPrince<P> {
    fn step(&mut self) -> Result<StepOutcome> {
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
                            let [k1, .., k7] = &self.k;
                            let [r1, r2, r3, r4, r5] = &mut self.rcont;
                            combine(&D, &self.k, r5);
                            for i in 0..self.n {
                                let ydiff = self.x_new[i] - self.x[i];
                                let bspl = h * k1[i] - ydiff;
                                r1[i] = self.x[i];
                                r2[i] = ydiff;
                                r3[i] = bspl;
                                r4[i] = ydiff - h * k7[i] - bspl;
                                r5[i] *= h;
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

    fn interpolate_in_place(&self, t: f64, out: &mut [f64]) -> Result<()> {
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

    fn reinit(&mut self, t: f64, x: &[f64]) -> Result<()> {
        check_len("x", self.n, x.len())?;
        self.x.copy_from_slice(x);
        self.rejected_last = false;
        self.start(t)
    }
}
