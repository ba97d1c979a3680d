//! Work buffers allocated at build time: per constraint its maps and
//! evaluation buffers, per cluster its dense matrices, with the
//! factorisation of `C_qD` (unit rows eliminated) and its solves.

use integrators::linalg::{lu_factor_in_place, lu_solve_in_place, lu_solve_transpose_in_place};

use nalgebra::{Matrix6, Vector6};

use super::Formulation;
use crate::constraint::ConstraintScratch;

/// Sizes of a cluster's dense kernels: `n` coordinates (`nb` of them body
/// coordinates), `m` equations of which the first `mr` are factored (the
/// rest unit rows), `ni = n - m` independent coordinates. [`Fixed`] gives
/// them as constants for the common cluster shapes, so that the compiler
/// unrolls the small loops and drops their bounds checks; [`Dyn`] holds
/// them at run time. The kernels do the same arithmetic in the same order
/// with either, so the results are bit-identical.
pub(super) trait Dims: Copy {
    fn n(self) -> usize;
    fn m(self) -> usize;
    fn mr(self) -> usize;
    fn nb(self) -> usize;
    #[inline(always)]
    fn ni(self) -> usize {
        self.n() - self.m()
    }
}

/// Cluster sizes known at compile time (see [`Dims`]).
#[derive(Clone, Copy)]
pub(super) struct Fixed<const N: usize, const M: usize, const MR: usize, const NB: usize>;

impl<const N: usize, const M: usize, const MR: usize, const NB: usize> Dims
    for Fixed<N, M, MR, NB>
{
    #[inline(always)]
    fn n(self) -> usize {
        N
    }
    #[inline(always)]
    fn m(self) -> usize {
        M
    }
    #[inline(always)]
    fn mr(self) -> usize {
        MR
    }
    #[inline(always)]
    fn nb(self) -> usize {
        NB
    }
}

/// Cluster sizes known at run time (see [`Dims`]).
#[derive(Clone, Copy)]
pub(super) struct Dyn {
    n: usize,
    m: usize,
    mr: usize,
    nb: usize,
}

impl Dims for Dyn {
    #[inline(always)]
    fn n(self) -> usize {
        self.n
    }
    #[inline(always)]
    fn m(self) -> usize {
        self.m
    }
    #[inline(always)]
    fn mr(self) -> usize {
        self.mr
    }
    #[inline(always)]
    fn nb(self) -> usize {
        self.nb
    }
}

/// Calls `$cl.$kernel($d, args...)` with the cluster's sizes as [`Fixed`]
/// constants for the shapes listed (a wheelset with its KEC constraint,
/// two inertia-free extras, with and without a driving row), as [`Dyn`]
/// otherwise.
macro_rules! with_dims {
    ($cl:expr, $kernel:ident ( $($arg:expr),* )) => {{
        let cl = $cl;
        match (cl.n, cl.m, cl.mr, 6 * cl.bodies.len()) {
            (8, 5, 4, 6) => cl.$kernel(Fixed::<8, 5, 4, 6> $(, $arg)*),
            (8, 4, 4, 6) => cl.$kernel(Fixed::<8, 4, 4, 6> $(, $arg)*),
            (n, m, mr, nb) => cl.$kernel(Dyn { n, m, mr, nb } $(, $arg)*),
        }
    }};
}

/// Per-constraint maps and buffers.
pub(super) struct ConstraintSlot {
    /// Local index -> global q index.
    pub(super) global: Vec<usize>,
    /// Local index -> cluster-local index.
    pub(super) cluster_local: Vec<usize>,
    /// Offset of its first active equation in the cluster's equations.
    pub(super) eq_offset: usize,
    /// Number of equations (active or not: its multipliers' count).
    pub(super) m: usize,
    /// Its active equations (all unless a unilateral row is released).
    pub(super) rows: Vec<usize>,
    /// `(index in jac, index in the cluster's cq)` of every active Jacobian
    /// entry, in `jac`'s column-major order (set with the cluster layout).
    pub(super) jac_scatter: Vec<(usize, usize)>,
    pub(super) q: Vec<f64>,
    pub(super) qd: Vec<f64>,
    pub(super) c: Vec<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) ct: Vec<f64>,
    pub(super) gamma: Vec<f64>,
    pub(super) scratch: ConstraintScratch,
}

