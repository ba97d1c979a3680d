//! The series spring-damper (Maxwell element).

use super::{Rod, RodLine, positive};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceContext, ForceElement, ForceResult, OutputName};

/// A linear damper in series with a linear spring along the line between two
/// points (ball joints at both ends): a yaw damper with the stiffness of its
/// end bushes and oil column.
///
/// With the rod length `L = |p2 - p1|` and the internal state `lambda` (the
/// relaxed length: the rod length at which the series spring is unloaded,
/// m), the tension is `F = k (L - lambda)` and the damper moves at
/// `lambda' = F / c`. Body 1 receives `F e` at its point (`e = (p2 - p1) /
/// L`), body 2 the opposite. Stored energy `1/2 k (L - lambda)^2`,
/// dissipated power `F^2 / c`. At the start (and during the static
/// equilibrium) the state is relaxed, `lambda = L`: the element carries no
/// static load. Under a step of the elongation rate `v` the tension is `F(t) =
/// c v (1 - exp(-k t / c))`, the Maxwell response.
#[derive(Debug, Clone)]
pub struct SeriesSpringDamper {
    /// The rod's ends.
    pub rod: Rod,
    /// Series stiffness k, N/m (> 0).
    pub stiffness: f64,
    /// Damping c, N s/m (> 0).
    pub damping: f64,
}

impl SeriesSpringDamper {
    /// A Maxwell element on `rod` of stiffness `k` (N/m) and damping `c`
    /// (N s/m), both > 0.
    pub fn new(rod: Rod, stiffness: f64, damping: f64) -> Result<Self, EngineError> {
        positive(rod.name(), "stiffness", stiffness, "")?;
        positive(rod.name(), "damping", damping, "")?;
        Ok(Self {
            rod,
            stiffness,
            damping,
        })
    }

    /// The tension `F = k (L - lambda)` (N) and the line.
    fn evaluate(&self, ctx: &ForceContext, lambda: f64) -> Result<(f64, RodLine), EngineError> {
        let line = self.rod.line(ctx)?;
        Ok((self.stiffness * (line.length - lambda), line))
    }
}

impl ForceElement for SeriesSpringDamper {
    crate::element_identity!(rod);
    fn num_states(&self) -> usize {
        1
    }
    fn state_names(&self) -> Vec<OutputName> {
        vec![OutputName::new("relaxed_length", "m")]
    }
    fn initial_states_in_place(&self, ctx: &ForceContext, states: &mut [f64]) {
        let d = self.rod.end2.state(ctx).position - self.rod.end1.state(ctx).position;
        states[0] = d.norm();
    }
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let (f, line) = self.evaluate(ctx, ctx.states()[0])?;
        self.rod.apply_tension(&line, out, ctx, f);
        out.state_rates_mut()[0] = f / self.damping;
        Ok(())
    }
    fn output_names(&self) -> Vec<OutputName> {
        vec![
            OutputName::new("force", "N"),
            OutputName::new("length", "m"),
            OutputName::new("spring_elongation", "m"),
        ]
    }
    /// Tension (N), rod length (m) and series-spring elongation `L - lambda` (m).
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let lambda = ctx.states()[0];
        match self.evaluate(ctx, lambda) {
            Ok((f, line)) => {
                out[0] = f;
                out[1] = line.length;
                out[2] = line.length - lambda;
            }
            Err(_) => out[..3].fill(f64::NAN),
        }
    }
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        let lambda = ctx.states()[0];
        self.evaluate(ctx, lambda)
            .map_or(f64::NAN, |(f, _)| 0.5 * f * f / self.stiffness)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Attachment;
    use super::super::testing::*;
    use super::*;
    use nalgebra::Vector3;

    fn q() -> [f64; 12] {
        [
            40.0, 0.01, 0.9, 0.03, -0.2, 0.04, 42.5, -0.02, 0.5, -0.02, 0.7, -0.05,
        ]
    }

    fn sys() -> crate::System {
        two_bodies(&q(), &[0.0; 12], |a, b| {
            Box::new(
                SeriesSpringDamper::new(
                    Rod::new(
                        "yaw_damper",
                        Attachment::body(a, Vector3::new(1.0, 1.2, 0.1)),
                        Attachment::body(b, Vector3::new(-1.0, 1.3, 0.0)),
                    ),
                    6e6,
                    2.5e5,
                )
                .unwrap(),
            )
        })
    }

    /// Hand calculation: tension k (L - lambda) along the rod, rate F / c.
    #[test]
    fn force_and_rate_match_hand_calculation() {
        let mut s = sys();
        let (_, out) = generalized_forces(&mut s, &q(), &[0.0; 12], &[2.0]);
        let l = out[1];
        assert!((out[0] - 6e6 * (l - 2.0)).abs() < 1e-6, "{out:?}");
        let x = {
            let mut x = vec![0.0; 25];
            x[..12].copy_from_slice(&q());
            x[24] = 2.0;
            x
        };
        let mut dx = vec![0.0; 25];
        integrators::OdeProblem::rhs_in_place(&mut s, 0.0, &x, &mut dx).unwrap();
        assert!((dx[24] - out[0] / 2.5e5).abs() < 1e-9);
    }

    #[test]
    fn stored_energy_is_consistent_and_the_damper_dissipates() {
        let mut s = sys();
        // Deflected series spring: lambda 4 mm shorter than L.
        let (_, out) = generalized_forces(&mut s, &q(), &[0.0; 12], &[0.0]);
        let lam = out[1] - 0.004;
        let (_, out) = generalized_forces(&mut s, &q(), &[0.0; 12], &[lam]);
        assert!((out[0] - 6e6 * 0.004).abs() < 1e-6, "{out:?}");
        check_conservative(&mut s, &q(), &[lam], 1e-6);
        // Energy balance: d/dt (V) = F Ldot - F lambdadot, so the element's
        // power into the bodies plus dV/dt = -F^2 / c <= 0.
        let qd = [
            10.0, 0.1, -0.2, 0.3, 5.0, -0.1, 10.2, -0.1, 0.15, -0.2, 21.0, 0.25,
        ];
        let p_bodies = power(&mut s, &q(), &qd, &[lam]);
        let f = out[0];
        let h = 1e-6;
        let qp: [f64; 12] = std::array::from_fn(|i| q()[i] + h * qd[i]);
        let qm: [f64; 12] = std::array::from_fn(|i| q()[i] - h * qd[i]);
        let lp = lam + h * f / 2.5e5;
        let lm = lam - h * f / 2.5e5;
        let vdot = (energy(&mut s, &qp, &[lp]) - energy(&mut s, &qm, &[lm])) / (2.0 * h);
        let diss = p_bodies + vdot;
        // Finite-difference accuracy relative to the largest term (the power).
        assert!(
            (diss + f * f / 2.5e5).abs() < 1e-6 * p_bodies.abs(),
            "{diss} vs {}",
            -f * f / 2.5e5
        );
    }

    #[test]
    fn zero_or_negative_parameters_are_rejected() {
        let a = crate::BodyHandle(0);
        for (k, c) in [(0.0, 1.0), (1.0, -1.0), (f64::NAN, 1.0)] {
            assert!(
                SeriesSpringDamper::new(
                    Rod::new(
                        "x",
                        Attachment::body(a, Vector3::zeros()),
                        Attachment::track(a, Vector3::x())
                    ),
                    k,
                    c
                )
                .is_err()
            );
        }
    }
}
