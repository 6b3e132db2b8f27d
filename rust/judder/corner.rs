//! The brake corner near an operating point (6.1)–(6.15) and the closed-form solution of its
//! regulator equations, Π (6.29) and Γ (6.32).
//!
//! State x = [θ, ω] (motor angle and speed) of the clamp-force loop linearised as (6.1):
//! θ̈ = −kp·θ − kd·ω + (kp/k̄)·Fcl_r, Fcl = k̄·θ, with the secant stiffness
//! k̄ = Fcl(θ̄)/θ̄ (6.3; k1·θ̄² + k2·θ̄ for the cubic, the secant of any stiffness curve) at the angle θ̄ where Fcl(θ̄) = Fcl_ff = Tb_r/(2·μ̂·rd) (6.17).
//!
//! **kp, kd from the NTOC gains (5.37).** In its boundary layer the simplified NTOC (5.30) with
//! φa(e2) ≈ ξ(0)·e2 is Tm = hold − Tm_max·(ks/s_sat·(e1 − ξ(0)·e2) + e2/ω_sat), so
//! J·θ̈ = −b·J·(ks/s_sat)·e1 − b·J·(1/ω_sat − ks·ξ(0)/s_sat)·e2 with b = Tm_max/J:
//! kp = b·ks/s_sat and **kd = b/ω_sat − b·ks·ξ(0)/s_sat** (ξ(0) < 0 adds damping; (6.1) prints
//! "+", docs/modelling/readings.md#sign-of-kd). With the experimental gains (2, 4 rad, 50 rad/s) and ξ(0) = −0.00687:
//! kp = 5155 s⁻², kd = 241.6 s⁻¹, poles −23.6 and −218 s⁻¹.
//!
//! Exosystem (6.7)–(6.9): w = [Td, w_1, …, w_n], S = diag(0, S_1, …, S_n),
//! S_k = [[0, k·ω_d], [−k·ω_d, 0]], Tbtv = Σ w_k,1. Output (6.12)–(6.13):
//! e_b = C·x̄ + Dew·w with C = [2·μ̂·rd·k̄, 0], Dew = [1, 1, 0, …, 1, 0], x̄ = x − [Fcl_ff/k̄, 0].
//!
//! **Regulator equations with a time-varying exosystem (6.20).** On the manifold x̄ = Π(ω_d)·w,
//! d/dt(Π·w) = Π̇·w + Π·S·w must equal A·Π·w + Bu·Γ·w for every w, so
//! Π̇ + Π·S = A·Π + Bu·Γ with Π̇ = (∂Π/∂ω_d)·α_d, and C·Π + Dew = 0. The α_d in Γ (6.32) comes
//! from that Π̇ term: dropping it (the frozen-speed equations) leaves an O(α_d) residual.

use nalgebra::{Matrix2, RowVector2, SMatrix, Vector2};

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::stiffness::{clamp_force, motor_angle};

/// Harmonic orders the compensators implement.
pub const MAX_ORDER: usize = 3;

/// Check a compensator order (1–3).
pub fn check_order(order: usize) -> Result<()> {
    if (1..=MAX_ORDER).contains(&order) {
        Ok(())
    } else {
        Err(EmbError::InvalidParameter {
            name: "order",
            value: order as f64,
            allowed: format!("an integer in 1..={MAX_ORDER} (harmonics compensated)"),
        })
    }
}

/// The closed-loop clamp-force dynamics (6.1) from NTOC gains: (kp [s⁻²], kd [s⁻¹]) by (5.37),
/// with the kd sign derived in the module docs. `xi0` is ξ(0) of the NTOC's switching curve [s].
pub fn closed_loop_gains(params: &EmbParams, ks: f64, s_sat: f64, omega_sat: f64, xi0: f64) -> Result<(f64, f64)> {
    for (name, v, unit) in [("ks", ks, "-"), ("s_sat", s_sat, "rad"), ("omega_sat", omega_sat, "rad/s")] {
        if !(v.is_finite() && v > 0.0) {
            return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
        }
    }
    if !(xi0.is_finite() && xi0 <= 0.0) {
        return Err(EmbError::InvalidParameter { name: "xi0", value: xi0, allowed: "finite and ≤ 0 [s] (SC-3)".into() });
    }
    let b = params.tm_max / params.j;
    let kp = b * ks / s_sat; // (5.37)
    let kd = b / omega_sat - b * ks * xi0 / s_sat; // (5.37), sign derived in the module docs
    Ok((kp, kd))
}

