//! Paper Sect. 7.1 with our profiles: the single S1002 wheelset on UIC60 1:40
//! negotiating 20 m tangent, 10 m transition, R = 100 m left curve at 10 m/s.

use std::sync::Arc;

use contact_kec::planar::table_from_clt;
use contact_kec::{
    CreepSettings, EquivalentProfile, EquivalentProfileOptions, KecConstraint, KecCreepForce,
    KecWheelset, NewtonOptions, RailIrregularity, Side,
};
use engine::{
    Gravity, PrescribedCoordinate, RigidBody, SimulationOptions, SolverChoice, SystemBuilder,
    simulate,
};
use integrators::SolverOptions;
use wheel_rail::creep::{PolachCreep, PolachParameters};
use wheel_rail::hertz::ElasticMaterial;
use wheel_rail::track::{CurveDirection, TrackBuilder};
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

fn run(t_end: f64, print: bool) -> engine::SimulationResult {
    run_with(t_end, print, EquivalentProfileOptions::default())
}

fn run_with(t_end: f64, print: bool, o: EquivalentProfileOptions) -> engine::SimulationResult {
    let pair = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap();
    let clt = ContactLookupTable::build(&pair, -9e-3, 9e-3, 0.02e-3).unwrap();
    let table = table_from_clt(&clt, pair.placement()).unwrap();
    let ws = Arc::new(
        KecWheelset::new(
            EquivalentProfile::build(&table, Side::Left, &o).unwrap(),
            EquivalentProfile::build(&table, Side::Right, &o).unwrap(),
        )
        .unwrap(),
    );
    let track = TrackBuilder::new()
        .tangent(20.0)
        .transition(10.0, 100.0, CurveDirection::Left, 0.0)
        .curve(300.0, 100.0, CurveDirection::Left, 0.0)
        .build()
        .unwrap();
    let v = 10.0;
    let r0 = 0.46;
    let mut x = ws.initial_guess(0.0);
    ws.solve_in_place(
        0.0,
        &RailIrregularity::default(),
        &mut x,
        &NewtonOptions::default(),
    )
    .unwrap();
    let mut b = SystemBuilder::new(track);
    let body = b.add_body(
        RigidBody::new("wheelset", 1109.0, [605.9, 61.6, 605.9]),
        [0.0, 0.0, r0 + x.zbar, x.roll, 0.0, 0.0],
        [v, 0.0, 0.0, 0.0, v / r0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(PrescribedCoordinate::driving(body, 0.0, v));
    let kec = b.add_constraint(KecConstraint::new("kec", body, ws.clone(), 0.0));
    let steel = ElasticMaterial::new(210e9, 0.28).unwrap();
    let settings = CreepSettings {
        wheel: steel,
        rail: steel,
        polach: PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap(),
        ..CreepSettings::steel(PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap())
    };
    b.add_force(KecCreepForce::new("creep", body, ws.clone(), kec, settings));
    let sys = b.build().unwrap();
    let mut so = SolverOptions::with_tolerances(1e-6, 1e-8);
    so.max_step = 5e-4;
    let mut opts = SimulationOptions::new(t_end, 0.05, so);
    opts.solver = SolverChoice::Ndf;
    let t0 = std::time::Instant::now();
    let res = match simulate(sys, &opts) {
        Ok(r) => r,
        Err(f) => panic!("failed: {}", f.error),
    };
    let wall = t0.elapsed().as_secs_f64();
    let ts = &res.series;
    let y = ts.coordinate("wheelset.y").unwrap();
    let z = ts.coordinate("wheelset.z").unwrap();
    let names = [
        "fn",
        "tread_fn",
        "flange_fn",
        "fx",
        "fy",
        "wheel_y",
        "flange_wheel_y",
    ];
    for i in (0..ts.len())
        .step_by((ts.len() / 40).max(1))
        .filter(|_| print)
    {
        let mut line = format!(
            "t {:6.2} y {:8.3} mm zbar {:7.3} mm",
            ts.t[i],
            y[i] * 1e3,
            (z[i] - r0) * 1e3
        );
        for side in ["left", "right"] {
            for n in names {
                let v = ts.output(&format!("creep.{side}.{n}")).unwrap()[i];
                let scale = if n.contains("wheel_y") { 1e3 } else { 1e-3 };
                line += &format!(" {side}.{n} {:.3}", v * scale);
            }
        }
        line += &format!(
            " merr {:.2}%",
            ts.output("creep.moment_error").unwrap()[i] * 100.0
        );
        eprintln!("{line}");
    }
    eprintln!(
        "wall {wall:.2} s for {t_end} s; engine {:?}; integrator {:?}; kec {:?}",
        res.engine_stats,
        res.integrator_stats,
        ws.counts()
    );
    res
}

#[test]
#[ignore]
fn wheelset_r100_explore() {
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let mut o = EquivalentProfileOptions::default();
    o.regularization.forbidden_length = env("DBAR_MM", 1.0) * 1e-3;
    o.regularization.approach_length = env("DHAT_MM", 0.5) * 1e-3;
    o.rounding_length = env("ROUND_MM", 1.0) * 1e-3;
    run_with(env("T_END", 6.0), true, o);
}

fn mean_last(ts: &engine::TimeSeries, v: &[f64], window: f64) -> f64 {
    let t_end = ts.t[ts.len() - 1];
    let sel: Vec<f64> =
        ts.t.iter()
            .zip(v)
            .filter(|(t, _)| **t >= t_end - window)
            .map(|(_, x)| *x)
            .collect();
    sel.iter().sum::<f64>() / sel.len() as f64
}

/// Behaviour of the paper's Sect. 7.2 (their values from LB.140-AREA rails):
/// in the curve the wheelset settles in two-point contact on the outer
/// (right) wheel, inside the regularised zone short of the flank jump (ours
/// at 6.26 mm; paper -12.13 mm against 12.30 mm), with tread and flange
/// forces whose vector sum is the resultant (checked in kec_models.rs).
/// With the Table 2 defaults (Delta-bar 1.0 mm) the steady state is y =
/// -5.52 mm, inside the flank jump's forbidden zone 0.74 mm short of the
/// jump; with Delta-bar = 0.2 mm it is y = -5.97 mm in single-point contact
/// on the flange root (wheelset_r100_explore with DBAR_MM=0.2 DHAT_MM=0.1).
#[test]
fn wheelset_r100_settles_in_two_point_contact_on_the_outer_wheel() {
    let res = run(5.0, false);
    let ts = &res.series;
    let y = mean_last(ts, &ts.coordinate("wheelset.y").unwrap(), 1.0);
    let ff = mean_last(ts, &ts.output("creep.right.eq12_flange_fn").unwrap(), 1.0);
    let ft = mean_last(ts, &ts.output("creep.right.eq12_tread_fn").unwrap(), 1.0);
    let fl = mean_last(ts, &ts.output("creep.left.eq12_flange_fn").unwrap(), 1.0);
    let merr = mean_last(ts, &ts.output("creep.moment_error").unwrap(), 1.0);
    eprintln!(
        "R100 (last 1 s of 5 s): y = {:.3} mm, right tread {:.3} kN, flange {:.3} kN, left flange {:.3} kN, moment error {:.3} %",
        y * 1e3,
        ft * 1e-3,
        ff * 1e-3,
        fl * 1e-3,
        merr * 100.0
    );
    assert!(
        y < -4.9918e-3 && y > -6.2597e-3,
        "y = {y} m: not between the root and flank jumps"
    );
    assert!(
        ff > 0.0 && ft > ff,
        "right wheel: tread {ft} N, flange {ff} N"
    );
    assert!(fl == 0.0, "left wheel must be single-point");
}
