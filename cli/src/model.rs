//! From a [`Scenario`] to an engine [`System`]: profiles, placement, track,
//! bodies, suspension, driving constraints and the contact model of every
//! wheelset. Nothing here is specific to one vehicle: the wheelset and bogie
//! cases are two scenario files over the same parts.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use contact_kec::planar::table_from_clt;
use contact_kec::{
    CreepSettings, EquivalentProfile, EquivalentProfileOptions, KecConstraint, KecCreepForce,
    KecWheelset, NewtonOptions, RailIrregularity, Side,
};
use engine::{
    BodyHandle, Bushing, BushingEnd, ElementFrame, Gravity, PrescribedCoordinate, RigidBody,
    SimulationOptions, SolverChoice, System, SystemBuilder,
};
use integrators::SolverOptions;
use nalgebra::Vector3;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::creep::{PolachCreep, PolachParameters};
use wheel_rail::hertz::ElasticMaterial;
use wheel_rail::io::{LengthUnit, ProfileFileOptions, VerticalConvention, load_profile};
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;
use wheel_rail::profile::Profile;
use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

use crate::scenario::schema::{
    BodyKind, ContactMethod, ContactSpec, ProfileSpec, Scenario, SegmentSpec, WheelRailSpec,
};

/// Lateral range of the contact lookup table behind the KEC profiles, m.
/// S1002 on UIC60 reaches the flank at 6.26 mm; beyond about 9 mm the
/// flange climbs, so a wheelset leaving this range has derailed.
pub const KEC_TABLE_HALF_RANGE: f64 = 9e-3;
/// Sampling step of that table, m.
pub const KEC_TABLE_STEP: f64 = 0.02e-3;

/// One wheelset of the model and where its outputs live.
#[derive(Debug, Clone)]
pub struct WheelsetInfo {
    /// Body name.
    pub name: String,
    /// Engine handle.
    pub body: BodyHandle,
    /// Name of the contact force element (outputs are `ELEMENT.left.fn`, ...).
    pub contact_element: String,
    /// Handle of the contact force element (for its work counters).
    pub contact_handle: engine::ForceHandle,
}

/// A built model, ready to simulate.
pub struct Model {
    /// The multibody system.
    pub system: System,
    /// Integrator and output settings.
    pub options: SimulationOptions,
    /// Wheelsets in scenario order.
    pub wheelsets: Vec<WheelsetInfo>,
    /// Body names in scenario order.
    pub bodies: Vec<String>,
    /// The contact preset that was used (`kec`, `elastic-1`, ...).
    pub contact: String,
    /// The KEC wheelset geometry (shared by all wheelsets), if KEC is used.
    pub kec: Option<Arc<KecWheelset>>,
    /// Nominal rolling radius, m.
    pub r0: f64,
    /// Nadal's limit of the derailment quotient Y/Q for the wheel's flank
    /// angle and the scenario's friction: (tan g - mu) / (1 + mu tan g).
    pub nadal_limit: f64,
    /// Largest flank angle of the wheel profile (between flange tip and tread), rad.
    pub flank_angle: f64,
}

/// Largest flank angle of a wheel profile (z up, flange at negative y): the
/// steepest slope between the flange tip (lowest z) and the field side, rad.
pub fn flank_angle(wheel: &Profile) -> f64 {
    let (lo, hi) = wheel.y_range();
    let n = 4000;
    let ys: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let tip = ys
        .iter()
        .copied()
        .min_by(|a, b| wheel.height(*a).total_cmp(&wheel.height(*b)))
        .unwrap_or(lo);
    ys.iter()
        .filter(|y| **y > tip)
        .map(|y| wheel.slope(*y).abs().atan())
        .fold(0.0, f64::max)
}

/// Nadal's limit of Y/Q for flank angle `gamma` (rad) and friction `mu`.
pub fn nadal_limit(gamma: f64, mu: f64) -> f64 {
    (gamma.tan() - mu) / (1.0 + mu * gamma.tan())
}

