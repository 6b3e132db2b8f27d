"""Running drive cycles: the Rust drive loop advanced in chunks, streamed to an MCAP log (drive
layout) and optionally to rerun (decimated), braking events tabulated as the run goes.

Memory is bounded: a chunk (``CHUNK_SECONDS`` of records) at a time, the open braking event's
rows, and running sums for the speed error. Ctrl-C stops the run cleanly: the log is finished
and readable up to the interrupt, and the events so far are tabulated.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.io.rerun import RerunSink
from embcore.judder import BrakeCorner, BtvProfile, Dynamometer, LpvCompensator, design_lpv
from embcore.control import Sensors
from embcore.params import Params
from embcore.run import controller_for
from embcore.sim.runner import advance_in_chunks, check_duration, log_metadata, start, status_lines
from embcore.scenario import RatesSpec, Scenario

from .events import BrakingEvents
from .scenario import DriveScenario

if TYPE_CHECKING:
    import polars as pl

__all__ = ["CHUNK_SECONDS", "DRIVE_ENTITIES", "DriveResult", "drive_blueprint", "run_drive", "start_drive"]

CHUNK_SECONDS = 1.0
FloatArray = NDArray[np.float64]

DRIVE_ENTITIES = {
    "speed/cycle": "cycle_speed",
    "speed/vehicle": "vehicle_speed",
    "brake_torque/reference": "brake_torque_reference",
    "brake_torque/true": "brake_torque",
    "clamp_force/reference": "clamp_force_reference",
    "clamp_force/true": "clamp_force",
    "wheel_slip": "wheel_slip",
    "motor_speed": "motor_speed",
    "compensating": "compensating",
}


def drive_blueprint() -> object:
    """Speeds, brake torque vs reference, clamp force vs reference, slip and motor speed."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Vertical(
            rrb.TimeSeriesView(origin="/speed", name="Cycle and vehicle speed [m/s]"),
            rrb.TimeSeriesView(origin="/brake_torque", name="Brake torque [N·m]"),
            rrb.TimeSeriesView(origin="/clamp_force", name="Clamp force [N]"),
            rrb.TimeSeriesView(origin="/", contents=["/wheel_slip", "/compensating"], name="Slip [-], compensating"),
            rrb.TimeSeriesView(origin="/motor_speed", name="Motor speed [rad/s]"),
        ),
        collapse_panels=True,
    )


def _disc(scenario: DriveScenario, params: Params) -> Dynamometer:
    d = scenario.disc
    profile = BtvProfile(tuple(d.amplitudes), tuple(d.phases)) if d.profile == "custom" else BtvProfile.named(d.profile)
    return Dynamometer(
        profile, scaling=d.scaling, mu=d.mu, disc_radius=d.radius, initial_angle=d.initial_angle,
        torque_noise_std=d.torque_noise_std, wheel_speed_noise_std=d.wheel_speed_noise_std, seed=scenario.seed, params=params,
    )  # fmt: skip


def compensator_for(scenario: DriveScenario, params: Params) -> LpvCompensator | None:
    """The compensator a drive scenario describes (LMI design in Python), or None."""
    c = scenario.compensator
    if c.kind == "none":
        return None
    corner = BrakeCorner.from_ntoc(params, c.design_torque, mu_hat=c.mu_hat, disc_radius=scenario.disc.radius)
    low, high = (2 * math.pi * f for f in c.wheel_speed_range)
    design = design_lpv(corner, c.order, wheel_speed_range=(low, high))
    return design.compensator(c.method, 1.0 / scenario.rates.compensator, acceleration_bandwidth=c.acceleration_bandwidth)


