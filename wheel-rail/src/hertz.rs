//! Hertz theory of non-conformal elastic contact: the contact ellipse, the
//! maximum pressure and the approach of two bodies pressed together, from the
//! principal relative curvatures at the contact point.
//!
//! # Axes and sign conventions
//!
//! * Patch axes: `x` is the rolling (longitudinal) direction, `y` the lateral
//!   direction in the tangent plane, the normal points out of the rail into the
//!   wheel. The semi-axis **`a` is always along `x`** (rolling direction) and
//!   **`b` along `y`**, whichever is longer.
//! * Curvatures are in 1/m and **positive for a convex surface** (centre of
//!   curvature inside the body). A wheel is convex in the rolling direction
//!   (`cos(contact angle) / rolling radius`, see [`wheel_longitudinal_curvature`]);
//!   a tread that is hollow in the cross-section has a negative lateral
//!   curvature; a crowned rail head has a positive lateral curvature; a tangent
//!   rail has zero longitudinal curvature.
//! * The gap between the undeformed surfaces near the contact point is
//!   `h = A x^2 + B y^2` with `A = (k_wx + k_rx)/2`, `B = (k_wy + k_ry)/2`
//!   (principal directions of both bodies aligned with the patch axes, which is
//!   the wheel-rail case without yaw). Hertz theory needs `A > 0` and `B > 0`.
//!
//! # Method
//!
//! The ellipse ratio `g = b/a` (or `a/b`) solves Hertz's transcendental
//! relation (Johnson 1985, Eqs. 4.39-4.40 in the form of Sect. 4.2):
//!
//! ```text
//! B/A = [(1/g^2) E(e) - K(e)] / [K(e) - E(e)],   e^2 = 1 - g^2   (a > b case)
//! ```
//!
//! with the complete elliptic integrals `K`, `E` computed by the arithmetic-
//! geometric mean (AGM), which avoids the cancellation in `K - E` near the
//! circle. The root is found by a bracketed Illinois iteration in `ln g`.
//! Then, with the contact modulus `1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2`:
//!
//! ```text
//! a_long^3 = 3 N E(e) / (2 pi E* (A+B) g^2),  b_short = g a_long,
//! p0 = 3 N / (2 pi a b),  delta = p0 b_short K(e) / E*.
//! ```
//!
//! The classical coefficients of Hertz's tables are `m^3 = 2E/(pi g^2)`,
//! `n = g m`, `r = 2K/(pi m)`, with `a_long = m L`, `b_short = n L`,
//! `delta = r (A+B) L^2`, `L = [3N/(4 E* (A+B))]^(1/3)`; for two bodies of the
//! same material `3N/(4E*) = 3N(1-nu^2)/(2E)` (Timoshenko and Goodier).
//!
//! # References
//!
//! * H. Hertz, Über die Berührung fester elastischer Körper, J. reine angew. Math. 92 (1882) 156-171.
//! * K. L. Johnson, Contact Mechanics, Cambridge University Press, 1985, Sect. 4.2.
//! * S. P. Timoshenko, J. N. Goodier, Theory of Elasticity, 3rd ed., McGraw-Hill 1970, Sect. 140 (table of m, n).
//! * M. Abramowitz, I. A. Stegun, Handbook of Mathematical Functions, 1964, 17.6 (AGM).

use crate::error::WheelRailError;
use std::f64::consts::{FRAC_PI_2, PI};

/// Isotropic linear-elastic material of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticMaterial {
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio, dimensionless, in [0, 0.5).
    pub poisson_ratio: f64,
}

impl ElasticMaterial {
    /// Wheel and rail steel as used by default in railkec: E = 210 GPa,
    /// nu = 0.28, hence G = 82.03 GPa, which matches the Manchester contact
    /// benchmark's G = 82 GPa, nu = 0.28 to 0.04 % (see docs/assumptions.md).
    pub const STEEL: Self = Self {
        youngs_modulus: 210.0e9,
        poisson_ratio: 0.28,
    };

