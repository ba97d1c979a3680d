//! The coarse scan: candidate zones from the minima of the vertical gap of
//! the wheel circles, resampled on steep stretches, and refined by Newton
//! (module docs of [`crate::search`], "Zones: coarse scan").

use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use super::zones::{SideZones, is_duplicate};
use super::{ContactSearch, MAX_ZONES, side_index};
use crate::ElasticError;
use crate::geometry::{ElasticGeometry, PoseFrame, WheelsetPose3d};

/// Vertical gap below which a steep scan interval is resampled, and
/// normal-scaled gap below which a minimum of the latter is an extra seed, m.
const STEEP_NEAR_GAP: f64 = 1e-3;

/// Vertical gap at either end of a steep scan interval below which it is
/// resampled, m. On a flank of slope up to tan(77 deg) = 4.3 the grid point
/// nearest a touching zone's valley (at most half a 1 mm step away) can have
/// a vertical gap of 2.2 mm; with 1 mm here the R = 100 m wheelset at 51 mrad
/// yaw lost an 80 um deep (7.2 kN) flank zone between two poses 1e-8 m
/// apart, and its run stalled (issue 16).
const STEEP_RESAMPLE_GAP: f64 = 3e-3;

/// Hints and the rail slope carried from one scan sample to the next.
#[derive(Debug, Clone, Copy)]
struct ScanState {
    whint: usize,
    rhint: usize,
    rail_guess: f64,
    slope: f64,
}

/// A candidate zone's surface parameters (from a scan sample, or a stored
/// zone for the warm start).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Seed {
    pub(super) wheel_y: f64,
    /// sin and cos of the wheel angular parameter theta (the scan has them
    /// without the angle; [`Seed::theta`] for a Newton start).
    pub(super) sin_t: f64,
    pub(super) cos_t: f64,
    pub(super) rail_y: f64,
    /// Vertical gap, m.
    pub(super) gap: f64,
    /// The vertical gap times the cosine of the rail inclination there (the
    /// normal gap of a locally flat rail), m.
    pub(super) ngap: f64,
}

impl Seed {
    #[inline]
    pub(super) fn theta(&self) -> f64 {
        self.sin_t.atan2(self.cos_t)
    }
}

