//! The identification model (Ch. 4): the control-oriented model (3.22)–(3.23) discretised at the
//! sample time, its outputs h̄ (4.9) and their forward sensitivities (4.11) with respect to the
//! normalised parameters p̄ = p / p_nom (4.8) and the initial state.
//!
//! Discretisation: backward Euler with `substeps` steps per sample. It is L-stable, so the steep
//! smooth-friction slope eps·Ts/J near ω = 0 cannot make it blow up, whatever eps (docs/modelling/readings.md#slope-of-the-smooth-friction: forward
//! Euler at 1 ms is stable only for eps < 0.35 at 30 kN). The sensitivities are those of this
//! discrete map, exactly: each implicit step x⁺ = x + h·f(x⁺) gives
//! (I − h·∂f/∂x(x⁺))·∂x⁺/∂θ = ∂x/∂θ + h·∂f/∂θ(x⁺).
//!
//! Any model structure ([`super::model`]): the parameters p̄ are those of the calliper's stiffness
//! and friction; with LuGre the state carries the bristle deflection z (from 0 at rest), which
//! is not measured. The derivatives of f are the identification model's in dual numbers, except
//! for the thesis' structure, which keeps its closed-form partials (`closed_form.rs`, checked
//! against the dual ones) so that the default model's designs and estimates stay bit for bit.

use std::sync::Arc;

use nalgebra::{Matrix2, Matrix3, Matrix3x2, SMatrix, Vector2, Vector3};
use num_dual::Dual64;

use super::model::{check_count, with_parameters, IdentModel};
use crate::plant::stiffness::{clamp_force, clamp_force_slope};
use closed_form::THESIS_PARAMS;
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::lugre::LuGre;
use crate::plant::integrate::{BackwardEuler, Integrator};
use crate::plant::reduced::{LuGreReducedRhs, ReducedRhs};

/// Output scaling h̄ = diag(1/10000, 1/100)·[Fcl, ω] (4.9).
pub const OUTPUT_SCALE: [f64; 2] = [1e-4, 1e-2];

/// Trajectory of the outputs and their sensitivities, sample by sample (row-major).
#[derive(Debug, Clone, Default)]
pub struct SensitivityRun {
    /// The number of identified parameters, np.
    pub parameters: usize,
    /// h̄ at each sample: n × 2.
    pub outputs: Vec<[f64; 2]>,
    /// ∂h̄/∂p̄ at each sample: n × 2 × np, flattened.
    pub output_parameter: Vec<f64>,
    /// ∂h̄/∂x0 at each sample: n × 2 × 2.
    pub output_initial: Vec<[[f64; 2]; 2]>,
}

impl SensitivityRun {
    /// ∂h̄_o/∂p̄_i at sample k.
    pub fn parameter_sensitivity(&self, k: usize, o: usize, i: usize) -> f64 {
        self.output_parameter[(k * 2 + o) * self.parameters + i]
    }
}

/// One backward-Euler step of the control-oriented model with the torque held, solved to
/// round-off so the sensitivities are consistent ([`BackwardEuler`]); errors report t = 0.
pub(crate) fn implicit_step(p: &EmbParams, x: &Vector2<f64>, torque: f64, h: f64) -> Result<Vector2<f64>> {
    BackwardEuler.step(&ReducedRhs { p, torque }, 0.0, x, h)
}

/// The same step on x = [θ, ω, z]: LuGre's three states, or the thesis' two with z = 0.
pub(crate) fn model_step(p: &EmbParams, lugre: &Option<LuGre>, x: &Vector3<f64>, torque: f64, h: f64) -> Result<Vector3<f64>> {
    match lugre {
        Some(lugre) => BackwardEuler.step(&LuGreReducedRhs { p, lugre, torque }, 0.0, x, h),
        None => implicit_step(p, &Vector2::new(x[0], x[1]), torque, h).map(|y| Vector3::new(y[0], y[1], 0.0)),
    }
}

/// Where the derivatives of f come from, with the sensitivities they propagate.
#[derive(Debug, Clone)]
enum Derivatives {
    /// The thesis' structure: the closed-form partials, two states.
    ClosedForm { s_p: SMatrix<f64, 2, THESIS_PARAMS>, s_x: Matrix2<f64> },
    /// Any structure: the identification model in dual numbers, one copy whose parameters are
    /// seeded with ∂p_i/∂p̄_i = p_nom_i per identified parameter and an unseeded one for the
    /// state columns (shared between clones); three states.
    Dual { models: Arc<[IdentModel<Dual64>]>, s_p: Vec<Vector3<f64>>, s_x: Matrix3x2<f64> },
}

/// The state of the discrete map and its sensitivities between samples: advanced one sample at
/// a time, and cheap to clone, so a caller can branch from any sample (the experiment design's
/// finite differences resume from the hold they perturb).
#[derive(Debug, Clone)]
pub struct SensitivityStepper {
    p: EmbParams,
    lugre: Option<LuGre>,
    p_nom: Vec<f64>,
    h: f64,
    substeps: usize,
    x: Vector3<f64>,
    derivatives: Derivatives,
}

