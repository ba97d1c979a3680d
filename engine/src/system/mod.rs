//! The assembled multibody system: state layout, constraint clusters,
//! coordinate partitioning, and the [`OdeProblem`] the integrators step.
//!
//! # Equations (paper Eq. 13)
//!
//! `M qddot + C_q^T lambda = Q`, `C(q, t) = 0`, with `M` block-diagonal (one
//! 6x6 projected Newton-Euler block per body, zero for extras) and
//! `Q = J_v^T (F - m gamma_v) + J_w^T (T - I gamma_w - omega x I omega)` per
//! body (body-frame torque `T`, gyroscopic term included).
//!
//! # Partitioned form ([`Formulation::Partitioned`], default)
//!
//! The integrator state is `[q_ind, qdot_ind]`. At every evaluation, per
//! cluster (bodies linked by constraints):
//! 1. Newton for `q_dep` on `C = 0`, started from a second-order prediction
//!    from the last accepted step (`q + qdot dt + qddot dt^2 / 2`),
//! 2. `qdot_dep` from `C_q qdot + C_t = 0`,
//! 3. after body kinematics and all force elements, `qddot_ind` from the
//!    reduced system `B^T M B qddot_ind = B^T (Q - M c)` with `qddot = B
//!    qddot_ind + c`, `B = [I; -C_qD^-1 C_qI]`, `c = [0; C_qD^-1 gamma]`,
//! 4. `lambda` from the dependent rows, `C_qD^T lambda = (Q - M qddot)_D`.
//!
//! Each cluster owns fixed-size work buffers allocated at build time, so an
//! evaluation allocates nothing and costs `O(clusters)`.
//!
//! # Full-coordinate index-1 form ([`Formulation::FullIndex1`])
//!
//! The state is `[q, qdot]` (all coordinates, extras included); each cluster
//! solves the augmented system `[M C_q^T; C_q 0] [qddot; lambda] = [Q;
//! gamma]`, and after every accepted step [`OdeProblem::step_accepted`]
//! projects positions (Newton on the dependent coordinates) and velocities
//! back onto the constraint manifold.
//!
//! # References
//!
//! * R. A. Wehage, E. J. Haug, "Generalized coordinate partitioning for
//!   dimension reduction in analysis of constrained dynamic systems", J. Mech.
//!   Des. 104 (1982) 247-255 (the partitioned form).
//! * J. Garcia de Jalon, E. Bayo, *Kinematic and Dynamic Simulation of
//!   Multibody Systems*, Springer 1994, ch. 5 (index-1 form with projection).
//! * J. L. Escalona et al., the KEC two-point contact paper, Sect. 6, Eq. 13.
//!
//! # Files
//!
//! * this file: the options, counters and the [`System`] with its read-only
//!   accessors and the [`OdeProblem`] implementation;
//! * `builder.rs`: the [`SystemBuilder`] and the validation and allocation
//!   of a system;
//! * `clustering.rs`: the constraint clusters (union-find over bodies), the
//!   equation and state layout, and the Jacobian sparsity;
//! * `workspace.rs`: per-constraint slots and per-cluster dense work buffers
//!   with the `C_qD` factorisation and solves, the dependent velocities and
//!   the reduced accelerations, written once generic over the cluster sizes
//!   (`Dims`) and compiled with constant sizes for the KEC wheelset shapes;
//! * `partitioned.rs`: constraint evaluation per cluster, the position
//!   Newton and the dependent velocities (both forms' projections);
//! * `dynamics.rs`: one right-hand-side evaluation: body kinematics, force
//!   elements, Newton-Euler blocks, accelerations and multipliers;
//! * `initial.rs`: consistent initialisation and static equilibrium;
//! * `events.rs`: accepted steps, the accepted-state hook and track-joint
//!   velocity jumps;
//! * `unilateral.rs`: release and landing of unilateral constraint rows.

use integrators::{OdeProblem, RhsError, SparsityPattern};
use nalgebra::{Matrix6, Vector3, Vector6};
use wheel_rail::track::Track;

use crate::body::{BodyHandle, BodyKinematics, Coord, RigidBody, body_coords};
use crate::constraint::{Constraint, ConstraintHandle};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceContext, ForceElement, ForceHandle, OutputName};

/// The [`ForceContext`] of a [`System`] at time `t` (no internal states),
/// written as a macro so that it borrows only the fields it reads: the
/// force elements and the wrenches stay free to be borrowed mutably beside
/// it (`force_context!(self, t)`).
macro_rules! force_context {
    ($sys:expr, $t:expr) => {
        $crate::force::ForceContext {
            t: $t,
            q: &$sys.q,
            qdot: &$sys.qd,
            bodies: &$sys.bodies,
            kin: &$sys.kin,
            track: &$sys.track,
            reactions: &$sys.lambda_accepted,
            reaction_offsets: &$sys.reaction_offsets,
            row_active: &$sys.row_active,
            extra_offsets: &$sys.extra_bounds,
            states: &[],
            for_output: !$sys.counting,
        }
    };
}

