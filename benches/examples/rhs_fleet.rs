//! `rhs_fleet N K`: builds [`railkec_benches::small_vehicle_fleet`] with N
//! vehicles and evaluates the engine's right-hand side K times (the
//! `engine_rhs/small_vehicles` benchmark's work, without criterion), for
//! instruction counts under callgrind (`benches/callgrind_rhs_linearity.sh`).

use integrators::OdeProblem;
use std::hint::black_box;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("usage: rhs_fleet N K (integers)"))
        .collect();
    let [n, k] = args[..] else {
        panic!("usage: rhs_fleet N K");
    };
    let (mut sys, x) = railkec_benches::small_vehicle_fleet(n);
    let mut dx = vec![0.0; sys.dim()];
    let mut acc = 0.0;
    for _ in 0..k {
        sys.rhs_in_place(black_box(1e-3), black_box(&x), &mut dx)
            .expect("rhs");
        acc += black_box(dx[0]);
    }
    println!("{n} vehicles, {k} RHS evaluations, dx[0] sum {acc:e}");
}
