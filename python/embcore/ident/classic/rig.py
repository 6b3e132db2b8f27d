"""The simulated test rig of Procedure 3.1: the full-order truth plant sampled at 1 kHz with noisy
sensors and a simulated-time clock (:class:`Rig`), its stuck holds integrated in chunks, the
closed-loop approach to a clamp-force level, and the speed loop of the constant-velocity tests
(:class:`SpeedLoop`)."""

from __future__ import annotations

import math

import numpy as np

from embcore import _core
from embcore.control.controllers import Ntoc
from embcore.errors import EmbcoreError
from embcore.params import Params

from .schedule import SAMPLE_RATE

__all__ = ["GAP_MARGIN", "Rig", "SpeedLoop"]

GAP_MARGIN = 1.0  # kept free at each end of the air gap [rad]
_HOLD_CHUNKS = 4  # integration chunks per stuck hold (see the package docstring)
_SETTLE = 0.05  # zero-torque settling after an approach or a break-away [s]
_STILL = 1e-5  # encoder change that counts as still [rad]
_APPROACH_WAIT = 1.0  # longest wait for the brake to come to rest after an approach [s]
_APPROACH_ATTEMPTS = 5


def _split(n: int, parts: int) -> list[int]:
    return [n // parts + (1 if i < n % parts else 0) for i in range(parts)]


class Rig:
    """The full-order truth plant sampled at 1 kHz with noisy sensors and a simulated-time clock.

    Parameters
    ----------
    truth : Params
        The simulated brake (full order, Karnopp friction).
    angle : float
        Initial motor angle [rad], at rest.
    rng : numpy.random.Generator
        Source of the sensor noise.
    sigma : (float, float, float)
        Noise std of the clamp force [N], motor speed [rad/s] and motor torque [N·m].
    """

    def __init__(self, truth: Params, angle: float, rng: np.random.Generator, sigma: tuple[float, float, float]) -> None:
        # The Rust stepper behind :class:`embcore.Plant` (full order, Karnopp friction, default
        # integrator), called directly: these loops make millions of calls.
        self.plant = _core.Plant(truth, "full", x0=[angle, 0.0], friction="karnopp", method="euler", substeps=1, integrator="auto")
        self.rng = rng
        self.sigma = sigma
        self.sigma_force, _, self.sigma_torque = sigma
        self.dt = 1.0 / SAMPLE_RATE
        self.samples = 0
        self._noise: list[list[float]] = []
        self._next = 0

    @property
    def simulated(self) -> float:
        """Simulated time so far [s]."""
        return self.samples * self.dt

    def noise(self) -> list[float]:
        """The next [force, speed, torque] sensor-noise sample [N, rad/s, N·m]."""
        if self._next >= len(self._noise):
            self._noise = (self.rng.standard_normal((4096, 3)) * np.asarray(self.sigma)).tolist()
            self._next = 0
        self._next += 1
        return self._noise[self._next - 1]

    def read(self) -> tuple[float, float, float]:
        """One sample: (encoder angle, measured clamp force, measured motor speed)."""
        n = self.noise()
        s = self.plant.sample(0.0)
        return s["motor_angle"], s["clamp_force"] + n[0], s["motor_speed"] + n[1]

    def step(self, torque: float) -> None:
        """Hold ``torque`` for one sample period."""
        self.plant.advance(torque, self.dt)
        self.samples += 1

    def state(self) -> tuple[float, float]:
        """True (angle, clamp force) now."""
        s = self.plant.sample(0.0)
        return s["motor_angle"], s["clamp_force"]

    def hold(self, torque: float, duration: float, watch: tuple[float, float] | None = None) -> tuple[float, float, int, bool]:
        """Hold ``torque`` for ``duration``: (final angle, mean true torque, samples simulated, moved).

        With ``watch = (start angle, threshold)`` the hold stops at the first check at which the
        encoder has moved more than the threshold from the start (checks after 2 ms, 10 ms and
        at three more instants: a Karnopp break-away happens as the current rises, and the
        motor is stopped before it runs far)."""
        n = max(1, round(duration * SAMPLE_RATE))
        sizes = [2, 8] + _split(n - 10, _HOLD_CHUNKS - 1) if n >= 20 else _split(n, min(n, _HOLD_CHUNKS))
        mean = 0.0
        done = 0
        angle = 0.0
        moved = False
        for size in sizes:
            self.plant.advance(torque, size * self.dt)
            s = self.plant.sample(0.0)
            mean += s["motor_torque"] * size
            done += size
            angle = s["motor_angle"]
            if watch is not None and abs(angle - watch[0]) > watch[1]:
                moved = True
                break
        self.samples += done
        return angle, mean / done, done, moved

    def mean_noise(self, sigma: float, samples: int) -> float:
        """The mean of ``samples`` i.i.d. N(0, σ²) sensor samples, drawn as one value."""
        return sigma * float(self.rng.standard_normal()) / math.sqrt(samples)

    def settle(self) -> None:
        """Hold zero torque for the settling time."""
        self.hold(0.0, _SETTLE)

    def at_rest(self) -> bool:
        """Hold zero torque for the settling time: whether the encoder stayed still."""
        start, _ = self.state()
        return not self.hold(0.0, _SETTLE, (start, _STILL))[3]

    def approach(self, controller: Ntoc, force: float, duration: float) -> None:
        """Drive to the clamp force ``force`` with the force controller, keep it on until the
        encoder has been still for 20 ms, then release the torque (the brake self-locks).

        Releasing a brake that still moves backwards would let it unwind: sliding, its friction
        drops to the Coulomb level and the load torque N·Fcl drives it open. If that happens the
        approach is repeated.
        """
        steps = max(1, round(duration * SAMPLE_RATE))
        for _ in range(_APPROACH_ATTEMPTS):
            controller.reset()
            still = 0
            last = float("nan")
            for k in range(steps + round(_APPROACH_WAIT * SAMPLE_RATE)):
                angle, measured_force, measured_speed = self.read()
                still = still + 1 if abs(angle - last) <= _STILL else 0
                last = angle
                if k >= steps and still >= 20:
                    break
                self.step(controller.step(measured_force, angle, measured_speed, force))
            if self.at_rest():
                return
        raise EmbcoreError(f"the force controller did not bring the brake to rest at {force:.0f} N")


class SpeedLoop:
    """The speed loop of the constant-velocity tests: a PI on the measured motor speed with
    feed-forward ``J·ω̇_ref`` and the nominal friction (3.9) at the reference speed, and one
    integrator per direction, which learns the rest of the friction at the test speed.

    Parameters
    ----------
    nominal : Params
        The operator's model: J, the friction (3.9) and the torque limit Tm_max.
    bandwidth : float
        ω_n [rad/s]: kp = 2·ω_n·J, ki = ω_n²·J.
    dt : float
        Sample period [s].
    """

    def __init__(self, nominal: Params, bandwidth: float, dt: float) -> None:
        self.kp, self.ki = 2.0 * bandwidth * nominal.J, bandwidth**2 * nominal.J
        self.inertia = nominal.J
        self.friction = (nominal.TC, nominal.Ts0, nominal.Tv, nominal.omega_s)
        self.tm_max = nominal.Tm_max
        self.dt = dt
        self.integrator = {1: 0.0, -1: 0.0}

    def step(self, reference: float, change: float, measured_speed: float) -> float:
        """The motor-torque command [N·m], within ±Tm_max (the integrator holds while limited),
        for the speed ``reference`` [rad/s] and its ``change`` over this sample [rad/s]."""
        error = reference - measured_speed
        sign = 1 if reference >= 0.0 else -1
        tc, ts0, tv, omega_s = self.friction
        w = abs(reference)
        friction = math.copysign(tv * w + tc + (ts0 - tc) / (1.0 + (w / omega_s) ** 2), reference) if w > 0.0 else 0.0
        command = self.inertia * change / self.dt + friction + self.integrator[sign] + self.kp * error
        if command > self.tm_max:
            return self.tm_max
        if command < -self.tm_max:
            return -self.tm_max
        self.integrator[sign] += self.ki * error * self.dt
        return command
