//! Stepping a model that is stiff only inside a thin layer of its state space: the smooth
//! friction's tanh(eps·ω) has a slope eps·Ts/J of up to ≈ 6·10⁶ s⁻¹ for |eps·ω| ≲ 3 and is
//! tame outside it, where h·‖J‖∞ ≈ 0.05 at 200 µs.
//!
//! Outside the layer a step is explicit RK4 (order 4, no Jacobian, no Newton). A step whose end
//! would lie in the layer (or past it, ω having changed sign) is cut where it reaches the
//! layer's edge, located by [`locate_root`] on RK4 steps whose stages as well stay outside the
//! layer, so that they are accurate up to there. In
//! the layer the step is the L-stable SDIRK3, which damps the layer's fast transient and follows
//! its slow manifold (the motor resting or creeping in static friction), with its length
//! controlled by its embedded error estimate: where the motor passes through the layer (a reversal, a
//! break-away) the tanh turns within a microsecond and the step shrinks to it; where the motor
//! rests the step grows to the whole remaining interval. Fixed SDIRK3 steps across the turn, as
//! in [`super::Sdirk3`] alone, make errors that fall neither fast nor steadily with the step
//! (order reduction), and an explicit scheme is unstable there.

use nalgebra::{Const, DimMin, SVector};

use super::hybrid::{locate_root, EXPLICIT_STEP_LIMIT};
use super::{Rk4, Sdirk3, Stiff};
use crate::error::{EmbError, Result};
use crate::sim::resources::{Poll, POLL_EVERY};

/// A stiff right-hand side whose stiffness is confined to a layer |c(x)| < edge(x) about the
/// surface c(x) = 0 of a coordinate c (eps·ω for the smooth friction).
pub trait Layered<const N: usize>: Stiff<N> {
    /// The coordinate c(x) whose sign tells the side of the layer.
    fn layer_coordinate(&self, x: &SVector<f64, N>) -> f64;
    /// The layer's half-width in c at x for steps of length `h` (narrower for shorter steps).
    fn layer_edge(&self, x: &SVector<f64, N>, h: f64) -> f64;
    /// A bound of h·‖J(x)‖∞ valid outside the layer (an explicit step is taken where it is at
    /// most [`LAYER_STEP_LIMIT`]).
    fn outside_stiffness(&self, x: &SVector<f64, N>, h: f64) -> f64;
    /// The time x would take to cross the layer at its present rate (steps of length `h`):
    /// the first step in the layer is a fraction of it, so that a passage through the layer is
    /// resolved (an error estimate cannot see a turn that the step jumps over).
    fn crossing_time(&self, t: f64, x: &SVector<f64, N>, h: f64) -> f64;
    /// Absolute local-error tolerance per component of an SDIRK3 step in the layer.
    fn layer_atol(&self) -> SVector<f64, N>;
}

/// The step length the layer's control last chose, carried from one call to the next.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LayerStep(pub f64);

impl Default for LayerStep {
    /// No step taken yet: the first is as long as the interval allows.
    fn default() -> Self {
        Self(f64::INFINITY)
    }
}

/// Largest h·‖J‖∞ of an explicit step; the layer's edge is drawn at half of it.
pub const LAYER_STEP_LIMIT: f64 = EXPLICIT_STEP_LIMIT;

/// Precision of the edge's location, in the margin's units: the state there is an accurate RK4
/// state wherever the cut falls, so the edge is only found well enough to start SDIRK3 near it.
const EDGE_TOLERANCE: f64 = 0.25;

