//! Constraint solution per cluster: gathering a constraint's coordinates,
//! residuals, Jacobians (and `C_t`) and `gamma` into the cluster's buffers,
//! the simplified Newton on the dependent coordinates, the dependent
//! velocities from `C_q qdot + C_t = 0`, and the index-1 form's projection.

use super::{EngineError, System};
use crate::constraint::ConstraintContext;

/// What [`System::evaluate_constraint`] computes into a constraint's slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ConstraintEval {
    /// The residual `C` (into the slot's `c`).
    Residual,
    /// The Jacobian `C_q` (into `jac`), and `C_t` (into `ct`) with `with_ct`.
    Jacobian {
        /// Whether `C_t` is evaluated too.
        with_ct: bool,
    },
    /// `gamma` of `C_q qddot = gamma` (into `gamma`).
    Gamma,
}

impl System {
    pub(super) fn gather_constraint(&mut self, ci: usize) {
        let s = &mut self.slots[ci];
        gather(&mut s.q, &mut s.qd, &s.global, &self.q, &self.qd);
    }

    /// Gathers constraint `ci`'s coordinates and velocities into its slot
    /// (unless `gathered`: the slot already holds the current ones) and
    /// evaluates `what` there at time `t` (all its rows, active or not).
    /// Inlined: `what` is a constant at every call, so each caller keeps
    /// only its own branch.
    #[inline(always)]
    pub(super) fn evaluate_constraint(
        &mut self,
        ci: usize,
        t: f64,
        what: ConstraintEval,
        gathered: bool,
    ) {
        if !gathered {
            self.gather_constraint(ci);
        }
        let s = &mut self.slots[ci];
        let ctx = ConstraintContext {
            t,
            q: &s.q,
            qdot: &s.qd,
            track: &self.track,
        };
        let con = &mut self.constraints[ci];
        match what {
            ConstraintEval::Residual => con.residual_in_place(&ctx, &mut s.c),
            ConstraintEval::Jacobian { with_ct } => {
                con.jacobian_in_place(&ctx, &mut s.jac);
                if with_ct {
                    con.time_derivative_in_place(&ctx, &mut s.ct);
                }
            }
            ConstraintEval::Gamma => con.gamma_in_place(&ctx, &mut s.scratch, &mut s.gamma),
        }
    }

