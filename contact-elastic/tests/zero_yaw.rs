//! Zero yaw, quasi-static load: the elastic contact against the rigid planar
//! contact solver and the CLT of `wheel-rail` (an independent method: a
//! vertical-gap scan of the planar profiles with rigid contact).

mod common;

use contact_elastic::{NormalLaw, WheelsetMotion, WheelsetPose3d};
use wheel_rail::builtin;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::{PlacementParams, Side};
use wheel_rail::planar::WheelRailPair;

const LOAD: f64 = 1e5; // axle load, N

/// Max over both wheels of |elastic - CLT| for the deepest patch at
/// lateral offset `y`, with the penetration: `(d wheel_y, d rail_y, d angle,
/// angle tolerance scale, delta)`.
fn deviations(law: NormalLaw, y: f64) -> Vec<(f64, f64, f64, f64, f64)> {
    let pair = common::pair();
    let pc = pair.solve(y).unwrap();
    let mut c = common::contact(law, false);
    let z0 = 0.46 + pc.pose.z - law.static_penetration(LOAD / 2.0);
    let (z, _roll) = common::equilibrium(&mut c, y, 0.0, LOAD, z0, pc.pose.roll);
    let r = *c.last();
    // The wheelset sinks by about delta / cos(angle) below the rigid pose.
    let sink = Side::BOTH
        .iter()
        .map(|&s| {
            let g = r.zones.side(s).deepest().unwrap();
            g.penetration / g.angle.cos()
        })
        .fold(0.0, f64::max);
    assert!(
        (z - (0.46 + pc.pose.z)).abs() < 1.5 * sink,
        "height {} vs CLT {} (sink {sink})",
        z,
        0.46 + pc.pose.z
    );
    let mut out = Vec::new();
    for side in Side::BOTH {
        let s = pc.side(side);
        let deepest = r.zones.side(side).deepest().unwrap();
        assert_eq!(
            r.zones.side(side).touching_count(),
            1,
            "single-point contact expected on {side:?} at y = {y}"
        );
        let d = deepest.penetration;
        out.push((
            (deepest.wheel_y - s.wheel_y).abs(),
            (deepest.rail_y - s.rail_y).abs(),
            (deepest.angle - s.angle).abs(),
            s.wheel_curvature.abs() + s.rail_curvature.abs(),
            d,
        ));
    }
    out
}

/// Contact positions and angles converge to the CLT's linearly in the
/// penetration: the elastic contact point of a pose that carries the load is
/// the rigid one shifted by O(delta) along the profiles (the deepest point of
/// two overlapping convex curves lies within a few delta of their touching
/// point for these curvature ratios), and the angle by that shift times the
/// profile curvature. The tolerance is therefore 3 delta on positions and
/// 3 delta (|k_w| + |k_r|) + 1e-6 rad on the angle, with delta = (W/(2 k_h))^(2/3)
/// ~ 14 um for elastic-2 at a 100 kN axle load; and the error ratio between
/// k_h = 1e12 and 1e14 must be the penetration ratio (first-order convergence).
#[test]
fn contact_points_and_angles_agree_with_the_clt() {
    for y_mm in [-9.0, -3.0, 3.0, 6.0, 9.0, 11.0] {
        let y = y_mm * 1e-3;
        let e2 = deviations(NormalLaw::ELASTIC_2, y);
        for &(dw, dr, da, kappa, d) in &e2 {
            assert!(
                dw < 3.0 * d,
                "y = {y_mm} mm: wheel position off by {dw} m (delta {d} m)"
            );
            assert!(
                dr < 3.0 * d,
                "y = {y_mm} mm: rail position off by {dr} m (delta {d} m)"
            );
            assert!(
                da < 3.0 * d * kappa + 1e-6,
                "y = {y_mm} mm: angle off by {da} rad (delta {d} m, curvatures {kappa} 1/m)"
            );
        }
        let stiff = deviations(NormalLaw::new(1e14, 0.0).unwrap(), y);
        for (a, b) in e2.iter().zip(&stiff) {
            let ratio_err = a.0 / b.0;
            let ratio_pen = a.4 / b.4;
            assert!(
                (ratio_err / ratio_pen - 1.0).abs() < 0.3,
                "y = {y_mm} mm: error ratio {ratio_err} vs penetration ratio {ratio_pen}: not first order"
            );
        }
    }
}

