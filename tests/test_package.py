"""Packaging: the CLI demo, the hand-written stubs, the typed package."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

import embcore
from embcore.cli import main
from embcore.demo import clamp_hold_release


def test_demo_shows_clamping_self_locking_and_release() -> None:
    _, s = clamp_hold_release()
    assert 0.0 < s.contact_time < 0.05
    assert s.peak_force > 10_000.0
    assert s.hold_duration > 0.1 and s.held_force_drift == 0.0
    assert s.release_time < 0.52
    assert s.max_voltage <= 42.0


def test_cli_demo_prints_and_writes_parquet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo.parquet"
    assert main(["demo", "--parquet", str(out)]) == 0
    assert "self-locking" in capsys.readouterr().out
    assert pl.read_parquet(out).height == 518


def test_cli_run_prints_metrics_and_writes_logs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run"]) == 0
    printed = capsys.readouterr().out
    assert "rise_ms" in printed and "nIAE_%" in printed
    logs = sorted((tmp_path / "logs").glob("demo-*.mcap"))
    assert len(logs) == 3
    frames = [embcore.read_log(p) for p in logs]
    assert max(f["clamp_force"].max() for f in frames) > 19e3


def test_console_script_help() -> None:
    done = subprocess.run([sys.executable, "-m", "embcore", "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "demo" in done.stdout and "run" in done.stdout


def test_stubs_match_the_extension() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "embcore._core"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_package_is_typed() -> None:
    root = Path(embcore.__file__).parent
    assert (root / "py.typed").exists() and (root / "_core.pyi").exists()
