//! One evaluation of the right-hand side (paper Eq. 13): dependent
//! coordinates, body kinematics, force elements (stateless, then those with
//! internal states), the projected Newton-Euler blocks per body, and the
//! accelerations and multipliers per cluster in the partitioned or the
//! index-1 form.

use integrators::linalg::{lu_factor_in_place, lu_solve_in_place};
use nalgebra::{Vector3, Vector6};

use super::clustering::cluster_name;
use super::partitioned::{get_at, set_at};
use super::{Formulation, System, all_finite};
use crate::body::body_coords;
use crate::error::EngineError;
use crate::force::ForceContext;

impl System {
    /// Evaluates the state `x` at `t` without counting it (for outputs at
    /// interpolated times): fills q, qdot, qddot, multipliers and kinematics.
    pub fn evaluate_for_output(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        let mut dx = std::mem::take(&mut self.dx_scratch);
        self.counting = false;
        let r = self.evaluate(t, x, &mut dx, false);
        self.counting = true;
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
            let Some(ch) = self.gen_mass[b].cholesky() else {
                return Err(EngineError::Singular {
                    time: t,
                    constraint: self.bodies[b].name.clone(),
                    what: "mass matrix".into(),
                });
            };
            let a = ch.solve(&self.gen_force[b]);
            self.qdd[body_coords(b)].copy_from_slice(a.as_slice());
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
