//! The extended Kalman filter of the prediction-error method (Procedure 4.2, (4.13)–(4.18)) on
//! the identification model of [`super::sensitivity`], with the exact gradient of the PEM cost.
//!
//! Model. x = [θ, ω], or [θ, ω, z] with LuGre's bristle deflection z (prior 0, variance 0;
//! not measured); x_{k+1} = fd(x_k, sat(u_k) + v_k; p̄) is the backward-Euler map of
//! `sensitivity.rs` (same substeps, same Newton), u_k the measured torque held over sample k,
//! v_k ~ N(0, Q) torque noise [N·m²]; y_k = h̄(x_k) + e_k, e_k ~ N(0, R), R = diag(r1, r2) in the
//! scaled outputs h̄ = [Fcl/10⁴, ω/10²] (4.9). The measured torque is limited to ±Tm_max like
//! the OEM's model and the noise enters after the limit, so Γ = ∂fd/∂u (exact, from the
//! discrete map) is never zeroed by the limit; the thesis writes Bv·Q·Bvᵀ with Bv = [0, 1/J]ᵀ
//! (4.1), which has the right direction but not the right size for a torque held over 1 ms.
//!
//! Filter. At k = 0 the prior is x0 with covariance P0; for k = 0..n: ε_k = y_k − h̄(x_k⁻),
//! S_k = C P⁻ Cᵀ + R (4.15), K = P⁻ Cᵀ S⁻¹ (4.14), x⁺ = x⁻ + K ε (4.16), P⁺ in Joseph form
//! (I − KC) P⁻ (I − KC)ᵀ + K R Kᵀ (symmetric PSD where (4.16)'s (I − KC) P⁻ is not, to
//! round-off), then P⁻ = A P⁺ Aᵀ + Γ Q Γᵀ with A = ∂fd/∂x (4.13), (4.17). The thesis starts
//! from a posterior x̂(1|1) = x0; here x0 is the prior of the first sample, whose innovation
//! enters the cost (with P0 = 0 the two differ only by that term).
//! Cost V = ½ Σ_k ε_kᵀ S_k⁻¹ ε_k + ½ Σ_k log det S_k (4.18, with the log-det term per sample).
//!
//! Gradient. The same filter code is generic over the scalar: f64 for the cost alone, and a
//! forward-mode dual number (num-dual `DualSVec64<G>`, G = 12 for the thesis' seven parameters,
//! wider for other structures) carrying ∂/∂θ for θ = [p̄ (np), x0 (2), log Q, log r1, log r2]. The implicit steps are solved by Newton in f64, then ONE Newton
//! correction is taken in dual arithmetic, y_D = y − M⁻¹(y − x_D − h·f(y, θ_D)) with
//! M = I − h·∂f/∂x(y) in f64: at convergence this carries the exact derivative
//! M⁻¹(∂x/∂θ + h·∂f/∂θ) (implicit-function theorem). A and Γ are then formed in dual arithmetic
//! from ∂f/∂x at the dual state, so their own dependence on θ (second derivatives of f) is
//! exact too. In the f64 path the same correction is one more Newton step, so both paths give
//! the same cost to round-off.
//!
//! Files: the filter pass (`filter.rs`) on the generic model of [`super::model`]; here the problem, the
//! estimated parameters θ, the recorded run, the input checks and the entry points.

use nalgebra::{Const, U1};
use num_dual::DualSVec64;

use super::model::{check_count, with_parameters, MAX_IDENTIFIED};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use filter::filter;

mod filter;
#[cfg(test)]
mod tests;

/// The coordinates of θ after p̄: x0 (2), log Q, log r1, log r2.
pub const N_NOISE: usize = 5;

/// What the filter is run on: the data and the settings that are not estimated.
#[derive(Debug, Clone, Copy)]
pub struct EkfProblem<'a> {
    /// J, N, eps, Tm_max and the parameters not identified.
    pub base: EmbParams,
    /// The normalisation p_nom of p̄ (4.8), one value per identified parameter of `base`'s
    /// structure (any stiffness curve and friction).
    pub p_nom: &'a [f64],
    /// Measured motor torque u_k, held over sample k [N·m]: n values.
    pub torque: &'a [f64],
    /// Measured scaled outputs y_k = [Fcl/10⁴, ω/10²] at the n + 1 sample instants.
    pub measurements: &'a [[f64; 2]],
    /// P0: covariance of the prior x0 [rad², rad²/s], symmetric positive semi-definite.
    pub initial_covariance: [[f64; 2]; 2],
    /// Sample time [s].
    pub sample_time: f64,
    /// Backward-Euler substeps per sample.
    pub substeps: usize,
}

