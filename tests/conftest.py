"""Test-suite settings.

scipy's optimisers call BLAS on tiny problems (the NMPC reference solves 2-variable problems
thousands of times); a multi-threaded OpenBLAS then spends milliseconds per call spinning its
threads on a busy machine. One BLAS thread is faster here and changes no result.

A suite started as a background job (``pytest … &``, ``nohup``) inherits SIGINT as ignored, and
Python then installs no KeyboardInterrupt handler: tests that deliver Ctrl-C use the
``default_sigint`` fixture, and children that must react to it reset it to SIG_DFL before exec.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")


@pytest.fixture
def default_sigint() -> Iterator[None]:
    """SIGINT raises KeyboardInterrupt during the test, whatever the suite inherited."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
