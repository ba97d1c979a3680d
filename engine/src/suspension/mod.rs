//! Suspension elements: the springs, dampers, stops, bars and links that
//! connect the bodies of a vehicle to each other or to the track.
//!
//! Every element is attached to its bodies through [`Attachment`]s: a point
//! fixed in an [`Anchor`] frame, which is a body's frame, a wheelset's
//! non-rotating axle-box frame (the body frame without its pitch, i.e. spin,
//! angle), or the track frame at a body's arc length (ground that travels
//! with the vehicle). A suspension attached to a wheelset must use the
//! axle box: the wheelset's own frame spins with the wheel, and a bushing
//! with different axial and shear values in that frame would alternate
//! between them twice per revolution (issue 16).
//!
//! The elements:
//!
//! * [`GeneralBushing`]: six-component linear bushing (stiffness and damping
//!   per translational and rotational axis, in a frame given by its axes),
//!   with free offset/rotation and preload; the original [`crate::Bushing`]
//!   (axial + shear) is a special case built on it.
//! * [`SeriesSpringDamper`]: a damper in series with a spring (Maxwell
//!   element, e.g. a yaw damper with its rubber end bushes): one internal
//!   state, integrated by the system with the body states.
//! * [`BumpStop`]: a clearance followed by a piecewise-linear
//!   force-deflection table ([`ForceTable`]) along one axis.
//! * [`AntiRollBar`]: torsional stiffness (and damping) about one axis
//!   between two bodies' frames.
//! * [`TractionLink`]: a rod with ball joints at both ends, an axial
//!   spring-damper between two points.
//!
//! Each element has a stored-energy function consistent with its force (the
//! tests check `F = -dV/dx` by finite differences through the system's
//! generalised forces) and non-positive damping power.
//!
//! # Rotations
//!
//! Rotational deflections are the rotation vector `theta = log(E1^T E2)` of
//! the end-2 element frame relative to the end-1 one; with the potential
//! `V(theta)`, the conservative torque on body 1 is `E2 J_r^-T dV/dtheta`
//! (`J_r` the right Jacobian of SO(3), `omega_rel = J_r(theta) thetadot`), so
//! the rotational springs are exactly conservative at any angle and any
//! stiffness ratio.
//!
//! # References
//!
//! * J. Sola, J. Deray, D. Atchuthan, "A micro Lie theory for state
//!   estimation in robotics", arXiv:1812.01537 (2018), Eqs. 143-146 (the
//!   right Jacobian of SO(3) and its inverse).
//! * S. Iwnicki (ed.), *Handbook of Railway Vehicle Dynamics*, CRC 2006,
//!   ch. 8 (suspension components: yaw dampers with series stiffness, bump
//!   stops, anti-roll bars, traction rods).

mod anti_roll_bar;
mod bump_stop;
mod bushing;
mod series_spring_damper;
mod traction_link;

pub use anti_roll_bar::AntiRollBar;
pub use bump_stop::{BumpStop, BumpStopSides, ForceTable};
pub use bushing::{BushingParameters, FrameTerms, GeneralBushing};
pub use series_spring_damper::SeriesSpringDamper;
pub use traction_link::TractionLink;

use nalgebra::{Matrix3, Vector3};

use crate::body::{BodyHandle, Coord};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ElementFrame, ForceContext};

/// The frame an attachment point is fixed in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Anchor {
    /// A body's frame.
    Body(BodyHandle),
    /// A body's frame without its pitch rotation: the non-rotating axle box
    /// of a wheelset. The point's position and velocity do not depend on the
    /// spin angle and rate, and the element's moment about the axle is not
    /// passed to the wheelset's spin (the bearing carries none).
    AxleBox(BodyHandle),
    /// The track frame at the given body's arc length (ground that travels
    /// with the body; it receives no force).
    Track(BodyHandle),
}

impl Anchor {
    /// The body whose kinematics define the frame.
    pub fn handle(&self) -> BodyHandle {
        match *self {
            Anchor::Body(b) | Anchor::AxleBox(b) | Anchor::Track(b) => b,
        }
    }

