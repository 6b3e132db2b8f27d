//! The extended Kalman filter of the prediction-error method (Procedure 4.2, (4.13)–(4.18)) on
//! the identification model of [`super::sensitivity`], with the exact gradient of the PEM cost.
//!
//! Model. x = [θ, ω]; x_{k+1} = fd(x_k, sat(u_k) + v_k; p̄) is the backward-Euler map of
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
//! forward-mode dual number (num-dual `DualSVec64<12>`) carrying ∂/∂θ for θ = [p̄ (7), x0 (2),
//! log Q, log r1, log r2]. The implicit steps are solved by Newton in f64, then ONE Newton
//! correction is taken in dual arithmetic, y_D = y − M⁻¹(y − x_D − h·f(y, θ_D)) with
//! M = I − h·∂f/∂x(y) in f64: at convergence this carries the exact derivative
//! M⁻¹(∂x/∂θ + h·∂f/∂θ) (implicit-function theorem). A and Γ are then formed in dual arithmetic
//! from ∂f/∂x at the dual state, so their own dependence on θ (second derivatives of f) is
//! exact too. In the f64 path the same correction is one more Newton step, so both paths give
//! the same cost to round-off.

use nalgebra::{Const, Matrix2, Vector2, U1};
use num_dual::{DualNum, DualSVec64};

use super::sensitivity::{implicit_step, with_parameters, N_PARAMS, OUTPUT_SCALE};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;

/// Length of the gradient: p̄ (7), x0 (2), log Q, log r1, log r2.
pub const N_GRADIENT: usize = N_PARAMS + 5;

/// The forward-mode dual number that carries ∂/∂θ.
pub type Dual = DualSVec64<N_GRADIENT>;

/// The scalars the filter runs on: f64 (cost only) or [`Dual`] (cost and gradient).
pub trait Scalar: DualNum<f64> + Copy + nalgebra::Scalar {}
impl<T> Scalar for T where T: DualNum<f64> + Copy + nalgebra::Scalar {}

/// The identified parameters in physical units, as scalars `T`, and the fixed J, N, eps.
#[derive(Debug, Clone, Copy)]
struct Model<T> {
    k1: T,
    k2: T,
    tc: T,
    ts0: T,
    tv: T,
    mu_s: T,
    omega_s: T,
    inertia: f64,
    gear: f64,
    eps: f64,
}

impl<T: Scalar> Model<T> {
    fn new(base: &EmbParams, p_bar: &[T; N_PARAMS], p_nom: &[f64; N_PARAMS]) -> Self {
        let v = |i: usize| p_bar[i] * p_nom[i]; // (4.8)
        Self {
            k1: v(0),
            k2: v(1),
            tc: v(2),
            ts0: v(3),
            tv: v(4),
            mu_s: v(5),
            omega_s: v(6),
            inertia: base.j,
            gear: base.n,
            eps: base.eps,
        }
    }

    fn real(&self) -> Model<f64> {
        Model {
            k1: self.k1.re(),
            k2: self.k2.re(),
            tc: self.tc.re(),
            ts0: self.ts0.re(),
            tv: self.tv.re(),
            mu_s: self.mu_s.re(),
            omega_s: self.omega_s.re(),
            inertia: self.inertia,
            gear: self.gear,
            eps: self.eps,
        }
    }

    /// Fcl(θ) = k1·θ³ + k2·θ² for θ > 0, 0 in the air gap (3.8).
    fn clamp_force(&self, theta: T) -> T {
        if theta.re() <= 0.0 {
            T::zero()
        } else {
            theta * theta * (self.k1 * theta + self.k2)
        }
    }

    /// dFcl/dθ.
    fn clamp_force_slope(&self, theta: T) -> T {
        if theta.re() <= 0.0 {
            T::zero()
        } else {
            theta * (self.k1 * theta * 3.0 + self.k2 * 2.0)
        }
    }

