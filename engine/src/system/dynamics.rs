//! One evaluation of the right-hand side (paper Eq. 13): dependent
//! coordinates, body kinematics, force elements (stateless, then those with
//! internal states), the projected Newton-Euler blocks per body, and the
//! accelerations and multipliers per cluster in the partitioned or the
//! index-1 form.

use integrators::linalg::{lu_factor_in_place, lu_solve_in_place};
use nalgebra::{Matrix6, Vector3, Vector6};

use super::clustering::cluster_name;
use super::partitioned::{get_at, set_at};
use super::{Formulation, System, all_finite};
use crate::body::body_coords;
use crate::error::EngineError;
use crate::force::ForceContext;

impl System {
    /// Evaluates the state `x` at `t` without counting it (for outputs at
    /// interpolated times): fills q, qdot, qddot, multipliers and kinematics.
    /// It neither depends on nor leaves a trace of earlier evaluations for
    /// outputs: the dependent coordinates start from the prediction off the
    /// accepted step (as in an integrator evaluation), the clusters' `C_qD`
    /// factorisations (the start of their simplified Newton) are put back,
    /// and the force elements see [`ForceContext::for_output`]; so the
    /// output interval does not change the dynamics (events that restart
    /// from an evaluated state, a track joint say, included).
    pub fn evaluate_for_output(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        let mut dx = std::mem::take(&mut self.dx_scratch);
        for cl in &mut self.clusters {
            cl.stash_factorisation();
        }
        self.counting = false;
        // Newton from the prediction off the accepted step, not from the
        // last evaluation's coordinates (an earlier output's, say).
        let r = self.evaluate(t, x, &mut dx, true);
        self.counting = true;
        for cl in &mut self.clusters {
            cl.restore_factorisation();
        }
        self.dx_scratch = dx;
        self.last_valid = false;
        r
    }

    pub(super) fn body_dynamics(&mut self, t: f64) -> Result<(), EngineError> {
        for b in 0..self.bodies.len() {
            let body = &self.bodies[b];
            let k = &self.kin[b];
            let m = body.mass;
            let inertia = body.inertia;
            let f = self.wrenches.force[b] - k.gamma_v * m;
            let w = k.omega_body;
            let torque_b = k.rotation.transpose() * self.wrenches.torque[b];
            let tq =
                torque_b - inertia.component_mul(&k.gamma_w) - w.cross(&inertia.component_mul(&w));
            // J_v has columns s, y, z only; J_w has columns s, roll, pitch, yaw
            // only: assemble the non-zero blocks by dot products.
            let a: [Vector3<f64>; 3] =
                std::array::from_fn(|j| k.jv.fixed_view::<3, 1>(0, j).into_owned());
            const WC: [usize; 4] = [0, 3, 4, 5];
            let wv: [Vector3<f64>; 4] =
                std::array::from_fn(|j| k.jw.fixed_view::<3, 1>(0, WC[j]).into_owned());
            let iwv: [Vector3<f64>; 4] = std::array::from_fn(|j| inertia.component_mul(&wv[j]));
            let mut qf = Vector6::<f64>::zeros();
            // Written in place (a 6x6 matrix is 288 bytes to copy).
            let mm = &mut self.gen_mass[b];
            mm.fill(0.0);
            for i in 0..3 {
                qf[i] = a[i].dot(&f);
                for j in i..3 {
                    let v = m * a[i].dot(&a[j]);
                    mm[(i, j)] = v;
                    mm[(j, i)] = v;
                }
            }
            for (ii, &ci) in WC.iter().enumerate() {
                qf[ci] += wv[ii].dot(&tq);
                for (jj, &cj) in WC.iter().enumerate().skip(ii) {
                    let v = wv[ii].dot(&iwv[jj]);
                    mm[(ci, cj)] += v;
                    if ci != cj {
                        mm[(cj, ci)] += v;
                    }
                }
            }
            for (qi, g) in qf
                .as_mut_slice()
                .iter_mut()
                .zip(&self.wrenches.generalized[b])
            {
                *qi += g;
            }
            // Over the contiguous storage (nalgebra's matrix iterator costs
            // several times a slice's).
            if !all_finite(mm.as_slice()) {
                return Err(EngineError::NonFiniteMass {
                    time: t,
                    body: body.name.clone(),
                });
            }
            if !all_finite(qf.as_slice()) {
                return Err(EngineError::NonFiniteForce {
                    time: t,
                    body: body.name.clone(),
                });
            }
            self.gen_force[b] = qf;
        }
        Ok(())
    }

