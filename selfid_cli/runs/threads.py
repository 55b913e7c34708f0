"""One BLAS / OpenMP thread for a command: the matrices here are small (tens to hundreds of
points), so threads cost far more than they save (a GP fit on 20 points: 1.1 s with two OpenBLAS
threads, 0.18 s with one), and on a loaded machine idle BLAS threads spinning for work make it
far worse.

``threadpool_limits`` (threadpoolctl) limits the libraries already loaded; scipy's own OpenBLAS
and scikit-learn's OpenMP are loaded later, when a model is first fitted, and read their thread
count from the environment when they load. So both are set: the environment for what loads
later (a value the user set is kept), the limit for what is loaded now.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    from threadpoolctl import threadpool_limits
    for var in THREAD_VARIABLES:
        os.environ.setdefault(var, "1")
    with threadpool_limits(limits=1):
        yield
