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

def parameter_set(name: Literal["nominal", "optimised"]) -> list[tuple[str, float]]:
    """A parameter set of the thesis by name — `"nominal"` (Table 3.1) or `"optimised"` (Table 4.3) —
    as (field, value) pairs in field order: the one place their values are written."""
def check_params(params: Any) -> None:
    """Validate a parameter object; raises ParameterError naming the field."""
def clamp_force(params: Any, motor_angle: _F64) -> _F64:
    """Clamp force Fcl(θ) [N] (3.8) of `params`' stiffness at motor angles [rad]; 0 before contact."""
def clamp_force_slope(params: Any, motor_angle: _F64) -> _F64:
    """Stiffness slope dFcl/dθ [N/rad] at motor angles [rad]; 0 before contact."""
def motor_angle(params: Any, clamp_force: _F64) -> _F64:
    """The motor angle θ(Fcl) [rad] that gives each clamp force [N] (inverse of (3.8))."""
def stiffness_curve(stiffness: Any, motor_angle: _F64, order: Literal[0, 1, 2]) -> _F64:
    """Fcl(θ) (order 0), its slope (1) or curvature (2) of an `embcore.Stiffness` alone."""
def stiffness_inverse(stiffness: Any, clamp_force: _F64) -> _F64:
    """The inverse θ(F) of an `embcore.Stiffness` alone, on its whole rising branch."""
def check_stiffness(stiffness: Any) -> tuple[float, float]:
    """Check an `embcore.Stiffness` on its own: its points or coefficients, and that it rises from
    contact; returns its peak (angle [rad], force [N]), ∞ when it rises for ever."""
def static_friction(params: Any, motor_angle: _F64) -> _F64:
    """Static friction torque Ts = Ts0 + mu_s·Fcl(θ) [N·m] (3.10) at motor angles [rad]."""
def smooth_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, eps: float | None = None
) -> _F64:
    """Smooth friction torque (3.12) [N·m] at motor angles [rad] and speeds [rad/s] (tanh slope `eps`, default the parameters')."""
def karnopp_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, motor_torque: _F64
) -> _F64:
    """Karnopp friction torque (3.9)–(3.10) [N·m]: the sliding torque when moving, the applied torque clipped to ±Ts at rest."""
def brake_torque(
    clamp_force: _F64,
    disc_angle: _F64,
    amplitudes: _F64,
    phases: _F64,
    mu: float,
    disc_radius: float,
) -> _F64:
    """Brake torque Tb = 2·μ·r·Fcl [N·m] with the Fourier torque variation (3.27)–(3.29) at disc angles [rad]."""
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
) -> dict[str, _F64]:
    """Run `torque` (held `dt` each) through a model; returns a dict of 1-D float64 columns."""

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
) -> tuple[float, list[float], bool, dict[str, _F64] | None]:
    """Integrate one arc of [θ, ω, p1, p2]; returns (end time, end state, stopped on the speed
    limit, sampled columns or None when `record_every` is 0)."""

@final
class Plant:
    """A plant model stepped from Python, for a user's own control loop."""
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
    def advance(self, torque_reference: float, dt: float) -> None:
        """Hold `torque_reference` [N·m] for `dt` [s]."""
    def sample(self, torque_reference: float = 0.0) -> dict[str, float]:
        """Outputs now: motor angle/speed, clamp force, motor torque, and (full model) current and
        the voltage the current loop applies for `torque_reference`."""
    def reset(self) -> None:
        """Back to the initial state and t = 0."""
    @property
    def time(self) -> float: ...
    @property
    def is_stuck(self) -> bool:
        """Whether the Karnopp friction holds the motor stuck (full model only; False otherwise)."""

@final
class Controller:
    """A clamp-force controller: `step(measurement, reference) -> Tm_ref`, `reset()`."""
    def step(
        self,
        clamp_force: float,
        motor_angle: float,
        motor_speed: float,
        reference: float,
        reference_rate: float = 0.0,
        reference_acceleration: float = 0.0,
    ) -> float:
        """One force-loop step: measured force [N], encoder angle [rad], measured speed [rad/s] and
        the force reference with its rate [N/s] and acceleration [N/s²]; returns Tm_ref [N·m]."""
    def reset(self) -> None:
        """Back to the initial state (integrators, filters, warm starts)."""
    def active_layer(self) -> tuple[float, float] | None:
        """Active NTOC boundary layer (s_sat [rad], 1/omega_sat [s/rad]); None for other laws."""
    def last_solution(self) -> _NmpcTuple | None:
        """The NMPC's last solution as `nmpc_solve`'s tuple; None for other laws or before a step."""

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
) -> Controller:
    """The near-time-optimal controller (5.26) general or (5.31) simplified, with an optional boundary layer scheduled on the step size, as a `Controller`."""
