//! Profiling loop: repeated RHS evaluations of a test model.
//!
//! `MODEL=bogie` (default) or `MODEL=fleetN` (N small vehicles), `N_EVAL`
//! evaluations (default 2e6). Prints the time per evaluation; run under
//! `valgrind --tool=callgrind` for load-independent instruction counts.
use engine::SystemBuilder;
use integrators::OdeProblem;
use std::hint::black_box;

fn main() {
    let track = engine::test_models::curve_track();
    let mut b = SystemBuilder::new(track);
    let model = std::env::var("MODEL").unwrap_or_else(|_| "bogie".into());
    if let Some(n) = model.strip_prefix("fleet") {
        let n: usize = n.parse().unwrap_or(1);
        for k in 0..n {
            engine::test_models::small_vehicle(
                &mut b,
                20.0 + 12.0 * k as f64,
                20.0,
                &format!("car{k}"),
            );
        }
    } else {
        engine::test_models::bogie_like(&mut b, 60.0, 10.0);
    }
    let mut sys = b.build().unwrap();
    let x = sys.initial_state(0.0).unwrap();
    let mut dx = vec![0.0; sys.dim()];
    let n: usize = std::env::var("N_EVAL")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2_000_000);
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        sys.rhs_in_place(black_box(1e-4), black_box(&x), &mut dx)
            .unwrap();
    }
    println!(
        "{model}: {:.3} us per rhs; {:?}",
        t0.elapsed().as_secs_f64() / n as f64 * 1e6,
        sys.stats()
    );
}
