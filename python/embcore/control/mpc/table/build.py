"""What a table is built from: the :class:`RustLaw` interface of the one build engine (Rust,
``rust/control/mpc/table/build.rs``) and :class:`CallableLaw`, which runs a Python callable through it.

Every table built from a law is built by that engine: it splits the grid into chunks, hands them
in grid order to its threads (the calling thread and ``workers − 1`` more), lands each chunk at
its own offset (the values do not depend on the chunk size or the thread count), and between its
chunks the calling thread reports progress and checks for Ctrl-C. A Rust law
(:class:`~embcore.control.mpc.analytic.ProportionalLaw`, the NMPC's
:class:`~embcore.control.mpc.nmpc_law.NmpcLaw`) runs without the GIL; a Python callable is called
with the GIL held for the call, so it runs in parallel only while it releases the GIL.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore.errors import InputError

__all__ = ["CallableLaw", "Law", "RustLaw"]

FloatArray = NDArray[np.float64]
#: A batched law: physical inputs (m, 4) = (Fcl_r [N], Fcl [N], ω [rad/s], Tm(k−1) [N·m]) → ΔTm (m,) [N·m].
Law = Callable[[FloatArray], ArrayLike]


@runtime_checkable
class RustLaw(Protocol):
    """A law the Rust build engine evaluates: :func:`~embcore.control.mpc.table.build_table` hands
    it the whole build (parallel, progress, Ctrl-C checked).

    ``build_rust`` must build the table on ``threads`` cores (0: all) and call
    ``progress(done, total)`` as it goes (the Rust side: ``rust/python/mpc/table.rs``,
    ``build_through_engine``). :class:`~embcore.control.mpc.analytic.ProportionalLaw` and the NMPC's
    :class:`~embcore.control.mpc.nmpc_law.NmpcLaw` are Rust laws; :class:`CallableLaw` brings any
    Python callable to the same engine.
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
    ) -> _core.MpcTable:
        """The law as a Rust table builder over ``layout``."""



@dataclass(frozen=True)
class CallableLaw:
    """A Python callable :data:`Law` as a :class:`RustLaw`: the Rust build engine's workers call
    :meth:`evaluate` chunk by chunk.

    The law must be a pure function of its input (it is called from several threads at once).
    Its result is checked per chunk: the shape must be (m,) and every value finite, else
    :class:`~embcore.errors.InputError` names the grid point; the first failing chunk in grid
    order stops the build.

    Attributes
    ----------
    law : callable
        ``law(inputs) -> dTm``: ``inputs`` (m, 4) float64 rows (Fcl_r [N], Fcl [N], ω [rad/s],
        Tm(k−1) [N·m]), the result (m,) ΔTm [N·m].
    """

    law: Law

    def evaluate(self, start: int, inputs: FloatArray) -> FloatArray:
        """ΔTm at the grid points ``start .. start + len(inputs)`` (their physical inputs), checked."""
        count = len(inputs)
        out = np.asarray(self.law(inputs), dtype=np.float64)
        if out.shape != (count,):
            raise InputError(f"the law returned shape {out.shape} for {count} points; expected ({count},)")
        bad = np.flatnonzero(~np.isfinite(out))
        if bad.size:
            raise InputError(f"the law returned {out[bad[0]]} at grid point {start + int(bad[0])} (inputs {inputs[bad[0]].tolist()}); values must be finite")
        return np.ascontiguousarray(out)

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
        """The law as a Rust table builder over ``layout`` (the Python callable is evaluated in batches)."""
        return _core.MpcTable.build_callable(
            layout, self.evaluate, chunk=chunk, threads=threads, parameter_hash=parameter_hash, settings=settings, progress=progress,
        )
