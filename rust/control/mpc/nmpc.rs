//! Online NMPC: Problem 5.3 solved at every sample, and the controller that runs it.
//!
//! **Decision.** The torque levels u_i = Tm(k+i), i = 1..Hu, in the box |u_i| ≤ Tm_max; the
//! moves ΔTm(k+i) = u_i − u_{i−1} follow (u_0 = the previous command). Optimising over the
//! levels makes the torque bound a box, enforced exactly (every iterate is projected onto it).
//!
//! **Solver** (allocation-free, deterministic):
//! 1. Seeds: the warm start (the previous solution shifted by one sample, when given), the hold
//!    u_i = Tm(k−1), from a grid of `seed_levels` evenly spaced levels per dimension over the
//!    box (`seed_levels`^Hu points; 25 for Hu = 2) its `local_starts` best points and its
//!    `local_starts` best discrete local minima (no lower neighbour along any axis), and the
//!    better of the break-away seeds. The grid finds the right basin where the cost is not
//!    convex: the flat start of Fcl ∝ θ² near contact, reversals that cross ω = 0 in different
//!    samples, optima on the bounds; the best points tend to crowd into one basin, the discrete
//!    minima each stand for one. Near rest the motor sticks while |Tm − N·Fcl| < Ts, a plateau
//!    on which "do not move" is a local minimum, and the basin of a small correction starts
//!    just past its edges, usually between two grid levels: the break-away seeds put u_Hu (or
//!    every level) at N·Fcl ± (Ts + 0.02 N·m) for the measured state (measured on 4000
//!    near-rest states, they cut the states where the solver missed the best known optimum
//!    from 16 % to 0.4 %).
//! 2. The distinct seeds (3 + 2·`local_starts` at most), in order of cost, are polished by
//!    projected Newton, except those costing more than 100× the best solution found so far
//!    (in practice: grid corners once a warm start has converged at rest). Exact gradient
//!    and Hessian of the Euler model (forward-mode second-order sensitivities,
//!    [`super::dual::Hyper`]); bounds whose gradient points outward are fixed (active set), the
//!    Newton step on the free variables uses a Cholesky factor of the Hessian shifted until
//!    positive definite (a descent direction where the cost is not convex), and a projected
//!    Armijo backtracking line search keeps every iterate in the box. Each start stops when its
//!    step falls below 1e-9 N·m, at the KKT point of the box, or after `max_iterations`; a later
//!    start also stops when it comes within 0.01 N·m of an earlier start's solution without a
//!    lower cost (the same basin: a warm start and the hold point usually both lie next to the
//!    optimum).
//! 3. The lowest cost wins; its first move ΔTm(k+1) is applied.

use std::time::Instant;

use super::dual::Hyper;
use super::prediction::{Excess, MpcState, Prediction};
use super::{MpcSettings, MAX_CONTROL_HORIZON};
use crate::control::{ClampForceController, ControlModel, Measurement};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::static_friction;
use crate::plant::stiffness::clamp_force;
use crate::control::reference::ForceReference;

const MAX_STARTS: usize = 9;
/// Break-away seeds lie this far past the edge of the stick band [N·m].
const BREAKAWAY_MARGIN: f64 = 0.02;
/// Seeds costing more than this multiple of the best solution so far are not polished.
const SKIP_FACTOR: f64 = 100.0;
/// seed_levels^Hu ≤ 9³.
const MAX_GRID: usize = 729;
/// A local start stops when its Newton step is this small [N·m] (the step after it, with
/// Newton's quadratic convergence, would be far below round-off of the levels).
const STEP_TOLERANCE: f64 = 1e-9;
/// A later start that reaches this close to an earlier solution [N·m] without beating it joins
/// it (measured: merging at 0.01 N·m instead of 1e-7 finds the same optima on 6000 random
/// states with 20 % fewer cost evaluations).
const MERGE_DISTANCE: f64 = 1e-2;

/// How the best local solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// Solutions of a batch, and the wall time of each solve [s].
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutput {
    pub solutions: Vec<NmpcSolution>,
    pub solve_seconds: Vec<f64>,
}

/// The best `k` distinct seeds by cost, sorted ascending (fixed capacity).
struct Seeds<const N: usize> {
    points: [[f64; N]; MAX_STARTS],
    costs: [f64; MAX_STARTS],
    len: usize,
    capacity: usize,
}

