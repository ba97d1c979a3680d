//! The input of the KEC construction: the wheelset kinematics of the real
//! profiles on an ideal track, y -> (zbar, roll), with the real contact point
//! of each wheel (paper Sect. 3.3, Eq. 4, "contact lookup table").
//!
//! Frames and datums (used by every type of this crate):
//! * Track frame (the paper's wheelset-track frame): x forward, y lateral
//!   positive to the **left**, z vertical positive **up**.
//! * Wheelset-intermediate frame: the track frame rolled by the wheelset roll
//!   angle (no pitch); origin at the wheelset centre.
//! * `y` is the wheelset's lateral displacement, `zbar = z - r0` its height
//!   above the knife-edge level minus r0 (paper Eq. 9, "small-value vertical
//!   coordinate"), `roll` its roll angle (positive lifts the left wheel).
//!   The knife-edge level is z = 0 of the track frame; a source from a real
//!   CLT should put it at the plane of the rail tops, so that zbar(0) is small
//!   but not zero (about -0.18 mm for S1002 on UIC60 1:40).
//! * The lateral datum L = L^w = L^r (paper Eq. 8) is the lateral position of
//!   the knife edge and of the origin of each wheel's equivalent coordinate
//!   s^k, measured from the wheelset centre. 0.750 m (the S1002 tape circles
//!   at back-to-back 1360 mm) makes s^k share its origin with the real wheel
//!   profile's own coordinate for a centred wheelset.

use nalgebra::Vector2;

use crate::{KecError, Side};

/// Real contact point of one wheel for one wheelset position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPointSample {
    /// Real wheel profile lateral coordinate of the contact point, m, in the
    /// wheel profile's own frame (0 at the tape circle, positive toward the
    /// field side).
    pub wheel_y: f64,
    /// Real rail profile lateral coordinate of the contact point, m, in the
    /// rail profile's own frame.
    pub rail_y: f64,
    /// Unit normal of the rail at the contact point, pointing from the rail
    /// into the wheel, track frame (y, z).
    pub normal: Vector2<f64>,
    /// Position of the contact point relative to the wheelset centre, track
    /// frame (y, z), m.
    pub position: Vector2<f64>,
    /// Rolling radius of the wheel at the contact point, m.
    pub rolling_radius: f64,
    /// Lateral curvature of the wheel profile at the contact, 1/m, positive
    /// where the wheel is convex toward the rail (tread crown), negative
    /// where concave (flange root). (Convention of `wheel_rail::planar`.)
    pub wheel_curvature: f64,
    /// Lateral curvature of the rail profile at the contact, 1/m, positive
    /// where the rail is convex toward the wheel.
    pub rail_curvature: f64,
}

impl ContactPointSample {
    /// The point with its normal and position rotated by `angle` (rad,
    /// about the track x axis): e.g. by minus the wheelset roll into the
    /// wheelset-intermediate frame.
    pub fn rotated(&self, angle: f64) -> Self {
        let (sn, cs) = angle.sin_cos();
        let rot = |v: Vector2<f64>| Vector2::new(cs * v.x - sn * v.y, sn * v.x + cs * v.y);
        Self {
            normal: rot(self.normal),
            position: rot(self.position),
            ..*self
        }
    }
}

/// One row of the kinematic table: wheelset position and both contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicSample {
    /// Wheelset lateral displacement, track frame, m.
    pub y: f64,
    /// Wheelset height above the knife-edge level minus r0 (zbar = z - r0), m.
    pub zbar: f64,
    /// Wheelset roll angle, rad (positive lifts the left wheel).
    pub roll: f64,
    /// Left wheel contact.
    pub left: ContactPointSample,
    /// Right wheel contact.
    pub right: ContactPointSample,
}

