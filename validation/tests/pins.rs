//! Regression pins: the stationary states of both case studies as the code
//! before the `vehicle` crate computed them (commit 7d96fd5, `railkec run
//! scenarios/bogie_r1000.toml` and `railkec run scenarios/wheelset_r100.toml
//! --end-time 12`, summary.json). These are not physics references: they
//! catch an unintended change of the model assembly (element order, initial
//! pose, equilibrium, settings). A deliberate change of the model updates
//! them with the reason in the commit.

use validation::run_case;
use wheel_rail::placement::Side;

/// Rounding of summary.json (1e-6 of the engineering unit) plus round-off.
const TOL: f64 = 2e-6;

fn close(what: &str, ours: f64, pinned: f64) {
    assert!(
        (ours - pinned).abs() <= TOL,
        "{what}: {ours:.6} against the pinned {pinned:.6} (difference {:.2e})",
        ours - pinned
    );
}

#[test]
fn bogie_r1000_kec_stationary_state_is_pinned() {
    let r = run_case("bogie_r1000.toml", "kec", 8.0).expect("run");
    for (body, y_mm, yaw_mrad) in [
        ("front_wheelset", -5.004078, -1.413239),
        ("rear_wheelset", -1.725284, 0.275097),
        ("bogie_frame", -2.572796, -1.021781),
    ] {
        let b = r.summary.body(body).expect("body");
        close(&format!("{body} y (mm)"), b.y * 1e3, y_mm);
        close(&format!("{body} yaw (mrad)"), b.yaw * 1e3, yaw_mrad);
    }
    let front_right = r.summary.wheel("front_wheelset", Side::Right).unwrap();
    close(
        "front right tread F^t (kN)",
        front_right.eq12_tread_normal * 1e-3,
        9.63771,
    );
    assert_eq!(r.summary.stats.steps, 16006, "step count changed");
}

#[test]
fn wheelset_r100_kec_stationary_state_is_pinned() {
    let r = run_case("wheelset_r100.toml", "kec", 12.0).expect("run");
    let b = r.summary.body("wheelset").expect("body");
    close("y (mm)", b.y * 1e3, -5.523904);
    close("yaw (mrad)", b.yaw * 1e3, 0.06198);
    close("z-bar (mm)", b.z * 1e3, 0.106668);
    let w = r.summary.wheel("wheelset", Side::Right).unwrap();
    close("right F^t (kN)", w.eq12_tread_normal * 1e-3, 8.216338);
    close("right F^f (kN)", w.eq12_flange_normal * 1e-3, 1.10488);
    assert_eq!(r.summary.stats.steps, 24014, "step count changed");
}
