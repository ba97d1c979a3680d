//! Rigid bodies in trajectory coordinates and their exact kinematics.
//!
//! # Coordinates
//!
//! Each body has six coordinates `q_b = [s, y, z, roll, pitch, yaw]`
//! relative to the track frame at its own arc length `s` (see
//! [`wheel_rail::track`]): `y`, `z` are the lateral and vertical offsets of the
//! centre of mass in the track frame (m), and the body orientation is
//!
//! ```text
//! A = A_t(s) * Rz(yaw) * Rx(roll) * Ry(pitch)
//! ```
//!
//! (track frame -> yaw -> roll -> pitch: the paper's wheelset-intermediate
//! frame is `A_t Rz(yaw) Rx(roll)`, the wheelset then pitches about its axle).
//! Position: `r = r_t(s) + A_t(s) [0, y, z]`.
//!
//! # Velocities and convective terms
//!
//! Velocity of the centre of mass `v = J_v(q) qdot` (global) and angular
//! velocity `omega = J_w(q) qdot` (body frame) are written out analytically,
//! including the track frame's own rotation `omega_t = A_t^T dA_t/ds` per unit
//! of `s`. The convective terms `gamma_v = Jdot_v qdot`, `gamma_w = Jdot_w
//! qdot` are exact by forward-mode automatic differentiation: the velocity
//! map is evaluated once with dual numbers `q + eps qdot` (the track functions
//! carry their own `s`-derivatives times `sdot`), whose `eps` part is
//! `d/dt (J(q) qdot)` at fixed `qdot`, i.e. `Jdot qdot`. This costs about one
//! extra velocity evaluation and needs no hand-derived second derivatives.

use nalgebra::{Matrix3, SMatrix, Vector3};
use num_dual::Dual64;
use wheel_rail::track::{Track, TrackPoint};

/// Index of a body in its [`crate::System`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyHandle(pub usize);

/// The range of body `b`'s six coordinates in the system's full coordinate
/// vector (bodies first, six each in [`Coord`] order, then the constraints'
/// extras): the engine's state layout, in one place.
pub(crate) fn body_coords(b: usize) -> std::ops::Range<usize> {
    6 * b..6 * b + 6
}

/// One of a body's six trajectory coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Coord {
    /// Arc length of the body's track frame, m.
    S = 0,
    /// Lateral offset in the track frame (positive left), m.
    Y = 1,
    /// Vertical offset in the track frame (positive up), m.
    Z = 2,
    /// Roll about the intermediate X axis (after yaw), rad.
    Roll = 3,
    /// Pitch about the body Y axis (last rotation), rad.
    Pitch = 4,
    /// Yaw about the track-frame Z axis (first rotation), rad.
    Yaw = 5,
}

impl Coord {
    /// All six, in storage order.
    pub const ALL: [Coord; 6] = [
        Coord::S,
        Coord::Y,
        Coord::Z,
        Coord::Roll,
        Coord::Pitch,
        Coord::Yaw,
    ];

    /// Position in the body's block of six.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Short name for output columns (`s`, `y`, `z`, `roll`, `pitch`, `yaw`).
    pub fn name(self) -> &'static str {
        ["s", "y", "z", "roll", "pitch", "yaw"][self as usize]
    }

    /// SI unit of the coordinate.
    pub fn unit(self) -> &'static str {
        ["m", "m", "m", "rad", "rad", "rad"][self as usize]
    }
}

/// A rigid body: mass and principal inertia about its centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// Name used in outputs and errors.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia about the body axes [x, y, z], kg m^2.
    pub inertia: Vector3<f64>,
}

impl RigidBody {
    /// A body of `mass` (kg) and principal inertia `[ix, iy, iz]` (kg m^2, body axes).
    pub fn new(name: impl Into<String>, mass: f64, inertia: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            mass,
            inertia: Vector3::from(inertia),
        }
    }
}

