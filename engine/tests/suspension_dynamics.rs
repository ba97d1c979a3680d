//! Suspension elements in motion, against analytic solutions: the series
//! spring-damper (Maxwell element, whose damper deflection is an internal
//! state integrated with the bodies) under a constant elongation rate and as
//! the support of a free mass, with the explicit and the implicit integrator
//! (the latter through the Jacobian including the internal state).

use engine::{
    Attachment, Coord, PrescribedCoordinate, RigidBody, Rod, SeriesSpringDamper, SimulationOptions,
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
                Rod::new(
                    "damper",
                    Attachment::body(a, Vector3::zeros()),
                    Attachment::body(bb, Vector3::zeros()),
                ),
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
                Rod::new(
                    "damper",
                    Attachment::body(a, Vector3::zeros()),
                    Attachment::body(mass, Vector3::zeros()),
                ),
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

/// The Jacobian sparsity includes the internal state: its column holds its
/// own row and the acceleration rows of the bodies it couples, and its row
/// appears in those bodies' columns, but not in an unrelated body's.
#[test]
fn sparsity_pattern_covers_internal_states() {
    let track = TrackBuilder::new().tangent(100.0).build().unwrap();
    let mut b = SystemBuilder::new(track);
    let mk = |n: &str| RigidBody::new(n, 500.0, [50.0; 3]);
    let a = b.add_body(mk("a"), [10.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0; 6]);
    let c = b.add_body(mk("c"), [12.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0; 6]);
    let _other = b.add_body(mk("other"), [20.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0; 6]);
    b.add_force(
        SeriesSpringDamper::new(
            Rod::new(
                "damper",
                Attachment::body(a, Vector3::zeros()),
                Attachment::body(c, Vector3::zeros()),
            ),
            K,
            C,
        )
        .unwrap(),
    );
    let sys = b.build().unwrap();
    let p = sys.sparsity().unwrap();
    let ns = 18;
    assert_eq!(p.n, 2 * ns + 1);
    let z = 2 * ns;
    let zcol = &p.col_rows[z];
    assert!(zcol.contains(&z));
    for i in 0..12 {
        assert!(
            zcol.contains(&(ns + i)),
            "z column lacks acceleration row {i}"
        );
        assert!(p.col_rows[i].contains(&z) && p.col_rows[ns + i].contains(&z));
    }
    for i in 12..18 {
        assert!(!zcol.contains(&(ns + i)) && !p.col_rows[i].contains(&z));
    }
}

/// A suspension specified at its loaded design position: a car body on four
/// bushings whose points coincide at the design height, with the static load
/// as preload (or, equivalently, the free position as offset), stays at rest
/// under gravity: zero accelerations at the start.
#[test]
fn preload_or_free_offset_hold_a_body_at_its_design_position() {
    use engine::{BushingParameters, ElementFrame, GeneralBushing, Gravity};
    let (m, k) = (32_000.0, 430e3);
    let w = m * 9.81 / 4.0;
    for by_preload in [true, false] {
        let track = TrackBuilder::new().tangent(100.0).build().unwrap();
        let mut b = SystemBuilder::new(track);
        let body = b.add_body(
            RigidBody::new("car", m, [56_800.0, 1.97e6, 1.97e6]),
            [10.0, 0.0, 1.8, 0.0, 0.0, 0.0],
            [0.0; 6],
        );
        b.add_force(Gravity::standard(vec![body]));
        for (x, y) in [(9.5, 1.0), (9.5, -1.0), (-9.5, 1.0), (-9.5, -1.0)] {
            let mut p = BushingParameters {
                stiffness: Vector3::new(160e3, 160e3, k),
                ..Default::default()
            };
            if by_preload {
                p.preload = Vector3::new(0.0, 0.0, w);
            } else {
                // Free position: point 2 (track) w / k above point 1.
                p.free_offset = Vector3::new(0.0, 0.0, -w / k);
            }
            b.add_force(
                GeneralBushing::new(
                    format!("secondary{x}{y}"),
                    Attachment::body(body, Vector3::new(x, y, -0.9725)),
                    Attachment::track(body, Vector3::new(x, y, 0.8275)),
                    ElementFrame::Body(body),
                    p,
                )
                .unwrap(),
            );
        }
        let mut sys = b.build().unwrap();
        let x0 = sys.initial_state(0.0).unwrap();
        let mut dx = vec![0.0; sys.dim()];
        sys.rhs_in_place(0.0, &x0, &mut dx).unwrap();
        let worst = dx[6..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(
            worst < 1e-10,
            "by_preload {by_preload}: accelerations {dx:?}"
        );
    }
}
