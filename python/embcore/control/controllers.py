"""Clamp-force controllers (Ch. 5), each running the same Rust code as the simulator.

Every controller can be used standalone, for your own plant, a co-simulation or
hardware-in-the-loop: ``step(clamp_force, motor_angle, motor_speed, reference, ...)`` returns
the motor-torque reference [N·m] for one force-loop period and ``reset()`` clears its state.

Feedback in the air gap: below ``contact_force`` the angle-based laws (TOC, NTOC) use the encoder
angle (relative to the calibrated contact point) instead of θ(F), and a zero-force reference
means θ_r = −clearance, so they act as a clearance (position) controller there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from embcore import _core
from embcore.errors import ParameterError
from embcore.params import Params

from .switching import NTOC_ACCELERATION_DISCOUNT, SwitchingCurveFit, fit_switching_curve

__all__ = [
    "CascadedPi",
    "ClampForceController",
    "Ntoc",
    "NtocGains",
    "PiGains",
    "ScheduledLayer",
    "TimeOptimalFeedback",
    "friction_eps_for",
]

#: Default tanh slope of the controllers' friction feed-forward [s/rad], for clean speed
#: feedback: steep enough that the feed-forward holds the full dry friction from ≈ 0.5 rad/s,
#: which slow tracking needs (the general NTOC loses 1–2 dB at 1 Hz with eps = 0.2). With noisy
#: speed feedback use :func:`friction_eps_for`.
DEFAULT_FRICTION_EPS = 5.0


def friction_eps_for(speed_noise_std: float, product: float = 0.1) -> float:
    """Friction-feed-forward slope for a speed-noise level: eps = product/σω, at most the default.

    With eps·σω = 0.1 the tanh(eps·ω) term hardly flips on noise at rest: at a 30 kN hold with
    σω = 0.5 rad/s the torque std is 0.13 N·m, against 1.6 N·m with the plant's eps (docs/modelling/readings.md#friction-feed-forward-with-noisy-speed).

    Parameters
    ----------
    speed_noise_std : float
        Standard deviation of the measured motor speed [rad/s] (≥ 0).
    product : float
        Target eps·σω [-].
    """
    if not (speed_noise_std >= 0.0 and speed_noise_std != float("inf")):
        raise ParameterError(f"parameter `speed_noise_std` = {speed_noise_std} is invalid: allowed finite and ≥ 0 [rad/s]")
    _positive("product", product, "-")
    if speed_noise_std == 0.0:
        return DEFAULT_FRICTION_EPS
    return min(DEFAULT_FRICTION_EPS, product / speed_noise_std)


def _positive(name: str, value: float, unit: str) -> None:
    if not (value == value and abs(value) != float("inf") and value > 0.0):
        raise ParameterError(f"parameter `{name}` = {value} is invalid: allowed finite and > 0 [{unit}]")


class ClampForceController:
    """Base of the controllers: a Rust controller with ``step`` and ``reset``."""

    _controller: _core.Controller

    def step(
        self,
        clamp_force: float,
        motor_angle: float,
        motor_speed: float,
        reference: float,
        reference_rate: float = 0.0,
        reference_acceleration: float = 0.0,
    ) -> float:
        """One force-loop step.

        Parameters
        ----------
        clamp_force : float
            Measured clamp force [N].
        motor_angle : float
            Encoder angle relative to the contact point [rad] (used in the air gap).
        motor_speed : float
            Measured motor speed [rad/s].
        reference, reference_rate, reference_acceleration : float
            Force reference [N] and its derivatives [N/s], [N/s²] (general NTOC only).

        Returns
        -------
        float
            Motor-torque reference Tm_ref [N·m], within ±Tm_max.
        """
        return self._controller.step(
            clamp_force, motor_angle, motor_speed, reference, reference_rate, reference_acceleration
        )

    def reset(self) -> None:
        """Clear integrators and latched set-points."""
        self._controller.reset()

    @property
    def rust(self) -> _core.Controller:
        """The underlying Rust controller (the simulator runs a copy of it)."""
        return self._controller


@dataclass(frozen=True)
class NtocGains:
    """NTOC gains (Sec. 5.2.4). Defaults: the experimental ks = 2, s_sat = 4 rad, ω_sat = 50 rad/s.

    Attributes
    ----------
    ks : float
        Gain on the saturated switching offset (≥ 2 in the thesis) [-].
    s_sat : float
        Boundary-layer width [rad].
    omega_sat : float
        Speed-error scale e2_sat / ω_sat [rad/s]; must be > 0.
    kc : float
        Velocity-limit regulator gain (5.25) [1/s].
    velocity_band : float
        Δ of (5.25)–(5.26) [rad/s].
    """

    ks: float = 2.0
    s_sat: float = 4.0
    omega_sat: float = 50.0
    kc: float = 100.0
    velocity_band: float = 20.0

    def __post_init__(self) -> None:
        _positive("gains.ks", self.ks, "-")
        _positive("gains.s_sat", self.s_sat, "rad")
        _positive("gains.omega_sat", self.omega_sat, "rad/s")
        _positive("gains.kc", self.kc, "1/s")
        _positive("gains.velocity_band", self.velocity_band, "rad/s")


@dataclass(frozen=True)
class ScheduledLayer:
    """Boundary layer scheduled on the step size (beyond the thesis, docs/modelling/readings.md#scheduled-boundary-layer).

    At each reference jump larger than ``jump`` [rad], s_sat = clip(Δθ²/divisor, min_s_sat,
    max_s_sat) with Δθ the angle still to go (defaults chosen on the nominal plant: 1 and 2 kN
    steps from 0.4 kN come within 1.22× and 1.12× of time-optimal without overshoot), and ω_sat re-derived so that the layer's
    linearised dynamics have damping ratio ``damping``. A step whose s_sat reaches the nominal
    one runs the nominal gains: the thesis controller.
    """

    divisor: float = 20.0
    min_s_sat: float = 0.3
    max_s_sat: float = 4.0
    jump: float = 0.05
    damping: float = 1.0


class Ntoc(ClampForceController):
    """Near-time-optimal control: general (5.26) or simplified (5.31).

    Parameters
    ----------
    params : Params
        The controller's model (feed-forward N·Fcl + T̄f and the force→angle map).
    gains : NtocGains
    law : {"simplified", "general"}
        (5.31) for set-points (ω_r = 0) or (5.26) tracking with ω_r, ω̇_r from the reference.
    boundary_layer : ScheduledLayer, optional
        Schedule s_sat on the step size; None keeps the gains' s_sat (the thesis).
    friction_eps : float
        tanh slope of the friction feed-forward [s/rad], separate from the plant's eps.
    contact_force : float
        Below this measured force the encoder angle is the feedback [N].
    clearance : float
        Retraction angle for a zero-force reference [rad].
    curve : SwitchingCurveFit, optional
        φa; by default the fit of Fig. 5.10 for ``params`` built with the acceleration discount
        :data:`~embcore.control.switching.NTOC_ACCELERATION_DISCOUNT` (0.97).
    """

    def __init__(
        self,
        params: Params,
        gains: NtocGains | None = None,
        *,
        law: Literal["simplified", "general"] = "simplified",
        boundary_layer: ScheduledLayer | None = None,
        friction_eps: float = DEFAULT_FRICTION_EPS,
        contact_force: float = 50.0,
        clearance: float = 0.0,
        curve: SwitchingCurveFit | None = None,
    ) -> None:
        self.params = params
        self.gains = gains if gains is not None else NtocGains()
        self.law = law
        self.boundary_layer = boundary_layer
        self.curve = (
            curve
            if curve is not None
            else fit_switching_curve(params, acceleration_discount=NTOC_ACCELERATION_DISCOUNT)
        )
        g = self.gains
        schedule = None
        if boundary_layer is not None:
            b = boundary_layer
            schedule = (b.divisor, b.min_s_sat, b.max_s_sat, b.jump, b.damping)
        self._controller = _core.ntoc_controller(
            params, g, list(self.curve.coefficients), law=law, friction_eps=friction_eps,
            contact_force=contact_force, clearance=clearance, schedule=schedule,
        )

    def active_layer(self) -> tuple[float, float]:
        """The boundary layer in use: (s_sat [rad], 1/ω_sat [s/rad])."""
        layer = self._controller.active_layer()
        assert layer is not None
        return layer


class TimeOptimalFeedback(ClampForceController):
    """Time-optimal feedback (5.18) from the exact switching curve through the set-point.

    It chatters between ±Tm_max at the target (Fig. 5.5), as a sampled bang–bang law must.
    """

    def __init__(
        self,
        params: Params,
        *,
        friction_eps: float = DEFAULT_FRICTION_EPS,
        contact_force: float = 50.0,
        clearance: float = 0.0,
    ) -> None:
        self.params = params
        self._controller = _core.toc_controller(params, friction_eps, contact_force, clearance)


@dataclass(frozen=True)
class PiGains:
    """Cascaded force → speed PI gains (Fig. 2.1).

    The speed loop is placed by pole placement on J·ω̇ = Tm: a double pole at
    ``speed_bandwidth`` gives k_p = 2·ω_n·J and k_i = ω_n²·J; ``force_gain`` comes from the
    tuning rule (:func:`embcore.control.tuning.tune_baseline_pi`).
    """

    force_gain: float
    speed_kp: float
    speed_ki: float
    speed_limit: float = 300.0
    torque_limit: float = 3.0

    @classmethod
    def from_speed_bandwidth(
        cls, params: Params, force_gain: float, speed_bandwidth: float = 150.0
    ) -> PiGains:
        """Speed PI with a double pole at ``speed_bandwidth`` [rad/s] on ``params.J``."""
        _positive("speed_bandwidth", speed_bandwidth, "rad/s")
        return cls(
            force_gain=force_gain,
            speed_kp=2.0 * speed_bandwidth * params.J,
            speed_ki=speed_bandwidth**2 * params.J,
            speed_limit=params.omega_max,
            torque_limit=params.Tm_max,
        )


@dataclass
class CascadedPi(ClampForceController):
    """The industry baseline: cascaded force P → speed PI with clamping anti-wind-up.

    Parameters
    ----------
    gains : PiGains
    period : float
        Force-loop sample time [s] (the integrator's step).
    """

    gains: PiGains
    period: float = 1e-3
    _controller: _core.Controller = field(init=False, repr=False)

    def __post_init__(self) -> None:
        g = self.gains
        self._controller = _core.pi_controller(
            g.force_gain, g.speed_kp, g.speed_ki, g.speed_limit, g.torque_limit, self.period
        )