    /// The body that receives the element's forces (`None` for the track).
    pub fn body(&self) -> Option<BodyHandle> {
        match *self {
            Anchor::Body(b) | Anchor::AxleBox(b) => Some(b),
            Anchor::Track(_) => None,
        }
    }

    /// The same frame as an [`ElementFrame`].
    pub fn frame(&self) -> ElementFrame {
        match *self {
            Anchor::Body(b) => ElementFrame::Body(b),
            Anchor::AxleBox(b) => ElementFrame::AxleBox(b),
            Anchor::Track(b) => ElementFrame::TrackAt(b),
        }
    }

    /// Rotation of the frame (frame -> global).
    pub fn rotation(&self, ctx: &ForceContext) -> Matrix3<f64> {
        self.frame().rotation(ctx)
    }

    /// Angular velocity of the frame, global, rad/s.
    pub fn omega(&self, ctx: &ForceContext) -> Vector3<f64> {
        frame_omega(&self.frame(), ctx)
    }
}

/// Angular velocity of an element frame, global, rad/s.
#[inline]
pub(crate) fn frame_omega(frame: &ElementFrame, ctx: &ForceContext) -> Vector3<f64> {
    match *frame {
        ElementFrame::Global => Vector3::zeros(),
        ElementFrame::Body(b) => ctx.kinematics(b).omega,
        ElementFrame::AxleBox(b) => {
            let k = ctx.kinematics(b);
            k.omega - k.rotation_without_pitch.column(1) * ctx.body_qdot(b)[Coord::Pitch.index()]
        }
        ElementFrame::TrackAt(b) => ctx.kinematics(b).track_frame_omega(ctx.body_qdot(b)[0]),
    }
}

/// A point fixed in an [`Anchor`] frame: for a body or axle box the offset
/// from the body's centre of mass in that frame, for the track the offset
/// from the centreline in the track frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    /// The frame the point is fixed in.
    pub anchor: Anchor,
    /// The point, anchor-frame components, m.
    pub point: Vector3<f64>,
}

/// Position and velocity of an attachment point at one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    /// Position, global, m.
    pub position: Vector3<f64>,
    /// Velocity, global, m/s.
    pub velocity: Vector3<f64>,
    /// Offset from the receiving body's centre of mass, global, m (zero for the track).
    pub arm: Vector3<f64>,
}

impl Attachment {
    /// A point of a body (body frame, m).
    pub fn body(b: BodyHandle, point: Vector3<f64>) -> Self {
        Self {
            anchor: Anchor::Body(b),
            point,
        }
    }
    /// A point of a wheelset's non-rotating axle box (axle-box frame, m).
    pub fn axle_box(b: BodyHandle, point: Vector3<f64>) -> Self {
        Self {
            anchor: Anchor::AxleBox(b),
            point,
        }
    }
    /// A point of the track frame at body `b`'s arc length (track frame, m).
    pub fn track(b: BodyHandle, point: Vector3<f64>) -> Self {
        Self {
            anchor: Anchor::Track(b),
            point,
        }
    }

    /// The point's position and velocity for the state in `ctx`.
    #[inline]
    pub fn state(&self, ctx: &ForceContext) -> PointState {
        match self.anchor {
            Anchor::Body(b) => {
                let k = ctx.kinematics(b);
                let arm = k.rotation * self.point;
                let position = k.position + arm;
                PointState {
                    position,
                    velocity: k.velocity + k.omega.cross(&arm),
                    arm: position - k.position,
                }
            }
            Anchor::AxleBox(b) => {
                let k = ctx.kinematics(b);
                let arm = k.rotation_without_pitch * self.point;
                let position = k.position + arm;
                let omega = frame_omega(&ElementFrame::AxleBox(b), ctx);
                PointState {
                    position,
                    velocity: k.velocity + omega.cross(&arm),
                    arm: position - k.position,
                }
            }
            Anchor::Track(b) => {
                let k = ctx.kinematics(b);
                let sd = ctx.body_qdot(b)[0];
                PointState {
                    position: k.track_point_position(&self.point),
                    velocity: k.track_point_velocity(&self.point, sd),
                    arm: Vector3::zeros(),
                }
            }
        }
    }
}

