//! The criterion of optimal experiment design (Problem 4.1) and its gradient in the hold levels.
//!
//! The Fisher information M = Σ_k (∂h̄/∂p̄)_kᵀ R⁻¹ (∂h̄/∂p̄)_k (4.11) is summed sample by sample
//! in a fixed order and its log-determinant taken from a fixed-size Cholesky factor, so the
//! criterion is the same to the last bit on every CPU: no BLAS kernel or SIMD dispatch is
//! involved. The gradient is by central differences that resume from the perturbed hold (the
//! samples before it are shared), each difference being exactly what [`DesignProblem::evaluate`]
//! gives at the shifted levels.

use nalgebra::{Cholesky, DMatrix};

use super::sensitivity::{SensitivityStepper, OUTPUT_SCALE};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;

type Information = DMatrix<f64>;

/// The design criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// −log det M.
    D,
    /// trace M⁻¹.
    A,
}

/// Weight of the quadratic exterior penalty on the relative violations of the force and speed
/// limits, summed over the samples (so the cost stays continuously differentiable where the
/// peak moves from one sample to another): a 1 % violation at one sample costs 1, about what
/// the criterion changes near an optimum.
pub const PENALTY: f64 = 1e4;
/// Cost of a design whose M is singular or whose simulation fails.
pub const INFEASIBLE_COST: f64 = 1e12;

/// Problem 4.1 for piecewise-constant torque: `hold` samples per level, from rest at contact, on
/// the model with parameters p̄·p_nom (the other fields from `base`; any model structure).
#[derive(Debug, Clone)]
pub struct DesignProblem {
    pub base: EmbParams,
    pub p_bar: Vec<f64>,
    pub p_nom: Vec<f64>,
    pub hold: usize,
    pub sample_time: f64,
    pub substeps: usize,
    /// Output noise standard deviations [N, rad/s].
    pub output_noise_std: [f64; 2],
    pub criterion: Criterion,
    pub force_limit: f64,
    pub speed_limit: f64,
}

/// One evaluated design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignPoint {
    /// The criterion plus the constraint penalty (what is minimised).
    pub cost: f64,
    /// −log det M (D) or trace M⁻¹ (A); +∞ if M is not positive definite.
    pub value: f64,
    /// log det M; −∞ if M is not positive definite.
    pub log_det: f64,
    /// Largest clamp force [N].
    pub peak_force: f64,
    /// Largest |ω| [rad/s].
    pub peak_speed: f64,
}

impl DesignPoint {
    const FAILED: Self = Self {
        cost: INFEASIBLE_COST,
        value: f64::INFINITY,
        log_det: f64::NEG_INFINITY,
        peak_force: f64::INFINITY,
        peak_speed: f64::INFINITY,
    };
}

/// The accumulated quantities at a hold boundary: where a perturbed run resumes.
#[derive(Debug, Clone)]
struct Partial {
    stepper: SensitivityStepper,
    information: Information,
    peak_force: f64,
    peak_speed: f64,
    penalty: f64,
    rows: Vec<f64>, // the current sample's ∂h̄/∂p̄, 2 × np
}

