//! One wheelset in contact at a prescribed pose, as contact benchmarks pose
//! it (the library call behind `railkec contact`).
//!
//! Given the wheelset's lateral shift, yaw, forward speed, lateral and yaw
//! velocities, and either its vertical position and roll or a vertical load
//! per wheel, [`PrescribedContact::solve_pose`] finds every contact patch
//! ([`crate::ContactSearch`], cold search at every evaluation so the result
//! does not depend on the order of the poses) and per patch:
//!
//! 1. the normal force: Hertz, `N = K(A, B, E*) delta^1.5` with the
//!    stiffness of the patch's own relative curvatures
//!    ([`HertzGeometry::stiffness`]), or paper Eq. 14 ([`NormalLaw`], its
//!    damping term with the penetration rate of the prescribed motion);
//! 2. the Hertz ellipse for that force (semi-axes, maximum pressure,
//!    approach) from the principal curvatures, wheel `cos(gamma)/r` and
//!    profile curvature, rail profile curvature, rail longitudinal 0, with
//!    the relative lateral curvature raised to
//!    [`PrescribedSettings::min_relative_lateral_curvature`] where the
//!    profiles are (nearly) conformal, as in [`crate::ElasticWheelsetContact`];
//! 3. the creepages of the wheel's rigid-body motion at its deepest surface
//!    point (as [`crate::ElasticWheelsetContact`]: pure rolling of a wheel of
//!    radius r at V = Omega r has zero longitudinal creepage), in
//!    patch axes (x: track X projected on the tangent plane, y = n x x,
//!    n out of the rail into the wheel) and the Polach forces and spin moment
//!    on the wheel ([`PolachCreep`]).
//!
//! # Unknowns solved
//!
//! * [`VerticalSpec::Load`]: the axle height `z` so that the two wheels
//!   together carry `2 Q` vertically, roll fixed;
//! * [`VerticalSpec::EqualLoad`]: `z` and roll so that each wheel carries
//!   `Q` (to [`PrescribedSettings::tolerance`], relative);
//! * [`PitchSpec::FreeRolling`]: the pitch rate (spin about the axle) for
//!   which the moment of all contact forces about the axle vanishes.
//!
//! The vertical load of a wheel is the track-Z component of the sum of its
//! patch forces (normal and tangential) acting on the wheel. The unknowns
//! are found together by Newton's method with a forward-difference Jacobian
//! and step limits (0.1 mm, 2 mrad, 5 % of V/r0).
//!
//! # Motion
//!
//! Velocity of the wheelset centre `(V, v_y, 0)` (track axes), angular
//! velocity `Omega a + psi_dot e_Z` with `a` the axle direction (wheelset Y
//! axis in track axes) and `Omega` the pitch rate (positive: rolling forward,
//! `V / r0` for pure rolling of the nominal radius).

use nalgebra::Vector3;
use wheel_rail::creep::{
    ContactFrame, CreepSettings, Creepages, PatchLaw, PolachCreep, PolachParameters,
    TangentialForces,
};
use wheel_rail::hertz::{ElasticMaterial, HertzContact, HertzGeometry, PrincipalCurvatures};
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use crate::geometry::{ElasticGeometry, WheelsetPose3d};
use crate::search::{ContactGeometry, ContactSearch, SearchSettings, WheelsetZones};
use crate::{ElasticError, NormalLaw, WheelsetMotion};

/// The normal-force model of a patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalModel {
    /// Hertz: `N = K(A, B, E*) delta^1.5` with each patch's relative
    /// curvatures (Johnson 1985, Sect. 4.2).
    Hertz,
    /// Paper Eq. 14 with a fixed `k_h` (and `c_h`).
    Eq14(NormalLaw),
}

