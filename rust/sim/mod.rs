//! The loop engine: the EMB in a loop advanced in chunks, its sensors, and the guards every long
//! run shares (memory check, interruption poll).

pub mod closed_loop;
pub mod resources;
pub mod sensors;
