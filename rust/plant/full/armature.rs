//! The full-order model's continuous part: mechanics and armature (3.6) with the voltage held,
//! their Jacobian, and a bound of its norm over every reachable Karnopp slip state.

use nalgebra::{Matrix3, Vector3};

use crate::params::EmbParams;
use crate::plant::friction::{friction_partials, smooth_layer_edge, static_friction};
use crate::plant::integrate::layered::{Layered, LAYER_STEP_LIMIT};
use crate::plant::integrate::{Rhs, Stiff};
use crate::plant::stiffness::{clamp_force, clamp_force_slope};

/// Mechanics and armature with the voltage held: x = [θ, ω, iq].
pub(super) struct ArmatureRhs<'a> {
    pub(super) p: &'a EmbParams,
    pub(super) inv: &'a Reciprocals,
    pub(super) voltage: f64,
    /// Some(s): Karnopp slip friction with sign s; None: smooth friction.
    pub(super) slip_sign: Option<f64>,
    /// Some(c): the amplifier holds iq at c·i_max (iq' = 0); None: the armature ODE.
    pub(super) current_held: Option<f64>,
}

impl Rhs<3> for ArmatureRhs<'_> {
    #[inline]
    fn rhs(&self, _: f64, x: &Vector3<f64>) -> Vector3<f64> {
        let p = self.p;
        let (theta, omega) = (x[0], x[1]);
        let r = omega * self.inv.omega_s;
        let force = clamp_force(p, theta);
        let level = p.tc + (p.ts0 + p.mu_s * force - p.tc) / (1.0 + r * r); // Ts (3.11)
        let direction = match self.slip_sign {
            Some(s) => s,
            None => (p.eps * omega).tanh(),
        };
        let tf = p.tv * omega + level * direction; // (3.9) slipping, or (3.12)
        let current_rate = match self.current_held {
            Some(_) => 0.0,
            None => (-p.rm * x[2] - p.kb * omega + self.voltage) * self.inv.lm,
        };
        Vector3::new(omega, (-p.n * force - tf + p.kt * x[2]) * self.inv.j, current_rate) // (3.6)
    }
}

impl Stiff<3> for ArmatureRhs<'_> {
    #[inline]
    fn jacobian(&self, _: f64, x: &Vector3<f64>) -> Matrix3<f64> {
        let p = self.p;
        let (direction, slope) = match self.slip_sign {
            Some(s) => (s, 0.0),
            None => {
                let t = (p.eps * x[1]).tanh();
                (t, p.eps * (1.0 - t * t))
            }
        };
        let (df_dtheta, df_domega) = friction_partials(p, x[0], x[1], direction, slope);
        let (inv_j, inv_lm) = (self.inv.j, if self.current_held.is_some() { 0.0 } else { self.inv.lm });
        Matrix3::new(
            0.0,
            1.0,
            0.0,
            -(p.n * clamp_force_slope(p, x[0]) + df_dtheta) * inv_j,
            -df_domega * inv_j,
            p.kt * inv_j,
            0.0,
            -p.kb * inv_lm,
            -p.rm * inv_lm,
        )
    }

    fn newton_atol(&self) -> Vector3<f64> {
        Vector3::new(1e-10, 1e-8, 1e-9)
    }
}

/// Local-error tolerance [rad, rad/s, A] of the steps in the smooth friction's layer (and the
/// speed error the layer's edge allows an explicit step).
const LAYER_ATOL: Vector3<f64> = Vector3::new(1e-10, 1e-8, 1e-6);

/// The smooth-friction armature (`slip_sign` None) about the tanh's layer at ω = 0.
impl Layered<3> for ArmatureRhs<'_> {
    /// eps·ω.
    fn layer_coordinate(&self, x: &Vector3<f64>) -> f64 {
        self.p.eps * x[1]
    }

    fn layer_edge(&self, x: &Vector3<f64>, h: f64) -> f64 {
        smooth_layer_edge(self.p, x[0], h, 0.5 * LAYER_STEP_LIMIT, LAYER_ATOL[1])
    }

    /// h·max(1, mechanical, electrical) plus the tanh's share at the edge (half the limit),
    /// with the rows' sums bounded as in [`slip_jacobian_bound`] but at θ.
    fn outside_stiffness(&self, x: &Vector3<f64>, h: f64) -> f64 {
        let p = self.p;
        let slope = clamp_force_slope(p, x[0]).abs();
        let stribeck = 0.65 * (static_friction(p, x[0]) - p.tc).abs() / p.omega_s;
        let mechanical = ((p.n + p.mu_s) * slope + p.tv + stribeck + p.kt) * self.inv.j;
        let electrical = if self.current_held.is_some() { 0.0 } else { (p.kb + p.rm) * self.inv.lm };
        h * mechanical.max(electrical).max(1.0) + 0.5 * LAYER_STEP_LIMIT
    }

    /// The layer's width 2·edge/eps over |ω'|.
    fn crossing_time(&self, t: f64, x: &Vector3<f64>, h: f64) -> f64 {
        2.0 * self.layer_edge(x, h) / (self.p.eps * self.rhs(t, x)[1].abs())
    }

    fn layer_atol(&self) -> Vector3<f64> {
        LAYER_ATOL
    }
}

/// Reciprocals of the parameters the right-hand side divides by, computed once per plant.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub(super) struct Reciprocals {
    pub(super) j: f64,
    pub(super) lm: f64,
    omega_s: f64,
}

impl Reciprocals {
    pub(super) fn of(p: &EmbParams) -> Self {
        Self { j: 1.0 / p.j, lm: 1.0 / p.lm, omega_s: 1.0 / p.omega_s }
    }
}

/// An upper bound of ‖J‖∞ of the Karnopp slip right-hand side over every reachable state, or
/// None if the stiffness curve has no peak (its force, and so the static friction, unbounded).
/// The slope dFcl/dθ is at most its largest value on the rising branch (for the cubic with
/// k1 < 0: −k2²/(3·k1) at θ = −k2/(3·k1)), the force at most the peak force; the Stribeck
/// term's ω-slope is at most |Ts − TC|/ωs · max 2r/(1 + r²)² = 0.65·|Ts − TC|/ωs.
pub(super) fn slip_jacobian_bound(p: &EmbParams) -> Option<f64> {
    let peak_force = p.stiffness.peak_force();
    if !peak_force.is_finite() {
        return None;
    }
    let slope = p.stiffness.max_slope()?;
    let ts_max = p.ts0 + p.mu_s * peak_force;
    let stribeck = 0.65 * (ts_max.max(p.ts0) - p.tc).abs().max(p.tc - p.ts0) / p.omega_s;
    let mechanical = ((p.n + p.mu_s) * slope + p.tv + stribeck + p.kt) / p.j;
    let electrical = (p.kb + p.rm) / p.lm;
    Some(mechanical.max(electrical).max(1.0))
}
