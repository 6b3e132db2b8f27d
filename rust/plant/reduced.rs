//! The control-oriented model Σemb (3.22)–(3.23), integrated with the stiff SDIRK3 scheme,
//! and the discrete model Σemb,d (3.24)–(3.25) by forward Euler or classical RK4.
//!
//! Both take the motor torque directly (the current loop reduced away: Tm = Tm_ref), limited to
//! ±Tm_max, and use the smooth friction (3.12) with the parameters' `eps`. The discrete model is
//! explicit by definition: it is stable near ω = 0 only for small `eps·Ts·ts/J` (docs/modelling/readings.md#slope-of-the-smooth-friction).
//! With LuGre friction the control-oriented model carries the bristle state, x = [θ, ω, z]
//! (Jacobian by forward-mode AD); the explicit discrete model refuses it (its Euler map is
//! unstable on the stiff bristles at any useful sample time).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use num_dual::jacobian;

use super::friction::{friction_partials, smooth_layer_edge, static_friction};
use super::friction::lugre::LuGre;
use super::scalar::Scalar;
use super::integrate::layered::{advance_layered, LayerStep, Layered, LAYER_STEP_LIMIT};
use super::integrate::{Explicit, ForwardEuler, Integrator, Rhs, Rk4, Sdirk3, Stiff, StepScheme};
use super::stiffness::{clamp_force_slope, load_torque};
use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::sim::resources::{never, Poll, POLL_EVERY};

/// x' = f(x, Tm) of (3.22) with the torque held: x = [θ, ω].
pub struct ReducedRhs<'a> {
    pub p: &'a EmbParams,
    pub torque: f64,
}

impl Rhs<2> for ReducedRhs<'_> {
    #[inline]
    fn rhs(&self, _: f64, x: &Vector2<f64>) -> Vector2<f64> {
        reduced_rhs(self.p, x, self.torque)
    }
}

impl Stiff<2> for ReducedRhs<'_> {
    fn jacobian(&self, _: f64, x: &Vector2<f64>) -> Matrix2<f64> {
        let p = self.p;
        let (theta, omega) = (x[0], x[1]);
        let t = (p.eps * omega).tanh();
        let (df_dtheta, df_domega) = friction_partials(p, theta, omega, t, p.eps * (1.0 - t * t));
        Matrix2::new(
            0.0,
            1.0,
            -(p.n * clamp_force_slope(p, theta) + df_dtheta) / p.j,
            -df_domega / p.j,
        )
    }

    fn newton_atol(&self) -> Vector2<f64> {
        Vector2::new(1e-10, 1e-8)
    }
}

impl Layered<2> for ReducedRhs<'_> {
    /// eps·ω.
    fn layer_coordinate(&self, x: &Vector2<f64>) -> f64 {
        self.p.eps * x[1]
    }

    fn layer_edge(&self, x: &Vector2<f64>, h: f64) -> f64 {
        smooth_layer_edge(self.p, x[0], h, 0.5 * LAYER_STEP_LIMIT, LAYER_ATOL[1])
    }

    /// h·max(1, ((N + μs)·|F'(θ)| + Tv + 0.65·|Ts − TC|/ωs)/J) plus the tanh's share at the
    /// edge (half the limit): the second row's sum with |∂level/∂ω| ≤ 0.65·|Ts − TC|/ωs, the
    /// maximum of 2r/(1 + r²)² being 0.6495 at r = 1/√3.
    fn outside_stiffness(&self, x: &Vector2<f64>, h: f64) -> f64 {
        let p = self.p;
        let slope = clamp_force_slope(p, x[0]).abs();
        let stribeck = 0.65 * (static_friction(p, x[0]) - p.tc).abs() / p.omega_s;
        h * (1.0_f64).max(((p.n + p.mu_s) * slope + p.tv + stribeck) / p.j) + 0.5 * LAYER_STEP_LIMIT
    }

    /// The layer's width 2·edge/eps over |ω'|.
    fn crossing_time(&self, _: f64, x: &Vector2<f64>, h: f64) -> f64 {
        2.0 * self.layer_edge(x, h) / (self.p.eps * reduced_rhs(self.p, x, self.torque)[1].abs())
    }

    fn layer_atol(&self) -> Vector2<f64> {
        LAYER_ATOL
    }
}

/// Local-error tolerance [rad, rad/s] of the steps in the friction's layer (and the speed error
/// the layer's edge allows an explicit step).
const LAYER_ATOL: Vector2<f64> = Vector2::new(1e-10, 1e-8);

