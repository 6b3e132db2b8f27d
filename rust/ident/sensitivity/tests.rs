//! Tests of the sensitivities: central differences of the discrete map for every structure, and
//! the closed-form partials of the thesis' structure against the dual-number ones.
use super::*;
use crate::ident::model::identified;
use crate::plant::friction::Friction;
use crate::plant::stiffness::{Stiffness, Table};

const N_PARAMS: usize = 7;

fn setup() -> (EmbParams, [f64; N_PARAMS], Vec<f64>) {
    let mut base = EmbParams::nominal();
    base.eps = 10.0;
    let p_nom: [f64; N_PARAMS] = identified(&EmbParams::nominal()).try_into().unwrap();
    let torque: Vec<f64> = (0..300).map(|k| if k < 60 { 3.0 } else if k < 100 { -2.0 } else if k < 200 { 0.8 } else { -3.0 }).collect();
    (base, p_nom, torque)
}

/// Largest |FD − analytic| over outputs and samples (fourth-order central differences:
/// truncation O(d⁴), round-off ≈ 1e-15/d).
fn worst_difference(
    run: &SensitivityRun,
    shifted: impl Fn(f64) -> SensitivityRun,
    d: f64,
    analytic: impl Fn(&SensitivityRun, usize, usize) -> f64,
) -> f64 {
    let (a, b, a2, b2) = (shifted(d), shifted(-d), shifted(2.0 * d), shifted(-2.0 * d));
    let mut worst = 0.0_f64;
    for k in 0..run.outputs.len() {
        for o in 0..2 {
            let near = a.outputs[k][o] - b.outputs[k][o];
            let far = a2.outputs[k][o] - b2.outputs[k][o];
            let fd = (8.0 * near - far) / (12.0 * d);
            worst = worst.max((fd - analytic(run, k, o)).abs());
        }
    }
    worst
}

/// The largest entry of the whole sensitivity matrix (parameters and initial state): the
/// scale the 1e-6 relative gate refers to.
fn jacobian_scale(run: &SensitivityRun, state_scale: [f64; 2]) -> f64 {
    let mut size = 0.0_f64;
    for k in 0..run.outputs.len() {
        for o in 0..2 {
            size = (0..run.parameters).fold(size, |m, i| m.max(run.parameter_sensitivity(k, o, i).abs()));
            for j in 0..2 {
                size = size.max((run.output_initial[k][o][j] * state_scale[j]).abs());
            }
        }
    }
    size
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// One sample of the discrete map from random states, parameters and torques.
    #[test]
    fn one_sample_sensitivities_match_central_differences(
        theta in -2.0..35.0_f64, omega in -300.0..300.0_f64, torque in -3.0..3.0_f64,
        scale in proptest::array::uniform7(0.8..1.25_f64),
    ) {
        // Fcl is only C¹ at contact (θ = 0): there differences have an O(step) error.
        proptest::prop_assume!(theta.abs() > 0.05);
        let (base, p_nom, _) = setup();
        let mut p_bar = scale;
        p_bar[1] = p_bar[1].max(p_bar[0]); // keeps the stiffness curve increasing to 30 kN
        let x0 = [theta, omega];
        let run = simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, &[torque], 1e-3, 4).unwrap();
        let state_scale = [1.0 + x0[0].abs(), 1.0 + x0[1].abs()];
        let gate = 1e-6 * jacobian_scale(&run, state_scale);
        for i in 0..N_PARAMS {
            let shifted = |d: f64| {
                let mut q = p_bar;
                q[i] += d;
                simulate_with_sensitivities(&base, &q, &p_nom, x0, &[torque], 1e-3, 4).unwrap()
            };
            let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.parameter_sensitivity(k, o, i));
            proptest::prop_assert!(worst <= gate, "parameter {} at {:?}: {} > {}", i, x0, worst, gate);
        }
        for j in 0..2 {
            let shifted = |d: f64| {
                let mut x = x0;
                x[j] += d * state_scale[j];
                simulate_with_sensitivities(&base, &p_bar, &p_nom, x, &[torque], 1e-3, 4).unwrap()
            };
            let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.output_initial[k][o][j] * state_scale[j]);
            proptest::prop_assert!(worst <= gate, "state {} at {:?}: {} > {}", j, x0, worst, gate);
        }
    }
}

