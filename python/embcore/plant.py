"""Open-loop simulation of the three EMB models and a plant stepper for your own loop.

Models (docs/modelling/plant.md#the-three-models):

``"full"``
    Σemb,sim (3.6) with the discrete 5 kHz PI current loop (3.13)–(3.14), ±vq_max saturation
    and Karnopp (default) or smooth friction, integrated by the L-stable SDIRK3 scheme with
    event-located stick–slip switching.
``"reduced"``
    The control-oriented model Σemb (3.22)–(3.23), Tm = Tm_ref, smooth friction: RK4 outside
    the friction's stiff layer at ω = 0, error-controlled SDIRK3 in it.
``"discrete"``
    Σemb,d (3.24)–(3.25): one forward-Euler (or RK4) step of ``dt`` per torque sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_vector
from embcore.params import Params

if TYPE_CHECKING:
    import polars as pl

__all__ = ["Model", "Friction", "Method", "OpenLoopResult", "Plant", "simulate_open_loop"]

Model = Literal["full", "reduced", "discrete"]
Friction = Literal["karnopp", "smooth"]
Method = Literal["euler", "rk4"]
Integrator = Literal["auto", "sdirk3", "rk4"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class OpenLoopResult:
    """An open-loop trajectory: n + 1 rows at t = 0, dt, …, n·dt.

    Row k holds the state at ``time[k]`` and the command computed there:
    ``torque_reference[k]`` is held over ``[t_k, t_k+1)`` (the last row repeats the last
    sample) and ``voltage[k]`` is the current-loop output for it. ``current`` and ``voltage``
    exist for the full model only.

    Attributes
    ----------
    time : ndarray
        [s].
    motor_angle, motor_speed : ndarray
        θ [rad], ω [rad/s].
    clamp_force : ndarray
        Fcl(θ) [N].
    motor_torque : ndarray
        Produced torque [N·m]: Kt·iq (full model) or the limited reference (reduced models).
    torque_reference : ndarray
        Commanded torque [N·m].
    current, voltage : ndarray or None
        iq [A], vq [V] (full model).
    bristle : ndarray or None
        z [rad], the LuGre bristle deflection (LuGre friction only).
    model : str
        Which model produced it.
    """

    time: FloatArray
    motor_angle: FloatArray
    motor_speed: FloatArray
    clamp_force: FloatArray
    motor_torque: FloatArray
    torque_reference: FloatArray
    current: FloatArray | None
    voltage: FloatArray | None
    model: str
    bristle: FloatArray | None = None

    def columns(self) -> dict[str, FloatArray]:
        """The named columns present for this model."""
        names = ["time", "motor_angle", "motor_speed", "clamp_force", "motor_torque", "torque_reference"]
        out = {name: getattr(self, name) for name in names}
        if self.current is not None and self.voltage is not None:
            out["current"] = self.current
            out["voltage"] = self.voltage
        if self.bristle is not None:
            out["bristle"] = self.bristle
        return out

    def to_polars(self) -> pl.DataFrame:
        """The trajectory as a polars DataFrame, one column per signal (SI units)."""
        import polars as pl

        return pl.DataFrame(self.columns())

    def __len__(self) -> int:
        return int(self.time.shape[0])


def simulate_open_loop(
    params: Params,
    torque: ArrayLike,
    dt: float,
    model: Model = "full",
    x0: ArrayLike | None = None,
    *,
    friction: Friction = "karnopp",
    method: Method = "euler",
    substeps: int = 1,
    integrator: Integrator = "auto",
    max_step: float | None = None,
) -> OpenLoopResult:
    """Drive an EMB model with a motor-torque-reference sequence.

    Parameters
    ----------
    params : Params
        Plant parameters (e.g. ``Params.optimised()``).
    torque : array_like, shape (n,)
        Motor-torque reference [N·m], sample k held for ``dt``; limited to ±Tm_max.
    dt : float
        Sample time [s]. For ``model="full"`` a positive integer multiple of the current-loop
        period (200 µs).
    model : {"full", "reduced", "discrete"}
    x0 : array_like, optional
        Initial ``[θ, ω]`` (any model) or ``[θ, ω, iq, e0]`` (full model); default at rest at
        contact, ``[0, 0]``.
    friction : {"karnopp", "smooth"}
        Friction of the full model.
    method : {"euler", "rk4"}
        Discretisation of the discrete model.
    substeps : int
        Steps per current-loop period (full and reduced models).
    integrator : {"auto", "sdirk3", "rk4"}
        ``"auto"``: explicit RK4 where the model is not stiff, the L-stable SDIRK3 elsewhere.
        Full model: Karnopp slip phases by RK4 where h·‖J‖∞ ≤ 1 (h·‖J‖ ≈ 0.3 at 200 µs), smooth
        friction by SDIRK3. Control-oriented model: RK4 outside the smooth friction's stiff
        layer about ω = 0 (|eps·ω| below an edge of ≈ 8–10), each entry into it located, and
        error-controlled SDIRK3 steps in it (10⁻¹⁰ rad, 10⁻⁸ rad/s per step), which resolve a
        passage through ω = 0 and grow long where the motor rests. ``"sdirk3"`` uses SDIRK3
        throughout (fixed steps). ``"rk4"`` uses classical RK4 throughout (fixed steps, as a
        real-time target would): the cheapest where a loose accuracy will do, but the smooth
        friction's layer at ω = 0 is stiff, so through reversals and rests its error does not
        fall steadily with the step (the tanh keeps it bounded); one step per sample of the
        control-oriented model is the discrete model with ``method="rk4"``. LuGre friction is
        always stepped by SDIRK3.
    max_step : float, optional
        Control-oriented model only: the longest step [s] (default the current-loop period over
        ``substeps``); 1e-9 to 1 s.

    Returns
    -------
    OpenLoopResult

    Raises
    ------
    InputError
        Non-finite or mis-shaped ``torque``/``x0``, a bad ``dt`` or an unknown option.
    IntegrationError
        If the integrator cannot advance.
    """
    samples = as_vector("torque", torque)
    initial = None if x0 is None else as_vector("x0", x0).tolist()
    columns = _core.simulate_open_loop(
        params, samples, float(dt), model=model, x0=initial, friction=friction, method=method, substeps=int(substeps),
        integrator=integrator, max_step=None if max_step is None else float(max_step),
    )
    return OpenLoopResult(
        time=columns["time"],
        motor_angle=columns["motor_angle"],
        motor_speed=columns["motor_speed"],
        clamp_force=columns["clamp_force"],
        motor_torque=columns["motor_torque"],
        torque_reference=columns["torque_reference"],
        current=columns.get("current"),
        voltage=columns.get("voltage"),
        model=model,
        bristle=columns.get("bristle"),
    )


class Plant:
    """An EMB model advanced step by step, for a control loop written elsewhere.

    The same Rust code as :func:`simulate_open_loop`; see it for the arguments.

    Examples
    --------
    >>> plant = Plant(Params.optimised(), "full")
    >>> plant.advance(1.0, 1e-3)  # hold 1 N·m for 1 ms
    >>> plant.sample()["clamp_force"] >= 0.0
    True
    """

    def __init__(
        self,
        params: Params,
        model: Model = "full",
        x0: ArrayLike | None = None,
        *,
        friction: Friction = "karnopp",
        method: Method = "euler",
        substeps: int = 1,
        integrator: Integrator = "auto",
        max_step: float | None = None,
    ) -> None:
        initial = None if x0 is None else as_vector("x0", x0).tolist()
        self._plant = _core.Plant(
            params, model, x0=initial, friction=friction, method=method, substeps=int(substeps), integrator=integrator,
            max_step=None if max_step is None else float(max_step),
        )
        self.params = params
        self.model = model

    def advance(self, torque_reference: float, dt: float) -> None:
        """Hold ``torque_reference`` [N·m] for ``dt`` [s]."""
        self._plant.advance(float(torque_reference), float(dt))

    def sample(self, torque_reference: float = 0.0) -> dict[str, float]:
        """The outputs now (``time``, ``motor_angle``, ``motor_speed``, ``clamp_force``,
        ``motor_torque``; ``current`` and the loop's ``voltage`` for ``torque_reference`` in
        the full model; the LuGre ``bristle`` deflection z [rad] with LuGre friction)."""
        return self._plant.sample(float(torque_reference))

    def reset(self) -> None:
        """Return to the initial state and t = 0."""
        self._plant.reset()

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._plant.time

    @property
    def is_stuck(self) -> bool:
        """Whether Karnopp friction holds the motor (full model)."""
        return self._plant.is_stuck
