//! The six-component linear bushing.

use nalgebra::{Matrix3, Vector3};

use super::{
    Anchor, Attachment, apply_force, apply_torque, check_axes, check_vector, coupled_bodies,
    end1_on_body, frame_omega, relative_rotation,
};
use crate::body::BodyHandle;
use crate::error::EngineError;
use crate::force::{
    BodyWrenches, ElementFrame, ForceContext, ForceElement, ForceResult, OutputName,
};

/// Whether the rotation of a bushing's frame enters its translational law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrameTerms {
    /// The paper's bushing (Sect. 7.3) and the original [`crate::Bushing`]:
    /// the damping acts on the relative velocity of the two points in frame
    /// components, and each body receives the force at its own point. With
    /// different stiffness values per axis this is neither exactly
    /// conservative nor moment-balanced: the pair of forces leaves a couple
    /// `(p2 - p1) x f` (small: deflection times force).
    #[default]
    Omitted,
    /// The deflection rate is the rate of the frame components (relative to
    /// the rotating frame) and the frame's body also carries the couple
    /// `(p2 - p1) x f`: exactly `-dV/dq` for the stored energy, damping power
    /// `-ddot^T C ddot <= 0`, and no net moment from the pair.
    Included,
}

/// Parameters of a [`GeneralBushing`], in its element axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BushingParameters {
    /// Stiffness along the element x, y, z axes, N/m.
    pub stiffness: Vector3<f64>,
    /// Damping along the element axes, N s/m.
    pub damping: Vector3<f64>,
    /// Rotational stiffness about the element x, y, z axes (roll, pitch, yaw), N m/rad.
    pub rotational_stiffness: Vector3<f64>,
    /// Rotational damping about the element axes, N m s/rad.
    pub rotational_damping: Vector3<f64>,
    /// Element axes: columns x, y, z in the frame's components (and in each
    /// end's anchor frame for the rotational part); orthonormal, right-handed.
    pub axes: Matrix3<f64>,
    /// Relative displacement of point 2 from point 1 at which the spring
    /// force is zero (element axes, m): the free position.
    pub free_offset: Vector3<f64>,
    /// Rotation vector of end 2's frame relative to end 1's at which the
    /// spring moment is zero (element axes, rad).
    pub free_rotation: Vector3<f64>,
    /// Constant force on body 1 (element axes, N), e.g. the static load at
    /// the design position.
    pub preload: Vector3<f64>,
    /// Constant moment on body 1 (element axes, N m).
    pub preload_moment: Vector3<f64>,
    /// See [`FrameTerms`].
    pub frame_terms: FrameTerms,
}

impl Default for BushingParameters {
    fn default() -> Self {
        Self {
            stiffness: Vector3::zeros(),
            damping: Vector3::zeros(),
            rotational_stiffness: Vector3::zeros(),
            rotational_damping: Vector3::zeros(),
            axes: Matrix3::identity(),
            free_offset: Vector3::zeros(),
            free_rotation: Vector3::zeros(),
            preload: Vector3::zeros(),
            preload_moment: Vector3::zeros(),
            frame_terms: FrameTerms::Omitted,
        }
    }
}

/// A linear six-component bushing between two attachment points.
///
/// Translation: with `E = R_frame A` (A = [`BushingParameters::axes`]),
/// `d = E^T (p2 - p1) - d0` and the rate `ddot` (see [`FrameTerms`]), the
/// force on body 1 is `E (K d + C ddot + f0)` (K, C diagonal), the opposite
/// force acts on body 2. Stored energy `1/2 d^T K d + f0 . (d + d0)` (the
/// preload is a constant force in the element axes) plus the rotational
/// analogue.
///
/// Rotation: with `E_i = R_anchor_i A`, `theta = log(E1^T E2)` and
/// `g = Kr (theta - theta0) + Cr thetadot + m0`, the torque on body 1 is
/// `E2 J_r^-T g` and the opposite acts on body 2 (see the module docs).
#[derive(Debug, Clone)]
pub struct GeneralBushing {
    name: String,
    bodies: Vec<BodyHandle>,
    /// First end (must be on a body).
    pub end1: Attachment,
    /// Second end.
    pub end2: Attachment,
    /// Frame of the translational axes.
    pub frame: ElementFrame,
    /// The parameters.
    pub params: BushingParameters,
    rotational: bool,
    /// Whether `params.axes` is the identity (the frame's own axes: no
    /// product with it per evaluation).
    own_axes: bool,
}