/// The two ends of a rod with ball joints at both (a [`TractionLink`] or a
/// [`SeriesSpringDamper`]): the element's name, the bodies it couples and
/// its line of action.
#[derive(Debug, Clone)]
pub struct Rod {
    name: String,
    bodies: Vec<BodyHandle>,
    /// First end.
    pub end1: Attachment,
    /// Second end.
    pub end2: Attachment,
}

impl Rod {
    /// The rod of element `name` from `end1` to `end2`.
    pub fn new(name: impl Into<String>, end1: Attachment, end2: Attachment) -> Self {
        Self {
            name: name.into(),
            bodies: coupled_bodies(&[end1.anchor, end2.anchor], None),
            end1,
            end2,
        }
    }

    /// The element's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The bodies the ends are on.
    pub fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }

    /// The line between the ends at the context's state (see [`RodLine::new`]).
    pub(crate) fn line(&self, ctx: &ForceContext) -> Result<RodLine, EngineError> {
        RodLine::new(&self.name, ctx, &self.end1, &self.end2)
    }

    /// Applies the tension `f` (N) along `line`: `f e` at end 1, `-f e` at end 2.
    pub(crate) fn apply_tension(
        &self,
        line: &RodLine,
        out: &mut BodyWrenches,
        ctx: &ForceContext,
        f: f64,
    ) {
        let fv = line.unit * f;
        apply_force(out, ctx, &self.end1.anchor, &line.arms[0], &fv);
        apply_force(out, ctx, &self.end2.anchor, &line.arms[1], &(-fv));
    }
}

/// The line of action of a rod between two attachments (ball joints at both
/// ends) at one evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RodLine {
    /// Length `L = |p2 - p1|`, m.
    pub(crate) length: f64,
    /// Unit vector `e = (p2 - p1) / L`, global.
    pub(crate) unit: Vector3<f64>,
    /// Elongation rate `Ldot = e . (v2 - v1)`, m/s.
    pub(crate) rate: f64,
    /// Offsets of the two ends from their bodies' centres of mass, global, m.
    pub(crate) arms: [Vector3<f64>; 2],
}

impl RodLine {
    /// The line from `end1` to `end2` of element `element`; an error when
    /// the ends coincide (length below 1 nm or NaN: no line of action).
    pub(crate) fn new(
        element: &str,
        ctx: &ForceContext,
        end1: &Attachment,
        end2: &Attachment,
    ) -> Result<Self, EngineError> {
        let s1 = end1.state(ctx);
        let s2 = end2.state(ctx);
        let delta = s2.position - s1.position;
        let l = delta.norm();
        if l.is_nan() || l <= 1e-9 {
            return Err(EngineError::ForceElement {
                time: ctx.t(),
                element: element.to_string(),
                reason: format!(
                    "the two ends coincide (length {l:e} m): the line of action is undefined"
                ),
                recoverable: false,
            });
        }
        let unit = delta / l;
        Ok(Self {
            length: l,
            unit,
            rate: unit.dot(&(s2.velocity - s1.velocity)),
            arms: [s1.arm, s2.arm],
        })
    }
}

/// Applies the force `f` (global, N) at a point with offset `arm` (global, m)
/// from the centre of mass of the anchor's body.
#[inline]
pub(crate) fn apply_force(
    out: &mut BodyWrenches,
    ctx: &ForceContext,
    anchor: &Anchor,
    arm: &Vector3<f64>,
    f: &Vector3<f64>,
) {
    match *anchor {
        Anchor::Body(b) => out.add_force_at_offset(b, arm, f),
        Anchor::AxleBox(b) => {
            out.add_force_at_offset(b, arm, f);
            remove_spin_share(out, ctx, b, &arm.cross(f));
        }
        Anchor::Track(_) => {}
    }
}

