//! The LPV brake-torque-variation compensator scheduled by wheel speed and acceleration (6.33),
//! its wheel-acceleration estimator (6.35) and its run-time discretisations (6.39)–(6.41).
//!
//! Compensator (6.33), observer driven by ū in x̄ coordinates (docs/modelling/readings.md#observer-input):
//!
//! ```text
//! x̂' = A·x̂ + Bu·ū + Lx·(C·x̂ + Dew·ŵ − e_b)
//! ŵ' = S(ω_d)·ŵ + Lw·(C·x̂ + Dew·ŵ − e_b)
//! ū  = Kx·x̂ + (Γ(ω_d, α_d) − Kx·Π(ω_d))·ŵ,     Fcl_r = ū + Fcl_ff(Tb_r)
//! ```
//!
//! i.e. x_c' = Ac(ω_d, α_d)·x_c + Bc·e_b, ū = Cc(ω_d, α_d)·x_c with x_c = [x̂, ŵ] of size
//! D = 2n + 3. Kx (LQR, (6.37)) and L = [Lx; Lw] (LMI, (6.38)) are designed in Python.
//!
//! Every step rebuilds Ac, Cc from (ω_d, α̂_d) and discretises them: forward Euler (6.40)
//! x(k+1) = (I + ts·Ac)·x + ts·Bc·e_b, or Tustin (6.41) in its balanced form
//! Ad = (I + h·Ac)M⁻¹, Bd = √ts·M⁻¹Bc, Cd = √ts·Cc·M⁻¹, Dd = h·Cc·M⁻¹Bc with M = I − h·Ac,
//! h = ts/2. Tustin is evaluated without forming M⁻¹: one LU of M (partial pivoting, on the
//! stack) solves M·[v, b] = [x, Bc]; then ū = Cc·(√ts·v + h·b·e_b) and, since (I + hAc)M⁻¹ =
//! 2M⁻¹ − I, x(k+1) = 2v − x + √ts·b·e_b.
//!
//! The acceleration estimator (6.35), ω̂' = α̂ + l1·(ω̂ − ω_d), α̂' = l2·(ω̂ − ω_d), has a double
//! pole at −λ (l1 = −2λ, l2 = −λ²) and is stepped by forward Euler, which is exact for a
//! constant acceleration (a sampled ramp is the Euler solution of ω̇ = α), so α̂ → α_d with no
//! bias on a ramp.

use nalgebra::{SMatrix, SVector};

use super::corner::{check_order, BrakeCorner};
use super::{check_sample_time, BtvCompensator, DiscMeasurement, ForceLimit};
use crate::error::{check_finite, EmbError, Result};

/// How the compensator is discretised at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Discretisation {
    /// (6.40).
    ForwardEuler,
    /// (6.41), balanced form.
    Tustin,
    /// (6.41) with each harmonic's scheduling speed prewarped (beyond the thesis): Tustin maps
    /// s = jΩ to the unit circle at 2·atan(Ω·ts/2) instead of Ω·ts, so the literal (6.41) puts the
    /// internal model of harmonic k slightly below k·ω_d (0.07 rad/s at 15 Hz and 1 ms) and leaves
    /// a small steady residual; prewarping removes it.
    TustinPrewarped,
}

/// The designed gains: Kx (1×2) and the observer gain L = [Lx; Lw] (length 2n + 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LpvGains {
    pub kx: [f64; 2],
    pub observer: Vec<f64>,
}

