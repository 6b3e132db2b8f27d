//! Run logs: MCAP files written while a simulation runs and read back into columns.

pub mod mcap;
pub mod read;
pub mod reader;
pub mod recover;
pub mod schema;

#[cfg(test)]
mod tests;
