"""Explicit model predictive control (Sec. 5.3): the lookup table of law (5.43).

``ΔTm = table(Fcl_r, Fcl, ω, Tm(k−1))``: the MPC's first move tabulated over the reference force,
the measured force, the motor speed and the previous torque command, looked up by bisection on
each axis with 4-D multilinear interpolation (or the nearest knot), clamped at the grid's
edges. The controller applies ``Tm(k) = clip(Tm(k−1) + ΔTm, ±Tm_max)``.

Layouts
    :func:`thesis_layout` is the thesis grid (31 × 34 × 23 × 26 = 630,292 points, uniform).
    Its 1 kN force axis cannot resolve small steps (SPEC §6), so :func:`error_layout`
    tabulates over the force error ``Fcl − Fcl_r`` instead, on an axis dense near 0
    (:meth:`Axis.dense_near_zero`), beside the measured force (``"error_at_force"``; a
    ``"force_error"`` layout pairs it with the reference). The law and the lookup always take
    the physical inputs.

Storage
    ``"f64"``, ``"f32"`` or ``"i16"`` (fixed point: value = q·scale, scale = max|ΔTm|/32767,
    error ≤ scale/2). Thesis grid: 5.04 MB / 2.52 MB / 1.26 MB.

Files
    A versioned binary format with magic bytes, a header (layout, axes, storage, MPC settings,
    parameter hash, creation info) with its own CRC-32, the values and a CRC-32 over the whole
    file (layout in ``rust/mpc/table.rs``). Damaged files raise :class:`~embcore.errors.TableFileError`
    naming the problem; a table built for other parameters raises
    :class:`~embcore.errors.TableMismatchError`.

Deployment
    :meth:`Table.export_c` writes the table and its lookup as self-contained C99 (``NAME.h``,
    ``NAME.c``) that reproduces the Rust lookup bit for bit.
"""

from __future__ import annotations

import collections
import concurrent.futures
import datetime as _dt
import hashlib
import itertools
import json
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore.errors import InputError
from embcore.params import Params

from .controllers import ClampForceController

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "Axis",
    "ExplicitMpc",
    "HOLD_TORQUE_KNOTS",
    "Law",
    "ProportionalLaw",
    "RustLaw",
    "Table",
    "TableLayout",
    "build_table",
    "error_layout",
    "parameter_hash",
    "thesis_layout",
]

FloatArray = NDArray[np.float64]
LayoutKind = Literal["thesis", "force_error", "error_at_force"]
_LAYOUT_KINDS: dict[str, LayoutKind] = {"thesis": "thesis", "force_error": "force_error", "error_at_force": "error_at_force"}
Storage = Literal["f64", "f32", "i16"]
_STORAGES: dict[str, Storage] = {"f64": "f64", "f32": "f32", "i16": "i16"}
Mode = Literal["linear", "nearest"]
#: A batched law: physical inputs (m, 4) = (Fcl_r [N], Fcl [N], ω [rad/s], Tm(k−1) [N·m]) → ΔTm (m,) [N·m].
Law = Callable[[FloatArray], ArrayLike]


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

    Against the thesis grid it resolves what the closed loop needs (SPEC §6): the force error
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


