//! The wheel-rail contact of a vehicle: the contact model (KEC or elastic),
//! the creep law, and the set-up they share (profiles, placement, the
//! contact lookup table and KEC equivalent profiles), built once per
//! profile pair and shared by every wheelset that uses it.

use std::sync::{Arc, Mutex};

use contact_elastic::{NormalLaw, SearchSettings};
use contact_kec::planar::table_from_clt;
use contact_kec::{EquivalentProfile, EquivalentProfileOptions, KecWheelset, Side, TwoPointSplit};
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::creep::{PolachCreep, PolachParameters};
use wheel_rail::hertz::ElasticMaterial;
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;
use wheel_rail::profile::Profile;

use crate::VehicleError;
use crate::guard::{flank_angle, nadal_limit};

/// Settings of the knife-edge equivalent contact (paper Sects. 3 and 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KecSettings {
    /// Equivalent-profile construction: jump threshold, kink rounding and
    /// the Sect. 5.1 regularisation lengths (Table 2's Delta-bar-s and
    /// Delta-hat-s are `profile.regularization.forbidden_length` and
    /// `approach_length`, m).
    pub profile: EquivalentProfileOptions,
    /// Lateral half range of the contact lookup table behind the profiles,
    /// m (default 9 mm: S1002 on UIC60 reaches the flank at 6.26 mm; beyond
    /// about 9 mm the flange climbs, so a wheelset leaving the range has
    /// derailed).
    pub table_half_range: f64,
    /// Sampling step of that table, m (default 0.02 mm).
    pub table_step: f64,
    /// Tension of a wheel's vertical reaction (the KEC constraint's own
    /// multipliers) at which the wheel lifts off: its constraint rows are
    /// released until it lands, N (default 500 N).
    pub lift_off_force: f64,
    /// Coefficient of restitution of a lifted wheel's landing, 0..1
    /// (default 0: plastic, paper Sect. 2).
    pub landing_restitution: f64,
    /// How a two-point zone's normal force is shared between tread and
    /// flange (default: the paper's Eq. 11/12).
    pub split: TwoPointSplit,
}

impl Default for KecSettings {
    /// Paper Table 2: Delta-bar-s = 1.0 mm, Delta-hat-s = 0.5 mm.
    fn default() -> Self {
        Self {
            profile: EquivalentProfileOptions::default(),
            table_half_range: 9e-3,
            table_step: 0.02e-3,
            lift_off_force: contact_kec::element::LIFT_OFF_FORCE,
            landing_restitution: 0.0,
            split: TwoPointSplit::Paper,
        }
    }
}

impl KecSettings {
    /// Table 2's settings with other regularisation lengths (m).
    pub fn with_regularization(forbidden_length: f64, approach_length: f64) -> Self {
        let mut s = Self::default();
        s.profile.regularization.forbidden_length = forbidden_length;
        s.profile.regularization.approach_length = approach_length;
        s
    }

    /// The lift-off and landing settings of the KEC constraint.
    pub fn lift(&self) -> contact_kec::LiftSettings {
        contact_kec::LiftSettings {
            release_tension: self.lift_off_force,
            restitution: self.landing_restitution,
            ..contact_kec::LiftSettings::default()
        }
    }
}

/// Settings of the 3D elastic contact (paper Eq. 14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticSettings {
    /// The normal-force law (k_h, c_h).
    pub normal: NormalLaw,
    /// The contact search.
    pub search: SearchSettings,
    /// Merge touching zones of one wheel that form one connected overlap.
    pub merge_connected: bool,
}

/// The vehicles' default rescan interval of the elastic contact search
/// ([`ElasticSettings::with_rescan_interval`]): 200 accepted steps, i.e.
/// the warm start from the last accepted step with local rescans of the
/// gauge-corner conformal stretch. The library's own default
/// ([`SearchSettings::default`]) stays 0, a full scan at every evaluation:
/// a prescribed-pose call has no accepted steps. docs/assumptions.md,
/// "Elastic contact: warm start from the accepted step".
pub const ELASTIC_RESCAN_INTERVAL: u32 = 200;

impl ElasticSettings {
    /// Elastic contact with the given law and the vehicles' default search:
    /// [`SearchSettings::default`] with the warm start
    /// ([`Self::with_rescan_interval`] of [`ELASTIC_RESCAN_INTERVAL`]).
    pub fn new(normal: NormalLaw) -> Self {
        Self {
            normal,
            search: SearchSettings::default(),
            merge_connected: false,
        }
        .with_rescan_interval(ELASTIC_RESCAN_INTERVAL)
    }

