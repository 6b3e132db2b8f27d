"""``read_recording``: a rig recording, through its channel map, as embcore channels in SI units
on one time base."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from embcore.errors import RecordingError
from embcore.params import Params

from .channel_map import ChannelMap, ChannelSpec, CsvOptions, load_channel_map
from .resample import Gap, check_time, gaps, median_rate, nice_rate, on_time_base
from .formats import open_source
from .sources import Source, is_embcore_log
from .units import QUANTITIES, conversion, seconds_per

if TYPE_CHECKING:
    import polars as pl

__all__ = ["ImplausibleChannelWarning", "Recording", "channel_summary", "read_recording"]


class ImplausibleChannelWarning(UserWarning):
    """A channel's magnitude suggests a unit slip (e.g. a force logged in N but mapped as kN)."""


@dataclass(frozen=True)
class Recording:
    """A recording as embcore channels.

    Attributes
    ----------
    frame : polars.DataFrame
        ``time`` [s] from 0, then one column per mapped channel in SI units (NaN inside gaps).
    format : str
        ``mdf``, ``csv``, ``parquet``, ``mcap`` or ``embcore``.
    rates : dict
        Each mapped channel's own rate [Hz] before resampling.
    rate : float
        The rate of ``frame`` [Hz].
    gaps : list of Gap
        Stretches where a channel misses at least two samples (left NaN in ``frame``).
    metadata : dict
        The source's metadata, the file, and where each channel came from.
    """

    frame: pl.DataFrame
    format: str
    rates: dict[str, float]
    rate: float
    gaps: list[Gap] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)


