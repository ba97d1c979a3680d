//! Cost of one right-hand-side evaluation of the multibody engine for 1, 4
//! and 16 copies of the small vehicle (a body on four bushings to the track,
//! gravity, driving constraint) on a curved track: the cost should grow
//! linearly with the number of bodies (block-sparse assembly, per-cluster
//! solves).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use engine::{System, SystemBuilder};
use integrators::OdeProblem;
use std::hint::black_box;

fn fleet(n: usize) -> (System, Vec<f64>) {
    railkec_benches::small_vehicle_fleet(n)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("engine_rhs");
    for n in [1usize, 4, 16] {
        let (mut sys, x) = fleet(n);
        let mut dx = vec![0.0; sys.dim()];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("small_vehicles", n), &n, |bch, _| {
            bch.iter(|| {
                sys.rhs_in_place(black_box(1e-3), black_box(&x), &mut dx)
                    .unwrap();
                black_box(dx[0])
            })
        });
    }
    g.finish();
    // The bogie-like test model (two wheelsets on knife-edge test constraints
    // with extras, driven, and a frame on four bushings): the engine part of
    // the paper's Sect. 7.3 case without contact forces.
    let track = engine::test_models::curve_track();
    let mut b = SystemBuilder::new(track);
    engine::test_models::bogie_like(&mut b, 60.0, 10.0);
    let mut sys = b.build().unwrap();
    let x = sys.initial_state(0.0).unwrap();
    let mut dx = vec![0.0; sys.dim()];
    c.bench_function("engine_rhs/bogie_like", |bch| {
        bch.iter(|| {
            // 0.1 ms after the accepted state: the dependent coordinates need a Newton step.
            sys.rhs_in_place(black_box(1e-4), black_box(&x), &mut dx)
                .unwrap();
            black_box(dx[0])
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
