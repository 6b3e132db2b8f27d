//! Clamp-force control (Ch. 5).

pub mod time_optimal;
