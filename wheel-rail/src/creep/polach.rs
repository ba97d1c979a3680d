//! Polach's fast creep-force method with spin (Polach 1999/2000) and its
//! extension to large creepage with a slip-velocity dependent friction
//! coefficient (Polach 2005).
//!
//! # Formulas (forces on the wheel, patch axes, conventions of [`super::Creepages`])
//!
//! ```text
//! s_yC = s_y + phi a   if |s_y + phi a| > |s_y|,   else s_y
//! s_C  = sqrt(s_x^2 + s_yC^2)                    (total creepage with spin)
//! w    = V s_C                                    (slip speed, m/s)
//! mu   = mu0 [(1 - A) exp(-B w) + A]              (Polach 2005, Eq. 13)
//! c_jj = sqrt((C11 s_x/s)^2 + (C22 s_y/s)^2),    s = sqrt(s_x^2 + s_y^2)
//! eps  = G pi a b c_jj s_C / (4 Q mu)             (gradient of tangential stress)
//! F    = (2 Q mu / pi) [kA eps / (1 + (kA eps)^2) + atan(kS eps)]   (2005, Eq. 11)
//! K_S  = 1 + 6.3 (1 - exp(-a/b))
//! eps_M = 8 G b sqrt(a b) C23 s_C / (3 K_S Q mu)
//! delta = (eps_M^2 - 1) / (eps_M^2 + 1)
//! K_M  = |eps_M| (delta^3/3 - delta^2/2 + 1/6) - (1/3) sqrt((1 - delta^2)^3)
//! F_yS = -(9/16) a Q mu K_M K_S phi / s_C        (lateral force from spin, 1999)
//! Fx = -F s_x / s_C,   Fy = -(F s_y / s_C + F_yS)
//! ```
//!
//! With `kA = kS = 1` and a constant friction coefficient (`A = 1`) this is
//! the 1999/2000 model. For small creepage it tends to Kalker's linear theory
//! for pure longitudinal, pure lateral and pure spin creepage
//! (`Fx -> -G a b C11 s_x`, `Fy -> -G a b C22 s_y`,
//! `Fy -> -G (ab)^(3/2) C23 phi`); with combined creepages Polach's force is
//! parallel to the creepage vector with the effective coefficient `c_jj`.
//! The initial slope is scaled by `(kA + kS)/2` when kA, kS < 1.
//!
//! # Spin moment (not part of Polach's method)
//!
//! Polach gives no spin moment. railkec uses Kalker's linear moment
//! `Mz_lin = G (ab)^(3/2) C23 s_y - G (ab)^2 C33 phi` saturated smoothly at the
//! full-slip moment of a Hertzian pressure under pure spin,
//! `M_max = (3/32) mu Q P` (P: ellipse perimeter; for a circle
//! `(3 pi/16) mu Q a`), with Polach's saturation shape:
//! `Mz = M_max (2/pi) [e/(1+e^2) + atan e] sign(Mz_lin)`,
//! `e = (pi/4) |Mz_lin| / M_max`. This reproduces the linear moment for small
//! creepage and never exceeds `M_max`; it is an approximation, documented in
//! docs/assumptions.md.
//!
//! # References
//!
//! * O. Polach, A fast wheel-rail forces calculation computer code, Vehicle
//!   System Dynamics 33 (Suppl.) (1999) 728-739.
//! * O. Polach, Adhesion forces between wheel and rail for all-weather
//!   conditions (and with spin), Proc. 16th IAVSD Symposium, Pretoria 1999,
//!   VSD Suppl. 2000.
//! * O. Polach, Creep forces in simulations of traction vehicles running on
//!   adhesion limit, Wear 258 (2005) 992-1000.

use super::{Creepages, KalkerCoefficients, TangentialForces};
use crate::error::WheelRailError;
use crate::hertz::ellipse_perimeter;
use std::f64::consts::PI;

