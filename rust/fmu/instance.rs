//! One FMU instance through FMI's life cycle (instantiated → initialisation → step mode →
//! terminated), the same for FMI 2.0 and 3.0: parameters and inputs set by value reference, the
//! unit built when initialisation ends, communication steps of whole current-loop periods, and
//! the state a host saves, restores and serialises.
//!
//! A sampled unit (a controller, alone or in the loop, or a judder compensator) samples at the instants
//! k·control_period. Its command at an instant depends on the inputs at that instant, which the
//! host may set after reading the outputs there: the instance samples a copy when an output is
//! read (so the outputs at t are those of the inputs at t, as in `simulate_closed_loop`'s rows)
//! and keeps it for the step only while the inputs are unchanged.

use serde::{Deserialize, Serialize};

use super::config::{FmuConfig, PlantInput, Unit};
use super::variables::{variables, Causality, Output, Slot, Variable};
use crate::control::controller::Controller;
use crate::control::reference::ForceReference;
use crate::control::{ClampForceController, Measurement};
use crate::error::{EmbError, Result};
use crate::judder::{BtvCompensator, Compensator, DiscMeasurement};
use crate::params::EmbParams;
use crate::plant::friction::model::Friction;
use crate::plant::open_loop::{finite_sample, Plant};
use crate::plant::stiffness::Stiffness;
use crate::plant::stiffness::Polynomial;
use crate::sim::emb::Emb;
use crate::sim::resources::never;

/// Where an instance is in FMI's life cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// A step failed (the integrator could not advance); only reset or free remain.
    Failed,
}

/// What a unit runs once initialised.
#[derive(Debug, Clone, Serialize, Deserialize)]
enum System {
    Plant(Plant, PlantInput),
    ClosedLoop(Emb),
    Controller { controller: Controller, command: f64 },
    Compensator { compensator: Compensator, command: f64 },
}

/// Everything about an instance that changes: what FMI's FMU state saves and restores.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct State {
    phase: Phase,
    /// Parameter and input values, indexed by value reference − 1 (outputs: unused).
    values: Vec<f64>,
    start_time: f64,
    /// Base periods done since the start.
    step: u64,
    system: Option<System>,
    /// The system sampled at the present instant, with the inputs it was sampled with.
    sampled: Option<(Inputs, System)>,
}

/// The layout of a serialised state; a state of another layout or build is refused.
const STATE_FORMAT: u32 = 1;

/// The serialised form: the state with the layout, the build and the FMU it belongs to.
#[derive(Serialize, Deserialize)]
struct Saved {
    format: u32,
    version: String,
    token: String,
    state: State,
}

/// One instance of an exported FMU.
#[derive(Debug, Clone)]
pub struct Instance {
    config: FmuConfig,
    variables: Vec<Variable>,
    /// The inputs' indices in `variables` (contiguous, after the parameters).
    inputs: std::ops::Range<usize>,
    state: State,
}

/// The most inputs a unit has (a controller alone: measurement and reference).
const MAX_INPUTS: usize = 6;

/// A unit's input values, unused entries 0 (a copy: no allocation per step).
type Inputs = [f64; MAX_INPUTS];

/// The value reference of the time.
pub const TIME: u32 = 0;

fn fmi_error(call: &'static str, reason: impl Into<String>) -> EmbError {
    EmbError::Fmi { call, reason: reason.into() }
}

impl Instance {
    pub fn new(config: FmuConfig) -> Self {
        let variables = variables(&config);
        let values = variables.iter().map(|v| v.start.unwrap_or(f64::NAN)).collect();
        let state = State { phase: Phase::Instantiated, values, start_time: 0.0, step: 0, system: None, sampled: None };
        let first = variables.iter().position(|v| v.causality == Causality::Input).unwrap_or(0);
        let count = variables.iter().filter(|v| v.causality == Causality::Input).count();
        assert!(count <= MAX_INPUTS && variables[first..first + count].iter().all(|v| v.causality == Causality::Input));
        Self { config, variables, inputs: first..first + count, state }
    }

    pub fn config(&self) -> &FmuConfig {
        &self.config
    }

    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    pub fn phase(&self) -> Phase {
        self.state.phase
    }

    /// The instance's time: the start time plus the communication steps done [s].
    pub fn time(&self) -> f64 {
        self.state.start_time + self.state.step as f64 * self.config.base_period()
    }

    fn expect_phase(&self, call: &'static str, allowed: &[Phase]) -> Result<()> {
        if allowed.contains(&self.state.phase) {
            return Ok(());
        }
        let names: Vec<String> = allowed.iter().map(|p| format!("{p:?}")).collect();
        Err(fmi_error(call, format!("called in the {:?} state; allowed in {}", self.state.phase, names.join(" or "))))
    }

