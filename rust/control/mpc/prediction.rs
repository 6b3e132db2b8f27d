//! The MPC's prediction model and the cost (5.42), generic over the scalar ([`Scalar`]): f64 for
//! the cost, num-dual's second-order `Dual2SVec64` for its exact gradient and Hessian.
//!
//! **Model.** The control-oriented model Σemb (3.22) with the smooth friction (3.12),
//! T̄f = Tv·ω + L(θ, ω)·tanh(eps·ω), L = TC + (Ts(θ) − TC)/(1 + (ω/ωs)²) (for LuGre friction its
//! steady-sliding level, (Ts − TC)·exp(−(ω/ωs)²) in place of the fraction), on the parameters'
//! stiffness curve Fcl(θ) (any [`Stiffness`]), stepped at `ts` by the
//! Euler map (3.25) in every term except the friction's velocity dependence through Tv·ω and
//! tanh(eps·ω), which is taken at the new speed (backward Euler in ω for those terms only):
//!
//! ```text
//! θ(k+1) = θ(k) + ts·ω(k)                                                         (3.25)
//! ω(k+1) = ω(k) + ts/J·(Tm − N·Fcl(θ(k)) − Tv·ω(k+1) − L(θ(k), ω(k))·tanh(eps·ω(k+1)))
//! ```
//!
//! Why: the friction slope at rest is eps·Ts/J, so plain Euler at 4 ms is stable only for
//! eps < 2J/(Ts·ts) ≈ 0.09 s/rad at 30 kN (docs/modelling/readings.md#mpc-prediction-model). With the tanh factor implicit, the speed
//! update solves w + a·tanh(eps·w) = c (a = ts·L/(J + ts·Tv) > 0), whose left side is strictly
//! increasing: one root for every eps, and near rest the linearised update
//! δω(k+1) = δω(k)/(1 + ts·(Tv + L·eps)/J) is stable for any eps and step. It also reproduces
//! stiction: a torque below the breakaway level moves the motor only by a creep
//! ≈ c/(1 + a·eps). The Stribeck level L stays explicit (its slope in ω is bounded by
//! (Ts − TC)/ωs, a physical negative damping, not a stiffness). The force at step k+1 is
//! therefore independent of the torque applied at k, as in (3.25): with Hp = 1 the cost cannot
//! be influenced except through the move term.
//!
//! The root is found in f64 by Newton from below on the concave branch (monotone, quadratic);
//! for derivative-carrying scalars its gradient and Hessian in (a, c) come from the
//! implicit-function theorem ([`implicit_speed_of`]).
//!
//! **Cost (5.42)** over the torque levels u_i = Tm(k+i) (held over the i-th step, u_i = u_Hu
//! beyond Hu, u_0 = Tm(k) the previous command, ΔTm(k+i) = u_i − u_{i−1}):
//!
//! ```text
//! W_P·e(k+Hp)² + Σ_{i=1}^{Hp−1} W_Q·e(k+i)² + Σ_{i=1}^{Hu} W_R·ΔTm(k+i)²
//!     + ρ·Σ_{i=1}^{Hp} [(max(0, Fcl(k+i) − F_lim)/force_scale)² + (max(0, |ω(k+i)| − ω_lim)/1 rad/s)²]
//! ```
//!
//! with e = (Fcl − Fcl_r)/force_scale; the last line is the quadratic penalty for the state
//! constraints (C¹, so the cost stays smooth for the Newton solver).

use super::MpcSettings;
use crate::params::EmbParams;
use crate::plant::scalar::{exp, fast_tanh, Scalar};
use crate::plant::stiffness::Stiffness;

/// The state the MPC starts from and the reference it tracks (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct MpcState {
    /// Clamp-force reference Fcl_r [N], held over the horizon.
    pub reference: f64,
    /// Motor angle θ(k) [rad] (θ(Fcl) in contact).
    pub motor_angle: f64,
    /// Motor speed ω(k) [rad/s].
    pub motor_speed: f64,
    /// The torque command applied over the previous sample [N·m]: the table's Tm(k−1) axis,
    /// u_0 of the cost below.
    pub previous_torque: f64,
}

/// Largest predicted state-constraint violations: Fcl − F_lim [N] and |ω| − ω_lim [rad/s]
/// (≤ 0 when the predicted trajectory respects the limits).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Excess {
    pub force: f64,
    pub speed: f64,
}

