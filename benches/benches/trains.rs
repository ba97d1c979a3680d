//! Long trains: 1, 4 and 16 coupled bogie vehicles (the shipped bogie,
//! repeated by `[consist]` in `scenarios/train_r1000.toml`) on the
//! R = 1000 m curve, KEC contact, 0.25 s simulated per iteration (cost per
//! simulated second = time / 0.25). Model building (tables, initial
//! equilibrium) is outside the timed part.
//!
//! `trains/N_auto` uses the integrator's own choice of linear solver;
//! `trains/N_dense` and `trains/N_sparse` force one, for the crossover.
//!
//! For instruction counts (callgrind), `RAILKEC_TRAIN_RUN=N,SOLVER,T`
//! (SOLVER = auto | dense | sparse, T simulated seconds) makes the binary
//! build and run that one train once, print its state dimension and
//! counters, and exit without criterion:
//!
//! ```text
//! RAILKEC_TRAIN_RUN=16,auto,0.25 valgrind --tool=callgrind target/release/deps/trains-HASH
//! ```

use std::path::Path;

use criterion::Criterion;
use integrators::{LinearSolverChoice, OdeProblem};
use vehicle::scenario::Override;

/// Simulated time per iteration, s.
const SIM_S: f64 = 0.25;

fn scenario(count: usize, end: f64) -> vehicle::scenario::Scenario {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/train_r1000.toml");
    let o = [
        Override::new("consist.count", count.to_string()),
        Override::new("scenario.end_time_s", format!("{end:?}")),
    ];
    vehicle::scenario::read_scenario_with(&file, &o).expect("train scenario")
}

fn build(
    s: &vehicle::scenario::Scenario,
    wr: &std::sync::Arc<vehicle::WheelRail>,
    solver: LinearSolverChoice,
) -> vehicle::VehicleModel {
    let mut m = vehicle::scenario::vehicle_with(s, wr.clone())
        .and_then(|b| b.build())
        .expect("train model");
    m.options.solver_options.linear_solver = solver;
    m
}

fn solver_of(name: &str) -> LinearSolverChoice {
    match name {
        "dense" => LinearSolverChoice::Dense,
        "sparse" => LinearSolverChoice::Sparse,
        _ => LinearSolverChoice::Auto,
    }
}

/// Whether the integrator's `Auto` choice picks the sparse LU for `m`
/// (the rule of `integrators::LinearSolverChoice::Auto`).
fn auto_is_sparse(m: &vehicle::VehicleModel) -> (usize, usize, bool) {
    let n = m.system.dim();
    let nnz = m.system.sparsity().map_or(n * n, |p| p.nnz());
    let min = m.options.solver_options.sparse_min_dim;
    (n, nnz, n >= min && 4 * nnz <= n * n)
}

fn one_run(spec: &str) {
    let parts: Vec<&str> = spec.split(',').collect();
    let count: usize = parts.first().and_then(|s| s.parse().ok()).unwrap_or(1);
    let solver = parts.get(1).copied().unwrap_or("auto");
    let t: f64 = parts.get(2).and_then(|s| s.parse().ok()).unwrap_or(SIM_S);
    let s = scenario(count, t);
    let wr = vehicle::scenario::build::wheel_rail(&s).expect("pair");
    let m = build(&s, &wr, solver_of(solver));
    let (n, nnz, sparse) = auto_is_sparse(&m);
    let r = m.run();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let st = r.summary.stats;
    println!(
        "{count} vehicles, {solver}: state dimension {n}, Jacobian pattern {nnz} of {} ({:.1} %), auto picks {}; {} steps, {} RHS, {} Jacobians, {} LU, {} contact evaluations, {:.3} s wall",
        n * n,
        100.0 * nnz as f64 / (n * n) as f64,
        if sparse { "sparse" } else { "dense" },
        st.steps,
        st.rhs_evals,
        st.jacobian_evals,
        st.lu_factorisations,
        st.contact_evals,
        st.wall_s
    );
}

fn trains(c: &mut Criterion) {
    let mut g = c.benchmark_group("trains");
    g.sample_size(10);
    let runs: [(usize, &[&str]); 5] = [
        (1, &["auto", "dense"]),
        (2, &["dense", "sparse"]),
        (4, &["auto", "dense", "sparse"]),
        (8, &["dense", "sparse"]),
        (16, &["auto", "dense", "sparse"]),
    ];
    for (count, solvers) in runs {
        let s = scenario(count, SIM_S);
        let wr = vehicle::scenario::build::wheel_rail(&s).expect("pair");
        for &solver in solvers {
            let choice = solver_of(solver);
            let probe = build(&s, &wr, choice);
            let (n, nnz, sparse) = auto_is_sparse(&probe);
            eprintln!(
                "trains/{count}_{solver}: n = {n}, pattern {nnz} / {} , auto = {}",
                n * n,
                if sparse { "sparse" } else { "dense" }
            );
            g.bench_function(format!("{count}_{solver}"), |b| {
                b.iter_batched(
                    || build(&s, &wr, choice),
                    |m| {
                        let r = m.run();
                        assert!(r.failure.is_none(), "{count} vehicles: {:?}", r.failure);
                        r.summary.stats.steps
                    },
                    criterion::BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();
}

fn main() {
    if let Ok(spec) = std::env::var("RAILKEC_TRAIN_RUN") {
        one_run(&spec);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    trains(&mut c);
    c.final_summary();
}
