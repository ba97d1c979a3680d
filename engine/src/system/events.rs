//! Accepted steps: storing the accepted state (for predictions and the
//! previous-step reactions), the accepted-state hook of the force elements,
//! and the velocity jump of a body crossing a track joint.

use integrators::RhsError;
use nalgebra::{Matrix6, Vector6};

use super::{Formulation, System};
use crate::body::{BodyHandle, BodyKinematics};
use crate::error::EngineError;
use crate::force::ForceContext;

impl System {
    pub(super) fn accept_current(&mut self, t: f64) {
        self.q_acc.copy_from_slice(&self.q);
        self.qd_acc.copy_from_slice(&self.qd);
        self.qdd_acc.copy_from_slice(&self.qdd);
        self.lambda_accepted.copy_from_slice(&self.lambda);
        self.t_acc = t;
    }

    /// Arc lengths where the track frame's rate jumps ([`Track::frame_rate_joints`](wheel_rail::track::Track::frame_rate_joints)).
    pub(crate) fn track_joints(&self) -> &[f64] {
        &self.track_joints
    }

    /// Velocity jump of a body crossing a track joint at `s_joint`: its six
    /// coordinate velocities are remapped so that its absolute velocity and
    /// angular velocity are continuous, `J(q, +) qdot+ = J(q, -) qdot-`
    /// (the sides being the track on either side of the joint, in the
    /// direction of travel). Only the state's (independent) velocities are
    /// written into `x`; dependent ones follow from the constraints at the next
    /// evaluation (for a constrained body that is a plastic impact on its
    /// constraints). Call with `x` evaluated at the crossing time (the body's
    /// `s` at the joint); the accepted step is updated to `(t, x)`.
    pub(crate) fn cross_track_joint_in_place(
        &mut self,
        t: f64,
        x: &mut [f64],
        body: BodyHandle,
    ) -> Result<(), EngineError> {
        self.evaluate_for_output(t, x)?;
        let b = body.0;
        let q: [f64; 6] = std::array::from_fn(|i| self.q[6 * b + i]);
        let qd: [f64; 6] = std::array::from_fn(|i| self.qd[6 * b + i]);
        let (before, after) = if qd[0] >= 0.0 {
            (self.track.point_before(q[0]), self.track.point(q[0]))
        } else {
            (self.track.point(q[0]), self.track.point_before(q[0]))
        };
        let mut km = BodyKinematics::default();
        let mut kp = BodyKinematics::default();
        km.update_with_point(before, &q, &qd);
        kp.update_with_point(after, &q, &qd);
        let mut jp = Matrix6::<f64>::zeros();
        let mut vm = Vector6::<f64>::zeros();
        for j in 0..6 {
            for i in 0..3 {
                jp[(i, j)] = kp.jv[(i, j)];
                jp[(3 + i, j)] = kp.jw[(i, j)];
            }
        }
        vm.fixed_rows_mut::<3>(0).copy_from(&km.velocity);
        vm.fixed_rows_mut::<3>(3).copy_from(&km.omega_body);
        let qdp = jp.lu().solve(&vm).ok_or_else(|| EngineError::Singular {
            time: t,
            constraint: self.bodies[b].name.clone(),
            what: "velocity Jacobian at a track joint".into(),
        })?;
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            if g >= 6 * b && g < 6 * b + 6 {
                x[ns + k] = qdp[g - 6 * b];
            }
        }
        self.evaluate_for_output(t, x)?;
        self.accept_current(t);
        Ok(())
    }

    /// Replaces the accepted step by `(t, x)` (after an external change of the
    /// state, e.g. an integrator restart).
    pub fn accept_state(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        self.evaluate_for_output(t, x)?;
        self.accept_current(t);
        self.notify_accepted(t, x, true)
    }

    /// Calls [`ForceElement::step_accepted`](crate::ForceElement::step_accepted) of the elements that use it with
    /// the accepted state `(t, x)` (after [`Self::accept_current`]). With
    /// `current` the system's coordinates and kinematics are those of `x`;
    /// otherwise, unless the last evaluation was exactly `(t, x)`, the
    /// dependent coordinates, velocities and body kinematics are brought to
    /// `x` first (no forces, accelerations or multipliers: those of the
    /// last evaluation stay, and so does the accepted step of the system's
    /// own predictions, so an element that only observes changes nothing).
    pub(super) fn notify_accepted(
        &mut self,
        t: f64,
        x: &[f64],
        current: bool,
    ) -> Result<(), EngineError> {
        if self.hook_elements.is_empty() {
            return Ok(());
        }
        let exact = current || (self.last_valid && self.last_t == t && self.last_x[..] == x[..]);
        if !exact {
            self.stats.hook_evaluations += 1;
            self.last_valid = false;
            self.kinematics_at(t, x)?;
        }
        self.stats.hook_calls += 1;
        let ctx = force_context!(self, t);
        for &i in &self.hook_elements {
            let c = ForceContext {
                states: &self.z[self.state_offsets[i]..self.state_offsets[i + 1]],
                ..ctx
            };
            self.forces[i].step_accepted(&c);
        }
        Ok(())
    }

    /// Coordinates, velocities, internal states and body kinematics at the
    /// state `x` (Newton on the dependent coordinates from their current
    /// values), without forces.
    pub(super) fn kinematics_at(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        let ns = self.state_coords.len();
        self.scatter_state(x);
        self.z.copy_from_slice(&x[2 * ns..]);
        if self.options.formulation == Formulation::Partitioned {
            self.solve_clusters(t, self.options.newton_max_iter, false)?;
        }
        self.update_body_kinematics();
        self.last_t = t;
        Ok(())
    }

    /// [`OdeProblem::step_accepted`](integrators::OdeProblem::step_accepted):
    /// the index-1 projection, the evaluation at the accepted state if it
    /// was not the last one, the accepted step and the hook.
    pub(super) fn accept_step(&mut self, t: f64, x: &mut [f64]) -> Result<bool, RhsError> {
        self.stats.accepted_steps += 1;
        let mut changed = false;
        if self.options.formulation == Formulation::FullIndex1 && !self.lambda.is_empty() {
            if let Err(e) = self.project_in_place(t, x) {
                return Err(self.record_error(e));
            }
            changed = true;
            self.last_valid = false;
        }
        let same = self.last_valid
            && self.last_t == t
            && (!self.options.exact_accepted_state || self.last_x.as_slice() == &x[..]);
        if !same {
            self.stats.accept_evaluations += 1;
            let mut dx = std::mem::take(&mut self.dx_scratch);
            let r = self.evaluate(t, x, &mut dx, true);
            self.dx_scratch = dx;
            if let Err(e) = r {
                return Err(self.record_error(e));
            }
            self.last_x.copy_from_slice(x);
            self.last_valid = true;
        }
        self.accept_current(t);
        if let Err(e) = self.notify_accepted(t, x, false) {
            return Err(self.record_error(e));
        }
        Ok(changed)
    }
}
