"""embcore's online NMPC (Problem 5.3) against CasADi's NLP solvers (the NMPC row of the peers
comparison; benchmarks/peers.py has the plant row).

What it measures
----------------
Problem 5.3 as ``embcore.validation.reference_cost`` states it (Hp 10, Hu 2, ``MpcSettings()``,
``Params.optimised()``), in CasADi as an SX NLP with the state as parameter, each solver built once
(``expand``, silent, default tolerances, JIT ``-O3`` when ``cc`` exists unless ``--no-jit``):

* lean, for IPOPT and sqpmethod + ``qpsol="qrqp"`` (exact Hessian with eigen-clip; L-BFGS):
  u_1..u_Hu and ω_1..ω_Hp, the implicit speed update as equality constraints, θ eliminated;
* stage-wise, for fatrop (if present): x_k = (θ, ω, Tm(k−1)), u_k = (Tm, ω_{k+1}), gap-closing
  dynamics; the speed update, the hold beyond Hu and the torque box as path constraints.

**Cold**: the 1000 random states of benchmarks/nmpc.py (seed 2026; θ from the batch's
``motor_angle``); CasADi starts at the levels held at Tm(k−1), ω_i = ω(k) (fatrop: θ_k = θ + k·ts·ω).
embcore: ``nmpc_solve`` per Python call (the fair figure: CasADi is called from Python too) and,
in brackets, ``nmpc_solve_batch(threads=1)``'s own per-solve time. **Warm**: the 13 kN step of
benchmarks/nmpc.py (0.2 s, ``Nmpc`` at 250 Hz, full-order plant, ``step`` timed per call); each
CasADi solver then solves those 50 problems in order, each from its previous solution shifted one
sample (lean form: multipliers too; IPOPT with warm_start_init_point, fatrop with mu_init 1e-4).

Per problem the least wall time of ``repeats`` calls (loops, for the controller); medians. embcore
runs in its own loops just before and after each CasADi pass (per problem the faster of the two),
so both sides run with their own caches warm and a change of load shows on both. ``fail``: CasADi
``success`` false or non-finite levels; embcore status not "converged". Both sides' levels (CasADi's
clipped to the box) are costed by ``nmpc_cost``; worse/better: CasADi's cost above/below embcore's
by > 1e-6 relative. Ratio = CasADi / embcore per-call median (> 1: embcore faster). Last line: JSON.

Usage: ``python benchmarks/peers_nmpc.py [--quick] [--no-jit]`` (quick: 100 states, 1 repeat).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

import embcore
from embcore import _core
from peers_common import best
from embcore.control import MpcSettings, Nmpc, nmpc_cost, nmpc_solve, nmpc_solve_batch

P = embcore.Params.optimised()
S = MpcSettings()
HP, HU, TS, TM = S.hp, S.hu, S.ts, P.Tm_max
F64 = NDArray[np.float64]
State = tuple[float, float, float, float]  # θ [rad], ω [rad/s], Tm(k−1) [N·m], Fcl_r [N]
Result = tuple[list[float], list[bool], F64]  # times [s], successes, costs


def _force(theta: Any) -> Any:
    k1, k2 = P.stiffness_curve.coefficients  # the cubic (3.8), 0 for θ ≤ 0
    t = ca.fmax(theta, 0)
    return k1 * t**3 + k2 * t**2


def _speed_residual(theta: Any, omega: Any, u: Any, w: Any) -> Any:
    """0 when w is the speed one step after (θ, ω) under the torque u (friction at the new speed)."""
    f = _force(theta)
    level = P.TC + (P.Ts0 + P.mu_s * f - P.TC) / (1 + (omega / P.omega_s) ** 2)
    return (1 + TS * P.Tv / P.J) * w + TS * level / P.J * ca.tanh(S.friction_eps * w) - omega - TS / P.J * (u - P.N * f)


def _state_cost(theta: Any, omega: Any, ref: Any, weight: float) -> Any:
    f = _force(theta)
    penalty = (ca.fmax(0, f - S.force_limit) / S.force_scale) ** 2 + ca.fmax(0, ca.fabs(omega) - S.speed_limit) ** 2
    return weight * ((f - ref) / S.force_scale) ** 2 + S.constraint_weight * penalty


@dataclass
class Peer:
    """One CasADi solver and how its decision vector maps to the torque levels."""

    name: str
    solver: Any
    stagewise: bool
    bounds: dict[str, Any]
    build_s: float
    warm: Any = None  # a second solver object with warm-start options

    def guess(self, s: State) -> F64:
        th, om, prev, _ = s
        u = float(np.clip(prev, -TM, TM))
        if not self.stagewise:
            return np.array([u] * HU + [om] * HP)
        return np.array([v for k in range(HP + 1) for v in [th + k * TS * om, om, u] + ([u, om] if k < HP else [])])

    def levels(self, z: F64) -> F64:
        return z[[5 * k + 3 for k in range(HU)]] if self.stagewise else z[:HU]

    def shift(self, r: dict[str, F64]) -> dict[str, F64]:
        if self.stagewise:  # [x0 u0 x1 … u9 x10] → [x1 u1 … u9 x10 u9 x10]
            return {"x0": np.concatenate([r["x"][5:], r["x"][-5:]])}
        def one(v: F64) -> F64:  # levels (u_2, …, u_Hu, u_Hu), then ω_2..ω_Hp, ω_Hp
            return np.concatenate([v[1:HU], v[HU - 1 : HU], v[HU + 1 :], v[-1:]])

        return {"x0": one(r["x"]), "lam_x0": one(r["lam_x"]), "lam_g0": np.concatenate([r["lam_g"][1:], r["lam_g"][-1:]])}

    def solve(self, s: State, start: dict[str, F64], repeats: int, warm: bool) -> tuple[float, bool, dict[str, F64]]:
        f = self.warm if warm and self.warm is not None else self.solver
        fastest, out = best(lambda: f(p=list(s), **start, **self.bounds), repeats)
        r = {k: np.array(v).ravel() for k, v in out.items()}
        try:
            ok = bool(f.stats()["success"])
        except RuntimeError:  # sqpmethod can leave an unreadable status after a failed QP
            ok = False
        return fastest, ok and bool(np.all(np.isfinite(self.levels(r["x"])))), r


def build_peers(jit: bool) -> list[Peer | str]:
    p, u, w = ca.SX.sym("p", 4), ca.SX.sym("u", HU), ca.SX.sym("w", HP)
    th, om, prev, cost, g = p[0], p[1], p[2], ca.SX(0), []
    for i in range(HU):
        cost, prev = cost + S.w_r * (u[i] - prev) ** 2, u[i]
    for i in range(HP):
        g.append(_speed_residual(th, om, u[min(i, HU - 1)], w[i]))
        th, om = th + TS * om, w[i]
        cost += _state_cost(th, om, p[3], S.w_p if i == HP - 1 else S.w_q)
    lean = {"x": ca.vertcat(u, w), "p": p, "f": cost, "g": ca.vertcat(*g)}
    box = {"lbx": [-TM] * HU + [-np.inf] * HP, "ubx": [TM] * HU + [np.inf] * HP, "lbg": 0, "ubg": 0}
    common: dict[str, Any] = {"expand": True, "print_time": False}
    if jit:
        common.update(jit=True, compiler="shell", jit_options={"flags": ["-O3"]})
    ipopt = {**common, "ipopt.print_level": 0, "ipopt.sb": "yes"}
    ipopt_warm = {**ipopt, "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                  "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6}
    sqp = {**common, "qpsol": "qrqp", "print_header": False, "print_iteration": False, "print_status": False,
           "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False}}
    peers: list[Peer | str] = []

    def add(name: str, plugin: str, nlp: dict[str, Any], opts: dict[str, Any], bounds: dict[str, Any], warm: dict[str, Any] | None = None) -> None:
        t0 = time.perf_counter()
        solver = ca.nlpsol(f"s{len(peers)}", plugin, nlp, opts)
        second = ca.nlpsol(f"s{len(peers)}_warm", plugin, nlp, warm) if warm else None
        peers.append(Peer(name, solver, plugin == "fatrop", bounds, time.perf_counter() - t0, second))

    add("ipopt", "ipopt", lean, ipopt, box, ipopt_warm)
    add("sqpmethod/qrqp exact (eigen-clip)", "sqpmethod", lean, {**sqp, "convexify_strategy": "eigen-clip"}, box)
    add("sqpmethod/qrqp L-BFGS", "sqpmethod", lean, {**sqp, "hessian_approximation": "limited-memory", "max_iter": 200}, box)
    if not ca.has_nlpsol("fatrop"):
        return peers + ["fatrop: not available in this CasADi build"]
    x, v = [ca.SX.sym(f"x{k}", 3) for k in range(HP + 1)], [ca.SX.sym(f"u{k}", 2) for k in range(HP)]
    z: list[Any] = [x[0]]
    gs: list[Any] = []
    lbg: list[float] = []
    ng: list[int] = []
    cost = ca.SX(0)
    for k in range(HP):
        rows = [x[k + 1] - ca.vertcat(x[k][0] + TS * x[k][1], v[k][1], v[k][0])]  # gap-closing rows first
        rows += ([x[0] - p[:3]] if k == 0 else []) + [_speed_residual(x[k][0], x[k][1], v[k][0], v[k][1])]
        rows += ([v[k][0] - x[k][2]] if k >= HU else []) + [v[k][0]]  # hold beyond Hu; the torque box last
        size = int(ca.vertcat(*rows).numel())
        gs, lbg, ng = gs + rows, lbg + [0.0] * (size - 1) + [-TM], ng + [size - 3]  # equalities, then |Tm| ≤ Tm_max
        cost += (S.w_r * (v[k][0] - x[k][2]) ** 2 if k < HU else 0) + _state_cost(x[k + 1][0], x[k + 1][1], p[3], S.w_p if k == HP - 1 else S.w_q)
        z += [v[k], x[k + 1]]
    stage = {"x": ca.vertcat(*z), "p": p, "f": cost, "g": ca.vertcat(*gs)}
    fat = {**common, "structure_detection": "manual", "N": HP, "nx": [3] * (HP + 1), "nu": [2] * HP + [0], "ng": ng + [0],
           "fatrop": {"print_level": 0}}
    try:
        add("fatrop", "fatrop", stage, fat, {"lbg": lbg, "ubg": [-v for v in lbg]}, {**fat, "fatrop": {"print_level": 0, "mu_init": 1e-4}})
    except RuntimeError as error:
        peers.append(f"fatrop: could not be built ({str(error).splitlines()[0]})")
    return peers


def _cost(s: State, levels: F64) -> float:
    if not np.all(np.isfinite(levels)):
        return np.inf
    return nmpc_cost(P, S, s[3], motor_angle=s[0], motor_speed=s[1], previous_torque=s[2], torque=np.clip(levels, -TM, TM))


def cold_problems(n: int, repeats: int) -> tuple[list[State], F64, F64, int]:
    """The states of benchmarks/nmpc.py; the batch's own per-solve times [s], embcore's costs, failures."""
    rng = np.random.default_rng(2026)
    ref, force, speed, prev = rng.uniform(0, 30e3, n), rng.uniform(0, 30e3, n), rng.uniform(-300, 300, n), rng.uniform(-3, 3, n)
    runs = [nmpc_solve_batch(P, S, ref, clamp_force=force, motor_speed=speed, previous_torque=prev, threads=1) for _ in range(repeats)]
    states = [(float(runs[0].motor_angle[i]), float(speed[i]), float(prev[i]), float(ref[i])) for i in range(n)]
    costs = np.array([_cost(s, runs[0].torque[i]) for i, s in enumerate(states)])
    return states, np.min([r.solve_time for r in runs], axis=0), costs, int(np.sum(runs[0].status != 0))


def cold_times(states: list[State], repeats: int) -> F64:
    """embcore's ``nmpc_solve`` per Python call [s], per state the least of `repeats`."""
    return np.array([
        best(partial(nmpc_solve, P, S, s[3], motor_angle=s[0], motor_speed=s[1], previous_torque=s[2]), repeats)[0] for s in states
    ])


