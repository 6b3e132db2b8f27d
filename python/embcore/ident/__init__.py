"""Rapid parameter identification (Ch. 4). So far: the identification model with its
sensitivities and the Fisher information; experiment design and the OEM/PEM estimators are
still to come (issue 5)."""

from __future__ import annotations

from .model import IDENTIFIED, IdentificationRun, fisher_information, simulate_identification_model

__all__ = ["IDENTIFIED", "IdentificationRun", "fisher_information", "simulate_identification_model"]
