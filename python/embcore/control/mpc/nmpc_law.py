"""The NMPC as a table law: law (5.43) with the values of Problem 5.3 (``rust/control/mpc/nmpc_law.rs``).

:class:`NmpcLaw` is a :class:`~embcore.control.mpc.table.RustLaw`: :func:`build_table` hands
it the whole build, which solves Problem 5.3 from cold at every grid point in Rust on all
cores. :func:`build_nmpc_table` does that with the header filled
in: the MPC settings and a parameter hash over the model parameters and those settings, so
:meth:`Table.load(path, expected_hash=nmpc_table_hash(params, settings)) <Table.load>` refuses
a table built for another calliper or another tuning.

Typical use::

    params = embcore.Params.optimised()
    table = build_nmpc_table(params, layout=error_layout(), storage="f32")   # ≈ 3 s on 2 cores
    table.save("logs/empc-error.f32.embt")
    controller = ExplicitMpc(table, params=params)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

from embcore import _core
from embcore.params import Params

from .nmpc import MpcSettings
from .table import Storage, Table, TableLayout, build_table, parameter_hash, thesis_layout

__all__ = ["NmpcLaw", "build_nmpc_table", "nmpc_table_hash", "nmpc_table_settings"]


def nmpc_table_settings(settings: MpcSettings) -> dict[str, float | str]:
    """The header record of an NMPC table: every MPC setting, and ``law = "nmpc"``."""
    record: dict[str, float | str] = {k: float(v) for k, v in asdict(settings).items()}
    record["law"] = "nmpc"
    return record


def nmpc_table_hash(params: Params, settings: MpcSettings | None = None) -> int:
    """The parameter hash an NMPC table for ``params`` and ``settings`` carries."""
    return parameter_hash(params, nmpc_table_settings(settings or MpcSettings()))


@dataclass(frozen=True)
class NmpcLaw:
    """The NMPC's first move ΔTm(k+1) at table points, solved from cold in Rust.

    The table knows Fcl, not θ: the state angle is θ(Fcl), so in the air gap (Fcl = 0) the
    law acts as at the contact point, as the thesis' table does. Forces are held within
    [0, 1.1·Fcl_max] and the reference within [0, Fcl_max].

    Attributes
    ----------
    params : Params
        The prediction model's parameters.
    settings : MpcSettings
        Problem 5.3 and the solver budget.
    """

    params: Params
    settings: MpcSettings = field(default_factory=MpcSettings)

    def build_rust(
        self,
        layout: _core.TableLayout,
        *,
        chunk: int,
        threads: int,
        parameter_hash: int,
        settings: dict[str, float | str],
        progress: Callable[[int, int], object] | None,
    ) -> _core.MpcTable:
        """The law as a Rust table builder over ``layout`` (cold NMPC solves in parallel in Rust)."""
        return _core.MpcTable.build_nmpc(
            layout, self.params, self.settings,
            chunk=chunk, threads=threads, parameter_hash=parameter_hash, settings=settings, progress=progress,
        )


def build_nmpc_table(
    params: Params,
    settings: MpcSettings | None = None,
    *,
    layout: TableLayout | None = None,
    storage: Storage = "f64",
    workers: int | None = None,
    progress: bool | None = None,
) -> Table:
    """Tabulate the NMPC over ``layout`` (default the thesis grid, 630,292 points).

    Parameters
    ----------
    params : Params
    settings : MpcSettings, optional
        Default ``MpcSettings()`` (Hp = 10, Hu = 2, W = 50/1/30, 100 N force scale, ts = 4 ms).
    layout : TableLayout, optional
    storage : {"f64", "f32", "i16"}
    workers : int, optional
        Threads (default all cores); the values do not depend on it.
    progress : bool, optional
        A tqdm bar (default: when stderr is a terminal); Ctrl-C stops the build.

    Returns
    -------
    Table
        With the settings record and :func:`nmpc_table_hash` in its header.
    """
    settings = settings or MpcSettings()
    record = nmpc_table_settings(settings)
    return build_table(
        layout or thesis_layout(), NmpcLaw(params, settings), storage=storage,
        parameter_hash=parameter_hash(params, record), settings=record, chunk=256,
        workers=workers, progress=progress, description="NMPC table",
    )
