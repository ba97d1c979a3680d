//! A single wheelset driven at 10 m/s into a 100 m curve with elastic-1
//! (the paper's Sect. 7.1 set-up with the elastic contact instead of the
//! KEC): a smoke test that the stiff problem integrates, and (ignored by
//! default, slow) the timing and the steady curving position.

mod common;

use contact_elastic::NormalLaw;
use engine::{
    Gravity, PrescribedCoordinate, RigidBody, SimulationOptions, SolverChoice, SystemBuilder,
    simulate,
};
use integrators::{SolverOptions, Tolerance};
use wheel_rail::builtin;
use wheel_rail::placement::PlacementParams;
use wheel_rail::planar::WheelRailPair;
use wheel_rail::track::{CurveDirection, TrackBuilder};

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn run(t_end: f64) -> (f64, f64, engine::SimulationResult) {
    let straight = std::env::var("ELASTIC_STRAIGHT").is_ok();
    let layout = if straight {
        Layout::Straight
    } else {
        Layout::Curve { tangent: 5.0 }
    };
    let tol = (env_f64("ELASTIC_RTOL", 1e-4), env_f64("ELASTIC_ATOL", 1e-7));
    run_layout(t_end, layout, tol)
}

fn run_on(t_end: f64, straight: bool) -> (f64, f64, engine::SimulationResult) {
    let layout = if straight {
        Layout::Straight
    } else {
        Layout::Curve { tangent: 5.0 }
    };
    run_layout(t_end, layout, (1e-4, 1e-7))
}

/// Track layouts of these runs.
#[derive(Debug, Clone, Copy)]
enum Layout {
    /// 400 m tangent, the wheelset starting at y = 2 mm.
    Straight,
    /// `tangent` m, a 10 m transition and a 400 m left curve R = 100 m, the
    /// wheelset starting centred.
    Curve { tangent: f64 },
}

/// The run with `(rtol, atol)`; a failed integration panics.
fn run_layout(
    t_end: f64,
    layout: Layout,
    (rtol, atol): (f64, f64),
) -> (f64, f64, engine::SimulationResult) {
    let track = match layout {
        Layout::Straight => TrackBuilder::new().tangent(400.0).build().unwrap(),
        Layout::Curve { tangent } => TrackBuilder::new()
            .tangent(tangent)
            .transition(10.0, 100.0, CurveDirection::Left, 0.0)
            .curve(400.0, 100.0, CurveDirection::Left, 0.0)
            .build()
            .unwrap(),
    };
    let straight = matches!(layout, Layout::Straight);
    let y0 = if straight { 0.002 } else { 0.0 };
    let rigid = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
    .solve(0.0)
    .unwrap();
    let law = match std::env::var("ELASTIC_LAW").as_deref() {
        Ok("2") => NormalLaw::ELASTIC_2,
        _ => NormalLaw::ELASTIC_1,
    };
    let mut b = SystemBuilder::new(track);
    let v = 10.0;
    let z0 = 0.46 + rigid.pose.z - law.static_penetration(1109.0 * 9.81 / 2.0);
    let ws = b.add_body(
        RigidBody::new("wheelset", 1109.0, [605.9, 61.6, 605.9]),
        [0.0, y0, z0, 0.0, 0.0, 0.0],
        [v, 0.0, 0.0, 0.0, v / 0.46, 0.0],
    );
    b.add_force(Gravity::standard(vec![ws]));
    let mut settings = contact_elastic::ElasticContactSettings::preset("elastic-1").unwrap();
    settings.normal = law;
    settings.merge_connected = std::env::var("ELASTIC_MERGE").is_ok();
    settings.creep.enabled = std::env::var("ELASTIC_NOCREEP").is_err();
    if std::env::var("ELASTIC_WARM").is_ok() {
        settings.search.rescan_interval = 200;
    }
    let mut c = contact_elastic::ElasticWheelsetContact::new(
        "contact",
        engine::BodyHandle(0),
        common::geometry(),
        settings,
    )
    .unwrap();
    c.reset_counters();
    b.add_force(c);
    b.add_constraint(PrescribedCoordinate::driving(ws, 0.0, v));
    let sys = b.build().unwrap();
    let opts = SimulationOptions {
        solver: SolverChoice::Ndf,
        solver_options: SolverOptions {
            rtol,
            atol: Tolerance::Scalar(atol),
            max_step: 5e-4,
            ..SolverOptions::default()
        },
        t0: 0.0,
        t_end,
        output_interval: env_f64("ELASTIC_OUTPUT_INTERVAL", 0.01),
    };
    let res = simulate(sys, &opts).unwrap();
    let ts = &res.series;
    let nq = ts.coordinate_names.len();
    let last = &ts.q[(ts.len() - 1) * nq..];
    (last[1], last[5], res)
}

