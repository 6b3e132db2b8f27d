use super::*;
use crate::fmu::PlantInput;
use crate::control::controller::Controller;
use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
use crate::control::reference::ReferenceProfile;
use crate::control::switching::SwitchingPolynomial;
use crate::control::ControlModel;
use crate::error::EmbError;
use crate::params::EmbParams;
use crate::plant::full::FrictionModel;
use crate::plant::integrate::StepScheme;
use crate::plant::open_loop::{simulate_open_loop, Plant};
use crate::sim::closed_loop::{simulate_closed_loop, ClosedLoop, LoopTiming};
use crate::sim::sensors::SensorConfig;

const MODEL: PlantModel = PlantModel { friction: FrictionModel::Karnopp, substeps: 1, scheme: StepScheme::Auto };

fn ntoc(p: &EmbParams) -> Controller {
    let model = ControlModel::new(*p, 0.2, 50.0, 0.0).unwrap();
    let curve = SwitchingPolynomial::for_model(p, p.eps, 700.0).unwrap();
    Controller::Ntoc(Ntoc::new(model, NtocGains::default(), curve, NtocLaw::Simplified, BoundaryLayer::Fixed).unwrap())
}

fn instance(unit: Unit) -> Instance {
    let config = FmuConfig::new("token".into(), EmbParams::optimised(), unit).unwrap();
    Instance::new(FmuConfig::from_bytes(&config.to_bytes()).unwrap())
}

fn vr(fmu: &Instance, name: &str) -> u32 {
    fmu.variables().iter().find(|v| v.name == name).unwrap().value_reference
}

fn initialised(unit: Unit) -> Instance {
    let mut fmu = instance(unit);
    fmu.enter_initialization(0.0).unwrap();
    fmu.exit_initialization().unwrap();
    fmu
}

fn torque_profile(n: usize) -> Vec<f64> {
    (0..n).map(|k| if k < n / 2 { 2.5 } else { -1.0 }).collect()
}

