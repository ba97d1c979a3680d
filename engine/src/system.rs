//! The assembled multibody system: state layout, constraint clusters,
//! coordinate partitioning, and the [`OdeProblem`] the integrators step.
//!
//! # Equations (paper Eq. 13)
//!
//! `M qddot + C_q^T lambda = Q`, `C(q, t) = 0`, with `M` block-diagonal (one
//! 6x6 projected Newton-Euler block per body, zero for extras) and
//! `Q = J_v^T (F - m gamma_v) + J_w^T (T - I gamma_w - omega x I omega)` per
//! body (body-frame torque `T`, gyroscopic term included).
//!
//! # Partitioned form ([`Formulation::Partitioned`], default)
//!
//! The integrator state is `[q_ind, qdot_ind]`. At every evaluation, per
//! cluster (bodies linked by constraints):
//! 1. Newton for `q_dep` on `C = 0`, started from a second-order prediction
//!    from the last accepted step (`q + qdot dt + qddot dt^2 / 2`),
//! 2. `qdot_dep` from `C_q qdot + C_t = 0`,
//! 3. after body kinematics and all force elements, `qddot_ind` from the
//!    reduced system `B^T M B qddot_ind = B^T (Q - M c)` with `qddot = B
//!    qddot_ind + c`, `B = [I; -C_qD^-1 C_qI]`, `c = [0; C_qD^-1 gamma]`,
//! 4. `lambda` from the dependent rows, `C_qD^T lambda = (Q - M qddot)_D`.
//!
//! Each cluster owns fixed-size work buffers allocated at build time, so an
//! evaluation allocates nothing and costs `O(clusters)`.
//!
//! # Full-coordinate index-1 form ([`Formulation::FullIndex1`])
//!
//! The state is `[q, qdot]` (all coordinates, extras included); each cluster
//! solves the augmented system `[M C_q^T; C_q 0] [qddot; lambda] = [Q;
//! gamma]`, and after every accepted step [`OdeProblem::step_accepted`]
//! projects positions (Newton on the dependent coordinates) and velocities
//! back onto the constraint manifold.
//!
//! # References
//!
//! * R. A. Wehage, E. J. Haug, "Generalized coordinate partitioning for
//!   dimension reduction in analysis of constrained dynamic systems", J. Mech.
//!   Des. 104 (1982) 247-255 (the partitioned form).
//! * J. Garcia de Jalon, E. Bayo, *Kinematic and Dynamic Simulation of
//!   Multibody Systems*, Springer 1994, ch. 5 (index-1 form with projection).
//! * J. L. Escalona et al., the KEC two-point contact paper, Sect. 6, Eq. 13.

use integrators::{OdeProblem, RhsError, SparsityPattern};
use nalgebra::{Matrix6, Vector3, Vector6};
use wheel_rail::track::Track;

use crate::body::{BodyHandle, BodyKinematics, Coord, RigidBody};
use crate::constraint::{Constraint, ConstraintContext, ConstraintHandle, ConstraintScratch};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceContext, ForceElement, ForceHandle, OutputName};
use integrators::linalg::{lu_factor_in_place, lu_solve_in_place, lu_solve_transpose_in_place};

mod unilateral;
use unilateral::UnilateralRow;
pub use unilateral::{GAP_TOLERANCE, UnilateralEvent, UnilateralEventKind};

/// How constrained systems are written for the integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Independent coordinates only, dependent ones solved at every evaluation.
    #[default]
    Partitioned,
    /// All coordinates, index-1 augmented system with projection after each step.
    FullIndex1,
}

/// Numerical options of a [`System`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemOptions {
    /// Formulation (see the module docs).
    pub formulation: Formulation,
    /// Newton tolerance on the max-norm of the constraint residuals (constraint units, m or rad).
    pub newton_tol: f64,
    /// Maximum Newton iterations per evaluation before a recoverable failure.
    pub newton_max_iter: usize,
    /// Maximum Newton iterations for the initialisation.
    pub init_max_iter: usize,
    /// After an accepted step, re-evaluate the system at the accepted state
    /// unless it is exactly the last evaluated one (`true`), or reuse the last
    /// evaluation when it was at the accepted time (`false`, default: an
    /// implicit integrator's last evaluation is its final corrector iterate,
    /// within its Newton tolerance of the accepted state, which is ample for
    /// warm starts and for the previous-step reactions of paper Sect. 6).
    pub exact_accepted_state: bool,
}

impl Default for SystemOptions {
    fn default() -> Self {
        Self {
            formulation: Formulation::Partitioned,
            newton_tol: 1e-11,
            newton_max_iter: 8,
            init_max_iter: 100,
            exact_accepted_state: false,
        }
    }
}

/// Evaluation counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EngineStats {
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Constraint residual evaluations (one per constraint call).
    pub constraint_evaluations: u64,
    /// Constraint Jacobian evaluations (one per constraint call).
    pub constraint_jacobian_evaluations: u64,
    /// Newton iterations (updates) over all clusters.
    pub newton_iterations: u64,
    /// Newton failures (recoverable errors returned).
    pub newton_failures: u64,
    /// Accepted steps seen.
    pub accepted_steps: u64,
    /// Extra evaluations made in `step_accepted` because the accepted state was not the last one evaluated.
    pub accept_evaluations: u64,
    /// Kinematic evaluations (dependent coordinates, velocities and body
    /// kinematics, no forces) at accepted states for
    /// [`ForceElement::step_accepted`], made when the accepted state was not
    /// exactly the last one evaluated (only with an element whose
    /// [`ForceElement::uses_step_accepted`] is `true`).
    pub hook_evaluations: u64,
    /// Calls of the accepted-state hook (each one calls every element that
    /// uses it).
    pub hook_calls: u64,
}

/// Collects bodies, force elements and constraints, then [`SystemBuilder::build`]s a [`System`].
pub struct SystemBuilder {
    track: Track,
    bodies: Vec<RigidBody>,
    q0: Vec<[f64; 6]>,
    qd0: Vec<[f64; 6]>,
    forces: Vec<Box<dyn ForceElement>>,
    constraints: Vec<Box<dyn Constraint>>,
    options: SystemOptions,
}

impl SystemBuilder {
    /// An empty system on `track`.
    pub fn new(track: Track) -> Self {
        Self {
            track,
            bodies: Vec::new(),
            q0: Vec::new(),
            qd0: Vec::new(),
            forces: Vec::new(),
            constraints: Vec::new(),
            options: SystemOptions::default(),
        }
    }

    /// Sets the numerical options.
    pub fn options(mut self, options: SystemOptions) -> Self {
        self.options = options;
        self
    }

    /// Adds a body with initial coordinates `q0` and velocities `qd0`
    /// (`[s, y, z, roll, pitch, yaw]`, SI). Dependent coordinates are only a
    /// first guess; [`System::initial_state`] makes them consistent.
    pub fn add_body(&mut self, body: RigidBody, q0: [f64; 6], qd0: [f64; 6]) -> BodyHandle {
        self.bodies.push(body);
        self.q0.push(q0);
        self.qd0.push(qd0);
        BodyHandle(self.bodies.len() - 1)
    }

    /// Handles of all bodies added so far.
    pub fn body_handles(&self) -> Vec<BodyHandle> {
        (0..self.bodies.len()).map(BodyHandle).collect()
    }

    /// Adds a force element.
    pub fn add_force(&mut self, f: impl ForceElement + 'static) -> ForceHandle {
        self.forces.push(Box::new(f));
        ForceHandle(self.forces.len() - 1)
    }

    /// Adds a boxed force element.
    pub fn add_force_boxed(&mut self, f: Box<dyn ForceElement>) -> ForceHandle {
        self.forces.push(f);
        ForceHandle(self.forces.len() - 1)
    }

    /// Adds a constraint.
    pub fn add_constraint(&mut self, c: impl Constraint + 'static) -> ConstraintHandle {
        self.constraints.push(Box::new(c));
        ConstraintHandle(self.constraints.len() - 1)
    }

