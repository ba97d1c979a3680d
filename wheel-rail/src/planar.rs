//! Planar (zero-yaw) rigid contact geometry of a wheelset on a track
//! (paper Sect. 3.1, the "approximate contact constraints").
//!
//! For a lateral displacement y of the wheelset (zero yaw, no irregularity),
//! [`WheelRailPair::solve`] finds the rise z and roll angle such that each
//! wheel touches its rail and penetrates nowhere, then the contact point on
//! each wheel and rail. The problem is solved exactly on the profile
//! representation:
//!
//! 1. For one side and a trial roll, the *vertical gap* G(y_w) between the
//!    wheel point with wheel coordinate y_w and the rail surface directly below
//!    it (track frame) is scanned over the whole wheel profile, on a grid of
//!    [`SearchOptions::scan_step`], using the sign of dG/dy_w; every sign change
//!    from - to + brackets a local minimum, which is refined by safeguarded
//!    Newton on dG/dy_w = 0 (rtsafe) to machine precision. At a minimum the
//!    wheel and rail tangents are parallel in the track frame.
//! 2. A vertical translation shifts the gap uniformly, so with m_L(roll) and
//!    m_R(roll) the least gaps at z = 0, the contact condition is
//!    m_L(roll) = m_R(roll) and z = -m_L. This scalar equation is solved by
//!    Newton with bracketing, the derivative coming from the envelope theorem
//!    (dm/droll = dG/droll at the minimiser).
//! 3. After convergence the full scan is repeated at the final roll; if it
//!    finds a lower minimum the iteration restarts with it, so the global
//!    minimum over the whole profile is always the one in contact (a flange
//!    zone is never missed).
//!
//! The second-lowest interior local minimum of the gap on each side is
//! reported as the second contact candidate: a two-point contact is where
//! its gap reaches zero.
//!
//! **Cost.** The scan reads the sign of dG from tables of the canted rail
//! ([`crate::canted`]) instead of inverting the rail at every wheel point,
//! and skips blocks of the grid where rigorous derivative bounds show that
//! the point-by-point scan would find no minimum there (dG keeps its sign, G
//! is concave, or, when verifying, G stays above the second-lowest tracked
//! minimum); exact gaps are evaluated only where a minimum is refined. The
//! minima found are those of the point-by-point scan of the same grid.
//! [`SearchOptions::reference`] keeps the exact scan of every point as the
//! slow reference the fast path is tested against.
//!
//! The roll rotation is exact (no small-angle linearisation).
//!
//! ```
//! use wheel_rail::{builtin, placement::PlacementParams, planar::WheelRailPair};
//!
//! let pair = WheelRailPair::new(builtin::s1002(), builtin::uic60(), PlacementParams::default())?;
//! let c = pair.solve(3e-3)?; // wheelset 3 mm toward the left rail
//! assert!(c.pose.roll > 0.0 && c.delta_r() > 0.0);
//! assert!(c.left.wheel_y < 0.0); // left contact moved toward the flange
//! # Ok::<(), wheel_rail::WheelRailError>(())
//! ```

use crate::WheelRailError;
use crate::canted::{CantedRail, InversionOptions};
use crate::placement::{Placement, PlacementParams, Side, WheelsetPose};
use crate::profile::{Profile, ProfilePoint, merge_bounds};

/// Steepest canted rail slope |dZ/dY| kept (about 88.9 deg); steeper side
/// faces are clipped off (see [`WheelRailPair::new`]).
pub const MAX_CANTED_SLOPE: f64 = 50.0;

/// Half-width of the wheel coordinate window scanned around the known
/// candidates when the CLT bisects a jump bracket, m (the conformal R13
/// flange root and the flank roll-over hold nearly equal gap minima within
/// about 0.7 mm of each other).
pub const BRACKET_SCAN_MARGIN: f64 = 1.5e-3;

/// Grid cells of the top-level blocks of the gap scan.
const SCAN_BLOCK: usize = 64;

/// Blocks of at most this many grid cells are scanned point by point.
const SCAN_LEAF: usize = 4;

/// Width of the bins of [`ScanBounds`], m.
const BOUND_BIN: f64 = 0.25e-3;

/// Rigorous bounds of the first and second derivatives of the wheel profile
/// (over bins of its coordinate) and of the canted rail `Z_c(u)` (over bins
/// of `u`), for the block skipping of the gap scan. With G = Z_w(y_w) -
/// Z_r(Y_w(y_w)) for roll (sin, cos) and side sign sigma:
/// dG = cos (z_w' - Z_c') + sigma sin (1 + z_w' Z_c'),
/// d2G = z_w'' (cos + sigma sin Z_c') - Z_c'' (dY_w/dy_w)^2 with
/// dY_w/dy_w = sigma cos - sin z_w'; interval arithmetic over the bins keeps
/// the near cancellation of the two slopes and curvatures on a conformal tread.
#[derive(Clone, Debug)]
struct ScanBounds {
    wheel: BinBounds,
    rail: BinBounds,
}

/// `[min dz, max dz, min d2z, max d2z, min z, max z]` of a profile on uniform bins, with
/// a sparse table for O(1) queries over any run of bins.
#[derive(Clone, Debug)]
struct BinBounds {
    start: f64,
    /// `levels[l][i]`: the bounds over bins `i .. i + 2^l`.
    levels: Vec<Vec<[f64; 6]>>,
}

impl BinBounds {
    fn new(profile: &Profile, a: f64, b: f64) -> Self {
        let n = (((b - a) / BOUND_BIN).ceil() as usize).max(1);
        let mut levels = vec![profile.derivative_bounds_on_bins(a, BOUND_BIN, n)];
        let mut w = 1;
        while 2 * w <= n {
            let prev = &levels[levels.len() - 1];
            let next = (0..=n - 2 * w)
                .map(|i| merge_bounds(prev[i], prev[i + w]))
                .collect();
            levels.push(next);
            w *= 2;
        }
        Self { start: a, levels }
    }

    /// Bounds over the bins covering `[a, b]` (a <= b).
    #[inline]
    fn over(&self, a: f64, b: f64) -> [f64; 6] {
        let n = self.levels[0].len();
        // Truncation of a non-negative value is its floor.
        let idx = |v: f64| (((v - self.start) * (1.0 / BOUND_BIN)).max(0.0) as usize).min(n - 1);
        let (i, j) = (idx(a), idx(b));
        let len = j - i + 1;
        let l = (usize::BITS - 1 - len.leading_zeros()) as usize;
        let lv = &self.levels[l];
        merge_bounds(lv[i], lv[j + 1 - (1 << l)])
    }
}

/// Product of the intervals `[a1, a2]` and `[b1, b2]`.
#[inline]
fn interval_product(a1: f64, a2: f64, b1: f64, b2: f64) -> (f64, f64) {
    let p = [a1 * b1, a1 * b2, a2 * b1, a2 * b2];
    (
        p[0].min(p[1]).min(p[2].min(p[3])),
        p[0].max(p[1]).max(p[2].max(p[3])),
    )
}

