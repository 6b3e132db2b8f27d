"""Scenario runs (``embcore run``): the built-in closed-loop demo and scenario files, run by the
loop engine's one runner (:mod:`embcore.sim.runner`) with their MCAP log, rerun stream and
figures (drive cycles: :mod:`embcore.drive.run`).

Three manoeuvres on Table 4.3 with the simplified NTOC (5.31) at 1 kHz (current loop 5 kHz):
a 0.4 → 2 kN step, a 0.4 → 20 kN step, and a 1 Hz sine of 10 ± 5 kN tracked by the general
NTOC (5.26). Scenario files and MCAP logging come with ``embcore run SCENARIO``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from embcore import metrics
from embcore.control import (
    CascadedPi,
    ClampForceController,
    Ntoc,
    NtocGains,
    PiGains,
    Piecewise,
    Ramp,
    Reference,
    Samples,
    ScheduledLayer,
    Sensors,
    Sine,
    Step,
    TimeOptimalFeedback,
    Triangle,
    friction_eps_for,
    start_run,
    tune_baseline_pi,
)
from embcore.io.rerun import RerunSink
from embcore.sim.runner import advance_in_chunks, check_duration, log_metadata, start, status_lines
from embcore.params import Params
from embcore.scenario import Scenario, ScenarioError


__all__ = ["ScenarioRun", "controller_for", "demo_scenarios", "reference_for", "run_scenario"]


def demo_scenarios() -> list[Scenario]:
    """The built-in demo (``embcore run`` without a scenario): on the full-order plant, the
    simplified NTOC on 0.4 → 2 kN and 0.4 → 20 kN steps, and the general NTOC on a 1 Hz,
    10 ± 5 kN sine."""
    step = {"kind": "step", "initial": 400.0, "at": 0.0}
    return [
        Scenario.from_dict({"name": "demo-2kN-step", "duration": 0.4, "plant": {"initial_force": 400.0},
                            "reference": {**step, "target": 2e3}}),
        Scenario.from_dict({"name": "demo-20kN-step", "duration": 0.4, "plant": {"initial_force": 400.0},
                            "reference": {**step, "target": 20e3}}),
        Scenario.from_dict({"name": "demo-sine", "duration": 2.0, "controller": {"law": "general"},
                            "reference": {"kind": "sine", "mean": 10e3, "amplitude": 5e3, "frequency": 1.0}}),
    ]  # fmt: skip


# --- scenario runs --------------------------------------------------------------------------

CHUNK_SECONDS = 0.5


@dataclass(frozen=True)
class ScenarioRun:
    """What :func:`run_scenario` did."""

    scenario: Scenario
    log_path: Path | None
    simulated: float
    wall_time: float
    interrupted: bool
    figures: dict[str, float]

    def lines(self) -> list[str]:
        out = status_lines(self.scenario.name, self.interrupted, self.simulated, self.wall_time, self.log_path)
        out += [f"  {k}: {v:.6g}" for k, v in self.figures.items()]
        return out


def controller_for(scenario: Scenario, params: Params) -> ClampForceController:
    """The controller a scenario describes (tuning rule for a PI without a force gain)."""
    c = scenario.controller
    if c.kind == "pi":
        gain = c.gains.force_gain if c.gains.force_gain is not None else tune_baseline_pi(params, control_rate=scenario.rates.control).force_gain
        return CascadedPi(PiGains.from_speed_bandwidth(params, gain), period=1.0 / scenario.rates.control)
    eps = c.friction_eps if c.friction_eps is not None else friction_eps_for(scenario.sensors.speed_noise_std)
    if c.kind == "toc":
        return TimeOptimalFeedback(params, friction_eps=eps)
    g = c.gains
    gains = NtocGains(ks=g.ks, s_sat=g.s_sat, omega_sat=g.omega_sat, kc=g.kc, velocity_band=g.velocity_band)
    layer = ScheduledLayer() if c.boundary_layer == "scheduled" else None
    return Ntoc(params, gains, law=c.law, boundary_layer=layer, friction_eps=eps)


def reference_for(scenario: Scenario) -> Reference:
    """The reference profile a scenario describes (``file`` reads a CSV or parquet column)."""
    r = scenario.reference
    if r.kind == "step":
        return Step(r.target, initial=r.initial, at=r.at)
    if r.kind == "ramp":
        return Ramp(r.target, r.slope, initial=r.initial, at=r.at)
    if r.kind == "triangle":
        return Triangle(r.low, r.high, r.frequency)
    if r.kind == "sine":
        return Sine(r.mean, r.amplitude, r.frequency, r.phase)
    if r.kind == "piecewise":
        return Piecewise(r.times, r.values)
    import polars as pl

    try:
        frame = pl.read_parquet(r.path) if r.path.endswith(".parquet") else pl.read_csv(r.path)
    except (OSError, pl.exceptions.PolarsError) as error:
        raise ScenarioError(f"scenario key `reference.path` = {r.path!r}: {error}") from None
    if r.column not in frame.columns:
        raise ScenarioError(f"scenario key `reference.column` = {r.column!r}; allowed: {', '.join(frame.columns)}")
    try:
        values = frame[r.column].cast(pl.Float64, strict=True)
    except pl.exceptions.PolarsError:
        raise ScenarioError(
            f"scenario key `reference.column` = {r.column!r}: the column of `{r.path}` holds {frame[r.column].dtype} "
            "values that are not all numbers; allowed: clamp forces [N]"
        ) from None
    bad = values.is_null() | ~values.is_finite() | (values < 0.0) | (values > 30e3)
    if values.len() == 0 or bad.any():
        where = f"row {int(bad.arg_true()[0])} is {values[int(bad.arg_true()[0])]}" if bad.any() else "it is empty"
        raise ScenarioError(f"scenario key `reference.column` = {r.column!r}: {where}; allowed finite forces in [0, 30000] N")
    return Samples(values.to_list(), r.dt)


def run_scenario(
    scenario: Scenario,
    *,
    log_path: Path | None = None,
    log: bool = True,
    rerun: RerunSink | None = None,
    duration: float | None = None,
    progress: bool = True,
) -> ScenarioRun:
    """Run a scenario in chunks: MCAP log written as it goes, optional rerun streaming.

    Ctrl-C stops the run cleanly: the log is finished and valid up to the interrupt.
    """
    params = scenario.plant.params()
    total = duration if duration is not None else scenario.duration
    check_duration(total)
    metadata = log_metadata(scenario.name, params)
    s = scenario.sensors
    x0 = None
    if scenario.plant.initial_force > 0:
        x0 = (float(params.motor_angle(scenario.plant.initial_force)), 0.0)
    run, path = start(scenario.name, log_path, log, lambda path: start_run(
        params, controller_for(scenario, params), reference_for(scenario), x0=x0,
        model=scenario.plant.model, friction=scenario.plant.friction.simulated, integrator=scenario.plant.integrator,
        control_rate=scenario.rates.control, reference_rate=scenario.rates.reference, record_rate=scenario.log.rate,
        sensors=Sensors(s.force_noise_std, s.force_quantum, s.counts_per_revolution, s.speed_noise_std, scenario.seed),
        log_path=path, scenario=scenario.to_toml(), metadata=metadata,
        preview_every=max(1, round(scenario.log.rate / scenario.log.preview_rate)),
        channels=[c for c in scenario.log.channels if c != "time"],
    ))  # fmt: skip
    period = params.current_loop_period
    collected: list[dict[str, np.ndarray]] = []

    def collect(columns: dict[str, np.ndarray]) -> None:
        if len(collected) * CHUNK_SECONDS < 60.0:
            collected.append(columns)  # metrics from the first minute; memory stays bounded

    started = time.perf_counter()
    done, interrupted = advance_in_chunks(run, total, period, CHUNK_SECONDS, collect, rerun=rerun, progress=progress)
    wall = time.perf_counter() - started
    figures = _figures(scenario, collected) if collected else {}
    return ScenarioRun(scenario, path, done * period, wall, interrupted, figures)


def _figures(scenario: Scenario, chunks: list[dict[str, np.ndarray]]) -> dict[str, float]:
    c = {k: np.concatenate([ch[k] for ch in chunks]) for k in chunks[0]}
    t, force, ref = c["time"], c["clamp_force"], c["clamp_force_reference"]
    out = {
        "energy_J": metrics.energy(t, c["voltage"], c["current"]) if np.all(np.isfinite(c["voltage"])) else float("nan"),
        "peak_speed_rad/s": float(np.max(np.abs(c["motor_speed"]))),
        "peak_torque_Nm": float(np.max(np.abs(c["torque_reference"]))),
    }
    r = scenario.reference
    if r.kind == "step" and r.target != r.initial and t.size > 2:
        m = metrics.step_metrics(t, force, r.initial, r.target, start=r.at, torque=c["torque_reference"])
        out.update({
            "rise_ms": 1e3 * m.rise_time, "overshoot_%": 100 * m.overshoot,
            "ss_error_%": 100 * m.steady_state_error, "hold_chatter_/s": m.hold_chatter_rate,
        })  # fmt: skip
    elif np.mean(ref) > 0 and t.size > 2:
        keep = t >= min(0.5, t[-1] / 2)  # after the start-up transient
        out["nIAE_%"] = metrics.niae(t[keep], ref[keep], force[keep])
        out["max_error_N"] = float(np.max(np.abs(force - ref)[keep]))
    return out
