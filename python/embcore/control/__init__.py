"""Clamp-force control (Ch. 5)."""

from __future__ import annotations

from embcore.control.time_optimal import Ramp, TimeOptimalResult, time_optimal

__all__ = ["Ramp", "TimeOptimalResult", "time_optimal"]