/// Bounds of dG and d2G over a block of the scan (see [`ScanBounds`]).
#[derive(Clone, Copy, Debug)]
struct BlockBounds {
    dg: (f64, f64),
    d2g: (f64, f64),
    /// max |Z_c'| over the block's rail points.
    rail_slope: f64,
    /// max |z_w'| over the block.
    wheel_slope: f64,
}

impl ScanBounds {
    fn new(wheel: &Profile, canted: &CantedRail) -> Self {
        let (wa, wb) = wheel.y_range();
        let (ua, ub) = canted.u_range();
        Self {
            wheel: BinBounds::new(wheel, wa, wb),
            rail: BinBounds::new(canted.surface_table(), ua, ub),
        }
    }

    /// Range of `u` (m) of the rail points below the wheel points `[a, b]`
    /// (m) of side `side` in `pose` (roll `(sin, cos)`).
    fn u_interval(
        &self,
        pl: &Placement,
        side: Side,
        pose: &WheelsetPose,
        (sr, cr): (f64, f64),
        (a, b): (f64, f64),
    ) -> (f64, f64) {
        let w = self.wheel.over(a, b);
        let sg = side.sign();
        // u = sg Y - y_o, Y = y + cos sg (b0 + x) - sin (z_w - r0).
        let lin = |x: f64| pose.y * sg + cr * (pl.tape_circle_y() + x) - pl.rail_origin_y();
        let (z1, z2) = (w[4] - pl.r0(), w[5] - pl.r0());
        let (t1, t2) = if sg * sr >= 0.0 {
            (-sg * sr * z2, -sg * sr * z1)
        } else {
            (-sg * sr * z1, -sg * sr * z2)
        };
        (lin(a) + t1, lin(b) + t2)
    }

    /// Bounds of dG and d2G over wheel coordinates `[xa, xb]` whose rail
    /// points lie in `u` within `[ua, ub]`, for roll `(sin, cos)` on the
    /// side of sign `sg`.
    fn block(
        &self,
        (xa, xb): (f64, f64),
        (ua, ub): (f64, f64),
        (sr, cr): (f64, f64),
        sg: f64,
    ) -> BlockBounds {
        let w = self.wheel.over(xa, xb);
        let r = self.rail.over(ua, ub);
        let sm = r[0].abs().max(r[1].abs());
        // dG = cos (A - B) + sigma sin (1 + A B), A = z_w', B = Z_c'.
        let (ab1, ab2) = interval_product(w[0], w[1], r[0], r[1]);
        let s = sg * sr;
        let (t1, t2) = if s >= 0.0 {
            (s * (1.0 + ab1), s * (1.0 + ab2))
        } else {
            (s * (1.0 + ab2), s * (1.0 + ab1))
        };
        let dg = (cr * (w[0] - r[1]) + t1, cr * (w[1] - r[0]) + t2);
        // d2G = A2 k - B2 q: k = cos + sigma sin B in [k1, k2] (> 0),
        // q = (dY_w/dy_w)^2 in [q1, q2].
        let (k1, k2) = (cr - sr.abs() * sm, cr + sr.abs() * sm);
        let dy = sr.abs() * w[0].abs().max(w[1].abs());
        let (q1, q2) = ((cr - dy).max(0.0).powi(2), (cr + dy).powi(2));
        let (w1, w2) = interval_product(w[2], w[3], k1, k2);
        let (r1, r2) = interval_product(r[2], r[3], q1, q2);
        BlockBounds {
            dg,
            d2g: (w1 - r2, w2 - r1),
            rail_slope: sm,
            wheel_slope: w[0].abs().max(w[1].abs()),
        }
    }
}

/// Options of the contact search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchOptions {
    /// Grid step of the global gap scan in the wheel profile coordinate, m.
    /// A local minimum can only be missed if a second extremum pair lies
    /// within one step (depth below step^2 * |relative curvature| / 8,
    /// about 2e-10 m for 1e-4 m on S1002/UIC60).
    pub scan_step: f64,
    /// Convergence tolerance on the gap difference of the two sides, m.
    pub gap_tolerance: f64,
    /// The slow reference path, kept to test the fast one against: the gap
    /// scan inverts the canted rail exactly at every wheel point (instead of
    /// reading its sign from the canted-rail table), and the CLT bisects
    /// every jump with full solves (instead of solves over the candidates of
    /// the bracket's ends, verified at the final bracket). Same answers to
    /// round-off, at many times the cost.
    pub reference: bool,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            scan_step: 1e-4,
            gap_tolerance: 1e-14,
            reference: false,
        }
    }
}

/// The second contact candidate of one side: the second-lowest interior local
/// minimum of the vertical gap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondCandidate {
    /// Vertical gap (track frame) at the candidate, m (>= 0; 0 at a two-point contact).
    pub gap: f64,
    /// Candidate point on the wheel, wheel profile coordinate, m.
    pub wheel_y: f64,
    /// Point of the rail below it, rail profile coordinate, m.
    pub rail_y: f64,
}

/// The contact of one wheel on its rail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideContact {
    /// Contact point on the wheel, wheel profile coordinate (toward the field side), m.
    pub wheel_y: f64,
    /// Wheel profile height at the contact, wheel profile frame (up), m.
    pub wheel_z: f64,
    /// Contact point on the rail, rail profile coordinate (untilted, toward the field side), m.
    pub rail_y: f64,
    /// Rail profile height at the contact, rail profile frame (up), m.
    pub rail_z: f64,
    /// Contact point in the track frame `[Y, Z]`, m.
    pub point: [f64; 2],
    /// Unit contact normal in the track frame `[Y, Z]`, pointing from the rail into the wheel.
    pub normal: [f64; 2],
    /// Contact angle from the track vertical, rad, positive toward the flange
    /// (the normal leans toward the track centre) on either side.
    pub angle: f64,
    /// Rolling radius r0 - z_w(wheel_y), m.
    pub rolling_radius: f64,
    /// Lateral curvature of the wheel profile at the contact, 1/m, positive
    /// where the wheel is convex toward the rail (tread crown), negative where
    /// concave (flange root).
    pub wheel_curvature: f64,
    /// Lateral curvature of the rail profile at the contact, 1/m, positive
    /// where the rail is convex toward the wheel (head crown).
    pub rail_curvature: f64,
    /// Second contact candidate (second-lowest local gap minimum), if any.
    pub second: Option<SecondCandidate>,
}

/// Diagnostics of one planar contact solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// Newton iterations on the roll angle.
    pub roll_iterations: usize,
    /// Full profile scans (both sides count one each).
    pub full_scans: usize,
    /// Final |gap_left - gap_right| before setting z, m.
    pub residual: f64,
}

/// Solution of the planar contact problem for one lateral displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarContact {
    /// Wheelset pose (y given; z and roll solved).
    pub pose: WheelsetPose,
    /// Left wheel contact.
    pub left: SideContact,
    /// Right wheel contact.
    pub right: SideContact,
    /// Slope dz/dy of the allowed motion z^clt(y) (paper Eq. 4) at this
    /// displacement, from the implicit contact equations (one-sided at a jump).
    pub dz_dy: f64,
    /// Slope d(roll)/dy of the allowed motion (paper Eq. 4), rad/m.
    pub droll_dy: f64,
    /// Diagnostics.
    pub info: SolveInfo,
}

