"""The loop engine from Python: the closed loop on the rig, its sensors, and the one runner that
starts any run with its log and advances it in chunks (the judder rig is in :mod:`embcore.judder`,
drive cycles in :mod:`embcore.drive`)."""

from __future__ import annotations

from .closed_loop import ClosedLoopResult, simulate_closed_loop, start_run
from .runner import ChunkedRun, advance_in_chunks, check_duration, default_log_path, log_metadata, start, status_lines
from .sensors import Sensors

__all__ = [
    "ChunkedRun",
    "ClosedLoopResult",
    "Sensors",
    "advance_in_chunks",
    "check_duration",
    "default_log_path",
    "log_metadata",
    "simulate_closed_loop",
    "start",
    "start_run",
    "status_lines",
]