/// The filter parameters θ that the PEM estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct EkfParameters {
    /// Normalised parameters p̄ = p / p_nom (the thesis': [k1, k2, TC, Ts0, Tv, mu_s, omega_s]).
    pub p_bar: Vec<f64>,
    /// Prior state at sample 0 [rad, rad/s].
    pub x0: [f64; 2],
    /// Q: variance of the torque noise v_k [N·m²], > 0.
    pub torque_noise_variance: f64,
    /// R = diag(r1, r2): variances of the scaled output noise, > 0.
    pub output_noise_variance: [f64; 2],
}

impl EkfParameters {
    /// θ = [p̄, x0, log Q, log r1, log r2], the coordinates of [`EkfRun::gradient`].
    pub fn to_theta(&self) -> Vec<f64> {
        let mut theta = self.p_bar.clone();
        theta.extend_from_slice(&self.x0);
        theta.push(self.torque_noise_variance.ln());
        theta.extend(self.output_noise_variance.map(f64::ln));
        theta
    }

    /// The inverse of [`EkfParameters::to_theta`] (θ has np + 5 entries).
    pub fn from_theta(theta: &[f64]) -> Self {
        let np = theta.len().saturating_sub(N_NOISE);
        Self {
            p_bar: theta[..np].to_vec(),
            x0: [theta[np], theta[np + 1]],
            torque_noise_variance: theta[np + 2].exp(),
            output_noise_variance: [theta[np + 3].exp(), theta[np + 4].exp()],
        }
    }
}

/// One filter pass, sample by sample (n + 1 rows; scaled output units where outputs appear).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EkfRun {
    /// One-step predictions ŷ_k = h̄(x_k⁻).
    pub predictions: Vec<[f64; 2]>,
    /// Innovations ε_k = y_k − ŷ_k.
    pub innovations: Vec<[f64; 2]>,
    /// Innovation covariances S_k (4.15).
    pub innovation_covariances: Vec<[[f64; 2]; 2]>,
    /// Filtered states x_k⁺ [rad, rad/s] (4.16).
    pub filtered_states: Vec<[f64; 2]>,
    /// Filtered covariances P_k⁺ (Joseph form).
    pub filtered_covariances: Vec<[[f64; 2]; 2]>,
    /// The PEM cost V (4.18).
    pub cost: f64,
    /// ∂V/∂θ, θ = [p̄ (np), x0 (2), log Q, log r1, log r2], when asked for.
    pub gradient: Option<Vec<f64>>,
}

impl EkfRun {
    pub(super) fn with_capacity(rows: usize) -> Self {
        Self {
            predictions: Vec::with_capacity(rows),
            innovations: Vec::with_capacity(rows),
            innovation_covariances: Vec::with_capacity(rows),
            filtered_states: Vec::with_capacity(rows),
            filtered_covariances: Vec::with_capacity(rows),
            cost: 0.0,
            gradient: None,
        }
    }
}

fn invalid(name: &'static str, reason: String) -> EmbError {
    EmbError::InvalidInput { name, reason }
}

/// Check every input; the parameters with p̄ substituted (for the f64 Newton solves).
fn validate(problem: &EkfProblem, theta: &EkfParameters) -> Result<EmbParams> {
    check_finite("p_bar", &theta.p_bar)?;
    check_finite("p_nom", problem.p_nom)?;
    check_count(&problem.base, "p_bar", &theta.p_bar)?;
    check_count(&problem.base, "p_nom", problem.p_nom)?;
    check_finite("x0", &theta.x0)?;
    check_finite("torque", problem.torque)?;
    let q = theta.torque_noise_variance;
    if !(q.is_finite() && q > 0.0) {
        return Err(invalid("q", format!("torque-noise variance {q}; must be finite and > 0 N·m²")));
    }
    let r = theta.output_noise_variance;
    if !r.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(invalid("r", format!("output-noise variances {r:?}; both must be finite and > 0")));
    }
    let p0 = problem.initial_covariance;
    check_finite("p0", &[p0[0][0], p0[0][1], p0[1][0], p0[1][1]])?;
    let size = p0[0][0].abs().max(p0[1][1].abs()).max(p0[0][1].abs());
    if (p0[0][1] - p0[1][0]).abs() > 1e-12 * size {
        return Err(invalid("p0", format!("{p0:?} is not symmetric")));
    }
    if p0[0][0] < 0.0 || p0[1][1] < 0.0 || p0[0][1] * p0[1][0] > p0[0][0] * p0[1][1] * (1.0 + 1e-12) {
        return Err(invalid("p0", format!("{p0:?} is not positive semi-definite")));
    }
    let n = problem.torque.len();
    if problem.measurements.len() != n + 1 {
        return Err(invalid(
            "measurements",
            format!("{} rows for {n} torque samples; need n + 1 = {}", problem.measurements.len(), n + 1),
        ));
    }
    if let Some(k) = problem.measurements.iter().position(|y| !(y[0].is_finite() && y[1].is_finite())) {
        return Err(invalid("measurements", format!("row {k} is {:?} (all must be finite)", problem.measurements[k])));
    }
    let (ts, substeps) = (problem.sample_time, problem.substeps);
    if !(ts.is_finite() && ts > 0.0) {
        return Err(invalid("sample_time", format!("{ts} s; must be finite and > 0")));
    }
    if substeps == 0 || substeps > 10_000 {
        return Err(invalid("substeps", format!("{substeps}; allowed 1..=10000")));
    }
    problem.base.validate()?;
    let p = with_parameters(&problem.base, &theta.p_bar, problem.p_nom)?;
    // As in `simulate_with_sensitivities`: no full validation of a trial point, only the divisors.
    if p.omega_s.is_nan() || p.omega_s <= 0.0 {
        return Err(EmbError::InvalidParameter { name: "omega_s", value: p.omega_s, allowed: "> 0 rad/s".into() });
    }
    Ok(p)
}