def closed_loop(repeats: int) -> tuple[list[State], F64, F64, int, float]:
    """The 13 kN loop: sampled problems, controller step times [s] (least of `repeats` loops), costs,
    failures and the largest |nmpc_cost − reported cost|/cost (a check of the reconstructed states)."""
    times = []
    for _ in range(repeats):
        plant, controller, u = _core.Plant(P, "full"), Nmpc(P), 0.0
        step, states, costs, fails, check = [], [], [], 0, 0.0
        for _ in range(round(0.2 / TS)):
            m = plant.sample(u)
            f, prev = m["clamp_force"], u
            t0 = time.perf_counter()
            u = controller.step(f, m["motor_angle"], m["motor_speed"], 13e3)
            step.append(time.perf_counter() - t0)
            sol = controller.last_solution()
            assert sol is not None
            theta = float(P.motor_angle(min(f, P.Fcl_max))) if f > 50.0 else m["motor_angle"]  # the controller's feedback
            states.append((theta, m["motor_speed"], prev, 13e3))
            costs.append(_cost(states[-1], sol.torque))
            check, fails = max(check, abs(costs[-1] - sol.cost) / sol.cost), fails + (sol.status != "converged")
            plant.advance(u, TS)
        times.append(step)
    return states, np.min(times, axis=0), np.array(costs), fails, check


