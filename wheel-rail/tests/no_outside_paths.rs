//! Keeps the workspace's tests self-contained (issue 18): no Rust source
//! (`src/`, `tests/`, `benches/`, `examples/` of every crate) and no
//! scenario or test-input TOML file may name an absolute path in a string
//! literal, so that no test reads (or skips on) a file outside the
//! repository. Data a test needs ships in the repository and is found from
//! `CARGO_MANIFEST_DIR`; scratch output goes to `CARGO_TARGET_TMPDIR` or a
//! fresh directory under `std::env::temp_dir()`. Comments may cite any path.
//!
//! Allowed: `/dev/null` (an output sink) and paths under `/nonexistent/`
//! (deliberately missing, to test the I/O error).

use std::path::{Path, PathBuf};

/// String literals of Rust source `src` (contents between the quotes,
/// escapes left as written; raw strings included), with their line numbers.
/// Comments, char literals and lifetimes are skipped.
fn string_literals(src: &str) -> Vec<(usize, String)> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        match c[i] {
            '\n' => {
                line += 1;
                i += 1;
            }
            '/' if c.get(i + 1) == Some(&'/') => {
                while i < c.len() && c[i] != '\n' {
                    i += 1;
                }
            }
            '/' if c.get(i + 1) == Some(&'*') => {
                i += 2;
                while i + 1 < c.len() && !(c[i] == '*' && c[i + 1] == '/') {
                    if c[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
                i += 2;
            }
            'r' if matches!(c.get(i + 1), Some('"') | Some('#'))
                && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_')) =>
            {
                let mut j = i + 1;
                let mut hashes = 0;
                while c.get(j) == Some(&'#') {
                    hashes += 1;
                    j += 1;
                }
                if c.get(j) != Some(&'"') {
                    i += 1;
                    continue;
                }
                let start_line = line;
                let mut s = String::new();
                j += 1;
                while j < c.len() {
                    if c[j] == '"' && (0..hashes).all(|k| c.get(j + 1 + k) == Some(&'#')) {
                        break;
                    }
                    if c[j] == '\n' {
                        line += 1;
                    }
                    s.push(c[j]);
                    j += 1;
                }
                out.push((start_line, s));
                i = j + 1 + hashes;
            }
            '"' => {
                let start_line = line;
                let mut s = String::new();
                let mut j = i + 1;
                while j < c.len() && c[j] != '"' {
                    if c[j] == '\\' {
                        s.push(c[j]);
                        j += 1;
                    }
                    if c[j] == '\n' {
                        line += 1;
                    }
                    s.push(c[j]);
                    j += 1;
                }
                out.push((start_line, s));
                i = j + 1;
            }
            '\'' => {
                // Char literal ('x', '\n', '\u{..}') or a lifetime ('a).
                if c.get(i + 1) == Some(&'\\') {
                    let mut j = i + 2;
                    while j < c.len() && c[j] != '\'' {
                        j += 1;
                    }
                    i = j + 1;
                } else if c.get(i + 2) == Some(&'\'') {
                    i += 3;
                } else {
                    i += 1;
                }
            }
            _ => i += 1,
        }
    }
    out
}

/// Whether a literal names an absolute path (Unix `/dir/...` with at least
/// two components, a home path `~/...`, or a Windows drive `C:\...`) other
/// than the allowed ones.
fn is_outside_path(lit: &str) -> bool {
    let mut ch = lit.chars();
    let first = ch.next();
    let second = ch.next();
    let unix = first == Some('/')
        && second.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
        && lit[1..].contains('/');
    let home = first == Some('~') && second == Some('/');
    let b = lit.as_bytes();
    let drive = b.len() > 2
        && b[0].is_ascii_alphabetic()
        && b[1] == b':'
        && (b[2] == b'\\' || b[2] == b'/');
    let allowed = lit == "/dev/null" || lit.starts_with("/nonexistent/");
    (unix || home || drive) && !allowed
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn files(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd {
        let p = e.expect("directory entry").path();
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files(&p, ext, out);
            }
        } else if p.extension().is_some_and(|x| x == ext) {
            out.push(p);
        }
    }
}

#[test]
fn no_source_or_input_names_a_path_outside_the_repository() {
    let root = workspace();
    let mut rs = Vec::new();
    let mut toml = Vec::new();
    for e in std::fs::read_dir(&root).expect("workspace root") {
        let crate_dir = e.expect("entry").path();
        if !crate_dir.join("Cargo.toml").is_file() || crate_dir == root {
            continue;
        }
        for sub in ["src", "tests", "benches", "examples"] {
            files(&crate_dir.join(sub), "rs", &mut rs);
        }
    }
    for sub in ["scenarios", "tests"] {
        files(&root.join(sub), "toml", &mut toml);
    }
    assert!(
        rs.len() > 50,
        "only {} Rust files found under {}",
        rs.len(),
        root.display()
    );
    assert!(toml.len() > 5, "only {} TOML files found", toml.len());
    let mut found = Vec::new();
    for f in &rs {
        let text = std::fs::read_to_string(f).expect("read source");
        for (line, lit) in string_literals(&text) {
            if is_outside_path(&lit) {
                found.push(format!("{}:{line}: \"{lit}\"", f.display()));
            }
        }
    }
    for f in &toml {
        let text = std::fs::read_to_string(f).expect("read TOML");
        for (k, l) in text.lines().enumerate() {
            let code = l.split('#').next().unwrap_or("");
            for lit in code.split(['"', '\'']).skip(1).step_by(2) {
                if is_outside_path(lit) {
                    found.push(format!("{}:{}: \"{lit}\"", f.display(), k + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "absolute paths outside the repository:\n{}",
        found.join("\n")
    );
}

/// The scanner itself: literals found, comments and char literals skipped,
/// and the rule catches what it must. (The sample writes path separators as
/// `|`, replaced at run time, so that this file passes its own check.)
#[test]
fn the_scanner_finds_absolute_paths_in_literals_only() {
    let src = concat!(
        "// \"|in|a|comment\"\n",
        "let a = '\"'; let b: &'static str = \"|abs|path.csv\";\n",
        "/* \"|block|comment\" */ let c = r#\"|raw|x\"#;\n",
        "let d = \"rel|path\"; let e = \"a \\\" b\";\n"
    )
    .replace('|', "/");
    let lits = string_literals(&src);
    let texts: Vec<String> = lits.iter().map(|(_, s)| s.replace('/', "|")).collect();
    assert_eq!(texts, ["|abs|path.csv", "|raw|x", "rel|path", "a \\\" b"]);
    assert_eq!(lits[0].0, 2);
    assert!(lits.iter().take(2).all(|(_, s)| is_outside_path(s)));
    let p = |s: &str| s.replace('|', "/");
    assert!(is_outside_path(&p("~|data.csv")));
    assert!(is_outside_path(&p("|home|me|data.csv")));
    assert!(is_outside_path(&["C", ":\\data\\x.csv"].concat()));
    assert!(!is_outside_path(&p("rel|path")) && !is_outside_path(&p("|dev|null")));
    assert!(!is_outside_path(&p("m|s")) && !is_outside_path(&p("| 2|")));
    assert!(!is_outside_path(&p("|nonexistent|irr.csv")));
    assert!(!is_outside_path(&p("|x")));
}
