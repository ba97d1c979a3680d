//! Normal contact forces from the KEC generalised reactions (paper Eq. 11),
//! their split onto the tread and flange points inside a two-point zone
//! (Eq. 12), the moment error that split leaves (Fig. 19), and a consistent
//! variant of the split ([`TwoPointSplit::Reaction`]).
//!
//! Sign conventions: `q_z` is the vertical generalised reaction force on the
//! wheelset (N, track frame z up; about +m g at rest), `q_roll` the
//! generalised reaction torque about the wheelset's longitudinal axis (N m,
//! same sense as the roll angle). Normal forces are compressive-positive and
//! act on the wheel along the rail normal (rail into wheel).
//!
//! **Moment error** (our definition of the Fig. 19 quantity): the roll torque
//! about the wheelset centre of the forces actually applied (the split tread
//! and flange forces, and the single-point forces) minus the reaction torque
//! `q_roll` that enters the equations of motion, relative to `|q_roll|`.
//! The Eq. 12 split keeps the force vector exactly but moves its line of
//! action; the error is zero when the fictitious point coincides with the
//! tread or flange point or lies on the line through the intersection of
//! their normals.
//!
//! **Lateral error**: the lateral (track y) sum of the applied real-point
//! normal forces minus the constraint's lateral reaction `-C_y^T lambda`.
//! Outside the regularised zones and the kink rounding windows it vanishes
//! (both are normal to the allowed motion and agree in z and roll); in a
//! forbidden zone Eq. 11 writes the force along the fictitious normal, which
//! keeps z and roll but not y (R = 100 m wheelset: 5.4 kN against 1.1 kN).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use wheel_rail::zone::ContactClass;

use crate::constraint::{KecState, KecWheelset};
use crate::profile::{RealContact, RealPoint};
use crate::table::ContactPointSample;
use crate::{KecError, Side};

fn cross(u: &Vector2<f64>, n: &Vector2<f64>) -> f64 {
    u.x * n.y - u.y * n.x
}

/// Cramer's rule with a relative singularity test |det| <= 1e-12 scale.
fn solve2(
    a: &Matrix2<f64>,
    b: &Vector2<f64>,
    scale: f64,
    what: &'static str,
) -> Result<(f64, f64), KecError> {
    let det = a.determinant();
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return Err(KecError::Singular { what, det });
    }
    let x0 = (b[0] * a[(1, 1)] - a[(0, 1)] * b[1]) / det;
    let x1 = (a[(0, 0)] * b[1] - a[(1, 0)] * b[0]) / det;
    Ok((x0, x1))
}

fn rot(roll: f64, v: Vector2<f64>) -> Vector2<f64> {
    let (sn, cs) = roll.sin_cos();
    Vector2::new(cs * v.x - sn * v.y, sn * v.x + cs * v.y)
}

/// Paper Eq. 11: the normal forces (N) on the left and right wheels from the
/// vertical reaction `q_z` (N) and roll reaction `q_roll` (N m), given the
/// contact points (wheelset-intermediate frame) and the wheelset roll (rad).
pub fn normal_forces_from_reactions(
    q_z: f64,
    q_roll: f64,
    left: &RealPoint,
    right: &RealPoint,
    roll: f64,
) -> Result<(f64, f64), KecError> {
    let nl = rot(roll, left.normal);
    let nr = rot(roll, right.normal);
    let a = Matrix2::new(
        nl.y,
        nr.y,
        cross(&left.position, &left.normal),
        cross(&right.position, &right.normal),
    );
    // Scale: the torque row is ~ L times the force row.
    let scale = a.row(0).norm() * a.row(1).norm();
    solve2(&a, &Vector2::new(q_z, q_roll), scale, "Eq. 11")
}

