"""Clamp-force reference profiles (value, rate and acceleration are evaluated in Rust)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["Reference", "Step", "Ramp", "Triangle", "Sine", "Piecewise", "Samples"]


@dataclass(frozen=True)
class Step:
    """``initial`` [N] before ``at`` [s], ``target`` [N] from then on."""

    target: float
    initial: float = 0.0
    at: float = 0.0

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {"kind": "step", "initial": self.initial, "target": self.target, "at": self.at}


@dataclass(frozen=True)
class Ramp:
    """From ``initial`` at time ``at``, change at ``slope`` [N/s] until ``target``."""

    target: float
    slope: float
    initial: float = 0.0
    at: float = 0.0

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {"kind": "ramp", "initial": self.initial, "target": self.target, "at": self.at, "slope": self.slope}


@dataclass(frozen=True)
class Triangle:
    """Triangle between ``low`` and ``high`` [N] at ``frequency`` [Hz], starting at ``low``."""

    low: float
    high: float
    frequency: float

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {"kind": "triangle", "low": self.low, "high": self.high, "frequency": self.frequency}


@dataclass(frozen=True)
class Sine:
    """``mean + amplitude·sin(2π·frequency·t + phase)`` [N]."""

    mean: float
    amplitude: float
    frequency: float
    phase: float = 0.0

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {
            "kind": "sine",
            "mean": self.mean,
            "amplitude": self.amplitude,
            "frequency": self.frequency,
            "phase": self.phase,
        }


@dataclass(frozen=True)
class Piecewise:
    """Linear through (``times`` [s], ``values`` [N]), held outside."""

    times: Sequence[float]
    values: Sequence[float]

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {"kind": "piecewise", "times": list(self.times), "values": list(self.values)}


@dataclass(frozen=True)
class Samples:
    """An arbitrary array of forces [N], each held for ``dt`` [s]."""

    values: Sequence[float]
    dt: float

    def to_dict(self) -> dict[str, object]:
        """The reference as a scenario table (``kind`` and its fields)."""
        return {"kind": "samples", "dt": self.dt, "values": [float(v) for v in self.values]}


Reference = Step | Ramp | Triangle | Sine | Piecewise | Samples