impl KinematicSample {
    /// The contact of one side.
    pub fn contact(&self, side: Side) -> &ContactPointSample {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

/// Anything that gives the rigid wheelset kinematics of the real profiles at
/// a lateral displacement (an online planar contact solver, a CLT, a model).
pub trait KinematicSource {
    /// Nominal rolling radius r0, m.
    fn r0(&self) -> f64;
    /// Lateral datum L = L^w = L^r, m (see the module docs).
    fn lateral_datum(&self) -> f64;
    /// The kinematics at lateral displacement `y` (m) on an ideal track.
    fn sample(&self, y: f64) -> Result<KinematicSample, KecError>;
}

/// How jumps of the real contact point are searched and recognised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpSearch {
    /// A change of the real wheel contact coordinate larger than this between
    /// two neighbouring samples is a jump candidate, m. Default 0.5 mm.
    pub jump_threshold: f64,
    /// Bisection stops when a jump is bracketed in y to this width, m.
    /// Default 1e-10 m.
    pub y_tolerance: f64,
}

impl Default for JumpSearch {
    fn default() -> Self {
        Self {
            jump_threshold: 0.5e-3,
            y_tolerance: 1e-10,
        }
    }
}

/// A located jump of the real contact point: samples `before` and
/// `before + 1` (in increasing y) bracket it to within the search tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableJump {
    /// Which wheel's contact point jumps.
    pub side: Side,
    /// Index of the sample just below the jump (increasing y).
    pub before: usize,
}

/// Tabulated wheelset kinematics y -> (zbar, roll, contact points), sorted by
/// increasing y. Two samples with (nearly) the same y and far-apart contact
/// points mark a located jump.
#[derive(Debug, Clone)]
pub struct KinematicTable {
    samples: Vec<KinematicSample>,
    r0: f64,
    lateral_datum: f64,
    /// Jumps located by the table's producer (e.g. a CLT), if it gave them.
    explicit_jumps: Option<Vec<TableJump>>,
}

