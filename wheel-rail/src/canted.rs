//! The canted rail: a rail profile turned by the rail inclination, seen from
//! the track cross-section, and its inversion "which rail point lies at this
//! track lateral position" (shared by the planar contact of
//! [`crate::planar`] and the 3D elastic contact search).
//!
//! With the cant `(cos, sin)` the rail profile point `(y_r, z_r(y_r))` lies
//! at `u = cos y_r - sin z_r` across the track (from the rail origin, mirrored
//! for the right rail) and at `Z_c = sin y_r + cos z_r` above the rail origin
//! ([`Placement::rail_to_track`]). On the usable range `du/dy_r = cos - sin z_r'
//! > 0`, so `y_r(u)` is a function; [`CantedRail::invert`] finds it by
//! safeguarded Newton on `cos y_r - sin z_r(y_r) - u = 0` to the tolerances
//! of [`InversionOptions`].
//!
//! **Tables.** The canted rail is also tabulated once as quintic Hermite
//! splines in `u` through the rail profile's own knots (exact values, slopes
//! and one-sided second derivatives there): `y_r(u)` with `dy_r/du = 1/D`,
//! `d2y_r/du2 = sin z_r'' / D^3`, and `Z_c(u)` with `dZ_c/du = (sin + cos z_r') / D`,
//! `d2Z_c/du2 = z_r'' / D^3` (`D = cos - sin z_r'`). Between knots the tables
//! agree with the exact map to 1e-13 m and 1e-10 in relative slope (nodes
//! are added until they do; tested), so
//! [`CantedRail::guess`] seeds the exact inversion within one Newton step and
//! [`CantedRail::surface`] gives the canted rail's height and slope without
//! any inversion (the planar contact's gap scan, which only needs signs).

use crate::WheelRailError;
use crate::placement::{Placement, Side};
use crate::profile::{HermiteNode, Profile, ProfilePoint, quintic_hermite};

/// Value and slope of the quintic `c` at local coordinate `t`.
fn poly(c: &[f64; 6], t: f64) -> (f64, f64) {
    let z = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
    let dz = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
    (z, dz)
}

/// Largest difference of the tables from the exact map, m (see [`CantedRail::new`]).
pub const TABLE_TOLERANCE: f64 = 1e-13;

/// Largest relative difference of the tabulated slope dZ_c/du from the exact one.
pub const TABLE_SLOPE_TOLERANCE: f64 = 1e-10;

/// Refinement passes of the tables at most (each halves the failing intervals).
const TABLE_MAX_PASSES: usize = 12;

/// Tolerances and conventions of one user of [`CantedRail::invert`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InversionOptions {
    /// Newton iterations at most.
    pub max_iterations: usize,
    /// If the residual at the guess exceeds this (m), Newton restarts from
    /// the small-cant estimate `u / cos` instead.
    pub far_guess: f64,
    /// Converged when |cos y_r - sin z_r - u| is at most this, m.
    pub residual_tolerance: f64,
    /// Converged when the Newton step is at most this, m.
    pub step_tolerance: f64,
    /// On convergence by the step size, return the stepped point (evaluated
    /// again) rather than the last evaluated one.
    pub reevaluate_on_step: bool,
}

impl InversionOptions {
    /// The planar contact geometry's ([`crate::planar`]): residual 1e-17 m.
    pub const PLANAR: Self = Self {
        max_iterations: 100,
        far_guess: 1e-3,
        residual_tolerance: 1e-17,
        step_tolerance: 2e-16,
        reevaluate_on_step: false,
    };

    /// The 3D elastic contact search's (crate `contact-elastic`): residual 1e-15 m.
    pub const ELASTIC: Self = Self {
        max_iterations: 60,
        far_guess: 2e-3,
        residual_tolerance: 1e-15,
        step_tolerance: 1e-15,
        reevaluate_on_step: true,
    };
}

/// Search hints of a marching caller of the tables and the profile (interval indices).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CantedHints {
    /// Interval of the rail profile.
    pub profile: usize,
    /// Interval of the `u` tables.
    pub table: usize,
}

/// A rail profile placed with its cant: inversion and tables (module docs).
#[derive(Clone, Debug)]
pub struct CantedRail {
    profile: Profile,
    cos: f64,
    sin: f64,
    origin_y: f64,
    range: (f64, f64),
    u_range: (f64, f64),
    inverse: Profile,
    surface: Profile,
}

