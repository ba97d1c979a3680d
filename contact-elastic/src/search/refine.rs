//! Newton on the contact conditions F1 = F2 = F3 = 0: the rail point
//! closest to a wheel point, theta at a fixed wheel profile coordinate, and
//! the safeguarded outer iteration to a zone's point of maximum
//! interpenetration (module docs of [`crate::search`], "Problem").

use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

use super::ContactSearch;
use super::persistence::EffectiveDepth;
use super::zones::ContactGeometry;
use crate::geometry::{PoseFrame, RailPoint, WheelPoint};

/// A solution of [`ContactSearch::at_u`] at a wheel profile coordinate `u`:
/// `(theta, rail_y, wheel point, rail point, phi, dphi/du)`.
pub(super) type AtU = (f64, f64, WheelPoint, RailPoint, f64, f64);
impl ContactSearch {
    /// Closest rail point to the wheel point `w`: Newton on F1(y_r) = 0 from
    /// `v0` with a 2 mm step limit.
    #[inline]
    fn inner(
        &mut self,
        side: Side,
        rails: &RailIrregularitySample,
        w: &WheelPoint,
        v0: f64,
        hint: &mut usize,
    ) -> Option<(f64, RailPoint)> {
        let g = &self.geometry;
        let (ra, rb) = g.rail_range();
        let mut v = v0;
        for _ in 0..40 {
            let r = g.rail_eval(side, rails, v, hint);
            self.counters.surface_evaluations += 1;
            let dy = w.p.y - r.q[0];
            let dz = w.p.z - r.q[1];
            let f = dy * r.t[0] + dz * r.t[1];
            let df = -(r.t[0] * r.t[0] + r.t[1] * r.t[1]) + dy * r.tt[0] + dz * r.tt[1];
            let mut dv = if df < 0.0 { f / df } else { -f.signum() * 2e-3 };
            dv = dv.clamp(-2e-3, 2e-3);
            if dv.abs() <= 1e-14 {
                return Some((v, r));
            }
            v -= dv;
            if !(v > ra && v < rb) {
                return None;
            }
        }
        None
    }

