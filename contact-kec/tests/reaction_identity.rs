//! Issue 17 part 1, lower level: outside the regularised zones and the kink
//! rounding windows, the Eq. 11 real-point normal forces reproduce the KEC
//! constraint's whole planar reaction, lateral included; inside a forbidden
//! zone the paper's Eq. 11/12 forces do not (they keep z and roll only) and
//! the `Reaction` split does. S1002 on UIC60 1:40 from wheel-rail's CLT.
//!
//! The multipliers are any that the engine can produce: the KEC extras
//! s^lk, s^rk carry no mass and no applied force, so the reaction on them
//! vanishes, `lambda_0 (1 + roll f'_l) + lambda_1 (roll - f'_l) = 0` (and the
//! same for the right wheel with lambda_2, lambda_3): two free loads, here the
//! wheels' vertical multipliers. Why the identity holds: the real normal
//! forces at real contact points do no work along the allowed motion
//! (rigid rolling contact), nor does the ideal constraint's reaction; both
//! lie in the plane orthogonal to the allowed motion's tangent (y, z, roll),
//! and Eq. 11 makes them agree in z and roll, hence also in y.

use std::sync::OnceLock;

use contact_kec::planar::table_from_clt;
use contact_kec::{
    EquivalentProfile, EquivalentProfileOptions, KecState, KecWheelset, NewtonOptions,
    RailIrregularity, Side, TwoPointSplit, WheelsetReaction,
};
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

fn wheelset() -> &'static KecWheelset {
    static W: OnceLock<KecWheelset> = OnceLock::new();
    W.get_or_init(|| {
        let pair = WheelRailPair::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap();
        let clt = ContactLookupTable::build(&pair, -8e-3, 8e-3, 0.02e-3).unwrap();
        let table = table_from_clt(&clt, pair.placement()).unwrap();
        let o = EquivalentProfileOptions::default();
        KecWheelset::new(
            EquivalentProfile::build(&table, Side::Left, &o).unwrap(),
            EquivalentProfile::build(&table, Side::Right, &o).unwrap(),
        )
        .unwrap()
    })
}

/// Where a wheel's s^k lies: 0 clean (tabulated contact, no rounding),
/// 1 in a kink rounding window (margin 0.02 mm), 2 in a forbidden
/// (two-point) zone, 3 in an approach zone.
fn region(ws: &KecWheelset, side: Side, s: f64) -> u8 {
    let p = ws.profile(side);
    for z in p.zones() {
        let x = z.toward_tread * (s - z.s_jump);
        if (0.0..=z.forbidden_length).contains(&x) {
            return 2;
        }
        if (0.0..=z.forbidden_length + z.approach_length).contains(&x) {
            return 3;
        }
    }
    if p.kinks()
        .iter()
        .any(|k| (s - k.s_k).abs() <= k.half_width + 2e-5)
    {
        return 1;
    }
    0
}

/// Multipliers with no reaction on the extras, from the vertical ones.
fn multipliers(ws: &KecWheelset, x: &KecState, l1: f64, l3: f64) -> [f64; 4] {
    let pl = ws.left().eval(x.s_left);
    let pr = ws.right().eval(x.s_right);
    let l0 = -l1 * (x.roll - pl.df) / (1.0 + x.roll * pl.df);
    let l2 = -l3 * (x.roll - pr.df) / (1.0 + x.roll * pr.df);
    [l0, l1, l2, l3]
}

fn reaction(ws: &KecWheelset, x: &KecState, lambda: &[f64; 4]) -> WheelsetReaction {
    let pl = ws.left().eval(x.s_left);
    let pr = ws.right().eval(x.s_right);
    WheelsetReaction::from_multipliers(lambda, x, pl.f, pr.f, ws.r0(), ws.lateral_datum())
}