/// The discretised model and cost with every constant folded in.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Prediction {
    hp: usize,
    ts: f64,
    stiffness: Stiffness,
    /// LuGre friction: the Stribeck weight is its steady state exp(−r²) instead of 1/(1 + r²).
    lugre: bool,
    gear: f64,
    tc: f64,
    ts0: f64,
    mu_s: f64,
    inv_omega_s: f64,
    eps: f64,
    /// ts/J/(1 + ts·Tv/J).
    gain: f64,
    /// 1/(1 + ts·Tv/J).
    inv_damping: f64,
    w_p: f64,
    w_q: f64,
    w_r: f64,
    inv_scale: f64,
    force_limit: f64,
    speed_limit: f64,
    rho: f64,
}

/// The root of w + a·tanh(eps·w) = c for a ≥ 0, eps ≥ 0 (unique: the left side increases).
///
/// The equation is odd in (w, c) and its left side concave for w ≥ 0. Both w = |c|/(1 + a·eps)
/// (tanh x ≤ x) and w = |c| − a (tanh ≤ 1) lie left of the root and w = |c| right of it, so
/// the root is bracketed from the start; Halley steps (cubic convergence; 2–4 iterations,
/// against Newton's 6–8 at the breakaway transition |c| ≈ a) fall back to Newton and then to
/// bisection when they leave the bracket.
#[inline(always)]
pub fn implicit_speed(a: f64, c: f64, eps: f64) -> f64 {
    let s = c.abs();
    if s == 0.0 || a == 0.0 || eps == 0.0 {
        return c;
    }
    let ae = a * eps;
    // max(s/(1 + a·eps), s − a) without the division where the second wins (s > a + 1/eps).
    let mut lo = if s * eps > 1.0 + ae { s - a } else { s / (1.0 + ae) };
    let mut hi = s;
    let mut w = lo;
    for _ in 0..40 {
        let t = fast_tanh(eps * w);
        let residual = w + a * t - s;
        if residual < 0.0 {
            lo = w;
        } else if residual > 0.0 {
            hi = w;
        } else {
            break;
        }
        let sech2 = 1.0 - t * t;
        let d1 = 1.0 + ae * sech2;
        let d2 = -2.0 * ae * eps * t * sech2;
        let step = 2.0 * residual * d1 / (2.0 * d1 * d1 - residual * d2);
        // Halley's error after this step is ≲ eps²·|step|³ (the left side's derivatives scale
        // with eps), so once eps·|step| ≤ 1e-5 the updated root is exact to ≈ 1e-10·|step|;
        // the second test stops at the noise level of the residual.
        if eps * step.abs() <= 1e-5 || step.abs() <= 8.0 * f64::EPSILON * (w + s / d1) {
            w -= step;
            break;
        }
        let mut next = w - step;
        if !(next > lo && next < hi) {
            next = w - residual / d1;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
        }
        w = next;
    }
    w.copysign(c)
}

/// The root w(a, c) of w + a·tanh(eps·w) = c in `T`'s arithmetic: the real root
/// ([`implicit_speed`]) and its derivatives in (a, c) to second order by the implicit-function
/// theorem (F_w = 1 + a·T′, w_a = −T/F_w, w_c = 1/F_w, and
/// w_xy = −(F_xy + F_xw·w_y + F_yw·w_x + F_ww·w_x·w_y)/F_w with F_aw = T′, F_ww = a·T″), composed
/// as the second-order Taylor polynomial in the derivative parts of a and c: exact for first-
/// and second-order scalars, and two products where Newton corrections in dual arithmetic
/// take eight and two divisions.
#[inline(always)]
fn implicit_speed_of<T: Scalar>(a: T, c: T, eps: f64) -> T {
    let (a0, c0) = (a.re(), c.re());
    let w = implicit_speed(a0, c0, eps);
    if T::NDERIV == 0 {
        return T::from(w);
    }
    let t = fast_tanh(eps * w);
    let d1 = eps * (1.0 - t * t); // T′
    let inv_fw = 1.0 / (1.0 + a0 * d1);
    let (wa, wc) = (-t * inv_fw, inv_fw);
    let (da, dc) = (a - a0, c - c0);
    let linear = da * wa + dc * wc + w;
    if T::NDERIV == 1 {
        return linear;
    }
    let aw = a0 * (-2.0 * eps * t * d1); // F_ww = a·T″
    let waa = -(2.0 * d1 * wa + aw * wa * wa) * inv_fw;
    let wac = -(d1 * wc + aw * wa * wc) * inv_fw;
    let wcc = -(aw * wc * wc) * inv_fw;
    linear + (da * (da * (0.5 * waa) + dc * wac) + dc * (dc * (0.5 * wcc)))
}

