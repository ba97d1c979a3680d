//! Online contact detection: every separate contact zone of each wheel and
//! its point of maximum interpenetration (paper Sect. 7.3's "fully 3D elastic
//! contact", after Pombo et al., paper ref. \[5\]).
//!
//! # Problem
//!
//! For one wheel, the point of maximum interpenetration is where the two
//! surfaces' normals are parallel and the wheel point lies on the rail normal
//! through the rail point. With the wheel parameters `(y_w, theta)` and the
//! rail parameter `y_r` ([`crate::geometry`]; the rail's longitudinal
//! parameter drops out because the rail is locally a cylinder along X), the
//! three conditions are
//!
//! ```text
//! F1 = (P - Q) . t_r    = 0   (P on the rail normal through Q)
//! F2 = dP/dy_w . n_r    = 0   (wheel tangent plane parallel to the rail's)
//! F3 = dP/dtheta . n_r  = 0
//! ```
//!
//! with `t_r = dQ/dy_r` and `n_r` the rail normal (out of the rail). They are
//! solved by Newton's method with the exact 3x3 Jacobian (second derivatives
//! of both profiles); the penetration is `delta = -(P - Q) . n_r / |n_r|`
//! (positive when the surfaces overlap, negative: the gap of a separated
//! zone). The same conditions hold for a separated zone, so approaching zones
//! (e.g. a flange a few millimetres from the gauge face) are tracked with a
//! negative delta before they touch.
//!
//! # Zones: coarse scan
//!
//! A coarse scan over the wheel's lateral parameter `y_w` (step
//! [`SearchSettings::scan_step`]) evaluates, for each wheel circle, its point
//! closest to the rail in the vertical direction (closed form for the circle
//! against the local rail tangent, refined once with the rail slope below the
//! point). Every interior local minimum of this vertical gap below
//! [`SearchSettings::candidate_gap`] starts a zone, refined by Newton; zones
//! that converge to the same point are merged. Tread and flange are separate
//! minima, so each gets its own zone.
//!
//! Steep stretches: where the local rail slope exceeds 45 deg at either end
//! of a scan interval and either end's vertical gap is below 3 mm, the
//! interval is resampled at [`SearchSettings::steep_scan_step`] (0.1 mm).
//! The S1002 70 deg flank against the UIC60 gauge corner has a vertical-gap
//! valley a few tenths of a millimetre wide next to the gauge face, and on
//! the 1 mm grid the sampled gap fell monotonically from the gauge face into
//! the root zone: the flank zone was found only when 16-124 um deep, its
//! force appearing as a step of up to several kN (the R = 100 m wheelset,
//! issue 6). Minima of the gap scaled by the cosine of the rail inclination
//! (the normal gap of a locally flat rail) are seeded as well, so a root
//! zone next to a deeper, steeper flank overlap is not hidden by it either
//! (only on a wheel with such a steep interval; a failed Newton iteration
//! from such an extra seed is not an error).
//!
//! # Warm start and rescan policy
//!
//! By default ([`SearchSettings::rescan_interval`] = 0) every search is a
//! coarse scan, so the zones are a function of the pose alone. With a
//! positive interval, between scans each wheel's zones are re-solved by
//! Newton from their last solution (2-3 iterations for integrator-sized
//! changes of the pose); warm and cold results can then differ on conformal
//! stretches. [`ContactSearch::search_in_place`] stores its result as the
//! next search's start; [`ContactSearch::search_from_stored_in_place`] runs
//! the same search on a copy of the stored state and keeps nothing. The
//! engine force element stores at accepted steps only and searches
//! read-only at every other evaluation, so its forces depend on the pose and
//! the last accepted step, not on the evaluation history (before, the
//! R = 100 m wheelset run changed with the output interval;
//! docs/assumptions.md, "Elastic contact: warm start from the accepted
//! step"). A coarse scan of both wheels is made when
//!
//! * there is no previous solution, or a tracked zone fails to converge, or
//!   leaves the profiles, or two zones merge;
//! * the pose has moved since the last scan by more than
//!   [`SearchSettings::rescan_distance`] (y or z) or
//!   [`SearchSettings::rescan_angle`] (roll or yaw);
//! * [`SearchSettings::rescan_interval`] searches have passed;
//!
//! Conformal stretches get a local scan at every search: where the
//! profiles are within 1 mm of each other with a relative curvature (wheel +
//! rail) below [`SearchSettings::conformal_curvature`] the gap is flat, and a
//! new minimum can split off an existing zone under an arbitrarily small
//! pose change (S1002's flange root and UIC60's gauge corner are both 13 mm
//! arcs). The last full scan records that stretch of the wheel profile, and
//! every warm search rescans it (plus two grid points each side) for new
//! touching minima. [`SearchSettings::conformal_min_rail_curvature`]
//! restricts the stretches to a curved part of the rail (the gauge corner),
//! where the flange root's zones are born and fold.
//!
//! A new zone cannot be missed (given a scan that resolves its gap
//! valley, see steep stretches above): away from conformal stretches a zone only
//! enters contact by its gap falling from `candidate_gap` (5 mm; then it is
//! tracked) to zero, since a new gap minimum can only appear through an
//! inflection of the gap, i.e. where the relative curvature vanishes. The gap of
//! a wheel-rail zone changes with the pose at a rate below
//! `tan(gamma_max) + r0 |yaw|`-ish per metre of lateral motion (about 4.3 for
//! the 77 deg S1002 flange), so closing 5 mm takes more than 1 mm of lateral
//! motion, during which the pose-change rule has rescanned at least twice.
//! A test marches the wheelset across the flange jump and compares every
//! warm-started result with a cold search.
//!
//! # Persistence: zones minus saddles
//!
//! Each zone is a local maximum of the wheel's penetration `D(u)` along its
//! lateral parameter `u` (theta and the rail point eliminated, [`ContactSearch`]'s
//! `at_u`; `phi = -dD/du`). On S1002/UIC60 two neighbouring maxima
//! (two tread zones, tread and flange root) are separated by a minimum of
//! `D`, the saddle, that is often itself inside the overlap (0.29 mm deep
//! between 0.33 mm deep tread and root zones under a coach). When a zone and
//! its saddle merge (a fold) the zone disappears at a finite penetration;
//! with one Hertz force `k_h D^1.5` per zone its force (28 kN under a coach,
//! issue 16) dropped out in one step. So the force does not use the zone's
//! raw depth but an effective depth ([`ContactGeometry::effective_penetration`]):
//!
//! * between every two neighbouring touching zones `L`, `R` the saddle is
//!   refined: the minimum of `D` on `(u_R, u_L)`, by a safeguarded Newton
//!   iteration on `phi = 0` with the bracket `phi(lo) > 0 > phi(hi)`
//!   (bisection when the step leaves it; the same inner solve as a zone);
//! * a saddle with penetration `s > 0` (the two overlaps connected) is
//!   subtracted from both zones, shared by their heights above it
//!   `p_L = D_L - s`, `p_R = D_R - s`: `e_L = D_L - s p_R / (p_L + p_R)`,
//!   `e_R = D_R - s p_L / (p_L + p_R)`; a saddle with `s <= 0` leaves the
//!   zones independent (`e = D`).
//!
//! A zone that folds into its saddle (`p -> 0`) takes the whole saddle and
//! its effective depth goes to zero, as it does when a zone is born by a fold
//! or by first touch; the other zone gets back its full depth. `e_L + e_R =
//! D_L + D_R - s` at any split. The sum over a connected pair, as in
//! 0-dimensional persistence (the deeper zone keeps `D`, the other gets
//! `D - s`), is continuous, but the persistence pairing is not smooth where
//! the two depths cross: each zone's force then jumps between `F(D)` and
//! `F(D - s)`, and with the tread and root normals 10 deg apart that was a
//! 9.8 kN step of the lateral force, on which the coach's elastic-1 run
//! locked (steps of 1e-8 s at t = 1.78 s). The shared split has no such
//! switch: the per-zone depths are smooth wherever `p_L + p_R > 0`. The
//! share becomes ill-conditioned only where both zones and the saddle meet
//! at once (a flat-topped overlap, where the two zones also coincide in
//! place); a zone between two connected saddles that folds takes its whole
//! folding saddle but keeps its share of the other (then `e` is clipped at
//! zero: a residual step, not seen on the test sweeps).
//!
//! Value and derivatives are consistent: the effective depth is linearised
//! in the raw depths it is made of ([`EffectiveDepth`]: the zone, its
//! neighbour, the saddle, weights from the split), each of which is a
//! stationary point of the penetration (zone: maximum, saddle: minimum in
//! `u`, both stationary in theta and on the rail normal), so by the envelope
//! theorem its pose derivatives are `-n . dP/dpose` and its rate the
//! approach `-n . v(P)` of the wheel's material point. This is a
//! regularisation of the multi-zone Hertz model (docs/assumptions.md).
//! Tests: contact-elastic/tests/continuity.rs.
//!
//! # Counters
//!
//! [`SearchCounters`]: searches (one per wheelset evaluation), coarse scans,
//! surface evaluations (one wheel or rail profile evaluation each),
//! Newton iterations (zones and saddles) and saddle refinements. One Newton iteration evaluates the three contact
//! conditions of one zone and their Jacobian; this is what the paper's Table
//! 5 counts as "contact constraints evaluations" for its elastic model.

