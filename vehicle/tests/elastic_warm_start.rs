//! The elastic contact's warm start from the last accepted step
//! (`[contact] rescan_interval > 0`, the default 200; contact-elastic
//! `step_accepted`) on the
//! bogie of scenarios/bogie_r1000.toml with elastic-1, started on the curve
//! so that it runs into flange-root contact: (a) the run does not depend
//! on the output interval (the output evaluations at interpolated times
//! change nothing the next step reads), (b) it agrees with the default
//! full scan at every evaluation.

mod common;

use vehicle::scenario::{Override, read_scenario_with};

/// Runs the shipped scenario `name` with elastic-1 and the overrides `o`
/// (after the method), asserting that it completes.
fn run_scenario(name: &str, o: &[Override]) -> vehicle::RunResult {
    let mut all = vec![Override::new("contact.method", "\"elastic-1\"")];
    all.extend_from_slice(o);
    common::run_shipped(name, &all)
}

/// The bogie, started on the curve, 1 s.
fn run(o: &[Override]) -> vehicle::RunResult {
    let mut all = vec![
        Override::new("motion.start_s_m", "28.0"),
        Override::new("scenario.end_time_s", "1.0"),
    ];
    all.extend_from_slice(o);
    run_scenario("bogie_r1000.toml", &all)
}

fn warm() -> Override {
    Override::new("contact.rescan_interval", "200")
}

/// The full coarse scan at every evaluation (history-free by construction).
fn cold() -> Override {
    Override::new("contact.rescan_interval", "0")
}

/// The vehicles' default is the warm start with the gauge-corner rescans.
#[test]
fn the_vehicle_default_is_the_warm_start() {
    assert_eq!(vehicle::ELASTIC_RESCAN_INTERVAL, 200);
    let file = common::scenarios().join("bogie_r1000.toml");
    let s = read_scenario_with(&file, &[]).expect("scenario");
    assert_eq!(s.contact.elastic_rescan_interval, 200);
    let vehicle::ContactModel::Elastic(e) = vehicle::ContactModel::elastic_1() else {
        panic!("elastic-1 is elastic")
    };
    assert_eq!(e.search.rescan_interval, 200);
    assert_eq!(e.search.conformal_curvature, 1.0);
    assert_eq!(e.search.conformal_min_rail_curvature, 30.0);
    let cold = e.with_rescan_interval(0);
    assert_eq!(cold.search, contact_elastic::SearchSettings::default());
}

/// The rows of `b` at the output times of `a` (every time of `a` is one of
/// `b`'s), coordinates and velocities.
fn common_rows(a: &vehicle::RunResult, b: &vehicle::RunResult) -> Vec<(usize, usize)> {
    a.series
        .t
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let j = b
                .series
                .t
                .iter()
                .position(|u| (u - t).abs() < 1e-12)
                .unwrap_or_else(|| panic!("output time {t} s missing"));
            (i, j)
        })
        .collect()
}

/// (a) History independence: the warm-started run at output intervals
/// 0.01 s and 0.005 s takes the same steps (count, RHS evaluations,
/// Jacobians) and has bit-identical coordinates and velocities at the
/// common output times. Before the accepted-step hook the warm start
/// continued from the last evaluation, output evaluations included, and
/// the R = 100 m wheelset changed with the output interval.
#[test]
fn warm_started_run_does_not_depend_on_the_output_interval() {
    let a = run(&[warm(), Override::new("output.interval_s", "0.01")]);
    let b = run(&[warm(), Override::new("output.interval_s", "0.005")]);
    let (sa, sb) = (&a.summary.stats, &b.summary.stats);
    eprintln!("0.01 s: {sa:?}\n0.005 s: {sb:?}");
    assert_eq!(
        (sa.steps, sa.rejected_steps, sa.rhs_evals, sa.jacobian_evals),
        (sb.steps, sb.rejected_steps, sb.rhs_evals, sb.jacobian_evals)
    );
    let rows = common_rows(&a, &b);
    assert!(rows.len() >= 100);
    for (i, j) in rows {
        assert_eq!(
            a.series.q_row(i),
            b.series.q_row(j),
            "q at t = {}",
            a.series.t[i]
        );
        let n = a.series.coordinate_names.len();
        assert_eq!(
            a.series.qdot[i * n..(i + 1) * n],
            b.series.qdot[j * n..(j + 1) * n],
            "qdot at t = {}",
            a.series.t[i]
        );
    }
}

