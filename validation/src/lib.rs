//! The paper's case studies (Escalona et al., Sects. 7.1-7.5) as validation
//! tests. The full report is `railkec validate`; the tests in `tests/` run
//! shortened versions in CI (seconds, not minutes) and fail when the
//! behaviour the paper reports is not reproduced, when KEC and elastic
//! contact disagree beyond the stated tolerance, or when the stationary state
//! is not reached. Reference values: [`railkec::paper`].

use std::path::{Path, PathBuf};

use anyhow::Result;
use serde_json::Value;

/// The shipped scenario folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// One run of a shipped scenario with a contact model and simulated time,
/// outputs under the target folder; returns `summary.json` and the time series path.
pub fn run_case(
    scenario: &str,
    contact: &str,
    end_time: f64,
    out: &Path,
) -> Result<(Value, PathBuf)> {
    let mut s = railkec::cmd::run::load(&scenarios().join(scenario))?;
    railkec::cmd::run::apply_overrides(&mut s, Some(contact), Some(end_time))?;
    let outcome = railkec::cmd::run::run_scenario(&s, out, false)?;
    if let Some(f) = &outcome.failure {
        anyhow::bail!("{scenario} with {contact}: {f}");
    }
    Ok((outcome.summary, out.join("timeseries.csv")))
}

/// A column of a time-series CSV written by `railkec run`, with its times.
pub fn column(csv: &Path, header: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(csv)?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let j = head
        .iter()
        .position(|h| *h == header)
        .ok_or_else(|| anyhow::anyhow!("{}: no column {header}", csv.display()))?;
    let mut t = Vec::new();
    let mut v = Vec::new();
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        t.push(cells[0].parse()?);
        v.push(cells[j].parse().unwrap_or(f64::NAN));
    }
    Ok((t, v))
}

/// Peak-to-peak range of `v` over the last `window` seconds. Errors when
/// the window holds no sample or a non-finite one (an empty or broken run
/// must not pass a stationarity check).
pub fn range_last(t: &[f64], v: &[f64], window: f64) -> Result<f64> {
    let t_end = t.last().copied().unwrap_or(0.0);
    let sel: Vec<f64> = t
        .iter()
        .zip(v)
        .filter(|(ti, _)| **ti >= t_end - window)
        .map(|(_, x)| *x)
        .collect();
    if sel.is_empty() {
        anyhow::bail!("no sample in the last {window} s (of {} samples)", t.len());
    }
    if let Some(x) = sel.iter().find(|x| !x.is_finite()) {
        anyhow::bail!(
            "non-finite value {x} among the {} samples of the last {window} s",
            sel.len()
        );
    }
    let max = sel.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = sel.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(max - min)
}

#[cfg(test)]
mod tests {
    use super::range_last;

    #[test]
    fn range_last_of_an_empty_or_broken_window_is_an_error() {
        let t = [0.0, 0.5, 1.0, 1.5, 2.0];
        assert_eq!(
            range_last(&t, &[9.0, 1.0, 2.0, 4.0, 3.0], 1.0).unwrap(),
            2.0
        );
        assert!(range_last(&[], &[], 1.0).is_err());
        assert!(range_last(&t, &[f64::NAN; 5], 1.0).is_err());
        assert!(range_last(&t, &[1.0, 1.0, 1.0, f64::NAN, 1.0], 1.0).is_err());
        // Fewer values than times: the window is empty.
        assert!(range_last(&t, &[1.0, 2.0], 1.0).is_err());
    }
}
