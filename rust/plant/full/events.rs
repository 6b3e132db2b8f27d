//! The events that end a slip step of the full-order model early, as margin functions for the
//! event location: ω reaching zero, the current reaching the amplifier's limit, a held current
//! being released.

use nalgebra::Vector3;

use crate::params::EmbParams;

/// What ends a slip step early.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) enum SlipEvent {
    /// ω reaches 0 from the side of sign s (Karnopp slip).
    SpeedZero(f64),
    /// iq reaches c·i_max while free.
    LimitReached(f64),
    /// The held current is released: the PI's voltage no longer drives it past the limit.
    LimitReleased,
}

/// The events a slip step watches, as margins that are ≥ 0 before their event and cross zero at
/// it, all in the units of the speed margin s·ω (the others scaled by `scale` = 1 + |ω0|, so the
/// crossing search has one tolerance).
pub(super) struct SlipEvents<'a> {
    pub(super) p: &'a EmbParams,
    pub(super) voltage: f64,
    pub(super) slip_sign: Option<f64>,
    /// Some(c): the step took the free current beyond c·i_max.
    pub(super) reaching: Option<f64>,
    /// Some(c): the current is held at c·i_max.
    pub(super) held: Option<f64>,
    pub(super) scale: f64,
}

impl SlipEvents<'_> {
    fn margins(&self, x: &Vector3<f64>) -> [(f64, SlipEvent); 3] {
        let p = self.p;
        let speed = self.slip_sign.map_or((f64::INFINITY, SlipEvent::SpeedZero(0.0)), |s| (s * x[1], SlipEvent::SpeedZero(s)));
        let reached = self.reaching.map_or((f64::INFINITY, SlipEvent::LimitReached(0.0)), |c| {
            ((p.i_max - c * x[2]) / p.i_max * self.scale, SlipEvent::LimitReached(c))
        });
        let released = self.held.map_or((f64::INFINITY, SlipEvent::LimitReleased), |c| {
            ((c * (self.voltage - p.kb * x[1]) - p.rm * p.i_max) / p.vq_max * self.scale, SlipEvent::LimitReleased)
        });
        [speed, reached, released]
    }

    /// The smallest margin: it crosses zero at the first event.
    pub(super) fn margin(&self, x: &Vector3<f64>) -> f64 {
        self.margins(x).iter().fold(f64::INFINITY, |m, e| m.min(e.0))
    }

    /// The event a located crossing at `x` belongs to: of those whose margin the whole step
    /// (ending at `x1`) crossed, the one with the smallest margin at `x`.
    pub(super) fn first(&self, x: &Vector3<f64>, x1: &Vector3<f64>) -> SlipEvent {
        let crossed = self.margins(x1).map(|e| e.0 < 0.0);
        let margins = self.margins(x);
        let candidates = margins.iter().zip(crossed).filter(|(_, c)| *c).map(|(e, _)| *e);
        candidates.fold((f64::INFINITY, margins[0].1), |best, e| if e.0 < best.0 { e } else { best }).1
    }
}