    /// f(x, Tm) = [ω, (Tm − N·Fcl − T̄f)/J] (3.22) with the smooth friction (3.11)–(3.12); the
    /// operations in the order of `plant::reduced::reduced_rhs`.
    fn rhs(&self, x: &Vector2<T>, torque: f64) -> Vector2<T> {
        let (theta, omega) = (x[0], x[1]);
        let force = self.clamp_force(theta);
        let static_friction = self.ts0 + self.mu_s * force;
        let r = omega / self.omega_s;
        let level = self.tc + (static_friction - self.tc) / (r * r + 1.0);
        let friction = self.tv * omega + level * tanh(omega * self.eps);
        Vector2::new(omega, (-(force * self.gear) - friction + torque) / self.inertia)
    }

    /// ∂f/∂x (Appendix B), as `plant::friction::friction_partials` with d = tanh(eps·ω).
    fn jacobian(&self, x: &Vector2<T>) -> Matrix2<T> {
        let (theta, omega) = (x[0], x[1]);
        let force = self.clamp_force(theta);
        let slope = self.clamp_force_slope(theta);
        let static_friction = self.ts0 + self.mu_s * force;
        let direction = tanh(omega * self.eps);
        let r = omega / self.omega_s;
        let inv = (r * r + 1.0).recip();
        let level = self.tc + (static_friction - self.tc) * inv;
        let dlevel_dtheta = self.mu_s * slope * inv;
        let dlevel_domega = -(static_friction - self.tc) * r * 2.0 / self.omega_s * inv * inv;
        let dfriction_dtheta = dlevel_dtheta * direction;
        let dfriction_domega = self.tv + dlevel_domega * direction + level * (-(direction * direction) + 1.0) * self.eps;
        Matrix2::new(
            T::zero(),
            T::one(),
            -(slope * self.gear + dfriction_dtheta) / self.inertia,
            -dfriction_domega / self.inertia,
        )
    }
}

/// tanh by the first-order chain rule around the real part: num-dual's sinh/cosh quotient
/// overflows to NaN for |x| > 710 (eps·ω reaches 3000), and this keeps the real part equal to
/// f64::tanh, as the f64 path and `plant::friction` compute it.
fn tanh<T: Scalar>(x: T) -> T {
    let value = x.re().tanh();
    T::from(value) + (x - T::from(x.re())) * (1.0 - value * value)
}

/// Closed-form inverse of a 2×2 matrix; None when singular or not finite.
fn inverse<T: Scalar>(m: &Matrix2<T>) -> Option<Matrix2<T>> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(det.re().is_finite() && det.re() != 0.0) {
        return None;
    }
    let inv = det.recip();
    Some(Matrix2::new(m[(1, 1)] * inv, -m[(0, 1)] * inv, -m[(1, 0)] * inv, m[(0, 0)] * inv))
}

fn symmetrise<T: Scalar>(m: &Matrix2<T>) -> Matrix2<T> {
    let off = (m[(0, 1)] + m[(1, 0)]) * 0.5;
    Matrix2::new(m[(0, 0)], off, off, m[(1, 1)])
}

fn real_matrix<T: Scalar>(m: &Matrix2<T>) -> [[f64; 2]; 2] {
    [[m[(0, 0)].re(), m[(0, 1)].re()], [m[(1, 0)].re(), m[(1, 1)].re()]]
}

/// What the filter is run on: the data and the settings that are not estimated.
#[derive(Debug, Clone, Copy)]
pub struct EkfProblem<'a> {
    /// J, N, eps, Tm_max and the parameters not identified.
    pub base: EmbParams,
    /// The normalisation p_nom of p̄ (4.8).
    pub p_nom: [f64; N_PARAMS],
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfParameters {
    /// Normalised parameters p̄ = [k1, k2, TC, Ts0, Tv, mu_s, omega_s] / p_nom.
    pub p_bar: [f64; N_PARAMS],
    /// Prior state at sample 0 [rad, rad/s].
    pub x0: [f64; 2],
    /// Q: variance of the torque noise v_k [N·m²], > 0.
    pub torque_noise_variance: f64,
    /// R = diag(r1, r2): variances of the scaled output noise, > 0.
    pub output_noise_variance: [f64; 2],
}

