"""Write an FMU: the model's configuration, its description and the C library, zipped.

The library (``binaries/``) is the same for every FMU and both standards: embcore's Rust core
behind the FMI 2.0 and 3.0 C API, built with the wheel, with no Python inside. The configuration
(``resources/embcore.config``) holds the parameter set and every object the unit runs (plant
options, controller, sensors); the parameters' start values in the description are its values.
"""

from __future__ import annotations

import hashlib
import uuid
import zipfile
from pathlib import Path
from typing import Literal

from embcore import _core
from embcore.plant import Friction, Integrator
from embcore.control.controllers import CascadedPi, ClampForceController, Ntoc
from embcore.control.mpc.lookup import ExplicitMpc
from embcore.control.mpc.nmpc import Nmpc
from embcore.control.tuning import tune_baseline_pi
from embcore.errors import InputError
from embcore.judder import AfcCompensator, AfcDesign, BrakeCorner, LpvCompensator, design_lpv
from embcore.params import Params
from embcore.sim.sensors import Sensors

from .description import FmuVariable, ModelInfo, model_description

__all__ = ["COMPENSATORS", "CONTROLLERS", "KINDS", "FmuVariable", "build_compensator", "build_controller", "default_rate", "export_fmu", "fmu_variables"]

#: The controllers an FMU can be built with by name.
CONTROLLERS = ("ntoc", "pi", "nmpc", "explicit-mpc")

#: The judder compensators an FMU can be built with by name (Ch. 6 and 7).
COMPENSATORS = ("lpv", "afc")

#: What :func:`export_fmu` exports: the plant, the plant under a controller, a controller alone
#: or a judder compensator alone.
KINDS = ("plant", "closed-loop", *CONTROLLERS, "controller", *COMPENSATORS)

_CLASSES: dict[str, type[ClampForceController]] = {"ntoc": Ntoc, "pi": CascadedPi, "nmpc": Nmpc, "explicit-mpc": ExplicitMpc}

_CONFIG_FILE = "embcore.config"

_DESCRIPTIONS = {
    "plant": "The EMB's full-order model Σemb,sim (C. F. Lee 2013, (3.6)) with its 5 kHz PI current loop, "
    "±vq_max voltage and amplifier current limits, driven by a motor-torque reference.",
    "closed-loop": "The EMB's full-order model under a clamp-force controller sampled at its own rate, "
    "driven by a clamp-force reference.",
    "controller": "A clamp-force controller of C. F. Lee (2013), Ch. 5, alone: measured force, angle and speed "
    "and the reference in, the motor-torque command out, sampled at its rate.",
    "compensator": "A brake-judder (BTV) compensator of C. F. Lee (2013), Ch. 6-7, alone: measured brake torque, "
    "its reference, disc angle and wheel speed in, the clamp-force reference out, sampled at its rate.",
}


def build_compensator(name: str, params: Params) -> LpvCompensator | AfcCompensator:
    """The judder compensator called ``name`` as the thesis designs it, on the corner of an NTOC-
    controlled EMB at 100 N·m: ``lpv`` of order 2 (LQR and LMI design, Tustin at 1 kHz), ``afc`` of
    order 2 with gain 3 1/s (forward Euler at 250 Hz)."""
    corner = BrakeCorner.from_ntoc(params, torque_reference=100.0)
    if name == "lpv":
        return design_lpv(corner, 2).compensator("tustin", 1e-3)
    if name == "afc":
        return AfcDesign.with_gain(corner, 2, 3.0).compensator(4e-3)
    raise InputError(f"input `compensator` is invalid: {name!r}; allowed {', '.join(COMPENSATORS)}")


def default_rate(controller: ClampForceController) -> float:
    """The rate a controller is built for [Hz]: the NMPC's and the explicit MPC's sample time
    (4 ms in the thesis), the PI's integrator period, 1 kHz for the others."""
    if isinstance(controller, Nmpc):
        return 1.0 / controller.settings.ts
    if isinstance(controller, ExplicitMpc):
        return 1.0 / float(controller.table.settings.get("ts", 4e-3))
    if isinstance(controller, CascadedPi):
        return 1.0 / controller.period
    return 1000.0


