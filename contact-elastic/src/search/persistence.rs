//! Effective depths: the saddle between neighbouring touching zones and
//! the shared split of its depth (module docs of [`crate::search`],
//! "Persistence: zones minus saddles").

use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use super::ContactSearch;
use super::refine::finish;
use super::zones::{ContactGeometry, SideZones};
use crate::geometry::PoseFrame;

/// The saddle of the gap between two zones of one wheel: the local minimum
/// of the penetration `D(u)` (maximised over theta and the rail point at a
/// fixed wheel profile coordinate `u`) between two local maxima (module docs,
/// "Persistence: zones minus saddles"). Track frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saddle {
    /// Wheel lateral surface parameter, m.
    pub wheel_y: f64,
    /// Wheel angular surface parameter, rad.
    pub theta: f64,
    /// Rail lateral surface parameter, m.
    pub rail_y: f64,
    /// Penetration at the saddle, m (positive: the two zones' overlaps are connected).
    pub penetration: f64,
    /// The saddle's depth as a term of an effective penetration (weight 1):
    /// its wheel point, the unit rail normal there (out of the rail) and the
    /// pose derivatives of its depth (envelope theorem, as at a zone).
    pub depth: DepthTerm,
    /// Iterations of the saddle refinement (each one [`ContactSearch`] inner solve).
    pub iterations: u32,
}

/// One raw depth (a zone's or a saddle's) in the linearisation of an
/// effective penetration: its weight, and the point and normal whose
/// approach is the raw depth's rate, with its pose derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthTerm {
    /// d(effective penetration)/d(this raw depth).
    pub weight: f64,
    /// Wheel point of the raw depth (zone or saddle), track frame, m.
    pub wheel_point: Vector3<f64>,
    /// Unit rail normal there, track frame.
    pub normal: Vector3<f64>,
    /// d(raw depth)/d(y, z, roll, yaw).
    pub dpen: [f64; 4],
}

impl DepthTerm {
    /// The raw depth of `z` (a zone, or the converged point of a saddle
    /// refinement) with weight 1.
    #[inline]
    pub(super) fn of_zone(z: &ContactGeometry) -> Self {
        Self {
            weight: 1.0,
            wheel_point: z.wheel_point,
            normal: z.normal,
            dpen: [z.dpen_dy, z.dpen_dz, z.dpen_droll, z.dpen_dyaw],
        }
    }

    #[inline]
    fn scaled(&self, w: f64) -> Self {
        Self {
            weight: self.weight * w,
            ..*self
        }
    }
}

/// Most raw depths in one effective penetration (the zone, and per
/// neighbouring saddle the neighbour and the saddle, plus the zone again).
pub const MAX_DEPTH_TERMS: usize = 7;

/// An effective penetration's linearisation: `d e = sum_k weight_k d D_k`
/// over raw depths `D_k` whose rate is the approach `-n_k . v(P_k)` of the
/// wheel's material point `P_k` along `n_k` (the envelope theorem at each
/// stationary point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveDepth {
    terms: [DepthTerm; MAX_DEPTH_TERMS],
    len: usize,
}

impl Default for EffectiveDepth {
    #[inline]
    fn default() -> Self {
        let t = DepthTerm {
            weight: 0.0,
            wheel_point: Vector3::zeros(),
            normal: Vector3::z(),
            dpen: [0.0; 4],
        };
        Self {
            terms: [t; MAX_DEPTH_TERMS],
            len: 0,
        }
    }
}

impl EffectiveDepth {
    #[inline]
    pub(super) fn of_zone(z: &ContactGeometry) -> Self {
        let mut e = Self::default();
        e.push(DepthTerm::of_zone(z));
        e
    }

    #[inline]
    fn push(&mut self, t: DepthTerm) {
        if t.weight != 0.0 && self.len < MAX_DEPTH_TERMS {
            self.terms[self.len] = t;
            self.len += 1;
        }
    }

    /// The terms.
    pub fn terms(&self) -> &[DepthTerm] {
        &self.terms[..self.len]
    }

    /// Pose derivatives `[d/dy, d/dz, d/droll, d/dyaw]`.
    pub fn dpen(&self) -> [f64; 4] {
        let mut d = [0.0; 4];
        for t in self.terms() {
            for (dk, tk) in d.iter_mut().zip(t.dpen) {
                *dk += t.weight * tk;
            }
        }
        d
    }

    /// Rate, m/s (positive: approaching), for the wheelset velocity `v` of
    /// its centre `c` and angular velocity `omega` (track frame).
    pub fn rate(&self, c: &Vector3<f64>, v: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
        self.terms()
            .iter()
            .map(|t| -t.weight * t.normal.dot(&(v + omega.cross(&(t.wheel_point - c)))))
            .sum()
    }
}

