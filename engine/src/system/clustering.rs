//! Constraint clusters and layouts: the clusters (bodies linked by
//! constraints, by union-find), the name of a cluster in errors, the
//! equation layout (active rows, dependent and independent coordinates)
//! and the state layout, and the Jacobian sparsity of the state derivative
//! (clusters coupled through force elements).

use integrators::SparsityPattern;

use super::workspace::Cluster;
use super::{Formulation, System, invalid};
use crate::body::RigidBody;
use crate::constraint::Constraint;
use crate::error::EngineError;

/// Groups the bodies into clusters linked by constraints (union-find over
/// the constraints' bodies, which must be valid indices below `nb`):
/// returns each cluster's bodies (clusters in the order of their first
/// body) and its constraints, those with a unit Jacobian row last.
pub(super) fn form_clusters(
    nb: usize,
    constraints: &[Box<dyn Constraint>],
) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let mut parent: Vec<usize> = (0..nb).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for c in constraints {
        let cb = c.bodies();
        let r0 = find(&mut parent, cb[0].0);
        for b in &cb[1..] {
            let r = find(&mut parent, b.0);
            parent[r] = r0;
        }
    }
    // Clusters in body order.
    let mut root_cluster = vec![usize::MAX; nb];
    let mut clusters_bodies: Vec<Vec<usize>> = Vec::new();
    for b in 0..nb {
        let r = find(&mut parent, b);
        if root_cluster[r] == usize::MAX {
            root_cluster[r] = clusters_bodies.len();
            clusters_bodies.push(Vec::new());
        }
        clusters_bodies[root_cluster[r]].push(b);
    }
    let body_cluster: Vec<usize> = (0..nb)
        .map(|b| root_cluster[find(&mut parent, b)])
        .collect();
    let mut cluster_cons: Vec<Vec<usize>> = vec![Vec::new(); clusters_bodies.len()];
    for (ci, c) in constraints.iter().enumerate() {
        cluster_cons[body_cluster[c.bodies()[0].0]].push(ci);
    }
    // Unit-row constraints last: their equations (and dependent indices)
    // then close each cluster's list, so the reduced factorisation works
    // on contiguous leading blocks.
    for cons in &mut cluster_cons {
        cons.sort_by_key(|&ci| constraints[ci].has_unit_jacobian_row());
    }
    (clusters_bodies, cluster_cons)
}

/// Name used in errors about a cluster: its first constraint, or its first
/// body if it has no constraint.
pub(super) fn cluster_name(
    constraints: &[Box<dyn Constraint>],
    bodies: &[RigidBody],
    cl: &Cluster,
) -> String {
    match cl.cons.first() {
        Some(&c) => constraints[c].name().to_string(),
        None => bodies[cl.bodies[0]].name.clone(),
    }
}

impl System {
    /// (Re)builds the equation layout from the constraints' active rows and
    /// dependent coordinates: each cluster's equations, dependent and
    /// independent coordinates and work buffers, and the state layout. At
    /// build time and after a unilateral switch only (allocates).
    pub(super) fn layout(&mut self) -> Result<(), EngineError> {
        let n_q = self.n_q;
        let mut is_dep = vec![false; n_q];
        for (ci, c) in self.constraints.iter().enumerate() {
            let name = c.name();
            let cb = c.bodies();
            let slot = &mut self.slots[ci];
            slot.rows.clear();
            slot.rows
                .extend((0..slot.m).filter(|&i| c.is_row_active(i)));
            let o = self.reaction_offsets[ci];
            for i in 0..slot.m {
                let on = c.is_row_active(i);
                self.row_active[o + i] = on;
                if !on {
                    // A released row has no reaction (also where its cluster
                    // has no active row left and is solved as free bodies).
                    self.lambda[o + i] = 0.0;
                    self.lambda_accepted[o + i] = 0.0;
                }
            }
            let dep = c.dependent();
            if dep.len() != slot.rows.len() {
                return Err(invalid(
                    format!("constraint '{name}'"),
                    format!(
                        "{} dependent coordinates for {} active equations",
                        dep.len(),
                        slot.rows.len()
                    ),
                ));
            }
            let ne = c.num_extras();
            for k in 0..ne {
                if !dep.contains(&crate::constraint::LocalCoord::Extra(k)) {
                    return Err(invalid(
                        format!("constraint '{name}'"),
                        format!("extra coordinate {k} has no inertia and must be dependent"),
                    ));
                }
            }
            for d in dep {
                let g = match *d {
                    crate::constraint::LocalCoord::Body { slot, coord } => {
                        if slot >= cb.len() {
                            return Err(invalid(
                                format!("constraint '{name}'"),
                                format!("dependent body slot {slot}"),
                            ));
                        }
                        6 * cb[slot].0 + coord.index()
                    }
                    crate::constraint::LocalCoord::Extra(k) => {
                        if k >= ne {
                            return Err(invalid(
                                format!("constraint '{name}'"),
                                format!("dependent extra {k}"),
                            ));
                        }
                        self.extra_offset[ci] + k
                    }
                };
                if is_dep[g] {
                    return Err(invalid(
                        format!("constraint '{name}'"),
                        format!("coordinate {g} is already made dependent by another constraint"),
                    ));
                }
                is_dep[g] = true;
            }
        }
        let formulation = self.options.formulation;
        for cl in &mut self.clusters {
            let mut m = 0;
            let mut dep = Vec::new();
            let mut n_unit = 0;
            for &ci in &cl.cons {
                let c = &self.constraints[ci];
                let s = &mut self.slots[ci];
                s.eq_offset = m;
                for d in c.dependent() {
                    dep.push(s.cluster_local[d.index(c.bodies().len())]);
                }
                m += s.rows.len();
                // Dependent index j is equation j (one dependent per
                // equation); the unit rows are the trailing ones (sorted at
                // build time).
                if c.has_unit_jacobian_row() && s.rows.len() == 1 {
                    n_unit += 1;
                }
            }
            cl.set_layout(m, m - n_unit, dep, formulation);
            for &ci in &cl.cons {
                let s = &mut self.slots[ci];
                s.jac_scatter.clear();
                for (l, &cj) in s.cluster_local.iter().enumerate() {
                    for (a, &i) in s.rows.iter().enumerate() {
                        s.jac_scatter.push((l * s.m + i, cj * m + s.eq_offset + a));
                    }
                }
            }
        }
        self.state_coords = match formulation {
            Formulation::Partitioned => (0..n_q).filter(|&g| !is_dep[g]).collect(),
            Formulation::FullIndex1 => (0..n_q).collect(),
        };
        let nx = 2 * self.state_coords.len() + self.z.len();
        self.last_x = vec![0.0; nx];
        self.dx_scratch = vec![0.0; nx];
        self.last_valid = false;
        Ok(())
    }

