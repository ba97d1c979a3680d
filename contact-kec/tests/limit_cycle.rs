//! Issue 17, "limit cycle": one KEC wheelset on lateral and yaw springs to
//! the track (two bushings at y = +-1 m, shear stiffness 0.5 MN/m, no
//! vertical stiffness, no damping) on tangent track.
//!
//! Harness: [`springs_system`] builds the wheelset with the engine and
//! contact-kec API directly (as tests/wheelset_engine.rs and the CLI's
//! model do); [`linear_critical_speed`] is the independent prediction: the
//! linear wheelset of Wickens (lateral and yaw springs, Kalker's linear
//! creep coefficients f11, f22 from the Hertz patch of the centred contact,
//! gravitational stiffness from the exact cone kinematics, no spin terms),
//! critical where the largest real part of its eigenvalues crosses zero.
//!
//! # Result (measured 2026-12-18)
//!
//! * A cone (0.05, no jump) decays at 0.9 and grows at 1.1 of the linear
//!   critical speed (95.8 m/s), at the linear model's frequency within 3 %.
//! * S1002/UIC60 (V_ref = 49.45 m/s, the linear critical speed with the
//!   rigid profiles' lambda_eq(3 mm) = 0.179): from 3 mm the KEC settles in
//!   a cycle of 0.644 / 1.347 / 1.873 mm at 0.6 / 0.8 / 0.9 V_ref, 5.7 Hz.
//!   The harmonic balance of the rigid profiles' equivalent conicity (0.11
//!   below the 0.23 mm tread jump, 0.71 at 0.3 mm, falling to 0.18 at 3 mm)
//!   predicts 0.659 / 1.446 mm: a real effect of the rigid geometry's
//!   falling equivalent conicity, not of the regularisation (kink rounding,
//!   lengths 0.02..2 mm: within 4 %). The elastic models agree there
//!   (`railkec run` of the same wheelset, docs/assumptions.md): elastic-2
//!   0.600 / 1.35 / 1.86 mm, elastic-1 decays at 0.6 but cycles at 1.31 /
//!   1.83 mm at 0.8 / 0.9 V_ref.
//! * Below 0.5 V_ref the default regularised tread zone (clipped at the
//!   centre, load sharing over |y| = 0.07..0.23 mm) makes a cycle of its own
//!   (0.323 mm at 0.45 V_ref) where the rigid geometry has none, a 0.02 mm
//!   zone and elastic-2 decay.

use std::sync::Arc;

use contact_kec::planar::table_from_clt;
use contact_kec::test_models::ConeOnKnifeEdge;
use contact_kec::{
    CreepSettings, EquivalentProfile, EquivalentProfileOptions, JumpSearch, KecConstraint,
    KecCreepForce, KecWheelset, KinematicTable, NewtonOptions, RailIrregularity, RealContact,
    RealPoint, Side,
};
use engine::{
    Bushing, BushingEnd, ElementFrame, Gravity, PrescribedCoordinate, RigidBody, SimulationOptions,
    SolverChoice, SystemBuilder, simulate,
};
use integrators::SolverOptions;
use nalgebra::{Matrix4, Vector3};
use wheel_rail::creep::{KalkerCoefficients, PolachCreep, PolachParameters};
use wheel_rail::hertz::{ElasticMaterial, HertzGeometry};
use wheel_rail::track::Track;
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

const MASS: f64 = 1109.0;
const INERTIA: [f64; 3] = [605.9, 61.6, 605.9];
const G: f64 = 9.81;
const R0: f64 = 0.46;
const L: f64 = 0.75;
/// Shear stiffness of each of the two bushings, N/m.
const K_BUSHING: f64 = 0.5e6;
/// Lateral position of the bushings, m.
const Y_BUSHING: f64 = 1.0;

fn settings() -> CreepSettings {
    let steel = ElasticMaterial::new(210e9, 0.3).unwrap();
    CreepSettings {
        wheel: steel,
        rail: steel,
        polach: PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap(),
        ..CreepSettings::steel(PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap())
    }
}

