//! The variables an FMU exposes, numbered by their value reference: every scalar parameter
//! (Tables 3.1/4.3 and the stiffness curve's and LuGre's coefficients), the initial state, the
//! inputs and the outputs, each with its unit and description. The exporter writes
//! `modelDescription.xml` from this list and the instance maps value references through it.

use crate::params::EmbParams;
use crate::plant::friction::model::Friction;
use crate::plant::stiffness::Stiffness;

use super::config::{FmuConfig, PlantInput, Unit};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation ends, then constant.
    Fixed,
    /// Changes at any time (the plant's inputs and outputs).
    Continuous,
    /// Changes at sample instants only (a controller's inputs and command).
    Discrete,
}

impl Variability {
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        }
    }
}

/// What a value reference stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// A scalar field of [`EmbParams`] (its name in [`FIELD_NAMES`]).
    Param(&'static str),
    /// Coefficient i of the stiffness curve: k1, k2 of the cubic, c_(i+1) of a polynomial.
    Stiffness(usize),
    /// LuGre's σ0 (0) or σ1 (1).
    LuGre(usize),
    /// Element i of the initial plant state [θ, ω, iq, e0].
    Initial(usize),
    /// Input i of [`Instance`](super::Instance)'s input vector.
    Input(usize),
    Output(Output),
}

/// The quantities an FMU can output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    ClampForce,
    MotorAngle,
    MotorSpeed,
    MotorCurrent,
    Voltage,
    MotorTorque,
    /// The command Tm_ref [N·m] (a controller's output, held between its samples).
    TorqueReference,
    /// A judder compensator's clamp-force reference Fcl_r [N], held between its samples.
    ClampForceReference,
}

/// One FMI variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    /// The unit, spelled as FMI's unit definitions spell it ("N.m", "rad/s"); "" for none.
    pub unit: &'static str,
    /// The start value (parameters and inputs); outputs are calculated.
    pub start: Option<f64>,
    pub description: String,
    pub slot: Slot,
    /// For an output: whether it depends on the inputs at the same instant (direct feed-through).
    pub feedthrough: bool,
}

/// Unit and description of each parameter field (the thesis' symbols of Table 3.1).
fn field_meta(name: &str) -> (&'static str, &'static str) {
    match name {
        "J" => ("kg.m2", "lumped moment of inertia J"),
        "Kt" => ("N.m/A", "motor torque constant Kt"),
        "Kb" => ("V.s/rad", "back-EMF constant Kb"),
        "Lm" => ("H", "armature inductance Lm"),
        "N" => ("m/rad", "gear ratio N (load torque = N·Fcl)"),
        "Rm" => ("Ohm", "armature resistance Rm"),
        "TC" => ("N.m", "Coulomb friction TC"),
        "Ts0" => ("N.m", "static friction at zero clamp force Ts0 (3.11)"),
        "Tv" => ("N.m.s/rad", "viscous friction Tv"),
        "mu_s" => ("m", "load-dependent static friction coefficient mu_s [N·m/N] (3.11)"),
        "omega_s" => ("rad/s", "Stribeck velocity omega_s"),
        "eps" => ("s/rad", "slope of tanh in the smooth friction model (3.12)"),
        "eps_v" => ("rad/s", "zero-velocity band of the Karnopp model (3.10)"),
        "kcp" => ("V/A", "current-loop proportional gain kcp (3.14)"),
        "kci" => ("V/(A.s)", "current-loop integral gain kci (3.14)"),
        "current_loop_period" => ("s", "current-loop sample period (the FMU's internal step)"),
        "Fcl_max" => ("N", "clamp-force limit"),
        "Tm_max" => ("N.m", "motor-torque limit"),
        "vq_max" => ("V", "quadrature-voltage limit of the amplifier"),
        "omega_max" => ("rad/s", "motor-speed limit of the amplifier"),
        "i_max" => ("A", "amplifier current limit |iq| <= i_max"),
        _ => ("", ""),
    }
}

/// The unit of the stiffness coefficient multiplying θ^power.
fn stiffness_unit(power: usize) -> &'static str {
    ["N/rad", "N/rad2", "N/rad3", "N/rad4", "N/rad5", "N/rad6", "N/rad7", "N/rad8"][power - 1]
}

