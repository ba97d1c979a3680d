//! Variable-step, variable-order NDF/BDF (orders 1-5) in backward-difference
//! form: ode15s's formulas (Shampine and Reichelt's NDF coefficients, the
//! difference form and its step-change matrices, the initial step) with
//! SciPy BDF's error control and Newton tolerance, and a first-iteration
//! acceptance rule of its own. The differences from ode15s are listed under
//! "Choices that differ from ode15s" below.
//!
//! The history is kept as the backward differences `D_0 = y_n, D_1 = ∇y_n,
//! ..., D_{k+2}` on an equidistant grid of spacing `h`; a change of step size
//! re-samples the interpolating polynomial (the `R U` matrices of Shampine and
//! Reichelt, §2.3). One step of order `k` solves
//! `(1 - κ_k) γ_k (y_{n+1} - y^(0)) + Σ_{j=1..k} γ_j ∇^j y_n - h f(t_{n+1}, y_{n+1}) = 0`
//! (their Eq. 2.3) by a simplified Newton iteration with the matrix
//! `I - (h / α_k) J`, `α_k = (1 - κ_k) γ_k`, and estimates the local error as
//! `(κ_k γ_k + 1/(k+1)) ∇^{k+1} y_{n+1}`.
//!
//! Reuse policy: `J` is re-evaluated only after a Newton failure with a stale
//! `J` (as ode15s does); the LU of `I - c J` is refactored when `c` moved by
//! more than [`SolverOptions::refactor_threshold`] relative (CVODE's rule) or
//! when Newton failed with an LU of another `c`. As in ode15s, the first
//! Newton correction may be accepted when the contraction rate remembered from
//! earlier iterations with the same LU predicts a remaining error below a
//! tenth of the Newton tolerance; here only when the rate was measured with
//! the current LU at exactly this `c`, is below 0.05, and for at most three steps in a row before the rate is
//! measured again (a remembered rate is wrong after a change of `c` or near a
//! fast transient with a stale `J`; measured on Van der Pol). Near-linear
//! problems at a constant step then cost 1.25 RHS evaluations per step.
//! After a step taken at `max_step` whose error estimate is far inside the
//! tolerance (below `SMOOTH_ERROR`), the step is over-resolved and both caps
//! are lifted (only the predicted-error test remains): the bogie runs of the
//! paper, capped at 0.5 ms, then cost 1.04 RHS evaluations per step.
//!
//! # Stability-aware order choice
//!
//! Orders 3-5 are not A-stable: a stiff, lightly damped oscillatory mode
//! `λ` of the Jacobian can lie, at `z = hλ`, where the formula amplifies it
//! although the exact solution decays ([`crate::stability`]). The error test
//! then rejects steps until `h` sits at the order's stability boundary, and
//! ode15s (whose users set `MaxOrder = 2` for such problems) does the same.
//! Here, for `n <=` [`SolverOptions::stability_max_dim`], the eigenvalues
//! of `J` give for each order `q = 3..=max_order` the largest step `h_q`
//! (searched up to just beyond `max_step`) at which the order is absolutely
//! stable on every damped oscillatory mode (damping ratio above
//! [`crate::stability::MIN_DAMPING_RATIO`]; real and growing modes set no
//! limit). The analysis (a dense Schur decomposition, about `25 n^3` flops)
//! runs on the symptom: at the first error-test failure at order >= 3 since
//! the Jacobian was evaluated, and then at every new Jacobian for as long
//! as the last analysis found a limit below `max_step`. If the failed step's
//! order is unstable at its `h`, the same `h` is retried at the highest
//! stable order. The order selection caps each candidate order's step at its
//! `h_q` when that is below `max_step` (so the choice is unchanged where no
//! limit binds), and a step about to be taken at an order that is unstable
//! at its `h` drops to the highest stable order; [`Stats::stability_limits`]
//! counts all three. Runs without error-test failures at orders >= 3 never
//! pay for (or see) the analysis.
//! Measured: the bogie with the elastic-2 contact (`λ ≈ -54 + 2373i` 1/s,
//! NDF3 amplifies it by 1.078 per step at 0.5 ms) went from 28 908 steps,
//! 3 787 rejections and 2.30 RHS per step (orders 3-4 at 0.2 ms) to 16 032
//! steps, 14 rejections and 1.11 RHS per step (orders 1-2 at 0.5 ms), with
//! the stationary values equal to those of an rtol = 1e-5 run to the printed
//! digits; the KEC and elastic-1 bogie runs, whose limits lie beyond
//! `max_step`, are bit-identical.
//!
//! # Choices that differ from ode15s
//!
//! Read off ode15s (MATLAB R2004-era `funfun/ode15s.m`, as described by
//! Shampine and Reichelt 1997) against this implementation:
//!
//! | | ode15s | here | why |
//! | --- | --- | --- | --- |
//! | error weights | `1 / max(max(abs(y), abs(ynew)), AbsTol/RelTol)` | `1 / (atol + rtol abs(y))` (SciPy, CVODE) | one weight vector for the Newton and error norms |
//! | error norm, test | infinity norm, `err <= rtol` | RMS norm, `err <= 1` | RMS does not let one component of a large system set every step |
//! | step after success | only after `k + 2` steps at constant `h` and `k`; `h / (1.2 (err/rtol)^(1/(k+1)))` for `k`, biases 1.3 (`k-1`) and 1.4 (`k+1`); `h` only grows, at most 10x | after `k + 1` equal steps; SciPy's safety `0.9 (2 maxit + 1) / (2 maxit + iterations)` on all three orders (no order bias); may also shrink; factor in `[0.2, 10]` | SciPy's rule, tested on the project's problems (Robertson, Van der Pol, the paper's cases) |
//! | step after an error failure | first: `max(0.1, 0.833 (rtol/err)^(1/(k+1)))`, lower order if it allows a larger step (bias 1.3); later: halve | `max(0.2, safety err^(-1/(k+1)))`; from the second failure at most 0.5 and one order lower | SciPy's rule |
//! | step after a Newton failure | `0.3 h` with a fresh `J` | the same (`NEWTON_FAIL_FACTOR`) | - |
//! | Newton test | at most 4 iterations; converged when `rate/(1-rate) |del|_inf <= 0.5 rtol` (first iteration with the old rate: `0.05 rtol`); slow when `|del| > 0.9 |del_old|` | SciPy's tolerance `max(10 eps/rtol, min(0.03, sqrt(rtol)))` on the RMS norm; `max_newton_iterations` (4); first-iteration acceptance as described above | consistent with the RMS error norm |
//! | LU refactorisation | at every change of `h` or `k` | when `c = h/alpha_k` moved by more than `refactor_threshold` (CVODE) | fewer LU factorisations at the paper's capped steps |
//! | Jacobian | re-evaluated after a Newton failure with a stale `J` | the same | - |
//! | order | at most `MaxOrder` | at most `max_order`, and orders 3-5 only where absolutely stable on the damped oscillatory modes of `J` (above) | a stiff, lightly damped mode otherwise pins the step at the order's stability boundary |
//!
//! Consequences for the paper's cases (all steps at the 0.5 ms maximum step
//! of Sect. 7.5): the error control rarely acts, so the step counts are set
//! by `max_step` under both rules; the Newton and LU policies set the cost
//! (RHS evaluations per step, LU factorisations), not the answer.
//!
//! # References
//! * L. F. Shampine, M. W. Reichelt, "The MATLAB ODE Suite", SIAM J. Sci.
//!   Comput. 18 (1997) 1-22.
//! * L. F. Shampine, *Numerical Solution of Ordinary Differential Equations*,
//!   Chapman & Hall 1994 (the NDF coefficients and step-change matrices).
//! * A. C. Hindmarsh et al., "SUNDIALS", ACM TOMS 31 (2005) 363-396 (LU reuse
//!   and convergence-rate tests).