impl PlanarContact {
    /// Contact of one side.
    pub fn side(&self, side: Side) -> &SideContact {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// Rolling radius difference left minus right, m.
    pub fn delta_r(&self) -> f64 {
        self.left.rolling_radius - self.right.rolling_radius
    }

    /// The mirror image of this solution: the solution at lateral
    /// displacement `-y` (both wheels carry one profile and both rails
    /// another, placed symmetrically, so the problem is symmetric under
    /// y -> -y with left and right exchanged): roll and dz/dy change sign,
    /// the sides swap, and their track-frame points and normals mirror.
    pub fn mirrored(&self) -> PlanarContact {
        let side = |c: &SideContact| SideContact {
            point: [-c.point[0], c.point[1]],
            normal: [-c.normal[0], c.normal[1]],
            ..*c
        };
        PlanarContact {
            pose: WheelsetPose {
                y: -self.pose.y,
                z: self.pose.z,
                roll: -self.pose.roll,
            },
            left: side(&self.right),
            right: side(&self.left),
            dz_dy: -self.dz_dy,
            droll_dy: self.droll_dy,
            info: self.info,
        }
    }
}

/// Vertical gap sample of one wheel point (track frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GapPoint {
    /// Wheel profile coordinate, m.
    pub wheel_y: f64,
    /// Rail profile coordinate of the rail point below, m.
    pub rail_y: f64,
    /// Vertical gap wheel minus rail, m (negative: penetration).
    pub gap: f64,
    /// dG/dy_w.
    pub dgap: f64,
    /// d2G/dy_w2, 1/m.
    pub d2gap: f64,
    /// Partial derivative of the gap with respect to the roll angle at fixed y_w, m/rad.
    pub dgap_droll: f64,
    /// Slope dZ/dY of the rail surface in the track frame at the rail point.
    pub rail_slope: f64,
}

/// Search hints of a marching evaluation (interval indices, roll sin/cos).
#[derive(Clone, Copy, Debug)]
struct Hints {
    wheel: usize,
    rail: usize,
    table: usize,
    sin_cos: (f64, f64),
}

#[derive(Clone, Copy, Debug)]
struct Candidate {
    wheel_y: f64,
    rail_y: f64,
    gap: f64,
    dgap_droll: f64,
    boundary: bool,
}

/// A wheel profile on a rail profile placed in a track: the object that
/// solves the planar contact problem and builds lookup tables.
#[derive(Clone, Debug)]
pub struct WheelRailPair {
    wheel: Profile,
    /// The rail with its cant, over its usable (clipped) range.
    canted: CantedRail,
    placement: Placement,
    options: SearchOptions,
    bounds: ScanBounds,
}

impl WheelRailPair {
    /// Places `wheel` and `rail` with `params` (see [`Placement::new`]).
    ///
    /// The rail is used where its canted slope in the track frame is below
    /// [`MAX_CANTED_SLOPE`] (UIC60 at 1:40: all of it; at 1:20 its gauge face
    /// would be vertical and is clipped); see [`WheelRailPair::rail_range`].
    pub fn new(
        wheel: Profile,
        rail: Profile,
        params: PlacementParams,
    ) -> Result<Self, WheelRailError> {
        let placement = Placement::new(params, &rail)?;
        let (c, s) = placement.cant_cos_sin();
        let (a, b) = rail.y_range();
        // The canted rail must be a function of track Y: du/dy_r = cos - sin z' > 0.
        // Where a side face turns (nearly) vertical after the cant (1:20 faces
        // at 1:20 cant), the rail is clipped to the part where the canted
        // tangent is less steep than MAX_CANTED_SLOPE; scanning outward from
        // the rail top keeps the running surface.
        let top = placement.rail_top_profile_y();
        let mut hint = rail.locate(top);
        let mut steep = |y: f64| {
            let dz = rail.eval_with_hint(y, &mut hint).dz;
            let d = c - s * dz;
            d <= 0.0 || (s + c * dz).abs() / d > MAX_CANTED_SLOPE
        };
        let n = 20_000;
        let mut clip = (a, b);
        for k in 1..=n {
            let y = top + (b - top) * k as f64 / n as f64;
            if steep(y) {
                clip.1 = top + (b - top) * (k - 1) as f64 / n as f64;
                break;
            }
        }
        for k in 1..=n {
            let y = top + (a - top) * k as f64 / n as f64;
            if steep(y) {
                clip.0 = top + (a - top) * (k - 1) as f64 / n as f64;
                break;
            }
        }
        if clip.1 - clip.0 < 0.01 {
            return Err(WheelRailError::InvalidInput {
                field: format!("rail profile {}", rail.name()),
                message: format!(
                    "only {:.3} mm of the canted rail is less steep than {MAX_CANTED_SLOPE}:1",
                    (clip.1 - clip.0) * 1e3
                ),
            });
        }
        let canted = CantedRail::new(rail, &placement, clip)?;
        let bounds = ScanBounds::new(&wheel, &canted);
        Ok(Self {
            wheel,
            canted,
            placement,
            options: SearchOptions::default(),
            bounds,
        })
    }

    /// Same pair with other search options.
    pub fn with_options(mut self, options: SearchOptions) -> Self {
        self.options = options;
        self
    }

    /// The wheel profile (wheel profile frame).
    pub fn wheel(&self) -> &Profile {
        &self.wheel
    }

    /// The rail profile (rail profile frame, untilted).
    pub fn rail(&self) -> &Profile {
        self.canted.profile()
    }

    /// The canted rail (inversion and tables over the usable range).
    pub fn canted_rail(&self) -> &CantedRail {
        &self.canted
    }

    /// The placement (transforms to wheelset and track frames).
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// Usable rail profile range `(y_min, y_max)` after clipping, m (rail profile frame).
    pub fn rail_range(&self) -> (f64, f64) {
        self.canted.range()
    }

    /// Search options in use.
    pub fn options(&self) -> &SearchOptions {
        &self.options
    }

    /// Rail profile coordinate of the rail point at track lateral position
    /// `y_track` (m) on `side`, or `None` where the rail has no surface.
    /// Newton from the canted-rail table's value (from `guess`, m, on the
    /// reference path), safeguarded by bisection.
    pub fn rail_y_below(&self, side: Side, y_track: f64, guess: f64) -> Option<f64> {
        let mut hints = Hints {
            wheel: 0,
            rail: self.rail().locate(guess),
            table: 0,
            sin_cos: (0.0, 1.0),
        };
        self.rail_below(side, y_track, guess, &mut hints)
            .map(|r| r.0)
    }

