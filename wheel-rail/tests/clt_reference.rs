//! The model build (built-in profiles and the contact lookup table) against
//! a reference stored in `tests/data/`, written by the code of main 7d96fd5
//! (before the build was made fast), so any change of the answer shows.
//!
//! `tests/data/model_build_reference.csv` holds, with 17 significant digits:
//! * `profile` rows: the built-in S1002 and UIC60 (height, slope, second
//!   derivative) at 301 points each;
//! * `sample` rows: every 5th sample of the CLT the `railkec run` scenarios
//!   build (S1002 on UIC60 1:40, y in [-9, 9] mm every 0.02 mm);
//! * `below`/`above` rows: the solutions bracketing each located jump.
//!
//! Regenerate (only when the answer is meant to change) with
//! `cargo test -p wheel-rail --release --test clt_reference -- --ignored`.

use std::fmt::Write as _;

use wheel_rail::builtin;
use wheel_rail::clt::ContactLookupTable;
use wheel_rail::placement::{PlacementParams, Side};
use wheel_rail::planar::{PlanarContact, WheelRailPair};

/// The stored table, resolved from the crate folder.
fn data() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/model_build_reference.csv")
}

/// Range and step of the scenarios' KEC table (`vehicle::KecSettings::default()`), m.
const Y_HALF: f64 = 9e-3;
const DY: f64 = 0.02e-3;

fn pair() -> WheelRailPair {
    WheelRailPair::new(
        builtin::s1002(),
        builtin::uic60(),
        PlacementParams::default(),
    )
    .unwrap()
}

fn contact_fields(c: &PlanarContact) -> Vec<f64> {
    let mut v = vec![c.pose.y, c.pose.z, c.pose.roll, c.dz_dy, c.droll_dy];
    for side in Side::BOTH {
        let s = c.side(side);
        v.extend_from_slice(&[
            s.wheel_y,
            s.rail_y,
            s.point[0],
            s.point[1],
            s.normal[0],
            s.rolling_radius,
            s.wheel_curvature,
            s.rail_curvature,
        ]);
        let (g, w) = s
            .second
            .map_or((f64::NAN, f64::NAN), |s| (s.gap, s.wheel_y));
        v.extend_from_slice(&[g, w]);
    }
    v
}

/// Column names of a contact row after `kind`.
const CONTACT_COLUMNS: &str = "y,z,roll,dz_dy,droll_dy,\
l_wheel_y,l_rail_y,l_point_y,l_point_z,l_normal_y,l_radius,l_wheel_curv,l_rail_curv,l_gap2,l_wheel_y2,\
r_wheel_y,r_rail_y,r_point_y,r_point_z,r_normal_y,r_radius,r_wheel_curv,r_rail_curv,r_gap2,r_wheel_y2";

fn profile_rows() -> Vec<(String, Vec<f64>)> {
    let mut rows = Vec::new();
    for p in [builtin::s1002(), builtin::uic60()] {
        let (a, b) = p.y_range();
        for k in 0..=300 {
            let y = a + (b - a) * k as f64 / 1000.0;
            let e = p.eval(y);
            rows.push((format!("profile_{}", p.name()), vec![y, e.z, e.dz, e.d2z]));
        }
    }
    rows
}

fn clt_rows(t: &ContactLookupTable) -> Vec<(String, Vec<f64>)> {
    let mut rows = Vec::new();
    for (i, s) in t.samples().iter().enumerate() {
        if i % 5 == 0 {
            rows.push(("sample".to_string(), contact_fields(s)));
        }
    }
    for j in t.jumps() {
        let side = format!("{:?}", j.side).to_lowercase();
        rows.push((format!("below_{side}"), contact_fields(&j.below)));
        rows.push((format!("above_{side}"), contact_fields(&j.above)));
    }
    rows
}

fn read_reference() -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(data()).expect("reference data in tests/data");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("kind"))
        .map(|l| {
            let mut it = l.split(',');
            let kind = it.next().unwrap().to_string();
            let v = it.map(|x| x.parse::<f64>().unwrap()).collect();
            (kind, v)
        })
        .collect()
}

/// Largest absolute difference per column between two row sets of the same
/// kinds, in order; panics if the kinds or row counts differ.
fn max_diffs(new: &[(String, Vec<f64>)], old: &[(String, Vec<f64>)]) -> Vec<f64> {
    assert_eq!(new.len(), old.len(), "row count");
    let mut worst = vec![0.0_f64; old[0].1.len()];
    for ((kn, vn), (ko, vo)) in new.iter().zip(old) {
        assert_eq!(kn, ko, "row kind");
        assert_eq!(vn.len(), vo.len());
        for (k, (a, b)) in vn.iter().zip(vo).enumerate() {
            if a.is_nan() || b.is_nan() {
                assert!(a.is_nan() && b.is_nan(), "{kn}: column {k}: {a} vs {b}");
                continue;
            }
            worst[k] = worst[k].max((a - b).abs());
        }
    }
    worst
}

#[test]
#[ignore = "writes tests/data/model_build_reference.csv"]
fn regenerate_reference() {
    let t = ContactLookupTable::build(&pair(), -Y_HALF, Y_HALF, DY).unwrap();
    let mut out = String::new();
    writeln!(
        out,
        "# Model build reference: built-in profiles (y, z, dz, d2z; SI) and the CLT of S1002 on UIC60 1:40,\n\
         # y in [-9, 9] mm every 0.02 mm (every 5th sample, then the jump brackets; SI, rad).\n\
         # Written by wheel-rail/tests/clt_reference.rs (regenerate_reference)."
    )
    .unwrap();
    writeln!(out, "kind,{CONTACT_COLUMNS}").unwrap();
    for (kind, v) in profile_rows().into_iter().chain(clt_rows(&t)) {
        write!(out, "{kind}").unwrap();
        for x in v {
            write!(out, ",{x:.16e}").unwrap();
        }
        writeln!(out).unwrap();
    }
    std::fs::create_dir_all(data().parent().unwrap()).unwrap();
    std::fs::write(data(), out).unwrap();
}

