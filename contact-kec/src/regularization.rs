//! The continuous piecewise-linear regularisation of the Eq. 10
//! correspondence near every two-point contact (paper Sect. 5.1, Fig. 10).
//!
//! For a jump at s_f^k with the tread side in direction `sigma` (toward the
//! centred position), let `x = sigma (s^k - s_f^k)`:
//!
//! * `x < 0`: the flange-side branch, as tabulated;
//! * `0 <= x <= Delta-bar` (forbidden zone): a fictitious point moves
//!   linearly from the flange-start point s_f (x = 0) to the tread-end point
//!   s_t (x = Delta-bar); its force is split between s_t and s_f by Eq. 12;
//! * `Delta-bar < x <= Delta-bar + Delta-hat` (approach zone): a single
//!   point moves linearly from the tread-end point to the tabulated tread
//!   branch point at `x = Delta-bar + Delta-hat`;
//! * beyond: the tread-side branch, as tabulated.
//!
//! So two-point contact starts Delta-bar before the real jump, as in the
//! paper ("predicted 1 mm of wheel transverse parameter before").
//! Interpolation is linear in every field of [`RealPoint`] (the fictitious
//! point lies on the chord between s_t and s_f, its normal's angle between
//! theirs), so the split forces of Eq. 12 move smoothly from all-tread to
//! all-flange.
//!
//! **Clipping.** A zone lies on the tread side of its jump and is never
//! allowed to reach past the next jump toward the centre, nor (by default)
//! past the centred position s^k(y = 0), nor past the tabulated range. When
//! the available length A is shorter than Delta-bar + Delta-hat, both lengths
//! are scaled by A / (Delta-bar + Delta-hat), keeping their ratio. For S1002
//! on UIC60 this shortens the flank jump's zone to the 1.45 mm branch after
//! the root jump and the tread jump's zone (0.23 mm from the centre) to about
//! 0.23 mm, so a centred wheelset on an ideal track is in single-point
//! contact on each wheel (documented in docs/assumptions.md, "KEC").

use wheel_rail::zone::ContactClass;

use crate::KecError;
use crate::profile::{ContactJump, EquivalentProfile, RealContact, RealPoint};

/// Parameters of the Sect. 5.1 regularisation (paper Table 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoPointRegularization {
    /// Delta-bar s: transition length across the forbidden area, m (default 1.00 mm).
    pub forbidden_length: f64,
    /// Delta-hat s: transition length to reach the forbidden area, m (default 0.50 mm).
    pub approach_length: f64,
    /// Clip zones at the centred position s^k(y = 0) (default true).
    pub clip_at_centre: bool,
    /// Own `(Delta-bar, Delta-hat)` for jumps on the tread, m (default
    /// `None`: the same lengths as every jump, as in the paper). A jump is on
    /// the tread when both its points' contact angles are below
    /// 15 deg ([`wheel_rail::zone::ContactClass`]): S1002/UIC60's 0.23 mm
    /// jump. A short tread zone (about 0.02/0.01 mm) keeps the small-amplitude
    /// dynamics of the rigid geometry, where the Table 2 zone, clipped at the
    /// centre, makes a low-speed limit cycle of its own
    /// (contact-kec/tests/limit_cycle.rs, docs/assumptions.md); the flange
    /// zones that set the curving cases keep their lengths.
    pub tread_jump_lengths: Option<(f64, f64)>,
}

/// Whether both points of `jump` are on the tread (contact angle from the
/// vertical below 15 deg, [`ContactClass::Tread`]).
pub fn is_tread_jump(jump: &ContactJump) -> bool {
    [&jump.tread, &jump.flange]
        .iter()
        .all(|p| ContactClass::of(p.contact_angle()) == ContactClass::Tread)
}

impl Default for TwoPointRegularization {
    fn default() -> Self {
        Self {
            forbidden_length: 1.0e-3,
            approach_length: 0.5e-3,
            clip_at_centre: true,
            tread_jump_lengths: None,
        }
    }
}

/// One jump's regularisation zone after clipping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoPointZone {
    /// s_f^k of the jump, m.
    pub s_jump: f64,
    /// +1 if the tread side is at larger s^k, -1 otherwise.
    pub toward_tread: f64,
    /// Forbidden-zone length actually used, m.
    pub forbidden_length: f64,
    /// Approach-zone length actually used, m.
    pub approach_length: f64,
    /// Clipping scale applied to both lengths (1 = unclipped).
    pub scale: f64,
    /// Tabulated tread-branch point at the start of the approach zone.
    pub approach_start: RealPoint,
    /// Normal angles ([`RealPoint::normal_angle`]) of the jump's flange and
    /// tread points and of `approach_start`: the fixed ends of the lookup's
    /// interpolations, computed once.
    end_angles: [f64; 3],
}