    /// Adds a boxed constraint.
    pub fn add_constraint_boxed(&mut self, c: Box<dyn Constraint>) -> ConstraintHandle {
        self.constraints.push(c);
        ConstraintHandle(self.constraints.len() - 1)
    }

    /// Validates the model, forms the clusters and allocates every work buffer.
    pub fn build(self) -> Result<System, EngineError> {
        System::from_builder(self)
    }
}

/// Per-constraint maps and buffers.
struct ConstraintSlot {
    /// Local index -> global q index.
    global: Vec<usize>,
    /// Local index -> cluster-local index.
    cluster_local: Vec<usize>,
    /// Offset of its first active equation in the cluster's equations.
    eq_offset: usize,
    /// Number of equations (active or not: its multipliers' count).
    m: usize,
    /// Its active equations (all unless a unilateral row is released).
    rows: Vec<usize>,
    q: Vec<f64>,
    qd: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
    ct: Vec<f64>,
    gamma: Vec<f64>,
    scratch: ConstraintScratch,
}

/// A set of bodies linked by constraints, with its own dense work buffers.
/// Name used in errors about a cluster: its first constraint, or its first
/// body if it has no constraint.
fn cluster_name(constraints: &[Box<dyn Constraint>], bodies: &[RigidBody], cl: &Cluster) -> String {
    match cl.cons.first() {
        Some(&c) => constraints[c].name().to_string(),
        None => bodies[cl.bodies[0]].name.clone(),
    }
}

struct Cluster {
    bodies: Vec<usize>,
    /// Cluster-local -> global q index (bodies' 6 each, then extras).
    coords: Vec<usize>,
    cons: Vec<usize>,
    n: usize,
    m: usize,
    ni: usize,
    /// Cluster-local indices of dependent coordinates (equation order).
    dep: Vec<usize>,
    /// Cluster-local indices of independent coordinates.
    ind: Vec<usize>,
    c: Vec<f64>,
    cq: Vec<f64>,
    /// Equations (= dependent indices) `mr..m` have a unit Jacobian row
    /// ([`Constraint::has_unit_jacobian_row`]) and are eliminated: `lu`
    /// factors `C_qD[..mr, ..mr]` only.
    mr: usize,
    /// `C_qD[..mr, mr..m]` at the factorisation, `mr x (m - mr)` column-major.
    coupling: Vec<f64>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    rhs: Vec<f64>,
    gamma: Vec<f64>,
    b: Vec<f64>,
    mb: Vec<f64>,
    mc: Vec<f64>,
    ctil: Vec<f64>,
    qv: Vec<f64>,
    mred: Vec<f64>,
    pivr: Vec<usize>,
    red: Vec<f64>,
    aug: Vec<f64>,
    piva: Vec<usize>,
    auxa: Vec<f64>,
    /// Whether `lu` holds a factorisation of `C_qD` at a recent state.
    lu_valid: bool,
}

impl Cluster {
    /// A cluster of `bodies` with local coordinates `coords` and constraints
    /// `cons`; its equation layout is set by [`Cluster::set_layout`].
    fn new(bodies: Vec<usize>, coords: Vec<usize>, cons: Vec<usize>) -> Self {
        let n = coords.len();
        Self {
            bodies,
            coords,
            cons,
            n,
            m: 0,
            ni: 0,
            dep: Vec::new(),
            ind: Vec::new(),
            c: Vec::new(),
            cq: Vec::new(),
            mr: 0,
            coupling: Vec::new(),
            lu: Vec::new(),
            piv: Vec::new(),
            rhs: Vec::new(),
            gamma: Vec::new(),
            b: Vec::new(),
            mb: Vec::new(),
            mc: vec![0.0; n],
            ctil: vec![0.0; n],
            qv: vec![0.0; n],
            mred: Vec::new(),
            pivr: Vec::new(),
            red: Vec::new(),
            aug: Vec::new(),
            piva: Vec::new(),
            auxa: Vec::new(),
            lu_valid: false,
        }
    }

    /// Sets `m` active equations (the first `mr` not unit rows) with the
    /// cluster-local dependent coordinates `dep`, and sizes the buffers.
    fn set_layout(&mut self, m: usize, mr: usize, dep: Vec<usize>, formulation: Formulation) {
        let n = self.n;
        let ind: Vec<usize> = (0..n).filter(|i| !dep.contains(i)).collect();
        let ni = ind.len();
        let na = n + m;
        self.m = m;
        self.mr = mr;
        self.dep = dep;
        self.ind = ind;
        self.ni = ni;
        self.c = vec![0.0; m];
        self.cq = vec![0.0; m * n];
        self.coupling = vec![0.0; mr * (m - mr)];
        self.lu = vec![0.0; mr * mr];
        self.piv = vec![0; mr];
        self.rhs = vec![0.0; m.max(n)];
        self.gamma = vec![0.0; m];
        self.b = vec![0.0; n * ni];
        self.mb = vec![0.0; n * ni];
        self.mred = vec![0.0; ni * ni];
        self.pivr = vec![0; ni];
        self.red = vec![0.0; ni];
        self.aug = if formulation == Formulation::FullIndex1 {
            vec![0.0; na * na]
        } else {
            Vec::new()
        };
        self.piva = vec![0; na];
        self.auxa = vec![0.0; na];
        self.lu_valid = false;
    }

    /// Factors `C_qD` (columns `dep` of `cq`) with its unit rows eliminated:
    /// `C_qD = [[A, B], [0, I]]` (rows and columns `..mr`, then `mr..m`), so
    /// only `A` is LU-factored and `B` is kept in `coupling`. Returns the
    /// failing pivot on a singular `A`.
    fn factor_dependent(&mut self) -> Result<(), usize> {
        let (m, mr) = (self.m, self.mr);
        if mr == 0 {
            // Unit rows only: C_qD = I.
            return Ok(());
        }
        let (lu, coupling, cq) = (&mut self.lu, &mut self.coupling, &self.cq);
        for (dst, &dj) in lu.chunks_exact_mut(mr).zip(&self.dep[..mr]) {
            dst.copy_from_slice(&cq[dj * m..dj * m + mr]);
        }
        for (dst, &dj) in coupling.chunks_exact_mut(mr).zip(&self.dep[mr..]) {
            dst.copy_from_slice(&cq[dj * m..dj * m + mr]);
        }
        lu_factor_in_place(lu, mr, &mut self.piv)
    }

    /// Solves `C_qD x = r` in place on `rhs[..m]` (equation-indexed `r`,
    /// dependent-indexed `x`): `x_u = r_u`, `A x_a = r_a - B x_u`.
    fn solve_dependent(&mut self) {
        let (m, mr) = (self.m, self.mr);
        if mr == 0 {
            return;
        }
        let (head, tail) = self.rhs[..m].split_at_mut(mr);
        for (col, &xu) in self.coupling.chunks_exact(mr).zip(tail.iter()) {
            for (r, c) in head.iter_mut().zip(col) {
                *r -= c * xu;
            }
        }
        lu_solve_in_place(&self.lu, mr, &self.piv, head);
    }

    /// Solves `C_qD^T y = r` in place on `rhs[..m]`: `A^T y_a = r_a`,
    /// `y_u = r_u - B^T y_a`.
    fn solve_dependent_transpose(&mut self) {
        let (m, mr) = (self.m, self.mr);
        if mr == 0 {
            return;
        }
        let (head, tail) = self.rhs[..m].split_at_mut(mr);
        lu_solve_transpose_in_place(&self.lu, mr, &self.piv, head);
        for (col, yu) in self.coupling.chunks_exact(mr).zip(tail.iter_mut()) {
            let s: f64 = col.iter().zip(head.iter()).map(|(c, y)| c * y).sum();
            *yu -= s;
        }
    }
}