/// Loads a profile named in a scenario (built-in name or file).
pub fn load_profile_spec(spec: &ProfileSpec, base: &Path) -> Result<Profile> {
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
    load_profile(&path, options).map_err(|e| {
        anyhow!(
            "profile \"{}\" is neither a built-in name (s1002, uic60) nor a readable profile file: {e}",
            spec.source
        )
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

/// The wheel-rail pair of a scenario.
pub fn wheel_rail_pair(s: &Scenario) -> Result<WheelRailPair> {
    let base = s.file.parent().unwrap_or(Path::new("."));
    let wheel = load_profile_spec(&s.wheel_rail.wheel, base).context("wheel_rail.wheel")?;
    let rail = load_profile_spec(&s.wheel_rail.rail, base).context("wheel_rail.rail")?;
    WheelRailPair::new(wheel, rail, placement_params(&s.wheel_rail))
        .map_err(|e| anyhow!("wheel_rail: {e}"))
}

/// The track of a scenario. Transitions run from the previous segment's
/// curvature and cant to the next one's.
pub fn track(s: &Scenario) -> Result<Track> {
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
                    anyhow!(
                        "track.segment[{}]: a transition needs a next segment",
                        i + 1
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
    let mut t = b.build().map_err(|e| anyhow!("track: {e}"))?;
    if let Some(p) = &s.track.irregularities {
        let irr = wheel_rail::irregularity::RailIrregularities::from_csv_file(p)
            .map_err(|e| anyhow!("track.irregularities: {e}"))?;
        t.set_irregularities(irr);
    }
    Ok(t)
}

/// KEC wheelset geometry (paper Sect. 3.3 and 5.1) for a scenario.
pub fn kec_wheelset(pair: &WheelRailPair, c: &ContactSpec) -> Result<KecWheelset> {
    let clt = ContactLookupTable::build(
        pair,
        -KEC_TABLE_HALF_RANGE,
        KEC_TABLE_HALF_RANGE,
        KEC_TABLE_STEP,
    )
    .map_err(|e| anyhow!("contact lookup table: {e}"))?;
    let table = table_from_clt(&clt, pair.placement()).map_err(|e| anyhow!("KEC table: {e}"))?;
    let mut o = EquivalentProfileOptions::default();
    o.regularization.forbidden_length = c.kec_forbidden_transition_mm * 1e-3;
    o.regularization.approach_length = c.kec_approach_transition_mm * 1e-3;
    o.regularization.clip_at_centre = c.kec_clip_at_centre;
    o.rounding_length = c.kec_kink_rounding_mm * 1e-3;
    o.jump_threshold = c.kec_jump_threshold_mm * 1e-3;
    let left = EquivalentProfile::build(&table, Side::Left, &o)
        .map_err(|e| anyhow!("KEC equivalent profile (left): {e}"))?;
    let right = EquivalentProfile::build(&table, Side::Right, &o)
        .map_err(|e| anyhow!("KEC equivalent profile (right): {e}"))?;
    KecWheelset::new(left, right).map_err(|e| anyhow!("KEC wheelset: {e}"))
}

/// Polach creep settings of a scenario.
pub fn creep_settings(c: &ContactSpec) -> Result<CreepSettings> {
    let steel = ElasticMaterial::new(c.young_gpa * 1e9, c.poisson)
        .map_err(|e| anyhow!("contact.young_gpa/poisson: {e}"))?;
    let params = PolachParameters {
        mu0: c.mu0,
        friction_ratio: c.polach_a,
        friction_decay: c.polach_b_s_per_m,
        k_a: c.polach_ka,
        k_s: c.polach_ks,
    };
    Ok(CreepSettings {
        wheel: steel,
        rail: steel,
        polach: PolachCreep::new(params).map_err(|e| anyhow!("contact (Polach): {e}"))?,
        min_relative_lateral_curvature: c.hertz_min_b_per_m,
        min_speed: c.min_speed_m_s,
        lift_off_force: c.kec_lift_off_kn * 1e3,
        split: c.kec_split,
    })
}

/// Stops a run when a wheelset has left the rails: its lateral displacement
/// exceeds `max_lateral` (the wheel is off the rail head) or its centre rises
/// by more than `max_rise` (the flange is above the rail: climbed) or drops
/// by more than `max_drop` (fell beside the rail). Adds no force.
#[derive(Debug, Clone)]
pub struct DerailmentGuard {
    name: String,
    bodies: [BodyHandle; 1],
    /// Nominal centre height (r0 above the rail tops), m.
    pub nominal_z: f64,
    /// Largest |y|, m.
    pub max_lateral: f64,
    /// Largest rise of the centre above nominal, m.
    pub max_rise: f64,
    /// Largest drop of the centre below nominal, m.
    pub max_drop: f64,
}

impl DerailmentGuard {
    /// The guard of a wheelset; limits from docs/assumptions.md: 25 mm lateral
    /// (beyond it the S1002 flange tip has passed the UIC60 head centre), a
    /// rise of 28 mm (the flange height), a drop of 10 mm.
    pub fn new(name: &str, body: BodyHandle, nominal_z: f64) -> Self {
        Self {
            name: name.to_string(),
            bodies: [body],
            nominal_z,
            max_lateral: 25e-3,
            max_rise: 28e-3,
            max_drop: 10e-3,
        }
    }
}

impl engine::ForceElement for DerailmentGuard {
    fn name(&self) -> &str {
        &self.name
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn add_forces_in_place(
        &mut self,
        ctx: &engine::ForceContext,
        _out: &mut engine::BodyWrenches,
    ) -> Result<(), engine::EngineError> {
        let q = ctx.body_q(self.bodies[0]);
        let (y, dz) = (q[1], q[2] - self.nominal_z);
        let why = if y.abs() > self.max_lateral {
            Some(format!(
                "|y| = {:.1} mm exceeds {:.0} mm: the wheel is off the rail head",
                y.abs() * 1e3,
                self.max_lateral * 1e3
            ))
        } else if dz > self.max_rise {
            Some(format!(
                "the centre rose {:.1} mm, more than the {:.0} mm flange height: the flange climbed the rail",
                dz * 1e3,
                self.max_rise * 1e3
            ))
        } else if dz < -self.max_drop {
            Some(format!(
                "the centre dropped {:.1} mm: the wheel fell beside the rail",
                -dz * 1e3
            ))
        } else {
            None
        };
        match why {
            None => Ok(()),
            Some(reason) => Err(engine::EngineError::ForceElement {
                time: ctx.t(),
                element: self.name.clone(),
                reason: format!(
                    "derailment at s = {:.2} m (y = {:.1} mm, z = {:+.1} mm): {reason}",
                    q[0],
                    y * 1e3,
                    dz * 1e3
                ),
                recoverable: false,
            }),
        }
    }
}

/// The 3D elastic contact (paper Eq. 14) of one wheelset.
pub fn elastic_contact(
    name: &str,
    body: BodyHandle,
    pair: &WheelRailPair,
    c: &ContactSpec,
) -> Result<contact_elastic::ElasticWheelsetContact> {
    let geometry = contact_elastic::ElasticGeometry::new(
        pair.wheel().clone(),
        pair.rail().clone(),
        *pair.placement().params(),
    )
    .map_err(|e| anyhow!("elastic contact geometry: {e}"))?;
    let kec_like = creep_settings(c)?;
    let settings = contact_elastic::ElasticContactSettings {
        normal: contact_elastic::NormalLaw::new(c.k_h, c.c_h)
            .map_err(|e| anyhow!("contact.k_h/c_h: {e}"))?,
        creep: contact_elastic::CreepSettings {
            wheel: kec_like.wheel,
            rail: kec_like.rail,
            polach: kec_like.polach,
            min_relative_lateral_curvature: kec_like.min_relative_lateral_curvature,
            min_speed: kec_like.min_speed,
            ..Default::default()
        },
        search: contact_elastic::SearchSettings::default(),
    };
    contact_elastic::ElasticWheelsetContact::new(name, body, geometry, settings)
        .map_err(|e| anyhow!("elastic contact: {e}"))
}

/// Builds the model of a scenario.
pub fn build(s: &Scenario) -> Result<Model> {
    let pair = wheel_rail_pair(s)?;
    let r0 = pair.placement().r0();
    let flank = flank_angle(pair.wheel());
    let v = s.motion.speed_m_s;
    let mut b = SystemBuilder::new(track(s)?);
    let kec = match s.contact.method {
        ContactMethod::Kec => Some(Arc::new(kec_wheelset(&pair, &s.contact)?)),
        ContactMethod::Elastic => None,
    };
    // Bodies first: their coordinates come first in the system (6 each).
    let mut handles = Vec::new();
    for body in &s.bodies {
        let s0 = s.motion.start_s_m + body.x_m;
        let y0 = body.y_mm * 1e-3;
        let yaw0 = body.yaw_mrad * 1e-3;
        let (z0, roll0, pitch_rate) = match body.kind {
            BodyKind::Wheelset => {
                let (zbar, roll) = match &kec {
                    Some(ws) => {
                        let mut x = ws.initial_guess(y0);
                        ws.solve_in_place(
                            y0,
                            &RailIrregularity::default(),
                            &mut x,
                            &NewtonOptions::default(),
                        )
                        .map_err(|e| {
                            anyhow!(
                                "body \"{}\": initial KEC contact at y = {} mm: {e}",
                                body.name,
                                body.y_mm
                            )
                        })?;
                        (x.zbar, x.roll)
                    }
                    None => {
                        let pc = pair.solve(y0).map_err(|e| {
                            anyhow!(
                                "body \"{}\": initial contact at y = {} mm: {e}",
                                body.name,
                                body.y_mm
                            )
                        })?;
                        // Start inside the rails by the Hertz penetration
                        // under the wheelset's own weight, (W / (2 k_h))^(2/3),
                        // so the equilibrium Newton below has a non-zero stiffness.
                        let w = body.mass_kg * s.gravity_m_s2;
                        let delta = (0.5 * w / s.contact.k_h).powf(2.0 / 3.0);
                        (pc.pose.z - delta, pc.pose.roll)
                    }
                };
                (body.height_m + zbar, roll, v / r0)
            }
            BodyKind::Rigid => (body.height_m, 0.0, 0.0),
        };
        let h = b.add_body(
            RigidBody::new(body.name.clone(), body.mass_kg, body.inertia_kg_m2),
            [s0, y0, z0, roll0, 0.0, yaw0],
            [v, 0.0, 0.0, 0.0, pitch_rate, 0.0],
        );
        handles.push(h);
    }
    let handle_of = |name: &str| -> Option<BodyHandle> {
        s.bodies
            .iter()
            .position(|b| b.name == name)
            .map(|i| handles[i])
    };
    b.add_force(Gravity::new(
        handles.clone(),
        Vector3::new(0.0, 0.0, -s.gravity_m_s2),
    ));
    for sus in &s.suspensions {
        let b1 = handle_of(&sus.body1)
            .ok_or_else(|| anyhow!("suspension {}: no body {}", sus.name, sus.body1))?;
        let p1 = Vector3::from(sus.point1_m);
        let end2 = if sus.body2 == "track" {
            BushingEnd::Track(Vector3::from(sus.point2_m))
        } else {
            let b2 = handle_of(&sus.body2)
                .ok_or_else(|| anyhow!("suspension {}: no body {}", sus.name, sus.body2))?;
            BushingEnd::Body(b2, Vector3::from(sus.point2_m))
        };
        if sus.axis != 'z' {
            bail!(
                "suspension {}: axis = \"{}\" is not supported yet (the bushing's axial direction is body1's z)",
                sus.name,
                sus.axis
            );
        }
        b.add_force(Bushing::new(
            sus.name.clone(),
            b1,
            p1,
            end2,
            ElementFrame::Body(b1),
            sus.k_axial_n_per_m,
            sus.k_shear_n_per_m,
            sus.c_axial_n_s_per_m,
            sus.c_shear_n_s_per_m,
        ));
    }
    // Driving constraints (no extra coordinates), then contact constraints.
    for (body, h) in s.bodies.iter().zip(&handles) {
        let driven = match s.motion.drive.as_str() {
            "all" => true,
            "wheelsets" => body.kind == BodyKind::Wheelset,
            _ => false,
        };
        if driven {
            b.add_constraint(PrescribedCoordinate::new(
                format!("{}.driving", body.name),
                *h,
                engine::Coord::S,
                s.motion.start_s_m + body.x_m,
                v,
            ));
        }
    }
    let mut wheelsets = Vec::new();
    for (body, h) in s.bodies.iter().zip(&handles) {
        if body.kind != BodyKind::Wheelset {
            continue;
        }
        let element = format!("{}.contact", body.name);
        let contact_handle = match &kec {
            Some(ws) => {
                let c = b.add_constraint(KecConstraint::new(
                    format!("{}.kec", body.name),
                    *h,
                    ws.clone(),
                    body.y_mm * 1e-3,
                ));
                b.add_force(KecCreepForce::new(
                    element.clone(),
                    *h,
                    ws.clone(),
                    c,
                    creep_settings(&s.contact)?,
                ))
            }
            None => b.add_force(elastic_contact(&element, *h, &pair, &s.contact)?),
        };
        b.add_force(DerailmentGuard::new(
            &format!("{}.derailment", body.name),
            *h,
            body.height_m,
        ));
        wheelsets.push(WheelsetInfo {
            name: body.name.clone(),
            body: *h,
            contact_element: element,
            contact_handle,
        });
    }
    let mut system = b.build().map_err(|e| anyhow!("building the model: {e}"))?;
    // Start in quasi-static equilibrium: rigid bodies settle on their
    // suspension (z, roll, pitch) and elastically supported wheelsets on their
    // contact penetration (z, roll); KEC wheelsets' z and roll are dependent.
    let mut eq_coords = Vec::new();
    for (body, h) in s.bodies.iter().zip(&handles) {
        let coords: &[engine::Coord] = match (body.kind, &kec) {
            (BodyKind::Rigid, _) => &[engine::Coord::Z, engine::Coord::Roll, engine::Coord::Pitch],
            (BodyKind::Wheelset, None) => &[engine::Coord::Z, engine::Coord::Roll],
            (BodyKind::Wheelset, Some(_)) => &[],
        };
        eq_coords.extend(coords.iter().map(|c| system.coordinate_index(*h, *c)));
    }
    if !eq_coords.is_empty() {
        let res = system
            .static_equilibrium(0.0, &eq_coords, 1e-6, 60)
            .map_err(|e| anyhow!("initial quasi-static equilibrium: {e}"))?;
        if res.is_nan() || res >= 1e-3 {
            bail!(
                "initial quasi-static equilibrium did not converge: residual acceleration {res:e} m/s^2"
            );
        }
    }
    let mut so = SolverOptions::with_tolerances(s.integrator.rtol, s.integrator.atol);
    so.max_step = s.integrator.max_step_s;
    so.max_order = s.integrator.max_order;
    so.initial_step = s.integrator.initial_step_s;
    so.ndf = s.integrator.method != "bdf";
    let mut options = SimulationOptions::new(s.end_time_s, s.output.interval_s, so);
    options.solver = if s.integrator.method == "dopri5" {
        SolverChoice::DormandPrince
    } else {
        SolverChoice::Ndf
    };
    Ok(Model {
        system,
        options,
        wheelsets,
        bodies: s.bodies.iter().map(|b| b.name.clone()).collect(),
        contact: s.contact.preset.clone(),
        kec,
        r0,
        nadal_limit: nadal_limit(flank, s.contact.mu0),
        flank_angle: flank,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s1002_flank_is_70_degrees_and_nadal_limit() {
        let g = flank_angle(&wheel_rail::builtin::s1002());
        assert!(
            (g.to_degrees() - 70.0).abs() < 0.05,
            "flank {} deg",
            g.to_degrees()
        );
        // tan 70 = 2.7475: (2.7475 - 0.3) / (1 + 0.3 * 2.7475) = 1.3416.
        assert!((nadal_limit(70f64.to_radians(), 0.3) - 1.3416).abs() < 1e-3);
    }
}
