"""Reading a long MDF 4 recording into the mapped embcore frame, against asammdf's own
``MDF.to_dataframe()`` in the same run.

What it measures
----------------
A recording of ``--minutes`` (60 by default) of 10 channels at 1 kHz, written by asammdf in one
channel group with int16 raw values and linear conversions (as CANape stores ECU signals):
clamp force and its request [kN], motor speed [1/min], current [mA], voltage [V], motor angle
[°] and four more. Timed, best of ``--repeats``:

* **ours**: ``embcore.io.read_recording(path, map)``: open, read the 10 channels (asammdf),
  convert units (pint), put them on one 1 kHz base, build the polars frame;
* **baseline**: ``asammdf.MDF(path).to_dataframe()``: the same file into a pandas DataFrame of
  physical values on the master time (no units, no resampling).

Throughput = 10 × samples per channel / wall time [M samples/s]; the ratio is ours / baseline
throughput (> 1: faster than asammdf's own frame). The last line printed is one JSON object.

Usage (from the repository root)::

    python benchmarks/recordings.py              # one hour: ≈ 1 min and 2 GB of memory
    python benchmarks/recordings.py --minutes 1  # smoke test
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

CHANNELS = (
    ("EMB_Fcl", "kN", 1e-3), ("EMB_FclReq", "kN", 1e-3), ("nMot", "1/min", 0.1), ("Iq_act", "mA", 10.0), ("Uq", "V", 0.002),
    ("phiMot", "°", 0.05), ("EMB_Tq", "Nm", 1e-4), ("TqReq", "Nm", 1e-4), ("nWhl", "1/min", 0.1), ("TqBrk", "Nm", 0.1),
)  # fmt: skip
MAP = """
[channels]
clamp_force = { source = "EMB_Fcl", unit = "kN" }
clamp_force_reference = { source = "EMB_FclReq", unit = "kN" }
motor_speed = { source = "nMot", unit = "1/min" }
current = { source = "Iq_act", unit = "mA" }
voltage = { source = "Uq", unit = "V" }
motor_angle = { source = "phiMot", unit = "°" }
motor_torque = { source = "EMB_Tq", unit = "Nm" }
torque_reference = { source = "TqReq", unit = "Nm" }
wheel_speed = { source = "nWhl", unit = "1/min" }
brake_torque = { source = "TqBrk", unit = "Nm" }
[resample]
rate = 1000.0
"""


def write(path: Path, minutes: float) -> int:
    from asammdf import MDF, Signal

    n = int(minutes * 60_000)
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(0)
    signals = []
    for k, (name, unit, factor) in enumerate(CHANNELS):
        raw = (12000 * np.sin(2 * np.pi * (0.3 + 0.1 * k) * t) + rng.normal(0, 50, n)).astype(np.int16)
        signals.append(Signal(raw, t, name=name, unit=unit, conversion={"a": factor, "b": 0.0}))
    mdf = MDF(version="4.10")
    mdf.append(signals)
    mdf.save(path)
    return n


def best(run: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    import warnings

    from asammdf import MDF

    from embcore.io import read_recording
    from embcore.io.recording import ChannelMap

    cmap = ChannelMap.from_toml(MAP)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "hour.mf4"
        n = write(path, args.minutes)

        def ours() -> object:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return read_recording(path, cmap)

        def baseline() -> object:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # asammdf 8.8 on pandas 3 warns of a deprecated keyword
                with MDF(path) as mdf:
                    return mdf.to_dataframe()

        frame = ours().frame  # type: ignore[attr-defined]
        assert frame.height == n and frame.width == 11, frame.shape
        ours_s, base_s = best(ours, args.repeats), best(baseline, args.repeats)
    samples = 10 * n
    result = {"benchmark": "recordings", "minutes": args.minutes, "samples": samples, "ours_s": ours_s, "asammdf_to_dataframe_s": base_s,
              "ours_msamples_per_s": samples / ours_s / 1e6, "asammdf_msamples_per_s": samples / base_s / 1e6, "ratio": base_s / ours_s}  # fmt: skip
    print(f"{args.minutes:g} min × 10 channels at 1 kHz ({samples / 1e6:.1f} M samples)")
    print(f"  read_recording (mapped, SI, one base): {ours_s:7.3f} s  {result['ours_msamples_per_s']:7.1f} M samples/s")
    print(f"  asammdf MDF.to_dataframe():            {base_s:7.3f} s  {result['asammdf_msamples_per_s']:7.1f} M samples/s")
    print(f"  ratio (ours/asammdf throughput):       {result['ratio']:.2f}")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
