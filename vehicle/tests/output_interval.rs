//! A run does not depend on its output interval: the evaluations for
//! outputs at interpolated times (and the track-joint events that restart
//! from an evaluated state) leave nothing the integrator's next evaluations
//! read (engine `System::evaluate_for_output`: the dependent coordinates
//! start from the prediction off the accepted step, the clusters' `C_qD`
//! factorisations are put back, the KEC creep force reads its Hertz-shape
//! cache without updating it).
//!
//! The case that showed it: the Manchester coach (scenarios/
//! manchester_vehicle1_curve.toml, KEC) over its first track joint (every
//! body crosses s = 40 m within 1.5 s). Before the fix, output intervals
//! 0.01 s and 0.00125 s took 3023 and 3024 steps (3758 and 3801 RHS
//! evaluations) and the 8 s run's car body ended 3e-3 mm apart. 0.00125 s
//! is not a multiple of the 5e-4 s maximum step, so half its outputs fall
//! inside steps (outputs at step ends need no other state than the step's).

mod common;

use vehicle::scenario::Override;

fn run(interval: &str) -> vehicle::RunResult {
    let o = [
        Override::new("scenario.end_time_s", "1.5"),
        Override::new("output.interval_s", interval),
    ];
    common::run_shipped("manchester_vehicle1_curve.toml", &o)
}

#[test]
fn kec_coach_run_does_not_depend_on_the_output_interval() {
    let (a, b) = (run("0.01"), run("0.00125"));
    let (sa, sb) = (&a.summary.stats, &b.summary.stats);
    eprintln!("0.01 s: {sa:?}\n0.00125 s: {sb:?}");
    assert_eq!(
        (sa.steps, sa.rejected_steps, sa.rhs_evals, sa.jacobian_evals),
        (sb.steps, sb.rejected_steps, sb.rhs_evals, sb.jacobian_evals),
        "steps, rejected steps, RHS evaluations, Jacobians at 0.01 s and 0.00125 s"
    );
    let n = a.series.coordinate_names.len();
    let mut common = 0;
    for (i, t) in a.series.t.iter().enumerate() {
        let j = b
            .series
            .t
            .iter()
            .position(|u| (u - t).abs() < 1e-12)
            .unwrap_or_else(|| panic!("output time {t} s missing at 0.00125 s"));
        assert_eq!(a.series.q_row(i), b.series.q_row(j), "q at t = {t} s");
        assert_eq!(
            a.series.qdot[i * n..(i + 1) * n],
            b.series.qdot[j * n..(j + 1) * n],
            "qdot at t = {t} s"
        );
        common += 1;
    }
    assert!(common >= 150, "{common} common output times");
}
