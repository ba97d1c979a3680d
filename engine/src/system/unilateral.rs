//! Unilateral constraint rows: release when the reaction pulls, landing with
//! an impulse-momentum balance when the gap closes (paper Sect. 2).
//!
//! A row `i` of a constraint listed in [`Constraint::unilateral_rows`](crate::Constraint::unilateral_rows)
//! follows the convention `C_i > 0` apart, `lambda_i < 0` compressive.
//! Between events the system is an ordinary constrained system with the
//! active rows only; the simulation driver watches [`System`]'s switch
//! indicator after every accepted step, locates a sign change on the dense
//! output and calls [`System::switch_unilateral`] there, which changes the
//! state layout (a released row frees one coordinate), so the driver
//! restarts the integrator with the new dimension.
//!
//! * **Release** when `lambda_i > release_tension`: the row is deactivated;
//!   positions and velocities are continuous (the freed coordinate keeps the
//!   value and rate it had as a dependent one).
//! * **Landing** when the gap `C_i < -GAP_TOLERANCE`: the row is activated,
//!   the dependent coordinates are projected onto `C = 0` (Newton), and the
//!   velocities jump by the generalised impulse-momentum balance of the
//!   cluster (Glocker and Pfeiffer; paper Sect. 2, ref. \[24\]),
//!
//!   ```text
//!   [ M   C_q^T ] [ qdot+ ]   [ M qdot-             ]
//!   [ C_q   0   ] [ Pi    ] = [ -C_t + target      ]
//!   ```
//!
//!   with `target_i = -e (C_q qdot- + C_t)_i` for the landing row (Newton's
//!   restitution `e`, [`UnilateralLaw::restitution`]) and 0 for every other
//!   active row (they stay satisfied at velocity level). With `e = 0` the
//!   landing is plastic and the row stays attached; with a rebound faster
//!   than [`UnilateralLaw::min_rebound_speed`] it is released again at once.
//!   `M` is the bodies' projected Newton-Euler mass matrix (zero on the
//!   inertia-free extras, which the constraint rows determine).

use integrators::OdeProblem;
use nalgebra::Vector6;

use integrators::linalg::{lu_factor_in_place, lu_solve_in_place};

use super::System;
use super::partitioned::ConstraintEval;
use crate::body::body_coords;
use crate::constraint::{ConstraintHandle, UnilateralLaw};
use crate::error::EngineError;

/// Penetration of a released row's gap beyond which it counts as landed, m
/// (or the row's unit). Far below any physical scale, and far above the
/// Newton tolerance the other rows are solved to, so a row released at
/// `C_i = 0` is not taken for a landing by round-off.
pub const GAP_TOLERANCE: f64 = 1e-9;

/// Bookkeeping of one unilateral row.
#[derive(Debug, Clone)]
pub(crate) struct UnilateralRow {
    /// Constraint index.
    pub(crate) constraint: usize,
    /// Row in the constraint.
    pub(crate) row: usize,
    /// Index of its multiplier in the system's multiplier vector.
    pub(crate) multiplier: usize,
    /// Largest gap since the last release (at accepted steps), m.
    pub(crate) peak_gap: f64,
    /// Time of the last release, s (NaN while attached from the start).
    pub(crate) released_at: f64,
}

/// Whether a unilateral event released or re-attached a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnilateralEventKind {
    /// The reaction pulled: the row was released (lift-off).
    Release,
    /// The gap closed: impact, and the row re-attached unless it rebounded.
    Landing,
}

/// One release or landing of a unilateral constraint row.
#[derive(Debug, Clone, PartialEq)]
pub struct UnilateralEvent {
    /// Time, s.
    pub time: f64,
    /// The constraint.
    pub constraint: ConstraintHandle,
    /// Its name.
    pub constraint_name: String,
    /// The row (equation index in the constraint).
    pub row: usize,
    /// Release or landing.
    pub kind: UnilateralEventKind,
    /// Coordinates `[s, y, z, roll, pitch, yaw]` of the constraint's first
    /// body at the event (after the landing projection), SI.
    pub body_q: [f64; 6],
    /// Release: the row's multiplier (tension, N for a gap in m). Landing: 0.
    pub tension: f64,
    /// Landing: the gap's rate before the impulse (negative: approaching),
    /// m/s. Release: the rate at release (0 up to round-off).
    pub approach_speed: f64,
    /// Landing: the gap's rate after the impulse (0 for a plastic landing),
    /// m/s. Release: 0.
    pub rebound_speed: f64,
    /// Landing: the largest gap since the previous release of the row,
    /// sampled at accepted steps (the peak lift height), m. Release: 0.
    pub peak_gap: f64,
    /// Landing: the flight time since the previous release, s. Release: 0.
    pub flight_time: f64,
    /// Whether the row is attached after the event.
    pub attached: bool,
}

impl System {
    /// Whether any constraint has unilateral rows.
    pub fn has_unilateral(&self) -> bool {
        !self.unilateral.is_empty()
    }

