"""Which reader a recording needs, recognised by its first bytes (not its extension)."""

from __future__ import annotations

import os

from embcore.errors import RecordingError

from .channel_map import CsvOptions
from .messages import open_mcap
from .mdf import open_mdf
from .sources import MCAP_MAGIC, Source
from .tables import open_csv, open_parquet

__all__ = ["open_source"]

_MDF_MAGIC = (b"MDF     ", b"UnFinMF ")
_PARQUET_MAGIC = b"PAR1"


def open_source(path: str | os.PathLike[str], csv: CsvOptions, time_source: str | None = None) -> Source:
    """Open a recording, its format recognised by its first bytes (not its extension)."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            head = f.read(8)
    except OSError as error:
        raise RecordingError(f"recording {name!r}: {error.strerror}") from None
    if not head:
        raise RecordingError(f"recording {name!r} is empty")
    if head in _MDF_MAGIC:
        return open_mdf(name)
    if head == MCAP_MAGIC:
        return open_mcap(name)
    if head[:4] == _PARQUET_MAGIC:
        return open_parquet(name, time_source)
    return open_csv(name, csv, time_source)
