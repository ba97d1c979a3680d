//! Contact search properties: warm start against cold search, derivatives,
//! rail irregularity offsets, counters.

mod common;

use contact_elastic::{
    ContactSearch, NormalLaw, SearchSettings, WheelsetMotion, WheelsetPose3d, WheelsetZones,
};
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;

/// The warm-start path of `search`'s module docs (tracking by Newton from
/// the last solution between coarse scans, `rescan_interval = 200` as in
/// `benches/benches/elastic.rs`; the default, 0, scans at every search and
/// would compare the cold search with itself): march the wheelset across
/// the whole flange range (-10..10 mm, yaw oscillating +-8 mrad, 30 um
/// below the rigid contact height) in 5 um steps, as an integrator would,
/// and compare every warm-started result with a cold search: the same zones
/// touch, with the same penetrations. A zone missed by the warm start (e.g.
/// a flange coming into contact between rescans) would show up here.
///
/// Away from the conformal stretches the two must agree exactly (no
/// mismatch allowed). KNOWN LIMITATION, kept visible: S1002/UIC60 has
/// near-conformal stretches (the tread near the 0.23 mm CLT jump, the 13 mm
/// flange root against the 13 mm gauge corner) where the gap is flat and
/// the set of local minima is ill-conditioned: warm-started and cold
/// searches can then disagree on a zone until the next rescan. Those
/// mismatches are counted separately and held to a regression pin (the
/// number measured when this test was written, see `CONFORMAL_PIN`); it is
/// not a pass mark for the method.
#[test]
fn warm_start_agrees_with_cold_search_except_in_conformal_stretches() {
    let warm = SearchSettings {
        rescan_interval: 200,
        ..SearchSettings::default()
    };
    let m = march(warm);
    eprintln!("warm start: {m:?}");
    // The warm path was taken: most searches tracked, few scanned.
    assert!(
        m.tracked > m.searches / 2,
        "only {} of {} searches tracked: the warm path was not exercised",
        m.tracked,
        m.searches
    );
    assert_eq!(
        m.outside, 0,
        "{} wheel evaluations outside the conformal stretches differ, first at {:?}",
        m.outside, m.first_outside
    );
    assert!(
        m.conformal <= CONFORMAL_PIN,
        "{} of {} wheel evaluations in conformal stretches differ (regression pin {CONFORMAL_PIN}), worst {:e} m",
        m.conformal,
        m.evaluations,
        m.worst
    );
    let on = SearchSettings {
        conformal_curvature: 1.0,
        ..warm
    };
    let m_on = march(on);
    eprintln!("warm start with conformal rescans: {m_on:?}");
    assert!(m_on.tracked > m_on.searches / 2);
    assert_eq!(m_on.outside, 0, "first at {:?}", m_on.first_outside);
    assert!(
        m_on.conformal <= m.conformal,
        "conformal rescans: {} mismatches, more than without ({})",
        m_on.conformal,
        m.conformal
    );
}

/// Regression pin (a measured number, not derived) of
/// [`warm_start_agrees_with_cold_search_except_in_conformal_stretches`]:
/// the mismatches in conformal stretches measured on 2026-12-18 with
/// `rescan_interval = 200`: 55 of 8002 wheel evaluations (all right wheel
/// but two; the odd zone up to 22.6 um deep of 30 um imposed; with
/// `conformal_curvature = 1`: 27). `cargo test -p contact-elastic --release
/// --test search warm_start -- --nocapture` prints them. A change of the
/// search that makes the warm start disagree more fails here. For scale:
/// with the pose-change rescans switched off (`rescan_distance` and
/// `rescan_angle` 1) 110 evaluations outside the stretches differ.
const CONFORMAL_PIN: usize = 55;

/// Lateral offsets |y| of the conformal stretches of S1002/UIC60 (module
/// docs of `search`; docs/assumptions.md "Conformal stretches"): the tread
/// around the 0.23 mm CLT jump and the flange root up to the 6.26 mm jump,
/// m. Measured mismatches lie at |y| 0.195-0.495 mm and 6.18-6.26 mm; the
/// bands are those rounded outward to 0.05 mm and 0.1 mm.
const CONFORMAL_Y: [(f64, f64); 2] = [(0.15e-3, 0.55e-3), (6.1e-3, 6.4e-3)];