/// Kinematic state of one body at one evaluation, in global and track-frame
/// components. Filled by the system before force elements run.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyKinematics {
    /// Centreline state at the body's `s`.
    pub track: TrackPoint,
    /// Track-frame rotation `A_t` (track -> global).
    pub track_rotation: Matrix3<f64>,
    /// Angular rate of the track frame per unit `s`, track-frame components, rad/m.
    pub track_rate: Vector3<f64>,
    /// Body rotation relative to the track frame, `Rz(yaw) Rx(roll) Ry(pitch)`.
    pub relative_rotation: Matrix3<f64>,
    /// Body rotation `A` (body -> global).
    pub rotation: Matrix3<f64>,
    /// `A_t Rz(yaw) Rx(roll)`: the body's axes before the pitch rotation
    /// (a wheelset's non-rotating axle frame), body -> global. Equal to
    /// `track_rotation * relative_rotation(roll, 0, yaw)`.
    pub rotation_without_pitch: Matrix3<f64>,
    /// Centre-of-mass position, global, m.
    pub position: Vector3<f64>,
    /// Centre-of-mass velocity, global, m/s.
    pub velocity: Vector3<f64>,
    /// Centre-of-mass velocity, track-frame components, m/s.
    pub velocity_track: Vector3<f64>,
    /// Angular velocity, body-frame components, rad/s.
    pub omega_body: Vector3<f64>,
    /// Angular velocity, global components, rad/s.
    pub omega: Vector3<f64>,
    /// `J_v`: d velocity (global) / d qdot_b.
    pub jv: SMatrix<f64, 3, 6>,
    /// `J_w`: d omega_body / d qdot_b.
    pub jw: SMatrix<f64, 3, 6>,
    /// Convective acceleration `Jdot_v qdot`, global, m/s^2.
    pub gamma_v: Vector3<f64>,
    /// Convective angular acceleration `Jdot_w qdot`, body frame, rad/s^2.
    pub gamma_w: Vector3<f64>,
}

impl Default for BodyKinematics {
    fn default() -> Self {
        Self {
            track: TrackPoint {
                s: 0.0,
                position: Vector3::zeros(),
                heading: 0.0,
                curvature: 0.0,
                curvature_rate: 0.0,
                cant: 0.0,
                cant_rate: 0.0,
                cant_rate2: 0.0,
            },
            track_rotation: Matrix3::identity(),
            track_rate: Vector3::zeros(),
            relative_rotation: Matrix3::identity(),
            rotation: Matrix3::identity(),
            rotation_without_pitch: Matrix3::identity(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            velocity_track: Vector3::zeros(),
            omega_body: Vector3::zeros(),
            omega: Vector3::zeros(),
            jv: SMatrix::zeros(),
            jw: SMatrix::zeros(),
            gamma_v: Vector3::zeros(),
            gamma_w: Vector3::zeros(),
        }
    }
}

fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation of a body relative to its track frame: `Rz(yaw) Rx(roll) Ry(pitch)`.
pub fn relative_rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    rot_z(yaw) * rot_x(roll) * rot_y(pitch)
}

impl BodyKinematics {
    /// Computes everything from the body coordinates `q` and velocities `qd`
    /// (`[s, y, z, roll, pitch, yaw]`). Allocation-free.
    pub fn update(&mut self, track: &Track, q: &[f64], qd: &[f64]) {
        self.update_with_point(track.point(q[0]), q, qd);
    }

