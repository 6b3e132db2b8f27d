"""The brake disc on its dynamometer (Sec. 3.4): BTV profiles, wheel-speed profiles, sensors.

Brake torque (3.27): ``Tb = 2·mu·rd·Fcl + Tbtv(θd)`` with the BTV a Fourier series in disc
angle (3.29), ``Tbtv = a_0 + Σ_k s(Fcl)·a_k·cos(k·θd + φ_k)``.

**Scaling with clamp force** ``s(Fcl)`` (``Dynamometer.scaling``):

- ``"fixed"`` (default): s = 1, the thesis' model (3.27) on which its Ch. 6–7 designs and
  simulations rest, and on which the acceptance floors ``sqrt(Σ_{k>n} a_k²/Σ a_k²)`` are defined.
- ``"stiffness"``: s = Fcl'(θ(Fcl)) / Fcl'(θ(F_ref)), the physical model we recommend for studies
  across force levels. The BTV comes from the disc thickness variation (DTV) δ(θd): the disc
  squeezes the calliper by δ, so the force changes by k_c(F)·δ with k_c = Fcl'(θ)/N the calliper
  stiffness at the present force, and the torque by 2·mu·rd·k_c·δ. With Table 4.3 at the measured
  732.28 N this gives 15.7 N·m for the measured ±9 µm (18 µm peak-to-peak) DTV, which is the
  measured ≈ 15 N·m first harmonic (Sec. 3.4), so the mechanism accounts for the magnitude. For the
  quadratic calliper s ≈ √(F/F_ref); s = 0 without contact.
- ``"proportional"``: s = Fcl/F_ref, the other reading (a friction-coefficient variation μ(θd)).

``F_ref`` is the profile's ``reference_force``, the force at which its amplitudes hold (Sec. 3.4's
732.28 N for both named profiles). With either force scaling two effects compete: removing the
friction-mismatch offset lowers the mean clamp force (by μ̂/μ), and with it the BTV, while the
compensator's own force modulation multiplies the BTV and mixes the harmonics (k ± j). At 5 Hz,
Tb_r = 100 N·m, μ̂ = 0.9·μ (prewarped Tustin, 1 ms) the mixing wins: normalised RMSE
34.3 / 14.0 / 0.9 % (``"stiffness"``) and 34.7 / 15.4 / 2.2 % (``"proportional"``) for orders
1 / 2 / 3, against 34.2 / 12.7 / 0.0 % on the fixed profile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_float_array, as_vector
from embcore.errors import InputError, ParameterError
from embcore.params import Params

__all__ = [
    "DISC_RADIUS",
    "MU",
    "MEASURED_FORCE",
    "BtvProfile",
    "DiscState",
    "Dynamometer",
    "WheelSpeed",
]

#: Pad–disc friction coefficient measured in Sec. 3.4 [-].
MU = 0.607
#: Effective disc radius rd [m].
DISC_RADIUS = 0.127
#: Mean clamp force of the measured BTV case (Sec. 3.4) [N].
MEASURED_FORCE = 732.28

FloatArray = NDArray[np.float64]


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"parameter `{name}` = {value!r} is invalid: allowed a real number")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"parameter `{name}` = {v} is invalid: allowed finite")
    return v


@dataclass(frozen=True)
class BtvProfile:
    """A BTV as a Fourier series in disc angle (3.29).

    Attributes
    ----------
    amplitudes : tuple of float
        a_k of harmonics k = 1, 2, … [N·m] (≥ 0).
    phases : tuple of float
        φ_k [rad].
    offset : float
        a_0 [N·m]: 0 for a BTV in the thesis' sense; a plotted profile may carry one (it then acts
        as a constant torque offset, which the compensators' Td state absorbs).
    reference_force : float
        Clamp force at which the amplitudes hold [N] (used by the force scalings).
    name : str
    """

    amplitudes: tuple[float, ...]
    phases: tuple[float, ...]
    offset: float = 0.0
    reference_force: float = MEASURED_FORCE
    name: str = "custom"

    def __post_init__(self) -> None:
        amplitudes = tuple(_finite("amplitudes", a) for a in self.amplitudes)
        phases = tuple(_finite("phases", p) for p in self.phases)
        if len(amplitudes) != len(phases):
            raise InputError(
                f"input `phases` is invalid: has {len(phases)} elements but amplitudes has "
                f"{len(amplitudes)}; give one phase per harmonic"
            )
        if any(a < 0 for a in amplitudes):
            raise ParameterError(f"parameter `amplitudes` = {amplitudes} is invalid: allowed ≥ 0 [N·m]")
        object.__setattr__(self, "amplitudes", amplitudes)
        object.__setattr__(self, "phases", phases)
        object.__setattr__(self, "offset", _finite("offset", self.offset))
        force = _finite("reference_force", self.reference_force)
        if force <= 0:
            raise ParameterError(f"parameter `reference_force` = {force} is invalid: allowed > 0 [N]")
        object.__setattr__(self, "reference_force", force)

    @classmethod
    def reference(cls) -> BtvProfile:
        """The acceptance profile: zero-mean harmonics 15 / 5 / 2 N·m, phases 0.4 / −1.1 / 2.0 rad.

        Its first harmonic is Sec. 3.4's measured ≈ 15 N·m at 732.28 N.
        """
        return cls((15.0, 5.0, 2.0), (0.4, -1.1, 2.0), name="reference")

    @classmethod
    def fig6_2(cls) -> BtvProfile:
        """Our fit of the thesis' Fig. 6.2 profile (range −5…45 N·m over a revolution).

        The thesis publishes only the plot; its OCR keeps the axes (−5…45 N·m over 0…2π), and the
        text says the profile is experimental and dominated by the first three harmonics
        (Fig. 3.18). We take the ``reference`` harmonic shape (amplitude ratios 15 : 5 : 2 and its
        phases, as measured in Sec. 3.4) and fit its two free numbers, a scale and an offset, to
        the extremes: max = 45, min = −5 N·m. The reference waveform spans
        −20.335…15.426 N·m, so scale = 50/35.761 = 1.3982 and a_0 = 45 − 1.3982·15.426 = 23.43 N·m:
        a = 20.97 / 6.99 / 2.80 N·m, φ = 0.4 / −1.1 / 2.0 rad. The first harmonic near 20 N·m
        agrees with the issue's reading of the plot; the phases are not recoverable from the text.
        """
        scale = 50.0 / (15.425685344429859 + 20.3351645490771)
        amplitudes = tuple(round(scale * a, 4) for a in (15.0, 5.0, 2.0))
        offset = round(45.0 - scale * 15.425685344429859, 4)
        return cls(amplitudes, (0.4, -1.1, 2.0), offset=offset, name="fig6.2")

    @classmethod
    def named(cls, name: str) -> BtvProfile:
        """``"reference"`` or ``"fig6.2"``."""
        if name == "reference":
            return cls.reference()
        if name in ("fig6.2", "fig6_2"):
            return cls.fig6_2()
        raise InputError(f"input `profile` = {name!r} is invalid: allowed \"reference\" or \"fig6.2\"")

    @property
    def harmonics(self) -> int:
        """Number of harmonics n."""
        return len(self.amplitudes)

    def torque_variation(self, disc_angle: ArrayLike) -> FloatArray:
        """Tbtv(θd) (3.29) at the reference force [N·m]. Vectorised."""
        theta = as_float_array("disc_angle", disc_angle)
        out = np.full(theta.shape, self.offset)
        for k, (a, phi) in enumerate(zip(self.amplitudes, self.phases), start=1):
            out = out + a * np.cos(k * theta + phi)
        return out

    def unmodelled_share(self, order: int) -> float:
        """sqrt(Σ_{k>n} a_k² / Σ a_k²): the normalised RMSE left by an exact order-n compensator."""
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
            raise ParameterError(f"parameter `order` = {order!r} is invalid: allowed an integer ≥ 0")
        total = sum(a * a for a in self.amplitudes)
        if total == 0:
            return 0.0
        return math.sqrt(sum(a * a for a in self.amplitudes[int(order):]) / total)


@dataclass(frozen=True, eq=False)
class WheelSpeed:
    """A wheel (disc) speed profile; speeds ≥ 0 (the dynamometer does not reverse).

    Build with :meth:`constant`, :meth:`ramp` or :meth:`samples`.

    Attributes
    ----------
    kind : {"constant", "ramp", "samples"}
    speed : float
        Constant or initial speed [rad/s].
    acceleration : float
        Ramp slope [rad/s²]; a deceleration stops the disc at ω = 0.
    dt : float
        Sample spacing of ``speeds`` [s].
    speeds : ndarray
        Sampled speeds [rad/s], linearly interpolated and held after the last one; the angle is
        their exact integral.
    """

    kind: Literal["constant", "ramp", "samples"]
    speed: float = 0.0
    acceleration: float = 0.0
    dt: float = 0.0
    speeds: FloatArray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def constant(cls, speed: float | None = None, *, hz: float | None = None) -> WheelSpeed:
        """ω_d = ``speed`` [rad/s], or ``hz`` revolutions per second."""
        return cls("constant", speed=_speed("speed", speed, hz))

    @classmethod
    def ramp(
        cls, initial_speed: float | None = None, acceleration: float = 0.0, *, initial_hz: float | None = None
    ) -> WheelSpeed:
        """ω_d = max(ω_0 + α·t, 0): e.g. ``WheelSpeed.ramp(initial_hz=6, acceleration=-2)``."""
        return cls("ramp", speed=_speed("initial_speed", initial_speed, initial_hz), acceleration=_finite("acceleration", acceleration))

    @classmethod
    def samples(cls, dt: float, speeds: ArrayLike) -> WheelSpeed:
        """Sampled speeds [rad/s], one every ``dt`` [s]."""
        w = as_vector("speeds", speeds)
        if w.size == 0:
            raise InputError("input `speeds` is invalid: is empty; give at least one sample")
        if not np.all(np.isfinite(w)):
            raise InputError(f"input `speeds` is invalid: element {int(np.flatnonzero(~np.isfinite(w))[0])} is not finite")
        if np.any(w < 0):
            i = int(np.flatnonzero(w < 0)[0])
            raise InputError(f"input `speeds` is invalid: element {i} is {w[i]} rad/s; wheel speeds must be ≥ 0")
        step = _finite("dt", dt)
        if step <= 0:
            raise ParameterError(f"parameter `dt` = {step} is invalid: allowed > 0 [s]")
        return cls("samples", dt=step, speeds=w.copy())

    @property
    def speed_range(self) -> tuple[float, float]:
        """(min, max) speed over the profile's defined part [rad/s]."""
        if self.kind == "constant":
            return (self.speed, self.speed)
        if self.kind == "ramp":
            return (0.0, self.speed) if self.acceleration < 0 else (self.speed, math.inf if self.acceleration > 0 else self.speed)
        return (float(np.min(self.speeds)), float(np.max(self.speeds)))