impl ContactSearch {
    /// Coarse scan of one wheel. `local`: only the conformal stretch found
    /// by the last full scan (plus two grid points each side), adding new
    /// touching zones to `out` without disturbing the tracked ones.
    pub(super) fn scan_side(
        &mut self,
        side: Side,
        pose: &WheelsetPose3d,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        out: &mut SideZones,
        local: bool,
    ) -> Result<(), ElasticError> {
        let g = &self.geometry;
        let h = self.settings.scan_step;
        let (wa, wb) = g.wheel_range();
        let n = ((wb - wa) / h).floor() as usize;
        let y0 = wa + 0.5 * ((wb - wa) - n as f64 * h);
        let (i_start, i_end) = if local {
            match self.warm.conformal[side_index(side)] {
                Some((a, b)) => (a.saturating_sub(2), (b + 2).min(n)),
                None => return Ok(()),
            }
        } else {
            (0, n)
        };
        let mut st = ScanState {
            whint: g.wheel().locate(y0 + h * i_start as f64),
            rhint: 0,
            rail_guess: 0.0,
            slope: 0.0,
        };
        let mut evals = 0u64;
        // Candidates: lowest `MAX_ZONES` local minima of the vertical gap
        // and, separately, of the normal-scaled gap.
        let mut cand = [Seed::default(); MAX_ZONES];
        let mut n_cand = 0usize;
        let mut cand_n = [Seed::default(); MAX_ZONES];
        let mut n_cand_n = 0usize;
        let mut prev2 = Seed {
            gap: f64::INFINITY,
            ngap: f64::INFINITY,
            ..Seed::default()
        };
        let mut prev1 = prev2;
        let limit = self.settings.candidate_gap;
        let mut feed = |cur: Seed, prev1: &mut Seed, prev2: &mut Seed| {
            if prev1.gap < prev2.gap && prev1.gap <= cur.gap && prev1.gap < limit {
                insert_candidate(&mut cand, &mut n_cand, *prev1, |s| s.gap);
            }
            if prev1.ngap < prev2.ngap && prev1.ngap <= cur.ngap && prev1.ngap < limit {
                insert_candidate(&mut cand_n, &mut n_cand_n, *prev1, |s| s.ngap);
            }
            *prev2 = *prev1;
            *prev1 = cur;
        };
        let mut conformal: Option<(usize, usize)> = None;
        let n_sub = (h / self.settings.steep_scan_step).ceil().max(1.0) as usize;
        let mut last: Option<(Seed, f64)> = None;
        let mut steep_near = false;
        for i in i_start..=i_end {
            let y_w = y0 + h * i as f64;
            let saved = st;
            let (mut cur, mut slope, mut conf) =
                self.scan_sample(side, frame, rails, y_w, &mut st, &mut evals);
            // Steep stretch near contact (the flange flank against the
            // gauge corner): the vertical-gap valley of a zone there is a
            // fraction of a millimetre wide, so the interval is resampled
            // at the fine step, in order.
            if let Some((lp, ls)) = last
                && n_sub > 1
                && (ls.abs() > 1.0 || slope.abs() > 1.0)
                && lp.gap.min(cur.gap) < STEEP_RESAMPLE_GAP
            {
                steep_near = true;
                st = saved;
                for k in 1..n_sub {
                    let y_k = y_w - h + h * k as f64 / n_sub as f64;
                    let (s_k, _, _) =
                        self.scan_sample(side, frame, rails, y_k, &mut st, &mut evals);
                    feed(s_k, &mut prev1, &mut prev2);
                }
                (cur, slope, conf) = self.scan_sample(side, frame, rails, y_w, &mut st, &mut evals);
            }
            if conf {
                conformal = Some(match conformal {
                    Some((a, _)) => (a, i),
                    None => (i, i),
                });
            }
            feed(cur, &mut prev1, &mut prev2);
            last = Some((cur, slope));
        }
        self.counters.surface_evaluations += evals;
        // Minima of the normal-scaled gap that the vertical gap does not
        // have (a zone whose valley the other zone's steeper overlap hides
        // in the vertical gap, e.g. the root next to a deep flank zone):
        // extra seeds, whose Newton failure is not an error.
        let mut extra = [Seed::default(); MAX_ZONES];
        let mut n_extra = 0usize;
        // Only next to a steep stretch near contact (flange contact; on
        // the tread the two gaps have the same minima) and within the same
        // 1 mm of contact.
        let n_cand_n = if steep_near { n_cand_n } else { 0 };
        for c in cand_n[..n_cand_n]
            .iter()
            .filter(|c| c.ngap < STEEP_NEAR_GAP)
        {
            if !cand[..n_cand]
                .iter()
                .any(|v| (v.wheel_y - c.wheel_y).abs() <= 1.5 * h)
            {
                extra[n_extra] = *c;
                n_extra += 1;
            }
        }
        if local {
            let mut added = false;
            for (k, c) in cand[..n_cand]
                .iter()
                .chain(extra[..n_extra].iter())
                .enumerate()
                .filter(|(_, c)| c.gap < 0.0)
            {
                let is_extra = k >= n_cand;
                if out
                    .all()
                    .iter()
                    .any(|z| (z.wheel_y - c.wheel_y).abs() <= 2.0 * h)
                {
                    continue;
                }
                match self.newton(side, frame, rails, c.wheel_y, c.theta(), c.rail_y) {
                    Some(z) if !is_duplicate(out, &z) => {
                        added |= out.push(z);
                    }
                    Some(_) => {}
                    None => {
                        self.counters.newton_failures += 1;
                        if !is_extra {
                            self.warm.scan_pose = None;
                        }
                    }
                }
            }
            if added {
                self.store_seeds(side, out);
            }
            return Ok(());
        }
        self.warm.conformal[side_index(side)] = conformal;
        out.clear();
        for (k, c) in cand[..n_cand]
            .iter()
            .chain(extra[..n_extra].iter())
            .enumerate()
        {
            let is_extra = k >= n_cand;
            match self.newton(side, frame, rails, c.wheel_y, c.theta(), c.rail_y) {
                // A zone may converge far from its scan minimum where the
                // gap is flat (conformal stretch); duplicates are dropped.
                Some(z) => {
                    if !is_duplicate(out, &z) {
                        out.push(z);
                    }
                }
                _ => {
                    self.counters.newton_failures += 1;
                    if c.gap < 0.0 && !is_extra {
                        return Err(ElasticError::SearchFailed {
                            side,
                            y_m: pose.y,
                            yaw_rad: pose.yaw,
                            reason: format!(
                                "Newton did not converge from the scan minimum at wheel y = {:.3} mm (vertical gap {:.3e} m)",
                                c.wheel_y * 1e3,
                                c.gap
                            ),
                        });
                    }
                }
            }
        }
        self.store_seeds(side, out);
        Ok(())
    }

