//! Rapid parameter identification (Ch. 4): the identification model with forward sensitivities.

pub mod sensitivity;