/// Paper Eq. 12: splits the normal force `f_n` (N) along `n_r` into forces
/// along the tread normal `n_t` and the flange normal `n_f` with the same
/// vector sum. Returns (F^t, F^f), N.
pub fn split_two_point(
    f_n: f64,
    n_r: &Vector2<f64>,
    n_t: &Vector2<f64>,
    n_f: &Vector2<f64>,
) -> Result<(f64, f64), KecError> {
    let a = Matrix2::new(n_t.x, n_f.x, n_t.y, n_f.y);
    solve2(&a, &(n_r * f_n), n_t.norm() * n_f.norm(), "Eq. 12")
}

/// How the normal force of a wheel in a two-point zone is shared between its
/// tread and flange points (a `[contact] split` scenario field).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TwoPointSplit {
    /// The paper's: Eq. 11 at the fictitious point, split by Eq. 12 (keeps
    /// the vertical reaction and F^n's vector; leaves the Fig. 19 moment
    /// error and a lateral error, see the module docs).
    #[default]
    Paper,
    /// The smallest change (least squares over the point forces) of the
    /// paper's forces that makes the real-point normal forces reproduce the
    /// constraint's whole planar reaction: lateral, vertical and roll
    /// (`-C_q^T lambda` on y, z, roll). Used only when a wheel is in a
    /// two-point zone (3 or 4 point forces for 3 equations); in single-point
    /// contact the paper's Eq. 11 forces are kept (they reproduce z and roll
    /// exactly and y up to the kink rounding).
    Reaction,
}

/// The generalised planar reaction of a wheelset's KEC constraint,
/// `-C_q^T lambda` on y, z and roll (paper Eq. 13 sign convention).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetReaction {
    /// Lateral, track frame y (positive left), N.
    pub lateral: f64,
    /// Vertical, track frame z (positive up), N.
    pub vertical: f64,
    /// Roll torque about the wheelset's longitudinal axis, N m.
    pub roll: f64,
}

impl WheelsetReaction {
    /// From the four multipliers of Eq. 9 (rows C1..C4 of
    /// [`crate::constraint`]) at the state `x` with the profile points
    /// `f_left = f^lk(s^lk)`, `f_right = f^rk(s^rk)` (m).
    pub fn from_multipliers(
        lambda: &[f64; 4],
        x: &KecState,
        f_left: f64,
        f_right: f64,
        r0: f64,
        lateral_datum: f64,
    ) -> Self {
        let l = lateral_datum;
        Self {
            lateral: -(lambda[0] + lambda[2]),
            vertical: -(lambda[1] + lambda[3]),
            roll: -(lambda[0] * (r0 + f_left)
                + lambda[1] * (l + x.s_left)
                + lambda[2] * (r0 + f_right)
                + lambda[3] * (x.s_right - l)),
        }
    }
}

/// The normal forces on one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelNormalForces {
    /// Which wheel.
    pub side: Side,
    /// Resultant normal force F^n of Eq. 11, N.
    pub resultant: f64,
    /// Tread force F^t (equal to F^n outside a two-point zone on the tread side), N.
    pub tread: f64,
    /// Flange force F^f (0 outside a two-point zone, unless the point is on a flange branch), N.
    pub flange: f64,
    /// The point where F^n acts (real or fictitious).
    pub resultant_point: RealPoint,
    /// Where F^t acts.
    pub tread_point: RealPoint,
    /// Where F^f acts (equal to `tread_point` in single-point contact).
    pub flange_point: RealPoint,
    /// Whether the contact is in a forbidden zone (two-point).
    pub two_point: bool,
}

impl WheelNormalForces {
    /// No force on `side`, all points at the origin with a vertical normal
    /// (a value to be overwritten).
    fn empty(side: Side) -> Self {
        let p = RealPoint {
            y: 0.0,
            contact: ContactPointSample {
                wheel_y: 0.0,
                rail_y: 0.0,
                normal: Vector2::new(0.0, 1.0),
                position: Vector2::zeros(),
                rolling_radius: 0.0,
                wheel_curvature: 0.0,
                rail_curvature: 0.0,
            },
        };
        Self {
            side,
            resultant: 0.0,
            tread: 0.0,
            flange: 0.0,
            resultant_point: p,
            tread_point: p,
            flange_point: p,
            two_point: false,
        }
    }

