"""MCAP recordings: embcore's own logs (the Rust reader), and anyone else's with JSON or protobuf
messages (schema in the file), one channel per numeric field path, ``/topic.field.sub``.

Only the topics a map names are decoded when channels are read; listing the channels decodes
one message per topic. A topic whose encoding has no decoder here (ROS 2 CDR, say) is listed in
the metadata as not decodable and otherwise skipped. Times are the messages' log times,
counted in integer nanoseconds from the first message before they become seconds, so an epoch
clock keeps its sub-microsecond resolution.
"""

from __future__ import annotations

import json
from array import array
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from mcap.decoder import DecoderFactory as McapDecoderFactory

from embcore.errors import RecordingError

from .sources import FloatArray, RawChannel, Source, is_embcore_log

__all__ = ["open_mcap"]


class _JsonDecoderFactory(McapDecoderFactory):
    """The ``mcap`` decoder interface for JSON messages (schemaless or jsonschema)."""

    def decoder_for(self, message_encoding: str, schema: Any) -> Any:
        if message_encoding != "json":
            return None
        return lambda data: json.loads(data)


def _factories() -> list[McapDecoderFactory]:
    from mcap_protobuf.decoder import DecoderFactory

    return [DecoderFactory(), _JsonDecoderFactory()]


def _protobuf_fields(message: Any) -> Iterator[tuple[str, Any]]:
    """A protobuf message's singular fields: scalars without presence always, zeros included
    (proto3 stores no default, but 0 N is a measurement); fields with presence (``optional``,
    ``oneof`` members, sub-messages) only where set."""
    for f in message.DESCRIPTOR.fields:
        if f.is_repeated:
            continue
        if (f.message_type is not None or f.has_presence) and not message.HasField(f.name):
            continue
        yield f.name, getattr(message, f.name)


def _flatten(message: Any, prefix: str) -> Iterator[tuple[str, float]]:
    """(field path, value) of every number in a decoded message (dict or protobuf)."""
    if isinstance(message, Mapping):
        items: Any = message.items()
    elif hasattr(message, "DESCRIPTOR"):
        items = _protobuf_fields(message)
    else:
        return
    for key, value in items:
        path = f"{prefix}.{key}"
        if isinstance(value, (bool, int, float)):
            yield path, float(value)
        else:
            yield from _flatten(value, path)


def _decodable_topics(path: str) -> tuple[list[str], list[str], int | None]:
    """(topics a decoder here reads, topics none does, the first message's log time [ns])."""
    from mcap.reader import make_reader

    factories = _factories()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is not None:
            channels = list(summary.channels.values())
            schemas = summary.schemas
            first = summary.statistics.message_start_time if summary.statistics is not None else None
        else:
            seen: dict[int, Any] = {}
            schemas, first = {}, None
            for schema, channel, message in reader.iter_messages():
                seen.setdefault(channel.id, channel)
                if schema is not None:
                    schemas[schema.id] = schema
                first = message.log_time if first is None else min(first, message.log_time)
            channels = list(seen.values())
    good: list[str] = []
    bad: list[str] = []
    for channel in channels:
        schema = schemas.get(channel.schema_id)
        ok = any(factory.decoder_for(channel.message_encoding, schema) is not None for factory in factories)
        (good if ok else bad).append(channel.topic)
    return sorted(set(good)), sorted(set(bad)), first


def _series(path: str, topics: Sequence[str], start: int, first_only: bool) -> dict[str, tuple[array[int], array[float]]]:
    """Field path → (log times [ns from ``start``], values) of the messages on ``topics``."""
    from mcap.reader import make_reader

    series: dict[str, tuple[array[int], array[float]]] = {}
    done: set[str] = set()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=_factories())
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=list(topics)):
            if first_only:
                if channel.topic in done:
                    continue
                done.add(channel.topic)
            stamp = message.log_time - start
            for name, value in _flatten(decoded, channel.topic):
                times, values = series.setdefault(name, (array("q"), array("d")))
                times.append(stamp)
                values.append(value)
    return series


def open_mcap(path: str) -> Source:
    """An MCAP recording: embcore's log, or field paths of JSON/protobuf messages."""
    if is_embcore_log(path):
        return _embcore_log(path)
    try:
        good, bad, first = _decodable_topics(path)
        start = first or 0
        listing = _series(path, good, start, first_only=True)
    except Exception as error:  # the mcap package raises its own, struct and decoder errors on damage
        raise RecordingError(f"recording {path!r}: not a readable MCAP file, or its messages cannot be decoded ({error})") from None
    names = [(n, "", None) for n in listing]
    topic_of = {n: n.split(".", 1)[0] for n in listing}

    def read_many(found: Sequence[tuple[str, str, int | None]]) -> list[RawChannel]:
        topics = sorted({topic_of[name] for name, _, _ in found})
        try:
            series = _series(path, topics, start, first_only=False)
        except Exception as error:
            raise RecordingError(f"recording {path!r}: cannot decode topics {', '.join(topics)} ({error})") from None
        out = []
        shared: dict[str, list[FloatArray]] = {}  # per topic: the distinct time arrays of its fields
        for name, _, _ in found:
            stamps, values = series[name]
            time = np.frombuffer(stamps, dtype=np.int64).astype(np.float64) * 1e-9
            known = shared.setdefault(topic_of[name], [])
            same = next((t for t in known if t.size == time.size and np.array_equal(t, time)), None)
            if same is None:
                known.append(time)
            out.append(RawChannel(name, time if same is None else same, np.frombuffer(values, dtype=np.float64).copy()))
        return out

    meta = {"format": "mcap", "start_time_ns": str(start)}
    if bad:
        meta["not_decodable"] = ", ".join(bad)
    return Source(path, "mcap", names, meta, None, _read_many=read_many)


def _embcore_log(path: str) -> Source:
    from embcore.io.mcap import log_info, read_log

    info = log_info(path)
    frame = read_log(path)
    names = [(c, "", None) for c in frame.columns if c != "time"]

    def read(name: str, group: int | None) -> RawChannel:
        return RawChannel(name, frame["time"].to_numpy(), frame[name].to_numpy())

    return Source(path, "embcore", names, {"format": "embcore", **info.metadata}, read)