/// Applies the torque `t` (global, N m) to the anchor's body.
#[inline]
pub(crate) fn apply_torque(
    out: &mut BodyWrenches,
    ctx: &ForceContext,
    anchor: &Anchor,
    t: &Vector3<f64>,
) {
    match *anchor {
        Anchor::Body(b) => out.add_torque(b, t),
        Anchor::AxleBox(b) => {
            out.add_torque(b, t);
            remove_spin_share(out, ctx, b, t);
        }
        Anchor::Track(_) => {}
    }
}

/// The share of a torque `t` on an axle box that the engine's body mapping
/// would pass to the wheelset's pitch (spin) equation: the axle-box frame's
/// angular velocity is the body's minus `pitchdot e_y`, so the virtual power
/// of `t` is `t . omega - pitchdot (t . e_y)`, and `-(t . e_y)` is added to
/// the pitch equation.
#[inline]
fn remove_spin_share(out: &mut BodyWrenches, ctx: &ForceContext, b: BodyHandle, t: &Vector3<f64>) {
    let ey = ctx
        .kinematics(b)
        .rotation_without_pitch
        .column(1)
        .into_owned();
    out.add_generalized_force(b, Coord::Pitch, -t.dot(&ey));
}

/// The rotation vector `theta` (axis times angle, rad) of a rotation matrix
/// (the SO(3) logarithm); accurate for angles up to just below pi.
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let c = 0.5 * (r.trace() - 1.0);
    let sn = s.norm();
    let angle = sn.atan2(c);
    if sn < 1e-12 {
        // sin(angle) / angle -> 1 (angle ~ sn).
        s
    } else {
        s * (angle / sn)
    }
}

/// The rotation matrix of a rotation vector (the SO(3) exponential, Rodrigues).
pub fn rotation_from_vector(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a = theta.norm();
    let k = theta.cross_matrix();
    let (sa, ca) = if a < 1e-8 {
        (1.0 - a * a / 6.0, 0.5 - a * a / 24.0)
    } else {
        (a.sin() / a, (1.0 - a.cos()) / (a * a))
    };
    Matrix3::identity() + k * sa + k * k * ca
}

/// `J_r(theta)^-T`, the transpose of the inverse right Jacobian of SO(3)
/// (Sola et al. 2018, Eq. 146): `thetadot = J_r^-1 omega` for the
/// angular velocity `omega` of the rotated frame in its own components, and
/// the torque conjugate to `omega` of a potential `V(theta)` is
/// `J_r^-T dV/dtheta`.
pub fn inverse_right_jacobian_transpose(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a2 = theta.norm_squared();
    let a = a2.sqrt();
    let beta = if a < 1e-4 {
        1.0 / 12.0 + a2 / 720.0
    } else {
        1.0 / a2 - (1.0 + a.cos()) / (2.0 * a * a.sin())
    };
    let k = theta.cross_matrix();
    // J_r^-1 = I + K/2 + beta K^2; K is skew, K^2 symmetric.
    Matrix3::identity() - k * 0.5 + k * k * beta
}

/// Checks that a parameter is finite and `> 0`; `unit` (e.g. `"m"`, or
/// empty) follows the bound in the message.
pub(crate) fn positive(element: &str, what: &str, v: f64, unit: &str) -> Result<(), EngineError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(EngineError::InvalidModel {
            field: format!("suspension element '{element}' {what}"),
            message: format!("must be finite and > 0{unit}, got {v}"),
        })
    }
}

/// Checks that end 1 of an element is on a body (an element with one end
/// on the track puts the track at end 2).
pub(crate) fn end1_on_body(element: &str, end1: &Anchor) -> Result<(), EngineError> {
    if end1.body().is_some() {
        Ok(())
    } else {
        Err(EngineError::InvalidModel {
            field: format!("suspension element '{element}' end 1"),
            message: "must be on a body (put the track at end 2)".into(),
        })
    }
}

/// Checks that a parameter is finite and `>= 0`.
pub(crate) fn non_negative(element: &str, what: &str, v: f64) -> Result<(), EngineError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(EngineError::InvalidModel {
            field: format!("suspension element '{element}' {what}"),
            message: format!("must be finite and >= 0, got {v}"),
        })
    }
}