def parameter_hash(params: Params | None = None, settings: Mapping[str, float | str] | None = None) -> int:
    """A stable 64-bit hash of model parameters and MPC settings, for :attr:`Table.parameter_hash`.

    BLAKE2b of a canonical JSON of the fields (floats by their exact hex form, keys sorted):
    the same parameters and settings give the same hash on every machine and run. The amplifier's
    current limit enters only when set (``i_max`` not None), so tables hashed before it existed
    keep their hash.
    """

    def canonical(value: float | str) -> str:
        return value if isinstance(value, str) else float(value).hex()

    record: dict[str, object] = {}
    if params is not None:
        fields = {k: v for k, v in params.to_dict().items() if k != "i_max" or params.i_max is not None}
        record["params"] = {k: canonical(v) for k, v in sorted(fields.items())}
    if settings is not None:
        record["settings"] = {k: canonical(v) for k, v in sorted(settings.items())}
    digest = hashlib.blake2b(json.dumps(record, sort_keys=True).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little")


def _queries(queries: ArrayLike) -> FloatArray:
    q = np.ascontiguousarray(queries, dtype=np.float64)
    if q.ndim == 1:
        q = q.reshape(1, -1)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InputError(f"input `queries` has shape {np.shape(queries)}; allowed (m, 4) or (4,)")
    return q


class Table:
    """An explicit-MPC table: ΔTm [N·m] over a :class:`TableLayout`, with metadata.

    Build with :func:`build_table` (or :meth:`build`), :meth:`from_values` or :meth:`load`.
    """

    __slots__ = ("_rust",)

    def __init__(self, rust: _core.MpcTable) -> None:
        self._rust = rust

    # ---- construction ----

    @classmethod
    def build(
        cls,
        layout: TableLayout,
        law: Law | RustLaw,
        *,
        storage: Storage = "f64",
        parameter_hash: int = 0,
        settings: Mapping[str, float | str] | None = None,
        chunk: int = 4096,
        workers: int | None = None,
        progress: bool | None = None,
    ) -> Table:
        """See :func:`build_table`."""
        return build_table(
            layout, law, storage=storage, parameter_hash=parameter_hash, settings=settings,
            chunk=chunk, workers=workers, progress=progress,
        )

    @classmethod
    def from_values(
        cls,
        layout: TableLayout,
        values: ArrayLike,
        *,
        storage: Storage = "f64",
        parameter_hash: int = 0,
        settings: Mapping[str, float | str] | None = None,
        creator: str | None = None,
    ) -> Table:
        """A table from values of shape ``layout.shape`` (or flat, row-major), all finite.

        Parameters
        ----------
        layout : TableLayout
        values : array_like
            ΔTm [N·m] at every grid point.
        storage : {"f64", "f32", "i16"}
        parameter_hash : int
            The caller's 64-bit hash of what the law was built for (see :func:`parameter_hash`).
        settings : mapping of str to float or str, optional
            MPC settings to keep in the header (weights, horizons, ts, force scale, …).
        creator : str, optional
            Defaults to ``"embcore <version>"``.
        """
        flat = np.ascontiguousarray(values, dtype=np.float64).ravel()
        return cls(
            _core.MpcTable.from_values(
                layout._rust, flat, storage, _hash(parameter_hash), dict(settings or {}), creator
            )
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str], expected_hash: int | None = None) -> Table:
        """Read a table file.

        Parameters
        ----------
        path : path-like
        expected_hash : int, optional
            The parameter hash the caller needs; a table built for another raises
            :class:`~embcore.errors.TableMismatchError`.

        Raises
        ------
        TableFileError
            If the file is missing, not a table file, of an unknown format version, truncated or
            corrupt (checksum mismatch); the message names the problem.
        TableMismatchError
            If ``expected_hash`` differs from the table's parameter hash.
        """
        return cls(_core.MpcTable.load(os.fspath(path), None if expected_hash is None else _hash(expected_hash)))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the table file (atomically: via a temporary file renamed into place)."""
        self._rust.save(os.fspath(path))
        return Path(path)

    def to_bytes(self) -> bytes:
        """The file's bytes."""
        return self._rust.to_bytes()

    def with_storage(self, storage: Storage) -> Table:
        """The same table stored as ``storage`` (f64 → f32 → i16 lose precision)."""
        return Table(self._rust.with_storage(storage))

    # ---- lookup ----

    def lookup(self, queries: ArrayLike, mode: Mode = "linear") -> FloatArray:
        """ΔTm [N·m] at physical queries.

        Parameters
        ----------
        queries : array_like, (m, 4) or (4,)
            Rows (Fcl_r [N], Fcl [N], ω [rad/s], Tm(k−1) [N·m]); clamped to the grid's edges.
        mode : {"linear", "nearest"}
            4-D multilinear interpolation or the nearest knot on every axis.

        Returns
        -------
        ndarray, (m,)
        """
        return self._rust.lookup(_queries(queries), mode)

    def lookup_coordinates(self, coordinates: ArrayLike, mode: Mode = "linear") -> FloatArray:
        """ΔTm at table coordinates (m, 4): the force error on axis 1 in the force-error layout."""
        return self._rust.lookup_coordinates(_queries(coordinates), mode)

    def time_lookup(self, queries: ArrayLike, mode: Mode = "linear", *, batched: bool = False, repeats: int = 10) -> float:
        """Mean Rust lookup cost [ns/query] over ``repeats`` passes through ``queries``."""
        return self._rust.time_lookup(_queries(queries), mode, batched, repeats)

    # ---- contents ----

    @property
    def layout(self) -> TableLayout:
        return TableLayout._wrap(self._rust.layout)

    @property
    def values(self) -> FloatArray:
        """ΔTm [N·m] as float64, shape ``layout.shape`` (a copy, decoded from the storage)."""
        return self._rust.values().reshape(self.layout.shape)

    @property
    def storage(self) -> Storage:
        return _STORAGES[self._rust.storage]

    @property
    def value_scale(self) -> float:
        """Scale of i16 storage (value = q·scale); 1 for float storage."""
        return self._rust.value_scale

    @property
    def nbytes(self) -> int:
        """Bytes of the stored values (the table's memory; the knots add :attr:`axes_nbytes`)."""
        return self._rust.nbytes

    @property
    def axes_nbytes(self) -> int:
        """Bytes of the knots (f64)."""
        return self._rust.axes_nbytes

    @property
    def parameter_hash(self) -> int:
        return self._rust.parameter_hash

    @property
    def settings(self) -> dict[str, float | str]:
        """The MPC settings stored with the table."""
        return self._rust.settings

    @property
    def created(self) -> _dt.datetime:
        """Creation time (UTC)."""
        return _dt.datetime.fromtimestamp(self._rust.created_unix_s, tz=_dt.timezone.utc)

    @property
    def creator(self) -> str:
        return self._rust.creator

    @property
    def format_version(self) -> int:
        return self._rust.format_version

    def header(self) -> dict[str, object]:
        """The header's fields by name (axes as knot arrays)."""
        layout = self.layout
        out: dict[str, object] = {
            "format_version": self.format_version,
            "layout": layout.kind,
            "shape": layout.shape,
            "points": layout.points,
            "storage": self.storage,
            "value_scale": self.value_scale,
            "nbytes": self.nbytes,
            "parameter_hash": self.parameter_hash,
            "created": self.created,
            "creator": self.creator,
        }
        for name, axis in zip(layout.axis_names, layout.axes):
            out[f"axis.{name}"] = axis.knots
        for key, value in self.settings.items():
            out[f"settings.{key}"] = value
        return out

    def to_polars(self) -> pl.DataFrame:
        """The header as a polars DataFrame with columns ``key`` and ``value`` (strings); axes
        appear as their knot count, range and smallest/largest spacing."""
        import polars as pl

        rows: list[tuple[str, str]] = []
        for key, value in self.header().items():
            if isinstance(value, np.ndarray):
                lo, hi = float(np.diff(value).min()), float(np.diff(value).max())
                rows.append((key, f"{value.size} knots in [{value[0]:g}, {value[-1]:g}], spacing {lo:g}..{hi:g}"))
            elif key == "parameter_hash" and isinstance(value, int):
                rows.append((key, f"{value:#018x}"))
            elif isinstance(value, _dt.datetime):
                rows.append((key, value.isoformat()))
            else:
                rows.append((key, str(value)))
        return pl.DataFrame({"key": [k for k, _ in rows], "value": [v for _, v in rows]})

    # ---- deployment ----

    def export_c(
        self,
        directory: str | os.PathLike[str],
        name: str = "embcore_mpc_table",
        *,
        torque_limit: float = 3.0,
        mode: Mode = "linear",
    ) -> tuple[Path, Path]:
        """Write the table and its lookup as self-contained C99: ``NAME.h`` and ``NAME.c``.

        The source holds the knots (``double``) and values in the table's storage (``double``,
        ``float`` or ``int16_t`` fixed point) as static const arrays, with the same bisection,
        clamping and interpolation as the Rust lookup (bit-identical when compiled with
        ``-ffp-contract=off``), and a controller step ``NAME_step`` that applies ``mode`` and
        clamps |Tm| ≤ ``torque_limit``. No allocation and no libm.

        Returns
        -------
        (Path, Path)
            The header and the source.
        """
        h, c = self._rust.export_c(os.fspath(directory), name, torque_limit, mode)
        return Path(h), Path(c)

    def __repr__(self) -> str:
        return f"Table({self.layout!r}, {self.storage}, {self.nbytes / 1024:,.1f} KiB, hash {self.parameter_hash:#018x})"


