"""A recording as an embcore log (``embcore convert``): the same MCAP layout a simulation
writes, so a rig run opens beside simulated ones in ``read_log``, ``analyze`` and rerun.

A recording holds measurements only: its ``clamp_force`` and ``motor_speed`` go into both the
log's true and its ``measured_*`` channels (the metadata says so); channels not recorded are left
out of the blocks.
"""

from __future__ import annotations

import os

import numpy as np

from embcore import _core
from embcore.errors import LogExistsError

from .reader import Recording

__all__ = ["convert_recording"]

#: The closed-loop log's channels (``rust/io/schema.rs``); the measured ones doubled below.
_CLOSED_LOOP = ("clamp_force_reference", "clamp_force", "motor_angle", "motor_speed", "torque_reference", "motor_torque", "current", "voltage")
_MEASURED = {"clamp_force": "measured_clamp_force", "motor_speed": "measured_motor_speed"}


def convert_recording(recording: Recording, path: str | os.PathLike[str], *, scenario: str = "") -> int:
    """Write ``recording`` as an embcore MCAP log at ``path`` (which must not exist); returns the
    rows written. Drive-cycle channels (wheel speed, brake torque, disc angle, …) select the
    drive-cycle layout."""
    target = os.fspath(path)
    if os.path.exists(target):
        raise LogExistsError(f"log file `{target}`: exists already (a log is never overwritten)")
    frame = recording.frame
    drive = any(c not in _CLOSED_LOOP for c in frame.columns if c != "time")
    columns: dict[str, np.ndarray] = {"time": frame["time"].to_numpy()}
    for name in frame.columns:
        if name == "time":
            continue
        values = np.ascontiguousarray(frame[name].to_numpy(), dtype=np.float64)
        columns[name] = values
        if not drive and name in _MEASURED:
            columns[_MEASURED[name]] = values
    metadata = {f"recording.{k}": v for k, v in recording.metadata.items()}
    metadata["recording.format"] = recording.format
    metadata["recording.rate"] = repr(recording.rate)
    metadata["recording.measured"] = ("the recorded clamp_force and motor_speed, written as both the true and the measured_* channels"
                                      if not drive else "the recorded channels (the drive layout has no measured_* force or speed)")
    return int(_core.write_log(target, columns, metadata, scenario, drive))
