//! Suspension elements in motion, against analytic solutions: the series
//! spring-damper (Maxwell element, whose damper deflection is an internal
//! state integrated with the bodies) under a constant elongation rate and as
//! the support of a free mass, with the explicit and the implicit integrator
//! (the latter through the Jacobian including the internal state).

use engine::{
    Attachment, Coord, PrescribedCoordinate, RigidBody, SeriesSpringDamper, SimulationOptions,
    SolverChoice, SystemBuilder, simulate,
};
use integrators::{OdeProblem, SolverOptions};
use nalgebra::Vector3;
use wheel_rail::track::TrackBuilder;

const K: f64 = 1.0e6;
const C: f64 = 2.0e4;

fn options(solver: SolverChoice, t_end: f64) -> SimulationOptions {
    let mut o = SimulationOptions::new(
        t_end,
        0.01,
        SolverOptions {
            max_step: 5e-3,
            ..SolverOptions::with_tolerances(1e-9, 1e-11)
        },
    );
    o.solver = solver;
    o
}

/// Body A held at s = 10 m, body B driven at `v` from s = 12 m (both by
/// driving constraints), a Maxwell element between their centres: the
/// tension is `F(t) = c v (1 - exp(-k t / c))`.
#[test]
fn maxwell_element_under_a_constant_elongation_rate() {
    let v = 0.05;
    for solver in [SolverChoice::DormandPrince, SolverChoice::Ndf] {
        let track = TrackBuilder::new().tangent(100.0).build().unwrap();
        let mut b = SystemBuilder::new(track);
        let a = b.add_body(
            RigidBody::new("a", 500.0, [50.0; 3]),
            [10.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0; 6],
        );
        let bb = b.add_body(
            RigidBody::new("b", 500.0, [50.0; 3]),
            [12.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [v, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        b.add_force(
            SeriesSpringDamper::new(
                "damper",
                Attachment::body(a, Vector3::zeros()),
                Attachment::body(bb, Vector3::zeros()),
                K,
                C,
            )
            .unwrap(),
        );
        b.add_constraint(PrescribedCoordinate::new("a.hold", a, Coord::S, 10.0, 0.0));
        b.add_constraint(PrescribedCoordinate::new("b.drive", bb, Coord::S, 12.0, v));
        let sys = b.build().unwrap();
        assert_eq!(sys.num_internal_states(), 1);
        assert_eq!(sys.dim(), 2 * (12 - 2) + 1);
        let res = simulate(sys, &options(solver, 0.2)).unwrap();
        let f = res.series.output("damper.force").unwrap();
        let mut worst = 0.0f64;
        for (t, f) in res.series.t.iter().zip(&f) {
            let exact = C * v * (1.0 - (-K * t / C).exp());
            worst = worst.max((f - exact).abs());
        }
        assert!(
            worst < 1e-5 * C * v,
            "{solver:?}: max error {worst} N of {} N",
            C * v
        );
    }
}

/// A free mass m on a Maxwell element to a held body, launched at `v0` with
/// the element relaxed: `m x'' = -k (x - lambda)`, `c lambda' = k (x -
/// lambda)` has the roots 0 and `-sigma +- i omega` with `sigma = k / (2 c)`,
/// `omega = sqrt(k / m - sigma^2)`, so `x(t) = A + exp(-sigma t) (B cos
/// omega t + C sin omega t)` with `B = -A = -2 sigma v0 / (sigma^2 +
/// omega^2)`, `C = v0 (omega^2 - sigma^2) / (omega (sigma^2 + omega^2))`.
#[test]
fn mass_on_a_maxwell_element_follows_the_analytic_response() {
    let (m, v0) = (1000.0, 0.1);
    let sigma = K / (2.0 * C);
    let omega = (K / m - sigma * sigma).sqrt();
    let den = sigma * sigma + omega * omega;
    let bb = -2.0 * sigma * v0 / den;
    let cc = v0 * (omega * omega - sigma * sigma) / (omega * den);
    for solver in [SolverChoice::DormandPrince, SolverChoice::Ndf] {
        let track = TrackBuilder::new().tangent(100.0).build().unwrap();
        let mut b = SystemBuilder::new(track);
        let a = b.add_body(
            RigidBody::new("a", 500.0, [50.0; 3]),
            [10.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0; 6],
        );
        let mass = b.add_body(
            RigidBody::new("m", m, [50.0; 3]),
            [12.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [v0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        b.add_force(
            SeriesSpringDamper::new(
                "damper",
                Attachment::body(a, Vector3::zeros()),
                Attachment::body(mass, Vector3::zeros()),
                K,
                C,
            )
            .unwrap(),
        );
        b.add_constraint(PrescribedCoordinate::new("a.hold", a, Coord::S, 10.0, 0.0));
        let sys = b.build().unwrap();
        let res = simulate(sys, &options(solver, 0.5)).unwrap();
        let s = res.series.coordinate("m.s").unwrap();
        let mut worst = 0.0f64;
        for (t, s) in res.series.t.iter().zip(&s) {
            let x = -bb + (-sigma * t).exp() * (bb * (omega * t).cos() + cc * (omega * t).sin());
            worst = worst.max((s - 12.0 - x).abs());
        }
        // Amplitude about v0 / omega = 5 mm.
        assert!(worst < 1e-7, "{solver:?}: max error {worst} m");
        assert!(res.integrator_stats.steps > 10);
    }
}
