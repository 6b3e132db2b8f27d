//! The full-order simulation model Σemb,sim (3.6) with the discrete 5 kHz PI current loop
//! (3.13)–(3.14) and the ±vq_max voltage saturation.
//!
//! Each current-loop period the PI samples iq, computes vq (held by a zero-order hold) and
//! integrates its error by forward Euler, with clamping anti-wind-up while vq is saturated
//! (the thesis does not say how its amplifier handles wind-up; clamping is the common choice).
//! The torque reference is limited to ±Tm_max before it becomes the current reference, and
//! the amplifier limits the current itself to |iq| ≤ i_max (default Tm_max/Kt): when iq reaches
//! the limit while the voltage would drive it further, the amplifier applies just the voltage
//! that holds it there (Rm·iq + Kb·ω), until the PI's voltage no longer pushes past it. So
//! Kt·|iq| never exceeds Kt·i_max, even while the PI overshoots.
//!
//! Between samples the mechanics are integrated by [`super::integrate::Hybrid`]: explicit RK4 in
//! Karnopp slip when a global bound of h·‖J‖∞ is ≤ 1 (the slip ODE is not stiff), SDIRK3 for the
//! stiff smooth-friction model or when [`StepScheme::Implicit`] is chosen. With Karnopp friction
//! the model is hybrid: *slip* (sign s of ω fixed, a smooth ODE) and *stick* (ω = 0, θ fixed,
//! the current obeys a linear ODE solved in closed form). Switching is event-driven:
//! a zero crossing of ω in slip is located by Illinois regula falsi on the step length
//! ([`super::integrate::hybrid::locate_event`]), and the break-away instant |Kt·iq − Tl| = Ts
//! in stick is solved analytically, so a stuck motor never creeps. The band |ω| ≤ eps_v of
//! (3.10) also sticks a slipping motor that slows without crossing zero while |Te| ≤ Ts.
//!
//! With LuGre friction (`Friction::LuGre` in the parameters) the friction has a state of its
//! own, the bristle deflection z: the model is smooth, x = [θ, ω, iq, z] is integrated by SDIRK3
//! (the bristles are stiff) and only the current-limit events remain; the Karnopp/smooth choice
//! does not apply.
//!
//! The right-hand side and its Jacobian are in `armature.rs` (LuGre: `lugre.rs`), the events a
//! step watches in `events.rs`.

mod armature;
mod events;
mod lugre;

use nalgebra::{Vector3, Vector4};

use super::friction::static_friction;
use super::integrate::hybrid::{locate_event, ExplicitSteps, EXPLICIT_STEP_LIMIT};
use super::friction::lugre::LuGre;
use super::integrate::layered::{advance_layered, LayerStep};
use super::integrate::{Hybrid, Integrator, Sdirk3, StepScheme};
use super::stiffness::{clamp_force, load_torque};
use armature::{slip_jacobian_bound, ArmatureRhs, Reciprocals};
use lugre::LuGreArmatureRhs;
use events::{SlipEvent, SlipEvents};
use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::sim::resources::{never, Poll, POLL_EVERY};

/// Friction model of the simulation plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FrictionModel {
    /// Karnopp stick–slip (3.9)–(3.10): the thesis' simulation model.
    Karnopp,
    /// Smooth tanh friction (3.12): continuous, stiff near ω = 0.
    Smooth,
}

/// State of the full-order model.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FullState {
    /// θ [rad], 0 where the pads touch the disc.
    pub motor_angle: f64,
    /// ω [rad/s].
    pub motor_speed: f64,
    /// iq [A].
    pub current: f64,
    /// e0, the current-PI integrator state [A·s].
    pub integrator: f64,
    /// z, the LuGre bristle deflection [rad] (0 and unused with the thesis' friction).
    pub bristle: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
enum Mode {
    Stick,
    Slip(f64),
    Smooth,
    LuGre,
}

/// Most mode switches allowed in one current-loop period before we call it an event storm.
const MAX_EVENTS_PER_PERIOD: usize = 64;