use crate::error::IntegratorError;
use crate::integrator::{
    Integrator, StepOutcome, check_finite, check_len, check_start, count_failure, eval_rhs,
    hairer_initial_step, wrms_norm,
};
use crate::jacobian::FdJacobian;
use crate::linalg::{CscPattern, DenseLu, SparseLu};
use crate::options::{LinearSolverChoice, SolverOptions};
use crate::problem::{OdeProblem, RhsError, SparsityPattern};
use crate::stability::stable_step;
use crate::stats::Stats;

/// Highest order supported.
pub const MAX_ORDER: usize = 5;
/// Rows of the difference array: orders 0..=MAX_ORDER+2.
const ROWS: usize = MAX_ORDER + 3;
/// NDF `κ_k` of Shampine and Reichelt, Table 1 (index = order).
const KAPPA_NDF: [f64; MAX_ORDER + 2] =
    [0.0, -37.0 / 200.0, -1.0 / 9.0, -0.0823, -0.0415, 0.0, 0.0];
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
/// Step reduction after a Newton failure with a fresh Jacobian (ode15s).
const NEWTON_FAIL_FACTOR: f64 = 0.3;
/// The first Newton correction is accepted, with the contraction rate
/// remembered from earlier iterations with the same LU, when its predicted
/// remaining error is below this fraction of the Newton tolerance (ode15s
/// uses 0.05 rtol on the first and 0.5 rtol on later iterations).
const FIRST_ITERATION_TOL: f64 = 0.1;
/// Largest remembered rate with which a first correction may be accepted.
const FIRST_ITERATION_MAX_RATE: f64 = 0.05;
/// Consecutive steps accepted after one iteration before the rate is measured again.
const FIRST_ITERATION_MAX_RUN: u32 = 3;
/// Error estimate below which a step taken at `max_step` counts as
/// over-resolved: the step size is set by the user's cap, not by accuracy,
/// the predictor is far inside the tolerance and the Jacobian changes little
/// from step to step, so after such a step a remembered Newton rate is
/// trusted whatever its size (only ode15s's predicted-error test applies,
/// with [`FIRST_ITERATION_TOL`]) and for any number of steps. Steps below the
/// cap keep the capped policy ([`FIRST_ITERATION_MAX_RATE`],
/// [`FIRST_ITERATION_MAX_RUN`]).
/// Measured: the bogie KEC case (all steps at `max_step` = 0.5 ms, median
/// error estimate 3e-8, 99th percentile 2e-3, remembered rates 0.03-0.6)
/// drops from 1.95 to 1.04 RHS evaluations per step with the same answer to
/// 1e-6 mm. Van der Pol at rtol 1e-3, whose steps are accuracy-limited, loses
/// the phase of its relaxation jumps when the caps are lifted on all steps
/// with an error estimate below 1e-2, which is why the cap on `h` is part of
/// the rule.
const SMOOTH_ERROR: f64 = 1e-2;
/// Relative change of `h` below which the history is not re-sampled.
const SAME_STEP: f64 = 1e-10;

#[derive(Debug)]
enum Linear {
    Dense(DenseLu),
    Sparse(Box<SparseLu>),
}

enum Newton {
    Converged(usize),
    Diverged,
    Recoverable,
}

enum Attempt {
    Converged(usize),
    Diverged,
    Recoverable,
}

/// The Newton iteration matrix `I - c J` and the state of its reuse policy
/// (module docs): the Jacobian, its LU at `c_lu`, which of them are valid and
/// current, and the contraction rate remembered for first-iteration
/// acceptance. One struct so that the policy's state is read and reset in
/// one place.
#[derive(Debug)]
struct IterationMatrix {
    linear: Linear,
    /// Jacobian: dense column-major `n x n`, or values in the sparse pattern.
    jac: Vec<f64>,
    /// Dense scratch for an analytic Jacobian gathered into the sparse pattern.
    jac_dense: Vec<f64>,
    fd: Option<FdJacobian>,
    jac_valid: bool,
    jac_current: bool,
    lu_valid: bool,
    c_lu: f64,
    /// Newton contraction rate seen with the current LU (NaN: none yet).
    newton_rate: f64,
    /// The `c` at which `newton_rate` was measured.
    newton_rate_c: f64,
    /// Consecutive Newton solves accepted after one iteration.
    first_iteration_accepts: u32,
}

