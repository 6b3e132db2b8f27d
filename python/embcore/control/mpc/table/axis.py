"""Table axes and layouts: the knots of each input, the four-axis grid and the map between
physical inputs (Fcl_r, Fcl, ω, Tm(k−1)) and table coordinates (``rust/control/mpc/table/axis.rs``).

:func:`thesis_layout` is the thesis grid (31 × 34 × 23 × 26 = 630,292 points, uniform). Its 1 kN
force axis cannot resolve small steps (docs/modelling/readings.md#explicit-mpc-grid), so :func:`error_layout` tabulates over the force
error ``Fcl − Fcl_r`` instead, on an axis dense near 0 (:meth:`Axis.dense_near_zero`), beside the
measured force (``"error_at_force"``; a ``"force_error"`` layout pairs it with the reference). The
law and the lookup always take the physical inputs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore.errors import InputError

__all__ = ["Axis", "HOLD_TORQUE_KNOTS", "LayoutKind", "TableLayout", "error_layout", "thesis_layout"]

FloatArray = NDArray[np.float64]
LayoutKind = Literal["thesis", "force_error", "error_at_force"]
_LAYOUT_KINDS: dict[str, LayoutKind] = {"thesis": "thesis", "force_error": "force_error", "error_at_force": "error_at_force"}


class Axis:
    """One table axis: strictly increasing, finite knots (at least two).

    Parameters
    ----------
    knots : array_like
        The knots, in the axis' unit (N, rad/s or N·m).
    """

    __slots__ = ("_rust",)

    def __init__(self, knots: ArrayLike) -> None:
        values = np.asarray(knots, dtype=np.float64).ravel()
        self._rust = _core.TableAxis([float(k) for k in values])

    @classmethod
    def _wrap(cls, rust: _core.TableAxis) -> Axis:
        axis = cls.__new__(cls)
        axis._rust = rust
        return axis

    @classmethod
    def uniform(cls, lo: float, hi: float, points: int) -> Axis:
        """``points`` equally spaced knots from ``lo`` to ``hi`` (both exact)."""
        return cls._wrap(_core.TableAxis.uniform(lo, hi, points))

    @classmethod
    def dense_near_zero(cls, lo: float, hi: float, points: int, spacing_at_zero: float) -> Axis:
        """Knots over [lo, hi] (lo < 0 < hi) including 0, spaced ``spacing_at_zero`` next to 0.

        The spacing grows smoothly outwards (x_j = L·sinh(s·j)/sinh(s·k) on each side); the
        intervals are split between the sides in proportion to ln(1 + extent/spacing_at_zero),
        so a symmetric range gives a symmetric axis. A side that is already finer when uniform is
        uniform.
        """
        return cls._wrap(_core.TableAxis.dense_near_zero(lo, hi, points, spacing_at_zero))

    @classmethod
    def graded(cls, lo: float, hi: float, points: int, spacing_at_lo: float) -> Axis:
        """Knots over [lo, hi] spaced ``spacing_at_lo`` at ``lo``, growing smoothly (sinh) towards
        ``hi``: one side of :meth:`dense_near_zero`, e.g. a clamp-force axis dense at small forces."""
        return cls._wrap(_core.TableAxis.graded(lo, hi, points, spacing_at_lo))

    @property
    def knots(self) -> FloatArray:
        """The knots (a copy)."""
        return self._rust.knots

    def spacing_range(self) -> tuple[float, float]:
        """(smallest, largest) knot spacing."""
        return self._rust.spacing_range()

    def __len__(self) -> int:
        return len(self._rust)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Axis) and np.array_equal(self.knots, other.knots)

    def __hash__(self) -> int:
        return hash(self.knots.tobytes())

    def __repr__(self) -> str:
        k = self.knots
        lo, hi = self.spacing_range()
        return f"Axis({len(k)} knots, [{k[0]:g}, {k[-1]:g}], spacing {lo:g}..{hi:g})"


class TableLayout:
    """Four axes and what the first two tabulate.

    Parameters
    ----------
    kind : {"thesis", "force_error", "error_at_force"}
        ``"thesis"``: (Fcl_r, Fcl, ω, Tm(k−1)); ``"force_error"``: (Fcl_r, Fcl − Fcl_r, ω, Tm(k−1));
        ``"error_at_force"``: (Fcl, Fcl − Fcl_r, ω, Tm(k−1)), where every grid point is a
        physical state (Fcl ≥ 0) however small the reference.
    axes : sequence of 4 Axis
        In that order; forces [N], speed [rad/s], torque [N·m].
    """

    __slots__ = ("_rust",)

    def __init__(self, kind: LayoutKind, axes: Sequence[Axis]) -> None:
        self._rust = _core.TableLayout(kind, [a._rust for a in axes])

    @classmethod
    def _wrap(cls, rust: _core.TableLayout) -> TableLayout:
        layout = cls.__new__(cls)
        layout._rust = rust
        return layout

    @property
    def kind(self) -> LayoutKind:
        return _LAYOUT_KINDS[self._rust.kind]

    @property
    def axes(self) -> tuple[Axis, Axis, Axis, Axis]:
        a, b, c, d = (Axis._wrap(x) for x in self._rust.axes)
        return a, b, c, d

    @property
    def axis_names(self) -> tuple[str, str, str, str]:
        """Names of the table coordinates (``reference_force``, ``clamp_force`` or ``force_error``, …)."""
        a, b, c, d = self._rust.axis_names
        return a, b, c, d

    @property
    def shape(self) -> tuple[int, int, int, int]:
        a, b, c, d = self._rust.shape
        return a, b, c, d

    @property
    def points(self) -> int:
        """Number of grid points."""
        return self._rust.points

    def grid_points(self, start: int = 0, count: int | None = None) -> FloatArray:
        """Physical inputs (Fcl_r, Fcl, ω, Tm(k−1)) of grid points ``start .. start + count``, (count, 4).

        Row-major order, last axis fastest. In the force-error layout Fcl = Fcl_r + e may lie
        outside the physical range (e.g. Fcl < 0); the law is evaluated there as given.
        """
        n = self.points - start if count is None else count
        return self._rust.grid_points(start, n)

    def coordinates(self, queries: ArrayLike) -> FloatArray:
        """Table coordinates of physical queries (m, 4)."""
        return self._rust.coordinates(_queries(queries))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TableLayout) and self.kind == other.kind and self.axes == other.axes

    def __hash__(self) -> int:
        return hash((self.kind, self.axes))

    def __repr__(self) -> str:
        shape = " × ".join(str(n) for n in self.shape)
        return f"TableLayout({self.kind!r}, {shape} = {self.points:,} points)"


def thesis_layout() -> TableLayout:
    """The thesis grid (Sec. 5.3): Fcl_r 0–30 kN (31), Fcl 0–33 kN (34), ω ±330 rad/s (23),
    Tm ±3 N·m (26): 630,292 points, uniform."""
    return TableLayout._wrap(_core.TableLayout.thesis())


#: Tm(k−1) knots of :func:`error_layout` [N·m]: dense over the band of torques that hold a force
#: (N·Fcl ± Ts: about −0.1 … 0.9 N·m for 0–30 kN), where the law bends.
HOLD_TORQUE_KNOTS = (-3.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 2.0, 3.0)


def error_layout(
    clamp_force: Axis | None = None,
    force_error: Axis | None = None,
    motor_speed: Axis | None = None,
    previous_torque: Axis | None = None,
) -> TableLayout:
    """The compact force-error layout ``"error_at_force"``: (Fcl, Fcl − Fcl_r, ω, Tm(k−1)).

    Against the thesis grid it resolves what the closed loop needs (docs/modelling/readings.md#explicit-mpc-grid): the force error
    near 0, where interpolation error becomes a steady offset (the brake self-locks), small
    forces, where the stiffness changes fastest, low speeds and the holding torques. Tabulating
    beside the measured force rather than the reference keeps every grid point a physical state
    (a ``"force_error"`` layout's corners Fcl_r + e < 0 at small references are not).

    Defaults (122,500 points: 239 KiB as i16, 479 KiB as f32):

    - ``clamp_force``: 0–33 kN, 14 knots, 500 N at 0 (:meth:`Axis.graded`);
    - ``force_error``: ±30 kN, 25 knots, 10 N next to 0 (:meth:`Axis.dense_near_zero`);
    - ``motor_speed``: ±330 rad/s, 25 knots, 10 rad/s next to 0;
    - ``previous_torque``: :data:`HOLD_TORQUE_KNOTS` (14, 0.1 N·m apart near 0).

    Any axis may be given instead.
    """
    return TableLayout(
        "error_at_force",
        [
            clamp_force if clamp_force is not None else Axis.graded(0.0, 33e3, 14, 500.0),
            force_error if force_error is not None else Axis.dense_near_zero(-30e3, 30e3, 25, 10.0),
            motor_speed if motor_speed is not None else Axis.dense_near_zero(-330.0, 330.0, 25, 10.0),
            previous_torque if previous_torque is not None else Axis(HOLD_TORQUE_KNOTS),
        ],
    )



def _queries(queries: ArrayLike) -> FloatArray:
    q = np.ascontiguousarray(queries, dtype=np.float64)
    if q.ndim == 1:
        q = q.reshape(1, -1)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InputError(f"input `queries` has shape {np.shape(queries)}; allowed (m, 4) or (4,)")
    return q
