//! The KEC constraint equations of a wheelset (paper Eqs. 8-9) and their
//! warm-started Newton solution for the dependent coordinates
//! (zbar, roll, s^lk, s^rk) given the lateral displacement y.
//!
//! Residual (Eq. 8 with zbar = z - r0; irregularities of the left and right
//! rails `y^lir, z^lir, y^rir, z^rir`; track frame y left, z up):
//!
//! ```text
//! C1 = y + s^lk + roll (r0 + f^lk(s^lk)) - y^lir
//! C2 = zbar + roll (L + s^lk) - f^lk(s^lk) - z^lir
//! C3 = y + s^rk + roll (r0 + f^rk(s^rk)) - y^rir
//! C4 = zbar + roll (s^rk - L) - f^rk(s^rk) - z^rir
//! ```
//!
//! (Eq. 9 is the same system in matrix form.) f^k are the rounded
//! equivalent profiles of [`crate::profile`].

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::{Matrix4, Vector4};

use crate::profile::{EquivalentProfile, ProfilePoint};
use crate::{KecError, Side};

/// Rail irregularities at the wheelset's cross-section (paper Eq. 8), m,
/// track frame (lateral positive to the left, vertical positive up).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RailIrregularity {
    /// Lateral irregularity of the left rail y^lir, m.
    pub y_left: f64,
    /// Vertical irregularity of the left rail z^lir, m.
    pub z_left: f64,
    /// Lateral irregularity of the right rail y^rir, m.
    pub y_right: f64,
    /// Vertical irregularity of the right rail z^rir, m.
    pub z_right: f64,
}

/// The dependent coordinates of one wheelset's KEC constraint.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KecState {
    /// zbar = z - r0, m (wheelset height above the knife-edge level minus r0).
    pub zbar: f64,
    /// Roll angle, rad.
    pub roll: f64,
    /// Left equivalent contact parameter s^lk, m.
    pub s_left: f64,
    /// Right equivalent contact parameter s^rk, m.
    pub s_right: f64,
}

impl KecState {
    fn to_vec(self) -> Vector4<f64> {
        Vector4::new(self.zbar, self.roll, self.s_left, self.s_right)
    }
    fn from_vec(v: &Vector4<f64>) -> Self {
        Self {
            zbar: v[0],
            roll: v[1],
            s_left: v[2],
            s_right: v[3],
        }
    }
}

/// Newton settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Convergence: max-norm of the residual, m (default 1e-12 m).
    pub tolerance: f64,
    /// Iteration limit (default 20).
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 20,
        }
    }
}

/// Diagnostics of one Newton solve (beside the result, as faer's info structs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonInfo {
    /// Iterations (Jacobian factorisations) used.
    pub iterations: usize,
    /// Final residual max-norm, m.
    pub residual: f64,
}

/// Evaluation counters (relaxed atomics, so `&self` methods can count).
#[derive(Debug, Default)]
pub struct KecCounters {
    residual_evals: AtomicU64,
    jacobian_evals: AtomicU64,
    solves: AtomicU64,
    newton_iterations: AtomicU64,
}

/// A snapshot of [`KecCounters`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct KecCounts {
    /// Residual evaluations of Eq. 9.
    pub residual_evals: u64,
    /// Jacobian evaluations of Eq. 9.
    pub jacobian_evals: u64,
    /// Newton solves.
    pub solves: u64,
    /// Newton iterations summed over all solves.
    pub newton_iterations: u64,
}

impl KecCounters {
    /// Current counts.
    pub fn snapshot(&self) -> KecCounts {
        KecCounts {
            residual_evals: self.residual_evals.load(Ordering::Relaxed),
            jacobian_evals: self.jacobian_evals.load(Ordering::Relaxed),
            solves: self.solves.load(Ordering::Relaxed),
            newton_iterations: self.newton_iterations.load(Ordering::Relaxed),
        }
    }
}

/// Recent profile evaluations kept per side by
/// [`KecWheelset::profile_points_cached`] (two wheelsets sharing one
/// `KecWheelset`, each evaluated by its constraint and its force element).
const POINT_CACHE_LEN: usize = 4;

