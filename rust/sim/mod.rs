//! The loop engine: one multi-rate scheduler that advances any composed system in chunks, the
//! EMB unit every loop runs, the closed loop on the rig, and what every run shares — rate checks,
//! recorded columns, sensors, the memory check and the interruption poll.

pub mod closed_loop;
pub mod columns;
pub mod emb;
pub mod rates;
pub mod resources;
pub mod schedule;
pub mod sensors;