def pi_controller(
    force_gain: float, speed_kp: float, speed_ki: float, speed_limit: float, torque_limit: float, period: float
) -> Controller:
    """The baseline cascaded PI (force P loop, speed PI with clamping anti-wind-up, clipped torque), as a `Controller`."""
def toc_controller(params: Any, friction_eps: float, contact_force: float, clearance: float) -> Controller:
    """The time-optimal feedback law (5.18) on the exact switching curve, as a `Controller`."""
def switching_curve(params: Any, eps: float, final_angle: float, speed_extent: float) -> tuple[_F64, _F64]:
    """The exact switching curve through (final_angle, 0) as (omega, theta) arrays."""
def fit_switching_polynomial(params: Any, eps: float, speed_extent: float) -> list[float]:
    """5th-order fit φa(e2) = Σ c_k e2^k of the exact curve for x_f = (0, 0) over |e2| ≤ speed_extent."""
def mpc_settings_defaults() -> list[tuple[str, float]]:
    """The default MPC settings (the thesis' choice, `MpcSettings::default`) as (field, value) pairs
    in field order, counts as floats: the one place they are written."""
def check_mpc_settings(settings: Any) -> None:
    """Validate MPC settings; raises ParameterError naming the field."""
def nmpc_controller(params: Any, settings: Any, contact_force: float) -> Controller:
    """Online NMPC (Problem 5.3) solved at every sample, warm-started, as a `Controller`."""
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
) -> _NmpcTuple:
    """Solve Problem 5.3 once from (reference, θ or Fcl, ω, Tm(k−1))."""
def nmpc_cost(
    params: Any,
    settings: Any,
    reference: float,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    levels: list[float],
) -> float:
    """The cost (5.42) with the penalty at given torque levels (for cross-checks)."""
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
) -> dict[str, Any]:
    """Solve many independent problems with the GIL released, on `threads` threads (default: all
    cores). Returns columns: first_move, torque (n, hu), cost, iterations, evaluations, status
    (0 converged, 1 iteration limit, 2 stalled, 3 failed), force_excess, speed_excess, motor_angle,
    solve_time [s]."""
@final
class ClosedLoopRun:
    """A closed loop advanced chunk by chunk; each chunk's rows are returned and, with a log path,
    appended to the MCAP log as the run goes."""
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
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]:
        """Advance `duration` [s] (a whole number of base periods); returns this chunk's rows
        as float64 columns. With `final_row`, also the state at the end of the chunk (not
        logged)."""
    def finish(self) -> None:
        """Complete the log (remaining rows, summary); idempotent. The run can no longer log."""
    @property
    def time(self) -> float:
        """Simulated time so far [s]."""
    @property
    def logged_rows(self) -> int:
        """Rows handed to the log so far."""

@final
class DriveRun:
    """A drive cycle advanced chunk by chunk; with a log path, each chunk is appended to the MCAP log."""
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
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]:
        """Advance `duration` [s] (a whole number of base periods); returns this chunk's rows
        as float64 columns. With `final_row`, also the state at the end of the chunk (not
        logged)."""
    def finish(self) -> None:
        """Complete the log (remaining rows, summary); idempotent. The run can no longer log."""
    def energy(self) -> dict[str, float]:
        """The corner's energy ledger and kinetic energy [J]."""
    @property
    def time(self) -> float:
        """Simulated time so far [s]."""
    @property
    def cycle_duration(self) -> float:
        """The cycle table's length [s]."""
    @property
    def logged_rows(self) -> int:
        """Rows handed to the log so far."""

def read_log(
    path: str, channels: list[str] | None = None, start: float | None = None, end: float | None = None
) -> tuple[dict[str, _F64], str | None, dict[str, str], str | None]:
    """Read an embcore MCAP log: (columns, warning or None, metadata, scenario text or None)."""
def recover_log(src: str, dst: str) -> tuple[int, int, str | None]:
    """Rewrite the intact prefix of the log `src` as the complete new log `dst`:
    (rows, messages, why the source ended early or None)."""
