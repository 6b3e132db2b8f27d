"""MCAP logs: round trip, truncation, killed runs, and readers other than ours."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import embcore
from embcore.control import Ntoc, Sensors, Sine, start_run
from embcore.errors import LogError
from embcore.io import log_info
from embcore.io.mcap import TruncatedLogWarning

P = embcore.Params.optimised()


def write_run(path: Path, seconds: float = 3.0, chunk: float = 0.5) -> dict[str, np.ndarray]:
    run = start_run(
        P, Ntoc(P, law="general"), Sine(10e3, 5e3, 1.0), sensors=Sensors(force_noise_std=20.0, seed=4),
        log_path=str(path), scenario="name = 'test'\n", metadata={"embcore_version": embcore.__version__},
    )
    chunks = [run.advance(chunk) for _ in range(round(seconds / chunk))]
    run.finish()
    return {name: np.concatenate([c[name] for c in chunks]) for name in chunks[0]}


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, np.ndarray]]:
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    return path, write_run(path)


def test_round_trip_is_bitwise(logged: tuple[Path, dict[str, np.ndarray]]) -> None:
    path, simulated = logged
    frame = embcore.read_log(path)
    assert frame.columns == list(simulated)
    for name, values in simulated.items():
        assert frame[name].to_numpy().view(np.uint64).tolist() == values.view(np.uint64).tolist(), name
    window = embcore.read_log(path, channels=["clamp_force"], start=1.0, end=2.0)
    assert window.columns == ["time", "clamp_force"]
    assert window["time"].min() >= 1.0 and window["time"].max() <= 2.0
    info = log_info(path)
    assert info.rows == 3000 and not info.truncated and info.scenario == "name = 'test'\n"
    assert info.metadata["embcore_version"] == embcore.__version__


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fraction=st.floats(0.0, 1.0))
def test_truncated_logs_give_a_prefix_or_a_clear_error(
    logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, fraction: float
) -> None:
    path, simulated = logged
    data = path.read_bytes()
    cut = tmp_path / f"cut-{fraction}.mcap"
    cut.write_bytes(data[: int(fraction * len(data))])
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            frame = embcore.read_log(cut)
    except LogError as error:
        assert str(cut) in str(error)
        return
    n = frame.height
    assert n <= 3000
    assert np.array_equal(frame["clamp_force"].to_numpy(), simulated["clamp_force"][:n])
    assert n == 3000 or any(issubclass(w.category, TruncatedLogWarning) for w in caught)


def test_foreign_files_are_rejected(tmp_path: Path) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("not a log")
    with pytest.raises(LogError, match="not an MCAP file"):
        embcore.read_log(text)
    with pytest.raises(LogError, match="absent.mcap"):
        embcore.read_log(tmp_path / "absent.mcap")


def test_killed_run_leaves_a_readable_log(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    script = textwrap.dedent(f"""
        import sys, embcore
        from embcore.control import Ntoc, Step, start_run
        P = embcore.Params.optimised()
        run = start_run(P, Ntoc(P), Step(20e3), log_path={str(path)!r})
        while True:
            run.advance(0.5)
            print(run.time, flush=True)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    simulated = 0.0
    while simulated < 6.0:
        simulated = float(child.stdout.readline())
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    child.stdout.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLogWarning)
        frame = embcore.read_log(path)
    # Everything up to the last flushed chunk (≤ 1 s simulated before the kill) survives.
    assert frame["time"].max() >= simulated - 0.5 - 1.0 - 1e-9
    assert np.all(np.diff(frame["time"].to_numpy()) > 0)


def test_strangers_can_read_the_preview(logged: tuple[Path, dict[str, np.ndarray]]) -> None:
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    path, simulated = logged
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        samples = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/embcore/preview"])]
    assert len(samples) == 300
    assert samples[7].time == simulated["time"][70]
    assert samples[7].clamp_force == simulated["clamp_force"][70]


@pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun CLI ships with rerun-sdk")
def test_rerun_checks_and_converts(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    path, _ = logged
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    check = subprocess.run(["rerun", "mcap", "check", str(path)], capture_output=True, text=True, timeout=120, env=env)
    assert check.returncode == 0, check.stderr
    assert "/embcore/blocks" in check.stdout and "/embcore/preview" in check.stdout
    rrd = tmp_path / "run.rrd"
    convert = subprocess.run(["rerun", "mcap", "convert", str(path), "-o", str(rrd)], capture_output=True, text=True, timeout=120, env=env)
    assert convert.returncode == 0, convert.stderr
    verify = subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120, env=env)
    assert verify.returncode == 0, verify.stderr
