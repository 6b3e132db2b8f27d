"""The sensors of the clamp-force loop: load cell and motor-speed measurement."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Sensors"]


@dataclass(frozen=True)
class Sensors:
    """Sensor models.

    Attributes
    ----------
    force_noise_std : float
        Load-cell noise std [N].
    force_quantum : float
        Load-cell quantisation step [N]; 0 for none.
    counts_per_revolution : float, optional
        Encoder resolution; the speed is then the differentiated quantised position over the
        force-loop period, as on the hardware. None: ideal speed.
    speed_noise_std : float
        Additive speed-noise std [rad/s].
    seed : int
        Seed of the noise stream: the same seed gives the same run.
    """

    force_noise_std: float = 0.0
    force_quantum: float = 0.0
    counts_per_revolution: float | None = None
    speed_noise_std: float = 0.0
    seed: int = 0
