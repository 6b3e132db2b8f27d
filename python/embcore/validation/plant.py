"""Pure-Python reference of the full-order model, on ``scipy.integrate.solve_ivp``.

For validation and benchmarks only: it shares no code with the Rust integrator, only the
equations (3.6), (3.9)–(3.14) (or LuGre friction with its bristle state) and the discrete current loop's conventions (PI sampled once per
period, forward-Euler integrator with clamping anti-wind-up, torque reference limited to
±Tm_max) and the amplifier's current limit |iq| ≤ i_max (held there, iq' = 0, while the PI's
voltage drives it further). Each current-loop period is one ``solve_ivp`` call with the voltage
held. With Karnopp friction, slip and stick phases are separate calls ended by terminal events
(ω = 0 in slip, |Kt·iq − N·Fcl| = Ts in stick); so are reaching and leaving the current limit.
"""

from __future__ import annotations

import bisect
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp  # type: ignore[import-untyped]
from scipy.interpolate import PchipInterpolator  # type: ignore[import-untyped]

from embcore.params import Params

__all__ = ["ReferenceCurve", "simulate_full_order_scipy"]


class ReferenceCurve:
    """Fcl(θ) and dFcl/dθ of the parameters' curve, written independently of the core: the cubic
    (3.8) and the polynomial by their formulas here, a table through
    ``scipy.interpolate.PchipInterpolator`` (its piecewise coefficients, linear beyond the last
    point with its end slope); 0 for θ ≤ 0."""

    def __init__(self, p: Params) -> None:
        curve = p.stiffness_curve
        self.kind = curve.kind
        self.k1, self.k2 = curve.coefficients if curve.kind == "cubic" else (0.0, 0.0)
        self.powers = curve.coefficients if curve.kind == "polynomial" else ()
        if curve.kind == "table":
            pchip = PchipInterpolator(curve.motor_angle, curve.clamp_force)
            self.breaks, self.pieces = pchip.x, pchip.c
            self.end_slope = float(pchip.derivative()(pchip.x[-1]))
            self.end_force = float(curve.clamp_force[-1])

    def _piece(self, theta: float) -> tuple[float, tuple[float, float, float, float]]:
        i = bisect.bisect_right(self.breaks, theta) - 1
        return theta - float(self.breaks[i]), tuple(float(c) for c in self.pieces[:, i])  # type: ignore[return-value]

    def force(self, theta: float) -> float:
        """Clamp force [N] at motor angle ``theta`` [rad] (0 before contact)."""
        if theta <= 0.0:
            return 0.0
        if self.kind == "cubic":
            return self.k1 * theta**3 + self.k2 * theta**2
        if self.kind == "polynomial":
            return sum(c * theta ** (i + 1) for i, c in enumerate(self.powers))
        if theta >= self.breaks[-1]:
            return self.end_force + self.end_slope * (theta - float(self.breaks[-1]))
        s, (c3, c2, c1, c0) = self._piece(theta)
        return ((c3 * s + c2) * s + c1) * s + c0

    def slope(self, theta: float) -> float:
        """Slope dFcl/dθ [N/rad] at motor angle ``theta`` [rad] (0 before contact)."""
        if theta <= 0.0:
            return 0.0
        if self.kind == "cubic":
            return 3.0 * self.k1 * theta**2 + 2.0 * self.k2 * theta
        if self.kind == "polynomial":
            return sum((i + 1) * c * theta**i for i, c in enumerate(self.powers))
        if theta >= self.breaks[-1]:
            return self.end_slope
        s, (c3, c2, c1, _) = self._piece(theta)
        return (3.0 * c3 * s + 2.0 * c2) * s + c1


def _lugre(p: Params, force: float, omega: float, z: float) -> tuple[float, float]:
    """LuGre's (dz/dt, T_f), with σ2 = Tv."""
    model = p.friction
    assert model is not None and model.sigma0 is not None and model.sigma1 is not None
    level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) * np.exp(-((omega / p.omega_s) ** 2))
    rate = omega - model.sigma0 * abs(omega) * z / level
    return rate, model.sigma0 * z + model.sigma1 * rate + p.Tv * omega