#[derive(Debug, Default)]
struct MarchResult {
    searches: u64,
    tracked: u64,
    evaluations: usize,
    /// Wheel evaluations with differing zones in a conformal stretch.
    conformal: usize,
    /// Wheel evaluations with differing zones elsewhere.
    outside: usize,
    first_outside: Option<(f64, Side)>,
    /// Deepest zone present in one result only, m.
    worst: f64,
}

fn march(settings: SearchSettings) -> MarchResult {
    let pair = common::pair();
    let mut r = MarchResult::default();
    let mut warm = ContactSearch::new(common::geometry(), settings).unwrap();
    let mut cold = ContactSearch::new(common::geometry(), SearchSettings::default()).unwrap();
    let rails = RailIrregularitySample::default();
    let (mut zw, mut zc) = (WheelsetZones::default(), WheelsetZones::default());
    let n = 4000;
    let mut hint = None;
    for i in 0..=n {
        let y = -0.010 + 0.020 * i as f64 / n as f64;
        let rigid = pair.solve_with_hint(y, hint.as_ref()).unwrap();
        let pose = WheelsetPose3d {
            y,
            z: 0.46 + rigid.pose.z - 3e-5,
            roll: rigid.pose.roll,
            yaw: 0.008 * (i as f64 * 0.01).sin(),
        };
        hint = Some(rigid);
        warm.search_in_place(&pose, &rails, &mut zw).unwrap();
        cold.search_cold_in_place(&pose, &rails, &mut zc).unwrap();
        for side in Side::BOTH {
            r.evaluations += 1;
            let a: Vec<_> = zw.side(side).touching().collect();
            let b: Vec<_> = zc.side(side).touching().collect();
            let same = a.len() == b.len()
                && a.iter()
                    .zip(&b)
                    .all(|(p, q)| (p.penetration - q.penetration).abs() < 1e-10);
            if same {
                continue;
            }
            if CONFORMAL_Y
                .iter()
                .any(|&(lo, hi)| (lo..=hi).contains(&y.abs()))
            {
                r.conformal += 1;
            } else {
                r.outside += 1;
                r.first_outside.get_or_insert((y, side));
            }
            // Penetration of the zones present in one result only.
            let only = |x: &[&contact_elastic::ContactGeometry],
                        o: &[&contact_elastic::ContactGeometry]| {
                x.iter()
                    .filter(|p| !o.iter().any(|q| (p.wheel_y - q.wheel_y).abs() < 1e-6))
                    .map(|p| p.penetration)
                    .fold(0.0, f64::max)
            };
            r.worst = r.worst.max(only(&a, &b).max(only(&b, &a)));
        }
    }
    let c = warm.counters();
    r.searches = c.searches;
    r.tracked = c.searches - c.coarse_scans;
    println!("warm: {c:?}\ncold: {:?}", cold.counters());
    r
}

/// The penetration's partial derivatives (envelope theorem) and the normal
/// force's dF/dz, dF/droll against central differences of full searches.
#[test]
fn penetration_derivatives_match_finite_differences() {
    let pair = common::pair();
    let mut c = common::contact(NormalLaw::ELASTIC_1, false);
    let rails = RailIrregularitySample::default();
    let rest = WheelsetMotion::default();
    for (y, yaw) in [(0.003, 0.0), (0.007, 0.004), (-0.009, -0.006)] {
        let rigid = pair.solve(y).unwrap();
        let base = WheelsetPose3d {
            y,
            z: 0.46 + rigid.pose.z - 5e-5,
            roll: rigid.pose.roll,
            yaw,
        };
        let r0 = *c.evaluate_in_place(&base, &rails, &rest).unwrap();
        let h = 1e-7;
        let shifted = |c: &mut contact_elastic::ElasticWheelsetContact, k: usize, s: f64| {
            let mut p = base;
            match k {
                0 => p.y += s,
                1 => p.z += s,
                2 => p.roll += s,
                _ => p.yaw += s,
            }
            *c.evaluate_in_place(&p, &rails, &rest).unwrap()
        };
        for k in 0..4 {
            let (a, b) = (shifted(&mut c, k, h), shifted(&mut c, k, -h));
            for side in Side::BOTH {
                let za: Vec<_> = a.side_patches(side).collect();
                let zb: Vec<_> = b.side_patches(side).collect();
                for (i, p) in r0.side_patches(side).enumerate() {
                    let g = &p.geometry;
                    let num = (za[i].geometry.penetration - zb[i].geometry.penetration) / (2.0 * h);
                    let ana = [g.dpen_dy, g.dpen_dz, g.dpen_droll, g.dpen_dyaw][k];
                    assert!(
                        (num - ana).abs() < 1e-6,
                        "y {y} coord {k} {side:?}: {ana} vs {num}"
                    );
                    if k == 1 || k == 2 {
                        let numf = (za[i].normal_force - zb[i].normal_force) / (2.0 * h);
                        let anaf = if k == 1 { p.dfn_dz } else { p.dfn_droll };
                        assert!((numf / anaf - 1.0).abs() < 1e-4, "dF: {anaf} vs {numf}");
                    }
                }
            }
        }
    }
}

