"""Rapid parameter identification (Ch. 4): the identification model with its sensitivities and
the Fisher information, D/A-optimal experiment design (Problem 4.1), experiments on the
full-order simulator, the output-error (Procedure 4.1) and prediction-error (Procedure 4.2)
methods, repetition studies, and the incumbent steady-state Procedure 3.1 for comparison."""

from __future__ import annotations

from collections.abc import Callable

from .classic import ClassicResult, ClassicSchedule, ExperimentTime, classic_procedure, fit_friction_curve
from .compare import StructureComparison, StructureScore, compare_structures
from .design import DesignStudy, ExperimentDesign, design_experiment, design_study
from .experiment import Experiment, SensorNoise, experiment_from_log, experiment_from_recording, model_experiment, run_experiment
from .model import (
    IDENTIFIED,
    IdentificationRun,
    default_nominal,
    fisher_information,
    parameter_names,
    parameter_values,
    simulate_identification_model,
    with_parameter_values,
)
from .ekf import EkfRun, ekf_cost, run_ekf
from .oem import OemResult, estimate_oem, estimate_oem_pooled
from .pem import PemResult, estimate_pem, estimate_pem_pooled
from .study import Identifiability, Study, identifiability, run_study

__all__ = [
    "ClassicResult",
    "ClassicSchedule",
    "DesignStudy",
    "EkfRun",
    "Experiment",
    "ExperimentDesign",
    "ExperimentTime",
    "IDENTIFIED",
    "Identifiability",
    "IdentificationRun",
    "OemResult",
    "PemResult",
    "SensorNoise",
    "StructureComparison",
    "StructureScore",
    "Study",
    "classic_procedure",
    "compare_structures",
    "default_nominal",
    "design_experiment",
    "design_study",
    "ekf_cost",
    "estimate_oem",
    "estimate_oem_pooled",
    "estimate_pem",
    "estimate_pem_pooled",
    "estimators",
    "experiment_from_log",
    "experiment_from_recording",
    "fisher_information",
    "fit_friction_curve",
    "identifiability",
    "model_experiment",
    "parameter_names",
    "parameter_values",
    "run_ekf",
    "run_experiment",
    "run_study",
    "simulate_identification_model",
    "with_parameter_values",
]


def estimators(torque_noise_std: float | None = None) -> dict[str, Callable[[Experiment], OemResult | PemResult]]:
    """The estimators by name, each taking an :class:`Experiment`: OEM, and PEM with Q estimated
    or, given ``torque_noise_std`` (e.g. from :func:`estimate_pem_pooled`), held at it."""

    def pem(e: Experiment) -> PemResult:
        if torque_noise_std is None:
            return estimate_pem(e.torque, e.measurements)
        return estimate_pem(e.torque, e.measurements, torque_noise_std=torque_noise_std, estimate_torque_noise=False)

    return {"oem": lambda e: estimate_oem(e.torque, e.measurements), "pem": pem}
