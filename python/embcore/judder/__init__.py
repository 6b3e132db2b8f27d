"""Brake judder (Ch. 6–7): the disc on its dynamometer, the brake-corner model with its regulator
solution, the LPV compensator and the adaptive feed-forward compensator (AFC) (design in Python,
run-time in Rust) and the judder rig.

Typical use::

    import embcore
    from embcore import judder

    params = embcore.Params.optimised()
    corner = judder.BrakeCorner.from_ntoc(params, torque_reference=100.0)   # μ̂ = 0.9·0.607
    design = judder.design_lpv(corner, order=2)                             # Q = I, R = 1, Bw = Dw = 1
    lpv = design.compensator("tustin", 1e-3)
    dyno = judder.Dynamometer(judder.BtvProfile.reference(), judder.WheelSpeed.constant(hz=5))
    run = judder.simulate_judder(params, dyno, lpv, 20.0)
    base = judder.simulate_judder(params, dyno, None, 20.0)
    judder.judder_metrics(run, base, window=(16, 20)).normalised_rmse     # ≈ 0.127

    afc = judder.AfcDesign.with_gain(corner, 2, 3.0).compensator(4e-3)     # AFC (7.2), Euler at 250 Hz
    judder.DecayRateLmi(corner, 1).bound(4.75).alpha                        # ≈ 0.090 1/s (Fig. 7.2)
"""

from __future__ import annotations

from .afc import (
    DEFAULT_WHEEL_ACCELERATION_RANGE,
    AfcCompensator,
    AfcDesign,
    DecayBound,
    DecayRateLmi,
    error_system_matrix,
    frozen_decay_rate,
    tune_gain,
)
from .corner import DEFAULT_MU_HAT, BrakeCorner, check_order, closed_loop_gains
from .disc import (
    DISC_RADIUS,
    MEASURED_FORCE,
    MU,
    BtvProfile,
    DiscState,
    Dynamometer,
    WheelSpeed,
)
from .lpv import (
    DEFAULT_WHEEL_SPEED_RANGE,
    LmiSolution,
    LpvCompensator,
    LpvDesign,
    ObserverDecay,
    ObserverNoise,
    design_lpv,
    lqr_gain,
    observer_gain_lmi,
)
from .metrics import (
    JudderMetrics,
    harmonic_amplitudes,
    judder_metrics,
    normalised_rmse,
    rmse_without_mean,
)
from .rig import JudderResult, JudderRun, simulate_judder, start_judder
from .quarter_vehicle import ProductionSensing, QuarterVehicle, VehicleResult, simulate_vehicle_judder

__all__ = [
    "DEFAULT_MU_HAT",
    "DEFAULT_WHEEL_ACCELERATION_RANGE",
    "DEFAULT_WHEEL_SPEED_RANGE",
    "DISC_RADIUS",
    "MEASURED_FORCE",
    "MU",
    "AfcCompensator",
    "AfcDesign",
    "BrakeCorner",
    "BtvProfile",
    "DecayBound",
    "DecayRateLmi",
    "DiscState",
    "Dynamometer",
    "JudderMetrics",
    "JudderResult",
    "JudderRun",
    "LmiSolution",
    "LpvCompensator",
    "LpvDesign",
    "ObserverDecay",
    "ObserverNoise",
    "ProductionSensing",
    "QuarterVehicle",
    "VehicleResult",
    "WheelSpeed",
    "check_order",
    "closed_loop_gains",
    "design_lpv",
    "error_system_matrix",
    "frozen_decay_rate",
    "harmonic_amplitudes",
    "judder_metrics",
    "lqr_gain",
    "normalised_rmse",
    "observer_gain_lmi",
    "rmse_without_mean",
    "simulate_judder",
    "simulate_vehicle_judder",
    "start_judder",
    "tune_gain",
]
