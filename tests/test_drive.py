"""Drive cycles: cycle tables, scenarios, the vehicle corner under the driver and the EMB,
braking events and their metrics, judder with the LPV compensator on and off, logging."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import embcore
from embcore.drive import (
    BrakingEvents,
    DriveScenario,
    EventRules,
    compensator_for,
    load_cycle,
    order_amplitudes,
    order_spectrum,
    run_drive,
)
from embcore.errors import InputError
from embcore.scenario import ScenarioError

# Published lengths [s], maxima [km/h] and distances [km] (GTR 15; 40 CFR 86 and 600 App. I).
PUBLISHED = {
    "wltc3b": (1800, 131.3, 23.266),
    "udds": (1369, 91.25, 11.99),
    "hwfet": (765, 96.4, 16.51),
    "us06": (600, 129.2, 12.89),
}

# The first 200 s of the UDDS: nine braking events, one a stop from 52 km/h (≈ 114–124 s).
SHORT = {"name": "udds-200", "duration": 200.0, "cycle": {"name": "udds"}}


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_cycle_tables_match_the_published_cycles(name: str) -> None:
    length, top, km = PUBLISHED[name]
    cycle = load_cycle(name)
    assert cycle.duration == length and cycle.dt == 1.0
    assert cycle.speeds.max() * 3.6 == pytest.approx(top, abs=0.05)
    assert cycle.distance / 1e3 == pytest.approx(km, rel=2e-3)
    assert cycle.speeds[0] == cycle.speeds[-1] == 0.0
    assert cycle.repeat(2).duration == 2 * length


def test_unknown_cycles_and_bad_scenarios_are_named() -> None:
    with pytest.raises(InputError, match="wltc3b"):
        load_cycle("nedc")
    with pytest.raises(ScenarioError, match="vehicle.mass"):
        DriveScenario.from_dict({"vehicle": {"mass": -1.0}})
    with pytest.raises(ScenarioError, match="vehicle.wheel_radius"):
        DriveScenario.from_dict({"vehicle": {"wheel_radius": float("nan")}})
    with pytest.raises(ScenarioError, match="cycle.lenght"):
        DriveScenario.from_dict({"cycle": {"lenght": 3}})
    with pytest.raises(ScenarioError, match="plant.initial_force"):
        DriveScenario.from_dict({"plant": {"initial_force": 500.0}})
    with pytest.raises(ScenarioError, match="rates.vehicle"):
        DriveScenario.from_dict({"rates": {"vehicle": 3000.0}})
    with pytest.raises(ScenarioError, match="compensator.wheel_speed_range"):
        DriveScenario.from_dict({"compensator": {"wheel_speed_range": [5.0, 1.0]}})


def test_scenario_files_load(tmp_path: Path) -> None:
    root = Path(__file__).parent.parent / "scenarios" / "drive"
    for name in ("wltc.toml", "wltc-lpv.toml", "drive-1h.toml"):
        s = embcore.drive.load_drive_scenario(root / name)
        assert embcore.drive.is_drive_scenario(root / name)
        assert s.total_duration in (1800.0, 3600.0)
    assert not embcore.drive.is_drive_scenario(root.parent / "ntoc-step.toml")
    text = DriveScenario.from_dict(SHORT).to_toml()
    assert DriveScenario.from_toml(text) == DriveScenario.from_dict(SHORT)


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, embcore.drive.DriveResult]:
    folder = tmp_path_factory.mktemp("drive")
    off = DriveScenario.from_dict(SHORT)
    on = replace(off, compensator=replace(off.compensator, kind="lpv", order=2))
    return {
        "off": run_drive(off, log_path=folder / "off.mcap", progress=False),
        "on": run_drive(on, log_path=folder / "on.mcap", progress=False, compensator=compensator_for(on, on.plant.params())),
    }


def test_the_driver_follows_the_cycle_and_energy_balances(short_runs: dict[str, embcore.drive.DriveResult]) -> None:
    r = short_runs["off"]
    # Stated tolerance: 0.3 m/s worst case (the preview leads each acceleration change by
    # a·t_preview ≤ 1.5 m/s²·0.1 s, plus the EMB's lag), 0.05 m/s RMS.
    assert r.max_speed_error < 0.3 and r.rms_speed_error < 0.05
    e = r.energy
    balance = e["drive"] - e["brake"] - e["resistance"] - e["tyre_slip"] - e["kinetic"]
    assert abs(balance) < 1e-6 * e["drive"]
    # The brake heat from the ledger equals the events' ∫Tb·ω dt up to the record-rate quadrature
    # and the standstill holds (no work at ω = 0).
    assert r.events["brake_energy"].sum() == pytest.approx(e["brake"], rel=0.03)


def test_log_holds_the_drive_channels_and_the_wheel_slip_stays_bounded(short_runs: dict[str, embcore.drive.DriveResult]) -> None:
    path = short_runs["off"].log_path
    assert path is not None
    frame = embcore.read_log(path)
    assert frame.height == 100_000 and frame["time"][-1] == pytest.approx(199.998)
    assert {"vehicle_speed", "wheel_slip", "brake_torque", "compensating"} <= set(frame.columns)
    # Braking at ≤ 0.17 g on a dry road: the tyre stays in its linear range (|s| < 2 %).
    moving = frame.filter(embcore.read_log(path, channels=["vehicle_speed"])["vehicle_speed"] > 1.0)
    assert moving["wheel_slip"].abs().max() < 0.02
    assert frame["clamp_force"].max() < 30e3 and frame["voltage"].abs().max() <= 42.0
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        previews = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/embcore/preview"])]
    assert len(previews) == 100_000 // 25
    assert previews[10].vehicle_speed == pytest.approx(frame["vehicle_speed"][250])


def test_braking_events_are_tabulated(short_runs: dict[str, embcore.drive.DriveResult]) -> None:
    ev = short_runs["off"].events
    assert 6 <= ev.height <= 12
    assert (ev["start"].diff().drop_nulls() > 0).all() and (ev["duration"] >= 0.5).all()
    stops = ev.filter((ev["initial_speed"] > 13.0) & (ev["final_speed"] < 1.0))
    assert stops.height == 1
    stop = stops.row(0, named=True)
    assert 113.0 < stop["start"] < 115.0 and 100.0 < stop["mean_torque_reference"] < 200.0
    # The uncompensated BTV is the reference profile scaled by the calliper stiffness:
    # 15 N·m at 732 N and ≈ 15·√(F/732 N) around the stop's ≈ 1.8 kN.
    assert 12.0 < stop["judder_order1"] < 25.0
    assert stop["brake_energy"] > 0 and stop["emb_energy"] > 0


def test_the_lpv_compensator_attenuates_the_wheel_order(short_runs: dict[str, embcore.drive.DriveResult]) -> None:
    off, on = short_runs["off"].events, short_runs["on"].events
    # Events of more than 15 revolutions with more than 30 N·m asked (the gate opens at 10 N·m).
    long_off = off.filter((off["revolutions"] > 15) & (off["mean_torque_reference"] > 30))
    long_on = on.filter((on["revolutions"] > 15) & (on["mean_torque_reference"] > 30))
    assert long_on.height == long_off.height >= 3
    assert (long_on["compensated_fraction"] > 0.5).all()
    ratio = long_on["judder_order1"] / long_off["judder_order1"]
    assert ratio.max() < 0.5, ratio.to_list()
    # The order spectrum of Tb − Tb_r over the stop shows the same at order 1.
    amplitude = {}
    for key in ("off", "on"):
        path = short_runs[key].log_path
        assert path is not None
        stop = embcore.read_log(path, channels=["disc_angle", "brake_torque", "brake_torque_reference"], start=114.0, end=122.0)
        orders, a = order_spectrum(stop["disc_angle"].to_numpy(), (stop["brake_torque"] - stop["brake_torque_reference"]).to_numpy())
        amplitude[key] = a[np.argmin(np.abs(orders - 1.0))]
    assert amplitude["on"] < 0.5 * amplitude["off"]


def test_ctrl_c_leaves_a_readable_log(tmp_path: Path) -> None:
    class Interrupting:
        calls = 0

        def send(self, columns: dict[str, np.ndarray]) -> None:
            self.calls += 1
            if self.calls == 3:
                raise KeyboardInterrupt

        def close(self) -> None:
            pass

    path = tmp_path / "cut.mcap"
    r = run_drive(DriveScenario.from_dict(SHORT), log_path=path, rerun=Interrupting(), progress=False)  # type: ignore[arg-type]
    assert r.interrupted and r.simulated == pytest.approx(3.0)
    assert embcore.read_log(path)["time"][-1] == pytest.approx(2.998)


def test_order_amplitudes_recover_a_known_btv() -> None:
    # Independent reference: a decelerating wheel and Tb − Tb_r = trend + Σ a_k cos(kθ + φ_k).
    t = np.arange(0.0, 8.0, 2e-3)
    theta = 40.0 * t - 2.0 * t**2
    signal = 3.0 - 0.4 * t + 9.0 * np.cos(theta + 0.3) + 2.0 * np.cos(2 * theta - 1.0) + 0.5 * np.sin(3 * theta)
    assert order_amplitudes(t, theta, signal) == pytest.approx([9.0, 2.0, 0.5], abs=0.02)
    orders, a = order_spectrum(theta, signal)
    assert a[np.argmin(np.abs(orders - 1))] == pytest.approx(9.0, rel=0.02)
    assert a[np.argmin(np.abs(orders - 2))] == pytest.approx(2.0, rel=0.03)
    assert np.all(np.isnan(order_amplitudes(t[:50], theta[:50], signal[:50])))


def _synthetic_run() -> dict[str, np.ndarray]:
    t = np.arange(0.0, 30.0, 0.01)
    braking = ((t > 2) & (t < 6)) | ((t > 6.2) & (t < 9)) | ((t > 15) & (t < 15.3)) | ((t > 20) & (t < 27))
    speed = np.where(t < 25, 10.0, 0.2)
    theta = np.cumsum(np.full_like(t, 0.01 * 30.0))
    zeros = np.zeros_like(t)
    return {"time": t, "vehicle_speed": speed, "wheel_speed": speed / 0.31, "disc_angle": theta,
            "brake_torque": 100.0 + 5.0 * np.cos(theta), "brake_torque_reference": np.full_like(t, 100.0),
            "clamp_force": zeros, "clamp_force_reference": zeros, "current": zeros, "voltage": zeros,
            "compensating": zeros, "braking": braking.astype(float)}  # fmt: skip


@settings(max_examples=30, deadline=None)
@given(cuts=st.lists(st.integers(1, 2999), max_size=12))
def test_events_do_not_depend_on_how_the_run_is_chunked(cuts: list[int]) -> None:
    run = _synthetic_run()
    whole = BrakingEvents(EventRules(min_speed=0.5, merge_gap=0.5, min_duration=0.5))
    whole.feed(run)
    whole.close()
    chunked = BrakingEvents(EventRules(min_speed=0.5, merge_gap=0.5, min_duration=0.5))
    edges = [0, *sorted(set(cuts)), 3000]
    for a, b in zip(edges, edges[1:]):
        chunked.feed({k: v[a:b] for k, v in run.items()})
    chunked.close()
    table = whole.table()
    # 2–9 s (gap 0.2 s merged), 15–15.3 s dropped (< 0.5 s), 20–25 s (slower than 0.5 m/s after).
    assert table["start"].to_list() == pytest.approx([2.01, 20.01])
    assert table["end"].to_list() == pytest.approx([8.99, 24.99])
    assert table["judder_order1"].to_list() == pytest.approx([5.0, 5.0], abs=1e-6)
    assert chunked.table().equals(table)
    assert math.isclose(table["duration"][0], 6.98)


def test_cli_runs_a_drive_scenario_with_rerun_and_events(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import os
    import shutil
    import subprocess

    import polars as pl

    from embcore.cli import main

    scenario = Path(__file__).parent.parent / "scenarios" / "drive" / "wltc.toml"
    log, rrd, events = tmp_path / "w.mcap", tmp_path / "w.rrd", tmp_path / "ev.parquet"
    args = ["run", str(scenario), "--duration", "60", "--mcap", str(log), "--rerun", "save", str(rrd), "--events", str(events)]
    assert main(args) == 0
    assert "braking events" in capsys.readouterr().out
    assert pl.read_parquet(events).height >= 1
    if shutil.which("rerun"):
        env = {**os.environ, "RERUN_ANALYTICS": "0"}
        for command in (["rerun", "rrd", "verify", str(rrd)], ["rerun", "mcap", "check", str(log)]):
            done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=env)
            assert done.returncode == 0, done.stderr