/// h̄ and ∂h̄/∂x0 at one sample (∂h̄/∂p̄ is written into the caller's buffer).
pub type SampleOutputs = ([f64; 2], Matrix2<f64>);

/// The dual models of [`Derivatives::Dual`].
fn seeded_models(base: &EmbParams, p_bar: &[f64], p_nom: &[f64]) -> Result<Vec<IdentModel<Dual64>>> {
    let n = p_bar.len();
    (0..=n)
        .map(|seed| {
            let values: Vec<Dual64> =
                (0..n).map(|i| Dual64::new(p_bar[i] * p_nom[i], if seed == i + 1 { p_nom[i] } else { 0.0 })).collect();
            IdentModel::new(base, &values)
        })
        .collect()
}

impl SensitivityStepper {
    /// Validate the inputs and start from `x0` (at rest in the bristles) with parameters p̄·p_nom.
    pub fn new(base: &EmbParams, p_bar: &[f64], p_nom: &[f64], x0: [f64; 2], sample_time: f64, substeps: usize) -> Result<Self> {
        let closed_form = base.stiffness.cubic_coefficients().is_some() && !base.friction.is_lugre();
        Self::with_derivatives(base, p_bar, p_nom, x0, sample_time, substeps, !closed_form)
    }

    fn with_derivatives(
        base: &EmbParams,
        p_bar: &[f64],
        p_nom: &[f64],
        x0: [f64; 2],
        sample_time: f64,
        substeps: usize,
        dual: bool,
    ) -> Result<Self> {
        check_finite("p_bar", p_bar)?;
        check_finite("p_nom", p_nom)?;
        check_finite("x0", &x0)?;
        if !(sample_time.is_finite() && sample_time > 0.0) || substeps == 0 {
            return Err(EmbError::InvalidInput {
                name: "sample_time",
                reason: format!("{sample_time} s with {substeps} substeps; need > 0 and ≥ 1"),
            });
        }
        // No full validation: an estimator's trial point may bend the stiffness curve over before
        // 30 kN, which is harmless where the experiment never goes; only the divisors must be sane.
        base.validate()?;
        check_count(base, "p_bar", p_bar)?;
        let p = with_parameters(base, p_bar, p_nom)?;
        if !(p.omega_s > 0.0 && p.j > 0.0) {
            return Err(EmbError::InvalidParameter { name: "omega_s", value: p.omega_s, allowed: "> 0 rad/s".into() });
        }
        let derivatives = if dual {
            let s_x = Matrix3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
            Derivatives::Dual { models: seeded_models(base, p_bar, p_nom)?.into(), s_p: vec![Vector3::zeros(); p_bar.len()], s_x }
        } else {
            Derivatives::ClosedForm { s_p: SMatrix::zeros(), s_x: Matrix2::identity() }
        };
        Ok(Self {
            lugre: LuGre::of(&p),
            p,
            p_nom: p_nom.to_vec(),
            h: sample_time / substeps as f64,
            substeps,
            x: Vector3::new(x0[0], x0[1], 0.0),
            derivatives,
        })
    }

    /// The number of identified parameters.
    pub fn parameters(&self) -> usize {
        self.p_nom.len()
    }

    /// The model's parameters p̄·p_nom.
    pub fn params(&self) -> &EmbParams {
        &self.p
    }

    /// The state [θ, ω, z] (z = 0 with the thesis' friction).
    pub fn state(&self) -> Vector3<f64> {
        self.x
    }

    /// Advance one sample with the torque `u` (limited to ±Tm_max) held.
    pub fn step(&mut self, u: f64) -> Result<()> {
        let u = u.clamp(-self.p.tm_max, self.p.tm_max);
        for _ in 0..self.substeps {
            self.advance(u, self.h, 0)?;
        }
        Ok(())
    }

    /// One implicit step of `h`, or, where its Newton iteration fails (LuGre's bristles at a
    /// speed reversal far from the last state), two of h/2, down to h/64: the map and its
    /// sensitivities stay those of the steps actually taken.
    fn advance(&mut self, u: f64, h: f64, depth: u32) -> Result<()> {
        match model_step(&self.p, &self.lugre, &self.x, u, h) {
            Ok(y) => {
                self.propagate(&y, u, h)?;
                self.x = y;
                Ok(())
            }
            Err(EmbError::Integration { .. }) if depth < 6 => {
                self.advance(u, 0.5 * h, depth + 1)?;
                self.advance(u, 0.5 * h, depth + 1)
            }
            Err(other) => Err(other),
        }
    }

