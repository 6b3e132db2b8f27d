"""Type stubs for the Rust extension ``embcore._core`` (hand-written; checked by stubtest)."""

from collections.abc import Callable
from typing import Any, Literal, Protocol, final

import numpy as np
from numpy.typing import NDArray

_F64 = NDArray[np.float64]

_Model = Literal["full", "reduced"]
_PlantModel = Literal["full", "reduced", "discrete"]
_Method = Literal["euler", "rk4"]
_Integrator = Literal["auto", "sdirk3", "rk4"]
_Storage = Literal["f64", "f32", "i16"]
_Lookup = Literal["linear", "nearest"]
_Friction = Literal["karnopp", "smooth"]

class _Sensors(Protocol):
    """``embcore.control.Sensors`` (read by attribute)."""

    @property
    def force_noise_std(self) -> float: ...
    @property
    def force_quantum(self) -> float: ...
    @property
    def counts_per_revolution(self) -> float | None: ...
    @property
    def speed_noise_std(self) -> float: ...
    @property
    def seed(self) -> int: ...

class _NtocGains(Protocol):
    """``embcore.control.NtocGains`` (read by attribute)."""

    @property
    def ks(self) -> float: ...
    @property
    def s_sat(self) -> float: ...
    @property
    def omega_sat(self) -> float: ...
    @property
    def kc(self) -> float: ...
    @property
    def velocity_band(self) -> float: ...

class _DesignProblem(Protocol):
    """The design problem of ``embcore.ident.design`` (read by attribute)."""

    @property
    def params(self) -> Any: ...
    @property
    def p_bar(self) -> list[float]: ...
    @property
    def p_nom(self) -> list[float]: ...
    @property
    def hold(self) -> int: ...
    @property
    def sample_time(self) -> float: ...
    @property
    def noise(self) -> list[float]: ...
    @property
    def criterion(self) -> Literal["D", "A"]: ...
    @property
    def force_limit(self) -> float: ...
    @property
    def speed_limit(self) -> float: ...