def write_log(path: str, columns: dict[str, NDArray[np.float64]], metadata: dict[str, str], scenario: str = "", drive: bool = False) -> int:
    """Write `columns` (name → values, `time` among them, all of one length) as a complete embcore
    log of the closed-loop layout (or the drive-cycle one with `drive`), the channels not given
    left out of the blocks (NaN in the preview): returns the rows written. The file must not exist."""
def time_controller_steps(controller: Controller, steps: int) -> float:
    """Mean cost of one controller step [ns] over `steps` calls on a deterministic sweep of states
    (for benchmarks; the controller is copied, so the caller's state is untouched)."""
def ident_sensitivities(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    torque: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
) -> tuple[_F64, _F64, _F64]:
    """Outputs h̄ (n+1, 2), ∂h̄/∂p̄ (n+1, 2, np) and ∂h̄/∂x0 (n+1, 2, 2) of the identification model."""
def ident_structure(params: Any) -> tuple[list[str], list[float]]:
    """The names and values of the identified parameters of `params`' model structure."""
def ident_design(
    problem: _DesignProblem,
    levels: _F64,
    *,
    substeps: int,
    gradient_step: float | None = None,
) -> tuple[float, float, float, float, float, _F64 | None]:
    """The experiment-design criterion of the hold `levels` (Problem 4.1) on the model p̄·p_nom
    (the rest from `params`, eps included): (cost, value, log det M, peak force [N], peak |ω| [rad/s], ∂cost/∂levels or None).
    With `gradient_step`, the gradient by central differences of that relative step."""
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
) -> tuple[_F64, _F64, _F64, _F64, _F64, float, _F64 | None]:
    """One pass of the extended Kalman filter of the prediction-error method (4.13)–(4.18) on the
    identification model: predictions ŷ (n+1, 2), innovations (n+1, 2), S (n+1, 2, 2), filtered
    states (n+1, 2), filtered covariances (n+1, 2, 2), the cost V and, with `gradient`, ∂V/∂θ
    (np + 5) for θ = [p̄ (np), x0 (2), log q, log r1, log r2] (else None). Outputs in scaled units (4.9)."""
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
) -> float:
    """The PEM cost V alone (f64, nothing recorded): the fast path for line searches."""

@final
class TableAxis:
    """One table axis: strictly increasing knots."""
    def __new__(cls, knots: list[float]) -> TableAxis: ...
    @staticmethod
    def uniform(lo: float, hi: float, points: int) -> TableAxis:
        """`points` equally spaced knots from `lo` to `hi` (both exact)."""
    @staticmethod
    def dense_near_zero(lo: float, hi: float, points: int, spacing_at_zero: float) -> TableAxis:
        """An axis over [lo, hi] (lo < 0 < hi) through 0, with knot spacing `spacing_at_zero` next to 0
        growing smoothly outwards (sinh spacing): for force-error axes."""
    @staticmethod
    def graded(lo: float, hi: float, points: int, spacing_at_lo: float) -> TableAxis:
        """An axis over [lo, hi] with spacing `spacing_at_lo` at `lo` growing smoothly towards `hi`
        (e.g. a clamp-force axis dense at small forces)."""
    @property
    def knots(self) -> _F64: ...
    def spacing_range(self) -> tuple[float, float]:
        """(smallest, largest) knot spacing."""
    def __len__(self) -> int: ...

@final
class TableLayout:
    """Four axes and what the second one tabulates."""
    def __new__(cls, kind: Literal["thesis", "force_error", "error_at_force"], axes: list[TableAxis]) -> TableLayout: ...
    @staticmethod
    def thesis() -> TableLayout:
        """The thesis grid (Sec. 5.3): Fcl_r 0–30 kN (31), Fcl 0–33 kN (34), ω ±330 rad/s (23),
        Tm ±3 N·m (26): 630,292 points."""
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
    def grid_points(self, start: int, count: int) -> _F64:
        """Physical inputs (Fcl_r, Fcl, omega, Tm_prev) of grid points start .. start + count, (count, 4)."""
    def coordinates(self, queries: _F64) -> _F64:
        """Table coordinates of physical queries (m, 4)."""