mod builder;
mod clustering;
mod dynamics;
mod events;
mod initial;
mod partitioned;
mod unilateral;
mod workspace;

pub use builder::SystemBuilder;
use unilateral::UnilateralRow;
pub use unilateral::{GAP_TOLERANCE, UnilateralEvent, UnilateralEventKind};
use workspace::{Cluster, ConstraintSlot};

/// How constrained systems are written for the integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Independent coordinates only, dependent ones solved at every evaluation.
    #[default]
    Partitioned,
    /// All coordinates, index-1 augmented system with projection after each step.
    FullIndex1,
}

/// Numerical options of a [`System`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemOptions {
    /// Formulation (see the module docs).
    pub formulation: Formulation,
    /// Newton tolerance on the max-norm of the constraint residuals (constraint units, m or rad).
    pub newton_tol: f64,
    /// Maximum Newton iterations per evaluation before a recoverable failure.
    pub newton_max_iter: usize,
    /// Maximum Newton iterations for the initialisation.
    pub init_max_iter: usize,
    /// After an accepted step, re-evaluate the system at the accepted state
    /// unless it is exactly the last evaluated one (`true`), or reuse the last
    /// evaluation when it was at the accepted time (`false`, default: an
    /// implicit integrator's last evaluation is its final corrector iterate,
    /// within its Newton tolerance of the accepted state, which is ample for
    /// warm starts and for the previous-step reactions of paper Sect. 6).
    pub exact_accepted_state: bool,
}

impl Default for SystemOptions {
    fn default() -> Self {
        Self {
            formulation: Formulation::Partitioned,
            newton_tol: 1e-11,
            newton_max_iter: 8,
            init_max_iter: 100,
            exact_accepted_state: false,
        }
    }
}

/// Evaluation counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EngineStats {
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Constraint residual evaluations (one per constraint call).
    pub constraint_evaluations: u64,
    /// Constraint Jacobian evaluations (one per constraint call).
    pub constraint_jacobian_evaluations: u64,
    /// Newton iterations (updates) over all clusters.
    pub newton_iterations: u64,
    /// Newton failures (recoverable errors returned).
    pub newton_failures: u64,
    /// Accepted steps seen.
    pub accepted_steps: u64,
    /// Extra evaluations made in `step_accepted` because the accepted state was not the last one evaluated.
    pub accept_evaluations: u64,
    /// Kinematic evaluations (dependent coordinates, velocities and body
    /// kinematics, no forces) at accepted states for
    /// [`ForceElement::step_accepted`], made when the accepted state was not
    /// exactly the last one evaluated (only with an element whose
    /// [`ForceElement::uses_step_accepted`] is `true`).
    pub hook_evaluations: u64,
    /// Calls of the accepted-state hook (each one calls every element that
    /// uses it).
    pub hook_calls: u64,
}

/// An assembled multibody system; implements [`OdeProblem`].
pub struct System {
    track: Track,
    bodies: Vec<RigidBody>,
    forces: Vec<Box<dyn ForceElement>>,
    constraints: Vec<Box<dyn Constraint>>,
    slots: Vec<ConstraintSlot>,
    clusters: Vec<Cluster>,
    options: SystemOptions,
    n_q: usize,
    /// Global q index of each constraint's first extra.
    extra_offset: Vec<usize>,
    /// `extra_offset` followed by `n_q` (range bounds per constraint).
    extra_bounds: Vec<usize>,
    /// State index -> global q index for the position half.
    state_coords: Vec<usize>,
    /// Whether each multiplier's equation is active (constraint order).
    row_active: Vec<bool>,
    /// The unilateral rows of all constraints.
    unilateral: Vec<UnilateralRow>,
    /// Releases and landings so far.
    events: Vec<UnilateralEvent>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    kin: Vec<BodyKinematics>,
    wrenches: BodyWrenches,
    gen_force: Vec<Vector6<f64>>,
    gen_mass: Vec<Matrix6<f64>>,
    lambda: Vec<f64>,
    lambda_accepted: Vec<f64>,
    reaction_offsets: Vec<usize>,
    q_acc: Vec<f64>,
    qd_acc: Vec<f64>,
    qdd_acc: Vec<f64>,
    t_acc: f64,
    last_t: f64,
    last_x: Vec<f64>,
    last_valid: bool,
    dx_scratch: Vec<f64>,
    stats: EngineStats,
    track_joints: Vec<f64>,
    output_counts: Vec<usize>,
    counting: bool,
    last_error: Option<EngineError>,
    /// Offsets of each force element's internal states in `z` (one more than elements).
    state_offsets: Vec<usize>,
    /// Internal states of the force elements at the last evaluation.
    z: Vec<f64>,
    /// Whether evaluations set the internal states to their rest values
    /// (initialisation and static equilibrium) instead of reading them.
    relax_states: bool,
    /// The force elements that use [`ForceElement::step_accepted`].
    hook_elements: Vec<usize>,
}

