use super::*;
use proptest::prelude::*;

fn cubic_params() -> EmbParams {
    EmbParams::optimised()
}

/// The optimised cubic sampled at `n` angles up to 70 rad (past its 30 kN point).
fn cubic_table(n: usize) -> Stiffness {
    let p = cubic_params();
    let angle: Vec<f64> = (0..n).map(|i| 70.0 * (i as f64 / (n - 1) as f64).powf(1.5)).collect();
    let force: Vec<f64> = angle.iter().map(|&a| clamp_force(&p, a)).collect();
    Stiffness::Table(Table::new(&angle, &force).unwrap())
}

#[test]
fn published_check_point() {
    // Fcl(5.12 rad) = 822.5 N with Table 4.3 (the modelling reference's check point).
    let f = clamp_force(&EmbParams::optimised(), 5.12);
    assert!((f - 822.5).abs() < 0.5, "{f}");
}

#[test]
fn out_of_range_force_is_an_error() {
    let p = EmbParams::optimised();
    assert!(motor_angle(&p, -1.0).is_err());
    assert!(motor_angle(&p, 30_001.0).is_err());
    assert!(motor_angle(&p, f64::NAN).is_err());
    assert!(p.stiffness.inverse(1e6).is_err());
}

#[test]
fn softening_curve_up_to_its_limit() {
    // k1 < 0 with the peak just above Fcl_max: the bracket must stay on the rising branch.
    let k2 = 32.9;
    let theta_peak = 40.0_f64;
    let k1 = -k2 / (1.5 * theta_peak);
    let fcl_max = 0.999 * (k1 * theta_peak.powi(3) + k2 * theta_peak.powi(2));
    let p = EmbParams { stiffness: Stiffness::Cubic { k1, k2 }, fcl_max, ..EmbParams::optimised() };
    p.validate().unwrap();
    let theta = motor_angle(&p, p.fcl_max).unwrap();
    assert!(theta < theta_peak && (clamp_force(&p, theta) - p.fcl_max).abs() < 1e-6 * p.fcl_max);
}

#[test]
fn a_polynomial_with_the_cubics_coefficients_is_the_cubic() {
    let p = cubic_params();
    let (k1, k2) = p.stiffness.cubic_coefficients().unwrap();
    let poly = Stiffness::Polynomial(Polynomial::new(&[0.0, k2, k1]).unwrap());
    for theta in [-1.0, 0.0, 0.3, 5.12, 40.0, 70.0] {
        let (a, b) = (p.stiffness.clamp_force(theta), poly.clamp_force(theta));
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{theta}: {a} vs {b}");
        let (a, b) = (p.stiffness.slope(theta), poly.slope(theta));
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{theta}: {a} vs {b}");
        let (a, b) = (p.stiffness.curvature(theta), poly.curvature(theta));
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{theta}: {a} vs {b}");
    }
    assert!((poly.peak_angle() - p.stiffness.peak_angle()).abs() < 1e-9 * p.stiffness.peak_angle());
    let (a, b) = (poly.max_slope().unwrap(), p.stiffness.max_slope().unwrap());
    assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
}

#[test]
fn a_table_of_the_cubics_points_follows_the_cubic() {
    let p = cubic_params();
    let table = cubic_table(40);
    for k in 1..300 {
        let theta = 69.0 * k as f64 / 300.0;
        let (a, b) = (p.stiffness.clamp_force(theta), table.clamp_force(theta));
        assert!((a - b).abs() <= 2e-3 * p.fcl_max, "{theta}: {a} vs {b}");
    }
    table.validate(p.fcl_max).unwrap();
}

#[test]
fn derivatives_match_finite_differences_for_every_kind() {
    let kinds = [
        cubic_params().stiffness,
        Stiffness::Polynomial(Polynomial::new(&[100.0, 20.0, 0.5, -0.004]).unwrap()),
        cubic_table(12),
    ];
    for s in kinds {
        for theta in [0.7, 3.3, 17.0, 41.5, 80.0] {
            let h = 1e-6 * theta;
            let fd = (s.clamp_force(theta + h) - s.clamp_force(theta - h)) / (2.0 * h);
            let slope = s.slope(theta);
            assert!((fd - slope).abs() <= 1e-6 * slope.abs().max(1.0), "{} {theta}: {fd} vs {slope}", s.kind());
            let fd2 = (s.slope(theta + h) - s.slope(theta - h)) / (2.0 * h);
            let curvature = s.curvature(theta);
            assert!((fd2 - curvature).abs() <= 1e-4 * curvature.abs().max(1.0), "{} {theta}: {fd2} vs {curvature}", s.kind());
            let d: num_dual::Dual2_64 = s.clamp_force(num_dual::Dual2_64::from_re(theta).derivative());
            assert!((d.v1 - slope).abs() <= 1e-12 * slope.abs().max(1.0) && (d.v2 - curvature).abs() <= 1e-9 * curvature.abs().max(1.0));
        }
    }
}

#[test]
fn bad_tables_and_polynomials_name_the_offending_point() {
    let err = |r: Result<Table>| r.unwrap_err().to_string();
    assert!(err(Table::new(&[0.0, 1.0, 1.0], &[0.0, 10.0, 20.0])).contains("point 2"));
    assert!(err(Table::new(&[0.0, 1.0, 2.0], &[0.0, 10.0, 5.0])).contains("point 2"));
    assert!(err(Table::new(&[0.0, 1.0, 2.0], &[0.0, f64::NAN, 5.0])).contains("point 1"));
    assert!(err(Table::new(&[0.5, 1.0], &[0.0, 10.0])).contains("contact"));
    assert!(err(Table::new(&[0.0, 1.0], &[0.0])).contains("one force per motor_angle"));
    // A curve flattening out below the force limit cannot reach it.
    let flat = Stiffness::Table(Table::new(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1e3, 1.5e3, 1.51e3]).unwrap());
    assert!(flat.validate(30e3).is_err() || flat.peak_angle().is_infinite());
    let falling = Stiffness::Polynomial(Polynomial::new(&[100.0, -1.0]).unwrap());
    let e = falling.validate(30e3).unwrap_err().to_string();
    assert!(e.contains("peaks at 2500.0 N"), "{e}");
    let from_below = Stiffness::Polynomial(Polynomial::new(&[-1.0, 0.0, 1.0]).unwrap());
    assert!(from_below.validate(30e3).unwrap_err().to_string().contains("rises from θ = 0"));
    assert!(Polynomial::new(&[1.0, 0.0]).is_err());
    assert!(Polynomial::<f64>::new(&[]).is_err());
}

proptest! {
    #[test]
    fn warm_start_agrees_with_the_bracketed_inverse(force in 1.0..30_000.0_f64, guess in 0.01..40.0_f64) {
        let p = EmbParams::optimised();
        let a = motor_angle_near(&p, force, guess).unwrap();
        let b = motor_angle(&p, force).unwrap();
        prop_assert!((a - b).abs() <= 1e-12 * b, "{force} {guess}: {a} vs {b}");
    }

    #[test]
    fn inverse_round_trips_for_every_kind(force in 0.0..33_000.0_f64) {
        let kinds = [
            cubic_params().stiffness,
            Stiffness::Polynomial(Polynomial::new(&[100.0, 20.0, 0.5, -0.004]).unwrap()),
            cubic_table(12),
        ];
        for s in kinds {
            let theta = s.inverse(force).unwrap();
            let back = s.clamp_force(theta);
            prop_assert!((back - force).abs() <= 1e-9 * force.max(1.0), "{} {force} -> {theta} -> {back}", s.kind());
        }
    }
}