/// f(x, Tm) = [ω, (−N·Fcl(θ) − T̄f(θ, ω) + Tm)/J] (3.22).
#[inline]
pub fn reduced_rhs(p: &EmbParams, x: &Vector2<f64>, torque: f64) -> Vector2<f64> {
    let friction = super::friction::smooth_friction(p, x[0], x[1]);
    Vector2::new(x[1], (-load_torque(p, x[0]) - friction + torque) / p.j)
}

/// (3.22) with LuGre friction and the torque held: x = [θ, ω, z].
pub struct LuGreReducedRhs<'a> {
    pub p: &'a EmbParams,
    pub lugre: &'a LuGre,
    pub torque: f64,
}

impl LuGreReducedRhs<'_> {
    #[inline]
    fn evaluate<S: Scalar>(&self, x: &Vector3<S>) -> Vector3<S> {
        let p = self.p;
        let force = p.stiffness.clamp_force(x[0]);
        let (rate, friction) = self.lugre.rate_and_torque(force, x[1], x[2]);
        Vector3::new(x[1], (-(force * p.n) - friction + self.torque) / p.j, rate)
    }
}

impl Rhs<3> for LuGreReducedRhs<'_> {
    fn rhs(&self, _: f64, x: &Vector3<f64>) -> Vector3<f64> {
        self.evaluate(x)
    }
}

impl Stiff<3> for LuGreReducedRhs<'_> {
    fn jacobian(&self, _: f64, x: &Vector3<f64>) -> Matrix3<f64> {
        jacobian(|x| self.evaluate(&x), x).1
    }

    fn newton_atol(&self) -> Vector3<f64> {
        Vector3::new(1e-10, 1e-8, 1e-13)
    }
}

/// Explicit discretisation of the discrete model (3.24)–(3.25).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DiscreteMethod {
    /// x(k+1) = x(k) + ts·f(x(k), Tm(k)) (3.25).
    Euler,
    /// Classical 4-stage Runge–Kutta with the torque held over the step.
    Rk4,
}

fn check_step(dt: f64, torque: f64) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(EmbError::InvalidInput { name: "dt", reason: format!("{dt} s; must be finite and > 0") });
    }
    if !torque.is_finite() {
        return Err(EmbError::InvalidInput { name: "torque", reason: format!("{torque} is not finite") });
    }
    Ok(())
}

fn check_state(x: &Vector2<f64>) -> Result<()> {
    crate::error::check_finite("x0", x.as_slice())
}

/// The control-oriented model, advanced by steps no longer than `max_step`: by
/// [`advance_layered`] (RK4 outside the friction's stiff layer) under [`StepScheme::Auto`], by
/// SDIRK3 throughout under [`StepScheme::Implicit`] or with LuGre friction, by fixed RK4 steps
/// under [`StepScheme::Explicit`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ReducedPlant {
    params: EmbParams,
    lugre: Option<LuGre>,
    scheme: StepScheme,
    max_step: f64,
    layer: LayerStep,
    state: Vector2<f64>,
    /// z, the LuGre bristle deflection [rad] (0 and unused with the thesis' friction).
    bristle: f64,
    time: f64,
}

impl ReducedPlant {
    /// `substeps` steps per current-loop period bound the step length, or `max_step` [s] if
    /// given.
    pub fn new(params: EmbParams, substeps: usize, max_step: Option<f64>, scheme: StepScheme, initial: Vector2<f64>) -> Result<Self> {
        params.validate()?;
        if substeps == 0 || substeps > 10_000 {
            return Err(EmbError::InvalidInput {
                name: "substeps",
                reason: format!("{substeps}; allowed 1..=10000"),
            });
        }
        if let Some(step) = max_step {
            if !(step.is_finite() && (1e-9..=1.0).contains(&step)) {
                return Err(EmbError::InvalidInput { name: "max_step", reason: format!("{step} s; allowed 1e-9..=1 s") });
            }
        }
        check_state(&initial)?;
        let max_step = max_step.unwrap_or(params.current_loop_period / substeps as f64);
        Ok(Self { params, lugre: LuGre::of(&params), scheme, max_step, layer: LayerStep::default(), state: initial, bristle: 0.0, time: 0.0 })
    }

    /// z [rad], the LuGre bristle deflection (0 with the thesis' friction).
    pub fn bristle(&self) -> f64 {
        self.bristle
    }

    pub fn params(&self) -> &EmbParams {
        &self.params
    }

    pub fn state(&self) -> Vector2<f64> {
        self.state
    }

    /// Integrate over `dt` with the torque held (limited to ±Tm_max).
    pub fn advance(&mut self, torque: f64, dt: f64) -> Result<()> {
        self.advance_polled(torque, dt, &mut never())
    }

