"""The calliper's stiffness curve: clamp force as a function of motor angle.

:class:`Stiffness` is one of three kinds, all evaluated in the Rust core (force, slope,
curvature and the force→angle inverse) and usable by every model, controller and estimator
that takes :class:`~embcore.Params`:

- :meth:`Stiffness.cubic` — the thesis' ``Fcl = k1·θ³ + k2·θ²`` (3.8), the default;
- :meth:`Stiffness.polynomial` — ``Fcl = Σ c_i·θ^i``, i = 1..d (d ≤ 8);
- :meth:`Stiffness.table` — a force–angle curve measured on a press: the monotone
  piecewise-cubic interpolant of ``scipy.interpolate.PchipInterpolator`` through the points
  (at most 64), linear beyond the last point with the end slope, 0 below the first point,
  which is contact (0 rad, 0 N).

The motor angle is 0 at contact and the force 0 in the air gap θ ≤ 0 for every kind.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from embcore import _core
from embcore._arrays import restore, vectorised
from embcore.errors import ParameterError

__all__ = ["Stiffness", "MAX_TABLE_POINTS", "MAX_POLYNOMIAL_DEGREE"]

MAX_TABLE_POINTS = 64
MAX_POLYNOMIAL_DEGREE = 8

StiffnessKind = Literal["cubic", "polynomial", "table"]


def _floats(name: str, values: ArrayLike) -> tuple[float, ...]:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1:
        raise ParameterError(f"stiffness `{name}` must be a 1-D sequence of numbers, got shape {array.shape}")
    return tuple(float(v) for v in array)


@dataclass(frozen=True)
class Stiffness:
    """A clamp-force curve Fcl(θ); build it with :meth:`cubic`, :meth:`polynomial` or :meth:`table`.

    Attributes
    ----------
    kind : {"cubic", "polynomial", "table"}
    coefficients : tuple of float
        ``(k1, k2)`` [N/rad³, N/rad²] for the cubic; ``(c_1, …, c_d)`` [N/rad^i] for the
        polynomial; empty for a table.
    motor_angle, clamp_force : tuple of float
        The table's points [rad], [N]; empty for the other kinds.
    """

    kind: StiffnessKind
    coefficients: tuple[float, ...] = ()
    motor_angle: tuple[float, ...] = ()
    clamp_force: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("cubic", "polynomial", "table"):
            raise ParameterError(f"stiffness kind {self.kind!r} is unknown; allowed 'cubic', 'polynomial' or 'table'")
        peak = _core.check_stiffness(self)
        object.__setattr__(self, "_peak", peak)

    @classmethod
    def cubic(cls, k1: float, k2: float) -> Stiffness:
        """``Fcl = k1·θ³ + k2·θ²`` (3.8) [N/rad³, N/rad²]."""
        return cls("cubic", coefficients=_floats("coefficients", [k1, k2]))

    @classmethod
    def polynomial(cls, coefficients: ArrayLike) -> Stiffness:
        """``Fcl = Σ c_i·θ^i`` for θ ≥ 0, ``coefficients = [c_1, …, c_d]`` (no constant term), d ≤ 8.

        Raises
        ------
        ParameterError
            For a non-finite coefficient, a zero leading one, or a curve that does not rise from 0.
        """
        return cls("polynomial", coefficients=_floats("coefficients", coefficients))

    @classmethod
    def table(cls, motor_angle: ArrayLike, clamp_force: ArrayLike) -> Stiffness:
        """The monotone cubic (PCHIP) interpolant through measured points [rad], [N].

        The first point is contact, (0 rad, 0 N); angles and forces strictly increasing;
        2 to 64 points. Beyond the last point the curve continues linearly with its end slope.

        Raises
        ------
        ParameterError
            Naming the offending point.
        """
        return cls("table", motor_angle=_floats("motor_angle", motor_angle), clamp_force=_floats("clamp_force", clamp_force))

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Stiffness:
        """A :meth:`table` from a CSV file with the columns ``motor_angle`` [rad] and ``clamp_force`` [N]."""
        path = Path(path)
        try:
            with path.open(newline="") as f:
                rows = list(csv.DictReader(f))
        except OSError as error:
            raise ParameterError(f"stiffness table file `{path}`: {error.strerror or error}") from None
        missing = {"motor_angle", "clamp_force"} - set(rows[0] if rows else {})
        if missing:
            raise ParameterError(f"stiffness table file `{path}`: needs the columns motor_angle and clamp_force (missing {', '.join(sorted(missing))})")
        try:
            angle = [float(r["motor_angle"]) for r in rows]
            force = [float(r["clamp_force"]) for r in rows]
        except ValueError as error:
            raise ParameterError(f"stiffness table file `{path}`: {error}") from None
        return cls.table(angle, force)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Stiffness:
        """The inverse of :meth:`to_dict`."""
        kind = data.get("kind")
        if kind == "cubic":
            return cls.cubic(*data["coefficients"])
        if kind == "polynomial":
            return cls.polynomial(data["coefficients"])
        if kind == "table":
            return cls.table(data["motor_angle"], data["clamp_force"])
        raise ParameterError(f"stiffness kind {kind!r} is unknown; allowed 'cubic', 'polynomial' or 'table'")

    def to_dict(self) -> dict[str, Any]:
        """``kind`` and its values, as lists (JSON- and TOML-ready)."""
        if self.kind == "table":
            return {"kind": "table", "motor_angle": list(self.motor_angle), "clamp_force": list(self.clamp_force)}
        return {"kind": self.kind, "coefficients": list(self.coefficients)}

    @property
    def peak_angle(self) -> float:
        """Where the curve stops rising [rad]; ``inf`` if it rises for ever."""
        return float(self._peak[0])  # type: ignore[attr-defined]

    @property
    def peak_force(self) -> float:
        """The force at :attr:`peak_angle` [N]; ``inf`` if the curve rises for ever."""
        return float(self._peak[1])  # type: ignore[attr-defined]

    def force(self, motor_angle: ArrayLike) -> Any:
        """Fcl(θ) [N]; 0 in the air gap θ ≤ 0. Vectorised."""
        return self._curve(motor_angle, 0)

    def slope(self, motor_angle: ArrayLike) -> Any:
        """dFcl/dθ [N/rad]. Vectorised."""
        return self._curve(motor_angle, 1)

    def curvature(self, motor_angle: ArrayLike) -> Any:
        """d²Fcl/dθ² [N/rad²] (one-sided at a table's points). Vectorised."""
        return self._curve(motor_angle, 2)

    def angle(self, clamp_force: ArrayLike) -> Any:
        """The inverse θ(F) [rad] for forces on the rising branch [0, :attr:`peak_force`]. Vectorised.

        Raises
        ------
        OutOfRangeError
            For a negative force or one above the peak.
        """
        flat, shape = vectorised("clamp_force", clamp_force)
        return restore(_core.stiffness_inverse(self, flat), shape)

    def _curve(self, motor_angle: ArrayLike, order: Literal[0, 1, 2]) -> Any:
        flat, shape = vectorised("motor_angle", motor_angle)
        return restore(_core.stiffness_curve(self, flat, order), shape)

    def describe(self) -> str:
        """One line for reports and logs."""
        if self.kind == "cubic":
            return f"cubic k1 = {self.coefficients[0]:g} N/rad³, k2 = {self.coefficients[1]:g} N/rad²"
        if self.kind == "polynomial":
            return "polynomial " + " + ".join(f"{c:g}·θ^{i + 1}" for i, c in enumerate(self.coefficients))
        end = self.motor_angle[-1], self.clamp_force[-1]
        return f"table of {len(self.motor_angle)} points up to {end[0]:g} rad, {end[1]:g} N"