    pub fn enter_initialization(&mut self, start_time: f64) -> Result<()> {
        self.expect_phase("EnterInitializationMode", &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(fmi_error("EnterInitializationMode", format!("startTime = {start_time}; must be finite")));
        }
        self.state.start_time = start_time;
        self.state.phase = Phase::Initialization;
        Ok(())
    }

    /// Build the unit from the parameters as set; an invalid parameter is an error naming it.
    pub fn exit_initialization(&mut self) -> Result<()> {
        self.expect_phase("ExitInitializationMode", &[Phase::Initialization])?;
        self.ensure_built()?;
        if let Some(i) = self.variables.iter().position(|v| v.causality == Causality::Input && v.name == "clamp_force_reference") {
            self.check_force_reference(i, self.state.values[i])?;
        }
        self.state.phase = Phase::Step;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<()> {
        self.expect_phase("Terminate", &[Phase::Step, Phase::Failed])?;
        self.state.phase = Phase::Terminated;
        Ok(())
    }

    /// After an internal error: only reset or free remain.
    pub fn fail(&mut self) {
        self.state.phase = Phase::Failed;
    }

    /// Back to the state right after instantiation, every variable at its start value.
    pub fn reset(&mut self) {
        *self = Self::new(self.config.clone());
    }

    fn variable(&self, call: &'static str, value_reference: u32) -> Result<&Variable> {
        let index = (value_reference as usize).wrapping_sub(1);
        self.variables
            .get(index)
            .ok_or_else(|| fmi_error(call, format!("unknown value reference {value_reference}; this FMU has 1..={}", self.variables.len())))
    }

    /// Set a parameter (before initialisation ends) or an input (any time before termination).
    pub fn set(&mut self, value_reference: u32, value: f64) -> Result<()> {
        if value_reference == TIME {
            return Err(fmi_error("SetReal", "`time` is the independent variable and cannot be set"));
        }
        let v = self.variable("SetReal", value_reference)?;
        let (causality, is_force_reference) = (v.causality, v.name == "clamp_force_reference");
        let name = || self.variables[value_reference as usize - 1].name.clone();
        if !value.is_finite() {
            return Err(fmi_error("SetReal", format!("`{}` = {value}: must be finite", name())));
        }
        match causality {
            Causality::Output => return Err(fmi_error("SetReal", format!("`{}` is an output and cannot be set", name()))),
            Causality::Parameter => {
                if !matches!(self.state.phase, Phase::Instantiated | Phase::Initialization) {
                    return Err(fmi_error("SetReal", format!("parameter `{}` is fixed once initialisation has ended", name())));
                }
                let exported = self.config.params.current_loop_period;
                if matches!(self.variables[value_reference as usize - 1].slot, Slot::Param("current_loop_period")) && value != exported {
                    return Err(fmi_error(
                        "SetReal",
                        format!("`current_loop_period` is the FMU's fixed internal step ({exported} s); export the FMU with another period to change it"),
                    ));
                }
                self.state.system = None;
                self.state.sampled = None;
            }
            Causality::Input => {
                self.expect_phase("SetReal", &[Phase::Instantiated, Phase::Initialization, Phase::Step])?;
                if is_force_reference && self.state.system.is_some() {
                    self.check_force_reference(value_reference as usize - 1, value)?;
                }
            }
        }
        self.state.values[value_reference as usize - 1] = value;
        Ok(())
    }

    /// A clamp-force reference must lie in [0, Fcl_max] of the built unit.
    fn check_force_reference(&self, index: usize, value: f64) -> Result<()> {
        let limit = match &self.state.system {
            Some(System::ClosedLoop(emb)) => emb.params().fcl_max,
            _ => self.config.params.fcl_max,
        };
        if !(0.0..=limit).contains(&value) {
            let name = &self.variables[index].name;
            return Err(fmi_error("SetReal", format!("`{name}` = {value} N is outside [0, Fcl_max = {limit}] N")));
        }
        Ok(())
    }

    /// A variable's value; outputs exist from initialisation mode on. Value reference 0 is the
    /// time (FMI 3.0's independent variable).
    pub fn get(&mut self, value_reference: u32) -> Result<f64> {
        if value_reference == TIME {
            return Ok(self.time());
        }
        let v = self.variable("GetReal", value_reference)?;
        let Slot::Output(output) = v.slot else {
            return Ok(self.state.values[value_reference as usize - 1]);
        };
        self.expect_phase("GetReal", &[Phase::Initialization, Phase::Step, Phase::Terminated, Phase::Failed])?;
        self.ensure_built()?;
        let inputs = self.inputs();
        let system = if self.due() { self.sampled_now()? } else { self.state.system.as_ref().expect("built above") };
        Ok(output_of(system, output, &inputs))
    }

    /// Advance from `current_time` by `step_size` [s], a whole multiple of the base period.
    pub fn do_step(&mut self, current_time: f64, step_size: f64) -> Result<()> {
        self.expect_phase("DoStep", &[Phase::Step])?;
        let base = self.config.base_period();
        let now = self.time();
        // Hosts compute times by sums and products of floats: both checks allow 1e-6 of the FMU's
        // step (0.2 ns at 200 µs), and the FMU keeps its own time on the exact grid.
        if !((current_time - now).abs() <= 1e-6 * base) {
            return Err(fmi_error("DoStep", format!("currentCommunicationPoint = {current_time} s, but the FMU is at {now} s")));
        }
        let periods = (step_size / base).round();
        if !(step_size.is_finite() && periods >= 1.0 && (periods * base - step_size).abs() <= 1e-6 * base) {
            return Err(fmi_error("DoStep", format!("communicationStepSize = {step_size} s is not a whole multiple (≥ 1) of the FMU's step {base} s")));
        }
        let periods = periods as u64;
        let result = self.advance(periods);
        if result.is_err() {
            self.state.phase = Phase::Failed;
        }
        result
    }

    /// The present state (FMI's get FMU state).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Restore a state saved from an instance of the same FMU (FMI's set FMU state).
    pub fn set_state(&mut self, state: &State) -> Result<()> {
        if state.values.len() != self.variables.len() {
            return Err(fmi_error("SetFMUState", "the state belongs to another FMU"));
        }
        self.state = state.clone();
        Ok(())
    }

    pub fn serialize_state(&self, state: &State) -> Vec<u8> {
        let saved = Saved { format: STATE_FORMAT, version: env!("CARGO_PKG_VERSION").into(), token: self.config.token.clone(), state: state.clone() };
        postcard::to_allocvec(&saved).expect("the state is plain data")
    }

    pub fn deserialize_state(&self, bytes: &[u8]) -> Result<State> {
        let saved: Saved = postcard::from_bytes(bytes).map_err(|e| fmi_error("DeserializeFMUState", format!("not a serialised state of this FMU: {e}")))?;
        if saved.format != STATE_FORMAT || saved.version != env!("CARGO_PKG_VERSION") {
            return Err(fmi_error("DeserializeFMUState", format!("the state was serialised by embcore {} (format {}); this is {} (format {STATE_FORMAT})", saved.version, saved.format, env!("CARGO_PKG_VERSION"))));
        }
        if saved.token != self.config.token || saved.state.values.len() != self.variables.len() {
            return Err(fmi_error("DeserializeFMUState", "the state was serialised by another FMU"));
        }
        Ok(saved.state)
    }

    fn inputs(&self) -> Inputs {
        let mut inputs = [0.0; MAX_INPUTS];
        let values = &self.state.values[self.inputs.clone()];
        inputs[..values.len()].copy_from_slice(values);
        inputs
    }

    /// The parameter set as the parameters stand now, validated.
    fn params(&self) -> Result<EmbParams> {
        let mut p = self.config.params;
        let mut coefficients = Vec::new();
        for v in self.variables.iter().filter(|v| v.causality == Causality::Parameter) {
            let value = self.state.values[v.value_reference as usize - 1];
            match v.slot {
                Slot::Param(name) => *p.field_mut(name).expect("parameter slots name fields") = value,
                Slot::Stiffness(_) => coefficients.push(value),
                Slot::LuGre(i) => {
                    if let Friction::LuGre { sigma0, sigma1 } = &mut p.friction {
                        *[sigma0, sigma1][i] = value;
                    }
                }
                _ => {}
            }
        }
        p.stiffness = match (p.stiffness, coefficients.as_slice()) {
            (Stiffness::Cubic { .. }, &[k1, k2]) => Stiffness::Cubic { k1, k2 },
            (Stiffness::Polynomial(_), c) if !c.is_empty() => Stiffness::Polynomial(Polynomial::new(c)?),
            (unchanged, _) => unchanged,
        };
        p.validate()?;
        Ok(p)
    }

    fn initial_state(&self) -> Vec<f64> {
        self.variables.iter().filter(|v| matches!(v.slot, Slot::Initial(_))).map(|v| self.state.values[v.value_reference as usize - 1]).collect()
    }

    fn ensure_built(&mut self) -> Result<()> {
        if self.state.system.is_some() {
            return Ok(());
        }
        let system = match &self.config.unit {
            Unit::Plant { model, input } => System::Plant(Plant::new(self.params()?, model.kind(), &self.initial_state())?, *input),
            Unit::ClosedLoop { model, controller, control_period, sensors } => {
                let plant = Plant::new(self.params()?, model.kind(), &self.initial_state())?;
                let mut controller = controller.clone();
                controller.reset();
                System::ClosedLoop(Emb::new(plant, controller, *sensors, *control_period)?)
            }
            Unit::Controller { controller, .. } => {
                let mut controller = controller.clone();
                controller.reset();
                System::Controller { controller, command: 0.0 }
            }
            Unit::Compensator { compensator } => {
                let mut compensator = compensator.clone();
                compensator.reset();
                System::Compensator { compensator, command: 0.0 }
            }
        };
        self.state.system = Some(system);
        Ok(())
    }

    /// Base periods between samples of a sampled unit (None: the plant alone).
    fn sample_every(&self) -> Option<u64> {
        match self.state.system.as_ref()? {
            System::Plant(..) => None,
            System::ClosedLoop(emb) => Some(emb.control_every()),
            System::Controller { .. } | System::Compensator { .. } => Some(1),
        }
    }

    /// Whether the present instant is a sample instant.
    fn due(&self) -> bool {
        self.sample_every().is_some_and(|every| self.state.step % every == 0)
    }

    /// The system sampled now with the present inputs (sampled again if they changed).
    fn sampled_now(&mut self) -> Result<&System> {
        let inputs = self.inputs();
        if self.state.sampled.as_ref().is_none_or(|(with, _)| *with != inputs) {
            let mut system = self.state.system.clone().expect("built before sampling");
            sample(&mut system, &inputs);
            self.state.sampled = Some((inputs, system));
        }
        Ok(&self.state.sampled.as_ref().expect("set above").1)
    }

    fn advance(&mut self, mut periods: u64) -> Result<()> {
        if self.due() {
            self.sampled_now()?;
            let (_, sampled) = self.state.sampled.take().expect("sampled above");
            self.state.system = Some(sampled);
        }
        let inputs = self.inputs();
        let every = self.sample_every();
        let system = self.state.system.as_mut().expect("built at initialisation");
        while periods > 0 {
            let to_sample = every.map_or(periods, |e| e - self.state.step % e);
            let n = to_sample.min(periods);
            let end = self.state.start_time + (self.state.step + n) as f64 * self.config.base_period();
            match system {
                System::Plant(plant, input) => {
                    match input {
                        PlantInput::TorqueReference => plant.advance_periods(inputs[0], n as usize)?,
                        PlantInput::Voltage => plant.advance_periods_voltage(inputs[0], n as usize)?,
                    }
                    finite_sample(plant.sample(0.0), end)?;
                }
                System::ClosedLoop(emb) => {
                    emb.advance(n, &mut never())?;
                    finite_sample(emb.sample(), end)?;
                }
                System::Controller { .. } | System::Compensator { .. } => {}
            }
            self.state.step += n;
            periods -= n;
            if periods > 0 {
                sample(system, &inputs);
            }
        }
        self.state.sampled = None;
        Ok(())
    }
}

/// Sample a controller (alone or in the loop) with the inputs; a plant alone has nothing to sample.
fn sample(system: &mut System, inputs: &[f64]) {
    match system {
        System::Plant(..) => {}
        System::ClosedLoop(emb) => emb.control(&ForceReference { clamp_force: inputs[0], rate: 0.0, acceleration: 0.0 }),
        System::Controller { controller, command } => {
            let measurement = Measurement { clamp_force: inputs[0], motor_angle: inputs[1], motor_speed: inputs[2] };
            let reference = ForceReference { clamp_force: inputs[3], rate: inputs[4], acceleration: inputs[5] };
            *command = controller.step(&measurement, &reference);
        }
        System::Compensator { compensator, command } => {
            *command = compensator.step(inputs[0], inputs[1], &DiscMeasurement { angle: inputs[2], speed: inputs[3] });
        }
    }
}

fn output_of(system: &System, output: Output, inputs: &[f64]) -> f64 {
    let (s, current, command) = match system {
        System::Plant(plant, PlantInput::TorqueReference) => {
            let s = plant.sample(inputs[0]);
            (s, s.current.unwrap_or(f64::NAN), inputs[0])
        }
        System::Plant(plant, PlantInput::Voltage) => {
            let mut s = plant.sample(0.0);
            if let Plant::Full(full) = plant {
                let p = full.params();
                s.voltage = Some(full.applied_voltage(inputs[0].clamp(-p.vq_max, p.vq_max)));
            }
            (s, s.current.unwrap_or(f64::NAN), f64::NAN)
        }
        System::ClosedLoop(emb) => {
            let s = emb.sample();
            (s, emb.current(&s), emb.command())
        }
        System::Controller { command, .. } | System::Compensator { command, .. } => return *command,
    };
    match output {
        Output::ClampForce => s.clamp_force,
        Output::MotorAngle => s.motor_angle,
        Output::MotorSpeed => s.motor_speed,
        Output::MotorCurrent => current,
        Output::Voltage => s.voltage.unwrap_or(f64::NAN),
        Output::MotorTorque => s.motor_torque,
        Output::TorqueReference => command,
        Output::ClampForceReference => f64::NAN,
    }
}
