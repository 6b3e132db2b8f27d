//! The adaptive feed-forward BTV compensator scheduled by wheel position, speed and acceleration
//! (Sec. 7.2, (7.2)), stepped by forward Euler at its sample time.
//!
//! ```text
//! γ̂' = G·ϖ(θd)·e_b,                     ϖ = [1, cos θd, sin θd, …, cos nθd, sin nθd]ᵀ   (7.2)
//! Fcl_r = Γ(ω_d, α_d)·Φ(θd)·γ̂ + Fcl_ff,   Φ = diag(1, Φ_1, …, Φ_n),
//! Φ_k = [[cos kθd, sin kθd], [−sin kθd, cos kθd]]                                      (7.7)
//! ```
//!
//! ŵ = Φ(θd)·γ̂ is the estimate of the exosystem state w = [Td, w_1, …, w_n] and Γ is (6.32).
//!
//! **Gains.** The thesis allows a scalar g or a diagonal G (Remark 7.2). We take G diagonal with
//! one gain for the offset and one per harmonic, shared by its cos/sin pair: only then does
//! Φ·G·ϖ equal G·Dewᵀ for every θd, so that the error system (7.11) keeps its θd-free form
//! w̃' = S·w̃ + G·Dewᵀ·e_b and the LMI (7.14) applies. (Unequal gains within a pair make
//! Φ_k·diag(a, b)·ϖ_k = [a·cos² + b·sin², (b − a)·sin·cos], which turns with θd.)
//!
//! **Forward Euler (Sec. 7.3.1).** ū(k) = Γ(ω_d(k), α̂_d(k))·Φ(θd(k))·γ̂(k), then
//! γ̂(k+1) = γ̂(k) + ts·G·ϖ(θd(k))·e_b(k). In ŵ coordinates at constant speed this is
//! ŵ(k+1) = Φ(ω_d·ts)·(ŵ(k) + ts·G·Dewᵀ·e_b(k)), and Φ(ω_d·ts) = e^{S·ts} exactly: the internal
//! model rotates at the measured angle, so Euler leaves no frequency error (unlike (6.40)).
//!
//! **Order switching.** Built for n harmonics, the compensator runs the first `active_order` of
//! them; a harmonic switched off is zeroed, one switched on starts from zero (γ̂_k = 0, so its
//! contribution to Fcl_r starts at zero: no step in the command).
//!
//! α̂_d comes from the acceleration estimator (6.35), as for the LPV compensator.

use nalgebra::SVector;

use super::corner::{check_order, BrakeCorner, MAX_ORDER};
use super::lpv::AccelerationEstimator;
use super::{check_sample_time, BtvCompensator, DiscMeasurement, ForceLimit};
use crate::error::{check_finite, EmbError, Result};

/// Entries of γ̂ at the highest order: 2·MAX_ORDER + 1.
pub const MAX_STATES: usize = 2 * MAX_ORDER + 1;

/// (cos kθ, sin kθ) for k = 1..=n by angle addition from one `sin_cos`.
#[inline]
fn harmonics(angle: f64, n: usize) -> [(f64, f64); MAX_ORDER] {
    let (s1, c1) = angle.sin_cos();
    let mut out = [(0.0, 0.0); MAX_ORDER];
    let (mut c, mut s) = (c1, s1);
    for slot in out.iter_mut().take(n) {
        *slot = (c, s);
        (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
    }
    out
}

/// The AFC (7.2) with its acceleration estimator and output limits.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AfcCompensator {
    corner: BrakeCorner,
    estimator: AccelerationEstimator,
    order: usize,
    active_order: usize,
    /// [g_offset, g_1, …, g_n] (entries beyond n unused).
    gains: [f64; MAX_ORDER + 1],
    sample_time: f64,
    limit: ForceLimit,
    /// γ̂ = [γ_0, γ_1,1, γ_1,2, …] (entries beyond 2·active_order + 1 stay zero).
    parameters: SVector<f64, MAX_STATES>,
    last_acceleration: f64,
}

