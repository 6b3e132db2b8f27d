"""The exported plant FMU's speed, against ``simulate_open_loop`` on the same model, same run.

What it measures
----------------
The full-order plant (Karnopp friction, 5 kHz current loop) driven by ``--seconds`` of
``profiles.clamp_release_cycle`` at a 1 ms communication step, best of ``--repeats``:

* **simulate_open_loop**: ``embcore.simulate_open_loop(P, torque, 1e-3)``, the baseline;
* **FMU from C**: the plant FMU (FMI 3.0) stepped by a C program through the FMI C API
  (``fmu_driver.c``, compiled here): set the torque, ``fmi3DoStep``, get the clamp force, per
  step: the FMU's own cost;
* **FMU from FMPy's instance API**: a Python loop over ``FMU3Slave.setFloat64``, ``doStep``,
  ``getFloat64``, as a Python co-simulation master drives it (FMPy's ctypes calls included);
* **FMU from ``fmpy.simulate_fmu``**: FMPy's own driver with an input table, on the first
  ``--fmpy-seconds`` (its input handling costs more per step the longer the table, so it is
  timed on a shorter run and its real-time factor reported for that run).

Real-time factor = simulated seconds / wall seconds. The final clamp forces of the runs
are checked equal. The last line printed is one JSON object.

Usage (from the repository root)::

    python benchmarks/fmu_plant.py               # 60 s of drive (≈ 1 min)
    python benchmarks/fmu_plant.py --seconds 5   # smoke test
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from profiles import clamp_release_cycle  # noqa: E402


def best(run: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated time [s]")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--fmpy-seconds", type=float, default=5.0, help="simulated time of the fmpy.simulate_fmu run [s]")
    args = parser.parse_args()

    import fmpy
    from fmpy.fmi3 import FMU3Slave

    from embcore import Params, simulate_open_loop
    from embcore.fmu import export_fmu, simulate_fmu

    params = Params.optimised()
    torque = clamp_release_cycle(args.seconds)
    times = np.arange(torque.size) * 1e-3
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        path = export_fmu(work / "plant.fmu", "plant", params=params)
        base_s, reference = best(lambda: simulate_open_loop(params, torque, 1e-3), args.repeats)
        expected = float(reference.clamp_force[-1])  # type: ignore[attr-defined]

        description = fmpy.read_model_description(str(path))
        vr = {v.name: v.valueReference for v in description.modelVariables}
        unzipped = fmpy.extract(str(path))

        def instance_loop() -> float:
            fmu = FMU3Slave(guid=description.guid, unzipDirectory=unzipped, modelIdentifier="embcore_plant", instanceName="bench")
            fmu.instantiate()
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            u, f, force = [vr["torque_reference"]], [vr["clamp_force"]], 0.0
            for k, t in enumerate(torque.tolist()):
                fmu.setFloat64(u, [t])
                fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
                force = fmu.getFloat64(f)[0]
            fmu.terminate()
            fmu.freeInstance()
            return force

        loop_s, loop_force = best(instance_loop, args.repeats)
        short = torque[: int(round(args.fmpy_seconds / 1e-3))]
        short_reference = float(simulate_open_loop(params, short, 1e-3).clamp_force[-1])
        fmpy_s, result = best(lambda: simulate_fmu(path, short.size * 1e-3, step_size=1e-3, inputs={"torque_reference": (times[: short.size], short)}, outputs=["clamp_force"]), 1)
        fmpy_force = float(result["clamp_force"][-1])  # type: ignore[index]
        shutil.rmtree(unzipped, ignore_errors=True)

        compiler = shutil.which("cc") or shutil.which("gcc")
        c_s, c_force = float("nan"), float("nan")
        if compiler:
            headers = Path(fmpy.__file__).parent / "c-code"
            driver = work / "driver"
            subprocess.run([compiler, "-O2", "-std=c99", f"-I{headers}", str(Path(__file__).with_name("fmu_driver.c")), "-o", str(driver), "-ldl"], check=True)
            zipfile.ZipFile(path).extractall(work / "fmu")
            np.savetxt(work / "torque.txt", torque, fmt="%.17g")
            run = subprocess.run(
                [str(driver), str(work / "fmu" / "binaries" / "x86_64-linux" / "embcore_plant.so"), f"{work / 'fmu' / 'resources'}{os.sep}",
                 description.guid, str(vr["torque_reference"]), str(vr["clamp_force"]), str(work / "torque.txt"), str(args.repeats)],
                check=True, capture_output=True, text=True,
            )  # fmt: skip
            c_s, c_force = (float(v) for v in run.stdout.split())
    assert loop_force == expected, (loop_force, expected)
    assert fmpy_force == short_reference, (fmpy_force, short_reference)
    assert not compiler or c_force == expected, (c_force, expected)
    simulated = torque.size * 1e-3
    fmpy_simulated = short.size * 1e-3
    result_json = {
        "benchmark": "fmu_plant", "simulated_s": simulated, "fmpy_simulated_s": fmpy_simulated,
        "simulate_open_loop_s": base_s, "fmu_c_s": c_s, "fmu_fmpy_loop_s": loop_s, "fmu_simulate_fmu_s": fmpy_s,
        "rtf_simulate_open_loop": simulated / base_s, "rtf_fmu_c": simulated / c_s, "rtf_fmu_fmpy_loop": simulated / loop_s,
        "rtf_fmu_simulate_fmu": fmpy_simulated / fmpy_s, "ratio_fmu_c": c_s / base_s, "ratio_fmu_fmpy_loop": loop_s / base_s,
    }  # fmt: skip
    print(f"plant, {simulated:g} s of clamp/release cycles at a 1 ms step (best of {args.repeats})")
    print(f"  simulate_open_loop:            {base_s:8.3f} s   real-time factor {simulated / base_s:8.0f}")
    print(f"  FMU from C (FMI 3.0):          {c_s:8.3f} s   real-time factor {simulated / c_s:8.0f}   {c_s / base_s:6.2f}× the baseline's time")
    print(f"  FMU from FMPy's instance API:  {loop_s:8.3f} s   real-time factor {simulated / loop_s:8.0f}   {loop_s / base_s:6.2f}× the baseline's time")
    print(f"  fmpy.simulate_fmu ({fmpy_simulated:g} s run): {fmpy_s:8.3f} s   real-time factor {fmpy_simulated / fmpy_s:8.1f}")
    print(json.dumps(result_json))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
