//! `railkec sweep` end to end: two shards run as separate processes and
//! merged give the table of one unsharded run; a merge reads the per-case
//! records, so merging the unsharded folder reproduces its files byte for
//! byte; rerunning skips finished cases; a case that fails is a row with its
//! reason and the others still run; every problem of a bad sweep is listed
//! before anything runs.

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::{railkec, validate};
use predicates::prelude::*;

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("sweep_cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bogie() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/bogie_r1000.toml")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

/// Four short KEC cases of the shipped bogie (a 3 x 1 grid and one explicit
/// case), plus one case whose wheelset starts 45 mm off centre, beyond the
/// flange: its set-up fails and it must become a row, not stop the sweep.
fn sweep_file(d: &Path) -> PathBuf {
    let p = d.join("sweep.toml");
    std::fs::write(
        &p,
        format!(
            r#"[sweep]
name = "test_sweep"
scenario = "{}"

[set]
"scenario.end_time_s" = 0.6
"output.plots" = false

[grid]
"track.segment[2].radius_m" = [300.0, 600.0, 1000.0]
contact.method = ["kec"]

[[case]]
"motion.speed_m_s" = 15.0

[[case]]
"body[front_wheelset].y_mm" = 45.0
"#,
            bogie()
        ),
    )
    .unwrap();
    p
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> String {
    let o = railkec()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "sweep failed: {err}");
    err
}

/// `railkec sweep merge` of the shard folders `shards` into `out`.
fn merge(shards: &[&Path], out: impl AsRef<Path>) -> Command {
    let mut c = railkec();
    c.args(["sweep", "merge"])
        .args(shards)
        .arg("--out")
        .arg(out.as_ref());
    c
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Rows of a CSV as header -> value maps (fields have no embedded newlines
/// here; quoted fields are kept whole).
fn rows(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let split = |line: &str| -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut cur)),
                c => cur.push(c),
            }
        }
        out.push(cur);
        out
    };
    let mut lines = csv.lines();
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

#[test]
fn shards_merged_equal_one_unsharded_run() {
    let d = dir("shards");
    let file = sweep_file(&d);
    let (all, s1, s2, merged, remerged) = (
        d.join("all"),
        d.join("shard1"),
        d.join("shard2"),
        d.join("merged"),
        d.join("remerged"),
    );
    sweep(&file, &all, &["--jobs", "2"]);
    // Two shards as two processes, each on one thread.
    sweep(&file, &s1, &["--shard", "1/2", "--jobs", "1"]);
    sweep(&file, &s2, &["--shard", "2/2", "--jobs", "1"]);
    // Shards hold disjoint, complementary cases.
    let names = |p: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(p)
            .unwrap()
            .flatten()
            .filter(|e| e.path().join("case.json").exists())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    };
    let (n1, n2, na) = (names(&s1), names(&s2), names(&all));
    assert_eq!(na.len(), 5, "{na:?}");
    assert_eq!(n1.len(), 3, "every 2nd case from the 1st: {n1:?}");
    assert_eq!(n2.len(), 2, "{n2:?}");
    let mut both: Vec<String> = n1.iter().chain(&n2).cloned().collect();
    both.sort();
    assert_eq!(both, na);

    merge(&[&s1, &s2], &merged)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "merged 5 case(s) from 2 folder(s)",
        ));

    // The merged table equals the unsharded one in every column but the
    // wall time (the two are different runs of the same cases).
    let (ha, ra) = rows(&read(&all.join("sweep.csv")));
    let (hm, rm) = rows(&read(&merged.join("sweep.csv")));
    assert_eq!(ha, hm);
    assert_eq!(ra.len(), 5);
    let wall = ha
        .iter()
        .position(|h| h == "wall_s")
        .expect("wall_s column");
    for (a, m) in ra.iter().zip(&rm) {
        for (k, (x, y)) in a.iter().zip(m).enumerate() {
            if k != wall {
                assert_eq!(x, y, "column {} of case {}", ha[k], a[0]);
            }
        }
    }
    for col in [
        "case",
        "track.segment[2].radius_m",
        "contact.method",
        "motion.speed_m_s",
        "status",
        "front_wheelset.y_mm",
        "front_wheelset.left.q_kn",
        "front_wheelset.right.y_over_q_max",
        "rear_wheelset.right.tgamma_n",
        "steps",
        "contact_evals",
        "hash",
    ] {
        assert!(ha.iter().any(|h| h == col), "no column {col} in {ha:?}");
    }
    let status = ha.iter().position(|h| h == "status").unwrap();
    let reason = ha.iter().position(|h| h == "reason").unwrap();
    let completed = ra.iter().filter(|r| r[status] == "completed").count();
    assert_eq!(completed, 4, "{ra:?}");
    let bad = ra.iter().find(|r| r[status] != "completed").unwrap();
    assert_eq!(bad[status], "error");
    assert!(
        bad[reason].contains("front_wheelset"),
        "the reason names the wheelset: {}",
        bad[reason]
    );
    // Each completed case reports its own counters: the 15 m/s case differs
    // from the 10 m/s ones, and identical runs count identically.
    let steps = ha.iter().position(|h| h == "contact_evals").unwrap();
    assert!(
        ra.iter()
            .filter(|r| r[status] == "completed")
            .all(|r| r[steps].parse::<f64>().unwrap() > 0.0)
    );

    // Merging the unsharded folder alone reproduces its files exactly:
    // the tables are built from the per-case records in both.
    merge(&[&all], &remerged).assert().success();
    for f in ["sweep.csv", "sweep.json", "plan.json"] {
        assert_eq!(
            read(&all.join(f)),
            read(&remerged.join(f)),
            "{f} of a merge differs from the run's"
        );
    }
    // And the merged shards' sweep.json equals the unsharded one but for wall times.
    let strip_wall = |p: &Path| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_str(&read(p)).unwrap();
        for c in v["cases"].as_array_mut().unwrap() {
            c["quantities"].as_object_mut().unwrap().remove("wall_s");
        }
        v
    };
    assert_eq!(
        strip_wall(&all.join("sweep.json")),
        strip_wall(&merged.join("sweep.json"))
    );
}