    /// [`Self::at_u`] at `target` from the surface parameters `(theta,
    /// v)` solved at `u`; where it does not solve, at the step from `u`
    /// halved until it does. `failed` sees each trial point that did not
    /// solve. Returns the point reached and its solution; `None` when the
    /// step has shrunk to the Newton tolerance.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn at_u_toward(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        u: f64,
        target: f64,
        (th, v): (f64, f64),
        hints: &mut (usize, usize),
        mut failed: impl FnMut(f64),
    ) -> Option<(f64, AtU)> {
        let tol = self.settings.newton_tolerance;
        let mut trial = target;
        loop {
            if let Some(x) = self.at_u(side, frame, rails, trial, th, v, hints) {
                return Some((trial, x));
            }
            failed(trial);
            trial = u + 0.5 * (trial - u);
            if (trial - u).abs() <= tol {
                return None;
            }
        }
    }

    /// Solves F3 = 0 (and F1 = 0 by [`Self::inner`]) for `theta` at a fixed
    /// wheel parameter `u`, by Newton with the total derivative along F1 = 0.
    /// Returns the point and `phi = F2 / |n|` with `d phi / du` along the
    /// manifold F1 = F3 = 0 ([`AtU`]).
    pub(super) fn at_u(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        u: f64,
        th0: f64,
        v0: f64,
        hints: &mut (usize, usize),
    ) -> Option<AtU> {
        let sg = side.sign();
        let r0 = self.geometry.placement().r0();
        let tol = self.settings.newton_tolerance;
        let (mut th, mut v) = (th0, v0);
        for _ in 0..self.settings.max_newton_iterations {
            self.counters.newton_iterations += 1;
            let w = self.geometry.wheel_eval(side, frame, u, th, &mut hints.0);
            self.counters.surface_evaluations += 1;
            let (vn, r) = self.inner(side, rails, &w, v, &mut hints.1)?;
            v = vn;
            let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
            let t = Vector3::new(0.0, r.t[0], r.t[1]);
            let tt = Vector3::new(0.0, r.tt[0], r.tt[1]);
            let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
            let nn = Vector3::new(0.0, -sg * r.tt[1], sg * r.tt[0]);
            let (j1u, j1t, j1v) = (w.p_y.dot(&t), w.p_t.dot(&t), -t.dot(&t) + d.dot(&tt));
            let (j2u, j2t, j2v) = (w.p_yy.dot(&nr), w.p_yt.dot(&nr), w.p_y.dot(&nn));
            let (j3u, j3t, j3v) = (j2t, w.p_tt.dot(&nr), w.p_t.dot(&nn));
            let f3 = w.p_t.dot(&nr);
            if j1v == 0.0 {
                return None;
            }
            let d3 = j3t - j3v * j1t / j1v;
            if !(d3.is_finite() && d3 != 0.0) {
                return None;
            }
            let dth = (f3 / d3).clamp(-0.1, 0.1);
            if r0 * dth.abs() <= tol || f3 == 0.0 {
                // d(theta, v)/du along F1 = F3 = 0.
                let det = j1t * j3v - j1v * j3t;
                let (dtdu, dvdu) = if det != 0.0 {
                    (
                        (-j1u * j3v + j1v * j3u) / det,
                        (-j1t * j3u + j3t * j1u) / det,
                    )
                } else {
                    (0.0, -j1u / j1v)
                };
                // phi = F2 / |n|, and |n| varies with the rail point:
                // d|n|/dv = n . dn/dv / |n| (zero effect at phi = 0 only).
                let nrm = nr.norm();
                let phi = w.p_y.dot(&nr) / nrm;
                let dnrm_dv = nr.dot(&nn) / nrm;
                let dphi = (j2u + j2t * dtdu + j2v * dvdu - phi * dnrm_dv * dvdu) / nrm;
                return Some((th, v, w, r, phi, dphi));
            }
            th -= dth;
            if th.abs() >= 1.2 {
                return None;
            }
        }
        None
    }

    /// The point of maximum interpenetration of one zone from `(u0, th0,
    /// v0)`. With theta and the rail point eliminated ([`Self::at_u`]), the
    /// remaining condition `phi(u) = F2/|n| = 0` (`phi = -dD/du` for the
    /// penetration D) is solved by a safeguarded Newton iteration that keeps
    /// a bracket `phi(lo) < 0 < phi(hi)` around a maximum of D, expanding it
    /// in 0.5 mm steps when Newton points to a minimum. This is needed where
    /// the profiles are conformal: the S1002 flange root and the UIC60 gauge
    /// corner have the same 13 mm radius, so D is flat there and its maximum
    /// sits at a curvature jump of the profiles.
    pub(super) fn newton(
        &mut self,
        side: Side,
        frame: &PoseFrame,
        rails: &RailIrregularitySample,
        u0: f64,
        th0: f64,
        v0: f64,
    ) -> Option<ContactGeometry> {
        let (wa, wb) = self.geometry.wheel_range();
        let tol = self.settings.newton_tolerance;
        let mut hints = (
            self.geometry.wheel().locate(u0),
            self.geometry.rail().locate(v0),
        );
        let mut u = u0;
        let (mut th, mut v, mut w, mut r, mut phi, mut dphi) =
            self.at_u(side, frame, rails, u, th0, v0, &mut hints)?;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut expand = 5e-4;
        for it in 1..=self.settings.max_newton_iterations * 3 {
            if phi == 0.0 {
                return Some(finish(side, frame, u, th, v, &w, &r, it));
            }
            if phi < 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            let newton = u - phi / dphi;
            let bracketed = lo.is_finite() && hi.is_finite();
            let un = if dphi > 0.0 && newton > lo && newton < hi && (newton - u).abs() <= 3e-3 {
                newton
            } else if bracketed {
                0.5 * (lo + hi)
            } else {
                let step = if phi < 0.0 { expand } else { -expand };
                expand *= 1.5;
                u + step
            };
            if (un - u).abs() <= tol || (bracketed && hi - lo <= tol) {
                return Some(finish(side, frame, u, th, v, &w, &r, it));
            }
            if !(un > wa && un < wb) {
                return None;
            }
            // Where theta or the rail point cannot be solved at the trial
            // point (e.g. a Newton step from the conformal root onto the
            // flange flank), back off toward the last solved point instead
            // of giving up.
            let (un, x) =
                self.at_u_toward(side, frame, rails, u, un, (th, v), &mut hints, |_| {})?;
            u = un;
            (th, v, w, r, phi, dphi) = x;
        }
        None
    }
}

