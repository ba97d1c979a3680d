//! The contact patch pipeline every contact model shares (the KEC's real
//! points, the elastic contact's patches, the prescribed-pose contact):
//!
//! 1. the floor on Hertz's relative lateral curvature B
//!    ([`PrincipalCurvatures::with_lateral_floor`]), which keeps the nearly
//!    conformal S1002/UIC60 tread and the root/gauge-corner contacts elliptic;
//! 2. the Hertz ellipse shape ([`HertzGeometry`]) and the factors of the
//!    creep law that depend only on it (Kalker's coefficients at its a/b,
//!    Polach's spin correction and ellipse perimeter): a [`PatchShape`],
//!    which a caller may keep while the curvatures do not change;
//! 3. per normal force: the loaded ellipse ([`HertzGeometry::contact`]) and
//!    Polach's forces with spin ([`PolachCreep::forces_with_shape`];
//!    [`PatchLaw::forces_once`] for a shape used for one load only).
//!
//! [`CreepSettings`] holds the materials and laws; [`PatchLaw`] adds the
//! combinations of the materials that every patch uses.

use super::{Creepages, KalkerCoefficients, PolachCreep, PolachInput, PolachParameters};
use super::{PolachShape, TangentialForces};
use crate::error::WheelRailError;
use crate::hertz::{
    ElasticMaterial, HertzContact, HertzGeometry, PrincipalCurvatures, combined_creep_material,
    contact_modulus,
};

/// Material and creep-law settings of a wheel-rail contact patch, the same
/// for every contact model (KEC and elastic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepSettings {
    /// Wheel material.
    pub wheel: ElasticMaterial,
    /// Rail material.
    pub rail: ElasticMaterial,
    /// Polach's law.
    pub polach: PolachCreep,
    /// Floor on the Hertz lateral relative curvature B = (k_wheel + k_rail)/2
    /// (the half sum of the lateral profile curvatures), 1/m (default 1.0,
    /// i.e. a relative lateral radius 1/(k_wheel + k_rail) of at most 0.5 m):
    /// keeps the nearly conformal S1002/UIC60 tread and the root/gauge-corner
    /// contacts elliptic. Where B is below it, the rail's lateral curvature
    /// is raised until B equals it.
    pub min_relative_lateral_curvature: f64,
    /// Smallest rolling speed used to normalise creepages, m/s (default 0.1):
    /// creepages are velocity differences over max(|V|, this).
    pub min_speed: f64,
    /// Whether tangential (creep) forces are applied (default true; false
    /// leaves the normal forces only).
    pub enabled: bool,
}

impl CreepSettings {
    /// Steel wheel on steel rail ([`ElasticMaterial::STEEL`]: E = 210 GPa,
    /// nu = 0.28) with Polach's law `polach`, B >= 1 1/m, 0.1 m/s on the
    /// rolling speed, creep forces on.
    pub fn steel(polach: PolachCreep) -> Self {
        Self {
            wheel: ElasticMaterial::STEEL,
            rail: ElasticMaterial::STEEL,
            polach,
            min_relative_lateral_curvature: 1.0,
            min_speed: 0.1,
            enabled: true,
        }
    }

    /// Checks Polach's parameters and the positive floor and speed, naming
    /// the field.
    pub fn validate(&self) -> Result<(), WheelRailError> {
        self.polach.params.validate()?;
        let checks = [
            (
                "min_relative_lateral_curvature",
                self.min_relative_lateral_curvature,
                "a positive curvature in 1/m",
            ),
            ("min_speed", self.min_speed, "a positive speed in m/s"),
        ];
        for (field, value, expected) in checks {
            if !(value.is_finite() && value > 0.0) {
                return Err(WheelRailError::InvalidInput {
                    field: field.into(),
                    message: format!("expected {expected}, found {value}"),
                });
            }
        }
        Ok(())
    }
}

