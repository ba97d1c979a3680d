//! The warm start and the rescan policy: when a search rescans, and
//! tracking the stored zones by Newton in between (module docs of
//! [`crate::search`], "Warm start and rescan policy").

use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use super::scan::Seed;
use super::zones::{SideZones, is_duplicate};
use super::{ContactSearch, MAX_ZONES, side_index};
use crate::geometry::{PoseFrame, WheelsetPose3d};

/// The warm-start state of a [`ContactSearch`]: everything a search reads
/// from earlier searches (module docs, "Warm start and rescan policy").
/// Small and `Copy`, so a read-only search
/// ([`ContactSearch::search_from_stored_in_place`]) runs on a copy.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct WarmStart {
    /// Per wheel, the zones' surface parameters of the last search.
    pub(super) seeds: [[Seed; MAX_ZONES]; 2],
    pub(super) n_seeds: [usize; 2],
    /// Pose of the last coarse scan (`None`: the next search scans).
    pub(super) scan_pose: Option<WheelsetPose3d>,
    /// Searches since that scan.
    pub(super) since_scan: u32,
    /// Per wheel, the conformal stretch of the last scan (grid indices).
    pub(super) conformal: [Option<(usize, usize)>; 2],
}

impl ContactSearch {
    /// Forgets the warm-start state (the next search scans).
    pub fn reset_warm_start(&mut self) {
        self.warm.scan_pose = None;
        self.warm.n_seeds = [0; 2];
    }

    #[inline]
    pub(super) fn needs_scan(&self, pose: &WheelsetPose3d) -> bool {
        let Some(p) = self.warm.scan_pose else {
            return true;
        };
        let s = &self.settings;
        self.warm.since_scan >= s.rescan_interval
            || (pose.y - p.y).abs() > s.rescan_distance
            || (pose.z - p.z).abs() > s.rescan_distance
            || (pose.roll - p.roll).abs() > s.rescan_angle
            || (pose.yaw - p.yaw).abs() > s.rescan_angle
    }

    /// Newton from each stored seed; false if any fails or two merge.
    pub(super) fn track_side(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        out: &mut SideZones,
    ) -> bool {
        let k = side_index(side);
        let n = self.warm.n_seeds[k];
        if n == 0 {
            return false;
        }
        out.clear();
        for i in 0..n {
            let s = self.warm.seeds[k][i];
            match self.newton(side, frame, rails, s.wheel_y, s.theta(), s.rail_y) {
                Some(z) => {
                    if z.penetration < -self.settings.candidate_gap || is_duplicate(out, &z) {
                        return false;
                    }
                    out.push(z);
                }
                None => {
                    self.counters.newton_failures += 1;
                    return false;
                }
            }
        }
        self.store_seeds(side, out);
        true
    }

    pub(super) fn store_seeds(&mut self, side: Side, zones: &mut SideZones) {
        let k = side_index(side);
        zones.sort_field_to_flange();
        for (i, z) in zones.all().iter().enumerate() {
            let (sin_t, cos_t) = z.theta.sin_cos();
            self.warm.seeds[k][i] = Seed {
                wheel_y: z.wheel_y,
                sin_t,
                cos_t,
                rail_y: z.rail_y,
                gap: -z.penetration,
                ngap: -z.penetration,
            };
        }
        self.warm.n_seeds[k] = zones.all().len();
    }
}
