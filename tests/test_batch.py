"""Fleets and sweeps: the same numbers on 1 or 2 local workers and on a Dask cluster, failures
as rows, seeds per item, end-of-line identification, the command line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
import pytest

from embcore.batch import EndOfLineStudy, StepStudy, SweepStudy, item_seed, run_batch
from embcore.cli import main
from embcore.ident.experiment import step_force

STUDY = StepStudy(units=24, seed=11)


def _figures(table: pl.DataFrame) -> pl.DataFrame:
    return table.drop("seconds")  # wall time per item is the only column that may differ


@pytest.fixture(scope="module")
def serial() -> pl.DataFrame:
    return run_batch(STUDY, workers=1).table


def test_two_local_workers_give_the_same_numbers(serial: pl.DataFrame) -> None:
    pooled = run_batch(STUDY, workers=2)
    assert pooled.workers == 2
    assert _figures(pooled.table).equals(_figures(serial))
    assert serial["error"].is_null().all() and serial.height == 24


def test_a_dask_cluster_gives_the_same_numbers(serial: pl.DataFrame) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = run_batch(STUDY, scheduler=client)
    assert remote.workers == "dask"
    assert _figures(remote.table).equals(_figures(serial))


def test_units_differ_and_stay_within_the_spread(serial: pl.DataFrame) -> None:
    scales = serial["scale_k2"].to_numpy()
    assert np.unique(scales).size == 24
    assert np.all(np.abs(scales - 1) <= 3 * STUDY.spread.stiffness)
    assert np.allclose(serial["scale_k1"].to_numpy(), scales)  # one factor for the calliper
    # NTOC on spread units (docs/modelling/readings.md#robustness-to-stiffness-and-friction: the stiffness scale drives the overshoot): all reach 20 kN.
    assert (serial["final_force"] - 20e3).abs().max() < 0.05 * 20e3


def test_seeds_are_spawned_per_item() -> None:
    children = np.random.SeedSequence(11).spawn(5)
    for i, child in enumerate(children):
        assert item_seed(11, i).generate_state(4).tolist() == child.generate_state(4).tolist()
    other = run_batch(StepStudy(units=3, seed=12), workers=1).table
    assert not np.allclose(other["scale_k2"].to_numpy(), run_batch(StepStudy(units=3, seed=11), workers=1).table["scale_k2"].to_numpy())


def test_a_failing_item_is_a_row_not_a_crash() -> None:
    result = run_batch(SweepStudy("J", (1.0, -1.0, 1.2), seed=0), workers=1)
    table = result.table
    assert table["index"].to_list() == [0, 1, 2]
    assert table["error"][1] is not None and "ParameterError" in table["error"][1] and "J" in table["error"][1]
    assert table["rise_time"][1] is None and table["rise_time"][0] is not None
    assert result.failures.height == 1


def test_end_of_line_identification_recovers_each_units_stiffness() -> None:
    study = EndOfLineStudy(tuple(step_force(15e3, 0.3)), units=3, seed=5)
    table = run_batch(study, workers=1).table
    assert table["error"].is_null().all()
    # k2 dominates the force at 15 kN: it is identified within 3 % of each unit's own value
    # (the unit's truth, not Table 4.3: the spread moves it by up to 15 %).
    assert table["error_k2"].abs().max() < 0.03
    assert (table["true_k2"] != table["true_k2"][0]).any()


def test_the_command_line_writes_a_parquet_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sweep.parquet"
    assert main(["batch", "sweep", "--parameter", "k2", "--scales", "0.8", "1.2", "--workers", "1", "--out", str(out)]) == 0
    table = pl.read_parquet(out)
    assert table["scale"].to_list() == [0.8, 1.2]
    assert "2 items" in capsys.readouterr().out
