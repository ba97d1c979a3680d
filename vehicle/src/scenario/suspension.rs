//! From a scenario's suspension element ([`SuspensionSpec`], file units) to
//! the engine's force element ([`engine::suspension`], SI).
//!
//! An element attached to a wheelset is attached to its non-rotating axle
//! box ([`Anchor::AxleBox`]): points, axes and outputs are in the wheelset's
//! frame without the spin angle (issue 16: on the spinning frame a bushing
//! with different axial and shear values alternated between them twice per
//! revolution). The element's axes are those of body1's anchor frame.

use engine::{
    Anchor, AntiRollBar, Attachment, BodyHandle, BumpStop, BumpStopSides, BushingParameters,
    ForceElement, ForceTable, FrameTerms, GeneralBushing, Rod, SeriesSpringDamper, TractionLink,
};
use nalgebra::{Matrix3, Vector3};

use crate::VehicleError;
use crate::scenario::schema::{AxesSpec, ElementSpec, SuspensionSpec};

/// What the mapping needs to know about a body named in a suspension element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyRef {
    /// Engine handle.
    pub handle: BodyHandle,
    /// Whether it is a wheelset (then the element uses its axle box).
    pub wheelset: bool,
}

fn axes(a: &AxesSpec) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        Vector3::from(a[0]),
        Vector3::from(a[1]),
        Vector3::from(a[2]),
    ])
}

fn anchor_of(r: BodyRef) -> Anchor {
    if r.wheelset {
        Anchor::AxleBox(r.handle)
    } else {
        Anchor::Body(r.handle)
    }
}

/// The engine element of one scenario suspension element; `lookup` maps a
/// body name to its handle (`track` is handled here: the track frame at
/// body1's arc length).
pub fn engine_element(
    spec: &SuspensionSpec,
    lookup: &dyn Fn(&str) -> Option<BodyRef>,
) -> Result<Box<dyn ForceElement>, VehicleError> {
    let name = spec.name.clone();
    let no_body = |which: &str, body: &str| VehicleError::Name {
        context: format!("suspension \"{name}\": {which}"),
        message: format!("no body \"{body}\""),
    };
    let b1 = lookup(&spec.body1).ok_or_else(|| no_body("body1", &spec.body1))?;
    let a1 = anchor_of(b1);
    let a2 = if spec.body2 == "track" {
        Anchor::Track(b1.handle)
    } else {
        anchor_of(lookup(&spec.body2).ok_or_else(|| no_body("body2", &spec.body2))?)
    };
    let end1 = Attachment {
        anchor: a1,
        point: Vector3::from(spec.point1_m),
    };
    let end2 = Attachment {
        anchor: a2,
        point: Vector3::from(spec.point2_m),
    };
    let frame = a1.frame();
    let element: Box<dyn ForceElement> = match &spec.element {
        ElementSpec::Bushing(b) => Box::new(GeneralBushing::new(
            name.clone(),
            end1,
            end2,
            frame,
            BushingParameters {
                stiffness: Vector3::from(b.k_n_per_m),
                damping: Vector3::from(b.c_n_s_per_m),
                rotational_stiffness: Vector3::from(b.k_rot_n_m_per_rad),
                rotational_damping: Vector3::from(b.c_rot_n_m_s_per_rad),
                axes: axes(&b.axes),
                free_offset: Vector3::from(b.free_offset_mm) * 1e-3,
                free_rotation: Vector3::zeros(),
                preload: Vector3::from(b.preload_kn) * 1e3,
                preload_moment: Vector3::zeros(),
                frame_terms: if b.formulation == "consistent" {
                    FrameTerms::Included
                } else {
                    FrameTerms::Omitted
                },
            },
        )?),
        ElementSpec::SeriesSpringDamper {
            k_n_per_m,
            c_n_s_per_m,
        } => Box::new(SeriesSpringDamper::new(
            Rod::new(name.clone(), end1, end2),
            *k_n_per_m,
            *c_n_s_per_m,
        )?),
        ElementSpec::BumpStop {
            axis,
            table_mm_kn,
            sides,
        } => {
            let pts: Vec<(f64, f64)> = table_mm_kn
                .iter()
                .map(|p| (p[0] * 1e-3, p[1] * 1e3))
                .collect();
            let table = ForceTable::new(&pts).map_err(|m| {
                VehicleError::invalid(
                    format!("suspension \"{name}\": table_mm_kn"),
                    m,
                    "a monotone force-deflection table of at least two points",
                )
            })?;
            let sides = match sides.as_str() {
                "positive" => BumpStopSides::Positive,
                "negative" => BumpStopSides::Negative,
                _ => BumpStopSides::Both,
            };
            Box::new(BumpStop::new(
                name.clone(),
                end1,
                end2,
                frame,
                Vector3::from(*axis),
                table,
                sides,
            )?)
        }
        ElementSpec::AntiRollBar {
            k_n_m_per_rad,
            c_n_m_s_per_rad,
            axes: ax,
        } => Box::new(AntiRollBar::new(
            name.clone(),
            a1,
            a2,
            axes(ax),
            *k_n_m_per_rad,
            *c_n_m_s_per_rad,
        )?),
        ElementSpec::TractionLink {
            k_n_per_m,
            c_n_s_per_m,
            free_length_m,
        } => Box::new(TractionLink::new(
            Rod::new(name.clone(), end1, end2),
            *k_n_per_m,
            *c_n_s_per_m,
            *free_length_m,
        )?),
    };
    Ok(element)
}

