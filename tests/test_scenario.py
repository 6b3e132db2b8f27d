"""Scenarios: validation naming the key path, example files, and the run/info/analyze CLI."""

from __future__ import annotations

import re
import shutil
import signal
import subprocess
import sys
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime, timezone, tzinfo
from pathlib import Path
from typing import Any

import pytest

import embcore
import embcore.sim.runner
from embcore.cli import main
from embcore.errors import LogError, LogExistsError
from embcore.io.mcap import TruncatedLogWarning
from embcore.run import run_scenario
from embcore.scenario import Scenario, ScenarioError, load_scenario

SCENARIOS = Path(__file__).parent.parent / "scenarios"

INVALID: list[tuple[dict[str, Any], str]] = [
    ({"durations": 1.0}, "durations"),
    ({"duration": -1.0}, "duration"),
    ({"duration": "long"}, "duration"),
    ({"seed": 1.5}, "seed"),
    ({"plant": {"preset": "sporty"}}, "plant.preset"),
    ({"plant": {"model": "discrete"}}, "plant.model"),
    ({"plant": {"initial_force": 40e3}}, "plant.initial_force"),
    ({"plant": {"overrides": {"J": "heavy"}}}, "plant.overrides.J"),
    ({"plant": "optimised"}, "plant"),
    ({"controller": {"kind": "lqr"}}, "controller.kind"),
    ({"controller": {"gains": {"s_sat": 0.0}}}, "controller.gains.s_sat"),
    ({"controller": {"gains": {"omega_sat": -401.0}}}, "controller.gains.omega_sat"),
    ({"controller": {"gains": {"kp": 1.0}}}, "controller.gains.kp"),
    ({"controller": {"gains": {"force_gain": 0.07}}}, "controller.gains.force_gain"),
    ({"controller": {"friction_eps": float("nan")}}, "controller.friction_eps"),
    ({"rates": {"control": 3000.0}}, "rates.control"),
    ({"rates": {"reference": 0.0}}, "rates.reference"),
    ({"reference": {"kind": "square"}}, "reference.kind"),
    ({"reference": {"target": 31e3}}, "reference.target"),
    ({"reference": {"kind": "sine", "mean": 1e3, "amplitude": 2e3}}, "reference.amplitude"),
    ({"reference": {"kind": "triangle", "low": 5e3, "high": 1e3}}, "reference.high"),
    ({"reference": {"kind": "piecewise", "times": [0.0, 1.0], "values": [1e3]}}, "reference.values"),
    ({"reference": {"kind": "piecewise", "times": [0.0, "x"], "values": [1e3, 2e3]}}, "reference.times[1]"),
    ({"reference": {"kind": "file", "path": "ref.csv"}}, "reference.path"),
    ({"sensors": {"force_noise_std": -1.0}}, "sensors.force_noise_std"),
    ({"sensors": {"counts_per_revolution": 0.5}}, "sensors.counts_per_revolution"),
    ({"disc": {"kind": "fourier", "amplitudes": [15.0, 5.0], "phases": [0.4]}}, "disc.phases"),
    ({"disc": {"mu": 0.0}}, "disc.mu"),
    ({"wheel": {"kind": "spinning"}}, "wheel.kind"),
    ({"log": {"rate": 7.0}}, "log.rate"),
    ({"log": {"preview_rate": 2000.0}}, "log.preview_rate"),
    ({"log": {"channels": ["clamp_force", "brake_torque"]}}, "log.channels"),
]


@pytest.mark.parametrize(("data", "key"), INVALID)
def test_invalid_scenarios_name_the_key(data: dict[str, Any], key: str) -> None:
    with pytest.raises(ScenarioError) as error:
        Scenario.from_dict(data)
    assert f"`{key}`" in str(error.value), str(error.value)
    assert isinstance(error.value, ValueError)


