//! Online NMPC: Problem 5.3 solved at every sample: the [`Nmpc`] solver's interface (checked
//! states, cost, single solves) and its solution.
//!
//! * [`solver`]: the seed grid and projected Newton that solve one problem.
//! * [`batch`]: many independent problems on worker threads ([`Nmpc::solve_batch`]).
//! * [`controller`]: the [`NmpcController`] that runs the solver as a clamp-force controller.
//!
//! **Decision.** The torque levels u_i = Tm(k+i), i = 1..Hu, in the box |u_i| ≤ Tm_max; the
//! moves ΔTm(k+i) = u_i − u_{i−1} follow (u_0 = the previous command). Optimising over the
//! levels makes the torque bound a box, enforced exactly (every iterate is projected onto it).

pub mod batch;
pub mod controller;
pub mod solver;

pub use batch::BatchOutput;
pub use controller::NmpcController;

use super::prediction::{Excess, MpcState, Prediction};
use super::{MpcSettings, MAX_CONTROL_HORIZON};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;

/// How the best local solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SolveStatus {
    /// Newton step below tolerance or KKT point of the box.
    Converged,
    /// `max_iterations` reached.
    IterationLimit,
    /// The line search found no decrease along a non-negligible Newton step.
    Stalled,
    /// The cost at the returned levels is not finite.
    Failed,
}

impl SolveStatus {
    pub fn name(self) -> &'static str {
        match self {
            SolveStatus::Converged => "converged",
            SolveStatus::IterationLimit => "iteration_limit",
            SolveStatus::Stalled => "stalled",
            SolveStatus::Failed => "failed",
        }
    }

    /// 0 converged, 1 iteration limit, 2 stalled, 3 failed (the batched solve's status column).
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// The solution of one Problem 5.3.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NmpcSolution {
    /// ΔTm(k+1) = u_1 − Tm(k−1) [N·m].
    pub first_move: f64,
    /// The optimal torque levels u_1..u_Hu [N·m] (entries beyond Hu are 0).
    pub torque: [f64; MAX_CONTROL_HORIZON],
    pub hu: usize,
    /// Optimal cost (5.42) including the constraint penalty.
    pub cost: f64,
    /// Newton iterations over all local starts.
    pub iterations: usize,
    /// Cost evaluations (seeds and line searches; each Newton iteration adds one more with
    /// derivatives).
    pub evaluations: usize,
    pub status: SolveStatus,
    /// Largest predicted state-constraint violations at the optimum (≤ 0: inactive).
    pub excess: Excess,
}

impl NmpcSolution {
    /// u_1..u_Hu.
    pub fn levels(&self) -> &[f64] {
        &self.torque[..self.hu]
    }

    /// Whether the optimal predicted trajectory violates (and so the penalty acts on) a state
    /// constraint.
    pub fn constraints_active(&self) -> bool {
        self.excess.force > 0.0 || self.excess.speed > 0.0
    }
}

/// The online solver for one parameter set and one [`MpcSettings`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Nmpc {
    params: EmbParams,
    settings: MpcSettings,
    model: Prediction,
}

impl Nmpc {
    pub fn new(params: EmbParams, settings: MpcSettings) -> Result<Self> {
        params.validate()?;
        settings.validate()?;
        Ok(Self { params, settings, model: Prediction::new(&params, &settings) })
    }

    pub fn params(&self) -> &EmbParams {
        &self.params
    }

    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    fn check_finite_state(state: &MpcState) -> Result<()> {
        check_finite(
            "state",
            &[state.reference, state.motor_angle, state.motor_speed, state.previous_torque],
        )
    }

