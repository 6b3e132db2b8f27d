"""The figure every reproduction draws: a matplotlib figure saved as a PNG in its folder."""

from __future__ import annotations

from pathlib import Path

from . import Reproduction

__all__ = ["figure"]


def figure(folder: Path, name: str, rep: Reproduction):  # type: ignore[no-untyped-def]
    """A context manager giving an 8×5 in figure; on exit it is laid out, saved as
    ``folder/name`` (110 dpi) and closed, and ``name`` is added to ``rep.files``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    class Saver:
        def __enter__(self):  # type: ignore[no-untyped-def]
            self.fig = plt.figure(figsize=(8, 5))
            return self.fig

        def __exit__(self, *exc: object) -> None:
            self.fig.tight_layout()
            self.fig.savefig(folder / name, dpi=110)
            plt.close(self.fig)
            rep.files.append(name)

    return Saver()