/// ode15s-class NDF/BDF integrator. Every work array is allocated in
/// [`Ndf::new`]; steps allocate nothing, except the eigenvalue analysis of a
/// new Jacobian (a Schur decomposition, at Jacobian evaluations only).
#[derive(Debug)]
pub struct Ndf<P> {
    problem: P,
    opts: SolverOptions,
    n: usize,
    gamma: [f64; MAX_ORDER + 2],
    alpha: [f64; MAX_ORDER + 2],
    error_const: [f64; MAX_ORDER + 2],
    newton_tol: f64,
    t: f64,
    t_prev: f64,
    /// Next step size to attempt (may exceed `max_step`, which clips it).
    h: f64,
    /// Grid spacing the differences refer to (the last step's size).
    h_d: f64,
    order: usize,
    interp_order: usize,
    n_equal_steps: usize,
    /// Backward differences, row `r` at `[r n, (r + 1) n)`.
    d: Vec<f64>,
    d_tmp: Vec<f64>,
    y_pred: Vec<f64>,
    psi: Vec<f64>,
    y: Vec<f64>,
    corr: Vec<f64>,
    f: Vec<f64>,
    f_pred: Vec<f64>,
    f_pred_valid: bool,
    dy: Vec<f64>,
    /// Inverse error weights `1 / (atol + rtol |y|)` of the current attempt.
    scale: Vec<f64>,
    ybak: Vec<f64>,
    atol: Vec<f64>,
    typical: Vec<f64>,
    /// The iteration matrix `I - c J` and its Jacobian/LU reuse state.
    reuse: IterationMatrix,
    /// `κ_k` of the formulas in use (NDF or BDF).
    kappa: [f64; MAX_ORDER + 2],
    /// Largest step at which order `k` is absolutely stable on the modes of
    /// the current Jacobian (`INFINITY`: no limit, or not computed).
    stable_h: [f64; MAX_ORDER + 2],
    /// Dense copy of a sparse Jacobian for its eigenvalues (empty unless
    /// the sparse LU is used and `n <= stability_max_dim`).
    jac_eig: Vec<f64>,
    /// Whether `stable_h` describes the current Jacobian.
    stability_analysed: bool,
    /// Whether the last analysis found a limit below `max_step`: then every
    /// new Jacobian is analysed at once.
    stability_binding: bool,
    /// Error estimate of the last accepted step if it was taken at
    /// `max_step` (infinite otherwise, or none yet).
    last_error: f64,
    t_stop: Option<f64>,
    stats: Stats,
}