def casadi_pass(peer: Peer, states: list[State], repeats: int, warm: bool) -> Result:
    """`peer` on `states` in order, each from the cold guess or (warm) from its previous solution shifted."""
    out: list[tuple[float, bool, dict[str, F64]]] = []
    for i, s in enumerate(states):
        start = peer.shift(out[-1][2]) if warm and out else {"x0": peer.guess(s)}
        out.append(peer.solve(s, start, repeats, warm and i > 0))
    return [o[0] for o in out], [o[1] for o in out], np.array([_cost(s, peer.levels(o[2]["x"])) for s, o in zip(states, out, strict=True)])


def _row(case: str, peer: Peer, theirs: Result, ours: tuple[F64, F64, int], batch: F64 | None) -> dict[str, Any]:
    (t, ok, c), (ours_t, e, ours_fail) = theirs, ours
    med, ours_med = float(np.median(t)) * 1e6, float(np.median(ours_t)) * 1e6
    return {
        "case": case, "solver": peer.name, "problems": len(t), "casadi_median_us": med, "embcore_median_us": ours_med,
        "embcore_batch_median_us": None if batch is None else float(np.median(batch)) * 1e6, "ratio": med / ours_med,
        "casadi_failures": len(ok) - sum(ok), "embcore_failures": ours_fail, "worse": int(np.sum(c > e * (1 + 1e-6))),
        "better": int(np.sum(c < e * (1 - 1e-6))), "max_rel_excess": float(np.max((c - e) / e)), "build_s": peer.build_s,
    }


