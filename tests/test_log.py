"""MCAP logs: round trip, truncation, damage, killed runs and their recovery, readers other
than ours, and a short run of the mutation fuzzer (``benchmarks/fuzz_log.py``)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import embcore
from embcore.control import Ntoc, Sensors, Sine, start_run
from embcore.cli import main
from embcore.errors import LogError, LogExistsError
from embcore.io import log_info, recover_log
from embcore.io.mcap import TruncatedLogWarning

P = embcore.Params.optimised()
ROOT = Path(__file__).parent.parent
MAGIC = b"\x89MCAP0\r\n"
sys.path.insert(0, str(ROOT / "benchmarks"))
from fuzz_log import records  # type: ignore[import-not-found]  # noqa: E402  (the fuzzer's record walk)
RERUN_ENV = {**os.environ, "RERUN_ANALYTICS": "0"}
needs_rerun = pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun CLI ships with rerun-sdk")


def chunks(data: bytes) -> list[tuple[int, int]]:
    return [(at, length) for at, op, length in records(data) if op == 0x06]


def read_damaged(path: Path) -> tuple[pl.DataFrame, str | None]:
    """read_log and its truncation warning (None if it gave none)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frame = embcore.read_log(path)
    truncated = [str(w.message) for w in caught if issubclass(w.category, TruncatedLogWarning)]
    return frame, truncated[0] if truncated else None


def assert_true_prefix(frame: pl.DataFrame, warning: str | None, simulated: dict[str, np.ndarray]) -> int:
    """Every row equals the true row at its index bitwise; fewer rows than the truth ⇒ a warning."""
    n = frame.height
    assert frame.columns == list(simulated) and n <= len(simulated["time"])
    for name, values in simulated.items():
        assert np.array_equal(frame[name].to_numpy().view(np.uint64), values[:n].view(np.uint64)), name
    assert n == len(simulated["time"]) or warning is not None
    return n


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
    with pytest.raises(LogError, match="is a directory"):
        embcore.read_log(tmp_path)


@pytest.fixture(scope="module")
def killed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, float]:
    """The log of a run killed (SIGKILL) after 6 s simulated, and the simulated time reached."""
    path = tmp_path_factory.mktemp("killed") / "killed.mcap"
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
    return path, simulated


def test_killed_run_leaves_a_readable_log(killed: tuple[Path, float], capsys: pytest.CaptureFixture[str]) -> None:
    path, simulated = killed
    frame, warning = read_damaged(path)
    # Everything up to the last chunk the writer thread flushed survives: the simulation waits
    # for one flush before it asks for the next, so at most two flush periods (1 s each) and the
    # chunk in hand (0.5 s) are lost.
    assert frame["time"].max() >= simulated - 0.5 - 2.0 - 1e-9
    assert np.all(np.diff(frame["time"].to_numpy()) > 0)
    assert warning is not None and "ends without its summary" in warning and "embcore log recover" in warning
    assert f"read the intact prefix: {frame.height} rows, t ≤ {frame['time'][-1]!r} s" in warning
    assert main(["info", str(path)]) == 0
    assert "TRUNCATED" in capsys.readouterr().out


