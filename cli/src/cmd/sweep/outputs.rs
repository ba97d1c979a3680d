//! Phase 3 of a sweep: per-case records (`case.json` in each case folder),
//! the tables over cases (`sweep.csv`, `sweep.json`), the plan file that
//! shards and merges agree on (`plan.json`) and the plots against each swept
//! parameter.
//!
//! The tables are always assembled from the case folders' `case.json`
//! files, by the same function for a single run and for a merge of shards,
//! so a merge gives the same bytes as an unsharded run with the same cases.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use vehicle::summary::mean_last;
use vehicle::{FinalState, RunResult};

use super::plan::{SweepPlan, cell_text};
use crate::cmd::run::RunOutcome;
use crate::plot::{Panel, Series, draw_panels};

/// File name of a case's record.
pub const CASE_FILE: &str = "case.json";
/// File name of the resolved scenario text the hash is taken of.
pub const RESOLVED_FILE: &str = "resolved_scenario.txt";
/// File name of the plan.
pub const PLAN_FILE: &str = "plan.json";

/// One case's record: what `sweep.csv` shows for it.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRecord {
    /// Case (folder) name.
    pub name: String,
    /// Position in the sweep.
    pub index: usize,
    /// Hash of the resolved scenario.
    pub hash: String,
    /// `(path, TOML value text)` of the swept parameters.
    pub values: Vec<(String, String)>,
    /// `completed`, a stop kind (`derailment`, `lift-off`,
    /// `non-convergence`, `stopped`) or `error` (did not run).
    pub status: String,
    /// Why it stopped or did not run.
    pub reason: Option<String>,
    /// Summary quantities in engineering units, in column order.
    pub quantities: Vec<(String, f64)>,
}

impl CaseRecord {
    /// Whether a rerun may reuse this record (a set-up error is retried).
    pub fn is_finished(&self) -> bool {
        self.status != "error"
    }
}

/// The record of a finished run: stationary (or at-stop) y and yaw per
/// body; per wheel the normal force, the lateral and vertical rail forces Y
/// and Q, Y/Q and its maximum over the run, the wear number; simulated and
/// wall time and the counters.
pub fn record_of(
    name: &str,
    index: usize,
    hash: &str,
    values: &[(String, String)],
    outcome: &Result<RunOutcome>,
) -> CaseRecord {
    let base = |status: &str, reason: Option<String>, quantities| CaseRecord {
        name: name.to_string(),
        index,
        hash: hash.to_string(),
        values: values.to_vec(),
        status: status.to_string(),
        reason,
        quantities,
    };
    match outcome {
        Err(e) => base("error", Some(format!("{e:#}")), Vec::new()),
        Ok(o) => {
            let r = &o.result;
            let (status, reason) = match &r.failure {
                None => ("completed".to_string(), None),
                Some(f) => (f.kind().to_string(), Some(f.to_string())),
            };
            base(&status, reason, quantities(r))
        }
    }
}

fn quantities(r: &RunResult) -> Vec<(String, f64)> {
    let sm = &r.summary;
    let ts = &r.series;
    let reduce = |v: Option<Vec<f64>>| -> f64 {
        let Some(v) = v else { return f64::NAN };
        match sm.final_state {
            FinalState::StationaryMean { window } => mean_last(&ts.t, &v, window),
            FinalState::AtStop { .. } => v.last().copied().unwrap_or(f64::NAN),
        }
    };
    let mut q = vec![("simulated_s".to_string(), sm.simulated)];
    for b in &sm.bodies {
        q.push((format!("{}.y_mm", b.name), b.y * 1e3));
        q.push((format!("{}.yaw_mrad", b.name), b.yaw * 1e3));
    }
    for w in &sm.wheels {
        let key = format!("{}.{}", w.wheelset, w.side);
        let element = r
            .wheelsets
            .iter()
            .find(|x| x.name == w.wheelset)
            .map(|x| x.contact_element.clone())
            .unwrap_or_default();
        let out = |o: &str| reduce(ts.output(&format!("{element}.{}.{o}", w.side)));
        q.push((format!("{key}.fn_kn"), w.normal * 1e-3));
        q.push((format!("{key}.y_kn"), out("qy") * 1e-3));
        q.push((format!("{key}.q_kn"), out("qz") * 1e-3));
        q.push((format!("{key}.y_over_q"), w.y_over_q));
        q.push((format!("{key}.y_over_q_max"), w.y_over_q_max));
        q.push((format!("{key}.tgamma_n"), w.tgamma));
    }
    let st = &sm.stats;
    q.push(("wall_s".into(), st.wall_s));
    for (k, v) in [
        ("steps", st.steps),
        ("rejected_steps", st.rejected_steps),
        ("rhs_evals", st.rhs_evals),
        ("jacobian_evals", st.jacobian_evals),
        ("lu_factorisations", st.lu_factorisations),
        ("contact_evals", st.contact_evals),
    ] {
        q.push((k.into(), v as f64));
    }
    q
}

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn record_json(r: &CaseRecord) -> Value {
    json!({
        "name": r.name,
        "index": r.index,
        "hash": r.hash,
        "values": r.values.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
        "status": r.status,
        "reason": r.reason,
        "quantities": r.quantities.iter().map(|(k, v)| json!([k, num(*v)])).collect::<Vec<_>>(),
    })
}