impl CantedRail {
    /// The rail `profile` with the cant and origin of `placement`, used over
    /// the rail profile range `range` (m; inside the profile's extent), which
    /// must be where `cos - sin z_r' > 0`.
    ///
    /// Errors: an empty or out-of-extent range, or a range where the canted
    /// rail is not a function of the track lateral position.
    pub fn new(
        profile: Profile,
        placement: &Placement,
        range: (f64, f64),
    ) -> Result<Self, WheelRailError> {
        let (cos, sin) = placement.cant_cos_sin();
        let (a, b) = range;
        let (pa, pb) = profile.y_range();
        if !(a < b && a >= pa && b <= pb) {
            return Err(WheelRailError::InvalidInput {
                field: format!("rail profile {} range", profile.name()),
                message: format!(
                    "[{:.4}, {:.4}] mm is not a non-empty part of the profile's [{:.4}, {:.4}] mm",
                    a * 1e3,
                    b * 1e3,
                    pa * 1e3,
                    pb * 1e3
                ),
            });
        }
        let u_range = (
            cos * a - sin * profile.height(a),
            cos * b - sin * profile.height(b),
        );
        let bad = |message: String| WheelRailError::InvalidInput {
            field: format!("rail profile {}", profile.name()),
            message,
        };
        // Nodes: the range ends and every profile knot strictly inside, then
        // midpoints (in y_r) of every table interval that misses the exact
        // map at its quarter points, until none does (at most
        // TABLE_MAX_PASSES - 1 halvings of a profile interval).
        let initial: Vec<f64> = std::iter::once(a)
            .chain(profile.knots().iter().copied().filter(|&k| k > a && k < b))
            .chain(std::iter::once(b))
            .collect();
        let node = |y: f64| Self::node(&profile, cos, sin, y).map_err(|e| bad(e.clone()));
        let mut inv = Vec::with_capacity(2 * initial.len());
        let mut sur = Vec::with_capacity(2 * initial.len());
        let first = node(a)?;
        inv.push(first.0);
        sur.push(first.1);
        let mut hint = profile.locate(a);
        // Intervals still to check, right end first (depth-first, in order).
        let mut stack: Vec<(f64, (HermiteNode, HermiteNode), usize)> = Vec::with_capacity(32);
        for &yb in initial[1..].iter() {
            stack.push((yb, node(yb)?, 0));
            while let Some(&(yr, (ir, sr), depth)) = stack.last() {
                let (il, sl) = (inv[inv.len() - 1], sur[sur.len() - 1]);
                let yl = il.z;
                let ok = depth + 1 >= TABLE_MAX_PASSES || {
                    let ci = quintic_hermite(
                        ir.y - il.y,
                        (il.z, il.dz, il.d2z_right),
                        (ir.z, ir.dz, ir.d2z_left),
                    );
                    let cs = quintic_hermite(
                        sr.y - sl.y,
                        (sl.z, sl.dz, sl.d2z_right),
                        (sr.z, sr.dz, sr.d2z_left),
                    );
                    [0.25, 0.5, 0.75].iter().all(|t| {
                        let y = yl + t * (yr - yl);
                        let p = profile.eval_with_hint(y, &mut hint);
                        let d = cos - sin * p.dz;
                        let u = cos * y - sin * p.z;
                        let (iy, iz) = (poly(&ci, u - il.y), poly(&cs, u - sl.y));
                        let slope = (sin + cos * p.dz) / d;
                        (iy.0 - y).abs() <= TABLE_TOLERANCE
                            && (iz.0 - (sin * y + cos * p.z)).abs() <= TABLE_TOLERANCE
                            && (iz.1 - slope).abs() <= TABLE_SLOPE_TOLERANCE * (1.0 + slope.abs())
                    })
                };
                if ok {
                    stack.pop();
                    inv.push(ir);
                    sur.push(sr);
                } else {
                    let ym = 0.5 * (yl + yr);
                    let nm = node(ym)?;
                    let top = stack.len() - 1;
                    stack[top].2 = depth + 1;
                    stack.push((ym, nm, depth + 1));
                }
            }
        }
        let name = format!("{} canted", profile.name());
        let inverse = Profile::from_hermite_nodes(&name, &inv)?;
        let surface = Profile::from_hermite_nodes(&name, &sur)?;
        Ok(Self {
            profile,
            cos,
            sin,
            origin_y: placement.rail_origin_y(),
            range,
            u_range,
            inverse,
            surface,
        })
    }

