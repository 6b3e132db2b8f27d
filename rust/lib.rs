//! embcore: simulation, identification and control of automotive electromechanical brakes,
//! after C. F. Lee (2013). The pure core in this crate knows nothing of Python; the bindings
//! live in `python/` behind the `python` feature.

pub mod btv;
pub mod control;
pub mod disc;
pub mod drive;
pub mod driver;
pub mod error;
pub mod ident;
pub mod log;
pub mod mpc;
pub mod params;
pub mod plant;
pub mod reference;
pub mod resources;
pub mod sensors;
pub mod sim;
pub mod vehicle;

#[cfg(feature = "python")]
mod python;