    #[inline]
    fn rail_below(
        &self,
        side: Side,
        y_track: f64,
        guess: f64,
        hints: &mut Hints,
    ) -> Option<(f64, ProfilePoint)> {
        let u = self.canted.u_at(side, y_track);
        let (ua, ub) = self.canted.u_range();
        if u < ua || u > ub {
            return None;
        }
        let guess = if self.options.reference {
            guess
        } else {
            self.canted.guess(u, &mut hints.table)
        };
        let mut evals = 0;
        self.canted.invert(
            u,
            guess,
            &mut hints.rail,
            &InversionOptions::PLANAR,
            &mut evals,
        )
    }

    /// Vertical gap (track frame) between the wheel point with wheel
    /// coordinate `wheel_y` and the rail below it, for a pose; `None` where
    /// the rail has no surface below. `rail_guess` seeds the rail inversion.
    pub fn gap_at(
        &self,
        side: Side,
        pose: &WheelsetPose,
        wheel_y: f64,
        rail_guess: f64,
    ) -> Option<GapPoint> {
        let mut hints = Hints {
            wheel: self.wheel.locate(wheel_y),
            rail: self.rail().locate(rail_guess),
            table: 0,
            sin_cos: pose.roll.sin_cos(),
        };
        self.gap_hinted(side, pose, wheel_y, rail_guess, &mut hints)
    }

    #[inline]
    fn gap_hinted(
        &self,
        side: Side,
        pose: &WheelsetPose,
        wheel_y: f64,
        rail_guess: f64,
        hints: &mut Hints,
    ) -> Option<GapPoint> {
        let pl = &self.placement;
        let sg = side.sign();
        let (sr, cr) = hints.sin_cos;
        let w = self.wheel.eval_with_hint(wheel_y, &mut hints.wheel);
        let pw = pl.wheel_to_wheelset(side, wheel_y, w.z);
        let yw = pose.y + cr * pw[0] - sr * pw[1];
        let zw = pl.r0() + pose.z + sr * pw[0] + cr * pw[1];
        let dyw = cr * sg - sr * w.dz;
        let dzw = sr * sg + cr * w.dz;
        let d2yw = -sr * w.d2z;
        let d2zw = cr * w.d2z;
        let (y_r, r) = self.rail_below(side, yw, rail_guess, hints)?;
        let (cc, sc) = pl.cant_cos_sin();
        let zr = pl.rail_origin_z() + sc * y_r + cc * r.z;
        let dyr = sg * (cc - sc * r.dz);
        let dzr = sc + cc * r.dz;
        let d2yr = -sg * sc * r.d2z;
        let d2zr = cc * r.d2z;
        let slope = dzr / dyr;
        let curv = (d2zr * dyr - dzr * d2yr) / (dyr * dyr * dyr);
        let gap = zw - zr;
        let dgap = dzw - slope * dyw;
        let d2gap = d2zw - curv * dyw * dyw - slope * d2yw;
        // d/droll at fixed wheel_y: dY = -(Z - r0 - z), dZ = Y - y.
        let dy_droll = -(zw - pl.r0() - pose.z);
        let dz_droll = yw - pose.y;
        Some(GapPoint {
            wheel_y,
            rail_y: y_r,
            gap,
            dgap,
            d2gap,
            dgap_droll: dz_droll - slope * dy_droll,
            rail_slope: slope,
        })
    }

    /// Refines a local minimum of the gap bracketed by `[a, b]`
    /// (dG(a) < 0 <= dG(b)) by safeguarded Newton on dG = 0.
    fn refine(
        &self,
        side: Side,
        pose: &WheelsetPose,
        mut a: f64,
        mut b: f64,
        rail_guess: f64,
    ) -> Option<GapPoint> {
        let mut x = 0.5 * (a + b);
        let mut guess = rail_guess;
        let mut best = None;
        let mut hints = Hints {
            wheel: self.wheel.locate(x),
            rail: self.rail().locate(guess),
            table: 0,
            sin_cos: pose.roll.sin_cos(),
        };
        for _ in 0..100 {
            let g = self.gap_hinted(side, pose, x, guess, &mut hints)?;
            guess = g.rail_y;
            best = Some(g);
            if g.dgap == 0.0 {
                break;
            }
            if g.dgap < 0.0 {
                a = x;
            } else {
                b = x;
            }
            let mut xn = if g.d2gap > 0.0 {
                x - g.dgap / g.d2gap
            } else {
                f64::NAN
            };
            if !(xn > a && xn < b) {
                xn = 0.5 * (a + b);
            }
            if (xn - x).abs() < 1e-16 || (b - a) < 1e-15 {
                break;
            }
            x = xn;
        }
        best
    }

    /// The scan grid of one side for a pose: `(first, last, intervals)`;
    /// `None` where no wheel point is above the rail.
    fn scan_grid(&self, side: Side, pose: &WheelsetPose) -> Option<(f64, f64, usize)> {
        // Only the part of the wheel above the rail matters: y_w such that the
        // wheel point's track Y is within the rail's, with a margin for roll
        // (|dY| <= |sin roll| * (r0 + flange height) + profile heights).
        let (wa, wb) = self.wheel.y_range();
        let (ua, ub) = self.canted.u_range();
        let yc = self.placement.rail_origin_y();
        let shift = side.sign() * pose.y + self.placement.tape_circle_y();
        let margin = 2e-3 + 2.0 * pose.roll.sin().abs() * self.placement.r0();
        let wa = wa.max(yc + ua - shift - margin);
        let wb = wb.min(yc + ub - shift + margin);
        if wb <= wa {
            return None;
        }
        let n = ((wb - wa) / self.options.scan_step).ceil().max(1.0) as usize;
        Some((wa, wb, n))
    }

    /// Full scan of one side: all local minima of the gap (z = 0 in `pose` is
    /// not required: gaps are for the pose given).
    ///
    /// The sign of dG at each grid point comes from the canted-rail table
    /// (no inversion; [`CantedRail::surface`]); the exact gap is evaluated
    /// only where a minimum is refined or a boundary minimum is recorded.
    /// Blocks of the grid where dG provably keeps its sign (|dG| at the
    /// block centre above a rigorous bound of |d2G| times the half-width)
    /// hold no minimum and are skipped ([`ScanBounds`]); the minima found
    /// are those of the point-by-point scan of the same grid.
    fn scan(&self, side: Side, pose: &WheelsetPose, out: &mut Vec<Candidate>) {
        self.scan_in(side, pose, None, f64::INFINITY, out);
    }

