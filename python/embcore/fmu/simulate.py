"""Run an FMU through FMPy, the reference Python FMI host (the optional extra ``fmu``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from embcore import _core
from embcore.errors import InputError

__all__ = ["simulate_fmu"]

InputSignal = float | tuple[Sequence[float], Sequence[float]]


def _fmpy() -> Any:
    try:
        import fmpy  # type: ignore[import-untyped]
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("simulate_fmu needs FMPy: pip install 'embcore[fmu]'") from None
    return fmpy


def _samples(name: str, signal: InputSignal) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of a signal; a constant is one sample at t = 0."""
    if isinstance(signal, (int, float)):
        return np.array([0.0]), np.array([float(signal)])
    times, values = (np.asarray(a, dtype=float) for a in signal)
    if times.ndim != 1 or times.shape != values.shape or times.size == 0:
        raise InputError(f"input `inputs[{name!r}]` is invalid: give (times, values), two 1-D arrays of one length")
    if not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0)):
        raise InputError(f"input `inputs[{name!r}]` is invalid: the times must be finite and increasing")
    return times, values


def _held_table(signals: Mapping[str, InputSignal]) -> np.ndarray:
    """FMPy's input table of signals held from each sample to the next: at every sample instant
    a row with the values just before it and one with the values from it on (FMPy applies the
    latter at a communication point)."""
    samples = {name: _samples(name, s) for name, s in signals.items()}
    grid = np.unique(np.concatenate([t for t, _ in samples.values()]))

    def held(side: str) -> list[np.ndarray]:
        return [v[np.maximum(np.searchsorted(t, grid, side=side) - 1, 0)] for t, v in samples.values()]  # type: ignore[call-overload]

    before, after = held("left"), held("right")
    rows = []
    for i, t in enumerate(grid):
        rows.append((t, *(b[i] for b in before)))
        rows.append((t, *(a[i] for a in after)))
    return np.array(rows, dtype=[("time", np.float64)] + [(name, np.float64) for name in samples])


def _check_grid(path: str | Path, description: Any, stop: float, step: float, inputs: Mapping[str, InputSignal]) -> None:
    """FMPy ends a step at every input change: with an FMU of fixed internal step (embcore's),
    every such instant, the step and the stop time must lie on its grid."""
    base = getattr(description.coSimulation, "fixedInternalStepSize", None)
    if base is None:
        with zipfile.ZipFile(path) as fmu:
            if "resources/embcore.config" not in fmu.namelist():
                return
            base = _core.fmu_base_period(fmu.read("resources/embcore.config"))
    base = float(base)

    def on_grid(t: np.ndarray) -> bool:
        return bool(np.all(np.abs(np.round(t / base) * base - t) <= 1e-6 * base))

    if not on_grid(np.array([stop, step])) or step < base * (1 - 1e-9):
        raise InputError(f"input `step_size`/`stop_time` is invalid: {step} s and {stop} s must be whole multiples of the FMU's step {base} s")
    for name, signal in inputs.items():
        if not on_grid(_samples(name, signal)[0]):
            raise InputError(f"input `inputs[{name!r}]` is invalid: its sample times must be whole multiples of the FMU's step {base} s")


def simulate_fmu(
    path: str | Path,
    stop_time: float | None = None,
    *,
    step_size: float | None = None,
    inputs: Mapping[str, InputSignal] | None = None,
    outputs: Sequence[str] | None = None,
    start_values: Mapping[str, float] | None = None,
) -> pl.DataFrame:
    """Simulate a co-simulation FMU with FMPy and return its outputs.

    Parameters
    ----------
    path : str or Path
        The FMU (any FMI 2.0 or 3.0 co-simulation FMU, embcore's or another's).
    stop_time : float, optional
        End time [s]; default the FMU's default experiment.
    step_size : float, optional
        Communication step [s], also the output interval; default the FMU's default experiment.
    inputs : mapping, optional
        Input name → a constant, or ``(times, values)`` held from each sample to the next.
    outputs : sequence of str, optional
        Variables to record (default: every output).
    start_values : mapping, optional
        Parameter name → value, set before initialisation.

    Returns
    -------
    polars.DataFrame
        ``time`` and one column per recorded variable, one row per communication point.
    """
    fmpy = _fmpy()
    description = fmpy.read_model_description(str(path))
    experiment = description.defaultExperiment
    stop = stop_time if stop_time is not None else float(experiment.stopTime) if experiment and experiment.stopTime else 1.0
    step = step_size if step_size is not None else float(experiment.stepSize) if experiment and experiment.stepSize else 1e-3
    _check_grid(path, description, stop, step, inputs or {})
    names = {v.name for v in description.modelVariables if v.causality == "input"}
    signal = None
    if inputs:
        unknown = sorted(set(inputs) - names)
        if unknown:
            raise InputError(f"input `inputs` is invalid: {unknown[0]!r} is not an input of the FMU; it has {sorted(names)}")
        signal = _held_table(inputs)
    result = fmpy.simulate_fmu(
        str(path),
        start_time=0.0,
        stop_time=stop,
        output_interval=step,
        input=signal,
        output=list(outputs) if outputs is not None else None,
        start_values=dict(start_values or {}),
    )
    return pl.DataFrame({name: np.asarray(result[name]) for name in result.dtype.names})
