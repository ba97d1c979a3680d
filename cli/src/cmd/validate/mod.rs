//! `railkec validate`: the paper's two case studies with the three contact
//! models, side by side with the published values (Tables 2, 4, 5 and the
//! Sect. 7.2 stationary state), written to `DIR/REPORT.md` and
//! `DIR/report.json`, with the figures as PNG files.
//!
//! Every comparison states its criterion and whether it holds (the checks
//! are `validation::checks`, computed from typed run summaries). Where our
//! profiles (UIC60 instead of LB.140-AREA) change absolute values, the checks
//! compare what transfers: KEC against elastic in this engine, which wheelset
//! flanges, the ordering of the bodies, the time ratios.
//!
//! Phases: [`cases`] runs, `validation::checks` judges, [`render`] writes.

pub mod cases;
pub mod render;

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde_json::{Value, json};
use validation::checks::{self, Check, f};
use validation::paper;
use vehicle::scenario::Override;
use vehicle::{ContactModel, RunSummary};
use wheel_rail::placement::Side;

use cases::{CaseRun, CaseSpec, run_cases};
use render::{Pick, cell, checks_table, front_wheelset_figure};

/// Options of `railkec validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Output folder for REPORT.md, report.json, the figures and each run's outputs.
    #[arg(long, default_value = "out/validate")]
    pub out: PathBuf,
    /// Folder with the scenario files wheelset_r100.toml and bogie_r1000.toml.
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// Contact models to run (comma separated): kec, elastic-1, elastic-2.
    #[arg(long, default_value = "kec,elastic-1,elastic-2", value_delimiter = ',')]
    pub contact: Vec<String>,
    /// Simulated time of the wheelset case, s (the paper's case runs 33 s).
    #[arg(long)]
    pub wheelset_time: Option<f64>,
    /// Simulated time of the bogie case, s (the paper's Table 5 times 8 s).
    #[arg(long)]
    pub bogie_time: Option<f64>,
    /// Runs at once (the cases run through the sweep's runner). Default 1,
    /// so Table 5's wall times are those of one run alone on the machine.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
}

/// Forbidden-zone lengths (Table 2's Delta-bar-s, mm) of the sensitivity runs.
const SENSITIVITY_FORBIDDEN_MM: [f64; 4] = [0.2, 0.5, 1.0, 2.0];
/// Kink rounding windows (mm) of the sensitivity runs.
const SENSITIVITY_KINK_MM: [f64; 3] = [0.5, 1.0, 2.0];

/// The table header cells of the runs, one per contact model
/// (`{prefix}{contact}`, joined by ` | `).
fn run_columns(runs: &[CaseRun], prefix: &str) -> String {
    runs.iter()
        .map(|r| format!("{prefix}{}", r.contact()))
        .collect::<Vec<_>>()
        .join(" | ")
}

fn report_checks(md: &mut String, all: &mut Vec<Check>, checks: Vec<Check>) {
    md.push_str(&checks_table(&checks));
    all.extend(checks);
}

fn check_json(c: &Check) -> Value {
    json!({"what": c.what, "ours": c.ours, "reference": c.reference,
           "criterion": c.criterion, "holds": c.holds})
}

fn case_json(runs: &[CaseRun]) -> serde_json::Map<String, Value> {
    runs.iter()
        .map(|r| {
            (
                r.contact().to_string(),
                r.outcome
                    .as_ref()
                    .map(|o| o.summary_json.clone())
                    .unwrap_or(json!({"error": r.case.error})),
            )
        })
        .collect()
}

fn figures_of(runs: &[CaseRun], figures: &mut Vec<String>) {
    for r in runs {
        if let Some(o) = &r.outcome {
            for p in &o.plots {
                figures.push(format!(
                    "{}/{}",
                    r.dir.file_name().unwrap_or_default().to_string_lossy(),
                    p
                ));
            }
        }
    }
}

