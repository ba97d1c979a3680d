//! The bad-input corpus in `tests/bad-input/`: each `NAME.expect` gives the
//! command line (`args:`, with `{file}` the case's input, `{dir}` the corpus
//! folder and `{tmp}` a scratch folder) and the texts the error message must
//! contain (`expect:`). Every case must exit non-zero, name what is wrong,
//! and never panic.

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
            }
        }
        assert!(
            !args.is_empty() && !expects.is_empty(),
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
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
