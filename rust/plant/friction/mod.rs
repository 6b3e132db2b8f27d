//! Friction: the thesis' Karnopp stick–slip model (3.9)–(3.11) used by the simulation model and
//! its smooth form (3.12) used by the control-oriented model and every model-based design; or the
//! LuGre model with a bristle state ([`lugre`]), whose steady state gives the controllers' smooth
//! friction in its place.

pub mod lugre;
pub mod model;

pub use model::Friction;

use super::stiffness::clamp_force;
use crate::params::EmbParams;

/// Load-dependent static friction Ts = Ts0 + mu_s·Fcl(θ) (3.11) [N·m].
#[inline]
pub fn static_friction(p: &EmbParams, motor_angle: f64) -> f64 {
    p.ts0 + p.mu_s * clamp_force(p, motor_angle)
}

/// Stribeck level, the speed-dependent dry-friction magnitude: TC + (Ts − TC)/(1 + (ω/ωs)²) for
/// the thesis' model, LuGre's steady state TC + (Ts − TC)·exp(−(ω/ωs)²) for LuGre.
#[inline]
pub fn stribeck_level(p: &EmbParams, static_friction: f64, motor_speed: f64) -> f64 {
    let r = motor_speed / p.omega_s;
    match p.friction {
        Friction::Thesis => p.tc + (static_friction - p.tc) / (1.0 + r * r),
        Friction::LuGre { .. } => p.tc + (static_friction - p.tc) * (-r * r).exp(),
    }
}

/// Karnopp friction (3.9)–(3.10): slip friction outside the band |ω| ≤ eps_v; inside it the
/// friction balances the external torque Te = Tm − Tl up to the static level Ts.
pub fn karnopp_friction(p: &EmbParams, motor_angle: f64, motor_speed: f64, motor_torque: f64) -> f64 {
    let ts = static_friction(p, motor_angle);
    if motor_speed.abs() > p.eps_v {
        p.tv * motor_speed + stribeck_level(p, ts, motor_speed) * motor_speed.signum()
    } else {
        let external = motor_torque - p.n * clamp_force(p, motor_angle);
        external.abs().min(ts).copysign(external)
    }
}

/// Smooth friction T̄f = Tv·ω + (TC + (Ts − TC)/(1 + (ω/ωs)²))·tanh(eps·ω) (3.12).
#[inline]
pub fn smooth_friction(p: &EmbParams, motor_angle: f64, motor_speed: f64) -> f64 {
    smooth_friction_with(p, p.eps, motor_angle, motor_speed)
}

/// The edge u of the smooth friction's stiff layer |eps·ω| < u for steps of length `h`. Beyond
/// it the tanh is both tame and spent: its share of h·‖J‖∞, h·eps·level·sech²(eps·ω)/J, is at
/// most `stiffness`, and what is left of its turn, level·(1 − |tanh(eps·ω)|), changes ω by at most
/// `speed_tolerance` over a step (so that an explicit step's stages need not resolve it). The
/// level is the larger of Ts(θ) and TC, the Stribeck level's bound; sech²(u) < 4·e^(−2u) and
/// 1 − tanh(u) < 2·e^(−2u) make one logarithm a safe edge for both.
#[inline]
pub fn smooth_layer_edge(p: &EmbParams, motor_angle: f64, h: f64, stiffness: f64, speed_tolerance: f64) -> f64 {
    let level = static_friction(p, motor_angle).max(p.tc);
    let bound = (2.0 / speed_tolerance).max(4.0 * p.eps / stiffness);
    (0.5 * (bound * level * h / p.j).ln()).max(0.0)
}

/// (3.12) with an explicit tanh slope, for controllers that need their own smoothing.
#[inline]
pub fn smooth_friction_with(p: &EmbParams, eps: f64, motor_angle: f64, motor_speed: f64) -> f64 {
    let ts = static_friction(p, motor_angle);
    p.tv * motor_speed + stribeck_level(p, ts, motor_speed) * (eps * motor_speed).tanh()
}

/// Partials (∂/∂θ, ∂/∂ω) of a friction Tv·ω + level(θ, ω)·d(ω), given the direction factor
/// d (sgn ω while slipping, tanh(eps·ω) for (3.12)) and its slope dd/dω.
#[inline]
pub fn friction_partials(
    p: &EmbParams,
    motor_angle: f64,
    motor_speed: f64,
    direction: f64,
    direction_slope: f64,
) -> (f64, f64) {
    let ts = static_friction(p, motor_angle);
    let r = motor_speed / p.omega_s;
    let slope = super::stiffness::clamp_force_slope(p, motor_angle);
    // The level TC + (Ts − TC)·w(r): w = 1/(1 + r²) (thesis) or exp(−r²) (LuGre steady state).
    let (level, dlevel_dtheta, dlevel_domega) = match p.friction {
        Friction::Thesis => {
            let inv_denom = 1.0 / (1.0 + r * r);
            let level = p.tc + (ts - p.tc) * inv_denom;
            (level, p.mu_s * slope * inv_denom, -(ts - p.tc) * 2.0 * r / p.omega_s * inv_denom * inv_denom)
        }
        Friction::LuGre { .. } => {
            let e = (-r * r).exp();
            (p.tc + (ts - p.tc) * e, p.mu_s * slope * e, -(ts - p.tc) * 2.0 * r / p.omega_s * e)
        }
    };
    (
        dlevel_dtheta * direction,
        p.tv + dlevel_domega * direction + level * direction_slope,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn karnopp_sticks_below_breakaway_and_slips_above() {
        let p = EmbParams::optimised();
        // In the air gap Ts = Ts0: a smaller torque is balanced exactly.
        assert_eq!(karnopp_friction(&p, -1.0, 0.0, 0.02), 0.02);
        assert_eq!(karnopp_friction(&p, -1.0, 0.0, -0.02), -0.02);
        assert_eq!(karnopp_friction(&p, -1.0, 0.0, 1.0), p.ts0);
        // Moving: Tv·ω + Stribeck level, sign of ω.
        let slip = karnopp_friction(&p, -1.0, 100.0, 0.0);
        assert!((slip - (p.tv * 100.0 + stribeck_level(&p, p.ts0, 100.0))).abs() < 1e-15);
    }

    #[test]
    fn partials_match_finite_differences() {
        let p = EmbParams::optimised();
        let (theta, omega, h) = (12.0, 0.7e-3, 1e-7);
        let t = (p.eps * omega).tanh();
        let (dtheta, domega) = friction_partials(&p, theta, omega, t, p.eps * (1.0 - t * t));
        let fd_theta = (smooth_friction(&p, theta + h, omega) - smooth_friction(&p, theta - h, omega)) / (2.0 * h);
        let hw = 1e-9;
        let fd_omega = (smooth_friction(&p, theta, omega + hw) - smooth_friction(&p, theta, omega - hw)) / (2.0 * hw);
        assert!((dtheta - fd_theta).abs() < 1e-6 * fd_theta.abs().max(1e-6), "{dtheta} vs {fd_theta}");
        assert!((domega - fd_omega).abs() < 1e-4 * fd_omega.abs(), "{domega} vs {fd_omega}");
    }

    #[test]
    fn smooth_matches_karnopp_away_from_zero() {
        let p = EmbParams::optimised();
        for w in [-250.0, -3.0, 3.0, 250.0] {
            let a = smooth_friction(&p, 20.0, w);
            let b = karnopp_friction(&p, 20.0, w, 0.0);
            assert!((a - b).abs() < 1e-12, "{w}: {a} vs {b}");
        }
    }
}
