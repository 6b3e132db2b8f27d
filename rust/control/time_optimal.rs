//! Time-optimal control by Pontryagin's minimum principle (Sec. 5.1): the control-oriented
//! model (5.1)–(5.2) integrated together with its costates (5.9), one arc at a time under a
//! fixed control mode, for the shooting solver in `embcore.control.time_optimal`.
//!
//! The extended state is z = [θ, ω, p1, p2] with H = 1 + p1·ω + p2·ω' (5.6). Integration is
//! fixed-step classical RK4; the caller chooses the step. Near ω = 0, inside the tanh band of
//! (3.12), the friction slope (Tv + eps·Ts)/J is large (≈ 3e5 /s at 822 N, 6e6 /s at 30 kN
//! with eps = 1000): it would make RK4 unstable (docs/modelling/readings.md#slope-of-the-smooth-friction) and, even where the state is barely
//! affected because its right-hand side stays bounded, lose the fast change of p2 there
//! (p2' ∝ eps·Ts/J·p2). Steps that meet the band are therefore split into substeps that
//! resolve it (`advance`). Bang arcs cross the band in well under a microsecond.

use nalgebra::Vector4;

use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::{friction_partials, smooth_friction_with, static_friction};
use crate::plant::integrate::{Explicit, Rhs, Rk4};
use crate::plant::stiffness::{clamp_force_slope, load_torque};

/// Longest arc, in steps, that one call integrates (guards against run-away durations).
pub const MAX_STEPS: f64 = 1e8;

/// Half-width of the tanh band of (3.12) in units of 1/eps: tanh(20) = 1 − 8e-18.
const BAND: f64 = 20.0;

/// Inside the band both the friction slope × substep and the change of the tanh argument
/// eps·ω per substep stay below this.
const SUBSTEP: f64 = 0.05;

/// The control law on one arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ArcMode {
    /// Tm = +Tm_max, optimal while p2 < 0 (5.11).
    MaxTorque,
    /// Tm = −Tm_max, optimal while p2 > 0 (5.11).
    MinTorque,
    /// Singular arc: Tm = Tm_cv = N·Fcl + T̄f (5.15) holds the speed (ω' = 0); the multiplier of
    /// the velocity constraint (5.13) holds p2 at its entry value, zero on an extremal. The
    /// holding torque is not limited here: the caller checks |Tm_cv| ≤ Tm_max.
    Singular,
}

/// Numerical settings shared by the arcs of one trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArcSettings {
    /// Slope of tanh in the smooth friction (3.12) [s/rad].
    pub eps: f64,
    /// Largest RK4 step [s]; each arc uses equal steps no longer than this.
    pub step: f64,
    /// Velocity limit ω_max of (5.3) [rad/s] (may be +∞).
    pub speed_limit: f64,
}

impl ArcSettings {
    pub fn validate(&self) -> Result<()> {
        let checks = [
            ("eps", self.eps, self.eps.is_finite() && self.eps > 0.0, "finite and > 0"),
            ("step", self.step, self.step.is_finite() && self.step > 0.0, "finite and > 0"),
            ("speed_limit", self.speed_limit, self.speed_limit > 0.0, "> 0 (may be inf)"),
        ];
        match checks.iter().find(|c| !c.2) {
            Some(&(name, value, _, allowed)) => {
                Err(EmbError::InvalidInput { name, reason: format!("{value}; must be {allowed}") })
            }
            None => Ok(()),
        }
    }
}

/// One arc to integrate from a given start.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Arc {
    pub mode: ArcMode,
    /// Length [s] (≥ 0); the arc ends earlier if it reaches the speed limit.
    pub duration: f64,
    /// Bang arcs only: stop where ω reaches the limit in the direction of the torque
    /// (+ω_max for `MaxTorque`, −ω_max for `MinTorque`), the entry of a singular arc.
    pub stop_at_speed_limit: bool,
}

/// Where an arc ended.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArcEnd {
    pub time: f64,
    /// [θ, ω, p1, p2] at `time`.
    pub state: Vector4<f64>,
    /// Whether the arc was cut short by the speed limit.
    pub at_speed_limit: bool,
}

/// Trajectory columns sampled every `every` steps (plus each arc's first and last point).
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    pub every: usize,
    pub time: Vec<f64>,
    pub motor_angle: Vec<f64>,
    pub motor_speed: Vec<f64>,
    pub motor_torque: Vec<f64>,
    pub costate_angle: Vec<f64>,
    pub costate_speed: Vec<f64>,
}

