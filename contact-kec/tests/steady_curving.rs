//! Issue 17, "stationary yaw": is the KEC wheelset's stationary state on
//! R = 100 m (scenarios/wheelset_r100.toml: y = -5.524 mm, yaw +0.062 mrad)
//! right? A quasi-static balance of the KEC wheelset, written here from the
//! Newton-Euler equations of the steady curving motion and independent of the
//! engine and of `KecCreepForce`, decides it.
//!
//! # The quasi-static KEC wheelset
//!
//! A steady state is a lateral position y, a yaw (relative to the track) and
//! a spin w about the axle, constant in the track frame that turns at
//! Omega = V/R about the vertical. For given (y, yaw, w):
//!
//! 1. Eq. 9 gives (zbar, roll, s^lk, s^rk) (the crate's Newton; the
//!    constraint geometry is not in question here).
//! 2. The KEC reaction is the generalised force `-C_q^T lambda` on y, z,
//!    roll, s^lk, s^rk: a force (0, Q_y, Q_z) in track axes at the centre and
//!    a torque Q_roll about the roll axis Rz(yaw) e_x (it has no component on
//!    the axle or the vertical). The creep forces use the normal forces of
//!    Eq. 11/12 from the same lambda (the paper's Sect. 6 scheme at a steady
//!    state, where the previous step's lambda is the current one).
//! 3. Creepages are computed here from the rigid-body motion: the wheel's
//!    material point at the real contact point moves with
//!    `v = V (1 - y/R) e_x + omega x arm`, `omega = Omega e_z + w a` (a the
//!    rolled, yawed axle); the
//!    rail is fixed. Patch axes from the rotated rail normal and the wheelset's
//!    rolling direction. Hertz (with the 1 1/m floor on the relative lateral
//!    curvature, as the element) and Polach give the tangential forces.
//! 4. Equations (generalised, with the steady accelerations): z, roll
//!    (gyroscopic `(Omega e_z x H) . e_roll`), s^lk, s^rk (massless: no
//!    generalised force) give lambda for the current creep wrench (fixed
//!    point, the creep depends on lambda through the normal forces); the
//!    remaining ones are the residuals: lateral `F_y + Q_y = m Omega^2 (R -
//!    y)`, free rolling `T . a = 0` and yaw `T . e_z = 0` (`(Omega e_z x H)`
//!    has no component along a or e_z). Newton on (y, yaw, w).
//!
//! # Result (measured 2026-12-18)
//!
//! The quasi-static balance has its root at y = -5.5239 mm, yaw +0.0620
//! mrad, w = 21.5857 rad/s, roll -0.474 mrad: the simulation's stationary
//! state (last second of 33 s) to 1e-4 mm and 1e-4 mrad. At the
//! simulation's state and multipliers the independently computed creep
//! forces equal the element's outputs to 1 mN (fx, fy per wheel) and the
//! recorded multipliers satisfy the balance. So the simulation is right for
//! the KEC model as the paper defines it: no sign error in the creepages,
//! patch frames or gyroscopic term.
//!
//! What moves the yaw (`departures_from_the_kec_balance_and_their_yaw`):
//!
//! | balance | y mm | yaw mrad | right Fn (tread / flange) kN |
//! | --- | ---: | ---: | --- |
//! | KEC (this crate, the simulation) | -5.524 | +0.062 | 9.18 (8.22 / 1.10) |
//! | without the gyroscopic roll moment | -5.524 | +0.072 | 9.05 (8.09 / 1.09) |
//! | without spin creepage | -5.730 | -0.376 | 12.34 (8.18 / 4.59) |
//! | whole Eq. 11 force at the fictitious point (no Eq. 12 split) | -5.462 | +0.369 | 8.20 |
//! | lateral balance with the real-point normal forces | no root | | |
//!
//! The yaw is small because it only has to supply the lateral creep that
//! the spin of the outer tread point (phi = 1.37 rad/m on the 0.69 rad flange
//! root, -0.84 kN) and the constraint's lateral reaction (Q_y = 1.85 kN) do
//! not: the left wheel's lateral creep is +96 N at eta = -yaw. A calculation
//! without the spin's lateral force lands at the opposite yaw (-0.38 mrad,
//! 0.44 mrad away), the size and sign of the discrepancy in issue 17. With
//! the real-point normal forces in the lateral balance (6.2 kN instead of
//! Q_y = 1.85 kN) the lateral creep would have to supply 4.35 kN, more than
//! mu (N_L + N_R) = 3.79 kN: no steady state at all.