    /// The sparsity of the state derivative's Jacobian ([`OdeProblem::sparsity`](integrators::OdeProblem::sparsity)).
    pub(super) fn sparsity_pattern(&self) -> Option<SparsityPattern> {
        let ns = self.state_coords.len();
        let nc = self.clusters.len();
        // Cluster of each state coordinate.
        let mut coord_cluster = vec![0usize; self.n_q];
        for (k, cl) in self.clusters.iter().enumerate() {
            for &g in &cl.coords {
                coord_cluster[g] = k;
            }
        }
        let mut body_cluster = vec![0usize; self.bodies.len()];
        for (k, cl) in self.clusters.iter().enumerate() {
            for &b in &cl.bodies {
                body_cluster[b] = k;
            }
        }
        let mut coupled = vec![vec![false; nc]; nc];
        for k in 0..nc {
            coupled[k][k] = true;
        }
        for f in &self.forces {
            let cs: Vec<usize> = f.bodies().iter().map(|b| body_cluster[b.0]).collect();
            for &a in &cs {
                for &b in &cs {
                    coupled[a][b] = true;
                }
            }
        }
        let mut rows_of_cluster: Vec<Vec<usize>> = vec![Vec::new(); nc];
        for (k, &g) in self.state_coords.iter().enumerate() {
            rows_of_cluster[coord_cluster[g]].push(ns + k);
        }
        // Internal states: element e's rates depend on the states of the
        // clusters of its bodies and on its own states; those clusters'
        // accelerations depend on its states.
        let nz = self.z.len();
        let mut elem_clusters: Vec<Vec<usize>> = Vec::new();
        let mut elem_rows: Vec<std::ops::Range<usize>> = Vec::new();
        for (i, f) in self.forces.iter().enumerate() {
            let r = self.state_offsets[i]..self.state_offsets[i + 1];
            if r.is_empty() {
                continue;
            }
            let mut cs: Vec<usize> = f.bodies().iter().map(|b| body_cluster[b.0]).collect();
            cs.sort_unstable();
            cs.dedup();
            elem_clusters.push(cs);
            elem_rows.push(2 * ns + r.start..2 * ns + r.end);
        }
        let mut col_rows = Vec::with_capacity(2 * ns + nz);
        for half in 0..2 {
            for (k, &g) in self.state_coords.iter().enumerate() {
                let cj = coord_cluster[g];
                let mut rows: Vec<usize> = Vec::new();
                if half == 1 {
                    rows.push(k);
                }
                for (a, r) in rows_of_cluster.iter().enumerate() {
                    if coupled[a][cj] {
                        rows.extend_from_slice(r);
                    }
                }
                for (cs, zr) in elem_clusters.iter().zip(&elem_rows) {
                    if cs.contains(&cj) {
                        rows.extend(zr.clone());
                    }
                }
                rows.sort_unstable();
                rows.dedup();
                col_rows.push(rows);
            }
        }
        let mut z_cols: Vec<Vec<usize>> = vec![Vec::new(); nz];
        for (cs, zr) in elem_clusters.iter().zip(&elem_rows) {
            let mut rows: Vec<usize> = zr.clone().collect();
            for &c in cs {
                rows.extend_from_slice(&rows_of_cluster[c]);
            }
            rows.sort_unstable();
            rows.dedup();
            for j in zr.clone() {
                z_cols[j - 2 * ns] = rows.clone();
            }
        }
        col_rows.extend(z_cols);
        Some(SparsityPattern {
            n: 2 * ns + nz,
            col_rows,
        })
    }
}
