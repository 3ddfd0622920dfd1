"""Sparse factorization backends behind one small interface.

``factorize(A, backend="auto")`` returns a callable ``solve(b)`` for a
symmetric matrix ``A`` (``b`` of shape ``(n,)`` or ``(n, k)``); the
factorization is done once and reused by every call of ``solve``.

Backends (``BACKENDS``):

``scipy``
    SciPy's SuperLU with a symmetric ordering (``MMD_AT_PLUS_A``, no
    pivoting, symmetric mode): always installed, any nonsingular matrix.
``cholmod``
    CHOLMOD through scikit-sparse (``pip install "scikit-sparse<0.5"`` after
    ``apt-get install libsuitesparse-dev``): supernodal Cholesky.
``cholespy``
    CHOLMOD as bundled by the cholespy wheel.
``pardiso``
    Intel MKL PARDISO through pypardiso (symmetric positive definite mode,
    upper triangle only).
``slepc``
    PETSc's MUMPS Cholesky through petsc4py (serial here; under ``mpiexec``
    :mod:`flexplate.solvers.slepc` distributes assembly and the eigensolve).
``auto``
    The best installed: cholmod, pardiso, cholespy, then scipy. The Cholesky
    backends need a positive definite matrix; when one reports that it is
    not (an indefinite tangent past a limit point), ``auto`` falls back to
    SuperLU, while an explicitly named backend raises
    :class:`NotPositiveDefiniteError`. Likewise an unsymmetric matrix (relative
    asymmetry above ``SYMMETRY_RTOL``: follower loads, a gyroscopic dynamic step)
    goes to SuperLU under ``auto`` and raises :class:`NotSymmetricError` with a
    named Cholesky backend, which would otherwise read one triangle only. The
    Newton solvers pass ``symmetrize_below``: a named Cholesky backend then
    factorizes the symmetric part of a tangent whose asymmetry is at most that
    (the rotation-vector DKT tangent away from equilibrium, relative 1e-7), which
    Newton's iteration tolerates (it converges to the same state).

``resolve(backend)`` names the backend ``auto`` would use; ``installed()``
lists the installed ones; ``set_default(backend)`` makes ``auto`` mean that
backend in this process (the command line's ``--solver``).
"""

from __future__ import annotations

import functools
import importlib.util

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import FlexplateError, InputError

BACKENDS = ("auto", "scipy", "cholmod", "cholespy", "pardiso", "slepc")
#: relative asymmetry above which a matrix goes to SuperLU (the Cholesky backends read one triangle)
SYMMETRY_RTOL = 1e-10
#: asymmetry of a Newton tangent below which a named Cholesky backend factorizes its symmetric part
NEWTON_SYMMETRIZE_RTOL = 1e-6
AUTO_ORDER = ("cholmod", "pardiso", "cholespy", "scipy")
CHOLESKY = ("cholmod", "cholespy", "pardiso", "slepc")

_MODULES = {
    "scipy": "scipy.sparse.linalg",
    "cholmod": "sksparse",
    "cholespy": "cholespy",
    "pardiso": "pypardiso",
    "slepc": "petsc4py",
}
_INSTALL = {
    "cholmod": 'apt-get install libsuitesparse-dev libopenblas0-pthread && pip install "scikit-sparse<0.5"',
    "cholespy": "pip install cholespy  (or the extra: 'flexplate[fast]', from a clone '.[fast]')",
    "pardiso": "pip install pypardiso  (x86_64 only; or the extra: 'flexplate[fast]', from a clone '.[fast]')",
    "slepc": "apt-get install python3-petsc4py python3-slepc4py and use /usr/bin/python3 (see README, Faster solvers)",
}


_DEFAULT = {"backend": "auto"}


def set_default(backend: str) -> None:
    """What ``auto`` means from now on in this process (``"auto"``: the best installed)."""
    if backend != "auto":
        resolve(backend)
    _DEFAULT["backend"] = backend


