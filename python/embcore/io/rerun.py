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
    entities : dict, optional
        Entity path → column name (default: the closed-loop channels).
    blueprint : rerun.blueprint.Blueprint, optional
        Default layout (default :func:`default_blueprint`).
    every : int
        Send every ``every``-th row of the run (decimation for the viewer).
    """

    def __init__(
        self,
        mode: Literal["spawn", "save", "connect"],
        target: str | None = None,
        *,
        name: str = "embcore",
        entities: dict[str, str] | None = None,
        blueprint: object | None = None,
        every: int = 1,
    ) -> None:
        import rerun as rr

        application = "embcore_" + "".join(ch if ch.isalnum() else "_" for ch in name)
        self._rec: rr.RecordingStream = rr.RecordingStream(application)
        self._entities = entities if entities is not None else _ENTITIES
        self._every = max(1, int(every))
        self._row = 0
        blueprint = blueprint if blueprint is not None else default_blueprint()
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
        """One chunk of rows, every ``every``-th row of the run (one ``send_columns`` call per entity)."""
        import rerun as rr

        keep = slice((-self._row) % self._every, None, self._every)
        self._row += columns["time"].size
        time = columns["time"][keep]
        if time.size == 0:
            return
        index = [rr.TimeColumn("sim_time", duration=time)]
        for entity, channel in self._entities.items():
            if channel not in columns:
                continue  # a recording without the channel
            self._rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=columns[channel][keep]))

    def close(self) -> None:
        self._rec.flush()
        self._rec.disconnect()