    /// The nodes of the `y_r(u)` and `Z_c(u)` tables at rail profile
    /// coordinate `y` (one-sided second derivatives at a profile knot).
    fn node(
        profile: &Profile,
        cos: f64,
        sin: f64,
        y: f64,
    ) -> Result<(HermiteNode, HermiteNode), String> {
        let i = profile.locate(y);
        let right = profile.eval_interval(i, y);
        // At a knot the interval ending there gives the left second derivative.
        let left = if i > 0 && y == profile.knots()[i] {
            profile.eval_interval(i - 1, y)
        } else {
            right
        };
        let d = cos - sin * right.dz;
        if d.is_nan() || d <= 0.0 {
            return Err(format!(
                "slope {:.3} at y = {:.3} mm is too steep for the rail inclination",
                right.dz,
                y * 1e3
            ));
        }
        let d3 = d * d * d;
        let u = cos * y - sin * right.z;
        Ok((
            HermiteNode {
                y: u,
                z: y,
                dz: 1.0 / d,
                d2z_left: sin * left.d2z / d3,
                d2z_right: sin * right.d2z / d3,
            },
            HermiteNode {
                y: u,
                z: sin * y + cos * right.z,
                dz: (sin + cos * right.dz) / d,
                d2z_left: left.d2z / d3,
                d2z_right: right.d2z / d3,
            },
        ))
    }

    /// The rail profile (rail profile frame, untilted).
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Tabulated slope `dZ_c/du` at `u`, or `None` off the usable rail
    /// (the slope of [`CantedRail::surface`], inlined into marching scans).
    #[inline(always)]
    pub(crate) fn surface_slope(&self, u: f64, hint: &mut usize) -> Option<f64> {
        if u < self.u_range.0 || u > self.u_range.1 {
            return None;
        }
        Some(self.surface.dz_with_hint(u, hint))
    }

    /// The `Z_c(u)` table (u and heights in m).
    pub(crate) fn surface_table(&self) -> &Profile {
        &self.surface
    }

    /// Usable rail profile range `(y_min, y_max)`, m.
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// Range of `u` over the usable rail, m (increasing with `y_r`).
    pub fn u_range(&self) -> (f64, f64) {
        self.u_range
    }

    /// `u` (m, across the canted rail from its origin, toward the field
    /// side) of the track lateral position `y_track` (m) on `side`.
    #[inline]
    pub fn u_at(&self, side: Side, y_track: f64) -> f64 {
        side.sign() * y_track - self.origin_y
    }

    /// Tabulated rail profile coordinate `y_r(u)` (m), clamped to the usable
    /// range: a seed for [`CantedRail::invert`] (within 1e-13 m of the root).
    #[inline]
    pub fn guess(&self, u: f64, hint: &mut usize) -> f64 {
        self.inverse
            .eval_with_hint(u, hint)
            .z
            .clamp(self.range.0, self.range.1)
    }

    /// Tabulated height `Z_c(u)` of the canted rail above its origin and its
    /// derivatives with respect to `u`, or `None` off the usable rail.
    #[inline]
    pub fn surface(&self, u: f64, hint: &mut usize) -> Option<ProfilePoint> {
        if u < self.u_range.0 || u > self.u_range.1 {
            return None;
        }
        Some(self.surface.eval_with_hint(u, hint))
    }