/// Solve M·X = R (D×D, D×2) by Gaussian elimination with partial pivoting; None if singular.
#[inline]
fn solve2<const D: usize>(mut m: SMatrix<f64, D, D>, mut r: SMatrix<f64, D, 2>) -> Option<SMatrix<f64, D, 2>> {
    for col in 0..D {
        let mut pivot = col;
        let mut best = m[(col, col)].abs();
        for row in col + 1..D {
            let v = m[(row, col)].abs();
            if v > best {
                best = v;
                pivot = row;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        if pivot != col {
            m.swap_rows(col, pivot);
            r.swap_rows(col, pivot);
        }
        let inv = 1.0 / m[(col, col)];
        for row in col + 1..D {
            let factor = m[(row, col)] * inv;
            if factor != 0.0 {
                for j in col + 1..D {
                    m[(row, j)] -= factor * m[(col, j)];
                }
                r[(row, 0)] -= factor * r[(col, 0)];
                r[(row, 1)] -= factor * r[(col, 1)];
            }
        }
    }
    for col in (0..D).rev() {
        let inv = 1.0 / m[(col, col)];
        for j in 0..2 {
            let mut v = r[(col, j)];
            for k in col + 1..D {
                v -= m[(col, k)] * r[(k, j)];
            }
            r[(col, j)] = v * inv;
        }
    }
    Some(r)
}

/// One order of the compensator: D = 2n + 3 states, W = 2n + 1 exosystem states.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LpvCore<const D: usize, const W: usize> {
    corner: BrakeCorner,
    kx: SMatrix<f64, 1, 2>,
    /// Ac without its scheduled parts (S(ω_d) and Bu·(Γ − Kx·Π)).
    base: SMatrix<f64, D, D>,
    bc: SVector<f64, D>,
    method: Discretisation,
    ts: f64,
    sqrt_ts: f64,
    state: SVector<f64, D>,
    /// [x̂, ŵ] after the last step (the continuous compensator's state).
    estimate: SVector<f64, D>,
}

impl<const D: usize, const W: usize> LpvCore<D, W> {
    fn new(corner: BrakeCorner, kx: [f64; 2], observer: &[f64], method: Discretisation, ts: f64) -> Self {
        let kx = SMatrix::<f64, 1, 2>::new(kx[0], kx[1]);
        let l = SVector::<f64, D>::from_column_slice(observer);
        let (a, bu, c, dew) = (corner.a(), corner.bu(), corner.c(), corner.dew::<W>());
        let lx = l.fixed_rows::<2>(0).into_owned();
        let lw = l.fixed_rows::<W>(2).into_owned();
        let mut base = SMatrix::<f64, D, D>::zeros();
        base.fixed_view_mut::<2, 2>(0, 0).copy_from(&(a + lx * c + bu * kx));
        base.fixed_view_mut::<2, W>(0, 2).copy_from(&(lx * dew));
        base.fixed_view_mut::<W, 2>(2, 0).copy_from(&(lw * c));
        base.fixed_view_mut::<W, W>(2, 2).copy_from(&(lw * dew));
        Self {
            corner,
            kx,
            base,
            bc: -l,
            method,
            ts,
            sqrt_ts: ts.sqrt(),
            state: SVector::zeros(),
            estimate: SVector::zeros(),
        }
    }

    /// The (speed, acceleration) that schedules harmonic block k: (ω_d, α_d), or for
    /// [`Discretisation::TustinPrewarped`] ω_k = 2/(k·ts)·tan(k·ω_d·ts/2) (so that Tustin maps
    /// the block's internal model exactly onto e^{±j·k·ω_d·ts}) with α_k = dω_k/dt.
    #[inline]
    fn block_schedule(&self, k: usize, wheel_speed: f64, wheel_acceleration: f64) -> (f64, f64) {
        match self.method {
            Discretisation::TustinPrewarped => {
                let kf = k as f64;
                // Below Nyquist by a margin; beyond it no discretisation can follow the harmonic.
                let x = (0.5 * kf * wheel_speed * self.ts).clamp(-1.5, 1.5);
                let t = x.tan();
                (2.0 * t / (kf * self.ts), wheel_acceleration * (1.0 + t * t))
            }
            _ => (wheel_speed, wheel_acceleration),
        }
    }

    /// (Ac, Cc) at (ω_d, α_d): Ac = base + S(ω_d) in the ŵ block + Bu·(Γ − Kx·Π) in row 2,
    /// Cc = [Kx, Γ − Kx·Π] (6.33).
    #[inline]
    fn matrices(&self, wheel_speed: f64, wheel_acceleration: f64) -> (SMatrix<f64, D, D>, SMatrix<f64, 1, D>) {
        let c = &self.corner;
        let (k0, k1) = (self.kx[0], self.kx[1]);
        let bu1 = c.kp / c.k_bar;
        let mut ac = self.base;
        let mut cc = SMatrix::<f64, 1, D>::zeros();
        cc[0] = k0;
        cc[1] = k1;
        let offset = c.gamma_offset() - k0 * c.pi_offset();
        cc[2] = offset;
        ac[(1, 2)] += bu1 * offset;
        for k in 1..=W / 2 {
            let (speed, acceleration) = self.block_schedule(k, wheel_speed, wheel_acceleration);
            let p = c.pi_block(k, speed);
            let g = c.gamma_block(k, speed, acceleration);
            let i = 2 + 2 * k - 1;
            let f1 = g[0] - (k0 * p[0][0] + k1 * p[1][0]);
            let f2 = g[1] - (k0 * p[0][1] + k1 * p[1][1]);
            cc[i] = f1;
            cc[i + 1] = f2;
            ac[(1, i)] += bu1 * f1;
            ac[(1, i + 1)] += bu1 * f2;
            let w = k as f64 * speed;
            ac[(i, i + 1)] += w; // S_k (6.8)
            ac[(i + 1, i)] -= w;
        }
        (ac, cc)
    }

    /// One step: ū(k) from e_b(k), state to k + 1.
    #[inline]
    fn step(&mut self, error: f64, wheel_speed: f64, wheel_acceleration: f64) -> f64 {
        let (ac, cc) = self.matrices(wheel_speed, wheel_acceleration);
        match self.method {
            Discretisation::ForwardEuler => {
                // (6.40)
                self.estimate = self.state;
                let u = (cc * self.state)[0];
                self.state += self.ts * (ac * self.state + self.bc * error);
                u
            }
            Discretisation::Tustin | Discretisation::TustinPrewarped => {
                // (6.41), balanced form (module docs).
                let h = 0.5 * self.ts;
                let m = SMatrix::<f64, D, D>::identity() - h * ac;
                let mut rhs = SMatrix::<f64, D, 2>::zeros();
                rhs.set_column(0, &self.state);
                rhs.set_column(1, &self.bc);
                let Some(sol) = solve2(m, rhs) else {
                    return f64::NAN;
                };
                let (v, b) = (sol.column(0).into_owned(), sol.column(1).into_owned());
                self.estimate = self.sqrt_ts * v + h * error * b;
                let u = (cc * self.estimate)[0];
                self.state = 2.0 * v - self.state + self.sqrt_ts * error * b;
                u
            }
        }
    }

    /// (Ad, Bd, Cd, Dd) of the chosen discretisation at (ω_d, α_d).
    fn discrete(&self, wheel_speed: f64, wheel_acceleration: f64) -> (SMatrix<f64, D, D>, SVector<f64, D>, SMatrix<f64, 1, D>, f64) {
        let (ac, cc) = self.matrices(wheel_speed, wheel_acceleration);
        let identity = SMatrix::<f64, D, D>::identity();
        match self.method {
            Discretisation::ForwardEuler => (identity + self.ts * ac, self.ts * self.bc, cc, 0.0),
            Discretisation::Tustin | Discretisation::TustinPrewarped => {
                let h = 0.5 * self.ts;
                let inv = (identity - h * ac).try_inverse().unwrap_or(identity * f64::NAN);
                let ad = (identity + h * ac) * inv;
                let bd = self.sqrt_ts * inv * self.bc;
                let cd = self.sqrt_ts * cc * inv;
                let dd = h * (cc * inv * self.bc)[0];
                (ad, bd, cd, dd)
            }
        }
    }

    fn reset(&mut self) {
        self.state = SVector::zeros();
        self.estimate = SVector::zeros();
    }
}

/// Orders 1–3 as fixed-size cores (enum dispatch).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum LpvOrder {
    First(LpvCore<5, 3>),
    Second(LpvCore<7, 5>),
    Third(LpvCore<9, 7>),
}

