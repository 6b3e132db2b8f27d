//! A braked quarter vehicle on a downhill grade with production-car sensing (beyond the thesis:
//! the further work of Sec. 8.2 — no torque sensor, no disc encoder).
//!
//! Vehicle: one corner of mass `m` rolling without slip on a wheel of radius `r` and inertia `J_w`,
//! on a grade whose downhill force balances `grade_torque` at the wheel:
//!
//! ```text
//! (J_w + m·r²)·ω̇_d = T_g − Tb,    Tb = 2·μ·rd·Fcl + Tbtv(θd)   (3.27)
//! ```
//!
//! so the wheel speed follows the brake torque (the dynamometer of Ch. 6 imposes it instead). The
//! EMB is the closed-loop model (6.1)–(6.3) ([`LinearEmb`]), the compensator the LPV of Ch. 6 or
//! the AFC of Ch. 7.
//!
//! Sensing:
//! - [`TorqueSensing::Sensor`]: the rig's torque sensor, Tb plus Gaussian noise;
//! - [`TorqueSensing::Deceleration`]: a body accelerometer reads the specific force
//!   f = v̇ − g·sin β = −F_b/m (F_b the road's braking force on the tyre), plus bias and noise,
//!   through a first-order low-pass; the estimate is T̂b = −m·r·f̃. It neglects the wheel's own
//!   inertia: r·F_b = Tb + J_w·ω̇_d, a gain error of J_w/(J_w + m·r²) on the torque variation;
//! - [`SpeedSensing::Ideal`]: ω_d plus Gaussian noise;
//! - [`SpeedSensing::ToneWheel`]: an ABS tone wheel with `teeth` teeth whose edges sit at
//!   (2π/teeth)·(j + ε_j), ε_j a fixed per-tooth pitch error (Gaussian, seeded); the speed is
//!   the nominal pitch over the time between the last two edges, held between edges (edge times
//!   interpolated within a sample). The integral of this speed is the encoder-less disc angle;
//! - a constant speed-sensor bias [rad/s] may be added to either speed;
//! - [`AngleSensing::Encoder`]: the compensator sees the true disc angle θd;
//!   [`AngleSensing::Integrated`]: it sees ∫ measured speed dt (forward Euler at the sample time,
//!   from the true initial angle), which drifts: by the bias times the time, and with pitch errors
//!   by a fixed amount per revolution (the reciprocal-time speed over-weights short pitches:
//!   Σ_j Δt_j/Δt_{j−1} ≥ teeth over a revolution, about 3σ² of a pitch per tooth).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::compensation::Compensation;
use super::disc::FourierBtv;
use super::linear_emb::LinearEmb;
use super::{Compensator, DiscMeasurement};
use crate::error::{EmbError, Result};
use crate::sim::columns::Columns;
use crate::sim::resources::Poll;
use crate::sim::schedule::{Scheduler, System};
use crate::sim::sensors::gaussian;

/// Quarter-vehicle data (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QuarterVehicle {
    /// Corner mass m [kg].
    pub mass: f64,
    /// Rolling radius r [m].
    pub wheel_radius: f64,
    /// Wheel, hub and disc inertia J_w [kg·m²].
    pub wheel_inertia: f64,
    /// Downhill torque of the grade at the wheel T_g = m·g·sin β·r [N·m].
    pub grade_torque: f64,
}

