"""A starting channel map from a recording's channel names and units (``embcore map suggest``).

Each recorded channel whose unit pint reads is matched to the embcore channels of the same
quantity (a channel without a unit, by the words of its name: force, torque, speed, …); among several (a force: clamp_force or its reference), words in the name decide
(``req``, ``ref``, ``soll``, ``set``, ``cmd``: the reference or command; ``wheel``, ``rad``:
the wheel). The first candidate per embcore channel is mapped, every other recorded channel is
listed as a comment, so the engineer edits rather than writes.
"""

from __future__ import annotations

import json
import os
import re
from typing import Any

from embcore.errors import RecordingError
from embcore.params import Params

from .channel_map import CsvOptions
from .reader import channel_summary
from .sources import Source
from .units import NO_UNIT, QUANTITIES, conversion

__all__ = ["suggest_map"]

_COMMAND = re.compile(r"req|ref|soll|set|cmd|dem|target", re.IGNORECASE)
_WHEEL = re.compile(r"wheel|whl|rad(?!/)|disc|disk", re.IGNORECASE)
_ANGLE_WORD = re.compile(r"ang|pos|phi|theta", re.IGNORECASE)


#: Words of a channel name that say what it is, for channels recorded without a unit.
_WORDS = (
    (re.compile(r"force|fcl|clamp", re.IGNORECASE), ("clamp_force", "clamp_force_reference")),
    (re.compile(r"torque|tq|trq", re.IGNORECASE), ("motor_torque", "torque_reference", "brake_torque")),
    (re.compile(r"speed|omega|nmot|rpm|vel", re.IGNORECASE), ("motor_speed", "wheel_speed")),
    (re.compile(r"current|iq|curr", re.IGNORECASE), ("current",)),
    (re.compile(r"angle|pos|theta", re.IGNORECASE), ("motor_angle", "disc_angle")),
    (re.compile(r"volt|uq|vq", re.IGNORECASE), ("voltage",)),
)


def _by_name(name: str) -> list[str]:
    """Candidates from the words of a name alone (no unit to go by)."""
    leaf = name.rsplit(".", 1)[-1].rsplit("/", 1)[-1]
    return [t for pattern, targets in _WORDS if pattern.search(leaf) for t in targets]


def _candidates(name: str, unit: str) -> list[str]:
    """embcore channels ``name`` [``unit``] could be, most likely first."""
    fits = []
    for target in QUANTITIES if unit.strip().lower() not in NO_UNIT else _by_name(name):
        try:
            conversion(unit, target, name)
        except RecordingError:
            continue
        fits.append(target)
    command, wheel = bool(_COMMAND.search(name)), bool(_WHEEL.search(name))

    def score(target: str) -> tuple[int, int]:
        is_command = target.endswith("_reference")
        is_wheel = target.startswith(("wheel", "disc", "brake", "vehicle"))
        return (int(is_command != command) + int(is_wheel != wheel), list(QUANTITIES).index(target))

    if "motor_angle" in fits and not _ANGLE_WORD.search(name):
        fits.remove("motor_angle")
    return sorted(fits, key=score)


#: CSV layouts tried in turn when a file does not read with polars' defaults.
_CSV_LAYOUTS = (
    CsvOptions(), CsvOptions(delimiter=";", decimal=","), CsvOptions(delimiter=";"), CsvOptions(delimiter="\t"),
    CsvOptions(comment="#"), CsvOptions(delimiter=";", decimal=",", comment="#"), CsvOptions(delimiter="\t", comment="#"),
)


def _summary(path: str | os.PathLike[str]) -> tuple[Source, list[dict[str, Any]], CsvOptions | None]:
    """The channel summary; for a CSV the first layout that reads with more than one column."""
    error: RecordingError | None = None
    for layout in _CSV_LAYOUTS:
        try:
            source, rows = channel_summary(path, layout)
        except RecordingError as failure:
            error = failure
            continue
        if source.format != "csv":
            return source, rows, None
        if rows:
            return source, rows, layout
    assert error is not None
    raise error


def suggest_map(path: str | os.PathLike[str]) -> str:
    """A channel map (TOML text) to start from, for the recording at ``path``."""
    source, rows, layout = _summary(path)
    lines = [f"# channel map for {os.path.basename(os.fspath(path))} ({source.format}); check every line", ""]
    if source.format in ("csv", "parquet"):
        column = source.metadata.get("time_column", "time")
        stated = source.metadata.get("time_unit") or "s"
        fastest = max((float(r["rate"]) for r in rows), default=0.0)
        hint = "" if source.metadata.get("time_unit") or fastest >= 50.0 else f"   # as seconds the rate would be {fastest:.3g} Hz: ms?"
        lines += ["[time]", f"source = {json.dumps(column)}   # the time column", f"unit = {json.dumps(stated)}{hint}", ""]
    if layout is not None and layout != CsvOptions():
        lines += ["[csv]", f"delimiter = {json.dumps(layout.delimiter)}", f'decimal = "{layout.decimal}"']
        lines += [f'comment = "{layout.comment}"'] if layout.comment else []
        lines.append("")
    lines.append("[channels]")
    taken: set[str] = set()
    unmapped = []
    for row in rows:
        name, unit = str(row["name"]), str(row["unit"])
        choice = next((t for t in _candidates(name, unit) if t not in taken), None)
        if choice is None:
            unmapped.append(row)
            continue
        taken.add(choice)
        group = "" if row["group"] is None else f", group = {row['group']}"
        note = "" if unit.strip().lower() not in NO_UNIT else f"; no unit recorded: SI ({QUANTITIES[choice].unit}) unless you set one"
        lines.append(f"{choice} = {{ source = {json.dumps(name)}, unit = {json.dumps(unit)}{group} }}   # {float(row['rate']):.6g} Hz{note}")
    if unmapped:
        lines += ["", "# not mapped (no embcore channel of that unit, or already taken):"]
        lines += [f"# ? = {{ source = {json.dumps(r['name'])}, unit = {json.dumps(r['unit'])} }}" for r in unmapped]
    if "motor_torque" not in taken and "current" in taken:
        lines += ["", "# no torque channel: motor_torque = torque_constant·current", f"# torque_constant = {Params.nominal().Kt:g}   # Kt [N·m/A]"]
    lines += ["", "[resample]", f"rate = {max((float(r['rate']) for r in rows), default=1000.0):.6g}   # Hz"]
    return "\n".join(lines) + "\n"
