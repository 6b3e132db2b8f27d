"""The explicit-MPC table (Sec. 5.3): law (5.43) tabulated, its files and its lookup
(``rust/control/mpc/table/``).

``ΔTm = table(Fcl_r, Fcl, ω, Tm(k−1))``: the MPC's first move tabulated over the reference force,
the measured force, the motor speed and the previous torque command, looked up by bisection on
each axis with 4-D multilinear interpolation (or the nearest knot), clamped at the grid's
edges. The controller (:class:`~embcore.control.mpc.lookup.ExplicitMpc`) applies
``Tm(k) = clip(Tm(k−1) + ΔTm, ±Tm_max)``.

Layouts
    :func:`thesis_layout` is the thesis grid (31 × 34 × 23 × 26 = 630,292 points, uniform);
    :func:`error_layout` tabulates over the force error ``Fcl − Fcl_r`` on an axis dense near 0
    (:mod:`.axis`).

Building
    :func:`build_table` evaluates a law at every grid point through the one Rust build engine,
    whether the law is a Rust law or a Python callable (:mod:`.build`).

Storage
    ``"f64"``, ``"f32"`` or ``"i16"`` (fixed point: value = q·scale, scale = max|ΔTm|/32767,
    error ≤ scale/2). Thesis grid: 5.04 MB / 2.52 MB / 1.26 MB.

Files
    A versioned binary format with magic bytes, a header (layout, axes, storage, MPC settings,
    parameter hash, creation info) with its own CRC-32, the values and a CRC-32 over the whole
    file (layout in ``rust/control/mpc/table/file.rs``). Damaged files raise :class:`~embcore.errors.TableFileError`
    naming the problem; a table built for other parameters raises
    :class:`~embcore.errors.TableMismatchError`.

Deployment
    :meth:`Table.export_c` writes the table and its lookup as self-contained C99 (``NAME.h``,
    ``NAME.c``) that reproduces the Rust lookup bit for bit.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore.errors import InputError
from embcore.params import Params

from .axis import HOLD_TORQUE_KNOTS, Axis, LayoutKind, TableLayout, _queries, error_layout, thesis_layout
from .build import CallableLaw, Law, RustLaw

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "Axis",
    "HOLD_TORQUE_KNOTS",
    "LayoutKind",
    "Law",
    "Mode",
    "RustLaw",
    "Storage",
    "Table",
    "TableLayout",
    "build_table",
    "error_layout",
    "parameter_hash",
    "thesis_layout",
]

FloatArray = NDArray[np.float64]
Storage = Literal["f64", "f32", "i16"]
_STORAGES: dict[str, Storage] = {"f64": "f64", "f32": "f32", "i16": "i16"}
Mode = Literal["linear", "nearest"]


def parameter_hash(params: Params | None = None, settings: Mapping[str, float | str] | None = None) -> int:
    """A stable 64-bit hash of model parameters and MPC settings, for :attr:`Table.parameter_hash`.

    BLAKE2b of a canonical JSON of the fields (floats by their exact hex form, keys sorted):
    the same parameters and settings give the same hash on every machine and run. The amplifier's
    current limit enters only when set (``i_max`` not None), and the stiffness curve only when it
    is not the cubic on k1, k2 (its kind and every point or coefficient), so tables hashed before
    either existed keep their hash.
    """

    def canonical(value: Any) -> Any:
        if isinstance(value, str):
            return value
        if isinstance(value, dict):
            return {k: canonical(v) for k, v in sorted(value.items())}
        if isinstance(value, list | tuple):
            return [canonical(v) for v in value]
        return float(value).hex()

    record: dict[str, object] = {}
    if params is not None:
        fields = {k: v for k, v in params.to_dict().items() if k != "i_max" or params.i_max is not None}
        record["params"] = {k: canonical(v) for k, v in sorted(fields.items())}
    if settings is not None:
        record["settings"] = {k: canonical(v) for k, v in sorted(settings.items())}
    digest = hashlib.blake2b(json.dumps(record, sort_keys=True).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little")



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
        input (it is called from several threads at once); a law that releases the GIL while it
        works runs on ``workers`` cores in parallel (small numpy laws hold it too often to gain).
        A :class:`RustLaw` is evaluated in Rust, without the GIL. Either way the Rust build
        engine does the chunking, the threads, the progress and Ctrl-C (:mod:`.build`).
    storage : {"f64", "f32", "i16"}
    parameter_hash : int
        Stored in the header; :meth:`Table.load` checks it against ``expected_hash``.
    settings : mapping, optional
        MPC settings kept in the header (weights, horizons, ts, force scale, …).
    chunk : int
        Grid points per law call.
    workers : int, optional
        Threads evaluating the law, the calling thread among them (default: the CPU count; 1
        evaluates on the calling thread alone), which advances the progress bar and checks for
        Ctrl-C after each of its chunks.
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
        On Ctrl-C: the workers finish their current chunk and stop, no table is returned.
    """
    from tqdm import tqdm  # type: ignore[import-untyped]

    if chunk < 1:
        raise InputError(f"input `chunk` = {chunk} is invalid: must be ≥ 1")
    workers = os.cpu_count() or 1 if workers is None else workers
    if workers < 1:
        raise InputError(f"input `workers` = {workers} is invalid: must be ≥ 1")
    engine_law = law if isinstance(law, RustLaw) else CallableLaw(law)
    bar_options = dict(desc=description, unit="pt", unit_scale=True, disable=None if progress is None else not progress, leave=False)
    with tqdm(total=layout.points, **bar_options) as bar:

        def advance(done: int, _total: int) -> None:
            bar.update(done - bar.n)

        rust = engine_law.build_rust(
            layout._rust, chunk=chunk, threads=workers, parameter_hash=_hash(parameter_hash),
            settings=dict(settings or {}), progress=advance,
        )
    table = Table(rust)
    return table if storage == "f64" else table.with_storage(storage)