    /// A material from Young's modulus (Pa) and Poisson's ratio, checked.
    pub fn new(youngs_modulus: f64, poisson_ratio: f64) -> Result<Self, WheelRailError> {
        if !(youngs_modulus.is_finite() && youngs_modulus > 0.0) {
            return Err(WheelRailError::InvalidInput {
                field: "youngs_modulus".into(),
                message: format!("expected a positive modulus in Pa, found {youngs_modulus}"),
            });
        }
        check_poisson(poisson_ratio)?;
        Ok(Self {
            youngs_modulus,
            poisson_ratio,
        })
    }

    /// A material from the shear modulus G (Pa) and Poisson's ratio:
    /// E = 2 G (1 + nu).
    pub fn from_shear_modulus(
        shear_modulus: f64,
        poisson_ratio: f64,
    ) -> Result<Self, WheelRailError> {
        if !(shear_modulus.is_finite() && shear_modulus > 0.0) {
            return Err(WheelRailError::InvalidInput {
                field: "shear_modulus".into(),
                message: format!("expected a positive modulus in Pa, found {shear_modulus}"),
            });
        }
        check_poisson(poisson_ratio)?;
        Self::new(2.0 * shear_modulus * (1.0 + poisson_ratio), poisson_ratio)
    }

    /// Shear modulus G = E / (2 (1 + nu)), Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
}

impl Default for ElasticMaterial {
    fn default() -> Self {
        Self::STEEL
    }
}

pub(crate) fn check_poisson(nu: f64) -> Result<(), WheelRailError> {
    if !(nu.is_finite() && (0.0..0.5).contains(&nu)) {
        return Err(WheelRailError::InvalidInput {
            field: "poisson_ratio".into(),
            message: format!("expected 0 <= nu < 0.5, found {nu}"),
        });
    }
    Ok(())
}

/// Hertz contact modulus E* with `1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2`, Pa
/// (Johnson 1985, Eq. 4.22). For two equal steels E* = E / (2 (1 - nu^2)).
pub fn contact_modulus(body1: &ElasticMaterial, body2: &ElasticMaterial) -> f64 {
    let c1 = (1.0 - body1.poisson_ratio * body1.poisson_ratio) / body1.youngs_modulus;
    let c2 = (1.0 - body2.poisson_ratio * body2.poisson_ratio) / body2.youngs_modulus;
    1.0 / (c1 + c2)
}

/// Combined shear modulus and Poisson's ratio used by Kalker's creep theory
/// for two bodies: `2/G = 1/G1 + 1/G2`, `nu = G (nu1/G1 + nu2/G2) / 2`
/// (Kalker 1990, Sect. 1.5). Returns `(G in Pa, nu)`.
pub fn combined_creep_material(body1: &ElasticMaterial, body2: &ElasticMaterial) -> (f64, f64) {
    let g1 = body1.shear_modulus();
    let g2 = body2.shear_modulus();
    let g = 2.0 / (1.0 / g1 + 1.0 / g2);
    let nu = 0.5 * g * (body1.poisson_ratio / g1 + body2.poisson_ratio / g2);
    (g, nu)
}

/// Longitudinal principal curvature of a wheel (a body of revolution) at a
/// contact point, 1/m: `cos(gamma) / r` by Meusnier's theorem, where `r` is
/// the rolling radius (distance from the axle, m) and `gamma` the contact
/// angle (rad) between the contact normal and the plane through the axle.
/// For tread contact `gamma` is small and this is close to `1/r`.
pub fn wheel_longitudinal_curvature(rolling_radius: f64, contact_angle: f64) -> f64 {
    contact_angle.cos() / rolling_radius
}

/// Principal curvatures of wheel and rail at a contact point, patch axes,
/// 1/m, convex positive (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalCurvatures {
    /// Wheel curvature in the rolling direction x, 1/m (about `cos(gamma)/r`).
    pub wheel_longitudinal: f64,
    /// Wheel profile curvature in the lateral direction y, 1/m
    /// (negative where the tread is hollow).
    pub wheel_lateral: f64,
    /// Rail curvature in the rolling direction x, 1/m (0 on tangent track;
    /// about 1/R_curve in a curve, normally negligible).
    pub rail_longitudinal: f64,
    /// Rail profile curvature in the lateral direction y, 1/m
    /// (positive for a crowned head).
    pub rail_lateral: f64,
}