    /// The search with the warm start from the last accepted step
    /// (`rescan_interval > 0`, [`SearchSettings::rescan_interval`]) and
    /// local rescans of the conformal stretches on the rail's gauge corner
    /// at every evaluation ([`SearchSettings::conformal_curvature`] 1 1/m,
    /// [`SearchSettings::conformal_min_rail_curvature`] 30 1/m): without
    /// them the warm start misses zones born on the conformal flange root
    /// between scans. `rescan_interval = 0` gives the default full scan at
    /// every evaluation. docs/assumptions.md, "Elastic contact: warm start
    /// from the accepted step".
    pub fn with_rescan_interval(mut self, rescan_interval: u32) -> Self {
        let d = SearchSettings::default();
        self.search.rescan_interval = rescan_interval;
        (
            self.search.conformal_curvature,
            self.search.conformal_min_rail_curvature,
        ) = if rescan_interval > 0 {
            (1.0, 30.0)
        } else {
            (d.conformal_curvature, d.conformal_min_rail_curvature)
        };
        self
    }
}

/// The contact model of a wheelset, chosen once per vehicle or per wheelset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactModel {
    /// Knife-edge equivalent contact constraints (the paper's method).
    Kec(KecSettings),
    /// 3D multi-point elastic contact (the paper's baseline).
    Elastic(ElasticSettings),
}

impl ContactModel {
    /// KEC with the paper's Table 2 settings.
    pub fn kec() -> Self {
        Self::Kec(KecSettings::default())
    }

    /// Elastic contact, paper Table 3 type 1 (k_h = 1e10 N/m^1.5).
    pub fn elastic_1() -> Self {
        Self::Elastic(ElasticSettings::new(NormalLaw::ELASTIC_1))
    }

    /// Elastic contact, paper Table 3 type 2 (k_h = 1e12 N/m^1.5).
    pub fn elastic_2() -> Self {
        Self::Elastic(ElasticSettings::new(NormalLaw::ELASTIC_2))
    }

    /// A model by its preset name: `kec`, `elastic-1` or `elastic-2`.
    pub fn preset(name: &str) -> Result<Self, VehicleError> {
        match name {
            "kec" => Ok(Self::kec()),
            "elastic-1" | "elastic-2" => NormalLaw::preset(name)
                .map(|n| Self::Elastic(ElasticSettings::new(n)))
                .map_err(|source| VehicleError::Elastic {
                    what: "preset".into(),
                    source,
                }),
            other => Err(VehicleError::invalid(
                "contact model",
                format!("\"{other}\""),
                "kec, elastic-1 or elastic-2",
            )),
        }
    }

    /// A short name for reports: `kec`, `elastic-1`, `elastic-2` or
    /// `elastic(k_h=..., c_h=...)`.
    pub fn name(&self) -> String {
        match self {
            Self::Kec(_) => "kec".into(),
            Self::Elastic(e) if e.normal == NormalLaw::ELASTIC_1 => "elastic-1".into(),
            Self::Elastic(e) if e.normal == NormalLaw::ELASTIC_2 => "elastic-2".into(),
            Self::Elastic(e) => format!("elastic(k_h={:e}, c_h={:e})", e.normal.k_h, e.normal.c_h),
        }
    }

    /// Whether this is the KEC.
    pub fn is_kec(&self) -> bool {
        matches!(self, Self::Kec(_))
    }
}

/// The creep law and contact materials (paper Sect. 4.2: Polach), shared by
/// both contact models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepLaw {
    /// Polach's parameters (mu0 is the friction coefficient).
    pub polach: PolachParameters,
    /// Wheel and rail material (both steel by default).
    pub material: ElasticMaterial,
    /// Smallest relative lateral curvature B used for a Hertz ellipse, 1/m.
    pub min_relative_lateral_curvature: f64,
    /// Smallest rolling speed used to normalise creepages, m/s.
    pub min_speed: f64,
}

impl Default for CreepLaw {
    /// Polach with constant friction 0.3, steel ([`ElasticMaterial::STEEL`]: E = 210 GPa, nu = 0.28),
    /// B >= 1 1/m, creepages normalised by at least 0.1 m/s
    /// (docs/assumptions.md).
    fn default() -> Self {
        Self {
            polach: PolachParameters::constant_friction(0.3),
            material: ElasticMaterial::STEEL,
            min_relative_lateral_curvature: 1.0,
            min_speed: 0.1,
        }
    }
}

impl CreepLaw {
    /// The friction coefficient mu0.
    pub fn friction(&self) -> f64 {
        self.polach.mu0
    }

    /// Checks the law and returns the Polach model.
    pub fn polach_creep(&self) -> Result<PolachCreep, VehicleError> {
        ElasticMaterial::new(self.material.youngs_modulus, self.material.poisson_ratio).map_err(
            |e| VehicleError::invalid("creep law: material", e, "E > 0 and 0 <= nu < 0.5"),
        )?;
        PolachCreep::new(self.polach).map_err(|e| {
            VehicleError::invalid(
                "creep law: Polach parameters",
                e,
                "mu0 > 0, 0 < A <= 1, B >= 0, kA > 0, kS > 0",
            )
        })
    }