// One file per phase of a search, as the sections above: `scan` (coarse
// scan, candidate zones), `refine` (Newton on the contact conditions),
// `policy` (warm start, tracking, when to rescan), `persistence` (saddles,
// effective depths); `zones` holds what a search returns. This file has the
// settings, the counters and the entry points.
mod persistence;
mod policy;
mod refine;
mod scan;
mod zones;

use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use crate::ElasticError;
use crate::geometry::{ElasticGeometry, PoseFrame, WheelsetPose3d};

pub use persistence::{DepthTerm, EffectiveDepth, MAX_DEPTH_TERMS, Saddle};
pub use zones::{ContactGeometry, SideZones, WheelsetZones};

use policy::WarmStart;

/// Most zones tracked per wheel.
pub const MAX_ZONES: usize = 4;

/// Settings of the contact search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Step of the coarse scan in the wheel profile coordinate, m (default 1 mm).
    pub scan_step: f64,
    /// Largest vertical gap of a scan minimum that is tracked as a zone, m (default 5 mm).
    pub candidate_gap: f64,
    /// Step of the scan on steep stretches, m (default 0.1 mm): a scan
    /// interval with the local rail slope above 45 deg at either end and
    /// either end's vertical gap below 3 mm is sampled at this step (module
    /// docs, "steep stretches").
    pub steep_scan_step: f64,
    /// Rescan after this many updating searches (default 0: every search is
    /// a full scan, so the contact force is a function of the pose alone).
    /// With a warm start (e.g. 200) the engine element updates at accepted
    /// steps only, so this counts accepted steps and the force is a function
    /// of the pose and the last accepted step; warm and cold searches
    /// disagree on conformal stretches (on the R = 100 m wheelset's flange
    /// root enough to change the run unless the gauge-corner stretch is
    /// rescanned, [`Self::conformal_min_rail_curvature`]: docs/assumptions.md,
    /// "Elastic contact: warm start from the accepted step").
    pub rescan_interval: u32,
    /// Rescan when y or z has moved by more than this since the last scan, m (default 0.5 mm).
    pub rescan_distance: f64,
    /// Rescan when roll or yaw has moved by more than this since the last scan, rad (default 1 mrad).
    pub rescan_angle: f64,
    /// Relative profile curvature (wheel + rail, 1/m) below which a stretch
    /// of the profiles within 1 mm of contact counts as conformal and is
    /// rescanned locally at every search (module docs). Default 0 (off):
    /// with S1002/UIC60 the near-conformal tread makes the local rescans cost
    /// 3x the warm search; 1 1/m turns them on.
    pub conformal_curvature: f64,
    /// Smallest rail profile curvature magnitude of a conformal stretch,
    /// 1/m (default 0: any). With 30 1/m only the UIC60 gauge corner (R13,
    /// 77 1/m) qualifies, not the head's R300 and R80 arcs (3.3 and 12.5
    /// 1/m): the local rescans then cover the S1002 flange root on the gauge
    /// corner, where new zones are born between scans (the R = 100 m
    /// wheelset), and skip the near-conformal tread, where they cost most
    /// (docs/assumptions.md, "Elastic contact: warm start from the accepted
    /// step").
    pub conformal_min_rail_curvature: f64,
    /// Newton convergence tolerance on the step of the surface parameters, m (theta scaled by r0).
    pub newton_tolerance: f64,
    /// Newton iteration limit per zone.
    pub max_newton_iterations: u32,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            scan_step: 1e-3,
            candidate_gap: 5e-3,
            steep_scan_step: 1e-4,
            rescan_interval: 0,
            rescan_distance: 0.5e-3,
            rescan_angle: 1e-3,
            conformal_curvature: 0.0,
            conformal_min_rail_curvature: 0.0,
            newton_tolerance: 1e-11,
            max_newton_iterations: 30,
        }
    }
}