impl<P: OdeProblem> Ndf<P> {
    /// Sets up the integration of `problem` from `(t0, x0)`: checks the
    /// options, chooses dense or sparse linear algebra, evaluates `f(t0, x0)`
    /// and the first step size (ode15s's rule unless given).
    pub fn new(problem: P, t0: f64, x0: &[f64], opts: SolverOptions) -> crate::error::Result<Self> {
        let n = check_start(&problem, x0, &opts)?;
        let pattern = problem.sparsity();
        if let Some(p) = &pattern {
            check_len("sparsity pattern", n, p.n)?;
            check_len("sparsity pattern columns", n, p.col_rows.len())?;
            if let Some(&bad) = p.col_rows.iter().flatten().find(|&&i| i >= n) {
                return Err(IntegratorError::DimensionMismatch {
                    what: "sparsity pattern row index",
                    expected: n,
                    found: bad,
                });
            }
        }
        let use_sparse = match (opts.linear_solver, &pattern) {
            (LinearSolverChoice::Dense, _) | (_, None) => false,
            (LinearSolverChoice::Sparse, Some(_)) => true,
            (LinearSolverChoice::Auto, Some(p)) => n >= opts.sparse_min_dim && 4 * p.nnz() <= n * n,
        };
        let analytic = problem.has_jacobian();
        let jac_pattern = pattern.clone().unwrap_or_else(|| SparsityPattern::dense(n));
        let (linear, jac, jac_dense, fd) = if use_sparse {
            let csc = CscPattern::from_pattern(&jac_pattern);
            let fd = (!analytic).then(|| {
                FdJacobian::new(&jac_pattern, |i, j| csc.position(i, j).expect("in pattern"))
            });
            let nnz = csc.nnz();
            let lu = SparseLu::new(csc)
                .map_err(|reason| IntegratorError::LinearSolver { t: t0, reason })?;
            let jd = if analytic {
                vec![0.0; n * n]
            } else {
                Vec::new()
            };
            (Linear::Sparse(Box::new(lu)), vec![0.0; nnz], jd, fd)
        } else {
            let fd = (!analytic).then(|| FdJacobian::new(&jac_pattern, |i, j| i + j * n));
            (
                Linear::Dense(DenseLu::new(n)),
                vec![0.0; n * n],
                Vec::new(),
                fd,
            )
        };
        let kappa = if opts.ndf {
            KAPPA_NDF
        } else {
            [0.0; MAX_ORDER + 2]
        };
        let mut gamma = [0.0; MAX_ORDER + 2];
        let mut alpha = [0.0; MAX_ORDER + 2];
        let mut error_const = [0.0; MAX_ORDER + 2];
        for k in 1..MAX_ORDER + 2 {
            gamma[k] = gamma[k - 1] + 1.0 / k as f64;
        }
        for k in 0..MAX_ORDER + 2 {
            alpha[k] = (1.0 - kappa[k]) * gamma[k];
            error_const[k] = kappa[k] * gamma[k] + 1.0 / (k as f64 + 1.0);
        }
        let newton_tol = (10.0 * f64::EPSILON / opts.rtol).max(0.03f64.min(opts.rtol.sqrt()));
        let atol = opts.atol.to_vec(n);
        let typical = atol.iter().map(|a| a / opts.rtol).collect();
        let z = || vec![0.0; n];
        let mut s = Self {
            problem,
            n,
            gamma,
            alpha,
            error_const,
            newton_tol,
            t: t0,
            t_prev: t0,
            h: 0.0,
            h_d: 0.0,
            order: 1,
            interp_order: 1,
            n_equal_steps: 0,
            d: vec![0.0; ROWS * n],
            d_tmp: vec![0.0; (MAX_ORDER + 1) * n],
            y_pred: z(),
            psi: z(),
            y: z(),
            corr: z(),
            f: z(),
            f_pred: z(),
            f_pred_valid: false,
            dy: z(),
            scale: z(),
            ybak: z(),
            atol,
            typical,
            reuse: IterationMatrix {
                linear,
                jac,
                jac_dense,
                fd,
                jac_valid: false,
                jac_current: false,
                lu_valid: false,
                c_lu: f64::NAN,
                newton_rate: f64::NAN,
                newton_rate_c: f64::NAN,
                first_iteration_accepts: 0,
            },
            last_error: f64::INFINITY,
            kappa,
            stable_h: [f64::INFINITY; MAX_ORDER + 2],
            stability_analysed: false,
            stability_binding: false,
            jac_eig: if use_sparse && !analytic && n <= opts.stability_max_dim {
                vec![0.0; n * n]
            } else {
                Vec::new()
            },
            t_stop: None,
            stats: Stats::default(),
            opts,
        };
        s.start(t0, x0)?;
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

    /// Whether the sparse (faer) LU was selected.
    pub fn uses_sparse_lu(&self) -> bool {
        matches!(self.reuse.linear, Linear::Sparse(_))
    }

    /// Forces a fresh Jacobian (and LU) at the next step, e.g. after the
    /// caller changed the problem's parameters through `problem_mut`.
    pub fn invalidate_jacobian(&mut self) {
        self.reuse.jac_valid = false;
        self.reuse.lu_valid = false;
    }

    fn start(&mut self, t0: f64, x0: &[f64]) -> Result<(), IntegratorError> {
        let n = self.n;
        if !t0.is_finite() {
            return Err(IntegratorError::NonFiniteInitialCondition {
                what: format!("t0 = {t0}"),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(IntegratorError::NonFiniteInitialCondition {
                what: format!("x0[{i}] = {}", x0[i]),
            });
        }
        self.t = t0;
        self.t_prev = t0;
        self.d.fill(0.0);
        self.d[..n].copy_from_slice(x0);
        if let Err(reason) = eval_rhs(&mut self.problem, &mut self.stats, t0, x0, &mut self.f)? {
            return Err(IntegratorError::Rhs {
                t: t0,
                source: RhsError::Fatal {
                    reason: format!("initial point: {reason}"),
                },
            });
        }
        let rtol = self.opts.rtol;
        let h0 = match self.opts.initial_step {
            Some(h0) => h0.min(self.opts.max_step),
            None => {
                // ode15s: h such that h ||f0 / max(|y0|, atol/rtol)||_inf <= sqrt(rtol) / 1.25.
                let mut rh: f64 = 0.0;
                for i in 0..n {
                    let wt = x0[i].abs().max(self.typical[i]);
                    rh = rh.max((self.f[i] / wt).abs());
                }
                rh *= 1.25 / rtol.sqrt();
                let mut h = self.opts.max_step;
                if h * rh > 1.0 {
                    h = 1.0 / rh;
                }
                if !h.is_finite() {
                    // f0 = 0 and no maximum step: fall back on a curvature estimate.
                    for i in 0..n {
                        self.scale[i] = self.atol[i] + rtol * x0[i].abs();
                    }
                    h = hairer_initial_step(
                        &mut self.problem,
                        &mut self.stats,
                        t0,
                        x0,
                        &self.f,
                        &self.scale,
                        1,
                        self.opts.max_step,
                        &mut self.y,
                        &mut self.dy,
                    )?;
                }
                h.max(16.0 * f64::EPSILON * t0.abs()).max(f64::MIN_POSITIVE)
            }
        };
        for i in 0..n {
            self.d[n + i] = h0 * self.f[i];
        }
        self.h = h0;
        self.h_d = h0;
        self.order = 1;
        self.interp_order = 1;
        self.n_equal_steps = 0;
        self.reuse.jac_valid = false;
        self.reuse.jac_current = false;
        self.reuse.lu_valid = false;
        self.reuse.newton_rate = f64::NAN;
        self.last_error = f64::INFINITY;
        self.stable_h = [f64::INFINITY; MAX_ORDER + 2];
        self.stability_analysed = false;
        self.stability_binding = false;
        Ok(())
    }

    /// Recomputes [`Ndf::stable_h`] from the eigenvalues of the current
    /// Jacobian (module docs, "Stability-aware order choice"). Allocates
    /// the Schur decomposition's work space: at most once per Jacobian,
    /// never per step.
    fn update_stability_limits(&mut self) {
        let n = self.n;
        self.stable_h = [f64::INFINITY; MAX_ORDER + 2];
        self.stability_analysed = true;
        self.stability_binding = false;
        if n == 0 || n > self.opts.stability_max_dim || self.opts.max_order < 3 {
            return;
        }
        let dense: &[f64] = match &self.reuse.linear {
            Linear::Dense(_) => &self.reuse.jac,
            Linear::Sparse(_) if !self.reuse.jac_dense.is_empty() => &self.reuse.jac_dense,
            Linear::Sparse(lu) => {
                let p = lu.pattern();
                self.jac_eig.fill(0.0);
                for j in 0..n {
                    for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                        self.jac_eig[p.row_idx[k] + j * n] = self.reuse.jac[k];
                    }
                }
                &self.jac_eig
            }
        };
        let m = nalgebra::DMatrix::from_column_slice(n, n, dense);
        let Some(schur) = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100 * n) else {
            return;
        };
        let eigenvalues = schur.complex_eigenvalues();
        for k in 3..=self.opts.max_order {
            self.stable_h[k] = stable_step(
                k,
                self.kappa[k],
                self.opts.max_step,
                eigenvalues.iter().copied(),
            );
        }
        let max_step = self.opts.max_step;
        self.stability_binding = self.stable_h.iter().any(|&h| h < max_step);
    }

    /// The highest order `<= k` that is absolutely stable at step `h` on the
    /// current Jacobian's modes (orders 1 and 2 always are).
    fn stable_order(&self, k: usize, h: f64) -> usize {
        (3..=k)
            .rev()
            .find(|&q| h <= self.stable_h[q])
            .unwrap_or(k.min(2))
    }

    #[inline]
    fn row(&self, r: usize) -> &[f64] {
        &self.d[r * self.n..(r + 1) * self.n]
    }

    /// Re-samples the history rows `0..=order` for spacing `factor * h_d`
    /// (Shampine and Reichelt §2.3: `D <- (R U)^T D`).
    fn rescale(&mut self, factor: f64) {
        let k = self.order;
        let n = self.n;
        let r = step_change_matrix(k, factor);
        let u = step_change_matrix(k, 1.0);
        let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
        for i in 0..=k {
            for j in 0..=k {
                let mut s = 0.0;
                for m in 0..=k {
                    s += r[i][m] * u[m][j];
                }
                ru[i][j] = s;
            }
        }
        // Row 0 is unchanged (ru[b][0] = δ_b0).
        for a in 1..=k {
            let out = &mut self.d_tmp[a * n..(a + 1) * n];
            out.fill(0.0);
            for b in 1..=k {
                let w = ru[b][a];
                let src = &self.d[b * n..(b + 1) * n];
                for (o, s) in out.iter_mut().zip(src) {
                    *o += w * s;
                }
            }
        }
        self.d[n..(k + 1) * n].copy_from_slice(&self.d_tmp[n..(k + 1) * n]);
    }

    /// Evaluates the Jacobian at `(t, y_pred)` (needs `f_pred`).
    fn evaluate_jacobian(&mut self, t: f64) -> Result<Result<(), String>, IntegratorError> {
        self.stats.jacobian_evals += 1;
        let n = self.n;
        if let Some(fd) = &mut self.reuse.fd {
            let problem = &mut self.problem;
            let stats = &mut self.stats;
            let mut recoverable = None;
            let res = fd.evaluate_in_place(
                &self.y_pred,
                &self.f_pred,
                &self.typical,
                &mut self.y,
                &mut self.dy,
                &mut self.reuse.jac,
                |x, f| match eval_rhs(problem, stats, t, x, f) {
                    Ok(Ok(())) => Ok(()),
                    Ok(Err(r)) => {
                        recoverable = Some(r);
                        Err(None)
                    }
                    Err(e) => Err(Some(e)),
                },
            );
            return match res {
                Ok(()) => Ok(Ok(())),
                Err(Some(e)) => Err(e),
                Err(None) => Ok(Err(recoverable.unwrap_or_default())),
            };
        }
        let target = if self.reuse.jac_dense.is_empty() {
            &mut self.reuse.jac
        } else {
            &mut self.reuse.jac_dense
        };
        match self.problem.jacobian_in_place(t, &self.y_pred, target) {
            Ok(()) => {}
            Err(RhsError::Recoverable { reason }) => return Ok(Err(reason)),
            Err(source @ RhsError::Fatal { .. }) => return Err(IntegratorError::Rhs { t, source }),
        }
        if let Some(k) = target.iter().position(|v| !v.is_finite()) {
            return Err(IntegratorError::NonFiniteJacobian {
                t,
                row: k % n,
                col: k / n,
                value: target[k],
            });
        }
        if let Linear::Sparse(lu) = &self.reuse.linear {
            let p = lu.pattern();
            for j in 0..n {
                for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                    self.reuse.jac[k] = self.reuse.jac_dense[p.row_idx[k] + j * n];
                }
            }
        }
        Ok(Ok(()))
    }

