//! The contact lookup table (CLT) of the paper's Sect. 3.1 (Eq. 4) and 3.3:
//! the planar contact solution sampled over a range of wheelset lateral
//! displacements, with the contact-point jumps located.
//!
//! [`ContactLookupTable::build`] solves [`WheelRailPair::solve_with_hint`] on
//! a regular grid (continuation from the previous sample; on a grid
//! symmetric about y = 0 the half y < 0 is the mirror image of the half
//! y > 0, [`PlanarContact::mirrored`]), then looks for
//! jumps: wherever a side's wheel contact position changes by more than
//! [`JUMP_PROBE_MM`] between two neighbours, the interval is bisected
//! recursively; a jump is what is left when the interval is shorter than
//! [`JUMP_RESOLUTION_M`] and the wheel contact still differs by more than
//! [`JUMP_PROBE_MM`]. (A fast but continuous motion, as on the nearly conformal
//! S1002/UIC60 tread, shrinks with the interval and is not reported.)
//! At a jump both candidates touch: a two-point contact.
//!
//! [`ContactLookupTable::evaluate`] interpolates between the samples and the
//! two solutions bracketing each jump, so a jump stays a jump: z and roll by
//! cubic Hermite with the exact slopes dz/dy, droll/dy of every knot (error
//! O(dy^4)), the contact quantities linearly.

use crate::WheelRailError;
use crate::placement::Side;
use crate::planar::{PlanarContact, SecondCandidate, SideContact, WheelRailPair};

/// Wheel contact displacement between neighbours that triggers a jump
/// search, and the minimum size of a reported jump, mm.
pub const JUMP_PROBE_MM: f64 = 0.1;

/// Lateral width of the final bracket around a located jump, m.
pub const JUMP_RESOLUTION_M: f64 = 1e-9;

/// A contact-point jump of one side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactJump {
    /// Side whose contact point jumps.
    pub side: Side,
    /// Lateral displacement of the jump (mid-point of the final bracket), m.
    pub y: f64,
    /// Solution just below the jump (y - JUMP_RESOLUTION_M / 2).
    pub below: PlanarContact,
    /// Solution just above the jump (y + JUMP_RESOLUTION_M / 2).
    pub above: PlanarContact,
}

impl ContactJump {
    /// Side contact below the jump.
    pub fn before(&self) -> &SideContact {
        self.below.side(self.side)
    }

    /// Side contact above the jump.
    pub fn after(&self) -> &SideContact {
        self.above.side(self.side)
    }
}

/// A contact lookup table: samples on a regular lateral grid plus the located jumps.
#[derive(Clone, Debug)]
pub struct ContactLookupTable {
    samples: Vec<PlanarContact>,
    jumps: Vec<ContactJump>,
    knots: Vec<PlanarContact>,
}