impl PrincipalCurvatures {
    /// Hertz's relative-curvature coefficients `(A, B)`, 1/m, of the gap
    /// `h = A x^2 + B y^2`.
    pub fn relative(&self) -> (f64, f64) {
        (
            0.5 * (self.wheel_longitudinal + self.rail_longitudinal),
            0.5 * (self.wheel_lateral + self.rail_lateral),
        )
    }

    /// These curvatures with Hertz's lateral relative curvature
    /// `B = (wheel_lateral + rail_lateral) / 2` raised to at least `min_b`
    /// (1/m) through the rail's lateral curvature (the floor of
    /// [`crate::creep::CreepSettings::min_relative_lateral_curvature`]).
    pub fn with_lateral_floor(mut self, min_b: f64) -> Self {
        if 0.5 * (self.wheel_lateral + self.rail_lateral) < min_b {
            self.rail_lateral = 2.0 * min_b - self.wheel_lateral;
        }
        self
    }
}

/// Complete elliptic integrals of the first and second kind, `(K(k), E(k))`,
/// in terms of the modulus `k` (0 <= k < 1), by the AGM.
///
/// Returns NaN for `k` outside [0, 1); `K(1)` is infinite and `E(1) = 1`.
pub fn elliptic_ke(k: f64) -> (f64, f64) {
    if !(0.0..=1.0).contains(&k) {
        return (f64::NAN, f64::NAN);
    }
    if k == 1.0 {
        return (f64::INFINITY, 1.0);
    }
    let kp = ((1.0 - k) * (1.0 + k)).sqrt();
    let (kk, s) = agm_ks(kp, k * k);
    (kk, kk * (1.0 - s))
}

/// Complete elliptic integral of the first kind K(k), modulus `k`.
pub fn elliptic_k(k: f64) -> f64 {
    elliptic_ke(k).0
}

/// Complete elliptic integral of the second kind E(k), modulus `k`.
pub fn elliptic_e(k: f64) -> f64 {
    elliptic_ke(k).1
}

/// AGM of (1, kp) giving `K = pi / (2 AGM)` and `S = sum 2^(n-1) c_n^2` so that
/// `E = K (1 - S)` and `K - E = K S` without cancellation. `k2 = 1 - kp^2` is
/// passed separately for accuracy near the circle.
fn agm_ks(kp: f64, k2: f64) -> (f64, f64) {
    if kp == 0.0 {
        return (f64::INFINITY, 1.0);
    }
    let mut a = 1.0_f64;
    let mut b = kp;
    let mut s = 0.5 * k2;
    let mut pow = 0.5_f64;
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        pow *= 2.0;
        s += pow * c * c;
        a = an;
        b = bn;
        if c.abs() <= 1e-17 * a {
            break;
        }
    }
    (PI / (2.0 * a), s)
}

/// `B/A` as a function of the axis ratio `g = b_short / a_long` in (0, 1].
/// Also returns `(K, E)` at `e^2 = 1 - g^2`. The tests' independent form of
/// the relation [`solve_axis_ratio`] inverts.
#[cfg(test)]
fn curvature_ratio_of_axis_ratio(g: f64) -> (f64, f64, f64) {
    let e2 = (1.0 - g) * (1.0 + g);
    let (kk, s) = agm_ks(g, e2);
    if e2 == 0.0 {
        return (1.0, kk, kk);
    }
    // B/A = (E/g^2 - K) / (K - E) with E = K(1-S), K - E = K S:
    // = ((1 - S) - g^2) / (g^2 S) = (e^2 - S) / (g^2 S).
    ((e2 - s) / (g * g * s), kk, kk * (1.0 - s))
}

