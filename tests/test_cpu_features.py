"""The same numbers on every machine (issue 13): the identification results and the ident
reproductions, computed in child processes — the default environment, and numpy's dispatched
SIMD targets all switched off (NPY_DISABLE_CPU_FEATURES: the AVX-512 targets on a CPU that has
them, and AVX2/FMA) with OpenBLAS on its Haswell kernels — agree within stated tolerances:

- the experiment design's criterion to 1e-6 relative (it is computed without BLAS, so in fact
  bit for bit), and its levels;
- OEM and PEM estimates from the same design and data, to 1e-3 of their standard errors: the
  trust-region (OEM) and L-BFGS-B (PEM) paths change with BLAS rounding, and a weakly determined
  parameter ends where the stopping rule lets it (the OEM's Ts0, p̄ ≈ 0.15, moved by 2e-5
  relative, 6e-5 of its standard error, with the dispatched SIMD off on a 2026-12 machine; PEM's
  p̄ by up to 7e-6 relative under the Sandybridge kernels);
- bitwise where all the work is in Rust: an open-loop simulation and a closed-loop run;
- the quick fig4.1 and table4.1 reproductions: every item's pass/fail identical and every
  number within 1e-6 relative, PEM's within 1e-4 (TC's mean error moved by 4e-6 relative with
  the SIMD off), the timing item excepted.

OPENBLAS_CORETYPE=Haswell is what OpenBLAS picks on most AVX2 machines (this one included), where
that setting changes numpy's kernels only; so a third child, without the reproductions, also runs
OpenBLAS's Sandybridge kernels, whose rounding differs (the former design, scipy L-BFGS-B on a
numpy criterion, reached −78.38 by default and −76.61 there).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any


SCRIPT = r'''
import contextlib, hashlib, io, json, sys, warnings
import numpy as np
from numpy._core import _multiarray_umath as umath
import embcore
from embcore.cli import main
from embcore.control import Ntoc, Step, simulate_closed_loop
from embcore.ident import design_experiment, estimate_oem, estimate_pem
from embcore.ident.experiment import model_experiment

def digest(columns):
    h = hashlib.sha256()
    for name, values in sorted(columns.items()):
        h.update(name.encode()); h.update(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return h.hexdigest()

nominal, truth = embcore.Params.nominal(), embcore.Params.optimised()
design = design_experiment(nominal, 0.3, seed=0)
data = model_experiment(truth, design.torque, seed=0)
with warnings.catch_warnings():
    warnings.simplefilter("ignore", RuntimeWarning)
    oem = estimate_oem(data.torque, data.measurements)
    pem = estimate_pem(data.torque, data.measurements, output_noise_std=(20.0, 1.0), torque_noise_std=0.014,
                       estimate_torque_noise=False)
open_loop = embcore.simulate_open_loop(truth, design.torque, 1e-3)
closed_loop = simulate_closed_loop(truth, Ntoc(truth), Step(20e3), 0.05)
reproductions = {}
for identifier in filter(None, sys.argv[2].split(",")):
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        main(["reproduce", identifier, "--quick", "--json", "--out", sys.argv[1]])
    reproductions[identifier] = json.loads(printed.getvalue())["items"]
print(json.dumps({
    "simd": [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)],
    "design_value": design.value, "design_levels": design.levels.tolist(),
    "oem": oem.p_bar.tolist(), "oem_standard_error": oem.standard_error.tolist(), "pem": pem.p_bar.tolist(), "pem_standard_error": pem.standard_error.tolist(),
    "open_loop": digest(open_loop.columns()), "closed_loop": digest(closed_loop.columns()),
    "reproductions": reproductions,
}))
'''

FEATURES = """
from numpy._core import _multiarray_umath as umath
print(" ".join(f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)))
"""


def _environment(settings: dict[str, str]) -> dict[str, str]:
    """This environment without CPU-feature settings (the suite itself may run under them),
    plus ``settings``."""
    env = {k: v for k, v in os.environ.items() if k not in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")}
    env.update(settings)
    return env


def _dispatched() -> list[str]:
    """numpy's dispatched targets found on this CPU (X86_V3 = AVX2/FMA3; X86_V4, AVX512_ICL,
    AVX512_SPR on AVX-512 machines); the baseline cannot be disabled."""
    done = subprocess.run([sys.executable, "-c", FEATURES], env=_environment({}), capture_output=True, text=True, timeout=60, check=True)
    return done.stdout.split()


def _run(tmp_path: Path, name: str, settings: dict[str, str], reproductions: str) -> subprocess.Popen[str]:
    env = _environment(settings)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    out = tmp_path / name
    out.mkdir()
    return subprocess.Popen([sys.executable, "-c", SCRIPT, str(out), reproductions], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def _close(a: float, b: float, rtol: float = 1e-6) -> bool:
    return math.isclose(a, b, rel_tol=rtol, abs_tol=1e-12)


def test_same_results_with_and_without_the_dispatched_cpu_features(tmp_path: Path) -> None:
    dispatched = _dispatched()
    disabled = " ".join(dispatched)
    children = [
        _run(tmp_path, "default", {}, "fig4.1,table4.1"),
        _run(tmp_path, "reduced", {"NPY_DISABLE_CPU_FEATURES": disabled, "OPENBLAS_CORETYPE": "Haswell"}, "fig4.1,table4.1"),
        _run(tmp_path, "sandybridge", {"NPY_DISABLE_CPU_FEATURES": disabled, "OPENBLAS_CORETYPE": "Sandybridge"}, ""),
    ]
    results: list[dict[str, Any]] = []
    for child in children:
        out, err = child.communicate(timeout=600)
        assert child.returncode == 0, err[-4000:]
        results.append(json.loads(out))
    default, reduced, sandybridge = results
    assert default["simd"] == dispatched and reduced["simd"] == sandybridge["simd"] == []  # the setting took effect
    for other in (reduced, sandybridge):
        assert _close(default["design_value"], other["design_value"])
        assert all(_close(a, b) for a, b in zip(default["design_levels"], other["design_levels"], strict=True))
        for method in ("oem", "pem"):
            shift = [abs(a - b) / s for a, b, s in zip(default[method], other[method], default[f"{method}_standard_error"], strict=True)]
            assert max(shift) <= 1e-3, (method, shift)
        assert default["open_loop"] == other["open_loop"]
        assert default["closed_loop"] == other["closed_loop"]
    for identifier, items in default["reproductions"].items():
        others = reduced["reproductions"][identifier]
        assert [i["name"] for i in items] == [i["name"] for i in others], identifier
        for a, b in zip(items, others):
            assert a["pass"] == b["pass"], (identifier, a, b)
            if isinstance(a["ours"], float):
                # PEM's summary numbers inherit its BLAS-dependent L-BFGS-B path (see above)
                rtol = 1e-4 if a["name"].startswith("PEM") else 1e-6
                assert _close(a["ours"], b["ours"], rtol), (identifier, a, b)
            elif "seconds" not in a["name"]:
                assert a["ours"] == b["ours"], (identifier, a, b)
        assert not [i["name"] for i in items if i["pass"] is False], identifier

