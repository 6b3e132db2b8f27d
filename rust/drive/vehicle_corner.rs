//! A vehicle corner for drive cycles: the longitudinal motion of the corner's share of the
//! vehicle mass and the rotation of its wheel, coupled by a slip-based tyre force.
//!
//! ```text
//! m·v̇  = Fx(s) − Fres(v),             Fres = ½·ρ·CdA·v² + Crr·m·g·tanh(v/v_r)
//! Jw·ω̇ = Td − Tb − rw·Fx(s),          Tb ≥ 0 the friction brake torque, acting against ω
//! s     = (ω·rw − v) / max(v, ω·rw, v_floor)
//! Fx(s) = Fz·D·sin(C·atan(B·s)),      Fz = m·g  (the magic formula without shift or curvature)
//! ```
//!
//! Neither speed reverses (the brake holds a stopped wheel, resistance stops the body). The
//! wheel/tyre pair is stiff (a time constant of Jw·v/(rw²·Fz·B·C·D), 0.2 ms near walking
//! speed), so each step is linearly implicit Euler (Rosenbrock–Euler,
//! [`crate::plant::integrate::linearly_implicit_euler`]): (I − h·J)·Δx = h·f(x) with the
//! Jacobian J of the tyre and resistance forces (the slip denominator frozen over the step).
//! A wheel that would turn backwards within a step is stopped and held by the brake (the step
//! is redone with ω = 0) until the net torque on it exceeds the brake torque.
//!
//! **Energy ledger.** Each step's powers use the forces of the linearised step and the mean of
//! the old and new speeds, so kinetic energy change = drive − brake − resistance − tyre slip
//! work holds to rounding on rolling steps; a wheel stopped by the brake gives its remaining
//! kinetic energy to the brake.

use crate::error::{EmbError, Result};
use crate::plant::integrate::linearly_implicit_euler;

/// g [m/s²].
pub const GRAVITY: f64 = 9.80665;
/// Slip denominator floor v_floor [m/s] (keeps the slip finite at standstill).
pub const SLIP_SPEED_FLOOR: f64 = 0.5;
/// A body sliding on a held wheel slower than this stops [m/s] (the tyre force alone would only
/// bring it to rest exponentially).
pub const STOP_SPEED: f64 = 1e-3;
/// Speed scale of the rolling resistance's fade-out at standstill, v_r [m/s].
pub const ROLLING_FADE_SPEED: f64 = 0.05;

/// Magic-formula tyre, longitudinal: Fx = Fz·D·sin(C·atan(B·s)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    /// Peak friction coefficient D [-].
    pub peak_friction: f64,
    /// Stiffness factor B [-].
    pub stiffness_factor: f64,
    /// Shape factor C [-].
    pub shape_factor: f64,
}

impl Default for Tyre {
    /// A dry road: D = 1.0, B = 10, C = 1.9 (slip stiffness 19·Fz, peak at 12 % slip).
    fn default() -> Self {
        Self { peak_friction: 1.0, stiffness_factor: 10.0, shape_factor: 1.9 }
    }
}

impl Tyre {
    /// (Fx [N], dFx/ds [N]) at slip `s` under normal load `fz` [N].
    #[inline]
    pub fn force(&self, fz: f64, s: f64) -> (f64, f64) {
        let (b, c, d) = (self.stiffness_factor, self.shape_factor, self.peak_friction);
        let phase = c * (b * s).atan();
        (fz * d * phase.sin(), fz * d * phase.cos() * c * b / (1.0 + b * b * s * s))
    }
}

/// The corner's parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleParams {
    /// The corner's share of the vehicle mass m [kg] (it also sets the normal load m·g).
    pub mass: f64,
    /// Rolling radius rw [m].
    pub wheel_radius: f64,
    /// Wheel, disc and hub inertia Jw [kg·m²].
    pub wheel_inertia: f64,
    /// The corner's share of drag coefficient × frontal area CdA [m²].
    pub drag_area: f64,
    /// Air density ρ [kg/m³].
    pub air_density: f64,
    /// Rolling-resistance coefficient Crr [-].
    pub rolling_resistance: f64,
    pub tyre: Tyre,
}

impl Default for VehicleParams {
    /// A quarter of a 1600 kg car: rw = 0.31 m, Jw = 1.2 kg·m², CdA = 0.66/4 m², Crr = 0.01.
    fn default() -> Self {
        Self {
            mass: 400.0,
            wheel_radius: 0.31,
            wheel_inertia: 1.2,
            drag_area: 0.165,
            air_density: 1.2,
            rolling_resistance: 0.01,
            tyre: Tyre::default(),
        }
    }
}

