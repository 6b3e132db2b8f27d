//! Linearly implicit Euler (Rosenbrock–Euler) for M·x' = F(x) with a diagonal mass matrix M:
//! the increment Δx of one step, (I − h·M⁻¹·∂F/∂x)·Δx = h·M⁻¹·F(x), order 1, L-stable.
//!
//! One Newton iteration of backward Euler with the Jacobian at the step start: no iteration, so
//! no convergence failure, and stable however stiff ∂F/∂x is. The schemes return the increment,
//! not the new state, because a caller that linearises a force (the vehicle corner's tyre) also
//! needs Δx to evaluate the linearised force at the step's end. The arguments are the force
//! F(x) [N or N·m], its slope ∂F/∂x and the masses M (mass, inertia), in the same shape for one
//! state and for two.

/// Δx for one state: h·F / M / (1 − h·(∂F/∂x) / M).
#[inline]
pub fn increment_1(h: f64, force: f64, slope: f64, mass: f64) -> f64 {
    h * force / mass / (1.0 - h * slope / mass)
}

/// Δx for two states, by Cramer's rule on (I − h·J)·Δx = h·f with f = M⁻¹·F and J = M⁻¹·∂F/∂x.
#[inline]
pub fn increment_2(h: f64, force: [f64; 2], slope: [[f64; 2]; 2], mass: [f64; 2]) -> [f64; 2] {
    let f = [force[0] / mass[0], force[1] / mass[1]];
    let j = [[slope[0][0] / mass[0], slope[0][1] / mass[0]], [slope[1][0] / mass[1], slope[1][1] / mass[1]]];
    let a = [[1.0 - h * j[0][0], -h * j[0][1]], [-h * j[1][0], 1.0 - h * j[1][1]]];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [h * (f[0] * a[1][1] - a[0][1] * f[1]) / det, h * (a[0][0] * f[1] - a[1][0] * f[0]) / det]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// log2(e(h)/e(h/2)) over [0, 1] with 10, 20, 40 and 80 steps of `step`.
    fn orders(step: impl Fn(f64, f64) -> f64, exact: f64) -> Vec<f64> {
        let errors: Vec<f64> = [10, 20, 40, 80]
            .iter()
            .map(|&n| {
                let h = 1.0 / n as f64;
                (0..n).fold(1.0, |x, _| x + step(x, h)) - exact
            })
            .map(f64::abs)
            .collect();
        errors.windows(2).map(|pair| (pair[0] / pair[1]).log2()).collect()
    }

    #[test]
    fn first_order_on_a_linear_decay() {
        // 2·x' = −2·x: M = 2, F = −2·x.
        for order in orders(|x, h| increment_1(h, -2.0 * x, -2.0, 2.0), (-1.0_f64).exp()) {
            assert!((order - 1.0).abs() < 0.3, "observed order {order}");
        }
    }

    #[test]
    fn first_order_on_a_coupled_linear_system() {
        // x' = −x + y, 3·y' = −6·y from (1, 1): y = e^−2t, x = 2·e^−t − e^−2t.
        let exact = [2.0 * (-1.0_f64).exp() - (-2.0_f64).exp(), (-2.0_f64).exp()];
        let errors: Vec<f64> = [10, 20, 40, 80]
            .iter()
            .map(|&n| {
                let h = 1.0 / n as f64;
                let x = (0..n).fold([1.0, 1.0], |x, _| {
                    let d = increment_2(h, [-x[0] + x[1], -6.0 * x[1]], [[-1.0, 1.0], [0.0, -6.0]], [1.0, 3.0]);
                    [x[0] + d[0], x[1] + d[1]]
                });
                (x[0] - exact[0]).abs().max((x[1] - exact[1]).abs())
            })
            .collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!((order - 1.0).abs() < 0.3, "observed order {order}");
        }
    }

    #[test]
    fn stable_however_stiff() {
        let d = increment_2(1.0, [-1e12, 0.0], [[-1e12, 0.0], [0.0, -1e12]], [1.0, 1.0]);
        assert!((d[0] + 1.0).abs() < 1e-9 && d[1] == 0.0, "{d:?}");
        assert!((increment_1(1.0, -1e12, -1e12, 1.0) + 1.0).abs() < 1e-9);
    }
}
