//! Model problems with known answers (issue 4, "How we know it works").

use engine::{
    BodyHandle, BodyKinematics, Bushing, BushingEnd, Constraint, ConstraintContext, Coord,
    ElementFrame, Formulation, Gravity, LocalCoord, PrescribedCoordinate, RigidBody,
    SimulationOptions, System, SystemBuilder, SystemOptions, simulate,
};
use integrators::{DormandPrince, Integrator, OdeProblem, SolverOptions};
use nalgebra::{Matrix3, Vector3};
use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

fn curved_track() -> Track {
    TrackBuilder::new()
        .tangent(10.0)
        .transition(60.0, 300.0, CurveDirection::Left, 0.1)
        .curve(300.0, 300.0, CurveDirection::Left, 0.1)
        .build()
        .unwrap()
}

/// Kinetic energy, linear momentum, and angular momentum about the centre of
/// mass (global components; the orbital part r x p is fixed by the position
/// and momentum checks).
fn kinetic_energy_and_momenta(sys: &System, b: BodyHandle) -> (f64, Vector3<f64>, Vector3<f64>) {
    let k = sys.kinematics(b);
    let body = &sys.bodies()[b.0];
    let iw = body.inertia.component_mul(&k.omega_body);
    let e = 0.5 * body.mass * k.velocity.norm_squared() + 0.5 * k.omega_body.dot(&iw);
    let p = k.velocity * body.mass;
    let l = k.rotation * iw;
    (e, p, l)
}

/// A free body launched along a transition and curve moves on a straight
/// line at constant velocity; energy and momenta are constant. The track
/// joints (where the cant rate jumps) are crossed as velocity events.
#[test]
fn free_body_on_curved_track_moves_on_a_straight_line() {
    let mut b = SystemBuilder::new(curved_track());
    let body = b.add_body(
        RigidBody::new("free", 1200.0, [300.0, 700.0, 900.0]),
        [2.0, 0.1, 0.6, 0.02, 0.1, -0.03],
        [10.0, 0.3, 0.1, 0.2, 1.0, 0.1],
    );
    let mut sys = b.build().unwrap();
    sys.initial_state(0.0).unwrap();
    let k0 = sys.kinematics(body).clone();
    let (e0, p0, l0) = kinetic_energy_and_momenta(&sys, body);
    let opts = SolverOptions {
        max_step: 0.05,
        ..SolverOptions::with_tolerances(1e-11, 1e-11)
    };
    let res = simulate(sys, &SimulationOptions::new(10.0, 0.5, opts)).unwrap();
    let mut sys = res.system.unwrap();
    let track = curved_track();
    let mut max_err = 0.0f64;
    let mut max_de = 0.0f64;
    let mut max_dl = 0.0f64;
    let mut max_dp = 0.0f64;
    for i in 0..res.series.len() {
        let t = res.series.t[i];
        let mut kin = BodyKinematics::default();
        kin.update(&track, res.series.q_row(i), res.series.qdot_row(i));
        let exact = k0.position + k0.velocity * t;
        max_err = max_err.max((kin.position - exact).norm());
        let mut x = vec![0.0; sys.dim()];
        sys.set_body_state(
            body,
            std::array::from_fn(|j| res.series.q_row(i)[j]),
            std::array::from_fn(|j| res.series.qdot_row(i)[j]),
        );
        sys.state_from_coordinates_in_place(&mut x);
        sys.evaluate_for_output(t, &x).unwrap();
        let (e, p, l) = kinetic_energy_and_momenta(&sys, body);
        max_de = max_de.max((e - e0).abs() / e0);
        max_dl = max_dl.max((l - l0).norm() / l0.norm());
        max_dp = max_dp.max((p - p0).norm() / p0.norm());
    }
    let s_end = res.series.q_row(res.series.len() - 1)[0];
    eprintln!(
        "free body: max position error {max_err:e} m, energy drift {max_de:e}, p drift {max_dp:e}, L_cm drift {max_dl:e}, s_end {s_end}, {:?}",
        res.integrator_stats
    );
    assert!(max_dp < 1e-9, "relative linear momentum drift {max_dp:e}");
    assert!(
        s_end > 90.0,
        "the body travelled into the curve (s = {s_end})"
    );
    assert!(max_err < 1e-6, "position error {max_err:e} m over 10 s");
    assert!(max_de < 1e-9, "relative energy drift {max_de:e}");
    assert!(max_dl < 1e-9, "relative angular momentum drift {max_dl:e}");
}

/// Ground-fixed spherical joint: the body point `p` (body frame) stays at the
/// global point `r0`. Dependent coordinates s, y, z; multipliers = minus the
/// joint force on the body (global, N). Uses the default finite-difference gamma.
struct SphericalToGround {
    bodies: [BodyHandle; 1],
    p: Vector3<f64>,
    r0: Vector3<f64>,
    dep: [LocalCoord; 3],
    analytic_gamma: bool,
}