impl Samples {
    /// Empty columns with room for `arc`'s samples, so that integration does not allocate.
    pub fn for_arc(settings: &ArcSettings, arc: &Arc, every: usize) -> Result<Self> {
        if every == 0 {
            return Err(EmbError::InvalidInput { name: "record_every", reason: "0; must be ≥ 1".into() });
        }
        let n = step_count(settings, arc.duration)? / every + 2;
        let column = || Vec::with_capacity(n);
        Ok(Self {
            every,
            time: column(),
            motor_angle: column(),
            motor_speed: column(),
            motor_torque: column(),
            costate_angle: column(),
            costate_speed: column(),
        })
    }

    fn push(&mut self, p: &EmbParams, eps: f64, mode: ArcMode, time: f64, z: &Vector4<f64>) {
        self.time.push(time);
        self.motor_angle.push(z[0]);
        self.motor_speed.push(z[1]);
        self.motor_torque.push(arc_torque(p, eps, mode, z[0], z[1]));
        self.costate_angle.push(z[2]);
        self.costate_speed.push(z[3]);
    }
}

/// Motor torque of `mode` at (θ, ω): ±Tm_max (5.11) or Tm_cv (5.15).
#[inline]
pub fn arc_torque(p: &EmbParams, eps: f64, mode: ArcMode, motor_angle: f64, motor_speed: f64) -> f64 {
    match mode {
        ArcMode::MaxTorque => p.tm_max,
        ArcMode::MinTorque => -p.tm_max,
        ArcMode::Singular => load_torque(p, motor_angle) + smooth_friction_with(p, eps, motor_angle, motor_speed),
    }
}

/// z' for [θ, ω, p1, p2] under `mode`: (5.1)–(5.2) and (5.9).
pub fn state_costate_rhs(p: &EmbParams, eps: f64, mode: ArcMode, z: &Vector4<f64>) -> Vector4<f64> {
    let (theta, omega, p1, p2) = (z[0], z[1], z[2], z[3]);
    let direction = (eps * omega).tanh();
    let (friction_dtheta, friction_domega) =
        friction_partials(p, theta, omega, direction, eps * (1.0 - direction * direction));
    // (5.9a): p1' = −∂H/∂θ.
    let p1_dot = p2 * (p.n * clamp_force_slope(p, theta) + friction_dtheta) / p.j;
    let (omega_dot, p2_dot) = match mode {
        ArcMode::Singular => (0.0, 0.0), // (5.15); (5.9b) with the multiplier of (5.13)
        ArcMode::MaxTorque | ArcMode::MinTorque => {
            let torque = arc_torque(p, eps, mode, theta, omega);
            let friction = smooth_friction_with(p, eps, theta, omega);
            // (5.2) and (5.9b): p2' = −∂H/∂ω.
            ((torque - load_torque(p, theta) - friction) / p.j, -p1 + p2 * friction_domega / p.j)
        }
    };
    Vector4::new(omega, omega_dot, p1_dot, p2_dot)
}

/// [`state_costate_rhs`] under one arc's mode, for the integrators.
struct StateCostate<'a> {
    p: &'a EmbParams,
    eps: f64,
    mode: ArcMode,
}

impl Rhs<4> for StateCostate<'_> {
    #[inline]
    fn rhs(&self, _: f64, z: &Vector4<f64>) -> Vector4<f64> {
        state_costate_rhs(self.p, self.eps, self.mode, z)
    }
}

/// One RK4 step of length `h`, split into substeps if it can reach the tanh band.
///
/// There the friction slope eps·Ts·sech²(eps·ω)/J (up to ≈ 6e6 /s) drives p2 and changes
/// within ≈ 1/(eps·|ω'|) ≈ 0.1 µs: a plain step samples it at a few points and misjudges its
/// integral (31 % error in p2 over one crossing of ω = 0 at 1 µs); a stage that lands in the
/// band also misjudges ω. Whether the step (or one of its stages) can get there follows from a
/// bound on |ω'| (torque, load and friction, with 25 % margin for the stages' drift in θ, ω).
fn advance(p: &EmbParams, eps: f64, mode: ArcMode, z: &Vector4<f64>, h: f64) -> Vector4<f64> {
    let ts = static_friction(p, z[0]);
    let reach = 1.25 * h * (p.tm_max + load_torque(p, z[0]) + ts + p.tv * z[1].abs()) / p.j;
    let arc = StateCostate { p, eps, mode }; // autonomous: the steps' time is immaterial
    if eps * (z[1].abs() - reach) >= BAND {
        return Rk4.advance(&arc, 0.0, z, h);
    }
    let stiffness = h * eps * ts / p.j; // the friction slope at ω = 0 × step
    let substeps = (stiffness.max(eps * reach) / SUBSTEP).ceil().max(1.0);
    let hs = h / substeps;
    (0..substeps as usize).fold(*z, |y, _| Rk4.advance(&arc, 0.0, &y, hs))
}