    /// Factors `I - c J`; `false` if singular.
    fn factor(&mut self, c: f64) -> bool {
        self.stats.lu_factorisations += 1;
        self.reuse.c_lu = c;
        self.reuse.newton_rate = f64::NAN;
        let n = self.n;
        let ok = match &mut self.reuse.linear {
            Linear::Dense(lu) => {
                let m = lu.matrix_mut();
                for (a, j) in m.iter_mut().zip(&self.reuse.jac) {
                    *a = -c * j;
                }
                for i in 0..n {
                    m[i + i * n] += 1.0;
                }
                lu.factor_in_place()
            }
            Linear::Sparse(lu) => {
                lu.set_shifted_in_place(c, &self.reuse.jac);
                lu.factor_in_place()
            }
        };
        self.reuse.lu_valid = ok;
        ok
    }

    /// Simplified Newton iteration for the corrector from `y_pred`.
    fn newton(&mut self, t_new: f64, c: f64) -> Result<Newton, IntegratorError> {
        let n = self.n;
        self.y.copy_from_slice(&self.y_pred);
        self.corr.fill(0.0);
        let maxit = self.opts.max_newton_iterations;
        let tol = self.newton_tol;
        let mut dy_norm_old = 0.0;
        // Corrections at round-off level of y converge whatever the rate (ode15s's `minnrm`).
        let min_norm = 100.0 * f64::EPSILON * wrms_norm(&self.y_pred, &self.scale);
        for it in 0..maxit {
            if it == 0 && self.f_pred_valid {
                self.f.copy_from_slice(&self.f_pred);
            } else {
                if eval_rhs(
                    &mut self.problem,
                    &mut self.stats,
                    t_new,
                    &self.y,
                    &mut self.f,
                )?
                .is_err()
                {
                    return Ok(Newton::Recoverable);
                }
                if it == 0 {
                    self.f_pred.copy_from_slice(&self.f);
                    self.f_pred_valid = true;
                }
            }
            for (((d, f), p), r) in self
                .dy
                .iter_mut()
                .zip(&self.f)
                .zip(&self.psi)
                .zip(&self.corr)
            {
                *d = c * f - p - r;
            }
            match &mut self.reuse.linear {
                Linear::Dense(lu) => lu.solve_in_place(&mut self.dy),
                Linear::Sparse(lu) => lu.solve_in_place(&mut self.dy),
            }
            self.stats.newton_iterations += 1;
            // Update, then the norm; on divergence y and corr are discarded.
            for ((d, y), r) in self
                .dy
                .iter()
                .zip(self.y.iter_mut())
                .zip(self.corr.iter_mut())
            {
                *y += d;
                *r += d;
            }
            let ss = {
                let v = wrms_norm(&self.dy, &self.scale);
                v * v * n.max(1) as f64
            };
            let dy_norm = (ss / n.max(1) as f64).sqrt();
            if !dy_norm.is_finite() {
                return Ok(Newton::Diverged);
            }
            if dy_norm <= min_norm {
                return Ok(Newton::Converged(it + 1));
            }
            let rate = if it > 0 {
                Some(dy_norm / dy_norm_old)
            } else {
                None
            };
            if let Some(r) = rate
                && (r >= 1.0 || r.powi((maxit - it) as i32) / (1.0 - r) * dy_norm > tol)
            {
                return Ok(Newton::Diverged);
            }
            let converged = dy_norm == 0.0
                || match rate {
                    Some(r) => r / (1.0 - r) * dy_norm < tol,
                    None => {
                        // Only with the LU of exactly this c, a small rate measured
                        // within the last few steps (stale c, a stale J near a fast
                        // transient or strong nonlinearity all invalidate it).
                        // After an over-resolved step at max_step (SMOOTH_ERROR) neither cap applies.
                        let smooth = self.last_error < SMOOTH_ERROR;
                        let ok = c == self.reuse.newton_rate_c
                            && self.reuse.newton_rate < 1.0
                            && (smooth
                                || (self.reuse.newton_rate <= FIRST_ITERATION_MAX_RATE
                                    && self.reuse.first_iteration_accepts
                                        < FIRST_ITERATION_MAX_RUN))
                            && self.reuse.newton_rate / (1.0 - self.reuse.newton_rate) * dy_norm
                                < FIRST_ITERATION_TOL * tol;
                        if ok {
                            self.reuse.first_iteration_accepts += 1;
                        }
                        ok
                    }
                };
            if let Some(r) = rate {
                self.reuse.newton_rate =
                    if self.reuse.newton_rate.is_finite() && self.reuse.newton_rate_c == c {
                        (0.9 * self.reuse.newton_rate).max(r)
                    } else {
                        r
                    };
                self.reuse.newton_rate_c = c;
                self.reuse.first_iteration_accepts = 0;
            }
            if converged {
                return Ok(Newton::Converged(it + 1));
            }
            dy_norm_old = dy_norm;
        }
        Ok(Newton::Diverged)
    }

