"""BLAS threads: a limit for runs of many small dense problems (threadpoolctl)."""

from __future__ import annotations

import contextlib


@contextlib.contextmanager
def limit_blas_threads(n: int | None):
    """Run with at most ``n`` BLAS threads, restored afterwards (``None``: unchanged).

    The paper's dense problems are small (at most a few hundred unknowns); threaded BLAS gains
    little on them and, on a machine whose cores are busy, spinning BLAS threads made the run
    2-3x slower (docs/performance.md). The solver backend ``auto`` picks is loaded first: CHOLMOD
    brings the system's OpenBLAS, which a later import would leave unlimited.
    """
    if n is None:
        yield
        return
    import numpy  # noqa: F401  -- load the BLAS libraries first
    import scipy.linalg  # noqa: F401

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        # a dependency, but an install without its dependencies (the system Python of an MPI
        # set-up, `pip install --no-deps`) may lack it: the BLAS keeps its own threads
        yield
        return

    from . import preload

    preload()
    with threadpool_limits(limits=n, user_api="blas"):
        yield
