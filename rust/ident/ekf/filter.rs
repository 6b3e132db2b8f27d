//! The filter pass (4.13)–(4.18), generic over the scalar: update with each measurement,
//! predict through the substepped backward-Euler map, and accumulate the PEM cost V.

use nalgebra::{Matrix2, Vector2};

use super::{EkfProblem, EkfRun};
use crate::error::{EmbError, Result};
use crate::ident::model::{inverse2 as inverse, IdentModel};
use crate::ident::sensitivity::{implicit_step, OUTPUT_SCALE};
use crate::plant::scalar::Scalar;
use crate::params::EmbParams;

fn symmetrise<T: Scalar>(m: &Matrix2<T>) -> Matrix2<T> {
    let off = (m[(0, 1)] + m[(1, 0)]) * 0.5;
    Matrix2::new(m[(0, 0)], off, off, m[(1, 1)])
}

fn real_matrix<T: Scalar>(m: &Matrix2<T>) -> [[f64; 2]; 2] {
    [[m[(0, 0)].re(), m[(0, 1)].re()], [m[(1, 0)].re(), m[(1, 1)].re()]]
}

/// The filter, generic over the scalar; records the trajectory when `record` is given.
#[allow(clippy::too_many_arguments)]
pub(super) fn filter<T: Scalar>(
    problem: &EkfProblem,
    physical: &EmbParams,
    p_bar: &[T],
    x0: [T; 2],
    q: T,
    r: [T; 2],
    mut record: Option<&mut EkfRun>,
) -> Result<T> {
    let model = IdentModel::normalised(&problem.base, p_bar, problem.p_nom)?;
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
            let newton = inverse(&(Matrix2::identity() - model_re.jacobian2(&y) * h))
                .ok_or_else(|| EmbError::Integration { time, reason: "singular Newton matrix".into() })?;
            // One Newton correction in T: exact ∂y/∂θ at convergence (implicit-function theorem).
            let y_t = Vector2::new(T::from(y[0]), T::from(y[1]));
            let residual = y_t - x - model.rhs2(&y_t, torque) * h_t;
            let correction = Vector2::new(
                residual[0] * newton[(0, 0)] + residual[1] * newton[(0, 1)],
                residual[0] * newton[(1, 0)] + residual[1] * newton[(1, 1)],
            );
            x = y_t - correction;
            let step = inverse(&(identity - model.jacobian2(&x) * h_t))
                .ok_or_else(|| EmbError::Integration { time, reason: "singular step Jacobian".into() })?;
            transition = step * transition;
            noise_gain = step * (noise_gain + noise_input);
        }
        p = symmetrise(&(transition * p * transition.transpose() + noise_gain * noise_gain.transpose() * q));
    }
    Ok(cost)
}