/// A set of bodies linked by constraints, with its own dense work buffers.
pub(super) struct Cluster {
    pub(super) bodies: Vec<usize>,
    /// Cluster-local -> global q index (bodies' 6 each, then extras).
    pub(super) coords: Vec<usize>,
    pub(super) cons: Vec<usize>,
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) ni: usize,
    /// Cluster-local indices of dependent coordinates (equation order).
    pub(super) dep: Vec<usize>,
    /// Global q indices of the dependent coordinates (equation order).
    pub(super) dep_global: Vec<usize>,
    /// Cluster-local indices of independent coordinates.
    pub(super) ind: Vec<usize>,
    pub(super) c: Vec<f64>,
    pub(super) cq: Vec<f64>,
    /// Equations (= dependent indices) `mr..m` have a unit Jacobian row
    /// ([`Constraint::has_unit_jacobian_row`](crate::Constraint::has_unit_jacobian_row)) and are eliminated: `lu`
    /// factors `C_qD[..mr, ..mr]` only.
    pub(super) mr: usize,
    /// `C_qD[..mr, mr..m]` at the factorisation, `mr x (m - mr)` column-major.
    pub(super) coupling: Vec<f64>,
    pub(super) lu: Vec<f64>,
    pub(super) piv: Vec<usize>,
    pub(super) rhs: Vec<f64>,
    pub(super) gamma: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) mb: Vec<f64>,
    pub(super) mc: Vec<f64>,
    pub(super) ctil: Vec<f64>,
    pub(super) qv: Vec<f64>,
    pub(super) mred: Vec<f64>,
    pub(super) pivr: Vec<usize>,
    pub(super) red: Vec<f64>,
    pub(super) aug: Vec<f64>,
    pub(super) piva: Vec<usize>,
    pub(super) auxa: Vec<f64>,
    /// Whether `lu` holds a factorisation of `C_qD` at a recent state.
    pub(super) lu_valid: bool,
    /// `lu`, `piv`, `coupling` and `lu_valid` kept across an evaluation for
    /// outputs ([`Cluster::stash_factorisation`]): the simplified Newton of
    /// the next evaluation starts from the factorisation the dynamics left,
    /// whatever the output interval.
    stash: FactorStash,
}

/// See [`Cluster::stash_factorisation`].
#[derive(Debug, Clone, Default)]
struct FactorStash {
    lu: Vec<f64>,
    piv: Vec<usize>,
    coupling: Vec<f64>,
    lu_valid: bool,
}

impl Cluster {
    /// A cluster of `bodies` with local coordinates `coords` and constraints
    /// `cons`; its equation layout is set by [`Cluster::set_layout`].
    pub(super) fn new(bodies: Vec<usize>, coords: Vec<usize>, cons: Vec<usize>) -> Self {
        let n = coords.len();
        Self {
            bodies,
            coords,
            cons,
            n,
            m: 0,
            ni: 0,
            dep: Vec::new(),
            dep_global: Vec::new(),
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
            stash: FactorStash::default(),
        }
    }

    /// Keeps the factorisation of `C_qD` (and whether it is valid) aside,
    /// for [`Cluster::restore_factorisation`] (buffers sized by
    /// [`Cluster::set_layout`]: no allocation).
    pub(super) fn stash_factorisation(&mut self) {
        let s = &mut self.stash;
        s.lu.copy_from_slice(&self.lu);
        s.piv.copy_from_slice(&self.piv);
        s.coupling.copy_from_slice(&self.coupling);
        s.lu_valid = self.lu_valid;
    }

    /// Puts back the factorisation kept by [`Cluster::stash_factorisation`].
    pub(super) fn restore_factorisation(&mut self) {
        let s = &self.stash;
        self.lu.copy_from_slice(&s.lu);
        self.piv.copy_from_slice(&s.piv);
        self.coupling.copy_from_slice(&s.coupling);
        self.lu_valid = s.lu_valid;
    }

