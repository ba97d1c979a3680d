//! Shortened case studies (CI): the behaviour of the paper's Sects. 7.2 and
//! 7.4 with our profiles, and KEC against the elastic baseline.

use validation::{coordinate, paper, range_last, run_case};
use wheel_rail::placement::Side;

/// Sect. 7.2 behaviour: two-point contact on the outer (right) wheel in the
/// R = 100 m curve, reached and stationary within 12 s (the curve starts at 3 s).
#[test]
fn wheelset_r100_kec_reaches_stationary_two_point_contact() {
    let r = run_case("wheelset_r100.toml", "kec", 12.0).expect("run");
    let s = &r.summary;
    let y = s.body("wheelset").unwrap().y * 1e3;
    let right = s.wheel("wheelset", Side::Right).unwrap();
    let left = s.wheel("wheelset", Side::Left).unwrap();
    let (ft, ff, fn_r, lf) = (
        right.eq12_tread_normal * 1e-3,
        right.eq12_flange_normal * 1e-3,
        right.normal * 1e-3,
        left.eq12_flange_normal * 1e-3,
    );
    eprintln!(
        "wheelset R100 KEC: y = {y:.3} mm (paper {}), right F^t {ft:.3} F^f {ff:.3} F^n {fn_r:.3} kN (paper {} / {} / {})",
        paper::wheelset::Y_MM,
        paper::wheelset::TREAD_FN_KN,
        paper::wheelset::FLANGE_FN_KN,
        paper::wheelset::RESULTANT_FN_KN
    );
    assert!(
        ff > 0.0 && ft > ff,
        "right wheel not in two-point contact: F^t {ft} kN, F^f {ff} kN"
    );
    assert!(lf.abs() < 1e-9, "left wheel has a flange force {lf} kN");
    assert!(
        y < -4.9 && y > -6.3,
        "y = {y} mm is not between the root (5.0) and flank (6.26 mm) jumps"
    );
    let (t, yy) = coordinate(&r, "wheelset.y").unwrap();
    let range = range_last(&t, &yy, 1.0).expect("stationarity window") * 1e3;
    assert!(
        range < 0.05,
        "not stationary: y varies by {range:.4} mm over the last second"
    );
}

/// Sect. 7.4 behaviour with KEC: the leading wheelset runs furthest out, the
/// frame between the wheelsets, the trailing wheelset least (paper Table 4
/// ordering), stationary within the 8 s of Table 5.
#[test]
fn bogie_r1000_kec_ordering_and_stationary() {
    let r = run_case("bogie_r1000.toml", "kec", 8.0).expect("run");
    let y = |b: &str| r.summary.body(b).unwrap().y * 1e3;
    let (yf, yb, yr) = (y("front_wheelset"), y("bogie_frame"), y("rear_wheelset"));
    eprintln!(
        "bogie R1000 KEC: front {yf:.3}, frame {yb:.3}, rear {yr:.3} mm (paper -12.11, -9.08, -7.94)"
    );
    assert!(
        yf < yb && yb < yr,
        "ordering front {yf} < frame {yb} < rear {yr} mm does not hold"
    );
    for b in ["front_wheelset", "rear_wheelset", "bogie_frame"] {
        let (t, v) = coordinate(&r, &format!("{b}.y")).unwrap();
        let range = range_last(&t, &v, 1.0).expect("stationarity window") * 1e3;
        assert!(
            range < 0.1,
            "{b} not stationary: y varies by {range:.4} mm over the last second"
        );
    }
}

/// Paper Table 4's comparison in our engine: the stationary positions with
/// KEC and with the elastic baseline (elastic-1, elastic-2) agree within the
/// paper's own KEC vs elastic-1 differences (1.32 mm, 0.37 mrad), rounded up
/// to 1.5 mm and 0.5 mrad.
#[test]
fn bogie_r1000_kec_agrees_with_elastic_contact() {
    let kec = run_case("bogie_r1000.toml", "kec", 8.0).expect("kec run");
    for e in ["elastic-1", "elastic-2"] {
        let el = run_case("bogie_r1000.toml", e, 8.0).expect("elastic run");
        for (body, _, _) in paper::TABLE4 {
            let (a, b) = (
                kec.summary.body(body).unwrap(),
                el.summary.body(body).unwrap(),
            );
            let dy = (a.y - b.y) * 1e3;
            let dyaw = (a.yaw - b.yaw) * 1e3;
            eprintln!("{body}: KEC - {e}: {dy:+.3} mm, {dyaw:+.3} mrad");
            assert!(
                dy.abs() <= 1.5 && dyaw.abs() <= 0.5,
                "{body}: KEC and {e} differ by {dy:.3} mm and {dyaw:.3} mrad (tolerance 1.5 mm, 0.5 mrad; paper at most {} mm, {} mrad)",
                paper::table4_max_kec_elastic1_difference().0,
                paper::table4_max_kec_elastic1_difference().1
            );
        }
    }
}
