//! The crate's error type.

use crate::problem::RhsError;

/// The result of an integrator operation (as `std::io::Result`): `E`
/// defaults to [`IntegratorError`].
pub type Result<T, E = IntegratorError> = std::result::Result<T, E>;

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// The step size fell below the resolution of `t` (`16 eps |t|`).
    #[error("step size underflow at t = {t}: h = {h:e} is below the resolution of t")]
    StepSizeUnderflow {
        /// Time at which the step was attempted (units of `t`).
        t: f64,
        /// The step size that was too small (units of `t`).
        h: f64,
    },
    /// Too many consecutive failed attempts (error test, Newton or recoverable
    /// RHS failures) of one step.
    #[error("{failures} consecutive failed attempts of one step at t = {t}")]
    TooManyFailures {
        /// Time at which the step was attempted.
        t: f64,
        /// Number of consecutive failures.
        failures: u32,
    },
    /// The right-hand side returned a NaN or an infinity.
    #[error("non-finite right-hand side at t = {t}: component {component} = {value}")]
    NonFiniteRhs {
        /// Time of the evaluation.
        t: f64,
        /// Index of the first non-finite component.
        component: usize,
        /// Its value (NaN or +-inf).
        value: f64,
    },
    /// The analytic Jacobian returned a NaN or an infinity.
    #[error("non-finite Jacobian at t = {t}: entry ({row}, {col}) = {value}")]
    NonFiniteJacobian {
        /// Time of the evaluation.
        t: f64,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
        /// Its value.
        value: f64,
    },
    /// The problem reported a fatal failure (RHS, Jacobian or step hook).
    #[error("fatal problem failure at t = {t}: {source}")]
    Rhs {
        /// Time of the failing evaluation.
        t: f64,
        /// What the problem reported.
        #[source]
        source: RhsError,
    },
    /// An option is out of range.
    #[error("invalid option `{field}`: {reason}")]
    InvalidOptions {
        /// Name of the field of [`crate::SolverOptions`].
        field: &'static str,
        /// What was expected.
        reason: String,
    },
    /// A vector has the wrong length.
    #[error("dimension mismatch for {what}: expected {expected}, got {found}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Problem dimension.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// Interpolation was asked outside the last step.
    #[error("cannot interpolate at t = {t}: outside the last step [{t_min}, {t_max}]")]
    InterpolationOutOfRange {
        /// Requested time.
        t: f64,
        /// Start of the last step.
        t_min: f64,
        /// End of the last step.
        t_max: f64,
    },
    /// A target or stop time lies behind the current time (only forward
    /// integration is supported).
    #[error("target time {t_target} is behind the current time {t}")]
    TargetBehind {
        /// Current time.
        t: f64,
        /// Requested time.
        t_target: f64,
    },
    /// The initial time or state is not finite.
    #[error("non-finite initial condition: {what}")]
    NonFiniteInitialCondition {
        /// What is not finite.
        what: String,
    },
    /// The sparse LU failed (structurally singular iteration matrix).
    #[error("linear solver failed at t = {t}: {reason}")]
    LinearSolver {
        /// Time of the factorisation.
        t: f64,
        /// What the solver reported.
        reason: String,
    },
}
