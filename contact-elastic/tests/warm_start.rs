//! The warm start from the last accepted state (`rescan_interval > 0`):
//! the engine element stores the search's seeds at accepted states
//! ([`ElasticWheelsetContact::accept_pose`], called by `step_accepted`)
//! and evaluates read-only from them
//! ([`ElasticWheelsetContact::evaluate_from_accepted_in_place`]).
//! Engine-level runs: vehicle/tests/elastic_warm_start.rs.

mod common;

use contact_elastic::{
    ElasticContactSettings, ElasticWheelsetContact, NormalLaw, WheelsetContactForces,
    WheelsetMotion, WheelsetPose3d,
};
use engine::BodyHandle;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

fn contact(rescan_interval: u32) -> ElasticWheelsetContact {
    contact_with(rescan_interval, 0.0, 0.0)
}

/// With local rescans of the conformal stretches: relative curvature below
/// `conformal` (1/m), rail curvature at least `min_rail` (1/m).
fn contact_with(rescan_interval: u32, conformal: f64, min_rail: f64) -> ElasticWheelsetContact {
    let mut s = ElasticContactSettings::preset("elastic-1").unwrap();
    s.normal = NormalLaw::ELASTIC_1;
    s.search.rescan_interval = rescan_interval;
    s.search.conformal_curvature = conformal;
    s.search.conformal_min_rail_curvature = min_rail;
    ElasticWheelsetContact::new("contact", BodyHandle(0), common::geometry(), s).unwrap()
}

/// The march of tests/search.rs: across the whole flange range (-10..10
/// mm) with the yaw oscillating +-8 mrad, 30 um below the rigid contact
/// height, in 5 um steps.
fn march_poses() -> Vec<WheelsetPose3d> {
    let pair = common::pair();
    let n = 4000;
    let mut hint = None;
    (0..=n)
        .map(|i| {
            let y = -0.010 + 0.020 * i as f64 / n as f64;
            let rigid = pair.solve_with_hint(y, hint.as_ref()).unwrap();
            hint = Some(rigid);
            WheelsetPose3d {
                y,
                z: 0.46 + rigid.pose.z - 3e-5,
                roll: rigid.pose.roll,
                yaw: 0.008 * (i as f64 * 0.01).sin(),
            }
        })
        .collect()
}

/// The read-only evaluation is a function of the pose and the accepted
/// state alone: evaluations at other poses in between (an integrator's
/// Newton iterates, Jacobian columns, outputs at interpolated times) do
/// not change it, bit for bit. The same sequence through the updating
/// library call (`evaluate_in_place`, every call seeding the next) does
/// change it: the check can fail.
#[test]
fn evaluations_between_accepted_states_do_not_change_each_other() {
    let rails = RailIrregularitySample::default();
    let motion = WheelsetMotion::rolling(10.0, 0.46);
    let poses = march_poses();
    let (mut changed_by_updating, mut checked) = (0, 0);
    for k in (0..poses.len() - 40).step_by(97) {
        let accepted = poses[k];
        let trial = poses[k + 3];
        let mut c = contact(200);
        c.accept_pose(&accepted, &rails).unwrap();
        let first = *c
            .evaluate_from_accepted_in_place(&trial, &rails, &motion)
            .unwrap();
        for p in &poses[k + 4..k + 40] {
            c.evaluate_from_accepted_in_place(p, &rails, &motion)
                .unwrap();
        }
        let again = *c
            .evaluate_from_accepted_in_place(&trial, &rails, &motion)
            .unwrap();
        assert_eq!(first, again, "at y = {} mm", trial.y * 1e3);
        checked += 1;
        // The updating call from the same accepted state.
        let mut u = contact(200);
        u.accept_pose(&accepted, &rails).unwrap();
        let a = *u.evaluate_in_place(&trial, &rails, &motion).unwrap();
        for p in &poses[k + 4..k + 40] {
            u.evaluate_in_place(p, &rails, &motion).unwrap();
        }
        let b = *u.evaluate_in_place(&trial, &rails, &motion).unwrap();
        assert_eq!(a, first, "first evaluation after the accepted state");
        if a != b {
            changed_by_updating += 1;
        }
    }
    eprintln!("{checked} checks; the updating call changed {changed_by_updating}");
    assert!(checked >= 40);
    assert!(
        changed_by_updating > checked / 2,
        "the updating call changed only {changed_by_updating} of {checked}: the check would not see a write-back"
    );
}

/// Largest normal-force difference between two results, per wheel, N, and
/// whether the zones carrying force differ in number.
fn difference(a: &WheelsetContactForces, b: &WheelsetContactForces) -> (f64, bool) {
    let mut worst = 0.0f64;
    let mut count_differs = false;
    for side in Side::BOTH {
        worst = worst.max((a.side_normal_force(side) - b.side_normal_force(side)).abs());
        worst = worst.max((a.force - b.force).norm());
        count_differs |= a.side_patches(side).count() != b.side_patches(side).count();
    }
    (worst, count_differs)
}

