"""Shared helpers for the benchmark scripts: single-threaded BLAS, timing, environment header."""

from __future__ import annotations

import os

# measure per core: keep BLAS on one thread (must be set before numpy is imported)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402


def best_time(fn: Callable[[], object], *, repeat: int = 5, number: int = 1) -> float:
    """Best wall time of ``number`` calls [s], over ``repeat`` rounds (after one warm-up call)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def header(title: str) -> None:
    """Print the benchmark title with versions and CPU."""
    import pinocchio
    import scipy

    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    print(f"# {title}")
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"pinocchio {pinocchio.__version__}; {cpu} ({platform.machine()}), "
          f"BLAS threads {os.environ.get('OPENBLAS_NUM_THREADS')}")