    /// Roll torque of the applied (split) forces about the wheelset centre, N m.
    pub fn applied_torque(&self) -> f64 {
        self.tread * cross(&self.tread_point.position, &self.tread_point.normal)
            + self.flange * cross(&self.flange_point.position, &self.flange_point.normal)
    }

    /// Roll torque of the resultant F^n at its point, N m.
    pub fn resultant_torque(&self) -> f64 {
        self.resultant * cross(&self.resultant_point.position, &self.resultant_point.normal)
    }

    /// The applied forces (F^t, F^f of Eq. 12, or F^n in single-point
    /// contact) classed by their point's contact angle from the vertical:
    /// `(tread, flange)` with tread below 15 deg and
    /// flange from it (root and flank), N. Eq. 12 names its points by the
    /// side of the jump (tread side, flange side); a jump on the tread (the
    /// 0.23 mm one of S1002/UIC60) has both on the tread, and a single point
    /// on the flange root is flange contact.
    pub fn tread_flange_by_angle(&self) -> (f64, f64) {
        let mut out = (0.0, 0.0);
        let points: &[(f64, &RealPoint)] = if self.two_point {
            &[
                (self.tread, &self.tread_point),
                (self.flange, &self.flange_point),
            ]
        } else {
            &[(self.resultant, &self.resultant_point)]
        };
        for &(f, p) in points {
            if ContactClass::of(p.contact_angle()) == ContactClass::Tread {
                out.0 += f;
            } else {
                out.1 += f;
            }
        }
        out
    }

    /// Vector sum of the applied forces (wheelset-intermediate frame), N.
    pub fn applied_force(&self) -> Vector2<f64> {
        self.tread_point.normal * self.tread + self.flange_point.normal * self.flange
    }
}

/// Normal forces of a wheelset and the Fig. 19 moment error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KecNormalForces {
    /// Left wheel.
    pub left: WheelNormalForces,
    /// Right wheel.
    pub right: WheelNormalForces,
    /// Reaction roll torque q_roll (enters the equations of motion), N m.
    pub reaction_torque: f64,
    /// Roll torque of the applied split forces, N m.
    pub applied_torque: f64,
    /// Lateral reaction of the constraint (track y), N (NaN when not given).
    pub reaction_lateral: f64,
    /// Lateral (track y) sum of the applied real-point normal forces, N.
    pub applied_lateral: f64,
}

impl KecNormalForces {
    /// No forces (a value to be overwritten by the `*_into` evaluations,
    /// e.g. [`KecWheelset::normal_forces_on_rails_into`]).
    pub fn empty() -> Self {
        Self {
            left: WheelNormalForces::empty(Side::Left),
            right: WheelNormalForces::empty(Side::Right),
            reaction_torque: 0.0,
            applied_torque: 0.0,
            reaction_lateral: f64::NAN,
            applied_lateral: 0.0,
        }
    }

    /// (applied - reaction) / |reaction| torque, dimensionless (x 100 for %).
    pub fn moment_error(&self) -> f64 {
        (self.applied_torque - self.reaction_torque) / self.reaction_torque.abs()
    }

    /// Applied minus reaction lateral force (see the module docs), N.
    pub fn lateral_error(&self) -> f64 {
        self.applied_lateral - self.reaction_lateral
    }
}

/// Track-frame lateral component of a wheel's applied normal forces, N.
fn applied_lateral(w: &WheelNormalForces, roll: f64) -> f64 {
    rot(roll, w.tread_point.normal).x * w.tread + rot(roll, w.flange_point.normal).x * w.flange
}