    /// Reduced-system accelerations and multipliers of cluster `k` (partitioned form).
    pub(super) fn cluster_accelerations_partitioned(
        &mut self,
        k: usize,
        t: f64,
    ) -> Result<(), EngineError> {
        if self.clusters[k].m > 0 {
            self.cluster_gamma(k, t);
        } else if self.clusters[k].bodies.len() == 1 {
            // A free body: M qddot = Q with the fixed-size 6x6 Cholesky factor.
            let b = self.clusters[k].bodies[0];
            let Some(a) = cholesky_solve_6(&self.gen_mass[b], &self.gen_force[b]) else {
                return Err(EngineError::Singular {
                    time: t,
                    constraint: self.bodies[b].name.clone(),
                    what: "mass matrix".into(),
                });
            };
            self.qdd[body_coords(b)].copy_from_slice(&a);
            return Ok(());
        }
        let cl = &mut self.clusters[k];
        if !cl.reduced_accelerations(&self.gen_force, &self.gen_mass) {
            return Err(EngineError::Singular {
                time: t,
                constraint: cluster_name(&self.constraints, &self.bodies, cl),
                what: "reduced mass matrix".into(),
            });
        }
        set_at(&mut self.qdd, &cl.coords, &cl.ctil);
        if cl.m > 0 {
            for &ci in &cl.cons {
                let s = &self.slots[ci];
                let o = self.reaction_offsets[ci];
                if s.rows.len() == s.m {
                    self.lambda[o..o + s.m]
                        .copy_from_slice(&cl.rhs[s.eq_offset..s.eq_offset + s.m]);
                } else {
                    // Released rows have no reaction.
                    self.lambda[o..o + s.m].fill(0.0);
                    for (a, &i) in s.rows.iter().enumerate() {
                        self.lambda[o + i] = cl.rhs[s.eq_offset + a];
                    }
                }
            }
        }
        Ok(())
    }

    /// Augmented-system accelerations and multipliers of cluster `k` (index-1 form).
    pub(super) fn cluster_accelerations_index1(
        &mut self,
        k: usize,
        t: f64,
    ) -> Result<(), EngineError> {
        if self.clusters[k].m > 0 {
            self.assemble_jacobian(k, t, false, false);
            self.cluster_gamma(k, t);
        }
        let cl = &mut self.clusters[k];
        let (n, m) = (cl.n, cl.m);
        let na = n + m;
        cl.aug.fill(0.0);
        for (p, &b) in cl.bodies.iter().enumerate() {
            let mm = &self.gen_mass[b];
            for j in 0..6 {
                for i in 0..6 {
                    cl.aug[6 * p + i + (6 * p + j) * na] = mm[(i, j)];
                }
            }
            cl.auxa[6 * p..6 * p + 6].copy_from_slice(self.gen_force[b].as_slice());
        }
        for i in 6 * cl.bodies.len()..n {
            cl.auxa[i] = 0.0;
        }
        for j in 0..n {
            for i in 0..m {
                let v = cl.cq[i + j * m];
                cl.aug[n + i + j * na] = v;
                cl.aug[j + (n + i) * na] = v;
            }
        }
        cl.auxa[n..na].copy_from_slice(&cl.gamma);
        if lu_factor_in_place(&mut cl.aug, na, &mut cl.piva).is_err() {
            return Err(EngineError::Singular {
                time: t,
                constraint: cluster_name(&self.constraints, &self.bodies, cl),
                what: "augmented mass-constraint matrix".into(),
            });
        }
        lu_solve_in_place(&cl.aug, na, &cl.piva, &mut cl.auxa);
        for i in 0..n {
            self.qdd[cl.coords[i]] = cl.auxa[i];
        }
        for &ci in &cl.cons {
            let s = &self.slots[ci];
            let o = self.reaction_offsets[ci];
            self.lambda[o..o + s.m].fill(0.0);
            for (a, &i) in s.rows.iter().enumerate() {
                self.lambda[o + i] = cl.auxa[n + s.eq_offset + a];
            }
        }
        Ok(())
    }