/// Every unit a variable list may use, with its SI base-unit exponents (kg, m, s, A, rad).
pub const UNITS: [(&str, [i32; 5]); 30] = [
    ("kg.m2", [1, 2, 0, 0, 0]),
    ("N.m/A", [1, 2, -2, -1, 0]),
    ("V.s/rad", [1, 2, -2, -1, -1]),
    ("H", [1, 2, -2, -2, 0]),
    ("m/rad", [0, 1, 0, 0, -1]),
    ("Ohm", [1, 2, -3, -2, 0]),
    ("N.m", [1, 2, -2, 0, 0]),
    ("N.m.s/rad", [1, 2, -1, 0, -1]),
    ("N.m/rad", [1, 2, -2, 0, -1]),
    ("m", [0, 1, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 0, 1]),
    ("s/rad", [0, 0, 1, 0, -1]),
    ("V/A", [1, 2, -3, -2, 0]),
    ("V/(A.s)", [1, 2, -4, -2, 0]),
    ("s", [0, 0, 1, 0, 0]),
    ("N", [1, 1, -2, 0, 0]),
    ("N/s", [1, 1, -3, 0, 0]),
    ("N/s2", [1, 1, -4, 0, 0]),
    ("V", [1, 2, -3, -1, 0]),
    ("A", [0, 0, 0, 1, 0]),
    ("A.s", [0, 0, 1, 1, 0]),
    ("N/rad", [1, 1, -2, 0, -1]),
    ("N/rad2", [1, 1, -2, 0, -2]),
    ("N/rad3", [1, 1, -2, 0, -3]),
    ("N/rad4", [1, 1, -2, 0, -4]),
    ("N/rad5", [1, 1, -2, 0, -5]),
    ("N/rad6", [1, 1, -2, 0, -6]),
    ("N/rad7", [1, 1, -2, 0, -7]),
    ("N/rad8", [1, 1, -2, 0, -8]),
];

const INITIAL_STATE: [(&str, &str, &str); 4] = [
    ("initial_motor_angle", "rad", "initial motor angle θ(0), 0 where the pads touch the disc"),
    ("initial_motor_speed", "rad/s", "initial motor speed ω(0)"),
    ("initial_motor_current", "A", "initial armature current iq(0)"),
    ("initial_current_integrator", "A.s", "initial state e0(0) of the current-loop PI's integrator"),
];

/// The variables of `config`, value references 1, 2, … in this order: parameters, initial
/// state, inputs, outputs.
pub fn variables(config: &FmuConfig) -> Vec<Variable> {
    let mut list = Vec::new();
    let mut push = |name: String, causality, variability, unit, start, description: String, slot, feedthrough| {
        let value_reference = list.len() as u32 + 1;
        list.push(Variable { name, value_reference, causality, variability, unit, start, description, slot, feedthrough });
    };
    let p = &config.params;
    let has_plant = matches!(config.unit, Unit::Plant { .. } | Unit::ClosedLoop { .. });
    if has_plant {
        for (name, value) in p.fields() {
            let (unit, description) = field_meta(name);
            push(name.into(), Causality::Parameter, Variability::Fixed, unit, Some(value), description.into(), Slot::Param(name), false);
        }
        for (i, (name, unit, value)) in stiffness_coefficients(p).into_iter().enumerate() {
            let description = format!("stiffness-curve coefficient {name} of Fcl(θ) (3.8)");
            push(name, Causality::Parameter, Variability::Fixed, unit, Some(value), description, Slot::Stiffness(i), false);
        }
        if let Friction::LuGre { sigma0, sigma1 } = p.friction {
            push("sigma0".into(), Causality::Parameter, Variability::Fixed, "N.m/rad", Some(sigma0), "LuGre bristle stiffness σ0".into(), Slot::LuGre(0), false);
            push("sigma1".into(), Causality::Parameter, Variability::Fixed, "N.m.s/rad", Some(sigma1), "LuGre bristle damping σ1".into(), Slot::LuGre(1), false);
        }
        for (i, (name, unit, description)) in INITIAL_STATE.into_iter().enumerate() {
            push(name.into(), Causality::Parameter, Variability::Fixed, unit, Some(0.0), description.into(), Slot::Initial(i), false);
        }
    }
    let (inputs, variability): (&[(&str, &str, &str)], _) = match config.unit {
        Unit::Plant { input: PlantInput::TorqueReference, .. } => (&[("torque_reference", "N.m", "motor-torque reference Tm_ref, limited to ±Tm_max by the amplifier")], Variability::Continuous),
        Unit::Plant { input: PlantInput::Voltage, .. } => (&[("voltage_command", "V", "amplifier voltage vq (the current loop off), limited to ±vq_max")], Variability::Continuous),
        Unit::ClosedLoop { .. } => (&[("clamp_force_reference", "N", "clamp-force reference, in [0, Fcl_max], sampled by the controller")], Variability::Continuous),
        Unit::Controller { .. } => (&CONTROLLER_INPUTS, Variability::Discrete),
        Unit::Compensator { .. } => (&COMPENSATOR_INPUTS, Variability::Discrete),
    };
    for (i, (name, unit, description)) in inputs.iter().enumerate() {
        push((*name).into(), Causality::Input, variability, unit, Some(0.0), (*description).into(), Slot::Input(i), false);
    }
    for (output, feedthrough) in outputs(&config.unit) {
        let (name, unit, description) = output_meta(output);
        let sampled = matches!(output, Output::TorqueReference | Output::ClampForceReference);
        let variability = if sampled { Variability::Discrete } else { Variability::Continuous };
        push(name.into(), Causality::Output, variability, unit, None, description.into(), Slot::Output(output), feedthrough);
    }
    list
}