fn wheelset_from_table(table: &KinematicTable, o: &EquivalentProfileOptions) -> Arc<KecWheelset> {
    Arc::new(
        KecWheelset::new(
            EquivalentProfile::build(table, Side::Left, o).unwrap(),
            EquivalentProfile::build(table, Side::Right, o).unwrap(),
        )
        .unwrap(),
    )
}

fn cone(conicity: f64) -> ConeOnKnifeEdge {
    ConeOnKnifeEdge {
        conicity,
        r0: R0,
        lateral_datum: L,
    }
}

fn cone_wheelset(conicity: f64) -> Arc<KecWheelset> {
    let table =
        KinematicTable::from_source(&cone(conicity), -12e-3, 12e-3, 241, JumpSearch::default())
            .unwrap();
    wheelset_from_table(&table, &EquivalentProfileOptions::default())
}

fn s1002_table() -> (KinematicTable, ContactLookupTable) {
    let pair = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap();
    let clt = ContactLookupTable::build(&pair, -9e-3, 9e-3, 0.02e-3).unwrap();
    (table_from_clt(&clt, pair.placement()).unwrap(), clt)
}

/// The wheelset on two bushings to the track at speed `v` from lateral
/// offset `y0` (at rest laterally).
fn springs_system(ws: &Arc<KecWheelset>, v: f64, y0: f64) -> engine::System {
    let mut x = ws.initial_guess(y0);
    ws.solve_in_place(
        y0,
        &RailIrregularity::default(),
        &mut x,
        &NewtonOptions::default(),
    )
    .unwrap();
    let mut b = SystemBuilder::new(Track::straight());
    let body = b.add_body(
        RigidBody::new("wheelset", MASS, INERTIA),
        [0.0, y0, R0 + x.zbar, x.roll, 0.0, 0.0],
        [v, 0.0, 0.0, 0.0, v / R0, 0.0],
    );
    b.add_force(Gravity::standard(vec![body]));
    for side in [1.0, -1.0] {
        let p = Vector3::new(0.0, side * Y_BUSHING, 0.0);
        b.add_force(Bushing::new(
            if side > 0.0 {
                "spring_left"
            } else {
                "spring_right"
            },
            body,
            p,
            BushingEnd::Track(p),
            ElementFrame::TrackAt(body),
            0.0,
            K_BUSHING,
            0.0,
            0.0,
        ));
    }
    b.add_constraint(PrescribedCoordinate::driving(body, 0.0, v));
    let kec = b.add_constraint(KecConstraint::new("kec", body, ws.clone(), y0));
    b.add_force(KecCreepForce::new(
        "creep",
        body,
        ws.clone(),
        kec,
        settings(),
    ));
    b.build().unwrap()
}

