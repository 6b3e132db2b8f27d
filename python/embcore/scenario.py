"""Scenarios: one description of a run, as TOML files or as dataclasses.

A scenario names the plant (preset and overrides), model, controller and gains, loop rates,
reference profile, disc/BTV and wheel-speed profiles (validated now, used by the judder
issues), sensors, seed, duration and logging. Everything is checked before a run starts;
errors name the key path (e.g. ``controller.gains.s_sat``) and the allowed range.

Example (``scenarios/ntoc-step.toml``)::

    name = "ntoc-step"
    duration = 0.5

    [controller]
    kind = "ntoc"
    law = "simplified"

    [reference]
    kind = "step"
    target = 20000.0
"""

from __future__ import annotations

import math
import re
import sys

from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from embcore.errors import InputError, ParameterError
from embcore.friction import Friction
from embcore.params import Params
from embcore.plant import Integrator
from embcore.stiffness import Stiffness

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib
if TYPE_CHECKING:
    from typing_extensions import Self

__all__ = [
    "ControllerSpec",
    "DiscSpec",
    "FrictionSpec",
    "LogSpec",
    "PlantSpec",
    "RatesSpec",
    "ReferenceSpec",
    "Scenario",
    "ScenarioError",
    "SensorSpec",
    "StiffnessSpec",
    "WheelSpec",
    "load_params",
    "load_scenario",
]


class ScenarioError(InputError):
    """A scenario key is unknown, of the wrong type, or out of range (the message names it)."""


def allowed_range(lo: float | None = None, hi: float | None = None, unit: str = "", *, open_lo: bool = False) -> dict[str, Any]:
    """Field metadata: the key must lie in [lo, hi] (``open_lo``: above lo) in ``unit``; None is unbounded."""
    return {"range": (lo, hi, unit, open_lo)}


@dataclass(frozen=True)
class StiffnessSpec:
    """``[plant.stiffness]``: the clamp-force curve (see :class:`~embcore.Stiffness`).

    kinds and their keys: ``cubic`` (the preset's k1, k2, or ``coefficients = [k1, k2]``),
    ``polynomial`` (``coefficients = [c_1, …, c_d]`` of θ¹..θ^d), ``table`` (``file``, a CSV with
    the columns ``motor_angle`` [rad] and ``clamp_force`` [N], relative to the scenario file; or the
    points inline as ``motor_angle`` and ``clamp_force`` arrays).
    """

    kind: Literal["cubic", "polynomial", "table"] = "cubic"
    coefficients: list[float] = field(default_factory=list)
    file: str = ""
    motor_angle: list[float] = field(default_factory=list)
    clamp_force: list[float] = field(default_factory=list)

    def curve(self) -> Stiffness | None:
        """The curve this spec names; None for the preset's cubic."""
        try:
            if self.kind == "polynomial":
                return Stiffness.polynomial(self.coefficients)
            if self.kind == "table":
                if self.file:
                    return Stiffness.from_csv(self.file)
                return Stiffness.table(self.motor_angle, self.clamp_force)
            return Stiffness.cubic(*self.coefficients) if self.coefficients else None
        except ParameterError as error:
            raise ScenarioError(f"scenario key `plant.stiffness`: {error}") from None


@dataclass(frozen=True)
class FrictionSpec:
    """``[plant.friction]``: the friction model (see :class:`~embcore.Friction`).

    ``kind = "karnopp"`` (the default) or ``"smooth"``: the thesis' friction (3.9)–(3.12) simulated
    as Karnopp stick–slip or smooth tanh (``friction = "smooth"`` is short for the table);
    ``"lugre"`` with ``sigma0`` [N·m/rad] and ``sigma1`` [N·m·s/rad] and, optionally, ``sigma2``
    (= Tv), ``TC``, ``Ts0``, ``mu_s``, ``omega_s`` in place of the preset's.
    """

    kind: Literal["karnopp", "smooth", "lugre"] = "karnopp"
    sigma0: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m/rad", open_lo=True))
    sigma1: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m·s/rad"))
    sigma2: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m·s/rad"))
    TC: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m", open_lo=True))
    Ts0: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m", open_lo=True))
    mu_s: float | None = field(default=None, metadata=allowed_range(0.0, None, "N·m/N"))
    omega_s: float | None = field(default=None, metadata=allowed_range(0.0, None, "rad/s", open_lo=True))

    @property
    def simulated(self) -> Literal["karnopp", "smooth"]:
        """How the plant simulates the thesis' friction (a LuGre plant does not use it)."""
        return "smooth" if self.kind == "smooth" else "karnopp"

    def model(self) -> Friction | None:
        """The friction this spec names; None for the preset's (the thesis')."""
        if self.kind != "lugre":
            return None
        values = {k: getattr(self, k) for k in ("sigma2", "TC", "Ts0", "mu_s", "omega_s")}
        return Friction.lugre(self.sigma0, self.sigma1, **values)  # type: ignore[arg-type]


