//! Planar contact geometry and CLT of S1002 on UIC60 1:40 (issue 2), checked
//! against an independent brute-force rigid computation, symmetry, tangency,
//! non-penetration and the check values of `../shared/notes` and
//! `../shared/profiles/README.md`.

use std::sync::OnceLock;

use proptest::prelude::*;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::conicity::equivalent_conicity_clt;
use wheel_rail::placement::{PlacementParams, Side, WheelsetPose};
use wheel_rail::planar::{PlanarContact, WheelRailPair};
use wheel_rail::{WheelRailError, builtin};

fn pair() -> &'static WheelRailPair {
    static P: OnceLock<WheelRailPair> = OnceLock::new();
    P.get_or_init(|| {
        WheelRailPair::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap()
    })
}

fn clt() -> &'static ContactLookupTable {
    static T: OnceLock<ContactLookupTable> = OnceLock::new();
    T.get_or_init(|| ContactLookupTable::build(pair(), -12e-3, 12e-3, 0.05e-3).unwrap())
}

// ---------------------------------------------------------------------------
// Independent oracle: the section formulas evaluated directly (no spline),
// the rail arcs from the README's published centres, dense point sampling,
// minimum vertical gap by sampling and bisection on the roll angle.
// ---------------------------------------------------------------------------

/// S1002 z (mm, down) straight from the EN 13715 formulas.
fn s1002_mm(y: f64) -> f64 {
    let circ =
        |yc: f64, zc: f64, r: f64, s: f64| zc + s * (r * r - (y - yc) * (y - yc)).max(0.0).sqrt();
    if y >= 32.15796 {
        1.364323640 - 0.066666667 * y
    } else if y >= -26.0 {
        let c = [
            0.0,
            -3.358537058e-02,
            1.565681624e-03,
            -2.810427944e-05,
            5.844240864e-08,
            -1.562379023e-08,
            5.309217349e-15,
            -5.957839843e-12,
            2.646656573e-13,
        ];
        c.iter().rev().fold(0.0, |a, k| a * y + k)
    } else if y >= -35.0 {
        let c = [
            -4.320221063e+03,
            -1.038384026e+03,
            -1.065501873e+02,
            -6.051367875,
            -2.054332446e-01,
            -4.169739389e-03,
            -4.687195829e-05,
            -2.252755540e-07,
        ];
        c.iter().rev().fold(0.0, |a, k| a * y + k)
    } else if y >= -38.426669071 {
        circ(-26.210665, 16.446, 13.0, -1.0)
    } else if y >= -39.764473993 {
        -93.576667419 - 2.747477419 * y
    } else if y >= -49.662510381 {
        circ(-58.558326413, 8.834924130, 20.0, 1.0)
    } else if y >= -62.764705882 {
        circ(-55.0, 16.0, 12.0, 1.0)
    } else {
        circ(-49.5, 9.519259302, 20.5, 1.0)
    }
}

/// UIC60 z (mm, down) from the README's table of centres and end points.
fn uic60_mm(y: f64) -> f64 {
    let a = y.abs();
    let circ = |yc: f64, zc: f64, r: f64| zc - (r * r - (a - yc) * (a - yc)).max(0.0).sqrt();
    if a <= 10.228 {
        circ(0.0, 300.0, 300.0)
    } else if a <= 26.0265 {
        circ(7.500533, 80.127896, 80.0)
    } else if a <= 35.999811 {
        circ(23.016030, 14.949147, 13.0)
    } else {
        14.299958 + (a - 35.999811) * (35.275334 - 14.299958) / (37.048580 - 35.999811)
    }
}

struct Oracle {
    /// Canted left rail in the track frame (Y increasing), m.
    rail: Vec<(f64, f64, f64)>, // (Y, Z, y_r)
    b0: f64,
    r0: f64,
}

impl Oracle {
    fn new() -> Self {
        let th = (1.0_f64 / 40.0).atan();
        let (s, c) = th.sin_cos();
        let h = 0.002;
        let n = (2.0 * 37.04858 / h) as usize;
        let pts: Vec<(f64, f64, f64)> = (0..=n)
            .map(|i| {
                let yr = -37.04858 + h * i as f64;
                let zr = -uic60_mm(yr);
                (c * yr - s * zr, s * yr + c * zr, yr)
            })
            .collect();
        let top = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        // Gauge point: first point from the gauge side above top - 14 mm.
        let k = pts.iter().position(|p| p.1 >= top - 14.0).unwrap();
        let (p0, p1) = (pts[k - 1], pts[k]);
        let t = (top - 14.0 - p0.1) / (p1.1 - p0.1);
        let yg = p0.0 + t * (p1.0 - p0.0);
        let shift = 717.5 - yg;
        let rail = pts
            .iter()
            .map(|p| ((p.0 + shift) * 1e-3, (p.1 - top) * 1e-3, p.2))
            .collect();
        Self {
            rail,
            b0: 0.75,
            r0: 0.46,
        }
    }

