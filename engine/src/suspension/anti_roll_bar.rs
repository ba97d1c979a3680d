//! The anti-roll bar: torsional stiffness between two bodies' roll.

use nalgebra::{Matrix3, Vector3};

use super::{
    Anchor, apply_torque, check_axes, coupled_bodies, end1_on_body, non_negative, relative_rotation,
};
use crate::body::BodyHandle;
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceContext, ForceElement, ForceResult, OutputName};

/// An anti-roll bar: a torsion spring (and damper) about the element x axis
/// between two frames (a car body and a bogie frame, or a frame and the
/// track), with no stiffness about the other axes.
///
/// With `E_i = R_anchor_i axes` and `theta = log(E1^T E2)`, the bar's angle
/// is `phi = theta_x` and `g = (k (phi - phi0) + c phidot, 0, 0)`; the torque
/// on body 1 is `E2 J_r^-T g`, the opposite acts on body 2. Stored energy
/// `1/2 k (phi - phi0)^2`, damping power `-c phidot^2`. For small angles
/// this is the moment `k (roll2 - roll1)` about the roll axis.
#[derive(Debug, Clone)]
pub struct AntiRollBar {
    name: String,
    bodies: Vec<BodyHandle>,
    /// First end (a body).
    pub end1: Anchor,
    /// Second end.
    pub end2: Anchor,
    /// Element axes in each anchor frame (columns; x is the torsion axis).
    pub axes: Matrix3<f64>,
    /// Torsional stiffness, N m/rad.
    pub stiffness: f64,
    /// Torsional damping, N m s/rad.
    pub damping: f64,
    /// Relative roll angle at which the bar is unloaded, rad.
    pub free_angle: f64,
}

impl AntiRollBar {
    /// A bar of torsional stiffness `k` (N m/rad) and damping `c` (N m s/rad)
    /// about the roll (x) axis of `axes`.
    pub fn new(
        name: impl Into<String>,
        end1: Anchor,
        end2: Anchor,
        axes: Matrix3<f64>,
        stiffness: f64,
        damping: f64,
    ) -> Result<Self, EngineError> {
        let name = name.into();
        non_negative(&name, "stiffness", stiffness)?;
        non_negative(&name, "damping", damping)?;
        check_axes(&name, &axes)?;
        end1_on_body(&name, &end1)?;
        Ok(Self {
            bodies: coupled_bodies(&[end1, end2], None),
            name,
            end1,
            end2,
            axes,
            stiffness,
            damping,
            free_angle: 0.0,
        })
    }

    /// Sets the unloaded relative angle, rad.
    pub fn with_free_angle(mut self, phi0: f64) -> Self {
        self.free_angle = phi0;
        self
    }

    /// `(phi, moment g_x, torque on body 1)`.
    fn evaluate(&self, ctx: &ForceContext) -> (f64, f64, Vector3<f64>) {
        let (theta, jt, e2, theta_dot) = relative_rotation(ctx, &self.end1, &self.end2, &self.axes);
        let m = self.stiffness * (theta.x - self.free_angle) + self.damping * theta_dot.x;
        let torque = e2 * (jt.column(0) * m);
        (theta.x, m, torque)
    }
}

impl ForceElement for AntiRollBar {
    crate::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let (_, _, t) = self.evaluate(ctx);
        apply_torque(out, ctx, &self.end1, &t);
        apply_torque(out, ctx, &self.end2, &(-t));
        Ok(())
    }
    fn output_names(&self) -> Vec<OutputName> {
        vec![
            OutputName::new("angle", "rad"),
            OutputName::new("moment", "N m"),
        ]
    }
    /// Relative roll angle (rad) and the bar's moment on body 1 (N m).
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let (phi, m, _) = self.evaluate(ctx);
        out[0] = phi;
        out[1] = m;
    }
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        let (phi, ..) = self.evaluate(ctx);
        0.5 * self.stiffness * (phi - self.free_angle).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;

    fn bar(k: f64, c: f64) -> impl FnOnce(BodyHandle, BodyHandle) -> Box<dyn ForceElement> {
        move |a, b| {
            Box::new(
                AntiRollBar::new(
                    "arb",
                    Anchor::Body(a),
                    Anchor::Body(b),
                    Matrix3::identity(),
                    k,
                    c,
                )
                .unwrap(),
            )
        }
    }

    /// Hand calculation: two bodies on tangent track, body b rolled by 10
    /// mrad relative to a: moment 2.5e6 * 0.01 = 25 kN m on a (positive roll)
    /// and the opposite on b.
    #[test]
    fn moment_matches_hand_calculation() {
        let mut q = positions([5.0, 0.0, 1.8], [5.0, 0.0, 0.6]);
        q[3] = 0.002;
        q[9] = 0.012;
        let mut s = two_bodies(&q, &[0.0; 12], bar(2.5e6, 0.0));
        let (qf, out) = generalized_forces(&mut s, &q, &[0.0; 12], &[]);
        assert!((out[0] - 0.01).abs() < 1e-12, "{out:?}");
        assert!((out[1] - 25e3).abs() < 1e-6);
        assert!(
            (qf[3] - 25e3).abs() < 1e-6 && (qf[9] + 25e3).abs() < 1e-6,
            "{qf:?}"
        );
        assert!(
            qf.iter()
                .enumerate()
                .all(|(i, v)| i == 3 || i == 9 || v.abs() < 1e-6)
        );
    }

    #[test]
    fn energy_is_consistent_and_damping_dissipates() {
        let q = [
            40.0, 0.01, 1.8, 0.03, -0.2, 0.04, 40.5, -0.02, 0.5, -0.02, 0.7, -0.05,
        ];
        let mut s = two_bodies(&q, &[0.0; 12], bar(2.5e6, 0.0));
        check_conservative(&mut s, &q, &[], 1e-6);
        let qd = [
            10.0, 0.1, -0.2, 0.3, 5.0, -0.1, 10.2, -0.1, 0.15, -0.2, 21.0, 0.25,
        ];
        let mut s = two_bodies(&q, &qd, bar(0.0, 5e4));
        assert!(power(&mut s, &q, &qd, &[]) < 0.0);
    }
}
