//! Tests of the filter: the dual gradient against central differences of the cost, the f64 and
//! dual paths against each other, the open-loop limit, the covariances, the input errors.

use nalgebra::Vector2;

use super::*;
use crate::ident::model::{identified, with_parameters, IdentModel};
use crate::ident::sensitivity::{implicit_step, simulate_with_sensitivities, OUTPUT_SCALE};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Torque-noise std [N·m] and output-noise std [N, rad/s] of the synthetic data (docs/modelling/readings.md#sensor-noise-of-the-experiments).
const TORQUE_NOISE: f64 = 0.014;
const OUTPUT_NOISE: [f64; 2] = [20.0, 1.0];

const N_PARAMS: usize = 7;
const N_GRADIENT: usize = N_PARAMS + N_NOISE;

struct Data {
    base: EmbParams,
    p_nom: Vec<f64>,
    truth: Vec<f64>,
    torque: Vec<f64>,
    measurements: Vec<[f64; 2]>,
}

/// 300 samples of the identification model at Table 4.3 driven by the torque of the
/// sensitivity tests plus torque noise (the filter sees the noise-free torque), with output
/// noise added.
fn data(seed: u64) -> Data {
    let mut base = EmbParams::nominal();
    base.eps = 10.0;
    data_of(base, EmbParams::optimised(), seed)
}

/// The same with LuGre friction (σ0 = 1e4 N·m/rad, σ1 = 0.3 N·m·s/rad) on the cubic: nine
/// parameters, three states.
fn lugre_data(seed: u64) -> Data {
    let lugre = |p: EmbParams| EmbParams { friction: crate::plant::friction::Friction::LuGre { sigma0: 1e4, sigma1: 0.3 }, ..p };
    data_of(lugre(EmbParams::nominal()), lugre(EmbParams::optimised()), seed)
}

/// Data of `truth` in the structure of `base`, normalised by `base`'s values.
fn data_of(base: EmbParams, truth: EmbParams, seed: u64) -> Data {
    let p_nom = identified(&base);
    let truth: Vec<f64> = identified(&truth).iter().zip(&p_nom).map(|(t, n)| t / n).collect();
    let torque: Vec<f64> =
        (0..300).map(|k| if k < 60 { 2.9 } else if k < 100 { -2.0 } else if k < 200 { 0.8 } else { -2.9 }).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
    let noisy: Vec<f64> = torque.iter().map(|u| u + TORQUE_NOISE * normal()).collect();
    let run = simulate_with_sensitivities(&base, &truth, &p_nom, [0.0, 0.0], &noisy, 1e-3, 4).unwrap();
    let measurements = run
        .outputs
        .iter()
        .map(|y| std::array::from_fn(|o| y[o] + OUTPUT_NOISE[o] * OUTPUT_SCALE[o] * normal()))
        .collect();
    Data { base, p_nom, truth, torque, measurements }
}

fn problem(d: &Data, p0: [[f64; 2]; 2]) -> EkfProblem<'_> {
    EkfProblem {
        base: d.base,
        p_nom: &d.p_nom,
        torque: &d.torque,
        measurements: &d.measurements,
        initial_covariance: p0,
        sample_time: 1e-3,
        substeps: 4,
    }
}

fn true_parameters(d: &Data) -> EkfParameters {
    EkfParameters {
        p_bar: d.truth.to_vec(),
        x0: [0.0, 0.0],
        torque_noise_variance: TORQUE_NOISE * TORQUE_NOISE,
        output_noise_variance: std::array::from_fn(|o| (OUTPUT_NOISE[o] * OUTPUT_SCALE[o]).powi(2)),
    }
}

/// Difference steps per entry of θ: p̄ on a unit scale (the cost is most curved in k1, k2:
/// at 3e-5 their O(step⁴) truncation is still 2e-6), θ0 [rad] and ω0 [rad/s], whose small
/// entries need the larger steps to rise above the round-off, the log-variances.
const STEPS: [f64; N_GRADIENT] = [3e-6, 3e-6, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-4, 1e-3, 1e-4, 1e-4, 1e-4];

