//! Model predictive clamp-force control (Sec. 5.3).
//!
//! The explicit law (5.43), `ΔTm = table(Fcl_r, Fcl, ω, Tm(k−1))`, in three parts:
//! [`table`] (axes, layout, storage, parallel build from any batched law, the versioned file
//! format), [`lookup`] (binary search + 4-D multilinear or nearest-point lookup, and the
//! [`lookup::LookupController`] the simulator runs) and [`export_c`] (the same table and lookup
//! as self-contained C99 for an ECU); [`analytic`] holds a simple law for tests and benchmarks.

pub mod analytic;
pub mod export_c;
pub mod lookup;
pub mod table;