/// The zone's geometry at a converged point.
#[inline]
pub(super) fn finish(
    side: Side,
    frame: &PoseFrame,
    u: f64,
    th: f64,
    v: f64,
    w: &WheelPoint,
    r: &RailPoint,
    it: u32,
) -> ContactGeometry {
    let sg = side.sign();
    let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
    let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
    let n = nr / nr.norm();
    let pen = -d.dot(&n);
    let arm = w.p - frame.c;
    let na = n.dot(&frame.r.column(1));
    ContactGeometry {
        wheel_y: u,
        theta: th,
        rail_y: v,
        penetration: pen,
        wheel_point: w.p,
        rail_point: Vector3::new(w.p.x, r.q[0], r.q[1]),
        point: w.p + n * (0.5 * pen),
        normal: n,
        angle: (-sg * n.y).atan2(n.z),
        rolling_radius: w.rho,
        longitudinal_offset: w.rho * th.sin(),
        wheel_longitudinal_curvature: (1.0 - na * na).max(0.0).sqrt() / w.rho,
        wheel_lateral_curvature: w.curvature,
        rail_lateral_curvature: r.curvature,
        dpen_dy: -n.y,
        dpen_dz: -n.z,
        dpen_droll: -n.dot(&frame.roll_axis.cross(&arm)),
        dpen_dyaw: -n.dot(&Vector3::z().cross(&arm)),
        newton_iterations: it,
        effective_penetration: pen,
        saddle: None,
        effective: EffectiveDepth::default(),
    }
}

#[cfg(test)]
mod jacobian_tests {
    use super::*;
    use crate::geometry::{ElasticGeometry, WheelsetPose3d};
    use crate::search::{SearchSettings, WheelsetZones};
    use wheel_rail::{builtin, placement::PlacementParams};

    fn residual(g: &ElasticGeometry, side: Side, f: &PoseFrame, x: [f64; 3]) -> [f64; 3] {
        let rails = RailIrregularitySample::default();
        let sg = side.sign();
        let (mut h1, mut h2) = (0, 0);
        let w = g.wheel_eval(side, f, x[0], x[1], &mut h1);
        let r = g.rail_eval(side, &rails, x[2], &mut h2);
        let d = Vector3::new(0.0, w.p.y - r.q[0], w.p.z - r.q[1]);
        let t = Vector3::new(0.0, r.t[0], r.t[1]);
        let nr = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]);
        [d.dot(&t), w.p_y.dot(&nr), w.p_t.dot(&nr)]
    }

    /// The solver's own derivatives against finite differences: at wheel
    /// parameters `u` around found zones (and off them, where phi != 0),
    /// [`ContactSearch::at_u`] (the inner Newton on F1 = F3 = 0 with the
    /// exact Jacobian) returns a point where F1 and F3 of the module docs
    /// (evaluated here by `residual`) vanish, `phi = F2 / |n|`, and the total
    /// derivative `dphi/du` it builds from its 3x3 Jacobian (the outer
    /// Newton's slope) matches a central difference of its own `phi`.
    #[test]
    fn newton_jacobian_matches_finite_differences() {
        let g = ElasticGeometry::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap();
        let rails = RailIrregularitySample::default();
        let mut search = ContactSearch::new(g.clone(), SearchSettings::default()).unwrap();
        let mut checked = 0;
        for pose in [
            WheelsetPose3d {
                y: 0.006,
                z: 0.4601,
                roll: 0.002,
                yaw: 0.01,
            },
            WheelsetPose3d {
                y: -0.003,
                z: 0.46,
                roll: -0.001,
                yaw: -0.02,
            },
        ] {
            let f = PoseFrame::new(&pose);
            let mut zones = WheelsetZones::default();
            search
                .search_cold_in_place(&pose, &rails, &mut zones)
                .unwrap();
            for side in Side::BOTH {
                for z in zones.side(side).all() {
                    for du in [0.0, 4e-4, -4e-4, 1.5e-3] {
                        let u = z.wheel_y + du;
                        let mut hints = (g.wheel().locate(u), g.rail().locate(z.rail_y));
                        let Some((th, v, _, _, phi, dphi)) =
                            search.at_u(side, &f, &rails, u, z.theta, z.rail_y, &mut hints)
                        else {
                            continue;
                        };
                        let res = residual(&g, side, &f, [u, th, v]);
                        assert!(
                            res[0].abs() < 1e-12 && res[2].abs() < 1e-10,
                            "{side:?} u = {u}: F1, F3 = {res:?} at the solved point"
                        );
                        let (mut h2, sg) = (0, side.sign());
                        let r = g.rail_eval(side, &rails, v, &mut h2);
                        let nrm = Vector3::new(0.0, -sg * r.t[1], sg * r.t[0]).norm();
                        assert!((phi - res[1] / nrm).abs() < 1e-12, "phi {phi} vs F2/|n|");
                        let h = 1e-6;
                        let mut at = |x: f64| {
                            let mut hints = (g.wheel().locate(x), g.rail().locate(v));
                            search
                                .at_u(side, &f, &rails, x, th, v, &mut hints)
                                .expect("at_u next to a solved point")
                                .4
                        };
                        let num = (at(u + h) - at(u - h)) / (2.0 * h);
                        assert!(
                            (num - dphi).abs() < 1e-5 * (1.0 + num.abs()),
                            "{side:?} u = {u}: dphi/du {dphi} vs {num}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 12, "only {checked} points checked");
    }
}
