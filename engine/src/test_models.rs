//! Model systems with known behaviour, shared by tests and benchmarks.

use nalgebra::Vector3;

use crate::body::{BodyHandle, RigidBody};
use crate::constraint::PrescribedCoordinate;
use crate::force::{Bushing, BushingEnd, ElementFrame, Gravity};
use crate::system::SystemBuilder;
use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

/// The test models' curved track: 50 m tangent, an 80 m transition into a
/// left curve of R = 500 m with 0.1 m cant, and 2000 m of that curve.
pub fn curve_track() -> Track {
    TrackBuilder::new()
        .tangent(50.0)
        .transition(80.0, 500.0, CurveDirection::Left, 0.1)
        .curve(2000.0, 500.0, CurveDirection::Left, 0.1)
        .build()
        .expect("the test track is valid")
}

/// The "small vehicle": a 1000 kg body on four bushings (axial 1e6 N/m,
/// shear 0.5e6 N/m, damping 2e4 N s/m, at (+-1, +-0.8) m) to the track frame
/// at its own `s`, with gravity, driven at `speed` (m/s) from `s0` (m) by the
/// driving constraint. Returns its handle. Element names are prefixed by `name`.
pub fn small_vehicle(b: &mut SystemBuilder, s0: f64, speed: f64, name: &str) -> BodyHandle {
    let body = b.add_body(
        RigidBody::new(name, 1000.0, [400.0, 800.0, 900.0]),
        [s0, 0.0, 0.8, 0.0, 0.0, 0.0],
        [speed, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    for (i, (x, y)) in [(1.0, 0.8), (1.0, -0.8), (-1.0, 0.8), (-1.0, -0.8)]
        .into_iter()
        .enumerate()
    {
        b.add_force(Bushing::new(
            format!("{name}.spring{i}"),
            body,
            Vector3::new(x, y, 0.0),
            BushingEnd::Track(Vector3::new(x, y, 0.8)),
            ElementFrame::TrackAt(body),
            1.0e6,
            0.5e6,
            2.0e4,
            2.0e4,
        ));
    }
    b.add_constraint(PrescribedCoordinate::driving(body, s0, speed));
    body
}

use crate::body::Coord;
use crate::constraint::{Constraint, ConstraintContext, ConstraintScratch, LocalCoord};

/// A knife-edge test constraint of the shape of paper Eq. 8 with a parabolic
/// "equivalent profile" `f(s) = c s^2` on both wheels (a test model for the
/// engine's extra-coordinate and cluster machinery, not a contact model):
///
/// ```text
/// y + s_l + roll (r0 + f(s_l)) = 0,   z + roll ( L + s_l) - f(s_l) - r0 = 0,
/// y + s_r + roll (r0 + f(s_r)) = 0,   z + roll (-L + s_r) - f(s_r) - r0 = 0,
/// ```
///
/// dependent coordinates z, roll, s_l, s_r (extras 0 and 1); analytic
/// Jacobian, analytic gamma.
#[derive(Debug, Clone)]
pub struct ParabolicKnifeEdge {
    bodies: [BodyHandle; 1],
    dep: [LocalCoord; 4],
    /// Profile curvature coefficient `c` of `f(s) = c s^2`, 1/m.
    pub c: f64,
    /// Nominal rolling radius, m.
    pub r0: f64,
    /// Lateral wheel position, m.
    pub l: f64,
}

impl ParabolicKnifeEdge {
    /// On `wheelset`, with `f(s) = c s^2` (1/m), rolling radius `r0` and half-gauge `l` (m).
    pub fn new(wheelset: BodyHandle, c: f64, r0: f64, l: f64) -> Self {
        Self {
            bodies: [wheelset],
            dep: [
                LocalCoord::Body {
                    slot: 0,
                    coord: Coord::Z,
                },
                LocalCoord::Body {
                    slot: 0,
                    coord: Coord::Roll,
                },
                LocalCoord::Extra(0),
                LocalCoord::Extra(1),
            ],
            c,
            r0,
            l,
        }
    }
}

impl Constraint for ParabolicKnifeEdge {
    fn name(&self) -> &str {
        "knife edge"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn num_equations(&self) -> usize {
        4
    }
    fn num_extras(&self) -> usize {
        2
    }
    fn extra_names(&self) -> Vec<(String, String)> {
        vec![("s_l".into(), "m".into()), ("s_r".into(), "m".into())]
    }
    fn dependent(&self) -> &[LocalCoord] {
        &self.dep
    }
    fn residual_in_place(&mut self, ctx: &ConstraintContext, out: &mut [f64]) {
        let q = ctx.q;
        let (y, z, phi, sl, sr) = (q[1], q[2], q[3], q[6], q[7]);
        let f = |s: f64| self.c * s * s;
        out[0] = y + sl + phi * (self.r0 + f(sl));
        out[1] = z + phi * (self.l + sl) - f(sl) - self.r0;
        out[2] = y + sr + phi * (self.r0 + f(sr));
        out[3] = z + phi * (-self.l + sr) - f(sr) - self.r0;
    }
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
        let q = ctx.q;
        let (phi, sl, sr) = (q[3], q[6], q[7]);
        let (c, r0, l) = (self.c, self.r0, self.l);
        jac.fill(0.0);
        let m = 4;
        // d/dy
        jac[m] = 1.0;
        jac[2 + m] = 1.0;
        // d/dz
        jac[1 + 2 * m] = 1.0;
        jac[3 + 2 * m] = 1.0;
        // d/droll
        jac[3 * m] = r0 + c * sl * sl;
        jac[1 + 3 * m] = l + sl;
        jac[2 + 3 * m] = r0 + c * sr * sr;
        jac[3 + 3 * m] = -l + sr;
        // d/ds_l, d/ds_r
        jac[6 * m] = 1.0 + 2.0 * c * phi * sl;
        jac[1 + 6 * m] = phi - 2.0 * c * sl;
        jac[2 + 7 * m] = 1.0 + 2.0 * c * phi * sr;
        jac[3 + 7 * m] = phi - 2.0 * c * sr;
    }
    fn gamma_in_place(
        &mut self,
        ctx: &ConstraintContext,
        _s: &mut ConstraintScratch,
        gamma: &mut [f64],
    ) {
        // gamma = -(d/dt C_q) qdot: only roll and the extras enter non-linearly.
        let (q, v) = (ctx.q, ctx.qdot);
        let (phi, sl, sr) = (q[3], q[6], q[7]);
        let (dphi, dsl, dsr) = (v[3], v[6], v[7]);
        let c = self.c;
        gamma[0] = -(2.0 * c * sl * dsl * dphi * 2.0 + 2.0 * c * phi * dsl * dsl);
        gamma[1] = -(2.0 * dphi * dsl - 2.0 * c * dsl * dsl);
        gamma[2] = -(2.0 * c * sr * dsr * dphi * 2.0 + 2.0 * c * phi * dsr * dsr);
        gamma[3] = -(2.0 * dphi * dsr - 2.0 * c * dsr * dsr);
    }
}

/// A bogie-like test model: two wheelsets on [`ParabolicKnifeEdge`]
/// constraints, driven at `speed`, and a frame on four bushings to them
/// (the paper's Sect. 7.3 masses and primary suspension), with gravity.
/// Returns `[wheelset 1, wheelset 2, frame]`.
pub fn bogie_like(b: &mut SystemBuilder, s0: f64, speed: f64) -> [BodyHandle; 3] {
    let r0 = 0.46;
    let omega = speed / r0;
    let w1 = b.add_body(
        RigidBody::new("wheelset1", 1568.0, [656.0, 168.0, 656.0]),
        [s0 + 1.25, 0.001, r0, 0.0, 0.0, 0.0],
        [speed, 0.0, 0.0, 0.0, omega, 0.0],
    );
    let w2 = b.add_body(
        RigidBody::new("wheelset2", 1568.0, [656.0, 168.0, 656.0]),
        [s0 - 1.25, 0.0, r0, 0.0, 0.0, 0.0],
        [speed, 0.0, 0.0, 0.0, omega, 0.0],
    );
    let frame = b.add_body(
        RigidBody::new("frame", 1500.0, [1200.0, 2400.0, 1500.0]),
        [s0, 0.0, 0.6, 0.0, 0.0, 0.0],
        [speed, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    b.add_force(Gravity::standard(vec![w1, w2, frame]));
    for (w, x) in [(w1, 1.25), (w2, -1.25)] {
        b.add_constraint(ParabolicKnifeEdge::new(w, 2.0, r0, 0.75));
        b.add_constraint(PrescribedCoordinate::driving(
            w,
            if x > 0.0 { s0 + 1.25 } else { s0 - 1.25 },
            speed,
        ));
        for y in [1.0, -1.0] {
            b.add_force(Bushing::new(
                format!("primary{x}{y}"),
                frame,
                Vector3::new(x, y, -0.14),
                BushingEnd::Body(w, Vector3::new(0.0, y, 0.0)),
                ElementFrame::Body(frame),
                2.0e6,
                1.8e6,
                6.0e4,
                5.0e4,
            ));
        }
    }
    [w1, w2, frame]
}
