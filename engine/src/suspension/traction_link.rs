//! The traction link: a rod with ball joints at both ends.

use super::{Rod, RodLine, non_negative, positive};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceContext, ForceElement, ForceResult, OutputName};

/// A rod with a ball joint at each end: an axial spring-damper between two
/// points. With `L = |p2 - p1|`, `e = (p2 - p1) / L`, the tension is `F =
/// k (L - L0) + c Ldot` (`Ldot = e . (v2 - v1)`); body 1 receives `F e` at
/// its point, body 2 the opposite (a central force: no couple). Stored
/// energy `1/2 k (L - L0)^2`, damping power `-c Ldot^2`.
#[derive(Debug, Clone)]
pub struct TractionLink {
    /// The rod's ends.
    pub rod: Rod,
    /// Axial stiffness, N/m.
    pub stiffness: f64,
    /// Axial damping, N s/m.
    pub damping: f64,
    /// Free length L0, m (> 0).
    pub free_length: f64,
}

impl TractionLink {
    /// A link on `rod` of stiffness `k` (N/m), damping `c` (N s/m) and free
    /// length `l0` (m).
    pub fn new(
        rod: Rod,
        stiffness: f64,
        damping: f64,
        free_length: f64,
    ) -> Result<Self, EngineError> {
        non_negative(rod.name(), "stiffness", stiffness)?;
        non_negative(rod.name(), "damping", damping)?;
        positive(rod.name(), "free length", free_length, "m")?;
        Ok(Self {
            rod,
            stiffness,
            damping,
            free_length,
        })
    }

    /// The tension `F = k (L - L0) + c Ldot` (N) and the line.
    fn evaluate(&self, ctx: &ForceContext) -> Result<(f64, RodLine), EngineError> {
        let line = self.rod.line(ctx)?;
        let f = self.stiffness * (line.length - self.free_length) + self.damping * line.rate;
        Ok((f, line))
    }
}

impl ForceElement for TractionLink {
    crate::element_identity!(rod);
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let (f, line) = self.evaluate(ctx)?;
        self.rod.apply_tension(&line, out, ctx, f);
        Ok(())
    }
    fn output_names(&self) -> Vec<OutputName> {
        vec![
            OutputName::new("force", "N"),
            OutputName::new("elongation", "m"),
        ]
    }
    /// Tension (N) and elongation `L - L0` (m).
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        match self.evaluate(ctx) {
            Ok((f, line)) => {
                out[0] = f;
                out[1] = line.length - self.free_length;
            }
            Err(_) => out[..2].fill(f64::NAN),
        }
    }
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        self.evaluate(ctx).map_or(f64::NAN, |(_, line)| {
            0.5 * self.stiffness * (line.length - self.free_length).powi(2)
        })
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

    /// Hand calculation on tangent track: a longitudinal link 2 m long
    /// stretched by 3 mm gives 5e6 * 0.003 = 15 kN along x, and its damping
    /// adds c * (relative x velocity).
    #[test]
    fn force_matches_hand_calculation() {
        let q = positions([5.0, 0.0, 0.5], [7.0 + 0.003, 0.0, 0.5]);
        let mut qd = [0.0; 12];
        qd[6] = 0.01;
        let mut s = two_bodies(&q, &qd, |a, b| {
            Box::new(
                TractionLink::new(
                    Rod::new(
                        "link",
                        Attachment::body(a, Vector3::zeros()),
                        Attachment::body(b, Vector3::zeros()),
                    ),
                    5e6,
                    1e4,
                    2.0,
                )
                .unwrap(),
            )
        });
        let (qf, out) = generalized_forces(&mut s, &q, &qd, &[]);
        assert!((out[0] - (15e3 + 100.0)).abs() < 1e-6, "{out:?}");
        assert!((out[1] - 0.003).abs() < 1e-12);
        assert!(
            (qf[0] - 15.1e3).abs() < 1e-6 && (qf[6] + 15.1e3).abs() < 1e-6,
            "{qf:?}"
        );
    }

    #[test]
    fn energy_is_consistent_and_damping_dissipates() {
        let make = |k: f64, c: f64| {
            move |a, b| -> Box<dyn ForceElement> {
                Box::new(
                    TractionLink::new(
                        Rod::new(
                            "link",
                            Attachment::body(a, Vector3::new(1.0, -0.3, 0.2)),
                            Attachment::axle_box(b, Vector3::new(0.0, 1.0, 0.1)),
                        ),
                        k,
                        c,
                        2.0,
                    )
                    .unwrap(),
                )
            }
        };
        let mut s = two_bodies(&q(), &[0.0; 12], make(5e6, 0.0));
        check_conservative(&mut s, &q(), &[], 1e-6);
        let qd = [
            10.0, 0.1, -0.2, 0.3, 5.0, -0.1, 10.2, -0.1, 0.15, -0.2, 21.0, 0.25,
        ];
        let mut s = two_bodies(&q(), &qd, make(0.0, 1e4));
        assert!(power(&mut s, &q(), &qd, &[]) < 0.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let a = crate::BodyHandle(0);
        let mk = |k, c, l| {
            TractionLink::new(
                Rod::new(
                    "x",
                    Attachment::body(a, Vector3::zeros()),
                    Attachment::track(a, Vector3::x()),
                ),
                k,
                c,
                l,
            )
        };
        assert!(mk(-1.0, 0.0, 1.0).is_err());
        assert!(mk(1.0, f64::NAN, 1.0).is_err());
        assert!(mk(1.0, 0.0, 0.0).is_err());
    }
}