def _hash(value: int) -> int:
    if not (isinstance(value, (int, np.integer)) and 0 <= int(value) < 2**64):
        raise InputError(f"input `parameter_hash` = {value!r} is invalid: must be an integer in [0, 2**64)")
    return int(value)


def _chunks(total: int, chunk: int) -> Iterator[tuple[int, int]]:
    for start in range(0, total, chunk):
        yield start, min(chunk, total - start)


@runtime_checkable
class RustLaw(Protocol):
    """A law evaluated in Rust: :func:`build_table` hands it the whole build (parallel, GIL
    released, Ctrl-C checked) instead of calling it chunk by chunk from Python.

    ``build_rust`` must build the table on ``threads`` cores (0: all) and call
    ``progress(done, total)`` as it goes (the Rust side: ``rust/python/mpc_table.rs``,
    ``build_rust_law``). :class:`ProportionalLaw` is one; the NMPC's batched solver is another.
    """

    def build_rust(
        self,
        layout: _core.TableLayout,
        *,
        chunk: int,
        threads: int,
        parameter_hash: int,
        settings: dict[str, float | str],
        progress: Callable[[int, int], object] | None,
    ) -> _core.MpcTable: ...


@dataclass(frozen=True)
class ProportionalLaw:
    """A simple analytic ΔTm law for tests and benchmarks (not a thesis controller): a
    rate-limited PD torque law with load feed-forward,
    Tm* = clip(kF·(Fcl_r − Fcl) + kL·Fcl − kω·ω, ±Tm_max), ΔTm = clip(Tm* − Tm(k−1), ±ΔTm_max).

    Callable on (m, 4) arrays (numpy) and a :class:`RustLaw` (``build_table`` evaluates it in
    Rust, ``rust/mpc/analytic.rs``).

    Attributes
    ----------
    force_gain : float
        kF [N·m/N].
    load_gain : float
        kL [N·m/N] (the gear ratio N gives the load torque N·Fcl).
    speed_gain : float
        kω [N·m·s/rad].
    max_step : float
        ΔTm_max [N·m].
    torque_limit : float
        Tm_max [N·m].
    """

    force_gain: float = 5e-4
    load_gain: float = 2.63e-5
    speed_gain: float = 0.015
    max_step: float = 3.0
    torque_limit: float = 3.0

    def __call__(self, inputs: FloatArray) -> FloatArray:
        q = np.asarray(inputs, dtype=np.float64)
        target = np.clip(
            self.force_gain * (q[:, 0] - q[:, 1]) + self.load_gain * q[:, 1] - self.speed_gain * q[:, 2],
            -self.torque_limit, self.torque_limit,
        )
        return np.asarray(np.clip(target - q[:, 3], -self.max_step, self.max_step), dtype=np.float64)

    def build_rust(
        self,
        layout: _core.TableLayout,
        *,
        chunk: int,
        threads: int,
        parameter_hash: int,
        settings: dict[str, float | str],
        progress: Callable[[int, int], object] | None,
    ) -> _core.MpcTable:
        return _core.MpcTable.build_proportional(
            layout, self.force_gain, self.load_gain, self.speed_gain, self.max_step, self.torque_limit,
            chunk=chunk, threads=threads, parameter_hash=parameter_hash, settings=settings, progress=progress,
        )