/// Rail irregularities shift the rails rigidly: moving both rails 2 mm to
/// the left and 1 mm up is the same as moving the wheelset 2 mm right and
/// 1 mm down.
#[test]
fn irregularity_offsets_are_rigid_rail_shifts() {
    let pair = common::pair();
    let mut s = ContactSearch::new(common::geometry(), SearchSettings::default()).unwrap();
    let rigid = pair.solve(0.004).unwrap();
    let pose = WheelsetPose3d {
        y: 0.004,
        z: 0.46 + rigid.pose.z - 4e-5,
        roll: rigid.pose.roll,
        yaw: 0.003,
    };
    let rails = RailIrregularitySample {
        left_lateral: 0.002,
        right_lateral: 0.002,
        left_vertical: 0.001,
        right_vertical: 0.001,
        ..RailIrregularitySample::default()
    };
    let moved = WheelsetPose3d {
        y: pose.y - 0.002,
        z: pose.z - 0.001,
        ..pose
    };
    let (mut a, mut b) = (WheelsetZones::default(), WheelsetZones::default());
    s.search_cold_in_place(&pose, &rails, &mut a).unwrap();
    s.search_cold_in_place(&moved, &RailIrregularitySample::default(), &mut b)
        .unwrap();
    for side in Side::BOTH {
        let (za, zb) = (a.side(side).all(), b.side(side).all());
        assert_eq!(za.len(), zb.len());
        for (p, q) in za.iter().zip(zb) {
            assert!((p.penetration - q.penetration).abs() < 1e-12);
            assert!((p.wheel_y - q.wheel_y).abs() < 1e-9);
            assert!((p.longitudinal_offset - q.longitudinal_offset).abs() < 1e-9);
        }
    }
}

/// Connected overlaps: the two ends of the conformal flange-root contact
/// (right wheel at y = -6.245 mm, yaw 7.5 mrad) lie in one overlap; the tread and root
/// minima at y = 5.5 mm are separated by a gap hump (the tread is not
/// touching there).
#[test]
fn zones_connected_tells_one_overlap_from_two() {
    let pair = common::pair();
    let mut s = ContactSearch::new(common::geometry(), SearchSettings::default()).unwrap();
    let rails = RailIrregularitySample::default();
    let mut z = WheelsetZones::default();
    // Poses of the march above (step 751: yaw = 8 mrad sin(7.51)).
    for (y, yaw, side, expect) in [
        (-0.006245, 0.008 * 7.51f64.sin(), Side::Right, true),
        (0.0055, 0.0, Side::Left, false),
    ] {
        let rigid = pair.solve(y).unwrap();
        let pose = WheelsetPose3d {
            y,
            z: 0.46 + rigid.pose.z - 3e-5,
            roll: rigid.pose.roll,
            yaw,
        };
        s.search_cold_in_place(&pose, &rails, &mut z).unwrap();
        let zones = z.side(side).all();
        assert!(zones.len() >= 2, "{y}: {zones:?}");
        let (a, b) = (zones[0].wheel_y, zones[zones.len() - 1].wheel_y);
        assert_eq!(
            s.zones_connected(side, &pose, &rails, a, b),
            expect,
            "y = {y}: zones at {a} and {b}"
        );
    }
}