/// The full-order EMB with its current loop, advanced one current-loop period at a time.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FullOrderPlant {
    params: EmbParams,
    inv: Reciprocals,
    /// Some: the parameters' friction is LuGre (the plant then ignores `friction`).
    lugre: Option<LuGre>,
    friction: FrictionModel,
    substeps: usize,
    explicit: ExplicitSteps,
    /// Smooth friction stepped by [`advance_layered`] (RK4 outside the tanh's layer), with
    /// the layer's last controlled step length; None: by fixed SDIRK3 steps.
    layered: Option<LayerStep>,
    state: FullState,
    mode: Mode,
    /// Some(c) while the amplifier holds iq at c·i_max in slip.
    current_held: Option<f64>,
    time: f64,
}

impl FullOrderPlant {
    /// A plant at `initial` (validated params, finite state, substeps ≥ 1 per period).
    pub fn new(
        params: EmbParams,
        friction: FrictionModel,
        substeps: usize,
        initial: FullState,
    ) -> Result<Self> {
        params.validate()?;
        if substeps == 0 || substeps > 10_000 {
            return Err(EmbError::InvalidInput {
                name: "substeps",
                reason: format!("{substeps} substeps per current-loop period; allowed 1..=10000"),
            });
        }
        crate::error::check_finite(
            "x0",
            &[initial.motor_angle, initial.motor_speed, initial.current, initial.integrator, initial.bristle],
        )?;
        if initial.current.abs() > params.i_max {
            return Err(EmbError::OutOfRange {
                name: "x0 (current)",
                value: initial.current,
                allowed: format!("[-i_max, i_max] = ±{} A, the amplifier's current limit", params.i_max),
            });
        }
        let lugre = LuGre::of(&params);
        let mut plant = Self { params, inv: Reciprocals::of(&params), lugre, friction, substeps, explicit: ExplicitSteps::Never, layered: None, state: initial, mode: Mode::Smooth, current_held: None, time: 0.0 };
        plant = plant.with_scheme(StepScheme::Auto);
        plant.mode = plant.initial_mode();
        Ok(plant)
    }

    fn initial_mode(&mut self) -> Mode {
        if self.lugre.is_some() {
            return Mode::LuGre;
        }
        if self.friction == FrictionModel::Smooth {
            return Mode::Smooth;
        }
        if self.state.motor_speed.abs() <= self.params.eps_v {
            self.mode_at_rest()
        } else {
            Mode::Slip(self.state.motor_speed.signum())
        }
    }

    /// Karnopp (3.10) at rest: stuck while |Te| ≤ Ts, else slipping in the direction of Te.
    fn mode_at_rest(&mut self) -> Mode {
        let p = &self.params;
        let s = &mut self.state;
        let external = p.kt * s.current - load_torque(p, s.motor_angle);
        if external.abs() <= static_friction(p, s.motor_angle) {
            s.motor_speed = 0.0;
            Mode::Stick
        } else {
            Mode::Slip(external.signum())
        }
    }

    pub fn params(&self) -> &EmbParams {
        &self.params
    }

    /// Choose how slip phases are integrated (default [`StepScheme::Auto`]).
    pub fn with_scheme(mut self, scheme: StepScheme) -> Self {
        let h = self.params.current_loop_period / self.substeps as f64;
        self.layered = (scheme == StepScheme::Auto && self.friction == FrictionModel::Smooth).then(LayerStep::default);
        self.explicit = match (scheme, self.friction) {
            (StepScheme::Explicit, _) => ExplicitSteps::Always,
            (StepScheme::Implicit, _) | (_, FrictionModel::Smooth) => ExplicitSteps::Never,
            (StepScheme::Auto, FrictionModel::Karnopp) => match slip_jacobian_bound(&self.params) {
                Some(bound) if h * bound <= EXPLICIT_STEP_LIMIT => ExplicitSteps::Always,
                _ => ExplicitSteps::Check,
            },
        };
        self
    }