    /// One full evaluation; `dxdt` receives `[qdot_state, qddot_state]`.
    pub(super) fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        dxdt: &mut [f64],
        predict: bool,
    ) -> Result<(), EngineError> {
        if self.counting {
            self.stats.rhs_evaluations += 1;
        }
        let ns = self.state_coords.len();
        self.scatter_state(x);
        if self.options.formulation == Formulation::Partitioned {
            self.solve_clusters(t, self.options.newton_max_iter, predict)?;
        }
        self.update_body_kinematics();
        self.wrenches.clear();
        {
            let ctx = force_context!(self, t);
            for (i, f) in self.forces.iter_mut().enumerate() {
                if self.state_offsets[i] == self.state_offsets[i + 1] {
                    f.add_forces_in_place(&ctx, &mut self.wrenches)?;
                }
            }
        }
        if !self.z.is_empty() {
            self.evaluate_stateful_elements(t, &x[2 * ns..])?;
        }
        self.body_dynamics(t)?;
        for k in 0..self.clusters.len() {
            match self.options.formulation {
                Formulation::Partitioned => self.cluster_accelerations_partitioned(k, t)?,
                Formulation::FullIndex1 => self.cluster_accelerations_index1(k, t)?,
            }
        }
        get_at(&mut dxdt[..ns], &self.qd, &self.state_coords);
        get_at(&mut dxdt[ns..2 * ns], &self.qdd, &self.state_coords);
        dxdt[2 * ns..].copy_from_slice(&self.wrenches.state_rates);
        self.last_t = t;
        Ok(())
    }

    /// Body kinematics of every body at the current `q` and `qdot` (and the
    /// rotations the wrenches are resolved with).
    #[inline(always)]
    pub(super) fn update_body_kinematics(&mut self) {
        for b in 0..self.bodies.len() {
            self.kin[b].update(
                &self.track,
                &self.q[body_coords(b)],
                &self.qd[body_coords(b)],
            );
            self.wrenches.kin_rot[b] = self.kin[b].rotation;
        }
    }

    /// Evaluates the force elements that own internal states (after the
    /// others, in [`Self::evaluate`]): reads their states from `z` (or sets
    /// them to rest when initialising) and collects their rates.
    pub(super) fn evaluate_stateful_elements(
        &mut self,
        t: f64,
        z: &[f64],
    ) -> Result<(), EngineError> {
        if self.relax_states {
            let mut zz = std::mem::take(&mut self.z);
            {
                let ctx = self.force_context(t);
                for (i, f) in self.forces.iter().enumerate() {
                    let r = self.state_offsets[i]..self.state_offsets[i + 1];
                    if !r.is_empty() {
                        f.initial_states_in_place(&ctx, &mut zz[r]);
                    }
                }
            }
            self.z = zz;
        } else {
            self.z.copy_from_slice(z);
        }
        let ctx = force_context!(self, t);
        for (i, f) in self.forces.iter_mut().enumerate() {
            let r = self.state_offsets[i]..self.state_offsets[i + 1];
            if r.is_empty() {
                continue;
            }
            let c = ForceContext {
                states: &self.z[r.clone()],
                ..ctx
            };
            self.wrenches.state_range = r;
            f.add_forces_in_place(&c, &mut self.wrenches)?;
        }
        Ok(())
    }
}

