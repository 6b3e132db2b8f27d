"""Rapid parameter identification (Ch. 4). So far: the identification model with its
sensitivities, the Fisher information, D/A-optimal experiment design (Problem 4.1) and the
output-error method; the prediction-error method and the classic procedure are still to come
(issue 5)."""

from __future__ import annotations

from .design import ExperimentDesign, design_experiment
from .model import IDENTIFIED, IdentificationRun, fisher_information, simulate_identification_model
from .oem import OemResult, estimate_oem

__all__ = [
    "ExperimentDesign",
    "IDENTIFIED",
    "IdentificationRun",
    "OemResult",
    "design_experiment",
    "estimate_oem",
    "fisher_information",
    "simulate_identification_model",
]