/// The generalised direction (y, z, roll / r0) of a unit normal force at `p`.
fn column(p: &RealPoint, roll: f64, r0: f64) -> Vector3<f64> {
    let n = rot(roll, p.normal);
    Vector3::new(n.x, n.y, cross(&p.position, &p.normal) / r0)
}

/// [`TwoPointSplit::Reaction`]: corrects the point forces of `left`, `right`
/// (paper values on entry) by the least-squares-smallest change that makes
/// them reproduce `r`. No allocation.
fn reaction_split(
    left: &mut WheelNormalForces,
    right: &mut WheelNormalForces,
    r: &WheelsetReaction,
    roll: f64,
    r0: f64,
) -> Result<(), KecError> {
    // Up to four unknowns: left tread, left flange, right tread, right flange.
    let mut cols = [Vector3::zeros(); 4];
    let mut f = [0.0; 4];
    let mut used = [false; 4];
    for (k, w) in [&*left, &*right].into_iter().enumerate() {
        cols[2 * k] = column(&w.tread_point, roll, r0);
        f[2 * k] = w.tread;
        used[2 * k] = true;
        if w.two_point {
            cols[2 * k + 1] = column(&w.flange_point, roll, r0);
            f[2 * k + 1] = w.flange;
            used[2 * k + 1] = true;
        }
    }
    let target = Vector3::new(r.lateral, r.vertical, r.roll / r0);
    let mut e = target;
    let mut aat = Matrix3::zeros();
    for i in 0..4 {
        if used[i] {
            e -= cols[i] * f[i];
            aat += cols[i] * cols[i].transpose();
        }
    }
    let scale = target.norm().max(1.0);
    let w = aat.lu().solve(&e).ok_or(KecError::Singular {
        what: "two-point reaction split",
        det: aat.determinant(),
    })?;
    if !(w.iter().all(|v| v.is_finite()) && (aat * w - e).norm() <= 1e-9 * scale) {
        return Err(KecError::Singular {
            what: "two-point reaction split",
            det: aat.determinant(),
        });
    }
    for i in 0..4 {
        if used[i] {
            f[i] += cols[i].dot(&w);
        }
    }
    left.tread = f[0];
    right.tread = f[2];
    if left.two_point {
        left.flange = f[1];
    }
    if right.two_point {
        right.flange = f[3];
    }
    Ok(())
}

#[cfg(test)]
fn wheel_forces(
    side: Side,
    f_n: f64,
    contact: &RealContact,
) -> Result<WheelNormalForces, KecError> {
    let mut w = WheelNormalForces::empty(side);
    wheel_forces_into(side, f_n, contact, &mut w)?;
    Ok(w)
}

/// [`wheel_forces`] written into `w` (the RHS path: no move of the struct
/// out of a `Result`).
fn wheel_forces_into(
    side: Side,
    f_n: f64,
    contact: &RealContact,
    w: &mut WheelNormalForces,
) -> Result<(), KecError> {
    match contact {
        RealContact::Single(p) => {
            w.side = side;
            w.resultant = f_n;
            w.tread = f_n;
            w.flange = 0.0;
            w.resultant_point = *p;
            w.tread_point = *p;
            w.flange_point = *p;
            w.two_point = false;
        }
        RealContact::TwoPoint {
            fictitious,
            tread,
            flange,
            ..
        } => {
            let (ft, ff) = split_two_point(f_n, &fictitious.normal, &tread.normal, &flange.normal)?;
            w.side = side;
            w.resultant = f_n;
            w.tread = ft;
            w.flange = ff;
            w.resultant_point = *fictitious;
            w.tread_point = *tread;
            w.flange_point = *flange;
            w.two_point = true;
        }
    }
    Ok(())
}

impl KecWheelset {
    /// Sect. 4.1 and 5.2 for a solved state: Eq. 10 lookup (regularised),
    /// Eq. 11 for F^ln, F^rn, Eq. 12 in two-point zones, and the moment error.
    pub fn normal_forces(
        &self,
        x: &KecState,
        q_z: f64,
        q_roll: f64,
    ) -> Result<KecNormalForces, KecError> {
        let mut nf = KecNormalForces::empty();
        self.normal_forces_into(x, q_z, q_roll, &mut nf)?;
        Ok(nf)
    }

