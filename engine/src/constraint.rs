//! Constraints `C(q, t) = 0` with coordinate partitioning (paper Eq. 13).
//!
//! A constraint works on a *local* coordinate vector: the six coordinates of
//! each of its bodies (in the order of [`Constraint::bodies`]) followed by its
//! own extra coordinates (non-generalised coordinates without inertia, such
//! as the KEC surface parameters `s^lk`, `s^rk`). It states which local
//! coordinates it makes dependent ([`Constraint::dependent`], one per
//! equation). Bodies linked by constraints form a *cluster*; the system
//! solves each cluster's dependent coordinates, velocities, accelerations and
//! Lagrange multipliers on its own, so the cost stays linear in the number of
//! clusters.
//!
//! Velocity level: `C_q qdot + C_t = 0`. Acceleration level: `C_q qddot =
//! gamma` with `gamma = -(C_q qdot)_q qdot - 2 C_qt qdot - C_tt`.

use wheel_rail::track::Track;

use crate::body::{BodyHandle, Coord};

/// Index of a constraint in its [`crate::System`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ConstraintHandle(pub usize);

/// A coordinate in a constraint's local vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocalCoord {
    /// Coordinate `coord` of the constraint's `slot`-th body.
    Body {
        /// Position in [`Constraint::bodies`].
        slot: usize,
        /// Which coordinate.
        coord: Coord,
    },
    /// The constraint's `k`-th extra coordinate.
    Extra(usize),
}

impl LocalCoord {
    /// Index in the constraint's local vector, given its number of bodies.
    pub fn index(self, n_bodies: usize) -> usize {
        match self {
            LocalCoord::Body { slot, coord } => 6 * slot + coord.index(),
            LocalCoord::Extra(k) => 6 * n_bodies + k,
        }
    }
}

/// What a constraint reads at one evaluation (local vectors).
pub struct ConstraintContext<'a> {
    /// Time, s.
    pub t: f64,
    /// Local coordinates: 6 per body (order of [`Constraint::bodies`]), then extras.
    pub q: &'a [f64],
    /// Local velocities, same layout.
    pub qdot: &'a [f64],
    /// The track (for irregularities at the bodies' `s`).
    pub track: &'a Track,
}

/// Scratch buffers for [`finite_difference_gamma`] (owned by the system,
/// sized at build time).
#[derive(Debug, Clone, Default)]
pub struct ConstraintScratch {
    q: Vec<f64>,
    jac: Vec<f64>,
    ct: Vec<f64>,
    acc: Vec<f64>,
}

impl ConstraintScratch {
    /// Buffers for `m` equations on `n` local coordinates.
    pub fn new(m: usize, n: usize) -> Self {
        Self {
            q: vec![0.0; n],
            jac: vec![0.0; m * n],
            ct: vec![0.0; m],
            acc: vec![0.0; m],
        }
    }
}