    pub fn state(&self) -> FullState {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether the Karnopp model currently holds the motor stuck.
    pub fn is_stuck(&self) -> bool {
        self.mode == Mode::Stick
    }

    /// The PI output (3.14) for the present state: (vq saturated, unsaturated, error).
    fn current_controller(&self, torque_reference: f64) -> (f64, f64, f64) {
        let p = &self.params;
        let current_reference = torque_reference.clamp(-p.tm_max, p.tm_max) / p.kt;
        let error = current_reference - self.state.current;
        let unsaturated = p.kci * self.state.integrator + p.kcp * error; // (3.14)
        (unsaturated.clamp(-p.vq_max, p.vq_max), unsaturated, error)
    }

    /// The voltage the amplifier applies now for this torque reference [V]: the PI's, or while
    /// it holds the current at its limit the smaller voltage that keeps it there.
    pub fn voltage_for(&self, torque_reference: f64) -> f64 {
        self.applied_voltage(self.current_controller(torque_reference).0)
    }

    /// The voltage the amplifier applies for a commanded `voltage` within ±vq_max [V]: that
    /// one, or while it holds the current at its limit the smaller voltage that keeps it there.
    pub fn applied_voltage(&self, voltage: f64) -> f64 {
        match self.limit_holds(voltage) {
            Some(c) => c * self.params.rm * self.params.i_max + self.params.kb * self.state.motor_speed,
            None => voltage,
        }
    }

    /// Some(c) if iq is at c·i_max and `voltage` would drive it beyond: the amplifier holds it.
    fn limit_holds(&self, voltage: f64) -> Option<f64> {
        let p = &self.params;
        if self.state.current.abs() < p.i_max * (1.0 - 1e-12) {
            return None;
        }
        let c = self.state.current.signum();
        // A margin of 1e-8·vq_max keeps a located release (found to 1e-9·vq_max) released.
        let pushes = c * (voltage - p.kb * self.state.motor_speed) - p.rm * p.i_max > 1e-8 * p.vq_max;
        pushes.then_some(c)
    }

    /// Advance by `duration`, an integer number of current-loop periods, holding the reference.
    pub fn advance(&mut self, torque_reference: f64, duration: f64) -> Result<()> {
        if !torque_reference.is_finite() {
            return Err(EmbError::InvalidInput {
                name: "torque",
                reason: format!("{torque_reference} is not finite"),
            });
        }
        let periods = periods_in(duration, self.params.current_loop_period)?;
        self.advance_periods(torque_reference, periods)
    }

    /// Advance a whole number of current-loop periods, holding the reference.
    pub fn advance_periods(&mut self, torque_reference: f64, periods: usize) -> Result<()> {
        self.advance_periods_polled(torque_reference, periods, &mut never())
    }

    /// [`Self::advance_periods`], calling `poll` every [`POLL_EVERY`] periods.
    pub fn advance_periods_polled(&mut self, torque_reference: f64, periods: usize, poll: &mut Poll<'_>) -> Result<()> {
        if !torque_reference.is_finite() {
            return Err(EmbError::InvalidInput { name: "torque", reason: format!("{torque_reference} is not finite") });
        }
        for k in 1..=periods as u64 {
            self.current_loop_period(torque_reference)?;
            if k % POLL_EVERY == 0 {
                poll()?;
            }
        }
        Ok(())
    }

    /// Advance a whole number of current-loop periods with the PI current loop off, the
    /// amplifier applying `voltage` (clamped to ±vq_max, and held down at the current limit).
    pub fn advance_periods_voltage(&mut self, voltage: f64, periods: usize) -> Result<()> {
        if !voltage.is_finite() {
            return Err(EmbError::InvalidInput { name: "voltage", reason: format!("{voltage} is not finite") });
        }
        let voltage = voltage.clamp(-self.params.vq_max, self.params.vq_max);
        for _ in 0..periods {
            self.current_held = self.limit_holds(voltage);
            self.integrate_period(voltage)?;
        }
        Ok(())
    }

    fn current_loop_period(&mut self, torque_reference: f64) -> Result<()> {
        let period = self.params.current_loop_period;
        let (voltage, unsaturated, error) = self.current_controller(torque_reference);
        // Clamping anti-wind-up while the voltage saturates or the amplifier limits the current.
        self.current_held = self.limit_holds(voltage); // kept up to date by the events below
        let saturated = voltage != unsaturated || self.current_held.is_some();
        if !saturated || error.signum() != unsaturated.signum() {
            self.state.integrator += period * error; // e0' = iq_r − iq (3.13), forward Euler
        }
        self.integrate_period(voltage)
    }

    /// One current-loop period of the mechanics and armature under the PI's held `voltage`.
    fn integrate_period(&mut self, voltage: f64) -> Result<()> {
        let period = self.params.current_loop_period;
        let start = self.time;
        let mut remaining = period;
        let mut events = 0;
        while remaining > 1e-12 * period {
            let elapsed = period - remaining;
            let used = match self.mode {
                Mode::Stick => self.stick_for(voltage, remaining),
                Mode::Slip(_) | Mode::Smooth => {
                    let h = (period / self.substeps as f64).min(remaining);
                    self.slip_for(voltage, h, start + elapsed)?
                }
                Mode::LuGre => {
                    let h = (period / self.substeps as f64).min(remaining);
                    self.lugre_for(voltage, h, start + elapsed)?
                }
            };
            if used.switched {
                events += 1;
                if events > MAX_EVENTS_PER_PERIOD {
                    return Err(EmbError::Integration {
                        time: start + elapsed,
                        reason: format!("more than {MAX_EVENTS_PER_PERIOD} stick–slip events in one period"),
                    });
                }
            }
            remaining -= used.duration;
        }
        self.time = start + period;
        Ok(())
    }

    /// Stuck: θ and ω fixed, Lm·iq' = −Rm·iq + vq solved exactly up to break-away; the current
    /// is monotone, so the amplifier's limit is a clamp (and no break-away lies beyond it).
    fn stick_for(&mut self, voltage: f64, duration: f64) -> Advance {
        self.current_held = None;
        let p = &self.params;
        let theta = self.state.motor_angle;
        let load = load_torque(p, theta);
        let ts = static_friction(p, theta);
        let tau = p.lm / p.rm;
        let settled = voltage / p.rm;
        let start = self.state.current;
        let upper = (load + ts) / p.kt;
        let lower = (load - ts) / p.kt;
        let breakaway = if settled > upper && upper < p.i_max {
            Some((tau * ((settled - start) / (settled - upper)).ln().max(0.0), upper, 1.0))
        } else if settled < lower && lower > -p.i_max {
            Some((tau * ((start - settled) / (lower - settled)).ln().max(0.0), lower, -1.0))
        } else {
            None
        };
        match breakaway {
            Some((t, threshold, sign)) if t < duration => {
                self.state.current = threshold;
                self.mode = Mode::Slip(sign);
                Advance { duration: t, switched: true }
            }
            _ => {
                let current = settled + (start - settled) * (-duration / tau).exp();
                self.state.current = current.clamp(-p.i_max, p.i_max);
                Advance { duration, switched: false }
            }
        }
    }

    /// Slipping (or smooth friction): one step, cut short at the first event: a zero crossing
    /// of ω, the current reaching its limit, or the held current being released.
    fn slip_for(&mut self, voltage: f64, h: f64, time: f64) -> Result<Advance> {
        let sign = match self.mode {
            Mode::Slip(s) => Some(s),
            _ => None,
        };
        let rhs = ArmatureRhs { p: &self.params, inv: &self.inv, voltage, slip_sign: sign, current_held: self.current_held };
        let x0 = Vector3::new(self.state.motor_angle, self.state.motor_speed, self.state.current);
        // Karnopp slip: RK4 or SDIRK3 per `explicit`; smooth friction: layered or SDIRK3.
        let x1 = match (&mut self.layered, sign) {
            (Some(layer), None) => advance_layered(&rhs, time, &x0, h, h, layer, &mut never())?,
            _ => Hybrid(self.explicit).step(&rhs, time, &x0, h)?,
        };
        let limit = self.params.i_max;
        let reaching = (self.current_held.is_none() && x1[2].abs() > limit).then(|| x1[2].signum());
        // Without the current limit in play only the speed can cross (the common, fast case).
        let quiet = reaching.is_none() && self.current_held.is_none();
        let crossed = if quiet {
            sign.is_some_and(|s| x1[1] * s < 0.0)
        } else {
            self.slip_events(voltage, sign, reaching, &x0).margin(&x1) < 0.0
        };
        if !crossed {
            self.set_armature(&x1);
            let stopped = sign.is_some() && x1[1].abs() <= self.params.eps_v;
            if stopped && self.mode_at_rest() == Mode::Stick {
                self.mode = Mode::Stick;
                return Ok(Advance { duration: h, switched: true });
            }
            return Ok(Advance { duration: h, switched: false });
        }
        self.slip_event(voltage, h, time, sign, reaching, &x0, &x1)
    }

    /// LuGre friction: one SDIRK3 step of [θ, ω, iq, z], cut short where the current reaches its
    /// limit or a held current is released (the only events of the smooth model).
    fn lugre_for(&mut self, voltage: f64, h: f64, time: f64) -> Result<Advance> {
        let lugre = self.lugre.expect("LuGre mode has the LuGre parameters");
        let rhs = LuGreArmatureRhs { p: &self.params, lugre: &lugre, inv: &self.inv, voltage, current_held: self.current_held };
        let s = self.state;
        let x0 = Vector4::new(s.motor_angle, s.motor_speed, s.current, s.bristle);
        let x1 = Sdirk3.step(&rhs, time, &x0, h)?;
        let limit = self.params.i_max;
        let reaching = (self.current_held.is_none() && x1[2].abs() > limit).then(|| x1[2].signum());
        if reaching.is_none() && self.current_held.is_none() {
            self.set_lugre(&x1);
            return Ok(Advance { duration: h, switched: false });
        }
        let events = self.slip_events(voltage, None, reaching, &x0.fixed_rows::<3>(0).into_owned());
        let margin = |x: &Vector4<f64>| events.margin(&x.fixed_rows::<3>(0).into_owned());
        if margin(&x1) >= 0.0 {
            self.set_lugre(&x1);
            return Ok(Advance { duration: h, switched: false });
        }
        let tolerance = 1e-9 * (1.0 + x0[1].abs());
        let (tau, x_event) = locate_event(&Sdirk3, &rhs, time, &x0, &x1, h, margin, tolerance)?;
        let event = events.first(&x_event.fixed_rows::<3>(0).into_owned(), &x1.fixed_rows::<3>(0).into_owned());
        self.set_lugre(&x_event);
        self.take_current_event(event); // ω = 0 is not watched in a LuGre step (no slip sign)
        Ok(Advance { duration: tau, switched: true })
    }

    fn set_lugre(&mut self, x: &Vector4<f64>) {
        self.set_armature(&x.fixed_rows::<3>(0).into_owned());
        self.state.bristle = x[3];
    }

    fn slip_events(&self, voltage: f64, slip_sign: Option<f64>, reaching: Option<f64>, x0: &Vector3<f64>) -> SlipEvents<'_> {
        SlipEvents { p: &self.params, voltage, slip_sign, reaching, held: self.current_held, scale: 1.0 + x0[1].abs() }
    }

