//! The explicit MPC's values (5.43): at each table point (Fcl_r, Fcl, ω, Tm(k−1)) the first move
//! ΔTm(k+1) of Problem 5.3 solved from cold (no warm start, so a point's value does not depend on
//! which points a worker solved before it).
//!
//! The table knows the clamp force, not the motor angle, so the state angle is θ(Fcl)
//! ([`state_angle`]); in the air gap (Fcl = 0) that is the contact angle, as for the thesis'
//! table. Forces are held within [0, 1.1·Fcl_max] (the thesis' axis ends at 33 kN for
//! Fcl_max = 30 kN): a force-error layout reaches Fcl = Fcl_r + e < 0, solved as Fcl = 0 (what a
//! measurement would give), and Fcl_r + e far above the state limit, solved at the ceiling. The
//! reference is held within [0, Fcl_max] as the online controller holds it.

use super::nmpc::Nmpc;
use super::prediction::MpcState;
use super::state_angle;
use super::table::INPUTS;
use super::MpcSettings;
use crate::error::{EmbError, Result};
use crate::params::EmbParams;

/// Largest tabulated clamp force as a multiple of Fcl_max.
pub const FORCE_CEILING: f64 = 1.1;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NmpcLaw {
    solver: Nmpc,
}

impl NmpcLaw {
    /// The law: fails (naming `params`) if the force ceiling 1.1·Fcl_max has no state angle
    /// (the stiffness cubic peaks below it).
    pub fn new(params: EmbParams, settings: MpcSettings) -> Result<Self> {
        let ceiling = FORCE_CEILING * params.fcl_max;
        state_angle(&params, ceiling).map_err(|e| EmbError::InvalidInput {
            name: "params",
            reason: format!("the table's force ceiling {ceiling} N (1.1·Fcl_max) has no motor angle: the stiffness peaks below it ({e})"),
        })?;
        Ok(Self { solver: Nmpc::new(params, settings)? })
    }

    pub fn solver(&self) -> &Nmpc {
        &self.solver
    }

    /// ΔTm [N·m] at one table point (physical inputs).
    pub fn delta(&self, q: [f64; INPUTS]) -> f64 {
        let [reference, force, speed, previous] = q;
        let p = self.solver.params();
        // `new` checked the ceiling, and θ(F) is monotone, so this cannot fail.
        let motor_angle = state_angle(p, force.clamp(0.0, FORCE_CEILING * p.fcl_max)).unwrap_or(f64::NAN);
        let state = MpcState { reference: reference.clamp(0.0, p.fcl_max), motor_angle, motor_speed: speed, previous_torque: previous };
        self.solver.solve_unchecked(&state, None).first_move
    }

    /// The batched form a table build takes.
    pub fn evaluate(&self, inputs: &[[f64; INPUTS]], out: &mut [f64]) {
        for (q, o) in inputs.iter().zip(out.iter_mut()) {
            *o = self.delta(*q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_the_cold_solve_of_its_state() {
        let p = EmbParams::optimised();
        let s = MpcSettings::default();
        let law = NmpcLaw::new(p, s).unwrap();
        let q = [13e3, 8e3, 50.0, 1.0];
        let state = MpcState { reference: 13e3, motor_angle: state_angle(&p, 8e3).unwrap(), motor_speed: 50.0, previous_torque: 1.0 };
        let expected = Nmpc::new(p, s).unwrap().solve(&state, None).unwrap().first_move;
        assert_eq!(law.delta(q), expected);
        let mut out = [0.0; 2];
        law.evaluate(&[q, [0.0, 0.0, 0.0, 0.0]], &mut out);
        assert_eq!(out[0], expected);
        assert!(out.iter().all(|v| v.is_finite() && v.abs() <= 2.0 * p.tm_max));
    }

    #[test]
    fn forces_and_the_reference_are_held_in_range() {
        let law = NmpcLaw::new(EmbParams::optimised(), MpcSettings::default()).unwrap();
        assert_eq!(law.delta([3e3, -2e3, 0.0, 0.5]), law.delta([3e3, 0.0, 0.0, 0.5]));
        assert_eq!(law.delta([30e3, 60e3, 0.0, 0.5]), law.delta([30e3, 33e3, 0.0, 0.5]));
        assert_eq!(law.delta([40e3, 10e3, 0.0, 0.5]), law.delta([30e3, 10e3, 0.0, 0.5]));
    }

    #[test]
    fn a_force_beyond_the_stiffness_peak_is_refused() {
        // The cubic peaks at 4·k2³/(27·k1²): put that at 31.5 kN, below the 33 kN ceiling.
        let k2 = 32.9_f64;
        let stiffness = crate::plant::stiffness::Stiffness::Cubic { k1: -(4.0 * k2.powi(3) / (27.0 * 31.5e3)).sqrt(), k2 };
        let p = EmbParams { stiffness, ..EmbParams::optimised() };
        assert!(p.validate().is_ok());
        let err = NmpcLaw::new(p, MpcSettings::default());
        assert!(matches!(err, Err(EmbError::InvalidInput { name: "params", .. })), "{err:?}");
    }
}