/// Lateral history of a run: times and y.
struct Run {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Run {
    /// Largest |y| over [t0, t1], m.
    fn peak(&self, t0: f64, t1: f64) -> f64 {
        self.t
            .iter()
            .zip(&self.y)
            .filter(|(t, _)| **t >= t0 && **t <= t1)
            .map(|(_, y)| y.abs())
            .fold(0.0, f64::max)
    }
    /// Mean frequency of the upward zero crossings over [t0, t1], Hz.
    fn frequency(&self, t0: f64, t1: f64) -> f64 {
        let mut cross = Vec::new();
        for i in 1..self.y.len() {
            if self.t[i] < t0 || self.t[i] > t1 {
                continue;
            }
            let (a, b) = (self.y[i - 1], self.y[i]);
            if a < 0.0 && b >= 0.0 {
                let t = self.t[i - 1] + (self.t[i] - self.t[i - 1]) * (-a) / (b - a);
                cross.push(t);
            }
        }
        if cross.len() < 2 {
            return f64::NAN;
        }
        (cross.len() - 1) as f64 / (cross[cross.len() - 1] - cross[0])
    }
}

fn run(ws: &Arc<KecWheelset>, v: f64, y0: f64, t_end: f64) -> Run {
    let sys = springs_system(ws, v, y0);
    let mut so = SolverOptions::with_tolerances(1e-6, 1e-9);
    so.max_step = 5e-4;
    let mut o = SimulationOptions::new(t_end, 0.002, so);
    o.solver = SolverChoice::Ndf;
    let res = simulate(sys, &o).unwrap_or_else(|f| panic!("v = {v}: {}", f.error));
    Run {
        t: res.series.t.clone(),
        y: res.series.coordinate("wheelset.y").unwrap(),
    }
}

/// Kalker's linear coefficients (G ab C11, G ab C22), N, of a real point
/// carrying `normal_force`, with the element's curvature floor.
fn kalker_f11_f22(p: &RealPoint, normal_force: f64) -> (f64, f64) {
    let s = settings();
    let curv = p
        .principal_curvatures()
        .with_lateral_floor(s.min_relative_lateral_curvature);
    let geo = HertzGeometry::from_curvatures(&curv).unwrap();
    let e_star = wheel_rail::hertz::contact_modulus(&s.wheel, &s.rail);
    let (g, nu) = wheel_rail::hertz::combined_creep_material(&s.wheel, &s.rail);
    let hc = geo.contact(normal_force, e_star);
    let k = KalkerCoefficients::interpolate(hc.a / hc.b, nu.clamp(0.0, 0.5));
    (g * hc.a * hc.b * k.c11, g * hc.a * hc.b * k.c22)
}

/// Wickens' linear wheelset on lateral (k_y) and yaw (k_psi) springs:
/// states (y, psi, ydot, psidot),
///
/// ```text
/// m y''     = -(k_y + k_g) y - 2 f22 (y'/V - psi)
/// I_z psi'' = -k_psi psi - 2 f11 (b lambda y / r0 + b^2 psi' / V)
/// ```
#[derive(Debug, Clone, Copy)]
struct LinearWheelset {
    f11: f64,
    f22: f64,
    conicity: f64,
    /// Gravitational stiffness, N/m.
    k_g: f64,
}

impl LinearWheelset {
    fn k_y() -> f64 {
        2.0 * K_BUSHING
    }
    fn k_psi() -> f64 {
        2.0 * K_BUSHING * Y_BUSHING * Y_BUSHING
    }

    /// Largest real part of the eigenvalues at speed `v`, 1/s, and the
    /// frequency of that mode, Hz.
    fn growth(&self, v: f64) -> (f64, f64) {
        let (m, iz, b) = (MASS, INERTIA[2], L);
        let a = Matrix4::new(
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -(Self::k_y() + self.k_g) / m,
            2.0 * self.f22 / m,
            -2.0 * self.f22 / (m * v),
            0.0,
            -2.0 * self.f11 * b * self.conicity / (R0 * iz),
            -Self::k_psi() / iz,
            0.0,
            -2.0 * self.f11 * b * b / (iz * v),
        );
        let ev = a.complex_eigenvalues();
        let best = ev.iter().max_by(|p, q| p.re.total_cmp(&q.re)).unwrap();
        (best.re, best.im.abs() / std::f64::consts::TAU)
    }

    /// Speed (m/s) where the largest real part crosses zero, by bisection
    /// in [1, 200] m/s.
    fn critical_speed(&self) -> f64 {
        let (mut lo, mut hi) = (1.0, 200.0);
        assert!(self.growth(lo).0 < 0.0 && self.growth(hi).0 > 0.0);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if self.growth(m).0 < 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    }

