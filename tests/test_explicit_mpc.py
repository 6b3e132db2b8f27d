"""Explicit-MPC table (Sec. 5.3): axes, build, lookup against scipy, files, C export, closed loop."""

from __future__ import annotations

import ctypes
import shutil
import signal
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator

import embcore
from embcore.control import ExplicitMpc, Step, simulate_closed_loop
from embcore import _core
from embcore.control.mpc import (
    Axis,
    ProportionalLaw,
    Table,
    TableLayout,
    build_table,
    error_layout,
    parameter_hash,
    thesis_layout,
)
from embcore.errors import InputError, TableFileError, TableMismatchError

P = embcore.Params.optimised()
F64 = NDArray[np.float64]


def smooth_law(q: F64) -> F64:
    """A nonlinear analytic ΔTm law of all four inputs (not multilinear)."""
    e = q[:, 1] - q[:, 0]
    return np.asarray(np.tanh(-e / 3e3) * 2.0 - 1e-3 * q[:, 2] - 0.4 * q[:, 3] + 1e-5 * q[:, 0], dtype=np.float64)


def proportional_law(force_gain: float = 5e-4, speed_gain: float = 0.015, max_step: float = 3.0) -> object:
    """Saturated proportional ΔTm: Tm* = clip(kF·(Fcl_r − Fcl) + N·Fcl − kω·ω, ±3), ΔTm = clip(Tm* − Tm_prev, ±max_step)."""

    def law(q: F64) -> F64:
        target = np.clip(force_gain * (q[:, 0] - q[:, 1]) + P.N * q[:, 1] - speed_gain * q[:, 2], -3.0, 3.0)
        return np.asarray(np.clip(target - q[:, 3], -max_step, max_step), dtype=np.float64)

    return law


def small_layout(kind: str) -> TableLayout:
    second = Axis.uniform(0.0, 33e3, 9) if kind == "thesis" else Axis.dense_near_zero(-8e3, 12e3, 13, 100.0)
    return TableLayout(
        "thesis" if kind == "thesis" else "force_error",
        [
            Axis([0.0, 1e3, 4e3, 12e3, 30e3]),
            second,
            Axis.dense_near_zero(-330.0, 330.0, 9, 15.0),
            Axis.uniform(-3.0, 3.0, 7),
        ],
    )


@pytest.fixture(scope="module", params=["thesis", "force_error"])
def table(request: pytest.FixtureRequest) -> Table:
    return build_table(small_layout(request.param), smooth_law, progress=False, settings={"Hp": 10, "law": "smooth"})


# ---- axes and layouts ----


def test_thesis_layout_is_the_thesis_grid() -> None:
    layout = thesis_layout()
    assert layout.shape == (31, 34, 23, 26)
    assert layout.points == 630_292
    a = layout.axes
    assert [(x.knots[0], x.knots[-1]) for x in a] == [(0.0, 30e3), (0.0, 33e3), (-330.0, 330.0), (-3.0, 3.0)]
    assert all(np.allclose(np.diff(x.knots), np.diff(x.knots)[0]) for x in a)
    assert layout.axis_names == ("reference_force", "clamp_force", "motor_speed", "previous_torque")


def test_dense_near_zero_axes_include_zero_with_fine_spacing() -> None:
    axis = Axis.dense_near_zero(-30e3, 30e3, 31, 50.0)
    k = axis.knots
    assert k[15] == 0.0 and np.signbit(k[15]) == False  # noqa: E712
    assert np.allclose(k, -k[::-1])
    assert axis.spacing_range()[0] == pytest.approx(50.0, rel=1e-9)
    assert np.all(np.diff(np.diff(k[15:])) > 0), "spacing grows outwards"
    with pytest.raises(InputError, match="lo < 0 < hi"):
        Axis.dense_near_zero(0.0, 1e3, 11, 10.0)
    with pytest.raises(InputError, match="strictly increasing"):
        Axis([0.0, 2.0, 1.0])
    with pytest.raises(InputError, match="at least 2"):
        Axis([1.0])


def test_error_layouts_map_queries_to_the_force_error() -> None:
    q = np.array([[12e3, 12.5e3, 3.0, -1.0]])
    compact = error_layout()
    assert compact.kind == "error_at_force"
    assert compact.coordinates(q).tolist() == [[12.5e3, 500.0, 3.0, -1.0]]
    # the first grid point: Fcl = 0, e = −30 kN → Fcl_r = 30 kN (a physical state)
    assert compact.grid_points(0, 1)[0].tolist() == [30e3, 0.0, -330.0, -3.0]
    assert np.all(compact.grid_points(0, compact.points)[:, 1] >= 0.0)
    by_reference = TableLayout("force_error", compact.axes)
    assert by_reference.coordinates(q).tolist() == [[12e3, 500.0, 3.0, -1.0]]
    # Fcl_r = 0, e = −30 kN → Fcl = −30 kN (outside the physics; the law sees it)
    assert by_reference.grid_points(0, 1)[0].tolist() == [0.0, -30e3, -330.0, -3.0]