    /// Evaluates residuals of cluster `k` into `cluster.c`; returns the max-norm and the worst constraint.
    pub(super) fn cluster_residual(&mut self, k: usize, t: f64) -> (f64, usize) {
        let mut worst = (0.0f64, usize::MAX);
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.evaluate_constraint(ci, t, ConstraintEval::Residual, false);
            let s = &self.slots[ci];
            let cl = &mut self.clusters[k];
            let c = &mut cl.c[s.eq_offset..s.eq_offset + s.rows.len()];
            get_at(c, &s.c, &s.rows);
            for &v in c.iter() {
                // NaN-propagating max.
                if v.is_nan() || v.abs() > worst.0 {
                    worst = (v.abs(), ci);
                }
            }
        }
        if self.counting {
            self.stats.constraint_evaluations += self.clusters[k].cons.len() as u64;
        }
        worst
    }

    /// Assembles `C_q` (and optionally `C_t`) of cluster `k` and factors
    /// `C_qD`; called right after [`Self::cluster_residual`] at the same
    /// state, whose gathered coordinates and velocities it reuses.
    pub(super) fn cluster_jacobian(
        &mut self,
        k: usize,
        t: f64,
        with_ct: bool,
    ) -> Result<(), EngineError> {
        self.assemble_jacobian(k, t, with_ct, true);
        if self.clusters[k].factor_dependent().is_err() {
            let cl = &self.clusters[k];
            let name = self.constraints[cl.cons[0]].name().to_string();
            return Err(EngineError::Singular {
                time: t,
                constraint: name,
                what: "constraint Jacobian w.r.t. the dependent coordinates".into(),
            });
        }
        Ok(())
    }

    /// Newton on the dependent coordinates of cluster `k`; leaves `C_qD`
    /// factored at the solution.
    pub(super) fn solve_positions(
        &mut self,
        k: usize,
        t: f64,
        max_iter: usize,
    ) -> Result<(), EngineError> {
        if self.clusters[k].m == 0 {
            return Ok(());
        }
        let tol = self.options.newton_tol;
        let mut it = 0;
        // Simplified Newton: start with the factorisation left by the previous
        // evaluation (at a nearby state); refresh it when the contraction is poor.
        let mut fresh = !self.clusters[k].lu_valid;
        let mut prev = f64::INFINITY;
        loop {
            let (rn, worst) = self.cluster_residual(k, t);
            if rn <= tol {
                break;
            }
            if it >= max_iter || !rn.is_finite() {
                if self.counting {
                    self.stats.newton_failures += 1;
                }
                self.clusters[k].lu_valid = false;
                return Err(EngineError::ConstraintNewton {
                    time: t,
                    constraint: self.constraints[worst.min(self.constraints.len() - 1)]
                        .name()
                        .to_string(),
                    residual: rn,
                    iterations: it,
                });
            }
            if fresh || rn > 0.25 * prev {
                self.cluster_jacobian(k, t, false)?;
                fresh = false;
            }
            prev = rn;
            let cl = &mut self.clusters[k];
            let m = cl.m;
            for i in 0..m {
                cl.rhs[i] = -cl.c[i];
            }
            cl.solve_dependent();
            add_at(&mut self.q, &cl.dep_global, &cl.rhs[..m]);
            it += 1;
            if self.counting {
                self.stats.newton_iterations += 1;
            }
        }
        let r = self.cluster_jacobian(k, t, true);
        self.clusters[k].lu_valid = r.is_ok();
        r
    }

    /// Dependent velocities of cluster `k` from `C_q qdot + C_t = 0` (after
    /// [`Self::solve_positions`], which leaves `C_t` in `rhs`).
    pub(super) fn solve_velocities(&mut self, k: usize, _t: f64) {
        let cl = &mut self.clusters[k];
        let m = cl.m;
        if m == 0 {
            return;
        }
        cl.dependent_velocities(&self.qd);
        set_at(&mut self.qd, &cl.dep_global, &cl.rhs[..m]);
    }

    /// `gamma` of cluster `k` into its `gamma`, after its Jacobian at the
    /// same coordinates (the constraints' slots hold them: only the
    /// velocities, solved since, are gathered again).
    pub(super) fn cluster_gamma(&mut self, k: usize, t: f64) {
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            let s = &mut self.slots[ci];
            get_at(&mut s.qd, &self.qd, &s.global);
            self.evaluate_constraint(ci, t, ConstraintEval::Gamma, true);
            let s = &self.slots[ci];
            let cl = &mut self.clusters[k];
            let g = &mut cl.gamma[s.eq_offset..s.eq_offset + s.rows.len()];
            get_at(g, &s.gamma, &s.rows);
        }
    }

    /// Assembles `C_q` of cluster `k` into its `cq` without factoring (the
    /// active rows of its constraints), and with `with_ct` `C_t` into its
    /// `rhs`; with `gathered` the constraints' slots already hold the
    /// current coordinates and velocities.
    pub(super) fn assemble_jacobian(&mut self, k: usize, t: f64, with_ct: bool, gathered: bool) {
        self.clusters[k].cq.fill(0.0);
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.evaluate_constraint(ci, t, ConstraintEval::Jacobian { with_ct }, gathered);
            let s = &self.slots[ci];
            let cl = &mut self.clusters[k];
            scatter_add(&mut cl.cq, &s.jac, &s.jac_scatter);
            if with_ct {
                let ct = &mut cl.rhs[s.eq_offset..s.eq_offset + s.rows.len()];
                get_at(ct, &s.ct, &s.rows);
            }
        }
        if self.counting {
            self.stats.constraint_jacobian_evaluations += self.clusters[k].cons.len() as u64;
        }
    }

    /// Writes the state's coordinates and velocities (the first two blocks
    /// of `x = [q_state, qdot_state, z]`) into the full `q` and `qdot`.
    #[inline(always)]
    pub(super) fn scatter_state(&mut self, x: &[f64]) {
        let ns = self.state_coords.len();
        set_at(&mut self.q, &self.state_coords, &x[..ns]);
        set_at(&mut self.qd, &self.state_coords, &x[ns..2 * ns]);
    }

    /// Dependent coordinates (Newton, at most `max_iter` iterations) and
    /// velocities of every cluster with equations at time `t`; with
    /// `predict` the Newton starts from the second-order prediction from
    /// the last accepted step (module docs), otherwise from the current
    /// values.
    #[inline(always)]
    pub(super) fn solve_clusters(
        &mut self,
        t: f64,
        max_iter: usize,
        predict: bool,
    ) -> Result<(), EngineError> {
        let dt = t - self.t_acc;
        for k in 0..self.clusters.len() {
            if self.clusters[k].m == 0 {
                continue;
            }
            if predict {
                predict_at(
                    &mut self.q,
                    &self.clusters[k].dep_global,
                    [&self.q_acc, &self.qd_acc, &self.qdd_acc],
                    dt,
                );
            }
            self.solve_positions(k, t, max_iter)?;
            self.solve_velocities(k, t);
        }
        Ok(())
    }

    /// Index-1 form: projects the coordinates of `x` onto `C = 0` (Newton on
    /// the dependent coordinates) and the velocities onto `C_q qdot + C_t = 0`.
    pub(super) fn project_in_place(&mut self, t: f64, x: &mut [f64]) -> Result<(), EngineError> {
        self.scatter_state(x);
        self.solve_clusters(t, self.options.newton_max_iter, false)?;
        self.state_from_coordinates_in_place(x);
        Ok(())
    }
}