impl ContactSearch {
    /// Effective penetrations of one wheel's zones (module docs,
    /// "Persistence: zones minus saddles"): the saddle between each pair of
    /// neighbouring touching zones is refined ([`Self::saddle`]); a saddle
    /// with positive penetration `s` between zones `L` and `R` (heights above
    /// it `p_L = D_L - s`, `p_R = D_R - s`) is subtracted from both, `L`
    /// taking the share `p_R / (p_L + p_R)` of `s` and `R` the rest.
    pub(super) fn persistence(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        zones: &mut SideZones,
    ) {
        zones.sort_field_to_flange();
        let n = zones.all().len();
        for z in zones.all_mut() {
            z.effective_penetration = z.penetration;
            z.saddle = None;
            z.effective = EffectiveDepth::of_zone(z);
        }
        if n < 2 {
            return;
        }
        for i in 0..n - 1 {
            let (a, b) = (zones.all()[i], zones.all()[i + 1]);
            if !(a.penetration > 0.0 && b.penetration > 0.0) {
                continue;
            }
            self.counters.saddle_searches += 1;
            let Some(s) = self.saddle(side, frame, rails, &a, &b) else {
                self.counters.saddle_failures += 1;
                continue;
            };
            if s.penetration <= 0.0 {
                continue;
            }
            let pa = (a.penetration - s.penetration).max(0.0);
            let pb = (b.penetration - s.penetration).max(0.0);
            let sum = pa + pb;
            // Shares of the saddle and their gradients with respect to
            // (D_a, D_b, s): phi_a = p_b / (p_a + p_b).
            let (phi_a, dphi) = if sum > 0.0 {
                let q = 1.0 / (sum * sum);
                let dpa = if a.penetration > s.penetration {
                    1.0
                } else {
                    0.0
                };
                let dpb = if b.penetration > s.penetration {
                    1.0
                } else {
                    0.0
                };
                // d phi_a = (p_a dp_b - p_b dp_a) / sum^2, dp = dD - ds.
                let d_da = -pb * dpa * q;
                let d_db = pa * dpb * q;
                let d_ds = (-pa * dpb + pb * dpa) * q;
                (pb / sum, [d_da, d_db, d_ds])
            } else {
                (0.5, [0.0; 3])
            };
            let ss = s.penetration;
            let terms_s = s.depth;
            // Zone a: e_a -= phi_a s; d(phi_a s) = phi_a ds + s dphi_a.
            // Zone b: e_b -= (1 - phi_a) s; d = (1 - phi_a) ds - s dphi_a.
            let ta = DepthTerm::of_zone(&a);
            let tb = DepthTerm::of_zone(&b);
            for (k, sign, share) in [(i, 1.0, phi_a), (i + 1, -1.0, 1.0 - phi_a)] {
                let z = &mut zones.all_mut()[k];
                z.effective_penetration -= share * ss;
                z.effective.push(ta.scaled(-sign * ss * dphi[0]));
                z.effective.push(tb.scaled(-sign * ss * dphi[1]));
                z.effective
                    .push(terms_s.scaled(-share - sign * ss * dphi[2]));
                if z.saddle.is_none_or(|o| s.penetration > o.penetration) {
                    z.saddle = Some(s);
                }
            }
        }
    }

    /// The saddle between zones `a` (larger `wheel_y`) and `b` of one wheel:
    /// the minimum of `D(u)` on `(b.wheel_y, a.wheel_y)`, where `phi = -dD/du`
    /// ([`Self::at_u`]) falls through zero. Safeguarded Newton on `phi` with
    /// the bracket `phi(lo) > 0 > phi(hi)` (both ends are maxima of D),
    /// bisection when the Newton step leaves it or points to a maximum, and
    /// the step halved back toward the last solved point where the inner
    /// solve fails. `None` when no point of the interval solves.
    fn saddle(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        a: &ContactGeometry,
        b: &ContactGeometry,
    ) -> Option<Saddle> {
        let tol = self.settings.newton_tolerance;
        let (mut lo, mut hi) = (b.wheel_y, a.wheel_y);
        if hi - lo <= tol {
            return None;
        }
        // Start at the middle, the surface parameters interpolated; if that
        // does not solve, at the quarter points from the nearer zone.
        let mut start = None;
        let mut hints = (0, 0);
        for (f, from) in [(0.5, None), (0.25, Some(b)), (0.75, Some(a))] {
            let u = lo + f * (hi - lo);
            let (th0, v0) = match from {
                None => (
                    b.theta + f * (a.theta - b.theta),
                    b.rail_y + f * (a.rail_y - b.rail_y),
                ),
                Some(z) => (z.theta, z.rail_y),
            };
            hints = (
                self.geometry.wheel().locate(u),
                self.geometry.rail().locate(v0),
            );
            if let Some(x) = self.at_u(side, frame, rails, u, th0, v0, &mut hints) {
                start = Some((u, x));
                break;
            }
        }
        let (mut u, (mut th, mut v, mut w, mut r, mut phi, mut dphi)) = start?;
        let max_it = self.settings.max_newton_iterations * 3;
        for it in 1..=max_it {
            if phi > 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            let newton = u - phi / dphi;
            let un = if dphi < 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if phi == 0.0 || (un - u).abs() <= tol || hi - lo <= tol || it == max_it {
                let g = finish(side, frame, u, th, v, &w, &r, it);
                return Some(Saddle {
                    wheel_y: u,
                    theta: th,
                    rail_y: v,
                    penetration: g.penetration,
                    depth: DepthTerm::of_zone(&g),
                    iterations: it,
                });
            }
            // Shrink the bracket past each failed point (it is on the side
            // of the step) and back off toward the solved one.
            let (un, x) =
                self.at_u_toward(side, frame, rails, u, un, (th, v), &mut hints, |t| {
                    if t > u {
                        hi = hi.min(t);
                    } else {
                        lo = lo.max(t);
                    }
                })?;
            u = un;
            (th, v, w, r, phi, dphi) = x;
        }
        None
    }
}
