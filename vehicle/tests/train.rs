//! Coupled trains from `[consist]` (scenarios/train_r1000.toml) against
//! independent references: a one-vehicle train is the plain bogie (same
//! counters and summary, bit for bit), and a train standing on a tangent
//! carries its whole weight on its wheels with unloaded couplers and every
//! vehicle in the single bogie's state.

mod common;

use common::run_shipped as run;
use vehicle::scenario::Override;
use wheel_rail::placement::Side;

#[test]
fn one_vehicle_train_is_the_bogie() {
    let end = Override::new("scenario.end_time_s", "0.3");
    let start = Override::new("motion.start_s_m", "80.0");
    let bogie = run("bogie_r1000.toml", &[end.clone(), start.clone()]);
    let train = run(
        "train_r1000.toml",
        &[end, start, Override::new("consist.count", "1")],
    );
    let (a, b) = (&bogie.summary, &train.summary);
    assert_eq!(a.stats.steps, b.stats.steps);
    assert_eq!(a.stats.rhs_evals, b.stats.rhs_evals);
    assert_eq!(a.stats.contact_evals, b.stats.contact_evals);
    for body in &a.bodies {
        let t = b.body(&format!("{}_1", body.name)).expect("renamed body");
        assert_eq!(
            (body.y, body.yaw, body.z),
            (t.y, t.yaw, t.z),
            "{}",
            body.name
        );
    }
    for w in &a.wheels {
        let t = b
            .wheel(&format!("{}_1", w.wheelset), w.side)
            .expect("renamed wheel");
        assert_eq!(w.normal, t.normal);
    }
}

#[test]
fn train_on_a_tangent_carries_its_weight_with_unloaded_couplers() {
    // Three vehicles standing on the 20 m tangent (front frame at 15 m).
    let o = [
        Override::new("consist.count", "3"),
        Override::new("motion.start_s_m", "14.0"),
        Override::new("scenario.end_time_s", "0.4"),
    ];
    let train = run("train_r1000.toml", &o);
    let single = run(
        "bogie_r1000.toml",
        &[
            Override::new("motion.start_s_m", "14.0"),
            Override::new("scenario.end_time_s", "0.4"),
        ],
    );
    let s = &train.summary;
    // Weight: 2 wheelsets of 1109 kg and a 1500 kg frame per vehicle.
    let weight = 3.0 * (2.0 * 1109.0 + 1500.0) * 9.81;
    let carried: f64 = s.wheels.iter().map(|w| w.normal).sum();
    assert!(
        (carried - weight).abs() < 5e-3 * weight,
        "wheels carry {carried} N of {weight} N"
    );
    for k in 1..=3 {
        for side in Side::BOTH {
            let w = s.wheel(&format!("front_wheelset_{k}"), side).unwrap();
            let one = single.summary.wheel("front_wheelset", side).unwrap();
            assert!(
                (w.normal - one.normal).abs() < 1e-3 * one.normal,
                "vehicle {k} {side}: {} vs {} N",
                w.normal,
                one.normal
            );
        }
        let b = s.body(&format!("bogie_frame_{k}")).unwrap();
        assert!(
            b.y.abs() < 1e-5 && b.yaw.abs() < 1e-5,
            "vehicle {k} centred: {b:?}"
        );
    }
    // The couplers' forces (element outputs) stay near zero.
    let ts = &train.series;
    for k in 1..3 {
        let names: Vec<&str> = ts
            .output_names
            .iter()
            .map(|(n, _)| n.as_str())
            .filter(|n| n.starts_with(&format!("coupler_{k}.")))
            .collect();
        assert!(!names.is_empty(), "coupler_{k} has outputs");
        for n in names {
            let v = ts.output(n).unwrap();
            let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if ts.output_names.iter().any(|(m, u)| m == n && u == "N") {
                assert!(max < 1.0, "{n}: {max} N");
            }
        }
    }
}
