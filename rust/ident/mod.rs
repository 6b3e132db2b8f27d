//! Rapid parameter identification (Ch. 4): the identification model with forward sensitivities
//! the experiment-design criterion, and the extended Kalman filter of the prediction-error method.

pub mod design;
pub mod ekf;
pub mod model;
pub mod sensitivity;