/// A holonomic (possibly rheonomic) constraint. Implementations must not
/// allocate in the `_in_place` methods.
pub trait Constraint: Send {
    /// Name for outputs and errors.
    fn name(&self) -> &str;
    /// The bodies whose coordinates enter the constraint.
    fn bodies(&self) -> &[BodyHandle];
    /// Number of scalar equations `m`.
    fn num_equations(&self) -> usize;
    /// Number of extra (non-generalised, inertia-free) coordinates it owns.
    fn num_extras(&self) -> usize {
        0
    }
    /// Initial values of its extra coordinates (a first Newton guess).
    fn initial_extras(&self, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// Names and units of the extra coordinates (for outputs).
    fn extra_names(&self) -> Vec<(String, String)> {
        (0..self.num_extras())
            .map(|k| (format!("extra{k}"), String::new()))
            .collect()
    }
    /// The coordinates it makes dependent, one per *active* equation (all
    /// equations unless some [`Constraint::unilateral_rows`] are released).
    /// Every extra must be among them.
    fn dependent(&self) -> &[LocalCoord];
    /// Equations that are unilateral contacts (paper Sect. 2: constraints
    /// that are deleted when their reaction pulls and added back when the
    /// bodies touch again). Convention for such a row `i`: `C_i > 0` when
    /// the surfaces are apart, and the reaction `-lambda_i dC_i/dq` pushes
    /// them apart (compressive) when `lambda_i < 0`. Default: none.
    fn unilateral_rows(&self) -> &[usize] {
        &[]
    }
    /// Whether equation `row` is active (default: always). A released
    /// unilateral row is still evaluated by the residual (its value is the
    /// gap) but has no multiplier and makes no coordinate dependent.
    fn is_row_active(&self, row: usize) -> bool {
        let _ = row;
        true
    }
    /// Releases (`false`) or re-attaches (`true`) the unilateral equation
    /// `row`; afterwards [`Constraint::dependent`] lists one coordinate per
    /// active equation. Called by the engine only, at events
    /// ([`crate::System::switch_unilateral`]). Default: ignored (no
    /// unilateral rows).
    fn set_row_active(&mut self, row: usize, active: bool) {
        let _ = (row, active);
    }
    /// The release and landing law of the unilateral equation `row`.
    fn unilateral_law(&self, row: usize) -> UnilateralLaw {
        let _ = row;
        UnilateralLaw::default()
    }
    /// Residual `C(q, t)` (`m` values).
    fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]);
    /// Jacobian `C_q` with respect to the local coordinates: `m x n_local`,
    /// column-major (`jac[i + j * m]`), fully overwritten.
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]);
    /// Whether the Jacobian is the unit row of its single dependent coordinate
    /// (`C = q_d - f(t)`, e.g. the driving constraint `s = s0 + V t`): the
    /// engine then eliminates that row from its cluster factorisation instead
    /// of carrying it through the dense LU (same solution). Default `false`;
    /// `true` requires exactly one equation and one dependent coordinate.
    fn has_unit_jacobian_row(&self) -> bool {
        false
    }
    /// Partial time derivative `C_t` (`m` values); zero by default.
    fn time_derivative_in_place(&mut self, ctx: &ConstraintContext, ct: &mut [f64]) {
        let _ = ctx;
        ct.fill(0.0);
    }
    /// Acceleration right side `gamma` (`m` values, see the module docs).
    /// Defaults to [`finite_difference_gamma`]; override with an analytic form
    /// where cheap.
    fn gamma_in_place(
        &mut self,
        ctx: &ConstraintContext,
        scratch: &mut ConstraintScratch,
        gamma: &mut [f64],
    ) {
        finite_difference_gamma(self, ctx, scratch, gamma);
    }
}

/// How a unilateral constraint row ([`Constraint::unilateral_rows`]) is
/// released and re-attached (paper Sect. 2: monitor the multipliers for
/// pulling forces; at a new contact, an impulse-momentum balance with a
/// coefficient of restitution).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnilateralLaw {
    /// Tension `lambda_i` (the row's dual units, N for a gap in m) above which
    /// the row is released (default 0). A positive value is a hysteresis: a
    /// freshly landed row is not released again by round-off.
    pub release_tension: f64,
    /// Newton's coefficient of restitution at landing, 0..1 (default 0: a
    /// plastic landing, the row stays attached).
    pub restitution: f64,
    /// Separation speed after the landing impulse below which the landing is
    /// plastic whatever the restitution, m/s (default 0.01; ends a bouncing
    /// sequence in a finite number of events).
    pub min_rebound_speed: f64,
}

impl Default for UnilateralLaw {
    fn default() -> Self {
        Self {
            release_tension: 0.0,
            restitution: 0.0,
            min_rebound_speed: 0.01,
        }
    }
}

