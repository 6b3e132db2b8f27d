"""Analysis functions against analytic cases."""

from __future__ import annotations

import numpy as np
import pytest

from embcore import analysis
from embcore.errors import InputError


def test_error_norms() -> None:
    t = np.linspace(0.0, 1.0, 1001)
    reference = np.full_like(t, 1000.0)
    signal = reference + 5.0 + 3.0 * np.sin(2 * np.pi * 10 * t)
    assert analysis.rmse(signal, reference) == pytest.approx(np.sqrt(25.0 + 4.5), rel=1e-3)
    assert analysis.rmse_without_offset(signal, reference) == pytest.approx(3.0 / np.sqrt(2), rel=1e-3)
    assert analysis.normalised_rmse(0.25 * signal, signal) == pytest.approx(0.25)
    with pytest.raises(InputError, match="constant"):
        analysis.normalised_rmse(signal, reference)
    with pytest.raises(InputError, match="shape"):
        analysis.rmse(signal, reference[:10])


def test_spectrum_recovers_amplitudes_and_orders() -> None:
    dt, wheel = 1e-3, 2 * np.pi * 5.0  # wheel at 5 Hz
    t = np.arange(0.0, 8.0, dt)
    x = 15.0 * np.cos(wheel * t + 0.4) + 5.0 * np.cos(2 * wheel * t - 1.1) + 2.0 * np.cos(3 * wheel * t + 2.0) + 100.0
    f, a = analysis.amplitude_spectrum(t, x)
    for order, amplitude in ((1, 15.0), (2, 5.0), (3, 2.0)):
        assert analysis.peak_at_order(f, a, wheel, order) == pytest.approx(amplitude, rel=0.01)
    assert a[0] < 1e-3  # the 100 offset is removed (only window leakage of the harmonics remains)
    with pytest.raises(InputError, match="uniformly"):
        analysis.amplitude_spectrum(np.r_[t[:-1], t[-1] + 1.0], x)


def test_electrical_power() -> None:
    v, i = np.array([10.0, -5.0, 20.0]), np.array([2.0, 3.0, -1.0])
    mean, peak = analysis.electrical_power(v, i)
    assert (mean, peak) == (pytest.approx(20.0 / 3.0), 20.0)