def test_bad_toml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="TOML"):
        Scenario.from_toml("duration = = 1")
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(tmp_path / "absent.toml")


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_example_scenarios_load(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    assert Scenario.from_toml(Scenario.from_dict({"name": "x"}).to_toml()).name == "x"


def test_dataclasses_and_toml_describe_the_same_run(tmp_path: Path) -> None:
    scenario = load_scenario(SCENARIOS / "ntoc-step.toml")
    again = Scenario.from_toml(scenario.to_toml())
    assert again == scenario
    a = run_scenario(scenario, log_path=tmp_path / "a.mcap", progress=False)
    b = run_scenario(again, log_path=tmp_path / "b.mcap", progress=False)
    assert a.figures == b.figures
    assert embcore.read_log(tmp_path / "a.mcap").equals(embcore.read_log(tmp_path / "b.mcap"))


def test_reference_from_a_csv_column(tmp_path: Path) -> None:
    (tmp_path / "ref.csv").write_text("t,force\n" + "".join(f"{k * 1e-3},{5000.0 if k > 50 else 1000.0}\n" for k in range(300)))
    (tmp_path / "s.toml").write_text(
        'name = "csv"\nduration = 0.3\n[reference]\nkind = "file"\npath = "ref.csv"\ncolumn = "force"\ndt = 0.001\n'
    )
    result = run_scenario(load_scenario(tmp_path / "s.toml"), log_path=tmp_path / "csv.mcap", progress=False)
    frame = embcore.read_log(result.log_path)  # type: ignore[arg-type]
    assert frame["clamp_force_reference"].max() == 5000.0
    bad = tmp_path / "bad.toml"
    bad.write_text('[reference]\nkind = "file"\npath = "ref.csv"\ncolumn = "torque"\n')
    with pytest.raises(ScenarioError, match="reference.column"):
        run_scenario(load_scenario(bad), log=False, progress=False)


def test_cli_run_info_analyze(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "step.mcap"
    rrd = tmp_path / "step.rrd"
    assert main(["run", str(SCENARIOS / "ntoc-step.toml"), "--mcap", str(log), "--rerun", "save", str(rrd)]) == 0
    out = capsys.readouterr().out
    assert "rise_ms" in out and str(log) in out
    assert rrd.stat().st_size > 1000
    if shutil.which("rerun"):
        verify = subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120)
        assert verify.returncode == 0, verify.stderr
    assert main(["info", str(log)]) == 0
    assert "500 rows" in capsys.readouterr().out
    assert main(["analyze", str(log), "--against", str(log), "--plot"]) == 0
    out = capsys.readouterr().out
    assert "normalised_rmse_vs_other: 1" in out and log.with_suffix(".png").exists()
    assert main(["info", str(tmp_path / "absent.mcap")]) == 2
    assert "absent.mcap" in capsys.readouterr().err


def _default_sigint() -> None:
    # An ignored SIGINT (a suite run as a background job) survives exec; the child's Python
    # installs its KeyboardInterrupt handler only if SIGINT arrives with its default disposition.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_cleanly_with_a_valid_log(tmp_path: Path) -> None:
    log = tmp_path / "long.mcap"
    child = subprocess.Popen(
        [sys.executable, "-m", "embcore", "run", str(SCENARIOS / "long-hold.toml"), "--mcap", str(log)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while (not log.exists() or log.stat().st_size < 200_000) and time.monotonic() < deadline:
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    assert child.returncode == 130, out
    assert "INTERRUPTED" in out
    with warnings.catch_warnings():
        warnings.simplefilter("error", TruncatedLogWarning)
        frame = embcore.read_log(log)  # finished properly: no truncation warning
    assert 1.0 < frame["time"].max() < 600.0


# --- log names: never overwritten, never outside logs/ -------------------------------------

QUICK = {"name": "quick", "duration": 0.05, "reference": {"kind": "step", "target": 5e3}}


class _FrozenClock(datetime):
    """``datetime.now`` stuck at one instant: every default log name gets the same stamp."""

    @classmethod
    def now(cls, tz: tzinfo | None = None) -> _FrozenClock:
        return cls(2026, 12, 18, 19, 30, 0, 123456, tzinfo=timezone.utc)


def _logs(folder: Path) -> list[Path]:
    return sorted((folder / "logs").glob("quick-*.mcap"))


def test_quick_runs_each_get_their_own_log(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    for _ in range(4):
        run_scenario(Scenario.from_dict(QUICK), progress=False)
    logs = _logs(tmp_path)
    assert len(logs) == 4
    assert all(re.fullmatch(r"quick-\d{8}T\d{6}\.\d{6}Z(-\d+)?\.mcap", p.name) for p in logs), logs
    # Runs in the same microsecond: the counter.
    monkeypatch.setattr(embcore.sim.runner, "datetime", _FrozenClock)
    paths = [run_scenario(Scenario.from_dict(QUICK), progress=False).log_path for _ in range(3)]
    stem = "logs/quick-20261218T193000.123456Z"
    assert [str(p) for p in paths] == [f"{stem}.mcap", f"{stem}-1.mcap", f"{stem}-2.mcap"]
    for path in _logs(tmp_path):
        with warnings.catch_warnings():
            warnings.simplefilter("error", TruncatedLogWarning)
            assert embcore.read_log(path).height == 50


def test_concurrent_runs_write_separate_readable_logs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "quick.toml").write_text('name = "quick"\nduration = 0.5\n[reference]\nkind = "step"\ntarget = 5e3\n')
    command = [sys.executable, "-m", "embcore", "run", "quick.toml"]
    children = [subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for child in children:
        out, err = child.communicate(timeout=120)
        assert child.returncode == 0, err
    # Two threads with one frozen stamp race for the same name: exclusive creation settles it.
    monkeypatch.setattr(embcore.sim.runner, "datetime", _FrozenClock)
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda _: run_scenario(Scenario.from_dict({**QUICK, "duration": 0.5}), progress=False), range(2)))
    assert len({r.log_path for r in runs}) == 2
    logs = _logs(tmp_path)
    assert len(logs) == 4
    for path in logs:
        with warnings.catch_warnings():
            warnings.simplefilter("error", TruncatedLogWarning)
            assert embcore.read_log(path).height == 500


def test_an_existing_log_path_is_an_error_and_left_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    taken = tmp_path / "taken.mcap"
    taken.write_bytes(b"precious")
    with pytest.raises(LogExistsError, match="exists already"):
        run_scenario(Scenario.from_dict(QUICK), log_path=taken, progress=False)
    assert main(["run", str(SCENARIOS / "ntoc-step.toml"), "--mcap", str(taken)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert taken.read_bytes() == b"precious"


@pytest.mark.parametrize("name", ["../../escaped", "a/b/c", "", ".", "..", "-flag", "with space", "x" * 65, "a\\b"])
def test_scenario_names_are_safe_file_stems(name: str) -> None:
    from embcore.drive import DriveScenario

    for kind in (Scenario, DriveScenario):
        with pytest.raises(ScenarioError, match=r"scenario key `name` = .*allowed: 1 to 64 letters, digits"):
            kind.from_dict({"name": name})
    for good in ("hardware-like", "udds-200", "ident_3", "v1.2", "x" * 64):
        assert Scenario.from_dict({"name": good}).name == good


def test_simulated_experiment_logs_are_never_overwritten(tmp_path: Path) -> None:
    from embcore.ident.experiment import simulate_experiment_logs

    (tmp_path / "ident-3.mcap").write_bytes(b"precious")
    with pytest.raises(LogExistsError, match=r"ident-3\.mcap`: exists already"):
        simulate_experiment_logs(2, tmp_path, seed=2)  # fails before designing the experiment
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ident-3.mcap"]
