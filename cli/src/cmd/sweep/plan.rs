//! Phase 1 of a sweep: read the sweep file, expand its grid and case list
//! into cases of overrides, resolve every case's scenario and list every
//! problem of every case at once before anything runs.
//!
//! The format is documented in `docs/sweep.md`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use toml::Value;
use vehicle::scenario::{Override, Scenario, read_scenario_with};

/// One case of a sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// 0-based position in the sweep (deterministic: grid cases first, in
    /// grid order, then the `[[case]]` entries in file order).
    pub index: usize,
    /// Folder name, e.g. `003_radius_m-300_method-kec`.
    pub name: String,
    /// The overrides of this case: the sweep's `[set]` first, then its own.
    pub overrides: Vec<Override>,
    /// The swept parameters of this case, `(path, TOML value text)`, in the
    /// sweep's parameter order (a parameter the case does not set is absent).
    pub values: Vec<(String, String)>,
    /// The resolved scenario.
    pub scenario: Scenario,
    /// Stable hash of the resolved scenario (16 hex digits), for resuming.
    pub hash: String,
}

/// A read and checked sweep.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// Sweep name (`[sweep] name`, default the file stem).
    pub name: String,
    /// Free text.
    pub description: String,
    /// The base scenario as written in the sweep file.
    pub scenario_text: String,
    /// The base scenario file (resolved against the sweep file's folder).
    pub scenario: PathBuf,
    /// The overrides of every case (`[set]`), `(path, TOML value text)`.
    pub set: Vec<(String, String)>,
    /// The swept parameter paths, in column order: grid axes in file order,
    /// then paths that only `[[case]]` entries set.
    pub parameters: Vec<String>,
    /// Every case, in order.
    pub cases: Vec<Case>,
}

impl SweepPlan {
    /// The cases of shard `k` of `n` (1-based `k`): every `n`-th case from
    /// the `k`-th, so each shard gets a mix of the grid.
    pub fn shard(&self, k: usize, n: usize) -> Vec<&Case> {
        self.cases.iter().filter(|c| c.index % n == k - 1).collect()
    }
}

/// Parses `K/N` of `--shard` (1 <= K <= N).
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad =
        || anyhow::anyhow!("--shard: found \"{text}\", expected K/N with 1 <= K <= N, e.g. 2/8");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// FNV-1a, 64 bit: a hash that is the same on every machine and release.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The text a case's hash is taken of: the tool's version and the resolved
/// scenario's Debug text, with the scenario file reduced to its name and an
/// irregularity file given relative to the scenario's folder (so the same
/// sweep run from another folder or host resumes and merges).
pub fn resolved_text(s: &Scenario) -> String {
    let mut s = s.clone();
    // Files the scenario names are resolved against its folder: keep them
    // relative to it, so the text does not depend on where the folder is.
    if let (Some(dir), Some(irr)) = (s.file.parent(), &s.track.irregularities)
        && let Ok(rel) = irr.strip_prefix(dir)
    {
        s.track.irregularities = Some(rel.to_path_buf());
    }
    s.file = PathBuf::from(s.file.file_name().unwrap_or_default());
    format!("railkec {}\n{s:#?}\n", env!("CARGO_PKG_VERSION"))
}

/// Flattens a table of overrides into `(dotted path, value)` in key order;
/// nested tables (from unquoted dotted keys) join their keys with dots.
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) => flatten(&path, sub, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// Byte position of each flattened key of table `key` (for file order: the
/// `toml` table sorts its keys).
fn key_positions(text: &str, table: &str) -> Vec<(String, usize)> {
    fn walk(prefix: &str, t: &toml::de::DeTable<'_>, out: &mut Vec<(String, usize)>) {
        for (k, v) in t {
            let name = k.get_ref().as_ref();
            let path = if prefix.is_empty() {
                name.to_string()
            } else {
                format!("{prefix}.{name}")
            };
            match v.get_ref() {
                toml::de::DeValue::Table(sub) => walk(&path, sub, out),
                _ => out.push((path, k.span().start)),
            }
        }
    }
    let mut out = Vec::new();
    if let Ok(root) = toml::de::DeTable::parse(text)
        && let Some((_, v)) = root
            .get_ref()
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == table)
        && let toml::de::DeValue::Table(t) = v.get_ref()
    {
        walk("", t, &mut out);
    }
    out
}