@dataclass(frozen=True)
class PlantSpec:
    """``[plant]``: parameter preset, overrides of single parameters, model and friction, the
    stiffness curve, and the clamp force the run starts at, at rest (0: at the contact point)."""

    preset: Literal["optimised", "nominal"] = "optimised"
    model: Literal["full", "reduced"] = "full"
    friction: FrictionSpec = field(default_factory=FrictionSpec)
    integrator: Integrator = "auto"
    initial_force: float = field(default=0.0, metadata=allowed_range(0.0, 30e3, "N"))
    overrides: dict[str, float] = field(default_factory=dict)
    stiffness: StiffnessSpec = field(default_factory=StiffnessSpec)

    def params(self) -> Params:
        """The plant's parameters: the preset with the overrides, stiffness and friction applied (validated)."""
        base = Params.optimised() if self.preset == "optimised" else Params.nominal()
        try:
            params = base.replace(**self.overrides)
        except (ParameterError, TypeError) as error:
            raise ScenarioError(f"scenario key `plant.overrides`: {error}") from None
        curve = self.stiffness.curve()
        if curve is not None:
            try:
                params = params.replace(stiffness=curve)
            except ParameterError as error:
                raise ScenarioError(f"scenario key `plant.stiffness`: {error}") from None
        model = self.friction.model()
        if model is not None:
            try:
                params = params.replace(friction=model)
            except ParameterError as error:
                raise ScenarioError(f"scenario key `plant.friction`: {error}") from None
        return params