impl Prediction {
    /// `params` must be validated; `settings` too.
    pub fn new(p: &EmbParams, s: &MpcSettings) -> Self {
        let ts_over_j = s.ts / p.j;
        let inv_damping = 1.0 / (1.0 + ts_over_j * p.tv);
        Self {
            hp: s.hp,
            ts: s.ts,
            stiffness: p.stiffness,
            lugre: p.friction.is_lugre(),
            gear: p.n,
            tc: p.tc,
            ts0: p.ts0,
            mu_s: p.mu_s,
            inv_omega_s: 1.0 / p.omega_s,
            eps: s.friction_eps,
            gain: ts_over_j * inv_damping,
            inv_damping,
            w_p: s.w_p,
            w_q: s.w_q,
            w_r: s.w_r,
            inv_scale: 1.0 / s.force_scale,
            force_limit: s.force_limit,
            speed_limit: s.speed_limit,
            rho: s.constraint_weight,
        }
    }

    /// Fcl(θ), zero in the air gap.
    #[inline(always)]
    fn clamp_force<T: Scalar>(&self, theta: T) -> T {
        self.stiffness.clamp_force(theta)
    }

    /// One step of the prediction model with the torque held: (θ, ω) → (θ', ω'), given
    /// `force` = Fcl(θ) (the cost has it from the previous step's output).
    #[inline(always)]
    pub fn step<T: Scalar>(&self, theta: T, omega: T, force: T, torque: T) -> (T, T) {
        let r = omega * self.inv_omega_s;
        let static_friction = force * self.mu_s + self.ts0; // (3.11)
        let level = if self.lugre {
            (static_friction - self.tc) * exp(-(r * r)) + self.tc // LuGre in steady sliding
        } else {
            (static_friction - self.tc) / (r * r + 1.0) + self.tc
        };
        let a = level * self.gain;
        let c = omega * self.inv_damping + (torque - force * self.gear) * self.gain;
        (theta + omega * self.ts, implicit_speed_of(a, c, self.eps))
    }

    /// The cost (5.42) with the state-constraint penalty for the levels `u` (N = Hu), and the
    /// largest predicted constraint violations.
    #[inline]
    pub fn cost<T: Scalar, const N: usize>(&self, state: &MpcState, u: &[T; N]) -> (T, Excess) {
        let mut total = T::from(0.0);
        let mut previous = T::from(state.previous_torque);
        for &level in u {
            let step = level - previous;
            total = total + step * step * self.w_r;
            previous = level;
        }
        let mut theta = T::from(state.motor_angle);
        let mut omega = T::from(state.motor_speed);
        let mut force = self.clamp_force(theta);
        let mut excess = Excess { force: f64::NEG_INFINITY, speed: f64::NEG_INFINITY };
        for i in 1..=self.hp {
            let torque = u[i.min(N) - 1];
            (theta, omega) = self.step(theta, omega, force, torque);
            force = self.clamp_force(theta);
            let e = (force - state.reference) * self.inv_scale;
            let weight = if i == self.hp { self.w_p } else { self.w_q };
            total = total + e * e * weight;
            let force_excess = force.re() - self.force_limit;
            excess.force = excess.force.max(force_excess);
            if force_excess > 0.0 {
                let x = (force - self.force_limit) * self.inv_scale;
                total = total + x * x * self.rho;
            }
            let speed_excess = omega.re().abs() - self.speed_limit;
            excess.speed = excess.speed.max(speed_excess);
            if speed_excess > 0.0 {
                let x = if omega.re() > 0.0 { omega - self.speed_limit } else { -omega - self.speed_limit };
                total = total + x * x * self.rho;
            }
        }
        (total, excess)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Const, U1};
    use num_dual::Dual2SVec64;

    #[test]
    fn implicit_speed_solves_its_equation() {
        for (a, c, eps) in [(2.0, 0.7, 5.0), (23.0, -10.8, 5.0), (23.0, 40.0, 1000.0), (0.5, 1e-9, 1e4), (3.0, 3.0, 5.0)] {
            let w: f64 = implicit_speed(a, c, eps);
            let residual = w + a * (eps * w).tanh() - c;
            assert!(residual.abs() <= 1e-12 * (1.0 + c.abs()), "{a} {c} {eps}: {w} ({residual})");
        }
    }