/// The KEC settings of the single wheelset varied by the sensitivity
/// tables: (table title, introduction, column, field path, values).
const SENSITIVITIES: [(&str, &str, &str, &str, &[f64]); 2] = [
    (
        "Sensitivity to the regularisation length (KEC)",
        "The single wheelset with the forbidden-zone length Delta-bar-s of Table 2 varied (Delta-hat-s as in \
         the scenario). Not a paper comparison: it shows how much of the KEC's stationary state the \
         regularisation sets.",
        "Delta-bar-s (mm)",
        "contact.forbidden_transition_mm",
        &SENSITIVITY_FORBIDDEN_MM,
    ),
    (
        "Sensitivity to the kink rounding window (KEC)",
        "The single wheelset with the rounding window of the equivalent profile's slope kinks varied \
         (`[contact] kink_rounding_mm`, default 1 mm; docs/assumptions.md). Not in the paper.",
        "window (mm)",
        "contact.kink_rounding_mm",
        &SENSITIVITY_KINK_MM,
    ),
];

/// The sensitivity tables of the single wheelset with KEC (the runs of
/// [`SENSITIVITIES`] in order): where it settles, or when and why it stops.
/// Writes the tables to `md`, returns their rows for report.json.
fn kec_sensitivity(md: &mut String, runs: &[CaseRun]) -> Vec<Value> {
    let mut rows = Vec::new();
    let mut runs = runs.iter();
    for (title, intro, column, field, values) in SENSITIVITIES {
        let _ = writeln!(
            md,
            "\n### {title}\n\n{intro}\n\n| {column} | outcome | y (mm) | yaw (mrad) | right F^t / F^f (kN) | right Y/Q |\n| --- | --- | --- | --- | --- | --- |"
        );
        for (&v, r) in values.iter().zip(runs.by_ref()) {
            let failure = r.outcome.as_ref().and_then(|o| o.result.failure.as_ref());
            let outcome = match (&r.outcome, failure) {
                (Some(_), None) => "completed".to_string(),
                (Some(_), Some(fl)) => format!("{} at {} s", fl.kind(), f(fl.time, 2)),
                (None, _) => "did not run".to_string(),
            };
            let c = &r.case;
            let (y, yaw) = (c.y_mm("wheelset"), c.yaw_mrad("wheelset"));
            let (ft, ff) = c.tread_flange_kn("wheelset", Side::Right);
            let yq = c.value(|s| s.wheel("wheelset", Side::Right).map(|w| w.y_over_q));
            let _ = writeln!(
                md,
                "| {v} | {outcome} | {} | {} | {} / {} | {} |",
                f(y, 2),
                f(yaw, 2),
                f(ft, 2),
                f(ff, 2),
                f(yq, 3)
            );
            rows.push(json!({"field": field, "value": v, "completed": c.completed(), "outcome": outcome,
                "error": c.error, "y_mm": y, "yaw_mrad": yaw, "right_tread_fn_kn": ft, "right_flange_fn_kn": ff,
                "right_y_over_q": yq}));
        }
        let _ = writeln!(
            md,
            "\nValues are means over the scenario's summary window for a completed run, and the state at the \
             stop for a run that stopped.\n"
        );
    }
    rows
}

/// What the rails must carry in the steady part of a case: the vehicle's
/// mass, the curve at the end of the track, the speed and gravity.
fn curve_demand(s: &vehicle::scenario::Scenario) -> Result<checks::CurveDemand> {
    let track = vehicle::scenario::build::track(s)?;
    let p = track.point(track.length());
    let mass: f64 = s.bodies.iter().map(|b| b.mass_kg).sum();
    Ok(checks::CurveDemand::new(
        mass,
        s.motion.speed_m_s,
        p.curvature,
        p.cant,
        s.gravity_m_s2,
    ))
}

