"""Model predictive clamp-force control (Sec. 5.3), the room of ``rust/control/mpc/``.

- :mod:`.nmpc`: the online NMPC (Problem 5.3, eq. 5.42): settings, single and batched solves,
  the :class:`Nmpc` controller.
- :mod:`.table`: the explicit-MPC table of law (5.43): axes and layouts, the build through the
  one Rust build engine, storage, files, lookup and the C export.
- :mod:`.nmpc_law`: the NMPC as a table law (:func:`build_nmpc_table`).
- :mod:`.lookup`: the :class:`ExplicitMpc` controller that runs a table.
- :mod:`.analytic`: a simple analytic law for tests and benchmarks (:class:`ProportionalLaw`).
"""

from __future__ import annotations

from .analytic import ProportionalLaw
from .lookup import ExplicitMpc
from .nmpc import MpcSettings, Nmpc, NmpcBatchSolution, NmpcSolution, nmpc_cost, nmpc_solve, nmpc_solve_batch
from .nmpc_law import NmpcLaw, build_nmpc_table, nmpc_table_hash, nmpc_table_settings
from .table import (
    HOLD_TORQUE_KNOTS,
    Axis,
    Law,
    RustLaw,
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
    "MpcSettings",
    "Nmpc",
    "NmpcBatchSolution",
    "NmpcLaw",
    "NmpcSolution",
    "ProportionalLaw",
    "RustLaw",
    "Table",
    "TableLayout",
    "build_nmpc_table",
    "build_table",
    "error_layout",
    "nmpc_cost",
    "nmpc_solve",
    "nmpc_solve_batch",
    "nmpc_table_hash",
    "nmpc_table_settings",
    "parameter_hash",
    "thesis_layout",
]