/// Fourth-order central differences of the f64 cost along each entry of θ.
fn cost_differences(problem: &EkfProblem, theta: &[f64]) -> [f64; N_GRADIENT] {
    std::array::from_fn(|i| {
        let at = |s: f64| {
            let mut t = theta.to_vec();
            t[i] += s * STEPS[i];
            ekf_cost(problem, &EkfParameters::from_theta(&t)).unwrap()
        };
        (8.0 * (at(1.0) - at(-1.0)) - (at(2.0) - at(-2.0))) / (12.0 * STEPS[i])
    })
}

/// A random θ around the truth and a random P0.
fn random_case(d: &Data, rng: &mut ChaCha8Rng) -> (EkfParameters, [[f64; 2]; 2]) {
    use rand::Rng;
    let mut theta = true_parameters(d);
    for v in theta.p_bar.iter_mut() {
        *v *= rng.random_range(0.9..1.1);
    }
    theta.x0 = [rng.random_range(-0.5..0.5), rng.random_range(-5.0..5.0)];
    theta.torque_noise_variance *= rng.random_range(-2.0_f64..2.0).exp();
    for v in theta.output_noise_variance.iter_mut() {
        *v *= rng.random_range(-1.0_f64..1.0).exp();
    }
    let (a, b) = (rng.random_range(0.0_f64..1e-2), rng.random_range(0.0_f64..1.0));
    let c = rng.random_range(-0.9..0.9) * (a * b).sqrt();
    (theta, [[a, c], [c, b]])
}

/// Whether each state the filter visits (filtered states and every substep after them) is in
/// contact (θ > 0). The model is only C¹ at θ = 0 (Fcl'' jumps from 0 to 2·k2), so the cost
/// is not smooth across a stencil that moves one of these states over the contact point.
fn contact_pattern(problem: &EkfProblem, parameters: &EkfParameters) -> Vec<bool> {
    let run = run_ekf(problem, parameters, false).unwrap();
    let p = with_parameters(&problem.base, &parameters.p_bar, problem.p_nom).unwrap();
    let h = problem.sample_time / problem.substeps as f64;
    let mut pattern = Vec::new();
    for (k, x) in run.filtered_states.iter().enumerate() {
        let mut y = Vector2::new(x[0], x[1]);
        pattern.push(y[0] > 0.0);
        if let Some(&u) = problem.torque.get(k) {
            for _ in 0..problem.substeps {
                y = implicit_step(&p, &y, u.clamp(-p.tm_max, p.tm_max), h).unwrap();
                pattern.push(y[0] > 0.0);
            }
        }
    }
    pattern
}

/// The dual gradient against fourth-order central differences of the f64 cost, for 32 random
/// θ (p̄ within ±10 % of the truth, x0 off the true start, Q within e^±2, R within e^±1, random
/// P0) over 300 samples. Gate per entry: 1e-6·|g_i| + 1e-9·max|g|. The differences are
/// accurate to ≈ 1e-8 relative on the large entries (truncation O(step⁴) is below round-off at
/// these steps); the absolute floor is their round-off, (cost noise ≈ 1e-13·|V| from the Newton
/// tolerance)/step, which swamps entries a million times smaller than the largest (∂V/∂ω0
/// is often 1e-6 of ∂V/∂k2). An entry whose stencil moves a visited state across the contact
/// point (see [`contact_pattern`]) is skipped: there the differences have an O(step) error;
/// fewer than 5 % of the entries may be skipped.
#[test]
fn gradient_matches_central_differences_of_the_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut checked, mut skipped) = (0, 0);
    for seed in 0..4 {
        let d = data(seed);
        for case in 0..8 {
            let (theta, p0) = random_case(&d, &mut rng);
            let pr = problem(&d, p0);
            let run = run_ekf(&pr, &theta, true).unwrap();
            let g = run.gradient.unwrap();
            let fd = cost_differences(&pr, &theta.to_theta());
            let largest = g.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for i in 0..N_GRADIENT {
                let shifted = |s: f64| {
                    let mut t = theta.to_theta();
                    t[i] += s * STEPS[i];
                    contact_pattern(&pr, &EkfParameters::from_theta(&t))
                };
                if shifted(2.0) != shifted(-2.0) {
                    skipped += 1;
                    continue;
                }
                checked += 1;
                let gate = 1e-6 * g[i].abs() + 1e-9 * largest;
                assert!((fd[i] - g[i]).abs() <= gate, "seed {seed} case {case} entry {i}: dual {} vs differences {} (gate {gate})", g[i], fd[i]);
            }
        }
    }
    assert!(skipped * 20 < checked + skipped, "{skipped} of {} entries straddle the contact point", checked + skipped);
}

