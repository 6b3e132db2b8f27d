"""Analysis of runs and logs (polars/numpy), shared by the CLI, the reproductions and notebooks.

Step and tracking figures (rise time, overshoot, settling, steady-state error, energy, %nIAE,
chatter) live in :mod:`embcore.metrics`; this module adds error norms, spectra and power, and
:func:`analyze_log` for ``embcore analyze``.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import metrics
from embcore._arrays import as_float_array
from embcore.errors import InputError, LogError

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "LogReport",
    "amplitude_spectrum",
    "analyze_log",
    "electrical_power",
    "normalised_rmse",
    "peak_at_order",
    "rmse",
    "rmse_without_offset",
]

FloatArray = NDArray[np.float64]


def _same(a: ArrayLike, b: ArrayLike) -> tuple[FloatArray, FloatArray]:
    x, y = as_float_array("signal", a), as_float_array("reference", b)
    if x.shape != y.shape or x.ndim != 1 or x.size == 0:
        raise InputError(f"input `signal` has shape {x.shape}, `reference` {y.shape}; need equal non-empty 1-D")
    return x, y


def rmse(signal: ArrayLike, reference: ArrayLike) -> float:
    """Root-mean-square of signal − reference."""
    x, y = _same(signal, reference)
    return float(np.sqrt(np.mean((x - y) ** 2)))


def rmse_without_offset(signal: ArrayLike, reference: ArrayLike) -> float:
    """RMS of the error with its mean removed (the fluctuating part only)."""
    x, y = _same(signal, reference)
    e = x - y
    return float(np.sqrt(np.mean((e - e.mean()) ** 2)))


def normalised_rmse(signal: ArrayLike, baseline: ArrayLike) -> float:
    """RMS of ``signal`` about its mean over the RMS of ``baseline`` about its mean.

    The thesis' judder metric: the brake-torque variation left with a compensator relative to
    the variation without it (1 = no improvement, 0 = cancelled). Lengths may differ.
    """
    x, y = as_float_array("signal", signal), as_float_array("baseline", baseline)
    if x.size == 0 or y.size == 0:
        raise InputError("input `signal`/`baseline` is empty")
    spread = float(np.std(y))
    if spread == 0:
        raise InputError("input `baseline` is constant: the normalised RMSE is undefined")
    return float(np.std(x) / spread)


def amplitude_spectrum(time: ArrayLike, signal: ArrayLike, *, window: str = "hann") -> tuple[FloatArray, FloatArray]:
    """One-sided amplitude spectrum of a uniformly sampled signal (mean removed, windowed).

    Amplitudes are corrected for the window's coherent gain, so a sinusoid of amplitude A shows
    a peak of ≈ A. Returns (frequency [Hz], amplitude [signal units]).
    """
    t, x = _same(time, signal)
    if t.size < 4:
        raise InputError("input `signal` needs at least 4 samples for a spectrum")
    dt = float(np.median(np.diff(t)))
    if dt <= 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise InputError("input `time` must be uniformly spaced and increasing")
    if window == "hann":
        w = np.hanning(x.size)
    elif window == "none":
        w = np.ones(x.size)
    else:
        raise InputError(f"input `window` = {window!r}; allowed 'hann' or 'none'")
    spectrum = np.fft.rfft((x - x.mean()) * w)
    amplitude = 2.0 * np.abs(spectrum) / np.sum(w)
    return np.asarray(np.fft.rfftfreq(x.size, dt), dtype=np.float64), amplitude


def peak_at_order(frequency: ArrayLike, amplitude: ArrayLike, wheel_speed: float, order: int, *, width: float = 0.2) -> float:
    """Largest amplitude within ±width·(wheel frequency) of ``order`` × the wheel frequency.

    ``wheel_speed`` in rad/s; the k-th order of the wheel is at k·ω/(2π) Hz.
    """
    f, a = _same(frequency, amplitude)
    base = wheel_speed / (2 * np.pi)
    if base <= 0 or order < 1:
        raise InputError("input `wheel_speed` must be > 0 and `order` ≥ 1")
    near = np.abs(f - order * base) <= width * base
    return float(np.max(a[near])) if np.any(near) else float("nan")


def electrical_power(voltage: ArrayLike, current: ArrayLike) -> tuple[float, float]:
    """(mean, peak) of the electrical input power max(vq·iq, 0) [W] (:func:`embcore.metrics.electrical_power`)."""
    v, i = _same(voltage, current)
    p = metrics.electrical_power(v, i)
    return float(p.mean()), float(p.max())


@dataclass(frozen=True)
class LogReport:
    """Figures of one log (and, with ``against``, of it relative to another)."""

    path: str
    figures: dict[str, float]
    plots: list[str] = field(default_factory=list)
    #: Reader warnings: the figures are of the intact prefix of a truncated or damaged log.
    warnings: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        """The report as printable lines (metrics per channel, and against the second log if given)."""
        return (
            [self.path]
            + [f"  TRUNCATED: {w}" for w in self.warnings]
            + [f"  {k}: {v:.6g}" for k, v in self.figures.items()]
            + [f"  plot: {p}" for p in self.plots]
        )


def _read_intact(path: str | os.PathLike[str], notes: list[str]) -> pl.DataFrame:
    """:func:`embcore.io.read_log`, its truncation warning re-issued and added to ``notes``; a
    log without an intact row is an error."""
    from embcore.io import read_log
    from embcore.io.mcap import TruncatedLogWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frame = read_log(path)
    for w in caught:
        if issubclass(w.category, TruncatedLogWarning):
            notes.append(str(w.message))
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if frame.height == 0:
        raise LogError(f"log file `{os.fspath(path)}`: no intact rows to analyze ({'; '.join(notes) or 'empty'})")
    return frame


def analyze_log(path: str | os.PathLike[str], *, against: str | os.PathLike[str] | None = None, plot: bool = False) -> LogReport:
    """Tracking, power and energy figures of a log; PNG plots next to it with ``plot``.

    Of a truncated or damaged log, the figures are of its intact prefix, and the report's
    ``warnings`` say so (the :class:`~embcore.io.mcap.TruncatedLogWarning` is issued too); a log
    without an intact row raises :class:`~embcore.errors.LogError`.
    """
    notes: list[str] = []
    frame = _read_intact(path, notes)
    other = _read_intact(against, notes) if against is not None else None
    return analyze_frame(frame, os.fspath(path), against=other, plot=Path(path).with_suffix(".png") if plot else None, notes=notes)


def analyze_recording(
    path: str | os.PathLike[str],
    mapping: object,
    *,
    against: str | os.PathLike[str] | None = None,
    plot: bool = False,
) -> LogReport:
    """:func:`analyze_log` for a rig recording read through its channel map (``against``: an
    embcore log, or another recording with the same map)."""
    from embcore.io import read_recording
    from embcore.io.recording.sources import is_embcore_log

    frame = read_recording(path, mapping).frame  # type: ignore[arg-type]
    notes: list[str] = []
    other = None
    if against is not None:
        other = _read_intact(against, notes) if is_embcore_log(against) else read_recording(against, mapping).frame  # type: ignore[arg-type]
    return analyze_frame(frame, os.fspath(path), against=other, plot=Path(path).with_suffix(".png") if plot else None, notes=notes)


def _judder(frame: pl.DataFrame, figures: dict[str, float]) -> None:
    """Amplitude of the clamp force (and brake torque) at wheel orders 1 and 2, where the wheel
    speed (or the disc angle, differentiated) is known."""
    t = frame["time"].to_numpy()
    if "wheel_speed" in frame.columns:
        speed = float(np.nanmean(frame["wheel_speed"].to_numpy()))
    elif "disc_angle" in frame.columns:
        angle = np.unwrap(frame["disc_angle"].to_numpy())  # an angle recorded modulo 2π
        speed = float((angle[-1] - angle[0]) / (t[-1] - t[0]))
    else:
        return
    figures["mean_wheel_speed_rad/s"] = speed
    for channel, unit in (("clamp_force", "N"), ("brake_torque", "N·m")):
        if channel not in frame.columns or abs(speed) <= 0 or t.size < 16:
            continue
        values = frame[channel].to_numpy()
        if not np.all(np.isfinite(values)):
            continue
        f, a = amplitude_spectrum(t, values - np.mean(values))
        for order in (1, 2):
            figures[f"{channel}_order{order}_{unit}"] = peak_at_order(f, a, abs(speed), order)


def analyze_frame(
    frame: pl.DataFrame,
    name: str,
    *,
    against: pl.DataFrame | None = None,
    plot: Path | None = None,
    notes: list[str] | None = None,
) -> LogReport:
    """The figures of a frame of embcore channels (a log's or a recording's): each figure whose
    channels are there — tracking RMSE against the reference, peak speed, chatter, nIAE, power
    and energy, judder amplitude at wheel orders 1 and 2; against another frame, the normalised
    tracking RMSE and the clamp-force RMSE between the two on this frame's time base."""
    notes = notes if notes is not None else []
    t = frame["time"].to_numpy()
    has = set(frame.columns)
    figures: dict[str, float] = {"duration_s": float(t[-1] - t[0]) if t.size else 0.0}
    force = frame["clamp_force"].to_numpy() if "clamp_force" in has else None
    ref = frame["clamp_force_reference"].to_numpy() if "clamp_force_reference" in has else None
    if force is not None and ref is not None:
        figures["rmse_N"] = rmse(force, ref)
        figures["rmse_without_offset_N"] = rmse_without_offset(force, ref)
        if np.mean(ref) > 0 and t.size > 2:
            figures["nIAE_%"] = metrics.niae(t, ref, force)
    if "motor_speed" in has:
        figures["peak_speed_rad/s"] = float(np.nanmax(np.abs(frame["motor_speed"].to_numpy())))
    if "torque_reference" in has and t.size > 2:
        figures["torque_chatter_/s"] = metrics.chatter_rate(t, frame["torque_reference"].to_numpy())
    if {"voltage", "current"} <= has:
        voltage, current = frame["voltage"].to_numpy(), frame["current"].to_numpy()
        if np.all(np.isfinite(voltage)) and np.all(np.isfinite(current)):
            mean_p, peak_p = electrical_power(voltage, current)
            figures.update({"power_mean_W": mean_p, "power_peak_W": peak_p, "energy_J": metrics.energy(t, voltage, current)})
    _judder(frame, figures)
    if against is not None and force is not None and "clamp_force" in against.columns:
        other_t, other_force = against["time"].to_numpy(), against["clamp_force"].to_numpy()
        if ref is not None and "clamp_force_reference" in against.columns:
            figures["normalised_rmse_vs_other"] = normalised_rmse(force - ref, other_force - against["clamp_force_reference"].to_numpy())
        inside = (t >= other_t[0]) & (t <= other_t[-1])
        if np.count_nonzero(inside) >= 2:
            figures["clamp_force_rmse_vs_other_N"] = rmse(force[inside], np.interp(t[inside], other_t, other_force))
        else:
            warnings.warn("the two runs share no time span: no clamp-force RMSE between them", RuntimeWarning, stacklevel=2)
    plots = _plots(plot, frame) if plot is not None else []
    return LogReport(name, figures, plots, notes)


def _plots(out: Path, frame: object) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import polars as pl

    assert isinstance(frame, pl.DataFrame)
    t = frame["time"].to_numpy()
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    rows = (
        (0, "clamp_force_reference", "reference"), (0, "clamp_force", "clamp force"), (1, "motor_speed", None),
        (2, "torque_reference", "Tm_ref"), (2, "motor_torque", "Kt·iq"),
    )  # fmt: skip
    for axis, channel, label in rows:
        if channel in frame.columns:
            axes[axis].plot(t, frame[channel].to_numpy(), label=label)
    for axis, unit in zip(axes, ("Fcl [N]", "ω [rad/s]", "Tm [N·m]")):
        axis.set_ylabel(unit)
        if axis.get_legend_handles_labels()[0]:
            axis.legend()
    axes[2].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return [str(out)]