impl SphericalToGround {
    fn new(b: BodyHandle, p: Vector3<f64>, r0: Vector3<f64>, analytic_gamma: bool) -> Self {
        Self {
            bodies: [b],
            p,
            r0,
            dep: [
                LocalCoord::Body {
                    slot: 0,
                    coord: Coord::S,
                },
                LocalCoord::Body {
                    slot: 0,
                    coord: Coord::Y,
                },
                LocalCoord::Body {
                    slot: 0,
                    coord: Coord::Z,
                },
            ],
            analytic_gamma,
        }
    }
    fn kin(ctx: &ConstraintContext) -> BodyKinematics {
        let mut k = BodyKinematics::default();
        k.update(ctx.track, &ctx.q[..6], &ctx.qdot[..6]);
        k
    }
}

impl Constraint for SphericalToGround {
    fn name(&self) -> &str {
        "pivot"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn num_equations(&self) -> usize {
        3
    }
    fn dependent(&self) -> &[LocalCoord] {
        &self.dep
    }
    fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]) {
        let k = Self::kin(ctx);
        let r = k.point_position(&self.p) - self.r0;
        c[..3].copy_from_slice(r.as_slice());
    }
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
        let k = Self::kin(ctx);
        for j in 0..6 {
            let w = k.jw.column(j).into_owned();
            let col = k.jv.column(j).into_owned() + k.rotation * w.cross(&self.p);
            jac[3 * j..3 * j + 3].copy_from_slice(col.as_slice());
        }
    }
    fn gamma_in_place(
        &mut self,
        ctx: &ConstraintContext,
        s: &mut engine::ConstraintScratch,
        gamma: &mut [f64],
    ) {
        if !self.analytic_gamma {
            engine::finite_difference_gamma(self, ctx, s, gamma);
            return;
        }
        // Point acceleration at qddot = 0: gamma_v + A (gamma_w x p) + w x (w x A p).
        let k = Self::kin(ctx);
        let ap = k.rotation * self.p;
        let a =
            k.gamma_v + k.rotation * k.gamma_w.cross(&self.p) + k.omega.cross(&k.omega.cross(&ap));
        for i in 0..3 {
            gamma[i] = -a[i];
        }
    }
}

/// Physical pendulum on a spherical pivot swinging in the X-Z plane: the pivot
/// reaction against the analytic `m (a_cm - g)` from the energy integral.
fn pendulum_run(formulation: Formulation, analytic_gamma: bool) -> f64 {
    let (m, l, iy) = (10.0, 1.5, 0.8);
    let g = 9.81;
    let th0: f64 = 0.6;
    let mut b = SystemBuilder::new(Track::straight()).options(SystemOptions {
        formulation,
        ..SystemOptions::default()
    });
    // CoM at distance l below the pivot at (0, 0, 2); body point (0,0,l) is the pivot.
    let pivot = Vector3::new(0.0, 0.0, 2.0);
    let q0 = [
        -l * th0.sin() + 0.01,
        0.0,
        2.0 - l * th0.cos() + 0.01,
        0.0,
        th0,
        0.0,
    ];
    let body = b.add_body(RigidBody::new("bob", m, [1.0, iy, 1.0]), q0, [0.0; 6]);
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(SphericalToGround::new(
        body,
        Vector3::new(0.0, 0.0, l),
        pivot,
        analytic_gamma,
    ));
    let mut sys = b.build().unwrap();
    let x0 = sys.initial_state(0.0).unwrap();
    let ic = iy + m * l * l;
    let opts = SolverOptions {
        max_step: 0.01,
        ..SolverOptions::with_tolerances(1e-10, 1e-10)
    };
    let mut dp = DormandPrince::new(sys, 0.0, &x0, opts).unwrap();
    let mut worst = 0.0f64;
    for k in 1..=40 {
        let t = 0.05 * k as f64;
        dp.advance_to(t).unwrap();
        let x = dp.state().to_vec();
        let sys = dp.problem_mut();
        sys.evaluate_for_output(t, &x).unwrap();
        let q = sys.q();
        let th = q[4];
        // Energy integral and equation of motion.
        let thd2 = 2.0 * m * g * l * (th.cos() - th0.cos()) / ic;
        let thdd = -m * g * l * th.sin() / ic;
        // CoM = pivot + l (-sin th, 0, -cos th) (pitch th rotates body z towards +x: A e_z = (sin th, 0, cos th)).
        let er = Vector3::new(-th.sin(), 0.0, -th.cos());
        let et = Vector3::new(-th.cos(), 0.0, th.sin());
        let a_cm = -er * (l * thd2) + et * (l * thdd);
        let f_pivot = (a_cm - Vector3::new(0.0, 0.0, -g)) * m;
        let lam = Vector3::from_column_slice(sys.lambda());
        worst = worst.max((-lam - f_pivot).norm() / (m * g));
        assert!(
            (sys.qdot()[4].powi(2) - thd2).abs() < 1e-6,
            "energy integral"
        );
    }
    worst
}