/// The last [`POINT_CACHE_LEN`] `(s^k bits, point)` of each side, round
/// robin. Every entry is a real evaluation
/// (filled at construction with the centred position's), so a lookup needs
/// no validity test.
#[derive(Debug)]
struct PointCache {
    entries: [[(u64, ProfilePoint); POINT_CACHE_LEN]; 2],
    next: [usize; 2],
}

impl PointCache {
    fn new(left: &EquivalentProfile, right: &EquivalentProfile) -> Self {
        let entry = |p: &EquivalentProfile| {
            let s = p.s_centre();
            [(s.to_bits(), p.eval(s)); POINT_CACHE_LEN]
        };
        Self {
            entries: [entry(left), entry(right)],
            next: [0; 2],
        }
    }
}

/// A wheelset's KEC contact: left and right equivalent profiles, r0 and L.
#[derive(Debug)]
pub struct KecWheelset {
    left: EquivalentProfile,
    right: EquivalentProfile,
    r0: f64,
    lateral_datum: f64,
    counters: KecCounters,
    points: Mutex<PointCache>,
}

impl KecWheelset {
    /// Pairs a left and a right profile built from the same table.
    pub fn new(left: EquivalentProfile, right: EquivalentProfile) -> Result<Self, KecError> {
        if left.side() != Side::Left || right.side() != Side::Right {
            return Err(KecError::InvalidParameter {
                name: "profile sides",
                value: 0.0,
                expected: "a left and a right equivalent profile",
            });
        }
        let r0 = left.r0();
        let lateral_datum = left.lateral_datum();
        if right.r0() != r0 || right.lateral_datum() != lateral_datum {
            return Err(KecError::InvalidParameter {
                name: "right profile r0 / lateral datum",
                value: right.r0(),
                expected: "the same r0 and L as the left profile (build both from one table)",
            });
        }
        let points = Mutex::new(PointCache::new(&left, &right));
        Ok(Self {
            left,
            right,
            r0,
            lateral_datum,
            counters: KecCounters::default(),
            points,
        })
    }

    /// `(left.eval(s_left), right.eval(s_right))`, reusing a recent
    /// evaluation at the bit-identical `s^k` (the constraint evaluates the
    /// converged state, the force element's Eq. 11 split the same one), so
    /// the values are exactly the uncached ones. No allocation.
    pub fn profile_points_cached(&self, s_left: f64, s_right: f64) -> (ProfilePoint, ProfilePoint) {
        let mut cache = self.points.lock().unwrap_or_else(|e| e.into_inner());
        let mut get = |k: usize, s: f64, prof: &EquivalentProfile| {
            let bits = s.to_bits();
            if let Some((_, p)) = cache.entries[k].iter().find(|(b, _)| *b == bits) {
                return *p;
            }
            let p = prof.eval(s);
            let slot = cache.next[k];
            cache.entries[k][slot] = (bits, p);
            cache.next[k] = (slot + 1) % POINT_CACHE_LEN;
            p
        };
        let pl = get(0, s_left, &self.left);
        let pr = get(1, s_right, &self.right);
        (pl, pr)
    }

    /// Left equivalent profile.
    pub fn left(&self) -> &EquivalentProfile {
        &self.left
    }

    /// Right equivalent profile.
    pub fn right(&self) -> &EquivalentProfile {
        &self.right
    }

