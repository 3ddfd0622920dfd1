"""Modal analysis: ``K phi = omega^2 M phi`` on the free coordinates.

Sparse shift-invert Lanczos with a shift below zero, so free plates (a
singular ``K``) work, and so does a singular (semi-definite) ``M``, whose
infinite eigenvalues are dropped; small problems are solved densely. Rigid-body modes
are detected by their vanishing frequency and reported separately; each
elastic mode is classified transverse or in-plane by its shape.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..model import Model
from ..solvers import as_operator, eig_dense, factorize, factorize_lu, resolve
from .static import plate_axes_rigid_motions, rigid_null_combinations

KINDS = ("transverse", "inplane")


@dataclass(frozen=True)
class ModalSettings:
    """Settings of a modal analysis.

    Parameters
    ----------
    n_modes : int
        Elastic modes wanted (of ``kind`` if given).
    kind : str or None
        ``"transverse"``, ``"inplane"`` or None for any.
    shift : float or None
        Shift sigma of shift-invert, in units of the square of the frequency scale (``rigid_tol``);
        default -0.5 (below zero so that a singular K works).
    rigid_tol : float
        Modes with omega below this fraction of the frequency scale are rigid-body modes
        (the scale: ``Section.bending_frequency`` of the plate's extent along its first axis,
        ``Material.membrane_frequency`` for in-plane modes). On fine meshes the
        rounding floor of shift-invert, ``lam ~ eps max_i(K_ii / M_ii)``, grows
        like N^4 and lifts the computed rigid modes above any fixed tolerance
        (3e-4 of the scale at 128 x 128); modes with ``lam < 10 eps max_i(K_ii/M_ii)``
        are therefore rigid too.
    dense_limit : int
        Up to this many free coordinates, solve densely.
    solver : str
        Factorization backend (``flexplate.solvers.BACKENDS``); ``"slepc"``
        runs SLEPc's Krylov-Schur with MUMPS, distributed under ``mpiexec``.
    scale : bool
        Symmetric Jacobi scaling ``S (K - sigma M) S`` with ``S = diag(K - sigma
        M)^-1/2`` before factorizing, so slopes and rotations (O(h) against
        positions) do not degrade the conditioning with refinement; the
        eigenpairs are unchanged (the shapes are scaled back).
    """

    n_modes: int = 10
    kind: str | None = None
    shift: float | None = None
    rigid_tol: float = 1e-4
    dense_limit: int = 200
    solver: str = "auto"
    scale: bool = True

    def __post_init__(self):
        if isinstance(self.n_modes, bool) or not isinstance(self.n_modes, (int, np.integer)) or self.n_modes < 1:
            raise InputError(f"n_modes = {self.n_modes!r} is not allowed; allowed: an integer >= 1")
        if self.kind not in (None,) + KINDS:
            raise InputError(f"kind = {self.kind!r} is not allowed; allowed: transverse, inplane")


@dataclass(frozen=True, eq=False)
class ModalResult:
    """Elastic modes (rigid modes excluded), ascending.

    Attributes
    ----------
    omega : (k,) angular frequencies [rad/s]
    kind : list of "transverse" / "inplane"
    shapes : (n_dofs, k) mode shapes on all coordinates (fixed ones zero), M-orthonormal
    rigid_modes : int
    infinite_modes : int
        Eigenvalues of a singular mass matrix that are infinite (dense solve; dropped,
        not among the modes). The shift-invert Lanczos path never finds them (they map to
        the eigenvalue 0 of the shift-inverted operator).
    """

    omega: np.ndarray
    kind: list
    shapes: np.ndarray
    rigid_modes: int
    dofs: int
    rigid_omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    timings: dict = field(default_factory=dict)
    infinite_modes: int = 0
    #: the model the modes are of (for ``plot``)
    model: Model | None = field(default=None, repr=False, compare=False)

    @property
    def f(self) -> np.ndarray:
        """Frequencies [Hz]."""
        return self.omega / (2 * np.pi)

    def __repr__(self) -> str:
        f = ", ".join(f"{x:.6g}" for x in self.f[:6]) + (", ..." if len(self.f) > 6 else "")
        return (f"ModalResult({len(self.omega)} modes, f = [{f}] Hz, {self.rigid_modes} rigid, "
                f"{self.dofs} free dofs)")

    def plot(self, k: int = 1):
        """Mode ``k`` (1-based) on the plate, a matplotlib ``Figure`` (``post.plots.mode_figure``)."""
        from ..post.plots import mode_figure

        return mode_figure(self.model, self, k)

    def to_dataframe(self):
        """The modes as a pandas ``DataFrame``: mode (1-based), f [Hz], omega [rad/s], kind.
        pandas is optional (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            from ..errors import InputError

            raise InputError("to_dataframe needs the optional package pandas: pip install pandas") from None
        return pd.DataFrame({"mode": np.arange(1, len(self.omega) + 1), "f": self.f, "omega": self.omega,
                             "kind": list(self.kind)}).set_index("mode")


def classify(model: Model, shapes: np.ndarray) -> list[str]:
    """Transverse when the normal translation dominates the in-plane one."""
    el = model.layout
    out = []
    for s in np.atleast_2d(shapes.T):
        u = el.node_translations(s) @ model.mesh.frame  # plate axes
        w2 = np.sum(u[:, 2] ** 2)
        out.append("transverse" if w2 >= np.sum(u[:, :2] ** 2) else "inplane")
    return out


def _rigid_basis(model: Model, M):
    """An orthonormal basis, in the metric P = Z^T M-weighted sense, of the rigid motions
    that the constraints admit, on the free coordinates (None when there are none)."""
    R = plate_axes_rigid_motions(model)
    C = rigid_null_combinations(R, model.fixed_mask)
    if len(C) == 0:
        return None
    Zf = (C @ R)[:, model.free].T  # (n_free, k), components in plate axes like the reduced M
    G = Zf.T @ (M @ Zf)
    w, U = np.linalg.eigh(G)
    keep = w > 1e-12 * max(w.max(), 1e-300)
    if not keep.any():
        return None
    Zm = Zf @ (U[:, keep] / np.sqrt(w[keep]))  # M-orthonormal columns
    return Zm, M


def _rigid_fraction(Z, vec):
    """M-norm fraction of each mode inside the rigid span: |Z^T M v| / |v|_M."""
    Zm, M = Z
    Mv = M @ vec
    proj = Zm.T @ Mv
    norm = np.sqrt(np.maximum(np.einsum("ij,ij->j", vec, Mv), 1e-300))
    return np.linalg.norm(proj, axis=0) / norm


def _reference_omega(model: Model, kind: str) -> float:
    """The frequency scale of the rigid-mode threshold [rad/s]: the section's bending (or
    membrane) frequency over the plate's extent along its first axis."""
    return model.section.frequency_scale(model.mesh.size[0], kind)


def modal(model: Model, settings: ModalSettings = ModalSettings(), q=None, extra_stiffness=None) -> ModalResult:
    """Lowest elastic modes of a model about configuration ``q`` (default: reference).

    The stiffness is the tangent at ``q`` (material plus geometric part), so a
    deformed, stressed equilibrium gives the linearized modes about it;
    ``extra_stiffness`` (global, sparse) is added, e.g. minus the stiffness of
    configuration-dependent loads such as the spin softening of a rotating frame.
    """
    backend = resolve(settings.solver)
    t_start = time.perf_counter()
    c_start = time.process_time()
    timings: dict[str, Any] = {"backend": backend, "assembly": 0.0, "factorization": 0.0, "eigensolve": 0.0, "solve": 0.0, "solves": 0}
    distributed = backend == "slepc" and model.n_free > settings.dense_limit
    if distributed:
        from ..solvers.slepc import ShiftInvert

        extra = None if extra_stiffness is None else model.reduce(sp.csr_matrix(extra_stiffness))
        eigs = ShiftInvert(model, q, scale=settings.scale, extra_stiffness=extra)
        n = eigs.n
    else:
        K, M = model.reduced_matrices(q)
        if extra_stiffness is not None:
            K = (K + model.reduce(sp.csr_matrix(extra_stiffness))).tocsr()
        n = K.shape[0]
        timings["assembly"] = time.perf_counter() - t_start
    if n == 0:
        raise InputError("the model has no free coordinates")
    ref_kind = settings.kind or ("inplane" if model.subproblem == "inplane" else "transverse")
    w_ref = _reference_omega(model, ref_kind)
    sigma = (-0.5 if settings.shift is None else settings.shift) * w_ref**2
    scale = None
    lam_floor = 0.0
    if not distributed:
        dm = M.diagonal()
        ratio = np.abs(K.diagonal()) / np.where(dm > 0, dm, np.inf)
        lam_floor = 10.0 * np.finfo(float).eps * float(ratio.max(initial=0.0))
    else:
        lam_floor = 10.0 * np.finfo(float).eps * eigs.max_diag_ratio
    Z = None if distributed else _rigid_basis(model, M)
    if settings.scale and not distributed:
        d = np.abs(K.diagonal() - sigma * M.diagonal())
        scale = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
        K, M = _scaled(K, scale), _scaled(M, scale)
    want = settings.n_modes
    # the rigid modes the supports admit come first; three more Lanczos vectors than wanted and
    # rigid are enough (a kind filter of a full model, whose other modes interleave, keeps eight)
    n_rigid = 0 if Z is None else Z[0].shape[1]
    filtered = settings.kind is not None and model.subproblem == "full"
    nev = min(n, want + (8 if filtered or distributed else n_rigid + 3))
    n_infinite = 0
    solve = None
    while True:
        if distributed:
            lam, vec = eigs(nev, sigma)
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = nev >= n
        elif n <= settings.dense_limit or nev >= n - 1:
            # shift-invert form M v = mu (K - sigma M) v, lam = sigma + 1/mu: the low
            # eigenvalues come out accurate relative to the shift (not to the largest one),
            # so rigid modes of stiff elements stay below rigid_tol
            mu, vec = eig_dense(M, K - sigma * M)
            # a singular M (e.g. a mass integrated with too few points, docs/ancf.md#quadrature) has
            # mu = 0 up to round-off: infinite eigenvalues, no modes; they are dropped, never reported
            # (finite ones have mu / max mu = -sigma / (lam - sigma), far above the round-off level)
            finite = mu > 100.0 * n * np.finfo(float).eps * max(float(np.abs(mu).max(initial=0.0)), 1e-300)
            n_infinite = int(n - finite.sum())
            mu, vec = mu[finite], vec[:, finite]
            lam = sigma + 1.0 / mu
            vec = vec / np.sqrt(mu)[None, :]
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = True
        else:
            if solve is None:
                t0 = time.perf_counter()
                solve1 = factorize((K - sigma * M).tocsc(), settings.solver)
                timings["factorization"] = time.perf_counter() - t0

                def solve(b, solve1=solve1):
                    t1 = time.perf_counter()
                    x = solve1(b)
                    timings["solve"] += time.perf_counter() - t1
                    timings["solves"] += 1 if np.ndim(b) == 1 else np.shape(b)[1]
                    return x

            t0 = time.perf_counter()
            lam, vec = spla.eigsh(K, k=nev, M=M, sigma=sigma, which="LM", OPinv=as_operator(solve, n), tol=0)
            timings["eigensolve"] += time.perf_counter() - t0
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = False
        if scale is not None:
            vec = scale[:, None] * vec
        omega = np.sqrt(np.abs(lam))
        rigid = (omega < settings.rigid_tol * w_ref) | (np.abs(lam) < lam_floor)
        if Z is not None:
            # a mode in the span of the admissible rigid motions is rigid whatever
            # round-off did to its eigenvalue (large free plates)
            rigid |= _rigid_fraction(Z, vec) > 0.9
        shapes = model.expand(vec)
        kinds = classify(model, shapes)
        elastic = [i for i in np.nonzero(~rigid)[0] if settings.kind is None or kinds[i] == settings.kind]
        if len(elastic) >= want or complete:
            break
        nev = min(n, 2 * nev)
    sel = np.array(elastic[:want], dtype=int)
    om = omega[sel]
    kinds_sel = [kinds[i] for i in sel]
    if distributed:
        timings.update({k: eigs.timings[k] for k in ("assembly", "factorization", "eigensolve")})
    timings["total"] = time.perf_counter() - t_start
    timings["cpu"] = time.process_time() - c_start
    return ModalResult(
        omega=om,
        kind=kinds_sel,
        shapes=shapes[:, sel],
        rigid_modes=int(rigid.sum()),
        dofs=n,
        rigid_omega=omega[rigid],
        timings=timings,
        infinite_modes=n_infinite,
        model=model,
    )


def _scaled(A, s):
    """``diag(s) A diag(s)`` of a CSR/CSC matrix, in place of a copy of its data."""
    A = sp.csr_matrix(A)
    data = A.data * s[A.indices]
    data *= np.repeat(s, np.diff(A.indptr))
    return sp.csr_matrix((data, A.indices, A.indptr), shape=A.shape)


@dataclass(frozen=True, eq=False)
class GyroscopicModes:
    """Modes seen in a turning frame: ``(K + lam G + lam^2 M) phi = 0``, ``lam = growth + i omega``.

    Attributes
    ----------
    omega : (k,) frequencies [rad/s], ascending (each conjugate pair of eigenvalues once)
    growth : (k,) real parts of the eigenvalues [1/s]: 0 to round-off for a stable state,
        positive for a growing (unstable) mode
    shapes : (n_dofs, k) complex mode shapes on all coordinates (fixed ones zero), ``phi^H M phi = 1``
    kind : list of "transverse" / "inplane": which translation dominates (of the real and
        imaginary parts together; the Coriolis coupling mixes them)
    rigid_modes : int
        Zero eigenvalues (motions the frame leaves free: ``|lam| <= max(rigid_tol omega_0, 100
        sqrt(eps) omega_max)``, the second the round-off split of a double root), not among the modes.
    dofs : int
    """

    omega: np.ndarray
    growth: np.ndarray
    shapes: np.ndarray
    rigid_modes: int
    dofs: int
    kind: list = field(default_factory=list)

    @property
    def f(self) -> np.ndarray:
        """Frequencies [Hz]."""
        return self.omega / (2 * np.pi)

    @property
    def unstable_modes(self) -> int:
        return int(np.sum(self.growth > 1e-8 * np.maximum(self.omega, 1.0)))


def quadratic_eig_dense(K, C, M):
    """The finite eigenpairs of ``(K + lam C + lam^2 M) phi = 0`` (dense arrays) through the
    first-order form ``[[0, I], [-K, -C]] z = lam [[I, 0], [0, M]] z``: ``(lam, phi)``."""
    n = K.shape[0]
    I, O = np.eye(n), np.zeros((n, n))
    lam, vec = sl.eig(np.block([[O, I], [-K, -C]]), np.block([[I, O], [O, M]]))
    ok = np.isfinite(lam)
    return lam[ok], vec[:n, ok]


def upper_half_modes(lam, vec, M, tol, n_modes):
    """Each conjugate pair of a gyroscopic spectrum once: eigenvalues in the upper half plane
    and real ones with a positive part, ordered by frequency, the first ``n_modes``, shapes
    scaled to ``phi^H M phi = 1``; eigenvalues ``|lam| <= tol`` are rigid (a zero eigenvalue of
    K is a double one of the pencil). Returns ``(lam, phi, n_rigid)``."""
    rigid = np.abs(lam) <= tol
    keep = ~rigid & ((lam.imag > tol) | ((np.abs(lam.imag) <= tol) & (lam.real > 0)))
    lam, vec = lam[keep], vec[:, keep]
    order = np.lexsort((lam.real, np.abs(lam.imag)))[:n_modes]
    lam, vec = lam[order], vec[:, order]
    vec = vec / np.sqrt(np.real(np.einsum("ik,ik->k", vec.conj(), M @ vec)))
    return lam, vec, int(rigid.sum()) // 2


def gyroscopic_modal(model: Model, omega_frame, n_modes: int = 10, q=None, extra_stiffness=None,
                     dense_limit: int = 400, rigid_tol: float = 1e-6, shift: float | None = None) -> GyroscopicModes:
    """Modes about the state ``q`` (default: reference) seen in a frame turning at the
    angular velocity ``omega_frame`` [rad/s] (3 numbers), with the Coriolis matrix
    ``G = Model.gyroscopic(omega_frame, q)``. The stiffness is the tangent at ``q`` plus
    ``extra_stiffness``: pass minus the stiffness of the ``Centrifugal`` load (its spin
    softening) and take ``q`` from the centrifugally stretched equilibrium, as for
    :func:`modal` about a rotating state. Without ``G`` the eigenvalues are ``+-i omega`` of
    :func:`modal`.

    The quadratic eigenproblem is solved through its first-order form
    ``[[0, I], [-K, -G]] z = lam [[I, 0], [0, M]] z``: densely up to ``dense_limit`` free
    coordinates, else by shift-invert Arnoldi about a real ``sigma < 0`` (``shift``, default
    ``-0.5 omega_0``), whose operator factors ``K + sigma G + sigma^2 M`` once.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise InputError(f"n_modes = {n_modes!r} is not allowed; allowed: an integer >= 1")
    w = np.asarray(omega_frame, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise InputError(f"omega_frame = {omega_frame!r} is not allowed; allowed: 3 finite numbers [rad/s]")
    K, M = model.reduced_matrices(q)
    if extra_stiffness is not None:
        K = (K + model.reduce(sp.csr_matrix(extra_stiffness))).tocsr()
    G = model.reduce(model.gyroscopic(w, q)).tocsr()
    n = K.shape[0]
    if n == 0:
        raise InputError("the model has no free coordinates")
    w_ref = _reference_omega(model, "inplane" if model.subproblem == "inplane" else "transverse")
    if n <= dense_limit:
        lam, vec = quadratic_eig_dense(K.toarray(), G.toarray(), M.toarray())
    else:
        sigma = -0.5 * w_ref if shift is None else float(shift)
        lu_solve = factorize_lu(K + sigma * G + sigma**2 * M)
        GsM = (G + sigma * M).tocsr()

        def op(y):
            y1, y2 = y[:n], y[n:]
            z1 = -lu_solve(M @ y2 + GsM @ y1)
            return np.concatenate([z1, y1 + sigma * z1])

        k = min(2 * n - 2, 2 * (n_modes + 8))
        theta, Zv = spla.eigs(spla.LinearOperator((2 * n, 2 * n), matvec=op, dtype=float), k=k, which="LM")
        lam, vec = sigma + 1.0 / theta, Zv[:n]
    # a zero eigenvalue of K is a double (defective) one of the pencil: round-off splits it by
    # about sqrt(eps) times the highest frequency
    dm = M.diagonal()
    w_max = float(np.sqrt(np.max(np.abs(K.diagonal()) / np.where(dm > 0, dm, np.inf))))
    tol = max(rigid_tol * w_ref, 100.0 * np.sqrt(np.finfo(float).eps) * w_max)
    lam, vec, n_rigid = upper_half_modes(lam, vec, M, tol, n_modes)
    shapes = model.expand(vec)
    el, frame = model.layout, model.mesh.frame
    kinds = []
    for s_ in shapes.T:
        u = [el.node_translations(part) @ frame for part in (s_.real, s_.imag)]  # plate axes
        w2, p2 = sum(np.sum(x[:, 2] ** 2) for x in u), sum(np.sum(x[:, :2] ** 2) for x in u)
        kinds.append("transverse" if w2 >= p2 else "inplane")
    return GyroscopicModes(np.abs(lam.imag), lam.real, shapes, n_rigid, n, kinds)
