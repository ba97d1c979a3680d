//! KEC equivalent profiles f^k(s^k) and the Eq. 10 correspondences (paper
//! Sect. 3.3 and 4), with every jump of the real contact point located and the
//! slope kinks of f^k rounded.
//!
//! # Construction (paper Eq. 8 solved with y, zbar, roll as inputs)
//!
//! For each table row, Eq. 8 without irregularities is linear in (s^k, f^k):
//!
//! ```text
//! left:  s + roll f = -y - roll r0,   f - roll s = zbar + roll L
//! right: s + roll f = -y - roll r0,   f - roll s = zbar - roll L
//! ```
//!
//! so s^k = (-y - roll r0 - roll (zbar ± roll L)) / (1 + roll^2) and
//! f^k = zbar ± roll L + roll s^k. f^k is positive downward (a radius
//! increase), s^k is lateral in the wheelset frame, positive to the left for
//! both wheels (so the left flange is at negative s^lk, the right flange at
//! positive s^rk). Datums: see [`crate::table`].
//!
//! # Breaks, branches and rounding
//!
//! s^k(y) is continuous and monotone, and f^k is continuous, but f^k's slope
//! jumps wherever the kinematics z(y), roll(y) have a kink: at every jump of
//! this wheel's contact point ("own" jumps) and at every jump of the other
//! wheel's ("mirror" breaks, smaller). f^k is stored as one C1 Hermite branch
//! per interval between breaks, so no interpolant crosses a kink.
//!
//! Each break is then rounded: with a slope jump `D = f'(s_b+) - f'(s_b-)`,
//! `f_rounded(s) = f(s) + D (rho(s - s_b) - max(0, s - s_b))` where `rho` is
//! the C1 quadratic ramp of half-width h (`rho(x) = (x + h)^2 / (4h)` on
//! `|x| <= h`). Only f^k is changed, only on `[s_b - h, s_b + h]`, by at most
//! `|D| h / 4` at the break; its slope becomes continuous and its curvature on
//! the window is `D / (2h)`. The full length `2h` defaults to 1.0 mm (the
//! forbidden-zone length of Table 2, so the kinematic smoothing lives on the
//! same scale as the Sect. 5.1 regularisation) and is clipped to half the
//! distance to the neighbouring breaks and to the profile ends.
//!
//! Breaks closer together than `min_branch_length` (default 0.01 mm, e.g.
//! the double jump across the R13 root arc of S1002 on UIC60, 1e-6 m apart)
//! are merged into one: the merged jump goes from the first one's tread-side
//! point to the last one's flange-side point.

use nalgebra::Vector2;
use wheel_rail::hertz::{PrincipalCurvatures, wheel_longitudinal_curvature};

use crate::hermite::HermiteBranch;
use crate::regularization::{TwoPointRegularization, TwoPointZone};
use crate::table::{ContactPointSample, KinematicTable, TableJump};
use crate::{KecError, Side};

/// A real contact point (the outputs of Eq. 10 and of the normal lookup of
/// Sect. 4.1 step 2): the table's [`ContactPointSample`] of the wheel,
/// rotated into the wheelset-intermediate frame, and the wheelset position
/// it belongs to. Its fields read through (`p.normal`, `p.wheel_y`, ...).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealPoint {
    /// Wheelset lateral displacement at which this point is the contact on an
    /// ideal track, m (track frame).
    pub y: f64,
    /// The contact point: real wheel and rail profile coordinates, rail
    /// normal (rail into wheel, unit) and position relative to the wheelset
    /// centre, both in the wheelset-intermediate frame (y, z), the rolling
    /// radius and the lateral profile curvatures.
    pub contact: ContactPointSample,
}

impl std::ops::Deref for RealPoint {
    type Target = ContactPointSample;
    fn deref(&self) -> &ContactPointSample {
        &self.contact
    }
}

impl std::ops::DerefMut for RealPoint {
    fn deref_mut(&mut self) -> &mut ContactPointSample {
        &mut self.contact
    }
}

impl RealPoint {
    /// Contact angle from the vertical, rad, of either sign of leaning
    /// (the normal is (y, z) in the wheelset-intermediate frame).
    pub fn contact_angle(&self) -> f64 {
        self.normal.x.abs().atan2(self.normal.y)
    }