/// `M^-1 q` for a symmetric positive definite 6x6 `M` (its lower triangle
/// read) by Cholesky, `None` where `M` is not positive definite: the
/// operations of nalgebra's `Cholesky::new` and `Cholesky::solve` in the
/// same order (the column updates `col_j + (-l_jk) col_k`, the square root of
/// a non-negative, non-zero diagonal, the division of the column below it;
/// forward substitution by columns, then the transposed one with its dot
/// products summed in order from zero), so the same bits, on arrays that
/// the compiler unrolls (nalgebra's generic views cost about twice).
#[inline]
fn cholesky_solve_6(m: &Matrix6<f64>, q: &Vector6<f64>) -> Option<[f64; 6]> {
    // Column-major, l[j][i] = L(i, j).
    let mut l = [[0.0f64; 6]; 6];
    for (j, col) in l.iter_mut().enumerate() {
        for (i, v) in col.iter_mut().enumerate().skip(j) {
            *v = m[(i, j)];
        }
    }
    for j in 0..6 {
        let (done, rest) = l.split_at_mut(j);
        let col_j = &mut rest[0];
        for col_k in done.iter() {
            let factor = -col_k[j];
            for i in j..6 {
                col_j[i] += factor * col_k[i];
            }
        }
        let diag = col_j[j];
        // nalgebra: zero, negative or NaN diagonal -> not positive definite.
        if diag.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let denom = diag.sqrt();
        col_j[j] = denom;
        for v in &mut col_j[j + 1..] {
            *v /= denom;
        }
    }
    let mut b: [f64; 6] = std::array::from_fn(|i| q[i]);
    for i in 0..6 {
        let coeff = b[i] / l[i][i];
        b[i] = coeff;
        for r in i + 1..6 {
            b[r] += -coeff * l[i][r];
        }
    }
    for i in (0..6).rev() {
        let mut dot = 0.0;
        for r in i + 1..6 {
            dot += l[i][r] * b[r];
        }
        b[i] = (b[i] - dot) / l[i][i];
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::cholesky_solve_6;
    use nalgebra::{Matrix6, Vector6};

    /// Bit for bit nalgebra's `cholesky().solve()` on positive definite
    /// matrices of mixed scales (a projected Newton-Euler block is one), and
    /// `None` where nalgebra's is.
    #[test]
    fn cholesky_solve_6_matches_nalgebra_bit_for_bit() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..2000 {
            let a = Matrix6::from_fn(|_, _| rnd());
            let scales = Vector6::from_fn(|i, _| 10f64.powi(((case + i) % 7) as i32 - 2));
            let d = Matrix6::from_diagonal(&scales);
            let m = d * (a * a.transpose() + Matrix6::identity() * 1e-3) * d;
            let q = Vector6::from_fn(|_, _| rnd() * 1e3);
            let want = m.cholesky().map(|c| c.solve(&q));
            let got = cholesky_solve_6(&m, &q);
            match (want, got) {
                (Some(w), Some(g)) => {
                    for i in 0..6 {
                        assert_eq!(w[i].to_bits(), g[i].to_bits(), "case {case} row {i}");
                    }
                }
                (None, None) => {}
                (w, g) => panic!("case {case}: nalgebra {w:?}, ours {g:?}"),
            }
        }
        // Not positive definite: a zero, a negative and a NaN pivot.
        for bad in [0.0, -1.0, f64::NAN] {
            let mut m = Matrix6::<f64>::identity();
            m[(3, 3)] = bad;
            assert!(m.cholesky().is_none());
            assert!(cholesky_solve_6(&m, &Vector6::repeat(1.0)).is_none());
        }
    }
}