/// Regression (creepages at the mid-point of the overlap launched the
/// wheelset at t = 1.13 s): on straight track from y = 2 mm the free
/// wheelset's kinematic oscillation stays between the flanges for 2 s.
#[test]
fn straight_track_kinematic_oscillation_stays_on_the_rails() {
    let (y, yaw, res) = run_on(2.0, true);
    let ts = &res.series;
    let nq = ts.coordinate_names.len();
    for k in 0..ts.len() {
        let q = &ts.q[k * nq..k * nq + 6];
        assert!(
            q[1].abs() < 0.009 && (q[2] - 0.46).abs() < 2e-3,
            "t = {}: y = {} z = {}",
            ts.t[k],
            q[1],
            q[2]
        );
    }
    eprintln!(
        "t = 2 s: y = {:.3} mm, yaw = {:.3} mrad, wall {:.2} s",
        y * 1e3,
        yaw * 1e3,
        res.wall_time
    );
}

#[test]
fn wheelset_integrates_into_the_curve() {
    let (y, yaw, res) = run(0.3);
    eprintln!(
        "t = 0.3 s: y = {:.3} mm, yaw = {:.3} mrad, wall {:.2} s, {:?}",
        y * 1e3,
        yaw * 1e3,
        res.wall_time,
        res.integrator_stats
    );
    assert!(y.is_finite() && y.abs() < 0.02);
}

/// The R = 100 m case of scenarios/wheelset_r100.toml with elastic-1, on a
/// 5 m tangent instead of 20 m (the curve starts at 1.5 s; ignored: about
/// 6 s wall for 8 s). With the default full scan at every search the run
/// is deterministic (the same for output intervals 0.01 and 0.002 s) and
/// does not settle: it bounces on the outer flange root (y -5.5 to -6.3 mm
/// until 4.25 s) while the yaw drifts outward (-11.4 mrad at 2 s, -46 mrad
/// at 4 s), and the flange climbs between 5.25 and 5.5 s (y -3.3 -> -31.5
/// mm; measured 2026-12-18 with `ELASTIC_T_END=8`), because the real
/// profiles give no yaw balance where the lateral forces balance (tests/kec_pose.rs,
/// docs/assumptions.md). The KEC settles at y = -5.52 mm on its equivalent
/// profile. `elastic_r100_run_drifts_outward_and_climbs` asserts this
/// behaviour in CI on the scenario's own layout. Environment switches: `ELASTIC_LAW=2`, `ELASTIC_STRAIGHT=1`
/// (straight track from y = 2 mm), `ELASTIC_NOCREEP=1` (normal forces only),
/// `ELASTIC_MERGE=1` (merge connected zones), `ELASTIC_WARM=1` (warm-started
/// search, history-dependent), `ELASTIC_OUTPUT_INTERVAL`, `ELASTIC_RTOL`,
/// `ELASTIC_ATOL`, `ELASTIC_T_END` (s), `ELASTIC_DUMP=1` (outputs around
/// t = 1 s).
#[test]
#[ignore = "slow: run for the timing and the curving behaviour"]
fn wheelset_r100_steady_state_and_timing() {
    let (y, yaw, res) = run(env_f64("ELASTIC_T_END", 6.0));
    let ts = &res.series;
    let nq = ts.coordinate_names.len();
    let no = ts.output_names.len();
    if std::env::var("ELASTIC_DUMP").is_ok() {
        for k in 95..125.min(ts.len()) {
            let o = &ts.outputs[k * no..(k + 1) * no];
            let q = &ts.q[k * nq..k * nq + 6];
            eprintln!(
                "t={:.3} y={:.3}mm z={:.6} roll={:.5} yaw={:.5} out={:?}",
                ts.t[k],
                q[1] * 1e3,
                q[2],
                q[3],
                q[5],
                o.iter()
                    .map(|v| (v * 1e6).round() / 1e6)
                    .collect::<Vec<_>>()
            );
        }
    }
    // Outer (right) wheel Y/Q over each 0.25 s window, against Nadal's
    // limit (tan g - mu) / (1 + mu tan g) = 1.34 for g = 70 deg, mu = 0.3.
    let iyq = ts
        .output_names
        .iter()
        .position(|n| n.0.ends_with("right.y_over_q"));
    let max_yq = |k0: usize| -> f64 {
        iyq.map_or(f64::NAN, |i| {
            (k0..(k0 + 25).min(ts.len()))
                .map(|k| ts.outputs[k * no + i])
                .filter(|v| v.is_finite())
                .fold(f64::NEG_INFINITY, f64::max)
        })
    };
    for k in (0..ts.len()).step_by(25) {
        eprint!("max right Y/Q {:.2} | ", max_yq(k));
        let q = &ts.q[k * nq..k * nq + 6];
        let qd = &ts.qdot[k * nq..k * nq + 6];
        eprintln!(
            "t = {:.2}: s = {:.2} y = {:.3} mm yaw = {:.3} mrad pitch rate {:.3} (V/r0 {:.3})",
            ts.t[k],
            q[0],
            q[1] * 1e3,
            q[5] * 1e3,
            qd[4],
            10.0 / 0.46
        );
    }
    eprintln!(
        "end: y = {:.3} mm, yaw = {:.3} mrad, wall {:.2} s, {:?}",
        y * 1e3,
        yaw * 1e3,
        res.wall_time,
        res.integrator_stats
    );
    if let Some(sys) = &res.system {
        let n = sys.num_coordinates();
        eprintln!("{n} coordinates; engine {:?}", res.engine_stats);
    }
}

