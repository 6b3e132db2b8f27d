"""The judder rig (Figs. 6.1, 7.1): an EMB model, the disc on its dynamometer and a BTV compensator
(LPV, Ch. 6, or AFC, Ch. 7).

EMB models (``model``):

- ``"linear"``: the closed-loop model (6.1)–(6.3) the compensator is designed on, discretised
  exactly at the compensator period; its power columns use the motor torque the brake would need,
  Tm = J·θ̈ + N·k̄·θ + T̄f(θ, ω).
- ``"full"``: the full-order plant with its 5 kHz current loop and Karnopp friction under a
  clamp-force controller (default: simplified NTOC, Sec. 5.2) at ``control_rate``; the
  compensator's Fcl_r is its force reference. Electrical power vq·iq is recorded.
- ``"reduced"``: the control-oriented model under the same controller.

Per compensator sample the torque sensor reads Tb (3.27) with its noise and the wheel-speed
sensor ω_d with its noise; the compensator returns Fcl_r, or with compensation off
Fcl_r = Fcl_ff = Tb_r/(2·μ̂·rd) (6.17).

**Power.** ``mechanical_power`` = Tm·ω (motor shaft), ``electrical_power`` = vq·iq (full model
only, signed); :func:`~embcore.judder.metrics.judder_metrics` reports the mean and peak of the
electrical input power max(vq·iq, 0) and of |Tm·ω| over a window.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.sim.sensors import Sensors
from embcore.control.controllers import ClampForceController, Ntoc
from embcore.errors import InputError
from embcore.params import Params

from .afc import AfcCompensator
from .corner import DEFAULT_MU_HAT, BrakeCorner
from .disc import Dynamometer
from .lpv import LpvCompensator

if TYPE_CHECKING:
    import polars as pl

__all__ = ["JudderResult", "simulate_judder", "start_judder"]

FloatArray = NDArray[np.float64]
Model = Literal["linear", "full", "reduced"]
Compensator = LpvCompensator | AfcCompensator


@dataclass(frozen=True)
class JudderResult:
    """Rig columns, one row per record instant (SI units).

    ``brake_torque`` is the true Tb (3.27), ``measured_brake_torque`` the torque-sensor reading
    at the last compensator sample, ``brake_torque_error`` e_b = Tb − Tb_r (6.12),
    ``torque_variation`` the BTV as applied (with its force scaling), ``estimated_wheel_acceleration``
    the α_d the compensator used (NaN when off), ``compensating`` 1/0.
    """

    time: FloatArray
    disc_angle: FloatArray
    wheel_speed: FloatArray
    wheel_acceleration: FloatArray
    estimated_wheel_acceleration: FloatArray
    brake_torque: FloatArray
    measured_brake_torque: FloatArray
    brake_torque_reference: FloatArray
    brake_torque_error: FloatArray
    torque_variation: FloatArray
    clamp_force: FloatArray
    clamp_force_reference: FloatArray
    motor_angle: FloatArray
    motor_speed: FloatArray
    motor_torque: FloatArray
    mechanical_power: FloatArray
    electrical_power: FloatArray
    compensating: FloatArray

    def columns(self) -> dict[str, FloatArray]:
        """All columns by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_polars(self) -> pl.DataFrame:
        """The columns as a polars DataFrame."""
        import polars as pl

        return pl.DataFrame(self.columns())

    def window(self, start: float, end: float | None = None) -> JudderResult:
        """The rows with start ≤ time < end (end: the last row included)."""
        t = self.time
        mask = (t >= start) & ((t < end) if end is not None else np.ones_like(t, dtype=bool))
        return JudderResult(**{name: column[mask] for name, column in self.columns().items()})

    @classmethod
    def concatenate(cls, parts: list[JudderResult]) -> JudderResult:
        """Chunks of one run, in order."""
        if not parts:
            raise InputError("input `parts` is invalid: is empty")
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)})


def _rate(name: str, rate: float | None, default: float) -> float:
    if rate is None:
        return default
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"input `{name}` = {rate} is invalid: must be finite and > 0 [Hz]")
    return 1.0 / float(rate)


class JudderRun:
    """A rig advanced chunk by chunk (:meth:`advance`), with Tb_r and compensation switchable
    between chunks. Build with :func:`start_judder`."""

    def __init__(self, rust: _core.JudderRun) -> None:
        self._rust = rust

    def advance(self, duration: float, *, final_row: bool = False) -> JudderResult:
        """Simulate ``duration`` [s] more; this chunk's rows."""
        return JudderResult(**self._rust.advance(float(duration), final_row))

    def set_torque_reference(self, torque_reference: float) -> None:
        """Tb_r [N·m] from the next compensator sample on (the compensator keeps its design point)."""
        self._rust.set_torque_reference(float(torque_reference))

    def set_compensating(self, on: bool) -> None:
        """Switch the compensator on (from a reset state) or off (Fcl_r = Fcl_ff)."""
        self._rust.set_compensating(bool(on))

    def set_compensator_order(self, active_order: int) -> None:
        """Run the first ``active_order`` harmonics of the rig's AFC (those switched on start from zero)."""
        self._rust.set_compensator_order(int(active_order))

    @property
    def time(self) -> float:
        """Simulated time so far [s]."""
        return self._rust.time