struct Sample {
    y: f64,
    regions: (u8, u8),
    /// Relative lateral error of the paper's forces, |error| / |vertical reaction|.
    paper: f64,
    /// The same for the `Reaction` split.
    split: f64,
    /// Relative lateral error of `Reaction` (lateral, vertical, roll residuals).
    split_residual: f64,
    /// |reaction . tangent| / |reaction| (ideal constraint: 0).
    work: f64,
}

fn scan() -> Vec<Sample> {
    let ws = wheelset();
    let irr = RailIrregularity::default();
    let w = 1109.0 * 9.81;
    let mut out = Vec::new();
    for dir in [1.0, -1.0] {
        let mut x = ws.initial_guess(0.0);
        for k in 0..=1500 {
            let y = dir * (7.5e-3 * k as f64 / 1500.0 + 0.37e-6);
            ws.solve_in_place(y, &irr, &mut x, &NewtonOptions::default())
                .unwrap();
            let t = ws.tangent(&x).unwrap();
            // Two load distributions: even, and 30 % more on the right wheel.
            for share in [0.5, 0.65] {
                let lambda = multipliers(ws, &x, -(1.0 - share) * w, -share * w);
                let r = reaction(ws, &x, &lambda);
                let work = (r.lateral + r.vertical * t.zbar + r.roll * t.roll).abs()
                    / (r.lateral.hypot(r.vertical).hypot(r.roll / ws.r0()));
                let paper = ws
                    .normal_forces_split(&x, &r, TwoPointSplit::Paper)
                    .unwrap();
                let split = ws
                    .normal_forces_split(&x, &r, TwoPointSplit::Reaction)
                    .unwrap();
                // Reaction split: vertical and roll of the applied forces.
                let vertical = |n: &contact_kec::KecNormalForces| {
                    [&n.left, &n.right]
                        .iter()
                        .map(|w| {
                            let rot = |v: nalgebra::Vector2<f64>| {
                                let (sn, cs) = x.roll.sin_cos();
                                sn * v.x + cs * v.y
                            };
                            w.tread * rot(w.tread_point.normal)
                                + w.flange * rot(w.flange_point.normal)
                        })
                        .sum::<f64>()
                };
                let split_residual = ((split.applied_torque - r.roll).abs() / ws.r0())
                    .max((vertical(&split) - r.vertical).abs())
                    .max(split.lateral_error().abs())
                    / r.vertical.abs();
                out.push(Sample {
                    y,
                    regions: (
                        region(ws, Side::Left, x.s_left),
                        region(ws, Side::Right, x.s_right),
                    ),
                    paper: paper.lateral_error().abs() / r.vertical.abs(),
                    split: split.lateral_error().abs() / r.vertical.abs(),
                    split_residual,
                    work,
                });
            }
        }
    }
    out
}

