"""Rig recordings of one simulated experiment, written with the real writers (asammdf, polars,
the ``mcap`` writer), for the recording tests.

The experiment: a short D-optimal clamp design run on Table 4.3, logged by embcore. Each
recording holds the same measured force and speed at 1 kHz (sample-and-hold at 5 kHz in the
single-rate files) and the motor current or torque at 5 kHz, in the units and conventions a rig
would use; none carries embcore's channel names.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl

from embcore import Params
from embcore.ident import design_experiment
from embcore.ident.experiment import designed_force, run_experiment
from embcore.io import read_log

KT = Params.nominal().Kt
#: The MCAP recordings' clock: nanoseconds since the epoch, as a rig's logger stamps them.
EPOCH_NS = 1_766_400_000_123_456_789

MDF_MAP = """
[channels]
clamp_force = { source = "EMB_Fcl", unit = "kN" }
motor_speed = { source = "nMot", unit = "1/min" }
motor_current = { source = "Iq_act", unit = "mA", sign = -1 }
clamp_force_reference = "EMB_FclReq"
[resample]
rate = 5000.0
"""

CSV_MAP = """
[time]
source = "Zeit"
unit = "ms"
[channels]
clamp_force = "EMB_Fcl"
motor_speed = "nMot"
current = "Iq"
clamp_force_reference = "EMB_FclReq"
[csv]
delimiter = ";"
decimal = ","
header_row = 2
"""

PARQUET_MAP = """
[time]
source = "t_s"
[channels]
clamp_force = "fcl_n"
motor_speed = { source = "w_mot", unit = "rad/s" }
motor_torque = { source = "tq_mot", unit = "N*m" }
"""

MCAP_MAP = """
[channels]
clamp_force = { source = "/emb/state.clamp_force", unit = "N" }
motor_speed = { source = "/emb/state.motor.speed", unit = "rpm" }
motor_torque = { source = "/emb/drive.torque", unit = "N*m" }
clamp_force_reference = { source = "/emb/request.force", unit = "kN" }
[resample]
rate = 5000.0
"""

PROTOBUF_MAP = """
[channels]
clamp_force = { source = "/rig/force.value", unit = "kN" }
motor_speed = { source = "/rig/speed.value", unit = "rad/s" }
motor_torque = { source = "/rig/torque.value", unit = "N*m" }
"""


def write_recordings(folder: Path) -> dict[str, Path]:
    """The embcore log and the four recordings of one experiment, with their maps."""
    design = design_experiment(Params.nominal(), 0.3, seed=0, starts=1, max_iterations=20, candidates=16)
    reference = designed_force(design, Params.nominal())
    paths = {"log": folder / "log.mcap"}
    run_experiment(Params.optimised(), reference, seed=3, name="rig", log_path=paths["log"])
    log = read_log(paths["log"])
    t = log["time"].to_numpy()
    force, speed = log["measured_clamp_force"].to_numpy(), log["measured_motor_speed"].to_numpy()
    torque, request = log["motor_torque"].to_numpy(), log["clamp_force_reference"].to_numpy()
    paths["mdf"] = _mdf(folder / "rig.mf4", t, force, speed, torque, request)
    paths["csv"] = folder / "rig.csv"
    rows = pl.DataFrame({"Zeit": t * 1e3, "EMB_Fcl [kN]": force / 1e3, "nMot [1/min]": speed * 60 / (2 * np.pi), "Iq [A]": torque / KT,
                         "EMB_FclReq [kN]": request / 1e3})  # fmt: skip
    text = rows.write_csv(separator=";", float_precision=9).replace(".", ",")
    paths["csv"].write_text("# logger export\n# EMB rig 3\n" + text)
    paths["parquet"] = folder / "rig.parquet"
    pl.DataFrame({"t_s": t, "fcl_n": force, "w_mot": speed, "tq_mot": torque}).write_parquet(paths["parquet"])
    paths["mcap"] = _mcap(folder / "rig.mcap", t, force, speed, torque, request)
    paths["protobuf"] = _protobuf(folder / "rig-protobuf.mcap", t, force, speed, torque)
    for kind, text in (("mdf", MDF_MAP), ("csv", CSV_MAP), ("parquet", PARQUET_MAP), ("mcap", MCAP_MAP), ("protobuf", PROTOBUF_MAP)):
        paths[f"{kind}_map"] = folder / f"{kind}.toml"
        paths[f"{kind}_map"].write_text(text)
    return paths


def _mdf(path: Path, t: np.ndarray, force: np.ndarray, speed: np.ndarray, torque: np.ndarray, request: np.ndarray) -> Path:
    """Three channel groups at 100 Hz, 1 kHz and 5 kHz; int16 raw values with linear conversions."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    slow, medium = slice(0, None, 50), slice(0, None, 5)
    mdf.append([Signal(request[slow] / 1e3, t[slow], name="EMB_FclReq", unit="kN")])
    mdf.append([
        Signal(np.round(force[medium]).astype(np.int16), t[medium], name="EMB_Fcl", unit="kN", conversion={"a": 1e-3, "b": 0.0}),
        Signal(np.round(speed[medium] * 600 / (2 * np.pi)).astype(np.int16), t[medium], name="nMot", unit="1/min",
               conversion={"a": 0.1, "b": 0.0}),
    ])  # fmt: skip
    mdf.append([Signal(np.round(-torque / KT * 100).astype(np.int16), t, name="Iq_act", unit="mA", conversion={"a": 10.0, "b": 0.0})])
    mdf.save(path)
    return path


