//! Wheel-rail geometry and contact mechanics shared by every contact model.
//!
//! * [`profile`], [`builtin`], [`io`]: wheel and rail cross-section profiles
//!   (smooth arc-length splines, the built-in S1002 and UIC60, file loading).
//! * [`placement`]: where the profiles sit in the track cross-section
//!   (r0, back-to-back, gauge, cant).
//! * [`canted`]: the canted rail and its inversion (shared by every contact geometry).
//! * [`planar`], [`clt`], [`conicity`]: zero-yaw rigid contact geometry, the
//!   contact lookup table (paper Sect. 3.1, Eq. 4) and equivalent conicity.
//! * [`track`], [`irregularity`]: track centreline geometry and rail irregularities.
//! * [`hertz`], [`creep`]: Hertz contact ellipses and tangential creep laws (Polach).
//!
//! Units: SI inside (m, rad, N); millimetres only at file and report edges,
//! named so (`y_mm`).

pub mod builtin;
pub mod canted;
pub mod clt;
pub mod conicity;
pub mod creep;
pub mod error;
pub mod hermite;
pub mod hertz;
pub mod hertz_table;
pub mod io;
pub mod irregularity;
pub mod placement;
pub mod planar;
pub mod profile;
pub mod track;
pub mod zone;

pub use error::WheelRailError;