    /// The releases and landings so far, in time order.
    pub fn unilateral_events(&self) -> &[UnilateralEvent] {
        &self.events
    }

    /// Whether equation `row` of constraint `c` is active.
    pub fn is_row_active(&self, c: ConstraintHandle, row: usize) -> bool {
        self.row_active[self.reaction_offsets[c.0] + row]
    }

    /// The current gap of a unilateral row (its residual at the last
    /// evaluated coordinates; 0 up to the Newton tolerance while attached).
    pub fn unilateral_gap(&mut self, c: ConstraintHandle, row: usize) -> f64 {
        self.constraint_residual_now(c.0);
        self.slots[c.0].c[row]
    }

    /// Largest gap since the row's last release (at accepted steps), m.
    pub fn unilateral_peak_gap(&self, c: ConstraintHandle, row: usize) -> f64 {
        self.unilateral
            .iter()
            .find(|u| u.constraint == c.0 && u.row == row)
            .map_or(0.0, |u| u.peak_gap)
    }

    /// Evaluates constraint `ci`'s full residual (active or not) at the
    /// current coordinates into its slot.
    fn constraint_residual_now(&mut self, ci: usize) {
        self.evaluate_constraint(ci, self.last_t, ConstraintEval::Residual, false);
    }

    /// The switch indicator of unilateral row `u` at the last evaluation:
    /// positive when it must switch (an active row pulls beyond its release
    /// tension, N; a released row's gap is below `-GAP_TOLERANCE`, m).
    fn switch_indicator(&mut self, u: usize) -> f64 {
        let r = &self.unilateral[u];
        let (ci, row, mult) = (r.constraint, r.row, r.multiplier);
        if self.row_active[mult] {
            self.lambda[mult] - self.constraints[ci].unilateral_law(row).release_tension
        } else {
            self.constraint_residual_now(ci);
            -self.slots[ci].c[row] - GAP_TOLERANCE
        }
    }

    /// The unilateral row that must switch at the last evaluated state (the
    /// largest positive indicator), if any. Used by the driver after every
    /// accepted step and while locating an event.
    pub fn pending_unilateral(&mut self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for u in 0..self.unilateral.len() {
            let v = self.switch_indicator(u);
            if v > 0.0 && best.is_none_or(|(_, b)| v > b) {
                best = Some((u, v));
            }
        }
        best.map(|(u, _)| u)
    }

    /// After an accepted step without a switch: updates the peak gap of
    /// every released row.
    pub(crate) fn track_unilateral_gaps(&mut self) {
        for u in 0..self.unilateral.len() {
            let (ci, row, mult) = {
                let r = &self.unilateral[u];
                (r.constraint, r.row, r.multiplier)
            };
            if !self.row_active[mult] {
                self.constraint_residual_now(ci);
                let g = self.slots[ci].c[row];
                let r = &mut self.unilateral[u];
                r.peak_gap = r.peak_gap.max(g);
            }
        }
    }

    /// Switches unilateral row `u` (an index from
    /// [`Self::pending_unilateral`]) at time `t` with the state `x` (in the
    /// current layout): a release or a landing (module docs). Returns the
    /// state in the new layout; the accepted step is `(t, new state)`. The
    /// integrator must be restarted with the new dimension ([`Self::dim`]).
    pub fn switch_unilateral(
        &mut self,
        t: f64,
        x: &[f64],
        u: usize,
    ) -> Result<Vec<f64>, EngineError> {
        self.evaluate_for_output(t, x)?;
        let mult = self.unilateral[u].multiplier;
        if self.row_active[mult] {
            self.release(t, u)
        } else {
            self.land(t, u)
        }
    }

    /// An event of `kind` on row `row` of constraint `ci` at `t` with the
    /// constraint's first body's current coordinates, every measured value
    /// 0 and the row attached (the caller sets what it measured).
    fn event_at(
        &self,
        t: f64,
        ci: usize,
        row: usize,
        kind: UnilateralEventKind,
    ) -> UnilateralEvent {
        let b = self.constraints[ci].bodies()[0].0;
        UnilateralEvent {
            time: t,
            constraint: ConstraintHandle(ci),
            constraint_name: self.constraints[ci].name().to_string(),
            row,
            kind,
            body_q: std::array::from_fn(|i| self.q[6 * b + i]),
            tension: 0.0,
            approach_speed: 0.0,
            rebound_speed: 0.0,
            peak_gap: 0.0,
            flight_time: 0.0,
            attached: true,
        }
    }

    /// Releases unilateral row `u` at `t`: deactivates it, rebuilds the
    /// layout and starts its flight (peak gap 0, release time `t`).
    fn deactivate_row(&mut self, t: f64, u: usize) -> Result<(), EngineError> {
        let (ci, row) = (self.unilateral[u].constraint, self.unilateral[u].row);
        self.constraints[ci].set_row_active(row, false);
        self.layout()?;
        self.unilateral[u].peak_gap = 0.0;
        self.unilateral[u].released_at = t;
        Ok(())
    }