#[test]
fn trajectory_sensitivities_match_central_differences() {
    // Over 300 samples the differences' round-off floor (Newton to 1e-15 per substep, summed
    // and divided by the step) approaches 1e-6 of the Jacobian, so the gate here is 1e-5.
    let (base, p_nom, torque) = setup();
    let p_bar = [0.85, 0.93, 1.6, 0.92, 2.3, 1.1, 0.42];
    let x0 = [0.5, 5.0];
    let run = simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, &torque, 1e-3, 4).unwrap();
    let gate = 1e-5 * jacobian_scale(&run, [1.0, 1.0]);
    for i in 0..N_PARAMS {
        let shifted = |d: f64| {
            let mut q = p_bar;
            q[i] += d;
            simulate_with_sensitivities(&base, &q, &p_nom, x0, &torque, 1e-3, 4).unwrap()
        };
        let worst = worst_difference(&run, shifted, 1e-5, |r, k, o| r.parameter_sensitivity(k, o, i));
        assert!(worst <= gate, "parameter {i}: {worst} > {gate}");
    }
}

/// A press table with LuGre friction: 11 forces and seven friction parameters, three states.
#[test]
fn table_and_lugre_sensitivities_match_central_differences() {
    let angles: Vec<f64> = (0..12).map(|i| i as f64 * 2.5).collect();
    let forces: Vec<f64> = angles.iter().map(|a| a * a * (14.0 * a + 24.0)).collect();
    let base = EmbParams {
        stiffness: Stiffness::Table(Table::new(&angles, &forces).unwrap()),
        friction: Friction::LuGre { sigma0: 1e4, sigma1: 0.3 },
        eps: 10.0,
        ..EmbParams::optimised()
    };
    let p_nom = identified(&base);
    let np = p_nom.len();
    let p_bar: Vec<f64> = (0..np).map(|i| 1.0 + 0.03 * ((i % 5) as f64 - 2.0)).collect();
    let torque: Vec<f64> = (0..200).map(|k| if k < 50 { 3.0 } else if k < 90 { -1.5 } else if k < 150 { 0.9 } else { -3.0 }).collect();
    let x0 = [0.5, 0.0];
    let run = simulate_with_sensitivities(&base, &p_bar, &p_nom, x0, &torque, 1e-3, 4).unwrap();
    let gate = 1e-5 * jacobian_scale(&run, [1.0, 1.0]);
    assert!(run.parameter_sensitivity(150, 0, 5).abs() > 1e-3, "the run must reach the table's middle");
    for i in 0..np {
        let shifted = |d: f64| {
            let mut q = p_bar.clone();
            q[i] += d;
            simulate_with_sensitivities(&base, &q, &p_nom, x0, &torque, 1e-3, 4).unwrap()
        };
        // The stiff bristles make the map strongly nonlinear in the friction parameters (at
        // 1e-5, mu_s's fourth-order differences still err by 1.4e-5 of the scale): a small step.
        let worst = worst_difference(&run, shifted, 1e-6, |r, k, o| r.parameter_sensitivity(k, o, i));
        assert!(worst <= gate, "parameter {i}: {worst} > {gate}");
    }
    assert!(simulate_with_sensitivities(&base, &p_bar[1..], &p_nom, x0, &torque, 1e-3, 4).is_err());
}

/// The thesis' closed-form partials and the dual-number derivatives give the same sensitivities.
#[test]
fn closed_form_and_dual_derivatives_agree_on_the_thesis_structure() {
    let (base, p_nom, torque) = setup();
    let p_bar = [0.85, 0.93, 1.6, 0.92, 2.3, 1.1, 0.42];
    let run = |dual: bool| {
        let mut stepper = SensitivityStepper::with_derivatives(&base, &p_bar, &p_nom, [0.5, 5.0], 1e-3, 4, dual).unwrap();
        let mut rows = vec![0.0; 2 * N_PARAMS];
        let mut out = Vec::new();
        for &u in &torque {
            stepper.step(u).unwrap();
            let (h, dx) = stepper.outputs(&mut rows);
            out.push((h, rows.clone(), dx));
        }
        out
    };
    let (closed, dual) = (run(false), run(true));
    let scale = closed.iter().flat_map(|(_, r, _)| r.iter()).fold(0.0_f64, |m, v| m.max(v.abs()));
    for ((h0, r0, x0), (h1, r1, x1)) in closed.iter().zip(&dual) {
        assert_eq!(h0, h1);
        for (a, b) in r0.iter().zip(r1) {
            assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
        }
        assert!((x0 - x1).abs().max() <= 1e-12 * (1.0 + x0.abs().max()));
    }
}