/// Warm start from the accepted state against the cold search along the
/// march across the flange jump, as an integrator uses it: the pose of
/// step `i` is accepted, the trial poses of step `i + 1` (the next pose,
/// and a Newton iterate overshooting it by one more step) are evaluated
/// read-only. Every evaluation is compared with a cold search (the default
/// full scan).
///
/// Bound: resultant and per-wheel normal force within 1 N (of about 1 to
/// 60 kN here) at every evaluation outside the conformal stretches of
/// tests/search.rs (`|y|` 0.15-0.55 mm, 6.1-6.4 mm), where the updating
/// warm start of tests/search.rs already differs from the cold search
/// (its `CONFORMAL_PIN`); inside them the differing evaluations are
/// counted, their largest force difference reported, and both held to the
/// values measured on 2026-12-22 (a regression pin, not a pass mark).
#[test]
fn accepted_warm_start_agrees_with_cold_search_across_the_flange_jump() {
    let m = accepted_march(contact(200));
    assert!(
        m.inside_differ <= INSIDE_PIN.0 && m.inside_worst <= INSIDE_PIN.1,
        "in the conformal stretches {} evaluations differ (pin {}), worst {} N (pin {} N)",
        m.inside_differ,
        INSIDE_PIN.0,
        m.inside_worst,
        INSIDE_PIN.1
    );
    // With the local rescans of the gauge-corner stretch (the vehicles'
    // warm-start settings): no worse anywhere.
    let g = accepted_march(contact_with(200, 1.0, 30.0));
    assert!(
        g.inside_differ <= GAUGE_CORNER_PIN.0 && g.inside_worst <= GAUGE_CORNER_PIN.1,
        "gauge-corner rescans: {} evaluations differ in the conformal stretches (pin {}), worst {} N (pin {} N)",
        g.inside_differ,
        GAUGE_CORNER_PIN.0,
        g.inside_worst,
        GAUGE_CORNER_PIN.1
    );
}

/// What [`accepted_march`] measured.
#[derive(Debug)]
struct AcceptedMarch {
    inside_differ: usize,
    inside_worst: f64,
}

fn accepted_march(mut warm: ElasticWheelsetContact) -> AcceptedMarch {
    let rails = RailIrregularitySample::default();
    let motion = WheelsetMotion::rolling(10.0, 0.46);
    let poses = march_poses();
    let mut cold = contact(0);
    let conformal = |y: f64| {
        [(0.15e-3, 0.55e-3), (6.1e-3, 6.4e-3)]
            .iter()
            .any(|&(lo, hi)| (lo..=hi).contains(&y.abs()))
    };
    let (mut outside_worst, mut inside_worst) = (0.0f64, 0.0f64);
    let (mut inside_differ, mut evaluations) = (0usize, 0usize);
    let mut outside_at = None;
    warm.accept_pose(&poses[0], &rails).unwrap();
    for i in 0..poses.len() - 2 {
        for trial in [poses[i + 1], poses[i + 2]] {
            evaluations += 1;
            let w = *warm
                .evaluate_from_accepted_in_place(&trial, &rails, &motion)
                .unwrap();
            let c = *cold.evaluate_in_place(&trial, &rails, &motion).unwrap();
            let (d, count) = difference(&w, &c);
            if conformal(trial.y) {
                inside_worst = inside_worst.max(d);
                if d > 1.0 || count {
                    inside_differ += 1;
                }
            } else if d > outside_worst {
                outside_worst = d;
                outside_at = Some((trial.y, count));
            }
        }
        warm.accept_pose(&poses[i + 1], &rails).unwrap();
    }
    let wc = warm.counters();
    eprintln!(
        "{evaluations} evaluations: outside the conformal stretches worst {outside_worst:.3e} N (at {outside_at:?}); inside {inside_differ} differ, worst {inside_worst:.1} N\nwarm {wc:?}\ncold {:?}",
        cold.counters()
    );
    // The warm path was taken: most searches tracked.
    assert!(
        wc.search.coarse_scans * 2 < wc.search.searches,
        "{} coarse scans in {} searches",
        wc.search.coarse_scans,
        wc.search.searches
    );
    assert!(
        outside_worst < 1.0,
        "{outside_worst} N apart outside the conformal stretches at {outside_at:?}"
    );
    AcceptedMarch {
        inside_differ,
        inside_worst,
    }
}

/// Regression pin of the conformal-stretch mismatches of
/// [`accepted_warm_start_agrees_with_cold_search_across_the_flange_jump`]:
/// (evaluations differing by more than 1 N or in the number of patches,
/// largest force difference N), measured on 2026-12-22: 109 of 7998
/// evaluations, worst 909.6 N (outside the stretches: at most 2.6e-6 N).
/// The same near-conformal zones the updating warm start of tests/search.rs
/// misses or keeps (its `CONFORMAL_PIN`): there the set of gap minima is
/// ill-conditioned, and the warm start keeps tracking a zone that the cold
/// scan no longer separates (or the reverse) until the next rescan. The
/// shared saddles keep those zones' force small (the zone's effective
/// depth goes to zero as it folds), hence hundreds of N, not kN.
const INSIDE_PIN: (usize, f64) = (109, 910.0);

/// As [`INSIDE_PIN`] with the local rescans of the gauge-corner conformal
/// stretch (`conformal_curvature = 1`, `conformal_min_rail_curvature = 30`),
/// measured on 2026-12-22: 63 of 7998 evaluations, worst 13.1 N (without
/// them 109 and 909.6 N); 2.62 M surface evaluations against 1.91 M
/// without and 13.2 M for the cold search.
const GAUGE_CORNER_PIN: (usize, f64) = (63, 13.2);
