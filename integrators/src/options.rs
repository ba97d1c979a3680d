//! Solver options shared by every integrator (the `odeset` analogue).

use crate::error::IntegratorError;

/// Absolute error tolerance: one value for every component, or one per component.
#[derive(Debug, Clone, PartialEq)]
pub enum Tolerance {
    /// The same absolute tolerance for every component (units of the state).
    Scalar(f64),
    /// One absolute tolerance per state component (units of that component).
    Vector(Vec<f64>),
}

impl Tolerance {
    /// Absolute tolerance of component `i`.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Tolerance::Scalar(a) => *a,
            Tolerance::Vector(v) => v[i],
        }
    }

    /// Expands the tolerance to one value per component (allocates; setup only).
    pub fn to_vec(&self, n: usize) -> Vec<f64> {
        (0..n).map(|i| self.get(i)).collect()
    }
}

/// Which linear solver the implicit integrators use for the Newton iteration
/// matrix `I - c J`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolverChoice {
    /// Sparse (faer) when the problem gives a [`crate::SparsityPattern`], `n`
    /// is at least [`SolverOptions::sparse_min_dim`] and the pattern fills at
    /// most a quarter of the matrix; dense (nalgebra storage) otherwise.
    #[default]
    Auto,
    /// Always dense LU with partial pivoting.
    Dense,
    /// Always sparse LU (requires a sparsity pattern; falls back to dense without one).
    Sparse,
}

/// Options of an integration (defaults are ode15s's: `rtol = 1e-3`, `atol = 1e-6`).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    /// Relative tolerance (dimensionless), `> 0`.
    pub rtol: f64,
    /// Absolute tolerance (units of the state components), `> 0`.
    pub atol: Tolerance,
    /// Largest step size allowed (units of `t`); `f64::INFINITY` for none.
    /// (A step stretched onto a stop time may exceed it by a relative 1e-10,
    /// so that round-off in `t` never leaves a sliver step.)
    pub max_step: f64,
    /// First step size (units of `t`); `None` chooses it automatically.
    pub initial_step: Option<f64>,
    /// Highest order of the NDF/BDF formulas, `1..=5` (ignored by Dormand-Prince).
    pub max_order: usize,
    /// `true`: numerical differentiation formulas (ode15s default); `false`: plain BDF.
    pub ndf: bool,
    /// Maximum simplified-Newton iterations per attempt (ode15s: 4).
    pub max_newton_iterations: usize,
    /// Consecutive failed attempts of one step before [`IntegratorError::TooManyFailures`].
    pub max_consecutive_failures: u32,
    /// The LU of `I - c J` is refactored when `|c / c_lu - 1|` exceeds this
    /// (CVODE's `DGMAX` = 0.3); `0` refactors at every change of `h` or order as
    /// ode15s does.
    pub refactor_threshold: f64,
    /// Linear-solver selection for the implicit methods.
    pub linear_solver: LinearSolverChoice,
    /// Smallest dimension for which [`LinearSolverChoice::Auto`] picks the sparse LU.
    pub sparse_min_dim: usize,
    /// Largest dimension for which the NDF computes the eigenvalues of each
    /// new Jacobian and keeps orders 3-5 within their absolute stability on
    /// its damped oscillatory modes ([`crate::stability`]; a dense Schur
    /// decomposition, about `25 n^3` flops per Jacobian); `0` turns the
    /// stability-aware order choice off (ode15s's choice, limited only by
    /// [`SolverOptions::max_order`]).
    pub stability_max_dim: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol: Tolerance::Scalar(1e-6),
            max_step: f64::INFINITY,
            initial_step: None,
            max_order: 5,
            ndf: true,
            max_newton_iterations: 4,
            max_consecutive_failures: 100,
            refactor_threshold: 0.3,
            linear_solver: LinearSolverChoice::Auto,
            sparse_min_dim: 120,
            stability_max_dim: 200,
        }
    }
}

impl SolverOptions {
    /// Options with the given tolerances and ode15s defaults otherwise.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: Tolerance::Scalar(atol),
            ..Self::default()
        }
    }

    /// Checks the options against a problem of dimension `n`.
    pub fn validate(&self, n: usize) -> Result<(), IntegratorError> {
        let bad = |field: &'static str, reason: String| {
            Err(IntegratorError::InvalidOptions { field, reason })
        };
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", format!("must be finite and > 0, got {}", self.rtol));
        }
        match &self.atol {
            Tolerance::Scalar(a) => {
                if !(a.is_finite() && *a > 0.0) {
                    return bad("atol", format!("must be finite and > 0, got {a}"));
                }
            }
            Tolerance::Vector(v) => {
                if v.len() != n {
                    return bad(
                        "atol",
                        format!("vector has {} entries, problem dimension is {n}", v.len()),
                    );
                }
                if let Some((i, a)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, a)| !(a.is_finite() && **a > 0.0))
                {
                    return bad(
                        "atol",
                        format!("component {i} must be finite and > 0, got {a}"),
                    );
                }
            }
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step", format!("must be > 0, got {}", self.max_step));
        }
        if let Some(h0) = self.initial_step
            && !(h0.is_finite() && h0 > 0.0)
        {
            return bad("initial_step", format!("must be finite and > 0, got {h0}"));
        }
        if !(1..=5).contains(&self.max_order) {
            return bad(
                "max_order",
                format!("must be in 1..=5, got {}", self.max_order),
            );
        }
        if self.max_newton_iterations == 0 {
            return bad("max_newton_iterations", "must be >= 1".to_string());
        }
        if self.max_consecutive_failures == 0 {
            return bad("max_consecutive_failures", "must be >= 1".to_string());
        }
        if !(self.refactor_threshold.is_finite() && self.refactor_threshold >= 0.0) {
            return bad(
                "refactor_threshold",
                format!("must be finite and >= 0, got {}", self.refactor_threshold),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_ode15s() {
        let o = SolverOptions::default();
        assert_eq!(o.rtol, 1e-3);
        assert_eq!(o.atol, Tolerance::Scalar(1e-6));
        assert_eq!(o.max_order, 5);
        assert!(o.ndf);
        assert!(o.validate(3).is_ok());
    }

    #[test]
    fn bad_options_are_errors() {
        let d = SolverOptions::default;
        let o = SolverOptions { rtol: -1.0, ..d() };
        assert!(matches!(
            o.validate(2),
            Err(IntegratorError::InvalidOptions { field: "rtol", .. })
        ));
        let o = SolverOptions {
            atol: Tolerance::Vector(vec![1e-6]),
            ..d()
        };
        assert!(matches!(
            o.validate(2),
            Err(IntegratorError::InvalidOptions { field: "atol", .. })
        ));
        assert!(
            SolverOptions {
                max_order: 6,
                ..d()
            }
            .validate(2)
            .is_err()
        );
        assert!(
            SolverOptions {
                max_step: 0.0,
                ..d()
            }
            .validate(2)
            .is_err()
        );
        assert!(
            SolverOptions {
                initial_step: Some(-1.0),
                ..d()
            }
            .validate(2)
            .is_err()
        );
    }
}