class NotPositiveDefiniteError(FlexplateError):
    """A Cholesky backend found the matrix not positive definite."""


class NotSymmetricError(FlexplateError):
    """A symmetric-only (Cholesky) backend was named for an unsymmetric matrix."""


def asymmetry(A) -> float:
    """``max |A - A^T| / max |A|`` of a sparse matrix (0 for a symmetric one)."""
    D = (A - A.T).tocoo()
    if D.nnz == 0:
        return 0.0
    scale = abs(A).max()
    return float(abs(D.data).max() / scale) if scale > 0 else 0.0


@functools.cache
def _importable(module: str) -> bool:
    # once per process: resolving "auto" asks for every factorization, and a module search
    # (find_spec) costs ~0.2 ms, 5 % of a small energy-momentum step
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def available(backend: str) -> bool:
    """Whether a backend's Python package can be imported here."""
    if backend == "auto":
        return True
    if backend not in _MODULES:
        raise InputError(f"solver backend {backend!r} is not known; allowed: {', '.join(BACKENDS)}")
    if backend == "slepc":
        from .slepc import setup_paths

        setup_paths()
        return _importable("petsc4py") and _importable("slepc4py")
    if backend == "cholmod":
        return _importable("sksparse.cholmod")
    return _importable(_MODULES[backend])


def installed() -> list[str]:
    """Installed backends, best first (``auto`` picks the first)."""
    out = [b for b in AUTO_ORDER if available(b)]
    if available("slepc"):
        out.insert(len(out) - 1, "slepc")
    return out


def resolve(backend: str = "auto") -> str:
    """The concrete backend ``backend`` means here; an error if it is not installed."""
    if backend not in BACKENDS:
        raise InputError(f"solver backend {backend!r} is not known; allowed: {', '.join(BACKENDS)}")
    if backend == "auto":
        if _DEFAULT["backend"] != "auto":
            return resolve(_DEFAULT["backend"])
        return next(b for b in AUTO_ORDER if available(b))
    if not available(backend):
        raise InputError(f"solver backend {backend!r} is not installed here; install it with: {_INSTALL[backend]}")
    return backend


def factorize(A, backend: str = "auto", symmetrize_below: float = 0.0):
    """Factorize a sparse symmetric matrix; return ``solve(b)``.

    Parameters
    ----------
    A : sparse matrix (n, n)
        Symmetric; positive definite for the Cholesky backends.
    backend : str
        One of ``BACKENDS``.
    symmetrize_below : float
        A named Cholesky backend factorizes ``(A + A^T)/2`` instead of refusing a matrix whose
        relative asymmetry is at most this (a Newton tangent: :data:`NEWTON_SYMMETRIZE_RTOL`);
        0: never. ``auto`` keeps SuperLU on the matrix itself.
    """
    name = resolve(backend)
    A = sp.csc_matrix(A)
    explicit = backend != "auto" or _DEFAULT["backend"] != "auto"
    skew = asymmetry(A) if name != "scipy" else 0.0
    if explicit and name in CHOLESKY and SYMMETRY_RTOL < skew <= symmetrize_below:
        A, skew = sp.csc_matrix(0.5 * (A + A.T)), 0.0
    if skew > SYMMETRY_RTOL:
        # a follower load's stiffness, or the Coriolis and convective terms of a dynamic step: the
        # Cholesky backends read one triangle and would solve another system without a word
        if explicit:
            raise NotSymmetricError(f"the matrix is not symmetric (max |A - A^T| = {skew:.2e} max |A|, "
                                    f"e.g. follower loads or a gyroscopic step); the {name} backend factorizes "
                                    "symmetric matrices only; allowed: solver 'scipy' or 'auto' (SuperLU)")
        return _superlu(A)
    if name != "scipy":
        try:
            return _FACTORIZERS[name](A)
        except NotPositiveDefiniteError:
            if explicit:
                raise
    return _superlu(A)