/// [`engine_element`] with the error naming the element.
pub fn engine_element_named(
    spec: &SuspensionSpec,
    lookup: &dyn Fn(&str) -> Option<BodyRef>,
) -> Result<Box<dyn ForceElement>, VehicleError> {
    engine_element(spec, lookup).map_err(|e| VehicleError::Element {
        name: spec.name.clone(),
        source: Box::new(e),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::parse_scenario;
    use crate::scenario::test_support::{FRAME, WHEELSET};
    use engine::{RigidBody, SystemBuilder};
    use integrators::OdeProblem;
    use std::path::Path;
    use wheel_rail::track::TrackBuilder;

    fn specs(extra: &str) -> Vec<SuspensionSpec> {
        let text = format!("{WHEELSET}{FRAME}{extra}");
        match parse_scenario(Path::new("t.toml"), &text) {
            Ok(s) => s.suspensions,
            Err(d) => panic!("{d:#?}"),
        }
    }

    /// Outputs of the element at two pitch (spin) angles of the wheelset
    /// and of the frame.
    fn outputs_at_pitch(spec: &SuspensionSpec, pitch: f64, frame_pitch: f64) -> Vec<f64> {
        let mut b = SystemBuilder::new(TrackBuilder::new().tangent(100.0).build().unwrap());
        let ws = b.add_body(
            RigidBody::new("wheelset", 1109.0, [605.9, 61.6, 605.9]),
            [10.0, 0.002, 0.461, 0.001, pitch, 0.003],
            [10.0, 0.0, 0.0, 0.0, 21.7, 0.0],
        );
        let fr = b.add_body(
            RigidBody::new("frame", 2000.0, [1000.0, 1500.0, 2000.0]),
            [10.0, 0.0, 0.6, 0.0, frame_pitch, 0.0],
            [10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        let lookup = |n: &str| match n {
            "wheelset" => Some(BodyRef {
                handle: ws,
                wheelset: true,
            }),
            "frame" => Some(BodyRef {
                handle: fr,
                wheelset: false,
            }),
            _ => None,
        };
        b.add_force_boxed(engine_element_named(spec, &lookup).unwrap());
        let mut sys = b.build().unwrap();
        let x = sys.initial_state(0.0).unwrap();
        let mut dx = vec![0.0; sys.dim()];
        sys.rhs_in_place(0.0, &x, &mut dx).unwrap();
        let mut out = vec![0.0; sys.output_names().len()];
        sys.outputs_in_place(&mut out);
        out
    }

    /// A primary bushing at y = 1 m from `body1` (point z `z1`, m) to
    /// `body2` (point z `z2`).
    fn primary(body1: &str, z1: f64, body2: &str, z2: f64) -> SuspensionSpec {
        specs(&format!(
            r#"
[[suspension]]
name = "primary"
body1 = "{body1}"
point1_m = [0.0, 1.0, {z1:?}]
body2 = "{body2}"
point2_m = [0.0, 1.0, {z2:?}]
kx_n_per_m = 31.391e6
ky_n_per_m = 3.884e6
kz_n_per_m = 1.22e6
"#
        ))
        .remove(0)
    }

    /// On a wheelset the element is attached to the axle box: its force
    /// does not change with the spin angle (on the spinning frame an
    /// anisotropic bushing's force would). The frame's own pitch does turn
    /// a frame-attached element.
    #[test]
    fn wheelset_elements_use_the_non_rotating_axle_box() {
        for (spec, on_frame) in [
            (primary("wheelset", 0.05, "track", 0.5), false),
            (primary("frame", -0.14, "wheelset", 0.0), true),
        ] {
            let a = outputs_at_pitch(&spec, 0.0, 0.0);
            let b = outputs_at_pitch(&spec, 1.1, 0.0);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-6 * (1.0 + x.abs()), "{a:?} vs {b:?}");
            }
            if on_frame {
                let c = outputs_at_pitch(&spec, 0.0, 0.01);
                assert!((a[0] - c[0]).abs() > 1.0, "{a:?} vs {c:?}");
            }
        }
    }

    /// Every element type maps to an engine element with its outputs.
    #[test]
    fn every_element_type_builds() {
        let s = specs(include_str!("testdata/every_element_type.toml"));
        assert_eq!(s.len(), 5);
        match &s[4].element {
            ElementSpec::TractionLink { free_length_m, .. } => {
                // Design distance: frame point at (0, 0, 0.3), track point at (-2, 0, 0.3).
                assert!((free_length_m - 2.0).abs() < 1e-12, "{free_length_m}");
            }
            e => panic!("{e:?}"),
        }
        match &s[0].element {
            ElementSpec::Bushing(b) => assert_eq!(b.k_n_per_m, [8e6, 1e6, 1e6]),
            e => panic!("{e:?}"),
        }
        let out = outputs_at_pitch(&s[0], 0.0, 0.0);
        assert_eq!(out.len(), 3);
        for sp in &s[1..] {
            let out = outputs_at_pitch(sp, 0.3, 0.0);
            assert!(out.iter().all(|v| v.is_finite()), "{}: {out:?}", sp.name);
        }
    }
}
