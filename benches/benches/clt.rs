//! Contact lookup table and profile evaluation benchmarks (issue 2).
//!
//! * `clt/s1002_uic60_481`: the default `railkec clt` table, S1002 on UIC60
//!   1:40, y in [-12, 12] mm every 0.05 mm (481 samples plus jump location);
//! * `clt/solve_single`: one planar contact solve from scratch at y = 3 mm;
//! * `profile/eval_*`: profile height/slope/curvature evaluation, the kernel
//!   the 3D elastic contact calls per contact search;
//! * `model_build/*`: the model build of a KEC run alone (issue 14), the
//!   built-in S1002 and UIC60 profiles, the scenarios' CLT (y in [-9, 9] mm
//!   every 0.02 mm, as `railkec run` builds it) and the two equivalent
//!   profiles (forbidden/approach transitions 1.0/0.5 mm as in
//!   `scenarios/*.toml`), each part and all together.

use std::hint::black_box;

use contact_kec::planar::table_from_clt;
use contact_kec::{EquivalentProfile, EquivalentProfileOptions, KinematicTable, Side};
use criterion::{Criterion, criterion_group, criterion_main};
use wheel_rail::builtin;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;

/// S1002 on UIC60 1:40 with the default placement (profiles built afresh).
fn s1002_uic60() -> WheelRailPair {
    WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
}

fn bench_clt(c: &mut Criterion) {
    let pair = s1002_uic60();
    let mut g = c.benchmark_group("clt");
    g.sample_size(10);
    g.bench_function("s1002_uic60_481", |b| {
        b.iter(|| ContactLookupTable::build(black_box(&pair), -12e-3, 12e-3, 0.05e-3).unwrap())
    });
    g.bench_function("solve_single", |b| {
        b.iter(|| pair.solve(black_box(3e-3)).unwrap())
    });
    g.finish();

    let wheel = builtin::s1002();
    let mut g = c.benchmark_group("profile");
    g.bench_function("eval_binary_search_1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for i in 0..1000 {
                let y = -0.06 + 0.11 * i as f64 / 1000.0;
                acc += wheel.eval(black_box(y)).d2z;
            }
            acc
        })
    });
    g.bench_function("eval_with_hint_1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            let mut hint = 0;
            for i in 0..1000 {
                let y = -0.06 + 0.11 * i as f64 / 1000.0;
                acc += wheel.eval_with_hint(black_box(y), &mut hint).d2z;
            }
            acc
        })
    });
    g.finish();
}

/// Half range and step of the scenarios' KEC table (cli `KEC_TABLE_*`), m.
const KEC_TABLE_HALF_RANGE: f64 = 9e-3;
const KEC_TABLE_STEP: f64 = 0.02e-3;

fn kec_options() -> EquivalentProfileOptions {
    let mut o = EquivalentProfileOptions::default();
    o.regularization.forbidden_length = 1.0e-3;
    o.regularization.approach_length = 0.5e-3;
    o
}

fn scenario_clt(pair: &WheelRailPair) -> ContactLookupTable {
    ContactLookupTable::build(
        pair,
        -KEC_TABLE_HALF_RANGE,
        KEC_TABLE_HALF_RANGE,
        KEC_TABLE_STEP,
    )
    .unwrap()
}

fn equivalent_profiles(t: &KinematicTable) -> (EquivalentProfile, EquivalentProfile) {
    let o = kec_options();
    (
        EquivalentProfile::build(t, Side::Left, &o).unwrap(),
        EquivalentProfile::build(t, Side::Right, &o).unwrap(),
    )
}

fn bench_model_build(c: &mut Criterion) {
    let pair = s1002_uic60();
    let clt = scenario_clt(&pair);
    let table = table_from_clt(&clt, pair.placement()).unwrap();
    let mut g = c.benchmark_group("model_build");
    g.sample_size(10);
    g.bench_function("profiles_s1002_uic60", |b| {
        b.iter(|| (builtin::s1002(), builtin::uic60()))
    });
    g.bench_function("pair_placement", |b| {
        b.iter(|| {
            WheelRailPair::new(
                black_box(builtin::s1002()),
                builtin::uic60(),
                PlacementParams::default(),
            )
            .unwrap()
        })
    });
    g.bench_function("clt_scenario_901", |b| {
        b.iter(|| scenario_clt(black_box(&pair)))
    });
    g.bench_function("equivalent_profiles", |b| {
        b.iter(|| equivalent_profiles(black_box(&table)))
    });
    g.bench_function("all", |b| {
        b.iter(|| {
            let pair = s1002_uic60();
            let clt = scenario_clt(&pair);
            let table = table_from_clt(&clt, pair.placement()).unwrap();
            equivalent_profiles(&table)
        })
    });
    g.finish();
}

criterion_group!(benches, bench_clt, bench_model_build);
criterion_main!(benches);
