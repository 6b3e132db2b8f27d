//! The identification model (Ch. 4): the control-oriented model (3.22)–(3.23) discretised at the
//! sample time, its outputs h̄ (4.9) and their forward sensitivities (4.11) with respect to the
//! normalised parameters p̄ = p / p_nom (4.8) and the initial state.
//!
//! Discretisation: backward Euler with `substeps` steps per sample. It is L-stable, so the steep
//! smooth-friction slope eps·Ts/J near ω = 0 cannot make it blow up, whatever eps (SPEC §6: forward
//! Euler at 1 ms is stable only for eps < 0.35 at 30 kN). The sensitivities are those of this
//! discrete map, exactly: each implicit step x⁺ = x + h·f(x⁺) gives
//! (I − h·∂f/∂x(x⁺))·∂x⁺/∂θ = ∂x/∂θ + h·∂f/∂θ(x⁺).

use nalgebra::{Matrix2, SMatrix, Vector2};

use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::friction_partials;
use crate::plant::integrate::{BackwardEuler, Integrator};
use crate::plant::reduced::ReducedRhs;
use crate::plant::stiffness::{clamp_force, clamp_force_slope, Stiffness};

/// Number of identified parameters: [k1, k2, TC, Ts0, Tv, mu_s, omega_s].
pub const N_PARAMS: usize = 7;
/// Output scaling h̄ = diag(1/10000, 1/100)·[Fcl, ω] (4.9).
pub const OUTPUT_SCALE: [f64; 2] = [1e-4, 1e-2];

/// The identified parameters of `p` in the order of [`N_PARAMS`]; the stiffness must be the
/// cubic (3.8), whose k1, k2 are the first two.
pub fn identified(p: &EmbParams) -> Result<[f64; N_PARAMS]> {
    let (k1, k2) = p.cubic_stiffness("the identification model (4.8)")?;
    Ok([k1, k2, p.tc, p.ts0, p.tv, p.mu_s, p.omega_s])
}

/// `base` with the identified parameters set to `p_bar · p_nom`.
pub fn with_parameters(base: &EmbParams, p_bar: &[f64; N_PARAMS], p_nom: &[f64; N_PARAMS]) -> EmbParams {
    let v: [f64; N_PARAMS] = std::array::from_fn(|i| p_bar[i] * p_nom[i]);
    let stiffness = Stiffness::Cubic { k1: v[0], k2: v[1] };
    EmbParams { stiffness, tc: v[2], ts0: v[3], tv: v[4], mu_s: v[5], omega_s: v[6], ..*base }
}

/// Trajectory of the outputs and their sensitivities, sample by sample (row-major).
#[derive(Debug, Clone, Default)]
pub struct SensitivityRun {
    /// h̄ at each sample: n × 2.
    pub outputs: Vec<[f64; 2]>,
    /// ∂h̄/∂p̄ at each sample: n × 2 × 7.
    pub output_parameter: Vec<[[f64; N_PARAMS]; 2]>,
    /// ∂h̄/∂x0 at each sample: n × 2 × 2.
    pub output_initial: Vec<[[f64; 2]; 2]>,
}