    /// Sets `m` active equations (the first `mr` not unit rows) with the
    /// cluster-local dependent coordinates `dep`, and sizes the buffers.
    pub(super) fn set_layout(
        &mut self,
        m: usize,
        mr: usize,
        dep: Vec<usize>,
        formulation: Formulation,
    ) {
        let n = self.n;
        let ind: Vec<usize> = (0..n).filter(|i| !dep.contains(i)).collect();
        let ni = ind.len();
        let na = n + m;
        self.m = m;
        self.mr = mr;
        self.dep_global = dep.iter().map(|&d| self.coords[d]).collect();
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
        // B = [I; -C_qD^-1 C_qI]: the unit entries of the independent rows
        // are set here once, the kernel writes the dependent rows.
        self.b = vec![0.0; n * ni];
        for (bc, &ik) in self.b.chunks_exact_mut(n).zip(&self.ind) {
            bc[ik] = 1.0;
        }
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
        self.stash = FactorStash {
            lu: self.lu.clone(),
            piv: self.piv.clone(),
            coupling: self.coupling.clone(),
            lu_valid: false,
        };
    }

    /// Factors `C_qD` (columns `dep` of `cq`) with its unit rows eliminated:
    /// `C_qD = [[A, B], [0, I]]` (rows and columns `..mr`, then `mr..m`), so
    /// only `A` is LU-factored and `B` is kept in `coupling`. Returns the
    /// failing pivot on a singular `A`.
    #[inline]
    pub(super) fn factor_dependent(&mut self) -> Result<(), usize> {
        with_dims!(self, factor_dependent_in())
    }

    #[inline(always)]
    fn factor_dependent_in<D: Dims>(&mut self, d: D) -> Result<(), usize> {
        let (m, mr) = (d.m(), d.mr());
        if mr == 0 {
            // Unit rows only: C_qD = I.
            return Ok(());
        }
        let (lu, coupling, cq) = (
            &mut self.lu[..mr * mr],
            &mut self.coupling[..mr * (m - mr)],
            &self.cq,
        );
        for (dst, &dj) in lu.chunks_exact_mut(mr).zip(&self.dep[..mr]) {
            dst.copy_from_slice(&cq[dj * m..dj * m + mr]);
        }
        for (dst, &dj) in coupling.chunks_exact_mut(mr).zip(&self.dep[mr..m]) {
            dst.copy_from_slice(&cq[dj * m..dj * m + mr]);
        }
        lu_factor_in_place(lu, d.mr(), &mut self.piv[..mr])
    }

    /// Solves `C_qD x = r` in place on `rhs[..m]` (equation-indexed `r`,
    /// dependent-indexed `x`): `x_u = r_u`, `A x_a = r_a - B x_u`.
    #[inline]
    pub(super) fn solve_dependent(&mut self) {
        with_dims!(self, solve_dependent_in())
    }

    #[inline(always)]
    fn solve_dependent_in<D: Dims>(&mut self, d: D) {
        let (m, mr) = (d.m(), d.mr());
        if mr == 0 {
            return;
        }
        let (head, tail) = self.rhs[..m].split_at_mut(mr);
        for (col, &xu) in self.coupling[..mr * (m - mr)]
            .chunks_exact(mr)
            .zip(tail.iter())
        {
            for (r, c) in head.iter_mut().zip(col) {
                *r -= c * xu;
            }
        }
        lu_solve_in_place(&self.lu[..mr * mr], d.mr(), &self.piv[..mr], head);
    }

    /// Solves `C_qD^T y = r` in place on `rhs[..m]`: `A^T y_a = r_a`,
    /// `y_u = r_u - B^T y_a`.
    #[inline(always)]
    fn solve_dependent_transpose_in<D: Dims>(&mut self, d: D) {
        let (m, mr) = (d.m(), d.mr());
        if mr == 0 {
            return;
        }
        let (head, tail) = self.rhs[..m].split_at_mut(mr);
        lu_solve_transpose_in_place(&self.lu[..mr * mr], d.mr(), &self.piv[..mr], head);
        for (col, yu) in self.coupling[..mr * (m - mr)]
            .chunks_exact(mr)
            .zip(tail.iter_mut())
        {
            let s: f64 = col.iter().zip(head.iter()).map(|(c, y)| c * y).sum();
            *yu -= s;
        }
    }

    /// Dependent velocities `C_qD qdot_D = -(C_t + C_qI qdot_I)` in place
    /// on `rhs[..m]` (which holds `C_t`), with the full velocities `qd`.
    pub(super) fn dependent_velocities(&mut self, qd: &[f64]) {
        with_dims!(self, dependent_velocities_in(qd))
    }

