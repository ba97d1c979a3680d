//! Work counters of an integration.

/// Counters kept by every integrator (as CVODE's and diffsol's).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected attempts (error test, Newton divergence, recoverable RHS failure).
    pub rejected_steps: u64,
    /// Rejections by the local error test alone.
    pub error_test_failures: u64,
    /// Right-hand-side evaluations, including those for finite-difference Jacobians.
    pub rhs_evals: u64,
    /// Jacobian evaluations (analytic or finite-difference).
    pub jacobian_evals: u64,
    /// LU factorisations of the iteration matrix.
    pub lu_factorisations: u64,
    /// Simplified-Newton iterations (one linear solve each).
    pub newton_iterations: u64,
    /// Newton attempts that did not converge.
    pub newton_failures: u64,
    /// Recoverable RHS (or step-hook) failures, each of which halved the step.
    pub recoverable_rhs_failures: u64,
    /// Accepted steps whose state the problem corrected in `step_accepted`.
    pub projections: u64,
    /// Order choices of the NDF limited by absolute stability on the
    /// Jacobian's modes (an order lowered, or a higher order's step capped,
    /// [`crate::stability`]).
    pub stability_limits: u64,
}