impl Default for CreepSettings {
    /// [`CreepSettings::steel`] with Polach's constant-friction law, mu = 0.3.
    fn default() -> Self {
        Self::steel(PolachCreep {
            params: PolachParameters::constant_friction(0.3),
        })
    }
}

/// The load-independent part of a patch: the Hertz ellipse shape and the
/// creep-law factors at its axis ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchShape {
    /// Hertz ellipse shape.
    pub geo: HertzGeometry,
    /// Kalker's coefficients at the shape's a/b.
    pub kalker: KalkerCoefficients,
    /// Polach's factors at the shape's a/b.
    pub polach: PolachShape,
}

/// [`CreepSettings`] with the material combinations every patch uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchLaw {
    settings: CreepSettings,
    e_star: f64,
    creep_material: (f64, f64),
}

impl PatchLaw {
    /// The law of `settings` (not validated: see [`CreepSettings::validate`]).
    pub fn new(settings: CreepSettings) -> Self {
        Self {
            settings,
            e_star: contact_modulus(&settings.wheel, &settings.rail),
            creep_material: combined_creep_material(&settings.wheel, &settings.rail),
        }
    }

    /// The settings.
    #[inline]
    pub fn settings(&self) -> &CreepSettings {
        &self.settings
    }

    /// Hertz contact modulus E* of the wheel and rail materials, Pa.
    pub fn e_star(&self) -> f64 {
        self.e_star
    }

    /// Hertz's relative curvatures `(A, B)`, 1/m, of `curvatures` with the
    /// floor on B ([`CreepSettings::min_relative_lateral_curvature`]).
    pub fn relative_curvatures(&self, curvatures: &PrincipalCurvatures) -> (f64, f64) {
        curvatures
            .with_lateral_floor(self.settings.min_relative_lateral_curvature)
            .relative()
    }

    /// The shape for the Hertz ellipse `geo` (steps 2 of the module docs).
    pub fn shape(&self, geo: HertzGeometry) -> PatchShape {
        PatchShape {
            geo,
            kalker: KalkerCoefficients::interpolate(
                geo.a_over_b,
                self.creep_material.1.clamp(0.0, 0.5),
            ),
            polach: PolachShape::new(geo.a_over_b),
        }
    }

    /// The shape for the principal curvatures at a contact point: the floor,
    /// Hertz's exact ellipse ([`HertzGeometry::new`]) and [`Self::shape`].
    /// Errors: curvatures that stay non-Hertzian after the floor
    /// ([`WheelRailError::NonHertzianCurvature`]).
    pub fn shape_of(&self, curvatures: &PrincipalCurvatures) -> Result<PatchShape, WheelRailError> {
        let (a, b) = self.relative_curvatures(curvatures);
        Ok(self.shape(HertzGeometry::new(a, b)?))
    }

    /// The loaded ellipse and the creep forces on the wheel (patch axes) of
    /// a patch of the ellipse shape `geo` used for one load only (the
    /// elastic contact's patches): as [`Self::forces`], with Kalker's
    /// coefficients and Polach's factors taken from the loaded ellipse's a/b
    /// ([`PolachCreep::forces`]) instead of a kept [`PatchShape`] (equal to
    /// rounding).
    pub fn forces_once(
        &self,
        geo: &HertzGeometry,
        normal_force: f64,
        creepages: Creepages,
        speed: f64,
    ) -> (HertzContact, TangentialForces) {
        let hc = geo.contact(normal_force, self.e_star);
        if !(normal_force > 0.0 && self.settings.enabled) {
            return (hc, TangentialForces::default());
        }
        let input = PolachInput::from_hertz(&hc, creepages, speed, self.creep_material);
        (hc, self.settings.polach.forces(&input).0)
    }