#[test]
fn pendulum_reaction_matches_analytic() {
    let e_fd = pendulum_run(Formulation::Partitioned, false);
    let e_an = pendulum_run(Formulation::Partitioned, true);
    let e_i1 = pendulum_run(Formulation::FullIndex1, true);
    eprintln!(
        "pendulum reaction rel. error: FD gamma {e_fd:e}, analytic gamma {e_an:e}, index-1 {e_i1:e}"
    );
    assert!(e_an < 1e-8, "analytic gamma: {e_an:e}");
    assert!(e_fd < 1e-6, "finite-difference gamma: {e_fd:e}");
    assert!(e_i1 < 1e-6, "index-1 form: {e_i1:e}");
}

/// A mass on a vertical bushing: natural frequency and damped decay.
#[test]
fn bushing_mass_oscillates_at_the_natural_frequency_and_decays() {
    let (m, k, c) = (250.0, 4.0e5, 2.0e3);
    let g = 9.81;
    let mut b = SystemBuilder::new(Track::straight());
    let z0 = 0.01;
    let body = b.add_body(
        RigidBody::new("mass", m, [10.0, 10.0, 10.0]),
        [0.0, 0.0, z0, 0.0, 0.0, 0.0],
        [0.0; 6],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_force(Bushing::new(
        "spring",
        body,
        Vector3::zeros(),
        BushingEnd::Track(Vector3::zeros()),
        ElementFrame::TrackAt(body),
        k,
        1e7,
        c,
        1e4,
    ));
    // Independent of the other directions: lock nothing, they stay at rest.
    let sys = b.build().unwrap();
    let opts = SimulationOptions::new(1.0, 0.01, SolverOptions::with_tolerances(1e-10, 1e-12));
    let res = simulate(sys, &opts).unwrap();
    let z = res.series.coordinate("mass.z").unwrap();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let zs = -m * g / k;
    let a = z0 - zs;
    let b2 = zeta * wn * a / wd;
    let mut worst = 0.0f64;
    for (i, &t) in res.series.t.iter().enumerate() {
        let exact = zs + (-zeta * wn * t).exp() * (a * (wd * t).cos() + b2 * (wd * t).sin());
        worst = worst.max((z[i] - exact).abs());
    }
    eprintln!(
        "bushing: max |z - exact| = {worst:e} m (amplitude {a} m), rhs {}",
        res.engine_stats.rhs_evaluations
    );
    assert!(worst < 1e-8, "z error {worst:e} m");
    // Spring output is the force on the body in the track frame.
    let fz = res.series.output("spring.fz").unwrap();
    let last = z.len() - 1;
    let zd = res.series.qdot_row(last)[2];
    assert!((fz[last] - (-k * z[last] - c * zd)).abs() < 1e-6);
}

/// A spinning wheelset yawed at a prescribed rate with roll locked: the roll
/// reaction is the gyroscopic moment `I_y Omega omega_z`; energy of the free
/// spin is conserved.
#[test]
fn spinning_wheelset_gyroscopic_moment() {
    let (m, ix, iy) = (1500.0, 700.0, 120.0);
    let omega = 40.0; // spin, rad/s (V = 18 m/s on r0 = 0.45 m)
    let wz = 0.3; // yaw rate, rad/s
    let mut b = SystemBuilder::new(Track::straight());
    let ws = b.add_body(
        RigidBody::new("wheelset", m, [ix, iy, ix]),
        [0.0, 0.0, 0.45, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, omega, wz],
    );
    let roll = b.add_constraint(PrescribedCoordinate::lock(
        "roll lock",
        ws,
        Coord::Roll,
        0.0,
    ));
    let yaw = b.add_constraint(PrescribedCoordinate::new(
        "yaw drive",
        ws,
        Coord::Yaw,
        0.0,
        wz,
    ));
    let mut sys = b.build().unwrap();
    let x0 = sys.initial_state(0.0).unwrap();
    let lam_roll = sys.reactions(roll)[0];
    let lam_yaw = sys.reactions(yaw)[0];
    assert!(
        (lam_roll - iy * omega * wz).abs() < 1e-9 * iy * omega * wz,
        "roll reaction {lam_roll}"
    );
    assert!(lam_yaw.abs() < 1e-9, "yaw reaction {lam_yaw}");
    let mut dp =
        DormandPrince::new(sys, 0.0, &x0, SolverOptions::with_tolerances(1e-10, 1e-10)).unwrap();
    dp.advance_to(2.0).unwrap();
    let x = dp.state().to_vec();
    let sys = dp.problem_mut();
    sys.evaluate_for_output(2.0, &x).unwrap();
    assert!((sys.qdot()[4] - omega).abs() < 1e-8, "spin constant");
    assert!((sys.reactions(roll)[0] - iy * omega * wz).abs() < 1e-7 * iy * omega * wz);
    assert!((sys.q()[5] - 2.0 * wz).abs() < 1e-10);
}

/// Heavy gyroscope: a wheelset spinning about its horizontal axle, supported
/// at one axle end by a spherical pivot, precesses at `m g d / (I_y Omega)`
/// (exact steady precession for a horizontal axle) without nutation; energy
/// and the vertical angular momentum about the pivot are conserved.
#[test]
fn heavy_gyroscope_precession_rate() {
    let (m, ix, iy) = (1500.0, 700.0, 120.0);
    let d = 0.8; // pivot distance along the axle, m
    let g = 9.81;
    let omega = 200.0;
    let wp = m * g * d / (iy * omega);
    let mut b = SystemBuilder::new(Track::straight());
    // Axle along body Y; pivot at body point (0, -d, 0), located at global (0, -d, 1).
    // Gravity's torque about the pivot is -m g d x; with L = I_y Omega y this
    // gives precession +wp about z. The CoM circles the pivot: v_cm = wp z x (d y) = -wp d x.
    let ws = b.add_body(
        RigidBody::new("gyro", m, [ix, iy, ix]),
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [-wp * d, 0.0, 0.0, 0.0, omega, wp],
    );
    b.add_force(Gravity::standard(vec![ws]));
    b.add_constraint(SphericalToGround::new(
        ws,
        Vector3::new(0.0, -d, 0.0),
        Vector3::new(0.0, -d, 1.0),
        true,
    ));
    let mut sys = b.build().unwrap();
    let x0 = sys.initial_state(0.0).unwrap();
    let energy = |s: &System| {
        let k = s.kinematics(ws);
        0.5 * m * k.velocity.norm_squared()
            + 0.5
                * k.omega_body
                    .dot(&Vector3::new(ix, iy, ix).component_mul(&k.omega_body))
            + m * g * k.position.z
    };
    let e0 = energy(&sys);
    let t_end = 2.0;
    let mut dp =
        DormandPrince::new(sys, 0.0, &x0, SolverOptions::with_tolerances(1e-10, 1e-10)).unwrap();
    let mut max_roll = 0.0f64;
    for k in 1..=20 {
        let t = t_end * k as f64 / 20.0;
        dp.advance_to(t).unwrap();
        let x = dp.state().to_vec();
        let s = dp.problem_mut();
        s.evaluate_for_output(t, &x).unwrap();
        max_roll = max_roll.max(s.q()[3].abs());
        assert!((energy(s) - e0).abs() < 1e-7 * e0.abs(), "energy");
    }
    let s = dp.problem();
    let yaw = s.q()[5];
    let rate = yaw / t_end;
    eprintln!("gyroscope: precession {rate} rad/s, analytic {wp}, max |roll| {max_roll:e}");
    assert!(
        (rate - wp).abs() < 1e-6 * wp,
        "precession rate {rate} vs {wp}"
    );
    assert!(
        max_roll < 1e-6,
        "axle stays horizontal, max roll {max_roll:e}"
    );
}

use engine::test_models::small_vehicle;

/// Driven along a curve at constant speed, the suspended body settles with a
/// lateral suspension force `m v^2 / r` (v and r of its actual path); with the
/// lateral coordinate locked instead, the lock's multiplier is `m V^2 / R`.
#[test]
fn driving_constraint_on_curve_gives_centripetal_reaction() {
    let r = 300.0;
    let v = 20.0;
    let m = 1000.0;
    let track = || {
        TrackBuilder::new()
            .tangent(5.0)
            .transition(40.0, r, CurveDirection::Left, 0.0)
            .curve(400.0, r, CurveDirection::Left, 0.0)
            .build()
            .unwrap()
    };
    let mut b = SystemBuilder::new(track());
    let body = small_vehicle(&mut b, 0.0, v, "car");
    let sys = b.build().unwrap();
    let opts = SimulationOptions::new(6.0, 0.1, SolverOptions::with_tolerances(1e-9, 1e-10));
    let res = simulate(sys, &opts).unwrap();
    let last = res.series.len() - 1;
    let fy: f64 = (0..4)
        .map(|i| res.series.output(&format!("car.spring{i}.fy")).unwrap()[last])
        .sum();
    let q = res.series.q_row(last);
    let y = q[1];
    // Body speed v (1 - y/R) on a circle of radius R - y: F = m V^2 (R - y) / R^2.
    let exact = m * v * v * (r - y) / (r * r);
    eprintln!("curve: lateral suspension force {fy} N, expected {exact} N (y = {y:e} m)");
    assert!(q[0] > 45.0 + 20.0, "in the curve");
    assert!(
        (fy - exact).abs() < 1e-6 * exact,
        "lateral force {fy} vs {exact}"
    );
    let _ = body;

    // Locked lateral coordinate (no suspension): multiplier exactly -m V^2 / R
    // (the reaction -lambda on y points to the curve centre, +Y).
    let mut b = SystemBuilder::new(track());
    let body = b.add_body(
        RigidBody::new("cart", m, [1.0, 1.0, 1.0]),
        [100.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [v, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    b.add_constraint(PrescribedCoordinate::driving(body, 100.0, v));
    let lock = b.add_constraint(PrescribedCoordinate::lock("y lock", body, Coord::Y, 0.0));
    let mut sys = b.build().unwrap();
    sys.initial_state(0.0).unwrap();
    let lam = sys.reactions(lock)[0];
    assert!(
        (lam + m * v * v / r).abs() < 1e-9 * m * v * v / r,
        "lock multiplier {lam}"
    );
}

/// Counter snapshot: the driven vehicle needs about one constraint residual
/// and one Jacobian evaluation per RHS evaluation (the driving constraint is
/// linear, so the warm-started Newton converges at once).
#[test]
fn counters_of_the_driven_vehicle() {
    let mut b = SystemBuilder::new(curved_track());
    small_vehicle(&mut b, 0.0, 15.0, "car");
    let sys = b.build().unwrap();
    let opts = SimulationOptions::new(1.0, 0.1, SolverOptions::with_tolerances(1e-6, 1e-8));
    let res = simulate(sys, &opts).unwrap();
    let st = res.engine_stats;
    eprintln!("counters: {st:?}, integrator {:?}", res.integrator_stats);
    assert_eq!(st.newton_failures, 0);
    assert!(st.constraint_evaluations <= st.rhs_evaluations + st.accept_evaluations);
    assert!(
        st.newton_iterations <= st.rhs_evaluations / 10,
        "Newton iterations {}",
        st.newton_iterations
    );
}

#[test]
fn rotation_sequence_is_yaw_roll_pitch() {
    let (roll, pitch, yaw) = (0.1, 0.2, 0.3);
    let r = engine::body::relative_rotation(roll, pitch, yaw);
    let rz = Matrix3::new(
        yaw.cos(),
        -yaw.sin(),
        0.0,
        yaw.sin(),
        yaw.cos(),
        0.0,
        0.0,
        0.0,
        1.0,
    );
    let rx = Matrix3::new(
        1.0,
        0.0,
        0.0,
        0.0,
        roll.cos(),
        -roll.sin(),
        0.0,
        roll.sin(),
        roll.cos(),
    );
    let ry = Matrix3::new(
        pitch.cos(),
        0.0,
        pitch.sin(),
        0.0,
        1.0,
        0.0,
        -pitch.sin(),
        0.0,
        pitch.cos(),
    );
    assert!((r - rz * rx * ry).norm() < 1e-15);
    let _ = <System as OdeProblem>::dim;
}

/// A force element that fails (fatally or recoverably) after a given time.
struct Breaker {
    bodies: [BodyHandle; 1],
    t_fail: f64,
    nan: bool,
}

impl engine::ForceElement for Breaker {
    fn name(&self) -> &str {
        "breaker"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn add_forces_in_place(
        &mut self,
        ctx: &engine::ForceContext,
        out: &mut engine::BodyWrenches,
    ) -> Result<(), engine::EngineError> {
        if ctx.t() > self.t_fail {
            if self.nan {
                out.add_force(self.bodies[0], &Vector3::new(f64::NAN, 0.0, 0.0));
                return Ok(());
            }
            return Err(engine::EngineError::ForceElement {
                time: ctx.t(),
                element: self.name().to_string(),
                reason: "derailed".into(),
                recoverable: false,
            });
        }
        Ok(())
    }
}

#[test]
fn failure_keeps_the_partial_time_series_and_names_the_element() {
    let mut b = SystemBuilder::new(Track::straight());
    let body = small_vehicle(&mut b, 0.0, 10.0, "car");
    b.add_force(Breaker {
        bodies: [body],
        t_fail: 0.35,
        nan: false,
    });
    let sys = b.build().unwrap();
    let opts = SimulationOptions::new(1.0, 0.1, SolverOptions::with_tolerances(1e-6, 1e-8));
    let err = match simulate(sys, &opts) {
        Err(e) => e,
        Ok(_) => panic!("the run must fail"),
    };
    match &err.error {
        engine::EngineError::ForceElement { element, time, .. } => {
            assert_eq!(element, "breaker");
            assert!(*time > 0.35 && *time < 0.5, "failure time {time}");
        }
        other => panic!("unexpected error {other}"),
    }
    let ts = &err.partial.series;
    assert_eq!(ts.len(), 4, "rows at 0, 0.1, 0.2, 0.3: {:?}", ts.t);
    assert!((ts.q_row(3)[0] - 3.0).abs() < 1e-9, "s at 0.3 s");
    assert!(err.partial.system.is_some());
    assert!(err.to_string().contains("breaker"));
}

#[test]
fn non_finite_force_names_the_body() {
    let mut b = SystemBuilder::new(Track::straight());
    let body = small_vehicle(&mut b, 0.0, 10.0, "car");
    b.add_force(Breaker {
        bodies: [body],
        t_fail: -1.0,
        nan: true,
    });
    let mut sys = b.build().unwrap();
    match sys.initial_state(0.0) {
        Err(engine::EngineError::NonFiniteForce { body, .. }) => assert_eq!(body, "car"),
        other => panic!("expected NonFiniteForce, got {other:?}"),
    }
}

/// `y^2 + 1 = 0` has no real solution.
struct Impossible {
    bodies: [BodyHandle; 1],
    dep: [LocalCoord; 1],
}

impl Constraint for Impossible {
    fn name(&self) -> &str {
        "impossible"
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
        c[0] = ctx.q[1] * ctx.q[1] + 1.0;
    }
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
        jac[..6].fill(0.0);
        jac[1] = 2.0 * ctx.q[1] + 1e-3;
    }
}

#[test]
fn newton_failure_names_the_constraint_and_is_recoverable() {
    let mut b = SystemBuilder::new(Track::straight());
    let body = b.add_body(
        RigidBody::new("m", 1.0, [1.0; 3]),
        [0.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        [0.0; 6],
    );
    b.add_constraint(Impossible {
        bodies: [body],
        dep: [LocalCoord::Body {
            slot: 0,
            coord: Coord::Y,
        }],
    });
    let mut sys = b.build().unwrap();
    let e = sys.initial_state(0.0).unwrap_err();
    match &e {
        engine::EngineError::ConstraintNewton {
            constraint,
            residual,
            ..
        } => {
            assert_eq!(constraint, "impossible");
            assert!(*residual >= 1.0);
        }
        other => panic!("unexpected {other}"),
    }
    assert!(e.is_recoverable());
    assert!(matches!(
        e.to_rhs_error(),
        integrators::RhsError::Recoverable { .. }
    ));
}

#[test]
fn invalid_models_are_errors() {
    let mut b = SystemBuilder::new(Track::straight());
    b.add_body(RigidBody::new("m", -1.0, [1.0; 3]), [0.0; 6], [0.0; 6]);
    assert!(matches!(
        b.build(),
        Err(engine::EngineError::InvalidModel { .. })
    ));
    // Two constraints making the same coordinate dependent.
    let mut b = SystemBuilder::new(Track::straight());
    let body = b.add_body(RigidBody::new("m", 1.0, [1.0; 3]), [0.0; 6], [0.0; 6]);
    b.add_constraint(PrescribedCoordinate::driving(body, 0.0, 1.0));
    b.add_constraint(PrescribedCoordinate::lock("again", body, Coord::S, 0.0));
    assert!(matches!(
        b.build(),
        Err(engine::EngineError::InvalidModel { .. })
    ));
}

/// The stiff integrator gives the same settled curve force as Dormand-Prince,
/// in far fewer steps.
#[test]
fn ndf_runs_the_driven_vehicle() {
    let r = 300.0;
    let v = 20.0;
    let m = 1000.0;
    let track = TrackBuilder::new()
        .tangent(5.0)
        .transition(40.0, r, CurveDirection::Left, 0.0)
        .curve(400.0, r, CurveDirection::Left, 0.0)
        .build()
        .unwrap();
    let mut b = SystemBuilder::new(track);
    small_vehicle(&mut b, 0.0, v, "car");
    let sys = b.build().unwrap();
    let mut opts = SimulationOptions::new(
        6.0,
        0.1,
        SolverOptions {
            max_step: 5e-3,
            ..SolverOptions::with_tolerances(1e-7, 1e-9)
        },
    );
    opts.solver = engine::SolverChoice::Ndf;
    let res = simulate(sys, &opts).unwrap();
    let last = res.series.len() - 1;
    let fy: f64 = (0..4)
        .map(|i| res.series.output(&format!("car.spring{i}.fy")).unwrap()[last])
        .sum();
    let y = res.series.q_row(last)[1];
    let exact = m * v * v * (r - y) / (r * r);
    eprintln!(
        "ndf: fy {fy} vs {exact}, {:?}, engine {:?}, wall {:.3} s",
        res.integrator_stats, res.engine_stats, res.wall_time
    );
    assert!(
        (fy - exact).abs() < 1e-4 * exact,
        "lateral force {fy} vs {exact}"
    );
}

/// The quasi-static helper puts the sprung body at `z = z_design - m g / (4 k)`.
#[test]
fn static_equilibrium_of_the_small_vehicle() {
    let mut b = SystemBuilder::new(Track::straight());
    let body = small_vehicle(&mut b, 0.0, 10.0, "car");
    let mut sys = b.build().unwrap();
    let coords: Vec<usize> = [Coord::Y, Coord::Z, Coord::Roll, Coord::Pitch, Coord::Yaw]
        .iter()
        .map(|&c| sys.coordinate_index(body, c))
        .collect();
    let res = sys.static_equilibrium(0.0, &coords, 1e-10, 20).unwrap();
    assert!(res < 1e-10, "residual acceleration {res}");
    let z = sys.q()[2];
    let exact = 0.8 - 1000.0 * 9.81 / (4.0 * 1.0e6);
    assert!((z - exact).abs() < 1e-10, "z = {z}, expected {exact}");
}

/// The sparsity pattern contains every structurally non-zero entry of a
/// finite-difference Jacobian (two vehicles coupled by a bushing, a third alone).
#[test]
fn sparsity_pattern_covers_the_jacobian() {
    let mut b = SystemBuilder::new(curved_track());
    let a = small_vehicle(&mut b, 0.0, 10.0, "a");
    let c = small_vehicle(&mut b, 15.0, 10.0, "c");
    small_vehicle(&mut b, 30.0, 10.0, "d");
    b.add_force(Bushing::new(
        "coupler",
        a,
        Vector3::new(-5.0, 0.0, 0.0),
        BushingEnd::Body(c, Vector3::new(5.0, 0.0, 0.0)),
        ElementFrame::Body(a),
        1e5,
        1e5,
        1e3,
        1e3,
    ));
    let mut sys = b.build().unwrap();
    let x0 = sys.initial_state(0.0).unwrap();
    let n = sys.dim();
    let pat = sys.sparsity().unwrap();
    assert_eq!(pat.n, n);
    let mut f0 = vec![0.0; n];
    let mut f1 = vec![0.0; n];
    sys.rhs_in_place(0.0, &x0, &mut f0).unwrap();
    let mut zeros_outside = 0;
    for j in 0..n {
        let mut x = x0.clone();
        x[j] += 1e-6;
        sys.rhs_in_place(0.0, &x, &mut f1).unwrap();
        for i in 0..n {
            if (f1[i] - f0[i]).abs() > 1e-12 {
                assert!(
                    pat.col_rows[j].contains(&i),
                    "entry ({i}, {j}) outside the pattern"
                );
            }
        }
        zeros_outside += n - pat.col_rows[j].len();
    }
    // The third vehicle is uncoupled: a good share of the matrix is structurally zero.
    assert!(
        zeros_outside > n * n / 3,
        "pattern too dense: {zeros_outside} zeros"
    );
}

/// Analytic gamma of the knife-edge test constraint against the default
/// finite-difference gamma (checks both).
#[test]
fn knife_edge_gamma_matches_finite_differences() {
    use engine::test_models::ParabolicKnifeEdge;
    let mut c = ParabolicKnifeEdge::new(BodyHandle(0), 2.0, 0.46, 0.75);
    let track = Track::straight();
    let q = [1.0, 0.004, 0.46, 0.002, 0.3, 0.01, -0.004, -0.0039];
    let qd = [10.0, 0.05, 0.01, 0.03, 21.0, 0.02, -0.05, -0.049];
    let ctx = ConstraintContext {
        t: 0.3,
        q: &q,
        qdot: &qd,
        track: &track,
    };
    let mut s = engine::ConstraintScratch::new(4, 8);
    let mut g_an = [0.0; 4];
    let mut g_fd = [0.0; 4];
    c.gamma_in_place(&ctx, &mut s, &mut g_an);
    engine::finite_difference_gamma(&mut c, &ctx, &mut s, &mut g_fd);
    for i in 0..4 {
        assert!(
            (g_an[i] - g_fd[i]).abs() < 1e-8 * (1.0 + g_an[i].abs()),
            "{g_an:?} vs {g_fd:?}"
        );
    }
}

/// Bogie-like model with the knife-edge test constraints: the constraints hold
/// along the run (the dependent coordinates and the extras are solved), the
/// frame settles on its springs, and the engine work per RHS is recorded.
#[test]
fn bogie_like_model_runs_with_ndf() {
    let mut b = SystemBuilder::new(curved_track());
    let [w1, _w2, frame] = engine::test_models::bogie_like(&mut b, 3.0, 10.0);
    let sys = b.build().unwrap();
    assert_eq!(sys.num_clusters(), 3);
    assert_eq!(sys.num_coordinates(), 3 * 6 + 4);
    let mut opts = SimulationOptions::new(
        2.0,
        0.01,
        SolverOptions {
            max_step: 5e-4,
            ..SolverOptions::with_tolerances(1e-6, 1e-8)
        },
    );
    opts.solver = engine::SolverChoice::Ndf;
    let res = simulate(sys, &opts).unwrap();
    let ts = &res.series;
    let last = ts.len() - 1;
    let q = ts.q_row(last);
    // Knife-edge residual at the last output (recomputed here).
    let (y, z, phi, sl) = (q[1], q[2], q[3], q[18]);
    let r1 = y + sl + phi * (0.46 + 2.0 * sl * sl);
    let r2 = z + phi * (0.75 + sl) - 2.0 * sl * sl - 0.46;
    assert!(
        r1.abs() < 1e-10 && r2.abs() < 1e-10,
        "constraint residuals {r1:e} {r2:e}"
    );
    let _ = (w1, frame);
    eprintln!(
        "bogie-like (mock contact, no creep): {} steps, {} rhs, {:?}, wall {:.4} s for 2 s",
        res.integrator_stats.steps,
        res.engine_stats.rhs_evaluations,
        res.engine_stats,
        res.wall_time
    );
    assert_eq!(res.engine_stats.newton_failures, 0);
}

/// Force elements see the constraint extras and the previous step's reactions.
#[test]
fn force_elements_read_extras_and_accepted_reactions() {
    use std::sync::{Arc, Mutex};
    struct Probe {
        bodies: [BodyHandle; 1],
        c: engine::ConstraintHandle,
        seen: Arc<Mutex<(Vec<f64>, Vec<f64>)>>,
    }
    impl engine::ForceElement for Probe {
        fn name(&self) -> &str {
            "probe"
        }
        fn bodies(&self) -> &[BodyHandle] {
            &self.bodies
        }
        fn add_forces_in_place(
            &mut self,
            ctx: &engine::ForceContext,
            _out: &mut engine::BodyWrenches,
        ) -> Result<(), engine::EngineError> {
            if let Ok(mut s) = self.seen.try_lock() {
                s.0.clear();
                s.0.extend_from_slice(ctx.extras(self.c));
                s.1.clear();
                s.1.extend_from_slice(ctx.reactions(self.c));
            }
            Ok(())
        }
    }
    let mut b = SystemBuilder::new(Track::straight());
    let w = b.add_body(
        RigidBody::new("ws", 1500.0, [700.0, 120.0, 700.0]),
        [0.0, 0.002, 0.46, 0.0, 0.0, 0.0],
        [0.0; 6],
    );
    b.add_force(Gravity::standard(vec![w]));
    let c = b.add_constraint(engine::test_models::ParabolicKnifeEdge::new(
        w, 2.0, 0.46, 0.75,
    ));
    let seen = Arc::new(Mutex::new((Vec::new(), Vec::new())));
    b.add_force(Probe {
        bodies: [w],
        c,
        seen: seen.clone(),
    });
    let mut sys = b.build().unwrap();
    let x0 = sys.initial_state(0.0).unwrap();
    let sl = sys.q()[sys.extra_index(c, 0)];
    let lam0 = sys.accepted_reactions(c).to_vec();
    // Lateral balance: s_l = -y - roll (r0 + f(s_l)) (first equation).
    assert!((sl + 0.002 + sys.q()[3] * (0.46 + 2.0 * sl * sl)).abs() < 1e-12);
    // Wheelset at rest on the knife edges: the vertical reactions carry its
    // weight. Rows 1 and 3 (the vertical ones) have dC/dz = 1, so with
    // M qdd = Q - C_q^T lambda the vertical balance is
    // m zdd = -m g - (lambda_1 + lambda_3); zdd is not zero (the wheelset
    // starts off-centre and slides down the parabolas) but small.
    let (m, g) = (1500.0, 9.81);
    let zdd = sys.qddot()[sys.coordinate_index(w, engine::Coord::Z)];
    let lift = -(lam0[1] + lam0[3]);
    eprintln!(
        "vertical reactions {lift} N, weight {} N, zdd {zdd} m/s^2",
        m * g
    );
    assert!(
        (lift - m * (g + zdd)).abs() < 1e-9 * m * g,
        "vertical reactions {lift} N vs m (g + zdd) = {} N",
        m * (g + zdd)
    );
    assert!(
        (lift - m * g).abs() < 1e-3 * m * g,
        "vertical reactions {lift} N do not carry the weight {} N",
        m * g
    );
    let mut dx = vec![0.0; sys.dim()];
    sys.rhs_in_place(0.0, &x0, &mut dx).unwrap();
    let s = seen.lock().unwrap();
    assert_eq!(s.0.len(), 2);
    assert!((s.0[0] - sl).abs() < 1e-12);
    assert_eq!(s.1, lam0, "force elements read the accepted multipliers");
}