/// The brake-corner model (6.10)–(6.15) at one operating point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BrakeCorner {
    /// Closed-loop stiffness and damping of (6.1) [s⁻², s⁻¹].
    pub kp: f64,
    pub kd: f64,
    /// Brake-torque reference that sets the operating point [N·m].
    pub torque_reference: f64,
    /// Estimated friction coefficient μ̂ [-] and disc radius rd [m].
    pub mu_hat: f64,
    pub disc_radius: f64,
    /// θ̄ [rad] with Fcl(θ̄) = Fcl_ff(Tb_r), and the secant stiffness k̄ (6.3) [N/rad].
    pub operating_angle: f64,
    pub k_bar: f64,
}

impl BrakeCorner {
    pub fn new(params: &EmbParams, torque_reference: f64, mu_hat: f64, disc_radius: f64, kp: f64, kd: f64) -> Result<Self> {
        params.validate()?;
        for (name, v, unit) in [("mu_hat", mu_hat, "-"), ("disc_radius", disc_radius, "m"), ("kp", kp, "s⁻²"), ("kd", kd, "s⁻¹")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        let max_torque = 2.0 * mu_hat * disc_radius * params.fcl_max;
        if !(torque_reference.is_finite() && torque_reference > 0.0 && torque_reference <= max_torque) {
            return Err(EmbError::InvalidParameter {
                name: "torque_reference",
                value: torque_reference,
                allowed: format!("finite, > 0 and ≤ 2·mu_hat·rd·Fcl_max = {max_torque:.1} [N·m]"),
            });
        }
        let force = torque_reference / (2.0 * mu_hat * disc_radius); // (6.17)
        let theta = motor_angle(params, force)?;
        let k_bar = clamp_force(params, theta) / theta; // (6.3), the secant of the curve in use
        Ok(Self { kp, kd, torque_reference, mu_hat, disc_radius, operating_angle: theta, k_bar })
    }

    /// 2·μ̂·rd [N·m/N]: brake torque per newton of clamp force as the compensator believes.
    #[inline]
    pub fn torque_gain(&self) -> f64 {
        2.0 * self.mu_hat * self.disc_radius
    }

    /// Fcl_ff = Tb_r/(2·μ̂·rd) (6.17) [N].
    #[inline]
    pub fn feed_forward(&self, torque_reference: f64) -> f64 {
        torque_reference / self.torque_gain()
    }

    /// A of (6.11).
    pub fn a(&self) -> Matrix2<f64> {
        Matrix2::new(0.0, 1.0, -self.kp, -self.kd)
    }

    /// Bu of (6.11) [rad/(s²·N)].
    pub fn bu(&self) -> Vector2<f64> {
        Vector2::new(0.0, self.kp / self.k_bar)
    }

    /// C of (6.13) [N·m/rad].
    pub fn c(&self) -> RowVector2<f64> {
        RowVector2::new(self.torque_gain() * self.k_bar, 0.0)
    }

    /// S(ω_d) (6.11), W = 2n + 1.
    pub fn exosystem<const W: usize>(&self, wheel_speed: f64) -> SMatrix<f64, W, W> {
        let mut s = SMatrix::<f64, W, W>::zeros();
        for k in 1..=W / 2 {
            let i = 2 * k - 1;
            let w = k as f64 * wheel_speed;
            s[(i, i + 1)] = w; // (6.8)
            s[(i + 1, i)] = -w;
        }
        s
    }

    /// Dew of (6.13).
    pub fn dew<const W: usize>(&self) -> SMatrix<f64, 1, W> {
        let mut d = SMatrix::<f64, 1, W>::zeros();
        d[0] = 1.0;
        for k in 1..=W / 2 {
            d[2 * k - 1] = 1.0;
        }
        d
    }

    /// Π(ω_d) (6.29) [rad/(N·m), rad/(s·N·m)].
    pub fn pi<const W: usize>(&self, wheel_speed: f64) -> SMatrix<f64, 2, W> {
        let mut p = SMatrix::<f64, 2, W>::zeros();
        p[(0, 0)] = self.pi_offset();
        for k in 1..=W / 2 {
            let block = self.pi_block(k, wheel_speed);
            p[(0, 2 * k - 1)] = block[0][0];
            p[(1, 2 * k)] = block[1][1];
        }
        p
    }

    /// Π's offset column (6.29): [−1/(2·μ̂·rd·k̄), 0]; only its first entry is non-zero.
    #[inline]
    pub fn pi_offset(&self) -> f64 {
        -1.0 / (self.torque_gain() * self.k_bar)
    }

    /// Π's 2×2 block of harmonic k at speed ω_d (6.29): [[−s, 0], [0, −k·ω_d·s]], s = 1/(2μ̂·rd·k̄).
    #[inline]
    pub fn pi_block(&self, k: usize, wheel_speed: f64) -> [[f64; 2]; 2] {
        let scale = 1.0 / (self.torque_gain() * self.k_bar);
        [[-scale, 0.0], [0.0, -(k as f64) * wheel_speed * scale]]
    }

    /// Π̇ = (∂Π/∂ω_d)·α_d (6.30).
    pub fn pi_rate<const W: usize>(&self, wheel_acceleration: f64) -> SMatrix<f64, 2, W> {
        let mut p = self.pi::<W>(wheel_acceleration);
        p.row_mut(0).fill(0.0);
        p
    }

    /// Γ(ω_d, α_d) (6.32) [N/(N·m)].
    pub fn gamma<const W: usize>(&self, wheel_speed: f64, wheel_acceleration: f64) -> SMatrix<f64, 1, W> {
        let mut g = SMatrix::<f64, 1, W>::zeros();
        g[0] = self.gamma_offset();
        for k in 1..=W / 2 {
            let block = self.gamma_block(k, wheel_speed, wheel_acceleration);
            g[2 * k - 1] = block[0];
            g[2 * k] = block[1];
        }
        g
    }

    /// Γ's offset entry (6.32): −1/(2·μ̂·rd).
    #[inline]
    pub fn gamma_offset(&self) -> f64 {
        -1.0 / self.torque_gain()
    }

    /// Γ's pair of harmonic k (6.32): [(kω)² − kp, −k·(α + kd·ω)]/(2·μ̂·rd·kp).
    #[inline]
    pub fn gamma_block(&self, k: usize, wheel_speed: f64, wheel_acceleration: f64) -> [f64; 2] {
        let scale = 1.0 / (self.torque_gain() * self.kp);
        let kf = k as f64;
        [((kf * wheel_speed).powi(2) - self.kp) * scale, -kf * (wheel_acceleration + self.kd * wheel_speed) * scale]
    }

    /// Residuals of (6.20): (max |Π̇ + Π·S − A·Π − Bu·Γ|, max |C·Π + Dew|).
    pub fn regulator_residual<const W: usize>(&self, wheel_speed: f64, wheel_acceleration: f64) -> (f64, f64) {
        let pi = self.pi::<W>(wheel_speed);
        let lhs = self.pi_rate::<W>(wheel_acceleration) + pi * self.exosystem::<W>(wheel_speed);
        let rhs = self.a() * pi + self.bu() * self.gamma::<W>(wheel_speed, wheel_acceleration);
        let output = self.c() * pi + self.dew::<W>();
        ((lhs - rhs).amax(), output.amax())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner() -> BrakeCorner {
        let p = EmbParams::optimised();
        let (kp, kd) = closed_loop_gains(&p, 2.0, 4.0, 50.0, -0.006872).unwrap();
        BrakeCorner::new(&p, 100.0, 0.9 * 0.607, 0.127, kp, kd).unwrap()
    }

    #[test]
    fn gains_and_operating_point() {
        let c = corner();
        assert!((c.kp - 5154.64).abs() < 0.01, "{}", c.kp);
        assert!((c.kd - 241.61).abs() < 0.01, "{}", c.kd);
        // Fcl_ff = 100/(2·0.5463·0.127) = 720.67 N at θ̄ = 4.785 rad.
        assert!((c.feed_forward(100.0) - 720.668).abs() < 1e-3);
        assert!((c.operating_angle - 4.7851).abs() < 1e-3);
        assert!((c.k_bar * c.operating_angle - c.feed_forward(100.0)).abs() < 1e-9);
    }

    fn check<const W: usize>(c: &BrakeCorner) {
        for (w, a) in [(3.0, 0.0), (31.4, -2.0), (62.8, 5.0), (120.0, -5.0)] {
            let (state, output) = c.regulator_residual::<W>(w, a);
            assert!(state < 1e-9 && output < 1e-12, "order {}: ω {w}, α {a}: {state:e} {output:e}", W / 2);
        }
    }

    #[test]
    fn closed_forms_solve_the_regulator_equations() {
        let c = corner();
        check::<3>(&c);
        check::<5>(&c);
        check::<7>(&c);
        // Without the Π̇ term an accelerating disc leaves a residual of order α.
        let pi = c.pi::<5>(31.4);
        let frozen = pi * c.exosystem::<5>(31.4) - c.a() * pi - c.bu() * c.gamma::<5>(31.4, -2.0);
        assert!(frozen.amax() > 1e-3);
    }

    #[test]
    fn bad_inputs_name_the_parameter() {
        let p = EmbParams::optimised();
        let err = BrakeCorner::new(&p, -1.0, 0.5, 0.127, 1.0, 1.0).unwrap_err().to_string();
        assert!(err.contains("torque_reference"), "{err}");
        let err = BrakeCorner::new(&p, 100.0, f64::NAN, 0.127, 1.0, 1.0).unwrap_err().to_string();
        assert!(err.contains("mu_hat"), "{err}");
        assert!(check_order(0).is_err() && check_order(4).is_err() && check_order(2).is_ok());
        assert!(closed_loop_gains(&p, 2.0, 4.0, 50.0, 0.1).unwrap_err().to_string().contains("xi0"));
    }
}
