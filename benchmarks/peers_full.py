"""embcore against CasADi on the full-order model: the time–error fronts of Σemb,sim (3.6) with
smooth friction (3.12) and the discrete 5 kHz PI current loop (3.13)–(3.14), the second row of
the peers comparison (``peers.py`` measures the control-oriented model and imports
:func:`full_rows`).

What it measures
----------------
``--seconds`` of ``profiles.clamp_release_cycle`` sampled at 1 ms (the torque reference held over
each sample), from rest, on ``Params.optimised()`` with the amplifier's current limit raised to
``i_max = 1e4 A``: the PI's overshoot after each ±3 N·m reversal exceeds the default limit
(Tm_max/Kt), and a fixed-step CasADi graph has no counterpart of embcore's event-located current
hold. ``--current-limit`` only validates the reference (which then holds the current by event
location, as embcore does) against embcore with the default limit. Every 200 µs period the PI samples iq, sets vq = sat±42V(kci·e0 + kcp·(iq_ref − iq)), iq_ref =
sat±Tm_max(T)/Kt, and integrates e0 by forward Euler unless the voltage saturates with the error
of the output's sign (clamping anti-wind-up); vq is held over the period.

* **reference**: scipy ``solve_ivp(method="Radau", rtol=1e-10, atol=1e-12)`` per period on the
  equations written here, the PI update in Python between periods; validated against embcore at
  1024 substeps (RMS difference printed);
* **embcore**: ``simulate_open_loop(P, torque, 1e-3, model="full", friction="smooth",
  substeps=s)``, s = 1, 2, 4, 8, 16 steps per period by its default integrator (RK4 outside the
  friction's stiff layer at ω = 0, located entries, error-controlled SDIRK3 in it), and the fixed
  SDIRK3 steps of ``integrator="sdirk3"`` (s = 1, 4, 16) for comparison; and the fixed RK4
  steps of ``integrator="rk4"`` (s = 1, 2, 4, 8: CasADi RK4's scheme, part of embcore's front);
* **CasADi RK4**: the same equations as an SX graph, k = 1, 2, 4, …, 64 RK4 steps per period (``--quick``: to 32) with
  the PI and saturation in the graph, 5 periods per sample, ``mapaccum`` over the samples,
  JIT-compiled with ``-O3``;
* **CasADi CVODES**: ``integrator("cvodes")`` per period (reltol 1e-6, 1e-8; abstol 1e-2·reltol),
  the PI in an MX graph, ``mapaccum`` over the samples;
* **embcore Karnopp**: ``friction="karnopp"`` (stick–slip, no CasADi counterpart), s = 1, 2, 4, 8,
  its error against embcore's own Karnopp run at 256 substeps (its distance to 1024 substeps is
  printed). At equal error it is set against CasADi RK4 on the *smooth* model: two different
  models, each against its own reference.

Each point is (wall time of one run, best of ``--repeats``; RMS clamp-force error over the
samples). The time at an error is a front's least time among its points with at most that error;
ratio = CasADi RK4 time / embcore time (> 1: embcore ahead). The last line is one JSON object.
Needs casadi and a C compiler (CasADi's JIT).

Usage (from the repository root)::

    python benchmarks/peers_full.py            # 1 s of drive, 10 repeats (about 45 s)
    python benchmarks/peers_full.py --quick    # 0.3 s, 3 repeats (about 20 s)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers_common import DT, F64, best, clamp_force, time_at  # noqa: E402
from profiles import clamp_release_cycle  # noqa: E402

from embcore import Params, simulate_open_loop  # noqa: E402
from embcore.plant import Integrator  # noqa: E402

I_MAX_OFF = 1e4  # [A]: a current limit the profile never reaches
LEVELS = (10.0, 2.0, 1.0, 0.5, 0.1)
RK4_STEPS = (1, 2, 4, 8, 16, 32, 64)  # past 16: CasADi's front needs k = 32 to reach 0.1 N


def reference(p: Params, torque: F64) -> F64:
    """Clamp force at every sample: Radau per current-loop period on (3.6), (3.12) written here,
    the PI (3.13)–(3.14) between periods; the current limit held as embcore holds it (iq' = 0
    from |iq| = i_max until c·(vq − Kb·ω) = Rm·i_max, both instants located as events)."""
    ts, lim, periods = p.current_loop_period, p.current_limit, round(DT / p.current_loop_period)

    def parts(x: F64) -> tuple[float, float, float, float]:
        theta, omega = x[0], x[1]
        force, slope = (p.k1 * theta**3 + p.k2 * theta**2, 3 * p.k1 * theta**2 + 2 * p.k2 * theta) if theta > 0 else (0.0, 0.0)
        return force, slope, 1.0 + (omega / p.omega_s) ** 2, math.tanh(p.eps * omega)

    def rhs(_: float, x: F64, v: float, held: float | None) -> list[float]:
        force, _s, d, t = parts(x)
        friction = p.Tv * x[1] + (p.TC + (p.Ts0 + p.mu_s * force - p.TC) / d) * t
        di = 0.0 if held else (-p.Rm * x[2] - p.Kb * x[1] + v) / p.Lm
        return [x[1], (-p.N * force - friction + p.Kt * x[2]) / p.J, di]

    def jac(_: float, x: F64, v: float, held: float | None) -> list[list[float]]:
        force, slope, d, t = parts(x)
        rise = p.Ts0 + p.mu_s * force - p.TC
        df_dw = p.Tv - rise * 2 * x[1] / p.omega_s**2 / d**2 * t + (p.TC + rise / d) * p.eps * (1 - t * t)
        free = 0.0 if held else 1.0 / p.Lm
        return [[0, 1, 0], [-(p.N * slope + p.mu_s * slope / d * t) / p.J, -df_dw / p.J, p.Kt / p.J], [0, -p.Kb * free, -p.Rm * free]]

    x, e0, theta = np.zeros(3), 0.0, [0.0]
    for u in torque:
        i_ref = min(max(float(u), -p.Tm_max), p.Tm_max) / p.Kt
        for _ in range(periods):
            error = i_ref - x[2]
            raw = p.kci * e0 + p.kcp * error
            v = min(max(raw, -p.vq_max), p.vq_max)
            c = math.copysign(1.0, x[2])
            pushes = abs(x[2]) >= lim * (1 - 1e-12) and c * (v - p.Kb * x[1]) - p.Rm * lim > 1e-8 * p.vq_max
            held = c if pushes else None
            if not (v != raw or held) or math.copysign(1.0, error) != math.copysign(1.0, raw):
                e0 += ts * error
            t0 = 0.0
            while ts - t0 > 1e-12 * ts:
                event = (lambda t, y, v, h: lim - abs(y[2])) if held is None else (lambda t, y, v, h: h * (v - p.Kb * y[1]) - p.Rm * lim)
                event.terminal, event.direction = True, -1  # type: ignore[attr-defined]
                sol = solve_ivp(rhs, (t0, ts), x, method="Radau", rtol=1e-10, atol=1e-12, jac=jac, args=(v, held), events=event)
                if sol.status == 1:
                    t0, x = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
                    held = math.copysign(1.0, x[2]) if held is None else None
                    x[2] = held * lim if held else x[2]
                else:
                    t0, x = ts, sol.y[:, -1]
        theta.append(x[0])
    return clamp_force(p, np.array(theta))


def casadi_run(p: Params, n: int, steps: int | None, tol: float = 0.0) -> Callable[[F64], F64]:
    """CasADi over `n` samples: `steps` RK4 steps per period (JIT -O3), or CVODES per period if
    `steps` is None; returns torque ↦ clamp force at the n + 1 samples."""
    import casadi

    ca: Any = casadi
    x, v, u, e0 = ca.SX.sym("x", 3), ca.SX.sym("v"), ca.SX.sym("u"), ca.SX.sym("e0")
    force = ca.if_else(x[0] > 0, p.k1 * x[0] ** 3 + p.k2 * x[0] ** 2, 0)
    level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) / (1 + (x[1] / p.omega_s) ** 2)
    friction = p.Tv * x[1] + level * ca.tanh(p.eps * x[1])
    ode = ca.vertcat(x[1], (-p.N * force - friction + p.Kt * x[2]) / p.J, (-p.Rm * x[2] - p.Kb * x[1] + v) / p.Lm)
    ts = p.current_loop_period
    error = ca.fmin(ca.fmax(u, -p.Tm_max), p.Tm_max) / p.Kt - x[2]
    raw = p.kci * e0 + p.kcp * error
    pi = ca.Function("pi", [x, e0, u], [ca.fmin(ca.fmax(raw, -p.vq_max), p.vq_max),
                                        e0 + ca.if_else(ca.logic_or(ca.fabs(raw) <= p.vq_max, error * raw < 0), ts * error, 0)])
    if steps is None:
        flow = ca.integrator("F", "cvodes", {"x": x, "p": v, "ode": ode}, 0.0, ts, {"reltol": tol, "abstol": tol * 1e-2})
        sym: Any = ca.MX
    else:
        f, h, sym = ca.Function("f", [x, v], [ode]), ts / steps, ca.SX

    def advance(xs: Any, vs: Any) -> Any:
        if steps is None:
            return flow(x0=xs, p=vs)["xf"]
        for _ in range(steps):
            k1 = f(xs, vs)
            k2 = f(xs + h / 2 * k1, vs)
            k3 = f(xs + h / 2 * k2, vs)
            xs = xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + f(xs + h * k3, vs))
        return xs

    xs, es, us = sym.sym("x", 3), sym.sym("e0"), sym.sym("u")
    vq, e_next = pi(xs, es, us)
    period = ca.Function("period", [xs, es, us], [advance(xs, vq), e_next])
    s, su = ca.MX.sym("s", 4), ca.MX.sym("u")
    xk, ek = s[:3], s[3]
    for _ in range(round(DT / ts)):
        xk, ek = period(xk, ek, su)
    run = ca.Function("sample", [s, su], [ca.vertcat(xk, ek)]).mapaccum("run", n)
    s0, torque = ca.MX.sym("s0", 4), ca.MX.sym("u", 1, n)
    opts = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O3"]}} if steps else {}
    compiled = ca.Function("full", [s0, torque], [run(s0, torque)], opts)
    return lambda tq: clamp_force(p, np.concatenate([[0.0], np.array(compiled(np.zeros(4), tq[None, :]))[0]]))


def measure(seconds: float, repeats: int, rk4_steps: tuple[int, ...]) -> dict[str, Any]:
    p = Params.optimised().replace(i_max=I_MAX_OFF)
    torque = clamp_release_cycle(seconds)

    def embcore(friction: Literal["smooth", "karnopp"], substeps: int, integrator: Integrator = "auto") -> F64:
        return simulate_open_loop(p, torque, DT, model="full", friction=friction, substeps=substeps, integrator=integrator).clamp_force

    def rms(force: F64, truth: F64) -> float:
        return float(np.sqrt(np.mean((force[1:] - truth[1:]) ** 2)))

    truth, karnopp_truth = reference(p, torque), embcore("karnopp", 256)
    validation = {"reference_vs_embcore_smooth_1024_N": rms(embcore("smooth", 1024), truth),
                  "karnopp_256_vs_1024_N": rms(embcore("karnopp", 1024), karnopp_truth)}
    fronts: dict[str, list[tuple[float, float]]] = {k: [] for k in ("embcore", "embcore_fixed_sdirk3", "embcore_karnopp", "casadi_rk4", "casadi_cvodes")}
    rows: list[tuple[str, float, float]] = []

    def point(front: str, name: str, run: Callable[[], F64], against: F64, count: int) -> None:
        seconds_, force = best(run, count)
        error = rms(force, against)
        fronts[front].append((seconds_, error if math.isfinite(error) else float("inf")))
        rows.append((name, seconds_, error))

    for s in (1, 2, 4, 8, 16):
        point("embcore", f"embcore smooth layered, {s}/period", partial(embcore, "smooth", s), truth, repeats)
    for s in (1, 2, 4, 8):
        point("embcore", f"embcore smooth fixed RK4, {s}/period", partial(embcore, "smooth", s, "rk4"), truth, repeats)
    for s in (1, 4, 16):
        point("embcore_fixed_sdirk3", f"embcore smooth fixed SDIRK3, {s}/period", partial(embcore, "smooth", s, "sdirk3"), truth, repeats)
    for k in rk4_steps:
        simulate = casadi_run(p, torque.size, k)
        point("casadi_rk4", f"CasADi smooth RK4 JIT, {k}/period", partial(simulate, torque), truth, repeats)
    for tol in (1e-6, 1e-8):
        simulate = casadi_run(p, torque.size, None, tol)
        point("casadi_cvodes", f"CasADi smooth CVODES, reltol {tol:g}", partial(simulate, torque), truth, max(1, repeats // 5))
    for s in (1, 2, 4, 8):
        point("embcore_karnopp", f"embcore Karnopp, {s}/period [*]", partial(embcore, "karnopp", s), karnopp_truth, repeats)
    equal = []
    for level in LEVELS:
        at = {name: time_at(front, level) for name, front in fronts.items()}
        equal.append({"error_N": level, **{f"{k}_s": t for k, t in at.items()},
                      "ratio": at["casadi_rk4"] / at["embcore"], "ratio_karnopp_vs_smooth": at["casadi_rk4"] / at["embcore_karnopp"]})
    return {"benchmark": "peers_full", "seconds": seconds, "repeats": repeats, "i_max_A": I_MAX_OFF,
            "validation": validation, "rows": rows, "fronts": fronts, "equal_error": equal}


def full_rows(quick: bool) -> dict[str, Any]:
    """Fronts, rows and equal-error times of the full-order model (quick: 0.3 s, 3 repeats)."""
    return measure(0.3, 3, RK4_STEPS[:-1]) if quick else measure(1.0, 10, RK4_STEPS)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="0.3 s of drive, 3 repeats, k ≤ 32")
    parser.add_argument("--seconds", type=float, default=None)
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--current-limit", action="store_true", help="only validate the reference with the default i_max")
    args = parser.parse_args()
    seconds = args.seconds or (0.3 if args.quick else 1.0)
    if args.current_limit:
        p, torque = Params.optimised(), clamp_release_cycle(seconds)
        force = simulate_open_loop(p, torque, DT, model="full", friction="smooth", substeps=4096).clamp_force
        print(f"default i_max = {p.current_limit:.2f} A: RMS(reference − embcore at 4096/period) = "
              f"{float(np.sqrt(np.mean((reference(p, torque) - force)[1:] ** 2))):.3e} N")
        return 0
    out = measure(seconds, args.repeats or (3 if args.quick else 10), RK4_STEPS[:-1] if args.quick else RK4_STEPS)
    v = out["validation"]
    print(f"full-order model (3.6), smooth friction, 5 kHz PI, {seconds:g} s of clamp/release cycles at 1 ms, i_max = {I_MAX_OFF:g} A")
    print(f"  validation: RMS(reference − embcore smooth at 1024/period) = {v['reference_vs_embcore_smooth_1024_N']:.2e} N")
    print(f"  [*] Karnopp: error against embcore Karnopp at 256/period (which is {v['karnopp_256_vs_1024_N']:.1e} N from 1024/period)")
    for name, secs, error in out["rows"]:
        print(f"  {name:40s} {secs * 1e3:9.3f} ms   RMS force error {error:10.3g} N")
    print("  at equal error (CasADi RK4 on the smooth model in both ratios; Karnopp is a different model):")
    for row in out["equal_error"]:
        print(f"  at {row['error_N']:5.2f} N: embcore {row['embcore_s'] * 1e3:8.3f} ms, CasADi RK4 {row['casadi_rk4_s'] * 1e3:8.3f} ms, "
              f"ratio {row['ratio']:5.2f} | embcore Karnopp {row['embcore_karnopp_s'] * 1e3:7.3f} ms, ratio {row['ratio_karnopp_vs_smooth']:6.2f}"
              f" | CVODES {row['casadi_cvodes_s'] * 1e3:8.3f} ms")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