/// The inputs of a controller alone: what it measures and its reference.
pub const CONTROLLER_INPUTS: [(&str, &str, &str); 6] = [
    ("clamp_force", "N", "measured clamp force"),
    ("motor_angle", "rad", "encoder motor angle relative to the contact point"),
    ("motor_speed", "rad/s", "measured motor speed"),
    ("clamp_force_reference", "N", "clamp-force reference, in [0, Fcl_max]"),
    ("clamp_force_reference_rate", "N/s", "rate of the clamp-force reference"),
    ("clamp_force_reference_acceleration", "N/s2", "acceleration of the clamp-force reference"),
];

/// The inputs of a judder compensator alone (the AFC uses the disc angle, the LPV does not).
pub const COMPENSATOR_INPUTS: [(&str, &str, &str); 4] = [
    ("measured_brake_torque", "N.m", "brake torque Tb from the torque sensor"),
    ("brake_torque_reference", "N.m", "brake-torque reference Tb_r"),
    ("disc_angle", "rad", "disc (wheel) angle θd from an encoder"),
    ("wheel_speed", "rad/s", "measured wheel speed ω_d"),
];

/// The outputs of a unit, each with whether it depends on the inputs at the same instant: the
/// voltage is the PI's response to the present reference (or, with the loop off, the input); a controller's command (and, in the
/// closed loop, the voltage it causes) is computed from the reference sampled now.
fn outputs(unit: &Unit) -> Vec<(Output, bool)> {
    use Output::*;
    let plant = [(ClampForce, false), (MotorAngle, false), (MotorSpeed, false), (MotorCurrent, false), (MotorTorque, false), (Voltage, true)];
    match unit {
        Unit::Plant { input: PlantInput::TorqueReference, .. } => plant.to_vec(),
        Unit::Plant { input: PlantInput::Voltage, .. } => plant.into_iter().map(|(o, _)| (o, o == Voltage)).collect(),
        Unit::ClosedLoop { .. } => plant.into_iter().chain([(TorqueReference, true)]).collect(),
        Unit::Controller { .. } => vec![(TorqueReference, true)],
        Unit::Compensator { .. } => vec![(ClampForceReference, true)],
    }
}

fn output_meta(output: Output) -> (&'static str, &'static str, &'static str) {
    match output {
        Output::ClampForce => ("clamp_force", "N", "clamp force Fcl(θ) (3.8)"),
        Output::MotorAngle => ("motor_angle", "rad", "motor angle θ, 0 where the pads touch the disc"),
        Output::MotorSpeed => ("motor_speed", "rad/s", "motor speed ω"),
        Output::MotorCurrent => ("motor_current", "A", "armature current iq"),
        Output::Voltage => ("voltage", "V", "quadrature voltage vq of the current loop, within ±vq_max"),
        Output::MotorTorque => ("motor_torque", "N.m", "motor torque Kt·iq"),
        Output::TorqueReference => ("torque_reference", "N.m", "the controller's motor-torque command Tm_ref, held between its samples"),
        Output::ClampForceReference => ("clamp_force_reference", "N", "the compensator's clamp-force reference Fcl_r in [0, Fcl_max], held between its samples"),
    }
}

/// (name, unit, value) of the curve's coefficients that are parameters: k1, k2 of the cubic,
/// c1 … cd of a polynomial; a table's points travel in the configuration and are not parameters.
pub fn stiffness_coefficients(p: &EmbParams) -> Vec<(String, &'static str, f64)> {
    match &p.stiffness {
        Stiffness::Cubic { k1, k2 } => vec![("k1".into(), "N/rad3", *k1), ("k2".into(), "N/rad2", *k2)],
        Stiffness::Polynomial(poly) => {
            poly.coefficients().iter().enumerate().map(|(i, c)| (format!("c{}", i + 1), stiffness_unit(i + 1), *c)).collect()
        }
        Stiffness::Table(_) => Vec::new(),
    }
}

/// Every name of [`FIELD_NAMES`] has a unit (a test keeps the two lists together).
pub fn field_unit(name: &str) -> &'static str {
    field_meta(name).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::FIELD_NAMES;

    #[test]
    fn every_unit_used_is_defined_and_every_field_has_one() {
        for name in FIELD_NAMES {
            assert!(!field_unit(name).is_empty(), "{name}");
            assert!(UNITS.iter().any(|(u, _)| *u == field_unit(name)), "{name}");
        }
        for power in 1..=8 {
            assert!(UNITS.iter().any(|(u, _)| *u == stiffness_unit(power)));
        }
    }
}
