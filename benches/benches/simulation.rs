//! Whole simulations of the paper's case studies (Table 5): the single
//! wheelset for 1 s and the bogie for the 8 s of Table 5, KEC and elastic-1,
//! built from the shipped scenario files. Model building (CLT, equivalent
//! profiles) is outside the timed part.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use vehicle::scenario::Override;

fn scenario(name: &str, contact: &str, end: f64) -> vehicle::scenario::Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let o = [
        Override::new("contact.method", format!("\"{contact}\"")),
        Override::new("scenario.end_time_s", format!("{end:?}")),
    ];
    vehicle::scenario::read_scenario_with(&dir.join(name), &o).expect("scenario")
}

fn build(s: &vehicle::scenario::Scenario) -> Result<vehicle::VehicleModel, vehicle::VehicleError> {
    vehicle::scenario::vehicle(s)?.build()
}

fn bench(c: &mut Criterion, id: &str, name: &str, contact: &str, end: f64, samples: usize) {
    let s = scenario(name, contact, end);
    // Skip (with a note) a model this build cannot make, instead of failing the whole run.
    if let Err(e) = build(&s) {
        eprintln!("{id}: skipped: {e}");
        return;
    }
    let mut g = c.benchmark_group("simulation");
    g.sample_size(samples);
    g.bench_function(id, |b| {
        b.iter_batched(
            || build(&s).expect("model"),
            |m| {
                let r = engine::simulate(m.system, &m.options);
                assert!(r.is_ok(), "{id}: simulation failed");
                r
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn simulation(c: &mut Criterion) {
    bench(
        c,
        "wheelset_r100_1s_kec",
        "wheelset_r100.toml",
        "kec",
        1.0,
        10,
    );
    bench(c, "bogie_r1000_8s_kec", "bogie_r1000.toml", "kec", 8.0, 10);
    bench(
        c,
        "bogie_r1000_8s_elastic-1",
        "bogie_r1000.toml",
        "elastic-1",
        8.0,
        10,
    );
}

criterion_group!(benches, simulation);
criterion_main!(benches);