/// An assembled multibody system; implements [`OdeProblem`].
pub struct System {
    track: Track,
    bodies: Vec<RigidBody>,
    forces: Vec<Box<dyn ForceElement>>,
    constraints: Vec<Box<dyn Constraint>>,
    slots: Vec<ConstraintSlot>,
    clusters: Vec<Cluster>,
    options: SystemOptions,
    n_q: usize,
    /// Global q index of each constraint's first extra.
    extra_offset: Vec<usize>,
    /// `extra_offset` followed by `n_q` (range bounds per constraint).
    extra_bounds: Vec<usize>,
    /// State index -> global q index for the position half.
    state_coords: Vec<usize>,
    /// Whether each multiplier's equation is active (constraint order).
    row_active: Vec<bool>,
    /// The unilateral rows of all constraints.
    unilateral: Vec<UnilateralRow>,
    /// Releases and landings so far.
    events: Vec<UnilateralEvent>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    kin: Vec<BodyKinematics>,
    wrenches: BodyWrenches,
    gen_force: Vec<Vector6<f64>>,
    gen_mass: Vec<Matrix6<f64>>,
    lambda: Vec<f64>,
    lambda_accepted: Vec<f64>,
    reaction_offsets: Vec<usize>,
    q_acc: Vec<f64>,
    qd_acc: Vec<f64>,
    qdd_acc: Vec<f64>,
    t_acc: f64,
    last_t: f64,
    last_x: Vec<f64>,
    last_valid: bool,
    dx_scratch: Vec<f64>,
    stats: EngineStats,
    track_joints: Vec<f64>,
    output_counts: Vec<usize>,
    counting: bool,
    last_error: Option<EngineError>,
    x0: Vec<f64>,
    /// Offsets of each force element's internal states in `z` (one more than elements).
    state_offsets: Vec<usize>,
    /// Internal states of the force elements at the last evaluation.
    z: Vec<f64>,
    /// Whether evaluations set the internal states to their rest values
    /// (initialisation and static equilibrium) instead of reading them.
    relax_states: bool,
    /// The force elements that use [`ForceElement::step_accepted`].
    hook_elements: Vec<usize>,
}

/// Whether every value is finite: `v * 0` is 0 for a finite `v` and NaN
/// for an infinite or NaN one, so the sum is 0 exactly when all are finite
/// (branch-free over the slice).
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(0.0, |a, x| a + x * 0.0) == 0.0
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> EngineError {
    EngineError::InvalidModel {
        field: field.into(),
        message: message.into(),
    }
}

impl System {
    fn from_builder(bld: SystemBuilder) -> Result<Self, EngineError> {
        let SystemBuilder {
            track,
            bodies,
            q0,
            qd0,
            forces,
            constraints,
            options,
        } = bld;
        let nb = bodies.len();
        if nb == 0 {
            return Err(invalid("system", "no bodies"));
        }
        for b in &bodies {
            if !(b.mass.is_finite() && b.mass > 0.0) {
                return Err(invalid(
                    format!("body '{}' mass", b.name),
                    format!("must be > 0 kg, got {}", b.mass),
                ));
            }
            if !b.inertia.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(invalid(
                    format!("body '{}' inertia", b.name),
                    format!("must be > 0 kg m^2, got {:?}", b.inertia.as_slice()),
                ));
            }
        }
        for (i, (a, v)) in q0.iter().zip(&qd0).enumerate() {
            if !a.iter().chain(v.iter()).all(|x| x.is_finite()) {
                return Err(invalid(
                    format!("body '{}' initial state", bodies[i].name),
                    "must be finite",
                ));
            }
        }
        for f in &forces {
            for b in f.bodies() {
                if b.0 >= nb {
                    return Err(invalid(
                        format!("force element '{}'", f.name()),
                        format!("unknown body {}", b.0),
                    ));
                }
            }
        }
        // Extras layout.
        let mut n_q = 6 * nb;
        let mut extra_offset = Vec::with_capacity(constraints.len());
        for c in &constraints {
            extra_offset.push(n_q);
            n_q += c.num_extras();
        }
        // Validate constraints and union-find clusters.
        let mut parent: Vec<usize> = (0..nb).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for c in &constraints {
            let name = c.name().to_string();
            let cb = c.bodies();
            if cb.is_empty() {
                return Err(invalid(format!("constraint '{name}'"), "has no bodies"));
            }
            for b in cb {
                if b.0 >= nb {
                    return Err(invalid(
                        format!("constraint '{name}'"),
                        format!("unknown body {}", b.0),
                    ));
                }
            }
            for &row in c.unilateral_rows() {
                if row >= c.num_equations() {
                    return Err(invalid(
                        format!("constraint '{name}'"),
                        format!("unilateral row {row} of {} equations", c.num_equations()),
                    ));
                }
            }
            if c.has_unit_jacobian_row() && c.num_equations() != 1 {
                return Err(invalid(
                    format!("constraint '{name}'"),
                    "a unit Jacobian row needs exactly one equation",
                ));
            }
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
        // Constraint slots and clusters (equation layout in `layout`).
        let mut slots: Vec<ConstraintSlot> = Vec::with_capacity(constraints.len());
        let mut clusters = Vec::with_capacity(clusters_bodies.len());
        let mut lambda_len = 0;
        let mut reaction_offsets = vec![0];
        let mut slot_tmp: Vec<Option<ConstraintSlot>> =
            (0..constraints.len()).map(|_| None).collect();
        for (k, cb) in clusters_bodies.iter().enumerate() {
            let mut coords: Vec<usize> = Vec::new();
            for &b in cb {
                coords.extend(6 * b..6 * b + 6);
            }
            for &ci in &cluster_cons[k] {
                coords.extend(extra_offset[ci]..extra_offset[ci] + constraints[ci].num_extras());
            }
            let local_of = |g: usize| {
                coords
                    .iter()
                    .position(|&x| x == g)
                    .expect("coordinate in its cluster")
            };
            for &ci in &cluster_cons[k] {
                let c = &constraints[ci];
                let cb_c = c.bodies();
                let mut global: Vec<usize> = Vec::new();
                for b in cb_c {
                    global.extend(6 * b.0..6 * b.0 + 6);
                }
                global.extend(extra_offset[ci]..extra_offset[ci] + c.num_extras());
                let cluster_local: Vec<usize> = global.iter().map(|&g| local_of(g)).collect();
                let mc = c.num_equations();
                let nl = global.len();
                slot_tmp[ci] = Some(ConstraintSlot {
                    global,
                    cluster_local,
                    eq_offset: 0,
                    m: mc,
                    rows: Vec::with_capacity(mc),
                    q: vec![0.0; nl],
                    qd: vec![0.0; nl],
                    c: vec![0.0; mc],
                    jac: vec![0.0; mc * nl],
                    ct: vec![0.0; mc],
                    gamma: vec![0.0; mc],
                    scratch: ConstraintScratch::new(mc, nl),
                });
            }
            clusters.push(Cluster::new(cb.clone(), coords, cluster_cons[k].clone()));
        }
        for s in slot_tmp {
            let s = s.expect("every constraint is in a cluster");
            lambda_len += s.m;
            reaction_offsets.push(lambda_len);
            slots.push(s);
        }
        let mut unilateral = Vec::new();
        for (ci, c) in constraints.iter().enumerate() {
            for &row in c.unilateral_rows() {
                unilateral.push(UnilateralRow {
                    constraint: ci,
                    row,
                    multiplier: reaction_offsets[ci] + row,
                    peak_gap: 0.0,
                    released_at: f64::NAN,
                });
            }
        }
        // Initial full coordinates.
        let mut q = vec![0.0; n_q];
        let mut qd = vec![0.0; n_q];
        for b in 0..nb {
            q[6 * b..6 * b + 6].copy_from_slice(&q0[b]);
            qd[6 * b..6 * b + 6].copy_from_slice(&qd0[b]);
        }
        for (ci, c) in constraints.iter().enumerate() {
            let ne = c.num_extras();
            c.initial_extras(&mut q[extra_offset[ci]..extra_offset[ci] + ne]);
        }
        let mut state_offsets = Vec::with_capacity(forces.len() + 1);
        let mut nz = 0;
        for f in &forces {
            state_offsets.push(nz);
            nz += f.num_states();
        }
        state_offsets.push(nz);
        let hook_elements = (0..forces.len())
            .filter(|&i| forces[i].uses_step_accepted())
            .collect();
        let mut wrenches = BodyWrenches::new(nb);
        wrenches.state_rates = vec![0.0; nz];
        wrenches.clear();
        let track_joints = track.frame_rate_joints();
        let output_counts = forces.iter().map(|f| f.output_names().len()).collect();
        let mut extra_bounds = extra_offset.clone();
        extra_bounds.push(n_q);
        let n_lambda = lambda_len;
        let mut sys = System {
            extra_bounds,
            output_counts,
            track_joints,
            track,
            bodies,
            forces,
            constraints,
            slots,
            clusters,
            options,
            n_q,
            extra_offset,
            state_coords: Vec::new(),
            row_active: vec![true; n_lambda],
            unilateral,
            events: Vec::new(),
            q_acc: q.clone(),
            qd_acc: qd.clone(),
            qdd_acc: vec![0.0; n_q],
            q,
            qd,
            qdd: vec![0.0; n_q],
            kin: vec![BodyKinematics::default(); nb],
            wrenches,
            gen_force: vec![Vector6::zeros(); nb],
            gen_mass: vec![Matrix6::zeros(); nb],
            lambda: vec![0.0; lambda_len],
            lambda_accepted: vec![0.0; lambda_len],
            reaction_offsets,
            t_acc: 0.0,
            last_t: f64::NAN,
            last_x: Vec::new(),
            last_valid: false,
            dx_scratch: Vec::new(),
            stats: EngineStats::default(),
            counting: true,
            last_error: None,
            x0: Vec::new(),
            state_offsets,
            z: vec![0.0; nz],
            relax_states: false,
            hook_elements,
        };
        sys.layout()?;
        Ok(sys)
    }

