"""EMB parameter sets: Table 3.1 ("nominal") and Table 4.3 ("optimised").

Field names are the thesis' symbols (docs/modelling/parameters.md#emb-parameter-sets); units are SI. Validation happens in one
place, the Rust core, whenever a :class:`Params` is created or replaced.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from embcore import _core
from embcore._arrays import restore, vectorised
from embcore.errors import ParameterError
from embcore.friction import SHARED, Friction
from embcore.stiffness import Stiffness

__all__ = ["Params", "clamp_force", "motor_angle"]

# The thesis' parameter sets, written once in the Rust core. ``i_max`` is left out: None (the
# default) means Tm_max/Kt, which is what the tables give.
_TABLE_3_1: dict[str, Any] = {name: value for name, value in _core.parameter_set("nominal") if name != "i_max"}
_TABLE_4_3: dict[str, Any] = {name: value for name, value in _core.parameter_set("optimised") if name != "i_max"}


@dataclass(frozen=True)
class Params:
    """Physical, friction, current-loop and limit parameters of the EMB.

    Use :meth:`nominal` (Table 3.1, the identification start point) or :meth:`optimised`
    (Table 4.3, the simulation truth of Ch. 5–7) and :meth:`replace` to change fields.

    Attributes
    ----------
    J : float
        Lumped moment of inertia [kg·m²].
    Kt : float
        Motor torque constant [N·m/A].
    Kb : float
        Back-EMF constant [V·s/rad]; ``(2/3)·Kt`` by (3.5), docs/modelling/readings.md#back-emf-constant. Not updated when ``Kt``
        is replaced.
    Lm, Rm : float
        Armature inductance [H] and resistance [Ω].
    N : float
        Gear ratio [m/rad]: load torque ``N·Fcl``.
    k1, k2 : float
        Stiffness ``Fcl = k1·θ³ + k2·θ²`` (3.8) [N/rad³, N/rad²], the curve in use while
        ``stiffness`` is None.
    TC, Ts0, Tv : float
        Coulomb [N·m], zero-load static [N·m] and viscous [N·m·s/rad] friction.
    mu_s : float
        Load-dependent static friction ``Ts = Ts0 + mu_s·Fcl`` (3.11) [N·m/N].
    omega_s : float
        Stribeck velocity [rad/s].
    eps : float
        Slope of ``tanh(eps·ω)`` in the smooth friction (3.12) [s/rad]; the thesis gives none.
    eps_v : float
        Zero-velocity band of the Karnopp model (3.10) [rad/s].
    kcp, kci : float
        Current-loop PI gains (3.14) [V/A, V/(A·s)].
    current_loop_period : float
        Current-loop sample period [s] (200 µs: 5 kHz).
    Fcl_max, Tm_max, vq_max, omega_max : float
        Limits: clamp force [N], motor torque [N·m], voltage [V], motor speed [rad/s].
    i_max : float or None
        The amplifier's current limit ``|iq| ≤ i_max`` [A] in the full-order plant; None (the
        default) means ``Tm_max/Kt``, so that ``Kt·|iq|`` never exceeds ``Tm_max`` even while the
        current loop overshoots. :attr:`current_limit` is the value in force.
    stiffness : Stiffness or None
        Another clamp-force curve (a polynomial or a press-measured table) in place of the cubic
        on ``k1``, ``k2``; None (the default) is that cubic. ``replace(stiffness=Stiffness.cubic(a, b))``
        sets ``k1``, ``k2`` instead. :attr:`stiffness_curve` is the curve in force.
    friction : Friction or None
        LuGre friction (σ0, σ1; it shares TC, Ts0, mu_s, omega_s and Tv = σ2 with these fields)
        in place of the thesis' (3.9)–(3.12); None (the default) is the thesis' model.
        ``replace(friction=Friction.lugre(...))`` moves the shared values it is given into the
        fields. :attr:`friction_model` is the model in force with every value.
    """

    J: float
    Kt: float
    Kb: float
    Lm: float
    N: float
    Rm: float
    k1: float
    k2: float
    TC: float
    Ts0: float
    Tv: float
    mu_s: float
    omega_s: float
    eps: float = _TABLE_3_1["eps"]
    eps_v: float = _TABLE_3_1["eps_v"]
    kcp: float = _TABLE_3_1["kcp"]
    kci: float = _TABLE_3_1["kci"]
    current_loop_period: float = _TABLE_3_1["current_loop_period"]
    Fcl_max: float = _TABLE_3_1["Fcl_max"]
    Tm_max: float = _TABLE_3_1["Tm_max"]
    vq_max: float = _TABLE_3_1["vq_max"]
    omega_max: float = _TABLE_3_1["omega_max"]
    i_max: float | None = None
    stiffness: Stiffness | None = None
    friction: Friction | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("stiffness", "friction") or (f.name == "i_max" and value is None):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ParameterError(
                    f"parameter `{f.name}` = {value!r} is invalid: allowed a real number"
                )
            object.__setattr__(self, f.name, float(value))
        self._normalise_stiffness()
        self._normalise_friction()
        _core.check_params(self)

    def _normalise_friction(self) -> None:
        model = self.friction
        if model is None:
            return
        if not isinstance(model, Friction):
            raise ParameterError(f"parameter `friction` = {model!r} is invalid: allowed an embcore.Friction or None")
        if model.kind == "thesis":
            object.__setattr__(self, "friction", None)
            return
        conflicts = [f"{field} = {value} (field {getattr(self, field)})" for field, value in model.shared().items() if value != getattr(self, field)]
        if conflicts:
            raise ParameterError(
                f"parameter `friction` sets {', '.join(conflicts)}; give LuGre's shared values through "
                "replace(friction=...), which writes them into the fields"
            )
        object.__setattr__(self, "friction", model.own())

    def _normalise_stiffness(self) -> None:
        curve = self.stiffness
        if curve is None:
            return
        if not isinstance(curve, Stiffness):
            raise ParameterError(f"parameter `stiffness` = {curve!r} is invalid: allowed an embcore.Stiffness or None")
        if curve.kind == "cubic":
            if curve.coefficients != (self.k1, self.k2):
                raise ParameterError(
                    f"parameter `stiffness` is the cubic {curve.coefficients} but k1, k2 = ({self.k1}, {self.k2}); "
                    "give one of them (replace(stiffness=Stiffness.cubic(k1, k2)) sets k1, k2)"
                )
            object.__setattr__(self, "stiffness", None)

    @classmethod
    def nominal(cls) -> Params:
        """Table 3.1: values from the manufacturer and the steady-state tests of Procedure 3.1."""
        return cls(**_TABLE_3_1)

    @classmethod
    def optimised(cls) -> Params:
        """Table 4.3: the rapidly identified parameters, the simulation truth of Ch. 5–7."""
        return cls(**_TABLE_4_3)

    def replace(self, **changes: float | Stiffness | Friction | None) -> Params:
        """A copy with some fields changed (validated again).

        Raises
        ------
        ParameterError
            For an unknown field name or a value outside its allowed range.
        """
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(sorted(names))}"
            )
        curve = changes.get("stiffness", self.stiffness)
        if isinstance(curve, Stiffness) and curve.kind == "cubic":
            if {"k1", "k2"} & set(changes):
                raise ParameterError("give either k1, k2 or stiffness=Stiffness.cubic(k1, k2), not both")
            changes = {**changes, "k1": curve.coefficients[0], "k2": curve.coefficients[1], "stiffness": None}
        elif isinstance(curve, Stiffness) and {"k1", "k2"} & set(changes):
            raise ParameterError(
                f"k1, k2 have no effect with a {curve.kind} stiffness; replace(stiffness=Stiffness.cubic(k1, k2)) "
                "returns to the cubic"
            )
        model = changes.get("friction")
        if isinstance(model, Friction):
            shared = model.shared()
            clash = sorted(k for k in shared if k in changes and changes[k] != shared[k])
            if clash:
                raise ParameterError(f"{', '.join(clash)} given twice, as a field and in friction=Friction.lugre(...)")
            changes = {**changes, **shared, "friction": model.own() if model.kind == "lugre" else None}
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, Any]:
        """All fields by name (``i_max`` as :attr:`current_limit`, the value in force); the
        ``stiffness`` and ``friction`` (as their ``to_dict``) only when they are not the thesis'."""
        values: dict[str, Any] = {
            f.name: float(getattr(self, f.name)) for f in fields(self) if f.name not in ("i_max", "stiffness", "friction")
        }
        values["i_max"] = float(self.current_limit)
        if self.stiffness is not None:
            values["stiffness"] = self.stiffness.to_dict()
        if self.friction is not None:
            values["friction"] = self.friction.to_dict()
        return values

    @property
    def friction_model(self) -> Friction:
        """The friction in force with every value: LuGre with the shared fields, or the thesis'."""
        if self.friction is None:
            return Friction.thesis()
        shared = {name: getattr(self, field) for name, field in SHARED}
        return Friction.lugre(self.friction.sigma0, self.friction.sigma1, **shared)  # type: ignore[arg-type]

    @property
    def stiffness_curve(self) -> Stiffness:
        """The clamp-force curve in force: ``stiffness``, or the cubic on ``k1``, ``k2``."""
        return self.stiffness if self.stiffness is not None else Stiffness.cubic(self.k1, self.k2)

    @property
    def current_limit(self) -> float:
        """The amplifier's current limit in force [A]: ``i_max``, or ``Tm_max/Kt`` if it is None."""
        return self.Tm_max / self.Kt if self.i_max is None else self.i_max

    def clamp_force(self, motor_angle: ArrayLike) -> Any:
        """Clamp force ``Fcl(θ)`` on :attr:`stiffness_curve` [N]; 0 in the air gap θ ≤ 0. Vectorised."""
        return clamp_force(self, motor_angle)

    def motor_angle(self, clamp_force: ArrayLike) -> Any:
        """Motor angle [rad] at which the clamp force is ``clamp_force`` ∈ [0, Fcl_max]. Vectorised.

        Raises
        ------
        OutOfRangeError
            For a force outside [0, Fcl_max].
        """
        return motor_angle(self, clamp_force)

    @property
    def mechanical_time_constant(self) -> float:
        """``J·Rm/(Kt·Kb)`` [s] (thesis: ≈ 1.01e-2 s)."""
        return self.J * self.Rm / (self.Kt * self.Kb)

    @property
    def electrical_time_constant(self) -> float:
        """``Lm/Rm`` [s] (thesis: ≈ 1.13e-3 s)."""
        return self.Lm / self.Rm


def clamp_force(params: Params, motor_angle: ArrayLike) -> Any:
    """Clamp force on the parameters' curve (``k1·θ³ + k2·θ²`` (3.8) by default) for θ ≥ 0, else 0 [N].

    Parameters
    ----------
    params : Params
    motor_angle : array_like
        Motor angle θ [rad]; 0 where the pads touch the disc.
    """
    flat, shape = vectorised("motor_angle", motor_angle)
    return restore(_core.clamp_force(params, flat), shape)


def motor_angle(params: Params, clamp_force: ArrayLike) -> Any:
    """Inverse stiffness: the motor angle θ ≥ 0 [rad] giving ``clamp_force`` [N].

    Raises
    ------
    OutOfRangeError
        If any force is outside [0, Fcl_max].
    """
    flat, shape = vectorised("clamp_force", clamp_force)
    return restore(_core.motor_angle(params, flat), shape)