    /// The rest of a slip step that crossed an event: locate it and switch (kept out of the hot
    /// path, which it would otherwise slow by a third).
    #[cold]
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn slip_event(
        &mut self,
        voltage: f64,
        h: f64,
        time: f64,
        sign: Option<f64>,
        reaching: Option<f64>,
        x0: &Vector3<f64>,
        x1: &Vector3<f64>,
    ) -> Result<Advance> {
        let rhs = ArmatureRhs { p: &self.params, inv: &self.inv, voltage, slip_sign: sign, current_held: self.current_held };
        let events = self.slip_events(voltage, sign, reaching, x0);
        let tolerance = 1e-9 * (1.0 + x0[1].abs());
        let (tau, x_event) = locate_event(&Hybrid(self.explicit), &rhs, time, x0, x1, h, |x| events.margin(x), tolerance)?;
        let event = events.first(&x_event, x1);
        self.set_armature(&x_event);
        if let Some(s) = self.take_current_event(event) {
            self.state.motor_speed = 0.0;
            self.mode = match self.mode_at_rest() {
                // Crossing means the net torque opposes s; re-slipping the same way is round-off.
                Mode::Slip(again) if again == s => Mode::Stick,
                other => other,
            };
        }
        Ok(Advance { duration: tau, switched: true })
    }