/// Writes `text` to `path` through a temporary file and a rename, so a
/// reader never sees half a file.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_extension(format!("tmp.{}.{n}", std::process::id()));
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// Writes a case's record and its resolved scenario into its folder.
pub fn write_record(dir: &Path, r: &CaseRecord, resolved: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join(RESOLVED_FILE), resolved)
        .with_context(|| format!("writing {}", dir.join(RESOLVED_FILE).display()))?;
    write_atomic(
        &dir.join(CASE_FILE),
        &(serde_json::to_string_pretty(&record_json(r))? + "\n"),
    )
}

/// Reads a case's record, `None` if absent or unreadable.
pub fn read_record(dir: &Path) -> Option<CaseRecord> {
    let text = std::fs::read_to_string(dir.join(CASE_FILE)).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    let pairs = |key: &str| -> Option<Vec<(String, Value)>> {
        v.get(key)?
            .as_array()?
            .iter()
            .map(|p| Some((p.get(0)?.as_str()?.to_string(), p.get(1)?.clone())))
            .collect()
    };
    Some(CaseRecord {
        name: v.get("name")?.as_str()?.to_string(),
        index: v.get("index")?.as_u64()? as usize,
        hash: v.get("hash")?.as_str()?.to_string(),
        values: pairs("values")?
            .into_iter()
            .map(|(k, x)| Some((k, x.as_str()?.to_string())))
            .collect::<Option<_>>()?,
        status: v.get("status")?.as_str()?.to_string(),
        reason: v.get("reason")?.as_str().map(|s| s.to_string()),
        quantities: pairs("quantities")?
            .into_iter()
            .map(|(k, x)| (k, x.as_f64().unwrap_or(f64::NAN)))
            .collect(),
    })
}