#: the extension module each backend's factorization imports (it loads the backend's BLAS)
_EXTENSIONS = {"cholmod": "sksparse.cholmod", "cholespy": "cholespy", "pardiso": "pypardiso.pardiso_wrapper"}


def preload(backend: str = "auto") -> None:
    """Import ``backend``'s extension now rather than at its first factorization, so that the BLAS it
    brings (CHOLMOD: the system's OpenBLAS) is loaded, e.g. before a BLAS thread limit; an unusable
    optional backend is left for :func:`factorize` to report."""
    module = _EXTENSIONS.get(resolve(backend))
    if module is not None:
        try:
            importlib.import_module(module)
        except Exception:
            pass


# -- the backends ------------------------------------------------------------
def _superlu(A):
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return lu.solve


#: CHOLMOD's symbolic analyses (fill-reducing ordering, supernodes) of the last few sparsity
#: patterns: a time step's iteration matrices, a load path's tangents and a modal shift share one
_CHOLMOD_SYMBOLIC: dict = {}
CHOLMOD_SYMBOLIC_KEEP = 4


def _pattern_key(A) -> tuple:
    """A key of a CSC matrix's sparsity pattern (shape, entries, a CRC of the index arrays)."""
    import zlib

    return (A.shape, A.nnz, zlib.crc32(A.indptr.tobytes()), zlib.crc32(A.indices.tobytes()))


def _cholmod(A):
    from sksparse import cholmod

    A = sp.csc_matrix(A)
    A.sort_indices()
    key = _pattern_key(A)
    try:
        symbolic = _CHOLMOD_SYMBOLIC.pop(key, None)
        if symbolic is None:
            symbolic = cholmod.analyze(A)
        _CHOLMOD_SYMBOLIC[key] = symbolic  # most recent last
        while len(_CHOLMOD_SYMBOLIC) > CHOLMOD_SYMBOLIC_KEEP:
            _CHOLMOD_SYMBOLIC.pop(next(iter(_CHOLMOD_SYMBOLIC)))
        f = symbolic.cholesky(A)  # the numeric factorization on the kept analysis (a new Factor)
    except cholmod.CholmodNotPositiveDefiniteError as exc:
        raise NotPositiveDefiniteError(f"CHOLMOD: the matrix is not positive definite ({exc})") from None
    return f.solve_A


def _cholespy(A):
    import cholespy

    n = A.shape[0]
    L = sp.tril(A, format="csc")
    L.sort_indices()
    try:
        solver = cholespy.CholeskySolverD(
            n, L.indptr.astype(np.int32), L.indices.astype(np.int32), np.ascontiguousarray(L.data),
            cholespy.MatrixType.CSC,
        )
    except ValueError as exc:
        raise NotPositiveDefiniteError(f"cholespy: {exc}") from None

    def solve(b):
        b = np.ascontiguousarray(b, dtype=float)
        x = np.empty_like(b)
        solver.solve(b, x)
        if not np.all(np.isfinite(x)):
            raise NotPositiveDefiniteError("cholespy: the factorization failed (matrix not positive definite)")
        return x

    # a non-positive-definite matrix shows as non-finite solutions: probe once
    solve(np.ones(n))
    return solve