macro_rules! each_order {
    ($self:expr, $core:ident => $body:expr) => {
        match $self {
            LpvOrder::First($core) => $body,
            LpvOrder::Second($core) => $body,
            LpvOrder::Third($core) => $body,
        }
    };
}

/// A matrix as row-major values with its shape (for bindings and analysis).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DenseMatrix {
    pub rows: usize,
    pub cols: usize,
    pub values: Vec<f64>,
}

impl DenseMatrix {
    pub fn of<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Self {
        let mut values = Vec::with_capacity(R * C);
        for i in 0..R {
            for j in 0..C {
                values.push(m[(i, j)]);
            }
        }
        Self { rows: R, cols: C, values }
    }
}

/// The acceleration estimator (6.35), forward Euler, double pole at −λ.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AccelerationEstimator {
    pub bandwidth: f64,
    ts: f64,
    speed: f64,
    acceleration: f64,
    started: bool,
}

impl AccelerationEstimator {
    pub fn new(bandwidth: f64, ts: f64) -> Result<Self> {
        // Forward Euler of the double pole −λ is stable for λ·ts < 1 (and non-oscillating).
        if !(bandwidth.is_finite() && bandwidth > 0.0 && bandwidth * ts < 1.0) {
            return Err(EmbError::InvalidParameter {
                name: "acceleration_bandwidth",
                value: bandwidth,
                allowed: format!("finite, > 0 and < 1/sample_time = {:.1} [rad/s]", 1.0 / ts),
            });
        }
        Ok(Self { bandwidth, ts, speed: 0.0, acceleration: 0.0, started: false })
    }

