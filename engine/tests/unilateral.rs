//! Unilateral constraint rows (issue 17 part 2): release when the reaction
//! pulls, landing by the impulse-momentum balance, restitution, checked
//! against closed-form rigid-body mechanics.

use engine::{
    BodyHandle, BodyWrenches, Constraint, ConstraintContext, Coord, EngineError, ForceContext,
    ForceElement, Gravity, LocalCoord, RigidBody, SimulationOptions, SolverChoice, SystemBuilder,
    UnilateralEventKind, UnilateralLaw, simulate,
};
use integrators::{OdeProblem, SolverOptions};
use wheel_rail::track::TrackBuilder;

const G: f64 = 9.81;

const Z: LocalCoord = LocalCoord::Body {
    slot: 0,
    coord: Coord::Z,
};
const ROLL: LocalCoord = LocalCoord::Body {
    slot: 0,
    coord: Coord::Roll,
};

/// Floor contacts of body points at lateral offsets `a[i]` (body frame):
/// row i is the point's height `z + a_i sin(roll)` (>= 0, unilateral).
struct Supports {
    bodies: [BodyHandle; 1],
    a: Vec<f64>,
    active: Vec<bool>,
    dep: Vec<LocalCoord>,
    rows: Vec<usize>,
    law: UnilateralLaw,
}

impl Supports {
    fn new(body: BodyHandle, a: &[f64], active: &[bool], law: UnilateralLaw) -> Self {
        let mut s = Self {
            bodies: [body],
            a: a.to_vec(),
            active: active.to_vec(),
            dep: Vec::new(),
            rows: (0..a.len()).collect(),
            law,
        };
        s.update();
        s
    }
    fn update(&mut self) {
        let n = self.active.iter().filter(|&&a| a).count();
        self.dep = [Z, ROLL][..n].to_vec();
    }
}