class _Pardiso:
    """MKL PARDISO, real symmetric positive definite (mtype 2), factor kept."""

    def __init__(self, A):
        import ctypes

        from pypardiso.pardiso_wrapper import PyPardisoError, PyPardisoSolver

        self._ct = ctypes
        self._err = PyPardisoError
        U = sp.triu(A, format="csr")
        U.sort_indices()
        self.n = U.shape[0]
        self.data = np.ascontiguousarray(U.data)
        self.ia = (U.indptr + 1).astype(np.int32)
        self.ja = (U.indices + 1).astype(np.int32)
        self.ps = PyPardisoSolver(mtype=2)
        self.ps.set_iparm(1, 2)  # nested dissection (METIS)
        self.ps.set_iparm(34, 0)
        try:
            self._call(12, np.zeros((self.n, 1), order="F"))
        except self._err as exc:
            raise NotPositiveDefiniteError(f"PARDISO: factorization failed ({exc})") from None

    def _call(self, phase, b):
        ct = self._ct
        x = np.zeros_like(b)
        err = ct.c_int32(0)
        i32 = ct.POINTER(ct.c_int32)
        f64 = ct.POINTER(ct.c_double)
        ps = self.ps
        ps._mkl_pardiso(
            ps.pt.ctypes.data_as(ct.POINTER(ps._pt_type[0])), ct.byref(ct.c_int32(1)), ct.byref(ct.c_int32(1)),
            ct.byref(ct.c_int32(ps.mtype)), ct.byref(ct.c_int32(phase)), ct.byref(ct.c_int32(self.n)),
            self.data.ctypes.data_as(f64), self.ia.ctypes.data_as(i32), self.ja.ctypes.data_as(i32),
            ps.perm.ctypes.data_as(i32), ct.byref(ct.c_int32(1 if b.ndim == 1 else b.shape[1])),
            ps.iparm.ctypes.data_as(i32), ct.byref(ct.c_int32(0)), b.ctypes.data_as(f64), x.ctypes.data_as(f64),
            ct.byref(err),
        )
        if err.value != 0:
            raise self._err(err.value)
        return x

    def __call__(self, b):
        b = np.asarray(b, dtype=float)
        return np.ascontiguousarray(self._call(33, np.asfortranarray(b)))

    def __del__(self):
        try:
            self._call(-1, np.zeros((0, 1), order="F"))
        except Exception:
            pass


def _pardiso(A):
    return _Pardiso(A)


def _petsc(A):
    from .slepc import petsc_cholesky

    return petsc_cholesky(A)


_FACTORIZERS = {"cholmod": _cholmod, "cholespy": _cholespy, "pardiso": _pardiso, "slepc": _petsc}


# -- helpers -------------------------------------------------------------------
def factorize_lu(A):
    """LU with partial pivoting of a sparse square matrix that need not be symmetric or definite:
    a saddle point (zero diagonal block), a gyroscopic pencil, a shifted indefinite stiffness;
    return ``solve(b)``. ``RuntimeError`` when the matrix is exactly singular.

    The symmetric backends of :func:`factorize` (Cholesky, SuperLU in symmetric mode with
    diagonal pivots) would fail on a zero diagonal or solve another system; these matrices go
    through here.
    """
    return spla.splu(sp.csc_matrix(A)).solve


def factorize_kkt(S, G, B=None):
    """Factorize the saddle-point matrix ``[[S, G^T], [B, 0]]`` (``S`` (n, n), ``G`` and ``B``
    (m, n) sparse; ``B = G`` unless given: the constraints' Jacobian where it is not the
    reactions' directions, as in a midpoint rule); return ``solve(rhs_dyn, rhs_con) -> (x, y)``
    with ``S x + G^T y = rhs_dyn`` and ``B x = rhs_con``. ``RuntimeError`` when it is singular
    (redundant or conflicting constraints, a mechanism). The matrix is ``solve.matrix``."""
    n = S.shape[0]
    A = sp.bmat([[S, G.T], [G if B is None else B, None]], format="csc")
    lu = factorize_lu(A)

    def solve(rhs_dyn, rhs_con):
        sol = lu(np.concatenate([rhs_dyn, rhs_con]))
        return sol[:n], sol[n:]

    solve.matrix = A  # type: ignore[attr-defined]
    return solve


def as_operator(solve, n: int) -> spla.LinearOperator:
    return spla.LinearOperator((n, n), matvec=solve, matmat=solve, dtype=float)


def eig_dense(K, M):
    """All eigenpairs of a small generalized problem."""
    import scipy.linalg as sla

    Kd = K.toarray() if sp.issparse(K) else np.asarray(K)
    Md = M.toarray() if sp.issparse(M) else np.asarray(M)
    return sla.eigh(0.5 * (Kd + Kd.T), 0.5 * (Md + Md.T))