@dataclass(frozen=True)
class GainsSpec:
    """``[controller.gains]``: NTOC gains (Sec. 5.2.4) or the PI force gain."""

    ks: float = field(default=2.0, metadata=allowed_range(0.0, None, "-", open_lo=True))
    s_sat: float = field(default=4.0, metadata=allowed_range(0.0, None, "rad", open_lo=True))
    omega_sat: float = field(default=50.0, metadata=allowed_range(0.0, None, "rad/s", open_lo=True))
    kc: float = field(default=100.0, metadata=allowed_range(0.0, None, "1/s", open_lo=True))
    velocity_band: float = field(default=20.0, metadata=allowed_range(0.0, 300.0, "rad/s", open_lo=True))
    force_gain: float | None = field(default=None, metadata=allowed_range(0.0, 1.0, "rad/s per N", open_lo=True))


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: which controller and its settings."""

    kind: Literal["ntoc", "pi", "toc"] = "ntoc"
    law: Literal["simplified", "general"] = "simplified"
    boundary_layer: Literal["fixed", "scheduled"] = "fixed"
    friction_eps: float | None = field(default=None, metadata=allowed_range(0.0, 1e4, "s/rad"))
    gains: GainsSpec = field(default_factory=GainsSpec)


@dataclass(frozen=True)
class RatesSpec:
    """``[rates]``: loop rates [Hz]; periods must be whole multiples of the 200 µs current loop."""

    control: float = field(default=1000.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    reference: float | None = field(default=None, metadata=allowed_range(1.0, 5000.0, "Hz"))


@dataclass(frozen=True)
class ReferenceSpec:
    """``[reference]``: the clamp-force reference [N, s, Hz].

    kinds and their keys: ``step`` (target, initial, at), ``ramp`` (target, slope, initial, at),
    ``triangle`` (low, high, frequency), ``sine`` (mean, amplitude, frequency, phase),
    ``piecewise`` (times, values), ``file`` (path to CSV or parquet, column, dt).
    """

    kind: Literal["step", "ramp", "triangle", "sine", "piecewise", "file"] = "step"
    target: float = field(default=20e3, metadata=allowed_range(0.0, 30e3, "N"))
    initial: float = field(default=0.0, metadata=allowed_range(0.0, 30e3, "N"))
    at: float = field(default=0.0, metadata=allowed_range(0.0, None, "s"))
    slope: float = field(default=1e5, metadata=allowed_range(0.0, None, "N/s", open_lo=True))
    low: float = field(default=0.0, metadata=allowed_range(0.0, 30e3, "N"))
    high: float = field(default=20e3, metadata=allowed_range(0.0, 30e3, "N"))
    mean: float = field(default=10e3, metadata=allowed_range(0.0, 30e3, "N"))
    amplitude: float = field(default=5e3, metadata=allowed_range(0.0, 15e3, "N"))
    frequency: float = field(default=1.0, metadata=allowed_range(0.0, 1000.0, "Hz", open_lo=True))
    phase: float = 0.0
    times: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    path: str = ""
    column: str = ""
    dt: float = field(default=1e-3, metadata=allowed_range(0.0, None, "s", open_lo=True))


@dataclass(frozen=True)
class SensorSpec:
    """``[sensors]``: load cell and speed measurement."""

    force_noise_std: float = field(default=0.0, metadata=allowed_range(0.0, 1e4, "N"))
    force_quantum: float = field(default=0.0, metadata=allowed_range(0.0, 1e3, "N"))
    counts_per_revolution: float | None = field(default=None, metadata=allowed_range(1.0, 2.0**32, "counts"))
    speed_noise_std: float = field(default=0.0, metadata=allowed_range(0.0, 100.0, "rad/s"))


@dataclass(frozen=True)
class DiscSpec:
    """``[disc]``: brake torque variation as a Fourier series in disc angle (3.27)–(3.29)."""

    kind: Literal["none", "fourier"] = "none"
    amplitudes: list[float] = field(default_factory=list)
    phases: list[float] = field(default_factory=list)
    mu: float = field(default=0.607, metadata=allowed_range(0.0, 2.0, "-", open_lo=True))
    radius: float = field(default=0.127, metadata=allowed_range(0.0, 1.0, "m", open_lo=True))


@dataclass(frozen=True)
class WheelSpec:
    """``[wheel]``: wheel (disc) speed profile: constant, or a ramp from ``speed``."""

    kind: Literal["none", "constant", "ramp"] = "none"
    speed: float = field(default=0.0, metadata=allowed_range(0.0, 500.0, "rad/s"))
    acceleration: float = field(default=0.0, metadata=allowed_range(-1000.0, 1000.0, "rad/s²"))


CHANNELS = (
    "clamp_force_reference", "clamp_force", "measured_clamp_force", "motor_angle", "motor_speed",
    "measured_motor_speed", "torque_reference", "motor_torque", "current", "voltage",
)  # fmt: skip


@dataclass(frozen=True)
class LogSpec:
    """``[log]``: logged rate [Hz] (a multiple of the current-loop period), preview rate, and
    the channels of the full-rate blocks (all by default; ``time`` always)."""

    rate: float = field(default=1000.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    preview_rate: float = field(default=50.0, metadata=allowed_range(1.0, 5000.0, "Hz"))
    channels: list[str] = field(default_factory=lambda: list(CHANNELS))


class TomlScenario:
    """Reading and writing a scenario dataclass as TOML; ``source`` keeps the text it was read from."""

    source: str

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "") -> Self:
        """Build and validate from a parsed TOML table (errors name the key path)."""
        built = _build(cls, data, "")
        if source:
            object.__setattr__(built, "source", source)
        return built

    @classmethod
    def from_toml(cls, text: str) -> Self:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise ScenarioError(f"scenario is not valid TOML: {error}") from None
        return cls.from_dict(data, source=text)

    def to_toml(self) -> str:
        """The scenario as TOML (the log attachment when not loaded from a file)."""
        return self.source or _to_toml(self)


@dataclass(frozen=True)
class Scenario(TomlScenario):
    """A whole run. ``Scenario.from_dict(tomllib.load(...))`` validates; so does the constructor."""

    name: str = "scenario"
    duration: float = field(default=1.0, metadata=allowed_range(0.0, 1e6, "s", open_lo=True))
    seed: int = field(default=0, metadata=allowed_range(0, 2**63 - 1, ""))
    plant: PlantSpec = field(default_factory=PlantSpec)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    rates: RatesSpec = field(default_factory=RatesSpec)
    reference: ReferenceSpec = field(default_factory=ReferenceSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    disc: DiscSpec = field(default_factory=DiscSpec)
    wheel: WheelSpec = field(default_factory=WheelSpec)
    log: LogSpec = field(default_factory=LogSpec)
    source: str = field(default="", repr=False, compare=False, metadata={"internal": True})

    def __post_init__(self) -> None:
        check_name(self.name)
        check_dataclass(self, "")
        _check_cross(self)


#: A scenario name is the stem of its log files (``logs/<name>-<stamp>.mcap``).
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def check_name(name: object) -> None:
    """Reject a scenario ``name`` that is not a safe file-name stem (no folders, never empty)."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ScenarioError(
            f"scenario key `name` = {name!r}; allowed: 1 to 64 letters, digits, '.', '_' or '-', "
            "starting with a letter or digit (it names the log file)"
        )


