"""The closed loop on the rig (Fig. 5.11), run by the Rust loop engine: plant, 5 kHz current loop,
clamp-force controller, sensors."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.errors import InputError
from embcore.params import Params
from embcore.plant import Friction, Integrator

from embcore.control.controllers import ClampForceController
from embcore.control.reference import Reference

from .sensors import Sensors

if TYPE_CHECKING:
    import polars as pl

__all__ = ["ClosedLoopResult", "simulate_closed_loop", "start_run"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ClosedLoopResult:
    """Closed-loop columns, one row per record instant (SI units).

    ``clamp_force_reference`` is the held reference the controller saw, ``measured_*`` the
    sensor outputs, ``torque_reference`` the controller command held until the next force-loop
    step, ``motor_torque`` = Kt·iq, ``current`` iq [A], ``voltage`` vq [V] (NaN for the reduced
    model).
    """

    time: FloatArray
    clamp_force_reference: FloatArray
    clamp_force: FloatArray
    measured_clamp_force: FloatArray
    motor_angle: FloatArray
    motor_speed: FloatArray
    measured_motor_speed: FloatArray
    torque_reference: FloatArray
    motor_torque: FloatArray
    current: FloatArray
    voltage: FloatArray

    def columns(self) -> dict[str, FloatArray]:
        """All columns by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_polars(self) -> pl.DataFrame:
        """The columns as a polars DataFrame (zero-copy where polars allows)."""
        import polars as pl

        return pl.DataFrame(self.columns())


def _period(name: str, rate: float | None, default: float) -> float:
    if rate is None:
        return default
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"input `{name}` = {rate} is invalid: must be finite and > 0 [Hz]")
    return 1.0 / rate


def start_run(
    params: Params,
    controller: ClampForceController,
    reference: Reference,
    *,
    model: Literal["full", "reduced"] = "full",
    friction: Friction = "karnopp",
    control_rate: float = 1000.0,
    reference_rate: float | None = None,
    record_rate: float | None = None,
    sensors: Sensors | None = None,
    x0: tuple[float, float] | None = None,
    substeps: int = 1,
    integrator: Integrator = "auto",
    log_path: str | None = None,
    scenario: str = "",
    metadata: dict[str, str] | None = None,
    preview_every: int = 10,
    channels: list[str] | None = None,
) -> _core.ClosedLoopRun:
    """A closed loop to advance chunk by chunk (``run.advance(seconds)``), optionally logged.

    Arguments as :func:`simulate_closed_loop`; with ``log_path`` every chunk is appended to an
    MCAP log as it is simulated (``scenario`` as its attachment, ``metadata`` as its metadata
    record, a preview sample every ``preview_every`` rows, block columns for ``channels``, all
    by default). Call ``run.finish()`` at the end.
    """
    control_period = _period("control_rate", control_rate, 1e-3)
    designed = getattr(controller, "control_rate", None)
    if designed is not None and abs(control_period * float(designed) - 1.0) > 1e-9:
        raise InputError(
            f"input `control_rate` = {control_rate} Hz is invalid: this controller's model is "
            f"discretised for {float(designed):g} Hz (pass control_rate={float(designed):g})"
        )
    return _core.ClosedLoopRun(
        params,
        controller.rust,
        reference.to_dict(),
        sensors if sensors is not None else Sensors(),
        model=model,
        friction=friction,
        substeps=substeps,
        integrator=integrator,
        x0=None if x0 is None else [float(x0[0]), float(x0[1])],
        control_period=control_period,
        reference_period=_period("reference_rate", reference_rate, control_period),
        record_period=_period("record_rate", record_rate, control_period),
        log_path=log_path,
        scenario=scenario,
        metadata=metadata,
        preview_every=preview_every,
        channels=channels,
    )


def simulate_closed_loop(
    params: Params,
    controller: ClampForceController,
    reference: Reference,
    duration: float,
    *,
    model: Literal["full", "reduced"] = "full",
    friction: Friction = "karnopp",
    control_rate: float = 1000.0,
    reference_rate: float | None = None,
    record_rate: float | None = None,
    sensors: Sensors | None = None,
    x0: tuple[float, float] | None = None,
    substeps: int = 1,
    integrator: Integrator = "auto",
) -> ClosedLoopResult:
    """Simulate a clamp-force controller on the EMB.

    Parameters
    ----------
    params : Params
        The plant (may differ from the controller's model).
    controller : ClampForceController
        Copied at the start: the run does not change its state.
    reference : Step, Ramp, Triangle, Sine, Piecewise or Samples
    duration : float
        Simulated time [s], a whole number of current-loop periods.
    model : {"full", "reduced"}
        Full-order plant with the 5 kHz current loop (default) or the control-oriented model.
    control_rate, reference_rate, record_rate : float
        Force loop [Hz] (250, 1000, 5000, …), reference update (default: control rate; 125 Hz on
        the hardware) and recording (default: control rate); each period a whole number of
        current-loop periods.
    sensors : Sensors, optional
        Ideal by default.
    x0 : (θ, ω), optional
        Initial state (default at rest at the contact point).
    substeps, integrator
        Plant integration, as in :func:`embcore.simulate_open_loop`.

    Returns
    -------
    ClosedLoopResult
    """
    run = start_run(
        params, controller, reference, model=model, friction=friction, control_rate=control_rate,
        reference_rate=reference_rate, record_rate=record_rate, sensors=sensors, x0=x0,
        substeps=substeps, integrator=integrator,
    )
    return ClosedLoopResult(**run.advance(duration, final_row=True))