    /// One corrector solve with the reuse policy; refreshes LU then J on failure.
    fn solve_corrector(&mut self, t_new: f64, c: f64) -> Result<Attempt, IntegratorError> {
        loop {
            if !self.reuse.jac_valid {
                if !self.f_pred_valid {
                    if eval_rhs(
                        &mut self.problem,
                        &mut self.stats,
                        t_new,
                        &self.y_pred,
                        &mut self.f_pred,
                    )?
                    .is_err()
                    {
                        return Ok(Attempt::Recoverable);
                    }
                    self.f_pred_valid = true;
                }
                if self.evaluate_jacobian(t_new)?.is_err() {
                    return Ok(Attempt::Recoverable);
                }
                self.reuse.jac_valid = true;
                self.reuse.jac_current = true;
                // A new Jacobian is analysed at once only where the last one
                // limited an order; otherwise at the first error-test failure
                // at order >= 3 (the symptom), see step().
                self.stable_h = [f64::INFINITY; MAX_ORDER + 2];
                self.stability_analysed = false;
                if self.stability_binding {
                    self.update_stability_limits();
                }
                self.reuse.lu_valid = false;
            }
            let stale_c = (c / self.reuse.c_lu - 1.0).abs() > self.opts.refactor_threshold;
            let singular = if !self.reuse.lu_valid || stale_c {
                !self.factor(c)
            } else {
                false
            };
            let result = if singular {
                Newton::Diverged
            } else {
                self.newton(t_new, c)?
            };
            match result {
                Newton::Converged(it) => return Ok(Attempt::Converged(it)),
                Newton::Recoverable => return Ok(Attempt::Recoverable),
                Newton::Diverged => {
                    self.stats.newton_failures += 1;
                    if !singular && self.reuse.c_lu != c {
                        self.reuse.lu_valid = false;
                    } else if !self.reuse.jac_current {
                        self.reuse.jac_valid = false;
                    } else {
                        return Ok(Attempt::Diverged);
                    }
                }
            }
        }
    }
}

/// `R` of Shampine and Reichelt §2.3 for order `k` and step ratio `factor`:
/// `R[i][j] = Π_{m=1..i} (m - 1 - factor j) / m`, `R[0][j] = 1`.
fn step_change_matrix(k: usize, factor: f64) -> [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] {
    let mut r = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for j in 0..=k {
        r[0][j] = 1.0;
    }
    for i in 1..=k {
        for j in 0..=k {
            let m = if j == 0 {
                0.0
            } else {
                (i as f64 - 1.0 - factor * j as f64) / i as f64
            };
            r[i][j] = r[i - 1][j] * m;
        }
    }
    r
}

