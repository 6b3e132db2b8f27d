"""The channel map: which recorded channel is which embcore channel, in which unit.

A map is TOML (or the same structure as a dict)::

    [time]                 # CSV/parquet only (MDF: each group's master channel; MCAP: the
    source = "t"           # log time): the time column, and its unit (default: the
    unit = "ms"            # header's, as in "t [ms]", else s)

    [channels]             # embcore name = recorded name, or a table
    clamp_force = { source = "EMB_Fcl", unit = "kN" }
    motor_speed = { source = "nMot", unit = "1/min" }
    motor_current = { source = "Iq_act", unit = "mA", sign = -1 }
    clamp_force_reference = "EMB_FclReq"

    [resample]
    rate = 1000.0          # Hz; default: the fastest mapped channel's rate

    [csv]                  # only for CSV/TSV files
    delimiter = ";"
    decimal = ","
    header_row = 0         # lines before the header
    comment = "#"

The embcore names are those of :data:`QUANTITIES` (``motor_current`` is accepted for
``current``). A channel's ``unit`` overrides the unit the recording carries (MDF, MCAP); with
neither, the values are taken as SI. ``sign = -1`` flips a channel recorded with the opposite
convention. ``group`` picks an MDF channel group where a name occurs in several. With no
``motor_torque`` channel, the torque is ``torque_constant``·current (Kt [N·m/A], Table 3.1's by
default). Every key is checked; errors name the key path and what is allowed.
"""

from __future__ import annotations

import difflib
import math
import os
import sys

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from embcore.errors import RecordingError
from embcore.params import Params

from .units import QUANTITIES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ChannelMap", "ChannelSpec", "CsvOptions", "load_channel_map"]

_ALIASES = {"motor_current": "current"}


@dataclass(frozen=True)
class ChannelSpec:
    """One mapped channel: its name in the recording, unit, sign and (MDF) channel group."""

    source: str
    unit: str | None = None
    sign: float = 1.0
    group: int | None = None


@dataclass(frozen=True)
class CsvOptions:
    """How a CSV/TSV file is laid out (delimiter, decimal mark, lines before the header, comments)."""

    delimiter: str = ","
    decimal: str = "."
    header_row: int = 0
    comment: str | None = None


@dataclass(frozen=True)
class ChannelMap:
    """A validated channel map (see the module docstring for the TOML form)."""

    channels: Mapping[str, ChannelSpec]
    time_source: str | None = None
    time_unit: str | None = None
    rate: float | None = None
    csv: CsvOptions = field(default_factory=CsvOptions)
    torque_constant: float = field(default_factory=lambda: Params.nominal().Kt)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ChannelMap:
        """A map from its TOML structure; errors name the offending key."""
        _known(data, {"time", "channels", "resample", "csv", "torque_constant"}, "")
        time = _table(data, "time")
        _known(time, {"source", "unit"}, "time.")
        channels_table = _table(data, "channels")
        if not channels_table:
            raise RecordingError("channel map: [channels] is empty; map at least one channel, e.g. clamp_force = \"EMB_Fcl\"")
        channels = {}
        for key, entry in channels_table.items():
            name = _ALIASES.get(key, key)
            if name not in QUANTITIES:
                close = difflib.get_close_matches(key, [*QUANTITIES, *_ALIASES], n=3)
                hint = f" (did you mean {', '.join(close)}?)" if close else ""
                raise RecordingError(f"channel map: channels.{key} is not an embcore channel{hint}; allowed: {', '.join(QUANTITIES)}")
            if name in channels:
                raise RecordingError(f"channel map: channels.{key} maps {name} a second time")
            channels[name] = _channel(entry, f"channels.{key}")
        resample = _table(data, "resample")
        _known(resample, {"rate"}, "resample.")
        rate = resample.get("rate")
        if rate is not None:
            rate = _positive(rate, "resample.rate", "Hz")
        torque_constant = data.get("torque_constant")
        csv = _csv(_table(data, "csv"))
        return cls(
            channels, _string(time.get("source"), "time.source", optional=True), _string(time.get("unit"), "time.unit", optional=True),
            rate, csv,
            Params.nominal().Kt if torque_constant is None else _positive(torque_constant, "torque_constant", "N·m/A"),
        )  # fmt: skip

    @classmethod
    def from_toml(cls, text: str) -> ChannelMap:
        """A map from TOML text."""
        try:
            return cls.from_dict(tomllib.loads(text))
        except tomllib.TOMLDecodeError as error:
            raise RecordingError(f"channel map: not valid TOML ({error})") from None


