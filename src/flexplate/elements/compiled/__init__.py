"""Compiled element kernels (Numba) beside the NumPy reference kernels of the elements.

Each module here holds one element's kernel as one function that loops over the cells
(``prange``) and their Gauss points with small fixed-size arrays; the element calls it in
place of its NumPy kernel when :func:`enabled`. The NumPy kernels stay the reference: the
tests check the two equal to 1e-12 relative (tests/test_compiled_kernels.py, tests/test_compiled_dkt.py).

``FLEXPLATE_KERNELS=numpy`` selects the reference path; ``compiled`` the compiled one, when
Numba imports; ``auto`` (the default) the compiled one for calls over ``MIN_CELLS`` cells or more (else the NumPy path, silently: Numba is a dependency, but
a platform without its wheels still runs). The compiled functions are cached on disk
(``cache=True``): the first call of a fresh install compiles (docs/performance.md#compile).
"""

from __future__ import annotations

import contextlib
import os
from functools import cache

from ...errors import InputError

CHOICES = ("auto", "compiled", "numpy")

#: ``auto``: a call over fewer cells (one) runs the NumPy kernel. Loading Numba and its cached
#: kernels costs a process about 0.3 s, the kernel of one cell 0.3 ms in NumPy (a modal analysis
#: of a uniform mesh evaluates one cell per translation class)
MIN_CELLS = 2


_FEW = {"depth": 0}


@contextlib.contextmanager
def few_cells():
    """Within: ``auto`` runs the NumPy kernels whatever the cell count. For the evaluations of a
    handful of cells once (the reference state of a uniform mesh: one cell per translation class,
    two to four for triangles), where loading Numba and its cached kernels (0.3-1 s a process, or
    compiling them on a fresh install) costs more than it saves."""
    _FEW["depth"] += 1
    try:
        yield
    finally:
        _FEW["depth"] -= 1


def enabled(n_cells: int | None = None) -> bool:
    """True when a kernel call over ``n_cells`` cells runs compiled: ``FLEXPLATE_KERNELS`` is
    ``compiled``, or ``auto`` (the default), the call has at least ``MIN_CELLS`` cells (or
    ``n_cells`` is None) and is not inside :func:`few_cells`; and Numba imports."""
    choice = os.environ.get("FLEXPLATE_KERNELS", "auto").strip().lower() or "auto"
    if choice not in CHOICES:
        raise InputError(f"FLEXPLATE_KERNELS = {choice!r} is not allowed; allowed: {', '.join(CHOICES)}")
    if choice == "numpy" or (choice == "auto" and (_FEW["depth"] or (n_cells is not None and n_cells < MIN_CELLS))):
        return False
    return _numba_imports()


@cache
def _numba_imports() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


#: cells per thread below which a kernel call runs on one thread: a thread's share of a
#: parallel loop must outweigh waking it (on 2 cores an 8x8 ANCF mesh, 64 cells, took 1.6x the
#: CPU seconds on two threads than on one)
CELLS_PER_THREAD = 256


def threads_for(n_cells: int) -> int:
    """Threads for a kernel call over ``n_cells`` cells, set as Numba's (``numba.set_num_threads``:
    a parallel loop of fewer ranges than threads still keeps the others busy): one per
    ``CELLS_PER_THREAD`` cells, at most ``NUMBA_NUM_THREADS``."""
    import numba

    k = max(1, min(numba.config.NUMBA_NUM_THREADS, n_cells // CELLS_PER_THREAD))  # type: ignore[attr-defined]
    numba.set_num_threads(k)
    return k


def adders(asm, n_cells: int):
    """``(add_vectors, add_matrices)`` for an assembler ``asm``: compiled when the kernels of
    ``n_cells`` cells are (:func:`enabled`; the same ordered additions, ``compiled.scatter``), else
    the assembler's own (NumPy)."""
    if not enabled(n_cells):
        return asm.add_vectors, asm.add_matrices
    from . import scatter

    return (lambda *x: scatter.add_vectors(asm, *x)), (lambda *x: scatter.add_matrices(asm, *x))
