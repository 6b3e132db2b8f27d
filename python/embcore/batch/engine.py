"""Running many independent items (units, sweep points, scenarios) on a process pool or a Dask
cluster, with one result table.

**Determinism.** Item ``i`` of a study with seed ``s`` draws everything random from
``numpy.random.SeedSequence(s, spawn_key=(i,))`` — the ``i``-th child of
``SeedSequence(s).spawn(n)`` — so its numbers depend on (s, i) only, not on how many workers run
the study, in which order items finish, or where (``tests/test_batch.py`` checks 1 vs 2 local
workers vs a Dask cluster bit for bit).

**Failures.** An item that raises gives a row with its ``error`` (exception type and message)
and null figures; the batch goes on.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from embcore.errors import InputError

if TYPE_CHECKING:
    import polars as pl

__all__ = ["BatchResult", "Study", "item_seed", "run_batch", "run_item"]

Row = dict[str, float | int | str | None]


class Study(Protocol):
    """What :func:`run_batch` runs: ``size`` items, item ``i`` computed by ``run(i, seeds)``.

    A study must be picklable (a frozen dataclass of plain values) to travel to workers.
    """

    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def size(self) -> int: ...

    def run(self, index: int, seeds: np.random.SeedSequence) -> Row:
        """Run item ``index`` with its own seeds and return its result row (figures by name)."""


def item_seed(seed: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of item ``index`` (module docs)."""
    return np.random.SeedSequence(seed, spawn_key=(index,))


def run_item(study: Study, index: int) -> Row:
    """One item as a result row: ``index``, ``error`` (None when it ran), ``seconds`` and its figures."""
    start = time.perf_counter()
    try:
        figures = study.run(index, item_seed(study.seed, index))
        error = None
    except Exception as exc:  # noqa: BLE001 - any failure of one item is reported, not fatal
        figures = {}
        error = f"{type(exc).__name__}: {exc}"
    return {"index": index, "error": error, "seconds": time.perf_counter() - start, **figures}


def _chunks(size: int, workers: int) -> int:
    """Items per task: small, so the last tasks leave no worker idle for long (a task of k items
    can idle the others for k item-times at the end), yet enough to amortise the round trip."""
    return max(1, size // (64 * workers))


def _local(study: Study, workers: int, progress: Callable[[int], None]) -> Iterator[Row]:
    if workers == 1:
        for i in range(study.size):
            yield run_item(study, i)
            progress(1)
        return
    # spawn: fork would copy the Rust and polars thread pools of the parent.
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        for row in pool.map(run_item, [study] * study.size, range(study.size), chunksize=_chunks(study.size, workers)):
            yield row
            progress(1)


def _dask(study: Study, scheduler: str | Any, progress: Callable[[int], None]) -> Iterator[Row]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("input `scheduler`: Dask is not installed; pip install 'embcore[dask]'") from None
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)  # type: ignore[no-untyped-call]
    try:
        futures = client.map(run_item, [study] * study.size, range(study.size), pure=False)
        for future in as_completed(futures):  # type: ignore[no-untyped-call]
            yield future.result()
            progress(1)
    finally:
        if client is not scheduler:
            client.close()  # type: ignore[no-untyped-call]


@dataclass(frozen=True)
class BatchResult:
    """A batch's rows (sorted by ``index``) and how it ran."""

    table: pl.DataFrame
    wall_time: float
    workers: int | str

    @property
    def failures(self) -> pl.DataFrame:
        """The rows whose item raised."""
        import polars as pl

        return self.table.filter(pl.col("error").is_not_null())

    @property
    def throughput(self) -> float:
        """Items per second of wall time."""
        return self.table.height / max(self.wall_time, 1e-12)


def run_batch(
    study: Study, *, workers: int | None = None, scheduler: str | Any | None = None, progress: bool = False
) -> BatchResult:
    """Run every item of ``study``.

    Parameters
    ----------
    study : Study
    workers : int, optional
        Local processes (default: the CPU count); 1 runs in this process. Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``tcp://host:8786``) or a connected client: run there instead.
    progress : bool
        tqdm progress bar.

    Returns
    -------
    BatchResult
        One row per item (``index``, ``error``, ``seconds``, figures), sorted by ``index``.
    """
    import polars as pl
    from tqdm import tqdm  # type: ignore[import-untyped]

    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
        raise InputError(f"input `workers` = {workers!r} is invalid: allowed an integer ≥ 1")
    if study.size < 1:
        raise InputError(f"input `study` has {study.size} items; allowed ≥ 1")
    start = time.perf_counter()
    with tqdm(total=study.size, unit="item", disable=not progress, leave=False) as bar:
        rows = list(_dask(study, scheduler, bar.update) if scheduler is not None else _local(study, n_workers, bar.update))
    wall = time.perf_counter() - start
    table = pl.DataFrame(rows, infer_schema_length=None).sort("index")
    table = table.with_columns(pl.col("error").cast(pl.String))
    return BatchResult(table, wall, "dask" if scheduler is not None else n_workers)