/// The filter in `DualSVec64<G>` (G ≥ np + 5): the cost and ∂V/∂θ.
fn gradient_pass<const G: usize>(problem: &EkfProblem, physical: &EmbParams, parameters: &EkfParameters, out: &mut EkfRun) -> Result<(f64, Vec<f64>)> {
    let theta = parameters.to_theta();
    let np = parameters.p_bar.len();
    // θ_i + dθ_i; Q = exp(log Q) gets derivative Q with its value kept exactly as given.
    let seed = |i: usize, value: f64, slope: f64| DualSVec64::<G>::from(value) + DualSVec64::<G>::from_re(0.0).derivative(i) * slope;
    let p_bar: Vec<DualSVec64<G>> = (0..np).map(|i| seed(i, theta[i], 1.0)).collect();
    let x0 = [seed(np, theta[np], 1.0), seed(np + 1, theta[np + 1], 1.0)];
    let q = parameters.torque_noise_variance;
    let [r1, r2] = parameters.output_noise_variance;
    let (q, r) = (seed(np + 2, q, q), [seed(np + 3, r1, r1), seed(np + 4, r2, r2)]);
    let cost = if problem.base.friction.is_lugre() {
        filter::<_, 3>(problem, physical, &p_bar, x0, q, r, Some(out))?
    } else {
        filter::<_, 2>(problem, physical, &p_bar, x0, q, r, Some(out))?
    };
    let g = cost.eps.unwrap_generic(Const::<G>, U1);
    Ok((cost.re, (0..np + N_NOISE).map(|i| g[i]).collect()))
}

/// The filter in f64: the cost, and the trajectory into `record`.
fn cost_pass(problem: &EkfProblem, physical: &EmbParams, parameters: &EkfParameters, record: Option<&mut EkfRun>) -> Result<f64> {
    let (p_bar, x0, q, r) = (&parameters.p_bar, parameters.x0, parameters.torque_noise_variance, parameters.output_noise_variance);
    if problem.base.friction.is_lugre() {
        filter::<f64, 3>(problem, physical, p_bar, x0, q, r, record)
    } else {
        filter::<f64, 2>(problem, physical, p_bar, x0, q, r, record)
    }
}

/// Run the filter: the trajectory, the cost V and, with `gradient`, ∂V/∂θ (forward-mode AD in a
/// dual number just wide enough: 12 entries for the thesis' seven parameters).
pub fn run_ekf(problem: &EkfProblem, parameters: &EkfParameters, gradient: bool) -> Result<EkfRun> {
    let physical = validate(problem, parameters)?;
    let rows = crate::sim::resources::check_rows("measurements", problem.measurements.len() as u64, 8 * 24)?;
    let mut out = EkfRun::with_capacity(rows);
    if gradient {
        let width = parameters.p_bar.len() + N_NOISE;
        let (cost, g) = if width <= 12 {
            gradient_pass::<12>(problem, &physical, parameters, &mut out)?
        } else if width <= 24 {
            gradient_pass::<24>(problem, &physical, parameters, &mut out)?
        } else if width <= 40 {
            gradient_pass::<40>(problem, &physical, parameters, &mut out)?
        } else {
            gradient_pass::<{ MAX_IDENTIFIED + N_NOISE }>(problem, &physical, parameters, &mut out)?
        };
        out.cost = cost;
        out.gradient = Some(g);
    } else {
        out.cost = cost_pass(problem, &physical, parameters, Some(&mut out))?;
    }
    if !out.cost.is_finite() || out.gradient.as_ref().is_some_and(|g| g.iter().any(|v| !v.is_finite())) {
        return Err(EmbError::Integration { time: 0.0, reason: format!("the PEM cost or its gradient is not finite ({})", out.cost) });
    }
    Ok(out)
}

/// The cost V alone, in f64 and without recording the trajectory: for line searches.
pub fn ekf_cost(problem: &EkfProblem, parameters: &EkfParameters) -> Result<f64> {
    let physical = validate(problem, parameters)?;
    let cost = cost_pass(problem, &physical, parameters, None)?;
    if !cost.is_finite() {
        return Err(EmbError::Integration { time: 0.0, reason: format!("the PEM cost is not finite ({cost})") });
    }
    Ok(cost)
}