impl VehicleParams {
    pub fn validate(&self) -> Result<()> {
        let t = &self.tyre;
        let checks: [(&'static str, f64, bool, &str); 9] = [
            ("vehicle.mass", self.mass, true, "kg"),
            ("vehicle.wheel_radius", self.wheel_radius, true, "m"),
            ("vehicle.wheel_inertia", self.wheel_inertia, true, "kg·m²"),
            ("vehicle.drag_area", self.drag_area, false, "m²"),
            ("vehicle.air_density", self.air_density, false, "kg/m³"),
            ("vehicle.rolling_resistance", self.rolling_resistance, false, "-"),
            ("vehicle.tyre.peak_friction", t.peak_friction, true, "-"),
            ("vehicle.tyre.stiffness_factor", t.stiffness_factor, true, "-"),
            ("vehicle.tyre.shape_factor", t.shape_factor, true, "-"),
        ];
        for (name, value, strictly, unit) in checks {
            let ok = value.is_finite() && if strictly { value > 0.0 } else { value >= 0.0 };
            if !ok {
                let bound = if strictly { "> 0" } else { "≥ 0" };
                return Err(EmbError::InvalidParameter { name, value, allowed: format!("finite and {bound} [{unit}]") });
            }
        }
        if t.shape_factor >= 2.0 {
            return Err(EmbError::InvalidParameter {
                name: "vehicle.tyre.shape_factor",
                value: t.shape_factor,
                allowed: "< 2 (a force that stays positive at large slip) [-]".into(),
            });
        }
        Ok(())
    }

    /// Normal load Fz = m·g [N].
    pub fn normal_load(&self) -> f64 {
        self.mass * GRAVITY
    }

    /// Effective mass when rolling without slip, m + Jw/rw² [kg].
    pub fn effective_mass(&self) -> f64 {
        self.mass + self.wheel_inertia / (self.wheel_radius * self.wheel_radius)
    }

    /// (Fres [N], dFres/dv [N·s/m]) at body speed `v` ≥ 0.
    #[inline]
    pub fn resistance(&self, v: f64) -> (f64, f64) {
        let aero = 0.5 * self.air_density * self.drag_area;
        let roll = self.rolling_resistance * self.normal_load();
        let fade = (v / ROLLING_FADE_SPEED).tanh();
        (aero * v * v + roll * fade, 2.0 * aero * v + roll * (1.0 - fade * fade) / ROLLING_FADE_SPEED)
    }
}

/// Slip s [-] at body speed `v` [m/s] and wheel speed `omega` [rad/s].
#[inline]
pub fn slip(params: &VehicleParams, v: f64, omega: f64) -> f64 {
    let rolling = omega * params.wheel_radius;
    (rolling - v) / v.max(rolling).max(SLIP_SPEED_FLOOR)
}

/// Work done on and by the corner since the start [J].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// ∫ Td·ω dt.
    pub drive: f64,
    /// ∫ Tb·ω dt, dissipated in the brake.
    pub brake: f64,
    /// ∫ Fres·v dt.
    pub resistance: f64,
    /// ∫ Fx·(ω·rw − v) dt, dissipated in the tyre contact.
    pub tyre_slip: f64,
}

/// The corner's state and its energy ledger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleCorner {
    params: VehicleParams,
    /// Body speed v [m/s].
    pub speed: f64,
    /// Wheel speed ω [rad/s].
    pub wheel_speed: f64,
    /// Wheel angle since the start [rad] (not wrapped).
    pub wheel_angle: f64,
    /// ω̇ over the last step [rad/s²].
    pub wheel_acceleration: f64,
    /// Fx at the end of the last step [N].
    pub tyre_force: f64,
    pub energy: EnergyLedger,
}

