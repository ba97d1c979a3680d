//! Derailment detection and the derailment quotient's limit (Nadal).
//!
//! Lift-off (a KEC wheel whose normal force turns tensile) is reported by
//! the KEC creep element itself, non-convergence by the engine; this module
//! adds the geometric derailment guard that stops a run when a wheelset has
//! left the rails, and Nadal's limit against which Y/Q is judged.

use engine::{BodyHandle, BodyWrenches, EngineError, ForceContext, ForceElement, ForceResult};
use wheel_rail::profile::Profile;

/// Largest flank angle of a wheel profile (z up, flange at negative y): the
/// steepest slope between the flange tip (lowest z) and the field side, rad.
pub fn flank_angle(wheel: &Profile) -> f64 {
    let (lo, hi) = wheel.y_range();
    let n = 4000;
    let ys: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let tip = ys
        .iter()
        .copied()
        .min_by(|a, b| wheel.height(*a).total_cmp(&wheel.height(*b)))
        .unwrap_or(lo);
    ys.iter()
        .filter(|y| **y > tip)
        .map(|y| wheel.slope(*y).abs().atan())
        .fold(0.0, f64::max)
}

/// Nadal's limit of Y/Q for flank angle `gamma` (rad) and friction `mu`:
/// (tan g - mu) / (1 + mu tan g).
pub fn nadal_limit(gamma: f64, mu: f64) -> f64 {
    (gamma.tan() - mu) / (1.0 + mu * gamma.tan())
}

/// When a wheelset counts as derailed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerailmentLimits {
    /// Largest |y|, m (default 25 mm: beyond it the S1002 flange tip has
    /// passed the UIC60 head centre).
    pub max_lateral: f64,
    /// Largest rise of the centre above nominal, m (default 28 mm, the
    /// S1002 flange height: the flange has climbed the rail).
    pub max_rise: f64,
    /// Largest drop of the centre below nominal, m (default 10 mm: the wheel
    /// fell beside the rail).
    pub max_drop: f64,
}

impl Default for DerailmentLimits {
    fn default() -> Self {
        Self {
            max_lateral: 25e-3,
            max_rise: 28e-3,
            max_drop: 10e-3,
        }
    }
}

/// Stops a run when a wheelset has left the rails (see [`DerailmentLimits`]).
/// Adds no force; the error names the time, the arc length and the reason.
#[derive(Debug, Clone)]
pub struct DerailmentGuard {
    name: String,
    bodies: [BodyHandle; 1],
    /// Nominal centre height (r0 above the rail tops), m.
    pub nominal_z: f64,
    /// The limits.
    pub limits: DerailmentLimits,
}

impl DerailmentGuard {
    /// The guard of wheelset `body` whose centre is nominally at `nominal_z` (m).
    pub fn new(
        name: impl Into<String>,
        body: BodyHandle,
        nominal_z: f64,
        limits: DerailmentLimits,
    ) -> Self {
        Self {
            name: name.into(),
            bodies: [body],
            nominal_z,
            limits,
        }
    }

    /// Why the wheelset at lateral `y` with centre height `z` (m) has
    /// derailed, or `None`.
    pub fn check(&self, y: f64, z: f64) -> Option<String> {
        let dz = z - self.nominal_z;
        let l = &self.limits;
        if y.abs() > l.max_lateral {
            Some(format!(
                "|y| = {:.1} mm exceeds {:.0} mm: the wheel is off the rail head",
                y.abs() * 1e3,
                l.max_lateral * 1e3
            ))
        } else if dz > l.max_rise {
            Some(format!(
                "the centre rose {:.1} mm, more than the {:.0} mm flange height: the flange climbed the rail",
                dz * 1e3,
                l.max_rise * 1e3
            ))
        } else if dz < -l.max_drop {
            Some(format!(
                "the centre dropped {:.1} mm: the wheel fell beside the rail",
                -dz * 1e3
            ))
        } else {
            None
        }
    }
}

impl ForceElement for DerailmentGuard {
    engine::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, _out: &mut BodyWrenches) -> ForceResult {
        let q = ctx.body_q(self.bodies[0]);
        match self.check(q[1], q[2]) {
            None => Ok(()),
            Some(reason) => Err(EngineError::ForceElement {
                time: ctx.t(),
                element: self.name.clone(),
                reason: format!(
                    "derailment at s = {:.2} m (y = {:.1} mm, z = {:+.1} mm): {reason}",
                    q[0],
                    q[1] * 1e3,
                    (q[2] - self.nominal_z) * 1e3
                ),
                recoverable: false,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s1002_flank_is_70_degrees_and_nadal_limit() {
        let g = flank_angle(&wheel_rail::builtin::s1002());
        assert!(
            (g.to_degrees() - 70.0).abs() < 0.05,
            "flank {} deg",
            g.to_degrees()
        );
        // tan 70 = 2.7475: (2.7475 - 0.3) / (1 + 0.3 * 2.7475) = 1.3416.
        assert!((nadal_limit(70f64.to_radians(), 0.3) - 1.3416).abs() < 1e-3);
    }

    #[test]
    fn guard_names_each_limit() {
        let g = DerailmentGuard::new("g", BodyHandle(0), 0.46, DerailmentLimits::default());
        assert!(g.check(0.01, 0.46).is_none());
        assert!(g.check(0.026, 0.46).unwrap().contains("off the rail head"));
        assert!(g.check(0.0, 0.46 + 0.029).unwrap().contains("climbed"));
        assert!(g.check(0.0, 0.46 - 0.011).unwrap().contains("fell beside"));
    }
}