    /// Apply a current-limit event at the event state (iq kept in range whichever of two events
    /// within the tolerance of each other is taken); a speed zero is returned to the caller.
    fn take_current_event(&mut self, event: SlipEvent) -> Option<f64> {
        let limit = self.params.i_max;
        self.state.current = self.state.current.clamp(-limit, limit);
        match event {
            SlipEvent::LimitReached(c) => {
                self.state.current = c * limit;
                self.current_held = Some(c);
                None
            }
            SlipEvent::LimitReleased => {
                self.current_held = None;
                None
            }
            SlipEvent::SpeedZero(s) => Some(s),
        }
    }

    fn set_armature(&mut self, x: &Vector3<f64>) {
        self.state.motor_angle = x[0];
        self.state.motor_speed = x[1];
        self.state.current = x[2];
    }
}

/// How long a phase lasted and whether it ended in a mode switch.
struct Advance {
    duration: f64,
    switched: bool,
}

/// Number of current-loop periods in `duration` (must be a positive integer multiple).
pub fn periods_in(duration: f64, period: f64) -> Result<usize> {
    let count = (duration / period).round();
    if !(duration.is_finite() && duration > 0.0)
        || count < 1.0
        || (count * period - duration).abs() > 1e-9 * duration
    {
        return Err(EmbError::InvalidInput {
            name: "dt",
            reason: format!(
                "{duration} s; the full-order model needs a positive integer multiple of the \
                 current-loop period {period} s"
            ),
        });
    }
    Ok(count as usize)
}

