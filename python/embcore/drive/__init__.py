"""Drive cycles (issue 8): a vehicle corner (longitudinal body, wheel, slip tyre) whose driver
follows a standard speed–time cycle, with the EMB (full-order plant, clamp-force controller,
optional LPV judder compensator) on its braked wheel and a disc with thickness variation.

The loop runs in Rust (``rust/drive/vehicle_corner.rs``, ``driver.rs``, ``run.rs``) at the
5 kHz current-loop rate; Python advances it in chunks, streams them to an MCAP log and rerun, and
tabulates the braking events (:class:`BrakingEvents`, a polars DataFrame per run).

Example::

    from embcore.drive import DriveScenario, run_drive

    result = run_drive(DriveScenario.from_dict({"cycle": {"name": "wltc3b"}}))
    print(result.events)
"""

from __future__ import annotations

from .cycle import CYCLES, DriveCycle, load_cycle
from .events import BrakingEvents, event_metrics, order_amplitudes, order_spectrum
from .run import DRIVE_ENTITIES, DriveResult, compensator_for, drive_blueprint, run_drive, start_drive
from .scenario import (
    CompensatorSpec,
    CycleSpec,
    DriveScenario,
    DriverGains,
    EventRules,
    VehicleParams,
    is_drive_scenario,
    load_drive_scenario,
)

__all__ = [
    "CYCLES",
    "DRIVE_ENTITIES",
    "BrakingEvents",
    "CompensatorSpec",
    "CycleSpec",
    "DriveCycle",
    "DriveResult",
    "DriveScenario",
    "DriverGains",
    "EventRules",
    "VehicleParams",
    "compensator_for",
    "drive_blueprint",
    "event_metrics",
    "is_drive_scenario",
    "load_cycle",
    "load_drive_scenario",
    "order_amplitudes",
    "order_spectrum",
    "run_drive",
    "start_drive",
]