impl<const N: usize> Seeds<N> {
    fn new(capacity: usize) -> Self {
        Self { points: [[0.0; N]; MAX_STARTS], costs: [f64::INFINITY; MAX_STARTS], len: 0, capacity: capacity.min(MAX_STARTS) }
    }

    fn offer(&mut self, point: [f64; N], cost: f64) {
        if !cost.is_finite() {
            return;
        }
        let same = |a: &[f64; N]| a.iter().zip(&point).all(|(x, y)| (x - y).abs() <= 1e-12);
        if self.points[..self.len].iter().any(same) {
            return;
        }
        if self.len == self.capacity && cost >= self.costs[self.len - 1] {
            return;
        }
        let mut i = self.len.min(self.capacity - 1);
        if self.len < self.capacity {
            self.len += 1;
        }
        while i > 0 && self.costs[i - 1] > cost {
            self.points[i] = self.points[i - 1];
            self.costs[i] = self.costs[i - 1];
            i -= 1;
        }
        self.points[i] = point;
        self.costs[i] = cost;
    }
}

/// Newton direction on the free variables: solve (H_FF + τI)·d = −g_F with the smallest τ ≥ 0
/// (0, then 1e-10·scale·4^j) for which the Cholesky factor exists; d = 0 on fixed variables.
fn newton_direction<const N: usize>(d: &Hyper<N>, free: &[bool; N]) -> [f64; N] {
    let h: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|j| d.hessian(i, j)));
    let g = &d.g;
    let scale = (0..N).filter(|&i| free[i]).map(|i| h[i][i].abs()).fold(0.0, f64::max).max(1e-300);
    let mut tau = 0.0;
    for _ in 0..80 {
        let mut m = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                m[i][j] = if free[i] && free[j] { h[i][j] } else if i == j { 1.0 } else { 0.0 };
            }
            if free[i] {
                m[i][i] += tau;
            }
        }
        if let Some(l) = cholesky(&m, 1e-13 * scale) {
            let rhs: [f64; N] = std::array::from_fn(|i| if free[i] { -g[i] } else { 0.0 });
            return cholesky_solve(&l, &rhs);
        }
        tau = if tau == 0.0 { 1e-10 * scale } else { 4.0 * tau };
    }
    std::array::from_fn(|i| if free[i] { -g[i] / scale } else { 0.0 })
}

fn cholesky<const N: usize>(m: &[[f64; N]; N], min_pivot: f64) -> Option<[[f64; N]; N]> {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let d = m[j][j] - l[j][..j].iter().map(|x| x * x).sum::<f64>();
        // Also rejects NaN pivots.
        if d.is_nan() || d <= min_pivot {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..N {
            let s = m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / d;
        }
    }
    Some(l)
}

