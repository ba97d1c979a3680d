//! Regression test for issue 16, "Suspension on a wheelset spins with the
//! wheel": a bushing attached to a wheelset used the wheelset's body frame,
//! which includes its spin (pitch) rotation, so with k_axial != k_shear the
//! stiffness alternated between the two values twice per revolution (a
//! wheelset on two bushings to the track with k_axial = 10 k_shear
//! oscillated vertically at 11.9 Hz where k_axial = k_shear gives 5.7 Hz).
//! On the non-rotating axle-box frame the vertical bounce and the lateral
//! mode have their analytic frequencies `sqrt(2 k / m) / (2 pi)`.

use engine::{
    Attachment, Bushing, BushingEnd, BushingParameters, ElementFrame, GeneralBushing, RigidBody,
    SimulationOptions, SystemBuilder, simulate,
};
use integrators::SolverOptions;
use nalgebra::Vector3;
use std::f64::consts::PI;
use wheel_rail::track::TrackBuilder;

const M: f64 = 1109.0;
const K_SHEAR: f64 = 7.1e5;
const K_AXIAL: f64 = 7.1e6;
const R0: f64 = 0.46;
const V: f64 = 10.0;

/// Frequency (Hz) of a signal from its mean-crossings (linear interpolation).
fn frequency(t: &[f64], x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut crossings = Vec::new();
    for i in 1..x.len() {
        let (a, b) = (x[i - 1] - mean, x[i] - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push(t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a));
        }
    }
    assert!(crossings.len() >= 4, "too few cycles: {crossings:?}");
    (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0])
}

/// Vertical and lateral frequencies (Hz) of a spinning wheelset on two
/// bushings (axial along z, k_axial = 10 k_shear) to the track, started 1 mm
/// up and 1 mm left; `axle_box` selects the fixed attachment.
fn run(axle_box: bool) -> (f64, f64) {
    let track = TrackBuilder::new().tangent(100.0).build().unwrap();
    let mut b = SystemBuilder::new(track);
    let ws = b.add_body(
        RigidBody::new("wheelset", M, [605.9, 61.6, 605.9]),
        [5.0, 1e-3, R0 + 1e-3, 0.0, 0.0, 0.0],
        [V, 0.0, 0.0, 0.0, V / R0, 0.0],
    );
    for y in [1.0, -1.0] {
        let p1 = Vector3::new(0.0, y, 0.0);
        let p2 = Vector3::new(0.0, y, R0);
        let name = format!("primary{y}");
        if axle_box {
            b.add_force(
                GeneralBushing::new(
                    name,
                    Attachment::axle_box(ws, p1),
                    Attachment::track(ws, p2),
                    ElementFrame::AxleBox(ws),
                    BushingParameters {
                        stiffness: Vector3::new(K_SHEAR, K_SHEAR, K_AXIAL),
                        ..Default::default()
                    },
                )
                .unwrap(),
            );
        } else {
            // The original bushing on the wheelset's own (spinning) frame.
            b.add_force(Bushing::new(
                name,
                ws,
                p1,
                BushingEnd::Track(p2),
                ElementFrame::Body(ws),
                K_AXIAL,
                K_SHEAR,
                0.0,
                0.0,
            ));
        }
    }
    let sys = b.build().unwrap();
    let opts = SolverOptions {
        max_step: 2e-3,
        ..SolverOptions::with_tolerances(1e-9, 1e-12)
    };
    let res = simulate(sys, &SimulationOptions::new(1.5, 2e-4, opts)).unwrap();
    let t = &res.series.t;
    let z = res.series.coordinate("wheelset.z").unwrap();
    let y = res.series.coordinate("wheelset.y").unwrap();
    (frequency(t, &z), frequency(t, &y))
}

#[test]
fn issue_16_suspension_on_wheelset_spins_with_wheel() {
    let fz = (2.0 * K_AXIAL / M).sqrt() / (2.0 * PI);
    let fy = (2.0 * K_SHEAR / M).sqrt() / (2.0 * PI);
    let (mz, my) = run(true);
    eprintln!(
        "axle box: vertical {mz:.3} Hz (analytic {fz:.3}), lateral {my:.3} Hz (analytic {fy:.3})"
    );
    assert!((mz / fz - 1.0).abs() < 3e-3, "vertical {mz} Hz vs {fz} Hz");
    assert!((my / fy - 1.0).abs() < 3e-3, "lateral {my} Hz vs {fy} Hz");
    // The spinning body frame reproduces the bug: the vertical stiffness
    // alternates between k_axial and k_shear, far from the analytic value.
    let (bz, by) = run(false);
    eprintln!("spinning frame: vertical {bz:.3} Hz, lateral {by:.3} Hz");
    assert!((bz / fz - 1.0).abs() > 0.1, "spinning frame gave {bz} Hz");
}