class _Vehicle(Protocol):
    """``embcore.drive.scenario.VehicleParams`` (read by attribute)."""

    @property
    def mass(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def wheel_inertia(self) -> float: ...
    @property
    def drag_area(self) -> float: ...
    @property
    def air_density(self) -> float: ...
    @property
    def rolling_resistance(self) -> float: ...
    @property
    def peak_friction(self) -> float: ...
    @property
    def stiffness_factor(self) -> float: ...
    @property
    def shape_factor(self) -> float: ...

class _DriverGains(Protocol):
    """``embcore.drive.scenario.DriverGains`` (read by attribute)."""

    @property
    def speed_gain(self) -> float: ...
    @property
    def integral_gain(self) -> float: ...
    @property
    def preview(self) -> float: ...
    @property
    def max_drive_torque(self) -> float: ...
    @property
    def max_brake_torque(self) -> float: ...
    @property
    def hold_torque(self) -> float: ...
    @property
    def standstill_speed(self) -> float: ...

class _Corner(Protocol):
    """``embcore.judder.BrakeCorner`` (read by attribute)."""

    @property
    def kp(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def k_bar(self) -> float: ...
    @property
    def torque_reference(self) -> float: ...
    @property
    def mu_hat(self) -> float: ...

class _QuarterVehicle(Protocol):
    """``embcore.judder.QuarterVehicle`` (read by attribute)."""

    @property
    def mass(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def wheel_inertia(self) -> float: ...

class _ProductionSensing(Protocol):
    """``embcore.judder.ProductionSensing`` (read by attribute)."""

    @property
    def torque(self) -> Literal["sensor", "deceleration"]: ...
    @property
    def torque_noise_std(self) -> float: ...
    @property
    def accelerometer_noise_std(self) -> float: ...
    @property
    def accelerometer_bias(self) -> float: ...
    @property
    def accelerometer_bandwidth(self) -> float: ...
    @property
    def speed(self) -> Literal["ideal", "tone-wheel"]: ...
    @property
    def speed_noise_std(self) -> float: ...
    @property
    def teeth(self) -> int: ...
    @property
    def pitch_error(self) -> float: ...
    @property
    def speed_bias(self) -> float: ...
    @property
    def angle(self) -> Literal["encoder", "integrated"]: ...
    @property
    def seed(self) -> int: ...

class _BtvProfile(Protocol):
    """``embcore.judder.BtvProfile`` (read by attribute)."""

    @property
    def amplitudes(self) -> tuple[float, ...]: ...
    @property
    def phases(self) -> tuple[float, ...]: ...
    @property
    def offset(self) -> float: ...
    @property
    def reference_force(self) -> float: ...

class _WheelSpeed(Protocol):
    """``embcore.judder.WheelSpeed`` (read by attribute)."""

    @property
    def kind(self) -> Literal["constant", "ramp", "samples"]: ...
    @property
    def speed(self) -> float: ...
    @property
    def acceleration(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def speeds(self) -> _F64: ...
#: (first_move, levels, cost, iterations, evaluations, status, force_excess, speed_excess)
_NmpcTuple = tuple[float, list[float], float, int, int, str, float, float]

__all__ = [
    "AfcCompensator",
    "BrakeCorner",
    "ClosedLoopRun",
    "Controller",
    "DriveRun",
    "Dynamometer",
    "JudderRun",
    "LpvCompensator",
    "MpcTable",
    "Plant",
    "TableAxis",
    "TableLayout",
    "__git_hash__",
    "__version__",
    "brake_torque",
    "check_mpc_settings",
    "check_params",
    "check_stiffness",
    "clamp_force",
    "clamp_force_slope",
    "closed_loop_gains",
    "explicit_mpc_controller",
    "fit_switching_polynomial",
    "fmu_base_period",
    "fmu_config",
    "fmu_library",
    "fmu_platform",
    "fmu_units",
    "fmu_variables",
    "ident_design",
    "ident_ekf",
    "ident_ekf_cost",
    "ident_sensitivities",
    "ident_structure",
    "karnopp_friction",
    "motor_angle",
    "mpc_settings_defaults",
    "nmpc_controller",
    "nmpc_cost",
    "nmpc_solve",
    "nmpc_solve_batch",
    "ntoc_controller",
    "parameter_set",
    "pi_controller",
    "read_log",
    "recover_log",
    "simulate_open_loop",
    "simulate_vehicle_judder",
    "smooth_friction",
    "static_friction",
    "stiffness_curve",
    "stiffness_inverse",
    "switching_curve",
    "time_controller_steps",
    "time_optimal_arc",
    "toc_controller",
    "write_log",
]

__version__: str
#: The commit the extension was built from (``-dirty`` if tracked files differed), or ``unknown``.
__git_hash__: str

def parameter_set(name: Literal["nominal", "optimised"]) -> list[tuple[str, float]]: ...
def check_params(params: Any) -> None: ...
def clamp_force(params: Any, motor_angle: _F64) -> _F64: ...
def clamp_force_slope(params: Any, motor_angle: _F64) -> _F64: ...
def motor_angle(params: Any, clamp_force: _F64) -> _F64: ...
def stiffness_curve(stiffness: Any, motor_angle: _F64, order: Literal[0, 1, 2]) -> _F64: ...
def stiffness_inverse(stiffness: Any, clamp_force: _F64) -> _F64: ...
def check_stiffness(stiffness: Any) -> tuple[float, float]: ...
def static_friction(params: Any, motor_angle: _F64) -> _F64: ...
def smooth_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, eps: float | None = None
) -> _F64: ...
def karnopp_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, motor_torque: _F64
) -> _F64: ...
def brake_torque(
    clamp_force: _F64,
    disc_angle: _F64,
    amplitudes: _F64,
    phases: _F64,
    mu: float,
    disc_radius: float,
) -> _F64: ...
def simulate_open_loop(
    params: Any,
    torque: _F64,
    dt: float,
    *,
    model: _PlantModel = "full",
    x0: list[float] | None = None,
    friction: _Friction = "karnopp",
    method: _Method = "euler",
    substeps: int = 1,
    integrator: _Integrator = "auto",
    max_step: float | None = None,
) -> dict[str, _F64]: ...

def time_optimal_arc(
    params: Any,
    mode: Literal["max_torque", "min_torque", "singular"],
    start: list[float] | tuple[float, float, float, float],
    duration: float,
    *,
    eps: float,
    step: float,
    speed_limit: float,
    start_time: float = 0.0,
    stop_at_speed_limit: bool = False,
    record_every: int = 0,
) -> tuple[float, list[float], bool, dict[str, _F64] | None]: ...

@final
class Plant:
    def __new__(
        cls,
        params: Any,
        model: _PlantModel = "full",
        *,
        x0: list[float] | None = None,
        friction: _Friction = "karnopp",
        method: _Method = "euler",
        substeps: int = 1,
        integrator: _Integrator = "auto",
        max_step: float | None = None,
    ) -> Plant: ...
    def advance(self, torque_reference: float, dt: float) -> None: ...
    def sample(self, torque_reference: float = 0.0) -> dict[str, float]: ...
    def reset(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def is_stuck(self) -> bool: ...

@final
class Controller:
    def step(
        self,
        clamp_force: float,
        motor_angle: float,
        motor_speed: float,
        reference: float,
        reference_rate: float = 0.0,
        reference_acceleration: float = 0.0,
    ) -> float: ...
    def reset(self) -> None: ...
    def active_layer(self) -> tuple[float, float] | None: ...
    def last_solution(self) -> _NmpcTuple | None: ...

def ntoc_controller(
    params: Any,
    gains: _NtocGains,
    coefficients: list[float],
    *,
    law: Literal["simplified", "general"],
    friction_eps: float,
    contact_force: float,
    clearance: float,
    schedule: tuple[float, float, float, float, float] | None = None,
) -> Controller: ...
def pi_controller(
    force_gain: float, speed_kp: float, speed_ki: float, speed_limit: float, torque_limit: float, period: float
) -> Controller: ...
def toc_controller(params: Any, friction_eps: float, contact_force: float, clearance: float) -> Controller: ...
def switching_curve(params: Any, eps: float, final_angle: float, speed_extent: float) -> tuple[_F64, _F64]: ...
def fit_switching_polynomial(params: Any, eps: float, speed_extent: float) -> list[float]: ...
def mpc_settings_defaults() -> list[tuple[str, float]]: ...
def check_mpc_settings(settings: Any) -> None: ...
def nmpc_controller(params: Any, settings: Any, contact_force: float) -> Controller: ...
def nmpc_solve(
    params: Any,
    settings: Any,
    reference: float,
    motor_speed: float,
    previous_torque: float,
    *,
    clamp_force: float | None = None,
    motor_angle: float | None = None,
    warm_start: list[float] | None = None,
) -> _NmpcTuple: ...
def nmpc_cost(
    params: Any,
    settings: Any,
    reference: float,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    levels: list[float],
) -> float: ...
def nmpc_solve_batch(
    params: Any,
    settings: Any,
    reference: _F64,
    motor_speed: _F64,
    previous_torque: _F64,
    *,
    clamp_force: _F64 | None = None,
    motor_angle: _F64 | None = None,
    warm_start: _F64 | None = None,
    threads: int | None = None,
) -> dict[str, Any]: ...
@final
class ClosedLoopRun:
    def __new__(
        cls,
        params: Any,
        controller: Controller,
        reference: dict[str, object],
        sensors: _Sensors,
        *,
        model: _Model = "full",
        friction: _Friction = "karnopp",
        substeps: int = 1,
        integrator: _Integrator = "auto",
        x0: list[float] | None = None,
        control_period: float = 1e-3,
        reference_period: float = 1e-3,
        record_period: float = 1e-3,
        log_path: str | None = None,
        scenario: str = "",
        metadata: dict[str, str] | None = None,
        rows_per_block: int = 500,
        preview_every: int = 10,
        flush_period: float = 1.0,
        channels: list[str] | None = None,
    ) -> ClosedLoopRun: ...
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]: ...
    def finish(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def logged_rows(self) -> int: ...

@final
class DriveRun:
    def __new__(
        cls,
        params: Any,
        controller: Controller,
        disc: Dynamometer,
        cycle_dt: float,
        cycle_speeds: list[float],
        vehicle: _Vehicle,
        driver: _DriverGains,
        sensors: _Sensors,
        *,
        compensator: LpvCompensator | None = None,
        initial_speed: float = 0.0,
        mu_hat: float = 0.607,
        gate_min_torque: float = 10.0,
        gate_min_wheel_speed: float = ...,
        model: _Model = "full",
        friction: _Friction = "karnopp",
        substeps: int = 1,
        control_period: float = 1e-3,
        compensator_period: float = 1e-3,
        vehicle_period: float = 1e-3,
        driver_period: float = 1e-2,
        record_period: float = 2e-3,
        log_path: str | None = None,
        scenario: str = "",
        metadata: dict[str, str] | None = None,
        rows_per_block: int = 500,
        preview_every: int = 25,
        flush_period: float = 1.0,
        channels: list[str] | None = None,
    ) -> DriveRun: ...
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]: ...
    def finish(self) -> None: ...
    def energy(self) -> dict[str, float]: ...
    @property
    def time(self) -> float: ...
    @property
    def cycle_duration(self) -> float: ...
    @property
    def logged_rows(self) -> int: ...

def read_log(
    path: str, channels: list[str] | None = None, start: float | None = None, end: float | None = None
) -> tuple[dict[str, _F64], str | None, dict[str, str], str | None]: ...
def recover_log(src: str, dst: str) -> tuple[int, int, str | None]: ...
def write_log(path: str, columns: dict[str, NDArray[np.float64]], metadata: dict[str, str], scenario: str = "", drive: bool = False) -> int: ...
def time_controller_steps(controller: Controller, steps: int) -> float: ...
def ident_sensitivities(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    torque: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
) -> tuple[_F64, _F64, _F64]: ...
def ident_structure(params: Any) -> tuple[list[str], list[float]]: ...
def ident_design(
    problem: _DesignProblem,
    levels: _F64,
    *,
    substeps: int,
    gradient_step: float | None = None,
) -> tuple[float, float, float, float, float, _F64 | None]: ...
def ident_ekf(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    p0: list[list[float]],
    q: float,
    r: list[float],
    torque: _F64,
    measurements_scaled: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
    gradient: bool = True,
) -> tuple[_F64, _F64, _F64, _F64, _F64, float, _F64 | None]: ...
def ident_ekf_cost(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    p0: list[list[float]],
    q: float,
    r: list[float],
    torque: _F64,
    measurements_scaled: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
) -> float: ...

@final
class TableAxis:
    def __new__(cls, knots: list[float]) -> TableAxis: ...
    @staticmethod
    def uniform(lo: float, hi: float, points: int) -> TableAxis: ...
    @staticmethod
    def dense_near_zero(lo: float, hi: float, points: int, spacing_at_zero: float) -> TableAxis: ...
    @staticmethod
    def graded(lo: float, hi: float, points: int, spacing_at_lo: float) -> TableAxis: ...
    @property
    def knots(self) -> _F64: ...
    def spacing_range(self) -> tuple[float, float]: ...
    def __len__(self) -> int: ...

@final
class TableLayout:
    def __new__(cls, kind: Literal["thesis", "force_error", "error_at_force"], axes: list[TableAxis]) -> TableLayout: ...
    @staticmethod
    def thesis() -> TableLayout: ...
    @property
    def kind(self) -> str: ...
    @property
    def axis_names(self) -> list[str]: ...
    @property
    def axes(self) -> list[TableAxis]: ...
    @property
    def shape(self) -> tuple[int, int, int, int]: ...
    @property
    def points(self) -> int: ...
    def grid_points(self, start: int, count: int) -> _F64: ...
    def coordinates(self, queries: _F64) -> _F64: ...

@final
class MpcTable:
    @staticmethod
    def from_values(
        layout: TableLayout,
        values: _F64,
        storage: _Storage = "f64",
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        creator: str | None = None,
    ) -> MpcTable: ...
    @staticmethod
    def build_proportional(
        layout: TableLayout,
        force_gain: float,
        load_gain: float,
        speed_gain: float,
        max_step: float,
        torque_limit: float,
        chunk: int = 4096,
        threads: int = 0,
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> MpcTable: ...
    @staticmethod
    def build_nmpc(
        layout: TableLayout,
        params: Any,
        mpc_settings: Any,
        chunk: int = 256,
        threads: int = 0,
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> MpcTable: ...
    @staticmethod
    def build_callable(
        layout: TableLayout,
        law: Callable[[int, _F64], _F64],
        chunk: int = 4096,
        threads: int = 0,
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> MpcTable: ...
    @staticmethod
    def load(path: str, expected_hash: int | None = None) -> MpcTable: ...
    def save(self, path: str) -> None: ...
    def to_bytes(self) -> bytes: ...
    def lookup(self, queries: _F64, mode: _Lookup = "linear") -> _F64: ...
    def lookup_coordinates(self, coordinates: _F64, mode: _Lookup = "linear") -> _F64: ...
    def time_lookup(self, queries: _F64, mode: _Lookup = "linear", batched: bool = False, repeats: int = 10) -> float: ...
    def with_storage(self, storage: _Storage) -> MpcTable: ...
    def values(self) -> _F64: ...
    def export_c(self, directory: str, name: str, torque_limit: float = 3.0, mode: _Lookup = "linear") -> tuple[str, str]: ...
    @property
    def layout(self) -> TableLayout: ...
    @property
    def storage(self) -> str: ...
    @property
    def value_scale(self) -> float: ...
    @property
    def nbytes(self) -> int: ...
    @property
    def axes_nbytes(self) -> int: ...
    @property
    def parameter_hash(self) -> int: ...
    @property
    def created_unix_s(self) -> int: ...
    @property
    def creator(self) -> str: ...
    @property
    def settings(self) -> dict[str, float | str]: ...
    @property
    def format_version(self) -> int: ...

def explicit_mpc_controller(table: MpcTable, torque_limit: float = 3.0, mode: _Lookup = "linear") -> Controller: ...
def fmu_config(
    kind: Literal["plant", "closed-loop", "controller", "compensator"],
    params: Any,
    token: str,
    friction: str = "karnopp",
    substeps: int = 1,
    integrator: str = "auto",
    controller: Controller | None = None,
    control_period: float = 1e-3,
    sensors: _Sensors | None = None,
    compensator: LpvCompensator | AfcCompensator | None = None,
    input: Literal["torque", "voltage"] = "torque",
) -> bytes: ...
def fmu_variables(config: bytes) -> list[dict[str, Any]]: ...
def fmu_base_period(config: bytes) -> float: ...
def fmu_units() -> list[tuple[str, list[int]]]: ...
def fmu_library() -> bytes: ...
def fmu_platform() -> tuple[str, str | None, str]: ...
@final
class Dynamometer:
    def __new__(
        cls,
        params: Any,
        profile: _BtvProfile,
        wheel: _WheelSpeed,
        *,
        scaling: Literal["fixed", "stiffness", "proportional"],
        mu: float,
        disc_radius: float,
        initial_angle: float,
        torque_noise_std: float,
        wheel_speed_noise_std: float,
        seed: int,
    ) -> Dynamometer: ...
    def disc_state(self, time: _F64) -> tuple[_F64, _F64, _F64]: ...
    def torque_variation(self, disc_angle: _F64, clamp_force: _F64) -> _F64: ...

def closed_loop_gains(params: Any, ks: float, s_sat: float, omega_sat: float, xi0: float) -> tuple[float, float]: ...
def simulate_vehicle_judder(
    params: Any,
    corner: _Corner,
    vehicle: _QuarterVehicle,
    sensing: _ProductionSensing,
    profile: _BtvProfile,
    *,
    compensator: LpvCompensator | AfcCompensator | None,
    duration: float,
    grade_torque: float,
    initial_speed: float,
    mu: float,
    disc_radius: float,
    sample_time: float,
    compensate_from: float,
) -> dict[str, _F64]: ...
@final
class BrakeCorner:
    def __new__(
        cls, params: Any, torque_reference: float, mu_hat: float, disc_radius: float, kp: float, kd: float
    ) -> BrakeCorner: ...
    @property
    def kp(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def k_bar(self) -> float: ...
    @property
    def operating_angle(self) -> float: ...
    @property
    def torque_reference(self) -> float: ...
    @property
    def mu_hat(self) -> float: ...
    @property
    def disc_radius(self) -> float: ...
    def feed_forward(self, torque_reference: float) -> float: ...
    def pi(self, order: int, wheel_speed: float) -> _F64: ...
    def gamma(self, order: int, wheel_speed: float, wheel_acceleration: float) -> _F64: ...

@final
class LpvCompensator:
    def __new__(
        cls,
        corner: BrakeCorner,
        order: int,
        kx: list[float],
        observer_gain: list[float],
        method: Literal["euler", "tustin", "tustin-prewarped"],
        sample_time: float,
        acceleration_bandwidth: float,
        fcl_max: float,
    ) -> LpvCompensator: ...
    def step(self, measured_brake_torque: float, torque_reference: float, wheel_speed: float) -> float: ...
    def step_scheduled(self, brake_torque_error: float, wheel_speed: float, wheel_acceleration: float) -> float: ...
    def reset(self) -> None: ...
    def estimate(self) -> _F64: ...
    @property
    def acceleration_estimate(self) -> float: ...
    @property
    def saturated_steps(self) -> int: ...
    @property
    def order(self) -> int: ...
    @property
    def sample_time(self) -> float: ...
    @property
    def method(self) -> str: ...
    def continuous_matrices(self, wheel_speed: float, wheel_acceleration: float) -> tuple[_F64, _F64, _F64]: ...
    def discrete_matrices(self, wheel_speed: float, wheel_acceleration: float) -> tuple[_F64, _F64, _F64, float]: ...
    def time_steps(self, steps: int) -> float: ...

@final
class AfcCompensator:
    def __new__(
        cls, corner: BrakeCorner, order: int, gain: list[float], sample_time: float, acceleration_bandwidth: float, fcl_max: float
    ) -> AfcCompensator: ...
    def step(self, measured_brake_torque: float, torque_reference: float, disc_angle: float, wheel_speed: float) -> float: ...
    def step_scheduled(self, brake_torque_error: float, disc_angle: float, wheel_speed: float, wheel_acceleration: float) -> float: ...
    def reset(self) -> None: ...
    def set_active_order(self, active_order: int) -> None: ...
    def parameters(self) -> _F64: ...
    def estimate(self, disc_angle: float) -> _F64: ...
    @property
    def gain(self) -> list[float]: ...
    @property
    def order(self) -> int: ...
    @property
    def active_order(self) -> int: ...
    @property
    def sample_time(self) -> float: ...
    @property
    def acceleration_estimate(self) -> float: ...
    @property
    def saturated_steps(self) -> int: ...
    def time_steps(self, steps: int) -> float: ...

@final
class JudderRun:
    def __new__(
        cls,
        params: Any,
        dynamometer: Dynamometer,
        torque_reference: float,
        mu_hat: float,
        sensors: _Sensors,
        *,
        compensator: LpvCompensator | AfcCompensator | None = None,
        compensating: bool = True,
        model: Literal["linear", "full", "reduced"] = "linear",
        corner: _Corner | None = None,
        controller: Controller | None = None,
        friction: _Friction = "karnopp",
        substeps: int = 1,
        control_period: float = 1e-3,
        compensator_period: float = 1e-3,
        record_period: float = 1e-3,
    ) -> JudderRun: ...
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]: ...
    def finish(self) -> None: ...
    @property
    def logged_rows(self) -> int: ...
    def set_torque_reference(self, torque_reference: float) -> None: ...
    def set_compensating(self, on: bool) -> None: ...
    def set_compensator_order(self, active_order: int) -> None: ...
    @property
    def time(self) -> float: ...
