//! Issue 17 part 2: KEC wheels that lift and land, on the paper's Sect. 7.1
//! wheelset (S1002 on UIC60 1:40, 20 m tangent, 10 m transition, R = 100 m
//! left curve) driven faster than the paper's 10 m/s.

use std::sync::Arc;

use contact_kec::planar::table_from_clt;
use contact_kec::{
    CreepSettings, EquivalentProfile, EquivalentProfileOptions, KecConstraint, KecCreepForce,
    KecWheelset, LiftSettings, NewtonOptions, RailIrregularity, Side, wheel_lifts,
};
use engine::{
    ConstraintHandle, Gravity, PrescribedCoordinate, RigidBody, SimulationOptions, SolverChoice,
    SystemBuilder, UnilateralEventKind, simulate,
};
use integrators::SolverOptions;
use wheel_rail::creep::{PolachCreep, PolachParameters};
use wheel_rail::track::{CurveDirection, TrackBuilder};
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

const R0: f64 = 0.46;
const MASS: f64 = 1109.0;
/// End of the shortened run, s: after the first landing (0.63 s at 40 m/s).
const T_END: f64 = 0.66;

fn wheelset() -> Arc<KecWheelset> {
    let pair = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap();
    let clt = ContactLookupTable::build(&pair, -9e-3, 9e-3, 0.02e-3).unwrap();
    let table = table_from_clt(&clt, pair.placement()).unwrap();
    let o = EquivalentProfileOptions::default();
    Arc::new(
        KecWheelset::new(
            EquivalentProfile::build(&table, Side::Left, &o).unwrap(),
            EquivalentProfile::build(&table, Side::Right, &o).unwrap(),
        )
        .unwrap(),
    )
}

/// The R = 100 m wheelset at `v` (m/s) to `t_end` (s), the scenario's
/// integrator settings (NDF, rtol 1e-3, atol 1e-6, max step 0.5 ms).
fn run(
    v: f64,
    t_end: f64,
    lift: LiftSettings,
) -> (
    Result<engine::SimulationResult, Box<engine::SimulationFailure>>,
    ConstraintHandle,
) {
    let ws = wheelset();
    let track = TrackBuilder::new()
        .tangent(20.0)
        .transition(10.0, 100.0, CurveDirection::Left, 0.0)
        .curve(300.0, 100.0, CurveDirection::Left, 0.0)
        .build()
        .unwrap();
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
        RigidBody::new("wheelset", MASS, [605.9, 61.6, 605.9]),
        [0.0, 0.0, R0 + x.zbar, x.roll, 0.0, 0.0],
        [v, 0.0, 0.0, 0.0, v / R0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    b.add_constraint(PrescribedCoordinate::driving(body, 0.0, v));
    let kec = b.add_constraint(KecConstraint::new("kec", body, ws.clone(), 0.0).with_lift(lift));
    let settings =
        CreepSettings::steel(PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap());
    b.add_force(KecCreepForce::new("creep", body, ws, kec, settings));
    let mut so = SolverOptions::with_tolerances(1e-3, 1e-6);
    so.max_step = 5e-4;
    let mut opts = SimulationOptions::new(t_end, 2e-3, so);
    opts.solver = SolverChoice::Ndf;
    (simulate(b.build().unwrap(), &opts), kec)
}

/// At 40 m/s the inner (left) wheel lifts at the first flange impact and
/// lands again; the run goes on to its end with the constraint re-attached.
/// While it is off the wheel carries no force, its constraint rows are
/// released (roll independent) and its `lift` output is its height; the
/// landing is plastic (the default restitution 0).
#[test]
fn inner_wheel_lifts_at_the_flange_impact_lands_and_the_run_continues() {
    let (res, kec) = run(40.0, T_END, LiftSettings::default());
    let res = res.unwrap_or_else(|f| panic!("{}", f.error));
    assert_eq!(res.t_reached, T_END);
    let sys = res.system.as_ref().unwrap();
    let events = sys.unilateral_events();
    let lifts = wheel_lifts(events, kec);
    for l in &lifts {
        eprintln!(
            "{:?} lift t {:.4} s s {:.3} m y {:.3} mm tension {:.1} N -> land {:?} s {:.3} m, peak {:.4} mm, speed {:.4} m/s",
            l.side,
            l.lift_time,
            l.lift_s,
            l.lift_y * 1e3,
            l.lift_tension,
            l.land_time,
            l.land_s,
            l.peak_height * 1e3,
            l.landing_speed
        );
    }
    // Releases that do not separate (the gap closes again at once: the
    // creep forces change with the release) come in bursts of
    // microsecond flights of zero height; the real flight rises.
    let real: Vec<_> = lifts.iter().filter(|l| l.peak_height > 1e-6).collect();
    eprintln!(
        "{} releases, {} that rose above 1 um",
        lifts.len(),
        real.len()
    );
    assert!(!real.is_empty(), "no flight: {lifts:#?}");
    let first = real[0];
    assert_eq!(first.side, Side::Left, "the inner wheel lifts");
    // The first flange impact: the wheelset reaches the flank in the
    // transition (s = 20..30 m), 0.5..0.75 s at 40 m/s.
    assert!(
        (20.0..30.0).contains(&first.lift_s),
        "lift at s = {}",
        first.lift_s
    );
    assert!(first.lift_tension >= LiftSettings::default().release_tension);
    let land = first.land_time.expect("the wheel lands");
    assert!(
        land > first.lift_time + 0.01,
        "a flight of {} s",
        land - first.lift_time
    );
    assert!(first.landing_speed < 0.0 && first.rebound_speed.abs() < 1e-9);
    assert!(
        lifts.iter().all(|l| l.land_time.is_some()),
        "all landed by the end"
    );
    assert!(sys.is_row_active(kec, 1) && sys.is_row_active(kec, 3));
    // The series: on_rail 0 and a positive lift while off, no force.
    let ts = &res.series;
    let on = ts.output("creep.left.on_rail").unwrap();
    let h = ts.output("creep.left.lift").unwrap();
    let q = ts.output("creep.left.q").unwrap();
    let fl = ts.output("creep.left.fn").unwrap();
    let off: Vec<usize> = (0..ts.len()).filter(|&i| on[i] == 0.0).collect();
    assert!(!off.is_empty(), "no output row with the wheel off");
    for &i in &off {
        let t = ts.t[i];
        assert!(
            lifts
                .iter()
                .any(|l| t >= l.lift_time && t <= l.land_time.unwrap()),
            "off at {t} outside a flight"
        );
        assert!(h[i] >= -engine::GAP_TOLERANCE, "gap {} at {t}", h[i]);
        assert!(
            q[i] == 0.0 && fl[i] == 0.0,
            "force on a lifted wheel at {t}"
        );
    }
    let peak = off.iter().map(|&i| h[i]).fold(0.0, f64::max);
    assert!(peak <= lifts.iter().map(|l| l.peak_height).fold(0.0, f64::max) + 1e-9);
    // Back on the rail the weight is carried again.
    let n = ts.len() - 1;
    let ql = ts.output("creep.left.q").unwrap()[n];
    let qr = ts.output("creep.right.q").unwrap()[n];
    assert!(ql > 1e3 && qr > 1e3, "loads {ql} {qr}");
    assert_eq!(
        events
            .iter()
            .filter(|e| e.kind == UnilateralEventKind::Release)
            .count(),
        lifts.len()
    );
}