impl AfcCompensator {
    /// An AFC of `order` (1–3) harmonics at `sample_time` [s]. `gains`: one scalar g for every
    /// entry, or n + 1 values [g_offset, g_1, …, g_n] (module docs); all finite and > 0.
    /// `acceleration_bandwidth` λ [rad/s] of (6.35); Fcl_r is limited to [0, fcl_max] [N].
    pub fn new(
        corner: BrakeCorner,
        order: usize,
        gains: &[f64],
        sample_time: f64,
        acceleration_bandwidth: f64,
        fcl_max: f64,
    ) -> Result<Self> {
        check_order(order)?;
        check_sample_time(sample_time)?;
        check_finite("gain", gains)?;
        let mut g = [0.0; MAX_ORDER + 1];
        match gains.len() {
            1 => g[..=order].fill(gains[0]),
            n if n == order + 1 => g[..=order].copy_from_slice(gains),
            n => {
                return Err(EmbError::InvalidInput {
                    name: "gain",
                    reason: format!("has {n} elements; give one scalar or order + 1 = {} values [offset, harmonic 1, …]", order + 1),
                })
            }
        }
        if let Some(&bad) = g[..=order].iter().find(|&&v| v <= 0.0) {
            return Err(EmbError::InvalidParameter { name: "gain", value: bad, allowed: "> 0 for every entry [1/s]".into() });
        }
        let limit = ForceLimit::new(fcl_max)?;
        let estimator = AccelerationEstimator::new(acceleration_bandwidth, sample_time)?;
        Ok(Self {
            corner,
            estimator,
            order,
            active_order: order,
            gains: g,
            sample_time,
            limit,
            parameters: SVector::zeros(),
            last_acceleration: 0.0,
        })
    }

    pub fn order(&self) -> usize {
        self.order
    }

    pub fn active_order(&self) -> usize {
        self.active_order
    }

    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    pub fn corner(&self) -> &BrakeCorner {
        &self.corner
    }

    /// [g_offset, g_1, …, g_n].
    pub fn gains(&self) -> &[f64] {
        &self.gains[..=self.order]
    }

    /// Run the first `active` harmonics (1..=order); harmonics switched off are zeroed, harmonics
    /// switched on start from zero.
    pub fn set_active_order(&mut self, active: usize) -> Result<()> {
        if !(1..=self.order).contains(&active) {
            return Err(EmbError::InvalidParameter {
                name: "active_order",
                value: active as f64,
                allowed: format!("an integer in 1..={} (the order the compensator was built for)", self.order),
            });
        }
        for i in 2 * active + 1..MAX_STATES {
            self.parameters[i] = 0.0;
        }
        self.active_order = active;
        Ok(())
    }

    /// ū(k) = Γ·Φ(θd)·γ̂ [N] from e_b(k) [N·m] for a known (θd [rad], ω_d [rad/s], α_d [rad/s²]),
    /// then γ̂ to k + 1 (forward Euler of (7.2)); no limits.
    #[inline]
    pub fn step_scheduled(&mut self, brake_torque_error: f64, disc_angle: f64, wheel_speed: f64, wheel_acceleration: f64) -> f64 {
        self.last_acceleration = wheel_acceleration;
        let n = self.active_order;
        let trig = harmonics(disc_angle, n);
        let c = &self.corner;
        let p = &mut self.parameters;
        let step = self.sample_time * brake_torque_error;
        let mut u = c.gamma_offset() * p[0]; // ŵ_0 = γ̂_0
        p[0] += step * self.gains[0];
        for (k, &(cos, sin)) in trig.iter().enumerate().take(n) {
            let i = 2 * k + 1;
            let (a, b) = (p[i], p[i + 1]);
            let [g1, g2] = c.gamma_block(k + 1, wheel_speed, wheel_acceleration);
            u += g1 * (cos * a + sin * b) + g2 * (cos * b - sin * a); // Γ_k·Φ_k·γ̂_k (7.7)
            let gain = step * self.gains[k + 1];
            p[i] += gain * cos; // (7.2)
            p[i + 1] += gain * sin;
        }
        u
    }

    /// Fcl_r(k) [N] from the measured brake torque [N·m], its reference [N·m], the disc angle
    /// [rad] and the measured wheel speed [rad/s], with α̂_d from (6.35); limited to [0, Fcl_max].
    #[inline]
    pub fn step_measured(&mut self, measured_brake_torque: f64, torque_reference: f64, disc_angle: f64, wheel_speed: f64) -> f64 {
        let acceleration = self.estimator.step(wheel_speed);
        let u = self.step_scheduled(measured_brake_torque - torque_reference, disc_angle, wheel_speed, acceleration); // (6.12)
        self.limit.apply(u + self.corner.feed_forward(torque_reference)) // (7.2)
    }

    /// γ̂ (length 2n + 1).
    pub fn parameters(&self) -> &[f64] {
        &self.parameters.as_slice()[..2 * self.order + 1]
    }

