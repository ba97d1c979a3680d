//! Subcommands of `railkec`, one module each, plus shared option groups.

pub mod clt;
pub mod common;
pub mod contact;
pub mod critical_speed;
pub mod kec_profile;
pub mod run;
pub mod sweep;
pub mod validate;
