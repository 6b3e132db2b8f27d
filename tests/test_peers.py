"""Smoke version of benchmarks/peers.py (embcore against CasADi; the full run and its figures:
benchmarks/README.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("casadi")

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "peers.py"


def test_the_peers_benchmark_runs_and_embcore_is_the_accurate_side() -> None:
    run = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--only", "reduced", "--only", "lookup"],
        capture_output=True, text=True, check=True, timeout=600,
    )
    result = json.loads(run.stdout.strip().splitlines()[-1])
    reduced, lookup = result["rows"]["reduced"], result["rows"]["lookup"]
    # Accuracy does not depend on the machine: embcore's layered steps are within 0.1 N RMS of
    # Radau at its coarsest (1 ms) and within 10⁻³ N at 200 µs, where CasADi's RK4 at up to 10
    # steps per sample stays above 0.5 N (the tanh's layer at ω = 0 is stiff for it). embcore's
    # fixed RK4 steps are CasADi's scheme on the same equations: the same error at the same step.
    errors = {name: error for name, _, error in reduced["rows"]}
    layered = [e for name, e in errors.items() if name.startswith("embcore layered")]
    casadi_errors = [error for _, error in reduced["fronts"]["casadi_rk4"]]
    assert max(layered) < 0.1 and min(layered) < 1e-3
    assert min(casadi_errors) > 0.5
    for step, per_sample in (("1", 1), ("0.5", 2), ("0.2", 5), ("0.1", 10)):
        ours, theirs = errors[f"embcore fixed RK4, max_step {step} ms"], errors[f"CasADi RK4 JIT -O3, {per_sample} per 1 ms"]
        assert ours == pytest.approx(theirs, rel=1e-9)
    assert all(math.isfinite(t) and t > 0.0 for t, _ in reduced["fronts"]["embcore"])
    # Both table lookups interpolate the same table the same way (where CasADi's values are right).
    assert any(row.get("agree") for row in lookup)
    assert all(row["max_abs_diff"] < 1e-9 for row in lookup if "note" not in row and "batch_x" not in row["casadi"])
