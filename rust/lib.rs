//! embcore: simulation, identification and control of automotive electromechanical brakes,
//! after C. F. Lee (2013). The pure core in this crate knows nothing of Python; the bindings
//! live in `python/` behind the `python` feature.

pub mod control;
pub mod drive;
pub mod error;
pub mod fmu;
pub mod ident;
pub mod io;
pub mod judder;
pub mod params;
pub mod plant;
pub mod sim;

#[cfg(feature = "python")]
mod python;