/// Least-squares slope of `v` against `t` over `t0 <= t <= t1`.
fn slope(t: &[f64], v: &[f64], t0: f64, t1: f64) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(v)
        .filter(|(ti, _)| **ti >= t0 && **ti <= t1)
        .map(|(a, b)| (*a, *b))
        .collect();
    assert!(pts.len() > 10, "{} samples in {t0}..{t1} s", pts.len());
    let n = pts.len() as f64;
    let (mt, mv) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    sxy / sxx
}

/// The elastic R = 100 m behaviour that README.md and docs/assumptions.md
/// state, on the layout and integrator tolerances of
/// scenarios/wheelset_r100.toml (20 m tangent, 10 m transition, R = 100 m
/// left, 10 m/s; NDF rtol 1e-3, atol 1e-6; the curve starts at t = 3 s):
/// on the outer flange root the wheelset's yaw relative to the track drifts
/// outward (negative) at about 16 mrad/s, the yaw rate at which the yaw
/// moment balances (tests/steady_curving.rs computes it); and the flange
/// climbs (between 6.4 and 9.5 s in the runs seen), after the yaw has passed -55 mrad (no steady
/// balance exists beyond -55 mrad, docs/assumptions.md): |y| beyond 15 mm,
/// far past the 6.3 mm flank contact, the wheel on its flange top. Whether
/// that first climb goes on past 25 mm (the scenario's derailment limit) or
/// the wheelset falls back and wanders before a later one is chaotic: on
/// 2026-12-22 a round-off-level change of the profile curvature formula
/// (powf(1.5) -> s sqrt(s)) turned a 25 mm crossing at 6.95 s into a
/// fall-back from -20.2 mm at 7.0 s and a derailment at 12.3 s, with the
/// drift and the pins above unchanged to their printed digits; so the test
/// asserts the climb, not its outcome.
#[test]
fn elastic_r100_run_drifts_outward_and_climbs() {
    let (_, _, res) = run_layout(10.0, Layout::Curve { tangent: 20.0 }, (1e-3, 1e-6));
    let ts = &res.series;
    let nq = ts.coordinate_names.len();
    let y: Vec<f64> = (0..ts.len()).map(|k| ts.q[k * nq + 1]).collect();
    let yaw: Vec<f64> = (0..ts.len()).map(|k| ts.q[k * nq + 5]).collect();
    for k in (0..ts.len()).step_by(25) {
        eprintln!(
            "t = {:.2} s: y = {:.3} mm, yaw = {:.3} mrad",
            ts.t[k],
            y[k] * 1e3,
            yaw[k] * 1e3
        );
    }
    // The drift on the root (the curve starts at 3 s): about -16 mrad/s
    // (docs/assumptions.md: -16 to -18 mrad/s; measured -17.4 on 2026-12-18),
    // with y on the outer flange root meanwhile.
    let rate = slope(&ts.t, &yaw, 3.5, 5.5);
    let on_root =
        ts.t.iter()
            .zip(&y)
            .filter(|(t, _)| **t >= 3.5 && **t <= 5.5)
            .all(|(_, y)| (-6.5e-3..=-5.5e-3).contains(y));
    // Where the yaw passes -15 mrad: the local drift (+-0.25 s) and mean y
    // against the pins that steady_curving.rs compares with the balance.
    let k15 = yaw
        .iter()
        .position(|v| *v < -15e-3)
        .expect("yaw reaches -15 mrad");
    let t15 = ts.t[k15];
    let rate15 = slope(&ts.t, &yaw, t15 - 0.25, t15 + 0.25);
    let window: Vec<f64> =
        ts.t.iter()
            .zip(&y)
            .filter(|(t, _)| (**t - t15).abs() <= 0.25)
            .map(|(_, y)| *y)
            .collect();
    let y15 = window.iter().sum::<f64>() / window.len() as f64;
    let climb =
        ts.t.iter()
            .zip(&y)
            .find(|(_, y)| y.abs() > 0.015)
            .map(|(t, _)| *t);
    let min_yaw =
        ts.t.iter()
            .zip(&yaw)
            .filter(|(t, _)| climb.is_none_or(|c| **t < c))
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
    eprintln!(
        "yaw drift {:.2} mrad/s over 3.5-5.5 s; at yaw -15 mrad (t = {t15} s) {:.2} mrad/s, y {:.4} mm; \
         |y| > 15 mm at {climb:?} s after yaw down to {:.1} mrad; wall {:.2} s",
        rate * 1e3,
        rate15 * 1e3,
        y15 * 1e3,
        min_yaw * 1e3,
        res.wall_time
    );
    assert!(
        (-19e-3..=-13e-3).contains(&rate),
        "yaw drift {:.2} mrad/s over 3.5-5.5 s, not about -16",
        rate * 1e3
    );
    assert!(
        on_root,
        "y leaves the flange root (-6.5..-5.5 mm) in 3.5-5.5 s"
    );
    let (tol_rate, tol_y) = common::R100_ELASTIC_PIN_TOL;
    assert!(
        (rate15 - common::R100_ELASTIC_DRIFT_AT_15_MRAD).abs() < tol_rate
            && (y15 - common::R100_ELASTIC_Y_AT_15_MRAD).abs() < tol_y,
        "at yaw -15 mrad: drift {:.2} mrad/s, y {:.4} mm (pins {:.2}, {:.4})",
        rate15 * 1e3,
        y15 * 1e3,
        common::R100_ELASTIC_DRIFT_AT_15_MRAD * 1e3,
        common::R100_ELASTIC_Y_AT_15_MRAD * 1e3
    );
    // The climb (|y| > 15 mm). Its time is not a property of the model but
    // of round-off: runs that agree on the drift and the pins above to their
    // printed digits climbed at 7.04 s (2026-12-18), 6.91 s and 6.47 s (two
    // round-off-level changes of 2026-12-22), 9.50 s (full contact scan),
    // 8.09 s (rtol 1e-5) and 7.42 s (the NDF's stability-aware order choice,
    // 2026-12-22). So the test asserts the sequence: the yaw first passes
    // -55 mrad (below), then the flange climbs, within 10 s.
    let climb = climb.expect("the flange climbs (|y| > 15 mm) by 10 s");
    let t55 = ts.t[yaw
        .iter()
        .position(|v| *v < -55e-3)
        .expect("yaw reaches -55 mrad")];
    assert!(
        climb > t55,
        "|y| > 15 mm at {climb} s, before the yaw passed -55 mrad (at {t55} s)"
    );
    assert!(
        min_yaw < -55e-3,
        "the yaw before the climb reached only {:.1} mrad",
        min_yaw * 1e3
    );
}