def test_graded_axes() -> None:
    a = Axis.graded(0.0, 33e3, 14, 500.0)
    assert a.knots[0] == 0.0 and a.knots[-1] == 33e3 and abs(a.knots[1] - 500.0) < 1e-6
    assert np.all(np.diff(a.knots, 2) > 0)
    with pytest.raises(InputError, match="spacing_at_lo"):
        Axis.graded(0.0, 1.0, 5, float("nan"))


# ---- build and lookup ----


def grid_reference(table: Table, queries: F64, method: str) -> F64:
    """scipy's RegularGridInterpolator over the table's coordinates, queries clipped to the grid."""
    layout = table.layout
    knots = [a.knots for a in layout.axes]
    c = layout.coordinates(queries)
    c = np.column_stack([np.clip(c[:, i], k[0], k[-1]) for i, k in enumerate(knots)])
    interpolator = RegularGridInterpolator(knots, table.values, method=method)
    return np.asarray(interpolator(c), dtype=np.float64)


queries_strategy = st.lists(
    st.tuples(
        st.floats(-5e3, 35e3), st.floats(-5e3, 40e3), st.floats(-400.0, 400.0), st.floats(-3.5, 3.5)
    ),
    min_size=1,
    max_size=50,
)


@given(queries=queries_strategy)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_multilinear_lookup_matches_scipy(table: Table, queries: list[tuple[float, float, float, float]]) -> None:
    q = np.array(queries, dtype=np.float64)
    got = table.lookup(q)
    want = grid_reference(table, q, "linear")
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@given(queries=queries_strategy)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_nearest_lookup_matches_scipy(table: Table, queries: list[tuple[float, float, float, float]]) -> None:
    q = np.array(queries, dtype=np.float64)
    np.testing.assert_array_equal(table.lookup(q, "nearest"), grid_reference(table, q, "nearest"))


def test_lookup_rejects_malformed_queries(table: Table) -> None:
    with pytest.raises(InputError, match="NaN"):
        table.lookup(np.array([[1.0, np.nan, 0.0, 0.0]]))
    with pytest.raises(InputError, match=r"\(m, 4\)"):
        table.lookup(np.zeros((3, 5)))
    with pytest.raises(InputError, match="mode"):
        table.lookup(np.zeros((1, 4)), "cubic")  # type: ignore[arg-type]
    assert table.lookup(np.zeros(4)).shape == (1,)


def test_lookup_is_exact_at_every_knot(table: Table) -> None:
    layout = table.layout
    grids = np.meshgrid(*[a.knots for a in layout.axes], indexing="ij")
    coordinates = np.column_stack([g.ravel() for g in grids])
    for mode in ("linear", "nearest"):
        np.testing.assert_array_equal(table.lookup_coordinates(coordinates, mode), table.values.ravel())  # type: ignore[arg-type]
    # and the values are the law at the grid points
    np.testing.assert_array_equal(table.values.ravel(), smooth_law(layout.grid_points()))


def test_build_is_deterministic_over_workers_and_chunks() -> None:
    layout = small_layout("force_error")
    a = build_table(layout, smooth_law, workers=1, chunk=1000, progress=False)
    b = build_table(layout, smooth_law, workers=3, chunk=77, progress=False)
    np.testing.assert_array_equal(a.values, b.values)