def build_table(
    layout: TableLayout,
    law: Law | RustLaw,
    *,
    storage: Storage = "f64",
    parameter_hash: int = 0,
    settings: Mapping[str, float | str] | None = None,
    chunk: int = 4096,
    workers: int | None = None,
    progress: bool | None = None,
    description: str = "MPC table",
) -> Table:
    """Evaluate a batched ΔTm law at every grid point of ``layout`` and tabulate it.

    Parameters
    ----------
    layout : TableLayout
    law : callable or RustLaw
        ``law(inputs) -> dTm``: ``inputs`` (m, 4) float64 rows (Fcl_r [N], Fcl [N], ω [rad/s],
        Tm(k−1) [N·m]), the result (m,) ΔTm [N·m], finite. It must be a pure function of its
        input (it may be called from several threads at once); a law that releases the GIL
        while it works runs on ``workers`` cores in parallel (small numpy laws hold it too often
        to gain). A :class:`RustLaw` builds the whole table in Rust on ``workers`` cores.
    storage : {"f64", "f32", "i16"}
    parameter_hash : int
        Stored in the header; :meth:`Table.load` checks it against ``expected_hash``.
    settings : mapping, optional
        MPC settings kept in the header (weights, horizons, ts, force scale, …).
    chunk : int
        Grid points per law call.
    workers : int, optional
        Threads calling the law (default: the CPU count; 1 evaluates on the calling thread).
    progress : bool, optional
        A tqdm progress bar (default: when stderr is a terminal).
    description : str
        The progress bar's label.

    Returns
    -------
    Table
        Values independent of ``chunk`` and ``workers`` (each chunk lands at its own offset).

    Raises
    ------
    InputError
        If the law returns the wrong shape or a non-finite value (the grid point is named).
    KeyboardInterrupt
        On Ctrl-C: pending chunks are cancelled, running ones finish, no table is returned.
    """
    from tqdm import tqdm  # type: ignore[import-untyped]

    if chunk < 1:
        raise InputError(f"input `chunk` = {chunk} is invalid: must be ≥ 1")
    workers = os.cpu_count() or 1 if workers is None else workers
    if workers < 1:
        raise InputError(f"input `workers` = {workers} is invalid: must be ≥ 1")
    total = layout.points
    bar_options = dict(desc=description, unit="pt", unit_scale=True, disable=None if progress is None else not progress, leave=False)
    if isinstance(law, RustLaw):
        with tqdm(total=total, **bar_options) as bar:

            def advance(done: int, _total: int) -> None:
                bar.update(done - bar.n)

            rust = law.build_rust(
                layout._rust, chunk=chunk, threads=workers, parameter_hash=_hash(parameter_hash),
                settings=dict(settings or {}), progress=advance,
            )
        table = Table(rust)
        return table if storage == "f64" else table.with_storage(storage)
    python_law: Law = law
    values = np.empty(total, dtype=np.float64)

    def evaluate(start: int, count: int) -> tuple[int, FloatArray]:
        inputs = layout.grid_points(start, count)
        out = np.asarray(python_law(inputs), dtype=np.float64)
        if out.shape != (count,):
            raise InputError(f"the law returned shape {out.shape} for {count} points; expected ({count},)")
        bad = np.flatnonzero(~np.isfinite(out))
        if bad.size:
            raise InputError(f"the law returned {out[bad[0]]} at grid point {start + int(bad[0])} (inputs {inputs[bad[0]].tolist()}); values must be finite")
        return start, out

    with tqdm(total=total, **bar_options) as bar:
        if workers == 1:
            for start, count in _chunks(total, chunk):
                _, out = evaluate(start, count)
                values[start : start + count] = out
                bar.update(count)
        else:
            pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="embcore-table")
            pending: collections.deque[concurrent.futures.Future[tuple[int, FloatArray]]] = collections.deque()
            try:
                jobs = _chunks(total, chunk)
                # Keep 2 chunks per worker in flight; collect in grid order, so the first error
                # reported is the first bad chunk's and the bar advances monotonically.
                for start, count in itertools.islice(jobs, 2 * workers):
                    pending.append(pool.submit(evaluate, start, count))
                while pending:
                    start, out = pending.popleft().result()
                    values[start : start + out.size] = out
                    bar.update(out.size)
                    nxt = next(jobs, None)
                    if nxt is not None:
                        pending.append(pool.submit(evaluate, *nxt))
            except BaseException:
                for future in pending:
                    future.cancel()
                raise
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
    return Table.from_values(layout, values, storage=storage, parameter_hash=parameter_hash, settings=settings)


