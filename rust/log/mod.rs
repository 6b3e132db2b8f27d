//! Run logs: MCAP files written while a simulation runs and read back into columns.

pub mod mcap;
pub mod schema;