    /// The wheel's and rail's principal curvatures at the point, patch axes
    /// (what the Hertz ellipse needs): the wheel's rolling-direction
    /// curvature `cos(contact angle) / rolling radius` (Meusnier), the
    /// lateral profile curvatures, a straight rail.
    pub fn principal_curvatures(&self) -> PrincipalCurvatures {
        PrincipalCurvatures {
            wheel_longitudinal: wheel_longitudinal_curvature(
                self.rolling_radius,
                self.contact_angle(),
            ),
            wheel_lateral: self.wheel_curvature,
            rail_longitudinal: 0.0,
            rail_lateral: self.rail_curvature,
        }
    }

    /// Linear interpolation `a + t (b - a)`; the normal is interpolated by
    /// angle (exact for any angle between the two, as the regularised
    /// fictitious point of Sect. 5.1 between tread and flange needs).
    pub fn lerp(a: &RealPoint, b: &RealPoint, t: f64) -> RealPoint {
        Self::lerp_with_angles(a, b, t, a.normal_angle(), b.normal_angle())
    }

    /// The signed angle of the normal from the vertical, `atan2(n_y, n_z)`,
    /// rad: what [`RealPoint::lerp`] interpolates.
    pub fn normal_angle(&self) -> f64 {
        self.normal.x.atan2(self.normal.y)
    }

    /// [`RealPoint::lerp`] with the normal angles of `a` and `b`
    /// ([`RealPoint::normal_angle`]) given: the regularisation zones keep
    /// them for their fixed end points, so a lookup costs one `sin_cos`
    /// instead of two `atan2` as well (the same value).
    pub(crate) fn lerp_with_angles(
        a: &RealPoint,
        b: &RealPoint,
        t: f64,
        ta: f64,
        tb: f64,
    ) -> RealPoint {
        let th = ta + t * (tb - ta);
        Self::lerp_with_normal(a, b, t, Vector2::new(th.sin(), th.cos()))
    }

    /// As [`RealPoint::lerp`] for neighbouring table entries: the normal is
    /// interpolated linearly and renormalised, which equals the angle
    /// interpolation to `dtheta^3 / 12` and needs no trigonometric function
    /// (the per-evaluation lookup of Eq. 10). Either interpolant differs from
    /// the true normal between entries by about `dtheta^2 / 8`, so the
    /// change is at most `dtheta / 1.5` of the table's own error (S1002/UIC60
    /// at 0.02 mm of y: dtheta up to 100 mrad in the last interval before
    /// the flank jump, 8e-5 rad against 1.3e-3 rad; below 12 mrad elsewhere).
    #[inline]
    pub fn lerp_adjacent(a: &RealPoint, b: &RealPoint, t: f64) -> RealPoint {
        let n = a.normal + (b.normal - a.normal) * t;
        Self::lerp_with_normal(a, b, t, n / n.norm())
    }

    #[inline]
    fn lerp_with_normal(a: &RealPoint, b: &RealPoint, t: f64, normal: Vector2<f64>) -> RealPoint {
        RealPoint {
            y: a.y + t * (b.y - a.y),
            contact: ContactPointSample {
                wheel_y: a.wheel_y + t * (b.wheel_y - a.wheel_y),
                rail_y: a.rail_y + t * (b.rail_y - a.rail_y),
                normal,
                position: a.position + (b.position - a.position) * t,
                rolling_radius: a.rolling_radius + t * (b.rolling_radius - a.rolling_radius),
                wheel_curvature: a.wheel_curvature + t * (b.wheel_curvature - a.wheel_curvature),
                rail_curvature: a.rail_curvature + t * (b.rail_curvature - a.rail_curvature),
            },
        }
    }
}

/// Value and derivatives of an equivalent profile at one s^k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// f^k, m (positive downward, radius increase).
    pub f: f64,
    /// df^k/ds^k, dimensionless.
    pub df: f64,
    /// d^2 f^k / ds^k^2, 1/m.
    pub ddf: f64,
}

/// A slope break of f^k and its rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileKink {
    /// Location s^k, m.
    pub s_k: f64,
    /// Wheelset lateral displacement at the break, m.
    pub y: f64,
    /// Slope of the lower-s^k branch at the break.
    pub slope_below: f64,
    /// Slope of the upper-s^k branch at the break.
    pub slope_above: f64,
    /// Half-width h of the rounding window, m (0 = not rounded).
    pub half_width: f64,
    /// Whether this wheel's own contact point jumps here (else a mirror of
    /// the other wheel's jump).
    pub own_jump: bool,
    /// Value mismatch of the two branches extrapolated to the break, m
    /// (upper minus lower; ~1e-10 m for a jump bracketed to 1e-10 m in y,
    /// larger where breaks were merged). Closed by a C1 smoothstep over the
    /// rounding window (at least `min_branch_length` wide).
    pub value_jump: f64,
    /// Half-width of the smoothstep that closes `value_jump`, m.
    pub step_half_width: f64,
}