impl DesignProblem {
    /// Check the problem's settings (the model parameters are checked by the first simulation).
    pub fn validate(&self) -> Result<()> {
        check_finite("p_nom", &self.p_nom)?;
        check_finite("output_noise_std", &self.output_noise_std)?;
        if self.hold == 0 {
            return Err(EmbError::InvalidInput { name: "hold", reason: "0 samples; need ≥ 1".into() });
        }
        if self.output_noise_std.iter().any(|s| *s <= 0.0) {
            return Err(EmbError::InvalidInput { name: "output_noise_std", reason: "need two positive values [N, rad/s]".into() });
        }
        for (name, value) in [("force_limit", self.force_limit), ("speed_limit", self.speed_limit)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(EmbError::InvalidParameter { name, value, allowed: "> 0".into() });
            }
        }
        Ok(())
    }

    fn start(&self) -> Result<Partial> {
        let stepper = SensitivityStepper::new(&self.base, &self.p_bar, &self.p_nom, [0.0, 0.0], self.sample_time, self.substeps)?;
        let np = stepper.parameters();
        let mut partial = Partial {
            stepper,
            information: Information::zeros(np, np),
            peak_force: 0.0,
            peak_speed: 0.0,
            penalty: 0.0,
            rows: vec![0.0; 2 * np],
        };
        self.record(&mut partial);
        Ok(partial)
    }

    /// Add the current sample to M, the peaks and the penalty: for each output in turn, the outer
    /// product of its weighted sensitivity row, entry by entry (a fixed order of summation).
    fn record(&self, partial: &mut Partial) {
        let (h, _) = partial.stepper.outputs(&mut partial.rows);
        let np = partial.information.nrows();
        for o in 0..2 {
            let w = OUTPUT_SCALE[o] * self.output_noise_std[o];
            let row = &mut partial.rows[o * np..(o + 1) * np];
            row.iter_mut().for_each(|v| *v /= w);
            for i in 0..np {
                for j in 0..np {
                    partial.information[(i, j)] += row[i] * row[j];
                }
            }
        }
        let (force, speed) = (h[0] / OUTPUT_SCALE[0], (h[1] / OUTPUT_SCALE[1]).abs());
        let excess = |value: f64, limit: f64| (value / limit - 1.0).max(0.0).powi(2);
        partial.penalty += PENALTY * (excess(force, self.force_limit) + excess(speed, self.speed_limit));
        partial.peak_force = partial.peak_force.max(force);
        partial.peak_speed = partial.peak_speed.max(speed);
    }

    /// Continue `partial` over the holds `levels` (each `hold` samples), optionally keeping the
    /// state at the start of every hold.
    fn run(&self, partial: &mut Partial, levels: &[f64], mut boundaries: Option<&mut Vec<Partial>>) -> Result<()> {
        for &level in levels {
            if let Some(b) = boundaries.as_deref_mut() {
                b.push(partial.clone());
            }
            for _ in 0..self.hold {
                partial.stepper.step(level)?;
                self.record(partial);
            }
        }
        Ok(())
    }

    fn finish(&self, partial: &Partial) -> DesignPoint {
        let Some(factor) = Cholesky::new(partial.information.clone()) else {
            return DesignPoint { peak_force: partial.peak_force, peak_speed: partial.peak_speed, ..DesignPoint::FAILED };
        };
        let l = factor.l_dirty();
        let log_det = 2.0 * (0..l.nrows()).map(|i| l[(i, i)].ln()).sum::<f64>();
        let value = match self.criterion {
            Criterion::D => -log_det,
            Criterion::A => factor.inverse().trace(),
        };
        if !value.is_finite() {
            return DesignPoint { peak_force: partial.peak_force, peak_speed: partial.peak_speed, ..DesignPoint::FAILED };
        }
        DesignPoint { cost: value + partial.penalty, value, log_det, peak_force: partial.peak_force, peak_speed: partial.peak_speed }
    }

    /// The design with these hold levels [N·m] (limited to ±Tm_max). A simulation that fails
    /// (e.g. driven past the peak of a softening stiffness curve) gives the infeasible point.
    pub fn evaluate(&self, levels: &[f64]) -> Result<DesignPoint> {
        check_finite("levels", levels)?;
        self.validate()?;
        let mut partial = self.start()?;
        Ok(match self.run(&mut partial, levels, None) {
            Ok(()) => self.finish(&partial),
            Err(EmbError::Integration { .. }) => DesignPoint::FAILED,
            Err(other) => return Err(other),
        })
    }

    /// The design and the gradient of its cost in the levels: central differences with the step
    /// `relative_step`·max(1, |level|), one-sided inwards at ±Tm_max. Zero gradient where the
    /// design itself is infeasible.
    pub fn evaluate_with_gradient(&self, levels: &[f64], relative_step: f64) -> Result<(DesignPoint, Vec<f64>)> {
        check_finite("levels", levels)?;
        self.validate()?;
        if !(relative_step.is_finite() && relative_step > 0.0) {
            return Err(EmbError::InvalidParameter { name: "relative_step", value: relative_step, allowed: "> 0".into() });
        }
        let limit = self.base.tm_max;
        let levels: Vec<f64> = levels.iter().map(|u| u.clamp(-limit, limit)).collect();
        let mut boundaries = Vec::with_capacity(levels.len());
        let mut partial = self.start()?;
        let point = match self.run(&mut partial, &levels, Some(&mut boundaries)) {
            Ok(()) => self.finish(&partial),
            Err(EmbError::Integration { .. }) => DesignPoint::FAILED,
            Err(other) => return Err(other),
        };
        let mut gradient = vec![0.0; levels.len()];
        if point.cost >= INFEASIBLE_COST {
            return Ok((point, gradient));
        }
        let mut shifted = levels.clone();
        let cost_at = |j: usize, level: f64, shifted: &mut Vec<f64>| -> Result<f64> {
            shifted[j] = level;
            let mut branch = boundaries[j].clone();
            let result = self.run(&mut branch, &shifted[j..], None);
            shifted[j] = levels[j];
            match result {
                Ok(()) => Ok(self.finish(&branch).cost),
                Err(EmbError::Integration { .. }) => Ok(INFEASIBLE_COST),
                Err(other) => Err(other),
            }
        };
        for (j, &u) in levels.iter().enumerate() {
            let d = relative_step * u.abs().max(1.0);
            gradient[j] = if u + d > limit {
                (point.cost - cost_at(j, u - d, &mut shifted)?) / d
            } else if u - d < -limit {
                (cost_at(j, u + d, &mut shifted)? - point.cost) / d
            } else {
                (cost_at(j, u + d, &mut shifted)? - cost_at(j, u - d, &mut shifted)?) / (2.0 * d)
            };
        }
        Ok((point, gradient))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::model::identified;
    use crate::ident::sensitivity::simulate_with_sensitivities;
    use nalgebra::RowDVector;

    fn problem(criterion: Criterion) -> DesignProblem {
        let mut base = EmbParams::nominal();
        base.eps = 10.0;
        DesignProblem {
            base,
            p_bar: vec![0.9, 1.0, 1.1, 1.0, 1.2, 0.95, 1.0],
            p_nom: identified(&EmbParams::nominal()),
            hold: 20,
            sample_time: 1e-3,
            substeps: 4,
            output_noise_std: [20.0, 1.0],
            criterion,
            force_limit: 30e3,
            speed_limit: 300.0,
        }
    }

    const LEVELS: [f64; 6] = [3.0, 0.4, -1.2, 2.5, -3.0, 1.0];

    /// M from the recorded sensitivities, summed naively.
    fn reference_information(p: &DesignProblem, levels: &[f64]) -> Information {
        let torque: Vec<f64> = levels.iter().flat_map(|u| std::iter::repeat_n(*u, p.hold)).collect();
        let run = simulate_with_sensitivities(&p.base, &p.p_bar, &p.p_nom, [0.0, 0.0], &torque, p.sample_time, p.substeps).unwrap();
        let np = run.parameters;
        let mut m = Information::zeros(np, np);
        for k in 0..run.outputs.len() {
            for o in 0..2 {
                let r = RowDVector::from_fn(np, |_, i| run.parameter_sensitivity(k, o, i)) / (OUTPUT_SCALE[o] * p.output_noise_std[o]);
                m += r.transpose() * r;
            }
        }
        m
    }

    #[test]
    fn criteria_match_the_information_of_the_simulated_run() {
        let m = reference_information(&problem(Criterion::D), &LEVELS);
        let d = problem(Criterion::D).evaluate(&LEVELS).unwrap();
        let log_det = m.determinant().ln();
        assert!((d.log_det - log_det).abs() <= 1e-9 * log_det.abs(), "{} vs {log_det}", d.log_det);
        assert_eq!(d.value, -d.log_det);
        let a = problem(Criterion::A).evaluate(&LEVELS).unwrap();
        let trace = m.try_inverse().unwrap().trace();
        assert!((a.value - trace).abs() <= 1e-9 * trace, "{} vs {trace}", a.value);
        assert_eq!(a.log_det, d.log_det);
        assert!(d.peak_force > 1e3 && d.peak_speed > 10.0);
    }

    #[test]
    fn gradient_matches_differences_of_whole_evaluations() {
        let p = problem(Criterion::D);
        let (point, gradient) = p.evaluate_with_gradient(&LEVELS, 1e-5).unwrap();
        assert_eq!(point, p.evaluate(&LEVELS).unwrap());
        for j in 0..LEVELS.len() {
            let at = |u: f64| {
                let mut shifted = LEVELS;
                shifted[j] = u;
                p.evaluate(&shifted).unwrap().cost
            };
            let d = 1e-5 * LEVELS[j].abs().max(1.0);
            let u = LEVELS[j];
            let expected = if u + d > 3.0 {
                (point.cost - at(u - d)) / d
            } else if u - d < -3.0 {
                (at(u + d) - point.cost) / d
            } else {
                (at(u + d) - at(u - d)) / (2.0 * d)
            };
            assert_eq!(gradient[j], expected, "level {j}"); // resumed runs are bit-identical
        }
        // and the differences approximate the derivative
        let fine = p.evaluate_with_gradient(&LEVELS, 1e-6).unwrap().1;
        for (g, f) in gradient.iter().zip(&fine) {
            assert!((g - f).abs() <= 1e-4 * (1.0 + f.abs()), "{g} vs {f}");
        }
    }

    #[test]
    fn singular_and_failed_designs_cost_the_infeasible_constant() {
        let p = problem(Criterion::D);
        let away = p.evaluate(&[-3.0, -3.0]).unwrap(); // leaves contact: no force information
        assert_eq!(away.cost, INFEASIBLE_COST);
        assert_eq!(away.value, f64::INFINITY);
        let (_, gradient) = p.evaluate_with_gradient(&[-3.0, -3.0], 1e-5).unwrap();
        assert_eq!(gradient, vec![0.0, 0.0]);
        assert!(p.evaluate(&[f64::NAN]).is_err());
        assert!(DesignProblem { hold: 0, ..p.clone() }.evaluate(&[1.0]).is_err());
        assert!(DesignProblem { output_noise_std: [0.0, 1.0], ..p }.evaluate(&[1.0]).is_err());
    }
}
