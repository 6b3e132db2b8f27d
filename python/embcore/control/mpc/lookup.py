"""The explicit MPC (5.43) as a clamp-force controller: the table looked up at every sample
(``rust/control/mpc/lookup.rs``, ``LookupController``)."""

from __future__ import annotations

import os

from embcore import _core
from embcore.params import Params

from ..controllers import ClampForceController
from .table import Mode, Table

__all__ = ["ExplicitMpc"]


class ExplicitMpc(ClampForceController):
    """The explicit MPC (5.43): Tm(k) = clip(Tm(k−1) + table(Fcl_r, Fcl, ω, Tm(k−1)), ±Tm_max).

    Fcl and ω are the measured clamp force and motor speed, Fcl_r the reference, Tm(k−1) the
    previous command (0 after :meth:`reset`). Run it at the rate the table was built for
    (the thesis: ts = 4 ms, ``simulate_closed_loop(..., control_rate=250)``).

    Parameters
    ----------
    table : Table or path-like
        The table, or a table file to :meth:`Table.load`.
    torque_limit : float, optional
        Tm_max [N·m]; default ``params.Tm_max`` if ``params`` is given, else 3 N·m.
    params : Params, optional
        Supplies the default torque limit.
    mode : {"linear", "nearest"}
        Multilinear interpolation or the nearest knot.
    expected_hash : int, optional
        With a path: the parameter hash the file must carry.
    """

    def __init__(
        self,
        table: Table | str | os.PathLike[str],
        *,
        torque_limit: float | None = None,
        params: Params | None = None,
        mode: Mode = "linear",
        expected_hash: int | None = None,
    ) -> None:
        self.table = table if isinstance(table, Table) else Table.load(table, expected_hash=expected_hash)
        if torque_limit is None:
            torque_limit = params.Tm_max if params is not None else 3.0
        self.torque_limit = float(torque_limit)
        self.mode: Mode = mode
        self._controller = _core.explicit_mpc_controller(self.table._rust, self.torque_limit, mode)
