//! A passenger coach built in Rust only: a car body on two two-axle bogies
//! with four KEC wheelsets (the Manchester benchmark's Vehicle 1 masses,
//! inertias and geometry as public secondary sources transcribe them, see
//! `../shared/notes/manchester-vehicle1.md` and docs/assumptions.md), on a
//! tangent, a clothoid transition and an R = 1200 m curve with 100 mm cant,
//! at 40 m/s. Prints a short per-wheelset summary.
//!
//! `cargo run --release -p vehicle --example coach [END_TIME_S]` (default 3 s).
//!
//! The suspension here is the engine's `Bushing` (one axial and one shear
//! stiffness): the primary's longitudinal stiffness (31.4 MN/m in the
//! benchmark) is taken equal to its lateral one, and there are no yaw
//! dampers or bump stops. Each spring carries its share of the static load
//! as a preload, so the bodies start at their design heights.

use engine::{Bushing, BushingEnd, ElementFrame};
use nalgebra::Vector3;
use vehicle::{Body, ContactModel, VehicleBuilder, WheelRail, Wheelset};
use wheel_rail::placement::Side;
use wheel_rail::track::{CurveDirection, TrackBuilder, superelevation_angle};

const G: f64 = 9.81;
const CAR_MASS: f64 = 32_000.0;
const FRAME_MASS: f64 = 2_615.0;
const WHEELSET_MASS: f64 = 1_813.0;
/// Half the distance of the bogie centres and half the wheelbase, m.
const BOGIE_X: f64 = 9.5;
const AXLE_X: f64 = 1.28;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let end_time: f64 = match std::env::args().nth(1) {
        Some(a) => a
            .parse()
            .map_err(|_| format!("END_TIME_S: found \"{a}\", expected seconds"))?,
        None => 3.0,
    };
    let cant = superelevation_angle(0.100, 1.5);
    let track = TrackBuilder::new()
        .tangent(20.0)
        .transition(50.0, 1200.0, CurveDirection::Left, cant)
        .curve(300.0, 1200.0, CurveDirection::Left, cant)
        .build()?;
    let mut v = VehicleBuilder::new("coach_r1200", track, WheelRail::s1002_uic60()?, 40.0)
        .contact(ContactModel::kec())
        .start_at(BOGIE_X + AXLE_X + 1.0)
        .end_time(end_time);

    let car = v.add_body(Body::new(
        "car_body",
        CAR_MASS,
        [56_800.0, 1_970_000.0, 1_970_000.0],
        1.8,
    ));
    // Static load per secondary spring (4) and per axle box (8), N.
    let secondary_load = CAR_MASS * G / 4.0;
    let primary_load = (CAR_MASS + 2.0 * FRAME_MASS) * G / 8.0;
    for (b, bx) in [("front", BOGIE_X), ("rear", -BOGIE_X)] {
        let frame = v.add_body(
            Body::new(
                format!("{b}_bogie"),
                FRAME_MASS,
                [1_722.0, 1_476.0, 3_067.0],
                0.6,
            )
            .at(bx),
        );
        for side in [1.0, -1.0] {
            // Secondary per bogie side, 1.0 m from the centre line, 0.8275 m above rail.
            v.add_force(
                Bushing::new(
                    format!(
                        "{b}_secondary_{}",
                        if side > 0.0 { "left" } else { "right" }
                    ),
                    car,
                    Vector3::new(bx, side, 0.8275 - 1.8),
                    BushingEnd::Body(frame, Vector3::new(0.0, side, 0.8275 - 0.6)),
                    ElementFrame::Body(car),
                    430e3,
                    160e3,
                    20e3,
                    32e3,
                )
                .with_preload(Vector3::new(0.0, 0.0, secondary_load)),
            );
        }
        for (a, ax) in [("leading", AXLE_X), ("trailing", -AXLE_X)] {
            let ws = v.add_wheelset(
                Wheelset::new(
                    format!("{b}_{a}_wheelset"),
                    WHEELSET_MASS,
                    [1_120.0, 112.0, 1_120.0],
                )
                .at(bx + ax),
            );
            for side in [1.0, -1.0] {
                // Primary per axle box at 1.0 m, axle height (0.46 m above rail).
                v.add_force(
                    Bushing::new(
                        format!(
                            "{b}_{a}_primary_{}",
                            if side > 0.0 { "left" } else { "right" }
                        ),
                        frame,
                        Vector3::new(ax, side, 0.46 - 0.6),
                        BushingEnd::Body(ws, Vector3::new(0.0, side, 0.0)),
                        ElementFrame::Body(frame),
                        1.22e6,
                        3.884e6,
                        4e3,
                        2e3,
                    )
                    .with_preload(Vector3::new(0.0, 0.0, primary_load)),
                );
            }
        }
    }
    let model = v.build()?;
    let run = model.run();
    if let Some(f) = &run.failure {
        eprintln!("{f}");
    }
    let s = &run.summary;
    println!(
        "{} ({}): {:.1} s simulated in {:.3} s wall ({} steps); final values are {}",
        s.vehicle,
        s.contact,
        s.simulated,
        s.stats.wall_s,
        s.stats.steps,
        if s.completed {
            "means over the last second"
        } else {
            "the state at the stop"
        }
    );
    println!(
        "wheelset                   y (mm)  yaw (mrad)  Q left/right (kN)  Y/Q max outer  flange (kN)"
    );
    for w in run.wheelsets.iter() {
        let b = s.body(&w.name).ok_or("missing body")?;
        let l = s.wheel(&w.name, Side::Left).ok_or("missing wheel")?;
        let r = s.wheel(&w.name, Side::Right).ok_or("missing wheel")?;
        println!(
            "{:<24} {:>8.2} {:>11.3} {:>9.1} / {:<7.1} {:>12.3} {:>12.2}",
            w.name,
            b.y * 1e3,
            b.yaw * 1e3,
            l.normal * 1e-3,
            r.normal * 1e-3,
            r.y_over_q_max,
            r.flange_normal * 1e-3
        );
    }
    Ok(())
}
