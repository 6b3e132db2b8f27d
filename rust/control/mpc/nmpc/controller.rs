//! The online NMPC as a clamp-force controller: the measured state in, the first optimal
//! level out, the rest of the solution kept as the next warm start.

use super::{Nmpc, NmpcSolution};
use crate::control::mpc::prediction::MpcState;
use crate::control::mpc::{MpcSettings, MAX_CONTROL_HORIZON};
use crate::control::reference::ForceReference;
use crate::control::{ClampForceController, ControlModel, Measurement};
use crate::error::Result;
use crate::params::EmbParams;

/// Online NMPC as a clamp-force controller: at each sample the measured force (θ(F) above
/// `contact_force`, the encoder angle below, as [`ControlModel::feedback_angle`]), the measured
/// speed, the held reference and its own previous command Tm(k−1) form the state; it applies
/// u_1 = Tm(k−1) + ΔTm(k+1) and keeps the rest of the solution, shifted, as the next warm start.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NmpcController {
    solver: Nmpc,
    model: ControlModel,
    previous_torque: f64,
    feedback: f64,
    warm: Option<[f64; MAX_CONTROL_HORIZON]>,
    last: Option<NmpcSolution>,
}

impl NmpcController {
    pub fn new(params: EmbParams, settings: MpcSettings, contact_force: f64) -> Result<Self> {
        let solver = Nmpc::new(params, settings)?;
        let model = ControlModel::new(params, settings.friction_eps, contact_force, 0.0)?;
        Ok(Self { solver, model, previous_torque: 0.0, feedback: 0.0, warm: None, last: None })
    }

    pub fn solver(&self) -> &Nmpc {
        &self.solver
    }

    /// The solution behind the last command (None before the first step or after a reset).
    pub fn last_solution(&self) -> Option<&NmpcSolution> {
        self.last.as_ref()
    }

    /// Tm(k−1), the controller's state [N·m].
    pub fn previous_torque(&self) -> f64 {
        self.previous_torque
    }
}

impl ClampForceController for NmpcController {
    fn step(&mut self, m: &Measurement, r: &ForceReference) -> f64 {
        let p = self.solver.params();
        let theta = self.model.feedback_angle(m, self.feedback);
        let state = MpcState {
            reference: r.clamp_force.clamp(0.0, p.fcl_max),
            motor_angle: theta,
            motor_speed: m.motor_speed,
            previous_torque: self.previous_torque,
        };
        if Nmpc::check_finite_state(&state).is_err() {
            // A non-finite measurement: hold the last command (the Python layer rejects these).
            return self.previous_torque;
        }
        self.feedback = theta;
        let solution = self.solver.solve_unchecked(&state, self.warm.as_ref());
        let hu = solution.hu;
        let mut warm = solution.torque;
        warm.copy_within(1..hu, 0);
        warm[hu - 1] = solution.torque[hu - 1];
        self.warm = Some(warm);
        self.previous_torque = solution.torque[0];
        self.last = Some(solution);
        solution.torque[0]
    }

    fn reset(&mut self) {
        self.previous_torque = 0.0;
        self.feedback = 0.0;
        self.warm = None;
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_holds_its_previous_torque_and_resets() {
        let p = EmbParams::optimised();
        let mut c = NmpcController::new(p, MpcSettings::default(), 50.0).unwrap();
        let m = Measurement { clamp_force: 400.0, motor_angle: 0.0, motor_speed: 0.0 };
        let r = ForceReference { clamp_force: 20e3, ..Default::default() };
        let u = c.step(&m, &r);
        assert!(u > 0.0 && u <= p.tm_max);
        assert_eq!(c.previous_torque(), u);
        assert!((c.last_solution().unwrap().first_move - u).abs() < 1e-15);
        c.reset();
        assert_eq!(c.previous_torque(), 0.0);
        assert!(c.last_solution().is_none());
    }
}