/// How the vertical position and roll of the wheelset are given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VerticalSpec {
    /// Fixed pose: axle height above the track plane `z` (m, nominally r0)
    /// and roll (rad, positive: left wheel up).
    Fixed {
        /// Axle height, track frame, m.
        z: f64,
        /// Roll, rad.
        roll: f64,
    },
    /// Vertical load per wheel `load` (N): `z` solved so that both wheels
    /// together carry `2 load`, at fixed roll (rad).
    Load {
        /// Vertical load per wheel, N.
        load: f64,
        /// Roll, rad.
        roll: f64,
    },
    /// Vertical load per wheel `load` (N) on each wheel: `z` and roll solved.
    EqualLoad {
        /// Vertical load per wheel, N.
        load: f64,
        /// Starting roll, rad.
        roll_guess: f64,
    },
}

/// How the pitch rate (spin about the axle) is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PitchSpec {
    /// Prescribed pitch rate, rad/s (positive: rolling forward).
    Rate(f64),
    /// The pitch rate for which the moment of the contact forces about the
    /// axle vanishes.
    FreeRolling,
}

/// A prescribed wheelset pose and motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSpec {
    /// Lateral shift of the wheelset centre, track frame, m (positive left).
    pub y: f64,
    /// Yaw angle, rad (positive: nose to the left).
    pub yaw: f64,
    /// Vertical position or load.
    pub vertical: VerticalSpec,
    /// Starting axle height for the load solve, m (ignored for
    /// [`VerticalSpec::Fixed`]); e.g. r0 plus the rigid-contact rise.
    pub z_guess: f64,
    /// Forward speed V, track X, m/s.
    pub speed: f64,
    /// Pitch rate.
    pub pitch: PitchSpec,
    /// Lateral velocity of the wheelset centre, track Y, m/s.
    pub lateral_velocity: f64,
    /// Yaw rate about track Z, rad/s.
    pub yaw_rate: f64,
}

/// Settings of a [`PrescribedContact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrescribedSettings {
    /// Normal-force model.
    pub normal: NormalModel,
    /// Wheel material.
    pub wheel: ElasticMaterial,
    /// Rail material.
    pub rail: ElasticMaterial,
    /// Polach's creep law.
    pub polach: PolachCreep,
    /// Smallest relative lateral curvature B of a Hertz ellipse, 1/m
    /// (default 1.0, as [`crate::CreepSettings`]).
    pub min_relative_lateral_curvature: f64,
    /// Contact search settings (default: those of [`SearchSettings`] with a
    /// 0.2 mm coarse scan, so that a cold search does not miss a narrow
    /// penetrating zone between two scan points).
    pub search: SearchSettings,
    /// Relative tolerance of the load and free-rolling residuals (default 1e-7).
    pub tolerance: f64,
    /// Newton iteration limit (default 60).
    pub max_iterations: u32,
}

impl PrescribedSettings {
    /// The materials, Polach's law and the curvature floor as the patch
    /// settings every contact model shares (the rolling speed floor is the
    /// library default; the prescribed pose gives its own speed).
    pub fn creep_settings(&self) -> CreepSettings {
        CreepSettings {
            wheel: self.wheel,
            rail: self.rail,
            polach: self.polach,
            min_relative_lateral_curvature: self.min_relative_lateral_curvature,
            ..CreepSettings::default()
        }
    }
}

impl Default for PrescribedSettings {
    /// Hertz normal force, the Manchester benchmark's materials
    /// (G = 82 GPa, nu = 0.28) and mu = 0.3 (Polach, constant friction).
    fn default() -> Self {
        let steel = ElasticMaterial::from_shear_modulus(82e9, 0.28)
            .expect("82 GPa, 0.28 is a valid material");
        Self {
            normal: NormalModel::Hertz,
            wheel: steel,
            rail: steel,
            polach: PolachCreep {
                params: PolachParameters::constant_friction(0.3),
            },
            min_relative_lateral_curvature: 1.0,
            search: SearchSettings {
                scan_step: 2e-4,
                ..SearchSettings::default()
            },
            tolerance: 1e-7,
            max_iterations: 60,
        }
    }
}