def _speed(name: str, speed: float | None, hz: float | None) -> float:
    if (speed is None) == (hz is None):
        raise InputError(f"input `{name}` is invalid: give either {name} [rad/s] or the speed in hz, not both or neither")
    value = _finite(name, speed) if speed is not None else 2.0 * math.pi * _finite("hz", hz if hz is not None else 0.0)
    if value < 0:
        raise ParameterError(f"parameter `{name}` = {value} is invalid: allowed ≥ 0 [rad/s] (wheel speeds are not negative)")
    return value


@dataclass(frozen=True)
class DiscState:
    """Disc kinematics at sample times: angle [rad], speed [rad/s], acceleration [rad/s²]."""

    time: FloatArray
    angle: FloatArray
    speed: FloatArray
    acceleration: FloatArray


@dataclass(frozen=True, eq=False)
class Dynamometer:
    """The disc on the dynamometer: BTV profile, wheel speed, friction, torque sensor.

    Parameters
    ----------
    profile : BtvProfile
        Default :meth:`BtvProfile.reference`.
    wheel : WheelSpeed
        Default 5 Hz constant.
    scaling : {"fixed", "stiffness", "proportional"}
        How the BTV amplitude depends on the clamp force (module docs); default ``"fixed"``.
    mu : float
        True friction coefficient μ (the compensators use their own estimate μ̂) [-].
    disc_radius : float
        rd [m].
    initial_angle : float
        θd at t = 0 [rad].
    torque_noise_std : float
        Torque-sensor noise std [N·m] (Gaussian, seeded).
    wheel_speed_noise_std : float
        Wheel-speed-sensor noise std [rad/s].
    seed : int
        Noise seed: the same seed gives the same run.
    params : Params
        Calliper stiffness for the ``"stiffness"`` scaling (default Table 4.3).
    """

    profile: BtvProfile = field(default_factory=BtvProfile.reference)
    wheel: WheelSpeed = field(default_factory=lambda: WheelSpeed.constant(hz=5.0))
    scaling: Literal["fixed", "stiffness", "proportional"] = "fixed"
    mu: float = MU
    disc_radius: float = DISC_RADIUS
    initial_angle: float = 0.0
    torque_noise_std: float = 0.0
    wheel_speed_noise_std: float = 0.0
    seed: int = 0
    params: Params = field(default_factory=Params.optimised)
    _rust: _core.Dynamometer = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.scaling not in ("fixed", "stiffness", "proportional"):
            raise InputError(
                f"input `scaling` = {self.scaling!r} is invalid: allowed \"fixed\", \"stiffness\" or \"proportional\""
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError(f"parameter `seed` = {self.seed!r} is invalid: allowed an integer ≥ 0")
        p = self.profile
        w = self.wheel
        rust = _core.Dynamometer(
            self.params, p, w, scaling=self.scaling, mu=_finite("mu", self.mu),
            disc_radius=_finite("disc_radius", self.disc_radius), initial_angle=_finite("initial_angle", self.initial_angle),
            torque_noise_std=_finite("torque_noise_std", self.torque_noise_std),
            wheel_speed_noise_std=_finite("wheel_speed_noise_std", self.wheel_speed_noise_std), seed=int(self.seed),
        )  # fmt: skip
        object.__setattr__(self, "_rust", rust)

    def disc_state(self, time: ArrayLike) -> DiscState:
        """True disc angle, speed and acceleration at ``time`` [s] (≥ 0)."""
        t = as_vector("time", time)
        angle, speed, acceleration = self._rust.disc_state(t)
        return DiscState(t, angle, speed, acceleration)

    def torque_variation(self, disc_angle: ArrayLike, clamp_force: ArrayLike) -> FloatArray:
        """Tbtv with this dynamometer's scaling at each (θd [rad], Fcl [N]) [N·m]."""
        a = as_vector("disc_angle", disc_angle)
        f = as_vector("clamp_force", np.broadcast_to(as_float_array("clamp_force", clamp_force), a.shape))
        return self._rust.torque_variation(a, np.ascontiguousarray(f))

    def brake_torque(self, disc_angle: ArrayLike, clamp_force: ArrayLike) -> FloatArray:
        """True brake torque ``2·mu·rd·Fcl + Tbtv`` (3.27) [N·m] (no sensor noise)."""
        a = as_vector("disc_angle", disc_angle)
        f = np.ascontiguousarray(np.broadcast_to(as_float_array("clamp_force", clamp_force), a.shape))
        return 2.0 * self.mu * self.disc_radius * f + self._rust.torque_variation(a, f)

    @property
    def rust(self) -> _core.Dynamometer:
        """The Rust dynamometer (the rig runs a copy)."""
        return self._rust
