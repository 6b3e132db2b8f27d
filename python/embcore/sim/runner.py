"""The one runner of the loop engine's runs: a Rust run (``_core.ClosedLoopRun``,
``_core.JudderRun``, ``_core.DriveRun``) started with its MCAP log (never overwriting a file) and
advanced in chunks, each chunk to the caller and to rerun, with a progress bar and a clean
Ctrl-C; the run's log metadata and status lines."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from datetime import datetime, timezone
from pathlib import Path
from typing import Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.errors import InputError, LogExistsError
from embcore.io.rerun import RerunSink
from embcore.params import Params
from embcore.scenario import ScenarioError

R = TypeVar("R")

__all__ = [
    "NAME_ATTEMPTS",
    "ChunkedRun",
    "advance_in_chunks",
    "check_duration",
    "default_log_path",
    "log_metadata",
    "start",
    "status_lines",
]


def status_lines(name: str, interrupted: bool, simulated: float, wall_time: float, log_path: Path | None) -> list[str]:
    """The first lines of a run's summary: how it ended, its speed and its log."""
    status = "INTERRUPTED (log is complete up to here)" if interrupted else "done"
    out = [f"{name}: {status}, simulated {simulated:g} s in {wall_time:.2f} s ({simulated / max(wall_time, 1e-9):.0f}x real time)"]
    if log_path is not None:
        out.append(f"log: {log_path}")
    return out


def default_log_path(name: str, stamp: datetime, counter: int = 0, folder: Path = Path("logs")) -> Path:
    """``logs/<name>-<YYYYmmddTHHMMSS.ffffffZ>[-<counter>].mcap`` (``stamp`` in UTC)."""
    suffix = f"-{counter}" if counter else ""
    return folder / f"{name}-{stamp.strftime('%Y%m%dT%H%M%S.%fZ')}{suffix}.mcap"


def log_metadata(name: str, params: Params) -> dict[str, str]:
    """The MCAP metadata record of a run: embcore version, git hash, scenario name, parameters."""
    return {
        "embcore_version": _core.__version__,
        "git_hash": _core.__git_hash__,
        "scenario": name,
        "params": json.dumps(params.to_dict()),
    }


def check_duration(total: float) -> None:
    """Check a run's duration: finite and positive, else a :class:`ScenarioError` naming ``duration``."""
    if not (math.isfinite(total) and total > 0):
        raise ScenarioError(f"scenario key `duration` = {total}; allowed > 0 s")


#: Default log names tried per run before giving up (another run took each one meanwhile).
NAME_ATTEMPTS = 100


def start(name: str, log_path: Path | None, log: bool, build: Callable[[str | None], R]) -> tuple[R, Path | None]:
    """Start a run with its log created exclusively (never overwriting a file).

    Parameters
    ----------
    name : str
        The run's name, for the default log name.
    log_path : Path, optional
        The log; default :func:`default_log_path` now, with the next counter while the name is
        taken (runs started in the same microsecond). Its folder is created.
    log : bool
        Whether to log at all (``build(None)`` otherwise).
    build : callable
        Makes the Rust run (``_core.ClosedLoopRun``, ``_core.JudderRun``, ``_core.DriveRun``)
        logging to the path it is given, or not at all for None.

    Returns
    -------
    (run, Path or None)
        The run and its log's path.
    """
    if not log:
        if log_path is not None:
            raise InputError(f"input `log_path` = {str(log_path)!r} with log=False: name a log only for a logged run")
        return build(None), None
    if log_path is not None:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        return build(str(log_path)), log_path
    stamp = datetime.now(timezone.utc)
    for counter in range(NAME_ATTEMPTS):
        path = default_log_path(name, stamp, counter)
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            return build(str(path)), path
        except LogExistsError:
            continue
    raise LogExistsError(f"log file `{default_log_path(name, stamp)}`: it and {NAME_ATTEMPTS - 1} numbered variants exist already")


class ChunkedRun(Protocol):
    """A Rust run advanced chunk by chunk (``_core.ClosedLoopRun``, ``_core.DriveRun``)."""

    def advance(self, duration: float, final_row: bool = False) -> dict[str, NDArray[np.float64]]:
        """Simulate ``duration`` more seconds and return the recorded columns (the last row too if ``final_row``)."""

    def finish(self) -> None:
        """Finish the run: flush and complete its log."""


def advance_in_chunks(
    run: ChunkedRun,
    total: float,
    period: float,
    chunk_seconds: float,
    on_chunk: Callable[[dict[str, NDArray[np.float64]]], None],
    *,
    rerun: RerunSink | None,
    progress: bool,
) -> tuple[int, bool]:
    """Advance ``run`` by ``total`` [s] in chunks of ``chunk_seconds`` (whole current-loop periods
    ``period``), each chunk to ``on_chunk`` and then to ``rerun``; a tqdm bar when ``progress`` and
    ``total`` > 2 s. Ctrl-C stops the loop; the run (and its log) and rerun are finished either way.

    Returns
    -------
    (int, bool)
        Current-loop periods done, and whether Ctrl-C stopped the run.
    """
    from tqdm import tqdm  # type: ignore[import-untyped]

    steps = round(total / period)
    chunk = round(chunk_seconds / period)
    done, interrupted = 0, False
    with tqdm(total=total, unit="s sim", disable=not progress or total <= 2.0, leave=False) as bar:
        try:
            while done < steps:
                n = min(chunk, steps - done)
                columns = run.advance(n * period)
                done += n
                on_chunk(columns)
                if rerun is not None:
                    rerun.send(columns)
                bar.update(n * period)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            run.finish()
            if rerun is not None:
                rerun.close()
    return done, interrupted