impl ProfileKink {
    /// Largest change of f^k by the rounding, |D| h / 4, m.
    pub fn max_rounding_shift(&self) -> f64 {
        (self.slope_above - self.slope_below).abs() * self.half_width / 4.0
    }
}

/// A located jump of this wheel's real contact point (Table 2 / Fig. 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactJump {
    /// s_f^k: the equivalent parameter of the two-point contact, m.
    pub s_k: f64,
    /// Wheelset lateral displacement of the two-point contact, m.
    pub y: f64,
    /// Tread-side point s_t (the branch toward the centred position).
    pub tread: RealPoint,
    /// Flange-side point s_f (the branch away from the centred position).
    pub flange: RealPoint,
    /// +1 if the tread side is at larger s^k, -1 otherwise.
    pub toward_tread: f64,
}

#[derive(Debug, Clone)]
struct Branch {
    spline: HermiteBranch,
    pts: Vec<RealPoint>,
}

/// Options for building an equivalent profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquivalentProfileOptions {
    /// Jump recognition threshold on the wheel contact coordinate, m (default 0.5 mm).
    pub jump_threshold: f64,
    /// Largest y bracket of a located jump, m (default 1e-8 m).
    pub max_jump_bracket: f64,
    /// Breaks closer than this in s^k are merged, m (default 1e-5 m).
    pub min_branch_length: f64,
    /// Full rounding length 2h of every kink of f^k, m (default 1.0e-3; 0 disables).
    pub rounding_length: f64,
    /// The two-point regularisation of Sect. 5.1.
    pub regularization: TwoPointRegularization,
}

impl Default for EquivalentProfileOptions {
    fn default() -> Self {
        Self {
            jump_threshold: 0.5e-3,
            max_jump_bracket: 1e-8,
            min_branch_length: 1e-5,
            rounding_length: 1.0e-3,
            regularization: TwoPointRegularization::default(),
        }
    }
}

/// One wheel's KEC equivalent profile f^k(s^k) (paper Sect. 3.3, Eq. 8) with
/// its Eq. 10 correspondences s^w(s^k), s^r(s^k) and the Sect. 5.1
/// regularisation of every jump.
#[derive(Debug, Clone)]
pub struct EquivalentProfile {
    side: Side,
    r0: f64,
    lateral_datum: f64,
    branches: Vec<Branch>,
    /// s^k of the break between branch k and k+1.
    break_s: Vec<f64>,
    kinks: Vec<ProfileKink>,
    jumps: Vec<ContactJump>,
    zones: Vec<TwoPointZone>,
    s_centre: f64,
}

/// What the regularised Eq. 10 lookup returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RealContact {
    /// One real contact point (possibly on the Delta-hat approach zone).
    Single(RealPoint),
    /// Inside a forbidden zone (Delta-bar): the fictitious point carries the
    /// Eq. 11 force, split by Eq. 12 onto the tread and flange points.
    TwoPoint {
        /// Fictitious point on the chord between tread and flange points.
        fictitious: RealPoint,
        /// Tread-end point s_t.
        tread: RealPoint,
        /// Flange-start point s_f.
        flange: RealPoint,
        /// Index of the jump in [`EquivalentProfile::jumps`].
        jump: usize,
    },
}

impl RealContact {
    /// The point at which Eq. 11 is written (the real point, or the fictitious one).
    pub fn resultant_point(&self) -> &RealPoint {
        match self {
            RealContact::Single(p) => p,
            RealContact::TwoPoint { fictitious, .. } => fictitious,
        }
    }
}

struct Row {
    s: f64,
    f: f64,
    p: RealPoint,
    idx: usize,
}