/// The f64 path (cost only) and the dual path run the same arithmetic on the real part.
#[test]
fn f64_and_dual_paths_give_the_same_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let d = data(3);
    for _ in 0..8 {
        let (theta, p0) = random_case(&d, &mut rng);
        let pr = problem(&d, p0);
        let dual = run_ekf(&pr, &theta, true).unwrap();
        let plain = run_ekf(&pr, &theta, false).unwrap();
        let cost = ekf_cost(&pr, &theta).unwrap();
        assert_eq!(plain.cost, cost);
        assert!(plain.gradient.is_none());
        // Sum of the magnitudes of the terms: the scale of the cost's round-off.
        let scale: f64 = plain.innovations.iter().zip(&plain.innovation_covariances).map(|(e, s)| {
            let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
            0.5 * ((e[0] * e[0] * s[1][1] - 2.0 * e[0] * e[1] * s[0][1] + e[1] * e[1] * s[0][0]) / det + det.ln().abs())
        }).sum();
        assert!((dual.cost - cost).abs() <= 1e-13 * scale, "{} vs {cost} (scale {scale})", dual.cost);
        for (a, b) in dual.filtered_states.iter().zip(&plain.filtered_states) {
            for o in 0..2 {
                assert!((a[o] - b[o]).abs() <= 1e-12 * (1.0 + b[o].abs()), "{a:?} vs {b:?}");
            }
        }
    }
}

/// With Q → 0 and P0 = 0 the Kalman gain vanishes: the predictions are the open-loop outputs
/// of `simulate_with_sensitivities` (the same discrete map), whatever the measurements.
#[test]
fn without_process_noise_the_predictions_are_the_open_loop_model() {
    let d = data(4);
    let pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
    let mut theta = true_parameters(&d);
    theta.p_bar[2] *= 1.2; // not the truth: the innovations are large
    theta.x0 = [-0.2, 3.0];
    theta.torque_noise_variance = 1e-30;
    let open = simulate_with_sensitivities(&d.base, &theta.p_bar, &d.p_nom, theta.x0, &d.torque, 1e-3, 4).unwrap();
    for gradient in [false, true] {
        let run = run_ekf(&pr, &theta, gradient).unwrap();
        assert_eq!(run.predictions.len(), open.outputs.len());
        for (k, (a, b)) in run.predictions.iter().zip(&open.outputs).enumerate() {
            for o in 0..2 {
                assert!((a[o] - b[o]).abs() <= 1e-12, "sample {k} output {o}: {} vs {}", a[o], b[o]);
            }
        }
    }
}

/// Joseph form: the filtered covariances stay symmetric positive semi-definite and the
/// innovation covariances positive definite, even from a large P0 and a tiny R.
#[test]
fn covariances_stay_symmetric_positive() {
    let d = data(5);
    let pr = problem(&d, [[4.0, 1.0], [1.0, 100.0]]);
    let mut theta = true_parameters(&d);
    theta.output_noise_variance = [1e-14, 1e-14];
    theta.torque_noise_variance = 1e-2;
    let run = run_ekf(&pr, &theta, true).unwrap();
    for (p, s) in run.filtered_covariances.iter().zip(&run.innovation_covariances) {
        assert_eq!(p[0][1], p[1][0]);
        assert_eq!(s[0][1], s[1][0]);
        assert!(p[0][0] >= 0.0 && p[1][1] >= 0.0 && p[0][1] * p[0][1] <= p[0][0] * p[1][1] * (1.0 + 1e-9), "{p:?}");
        assert!(s[0][0] > 0.0 && s[0][0] * s[1][1] > s[0][1] * s[0][1], "{s:?}");
    }
}

