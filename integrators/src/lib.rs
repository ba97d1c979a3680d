//! Stiff and non-stiff initial-value-problem integrators.
//!
//! A problem implements [`OdeProblem`] (dimension, right-hand side, optionally
//! an analytic Jacobian and a sparsity pattern, and a hook called after every
//! accepted step). An integrator is built from the problem, the initial point
//! and [`SolverOptions`], and then stepped through the [`Integrator`] trait:
//!
//! ```
//! use integrators::{DormandPrince, Integrator, SolverOptions, test_models::ExpSin};
//! let opts = SolverOptions::with_tolerances(1e-8, 1e-10);
//! let mut dp = DormandPrince::new(ExpSin, 0.0, &[1.0], opts).unwrap();
//! dp.advance_to(2.0).unwrap();
//! assert!((dp.state()[0] - 2f64.sin().exp()).abs() < 1e-7);
//! ```
//!
//! A stiff problem goes to [`Ndf`] (ode15s's scheme) with the same interface;
//! output between steps comes from [`Integrator::interpolate_in_place`]:
//!
//! ```
//! use integrators::{Integrator, Ndf, SolverOptions, test_models::VanDerPol};
//! let opts = SolverOptions { max_step: 10.0, ..SolverOptions::default() };
//! let p = VanDerPol { mu: 1000.0, analytic_jacobian: true };
//! let mut ndf = Ndf::new(p, 0.0, &VanDerPol::X0, opts).unwrap();
//! let mut y = [0.0; 2];
//! while ndf.t() < 100.0 {
//!     ndf.step().unwrap();
//!     assert!(ndf.t() - ndf.t_previous() <= 10.0);
//! }
//! ndf.interpolate_in_place(ndf.t_previous(), &mut y).unwrap();
//! assert!(y[0] > 1.8 && y[0] < 2.0); // on the slow branch, from 2 towards 1
//! println!("{:?}", ndf.stats()); // steps, rejections, RHS, Jacobians, LUs, Newton
//! ```
//!
//! Projection onto constraints: return `Ok(true)` from
//! [`OdeProblem::step_accepted`] after correcting the state; the NDF then
//! translates its backward-difference history so that its newest point is the
//! corrected state, keeping the order (no restart).
//!
//! Recoverable failures ([`RhsError::Recoverable`]) retry the step at half the
//! size; fatal ones and non-finite values end the integration with an
//! [`IntegratorError`] naming `t` (and the component).
//!
//! * [`problem`]: the problem trait ([`OdeProblem`], [`RhsError`], [`SparsityPattern`]).
//! * [`options`], [`stats`], [`error`]: what every integrator shares.
//! * [`ndf`]: variable-order NDF/BDF after Shampine and Reichelt (ode15s).
//! * [`dopri`]: explicit Dormand-Prince 5(4), the ode45 analogue.
//! * [`stability`]: absolute stability of the NDF orders on the Jacobian's modes.
//! * [`linalg`], [`jacobian`]: dense/sparse LU and grouped finite-difference Jacobians.
//! * [`test_models`]: model problems with known answers.
//!
//! This crate knows nothing of railways; the multibody engine implements
//! [`OdeProblem`].

pub mod dopri;
pub mod error;
pub mod integrator;
pub mod jacobian;
pub mod linalg;
pub mod ndf;
pub mod options;
pub mod problem;
pub mod stability;
pub mod stats;
pub mod test_models;

pub use dopri::DormandPrince;
pub use error::IntegratorError;
pub use integrator::{Integrator, StepOutcome};
pub use ndf::Ndf;
pub use options::{LinearSolverChoice, SolverOptions, Tolerance};
pub use problem::{OdeProblem, RhsError, SparsityPattern};
pub use stats::Stats;