use std::sync::Arc;

use contact_kec::planar::table_from_clt;
use contact_kec::{
    CreepSettings, EquivalentProfile, EquivalentProfileOptions, KecConstraint, KecCreepForce,
    KecNormalForces, KecState, KecWheelset, NewtonOptions, RailIrregularity, RealPoint, Side,
};
use engine::{
    Gravity, PrescribedCoordinate, RigidBody, SimulationOptions, SolverChoice, SystemBuilder,
    simulate,
};
use integrators::SolverOptions;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use wheel_rail::creep::{
    ContactFrame, Creepages, KalkerCoefficients, PolachCreep, PolachInput, PolachParameters,
    PolachShape,
};
use wheel_rail::hertz::{ElasticMaterial, HertzGeometry};
use wheel_rail::track::{CurveDirection, TrackBuilder};
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

/// scenarios/wheelset_r100.toml: speed, radius, mass, inertia, gravity.
const V: f64 = 10.0;
const RADIUS: f64 = 100.0;
const MASS: f64 = 1109.0;
const I_X: f64 = 605.9;
const I_Y: f64 = 61.6;
const G: f64 = 9.81;
const R0: f64 = 0.46;
const OMEGA: f64 = V / RADIUS;

/// The scenario's material and creep law (E = 210 GPa, nu = 0.3, Polach
/// with constant mu = 0.3).
fn settings() -> CreepSettings {
    let steel = ElasticMaterial::new(210e9, 0.3).unwrap();
    CreepSettings {
        wheel: steel,
        rail: steel,
        polach: PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap(),
        ..CreepSettings::steel(PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap())
    }
}

/// The scenario's KEC wheelset (CLT of S1002 on UIC60 1:40, +-9 mm, 0.02 mm).
fn kec_wheelset() -> Arc<KecWheelset> {
    let pair = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap();
    let clt = ContactLookupTable::build(&pair, -9e-3, 9e-3, 0.02e-3).unwrap();
    let table = table_from_clt(&clt, pair.placement()).unwrap();
    let o = EquivalentProfileOptions::default();
    Arc::new(
        KecWheelset::new(
            EquivalentProfile::build(&table, Side::Left, &o).unwrap(),
            EquivalentProfile::build(&table, Side::Right, &o).unwrap(),
        )
        .unwrap(),
    )
}

/// The stationary state of the simulation, averaged over the last second.
#[derive(Debug, Clone, Copy)]
struct SimState {
    y: f64,
    yaw: f64,
    w: f64,
    /// KEC multipliers (Eq. 9 rows C1..C4), N.
    lambda: [f64; 4],
    /// Element outputs: creep fx, fy (track frame) per wheel, N.
    fx: [f64; 2],
    fy: [f64; 2],
    /// Element outputs: Eq. 11 resultant per wheel, N.
    fn_: [f64; 2],
}