#[test]
fn real_point_forces_reproduce_the_lateral_reaction_outside_the_zones() {
    let samples = scan();
    let worst = |f: &dyn Fn(&Sample) -> bool, g: &dyn Fn(&Sample) -> f64| {
        samples
            .iter()
            .filter(|s| f(s))
            .map(|s| (g(s), s.y))
            .fold((0.0f64, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    // Tread and root (the flank beyond the 6.26 mm jump is checked apart).
    let clean = |s: &Sample| s.regions == (0, 0) && s.y.abs() < 6.2e-3;
    let flank = |s: &Sample| s.regions == (0, 0) && s.y.abs() >= 6.2e-3;
    let in_zone = |s: &Sample| s.regions.0 == 2 || s.regions.1 == 2;
    let rounded = |s: &Sample| s.regions.0 == 1 || s.regions.1 == 1;
    let n_clean = samples.iter().filter(|s| clean(s)).count();
    let (clean_err, clean_y) = worst(&clean, &|s| s.paper);
    let (zone_err, zone_y) = worst(&in_zone, &|s| s.paper);
    let (round_err, round_y) = worst(&rounded, &|s| s.paper);
    let (flank_err, flank_y) = worst(&flank, &|s| s.paper);
    let far_flank = |s: &Sample| flank(s) && s.y.abs() >= 7.0e-3;
    let (far_err, far_y) = worst(&far_flank, &|s| s.paper);
    let (split_err, _) = worst(&in_zone, &|s| s.split_residual);
    let (work, work_y) = worst(&|_| true, &|s| s.work);
    eprintln!(
        "lateral error / vertical reaction: clean {clean_err:.2e} (y {:.3} mm, {n_clean} samples), \
         rounding windows {round_err:.3} (y {:.3} mm), forbidden zones {zone_err:.3} (y {:.3} mm); \
         flank {flank_err:.2e} (y {:.3} mm), flank beyond 7 mm {far_err:.2e} (y {:.3} mm); \
         Reaction split residual in the zones {split_err:.2e}; reaction . tangent {work:.2e} (y {:.3} mm)",
        clean_y * 1e3,
        round_y * 1e3,
        zone_y * 1e3,
        flank_y * 1e3,
        far_y * 1e3,
        work_y * 1e3
    );
    assert!(n_clean > 1000, "only {n_clean} clean samples");
    // The multipliers are an ideal constraint's reaction (no work along the
    // allowed motion), to the Newton and tangent accuracy.
    assert!(work < 1e-9, "reaction . tangent {work:e} at y {work_y}");
    // The identity: real-point forces from the table's interpolated normals
    // (angle error below 1e-6 rad at this table step, see
    // `max_adjacent_normal_step`), so 1e-5 of the load.
    assert!(
        clean_err < 1e-5,
        "outside the zones the lateral sum of the Eq. 11 forces misses the reaction by {clean_err:e} of the load at y = {clean_y}"
    );
    // Inside a forbidden zone it does not hold (the Eq. 11 force acts at
    // the fictitious point's normal): the test can tell the two apart.
    assert!(
        zone_err > 0.1,
        "forbidden zone: lateral error only {zone_err} of the load"
    );
    // The Reaction split reproduces lateral, vertical and roll everywhere
    // a wheel is two-point.
    let (split_zone, _) = worst(&in_zone, &|s| s.split);
    assert!(
        split_zone < 1e-9,
        "Reaction split lateral error {split_zone:e} in the zones"
    );
    assert!(
        split_err < 1e-9,
        "Reaction split residual {split_err:e} in the zones"
    );
    // On the flank the table's f^k crosses S1002's E|F section join, a
    // curvature jump of the wheel that the jump search does not see (the
    // contact moves continuously): z(y) has a slope kink there that f^k's
    // C1 interpolation smears over neighbouring samples (docs/assumptions.md,
    // "f^k representation": 1e-6 m in z). The identity is off there; kept
    // visible: the worst flank sample must be at that join (6.38-6.45 mm),
    // and it fades to the table's accuracy beyond 7 mm.
    assert!(
        (6.38e-3..6.45e-3).contains(&flank_y.abs()),
        "worst flank lateral error {flank_err:e} at y = {flank_y}, not at the E|F join"
    );
    assert!(
        far_err < 1e-4,
        "flank beyond 7 mm: lateral error {far_err:e} of the load at y = {far_y}"
    );
}

/// Bad creep settings are an error naming the field, not a panic.
#[test]
fn creep_settings_name_the_bad_field() {
    use contact_kec::CreepSettings;
    use wheel_rail::creep::{PolachCreep, PolachParameters};
    let ok =
        CreepSettings::steel(PolachCreep::new(PolachParameters::constant_friction(0.3)).unwrap());
    assert!(ok.validate().is_ok());
    for (field, s) in [
        (
            "min_relative_lateral_curvature",
            CreepSettings {
                min_relative_lateral_curvature: 0.0,
                ..ok
            },
        ),
        (
            "min_speed",
            CreepSettings {
                min_speed: f64::NAN,
                ..ok
            },
        ),
    ] {
        let e = s.validate().expect_err(field).to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}