    /// α̂(k) from the speed measured at k (the estimate before this sample's correction; the
    /// first sample initialises ω̂ = ω_d, α̂ = 0).
    #[inline]
    pub fn step(&mut self, wheel_speed: f64) -> f64 {
        if !self.started {
            self.speed = wheel_speed;
            self.acceleration = 0.0;
            self.started = true;
        }
        let out = self.acceleration;
        let lambda = self.bandwidth;
        let error = self.speed - wheel_speed;
        // (6.35) with Lω = [−2λ, −λ²]
        let speed = self.speed + self.ts * (self.acceleration - 2.0 * lambda * error);
        self.acceleration -= self.ts * lambda * lambda * error;
        self.speed = speed;
        out
    }

    pub fn estimate(&self) -> (f64, f64) {
        (self.speed, self.acceleration)
    }

    pub fn reset(&mut self) {
        self.started = false;
        self.speed = 0.0;
        self.acceleration = 0.0;
    }
}

/// The LPV compensator with its acceleration estimator and output limits.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LpvCompensator {
    core: LpvOrder,
    corner: BrakeCorner,
    estimator: AccelerationEstimator,
    order: usize,
    method: Discretisation,
    sample_time: f64,
    limit: ForceLimit,
    last_acceleration: f64,
}

impl LpvCompensator {
    /// A compensator of `order` (1–3) at `sample_time` [s]; `acceleration_bandwidth` λ [rad/s]
    /// of (6.35); the output Fcl_r is limited to [0, fcl_max] [N].
    pub fn new(
        corner: BrakeCorner,
        order: usize,
        gains: &LpvGains,
        method: Discretisation,
        sample_time: f64,
        acceleration_bandwidth: f64,
        fcl_max: f64,
    ) -> Result<Self> {
        check_order(order)?;
        check_sample_time(sample_time)?;
        check_finite("kx", &gains.kx)?;
        check_finite("observer_gain", &gains.observer)?;
        let d = 2 * order + 3;
        if gains.observer.len() != d {
            return Err(EmbError::InvalidInput {
                name: "observer_gain",
                reason: format!("has {} elements; order {order} needs 2·order + 3 = {d}", gains.observer.len()),
            });
        }
        let limit = ForceLimit::new(fcl_max)?;
        let estimator = AccelerationEstimator::new(acceleration_bandwidth, sample_time)?;
        let (kx, l) = (gains.kx, gains.observer.as_slice());
        let core = match order {
            1 => LpvOrder::First(LpvCore::new(corner, kx, l, method, sample_time)),
            2 => LpvOrder::Second(LpvCore::new(corner, kx, l, method, sample_time)),
            _ => LpvOrder::Third(LpvCore::new(corner, kx, l, method, sample_time)),
        };
        Ok(Self { core, corner, estimator, order, method, sample_time, limit, last_acceleration: 0.0 })
    }

    pub fn order(&self) -> usize {
        self.order
    }

    pub fn method(&self) -> Discretisation {
        self.method
    }

    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    pub fn corner(&self) -> &BrakeCorner {
        &self.corner
    }

