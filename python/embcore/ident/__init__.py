"""Rapid parameter identification (Ch. 4): the identification model with its sensitivities and
the Fisher information, D/A-optimal experiment design (Problem 4.1), experiments on the
full-order simulator, the output-error method (Procedure 4.1), repetition studies."""

from __future__ import annotations

from collections.abc import Callable

from .design import DesignStudy, ExperimentDesign, design_experiment, design_study
from .experiment import Experiment, SensorNoise, experiment_from_log, model_experiment, run_experiment
from .model import IDENTIFIED, IdentificationRun, fisher_information, simulate_identification_model
from .oem import OemResult, estimate_oem
from .study import Identifiability, Study, identifiability, run_study

__all__ = [
    "DesignStudy",
    "Experiment",
    "ExperimentDesign",
    "IDENTIFIED",
    "Identifiability",
    "IdentificationRun",
    "OemResult",
    "SensorNoise",
    "Study",
    "design_experiment",
    "design_study",
    "estimate_oem",
    "estimators",
    "experiment_from_log",
    "fisher_information",
    "identifiability",
    "model_experiment",
    "run_experiment",
    "run_study",
    "simulate_identification_model",
]


def estimators() -> dict[str, Callable[[Experiment], OemResult]]:
    """The estimators by name, each taking an :class:`Experiment` with default settings."""
    return {"oem": lambda e: estimate_oem(e.torque, e.measurements)}