/// The plan as JSON: what every shard and the merge agree on.
pub fn plan_json(plan: &SweepPlan) -> Value {
    json!({
        "sweep": plan.name,
        "description": plan.description,
        "scenario": plan.scenario_text,
        "set": plan.set.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
        "parameters": plan.parameters,
        "cases": plan.cases.iter().map(|c| json!({
            "name": c.name, "index": c.index, "hash": c.hash,
            "values": c.values.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// A plan as read back from `plan.json` (for merging).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFile {
    /// The JSON text's value.
    pub value: Value,
    /// Sweep name.
    pub name: String,
    /// Base scenario as written.
    pub scenario: String,
    /// The overrides of every case, `(path, TOML value text)`.
    pub set: Vec<(String, String)>,
    /// Swept parameters.
    pub parameters: Vec<String>,
    /// `(name, hash)` of every case in order.
    pub cases: Vec<(String, String)>,
}

/// Reads `DIR/plan.json`.
pub fn read_plan_file(dir: &Path) -> Result<PlanFile> {
    let p = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "reading {} (is {} a sweep output folder?)",
            p.display(),
            dir.display()
        )
    })?;
    let value: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
    let bad = || anyhow::anyhow!("{}: not a railkec sweep plan", p.display());
    let s = |v: &Value| v.as_str().map(|s| s.to_string()).ok_or_else(bad);
    let parameters = value["parameters"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(s)
        .collect::<Result<Vec<_>>>()?;
    let cases = value["cases"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|c| Ok((s(&c["name"])?, s(&c["hash"])?)))
        .collect::<Result<Vec<_>>>()?;
    let set = value["set"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|p| Ok((s(&p[0])?, s(&p[1])?)))
        .collect::<Result<Vec<_>>>()?;
    Ok(PlanFile {
        set,
        name: s(&value["sweep"])?,
        scenario: s(&value["scenario"])?,
        parameters,
        cases,
        value,
    })
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "nan".into()
    }
}

/// The quantity columns over all records, in first-seen order.
fn quantity_columns(records: &[CaseRecord]) -> Vec<String> {
    let mut cols: Vec<String> = Vec::new();
    for r in records {
        for (k, _) in &r.quantities {
            if !cols.contains(k) {
                cols.push(k.clone());
            }
        }
    }
    cols
}

/// `sweep.csv`: one row per case: its name, the swept parameters, status and
/// reason, the summary quantities and the hash.
pub fn sweep_csv(parameters: &[String], records: &[CaseRecord]) -> String {
    let cols = quantity_columns(records);
    let mut header = vec!["case".to_string()];
    header.extend(parameters.iter().cloned());
    header.extend(["status".into(), "reason".into()]);
    header.extend(cols.iter().cloned());
    header.push("hash".into());
    let mut out = header
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in records {
        let mut row = vec![r.name.clone()];
        for p in parameters {
            row.push(
                r.values
                    .iter()
                    .find(|(k, _)| k == p)
                    .map_or(String::new(), |(_, v)| cell_text(v)),
            );
        }
        row.push(r.status.clone());
        row.push(r.reason.clone().unwrap_or_default());
        for c in &cols {
            row.push(
                r.quantities
                    .iter()
                    .find(|(k, _)| k == c)
                    .map_or(String::new(), |(_, v)| fmt_num(*v)),
            );
        }
        row.push(r.hash.clone());
        out.push_str(
            &row.iter()
                .map(|f| csv_field(f))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

/// What the tables say about the sweep besides its cases.
#[derive(Debug, Clone, Copy)]
pub struct SweepHead<'a> {
    /// Sweep name.
    pub name: &'a str,
    /// Base scenario as written in the sweep file.
    pub scenario: &'a str,
    /// The overrides of every case, `(path, TOML value text)`.
    pub set: &'a [(String, String)],
    /// Swept parameters, in column order.
    pub parameters: &'a [String],
}

/// `sweep.json`: the sweep's name, base scenario, fixed overrides and
/// parameters, and every case's record.
pub fn sweep_json(head: SweepHead<'_>, records: &[CaseRecord]) -> Value {
    let set: serde_json::Map<String, Value> = head
        .set
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                toml_scalar(v).unwrap_or_else(|| json!(cell_text(v))),
            )
        })
        .collect();
    json!({
        "sweep": head.name,
        "scenario": head.scenario,
        "set": set,
        "parameters": head.parameters,
        "cases": records.iter().map(|r| json!({
            "name": r.name,
            "parameters": r.values.iter().map(|(k, v)| {
                let parsed = toml_scalar(v).unwrap_or_else(|| json!(cell_text(v)));
                (k.clone(), parsed)
            }).collect::<serde_json::Map<_, _>>(),
            "status": r.status,
            "reason": r.reason,
            "quantities": r.quantities.iter().map(|(k, v)| (k.clone(), num(*v))).collect::<serde_json::Map<_, _>>(),
            "hash": r.hash,
        })).collect::<Vec<_>>(),
    })
}

/// A TOML scalar's text as JSON (numbers, booleans, strings).
fn toml_scalar(text: &str) -> Option<Value> {
    let doc: toml::Table = format!("v = {text}").parse().ok()?;
    match doc.get("v")? {
        toml::Value::Integer(i) => Some(json!(i)),
        toml::Value::Float(f) => Some(num(*f)),
        toml::Value::Boolean(b) => Some(json!(b)),
        toml::Value::String(s) => Some(json!(s)),
        _ => None,
    }
}

/// Writes `sweep.csv`, `sweep.json` and the plots for `records` into `out`.
/// Returns the plot files written.
pub fn write_tables(
    out: &Path,
    head: SweepHead<'_>,
    records: &[CaseRecord],
    plots: bool,
) -> Result<Vec<String>> {
    write_atomic(&out.join("sweep.csv"), &sweep_csv(head.parameters, records))?;
    write_atomic(
        &out.join("sweep.json"),
        &(serde_json::to_string_pretty(&sweep_json(head, records))? + "\n"),
    )?;
    if plots {
        sweep_plots(out, head.parameters, records)
    } else {
        Ok(Vec::new())
    }
}

const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(214, 39, 40),
    plotters::style::RGBColor(44, 160, 44),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(148, 103, 189),
    plotters::style::RGBColor(140, 86, 75),
    plotters::style::RGBColor(227, 119, 194),
    plotters::style::RGBColor(127, 127, 127),
];

fn numeric(v: &str) -> Option<f64> {
    match toml_scalar(v)? {
        Value::Number(n) => n.as_f64(),
        _ => None,
    }
}