impl VehicleCorner {
    /// At body speed `speed` [m/s], the wheel rolling without slip.
    pub fn new(params: VehicleParams, speed: f64) -> Result<Self> {
        params.validate()?;
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(EmbError::InvalidParameter { name: "initial_speed", value: speed, allowed: "finite and ≥ 0 [m/s]".into() });
        }
        let wheel_speed = speed / params.wheel_radius;
        Ok(Self { params, speed, wheel_speed, wheel_angle: 0.0, wheel_acceleration: 0.0, tyre_force: 0.0, energy: EnergyLedger::default() })
    }

    /// Kinetic energy ½·m·v² + ½·Jw·ω² [J].
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.params.mass * self.speed * self.speed + 0.5 * self.params.wheel_inertia * self.wheel_speed * self.wheel_speed
    }

    /// Slip at the present state.
    pub fn slip(&self) -> f64 {
        slip(&self.params, self.speed, self.wheel_speed)
    }

    /// Advance `h` [s] with drive torque `drive_torque` [N·m] and brake torque magnitude
    /// `brake_torque` ≥ 0 [N·m], both held over the step.
    pub fn step(&mut self, h: f64, drive_torque: f64, brake_torque: f64) {
        let brake_torque = brake_torque.max(0.0);
        let (v0, w0) = (self.speed, self.wheel_speed);
        let rolling = w0 > 0.0 || drive_torque - self.params.wheel_radius * self.tyre_at(v0, 0.0).0 > brake_torque;
        let mut outcome = if rolling { Some(self.rolling_step(h, drive_torque, brake_torque)) } else { None };
        if outcome.is_some_and(|o| o.wheel_speed < 0.0) {
            outcome = None; // stopped within the step: held by the brake from here
        }
        let o = outcome.unwrap_or_else(|| self.held_step(h));
        let (vm, wm) = (0.5 * (v0 + o.speed), 0.5 * (w0 + o.wheel_speed));
        let e = &mut self.energy;
        e.drive += h * drive_torque * wm;
        e.resistance += h * o.resistance * vm;
        e.tyre_slip += h * o.tyre_force * (wm * self.params.wheel_radius - vm);
        e.brake += match outcome {
            Some(_) => h * brake_torque * wm,
            // The brake takes the wheel's kinetic energy and the work of the torques on it.
            None => 0.5 * self.params.wheel_inertia * w0 * w0 + h * wm * (drive_torque - self.params.wheel_radius * o.tyre_force),
        };
        self.wheel_angle += h * wm;
        self.wheel_acceleration = (o.wheel_speed - w0) / h;
        self.speed = o.speed;
        self.wheel_speed = o.wheel_speed;
        self.tyre_force = self.tyre_at(o.speed, o.wheel_speed).0;
    }

    #[inline]
    fn tyre_at(&self, v: f64, omega: f64) -> (f64, f64) {
        self.params.tyre.force(self.params.normal_load(), slip(&self.params, v, omega))
    }

    /// Both speeds free; the brake torque opposes ω > 0.
    fn rolling_step(&self, h: f64, drive: f64, brake: f64) -> StepOutcome {
        let p = &self.params;
        let (v, w, r) = (self.speed, self.wheel_speed, p.wheel_radius);
        let denominator = v.max(w * r).max(SLIP_SPEED_FLOOR);
        let (fx, dfx) = self.tyre_at(v, w);
        let (fres, dfres) = p.resistance(v);
        let (dfx_dv, dfx_dw) = (-dfx / denominator, dfx * r / denominator);
        let [dv, dw] = linearly_implicit_euler::increment_2(
            h,
            [fx - fres, drive - brake - r * fx],
            [[dfx_dv - dfres, dfx_dw], [-r * dfx_dv, -r * dfx_dw]],
            [p.mass, p.wheel_inertia],
        );
        let tyre_force = fx + dfx_dv * dv + dfx_dw * dw;
        stopping_body(p, h, v, dv, tyre_force, fres + dfres * dv, w + dw)
    }

    /// The wheel held at ω = 0 by the brake; the body slides on the tyre.
    fn held_step(&self, h: f64) -> StepOutcome {
        let p = &self.params;
        let v = self.speed;
        let denominator = v.max(SLIP_SPEED_FLOOR);
        let (fx, dfx) = self.tyre_at(v, 0.0);
        let (fres, dfres) = p.resistance(v);
        let dfx_dv = -dfx / denominator;
        let dv = if v < STOP_SPEED { -v } else { linearly_implicit_euler::increment_1(h, fx - fres, dfx_dv - dfres, p.mass) };
        stopping_body(p, h, v, dv, fx + dfx_dv * dv, fres + dfres * dv, 0.0)
    }
}

/// The step's outcome with the body stopped at v = 0 if Δv would reverse it; the resistance then
/// takes what stops the body (so m·Δv = h·(Fx − Fres) still holds).
#[inline]
fn stopping_body(p: &VehicleParams, h: f64, v: f64, dv: f64, tyre_force: f64, resistance: f64, wheel_speed: f64) -> StepOutcome {
    if dv > -v {
        return StepOutcome { speed: v + dv, wheel_speed, tyre_force, resistance };
    }
    StepOutcome { speed: 0.0, wheel_speed, tyre_force, resistance: tyre_force + p.mass * v / h }
}