    fn dependent_velocities_in<D: Dims>(&mut self, d: D, qd: &[f64]) {
        let (m, ni) = (d.m(), d.ni());
        // Column by column over C_qI: each row still adds its terms in the
        // order of `ind`, over contiguous slices.
        let rhs = &mut self.rhs[..m];
        for &ij in &self.ind[..ni] {
            let v = qd[self.coords[ij]];
            for (r, c) in rhs.iter_mut().zip(&self.cq[ij * m..ij * m + m]) {
                *r += c * v;
            }
        }
        for r in rhs.iter_mut() {
            *r = -*r;
        }
        self.solve_dependent_in(d);
    }

    /// The partitioned form's accelerations (module docs of `system`, step
    /// 3) from the bodies' generalised forces and masses and the cluster's
    /// `C_q`, `gamma` and `C_qD` factorisation: leaves `qddot` (cluster
    /// order) in `ctil` and, with equations, the multipliers (equation
    /// order) in `rhs[..m]`. `false` on a singular reduced mass matrix.
    pub(super) fn reduced_accelerations(
        &mut self,
        gen_force: &[Vector6<f64>],
        gen_mass: &[Matrix6<f64>],
    ) -> bool {
        with_dims!(self, reduced_accelerations_in(gen_force, gen_mass))
    }

