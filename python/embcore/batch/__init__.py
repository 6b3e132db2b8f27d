"""Fleets and sweeps (issue 8): many independent simulations — Monte Carlo over manufacturing
spread, robustness sweeps, end-of-line identification of N units, lists of scenarios — on a
local process pool or a Dask cluster, with deterministic per-item seeds and one polars table.

``embcore batch KIND`` is the command line; from Python::

    from embcore.batch import StepStudy, run_batch

    result = run_batch(StepStudy(units=200, seed=1), workers=2)
    result.table.write_parquet("logs/fleet.parquet")
"""

from __future__ import annotations

from .engine import BatchResult, Study, item_seed, run_batch, run_item
from .studies import EndOfLineStudy, ManufacturingSpread, ScenarioStudy, StepStudy, SweepStudy

__all__ = [
    "BatchResult",
    "EndOfLineStudy",
    "ManufacturingSpread",
    "ScenarioStudy",
    "StepStudy",
    "Study",
    "SweepStudy",
    "item_seed",
    "run_batch",
    "run_item",
]