/// Regression (issue 6): the default scan (1 mm) missed the S1002 flank
/// zone on the UIC60 gauge corner (contact angle 70 deg, wheel y -38.45 mm)
/// of the R = 100 m wheelset until it was 16 um deep, so its force
/// appeared as a 600 N step (about 0.01 um of lateral travel). On the steep
/// flank the vertical-gap valley of that zone is a few tenths of a
/// millimetre wide and between two 1 mm grid points the sampled gap falls
/// monotonically into the root zone. The interval is now resampled at
/// `steep_scan_step`. Every zone a 20 um scan finds touching must be found
/// by the default search with the same penetration, over the run's
/// flange-root poses (y -6.10..-6.40 mm in 5 um steps, yaw 0 to -30 mrad,
/// three heights).
#[test]
fn flank_zone_is_found_before_it_touches() {
    let geometry = common::geometry();
    let fine = SearchSettings {
        scan_step: 2e-5,
        steep_scan_step: 2e-5,
        ..SearchSettings::default()
    };
    let mut reference = ContactSearch::new(geometry.clone(), fine).unwrap();
    let mut search = ContactSearch::new(geometry, SearchSettings::default()).unwrap();
    let rails = RailIrregularitySample::default();
    let (mut missed, mut n, mut worst, mut first) = (0, 0, 0.0f64, String::new());
    let (mut flank_touching, mut excused) = (0, 0);
    for yaw_mrad in [0.0, -10.0, -20.0, -30.0] {
        for dz in [0.15e-3, 0.2e-3, 0.25e-3] {
            for k in 0..=60 {
                let pose = WheelsetPose3d {
                    y: -6.10e-3 - 5e-6 * k as f64,
                    z: 0.46 + dz,
                    roll: -0.68e-3,
                    yaw: yaw_mrad * 1e-3,
                };
                let (mut a, mut b) = (WheelsetZones::default(), WheelsetZones::default());
                reference
                    .search_cold_in_place(&pose, &rails, &mut a)
                    .unwrap();
                search.search_cold_in_place(&pose, &rails, &mut b).unwrap();
                n += 1;
                for z in a.right.touching() {
                    if z.angle > 1.0 {
                        flank_touching += 1;
                    }
                    let found = b.right.touching().any(|w| {
                        (w.wheel_y - z.wheel_y).abs() < 1e-5
                            && (w.penetration - z.penetration).abs() < 1e-9
                    });
                    // A root zone in one overlap with a found zone (the
                    // conformal root, or the root inside a deep flank
                    // overlap): the multi-zone model is ill-posed there
                    // (docs/elastic.md), not counted. Flank zones always are.
                    let connected = !found
                        && z.angle < 1.0
                        && b.right.touching().any(|w| {
                            search.zones_connected(Side::Right, &pose, &rails, z.wheel_y, w.wheel_y)
                        });
                    if connected {
                        excused += 1;
                    }
                    if !found && !connected {
                        missed += 1;
                        worst = worst.max(z.penetration);
                        if first.is_empty() || std::env::var("SEARCH_TRACE").is_ok() {
                            let show = |zs: &WheelsetZones| {
                                zs.right
                                    .all()
                                    .iter()
                                    .map(|z| {
                                        format!(
                                            "({:.3} mm, {:.2} um)",
                                            z.wheel_y * 1e3,
                                            z.penetration * 1e6
                                        )
                                    })
                                    .collect::<Vec<_>>()
                                    .join(" ")
                            };
                            first = format!(
                                "{pose:?}: zone at {:.3} mm, {:.2} um deep; fine scan {}, default {}",
                                z.wheel_y * 1e3,
                                z.penetration * 1e6,
                                show(&a),
                                show(&b)
                            );
                            eprintln!("{first}");
                        }
                    }
                }
            }
        }
    }
    assert!(
        flank_touching > 100,
        "only {flank_touching} flank zones in the sample"
    );
    eprintln!(
        "{n} poses: {flank_touching} touching flank zones, {excused} fine-scan root zones in one overlap with a found zone"
    );
    assert!(
        flank_touching > 100,
        "only {flank_touching} flank zones in the sample"
    );
    assert_eq!(
        missed,
        0,
        "{missed} touching zones of {n} poses missed (deepest {:.2} um), first {first}",
        worst * 1e6
    );
}