/// Clamp force of a full-order state [N].
pub fn state_clamp_force(p: &EmbParams, s: &FullState) -> f64 {
    clamp_force(p, s.motor_angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::stiffness::motor_angle;

    fn plant_at(force: f64, friction: FrictionModel) -> FullOrderPlant {
        let p = EmbParams::optimised();
        let theta = motor_angle(&p, force).unwrap();
        let x0 = FullState { motor_angle: theta, ..Default::default() };
        FullOrderPlant::new(p, friction, 1, x0).unwrap()
    }

    #[test]
    fn torque_below_breakaway_leaves_the_motor_still() {
        let mut plant = plant_at(0.0, FrictionModel::Karnopp);
        plant.state.motor_angle = -2.0; // air gap: Ts = Ts0
        let ts0 = plant.params.ts0;
        plant.advance(0.5 * ts0, 1.0).unwrap();
        assert_eq!(plant.state().motor_angle, -2.0);
        assert_eq!(plant.state().motor_speed, 0.0);
        plant.advance(3.0 * ts0, 0.05).unwrap();
        assert!(plant.state().motor_angle > -2.0 + 1e-3);
    }

    #[test]
    fn self_locking_holds_clamp_force_at_zero_torque() {
        let mut plant = plant_at(10_000.0, FrictionModel::Karnopp);
        let theta = plant.state().motor_angle;
        plant.advance(0.0, 1.0).unwrap();
        assert_eq!(plant.state().motor_angle, theta);
        // Releasing needs a negative torque beyond Ts − Tl.
        plant.advance(-1.0, 0.05).unwrap();
        assert!(plant.state().motor_angle < theta - 1e-3);
    }

    #[test]
    fn voltage_never_exceeds_its_limit() {
        let mut plant = plant_at(0.0, FrictionModel::Karnopp);
        for k in 0..500 {
            let tref = if (k / 50) % 2 == 0 { 3.0 } else { -3.0 };
            assert!(plant.voltage_for(tref).abs() <= 42.0);
            plant.advance(tref, 2e-4).unwrap();
        }
    }

    #[test]
    fn the_amplifier_holds_the_current_at_its_limit() {
        for friction in [FrictionModel::Karnopp, FrictionModel::Smooth] {
            for scale in [1.0, 0.5] {
                let mut plant = plant_at(0.0, friction);
                plant.params.i_max *= scale;
                let limit = plant.params.i_max;
                let mut at_limit = 0;
                for k in 0..1500 {
                    let tref = if k < 500 || k >= 1000 { 3.0 } else { -3.0 };
                    plant.advance(tref, 2e-4).unwrap();
                    let s = plant.state();
                    assert!(s.current.abs() <= limit, "{friction:?} ×{scale}: iq = {} A > {limit} A", s.current);
                    assert!(plant.voltage_for(tref).abs() <= plant.params.vq_max);
                    at_limit += usize::from(s.current.abs() == limit);
                }
                // The PI overshoots its reference (Kt·iq ≈ 3.3 N·m without the limit), so the default
                // limit engages briefly after each reversal; half of it holds almost throughout.
                let expected = if scale == 1.0 { 2 } else { 1400 };
                assert!(at_limit >= expected, "{friction:?} ×{scale}: the limit held {at_limit} periods");
            }
        }
        let p = EmbParams::optimised();
        let over = FullState { current: 1.01 * p.i_max, ..Default::default() };
        assert!(FullOrderPlant::new(p, FrictionModel::Karnopp, 1, over).is_err());
    }

    #[test]
    fn rejects_non_multiple_durations() {
        let mut plant = plant_at(0.0, FrictionModel::Smooth);
        assert!(plant.advance(0.0, 3e-4).is_err());
        assert!(plant.advance(0.0, -2e-4).is_err());
        assert!(plant.advance(f64::NAN, 2e-4).is_err());
    }
}