impl EkfParameters {
    /// θ = [p̄, x0, log Q, log r1, log r2], the coordinates of [`EkfRun::gradient`].
    pub fn to_theta(&self) -> [f64; N_GRADIENT] {
        let mut theta = [0.0; N_GRADIENT];
        theta[..N_PARAMS].copy_from_slice(&self.p_bar);
        theta[N_PARAMS..N_PARAMS + 2].copy_from_slice(&self.x0);
        theta[N_PARAMS + 2] = self.torque_noise_variance.ln();
        theta[N_PARAMS + 3] = self.output_noise_variance[0].ln();
        theta[N_PARAMS + 4] = self.output_noise_variance[1].ln();
        theta
    }

    /// The inverse of [`EkfParameters::to_theta`].
    pub fn from_theta(theta: &[f64; N_GRADIENT]) -> Self {
        Self {
            p_bar: std::array::from_fn(|i| theta[i]),
            x0: [theta[N_PARAMS], theta[N_PARAMS + 1]],
            torque_noise_variance: theta[N_PARAMS + 2].exp(),
            output_noise_variance: [theta[N_PARAMS + 3].exp(), theta[N_PARAMS + 4].exp()],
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
    /// ∂V/∂θ, θ = [p̄ (7), x0 (2), log Q, log r1, log r2], when asked for.
    pub gradient: Option<[f64; N_GRADIENT]>,
}

impl EkfRun {
    fn with_capacity(rows: usize) -> Self {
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
    check_finite("p_nom", &problem.p_nom)?;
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
    let p = with_parameters(&problem.base, &theta.p_bar, &problem.p_nom);
    // As in `simulate_with_sensitivities`: no full validation of a trial point, only the divisors.
    if p.omega_s.is_nan() || p.omega_s <= 0.0 {
        return Err(EmbError::InvalidParameter { name: "omega_s", value: p.omega_s, allowed: "> 0 rad/s".into() });
    }
    Ok(p)
}

/// The filter, generic over the scalar; records the trajectory when `record` is given.
#[allow(clippy::too_many_arguments)]
fn filter<T: Scalar>(
    problem: &EkfProblem,
    physical: &EmbParams,
    p_bar: &[T; N_PARAMS],
    x0: [T; 2],
    q: T,
    r: [T; 2],
    mut record: Option<&mut EkfRun>,
) -> Result<T> {
    let model = Model::new(&problem.base, p_bar, &problem.p_nom);
    let model_re = model.real();
    let h = problem.sample_time / problem.substeps as f64;
    let h_t = T::from(h);
    let noise_input = Vector2::new(T::zero(), T::from(h / model.inertia)); // h·∂f/∂u
    let p0 = problem.initial_covariance;
    let identity = Matrix2::<T>::identity();
    let output_noise = Matrix2::new(r[0], T::zero(), T::zero(), r[1]);
    let mut x = Vector2::new(x0[0], x0[1]);
    let mut p = Matrix2::new(T::from(p0[0][0]), T::from(p0[0][1]), T::from(p0[1][0]), T::from(p0[1][1]));
    let mut cost = T::zero();
    let n = problem.torque.len();
    for k in 0..=n {
        let time = k as f64 * problem.sample_time;
        // Update with y_k (4.14)–(4.16).
        let predicted = Vector2::new(model.clamp_force(x[0]) * OUTPUT_SCALE[0], x[1] * OUTPUT_SCALE[1]);
        let c = Matrix2::new(model.clamp_force_slope(x[0]) * OUTPUT_SCALE[0], T::zero(), T::zero(), T::from(OUTPUT_SCALE[1]));
        let y = problem.measurements[k];
        let innovation = Vector2::new(T::from(y[0]), T::from(y[1])) - predicted;
        let s = symmetrise(&(c * p * c.transpose() + output_noise)); // (4.15)
        let det = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
        if !(det.re() > 0.0 && s[(0, 0)].re() > 0.0 && det.re().is_finite()) {
            return Err(EmbError::Integration { time, reason: format!("innovation covariance {:?} is not positive definite", real_matrix(&s)) });
        }
        let inv_det = det.recip();
        let s_inv = Matrix2::new(s[(1, 1)] * inv_det, -s[(0, 1)] * inv_det, -s[(1, 0)] * inv_det, s[(0, 0)] * inv_det);
        let weighted = s_inv * innovation;
        cost += (innovation[0] * weighted[0] + innovation[1] * weighted[1] + det.ln()) * 0.5; // (4.18)
        let gain = p * c.transpose() * s_inv; // (4.14)
        x += gain * innovation; // (4.16)
        let reduce = identity - gain * c;
        p = symmetrise(&(reduce * p * reduce.transpose() + gain * output_noise * gain.transpose())); // Joseph form
        if let Some(out) = record.as_deref_mut() {
            out.predictions.push([predicted[0].re(), predicted[1].re()]);
            out.innovations.push([innovation[0].re(), innovation[1].re()]);
            out.innovation_covariances.push(real_matrix(&s));
            out.filtered_states.push([x[0].re(), x[1].re()]);
            out.filtered_covariances.push(real_matrix(&p));
        }
        if k == n {
            break;
        }
        // Predict with u_k (4.13): the substepped backward-Euler map, A = ∂fd/∂x, Γ = ∂fd/∂u.
        let torque = problem.torque[k].clamp(-physical.tm_max, physical.tm_max);
        let mut transition = identity;
        let mut noise_gain = Vector2::<T>::zeros();
        for _ in 0..problem.substeps {
            let x_re = Vector2::new(x[0].re(), x[1].re());
            let y = implicit_step(physical, &x_re, torque, h).map_err(|e| match e {
                EmbError::Integration { reason, .. } => EmbError::Integration { time, reason },
                other => other,
            })?;
            let newton = inverse(&(Matrix2::identity() - model_re.jacobian(&y) * h))
                .ok_or_else(|| EmbError::Integration { time, reason: "singular Newton matrix".into() })?;
            // One Newton correction in T: exact ∂y/∂θ at convergence (implicit-function theorem).
            let y_t = Vector2::new(T::from(y[0]), T::from(y[1]));
            let residual = y_t - x - model.rhs(&y_t, torque) * h_t;
            let correction = Vector2::new(
                residual[0] * newton[(0, 0)] + residual[1] * newton[(0, 1)],
                residual[0] * newton[(1, 0)] + residual[1] * newton[(1, 1)],
            );
            x = y_t - correction;
            let step = inverse(&(identity - model.jacobian(&x) * h_t))
                .ok_or_else(|| EmbError::Integration { time, reason: "singular step Jacobian".into() })?;
            transition = step * transition;
            noise_gain = step * (noise_gain + noise_input);
        }
        p = symmetrise(&(transition * p * transition.transpose() + noise_gain * noise_gain.transpose() * q));
    }
    Ok(cost)
}

/// Run the filter: the trajectory, the cost V and, with `gradient`, ∂V/∂θ (forward-mode AD).
pub fn run_ekf(problem: &EkfProblem, parameters: &EkfParameters, gradient: bool) -> Result<EkfRun> {
    let physical = validate(problem, parameters)?;
    let rows = crate::sim::resources::check_rows("measurements", problem.measurements.len() as u64, 8 * 24)?;
    let mut out = EkfRun::with_capacity(rows);
    if gradient {
        let theta = parameters.to_theta();
        // θ_i + dθ_i; Q = exp(log Q) gets derivative Q with its value kept exactly as given.
        let seed = |i: usize, value: f64, slope: f64| Dual::from(value) + Dual::from_re(0.0).derivative(i) * slope;
        let p_bar: [Dual; N_PARAMS] = std::array::from_fn(|i| seed(i, theta[i], 1.0));
        let x0 = [seed(N_PARAMS, theta[N_PARAMS], 1.0), seed(N_PARAMS + 1, theta[N_PARAMS + 1], 1.0)];
        let q = parameters.torque_noise_variance;
        let [r1, r2] = parameters.output_noise_variance;
        let cost = filter(
            problem,
            &physical,
            &p_bar,
            x0,
            seed(N_PARAMS + 2, q, q),
            [seed(N_PARAMS + 3, r1, r1), seed(N_PARAMS + 4, r2, r2)],
            Some(&mut out),
        )?;
        out.cost = cost.re;
        let g = cost.eps.unwrap_generic(Const::<N_GRADIENT>, U1);
        out.gradient = Some(std::array::from_fn(|i| g[i]));
    } else {
        out.cost = filter(
            problem,
            &physical,
            &parameters.p_bar,
            parameters.x0,
            parameters.torque_noise_variance,
            parameters.output_noise_variance,
            Some(&mut out),
        )?;
    }
    if !out.cost.is_finite() || out.gradient.is_some_and(|g| g.iter().any(|v| !v.is_finite())) {
        return Err(EmbError::Integration { time: 0.0, reason: format!("the PEM cost or its gradient is not finite ({})", out.cost) });
    }
    Ok(out)
}

/// The cost V alone, in f64 and without recording the trajectory: for line searches.
pub fn ekf_cost(problem: &EkfProblem, parameters: &EkfParameters) -> Result<f64> {
    let physical = validate(problem, parameters)?;
    let cost = filter(
        problem,
        &physical,
        &parameters.p_bar,
        parameters.x0,
        parameters.torque_noise_variance,
        parameters.output_noise_variance,
        None,
    )?;
    if !cost.is_finite() {
        return Err(EmbError::Integration { time: 0.0, reason: format!("the PEM cost is not finite ({cost})") });
    }
    Ok(cost)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::sensitivity::{identified, simulate_with_sensitivities};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// Torque-noise std [N·m] and output-noise std [N, rad/s] of the synthetic data (SPEC §6).
    const TORQUE_NOISE: f64 = 0.014;
    const OUTPUT_NOISE: [f64; 2] = [20.0, 1.0];

    struct Data {
        base: EmbParams,
        p_nom: [f64; N_PARAMS],
        truth: [f64; N_PARAMS],
        torque: Vec<f64>,
        measurements: Vec<[f64; 2]>,
    }

    /// 300 samples of the identification model at Table 4.3 driven by the torque of the
    /// sensitivity tests plus torque noise (the filter sees the noise-free torque), with output
    /// noise added.
    fn data(seed: u64) -> Data {
        let mut base = EmbParams::nominal();
        base.eps = 10.0;
        let p_nom = identified(&EmbParams::nominal());
        let optimised = identified(&EmbParams::optimised());
        let truth: [f64; N_PARAMS] = std::array::from_fn(|i| optimised[i] / p_nom[i]);
        let torque: Vec<f64> =
            (0..300).map(|k| if k < 60 { 2.9 } else if k < 100 { -2.0 } else if k < 200 { 0.8 } else { -2.9 }).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let noisy: Vec<f64> = torque.iter().map(|u| u + TORQUE_NOISE * normal()).collect();
        let run = simulate_with_sensitivities(&base, &truth, &p_nom, [0.0, 0.0], &noisy, 1e-3, 4).unwrap();
        let measurements = run
            .outputs
            .iter()
            .map(|y| std::array::from_fn(|o| y[o] + OUTPUT_NOISE[o] * OUTPUT_SCALE[o] * normal()))
            .collect();
        Data { base, p_nom, truth, torque, measurements }
    }

    fn problem(d: &Data, p0: [[f64; 2]; 2]) -> EkfProblem<'_> {
        EkfProblem {
            base: d.base,
            p_nom: d.p_nom,
            torque: &d.torque,
            measurements: &d.measurements,
            initial_covariance: p0,
            sample_time: 1e-3,
            substeps: 4,
        }
    }

    fn true_parameters(d: &Data) -> EkfParameters {
        EkfParameters {
            p_bar: d.truth,
            x0: [0.0, 0.0],
            torque_noise_variance: TORQUE_NOISE * TORQUE_NOISE,
            output_noise_variance: std::array::from_fn(|o| (OUTPUT_NOISE[o] * OUTPUT_SCALE[o]).powi(2)),
        }
    }

    /// Difference steps per entry of θ: p̄ on a unit scale (the cost is most curved in k1, k2:
    /// at 3e-5 their O(step⁴) truncation is still 2e-6), θ0 [rad] and ω0 [rad/s], whose small
    /// entries need the larger steps to rise above the round-off, the log-variances.
    const STEPS: [f64; N_GRADIENT] = [3e-6, 3e-6, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-4, 1e-3, 1e-4, 1e-4, 1e-4];

    /// Fourth-order central differences of the f64 cost along each entry of θ.
    fn cost_differences(problem: &EkfProblem, theta: &[f64; N_GRADIENT]) -> [f64; N_GRADIENT] {
        std::array::from_fn(|i| {
            let at = |s: f64| {
                let mut t = *theta;
                t[i] += s * STEPS[i];
                ekf_cost(problem, &EkfParameters::from_theta(&t)).unwrap()
            };
            (8.0 * (at(1.0) - at(-1.0)) - (at(2.0) - at(-2.0))) / (12.0 * STEPS[i])
        })
    }

    /// A random θ around the truth and a random P0.
    fn random_case(d: &Data, rng: &mut ChaCha8Rng) -> (EkfParameters, [[f64; 2]; 2]) {
        use rand::Rng;
        let mut theta = true_parameters(d);
        for v in theta.p_bar.iter_mut() {
            *v *= rng.random_range(0.9..1.1);
        }
        theta.x0 = [rng.random_range(-0.5..0.5), rng.random_range(-5.0..5.0)];
        theta.torque_noise_variance *= rng.random_range(-2.0_f64..2.0).exp();
        for v in theta.output_noise_variance.iter_mut() {
            *v *= rng.random_range(-1.0_f64..1.0).exp();
        }
        let (a, b) = (rng.random_range(0.0..1e-2), rng.random_range(0.0..1.0));
        let c = rng.random_range(-0.9..0.9) * (a * b).sqrt();
        (theta, [[a, c], [c, b]])
    }

    /// Whether each state the filter visits (filtered states and every substep after them) is in
    /// contact (θ > 0). The model is only C¹ at θ = 0 (Fcl'' jumps from 0 to 2·k2), so the cost
    /// is not smooth across a stencil that moves one of these states over the contact point.
    fn contact_pattern(problem: &EkfProblem, parameters: &EkfParameters) -> Vec<bool> {
        let run = run_ekf(problem, parameters, false).unwrap();
        let p = with_parameters(&problem.base, &parameters.p_bar, &problem.p_nom);
        let h = problem.sample_time / problem.substeps as f64;
        let mut pattern = Vec::new();
        for (k, x) in run.filtered_states.iter().enumerate() {
            let mut y = Vector2::new(x[0], x[1]);
            pattern.push(y[0] > 0.0);
            if let Some(&u) = problem.torque.get(k) {
                for _ in 0..problem.substeps {
                    y = implicit_step(&p, &y, u.clamp(-p.tm_max, p.tm_max), h).unwrap();
                    pattern.push(y[0] > 0.0);
                }
            }
        }
        pattern
    }

    /// The dual gradient against fourth-order central differences of the f64 cost, for 32 random
    /// θ (p̄ within ±10 % of the truth, x0 off the true start, Q within e^±2, R within e^±1, random
    /// P0) over 300 samples. Gate per entry: 1e-6·|g_i| + 1e-9·max|g|. The differences are
    /// accurate to ≈ 1e-8 relative on the large entries (truncation O(step⁴) is below round-off at
    /// these steps); the absolute floor is their round-off, (cost noise ≈ 1e-13·|V| from the Newton
    /// tolerance)/step, which swamps entries a million times smaller than the largest (∂V/∂ω0
    /// is often 1e-6 of ∂V/∂k2). An entry whose stencil moves a visited state across the contact
    /// point (see [`contact_pattern`]) is skipped: there the differences have an O(step) error;
    /// fewer than 5 % of the entries may be skipped.
    #[test]
    fn gradient_matches_central_differences_of_the_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut checked, mut skipped) = (0, 0);
        for seed in 0..4 {
            let d = data(seed);
            for case in 0..8 {
                let (theta, p0) = random_case(&d, &mut rng);
                let pr = problem(&d, p0);
                let run = run_ekf(&pr, &theta, true).unwrap();
                let g = run.gradient.unwrap();
                let fd = cost_differences(&pr, &theta.to_theta());
                let largest = g.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                for i in 0..N_GRADIENT {
                    let shifted = |s: f64| {
                        let mut t = theta.to_theta();
                        t[i] += s * STEPS[i];
                        contact_pattern(&pr, &EkfParameters::from_theta(&t))
                    };
                    if shifted(2.0) != shifted(-2.0) {
                        skipped += 1;
                        continue;
                    }
                    checked += 1;
                    let gate = 1e-6 * g[i].abs() + 1e-9 * largest;
                    assert!((fd[i] - g[i]).abs() <= gate, "seed {seed} case {case} entry {i}: dual {} vs differences {} (gate {gate})", g[i], fd[i]);
                }
            }
        }
        assert!(skipped * 20 < checked + skipped, "{skipped} of {} entries straddle the contact point", checked + skipped);
    }