/// A scalar TOML value as override text (strings quoted), or why not.
fn value_text(v: &Value) -> Result<String, String> {
    match v {
        Value::Array(_) | Value::Table(_) => Err(format!(
            "found {}, expected a single number, string or boolean",
            if matches!(v, Value::Array(_)) {
                "an array"
            } else {
                "a table"
            }
        )),
        other => Ok(other.to_string()),
    }
}

/// The value as a table cell: strings without their quotes.
pub fn cell_text(toml_text: &str) -> String {
    toml_text
        .strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .map_or_else(|| toml_text.to_string(), |s| s.to_string())
}

fn slug(values: &[(String, String)]) -> String {
    let mut s = String::new();
    for (path, v) in values {
        let last = path.rsplit('.').next().unwrap_or(path);
        let last = last.split('[').next().unwrap_or(last);
        if !s.is_empty() {
            s.push('_');
        }
        s.push_str(last);
        s.push('-');
        s.extend(cell_text(v).chars().map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        }));
    }
    s.chars().take(80).collect()
}

/// Reads a sweep file and every case's scenario; all problems of the file
/// and of every case are listed in one error.
pub fn read_plan(path: &Path) -> Result<SweepPlan> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let root: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}: {e}", path.display()))?;
    let mut problems: Vec<String> = Vec::new();
    let p = |field: &str, msg: String| format!("{}: {field}: {msg}", path.display());
    for k in root.keys() {
        if !["sweep", "set", "grid", "case"].contains(&k.as_str()) {
            problems.push(p(
                k,
                "unknown table (known: [sweep], [set], [grid], [[case]])".into(),
            ));
        }
    }
    let (mut name, mut description, mut scenario_text) = (None, String::new(), None);
    match root.get("sweep") {
        Some(Value::Table(t)) => {
            for (k, v) in t {
                match (k.as_str(), v) {
                    ("name", Value::String(s)) => name = Some(s.clone()),
                    ("description", Value::String(s)) => description = s.clone(),
                    ("scenario", Value::String(s)) => scenario_text = Some(s.clone()),
                    ("name" | "description" | "scenario", _) => {
                        problems.push(p(&format!("sweep.{k}"), "expected a string".into()))
                    }
                    _ => problems.push(p(
                        &format!("sweep.{k}"),
                        "unknown field (known: name, description, scenario)".into(),
                    )),
                }
            }
        }
        _ => problems.push(p(
            "sweep",
            "missing [sweep] table with scenario = \"BASE.toml\"".into(),
        )),
    }
    if scenario_text.is_none() && root.get("sweep").is_some() {
        problems.push(p(
            "sweep.scenario",
            "missing; expected the base scenario file (relative to this file)".into(),
        ));
    }
    let name = name.unwrap_or_else(|| {
        path.file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().to_string())
    });
    let scenario = scenario_text.as_ref().map(|s| {
        let p = Path::new(s);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            path.parent().unwrap_or(Path::new(".")).join(p)
        }
    });

    // [set]: overrides of every case.
    let mut fixed: Vec<Override> = Vec::new();
    let mut fixed_paths: Vec<String> = Vec::new();
    match root.get("set") {
        None => {}
        Some(Value::Table(t)) => {
            let mut flat = Vec::new();
            flatten("", t, &mut flat);
            for (k, v) in flat {
                match value_text(&v) {
                    Ok(s) => {
                        fixed.push(Override::new(k.clone(), s));
                        fixed_paths.push(k);
                    }
                    Err(m) => problems.push(p(&format!("set.\"{k}\""), m)),
                }
            }
        }
        Some(_) => problems.push(p("set", "expected a table of PATH = VALUE".into())),
    }

    // [grid]: axes in file order, the last varies fastest.
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    match root.get("grid") {
        None => {}
        Some(Value::Table(t)) => {
            let mut flat = Vec::new();
            flatten("", t, &mut flat);
            let pos = key_positions(&text, "grid");
            flat.sort_by_key(|(k, _)| {
                pos.iter()
                    .find(|(pk, _)| pk == k)
                    .map_or(usize::MAX, |(_, at)| *at)
            });
            for (k, v) in flat {
                let field = format!("grid.\"{k}\"");
                if fixed_paths.contains(&k) {
                    problems.push(p(&field, "also set in [set]; keep one".into()));
                }
                match v {
                    Value::Array(items) if !items.is_empty() => {
                        let mut vals = Vec::new();
                        for (i, item) in items.iter().enumerate() {
                            match value_text(item) {
                                Ok(s) => {
                                    if vals.contains(&s) {
                                        problems.push(p(
                                            &format!("{field}[{i}]"),
                                            format!("value {s} is listed twice"),
                                        ));
                                    }
                                    vals.push(s)
                                }
                                Err(m) => problems.push(p(&format!("{field}[{i}]"), m)),
                            }
                        }
                        axes.push((k, vals));
                    }
                    Value::Array(_) => problems.push(p(&field, "empty list of values".into())),
                    _ => problems.push(p(
                        &field,
                        "expected a list of values, e.g. [5.0, 10.0] or [\"kec\", \"elastic-1\"]"
                            .into(),
                    )),
                }
            }
        }
        Some(_) => problems.push(p("grid", "expected a table of PATH = [VALUES]".into())),
    }

    // [[case]]: explicit cases.
    let mut explicit: Vec<Vec<(String, String)>> = Vec::new();
    match root.get("case") {
        None => {}
        Some(Value::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                let Value::Table(t) = item else {
                    problems.push(p(&format!("case[{}]", i + 1), "expected a table".into()));
                    continue;
                };
                let mut flat = Vec::new();
                flatten("", t, &mut flat);
                if flat.is_empty() {
                    problems.push(p(
                        &format!("case[{}]", i + 1),
                        "no overrides; expected PATH = VALUE entries".into(),
                    ));
                }
                let mut vals = Vec::new();
                for (k, v) in flat {
                    match value_text(&v) {
                        Ok(s) => vals.push((k, s)),
                        Err(m) => problems.push(p(&format!("case[{}].\"{k}\"", i + 1), m)),
                    }
                }
                explicit.push(vals);
            }
        }
        Some(_) => problems.push(p("case", "expected a list of tables ([[case]])".into())),
    }
    if axes.is_empty() && explicit.is_empty() && problems.is_empty() {
        problems.push(p(
            "grid",
            "no cases: give a [grid] of PATH = [VALUES] and/or [[case]] entries".into(),
        ));
    }

    // Expand: the cartesian product of the axes (last fastest), then the cases.
    let mut combos: Vec<Vec<(String, String)>> = Vec::new();
    if !axes.is_empty() {
        let n: usize = axes.iter().map(|(_, v)| v.len()).product();
        for i in 0..n {
            let mut rest = i;
            let mut c = vec![(String::new(), String::new()); axes.len()];
            for (a, (k, vals)) in axes.iter().enumerate().rev() {
                c[a] = (k.clone(), vals[rest % vals.len()].clone());
                rest /= vals.len();
            }
            combos.push(c);
        }
    }
    combos.extend(explicit);
    let mut parameters: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
    for c in &combos {
        for (k, _) in c {
            if !parameters.contains(k) {
                parameters.push(k.clone());
            }
        }
    }
    let width = combos.len().saturating_sub(1).to_string().len().max(3);
    let mut cases = Vec::new();
    let mut case_problems: Vec<(String, Vec<String>)> = Vec::new();
    if let Some(base) = &scenario {
        if !base.exists() {
            problems.push(p(
                "sweep.scenario",
                format!("file {} does not exist", base.display()),
            ));
        } else {
            for (index, combo) in combos.into_iter().enumerate() {
                let mut values: Vec<(String, String)> = Vec::new();
                for par in &parameters {
                    if let Some(v) = combo.iter().find(|(k, _)| k == par) {
                        values.push(v.clone());
                    }
                }
                let mut overrides = fixed.clone();
                overrides.extend(
                    values
                        .iter()
                        .map(|(k, v)| Override::new(k.clone(), v.clone())),
                );
                let case_name = format!("{index:0width$}_{}", slug(&values));
                match read_scenario_with(base, &overrides) {
                    Ok(s) => {
                        let hash = format!("{:016x}", fnv1a64(resolved_text(&s).as_bytes()));
                        cases.push(Case {
                            index,
                            name: case_name,
                            overrides,
                            values,
                            scenario: s,
                            hash,
                        });
                    }
                    Err(d) => {
                        for x in d {
                            let text = x.to_string();
                            match case_problems.iter_mut().find(|(t, _)| *t == text) {
                                Some((_, names)) => names.push(case_name.clone()),
                                None => case_problems.push((text, vec![case_name.clone()])),
                            }
                        }
                    }
                }
            }
        }
    }
    // A problem shared by several cases is listed once, with their names.
    for (text, names) in case_problems {
        let who = if names.len() == 1 {
            format!("case {}", names[0])
        } else if names.len() <= 4 {
            format!("cases {}", names.join(", "))
        } else {
            format!("{} cases ({}, ...)", names.len(), names[..3].join(", "))
        };
        problems.push(format!("{who}: {text}"));
    }
    if !problems.is_empty() {
        bail!(
            "{} problem(s) in the sweep:\n  {}",
            problems.len(),
            problems.join("\n  ")
        );
    }
    Ok(SweepPlan {
        name,
        description,
        scenario_text: scenario_text.unwrap_or_default(),
        scenario: scenario.unwrap_or_default(),
        set: fixed
            .iter()
            .map(|o| (o.path.clone(), o.value.clone()))
            .collect(),
        parameters,
        cases,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_published_vectors() {
        // Test vectors of the FNV reference (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn shard_parsing() {
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        assert!(parse_shard("0/2").is_err());
        assert!(parse_shard("3/2").is_err());
        assert!(parse_shard("x").is_err());
    }

    #[test]
    fn grid_expands_in_file_order_last_axis_fastest_then_cases() {
        let dir = std::env::temp_dir().join(format!("railkec_plan_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/bogie_r1000.toml");
        let file = dir.join("s.toml");
        // "track..." before "contact...": file order, not alphabetical.
        std::fs::write(
            &file,
            format!(
                "[sweep]\nscenario = {:?}\n[grid]\n\"track.segment[2].radius_m\" = [300.0, 600.0]\ncontact.method = [\"kec\", \"elastic-1\", \"elastic-2\"]\n[[case]]\n\"motion.speed_m_s\" = 12.0\n",
                base.display().to_string()
            ),
        )
        .unwrap();
        let plan = read_plan(&file).expect("valid sweep");
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(
            plan.parameters,
            [
                "track.segment[2].radius_m",
                "contact.method",
                "motion.speed_m_s"
            ]
        );
        let names: Vec<&str> = plan.cases.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "000_radius_m-300.0_method-kec",
                "001_radius_m-300.0_method-elastic-1",
                "002_radius_m-300.0_method-elastic-2",
                "003_radius_m-600.0_method-kec",
                "004_radius_m-600.0_method-elastic-1",
                "005_radius_m-600.0_method-elastic-2",
                "006_speed_m_s-12.0",
            ]
        );
        // The overrides reached the resolved scenarios.
        assert_eq!(plan.cases[4].scenario.contact.preset, "elastic-1");
        assert!(matches!(
            plan.cases[4].scenario.track.segments[2],
            vehicle::scenario::schema::SegmentSpec::Curve { radius_m, .. } if radius_m == 600.0
        ));
        assert_eq!(plan.cases[6].scenario.motion.speed_m_s, 12.0);
        // Distinct scenarios, distinct hashes; shards partition the cases.
        let mut hashes: Vec<&str> = plan.cases.iter().map(|c| c.hash.as_str()).collect();
        hashes.sort();
        hashes.dedup();
        assert_eq!(hashes.len(), 7);
        let idx = |k| plan.shard(k, 3).iter().map(|c| c.index).collect::<Vec<_>>();
        assert_eq!(
            (idx(1), idx(2), idx(3)),
            (vec![0, 3, 6], vec![1, 4], vec![2, 5])
        );
    }

    #[test]
    fn cell_and_slug() {
        assert_eq!(cell_text("\"kec\""), "kec");
        assert_eq!(cell_text("300.0"), "300.0");
        let s = slug(&[
            ("track.segment[2].radius_m".into(), "300.0".into()),
            ("contact.method".into(), "\"elastic-1\"".into()),
        ]);
        assert_eq!(s, "radius_m-300.0_method-elastic-1");
    }
}