impl QuarterVehicle {
    fn validate(&self) -> Result<()> {
        for (name, v, unit) in [("vehicle.mass", self.mass, "kg"), ("vehicle.wheel_radius", self.wheel_radius, "m"), ("vehicle.wheel_inertia", self.wheel_inertia, "kg·m²")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        if !self.grade_torque.is_finite() {
            return Err(EmbError::InvalidParameter { name: "vehicle.grade_torque", value: self.grade_torque, allowed: "finite [N·m]".into() });
        }
        Ok(())
    }

    /// J_w + m·r² [kg·m²].
    #[inline]
    pub fn equivalent_inertia(&self) -> f64 {
        self.wheel_inertia + self.mass * self.wheel_radius * self.wheel_radius
    }
}

/// Where the compensator's brake torque comes from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TorqueSensing {
    /// Torque sensor with Gaussian noise std [N·m].
    Sensor { noise_std: f64 },
    /// From the body accelerometer: noise std [m/s²] per sample, bias [m/s²], low-pass bandwidth [Hz].
    Deceleration { noise_std: f64, bias: f64, bandwidth: f64 },
}

/// Where the compensator's wheel speed comes from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SpeedSensing {
    /// True speed plus Gaussian noise std [rad/s].
    Ideal { noise_std: f64 },
    /// Tone wheel with `teeth` teeth and per-tooth pitch error std `pitch_error` [fraction of a pitch].
    ToneWheel { teeth: usize, pitch_error: f64 },
}

/// Where the compensator's disc angle comes from (the AFC of Ch. 7 needs it; the LPV ignores it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum AngleSensing {
    /// A disc encoder: the true θd.
    Encoder,
    /// ∫ measured wheel speed dt (module docs).
    Integrated,
}

/// What the compensator measures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sensing {
    pub torque: TorqueSensing,
    pub speed: SpeedSensing,
    /// Constant bias added to the measured wheel speed [rad/s].
    pub speed_bias: f64,
    pub angle: AngleSensing,
}

fn non_negative(name: &'static str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and ≥ 0 [{unit}]") })
    }
}

/// The tone wheel's edge timing.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct ToneWheel {
    pitch: f64,
    /// Per-tooth edge offsets ε_j [fraction of a pitch].
    offsets: Vec<f64>,
    next_edge: i64,
    last_edge_time: f64,
    speed: f64,
}

impl ToneWheel {
    fn new(teeth: usize, pitch_error: f64, rng: &mut ChaCha8Rng, angle: f64, speed: f64) -> Self {
        let offsets = (0..teeth)
            .map(|_| {
                let z: f64 = StandardNormal.sample(rng);
                (pitch_error * z).clamp(-0.45, 0.45)
            })
            .collect();
        let pitch = std::f64::consts::TAU / teeth as f64;
        let mut wheel = Self { pitch, offsets, next_edge: (angle / pitch).floor() as i64, last_edge_time: f64::NAN, speed };
        while wheel.edge(wheel.next_edge) <= angle {
            wheel.next_edge += 1;
        }
        wheel
    }

    #[inline]
    fn edge(&self, j: i64) -> f64 {
        let n = self.offsets.len() as i64;
        self.pitch * (j as f64 + self.offsets[j.rem_euclid(n) as usize])
    }

    /// Register the edges passed while the angle went from `from` to `to` over [t, t + dt].
    fn advance(&mut self, t: f64, dt: f64, from: f64, to: f64) {
        while to > from && self.edge(self.next_edge) <= to {
            let time = t + dt * (self.edge(self.next_edge) - from) / (to - from);
            if self.last_edge_time.is_finite() {
                self.speed = self.pitch / (time - self.last_edge_time);
            }
            self.last_edge_time = time;
            self.next_edge += 1;
        }
    }
}

/// The recorded columns (SI units), one row per sample. `integrated_disc_angle` is ∫ measured
/// wheel speed dt from the true initial angle [rad]; `measured_brake_torque` the torque the
/// compensator saw (sensor or estimate) [N·m]; `brake_torque_error` e_b = Tb − Tb_r with the true
/// torque (6.12).
pub const COLUMNS: [&str; 11] = [
    "time",
    "disc_angle",
    "integrated_disc_angle",
    "wheel_speed",
    "measured_wheel_speed",
    "brake_torque",
    "measured_brake_torque",
    "brake_torque_error",
    "clamp_force",
    "clamp_force_reference",
    "compensating",
];

