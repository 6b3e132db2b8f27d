//! Near-time-optimal control (Sec. 5.2): the general tracking law (5.24)–(5.26) and the
//! simplified set-point law (5.30)–(5.31), on the approximate switching curve φa (5.23).
//!
//! The speed term is saturated on its own, sat(e2/e2_sat), as the thesis prints (5.24) and
//! (5.30) (docs/modelling/readings.md#saturated-speed-term): with ks ≥ 2 this keeps ±Tm_max far from the curve
//! at any speed, so the motor accelerates to the velocity limit as time-optimal control does.
//!
//! Beyond the thesis, the boundary layer can be scheduled on the step size: the linear layer
//! |s_a| < s_sat adds a slow pole that makes small steps 3–5× slower than time-optimal (docs/modelling/readings.md#rise-time-against-time-optimal).
//! With [`BoundaryLayer::Scheduled`], each reference jump sets s_sat = clip(Δθ²/divisor,
//! min, max) and re-derives ω_sat for a chosen damping ratio of the layer's linearised dynamics
//! (default 1, critically damped; the nominal gains are overdamped, ζ ≈ 1.7); steps whose s_sat
//! reaches the nominal one keep the nominal gains and so the thesis controller.

use super::switching::SwitchingPolynomial;
use super::{sat, AngleMemo, ClampForceController, ControlModel, Measurement};
use crate::error::{EmbError, Result};
use crate::control::reference::ForceReference;

/// NTOC gains (Sec. 5.2.4): the boundary layer and the velocity-limit regulator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NtocGains {
    /// Gain on the saturated switching offset (5.24) [-].
    pub ks: f64,
    /// Boundary-layer width on s_a [rad].
    pub s_sat: f64,
    /// Speed-error scale e2_sat = ω_sat [rad/s].
    pub omega_sat: f64,
    /// Velocity-limit regulator gain kc (5.25) [1/s].
    pub kc: f64,
    /// Width Δ of the velocity band below omega_max where (5.25) takes over [rad/s].
    pub velocity_band: f64,
}

impl Default for NtocGains {
    /// The experimental gains of Sec. 5.2.4: ks = 2, s_sat = 4 rad, ω_sat = 50 rad/s.
    fn default() -> Self {
        Self { ks: 2.0, s_sat: 4.0, omega_sat: 50.0, kc: 100.0, velocity_band: 20.0 }
    }
}

impl NtocGains {
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &'static str, v: f64, unit: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") })
            }
        };
        positive("gains.ks", self.ks, "-")?;
        positive("gains.s_sat", self.s_sat, "rad")?;
        positive("gains.omega_sat", self.omega_sat, "rad/s")?;
        positive("gains.kc", self.kc, "1/s")?;
        positive("gains.velocity_band", self.velocity_band, "rad/s")
    }
}

/// (5.26) with ω_r, ω̇_r from the reference, or (5.31) for steps (ω_r = ω̇_r = 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NtocLaw {
    General,
    Simplified,
}

/// How s_sat is chosen.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum BoundaryLayer {
    /// The gains' s_sat throughout (the thesis).
    Fixed,
    /// Re-chosen at each reference jump larger than `jump` [rad], with ω_sat set for the
    /// layer's linearised damping ratio `damping` (1: critically damped).
    Scheduled { divisor: f64, min_s_sat: f64, max_s_sat: f64, jump: f64, damping: f64 },
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ntoc {
    pub model: ControlModel,
    pub gains: NtocGains,
    pub curve: SwitchingPolynomial,
    pub law: NtocLaw,
    pub layer: BoundaryLayer,
    /// Active boundary layer and 1/ω_sat (0 allowed when φa alone gives the damping).
    s_sat: f64,
    inv_omega_sat: f64,
    last_reference_angle: Option<f64>,
    memo: AngleMemo,
}

impl Ntoc {
    pub fn new(
        model: ControlModel,
        gains: NtocGains,
        curve: SwitchingPolynomial,
        law: NtocLaw,
        layer: BoundaryLayer,
    ) -> Result<Self> {
        gains.validate()?;
        if let BoundaryLayer::Scheduled { divisor, min_s_sat, max_s_sat, jump, damping } = layer {
            let ok = [divisor, min_s_sat, max_s_sat, jump, damping].iter().all(|v| v.is_finite() && *v > 0.0);
            if !ok || min_s_sat > max_s_sat {
                return Err(EmbError::InvalidParameter {
                    name: "boundary_layer",
                    value: min_s_sat,
                    allowed: "divisor, jump, damping > 0 and 0 < min_s_sat ≤ max_s_sat".into(),
                });
            }
        }
        Ok(Self {
            model,
            gains,
            curve,
            law,
            layer,
            s_sat: gains.s_sat,
            inv_omega_sat: 1.0 / gains.omega_sat,
            last_reference_angle: None,
            memo: AngleMemo::default(),
        })
    }

    /// The boundary layer (s_sat, 1/ω_sat) in use now.
    pub fn active_layer(&self) -> (f64, f64) {
        (self.s_sat, self.inv_omega_sat)
    }

    /// Linearised in the layer, θ̈ = −b·(ks/s_sat·e1 + c·e2) with b = Tm_max/J and
    /// c = 1/ω_sat − ks·ξ(0)/s_sat, so ζ = c·√(b·s_sat/ks)/2: choose ω_sat for damping ratio ζ.
    fn schedule(&mut self, s_sat: f64, zeta: f64) {
        let b = self.model.params.tm_max / self.model.params.j;
        let (ks, xi0) = (self.gains.ks, self.curve.slope(0.0));
        let c = 2.0 * zeta / (b * s_sat / ks).sqrt();
        self.s_sat = s_sat;
        self.inv_omega_sat = (c + ks * xi0 / s_sat).max(0.0);
    }
}