    /// [`Self::scan`] restricted to the points of its grid that cover the
    /// wheel coordinates `window` (m): the same minima as the full scan
    /// inside the window (the reference path scans the whole wheel). With a
    /// finite `threshold` (m), blocks where the gap provably exceeds it are
    /// skipped too: the minima with gaps up to `threshold` are the full
    /// scan's, higher ones may be missing.
    fn scan_in(
        &self,
        side: Side,
        pose: &WheelsetPose,
        window: Option<(f64, f64)>,
        threshold: f64,
        out: &mut Vec<Candidate>,
    ) {
        if self.options.reference {
            self.scan_exact(side, pose, out);
            return;
        }
        out.clear();
        let Some((wa, wb, n)) = self.scan_grid(side, pose) else {
            return;
        };
        let h = (wb - wa) / n as f64;
        let (i_lo, i_hi) = match window {
            Some((a, b)) => {
                let idx = |w: f64| ((w - wa) / h).clamp(0.0, n as f64);
                (idx(a).floor() as usize, idx(b).ceil() as usize)
            }
            None => (0, n),
        };
        if i_hi <= i_lo {
            return;
        }
        let (sr, cr) = pose.roll.sin_cos();
        let sg = side.sign();
        let (ua, ub) = self.canted.u_range();
        let grid_x = |i: usize| if i == n { wb } else { wa + h * i as f64 };
        let mut wheel_hint = self.wheel.locate(grid_x(i_lo));
        let mut table_hint = 0;
        // Separate hints for the block centres (they jump ahead of the leaves).
        let (mut wheel_hint_c, mut table_hint_c) = (wheel_hint, 0);
        let eval = |x: f64, wh: &mut usize, th: &mut usize| {
            let (u, g) = self.scan_point::<false>(side, pose, (sr, cr), x, wh, th);
            (u, g.map(|g| g.1))
        };
        let eval_gap = |x: f64, wh: &mut usize, th: &mut usize| {
            self.scan_point::<true>(side, pose, (sr, cr), x, wh, th)
        };
        let exact = |x: f64| self.gap_at(side, pose, x, 0.0);
        // Last scanned grid point: index and (x, dG) (dG None: off the rail).
        let mut last: Option<(usize, Option<(f64, f64)>)> = None;
        // Depth-first over blocks of grid points [j, k] (shared ends).
        let mut stack = [(0usize, 0usize); 64];
        let mut j0 = i_lo;
        while j0 < i_hi {
            let k0 = (j0 + SCAN_BLOCK).min(i_hi);
            stack[0] = (j0, k0);
            let mut depth = 1;
            while depth > 0 {
                depth -= 1;
                let (j, k) = stack[depth];
                // Blocks at the grid's ends hold its boundary candidates: never skipped.
                let ends = j == 0 || k == n;
                if k - j > SCAN_LEAF {
                    // Skip: dG keeps its sign over [x_j, x_k].
                    let (xj, xk) = (grid_x(j), grid_x(k));
                    let (xc, r) = (0.5 * (xj + xk), 0.5 * (xk - xj));
                    let (u1, u2) =
                        self.bounds
                            .u_interval(&self.placement, side, pose, (sr, cr), (xj, xk));
                    if !ends && u1 > ua && u2 < ub {
                        let bb = self.bounds.block((xj, xk), (u1, u2), (sr, cr), sg);
                        let dyb = cr + sr.abs() * bb.wheel_slope;
                        // Margins: the table's dG is within 1e-9 (1 + |Z_c'|) of the exact one.
                        let eps = 1e-9 * (1.0 + bb.rail_slope) * dyb;
                        let (lo, hi) = bb.d2g;
                        // No zero of dG over its range (no minimum at all), or
                        // G concave (dG decreasing: maxima only).
                        if bb.dg.0 > eps || bb.dg.1 < -eps || hi < -2.0 * eps / h {
                            continue;
                        }
                        if let (_, Some((gc, dgc))) =
                            eval_gap(xc, &mut wheel_hint_c, &mut table_hint_c)
                        {
                            let m2 = lo.abs().max(hi.abs());
                            // No zero of dG (its value at the centre against
                            // the curvature bound), or a gap above the
                            // threshold everywhere.
                            if dgc.abs() > m2 * r + eps
                                || gc - dgc.abs() * r - 0.5 * m2 * r * r > threshold + 1e-12
                            {
                                continue;
                            }
                            if lo > 2.0 * eps / h {
                                // G convex: dG increasing, at most one change
                                // from - to +, found by bisection on the grid.
                                let mut d = |i: usize| {
                                    eval(grid_x(i), &mut wheel_hint_c, &mut table_hint_c)
                                        .1
                                        .unwrap_or(f64::NAN)
                                };
                                let (mut a, mut b) = (j, k);
                                if d(a) < 0.0 && d(b) >= 0.0 {
                                    while b - a > 1 {
                                        let c = (a + b) / 2;
                                        if d(c) < 0.0 {
                                            a = c;
                                        } else {
                                            b = c;
                                        }
                                    }
                                    if let Some(r) =
                                        self.refine(side, pose, grid_x(a), grid_x(b), 0.0)
                                    {
                                        out.push(Candidate::from_gap(&r, false));
                                    }
                                }
                                continue;
                            }
                        }
                    }
                    let m = (j + k) / 2;
                    // Right half below the left on the stack: left first.
                    stack[depth] = (m, k);
                    stack[depth + 1] = (j, m);
                    depth += 2;
                    continue;
                }
                // Leaf: scan points j..k, continuing from the last scanned point.
                let (start, mut prev) = match last {
                    Some((li, p)) if li == j => (j + 1, p),
                    _ => (j, None),
                };
                for i in start..=k {
                    let x = grid_x(i);
                    let g = eval(x, &mut wheel_hint, &mut table_hint).1.map(|d| (x, d));
                    // A first point after a skipped block (or a window's first
                    // point) is no boundary; the grid's first point is.
                    let first = i == start && start == j && i != 0;
                    match (prev, g) {
                        (Some(p), Some(g)) => {
                            if p.1 < 0.0
                                && g.1 >= 0.0
                                && let Some(r) = self.refine(side, pose, p.0, g.0, 0.0)
                            {
                                out.push(Candidate::from_gap(&r, false));
                            }
                        }
                        (Some(p), None) => {
                            // Left the rail (or the wheel end) while descending: boundary minimum.
                            if p.1 < 0.0
                                && let Some(e) = exact(p.0)
                            {
                                out.push(Candidate::from_gap(&e, true));
                            }
                        }
                        (None, Some(g)) => {
                            // Entered the rail (or the wheel start) while ascending: boundary minimum.
                            if g.1 > 0.0
                                && !first
                                && let Some(e) = exact(g.0)
                            {
                                out.push(Candidate::from_gap(&e, true));
                            }
                        }
                        (None, None) => {}
                    }
                    if let Some(g) = g
                        && i == n
                        && g.1 < 0.0
                        && let Some(e) = exact(g.0)
                    {
                        out.push(Candidate::from_gap(&e, true));
                    }
                    prev = g;
                }
                last = Some((k, prev));
            }
            j0 = k0;
        }
    }