    /// ū(k) = Cd·x + Dd·e_b with the state advanced to k + 1, for a known (ω_d, α_d) [N].
    #[inline]
    pub fn step_scheduled(&mut self, brake_torque_error: f64, wheel_speed: f64, wheel_acceleration: f64) -> f64 {
        self.last_acceleration = wheel_acceleration;
        each_order!(&mut self.core, c => c.step(brake_torque_error, wheel_speed, wheel_acceleration))
    }

    /// Fcl_r(k) [N] from the measured brake torque [N·m], its reference [N·m] and the measured
    /// wheel speed [rad/s], with α̂_d from the estimator (6.35); limited to [0, Fcl_max].
    #[inline]
    pub fn step_measured(&mut self, measured_brake_torque: f64, torque_reference: f64, wheel_speed: f64) -> f64 {
        let acceleration = self.estimator.step(wheel_speed);
        let u = self.step_scheduled(measured_brake_torque - torque_reference, wheel_speed, acceleration); // (6.12)
        self.limit.apply(u + self.corner.feed_forward(torque_reference)) // (6.33)
    }

    /// α_d used at the last step [rad/s²].
    pub fn acceleration_estimate(&self) -> f64 {
        self.last_acceleration
    }

    /// [x̂, ŵ] (the continuous compensator's state) at the last step.
    pub fn estimate(&self) -> Vec<f64> {
        each_order!(&self.core, c => c.estimate.as_slice().to_vec())
    }

    /// Steps at which Fcl_r was limited to [0, Fcl_max].
    pub fn saturated_steps(&self) -> u64 {
        self.limit.saturated_steps()
    }

    /// (Ac, Bc, Cc) of (6.33) at (ω_d, α_d).
    pub fn continuous_matrices(&self, wheel_speed: f64, wheel_acceleration: f64) -> (DenseMatrix, DenseMatrix, DenseMatrix) {
        each_order!(&self.core, c => {
            let (ac, cc) = c.matrices(wheel_speed, wheel_acceleration);
            (DenseMatrix::of(&ac), DenseMatrix::of(&c.bc), DenseMatrix::of(&cc))
        })
    }

    /// (Ad, Bd, Cd, Dd) of (6.40) or (6.41) at (ω_d, α_d).
    pub fn discrete_matrices(&self, wheel_speed: f64, wheel_acceleration: f64) -> (DenseMatrix, DenseMatrix, DenseMatrix, f64) {
        each_order!(&self.core, c => {
            let (ad, bd, cd, dd) = c.discrete(wheel_speed, wheel_acceleration);
            (DenseMatrix::of(&ad), DenseMatrix::of(&bd), DenseMatrix::of(&cd), dd)
        })
    }

    pub fn reset(&mut self) {
        each_order!(&mut self.core, c => c.reset());
        self.estimator.reset();
        self.last_acceleration = 0.0;
        self.limit.reset();
    }
}

impl BtvCompensator for LpvCompensator {
    #[inline]
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc: &DiscMeasurement) -> f64 {
        self.step_measured(measured_brake_torque, torque_reference, disc.speed)
    }

    fn reset(&mut self) {
        LpvCompensator::reset(self);
    }

    fn feed_forward(&self, torque_reference: f64) -> f64 {
        self.corner.feed_forward(torque_reference)
    }

    fn wheel_acceleration(&self) -> f64 {
        self.last_acceleration
    }
}

#[cfg(test)]
mod tests {
    use super::super::corner::closed_loop_gains;
    use super::*;
    use crate::params::EmbParams;

    fn corner() -> BrakeCorner {
        let p = EmbParams::optimised();
        let (kp, kd) = closed_loop_gains(&p, 2.0, 4.0, 50.0, -0.006872).unwrap();
        BrakeCorner::new(&p, 100.0, 0.9 * 0.607, 0.127, kp, kd).unwrap()
    }

    /// The Python design (Q = I, R = 1, Bw = Dw = 1, 0.5–10 Hz), rounded: σ ≈ 0.5 s⁻¹.
    fn gains(order: usize) -> LpvGains {
        let observer = match order {
            1 => vec![-2.0e-4, -1.1e-3, -1.0, -0.9986, -5.28e-2],
            2 => vec![-1.0e-4, -1.2e-3, -1.0, -0.9995, -3.16e-2, -0.9989, -4.75e-2],
            _ => vec![0.0, -3.2e-3, -1.0, -0.9996, -2.66e-2, -0.9995, -3.08e-2, -0.9988, -4.82e-2],
        };
        LpvGains { kx: [-0.00331987, -0.07049022], observer }
    }

