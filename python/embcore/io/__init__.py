"""Run logs: MCAP (written in Rust while a run goes) and rerun."""

from __future__ import annotations

from .mcap import LogInfo, RecoveredLog, log_info, read_log, recover_log

__all__ = ["LogInfo", "RecoveredLog", "log_info", "read_log", "recover_log"]