/// Equal steps covering `duration` with none longer than `settings.step`.
fn step_count(settings: &ArcSettings, duration: f64) -> Result<usize> {
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(EmbError::InvalidInput { name: "duration", reason: format!("{duration} s; must be finite and ≥ 0") });
    }
    let steps = (duration / settings.step * (1.0 - 1e-12)).ceil();
    if steps > MAX_STEPS {
        return Err(EmbError::InvalidInput {
            name: "duration",
            reason: format!("{duration} s needs {steps:.3e} steps of {} s; at most {MAX_STEPS:e}", settings.step),
        });
    }
    Ok(steps as usize)
}

/// The part of a step from `z` (speed short of `limit_speed`) that ends on `limit_speed`:
/// Newton on the step length with dω/dh = ω' at the trial end, bracketed, bisecting when
/// Newton leaves the bracket. Returns the length and the end state with ω set on the limit.
fn step_to_speed(p: &EmbParams, eps: f64, mode: ArcMode, z: &Vector4<f64>, h: f64, limit_speed: f64) -> (f64, Vector4<f64>) {
    let below = |s: &Vector4<f64>| (s[1] - limit_speed) * (z[1] - limit_speed) > 0.0;
    let (mut lo, mut hi) = (0.0, h);
    let mut length = h;
    let mut end = advance(p, eps, mode, z, h);
    for _ in 0..60 {
        let miss = end[1] - limit_speed;
        if miss.abs() <= 1e-12 * limit_speed.abs() {
            break;
        }
        if below(&end) {
            lo = length;
        } else {
            hi = length;
        }
        let newton = length - miss / state_costate_rhs(p, eps, mode, &end)[1];
        length = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        end = advance(p, eps, mode, z, length);
    }
    end[1] = limit_speed;
    (length, end)
}

