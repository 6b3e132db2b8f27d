//! The closed-form partials of the thesis' structure (cubic (3.8), friction (3.11)–(3.12)):
//! ∂f/∂x (Appendix B) and ∂f/∂p for p = [k1, k2, TC, Ts0, Tv, mu_s, omega_s], with which the
//! sensitivities of the default model are computed, bit for bit as the experiment designs and
//! reproductions were made. `tests.rs` checks them against the dual-number derivatives of the
//! identification model that every other structure uses.

use nalgebra::{Matrix2, SMatrix, Vector2};

use crate::params::EmbParams;
use crate::plant::friction::friction_partials;
use crate::plant::stiffness::{clamp_force, clamp_force_slope};

/// The thesis' seven identified parameters.
pub const THESIS_PARAMS: usize = 7;

/// ∂f/∂x and ∂f/∂p (in physical p) of f = [ω, (Tm − N·Fcl − T̄f)/J] at x.
pub(super) fn partials(p: &EmbParams, x: &Vector2<f64>) -> (Matrix2<f64>, SMatrix<f64, 2, THESIS_PARAMS>) {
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
    let mut jp = SMatrix::<f64, 2, THESIS_PARAMS>::zeros();
    for i in 0..THESIS_PARAMS {
        jp[(1, i)] = -(dload[i] + dtf[i]) / p.j;
    }
    (jx, jp)
}

/// ∂h̄/∂p of the cubic's k1, k2 at θ (the direct dependence of the force output), scaled.
pub(super) fn output_partials(theta: f64, p_nom: &[f64], scale: f64) -> SMatrix<f64, 2, THESIS_PARAMS> {
    let (cube, square) = if theta > 0.0 { (theta.powi(3), theta * theta) } else { (0.0, 0.0) };
    let mut hp = SMatrix::<f64, 2, THESIS_PARAMS>::zeros();
    hp[(0, 0)] = cube * p_nom[0] * scale;
    hp[(0, 1)] = square * p_nom[1] * scale;
    hp
}
