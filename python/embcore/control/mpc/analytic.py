"""A simple analytic ΔTm law for tests and benchmarks (``rust/control/mpc/analytic.rs``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from embcore import _core

__all__ = ["ProportionalLaw"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ProportionalLaw:
    """A simple analytic ΔTm law for tests and benchmarks (not a thesis controller): a
    rate-limited PD torque law with load feed-forward,
    Tm* = clip(kF·(Fcl_r − Fcl) + kL·Fcl − kω·ω, ±Tm_max), ΔTm = clip(Tm* − Tm(k−1), ±ΔTm_max).

    Callable on (m, 4) arrays (numpy) and a :class:`~embcore.control.mpc.table.RustLaw`
    (``build_table`` evaluates it in Rust, ``rust/control/mpc/analytic.rs``).

    Attributes
    ----------
    force_gain : float
        kF [N·m/N].
    load_gain : float
        kL [N·m/N] (the gear ratio N gives the load torque N·Fcl).
    speed_gain : float
        kω [N·m·s/rad].
    max_step : float
        ΔTm_max [N·m].
    torque_limit : float
        Tm_max [N·m].
    """

    force_gain: float = 5e-4
    load_gain: float = 2.63e-5
    speed_gain: float = 0.015
    max_step: float = 3.0
    torque_limit: float = 3.0

    def __call__(self, inputs: FloatArray) -> FloatArray:
        q = np.asarray(inputs, dtype=np.float64)
        target = np.clip(
            self.force_gain * (q[:, 0] - q[:, 1]) + self.load_gain * q[:, 1] - self.speed_gain * q[:, 2],
            -self.torque_limit, self.torque_limit,
        )
        return np.asarray(np.clip(target - q[:, 3], -self.max_step, self.max_step), dtype=np.float64)

    def build_rust(
        self,
        layout: _core.TableLayout,
        *,
        chunk: int,
        threads: int,
        parameter_hash: int,
        settings: dict[str, float | str],
        progress: Callable[[int, int], object] | None,
    ) -> _core.MpcTable:
        """The law as a Rust table builder over ``layout`` (the values are computed in parallel in Rust)."""
        return _core.MpcTable.build_proportional(
            layout, self.force_gain, self.load_gain, self.speed_gain, self.max_step, self.torque_limit,
            chunk=chunk, threads=threads, parameter_hash=parameter_hash, settings=settings, progress=progress,
        )
