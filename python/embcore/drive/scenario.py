"""Drive-cycle scenarios: a standard cycle driven by a vehicle corner with the EMB on its wheel.

A drive scenario is a TOML file with a ``[cycle]`` table (that is how ``embcore run`` tells it
from a closed-loop scenario). The EMB sections ``[plant]``, ``[controller]`` and ``[sensors]``
are those of :mod:`embcore.scenario`; errors name the key path and the allowed range. Example
(``scenarios/drive/wltc.toml``)::

    name = "wltc"

    [cycle]
    name = "wltc3b"

    [compensator]
    kind = "lpv"
    order = 2
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from embcore.judder import DEFAULT_MU_HAT, DISC_RADIUS, MU
from embcore.scenario import (
    ControllerSpec,
    PlantSpec,
    ScenarioError,
    SensorSpec,
    TomlScenario,
    allowed_range,
    check_dataclass,
    check_log,
    check_name,
    check_rate,
    read_scenario_file,
)

from .cycle import DriveCycle, load_cycle

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "CompensatorSpec",
    "CycleSpec",
    "DriveDiscSpec",
    "DriveLogSpec",
    "DriveRatesSpec",
    "DriveScenario",
    "DriverGains",
    "EventRules",
    "VehicleParams",
    "is_drive_scenario",
    "load_drive_scenario",
]

DRIVE_CHANNELS = (
    "cycle_speed", "vehicle_speed", "wheel_speed", "wheel_slip", "disc_angle", "tyre_force", "drive_torque",
    "brake_torque_reference", "brake_torque", "measured_brake_torque", "torque_variation", "clamp_force_reference",
    "clamp_force", "motor_angle", "motor_speed", "torque_reference", "motor_torque", "current", "voltage",
    "compensating", "braking",
)  # fmt: skip


@dataclass(frozen=True)
class CycleSpec:
    """``[cycle]``: which standard cycle (:data:`embcore.drive.CYCLES`) and how often in a row."""

    name: Literal["wltc3b", "udds", "hwfet", "us06"] = "wltc3b"
    repeat: int = field(default=1, metadata=allowed_range(1, 1000, ""))

    def cycle(self) -> DriveCycle:
        """The named drive cycle, repeated ``repeat`` times."""
        return load_cycle(self.name).repeat(self.repeat)


@dataclass(frozen=True)
class VehicleParams:
    """``[vehicle]``: the corner (``rust/drive/vehicle_corner.rs``): its share of the vehicle mass, wheel, its
    share of the drag area, rolling resistance, magic-formula tyre Fz·D·sin(C·atan(B·s)), and the
    speed at the start. Defaults: a quarter of a 1600 kg car on a dry road."""

    mass: float = field(default=400.0, metadata=allowed_range(0.0, 1e4, "kg", open_lo=True))
    wheel_radius: float = field(default=0.31, metadata=allowed_range(0.0, 2.0, "m", open_lo=True))
    wheel_inertia: float = field(default=1.2, metadata=allowed_range(0.0, 100.0, "kg·m²", open_lo=True))
    drag_area: float = field(default=0.165, metadata=allowed_range(0.0, 10.0, "m²"))
    air_density: float = field(default=1.2, metadata=allowed_range(0.0, 2.0, "kg/m³"))
    rolling_resistance: float = field(default=0.01, metadata=allowed_range(0.0, 0.2, "-"))
    peak_friction: float = field(default=1.0, metadata=allowed_range(0.0, 2.0, "-", open_lo=True))
    stiffness_factor: float = field(default=10.0, metadata=allowed_range(0.0, 100.0, "-", open_lo=True))
    shape_factor: float = field(default=1.9, metadata=allowed_range(0.0, 1.99, "-", open_lo=True))
    initial_speed: float = field(default=0.0, metadata=allowed_range(0.0, 100.0, "m/s"))


@dataclass(frozen=True)
class DriverGains:
    """``[driver]``: F = m_eff·(a_cycle(t + preview) + kp·e + ki·∫e) + Fres(v) (``rust/drive/driver.rs``)."""

    speed_gain: float = field(default=2.0, metadata=allowed_range(0.0, 100.0, "1/s"))
    integral_gain: float = field(default=0.5, metadata=allowed_range(0.0, 100.0, "1/s²"))
    preview: float = field(default=0.1, metadata=allowed_range(0.0, 5.0, "s"))
    max_drive_torque: float = field(default=1200.0, metadata=allowed_range(0.0, 1e4, "N·m"))
    max_brake_torque: float = field(default=2000.0, metadata=allowed_range(0.0, 4000.0, "N·m"))
    hold_torque: float = field(default=100.0, metadata=allowed_range(0.0, 4000.0, "N·m"))
    standstill_speed: float = field(default=0.1, metadata=allowed_range(0.0, 5.0, "m/s"))


@dataclass(frozen=True)
class DriveDiscSpec:
    """``[disc]``: BTV profile (``reference``, ``fig6.2`` or ``custom`` amplitudes/phases), its
    scaling with clamp force (default ``stiffness``: DTV through the calliper, zero without
    contact), μ, rd, θd(0), torque- and wheel-speed-sensor noise."""

    profile: Literal["reference", "fig6.2", "custom"] = "reference"
    amplitudes: list[float] = field(default_factory=list)
    phases: list[float] = field(default_factory=list)
    scaling: Literal["stiffness", "proportional", "fixed"] = "stiffness"
    mu: float = field(default=MU, metadata=allowed_range(0.0, 2.0, "-", open_lo=True))
    radius: float = field(default=DISC_RADIUS, metadata=allowed_range(0.0, 1.0, "m", open_lo=True))
    initial_angle: float = 0.0
    torque_noise_std: float = field(default=0.0, metadata=allowed_range(0.0, 100.0, "N·m"))
    wheel_speed_noise_std: float = field(default=0.0, metadata=allowed_range(0.0, 10.0, "rad/s"))


@dataclass(frozen=True)
class CompensatorSpec:
    """``[compensator]``: ``none`` or the LPV compensator of Ch. 6 (``embcore.judder``), designed
    at the brake torque ``design_torque`` over wheel speeds ``wheel_speed_range`` [Hz]; it runs
    while the request is ≥ ``min_torque`` and the wheel turns at ≥ ``min_wheel_speed``. ``mu_hat``
    is the friction estimate of the force feed-forward, with or without compensation."""

    kind: Literal["none", "lpv"] = "none"
    order: int = field(default=2, metadata=allowed_range(1, 3, ""))
    method: Literal["tustin-prewarped", "tustin", "euler"] = "tustin-prewarped"
    design_torque: float = field(default=150.0, metadata=allowed_range(0.0, 4000.0, "N·m", open_lo=True))
    wheel_speed_range: list[float] = field(default_factory=lambda: [0.5, 20.0])
    acceleration_bandwidth: float = field(default=10.0, metadata=allowed_range(0.0, None, "rad/s", open_lo=True))
    mu_hat: float = field(default=DEFAULT_MU_HAT, metadata=allowed_range(0.0, 2.0, "-", open_lo=True))
    min_torque: float = field(default=10.0, metadata=allowed_range(0.0, 4000.0, "N·m"))
    min_wheel_speed: float = field(default=math.pi, metadata=allowed_range(0.0, 1000.0, "rad/s"))


@dataclass(frozen=True)
class DriveRatesSpec:
    """``[rates]``: clamp-force controller, compensator (and torque sensor), vehicle and driver [Hz]."""

    control: float = field(default=1000.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    compensator: float = field(default=1000.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    vehicle: float = field(default=1000.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    driver: float = field(default=100.0, metadata=allowed_range(1.0, 5000.0, "Hz"))


@dataclass(frozen=True)
class DriveLogSpec:
    """``[log]``: logged rate [Hz], the rate of the decimated preview (MCAP preview topic and the
    rerun viewer), and the channels of the full-rate blocks (all by default)."""

    rate: float = field(default=500.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    preview_rate: float = field(default=20.0, metadata=allowed_range(0.1, 5000.0, "Hz"))
    channels: list[str] = field(default_factory=lambda: list(DRIVE_CHANNELS))


@dataclass(frozen=True)
class EventRules:
    """``[events]``: a braking event is where the brake is asked for and the body moves faster
    than ``min_speed``; gaps shorter than ``merge_gap`` join events; shorter events are dropped."""

    min_speed: float = field(default=0.5, metadata=allowed_range(0.0, 100.0, "m/s"))
    merge_gap: float = field(default=0.5, metadata=allowed_range(0.0, 60.0, "s"))
    min_duration: float = field(default=0.5, metadata=allowed_range(0.0, 600.0, "s"))


@dataclass(frozen=True)
class DriveScenario(TomlScenario):
    """A whole drive-cycle run; ``duration`` defaults to the cycle's length."""

    name: str = "drive"
    duration: float | None = field(default=None, metadata=allowed_range(0.0, 1e6, "s", open_lo=True))
    seed: int = field(default=0, metadata=allowed_range(0, 2**63 - 1, ""))
    cycle: CycleSpec = field(default_factory=CycleSpec)
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    driver: DriverGains = field(default_factory=DriverGains)
    plant: PlantSpec = field(default_factory=PlantSpec)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    rates: DriveRatesSpec = field(default_factory=DriveRatesSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    disc: DriveDiscSpec = field(default_factory=DriveDiscSpec)
    compensator: CompensatorSpec = field(default_factory=CompensatorSpec)
    log: DriveLogSpec = field(default_factory=DriveLogSpec)
    events: EventRules = field(default_factory=EventRules)
    source: str = field(default="", repr=False, compare=False, metadata={"internal": True})

    def __post_init__(self) -> None:
        check_name(self.name)
        check_dataclass(self, "")
        _check_cross(self)

    @property
    def total_duration(self) -> float:
        """Simulated time [s]: ``duration``, else the cycle's length."""
        return self.duration if self.duration is not None else self.cycle.cycle().duration


def _check_cross(s: DriveScenario) -> None:
    for key, rate in (("rates.control", s.rates.control), ("rates.compensator", s.rates.compensator),
                      ("rates.vehicle", s.rates.vehicle), ("rates.driver", s.rates.driver), ("log.rate", s.log.rate)):
        check_rate(key, rate)  # fmt: skip
    if s.plant.initial_force != 0.0:
        raise ScenarioError("scenario key `plant.initial_force`: a drive cycle starts with the brake open; allowed 0 N")
    check_log(s.log.channels, DRIVE_CHANNELS, s.log.rate, s.log.preview_rate)
    d = s.disc
    if d.profile == "custom" and (not d.amplitudes or len(d.amplitudes) != len(d.phases)):
        raise ScenarioError("scenario key `disc.phases`: a custom profile needs one phase per amplitude (≥ 1 harmonic)")
    lo_hi = s.compensator.wheel_speed_range
    if len(lo_hi) != 2 or not 0 < lo_hi[0] < lo_hi[1]:
        raise ScenarioError(f"scenario key `compensator.wheel_speed_range` = {lo_hi}; allowed [low, high] with 0 < low < high [Hz]")
    if s.compensator.kind != "none" and s.compensator.acceleration_bandwidth >= s.rates.compensator:
        raise ScenarioError("scenario key `compensator.acceleration_bandwidth`: allowed < rates.compensator [rad/s]")
    if s.driver.hold_torque > s.driver.max_brake_torque:
        raise ScenarioError(f"scenario key `driver.hold_torque` = {s.driver.hold_torque:g}; allowed ≤ driver.max_brake_torque")


def is_drive_scenario(path: str | Path) -> bool:
    """Whether a TOML file describes a drive cycle (it has a ``[cycle]`` table)."""
    try:
        return "cycle" in tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def load_drive_scenario(path: str | Path) -> DriveScenario:
    """Read and validate a drive-scenario TOML file."""
    return DriveScenario.from_toml(read_scenario_file(Path(path)))