    /// The sensitivities after the implicit step of `h` from the current state to `y`.
    fn propagate(&mut self, y: &Vector3<f64>, u: f64, h: f64) -> Result<()> {
        let singular = || EmbError::Integration { time: 0.0, reason: "singular sensitivity matrix".into() };
        match &mut self.derivatives {
            Derivatives::ClosedForm { s_p, s_x } => {
                let scale_p = SMatrix::<f64, THESIS_PARAMS, THESIS_PARAMS>::from_diagonal(
                    &SMatrix::<f64, THESIS_PARAMS, 1>::from_column_slice(&self.p_nom),
                );
                let (jx, jp) = closed_form::partials(&self.p, &Vector2::new(y[0], y[1]));
                let lhs = (Matrix2::identity() - jx * h).try_inverse().ok_or_else(singular)?;
                *s_p = lhs * (*s_p + jp * scale_p * h);
                *s_x = lhs * *s_x;
            }
            Derivatives::Dual { models, s_p, s_x } => {
                let at = |j: usize| Vector3::from_fn(|i, _| Dual64::new(y[i], if i == j { 1.0 } else { 0.0 }));
                let mut dx = Matrix3::zeros(); // ∂f/∂x; z does not enter the thesis' friction
                for j in 0..if self.lugre.is_some() { 3 } else { 2 } {
                    dx.set_column(j, &models[0].rhs(&at(j), u).map(|v| v.eps));
                }
                let lhs = (Matrix3::identity() - dx * h).try_inverse().ok_or_else(singular)?;
                let y_dual = at(3);
                for (i, s) in s_p.iter_mut().enumerate() {
                    let dp = models[i + 1].rhs(&y_dual, u).map(|v| v.eps); // ∂f/∂p̄_i
                    *s = lhs * (*s + dp * h);
                }
                *s_x = lhs * *s_x;
            }
        }
        Ok(())
    }

    /// The outputs and ∂h̄/∂x0 at the current sample; ∂h̄/∂p̄ into `d_params` (2 × np, row-major).
    pub fn outputs(&self, d_params: &mut [f64]) -> SampleOutputs {
        let (p, x) = (&self.p, &self.x);
        let n = self.p_nom.len();
        let h = [clamp_force(p, x[0]) * OUTPUT_SCALE[0], x[1] * OUTPUT_SCALE[1]];
        match &self.derivatives {
            Derivatives::ClosedForm { s_p, s_x } => {
                let slope = clamp_force_slope(p, x[0]);
                let hx = Matrix2::new(slope * OUTPUT_SCALE[0], 0.0, 0.0, OUTPUT_SCALE[1]); // ∂h̄/∂x
                let dp = hx * s_p + closed_form::output_partials(x[0], &self.p_nom, OUTPUT_SCALE[0]);
                for o in 0..2 {
                    for i in 0..n {
                        d_params[o * n + i] = dp[(o, i)];
                    }
                }
                (h, hx * s_x)
            }
            Derivatives::Dual { models, s_p, s_x } => {
                let theta = Dual64::from(x[0]);
                let slope = clamp_force_slope(p, x[0]) * OUTPUT_SCALE[0];
                for (i, s) in s_p.iter().enumerate() {
                    let direct = models[i + 1].clamp_force(theta).eps; // ∂Fcl/∂p̄_i at fixed θ
                    d_params[i] = slope * s[0] + direct * OUTPUT_SCALE[0];
                    d_params[n + i] = s[1] * OUTPUT_SCALE[1];
                }
                let dx = Matrix2::new(slope * s_x[(0, 0)], slope * s_x[(0, 1)], s_x[(1, 0)] * OUTPUT_SCALE[1], s_x[(1, 1)] * OUTPUT_SCALE[1]);
                (h, dx)
            }
        }
    }
}

/// Simulate the identification model for `torque` (held `sample_time` each, |Tm| ≤ Tm_max) with
/// parameters p̄·p_nom from `x0`, returning outputs and sensitivities at every sample (the first
/// row is at x0).
pub fn simulate_with_sensitivities(
    base: &EmbParams,
    p_bar: &[f64],
    p_nom: &[f64],
    x0: [f64; 2],
    torque: &[f64],
    sample_time: f64,
    substeps: usize,
) -> Result<SensitivityRun> {
    check_finite("torque", torque)?;
    let mut stepper = SensitivityStepper::new(base, p_bar, p_nom, x0, sample_time, substeps)?;
    let np = stepper.parameters();
    let n = crate::sim::resources::check_rows("torque", torque.len() as u64 + 1, 8 * (2 + 2 * np as u64 + 4))? - 1;
    let mut out = SensitivityRun {
        parameters: np,
        outputs: Vec::with_capacity(n + 1),
        output_parameter: vec![0.0; (n + 1) * 2 * np],
        output_initial: Vec::with_capacity(n + 1),
    };
    let record = |k: usize, stepper: &SensitivityStepper, out: &mut SensitivityRun| {
        let (h, dx) = stepper.outputs(&mut out.output_parameter[k * 2 * np..(k + 1) * 2 * np]);
        out.outputs.push(h);
        out.output_initial.push([[dx[(0, 0)], dx[(0, 1)]], [dx[(1, 0)], dx[(1, 1)]]]);
    };
    record(0, &stepper, &mut out);
    for (k, &u) in torque.iter().enumerate() {
        stepper.step(u)?;
        record(k + 1, &stepper, &mut out);
    }
    Ok(out)
}

mod closed_form;
#[cfg(test)]
mod tests;
