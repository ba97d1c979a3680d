//! The precomputed Hertz shape table of the hot path, shared with the KEC
//! (moved to [`wheel_rail::hertz_table`]; one table per process,
//! [`HertzTable::shared`]).

pub use wheel_rail::hertz_table::HertzTable;