/// ∂f/∂x and ∂f/∂p (in physical p) of f = [ω, (Tm − N·Fcl − T̄f)/J] at x.
fn partials(p: &EmbParams, x: &Vector2<f64>) -> (Matrix2<f64>, SMatrix<f64, 2, N_PARAMS>) {
    let (theta, omega) = (x[0], x[1]);
    let t = (p.eps * omega).tanh();
    let (df_dtheta, df_domega) = friction_partials(p, theta, omega, t, p.eps * (1.0 - t * t));
    let jx = Matrix2::new(0.0, 1.0, -(p.n * clamp_force_slope(p, theta) + df_dtheta) / p.j, -df_domega / p.j);
    let r = omega / p.omega_s;
    let inv = 1.0 / (1.0 + r * r);
    let ts = p.ts0 + p.mu_s * clamp_force(p, theta);
    let (cube, square) = if theta > 0.0 { (theta.powi(3), theta * theta) } else { (0.0, 0.0) };
    // ∂T̄f/∂p: through Fcl (k1, k2) in the load and in Ts, the Stribeck level, Tv·ω.
    let dtf = [
        p.mu_s * cube * inv * t,
        p.mu_s * square * inv * t,
        (1.0 - inv) * t,
        inv * t,
        omega,
        clamp_force(p, theta) * inv * t,
        (ts - p.tc) * 2.0 * r * r / p.omega_s * inv * inv * t,
    ];
    let dload = [p.n * cube, p.n * square, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut jp = SMatrix::<f64, 2, N_PARAMS>::zeros();
    for i in 0..N_PARAMS {
        jp[(1, i)] = -(dload[i] + dtf[i]) / p.j;
    }
    (jx, jp)
}

/// One backward-Euler step of the control-oriented model with the torque held, solved to
/// round-off so the sensitivities are consistent ([`BackwardEuler`]); errors report t = 0.
pub(crate) fn implicit_step(p: &EmbParams, x: &Vector2<f64>, torque: f64, h: f64) -> Result<Vector2<f64>> {
    BackwardEuler.step(&ReducedRhs { p, torque }, 0.0, x, h)
}

/// The state of the discrete map and its sensitivities between samples: advanced one sample at
/// a time, and cheap to copy, so a caller can branch from any sample (the experiment design's
/// finite differences resume from the hold they perturb).
#[derive(Debug, Clone, Copy)]
pub struct SensitivityStepper {
    p: EmbParams,
    p_nom: [f64; N_PARAMS],
    h: f64,
    substeps: usize,
    x: Vector2<f64>,
    s_p: SMatrix<f64, 2, N_PARAMS>, // ∂x/∂p̄ (4.11)
    s_x: Matrix2<f64>,              // ∂x/∂x0
}

/// h̄, ∂h̄/∂p̄ and ∂h̄/∂x0 at one sample.
pub type SampleOutputs = ([f64; 2], SMatrix<f64, 2, N_PARAMS>, Matrix2<f64>);

impl SensitivityStepper {
    /// Validate the inputs and start from `x0` with parameters p̄·p_nom.
    pub fn new(
        base: &EmbParams,
        p_bar: &[f64; N_PARAMS],
        p_nom: &[f64; N_PARAMS],
        x0: [f64; 2],
        sample_time: f64,
        substeps: usize,
    ) -> Result<Self> {
        check_finite("p_bar", p_bar)?;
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
        base.cubic_stiffness("the identification model (4.8)")?;
        base.thesis_friction("the identification model (4.8)")?;
        let p = with_parameters(base, p_bar, p_nom);
        if !(p.omega_s > 0.0 && p.j > 0.0) {
            return Err(EmbError::InvalidParameter { name: "omega_s", value: p.omega_s, allowed: "> 0 rad/s".into() });
        }
        Ok(Self {
            p,
            p_nom: *p_nom,
            h: sample_time / substeps as f64,
            substeps,
            x: Vector2::new(x0[0], x0[1]),
            s_p: SMatrix::zeros(),
            s_x: Matrix2::identity(),
        })
    }

    /// The model's parameters p̄·p_nom.
    pub fn params(&self) -> &EmbParams {
        &self.p
    }

    /// The state [θ, ω].
    pub fn state(&self) -> Vector2<f64> {
        self.x
    }

    /// Advance one sample with the torque `u` (limited to ±Tm_max) held.
    pub fn step(&mut self, u: f64) -> Result<()> {
        let u = u.clamp(-self.p.tm_max, self.p.tm_max);
        let scale_p = SMatrix::<f64, N_PARAMS, N_PARAMS>::from_diagonal(&SMatrix::<f64, N_PARAMS, 1>::from_column_slice(&self.p_nom));
        for _ in 0..self.substeps {
            let y = implicit_step(&self.p, &self.x, u, self.h)?;
            let (jx, jp) = partials(&self.p, &y);
            let lhs = (Matrix2::identity() - jx * self.h)
                .try_inverse()
                .ok_or_else(|| EmbError::Integration { time: 0.0, reason: "singular sensitivity matrix".into() })?;
            self.s_p = lhs * (self.s_p + jp * scale_p * self.h);
            self.s_x = lhs * self.s_x;
            self.x = y;
        }
        Ok(())
    }

    /// The outputs and their sensitivities at the current sample.
    pub fn outputs(&self) -> SampleOutputs {
        let (p, x) = (&self.p, &self.x);
        let slope = clamp_force_slope(p, x[0]);
        let hx = Matrix2::new(slope * OUTPUT_SCALE[0], 0.0, 0.0, OUTPUT_SCALE[1]); // ∂h̄/∂x
        let (cube, square) = if x[0] > 0.0 { (x[0].powi(3), x[0] * x[0]) } else { (0.0, 0.0) };
        let mut hp = SMatrix::<f64, 2, N_PARAMS>::zeros(); // ∂h̄/∂p̄
        hp[(0, 0)] = cube * self.p_nom[0] * OUTPUT_SCALE[0];
        hp[(0, 1)] = square * self.p_nom[1] * OUTPUT_SCALE[0];
        ([clamp_force(p, x[0]) * OUTPUT_SCALE[0], x[1] * OUTPUT_SCALE[1]], hx * self.s_p + hp, hx * self.s_x)
    }
}

/// Simulate the identification model for `torque` (held `sample_time` each, |Tm| ≤ Tm_max) with
/// parameters p̄·p_nom from `x0`, returning outputs and sensitivities at every sample (the first
/// row is at x0).
pub fn simulate_with_sensitivities(
    base: &EmbParams,
    p_bar: &[f64; N_PARAMS],
    p_nom: &[f64; N_PARAMS],
    x0: [f64; 2],
    torque: &[f64],
    sample_time: f64,
    substeps: usize,
) -> Result<SensitivityRun> {
    check_finite("torque", torque)?;
    let mut stepper = SensitivityStepper::new(base, p_bar, p_nom, x0, sample_time, substeps)?;
    let n = crate::sim::resources::check_rows("torque", torque.len() as u64 + 1, 8 * (2 + 2 * N_PARAMS as u64 + 4))? - 1;
    let mut out = SensitivityRun {
        outputs: Vec::with_capacity(n + 1),
        output_parameter: Vec::with_capacity(n + 1),
        output_initial: Vec::with_capacity(n + 1),
    };
    let mut record = |stepper: &SensitivityStepper| {
        let (h, dp, dx) = stepper.outputs();
        out.outputs.push(h);
        out.output_parameter.push([std::array::from_fn(|i| dp[(0, i)]), std::array::from_fn(|i| dp[(1, i)])]);
        out.output_initial.push([[dx[(0, 0)], dx[(0, 1)]], [dx[(1, 0)], dx[(1, 1)]]]);
    };
    record(&stepper);
    for &u in torque {
        stepper.step(u)?;
        record(&stepper);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (EmbParams, [f64; N_PARAMS], Vec<f64>) {
        let mut base = EmbParams::nominal();
        base.eps = 10.0;
        let p_nom = identified(&EmbParams::nominal()).unwrap();
        let torque: Vec<f64> = (0..300).map(|k| if k < 60 { 3.0 } else if k < 100 { -2.0 } else if k < 200 { 0.8 } else { -3.0 }).collect();
        (base, p_nom, torque)
    }

    /// Largest |FD − analytic| over outputs and samples (fourth-order central differences:
    /// truncation O(d⁴), round-off ≈ 1e-15/d).
    fn worst_difference(
        run: &SensitivityRun,
        shifted: impl Fn(f64) -> SensitivityRun,
        d: f64,
        analytic: impl Fn(&SensitivityRun, usize, usize) -> f64,
    ) -> f64 {
        let (a, b, a2, b2) = (shifted(d), shifted(-d), shifted(2.0 * d), shifted(-2.0 * d));
        let mut worst = 0.0_f64;
        for k in 0..run.outputs.len() {
            for o in 0..2 {
                let near = a.outputs[k][o] - b.outputs[k][o];
                let far = a2.outputs[k][o] - b2.outputs[k][o];
                let fd = (8.0 * near - far) / (12.0 * d);
                worst = worst.max((fd - analytic(run, k, o)).abs());
            }
        }
        worst
    }

    /// The largest entry of the whole sensitivity matrix (parameters and initial state): the
    /// scale the 1e-6 relative gate refers to.
    fn jacobian_scale(run: &SensitivityRun, state_scale: [f64; 2]) -> f64 {
        let mut size = 0.0_f64;
        for k in 0..run.outputs.len() {
            for o in 0..2 {
                size = run.output_parameter[k][o].iter().fold(size, |m, v| m.max(v.abs()));
                for j in 0..2 {
                    size = size.max((run.output_initial[k][o][j] * state_scale[j]).abs());
                }
            }
        }
        size
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// One sample of the discrete map from random states, parameters and torques.
        #[test]
        fn one_sample_sensitivities_match_central_differences(
            theta in -2.0..35.0_f64, omega in -300.0..300.0_f64, torque in -3.0..3.0_f64,
            scale in proptest::array::uniform7(0.8..1.25_f64),
        ) {
            // Fcl is only C¹ at contact (θ = 0): there differences have an O(step) error.
            proptest::prop_assume!(theta.abs() > 0.05);
            let (base, p_nom, _) = setup();
            let mut p_bar = scale;
            p_bar[1] = p_bar[1].max(p_bar[0]); // keeps the stiffness curve increasing to 30 kN
            let x0 = [theta, omega];
            let run = simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, &[torque], 1e-3, 4).unwrap();
            let state_scale = [1.0 + x0[0].abs(), 1.0 + x0[1].abs()];
            let gate = 1e-6 * jacobian_scale(&run, state_scale);
            for i in 0..N_PARAMS {
                let shifted = |d: f64| {
                    let mut q = p_bar;
                    q[i] += d;
                    simulate_with_sensitivities(&base, &q, &p_nom, x0, &[torque], 1e-3, 4).unwrap()
                };
                let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.output_parameter[k][o][i]);
                proptest::prop_assert!(worst <= gate, "parameter {} at {:?}: {} > {}", i, x0, worst, gate);
            }
            for j in 0..2 {
                let shifted = |d: f64| {
                    let mut x = x0;
                    x[j] += d * state_scale[j];
                    simulate_with_sensitivities(&base, &p_bar, &p_nom, x, &[torque], 1e-3, 4).unwrap()
                };
                let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.output_initial[k][o][j] * state_scale[j]);
                proptest::prop_assert!(worst <= gate, "state {} at {:?}: {} > {}", j, x0, worst, gate);
            }
        }
    }

    #[test]
    fn trajectory_sensitivities_match_central_differences() {
        // Over 300 samples the differences' round-off floor (Newton to 1e-15 per substep, summed
        // and divided by the step) approaches 1e-6 of the Jacobian, so the gate here is 1e-5.
        let (base, p_nom, torque) = setup();
        let p_bar = [0.85, 0.93, 1.6, 0.92, 2.3, 1.1, 0.42];
        let x0 = [0.5, 5.0];
        let run = simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, &torque, 1e-3, 4).unwrap();
        let gate = 1e-5 * jacobian_scale(&run, [1.0, 1.0]);
        for i in 0..N_PARAMS {
            let shifted = |d: f64| {
                let mut q = p_bar;
                q[i] += d;
                simulate_with_sensitivities(&base, &q, &p_nom, x0, &torque, 1e-3, 4).unwrap()
            };
            let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.output_parameter[k][o][i]);
            assert!(worst <= gate, "parameter {i}: {worst} > {gate}");
        }
    }
}