/// Work counters of a [`ContactSearch`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SearchCounters {
    /// Wheelset searches (both wheels).
    pub searches: u64,
    /// Coarse scans (both wheels count one).
    pub coarse_scans: u64,
    /// Wheel or rail profile evaluations.
    pub surface_evaluations: u64,
    /// Newton iterations on the contact conditions (all zones).
    pub newton_iterations: u64,
    /// Zones whose Newton iteration failed (each triggers a rescan).
    pub newton_failures: u64,
    /// Saddle refinements (one per pair of neighbouring touching zones).
    pub saddle_searches: u64,
    /// Saddle refinements that failed (the zone then keeps its full penetration).
    pub saddle_failures: u64,
}

/// The online contact search of one wheelset, with its warm-start state.
#[derive(Debug, Clone)]
pub struct ContactSearch {
    geometry: ElasticGeometry,
    settings: SearchSettings,
    warm: WarmStart,
    counters: SearchCounters,
}

#[inline]
fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl ContactSearch {
    /// A search over `geometry` with `settings`. Errors: non-positive or
    /// non-finite settings.
    pub fn new(geometry: ElasticGeometry, settings: SearchSettings) -> Result<Self, ElasticError> {
        let bad = |field: &str, v: f64| ElasticError::InvalidInput {
            field: field.into(),
            message: format!("expected a positive finite value, found {v}"),
        };
        let s = settings;
        for (name, v) in [
            ("scan_step", s.scan_step),
            ("candidate_gap", s.candidate_gap),
            ("steep_scan_step", s.steep_scan_step),
            ("rescan_distance", s.rescan_distance),
            ("rescan_angle", s.rescan_angle),
            ("newton_tolerance", s.newton_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v));
            }
        }
        let (a, b) = geometry.wheel_range();
        if s.scan_step > 0.25 * (b - a) {
            return Err(ElasticError::InvalidInput {
                field: "scan_step".into(),
                message: format!(
                    "{} m is too coarse for a {} m wide wheel profile",
                    s.scan_step,
                    b - a
                ),
            });
        }
        for (name, v) in [
            ("conformal_curvature", s.conformal_curvature),
            (
                "conformal_min_rail_curvature",
                s.conformal_min_rail_curvature,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ElasticError::InvalidInput {
                    field: name.into(),
                    message: format!("expected a non-negative finite curvature in 1/m, found {v}"),
                });
            }
        }
        if s.max_newton_iterations == 0 {
            return Err(bad("max_newton_iterations", 0.0));
        }
        Ok(Self {
            geometry,
            settings,
            warm: WarmStart::default(),
            counters: SearchCounters::default(),
        })
    }

    /// The geometry.
    pub fn geometry(&self) -> &ElasticGeometry {
        &self.geometry
    }

    /// The settings.
    pub fn settings(&self) -> &SearchSettings {
        &self.settings
    }

    /// Work counters since construction or [`Self::reset_counters`].
    pub fn counters(&self) -> SearchCounters {
        self.counters
    }

    /// Zeroes the counters.
    pub fn reset_counters(&mut self) {
        self.counters = SearchCounters::default();
    }

    /// Finds every contact zone of both wheels for `pose` with rail
    /// irregularity offsets `rails`, writing them to `out`. Allocation-free.
    ///
    /// Errors: non-finite pose (fatal); a penetrating scan minimum whose
    /// Newton iteration fails (recoverable).
    pub fn search_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        if !pose.is_finite() {
            return Err(ElasticError::NonFinite {
                what: "wheelset pose",
            });
        }
        self.counters.searches += 1;
        let frame = PoseFrame::new(pose);
        let mut scan = self.needs_scan(pose);
        if !scan {
            for side in Side::BOTH {
                if !self.track_side(side, &frame, rails, out.side_mut(side)) {
                    scan = true;
                    break;
                }
                self.scan_side(side, pose, &frame, rails, out.side_mut(side), true)?;
            }
        }
        if scan {
            self.counters.coarse_scans += 1;
            for side in Side::BOTH {
                self.scan_side(side, pose, &frame, rails, out.side_mut(side), false)?;
            }
            self.warm.scan_pose = Some(*pose);
            self.warm.since_scan = 0;
        } else {
            self.warm.since_scan += 1;
        }
        for side in Side::BOTH {
            self.persistence(side, &frame, rails, out.side_mut(side));
        }
        Ok(())
    }

    /// As [`Self::search_in_place`] (same rescan policy, same tracking from
    /// the stored seeds, same saddles and effective depths), but read-only
    /// in its warm-start state: the search runs on a copy of the stored
    /// state (seeds, scan pose, searches since the scan, conformal
    /// stretches), which is then dropped. Its result is a function of `pose`,
    /// `rails` and the state stored by the last [`Self::search_in_place`]
    /// alone, whatever read-only searches came in between. Only the counters
    /// change. The engine force element stores the state at accepted steps
    /// and searches read-only at every trial, Jacobian and output evaluation
    /// ([`crate::ElasticWheelsetContact`], `step_accepted`).
    pub fn search_from_stored_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        let stored = self.warm;
        let res = self.search_in_place(pose, rails, out);
        self.warm = stored;
        res
    }

    /// Cold search: forgets the warm start, then [`Self::search_in_place`].
    pub fn search_cold_in_place(
        &mut self,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        out: &mut WheelsetZones,
    ) -> Result<(), ElasticError> {
        self.reset_warm_start();
        self.search_in_place(pose, rails, out)
    }
}