impl ContactLookupTable {
    /// Builds the table on `y_min, y_min + dy, ...` up to `y_max` (m;
    /// `y_max` included when it is on the grid within 1e-9 of dy).
    pub fn build(
        pair: &WheelRailPair,
        y_min: f64,
        y_max: f64,
        dy: f64,
    ) -> Result<Self, WheelRailError> {
        if !(y_min.is_finite() && y_max.is_finite() && dy.is_finite() && dy > 0.0 && y_max >= y_min)
        {
            return Err(WheelRailError::InvalidInput {
                field: "CLT range".into(),
                message: format!("need y_min <= y_max and dy > 0, got {y_min}, {y_max}, {dy}"),
            });
        }
        let n = ((y_max - y_min) / dy + 1e-9).floor() as usize;
        if n > 10_000_000 {
            return Err(WheelRailError::InvalidInput {
                field: "CLT range".into(),
                message: format!("{n} samples is too many"),
            });
        }
        // Continue outward from the sample nearest y = 0, where the contact is
        // best conditioned, so each solve starts close to its answer.
        let ys: Vec<f64> = (0..=n).map(|i| y_min + dy * i as f64).collect();
        let i0 = ys
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, _)| i)
            .unwrap_or(0);
        // A grid symmetric about y = 0 needs only its half y >= 0: the other
        // half is its mirror image (PlanarContact::mirrored). The reference
        // path solves both halves.
        let symmetric = !pair.options().reference
            && n.is_multiple_of(2)
            && i0 == n / 2
            && (y_min + y_max).abs() <= 1e-9 * dy;
        let mut slots: Vec<Option<PlanarContact>> = vec![None; ys.len()];
        slots[i0] = Some(pair.solve(ys[i0])?);
        for i in i0 + 1..ys.len() {
            slots[i] = Some(pair.solve_with_hint(ys[i], slots[i - 1].as_ref())?);
        }
        for i in (0..i0).rev() {
            slots[i] = Some(if symmetric {
                let mut m = slots[n - i].expect("solved").mirrored();
                m.pose.y = ys[i];
                m
            } else {
                pair.solve_with_hint(ys[i], slots[i + 1].as_ref())?
            });
        }
        let samples: Vec<PlanarContact> = slots.into_iter().map(|s| s.expect("solved")).collect();
        let mut jumps = Vec::new();
        let first = if symmetric { i0 } else { 0 };
        for w in samples[first..].windows(2) {
            for side in Side::BOTH {
                if pair.options().reference {
                    find_jumps(pair, side, &w[0], &w[1], &mut jumps, 0)?;
                } else {
                    find_jumps_over_brackets(pair, side, &w[0], &w[1], &mut jumps)?;
                }
            }
        }
        if symmetric {
            let mirrored: Vec<ContactJump> = jumps
                .iter()
                .map(|j| ContactJump {
                    side: match j.side {
                        Side::Left => Side::Right,
                        Side::Right => Side::Left,
                    },
                    y: -j.y,
                    below: j.above.mirrored(),
                    above: j.below.mirrored(),
                })
                .collect();
            jumps.extend(mirrored);
        }
        jumps.sort_by(|a, b| a.y.total_cmp(&b.y));
        let mut knots = samples.clone();
        for j in &jumps {
            knots.push(j.below);
            knots.push(j.above);
        }
        knots.sort_by(|a, b| a.pose.y.total_cmp(&b.pose.y));
        Ok(Self {
            samples,
            jumps,
            knots,
        })
    }

    /// The regular samples, in increasing y.
    pub fn samples(&self) -> &[PlanarContact] {
        &self.samples
    }

    /// The located contact-point jumps, in increasing y.
    pub fn jumps(&self) -> &[ContactJump] {
        &self.jumps
    }

    /// Lateral range `(y_min, y_max)` covered, m.
    pub fn y_range(&self) -> (f64, f64) {
        (
            self.samples[0].pose.y,
            self.samples[self.samples.len() - 1].pose.y,
        )
    }

    /// Interpolated solution at `y` (m) between samples and jump brackets
    /// (z, roll: cubic Hermite; the rest linear); clamped to the table's
    /// range. O(log n), no allocation.
    /// `info` is that of the nearer knot.
    pub fn evaluate(&self, y: f64) -> PlanarContact {
        let k = &self.knots;
        let i = k
            .partition_point(|c| c.pose.y <= y)
            .clamp(1, k.len().max(2) - 1);
        if k.len() == 1 {
            return k[0];
        }
        let (a, b) = (&k[i - 1], &k[i]);
        let t = ((y - a.pose.y) / (b.pose.y - a.pose.y)).clamp(0.0, 1.0);
        let lerp = |p: f64, q: f64| p + t * (q - p);
        let side = |p: &SideContact, q: &SideContact| SideContact {
            wheel_y: lerp(p.wheel_y, q.wheel_y),
            wheel_z: lerp(p.wheel_z, q.wheel_z),
            rail_y: lerp(p.rail_y, q.rail_y),
            rail_z: lerp(p.rail_z, q.rail_z),
            point: [lerp(p.point[0], q.point[0]), lerp(p.point[1], q.point[1])],
            normal: {
                let n = [
                    lerp(p.normal[0], q.normal[0]),
                    lerp(p.normal[1], q.normal[1]),
                ];
                let l = n[0].hypot(n[1]);
                [n[0] / l, n[1] / l]
            },
            angle: lerp(p.angle, q.angle),
            rolling_radius: lerp(p.rolling_radius, q.rolling_radius),
            wheel_curvature: lerp(p.wheel_curvature, q.wheel_curvature),
            rail_curvature: lerp(p.rail_curvature, q.rail_curvature),
            second: match (p.second, q.second) {
                (Some(u), Some(v)) => Some(SecondCandidate {
                    gap: lerp(u.gap, v.gap),
                    wheel_y: lerp(u.wheel_y, v.wheel_y),
                    rail_y: lerp(u.rail_y, v.rail_y),
                }),
                (u, v) => {
                    if t < 0.5 {
                        u
                    } else {
                        v
                    }
                }
            },
        };
        // Cubic Hermite in z and roll with the exact slopes of the allowed motion.
        let hw = b.pose.y - a.pose.y;
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t),
            t * (1.0 - t) * (1.0 - t),
            t * t * (3.0 - 2.0 * t),
            t * t * (t - 1.0),
        );
        let herm =
            |p: f64, dp: f64, q: f64, dq: f64| h00 * p + h10 * hw * dp + h01 * q + h11 * hw * dq;
        let (d00, d10, d01, d11) = (
            6.0 * t * (t - 1.0) / hw,
            (1.0 - t) * (1.0 - 3.0 * t),
            -6.0 * t * (t - 1.0) / hw,
            t * (3.0 * t - 2.0),
        );
        let dherm = |p: f64, dp: f64, q: f64, dq: f64| d00 * p + d10 * dp + d01 * q + d11 * dq;
        PlanarContact {
            pose: crate::placement::WheelsetPose {
                y: lerp(a.pose.y, b.pose.y),
                z: herm(a.pose.z, a.dz_dy, b.pose.z, b.dz_dy),
                roll: herm(a.pose.roll, a.droll_dy, b.pose.roll, b.droll_dy),
            },
            dz_dy: dherm(a.pose.z, a.dz_dy, b.pose.z, b.dz_dy),
            droll_dy: dherm(a.pose.roll, a.droll_dy, b.pose.roll, b.droll_dy),
            left: side(&a.left, &b.left),
            right: side(&a.right, &b.right),
            info: if t < 0.5 { a.info } else { b.info },
        }
    }
}