#[test]
fn builtin_profiles_match_the_reference() {
    let old: Vec<_> = read_reference()
        .into_iter()
        .filter(|r| r.0.starts_with("profile"))
        .collect();
    let d = max_diffs(&profile_rows(), &old);
    println!(
        "profiles: max |dy| {:e} m, |dz| {:e} m, |dz'| {:e}, |dz''| {:e} 1/m",
        d[0], d[1], d[2], d[3]
    );
    // Same nodes and the same polynomials: equal to round-off.
    assert!(d[0] == 0.0, "evaluation points differ by {:e} m", d[0]);
    assert!(d[1] <= 1e-18 && d[2] <= 1e-14 && d[3] <= 1e-10, "{d:?}");
}

/// Tolerances of the CLT comparison per column of [`CONTACT_COLUMNS`]:
/// lengths 1e-12 m (a picometre; round-off is 1e-14 m on contact positions
/// that Newton fixes where the gap is flat), roll 1e-12 rad, normals 1e-10
/// (position round-off times the flange curvature, ~100 1/m), motion slopes
/// 1e-8, curvatures 1e-6 1/m (second derivatives, which change by 1e3 1/m
/// per mm near a section join).
fn clt_tolerance(column: &str) -> f64 {
    match column {
        "y" | "z" | "l_wheel_y" | "l_rail_y" | "l_point_y" | "l_point_z" | "l_radius"
        | "l_gap2" | "l_wheel_y2" | "r_wheel_y" | "r_rail_y" | "r_point_y" | "r_point_z"
        | "r_radius" | "r_gap2" | "r_wheel_y2" => 1e-12,
        "roll" => 1e-12,
        "l_normal_y" | "r_normal_y" => 1e-10,
        "dz_dy" | "droll_dy" => 1e-8,
        _ => 1e-6,
    }
}

fn check_clt(label: &str, new: &[(String, Vec<f64>)], old: &[(String, Vec<f64>)]) {
    let d = max_diffs(new, old);
    let names: Vec<&str> = CONTACT_COLUMNS.split(',').collect();
    let mut report = String::new();
    for (name, v) in names.iter().zip(&d) {
        write!(report, " {name} {v:.1e}").unwrap();
    }
    println!("{label}: largest differences:{report}");
    for (name, v) in names.iter().zip(&d) {
        assert!(
            *v <= clt_tolerance(name),
            "{label}: {name} differs by {v:e}"
        );
    }
}

#[test]
fn clt_matches_the_stored_reference() {
    let t = ContactLookupTable::build(&pair(), -Y_HALF, Y_HALF, DY).unwrap();
    let jumps: Vec<String> = t
        .jumps()
        .iter()
        .map(|j| format!("{:.4}", j.y * 1e3))
        .collect();
    println!("jumps at {jumps:?} mm");
    let old: Vec<_> = read_reference()
        .into_iter()
        .filter(|r| !r.0.starts_with("profile"))
        .collect();
    check_clt("fast vs stored", &clt_rows(&t), &old);
}

#[test]
fn fast_clt_matches_the_reference_path() {
    use wheel_rail::planar::SearchOptions;
    let slow = pair().with_options(SearchOptions {
        reference: true,
        ..SearchOptions::default()
    });
    for (a, b, dy) in [(-Y_HALF, Y_HALF, DY), (-12e-3, 12e-3, 0.05e-3)] {
        let fast = ContactLookupTable::build(&pair(), a, b, dy).unwrap();
        let reference = ContactLookupTable::build(&slow, a, b, dy).unwrap();
        let all = |t: &ContactLookupTable| -> Vec<(String, Vec<f64>)> {
            t.samples()
                .iter()
                .map(|s| ("sample".to_string(), contact_fields(s)))
                .chain(t.jumps().iter().flat_map(|j| {
                    [
                        ("below".to_string(), contact_fields(&j.below)),
                        ("above".to_string(), contact_fields(&j.above)),
                    ]
                }))
                .collect()
        };
        check_clt(
            &format!("fast vs reference path, dy = {} mm", dy * 1e3),
            &all(&fast),
            &all(&reference),
        );
    }
}

/// The mirror image of a solution is the solution at -y (an identity of the
/// symmetric placement that the CLT uses for its half y < 0), checked
/// against independent solves.
#[test]
fn mirror_image_is_the_solution_at_minus_y() {
    let p = pair();
    for y_mm in [0.1, 0.2259, 1.0, 3.3, 4.9918, 5.5, 6.2594, 8.0] {
        let a = p.solve(y_mm * 1e-3).unwrap().mirrored();
        let b = p.solve(-y_mm * 1e-3).unwrap();
        let (fa, fb) = (contact_fields(&a), contact_fields(&b));
        for (k, (u, v)) in fa.iter().zip(&fb).enumerate() {
            if u.is_nan() || v.is_nan() {
                assert!(u.is_nan() && v.is_nan(), "y {y_mm} mm: column {k}");
                continue;
            }
            let name = CONTACT_COLUMNS.split(',').nth(k).unwrap();
            assert!(
                (u - v).abs() <= clt_tolerance(name),
                "y {y_mm} mm: {name} {u} vs {v}"
            );
        }
    }
}