/// Pad and disc: the BTV, true μ, rd [m].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Brake {
    pub btv: FourierBtv,
    pub mu: f64,
    pub disc_radius: f64,
}

/// The braked quarter vehicle with its EMB, compensator and sensors.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct VehicleJudder {
    vehicle: QuarterVehicle,
    brake: Brake,
    emb: LinearEmb,
    compensation: Compensation,
    compensate_from: u64,
    torque: TorqueSensing,
    /// Ideal-sensor speed noise std [rad/s] (unused with a tone wheel).
    speed_noise_std: f64,
    speed_bias: f64,
    angle_sensing: AngleSensing,
    tone_wheel: Option<ToneWheel>,
    rng: ChaCha8Rng,
    ts: f64,
    torque_reference: f64,
    time: f64,
    angle: f64,
    wheel_speed: f64,
    integrated_angle: f64,
    filtered_force: f64,
    held: Held,
}

/// What a sample sets and the vehicle step holds over the sample.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct Held {
    brake_torque: f64,
    force_reference: f64,
    measured_speed: f64,
}

/// The quarter vehicle's one task: every sample, measure, compensate and record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Sample;

impl VehicleJudder {
    /// At `initial_speed` [rad/s], disc angle 0, the EMB at rest at Fcl_ff = Tb_r/(2·μ̂·rd) (6.17).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        vehicle: QuarterVehicle,
        brake: Brake,
        emb: LinearEmb,
        compensator: Option<Compensator>,
        sensing: Sensing,
        torque_reference: f64,
        mu_hat: f64,
        fcl_max: f64,
        sample_time: f64,
        initial_speed: f64,
        seed: u64,
    ) -> Result<Self> {
        vehicle.validate()?;
        for (name, v, unit) in [("mu", brake.mu, "-"), ("disc_radius", brake.disc_radius, "m"), ("sample_time", sample_time, "s")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        let Sensing { torque, speed, speed_bias, angle: angle_sensing } = sensing;
        match torque {
            TorqueSensing::Sensor { noise_std } => non_negative("sensing.torque_noise_std", noise_std, "N·m")?,
            TorqueSensing::Deceleration { noise_std, bias, bandwidth } => {
                non_negative("sensing.accelerometer_noise_std", noise_std, "m/s²")?;
                if !bias.is_finite() {
                    return Err(EmbError::InvalidParameter { name: "sensing.accelerometer_bias", value: bias, allowed: "finite [m/s²]".into() });
                }
                if !(bandwidth.is_finite() && bandwidth > 0.0) {
                    return Err(EmbError::InvalidParameter { name: "sensing.accelerometer_bandwidth", value: bandwidth, allowed: "finite and > 0 [Hz]".into() });
                }
            }
        }
        match speed {
            SpeedSensing::Ideal { noise_std } => non_negative("sensing.speed_noise_std", noise_std, "rad/s")?,
            SpeedSensing::ToneWheel { teeth, pitch_error } => {
                if !(4..=1000).contains(&teeth) {
                    return Err(EmbError::InvalidParameter { name: "sensing.teeth", value: teeth as f64, allowed: "an integer in 4..=1000".into() });
                }
                if !(pitch_error.is_finite() && (0.0..=0.1).contains(&pitch_error)) {
                    return Err(EmbError::InvalidParameter { name: "sensing.pitch_error", value: pitch_error, allowed: "in [0, 0.1] [fraction of a pitch]".into() });
                }
            }
        }
        if !speed_bias.is_finite() {
            return Err(EmbError::InvalidParameter { name: "sensing.speed_bias", value: speed_bias, allowed: "finite [rad/s]".into() });
        }
        if !(initial_speed.is_finite() && initial_speed > 0.0) {
            return Err(EmbError::InvalidParameter { name: "initial_speed", value: initial_speed, allowed: "finite and > 0 [rad/s]".into() });
        }
        let compensation = Compensation::new(compensator, mu_hat, brake.disc_radius, fcl_max, sample_time)?;
        compensation.check_torque_reference(torque_reference)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (tone_wheel, speed_noise_std) = match speed {
            SpeedSensing::ToneWheel { teeth, pitch_error } => (Some(ToneWheel::new(teeth, pitch_error, &mut rng, 0.0, initial_speed)), 0.0),
            SpeedSensing::Ideal { noise_std } => (None, noise_std),
        };
        let force = emb.clamp_force();
        let tb = brake.btv.brake_torque(force, 0.0, brake.mu, brake.disc_radius);
        let mut sim = Self {
            vehicle,
            brake,
            emb,
            compensation,
            compensate_from: 0,
            torque,
            speed_noise_std,
            speed_bias,
            angle_sensing,
            tone_wheel,
            rng,
            ts: sample_time,
            torque_reference,
            time: 0.0,
            angle: 0.0,
            wheel_speed: initial_speed,
            integrated_angle: 0.0,
            filtered_force: 0.0,
            held: Held::default(),
        };
        sim.filtered_force = sim.specific_force(tb) + match torque {
            TorqueSensing::Deceleration { bias, .. } => bias,
            TorqueSensing::Sensor { .. } => 0.0,
        };
        Ok(sim)
    }

    /// f = −F_b/m with r·F_b = Tb + J_w·ω̇_d [m/s²].
    #[inline]
    fn specific_force(&self, brake_torque: f64) -> f64 {
        let v = &self.vehicle;
        let acceleration = (v.grade_torque - brake_torque) / v.equivalent_inertia();
        -(brake_torque + v.wheel_inertia * acceleration) / (v.mass * v.wheel_radius)
    }

    /// Simulate `steps` samples, compensating from sample `compensate_from` on (reset state).
    pub fn simulate(mut self, steps: u64, compensate_from: u64, poll: &mut Poll<'_>) -> Result<Columns> {
        self.compensate_from = compensate_from;
        let mut run = Scheduler::new(self);
        let mut out = Columns::new(&COLUMNS, run.rows_for(steps)?);
        run.run(steps, &mut out, poll)?;
        Ok(out)
    }
}