    /// [`Self::update`] with a given centreline state `tp` at `q[0]` (e.g. a
    /// one-sided limit at a track joint). When `tp`'s heading or cant equals
    /// (bit for bit) the one in [`Self::track`], its sine and cosine are
    /// taken from [`Self::track_rotation`], which this method keeps
    /// consistent with it (fields set by hand must keep them so too).
    pub fn update_with_point(&mut self, tp: TrackPoint, q: &[f64], qd: &[f64]) {
        // Every trigonometric value once; the track's heading and cant
        // repeat from one update to the next on tangents and constant-cant
        // curves, and their sines and cosines are entries of the last
        // track rotation (exactly the values `sin_cos` gave then).
        let at0 = &self.track_rotation;
        let hc = (tp.heading.to_bits() == self.track.heading.to_bits())
            .then(|| (at0[(1, 0)], at0[(0, 0)]));
        let fc =
            (tp.cant.to_bits() == self.track.cant.to_bits()).then(|| (at0[(2, 1)], at0[(2, 2)]));
        let tr = Trig::with_track(&tp, q, hc, fc);
        let (sh, ch, sf, cf) = (tr.sh, tr.ch, tr.sf, tr.cf);
        let at = Matrix3::new(ch, -sh * cf, sh * sf, sh, ch * cf, -ch * sf, 0.0, sf, cf);
        let w_t = Vector3::new(tp.cant_rate, tp.curvature * sf, tp.curvature * cf);
        let (y, z) = (q[1], q[2]);
        let (sr, cr, sp, cp, sy, cy) = (tr.sr, tr.cr, tr.sp, tr.cp, tr.sy, tr.cy);
        // Rz(yaw) Rx(roll) Ry(pitch)
        let rrel = Matrix3::new(
            cy * cp - sy * sr * sp,
            -sy * cr,
            cy * sp + sy * sr * cp,
            sy * cp + cy * sr * sp,
            cy * cr,
            sy * sp - cy * sr * cp,
            -cr * sp,
            sr,
            cr * cp,
        );
        let u = Vector3::new(0.0, y, z);
        self.position = tp.position + at * u;
        self.rotation = at * rrel;
        // Rz(yaw) Rx(roll): the products of `relative_rotation(roll, 0, yaw)`.
        let ryr = Matrix3::new(cy, -sy * cr, sy * sr, sy, cy * cr, -cy * sr, 0.0, sr, cr);
        self.rotation_without_pitch = at * ryr;
        let col_s = Vector3::x() + w_t.cross(&u);
        let mut jv = SMatrix::<f64, 3, 6>::zeros();
        jv.set_column(0, &(at * col_s));
        jv.set_column(1, &at.column(1).into_owned());
        jv.set_column(2, &at.column(2).into_owned());
        let rt = rrel.transpose();
        let mut jw = SMatrix::<f64, 3, 6>::zeros();
        jw.set_column(0, &(rt * w_t));
        jw.set_column(3, &Vector3::new(cp, 0.0, sp));
        jw.set_column(4, &Vector3::y());
        jw.set_column(5, &Vector3::new(-sp * cr, sr, cp * cr));
        // J_v qdot and J_w qdot over their non-zero columns, in column order
        // (as the full products, up to the sign of a zero result).
        self.velocity = jv.column(0) * qd[0] + jv.column(1) * qd[1] + jv.column(2) * qd[2];
        self.velocity_track = at.transpose() * self.velocity;
        self.omega_body = jw.column(0) * qd[0]
            + jw.column(3) * qd[3]
            + jw.column(4) * qd[4]
            + jw.column(5) * qd[5];
        self.omega = self.rotation * self.omega_body;
        self.jv = jv;
        self.jw = jw;
        self.track = tp;
        self.track_rotation = at;
        self.track_rate = w_t;
        self.relative_rotation = rrel;
        let (gv, gw) = convective_terms_trig(&tp, &tr, q, qd);
        self.gamma_v = gv;
        self.gamma_w = gw;
    }

    /// Global position of a body-fixed point `local` (body frame, from the centre of mass, m).
    pub fn point_position(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.rotation * local
    }

    /// Global velocity of a body-fixed point `local` (body frame, m), m/s.
    pub fn point_velocity(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.velocity + self.omega.cross(&(self.rotation * local))
    }

    /// Global position of a point fixed in the body's track frame at offset
    /// `local` (track-frame components, m, from the centreline), which moves
    /// along with the body's `s`.
    pub fn track_point_position(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.track.position + self.track_rotation * local
    }

    /// Global velocity of the track-frame point of [`Self::track_point_position`], m/s
    /// (`sdot` is the body's arc-length rate).
    pub fn track_point_velocity(&self, local: &Vector3<f64>, sdot: f64) -> Vector3<f64> {
        self.track_rotation * ((Vector3::x() + self.track_rate.cross(local)) * sdot)
    }

    /// Angular velocity of the body's track frame, global, rad/s.
    pub fn track_frame_omega(&self, sdot: f64) -> Vector3<f64> {
        self.track_rotation * (self.track_rate * sdot)
    }
}

type D = Dual64;