    /// The profile of one side.
    pub fn profile(&self, side: Side) -> &EquivalentProfile {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// Nominal rolling radius r0, m.
    pub fn r0(&self) -> f64 {
        self.r0
    }

    /// Lateral datum L, m.
    pub fn lateral_datum(&self) -> f64 {
        self.lateral_datum
    }

    /// Evaluation counters.
    pub fn counts(&self) -> KecCounts {
        self.counters.snapshot()
    }

    /// Residual of Eq. 8/9 into `out` (order C1..C4 of the module docs), m.
    /// No allocation.
    pub fn residual_in_place(
        &self,
        y: f64,
        x: &KecState,
        irr: &RailIrregularity,
        out: &mut [f64; 4],
    ) {
        let pl = self.left.eval(x.s_left);
        let pr = self.right.eval(x.s_right);
        self.residual_at_points_in_place(y, x, irr, &pl, &pr, out);
    }

    /// [`Self::residual_in_place`] with the profiles already evaluated at
    /// `x.s_left` (`pl`) and `x.s_right` (`pr`), e.g. from a caller's cache
    /// (paper Eq. 9). Counts as a residual evaluation. No allocation.
    pub fn residual_at_points_in_place(
        &self,
        y: f64,
        x: &KecState,
        irr: &RailIrregularity,
        pl: &ProfilePoint,
        pr: &ProfilePoint,
        out: &mut [f64; 4],
    ) {
        self.counters.residual_evals.fetch_add(1, Ordering::Relaxed);
        let (fl, fr) = (pl.f, pr.f);
        let (r0, l) = (self.r0, self.lateral_datum);
        out[0] = y + x.s_left + x.roll * (r0 + fl) - irr.y_left;
        out[1] = x.zbar + x.roll * (l + x.s_left) - fl - irr.z_left;
        out[2] = y + x.s_right + x.roll * (r0 + fr) - irr.y_right;
        out[3] = x.zbar + x.roll * (x.s_right - l) - fr - irr.z_right;
    }

    /// Allocating twin of [`Self::residual_in_place`].
    pub fn residual(&self, y: f64, x: &KecState, irr: &RailIrregularity) -> [f64; 4] {
        let mut out = [0.0; 4];
        self.residual_in_place(y, x, irr, &mut out);
        out
    }

    /// Jacobian of the residual with respect to (zbar, roll, s^lk, s^rk)
    /// (rows C1..C4) and its column with respect to y (all ones in C1, C3).
    /// No allocation.
    pub fn jacobian_in_place(&self, x: &KecState, out: &mut Matrix4<f64>) {
        let pl = self.left.eval(x.s_left);
        let pr = self.right.eval(x.s_right);
        self.jacobian_at_points_in_place(x, &pl, &pr, out);
    }

    /// [`Self::jacobian_in_place`] with the profiles already evaluated at
    /// `x.s_left` (`pl`) and `x.s_right` (`pr`). Counts as a Jacobian
    /// evaluation. No allocation.
    pub fn jacobian_at_points_in_place(
        &self,
        x: &KecState,
        pl: &ProfilePoint,
        pr: &ProfilePoint,
        out: &mut Matrix4<f64>,
    ) {
        self.counters.jacobian_evals.fetch_add(1, Ordering::Relaxed);
        let (r0, l) = (self.r0, self.lateral_datum);
        *out = Matrix4::new(
            0.0,
            r0 + pl.f,
            1.0 + x.roll * pl.df,
            0.0,
            1.0,
            l + x.s_left,
            x.roll - pl.df,
            0.0,
            0.0,
            r0 + pr.f,
            0.0,
            1.0 + x.roll * pr.df,
            1.0,
            x.s_right - l,
            0.0,
            x.roll - pr.df,
        );
    }

    /// Quadratic-velocity terms of the second time derivative of the
    /// residual (everything but the `J qdd` part), so that the acceleration
    /// constraint reads `J_dep xdd + J_y ydd = -out` (engine's gamma = -out,
    /// plus irregularity accelerations). Rates: `yd` unused (C is linear in
    /// y), `xd` the dependent rates (m/s, rad/s). No allocation.
    pub fn quadratic_velocity_terms_in_place(
        &self,
        x: &KecState,
        xd: &KecState,
        out: &mut [f64; 4],
    ) {
        let pl = self.left.eval(x.s_left);
        let pr = self.right.eval(x.s_right);
        self.quadratic_velocity_terms_at_points_in_place(x, xd, &pl, &pr, out);
    }

    /// [`Self::quadratic_velocity_terms_in_place`] with the profiles already
    /// evaluated at `x.s_left` (`pl`) and `x.s_right` (`pr`). No allocation.
    pub fn quadratic_velocity_terms_at_points_in_place(
        &self,
        x: &KecState,
        xd: &KecState,
        pl: &ProfilePoint,
        pr: &ProfilePoint,
        out: &mut [f64; 4],
    ) {
        let (phd, sld, srd) = (xd.roll, xd.s_left, xd.s_right);
        out[0] = 2.0 * phd * pl.df * sld + x.roll * pl.ddf * sld * sld;
        out[1] = 2.0 * phd * sld - pl.ddf * sld * sld;
        out[2] = 2.0 * phd * pr.df * srd + x.roll * pr.ddf * srd * srd;
        out[3] = 2.0 * phd * srd - pr.ddf * srd * srd;
    }

    /// A starting guess for y on an ideal track: the tabulated s^k at y.
    pub fn initial_guess(&self, y: f64) -> KecState {
        // s^k ~ -y is exact to O(roll r0); Newton does the rest.
        KecState {
            zbar: self.left.eval(-y).f,
            roll: 0.0,
            s_left: -y,
            s_right: -y,
        }
    }

    /// Solves Eq. 9 for the dependent coordinates at lateral displacement
    /// `y`, starting from (and overwriting) `x` (warm start). No allocation.
    pub fn solve_in_place(
        &self,
        y: f64,
        irr: &RailIrregularity,
        x: &mut KecState,
        opts: &NewtonOptions,
    ) -> Result<NewtonInfo, KecError> {
        self.counters.solves.fetch_add(1, Ordering::Relaxed);
        let mut r = [0.0; 4];
        let mut jac = Matrix4::zeros();
        let mut v = x.to_vec();
        self.residual_in_place(y, x, irr, &mut r);
        let mut res = r.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let mut it = 0;
        while res > opts.tolerance && it < opts.max_iterations {
            self.jacobian_in_place(x, &mut jac);
            let lu = jac.lu();
            let dx = lu.solve(&Vector4::from(r)).ok_or(KecError::Singular {
                what: "KEC Jacobian (Eq. 9)",
                det: jac.determinant(),
            })?;
            // Backtracking on the residual max-norm: a full step across a
            // (rounded or unrounded) kink of f^k may overshoot.
            let mut alpha = 1.0;
            let mut new_res = f64::INFINITY;
            for _ in 0..12 {
                let trial = v - dx * alpha;
                *x = KecState::from_vec(&trial);
                self.residual_in_place(y, x, irr, &mut r);
                new_res = r.iter().fold(0.0f64, |m, e| m.max(e.abs()));
                if new_res.is_finite() && new_res < res {
                    v = trial;
                    break;
                }
                alpha *= 0.5;
            }
            it += 1;
            if new_res.is_nan() || new_res >= res {
                // No decrease even for tiny steps: give up.
                *x = KecState::from_vec(&v);
                break;
            }
            res = new_res;
        }
        self.counters
            .newton_iterations
            .fetch_add(it as u64, Ordering::Relaxed);
        if res.is_nan() || res > opts.tolerance {
            return Err(KecError::NewtonNotConverged {
                y_m: y,
                iterations: it,
                residual_m: res,
            });
        }
        for (side, s) in [(Side::Left, x.s_left), (Side::Right, x.s_right)] {
            let (lo, hi) = self.profile(side).s_range();
            if s < lo || s > hi {
                return Err(KecError::OutOfProfile {
                    side,
                    s_m: s,
                    min_m: lo,
                    max_m: hi,
                });
            }
        }
        Ok(NewtonInfo {
            iterations: it,
            residual: res,
        })
    }

    /// Derivatives of the dependent coordinates with respect to y along the
    /// constraint manifold, d(zbar, roll, s^lk, s^rk)/dy = -J^-1 dC/dy.
    /// For the allowed motion, `zbar_dot = dzbar/dy * y_dot`.
    pub fn tangent(&self, x: &KecState) -> Result<KecState, KecError> {
        let mut jac = Matrix4::zeros();
        self.jacobian_in_place(x, &mut jac);
        let d = jac
            .lu()
            .solve(&Vector4::new(-1.0, 0.0, -1.0, 0.0))
            .ok_or(KecError::Singular {
                what: "KEC Jacobian (Eq. 9)",
                det: jac.determinant(),
            })?;
        Ok(KecState::from_vec(&d))
    }
}
