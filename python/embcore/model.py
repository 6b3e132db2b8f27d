"""Vectorised EMB model pieces (Ch. 3): stiffness, friction and brake torque.

Each function takes scalars or arrays of any shape (broadcast together), evaluates in the Rust
core, and returns a float for scalar input or an array of the broadcast shape. The stiffness
curve and its inverse, :func:`clamp_force` and :func:`motor_angle`, are defined in
:mod:`embcore.params` (the :class:`~embcore.params.Params` methods of the same names call them).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from embcore import _core
from embcore._arrays import as_float_array, as_vector, restore, vectorised
from embcore.errors import InputError
from embcore.params import Params, clamp_force, motor_angle

__all__ = [
    "clamp_force",
    "clamp_force_slope",
    "motor_angle",
    "static_friction",
    "karnopp_friction",
    "smooth_friction",
    "brake_torque",
]


def _broadcast(**arrays: ArrayLike) -> tuple[list[Any], tuple[int, ...]]:
    converted = {name: as_float_array(name, value) for name, value in arrays.items()}
    try:
        parts = np.broadcast_arrays(*converted.values())
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in converted.items())
        raise InputError(f"inputs do not broadcast together: {shapes}") from None
    shape = parts[0].shape
    return [np.ascontiguousarray(p).reshape(-1) for p in parts], shape


def clamp_force_slope(params: Params, motor_angle: ArrayLike) -> Any:
    """Stiffness slope ``dFcl/dθ = 3·k1·θ² + 2·k2·θ`` for θ ≥ 0, else 0 [N/rad]."""
    flat, shape = vectorised("motor_angle", motor_angle)
    return restore(_core.clamp_force_slope(params, flat), shape)


def static_friction(params: Params, motor_angle: ArrayLike) -> Any:
    """Load-dependent static friction ``Ts = Ts0 + mu_s·Fcl(θ)`` (3.11) [N·m]."""
    flat, shape = vectorised("motor_angle", motor_angle)
    return restore(_core.static_friction(params, flat), shape)


def karnopp_friction(
    params: Params, motor_angle: ArrayLike, motor_speed: ArrayLike, motor_torque: ArrayLike
) -> Any:
    """Karnopp friction (3.9)–(3.10) [N·m].

    Outside ``|ω| ≤ eps_v``: ``Tv·ω + (TC + (Ts − TC)/(1 + (ω/ωs)²))·sgn ω``; inside it the
    friction balances the external torque ``Te = Tm − N·Fcl`` up to ``Ts``.
    """
    (theta, omega, torque), shape = _broadcast(
        motor_angle=motor_angle, motor_speed=motor_speed, motor_torque=motor_torque
    )
    return restore(_core.karnopp_friction(params, theta, omega, torque), shape)


def smooth_friction(
    params: Params, motor_angle: ArrayLike, motor_speed: ArrayLike, eps: float | None = None
) -> Any:
    """Smooth friction ``Tv·ω + (TC + (Ts − TC)/(1 + (ω/ωs)²))·tanh(eps·ω)`` (3.12) [N·m].

    ``eps`` defaults to ``params.eps``; controllers pass their own smoothing.
    """
    (theta, omega), shape = _broadcast(motor_angle=motor_angle, motor_speed=motor_speed)
    return restore(_core.smooth_friction(params, theta, omega, eps), shape)


def brake_torque(
    clamp_force: ArrayLike,
    disc_angle: ArrayLike,
    amplitudes: ArrayLike = (),
    phases: ArrayLike = (),
    mu: float = 0.607,
    disc_radius: float = 0.127,
) -> Any:
    """Brake torque ``Tb = 2·mu·rd·Fcl + Σ_k a_k·cos(k·θd + φ_k)`` (3.27), (3.29) [N·m].

    Parameters
    ----------
    clamp_force : array_like
        Clamp force [N].
    disc_angle : array_like
        Disc (wheel) angle θd [rad].
    amplitudes, phases : array_like
        Amplitude [N·m] and phase [rad] of harmonic k = 1, 2, … of the torque variation.
    mu : float
        Pad friction coefficient (0.607 measured in Sec. 3.4).
    disc_radius : float
        Effective disc radius rd [m] (0.127 m).
    """
    (force, angle), shape = _broadcast(clamp_force=clamp_force, disc_angle=disc_angle)
    a = as_vector("amplitudes", amplitudes)
    phi = as_vector("phases", phases)
    return restore(_core.brake_torque(force, angle, a, phi, float(mu), float(disc_radius)), shape)
