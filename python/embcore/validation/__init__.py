"""Validation references in pure Python on scipy, sharing no code with the Rust core.

For tests and benchmarks only: :func:`simulate_full_order_scipy` (:mod:`.plant`) integrates the
full-order plant with ``solve_ivp`` (Radau); :func:`reference_solve` and :func:`reference_cost`
(:mod:`.nmpc`) solve the NMPC's Problem 5.3 with SLSQP. The set-point references the
controllers track are :mod:`embcore.control.reference`.
"""

from __future__ import annotations

from .nmpc import ReferenceSolution, reference_cost, reference_solve
from .plant import ReferenceCurve, simulate_full_order_scipy

__all__ = ["ReferenceCurve", "ReferenceSolution", "reference_cost", "reference_solve", "simulate_full_order_scipy"]