    /// [`Self::normal_forces`] written into `nf` (no move of the struct out
    /// of a `Result`; all fields are overwritten, `reaction_lateral` with
    /// NaN).
    pub fn normal_forces_into(
        &self,
        x: &KecState,
        q_z: f64,
        q_roll: f64,
        nf: &mut KecNormalForces,
    ) -> Result<(), KecError> {
        let cl = self.left().real_contact(x.s_left);
        let cr = self.right().real_contact(x.s_right);
        let (fl, fr) = normal_forces_from_reactions(
            q_z,
            q_roll,
            cl.resultant_point(),
            cr.resultant_point(),
            x.roll,
        )?;
        wheel_forces_into(Side::Left, fl, &cl, &mut nf.left)?;
        wheel_forces_into(Side::Right, fr, &cr, &mut nf.right)?;
        nf.reaction_torque = q_roll;
        nf.applied_torque = nf.left.applied_torque() + nf.right.applied_torque();
        nf.reaction_lateral = f64::NAN;
        nf.applied_lateral = applied_lateral(&nf.left, x.roll) + applied_lateral(&nf.right, x.roll);
        Ok(())
    }

    /// [`Self::normal_forces`] from the constraint's whole planar reaction
    /// `r`, with the two-point split `split`: [`TwoPointSplit::Paper`] gives
    /// exactly [`Self::normal_forces`] (with the lateral reaction recorded),
    /// [`TwoPointSplit::Reaction`] corrects the tread and flange forces so that
    /// they reproduce `r` in y, z and roll whenever a wheel is in a two-point
    /// zone. `resultant` stays the Eq. 11 F^n in both. No allocation.
    pub fn normal_forces_split(
        &self,
        x: &KecState,
        r: &WheelsetReaction,
        split: TwoPointSplit,
    ) -> Result<KecNormalForces, KecError> {
        let mut nf = KecNormalForces::empty();
        self.normal_forces_split_into(x, r, split, &mut nf)?;
        Ok(nf)
    }

    /// [`Self::normal_forces_split`] written into `nf`.
    #[inline]
    pub fn normal_forces_split_into(
        &self,
        x: &KecState,
        r: &WheelsetReaction,
        split: TwoPointSplit,
        nf: &mut KecNormalForces,
    ) -> Result<(), KecError> {
        self.normal_forces_into(x, r.vertical, r.roll, nf)?;
        nf.reaction_lateral = r.lateral;
        if split == TwoPointSplit::Reaction && (nf.left.two_point || nf.right.two_point) {
            reaction_split(&mut nf.left, &mut nf.right, r, x.roll, self.r0())?;
            nf.applied_torque = nf.left.applied_torque() + nf.right.applied_torque();
            nf.applied_lateral =
                applied_lateral(&nf.left, x.roll) + applied_lateral(&nf.right, x.roll);
        }
        Ok(())
    }
}

impl KecWheelset {
    /// [`Self::normal_forces_split`] with a wheel off its rail
    /// (`on_rail[0]` left, `[1]` right; issue 17: released KEC rows). A
    /// lifted wheel carries no force (its points are where it would touch,
    /// for outputs). A wheel alone on its rail takes the whole reaction's
    /// vertical component `r.vertical` at its Eq. 10 point along the real
    /// normal (the vertical row of Eq. 11 with one unknown; the roll row
    /// cannot also hold with one force), split by Eq. 12 in a two-point
    /// zone whatever `split` says. With both wheels on their rails this is
    /// exactly [`Self::normal_forces_split`]. No allocation.
    pub fn normal_forces_on_rails(
        &self,
        x: &KecState,
        r: &WheelsetReaction,
        split: TwoPointSplit,
        on_rail: [bool; 2],
    ) -> Result<KecNormalForces, KecError> {
        let mut nf = KecNormalForces::empty();
        self.normal_forces_on_rails_into(x, r, split, on_rail, &mut nf)?;
        Ok(nf)
    }

