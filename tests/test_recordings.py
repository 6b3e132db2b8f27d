"""Rig recordings in: each format written by its real writer, read through a channel map, gives
the same identification as the embcore log of the same experiment; bad recordings and maps get
errors that say what is wrong."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from embcore.errors import RecordingError
from embcore.ident import OemResult, estimate_oem, experiment_from_log, experiment_from_recording
from embcore.io import read_recording, suggest_map
from embcore.io.recording import ChannelMap, ImplausibleChannelWarning, channel_summary

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rig_recordings import CSV_MAP, MDF_MAP, PARQUET_MAP, write_recordings  # noqa: E402

FORMATS = ("mdf", "csv", "parquet", "mcap", "protobuf")


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return write_recordings(tmp_path_factory.mktemp("rig"))


def fit(torque: np.ndarray, measurements: np.ndarray) -> OemResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return estimate_oem(torque, measurements)


@pytest.fixture(scope="module")
def from_log(files: dict[str, Path]) -> OemResult:
    # The rig's torque is what it measured: the log's exact torque, no re-drawn sensor noise.
    experiment = experiment_from_log(files["log"], torque_noise_std=0.0)
    return fit(experiment.torque, experiment.measurements)


@pytest.mark.parametrize("kind", FORMATS)
def test_every_format_identifies_as_the_embcore_log(kind: str, files: dict[str, Path], from_log: OemResult) -> None:
    recording = read_recording(files[kind], files[f"{kind}_map"])
    assert recording.format == ("mcap" if kind == "protobuf" else kind) and not recording.gaps
    assert recording.frame["time"][0] == 0.0 and abs(recording.rate - 5000.0) < 1e-6
    experiment = experiment_from_recording(recording)
    estimate = fit(experiment.torque, experiment.measurements)
    for name, a, b, se in zip(estimate.names, from_log.p_bar, estimate.p_bar, from_log.standard_error):
        assert abs(b - a) <= max(0.005 * abs(a), 0.3 * se), (kind, name, a, b, se)


def test_channels_at_three_rates_and_their_units(files: dict[str, Path]) -> None:
    recording = read_recording(files["mdf"], files["mdf_map"])
    rates = {k: round(v) for k, v in recording.rates.items()}
    assert rates == {"clamp_force": 1000, "motor_speed": 1000, "current": 5000, "clamp_force_reference": 100}
    log = experiment_from_log(files["log"], torque_noise_std=0.0)
    experiment = experiment_from_recording(recording)
    # int16 raw values: 1 N, 0.1 rpm and 10 mA steps.
    assert np.max(np.abs(experiment.measurements[:, 0] - log.measurements[:, 0])) <= 0.5 + 1e-9
    assert np.max(np.abs(experiment.measurements[:, 1] - log.measurements[:, 1])) <= 0.1 * np.pi / 60 + 1e-9
    assert np.max(np.abs(experiment.torque - log.torque)) <= 0.005 * 0.0465 * 1.01
    assert "Iq_act [mA] ×(−1)" in recording.metadata["channel.current"]


def test_suggested_map_reads_the_recording(files: dict[str, Path], tmp_path: Path) -> None:
    text = suggest_map(files["mdf"])
    assert 'clamp_force = { source = "EMB_Fcl", unit = "kN"' in text
    assert 'clamp_force_reference = { source = "EMB_FclReq"' in text and 'source = "nMot"' in text
    path = tmp_path / "suggested.toml"
    path.write_text(text)
    recording = read_recording(files["mdf"], path)
    assert {"clamp_force", "motor_speed", "current", "motor_torque"} <= set(recording.frame.columns)


def test_channel_summary_lists_rates_and_units(files: dict[str, Path]) -> None:
    source, rows = channel_summary(files["mcap"])
    by_name = {r["name"]: r for r in rows}
    assert source.format == "mcap" and "/emb/state.status" not in by_name
    assert round(float(by_name["/emb/state.motor.speed"]["rate"])) == 1000  # type: ignore[arg-type]
    assert round(float(by_name["/emb/request.force"]["rate"])) == 100  # type: ignore[arg-type]


def test_a_gap_is_reported_and_never_bridged(files: dict[str, Path], tmp_path: Path) -> None:
    import polars as pl

    frame = pl.read_parquet(files["parquet"])
    holed = frame.filter((pl.col("t_s") < 0.1) | (pl.col("t_s") > 0.12))
    holed.write_parquet(tmp_path / "holed.parquet")
    with pytest.warns(RuntimeWarning, match="no samples from"):
        recording = read_recording(tmp_path / "holed.parquet", files["parquet_map"])
    assert recording.gaps and abs(recording.gaps[0].start - 0.1) < 1e-3
    force = recording.frame["clamp_force"].to_numpy()
    time = recording.frame["time"].to_numpy()
    assert np.all(np.isnan(force[(time > 0.1005) & (time < 0.1195)]))
    with pytest.raises(RecordingError, match="gap"):
        experiment_from_recording(recording)
    part = experiment_from_recording(recording, segment=(0.13, 0.29))
    assert part.torque.size == 160


def test_implausible_magnitudes_warn_naming_the_channel(files: dict[str, Path]) -> None:
    wrong = ChannelMap.from_toml(MDF_MAP.replace('{ source = "EMB_Fcl", unit = "kN" }', '{ source = "EMB_Fcl", unit = "MN" }'))
    with pytest.warns(ImplausibleChannelWarning, match="clamp_force .*EMB_Fcl.* 3× Fcl_max"):
        read_recording(files["mdf"], wrong)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImplausibleChannelWarning)
        read_recording(files["mdf"], files["mdf_map"])
    import polars as pl

    from embcore import Params

    angle = np.degrees(float(Params.nominal().motor_angle(20e3)))  # 20 kN's angle written in degrees
    frame = pl.DataFrame({"time": [0.0, 0.001, 0.002], "phi": [0.0, angle / 2, angle]})
    path = files["parquet"].parent / "angle.parquet"
    frame.write_parquet(path)
    with pytest.warns(ImplausibleChannelWarning, match="motor_angle .*phi.* degrees or turns"):
        read_recording(path, ChannelMap.from_toml('[channels]\nmotor_angle = { source = "phi", unit = "rad" }\n'))


def _write(tmp_path: Path, name: str, content: bytes | str) -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


BAD_MAPS = [
    ("unknown channel", MDF_MAP.replace("clamp_force = {", "clamp_forse = {"), r"clamp_forse is not an embcore channel \(did you mean clamp_force"),
    ("unknown key", MDF_MAP + "\n[filter]\norder = 2\n", r"unknown key filter"),
    ("unknown entry key", MDF_MAP.replace('unit = "mA"', 'unit = "mA", scale = 2'), r"unknown key channels.motor_current.scale"),
    ("bad sign", MDF_MAP.replace("sign = -1", "sign = 2"), r"motor_current.sign = 2; allowed 1 or -1"),
    ("bad rate", MDF_MAP.replace("rate = 5000.0", "rate = -1.0"), r"resample.rate = -1.0; allowed a finite number > 0"),
    ("no source", MDF_MAP.replace('{ source = "EMB_Fcl", unit = "kN" }', '{ unit = "kN" }'), r"channels.clamp_force needs source"),
    ("mapped twice", MDF_MAP.replace('= "EMB_FclReq"', '= "EMB_FclReq"\ncurrent = "Iq_act"'), r"maps current a second time"),
    ("not TOML", "[channels\nclamp_force = 1", r"not valid TOML"),
    ("bad decimal", MDF_MAP + '\n[csv]\ndecimal = ";"\n', r"csv.decimal = ';'"),
    ("empty channels", "[channels]\n", r"\[channels\] is empty"),
]


@pytest.mark.parametrize(("case", "text", "message"), BAD_MAPS, ids=[c for c, _, _ in BAD_MAPS])
def test_bad_maps_are_errors_naming_the_key(case: str, text: str, message: str) -> None:
    with pytest.raises(RecordingError, match=message):
        ChannelMap.from_toml(text)


def test_bad_recordings_are_errors_saying_what_is_wrong(files: dict[str, Path], tmp_path: Path) -> None:
    import polars as pl

    frame = pl.read_parquet(files["parquet"])
    repeated = pl.concat([frame.head(10), frame.slice(9, 1), frame.slice(10)])
    backwards = frame.with_columns(pl.when(pl.int_range(pl.len()) == 20).then(0.0).otherwise(pl.col("t_s")).alias("t_s"))
    cases: list[tuple[str, Path, str | ChannelMap | Path | None, str]] = [
        ("missing channel", files["mdf"], MDF_MAP.replace('"EMB_Fcl"', '"EMB_Fc"'), r"no channel 'EMB_Fc'; close matches: EMB_Fcl"),
        ("not a force unit", files["mdf"], MDF_MAP.replace('unit = "kN" }', 'unit = "A" }', 1), r"unit 'A' of EMB_Fcl is not a force unit"),
        ("unit pint cannot read", files["mdf"], MDF_MAP.replace('unit = "1/min"', 'unit = "furlongz"'), r"unit 'furlongz' of nMot: pint cannot read it"),
        ("repeated time", _parquet(tmp_path, "repeated", repeated), files["parquet_map"], r"time repeats at sample 10"),
        ("backward time", _parquet(tmp_path, "backwards", backwards), files["parquet_map"], r"time goes backwards at sample 20"),
        ("no map", files["mdf"], None, r"needs a channel map .*embcore map suggest"),
        ("empty file", _write(tmp_path, "empty.mf4", b""), MDF_MAP, r"is empty"),
        ("truncated MCAP", _write(tmp_path, "cut.mcap", files["mcap"].read_bytes()[:300]), files["mcap_map"], r"not a readable MCAP|cannot decode"),
        ("damaged MDF", _write(tmp_path, "bad.mf4", b"MDF     " + b"\x00" * 64), MDF_MAP, r"not a readable MDF"),
        ("CSV without time", _write(tmp_path, "notime.csv", "a;b\n1;2\n3;4\n"), '[channels]\nclamp_force = "a"\n[csv]\ndelimiter = ";"\n', r"no time column"),
        ("text column", _write(tmp_path, "text.csv", "time,f\n0,a\n1,b\n"), '[channels]\nclamp_force = "f"\n', r"column 'f' is not numeric"),
        ("no common span", _disjoint_mdf(tmp_path), '[channels]\nclamp_force = "A"\nmotor_speed = "B"\n', r"no common time span \(clamp_force 0–0.099 s, motor_speed 1–1.099 s\)"),
        ("empty channel", _write(tmp_path, "sparse.csv", "time,f,w\n0,1,\n0.001,2,\n0.002,3,\n"), '[channels]\nclamp_force = "f"\nmotor_speed = "w"\n', r"motor_speed \(w\) has 0 sample"),
        ("time unit", files["csv"], CSV_MAP.replace('unit = "ms"', 'unit = "kN"'), r"unit 'kN' of time column 'Zeit' is not a time unit"),
        ("damaged parquet", _write(tmp_path, "bad.parquet", b"PAR1" + b"\x00" * 64), PARQUET_MAP, r"not a readable parquet file"),
    ]
    for case, path, mapping, message in cases:
        cmap = ChannelMap.from_toml(mapping) if isinstance(mapping, str) else mapping
        with pytest.raises(RecordingError, match=message):
            read_recording(path, cmap)
    with pytest.raises(RecordingError, match="time.source and time.unit apply to CSV and parquet"):
        read_recording(files["mdf"], ChannelMap.from_toml('[time]\nsource = "t"\n' + MDF_MAP))
    short = read_recording(files["parquet"], files["parquet_map"])
    with pytest.raises(RecordingError, match="too short"):
        experiment_from_recording(short, segment=(0.0, 0.02))
    with pytest.raises(RecordingError, match="ends after the recording"):
        experiment_from_recording(short, segment=(0.1, 5.0))


def _disjoint_mdf(tmp_path: Path) -> Path:
    from asammdf import MDF, Signal

    t = np.arange(100) * 1e-3
    mdf = MDF(version="4.10")
    mdf.append([Signal(np.ones(100), t, name="A", unit="N")])
    mdf.append([Signal(np.ones(100), t + 1.0, name="B", unit="rad/s")])
    return Path(mdf.save(tmp_path / "disjoint.mf4"))


def _parquet(tmp_path: Path, name: str, frame: object) -> Path:
    path = tmp_path / f"{name}.parquet"
    frame.write_parquet(path)  # type: ignore[attr-defined]
    return path


def test_mdf_without_asammdf_names_the_extra(files: dict[str, Path]) -> None:
    code = ("import sys; sys.modules['asammdf'] = None\n"
            "from embcore.io import read_recording\n"
            f"read_recording({str(files['mdf'])!r}, {str(files['mdf_map'])!r})\n")  # fmt: skip
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode != 0 and "embcore[recordings]" in result.stderr, result.stderr[-500:]


def test_commands_on_recordings(files: dict[str, Path], from_log: OemResult, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from embcore.cli import main

    assert main(["info", str(files["mdf"])]) == 0
    out = capsys.readouterr().out
    assert "mdf recording, 4 channels" in out and "Iq_act" in out and "5000" in out
    assert main(["map", "suggest", str(files["csv"])]) == 0
    suggested = capsys.readouterr().out
    assert 'delimiter = ";"' in suggested and 'source = "Zeit"' in suggested and "ms?" in suggested
    assert main(["identify", str(files["mdf"]), "--map", str(files["mdf_map"]), "--json"]) == 0
    estimate = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["estimates"][0]["p_bar"]
    for name, a, se in zip(from_log.names, from_log.p_bar, from_log.standard_error):
        assert abs(estimate[name] - a) <= max(0.005 * abs(a), 0.3 * se), (name, estimate[name], a)
    assert main(["identify", str(files["csv"])]) == 2
    assert "needs a channel map" in capsys.readouterr().err
    assert main(["identify", str(files["parquet"]), "--map", str(files["parquet_map"]), "--segment", "0.2:0.1"]) == 2
    assert "segment" in capsys.readouterr().err


def test_convert_gives_an_embcore_log_that_identifies_alike(files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from embcore.cli import main
    from embcore.io import read_log

    out, rrd = tmp_path / "rig-converted.mcap", tmp_path / "rig.rrd"
    assert main(["convert", str(files["mdf"]), "--map", str(files["mdf_map"]), "-o", str(out), "--rerun", "save", str(rrd)]) == 0
    assert "1501 rows at 5000 Hz" in capsys.readouterr().out and rrd.stat().st_size > 0
    log = read_log(out)
    recording = read_recording(files["mdf"], files["mdf_map"])
    assert np.array_equal(log["measured_clamp_force"].to_numpy(), recording.frame["clamp_force"].to_numpy())
    assert np.array_equal(log["motor_torque"].to_numpy(), recording.frame["motor_torque"].to_numpy())
    a = experiment_from_log(out, torque_noise_std=0.0)
    b = experiment_from_recording(recording)
    assert np.array_equal(a.torque, b.torque) and np.array_equal(a.measurements, b.measurements)
    assert main(["convert", str(files["mdf"]), "--map", str(files["mdf_map"]), "-o", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err


def test_validate_replays_the_12_kN_step_as_fig_4_6(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    import polars as pl

    from embcore import Params
    from embcore.cli import main
    from embcore.ident.replay import replay
    from embcore.reproduce.ch4 import _validation_runs

    step = _validation_runs()["step"]  # the record of Fig. 4.6
    # What a rig logs at the 1 kHz control rate: the torque command held over each sample.
    held = np.append(step.torque, step.torque[-1])
    pl.DataFrame({"t": step.time, "F": step.measurements[:, 0], "w": step.measurements[:, 1], "u": held}).write_parquet(tmp_path / "step.parquet")
    (tmp_path / "step.toml").write_text('[time]\nsource = "t"\n[channels]\nclamp_force = "F"\nmotor_speed = "w"\nmotor_torque = "u"\n')
    args = ["validate", str(tmp_path / "step.parquet"), "--map", str(tmp_path / "step.toml"), "--torque", "held",
            "--params", "nominal", "--params", "optimised", "--json", "--plot", str(tmp_path / "step.png")]  # fmt: skip
    assert main(args) == 0
    fits = {r["parameters"]: r for r in json.loads(capsys.readouterr().out)["replays"]}
    # Fig. 4.6 maps the measured initial force (27 N of noise here) to an angle on the truth's
    # curve for every set; a rig has no truth, so validate uses each set's own curve. For the
    # truth the two are the same replay; for Table 3.1 they differ by 0.26 %.
    truth = Params.optimised()
    x0 = (float(truth.motor_angle(max(step.measurements[0, 0], 0.0))), float(step.measurements[0, 1]))
    for name, params, tolerance in (("nominal", Params.nominal(), 5e-3), ("optimised", truth, 1e-12)):
        fig_4_6 = replay(step, params, x0=x0).rmse_force
        assert abs(fits[name]["rmse_force_N"] - fig_4_6) <= tolerance * fig_4_6, (name, fits[name], fig_4_6)
    assert fits["optimised"]["rmse_force_N"] < 0.2 * fits["nominal"]["rmse_force_N"]
    assert (tmp_path / "step.png").stat().st_size > 0


def test_analyze_a_recording_against_its_log(files: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    from embcore.analysis import analyze_recording

    report = analyze_recording(files["mdf"], files["mdf_map"], against=files["log"])
    figures = report.figures
    assert {"rmse_N", "peak_speed_rad/s", "clamp_force_rmse_vs_other_N"} <= set(figures)
    # The recording is the log's measurement; against the log's true force it differs by the
    # 20 N sensor noise, interpolated from 1 kHz to the 5 kHz base (variance 2/3: ≈ 16 N).
    assert 10.0 < figures["clamp_force_rmse_vs_other_N"] < 20.0
    assert "energy_J" not in figures  # no voltage recorded
    from embcore.cli import main

    assert main(["analyze", str(files["csv"]), "--map", str(files["csv_map"])]) == 0
    assert "rmse_N" in capsys.readouterr().out


def test_judder_amplitude_at_wheel_orders(tmp_path: Path) -> None:
    import polars as pl

    from embcore.analysis import analyze_recording

    t = np.arange(20000) * 1e-3
    wheel = 2 * np.pi * 5.0  # rad/s: orders at 5 and 10 Hz
    force = 8e3 + 120.0 * np.sin(wheel * t) + 40.0 * np.sin(2 * wheel * t + 0.3)
    pl.DataFrame({"time": t, "fcl": force, "nw": np.full(t.size, 300.0)}).write_parquet(tmp_path / "judder.parquet")
    (tmp_path / "judder.toml").write_text('[channels]\nclamp_force = "fcl"\nwheel_speed = { source = "nw", unit = "1/min" }\n')
    figures = analyze_recording(tmp_path / "judder.parquet", tmp_path / "judder.toml").figures
    assert abs(figures["mean_wheel_speed_rad/s"] - wheel) < 1e-9
    assert abs(figures["clamp_force_order1_N"] - 120.0) < 3.0 and abs(figures["clamp_force_order2_N"] - 40.0) < 3.0


def test_parameter_files_for_validate(tmp_path: Path) -> None:
    from embcore.scenario import ScenarioError, load_params

    (tmp_path / "p.toml").write_text('[plant]\npreset = "nominal"\noverrides = { TC = 0.2 }\n')
    assert load_params(tmp_path / "p.toml").TC == 0.2
    (tmp_path / "bad.toml").write_text('[plnt]\npreset = "nominal"\n')
    with pytest.raises(ScenarioError, match="unknown key plnt"):
        load_params(tmp_path / "bad.toml")
    with pytest.raises(ScenarioError, match="preset: nominal, optimised"):
        load_params("Table-9")


def test_the_reading_benchmark_runs(capsys: pytest.CaptureFixture[str]) -> None:
    # The smoke version of benchmarks/recordings.py (the hour-long one: benchmarks/README.md).
    import json

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from recordings import main as benchmark  # type: ignore[import-not-found]

    assert benchmark(["--minutes", "0.05", "--repeats", "1"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["samples"] == 30000 and result["ours_msamples_per_s"] > 0 and result["ratio"] > 0


def test_mdf_3_and_value_tables(tmp_path: Path) -> None:
    # An MDF 3 file (unit in the conversion block) with a value-to-text channel: read as numbers.
    from asammdf import MDF, Signal

    t = np.arange(0, 0.2, 1e-3)
    states = {"val_0": 0, "text_0": b"idle", "val_1": 1, "text_1": b"clamp", "val_2": 2, "text_2": b"release", "default": b"?"}
    mdf = MDF(version="3.30")
    mdf.append([Signal((np.arange(t.size) % 3).astype(np.uint8), t, name="EMB_State", conversion=states),
                Signal(np.arange(t.size).astype(np.int16), t, name="EMB_Fcl", unit="kN", conversion={"a": 0.01, "b": 0.5})])  # fmt: skip
    Path(mdf.save(tmp_path / "rig.mdf")).rename(tmp_path / "rig.dat")  # INCA's extension: recognised by content
    source, rows = channel_summary(tmp_path / "rig.dat")
    assert source.metadata["mdf.version"].startswith("3.") and {r["name"]: r["unit"] for r in rows}["EMB_Fcl"] == "kN"
    recording = read_recording(tmp_path / "rig.dat", ChannelMap.from_toml('[channels]\nclamp_force = "EMB_Fcl"\nvoltage = { source = "EMB_State", unit = "V" }\n'))
    assert np.allclose(recording.frame["clamp_force"].to_numpy(), (0.01 * np.arange(t.size) + 0.5) * 1e3)
    assert recording.frame["voltage"].to_list()[:4] == [0.0, 1.0, 2.0, 0.0]


def test_what_tools_write_for_time_units_and_missing_values(tmp_path: Path) -> None:
    import polars as pl
    from asammdf import MDF, Signal

    # A "time [ms]" header carries its unit; an empty cell is a missing sample of that channel
    # only, and several in a row are a gap.
    t = np.arange(200) * 1.0
    speed = np.where((t > 50) & (t < 60), np.nan, 1.0)
    pl.DataFrame({"time [ms]": t, "F [kN]": np.full(200, 2.0), "w [rad/s]": speed}).write_csv(tmp_path / "ms.csv")
    with pytest.warns(RuntimeWarning, match="motor_speed: no samples from 0.05 s to 0.06 s"):
        recording = read_recording(tmp_path / "ms.csv", ChannelMap.from_toml('[channels]\nclamp_force = "F"\nmotor_speed = "w"\n'))
    assert recording.rate == 1000.0 and recording.frame["clamp_force"][0] == 2000.0
    assert recording.rates["motor_speed"] == pytest.approx(1000.0) and len(recording.gaps) == 1
    # A datetime column counts from its first value.
    stamps = pl.datetime_range(pl.datetime(2026, 12, 22, 6, 0, 0), pl.datetime(2026, 12, 22, 6, 0, 1), interval="5ms", eager=True)
    pl.DataFrame({"timestamp": stamps, "fcl": np.ones(stamps.len())}).write_parquet(tmp_path / "dt.parquet")
    recording = read_recording(tmp_path / "dt.parquet", ChannelMap.from_toml('[channels]\nclamp_force = "fcl"\n'))
    assert recording.rate == 200.0 and recording.frame["time"][-1] == pytest.approx(1.0)
    # "-" is how MDF writes "no unit": the values are taken as SI; names are quoted in TOML.
    mdf = MDF(version="4.10")
    mdf.append([Signal(np.full(50, 3.0), np.arange(50) * 1e-3, name="nMot\\XCP:1", unit="-")])
    path = Path(mdf.save(tmp_path / "dash.mf4"))
    text = suggest_map(path)
    assert 'motor_speed = { source = "nMot\\\\XCP:1", unit = "-"' in text, text
    assert read_recording(path, ChannelMap.from_toml(text)).frame["motor_speed"][0] == 3.0


def test_an_mcap_topic_without_a_decoder_is_skipped(tmp_path: Path) -> None:
    from mcap.writer import Writer

    from rig_recordings import EPOCH_NS

    path = tmp_path / "mixed.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="rig-logger")
        cdr = writer.register_schema(name="sensor_msgs/msg/Image", encoding="ros2msg", data=b"uint8[] data")
        camera = writer.register_channel(topic="/camera", message_encoding="cdr", schema_id=cdr)
        schema = writer.register_schema(name="object", encoding="jsonschema", data=b'{"type": "object"}')
        state = writer.register_channel(topic="/emb/state", message_encoding="json", schema_id=schema)
        for k in range(100):
            stamp = EPOCH_NS + k * 1_000_000
            writer.add_message(camera, log_time=stamp, publish_time=stamp, data=b"\x00\x01")
            writer.add_message(state, log_time=stamp, publish_time=stamp, data=b'{"clamp_force": %d}' % (10 * k))
        writer.finish()
    recording = read_recording(path, ChannelMap.from_toml('[channels]\nclamp_force = "/emb/state.clamp_force"\n'))
    assert recording.metadata["not_decodable"] == "/camera" and recording.rate == 1000.0
    # The epoch clock keeps its resolution: 1 ms steps exactly, the values where they were.
    assert np.array_equal(recording.frame["clamp_force"].to_numpy(), 10.0 * np.arange(100))


def test_identify_a_segment_of_an_embcore_log(files: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from embcore.cli import main
    from embcore.ident.experiment import segment_experiment

    assert main(["identify", str(files["log"]), "--segment", "0.05:0.3", "--torque-noise", "0", "--json"]) == 0
    estimate = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["estimates"][0]["p_bar"]
    part = segment_experiment(experiment_from_log(files["log"], torque_noise_std=0.0), 0.05, 0.3)
    assert part.torque.size == 250 and part.time[0] == 0.0
    expected = fit(part.torque, part.measurements)  # the measured channels, as for the whole log
    for name, value in zip(expected.names, expected.p_bar):
        assert estimate[name] == pytest.approx(value, rel=1e-12), name