    /// Rail profile coordinate `y_r` (m) and profile point of the canted rail
    /// point at `u` (m), or `None` off the usable rail: safeguarded Newton
    /// from `guess` (m) on the rail profile, searching its intervals from
    /// `*hint`. Every Newton iteration's profile evaluation adds one to
    /// `evals` (the final re-evaluation of a converged point does not).
    #[inline]
    pub fn invert(
        &self,
        u: f64,
        guess: f64,
        hint: &mut usize,
        opts: &InversionOptions,
        evals: &mut u64,
    ) -> Option<(f64, ProfilePoint)> {
        if u < self.u_range.0 || u > self.u_range.1 {
            return None;
        }
        let (c, s) = (self.cos, self.sin);
        let (mut lo, mut hi) = self.range;
        let mut y = guess.clamp(lo, hi);
        for k in 0..opts.max_iterations {
            let p = self.profile.eval_with_hint(y, hint);
            *evals += 1;
            let f = c * y - s * p.z - u;
            if k == 0 && f.abs() > opts.far_guess {
                // Far guess (first point of a scan): restart from the small-cant estimate.
                y = (u / c).clamp(lo, hi);
                continue;
            }
            if f.abs() <= opts.residual_tolerance {
                return Some((y, p));
            }
            if f > 0.0 {
                hi = y;
            } else {
                lo = y;
            }
            let mut yn = y - f / (c - s * p.dz);
            if !(yn > lo && yn < hi) {
                yn = 0.5 * (lo + hi);
            }
            if (yn - y).abs() <= opts.step_tolerance {
                if opts.reevaluate_on_step {
                    return Some((yn, self.profile.eval_with_hint(yn, hint)));
                }
                return Some((y, p));
            }
            y = yn;
        }
        Some((y, self.profile.eval_with_hint(y, hint)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;
    use crate::placement::PlacementParams;

    fn canted(cant: f64) -> CantedRail {
        let rail = builtin::uic60();
        let params = PlacementParams {
            cant,
            ..PlacementParams::default()
        };
        let pl = Placement::new(params, &rail).unwrap();
        let r = rail.y_range();
        CantedRail::new(rail, &pl, (r.0 + 1e-4, r.1 - 1e-4)).unwrap()
    }

    /// The tables agree with the exact inversion (an identity check of the
    /// Hermite construction: u(y_r(u)) = u and Z_c(u) = sin y_r + cos z_r).
    #[test]
    fn tables_match_the_exact_inversion() {
        for cant in [0.0, (1.0_f64 / 40.0).atan(), (1.0_f64 / 25.0).atan()] {
            let cr = canted(cant);
            let (ua, ub) = cr.u_range();
            let (mut h1, mut h2, mut h3) = (0, 0, 0);
            let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
            let mut evals = 0;
            for k in 0..=20_000 {
                let u = ua + (ub - ua) * k as f64 / 20_000.0;
                let g = cr.guess(u, &mut h1);
                let (y, p) = cr
                    .invert(u, g, &mut h2, &InversionOptions::PLANAR, &mut evals)
                    .unwrap();
                let t = cr.surface(u, &mut h3).unwrap();
                let zc = cr.sin * y + cr.cos * p.z;
                let slope = (cr.sin + cr.cos * p.dz) / (cr.cos - cr.sin * p.dz);
                worst.0 = worst.0.max((g - y).abs());
                worst.1 = worst.1.max((t.z - zc).abs());
                worst.2 = worst.2.max((t.dz - slope).abs() / (1.0 + slope.abs()));
            }
            assert!(
                worst.0 < 1e-13 && worst.1 < 1e-13 && worst.2 < 1e-9,
                "cant {cant}: |y_r| {:e} m, |Z_c| {:e} m, slope {:e}",
                worst.0,
                worst.1,
                worst.2
            );
            println!(
                "cant {cant}: table vs exact: |y_r| {:e} m, |Z_c| {:e} m, slope {:e}; {evals} evaluations",
                worst.0, worst.1, worst.2
            );
            // The seed is within one Newton step: about two evaluations per inversion.
            assert!(evals < 2 * 20_001 + 200, "{evals} evaluations");
        }
    }

    #[test]
    fn inversion_is_the_rail_to_track_map_inverted() {
        let rail = builtin::uic60();
        let pl = Placement::new(PlacementParams::default(), &rail).unwrap();
        let r = rail.y_range();
        let cr = CantedRail::new(rail.clone(), &pl, r).unwrap();
        let mut evals = 0;
        for opts in [InversionOptions::PLANAR, InversionOptions::ELASTIC] {
            for side in Side::BOTH {
                for k in 0..=100 {
                    let y_r = r.0 + (r.1 - r.0) * (0.001 + 0.998 * k as f64 / 100.0);
                    let q = pl.rail_to_track(side, y_r, rail.height(y_r));
                    let mut hint = 0;
                    let (y, _) = cr
                        .invert(cr.u_at(side, q[0]), 0.0, &mut hint, &opts, &mut evals)
                        .unwrap();
                    assert!((y - y_r).abs() < 1e-12, "{side:?} {y_r}: {y}");
                }
            }
        }
        assert!(
            cr.invert(
                cr.u_range().1 + 1e-6,
                0.0,
                &mut 0,
                &InversionOptions::PLANAR,
                &mut evals
            )
            .is_none()
        );
        assert!(CantedRail::new(rail, &pl, (0.01, 0.0)).is_err());
    }
}
