"""Test-suite settings.

scipy's optimisers call BLAS on tiny problems (the NMPC reference solves 2-variable problems
thousands of times); a multi-threaded OpenBLAS then spends milliseconds per call spinning its
threads on a busy machine. One BLAS thread is faster here and changes no result.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
