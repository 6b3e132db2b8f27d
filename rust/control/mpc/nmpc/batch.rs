//! Batched NMPC solves: independent Problems 5.3 on worker threads, results independent of the
//! thread count (Python's `nmpc_solve_batch`).

use std::time::Instant;

use super::{Nmpc, NmpcSolution, SolveStatus};
use crate::control::mpc::prediction::{Excess, MpcState};
use crate::control::mpc::MAX_CONTROL_HORIZON;
use crate::error::{EmbError, Result};

/// Solutions of a batch, and the wall time of each solve [s].
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutput {
    pub solutions: Vec<NmpcSolution>,
    pub solve_seconds: Vec<f64>,
}

impl Nmpc {
    /// Solve independent problems (no warm start across them unless `warm_start` gives one per
    /// state) on `threads` threads; results are independent of the thread count.
    pub fn solve_batch(
        &self,
        states: &[MpcState],
        warm_start: Option<&[[f64; MAX_CONTROL_HORIZON]]>,
        threads: usize,
    ) -> Result<BatchOutput> {
        for (i, state) in states.iter().enumerate() {
            self.check_state(state).map_err(|e| EmbError::InvalidInput {
                name: "states",
                reason: format!("state {i} ({state:?}): {e}"),
            })?;
        }
        if let Some(w) = warm_start {
            if w.len() != states.len() {
                return Err(EmbError::InvalidInput {
                    name: "warm_start",
                    reason: format!("{} rows for {} states", w.len(), states.len()),
                });
            }
            if let Some(i) = w.iter().position(|row| row.iter().any(|x| !x.is_finite())) {
                return Err(EmbError::InvalidInput { name: "warm_start", reason: format!("row {i} is not finite") });
            }
        }
        let empty = NmpcSolution {
            first_move: 0.0,
            torque: [0.0; MAX_CONTROL_HORIZON],
            hu: self.settings.hu,
            cost: 0.0,
            iterations: 0,
            evaluations: 0,
            status: SolveStatus::Converged,
            excess: Excess { force: 0.0, speed: 0.0 },
        };
        let mut solutions = vec![empty; states.len()];
        let mut solve_seconds = vec![0.0; states.len()];
        const CHUNK: usize = 512;
        let work = std::sync::Mutex::new(
            solutions.chunks_mut(CHUNK).zip(solve_seconds.chunks_mut(CHUNK)).enumerate(),
        );
        let run = || loop {
            let next = work.lock().map(|mut w| w.next()).unwrap_or(None);
            let Some((chunk, (out, seconds))) = next else { break };
            let first = chunk * CHUNK;
            for (j, (solution, time)) in out.iter_mut().zip(seconds.iter_mut()).enumerate() {
                let start = Instant::now();
                *solution = self.solve_unchecked(&states[first + j], warm_start.map(|w| &w[first + j]));
                *time = start.elapsed().as_secs_f64();
            }
        };
        let threads = threads.clamp(1, 64);
        if threads == 1 {
            run();
        } else {
            std::thread::scope(|scope| {
                for _ in 0..threads {
                    scope.spawn(run);
                }
            });
        }
        Ok(BatchOutput { solutions, solve_seconds })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::mpc::MpcSettings;
    use crate::params::EmbParams;

    #[test]
    fn batch_equals_single_solves_on_any_thread_count() {
        let n = Nmpc::new(EmbParams::optimised(), MpcSettings::default()).unwrap();
        let states: Vec<MpcState> = (0..700)
            .map(|i| {
                let x = i as f64 / 700.0;
                MpcState { reference: 30e3 * x, motor_angle: 30.0 * (1.0 - x), motor_speed: 600.0 * x - 300.0, previous_torque: 6.0 * x - 3.0 }
            })
            .collect();
        let one = n.solve_batch(&states, None, 1).unwrap();
        let two = n.solve_batch(&states, None, 2).unwrap();
        assert_eq!(one.solutions, two.solutions);
        assert_eq!(one.solutions[123], n.solve(&states[123], None).unwrap());
    }
}
