//! Where on the wheel a contact is, by its contact angle: tread, flange
//! root or flank. One definition for every contact model's tread/flange
//! outputs (the KEC's real points and the elastic patches), so that their
//! `tread_fn` / `flange_fn` mean the same thing.

/// The class of a contact by its contact angle from the track vertical
/// (rad, positive leaning toward the flange). A label for outputs only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactClass {
    /// Contact angle below [`ContactClass::ROOT_ANGLE`] (15 deg): the tread,
    /// including a second tread zone of a centred wheelset and both points
    /// of the 0.23 mm S1002/UIC60 tread jump.
    Tread,
    /// From 15 deg to below [`ContactClass::FLANK_ANGLE`] (60 deg): the flange root.
    Root,
    /// 60 deg and above: the flange flank (S1002: 70 deg).
    Flank,
}

impl ContactClass {
    /// Smallest contact angle of a flange-root contact, rad (15 deg).
    pub const ROOT_ANGLE: f64 = 15.0 * std::f64::consts::PI / 180.0;
    /// Smallest contact angle of a flank contact, rad (60 deg).
    pub const FLANK_ANGLE: f64 = 60.0 * std::f64::consts::PI / 180.0;

    /// The class of a contact with contact angle `angle` (rad).
    pub fn of(angle: f64) -> Self {
        if angle < Self::ROOT_ANGLE {
            Self::Tread
        } else if angle < Self::FLANK_ANGLE {
            Self::Root
        } else {
            Self::Flank
        }
    }
}