/// Runs scenarios/wheelset_r100.toml's model (same track, body, creep law,
/// integrator settings) for `t_end` s and averages the last second.
fn simulate_r100(ws: &Arc<KecWheelset>, t_end: f64) -> SimState {
    let track = TrackBuilder::new()
        .tangent(20.0)
        .transition(10.0, RADIUS, CurveDirection::Left, 0.0)
        .curve(300.0, RADIUS, CurveDirection::Left, 0.0)
        .build()
        .unwrap();
    let mut x = ws.initial_guess(0.0);
    ws.solve_in_place(
        0.0,
        &RailIrregularity::default(),
        &mut x,
        &NewtonOptions::default(),
    )
    .unwrap();
    let mut b = SystemBuilder::new(track);
    let body = b.add_body(
        RigidBody::new("wheelset", MASS, [I_X, I_Y, I_X]),
        [0.0, 0.0, R0 + x.zbar, x.roll, 0.0, 0.0],
        [V, 0.0, 0.0, 0.0, V / R0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(PrescribedCoordinate::driving(body, 0.0, V));
    let kec = b.add_constraint(KecConstraint::new("kec", body, ws.clone(), 0.0));
    b.add_force(KecCreepForce::new(
        "creep",
        body,
        ws.clone(),
        kec,
        settings(),
    ));
    let mut so = SolverOptions::with_tolerances(1e-3, 1e-6);
    so.max_step = 5e-4;
    so.max_order = 5;
    let mut opts = SimulationOptions::new(t_end, 0.01, so);
    opts.solver = SolverChoice::Ndf;
    let res = simulate(b.build().unwrap(), &opts).unwrap_or_else(|f| panic!("{}", f.error));
    let ts = &res.series;
    let rows: Vec<usize> = (0..ts.len())
        .filter(|&i| ts.t[i] >= t_end - 1.0 - 1e-9)
        .collect();
    let mean =
        |f: &dyn Fn(usize) -> f64| rows.iter().map(|&i| f(i)).sum::<f64>() / rows.len() as f64;
    let col = |name: &str| {
        ts.coordinate_names
            .iter()
            .position(|(c, _)| c == name)
            .unwrap()
    };
    let (cy, cyaw, cpitch) = (
        col("wheelset.y"),
        col("wheelset.yaw"),
        col("wheelset.pitch"),
    );
    let lam0 = ts
        .multiplier_names
        .iter()
        .position(|n| n.starts_with("kec"))
        .unwrap();
    let out = |name: &str| ts.output(name).unwrap();
    let (fxl, fxr, fyl, fyr) = (
        out("creep.left.fx"),
        out("creep.right.fx"),
        out("creep.left.fy"),
        out("creep.right.fy"),
    );
    let (fnl, fnr) = (out("creep.left.fn"), out("creep.right.fn"));
    SimState {
        y: mean(&|i| ts.q_row(i)[cy]),
        yaw: mean(&|i| ts.q_row(i)[cyaw]),
        w: mean(&|i| ts.qdot_row(i)[cpitch]),
        lambda: [0, 1, 2, 3].map(|k| mean(&|i| ts.lambda_row(i)[lam0 + k])),
        fx: [mean(&|i| fxl[i]), mean(&|i| fxr[i])],
        fy: [mean(&|i| fyl[i]), mean(&|i| fyr[i])],
        fn_: [mean(&|i| fnl[i]), mean(&|i| fnr[i])],
    }
}

fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// How the lateral balance is written.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lateral {
    /// The KEC's own equation: the constraint's lateral reaction Q_y.
    Constraint,
    /// The lateral sum of the Eq. 11/12 real-point normal forces instead
    /// (what a balance built on the reported normal forces uses).
    RealPointSum,
}

/// The balance's modelling choices: the KEC's own ([`Variant::KEC`]) and the
/// departures an independent calculation might make.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Variant {
    lateral: Lateral,
    /// The gyroscopic roll moment `(Omega e_z x H) . e_roll`.
    gyroscopic: bool,
    /// Spin creepage in the creep law.
    spin: bool,
    /// Eq. 12 split onto tread and flange points (else the whole Eq. 11
    /// force at the fictitious point).
    split: bool,
}

impl Variant {
    const KEC: Variant = Variant {
        lateral: Lateral::Constraint,
        gyroscopic: true,
        spin: true,
        split: true,
    };
}

/// One real point's creep, from the independent kinematics.
#[derive(Debug, Clone, Copy)]
struct PointForce {
    /// Tangential force on the wheel, track axes, N.
    force: Vector3<f64>,
    /// Spin moment, track axes, N m.
    moment: Vector3<f64>,
    /// Arm from the centre, track axes, m.
    arm: Vector3<f64>,
    /// Normal force along the rotated normal, track axes, N.
    normal: Vector3<f64>,
    creepages: Creepages,
}

/// The quasi-static KEC wheelset.
struct QuasiStatic {
    ws: Arc<KecWheelset>,
    settings: CreepSettings,
    e_star: f64,
    creep_material: (f64, f64),
}