def build_controller(name: str, params: Params, *, control_rate: float | None = None, table: str | Path | None = None) -> ClampForceController:
    """The controller called ``name`` ("ntoc", "pi", "nmpc", "explicit-mpc"), tuned for ``params``
    as the thesis does: NTOC with its default gains, the PI by the baseline tuning rule at
    ``control_rate``, the NMPC with Problem 5.3's settings, the explicit MPC on ``table``."""
    if name == "ntoc":
        return Ntoc(params)
    if name == "pi":
        rate = 1000.0 if control_rate is None else control_rate
        return CascadedPi(tune_baseline_pi(params, control_rate=rate), 1.0 / rate)
    if name == "nmpc":
        return Nmpc(params)
    if name == "explicit-mpc":
        if table is None:
            raise InputError("input `table` is invalid: the explicit MPC needs a table file (.embt); build one with embcore.control.build_table")
        return ExplicitMpc(table, params=params)
    raise InputError(f"input `controller` is invalid: {name!r}; allowed {', '.join(CONTROLLERS)}")


def _controller_for(kind: str, params: Params, controller: ClampForceController | None, control_rate: float | None, table: str | Path | None) -> ClampForceController | None:
    if kind == "plant":
        if controller is not None:
            raise InputError("input `controller` is invalid: a plant FMU has no controller; use kind='closed-loop'")
        return None
    if kind in CONTROLLERS:
        if controller is None:
            return build_controller(kind, params, control_rate=control_rate, table=table)
        if not isinstance(controller, _CLASSES[kind]):
            raise InputError(f"input `controller` is invalid: kind={kind!r} needs an embcore.control.{_CLASSES[kind].__name__}")
        return controller
    if controller is None:
        if kind == "controller":
            raise InputError("input `controller` is invalid: kind='controller' exports the controller given; none was")
        return Ntoc(params)
    return controller


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("embcore")
    except PackageNotFoundError:
        return "0+unknown"


def fmu_variables(config: bytes) -> list[FmuVariable]:
    """The variables of an FMU configuration, in value-reference order."""
    return [FmuVariable(**v) for v in _core.fmu_variables(config)]