    /// (Re)builds the equation layout from the constraints' active rows and
    /// dependent coordinates: each cluster's equations, dependent and
    /// independent coordinates and work buffers, and the state layout. At
    /// build time and after a unilateral switch only (allocates).
    fn layout(&mut self) -> Result<(), EngineError> {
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
        }
        self.state_coords = match formulation {
            Formulation::Partitioned => (0..n_q).filter(|&g| !is_dep[g]).collect(),
            Formulation::FullIndex1 => (0..n_q).collect(),
        };
        let nx = 2 * self.state_coords.len() + self.z.len();
        self.last_x = vec![0.0; nx];
        self.dx_scratch = vec![0.0; nx];
        self.x0.resize(nx, 0.0);
        self.last_valid = false;
        Ok(())
    }

    // ----- accessors -----

    /// The track.
    pub fn track(&self) -> &Track {
        &self.track
    }
    /// The bodies.
    pub fn bodies(&self) -> &[RigidBody] {
        &self.bodies
    }
    /// Number of coordinates (6 per body plus extras).
    pub fn num_coordinates(&self) -> usize {
        self.n_q
    }
    /// Number of constraint equations (= multipliers).
    pub fn num_multipliers(&self) -> usize {
        self.lambda.len()
    }
    /// Number of constraint clusters (a free body is a cluster of its own).
    pub fn num_clusters(&self) -> usize {
        self.clusters.len()
    }
    /// Global coordinate indices carried in the position half of the state.
    pub fn state_coordinates(&self) -> &[usize] {
        &self.state_coords
    }
    /// Global index of a body coordinate.
    pub fn coordinate_index(&self, b: BodyHandle, c: Coord) -> usize {
        6 * b.0 + c.index()
    }
    /// Global index of a constraint's `k`-th extra coordinate.
    pub fn extra_index(&self, c: ConstraintHandle, k: usize) -> usize {
        self.extra_offset[c.0] + k
    }
    /// Full coordinates at the last evaluation (or initialisation).
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Full velocities at the last evaluation.
    pub fn qdot(&self) -> &[f64] {
        &self.qd
    }
    /// Full accelerations at the last evaluation.
    pub fn qddot(&self) -> &[f64] {
        &self.qdd
    }
    /// All multipliers at the last evaluation (constraint order).
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// Multipliers of one constraint at the last evaluation.
    pub fn reactions(&self, c: ConstraintHandle) -> &[f64] {
        &self.lambda[self.reaction_offsets[c.0]..self.reaction_offsets[c.0 + 1]]
    }
    /// Multipliers of one constraint at the last accepted step.
    pub fn accepted_reactions(&self, c: ConstraintHandle) -> &[f64] {
        &self.lambda_accepted[self.reaction_offsets[c.0]..self.reaction_offsets[c.0 + 1]]
    }
    /// Kinematics of a body at the last evaluation.
    pub fn kinematics(&self, b: BodyHandle) -> &BodyKinematics {
        &self.kin[b.0]
    }
    /// Body forces (global force at the centre of mass and global torque) of the last evaluation.
    pub fn body_wrench(&self, b: BodyHandle) -> (Vector3<f64>, Vector3<f64>) {
        (self.wrenches.force[b.0], self.wrenches.torque[b.0])
    }
    /// Generalised force of the applied forces on a body (force elements
    /// only: no inertia or convective terms) at the last evaluation,
    /// `J_v^T F + J_w^T A^T T` plus direct generalised forces, in the order
    /// `[s, y, z, roll, pitch, yaw]` (N, N m).
    pub fn applied_generalized_force(&self, b: BodyHandle) -> Vector6<f64> {
        let k = &self.kin[b.0];
        let f = self.wrenches.force[b.0];
        let t = k.rotation.transpose() * self.wrenches.torque[b.0];
        let mut q = k.jv.transpose() * f + k.jw.transpose() * t;
        for (qi, g) in q.iter_mut().zip(&self.wrenches.generalized[b.0]) {
            *qi += g;
        }
        q
    }
    /// Sum of the force elements' stored energies at the last evaluation, J
    /// ([`ForceElement::potential_energy`]).
    pub fn potential_energy(&self) -> f64 {
        let mut ctx = self.force_context(self.last_t);
        let mut e = 0.0;
        for (i, f) in self.forces.iter().enumerate() {
            ctx.states = &self.z[self.state_offsets[i]..self.state_offsets[i + 1]];
            e += f.potential_energy(&ctx);
        }
        e
    }
    /// Number of internal states of the force elements (after the body
    /// states in the integrator's state vector).
    pub fn num_internal_states(&self) -> usize {
        self.z.len()
    }
    /// Internal states of the force elements at the last evaluation.
    pub fn internal_states(&self) -> &[f64] {
        &self.z
    }
    /// Names and units of the internal states (`element.state`).
    pub fn internal_state_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for f in &self.forces {
            for o in f.state_names() {
                v.push(OutputName::new(format!("{}.{}", f.name(), o.name), o.unit));
            }
        }
        v
    }
    /// Counters.
    pub fn stats(&self) -> &EngineStats {
        &self.stats
    }
    /// Resets the counters.
    pub fn reset_stats(&mut self) {
        self.stats = EngineStats::default();
    }
    /// The structured error behind the last failed evaluation.
    pub fn last_error(&self) -> Option<&EngineError> {
        self.last_error.as_ref()
    }
    /// Takes the structured error behind the last failed evaluation.
    pub fn take_error(&mut self) -> Option<EngineError> {
        self.last_error.take()
    }
    /// The numerical options.
    pub fn options(&self) -> &SystemOptions {
        &self.options
    }
    /// A constraint by handle.
    pub fn constraint(&self, c: ConstraintHandle) -> &dyn Constraint {
        self.constraints[c.0].as_ref()
    }
    /// A force element by handle.
    pub fn force_element(&self, f: ForceHandle) -> &dyn ForceElement {
        self.forces[f.0].as_ref()
    }
    /// Mutable force element (e.g. to change a parameter between runs).
    pub fn force_element_mut(&mut self, f: ForceHandle) -> &mut dyn ForceElement {
        self.forces[f.0].as_mut()
    }

    /// Names and units of all coordinates (`body.s`, ..., `constraint.extraname`).
    pub fn coordinate_names(&self) -> Vec<(String, String)> {
        let mut v = Vec::with_capacity(self.n_q);
        for b in &self.bodies {
            for c in Coord::ALL {
                v.push((format!("{}.{}", b.name, c.name()), c.unit().to_string()));
            }
        }
        for c in &self.constraints {
            for (n, u) in c.extra_names() {
                v.push((format!("{}.{}", c.name(), n), u));
            }
        }
        v
    }

    /// Names of all multipliers (`constraint.lambdaK`).
    pub fn multiplier_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for c in &self.constraints {
            for k in 0..c.num_equations() {
                v.push(format!("{}.lambda{k}", c.name()));
            }
        }
        v
    }

    /// Names and units of all element outputs (`element.output`).
    pub fn output_names(&self) -> Vec<OutputName> {
        let mut v = Vec::new();
        for f in &self.forces {
            for o in f.output_names() {
                v.push(OutputName::new(format!("{}.{}", f.name(), o.name), o.unit));
            }
        }
        v
    }

    /// Writes every element's outputs for the last evaluated state (length of
    /// [`Self::output_names`]).
    pub fn outputs_in_place(&self, out: &mut [f64]) {
        let mut ctx = self.force_context(self.last_t);
        let mut k = 0;
        for (i, (f, &n)) in self.forces.iter().zip(&self.output_counts).enumerate() {
            ctx.states = &self.z[self.state_offsets[i]..self.state_offsets[i + 1]];
            f.outputs_in_place(&ctx, &mut out[k..k + n]);
            k += n;
        }
    }

    fn force_context(&self, t: f64) -> ForceContext<'_> {
        ForceContext {
            t,
            q: &self.q,
            qdot: &self.qd,
            bodies: &self.bodies,
            kin: &self.kin,
            track: &self.track,
            reactions: &self.lambda_accepted,
            reaction_offsets: &self.reaction_offsets,
            row_active: &self.row_active,
            extra_offsets: &self.extra_bounds,
            states: &[],
        }
    }

    /// Builds the state vector `[q_state, qdot_state, z]` from the current
    /// full coordinates and internal states.
    pub fn state_from_coordinates_in_place(&self, x: &mut [f64]) {
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            x[k] = self.q[g];
            x[ns + k] = self.qd[g];
        }
        x[2 * ns..].copy_from_slice(&self.z);
    }

    /// Sets a body's coordinates and velocities (e.g. before [`Self::initial_state`]).
    pub fn set_body_state(&mut self, b: BodyHandle, q: [f64; 6], qd: [f64; 6]) {
        self.q[6 * b.0..6 * b.0 + 6].copy_from_slice(&q);
        self.qd[6 * b.0..6 * b.0 + 6].copy_from_slice(&qd);
    }

    /// Consistent initialisation at time `t0`: solves the dependent coordinates
    /// (Newton from the current values) and velocities of every cluster,
    /// evaluates accelerations and multipliers, stores them as the accepted
    /// step, and returns the integrator's initial state.
    pub fn initial_state(&mut self, t0: f64) -> Result<Vec<f64>, EngineError> {
        let mut x = vec![0.0; self.dim()];
        for k in 0..self.clusters.len() {
            self.solve_positions(k, t0, self.options.init_max_iter)?;
            self.solve_velocities(k, t0);
        }
        self.state_from_coordinates_in_place(&mut x);
        let mut dx = vec![0.0; x.len()];
        // Internal states start at rest for the initial configuration.
        self.relax_states = true;
        let r = self.evaluate(t0, &x, &mut dx, false);
        self.relax_states = false;
        r?;
        x[2 * self.state_coords.len()..].copy_from_slice(&self.z);
        self.accept_current(t0);
        self.x0.copy_from_slice(&x);
        // The evaluation above was at exactly this state.
        self.notify_accepted(t0, &x, true)?;
        Ok(x)
    }

    /// Quasi-static equilibrium: adjusts the coordinates `coords` (global
    /// indices of independent coordinates, e.g. a frame's z, roll, pitch) so
    /// that their accelerations vanish at time `t` with the current
    /// velocities, by Newton's method with a finite-difference Jacobian
    /// (set-up only; allocates). Returns the final max-norm of those
    /// accelerations. Follow with [`Self::initial_state`].
    pub fn static_equilibrium(
        &mut self,
        t: f64,
        coords: &[usize],
        tol: f64,
        max_iter: usize,
    ) -> Result<f64, EngineError> {
        let nc = coords.len();
        if nc == 0 {
            return Ok(0.0);
        }
        let ns = self.state_coords.len();
        let pos: Vec<usize> = coords
            .iter()
            .map(|&g| {
                self.state_coords
                    .iter()
                    .position(|&c| c == g)
                    .ok_or_else(|| {
                        invalid(
                            format!("static equilibrium coordinate {g}"),
                            "is not an independent coordinate",
                        )
                    })
            })
            .collect::<Result<_, _>>()?;
        let mut x = vec![0.0; self.dim()];
        let mut dx = vec![0.0; self.dim()];
        for k in 0..self.clusters.len() {
            self.solve_positions(k, t, self.options.init_max_iter)?;
            self.solve_velocities(k, t);
        }
        self.state_from_coordinates_in_place(&mut x);
        // Internal states at rest for each trial configuration.
        let mut acc = |sys: &mut Self, x: &[f64], out: &mut Vec<f64>| -> Result<(), EngineError> {
            sys.relax_states = true;
            let r = sys.evaluate(t, x, &mut dx, false);
            sys.relax_states = false;
            r?;
            out.clear();
            out.extend(pos.iter().map(|&p| dx[ns + p]));
            Ok(())
        };
        let mut f = Vec::with_capacity(nc);
        let mut fp = Vec::with_capacity(nc);
        let mut jac = vec![0.0; nc * nc];
        let mut piv = vec![0; nc];
        for _ in 0..max_iter {
            acc(self, &x, &mut f)?;
            let norm = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if norm <= tol {
                break;
            }
            for (j, &pj) in pos.iter().enumerate() {
                let h = 1e-7 * (1.0 + x[pj].abs());
                let old = x[pj];
                x[pj] = old + h;
                acc(self, &x, &mut fp)?;
                x[pj] = old;
                for i in 0..nc {
                    jac[i + j * nc] = (fp[i] - f[i]) / h;
                }
            }
            if lu_factor_in_place(&mut jac, nc, &mut piv).is_err() {
                return Err(EngineError::Singular {
                    time: t,
                    constraint: "static equilibrium".into(),
                    what: "acceleration Jacobian".into(),
                });
            }
            let mut d: Vec<f64> = f.iter().map(|v| -v).collect();
            lu_solve_in_place(&jac, nc, &piv, &mut d);
            for (j, &pj) in pos.iter().enumerate() {
                x[pj] += d[j];
            }
        }
        acc(self, &x, &mut f)?;
        Ok(f.iter().fold(0.0f64, |a, v| a.max(v.abs())))
    }

    /// The state returned by the last [`Self::initial_state`].
    pub fn initial_x(&self) -> &[f64] {
        &self.x0
    }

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

    fn accept_current(&mut self, t: f64) {
        self.q_acc.copy_from_slice(&self.q);
        self.qd_acc.copy_from_slice(&self.qd);
        self.qdd_acc.copy_from_slice(&self.qdd);
        self.lambda_accepted.copy_from_slice(&self.lambda);
        self.t_acc = t;
    }

    // ----- constraint pieces -----

    fn gather_constraint(&mut self, ci: usize) {
        let s = &mut self.slots[ci];
        for ((q, qd), &g) in s.q.iter_mut().zip(s.qd.iter_mut()).zip(&s.global) {
            *q = self.q[g];
            *qd = self.qd[g];
        }
    }

    /// Evaluates residuals of cluster `k` into `cluster.c`; returns the max-norm and the worst constraint.
    fn cluster_residual(&mut self, k: usize, t: f64) -> (f64, usize) {
        let mut worst = (0.0f64, usize::MAX);
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.gather_constraint(ci);
            let s = &mut self.slots[ci];
            let ctx = ConstraintContext {
                t,
                q: &s.q,
                qdot: &s.qd,
                track: &self.track,
            };
            self.constraints[ci].residual_in_place(&ctx, &mut s.c);
            let cl = &mut self.clusters[k];
            for (a, &i) in s.rows.iter().enumerate() {
                let v = s.c[i];
                cl.c[s.eq_offset + a] = v;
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

    /// Assembles `C_q` (and optionally `C_t`) of cluster `k` and factors `C_qD`.
    fn cluster_jacobian(&mut self, k: usize, t: f64, with_ct: bool) -> Result<(), EngineError> {
        {
            let cl = &mut self.clusters[k];
            cl.cq.fill(0.0);
        }
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.gather_constraint(ci);
            let s = &mut self.slots[ci];
            let ctx = ConstraintContext {
                t,
                q: &s.q,
                qdot: &s.qd,
                track: &self.track,
            };
            let con = &mut self.constraints[ci];
            con.jacobian_in_place(&ctx, &mut s.jac);
            if with_ct {
                con.time_derivative_in_place(&ctx, &mut s.ct);
            }
            let cl = &mut self.clusters[k];
            let m = cl.m;
            let ma = s.rows.len();
            if ma == s.m {
                // All rows active (`rows` is then 0..m): contiguous columns.
                for (src, &cj) in s.jac.chunks_exact(s.m).zip(&s.cluster_local) {
                    let dst = &mut cl.cq[cj * m + s.eq_offset..cj * m + s.eq_offset + ma];
                    for (d, v) in dst.iter_mut().zip(src) {
                        *d += v;
                    }
                }
            } else {
                for (src, &cj) in s.jac.chunks_exact(s.m).zip(&s.cluster_local) {
                    let dst = &mut cl.cq[cj * m + s.eq_offset..cj * m + s.eq_offset + ma];
                    for (d, &i) in dst.iter_mut().zip(&s.rows) {
                        *d += src[i];
                    }
                }
            }
            if with_ct {
                for (a, &i) in s.rows.iter().enumerate() {
                    cl.rhs[s.eq_offset + a] = s.ct[i];
                }
            }
        }
        if self.counting {
            self.stats.constraint_jacobian_evaluations += self.clusters[k].cons.len() as u64;
        }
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
    fn solve_positions(&mut self, k: usize, t: f64, max_iter: usize) -> Result<(), EngineError> {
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
            for (j, &dj) in cl.dep.iter().enumerate() {
                self.q[cl.coords[dj]] += cl.rhs[j];
            }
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
    fn solve_velocities(&mut self, k: usize, _t: f64) {
        let cl = &mut self.clusters[k];
        let m = cl.m;
        if m == 0 {
            return;
        }
        for i in 0..m {
            let mut s = cl.rhs[i];
            for &ij in &cl.ind {
                s += cl.cq[i + ij * m] * self.qd[cl.coords[ij]];
            }
            cl.rhs[i] = -s;
        }
        cl.solve_dependent();
        for (j, &dj) in cl.dep.iter().enumerate() {
            self.qd[cl.coords[dj]] = cl.rhs[j];
        }
    }

    fn cluster_gamma(&mut self, k: usize, t: f64) {
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.gather_constraint(ci);
            let s = &mut self.slots[ci];
            let ctx = ConstraintContext {
                t,
                q: &s.q,
                qdot: &s.qd,
                track: &self.track,
            };
            self.constraints[ci].gamma_in_place(&ctx, &mut s.scratch, &mut s.gamma);
            let cl = &mut self.clusters[k];
            for (a, &i) in s.rows.iter().enumerate() {
                cl.gamma[s.eq_offset + a] = s.gamma[i];
            }
        }
    }

    // ----- dynamics -----

    fn body_dynamics(&mut self, t: f64) -> Result<(), EngineError> {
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
            let mut mm = Matrix6::<f64>::zeros();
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
            self.gen_mass[b] = mm;
        }
        Ok(())
    }

    /// Reduced-system accelerations and multipliers of cluster `k` (partitioned form).
    fn cluster_accelerations_partitioned(&mut self, k: usize, t: f64) -> Result<(), EngineError> {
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
            self.qdd[6 * b..6 * b + 6].copy_from_slice(a.as_slice());
            return Ok(());
        }
        let cl = &mut self.clusters[k];
        let (n, m, ni) = (cl.n, cl.m, cl.ni);
        let nbc = cl.bodies.len();
        // Q of the cluster.
        cl.qv.fill(0.0);
        for (p, &b) in cl.bodies.iter().enumerate() {
            cl.qv[6 * p..6 * p + 6].copy_from_slice(self.gen_force[b].as_slice());
        }
        // B and c.
        cl.b.fill(0.0);
        cl.ctil.fill(0.0);
        for (kk, &ik) in cl.ind.iter().enumerate() {
            cl.b[ik + kk * n] = 1.0;
        }
        if m > 0 {
            for kk in 0..ni {
                let ik = cl.ind[kk];
                for (r, v) in cl.rhs[..m].iter_mut().zip(&cl.cq[ik * m..ik * m + m]) {
                    *r = -v;
                }
                cl.solve_dependent();
                for (j, &dj) in cl.dep.iter().enumerate() {
                    cl.b[dj + kk * n] = cl.rhs[j];
                }
            }
            cl.rhs[..m].copy_from_slice(&cl.gamma);
            cl.solve_dependent();
            for (j, &dj) in cl.dep.iter().enumerate() {
                cl.ctil[dj] = cl.rhs[j];
            }
        }
        // MB and Mc (M block-diagonal, zero on extras), with fixed-size 6x6 products.
        cl.mb.fill(0.0);
        cl.mc.fill(0.0);
        for (p, &b) in cl.bodies.iter().enumerate() {
            let mm = &self.gen_mass[b];
            let o = 6 * p;
            for kk in 0..ni {
                let v = Vector6::from_column_slice(&cl.b[o + kk * n..o + kk * n + 6]);
                cl.mb[o + kk * n..o + kk * n + 6].copy_from_slice((mm * v).as_slice());
            }
            if m > 0 {
                let v = Vector6::from_column_slice(&cl.ctil[o..o + 6]);
                cl.mc[o..o + 6].copy_from_slice((mm * v).as_slice());
            }
        }
        let nbody_rows = 6 * nbc;
        // Reduced system.
        for c2 in 0..ni {
            let mbc = &cl.mb[c2 * n..c2 * n + nbody_rows];
            for r2 in 0..ni {
                let bc = &cl.b[r2 * n..r2 * n + nbody_rows];
                cl.mred[r2 + c2 * ni] = bc.iter().zip(mbc).map(|(x, y)| x * y).sum();
            }
            let bc = &cl.b[c2 * n..c2 * n + nbody_rows];
            cl.red[c2] = bc
                .iter()
                .zip(&cl.qv[..nbody_rows])
                .zip(&cl.mc[..nbody_rows])
                .map(|((x, q), mc)| x * (q - mc))
                .sum();
        }
        if lu_factor_in_place(&mut cl.mred, ni, &mut cl.pivr).is_err() {
            return Err(EngineError::Singular {
                time: t,
                constraint: cluster_name(&self.constraints, &self.bodies, cl),
                what: "reduced mass matrix".into(),
            });
        }
        lu_solve_in_place(&cl.mred, ni, &cl.pivr, &mut cl.red);
        // qddot = B qdd_i + c
        for i in 0..n {
            let mut s = cl.ctil[i];
            for kk in 0..ni {
                s += cl.b[i + kk * n] * cl.red[kk];
            }
            self.qdd[cl.coords[i]] = s;
        }
        if m > 0 {
            // lambda: C_qD^T lambda = (Q - M qdd)_D, M qdd = MB qdd_i + Mc.
            for (j, &dj) in cl.dep.iter().enumerate() {
                let mut mq = cl.mc[dj];
                for kk in 0..ni {
                    mq += cl.mb[dj + kk * n] * cl.red[kk];
                }
                cl.rhs[j] = cl.qv[dj] - mq;
            }
            cl.solve_dependent_transpose();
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
    fn cluster_accelerations_index1(&mut self, k: usize, t: f64) -> Result<(), EngineError> {
        if self.clusters[k].m > 0 {
            self.cluster_jacobian_only(k, t);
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

    /// Assembles `C_q` of cluster `k` without factoring (index-1 form).
    fn cluster_jacobian_only(&mut self, k: usize, t: f64) {
        self.clusters[k].cq.fill(0.0);
        for idx in 0..self.clusters[k].cons.len() {
            let ci = self.clusters[k].cons[idx];
            self.gather_constraint(ci);
            let s = &mut self.slots[ci];
            let ctx = ConstraintContext {
                t,
                q: &s.q,
                qdot: &s.qd,
                track: &self.track,
            };
            self.constraints[ci].jacobian_in_place(&ctx, &mut s.jac);
            let cl = &mut self.clusters[k];
            let m = cl.m;
            let ma = s.rows.len();
            if ma == s.m {
                // All rows active (`rows` is then 0..m): contiguous columns.
                for (src, &cj) in s.jac.chunks_exact(s.m).zip(&s.cluster_local) {
                    let dst = &mut cl.cq[cj * m + s.eq_offset..cj * m + s.eq_offset + ma];
                    for (d, v) in dst.iter_mut().zip(src) {
                        *d += v;
                    }
                }
            } else {
                for (src, &cj) in s.jac.chunks_exact(s.m).zip(&s.cluster_local) {
                    let dst = &mut cl.cq[cj * m + s.eq_offset..cj * m + s.eq_offset + ma];
                    for (d, &i) in dst.iter_mut().zip(&s.rows) {
                        *d += src[i];
                    }
                }
            }
        }
        if self.counting {
            self.stats.constraint_jacobian_evaluations += self.clusters[k].cons.len() as u64;
        }
    }

    /// One full evaluation; `dxdt` receives `[qdot_state, qddot_state]`.
    fn evaluate(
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
        for (k, &g) in self.state_coords.iter().enumerate() {
            self.q[g] = x[k];
            self.qd[g] = x[ns + k];
        }
        if self.options.formulation == Formulation::Partitioned {
            let dt = t - self.t_acc;
            for k in 0..self.clusters.len() {
                if self.clusters[k].m == 0 {
                    continue;
                }
                if predict {
                    let cl = &self.clusters[k];
                    for &dj in &cl.dep {
                        let g = cl.coords[dj];
                        self.q[g] =
                            self.q_acc[g] + dt * (self.qd_acc[g] + 0.5 * dt * self.qdd_acc[g]);
                    }
                }
                self.solve_positions(k, t, self.options.newton_max_iter)?;
                self.solve_velocities(k, t);
            }
        }
        for b in 0..self.bodies.len() {
            self.kin[b].update(
                &self.track,
                &self.q[6 * b..6 * b + 6],
                &self.qd[6 * b..6 * b + 6],
            );
            self.wrenches.kin_rot[b] = self.kin[b].rotation;
        }
        self.wrenches.clear();
        {
            let ctx = ForceContext {
                t,
                q: &self.q,
                qdot: &self.qd,
                bodies: &self.bodies,
                kin: &self.kin,
                track: &self.track,
                reactions: &self.lambda_accepted,
                reaction_offsets: &self.reaction_offsets,
                row_active: &self.row_active,
                extra_offsets: &self.extra_bounds,
                states: &[],
            };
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
        for (k, &g) in self.state_coords.iter().enumerate() {
            dxdt[k] = self.qd[g];
            dxdt[ns + k] = self.qdd[g];
        }
        dxdt[2 * ns..].copy_from_slice(&self.wrenches.state_rates);
        self.last_t = t;
        Ok(())
    }

    /// Evaluates the force elements that own internal states (after the
    /// others, in [`Self::evaluate`]): reads their states from `z` (or sets
    /// them to rest when initialising) and collects their rates.
    fn evaluate_stateful_elements(&mut self, t: f64, z: &[f64]) -> Result<(), EngineError> {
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
        let ctx = ForceContext {
            t,
            q: &self.q,
            qdot: &self.qd,
            bodies: &self.bodies,
            kin: &self.kin,
            track: &self.track,
            reactions: &self.lambda_accepted,
            reaction_offsets: &self.reaction_offsets,
            row_active: &self.row_active,
            extra_offsets: &self.extra_bounds,
            states: &[],
        };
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

    /// Index-1 form: projects the coordinates of `x` onto `C = 0` (Newton on
    /// the dependent coordinates) and the velocities onto `C_q qdot + C_t = 0`.
    fn project_in_place(&mut self, t: f64, x: &mut [f64]) -> Result<(), EngineError> {
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            self.q[g] = x[k];
            self.qd[g] = x[ns + k];
        }
        for k in 0..self.clusters.len() {
            if self.clusters[k].m == 0 {
                continue;
            }
            self.solve_positions(k, t, self.options.newton_max_iter)?;
            self.solve_velocities(k, t);
        }
        self.state_from_coordinates_in_place(x);
        Ok(())
    }

    /// Arc lengths where the track frame's rate jumps ([`Track::frame_rate_joints`]).
    pub fn track_joints(&self) -> &[f64] {
        &self.track_joints
    }

    /// Velocity jump of a body crossing a track joint at `s_joint`: its six
    /// coordinate velocities are remapped so that its absolute velocity and
    /// angular velocity are continuous, `J(q, +) qdot+ = J(q, -) qdot-`
    /// (the sides being the track on either side of the joint, in the
    /// direction of travel). Only the state's (independent) velocities are
    /// written into `x`; dependent ones follow from the constraints at the next
    /// evaluation (for a constrained body that is a plastic impact on its
    /// constraints). Call with `x` evaluated at the crossing time (the body's
    /// `s` at the joint); the accepted step is updated to `(t, x)`.
    pub fn cross_track_joint_in_place(
        &mut self,
        t: f64,
        x: &mut [f64],
        body: BodyHandle,
    ) -> Result<(), EngineError> {
        self.evaluate_for_output(t, x)?;
        let b = body.0;
        let q: [f64; 6] = std::array::from_fn(|i| self.q[6 * b + i]);
        let qd: [f64; 6] = std::array::from_fn(|i| self.qd[6 * b + i]);
        let (before, after) = if qd[0] >= 0.0 {
            (self.track.point_before(q[0]), self.track.point(q[0]))
        } else {
            (self.track.point(q[0]), self.track.point_before(q[0]))
        };
        let mut km = BodyKinematics::default();
        let mut kp = BodyKinematics::default();
        km.update_with_point(before, &q, &qd);
        kp.update_with_point(after, &q, &qd);
        let mut jp = Matrix6::<f64>::zeros();
        let mut vm = Vector6::<f64>::zeros();
        for j in 0..6 {
            for i in 0..3 {
                jp[(i, j)] = kp.jv[(i, j)];
                jp[(3 + i, j)] = kp.jw[(i, j)];
            }
        }
        vm.fixed_rows_mut::<3>(0).copy_from(&km.velocity);
        vm.fixed_rows_mut::<3>(3).copy_from(&km.omega_body);
        let qdp = jp.lu().solve(&vm).ok_or_else(|| EngineError::Singular {
            time: t,
            constraint: self.bodies[b].name.clone(),
            what: "velocity Jacobian at a track joint".into(),
        })?;
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            if g >= 6 * b && g < 6 * b + 6 {
                x[ns + k] = qdp[g - 6 * b];
            }
        }
        self.evaluate_for_output(t, x)?;
        self.accept_current(t);
        Ok(())
    }

    /// Replaces the accepted step by `(t, x)` (after an external change of the
    /// state, e.g. an integrator restart).
    pub fn accept_state(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        self.evaluate_for_output(t, x)?;
        self.accept_current(t);
        self.notify_accepted(t, x, true)
    }

    /// Calls [`ForceElement::step_accepted`] of the elements that use it with
    /// the accepted state `(t, x)` (after [`Self::accept_current`]). With
    /// `current` the system's coordinates and kinematics are those of `x`;
    /// otherwise, unless the last evaluation was exactly `(t, x)`, the
    /// dependent coordinates, velocities and body kinematics are brought to
    /// `x` first (no forces, accelerations or multipliers: those of the
    /// last evaluation stay, and so does the accepted step of the system's
    /// own predictions, so an element that only observes changes nothing).
    fn notify_accepted(&mut self, t: f64, x: &[f64], current: bool) -> Result<(), EngineError> {
        if self.hook_elements.is_empty() {
            return Ok(());
        }
        let exact = current || (self.last_valid && self.last_t == t && self.last_x[..] == x[..]);
        if !exact {
            self.stats.hook_evaluations += 1;
            self.last_valid = false;
            self.kinematics_at(t, x)?;
        }
        self.stats.hook_calls += 1;
        let ctx = ForceContext {
            t,
            q: &self.q,
            qdot: &self.qd,
            bodies: &self.bodies,
            kin: &self.kin,
            track: &self.track,
            reactions: &self.lambda_accepted,
            reaction_offsets: &self.reaction_offsets,
            row_active: &self.row_active,
            extra_offsets: &self.extra_bounds,
            states: &[],
        };
        for &i in &self.hook_elements {
            let c = ForceContext {
                states: &self.z[self.state_offsets[i]..self.state_offsets[i + 1]],
                ..ctx
            };
            self.forces[i].step_accepted(&c);
        }
        Ok(())
    }

    /// Coordinates, velocities, internal states and body kinematics at the
    /// state `x` (Newton on the dependent coordinates from their current
    /// values), without forces.
    fn kinematics_at(&mut self, t: f64, x: &[f64]) -> Result<(), EngineError> {
        let ns = self.state_coords.len();
        for (k, &g) in self.state_coords.iter().enumerate() {
            self.q[g] = x[k];
            self.qd[g] = x[ns + k];
        }
        self.z.copy_from_slice(&x[2 * ns..]);
        if self.options.formulation == Formulation::Partitioned {
            for k in 0..self.clusters.len() {
                if self.clusters[k].m == 0 {
                    continue;
                }
                self.solve_positions(k, t, self.options.newton_max_iter)?;
                self.solve_velocities(k, t);
            }
        }
        for b in 0..self.bodies.len() {
            self.kin[b].update(
                &self.track,
                &self.q[6 * b..6 * b + 6],
                &self.qd[6 * b..6 * b + 6],
            );
            self.wrenches.kin_rot[b] = self.kin[b].rotation;
        }
        self.last_t = t;
        Ok(())
    }

    fn record_error(&mut self, e: EngineError) -> RhsError {
        let r = e.to_rhs_error();
        self.last_error = Some(e);
        r
    }
}

impl OdeProblem for System {
    fn dim(&self) -> usize {
        2 * self.state_coords.len() + self.z.len()
    }

    fn rhs_in_place(&mut self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        self.last_valid = false;
        match self.evaluate(t, x, dxdt, true) {
            Ok(()) => {
                self.last_x.copy_from_slice(x);
                self.last_valid = true;
                Ok(())
            }
            Err(e) => Err(self.record_error(e)),
        }
    }

    fn sparsity(&self) -> Option<SparsityPattern> {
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

    fn step_accepted(&mut self, t: f64, x: &mut [f64]) -> Result<bool, RhsError> {
        self.stats.accepted_steps += 1;
        let mut changed = false;
        if self.options.formulation == Formulation::FullIndex1 && !self.lambda.is_empty() {
            if let Err(e) = self.project_in_place(t, x) {
                return Err(self.record_error(e));
            }
            changed = true;
            self.last_valid = false;
        }
        let same = self.last_valid
            && self.last_t == t
            && (!self.options.exact_accepted_state || self.last_x.as_slice() == &x[..]);
        if !same {
            self.stats.accept_evaluations += 1;
            let mut dx = std::mem::take(&mut self.dx_scratch);
            let r = self.evaluate(t, x, &mut dx, true);
            self.dx_scratch = dx;
            if let Err(e) = r {
                return Err(self.record_error(e));
            }
            self.last_x.copy_from_slice(x);
            self.last_valid = true;
        }
        self.accept_current(t);
        if let Err(e) = self.notify_accepted(t, x, false) {
            return Err(self.record_error(e));
        }
        Ok(changed)
    }
}

#[cfg(test)]
mod tests {
    use crate::{
        BodyHandle, Constraint, ConstraintContext, Coord, Gravity, LocalCoord,
        PrescribedCoordinate, RigidBody, SystemBuilder,
    };
    use wheel_rail::track::TrackBuilder;

    /// `z - a sin(k s) = 0`: a wavy rail under a body whose `s` is driven, so
    /// the constraint couples to the eliminated unit row of the driving
    /// constraint (dependent z).
    struct WavyRail {
        bodies: [BodyHandle; 1],
        dep: [LocalCoord; 1],
        a: f64,
        k: f64,
    }

    impl Constraint for WavyRail {
        fn name(&self) -> &str {
            "wavy rail"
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
        fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]) {
            c[0] = ctx.q[2] - self.a * (self.k * ctx.q[0]).sin();
        }
        fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
            jac[..6].fill(0.0);
            jac[0] = -self.a * self.k * (self.k * ctx.q[0]).cos();
            jac[2] = 1.0;
        }
    }

    /// The driving row is eliminated from the cluster factorisation
    /// ([`Constraint::has_unit_jacobian_row`](crate::Constraint::has_unit_jacobian_row)); with a constraint coupled to the
    /// driven `s`, positions, velocities, accelerations and both multipliers
    /// must still be the analytic ones: z = a sin(k s), zdd = -a k^2 V^2 sin(k s),
    /// lambda_w = -m (g + zdd), lambda_d = a k cos(k s) lambda_w (Eq. 13 signs:
    /// M qdd = Q - C_q^T lambda).
    #[test]
    fn eliminated_driving_row_keeps_the_analytic_motion_and_reactions() {
        let (m, v, a, k, g, s0) = (800.0, 12.0, 0.01, 0.7, 9.81, 3.0);
        let track = TrackBuilder::new().tangent(500.0).build().unwrap();
        let mut b = SystemBuilder::new(track);
        let body = b.add_body(
            RigidBody::new("cart", m, [10.0, 20.0, 30.0]),
            [s0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [v, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        b.add_force(Gravity::standard(vec![body]));
        // Driving first: the engine must reorder it behind the coupled row.
        let drive = b.add_constraint(PrescribedCoordinate::driving(body, s0, v));
        let wavy = b.add_constraint(WavyRail {
            bodies: [body],
            dep: [LocalCoord::Body {
                slot: 0,
                coord: Coord::Z,
            }],
            a,
            k,
        });
        let mut sys = b.build().unwrap();
        let x0 = sys.initial_state(0.0).unwrap();
        for t in [0.0, 0.37] {
            sys.evaluate_for_output(t, &x0).unwrap();
            let s = s0 + v * t;
            let (sn, cs) = (k * s).sin_cos();
            let (q, qd, qdd) = (sys.q(), sys.qdot(), sys.qddot());
            assert!((q[0] - s).abs() < 1e-12, "s {} vs {s}", q[0]);
            assert!((q[2] - a * sn).abs() < 1e-12, "z {}", q[2]);
            assert!((qd[0] - v).abs() < 1e-12 && (qd[2] - a * k * v * cs).abs() < 1e-10);
            let zdd = -a * k * k * v * v * sn;
            assert!(
                qdd[0].abs() < 1e-9 && (qdd[2] - zdd).abs() < 1e-8,
                "qdd {qdd:?}"
            );
            let lw = -m * (g + zdd);
            let lam_w = sys.reactions(wavy)[0];
            let lam_d = sys.reactions(drive)[0];
            assert!(
                (lam_w - lw).abs() < 1e-8 * m * g,
                "lambda_w {lam_w} vs {lw}"
            );
            let ld = a * k * cs * lw;
            assert!(
                (lam_d - ld).abs() < 1e-8 * m * g,
                "lambda_d {lam_d} vs {ld}"
            );
        }
    }
}
