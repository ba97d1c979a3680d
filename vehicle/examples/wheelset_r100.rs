//! The paper's single wheelset (Sect. 7.1) built in Rust with the `vehicle`
//! library: S1002 on UIC60 1:40, 20 m tangent + 10 m transition + R = 100 m
//! left curve, 10 m/s, KEC contact with Table 2's regularisation. Prints the
//! stationary state (means over the last second) and the counters.
//!
//! `cargo run --release -p vehicle --example wheelset_r100 [END_TIME_S]`
//! (default 12 s; the paper runs 33 s).

use vehicle::{ContactModel, VehicleBuilder, WheelRail, Wheelset};
use wheel_rail::placement::Side;
use wheel_rail::track::{CurveDirection, TrackBuilder};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let end_time: f64 = match std::env::args().nth(1) {
        Some(a) => a
            .parse()
            .map_err(|_| format!("END_TIME_S: found \"{a}\", expected seconds"))?,
        None => 12.0,
    };
    let track = TrackBuilder::new()
        .tangent(20.0)
        .transition(10.0, 100.0, CurveDirection::Left, 0.0)
        .curve(300.0, 100.0, CurveDirection::Left, 0.0)
        .build()?;
    let mut v = VehicleBuilder::new("wheelset_r100", track, WheelRail::s1002_uic60()?, 10.0)
        .contact(ContactModel::kec())
        .start_at(2.0)
        .end_time(end_time);
    v.add_wheelset(Wheelset::new("wheelset", 1109.0, [605.9, 61.6, 605.9]));
    let run = v.build()?.run();
    if let Some(f) = &run.failure {
        eprintln!("{f}");
    }
    let s = &run.summary;
    let ws = s.body("wheelset").ok_or("no wheelset in the summary")?;
    let right = s.wheel("wheelset", Side::Right).ok_or("no right wheel")?;
    println!(
        "after {:.1} s: y = {:.3} mm, z-bar = {:.3} mm, yaw = {:.3} mrad; right wheel F^t {:.2} kN, F^f {:.2} kN (Eq. 12), Y/Q max {:.2} (Nadal {:.2})",
        s.simulated,
        ws.y * 1e3,
        ws.z * 1e3,
        ws.yaw * 1e3,
        right.eq12_tread_normal * 1e-3,
        right.eq12_flange_normal * 1e-3,
        right.y_over_q_max,
        s.nadal_limit
    );
    println!(
        "{} steps, {} RHS evaluations, {} contact evaluations, {:.3} s wall",
        s.stats.steps, s.stats.rhs_evals, s.stats.contact_evals, s.stats.wall_s
    );
    Ok(())
}