/// Everything at one (y, yaw, w).
#[derive(Debug, Clone)]
struct Balance {
    kec: KecState,
    lambda: [f64; 4],
    normal: KecNormalForces,
    /// Per wheel (left, right), per applied point.
    points: [Vec<PointForce>; 2],
    /// Creep force sum and torque about the centre, track axes.
    force: Vector3<f64>,
    torque: Vector3<f64>,
    /// Residuals: lateral (N), free rolling (N m), yaw (N m).
    residual: [f64; 3],
}

impl QuasiStatic {
    fn new(ws: Arc<KecWheelset>) -> Self {
        let settings = settings();
        Self {
            e_star: wheel_rail::hertz::contact_modulus(&settings.wheel, &settings.rail),
            creep_material: wheel_rail::hertz::combined_creep_material(
                &settings.wheel,
                &settings.rail,
            ),
            ws,
            settings,
        }
    }

    /// Creep at one real point with normal force `n_force`.
    fn point(
        &self,
        p: &RealPoint,
        n_force: f64,
        (y, yaw, roll, w): (f64, f64, f64, f64),
        spin: bool,
    ) -> PointForce {
        let ai = rz(yaw) * rx(roll);
        let arm = ai * Vector3::new(0.0, p.position.x, p.position.y);
        let n = ai * Vector3::new(0.0, p.normal.x, p.normal.y);
        let axle = ai * Vector3::y();
        let omega = Vector3::z() * OMEGA + axle * w;
        let speed = V * (1.0 - y / RADIUS);
        let v = Vector3::x() * speed + omega.cross(&arm);
        let roll_dir = ai * Vector3::x();
        let tx = (roll_dir - n * n.dot(&roll_dir)).normalize();
        let ty = n.cross(&tx);
        let creepages = Creepages {
            longitudinal: v.dot(&tx) / speed,
            lateral: v.dot(&ty) / speed,
            spin: if spin { omega.dot(&n) / speed } else { 0.0 },
        };
        let curv = p
            .principal_curvatures()
            .with_lateral_floor(self.settings.min_relative_lateral_curvature);
        let geo = HertzGeometry::from_curvatures(&curv).unwrap();
        let hc = geo.contact(n_force, self.e_star);
        let input = PolachInput::from_hertz(&hc, creepages, speed, self.creep_material);
        let k =
            KalkerCoefficients::interpolate(geo.a_over_b, self.creep_material.1.clamp(0.0, 0.5));
        let (f, _) =
            self.settings
                .polach
                .forces_with_shape(&input, &k, &PolachShape::new(geo.a_over_b));
        let frame = ContactFrame {
            tangent_x: tx,
            tangent_y: ty,
            normal: n,
        };
        let (force, moment) = f.to_common_frame(&frame);
        PointForce {
            force,
            moment,
            arm,
            normal: n * n_force,
            creepages,
        }
    }

    /// The Eq. 9 constraint Jacobian columns at `x` (rows C1..C4): roll,
    /// s^lk, s^rk (the y column is (1, 0, 1, 0), the z column (0, 1, 0, 1)).
    fn columns(&self, x: &KecState) -> ([f64; 4], [f64; 4], [f64; 4]) {
        let pl = self.ws.left().eval(x.s_left);
        let pr = self.ws.right().eval(x.s_right);
        let l = self.ws.lateral_datum();
        (
            [R0 + pl.f, l + x.s_left, R0 + pr.f, x.s_right - l],
            [1.0 + x.roll * pl.df, x.roll - pl.df, 0.0, 0.0],
            [0.0, 0.0, 1.0 + x.roll * pr.df, x.roll - pr.df],
        )
    }

