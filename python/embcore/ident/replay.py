"""Validation by replay (Figs. 4.6–4.7): a model driven open loop by a record's measured torque
from its measured initial state, against the measured force and speed."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from embcore.params import Params

from .experiment import Experiment
from .model import simulate_identification_model

if TYPE_CHECKING:
    import polars as pl

__all__ = ["Replay", "draw_replays", "plot_replays", "replay", "replay_table"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Replay:
    """One parameter set replayed on one record.

    Attributes
    ----------
    name : str
        The parameter set's label.
    simulated : ndarray (n + 1, 2)
        Model outputs [Fcl N, ω rad/s] at the sample instants.
    rmse_force, rmse_speed : float
        RMS error against the measurements [N], [rad/s].
    """

    name: str
    simulated: FloatArray
    rmse_force: float
    rmse_speed: float


def replay(experiment: Experiment, params: Params, *, name: str = "model", x0: tuple[float, float] | None = None, substeps: int = 8) -> Replay:
    """Drive ``params``' identification model by the record's torque, open loop.

    ``x0`` defaults to the measured initial state: the angle of the first measured force on
    ``params``' own stiffness curve (0 in the air gap) and the first measured speed.
    """
    measured = experiment.measurements
    if x0 is None:
        x0 = (float(params.motor_angle(min(max(measured[0, 0], 0.0), params.Fcl_max))), float(measured[0, 1]))
    out = simulate_identification_model(params, experiment.torque, x0=x0, substeps=substeps, sample_time=experiment.sample_time).outputs
    simulated = out / np.array([1e-4, 1e-2])
    error = simulated - measured
    return Replay(name, simulated, float(np.sqrt(np.mean(error[:, 0] ** 2))), float(np.sqrt(np.mean(error[:, 1] ** 2))))


def replay_table(replays: list[Replay]) -> pl.DataFrame:
    """One row per parameter set: the RMS force and speed errors."""
    import polars as pl

    return pl.DataFrame({"parameters": [r.name for r in replays], "rmse_force_N": [r.rmse_force for r in replays],
                         "rmse_speed_rad_s": [r.rmse_speed for r in replays]})  # fmt: skip


def draw_replays(axes: Any, experiment: Experiment, replays: list[Replay]) -> None:
    """Measured and replayed force (``axes[0]``) and speed (``axes[1]``) over time."""
    axes[0].plot(experiment.time, experiment.measurements[:, 0] / 1e3, color="0.6", label="measured")
    axes[1].plot(experiment.time, experiment.measurements[:, 1], color="0.6")
    for r in replays:
        axes[0].plot(experiment.time, r.simulated[:, 0] / 1e3, label=f"{r.name}: RMSE {r.rmse_force:.0f} N")
        axes[1].plot(experiment.time, r.simulated[:, 1])
    axes[0].set_ylabel("Fcl [kN]")
    axes[1].set_ylabel("ω [rad/s]")
    axes[1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8)


def plot_replays(experiment: Experiment, replays: list[Replay], path: str | os.PathLike[str]) -> None:
    """:func:`draw_replays` into a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    draw_replays(axes, experiment, replays)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