impl System for VehicleJudder {
    type Task = Sample;

    fn base_period(&self) -> f64 {
        self.ts
    }

    fn tasks(&self) -> Vec<(Sample, u64)> {
        vec![(Sample, 1)]
    }

    fn column_names(&self) -> &'static [&'static str] {
        &COLUMNS
    }

    fn rows_in(&self, periods: u64) -> u64 {
        periods
    }

    fn run_task(&mut self, _task: Sample, k: u64, _time: f64, out: &mut Columns) -> Result<()> {
        let force = self.emb.clamp_force();
        let tb = self.brake.btv.brake_torque(force, self.angle, self.brake.mu, self.brake.disc_radius); // (3.27)
        let measured_torque = match self.torque {
            TorqueSensing::Sensor { noise_std } => tb + gaussian(&mut self.rng, noise_std),
            TorqueSensing::Deceleration { noise_std, bias, bandwidth } => {
                let f = self.specific_force(tb) + bias + gaussian(&mut self.rng, noise_std);
                let a = 1.0 - (-std::f64::consts::TAU * bandwidth * self.ts).exp();
                self.filtered_force += a * (f - self.filtered_force);
                -self.vehicle.mass * self.vehicle.wheel_radius * self.filtered_force
            }
        };
        let noise = if self.tone_wheel.is_none() { gaussian(&mut self.rng, self.speed_noise_std) } else { 0.0 };
        let measured_speed = self.tone_wheel.as_ref().map_or(self.wheel_speed + noise, |w| w.speed) + self.speed_bias;
        let on = k >= self.compensate_from && self.compensation.compensator().is_some();
        let angle = match self.angle_sensing {
            AngleSensing::Encoder => self.angle,
            AngleSensing::Integrated => self.integrated_angle,
        };
        let disc = DiscMeasurement { angle, speed: measured_speed };
        let reference = self.compensation.force_reference(on, measured_torque, self.torque_reference, &disc);
        out.push(&[
            self.time,
            self.angle,
            self.integrated_angle,
            self.wheel_speed,
            measured_speed,
            tb,
            measured_torque,
            tb - self.torque_reference,
            force,
            reference,
            if on { 1.0 } else { 0.0 },
        ]);
        self.held = Held { brake_torque: tb, force_reference: reference, measured_speed };
        Ok(())
    }

    fn advance(&mut self, periods: u64, _poll: &mut Poll<'_>) -> Result<()> {
        let Held { brake_torque: tb, force_reference, measured_speed } = self.held;
        for _ in 0..periods {
            // Tb held over the sample; rolling without slip, stopping at ω_d = 0.
            let acceleration = (self.vehicle.grade_torque - tb) / self.vehicle.equivalent_inertia();
            let speed = (self.wheel_speed + self.ts * acceleration).max(0.0);
            let from = self.angle;
            self.angle += 0.5 * self.ts * (self.wheel_speed + speed);
            if let Some(w) = self.tone_wheel.as_mut() {
                w.advance(self.time, self.ts, from, self.angle);
            }
            self.integrated_angle += self.ts * measured_speed;
            self.wheel_speed = speed;
            self.emb.advance(force_reference);
            self.time += self.ts;
        }
        Ok(())
    }

    fn record(&mut self, _time: f64, _out: &mut Columns) -> Result<()> {
        Err(EmbError::InvalidInput { name: "final_row", reason: "the quarter vehicle records each sample as it takes it".into() })
    }

    fn records_at(&self, _step: u64) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::resources::never;
    use crate::judder::afc::AfcCompensator;
    use crate::judder::corner::{closed_loop_gains, BrakeCorner};
    use crate::params::EmbParams;

    fn sensing(torque: TorqueSensing, speed: SpeedSensing) -> Sensing {
        Sensing { torque, speed, speed_bias: 0.0, angle: AngleSensing::Encoder }
    }

    fn vehicle(torque: TorqueSensing, speed: SpeedSensing, grade_torque: f64) -> VehicleJudder {
        let p = EmbParams::optimised();
        let btv = FourierBtv::new(&[15.0], &[0.4]).unwrap();
        let brake = Brake { btv, mu: 0.607, disc_radius: 0.127 };
        let force = 100.0 / (2.0 * 0.607 * 0.127);
        let emb = LinearEmb::new(p, 5155.0, 241.6, 400.0, 1e-3, force).unwrap();
        let v = QuarterVehicle { mass: 400.0, wheel_radius: 0.3, wheel_inertia: 1.0, grade_torque };
        VehicleJudder::new(v, brake, emb, None, sensing(torque, speed), 100.0, 0.607, p.fcl_max, 1e-3, 31.4, 1).unwrap()
    }

    /// 7 Hz, Tb_r = 150 N·m on a balanced grade, BTV 15/5/2 N·m, an order-2 AFC (g = 3) at 250 Hz.
    fn afc_vehicle(sensing: Sensing) -> VehicleJudder {
        let p = EmbParams::optimised();
        let (kp, kd) = closed_loop_gains(&p, 2.0, 4.0, 50.0, -0.006872).unwrap();
        let corner = BrakeCorner::new(&p, 150.0, 0.9 * 0.607, 0.127, kp, kd).unwrap();
        let ts = 4e-3;
        let afc = Compensator::Afc(AfcCompensator::new(corner, 2, &[3.0], ts, 10.0, p.fcl_max).unwrap());
        let brake = Brake { btv: FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap(), mu: 0.607, disc_radius: 0.127 };
        let emb = LinearEmb::new(p, kp, kd, corner.k_bar, ts, corner.feed_forward(150.0)).unwrap();
        let v = QuarterVehicle { mass: 400.0, wheel_radius: 0.3, wheel_inertia: 1.0, grade_torque: 150.0 };
        let speed = std::f64::consts::TAU * 7.0;
        VehicleJudder::new(v, brake, emb, Some(afc), sensing, 150.0, 0.9 * 0.607, p.fcl_max, ts, speed, 3).unwrap()
    }

    fn rms(x: &[f64]) -> f64 {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn balanced_grade_holds_the_mean_speed_and_the_estimate_has_the_inertia_gain_error() {
        let sim = vehicle(TorqueSensing::Deceleration { noise_std: 0.0, bias: 0.0, bandwidth: 1e6 }, SpeedSensing::Ideal { noise_std: 0.0 }, 100.0);
        let out = sim.simulate(10_000, u64::MAX, &mut never()).unwrap();
        let last = *out.column("wheel_speed").unwrap().last().unwrap();
        assert!((last - 31.4).abs() < 0.01, "{last}");
        // T̂b − T_g = (1 − J_w/J_eq)·(Tb − T_g): the BTV seen scaled by 36/37.
        let gain = 1.0 - 1.0 / 37.0;
        for k in (1000..10_000).step_by(997) {
            let expected = 100.0 + gain * (out.column("brake_torque").unwrap()[k] - 100.0);
            assert!((out.column("measured_brake_torque").unwrap()[k] - expected).abs() < 1e-9, "{k}");
        }
    }

    #[test]
    fn tone_wheel_speed_is_exact_without_pitch_error_and_lags_half_a_pitch() {
        let sim = vehicle(TorqueSensing::Sensor { noise_std: 0.0 }, SpeedSensing::ToneWheel { teeth: 48, pitch_error: 0.0 }, 0.0);
        let out = sim.simulate(3000, u64::MAX, &mut never()).unwrap();
        // Decelerating at 100/37 rad/s²: the mean speed over the last pitch, which ended 0–1 pitch
        // (plus ≤ 1 sample) ago, exceeds the present speed by 0.5–1.5 pitch times of deceleration.
        let k = 2500;
        let pitch_time = (std::f64::consts::TAU / 48.0) / out.column("wheel_speed").unwrap()[k];
        let excess = (out.column("measured_wheel_speed").unwrap()[k] - out.column("wheel_speed").unwrap()[k]) / (pitch_time * 100.0 / 37.0);
        assert!((0.45..1.8).contains(&excess), "{excess}");
        // The integrated angle drifts by less than a pitch.
        let drift = (out.column("integrated_disc_angle").unwrap()[k] - out.column("disc_angle").unwrap()[k]).abs();
        assert!(drift < std::f64::consts::TAU / 48.0, "{drift}");
    }

    #[test]
    fn speed_bias_drifts_the_integrated_angle_by_bias_times_time() {
        let mut s = sensing(TorqueSensing::Sensor { noise_std: 0.0 }, SpeedSensing::Ideal { noise_std: 0.0 });
        s.speed_bias = 0.05;
        let sim = VehicleJudder::new(
            QuarterVehicle { mass: 400.0, wheel_radius: 0.3, wheel_inertia: 1.0, grade_torque: 100.0 },
            Brake { btv: FourierBtv::new(&[15.0], &[0.4]).unwrap(), mu: 0.607, disc_radius: 0.127 },
            LinearEmb::new(EmbParams::optimised(), 5155.0, 241.6, 400.0, 1e-3, 100.0 / (2.0 * 0.607 * 0.127)).unwrap(),
            None,
            s,
            100.0,
            0.607,
            EmbParams::optimised().fcl_max,
            1e-3,
            31.4,
            1,
        )
        .unwrap();
        let out = sim.simulate(5000, u64::MAX, &mut never()).unwrap();
        let k = 4999;
        let drift = out.column("integrated_disc_angle").unwrap()[k] - out.column("disc_angle").unwrap()[k];
        // Euler against the trapezoid adds ≤ ts·max|Δω| (a 15 N·m BTV moves ω by < 0.01 rad/s).
        assert!((drift - 0.05 * out.column("time").unwrap()[k]).abs() < 1e-4, "{drift}");
        assert!((out.column("measured_wheel_speed").unwrap()[k] - out.column("wheel_speed").unwrap()[k] - 0.05).abs() < 1e-12);
    }

    #[test]
    fn afc_on_an_angle_integrated_from_an_exact_tone_wheel_matches_the_encoder() {
        let tone = SpeedSensing::ToneWheel { teeth: 48, pitch_error: 0.0 };
        let torque = TorqueSensing::Sensor { noise_std: 0.0 };
        let encoder = afc_vehicle(Sensing { torque, speed: tone, speed_bias: 0.0, angle: AngleSensing::Encoder }).simulate(3000, 0, &mut never()).unwrap();
        let integrated = afc_vehicle(Sensing { torque, speed: tone, speed_bias: 0.0, angle: AngleSensing::Integrated }).simulate(3000, 0, &mut never()).unwrap();
        let (a, b) = (&encoder.column("brake_torque_error").unwrap()[2000..], &integrated.column("brake_torque_error").unwrap()[2000..]);
        // Order 2 of 15/5/2 N·m: harmonic 3 remains, RMS 2/√2 N·m.
        assert!((rms(a) - std::f64::consts::SQRT_2).abs() < 0.1, "{}", rms(a));
        assert!((rms(b) - rms(a)).abs() < 0.01 * rms(a), "{} vs {}", rms(b), rms(a));
        let drift = integrated.column("integrated_disc_angle").unwrap()[2999] - integrated.column("disc_angle").unwrap()[2999];
        assert!(drift.abs() < std::f64::consts::TAU / 48.0, "{drift}");
    }

    #[test]
    fn afc_with_a_drifting_angle_leaves_more_error() {
        let torque = TorqueSensing::Sensor { noise_std: 0.0 };
        let speed = SpeedSensing::Ideal { noise_std: 0.0 };
        let run = |speed_bias: f64| {
            let out = afc_vehicle(Sensing { torque, speed, speed_bias, angle: AngleSensing::Integrated }).simulate(3000, 0, &mut never()).unwrap();
            rms(&out.column("brake_torque_error").unwrap()[2000..])
        };
        let (exact, drifting) = (run(0.0), run(0.2));
        assert!(drifting > exact + 0.1, "{drifting} vs {exact}");
    }

    #[test]
    fn rejects_bad_sensing() {
        let p = EmbParams::optimised();
        let brake = Brake { btv: FourierBtv::new(&[15.0], &[0.4]).unwrap(), mu: 0.607, disc_radius: 0.127 };
        let emb = LinearEmb::new(p, 5155.0, 241.6, 400.0, 1e-3, 700.0).unwrap();
        let v = QuarterVehicle { mass: 400.0, wheel_radius: 0.3, wheel_inertia: 1.0, grade_torque: 100.0 };
        let torque = TorqueSensing::Sensor { noise_std: 0.0 };
        let build = |s: Sensing| VehicleJudder::new(v, brake.clone(), emb.clone(), None, s, 100.0, 0.5, p.fcl_max, 1e-3, 31.4, 0).unwrap_err().to_string();
        let err = build(sensing(torque, SpeedSensing::ToneWheel { teeth: 2, pitch_error: 0.0 }));
        assert!(err.contains("teeth"), "{err}");
        let err = build(Sensing { torque, speed: SpeedSensing::Ideal { noise_std: 0.0 }, speed_bias: f64::NAN, angle: AngleSensing::Integrated });
        assert!(err.contains("sensing.speed_bias"), "{err}");
    }
}