/// Runs the validation and writes the report.
pub fn run(args: &ValidateArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let ws_file = args.scenarios.join("wheelset_r100.toml");
    let bg_file = args.scenarios.join("bogie_r1000.toml");
    let mut md = String::new();
    let mut all_checks: Vec<Check> = Vec::new();
    let _ = writeln!(
        md,
        "# railkec validation report\n\nThe paper's case studies (Escalona et al., KEC two-point contact, Sects. 7.1-7.5) \
         run on this machine with our profiles: **S1002 on UIC60 1:40** (the paper: S1002 on LB.140-AREA, \
         whose geometry is not public). Absolute values differ with the rail; the checks compare what transfers \
         (behaviour, KEC against elastic in this engine, orderings, time ratios). Every check states its criterion.\n"
    );

    // ---- Table 2 from our profiles --------------------------------------
    let s = crate::cmd::run::load(&ws_file)?;
    let wr = vehicle::scenario::build::wheel_rail(&s)?;
    let ContactModel::Kec(kec_settings) = vehicle::scenario::build::contact_model(&s.contact)?
    else {
        bail!(
            "{}: the wheelset case must use method = \"kec\"",
            ws_file.display()
        );
    };
    let kec = wr.kec_geometry(&kec_settings)?;
    let left = kec.left();
    let _ = writeln!(
        md,
        "## Table 2: transition parameters and jumps (left wheel; right symmetric)\n\n\
         Paper: Delta-bar-s = {:.2} mm, Delta-hat-s = {:.2} mm, one jump at y = {:.2} mm with s_f^lk = {:.2} mm, \
         s_t^lw = {:.2} mm, s_f^lw = {:.2} mm (their wheel coordinate is not the S1002 tape-circle one; compare behaviour).\n\n\
         Ours (s^k with the lateral datum L = {:.1} mm, wheel coordinates from the tape circle, + to the field side):\n\n\
         | jump | y of jump (mm) | s_f^lk (mm) | s_t^lw tread (mm) | s_f^lw flange (mm) | Delta-bar-s used (mm) | Delta-hat-s used (mm) | clip scale |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |",
        paper::table2::FORBIDDEN_TRANSITION_MM,
        paper::table2::APPROACH_TRANSITION_MM,
        paper::table2::JUMP_Y_MM,
        paper::table2::S_F_LK_MM,
        paper::table2::S_T_LW_MM,
        paper::table2::S_F_LW_MM,
        left.lateral_datum() * 1e3,
    );
    let mut jumps_json = Vec::new();
    for (i, j) in left.jumps().iter().enumerate() {
        let z = left
            .zones()
            .iter()
            .find(|z| (z.s_jump - j.s_k).abs() < 1e-9);
        let (fl, al, sc) = z.map_or((f64::NAN, f64::NAN, f64::NAN), |z| {
            (z.forbidden_length * 1e3, z.approach_length * 1e3, z.scale)
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            i + 1,
            f(j.y * 1e3, 3),
            f(j.s_k * 1e3, 3),
            f(j.tread.wheel_y * 1e3, 2),
            f(j.flange.wheel_y * 1e3, 2),
            f(fl, 2),
            f(al, 2),
            f(sc, 2)
        );
        jumps_json.push(json!({"y_mm": j.y * 1e3, "s_f_k_mm": j.s_k * 1e3, "s_t_w_mm": j.tread.wheel_y * 1e3,
            "s_f_w_mm": j.flange.wheel_y * 1e3, "forbidden_transition_mm": fl, "approach_transition_mm": al, "clip_scale": sc}));
    }
    md.push('\n');

    // ---- The runs: every case at once through the shared runner ---------
    if args.jobs == 0 {
        bail!("--jobs: found 0, expected at least 1");
    }
    let with_kec = args.contact.iter().any(|c| c == "kec");
    let mut specs: Vec<CaseSpec<'_>> = Vec::new();
    for c in &args.contact {
        specs.push(CaseSpec::with_contact(
            "wheelset_r100",
            &ws_file,
            c,
            args.wheelset_time,
        ));
    }
    let mut n_sens = 0;
    if with_kec {
        for (_, _, _, field, values) in SENSITIVITIES {
            for &v in values {
                specs.push(CaseSpec {
                    label: format!("wheelset_r100 with kec, {field} = {v}"),
                    scenario: &ws_file,
                    contact: "kec".into(),
                    end: args.wheelset_time,
                    extra: vec![Override::new(field, format!("{v:?}"))],
                    tag: format!("kec_{}_{v}", field.trim_start_matches("contact.")),
                });
                n_sens += 1;
            }
        }
    }
    for c in &args.contact {
        specs.push(CaseSpec::with_contact(
            "bogie_r1000",
            &bg_file,
            c,
            args.bogie_time,
        ));
    }
    let mut all_runs = run_cases(&specs, &args.out, args.jobs)?.into_iter();
    let n = args.contact.len();
    let ws_runs: Vec<CaseRun> = all_runs.by_ref().take(n).collect();
    let sens_runs: Vec<CaseRun> = all_runs.by_ref().take(n_sens).collect();
    let bg_runs: Vec<CaseRun> = all_runs.collect();

    // ---- Case 1: single wheelset ----------------------------------------
    let _ = writeln!(
        md,
        "## Single wheelset on the R = 100 m curve (paper Sect. 7.2)\n\n\
         Stationary values are means over the last {} s. Outer wheel = right (left curve).\n\n\
         | quantity | paper (LB.140-AREA) | {} |\n| --- | --- |{}",
        f(s.output.summary_window_s, 2),
        run_columns(&ws_runs, ""),
        " --- |".repeat(ws_runs.len())
    );
    let right = |pick: fn(&vehicle::WheelSummary) -> f64| {
        move |s: &RunSummary| s.wheel("wheelset", Side::Right).map(pick)
    };
    #[rustfmt::skip]
    let ws_rows: [(&str, f64, Pick, usize, bool); 13] = [
        ("y (mm)", paper::wheelset::Y_MM, |s| s.body("wheelset").map(|b| b.y * 1e3), 2, false),
        ("z-bar (mm)", paper::wheelset::ZBAR_MM, |s| s.body("wheelset").map(|b| b.z * 1e3), 2, false),
        ("yaw (mrad)", f64::NAN, |s| s.body("wheelset").map(|b| b.yaw * 1e3), 3, false),
        ("right tread F^t (kN)", paper::wheelset::TREAD_FN_KN, |s| s.wheel("wheelset", Side::Right).map(|w| w.eq12_tread_normal * 1e-3), 2, false),
        ("right flange F^f (kN)", paper::wheelset::FLANGE_FN_KN, |s| s.wheel("wheelset", Side::Right).map(|w| w.eq12_flange_normal * 1e-3), 2, false),
        ("right resultant F^n (kN)", paper::wheelset::RESULTANT_FN_KN, |s| s.wheel("wheelset", Side::Right).map(|w| w.normal * 1e-3), 2, false),
        ("left F^n (kN)", f64::NAN, |s| s.wheel("wheelset", Side::Left).map(|w| w.normal * 1e-3), 2, false),
        ("right applied Y (kN, + left)", f64::NAN, |s| s.wheel("wheelset", Side::Right).map(|w| w.lateral * 1e-3), 3, false),
        ("right applied Q (kN)", f64::NAN, |s| s.wheel("wheelset", Side::Right).map(|w| w.vertical * 1e-3), 2, false),
        ("right Y/Q", f64::NAN, |s| s.wheel("wheelset", Side::Right).map(|w| w.y_over_q), 3, false),
        ("moment error (%)", paper::wheelset::MOMENT_ERROR_PCT, |s| s.moment_error.first().map(|m| m.1 * 100.0), 2, false),
        ("wall time (s)", f64::NAN, |s| Some(s.stats.wall_s), 2, true),
        ("steps", f64::NAN, |s| Some(s.stats.steps as f64), 0, true),
    ];
    let _ = right; // the rows name their wheel explicitly
    for (name, p, pick, d, always) in ws_rows {
        let _ = writeln!(
            md,
            "| {name} | {} | {} |",
            f(p, d),
            ws_runs
                .iter()
                .map(|r| cell(r, pick, d, always))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    for r in &ws_runs {
        if let Some(e) = &r.case.error {
            let _ = writeln!(md, "\n*{}*: {e}", r.contact());
        }
    }
    let ws_cases: Vec<_> = ws_runs.iter().map(|r| r.case.clone()).collect();
    let zones = checks::zone_extents_y(&kec, Side::Right);
    report_checks(
        &mut md,
        &mut all_checks,
        checks::wheelset_checks(&ws_cases, &zones),
    );
    let _ = writeln!(
        md,
        "\nY and Q are the wheel-rail forces the dynamics apply (for the KEC: the constraint's reaction plus the creep \
         forces; Y/Q from them), so their sums must carry the vehicle in the steady curve:"
    );
    report_checks(
        &mut md,
        &mut all_checks,
        checks::force_balance_checks("wheelset R100", &ws_cases, curve_demand(&s)?),
    );
    let sensitivity = if with_kec {
        kec_sensitivity(&mut md, &sens_runs)
    } else {
        Vec::new()
    };
    let mut figures = Vec::new();
    figures_of(&ws_runs, &mut figures);

    // ---- Case 2: bogie ---------------------------------------------------
    let bg = crate::cmd::run::load(&bg_file)?;
    let _ = writeln!(
        md,
        "\n## Table 4: bogie on the R = 1000 m curve, stationary positions\n\n\
         | body | quantity | paper KEC | paper elastic-1 | paper elastic-2 | {} |\n| --- | --- | --- | --- | --- |{}",
        run_columns(&bg_runs, "ours "),
        " --- |".repeat(bg_runs.len())
    );
    let mut t4 = Vec::new();
    for (body, py, pyaw) in paper::TABLE4 {
        for (q, p, key) in [("y (mm)", py, "y_mm"), ("yaw (mrad)", pyaw, "yaw_mrad")] {
            let value = |r: &CaseRun| {
                if key == "y_mm" {
                    r.case.y_mm(body)
                } else {
                    r.case.yaw_mrad(body)
                }
            };
            let _ = writeln!(
                md,
                "| {body} | {q} | {} | {} | {} | {} |",
                f(p[0], 3),
                f(p[1], 3),
                f(p[2], 3),
                bg_runs
                    .iter()
                    .map(|r| if r.case.completed() {
                        f(value(r), 3)
                    } else {
                        format!("(stopped at {} s)", f(r.case.simulated(), 2))
                    })
                    .collect::<Vec<_>>()
                    .join(" | ")
            );
            t4.push(json!({"body": body, "quantity": key, "paper": p,
                "ours": bg_runs.iter().map(|r| (r.contact().to_string(), json!(value(r)))).collect::<serde_json::Map<_,_>>()}));
        }
    }
    for r in &bg_runs {
        if let Some(e) = &r.case.error {
            let _ = writeln!(md, "\n*{}*: {e}", r.contact());
        }
    }
    let bg_cases: Vec<_> = bg_runs.iter().map(|r| r.case.clone()).collect();
    report_checks(&mut md, &mut all_checks, checks::bogie_checks(&bg_cases));
    report_checks(
        &mut md,
        &mut all_checks,
        checks::force_balance_checks("bogie R1000", &bg_cases, curve_demand(&bg)?),
    );

    // ---- Table 5 ---------------------------------------------------------
    let _ = writeln!(
        md,
        "\n## Table 5: computational cost of the bogie run\n\n\
         Ours: this machine, one thread, same run as Table 4. Contact evaluations (the paper's \"contact constraints evaluations\"): \
         KEC = evaluations of the Eq. 9 constraint residual in its Newton solution; elastic = Newton iterations on the \
         contact conditions of every contact zone in the online search. Paper: MATLAB R2016b on an i7-7700K.\n\n\
         | | paper KEC | paper elastic-1 | paper elastic-2 | {} |\n| --- | --- | --- | --- |{}",
        run_columns(&bg_runs, "ours "),
        " --- |".repeat(bg_runs.len())
    );
    let nan3 = [f64::NAN; 3];
    #[rustfmt::skip]
    let t5_rows: [(&str, [f64; 3], Pick, usize); 5] = [
        ("wall time (s)", paper::table5::WALL_S, |s| Some(s.stats.wall_s), 3),
        ("contact evaluations", paper::table5::CONTACT_EVALS, |s| Some(s.stats.contact_evals as f64), 0),
        ("RHS evaluations", nan3, |s| Some(s.stats.rhs_evals as f64), 0),
        ("steps", nan3, |s| Some(s.stats.steps as f64), 0),
        ("Jacobians", nan3, |s| Some(s.stats.jacobian_evals as f64), 0),
    ];
    for (name, p, pick, d) in t5_rows {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} |",
            f(p[0], d),
            f(p[1], d),
            f(p[2], d),
            bg_runs
                .iter()
                .map(|r| f(r.case.value(pick), d))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    let ratios = checks::cost_ratios(&bg_cases);
    let _ = writeln!(
        md,
        "\nRatio elastic/KEC (fastest elastic): time {} (paper {}), contact evaluations {} (paper {}).",
        f(ratios.time, 1),
        paper::table5::TIME_RATIO,
        f(ratios.evaluations, 1),
        paper::table5::EVAL_RATIO
    );
    let _ = writeln!(md, "\n{}", cost_explanation(&bg, &bg_cases, ratios.time));
    report_checks(&mut md, &mut all_checks, checks::cost_checks(&bg_cases));

    // ---- Figures ---------------------------------------------------------
    figures_of(&bg_runs, &mut figures);
    if let Some(fig) = front_wheelset_figure(&args.out, &bg_runs)? {
        figures.push(fig);
    }
    let _ = writeln!(md, "\n## Figures\n");
    for fig in &figures {
        let _ = writeln!(md, "- [{fig}]({fig})\n\n  ![{fig}]({fig})\n");
    }
    let missed = all_checks.iter().filter(|c| c.holds == Some(false)).count();
    let _ = writeln!(
        md,
        "\n## Summary\n\n{} checks, {} hold, {} missed, {} not evaluated.",
        all_checks.len(),
        all_checks.iter().filter(|c| c.holds == Some(true)).count(),
        missed,
        all_checks.iter().filter(|c| c.holds.is_none()).count()
    );
    std::fs::write(args.out.join("REPORT.md"), &md)?;
    let report = json!({
        "profiles": {"wheel": s.wheel_rail.wheel.source, "rail": s.wheel_rail.rail.source},
        "table2": {"paper": {"forbidden_transition_mm": paper::table2::FORBIDDEN_TRANSITION_MM,
                              "approach_transition_mm": paper::table2::APPROACH_TRANSITION_MM,
                              "s_f_lk_mm": paper::table2::S_F_LK_MM, "s_f_lw_mm": paper::table2::S_F_LW_MM,
                              "s_t_lw_mm": paper::table2::S_T_LW_MM},
                   "ours_left_jumps": jumps_json},
        "wheelset": case_json(&ws_runs),
        "bogie": case_json(&bg_runs),
        "regularisation_sensitivity": sensitivity,
        "table4": t4,
        "table5": {"paper": {"wall_s": paper::table5::WALL_S, "contact_evals": paper::table5::CONTACT_EVALS,
                             "time_ratio": paper::table5::TIME_RATIO, "eval_ratio": paper::table5::EVAL_RATIO},
                   "ours": {"time_ratio": ratios.time, "eval_ratio": ratios.evaluations}},
        "checks": all_checks.iter().map(check_json).collect::<Vec<_>>(),
        "figures": figures,
    });
    std::fs::write(
        args.out.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    println!(
        "wrote {} ({} checks missed)",
        args.out.join("REPORT.md").display(),
        missed
    );
    Ok(())
}

/// Why the elastic/KEC time ratio is what it is, with the numbers computed
/// from the runs: the elastic-1 contact's linearised stiffness at the mean
/// wheel load, the wheelset's vertical frequency on it and h omega at the
/// maximum step.
fn cost_explanation(
    bg: &vehicle::scenario::Scenario,
    runs: &[validation::checks::CaseResult],
    ratio: f64,
) -> String {
    let get = |c: &str| runs.iter().find(|r| r.contact == c);
    let steps = |c: &str| get(c).map_or(f64::NAN, |r| r.value(|s| Some(s.stats.steps as f64)));
    let step_ratios = format!(
        "elastic-1/KEC steps {}, elastic-2/KEC {}",
        f(steps("elastic-1") / steps("kec"), 2),
        f(steps("elastic-2") / steps("kec"), 2)
    );
    if ratio < paper::table5::TIME_RATIO {
        // Linearised Eq. 14 at the static penetration: k = 1.5 k_h delta^0.5
        // with delta = (Q / k_h)^(2/3), i.e. k = 1.5 k_h^(2/3) Q^(1/3).
        let k_h = contact_elastic_k_h_1();
        let load = get("elastic-1").map_or(f64::NAN, |r| {
            r.value(|s| {
                let n: Vec<f64> = s.wheels.iter().map(|w| w.normal).collect();
                (!n.is_empty()).then(|| n.iter().sum::<f64>() / n.len() as f64)
            })
        });
        let k = 1.5 * k_h.powf(2.0 / 3.0) * load.cbrt();
        let m = bg
            .bodies
            .iter()
            .find(|b| b.kind == vehicle::scenario::schema::BodyKind::Wheelset)
            .map_or(f64::NAN, |b| b.mass_kg);
        // Vertical mode of a wheelset on its two contacts.
        let omega = (2.0 * k / m).sqrt();
        let h = bg.integrator.max_step_s;
        format!(
            "Why our elastic/KEC time ratio is lower than the paper's: both methods run at the paper's maximum step \
             ({h:e} s), which bounds the step count of both ({step_ratios}). Linearised at the mean wheel load of the \
             elastic-1 run ({} kN), its contact stiffness is 1.5 k_h^(2/3) Q^(1/3) = {:.3e} N/m per wheel, a vertical \
             wheelset mode of {} Hz on two wheels ({} kg), so h omega = {} at the maximum step: not stiff there; the \
             elastic run pays for its contact search (by default warm-started from the zones of the last accepted \
             step, with full scans when the pose has moved and gauge-corner rescans; docs/assumptions.md, Elastic \
             contact: warm start from the accepted step; a full scan at every evaluation, `contact.rescan_interval = 0`, \
             costs about 3x more) and the extra RHS evaluations of its finite-difference Jacobians. The paper's 12.6 \
             is MATLAB's ratio for its own implementations; ours is lower because our elastic contact is cheaper \
             relative to our KEC, not because the KEC is slower.",
            f(load * 1e-3, 2),
            k,
            f(omega / (2.0 * std::f64::consts::PI), 1),
            f(m, 0),
            f(h * omega, 2)
        )
    } else {
        format!(
            "Where the elastic time goes: the maximum step bounds the step counts ({step_ratios}); the elastic run pays \
             for its online contact search (by default warm-started from the zones of the last accepted step, with a full scan \
             of the wheel profile when the pose has moved 0.5 mm / 1 mrad and a rescan of the conformal gauge-corner \
             stretch at every evaluation; docs/assumptions.md, Elastic contact: warm start from the accepted step), and \
             for more RHS evaluations per step; KEC needs a few Eq. 9 evaluations per step."
        )
    }
}

/// k_h of the elastic-1 preset (paper Table 3), N/m^1.5.
fn contact_elastic_k_h_1() -> f64 {
    match ContactModel::elastic_1() {
        ContactModel::Elastic(e) => e.normal.k_h,
        ContactModel::Kec(_) => f64::NAN,
    }
}