/// Integrate one arc from (`start_time`, `start`), appending samples to `record` if given.
pub fn integrate_arc(
    p: &EmbParams,
    settings: &ArcSettings,
    arc: &Arc,
    start_time: f64,
    start: &Vector4<f64>,
    mut record: Option<&mut Samples>,
) -> Result<ArcEnd> {
    settings.validate()?;
    check_finite("start", start.as_slice())?;
    check_finite("start_time", &[start_time])?;
    let steps = step_count(settings, arc.duration)?;
    let eps = settings.eps;
    let limit_speed = match arc.mode {
        ArcMode::MaxTorque if arc.stop_at_speed_limit => Some(settings.speed_limit),
        ArcMode::MinTorque if arc.stop_at_speed_limit => Some(-settings.speed_limit),
        _ => None,
    };
    let beyond = |speed: f64, limit: f64| speed * limit.signum() >= limit.abs();
    if let Some(rec) = record.as_deref_mut() {
        rec.push(p, eps, arc.mode, start_time, start);
    }
    let mut z = *start;
    let mut time = start_time;
    let mut at_speed_limit = limit_speed.is_some_and(|limit| beyond(z[1], limit));
    if !at_speed_limit && steps > 0 {
        let h = arc.duration / steps as f64;
        for k in 1..=steps {
            let next = advance(p, eps, arc.mode, &z, h);
            if let Some(limit) = limit_speed.filter(|&limit| beyond(next[1], limit)) {
                let (length, end) = step_to_speed(p, eps, arc.mode, &z, h, limit);
                time += length;
                z = end;
                at_speed_limit = true;
                break;
            }
            z = next;
            time = start_time + k as f64 * h;
            if let Some(rec) = record.as_deref_mut() {
                if k % rec.every == 0 && k < steps {
                    rec.push(p, eps, arc.mode, time, &z);
                }
            }
        }
        if let Some(rec) = record {
            rec.push(p, eps, arc.mode, time, &z);
        }
    }
    Ok(ArcEnd { time, state: z, at_speed_limit })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::reduced::reduced_rhs;
    use nalgebra::Vector2;

    const SETTINGS: ArcSettings = ArcSettings { eps: 1000.0, step: 1e-6, speed_limit: 300.0 };

    fn hamiltonian(p: &EmbParams, mode: ArcMode, z: &Vector4<f64>) -> f64 {
        let f = state_costate_rhs(p, SETTINGS.eps, mode, z);
        1.0 + z[2] * f[0] + z[3] * f[1] // (5.6)
    }

    fn run(mode: ArcMode, duration: f64, stop: bool, start: Vector4<f64>) -> ArcEnd {
        let arc = Arc { mode, duration, stop_at_speed_limit: stop };
        integrate_arc(&EmbParams::optimised(), &SETTINGS, &arc, 0.0, &start, None).unwrap()
    }

    #[test]
    fn state_part_is_the_control_oriented_model() {
        let p = EmbParams::optimised();
        let z = Vector4::new(6.0, 120.0, -0.3, 0.02);
        let f = state_costate_rhs(&p, p.eps, ArcMode::MinTorque, &z);
        let g = reduced_rhs(&p, &Vector2::new(6.0, 120.0), -p.tm_max);
        assert!((f[0] - g[0]).abs() < 1e-15 && (f[1] - g[1]).abs() < 1e-9 * g[1].abs(), "{f} vs {g}");
    }

    #[test]
    fn costates_are_minus_the_hamiltonian_gradient() {
        let p = EmbParams::optimised();
        let z = Vector4::new(7.5, 40.0, -0.004, 0.001);
        let f = state_costate_rhs(&p, SETTINGS.eps, ArcMode::MaxTorque, &z);
        for (i, h) in [(0, 1e-6), (1, 1e-6)] {
            let mut up = z;
            let mut down = z;
            up[i] += h;
            down[i] -= h;
            let dh = (hamiltonian(&p, ArcMode::MaxTorque, &up) - hamiltonian(&p, ArcMode::MaxTorque, &down)) / (2.0 * h);
            assert!((f[2 + i] + dh).abs() < 1e-6 * dh.abs().max(1e-3), "p{}' = {} vs −∂H = {}", i + 1, f[2 + i], -dh);
        }
    }

    #[test]
    fn hamiltonian_is_constant_along_a_bang_arc() {
        let p = EmbParams::optimised();
        let start = Vector4::new(0.0, 10.0, -0.004, -0.0002);
        let end = run(ArcMode::MaxTorque, 0.02, false, start);
        let (h0, h1) = (hamiltonian(&p, ArcMode::MaxTorque, &start), hamiltonian(&p, ArcMode::MaxTorque, &end.state));
        assert!((h0 - h1).abs() < 1e-9, "{h0} vs {h1}");
    }

    #[test]
    fn crossing_zero_speed_keeps_the_costates_accurate() {
        // 21.6 kN: the friction slope at ω = 0 is ≈ 4e6 /s, 4 per 1 µs step, and the tanh
        // argument sweeps ≈ 16 per µs; at the coarser steps RK4 stages land in the band.
        let p = EmbParams::optimised();
        let start = Vector4::new(30.0, 5.0, -0.004, 0.0003);
        let arc = Arc { mode: ArcMode::MinTorque, duration: 1e-3, stop_at_speed_limit: false };
        let at = |step: f64| integrate_arc(&p, &ArcSettings { step, ..SETTINGS }, &arc, 0.0, &start, None).unwrap().state;
        let reference = at(1e-9);
        assert!(reference[1] < -5.0);
        for step in [1e-6, 1e-5, 4e-5] {
            let end = at(step);
            let error = (end - reference).component_div(&reference).abs().max();
            assert!(error < 1e-7, "step {step}: relative error {error:e}");
            let (h0, h1) = (hamiltonian(&p, ArcMode::MinTorque, &start), hamiltonian(&p, ArcMode::MinTorque, &end));
            assert!((h0 - h1).abs() < 1e-6 * h0.abs(), "step {step}: {h0} vs {h1}");
        }
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        let start = Vector4::new(0.0, 10.0, -0.004, -0.0002);
        let arc = Arc { mode: ArcMode::MaxTorque, duration: 0.02, stop_at_speed_limit: false };
        let at = |step: f64| {
            let settings = ArcSettings { step, ..SETTINGS };
            integrate_arc(&EmbParams::optimised(), &settings, &arc, 0.0, &start, None).unwrap().state
        };
        let reference = at(2.5e-6);
        let (coarse, fine) = ((at(4e-4) - reference).norm(), (at(2e-4) - reference).norm());
        let order = (coarse / fine).log2();
        assert!((order - 4.0).abs() < 0.3, "order {order} ({coarse:e}, {fine:e})");
    }

    #[test]
    fn bang_arc_stops_on_the_speed_limit() {
        let end = run(ArcMode::MaxTorque, 0.1, true, Vector4::new(0.0, 10.0, 0.0, 0.0));
        assert!(end.at_speed_limit && end.state[1] == 300.0);
        // Fig. 5.2 (docs/modelling/readings.md#velocity-limit-of-the-tracking-example): the limit is reached at ≈ 0.0313 s from (0, 10).
        assert!((end.time - 0.0313).abs() < 2e-4, "{}", end.time);
        // Located inside the last step: a slightly shorter fixed arc stays below the limit.
        let before = run(ArcMode::MaxTorque, end.time - 1e-7, true, Vector4::new(0.0, 10.0, 0.0, 0.0));
        assert!(!before.at_speed_limit && before.state[1] < 300.0 && before.state[1] > 299.9);
        let down = run(ArcMode::MinTorque, 0.1, true, Vector4::new(0.0, 0.0, 0.0, 0.0));
        assert!(down.at_speed_limit && down.state[1] == -300.0);
        let already = run(ArcMode::MaxTorque, 0.1, true, Vector4::new(1.0, 300.0, 0.0, 0.0));
        assert!(already.at_speed_limit && already.time == 0.0);
    }

    #[test]
    fn singular_arc_holds_speed_and_costates() {
        let p = EmbParams::optimised();
        let start = Vector4::new(4.0, 300.0, -1.0 / 300.0, 0.0);
        let end = run(ArcMode::Singular, 0.02, false, start);
        assert_eq!(end.state[1], 300.0);
        assert!((end.state[0] - (4.0 + 300.0 * 0.02)).abs() < 1e-9);
        assert_eq!((end.state[2], end.state[3]), (start[2], 0.0));
        let torque = arc_torque(&p, SETTINGS.eps, ArcMode::Singular, end.state[0], 300.0);
        assert!(torque > 0.0 && torque < p.tm_max);
    }

    #[test]
    fn samples_cover_the_arc_without_reallocating() {
        let p = EmbParams::optimised();
        let arc = Arc { mode: ArcMode::MaxTorque, duration: 1e-3 + 5e-7, stop_at_speed_limit: false };
        let mut samples = Samples::for_arc(&SETTINGS, &arc, 100).unwrap();
        let capacity = samples.time.capacity();
        let end = integrate_arc(&p, &SETTINGS, &arc, 0.5, &Vector4::new(0.0, 0.0, 0.0, 0.0), Some(&mut samples)).unwrap();
        assert_eq!(samples.time.capacity(), capacity);
        assert_eq!(samples.time.len(), 12); // start, every 100th of 1001 steps, end
        assert_eq!((samples.time[0], *samples.time.last().unwrap()), (0.5, end.time));
        assert!(samples.time.windows(2).all(|w| w[1] > w[0]));
        assert!(samples.motor_torque.iter().all(|&t| t == p.tm_max));
    }

    #[test]
    fn rejects_bad_input() {
        let p = EmbParams::optimised();
        let arc = Arc { mode: ArcMode::MaxTorque, duration: 0.01, stop_at_speed_limit: false };
        let start = Vector4::zeros();
        let bad = |settings: ArcSettings, arc: Arc, start: Vector4<f64>| integrate_arc(&p, &settings, &arc, 0.0, &start, None).is_err();
        assert!(bad(ArcSettings { step: 0.0, ..SETTINGS }, arc, start));
        assert!(bad(ArcSettings { eps: f64::NAN, ..SETTINGS }, arc, start));
        assert!(bad(ArcSettings { speed_limit: -1.0, ..SETTINGS }, arc, start));
        assert!(bad(SETTINGS, Arc { duration: -1.0, ..arc }, start));
        assert!(bad(SETTINGS, Arc { duration: 1e3, ..arc }, start));
        assert!(bad(SETTINGS, arc, Vector4::new(0.0, f64::INFINITY, 0.0, 0.0)));
        assert!(Samples::for_arc(&SETTINGS, &arc, 0).is_err());
    }
}