@final
class MpcTable:
    """An explicit-MPC table (values ΔTm [N·m] over a layout, with metadata)."""
    @staticmethod
    def from_values(
        layout: TableLayout,
        values: _F64,
        storage: _Storage = "f64",
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        creator: str | None = None,
    ) -> MpcTable:
        """A table from row-major values (one per grid point, finite), stored as `storage`."""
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
    ) -> MpcTable:
        """Build from the analytic rate-limited PD law (`mpc::analytic`) in Rust, on `threads`
        threads (0: all cores), calling `progress(done, total)` as chunks complete (Ctrl-C
        stops the build with KeyboardInterrupt): for tests and build-throughput benchmarks."""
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
    ) -> MpcTable:
        """Build from the NMPC (`mpc::nmpc_law`): Problem 5.3 solved from cold at every grid point,
        on `threads` threads (0: all cores), with progress and Ctrl-C as `build_proportional`."""
    @staticmethod
    def build_callable(
        layout: TableLayout,
        law: Callable[[int, _F64], _F64],
        chunk: int = 4096,
        threads: int = 0,
        parameter_hash: int = 0,
        settings: dict[str, float | str] | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> MpcTable:
        """Build from a Python law `law(start, inputs) -> values` (see `call_python_law`) on `threads`
        threads (0: all cores), with progress and Ctrl-C as `build_proportional`; an exception
        the law raises stops the build and is raised (the first failing chunk's in grid order)."""
    @staticmethod
    def load(path: str, expected_hash: int | None = None) -> MpcTable:
        """Read a table file; with `expected_hash`, a different parameter hash is a TableMismatchError."""
    def save(self, path: str) -> None:
        """Write the table to `path` in the versioned, checksummed file format (`.embt`)."""
    def to_bytes(self) -> bytes:
        """The file's bytes."""
    def lookup(self, queries: _F64, mode: _Lookup = "linear") -> _F64:
        """ΔTm [N·m] at physical queries (m, 4) = (Fcl_r, Fcl, omega, Tm_prev); `mode` "linear" or "nearest"."""
    def lookup_coordinates(self, coordinates: _F64, mode: _Lookup = "linear") -> _F64:
        """ΔTm at table coordinates (m, 4) (the force error on axis 1 in the force-error layout)."""
    def time_lookup(self, queries: _F64, mode: _Lookup = "linear", batched: bool = False, repeats: int = 10) -> float:
        """Mean lookup cost [ns/query] over `repeats` passes through `queries` (m, 4): one call per
        query, or the batched path (for benchmarks)."""
    def with_storage(self, storage: _Storage) -> MpcTable:
        """The same table stored as `storage` ("f64", "f32", "i16")."""
    def values(self) -> _F64:
        """All values as float64 (row-major, flat)."""
    def export_c(self, directory: str, name: str, torque_limit: float = 3.0, mode: _Lookup = "linear") -> tuple[str, str]:
        """Write NAME.h and NAME.c into `directory`; returns their paths."""
    @property
    def layout(self) -> TableLayout: ...
    @property
    def storage(self) -> str: ...
    @property
    def value_scale(self) -> float:
        """Scale of i16 storage (value = q·scale), 1 for float storage."""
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

def explicit_mpc_controller(table: MpcTable, torque_limit: float = 3.0, mode: _Lookup = "linear") -> Controller:
    """The explicit MPC controller (5.43) on `table`: Tm = clip(Tm_prev + ΔTm, ±torque_limit)."""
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
) -> bytes:
    """The configuration of an FMU of `kind` ("plant", "closed-loop", "controller" or
    "compensator"), as bytes."""
def fmu_variables(config: bytes) -> list[dict[str, Any]]:
    """The variables of a configuration: one dict per variable, in value-reference order."""
def fmu_base_period(config: bytes) -> float:
    """The base period of a configuration: every communication step is a whole multiple of it [s]."""
def fmu_units() -> list[tuple[str, list[int]]]:
    """Every unit the variables may use, with its exponents of kg, m, s, A and rad."""
def fmu_library() -> bytes:
    """The FMUs' shared library, built for the platform of this extension."""
def fmu_platform() -> tuple[str, str | None, str]:
    """The library's platform folders (FMI 3.0's; FMI 2.0's or None where 2.0 names none) and its
    file extension."""
@final
class Dynamometer:
    """The disc on its dynamometer: kinematics, BTV (with its force scaling), sensor noise."""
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
    def disc_state(self, time: _F64) -> tuple[_F64, _F64, _F64]:
        """(angle [rad], speed [rad/s], acceleration [rad/s²]) of the disc at each time [s]."""
    def torque_variation(self, disc_angle: _F64, clamp_force: _F64) -> _F64:
        """Tbtv at each (disc angle [rad], clamp force [N]) with the scaling applied [N·m]."""