impl TwoPointZone {
    /// s^k at which the two-point (forbidden) zone begins on the tread side, m.
    pub fn two_point_start(&self) -> f64 {
        self.s_jump + self.toward_tread * self.forbidden_length
    }

    /// Regularised lookup if `s` lies in this zone.
    #[inline]
    pub(crate) fn lookup(&self, s: f64, jump: &ContactJump, index: usize) -> Option<RealContact> {
        let x = self.toward_tread * (s - self.s_jump);
        if !(0.0..=self.forbidden_length + self.approach_length).contains(&x) {
            return None;
        }
        if x <= self.forbidden_length {
            let t = x / self.forbidden_length;
            let [flange, tread, _] = self.end_angles;
            Some(RealContact::TwoPoint {
                fictitious: RealPoint::lerp_with_angles(
                    &jump.flange,
                    &jump.tread,
                    t,
                    flange,
                    tread,
                ),
                tread: jump.tread,
                flange: jump.flange,
                jump: index,
            })
        } else {
            let t = (x - self.forbidden_length) / self.approach_length;
            let [_, tread, start] = self.end_angles;
            Some(RealContact::Single(RealPoint::lerp_with_angles(
                &jump.tread,
                &self.approach_start,
                t,
                tread,
                start,
            )))
        }
    }
}

impl TwoPointRegularization {
    /// Checks the lengths.
    pub fn validate(&self) -> Result<(), KecError> {
        let check = |bar: f64, hat: f64, names: [&'static str; 2]| {
            if !(bar > 0.0 && bar.is_finite()) {
                return Err(KecError::InvalidParameter {
                    name: names[0],
                    value: bar,
                    expected: "a positive length in m",
                });
            }
            if !(hat >= 0.0 && hat.is_finite()) {
                return Err(KecError::InvalidParameter {
                    name: names[1],
                    value: hat,
                    expected: "a non-negative length in m",
                });
            }
            Ok(())
        };
        check(
            self.forbidden_length,
            self.approach_length,
            [
                "forbidden_length (Delta-bar s)",
                "approach_length (Delta-hat s)",
            ],
        )?;
        if let Some((bar, hat)) = self.tread_jump_lengths {
            check(
                bar,
                hat,
                [
                    "tread jump forbidden_length (Delta-bar s)",
                    "tread jump approach_length (Delta-hat s)",
                ],
            )?;
        }
        Ok(())
    }

    /// `(Delta-bar, Delta-hat)` before clipping for `jump`, m.
    pub fn lengths_for(&self, jump: &ContactJump) -> (f64, f64) {
        match self.tread_jump_lengths {
            Some(l) if is_tread_jump(jump) => l,
            _ => (self.forbidden_length, self.approach_length),
        }
    }

    /// The clipped zones of every jump of `profile`.
    pub fn zones(&self, profile: &EquivalentProfile) -> Result<Vec<TwoPointZone>, KecError> {
        self.validate()?;
        let (s_min, s_max) = profile.s_range();
        let mut out = Vec::with_capacity(profile.jumps().len());
        for jump in profile.jumps() {
            let (bar, hat) = self.lengths_for(jump);
            let total = bar + hat;
            let sig = jump.toward_tread;
            let mut avail = if sig > 0.0 {
                s_max - jump.s_k
            } else {
                jump.s_k - s_min
            };
            if self.clip_at_centre {
                let d = sig * (profile.s_centre() - jump.s_k);
                if d > 0.0 {
                    avail = avail.min(d);
                }
            }
            for other in profile.jumps() {
                let d = sig * (other.s_k - jump.s_k);
                if d > 0.0 {
                    avail = avail.min(d);
                }
            }
            let scale = (avail / total).min(1.0);
            let lbar = bar * scale;
            let lhat = hat * scale;
            // Nudged inside so a zone clipped at another jump reads this side of it.
            let approach_start =
                profile.real_contact_raw(jump.s_k + sig * (lbar + lhat) * (1.0 - 1e-9));
            out.push(TwoPointZone {
                s_jump: jump.s_k,
                toward_tread: sig,
                forbidden_length: lbar,
                approach_length: lhat,
                scale,
                approach_start,
                end_angles: [
                    jump.flange.normal_angle(),
                    jump.tread.normal_angle(),
                    approach_start.normal_angle(),
                ],
            });
        }
        Ok(out)
    }
}