impl Constraint for Supports {
    fn name(&self) -> &str {
        "supports"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn num_equations(&self) -> usize {
        self.a.len()
    }
    fn dependent(&self) -> &[LocalCoord] {
        &self.dep
    }
    fn unilateral_rows(&self) -> &[usize] {
        &self.rows
    }
    fn is_row_active(&self, row: usize) -> bool {
        self.active[row]
    }
    fn set_row_active(&mut self, row: usize, active: bool) {
        self.active[row] = active;
        self.update();
    }
    fn unilateral_law(&self, _row: usize) -> UnilateralLaw {
        self.law
    }
    fn residual_in_place(&mut self, ctx: &ConstraintContext, c: &mut [f64]) {
        for (i, a) in self.a.iter().enumerate() {
            c[i] = ctx.q[2] + a * ctx.q[3].sin();
        }
    }
    fn jacobian_in_place(&mut self, ctx: &ConstraintContext, jac: &mut [f64]) {
        let m = self.a.len();
        jac[..6 * m].fill(0.0);
        for (i, a) in self.a.iter().enumerate() {
            jac[i + 2 * m] = 1.0;
            jac[i + 3 * m] = a * ctx.q[3].cos();
        }
    }
}

/// An upward force `rate * t` (N) at the body's centre.
struct RampForce {
    bodies: [BodyHandle; 1],
    rate: f64,
}

impl ForceElement for RampForce {
    fn name(&self) -> &str {
        "ramp"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn add_forces_in_place(
        &mut self,
        ctx: &ForceContext,
        out: &mut BodyWrenches,
    ) -> Result<(), EngineError> {
        out.add_force(
            self.bodies[0],
            &nalgebra::Vector3::new(0.0, 0.0, self.rate * ctx.t()),
        );
        Ok(())
    }
}

fn options(t_end: f64, solver: SolverChoice) -> SimulationOptions {
    let mut so = SolverOptions::with_tolerances(1e-9, 1e-12);
    so.max_step = 1e-3;
    let mut o = SimulationOptions::new(t_end, 1e-2, so);
    o.solver = solver;
    o
}

fn track() -> wheel_rail::track::Track {
    TrackBuilder::new().tangent(100.0).build().unwrap()
}

/// A ball dropped from h with a lateral velocity: it lands at sqrt(2h/g)
/// with speed sqrt(2 g h), plastically (vertical velocity 0, lateral and
/// forward velocity kept: the impulse is vertical), then rests with the
/// reaction -m g.
#[test]
fn plastic_drop_lands_at_the_ballistic_time_and_keeps_tangential_velocity() {
    let (m, h, vy, vs) = (3.0, 0.2, 0.4, 2.0);
    for solver in [SolverChoice::DormandPrince, SolverChoice::Ndf] {
        let mut b = SystemBuilder::new(track());
        let body = b.add_body(
            RigidBody::new("ball", m, [0.1, 0.1, 0.1]),
            [0.0, 0.0, h, 0.0, 0.0, 0.0],
            [vs, vy, 0.0, 0.0, 0.0, 0.0],
        );
        b.add_force(Gravity::standard(vec![body]));
        let c = b.add_constraint(Supports::new(
            body,
            &[0.0],
            &[false],
            UnilateralLaw::default(),
        ));
        let sys = b.build().unwrap();
        assert_eq!(sys.dim(), 12, "released: all six coordinates free");
        let t_end = 0.5;
        let res = simulate(sys, &options(t_end, solver)).unwrap();
        let sys = res.system.unwrap();
        let ev = sys.unilateral_events();
        assert_eq!(ev.len(), 1, "{ev:#?}");
        let e = &ev[0];
        let t_land = (2.0 * h / G).sqrt();
        assert_eq!(e.kind, UnilateralEventKind::Landing);
        assert!(e.attached);
        assert!((e.time - t_land).abs() < 1e-7, "{} vs {t_land}", e.time);
        assert!((e.approach_speed + G * t_land).abs() < 1e-6 * G * t_land);
        assert!(e.rebound_speed.abs() < 1e-12);
        assert!((e.peak_gap - h).abs() < 1e-4 * h, "peak {}", e.peak_gap);
        assert_eq!(sys.dim(), 10, "landed: z dependent");
        let qd = sys.qdot();
        assert!((qd[1] - vy).abs() < 1e-9 && (qd[0] - vs).abs() < 1e-9);
        assert!(qd[2].abs() < 1e-12 && sys.q()[2].abs() < 1e-10);
        assert!((sys.reactions(c)[0] + m * G).abs() < 1e-8 * m * G);
        let y = sys.q()[1];
        assert!((y - vy * t_end).abs() < 1e-6, "y {y}");
    }
}

/// Newton's restitution e: each rebound leaves at e times the impact speed,
/// the flights follow the closed-form geometric series, the peak heights
/// are (e v)^2 / 2g, and the sequence ends plastically once the rebound
/// would be slower than `min_rebound_speed`.
#[test]
fn bouncing_ball_follows_the_restitution_series_and_comes_to_rest() {
    let (h, e) = (0.05, 0.5);
    let law = UnilateralLaw {
        restitution: e,
        min_rebound_speed: 0.01,
        ..UnilateralLaw::default()
    };
    let mut b = SystemBuilder::new(track());
    let body = b.add_body(
        RigidBody::new("ball", 1.0, [0.1, 0.1, 0.1]),
        [0.0, 0.0, h, 0.0, 0.0, 0.0],
        [0.0; 6],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(Supports::new(body, &[0.0], &[false], law));
    let res = simulate(
        b.build().unwrap(),
        &options(1.0, SolverChoice::DormandPrince),
    )
    .unwrap();
    let sys = res.system.unwrap();
    let ev = sys.unilateral_events();
    let mut v = (2.0 * G * h).sqrt();
    let mut t = v / G;
    let mut landings = 0;
    for (k, ev) in ev.iter().enumerate() {
        assert_eq!(ev.kind, UnilateralEventKind::Landing, "event {k}");
        assert!(
            (ev.time - t).abs() < 1e-6,
            "landing {k} at {} vs {t}",
            ev.time
        );
        assert!(
            (ev.approach_speed + v).abs() < 1e-5 * (1.0 + v),
            "landing {k}"
        );
        let peak = if k == 0 { h } else { v * v / (2.0 * G) };
        // Sampled at accepted steps (max step 1 ms): a parabola's top is
        // missed by at most g dt^2 / 8.
        let sampling = G * 1e-6 / 8.0;
        assert!(
            (ev.peak_gap - peak).abs() < 1e-6 * peak + sampling && ev.peak_gap <= peak,
            "peak {k}: {} vs {peak}",
            ev.peak_gap
        );
        landings += 1;
        if e * v < law.min_rebound_speed {
            assert!(
                ev.attached && ev.rebound_speed.abs() < 1e-12,
                "last landing plastic"
            );
            break;
        }
        assert!(!ev.attached);
        assert!(
            (ev.rebound_speed + e * ev.approach_speed).abs() < 1e-9,
            "rebound {k}: {ev:#?}"
        );
        v *= e;
        t += 2.0 * v / G;
    }
    // 0.99 m/s halves below 0.02 m/s after six bounces: the seventh landing is plastic.
    assert_eq!(landings, 7);
    assert_eq!(ev.len(), 7);
    assert!(sys.qdot()[2].abs() < 1e-12 && sys.q()[2].abs() < 1e-10);
}

/// A body resting on the floor under an upward force k t is released when
/// the reaction's tension passes the release tension T, i.e. at
/// t_r = (m g + T) / k, and then rises as z = (T s^2 / 2 + k s^3 / 6) / m
/// with s = t - t_r.
#[test]
fn ramp_force_releases_at_the_tension_and_the_body_rises() {
    let (m, k, tension) = (2.0, 100.0, 5.0);
    let law = UnilateralLaw {
        release_tension: tension,
        ..UnilateralLaw::default()
    };
    for solver in [SolverChoice::DormandPrince, SolverChoice::Ndf] {
        let mut b = SystemBuilder::new(track());
        let body = b.add_body(
            RigidBody::new("block", m, [0.1, 0.1, 0.1]),
            [0.0; 6],
            [0.0; 6],
        );
        b.add_force(Gravity::standard(vec![body]));
        b.add_force(RampForce {
            bodies: [body],
            rate: k,
        });
        let c = b.add_constraint(Supports::new(body, &[0.0], &[true], law));
        let t_end = 0.4;
        let res = simulate(b.build().unwrap(), &options(t_end, solver)).unwrap();
        let sys = res.system.unwrap();
        let ev = sys.unilateral_events();
        assert_eq!(ev.len(), 1, "{ev:#?}");
        let t_r = (m * G + tension) / k;
        assert_eq!(ev[0].kind, UnilateralEventKind::Release);
        assert!((ev[0].time - t_r).abs() < 1e-9, "{} vs {t_r}", ev[0].time);
        assert!((ev[0].tension - tension).abs() < 1e-6);
        assert!(
            !sys.is_row_active(c, 0) && sys.reactions(c)[0] == 0.0,
            "{:?} {ev:#?}",
            sys.reactions(c)
        );
        let s = t_end - t_r;
        let z = (tension * s * s / 2.0 + k * s * s * s / 6.0) / m;
        let got = sys.q()[2];
        assert!((got - z).abs() < 1e-6 * z, "z {got} vs {z}");
    }
}

/// The landing impulse acts only along the landing row: a bar (length 2a,
/// roll inertia m a^2 / 3) falling with speed v and no rotation that lands
/// on one end (tilted by phi) leaves with zdot = -v + v / (1 + 3 cos^2 phi)
/// and a roll rate 3 cos(phi) v / (a (1 + 3 cos^2 phi)) (impulse-momentum
/// balance with the end's velocity zeroed), not with its roll rate kept (the
/// coordinate partitioning answer), and the impulse loses kinetic energy.
#[test]
fn one_end_landing_of_a_bar_follows_the_impulse_momentum_balance() {
    let (m, a, v, phi): (f64, f64, f64, f64) = (5.0, 0.75, 1.3, -0.02);
    let i_roll = m * a * a / 3.0;
    let mut b = SystemBuilder::new(track());
    // The left end (y = +a) is at z + a sin(phi): 1 nm below the floor.
    let z0 = -a * phi.sin() - 2.0 * engine::GAP_TOLERANCE;
    let body = b.add_body(
        RigidBody::new("bar", m, [i_roll, 1.0, 1.0]),
        [0.0, 0.0, z0, phi, 0.0, 0.0],
        [0.0, 0.0, -v, 0.0, 0.0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(Supports::new(
        body,
        &[a, -a],
        &[false, false],
        UnilateralLaw::default(),
    ));
    let mut sys = b.build().unwrap();
    let x = sys.initial_state(0.0).unwrap();
    let ke = |sys: &engine::System| {
        let qd = sys.qdot();
        0.5 * m * qd[2] * qd[2] + 0.5 * i_roll * qd[3] * qd[3]
    };
    sys.evaluate_for_output(0.0, &x).unwrap();
    let before = ke(&sys);
    assert_eq!(sys.pending_unilateral(), Some(0), "the left end touches");
    let x1 = sys.switch_unilateral(0.0, &x, 0).unwrap();
    assert_eq!(x1.len(), 10, "one row active: roll stays free");
    let c2 = 3.0 * phi.cos() * phi.cos();
    let zd = -v + v / (1.0 + c2);
    let rd = 3.0 * phi.cos() * v / (a * (1.0 + c2));
    let qd = sys.qdot();
    assert!((qd[2] - zd).abs() < 1e-9, "zdot {} vs {zd}", qd[2]);
    assert!((qd[3] - rd).abs() < 1e-9, "roll rate {} vs {rd}", qd[3]);
    // The landed end's velocity is zero (plastic).
    assert!((qd[2] + a * phi.cos() * qd[3]).abs() < 1e-9);
    assert!(ke(&sys) < before);
    let e = &sys.unilateral_events()[0];
    assert!((e.approach_speed + v).abs() < 1e-12 && e.attached);
}
