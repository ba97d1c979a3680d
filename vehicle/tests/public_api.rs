//! A small vehicle built through the public API only (a bogie: frame and
//! two wheelsets on primary bushings), with the identities the layer must
//! keep, and the errors a user gets for bad input.

use std::sync::Arc;

use engine::{Bushing, BushingEnd, ElementFrame};
use nalgebra::Vector3;
use vehicle::{
    Body, ContactModel, SimulationSettings, VehicleBuilder, VehicleError, WheelRail, Wheelset,
};
use wheel_rail::placement::Side;
use wheel_rail::track::{Track, TrackBuilder};

const WS_MASS: f64 = 1109.0;
const FRAME_MASS: f64 = 1500.0;

fn tangent() -> Track {
    TrackBuilder::new().tangent(100.0).build().unwrap()
}

fn bogie(wr: Arc<WheelRail>, contact: ContactModel, end: f64) -> VehicleBuilder {
    let mut v = VehicleBuilder::new("bogie", tangent(), wr, 10.0)
        .contact(contact)
        .start_at(5.0)
        .end_time(end);
    let frame = v.add_body(Body::new(
        "frame",
        FRAME_MASS,
        [1200.0, 2400.0, 1500.0],
        0.6,
    ));
    for (name, x) in [("front", 1.25), ("rear", -1.25)] {
        let ws = v.add_wheelset(Wheelset::new(name, WS_MASS, [605.9, 61.6, 605.9]).at(x));
        for side in [1.0, -1.0] {
            v.add_force(Bushing::new(
                format!("{name}_primary_{side}"),
                frame,
                Vector3::new(x, side, -0.14),
                BushingEnd::Body(ws, Vector3::new(0.0, side, 0.0)),
                ElementFrame::Body(frame),
                2.0e6,
                1.8e6,
                6e4,
                5e4,
            ));
        }
    }
    v
}

/// On tangent track a centred bogie stays centred, and the vertical wheel
/// forces carry the weight of all three bodies (normal forces at the
/// S1002/UIC60 contact angles of a few degrees: cos > 0.995).
#[test]
fn bogie_on_tangent_carries_its_weight_and_stays_centred() {
    let wr = WheelRail::s1002_uic60().unwrap();
    for contact in [ContactModel::kec(), ContactModel::elastic_1()] {
        let run = bogie(wr.clone(), contact, 0.5).build().unwrap().run();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        let s = &run.summary;
        let weight = (FRAME_MASS + 2.0 * WS_MASS) * 9.81;
        let normal: f64 = s.wheels.iter().map(|w| w.normal).sum();
        assert!(
            (normal / weight - 1.0).abs() < 5e-3,
            "{}: sum of normal forces {normal:.1} N against the weight {weight:.1} N",
            s.contact
        );
        for b in &s.bodies {
            assert!(
                b.y.abs() < 1e-6,
                "{}: {} drifted to y = {} m",
                s.contact,
                b.name,
                b.y
            );
        }
        let l = s.wheel("front", Side::Left).unwrap();
        let r = s.wheel("front", Side::Right).unwrap();
        assert!(
            (l.normal - r.normal).abs() < 1e-3 * l.normal,
            "{}: left/right loads {} / {} N",
            s.contact,
            l.normal,
            r.normal
        );
    }
}

/// Wheelsets with the same pair and KEC settings share one set of tables.
#[test]
fn wheelsets_share_one_kec_geometry() {
    let wr = WheelRail::s1002_uic60().unwrap();
    let m = bogie(wr.clone(), ContactModel::kec(), 0.1).build().unwrap();
    let (a, b) = (
        m.wheelsets[0].kec.as_ref().unwrap(),
        m.wheelsets[1].kec.as_ref().unwrap(),
    );
    assert!(Arc::ptr_eq(a, b));
    // A second vehicle on the same pair reuses the pair's tables (the same
    // profiles, not rebuilt) in a wheelset of its own, so that each run
    // counts only its own contact evaluations.
    let m2 = bogie(wr.clone(), ContactModel::kec(), 0.1).build().unwrap();
    let c = m2.wheelsets[0].kec.as_ref().unwrap();
    assert!(!Arc::ptr_eq(a, c));
    let tables = wr.kec_geometry(&vehicle::KecSettings::default()).unwrap();
    assert_eq!(format!("{:?}", c.left()), format!("{:?}", tables.left()));
    let first = m.run().summary.stats.contact_evals;
    let second = m2.run().summary.stats.contact_evals;
    assert!(first > 0);
    assert_eq!(first, second, "the same run counts the same evaluations");
}

#[test]
fn bad_input_names_the_field() {
    let wr = WheelRail::s1002_uic60().unwrap();
    let msg = |v: VehicleBuilder| match v.build() {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    let mut v = bogie(wr.clone(), ContactModel::kec(), 0.1);
    v.add_body(Body::new("extra", -1.0, [1.0, 1.0, 1.0], 1.0));
    assert!(msg(v).contains("body \"extra\": mass"));
    let mut v = bogie(wr.clone(), ContactModel::kec(), 0.1);
    v.add_body(Body::new("extra", 1.0, [1.0, 1.0, 0.0], 1.0));
    assert!(msg(v).contains("body \"extra\": inertia[2]"));
    // Gravity must be >= 0 (the value named as given).
    let m = msg(bogie(wr.clone(), ContactModel::kec(), 0.1).gravity(-0.5));
    assert!(m.contains("gravity") && m.contains("-0.5"), "{m}");
    let mut v = bogie(wr.clone(), ContactModel::kec(), 0.1);
    v.add_body(Body::new("frame", 1.0, [1.0, 1.0, 1.0], 1.0));
    assert!(msg(v).contains("used twice"));
    let v = VehicleBuilder::new("empty", tangent(), wr.clone(), 10.0).end_time(1.0);
    assert!(msg(v).contains("no wheelset"));
    let v = bogie(wr.clone(), ContactModel::kec(), 20.0);
    assert!(
        msg(v).contains("track length"),
        "{}",
        msg(bogie(wr.clone(), ContactModel::kec(), 20.0))
    );
    let v = bogie(wr.clone(), ContactModel::kec(), 0.1).simulation(SimulationSettings {
        rtol: f64::NAN,
        end_time: 0.1,
        ..SimulationSettings::default()
    });
    assert!(msg(v).contains("simulation.rtol"));
    let v = VehicleBuilder::new("no end", tangent(), wr, 10.0);
    assert!(matches!(v.build(), Err(VehicleError::InvalidField { .. })));
}