/// Checks that every component of a parameter vector is finite (and `>= 0`
/// if `sign` is set).
pub(crate) fn check_vector(
    element: &str,
    what: &str,
    v: &Vector3<f64>,
    sign: bool,
) -> Result<(), EngineError> {
    if v.iter().all(|x| x.is_finite() && (!sign || *x >= 0.0)) {
        Ok(())
    } else {
        Err(EngineError::InvalidModel {
            field: format!("suspension element '{element}' {what}"),
            message: format!(
                "must be finite{}, got {:?}",
                if sign { " and >= 0" } else { "" },
                v.as_slice()
            ),
        })
    }
}

/// Checks that `axes` (columns) is a right-handed orthonormal frame.
pub(crate) fn check_axes(element: &str, axes: &Matrix3<f64>) -> Result<(), EngineError> {
    let err = (axes.transpose() * axes - Matrix3::identity()).abs().max();
    if axes.iter().all(|x| x.is_finite()) && err < 1e-9 && axes.determinant() > 0.0 {
        Ok(())
    } else {
        Err(EngineError::InvalidModel {
            field: format!("suspension element '{element}' axes"),
            message: format!(
                "must be orthonormal and right-handed (columns x, y, z), got {:?} (|A^T A - I| = {err:e})",
                axes.as_slice()
            ),
        })
    }
}

/// Unique body list (for the Jacobian coupling) of an element's anchors and frame.
pub(crate) fn coupled_bodies(anchors: &[Anchor], frame: Option<&ElementFrame>) -> Vec<BodyHandle> {
    let mut v: Vec<BodyHandle> = Vec::new();
    let mut push = |b: BodyHandle| {
        if !v.contains(&b) {
            v.push(b);
        }
    };
    for a in anchors {
        push(a.handle());
    }
    if let Some(ElementFrame::Body(b) | ElementFrame::AxleBox(b) | ElementFrame::TrackAt(b)) = frame
    {
        push(*b);
    }
    v
}

/// The rotational deflection of the end-2 element frame relative to the
/// end-1 one: `(theta, J_r^-T, E2, thetadot)`, with `E_i = R_anchor_i axes`.
pub(crate) fn relative_rotation(
    ctx: &ForceContext,
    a1: &Anchor,
    a2: &Anchor,
    axes: &Matrix3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>, Vector3<f64>) {
    let e1 = a1.rotation(ctx) * axes;
    let e2 = a2.rotation(ctx) * axes;
    let theta = rotation_vector(&(e1.transpose() * e2));
    let jt = inverse_right_jacobian_transpose(&theta);
    let w = e2.transpose() * (a2.omega(ctx) - a1.omega(ctx));
    let theta_dot = jt.transpose() * w;
    (theta, jt, e2, theta_dot)
}

#[cfg(test)]
pub(crate) mod testing {
    //! A tiny harness for force-law tests: a system of bodies on a straight
    //! or curved track, evaluated at chosen states, returning generalised forces.

    use crate::body::{BodyHandle, RigidBody};
    use crate::force::ForceElement;
    use crate::system::{System, SystemBuilder};
    use integrators::OdeProblem;
    use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

    /// A curved, canted track (so that track frames rotate).
    pub fn track() -> Track {
        TrackBuilder::new()
            .tangent(20.0)
            .transition(30.0, 300.0, CurveDirection::Left, 0.1)
            .curve(200.0, 300.0, CurveDirection::Left, 0.1)
            .build()
            .unwrap()
    }

    /// The coordinates (12 values) of two unrotated bodies at `a` and `b`
    /// (`[s, y, z]` each: arc length, lateral, vertical, m).
    pub fn positions(a: [f64; 3], b: [f64; 3]) -> [f64; 12] {
        let mut q = [0.0; 12];
        q[..3].copy_from_slice(&a);
        q[6..9].copy_from_slice(&b);
        q
    }