def start_drive(
    scenario: DriveScenario,
    *,
    log_path: str | os.PathLike[str] | None = None,
    compensator: LpvCompensator | None = None,
) -> _core.DriveRun:
    """The Rust drive run of a scenario (advance it with ``run.advance(seconds)``).

    ``compensator`` overrides the scenario's (to reuse one LMI design across runs).
    """
    params = scenario.plant.params()
    s = scenario.sensors
    emb = Scenario(controller=scenario.controller, rates=RatesSpec(control=scenario.rates.control), sensors=s)
    cycle = scenario.cycle.cycle()
    comp = compensator if compensator is not None else compensator_for(scenario, params)
    metadata = {**log_metadata(scenario.name, params), "cycle": cycle.name}
    r = scenario.rates
    return _core.DriveRun(
        params, controller_for(emb, params).rust, _disc(scenario, params).rust, cycle.dt, cycle.speeds.tolist(),
        scenario.vehicle, scenario.driver,
        Sensors(s.force_noise_std, s.force_quantum, s.counts_per_revolution, s.speed_noise_std, scenario.seed),
        compensator=comp.rust if comp is not None else None, initial_speed=scenario.vehicle.initial_speed,
        mu_hat=scenario.compensator.mu_hat, gate_min_torque=scenario.compensator.min_torque,
        gate_min_wheel_speed=scenario.compensator.min_wheel_speed, model=scenario.plant.model,
        friction=scenario.plant.friction.simulated, control_period=1.0 / r.control, compensator_period=1.0 / r.compensator,
        vehicle_period=1.0 / r.vehicle, driver_period=1.0 / r.driver, record_period=1.0 / scenario.log.rate,
        log_path=None if log_path is None else os.fspath(log_path),
        scenario=scenario.to_toml(), metadata=metadata,
        preview_every=max(1, round(scenario.log.rate / scenario.log.preview_rate)),
        channels=[c for c in scenario.log.channels if c != "time"],
    )  # fmt: skip


@dataclass(frozen=True)
class DriveResult:
    """What :func:`run_drive` did: the braking events (one row each, :mod:`embcore.drive.events`),
    the corner's energy ledger [J] and how well the driver followed the cycle [m/s]."""

    scenario: DriveScenario
    log_path: Path | None
    simulated: float
    wall_time: float
    interrupted: bool
    events: pl.DataFrame
    energy: dict[str, float]
    max_speed_error: float
    rms_speed_error: float

    def lines(self) -> list[str]:
        """The run's summary as printable lines (status, speed error, braking events, judder)."""
        out = status_lines(self.scenario.name, self.interrupted, self.simulated, self.wall_time, self.log_path)
        out.append(f"  speed error: max {self.max_speed_error:.3f} m/s, rms {self.rms_speed_error:.3f} m/s")
        out.append("  energy [kJ]: " + ", ".join(f"{k} {v / 1e3:.1f}" for k, v in self.energy.items()))
        ev = self.events
        out.append(f"  braking events: {ev.height}")
        if ev.height:
            for name in ("torque_rmse", "judder_order1", "brake_energy", "emb_energy"):
                column = ev[name].drop_nans().to_numpy()
                if column.size:
                    out.append(f"    {name}: mean {float(np.mean(column)):.4g}, max {float(np.max(column)):.4g}")
        return out


def run_drive(
    scenario: DriveScenario,
    *,
    log_path: Path | None = None,
    log: bool = True,
    rerun: RerunSink | None = None,
    duration: float | None = None,
    progress: bool = True,
    compensator: LpvCompensator | None = None,
) -> DriveResult:
    """Run a drive scenario in chunks: MCAP log and rerun as it goes, events tabulated.

    Parameters
    ----------
    scenario : DriveScenario
    log_path : Path, optional
        Must not exist (a log is never overwritten); default
        ``logs/<scenario>-<YYYYmmddTHHMMSS.ffffffZ>[-N].mcap``.
    log : bool
        Write the MCAP log.
    rerun : RerunSink, optional
        Receives every chunk (build it with ``entities=DRIVE_ENTITIES`` and a decimation).
    duration : float, optional
        Override the scenario's duration [s].
    progress : bool
        tqdm progress bar (runs longer than 2 s).
    compensator : LpvCompensator, optional
        Overrides the scenario's compensator.
    """
    total = duration if duration is not None else scenario.total_duration
    check_duration(total)
    run, path = start(scenario.name, log_path, log, lambda path: start_drive(scenario, log_path=path, compensator=compensator))
    period = scenario.plant.params().current_loop_period
    events = BrakingEvents(scenario.events)
    worst, square, rows = 0.0, 0.0, 0

    def tabulate(columns: dict[str, FloatArray]) -> None:
        nonlocal worst, square, rows
        events.feed(columns)
        error = columns["cycle_speed"] - columns["vehicle_speed"]
        if error.size:
            worst = max(worst, float(np.max(np.abs(error))))
            square += float(np.sum(error**2))
            rows += error.size

    started = time.perf_counter()
    done, interrupted = advance_in_chunks(run, total, period, CHUNK_SECONDS, tabulate, rerun=rerun, progress=progress)
    events.close()
    wall = time.perf_counter() - started
    rms = math.sqrt(square / rows) if rows else float("nan")
    return DriveResult(scenario, path, done * period, wall, interrupted, events.table(), run.energy(), worst, rms)
