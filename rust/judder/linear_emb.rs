//! The closed-loop EMB model (6.1)–(6.3) that the compensators are designed on, discretised
//! exactly (zero-order hold on Fcl_r over one compensator period).

use nalgebra::{Matrix2, Matrix3, Vector2};

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::smooth_friction;

/// The closed-loop model (6.1)–(6.3), exact ZOH over `period`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearEmb {
    params: EmbParams,
    kp: f64,
    kd: f64,
    k_bar: f64,
    period: f64,
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    state: Vector2<f64>,
}

impl LinearEmb {
    /// At rest at `initial_force` [N]; kp [s⁻²], kd [s⁻¹], k̄ [N/rad], `period` [s].
    pub fn new(params: EmbParams, kp: f64, kd: f64, k_bar: f64, period: f64, initial_force: f64) -> Result<Self> {
        for (name, v, unit) in [("kp", kp, "s⁻²"), ("kd", kd, "s⁻¹"), ("k_bar", k_bar, "N/rad"), ("sample_time", period, "s")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        // exp([[A, Bu], [0, 0]]·ts) = [[Φ, Γ], [0, 1]]
        let m = Matrix3::new(0.0, 1.0, 0.0, -kp, -kd, kp / k_bar, 0.0, 0.0, 0.0) * period;
        let e = m.exp();
        let phi = Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]);
        let gamma = Vector2::new(e[(0, 2)], e[(1, 2)]);
        Ok(Self { params, kp, kd, k_bar, period, phi, gamma, state: Vector2::new(initial_force / k_bar, 0.0) })
    }

    #[inline]
    pub fn clamp_force(&self) -> f64 {
        self.k_bar * self.state[0] // (6.2)
    }

    /// The motor torque that makes the brake follow (6.1) [N·m].
    #[inline]
    pub fn motor_torque(&self, force_reference: f64) -> f64 {
        let (theta, omega) = (self.state[0], self.state[1]);
        let acceleration = -self.kp * theta - self.kd * omega + self.kp / self.k_bar * force_reference;
        let p = &self.params;
        p.j * acceleration + p.n * self.k_bar * theta + smooth_friction(p, theta, omega)
    }

    #[inline]
    pub fn advance(&mut self, force_reference: f64) {
        self.state = self.phi * self.state + self.gamma * force_reference;
    }

    /// Motor angle θ [rad].
    #[inline]
    pub fn motor_angle(&self) -> f64 {
        self.state[0]
    }

    /// Motor speed ω [rad/s].
    #[inline]
    pub fn motor_speed(&self) -> f64 {
        self.state[1]
    }

    /// The period it is discretised at [s].
    pub fn period(&self) -> f64 {
        self.period
    }

    pub fn params(&self) -> &EmbParams {
        &self.params
    }
}
