"""The built-in demo: an open-loop clamp / hold / release manoeuvre on the full-order model."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from embcore.params import Params
from embcore.plant import OpenLoopResult, simulate_open_loop

__all__ = ["DemoSummary", "clamp_hold_release"]

_DT = 1e-3


@dataclass(frozen=True)
class DemoSummary:
    """What the demo manoeuvre shows, in SI units."""

    contact_time: float
    peak_force: float
    hold_duration: float
    held_force_drift: float
    release_time: float
    max_voltage: float
    max_speed: float
    wall_time: float
    simulated_time: float

    def lines(self) -> list[str]:
        """Human-readable summary lines."""
        return [
            f"pads touch the disc after       {1e3 * self.contact_time:7.1f} ms",
            f"peak clamp force                {self.peak_force:9.1f} N",
            f"held at Tm = 0 for {1e3 * self.hold_duration:5.0f} ms, drift {self.held_force_drift:9.2e} N (self-locking)",
            f"force released to 0 N at        {1e3 * self.release_time:7.1f} ms",
            f"max |vq| / max |omega|          {self.max_voltage:7.2f} V / {self.max_speed:.1f} rad/s",
            f"simulated {self.simulated_time:.2f} s in {1e3 * self.wall_time:.2f} ms "
            f"({self.simulated_time / self.wall_time:,.0f}x real time)",
        ]


def manoeuvre() -> np.ndarray:
    """Torque reference [N·m] at 1 kHz: apply, brake the motor, hold at zero torque, release."""
    return np.concatenate(
        [np.full(45, 3.0), np.full(12, -3.0), np.zeros(300), np.full(60, -1.5), np.zeros(100)]
    )


def clamp_hold_release(params: Params | None = None) -> tuple[OpenLoopResult, DemoSummary]:
    """Run the demo from the air gap (θ = −2 rad) and summarise it."""
    params = params or Params.optimised()
    torque = manoeuvre()
    start = time.perf_counter()
    result = simulate_open_loop(params, torque, _DT, x0=[-2.0, 0.0])
    wall = time.perf_counter() - start
    force = result.clamp_force
    zero_torque_end = 357
    stopped = np.flatnonzero(result.motor_speed[57:zero_torque_end] == 0.0)
    hold_start = 57 + int(stopped[0]) if stopped.size else zero_torque_end - 1
    in_contact = np.flatnonzero(force > 0.0)
    released = np.flatnonzero((force == 0.0) & (np.arange(force.size) > zero_torque_end))
    voltage = result.voltage if result.voltage is not None else np.zeros(1)
    summary = DemoSummary(
        contact_time=float(result.time[in_contact[0]]),
        peak_force=float(force.max()),
        hold_duration=float(result.time[zero_torque_end] - result.time[hold_start]),
        held_force_drift=float(np.ptp(force[hold_start:zero_torque_end])),
        release_time=float(result.time[released[0]]) if released.size else float("nan"),
        max_voltage=float(np.max(np.abs(voltage))),
        max_speed=float(np.max(np.abs(result.motor_speed))),
        wall_time=wall,
        simulated_time=float(result.time[-1]),
    )
    return result, summary
