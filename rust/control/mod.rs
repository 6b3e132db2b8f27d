//! Clamp-force controllers (Ch. 5) behind one trait (the explicit MPC's lookup controller lives in
//! `crate::control::mpc::lookup`), and what they share: the measurement
//! and reference they see, and the force→angle conversion through the inverse stiffness.
//!
//! **Air gap.** Below contact (θ < 0) the clamp force is zero and force feedback sees nothing.
//! The angle-based controllers (TOC, NTOC) then use the motor-position sensor instead: the
//! feedback angle is θ(F_measured) while the measured force is above `contact_force`, and the
//! encoder angle (relative to the calibrated contact point) below it, so a zero-force reference
//! with a `clearance` drives the pads back to θ = −clearance as a position (clearance) controller.

pub mod controller;
pub mod mpc;
pub mod ntoc;
pub mod pi;
pub mod reference;
pub mod switching;
pub mod time_optimal;
pub mod toc;

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::smooth_friction_with;
use crate::plant::stiffness::{clamp_force, clamp_force_slope, load_torque, motor_angle_near};
use crate::control::reference::ForceReference;

/// What a clamp-force controller measures at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Measurement {
    /// Measured clamp force [N] (noisy, quantised).
    pub clamp_force: f64,
    /// Encoder motor angle relative to the contact point [rad].
    pub motor_angle: f64,
    /// Measured motor speed [rad/s] (ideal or differentiated position).
    pub motor_speed: f64,
}

/// One clamp-force controller: called once per force-loop period, returns Tm_ref [N·m].
pub trait ClampForceController {
    fn step(&mut self, measurement: &Measurement, reference: &ForceReference) -> f64;
    /// Forget all internal state (integrators, latched set-points).
    fn reset(&mut self);
}

/// The controller's model of the brake: nominal parameters, its own friction smoothing
/// (docs/modelling/readings.md#friction-feed-forward-with-noisy-speed: tanh(eps·ω) with the plant's eps flips ±Ts on speed noise) and the angle maps.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlModel {
    pub params: EmbParams,
    /// Slope of tanh in the friction feed-forward [s/rad], separate from the plant's `eps`.
    pub friction_eps: f64,
    /// Below this measured force the encoder angle is used as feedback [N].
    pub contact_force: f64,
    /// Motor-angle target for a zero-force reference [rad] (the pads retract to −clearance).
    pub clearance: f64,
    /// Design limits of the reference (Assumption 5.2): |ω_r| ≤ v_r, |ω̇_r| ≤ a_r.
    pub max_reference_speed: f64,
    pub max_reference_acceleration: f64,
}

/// The angle-domain reference (θ_r, ω_r, ω̇_r) of Sec. 5.1.1.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AngleReference {
    pub motor_angle: f64,
    pub motor_speed: f64,
    pub acceleration: f64,
}