    /// Track-frame `u` of the wheel point at `x` (m) and `(G, dG)` there
    /// from the canted-rail table (`None`: off the rail), for roll `(sin,
    /// cos)`; without `GAP` only dG (G is NaN).
    #[inline(always)]
    fn scan_point<const GAP: bool>(
        &self,
        side: Side,
        pose: &WheelsetPose,
        (sr, cr): (f64, f64),
        x: f64,
        wheel_hint: &mut usize,
        table_hint: &mut usize,
    ) -> (f64, Option<(f64, f64)>) {
        let pl = &self.placement;
        let sg = side.sign();
        let (wz, wdz) = self.wheel.z_dz_with_hint(x, wheel_hint);
        let pw = pl.wheel_to_wheelset(side, x, wz);
        let yw = pose.y + cr * pw[0] - sr * pw[1];
        let dyw = cr * sg - sr * wdz;
        let dzw = sr * sg + cr * wdz;
        let u = self.canted.u_at(side, yw);
        let g = if GAP {
            let zw = pl.r0() + pose.z + sr * pw[0] + cr * pw[1];
            self.canted
                .surface(u, table_hint)
                .map(|r| (zw - pl.rail_origin_z() - r.z, dzw - sg * r.dz * dyw))
        } else {
            self.canted
                .surface_slope(u, table_hint)
                .map(|dz| (f64::NAN, dzw - sg * dz * dyw))
        };
        (u, g)
    }

    /// The verifying scan of one side after the roll iteration: with the
    /// gap threshold of the second-lowest tracked candidate (`cands`, at the
    /// same pose), so that the lowest and second-lowest minima are the full
    /// scan's; without it if the skipped scan does not confirm them.
    /// Returns whether blocks were skipped by the threshold.
    fn verify_scan(
        &self,
        side: Side,
        pose: &WheelsetPose,
        window: Option<(f64, f64)>,
        cands: &[Candidate],
        out: &mut Vec<Candidate>,
    ) -> bool {
        let Some(m) = min_gap(cands) else {
            self.scan_in(side, pose, window, f64::INFINITY, out);
            return false;
        };
        let other = |list: &[Candidate]| {
            list.iter()
                .filter(|c| !c.boundary && (c.wheel_y - m.wheel_y).abs() > 1e-9)
                .map(|c| c.gap)
                .fold(f64::INFINITY, f64::min)
        };
        let t = other(cands).max(m.gap) + 1e-12;
        if t.is_finite() {
            self.scan_in(side, pose, window, t, out);
            if other(out) <= t {
                return true;
            }
        }
        self.scan_in(side, pose, window, f64::INFINITY, out);
        false
    }

    /// [`Self::scan`] with the exact rail inversion at every grid point (the
    /// reference path).
    fn scan_exact(&self, side: Side, pose: &WheelsetPose, out: &mut Vec<Candidate>) {
        out.clear();
        let Some((wa, wb, n)) = self.scan_grid(side, pose) else {
            return;
        };
        let h = (wb - wa) / n as f64;
        let mut prev: Option<GapPoint> = None;
        let mut guess = 0.0;
        let mut hints = Hints {
            wheel: self.wheel.locate(wa),
            rail: 0,
            table: 0,
            sin_cos: pose.roll.sin_cos(),
        };
        for i in 0..=n {
            let x = if i == n { wb } else { wa + h * i as f64 };
            let g = self.gap_hinted(side, pose, x, guess, &mut hints);
            match (prev, g) {
                (Some(p), Some(g)) => {
                    if p.dgap < 0.0
                        && g.dgap >= 0.0
                        && let Some(r) = self.refine(side, pose, p.wheel_y, g.wheel_y, p.rail_y)
                    {
                        out.push(Candidate::from_gap(&r, false));
                    }
                }
                (Some(p), None) => {
                    // Left the rail (or the wheel end) while descending: boundary minimum.
                    if p.dgap < 0.0 {
                        out.push(Candidate::from_gap(&p, true));
                    }
                }
                (None, Some(g)) => {
                    // Entered the rail (or the wheel start) while ascending: boundary minimum.
                    if g.dgap > 0.0 {
                        out.push(Candidate::from_gap(&g, true));
                    }
                }
                (None, None) => {}
            }
            if let Some(g) = g {
                guess = g.rail_y;
                if i == n && g.dgap < 0.0 {
                    out.push(Candidate::from_gap(&g, true));
                }
            }
            prev = g;
        }
    }

    /// Every local minimum of the vertical gap of one side for a pose (the
    /// full scan of the solver, refined; interior minima only), in increasing
    /// wheel coordinate. Allocates; meant for diagnostics and multi-point
    /// contact searches.
    pub fn local_minima(&self, side: Side, pose: &WheelsetPose) -> Vec<GapPoint> {
        let mut c = Vec::new();
        self.scan(side, pose, &mut c);
        c.iter()
            .filter(|c| !c.boundary)
            .filter_map(|c| self.gap_at(side, pose, c.wheel_y, c.rail_y))
            .collect()
    }

    /// Re-locates a candidate after a small pose change: walks downhill from
    /// its last position in scan steps until dG changes sign, then refines.
    fn track(&self, side: Side, pose: &WheelsetPose, c: &Candidate) -> Option<Candidate> {
        if c.boundary {
            let g = self.gap_at(side, pose, c.wheel_y, c.rail_y)?;
            return Some(Candidate::from_gap(&g, true));
        }
        let (wa, wb) = self.wheel.y_range();
        let h = self.options.scan_step;
        let mut hints = Hints {
            wheel: self.wheel.locate(c.wheel_y),
            rail: self.rail().locate(c.rail_y),
            table: 0,
            sin_cos: pose.roll.sin_cos(),
        };
        let g0 = self.gap_hinted(side, pose, c.wheel_y, c.rail_y, &mut hints)?;
        // After a small pose change the minimum is usually within a scan
        // step: Newton on dG = 0 from the old position, kept within one step.
        if g0.d2gap > 0.0 {
            let (a, b) = ((c.wheel_y - h).max(wa), (c.wheel_y + h).min(wb));
            let mut g = g0;
            for _ in 0..30 {
                if g.dgap == 0.0 {
                    return Some(Candidate::from_gap(&g, false));
                }
                if g.d2gap.is_nan() || g.d2gap <= 0.0 {
                    break;
                }
                let xn = g.wheel_y - g.dgap / g.d2gap;
                if !(xn > a && xn < b) {
                    break;
                }
                if (xn - g.wheel_y).abs() < 1e-16 {
                    return Some(Candidate::from_gap(&g, false));
                }
                match self.gap_hinted(side, pose, xn, g.rail_y, &mut hints) {
                    Some(n) => g = n,
                    None => break,
                }
            }
        }
        let dir = if g0.dgap < 0.0 { 1.0 } else { -1.0 };
        let mut p = g0;
        for _ in 0..100_000 {
            let x = (p.wheel_y + dir * h).clamp(wa, wb);
            let Some(g) = self.gap_hinted(side, pose, x, p.rail_y, &mut hints) else {
                return Some(Candidate::from_gap(&p, true));
            };
            let (lo, hi) = if dir > 0.0 { (p, g) } else { (g, p) };
            if lo.dgap < 0.0 && hi.dgap >= 0.0 {
                let r = self.refine(side, pose, lo.wheel_y, hi.wheel_y, lo.rail_y)?;
                return Some(Candidate::from_gap(&r, false));
            }
            if x == wa || x == wb {
                return Some(Candidate::from_gap(&g, true));
            }
            p = g;
        }
        None
    }