def export_fmu(
    path: str | Path,
    kind: str = "plant",
    *,
    params: Params | None = None,
    controller: ClampForceController | None = None,
    fmi_version: Literal[2, 3] = 3,
    input: Literal["torque", "voltage"] = "torque",
    friction: Friction = "karnopp",
    substeps: int = 1,
    integrator: Integrator = "auto",
    control_rate: float | None = None,
    table: str | Path | None = None,
    sensors: Sensors | None = None,
    compensator: LpvCompensator | AfcCompensator | None = None,
    step_size: float | None = None,
    stop_time: float = 1.0,
    model_identifier: str | None = None,
) -> Path:
    """Export a co-simulation FMU.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file to write (replaced if it exists).
    kind : {"plant", "closed-loop", "ntoc", "pi", "nmpc", "explicit-mpc", "controller"}
        ``plant``: the full-order model, input ``torque_reference`` [N·m]; ``closed-loop``: the
        plant under ``controller`` (default NTOC), input ``clamp_force_reference`` [N];
        ``ntoc``, ``pi``, ``nmpc``, ``explicit-mpc`` or ``controller`` (the one given): the
        controller alone, inputs the measured ``clamp_force``, ``motor_angle``, ``motor_speed``
        and the reference, output ``torque_reference``; ``lpv``, ``afc``: the judder
        compensator alone, inputs ``measured_brake_torque``, ``brake_torque_reference``,
        ``disc_angle``, ``wheel_speed``, output ``clamp_force_reference`` [N].
    params : Params, optional
        The parameter set (default Table 4.3); every scalar field becomes a parameter with this
        start value, settable before initialisation ends.
    controller : ClampForceController, optional
        The controller of a closed-loop or controller FMU, exported as it is configured.
    fmi_version : {3, 2}
        FMI 3.0 or 2.0.
    input : {"torque", "voltage"}
        What drives a plant FMU: ``torque_reference`` [N·m] through the PI current loop, or
        ``voltage_command`` [V] with the loop off (for a current controller of one's own).
    friction, substeps, integrator
        The plant's friction model and numerical options, as in :func:`embcore.simulate_open_loop`.
    control_rate : float, optional
        Sample rate of the controller [Hz] (default: the rate it is built for, see
        :func:`default_rate`); in a closed loop its period is a whole number of 200 µs
        current-loop periods.
    table : path-like, optional
        The explicit MPC's table file (kind ``explicit-mpc``); it travels in the FMU's
        ``resources/``.
    sensors : Sensors, optional
        The closed loop's sensors (default ideal).
    compensator : LpvCompensator or AfcCompensator, optional
        The compensator of kind ``lpv`` or ``afc`` (default: :func:`build_compensator`'s).
    step_size, stop_time : float
        The default experiment written to the description [s]; the step defaults to 1 ms, or
        for a controller alone to its sample period.
    model_identifier : str, optional
        The FMU's model identifier (default ``embcore_<kind>``): the binary's name.

    Returns
    -------
    Path
        The written FMU.
    """
    if kind not in KINDS:
        raise InputError(f"input `kind` is invalid: {kind!r}; allowed {', '.join(KINDS)}")
    if fmi_version not in (2, 3):
        raise InputError(f"input `fmi_version` is invalid: {fmi_version!r}; allowed 3 or 2")
    if control_rate is not None and not (control_rate > 0.0 and control_rate != float("inf")):
        raise InputError(f"input `control_rate` is invalid: {control_rate}; must be finite and > 0 [Hz]")
    if input not in ("torque", "voltage") or input == "voltage" and kind != "plant":
        raise InputError(f"input `input` is invalid: {input!r}; allowed 'torque', or 'voltage' for kind='plant'")
    params = Params.optimised() if params is None else params
    judder = None
    if kind in COMPENSATORS:
        expected = LpvCompensator if kind == "lpv" else AfcCompensator
        if compensator is not None and not isinstance(compensator, expected):
            raise InputError(f"input `compensator` is invalid: kind={kind!r} needs an embcore.judder.{expected.__name__}")
        judder = build_compensator(kind, params) if compensator is None else compensator
        if controller is not None:
            raise InputError(f"input `controller` is invalid: a {kind} FMU has no clamp-force controller")
    elif compensator is not None:
        raise InputError(f"input `compensator` is invalid: kind={kind!r} has no judder compensator; use kind='lpv' or 'afc'")
    law = None if judder is not None else _controller_for(kind, params, controller, control_rate, table)
    rate = control_rate if control_rate is not None or law is None else default_rate(law)
    if law is not None and rate is not None and isinstance(law, (Nmpc, ExplicitMpc)) and abs(rate - default_rate(law)) > 1e-9 * rate:
        raise InputError(
            f"input `control_rate` is invalid: {rate} Hz, but the {type(law).__name__} predicts with its own sample time "
            f"(1/{default_rate(law):g} s); build it for this rate instead"
        )
    unit: Literal["plant", "closed-loop", "controller", "compensator"] = (
        "plant" if kind == "plant" else "closed-loop" if kind == "closed-loop" else "compensator" if judder is not None else "controller"
    )
    identifier = model_identifier or "embcore_" + kind.replace("-", "_")
    if not identifier.isidentifier():
        raise InputError(f"input `model_identifier` is invalid: {identifier!r}; must be a C identifier")

    def configure(token: str) -> bytes:
        return _core.fmu_config(
            unit,
            params,
            token,
            friction=friction,
            substeps=substeps,
            integrator=integrator,
            controller=None if law is None else law.rust,
            control_period=1e-3 if rate is None else 1.0 / rate,
            sensors=sensors,
            compensator=None if judder is None else judder.rust,
            input=input,
        )

    # The token is the configuration's own hash: the same export gives the same FMU.
    token = "{" + str(uuid.UUID(bytes=hashlib.sha256(configure("") + identifier.encode()).digest()[:16])) + "}"
    config = configure(token)
    variables = fmu_variables(config)
    base = _core.fmu_base_period(config)
    if step_size is None:
        step_size = base if unit in ("controller", "compensator") else 1e-3
    if not (step_size > 0.0 and abs(round(step_size / base) * base - step_size) <= 1e-9 * step_size and round(step_size / base) >= 1):
        raise InputError(f"input `step_size` is invalid: {step_size} s; must be a whole multiple of the FMU's step {base} s")
    built = law if law is not None else judder
    name = f"embcore {kind}" + (f" ({type(built).__name__})" if built is not None else "")
    info = ModelInfo(name, identifier, token, _DESCRIPTIONS[unit], _version(), step_size, stop_time, base)
    fmi3_platform, fmi2_platform, extension = _core.fmu_platform()
    platform = fmi3_platform if fmi_version == 3 else fmi2_platform
    if platform is None:
        raise InputError(f"input `fmi_version` is invalid: FMI 2.0 names no platform for {fmi3_platform}; export FMI 3.0")
    path = Path(path)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as fmu:
        fmu.writestr("modelDescription.xml", model_description(variables, info, fmi_version))
        fmu.writestr(f"binaries/{platform}/{identifier}.{extension}", _core.fmu_library())
        fmu.writestr(f"resources/{_CONFIG_FILE}", config)
    return path

