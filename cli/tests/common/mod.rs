//! Helpers shared by the CLI's end-to-end tests (each test binary uses some).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// The `railkec` binary of this build.
pub fn railkec() -> Command {
    Command::cargo_bin("railkec").unwrap()
}

/// The folder `name` below the tests' scratch folder, created.
pub fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `contents` to `path` through a uniquely named file in the same
/// folder and a rename, so tests running in parallel that (re)write the
/// same shared input never see it half written (a reader sees the old or
/// the new file, both complete).
pub fn write_atomic(path: &Path, contents: impl AsRef<[u8]>) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let mut name = path.file_name().expect("a file path").to_os_string();
    name.push(format!(".{}.{n}.part", std::process::id()));
    let part = path.with_file_name(name);
    std::fs::write(&part, contents).unwrap();
    std::fs::rename(&part, path).unwrap();
}

/// The shipped scenarios' folder.
pub fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// `railkec validate` of the shipped scenarios with the contact models
/// `contact` (comma-separated), the wheelset and bogie runs shortened to
/// `wheelset_time` and `bogie_time` (s), writing to `out`.
pub fn validate(contact: &str, wheelset_time: &str, bogie_time: &str, out: &Path) -> Command {
    let mut c = railkec();
    c.args([
        "validate",
        "--contact",
        contact,
        "--wheelset-time",
        wheelset_time,
        "--bogie-time",
        bogie_time,
    ])
    .arg("--scenarios")
    .arg(scenarios())
    .arg("--out")
    .arg(out);
    c
}