/// Parameters of Polach's creep-force law (2005 form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolachParameters {
    /// Maximum (zero-slip) friction coefficient mu0, dimensionless.
    pub mu0: f64,
    /// Ratio A = mu_inf / mu0 of the friction at infinite slip speed to mu0,
    /// dimensionless (A = 1: constant friction).
    pub friction_ratio: f64,
    /// Exponential decay rate B of friction with slip speed, s/m.
    pub friction_decay: f64,
    /// Reduction factor kA of the initial tangential stiffness in the area of
    /// adhesion, dimensionless (1 = Kalker's stiffness).
    pub k_a: f64,
    /// Reduction factor kS in the area of slip, dimensionless (kS <= kA <= 1).
    pub k_s: f64,
}

impl PolachParameters {
    /// Dry rail, Polach (2005), Table 2: kA = 1.00, kS = 0.40, mu0 = 0.55,
    /// A = 0.40, B = 0.60 s/m (values as recalled from the paper's table;
    /// see docs/assumptions.md).
    pub const DRY_2005: Self = Self {
        mu0: 0.55,
        friction_ratio: 0.40,
        friction_decay: 0.60,
        k_a: 1.00,
        k_s: 0.40,
    };

    /// Wet rail, Polach (2005), Table 2: kA = 0.30, kS = 0.10, mu0 = 0.30,
    /// A = 0.40, B = 0.20 s/m.
    pub const WET_2005: Self = Self {
        mu0: 0.30,
        friction_ratio: 0.40,
        friction_decay: 0.20,
        k_a: 0.30,
        k_s: 0.10,
    };

    /// The 1999/2000 model: constant friction `mu`, kA = kS = 1.
    pub fn constant_friction(mu: f64) -> Self {
        Self {
            mu0: mu,
            friction_ratio: 1.0,
            friction_decay: 0.0,
            k_a: 1.0,
            k_s: 1.0,
        }
    }

    /// Checks the ranges: mu0 > 0, A > 0, B >= 0, kA > 0, kS > 0.
    pub fn validate(&self) -> Result<(), WheelRailError> {
        let check = |ok: bool, field: &str, v: f64, what: &str| {
            if ok {
                Ok(())
            } else {
                Err(WheelRailError::InvalidInput {
                    field: field.into(),
                    message: format!("expected {what}, found {v}"),
                })
            }
        };
        check(
            self.mu0.is_finite() && self.mu0 > 0.0,
            "mu0",
            self.mu0,
            "mu0 > 0",
        )?;
        check(
            self.friction_ratio.is_finite() && self.friction_ratio > 0.0,
            "friction_ratio (A)",
            self.friction_ratio,
            "A > 0",
        )?;
        check(
            self.friction_decay.is_finite() && self.friction_decay >= 0.0,
            "friction_decay (B)",
            self.friction_decay,
            "B >= 0 s/m",
        )?;
        check(
            self.k_a.is_finite() && self.k_a > 0.0,
            "k_a",
            self.k_a,
            "kA > 0",
        )?;
        check(
            self.k_s.is_finite() && self.k_s > 0.0,
            "k_s",
            self.k_s,
            "kS > 0",
        )
    }

    /// Friction coefficient at slip speed `slip_speed` (m/s, >= 0):
    /// `mu0 [(1 - A) exp(-B w) + A]` (Polach 2005).
    #[inline]
    pub fn friction(&self, slip_speed: f64) -> f64 {
        let a = self.friction_ratio;
        if a == 1.0 && slip_speed.is_finite() && self.friction_decay.is_finite() {
            // Constant friction: (1 - A) exp(..) is exactly 0 for a finite
            // exponent, so the formula gives mu0 * 1 without the exponential.
            return self.mu0;
        }
        self.mu0 * ((1.0 - a) * (-self.friction_decay * slip_speed.abs()).exp() + a)
    }
}

impl Default for PolachParameters {
    /// [`PolachParameters::DRY_2005`].
    fn default() -> Self {
        Self::DRY_2005
    }
}