    /// One sample of the coarse scan at wheel profile coordinate `y_w`: the
    /// wheel circle's lowest point against the local rail slope (refined
    /// once with the rail slope below it) and its vertical gap. Returns the
    /// sample, the rail slope there and whether it is on a conformal stretch.
    fn scan_sample(
        &self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        y_w: f64,
        st: &mut ScanState,
        evals: &mut u64,
    ) -> (Seed, f64, bool) {
        let g = &self.geometry;
        let e1 = frame.r.column(0).into_owned();
        let e3 = frame.r.column(2).into_owned();
        let sg = side.sign();
        let b0 = g.placement().tape_circle_y();
        let r0 = g.placement().r0();
        let (cc, sc) = g.placement().cant_cos_sin();
        let w = g.wheel().eval_with_hint(y_w, &mut st.whint);
        *evals += 1;
        let rho = r0 - w.z;
        let axial = frame.c + frame.r * Vector3::new(0.0, sg * (b0 + y_w), 0.0);
        let mut cur = Seed {
            wheel_y: y_w,
            gap: f64::INFINITY,
            ngap: f64::INFINITY,
            ..Seed::default()
        };
        let mut conformal = false;
        for _ in 0..2 {
            let a = e1.z - st.slope * e1.y;
            let b = e3.z - st.slope * e3.y;
            // theta = atan2(-a, b): the lowest point of the circle against
            // the rail slope.
            let r_ab = (a * a + b * b).sqrt();
            let (s_t, c_t) = (-a / r_ab, b / r_ab);
            let p = axial + (e1 * s_t - e3 * c_t) * rho;
            match g.rail_below(side, rails, p.y, st.rail_guess, &mut st.rhint, evals) {
                Some((y_r, r)) => {
                    let (_, vert) = ElasticGeometry::rail_offsets(side, rails);
                    let zr = g.placement().rail_origin_z() + sc * y_r + cc * r.z + vert;
                    let ty = sg * (cc - sc * r.dz);
                    let tz = sc + cc * r.dz;
                    st.slope = tz / ty;
                    st.rail_guess = y_r;
                    // (Curvatures only when conformal rescans are on: they
                    // cost a pow each.)
                    conformal |= self.settings.conformal_curvature > 0.0
                        && p.z - zr < 1e-3
                        && (w.curvature() - r.curvature()).abs()
                            < self.settings.conformal_curvature
                        && r.curvature().abs() >= self.settings.conformal_min_rail_curvature;
                    cur = Seed {
                        wheel_y: y_w,
                        sin_t: s_t,
                        cos_t: c_t,
                        rail_y: y_r,
                        gap: p.z - zr,
                        ngap: (p.z - zr) / (1.0 + st.slope * st.slope).sqrt(),
                    };
                }
                None => {
                    st.slope = 0.0;
                    cur.gap = f64::INFINITY;
                    cur.ngap = f64::INFINITY;
                    break;
                }
            }
        }
        (cur, st.slope, conformal)
    }

    /// Whether two zones of one wheel (wheel profile coordinates `u1`, `u2`)
    /// belong to one connected overlap: the vertical gap of the wheel circles
    /// (lowest point against the local rail slope, as in the coarse scan) is
    /// negative at 8 evenly spaced points between them (used by
    /// [`crate::ElasticContactSettings::merge_connected`]).
    pub fn zones_connected(
        &mut self,
        side: Side,
        pose: &WheelsetPose3d,
        rails: &RailIrregularitySample,
        u1: f64,
        u2: f64,
    ) -> bool {
        let frame = PoseFrame::new(pose);
        let mut st = ScanState {
            whint: self.geometry.wheel().locate(u1),
            rhint: 0,
            rail_guess: 0.0,
            slope: 0.0,
        };
        let mut evals = 0u64;
        let mut connected = true;
        for k in 1..=8 {
            let y_w = u1 + (u2 - u1) * k as f64 / 9.0;
            // Each sample starts from a flat rail (the scan carries the slope on).
            st.slope = 0.0;
            let (cur, _, _) = self.scan_sample(side, &frame, rails, y_w, &mut st, &mut evals);
            if cur.gap.is_nan() || cur.gap >= 0.0 {
                connected = false;
                break;
            }
        }
        self.counters.surface_evaluations += evals;
        connected
    }
}

fn insert_candidate(
    cand: &mut [Seed; MAX_ZONES],
    n: &mut usize,
    s: Seed,
    key: impl Fn(&Seed) -> f64,
) {
    if *n < MAX_ZONES {
        cand[*n] = s;
        *n += 1;
        return;
    }
    // Replace the worst (largest gap) if this one is better.
    let (mut worst, mut wg) = (0, f64::NEG_INFINITY);
    for (i, c) in cand.iter().enumerate() {
        if key(c) > wg {
            worst = i;
            wg = key(c);
        }
    }
    if key(&s) < wg {
        cand[worst] = s;
    }
}