    /// Conicity at which the wheelset is critical at speed `v` (bisection).
    fn critical_conicity(&self, v: f64) -> f64 {
        let (mut lo, mut hi) = (1e-4, 5.0);
        let at = |c: f64| {
            LinearWheelset {
                conicity: c,
                ..*self
            }
            .growth(v)
            .0
        };
        assert!(at(lo) < 0.0 && at(hi) > 0.0);
        for _ in 0..60 {
            let m = (lo * hi).sqrt();
            if at(m) < 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        (lo * hi).sqrt()
    }
}

/// The linear model of the cone: Kalker at the centred contact under W/2,
/// gravitational stiffness W zbar''(0) of the exact cone kinematics.
fn cone_linear(conicity: f64, ws: &KecWheelset) -> LinearWheelset {
    let c = cone(conicity);
    let h = 1e-4;
    let z = |y: f64| c.exact(y).1;
    let zpp = (z(h) - 2.0 * z(0.0) + z(-h)) / (h * h);
    let p = match ws.left().real_contact(ws.left().s_centre()) {
        RealContact::Single(p) => p,
        RealContact::TwoPoint { fictitious, .. } => fictitious,
    };
    let (f11, f22) = kalker_f11_f22(&p, 0.5 * MASS * G / p.normal.y);
    LinearWheelset {
        f11,
        f22,
        conicity,
        k_g: MASS * G * zpp,
    }
}

/// A cone has no tread jump: below the linear critical speed of Wickens'
/// model with its conicity the KEC wheelset decays from a 1 mm offset, above
/// it grows; the oscillation frequency is the linear model's. Checked at
/// 0.9 and 1.1 V_crit (conicity 0.05, V_crit = 95.8 m/s, 5.6 Hz).
#[test]
fn cone_decays_below_and_grows_above_the_linear_critical_speed() {
    let ws = cone_wheelset(0.05);
    let lin = cone_linear(0.05, &ws);
    let vc = lin.critical_speed();
    eprintln!(
        "cone 0.05: {lin:?}, V_crit {vc:.2} m/s, frequency {:.2} Hz",
        lin.growth(vc).1
    );
    for (f, decays) in [(0.9, true), (1.1, false)] {
        let r = run(&ws, f * vc, 1e-3, 6.0);
        let (early, late) = (r.peak(0.5, 1.5), r.peak(5.0, 6.0));
        let (freq, freq_lin) = (r.frequency(0.5, 6.0), lin.growth(f * vc).1);
        eprintln!(
            "  {f} V_crit = {:.2} m/s: peak |y| {:.4} mm (0.5-1.5 s), {:.4} mm (5-6 s), {freq:.2} Hz (linear {freq_lin:.2} Hz)",
            f * vc,
            early * 1e3,
            late * 1e3,
        );
        if decays {
            assert!(late < 0.5 * early, "{f} V_crit: {late} vs {early}");
        } else {
            assert!(late > 1.5 * early, "{f} V_crit: {late} vs {early}");
        }
        assert!(
            (freq / freq_lin - 1.0).abs() < 0.05,
            "{freq} Hz vs {freq_lin} Hz"
        );
    }
}

/// The S1002/UIC60 wheelset's linear model: Kalker at the centred KEC
/// contact, conicity `conicity`, no gravitational stiffness (the tread's
/// contact angles are below 2 mrad there).
fn s1002_linear(ws: &KecWheelset, conicity: f64) -> LinearWheelset {
    let p = match ws.left().real_contact(ws.left().s_centre()) {
        RealContact::Single(p) => p,
        RealContact::TwoPoint { fictitious, .. } => fictitious,
    };
    let (f11, f22) = kalker_f11_f22(&p, 0.5 * MASS * G / p.normal.y);
    LinearWheelset {
        f11,
        f22,
        conicity,
        k_g: 0.0,
    }
}

/// The reference speed of the S1002/UIC60 cases: the linear critical speed
/// with the rigid profiles' equivalent conicity at 3 mm (0.179), m/s.
fn s1002_reference_speed(ws: &KecWheelset, clt: &ContactLookupTable) -> f64 {
    let l3 = wheel_rail::conicity::equivalent_conicity_clt(clt, 3e-3).unwrap();
    s1002_linear(ws, l3).critical_speed()
}

/// Harmonic balance (describing function): the amplitude on the decreasing
/// branch of the rigid profiles' equivalent conicity lambda_eq(A) where it
/// equals the conicity at which the linear wheelset is critical at `v`, m.
fn predicted_amplitude(ws: &KecWheelset, clt: &ContactLookupTable, v: f64) -> Option<f64> {
    let target = s1002_linear(ws, 0.1).critical_conicity(v);
    let leq = |a: f64| wheel_rail::conicity::equivalent_conicity_clt(clt, a).unwrap();
    // The peak of lambda_eq just past the tread jump (0.23 mm) is at 0.3 mm.
    // It falls to 0.16 at 4 mm; the flange root (5 mm) raises it again.
    let (mut lo, mut hi) = (0.3e-3, 4e-3);
    if !(leq(lo) > target && leq(hi) < target) {
        return None;
    }
    for _ in 0..30 {
        let m = 0.5 * (lo + hi);
        if leq(m) > target {
            lo = m;
        } else {
            hi = m;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The S1002/UIC60 limit cycle is the rigid profiles' nonlinear equivalent
/// conicity: lambda_eq(A) is 0.11 up to the tread jump at 0.23 mm, 0.71 at
/// 0.3 mm, then falls (0.36 at 1 mm, 0.18 at 3 mm). Below the critical speed
/// for 0.18 the wheelset from 3 mm settles where lambda_eq(A) equals the
/// critical conicity of the speed (harmonic balance): measured 0.644 /
/// 1.347 mm at 0.6 / 0.8 V_ref (V_ref = 49.45 m/s), predicted 0.659 /
/// 1.446 mm, 5.7 Hz. The centred state itself is stable (from 0.10 mm it
/// decays), the cycle needs the jump (from 0.15 mm, inside the regularised
/// zone, it is reached).
#[test]
fn s1002_limit_cycle_amplitude_is_the_harmonic_balance_of_the_rigid_conicity() {
    let (table, clt) = s1002_table();
    let ws = wheelset_from_table(&table, &EquivalentProfileOptions::default());
    let vref = s1002_reference_speed(&ws, &clt);
    eprintln!("V_ref {vref:.2} m/s");
    for f in [0.6, 0.8] {
        let v = f * vref;
        let r = run(&ws, v, 3e-3, 12.0);
        let (a8, a12) = (r.peak(8.0, 10.0), r.peak(10.0, 12.0));
        let pred = predicted_amplitude(&ws, &clt, v).expect("a harmonic balance");
        eprintln!(
            "  {f} V_ref = {v:.2} m/s: amplitude {:.4} / {:.4} mm (8-10 / 10-12 s), harmonic balance {:.3} mm, {:.2} Hz",
            a8 * 1e3,
            a12 * 1e3,
            pred * 1e3,
            r.frequency(6.0, 12.0)
        );
        assert!(
            (a12 / a8 - 1.0).abs() < 0.01,
            "not sustained: {a8} -> {a12}"
        );
        assert!(
            (a12 / pred - 1.0).abs() < 0.15,
            "amplitude {a12} vs predicted {pred}"
        );
    }
    // The basin: from 0.10 mm the centred state is reached, from 0.15 mm
    // the cycle (the regularised tread zone starts at |y| = 0.07 mm).
    let r = run(&ws, 0.6 * vref, 0.10e-3, 6.0);
    let small = r.peak(5.0, 6.0);
    let r = run(&ws, 0.6 * vref, 0.15e-3, 6.0);
    let big = r.peak(5.0, 6.0);
    eprintln!(
        "  from 0.10 / 0.15 mm: {:.4} / {:.4} mm at 5-6 s",
        small * 1e3,
        big * 1e3
    );
    assert!(small < 1e-6, "from 0.10 mm: {small}");
    assert!((big / 0.644e-3 - 1.0).abs() < 0.01, "from 0.15 mm: {big}");
}

/// The candidates of issue 17 switched off one at a time, 0.6 V_ref from 3
/// mm (default 0.6443 mm): kink rounding off 0.6405, forbidden/approach
/// lengths 0.2/0.1 and 2/1 mm 0.6443 (the tread zone is clipped at the
/// centre to 0.23 mm either way), 0.2/0.1 mm without rounding and clipping
/// 0.6464, a 0.02/0.01 mm zone 0.6186 mm (harmonic balance of the rigid
/// profiles 0.659 mm). So at this speed none of them makes the cycle. Only
/// the paper's unclipped 1.0/0.5 mm over the tread jump removes it (0.002
/// mm): it spreads the jump's rolling-radius step over 1.5 mm of s^k, as
/// elastic-1's large penetration does.
#[test]
fn regularisation_settings_do_not_make_the_cycle_at_0_6_v_ref() {
    let (table, clt) = s1002_table();
    let d = EquivalentProfileOptions::default();
    let ws = wheelset_from_table(&table, &d);
    let v = 0.6 * s1002_reference_speed(&ws, &clt);
    let amplitude = |o: &EquivalentProfileOptions| {
        let r = run(&wheelset_from_table(&table, o), v, 3e-3, 10.0);
        r.peak(8.0, 10.0)
    };
    let base = amplitude(&d);
    let mut no_round = d;
    no_round.rounding_length = 0.0;
    let short = lengths(0.2e-3, 0.1e-3);
    let long = lengths(2e-3, 1e-3);
    let mut none = short;
    none.rounding_length = 0.0;
    none.regularization.clip_at_centre = false;
    let tiny = lengths(0.02e-3, 0.01e-3);
    let mut paper = d;
    paper.regularization.clip_at_centre = false;
    for (name, o, tol) in [
        ("no kink rounding", no_round, 0.01),
        ("lengths 0.2/0.1 mm", short, 0.01),
        ("lengths 2/1 mm", long, 0.01),
        ("0.2/0.1 mm, no rounding, no clipping", none, 0.01),
        ("0.02/0.01 mm", tiny, 0.05),
    ] {
        let a = amplitude(&o);
        eprintln!("{name}: {:.4} mm (default {:.4} mm)", a * 1e3, base * 1e3);
        assert!((a / base - 1.0).abs() < tol, "{name}: {a} vs {base}");
    }
    let a = amplitude(&paper);
    eprintln!("paper's 1.0/0.5 mm unclipped: {:.4} mm", a * 1e3);
    assert!(a < 0.05 * base, "unclipped: {a} vs {base}");
}

fn lengths(forbidden: f64, approach: f64) -> EquivalentProfileOptions {
    let mut o = EquivalentProfileOptions::default();
    o.regularization.forbidden_length = forbidden;
    o.regularization.approach_length = approach;
    o
}

/// Below 0.5 V_ref the cycle is the regularisation's: at 0.45 V_ref (22.25
/// m/s) the critical conicity 0.869 exceeds the rigid profiles' largest
/// lambda_eq (0.712 at 0.3 mm), so the rigid geometry has no cycle (no
/// harmonic balance) and a KEC with a 0.02/0.01 mm tread zone decays, but
/// the default zone (clipped at the centre: the load moves between the two
/// tread points over |y| = 0.07..0.23 mm) holds 0.323 mm. elastic-2 decays
/// there too (`railkec run` of the wheelset-on-springs scenario,
/// docs/assumptions.md).
#[test]
fn default_tread_zone_makes_a_low_speed_cycle_the_rigid_geometry_has_not() {
    let (table, clt) = s1002_table();
    let ws = wheelset_from_table(&table, &EquivalentProfileOptions::default());
    let v = 0.45 * s1002_reference_speed(&ws, &clt);
    assert!(predicted_amplitude(&ws, &clt, v).is_none());
    let peak_rigid = [0.25e-3, 0.3e-3, 0.35e-3, 0.4e-3]
        .map(|a| wheel_rail::conicity::equivalent_conicity_clt(&clt, a).unwrap())
        .into_iter()
        .fold(0.0, f64::max);
    let crit = s1002_linear(&ws, 0.1).critical_conicity(v);
    eprintln!("0.45 V_ref = {v:.2} m/s: critical conicity {crit:.3}, rigid peak {peak_rigid:.3}");
    assert!(crit > peak_rigid);
    let default = run(&ws, v, 3e-3, 10.0).peak(8.0, 10.0);
    let tiny = run(
        &wheelset_from_table(&table, &lengths(0.02e-3, 0.01e-3)),
        v,
        3e-3,
        10.0,
    )
    .peak(8.0, 10.0);
    eprintln!(
        "default zone {:.4} mm, 0.02/0.01 mm zone {:.4} mm",
        default * 1e3,
        tiny * 1e3
    );
    assert!(default > 0.25e-3, "default: {default}");
    assert!(tiny < 1e-6, "tiny zone: {tiny}");

    // The same short zone on the tread jump only
    // (`TwoPointRegularization::tread_jump_lengths`, scenario fields
    // `tread_forbidden_transition_mm`, `tread_approach_transition_mm`): the
    // flange jumps keep their Table 2 zones, and the low-speed cycle goes.
    let mut o = EquivalentProfileOptions::default();
    o.regularization.tread_jump_lengths = Some((0.02e-3, 0.01e-3));
    let p_def = EquivalentProfile::build(&table, Side::Right, &EquivalentProfileOptions::default())
        .unwrap();
    let p_tread = EquivalentProfile::build(&table, Side::Right, &o).unwrap();
    let (z_def, z_tread) = (
        EquivalentProfileOptions::default()
            .regularization
            .zones(&p_def)
            .unwrap(),
        o.regularization.zones(&p_tread).unwrap(),
    );
    let jumps = p_tread.jumps();
    assert_eq!(jumps.len(), z_tread.len());
    let mut tread_jumps = 0;
    for ((j, a), b) in jumps.iter().zip(&z_def).zip(&z_tread) {
        if contact_kec::regularization::is_tread_jump(j) {
            tread_jumps += 1;
            assert!(
                (b.forbidden_length - 0.02e-3 * b.scale).abs() < 1e-15 && b.scale == 1.0,
                "tread jump at y = {:.3} mm: zone {:.4} mm, scale {}",
                j.y * 1e3,
                b.forbidden_length * 1e3,
                b.scale
            );
        } else {
            assert_eq!(a, b, "flange jump at y = {:.3} mm changed", j.y * 1e3);
        }
    }
    assert_eq!(
        tread_jumps, 1,
        "S1002/UIC60 has one tread jump per side (0.23 mm)"
    );
    let tread_only = run(&wheelset_from_table(&table, &o), v, 3e-3, 10.0).peak(8.0, 10.0);
    eprintln!(
        "tread-jump-only 0.02/0.01 mm zone {:.4} mm",
        tread_only * 1e3
    );
    assert!(tread_only < 1e-6, "tread-jump-only zone: {tread_only}");
}

/// Diagnostics (`cargo test --release -p contact-kec --test limit_cycle --
/// --ignored explore --nocapture`; `LC_SPEEDS` fractions of V_crit, `LC_T`
/// run length s, `LC_DBAR`, `LC_DHAT`, `LC_ROUND` mm, `LC_NOCLIP`).
#[test]
#[ignore = "diagnostic runs"]
fn explore() {
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (table, clt) = s1002_table();
    let mut o = EquivalentProfileOptions::default();
    o.regularization.forbidden_length = env("LC_DBAR", 1.0) * 1e-3;
    o.regularization.approach_length = env("LC_DHAT", 0.5) * 1e-3;
    o.rounding_length = env("LC_ROUND", 1.0) * 1e-3;
    o.regularization.clip_at_centre = std::env::var("LC_NOCLIP").is_err();
    let ws = wheelset_from_table(&table, &o);
    for a in [0.05, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0, 2.0, 3.0] {
        eprintln!(
            "A {a} mm: lambda_eq rigid {:.3}",
            wheel_rail::conicity::equivalent_conicity_clt(&clt, a * 1e-3).unwrap()
        );
    }
    let lin = s1002_linear(
        &ws,
        wheel_rail::conicity::equivalent_conicity_clt(&clt, 3e-3).unwrap(),
    );
    let vc = lin.critical_speed();
    eprintln!("S1002 centred: {lin:?}: V_crit {vc:.2} m/s");
    let y0 = env("LC_Y0", 3.0) * 1e-3;
    let speeds = std::env::var("LC_SPEEDS")
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|_| vec![0.6, 0.8, 0.9]);
    let t_end = env("LC_T", 20.0);
    for f in speeds {
        let r = run(&ws, f * vc, y0, t_end);
        eprintln!(
            "{f} V_crit = {:.2} m/s: peak {:.3} / {:.3} / {:.3} mm at {:.0}-{:.0} / {:.0}-{:.0} / {:.0}-{:.0} s, {:.2} Hz; lambda_crit {:.3}",
            f * vc,
            r.peak(0.0, 0.25 * t_end) * 1e3,
            r.peak(0.5 * t_end, 0.75 * t_end) * 1e3,
            r.peak(0.75 * t_end, t_end) * 1e3,
            0.0,
            0.25 * t_end,
            0.5 * t_end,
            0.75 * t_end,
            0.75 * t_end,
            t_end,
            r.frequency(0.5 * t_end, t_end),
            lin.critical_conicity(f * vc)
        );
        if f < 1.0 {
            eprintln!(
                "    harmonic balance {:?} mm",
                predicted_amplitude(&ws, &clt, f * vc).map(|a| a * 1e3)
            );
        }
    }
}