/// Everything one evaluation computes.
struct Eval {
    /// Force on body 1, element axes, N.
    f_local: Vector3<f64>,
    /// Force on body 1, global, N.
    f: Vector3<f64>,
    /// `p2 - p1`, global, m.
    delta: Vector3<f64>,
    arm1: Vector3<f64>,
    arm2: Vector3<f64>,
    /// Generalised moment `g` (element axes, N m) and torque on body 1 (global).
    g: Vector3<f64>,
    torque1: Vector3<f64>,
}

impl GeneralBushing {
    /// A bushing between `end1` (on a body) and `end2`, translational axes in
    /// `frame`; validates the parameters (finite, non-negative stiffness and
    /// damping, orthonormal right-handed axes).
    pub fn new(
        name: impl Into<String>,
        end1: Attachment,
        end2: Attachment,
        frame: ElementFrame,
        params: BushingParameters,
    ) -> Result<Self, EngineError> {
        let name = name.into();
        end1_on_body(&name, &end1.anchor)?;
        let p = &params;
        for (what, v, sign) in [
            ("stiffness", &p.stiffness, true),
            ("damping", &p.damping, true),
            ("rotational stiffness", &p.rotational_stiffness, true),
            ("rotational damping", &p.rotational_damping, true),
            ("free offset", &p.free_offset, false),
            ("free rotation", &p.free_rotation, false),
            ("preload", &p.preload, false),
            ("preload moment", &p.preload_moment, false),
            ("point 1", &end1.point, false),
            ("point 2", &end2.point, false),
        ] {
            check_vector(&name, what, v, sign)?;
        }
        check_axes(&name, &p.axes)?;
        Ok(Self::new_unchecked(name, end1, end2, frame, params))
    }

    /// As [`Self::new`] without the checks (the original [`crate::Bushing`] API).
    pub(crate) fn new_unchecked(
        name: String,
        end1: Attachment,
        end2: Attachment,
        frame: ElementFrame,
        params: BushingParameters,
    ) -> Self {
        let bodies = coupled_bodies(&[end1.anchor, end2.anchor], Some(&frame));
        let mut s = Self {
            name,
            bodies,
            end1,
            end2,
            frame,
            params,
            rotational: false,
            own_axes: false,
        };
        s.refresh();
        s
    }

    /// Recomputes what depends on the parameters (after changing `params`).
    pub fn refresh(&mut self) {
        let p = &self.params;
        self.own_axes = p.axes == Matrix3::identity();
        self.rotational = p.rotational_stiffness != Vector3::zeros()
            || p.rotational_damping != Vector3::zeros()
            || p.preload_moment != Vector3::zeros();
    }

    /// The element axes (columns, global) for the state in `ctx`: the
    /// frame's rotation times the parameters' axes. Always inlined: as a
    /// call (with [`ElementFrame::rotation`] no longer inlined into
    /// `evaluate`) it cost 0.5 % of the bogie KEC simulation's instructions.
    #[inline(always)]
    fn axes(&self, ctx: &ForceContext) -> Matrix3<f64> {
        // `R * I` would give `R` (up to the sign of zero entries).
        if self.own_axes {
            self.frame.rotation(ctx)
        } else {
            self.frame.rotation(ctx) * self.params.axes
        }
    }

