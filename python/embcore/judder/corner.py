"""The brake-corner model near an operating point (6.1)–(6.15), with Π (6.29) and Γ (6.32).

State x = [θ, ω] of the clamp-force loop linearised as (6.1)::

    θ̈ = −kp·θ − kd·ω + (kp/k̄)·Fcl_r,    Fcl = k̄·θ,    k̄ = Fcl(θ̄)/θ̄ (6.3: k1·θ̄² + k2·θ̄ for the cubic)

with θ̄ the angle where Fcl(θ̄) = Fcl_ff = Tb_r/(2·μ̂·rd) (6.17) (k̄ is a secant stiffness; it
cancels between Fcl_r and Fcl). kp and kd come from the NTOC gains by (5.37): linearising the
simplified NTOC (5.30) in its boundary layer with φa(e2) ≈ ξ(0)·e2 gives

    kp = b·ks/s_sat,    kd = b/ω_sat − b·ks·ξ(0)/s_sat,    b = Tm_max/J

(ξ(0) < 0, so the switching-curve slope adds damping; (6.1) prints "+", docs/modelling/readings.md#sign-of-kd). The
experimental gains ks = 2, s_sat = 4 rad, ω_sat = 50 rad/s with the NTOC's default curve
(ξ(0) = −0.00687 s) give kp = 5155 s⁻², kd = 241.6 s⁻¹: poles at −23.6 and −218 s⁻¹.

Exosystem (6.7)–(6.9): w = [Td, w_1, …, w_n], S(ω_d) = diag(0, S_1, …, S_n) with
S_k = [[0, k·ω_d], [−k·ω_d, 0]]; e_b = C·x̄ + Dew·w (6.12), C = [2·μ̂·rd·k̄, 0],
Dew = [1, 1, 0, …, 1, 0], x̄ = x − [Fcl_ff/k̄, 0] (6.14).

Regulator equations (6.20) for the time-varying exosystem: Π̇ + Π·S = A·Π + Bu·Γ with
Π̇ = (∂Π/∂ω_d)·α_d, and C·Π + Dew = 0 (derivation in :meth:`BrakeCorner.regulator_residual`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.control.controllers import NtocGains
from embcore.control.switching import NTOC_ACCELERATION_DISCOUNT, fit_switching_curve
from embcore.errors import ParameterError
from embcore.params import Params

from .disc import DISC_RADIUS, MU

__all__ = ["BrakeCorner", "check_order", "closed_loop_gains"]

FloatArray = NDArray[np.float64]

#: Default estimate μ̂ = 0.9·μ of the acceptance scenarios.
DEFAULT_MU_HAT = 0.9 * MU


def check_order(order: int) -> int:
    """``order`` as an int in 1–3, or a :class:`ParameterError` naming it."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 3:
        raise ParameterError(f"parameter `order` = {order!r} is invalid: allowed an integer in 1..=3 (harmonics compensated)")
    return int(order)


def _check_speed(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v):
        raise ParameterError(f"parameter `{name}` = {v} is invalid: allowed finite")
    return v


def closed_loop_gains(params: Params, gains: NtocGains | None = None, xi0: float | None = None) -> tuple[float, float]:
    """(kp [s⁻²], kd [s⁻¹]) of (6.1) from NTOC gains by (5.37), with the derived kd sign.

    Parameters
    ----------
    params : Params
    gains : NtocGains, optional
        Default the experimental ks = 2, s_sat = 4 rad, ω_sat = 50 rad/s.
    xi0 : float, optional
        ξ(0) of the NTOC's switching curve [s]; default that of the curve :class:`~embcore.control.Ntoc`
        builds (acceleration discount 0.97): −0.00687 s for Table 4.3.
    """
    g = gains if gains is not None else NtocGains()
    xi = fit_switching_curve(params, acceleration_discount=NTOC_ACCELERATION_DISCOUNT).xi0 if xi0 is None else float(xi0)
    return _core.closed_loop_gains(params, g.ks, g.s_sat, g.omega_sat, xi)