/// One contact patch as seen by the creep law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolachInput {
    /// Normal force Q, N (<= 0 gives zero tangential forces).
    pub normal_force: f64,
    /// Contact semi-axis in the rolling direction, m.
    pub a: f64,
    /// Contact semi-axis in the lateral direction, m.
    pub b: f64,
    /// Creepages of the wheel relative to the rail.
    pub creepages: Creepages,
    /// Rolling speed V, m/s (enters only the slip speed of the friction law).
    pub speed: f64,
    /// Combined shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Combined Poisson's ratio nu (0..0.5), for Kalker's coefficients.
    pub poisson_ratio: f64,
}

impl PolachInput {
    /// The input for a Hertz contact patch (normal force and semi-axes from
    /// `contact`), creepages, rolling speed V (m/s) and the combined creep
    /// material `(G in Pa, nu)` (see [`crate::hertz::combined_creep_material`]).
    #[inline]
    pub fn from_hertz(
        contact: &crate::hertz::HertzContact,
        creepages: Creepages,
        speed: f64,
        (shear_modulus, poisson_ratio): (f64, f64),
    ) -> Self {
        Self {
            normal_force: contact.normal_force,
            a: contact.a,
            b: contact.b,
            creepages,
            speed,
            shear_modulus,
            poisson_ratio,
        }
    }
}

/// Diagnostics of one Polach evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PolachInfo {
    /// Friction coefficient used, dimensionless.
    pub friction: f64,
    /// Total creepage with spin s_C, dimensionless.
    pub total_creepage: f64,
    /// Slip speed w = V s_C, m/s.
    pub slip_speed: f64,
    /// Gradient of tangential stress eps, dimensionless.
    pub epsilon: f64,
    /// Spin gradient eps_M, dimensionless.
    pub epsilon_spin: f64,
}

/// The factors of Polach's law that depend only on the patch's axis ratio
/// a/b (Polach 2005's spin correction `ks` and the ellipse perimeter per
/// longer semi-axis): one per Hertz shape, reused across normal forces with
/// [`PolachCreep::forces_with_shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolachShape {
    /// `ks = 1 + 6.3 (1 - exp(-a/b))`, dimensionless.
    spin_factor: f64,
    /// Perimeter of the contact ellipse / its longer semi-axis, dimensionless
    /// (2 pi for a circle, 4 for a slit).
    perimeter_per_long_axis: f64,
}

impl PolachShape {
    /// The factors for a patch of axis ratio `a_over_b` (rolling over
    /// lateral semi-axis, > 0).
    pub fn new(a_over_b: f64) -> Self {
        let (a, b) = (a_over_b, 1.0);
        Self {
            spin_factor: 1.0 + 6.3 * (1.0 - (-a / b).exp()),
            perimeter_per_long_axis: ellipse_perimeter(a, b) / a.max(b),
        }
    }
}

/// Polach's creep-force law with given parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PolachCreep {
    /// Model parameters.
    pub params: PolachParameters,
}

impl PolachCreep {
    /// A law with checked parameters.
    pub fn new(params: PolachParameters) -> Result<Self, WheelRailError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// Forces and spin moment on the wheel, with Kalker's coefficients
    /// interpolated from the input's a/b and nu. Pure arithmetic, no
    /// allocation.
    pub fn forces(&self, input: &PolachInput) -> (TangentialForces, PolachInfo) {
        if !(input.normal_force > 0.0 && input.a > 0.0 && input.b > 0.0) {
            return (TangentialForces::default(), PolachInfo::default());
        }
        let k =
            KalkerCoefficients::interpolate(input.a / input.b, input.poisson_ratio.clamp(0.0, 0.5));
        self.forces_with_coefficients(input, &k)
    }