T = TypeVar("T")


def _build(cls: type[T], data: Any, path: str) -> T:
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario key `{path or '<root>'}` must be a table, got {type(data).__name__}")
    hints = get_type_hints(cls)
    names = {f.name: f for f in fields(cls) if not f.metadata.get("internal")}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(names))
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ScenarioError(f"scenario key `{key}` is unknown; allowed keys here: {', '.join(sorted(names))}")
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        key = f"{path}.{name}" if path else name
        hint = hints[name]
        if hint is FrictionSpec and isinstance(value, str):
            kwargs[name] = FrictionSpec(kind=_coerce(get_type_hints(FrictionSpec)["kind"], value, f"{key}.kind"))
        elif is_dataclass(hint):
            kwargs[name] = _build(hint, value, key)  # type: ignore[arg-type]
        else:
            kwargs[name] = _coerce(hint, value, key)
    return cls(**kwargs)


def _coerce(hint: Any, value: Any, key: str) -> Any:
    origin, args = get_origin(hint), get_args(hint)
    if origin is Literal:
        if value not in args:
            raise ScenarioError(f"scenario key `{key}` = {value!r}; allowed: {', '.join(map(repr, args))}")
        return value
    if args and type(None) in args:  # X | None
        inner = next(a for a in args if a is not type(None))
        return _coerce(inner, value, key)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"scenario key `{key}` must be a number, got {type(value).__name__} {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"scenario key `{key}` must be an integer, got {type(value).__name__} {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(f"scenario key `{key}` must be a string, got {type(value).__name__}")
        return value
    if origin is list:
        if not isinstance(value, list):
            raise ScenarioError(f"scenario key `{key}` must be an array, got {type(value).__name__}")
        return [_coerce(args[0], v, f"{key}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ScenarioError(f"scenario key `{key}` must be a table, got {type(value).__name__}")
        return {k: _coerce(args[1], v, f"{key}.{k}") for k, v in value.items()}
    raise ScenarioError(f"scenario key `{key}` has an unsupported type")  # pragma: no cover


def check_dataclass(obj: Any, path: str) -> None:
    """Every number of a spec dataclass (nested ones under ``path``) finite and within its
    :func:`allowed_range`."""
    for f in fields(obj):
        key = f"{path}.{f.name}" if path else f.name
        value = getattr(obj, f.name)
        if is_dataclass(value):
            check_dataclass(value, key)
            continue
        values = value if isinstance(value, list) else list(value.values()) if isinstance(value, dict) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                raise ScenarioError(f"scenario key `{key}` = {v}; allowed: a finite number")
        spec = f.metadata.get("range")
        if spec is None or value is None:
            continue
        lo, hi, unit, open_lo = spec
        ok = (lo is None or (value > lo if open_lo else value >= lo)) and (hi is None or value <= hi)
        if not ok:
            low = "" if lo is None else f"{'>' if open_lo else '≥'} {lo:g}"
            high = "" if hi is None else f"≤ {hi:g}"
            allowed = " and ".join(p for p in (low, high) if p)
            raise ScenarioError(f"scenario key `{key}` = {value!r}; allowed {allowed} {unit}".rstrip())


def check_rate(key: str, rate: float) -> None:
    """A loop rate [Hz] whose period is a whole number of 200 µs current-loop periods."""
    periods = 1.0 / (rate * 2e-4)
    if abs(periods - round(periods)) > 1e-9 * periods:
        raise ScenarioError(f"scenario key `{key}` = {rate:g} Hz; allowed rates whose period is a whole number of 200 µs current-loop periods (5000, 2500, 1000, 500, 250, 125, … Hz)")


def check_log(channels: list[str], allowed: tuple[str, ...], rate: float, preview_rate: float) -> None:
    """``[log]``: ``channels`` among ``allowed`` (or ``time``), preview no faster than the log."""
    unknown = [c for c in channels if c not in allowed and c != "time"]
    if unknown:
        raise ScenarioError(f"scenario key `log.channels` holds {unknown[0]!r}; allowed: {', '.join(allowed)}")
    if preview_rate > rate:
        raise ScenarioError(f"scenario key `log.preview_rate` = {preview_rate:g}; allowed ≤ log.rate = {rate:g} Hz")


def _check_cross(s: Scenario) -> None:
    check_rate("rates.control", s.rates.control)
    if s.rates.reference is not None:
        check_rate("rates.reference", s.rates.reference)
    check_rate("log.rate", s.log.rate)
    check_log(s.log.channels, CHANNELS, s.log.rate, s.log.preview_rate)
    r = s.reference
    if r.kind in ("step", "ramp") and r.at >= s.duration:
        raise ScenarioError(f"scenario key `reference.at` = {r.at:g}; allowed < duration = {s.duration:g} s (the step must happen in the run)")
    if r.kind == "sine" and (r.mean - r.amplitude < 0 or r.mean + r.amplitude > 30e3):
        raise ScenarioError("scenario key `reference.amplitude`: mean ± amplitude must stay within [0, 30000] N")
    if r.kind == "triangle" and r.high < r.low:
        raise ScenarioError(f"scenario key `reference.high` = {r.high:g}; allowed ≥ reference.low = {r.low:g} N")
    if r.kind == "piecewise":
        if len(r.times) < 1 or len(r.times) != len(r.values):
            raise ScenarioError("scenario key `reference.values`: needs as many values as `reference.times` (≥ 1)")
        if any(b <= a for a, b in zip(r.times, r.times[1:])):
            raise ScenarioError("scenario key `reference.times`: must be strictly increasing")
        bad = [v for v in r.values if not 0.0 <= v <= 30e3]
        if bad:
            raise ScenarioError(f"scenario key `reference.values` holds {bad[0]:g}; allowed [0, 30000] N")
    _check_stiffness(s.plant.stiffness)
    f = s.plant.friction
    given = [k for k in ("sigma0", "sigma1", "sigma2", "TC", "Ts0", "mu_s", "omega_s") if getattr(f, k) is not None]
    if f.kind != "lugre" and given:
        raise ScenarioError(f"scenario key `plant.friction.{given[0]}`: only for kind = \"lugre\" (the thesis' friction takes its values from plant.overrides)")
    if f.kind == "lugre" and (f.sigma0 is None or f.sigma1 is None):
        raise ScenarioError("scenario key `plant.friction.sigma0`: kind = \"lugre\" needs sigma0 and sigma1")
    if r.kind == "file" and (not r.path or not r.column):
        raise ScenarioError("scenario key `reference.path`: a file reference needs `path` (CSV or parquet) and `column`")
    d = s.disc
    if d.kind == "fourier" and (not d.amplitudes or len(d.amplitudes) != len(d.phases)):
        raise ScenarioError("scenario key `disc.phases`: needs one phase per amplitude (≥ 1 harmonic)")
    if s.controller.kind == "pi" and s.controller.gains.force_gain is None:
        return  # the tuning rule picks it
    if s.controller.kind != "pi" and s.controller.gains.force_gain is not None:
        raise ScenarioError("scenario key `controller.gains.force_gain`: only for kind = \"pi\"")


def _check_stiffness(k: StiffnessSpec) -> None:
    """The keys each ``plant.stiffness`` kind needs, and no others (the curve itself is checked
    when the run builds its parameters, after a table file's path is resolved)."""
    needs = {"cubic": (), "polynomial": ("coefficients",), "table": ()}[k.kind]
    allowed = {"cubic": ("coefficients",), "polynomial": ("coefficients",), "table": ("file", "motor_angle", "clamp_force")}[k.kind]
    for key in needs:
        if not getattr(k, key):
            raise ScenarioError(f"scenario key `plant.stiffness.{key}`: kind = {k.kind!r} needs it")
    for key in ("coefficients", "file", "motor_angle", "clamp_force"):
        if getattr(k, key) and key not in allowed:
            raise ScenarioError(f"scenario key `plant.stiffness.{key}`: not used by kind = {k.kind!r} (allowed: {', '.join(allowed) or 'none'})")
    if k.kind == "cubic" and k.coefficients and len(k.coefficients) != 2:
        raise ScenarioError("scenario key `plant.stiffness.coefficients`: the cubic takes [k1, k2]")
    if k.kind == "table" and bool(k.file) == bool(k.motor_angle or k.clamp_force):
        raise ScenarioError("scenario key `plant.stiffness.file`: a table needs either `file` or the `motor_angle` and `clamp_force` arrays")


def _to_toml(obj: Any, prefix: str = "") -> str:
    scalars, tables = [], []
    for f in fields(obj):
        if f.metadata.get("internal"):
            continue
        value = getattr(obj, f.name)
        if is_dataclass(value):
            tables.append(f"\n[{prefix}{f.name}]\n" + _to_toml(value, f"{prefix}{f.name}."))
        elif isinstance(value, dict):
            body = "".join(f"{k} = {v!r}\n" for k, v in value.items())
            tables.append(f"\n[{prefix}{f.name}]\n{body}")
        elif value is not None:
            scalars.append(f"{f.name} = {_toml_value(value)}\n")
    return "".join(scalars) + "".join(tables)


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def read_scenario_file(path: Path) -> str:
    """The text of a scenario file, or a :class:`ScenarioError` saying why it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(f"scenario file `{path}` cannot be read: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise ScenarioError(
            f"scenario file `{path}` is not UTF-8 text (TOML must be): byte {error.object[error.start]:#04x} at offset {error.start}"
        ) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    p = Path(path)
    scenario = Scenario.from_toml(read_scenario_file(p))
    if scenario.reference.kind == "file" and not Path(scenario.reference.path).is_absolute():
        object.__setattr__(scenario.reference, "path", str(p.parent / scenario.reference.path))
    stiffness = scenario.plant.stiffness
    if stiffness.file and not Path(stiffness.file).is_absolute():
        object.__setattr__(stiffness, "file", str(p.parent / stiffness.file))
    return scenario


def load_params(spec: str | Path) -> Params:
    """A parameter set from a preset name (``nominal``: Table 3.1, ``optimised``: Table 4.3) or
    a TOML file holding a scenario's ``[plant]`` table (preset, overrides, stiffness, friction)."""
    if str(spec) in ("nominal", "optimised"):
        return Params.nominal() if str(spec) == "nominal" else Params.optimised()
    path = Path(spec)
    if not path.exists():
        raise ScenarioError(f"parameter file `{path}` does not exist; or give a preset: nominal, optimised")
    try:
        data = tomllib.loads(read_scenario_file(path))
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"parameter file `{path}`: not valid TOML ({error})") from None
    unknown = set(data) - {"plant"}
    if unknown:
        raise ScenarioError(f"parameter file `{path}`: unknown key {sorted(unknown)[0]}; allowed: plant")
    plant = _build(PlantSpec, data.get("plant", {}), "plant")
    if plant.stiffness.file and not Path(plant.stiffness.file).is_absolute():  # beside the file, as in load_scenario
        object.__setattr__(plant.stiffness, "file", str(path.parent / plant.stiffness.file))
    return plant.params()