    /// The patch settings of every contact model (KEC and elastic: one
    /// [`wheel_rail::creep::CreepSettings`]).
    pub fn settings(&self) -> Result<wheel_rail::creep::CreepSettings, VehicleError> {
        Ok(wheel_rail::creep::CreepSettings {
            wheel: self.material,
            rail: self.material,
            polach: self.polach_creep()?,
            min_relative_lateral_curvature: self.min_relative_lateral_curvature,
            min_speed: self.min_speed,
            enabled: true,
        })
    }
}

/// A wheel/rail profile pair in its placement, with the set-up derived from
/// it (flank angle; contact lookup table and KEC equivalent profiles per
/// [`KecSettings`], built on first use and shared).
///
/// Share one `Arc<WheelRail>` between every wheelset, vehicle and run that
/// uses the same pair: the KEC tables are built once.
#[derive(Debug)]
pub struct WheelRail {
    pair: WheelRailPair,
    flank_angle: f64,
    kec: Mutex<Vec<(KecSettings, Arc<KecWheelset>)>>,
}

impl WheelRail {
    /// Places `wheel` and `rail` (z up, SI) as `placement` says.
    pub fn new(
        wheel: Profile,
        rail: Profile,
        placement: PlacementParams,
    ) -> Result<Arc<Self>, VehicleError> {
        let pair = WheelRailPair::new(wheel, rail, placement)
            .map_err(|source| VehicleError::Placement { source })?;
        // A pair that cannot hold a centred wheelset is named as such here,
        // not later as a failed contact solve deep in a table build.
        pair.solve(0.0).map_err(|source| VehicleError::DoesNotFit {
            gauge_mm: placement.gauge * 1e3,
            back_to_back_mm: placement.back_to_back * 1e3,
            cant_mrad: placement.cant * 1e3,
            source,
        })?;
        Ok(Self::from_pair(pair))
    }

    /// The built-in S1002 wheel on UIC60 rails at 1:40, gauge 1435 mm,
    /// back-to-back 1360 mm, r0 = 460 mm (the project's default pair).
    pub fn s1002_uic60() -> Result<Arc<Self>, VehicleError> {
        Self::new(
            wheel_rail::builtin::s1002(),
            wheel_rail::builtin::uic60(),
            PlacementParams::default(),
        )
    }

    /// Wraps an already placed pair.
    pub fn from_pair(pair: WheelRailPair) -> Arc<Self> {
        let flank_angle = flank_angle(pair.wheel());
        Arc::new(Self {
            pair,
            flank_angle,
            kec: Mutex::new(Vec::new()),
        })
    }

    /// The placed profile pair.
    pub fn pair(&self) -> &WheelRailPair {
        &self.pair
    }

    /// Nominal rolling radius r0, m.
    pub fn r0(&self) -> f64 {
        self.pair.placement().r0()
    }

    /// Largest flank angle of the wheel profile, rad.
    pub fn flank_angle(&self) -> f64 {
        self.flank_angle
    }

    /// Nadal's limit of Y/Q for this wheel's flank angle and friction `mu`.
    pub fn nadal_limit(&self, mu: f64) -> f64 {
        nadal_limit(self.flank_angle, mu)
    }

    /// The KEC wheelset geometry (paper Sects. 3.3 and 5.1) for `settings`:
    /// contact lookup table, kinematic table, left and right equivalent
    /// profiles. Built on the first call with these settings, then shared.
    pub fn kec_geometry(&self, settings: &KecSettings) -> Result<Arc<KecWheelset>, VehicleError> {
        let mut cache = self.kec.lock().unwrap_or_else(|p| p.into_inner());
        // The tables depend on the profile construction and the table range
        // only (not on the lift-off force or the split).
        let same = |s: &KecSettings| {
            s.profile == settings.profile
                && s.table_half_range == settings.table_half_range
                && s.table_step == settings.table_step
        };
        if let Some((_, ws)) = cache.iter().find(|(s, _)| same(s)) {
            return Ok(ws.clone());
        }
        let clt = ContactLookupTable::build(
            &self.pair,
            -settings.table_half_range,
            settings.table_half_range,
            settings.table_step,
        )
        .map_err(|source| VehicleError::ContactTable { source })?;
        let kec = |what: &str| {
            let what = what.to_string();
            move |source| VehicleError::Kec { what, source }
        };
        let table = table_from_clt(&clt, self.pair.placement()).map_err(kec("kinematic table"))?;
        let left = EquivalentProfile::build(&table, Side::Left, &settings.profile)
            .map_err(kec("left equivalent profile"))?;
        let right = EquivalentProfile::build(&table, Side::Right, &settings.profile)
            .map_err(kec("right equivalent profile"))?;
        let ws = Arc::new(KecWheelset::new(left, right).map_err(kec("wheelset"))?);
        cache.push((*settings, ws.clone()));
        Ok(ws)
    }
}