class ExplicitMpc(ClampForceController):
    """The explicit MPC (5.43): Tm(k) = clip(Tm(k−1) + table(Fcl_r, Fcl, ω, Tm(k−1)), ±Tm_max).

    Fcl and ω are the measured clamp force and motor speed, Fcl_r the reference, Tm(k−1) the
    previous command (0 after :meth:`reset`). Run it at the rate the table was built for
    (the thesis: ts = 4 ms, ``simulate_closed_loop(..., control_rate=250)``).

    Parameters
    ----------
    table : Table or path-like
        The table, or a table file to :meth:`Table.load`.
    torque_limit : float, optional
        Tm_max [N·m]; default ``params.Tm_max`` if ``params`` is given, else 3 N·m.
    params : Params, optional
        Supplies the default torque limit.
    mode : {"linear", "nearest"}
        Multilinear interpolation or the nearest knot.
    expected_hash : int, optional
        With a path: the parameter hash the file must carry.
    """

    def __init__(
        self,
        table: Table | str | os.PathLike[str],
        *,
        torque_limit: float | None = None,
        params: Params | None = None,
        mode: Mode = "linear",
        expected_hash: int | None = None,
    ) -> None:
        self.table = table if isinstance(table, Table) else Table.load(table, expected_hash=expected_hash)
        if torque_limit is None:
            torque_limit = params.Tm_max if params is not None else 3.0
        self.torque_limit = float(torque_limit)
        self.mode: Mode = mode
        self._controller = _core.explicit_mpc_controller(self.table._rust, self.torque_limit, mode)
