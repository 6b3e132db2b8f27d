"""Chapter 4 reproductions: optimal experiment design, OEM/PEM studies and validation
(docs/modelling/identification.md#published-results, docs/modelling/readings.md#chapter-4-identification).
The truth is the full-order model with Table 4.3 parameters, estimation starts from Table 3.1.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from embcore.ident import IDENTIFIED, PemResult, estimate_oem, estimate_pem, estimate_pem_pooled, simulate_identification_model
from embcore.ident.design import DesignStudy, ExperimentDesign, design_experiment, design_study
from embcore.ident.experiment import Experiment, SensorNoise, designed_force, run_experiment, step_force
from embcore.ident.replay import draw_replays, replay
from embcore.ident.study import Identifiability, Study, identifiability, normalised, run_study
from embcore.params import Params

from . import Reproduction, register
from .figure import figure

NOMINAL, TRUTH = Params.nominal(), Params.optimised()
P_TRUE = normalised(TRUTH)
#: Table 4.1 (OEM, PEM) and Table 4.2 (non-optimal OEM) means and variances, docs/modelling/identification.md#published-results.
THESIS_OEM = ([0.7985, 0.9015, 1.6624, 0.9298, 2.2158, 1.0508, 0.4261], [0.004162, 0.003235, 0.014324, 0.014876, 0.059713, 0.018334, 0.012167])
THESIS_PEM = ([0.8438, 0.9363, 1.6682, 0.9212, 2.4498, 0.8747, 0.4063], [0.004331, 0.000898, 0.006034, 0.008480, 0.065986, 0.002355, 0.026712])
THESIS_STEP_OEM = [0.8147, 0.8912, 1.6093, 0.9251, 1.6597, 0.9616, 0.3837]
#: Tolerances on mean/truth − 1 by identifiability (issue 5, docs/modelling/readings.md#identifiability); Ts0 is reported only.
TIERS = {"k1": 0.03, "k2": 0.03, "TC": 0.05, "Tv": 0.05, "mu_s": 0.10, "omega_s": 0.15}
STEP_LEVEL = 10e3
OUTPUT_NOISE = (20.0, 1.0)  # N, rad/s: SensorNoise's defaults
INJECTED_TORQUE_NOISE = 0.014  # N·m
VALIDATION_STEP = 12e3


@dataclass(frozen=True)
class Campaign:
    """Everything the Ch. 4 items share: the design, the studies, the identifiability."""

    design: ExperimentDesign
    optimal: Study
    step: Study
    pem: Study
    torque_noise_std: float
    analysis: Identifiability
    runs: int


def _oem(experiment: Experiment) -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return estimate_oem(experiment.torque, experiment.measurements)


@lru_cache(maxsize=2)
def _design(quick: bool) -> ExperimentDesign:
    return design_experiment(NOMINAL, 0.3, seed=0)  # the same design in both: it is the experiment


@lru_cache(maxsize=2)
def _campaign(quick: bool) -> Campaign:
    design = _design(quick)
    runs = 6 if quick else 20
    reference = designed_force(design, NOMINAL)
    # Cramér–Rao bounds of the experiment as run: the torque the controller applied (noise-free).
    clean = run_experiment(TRUTH, reference, noise=SensorNoise(0.0, 0.0, 0.0))
    analysis = identifiability(TRUTH, clean.true_torque)
    optimal = [run_experiment(TRUTH, reference, seed=s, name="optimal") for s in range(runs)]
    step = [run_experiment(TRUTH, step_force(STEP_LEVEL, 0.3), seed=s, name="step") for s in range(runs)]
    oem = run_study(optimal, _oem, name="OEM, optimal", truth=P_TRUE, weak=analysis.weak)  # type: ignore[arg-type]
    oem_step = run_study(step, _oem, name="OEM, 10 kN step", truth=P_TRUE, weak=analysis.weak)  # type: ignore[arg-type]
    # The torque noise is the rig's: estimated once from all records (shared parameters), then
    # held in each record's PEM fit (a per-record Q̂ collapses towards 0, see estimate_pem).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        q = estimate_pem_pooled([(e.torque, e.measurements) for e in optimal], output_noise_std=OUTPUT_NOISE).torque_noise_std

    def pem(e: Experiment) -> PemResult:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return estimate_pem(e.torque, e.measurements, output_noise_std=OUTPUT_NOISE, torque_noise_std=q, estimate_torque_noise=False)

    pem_study = run_study(optimal, pem, name="PEM, optimal", truth=P_TRUE, weak=analysis.weak)
    return Campaign(design, oem, oem_step, pem_study, q, analysis, runs)


@lru_cache(maxsize=2)
def _design_study(quick: bool) -> DesignStudy:
    lengths = (0.1, 0.2, 0.3) if quick else (0.1, 0.14, 0.18, 0.22, 0.26, 0.3, 0.34, 0.4)
    return design_study(NOMINAL, lengths, starts=1 if quick else 2)


def _table(study: Study, thesis: tuple[list[float], list[float]] | list[float]) -> list[str]:
    means, variances = (thesis if isinstance(thesis, tuple) else (thesis, [float("nan")] * 7))
    lines = ["| parameter | truth (T4.3/T3.1) | mean | variance | thesis mean | thesis variance | runs at bound |", "|---|---|---|---|---|---|---|"]
    summary = study.summary()
    for i, name in enumerate(IDENTIFIED):
        weak = " (weak)" if name in study.weak else ""
        thesis_variance = "—" if np.isnan(variances[i]) else f"{variances[i]:.3g}"
        lines.append(f"| {name}{weak} | {P_TRUE[i]:.4f} | {study.mean[i]:.4f} | {study.variance[i]:.3g} | {means[i]} | {thesis_variance} | {summary['runs_at_bound'][i]} |")
    return lines


def _tiers(rep: Reproduction, study: Study, label: str) -> None:
    relative = study.mean / P_TRUE - 1
    for i, name in enumerate(IDENTIFIED):
        if name in TIERS:
            rep.add(f"{label} {name} mean vs truth [%]", None, 100 * relative[i], f"±{100 * TIERS[name]:.0f} %", abs(relative[i]) < TIERS[name])
        else:
            rep.add(f"{label} {name} mean vs truth [%] (weak)", None, 100 * relative[i], "reported", None)


@register("fig4.1")
def fig4_1(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig4.1", "D-optimal trajectories for experiment lengths 0.1–0.4 s (Problem 4.1)")
    study = _design_study(quick)
    with figure(folder, "fig4.1.png", rep) as fig:
        axes = fig.subplots(3, 1, sharex=True)
        for length, d in zip(study.lengths, study.designs["D"]):
            run = simulate_identification_model(NOMINAL, d.torque)
            t = np.arange(run.outputs.shape[0]) * 1e-3
            axes[0].plot(t, run.outputs[:, 0] * 10, label=f"{length:.2f} s")
            axes[1].plot(t, run.outputs[:, 1] * 100)
            axes[2].step(t[:-1], d.torque, where="post")
        axes[0].set_ylabel("Fcl [kN]")
        axes[1].set_ylabel("ω [rad/s]")
        axes[2].set_ylabel("Tm [N·m]")
        axes[2].set_xlabel("time [s]")
        axes[0].legend(fontsize=7, ncol=4)
    d = study.designs["D"][list(np.round(study.lengths, 3)).index(0.3)]
    rep.add("0.3 s design: peak clamp force [kN]", 23.0, d.peak_force / 1e3, "reported (docs/modelling/readings.md#shape-of-the-optimal-experiment: not robust)", None,
            erratum="the design's peak force depends on R and on local optima within ≈ 1.2 in −log det M (docs/modelling/readings.md#shape-of-the-optimal-experiment)")
    worst = max(x.constraint_violation for ds in study.designs.values() for x in ds)
    rep.add("largest constraint violation [%]", None, 100 * worst, "≤ 1 %", worst <= 0.01)
    return rep


@register("fig4.2")
def fig4_2(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig4.2", "D- and A-criteria of the optimal designs against experiment length")
    study = _design_study(quick)
    with figure(folder, "fig4.2.png", rep) as fig:
        left = fig.subplots()
        left.plot(study.lengths, study.values("D"), "o-", label="D: −log det M")
        left.set_xlabel("experiment length [s]")
        left.set_ylabel("−log det M")
        right = left.twinx()
        right.semilogy(study.lengths, study.values("A"), "s--", color="C1", label="A: trace M⁻¹")
        right.set_ylabel("trace M⁻¹")
        fig.legend(loc="upper right")
    for c in ("D", "A"):
        v = study.values(c)
        rep.add(f"{c}-criterion never worse with length", "monotone", "monotone" if np.all(np.diff(v) <= 1e-9) else "not monotone", "warm start", bool(np.all(np.diff(v) <= 1e-9)))
        rep.add(f"{c}-criterion knee [s]", 0.18, study.knee(c), "reported (Kneedle rule)", None)
    rep.notes.append(f"Lengths {', '.join(f'{x:.2f}' for x in study.lengths)} s; designed on the Table 3.1 model, R = diag(20 N, 1 rad/s)².")
    return rep


@register("table4.1")
def table4_1(folder: Path, quick: bool) -> Reproduction:
    c = _campaign(quick)
    rep = Reproduction("table4.1", f"OEM and PEM on {c.runs} experiments of the optimal design, full-order truth")
    _tiers(rep, c.optimal, "OEM")
    _tiers(rep, c.pem, "PEM")
    ratio = c.torque_noise_std / INJECTED_TORQUE_NOISE
    rep.add("PEM torque-noise std √Q [N·m] (pooled over the runs)", 0.0142, c.torque_noise_std, "within 1.5× of the injected 0.014", 1 / 1.5 < ratio < 1.5)
    # How weak Ts0 is depends on the design (> 15 % with poorer local optima): that it is the
    # least determined holds for any good one.
    least = IDENTIFIED[int(np.argmax(c.analysis.relative_bound))]
    rep.add("Ts0 least determined (Cramér–Rao std / value) [%]", None, 100 * c.analysis.relative_bound[3], "largest of the seven (weak if > 15 %)", least == "Ts0")
    rep.add("weakest direction of M led by", "Ts0/mu_s", ", ".join(c.analysis.dominant(2)), "Ts0 first", c.analysis.dominant(1) == ["Ts0"])
    rep.add("OEM / PEM seconds per fit", None, f"{c.optimal.seconds / c.runs:.2f} / {c.pem.seconds / c.runs:.2f}", "reported (thesis: PEM ≈ 10× OEM)", None)
    rep.notes += ["## OEM", "", *_table(c.optimal, THESIS_OEM), "", "## PEM", "", *_table(c.pem, THESIS_PEM)]
    rep.notes.append("\nThe thesis' means are its hardware's; ours are judged against the simulated truth (Table 4.3).")
    import polars as pl

    tables = [s.to_polars().with_columns(method=pl.lit(m)) for s, m in ((c.optimal, "OEM"), (c.pem, "PEM"))]
    (folder / "estimates.csv").write_text(pl.concat(tables).write_csv())
    rep.files.append("estimates.csv")
    return rep


@register("table4.2")
def table4_2(folder: Path, quick: bool) -> Reproduction:
    c = _campaign(quick)
    rep = Reproduction("table4.2", f"OEM on {c.runs} experiments of a {STEP_LEVEL / 1e3:.0f} kN step of equal length")
    a, b = c.optimal, c.step
    rep.add("log det empirical covariance: optimal vs step", None, f"{a.log_det_covariance():.1f} vs {b.log_det_covariance():.1f}", "optimal lower", a.log_det_covariance() < b.log_det_covariance())
    rep.add("sum of variances (not weak): optimal vs step", None, f"{a.sum_of_variances():.3g} vs {b.sum_of_variances():.3g}", "optimal lower", a.sum_of_variances() < b.sum_of_variances())
    rep.add("step fits with a parameter at a bound", None, float(sum(map(bool, b.at_bound))), "reported", None)
    rep.notes += _table(b, THESIS_STEP_OEM)
    rep.notes.append("\nThe thesis' quoted sums of variances (0.0048/0.0039/0.0073) are not the sums of its tables (docs/modelling/readings.md#sums-of-variances).")
    return rep


def _validation_runs() -> dict[str, Experiment]:
    t = np.arange(401) * 1e-3
    references = {
        "step": np.where(t >= 0.02, VALIDATION_STEP, 0.0),
        "sine": np.where(t >= 0.02, 10e3 + 6e3 * np.sin(2 * np.pi * 5.0 * (t - 0.02)), 0.0),
    }
    return {k: run_experiment(TRUTH, v, seed=1000 + i, name=k) for i, (k, v) in enumerate(references.items())}


def _mean_params(study: Study) -> Params:
    return NOMINAL.replace(**{n: float(study.mean[i] * getattr(NOMINAL, n)) for i, n in enumerate(IDENTIFIED)})


def _validate(rep: Reproduction, folder: Path, quick: bool, which: str) -> dict[str, float]:
    c = _campaign(quick)
    experiment = _validation_runs()[which]
    sets = {"Table 3.1": NOMINAL, "estimated (OEM mean)": _mean_params(c.optimal), "estimated (PEM mean)": _mean_params(c.pem), "Table 4.3 (truth)": TRUTH}
    x0 = (float(TRUTH.motor_angle(max(experiment.measurements[0, 0], 0.0))), float(experiment.measurements[0, 1]))
    replays = {name: replay(experiment, p, name=name, x0=x0) for name, p in sets.items()}
    rmse = {name: r.rmse_force for name, r in replays.items()}
    with figure(folder, f"{rep.id}.png", rep) as fig:
        draw_replays(fig.subplots(2, 1, sharex=True), experiment, list(replays.values()))
    for name, value in rmse.items():
        rep.add(f"clamp-force RMSE, {name} [N]", None, value, "reported", None)
    for method in ("OEM", "PEM"):
        ratio = rmse[f"estimated ({method} mean)"] / rmse["Table 3.1"]
        rep.add(f"RMSE ratio estimated ({method}) / Table 3.1", None, ratio, "< 1", ratio < 1)
    rep.notes.append("Each model is driven open loop by the measured torque from the measured initial state, as in the thesis.")
    return rmse


@register("fig4.6")
def fig4_6(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig4.6", "Validation on an independent 12 kN step: Table 3.1, estimated and true parameters")
    _validate(rep, folder, quick, "step")
    return rep


@register("fig4.7")
def fig4_7(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig4.7", "Validation on a sinusoidal trajectory (10 ± 6 kN at 5 Hz)")
    _validate(rep, folder, quick, "sine")
    return rep


@register("table4.3")
def table4_3(folder: Path, quick: bool) -> Reproduction:
    c = _campaign(quick)
    rep = Reproduction("table4.3", "The optimised parameter set: estimated (PEM mean × Table 3.1, as the thesis) against Table 4.3")
    for i, name in enumerate(IDENTIFIED):
        value = c.pem.mean[i] * getattr(NOMINAL, name)
        rep.add(f"{name}", float(getattr(TRUTH, name)), float(value), "reported", None)
    rmse = _validate(rep, folder, quick, "sine")
    _against_classic(rep, c, quick)
    rep.notes.append(f"Validation on the sinusoidal run: clamp-force RMSE {rmse['estimated (PEM mean)']:.0f} N (PEM estimate) vs {rmse['Table 3.1']:.0f} N (Table 3.1).")
    return rep


def _against_classic(rep: Reproduction, c: Campaign, quick: bool) -> None:
    """Nine hours of steady-state tests (Procedure 3.1) against the rapid transient experiment."""
    from embcore.ident.classic import classic_procedure

    classic = classic_procedure(TRUTH, quick=quick, seed=0, progress=False)
    rep.add("Procedure 3.1 experiment time [h]" + (" (quick schedule)" if quick else ""), 9.0, classic.total_duration / 3600, "reported", None)
    rep.add("rapid experiment time, one record [s]", 60.0, 0.3, "reported (the thesis quotes one minute of data)", None)
    single = np.sqrt(np.mean((c.pem.estimates / P_TRUE - 1) ** 2, axis=0))  # RMS error of one rapid fit
    for i, name in enumerate(IDENTIFIED):
        rep.add(f"{name}: |error| of Procedure 3.1 / RMS error of one rapid PEM fit [%]", None,
                f"{100 * abs(classic.relative_error[i]):.2f} / {100 * single[i]:.2f}", "reported", None)  # fmt: skip
    rep.notes.append("Procedure 3.1 on this simulator meets its own model structure exactly, so it is near-exact here; "
                     "on hardware (temperature, hysteresis, cogging) it was not (Table 3.1 vs 4.3).")  # fmt: skip


@register("fig4.9")
def fig4_9(folder: Path, quick: bool) -> Reproduction:
    c = _campaign(quick)
    rep = Reproduction("fig4.9", "Normalised estimates from the non-optimal (10 kN step) experiments beside the optimal ones")
    with figure(folder, "fig4.9.png", rep) as fig:
        ax = fig.subplots()
        for k, (study, colour) in enumerate(((c.optimal, "C0"), (c.step, "C3"))):
            for i in range(7):
                ax.scatter(np.full(study.estimates.shape[0], i + 0.15 * (2 * k - 1)), study.estimates[:, i] / P_TRUE[i], s=9, color=colour, label=study.name if i == 0 else None)
        ax.set_xticks(range(7), list(IDENTIFIED))
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.set_ylabel("estimate / truth")
        ax.set_ylim(0, 3)
        ax.legend()
    ratios = np.sqrt(c.step.variance / c.optimal.variance)
    for i, name in enumerate(IDENTIFIED):
        rep.add(f"{name} spread, step / optimal", None, float(ratios[i]), "reported", None)
    median = float(np.median([r for r, n in zip(ratios, IDENTIFIED) if n not in c.optimal.weak]))
    rep.add("median spread ratio, parameters not weak", None, median, "> 1 (the step is worse)", median > 1)
    return rep