    /// Rate of constraint `ci`'s row `row`, `(C_q qdot + C_t)_row`, at the
    /// current coordinates and velocities.
    fn row_rate(&mut self, ci: usize, row: usize) -> f64 {
        self.evaluate_constraint(
            ci,
            self.last_t,
            ConstraintEval::Jacobian { with_ct: true },
            false,
        );
        let s = &self.slots[ci];
        let m = s.m;
        let mut v = s.ct[row];
        for (j, qd) in s.qd.iter().enumerate() {
            v += s.jac[row + j * m] * qd;
        }
        v
    }

    /// The state vector of the current coordinates in the current layout,
    /// made the accepted step.
    fn restart_state(&mut self, t: f64) -> Result<Vec<f64>, EngineError> {
        let mut x = vec![0.0; self.dim()];
        self.state_from_coordinates_in_place(&mut x);
        self.accept_state(t, &x)?;
        self.state_from_coordinates_in_place(&mut x);
        Ok(x)
    }

    fn release(&mut self, t: f64, u: usize) -> Result<Vec<f64>, EngineError> {
        let (ci, row, mult) = {
            let r = &self.unilateral[u];
            (r.constraint, r.row, r.multiplier)
        };
        let tension = self.lambda[mult];
        let rate = self.row_rate(ci, row);
        self.deactivate_row(t, u)?;
        let x = self.restart_state(t)?;
        let event = UnilateralEvent {
            tension,
            approach_speed: rate,
            attached: false,
            ..self.event_at(t, ci, row, UnilateralEventKind::Release)
        };
        self.events.push(event);
        Ok(x)
    }

    fn land(&mut self, t: f64, u: usize) -> Result<Vec<f64>, EngineError> {
        let (ci, row, mult) = {
            let r = &self.unilateral[u];
            (r.constraint, r.row, r.multiplier)
        };
        let law: UnilateralLaw = self.constraints[ci].unilateral_law(row);
        let approach = self.row_rate(ci, row);
        self.constraints[ci].set_row_active(row, true);
        self.layout()?;
        let k = self
            .clusters
            .iter()
            .position(|cl| cl.cons.contains(&ci))
            .expect("every constraint is in a cluster");
        // Project the positions onto C = 0 (moves the dependent coordinates).
        self.solve_positions(k, t, self.options.init_max_iter)?;
        // C_t of the active rows is in rhs[..m] after solve_positions.
        let cl = &self.clusters[k];
        let (n, m) = (cl.n, cl.m);
        let na = n + m;
        let mut aug = vec![0.0; na * na];
        let mut sol = vec![0.0; na];
        for (p, &b) in cl.bodies.iter().enumerate() {
            let mm = &self.gen_mass[b];
            let qd = Vector6::from_column_slice(&self.qd[body_coords(b)]);
            let mq = mm * qd;
            for j in 0..6 {
                for i in 0..6 {
                    aug[6 * p + i + (6 * p + j) * na] = mm[(i, j)];
                }
                sol[6 * p + j] = mq[j];
            }
        }
        for j in 0..n {
            for i in 0..m {
                let v = cl.cq[i + j * m];
                aug[n + i + j * na] = v;
                aug[j + (n + i) * na] = v;
            }
        }
        for i in 0..m {
            sol[n + i] = -cl.rhs[i];
        }
        let s = &self.slots[ci];
        let eq = s.eq_offset
            + s.rows
                .iter()
                .position(|&r| r == row)
                .expect("the landing row is active");
        let bounce = law.restitution * (-approach).max(0.0);
        let rebound = bounce >= law.min_rebound_speed && bounce > 0.0;
        if rebound {
            sol[n + eq] += bounce;
        }
        let mut piv = vec![0; na];
        if lu_factor_in_place(&mut aug, na, &mut piv).is_err() {
            return Err(EngineError::Singular {
                time: t,
                constraint: self.constraints[ci].name().to_string(),
                what: "impact (mass-constraint) matrix at a landing".into(),
            });
        }
        lu_solve_in_place(&aug, na, &piv, &mut sol);
        for i in 0..n {
            let g = self.clusters[k].coords[i];
            self.qd[g] = sol[i];
        }
        let (peak, since) = {
            let r = &self.unilateral[u];
            (r.peak_gap, r.released_at)
        };
        if rebound {
            self.deactivate_row(t, u)?;
        }
        let after = self.row_rate(ci, row);
        let x = self.restart_state(t)?;
        let event = UnilateralEvent {
            approach_speed: approach,
            rebound_speed: after,
            peak_gap: peak,
            flight_time: if since.is_nan() { 0.0 } else { t - since },
            attached: !rebound,
            ..self.event_at(t, ci, row, UnilateralEventKind::Landing)
        };
        self.events.push(event);
        // A plastic landing whose reaction already pulls separates at once
        // (zero relative velocity, positive relative acceleration).
        if !rebound && self.lambda[mult] > law.release_tension {
            return self.release(t, u);
        }
        Ok(x)
    }
}