    /// Two free bodies (no gravity) with states `q` (12 values) and the element.
    pub fn two_bodies(
        q: &[f64; 12],
        qd: &[f64; 12],
        make: impl FnOnce(BodyHandle, BodyHandle) -> Box<dyn ForceElement>,
    ) -> System {
        let mut b = SystemBuilder::new(track());
        let a = b.add_body(
            RigidBody::new("a", 900.0, [300.0, 200.0, 400.0]),
            q[..6].try_into().unwrap(),
            qd[..6].try_into().unwrap(),
        );
        let c = b.add_body(
            RigidBody::new("b", 1200.0, [500.0, 80.0, 600.0]),
            q[6..].try_into().unwrap(),
            qd[6..].try_into().unwrap(),
        );
        b.add_force_boxed(make(a, c));
        b.build().unwrap()
    }

    /// Generalised forces `Q = M qddot` (12 values: bodies a and b) and the
    /// element outputs at `(q, qd)` with internal states `z`.
    pub fn generalized_forces(
        sys: &mut System,
        q: &[f64; 12],
        qd: &[f64; 12],
        z: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let n = sys.dim();
        let mut x = vec![0.0; n];
        x[..12].copy_from_slice(q);
        x[12..24].copy_from_slice(qd);
        x[24..].copy_from_slice(z);
        let mut dx = vec![0.0; n];
        sys.rhs_in_place(0.0, &x, &mut dx).unwrap();
        let mut out = vec![0.0; sys.output_names().len()];
        sys.outputs_in_place(&mut out);
        let mut qf = Vec::with_capacity(12);
        for b in 0..2 {
            qf.extend_from_slice(sys.applied_generalized_force(BodyHandle(b)).as_slice());
        }
        (qf, out)
    }

    /// The element's stored energy at `q` (zero velocities and states `z`).
    pub fn energy(sys: &mut System, q: &[f64; 12], z: &[f64]) -> f64 {
        generalized_forces(sys, q, &[0.0; 12], z);
        sys.potential_energy()
    }

    /// The element's stored energy must satisfy `Q_j = -dV/dq_j` (central
    /// differences) for every coordinate of both bodies, at zero velocity.
    pub fn check_conservative(sys: &mut System, q: &[f64; 12], z: &[f64], tol: f64) {
        let (qf, _) = generalized_forces(sys, q, &[0.0; 12], z);
        for j in 0..12 {
            let h = 1e-6;
            let mut qp = *q;
            let mut qm = *q;
            qp[j] += h;
            qm[j] -= h;
            let dv = (energy(sys, &qp, z) - energy(sys, &qm, z)) / (2.0 * h);
            let scale = 1.0 + qf.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(
                (qf[j] + dv).abs() < tol * scale,
                "coordinate {j}: Q = {} but -dV/dq = {} (all Q {qf:?})",
                qf[j],
                -dv
            );
        }
    }

    /// The element's power `sum Q_j qdot_j` at `(q, qd)` with states `z`.
    pub fn power(sys: &mut System, q: &[f64; 12], qd: &[f64; 12], z: &[f64]) -> f64 {
        let (qf, _) = generalized_forces(sys, q, qd, z);
        qf.iter().zip(qd).map(|(a, b)| a * b).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_and_exp_are_inverse_and_jacobian_matches_finite_differences() {
        for th in [
            Vector3::new(0.3, -0.2, 0.5),
            Vector3::new(1e-9, 2e-9, -1e-9),
            Vector3::new(0.0, 2.5, 0.1),
        ] {
            let r = rotation_from_vector(&th);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((rotation_vector(&r) - th).norm() < 1e-12, "{th:?}");
            // J_r: R(theta + h dtheta) ~ R(theta) exp(h J_r dtheta).
            let jinv_t = inverse_right_jacobian_transpose(&th);
            let jr = jinv_t.transpose().try_inverse().unwrap();
            for k in 0..3 {
                let mut d = Vector3::zeros();
                d[k] = 1.0;
                let h = 1e-6;
                let rp = rotation_from_vector(&(th + d * h));
                let rm = rotation_from_vector(&(th - d * h));
                let w = rotation_vector(&(rm.transpose() * rp)) / (2.0 * h);
                assert!(
                    (w - jr * d).norm() < 1e-7,
                    "{th:?} {k}: {w:?} vs {:?}",
                    jr * d
                );
            }
        }
    }
}