impl<P: OdeProblem> Integrator<P> for Ndf<P> {
    fn step(&mut self) -> Result<StepOutcome, IntegratorError> {
        let n = self.n;
        let rtol = self.opts.rtol;
        let maxit = self.opts.max_newton_iterations as f64;
        let mut failures = 0u32;
        let mut error_failures = 0u32;
        loop {
            let t = self.t;
            let min_step = 16.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE);
            let mut h = self.h.min(self.opts.max_step);
            let stable = self.stable_order(self.order, h);
            if stable < self.order {
                // A new Jacobian showed a mode this order amplifies at this step.
                self.order = stable;
                self.n_equal_steps = 0;
                self.stats.stability_limits += 1;
            }
            let mut t_new = t + h;
            let mut hits_stop = false;
            // Stretch by up to 1% (never past max_step) rather than leave a sliver step.
            if let Some(ts) = self.t_stop
                && (t + h >= ts
                    || (t + 1.01 * h >= ts && ts - t <= self.opts.max_step * (1.0 + 1e-10)))
            {
                h = ts - t;
                t_new = ts;
                hits_stop = true;
            }
            if h < min_step {
                return Err(IntegratorError::StepSizeUnderflow { t, h });
            }
            if (h / self.h_d - 1.0).abs() > SAME_STEP {
                self.rescale(h / self.h_d);
                self.h_d = h;
                self.n_equal_steps = 0;
            }
            let h = self.h_d;
            let k = self.order;

            // Predictor and the history term ψ of the corrector.
            self.y_pred.copy_from_slice(&self.d[..n]);
            self.psi.fill(0.0);
            for j in 1..=k {
                let g = self.gamma[j] / self.alpha[k];
                let dj = &self.d[j * n..(j + 1) * n];
                for ((yp, ps), v) in self.y_pred.iter_mut().zip(self.psi.iter_mut()).zip(dj) {
                    *yp += v;
                    *ps += g * v;
                }
            }
            for ((w, a), y) in self.scale.iter_mut().zip(&self.atol).zip(&self.y_pred) {
                *w = 1.0 / (a + rtol * y.abs());
            }
            let c = h / self.alpha[k];
            self.f_pred_valid = false;

            let attempt = self.solve_corrector(t_new, c)?;
            let iters = match attempt {
                Attempt::Converged(it) => it,
                Attempt::Diverged => {
                    self.h = NEWTON_FAIL_FACTOR * h;
                    self.stats.rejected_steps += 1;
                    count_failure(&mut failures, self.opts.max_consecutive_failures, t)?;
                    continue;
                }
                Attempt::Recoverable => {
                    self.h = 0.5 * h;
                    self.stats.rejected_steps += 1;
                    self.stats.recoverable_rhs_failures += 1;
                    count_failure(&mut failures, self.opts.max_consecutive_failures, t)?;
                    continue;
                }
            };

            // Scipy's safety factor, which prefers steps whose Newton iteration
            // converges fast; a step accepted after one iteration on a remembered
            // rate counts as two, so reusing the rate does not make the step
            // control bolder.
            let safety = 0.9 * (2.0 * maxit + 1.0) / (2.0 * maxit + iters.max(2) as f64);
            for ((w, a), y) in self.scale.iter_mut().zip(&self.atol).zip(&self.y) {
                *w = 1.0 / (a + rtol * y.abs());
            }
            let err = self.error_const[k] * wrms_norm(&self.corr, &self.scale);
            if err > 1.0 {
                self.stats.rejected_steps += 1;
                self.stats.error_test_failures += 1;
                error_failures += 1;
                count_failure(&mut failures, self.opts.max_consecutive_failures, t)?;
                if k >= 3 && !self.stability_analysed && self.reuse.jac_valid {
                    // The symptom of an order unstable on a mode of J: analyse
                    // J, and if this order is unstable at this h, retry the
                    // same h at the highest stable order.
                    self.update_stability_limits();
                    let stable = self.stable_order(k, h);
                    if stable < k {
                        self.order = stable;
                        self.n_equal_steps = 0;
                        self.stats.stability_limits += 1;
                        self.h = h;
                        continue;
                    }
                }
                let mut factor = (safety * err.powf(-1.0 / (k as f64 + 1.0))).max(MIN_FACTOR);
                if error_failures >= 2 {
                    factor = factor.min(0.5);
                    if self.order > 1 {
                        self.order -= 1;
                    }
                }
                self.h = h * factor;
                continue;
            }

            // Accepted by the error test: let the problem correct the state.
            self.ybak.copy_from_slice(&self.y);
            let projected = match self.problem.step_accepted(t_new, &mut self.y) {
                Ok(p) => p,
                Err(RhsError::Recoverable { .. }) => {
                    self.h = 0.5 * h;
                    self.stats.rejected_steps += 1;
                    self.stats.recoverable_rhs_failures += 1;
                    count_failure(&mut failures, self.opts.max_consecutive_failures, t)?;
                    continue;
                }
                Err(source @ RhsError::Fatal { .. }) => {
                    return Err(IntegratorError::Rhs { t: t_new, source });
                }
            };
            if projected {
                check_finite(t_new, &self.y)?;
            }

            // Update the differences: ∇^{k+1} y_{n+1} = corr, ∇^{k+2} = corr - old ∇^{k+1}.
            {
                let (lo, hi) = self.d.split_at_mut((k + 2) * n);
                let dk1 = &mut lo[(k + 1) * n..(k + 2) * n];
                let dk2 = &mut hi[..n];
                for ((x2, x1), r) in dk2.iter_mut().zip(dk1.iter_mut()).zip(&self.corr) {
                    *x2 = r - *x1;
                    *x1 = *r;
                }
                for j in (0..=k).rev() {
                    let (a, b) = self.d.split_at_mut((j + 1) * n);
                    for (x, y) in a[j * n..].iter_mut().zip(&b[..n]) {
                        *x += y;
                    }
                }
            }
            if projected {
                // Translate the history so the newest point is the corrected
                // state; the differences (and so the order) are kept.
                self.stats.projections += 1;
                for i in 0..n {
                    self.d[i] += self.y[i] - self.ybak[i];
                }
            }
            self.t_prev = t;
            self.t = t_new;
            self.last_error = if h >= self.opts.max_step * (1.0 - 1e-12) {
                err
            } else {
                f64::INFINITY
            };
            self.stats.steps += 1;
            self.n_equal_steps += 1;
            self.reuse.jac_current = false;
            self.interp_order = k;

            // Order and step selection after k + 1 steps of equal size.
            if self.n_equal_steps > k {
                let max_order = self.opts.max_order;
                let err_m = if k > 1 {
                    self.error_const[k - 1] * wrms_norm(&self.d[k * n..(k + 1) * n], &self.scale)
                } else {
                    f64::INFINITY
                };
                let err_p = if k < max_order {
                    self.error_const[k + 1]
                        * wrms_norm(&self.d[(k + 2) * n..(k + 3) * n], &self.scale)
                } else {
                    f64::INFINITY
                };
                let fac = |e: f64, p: f64| {
                    if e == 0.0 {
                        f64::INFINITY
                    } else {
                        e.powf(-1.0 / p)
                    }
                };
                // Each order's step is capped at its stability limit when that
                // is below max_step (above it the cap would never bind, and
                // the factors are compared as ode15s does).
                let mut capped = false;
                let max_step = self.opts.max_step;
                let mut cap = |f: f64, q: usize| {
                    let limit = self.stable_h[q] / (safety * h);
                    if self.stable_h[q] < max_step && f > limit {
                        capped = true;
                        limit
                    } else {
                        f
                    }
                };
                let f_m = cap(fac(err_m, k as f64), k - 1);
                let f_0 = cap(fac(err, k as f64 + 1.0), k);
                let f_p = cap(fac(err_p, k as f64 + 2.0), (k + 1).min(MAX_ORDER + 1));
                if capped {
                    self.stats.stability_limits += 1;
                }
                let (mut best, mut delta) = (f_0, 0isize);
                if f_m > best {
                    best = f_m;
                    delta = -1;
                }
                if f_p > best {
                    best = f_p;
                    delta = 1;
                }
                let factor = (safety * best).min(MAX_FACTOR);
                self.order = (k as isize + delta) as usize;
                self.h = h * factor;
                if delta != 0 {
                    self.n_equal_steps = 0;
                }
            } else if self.order > self.opts.max_order {
                self.order = self.opts.max_order;
            }
            if hits_stop {
                self.t_stop = None;
                return Ok(StepOutcome::ReachedStop);
            }
            return Ok(StepOutcome::Continue);
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn state(&self) -> &[f64] {
        &self.d[..self.n]
    }

    fn t_previous(&self) -> f64 {
        self.t_prev
    }

    fn next_step_size(&self) -> f64 {
        self.h.min(self.opts.max_step)
    }

    fn order(&self) -> usize {
        self.order
    }

    fn interpolate_in_place(&self, t: f64, out: &mut [f64]) -> Result<(), IntegratorError> {
        let n = self.n;
        check_len("out", n, out.len())?;
        let (a, b) = (self.t_prev, self.t);
        let tol = 1e-12 * (b - a).abs() + 4.0 * f64::EPSILON * b.abs();
        if !(t >= a - tol && t <= b + tol) {
            return Err(IntegratorError::InterpolationOutOfRange {
                t,
                t_min: a,
                t_max: b,
            });
        }
        out.copy_from_slice(self.row(0));
        if a == b {
            return Ok(());
        }
        let h = self.h_d;
        let mut p = 1.0;
        for j in 0..self.interp_order {
            p *= (t - (b - j as f64 * h)) / (h * (j as f64 + 1.0));
            let dj = self.row(j + 1);
            for i in 0..n {
                out[i] += p * dj[i];
            }
        }
        Ok(())
    }

    crate::integrator::shared_integrator_accessors!();

    fn reinit(&mut self, t: f64, x: &[f64]) -> Result<(), IntegratorError> {
        check_len("x", self.n, x.len())?;
        self.ybak.copy_from_slice(x);
        let x0 = std::mem::take(&mut self.ybak);
        let r = self.start(t, &x0);
        self.ybak = x0;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Re-sampling must reproduce the polynomial through the old points at
    /// the new ones (a cubic is represented exactly at order 3).
    #[test]
    fn rescale_resamples_the_interpolating_polynomial() {
        let p = |t: f64| 1.0 + 2.0 * t - 0.5 * t * t + 0.25 * t * t * t;
        let (tn, h, k) = (1.0, 0.1, 3);
        // Backward differences of p on tn, tn - h, ...
        let diffs = |h: f64| {
            let mut v: Vec<f64> = (0..=k).map(|j| p(tn - j as f64 * h)).collect();
            let mut d = vec![v[0]];
            for _ in 0..k {
                v = v.windows(2).map(|w| w[0] - w[1]).collect();
                d.push(v[0]);
            }
            d
        };
        let mut ndf = Ndf::new(
            crate::test_models::StiffLinear,
            0.0,
            &[1.0, 0.0],
            SolverOptions::default(),
        )
        .unwrap();
        ndf.n = 1;
        ndf.order = k;
        ndf.d = vec![0.0; ROWS];
        ndf.d_tmp = vec![0.0; MAX_ORDER + 1];
        ndf.d[..=k].copy_from_slice(&diffs(h));
        ndf.rescale(0.37);
        let want = diffs(0.37 * h);
        for j in 0..=k {
            assert!(
                (ndf.d[j] - want[j]).abs() < 1e-13,
                "row {j}: {} vs {}",
                ndf.d[j],
                want[j]
            );
        }
    }
}