impl EquivalentProfile {
    /// Builds one wheel's equivalent profile from the table (paper Sect. 3.3).
    pub fn build(
        table: &KinematicTable,
        side: Side,
        opts: &EquivalentProfileOptions,
    ) -> Result<Self, KecError> {
        opts.regularization.validate()?;
        if !(opts.rounding_length >= 0.0 && opts.rounding_length.is_finite()) {
            return Err(KecError::InvalidParameter {
                name: "rounding_length",
                value: opts.rounding_length,
                expected: "a non-negative length in m",
            });
        }
        let r0 = table.r0();
        let l = table.lateral_datum();
        let sign = match side {
            Side::Left => 1.0,
            Side::Right => -1.0,
        };
        let samples = table.samples();
        let all_jumps: Vec<TableJump> = table.jumps(opts.jump_threshold, opts.max_jump_bracket)?;
        // Rows in increasing s^k = decreasing y.
        let mut rows: Vec<Row> = Vec::with_capacity(samples.len());
        for (i, k) in samples.iter().enumerate().rev() {
            let phi = k.roll;
            let c = k.contact(side);
            let rhs1 = -k.y - phi * r0;
            let rhs2 = k.zbar + sign * phi * l;
            let s = (rhs1 - phi * rhs2) / (1.0 + phi * phi);
            let f = rhs2 + phi * s;
            rows.push(Row {
                s,
                f,
                p: RealPoint {
                    y: k.y,
                    contact: c.rotated(-phi),
                },
                idx: i,
            });
        }
        for w in 1..rows.len() {
            if rows[w].s < rows[w - 1].s - 1e-13 {
                return Err(KecError::NonMonotone {
                    side,
                    index: rows[w].idx,
                    s_m: rows[w].s,
                    prev_s_m: rows[w - 1].s,
                });
            }
        }
        // Break candidates, in increasing s: (row position of the lower-s row, own?)
        // A table jump between samples `before` and `before+1` is, in row order,
        // between row n-2-before and n-1-before.
        let n = rows.len();
        let mut cand: Vec<(usize, bool)> = all_jumps
            .iter()
            .map(|j| (n - 2 - j.before, j.side == side))
            .collect();
        cand.sort_by_key(|c| c.0);
        // Merge candidates at the same row or closer than min_branch_length.
        let mut groups: Vec<(usize, usize, bool)> = Vec::new(); // (first lower row, last upper row, own)
        for (r, own) in cand {
            if let Some(g) = groups.last_mut()
                && rows[r].s - rows[g.1].s < opts.min_branch_length
            {
                g.1 = g.1.max(r + 1);
                g.2 |= own;
                continue;
            }
            groups.push((r, r + 1, own));
        }
        // Split rows into branches.
        let mut branches: Vec<Branch> = Vec::new();
        let mut break_s = Vec::new();
        let mut kink_meta: Vec<(bool, f64)> = Vec::new();
        let mut start = 0usize;
        // Knots stay at their own s^k; a branch is extrapolated linearly over
        // the (< 1e-10 m) gap between its last knot and the break.
        let mut push_branch = |lo: usize, hi: usize| -> Result<(), KecError> {
            let mut xs: Vec<f64> = Vec::new();
            let mut fs: Vec<f64> = Vec::new();
            let mut ps: Vec<RealPoint> = Vec::new();
            for row in &rows[lo..=hi] {
                let s = row.s;
                if let Some(&last) = xs.last()
                    && s - last < 1e-13
                {
                    continue;
                }
                xs.push(s);
                fs.push(row.f);
                ps.push(row.p);
            }
            if xs.len() < 2 {
                return Err(KecError::TooFewSamples {
                    len: xs.len(),
                    min: 2,
                });
            }
            branches.push(Branch {
                spline: HermiteBranch::new(xs, fs),
                pts: ps,
            });
            Ok(())
        };
        for &(lo_row, hi_row, own) in &groups {
            let sb = 0.5 * (rows[lo_row].s + rows[hi_row].s);
            push_branch(start, lo_row)?;
            break_s.push(sb);
            kink_meta.push((own, 0.5 * (rows[lo_row].p.y + rows[hi_row].p.y)));
            start = hi_row;
        }
        push_branch(start, n - 1)?;
        // Centred position s^k(y = 0) (or the table end closest to it).
        let s_centre = {
            let mut best = (f64::INFINITY, 0.0);
            for w in rows.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                if (a.p.y - 0.0) * (b.p.y - 0.0) <= 0.0 && a.p.y != b.p.y {
                    let t = a.p.y / (a.p.y - b.p.y);
                    best = (0.0, a.s + t * (b.s - a.s));
                    break;
                }
                if a.p.y.abs() < best.0 {
                    best = (a.p.y.abs(), a.s);
                }
            }
            best.1
        };
        // Kinks with rounding half-widths.
        let s_min = branches[0].spline.start();
        let s_max = branches[branches.len() - 1].spline.end();
        let mut kinks = Vec::with_capacity(break_s.len());
        for (k, &sb) in break_s.iter().enumerate() {
            let below = branches[k].spline.eval(sb).1;
            let above = branches[k + 1].spline.eval(sb).1;
            let lo = if k > 0 { break_s[k - 1] } else { s_min };
            let hi = if k + 1 < break_s.len() {
                break_s[k + 1]
            } else {
                s_max
            };
            let mut h = 0.5 * opts.rounding_length;
            let lim_lo = if k > 0 { 0.5 * (sb - lo) } else { sb - lo };
            let lim_hi = if k + 1 < break_s.len() {
                0.5 * (hi - sb)
            } else {
                hi - sb
            };
            h = h.min(lim_lo).min(lim_hi).max(0.0);
            let value_jump = branches[k + 1].spline.eval(sb).0 - branches[k].spline.eval(sb).0;
            let hs = h.max(opts.min_branch_length).min(lim_lo).min(lim_hi);
            kinks.push(ProfileKink {
                value_jump,
                step_half_width: hs,
                s_k: sb,
                y: kink_meta[k].1,
                slope_below: below,
                slope_above: above,
                half_width: h,
                own_jump: kink_meta[k].0,
            });
        }
        // Own jumps: tread side = toward the centred position.
        let mut jumps = Vec::new();
        for (k, kink) in kinks.iter().enumerate() {
            if !kink.own_jump {
                continue;
            }
            let lower = *branches[k].pts.last().expect("branch has points");
            let upper = branches[k + 1].pts[0];
            let toward = if s_centre > kink.s_k { 1.0 } else { -1.0 };
            let (tread, flange) = if toward > 0.0 {
                (upper, lower)
            } else {
                (lower, upper)
            };
            jumps.push(ContactJump {
                s_k: kink.s_k,
                y: kink.y,
                tread,
                flange,
                toward_tread: toward,
            });
        }
        let mut prof = Self {
            side,
            r0,
            lateral_datum: l,
            branches,
            break_s,
            kinks,
            jumps,
            zones: Vec::new(),
            s_centre,
        };
        prof.zones = opts.regularization.zones(&prof)?;
        Ok(prof)
    }

    /// Which wheel.
    pub fn side(&self) -> Side {
        self.side
    }

    /// Nominal rolling radius r0 of the table, m.
    pub fn r0(&self) -> f64 {
        self.r0
    }

    /// Lateral datum L = L^w = L^r, m.
    pub fn lateral_datum(&self) -> f64 {
        self.lateral_datum
    }

    /// Tabulated range of s^k, m.
    pub fn s_range(&self) -> (f64, f64) {
        (
            self.branches[0].spline.start(),
            self.branches[self.branches.len() - 1].spline.end(),
        )
    }

    /// s^k of the centred wheelset on an ideal track, m.
    pub fn s_centre(&self) -> f64 {
        self.s_centre
    }

    /// All slope breaks of f^k (own jumps and mirrored ones), increasing s^k.
    pub fn kinks(&self) -> &[ProfileKink] {
        &self.kinks
    }

    /// This wheel's located contact jumps, increasing s^k.
    pub fn jumps(&self) -> &[ContactJump] {
        &self.jumps
    }

    /// The regularisation zones, one per jump (same order as [`Self::jumps`]).
    pub fn zones(&self) -> &[TwoPointZone] {
        &self.zones
    }

    fn branch_index(&self, s: f64) -> usize {
        self.break_s.partition_point(|&b| b <= s)
    }

    /// The unrounded f^k of the branch holding `s` (linear beyond the ends).
    pub fn eval_raw(&self, s: f64) -> ProfilePoint {
        let (f, df, ddf) = self.branches[self.branch_index(s)].spline.eval(s);
        ProfilePoint { f, df, ddf }
    }

    /// f^k with its kinks rounded (what the KEC constraint uses), O(log n),
    /// no allocation. Linear extrapolation beyond the tabulated range.
    #[inline]
    pub fn eval(&self, s: f64) -> ProfilePoint {
        let b = self.branch_index(s);
        let mut p = {
            let (f, df, ddf) = self.branches[b].spline.eval(s);
            ProfilePoint { f, df, ddf }
        };
        // Only the breaks next to the branch can have a window covering s.
        for k in [b.wrapping_sub(1), b] {
            if let Some(kink) = self.kinks.get(k) {
                let x = s - kink.s_k;
                let hs = kink.step_half_width;
                if hs > 0.0 && x.abs() < hs {
                    // C1 smoothstep closing the branches' value mismatch.
                    let t = (x + hs) / (2.0 * hs);
                    let sig = t * t * (3.0 - 2.0 * t);
                    let heav = if x >= 0.0 { 1.0 } else { 0.0 };
                    let j = kink.value_jump;
                    p.f += j * (sig - heav);
                    p.df += j * (6.0 * t * (1.0 - t)) / (2.0 * hs);
                    p.ddf += j * (6.0 - 12.0 * t) / (4.0 * hs * hs);
                }
                let h = kink.half_width;
                if h > 0.0 && x.abs() < h {
                    let d = kink.slope_above - kink.slope_below;
                    let rho = (x + h) * (x + h) / (4.0 * h);
                    let drho = (x + h) / (2.0 * h);
                    let (ramp, dramp) = if x >= 0.0 { (x, 1.0) } else { (0.0, 0.0) };
                    p.f += d * (rho - ramp);
                    p.df += d * (drho - dramp);
                    p.ddf += d / (2.0 * h);
                }
            }
        }
        p
    }

    /// Largest angle (rad) between the contact normals of neighbouring
    /// table entries of one branch: the lookups of Eq. 10 interpolate the
    /// normal linearly ([`RealPoint::lerp_adjacent`]), whose angle error is
    /// at most the cube of this over 12.
    pub fn max_adjacent_normal_step(&self) -> f64 {
        self.branches
            .iter()
            .flat_map(|b| b.pts.windows(2))
            .map(|w| {
                let (a, b) = (w[0].normal, w[1].normal);
                (a.x * b.y - a.y * b.x).atan2(a.dot(&b)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The unregularised Eq. 10 correspondence: the real contact point for
    /// s^k, jumping at each [`ContactJump`]. O(log n).
    #[inline]
    pub fn real_contact_raw(&self, s: f64) -> RealPoint {
        let br = &self.branches[self.branch_index(s)];
        let x = &br.spline.x;
        let i = br.spline.interval(s);
        let t = ((s - x[i]) / (x[i + 1] - x[i])).clamp(0.0, 1.0);
        RealPoint::lerp_adjacent(&br.pts[i], &br.pts[i + 1], t)
    }

    /// The regularised Eq. 10 correspondence of Sect. 5.1 / Fig. 10. O(log n)
    /// plus a scan over this wheel's (few) jumps; no allocation.
    #[inline(always)]
    pub fn real_contact(&self, s: f64) -> RealContact {
        for (j, z) in self.zones.iter().enumerate() {
            if let Some(c) = z.lookup(s, &self.jumps[j], j) {
                return c;
            }
        }
        RealContact::Single(self.real_contact_raw(s))
    }

    /// Wheelset lateral displacement y(s^k) on an ideal track, m.
    pub fn lateral_displacement(&self, s: f64) -> f64 {
        self.real_contact_raw(s).y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(angle: f64) -> RealPoint {
        RealPoint {
            y: 0.0,
            contact: ContactPointSample {
                wheel_y: 0.0,
                rail_y: 0.0,
                normal: Vector2::new(angle.sin(), angle.cos()),
                position: Vector2::zeros(),
                rolling_radius: 0.46,
                wheel_curvature: 0.0,
                rail_curvature: 0.0,
            },
        }
    }

    /// The renormalised linear normal agrees with the angle interpolation
    /// within dtheta^3 / 12 and is unit length; equal at both ends.
    #[test]
    fn adjacent_normal_interpolation_is_within_the_cubic_bound() {
        for (a0, d) in [(0.02, 0.015), (0.4, 0.05), (1.2, -0.1), (-0.3, 0.2)] {
            let (a, b) = (point(a0), point(a0 + d));
            let mut worst: f64 = 0.0;
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let exact = RealPoint::lerp(&a, &b, t).normal;
                let fast = RealPoint::lerp_adjacent(&a, &b, t).normal;
                assert!((fast.norm() - 1.0).abs() < 1e-15);
                let err = (exact.x * fast.y - exact.y * fast.x).abs();
                worst = worst.max(err);
            }
            let bound = d.abs().powi(3) / 12.0;
            assert!(worst <= bound, "d {d}: error {worst:e} above {bound:e}");
            assert!(
                worst > 0.05 * bound,
                "d {d}: error {worst:e} implausibly small"
            );
        }
    }
}
