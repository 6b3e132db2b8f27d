"""The built-in closed-loop demo run by ``embcore run``: NTOC on the full-order EMB.

Three manoeuvres on Table 4.3 with the simplified NTOC (5.31) at 1 kHz (current loop 5 kHz):
a 0.4 → 2 kN step, a 0.4 → 20 kN step, and a 1 Hz sine of 10 ± 5 kN tracked by the general
NTOC (5.26). Scenario files and MCAP logging come with ``embcore run SCENARIO``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from embcore import metrics
from embcore.control import ClosedLoopResult, Ntoc, Sine, Step, simulate_closed_loop
from embcore.params import Params

__all__ = ["DemoRun", "run_demo"]

_START = 400.0


@dataclass(frozen=True)
class DemoRun:
    """One manoeuvre of the demo and its figures."""

    name: str
    result: ClosedLoopResult
    figures: dict[str, float]

    def line(self) -> str:
        return f"{self.name:<28}" + "  ".join(f"{k} {v:.4g}" for k, v in self.figures.items())


def _step(params: Params, target: float) -> DemoRun:
    x0 = (float(params.motor_angle(_START)), 0.0)
    r = simulate_closed_loop(params, Ntoc(params), Step(target, initial=_START), 0.4, x0=x0)
    m = metrics.step_metrics(
        r.time, r.clamp_force, _START, target, voltage=r.voltage, current=r.current,
        motor_speed=r.motor_speed, torque=r.torque_reference, hold_from=0.3,
    )
    figures = {
        "rise_ms": 1e3 * m.rise_time,
        "overshoot_%": 100 * m.overshoot,
        "ss_error_%": 100 * m.steady_state_error,
        "peak_speed_rad/s": m.peak_speed,
        "energy_J": m.energy,
        "hold_chatter_/s": m.hold_chatter_rate,
    }
    return DemoRun(f"simplified NTOC {_START / 1e3:.1f}->{target / 1e3:.0f} kN", r, figures)


def _sine(params: Params) -> DemoRun:
    r = simulate_closed_loop(params, Ntoc(params, law="general"), Sine(10e3, 5e3, 1.0), 2.0)
    keep = r.time >= 0.5
    figures = {
        "nIAE_%": metrics.niae(r.time[keep], r.clamp_force_reference[keep], r.clamp_force[keep]),
        "max_error_N": float(np.max(np.abs(r.clamp_force - r.clamp_force_reference)[keep])),
        "energy_J": metrics.energy(r.time, r.voltage, r.current),
    }
    return DemoRun("general NTOC 10±5 kN, 1 Hz", r, figures)


def run_demo(params: Params | None = None) -> tuple[list[DemoRun], float]:
    """Run the three manoeuvres; returns them and the total wall time [s]."""
    p = params if params is not None else Params.optimised()
    start = time.perf_counter()
    runs = [_step(p, 2e3), _step(p, 20e3), _sine(p)]
    return runs, time.perf_counter() - start