/// `gamma = -d/dt (C_q qdot + C_t)` along `(q + h qdot, t + h)` with `qdot`
/// frozen, by a central difference (step `h = 1e-5 s`; truncation `O(h^2)`,
/// round-off about `1e-11` relative).
pub fn finite_difference_gamma<C: Constraint + ?Sized>(
    c: &mut C,
    ctx: &ConstraintContext,
    scratch: &mut ConstraintScratch,
    gamma: &mut [f64],
) {
    let m = c.num_equations();
    let n = ctx.q.len();
    let h = 1e-5;
    gamma[..m].fill(0.0);
    for (sign, w) in [(1.0, -1.0 / (2.0 * h)), (-1.0, 1.0 / (2.0 * h))] {
        for j in 0..n {
            scratch.q[j] = ctx.q[j] + sign * h * ctx.qdot[j];
        }
        let pctx = ConstraintContext {
            t: ctx.t + sign * h,
            q: &scratch.q,
            qdot: ctx.qdot,
            track: ctx.track,
        };
        c.jacobian_in_place(&pctx, &mut scratch.jac);
        c.time_derivative_in_place(&pctx, &mut scratch.ct);
        for i in 0..m {
            let mut s = scratch.ct[i];
            for j in 0..n {
                s += scratch.jac[i + j * m] * ctx.qdot[j];
            }
            scratch.acc[i] = s;
        }
        for i in 0..m {
            gamma[i] += w * scratch.acc[i];
        }
    }
}

/// A prescribed coordinate `q_c = value + rate * t` of one body: with
/// [`Coord::S`] it is the paper's driving constraint `s = s0 + V t`; with any
/// other coordinate a lock. Its multiplier is the generalised force needed
/// (with the sign of Eq. 13: the reaction on the coordinate is `-lambda`).
#[derive(Debug, Clone)]
pub struct PrescribedCoordinate {
    name: String,
    bodies: [BodyHandle; 1],
    dep: [LocalCoord; 1],
    /// Value at `t = 0` (m or rad).
    pub value: f64,
    /// Rate (m/s or rad/s).
    pub rate: f64,
}

impl PrescribedCoordinate {
    /// `coord` of `body` follows `value + rate * t`.
    pub fn new(
        name: impl Into<String>,
        body: BodyHandle,
        coord: Coord,
        value: f64,
        rate: f64,
    ) -> Self {
        Self {
            name: name.into(),
            bodies: [body],
            dep: [LocalCoord::Body { slot: 0, coord }],
            value,
            rate,
        }
    }
    /// The driving constraint `s = s0 + V t` (m, m/s).
    pub fn driving(body: BodyHandle, s0: f64, speed: f64) -> Self {
        Self::new("driving", body, Coord::S, s0, speed)
    }
    /// Locks `coord` of `body` at `value`.
    pub fn lock(name: impl Into<String>, body: BodyHandle, coord: Coord, value: f64) -> Self {
        Self::new(name, body, coord, value, 0.0)
    }
    fn index(&self) -> usize {
        self.dep[0].index(1)
    }
}

impl Constraint for PrescribedCoordinate {
    fn name(&self) -> &str {
        &self.name
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn num_equations(&self) -> usize {
        1
    }
    fn dependent(&self) -> &[LocalCoord] {
        &self.dep
    }
    fn has_unit_jacobian_row(&self) -> bool {
        true
    }
    fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]) {
        c[0] = ctx.q[self.index()] - self.value - self.rate * ctx.t;
    }
    fn jacobian_in_place(&mut self, _ctx: &ConstraintContext, jac: &mut [f64]) {
        jac[..6].fill(0.0);
        jac[self.index()] = 1.0;
    }
    fn time_derivative_in_place(&mut self, _ctx: &ConstraintContext, ct: &mut [f64]) {
        ct[0] = -self.rate;
    }
    fn gamma_in_place(
        &mut self,
        _ctx: &ConstraintContext,
        _s: &mut ConstraintScratch,
        gamma: &mut [f64],
    ) {
        gamma[0] = 0.0;
    }
}