/// Solves Hertz's transcendental relation for the axis ratio
/// `g = b_short / a_long` in (0, 1] given `rho = B/A >= 1` (long axis across
/// the smaller curvature). Returns `(g, K, E)`.
fn solve_axis_ratio(rho: f64) -> (f64, f64, f64) {
    if rho <= 1.0 + 1e-15 {
        return (1.0, FRAC_PI_2, FRAC_PI_2);
    }
    let target = rho.ln();
    // f(u) = ln(B/A)(g = e^u) - ln(rho), decreasing in u = ln g <= 0, and its
    // derivative from K and E in closed form:
    // B/A = (e^2 - S) / (g^2 S) with E = K (1 - S), K - E = K S, e^2 = 1 - g^2;
    // dK/dg = -K (e^2 - S) / (e^2 g), dE/dg = g K S / e^2.
    // Returns f, df/du and K, E with their u-derivatives.
    let f_df = |u: f64| -> [f64; 6] {
        let g = u.exp();
        let e2 = (1.0 - g) * (1.0 + g);
        let (kk, s) = agm_ks(g, e2);
        if e2 == 0.0 {
            return [-target, f64::NEG_INFINITY, kk, kk, 0.0, 0.0];
        }
        let (g2, ee) = (g * g, kk * (1.0 - s));
        let num = kk * (e2 - s) / g2; // E/g^2 - K
        let den = kk * s; // K - E
        let dk = -kk * (e2 - s) / (e2 * g);
        let de = g * kk * s / e2;
        let dnum = de / g2 - 2.0 * ee / (g2 * g) - dk;
        let dden = dk - de;
        // d ln(num/den) / du = g (num'/num - den'/den).
        let dlog = g * (dnum / num - dden / den);
        [(num / den).ln() - target, dlog, kk, ee, g * dk, g * de]
    };
    // Safeguarded Newton in u from Hamrock and Brewe's fit
    // a/b ~ 1.0339 (B/A)^0.636 (within a few per cent): about 4 AGM
    // evaluations instead of the 10-12 of a bracketing method; bisection
    // whenever the Newton step leaves the bracket [lo, hi] (f(lo) > 0 > f(hi)).
    // Once a step is below 1e-7 the error left after it is of its square
    // (quadratic convergence, |f''/f'| of order 1 in u), so the last step is
    // taken without a new evaluation and K, E follow it to first order.
    let (mut lo, mut hi) = (f64::NEG_INFINITY, 0.0_f64);
    let mut u = -0.636 * target - 1.0339_f64.ln();
    for _ in 0..200 {
        let [f, df, kk, ee, dk, de] = f_df(u);
        if f == 0.0 {
            return (u.exp(), kk, ee);
        }
        if f > 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let step = -f / df;
        let next = u + step;
        if next > lo && next < hi && step.abs() < 1e-7 {
            return (next.exp(), kk + dk * step, ee + de * step);
        }
        u = if next > lo && next < hi {
            next
        } else if lo.is_finite() {
            0.5 * (lo + hi)
        } else {
            // No lower bracket yet: step down by 1 in ln g.
            u - 1.0
        };
    }
    let [_, _, kk, ee, _, _] = f_df(u);
    (u.exp(), kk, ee)
}

/// Classical Hertz coefficients `(m, n, r)` as functions of the auxiliary
/// angle `theta` (rad) with `cos(theta) = |B - A| / (A + B)`, 0 < theta <= pi/2.
/// `m` scales the long semi-axis, `n` the short one, `r` the approach
/// (module docs). theta = pi/2 is the circle (m = n = r = 1).
pub fn hertz_coefficients(theta: f64) -> Result<(f64, f64, f64), WheelRailError> {
    if !(theta > 0.0 && theta <= FRAC_PI_2 + 1e-12) {
        return Err(WheelRailError::InvalidInput {
            field: "theta".into(),
            message: format!("expected 0 < theta <= pi/2 rad, found {theta}"),
        });
    }
    let c = theta.cos().max(0.0);
    let rho = (1.0 + c) / (1.0 - c);
    let (g, kk, ee) = solve_axis_ratio(rho);
    let m = (2.0 * ee / (PI * g * g)).cbrt();
    Ok((m, g * m, 2.0 * kk / (PI * m)))
}