def _mcap(path: Path, t: np.ndarray, force: np.ndarray, speed: np.ndarray, torque: np.ndarray, request: np.ndarray) -> Path:
    """JSON messages on three topics at 1 kHz, 5 kHz and 100 Hz, written by the mcap writer."""
    from mcap.writer import Writer

    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="rig-logger")
        schema = writer.register_schema(name="object", encoding="jsonschema", data=b'{"type": "object"}')
        state = writer.register_channel(topic="/emb/state", message_encoding="json", schema_id=schema)
        drive = writer.register_channel(topic="/emb/drive", message_encoding="json", schema_id=schema)
        request_topic = writer.register_channel(topic="/emb/request", message_encoding="json", schema_id=schema)
        for k, time in enumerate(t):
            stamp = EPOCH_NS + int(round(time * 1e9))
            writer.add_message(drive, log_time=stamp, publish_time=stamp, data=json.dumps({"torque": torque[k]}).encode())
            if k % 5 == 0:
                message = {"clamp_force": force[k], "motor": {"speed": speed[k] * 60 / (2 * np.pi)}, "status": "ok"}
                writer.add_message(state, log_time=stamp, publish_time=stamp, data=json.dumps(message).encode())
            if k % 50 == 0:
                writer.add_message(request_topic, log_time=stamp, publish_time=stamp, data=json.dumps({"force": request[k] / 1e3}).encode())
        writer.finish()
    return path


def _protobuf(path: Path, t: np.ndarray, force: np.ndarray, speed: np.ndarray, torque: np.ndarray) -> Path:
    """Protobuf messages (``google.protobuf.DoubleValue``, schema in the file) at 1 kHz and 5 kHz,
    written by mcap-protobuf-support's writer."""
    from google.protobuf.wrappers_pb2 import DoubleValue
    from mcap_protobuf.writer import Writer

    with open(path, "wb") as f, Writer(f) as writer:
        for k, time in enumerate(t):
            stamp = EPOCH_NS + int(round(time * 1e9))
            writer.write_message("/rig/torque", DoubleValue(value=torque[k]), log_time=stamp, publish_time=stamp)
            if k % 5 == 0:
                writer.write_message("/rig/force", DoubleValue(value=force[k] / 1e3), log_time=stamp, publish_time=stamp)
                writer.write_message("/rig/speed", DoubleValue(value=speed[k]), log_time=stamp, publish_time=stamp)
    return path