    /// [`Self::normal_forces_on_rails`] written into `nf` (the creep force's
    /// RHS path: no move of the struct out of a `Result`).
    #[inline]
    pub fn normal_forces_on_rails_into(
        &self,
        x: &KecState,
        r: &WheelsetReaction,
        split: TwoPointSplit,
        on_rail: [bool; 2],
        nf: &mut KecNormalForces,
    ) -> Result<(), KecError> {
        if on_rail == [true, true] {
            return self.normal_forces_split_into(x, r, split, nf);
        }
        let cl = self.left().real_contact(x.s_left);
        let cr = self.right().real_contact(x.s_right);
        let on_force = |c: &RealContact| {
            let n = rot(x.roll, c.resultant_point().normal);
            if n.y.abs() > 1e-9 {
                r.vertical / n.y
            } else {
                0.0
            }
        };
        let fl = if on_rail[0] { on_force(&cl) } else { 0.0 };
        let fr = if on_rail[1] { on_force(&cr) } else { 0.0 };
        wheel_forces_into(Side::Left, fl, &cl, &mut nf.left)?;
        wheel_forces_into(Side::Right, fr, &cr, &mut nf.right)?;
        nf.reaction_torque = r.roll;
        nf.applied_torque = nf.left.applied_torque() + nf.right.applied_torque();
        nf.reaction_lateral = r.lateral;
        nf.applied_lateral = applied_lateral(&nf.left, x.roll) + applied_lateral(&nf.right, x.roll);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Forces with the tread-side point's normal at `a_t` and the flange-side
    /// point's at `a_f` from the vertical (degrees, leaning to +y).
    fn wheel(two_point: bool, a_t: f64, a_f: f64) -> WheelNormalForces {
        let mut w = WheelNormalForces::empty(Side::Right);
        let n = |deg: f64| Vector2::new(deg.to_radians().sin(), deg.to_radians().cos());
        w.two_point = two_point;
        w.resultant = 10.0;
        (w.tread, w.flange) = if two_point { (7.0, 3.0) } else { (10.0, 0.0) };
        w.tread_point.normal = n(a_t);
        w.flange_point.normal = n(a_f);
        w.resultant_point.normal = n(if two_point { 0.5 * (a_t + a_f) } else { a_t });
        w
    }

    #[test]
    fn points_are_classed_by_contact_angle() {
        // The 0.23 mm tread jump: both Eq. 12 points on the tread.
        assert_eq!(wheel(true, 1.5, 3.0).tread_flange_by_angle(), (10.0, 0.0));
        // Tread and root: Eq. 12's names agree with the classes.
        assert_eq!(wheel(true, 8.0, 35.0).tread_flange_by_angle(), (7.0, 3.0));
        // Root and flank (both sides of the root jump on the flange).
        assert_eq!(wheel(true, 20.0, 70.0).tread_flange_by_angle(), (0.0, 10.0));
        // One point: tread below 15 deg, flange from it, on either side.
        assert_eq!(
            wheel(false, 14.9, 14.9).tread_flange_by_angle(),
            (10.0, 0.0)
        );
        assert_eq!(
            wheel(false, -40.0, -40.0).tread_flange_by_angle(),
            (0.0, 10.0)
        );
    }

    fn unit(angle: f64) -> Vector2<f64> {
        Vector2::new(angle.sin(), angle.cos())
    }

    fn with_normal(mut p: RealPoint, angle: f64) -> RealPoint {
        p.normal = unit(angle);
        p
    }

    fn point(y: f64, z: f64, angle: f64) -> RealPoint {
        RealPoint {
            y: 0.0,
            contact: ContactPointSample {
                wheel_y: y,
                rail_y: 0.0,
                normal: unit(angle),
                position: Vector2::new(y, z),
                rolling_radius: 0.46,
                wheel_curvature: 0.0,
                rail_curvature: 1.0 / 0.3,
            },
        }
    }

    proptest! {
        #[test]
        fn eq12_split_reproduces_the_force_vector(
            f_n in 1.0f64..1e5,
            at in -0.3f64..0.3,
            af in 0.5f64..1.3,
            t in 0.0f64..1.0,
        ) {
            let n_t = unit(at);
            let n_f = unit(af);
            let n_r = unit(at + t * (af - at));
            let (ft, ff) = split_two_point(f_n, &n_r, &n_t, &n_f).unwrap();
            let sum = n_t * ft + n_f * ff;
            prop_assert!((sum - n_r * f_n).norm() <= 1e-12 * f_n);
            // A normal between the two gives two compressive forces.
            prop_assert!(ft >= -1e-9 * f_n && ff >= -1e-9 * f_n);
        }

        #[test]
        fn eq11_recovers_the_applied_normal_forces(
            fl in 0.0f64..1e5,
            fr in 0.0f64..1e5,
            al in -1.2f64..0.2,
            ar in -0.2f64..1.2,
            roll in -0.01f64..0.01,
        ) {
            let l = point(0.75, -0.46, al);
            let r = point(-0.75, -0.46, ar);
            let q_z = fl * super::rot(roll, l.normal).y + fr * super::rot(roll, r.normal).y;
            let q_roll = fl * cross(&l.position, &l.normal) + fr * cross(&r.position, &r.normal);
            let (gl, gr) = normal_forces_from_reactions(q_z, q_roll, &l, &r, roll).unwrap();
            prop_assert!((gl - fl).abs() <= 1e-8 * (fl + fr + 1.0));
            prop_assert!((gr - fr).abs() <= 1e-8 * (fl + fr + 1.0));
        }
    }

    #[test]
    fn centred_wheelset_shares_the_weight_equally() {
        // Vertical normals, symmetric points: F = W / 2 on each wheel, no torque.
        let w = 1109.0 * 9.81;
        let l = point(0.75, -0.46, 0.0);
        let r = point(-0.75, -0.46, 0.0);
        let (fl, fr) = normal_forces_from_reactions(w, 0.0, &l, &r, 0.0).unwrap();
        assert!((fl - w / 2.0).abs() < 1e-9 && (fr - w / 2.0).abs() < 1e-9);
    }

    #[test]
    fn moment_error_vanishes_when_the_points_coincide() {
        let p = point(-0.75, -0.46, 0.3);
        let c = RealContact::TwoPoint {
            fictitious: p,
            tread: p,
            flange: with_normal(p, 1.0),
            jump: 0,
        };
        // Fictitious point at the tread point with the tread normal: all on the tread.
        let w = wheel_forces(Side::Right, 5000.0, &c).unwrap();
        assert!((w.tread - 5000.0).abs() < 1e-9 && w.flange.abs() < 1e-9);
        assert!((w.applied_torque() - w.resultant_torque()).abs() < 1e-9);
        // Tread, flange and fictitious at one position: torque kept for any normal.
        let q = RealContact::TwoPoint {
            fictitious: with_normal(p, 0.6),
            tread: p,
            flange: with_normal(p, 1.0),
            jump: 0,
        };
        let w = wheel_forces(Side::Right, 5000.0, &q).unwrap();
        assert!((w.applied_torque() - w.resultant_torque()).abs() < 1e-9 * 5000.0);
        assert!((w.applied_force() - unit(0.6) * 5000.0).norm() < 1e-9);
    }

    #[test]
    fn parallel_normals_are_a_singular_split() {
        let n = unit(0.2);
        assert!(matches!(
            split_two_point(1.0, &n, &n, &n),
            Err(KecError::Singular { .. })
        ));
    }
}