fn cholesky_solve<const N: usize>(l: &[[f64; N]; N], b: &[f64; N]) -> [f64; N] {
    let mut y = [0.0; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// The online solver for one parameter set and one [`MpcSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nmpc {
    params: EmbParams,
    settings: MpcSettings,
    model: Prediction,
}

struct Local<const N: usize> {
    point: [f64; N],
    cost: f64,
    iterations: usize,
    status: SolveStatus,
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
        let peak = if p.k1 < 0.0 { -2.0 * p.k2 / (3.0 * p.k1) } else { f64::INFINITY };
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

    fn solve_n<const N: usize>(&self, state: &MpcState, warm_start: Option<&[f64; MAX_CONTROL_HORIZON]>) -> NmpcSolution {
        let s = &self.settings;
        let tm = self.params.tm_max;
        let mut evaluations = 0;
        let mut cost = |u: &[f64; N]| {
            evaluations += 1;
            self.model.cost(state, u).0
        };
        // Seeds: the warm start and the hold point, the `local_starts` best points of the grid
        // and its `local_starts` best discrete local minima (no lower neighbour along any
        // axis; each stands for a basin, where the best points tend to crowd into one). Grid
        // in odometer order, index = Σ d_i·m^i.
        let mut seeds = Seeds::<N>::new(MAX_STARTS);
        if let Some(w) = warm_start {
            let u: [f64; N] = std::array::from_fn(|i| w[i].clamp(-tm, tm));
            seeds.offer(u, cost(&u));
        }
        let hold = [state.previous_torque.clamp(-tm, tm); N];
        seeds.offer(hold, cost(&hold));
        let m = s.seed_levels;
        let spacing = 2.0 * tm / (m - 1) as f64;
        let level = |d: usize| if d + 1 == m { tm } else { -tm + spacing * d as f64 };
        let point = |k: usize| -> [f64; N] { std::array::from_fn(|i| level(k / m.pow(i as u32) % m)) };
        let points = m.pow(N as u32);
        let mut grid = [0.0_f64; MAX_GRID];
        let mut best_points = Seeds::<N>::new(s.local_starts);
        for (k, slot) in grid.iter_mut().enumerate().take(points) {
            let u = point(k);
            *slot = cost(&u);
            best_points.offer(u, *slot);
        }
        let mut best_minima = Seeds::<N>::new(s.local_starts);
        for k in 0..points {
            let minimum = (0..N).all(|i| {
                let stride = m.pow(i as u32);
                let d = k / stride % m;
                (d == 0 || grid[k - stride] >= grid[k]) && (d + 1 == m || grid[k + stride] >= grid[k])
            });
            if minimum {
                best_minima.offer(point(k), grid[k]);
            }
        }
        // Break-away seeds: at rest the motor sticks while |Tm − N·Fcl| < Ts, a plateau where
        // "do not move" is a local minimum; the levels just past its edges, N·Fcl ± (Ts + δ),
        // start the basins of a small correction.
        let mut edges = Seeds::<N>::new(1);
        let force = clamp_force(&self.params, state.motor_angle);
        let breakaway = static_friction(&self.params, state.motor_angle) + BREAKAWAY_MARGIN;
        for e in [self.params.n * force + breakaway, self.params.n * force - breakaway] {
            let e = e.clamp(-tm, tm);
            let all = [e; N];
            edges.offer(all, cost(&all));
            if N > 1 {
                let mut last = hold;
                last[N - 1] = e;
                edges.offer(last, cost(&last));
            }
        }
        for group in [&best_points, &best_minima, &edges] {
            for j in 0..group.len {
                seeds.offer(group.points[j], group.costs[j]);
            }
        }
        let mut best = Local { point: seeds.points[0], cost: seeds.costs[0], iterations: 0, status: SolveStatus::Converged };
        let mut iterations = 0;
        let mut found = [([0.0; N], 0.0); MAX_STARTS];
        let mut polished = 0;
        for k in 0..seeds.len {
            let (seed, seed_cost) = (seeds.points[k], seeds.costs[k]);
            let near = |(p, c): &([f64; N], f64)| seed_cost >= *c && (0..N).all(|i| (p[i] - seed[i]).abs() <= MERGE_DISTANCE);
            if found[..polished].iter().any(near) || (polished > 0 && seed_cost > SKIP_FACTOR * best.cost) {
                continue;
            }
            let local = self.local::<N>(state, seed, &found[..polished], &mut evaluations);
            iterations += local.iterations;
            found[polished] = (local.point, local.cost);
            polished += 1;
            if local.cost < best.cost || k == 0 {
                best = local;
            }
        }
        let (cost, excess) = self.model.cost(state, &best.point);
        let mut torque = [0.0; MAX_CONTROL_HORIZON];
        torque[..N].copy_from_slice(&best.point);
        NmpcSolution {
            first_move: best.point[0] - state.previous_torque,
            torque,
            hu: N,
            cost,
            iterations,
            evaluations: evaluations + 1,
            // A cost that is not finite (e.g. overflow far outside the envelope) is no solution.
            status: if cost.is_finite() { best.status } else { SolveStatus::Failed },
            excess,
        }
    }

    /// Projected Newton from `start` (see the module notes). A start whose iterate comes within
    /// [`MERGE_DISTANCE`] of an earlier start's solution (`known`: levels and cost) without
    /// beating its cost stops: it is in the same basin and would only repeat that solution.
    fn local<const N: usize>(&self, state: &MpcState, start: [f64; N], known: &[([f64; N], f64)], evaluations: &mut usize) -> Local<N> {
        let tm = self.params.tm_max;
        let mut u = start;
        let mut f = f64::INFINITY;
        for iteration in 1..=self.settings.max_iterations {
            let vars: [Hyper<N>; N] = std::array::from_fn(|i| Hyper::variable(u[i], i));
            let (d, _) = self.model.cost(state, &vars);
            *evaluations += 1;
            f = d.v;
            let free: [bool; N] = std::array::from_fn(|i| !((u[i] <= -tm && d.g[i] > 0.0) || (u[i] >= tm && d.g[i] < 0.0)));
            if !free.iter().any(|&x| x) {
                return Local { point: u, cost: f, iterations: iteration, status: SolveStatus::Converged };
            }
            let step = newton_direction(&d, &free);
            let size = step.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            if size <= STEP_TOLERANCE {
                return Local { point: u, cost: f, iterations: iteration, status: SolveStatus::Converged };
            }
            // Projected Armijo backtracking by halving.
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..40 {
                let trial: [f64; N] = std::array::from_fn(|i| (u[i] + alpha * step[i]).clamp(-tm, tm));
                let ft = self.model.cost(state, &trial).0;
                *evaluations += 1;
                let slope: f64 = (0..N).map(|i| d.g[i] * (trial[i] - u[i])).sum();
                if ft < f && ft <= f + 1e-4 * slope {
                    accepted = Some((trial, ft));
                    break;
                }
                alpha *= 0.5;
            }
            let Some((trial, ft)) = accepted else {
                // No decrease: at the optimum to round-off when the step is already tiny.
                let status = if size <= 1e-6 { SolveStatus::Converged } else { SolveStatus::Stalled };
                return Local { point: u, cost: f, iterations: iteration, status };
            };
            let moved = (0..N).fold(0.0_f64, |m, i| m.max((trial[i] - u[i]).abs()));
            u = trial;
            f = ft;
            let merged = known.iter().any(|(k, c)| f >= *c && (0..N).all(|i| (k[i] - u[i]).abs() <= MERGE_DISTANCE));
            if moved <= STEP_TOLERANCE || merged {
                return Local { point: u, cost: f, iterations: iteration, status: SolveStatus::Converged };
            }
        }
        Local { point: u, cost: f, iterations: self.settings.max_iterations, status: SolveStatus::IterationLimit }
    }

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

/// Online NMPC as a clamp-force controller: at each sample the measured force (θ(F) above
/// `contact_force`, the encoder angle below, as [`ControlModel::feedback_angle`]), the measured
/// speed, the held reference and its own previous command Tm(k−1) form the state; it applies
/// u_1 = Tm(k−1) + ΔTm(k+1) and keeps the rest of the solution, shifted, as the next warm start.
#[derive(Debug, Clone, PartialEq)]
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
    use crate::plant::stiffness::motor_angle;

    fn solver(settings: MpcSettings) -> Nmpc {
        Nmpc::new(EmbParams::optimised(), settings).unwrap()
    }

    fn brute_force(n: &Nmpc, state: &MpcState, points: usize) -> f64 {
        let tm = n.params().tm_max;
        let mut best = f64::INFINITY;
        for i in 0..points {
            for j in 0..points {
                let u = [-tm + 2.0 * tm * i as f64 / (points - 1) as f64, -tm + 2.0 * tm * j as f64 / (points - 1) as f64];
                best = best.min(n.cost(state, &u).unwrap());
            }
        }
        best
    }

    #[test]
    fn beats_a_fine_grid_on_assorted_states() {
        let n = solver(MpcSettings::default());
        let p = *n.params();
        let states = [
            (20e3, 400.0, 0.0, 0.0),
            (2e3, 1900.0, 30.0, 0.3),
            (0.0, 25e3, -200.0, -1.0),
            (15e3, 15e3, 0.0, p.n * 15e3),
            (29e3, 28e3, 250.0, 2.5),
            (5e3, 0.0, 0.0, 0.0),
        ];
        for (reference, force, speed, previous) in states {
            let state = MpcState { reference, motor_angle: motor_angle(&p, force).unwrap(), motor_speed: speed, previous_torque: previous };
            let s = n.solve(&state, None).unwrap();
            let grid = brute_force(&n, &state, 121);
            assert!(s.cost <= grid * (1.0 + 1e-9), "{state:?}: {} vs grid {grid}", s.cost);
            assert!(s.levels().iter().all(|u| u.abs() <= p.tm_max));
            assert_eq!(s.status, SolveStatus::Converged, "{state:?}");
            assert!((s.first_move - (s.torque[0] - previous)).abs() < 1e-15);
        }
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

    #[test]
    fn batch_equals_single_solves_on_any_thread_count() {
        let n = solver(MpcSettings::default());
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