def start_judder(
    params: Params,
    dynamometer: Dynamometer,
    compensator: Compensator | None = None,
    *,
    torque_reference: float = 100.0,
    mu_hat: float | None = None,
    model: Model = "linear",
    compensating: bool = True,
    corner: BrakeCorner | None = None,
    controller: ClampForceController | None = None,
    friction: Literal["karnopp", "smooth"] = "karnopp",
    substeps: int = 1,
    control_rate: float = 1000.0,
    compensator_rate: float | None = None,
    record_rate: float | None = None,
    sensors: Sensors | None = None,
) -> JudderRun:
    """A judder rig to advance in chunks; arguments as :func:`simulate_judder`."""
    mu = float(mu_hat) if mu_hat is not None else (compensator.corner.mu_hat if compensator is not None else DEFAULT_MU_HAT)
    default_period = compensator.sample_time if compensator is not None else 1e-3
    comp_period = _rate("compensator_rate", compensator_rate, default_period)
    record_period = _rate("record_rate", record_rate, comp_period)
    control_period = _rate("control_rate", control_rate, 1e-3)
    if model == "linear":
        linear = corner if corner is not None else (compensator.corner if compensator is not None else BrakeCorner.from_ntoc(params, torque_reference, mu_hat=mu))
        rust_controller = None
    elif model in ("full", "reduced"):
        linear = None
        ctrl = controller if controller is not None else Ntoc(params)
        rust_controller = ctrl.rust
    else:
        raise InputError(f"input `model` = {model!r} is invalid: allowed \"linear\", \"full\" or \"reduced\"")
    rust = _core.JudderRun(
        params, dynamometer.rust, float(torque_reference), mu, sensors if sensors is not None else Sensors(),
        compensator=compensator.rust if compensator is not None else None,
        compensating=bool(compensating and compensator is not None),
        model=model, corner=linear, controller=rust_controller, friction=friction, substeps=substeps,
        control_period=control_period, compensator_period=comp_period, record_period=record_period,
    )
    return JudderRun(rust)


def simulate_judder(
    params: Params,
    dynamometer: Dynamometer,
    compensator: Compensator | None,
    duration: float,
    *,
    torque_reference: float = 100.0,
    mu_hat: float | None = None,
    model: Model = "linear",
    compensate_from: float = 0.0,
    corner: BrakeCorner | None = None,
    controller: ClampForceController | None = None,
    friction: Literal["karnopp", "smooth"] = "karnopp",
    substeps: int = 1,
    control_rate: float = 1000.0,
    compensator_rate: float | None = None,
    record_rate: float | None = None,
    sensors: Sensors | None = None,
) -> JudderResult:
    """Simulate the judder rig.

    Parameters
    ----------
    params : Params
        The EMB (Table 4.3 as the truth in Ch. 6).
    dynamometer : Dynamometer
        Disc, BTV profile and scaling, true μ, wheel-speed profile, sensor noise.
    compensator : LpvCompensator, AfcCompensator or None
        None: uncompensated (Fcl_r = Fcl_ff). Copied: the caller's state is untouched.
    duration : float
        Simulated time [s] (a whole number of base periods).
    torque_reference : float
        Tb_r [N·m].
    mu_hat : float, optional
        μ̂ of the uncompensated feed-forward; default the compensator's (else 0.9·0.607).
    model : {"linear", "full", "reduced"}
        EMB model (module docs).
    compensate_from : float
        Compensation starts at this time [s] (uncompensated before); 0: from the start.
    corner : BrakeCorner, optional
        kp, kd, k̄ of the linear model (default the compensator's).
    controller : ClampForceController, optional
        For "full"/"reduced" (default ``Ntoc(params)``).
    control_rate, compensator_rate, record_rate : float, optional
        Controller [Hz] (full/reduced), compensator and torque-sensor rate [Hz] (default from the
        compensator's sample time, else 1 kHz) and recording [Hz] (default the compensator rate).
    sensors : Sensors, optional
        Clamp-force-loop sensors (full/reduced).

    Returns
    -------
    JudderResult
    """
    if not (np.isfinite(compensate_from) and compensate_from >= 0):
        raise InputError(f"input `compensate_from` = {compensate_from} is invalid: allowed finite and ≥ 0 [s]")
    run = start_judder(
        params, dynamometer, compensator, torque_reference=torque_reference, mu_hat=mu_hat, model=model,
        compensating=compensate_from == 0.0, corner=corner, controller=controller, friction=friction, substeps=substeps,
        control_rate=control_rate, compensator_rate=compensator_rate, record_rate=record_rate, sensors=sensors,
    )
    if compensate_from == 0.0 or compensator is None or compensate_from >= duration:
        return run.advance(duration, final_row=True)
    first = run.advance(compensate_from)
    run.set_compensating(True)
    second = run.advance(duration - compensate_from, final_row=True)
    return JudderResult.concatenate([first, second])