    /// [`Self::advance`], calling `poll` every [`POLL_EVERY`] steps.
    pub fn advance_polled(&mut self, torque: f64, dt: f64, poll: &mut Poll<'_>) -> Result<()> {
        check_step(dt, torque)?;
        let torque = torque.clamp(-self.params.tm_max, self.params.tm_max);
        let steps = (dt / self.max_step * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        if let Some(lugre) = &self.lugre {
            let rhs = LuGreReducedRhs { p: &self.params, lugre, torque };
            let mut x = Vector3::new(self.state[0], self.state[1], self.bristle);
            for k in 0..steps {
                x = Sdirk3.step(&rhs, self.time + k as f64 * h, &x, h)?;
                if (k as u64 + 1) % POLL_EVERY == 0 {
                    poll()?;
                }
            }
            (self.state, self.bristle) = (Vector2::new(x[0], x[1]), x[2]);
            self.time += dt;
            return Ok(());
        }
        let rhs = ReducedRhs { p: &self.params, torque };
        if self.scheme == StepScheme::Auto {
            self.state = advance_layered(&rhs, self.time, &self.state, dt, self.max_step, &mut self.layer, poll)?;
            self.time += dt;
            return Ok(());
        }
        for k in 0..steps {
            let t = self.time + k as f64 * h;
            self.state = match self.scheme {
                StepScheme::Explicit => Rk4.advance(&rhs, t, &self.state, h),
                _ => Sdirk3.step(&rhs, t, &self.state, h)?,
            };
            if (k as u64 + 1) % POLL_EVERY == 0 {
                poll()?;
            }
        }
        self.time += dt;
        Ok(())
    }
}

/// The discrete model (3.24)–(3.25): one explicit step of `dt` per call.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DiscretePlant {
    params: EmbParams,
    method: DiscreteMethod,
    state: Vector2<f64>,
}

impl DiscretePlant {
    pub fn new(params: EmbParams, method: DiscreteMethod, initial: Vector2<f64>) -> Result<Self> {
        params.validate()?;
        params.thesis_friction("the explicit discrete model (3.25) (unstable on LuGre's stiff bristles: use the control-oriented model)")?;
        check_state(&initial)?;
        Ok(Self { params, method, state: initial })
    }

    pub fn params(&self) -> &EmbParams {
        &self.params
    }

    pub fn state(&self) -> Vector2<f64> {
        self.state
    }