/// One contact patch of a solved pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchSolution {
    /// The wheel.
    pub side: Side,
    /// Index of the patch on its wheel, 0 = tread (field side) first.
    pub index: usize,
    /// Geometry at the point of maximum interpenetration (track frame;
    /// profile coordinates of each profile; angle as `railkec clt`).
    pub geometry: ContactGeometry,
    /// Hertz relative curvatures `(A, B)` used (B possibly raised to the
    /// minimum), patch axes, 1/m.
    pub relative_curvature: (f64, f64),
    /// Normal force on the wheel, N.
    pub normal_force: f64,
    /// Hertz ellipse for the normal force (a along the rolling direction).
    pub hertz: HertzContact,
    /// Patch axes, track frame.
    pub frame: ContactFrame,
    /// Creepages of the wheel relative to the rail, patch axes.
    pub creepages: Creepages,
    /// Polach creep forces and spin moment on the wheel, patch axes (N, N m).
    pub tangential: TangentialForces,
    /// Total force on the wheel (normal + tangential), track axes, N.
    pub force: Vector3<f64>,
    /// Spin moment on the wheel about the contact point, track axes, N m.
    pub moment: Vector3<f64>,
}

/// Totals of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelTotals {
    /// Sum of the patch forces on the wheel, track axes, N.
    pub force: Vector3<f64>,
    /// Moment of the patch forces and spin moments about the wheelset
    /// centre, track axes, N m.
    pub moment: Vector3<f64>,
    /// Sum of the normal forces, N.
    pub normal_force: f64,
}

/// The solution of one prescribed pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSolution {
    /// The pose (z and roll as solved).
    pub pose: WheelsetPose3d,
    /// The wheelset motion (pitch rate as solved).
    pub motion: WheelsetMotion,
    /// Pitch rate about the axle, rad/s.
    pub pitch_rate: f64,
    /// Patches, left wheel first, each wheel tread first.
    pub patches: Vec<PatchSolution>,
    /// Left wheel totals.
    pub left: WheelTotals,
    /// Right wheel totals.
    pub right: WheelTotals,
    /// Newton iterations spent.
    pub iterations: u32,
    /// Largest relative residual at the end (0 when nothing was solved).
    pub residual: f64,
}