def _plausibility(name: str, source: str, values: np.ndarray, params: Params) -> None:
    """Warn where a force exceeds 3·Fcl_max, or an angle 3× that of Fcl_max: a likely unit slip."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return
    limit = 3.0 * params.Fcl_max
    if name in ("clamp_force", "clamp_force_reference"):
        peak = float(np.max(np.abs(finite)))
        if peak > limit:
            warnings.warn(f"channel {name} ({source}) reaches {peak:.4g} N, over 3× Fcl_max = {limit:.4g} N: "
                          f"is its unit right (kN read as N gives 1000×)?", ImplausibleChannelWarning, stacklevel=3)  # fmt: skip
    elif name == "motor_angle":
        peak = float(np.max(np.abs(finite)))
        full = float(params.motor_angle(params.Fcl_max))  # the angle of Fcl_max; 3× it implies far more than 3× the force
        if peak > 3.0 * full:
            warnings.warn(f"channel motor_angle ({source}) reaches {peak:.4g} rad, over 3× the {full:.3g} rad of Fcl_max: "
                          f"it implies a force far above 3× Fcl_max; is it in degrees or turns?",
                          ImplausibleChannelWarning, stacklevel=3)  # fmt: skip


def read_recording(
    path: str | os.PathLike[str],
    mapping: ChannelMap | str | os.PathLike[str] | None = None,
    *,
    params: Params | None = None,
) -> Recording:
    """Read a rig recording into embcore's channels.

    Parameters
    ----------
    path : path-like
        MDF 3/4, CSV/TSV, parquet or MCAP; the format is recognised by content.
    mapping : ChannelMap or path-like, optional
        The channel map (a :class:`ChannelMap` or a TOML file). Optional only for embcore's own
        logs, whose channels already have embcore's names.
    params : Params, optional
        For the plausibility checks (Fcl_max and the stiffness curve): Table 3.1's by default.

    Returns
    -------
    Recording

    Raises
    ------
    RecordingError
        Unreadable file or map, a mapped channel missing (the message names close matches), a
        unit that is not the channel's quantity, time that repeats or goes backwards, channels
        with no common span.

    Warns
    -----
    ImplausibleChannelWarning
        A force above 3·Fcl_max, or an angle over 3× that of Fcl_max.
    """
    cmap = load_channel_map(mapping) if isinstance(mapping, (str, os.PathLike)) else mapping
    if cmap is None and os.path.exists(path) and not is_embcore_log(path):
        raise RecordingError(f"recording {os.fspath(path)!r} needs a channel map (--map); "
                             f"`embcore map suggest {os.fspath(path)}` prints a starting one")  # fmt: skip
    csv = cmap.csv if cmap is not None else CsvOptions()
    with open_source(path, csv, cmap.time_source if cmap is not None else None) as source:
        if cmap is not None and (cmap.time_source, cmap.time_unit) != (None, None) and source.format not in ("csv", "parquet"):
            raise RecordingError(f"channel map: time.source and time.unit apply to CSV and parquet; {source.format} recordings "
                                 "keep their own clock (MDF: each group's master channel, in s; MCAP: the log time)")  # fmt: skip
        return _read(source, path, cmap, params)


def _read(source: Source, path: str | os.PathLike[str], cmap: ChannelMap | None, params: Params | None) -> Recording:
    import polars as pl

    if cmap is None:
        cmap = ChannelMap.from_dict({"channels": {n: n for n, _, _ in source.names if n in QUANTITIES}})
    time_factor = _time_factor(source, cmap.time_unit)
    p = params if params is not None else Params.nominal()
    channels, metadata = {}, dict(source.metadata)
    metadata["file"] = os.path.basename(os.fspath(path))
    checked: set[int] = set()
    for (name, spec), raw in zip(cmap.channels.items(), source.read_all(list(cmap.channels.values()), time_factor)):
        if id(raw.time) not in checked:
            check_time(f"{name} ({spec.source})", raw.time)
            checked.add(id(raw.time))
        unit = spec.unit if spec.unit is not None else raw.unit
        factor, offset = conversion(unit, name, f"{spec.source}")
        values = raw.values * (spec.sign * factor)  # a new array: the resampling may write NaN into it
        if offset:
            values += spec.sign * offset
        _plausibility(name, spec.source, values, p)
        channels[name] = (raw.time, values)
        metadata[f"channel.{name}"] = f"{spec.source} [{unit or 'SI'}]" + (" ×(−1)" if spec.sign < 0 else "")
    time, columns, holes, rates = on_time_base(channels, cmap.rate)
    if "motor_torque" not in columns and "current" in columns:
        columns["motor_torque"] = cmap.torque_constant * columns["current"]
        metadata["channel.motor_torque"] = f"torque_constant·current, Kt = {cmap.torque_constant:g} N·m/A"
    for g in holes:
        warnings.warn(f"channel {g.channel}: no samples from {g.start:.6g} s to {g.end:.6g} s ({g.duration:.3g} s); left NaN",
                      RuntimeWarning, stacklevel=2)  # fmt: skip
    frame = pl.DataFrame({"time": time, **columns})
    return Recording(frame, source.format, rates, float(cmap.rate or nice_rate(max(rates.values()))), holes, metadata)


def channel_summary(
    path: str | os.PathLike[str], csv: CsvOptions | None = None, time_source: str | None = None, time_unit: str | None = None
) -> tuple[Source, list[dict[str, Any]]]:
    """Every channel of a recording: name, unit, group, rate [Hz], samples, start and end [s], gaps."""
    with open_source(path, csv or CsvOptions(), time_source) as source:
        return source, _summary_rows(source, _time_factor(source, time_unit))


def _time_factor(source: Source, time_unit: str | None) -> float:
    """Seconds per unit of a CSV/parquet time column: the map's unit, else its header's, else s
    (MDF and MCAP clocks are in seconds)."""
    if source.format not in ("csv", "parquet"):
        return 1.0
    unit = time_unit or source.metadata.get("time_unit") or "s"
    return seconds_per(unit, f"time column {source.metadata.get('time_column', '')!r}")


def _summary_rows(source: Source, time_factor: float) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    listed = list(dict.fromkeys((name, unit, group) for name, unit, group in source.names))
    raws = source.read_all([ChannelSpec(name, group=group) for name, _, group in listed], time_factor)  # one pass
    for (name, unit, group), raw in zip(listed, raws):
        t = raw.time
        ok = t.size >= 2 and bool(np.all(np.diff(t) > 0))
        rows.append({"name": name, "unit": unit, "group": group, "samples": int(t.size),
                     "rate": median_rate(t) if ok else float("nan"), "start": float(t[0]) if t.size else float("nan"),
                     "end": float(t[-1]) if t.size else float("nan"), "gaps": len(gaps(name, t)) if ok else -1})  # fmt: skip
    return rows