    /// The loaded ellipse and the creep forces on the wheel (patch axes) of
    /// a patch of `shape` carrying `normal_force` (N) with `creepages` at
    /// rolling speed `speed` (m/s, already floored by the caller). No
    /// tangential force without a positive normal force or with creep
    /// disabled.
    #[inline(always)]
    pub fn forces(
        &self,
        shape: &PatchShape,
        normal_force: f64,
        creepages: Creepages,
        speed: f64,
    ) -> (HertzContact, TangentialForces) {
        let hc = shape.geo.contact(normal_force, self.e_star);
        if !(normal_force > 0.0 && self.settings.enabled) {
            return (hc, TangentialForces::default());
        }
        let input = PolachInput::from_hertz(&hc, creepages, speed, self.creep_material);
        let forces = self
            .settings
            .polach
            .forces_with_shape(&input, &shape.kalker, &shape.polach)
            .0;
        (hc, forces)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curvatures(wheel_lateral: f64, rail_lateral: f64) -> PrincipalCurvatures {
        PrincipalCurvatures {
            wheel_longitudinal: 1.0 / 0.46,
            wheel_lateral,
            rail_longitudinal: 0.0,
            rail_lateral,
        }
    }

    /// The pipeline's forces are Polach's law of the Hertz ellipse computed
    /// from scratch (the second method: `HertzContact::solve` and
    /// `PolachCreep::forces`) to rounding, and the floor raises B to the
    /// minimum only where it is below it.
    #[test]
    fn pipeline_equals_hertz_then_polach_from_scratch() {
        let law = PatchLaw::new(CreepSettings::default());
        let cr = Creepages {
            longitudinal: 1e-3,
            lateral: -4e-4,
            spin: 0.05,
        };
        for (kw, kr, floored) in [(0.0, 1.0 / 0.3, false), (-1.0 / 0.4, 1.0 / 0.3, true)] {
            let c = curvatures(kw, kr);
            let (a, b) = law.relative_curvatures(&c);
            assert_eq!(a, c.relative().0);
            if floored {
                assert_eq!(b, 1.0);
            } else {
                assert_eq!(b, c.relative().1);
            }
            let shape = law.shape_of(&c).unwrap();
            let (hc, f) = law.forces(&shape, 60e3, cr, 20.0);
            let fc = c.with_lateral_floor(1.0);
            let steel = ElasticMaterial::STEEL;
            let hs = HertzContact::solve(&fc, &steel, &steel, 60e3).unwrap();
            assert!((hc.a / hs.a - 1.0).abs() < 1e-14 && (hc.b / hs.b - 1.0).abs() < 1e-14);
            let (g, nu) = combined_creep_material(&steel, &steel);
            let input = PolachInput::from_hertz(&hs, cr, 20.0, (g, nu));
            let (fs, _) = law.settings().polach.forces(&input);
            for (u, v) in [(f.fx, fs.fx), (f.fy, fs.fy), (f.mz, fs.mz)] {
                assert!((u - v).abs() <= 1e-12 * v.abs().max(1.0), "{u} vs {v}");
            }
            // The one-load path is that second method exactly.
            let (ho, fo) = law.forces_once(&shape.geo, 60e3, cr, 20.0);
            assert_eq!((ho, fo), (hs, fs));
        }
        // No force without load or with creep off; the ellipse is still given.
        let shape = law.shape_of(&curvatures(0.0, 3.0)).unwrap();
        assert_eq!(
            law.forces(&shape, 0.0, cr, 20.0).1,
            TangentialForces::default()
        );
        let off = PatchLaw::new(CreepSettings {
            enabled: false,
            ..CreepSettings::default()
        });
        let (hc, f) = off.forces(&shape, 60e3, cr, 20.0);
        assert!(hc.a > 0.0 && f == TangentialForces::default());
    }

    #[test]
    fn validate_names_the_field() {
        assert!(CreepSettings::default().validate().is_ok());
        for (s, field) in [
            (
                CreepSettings {
                    min_relative_lateral_curvature: 0.0,
                    ..CreepSettings::default()
                },
                "min_relative_lateral_curvature",
            ),
            (
                CreepSettings {
                    min_speed: f64::NAN,
                    ..CreepSettings::default()
                },
                "min_speed",
            ),
        ] {
            assert!(s.validate().unwrap_err().to_string().contains(field));
        }
    }
}