/// (b) Warm start against the default full scan at every evaluation: the
/// same run's wheelset and frame coordinates agree at every output time
/// within 0.01 mm (y, z) and 0.01 mrad (roll, yaw), the bound asked of the
/// bogie's stationary values (issue 14). Measured on 2026-12-22: at most
/// 3.7e-7 m and 2.8e-7 rad apart, with 2015 against 2012 steps: the zones
/// are the same, the Newton iterations start from other points and
/// converge within the search tolerance, and the integrator's step
/// sequence then drifts apart within its own error control. A missed or
/// spurious flange-root zone (a few um deep carries kN) would move a
/// wheelset by tenths of a millimetre.
#[test]
fn warm_started_run_agrees_with_the_full_scan() {
    let cold = run(&[cold()]);
    let warm = run(&[warm()]);
    let (sc, sw) = (&cold.summary.stats, &warm.summary.stats);
    eprintln!("cold: {sc:?}\nwarm: {sw:?}");
    let n = cold.series.coordinate_names.len();
    let (mut worst_len, mut worst_ang) = (0.0f64, 0.0f64);
    for (i, j) in common_rows(&cold, &warm) {
        let (a, b) = (cold.series.q_row(i), warm.series.q_row(j));
        for k in 0..n.min(18) {
            let d = (a[k] - b[k]).abs();
            match k % 6 {
                1 | 2 => worst_len = worst_len.max(d),
                3 | 5 => worst_ang = worst_ang.max(d),
                _ => {}
            }
        }
    }
    eprintln!("worst difference: {worst_len:e} m, {worst_ang:e} rad");
    assert!(worst_len < 1e-5, "{worst_len:e} m apart (bound 0.01 mm)");
    assert!(
        worst_ang < 1e-5,
        "{worst_ang:e} rad apart (bound 0.01 mrad)"
    );
    // The warm path was taken: far fewer Newton iterations per step.
    assert!(
        (sw.contact_evals as f64) < 0.8 * sc.contact_evals as f64,
        "warm {} vs cold {} contact Newton iterations",
        sw.contact_evals,
        sc.contact_evals
    );
}

/// (a) on the case that showed the history dependence (docs/assumptions.md,
/// R = 100 m item 3b: before the accepted-step hook the warm-started run
/// changed with the output interval): the R = 100 m wheelset with
/// elastic-1 and the warm start, 3.5 s (onto the flange root, where warm
/// and cold searches disagree most), at output intervals 0.01 s and
/// 0.002 s: same steps, bit-identical states at the common output times.
#[test]
fn warm_started_r100_run_does_not_depend_on_the_output_interval() {
    let go = |interval: &str| {
        let o = [
            Override::new("scenario.end_time_s", "3.5"),
            Override::new("output.interval_s", interval),
            warm(),
        ];
        run_scenario("wheelset_r100.toml", &o)
    };
    let (a, b) = (go("0.01"), go("0.002"));
    let (sa, sb) = (&a.summary.stats, &b.summary.stats);
    eprintln!("0.01 s: {sa:?}\n0.002 s: {sb:?}");
    assert_eq!(
        (sa.steps, sa.rejected_steps, sa.rhs_evals, sa.jacobian_evals),
        (sb.steps, sb.rejected_steps, sb.rhs_evals, sb.jacobian_evals)
    );
    for (i, j) in common_rows(&a, &b) {
        assert_eq!(
            a.series.q_row(i),
            b.series.q_row(j),
            "q at t = {}",
            a.series.t[i]
        );
    }
}

/// Peak right-wheel vertical force (N) from 2 s on and the largest
/// wheelset rise (m) of an R = 100 m elastic-1 run to 4.5 s.
fn r100_peaks(o: Override) -> (f64, f64) {
    let r = run_scenario(
        "wheelset_r100.toml",
        &[
            Override::new("scenario.end_time_s", "4.5"),
            Override::new("output.interval_s", "0.001"),
            o,
        ],
    );
    let ts = &r.series;
    let q = ts.output("wheelset.contact.right.q").expect("right q");
    let z0 = r.bodies[0].nominal_z;
    let jz = ts
        .coordinate_names
        .iter()
        .position(|(c, _)| c == "wheelset.z")
        .expect("z");
    let nq = ts.coordinate_names.len();
    let (mut q_max, mut z_max) = (0.0f64, f64::NEG_INFINITY);
    for i in (0..ts.len()).filter(|&i| ts.t[i] >= 2.0) {
        q_max = q_max.max(q[i]);
        z_max = z_max.max(ts.q[i * nq + jz] - z0);
    }
    (q_max, z_max)
}

/// The warm start on the conformal flange root: the R = 100 m wheelset's
/// right wheel runs on the S1002 R13 root against the UIC60 R13 gauge
/// corner, where new zones are born between scans. Without the local
/// rescans of that stretch the warm start missed them, and from 3.3 s the
/// wheel hit the rail every 25 ms with up to 118.7 kN and the wheelset
/// rose 3.26 mm (the full scan: 11.9 kN, 0.258 mm; measured 2026-12-22).
/// With them (the vehicles' warm-start settings, 30 1/m rail curvature)
/// 11.8 kN and 0.257 mm. Asserted: peak force and rise within 25 % of
/// the full scan's, which the 10x impacts fail.
#[test]
fn warm_started_r100_run_has_no_root_impacts() {
    let (qc, zc) = r100_peaks(cold());
    let (qw, zw) = r100_peaks(warm());
    eprintln!("peak right Q: cold {qc:.1} N, warm {qw:.1} N; rise: cold {zc:e} m, warm {zw:e} m");
    assert!(
        (qw - qc).abs() < 0.25 * qc,
        "peak right Q {qw} N against {qc} N"
    );
    assert!(
        (zw - zc).abs() < 0.25 * zc.abs(),
        "rise {zw} m against {zc} m"
    );
}
