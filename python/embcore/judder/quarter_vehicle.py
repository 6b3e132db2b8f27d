"""A braked quarter vehicle with production-car sensing (beyond the thesis; Sec. 8.2 asks for it).

A production car has neither the dynamometer's torque sensor nor a disc encoder. Here one corner
of a vehicle rolls without slip down a grade whose downhill torque balances the brake torque
reference, so the mean wheel speed holds ("light braking on a descent", the thesis' fixed-speed
case) and the wheel speed follows the brake torque::

    (J_w + m·r²)·ω̇_d = T_g − Tb,    Tb = 2·μ·rd·Fcl + Tbtv(θd)   (3.27)

The EMB is the closed-loop model (6.1)–(6.3), the compensator the LPV of Ch. 6 or the AFC of
Ch. 7. Sensing options (:class:`ProductionSensing`):

- **torque** ``"sensor"`` (the rig's torque sensor, Gaussian noise) or ``"deceleration"``: a body
  accelerometer reads the specific force f = v̇ − g·sin β = −F_b/m (F_b the road's braking force on
  the tyre; gravity does not appear, so the grade need not be known) with bias and noise, through a
  first-order low-pass; the estimate is T̂b = −m·r·f̃. It neglects the wheel's own inertia
  (r·F_b = Tb + J_w·ω̇_d), which scales the seen torque variation by 1 − J_w/(J_w + m·r²). Not
  modelled: tyre slip and compliance, suspension pitch, and the other three corners, whose own
  torque variations reach the same accelerometer;
- **speed** ``"ideal"`` (true speed, Gaussian noise) or ``"tone-wheel"``: an ABS tone wheel with
  ``teeth`` teeth, each edge displaced by a fixed pitch error (Gaussian, std ``pitch_error`` of a
  pitch, seeded), the speed being the nominal pitch over the time between the last two edges, held
  in between; a constant ``speed_bias`` [rad/s] may be added to either;
- **angle** (the AFC's schedule; the LPV needs none) ``"encoder"`` (the true disc angle) or
  ``"integrated"``: ∫ measured speed dt (forward Euler at the sample time, from the true initial
  angle), recorded as ``integrated_disc_angle``. It drifts by ``speed_bias``·t and, with pitch
  errors, by a fixed amount per revolution: the reciprocal-time speed over-weights the short
  pitches (Jensen: Σ_j Δt_j/Δt_{j−1} ≥ teeth over a revolution), ≈ 3σ² of a pitch per tooth for a
  pitch-error std σ. Counting edges instead would not drift (not modelled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from embcore import _core
from embcore.errors import InputError, ParameterError
from embcore.params import Params

from .corner import BrakeCorner
from .disc import DISC_RADIUS, MU, BtvProfile
from .afc import AfcCompensator
from .lpv import LpvCompensator

__all__ = ["ProductionSensing", "QuarterVehicle", "VehicleResult", "simulate_vehicle_judder"]

FloatArray = NDArray[np.float64]
GRAVITY = 9.81


@dataclass(frozen=True)
class QuarterVehicle:
    """One corner of a vehicle (SI units).

    Attributes
    ----------
    mass : float
        Corner mass m [kg] (a 1600 kg car: 400).
    wheel_radius : float
        Rolling radius r [m].
    wheel_inertia : float
        Wheel, hub and disc inertia J_w [kg·m²].
    grade_torque : float or None
        Downhill torque of the grade at the wheel T_g = m·g·sin β·r [N·m]; None: Tb_r (balanced).
    """

    mass: float = 400.0
    wheel_radius: float = 0.3
    wheel_inertia: float = 1.0
    grade_torque: float | None = None

    def __post_init__(self) -> None:
        for name in ("mass", "wheel_radius", "wheel_inertia"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"parameter `vehicle.{name}` = {v!r} is invalid: allowed finite and > 0")

    @property
    def equivalent_inertia(self) -> float:
        """J_w + m·r² [kg·m²]."""
        return self.wheel_inertia + self.mass * self.wheel_radius**2

    def grade(self, torque_reference: float) -> float:
        """sin β of the grade [-]."""
        torque = self.grade_torque if self.grade_torque is not None else torque_reference
        return torque / (self.mass * GRAVITY * self.wheel_radius)


@dataclass(frozen=True)
class ProductionSensing:
    """What the compensator measures (module docs).

    Attributes
    ----------
    torque : {"sensor", "deceleration"}
    torque_noise_std : float
        Torque-sensor noise std [N·m] (``"sensor"``).
    accelerometer_noise_std : float
        Accelerometer noise std per sample [m/s²] (``"deceleration"``; default 0.03 ≈ 3 mg).
    accelerometer_bias : float
        Accelerometer bias [m/s²] (default 0.02 ≈ 2 mg).
    accelerometer_bandwidth : float
        Its first-order low-pass [Hz] (default 50).
    speed : {"ideal", "tone-wheel"}
    speed_noise_std : float
        Speed noise std [rad/s] (``"ideal"``).
    teeth : int
        Tone-wheel teeth (default 48).
    pitch_error : float
        Per-tooth edge error std [fraction of a pitch] (default 0.005).
    speed_bias : float
        Constant bias of the measured speed [rad/s] (default 0).
    angle : {"encoder", "integrated"}
        The compensator's disc angle: the true one or ∫ measured speed dt (module docs).
    seed : int
        Noise and pitch-error seed.
    """

    torque: Literal["sensor", "deceleration"] = "sensor"
    torque_noise_std: float = 0.0
    accelerometer_noise_std: float = 0.03
    accelerometer_bias: float = 0.02
    accelerometer_bandwidth: float = 50.0
    speed: Literal["ideal", "tone-wheel"] = "ideal"
    speed_noise_std: float = 0.0
    teeth: int = 48
    pitch_error: float = 0.005
    speed_bias: float = 0.0
    angle: Literal["encoder", "integrated"] = "encoder"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.torque not in ("sensor", "deceleration"):
            raise InputError(f"input `sensing.torque` = {self.torque!r} is invalid: allowed \"sensor\" or \"deceleration\"")
        if self.speed not in ("ideal", "tone-wheel"):
            raise InputError(f"input `sensing.speed` = {self.speed!r} is invalid: allowed \"ideal\" or \"tone-wheel\"")
        if self.angle not in ("encoder", "integrated"):
            raise InputError(f"input `sensing.angle` = {self.angle!r} is invalid: allowed \"encoder\" or \"integrated\"")
        if isinstance(self.teeth, bool) or not isinstance(self.teeth, int) or not 4 <= self.teeth <= 1000:
            raise ParameterError(f"parameter `sensing.teeth` = {self.teeth!r} is invalid: allowed an integer in 4..=1000")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"parameter `sensing.seed` = {self.seed!r} is invalid: allowed an integer ≥ 0")


@dataclass(frozen=True)
class VehicleResult:
    """Columns, one row per compensator sample (SI units); ``measured_brake_torque`` is what the
    compensator saw, ``integrated_disc_angle`` ∫ measured speed dt."""

    time: FloatArray
    disc_angle: FloatArray
    integrated_disc_angle: FloatArray
    wheel_speed: FloatArray
    measured_wheel_speed: FloatArray
    brake_torque: FloatArray
    measured_brake_torque: FloatArray
    brake_torque_error: FloatArray
    clamp_force: FloatArray
    clamp_force_reference: FloatArray
    compensating: FloatArray

    def window(self, start: float, end: float) -> VehicleResult:
        """The rows with start ≤ time < end."""
        mask = (self.time >= start) & (self.time < end)
        return VehicleResult(**{f.name: getattr(self, f.name)[mask] for f in fields(self)})


def simulate_vehicle_judder(
    params: Params,
    corner: BrakeCorner,
    compensator: LpvCompensator | AfcCompensator | None,
    duration: float,
    *,
    vehicle: QuarterVehicle | None = None,
    sensing: ProductionSensing | None = None,
    profile: BtvProfile | None = None,
    initial_speed: float = 2.0 * math.pi * 5.0,
    mu: float = MU,
    sample_time: float | None = None,
    compensate_from: float = 0.0,
) -> VehicleResult:
    """Simulate the braked quarter vehicle (module docs).

    Parameters
    ----------
    params : Params
    corner : BrakeCorner
        kp, kd, k̄ of the EMB model (6.1), Tb_r and μ̂ of the feed-forward.
    compensator : LpvCompensator, AfcCompensator or None
        None: uncompensated (Fcl_r = Fcl_ff (6.17)); its sample time must be ``sample_time``.
        Copied: the caller's state is untouched.
    duration : float
        [s].
    vehicle : QuarterVehicle, optional
    sensing : ProductionSensing, optional
        Default: ideal torque sensor and wheel speed.
    profile : BtvProfile, optional
        Fixed-amplitude BTV (default ``reference``); its offset is not used.
    initial_speed : float
        ω_d at t = 0 [rad/s] (default 5 Hz).
    mu : float
        True μ [-].
    sample_time : float, optional
        Compensator, sensor and EMB-model period [s] (default the compensator's, else 1 ms).
    compensate_from : float
        Compensation starts here [s] (from a reset state).
    """
    v = vehicle if vehicle is not None else QuarterVehicle()
    s = sensing if sensing is not None else ProductionSensing()
    btv = profile if profile is not None else BtvProfile.reference()
    if compensator is not None and not isinstance(compensator, (LpvCompensator, AfcCompensator)):
        raise InputError(f"input `compensator` = {compensator!r} is invalid: allowed an LpvCompensator, an AfcCompensator or None")
    ts = sample_time if sample_time is not None else (compensator.sample_time if compensator is not None else 1e-3)
    tb_r = corner.torque_reference
    grade_torque = v.grade_torque if v.grade_torque is not None else tb_r
    columns = _core.simulate_vehicle_judder(
        params, corner, v, s, btv, compensator=compensator.rust if compensator is not None else None,
        duration=float(duration), grade_torque=float(grade_torque), initial_speed=float(initial_speed), mu=float(mu),
        disc_radius=DISC_RADIUS, sample_time=float(ts), compensate_from=float(compensate_from),
    )
    return VehicleResult(**columns)
