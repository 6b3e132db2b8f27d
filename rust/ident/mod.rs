//! Rapid parameter identification (Ch. 4): the identification model with forward sensitivities
//! and the extended Kalman filter of the prediction-error method.

pub mod ekf;
pub mod sensitivity;
