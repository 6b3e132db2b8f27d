//! LuGre friction with the bristle deflection z [rad] as a state, generic over the scalar:
//!
//! ```text
//! g(θ, ω) = TC + (Ts(θ) − TC)·exp(−(ω/ωs)²),   Ts = Ts0 + mu_s·Fcl(θ)   (3.11)
//! ż = ω − σ0·|ω|·z/g
//! Tf = σ0·z + σ1·ż + σ2·ω,                       σ2 = Tv
//! ```
//!
//! Stiff (σ0 ~ 10³–10⁵ N·m/rad against J ≈ 3e-4 kg·m²), so the plants integrate it with their
//! implicit schemes, with the Jacobian of these functions by forward-mode AD. In steady sliding
//! (ż = 0) it is Tf = g·sgn ω + σ2·ω: the controllers' smooth friction uses that level
//! ([`super::stribeck_level`]).

use num_traits::NumOps;

use crate::params::EmbParams;
use crate::plant::scalar::{exp, Scalar};

/// The LuGre parameters of a calliper (σ0, σ1 and the shared TC, Ts0, mu_s, omega_s, Tv), of
/// type `C` (f64, or a dual number when they are identified).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LuGre<C: Copy = f64> {
    pub sigma0: C,
    pub sigma1: C,
    tc: C,
    ts0: C,
    mu_s: C,
    inv_omega_s: C,
    tv: C,
}

impl LuGre {
    /// The LuGre model of `p`, None when its friction is the thesis'.
    pub fn of(p: &EmbParams) -> Option<Self> {
        match p.friction {
            super::Friction::LuGre { sigma0, sigma1 } => Some(Self::new([sigma0, sigma1], p.tc, p.ts0, p.mu_s, p.omega_s, p.tv)),
            super::Friction::Thesis => None,
        }
    }
}

impl<C: Scalar> LuGre<C> {
    /// From [σ0, σ1] and the shared TC, Ts0, mu_s, omega_s, Tv (= σ2).
    pub fn new(sigma: [C; 2], tc: C, ts0: C, mu_s: C, omega_s: C, tv: C) -> Self {
        Self { sigma0: sigma[0], sigma1: sigma[1], tc, ts0, mu_s, inv_omega_s: omega_s.recip(), tv }
    }

    /// g(θ, ω) from the clamp force: the level the bristles saturate at [N·m].
    #[inline]
    pub fn level<S: Scalar + NumOps<C>>(&self, clamp_force: S, omega: S) -> S {
        let r = omega * self.inv_omega_s;
        (clamp_force * self.mu_s + (self.ts0 - self.tc)) * exp(-(r * r)) + self.tc
    }

    /// (ż [rad/s], Tf [N·m]) at the bristle deflection z, speed ω and clamp force.
    #[inline]
    pub fn rate_and_torque<S: Scalar + NumOps<C>>(&self, clamp_force: S, omega: S, bristle: S) -> (S, S) {
        let g = self.level(clamp_force, omega);
        let rate = omega - omega.abs() * bristle * self.sigma0 / g;
        (rate, bristle * self.sigma0 + rate * self.sigma1 + omega * self.tv)
    }
}

/// ∂/∂[θ, ω, z] of LuGre's bristle rate ż and friction torque Tf.
pub struct LuGrePartials<S> {
    pub rate: [S; 3],
    pub torque: [S; 3],
}

impl<C: Scalar> LuGre<C> {
    /// The partials of [`Self::rate_and_torque`] in [θ, ω, z], given Fcl(θ) and its slope.
    #[inline]
    pub fn partials<S: Scalar + NumOps<C>>(&self, clamp_force: S, slope: S, omega: S, bristle: S) -> LuGrePartials<S> {
        let r = omega * self.inv_omega_s;
        let weight = exp(-(r * r));
        let rise = clamp_force * self.mu_s + (self.ts0 - self.tc);
        let g = rise * weight + self.tc;
        let dg_dtheta = slope * self.mu_s * weight;
        let dg_domega = rise * weight * r * self.inv_omega_s * -2.0;
        let speed = omega.abs();
        let sink = bristle * self.sigma0 / g; // ż = ω − |ω|·sink
        let pull = speed * sink / g; // ∂ż/∂g
        let rate = [pull * dg_dtheta, -(sink * omega.re().signum()) + pull * dg_domega + 1.0, -(speed * self.sigma0 / g)];
        let torque = [rate[0] * self.sigma1, rate[1] * self.sigma1 + self.tv, rate[2] * self.sigma1 + self.sigma0];
        LuGrePartials { rate, torque }
    }
}

impl LuGre {
    /// The deflection of steady sliding at ω (ż = 0): z = g·sgn ω/σ0; 0 at rest.
    pub fn steady_bristle(&self, clamp_force: f64, omega: f64) -> f64 {
        if omega == 0.0 {
            0.0
        } else {
            self.level(clamp_force, omega) * omega.signum() / self.sigma0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::friction::Friction;

    #[test]
    fn steady_sliding_gives_the_stribeck_curve() {
        let p = EmbParams { friction: Friction::LuGre { sigma0: 1e4, sigma1: 0.5 }, ..EmbParams::optimised() };
        let lugre = LuGre::of(&p).unwrap();
        for omega in [-200.0, -3.0, 0.5, 11.7, 150.0] {
            let z = lugre.steady_bristle(12e3, omega);
            let (rate, torque) = lugre.rate_and_torque(12e3, omega, z);
            assert!(rate.abs() < 1e-12 * omega.abs().max(1.0), "{omega}: ż = {rate}");
            let ts = p.ts0 + p.mu_s * 12e3;
            let expected = p.tv * omega + (p.tc + (ts - p.tc) * (-(omega / p.omega_s).powi(2)).exp()) * omega.signum();
            assert!((torque - expected).abs() < 1e-12, "{omega}: {torque} vs {expected}");
        }
        assert!(LuGre::of(&EmbParams::optimised()).is_none());
    }
}
