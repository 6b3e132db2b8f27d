"""The incumbent identification, Procedure 3.1 (Sec. 3.2.2), emulated on the simulator.

The thesis identified the stiffness and friction of Table 3.1 from four steady-state tests, which
took about nine hours of data collection ("the break-away tests without clamping and with clamping
each took over four hours to complete, while the constant velocity tests required approximately
half an hour"). :func:`classic_procedure` runs the same four tests on the full-order truth model
(Σemb,sim (3.6) with its 5 kHz current loop and Karnopp friction (3.9)–(3.10)), with sensor noise,
and fits the same models, so the package can compare them with the one-minute optimal transient of
Ch. 4 in experiment time and in accuracy.

The tests (Procedure 3.1, Steps 2 and 3):

``stiffness`` (Step 2)
    The existing clamp-force controller (NTOC on the prior model, Table 3.1) steps the clamp force
    through a staircase of levels up to 30 kN; at each level, once the encoder is still, the torque
    is released (the brake is self-locking, ``mu_s > N``, docs/modelling/readings.md#self-locking), and the encoder angle and the
    mean measured clamp force are recorded over a dwell. ``Fcl = k1·θ³ + k2·θ²`` (3.8) is fitted
    by linear least squares, contact at θ = 0 (the encoder is assumed zeroed at contact).
``breakaway_air_gap`` (Step 3a)
    From rest in the air gap (θ < 0, Fcl = 0) the torque is raised in small increments, each held,
    until the encoder shows motion. The break-away torque is the level that initiated the motion
    (the thesis' definition), measured as the mean measured torque of the last hold at rest plus
    the increment (during the hold in which the motor moves, the current loop is disturbed by the
    back-EMF). Trials alternate in direction, so the motor stays in the gap, and ``Ts0`` is the
    mean of their magnitudes (the thesis: 1000 observations, Fig. 3.7).
``breakaway_clamped`` (Step 3b)
    At each clamp-force level, from rest, the torque is stepped from zero until motion. Increasing
    the force (``apply``) breaks away at ``Tm = N·Fcl + Ts``; decreasing it (``release``) at
    ``Tm = N·Fcl − Ts``, which is negative because the brake self-locks. With both directions,
    ``T = N·Fcl + d·(Ts0 + mu_s·Fcl)`` (d = ±1) is linear in (N, Ts0, mu_s); the thesis' final
    ``mu_s`` is the fit with ``Ts0`` fixed at the air-gap value (its "constrained linear fit",
    Fig. 3.8), here with both directions, so that the gear ratio need not be known. With
    ``clamped_directions="apply"`` the thesis' own reduction ``Ts = Tm − N·Fcl`` (N from the data
    sheet) is used. The force is the mean measured force at rest before the ramp. Trials
    alternate apply/release. A release break-away lets the brake unwind (sliding, its friction
    falls towards the Coulomb level and N·Fcl drives it open), so before each trial the brake must
    be at rest within 15 % of the level, else the force controller re-clamps it.
``constant_velocity`` (Step 3c)
    In the air gap a speed PI on the measured speed (feed-forward ``J·ω̇_ref`` and the
    nominal-model friction; one integrator per direction, which learns the rest of the friction at
    the test speed; bandwidth ``min(150, 25 + 12.5·v)`` rad/s) follows a trapezoidal speed
    reference (``velocity_acceleration``) back and forth through the gap: the reference reverses
    when the remaining gap equals its braking distance. Each cruise, after a settling time
    (``velocity_settle``, or five loop time constants where the cruise is long enough), is a
    steady window: its mean speed is the encoder displacement over it, its friction the mean
    measured torque minus ``J·(mean acceleration)``, from centred encoder differences at its ends
    (in the air gap J·ω̇ = Kt·iq − Tf exactly). A speed is done when each direction has
    ``velocity_measure`` seconds of steady data. ``Tf(ω) = Tv·ω + TC + (Ts0 − TC)/(1 +
    (ω/ωs)²)`` (3.9) is fitted to the magnitudes by scipy ``least_squares`` with ``Ts0`` fixed at
    the air-gap value (:func:`fit_friction_curve`; the thesis took TC, Tv and ωs from this test).

Sensors (1 kHz): encoder angle exact; clamp force, motor speed and motor torque (``Kt·iq``) with
additive Gaussian noise, σ = 20 N, 1 rad/s and 0.014 N·m by default (docs/modelling/readings.md#sensor-noise-of-the-experiments).

**Simulated vs scheduled time.** Every second in which the procedure takes data or moves the brake
is simulated on the full-order model: each approach, dwell and wait for rest, each torque increment
of every break-away trial (1000 in the air gap by default, as the thesis), every cruise and
reversal of the constant-velocity runs. What is not simulated is the dead time between trials and
tests (returning to the start, waiting for currents and temperatures to settle, logging), which is
*scheduled*: ``air_gap_reset`` per air-gap trial, ``clamped_reset`` per clamped trial,
``velocity_setup`` per speed. :class:`ExperimentTime` reports both; the experiment time is their
sum. Inside a hold in which the brake is stuck (break-away increments, stiffness dwells) the
signals are constant but for a few milliseconds of current-loop transient, so the 1 kHz samples
are not generated one by one: the plant is integrated through the hold in a few chunks (with
motion checks after 2 ms, 10 ms and three more times), the true torque averaged at the chunk ends,
and the mean of the hold's n i.i.d. noise samples drawn exactly, as one N(0, σ²/n) value. The
approaches and the constant-velocity runs are simulated sample by sample, the controllers seeing
the noisy measurements.

**Inherent biases of the steady-state method** (visible with noise off; the tests check them):

* Break-away torques are quantised by the torque increment: the level that initiated motion lies
  up to one increment above the true static friction, up to two when the motion just above it is
  a creep too slow for the encoder to see within one hold (in the air gap ``Ts0 < TC``, so
  friction rises with speed and the motor creeps at ω ≈ (Tm − Ts0)/Tv), and up to 0.1 increment
  below it (the current loop overshoots each increment by 10 % for one 200 µs period). So
  ``Ts0`` comes out high by 0…2 increments (+0.9 % with 0.5 mN·m), and the unconstrained
  intercept of the clamped fit by about half its increment (+12 % with 10 mN·m; the thesis saw the
  same: 4.95 vs 4.68 × 10⁻² N·m, "larger torque increments … could possibly have resulted in a
  slightly larger" value). With ``Ts0`` fixed, the offset moves into ``mu_s``, by at most
  ``increment·ΣF/ΣF²`` (+0.5 %, bound 1.1 %).
* On the Karnopp model the break-away torque is exactly ``Ts`` (3.10); a smooth (tanh) model has
  no stiction and would creep below it. The truth here is Karnopp.
* The ``Ts0`` error enters the Stribeck amplitude ``Ts0 − TC`` of the velocity fit, mainly ωs
  (its sensitivity is ≈ 1: +0.9 % in Ts0 gives ≈ +1 % in ωs).
* The air gap limits the constant-velocity runs (``air_gap``, 20 rad by default; the thesis'
  1 rad/s run of Fig. 3.9 lasted 18 s in one direction, so its gap was at least ≈ 18 rad): at
  250 rad/s a pass cruises ≈ 30 ms and its steady window is ≈ 20 ms, in which the speed has not
  quite settled; the inertia correction (2.9 % of the torque there) leaves ≤ 0.12 %.
* Speed-sensor noise drives the loop: at 0.5 rad/s a 150 rad/s loop pushes the speed through
  zero and lowers the mean friction by ≈ 14 %; hence the bandwidth schedule (≈ 0.3 % left).
* Noise matters little: with the default sensors and schedule the estimates move by ≤ 0.5 % from
  their noise-free values; the spread of the air-gap break-away torques (≈ 1.4 mN·m, the torque
  noise averaged over one hold) is far below the thesis' 9 mN·m (Fig. 3.7), which came from the
  hardware, not from its sensors.

The modules: ``schedule`` (the schedule, experiment times, input checks), ``rig`` (the
simulated rig: truth plant, sensors, holds, force approach, speed loop), one module per test
(``stiffness``, ``breakaway``, ``velocity``), ``result`` (what the procedure
gives) and ``procedure`` (:func:`classic_procedure`, the driver).
"""

from .procedure import classic_procedure
from .result import (
    AirGapBreakawayData,
    ClampedBreakawayData,
    ClassicResult,
    ConstantVelocityData,
    StiffnessData,
)
from .schedule import TESTS, THESIS_DURATIONS, ClassicSchedule, ExperimentTime
from .velocity import fit_friction_curve

__all__ = [
    "TESTS",
    "THESIS_DURATIONS",
    "AirGapBreakawayData",
    "ClampedBreakawayData",
    "ClassicResult",
    "ClassicSchedule",
    "ConstantVelocityData",
    "ExperimentTime",
    "StiffnessData",
    "classic_procedure",
    "fit_friction_curve",
]