    /// The f64 path (cost only) and the dual path run the same arithmetic on the real part.
    #[test]
    fn f64_and_dual_paths_give_the_same_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let d = data(3);
        for _ in 0..8 {
            let (theta, p0) = random_case(&d, &mut rng);
            let pr = problem(&d, p0);
            let dual = run_ekf(&pr, &theta, true).unwrap();
            let plain = run_ekf(&pr, &theta, false).unwrap();
            let cost = ekf_cost(&pr, &theta).unwrap();
            assert_eq!(plain.cost, cost);
            assert!(plain.gradient.is_none());
            // Sum of the magnitudes of the terms: the scale of the cost's round-off.
            let scale: f64 = plain.innovations.iter().zip(&plain.innovation_covariances).map(|(e, s)| {
                let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
                0.5 * ((e[0] * e[0] * s[1][1] - 2.0 * e[0] * e[1] * s[0][1] + e[1] * e[1] * s[0][0]) / det + det.ln().abs())
            }).sum();
            assert!((dual.cost - cost).abs() <= 1e-13 * scale, "{} vs {cost} (scale {scale})", dual.cost);
            for (a, b) in dual.filtered_states.iter().zip(&plain.filtered_states) {
                for o in 0..2 {
                    assert!((a[o] - b[o]).abs() <= 1e-12 * (1.0 + b[o].abs()), "{a:?} vs {b:?}");
                }
            }
        }
    }

    /// With Q → 0 and P0 = 0 the Kalman gain vanishes: the predictions are the open-loop outputs
    /// of `simulate_with_sensitivities` (the same discrete map), whatever the measurements.
    #[test]
    fn without_process_noise_the_predictions_are_the_open_loop_model() {
        let d = data(4);
        let pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
        let mut theta = true_parameters(&d);
        theta.p_bar[2] *= 1.2; // not the truth: the innovations are large
        theta.x0 = [-0.2, 3.0];
        theta.torque_noise_variance = 1e-30;
        let open = simulate_with_sensitivities(&d.base, &theta.p_bar, &d.p_nom, theta.x0, &d.torque, 1e-3, 4).unwrap();
        for gradient in [false, true] {
            let run = run_ekf(&pr, &theta, gradient).unwrap();
            assert_eq!(run.predictions.len(), open.outputs.len());
            for (k, (a, b)) in run.predictions.iter().zip(&open.outputs).enumerate() {
                for o in 0..2 {
                    assert!((a[o] - b[o]).abs() <= 1e-12, "sample {k} output {o}: {} vs {}", a[o], b[o]);
                }
            }
        }
    }

    /// Joseph form: the filtered covariances stay symmetric positive semi-definite and the
    /// innovation covariances positive definite, even from a large P0 and a tiny R.
    #[test]
    fn covariances_stay_symmetric_positive() {
        let d = data(5);
        let pr = problem(&d, [[4.0, 1.0], [1.0, 100.0]]);
        let mut theta = true_parameters(&d);
        theta.output_noise_variance = [1e-14, 1e-14];
        theta.torque_noise_variance = 1e-2;
        let run = run_ekf(&pr, &theta, true).unwrap();
        for (p, s) in run.filtered_covariances.iter().zip(&run.innovation_covariances) {
            assert_eq!(p[0][1], p[1][0]);
            assert_eq!(s[0][1], s[1][0]);
            assert!(p[0][0] >= 0.0 && p[1][1] >= 0.0 && p[0][1] * p[0][1] <= p[0][0] * p[1][1] * (1.0 + 1e-9), "{p:?}");
            assert!(s[0][0] > 0.0 && s[0][0] * s[1][1] > s[0][1] * s[0][1], "{s:?}");
        }
    }

    #[test]
    fn bad_inputs_are_errors_naming_the_input() {
        let d = data(6);
        let good = true_parameters(&d);
        let pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
        let name_of = |r: Result<EkfRun>| match r {
            Err(EmbError::InvalidInput { name, .. }) | Err(EmbError::InvalidParameter { name, .. }) => name,
            other => panic!("expected an input error, got {other:?}"),
        };
        let with = |f: &dyn Fn(&mut EkfParameters)| {
            let mut t = good;
            f(&mut t);
            name_of(run_ekf(&pr, &t, true))
        };
        assert_eq!(with(&|t| t.torque_noise_variance = 0.0), "q");
        assert_eq!(with(&|t| t.torque_noise_variance = f64::NAN), "q");
        assert_eq!(with(&|t| t.output_noise_variance[1] = -1.0), "r");
        assert_eq!(with(&|t| t.output_noise_variance[0] = f64::INFINITY), "r");
        assert_eq!(with(&|t| t.p_bar[3] = f64::NAN), "p_bar");
        assert_eq!(with(&|t| t.x0[1] = f64::INFINITY), "x0");
        assert_eq!(with(&|t| t.p_bar[6] = -1.0), "omega_s");
        let run_with = |p0: [[f64; 2]; 2], measurements: &[[f64; 2]], torque: &[f64], substeps: usize| {
            let problem = EkfProblem {
                base: d.base,
                p_nom: d.p_nom,
                torque,
                measurements,
                initial_covariance: p0,
                sample_time: 1e-3,
                substeps,
            };
            name_of(run_ekf(&problem, &good, false))
        };
        let zero = [[0.0, 0.0], [0.0, 0.0]];
        assert_eq!(run_with([[1.0, 0.5], [0.4, 1.0]], &d.measurements, &d.torque, 4), "p0");
        assert_eq!(run_with([[1.0, 2.0], [2.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
        assert_eq!(run_with([[-1.0, 0.0], [0.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
        assert_eq!(run_with([[f64::NAN, 0.0], [0.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
        assert_eq!(run_with(zero, &d.measurements[1..], &d.torque, 4), "measurements");
        let mut bad = d.measurements.clone();
        bad[17][1] = f64::NAN;
        assert_eq!(run_with(zero, &bad, &d.torque, 4), "measurements");
        let mut torque = d.torque.clone();
        torque[3] = f64::INFINITY;
        assert_eq!(run_with(zero, &d.measurements, &torque, 4), "torque");
        assert_eq!(run_with(zero, &d.measurements, &d.torque, 0), "substeps");
        let mut problem = pr;
        problem.sample_time = -1e-3;
        assert_eq!(name_of(run_ekf(&problem, &good, false)), "sample_time");
        assert!(matches!(ekf_cost(&problem, &good), Err(EmbError::InvalidInput { name: "sample_time", .. })));
    }

    #[test]
    fn theta_round_trips() {
        let d = data(0);
        let t = true_parameters(&d);
        let back = EkfParameters::from_theta(&t.to_theta());
        for (a, b) in back.to_theta().iter().zip(t.to_theta()) {
            assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0));
        }
    }

    /// The generic model functions are the plant's in f64.
    #[test]
    fn generic_model_matches_the_plant_functions() {
        use crate::plant::reduced::reduced_rhs;
        let d = data(0);
        let p = with_parameters(&d.base, &d.truth, &d.p_nom);
        let model = Model::new(&d.base, &d.truth, &d.p_nom);
        for (theta, omega) in [(-1.0, 3.0), (0.3, -40.0), (12.0, 0.01), (25.0, 250.0), (30.0, -1e-4)] {
            let x = Vector2::new(theta, omega);
            let a = model.rhs(&x, 1.3);
            let b = reduced_rhs(&p, &x, 1.3);
            assert!((a - b).abs().max() <= 1e-12 * b.abs().max(), "{a} vs {b}");
            let t = (p.eps * omega).tanh();
            let (dtheta, domega) = crate::plant::friction::friction_partials(&p, theta, omega, t, p.eps * (1.0 - t * t));
            let jac = model.jacobian(&x);
            let slope = crate::plant::stiffness::clamp_force_slope(&p, theta);
            let expected = -(p.n * slope + dtheta) / p.j;
            assert!((jac[(1, 0)] - expected).abs() <= 1e-12 * expected.abs().max(1.0));
            assert!((jac[(1, 1)] + domega / p.j).abs() <= 1e-12 * (domega / p.j).abs());
        }
    }

}