    #[test]
    fn implicit_friction_is_stable_where_euler_is_not() {
        // 30 kN at rest with zero torque: self-locking (mu_s > N) holds the force up to the
        // smooth model's creep c/(1 + a·eps) ≈ 0.09 rad/s; plain Euler with eps = 5 at 4 ms
        // would oscillate with growing amplitude.
        let p = EmbParams::optimised();
        let s = MpcSettings::default();
        let m = Prediction::new(&p, &s);
        let theta0 = crate::plant::stiffness::motor_angle(&p, 30e3).unwrap();
        let (mut theta, mut omega) = (theta0, 0.0_f64);
        for _ in 0..250 {
            (theta, omega) = m.step(theta, omega, m.clamp_force(theta), 0.0);
            assert!(omega.abs() < 0.2, "{omega}");
        }
        assert!((theta - theta0).abs() < 0.12, "drift {}", theta - theta0);
    }

    #[test]
    fn second_order_cost_matches_f64_and_finite_differences_for_every_stiffness() {
        let cubic = EmbParams::optimised();
        let angle: Vec<f64> = (0..16).map(|i| 45.0 * i as f64 / 15.0).collect();
        let force: Vec<f64> = angle.iter().map(|&a| cubic.stiffness.clamp_force(a * 1.3)).collect();
        let table = Stiffness::Table(crate::plant::stiffness::Table::new(&angle, &force).unwrap());
        let poly = Stiffness::Polynomial(crate::plant::stiffness::Polynomial::new(&[150.0, 25.0, 0.2, -0.003]).unwrap());
        let lugre = crate::plant::friction::Friction::LuGre { sigma0: 1e4, sigma1: 0.3 };
        let models = [(cubic.stiffness, cubic.friction), (table, cubic.friction), (poly, cubic.friction), (table, lugre)];
        for (stiffness, friction) in models {
            let p = EmbParams { stiffness, friction, ..cubic };
            let s = MpcSettings::default();
            let m = Prediction::new(&p, &s);
            let state = MpcState { reference: 12e3, motor_angle: 12.0, motor_speed: 40.0, previous_torque: 0.4 };
            let u = [1.3, -0.2];
            let (f, _) = m.cost(&state, &u);
            let vars = [Dual2SVec64::<2>::from_re(u[0]).derivative(0), Dual2SVec64::<2>::from_re(u[1]).derivative(1)];
            let (d, _) = m.cost(&state, &vars);
            let (g, hess) = (d.v1.unwrap_generic(U1, Const::<2>), d.v2.unwrap_generic(Const::<2>, Const::<2>));
            assert!((d.re - f).abs() <= 1e-12 * f);
            let h = 1e-5;
            let at = |a: f64, b: f64| m.cost(&state, &[a, b]).0;
            let g0 = (at(u[0] + h, u[1]) - at(u[0] - h, u[1])) / (2.0 * h);
            let g1 = (at(u[0], u[1] + h) - at(u[0], u[1] - h)) / (2.0 * h);
            let kind = format!("{} + {}", stiffness.kind(), friction.kind());
            assert!((g[0] - g0).abs() <= 1e-6 * g0.abs().max(1.0), "{kind}: {} vs {g0}", g[0]);
            assert!((g[1] - g1).abs() <= 1e-6 * g1.abs().max(1.0), "{kind}: {} vs {g1}", g[1]);
            let h = 1e-4;
            let h01 = (at(u[0] + h, u[1] + h) - at(u[0] + h, u[1] - h) - at(u[0] - h, u[1] + h) + at(u[0] - h, u[1] - h)) / (4.0 * h * h);
            let h00 = (at(u[0] + h, u[1]) - 2.0 * f + at(u[0] - h, u[1])) / (h * h);
            assert!((hess[(0, 1)] - h01).abs() <= 1e-4 * h01.abs().max(1.0), "{kind}: {} vs {h01}", hess[(0, 1)]);
            assert!((hess[(0, 0)] - h00).abs() <= 1e-4 * h00.abs().max(1.0), "{kind}: {} vs {h00}", hess[(0, 0)]);
        }
    }
}