impl ControlModel {
    pub fn new(params: EmbParams, friction_eps: f64, contact_force: f64, clearance: f64) -> Result<Self> {
        params.validate()?;
        let check = |name: &'static str, v: f64, allowed: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v, allowed: allowed.into() })
            }
        };
        check("friction_eps", friction_eps, "finite and ≥ 0 [s/rad]")?;
        check("contact_force", contact_force, "finite and ≥ 0 [N]")?;
        check("clearance", clearance, "finite and ≥ 0 [rad]")?;
        Ok(Self {
            params,
            friction_eps,
            contact_force,
            clearance,
            max_reference_speed: 270.0,
            max_reference_acceleration: 4300.0,
        })
    }

    /// Feedback angle: θ(F) above contact (Newton warm-started at `previous`, the last
    /// feedback angle), the encoder below it.
    #[inline]
    pub fn feedback_angle(&self, m: &Measurement, previous: f64) -> f64 {
        if m.clamp_force > self.contact_force {
            let force = m.clamp_force.min(self.params.fcl_max);
            motor_angle_near(&self.params, force, previous).unwrap_or(m.motor_angle)
        } else {
            m.motor_angle
        }
    }

    /// (θ_r, ω_r, ω̇_r) from the force reference: θ_r = θ(F_r), ω_r = Ḟ_r/Fcl'(θ_r),
    /// ω̇_r = (F̈_r − Fcl''(θ_r)·ω_r²)/Fcl'(θ_r), limited to the design limits. `guess` warm-starts
    /// the inverse (e.g. the previous reference angle; any value works).
    #[inline]
    pub fn angle_reference(&self, r: &ForceReference, guess: f64) -> AngleReference {
        let p = &self.params;
        let force = r.clamp_force.clamp(0.0, p.fcl_max);
        if force <= 0.0 {
            return AngleReference { motor_angle: -self.clearance, motor_speed: 0.0, acceleration: 0.0 };
        }
        let theta = motor_angle_near(p, force, guess).unwrap_or(0.0);
        let slope = clamp_force_slope(p, theta);
        if slope <= 0.0 {
            return AngleReference { motor_angle: theta, motor_speed: 0.0, acceleration: 0.0 };
        }
        let vr = self.max_reference_speed;
        let ar = self.max_reference_acceleration;
        let speed = (r.rate / slope).clamp(-vr, vr);
        let curvature = p.stiffness.curvature(theta);
        let acceleration = ((r.acceleration - curvature * speed * speed) / slope).clamp(-ar, ar);
        AngleReference { motor_angle: theta, motor_speed: speed, acceleration }
    }

    /// N·Fcl(θ) + T̄f(θ, ω): the torque that holds the motor at its present speed (5.15).
    #[inline]
    pub fn holding_torque(&self, motor_angle: f64, motor_speed: f64) -> f64 {
        load_torque(&self.params, motor_angle)
            + smooth_friction_with(&self.params, self.friction_eps, motor_angle, motor_speed)
    }

    #[inline]
    pub fn clamp_force(&self, motor_angle: f64) -> f64 {
        clamp_force(&self.params, motor_angle)
    }
}

/// What the angle-based controllers remember between steps to make the force→angle maps cheap:
/// the last feedback angle (Newton warm start) and the last reference with its angle form.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AngleMemo {
    feedback: f64,
    force_reference: Option<ForceReference>,
    angle_reference: AngleReference,
}

impl AngleMemo {
    /// (θ feedback, angle reference) for this step.
    #[inline]
    pub fn update(&mut self, model: &ControlModel, m: &Measurement, r: &ForceReference) -> (f64, AngleReference) {
        self.feedback = model.feedback_angle(m, self.feedback);
        if self.force_reference != Some(*r) {
            self.force_reference = Some(*r);
            self.angle_reference = model.angle_reference(r, self.angle_reference.motor_angle);
        }
        (self.feedback, self.angle_reference)
    }
}

/// sat(x) = clip(x, −1, 1).
#[inline]
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_reference_matches_finite_differences() {
        let model = ControlModel::new(EmbParams::optimised(), 0.2, 50.0, 0.0).unwrap();
        let force = |t: f64| 10e3 + 2e3 * (20.0 * t).sin();
        let at = |t: f64| ForceReference {
            clamp_force: force(t),
            rate: 40e3 * (20.0 * t).cos(),
            acceleration: -800e3 * (20.0 * t).sin(),
        };
        let h = 1e-5;
        let t = 0.03;
        let r = model.angle_reference(&at(t), 0.0);
        let theta = |t: f64| model.angle_reference(&at(t), 1.0).motor_angle;
        assert!(((theta(t + h) - theta(t - h)) / (2.0 * h) - r.motor_speed).abs() < 1e-4);
        let speed = |t: f64| model.angle_reference(&at(t), 20.0).motor_speed;
        assert!(((speed(t + h) - speed(t - h)) / (2.0 * h) - r.acceleration).abs() < 1e-2);
    }

    #[test]
    fn feedback_switches_to_the_encoder_below_contact() {
        let model = ControlModel::new(EmbParams::optimised(), 0.2, 50.0, 2.0).unwrap();
        let m = Measurement { clamp_force: 12.0, motor_angle: -1.5, motor_speed: 0.0 };
        assert_eq!(model.feedback_angle(&m, 0.0), -1.5);
        let m = Measurement { clamp_force: 822.457, motor_angle: 0.0, motor_speed: 0.0 };
        assert!((model.feedback_angle(&m, 1.0) - 5.12).abs() < 1e-4);
        let zero = model.angle_reference(&ForceReference::default(), 0.0);
        assert_eq!(zero.motor_angle, -2.0);
    }
}
