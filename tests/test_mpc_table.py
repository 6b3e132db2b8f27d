"""Explicit-MPC tables of the NMPC (rust/control/mpc/nmpc_law.rs, embcore.control.mpc.nmpc_law)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import embcore
from embcore.control import MpcSettings, build_nmpc_table, nmpc_solve_batch, nmpc_table_hash
from embcore.control.mpc import Axis, Table, error_layout
from embcore.errors import InputError, TableMismatchError

P = embcore.Params.optimised()
S = MpcSettings()


def small_layout() -> embcore.control.mpc.TableLayout:
    return error_layout(
        clamp_force=Axis.graded(0.0, 33e3, 5, 1e3),
        force_error=Axis.dense_near_zero(-20e3, 20e3, 7, 50.0),
        motor_speed=Axis([-330.0, -5.0, 0.0, 40.0, 330.0]),
        previous_torque=Axis([-3.0, 0.0, 0.4, 3.0]),
    )


@pytest.fixture(scope="module")
def table() -> Table:
    return build_nmpc_table(P, S, layout=small_layout(), workers=2, progress=False)


def test_every_value_is_the_cold_nmpc_solve_at_its_grid_point(table: Table) -> None:
    q = table.layout.grid_points(0, table.layout.points)
    reference = np.clip(q[:, 0], 0.0, P.Fcl_max)
    force = np.clip(q[:, 1], 0.0, 1.1 * P.Fcl_max)
    solved = nmpc_solve_batch(P, S, reference, motor_speed=q[:, 2], previous_torque=q[:, 3], clamp_force=force, threads=1)
    np.testing.assert_allclose(table.values.ravel(), solved.first_move, rtol=0, atol=1e-12)
    # the move keeps the torque within its bound, so Tm(k−1) + ΔTm never leaves ±Tm_max
    assert np.all(np.abs(q[:, 3] + table.values.ravel()) <= P.Tm_max + 1e-12)


def test_the_build_does_not_depend_on_the_thread_count(table: Table) -> None:
    one = build_nmpc_table(P, S, layout=small_layout(), workers=1, progress=False)
    assert np.array_equal(one.values, table.values)


def test_header_records_the_settings_and_refuses_other_parameters(table: Table, tmp_path: Path) -> None:
    assert table.settings["law"] == "nmpc" and table.settings["hp"] == S.hp and table.settings["w_r"] == S.w_r
    path = table.save(tmp_path / "t.embt")
    assert np.array_equal(Table.load(path, expected_hash=nmpc_table_hash(P, S)).values, table.values)
    with pytest.raises(TableMismatchError):
        Table.load(path, expected_hash=nmpc_table_hash(P, MpcSettings(w_r=10.0)))
    with pytest.raises(TableMismatchError):
        Table.load(path, expected_hash=nmpc_table_hash(embcore.Params.nominal(), S))


def test_bad_parameters_are_named() -> None:
    from dataclasses import replace

    # the stiffness cubic peaks (4·k2³/(27·k1²)) at 31.5 kN: valid, but below the 33 kN ceiling
    soft = replace(P, k1=-float(np.sqrt(4 * P.k2**3 / (27 * 31.5e3))))
    with pytest.raises(InputError, match="params"):
        build_nmpc_table(soft, S, layout=small_layout(), progress=False)
