"""An opened recording (:class:`Source`): the channels it holds, each read as a
:class:`RawChannel` with its own time base and unit. The readers of the formats are
``mdf.py``, ``tables.py`` (CSV/TSV, parquet) and ``messages.py`` (MCAP); ``formats.py`` picks one
by the file's first bytes.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from embcore.errors import RecordingError

from .channel_map import ChannelSpec

__all__ = ["MCAP_MAGIC", "RawChannel", "Source", "is_embcore_log"]

FloatArray = NDArray[np.float64]

MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class RawChannel:
    """One recorded channel: its name, sample times [s] from the recording's clock, values, unit."""

    name: str
    time: FloatArray
    values: FloatArray
    unit: str = ""
    group: int | None = None


@dataclass
class Source:
    """An opened recording: its format, the channels it holds (name, unit, group) and metadata."""

    path: str
    format: str
    names: Sequence[tuple[str, str, int | None]]
    metadata: dict[str, str] = field(default_factory=dict)
    _read: Any = None
    _close: Any = None
    _read_many: Any = None
    #: Other names a channel answers to (a CSV header "EMB_Fcl [kN]" for EMB_Fcl).
    aliases: dict[str, str] = field(default_factory=dict)

    def close(self) -> None:
        """Release the file (MDF keeps it open while channels are read)."""
        if self._close is not None:
            self._close()
            self._close = None

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def read(self, spec: ChannelSpec, time_unit_factor: float = 1.0) -> RawChannel:
        """The channel ``spec`` names; errors name the close matches when it is missing."""
        return self.read_all([spec], time_unit_factor)[0]

    def read_all(self, specs: Sequence[ChannelSpec], time_unit_factor: float = 1.0) -> list[RawChannel]:
        """The channels ``specs`` name, in one pass where the format allows (MDF: one read of
        each channel group, the groups' time arrays shared between their channels)."""
        found = [self._resolve(spec) for spec in specs]
        raws: list[RawChannel] = self._read_many(found) if self._read_many is not None else [self._read(n, g) for n, _, g in found]
        scaled: dict[int, FloatArray] = {}
        out = []
        for raw in raws:
            time = raw.time if time_unit_factor == 1.0 else scaled.setdefault(id(raw.time), raw.time * time_unit_factor)
            out.append(RawChannel(raw.name, time, raw.values, raw.unit, raw.group))
        return out

    def _resolve(self, spec: ChannelSpec) -> tuple[str, str, int | None]:
        wanted = self.aliases.get(spec.source, spec.source)
        matches = [(n, u, g) for n, u, g in self.names if n == wanted and (spec.group is None or g == spec.group)]
        if not matches:
            close = difflib.get_close_matches(spec.source, sorted({n for n, _, _ in self.names}), n=4, cutoff=0.5)
            hint = f"; close matches: {', '.join(close)}" if close else ""
            raise RecordingError(f"recording {self.path!r} has no channel {spec.source!r}"
                                 f"{'' if spec.group is None else f' in group {spec.group}'}{hint}")  # fmt: skip
        if len(matches) > 1:
            groups = ", ".join(str(g) for _, _, g in matches)
            raise RecordingError(f"recording {self.path!r}: channel {spec.source!r} is in groups {groups}; choose one with group = N in the map")
        return matches[0]


def is_embcore_log(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is an embcore MCAP log — complete, killed or damaged (its header names
    the embcore writer, or is itself unreadable) — rather than someone else's recording."""
    from mcap.records import Header
    from mcap.stream_reader import StreamReader

    try:
        with open(path, "rb") as f:
            if f.read(8) != MCAP_MAGIC:
                return False
            f.seek(0)
            header = next(iter(StreamReader(f).records), None)
    except OSError:
        return False
    except Exception:  # damaged right after the magic: embcore's log reader reports how
        return True
    return not isinstance(header, Header) or header.library.startswith("embcore")