/// Advance `x` from `t` over `dt`: RK4 steps of at most `max_step` outside the layer (where
/// [`Layered::outside_stiffness`] ≤ [`LAYER_STEP_LIMIT`] as well), the entries located, and error-controlled SDIRK3
/// steps in it, starting from the length in `layer` (updated). Calls `poll` every
/// [`POLL_EVERY`] steps.
pub fn advance_layered<S: Layered<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    dt: f64,
    max_step: f64,
    layer: &mut LayerStep,
    poll: &mut Poll<'_>,
) -> Result<SVector<f64, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let (mut x, mut remaining, mut taken) = (*x, dt, 0_u64);
    let mut entered = false;
    let mut known_edge = None; // (h, the edge at x for steps of h)
    while remaining > 1e-12 * dt {
        let time = t + (dt - remaining);
        let h = remaining / (remaining / max_step * (1.0 - 1e-12)).ceil().max(1.0);
        let coordinate = sys.layer_coordinate(&x);
        let side = coordinate.signum();
        let edge = match known_edge {
            Some((step, edge)) if step == h => edge,
            _ => sys.layer_edge(&x, h),
        };
        known_edge = None;
        let explicit = !entered && side * coordinate > edge && sys.outside_stiffness(&x, h) <= LAYER_STEP_LIMIT;
        entered = false;
        let used = if explicit {
            // The margin of a step: how far outside the layer its end and its stages stayed.
            let step = |tau: f64| -> Result<(f64, (SVector<f64, N>, f64))> {
                let (end, stages) = Rk4::advance_with_stage_states(sys, time, &x, tau);
                let nearest = stages.iter().fold(side * sys.layer_coordinate(&end), |c, y| c.min(side * sys.layer_coordinate(y)));
                let end_edge = sys.layer_edge(&end, h);
                Ok((nearest - edge.max(end_edge), (end, end_edge)))
            };
            let (margin, (x1, end_edge)) = step(h)?;
            if margin > 0.0 {
                (x, known_edge) = (x1, Some((h, end_edge)));
                h
            } else {
                let (tau, (at_edge, _)) = locate_root(step, (side * coordinate - edge, margin, (x1, end_edge)), h, EDGE_TOLERANCE)?;
                (x, entered) = (at_edge, true);
                tau
            }
        } else {
            layer.0 = layer.0.min(CROSSING_FRACTION * sys.crossing_time(time, &x, h));
            let (next, used) = controlled_step(sys, time, &x, remaining, edge, layer)?;
            x = next;
            used
        };
        remaining -= used;
        taken += 1;
        if taken % POLL_EVERY == 0 {
            poll()?;
        }
    }
    Ok(x)
}

/// The first step in the layer is at most this fraction of [`Layered::crossing_time`].
const CROSSING_FRACTION: f64 = 0.5;

/// Most rejected tries of one controlled step.
const MAX_REJECTIONS: usize = 60;

/// The most a step in the layer may move the layer's coordinate, as a share of the edge.
const LAYER_MOVE: f64 = 0.5;

/// One SDIRK3 step of at most `remaining`, its length controlled by its embedded error
/// estimate ([`Sdirk3::step_with_error`], order h³): accepted where the estimate is within
/// [`Layered::layer_atol`] and the step moved the layer's coordinate by at most [`LAYER_MOVE`]
/// of the `edge` (a turn of the tanh inside a step can escape the estimate, as at a break-away
/// from rest). Returns the state and the length taken.
fn controlled_step<S: Layered<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    remaining: f64,
    edge: f64,
    layer: &mut LayerStep,
) -> Result<(SVector<f64, N>, f64)>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let atol = sys.layer_atol();
    let mut h = if layer.0 > 0.0 { layer.0.min(remaining) } else { remaining };
    for _ in 0..MAX_REJECTIONS {
        let Ok((next, estimate)) = Sdirk3::step_with_error(sys, t, x, h) else {
            h *= 0.5; // Newton failed: a shorter step
            continue;
        };
        let error = (0..N).map(|i| estimate[i].abs() / atol[i]).fold(0.0, f64::max);
        let moved = (sys.layer_coordinate(&next) - sys.layer_coordinate(x)).abs() / (LAYER_MOVE * edge.max(1.0));
        let factor = if error > 0.0 { 0.9 * error.powf(-1.0 / 3.0) } else { 4.0 };
        let factor = if moved > 1.0 { factor.min(0.9 / moved) } else { factor };
        if error <= 1.0 && moved <= 1.0 {
            layer.0 = h * factor.clamp(0.2, 4.0);
            return Ok((next, h));
        }
        h *= factor.clamp(0.1, 0.9);
    }
    Err(EmbError::Integration { time: t, reason: format!("no step in the stiff layer met its tolerance after {MAX_REJECTIONS} tries") })
}
