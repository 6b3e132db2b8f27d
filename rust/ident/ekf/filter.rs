//! The filter pass (4.13)–(4.18), generic over the scalar and over the number of states D: two
//! for the thesis' friction (x = [θ, ω], ∂f/∂x of Appendix B), three for LuGre's (x = [θ, ω, z],
//! its closed-form ∂f/∂x). Update with each measurement,
//! predict through the substepped backward-Euler map, and accumulate the PEM cost V.

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::{EkfProblem, EkfRun};
use crate::error::{EmbError, Result};
use crate::ident::model::{inverse2, inverse3, IdentModel};
use crate::ident::sensitivity::{implicit_step, model_step, OUTPUT_SCALE};
use crate::params::EmbParams;
use crate::plant::friction::lugre::LuGre;
use crate::plant::scalar::Scalar;

fn symmetrise<T: Scalar, const D: usize>(m: &SMatrix<T, D, D>) -> SMatrix<T, D, D> {
    SMatrix::from_fn(|i, j| if i == j { m[(i, i)] } else { (m[(i, j)] + m[(j, i)]) * 0.5 })
}

fn real_matrix<T: Scalar, const D: usize>(m: &SMatrix<T, D, D>) -> [[f64; 2]; 2] {
    [[m[(0, 0)].re(), m[(0, 1)].re()], [m[(1, 0)].re(), m[(1, 1)].re()]]
}

fn inverse<T: Scalar, const D: usize>(m: &SMatrix<T, D, D>) -> Option<SMatrix<T, D, D>> {
    match D {
        2 => inverse2(&Matrix2::from_fn(|i, j| m[(i, j)])).map(|inv| SMatrix::from_fn(|i, j| inv[(i, j)])),
        3 => inverse3(&Matrix3::from_fn(|i, j| m[(i, j)])).map(|inv| SMatrix::from_fn(|i, j| inv[(i, j)])),
        _ => unreachable!("the filter has two or three states"),
    }
}

/// The model and what the prediction needs besides it.
struct Prediction<'a, T: Scalar> {
    model: IdentModel<T>,
    model_re: IdentModel<f64>,
    physical: &'a EmbParams,
    lugre: Option<LuGre>,
}

/// ∂f/∂x of the D-state model.
fn state_jacobian<T: Scalar, const D: usize>(model: &IdentModel<T>, x: &SVector<T, D>) -> SMatrix<T, D, D> {
    if D == 2 {
        let j = model.jacobian2(&Vector2::new(x[0], x[1]));
        SMatrix::from_fn(|i, k| j[(i, k)])
    } else {
        let j = model.jacobian3(&Vector3::from_fn(|i, _| x[i]));
        SMatrix::from_fn(|i, k| j[(i, k)])
    }
}

