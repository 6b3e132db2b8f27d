"""CSV/TSV and parquet recordings: one time column, every other column a channel.

Headers may carry the unit, ``EMB_Fcl [kN]`` or ``EMB_Fcl (kN)``; the channel is then
``EMB_Fcl`` (the full header is accepted too). A time column is the map's ``[time] source``, or
one named time, t, timestamp(s) or Zeit; its unit is the map's ``[time] unit``, else the header's,
else seconds; a datetime or duration column is converted to seconds from its first value. Each
channel keeps only its own filled rows: an empty cell is a missing sample (a gap where there
are several in a row), never a value.
"""

from __future__ import annotations

import difflib
import re
from typing import Any

import numpy as np

from embcore.errors import RecordingError

from .channel_map import CsvOptions
from .sources import FloatArray, RawChannel, Source

__all__ = ["open_csv", "open_parquet"]

_UNIT_IN_HEADER = re.compile(r"^(.*?)\s*[\[(]([^\])]*)[\])]\s*$")
_TIME_COLUMNS = ("time", "t", "timestamp", "timestamps", "zeit")


def open_csv(path: str, options: CsvOptions, time_source: str | None) -> Source:
    """A CSV/TSV file laid out as ``options`` say."""
    import polars as pl

    try:
        frame = pl.read_csv(path, separator=options.delimiter, decimal_comma=options.decimal == ",", skip_rows=options.header_row,
                            comment_prefix=options.comment, infer_schema_length=None)  # fmt: skip
    except (pl.exceptions.PolarsError, UnicodeDecodeError, OSError) as error:
        raise RecordingError(f"recording {path!r}: not readable as CSV with delimiter {options.delimiter!r} "
                             f"and decimal {options.decimal!r} ({str(error).splitlines()[0]})") from None  # fmt: skip
    return _table(path, "csv", frame, time_source)


def open_parquet(path: str, time_source: str | None) -> Source:
    """A parquet file."""
    import polars as pl

    try:
        frame = pl.read_parquet(path)
    except (pl.exceptions.PolarsError, OSError) as error:
        raise RecordingError(f"recording {path!r}: not a readable parquet file ({str(error).splitlines()[0]})") from None
    return _table(path, "parquet", frame, time_source)


def split_header(header: str) -> tuple[str, str]:
    """(name, unit) of a header "name [unit]" or "name (unit)"; the unit is "" without one."""
    match = _UNIT_IN_HEADER.match(header)
    return (match.group(1), match.group(2)) if match else (header, "")


def _time_column(path: str, kind: str, frame: Any, time_source: str | None) -> tuple[str, FloatArray, str]:
    """(column, time, unit written in its header, "s" for a temporal column)."""
    import polars as pl

    columns = list(frame.columns)
    if time_source is None:
        time_source = next((c for c in columns if split_header(c)[0].lower() in _TIME_COLUMNS), None)
        if time_source is None:
            raise RecordingError(f"recording {path!r} ({kind}) has no time column ({', '.join(_TIME_COLUMNS[:3])}); "
                                 f"name it in the map: [time] source = \"...\"; columns: {', '.join(columns[:12])}")  # fmt: skip
    elif time_source not in columns:
        close = difflib.get_close_matches(time_source, columns, n=3, cutoff=0.5)
        raise RecordingError(f"recording {path!r} has no time column {time_source!r}" + (f"; close matches: {', '.join(close)}" if close else ""))
    column = frame[time_source]
    if column.dtype.is_temporal():
        seconds = column if isinstance(column.dtype, pl.Duration) else column - column[0]
        return time_source, seconds.dt.total_nanoseconds().cast(pl.Float64).to_numpy() * 1e-9, "s"
    return time_source, _numeric(path, frame, time_source), split_header(time_source)[1]


def _numeric(path: str, frame: Any, column: str) -> FloatArray:
    import polars as pl

    try:
        return np.asarray(frame[column].cast(pl.Float64, strict=True).to_numpy(), dtype=np.float64)
    except pl.exceptions.PolarsError:
        raise RecordingError(f"recording {path!r}: column {column!r} is not numeric ({frame[column].dtype})") from None


def _table(path: str, kind: str, frame: Any, time_source: str | None) -> Source:
    time_column, time, time_unit = _time_column(path, kind, frame, time_source)
    names: list[tuple[str, str, int | None]] = []
    headers: dict[str, tuple[str, str]] = {}
    aliases: dict[str, str] = {}
    for column in frame.columns:
        if column == time_column:
            continue
        name, unit = split_header(column)
        if name in headers:
            raise RecordingError(f"recording {path!r}: columns {headers[name][0]!r} and {column!r} are both channel {name!r}")
        headers[name] = (column, unit)
        names.append((name, unit, None))
        aliases[column] = name

    def read(name: str, group: int | None) -> RawChannel:
        column, unit = headers[name]
        values = _numeric(path, frame, column)
        filled = np.isfinite(values) & np.isfinite(time)
        return RawChannel(name, time[filled] if not filled.all() else time, values[filled] if not filled.all() else values, unit)

    meta = {"format": kind, "time_column": time_column, "time_unit": time_unit}
    return Source(path, kind, names, meta, read, aliases=aliases)