/// The load-independent part of a Hertz solution for one contact geometry:
/// ellipse shape and the coefficients that scale with the load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzGeometry {
    /// Relative curvature coefficient A along x (rolling), 1/m.
    pub a_coef: f64,
    /// Relative curvature coefficient B along y (lateral), 1/m.
    pub b_coef: f64,
    /// Axis ratio a/b (rolling over lateral semi-axis), dimensionless.
    pub a_over_b: f64,
    /// Eccentricity e = sqrt(1 - (short/long)^2), dimensionless.
    pub eccentricity: f64,
    /// Hertz coefficient m (long semi-axis), dimensionless.
    pub m: f64,
    /// Hertz coefficient n (short semi-axis), dimensionless.
    pub n: f64,
    /// Hertz coefficient r (approach), dimensionless.
    pub r: f64,
    /// Complete elliptic integral K(e).
    pub elliptic_k: f64,
    /// Complete elliptic integral E(e).
    pub elliptic_e: f64,
}

impl HertzGeometry {
    /// Solves the ellipse shape for the relative curvatures `A` (x) and `B`
    /// (y), 1/m. Both must be positive and finite, otherwise the contact is
    /// conformal or concave and not Hertzian
    /// ([`WheelRailError::NonHertzianCurvature`], recoverable).
    pub fn new(a_coef: f64, b_coef: f64) -> Result<Self, WheelRailError> {
        if !(a_coef.is_finite() && b_coef.is_finite() && a_coef > 0.0 && b_coef > 0.0) {
            return Err(WheelRailError::NonHertzianCurvature { a_coef, b_coef });
        }
        let (lo, hi) = if a_coef <= b_coef {
            (a_coef, b_coef)
        } else {
            (b_coef, a_coef)
        };
        let (g, kk, ee) = solve_axis_ratio(hi / lo);
        let m = (2.0 * ee / (PI * g * g)).cbrt();
        // Smaller curvature along x (A <= B) means the long axis is along x.
        let a_over_b = if a_coef <= b_coef { 1.0 / g } else { g };
        Ok(Self {
            a_coef,
            b_coef,
            a_over_b,
            eccentricity: ((1.0 - g) * (1.0 + g)).sqrt(),
            m,
            n: g * m,
            r: 2.0 * kk / (PI * m),
            elliptic_k: kk,
            elliptic_e: ee,
        })
    }

    /// From wheel and rail principal curvatures.
    pub fn from_curvatures(c: &PrincipalCurvatures) -> Result<Self, WheelRailError> {
        let (a, b) = c.relative();
        Self::new(a, b)
    }

    /// Hertz's length scale `L = [3 N / (4 E* (A+B))]^(1/3)`, m.
    #[inline]
    fn length_scale(&self, normal_force: f64, e_star: f64) -> f64 {
        (3.0 * normal_force / (4.0 * e_star * (self.a_coef + self.b_coef))).cbrt()
    }

    /// The loaded contact for normal force `normal_force` (N, >= 0) and
    /// contact modulus `e_star` (Pa, [`contact_modulus`]). Allocation-free.
    #[inline]
    pub fn contact(&self, normal_force: f64, e_star: f64) -> HertzContact {
        let n_pos = normal_force.max(0.0);
        let l = self.length_scale(n_pos, e_star);
        let long = self.m * l;
        let short = self.n * l;
        let (a, b) = if self.a_over_b >= 1.0 {
            (long, short)
        } else {
            (short, long)
        };
        let area = PI * a * b;
        let p0 = if area > 0.0 { 1.5 * n_pos / area } else { 0.0 };
        HertzContact {
            a,
            b,
            max_pressure: p0,
            approach: self.r * (self.a_coef + self.b_coef) * l * l,
            normal_force: n_pos,
        }
    }

