"""Studies for :func:`~embcore.batch.run_batch`: fleets of simulated brakes and sweeps.

- :class:`StepStudy`: Monte Carlo over manufacturing spread — each unit's Table 4.3 parameters
  scaled by random factors (:class:`ManufacturingSpread`), a clamp-force step under the NTOC tuned
  on the nominal brake, with seeded sensor noise; step figures per unit.
- :class:`SweepStudy`: a robustness sweep — one parameter scaled over a grid, the same step.
- :class:`EndOfLineStudy`: end-of-line identification of N units — the designed experiment run
  on each unit (:func:`embcore.ident.run_experiment`) and identified by OEM or PEM
  (:func:`~embcore.ident.estimate_oem`, :func:`~embcore.ident.estimate_pem`); estimate and
  error per parameter.
- :class:`ScenarioStudy`: many scenario files (closed-loop or drive cycle), run without logs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from embcore.errors import InputError
from embcore.params import Params

from .engine import Row

__all__ = ["EndOfLineStudy", "ManufacturingSpread", "ScenarioStudy", "StepStudy", "SweepStudy"]

STIFFNESS = ("k1", "k2")
FRICTION = ("TC", "Ts0", "Tv", "mu_s")
MOTOR = ("Kt", "Rm")


def _u64(seeds: np.random.SeedSequence) -> int:
    return int(seeds.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class ManufacturingSpread:
    """Relative standard deviations of a unit's parameters around the base set (normal factors,
    truncated at ±3σ): one common factor for the calliper stiffness (k1, k2), independent ones
    for the friction parameters (TC, Ts0, Tv, mu_s) and for the motor (Kt, Rm)."""

    stiffness: float = 0.05
    friction: float = 0.10
    motor: float = 0.02

    def sample(self, base: Params, rng: np.random.Generator) -> tuple[Params, dict[str, float]]:
        """A unit: its parameters and the factors drawn, by name."""
        def factor(std: float) -> float:
            return float(1.0 + std * np.clip(rng.standard_normal(), -3.0, 3.0))

        stiffness = factor(self.stiffness)
        factors = {n: stiffness for n in STIFFNESS}
        factors.update({n: factor(self.friction) for n in FRICTION})
        factors.update({n: factor(self.motor) for n in MOTOR})
        return base.replace(**{n: getattr(base, n) * f for n, f in factors.items()}), factors


def _step_figures(plant: Params, target: float, initial: float, duration: float, control_rate: float,
                  force_noise_std: float, seed: int) -> Row:  # fmt: skip
    from embcore import metrics
    from embcore.control import Ntoc, Sensors, Step, simulate_closed_loop

    nominal = Params.optimised()
    x0 = (float(plant.motor_angle(initial)), 0.0)
    run = simulate_closed_loop(
        plant, Ntoc(nominal), Step(target, initial=initial), duration, control_rate=control_rate,
        sensors=Sensors(force_noise_std=force_noise_std, seed=seed), x0=x0,
    )  # fmt: skip
    m = metrics.step_metrics(run.time, run.clamp_force, initial, target, voltage=run.voltage, current=run.current,
                             motor_speed=run.motor_speed, torque=run.torque_reference)  # fmt: skip
    return {
        "rise_time": m.rise_time,
        "overshoot": m.overshoot,
        "settling_time": m.settling_time,
        "steady_state_error": m.steady_state_error,
        "energy": m.energy,
        "peak_speed": m.peak_speed,
        "final_force": float(run.clamp_force[-1]),
    }


@dataclass(frozen=True)
class StepStudy:
    """Monte Carlo: ``units`` brakes with :class:`ManufacturingSpread`, a step from ``initial`` to
    ``target`` [N] for ``duration`` [s] under the nominal NTOC at ``control_rate`` [Hz], load-cell
    noise ``force_noise_std`` [N]. Row: the factors drawn (``scale_<name>``) and the step figures."""

    units: int = 200
    seed: int = 0
    spread: ManufacturingSpread = field(default_factory=ManufacturingSpread)
    target: float = 20e3
    initial: float = 400.0
    duration: float = 0.25
    control_rate: float = 1000.0
    force_noise_std: float = 20.0
    name: str = "monte-carlo"

    @property
    def size(self) -> int:
        return self.units

    def run(self, index: int, seeds: np.random.SeedSequence) -> Row:
        """Sample unit ``index`` from the spread, run its step responses and return its figures."""
        unit_seeds, noise_seeds = seeds.spawn(2)
        plant, factors = self.spread.sample(Params.optimised(), np.random.default_rng(unit_seeds))
        row: Row = {f"scale_{n}": f for n, f in factors.items()}
        row.update(_step_figures(plant, self.target, self.initial, self.duration, self.control_rate,
                                 self.force_noise_std, _u64(noise_seeds)))  # fmt: skip
        return row


@dataclass(frozen=True)
class SweepStudy:
    """Robustness sweep: parameter ``parameter`` of Table 4.3 × each of ``scales``, the step of
    :class:`StepStudy` (seeded noise per point). Row: ``scale`` and the step figures."""

    parameter: str = "k2"
    scales: tuple[float, ...] = (0.8, 0.9, 1.0, 1.25, 1.5)
    seed: int = 0
    target: float = 20e3
    initial: float = 400.0
    duration: float = 0.25
    control_rate: float = 1000.0
    force_noise_std: float = 20.0
    name: str = "sweep"

    @property
    def size(self) -> int:
        return len(self.scales)

    def run(self, index: int, seeds: np.random.SeedSequence) -> Row:
        """Run the step responses with the parameter scaled by the ``index``-th factor."""
        base = Params.optimised()
        if not hasattr(base, self.parameter):
            raise InputError(f"input `parameter` = {self.parameter!r} is not a Params field")
        scale = float(self.scales[index])
        plant = base.replace(**{self.parameter: getattr(base, self.parameter) * scale})
        row: Row = {"scale": scale}
        row.update(_step_figures(plant, self.target, self.initial, self.duration, self.control_rate,
                                 self.force_noise_std, _u64(seeds)))  # fmt: skip
        return row


@dataclass(frozen=True)
class EndOfLineStudy:
    """End-of-line identification of ``units`` brakes with :class:`ManufacturingSpread` around
    Table 4.3: the force reference ``reference`` [N, one sample per ms] tracked on each unit with
    seeded sensor noise, then OEM or PEM from Table 3.1. Row: for each identified parameter the
    unit's true p̄, the estimate and its relative error (``true_<p>``, ``p_bar_<p>``, ``error_<p>``),
    and the parameters that ended on a bound. Build the D-optimal reference with
    :meth:`designed_reference`."""

    reference: tuple[float, ...]
    units: int = 200
    seed: int = 0
    method: Literal["oem", "pem"] = "oem"
    spread: ManufacturingSpread = field(default_factory=ManufacturingSpread)
    name: str = "end-of-line"

    @staticmethod
    def designed_reference(duration: float = 0.3) -> tuple[float, ...]:
        """The D-optimal experiment of ``duration`` [s] designed on Table 3.1 (Problem 4.1), as a
        force reference (takes a few seconds)."""
        from embcore.ident.design import design_experiment
        from embcore.ident.experiment import designed_force

        design = design_experiment(Params.nominal(), duration, seed=0)
        return tuple(float(v) for v in designed_force(design, Params.nominal()))

    @property
    def size(self) -> int:
        return self.units

    def run(self, index: int, seeds: np.random.SeedSequence) -> Row:
        """Identify unit ``index``: sample it from the spread, run its experiment, fit, and return the estimates."""
        from embcore.ident import IDENTIFIED, estimate_oem, estimate_pem, run_experiment
        from embcore.ident.study import normalised

        unit_seeds, noise_seeds = seeds.spawn(2)
        truth, _ = self.spread.sample(Params.optimised(), np.random.default_rng(unit_seeds))
        experiment = run_experiment(truth, np.asarray(self.reference), seed=_u64(noise_seeds), name=f"unit-{index}")
        fit = estimate_oem if self.method == "oem" else estimate_pem
        with warnings.catch_warnings(record=True) as caught:  # an estimate at a bound is a result here
            warnings.simplefilter("always", RuntimeWarning)
            estimate = fit(experiment.torque, experiment.measurements)
        true_bar = normalised(truth)
        row: Row = {"at_bound": ",".join(estimate.at_bound), "warnings": "; ".join(str(w.message) for w in caught)}
        for name, t, e in zip(IDENTIFIED, true_bar, estimate.p_bar):
            row[f"true_{name}"] = float(t)
            row[f"p_bar_{name}"] = float(e)
            row[f"error_{name}"] = float(e / t - 1.0)
        return row


@dataclass(frozen=True)
class ScenarioStudy:
    """Scenario files (``embcore run`` TOML, closed-loop or drive cycle), each run once without a
    log; item ``i``'s seed replaces the scenario's. Row: the scenario's printed figures."""

    paths: tuple[str, ...]
    seed: int = 0
    name: str = "scenarios"

    @property
    def size(self) -> int:
        return len(self.paths)

    def run(self, index: int, seeds: np.random.SeedSequence) -> Row:
        """Run the ``index``-th scenario file and return its metrics."""
        from dataclasses import replace

        from embcore.drive import is_drive_scenario, load_drive_scenario, run_drive
        from embcore.run import run_scenario
        from embcore.scenario import load_scenario

        path = self.paths[index]
        seed = _u64(seeds)
        row: Row = {"scenario": path}
        if is_drive_scenario(path):
            drive = run_drive(replace(load_drive_scenario(path), seed=seed), log=False, progress=False)
            ev = drive.events
            row.update({"max_speed_error": drive.max_speed_error, "braking_events": ev.height})
            for name in ("torque_rmse", "judder_order1", "brake_energy"):
                values = ev[name].drop_nans().to_numpy()
                row[f"mean_{name}"] = float(np.mean(values)) if values.size else float("nan")
            return row
        result = run_scenario(replace(load_scenario(path), seed=seed), log=False, progress=False)
        row.update(result.figures)
        return row