#[test]
fn bad_inputs_are_errors_naming_the_input() {
    let d = data(6);
    let good = true_parameters(&d);
    let pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
    let name_of = |r: Result<EkfRun>| match r {
        Err(EmbError::InvalidInput { name, .. }) | Err(EmbError::InvalidParameter { name, .. }) => name,
        other => panic!("expected an input error, got {other:?}"),
    };
    let with = |f: &dyn Fn(&mut EkfParameters)| {
        let mut t = good.clone();
        f(&mut t);
        name_of(run_ekf(&pr, &t, true))
    };
    assert_eq!(with(&|t| t.torque_noise_variance = 0.0), "q");
    assert_eq!(with(&|t| t.torque_noise_variance = f64::NAN), "q");
    assert_eq!(with(&|t| t.output_noise_variance[1] = -1.0), "r");
    assert_eq!(with(&|t| t.output_noise_variance[0] = f64::INFINITY), "r");
    assert_eq!(with(&|t| t.p_bar[3] = f64::NAN), "p_bar");
    assert_eq!(with(&|t| t.x0[1] = f64::INFINITY), "x0");
    assert_eq!(with(&|t| t.p_bar[6] = -1.0), "omega_s");
    let run_with = |p0: [[f64; 2]; 2], measurements: &[[f64; 2]], torque: &[f64], substeps: usize| {
        let problem = EkfProblem {
            base: d.base,
            p_nom: &d.p_nom,
            torque,
            measurements,
            initial_covariance: p0,
            sample_time: 1e-3,
            substeps,
        };
        name_of(run_ekf(&problem, &good, false))
    };
    let zero = [[0.0, 0.0], [0.0, 0.0]];
    assert_eq!(run_with([[1.0, 0.5], [0.4, 1.0]], &d.measurements, &d.torque, 4), "p0");
    assert_eq!(run_with([[1.0, 2.0], [2.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
    assert_eq!(run_with([[-1.0, 0.0], [0.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
    assert_eq!(run_with([[f64::NAN, 0.0], [0.0, 1.0]], &d.measurements, &d.torque, 4), "p0");
    assert_eq!(run_with(zero, &d.measurements[1..], &d.torque, 4), "measurements");
    let mut bad = d.measurements.clone();
    bad[17][1] = f64::NAN;
    assert_eq!(run_with(zero, &bad, &d.torque, 4), "measurements");
    let mut torque = d.torque.clone();
    torque[3] = f64::INFINITY;
    assert_eq!(run_with(zero, &d.measurements, &torque, 4), "torque");
    assert_eq!(run_with(zero, &d.measurements, &d.torque, 0), "substeps");
    let mut problem = pr;
    problem.sample_time = -1e-3;
    assert_eq!(name_of(run_ekf(&problem, &good, false)), "sample_time");
    assert!(matches!(ekf_cost(&problem, &good), Err(EmbError::InvalidInput { name: "sample_time", .. })));
}

#[test]
fn theta_round_trips() {
    let d = data(0);
    let t = true_parameters(&d);
    let back = EkfParameters::from_theta(&t.to_theta());
    for (a, b) in back.to_theta().iter().zip(t.to_theta()) {
        assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0));
    }
}

/// The generic model functions are the plant's in f64.
#[test]
fn generic_model_matches_the_plant_functions() {
    use crate::plant::reduced::reduced_rhs;
    let d = data(0);
    let p = with_parameters(&d.base, &d.truth, &d.p_nom).unwrap();
    let model = IdentModel::normalised(&d.base, &d.truth, &d.p_nom).unwrap();
    for (theta, omega) in [(-1.0, 3.0), (0.3, -40.0), (12.0, 0.01), (25.0, 250.0), (30.0, -1e-4)] {
        let x = Vector2::new(theta, omega);
        let a = model.rhs2(&x, 1.3);
        let b = reduced_rhs(&p, &x, 1.3);
        assert!((a - b).abs().max() <= 1e-12 * b.abs().max(), "{a} vs {b}");
        let t = (p.eps * omega).tanh();
        let (dtheta, domega) = crate::plant::friction::friction_partials(&p, theta, omega, t, p.eps * (1.0 - t * t));
        let jac = model.jacobian2(&x);
        let slope = crate::plant::stiffness::clamp_force_slope(&p, theta);
        let expected = -(p.n * slope + dtheta) / p.j;
        assert!((jac[(1, 0)] - expected).abs() <= 1e-12 * expected.abs().max(1.0));
        assert!((jac[(1, 1)] + domega / p.j).abs() <= 1e-12 * (domega / p.j).abs());
    }
}


/// A random θ of any structure around the truth, as [`random_case`].
fn random_theta(d: &Data, rng: &mut ChaCha8Rng) -> (EkfParameters, [[f64; 2]; 2]) {
    use rand::Rng;
    let mut theta = true_parameters(d);
    for v in theta.p_bar.iter_mut() {
        *v *= rng.random_range(0.9..1.1);
    }
    theta.x0 = [rng.random_range(-0.5..0.5), rng.random_range(-5.0..5.0)];
    theta.torque_noise_variance *= rng.random_range(-2.0_f64..2.0).exp();
    let (a, b) = (rng.random_range(0.0_f64..1e-2), rng.random_range(0.0_f64..1.0));
    let c = rng.random_range(-0.9..0.9) * (a * b).sqrt();
    (theta, [[a, c], [c, b]])
}

/// The dual gradient `g` at `theta` against fourth-order central differences of the cost, entry i
/// at `step(i)`, gate `gate[0]·|g_i| + gate[1]·max|g|`. An entry counts as smooth where the
/// differences at the step and at half of it agree to the gate; the others are skipped.
/// Returns (checked, skipped).
fn compare_where_smooth(pr: &EkfProblem, theta: &EkfParameters, g: &[f64], step: impl Fn(usize) -> f64, gate: [f64; 2], what: &str) -> (usize, usize) {
    let base = theta.to_theta();
    let largest = g.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let (mut checked, mut skipped) = (0, 0);
    for i in 0..g.len() {
        let differences = |h: f64| {
            let at = |s: f64| {
                let mut t = base.clone();
                t[i] += s * h;
                ekf_cost(pr, &EkfParameters::from_theta(&t)).unwrap()
            };
            (8.0 * (at(1.0) - at(-1.0)) - (at(2.0) - at(-2.0))) / (12.0 * h)
        };
        let (fd, fd_half) = (differences(step(i)), differences(0.5 * step(i)));
        let tolerance = gate[0] * g[i].abs() + gate[1] * largest;
        if (fd - fd_half).abs() > tolerance {
            skipped += 1;
            continue;
        }
        checked += 1;
        assert!((fd - g[i]).abs() <= tolerance, "{what} entry {i}: dual {} vs differences {fd} (gate {tolerance})", g[i]);
    }
    (checked, skipped)
}

/// LuGre's three states: the dual gradient (∂f/∂x itself a dual number over θ) against
/// fourth-order central differences, 8 random θ over 300 samples with speed reversals. The
/// bristle rate has a kink at ω = 0 (|ω|) besides the contact point's, and the filtered z is
/// not recorded, so instead of tracing the visited states an entry counts as smooth where the
/// differences at the step and at half of it agree to the gate; fewer than 10 % may not.
#[test]
fn lugre_gradient_matches_central_differences_of_the_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let (mut checked, mut skipped) = (0, 0);
    for seed in 0..2 {
        let d = lugre_data(seed);
        for case in 0..4 {
            let (theta, p0) = random_theta(&d, &mut rng);
            let pr = problem(&d, p0);
            let g = run_ekf(&pr, &theta, true).unwrap().gradient.unwrap();
            assert_eq!(g.len(), 9 + N_NOISE);
            let step = |i: usize| if i < 2 { 3e-6 } else if i < 9 { 1e-5 } else if i == 10 { 1e-3 } else { 1e-4 };
            let (c, s) = compare_where_smooth(&pr, &theta, &g, step, [1e-6, 1e-9], &format!("seed {seed} case {case}"));
            checked += c;
            skipped += s;
        }
    }
    assert!(skipped * 10 < checked + skipped, "{skipped} of {} entries are not smooth", checked + skipped);
}

/// LuGre: the f64 and dual paths agree, and with Q → 0, P0 = 0 the predictions are the
/// three-state open-loop map of `simulate_with_sensitivities`, bristles included.
#[test]
fn lugre_filter_runs_the_open_loop_map_without_noise() {
    let d = lugre_data(2);
    let mut theta = true_parameters(&d);
    theta.p_bar[7] *= 0.7; // σ0 off the truth
    theta.x0 = [0.1, 2.0];
    let pr = problem(&d, [[1e-4, 0.0], [0.0, 1e-2]]);
    let (dual, cost) = (run_ekf(&pr, &theta, true).unwrap(), ekf_cost(&pr, &theta).unwrap());
    assert!((dual.cost - cost).abs() <= 1e-11 * cost.abs(), "{} vs {cost}", dual.cost);
    theta.torque_noise_variance = 1e-30;
    let pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
    let open = simulate_with_sensitivities(&d.base, &theta.p_bar, &d.p_nom, theta.x0, &d.torque, 1e-3, 4).unwrap();
    let run = run_ekf(&pr, &theta, false).unwrap();
    for (k, (a, b)) in run.predictions.iter().zip(&open.outputs).enumerate() {
        for o in 0..2 {
            assert!((a[o] - b[o]).abs() <= 1e-12, "sample {k} output {o}: {} vs {}", a[o], b[o]);
        }
    }
}

/// Stiff bristles (σ0 = 1e5 N·m/rad, σ1 = 3) at one backward-Euler step per sample: at speed
/// reversals the f64 Newton iteration fails and the step is halved (down to h/64; a review
/// counted 1–6 halvings here). The predictions stay the open-loop map of the sensitivities,
/// which halve alike, and the gradient that of the steps taken (against central differences
/// where the cost is smooth, gate 1e-4 relative; measured: ≤ 8e-6).
#[test]
fn lugre_halved_steps_keep_the_map_and_its_gradient() {
    use crate::plant::friction::Friction;
    let stiff = |p: EmbParams| EmbParams { friction: Friction::LuGre { sigma0: 1e5, sigma1: 3.0 }, ..p };
    let d = data_of(stiff(EmbParams::nominal()), stiff(EmbParams::optimised()), 5);
    let mut pr = problem(&d, [[0.0, 0.0], [0.0, 0.0]]);
    pr.substeps = 1;
    let mut theta = true_parameters(&d);
    theta.torque_noise_variance = 1e-30;
    let open = simulate_with_sensitivities(&d.base, &theta.p_bar, &d.p_nom, theta.x0, &d.torque, 1e-3, 1).unwrap();
    let run = run_ekf(&pr, &theta, false).unwrap();
    for (k, (a, b)) in run.predictions.iter().zip(&open.outputs).enumerate() {
        for o in 0..2 {
            assert!((a[o] - b[o]).abs() <= 1e-12, "sample {k} output {o}: {} vs {}", a[o], b[o]);
        }
    }
    theta.torque_noise_variance = TORQUE_NOISE * TORQUE_NOISE;
    theta.x0 = [0.1, 2.0]; // off the contact point θ = 0, where the model is only C¹
    pr.initial_covariance = [[1e-4, 0.0], [0.0, 1e-2]];
    let g = run_ekf(&pr, &theta, true).unwrap().gradient.unwrap();
    let step = |i: usize| if i < 9 { 1e-5 } else { 1e-4 };
    let (checked, skipped) = compare_where_smooth(&pr, &theta, &g, step, [1e-4, 1e-7], "halved steps");
    assert!(skipped * 4 < checked + skipped, "{skipped} of {} entries are not smooth", checked + skipped);
}