def test_rust_parallel_build_agrees_with_the_python_law() -> None:
    layout = small_layout("force_error")
    law = ProportionalLaw(load_gain=P.N)
    seen: list[tuple[int, int]] = []
    rust = Table(_core.MpcTable.build_proportional(
        layout._rust, law.force_gain, law.load_gain, law.speed_gain, law.max_step, law.torque_limit,
        chunk=50, threads=2, settings={"kind": "pd"}, progress=lambda d, t: seen.append((d, t)),
    ))
    assert seen[-1] == (layout.points, layout.points) and rust.settings == {"kind": "pd"}
    via_build_table = build_table(layout, law, storage="f32", workers=2, progress=True)
    python = build_table(layout, lambda q: law(q), progress=False)
    np.testing.assert_allclose(rust.values, python.values, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(via_build_table.values, rust.with_storage("f32").values)


@pytest.mark.usefixtures("default_sigint")
def test_ctrl_c_stops_a_rust_build() -> None:
    def progress(done: int, total: int) -> None:
        signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        _core.MpcTable.build_proportional(thesis_layout()._rust, 5e-4, P.N, 0.015, 3.0, 3.0, chunk=64, progress=progress)


def test_build_rejects_bad_laws() -> None:
    layout = small_layout("thesis")
    with pytest.raises(InputError, match="shape"):
        build_table(layout, lambda q: np.zeros(3), progress=False, workers=1)
    with pytest.raises(InputError, match=r"grid point 1 .*finite"):
        build_table(layout, lambda q: np.where(np.arange(len(q)) == 1, np.nan, 0.0), progress=False, workers=2, chunk=64)


@pytest.mark.usefixtures("default_sigint")
@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_the_build_cleanly(workers: int) -> None:
    calls = 0
    lock = threading.Lock()

    def law(q: F64) -> F64:
        nonlocal calls
        with lock:
            calls += 1
            if calls == 3:
                signal.raise_signal(signal.SIGINT)  # what Ctrl-C does
        return smooth_law(q)

    layout = small_layout("force_error")
    with pytest.raises(KeyboardInterrupt):
        build_table(layout, law, workers=workers, chunk=16, progress=True)
    assert calls < layout.points // 16, "the build stopped early"
    # The build engine's workers are scoped Rust threads, joined before build_table returns.
    assert not [t for t in threading.enumerate() if t.name.startswith("embcore-table")], "no worker threads left"


def test_storage_options_and_memory() -> None:
    thesis = Table.from_values(thesis_layout(), np.zeros(630_292))
    assert {s: thesis.with_storage(s).nbytes for s in ("f64", "f32", "i16")} == {
        "f64": 8 * 630_292, "f32": 4 * 630_292, "i16": 2 * 630_292,
    }
    small = build_table(error_layout(), proportional_law(), progress=False)  # type: ignore[arg-type]
    q = small.with_storage("i16")
    assert q.nbytes + q.axes_nbytes < 256 * 1024
    assert small.layout.axes[1].spacing_range()[0] <= 100.0 and 0.0 in small.layout.axes[1].knots
    assert np.max(np.abs(q.values - small.values)) <= 0.5 * q.value_scale * (1 + 1e-9)


# ---- files ----


@pytest.mark.parametrize("storage", ["f64", "f32", "i16"])
def test_save_load_round_trip_is_bit_exact(table: Table, storage: str, tmp_path: Path) -> None:
    stored = table.with_storage(storage)  # type: ignore[arg-type]
    path = stored.save(tmp_path / "t.embt")
    back = Table.load(path, expected_hash=stored.parameter_hash)
    assert back.to_bytes() == stored.to_bytes() == path.read_bytes()
    assert back.values.tobytes() == stored.values.tobytes()
    assert back.settings == {"Hp": 10.0, "law": "smooth"}
    assert back.layout == stored.layout and back.storage == storage
    header = dict(back.to_polars().iter_rows())
    assert header["storage"] == storage and header["settings.law"] == "smooth"


def test_damaged_files_give_clear_errors(tmp_path: Path) -> None:
    table = build_table(small_layout("force_error"), smooth_law, storage="f32", parameter_hash=0x1234, progress=False)
    good = table.to_bytes()
    path = tmp_path / "t.embt"

    def error(data: bytes) -> str:
        path.write_bytes(data)
        with pytest.raises(TableFileError) as info:
            Table.load(path)
        assert str(path) in str(info.value)
        return str(info.value)

    with pytest.raises(TableFileError, match="cannot read"):
        Table.load(tmp_path / "absent.embt")
    assert "bad magic" in error(b"PK\x03\x04 a zip file, not a table")
    version = bytearray(good)
    version[8] = 7
    assert "unknown format version 7" in error(bytes(version))
    for cut in (3, 14, 40, len(good) // 2, len(good) - 1):
        assert "truncated" in error(good[:cut])
    header = bytearray(good)
    header[30] ^= 0x01
    assert "corrupt header" in error(bytes(header))
    payload = bytearray(good)
    payload[len(good) - 100] ^= 0x40
    assert "corrupt values: checksum mismatch" in error(bytes(payload))
    assert "unexpected bytes" in error(good + b"\x00\x00")
    path.write_bytes(good)
    with pytest.raises(TableMismatchError, match=r"mismatched parameters.*0x0000000000001234"):
        Table.load(path, expected_hash=0x9999)
    assert Table.load(path, expected_hash=0x1234).parameter_hash == 0x1234


def test_parameter_hash_is_stable_and_sensitive() -> None:
    settings = {"Hp": 10.0, "Hu": 2.0, "W_P": 50.0, "force_scale": 100.0}
    h = parameter_hash(P, settings)
    assert h == parameter_hash(P, dict(reversed(list(settings.items()))))
    assert h != parameter_hash(P.replace(J=P.J * 1.001), settings)
    assert h != parameter_hash(P, {**settings, "Hp": 11.0})
    assert 0 <= h < 2**64


# ---- C export ----


def test_c_export_matches_the_rust_lookup(tmp_path: Path) -> None:
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH: the C export cannot be compiled here")
    rng = np.random.default_rng(11)
    q = np.column_stack([
        rng.uniform(-2e3, 33e3, 10_000), rng.uniform(-3e3, 36e3, 10_000),
        rng.uniform(-400.0, 400.0, 10_000), rng.uniform(-3.5, 3.5, 10_000),
    ])
    for storage in ("f32", "f64", "i16"):
        table = build_table(small_layout("force_error"), smooth_law, storage=storage, progress=False)  # type: ignore[arg-type]
        header, source = table.export_c(tmp_path / storage, "brake_table", torque_limit=3.0)
        assert header.name == "brake_table.h" and "static const" in source.read_text()
        library = tmp_path / storage / "libbrake_table.so"
        subprocess.run(
            [cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-ffp-contract=off",
             "-shared", "-fPIC", "-o", str(library), str(source)],
            check=True, capture_output=True,
        )
        lib = ctypes.CDLL(str(library))
        lib.brake_table_lookup_batch.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        lib.brake_table_lookup.restype = ctypes.c_double
        lib.brake_table_lookup.argtypes = [ctypes.c_double] * 4
        for nearest, mode in ((0, "linear"), (1, "nearest")):
            out = np.empty(len(q))
            lib.brake_table_lookup_batch(q.ctypes.data, out.ctypes.data, len(q), nearest)
            difference = np.max(np.abs(out - table.lookup(q, mode)))  # type: ignore[arg-type]
            assert difference <= 1e-6, f"{storage} {mode}: C differs by {difference} N·m"
        assert lib.brake_table_lookup(*q[0]) == table.lookup(q[:1])[0]


# ---- the controller ----


def test_explicit_mpc_controller_steps_and_resets(tmp_path: Path) -> None:
    table = build_table(error_layout(), proportional_law(max_step=1.0), parameter_hash=7, progress=False)  # type: ignore[arg-type]
    path = table.save(tmp_path / "p.embt")
    controller = ExplicitMpc(path, expected_hash=7, params=P)
    assert controller.torque_limit == P.Tm_max
    torques = [controller.step(0.0, 0.0, 0.0, 10e3) for _ in range(5)]
    assert torques[:3] == pytest.approx([1.0, 2.0, 3.0], abs=1e-4) and torques[-1] == 3.0
    controller.reset()
    assert controller.step(0.0, 0.0, 0.0, 10e3) == pytest.approx(1.0, abs=1e-4)
    with pytest.raises(TableMismatchError):
        ExplicitMpc(path, expected_hash=8)


@pytest.mark.parametrize("target", [2e3, 20e3])
def test_closed_loop_smoke_run_at_250_hz(target: float) -> None:
    table = build_table(error_layout(), proportional_law(), storage="f32", progress=False)  # type: ignore[arg-type]
    controller = ExplicitMpc(table, params=P)
    r = simulate_closed_loop(P, controller, Step(target), 0.4, control_rate=250)
    torque = r.torque_reference
    assert np.all(np.abs(torque) <= 3.0)
    assert r.clamp_force.max() > 0.8 * target
    assert abs(r.clamp_force[-1] - target) < 0.35 * target
    # The simulator ran (5.43) on its measurements: Tm(k) = clip(Tm(k−1) + table(...), ±3)
    # (the last row repeats the held command and measurement at the end instant).
    torque = torque[:-1]
    previous = np.concatenate([[0.0], torque[:-1]])
    q = np.column_stack([r.clamp_force_reference, r.measured_clamp_force, r.measured_motor_speed])[:-1]
    expected = np.clip(previous + table.lookup(np.column_stack([q, previous])), -3.0, 3.0)
    np.testing.assert_allclose(torque, expected, rtol=0, atol=1e-12)