/// Whether every value is finite: `v * 0` is 0 for a finite `v` and NaN
/// for an infinite or NaN one, so the sum is 0 exactly when all are finite
/// (branch-free over the slice).
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(0.0, |a, x| a + x * 0.0) == 0.0
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> EngineError {
    EngineError::InvalidModel {
        field: field.into(),
        message: message.into(),
    }
}

impl System {
    // ----- accessors -----

    /// The track.
    pub fn track(&self) -> &Track {
        &self.track
    }
    /// The bodies.
    pub fn bodies(&self) -> &[RigidBody] {
        &self.bodies
    }
    /// Number of coordinates (6 per body plus extras).
    pub fn num_coordinates(&self) -> usize {
        self.n_q
    }
    /// Number of constraint equations (= multipliers).
    pub fn num_multipliers(&self) -> usize {
        self.lambda.len()
    }
    /// Number of constraint clusters (a free body is a cluster of its own).
    pub fn num_clusters(&self) -> usize {
        self.clusters.len()
    }
    /// Global coordinate indices carried in the position half of the state.
    pub fn state_coordinates(&self) -> &[usize] {
        &self.state_coords
    }
    /// Global index of a body coordinate.
    pub fn coordinate_index(&self, b: BodyHandle, c: Coord) -> usize {
        6 * b.0 + c.index()
    }
    /// Global index of a constraint's `k`-th extra coordinate.
    pub fn extra_index(&self, c: ConstraintHandle, k: usize) -> usize {
        self.extra_offset[c.0] + k
    }
    /// Full coordinates at the last evaluation (or initialisation).
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Full velocities at the last evaluation.
    pub fn qdot(&self) -> &[f64] {
        &self.qd
    }
    /// Full accelerations at the last evaluation.
    pub fn qddot(&self) -> &[f64] {
        &self.qdd
    }
    /// All multipliers at the last evaluation (constraint order).
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// Multipliers of one constraint at the last evaluation.
    pub fn reactions(&self, c: ConstraintHandle) -> &[f64] {
        &self.lambda[self.reaction_offsets[c.0]..self.reaction_offsets[c.0 + 1]]
    }
    /// Multipliers of one constraint at the last accepted step.
    pub fn accepted_reactions(&self, c: ConstraintHandle) -> &[f64] {
        &self.lambda_accepted[self.reaction_offsets[c.0]..self.reaction_offsets[c.0 + 1]]
    }
    /// Kinematics of a body at the last evaluation.
    pub fn kinematics(&self, b: BodyHandle) -> &BodyKinematics {
        &self.kin[b.0]
    }
    /// Body forces (global force at the centre of mass and global torque) of the last evaluation.
    pub fn body_wrench(&self, b: BodyHandle) -> (Vector3<f64>, Vector3<f64>) {
        (self.wrenches.force[b.0], self.wrenches.torque[b.0])
    }
    /// Generalised force of the applied forces on a body (force elements
    /// only: no inertia or convective terms) at the last evaluation,
    /// `J_v^T F + J_w^T A^T T` plus direct generalised forces, in the order
    /// `[s, y, z, roll, pitch, yaw]` (N, N m).
    pub fn applied_generalized_force(&self, b: BodyHandle) -> Vector6<f64> {
        let k = &self.kin[b.0];
        let f = self.wrenches.force[b.0];
        let t = k.rotation.transpose() * self.wrenches.torque[b.0];
        let mut q = k.jv.transpose() * f + k.jw.transpose() * t;
        for (qi, g) in q.iter_mut().zip(&self.wrenches.generalized[b.0]) {
            *qi += g;
        }
        q
    }
    /// Sum of the force elements' stored energies at the last evaluation, J
    /// ([`ForceElement::potential_energy`]).
    pub fn potential_energy(&self) -> f64 {
        let mut ctx = self.force_context(self.last_t);
        let mut e = 0.0;
        for (i, f) in self.forces.iter().enumerate() {
            ctx.states = &self.z[self.state_offsets[i]..self.state_offsets[i + 1]];
            e += f.potential_energy(&ctx);
        }
        e
    }
    /// Number of internal states of the force elements (after the body
    /// states in the integrator's state vector).
    pub fn num_internal_states(&self) -> usize {
        self.z.len()
    }
    /// Internal states of the force elements at the last evaluation.
    pub fn internal_states(&self) -> &[f64] {
        &self.z
    }
    /// Names and units of the internal states (`element.state`).
    pub fn internal_state_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for f in &self.forces {
            for o in f.state_names() {
                v.push(OutputName::new(format!("{}.{}", f.name(), o.name), o.unit));
            }
        }
        v
    }
    /// Counters.
    pub fn stats(&self) -> &EngineStats {
        &self.stats
    }
    /// Resets the counters.
    pub fn reset_stats(&mut self) {
        self.stats = EngineStats::default();
    }
    /// The structured error behind the last failed evaluation.
    pub fn last_error(&self) -> Option<&EngineError> {
        self.last_error.as_ref()
    }
    /// Takes the structured error behind the last failed evaluation.
    pub fn take_error(&mut self) -> Option<EngineError> {
        self.last_error.take()
    }
    /// The numerical options.
    pub fn options(&self) -> &SystemOptions {
        &self.options
    }
    /// A constraint by handle.
    pub fn constraint(&self, c: ConstraintHandle) -> &dyn Constraint {
        self.constraints[c.0].as_ref()
    }
    /// A force element by handle.
    pub fn force_element(&self, f: ForceHandle) -> &dyn ForceElement {
        self.forces[f.0].as_ref()
    }
    /// Mutable force element (e.g. to change a parameter between runs).
    pub fn force_element_mut(&mut self, f: ForceHandle) -> &mut dyn ForceElement {
        self.forces[f.0].as_mut()
    }

    /// Names and units of all coordinates (`body.s`, ..., `constraint.extraname`).
    pub fn coordinate_names(&self) -> Vec<(String, String)> {
        let mut v = Vec::with_capacity(self.n_q);
        for b in &self.bodies {
            for c in Coord::ALL {
                v.push((format!("{}.{}", b.name, c.name()), c.unit().to_string()));
            }
        }
        for c in &self.constraints {
            for (n, u) in c.extra_names() {
                v.push((format!("{}.{}", c.name(), n), u));
            }
        }
        v
    }

    /// Names of all multipliers (`constraint.lambdaK`).
    pub fn multiplier_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for c in &self.constraints {
            for k in 0..c.num_equations() {
                v.push(format!("{}.lambda{k}", c.name()));
            }
        }
        v
    }

    /// Names and units of all element outputs (`element.output`).
    pub fn output_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for f in &self.forces {
            for o in f.output_names() {
                v.push(OutputName::new(format!("{}.{}", f.name(), o.name), o.unit));
            }
        }
        v
    }

    /// Writes every element's outputs for the last evaluated state (length of
    /// [`Self::output_names`]).
    pub fn outputs_in_place(&self, out: &mut [f64]) {
        let mut ctx = self.force_context(self.last_t);
        let mut k = 0;
        for (i, (f, &n)) in self.forces.iter().zip(&self.output_counts).enumerate() {
            ctx.states = &self.z[self.state_offsets[i]..self.state_offsets[i + 1]];
            f.outputs_in_place(&ctx, &mut out[k..k + n]);
            k += n;
        }
    }

    fn force_context(&self, t: f64) -> ForceContext<'_> {
        force_context!(self, t)
    }

    /// Builds the state vector `[q_state, qdot_state, z]` from the current
    /// full coordinates and internal states.
    pub fn state_from_coordinates_in_place(&self, x: &mut [f64]) {
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            x[k] = self.q[g];
            x[ns + k] = self.qd[g];
        }
        x[2 * ns..].copy_from_slice(&self.z);
    }

    /// Sets a body's coordinates and velocities (e.g. before [`Self::initial_state`]).
    pub fn set_body_state(&mut self, b: BodyHandle, q: [f64; 6], qd: [f64; 6]) {
        self.q[body_coords(b.0)].copy_from_slice(&q);
        self.qd[body_coords(b.0)].copy_from_slice(&qd);
    }

    fn record_error(&mut self, e: EngineError) -> RhsError {
        let r = e.to_rhs_error();
        self.last_error = Some(e);
        r
    }
}

impl OdeProblem for System {
    fn dim(&self) -> usize {
        2 * self.state_coords.len() + self.z.len()
    }

    fn rhs_in_place(&mut self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        self.last_valid = false;
        match self.evaluate(t, x, dxdt, true) {
            Ok(()) => {
                self.last_x.copy_from_slice(x);
                self.last_valid = true;
                Ok(())
            }
            Err(e) => Err(self.record_error(e)),
        }
    }

    fn sparsity(&self) -> Option<SparsityPattern> {
        self.sparsity_pattern()
    }

    fn step_accepted(&mut self, t: f64, x: &mut [f64]) -> Result<bool, RhsError> {
        self.accept_step(t, x)
    }
}