def closed_loop_gains(params: Any, ks: float, s_sat: float, omega_sat: float, xi0: float) -> tuple[float, float]:
    """(kp [s⁻²], kd [s⁻¹]) of the closed-loop model (6.1) from NTOC gains by (5.37)."""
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
) -> dict[str, _F64]:
    """Simulate `duration` [s] of the braked quarter vehicle; the columns as float64 arrays."""
@final
class BrakeCorner:
    """The brake-corner model (6.10)–(6.15) at one operating point, with Π (6.29) and Γ (6.32)."""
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
    def feed_forward(self, torque_reference: float) -> float:
        """Fcl_ff(Tb_r) (6.17) [N]."""
    def pi(self, order: int, wheel_speed: float) -> _F64:
        """Π(ω_d) (6.29), shape (2, 2n + 1)."""
    def gamma(self, order: int, wheel_speed: float, wheel_acceleration: float) -> _F64:
        """Γ(ω_d, α_d) (6.32), shape (1, 2n + 1)."""

@final
class LpvCompensator:
    """The LPV compensator (6.33) with run-time discretisation; usable standalone."""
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
    def step(self, measured_brake_torque: float, torque_reference: float, wheel_speed: float) -> float:
        """Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m] and wheel speed [rad/s]."""
    def step_scheduled(self, brake_torque_error: float, wheel_speed: float, wheel_acceleration: float) -> float:
        """ū [N] from e_b [N·m] for a known (ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits)."""
    def reset(self) -> None:
        """Back to the initial state (observer and estimator at zero)."""
    def estimate(self) -> _F64:
        """[x̂, ŵ] at the last step."""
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
    def continuous_matrices(self, wheel_speed: float, wheel_acceleration: float) -> tuple[_F64, _F64, _F64]:
        """(Ac, Bc, Cc) of (6.33) at (ω_d, α_d): shapes (D, D), (D, 1), (1, D)."""
    def discrete_matrices(self, wheel_speed: float, wheel_acceleration: float) -> tuple[_F64, _F64, _F64, float]:
        """(Ad, Bd, Cd, Dd) of (6.40)/(6.41) at (ω_d, α_d)."""
    def time_steps(self, steps: int) -> float:
        """Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched)."""

@final
class AfcCompensator:
    """The adaptive feed-forward compensator (7.2), forward Euler; usable standalone."""
    def __new__(
        cls, corner: BrakeCorner, order: int, gain: list[float], sample_time: float, acceleration_bandwidth: float, fcl_max: float
    ) -> AfcCompensator: ...
    def step(self, measured_brake_torque: float, torque_reference: float, disc_angle: float, wheel_speed: float) -> float:
        """Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m], disc angle [rad] and wheel speed [rad/s]."""
    def step_scheduled(self, brake_torque_error: float, disc_angle: float, wheel_speed: float, wheel_acceleration: float) -> float:
        """ū [N] from e_b [N·m] for a known (θd [rad], ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits)."""
    def reset(self) -> None:
        """Back to the initial state (estimates and estimator at zero)."""
    def set_active_order(self, active_order: int) -> None:
        """Compensate only the first `active_order` harmonics from now on (1..order); the others' estimates are kept."""
    def parameters(self) -> _F64:
        """γ̂ (2n + 1)."""
    def estimate(self, disc_angle: float) -> _F64:
        """ŵ = Φ(θd)·γ̂ at `disc_angle` [rad]."""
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
    def time_steps(self, steps: int) -> float:
        """Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched)."""

@final
class JudderRun:
    """The judder rig advanced chunk by chunk."""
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
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]:
        """Advance `duration` [s] (a whole number of base periods); returns this chunk's rows
        as float64 columns. With `final_row`, also the state at the end of the chunk (not
        logged)."""
    def finish(self) -> None:
        """Complete the log (remaining rows, summary); idempotent. The run can no longer log."""
    @property
    def logged_rows(self) -> int:
        """Rows handed to the log so far."""
    def set_torque_reference(self, torque_reference: float) -> None:
        """Change Tb_r [N·m] from the next compensator sample on."""
    def set_compensating(self, on: bool) -> None:
        """Switch the compensator on (from a reset state) or off."""
    def set_compensator_order(self, active_order: int) -> None:
        """Run the first `active_order` harmonics of the rig's AFC (harmonics switched on start from zero)."""
    @property
    def time(self) -> float:
        """Simulated time so far [s]."""