    pub fn advance(&mut self, torque: f64, dt: f64) -> Result<()> {
        check_step(dt, torque)?;
        let p = &self.params;
        let tm = torque.clamp(-p.tm_max, p.tm_max);
        let rhs = ReducedRhs { p, torque: tm };
        // The model is autonomous (the torque held), so the step's time is immaterial.
        self.state = match self.method {
            DiscreteMethod::Euler => ForwardEuler.advance(&rhs, 0.0, &self.state, dt), // (3.25)
            DiscreteMethod::Rk4 => Rk4.advance(&rhs, 0.0, &self.state, dt),
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::friction::static_friction;

    #[test]
    fn reduced_model_settles_where_load_balances_torque() {
        // Tm = 0.5 N·m from the air gap: the motor closes the gap and stops where
        // N·Fcl + friction ≈ Tm (friction at rest is within ±Ts).
        let p = EmbParams::optimised();
        let mut plant = ReducedPlant::new(p, 1, None, StepScheme::Auto, Vector2::new(-1.0, 0.0)).unwrap();
        plant.advance(0.5, 0.5).unwrap();
        let x = plant.state();
        let load = load_torque(&p, x[0]);
        let ts = static_friction(&p, x[0]);
        assert!(x[1].abs() < 0.05, "speed {}", x[1]);
        assert!((0.5 - load).abs() <= ts + 1e-6, "load {load}");
    }

    /// θ and ω after each 1 ms sample of a clamp (3 N·m, 50 ms), a brake that reverses the
    /// motor (−3 N·m, 40 ms), a hold where it comes to rest (0.5 N·m, 30 ms) and a release
    /// (−3 N·m, 20 ms) from rest at contact.
    fn clamp_brake_hold_release(mut plant: ReducedPlant) -> Vec<Vector2<f64>> {
        let phases = [(50, 3.0), (40, -3.0), (30, 0.5), (20, -3.0)];
        let mut states = Vec::new();
        for (samples, torque) in phases {
            for _ in 0..samples {
                plant.advance(torque, 1e-3).unwrap();
                states.push(plant.state());
            }
        }
        states
    }

    fn largest_force_error(p: &EmbParams, states: &[Vector2<f64>], reference: &[Vector2<f64>]) -> f64 {
        let force = |x: &Vector2<f64>| crate::plant::stiffness::clamp_force(p, x[0]);
        states.iter().zip(reference).map(|(x, r)| (force(x) - force(r)).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn layered_steps_converge_at_fourth_order_through_reversal_and_rest() {
        // Against the same scheme at 10 µs, the error falls by ≥ 8 per halving of the step (RK4
        // outside the layer; the layer's steps error-controlled) and is below 10⁻³ N at 250 µs.
        // Fixed SDIRK3 steps, an independent scheme, approach the reference slowly (order
        // reduction across the turn of the tanh): within 0.05 N at 1 µs, off by newtons at 200 µs.
        let p = EmbParams::optimised();
        let at_rest = Vector2::new(0.0, 0.0);
        let layered = |step: f64| clamp_brake_hold_release(ReducedPlant::new(p, 1, Some(step), StepScheme::Auto, at_rest).unwrap());
        let fixed = |substeps: usize| clamp_brake_hold_release(ReducedPlant::new(p, substeps, None, StepScheme::Implicit, at_rest).unwrap());
        let reference = layered(1e-5);
        let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4].iter().map(|&step| largest_force_error(&p, &layered(step), &reference)).collect();
        assert!(errors[0] / errors[1] >= 8.0 && errors[1] / errors[2] >= 8.0, "errors {errors:?}");
        assert!(errors[2] < 1e-3, "errors {errors:?}");
        assert!(largest_force_error(&p, &fixed(200), &reference) < 0.05);
        assert!(largest_force_error(&p, &fixed(1), &reference) > 1.0);
    }

    #[test]
    fn fixed_rk4_steps_are_the_discrete_models_and_converge_outside_the_layer() {
        // One RK4 step per sample is the discrete model (3.24) with RK4, bit for bit. Through
        // reversal and rest the fixed steps stay within newtons of the layered reference at any
        // step (the tanh bounds the stiff layer's unstable steps) but do not converge steadily;
        // on a clamp that never slows to ω = 0 they converge at order 4.
        let p = EmbParams::optimised();
        let at_rest = Vector2::new(0.0, 0.0);
        let explicit = |step: f64, x0| ReducedPlant::new(p, 1, Some(step), StepScheme::Explicit, x0).unwrap();
        let mut discrete = DiscretePlant::new(p, DiscreteMethod::Rk4, at_rest).unwrap();
        let phases = [(50, 3.0), (40, -3.0), (30, 0.5), (20, -3.0)];
        let stepped: Vec<Vector2<f64>> = phases
            .iter()
            .flat_map(|&(samples, torque)| std::iter::repeat_n(torque, samples))
            .map(|torque| {
                discrete.advance(torque, 1e-3).unwrap();
                discrete.state()
            })
            .collect();
        let same = |a: &Vector2<f64>, b: &Vector2<f64>| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(clamp_brake_hold_release(explicit(1e-3, at_rest)).iter().zip(&stepped).all(|(a, b)| same(a, b)));
        let reference = clamp_brake_hold_release(ReducedPlant::new(p, 1, Some(1e-5), StepScheme::Auto, at_rest).unwrap());
        for step in [1e-3, 2e-4, 4e-5, 1e-5] {
            let error = largest_force_error(&p, &clamp_brake_hold_release(explicit(step, at_rest)), &reference);
            assert!(error < 20.0, "step {step}: {error} N");
        }
        let moving = Vector2::new(0.0, 200.0);
        let clamp = |step: f64| {
            let mut plant = explicit(step, moving);
            plant.advance(3.0, 8e-3).unwrap();
            plant.state()
        };
        let exact = clamp(1e-6);
        assert!(exact[1] > 100.0, "the clamp stays out of the layer: ω = {}", exact[1]);
        let errors: Vec<f64> = [2e-3, 1e-3, 5e-4].iter().map(|&h| (clamp(h)[0] - exact[0]).abs()).collect();
        assert!(errors[0] / errors[1] > 12.0 && errors[1] / errors[2] > 12.0, "errors {errors:?}");
    }

    #[test]
    fn rk4_matches_sdirk_on_a_fast_move() {
        let p = EmbParams { eps: 5.0, ..EmbParams::optimised() };
        let mut implicit = ReducedPlant::new(p, 4, None, StepScheme::Implicit, Vector2::new(0.0, 10.0)).unwrap();
        let mut rk4 = DiscretePlant::new(p, DiscreteMethod::Rk4, Vector2::new(0.0, 10.0)).unwrap();
        for _ in 0..100 {
            implicit.advance(3.0, 1e-4).unwrap();
            rk4.advance(3.0, 1e-4).unwrap();
        }
        let diff = (implicit.state() - rk4.state()).abs();
        assert!(diff[0] < 1e-6 && diff[1] < 1e-4, "{diff}");
    }
}
