"""Run logs: MCAP (written in Rust while a run goes) and rerun."""

from __future__ import annotations

from .mcap import LogInfo, log_info, read_log

__all__ = ["LogInfo", "log_info", "read_log"]
