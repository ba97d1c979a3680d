//! `railkec kec-profile`: CSV with units and datums, the PNG, and a clear
//! error for an unphysical transition length.

mod common;

use common::railkec;

#[test]
fn writes_csv_and_plot() {
    let dir = common::scratch("kec_profile_cli");
    let (csv, png) = (dir.join("kec.csv"), dir.join("kec.png"));
    let _ = std::fs::remove_file(&csv);
    let _ = std::fs::remove_file(&png);
    railkec()
        .args(["kec-profile", "--out"])
        .arg(&csv)
        .arg("--plot")
        .arg(&png)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.contains("s_k_mm") && text.contains("f_k_mm"),
        "{}",
        &text[..text.len().min(400)]
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
}

#[test]
fn negative_transition_is_an_error() {
    let out = railkec()
        .args([
            "kec-profile",
            "--forbidden-transition-mm=-1",
            "--out",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("--forbidden-transition-mm") && e.contains("expected"),
        "{e}"
    );
}