impl ClampForceController for Ntoc {
    fn step(&mut self, m: &Measurement, r: &ForceReference) -> f64 {
        let (theta, reference) = self.memo.update(&self.model, m, r);
        if let BoundaryLayer::Scheduled { divisor, min_s_sat, max_s_sat, jump, damping } = self.layer {
            let jumped = self.last_reference_angle.is_none_or(|last| (reference.motor_angle - last).abs() > jump);
            if jumped {
                let size = reference.motor_angle - theta;
                let s_sat = (size * size / divisor).clamp(min_s_sat, max_s_sat);
                if s_sat >= self.gains.s_sat {
                    // Large steps: the thesis controller, unchanged.
                    self.s_sat = self.gains.s_sat;
                    self.inv_omega_sat = 1.0 / self.gains.omega_sat;
                } else {
                    self.schedule(s_sat, damping);
                }
            }
        }
        self.last_reference_angle = Some(reference.motor_angle);

        let model = &self.model;
        let p = &model.params;
        let g = &self.gains;
        let omega = m.motor_speed;
        let (omega_r, alpha_r) = match self.law {
            NtocLaw::General => (reference.motor_speed, reference.acceleration),
            NtocLaw::Simplified => (0.0, 0.0),
        };
        let e1 = theta - reference.motor_angle;
        let e2 = omega - omega_r;
        let s_a = e1 - self.curve.value(e2); // (5.23)
        let hold = model.holding_torque(theta, omega);
        let torque = match self.law {
            NtocLaw::General => {
                if omega.abs() >= p.omega_max - g.velocity_band && s_a * omega <= 0.0 {
                    // (5.25): regulate to the middle of the band.
                    let target = (p.omega_max - 0.5 * g.velocity_band).copysign(omega);
                    hold - p.j * g.kc * (omega - target)
                } else {
                    // (5.24)
                    -p.tm_max
                        * sat(g.ks * sat(s_a / self.s_sat) + sat(e2 * self.inv_omega_sat) - (hold + p.j * alpha_r) / p.tm_max)
                }
            }
            NtocLaw::Simplified => {
                if omega.abs() >= p.omega_max && s_a * omega <= 0.0 {
                    hold // (5.31), Tm_cv (5.15)
                } else {
                    // (5.30)
                    -p.tm_max * sat(g.ks * sat(s_a / self.s_sat) + sat(omega * self.inv_omega_sat) - hold / p.tm_max)
                }
            }
        };
        torque.clamp(-p.tm_max, p.tm_max)
    }

    fn reset(&mut self) {
        self.s_sat = self.gains.s_sat;
        self.inv_omega_sat = 1.0 / self.gains.omega_sat;
        self.last_reference_angle = None;
        self.memo = AngleMemo::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::EmbParams;

    fn controller(law: NtocLaw, layer: BoundaryLayer) -> Ntoc {
        let p = EmbParams::optimised();
        let model = ControlModel::new(p, 0.2, 50.0, 0.0).unwrap();
        let curve = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        Ntoc::new(model, NtocGains::default(), curve, law, layer).unwrap()
    }

    #[test]
    fn far_below_the_target_it_pushes_with_full_torque() {
        let mut c = controller(NtocLaw::Simplified, BoundaryLayer::Fixed);
        let m = Measurement { clamp_force: 400.0, motor_angle: 3.5, motor_speed: 0.0 };
        let r = ForceReference { clamp_force: 20e3, ..Default::default() };
        assert_eq!(c.step(&m, &r), 3.0);
    }

    #[test]
    fn at_rest_on_target_it_holds_the_load() {
        let mut c = controller(NtocLaw::General, BoundaryLayer::Fixed);
        let m = Measurement { clamp_force: 10e3, motor_angle: 0.0, motor_speed: 0.0 };
        let r = ForceReference { clamp_force: 10e3, ..Default::default() };
        let expected = c.model.params.n * 10e3;
        assert!((c.step(&m, &r) - expected).abs() < 1e-6);
    }

    #[test]
    fn scheduled_layer_keeps_the_damping_and_resets() {
        let mut c = controller(NtocLaw::Simplified, BoundaryLayer::Scheduled {
            divisor: 10.0,
            min_s_sat: 0.5,
            max_s_sat: 4.0,
            jump: 0.05,
            damping: 1.0,
        });
        let m = Measurement { clamp_force: 400.0, motor_angle: 3.5, motor_speed: 0.0 };
        c.step(&m, &ForceReference { clamp_force: 1000.0, ..Default::default() });
        let (s_sat, inv) = c.active_layer();
        assert_eq!(s_sat, 0.5);
        let b = c.model.params.tm_max / c.model.params.j;
        let damping = 0.5 * (inv - 2.0 * c.curve.slope(0.0) / s_sat) * (b * s_sat / 2.0).sqrt();
        assert!((damping - 1.0).abs() < 1e-12, "layer damping {damping}");
        c.step(&m, &ForceReference { clamp_force: 20e3, ..Default::default() });
        assert_eq!(c.active_layer().0, 4.0);
        c.reset();
        assert_eq!(c.active_layer(), (4.0, 1.0 / 50.0));
    }

    #[test]
    fn rejects_non_positive_gains() {
        let bad = NtocGains { omega_sat: -401.0, ..Default::default() };
        let err = bad.validate().unwrap_err().to_string();
        assert!(err.contains("gains.omega_sat"), "{err}");
    }
}