def test_recover_rewrites_a_killed_runs_log(killed: tuple[Path, float], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, _ = killed
    broken, warning = read_damaged(path)
    assert warning is not None
    fixed = tmp_path / "fixed.mcap"
    assert main(["log", "recover", str(path), "-o", str(fixed)]) == 0
    assert f"{broken.height} rows" in capsys.readouterr().out
    with warnings.catch_warnings():
        warnings.simplefilter("error", TruncatedLogWarning)
        frame = embcore.read_log(fixed)
    assert frame.columns == broken.columns
    for name in frame.columns:
        assert frame[name].to_numpy().view(np.uint64).tolist() == broken[name].to_numpy().view(np.uint64).tolist(), name
    info, broken_info = log_info(fixed), log_info(path)
    assert not info.truncated and info.metadata == broken_info.metadata and info.scenario == broken_info.scenario
    # Never overwrites, and a source that is not a log is an error naming it.
    before = fixed.read_bytes()
    with pytest.raises(LogExistsError, match="exists already"):
        recover_log(path, fixed)
    assert fixed.read_bytes() == before
    assert main(["log", "recover", str(path), "-o", str(fixed)]) == 2
    assert "exists already" in capsys.readouterr().err
    with pytest.raises(LogError, match="absent.mcap"):
        recover_log(tmp_path / "absent.mcap", tmp_path / "out.mcap")
    garbage = damaged_copy(tmp_path, MAGIC + b"\xff" * 1000, "garbage.mcap")
    with pytest.raises(LogError, match="no intact rows to recover"):
        recover_log(garbage, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()


@needs_rerun
def test_rerun_rejects_a_killed_runs_log_and_accepts_it_recovered(killed: tuple[Path, float], tmp_path: Path) -> None:
    path, _ = killed
    check = ["rerun", "mcap", "check"]
    before = subprocess.run([*check, str(path)], capture_output=True, text=True, timeout=120, env=RERUN_ENV)
    assert before.returncode != 0
    fixed = tmp_path / "fixed.mcap"
    recovered = recover_log(path, fixed)
    assert recovered.rows > 0 and "ends without its summary" in str(recovered.problem)
    after = subprocess.run([*check, str(fixed)], capture_output=True, text=True, timeout=120, env=RERUN_ENV)
    assert after.returncode == 0, after.stdout + after.stderr
    assert "/embcore/blocks" in after.stdout and "/embcore/preview" in after.stdout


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


@needs_rerun
def test_rerun_checks_and_converts(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    path, _ = logged
    env = RERUN_ENV
    check = subprocess.run(["rerun", "mcap", "check", str(path)], capture_output=True, text=True, timeout=120, env=env)
    assert check.returncode == 0, check.stderr
    assert "/embcore/blocks" in check.stdout and "/embcore/preview" in check.stdout
    rrd = tmp_path / "run.rrd"
    convert = subprocess.run(["rerun", "mcap", "convert", str(path), "-o", str(rrd)], capture_output=True, text=True, timeout=120, env=env)
    assert convert.returncode == 0, convert.stderr
    verify = subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120, env=env)
    assert verify.returncode == 0, verify.stderr


# --- damage: each reproducer of the fuzz session --------------------------------------------


def damaged_copy(tmp_path: Path, data: bytes | bytearray, name: str) -> Path:
    path = tmp_path / name
    path.write_bytes(bytes(data))
    return path


def info_output(path: Path, timeout: float = 60) -> str:
    """``embcore info PATH`` in a subprocess (a hang fails the test after ``timeout`` s)."""
    done = subprocess.run([sys.executable, "-m", "embcore", "info", str(path)], capture_output=True, text=True, timeout=timeout)
    assert "internal error" not in done.stderr and done.returncode in (0, 2), done.stderr
    return done.stdout + done.stderr


def test_a_raised_uncompressed_size_does_not_hang(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    path, simulated = logged
    data = path.read_bytes()
    for k, (at, _) in enumerate(chunks(data)):
        damaged = bytearray(data)
        field = at + 9 + 16  # opcode, length, message start and end time: then uncompressed_size
        size = int.from_bytes(damaged[field : field + 8], "little")
        damaged[field : field + 8] = (size + 1).to_bytes(8, "little")
        copy = damaged_copy(tmp_path, damaged, f"size-{k}.mcap")
        assert "TRUNCATED" in info_output(copy)
        frame, warning = read_damaged(copy)
        assert_true_prefix(frame, warning, simulated)
        assert warning is not None and f"{size + 1}" in warning


def test_foreign_bytes_after_the_magic_are_damage_not_an_internal_error(tmp_path: Path) -> None:
    copy = damaged_copy(tmp_path, MAGIC + b"\xff" * 1000, "ff.mcap")
    frame, warning = read_damaged(copy)
    assert frame.height == 0 and warning is not None and "ends inside a record" in warning
    assert "TRUNCATED" in info_output(copy)


def test_flipped_length_bytes_are_damage_not_an_internal_error(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    """Every byte of every record length and of every chunk's compressed length flipped (the
    "capacity overflow" panics came from such flips)."""
    path, simulated = logged
    data = path.read_bytes()
    fields = [at + 1 for at, _, _ in records(data)] + [at + 9 + 36 for at, _ in chunks(data)]
    copy = tmp_path / "flipped.mcap"
    for field in fields:
        for byte in range(8):
            damaged = bytearray(data)
            damaged[field + byte] ^= 0xFF
            copy.write_bytes(bytes(damaged))
            try:
                frame, warning = read_damaged(copy)
            except LogError as error:
                assert "internal error" not in str(error)
                continue
            assert_true_prefix(frame, warning, simulated)


def test_a_chunk_failing_its_crc_contributes_no_rows(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, simulated = logged
    data = path.read_bytes()
    at, length = chunks(data)[2]
    before, _ = read_damaged(damaged_copy(tmp_path, data[:at], "before.mcap"))
    damaged = bytearray(data)
    damaged[at + 9 + 24] ^= 0x01  # the chunk's CRC: its data is intact, its CRC no longer matches
    copy = damaged_copy(tmp_path, damaged, "crc.mcap")
    frame, warning = read_damaged(copy)
    assert assert_true_prefix(frame, warning, simulated) == before.height < len(simulated["time"])
    assert warning is not None and "fails its CRC" in warning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLogWarning)
        assert main(["analyze", str(copy)]) == 0
    assert "TRUNCATED" in capsys.readouterr().out
    # Flipped bytes in the compressed data: whatever zstd makes of them, no damaged row (the
    # chunk's rows are all dropped, or all true when the flip left the decompressed bytes alone).
    failed_crc = 0
    for offset in range(at + 60, at + length, 97):
        damaged = bytearray(data)
        damaged[offset] ^= 0x40
        copy.write_bytes(bytes(damaged))
        frame, warning = read_damaged(copy)
        assert assert_true_prefix(frame, warning, simulated) in (before.height, len(simulated["time"]))
        assert warning is not None
        failed_crc += "fails its CRC" in warning
    assert failed_crc > 0


def test_a_log_cut_at_a_chunk_end_is_truncated(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, simulated = logged
    data = path.read_bytes()
    for k, (at, length) in enumerate(chunks(data)):
        copy = damaged_copy(tmp_path, data[: at + length], f"cut-{k}.mcap")
        frame, warning = read_damaged(copy)
        assert_true_prefix(frame, warning, simulated)
        assert warning is not None and "ends without its summary" in warning
        assert main(["info", str(copy)]) == 0
        out = capsys.readouterr().out
        assert "TRUNCATED" in out and "warning: " in out


def test_non_finite_time_ends_the_prefix(logged: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    """A log whose block holds a NaN time (rewritten with the mcap package) is read up to that
    block, with a warning: no row is dropped silently."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    from mcap_protobuf.decoder import DecoderFactory

    path, simulated = logged
    copy = tmp_path / "nan.mcap"
    with path.open("rb") as source, copy.open("wb") as sink:
        writer = Writer(sink, compression=CompressionType.ZSTD)
        writer.start()
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        blocks = 0
        for schema, channel, message, decoded in make_reader(source, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert schema is not None
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, schemas[schema.id])
            data = message.data
            if channel.topic == "/embcore/blocks":
                blocks += 1
                if blocks == 4:
                    decoded.columns[0].values[7] = float("nan")
                    data = decoded.SerializeToString()
                    first_row = decoded.first_row
            writer.add_message(channels[channel.id], message.log_time, data, message.publish_time, message.sequence)
        writer.finish()
    frame, warning = read_damaged(copy)
    assert frame.height == first_row > 0 and frame["time"].is_finite().all()
    assert frame["clamp_force"].to_numpy().tolist() == simulated["clamp_force"][:first_row].tolist()
    assert warning is not None and f"has time NaN at row {first_row + 7} (non-finite" in warning


def test_two_gigabyte_sparse_files_cost_no_memory(tmp_path: Path) -> None:
    script = textwrap.dedent(f"""
        import os, resource, time, warnings
        import embcore
        from embcore.errors import LogError
        foreign, magic = {str(tmp_path / "foreign.mcap")!r}, {str(tmp_path / "magic.mcap")!r}
        with open(magic, "wb") as f:
            f.write({MAGIC!r})
        for path in (foreign, magic):
            open(path, "ab").close()
            os.truncate(path, 2 << 30)
        before, start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, time.perf_counter()
        try:
            embcore.read_log(foreign)
        except LogError as error:
            assert "not an MCAP file" in str(error), error
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert embcore.read_log(magic).height == 0
        assert "reserved opcode" in str(caught[0].message), caught
        print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before, time.perf_counter() - start)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    grown_kib, seconds = done.stdout.split()
    assert int(grown_kib) < 50_000 and float(seconds) < 5.0


def test_the_mutation_fuzzer_finds_nothing(tmp_path: Path) -> None:
    """A short seeded run of ``benchmarks/fuzz_log.py`` (the long one: see benchmarks/README.md)."""
    command = [sys.executable, str(ROOT / "benchmarks" / "fuzz_log.py"), "--cases", "300", "--seed", "11", "--timeout", "30"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["cases"] == 300 and result["chunks"] >= 4
    assert [result[k] for k in ("hangs", "panics", "crashes", "damaged_rows_yielded", "silent_truncations")] == [0] * 5, result["findings"]
    assert result["prefix_with_warning"] > 0