impl PoseSolution {
    /// Totals of one wheel.
    pub fn wheel(&self, side: Side) -> &WheelTotals {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

/// The prescribed-pose contact solver of one wheelset.
#[derive(Debug, Clone)]
pub struct PrescribedContact {
    search: ContactSearch,
    settings: PrescribedSettings,
    /// The patch pipeline of the settings' materials and laws.
    law: PatchLaw,
    zones: WheelsetZones,
}

struct Eval {
    patches: Vec<PatchSolution>,
    left: WheelTotals,
    right: WheelTotals,
    axle_moment: f64,
}

impl PrescribedContact {
    /// A solver for `geometry` with `settings`. Errors: invalid settings.
    pub fn new(
        geometry: ElasticGeometry,
        settings: PrescribedSettings,
    ) -> Result<Self, ElasticError> {
        settings.polach.params.validate()?;
        if let NormalModel::Eq14(law) = settings.normal {
            NormalLaw::new(law.k_h, law.c_h)?;
        }
        let c = settings.min_relative_lateral_curvature;
        if !(c.is_finite() && c > 0.0) {
            return Err(ElasticError::InvalidInput {
                field: "min_relative_lateral_curvature".into(),
                message: format!("expected a positive curvature in 1/m, found {c}"),
            });
        }
        if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
            return Err(ElasticError::InvalidInput {
                field: "tolerance".into(),
                message: format!("expected a positive number, found {}", settings.tolerance),
            });
        }
        Ok(Self {
            search: ContactSearch::new(geometry, settings.search)?,
            law: PatchLaw::new(settings.creep_settings()),
            settings,
            zones: WheelsetZones::default(),
        })
    }

    /// The geometry.
    pub fn geometry(&self) -> &ElasticGeometry {
        self.search.geometry()
    }

    /// The settings.
    pub fn settings(&self) -> &PrescribedSettings {
        &self.settings
    }

    /// Solves one prescribed pose (module docs).
    ///
    /// Errors: non-finite or out-of-range input (`InvalidInput`), a failed
    /// contact search, or a load / free-rolling solve that does not converge
    /// (`InvalidInput` with field `pose`, naming the residual).
    pub fn solve_pose(&mut self, spec: &PoseSpec) -> Result<PoseSolution, ElasticError> {
        let finite = [
            spec.y,
            spec.yaw,
            spec.z_guess,
            spec.speed,
            spec.lateral_velocity,
            spec.yaw_rate,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Err(ElasticError::NonFinite {
                what: "prescribed pose",
            });
        }
        let r0 = self.geometry().placement().r0();
        let (z0, roll0, load, solve_z, solve_roll) = match spec.vertical {
            VerticalSpec::Fixed { z, roll } => (z, roll, 0.0, false, false),
            VerticalSpec::Load { load, roll } => (spec.z_guess, roll, load, true, false),
            VerticalSpec::EqualLoad { load, roll_guess } => {
                (spec.z_guess, roll_guess, load, true, true)
            }
        };
        if !(z0.is_finite() && roll0.is_finite()) {
            return Err(ElasticError::NonFinite {
                what: "prescribed pose",
            });
        }
        if solve_z && !(load.is_finite() && load > 0.0) {
            return Err(ElasticError::InvalidInput {
                field: "load".into(),
                message: format!("expected a positive vertical load per wheel in N, found {load}"),
            });
        }
        let (pitch0, solve_pitch) = match spec.pitch {
            PitchSpec::Rate(w) => {
                if !w.is_finite() {
                    return Err(ElasticError::NonFinite { what: "pitch rate" });
                }
                (w, false)
            }
            PitchSpec::FreeRolling => (spec.speed / r0, true),
        };
        // Unknowns: [z, roll, pitch rate], active ones only.
        let mut x = [z0, roll0, pitch0];
        let active = [solve_z, solve_roll, solve_pitch];
        let idx: Vec<usize> = (0..3).filter(|&i| active[i]).collect();
        let force_scale = if solve_z { load } else { 1e4 };
        let residuals = |e: &Eval| -> [f64; 3] {
            let fl = e.left.force.z;
            let fr = e.right.force.z;
            let mut r = [0.0; 3];
            if solve_roll {
                r[0] = (fl - load) / force_scale;
                r[1] = (fr - load) / force_scale;
            } else if solve_z {
                r[0] = (fl + fr - 2.0 * load) / (2.0 * force_scale);
            }
            if solve_pitch {
                r[2] = e.axle_moment / (force_scale * r0);
            }
            r
        };
        let rows: Vec<usize> = {
            let mut v = Vec::new();
            if solve_z {
                v.push(0);
            }
            if solve_roll {
                v.push(1);
            }
            if solve_pitch {
                v.push(2);
            }
            v
        };
        let n = idx.len();
        let mut iterations = 0;
        let mut e = self.evaluate(spec, &x)?;
        if solve_z {
            // Lower the wheelset until it carries some load (each wheel with
            // equal load), so the Jacobian is regular.
            let carries = |e: &Eval| {
                if solve_roll {
                    e.left.force.z.min(e.right.force.z) > 1e-2 * load
                } else {
                    e.left.force.z + e.right.force.z > 2e-2 * load
                }
            };
            let mut k = 0;
            while !carries(&e) {
                k += 1;
                if k > 1000 {
                    return Err(ElasticError::InvalidInput {
                        field: "pose".into(),
                        message: format!(
                            "no load-carrying contact within 20 mm below z = {} m at y = {} m",
                            z0, spec.y
                        ),
                    });
                }
                x[0] -= 2e-5;
                e = self.evaluate(spec, &x)?;
            }
        }
        let mut residual = 0.0;
        if n > 0 {
            let steps = [1e-8, 1e-8, 1e-7 * (spec.speed.abs() / r0).max(1e-3)];
            let limits = [1e-4, 2e-3, 0.05 * (spec.speed.abs() / r0).max(1e-3)];
            loop {
                let r = residuals(&e);
                residual = rows.iter().map(|&i| r[i].abs()).fold(0.0, f64::max);
                if residual < self.settings.tolerance {
                    break;
                }
                if iterations >= self.settings.max_iterations {
                    return Err(ElasticError::InvalidInput {
                        field: "pose".into(),
                        message: format!(
                            "the load / free-rolling solve did not converge in {iterations} \
                             iterations at y = {} m, yaw = {} rad (relative residual {residual:.3e})",
                            spec.y, spec.yaw
                        ),
                    });
                }
                iterations += 1;
                // Forward-difference Jacobian (rows x active unknowns).
                let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
                for (c, &j) in idx.iter().enumerate() {
                    let mut xp = x;
                    xp[j] += steps[j];
                    let rp = residuals(&self.evaluate(spec, &xp)?);
                    for (rr, &i) in rows.iter().enumerate() {
                        jac[(rr, c)] = (rp[i] - r[i]) / steps[j];
                    }
                }
                let rhs = nalgebra::DVector::from_iterator(n, rows.iter().map(|&i| -r[i]));
                let Some(dx) = jac.clone().lu().solve(&rhs) else {
                    return Err(ElasticError::InvalidInput {
                        field: "pose".into(),
                        message: format!(
                            "singular Jacobian of the load / free-rolling solve at y = {} m \
                             (a wheel without contact cannot carry its load)",
                            spec.y
                        ),
                    });
                };
                // Step limits, scaled uniformly to keep the direction.
                let mut scale: f64 = 1.0;
                for (c, &j) in idx.iter().enumerate() {
                    if dx[c].abs() > limits[j] {
                        scale = scale.min(limits[j] / dx[c].abs());
                    }
                }
                // Backtracking on the residual norm (contact zones appearing
                // or vanishing make the residual kinked).
                let norm = |r: &[f64; 3]| rows.iter().map(|&i| r[i] * r[i]).sum::<f64>().sqrt();
                let n0 = norm(&r);
                let mut alpha = scale;
                let mut best: Option<([f64; 3], Eval, f64)> = None;
                for _ in 0..12 {
                    let mut xt = x;
                    for (c, &j) in idx.iter().enumerate() {
                        xt[j] += alpha * dx[c];
                    }
                    let et = self.evaluate(spec, &xt)?;
                    let nt = norm(&residuals(&et));
                    let better = best.as_ref().is_none_or(|b| nt < b.2);
                    if better {
                        best = Some((xt, et, nt));
                    }
                    if nt < (1.0 - 1e-4 * alpha) * n0 {
                        break;
                    }
                    alpha *= 0.5;
                }
                let (xt, et, _) = best.expect("at least one trial step");
                x = xt;
                e = et;
            }
        }
        let pose = WheelsetPose3d {
            y: spec.y,
            z: x[0],
            roll: x[1],
            yaw: spec.yaw,
        };
        Ok(PoseSolution {
            pose,
            motion: self.motion(spec, &pose, x[2]),
            pitch_rate: x[2],
            patches: e.patches,
            left: e.left,
            right: e.right,
            iterations,
            residual,
        })
    }

    fn motion(&self, spec: &PoseSpec, pose: &WheelsetPose3d, pitch_rate: f64) -> WheelsetMotion {
        let (sr, cr) = pose.roll.sin_cos();
        let (sy, cy) = pose.yaw.sin_cos();
        let axle = Vector3::new(-sy * cr, cy * cr, sr);
        WheelsetMotion {
            velocity: Vector3::new(spec.speed, spec.lateral_velocity, 0.0),
            angular_velocity: axle * pitch_rate + Vector3::z() * spec.yaw_rate,
        }
    }

    fn evaluate(&mut self, spec: &PoseSpec, x: &[f64; 3]) -> Result<Eval, ElasticError> {
        let pose = WheelsetPose3d {
            y: spec.y,
            z: x[0],
            roll: x[1],
            yaw: spec.yaw,
        };
        let motion = self.motion(spec, &pose, x[2]);
        let rails = RailIrregularitySample::default();
        self.search
            .search_cold_in_place(&pose, &rails, &mut self.zones)?;
        let c = Vector3::new(0.0, pose.y, pose.z);
        let speed = spec.speed.abs().max(0.1);
        let mut out = Eval {
            patches: Vec::new(),
            left: WheelTotals::default(),
            right: WheelTotals::default(),
            axle_moment: 0.0,
        };
        let zones = self.zones;
        for side in Side::BOTH {
            for (index, z) in zones.side(side).touching().enumerate() {
                let p = self.patch(side, index, z, &c, &motion, speed)?;
                let t = match side {
                    Side::Left => &mut out.left,
                    Side::Right => &mut out.right,
                };
                t.force += p.force;
                t.moment += (p.geometry.point - c).cross(&p.force) + p.moment;
                t.normal_force += p.normal_force;
                out.patches.push(p);
            }
        }
        let (sr, cr) = pose.roll.sin_cos();
        let (sy, cy) = pose.yaw.sin_cos();
        let axle = Vector3::new(-sy * cr, cy * cr, sr);
        out.axle_moment = (out.left.moment + out.right.moment).dot(&axle);
        Ok(out)
    }

    fn patch(
        &self,
        side: Side,
        index: usize,
        z: &ContactGeometry,
        c: &Vector3<f64>,
        motion: &WheelsetMotion,
        speed: f64,
    ) -> Result<PatchSolution, ElasticError> {
        let n = z.normal;
        let w = &motion.angular_velocity;
        let curv = PrincipalCurvatures {
            wheel_longitudinal: z.wheel_longitudinal_curvature,
            wheel_lateral: z.wheel_lateral_curvature,
            rail_longitudinal: 0.0,
            rail_lateral: z.rail_lateral_curvature,
        };
        let (a_coef, b_coef) = self.law.relative_curvatures(&curv);
        let geo = HertzGeometry::new(a_coef, b_coef)?;
        let fn_ = match self.settings.normal {
            NormalModel::Hertz => geo.normal_force_from_approach(z.penetration, self.law.e_star()),
            NormalModel::Eq14(law) => {
                let v_deep = motion.velocity + w.cross(&(z.wheel_point - c));
                law.force(z.penetration, -n.dot(&v_deep))
            }
        };
        let frame = ContactFrame::from_normal_and_rolling(&n, &Vector3::x())?;
        // Creepages at the deepest wheel point, as the force element.
        let v_c = motion.velocity + w.cross(&(z.wheel_point - c));
        let creepages = Creepages::from_relative_motion_unchecked(&v_c, w, &frame, speed);
        let (hertz, tangential) = self.law.forces_once(&geo, fn_, creepages, speed);
        let (ft, moment) = tangential.to_common_frame(&frame);
        Ok(PatchSolution {
            side,
            index,
            geometry: *z,
            relative_curvature: (a_coef, b_coef),
            normal_force: fn_,
            hertz,
            frame,
            creepages,
            tangential,
            force: n * fn_ + ft,
            moment,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ElasticContactSettings, ElasticWheelsetContact, SearchSettings};
    use engine::BodyHandle;
    use wheel_rail::builtin;
    use wheel_rail::placement::PlacementParams;

    fn geometry() -> ElasticGeometry {
        ElasticGeometry::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap()
    }

    /// A fixed pose with paper Eq. 14 gives what the force element's
    /// prescribed-pose evaluation gives (a second code path).
    #[test]
    fn fixed_pose_eq14_matches_the_force_element() {
        let law = NormalLaw::new(1e10, 0.0).unwrap();
        let steel = ElasticMaterial::STEEL;
        let settings = PrescribedSettings {
            normal: NormalModel::Eq14(law),
            wheel: steel,
            rail: steel,
            search: SearchSettings::default(),
            ..PrescribedSettings::default()
        };
        let mut solver = PrescribedContact::new(geometry(), settings).unwrap();
        let mut es = ElasticContactSettings::preset("elastic-1").unwrap();
        es.normal = law;
        let mut element = ElasticWheelsetContact::new("c", BodyHandle(0), geometry(), es).unwrap();
        for (y, yaw) in [(0.002, 0.0), (0.004, 0.004), (-0.003, -0.002)] {
            let pose = WheelsetPose3d {
                y,
                z: 0.46 - 2e-4,
                roll: 1e-3,
                yaw,
            };
            let spec = PoseSpec {
                y,
                yaw,
                vertical: VerticalSpec::Fixed {
                    z: pose.z,
                    roll: pose.roll,
                },
                z_guess: pose.z,
                speed: 10.0,
                pitch: PitchSpec::Rate(10.0 / 0.46),
                lateral_velocity: 0.0,
                yaw_rate: 0.0,
            };
            let sol = solver.solve_pose(&spec).unwrap();
            // The solver spins the wheelset about its own (yawed, rolled) axle.
            let (sy, cy) = yaw.sin_cos();
            let (sr, cr) = pose.roll.sin_cos();
            let axle = Vector3::new(-sy * cr, cy * cr, sr);
            assert!((sol.motion.angular_velocity - axle * (10.0 / 0.46)).norm() < 1e-12);
            let res = element
                .evaluate_in_place(&pose, &RailIrregularitySample::default(), &sol.motion)
                .unwrap();
            let theirs: Vec<_> = res.patches().collect();
            assert_eq!(sol.patches.len(), theirs.len(), "y = {y}");
            for (p, q) in sol.patches.iter().zip(theirs) {
                assert_eq!(p.side, q.side);
                assert!((p.normal_force / q.normal_force - 1.0).abs() < 1e-9);
                assert!(
                    (p.force - q.force).norm() < 1e-6 * q.normal_force,
                    "y = {y}: {:?} vs {:?}; {:?} vs {:?}",
                    p.tangential,
                    q.tangential,
                    p.creepages,
                    q.creepages
                );
                assert!((p.creepages.spin - q.creepages.spin).abs() < 1e-12);
            }
            let f = sol.left.force + sol.right.force;
            assert!((f - res.force).norm() < 1e-6 * res.force.norm());
        }
    }

    /// Hertz normal force at the solved load: the approach of the Hertz
    /// ellipse is the penetration, and each wheel carries the load.
    #[test]
    fn equal_load_hertz_solution() {
        let mut solver = PrescribedContact::new(geometry(), PrescribedSettings::default()).unwrap();
        let spec = PoseSpec {
            y: 0.003,
            yaw: 0.005,
            vertical: VerticalSpec::EqualLoad {
                load: 1e4,
                roll_guess: 0.0,
            },
            z_guess: 0.46,
            speed: 2.0,
            pitch: PitchSpec::FreeRolling,
            lateral_velocity: 0.0,
            yaw_rate: 0.0,
        };
        let sol = solver.solve_pose(&spec).unwrap();
        for side in Side::BOTH {
            assert!((sol.wheel(side).force.z / 1e4 - 1.0).abs() < 1e-6);
        }
        for p in &sol.patches {
            assert!((p.hertz.approach / p.geometry.penetration - 1.0).abs() < 1e-9);
        }
        // Out of range input is an error, not a panic.
        let bad = PoseSpec {
            vertical: VerticalSpec::Load {
                load: -1.0,
                roll: 0.0,
            },
            ..spec
        };
        assert!(solver.solve_pose(&bad).is_err());
    }
}
