//! EMB plant models (Ch. 3): stiffness, friction, the full-order simulation model with its
//! current loop, the control-oriented and discrete models, the integrators and the
//! open-loop runner that records a trajectory.

pub mod friction;
pub mod full;
pub mod integrate;
pub mod open_loop;
pub mod reduced;
pub mod scalar;
pub mod stiffness;