impl<T: Scalar> Prediction<'_, T> {
    fn rhs<const D: usize>(&self, x: &SVector<T, D>, torque: f64) -> SVector<T, D> {
        let f = self.model.rhs(&Vector3::from_fn(|i, _| if i < D { x[i] } else { T::zero() }), torque);
        SVector::from_fn(|i, _| f[i])
    }

    /// The f64 implicit step of the plant's scheme from the real part of `x`.
    fn step_re<const D: usize>(&self, x: &SVector<T, D>, torque: f64, h: f64) -> Result<SVector<f64, D>> {
        if D == 2 {
            let y = implicit_step(self.physical, &Vector2::new(x[0].re(), x[1].re()), torque, h)?;
            Ok(SVector::from_fn(|i, _| y[i]))
        } else {
            let y = model_step(self.physical, &self.lugre, &Vector3::from_fn(|i, _| x[i].re()), torque, h)?;
            Ok(SVector::from_fn(|i, _| y[i]))
        }
    }

    /// One implicit step of `h` from `x` with (4.13)'s A and Γ composed into `transition` and
    /// `noise_gain`; where the f64 Newton iteration fails (LuGre's bristles at a speed
    /// reversal), two of h/2, down to h/64, as the sensitivities do.
    fn advance<const D: usize>(
        &self,
        x: &mut SVector<T, D>,
        transition: &mut SMatrix<T, D, D>,
        noise_gain: &mut SVector<T, D>,
        torque: f64,
        h: f64,
        depth: u32,
    ) -> Result<()> {
        let y = match self.step_re(x, torque, h) {
            Ok(y) => y,
            Err(EmbError::Integration { .. }) if D == 3 && depth < 6 => {
                self.advance(x, transition, noise_gain, torque, 0.5 * h, depth + 1)?;
                return self.advance(x, transition, noise_gain, torque, 0.5 * h, depth + 1);
            }
            Err(other) => return Err(other),
        };
        let singular = |what: &str| EmbError::Integration { time: 0.0, reason: format!("singular {what}") };
        let jac_re = state_jacobian(&self.model_re, &y);
        let newton = inverse(&(SMatrix::<f64, D, D>::identity() - jac_re * h)).ok_or_else(|| singular("Newton matrix"))?;
        // One Newton correction in T: exact ∂y/∂θ at convergence (implicit-function theorem).
        let y_t = y.map(T::from);
        let residual = y_t - *x - self.rhs(&y_t, torque) * T::from(h);
        let correction = SVector::<T, D>::from_fn(|i, _| {
            let mut sum = residual[0] * newton[(i, 0)];
            for j in 1..D {
                sum += residual[j] * newton[(i, j)];
            }
            sum
        });
        *x = y_t - correction;
        let jac = state_jacobian(&self.model, x);
        let step = inverse(&(SMatrix::<T, D, D>::identity() - jac * T::from(h))).ok_or_else(|| singular("step Jacobian"))?;
        let noise_input = SVector::<T, D>::from_fn(|i, _| T::from(if i == 1 { h / self.model.inertia } else { 0.0 })); // h·∂f/∂u
        *transition = step * *transition;
        *noise_gain = step * (*noise_gain + noise_input);
        Ok(())
    }
}

/// The filter, generic over the scalar and the states (D = 2, or 3 with LuGre's bristles, whose
/// prior is z = 0 exactly); records the trajectory of θ and ω when `record` is given.
#[allow(clippy::too_many_arguments)]
pub(super) fn filter<T: Scalar, const D: usize>(
    problem: &EkfProblem,
    physical: &EmbParams,
    p_bar: &[T],
    x0: [T; 2],
    q: T,
    r: [T; 2],
    mut record: Option<&mut EkfRun>,
) -> Result<T> {
    let model = IdentModel::normalised(&problem.base, p_bar, problem.p_nom)?;
    let prediction = Prediction { model_re: model.real(), model, physical, lugre: LuGre::of(physical) };
    let model = &prediction.model;
    let p0 = problem.initial_covariance;
    let identity = SMatrix::<T, D, D>::identity();
    let output_noise = Matrix2::new(r[0], T::zero(), T::zero(), r[1]);
    let mut x = SVector::<T, D>::from_fn(|i, _| if i < 2 { x0[i] } else { T::zero() });
    let mut p = SMatrix::<T, D, D>::from_fn(|i, j| T::from(if i < 2 && j < 2 { p0[i][j] } else { 0.0 }));
    let mut cost = T::zero();
    let n = problem.torque.len();
    for k in 0..=n {
        let time = k as f64 * problem.sample_time;
        // Update with y_k (4.14)–(4.16).
        let predicted = Vector2::new(model.clamp_force(x[0]) * OUTPUT_SCALE[0], x[1] * OUTPUT_SCALE[1]);
        let slope = model.clamp_force_slope(x[0]) * OUTPUT_SCALE[0];
        let c = SMatrix::<T, 2, D>::from_fn(|o, i| match (o, i) {
            (0, 0) => slope,
            (1, 1) => T::from(OUTPUT_SCALE[1]),
            _ => T::zero(),
        });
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
        let h = problem.sample_time / problem.substeps as f64;
        let mut transition = identity;
        let mut noise_gain = SVector::<T, D>::zeros();
        for _ in 0..problem.substeps {
            prediction.advance(&mut x, &mut transition, &mut noise_gain, torque, h, 0).map_err(|e| match e {
                EmbError::Integration { reason, .. } => EmbError::Integration { time, reason },
                other => other,
            })?;
        }
        p = symmetrise(&(transition * p * transition.transpose() + noise_gain * noise_gain.transpose() * q));
    }
    Ok(cost)
}