    /// Solves the planar contact problem for lateral displacement `y` (m),
    /// starting from scratch.
    pub fn solve(&self, y: f64) -> Result<PlanarContact, WheelRailError> {
        self.solve_with_hint(y, None)
    }

    /// Solves the planar contact problem for lateral displacement `y` (m),
    /// seeded with the solution at a nearby displacement (continuation).
    ///
    /// Errors: [`WheelRailError::ContactOutsideProfile`] when the lowest gap
    /// lies at an end of a profile (the profile does not cover the contact
    /// zone), [`WheelRailError::NoConvergence`] if the roll iteration fails.
    pub fn solve_with_hint(
        &self,
        y: f64,
        hint: Option<&PlanarContact>,
    ) -> Result<PlanarContact, WheelRailError> {
        if !y.is_finite() {
            return Err(WheelRailError::InvalidInput {
                field: "y".into(),
                message: format!("lateral displacement must be finite, got {y}"),
            });
        }
        let mut info = SolveInfo::default();
        let roll = hint.map_or(0.0, |h| h.pose.roll);
        let mut cand_l = Vec::with_capacity(16);
        let mut cand_r = Vec::with_capacity(16);
        let pose0 = |roll: f64| WheelsetPose { y, z: 0.0, roll };
        if let Some(h) = hint {
            // Continuation: start from the hint's contact and second candidate;
            // the verification scans below find anything else.
            push_seeds(&[h], &mut cand_l, &mut cand_r);
        } else {
            self.scan(Side::Left, &pose0(roll), &mut cand_l);
            self.scan(Side::Right, &pose0(roll), &mut cand_r);
            info.full_scans += 2;
        }
        self.solve_from(y, roll, cand_l, cand_r, [None, None], info)
    }

    /// Steps 2 and 3 of the module docs from the candidates `cand_l`,
    /// `cand_r` and roll `roll`, the verifying scans restricted to the wheel
    /// coordinate windows `windows` (left, right; `None`: the whole wheel).
    fn solve_from(
        &self,
        y: f64,
        mut roll: f64,
        mut cand_l: Vec<Candidate>,
        mut cand_r: Vec<Candidate>,
        windows: [Option<(f64, f64)>; 2],
        mut info: SolveInfo,
    ) -> Result<PlanarContact, WheelRailError> {
        let mut full_l = Vec::with_capacity(16);
        let mut full_r = Vec::with_capacity(16);
        let pose0 = |roll: f64| WheelsetPose { y, z: 0.0, roll };
        for outer in 0..6 {
            // After repeated disagreement between tracked and scanned minima
            // (several nearly equal minima trading places), every evaluation
            // of h uses full scans: slower, but h is then the exact global one.
            let full_mode = outer >= 3;
            self.roll_newton(
                y,
                &mut roll,
                &mut cand_l,
                &mut cand_r,
                full_mode,
                windows,
                &mut info,
            )?;
            // Verify with full scans at the converged roll.
            let pose = pose0(roll);
            let skipped = [
                self.verify_scan(Side::Left, &pose, windows[0], &cand_l, &mut full_l),
                self.verify_scan(Side::Right, &pose, windows[1], &cand_r, &mut full_r),
            ];
            info.full_scans += 2;
            let ml = min_gap(&cand_l).unwrap();
            let mr = min_gap(&cand_r).unwrap();
            let fl = min_gap(&full_l);
            let fr = min_gap(&full_r);
            let tol = 1e-12;
            let ok_l = fl.is_some_and(|f| f.gap >= ml.gap - tol);
            let ok_r = fr.is_some_and(|f| f.gap >= mr.gap - tol);
            if (ok_l && ok_r) || full_mode {
                // Merge tracked candidates into the full lists (they are the refined global ones).
                return self.assemble(y, roll, &ml, &mr, &full_l, &full_r, info);
            }
            // A lower minimum exists: iterate again over the union of both
            // sets (all of the full scan's minima).
            if skipped[0] {
                self.scan_in(Side::Left, &pose, windows[0], f64::INFINITY, &mut full_l);
            }
            if skipped[1] {
                self.scan_in(Side::Right, &pose, windows[1], f64::INFINITY, &mut full_r);
            }
            cand_l.extend_from_slice(&full_l);
            cand_r.extend_from_slice(&full_r);
        }
        Err(WheelRailError::NoConvergence {
            what: "planar contact: global minimum kept changing".into(),
            y_mm: y * 1e3,
        })
    }

