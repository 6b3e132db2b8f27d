//! Model predictive clamp-force control (Sec. 5.3): Problem 5.3 (5.42), its online solver and
//! the explicit law (5.43).
//!
//! * [`MpcSettings`]: horizons, weights, force scaling, state limits and solver budget, validated
//!   once (errors name the field and its range).
//! * [`prediction`]: the prediction model (the control-oriented model Σemb (3.22) with the smooth
//!   friction (3.12), stepped by Euler at `ts` with the steep friction term implicit) and the cost
//!   (5.42), generic over the scalar ([`crate::plant::scalar::Scalar`]) so that one code path
//!   gives the cost (f64) and its exact gradient and Hessian (num-dual's `Dual2SVec64`).
//! * [`nmpc`]: the box-constrained solver (seed grid + projected Newton), the batched solve and
//!   the [`nmpc::NmpcController`] that runs it as a clamp-force controller.
//!
//! **Force scaling.** The thesis never states the unit of the force error in (5.42). With forces in
//! N the move weight W_R does nothing; in kN, W_R = 30 already freezes small steps (the flat start
//! Fcl ∝ θ² gives a short horizon no reason to move). docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost: scaling the force error by
//! ≈ 100 N reproduces the trends of Fig. 5.25–5.26, so e = (Fcl − Fcl_r)/`force_scale` with
//! `force_scale` = 100 N by default.
//!
//! The explicit law (5.43), `ΔTm = table(Fcl_r, Fcl, ω, Tm(k−1))`, in three parts:
//! [`table`] (axes, layout, storage, parallel build from any batched law, the versioned file
//! format), [`lookup`] (binary search + 4-D multilinear or nearest-point lookup, and the
//! [`lookup::LookupController`] the simulator runs) and [`export_c`] (the same table and lookup
//! as self-contained C99 for an ECU); [`nmpc_law`] evaluates the NMPC at table points; [`analytic`] holds a simple law for tests
//! and benchmarks.

pub mod analytic;
pub mod export_c;
pub mod lookup;
pub mod nmpc;
pub mod nmpc_law;
pub mod prediction;
pub mod table;

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
#[cfg(test)]
use crate::plant::stiffness::clamp_force;

/// The largest control horizon the solver supports (the thesis uses 1–3).
pub const MAX_CONTROL_HORIZON: usize = 3;
/// The largest prediction horizon accepted (the thesis sweeps 1–25).
pub const MAX_PREDICTION_HORIZON: usize = 200;

/// Problem 5.3 and its solver budget.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MpcSettings {
    /// Prediction horizon Hp [samples], 1..=200.
    pub hp: usize,
    /// Control horizon Hu [samples], 1..=3 and ≤ Hp; ΔTm = 0 beyond it.
    pub hu: usize,
    /// Sample time of the prediction model and of the controller [s] (4 ms: 250 Hz).
    pub ts: f64,
    /// Terminal weight W_P on e(k+Hp)² [-].
    pub w_p: f64,
    /// Stage weight W_Q on e(k+i)², i = 1..Hp−1 [-].
    pub w_q: f64,
    /// Move weight W_R on ΔTm(k+i)², i = 1..Hu [1/(N·m)²].
    pub w_r: f64,
    /// Force-error scale: e = (Fcl − Fcl_r)/force_scale [N] (≈ 100 N, docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost).
    pub force_scale: f64,
    /// State constraint Fcl ≤ force_limit on the predicted trajectory [N].
    pub force_limit: f64,
    /// State constraint |ω| ≤ speed_limit on the predicted trajectory [rad/s].
    pub speed_limit: f64,
    /// tanh slope of the prediction model's friction (3.12) [s/rad] (the controller's own
    /// smoothing, not the plant's; see [`prediction`] for why any value is stable).
    pub friction_eps: f64,
    /// Weight ρ of the quadratic penalty on state-constraint violations [-]: the cost adds
    /// ρ·Σ_{i=1..Hp} [(max(0, Fcl(k+i) − force_limit)/force_scale)² + (max(0, |ω(k+i)| − speed_limit)/(1 rad/s))²].
    pub constraint_weight: f64,
    /// Levels per torque dimension of the seed grid over the box (2..=9).
    pub seed_levels: usize,
    /// How many of the grid's best points, and separately of its best discrete local minima,
    /// are polished by the local solver besides the warm start, the hold point and the
    /// break-away seed (1..=3).
    pub local_starts: usize,
    /// Newton iterations per local start (1..=500): the deterministic cap.
    pub max_iterations: usize,
}