fn d3_cross(a: &[D; 3], b: &[D; 3]) -> [D; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Sines and cosines of the track heading and cant and of the body angles.
struct Trig {
    sh: f64,
    ch: f64,
    sf: f64,
    cf: f64,
    sr: f64,
    cr: f64,
    sp: f64,
    cp: f64,
    sy: f64,
    cy: f64,
}

impl Trig {
    fn new(tp: &TrackPoint, q: &[f64]) -> Self {
        Self::with_track(tp, q, None, None)
    }

    /// With the heading's and the cant's `(sin, cos)` when known.
    #[inline(always)]
    fn with_track(
        tp: &TrackPoint,
        q: &[f64],
        heading: Option<(f64, f64)>,
        cant: Option<(f64, f64)>,
    ) -> Self {
        let (sh, ch) = heading.unwrap_or_else(|| tp.heading.sin_cos());
        let (sf, cf) = cant.unwrap_or_else(|| tp.cant.sin_cos());
        let (sr, cr) = q[3].sin_cos();
        let (sp, cp) = q[4].sin_cos();
        let (sy, cy) = q[5].sin_cos();
        Self {
            sh,
            ch,
            sf,
            cf,
            sr,
            cr,
            sp,
            cp,
            sy,
            cy,
        }
    }
}

/// `(sin, cos)` of the dual angle `a + eps * rate` from the real ones.
#[inline]
fn dual_sin_cos(s: f64, c: f64, rate: f64) -> (D, D) {
    (D::new(s, c * rate), D::new(c, -s * rate))
}

/// `(Jdot_v qdot, Jdot_w qdot)` by one dual-number evaluation of the velocity
/// map along `qdot` (see the module docs).
pub fn convective_terms(tp: &TrackPoint, q: &[f64], qd: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    convective_terms_trig(tp, &Trig::new(tp, q), q, qd)
}

fn convective_terms_trig(
    tp: &TrackPoint,
    tr: &Trig,
    q: &[f64],
    qd: &[f64],
) -> (Vector3<f64>, Vector3<f64>) {
    let sd = qd[0];
    // Track quantities as functions of time along the motion: d/dt = sdot d/ds.
    let kappa = D::new(tp.curvature, tp.curvature_rate * sd);
    let cant_rate = D::new(tp.cant_rate, tp.cant_rate2 * sd);
    let y = D::new(q[1], qd[1]);
    let z = D::new(q[2], qd[2]);
    let zero = D::from(0.0);
    let (sf, cf) = dual_sin_cos(tr.sf, tr.cf, tp.cant_rate * sd);
    let wt = [cant_rate, kappa * sf, kappa * cf];
    let u = [zero, y, z];
    let wxu = d3_cross(&wt, &u);
    // v_track = sd (x + w_t x u) + [0, yd, zd]
    let vt = [
        (D::from(1.0) + wxu[0]) * sd,
        wxu[1] * sd + qd[1],
        wxu[2] * sd + qd[2],
    ];
    // v = Rz(heading) Rx(cant) v_track
    let v1 = [vt[0], cf * vt[1] - sf * vt[2], sf * vt[1] + cf * vt[2]];
    let (sh, ch) = dual_sin_cos(tr.sh, tr.ch, tp.curvature * sd);
    let v = [ch * v1[0] - sh * v1[1], sh * v1[0] + ch * v1[1], v1[2]];
    // omega_body = R_rel^T (w_t sd) + roll-, pitch-, yaw-columns.
    let (sy, cy) = dual_sin_cos(tr.sy, tr.cy, qd[5]);
    let (sr, cr) = dual_sin_cos(tr.sr, tr.cr, qd[3]);
    let (sp, cp) = dual_sin_cos(tr.sp, tr.cp, qd[4]);
    let w = [wt[0] * sd, wt[1] * sd, wt[2] * sd];
    let a = [cy * w[0] + sy * w[1], -sy * w[0] + cy * w[1], w[2]];
    let b = [a[0], cr * a[1] + sr * a[2], -sr * a[1] + cr * a[2]];
    let c = [cp * b[0] - sp * b[2], b[1], sp * b[0] + cp * b[2]];
    let om = [
        c[0] + cp * qd[3] - sp * cr * qd[5],
        c[1] + D::from(qd[4]) + sr * qd[5],
        c[2] + sp * qd[3] + cp * cr * qd[5],
    ];
    (
        Vector3::new(v[0].eps, v[1].eps, v[2].eps),
        Vector3::new(om[0].eps, om[1].eps, om[2].eps),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use wheel_rail::track::{CurveDirection, TrackBuilder};

    fn track() -> Track {
        TrackBuilder::new()
            .tangent(10.0)
            .transition(50.0, 120.0, CurveDirection::Left, 0.15)
            .curve(100.0, 120.0, CurveDirection::Left, 0.15)
            .build()
            .unwrap()
    }

    fn kin(t: &Track, q: &[f64; 6], qd: &[f64; 6]) -> BodyKinematics {
        let mut k = BodyKinematics::default();
        k.update(t, q, qd);
        k
    }

    /// An update after others (on the tangent, the transition and the curve,
    /// where the heading and the cant repeat or not) gives exactly the
    /// kinematics of a fresh one: the reused sines and cosines of the track
    /// angles are the ones `sin_cos` gives.
    #[test]
    fn repeated_updates_equal_fresh_ones_bit_for_bit() {
        let t = track();
        let qd = [12.0, 0.4, -0.3, 0.2, 9.0, 0.15];
        let mut k = BodyKinematics::default();
        for s in [2.0, 5.0, 5.0, 30.0, 30.0, 80.0, 120.0, 120.0, 150.0, 3.0] {
            for y in [0.3, -0.1] {
                let q = [s, y, 0.5, 0.05, 0.7, -0.08];
                k.update(&t, &q, &qd);
                assert_eq!(k, kin(&t, &q, &qd), "s {s}, y {y}");
            }
        }
    }

    /// Finite-difference check of the analytic velocity Jacobians (against
    /// differentiated positions and rotations) and of the dual-number
    /// convective terms (against differentiated velocities along a path).
    #[test]
    fn analytic_jacobians_and_gamma_match_finite_differences() {
        let t = track();
        let q = [35.0, 0.3, 0.5, 0.05, 0.7, -0.08];
        let qd = [12.0, 0.4, -0.3, 0.2, 9.0, 0.15];
        let k0 = kin(&t, &q, &qd);
        assert!((k0.relative_rotation - relative_rotation(q[3], q[4], q[5])).norm() < 1e-15);
        assert!((k0.track_rotation - k0.track.rotation()).norm() < 1e-15);
        assert!(
            (k0.rotation_without_pitch - k0.track_rotation * relative_rotation(q[3], 0.0, q[5]))
                .norm()
                < 1e-15
        );
        let h = 1e-6;
        for j in 0..6 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let (kp, km) = (kin(&t, &qp, &qd), kin(&t, &qm, &qd));
            let dr = (kp.position - km.position) / (2.0 * h);
            assert!(
                (dr - k0.jv.column(j)).norm() < 1e-8,
                "J_v col {j}: {dr:?} vs {:?}",
                k0.jv.column(j)
            );
            // omega_body_tilde = A^T dA/dq_j
            let da = (kp.rotation - km.rotation) / (2.0 * h);
            let w = k0.rotation.transpose() * da;
            let wv = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            assert!(
                (wv - k0.jw.column(j)).norm() < 1e-8,
                "J_w col {j}: {wv:?} vs {:?}",
                k0.jw.column(j)
            );
        }
        // gamma: d/dt (J(q(t)) qd) with q(t) = q + t qd, qd fixed.
        let hh = 1e-5;
        let qp: Vec<f64> = (0..6).map(|i| q[i] + hh * qd[i]).collect();
        let qm: Vec<f64> = (0..6).map(|i| q[i] - hh * qd[i]).collect();
        let mut kp = BodyKinematics::default();
        let mut km = BodyKinematics::default();
        kp.update(&t, &qp, &qd);
        km.update(&t, &qm, &qd);
        let gv = (kp.velocity - km.velocity) / (2.0 * hh);
        let gw = (kp.omega_body - km.omega_body) / (2.0 * hh);
        assert!(
            (gv - k0.gamma_v).norm() < 1e-6 * (1.0 + gv.norm()),
            "{gv:?} vs {:?}",
            k0.gamma_v
        );
        assert!(
            (gw - k0.gamma_w).norm() < 1e-6 * (1.0 + gw.norm()),
            "{gw:?} vs {:?}",
            k0.gamma_w
        );
        // Velocity of a body point from kinematics equals d/dt of its position.
        let p = Vector3::new(0.3, -0.7, 0.2);
        let pp = kp.point_position(&p);
        let pm = km.point_position(&p);
        assert!(((pp - pm) / (2.0 * hh) - k0.point_velocity(&p)).norm() < 1e-7);
        let tp = kp.track_point_position(&p);
        let tm = km.track_point_position(&p);
        assert!(((tp - tm) / (2.0 * hh) - k0.track_point_velocity(&p, qd[0])).norm() < 1e-7);
    }
}