    fn evaluate(&self, ctx: &ForceContext) -> Eval {
        let p = &self.params;
        let s1 = self.end1.state(ctx);
        let s2 = self.end2.state(ctx);
        let e = self.axes(ctx);
        let delta = s2.position - s1.position;
        let d = e.transpose() * delta - p.free_offset;
        let vrel = s2.velocity - s1.velocity;
        let v = match p.frame_terms {
            FrameTerms::Omitted => e.transpose() * vrel,
            FrameTerms::Included => {
                e.transpose() * (vrel - frame_omega(&self.frame, ctx).cross(&delta))
            }
        };
        let f_local = p.stiffness.component_mul(&d) + p.damping.component_mul(&v) + p.preload;
        let f = e * f_local;
        let (g, torque1) = if self.rotational {
            let (theta, jt, e2, theta_dot) =
                relative_rotation(ctx, &self.end1.anchor, &self.end2.anchor, &p.axes);
            let g = p
                .rotational_stiffness
                .component_mul(&(theta - p.free_rotation))
                + p.rotational_damping.component_mul(&theta_dot)
                + p.preload_moment;
            (g, e2 * (jt * g))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        Eval {
            f_local,
            f,
            delta,
            arm1: s1.arm,
            arm2: s2.arm,
            g,
            torque1,
        }
    }
}

impl ForceElement for GeneralBushing {
    crate::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let ev = self.evaluate(ctx);
        apply_force(out, ctx, &self.end1.anchor, &ev.arm1, &ev.f);
        apply_force(out, ctx, &self.end2.anchor, &ev.arm2, &(-ev.f));
        if self.params.frame_terms == FrameTerms::Included {
            let couple = ev.delta.cross(&ev.f);
            match self.frame {
                ElementFrame::Body(b) => apply_torque(out, ctx, &Anchor::Body(b), &couple),
                ElementFrame::AxleBox(b) => apply_torque(out, ctx, &Anchor::AxleBox(b), &couple),
                ElementFrame::Global | ElementFrame::TrackAt(_) => {}
            }
        }
        if self.rotational {
            apply_torque(out, ctx, &self.end1.anchor, &ev.torque1);
            apply_torque(out, ctx, &self.end2.anchor, &(-ev.torque1));
        }
        Ok(())
    }
    fn output_names(&self) -> Vec<OutputName> {
        let mut v = vec![
            OutputName::new("fx", "N"),
            OutputName::new("fy", "N"),
            OutputName::new("fz", "N"),
        ];
        if self.rotational {
            v.push(OutputName::new("mx", "N m"));
            v.push(OutputName::new("my", "N m"));
            v.push(OutputName::new("mz", "N m"));
        }
        v
    }
    /// Force on body 1 in the element axes, N (and, with rotational terms,
    /// the generalised moment `g` on body 1 in the element axes, N m).
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let ev = self.evaluate(ctx);
        out[..3].copy_from_slice(ev.f_local.as_slice());
        if self.rotational {
            out[3..6].copy_from_slice(ev.g.as_slice());
        }
    }
    /// `1/2 d^T K d + f0 . (d + d0)` plus the rotational analogue
    /// `1/2 (theta - theta0)^T Kr (theta - theta0) + m0 . theta`.
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        let p = &self.params;
        let s1 = self.end1.state(ctx);
        let s2 = self.end2.state(ctx);
        let e = self.axes(ctx);
        let x = e.transpose() * (s2.position - s1.position);
        let d = x - p.free_offset;
        let mut v = 0.5 * d.dot(&p.stiffness.component_mul(&d)) + p.preload.dot(&x);
        if self.rotational {
            let (theta, ..) = relative_rotation(ctx, &self.end1.anchor, &self.end2.anchor, &p.axes);
            let dt = theta - p.free_rotation;
            v += 0.5 * dt.dot(&p.rotational_stiffness.component_mul(&dt))
                + p.preload_moment.dot(&theta);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use crate::body::BodyHandle;

    fn q0() -> [f64; 12] {
        // Body a at s = 40 m (transition), body b nearby; both displaced and rotated.
        [
            40.0, 0.01, 0.9, 0.03, -0.2, 0.04, 40.5, -0.02, 0.5, -0.02, 0.7, -0.05,
        ]
    }
    fn qd0() -> [f64; 12] {
        [
            10.0, 0.1, -0.2, 0.3, 5.0, -0.1, 10.2, -0.1, 0.15, -0.2, 21.0, 0.25,
        ]
    }

    fn params(terms: FrameTerms) -> BushingParameters {
        BushingParameters {
            stiffness: Vector3::new(31.4e6, 3.9e6, 1.2e6),
            damping: Vector3::new(1.5e4, 2e3, 4e3),
            rotational_stiffness: Vector3::new(2e5, 5e4, 1e4),
            rotational_damping: Vector3::new(3e2, 1e2, 5e1),
            axes: super::super::rotation_from_vector(&Vector3::new(0.1, -0.3, 0.2)),
            free_offset: Vector3::new(0.001, -0.002, 0.003),
            free_rotation: Vector3::new(0.01, 0.0, -0.02),
            preload: Vector3::new(100.0, -50.0, 7000.0),
            preload_moment: Vector3::new(10.0, -5.0, 3.0),
            frame_terms: terms,
        }
    }

    fn make(a: BodyHandle, b: BodyHandle, terms: FrameTerms, stiff: bool) -> Box<dyn ForceElement> {
        let mut p = params(terms);
        if !stiff {
            p.stiffness = Vector3::zeros();
            p.rotational_stiffness = Vector3::zeros();
            p.preload = Vector3::zeros();
            p.preload_moment = Vector3::zeros();
        }
        Box::new(
            GeneralBushing::new(
                "b",
                Attachment::body(a, Vector3::new(0.5, 1.0, -0.3)),
                Attachment::axle_box(b, Vector3::new(0.0, 1.0, 0.1)),
                ElementFrame::Body(a),
                p,
            )
            .unwrap(),
        )
    }

    /// Hand calculation: a bushing between two bodies at rest with the
    /// frame aligned (body a unrotated on tangent track): force on body 1
    /// = K (p2 - p1 - d0) + f0 component by component.
    #[test]
    fn force_matches_hand_calculation() {
        // a above b by 0.3 m, b 4 mm to the left.
        let q = positions([5.0, 0.0, 0.80], [5.0, 0.004, 0.50]);
        let mut sys = two_bodies(&q, &[0.0; 12], |a, b| {
            Box::new(
                GeneralBushing::new(
                    "hand",
                    Attachment::body(a, Vector3::new(0.0, 1.0, -0.3)),
                    Attachment::body(b, Vector3::new(0.0, 1.0, 0.0)),
                    ElementFrame::Body(a),
                    BushingParameters {
                        stiffness: Vector3::new(8e6, 1e6, 2e6),
                        free_offset: Vector3::new(0.0, 0.0, 0.002),
                        preload: Vector3::new(0.0, 0.0, 500.0),
                        ..Default::default()
                    },
                )
                .unwrap(),
            )
        });
        let (qf, out) = generalized_forces(&mut sys, &q, &[0.0; 12], &[]);
        // d = (0, 0.004, 0) - (0, 0, 0.002): fy = 1e6 * 0.004 = 4000 N, fz = 2e6 * -0.002 + 500 = -3500 N.
        assert!(
            (out[0]).abs() < 1e-9 && (out[1] - 4000.0).abs() < 1e-6,
            "{out:?}"
        );
        assert!((out[2] + 3500.0).abs() < 1e-6, "{out:?}");
        // On tangent track the generalised y and z forces are the force components.
        assert!((qf[1] - 4000.0).abs() < 1e-6 && (qf[2] + 3500.0).abs() < 1e-6);
        assert!((qf[7] + 4000.0).abs() < 1e-6 && (qf[8] - 3500.0).abs() < 1e-6);
        // Roll moment on a about its centre: arm (0, 1, -0.3) x f (0, 4000, -3500):
        // x = 1 * -3500 - (-0.3) * 4000 = -2300 N m.
        assert!((qf[3] + 2300.0).abs() < 1e-6, "{qf:?}");
    }

    #[test]
    fn included_frame_terms_are_conservative_and_dissipative() {
        let mut sys = two_bodies(&q0(), &qd0(), |a, b| make(a, b, FrameTerms::Included, true));
        check_conservative(&mut sys, &q0(), &[], 1e-6);
        let mut sys = two_bodies(&q0(), &qd0(), |a, b| {
            make(a, b, FrameTerms::Included, false)
        });
        let p = power(&mut sys, &q0(), &qd0(), &[]);
        assert!(p < 0.0, "damping power {p}");
        // The pure-damping power is -(ddot^T C ddot + thetadot^T Cr thetadot):
        // scaling the velocities by 2 scales it by 4.
        let qd2 = qd0().map(|v| 2.0 * v);
        let p2 = power(&mut sys, &q0(), &qd2, &[]);
        assert!((p2 / p - 4.0).abs() < 1e-9, "{p2} vs {p}");
    }

    /// The paper's law leaves the couple `(p2 - p1) x f` unbalanced: the
    /// conservative check must fail for anisotropic stiffness (the test can
    /// tell the two laws apart) and pass for isotropic stiffness, no free
    /// offset, no preload (f parallel to p2 - p1).
    #[test]
    fn paper_law_is_conservative_only_for_isotropic_stiffness() {
        let mut sys = two_bodies(&q0(), &qd0(), |a, b| make(a, b, FrameTerms::Omitted, true));
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check_conservative(&mut sys, &q0(), &[], 1e-6)
        }));
        assert!(
            r.is_err(),
            "anisotropic paper law passed the conservative check"
        );
        let mut sys = two_bodies(&q0(), &qd0(), |a, b| {
            Box::new(
                GeneralBushing::new(
                    "iso",
                    Attachment::body(a, Vector3::new(0.5, 1.0, -0.3)),
                    Attachment::axle_box(b, Vector3::new(0.0, 1.0, 0.1)),
                    ElementFrame::Body(a),
                    BushingParameters {
                        stiffness: Vector3::repeat(2e6),
                        rotational_stiffness: Vector3::new(2e5, 5e4, 1e4),
                        ..Default::default()
                    },
                )
                .unwrap(),
            )
        });
        check_conservative(&mut sys, &q0(), &[], 1e-6);
        // Damping of the paper's law: -(v^T E C E^T v) <= 0.
        let mut sys = two_bodies(&q0(), &qd0(), |a, b| make(a, b, FrameTerms::Omitted, false));
        assert!(power(&mut sys, &q0(), &qd0(), &[]) < 0.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let a = BodyHandle(0);
        let mk = |p: BushingParameters| {
            GeneralBushing::new(
                "bad",
                Attachment::body(a, Vector3::zeros()),
                Attachment::track(a, Vector3::zeros()),
                ElementFrame::Body(a),
                p,
            )
        };
        let mut p = BushingParameters::default();
        p.stiffness.y = -1.0;
        assert!(mk(p).unwrap_err().to_string().contains("stiffness"));
        let mut p = BushingParameters::default();
        p.rotational_damping.x = f64::NAN;
        assert!(
            mk(p)
                .unwrap_err()
                .to_string()
                .contains("rotational damping")
        );
        let mut p = BushingParameters::default();
        p.axes[(0, 0)] = 1.1;
        assert!(mk(p).unwrap_err().to_string().contains("orthonormal"));
        let p = BushingParameters {
            axes: -Matrix3::identity(),
            ..Default::default()
        };
        assert!(mk(p).unwrap_err().to_string().contains("right-handed"));
        let e = GeneralBushing::new(
            "t",
            Attachment::track(a, Vector3::zeros()),
            Attachment::body(a, Vector3::zeros()),
            ElementFrame::Body(a),
            BushingParameters::default(),
        );
        assert!(e.unwrap_err().to_string().contains("end 1"));
    }
}
