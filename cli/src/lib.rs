//! The `railkec` library: what the `railkec` binary does, as a public API.
//!
//! * [`scenario`]: scenario files (schema, validation that lists every problem).
//! * [`model`]: scenario -> engine [`engine::System`] with the chosen contact model.
//! * [`suspension`]: a scenario's suspension element -> the engine's force element.
//! * [`cmd`]: the subcommands (`clt`, `kec-profile`, `run`, `check`), callable from code;
//!   [`cmd::run::run_scenario`] runs a scenario and writes its outputs.
//! * [`report`]: time-series CSV, `summary.json` and plots in engineering units.
//! * [`plot`]: PNG line plots with an embedded font.
//!
//! ```no_run
//! let s = railkec::cmd::run::load(std::path::Path::new("scenarios/wheelset_r100.toml")).unwrap();
//! let out = railkec::cmd::run::run_scenario(&s, std::path::Path::new("out/wheelset"), false).unwrap();
//! println!("{}", out.summary["final"]["wheelset"]["y_mm"]);
//! ```

pub mod cmd;
pub mod model;
pub mod paper;
pub mod plot;
pub mod report;
pub mod scenario;
pub mod suspension;