impl KinematicTable {
    /// Wraps samples sorted by non-decreasing y. `r0` (m) and
    /// `lateral_datum` (L, m) as in the module docs.
    pub fn new(
        samples: Vec<KinematicSample>,
        r0: f64,
        lateral_datum: f64,
    ) -> Result<Self, KecError> {
        if samples.len() < 4 {
            return Err(KecError::TooFewSamples {
                len: samples.len(),
                min: 4,
            });
        }
        if !(r0.is_finite() && r0 > 0.0) {
            return Err(KecError::InvalidParameter {
                name: "r0",
                value: r0,
                expected: "a positive radius in m",
            });
        }
        if !(lateral_datum.is_finite() && lateral_datum > 0.0) {
            return Err(KecError::InvalidParameter {
                name: "lateral_datum",
                value: lateral_datum,
                expected: "a positive half-distance in m",
            });
        }
        for (i, s) in samples.iter().enumerate() {
            let check = |v: f64, field: &'static str| {
                if v.is_finite() {
                    Ok(())
                } else {
                    Err(KecError::NonFinite { index: i, field })
                }
            };
            check(s.y, "y")?;
            check(s.zbar, "zbar")?;
            check(s.roll, "roll")?;
            for c in [&s.left, &s.right] {
                check(c.wheel_y, "wheel_y")?;
                check(c.rail_y, "rail_y")?;
                check(c.normal.x + c.normal.y, "normal")?;
                check(c.position.x + c.position.y, "position")?;
            }
            if i > 0 && s.y < samples[i - 1].y {
                return Err(KecError::UnsortedTable {
                    index: i,
                    y_m: s.y,
                    prev_y_m: samples[i - 1].y,
                });
            }
        }
        Ok(Self {
            samples,
            r0,
            lateral_datum,
            explicit_jumps: None,
        })
    }

    /// As [`KinematicTable::new`], with the jumps already located by the
    /// table's producer (each `before` indexes the sample just below a jump;
    /// `before + 1` must be the sample just above it).
    pub fn with_jumps(
        samples: Vec<KinematicSample>,
        r0: f64,
        lateral_datum: f64,
        jumps: Vec<TableJump>,
    ) -> Result<Self, KecError> {
        let mut t = Self::new(samples, r0, lateral_datum)?;
        for j in &jumps {
            if j.before + 1 >= t.samples.len() {
                return Err(KecError::InvalidParameter {
                    name: "jump index",
                    value: j.before as f64,
                    expected: "an index below the last sample",
                });
            }
        }
        t.explicit_jumps = Some(jumps);
        Ok(t)
    }

    /// Samples `source` on `n` uniform points of `[y_min, y_max]` and locates
    /// every jump of either contact point by bisection to
    /// `search.y_tolerance`, so both sides of each jump are in the table.
    pub fn from_source(
        source: &impl KinematicSource,
        y_min: f64,
        y_max: f64,
        n: usize,
        search: JumpSearch,
    ) -> Result<Self, KecError> {
        if y_max.partial_cmp(&y_min) != Some(std::cmp::Ordering::Greater) || n < 4 {
            return Err(KecError::InvalidParameter {
                name: "y range / n",
                value: y_max - y_min,
                expected: "y_max > y_min and n >= 4",
            });
        }
        let grid: Vec<KinematicSample> = (0..n)
            .map(|i| source.sample(y_min + (y_max - y_min) * i as f64 / (n - 1) as f64))
            .collect::<Result<_, _>>()?;
        let mut out = Vec::with_capacity(n + 64);
        out.push(grid[0]);
        for w in grid.windows(2) {
            refine(source, w[0], w[1], &search, &mut out, 0)?;
            out.push(w[1]);
        }
        Self::new(out, source.r0(), source.lateral_datum())
    }

    /// The samples, sorted by increasing y.
    pub fn samples(&self) -> &[KinematicSample] {
        &self.samples
    }

    /// Nominal rolling radius r0, m.
    pub fn r0(&self) -> f64 {
        self.r0
    }

    /// Lateral datum L = L^w = L^r, m.
    pub fn lateral_datum(&self) -> f64 {
        self.lateral_datum
    }

    /// Located jumps: neighbouring samples closer than `max_bracket` in y
    /// whose wheel contact coordinates differ by more than `threshold` (m).
    /// A larger change across a wider bracket is an error (the table does
    /// not resolve the jump; build it with [`KinematicTable::from_source`]).
    /// Jumps given with [`KinematicTable::with_jumps`] are returned as given.
    pub fn jumps(&self, threshold: f64, max_bracket: f64) -> Result<Vec<TableJump>, KecError> {
        if let Some(j) = &self.explicit_jumps {
            return Ok(j.clone());
        }
        let mut out = Vec::new();
        for i in 0..self.samples.len() - 1 {
            let (a, b) = (&self.samples[i], &self.samples[i + 1]);
            for side in [Side::Left, Side::Right] {
                let dw = (b.contact(side).wheel_y - a.contact(side).wheel_y).abs();
                if dw > threshold {
                    if b.y - a.y > max_bracket {
                        return Err(KecError::Source {
                            y_m: 0.5 * (a.y + b.y),
                            reason: format!(
                                "{side} contact point moves {dw:.3e} m between y = {:.6e} and {:.6e} m: \
                                 an unresolved jump (refine the table)",
                                a.y, b.y
                            ),
                        });
                    }
                    out.push(TableJump { side, before: i });
                }
            }
        }
        Ok(out)
    }
}

fn refine(
    source: &impl KinematicSource,
    a: KinematicSample,
    b: KinematicSample,
    search: &JumpSearch,
    out: &mut Vec<KinematicSample>,
    depth: usize,
) -> Result<(), KecError> {
    let jumps = [Side::Left, Side::Right]
        .iter()
        .any(|&s| (b.contact(s).wheel_y - a.contact(s).wheel_y).abs() > search.jump_threshold);
    if !jumps || b.y - a.y <= search.y_tolerance || depth > 80 {
        return Ok(());
    }
    let m = source.sample(0.5 * (a.y + b.y))?;
    refine(source, a, m, search, out, depth + 1)?;
    out.push(m);
    refine(source, m, b, search, out, depth + 1)
}
