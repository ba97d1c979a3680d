//! The bad-input corpus in `tests/bad-input/`: each `NAME.expect` gives the
//! command line (`args:`, with `{file}` the case's input, `{dir}` the corpus
//! folder and `{tmp}` a scratch folder) and the texts the error message must
//! contain (`expect:`), or a text and the range the number right after it
//! must lie in (`expect_range: TEXT | LO HI`). Every case must exit
//! non-zero, name what is wrong, and never panic.

mod common;

use std::path::{Path, PathBuf};

use common::railkec;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-input")
}

#[test]
fn every_bad_input_gives_its_message_and_no_panic() {
    let dir = corpus();
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("corpus folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "expect"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 10, "corpus has only {} cases", cases.len());
    let mut failures = Vec::new();
    for case in &cases {
        let stem = case.file_stem().unwrap().to_string_lossy().to_string();
        let spec = std::fs::read_to_string(case).unwrap();
        let input = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.file_stem().is_some_and(|s| s == stem.as_str()) && p != case)
            .unwrap_or_else(|| panic!("{stem}: no input file beside {}", case.display()));
        let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join("bad-input")
            .join(&stem);
        std::fs::create_dir_all(&tmp).unwrap();
        let mut args = Vec::new();
        let mut expects = Vec::new();
        let mut ranges = Vec::new();
        for line in spec.lines() {
            if let Some(a) = line.strip_prefix("args:") {
                args = a
                    .split_whitespace()
                    .map(|w| {
                        w.replace("{file}", &input.to_string_lossy())
                            .replace("{dir}", &dir.to_string_lossy())
                            .replace("{tmp}", &tmp.to_string_lossy())
                    })
                    .collect();
            } else if let Some(e) = line.strip_prefix("expect:") {
                expects.push(e.trim().to_string());
            } else if let Some(e) = line.strip_prefix("expect_range:") {
                ranges.push(parse_range(&stem, e));
            }
        }
        assert!(
            !args.is_empty() && (!expects.is_empty() || !ranges.is_empty()),
            "{stem}: malformed .expect"
        );
        let out = railkec().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            failures.push(format!("{stem}: exited 0"));
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            failures.push(format!("{stem}: panicked:\n{stderr}"));
        }
        for e in &expects {
            if !stderr.contains(e.as_str()) {
                failures.push(format!(
                    "{stem}: message lacks {e:?}; stderr was:\n{stderr}"
                ));
            }
        }
        for (prefix, lo, hi) in &ranges {
            let v = stderr.split_once(prefix.as_str()).and_then(|(_, rest)| {
                let end = rest
                    .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
                    .unwrap_or(rest.len());
                rest[..end].parse::<f64>().ok()
            });
            match v {
                Some(v) if (*lo..=*hi).contains(&v) => {}
                Some(v) => failures.push(format!(
                    "{stem}: {prefix:?} is followed by {v}, outside [{lo}, {hi}]; stderr was:\n{stderr}"
                )),
                None => failures.push(format!(
                    "{stem}: message lacks {prefix:?} followed by a number; stderr was:\n{stderr}"
                )),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// `TEXT | LO HI` of an `expect_range:` line.
fn parse_range(stem: &str, spec: &str) -> (String, f64, f64) {
    let (text, bounds) = spec
        .split_once('|')
        .unwrap_or_else(|| panic!("{stem}: expect_range needs `TEXT | LO HI`"));
    let b: Vec<f64> = bounds
        .split_whitespace()
        .map(|w| w.parse().unwrap_or_else(|_| panic!("{stem}: bound {w:?}")))
        .collect();
    assert!(
        b.len() == 2 && b[0] <= b[1],
        "{stem}: expect_range bounds {b:?}"
    );
    (text.trim_start().to_string(), b[0], b[1])
}
