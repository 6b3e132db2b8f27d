"""Switching curves (Sec. 5.1.3, 5.2.1): the exact time-optimal curve by backward integration
(in Rust) and its 5th-order approximation φa(e2) of Fig. 5.10 with conditions SC-1…SC-4."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.errors import ParameterError
from embcore.params import Params

__all__ = ["NTOC_ACCELERATION_DISCOUNT", "SwitchingCurveFit", "exact_switching_curve", "fit_switching_curve"]

#: α of NTOC's default switching curve. On the full-order plant the 5 kHz current loop delivers
#: about 2.92 of the 3 N·m commanded while the motor runs (a PI following the back-EMF ramp), so a
#: curve built for the full 3 N·m brakes too late: 3.4–3.5 % overshoot on 7–10 kN steps at 1 kHz.
#: Built for 0.97·Tm_max (≈ the delivered torque) the worst is 2.75 % with rise times within 1 ms.
NTOC_ACCELERATION_DISCOUNT = 0.97


def exact_switching_curve(
    params: Params, final_angle: float = 0.0, speed_extent: float = 700.0, eps: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The exact curve θ = φe(ω; θf, 0) through ``(final_angle, 0)`` for |ω| ≤ ``speed_extent``.

    Integrates the control-oriented model (5.1) backwards from the set-point with
    Tm = −Tm_max (ω > 0) and +Tm_max (ω < 0), smooth friction of slope ``eps``
    (default ``params.eps``).

    Returns
    -------
    omega, theta : ndarray
        Speeds [rad/s] (increasing) and angles [rad] on the curve.
    """
    return _core.switching_curve(params, params.eps if eps is None else eps, final_angle, speed_extent)


@dataclass(frozen=True)
class SwitchingCurveFit:
    """φa(e2) = Σ_{k=1..5} c_k·e2^k fitted to the exact curve for x_f = (0, 0).

    Attributes
    ----------
    coefficients : tuple of 5 floats
        c_1 … c_5.
    speed_extent : float
        Fit range |e2| ≤ speed_extent [rad/s].
    xi0 : float
        ξ(0) = dφa/de2 at 0 [s] (docs/modelling/readings.md#switching-curve-slope-at-the-origin: ≈ −0.0067 over 700 rad/s).
    e2_delta : float
        Smallest e2δ with |e2| + a_r·ξ(e2) > 0 on [e2δ, check_extent] (SC-4, thesis: 29 rad/s).
    sc1, sc2, sc3, sc4 : bool
        Assumption 5.3 checked on a dense grid over |e2| ≤ check_extent.
    max_fit_error : float
        Largest |φa − φe| over the fit range [rad].
    """

    coefficients: tuple[float, float, float, float, float]
    speed_extent: float
    xi0: float
    e2_delta: float
    sc1: bool
    sc2: bool
    sc3: bool
    sc4: bool
    max_fit_error: float

    def __call__(self, e2: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """φa(e2) [rad]."""
        c = np.asarray(self.coefficients)
        x = np.asarray(e2, dtype=np.float64)
        return np.asarray(x * np.polyval(c[::-1], x), dtype=np.float64)

    def slope(self, e2: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """ξ(e2) = dφa/de2 [s]."""
        c = np.asarray(self.coefficients)
        derivative = c * np.arange(1, 6)
        return np.asarray(np.polyval(derivative[::-1], np.asarray(e2, dtype=np.float64)), dtype=np.float64)


def fit_switching_curve(
    params: Params,
    speed_extent: float = 700.0,
    *,
    reference_acceleration: float = 4300.0,
    check_extent: float = 650.0,
    eps: float | None = None,
    acceleration_discount: float = 1.0,
) -> SwitchingCurveFit:
    """Fit φa to the exact x_f = (0, 0) curve and check Assumption 5.3.

    Parameters
    ----------
    params : Params
        The design model (Table 4.3).
    speed_extent : float
        Fit range [rad/s]; ξ(0) depends on it (docs/modelling/readings.md#switching-curve-slope-at-the-origin).
    reference_acceleration : float
        a_r of Assumption 5.2 [rad/s²] used in SC-4 (with a_b = 0).
    check_extent : float
        Range |e2| ≤ check_extent over which SC-2…SC-4 are checked [rad/s].
    eps : float, optional
        Friction tanh slope of the design model (default ``params.eps``).
    acceleration_discount : float
        α ∈ (0, 1]: integrate the curve with Tm = ∓α·Tm_max, as the proximate time-optimal
        servomechanism does (Workman et al., 1987, cited in Sec. 5.2.1). 1 is the thesis' curve;
        NTOC's default curve uses :data:`NTOC_ACCELERATION_DISCOUNT`.
    """
    if not (0.0 < acceleration_discount <= 1.0):
        raise ParameterError(
            f"parameter `acceleration_discount` = {acceleration_discount} is invalid: allowed (0, 1]"
        )
    params = params.replace(Tm_max=acceleration_discount * params.Tm_max)
    eps_value = params.eps if eps is None else eps
    raw = _core.fit_switching_polynomial(params, eps_value, speed_extent)
    coefficients = (raw[0], raw[1], raw[2], raw[3], raw[4])
    omega, theta = exact_switching_curve(params, 0.0, speed_extent, eps_value)
    grid = np.linspace(-check_extent, check_extent, 4001)
    probe = SwitchingCurveFit(coefficients, speed_extent, raw[0], 0.0, True, True, True, True, 0.0)
    values, slopes = probe(grid), probe.slope(grid)
    nonzero = grid != 0.0
    sc4_margin = np.abs(grid) + reference_acceleration * slopes
    failing = np.abs(grid[sc4_margin <= 0.0])
    e2_delta = float(failing.max()) if failing.size else 0.0
    return SwitchingCurveFit(
        coefficients=coefficients,
        speed_extent=speed_extent,
        xi0=raw[0],
        e2_delta=e2_delta,
        sc1=bool(probe(0.0) == 0.0),
        sc2=bool(np.all(grid[nonzero] * values[nonzero] < 0.0)),
        sc3=bool(np.all(slopes < 0.0)),
        sc4=bool(e2_delta < check_extent),
        max_fit_error=float(np.max(np.abs(probe(omega) - theta))),
    )