#[derive(Debug, Clone, Copy)]
struct StepOutcome {
    speed: f64,
    wheel_speed: f64,
    /// The forces the linearised step used [N].
    tyre_force: f64,
    resistance: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coast_down_follows_the_analytic_solution() {
        // Without rolling resistance: m_eff·v̇ = −c·v², v(t) = v0 / (1 + c·v0·t/m_eff).
        let p = VehicleParams { rolling_resistance: 0.0, ..VehicleParams::default() };
        let mut corner = VehicleCorner::new(p, 30.0).unwrap();
        let c = 0.5 * p.air_density * p.drag_area;
        let h = 1e-3;
        for _ in 0..60_000 {
            corner.step(h, 0.0, 0.0);
        }
        let exact = 30.0 / (1.0 + c * 30.0 * 60.0 / p.effective_mass());
        assert!((corner.speed - exact).abs() < 1e-3 * exact, "{} vs {exact}", corner.speed);
        assert!(corner.slip().abs() < 1e-4);
    }

    #[test]
    fn constant_brake_torque_stops_at_the_analytic_distance() {
        // No resistance: deceleration a = Tb/(rw·m_eff) while rolling, stop distance v0²/(2a).
        let p = VehicleParams { rolling_resistance: 0.0, drag_area: 0.0, ..VehicleParams::default() };
        let mut corner = VehicleCorner::new(p, 20.0).unwrap();
        let brake = 300.0;
        let a = brake / (p.wheel_radius * p.effective_mass());
        let h = 1e-3;
        let mut distance = 0.0;
        let mut t = 0.0;
        while corner.speed > 0.0 && t < 60.0 {
            let v = corner.speed;
            corner.step(h, 0.0, brake);
            distance += 0.5 * h * (v + corner.speed);
            t += h;
        }
        let exact = 20.0 * 20.0 / (2.0 * a);
        assert!((distance - exact).abs() < 2e-3 * exact, "{distance} vs {exact}");
        assert!((t - 20.0 / a).abs() < 0.01, "{t}");
        assert_eq!(corner.wheel_speed, 0.0);
    }

    #[test]
    fn energy_balances_through_traction_braking_and_a_locked_wheel() {
        let p = VehicleParams::default();
        let mut corner = VehicleCorner::new(p, 0.0).unwrap();
        let h = 1e-3;
        let start = corner.kinetic_energy();
        for k in 0..30_000 {
            let (drive, brake) = match k {
                0..=9_999 => (500.0, 0.0),
                10_000..=19_999 => (0.0, 400.0),
                _ => (0.0, 3_000.0), // locks the wheel
            };
            corner.step(h, drive, brake);
        }
        let e = corner.energy;
        let balance = start + e.drive - e.brake - e.resistance - e.tyre_slip - corner.kinetic_energy();
        assert!(balance.abs() < 1e-6 * e.drive, "{balance} of {}", e.drive);
        assert!(e.tyre_slip > 0.0 && corner.speed == 0.0 && corner.wheel_speed == 0.0);
    }

    #[test]
    fn tyre_force_saturates_and_slip_stays_bounded() {
        let p = VehicleParams::default();
        let mut corner = VehicleCorner::new(p, 25.0).unwrap();
        let h = 1e-3;
        let mut min_slip: f64 = 0.0;
        for _ in 0..3000 {
            corner.step(h, 0.0, 2_000.0);
            min_slip = min_slip.min(corner.slip());
            assert!(corner.tyre_force.abs() <= p.normal_load() * p.tyre.peak_friction * (1.0 + 1e-12));
        }
        assert!(min_slip >= -1.0 && min_slip < -0.9, "{min_slip}");
    }

    #[test]
    fn bad_parameters_name_themselves() {
        let p = VehicleParams { mass: -1.0, ..VehicleParams::default() };
        assert!(VehicleCorner::new(p, 1.0).unwrap_err().to_string().contains("vehicle.mass"));
        let p = VehicleParams { tyre: Tyre { shape_factor: 2.5, ..Tyre::default() }, ..VehicleParams::default() };
        assert!(p.validate().unwrap_err().to_string().contains("shape_factor"));
        assert!(VehicleCorner::new(VehicleParams::default(), f64::NAN).is_err());
    }
}
