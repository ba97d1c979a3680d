//! Rendering of the report: Markdown tables of checks and values, and the
//! paper's Fig. 22 from the runs' typed time series.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use validation::checks::{Check, f, verdict};
use vehicle::RunSummary;

use super::cases::CaseRun;
use crate::plot::{Panel, Series, draw_panels};

/// A Markdown table of checks with their verdicts.
pub fn checks_table(checks: &[Check]) -> String {
    if checks.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n| check | ours | reference | criterion | result |\n| --- | --- | --- | --- | --- |\n",
    );
    for c in checks {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            c.what,
            c.ours,
            c.reference,
            c.criterion,
            verdict(c.holds)
        );
    }
    s
}

/// A quantity of a run's summary for a table row.
pub type Pick = fn(&RunSummary) -> Option<f64>;

/// One table cell: the value with `d` decimals, or "(stopped at t s)" for
/// a run that stopped (its values are the state at the stop, not a
/// stationary state) unless `always` is set (counters).
pub fn cell(r: &CaseRun, pick: Pick, d: usize, always: bool) -> String {
    if r.case.completed() || always {
        f(r.case.value(pick), d)
    } else {
        format!("(stopped at {} s)", f(r.case.simulated(), 2))
    }
}

/// Paper Fig. 22: the front wheelset's lateral displacement and yaw with
/// each contact model, from the runs' time series.
pub fn front_wheelset_figure(out: &Path, runs: &[CaseRun]) -> Result<Option<String>> {
    let colors = [
        plotters::style::RGBColor(31, 119, 180),
        plotters::style::RGBColor(214, 39, 40),
        plotters::style::RGBColor(44, 160, 44),
    ];
    let mut y_series = Vec::new();
    let mut yaw_series = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        let Some(o) = &r.outcome else { continue };
        let ts = &o.result.series;
        let (Some(y), Some(yaw)) = (
            ts.coordinate("front_wheelset.y"),
            ts.coordinate("front_wheelset.yaw"),
        ) else {
            continue;
        };
        let pts = |v: &[f64]| {
            ts.t.iter()
                .zip(v)
                .map(|(t, x)| (*t, x * 1e3))
                .filter(|p| p.1.is_finite())
                .collect::<Vec<_>>()
        };
        y_series.push(Series::new(r.contact(), pts(&y), colors[i % 3]));
        yaw_series.push(Series::new(r.contact(), pts(&yaw), colors[i % 3]));
    }
    if y_series.is_empty() {
        return Ok(None);
    }
    let name = "fig22_front_wheelset.png".to_string();
    draw_panels(
        &out.join(&name),
        &[
            Panel {
                title: "Leading wheelset lateral displacement (paper Fig. 22 left)".into(),
                x_label: "time [s]".into(),
                y_label: "y [mm]".into(),
                series: y_series,
            },
            Panel {
                title: "Leading wheelset yaw angle (paper Fig. 22 right)".into(),
                x_label: "time [s]".into(),
                y_label: "yaw [mrad]".into(),
                series: yaw_series,
            },
        ],
        2,
        (1400, 500),
    )?;
    Ok(Some(name))
}