def nmpc_rows(quick: bool, jit: bool | None = None) -> list[dict[str, Any]]:
    """Cold and warm rows, one per CasADi solver, and notes (e.g. a solver that could not run)."""
    n, repeats = (100, 1) if quick else (1000, 3)
    jit = shutil.which("cc") is not None if jit is None else jit
    cold, batch_t, cold_cost, cold_fail = cold_problems(n, repeats)
    cwd, rows = os.getcwd(), []
    with tempfile.TemporaryDirectory() as d:  # CasADi's JIT writes its sources and libraries into the working directory
        os.chdir(d)
        try:
            peers = build_peers(jit)
        finally:
            os.chdir(cwd)
        cold_t, (warm, warm_t, warm_cost, warm_fail, check) = cold_times(cold, repeats), closed_loop(repeats)
        for p in peers:
            if isinstance(p, str):
                rows.append({"note": p})
                continue
            theirs = casadi_pass(p, cold, repeats, False)
            after = cold_times(cold, repeats)
            rows.append(_row("cold", p, theirs, (np.minimum(cold_t, after), cold_cost, cold_fail), batch_t))
            theirs = casadi_pass(p, warm, repeats, True)
            again = closed_loop(repeats)
            rows.append(_row("warm", p, theirs, (np.minimum(warm_t, again[1]), warm_cost, warm_fail), None))
            cold_t, warm_t = after, again[1]
        del p
        peers.clear()  # free the solvers (and their JIT libraries) before the directory goes
    rows.append({"note": f"JIT {jit}; embcore loop check: nmpc_cost at the controller's levels vs its reported cost, max rel {check:.1e}"})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="100 random states, 1 repeat")
    parser.add_argument("--no-jit", action="store_true", help="CasADi's SX virtual machine instead of JIT-compiled C")
    args = parser.parse_args()
    start = time.perf_counter()
    rows = nmpc_rows(args.quick, False if args.no_jit else None)
    print(f"Problem 5.3 (Hp {HP}, Hu {HU}), embcore from {embcore.__file__}; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'case':5s} {'CasADi solver':34s} {'CasADi µs':>10s} {'embcore µs':>10s} {'(batch)':>8s} {'ratio':>6s} "
          f"{'fail C/e':>9s} {'worse':>6s} {'better':>6s} {'build s':>7s}")
    for r in rows:
        if "note" in r:
            print(f"  note: {r['note']}")
            continue
        b = f"{r['embcore_batch_median_us']:8.1f}" if r["embcore_batch_median_us"] is not None else " " * 8
        print(f"{r['case']:5s} {r['solver']:34s} {r['casadi_median_us']:10.1f} {r['embcore_median_us']:10.1f} {b} {r['ratio']:6.1f} "
              f"{r['casadi_failures']:4d}/{r['embcore_failures']:<4d} {r['worse']:6d} {r['better']:6d} {r['build_s']:7.2f}")
    print(json.dumps({"benchmark": "peers_nmpc", "quick": args.quick, "seconds": time.perf_counter() - start, "rows": rows}))


if __name__ == "__main__":
    main()