    /// Solves at `y` from the contacts and second candidates of `seeds`,
    /// from roll `roll`, with the verifying scans restricted to
    /// [`BRACKET_SCAN_MARGIN`] around the seeds' wheel positions on each
    /// side (not the whole wheel). Used by the CLT's jump bisection between
    /// two solutions that bracket the jump.
    pub(crate) fn solve_over(
        &self,
        y: f64,
        roll: f64,
        seeds: &[&PlanarContact],
    ) -> Result<PlanarContact, WheelRailError> {
        let mut cand_l = Vec::with_capacity(8);
        let mut cand_r = Vec::with_capacity(8);
        push_seeds(seeds, &mut cand_l, &mut cand_r);
        let window = |c: &[Candidate]| {
            let (a, b) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                    (a.min(c.wheel_y), b.max(c.wheel_y))
                });
            Some((a - BRACKET_SCAN_MARGIN, b + BRACKET_SCAN_MARGIN))
        };
        let windows = [window(&cand_l), window(&cand_r)];
        self.solve_from(y, roll, cand_l, cand_r, windows, SolveInfo::default())
    }

    /// Newton on h(roll) = m_L - m_R with bracketing (step 2 of the module
    /// docs), over the tracked candidates (full scans in `full_mode`).
    /// Returns the lowest candidate of each side at the converged roll.
    fn roll_newton(
        &self,
        y: f64,
        roll: &mut f64,
        cand_l: &mut Vec<Candidate>,
        cand_r: &mut Vec<Candidate>,
        full_mode: bool,
        windows: [Option<(f64, f64)>; 2],
        info: &mut SolveInfo,
    ) -> Result<(Candidate, Candidate), WheelRailError> {
        let pose0 = |roll: f64| WheelsetPose { y, z: 0.0, roll };
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for _ in 0..200 {
            info.roll_iterations += 1;
            let pose = pose0(*roll);
            let (ml, mr) = if full_mode {
                self.scan_in(Side::Left, &pose, windows[0], f64::INFINITY, cand_l);
                self.scan_in(Side::Right, &pose, windows[1], f64::INFINITY, cand_r);
                info.full_scans += 2;
                (min_gap(cand_l), min_gap(cand_r))
            } else {
                (
                    self.track_all(Side::Left, &pose, cand_l),
                    self.track_all(Side::Right, &pose, cand_r),
                )
            };
            let (ml, mr) = match (ml, mr) {
                (Some(l), Some(r)) => (l, r),
                _ => {
                    // Every tracked candidate left the rail: rescan this pose.
                    self.scan_in(Side::Left, &pose, windows[0], f64::INFINITY, cand_l);
                    self.scan_in(Side::Right, &pose, windows[1], f64::INFINITY, cand_r);
                    info.full_scans += 2;
                    match (min_gap(cand_l), min_gap(cand_r)) {
                        (Some(l), Some(r)) => (l, r),
                        _ => {
                            return Err(WheelRailError::NoConvergence {
                                what: "planar contact: no wheel point above a rail".into(),
                                y_mm: y * 1e3,
                            });
                        }
                    }
                }
            };
            let hval = ml.gap - mr.gap;
            info.residual = hval.abs();
            if hval.abs() <= self.options.gap_tolerance {
                return Ok((ml, mr));
            }
            if hval < 0.0 {
                lo = lo.max(*roll);
            } else {
                hi = hi.min(*roll);
            }
            let dh = ml.dgap_droll - mr.dgap_droll;
            let mut rn = *roll - hval / dh;
            let step_max = 0.01;
            if !rn.is_finite() {
                rn = *roll;
            }
            rn = rn.clamp(*roll - step_max, *roll + step_max);
            if lo.is_finite() && hi.is_finite() && !(rn > lo && rn < hi) {
                rn = 0.5 * (lo + hi);
            }
            if rn == *roll || (lo.is_finite() && hi.is_finite() && hi - lo < 1e-16) {
                return Ok((ml, mr));
            }
            *roll = rn;
        }
        Err(WheelRailError::NoConvergence {
            what: "planar contact: roll iteration".into(),
            y_mm: y * 1e3,
        })
    }

    /// The solution at `y` and the converged `roll` with the lowest
    /// candidates `ml`, `mr` (second candidates from `all_l`, `all_r`) and
    /// the slopes of the allowed motion.
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &self,
        y: f64,
        roll: f64,
        ml: &Candidate,
        mr: &Candidate,
        all_l: &[Candidate],
        all_r: &[Candidate],
        info: SolveInfo,
    ) -> Result<PlanarContact, WheelRailError> {
        let z = -ml.gap;
        let pose = WheelsetPose { y, z, roll };
        let left = self.side_contact(Side::Left, &pose, ml, all_l)?;
        let right = self.side_contact(Side::Right, &pose, mr, all_r)?;
        // Implicit derivatives: dG = -slope dy + dz + dG/droll droll = 0 per side.
        let (sl, sr) = (
            -left.normal[0] / left.normal[1],
            -right.normal[0] / right.normal[1],
        );
        let det = mr.dgap_droll - ml.dgap_droll;
        let droll_dy = (sr - sl) / det;
        let dz_dy = sl - ml.dgap_droll * droll_dy;
        Ok(PlanarContact {
            pose,
            left,
            right,
            dz_dy,
            droll_dy,
            info,
        })
    }

    /// Tracks every candidate to the pose, removes duplicates and returns the lowest.
    fn track_all(
        &self,
        side: Side,
        pose: &WheelsetPose,
        cands: &mut Vec<Candidate>,
    ) -> Option<Candidate> {
        let mut k = 0;
        while k < cands.len() {
            match self.track(side, pose, &cands[k]) {
                Some(c) => {
                    cands[k] = c;
                    k += 1;
                }
                None => {
                    cands.swap_remove(k);
                }
            }
        }
        // Deduplicate (two candidates that walked into the same minimum).
        cands.sort_by(|a, b| a.wheel_y.total_cmp(&b.wheel_y));
        cands.dedup_by(|a, b| (a.wheel_y - b.wheel_y).abs() < 1e-9 && a.boundary == b.boundary);
        min_gap(cands)
    }

    fn side_contact(
        &self,
        side: Side,
        pose: &WheelsetPose,
        c: &Candidate,
        all: &[Candidate],
    ) -> Result<SideContact, WheelRailError> {
        if c.boundary {
            let (wa, wb) = self.wheel.y_range();
            let at_wheel_end = (c.wheel_y - wa).abs() < 1e-12 || (c.wheel_y - wb).abs() < 1e-12;
            return Err(WheelRailError::ContactOutsideProfile {
                profile: if at_wheel_end {
                    self.wheel.name()
                } else {
                    self.rail().name()
                }
                .to_string(),
                side: format!("{side:?}").to_lowercase(),
                y_mm: pose.y * 1e3,
                wheel_y_mm: c.wheel_y * 1e3,
            });
        }
        let g = self
            .gap_at(side, pose, c.wheel_y, c.rail_y)
            .expect("refined candidate lies on the rail");
        let w = self.wheel.eval(c.wheel_y);
        let r = self.rail().eval(g.rail_y);
        let pl = &self.placement;
        let point = pl.rail_to_track(side, g.rail_y, r.z);
        let n = (1.0 + g.rail_slope * g.rail_slope).sqrt();
        let normal = [-g.rail_slope / n, 1.0 / n];
        let second = all
            .iter()
            .filter(|o| !o.boundary && (o.wheel_y - c.wheel_y).abs() > 1e-9)
            .min_by(|a, b| a.gap.total_cmp(&b.gap))
            .map(|o| SecondCandidate {
                gap: (o.gap + pose.z).max(0.0),
                wheel_y: o.wheel_y,
                rail_y: o.rail_y,
            });
        Ok(SideContact {
            wheel_y: c.wheel_y,
            wheel_z: w.z,
            rail_y: g.rail_y,
            rail_z: r.z,
            point,
            normal,
            angle: (side.sign() * g.rail_slope).atan(),
            rolling_radius: pl.r0() - w.z,
            wheel_curvature: w.curvature(),
            rail_curvature: -r.curvature(),
            second,
        })
    }
}

impl Candidate {
    fn from_gap(g: &GapPoint, boundary: bool) -> Self {
        Self {
            wheel_y: g.wheel_y,
            rail_y: g.rail_y,
            gap: g.gap,
            dgap_droll: g.dgap_droll,
            boundary,
        }
    }
}

/// Candidates from the contacts and second candidates of solutions at
/// nearby displacements (duplicates within 1e-9 m dropped).
fn push_seeds(seeds: &[&PlanarContact], cand_l: &mut Vec<Candidate>, cand_r: &mut Vec<Candidate>) {
    for (side, cands) in [(Side::Left, cand_l), (Side::Right, cand_r)] {
        let points = seeds.iter().flat_map(|h| {
            let sc = h.side(side);
            [
                Some((sc.wheel_y, sc.rail_y)),
                sc.second.map(|s| (s.wheel_y, s.rail_y)),
            ]
        });
        for (wheel_y, rail_y) in points.flatten() {
            if cands.iter().any(|c| (c.wheel_y - wheel_y).abs() < 1e-9) {
                continue;
            }
            cands.push(Candidate {
                wheel_y,
                rail_y,
                gap: 0.0,
                dgap_droll: 0.0,
                boundary: false,
            });
        }
    }
}

fn min_gap(c: &[Candidate]) -> Option<Candidate> {
    c.iter().copied().min_by(|a, b| a.gap.total_cmp(&b.gap))
}