    /// The balance at (y, yaw, w) with `lateral` and lambda from `guess`.
    fn balance(&self, y: f64, yaw: f64, w: f64, var: Variant, guess: [f64; 4]) -> Balance {
        let mut x = self.ws.initial_guess(y);
        self.ws
            .solve_in_place(
                y,
                &RailIrregularity::default(),
                &mut x,
                &NewtonOptions::default(),
            )
            .unwrap();
        let (c_roll, c_sl, c_sr) = self.columns(&x);
        let ai = rz(yaw) * rx(x.roll);
        let axle = ai * Vector3::y();
        let e_roll = rz(yaw) * Vector3::x();
        let omega = Vector3::z() * OMEGA + axle * w;
        // H = I_x omega + (I_y - I_x)(omega . a) a (axisymmetric wheelset).
        let h = omega * I_X + axle * ((I_Y - I_X) * omega.dot(&axle));
        let dh = if var.gyroscopic {
            Vector3::z().cross(&h) * OMEGA
        } else {
            Vector3::zeros()
        };
        let mut lambda = guess;
        let mut out = None;
        for _ in 0..200 {
            let q_z = -(lambda[1] + lambda[3]);
            let q_roll = -(0..4).map(|i| c_roll[i] * lambda[i]).sum::<f64>();
            let normal = self.ws.normal_forces(&x, q_z, q_roll).unwrap();
            let mut points = [Vec::new(), Vec::new()];
            let (mut f, mut t) = (Vector3::zeros(), Vector3::zeros());
            for (k, wn) in [&normal.left, &normal.right].into_iter().enumerate() {
                let mut pts = vec![(wn.tread_point, wn.tread)];
                if !var.split {
                    pts = vec![(wn.resultant_point, wn.resultant)];
                } else if wn.two_point {
                    pts.push((wn.flange_point, wn.flange));
                }
                for (p, nf) in pts {
                    let pf = self.point(&p, nf, (y, yaw, x.roll, w), var.spin);
                    f += pf.force;
                    t += pf.arm.cross(&pf.force) + pf.moment;
                    points[k].push(pf);
                }
            }
            // z: F_z - (l1 + l3) - m g = 0; roll: T.e_roll - C_roll.l =
            // dH.e_roll; s^lk, s^rk: C_s.l = 0.
            let a = Matrix4::new(
                0.0, 1.0, 0.0, 1.0, //
                c_roll[0], c_roll[1], c_roll[2], c_roll[3], //
                c_sl[0], c_sl[1], c_sl[2], c_sl[3], //
                c_sr[0], c_sr[1], c_sr[2], c_sr[3],
            );
            let rhs = Vector4::new(f.z - MASS * G, t.dot(&e_roll) - dh.dot(&e_roll), 0.0, 0.0);
            let l = a.lu().solve(&rhs).unwrap();
            let new = [l[0], l[1], l[2], l[3]];
            let change = (0..4)
                .map(|i| (new[i] - lambda[i]).abs())
                .fold(0.0, f64::max);
            lambda = new;
            let q_y = match var.lateral {
                Lateral::Constraint => -(lambda[0] + lambda[2]),
                Lateral::RealPointSum => points.iter().flatten().map(|p| p.normal.y).sum::<f64>(),
            };
            let demand = MASS * OMEGA * OMEGA * (RADIUS - y);
            out = Some(Balance {
                kec: x,
                lambda,
                normal,
                points,
                force: f,
                torque: t,
                residual: [f.y + q_y - demand, t.dot(&axle) - dh.dot(&axle), t.z - dh.z],
            });
            if change < 1e-9 * MASS * G {
                break;
            }
        }
        out.unwrap()
    }