/// The second zone appears where the CLT jumps. S1002/UIC60 jumps on the
/// left wheel at y = 4.99 mm from the tread (wheel y = -17.7 mm, 0.127 rad)
/// to the flange root (-28.6 mm, 0.300 rad), two separate gap minima: the
/// elastic model must show the second zone touching from slightly before the
/// jump (the wheelset sinks by delta, so a vertical gap of about 1.5 delta
/// (heavier outer wheel) closes early, over the lateral motion
/// 1.5 delta / (tan 0.300 - tan 0.127)), with both zones touching just after
/// it.
///
/// (The later CLT jump at 6.26 mm, 0.758 -> 1.22 rad, crosses the flange root
/// arc, which has the same 13 mm radius as the UIC60 gauge corner: the
/// surfaces are conformal there, the rigid contact sweeps the arc at once,
/// and the elastic contact point moves through it continuously inside one
/// zone; docs/assumptions.md.)
#[test]
fn second_zone_appears_at_the_clt_jump() {
    let pair = common::pair();
    let clt = ContactLookupTable::build(&pair, 0.0, 0.008, 1e-3).unwrap();
    let jump = clt
        .jumps()
        .iter()
        .find(|j| j.side == Side::Left && j.y > 0.004 && j.y < 0.0055)
        .expect("the S1002/UIC60 tread-root jump");
    let y_j = jump.y;
    let (a0, a1) = (jump.before().angle, jump.after().angle);
    let law = NormalLaw::ELASTIC_2;
    let mut c = common::contact(law, false);
    let rails = RailIrregularitySample::default();
    let delta = law.static_penetration(LOAD / 2.0);
    let window = 1.5 * delta / (a1.tan() - a0.tan());
    let step = 5e-6;
    let mut first = None;
    let mut y = y_j - 2.0 * window;
    let pc0 = pair.solve(y).unwrap();
    let (mut z, mut roll) = (0.46 + pc0.pose.z - delta, pc0.pose.roll);
    let mid = 0.5 * (a0 + a1);
    while y < y_j + 0.05e-3 {
        (z, roll) = common::equilibrium(&mut c, y, 0.0, LOAD, z, roll);
        let pose = WheelsetPose3d {
            y,
            z,
            roll,
            yaw: 0.0,
        };
        let r = *c
            .evaluate_in_place(&pose, &rails, &WheelsetMotion::default())
            .unwrap();
        let second = r.side_patches(Side::Left).any(|p| p.geometry.angle > mid);
        if second && first.is_none() {
            first = Some(y);
        }
        if first.is_some() {
            assert!(second, "the second zone stays in contact (y = {y})");
        }
        if y > y_j + step {
            assert_eq!(
                r.side_patches(Side::Left).count(),
                2,
                "two-point contact just after the jump (y = {y})"
            );
        }
        y += step;
    }
    let y_first = first.expect("the second zone must appear");
    assert!(
        y_first <= y_j + step && y_j - y_first <= window + step,
        "second zone appears at {:.4} mm, CLT jump at {:.4} mm (window {:.4} mm)",
        y_first * 1e3,
        y_j * 1e3,
        window * 1e3
    );
}

/// The resting wheelset on straight track: the Hertz forces of the found
/// penetrations (Table 3's k_h) carry the weight; with single-point contact each wheel penetrates
/// delta = (W / (2 k_h cos(gamma)))^(2/3), i.e. (W/(2 k_h))^(2/3) up to the
/// cosine of the tread contact angle (gamma = 24 mrad: 2e-4 relative).
#[test]
fn resting_wheelset_carries_its_weight() {
    let weight = 1109.0 * 9.81; // the paper's wheelset (Sect. 7.1)
    let rigid = WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
    .solve(0.0)
    .unwrap();
    // Paper Table 3: k_h = 1e12 (type 2) and 1e10 N/m^1.5 (type 1).
    for (law, points, table3_k_h) in [
        (NormalLaw::ELASTIC_2, 1, 1e12),
        (NormalLaw::ELASTIC_1, 2, 1e10),
    ] {
        let mut c = common::contact(law, true);
        let z0 = 0.46 + rigid.pose.z - law.static_penetration(weight / 2.0);
        let (z, roll) = common::equilibrium(&mut c, 0.0, 0.0, weight, z0, 0.0);
        let rails = RailIrregularitySample::default();
        let pose = WheelsetPose3d {
            y: 0.0,
            z,
            roll,
            yaw: 0.0,
        };
        let r = *c
            .evaluate_in_place(&pose, &rails, &WheelsetMotion::default())
            .unwrap();
        // Independent of the element's force assembly (the equilibrium above
        // solved for its force.z): the Hertz law of Eq. 14 at rest, with
        // Table 3's k_h typed here, from the penetrations and normals the
        // search found, projected on the vertical, carries the weight. The
        // penetrations are the effective ones (search module docs,
        // "Persistence"): at elastic-1 the two tread zones of the centred
        // wheelset are connected (a saddle inside the overlap), and each
        // carries the Hertz force of its depth less its share of the saddle.
        let k_h = table3_k_h;
        let hertz_z: f64 = r
            .patches()
            .map(|p| k_h * p.geometry.effective_penetration.powf(1.5) * p.geometry.normal.z)
            .sum();
        assert!(
            (hertz_z / weight - 1.0).abs() < 1e-6,
            "Hertz law from the found penetrations: vertical {hertz_z} N vs weight {weight} N"
        );
        for p in r.patches() {
            assert!(
                (p.normal_force / (k_h * p.geometry.effective_penetration.powf(1.5)) - 1.0).abs()
                    < 1e-12,
                "patch normal force {} vs k_h delta^1.5",
                p.normal_force
            );
        }
        assert!(
            r.force.y.abs() < 1e-6 * weight,
            "symmetric: no lateral force"
        );
        assert!(roll.abs() < 1e-12);
        for side in Side::BOTH {
            assert_eq!(r.side_patches(side).count(), points, "k_h = {}", law.k_h);
        }
        if points == 1 {
            for p in r.patches() {
                let g = &p.geometry;
                let exact = (weight / (2.0 * law.k_h * g.angle.cos())).powf(2.0 / 3.0);
                let spec = (weight / (2.0 * law.k_h)).powf(2.0 / 3.0);
                assert!(
                    (g.penetration / exact - 1.0).abs() < 1e-6,
                    "{} vs {exact}",
                    g.penetration
                );
                let cos_effect = (2.0 / 3.0) * (1.0 / g.angle.cos() - 1.0);
                assert!((g.penetration / spec - 1.0).abs() < cos_effect + 1e-6);
            }
        } else {
            // S1002/UIC60 centred is nearly two-point (the second gap minimum at
            // wheel y = -7.7 mm is 8 um above the rail): elastic-1's 66 um
            // overlap reaches it. The larger share stays on the tread.
            for side in Side::BOTH {
                let mut it = r.side_patches(side);
                let (a, b) = (it.next().unwrap(), it.next().unwrap());
                assert!(a.geometry.wheel_y > b.geometry.wheel_y && a.normal_force > b.normal_force);
            }
        }
    }
}
