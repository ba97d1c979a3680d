//! From a [`Scenario`] (file units) to a [`VehicleBuilder`] (SI): profiles,
//! placement, track, contact model, creep law, bodies, suspension, motion,
//! integrator. Nothing here is specific to one vehicle.

use std::path::Path;
use std::sync::Arc;

use wheel_rail::creep::PolachParameters;
use wheel_rail::hertz::ElasticMaterial;
use wheel_rail::io::{LengthUnit, ProfileFileOptions, VerticalConvention, load_profile};
use wheel_rail::placement::PlacementParams;
use wheel_rail::profile::Profile;
use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

use super::schema::{
    BodyKind, ContactMethod, ContactSpec, ProfileSpec, Scenario, SegmentSpec, WheelRailSpec,
};
use crate::VehicleError;
use crate::builder::{Body, Drive, Method, SimulationSettings, VehicleBuilder, Wheelset};
use crate::contact::{ContactModel, CreepLaw, ElasticSettings, KecSettings, WheelRail};

/// Loads a profile named in a scenario (built-in name or file relative to `base`).
pub fn load_profile_spec(
    spec: &ProfileSpec,
    base: &Path,
    what: &str,
) -> Result<Profile, VehicleError> {
    if let Some(p) = wheel_rail::builtin::by_name(&spec.source) {
        return Ok(p);
    }
    let path = {
        let p = Path::new(&spec.source);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    let options = ProfileFileOptions {
        vertical: spec.z_down.map(|d| {
            if d {
                VerticalConvention::Down
            } else {
                VerticalConvention::Up
            }
        }),
        unit: spec.units.as_deref().map(|u| {
            if u == "m" {
                LengthUnit::Metre
            } else {
                LengthUnit::Millimetre
            }
        }),
    };
    load_profile(&path, options).map_err(|source| VehicleError::Profile {
        what: format!(
            "{what}: \"{}\" is neither a built-in name (s1002, uic60) nor a readable profile file",
            spec.source
        ),
        source,
    })
}

/// Placement parameters (SI) from the scenario's `[wheel_rail]` table.
pub fn placement_params(wr: &WheelRailSpec) -> PlacementParams {
    PlacementParams {
        r0: wr.r0_mm * 1e-3,
        back_to_back: wr.back_to_back_mm * 1e-3,
        flange_back_y: wr.flange_back_mm * 1e-3,
        gauge: wr.gauge_mm * 1e-3,
        gauge_depth: wr.gauge_depth_mm * 1e-3,
        cant: if wr.rail_cant_1_in > 0.0 {
            (1.0 / wr.rail_cant_1_in).atan()
        } else {
            0.0
        },
    }
}

/// The placed wheel-rail pair of a scenario.
pub fn wheel_rail(s: &Scenario) -> Result<Arc<WheelRail>, VehicleError> {
    let base = s.file.parent().unwrap_or(Path::new("."));
    let wheel = load_profile_spec(&s.wheel_rail.wheel, base, "wheel_rail.wheel")?;
    let rail = load_profile_spec(&s.wheel_rail.rail, base, "wheel_rail.rail")?;
    WheelRail::new(wheel, rail, placement_params(&s.wheel_rail))
}

/// The track of a scenario. Transitions run from the previous segment's
/// curvature and cant to the next one's.
pub fn track(s: &Scenario) -> Result<Track, VehicleError> {
    // Distance between the rails' running points, for cant in mm (EN 13803: 1500 mm).
    let rail_distance = (s.wheel_rail.gauge_mm + 65.0) * 1e-3;
    let signed = |seg: &SegmentSpec| -> (f64, f64) {
        match seg {
            SegmentSpec::Curve {
                radius_m,
                left,
                cant_mm,
                ..
            } => {
                let dir = if *left {
                    CurveDirection::Left
                } else {
                    CurveDirection::Right
                };
                let phi = wheel_rail::track::superelevation_angle(cant_mm * 1e-3, rail_distance);
                (dir.curvature(*radius_m), dir.cant(phi))
            }
            _ => (0.0, 0.0),
        }
    };
    let mut b = TrackBuilder::new();
    for (i, seg) in s.track.segments.iter().enumerate() {
        b = match seg {
            SegmentSpec::Tangent { length_m } => b.tangent(*length_m),
            SegmentSpec::Transition { length_m } => {
                let next = s.track.segments.get(i + 1).ok_or_else(|| {
                    VehicleError::invalid(
                        format!("track.segment[{}]", i + 1),
                        "a transition as the last segment",
                        "a next segment for the transition to lead into",
                    )
                })?;
                let (k, c) = signed(next);
                b.transition_signed(*length_m, k, c)
            }
            SegmentSpec::Curve { length_m, .. } => {
                let (k, c) = signed(seg);
                b.curve_signed(*length_m, k, c)
            }
        };
    }
    let mut t = b.build().map_err(|source| VehicleError::Track { source })?;
    if let Some(p) = &s.track.irregularities {
        let irr = wheel_rail::irregularity::RailIrregularities::from_csv_file(p)
            .map_err(|source| VehicleError::Track { source })?;
        t.set_irregularities(irr);
    }
    Ok(t)
}

/// The contact model of a scenario's `[contact]` table.
pub fn contact_model(c: &ContactSpec) -> Result<ContactModel, VehicleError> {
    Ok(match c.method {
        ContactMethod::Kec => {
            let mut k = KecSettings::with_regularization(
                c.kec_forbidden_transition_mm * 1e-3,
                c.kec_approach_transition_mm * 1e-3,
            );
            k.profile.regularization.clip_at_centre = c.kec_clip_at_centre;
            if c.kec_tread_forbidden_transition_mm.is_finite()
                && c.kec_tread_approach_transition_mm.is_finite()
            {
                k.profile.regularization.tread_jump_lengths = Some((
                    c.kec_tread_forbidden_transition_mm * 1e-3,
                    c.kec_tread_approach_transition_mm * 1e-3,
                ));
            }
            k.profile.rounding_length = c.kec_kink_rounding_mm * 1e-3;
            k.profile.jump_threshold = c.kec_jump_threshold_mm * 1e-3;
            k.lift_off_force = c.kec_lift_off_kn * 1e3;
            k.landing_restitution = c.kec_landing_restitution;
            k.split = c.kec_split;
            ContactModel::Kec(k)
        }
        ContactMethod::Elastic => {
            let mut e =
                ElasticSettings::new(contact_elastic::NormalLaw::new(c.k_h, c.c_h).map_err(
                    |source| VehicleError::Elastic {
                        what: "contact.k_h/c_h".into(),
                        source,
                    },
                )?);
            e = e.with_rescan_interval(c.elastic_rescan_interval);
            ContactModel::Elastic(e)
        }
    })
}

/// The creep law of a scenario's `[contact]` table.
pub fn creep_law(c: &ContactSpec) -> Result<CreepLaw, VehicleError> {
    let material = ElasticMaterial::new(c.young_gpa * 1e9, c.poisson).map_err(|e| {
        VehicleError::invalid("contact.young_gpa/poisson", e, "E > 0 and 0 <= nu < 0.5")
    })?;
    Ok(CreepLaw {
        polach: PolachParameters {
            mu0: c.mu0,
            friction_ratio: c.polach_a,
            friction_decay: c.polach_b_s_per_m,
            k_a: c.polach_ka,
            k_s: c.polach_ks,
        },
        material,
        min_relative_lateral_curvature: c.hertz_min_b_per_m,
        min_speed: c.min_speed_m_s,
    })
}

/// The vehicle builder of a scenario, with the wheel-rail set-up `wr`
/// (from [`wheel_rail()`], or shared between scenarios with the same pair).
pub fn vehicle_with(s: &Scenario, wr: Arc<WheelRail>) -> Result<VehicleBuilder, VehicleError> {
    let mut b = VehicleBuilder::new(s.name.clone(), track(s)?, wr, s.motion.speed_m_s)
        .contact(contact_model(&s.contact)?)
        .creep(creep_law(&s.contact)?)
        .gravity(s.gravity_m_s2)
        .start_at(s.motion.start_s_m)
        .drive(match s.motion.drive.as_str() {
            "all" => Drive::All,
            "none" => Drive::None,
            _ => Drive::Wheelsets,
        })
        .simulation(SimulationSettings {
            end_time: s.end_time_s,
            method: match s.integrator.method.as_str() {
                "bdf" => Method::Bdf,
                "dopri5" => Method::DormandPrince,
                _ => Method::Ndf,
            },
            rtol: s.integrator.rtol,
            atol: s.integrator.atol,
            max_step: s.integrator.max_step_s,
            max_order: s.integrator.max_order,
            initial_step: s.integrator.initial_step_s,
            output_interval: s.output.interval_s,
            summary_window: s.output.summary_window_s,
        });
    let mut handles = Vec::new();
    for body in &s.bodies {
        let y = body.y_mm * 1e-3;
        let yaw = body.yaw_mrad * 1e-3;
        handles.push(match body.kind {
            BodyKind::Wheelset => b.add_wheelset(Wheelset {
                height: Some(body.height_m),
                ..Wheelset::new(body.name.clone(), body.mass_kg, body.inertia_kg_m2)
                    .at(body.x_m)
                    .displaced(y, yaw)
            }),
            BodyKind::Rigid => b.add_body(
                Body::new(
                    body.name.clone(),
                    body.mass_kg,
                    body.inertia_kg_m2,
                    body.height_m,
                )
                .at(body.x_m)
                .displaced(y, yaw),
            ),
        });
    }
    for sus in &s.suspensions {
        let lookup = |n: &str| {
            let i = s.bodies.iter().position(|b| b.name == n)?;
            Some(super::suspension::BodyRef {
                handle: handles[i],
                wheelset: s.bodies[i].kind == BodyKind::Wheelset,
            })
        };
        b.add_force_boxed(super::suspension::engine_element_named(sus, &lookup)?);
    }
    Ok(b)
}

/// The vehicle builder of a scenario (profiles read from the scenario's
/// `[wheel_rail]` table).
pub fn vehicle(s: &Scenario) -> Result<VehicleBuilder, VehicleError> {
    vehicle_with(s, wheel_rail(s)?)
}