    /// Hertz stiffness `K_h` of `N = K_h delta^(3/2)`, N/m^1.5:
    /// `K_h = (4 E*/3) / (r^(3/2) sqrt(A+B))` (for a sphere of radius R on a
    /// plane, `(4/3) E* sqrt(R)`).
    pub fn stiffness(&self, e_star: f64) -> f64 {
        (4.0 * e_star / 3.0) / (self.r.powf(1.5) * (self.a_coef + self.b_coef).sqrt())
    }

    /// Normal force for an approach `delta` (m; 0 for separation), N.
    pub fn normal_force_from_approach(&self, delta: f64, e_star: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            self.stiffness(e_star) * delta * delta.sqrt()
        }
    }

    /// The loaded contact for a given approach (m), i.e. the inverse of
    /// [`HertzGeometry::contact`] in the load.
    pub fn contact_from_approach(&self, delta: f64, e_star: f64) -> HertzContact {
        self.contact(self.normal_force_from_approach(delta, e_star), e_star)
    }
}

/// A loaded Hertz contact, patch axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzContact {
    /// Semi-axis in the rolling direction x, m.
    pub a: f64,
    /// Semi-axis in the lateral direction y (tangent plane), m.
    pub b: f64,
    /// Maximum contact pressure p0 = 3N / (2 pi a b), Pa.
    pub max_pressure: f64,
    /// Approach (mutual indentation) of distant points of the two bodies, m.
    pub approach: f64,
    /// Normal force, N.
    pub normal_force: f64,
}

impl HertzContact {
    /// Convenience: Hertz contact for wheel/rail curvatures, materials and a
    /// normal force (N).
    ///
    /// ```
    /// use wheel_rail::hertz::{ElasticMaterial, HertzContact, PrincipalCurvatures};
    /// // Wheel r = 0.46 m with a flat tread on a rail head crowned R = 0.3 m, 50 kN.
    /// let c = PrincipalCurvatures {
    ///     wheel_longitudinal: 1.0 / 0.46, wheel_lateral: 0.0,
    ///     rail_longitudinal: 0.0, rail_lateral: 1.0 / 0.3,
    /// };
    /// let steel = ElasticMaterial::STEEL;
    /// let h = HertzContact::solve(&c, &steel, &steel, 50e3).unwrap();
    /// assert!(h.a > h.b); // longer along the rolling direction
    /// assert!((h.max_pressure - 1.5 * 50e3 / (std::f64::consts::PI * h.a * h.b)).abs() < 1.0);
    /// ```
    pub fn solve(
        curvatures: &PrincipalCurvatures,
        wheel: &ElasticMaterial,
        rail: &ElasticMaterial,
        normal_force: f64,
    ) -> Result<Self, WheelRailError> {
        let geo = HertzGeometry::from_curvatures(curvatures)?;
        Ok(geo.contact(normal_force, contact_modulus(wheel, rail)))
    }

    /// a/b, dimensionless.
    pub fn a_over_b(&self) -> f64 {
        self.a / self.b
    }

    /// Perimeter of the contact ellipse, m (exact, via E(e)).
    pub fn perimeter(&self) -> f64 {
        ellipse_perimeter(self.a, self.b)
    }
}