/// Recursive bisection of `[a, b]` for jumps of `side`, with full solves
/// at every midpoint (the reference path).
fn find_jumps(
    pair: &WheelRailPair,
    side: Side,
    a: &PlanarContact,
    b: &PlanarContact,
    out: &mut Vec<ContactJump>,
    depth: usize,
) -> Result<(), WheelRailError> {
    let dw = (a.side(side).wheel_y - b.side(side).wheel_y).abs();
    if dw <= JUMP_PROBE_MM * 1e-3 {
        return Ok(());
    }
    let width = b.pose.y - a.pose.y;
    if width <= JUMP_RESOLUTION_M || depth > 64 {
        out.push(ContactJump {
            side,
            y: 0.5 * (a.pose.y + b.pose.y),
            below: *a,
            above: *b,
        });
        return Ok(());
    }
    let ym = 0.5 * (a.pose.y + b.pose.y);
    let m = pair.solve_with_hint(ym, Some(a))?;
    find_jumps(pair, side, a, &m, out, depth + 1)?;
    find_jumps(pair, side, &m, b, out, depth + 1)
}

/// A solution of the jump bisection and whether it comes from a full
/// (verified) solve.
#[derive(Clone, Copy)]
struct Knot {
    c: PlanarContact,
    verified: bool,
}

/// [`find_jumps`] over the candidates of the bracket: every midpoint is
/// solved over the contacts of the bracket's two ends only
/// ([`WheelRailPair::solve_over`]: no full scan of the wheel), and the two
/// solutions of each located jump are then solved fully from them. Should a
/// full solve disagree with the tracked one (a third gap minimum that the
/// ends do not know), the bracket is searched again by [`find_jumps`].
fn find_jumps_over_brackets(
    pair: &WheelRailPair,
    side: Side,
    a: &PlanarContact,
    b: &PlanarContact,
    out: &mut Vec<ContactJump>,
) -> Result<(), WheelRailError> {
    let n0 = out.len();
    let (ka, kb) = (
        Knot {
            c: *a,
            verified: true,
        },
        Knot {
            c: *b,
            verified: true,
        },
    );
    if !bisect_over(pair, side, &ka, &kb, out, 0)? {
        out.truncate(n0);
        find_jumps(pair, side, a, b, out, 0)?;
    }
    Ok(())
}

/// One step of [`find_jumps_over_brackets`]; `Ok(false)` when a full solve
/// at a located jump disagreed with the tracked solution.
fn bisect_over(
    pair: &WheelRailPair,
    side: Side,
    a: &Knot,
    b: &Knot,
    out: &mut Vec<ContactJump>,
    depth: usize,
) -> Result<bool, WheelRailError> {
    let dw = (a.c.side(side).wheel_y - b.c.side(side).wheel_y).abs();
    if dw <= JUMP_PROBE_MM * 1e-3 {
        return Ok(true);
    }
    let width = b.c.pose.y - a.c.pose.y;
    if width <= JUMP_RESOLUTION_M || depth > 64 {
        let verify = |k: &Knot| -> Result<Option<PlanarContact>, WheelRailError> {
            if k.verified {
                return Ok(Some(k.c));
            }
            let full = pair.solve_with_hint(k.c.pose.y, Some(&k.c))?;
            let same = Side::BOTH
                .iter()
                .all(|&s| (full.side(s).wheel_y - k.c.side(s).wheel_y).abs() < 1e-9);
            Ok(same.then_some(full))
        };
        let (Some(below), Some(above)) = (verify(a)?, verify(b)?) else {
            return Ok(false);
        };
        out.push(ContactJump {
            side,
            y: 0.5 * (a.c.pose.y + b.c.pose.y),
            below,
            above,
        });
        return Ok(true);
    }
    let ym = 0.5 * (a.c.pose.y + b.c.pose.y);
    let roll = 0.5 * (a.c.pose.roll + b.c.pose.roll);
    let m = Knot {
        c: pair.solve_over(ym, roll, &[&a.c, &b.c])?,
        verified: false,
    };
    Ok(bisect_over(pair, side, a, &m, out, depth + 1)?
        && bisect_over(pair, side, &m, b, out, depth + 1)?)
}
