"""Sparse factorization backends behind one small interface.

``factorize(A, backend="auto")`` returns a callable ``solve(b)`` for a
symmetric matrix ``A``; the factorization is done once and reused.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError

BACKENDS = ("auto", "scipy")


def factorize(A, backend: str = "auto"):
    """Factorize a sparse symmetric matrix; return ``solve(b)``.

    Parameters
    ----------
    A : sparse matrix (n, n)
    backend : str
        ``"scipy"`` (SuperLU with a symmetric ordering) or ``"auto"``.
    """
    if backend not in BACKENDS:
        raise InputError(f"solver backend {backend!r} is not known; allowed: {', '.join(BACKENDS)}")
    A = sp.csc_matrix(A)
    lu = spla.splu(
        A,
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    return lu.solve


def as_operator(solve, n: int) -> spla.LinearOperator:
    return spla.LinearOperator((n, n), matvec=solve, dtype=float)


def eig_dense(K, M):
    """All eigenpairs of a small generalized problem."""
    import scipy.linalg as sla

    Kd = K.toarray() if sp.issparse(K) else np.asarray(K)
    Md = M.toarray() if sp.issparse(M) else np.asarray(M)
    return sla.eigh(0.5 * (Kd + Kd.T), 0.5 * (Md + Md.T))
