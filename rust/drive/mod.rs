//! Drive cycles: the vehicle corner, its driver, and the run that puts the EMB on the braked wheel.

pub mod driver;
pub mod run;
pub mod vehicle_corner;
