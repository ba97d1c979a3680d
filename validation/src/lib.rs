//! The paper's case studies (Escalona et al., Sects. 7.1-7.5) and their
//! published values: typed runs of the shipped scenarios ([`run_case`]),
//! the checks of `railkec validate` against the paper ([`checks`]), and the
//! reference numbers ([`paper`]). The tests in `tests/` run shortened cases
//! in CI (seconds, not minutes) and fail when the behaviour the paper
//! reports is not reproduced, when KEC and elastic contact disagree beyond
//! the stated tolerance, or when the stationary state is not reached.

use std::path::{Path, PathBuf};

use anyhow::Result;
use vehicle::RunResult;
use vehicle::scenario::{Override, read_scenario_with};

pub mod checks;
pub mod paper;

/// The shipped scenario folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

/// One run of a shipped scenario (`wheelset_r100.toml`, ...) with a contact
/// model preset and simulated time; a run that stopped early is an error
/// that says when and why.
pub fn run_case(scenario: &str, contact: &str, end_time: f64) -> Result<RunResult> {
    let r = run_case_with(scenario, contact, end_time, &[])?;
    if let Some(f) = &r.failure {
        anyhow::bail!("{scenario} with {contact}: {f}");
    }
    Ok(r)
}

/// As [`run_case`] with further overrides, keeping a run that stopped early
/// (its `failure` says why).
pub fn run_case_with(
    scenario: &str,
    contact: &str,
    end_time: f64,
    extra: &[Override],
) -> Result<RunResult> {
    let mut o = vec![
        Override::new("contact.method", format!("\"{contact}\"")),
        Override::new("scenario.end_time_s", format!("{end_time:?}")),
    ];
    o.extend_from_slice(extra);
    let path = scenarios().join(scenario);
    let s = read_scenario_with(&path, &o).map_err(|d| {
        anyhow::anyhow!(
            "{}",
            d.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        )
    })?;
    Ok(vehicle::scenario::vehicle(&s)?.build()?.run())
}

/// A coordinate's time series (SI) of a run, with its times.
pub fn coordinate(r: &RunResult, name: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let v = r
        .series
        .coordinate(name)
        .ok_or_else(|| anyhow::anyhow!("no coordinate {name} in the run"))?;
    Ok((r.series.t.clone(), v))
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