/// Perimeter of an ellipse with semi-axes `a`, `b` (m): `4 a_long E(e)`.
pub fn ellipse_perimeter(a: f64, b: f64) -> f64 {
    let (long, short) = if a >= b { (a, b) } else { (b, a) };
    if long <= 0.0 {
        return 0.0;
    }
    let g = short / long;
    if g == 0.0 {
        return 4.0 * long;
    }
    let (kk, s) = agm_ks(g, (1.0 - g) * (1.0 + g));
    4.0 * long * kk * (1.0 - s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptic_integrals_known_values() {
        // Abramowitz & Stegun Table 17.1/17.2, k^2 = 1/2.
        let (k, e) = elliptic_ke(0.5_f64.sqrt());
        assert!((k - 1.854_074_677_301_372).abs() < 1e-14, "K = {k}");
        assert!((e - 1.350_643_881_047_675).abs() < 1e-14, "E = {e}");
        let (k0, e0) = elliptic_ke(0.0);
        assert!((k0 - FRAC_PI_2).abs() < 1e-15 && (e0 - FRAC_PI_2).abs() < 1e-15);
        assert!((elliptic_e(1.0) - 1.0).abs() < 1e-15);
        assert!(elliptic_k(1.0).is_infinite());
        assert!(elliptic_k(1.5).is_nan());
    }

    #[test]
    fn legendre_relation_holds() {
        // E K' + E' K - K K' = pi/2, an identity independent of the AGM.
        for &k in &[0.01_f64, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 0.9999] {
            let kp = (1.0 - k * k).sqrt();
            let (kk, ee) = elliptic_ke(k);
            let (kkp, eep) = elliptic_ke(kp);
            let lhs = ee * kkp + eep * kk - kk * kkp;
            assert!((lhs - FRAC_PI_2).abs() < 2e-14, "k={k}: {lhs}");
        }
    }

    #[test]
    fn elliptic_small_modulus_series() {
        // K = pi/2 (1 + k^2/4 + 9k^4/64 + ...), E = pi/2 (1 - k^2/4 - 3k^4/64 - ...)
        let k = 1e-3_f64;
        let k2 = k * k;
        let ks = FRAC_PI_2 * (1.0 + k2 / 4.0 + 9.0 * k2 * k2 / 64.0);
        let es = FRAC_PI_2 * (1.0 - k2 / 4.0 - 3.0 * k2 * k2 / 64.0);
        let (kk, ee) = elliptic_ke(k);
        assert!((kk - ks).abs() < 1e-15 && (ee - es).abs() < 1e-15);
    }

    #[test]
    fn axis_ratio_solution_satisfies_relation() {
        for &rho in &[1.0 + 1e-9, 1.01, 2.0, 10.0, 1e3, 1e6] {
            let (g, _, _) = solve_axis_ratio(rho);
            let back = curvature_ratio_of_axis_ratio(g).0;
            assert!(
                (back / rho - 1.0).abs() < 1e-12,
                "rho={rho} g={g} back={back}"
            );
        }
    }

    /// Against plain bisection of the relation (independent of the Newton
    /// derivative), over curvature ratios from near-circle to 1e6.
    #[test]
    fn axis_ratio_newton_matches_bisection() {
        for k in 0..=60 {
            let rho = 10f64.powf(k as f64 / 10.0) * (1.0 + 1e-6);
            let (mut lo, mut hi) = (-40.0_f64, 0.0_f64);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if curvature_ratio_of_axis_ratio(mid.exp()).0 > rho {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let g_ref = (0.5 * (lo + hi)).exp();
            let (g, kk, ee) = solve_axis_ratio(rho);
            assert!(
                (g / g_ref - 1.0).abs() < 1e-12,
                "rho {rho}: newton {g} bisection {g_ref}"
            );
            let (_, k_ref, e_ref) = curvature_ratio_of_axis_ratio(g);
            assert!((kk - k_ref).abs() < 1e-12 * k_ref && (ee - e_ref).abs() < 1e-12 * e_ref);
        }
    }

    #[test]
    fn combined_material_of_equal_bodies_is_the_body() {
        let s = ElasticMaterial::STEEL;
        let (g, nu) = combined_creep_material(&s, &s);
        assert!(
            (g / s.shear_modulus() - 1.0).abs() < 1e-15 && (nu - s.poisson_ratio).abs() < 1e-15
        );
        let es = contact_modulus(&s, &s);
        assert!((es - s.youngs_modulus / (2.0 * (1.0 - 0.28 * 0.28))).abs() < 1e-3);
    }

    #[test]
    fn ellipse_perimeter_limits() {
        assert!((ellipse_perimeter(1.0, 1.0) - 2.0 * PI).abs() < 1e-14);
        assert!((ellipse_perimeter(1.0, 0.0) - 4.0).abs() < 1e-12);
    }
}
