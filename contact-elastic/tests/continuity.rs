//! The normal force of the elastic contact is a continuous function of the
//! pose (issue 16 item 3; search module docs, "Persistence").

mod common;

use contact_elastic::{NormalLaw, WheelsetMotion, WheelsetPose3d};
use wheel_rail::builtin;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::{PlacementParams, Side};
use wheel_rail::planar::WheelRailPair;

#[test]
fn explore() {
    let pair = WheelRailPair::new(builtin::s1002(), builtin::uic60(), PlacementParams::default()).unwrap();
    let law = NormalLaw::ELASTIC_1;
    let mut c = common::contact(law, false);
    let rails = RailIrregularitySample::default();
    let load: f64 = std::env::var("LOAD").ok().and_then(|v| v.parse().ok()).unwrap_or(60e3);
    let yaw: f64 = std::env::var("YAW").ok().and_then(|v| v.parse().ok()).unwrap_or(0.0);
    let delta = law.static_penetration(load);
    let step = 2e-6;
    let n = (18e-3 / step) as usize;
    let t0 = std::time::Instant::now();
    let mut prev: Option<(f64, f64, usize)> = None;
    let mut worst = (0.0, 0.0, 0.0);
    for k in 0..=n {
        let y = -9e-3 + k as f64 * step;
        let rigid = pair.solve(y).unwrap();
        let pose = WheelsetPose3d { y, z: 0.46 + rigid.pose.z - delta, roll: rigid.pose.roll, yaw };
        let r = *c.evaluate_in_place(&pose, &rails, &WheelsetMotion::default()).unwrap();
        let f = r.side_normal_force(Side::Right);
        let old: f64 = r.zones.right.touching().map(|z| law.k_h * z.penetration.powf(1.5)).sum();
        let nz = r.zones.right.carrying().count();
        if let Some((pf, po, _pn)) = prev {
            if (f - pf).abs() > worst.0 { worst.0 = (f - pf).abs(); worst.2 = y; }
            if (old - po).abs() > worst.1 { worst.1 = (old - po).abs(); }
            if (f - pf).abs() > 500.0 || (old - po).abs() > 2000.0 {
                eprintln!("y {:.4} mm: new {:.1} -> {:.1}, old {:.1} -> {:.1}, zones {:?}", y*1e3, pf, f, po, old,
                    r.zones.right.all().iter().map(|z| (z.wheel_y*1e3, z.penetration*1e3, z.effective_penetration*1e3, z.angle)).collect::<Vec<_>>());
            }
        }
        prev = Some((f, old, nz));
    }
    eprintln!("{n} evals in {:?}; worst new {:.1} N at {:.4} mm, old {:.1} N; counters {:?}", t0.elapsed(), worst.0, worst.2*1e3, worst.1, c.counters());
}