#[test]
fn the_plant_fmu_steps_as_simulate_open_loop_to_the_bit() {
    let torque = torque_profile(200);
    let mut plant = Plant::new(EmbParams::optimised(), MODEL.kind(), &[0.0, 0.0]).unwrap();
    let reference = simulate_open_loop(&mut plant, &torque, 1e-3).unwrap();
    let mut fmu = initialised(Unit::Plant { model: MODEL, input: PlantInput::TorqueReference });
    let (u, force, current) = (vr(&fmu, "torque_reference"), vr(&fmu, "clamp_force"), vr(&fmu, "motor_current"));
    for (k, t) in torque.iter().enumerate() {
        fmu.set(u, *t).unwrap();
        assert_eq!(fmu.get(force).unwrap(), reference.clamp_force[k], "row {k}");
        assert_eq!(fmu.get(current).unwrap(), reference.current.as_ref().unwrap()[k]);
        fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    assert_eq!(fmu.get(force).unwrap(), *reference.clamp_force.last().unwrap());
}

#[test]
fn the_closed_loop_fmu_steps_as_simulate_closed_loop_to_the_bit() {
    let p = EmbParams::optimised();
    let plant = Plant::new(p, MODEL.kind(), &[0.0, 0.0]).unwrap();
    let timing = LoopTiming::from_periods(p.current_loop_period, 1e-3, 1e-3, 1e-3).unwrap();
    let step = ReferenceProfile::Step { initial: 0.0, target: 20e3, at: 0.0 };
    let closed = ClosedLoop::new(plant, ntoc(&p), step, SensorConfig::default(), timing).unwrap();
    let reference = simulate_closed_loop(closed, 0.3).unwrap();
    let unit = Unit::ClosedLoop { model: MODEL, controller: ntoc(&p), control_period: 1e-3, sensors: SensorConfig::default() };
    let mut fmu = initialised(unit);
    let (r, force, command) = (vr(&fmu, "clamp_force_reference"), vr(&fmu, "clamp_force"), vr(&fmu, "torque_reference"));
    // Half the steps at the controller's period, half at a fifth of it.
    let mut t = 0.0;
    for k in 0..300 {
        fmu.set(r, 20e3).unwrap();
        assert_eq!(fmu.get(force).unwrap(), reference.column("clamp_force").unwrap()[k], "row {k}");
        assert_eq!(fmu.get(command).unwrap(), reference.column("torque_reference").unwrap()[k], "row {k}");
        if k % 2 == 0 {
            fmu.do_step(t, 1e-3).unwrap();
        } else {
            for _ in 0..5 {
                fmu.do_step(t, 2e-4).unwrap();
                t += 2e-4;
            }
            t -= 1e-3;
        }
        t += 1e-3;
    }
}

#[test]
fn an_input_changed_after_reading_the_outputs_resamples_the_controller() {
    let p = EmbParams::optimised();
    let unit = Unit::Controller { controller: ntoc(&p), control_period: 1e-3 };
    let mut fmu = initialised(unit);
    let (r, command) = (vr(&fmu, "clamp_force_reference"), vr(&fmu, "torque_reference"));
    fmu.set(r, 20e3).unwrap();
    let toward_20 = fmu.get(command).unwrap();
    fmu.set(r, 0.0).unwrap();
    let toward_0 = fmu.get(command).unwrap();
    assert!(toward_20 > 0.0 && toward_0 <= 0.0, "{toward_20} {toward_0}");
    let mut direct = ntoc(&p);
    use crate::control::ClampForceController;
    let m = crate::control::Measurement::default();
    let zero = crate::control::reference::ForceReference::default();
    assert_eq!(toward_0, direct.step(&m, &zero));
}

#[test]
fn a_restored_state_replays_the_same_outputs_and_survives_serialisation() {
    let p = EmbParams::optimised();
    let unit = Unit::ClosedLoop { model: MODEL, controller: ntoc(&p), control_period: 1e-3, sensors: SensorConfig::default() };
    let mut fmu = initialised(unit);
    let (r, force) = (vr(&fmu, "clamp_force_reference"), vr(&fmu, "clamp_force"));
    let run = |fmu: &mut Instance, from: usize, to: usize| -> Vec<f64> {
        (from..to)
            .map(|k| {
                fmu.set(r, if k < 700 { 15e3 } else { 3e3 }).unwrap();
                fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap();
                fmu.get(force).unwrap()
            })
            .collect()
    };
    run(&mut fmu, 0, 500);
    let saved = fmu.state().clone();
    let bytes = fmu.serialize_state(&saved);
    let first = run(&mut fmu, 500, 1000);
    fmu.set_state(&saved).unwrap();
    assert_eq!(run(&mut fmu, 500, 1000), first);
    let restored = fmu.deserialize_state(&bytes).unwrap();
    fmu.set_state(&restored).unwrap();
    assert_eq!(run(&mut fmu, 500, 1000), first);
    assert!(matches!(fmu.deserialize_state(&bytes[..bytes.len() / 2]), Err(EmbError::Fmi { .. })));
}

#[test]
fn bad_use_is_an_error_that_names_the_call_and_the_rule() {
    let mut fmu = instance(Unit::Plant { model: MODEL, input: PlantInput::TorqueReference });
    let message = |r: crate::error::Result<()>| r.unwrap_err().to_string();
    assert!(message(fmu.do_step(0.0, 1e-3)).contains("Instantiated"));
    let j = vr(&fmu, "J");
    assert!(message(fmu.set(j, f64::NAN)).contains("must be finite"));
    fmu.set(j, -1.0).unwrap();
    fmu.enter_initialization(0.0).unwrap();
    assert!(message(fmu.exit_initialization()).contains("`J`"));
    fmu.set(j, 2.91e-4).unwrap();
    fmu.exit_initialization().unwrap();
    assert!(message(fmu.set(j, 1.0)).contains("fixed"));
    assert!(message(fmu.do_step(0.0, 3e-4)).contains("whole multiple"));
    assert!(message(fmu.do_step(0.5, 2e-4)).contains("at 0 s"));
    let u = vr(&fmu, "torque_reference");
    assert!(message(fmu.set(u, f64::INFINITY)).contains("torque_reference"));
    assert!(message(fmu.set(vr(&fmu, "clamp_force"), 1.0)).contains("output"));
    assert!(fmu.get(10_000).is_err());
    let mut fresh = instance(Unit::Plant { model: MODEL, input: PlantInput::TorqueReference });
    assert!(message(fresh.set(vr(&fresh, "current_loop_period"), 1e-4)).contains("fixed internal step"));
    fresh.set(vr(&fresh, "current_loop_period"), 2e-4).unwrap();
    let p = EmbParams::optimised();
    let mut closed = initialised(Unit::ClosedLoop { model: MODEL, controller: ntoc(&p), control_period: 1e-3, sensors: SensorConfig::default() });
    assert!(message(closed.set(vr(&closed, "clamp_force_reference"), 40e3)).contains("Fcl_max"));
}

#[test]
fn every_variable_has_a_defined_unit() {
    use crate::plant::friction::model::Friction;
    use crate::plant::stiffness::{Polynomial, Stiffness};
    let p = EmbParams::optimised();
    let caliper = EmbParams {
        friction: Friction::LuGre { sigma0: 2e3, sigma1: 0.5 },
        stiffness: Stiffness::Polynomial(Polynomial::new(&[10.0, 30.0, -0.2, 1e-3, -1e-5, 1e-7, -1e-9, 1e-12]).unwrap()),
        ..p
    };
    let closed = Unit::ClosedLoop { model: MODEL, controller: ntoc(&p), control_period: 1e-3, sensors: SensorConfig::default() };
    let units = [
        (p, Unit::Plant { model: MODEL, input: PlantInput::TorqueReference }),
        (p, Unit::Plant { model: MODEL, input: PlantInput::Voltage }),
        (p, closed),
        (p, Unit::Controller { controller: ntoc(&p), control_period: 1e-3 }),
        (caliper, Unit::Plant { model: MODEL, input: PlantInput::TorqueReference }),
    ];
    for (params, unit) in units {
        let fmu = Instance::new(FmuConfig::new("t".into(), params, unit).unwrap());
        for v in fmu.variables() {
            assert!(v.unit.is_empty() || variables::UNITS.iter().any(|(u, _)| *u == v.unit), "{}: {}", v.name, v.unit);
        }
    }
}

#[test]
fn a_voltage_driven_plant_holding_its_force_follows_the_armature_in_closed_form() {
    // Held at 5 kN (stuck: |Kt·iq − N·F| < Ts), a step of vq to Rm·5 A moves iq along
    // iq(t) = 5 + (iq0 − 5)·exp(−t·Rm/Lm) and the motor stays stuck.
    let p = EmbParams::optimised();
    let mut fmu = instance(Unit::Plant { model: MODEL, input: PlantInput::Voltage });
    let theta = crate::plant::stiffness::motor_angle(&p, 5e3).unwrap();
    let iq0 = p.n * 5e3 / p.kt;
    fmu.set(vr(&fmu, "initial_motor_angle"), theta).unwrap();
    fmu.set(vr(&fmu, "initial_motor_current"), iq0).unwrap();
    fmu.enter_initialization(0.0).unwrap();
    fmu.exit_initialization().unwrap();
    let (v, current, force, voltage) = (vr(&fmu, "voltage_command"), vr(&fmu, "motor_current"), vr(&fmu, "clamp_force"), vr(&fmu, "voltage"));
    fmu.set(v, p.rm * 5.0).unwrap();
    for k in 1..=20 {
        fmu.do_step((k - 1) as f64 * 1e-3, 1e-3).unwrap();
        let t = k as f64 * 1e-3;
        let exact = 5.0 + (iq0 - 5.0) * (-t * p.rm / p.lm).exp();
        assert!((fmu.get(current).unwrap() - exact).abs() < 1e-9 * exact, "t = {t}");
        assert!((fmu.get(force).unwrap() - 5e3).abs() < 1e-9 * 5e3);
    }
    assert_eq!(fmu.get(voltage).unwrap(), p.rm * 5.0);
    fmu.set(v, 1e3).unwrap();
    assert_eq!(fmu.get(voltage).unwrap(), p.vq_max);
    // Full voltage for 60 ms: the amplifier's current limit holds while the motor clamps.
    for k in 20..80 {
        fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        assert!(fmu.get(current).unwrap().abs() <= p.i_max * (1.0 + 1e-12));
    }
    let clamped = fmu.get(force).unwrap();
    assert!(clamped > 10e3, "full voltage clamps: {clamped} N");
}

#[test]
fn steps_timed_by_a_host_in_floats_are_accepted_for_a_long_run() {
    // FMPy's steps at t ≈ 2e4 s: (n + 1)·h − n·h, one ulp of t away from h.
    let mut fmu = initialised(Unit::Plant { model: MODEL, input: PlantInput::TorqueReference });
    let start = 2e4;
    fmu.reset();
    fmu.enter_initialization(start).unwrap();
    fmu.exit_initialization().unwrap();
    for n in 0..50u32 {
        let (t, next) = (start + f64::from(n) * 1e-3, start + f64::from(n + 1) * 1e-3);
        fmu.do_step(t, next - t).unwrap();
    }
    assert!((fmu.time() - (start + 0.05)).abs() < 1e-9);
}
