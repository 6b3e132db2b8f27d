"""The calliper's friction model.

:class:`Friction` is either the thesis' model, (3.9)–(3.12) on ``TC, Ts0, Tv, mu_s, omega_s``
(simulated as Karnopp stick–slip or smooth tanh, as the simulation chooses), or the LuGre model
with a bristle deflection z [rad] as a state of every plant that carries it::

    g  = TC + (Ts0 + mu_s·Fcl − TC)·exp(−(ω/omega_s)²)
    dz/dt = ω − σ0·|ω|·z/g
    T_f = σ0·z + σ1·dz/dt + σ2·ω

LuGre shares ``TC, Ts0, mu_s, omega_s`` with the thesis' model and its viscous coefficient σ2 is
``Tv``: :meth:`Params.replace(friction=Friction.lugre(...)) <embcore.Params.replace>` writes the
shared values into those fields, and the parameters keep only σ0, σ1 in ``Params.friction``.
Controllers and designs use LuGre's steady sliding friction, g·sgn ω + σ2·ω, smoothed by tanh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from embcore.errors import ParameterError

__all__ = ["Friction", "SHARED"]

#: LuGre's parameters kept in :class:`~embcore.Params` fields: (Friction attribute, Params field).
SHARED = (("sigma2", "Tv"), ("TC", "TC"), ("Ts0", "Ts0"), ("mu_s", "mu_s"), ("omega_s", "omega_s"))


def _real(name: str, value: float | None, *, positive: bool = False) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"parameter `friction.{name}` = {value!r} is invalid: allowed a finite number")
    if value < 0.0 or (positive and value == 0.0):
        raise ParameterError(f"parameter `friction.{name}` = {value!r} is invalid: allowed {'> 0' if positive else '≥ 0'}")
    return float(value)


@dataclass(frozen=True)
class Friction:
    """A friction model; build it with :meth:`thesis` or :meth:`lugre`.

    Attributes
    ----------
    kind : {"thesis", "lugre"}
    sigma0 : float or None
        Bristle stiffness σ0 [N·m/rad] (LuGre).
    sigma1 : float or None
        Bristle damping σ1 [N·m·s/rad] (LuGre).
    sigma2, TC, Ts0, mu_s, omega_s : float or None
        LuGre's viscous coefficient [N·m·s/rad] and its static-friction parameters, given to
        :meth:`lugre`; None once moved into the :class:`~embcore.Params` fields they share.
    """

    kind: Literal["thesis", "lugre"]
    sigma0: float | None = None
    sigma1: float | None = None
    sigma2: float | None = None
    TC: float | None = None
    Ts0: float | None = None
    mu_s: float | None = None
    omega_s: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("thesis", "lugre"):
            raise ParameterError(f"friction kind {self.kind!r} is unknown; allowed 'thesis' or 'lugre'")
        values = {name: getattr(self, name) for name in ("sigma0", "sigma1", "sigma2", "TC", "Ts0", "mu_s", "omega_s")}
        if self.kind == "thesis" and any(v is not None for v in values.values()):
            raise ParameterError("the thesis' friction takes no parameters of its own (its TC, Ts0, Tv, mu_s, omega_s are Params fields)")
        if self.kind == "lugre" and (self.sigma0 is None or self.sigma1 is None):
            raise ParameterError("LuGre friction needs sigma0 [N·m/rad] and sigma1 [N·m·s/rad]")
        for name, value in values.items():
            object.__setattr__(self, name, _real(name, value, positive=name in ("sigma0", "omega_s")))

    @classmethod
    def thesis(cls) -> Friction:
        """(3.9)–(3.12) on the parameters' TC, Ts0, Tv, mu_s, omega_s (Karnopp or smooth)."""
        return cls("thesis")

    @classmethod
    def lugre(
        cls,
        sigma0: float,
        sigma1: float,
        sigma2: float | None = None,
        TC: float | None = None,
        Ts0: float | None = None,
        mu_s: float | None = None,
        omega_s: float | None = None,
    ) -> Friction:
        """LuGre friction; the values left None keep the parameters' own (σ2 is ``Tv``).

        Parameters
        ----------
        sigma0 : float
            Bristle stiffness [N·m/rad], > 0 (10³–10⁵ for this brake: stiff).
        sigma1 : float
            Bristle damping [N·m·s/rad], ≥ 0.
        sigma2 : float, optional
            Viscous coefficient [N·m·s/rad] (the parameters' ``Tv``).
        TC, Ts0, mu_s, omega_s : float, optional
            Coulomb level [N·m], static level at zero force [N·m], its load coefficient [N·m/N]
            and the Stribeck speed [rad/s].
        """
        return cls("lugre", sigma0, sigma1, sigma2, TC, Ts0, mu_s, omega_s)

    def shared(self) -> dict[str, float]:
        """The Params fields this model sets: ``{field: value}`` for the values given."""
        return {field: getattr(self, name) for name, field in SHARED if getattr(self, name) is not None}

    def own(self) -> Friction:
        """The model without the shared values (what :class:`~embcore.Params` keeps)."""
        return Friction("lugre", self.sigma0, self.sigma1) if self.kind == "lugre" else self

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Friction:
        """The inverse of :meth:`to_dict`."""
        kind = data.get("kind")
        if kind == "thesis":
            return cls.thesis()
        if kind == "lugre":
            keys = ("sigma0", "sigma1", "sigma2", "TC", "Ts0", "mu_s", "omega_s")
            unknown = sorted(set(data) - {"kind", *keys})
            if unknown:
                raise ParameterError(f"friction key {unknown[0]!r} is unknown; allowed: kind, {', '.join(keys)}")
            return cls.lugre(**{k: data[k] for k in keys if k in data})
        raise ParameterError(f"friction kind {kind!r} is unknown; allowed 'thesis' or 'lugre'")

    def to_dict(self) -> dict[str, Any]:
        """``kind`` and the values that are set (JSON- and TOML-ready)."""
        values = {k: v for k, v in self.__dict__.items() if k != "kind" and v is not None}
        return {"kind": self.kind, **values}

    def describe(self) -> str:
        """One line for reports and logs."""
        if self.kind == "thesis":
            return "thesis (3.9)–(3.12)"
        return f"LuGre σ0 = {self.sigma0:g} N·m/rad, σ1 = {self.sigma1:g} N·m·s/rad"