    /// A finite state inside the model's envelope: reference in [0, Fcl_max], θ between a 100 rad
    /// air gap and the stiffness curve's peak, |ω| up to the no-load speed vq_max/Kb, and
    /// |Tm(k−1)| ≤ Tm_max.
    fn check_state(&self, state: &MpcState) -> Result<()> {
        Self::check_finite_state(state)?;
        let p = &self.params;
        let peak = p.stiffness.peak_angle();
        let no_load = p.vq_max / p.kb;
        let checks = [
            ("reference", state.reference, 0.0, p.fcl_max, "[0, Fcl_max] N"),
            ("motor_angle", state.motor_angle, -100.0, peak, "[-100 rad, the stiffness curve's peak]"),
            ("motor_speed", state.motor_speed, -no_load, no_load, "±vq_max/Kb, the no-load speed"),
            ("previous_torque", state.previous_torque, -p.tm_max, p.tm_max, "±Tm_max"),
        ];
        for (name, value, lo, hi, what) in checks {
            let slack = 1e-12 * hi.abs().max(lo.abs()).min(1e300);
            if !(lo - slack..=hi + slack).contains(&value) {
                return Err(EmbError::OutOfRange { name, value, allowed: format!("[{lo}, {hi}] ({what})") });
            }
        }
        Ok(())
    }

    /// The cost (5.42) with the penalty for given levels u_1..u_Hu (length Hu) [-].
    pub fn cost(&self, state: &MpcState, levels: &[f64]) -> Result<f64> {
        self.check_state(state)?;
        check_finite("levels", levels)?;
        if levels.len() != self.settings.hu {
            return Err(EmbError::InvalidInput {
                name: "levels",
                reason: format!("{} levels for hu = {}", levels.len(), self.settings.hu),
            });
        }
        let pick = |i: usize| levels[i];
        Ok(match self.settings.hu {
            1 => self.model.cost(state, &[pick(0)]).0,
            2 => self.model.cost(state, &[pick(0), pick(1)]).0,
            _ => self.model.cost(state, &[pick(0), pick(1), pick(2)]).0,
        })
    }

    /// Solve Problem 5.3 from `state`, optionally warm-started at `warm_start` (Hu levels).
    pub fn solve(&self, state: &MpcState, warm_start: Option<&[f64]>) -> Result<NmpcSolution> {
        self.check_state(state)?;
        let warm = match warm_start {
            None => None,
            Some(w) => {
                check_finite("warm_start", w)?;
                if w.len() != self.settings.hu {
                    return Err(EmbError::InvalidInput {
                        name: "warm_start",
                        reason: format!("{} levels for hu = {}", w.len(), self.settings.hu),
                    });
                }
                let mut levels = [0.0; MAX_CONTROL_HORIZON];
                levels[..w.len()].copy_from_slice(w);
                Some(levels)
            }
        };
        Ok(self.solve_unchecked(state, warm.as_ref()))
    }

    /// [`Self::solve`] for a finite state and warm start (the controller's hot path).
    pub fn solve_unchecked(&self, state: &MpcState, warm_start: Option<&[f64; MAX_CONTROL_HORIZON]>) -> NmpcSolution {
        match self.settings.hu {
            1 => self.solve_n::<1>(state, warm_start),
            2 => self.solve_n::<2>(state, warm_start),
            _ => self.solve_n::<3>(state, warm_start),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::stiffness::motor_angle;

    fn solver(settings: MpcSettings) -> Nmpc {
        Nmpc::new(EmbParams::optimised(), settings).unwrap()
    }

    #[test]
    fn every_control_horizon_solves_and_warm_start_agrees() {
        let p = EmbParams::optimised();
        for hu in 1..=3 {
            let n = solver(MpcSettings { hu, ..Default::default() });
            let state = MpcState { reference: 8e3, motor_angle: motor_angle(&p, 3e3).unwrap(), motor_speed: 50.0, previous_torque: 1.0 };
            let cold = n.solve(&state, None).unwrap();
            let warm = n.solve(&state, Some(cold.levels())).unwrap();
            assert!((cold.cost - warm.cost).abs() <= 1e-12 * cold.cost, "hu {hu}");
            assert_eq!(cold.hu, hu);
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let n = solver(MpcSettings::default());
        let state = MpcState { reference: 1e3, motor_angle: f64::NAN, motor_speed: 0.0, previous_torque: 0.0 };
        assert!(n.solve(&state, None).unwrap_err().to_string().contains("state"));
        let ok = MpcState { motor_angle: 1.0, ..state };
        assert!(n.solve(&ok, Some(&[0.0])).is_err());
        assert!(Nmpc::new(EmbParams::optimised(), MpcSettings { hu: 0, ..Default::default() }).is_err());
    }
}
