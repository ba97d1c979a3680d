//! Creepages (normalised rigid-body slip) at a contact point from the relative
//! motion of wheel and rail.

use crate::error::WheelRailError;
use nalgebra::Vector3;

/// Orthonormal contact (patch) frame at a contact point, all in one common
/// frame (e.g. track or global axes).
///
/// * `tangent_x`: rolling direction, the direction in which the wheel
///   travels along the rail (the forward direction of the vehicle);
/// * `tangent_y`: lateral direction in the tangent plane;
/// * `normal`: out of the rail into the wheel;
///
/// right-handed: `tangent_x x tangent_y = normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrame {
    /// Unit rolling direction, common frame.
    pub tangent_x: Vector3<f64>,
    /// Unit lateral tangent, common frame.
    pub tangent_y: Vector3<f64>,
    /// Unit normal out of the rail, common frame.
    pub normal: Vector3<f64>,
}

impl ContactFrame {
    /// Builds the frame from the rail's outward normal and an approximate
    /// rolling direction (projected onto the tangent plane); `tangent_y =
    /// normal x tangent_x`. Fails if the vectors are degenerate or parallel.
    #[inline]
    pub fn from_normal_and_rolling(
        normal: &Vector3<f64>,
        rolling: &Vector3<f64>,
    ) -> Result<Self, WheelRailError> {
        let n = normal
            .try_normalize(1e-300)
            .ok_or_else(|| WheelRailError::InvalidInput {
                field: "contact normal".into(),
                message: "expected a non-zero vector".into(),
            })?;
        let t = rolling - n * n.dot(rolling);
        let tx = t.try_normalize(1e-12 * rolling.norm()).ok_or_else(|| {
            WheelRailError::InvalidInput {
                field: "rolling direction".into(),
                message: "expected a direction not parallel to the contact normal".into(),
            }
        })?;
        let ty = n.cross(&tx);
        Ok(Self {
            tangent_x: tx,
            tangent_y: ty,
            normal: n,
        })
    }
}

/// Creepages of the wheel relative to the rail at a contact point (Kalker's
/// definition), patch axes of a [`ContactFrame`].
///
/// * `longitudinal` xi = (v_wheel - v_rail) . tangent_x / V, dimensionless;
/// * `lateral` eta = (v_wheel - v_rail) . tangent_y / V, dimensionless;
/// * `spin` phi = (omega_wheel - omega_rail) . normal / V, rad/m;
///
/// where the velocities are those of the material points of each body at the
/// contact point (rigid-body motion) and V > 0 is the rolling speed. A wheel
/// that slips forward over the rail (braking, skidding) has xi > 0 and
/// receives a force Fx < 0. A wheel leaning towards +y (its top displaced to
/// +y) rolling forward has phi < 0, and the spin force on it acts towards +y.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Creepages {
    /// Longitudinal creepage xi, dimensionless.
    pub longitudinal: f64,
    /// Lateral creepage eta, dimensionless.
    pub lateral: f64,
    /// Spin creepage phi, rad/m.
    pub spin: f64,
}

impl Creepages {
    /// Creepages from the relative velocity `relative_velocity` (m/s, wheel
    /// material point minus rail material point at the contact point), the
    /// relative angular velocity `relative_angular_velocity` (rad/s, wheel
    /// minus rail), the contact frame (same common axes) and the rolling
    /// speed `speed` (m/s, > 0).
    pub fn from_relative_motion(
        relative_velocity: &Vector3<f64>,
        relative_angular_velocity: &Vector3<f64>,
        frame: &ContactFrame,
        speed: f64,
    ) -> Result<Self, WheelRailError> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(WheelRailError::InvalidInput {
                field: "rolling speed".into(),
                message: format!("expected a positive speed in m/s, found {speed}"),
            });
        }
        Ok(Self::from_relative_motion_unchecked(
            relative_velocity,
            relative_angular_velocity,
            frame,
            speed,
        ))
    }

    /// As [`Creepages::from_relative_motion`] without the speed check (hot path).
    #[inline]
    pub fn from_relative_motion_unchecked(
        relative_velocity: &Vector3<f64>,
        relative_angular_velocity: &Vector3<f64>,
        frame: &ContactFrame,
        speed: f64,
    ) -> Self {
        let inv = 1.0 / speed;
        Self {
            longitudinal: relative_velocity.dot(&frame.tangent_x) * inv,
            lateral: relative_velocity.dot(&frame.tangent_y) * inv,
            spin: relative_angular_velocity.dot(&frame.normal) * inv,
        }
    }

    /// Magnitude of the translational creepage sqrt(xi^2 + eta^2).
    pub fn translational_magnitude(&self) -> f64 {
        self.longitudinal.hypot(self.lateral)
    }
}

