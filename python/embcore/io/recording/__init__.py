"""Rig recordings in: ASAM MDF, CSV/TSV, parquet and MCAP files mapped onto embcore's channels.

:func:`read_recording` reads a recording through a :class:`ChannelMap` (TOML: which recorded
channel is which embcore channel, in which unit) into one polars frame in SI units on one time
base; :func:`suggest_map` writes a starting map from the recording's own names and units;
:func:`channel_summary` lists what a recording holds.
"""

from __future__ import annotations

from .channel_map import ChannelMap, ChannelSpec, CsvOptions, load_channel_map
from .reader import ImplausibleChannelWarning, Recording, channel_summary, read_recording
from .resample import Gap
from .suggest import suggest_map
from .units import QUANTITIES

__all__ = [
    "QUANTITIES",
    "ChannelMap",
    "ChannelSpec",
    "CsvOptions",
    "Gap",
    "ImplausibleChannelWarning",
    "Recording",
    "channel_summary",
    "load_channel_map",
    "read_recording",
    "suggest_map",
]
