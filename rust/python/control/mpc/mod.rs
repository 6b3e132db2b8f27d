//! Bindings of model predictive control (`crate::control::mpc`): the online NMPC ([`nmpc`]) and
//! the explicit-MPC table with its lookup controller ([`table`]).

pub mod nmpc;
pub mod solution;
pub mod table;