def _friction(p: Params, force: float, omega: float, sign: float | None) -> float:
    static = p.Ts0 + p.mu_s * force
    level = p.TC + (static - p.TC) / (1.0 + (omega / p.omega_s) ** 2)
    direction = np.tanh(p.eps * omega) if sign is None else sign
    return float(p.Tv * omega + level * float(direction))


def simulate_full_order_scipy(
    params: Params,
    torque: ArrayLike,
    dt: float,
    x0: ArrayLike = (0.0, 0.0, 0.0, 0.0),
    *,
    friction: Literal["karnopp", "smooth"] = "smooth",
    method: str = "Radau",
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> dict[str, NDArray[np.float64]]:
    """Simulate the full-order model with scipy; columns as :func:`embcore.simulate_open_loop`.

    Parameters
    ----------
    params, torque, dt
        As :func:`embcore.simulate_open_loop` (``dt`` a multiple of the current-loop period).
    x0 : array_like
        ``[θ, ω, iq, e0]``.
    friction : {"karnopp", "smooth"}
    method, rtol, atol
        Passed to ``solve_ivp``.
    """
    p = params
    clamp_force = ReferenceCurve(p).force

    def static(theta: float) -> float:
        return p.Ts0 + p.mu_s * clamp_force(theta)

    samples = np.asarray(torque, dtype=float)
    period = p.current_loop_period
    periods_per_sample = int(round(dt / period))
    theta, omega, iq, e0 = (float(v) for v in np.asarray(x0, dtype=float))
    limit = p.current_limit
    held: float | None = None  # c while the amplifier holds iq at c·limit
    sign: float | None = None
    stuck = False
    lugre = p.friction is not None  # LuGre: a bristle state z, no stick–slip events
    z = 0.0
    if friction == "karnopp" and not lugre:
        external = p.Kt * iq - p.N * clamp_force(theta)
        if abs(omega) > p.eps_v:
            sign = float(np.sign(omega))
        elif abs(external) <= static(theta):
            stuck, omega = True, 0.0
        else:
            sign = float(np.sign(external))

    def rhs(_t: float, x: NDArray[np.float64], vq: float, s: float | None, c: float | None) -> list[float]:
        force = clamp_force(x[0])
        current_rate = 0.0 if c is not None else (-p.Rm * x[2] - p.Kb * x[1] + vq) / p.Lm
        if lugre:
            bristle_rate, tf = _lugre(p, force, x[1], x[3])
            return [x[1], (-p.N * force - tf + p.Kt * x[2]) / p.J, current_rate, bristle_rate]
        return [x[1], (-p.N * force - _friction(p, force, x[1], s) + p.Kt * x[2]) / p.J, current_rate]

    def pushes(vq: float, speed: float, c: float) -> bool:
        """Whether ``vq`` drives a current at c·limit further (the amplifier then holds it)."""
        return c * (vq - p.Kb * speed) - p.Rm * limit > 1e-8 * p.vq_max

    def holding(vq: float) -> float | None:
        c = float(np.sign(iq))
        return c if abs(iq) >= limit * (1 - 1e-12) and pushes(vq, omega, c) else None

    def voltage(tm_ref: float) -> tuple[float, float, float]:
        error = np.clip(tm_ref, -p.Tm_max, p.Tm_max) / p.Kt - iq
        unsat = p.kci * e0 + p.kcp * error
        return float(np.clip(unsat, -p.vq_max, p.vq_max)), float(unsat), float(error)

    names = ("time", "motor_angle", "motor_speed", "clamp_force", "motor_torque", "torque_reference", "current", "voltage")
    rows: dict[str, list[float]] = {k: [] for k in names + (("bristle",) if lugre else ())}

    def record(k: int, tm_ref: float) -> None:
        rows["time"].append(k * dt)
        rows["motor_angle"].append(theta)
        rows["motor_speed"].append(omega)
        rows["clamp_force"].append(clamp_force(theta))
        rows["motor_torque"].append(p.Kt * iq)
        rows["torque_reference"].append(tm_ref)
        rows["current"].append(iq)
        vq = voltage(tm_ref)[0]
        c = holding(vq)
        rows["voltage"].append(vq if c is None else c * p.Rm * limit + p.Kb * omega)
        if lugre:
            rows["bristle"].append(z)

    for k, tm_ref in enumerate(samples):
        record(k, float(tm_ref))
        for _ in range(periods_per_sample):
            vq, unsat, error = voltage(float(tm_ref))
            if (vq == unsat and holding(vq) is None) or np.sign(error) != np.sign(unsat):
                e0 += period * error
            t, end = 0.0, period
            while end - t > 1e-12 * period:
                held = holding(vq)
                if stuck and held is not None:
                    t = end  # θ, ω and iq all fixed
                elif stuck:
                    load = p.N * clamp_force(theta)
                    ts = static(theta)

                    def breakaway(_t: float, x: NDArray[np.float64], load: float = load, ts: float = ts) -> float:
                        return float(abs(p.Kt * x[0] - load) - ts)

                    def at_limit(_t: float, x: NDArray[np.float64]) -> float:
                        return float(abs(x[0]) - limit)

                    breakaway.terminal = True  # type: ignore[attr-defined]
                    at_limit.terminal = True  # type: ignore[attr-defined]
                    sol = solve_ivp(lambda _t, x, vq=vq: [(-p.Rm * x[0] + vq) / p.Lm], (t, end), [iq],
                                    method=method, rtol=rtol, atol=atol, events=[breakaway, at_limit])
                    iq = float(np.clip(sol.y[0, -1], -limit, limit))
                    if sol.status == 1 and sol.t_events[0].size:
                        t = float(sol.t_events[0][0])
                        stuck, sign = False, float(np.sign(p.Kt * iq - load))
                    elif sol.status == 1:
                        t, iq = float(sol.t_events[1][0]), float(np.sign(iq)) * limit
                    else:
                        t = end
                else:
                    def stop(_t: float, x: NDArray[np.float64], *_args: object) -> float:
                        return float(x[1]) if sign is not None else 1.0

                    def reach(_t: float, x: NDArray[np.float64], *_args: object) -> float:
                        return float(abs(x[2]) - limit) if held is None else -1.0

                    def release(_t: float, x: NDArray[np.float64], *_args: object) -> float:
                        return float(held * (vq - p.Kb * x[1]) - p.Rm * limit) if held is not None else 1.0

                    for event, direction in ((stop, -(sign or 1.0)), (reach, 1.0), (release, -1.0)):
                        event.terminal = True  # type: ignore[attr-defined]
                        event.direction = direction  # type: ignore[attr-defined]
                    state = [theta, omega, iq, z] if lugre else [theta, omega, iq]
                    sol = solve_ivp(rhs, (t, end), state, method=method, rtol=rtol,
                                    atol=atol, args=(vq, sign, held), events=[stop, reach, release])
                    theta, omega, iq = (float(v) for v in sol.y[:3, -1])
                    z = float(sol.y[3, -1]) if lugre else 0.0
                    iq = float(np.clip(iq, -limit, limit))
                    fired = [k for k in range(3) if sol.status == 1 and sol.t_events[k].size]
                    if fired and fired[0] == 1:
                        t, iq = float(sol.t_events[1][0]), float(np.sign(iq)) * limit
                    elif fired and fired[0] == 2:
                        t = float(sol.t_events[2][0])
                    elif fired:
                        t = float(sol.t_events[0][0])
                        omega = 0.0
                        external = p.Kt * iq - p.N * clamp_force(theta)
                        if abs(external) <= static(theta) or np.sign(external) == sign:
                            stuck = True
                        else:
                            sign = float(np.sign(external))
                    else:
                        t = end
                        if sign is not None and abs(omega) <= p.eps_v:
                            external = p.Kt * iq - p.N * clamp_force(theta)
                            if abs(external) <= static(theta):
                                stuck, omega = True, 0.0
    record(len(samples), float(samples[-1]))
    return {k: np.asarray(v) for k, v in rows.items()}