def load_channel_map(path: str | os.PathLike[str]) -> ChannelMap:
    """Read and validate a channel map file (TOML)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as error:
        raise RecordingError(f"channel map {os.fspath(path)!r}: {error.strerror}") from None
    return ChannelMap.from_toml(text)


def _known(table: Mapping[str, Any], allowed: set[str], prefix: str) -> None:
    for key in table:
        if key not in allowed:
            raise RecordingError(f"channel map: unknown key {prefix}{key}; allowed: {', '.join(sorted(allowed))}")


def _table(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise RecordingError(f"channel map: {key} must be a table, not {type(value).__name__}")
    return value


def _string(value: Any, key: str, *, optional: bool = False) -> Any:
    if value is None and optional:
        return None
    if not isinstance(value, str) or not value:
        raise RecordingError(f"channel map: {key} must be a non-empty string, not {value!r}")
    return value


def _positive(value: Any, key: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise RecordingError(f"channel map: {key} = {value!r}; allowed a finite number > 0 {unit}")
    return float(value)


def _channel(entry: Any, key: str) -> ChannelSpec:
    if isinstance(entry, str):
        return ChannelSpec(_string(entry, key))
    if not isinstance(entry, Mapping):
        raise RecordingError(f"channel map: {key} must be a recorded channel's name or a table with source, unit, sign, group")
    _known(entry, {"source", "unit", "sign", "group"}, f"{key}.")
    if "source" not in entry:
        raise RecordingError(f"channel map: {key} needs source, the channel's name in the recording")
    sign = entry.get("sign", 1)
    if sign not in (1, -1) or isinstance(sign, bool):
        raise RecordingError(f"channel map: {key}.sign = {sign!r}; allowed 1 or -1")
    group = entry.get("group")
    if group is not None and (isinstance(group, bool) or not isinstance(group, int) or group < 0):
        raise RecordingError(f"channel map: {key}.group = {group!r}; allowed an MDF channel-group index ≥ 0")
    unit = entry.get("unit")
    if unit is not None and not isinstance(unit, str):
        raise RecordingError(f"channel map: {key}.unit must be a string such as \"kN\", not {unit!r}")
    return ChannelSpec(_string(entry["source"], f"{key}.source"), unit, float(sign), group)


def _csv(table: Mapping[str, Any]) -> CsvOptions:
    _known(table, {"delimiter", "decimal", "header_row", "comment"}, "csv.")
    delimiter = table.get("delimiter", ",")
    if not isinstance(delimiter, str) or len(delimiter) != 1:
        raise RecordingError(f"channel map: csv.delimiter = {delimiter!r}; allowed one character (\"\\t\" for TSV)")
    decimal = table.get("decimal", ".")
    if decimal not in (".", ","):
        raise RecordingError(f"channel map: csv.decimal = {decimal!r}; allowed \".\" or \",\"")
    if decimal == delimiter:
        raise RecordingError("channel map: csv.decimal and csv.delimiter are the same character")
    header_row = table.get("header_row", 0)
    if isinstance(header_row, bool) or not isinstance(header_row, int) or header_row < 0:
        raise RecordingError(f"channel map: csv.header_row = {header_row!r}; allowed a line count ≥ 0")
    comment = table.get("comment")
    if comment is not None and (not isinstance(comment, str) or not comment):
        raise RecordingError(f"channel map: csv.comment = {comment!r}; allowed a non-empty prefix such as \"#\"")
    return CsvOptions(delimiter, decimal, header_row, comment)