/// `q[i] = q_all[global[i]]`, `qd[i] = qd_all[global[i]]`: a constraint's
/// coordinates and velocities. Over slices passed as arguments, which the
/// compiler knows not to overlap (no reloads of the vectors per element).
#[inline]
fn gather(q: &mut [f64], qd: &mut [f64], global: &[usize], q_all: &[f64], qd_all: &[f64]) {
    for ((q, qd), &g) in q.iter_mut().zip(qd.iter_mut()).zip(global) {
        *q = q_all[g];
        *qd = qd_all[g];
    }
}

/// `dst[j] += src[i]` for every `(i, j)` of `map` (in order), over slices
/// as in [`gather`].
#[inline]
fn scatter_add(dst: &mut [f64], src: &[f64], map: &[(usize, usize)]) {
    for &(i, j) in map {
        dst[j] += src[i];
    }
}

/// `dst[idx[i]] = src[i]` (helpers over argument slices as [`gather`]).
#[inline]
pub(super) fn set_at(dst: &mut [f64], idx: &[usize], src: &[f64]) {
    for (&g, &v) in idx.iter().zip(src) {
        dst[g] = v;
    }
}

/// `dst[idx[i]] += src[i]`.
#[inline]
fn add_at(dst: &mut [f64], idx: &[usize], src: &[f64]) {
    for (&g, &v) in idx.iter().zip(src) {
        dst[g] += v;
    }
}

/// `dst[i] = src[idx[i]]`.
#[inline]
pub(super) fn get_at(dst: &mut [f64], src: &[f64], idx: &[usize]) {
    for (d, &g) in dst.iter_mut().zip(idx) {
        *d = src[g];
    }
}

/// The second-order prediction `q = q_a + dt (qd_a + dt qdd_a / 2)` from
/// the accepted `[q_a, qd_a, qdd_a]` at the indices `idx`.
#[inline]
fn predict_at(q: &mut [f64], idx: &[usize], acc: [&[f64]; 3], dt: f64) {
    let [qa, qda, qdda] = acc;
    for &g in idx {
        q[g] = qa[g] + dt * (qda[g] + 0.5 * dt * qdda[g]);
    }
}
