"""Streaming runs to the rerun viewer (live or ``.rrd``), in column chunks via ``send_columns``.

Entities: ``clamp_force/reference`` and ``clamp_force/measured`` (and the true force),
``motor_speed``, ``torque/reference``, ``torque/motor``, ``current``, ``voltage``, all on the
``sim_time`` timeline. The default blueprint stacks clamp force vs reference, motor speed,
torque and current, and voltage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from embcore.errors import InputError

if TYPE_CHECKING:
    import rerun as rr

__all__ = ["RerunSink", "default_blueprint"]

_ENTITIES = {
    "clamp_force/reference": "clamp_force_reference",
    "clamp_force/true": "clamp_force",
    "clamp_force/measured": "measured_clamp_force",
    "motor_speed/true": "motor_speed",
    "motor_speed/measured": "measured_motor_speed",
    "torque/reference": "torque_reference",
    "torque/motor": "motor_torque",
    "current": "current",
    "voltage": "voltage",
}


def default_blueprint() -> object:
    """Clamp force vs reference, motor speed, torque and current, voltage."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Vertical(
            rrb.TimeSeriesView(origin="/clamp_force", name="Clamp force [N]"),
            rrb.TimeSeriesView(origin="/motor_speed", name="Motor speed [rad/s]"),
            rrb.TimeSeriesView(origin="/", contents=["/torque/**", "/current"], name="Torque [N·m] and current [A]"),
            rrb.TimeSeriesView(origin="/voltage", name="Voltage [V]"),
        ),
        collapse_panels=True,
    )


class RerunSink:
    """Send run chunks to rerun.

    Parameters
    ----------
    mode : {"spawn", "save", "connect"}
        Spawn a viewer, save an ``.rrd`` file (``target`` = path) or connect to a running
        viewer (``target`` = gRPC URL, e.g. ``rerun+http://127.0.0.1:9876/proxy``).
    """

    def __init__(self, mode: Literal["spawn", "save", "connect"], target: str | None = None, *, name: str = "embcore") -> None:
        import rerun as rr

        application = "embcore_" + "".join(ch if ch.isalnum() else "_" for ch in name)
        self._rec: rr.RecordingStream = rr.RecordingStream(application)
        blueprint = default_blueprint()
        if mode == "save":
            if not target:
                raise InputError("input `--rerun save` needs a path")
            self._rec.save(target, default_blueprint=blueprint)  # type: ignore[arg-type]
        elif mode == "spawn":
            self._rec.spawn(default_blueprint=blueprint)  # type: ignore[arg-type]
        elif mode == "connect":
            self._rec.connect_grpc(target or "rerun+http://127.0.0.1:9876/proxy", default_blueprint=blueprint)  # type: ignore[arg-type]
        else:
            raise InputError(f"input `--rerun` = {mode!r}; allowed none, spawn, save PATH, connect URL")

    def send(self, columns: dict[str, NDArray[np.float64]]) -> None:
        """One chunk of rows (one ``send_columns`` call per entity)."""
        import rerun as rr

        time = columns["time"]
        if time.size == 0:
            return
        index = [rr.TimeColumn("sim_time", duration=time)]
        for entity, channel in _ENTITIES.items():
            self._rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=columns[channel]))

    def close(self) -> None:
        self._rec.flush()
        self._rec.disconnect()
