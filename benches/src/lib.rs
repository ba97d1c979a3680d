//! Shared fixtures for the criterion benchmarks in `benches/`.

use engine::test_models::small_vehicle;
use engine::{System, SystemBuilder};

/// `n` copies of the engine's small test vehicle (a body on four bushings
/// to the track, gravity, driving constraint), spread over tangent,
/// transition and curve, and a state with some motion in every
/// coordinate: the fixture of `engine_rhs/small_vehicles` and of
/// `examples/rhs_fleet.rs` (callgrind count, `benches/callgrind_rhs_linearity.sh`).
pub fn small_vehicle_fleet(n: usize) -> (System, Vec<f64>) {
    let track = engine::test_models::curve_track();
    let mut b = SystemBuilder::new(track);
    for k in 0..n {
        small_vehicle(&mut b, 20.0 + 12.0 * k as f64, 20.0, &format!("car{k}"));
    }
    let mut sys = b.build().expect("fleet system");
    let mut x = sys.initial_state(0.0).expect("fleet initial state");
    let ns = x.len() / 2;
    for (i, v) in x.iter_mut().enumerate() {
        *v += if i < ns { 1e-3 } else { 1e-2 } * ((i % 7) as f64 - 3.0);
    }
    (sys, x)
}