    /// ŵ = Φ(θd)·γ̂ (7.7) at `disc_angle` [rad] (length 2n + 1).
    pub fn estimate(&self, disc_angle: f64) -> Vec<f64> {
        let p = &self.parameters;
        let mut w = vec![p[0]];
        for (k, &(cos, sin)) in harmonics(disc_angle, self.order).iter().enumerate().take(self.order) {
            let (a, b) = (p[2 * k + 1], p[2 * k + 2]);
            w.push(cos * a + sin * b);
            w.push(cos * b - sin * a);
        }
        w
    }

    /// α_d used at the last step [rad/s²].
    pub fn acceleration_estimate(&self) -> f64 {
        self.last_acceleration
    }

    /// Steps at which Fcl_r was limited to [0, Fcl_max].
    pub fn saturated_steps(&self) -> u64 {
        self.limit.saturated_steps()
    }

    /// Zero γ̂ and restart the estimator (the active order is kept).
    pub fn reset(&mut self) {
        self.parameters = SVector::zeros();
        self.estimator.reset();
        self.last_acceleration = 0.0;
        self.limit.reset();
    }
}

impl BtvCompensator for AfcCompensator {
    #[inline]
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc: &DiscMeasurement) -> f64 {
        self.step_measured(measured_brake_torque, torque_reference, disc.angle, disc.speed)
    }

    fn reset(&mut self) {
        AfcCompensator::reset(self);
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
        BrakeCorner::new(&p, 150.0, 0.9 * 0.607, 0.127, kp, kd).unwrap()
    }

    #[test]
    fn harmonics_match_direct_evaluation() {
        for angle in [0.0, 0.3, -2.0, 751.3] {
            for (k, (c, s)) in harmonics(angle, 3).iter().enumerate() {
                let kf = (k + 1) as f64;
                assert!((c - (kf * angle).cos()).abs() < 1e-12 && (s - (kf * angle).sin()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn step_follows_the_adaptive_law_and_feed_forward() {
        // Independent evaluation of (7.2) with Γ from the corner's full row vector.
        let c = corner();
        let mut afc = AfcCompensator::new(c, 2, &[3.0, 2.0, 1.5], 4e-3, 10.0, 30e3).unwrap();
        let mut gamma = [0.0f64; 5];
        let g = [3.0, 2.0, 2.0, 1.5, 1.5];
        for k in 0..40 {
            let (e, th, w, a) = (10.0 * (0.7 * k as f64).cos() + 3.0, 0.2 * k as f64, 31.4, -2.0);
            let row = c.gamma::<5>(w, a);
            let varpi = [1.0, th.cos(), th.sin(), (2.0 * th).cos(), (2.0 * th).sin()];
            let what = [
                gamma[0],
                varpi[1] * gamma[1] + varpi[2] * gamma[2],
                -varpi[2] * gamma[1] + varpi[1] * gamma[2],
                varpi[3] * gamma[3] + varpi[4] * gamma[4],
                -varpi[4] * gamma[3] + varpi[3] * gamma[4],
            ];
            let expected: f64 = (0..5).map(|i| row[i] * what[i]).sum();
            let u = afc.step_scheduled(e, th, w, a);
            assert!((u - expected).abs() < 1e-9 * (1.0 + expected.abs()), "step {k}: {u} vs {expected}");
            for i in 0..5 {
                gamma[i] += 4e-3 * g[i] * varpi[i] * e;
            }
            assert!(afc.parameters().iter().zip(&gamma).all(|(a, b)| (a - b).abs() < 1e-12));
        }
        // Φ·ϖ = Dewᵀ: the estimate at the regressor's own angle after one step from zero.
        let mut fresh = AfcCompensator::new(c, 2, &[1.0], 1.0e-2, 10.0, 30e3).unwrap();
        fresh.step_scheduled(100.0, 0.8, 31.4, 0.0);
        let w = fresh.estimate(0.8);
        assert!((w[0] - 1.0).abs() < 1e-12 && (w[1] - 1.0).abs() < 1e-12 && w[2].abs() < 1e-12);
        assert!((w[3] - 1.0).abs() < 1e-12 && w[4].abs() < 1e-12);
    }

    #[test]
    fn order_switching_zeroes_and_restarts_harmonics() {
        let mut afc = AfcCompensator::new(corner(), 3, &[3.0], 4e-3, 10.0, 30e3).unwrap();
        for k in 0..100 {
            afc.step_measured(170.0 + 5.0 * (0.1 * k as f64).sin(), 150.0, 0.1 * k as f64, 25.0);
        }
        assert!(afc.parameters()[5..].iter().all(|v| v.abs() > 0.0));
        afc.set_active_order(1).unwrap();
        assert!(afc.parameters()[3..].iter().all(|&v| v == 0.0));
        let before = afc.parameters()[..3].to_vec();
        afc.step_measured(150.0, 150.0, 0.0, 25.0);
        assert_eq!(afc.parameters()[..3], before[..]); // e_b = 0: nothing adapts
        assert!(afc.set_active_order(4).unwrap_err().to_string().contains("active_order"));
        assert!(afc.set_active_order(0).is_err());
    }

    #[test]
    fn output_is_limited_and_counted() {
        let mut afc = AfcCompensator::new(corner(), 1, &[1e6], 4e-3, 10.0, 30e3).unwrap();
        for _ in 0..50 {
            let f = afc.step_measured(0.0, 150.0, 0.0, 10.0);
            assert!((0.0..=30e3).contains(&f));
        }
        assert!(afc.saturated_steps() > 0);
        afc.reset();
        assert_eq!(afc.saturated_steps(), 0);
        assert!(afc.parameters().iter().all(|&v| v == 0.0));
    }

    #[test]
    fn cancels_the_compensated_harmonics_on_the_linear_rig() {
        // 7 Hz, order 2 at 250 Hz on the design model with μ̂ = 0.9·μ: harmonics 1–2 and the offset
        // vanish at the samples, harmonic 3 passes (|S(3ω)| ≈ 1).
        use super::super::linear_emb::LinearEmb;
        use super::super::rig::{simulate_rig, EmbModel, JudderRig, RigTiming};
        use super::super::Compensator;
        use crate::judder::disc::{BtvScaling, Dynamometer, FourierBtv, WheelSpeedProfile};
        let p = EmbParams::optimised();
        let c = corner();
        let ts = 4e-3;
        let btv = FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap();
        let wheel = WheelSpeedProfile::Constant { speed: std::f64::consts::TAU * 7.0 };
        let dyno = Dynamometer::new(p, btv, BtvScaling::Fixed, 0.607, 0.127, 0.0, wheel, 0.0, 0.0, 0).unwrap();
        let emb = EmbModel::Linear(LinearEmb::new(p, c.kp, c.kd, c.k_bar, ts, c.feed_forward(150.0)).unwrap());
        let afc = Compensator::Afc(AfcCompensator::new(c, 2, &[3.0], ts, 10.0, p.fcl_max).unwrap());
        let timing = RigTiming { compensator_period: ts, record_period: ts };
        let rig = JudderRig::new(emb, dyno, Some(afc), 150.0, 0.9 * 0.607, timing, true).unwrap();
        let out = simulate_rig(rig, 12.0).unwrap();
        let (tail, angle) = (&out.column("brake_torque_error").unwrap()[2000..3000], &out.column("disc_angle").unwrap()[2000..3000]);
        let fit = |k: f64, f: fn(f64) -> f64| 2.0 * tail.iter().zip(angle).map(|(e, a)| e * f(k * a)).sum::<f64>() / tail.len() as f64;
        let amplitude = |k: f64| fit(k, f64::cos).hypot(fit(k, f64::sin));
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        assert!(mean.abs() < 0.01 && amplitude(1.0) < 0.01 && amplitude(2.0) < 0.01, "{mean} {} {}", amplitude(1.0), amplitude(2.0));
        assert!((amplitude(3.0) - 2.0).abs() < 0.1, "{}", amplitude(3.0));
    }

    #[test]
    fn bad_inputs_are_named() {
        let c = corner();
        let err = AfcCompensator::new(c, 2, &[1.0, 2.0], 4e-3, 10.0, 30e3).unwrap_err().to_string();
        assert!(err.contains("gain") && err.contains("order + 1 = 3"), "{err}");
        assert!(AfcCompensator::new(c, 1, &[-1.0], 4e-3, 10.0, 30e3).unwrap_err().to_string().contains("gain"));
        assert!(AfcCompensator::new(c, 1, &[f64::NAN], 4e-3, 10.0, 30e3).unwrap_err().to_string().contains("gain"));
        assert!(AfcCompensator::new(c, 0, &[1.0], 4e-3, 10.0, 30e3).unwrap_err().to_string().contains("order"));
        assert!(AfcCompensator::new(c, 1, &[1.0], 0.0, 10.0, 30e3).unwrap_err().to_string().contains("sample_time"));
        assert!(AfcCompensator::new(c, 1, &[1.0], 4e-3, 300.0, 30e3).unwrap_err().to_string().contains("acceleration_bandwidth"));
    }
}