    /// As [`PolachCreep::forces`] with precomputed Kalker coefficients (for
    /// the input's a/b and nu).
    pub fn forces_with_coefficients(
        &self,
        input: &PolachInput,
        kalker: &KalkerCoefficients,
    ) -> (TangentialForces, PolachInfo) {
        let (a, b) = (input.a, input.b);
        if !(input.normal_force > 0.0 && a > 0.0 && b > 0.0) {
            return (TangentialForces::default(), PolachInfo::default());
        }
        let ks = 1.0 + 6.3 * (1.0 - (-a / b).exp());
        self.forces_impl(input, kalker, ks, ellipse_perimeter(a, b))
    }

    /// As [`PolachCreep::forces_with_coefficients`] with the axis-ratio
    /// factors of `shape` (built for the input's a/b) instead of computing
    /// them: the spin correction `ks` and the ellipse perimeter (an AGM
    /// iteration) are per Hertz shape, not per normal force. Agrees with
    /// [`PolachCreep::forces_with_coefficients`] to rounding.
    #[inline]
    pub fn forces_with_shape(
        &self,
        input: &PolachInput,
        kalker: &KalkerCoefficients,
        shape: &PolachShape,
    ) -> (TangentialForces, PolachInfo) {
        let (a, b) = (input.a, input.b);
        if !(input.normal_force > 0.0 && a > 0.0 && b > 0.0) {
            return (TangentialForces::default(), PolachInfo::default());
        }
        let perimeter = shape.perimeter_per_long_axis * a.max(b);
        self.forces_impl(input, kalker, shape.spin_factor, perimeter)
    }