/// One PNG per numeric swept parameter: the main quantities of the
/// completed cases against it, one line per combination of the other
/// parameters (and per body where the quantity is per body).
pub fn sweep_plots(
    out: &Path,
    parameters: &[String],
    records: &[CaseRecord],
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    let done: Vec<&CaseRecord> = records.iter().filter(|r| r.status == "completed").collect();
    let cols = quantity_columns(records);
    let bodies: Vec<String> = cols
        .iter()
        .filter_map(|c| c.strip_suffix(".y_mm").map(|s| s.to_string()))
        .collect();
    for (pi, par) in parameters.iter().enumerate() {
        let xs: Vec<Option<f64>> = done
            .iter()
            .map(|r| {
                r.values
                    .iter()
                    .find(|(k, _)| k == par)
                    .and_then(|(_, v)| numeric(v))
            })
            .collect();
        if xs.iter().all(|x| x.is_none()) {
            continue;
        }
        // Group by the other parameters' values.
        let group_of = |r: &CaseRecord| -> String {
            let g: Vec<String> = r
                .values
                .iter()
                .filter(|(k, _)| k != par)
                .map(|(k, v)| format!("{}={}", k.rsplit('.').next().unwrap_or(k), cell_text(v)))
                .collect();
            if g.is_empty() {
                "all".into()
            } else {
                g.join(", ")
            }
        };
        let mut groups: Vec<String> = Vec::new();
        for r in &done {
            let g = group_of(r);
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        let q = |r: &CaseRecord, k: &str| {
            r.quantities
                .iter()
                .find(|(n, _)| n == k)
                .map_or(f64::NAN, |(_, v)| *v)
        };
        let max_over = |r: &CaseRecord, suffix: &str| {
            r.quantities
                .iter()
                .filter(|(n, v)| n.ends_with(suffix) && v.is_finite())
                .map(|(_, v)| *v)
                .fold(f64::NAN, f64::max)
        };
        let series_for = |value: &dyn Fn(&CaseRecord) -> f64, suffix: &str, color0: usize| {
            let mut v = Vec::new();
            for (gi, g) in groups.iter().enumerate() {
                let mut pts: Vec<(f64, f64)> = done
                    .iter()
                    .zip(&xs)
                    .filter(|(r, _)| &group_of(r) == g)
                    .filter_map(|(r, x)| x.map(|x| (x, value(r))))
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let label = if suffix.is_empty() {
                    g.clone()
                } else if g == "all" {
                    suffix.to_string()
                } else {
                    format!("{suffix}, {g}")
                };
                v.push(Series::new(
                    &label,
                    pts,
                    PALETTE[(color0 + gi) % PALETTE.len()],
                ));
            }
            v
        };
        let per_body = |qname: &str| -> Vec<Series> {
            let mut v = Vec::new();
            for (bi, b) in bodies.iter().enumerate() {
                let key = format!("{b}.{qname}");
                v.extend(series_for(&|r| q(r, &key), b, bi * groups.len()));
            }
            v
        };
        let x_label = par.clone();
        let panel = |title: &str, y: &str, series: Vec<Series>| Panel {
            title: title.to_string(),
            x_label: x_label.clone(),
            y_label: y.to_string(),
            series,
        };
        // The largest value over the wheels of the per-wheel figure `suffix`.
        let max_panel = |title: &str, y: &str, suffix: &str| {
            panel(title, y, series_for(&|r| max_over(r, suffix), "", 0))
        };
        let panels = vec![
            panel(
                "Stationary lateral displacement",
                "y [mm]",
                per_body("y_mm"),
            ),
            panel("Stationary yaw angle", "yaw [mrad]", per_body("yaw_mrad")),
            max_panel(
                "Largest Y/Q over the wheels and the run",
                "Y/Q max [-]",
                ".y_over_q_max",
            ),
            max_panel(
                "Largest wear number over the wheels",
                "T-gamma [N]",
                ".tgamma_n",
            ),
            max_panel("Largest wheel normal force", "F^n [kN]", ".fn_kn"),
            panel(
                "Wall time",
                "wall [s]",
                series_for(&|r| q(r, "wall_s"), "", 0),
            ),
        ];
        let file = format!(
            "sweep_{pi}_{}.png",
            par.chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect::<String>()
        );
        draw_panels(&out.join(&file), &panels, 2, (1400, 1300))?;
        files.push(file);
    }
    Ok(files)
}

/// Collects the records of `plan` (`(name, hash)` per case) from the case
/// folders under `dirs`; every case must be found, finished, with its hash.
pub fn collect_records(dirs: &[&Path], cases: &[(String, String)]) -> Result<Vec<CaseRecord>> {
    let mut records = Vec::new();
    let mut missing = Vec::new();
    for (name, hash) in cases {
        let found = dirs
            .iter()
            .filter_map(|d| read_record(&d.join(name)))
            .find(|r| &r.hash == hash);
        match found {
            Some(r) => records.push(r),
            None => missing.push(name.clone()),
        }
    }
    if !missing.is_empty() {
        bail!(
            "{} of {} case(s) have no finished record with the plan's hash in {}: {}",
            missing.len(),
            cases.len(),
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            missing.join(", ")
        );
    }
    Ok(records)
}