@dataclass(frozen=True, eq=False)
class BrakeCorner:
    """The brake-corner model (6.10)–(6.15) at the operating point of ``torque_reference``.

    Build with :meth:`from_ntoc` (kp, kd from NTOC gains) or :meth:`from_gains`.

    Attributes
    ----------
    params : Params
    torque_reference : float
        Tb_r that sets θ̄ [N·m].
    mu_hat : float
        Friction estimate μ̂ [-].
    disc_radius : float
        rd [m].
    kp, kd : float
        (6.1) [s⁻², s⁻¹].
    operating_angle : float
        θ̄ [rad].
    k_bar : float
        Secant stiffness (6.3) [N/rad].
    """

    params: Params
    torque_reference: float
    mu_hat: float
    disc_radius: float
    kp: float
    kd: float
    operating_angle: float = field(init=False)
    k_bar: float = field(init=False)
    _rust: _core.BrakeCorner = field(init=False, repr=False)

    def __post_init__(self) -> None:
        rust = _core.BrakeCorner(self.params, float(self.torque_reference), float(self.mu_hat), float(self.disc_radius), float(self.kp), float(self.kd))
        object.__setattr__(self, "_rust", rust)
        object.__setattr__(self, "operating_angle", rust.operating_angle)
        object.__setattr__(self, "k_bar", rust.k_bar)

    @classmethod
    def from_ntoc(
        cls,
        params: Params,
        torque_reference: float = 100.0,
        *,
        mu_hat: float = DEFAULT_MU_HAT,
        disc_radius: float = DISC_RADIUS,
        gains: NtocGains | None = None,
        xi0: float | None = None,
    ) -> BrakeCorner:
        """The corner under the NTOC with ``gains`` (:func:`closed_loop_gains`)."""
        kp, kd = closed_loop_gains(params, gains, xi0)
        return cls(params, torque_reference, mu_hat, disc_radius, kp, kd)

    @classmethod
    def from_gains(
        cls, params: Params, torque_reference: float, kp: float, kd: float, *, mu_hat: float = DEFAULT_MU_HAT, disc_radius: float = DISC_RADIUS
    ) -> BrakeCorner:
        """The corner for given closed-loop kp [s⁻²], kd [s⁻¹]."""
        return cls(params, torque_reference, mu_hat, disc_radius, kp, kd)

    @property
    def torque_gain(self) -> float:
        """2·μ̂·rd [N·m/N]."""
        return 2.0 * self.mu_hat * self.disc_radius

    def feed_forward(self, torque_reference: float | None = None) -> float:
        """Fcl_ff = Tb_r/(2·μ̂·rd) (6.17) [N] (default at the design Tb_r)."""
        tb = self.torque_reference if torque_reference is None else float(torque_reference)
        return tb / self.torque_gain

    @property
    def a(self) -> FloatArray:
        """A of (6.11)."""
        return np.array([[0.0, 1.0], [-self.kp, -self.kd]])

    @property
    def bu(self) -> FloatArray:
        """Bu of (6.11), shape (2, 1) [rad/(s²·N)]."""
        return np.array([[0.0], [self.kp / self.k_bar]])

    @property
    def c(self) -> FloatArray:
        """C of (6.13), shape (1, 2) [N·m/rad]."""
        return np.array([[self.torque_gain * self.k_bar, 0.0]])

    def exosystem(self, order: int, wheel_speed: float) -> FloatArray:
        """S(ω_d) (6.11), shape (2n+1, 2n+1)."""
        n = check_order(order)
        w = _check_speed("wheel_speed", wheel_speed)
        s = np.zeros((2 * n + 1, 2 * n + 1))
        for k in range(1, n + 1):
            i = 2 * k - 1
            s[i, i + 1] = k * w
            s[i + 1, i] = -k * w
        return s

    def dew(self, order: int) -> FloatArray:
        """Dew of (6.13), shape (1, 2n+1)."""
        n = check_order(order)
        d = np.zeros((1, 2 * n + 1))
        d[0, 0] = 1.0
        d[0, 1::2] = 1.0
        return d

    def augmented(self, order: int, wheel_speed: float) -> tuple[FloatArray, FloatArray]:
        """(A_aug, C_aug) of (6.38): blockdiag(A, S(ω_d)) and [C, Dew]."""
        s = self.exosystem(order, wheel_speed)
        d = s.shape[0] + 2
        a = np.zeros((d, d))
        a[:2, :2] = self.a
        a[2:, 2:] = s
        return a, np.hstack([self.c, self.dew(order)])

    def pi(self, order: int, wheel_speed: float) -> FloatArray:
        """Π(ω_d) (6.29), shape (2, 2n+1) (the Rust closed form the compensator runs)."""
        return self._rust.pi(check_order(order), _check_speed("wheel_speed", wheel_speed))

    def pi_rate(self, order: int, wheel_acceleration: float) -> FloatArray:
        """Π̇ = (∂Π/∂ω_d)·α_d (6.30)."""
        p = self.pi(order, _check_speed("wheel_acceleration", wheel_acceleration))
        p[0, :] = 0.0
        return p

    def gamma(self, order: int, wheel_speed: float, wheel_acceleration: float = 0.0) -> FloatArray:
        """Γ(ω_d, α_d) (6.32), shape (1, 2n+1)."""
        return self._rust.gamma(
            check_order(order), _check_speed("wheel_speed", wheel_speed), _check_speed("wheel_acceleration", wheel_acceleration)
        )

    def regulator_residual(self, order: int, wheel_speed: float, wheel_acceleration: float = 0.0) -> tuple[float, float]:
        """Residuals of the regulator equations (6.20): (max|Π̇ + Π·S − A·Π − Bu·Γ|, max|C·Π + Dew|).

        On the manifold x̄ = Π(ω_d(t))·w(t), d/dt(Π·w) = Π̇·w + Π·S·w must equal
        A·Π·w + Bu·Γ·w for all w, hence (6.20a) with Π̇ = (∂Π/∂ω_d)·α_d; (6.20b) C·Π + Dew = 0 makes
        e_b vanish there. Π̇ is taken here by central differences of the Rust Π in ω_d (exact for
        a Π linear in ω_d), A, Bu, S, C, Dew from numpy: an independent check of the closed forms.
        """
        n = check_order(order)
        w = _check_speed("wheel_speed", wheel_speed)
        alpha = _check_speed("wheel_acceleration", wheel_acceleration)
        h = max(1e-3, 1e-6 * abs(w))
        pi = self.pi(n, w)
        pi_dot = (self.pi(n, w + h) - self.pi(n, w - h)) / (2.0 * h) * alpha
        state = pi_dot + pi @ self.exosystem(n, w) - self.a @ pi - self.bu @ self.gamma(n, w, alpha)
        output = self.c @ pi + self.dew(n)
        return float(np.max(np.abs(state))), float(np.max(np.abs(output)))

    @property
    def rust(self) -> _core.BrakeCorner:
        """The Rust corner."""
        return self._rust