    /// Rail Z (m) and slope dZ/dY at track Y (left rail), by linear interpolation.
    fn rail_at(&self, y: f64) -> Option<(f64, f64, f64)> {
        let k = self.rail.partition_point(|p| p.0 <= y);
        if k == 0 || k >= self.rail.len() {
            return None;
        }
        let (a, b) = (self.rail[k - 1], self.rail[k]);
        let t = (y - a.0) / (b.0 - a.0);
        Some((
            a.1 + t * (b.1 - a.1),
            (b.1 - a.1) / (b.0 - a.0),
            a.2 + t * (b.2 - a.2),
        ))
    }

    /// Minimum vertical gap (m) of one side at z = 0: (gap, wheel y mm, rail y mm, rail slope).
    fn side_min(&self, sign: f64, y: f64, roll: f64) -> (f64, f64, f64, f64) {
        let (s, c) = roll.sin_cos();
        let mut best = (f64::INFINITY, 0.0, 0.0, 0.0);
        let h = 0.002;
        let n = (125.0 / h) as usize;
        for i in 0..=n {
            let yw = -65.0 + h * i as f64;
            let (wy, wz) = (sign * (self.b0 + yw * 1e-3), -self.r0 - s1002_mm(yw) * 1e-3);
            let ty = y + c * wy - s * wz;
            let tz = self.r0 + s * wy + c * wz;
            // Mirror: the right rail at -Y is the left rail at +Y.
            if let Some((rz, slope, yr)) = self.rail_at(sign * ty) {
                let g = tz - rz;
                if g < best.0 {
                    best = (g, yw, yr, slope);
                }
            }
        }
        best
    }