    /// Newton on (y, yaw, w) from `start`; returns the root and its balance.
    fn solve(&self, start: [f64; 3], var: Variant) -> Option<([f64; 3], Balance)> {
        let mut u = start;
        let mut guess = [0.0, -0.5 * MASS * G, 0.0, -0.5 * MASS * G];
        let scale = [MASS * G, MASS * G * R0, MASS * G * R0];
        let norm = |r: &[f64; 3]| {
            (0..3)
                .map(|i| (r[i] / scale[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let mut b = self.balance(u[0], u[1], u[2], var, guess);
        for _ in 0..50 {
            guess = b.lambda;
            if norm(&b.residual) < 1e-10 {
                return Some((u, b));
            }
            let h = [1e-8, 1e-7, 1e-5];
            let mut j = Matrix3::zeros();
            for k in 0..3 {
                let (mut up, mut um) = (u, u);
                up[k] += h[k];
                um[k] -= h[k];
                let rp = self.balance(up[0], up[1], up[2], var, guess).residual;
                let rm = self.balance(um[0], um[1], um[2], var, guess).residual;
                for i in 0..3 {
                    j[(i, k)] = (rp[i] - rm[i]) / (2.0 * h[k]);
                }
            }
            let d = j.lu().solve(&Vector3::from(b.residual)).unwrap();
            // At most 20 um, 0.2 mrad, 0.05 rad/s per step, then halving.
            let s = (d[0].abs() / 2e-5)
                .max(d[1].abs() / 2e-4)
                .max(d[2].abs() / 5e-2)
                .max(1.0);
            let mut t = 1.0 / s;
            loop {
                let un = [u[0] - t * d[0], u[1] - t * d[1], u[2] - t * d[2]];
                let bn = self.balance(un[0], un[1], un[2], var, guess);
                if norm(&bn.residual) < norm(&b.residual) {
                    u = un;
                    b = bn;
                    break;
                }
                if t < 1e-6 {
                    return None;
                }
                t *= 0.5;
            }
        }
        None
    }
}

fn describe(u: &[f64; 3], b: &Balance) -> String {
    let mut s = format!(
        "y {:.4} mm yaw {:.4} mrad w {:.4} rad/s roll {:.4} mrad: residual lat {:.3} N, pitch {:.3} N m, yaw {:.3} N m; lambda {:.1?}; creep F {:.1?} T {:.1?}",
        u[0] * 1e3,
        u[1] * 1e3,
        u[2],
        b.kec.roll * 1e3,
        b.residual[0],
        b.residual[1],
        b.residual[2],
        b.lambda,
        b.force.as_slice(),
        b.torque.as_slice()
    );
    for (k, side) in ["L", "R"].iter().enumerate() {
        let w = if k == 0 {
            &b.normal.left
        } else {
            &b.normal.right
        };
        s += &format!(
            " | {side} Fn {:.0} (t {:.0} f {:.0})",
            w.resultant, w.tread, w.flange
        );
        for p in &b.points[k] {
            s += &format!(
                " [xi {:.3e} eta {:.3e} phi {:.3} F ({:.0}, {:.0}, {:.0})]",
                p.creepages.longitudinal,
                p.creepages.lateral,
                p.creepages.spin,
                p.force.x,
                p.force.y,
                p.force.z
            );
        }
    }
    s
}

/// The decisive test: the quasi-static KEC balance has its root at the
/// simulation's stationary state (y within 0.01 mm, yaw within 0.01 mrad),
/// and at the simulation's state the element's reported creep forces equal
/// the independently computed ones (to 0.05 N; measured 1 mN), i.e. its
/// creepages, patch frames and the Eq. 11/12 normal forces feeding the creep
/// law are those of the rigid-body motion. Also checks the multipliers the
/// simulation recorded against the balance's lambda (1 %).
#[test]
fn quasi_static_kec_balance_agrees_with_the_simulated_stationary_yaw() {
    let ws = kec_wheelset();
    let sim = simulate_r100(&ws, 33.0);
    let qs = QuasiStatic::new(ws.clone());
    // Independent creep forces at the simulation's state and multipliers.
    let at_sim = qs.balance(sim.y, sim.yaw, sim.w, Variant::KEC, sim.lambda);
    eprintln!("sim: {sim:?}");
    eprintln!(
        "balance at the sim's state: {}",
        describe(&[sim.y, sim.yaw, sim.w], &at_sim)
    );
    for k in 0..2 {
        let w = if k == 0 {
            &at_sim.normal.left
        } else {
            &at_sim.normal.right
        };
        let (fx, fy) = at_sim.points[k]
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.force.x, a.1 + p.force.y));
        eprintln!(
            "wheel {k}: creep ({fx:.3}, {fy:.3}) N independent, ({:.3}, {:.3}) N element; Fn {:.2} vs {:.2} N",
            sim.fx[k], sim.fy[k], w.resultant, sim.fn_[k]
        );
        assert!(
            (fx - sim.fx[k]).abs() < 0.05 && (fy - sim.fy[k]).abs() < 0.05,
            "wheel {k}: creep force ({fx:.2}, {fy:.2}) N independent vs ({:.2}, {:.2}) N element",
            sim.fx[k],
            sim.fy[k]
        );
        assert!(
            (w.resultant - sim.fn_[k]).abs() < 0.05,
            "wheel {k}: Fn {} vs element {}",
            w.resultant,
            sim.fn_[k]
        );
    }
    for i in 0..4 {
        assert!(
            (at_sim.lambda[i] - sim.lambda[i]).abs() < 0.01 * MASS * G,
            "lambda[{i}] balance {} vs simulation {}",
            at_sim.lambda[i],
            sim.lambda[i]
        );
    }
    // The root of the balance.
    let (u, b) = qs
        .solve([sim.y, sim.yaw, sim.w], Variant::KEC)
        .expect("no root of the quasi-static balance");
    eprintln!("quasi-static root: {}", describe(&u, &b));
    assert!(b.residual[0].abs() < 1e-3 && b.residual[1].abs() < 1e-3 && b.residual[2].abs() < 1e-3);
    assert!(
        (u[0] - sim.y).abs() < 1e-5,
        "y {} mm quasi-static vs {} mm simulated",
        u[0] * 1e3,
        sim.y * 1e3
    );
    assert!(
        (u[1] - sim.yaw).abs() < 1e-5,
        "yaw {} mrad quasi-static vs {} mrad simulated",
        u[1] * 1e3,
        sim.yaw * 1e3
    );
    assert!(u[1] > 0.0, "stationary yaw {} mrad", u[1] * 1e3);
}

/// What each departure from the KEC's own equations does to the
/// stationary (y, yaw): the gyroscopic roll moment, the spin creepage, the
/// Eq. 12 split (against the whole Eq. 11 force at the fictitious point),
/// and the lateral balance written with the real-point normal forces.
#[test]
fn departures_from_the_kec_balance_and_their_yaw() {
    let qs = QuasiStatic::new(kec_wheelset());
    let start = [-5.524e-3, 0.062e-3, 21.5857];
    let k = Variant::KEC;
    let mut roots = Vec::new();
    for (name, var) in [
        ("KEC", k),
        (
            "no gyroscopic",
            Variant {
                gyroscopic: false,
                ..k
            },
        ),
        ("no spin", Variant { spin: false, ..k }),
        ("no split", Variant { split: false, ..k }),
        (
            "real-point lateral",
            Variant {
                lateral: Lateral::RealPointSum,
                ..k
            },
        ),
    ] {
        let root = qs.solve(start, var);
        match &root {
            Some((u, b)) => eprintln!("{name}: {}", describe(u, b)),
            None => eprintln!("{name}: no root from the KEC state"),
        }
        roots.push(root);
    }
    let yaw = |k: usize| roots[k].as_ref().expect("a root").0[1];
    let (kec, _) = roots[0].clone().unwrap();
    // Measured: +0.0620, +0.0718, -0.3764, +0.3685 mrad.
    assert!(
        (yaw(1) - kec[1]).abs() < 0.02e-3,
        "gyroscopic term moves the yaw by {} mrad",
        (yaw(1) - kec[1]) * 1e3
    );
    assert!(
        yaw(2) < -0.3e-3 && yaw(2) > -0.45e-3,
        "without spin: yaw {} mrad",
        yaw(2) * 1e3
    );
    assert!(
        yaw(3) > 0.3e-3,
        "without the split: yaw {} mrad",
        yaw(3) * 1e3
    );
    assert!(
        roots[4].is_none(),
        "real-point lateral balance: {:?}",
        roots[4].as_ref().map(|r| r.0)
    );
    // Why: the lateral creep would have to exceed the friction limit.
    let b = qs.balance(
        kec[0],
        kec[1],
        kec[2],
        k,
        [0.0, -0.5 * MASS * G, 0.0, -0.5 * MASS * G],
    );
    let q_y = -(b.lambda[0] + b.lambda[2]);
    let real: f64 = b.points.iter().flatten().map(|p| p.normal.y).sum();
    let capacity = 0.3 * (b.normal.left.resultant + b.normal.right.resultant);
    eprintln!("Q_y {q_y:.0} N, real-point lateral {real:.0} N, friction capacity {capacity:.0} N");
    assert!(real - q_y > capacity, "{real} - {q_y} vs {capacity}");
}
