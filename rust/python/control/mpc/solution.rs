//! An NMPC solution (`crate::control::mpc::nmpc::NmpcSolution`) as the tuple Python receives.

use crate::control::mpc::nmpc::NmpcSolution;

/// (first move, levels, cost, iterations, evaluations, status, force excess, speed excess).
pub type SolutionTuple = (f64, Vec<f64>, f64, usize, usize, &'static str, f64, f64);

pub fn solution_tuple(s: &NmpcSolution) -> SolutionTuple {
    (s.first_move, s.levels().to_vec(), s.cost, s.iterations, s.evaluations, s.status.name(), s.excess.force, s.excess.speed)
}