    /// (z m, roll rad, left (wheel mm, rail mm, angle), right (...)).
    fn solve(&self, y: f64) -> (f64, f64, [(f64, f64, f64); 2]) {
        let (mut lo, mut hi) = (-0.03, 0.03);
        for _ in 0..45 {
            let m = 0.5 * (lo + hi);
            let h = self.side_min(1.0, y, m).0 - self.side_min(-1.0, y, m).0;
            if h < 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        let roll = 0.5 * (lo + hi);
        let l = self.side_min(1.0, y, roll);
        let r = self.side_min(-1.0, y, roll);
        (-l.0, roll, [(l.1, l.2, l.3.atan()), (r.1, r.2, r.3.atan())])
    }
}

#[test]
fn agrees_with_an_independent_rigid_computation() {
    let oracle = Oracle::new();
    let mut worst_pos: f64 = 0.0;
    let mut worst_ang: f64 = 0.0;
    let mut worst_z: f64 = 0.0;
    // Away from the jumps (0.23, 4.99, 6.26 mm) and the near-conformal |y| < 1 mm.
    for y_mm in [
        -9.0, -7.0, -5.5, -4.0, -2.5, -1.5, 1.5, 2.0, 3.0, 4.0, 4.7, 5.5, 6.0, 7.0, 9.0,
    ] {
        let c = pair().solve(y_mm * 1e-3).unwrap();
        let (z, roll, sides) = oracle.solve(y_mm * 1e-3);
        for (k, side) in Side::BOTH.iter().enumerate() {
            let sc = c.side(*side);
            let (w, r, a) = sides[k];
            let dw = (sc.wheel_y * 1e3 - w).abs();
            let dr = (sc.rail_y * 1e3 - r).abs();
            // Oracle angles: slope atan of the left-rail image; mirrored for the right.
            let da = (sc.angle - a).abs();
            assert!(
                dw < 0.3 && dr < 0.3,
                "y {y_mm} {side:?}: wheel {} vs {w}, rail {} vs {r}",
                sc.wheel_y * 1e3,
                sc.rail_y * 1e3
            );
            assert!(da < 3e-3, "y {y_mm} {side:?}: angle {} vs {a}", sc.angle);
            worst_pos = worst_pos.max(dw).max(dr);
            worst_ang = worst_ang.max(da);
        }
        worst_z = worst_z.max((c.pose.z - z).abs());
        assert!(
            (c.pose.z - z).abs() < 2e-6,
            "y {y_mm}: z {} vs {z}",
            c.pose.z
        );
        assert!(
            (c.pose.roll - roll).abs() < 1e-5,
            "y {y_mm}: roll {} vs {roll}",
            c.pose.roll
        );
    }
    println!(
        "worst position {worst_pos:.4} mm, angle {:.4} mrad, z {:.2e} m",
        worst_ang * 1e3,
        worst_z
    );
}

#[test]
fn documented_check_values() {
    // Centred: z(0) about -0.18 mm, contact at wheel y = +3.22 mm (notes, README section 4).
    let c0 = pair().solve(0.0).unwrap();
    assert!(
        (c0.pose.z * 1e3 + 0.18).abs() < 0.01,
        "z(0) {} mm",
        c0.pose.z * 1e3
    );
    assert!(
        (c0.left.wheel_y * 1e3 - 3.22).abs() < 0.02,
        "{}",
        c0.left.wheel_y * 1e3
    );
    assert!(c0.pose.roll.abs() < 1e-15 && c0.delta_r().abs() < 1e-15);
    // Delta r published by generate.py --pair; measured 0.4867, 0.7767, 0.9587, 1.1856 mm.
    // generate.py's values are 0.486, 0.771, 0.951, 1.172: they differ by up to 0.014 mm at
    // 4 mm, while the oracle above agrees with this solver to 1e-3 mm, so the tolerance here
    // is 0.02 mm (the README calls them "our own check values, not references").
    for (u, dr) in [(0.25, 0.486), (2.0, 0.771), (3.0, 0.951), (4.0, 1.172)] {
        let c = pair().solve(u * 1e-3).unwrap();
        assert!(
            (c.delta_r() * 1e3 - dr).abs() < 0.02,
            "dr({u}) = {} mm vs {dr}",
            c.delta_r() * 1e3
        );
    }
    // Flange-root contact (wheel y about -28, dr about 3.6 mm) from u = 5.0 mm.
    let c = pair().solve(5.0e-3).unwrap();
    assert!((c.left.wheel_y * 1e3 + 28.0).abs() < 1.0 && (c.delta_r() * 1e3 - 3.6).abs() < 0.2);
}

#[test]
fn oracle_delta_r_matches() {
    let oracle = Oracle::new();
    for u in [2.0e-3, 4.0e-3] {
        let c = pair().solve(u).unwrap();
        let (_, _, s) = oracle.solve(u);
        let r = |w: f64| 460.0 + s1002_mm(w);
        let dr = r(s[0].0) - r(s[1].0);
        assert!(
            (c.delta_r() * 1e3 - dr).abs() < 2e-3,
            "u {u}: {} vs oracle {dr}",
            c.delta_r() * 1e3
        );
    }
}

#[test]
fn jumps_are_located() {
    let t = clt();
    let left: Vec<_> = t.jumps().iter().filter(|j| j.side == Side::Left).collect();
    let right: Vec<_> = t.jumps().iter().filter(|j| j.side == Side::Right).collect();
    assert_eq!(left.len(), right.len());
    // Tread-to-flange jump before 7 mm.
    let flange = left
        .iter()
        .find(|j| j.after().wheel_y < -0.025 && j.before().wheel_y > -0.025)
        .expect("tread-to-flange jump");
    assert!(flange.y < 7e-3, "flange jump at {} mm", flange.y * 1e3);
    // Notes: across the tread at about 0.23, the flange root at about 5.0, the flank at about 6.26.
    for expected in [0.23e-3, 5.0e-3, 6.26e-3] {
        assert!(
            left.iter().any(|j| (j.y - expected).abs() < 0.03e-3),
            "no jump near {} mm: {:?}",
            expected * 1e3,
            left.iter().map(|j| j.y * 1e3).collect::<Vec<_>>()
        );
    }
    for j in &left {
        // Mirror image on the right.
        assert!(
            right.iter().any(|r| (r.y + j.y).abs() < 2e-9),
            "jump at {} not mirrored",
            j.y
        );
        // At a jump both points touch: either the second candidate's gap is
        // (nearly) zero on both sides (two-point contact), or the contact rolls
        // over a conformal arc (the R13 flange root on the R13 gauge corner)
        // and the gap stays (nearly) zero all along between the two points.
        let g = |c: &PlanarContact| c.left.second.map_or(f64::INFINITY, |s| s.gap);
        let two_point = g(&j.below) < 1e-8 && g(&j.above) < 1e-8;
        let (wa, wb) = (
            j.before().wheel_y.min(j.after().wheel_y),
            j.before().wheel_y.max(j.after().wheel_y),
        );
        let mut max_gap: f64 = 0.0;
        for k in 0..=200 {
            let yw = wa + (wb - wa) * k as f64 / 200.0;
            let gp = pair()
                .gap_at(Side::Left, &j.below.pose, yw, j.before().rail_y)
                .unwrap();
            max_gap = max_gap.max(gp.gap);
        }
        assert!(
            two_point || max_gap < 1e-6,
            "jump at {} mm: second gaps {} {}, max gap across {max_gap:e}",
            j.y * 1e3,
            g(&j.below),
            g(&j.above)
        );
        println!(
            "jump {:.6} mm: two-point {two_point}, max gap between the points {max_gap:.3e} m",
            j.y * 1e3
        );
        assert!((j.above.pose.y - j.below.pose.y) <= 1.0001e-9);
        // CLT interpolation keeps the jump sharp.
        let before = t.evaluate(j.below.pose.y);
        let after = t.evaluate(j.above.pose.y);
        assert!((before.left.wheel_y - j.before().wheel_y).abs() < 1e-12);
        assert!((after.left.wheel_y - j.after().wheel_y).abs() < 1e-12);
    }
}

#[test]
fn clt_interpolation_reproduces_samples_and_is_symmetric() {
    let t = clt();
    assert_eq!(t.samples().len(), 481);
    for s in t.samples().iter().step_by(7) {
        let e = t.evaluate(s.pose.y);
        assert!(
            (e.pose.z - s.pose.z).abs() < 1e-15 && (e.left.wheel_y - s.left.wheel_y).abs() < 1e-15
        );
    }
    let n = t.samples().len();
    for i in 0..n {
        let (a, b) = (&t.samples()[i], &t.samples()[n - 1 - i]);
        assert!((a.pose.y + b.pose.y).abs() < 1e-15);
        assert!(
            (a.pose.z - b.pose.z).abs() < 1e-12,
            "z not even at {}",
            a.pose.y
        );
        assert!(
            (a.pose.roll + b.pose.roll).abs() < 1e-12,
            "roll not odd at {}",
            a.pose.y
        );
        assert!((a.left.wheel_y - b.right.wheel_y).abs() < 1e-9);
        assert!((a.left.angle - b.right.angle).abs() < 1e-9);
    }
}

#[test]
fn equivalent_conicity_matches_the_documented_values() {
    // README section 4 (first-harmonic linearisation of generate.py's delta r): 0.36, 0.22, 0.18, 0.16.
    for (a, l) in [(1.0, 0.36), (2.0, 0.22), (3.0, 0.18), (4.0, 0.16)] {
        let v = equivalent_conicity_clt(clt(), a * 1e-3).unwrap();
        assert!((v - l).abs() < 0.01, "lambda({a} mm) = {v} vs {l}");
    }
    assert!(equivalent_conicity_clt(clt(), 20e-3).is_err());
}

/// Tangency, coincidence and non-penetration of one solution, from the
/// profiles and the placement transforms (not the solver's internals).
fn check_solution(c: &PlanarContact, dense: bool) {
    let p = pair();
    let pl = p.placement();
    for side in Side::BOTH {
        let sc = c.side(side);
        let w = p.wheel().eval(sc.wheel_y);
        let r = p.rail().eval(sc.rail_y);
        let pw = pl.wheel_to_track(side, &c.pose, sc.wheel_y, w.z);
        let pr = pl.rail_to_track(side, sc.rail_y, r.z);
        assert!(
            (pw[0] - pr[0]).abs() < 1e-12 && (pw[1] - pr[1]).abs() < 1e-12,
            "points {pw:?} {pr:?}"
        );
        let tw = pl.wheelset_dir_to_track(&c.pose, pl.wheel_dir_to_wheelset(side, 1.0, w.dz));
        let tr = pl.rail_dir_to_track(side, 1.0, r.dz);
        let cross = (tw[0] * tr[1] - tw[1] * tr[0]) / (tw[0].hypot(tw[1]) * tr[0].hypot(tr[1]));
        assert!(
            cross.abs() < 1e-9,
            "tangency {cross:e} rad at y {} {side:?}",
            c.pose.y
        );
        assert!((sc.normal[0] * tr[0] + sc.normal[1] * tr[1]).abs() < 1e-9);
        // Non-penetration over the whole wheel.
        let (a, b) = p.wheel().y_range();
        let step = if dense { 1e-5 } else { 5e-5 };
        let n = ((b - a) / step) as usize;
        let mut guess = 0.0;
        for i in 0..=n {
            if let Some(g) = p.gap_at(side, &c.pose, a + step * i as f64, guess) {
                assert!(
                    g.gap > -1e-12,
                    "penetration {:e} m at wheel y {} ({side:?}, y {})",
                    g.gap,
                    g.wheel_y,
                    c.pose.y
                );
                guess = g.rail_y;
            }
        }
        if let Some(s) = sc.second {
            assert!(s.gap >= 0.0);
        }
    }
}

#[test]
fn tangency_and_non_penetration_on_a_grid() {
    for y_mm in [
        -8.0, -6.259, -5.0, -3.3, -0.5, 0.0, 0.1, 0.226, 0.3, 2.7, 4.99, 6.2597, 7.5,
    ] {
        check_solution(&pair().solve(y_mm * 1e-3).unwrap(), true);
    }
}

#[test]
fn profile_too_short_is_an_error_not_a_panic() {
    // A wheel cut at the flange root cannot carry flange contact.
    let full = builtin::s1002();
    let ys: Vec<f64> = (0..=800)
        .map(|i| -0.020 + 0.08 * i as f64 / 800.0)
        .collect();
    let zs: Vec<f64> = ys.iter().map(|&y| full.height(y)).collect();
    let cut = wheel_rail::profile::Profile::from_points("cut", &ys, &zs).unwrap();
    let p = WheelRailPair::new(cut, builtin::uic60(), PlacementParams::default()).unwrap();
    assert!(p.solve(1e-3).is_ok());
    match p.solve(7e-3) {
        Err(WheelRailError::ContactOutsideProfile { profile, .. }) => assert_eq!(profile, "cut"),
        other => panic!("expected ContactOutsideProfile, got {other:?}"),
    }
}

/// The tabulated S1002 and UIC60 (wheel-rail/tests/data, copied from the
/// project's profile generator, see its README) loaded from file give the
/// same rigid contact as the built-in profiles. A missing file fails.
#[test]
fn tabulated_profiles_give_the_same_contact_as_the_builtins() {
    use std::path::PathBuf;
    use wheel_rail::io::{ProfileFileOptions, load_profile};
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let (w, r) = (data.join("s1002_wheel.csv"), data.join("uic60_rail.csv"));
    for f in [&w, &r] {
        assert!(f.is_file(), "reference data {} is missing", f.display());
    }
    let wheel = load_profile(&w, ProfileFileOptions::default()).unwrap();
    let rail = load_profile(&r, ProfileFileOptions::default()).unwrap();
    let p = WheelRailPair::new(wheel, rail, PlacementParams::default()).unwrap();
    for y in [2e-3, 4e-3, 5.5e-3, 7e-3] {
        let a = p.solve(y).unwrap();
        let b = pair().solve(y).unwrap();
        assert!(
            (a.left.wheel_y - b.left.wheel_y).abs() < 0.05e-3,
            "y {y}: {} vs {}",
            a.left.wheel_y,
            b.left.wheel_y
        );
        assert!((a.pose.z - b.pose.z).abs() < 1e-6);
    }
}

#[test]
fn motion_slopes_match_finite_differences() {
    for y in [-7e-3, -3e-3, 1.5e-3, 4e-3, 5.5e-3, 8e-3] {
        let h = 1e-7;
        let (a, b, c) = (
            pair().solve(y - h).unwrap(),
            pair().solve(y).unwrap(),
            pair().solve(y + h).unwrap(),
        );
        let dz = (c.pose.z - a.pose.z) / (2.0 * h);
        let dr = (c.pose.roll - a.pose.roll) / (2.0 * h);
        assert!(
            (b.dz_dy - dz).abs() < 1e-5 * (1.0 + dz.abs()),
            "y {y}: dz/dy {} vs {dz}",
            b.dz_dy
        );
        assert!(
            (b.droll_dy - dr).abs() < 1e-5 * (1.0 + dr.abs()),
            "y {y}: droll/dy {} vs {dr}",
            b.droll_dy
        );
    }
}

#[test]
fn second_candidate_is_a_local_minimum_and_steep_faces_are_clipped() {
    let c = pair().solve(0.0).unwrap();
    let s = c
        .left
        .second
        .expect("centred S1002/UIC60 has a second gap minimum near wheel y = -7.4 mm");
    let mins = pair().local_minima(Side::Left, &c.pose);
    assert!(
        mins.iter()
            .any(|m| (m.wheel_y - s.wheel_y).abs() < 1e-9 && (m.gap - s.gap).abs() < 1e-12)
    );
    assert!(mins.iter().all(|m| m.dgap.abs() < 1e-12 && m.gap >= -1e-13));
    assert!((s.wheel_y * 1e3 + 7.38).abs() < 0.05, "{}", s.wheel_y * 1e3);
    // 1:40: the whole UIC60 head is usable; 1:20: the 1:20 gauge face turns vertical and is clipped.
    assert_eq!(pair().rail_range(), pair().rail().y_range());
    let p20 = PlacementParams {
        cant: (1.0_f64 / 20.0).atan(),
        ..PlacementParams::default()
    };
    let pair20 = WheelRailPair::new(builtin::s1002(), builtin::uic60(), p20).unwrap();
    let (a, b) = pair20.rail_range();
    assert!(a > -0.0365 && a < -0.0355, "gauge side clipped at {a}");
    assert_eq!(b, pair20.rail().y_range().1);
    assert!(pair20.solve(3e-3).is_ok());
}

#[test]
fn gap_is_uniform_in_z() {
    // The solver relies on a vertical translation shifting every gap equally.
    let p = pair();
    let pose = WheelsetPose {
        y: 1e-3,
        z: 0.0,
        roll: 2e-3,
    };
    let up = WheelsetPose { z: 3e-4, ..pose };
    for yw in [-0.03, -0.01, 0.0, 0.02] {
        let a = p.gap_at(Side::Left, &pose, yw, 0.0).unwrap();
        let b = p.gap_at(Side::Left, &up, yw, 0.0).unwrap();
        assert!((b.gap - a.gap - 3e-4).abs() < 1e-15);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, .. ProptestConfig::default() })]
    #[test]
    fn random_displacements_are_symmetric_tangent_and_non_penetrating(y_mm in -9.0f64..9.0) {
        let a = pair().solve(y_mm * 1e-3).unwrap();
        let b = pair().solve(-y_mm * 1e-3).unwrap();
        prop_assert!((a.pose.z - b.pose.z).abs() < 1e-12);
        prop_assert!((a.pose.roll + b.pose.roll).abs() < 1e-12);
        prop_assert!((a.left.wheel_y - b.right.wheel_y).abs() < 1e-9);
        prop_assert!((a.left.rail_y - b.right.rail_y).abs() < 1e-9);
        check_solution(&a, false);
        // The table interpolates close to the direct solution away from jumps.
        let t = clt();
        let near_jump = t.jumps().iter().any(|j| (j.y - a.pose.y).abs() < 0.1e-3);
        if !near_jump && y_mm.abs() > 1.0 {
            let e = t.evaluate(a.pose.y);
            // Cubic Hermite with exact slopes. On the flank (|y| > 6.26 mm) z'' is
            // up to ~3e5 1/m and jumps where the contact crosses the E|F section
            // join, so the error there is O(dy^2 * jump): measured up to 9e-6 m.
            let tol = if y_mm.abs() < 6.2 { 1e-7 } else { 2e-5 };
            prop_assert!((e.pose.z - a.pose.z).abs() < tol, "z {} vs {}", e.pose.z, a.pose.z);
            prop_assert!((e.pose.roll - a.pose.roll).abs() < tol * 2.0, "roll {} vs {}", e.pose.roll, a.pose.roll);
            prop_assert!((e.left.wheel_y - a.left.wheel_y).abs() < 0.05e-3);
        }
    }
}

/// Regression: near the flank roll-over (6.2590..6.2598 mm) several nearly
/// equal gap minima trade places as the roll changes; the continuation solve
/// once failed with "global minimum kept changing". It must converge from
/// either direction and stay tangent and non-penetrating.
#[test]
fn regression_flank_rollover_converges_from_both_sides() {
    let ys: Vec<f64> = (0..=80).map(|k| 6.2590e-3 + 1e-8 * k as f64).collect();
    for order in [ys.clone(), ys.iter().rev().copied().collect::<Vec<_>>()] {
        let mut prev: Option<PlanarContact> = None;
        for &y in &order {
            let c = pair().solve_with_hint(y, prev.as_ref()).unwrap();
            let fresh = pair().solve(y).unwrap();
            assert!(
                (c.pose.z - fresh.pose.z).abs() < 1e-12,
                "y {y}: {} vs {}",
                c.pose.z,
                fresh.pose.z
            );
            check_solution(&c, false);
            prev = Some(c);
        }
    }
}