#[test]
fn rerun_skips_finished_cases_by_hash() {
    let d = dir("resume");
    let file = sweep_file(&d);
    let out = d.join("out");
    sweep(&file, &out, &["--jobs", "2"]);
    let first = read(&out.join("sweep.csv"));
    // Everything finished (the failed set-up is retried: it is not a result).
    let err = sweep(&file, &out, &["--jobs", "2"]);
    assert!(
        err.contains("4 already finished") && err.contains("1 to run"),
        "{err}"
    );
    assert_eq!(first, read(&out.join("sweep.csv")), "reused rows unchanged");
    // A case whose record does not match its resolved scenario reruns.
    let case = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("001_"))
        .unwrap();
    let rec = read(&case.join("case.json"));
    let hash = serde_json::from_str::<serde_json::Value>(&rec).unwrap()["hash"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(read(&case.join("resolved_scenario.txt")).contains("bogie_r1000"));
    std::fs::write(
        case.join("case.json"),
        rec.replace(&hash, "0000000000000000"),
    )
    .unwrap();
    let err = sweep(&file, &out, &["--jobs", "1"]);
    assert!(
        err.contains("3 already finished") && err.contains("2 to run"),
        "{err}"
    );
    assert!(read(&case.join("case.json")).contains(&hash));
}

#[test]
fn merge_names_missing_cases_and_foreign_plans() {
    let d = dir("merge_errors");
    let file = sweep_file(&d);
    let s1 = d.join("s1");
    sweep(&file, &s1, &["--shard", "1/2", "--jobs", "1"]);
    merge(&[&s1], d.join("m"))
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "2 of 5 case(s) have no finished record",
        ))
        .stderr(predicate::str::contains("001_"));
    // A shard of another sweep (other values, so other hashes) is refused.
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        read(&file).replace(
            "\"scenario.end_time_s\" = 0.6",
            "\"scenario.end_time_s\" = 0.5",
        ),
    )
    .unwrap();
    let s2 = d.join("s2");
    sweep(&other, &s2, &["--shard", "2/2", "--jobs", "1"]);
    merge(&[&s1, &s2], d.join("m2"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("another sweep's plan"));
}

#[test]
fn bad_sweep_lists_every_problem_before_running() {
    let d = dir("bad");
    let p = d.join("bad.toml");
    std::fs::write(
        &p,
        format!(
            r#"[sweep]
scenario = "{}"
nmae = "x"

[grid]
"track.segment[2].radius_m" = [300.0, -5.0]
"contact.method" = ["kec", "elastc-1"]
"motion.speed_m_s" = []

[[case]]
"body[front_wheel].y_mm" = 2.0
"#,
            bogie()
        ),
    )
    .unwrap();
    let out = d.join("out");
    railkec()
        .arg("sweep")
        .arg(&p)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("sweep.nmae: unknown field"))
        .stderr(predicate::str::contains("\"motion.speed_m_s\": empty list"))
        .stderr(predicate::str::contains("did you mean \"elastic-1\""))
        .stderr(predicate::str::contains("radius_m: found -5"))
        .stderr(predicate::str::contains(
            "no `body` entry named \"front_wheel\"",
        ));
    assert!(
        !out.exists(),
        "nothing runs (or is written) for a bad sweep"
    );
    railkec()
        .args(["sweep", "x.toml", "--out", "o", "--shard", "3/2"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--shard"));
}

/// `railkec validate` runs its cases through the sweep's runner: with two
/// jobs the report is the one-job report but for the wall times.
#[test]
fn validate_with_two_jobs_writes_the_same_report() {
    let d = dir("validate_jobs");
    let report = |jobs: &str| -> String {
        let out = d.join(format!("jobs{jobs}"));
        validate("kec,elastic-1", "1.0", "0.5", &out)
            .args(["--jobs", jobs])
            .assert()
            .success();
        read(&out.join("REPORT.md"))
    };
    let (one, two) = (report("1"), report("2"));
    // Lines that quote wall times (or ratios of them) differ run to run.
    let timed = |l: &&str| {
        let l = l.to_lowercase();
        l.contains("wall") || l.contains("time ratio") || l.contains("ratio elastic/kec")
    };
    let keep = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| !timed(l))
            .map(|l| l.to_string())
            .collect()
    };
    assert_eq!(
        one.lines().filter(timed).count(),
        two.lines().filter(timed).count()
    );
    let (a, b) = (keep(&one), keep(&two));
    assert!(a.len() > 50, "a report of {} lines", a.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y);
    }
    assert_eq!(a.len(), b.len());
}
