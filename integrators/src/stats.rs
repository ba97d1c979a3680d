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

impl std::ops::AddAssign<&Stats> for Stats {
    /// Adds another integration's counters (e.g. a segment's, between restarts).
    fn add_assign(&mut self, o: &Stats) {
        // Destructured so that a new counter cannot be forgotten here.
        let Stats {
            steps,
            rejected_steps,
            error_test_failures,
            rhs_evals,
            jacobian_evals,
            lu_factorisations,
            newton_iterations,
            newton_failures,
            recoverable_rhs_failures,
            projections,
            stability_limits,
        } = *o;
        self.steps += steps;
        self.rejected_steps += rejected_steps;
        self.error_test_failures += error_test_failures;
        self.rhs_evals += rhs_evals;
        self.jacobian_evals += jacobian_evals;
        self.lu_factorisations += lu_factorisations;
        self.newton_iterations += newton_iterations;
        self.newton_failures += newton_failures;
        self.recoverable_rhs_failures += recoverable_rhs_failures;
        self.projections += projections;
        self.stability_limits += stability_limits;
    }
}