impl Default for MpcSettings {
    /// The thesis' choice (Sec. 5.3): Hp = 10, Hu = 2, ts = 4 ms, W_P = 50, W_Q = 1, W_R = 30,
    /// with force errors in units of 100 N (docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost).
    fn default() -> Self {
        Self {
            hp: 10,
            hu: 2,
            ts: 4e-3,
            w_p: 50.0,
            w_q: 1.0,
            w_r: 30.0,
            force_scale: 100.0,
            force_limit: 30_000.0,
            speed_limit: 300.0,
            friction_eps: 5.0,
            constraint_weight: 1e4,
            seed_levels: 5,
            local_starts: 2,
            max_iterations: 50,
        }
    }
}

impl MpcSettings {
    /// Check every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let count = |name: &'static str, v: usize, lo: usize, hi: usize| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v as f64, allowed: format!("an integer in {lo}..={hi}") })
            }
        };
        let real = |name: &'static str, v: f64, positive: bool, unit: &str| {
            let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
            if ok {
                Ok(())
            } else {
                let sign = if positive { "> 0" } else { "≥ 0" };
                Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and {sign} [{unit}]") })
            }
        };
        count("settings.hp", self.hp, 1, MAX_PREDICTION_HORIZON)?;
        count("settings.hu", self.hu, 1, MAX_CONTROL_HORIZON)?;
        if self.hu > self.hp {
            return Err(EmbError::InvalidParameter {
                name: "settings.hu",
                value: self.hu as f64,
                allowed: format!("1..=min(3, hp = {})", self.hp),
            });
        }
        real("settings.ts", self.ts, true, "s")?;
        real("settings.w_p", self.w_p, false, "-")?;
        real("settings.w_q", self.w_q, false, "-")?;
        real("settings.w_r", self.w_r, false, "1/(N·m)²")?;
        real("settings.force_scale", self.force_scale, true, "N")?;
        real("settings.force_limit", self.force_limit, true, "N")?;
        real("settings.speed_limit", self.speed_limit, true, "rad/s")?;
        real("settings.friction_eps", self.friction_eps, false, "s/rad")?;
        real("settings.constraint_weight", self.constraint_weight, false, "-")?;
        count("settings.seed_levels", self.seed_levels, 2, 9)?;
        count("settings.local_starts", self.local_starts, 1, 3)?;
        count("settings.max_iterations", self.max_iterations, 1, 500)
    }
}

/// Motor angle of a clamp force for the MPC's state axes, which (like the thesis' table grid,
/// 0–33 kN) may lie above Fcl_max: the stiffness inverse on the whole rising branch.
pub fn state_angle(p: &EmbParams, force: f64) -> Result<f64> {
    p.stiffness.inverse(force)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_fields_are_named() {
        MpcSettings::default().validate().unwrap();
        let bad = |s: MpcSettings, field: &str| {
            let err = s.validate().unwrap_err().to_string();
            assert!(err.contains(field), "{err}");
        };
        let d = MpcSettings::default();
        bad(MpcSettings { hu: 0, ..d }, "settings.hu");
        bad(MpcSettings { hu: 4, ..d }, "settings.hu");
        bad(MpcSettings { hp: 1, hu: 2, ..d }, "settings.hu");
        bad(MpcSettings { w_r: -1.0, ..d }, "settings.w_r");
        bad(MpcSettings { ts: f64::NAN, ..d }, "settings.ts");
        bad(MpcSettings { force_scale: 0.0, ..d }, "settings.force_scale");
        bad(MpcSettings { seed_levels: 1, ..d }, "settings.seed_levels");
    }

    #[test]
    fn state_angle_extends_above_the_force_limit() {
        let p = EmbParams::optimised();
        for force in [0.0, 822.457, 29_999.0, 30_000.0, 33_000.0] {
            let theta = state_angle(&p, force).unwrap();
            assert!((clamp_force(&p, theta) - force).abs() <= 1e-9 * force.max(1.0), "{force}");
        }
        assert!(state_angle(&p, -1.0).is_err());
        assert!(state_angle(&p, 1e6).is_err());
    }
}
