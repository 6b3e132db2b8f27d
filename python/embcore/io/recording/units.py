"""Units of recorded channels, converted with pint to embcore's SI units.

Automotive tools write a few units that pint would read as something else: ``Nm`` (pint: a
"number-metre") and ``U/min`` (``U`` is pint's enzyme unit); they are rewritten as ``N*m`` and
``rpm`` before pint parses them. A speed written in ``1/min`` or ``1/s`` (how CANape and INCA
write revolutions per minute or second) is read as revolutions where an angular quantity is
expected: a unit that names no angle counts turns.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

import pint

from embcore.errors import RecordingError

__all__ = ["NO_UNIT", "Quantity", "QUANTITIES", "conversion", "registry", "seconds_per"]


@dataclass(frozen=True)
class Quantity:
    """What an embcore channel measures: its SI unit and whether it is an angle or a rate of one."""

    description: str
    unit: str
    angular: bool = False


_FORCE = Quantity("force", "N")
_TORQUE = Quantity("torque", "N*m")
_ANGLE = Quantity("angle", "rad", angular=True)
_ANGULAR_SPEED = Quantity("angular speed", "rad/s", angular=True)

#: The channels a recording can be mapped to (embcore's log names) and what each measures.
QUANTITIES: dict[str, Quantity] = {
    "clamp_force": _FORCE,
    "clamp_force_reference": _FORCE,
    "motor_angle": _ANGLE,
    "motor_speed": _ANGULAR_SPEED,
    "current": Quantity("current", "A"),
    "motor_torque": _TORQUE,
    "torque_reference": _TORQUE,
    "voltage": Quantity("voltage", "V"),
    "wheel_speed": _ANGULAR_SPEED,
    "disc_angle": _ANGLE,
    "brake_torque": _TORQUE,
    "brake_torque_reference": _TORQUE,
    "vehicle_speed": Quantity("speed", "m/s"),
}

#: pint's angle units (with any prefix): a unit without one of them counts turns.
_ANGLE_UNITS = frozenset({"radian", "degree", "turn", "arcminute", "arcsecond", "gradian", "revolutions_per_minute", "revolutions_per_second", "steradian"})


#: Spellings of calibration tools that pint reads as something else, rewritten before parsing.
_SPELLINGS = ((re.compile(r"(?<![A-Za-z])([kmµu]?)Nm(?![A-Za-z])"), r"\1N*m"), (re.compile(r"(?<![A-Za-z])U/min"), "rpm"), (re.compile(r"(?<![A-Za-z])U/s"), "rps"))


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry[float]:
    """pint's registry (one per process: building it takes a moment)."""
    ureg: pint.UnitRegistry[float] = pint.UnitRegistry()
    return ureg


#: What tools write for "no unit": treated as no unit at all (the values taken as SI).
NO_UNIT = frozenset({"", "-", "[-]", "--", "()", "n/a", "none"})


def _parse(unit: str, channel: str) -> pint.Unit:
    text = unit.strip().replace("²", "^2").replace("³", "^3")
    for pattern, replacement in _SPELLINGS:
        text = pattern.sub(replacement, text)
    try:
        return registry().parse_units(text)
    except Exception as error:  # pint raises UndefinedUnitError, DefinitionSyntaxError, even AssertionError
        raise RecordingError(f"unit {unit!r} of {channel}: pint cannot read it ({type(error).__name__}: {error})") from None


def seconds_per(unit: str, what: str) -> float:
    """Seconds per ``unit`` of a time column; errors name ``what``."""
    try:
        return float(registry().Quantity(1.0, _parse(unit, what)).to("s").magnitude)
    except pint.errors.DimensionalityError:
        raise RecordingError(f"unit {unit!r} of {what} is not a time unit") from None


def _names_an_angle(unit: pint.Unit) -> bool:
    ureg = registry()
    for name in unit._units:  # noqa: SLF001 (pint's public UnitsContainer has no other iterator)
        base = ureg.parse_unit_name(name)
        if any(b in _ANGLE_UNITS for _, b, _ in base):
            return True
    return False


def conversion(unit: str, target: str, channel: str) -> tuple[float, float]:
    """(factor, offset) with SI value = factor·recorded + offset, for the recorded ``unit`` of
    ``channel`` (a message name) and the embcore channel ``target``; no unit (empty, ``-``)
    means SI.

    Raises
    ------
    RecordingError
        pint cannot read ``unit``, or it is not a unit of the target's quantity.
    """
    if unit.strip().lower() in NO_UNIT:
        return 1.0, 0.0  # no unit given anywhere: the values are in SI already
    quantity = QUANTITIES[target]
    ureg = registry()
    source = _parse(unit, channel)
    destination = ureg.parse_units(quantity.unit)
    if quantity.angular and not _names_an_angle(source):
        source = source * ureg.turn  # 1/min, 1/s: revolutions
    if source.dimensionality != destination.dimensionality:
        raise RecordingError(f"unit {unit!r} of {channel} is not a{'n' if quantity.description[0] in 'aeiou' else ''} "
                             f"{quantity.description} unit (mapped to {target}, in {quantity.unit})")  # fmt: skip
    zero = ureg.Quantity(0.0, source).to(destination).magnitude
    one = ureg.Quantity(1.0, source).to(destination).magnitude
    return float(one - zero), float(zero)
