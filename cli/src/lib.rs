//! The `railkec` library: what the `railkec` binary does, as a public API.
//!
//! A thin layer over the [`vehicle`] library: scenario files are read and
//! mapped onto a `vehicle::VehicleBuilder` by `vehicle::scenario`; this crate
//! adds the subcommands, the output files and the plots.
//!
//! * [`cmd`]: the subcommands (`clt`, `kec-profile`, `run`, `check`), callable from code;
//!   [`cmd::run::run_scenario`] runs a scenario and writes its outputs.
//! * [`report`]: time-series CSV, `summary.json` and plots in engineering units.
//! * [`plot`]: PNG line plots with an embedded font.
//!
//! ```no_run
//! let s = railkec::cmd::run::load(std::path::Path::new("scenarios/wheelset_r100.toml")).unwrap();
//! let out = railkec::cmd::run::run_scenario(&s, std::path::Path::new("out/wheelset"), false).unwrap();
//! println!("{}", out.summary_json["final"]["wheelset"]["y_mm"]);
//! ```

pub mod cmd;
pub mod plot;
pub mod report;
