//! The crate's error type: every failure of building or running a vehicle,
//! with the lower layers' errors kept as `#[source]`.

use contact_elastic::ElasticError;
use contact_kec::KecError;
use engine::EngineError;
use wheel_rail::WheelRailError;

/// Errors of the `vehicle` crate.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    /// A builder field has an unusable value.
    #[error("{field}: found {found}, expected {expected}")]
    InvalidField {
        /// The field (for example `wheelset "front": mass_kg`).
        field: String,
        /// What was found.
        found: String,
        /// What was expected.
        expected: String,
    },
    /// A body name is used twice, or a name that is needed is not defined.
    #[error("{context}: {message}")]
    Name {
        /// Where the name was used.
        context: String,
        /// What is wrong with it.
        message: String,
    },
    /// A suspension (or other) element of a scenario could not be built.
    #[error("suspension \"{name}\": {source}")]
    Element {
        /// Element name.
        name: String,
        /// Why.
        #[source]
        source: Box<VehicleError>,
    },
    /// A profile could not be read.
    #[error("{what}: {source}")]
    Profile {
        /// Which profile (`wheel_rail.wheel`, `wheel_rail.rail`).
        what: String,
        /// The reader's error.
        #[source]
        source: WheelRailError,
    },
    /// Wheel and rail profiles cannot be placed as the placement parameters say.
    #[error("wheel-rail placement: {source}")]
    Placement {
        /// The placement error.
        #[source]
        source: WheelRailError,
    },
    /// The centred wheelset does not sit on the rails with these placement
    /// parameters (for example a gauge smaller than the back-to-back
    /// distance plus two flange thicknesses).
    #[error(
        "wheel-rail placement: the centred wheelset does not fit on the rails (gauge {gauge_mm} mm, back-to-back {back_to_back_mm} mm, rail inclination {cant_mrad:.1} mrad): the contact geometry at y = 0 fails ({source}); check the gauge and back-to-back distance"
    )]
    DoesNotFit {
        /// Track gauge, mm.
        gauge_mm: f64,
        /// Wheel back-to-back distance, mm.
        back_to_back_mm: f64,
        /// Rail inclination, mrad.
        cant_mrad: f64,
        /// The contact solver's error at y = 0.
        #[source]
        source: WheelRailError,
    },
    /// The track could not be built.
    #[error("track: {source}")]
    Track {
        /// The track builder's error.
        #[source]
        source: WheelRailError,
    },
    /// The contact lookup table behind the KEC profiles could not be built.
    #[error("contact lookup table: {source}")]
    ContactTable {
        /// The table builder's error.
        #[source]
        source: WheelRailError,
    },
    /// The KEC equivalent profiles or constraint could not be built.
    #[error("KEC contact ({what}): {source}")]
    Kec {
        /// Which step (`kinematic table`, `left profile`, ...).
        what: String,
        /// The KEC error.
        #[source]
        source: KecError,
    },
    /// The elastic contact could not be built.
    #[error("elastic contact ({what}): {source}")]
    Elastic {
        /// Which step.
        what: String,
        /// The elastic-contact error.
        #[source]
        source: ElasticError,
    },
    /// The initial contact pose of a wheelset could not be found.
    #[error("wheelset \"{wheelset}\": initial contact at y = {y_mm} mm: {reason}")]
    InitialContact {
        /// Wheelset name.
        wheelset: String,
        /// Initial lateral displacement, mm.
        y_mm: f64,
        /// Why (the contact solver's message).
        reason: String,
    },
    /// The engine refused the model or failed while setting it up.
    #[error("engine: {source}")]
    Engine {
        /// The engine's error.
        #[from]
        #[source]
        source: EngineError,
    },
    /// The initial quasi-static equilibrium did not converge.
    #[error(
        "initial quasi-static equilibrium did not converge: residual acceleration {residual:e} m/s^2"
    )]
    Equilibrium {
        /// Residual acceleration, m/s^2.
        residual: f64,
    },
}

impl VehicleError {
    /// An [`VehicleError::InvalidField`] from displayable parts.
    pub fn invalid(
        field: impl Into<String>,
        found: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self::InvalidField {
            field: field.into(),
            found: found.to_string(),
            expected: expected.into(),
        }
    }
}