    /// Polach's law with the spin correction `ks` and the patch perimeter
    /// (m) given; `input` has positive Q, a, b.
    #[inline]
    fn forces_impl(
        &self,
        input: &PolachInput,
        kalker: &KalkerCoefficients,
        ks: f64,
        perimeter: f64,
    ) -> (TangentialForces, PolachInfo) {
        let q = input.normal_force;
        let (a, b) = (input.a, input.b);
        let Creepages {
            longitudinal: sx,
            lateral: sy,
            spin: phi,
        } = input.creepages;
        let syc = if (sy + phi * a).abs() > sy.abs() {
            sy + phi * a
        } else {
            sy
        };
        // sqrt(x^2 + y^2) rather than hypot: creepages are far from
        // over/underflow, and libm's hypot is several times slower.
        let sc = (sx * sx + syc * syc).sqrt();
        let slip_speed = input.speed.abs() * sc;
        let mu = self.params.friction(slip_speed);
        let mut info = PolachInfo {
            friction: mu,
            total_creepage: sc,
            slip_speed,
            ..PolachInfo::default()
        };
        if sc == 0.0 || !sc.is_finite() {
            return (TangentialForces::default(), info);
        }
        let g = input.shear_modulus;
        let qmu = q * mu;

        // Translational part.
        let s = (sx * sx + sy * sy).sqrt();
        let cjj = if s > 0.0 {
            let (u, v) = (kalker.c11 * sx / s, kalker.c22 * sy / s);
            (u * u + v * v).sqrt()
        } else {
            0.0
        };
        let eps = g * PI * a * b * cjj * sc / (4.0 * qmu);
        let ka_eps = self.params.k_a * eps;
        let f =
            2.0 * qmu / PI * (ka_eps / (1.0 + ka_eps * ka_eps) + (self.params.k_s * eps).atan());

        // Lateral force from spin.
        let eps_m = 8.0 * g * b * (a * b).sqrt() * kalker.c23 * sc / (3.0 * ks * qmu);
        let e2 = eps_m * eps_m;
        let delta = (e2 - 1.0) / (e2 + 1.0);
        // delta^3/3 - delta^2/2 + 1/6 = (delta - 1)^2 (2 delta + 1) / 6 and
        // 1 - delta = 2 / (e2 + 1), 1 - delta^2 = 4 e2 / (e2 + 1)^2: no cancellation.
        let one_minus = 2.0 / (e2 + 1.0);
        let poly = one_minus * one_minus * (2.0 * delta + 1.0) / 6.0;
        let one_minus_d2 = 4.0 * e2 / ((e2 + 1.0) * (e2 + 1.0));
        let k_m = eps_m.abs() * poly - one_minus_d2 * one_minus_d2.sqrt() / 3.0;
        let f_ys = -(9.0 / 16.0) * a * qmu * k_m * ks * phi / sc;

        info.epsilon = eps;
        info.epsilon_spin = eps_m;

        // Spin moment: Kalker linear, saturated at the full-slip spin moment.
        let c2 = a * b;
        let c = c2.sqrt();
        let mz_lin = g * c2 * c * (kalker.c23 * sy - c * kalker.c33 * phi);
        let m_max = 3.0 / 32.0 * qmu * perimeter;
        let mz = if mz_lin == 0.0 {
            0.0
        } else {
            let e = 0.25 * PI * mz_lin.abs() / m_max;
            m_max * 2.0 / PI * (e / (1.0 + e * e) + e.atan()) * mz_lin.signum()
        };

        (
            TangentialForces {
                fx: -f * sx / sc,
                fy: -(f * sy / sc + f_ys),
                mz,
            },
            info,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-shape factors reproduce the per-call ones to rounding, for
    /// long, round and wide patches, with and without spin.
    #[test]
    fn shape_factors_match_per_call_evaluation() {
        let law = PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap();
        for (a, b) in [(6e-3, 4e-3), (5e-3, 5e-3), (2e-3, 9e-3), (8e-3, 0.5e-3)] {
            let k = KalkerCoefficients::interpolate(a / b, 0.28);
            let shape = PolachShape::new(a / b);
            for (sx, sy, phi) in [(1e-3, -2e-3, 0.0), (-3e-4, 1e-4, 0.4), (2e-2, 1e-2, -1.5)] {
                let input = PolachInput {
                    normal_force: 6e4,
                    a,
                    b,
                    creepages: Creepages {
                        longitudinal: sx,
                        lateral: sy,
                        spin: phi,
                    },
                    speed: 10.0,
                    shear_modulus: 8.1e10,
                    poisson_ratio: 0.28,
                };
                let (f1, i1) = law.forces_with_coefficients(&input, &k);
                let (f2, i2) = law.forces_with_shape(&input, &k, &shape);
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
                assert!(
                    close(f1.fx, f2.fx) && close(f1.fy, f2.fy) && close(f1.mz, f2.mz),
                    "a/b {}: {f1:?} vs {f2:?}",
                    a / b
                );
                assert!(close(i1.epsilon_spin, i2.epsilon_spin));
            }
        }
        // Circle: perimeter 2 pi a.
        let c = PolachShape::new(1.0);
        assert!((c.perimeter_per_long_axis - 2.0 * PI).abs() < 1e-13);
    }

    #[test]
    fn friction_law_limits() {
        let p = PolachParameters::DRY_2005;
        assert!((p.friction(0.0) - 0.55).abs() < 1e-15);
        assert!((p.friction(1e6) - 0.55 * 0.40).abs() < 1e-15);
        let w = 1.0 / p.friction_decay;
        let expect = 0.55 * (0.6 * (-1.0_f64).exp() + 0.4);
        assert!((p.friction(w) - expect).abs() < 1e-15);
        assert!(PolachParameters::constant_friction(0.3).validate().is_ok());
        // A = 1 skips the exponential: the value of the full formula, bit for bit.
        for (mu, b) in [(0.3, 0.0), (0.55, 0.6), (0.1234567, 3.0)] {
            let c = PolachParameters {
                friction_ratio: 1.0,
                friction_decay: b,
                ..PolachParameters::constant_friction(mu)
            };
            for w in [0.0, 1e-9, 0.37, 12.0, 1e6] {
                let full = c.mu0 * ((1.0 - 1.0) * (-b * w).exp() + 1.0);
                assert_eq!(c.friction(w).to_bits(), full.to_bits());
            }
        }
        let mut bad = p;
        bad.k_s = 0.0;
        assert!(PolachCreep::new(bad).is_err());
    }
}
