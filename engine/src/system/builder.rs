//! The [`SystemBuilder`] and the assembly of a [`System`]: validation of
//! bodies, force elements and constraints, the clusters, the constraint
//! slots, the initial coordinates and every work buffer (allocated once here).

use nalgebra::{Matrix6, Vector6};
use wheel_rail::track::Track;

use super::clustering::form_clusters;
use super::unilateral::UnilateralRow;
use super::workspace::{Cluster, ConstraintSlot};
use super::{EngineStats, System, SystemOptions, invalid};
use crate::body::{BodyHandle, BodyKinematics, RigidBody, body_coords};
use crate::constraint::{Constraint, ConstraintHandle, ConstraintScratch};
use crate::error::EngineError;
use crate::force::{BodyWrenches, ForceElement, ForceHandle};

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

impl System {
    pub(super) fn from_builder(bld: SystemBuilder) -> Result<Self, EngineError> {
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
        // Validate constraints.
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
        }
        let (clusters_bodies, cluster_cons) = form_clusters(nb, &constraints);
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
                coords.extend(body_coords(b));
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
                    global.extend(body_coords(b.0));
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
                    jac_scatter: Vec::with_capacity(mc * nl),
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
            q[body_coords(b)].copy_from_slice(&q0[b]);
            qd[body_coords(b)].copy_from_slice(&qd0[b]);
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
            state_offsets,
            z: vec![0.0; nz],
            relax_states: false,
            hook_elements,
        };
        sys.layout()?;
        Ok(sys)
    }
}
