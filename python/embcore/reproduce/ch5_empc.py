"""Chapter 5, Sec. 5.3: the explicit MPC. Table 5.3 (simulation cost), and beyond the thesis the
tables against online NMPC in closed loop (``empc.tables``) and their memory (``empc.memory``).

Tables are built from the NMPC (:func:`~embcore.control.build_nmpc_table`) and kept under
``<out>/tables/`` as table files, reloaded when their parameter hash matches.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import embcore
from embcore.control import ExplicitMpc, MpcSettings, Nmpc, Step, build_nmpc_table, nmpc_table_hash, simulate_closed_loop
from embcore.control.mpc.table import HOLD_TORQUE_KNOTS, Axis, Storage, Table, TableLayout, error_layout, thesis_layout
from embcore.validation import reference_solve
from embcore.errors import TableFileError

from . import Reproduction, register
from .ch5 import START, P
from .ch5_mpc import MPC_RATE, mpc_step, rise_and_overshoot
from .figure import figure

#: The error-axis layout with the thesis grid's 630,292 points.
SAME_SIZE_TORQUE_KNOTS = (-3, -2.5, -2, -1.5, -1, -0.75, -0.5, -0.3, -0.15, -0.05, 0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.75, 0.9, 1.1, 1.5, 2, 2.5, 3)


def same_size_layout() -> TableLayout:
    """An error-axis layout of 34 × 31 × 23 × 26 = 630,292 points (the thesis grid's size)."""
    return error_layout(
        clamp_force=Axis.graded(0.0, 33e3, 34, 250.0),
        force_error=Axis.dense_near_zero(-30e3, 30e3, 31, 10.0),
        motor_speed=Axis.dense_near_zero(-330.0, 330.0, 23, 10.0),
        previous_torque=Axis(SAME_SIZE_TORQUE_KNOTS),
    )


def cached_table(folder: Path, name: str, layout: Callable[[], TableLayout], storage: Storage = "f64") -> Table:
    """The NMPC table ``name`` from ``<out>/tables/``, built (and saved) if absent or stale."""
    path = folder.parent / "tables" / f"{name}.{storage}.embt"
    expected = nmpc_table_hash(P, MpcSettings())
    try:
        table = Table.load(path, expected_hash=expected)
        if table.storage == storage and table.layout == layout():
            return table
    except (FileNotFoundError, TableFileError):
        pass
    table = build_nmpc_table(P, layout=layout(), storage=storage)
    path.parent.mkdir(parents=True, exist_ok=True)
    table.save(path)
    return table


def _timed(run: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``run`` [s] after one warm-up call."""
    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


@register("table5.3")
def table5_3(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("table5.3", "Time to simulate 0.2 s of a 13 kN step: no controller, explicit MPC, online NMPC (Rust and scipy)")
    duration, target = 0.2, 13e3
    table = cached_table(folder, "compact", error_layout, "i16") if quick else cached_table(folder, "thesis", thesis_layout)
    explicit = ExplicitMpc(table, params=P)

    def closed(controller: embcore.control.ClampForceController) -> Callable[[], object]:
        return lambda: simulate_closed_loop(P, controller, Step(target), duration, control_rate=MPC_RATE)

    # "No controller": the same plant driven open loop by the torque sequence the explicit MPC made.
    torque = closed(explicit)()
    assert isinstance(torque, embcore.control.ClosedLoopResult)
    samples = torque.torque_reference[:: int(round(len(torque.time) / (duration * MPC_RATE)))][: int(round(duration * MPC_RATE))]
    repeats = 10 if quick else 40
    none = _timed(lambda: embcore.simulate_open_loop(P, samples, 1.0 / MPC_RATE, "full"), repeats)
    with_table = _timed(closed(explicit), repeats)
    online = _timed(closed(Nmpc(P)), max(3, repeats // 4))
    settings = MpcSettings()
    previous = [0.0]

    def python_step(sample: dict[str, float]) -> float:
        theta = float(P.motor_angle(min(sample["clamp_force"], P.Fcl_max))) if sample["clamp_force"] > 50.0 else sample["motor_angle"]
        solution = reference_solve(P, settings, target, motor_angle=theta, motor_speed=sample["motor_speed"], previous_torque=previous[0])
        previous[0] = float(solution.torque[0])
        return previous[0]

    def python_loop(seconds: float) -> None:
        plant = embcore._core.Plant(P, "full")
        previous[0], u = 0.0, 0.0
        for _ in range(int(round(seconds * MPC_RATE))):
            u = python_step(plant.sample(u))
            plant.advance(u, 1.0 / MPC_RATE)

    simulated = 0.05 if quick else duration
    start = time.perf_counter()
    python_loop(simulated)
    python = (time.perf_counter() - start) * duration / simulated
    layout = "compact error table (i16)" if quick else "thesis grid (f64)"
    rep.add("no controller [ms]", 104.0, 1e3 * none, "reported", None)
    rep.add(f"explicit MPC, {layout} [ms]", 177.0, 1e3 * with_table, "reported", None)
    rep.add("online NMPC, Rust [ms]", 255e3, 1e3 * online, "reported", None)
    rep.add("online NMPC, scipy SLSQP reference [ms]" + (" (extrapolated from 0.05 s)" if quick else ""), None, 1e3 * python, "reported", None)
    rep.add("explicit MPC / no controller", 177.0 / 104.0, with_table / none, "≤ 1.5", with_table / none <= 1.5)
    rep.add("online NMPC (Rust) / no controller", 255e3 / 104.0, online / none, "reported", None)
    rep.add("online NMPC (Rust): faster than real time (0.2 s / wall)", duration / 255.0, duration / online, "> 1", duration / online > 1.0)
    rep.add("scipy reference: real-time factor", None, duration / python, "reported", None)
    rep.notes.append(
        "Thesis: Simulink ode45 (max step 0.2 ms) on a 2.8 GHz Pentium 4. Ours: the full-order plant (5 kHz current loop) "
        "in Rust; 'no controller' replays the explicit MPC's torque open loop, so both runs integrate the same trajectory. "
        "Absolute times vary with the machine's load; the ratios are the result."
    )
    return rep


def _compare(controller: embcore.control.ClampForceController, start: float, target: float) -> tuple[float, float, float]:
    """Rise time [s], overshoot [-] and the force error at 0.25 s [-] of a step at 250 Hz."""
    r = mpc_step(controller, start, target, duration=0.25)
    rise, over = rise_and_overshoot(r, start, target)
    return rise, over, float((r.clamp_force[-1] - target) / target)


@register("empc.tables")
def empc_tables(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("empc.tables", "Explicit MPC tables against online NMPC in closed loop (2 kN and 20 kN steps, 250 Hz)")
    tables = {"compact error table (i16)": cached_table(folder, "compact", error_layout, "i16")}
    if not quick:
        tables["thesis grid (f64)"] = cached_table(folder, "thesis", thesis_layout)
        tables["same-size error table (f32)"] = cached_table(folder, "same-size", same_size_layout, "f32")
    starts = (START,) if quick else (START, 0.0)
    deviation: dict[tuple[str, float, float], tuple[float, float]] = {}
    for start in starts:
        for target in (2e3, 20e3):
            online = _compare(Nmpc(P), start, target)
            label = f"{start / 1e3:g} → {target / 1e3:g} kN"
            rep.add(f"{label} online NMPC: rise [s] / overshoot", None, f"{online[0]:.4f} / {online[1]:.4f}", "reported", None)
            for name, table in tables.items():
                rise, over, final = _compare(ExplicitMpc(table, params=P), start, target)
                d_rise, d_over = rise / online[0] - 1.0, 100 * (over - online[1])
                deviation[name, start, target] = (d_rise, d_over)
                prefix = f"{label} {name}"
                if name.startswith("compact"):
                    rise_limit = 0.10 if target == 2e3 else 0.02
                    rep.add(f"{prefix}: rise vs NMPC", None, d_rise, f"within ±{rise_limit:.0%}", abs(d_rise) <= rise_limit)
                    if target == 2e3:
                        rep.add(f"{prefix}: overshoot vs NMPC [points]", None, d_over, "within ±5", abs(d_over) <= 5.0)
                    else:
                        rep.add(f"{prefix}: overshoot vs NMPC [points]", None, d_over, "reported", None)
                elif name.startswith("thesis"):
                    if target == 20e3:
                        rep.add(f"{prefix}: rise vs NMPC", 0.01, d_rise, "within ±3 %", abs(d_rise) <= 0.03)
                        rep.add(f"{prefix}: overshoot vs NMPC [points]", None, d_over, "within ±1", abs(d_over) <= 1.0)
                    else:
                        rep.add(f"{prefix}: rise vs NMPC", -0.14, d_rise, "reported (docs/modelling/readings.md#explicit-mpc-grid)", None)
                        rep.add(f"{prefix}: overshoot vs NMPC [points]", 6.0, d_over, "reported (docs/modelling/readings.md#explicit-mpc-grid)", None)
                else:
                    rep.add(f"{prefix}: rise vs NMPC / overshoot [points]", None, f"{d_rise:+.4f} / {d_over:+.2f}", "reported", None)
                shipped = not name.startswith("thesis")
                rep.add(f"{prefix}: force error at 0.25 s", None, final, "within ±1 %" if shipped else "reported", abs(final) <= 0.01 if shipped else None)
    if not quick:
        for start in starts:
            thesis = deviation["thesis grid (f64)", start, 2e3]
            same = deviation["same-size error table (f32)", start, 2e3]
            beats = abs(same[0]) < abs(thesis[0]) and abs(same[1]) < abs(thesis[1])
            rep.add(f"{start / 1e3:g} → 2 kN: same-size error table beats the thesis grid (rise and overshoot)", "yes", f"{same[0]:+.3f}/{same[1]:+.2f} vs {thesis[0]:+.3f}/{thesis[1]:+.2f}", "both smaller", beats)
    for name, table in tables.items():
        rep.add(f"{name}: points / memory [KiB]", None, f"{table.layout.points} / {(table.nbytes + table.axes_nbytes) / 1024:.1f}", "< 256 KiB" if name.startswith("compact") else "reported", (table.nbytes + table.axes_nbytes) < 256 * 1024 if name.startswith("compact") else None)
    compact = tables["compact error table (i16)"].layout.axes[1]
    near = compact.spacing_range()[0]
    rep.add("compact table: force-error axis includes 0, spacing near 0 [N]", None, near, "≤ 100 N", bool(0.0 in compact.knots and near <= 100.0))
    rep.notes.append(
        "The thesis grid is shown for the reproduction, not shipped: its 1 kN force axis leaves a steady offset at 2 kN "
        "(the brake self-locks on the interpolation error). Tables tabulate ΔTm over (Fcl, Fcl − Fcl_r, ω, Tm(k−1)), "
        f"torque knots {HOLD_TORQUE_KNOTS} for the compact table."
    )
    return rep


@register("empc.memory")
def empc_memory(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("empc.memory", "Explicit MPC: closed-loop rise time and overshoot against table memory")
    variants: dict[str, tuple[Callable[[], TableLayout], tuple[Storage, ...]]] = {"compact": (error_layout, ("f64", "f32", "i16"))}
    if not quick:
        base = error_layout()
        c, e, w, t = base.axes
        variants |= {
            "thesis": (thesis_layout, ("f64", "f32", "i16")),
            "same-size": (same_size_layout, ("f32",)),
            "coarse-force": (lambda: error_layout(clamp_force=Axis.graded(0.0, 33e3, 8, 1000.0)), ("i16",)),
            "coarse-error": (lambda: error_layout(force_error=Axis.dense_near_zero(-30e3, 30e3, 15, 10.0)), ("i16",)),
            "coarse-speed": (lambda: error_layout(motor_speed=Axis.dense_near_zero(-330.0, 330.0, 13, 10.0)), ("i16",)),
            "coarse-torque": (lambda: error_layout(previous_torque=Axis.uniform(-3.0, 3.0, 7)), ("i16",)),
            "error-50N": (lambda: error_layout(force_error=Axis.dense_near_zero(-30e3, 30e3, 25, 50.0)), ("i16",)),
        }
    online = {target: _compare(Nmpc(P), START, target) for target in (2e3, 20e3)}
    points: list[tuple[str, list[float]]] = []
    for name, (layout, storages) in variants.items():
        f64 = cached_table(folder, name, layout, storages[0]) if storages[0] != "f64" else cached_table(folder, name, layout)
        for storage in storages:
            table = f64.with_storage(storage)
            kib = (table.nbytes + table.axes_nbytes) / 1024
            row = [kib]
            for target in (2e3, 20e3):
                rise, over, final = _compare(ExplicitMpc(table, params=P), START, target)
                row += [rise / online[target][0] - 1.0, 100 * (over - online[target][1]), final]
            points.append((f"{name} {storage}", row))
            rep.add(
                f"{name} ({table.layout.points} points) {storage}: KiB | 2 kN rise dev / overshoot dev [pt] / final | 20 kN same",
                None,
                f"{kib:.1f} | {row[1]:+.3f} / {row[2]:+.2f} / {row[3]:+.4f} | {row[4]:+.3f} / {row[5]:+.2f} / {row[6]:+.4f}",
                "reported",
                None,
            )
    rows = dict(points)
    same = all(abs(rows["compact i16"][k] - rows["compact f64"][k]) < 0.005 for k in (1, 4))
    rep.add("compact table: i16 storage changes the rise time by < 0.5 % (against f64)", None, "yes" if same else "no", "< 0.5 %", same)
    with figure(folder, "empc.memory.png", rep) as fig:
        a, b = fig.subplots(1, 2, sharex=True)
        for label, (kib, r2, _, _, r20, *_) in points:
            a.semilogx(kib, 100 * r2, "o")
            a.annotate(label, (kib, 100 * r2), fontsize=6)
            b.semilogx(kib, 100 * r20, "o")
            b.annotate(label, (kib, 100 * r20), fontsize=6)
        a.axvline(256, color="k", ls=":")
        b.axvline(256, color="k", ls=":")
        a.set_title("0.4 → 2 kN")
        b.set_title("0.4 → 20 kN")
        a.set_ylabel("rise time vs online NMPC [%]")
        a.set_xlabel("table memory [KiB]")
        b.set_xlabel("table memory [KiB]")
    return rep
