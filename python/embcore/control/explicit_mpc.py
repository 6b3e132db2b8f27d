"""The explicit-MPC table's former import path, kept because README.md documents it
(``from embcore.control.explicit_mpc import Table``): the names now live in
:mod:`embcore.control.mpc` (:mod:`.mpc.table`, :mod:`.mpc.lookup`, :mod:`.mpc.analytic`).
"""

from __future__ import annotations

from .mpc.analytic import ProportionalLaw
from .mpc.lookup import ExplicitMpc
from .mpc.table import (
    HOLD_TORQUE_KNOTS,
    Axis,
    Law,
    LayoutKind,
    Mode,
    RustLaw,
    Storage,
    Table,
    TableLayout,
    build_table,
    error_layout,
    parameter_hash,
    thesis_layout,
)

__all__ = [
    "Axis",
    "ExplicitMpc",
    "HOLD_TORQUE_KNOTS",
    "Law",
    "LayoutKind",
    "Mode",
    "ProportionalLaw",
    "RustLaw",
    "Storage",
    "Table",
    "TableLayout",
    "build_table",
    "error_layout",
    "parameter_hash",
    "thesis_layout",
]
