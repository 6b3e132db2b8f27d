"""ASAM MDF 3/4 recordings through asammdf (the optional extra ``embcore[recordings]``): each
channel group's master channel as its time, conversions applied (value-to-text tables read as
their numbers), all mapped channels in one ``MDF.select``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from embcore.errors import RecordingError

from .sources import RawChannel, Source

__all__ = ["open_mdf"]


def open_mdf(path: str) -> Source:
    """An MDF file, kept open until the source is closed."""
    try:
        from asammdf import MDF
    except ImportError:
        raise RecordingError(f"recording {path!r} is ASAM MDF; reading it needs asammdf: pip install 'embcore[recordings]'") from None
    handle = open(path, "rb")  # noqa: SIM115 (closed by Source.close, or here on failure)
    try:
        mdf = MDF(handle)
    except Exception as error:  # asammdf raises bare Exceptions on damaged files
        handle.close()
        raise RecordingError(f"recording {path!r}: not a readable MDF file ({error})") from None
    masters = {g: i for g, i in mdf.masters_db.items()}
    names = []
    for g, group in enumerate(mdf.groups):
        for i, channel in enumerate(getattr(group, "channels")):
            if masters.get(g) != i:  # MDF 3 keeps the unit in the conversion block
                unit = channel.unit or getattr(channel.conversion, "unit", "") or ""
                names.append((channel.name, unit, g))

    def read_many(found: Sequence[tuple[str, str, int | None]]) -> list[RawChannel]:
        signals = mdf.select([(name, group or 0) for name, _, group in found], copy_master=False, ignore_value2text_conversions=True)
        return [RawChannel(name, np.asarray(s.timestamps, dtype=np.float64), np.asarray(s.samples, dtype=np.float64), s.unit or "", group)
                for (name, _, group), s in zip(found, signals)]  # fmt: skip

    def close() -> None:
        mdf.close()
        handle.close()

    meta = {"format": "mdf", "mdf.version": str(mdf.version), "start_time": str(mdf.header.start_time)}
    return Source(path, "mdf", names, meta, None, close, read_many)