    #[test]
    fn solver_matches_nalgebra() {
        let m = SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { 4.0 + i as f64 } else { (i as f64 - 2.0 * j as f64) * 0.3 });
        let r = SMatrix::<f64, 4, 2>::from_fn(|i, j| (i + 3 * j) as f64 - 1.5);
        let x = solve2(m, r).unwrap();
        assert!((m * x - r).amax() < 1e-12);
        assert!(solve2(SMatrix::<f64, 3, 3>::zeros(), SMatrix::<f64, 3, 2>::zeros()).is_none());
    }

    #[test]
    fn tustin_step_equals_the_printed_matrices() {
        // The balanced-form step must reproduce (6.41)'s Ad, Bd, Cd, Dd exactly.
        for order in 1..=3 {
            let mut a = LpvCompensator::new(corner(), order, &gains(order), Discretisation::Tustin, 1e-3, 10.0, 30e3).unwrap();
            let b = a.clone();
            let (w, al) = (31.4, -2.0);
            let (ad, bd, cd, dd) = b.discrete_matrices(w, al);
            let d = ad.rows;
            let mut x = vec![0.0; d];
            for k in 0..50 {
                let e = (0.3 * k as f64).sin() * 10.0;
                let u = a.step_scheduled(e, w, al);
                let expected: f64 = (0..d).map(|j| cd.values[j] * x[j]).sum::<f64>() + dd * e;
                assert!((u - expected).abs() < 1e-9 * (1.0 + expected.abs()), "order {order} step {k}: {u} vs {expected}");
                x = (0..d).map(|i| (0..d).map(|j| ad.values[i * d + j] * x[j]).sum::<f64>() + bd.values[i] * e).collect();
            }
        }
    }

    #[test]
    fn euler_step_equals_its_matrices() {
        let mut a = LpvCompensator::new(corner(), 2, &gains(2), Discretisation::ForwardEuler, 1e-4, 10.0, 30e3).unwrap();
        let (ad, bd, cd, dd) = a.discrete_matrices(20.0, 0.0);
        assert_eq!(dd, 0.0);
        let d = ad.rows;
        let mut x = vec![0.0; d];
        for k in 0..20 {
            let e = 5.0 + k as f64;
            let u = a.step_scheduled(e, 20.0, 0.0);
            let expected: f64 = (0..d).map(|j| cd.values[j] * x[j]).sum();
            assert!((u - expected).abs() < 1e-12 * (1.0 + expected.abs()));
            x = (0..d).map(|i| (0..d).map(|j| ad.values[i * d + j] * x[j]).sum::<f64>() + bd.values[i] * e).collect();
        }
    }

    #[test]
    fn estimator_recovers_a_constant_deceleration() {
        let mut est = AccelerationEstimator::new(10.0, 1e-3).unwrap();
        let mut last = 0.0;
        for k in 0..3000 {
            last = est.step(37.7 - 2.0 * k as f64 * 1e-3);
        }
        assert!((last + 2.0).abs() < 1e-6, "{last}");
        assert!(AccelerationEstimator::new(2000.0, 1e-3).is_err());
    }

    #[test]
    fn bad_gains_and_orders_are_named() {
        let err = LpvCompensator::new(corner(), 4, &gains(3), Discretisation::Tustin, 1e-3, 10.0, 30e3).unwrap_err().to_string();
        assert!(err.contains("order"), "{err}");
        let err = LpvCompensator::new(corner(), 2, &gains(1), Discretisation::Tustin, 1e-3, 10.0, 30e3).unwrap_err().to_string();
        assert!(err.contains("observer_gain"), "{err}");
        let mut g = gains(1);
        g.kx[1] = f64::NAN;
        let err = LpvCompensator::new(corner(), 1, &g, Discretisation::Tustin, 1e-3, 10.0, 30e3).unwrap_err().to_string();
        assert!(err.contains("kx"), "{err}");
        let err = LpvCompensator::new(corner(), 1, &gains(1), Discretisation::Tustin, 0.0, 10.0, 30e3).unwrap_err().to_string();
        assert!(err.contains("sample_time"), "{err}");
    }
}
