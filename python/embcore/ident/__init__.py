"""Rapid parameter identification (Ch. 4). So far: the identification model with its
sensitivities, the Fisher information and the output-error method; experiment design, the
prediction-error method and the classic procedure are still to come (issue 5)."""

from __future__ import annotations

from .model import IDENTIFIED, IdentificationRun, fisher_information, simulate_identification_model
from .oem import OemResult, estimate_oem

__all__ = [
    "IDENTIFIED",
    "IdentificationRun",
    "OemResult",
    "estimate_oem",
    "fisher_information",
    "simulate_identification_model",
]
