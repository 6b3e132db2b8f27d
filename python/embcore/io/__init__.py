"""Run logs: MCAP (written in Rust while a run goes) and rerun; rig recordings in
(:mod:`embcore.io.recording`)."""

from __future__ import annotations

from .mcap import LogInfo, RecoveredLog, log_info, read_log, recover_log
from .recording import ChannelMap, Recording, load_channel_map, read_recording, suggest_map

__all__ = ["ChannelMap", "LogInfo", "Recording", "RecoveredLog", "load_channel_map", "log_info", "read_log", "read_recording",
           "recover_log", "suggest_map"]