/// Tangential contact forces and spin moment acting **on the wheel**, patch
/// axes of the [`ContactFrame`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentialForces {
    /// Force along `tangent_x` (rolling direction), N.
    pub fx: f64,
    /// Force along `tangent_y` (lateral, tangent plane), N.
    pub fy: f64,
    /// Moment about `normal` (out of the rail), N m.
    pub mz: f64,
}

impl TangentialForces {
    /// Resultant tangential force sqrt(fx^2 + fy^2), N.
    pub fn tangential_magnitude(&self) -> f64 {
        self.fx.hypot(self.fy)
    }

    /// The force and moment in the common frame of `frame`:
    /// `(force N, moment about the contact point N m)`.
    #[inline]
    pub fn to_common_frame(&self, frame: &ContactFrame) -> (Vector3<f64>, Vector3<f64>) {
        (
            frame.tangent_x * self.fx + frame.tangent_y * self.fy,
            frame.normal * self.mz,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rolling_wheel_without_slip_has_zero_creepage() {
        // Upright wheel of radius r rolling at V along +x: omega = (V/r) e_y,
        // contact point velocity V e_x + omega x (-r e_z) = 0.
        let (v, r) = (20.0, 0.46);
        let omega = Vector3::new(0.0, v / r, 0.0);
        let vel = Vector3::new(v, 0.0, 0.0) + omega.cross(&Vector3::new(0.0, 0.0, -r));
        let frame = ContactFrame::from_normal_and_rolling(&Vector3::z(), &Vector3::x()).unwrap();
        let c = Creepages::from_relative_motion(&vel, &omega, &frame, v).unwrap();
        assert!(c.longitudinal.abs() < 1e-15 && c.lateral.abs() < 1e-15 && c.spin.abs() < 1e-15);
    }

    #[test]
    fn leaning_wheel_spin_is_minus_sin_over_radius() {
        // Wheel leaning towards +y by gamma: axle (0, cos g, -sin g).
        let (v, r, gam) = (10.0_f64, 0.5_f64, 0.05_f64);
        let omega = Vector3::new(0.0, gam.cos(), -gam.sin()) * (v / r);
        let frame = ContactFrame::from_normal_and_rolling(&Vector3::z(), &Vector3::x()).unwrap();
        let c = Creepages::from_relative_motion(&Vector3::zeros(), &omega, &frame, v).unwrap();
        assert!((c.spin + gam.sin() / r).abs() < 1e-14, "{}", c.spin);
        assert!(frame.tangent_y.dot(&Vector3::y()) > 0.999_999);
    }

    #[test]
    fn bad_speed_and_degenerate_frame_are_errors() {
        let f = ContactFrame::from_normal_and_rolling(&Vector3::z(), &Vector3::x()).unwrap();
        assert!(
            Creepages::from_relative_motion(&Vector3::zeros(), &Vector3::zeros(), &f, 0.0).is_err()
        );
        assert!(ContactFrame::from_normal_and_rolling(&Vector3::z(), &Vector3::z()).is_err());
        assert!(ContactFrame::from_normal_and_rolling(&Vector3::zeros(), &Vector3::x()).is_err());
    }
}