    fn reduced_accelerations_in<D: Dims>(
        &mut self,
        d: D,
        gen_force: &[Vector6<f64>],
        gen_mass: &[Matrix6<f64>],
    ) -> bool {
        let (n, m, ni, nb) = (d.n(), d.m(), d.ni(), d.nb());
        // Q of the cluster (zero on the extras, never written).
        for (dst, &b) in self.qv[..nb].chunks_exact_mut(6).zip(&self.bodies) {
            dst.copy_from_slice(gen_force[b].as_slice());
        }
        // B (its independent rows set with the layout) and c.
        self.ctil[..n].fill(0.0);
        if m > 0 {
            for kk in 0..ni {
                let ik = self.ind[kk];
                for (r, v) in self.rhs[..m].iter_mut().zip(&self.cq[ik * m..ik * m + m]) {
                    *r = -v;
                }
                self.solve_dependent_in(d);
                let bc = &mut self.b[kk * n..kk * n + n];
                for (&dj, &x) in self.dep[..m].iter().zip(&self.rhs[..m]) {
                    bc[dj] = x;
                }
            }
            self.rhs[..m].copy_from_slice(&self.gamma[..m]);
            self.solve_dependent_in(d);
            let ctil = &mut self.ctil[..n];
            for (&dj, &x) in self.dep[..m].iter().zip(&self.rhs[..m]) {
                ctil[dj] = x;
            }
        }
        // MB and Mc (M block-diagonal, zero on extras), with fixed-size 6x6 products.
        let (b, mb, mc, ctil) = (
            &self.b[..n * ni],
            &mut self.mb[..n * ni],
            &mut self.mc[..n],
            &self.ctil[..n],
        );
        // MB is zero on the extras (never written), Mc accumulates M qdd below.
        mc.fill(0.0);
        for (p, &bi) in self.bodies.iter().enumerate() {
            let mm = &gen_mass[bi];
            let o = 6 * p;
            for (bc, mbc) in b.chunks_exact(n).zip(mb.chunks_exact_mut(n)) {
                let v = Vector6::from_column_slice(&bc[o..o + 6]);
                mbc[o..o + 6].copy_from_slice((mm * v).as_slice());
            }
            if m > 0 {
                let v = Vector6::from_column_slice(&ctil[o..o + 6]);
                mc[o..o + 6].copy_from_slice((mm * v).as_slice());
            }
        }
        // Reduced system.
        let (mred, red) = (&mut self.mred[..ni * ni], &mut self.red[..ni]);
        for ((mbc, bc2), (mredc, rc)) in mb
            .chunks_exact(n)
            .zip(b.chunks_exact(n))
            .zip(mred.chunks_exact_mut(ni).zip(red.iter_mut()))
        {
            for (x, bc) in mredc.iter_mut().zip(b.chunks_exact(n)) {
                *x = bc[..nb].iter().zip(&mbc[..nb]).map(|(x, y)| x * y).sum();
            }
            *rc = bc2[..nb]
                .iter()
                .zip(&self.qv[..nb])
                .zip(&mc[..nb])
                .map(|((x, q), mc)| x * (q - mc))
                .sum();
        }
        if lu_factor_in_place(mred, d.ni(), &mut self.pivr[..ni]).is_err() {
            return false;
        }
        lu_solve_in_place(mred, d.ni(), &self.pivr[..ni], red);
        // qddot = B qdd_i + c, accumulated column by column in c (no longer
        // needed), each row adding its terms in the order of the columns.
        let ctil = &mut self.ctil[..n];
        for (bc, &r) in b.chunks_exact(n).zip(red.iter()) {
            for (c, x) in ctil.iter_mut().zip(bc) {
                *c += x * r;
            }
        }
        if m > 0 {
            // lambda: C_qD^T lambda = (Q - M qdd)_D, M qdd = MB qdd_i + Mc
            // (accumulated in Mc like qdd above).
            for (mbc, &r) in mb.chunks_exact(n).zip(red.iter()) {
                for (c, x) in mc.iter_mut().zip(mbc) {
                    *c += x * r;
                }
            }
            for (rj, &dj) in self.rhs[..m].iter_mut().zip(&self.dep[..m]) {
                *rj = self.qv[dj] - mc[dj];
            }
            self.solve_dependent_transpose_in(d);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::{
        BodyHandle, Constraint, ConstraintContext, Coord, Gravity, LocalCoord,
        PrescribedCoordinate, RigidBody, SystemBuilder,
    };
    use wheel_rail::track::TrackBuilder;

    /// The reduced-acceleration kernel of a KEC-wheelset-shaped cluster (one
    /// body, two inertia-free extras, four coupled equations and one unit
    /// row): with compile-time and run-time sizes the results are the same
    /// bits, and they solve the augmented system `[M C_q^T; C_q 0] [qdd;
    /// lambda] = [Q; gamma]` (a second method: nalgebra's dense LU of the
    /// whole 13 x 13 system).
    #[test]
    fn fixed_and_runtime_sizes_give_the_same_accelerations_as_the_augmented_system() {
        use super::{Cluster, Dyn, Fixed, Formulation};
        use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let (n, m, mr) = (8, 5, 4);
        let mut cl = Cluster::new(vec![0], (0..n).collect(), Vec::new());
        // Dependent: both extras, z, roll, then the driven s (the unit row).
        let dep = vec![6, 7, 2, 3, 0];
        cl.set_layout(m, mr, dep.clone(), Formulation::Partitioned);
        for j in 0..n {
            for i in 0..mr {
                cl.cq[j * m + i] = rnd() + if dep[i] == j { 2.0 } else { 0.0 };
            }
        }
        cl.cq[dep[4] * m + 4] = 1.0;
        for g in cl.gamma.iter_mut() {
            *g = rnd();
        }
        let a = Matrix6::from_fn(|_, _| rnd());
        let mass = [a * a.transpose() + Matrix6::identity() * 3.0];
        let force = [Vector6::from_fn(|_, _| 100.0 * rnd())];
        cl.factor_dependent().unwrap();
        assert!(cl.reduced_accelerations_in(Fixed::<8, 5, 4, 6>, &force, &mass));
        let (qdd, lam) = (cl.ctil.clone(), cl.rhs[..m].to_vec());
        assert!(cl.reduced_accelerations_in(Dyn { n, m, mr, nb: 6 }, &force, &mass));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&qdd), bits(&cl.ctil));
        assert_eq!(bits(&lam), bits(&cl.rhs[..m]));
        let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
        let mut rhs = DVector::<f64>::zeros(n + m);
        for i in 0..6 {
            for j in 0..6 {
                aug[(i, j)] = mass[0][(i, j)];
            }
            rhs[i] = force[0][i];
        }
        for j in 0..n {
            for i in 0..m {
                aug[(n + i, j)] = cl.cq[j * m + i];
                aug[(j, n + i)] = cl.cq[j * m + i];
            }
        }
        for i in 0..m {
            rhs[n + i] = cl.gamma[i];
        }
        let x = aug.lu().solve(&rhs).unwrap();
        for i in 0..n {
            assert!(
                (qdd[i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()),
                "qdd {i}: {} vs {}",
                qdd[i],
                x[i]
            );
        }
        for i in 0..m {
            let l = x[n + i];
            assert!(
                (lam[i] - l).abs() < 1e-9 * (1.0 + l.abs()),
                "lambda {i}: {} vs {l}",
                lam[i]
            );
        }
    }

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
