"""Reading embcore MCAP logs into polars.

Layout (written by ``rust/log/mcap.rs``): zstd-compressed chunks; topic ``/embcore/blocks`` holds
``embcore.ColumnBlock`` protobuf messages (a few hundred full-rate rows of every channel, column
by column), topic ``/embcore/preview`` one decimated ``embcore.Sample`` per message; the scenario
is the attachment ``scenario.toml``; parameters, version and git hash are the ``embcore``
metadata record. Channels and units: time [s], clamp_force_reference, clamp_force,
measured_clamp_force [N], motor_angle [rad], motor_speed, measured_motor_speed [rad/s],
torque_reference, motor_torque [N·m], current [A], voltage [V].
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from embcore import _core

if TYPE_CHECKING:
    import polars as pl

__all__ = ["LogInfo", "RecoveredLog", "TruncatedLogWarning", "log_info", "read_log", "recover_log"]


class TruncatedLogWarning(UserWarning):
    """The log ended early (a killed run) or is damaged after a readable prefix."""


def read_log(
    path: str | os.PathLike[str],
    channels: Sequence[str] | None = None,
    start: float | None = None,
    end: float | None = None,
) -> pl.DataFrame:
    """Read an embcore MCAP log into a polars DataFrame, one column per channel.

    Parameters
    ----------
    path : path-like
    channels : sequence of str, optional
        Channels to read (``time`` is always included); all by default.
    start, end : float, optional
        Keep rows with start ≤ time ≤ end [s].

    Returns
    -------
    polars.DataFrame

    Warns
    -----
    TruncatedLogWarning
        If the file ends early (a killed run) or is damaged: the intact prefix is returned — rows
        up to the first truncation, damaged chunk (failing its CRC or size), missing block or
        non-finite or decreasing time; no row of a damaged chunk is ever returned. The warning
        says why and what was kept.

    Raises
    ------
    LogError
        If the file is missing, not an MCAP file, not an embcore log, or a channel is unknown.
    """
    import polars as pl

    columns, warning, _, _ = _core.read_log(
        os.fspath(path), None if channels is None else list(channels), start, end
    )
    if warning is not None:
        warnings.warn(warning, TruncatedLogWarning, stacklevel=2)
    return pl.DataFrame(columns)


@dataclass(frozen=True)
class LogInfo:
    """What a log holds."""

    path: str
    rows: int
    start_time: float
    end_time: float
    channels: list[str]
    metadata: dict[str, str]
    scenario: str | None
    truncated: bool
    size_bytes: int
    warning: str | None = None

    def lines(self) -> list[str]:
        """The summary as printable lines (size, rows, channels, metadata, and why a damaged log was cut)."""
        out = [
            f"{self.path}: {self.size_bytes / 1e6:.2f} MB, {self.rows} rows, "
            f"t = {self.start_time:g} … {self.end_time:g} s" + (" (TRUNCATED: intact prefix)" if self.truncated else ""),
            "channels: " + ", ".join(self.channels),
        ]
        out += [f"{k}: {v}" for k, v in sorted(self.metadata.items())]
        if self.warning is not None:
            out.append(f"warning: {self.warning}")
        return out


def log_info(path: str | os.PathLike[str]) -> LogInfo:
    """Summarise a log (reads its time column, metadata and scenario).

    A truncated or damaged log is summarised by its intact prefix, with ``truncated`` set and
    the reader's ``warning``.
    """
    columns, warning, metadata, scenario = _core.read_log(os.fspath(path), ["time"], None, None)
    time = columns["time"]
    full, _, _, _ = _core.read_log(os.fspath(path), None, 0.0, -1.0)
    return LogInfo(
        path=os.fspath(path),
        rows=int(time.size),
        start_time=float(time[0]) if time.size else float("nan"),
        end_time=float(time[-1]) if time.size else float("nan"),
        channels=list(full),
        metadata=metadata,
        scenario=scenario,
        truncated=warning is not None,
        size_bytes=os.path.getsize(path),
        warning=warning,
    )


@dataclass(frozen=True)
class RecoveredLog:
    """What :func:`recover_log` wrote."""

    source: str
    path: str
    rows: int
    messages: int
    problem: str | None

    def lines(self) -> list[str]:
        """The recovery as printable lines (what was kept, and why the source was incomplete)."""
        why = f"the source {self.problem}" if self.problem is not None else "the source was complete and intact"
        return [f"{self.path}: {self.rows} rows, {self.messages} messages from {self.source}", why]


def recover_log(source: str | os.PathLike[str], path: str | os.PathLike[str]) -> RecoveredLog:
    """Rewrite the intact prefix of a killed or damaged log as a complete MCAP file.

    Schemas, channels, the scenario attachment, the metadata and every message up to the first
    damage (exactly the rows :func:`read_log` returns from ``source``) are written to ``path``
    with the summary and indexes, so MCAP viewers and ``rerun mcap check`` accept it and
    :func:`read_log` reads it without a warning.

    Parameters
    ----------
    source : path-like
        The broken log.
    path : path-like
        The new log; must not exist.

    Returns
    -------
    RecoveredLog

    Raises
    ------
    LogError
        If ``source`` is missing, not an embcore MCAP log or without an intact row.
    LogExistsError
        If ``path`` exists already (a log is never overwritten).
    """
    rows, messages, problem = _core.recover_log(os.fspath(source), os.fspath(path))
    return RecoveredLog(os.fspath(source), os.fspath(path), rows, messages, problem)
