"""Modal analysis: ``K phi = omega^2 M phi`` on the free coordinates.

Sparse shift-invert Lanczos with a shift below zero, so free plates (a
singular ``K``) work; small problems are solved densely. Rigid-body modes
are detected by their vanishing frequency and reported separately; each
elastic mode is classified transverse or in-plane by its shape.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..model import Model
from ..solvers import as_operator, eig_dense, factorize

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
        Shift sigma of shift-invert, in units of the reference omega^2;
        default -0.5 (below zero so that a singular K works).
    rigid_tol : float
        Modes with Omega below this are rigid-body modes.
    dense_limit : int
        Up to this many free coordinates, solve densely.
    solver : str
        Factorization backend.
    """

    n_modes: int = 10
    kind: str | None = None
    shift: float | None = None
    rigid_tol: float = 1e-4
    dense_limit: int = 200
    solver: str = "auto"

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
    Omega : (k,) in the paper's normalization (omega_0 transverse, omega_n in-plane)
    kind : list of "transverse" / "inplane"
    shapes : (n_dofs, k) mode shapes on all coordinates (fixed ones zero), M-orthonormal
    rigid_modes : int
    """

    omega: np.ndarray
    Omega: np.ndarray
    kind: list
    shapes: np.ndarray
    rigid_modes: int
    dofs: int
    rigid_omega: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def f(self) -> np.ndarray:
        """Frequencies [Hz]."""
        return self.omega / (2 * np.pi)


def classify(model: Model, shapes: np.ndarray) -> list[str]:
    """Transverse when the normal translation dominates the in-plane one."""
    el = model.kernel
    out = []
    for s in np.atleast_2d(shapes.T):
        u = el.node_translations(s) @ model.mesh.frame  # plate axes
        w2 = np.sum(u[:, 2] ** 2)
        out.append("transverse" if w2 >= np.sum(u[:, :2] ** 2) else "inplane")
    return out


def _reference_omega(model: Model, kind: str) -> float:
    return model.omega_inplane if kind == "inplane" else model.omega_transverse


def modal(model: Model, settings: ModalSettings = ModalSettings(), q=None) -> ModalResult:
    """Lowest elastic modes of a model about configuration ``q`` (default: reference).

    The stiffness is the tangent at ``q`` (material plus geometric part), so a
    deformed, stressed equilibrium gives the linearized modes about it.
    """
    K = model.reduce(model.stiffness(q))
    M = model.reduce(model.mass(q))
    n = K.shape[0]
    if n == 0:
        raise InputError("the model has no free coordinates")
    ref_kind = settings.kind or ("inplane" if model.subproblem == "inplane" else "transverse")
    w_ref = _reference_omega(model, ref_kind)
    sigma = (-0.5 if settings.shift is None else settings.shift) * w_ref**2
    want = settings.n_modes
    nev = min(n, want + 8)
    solve = None
    while True:
        if n <= settings.dense_limit or nev >= n - 1:
            # shift-invert form M v = mu (K - sigma M) v, lam = sigma + 1/mu: the low
            # eigenvalues come out accurate relative to the shift (not to the largest one),
            # so rigid modes of stiff elements stay below rigid_tol
            mu, vec = eig_dense(M, K - sigma * M)
            with np.errstate(divide="ignore"):
                lam = np.where(mu > 0, sigma + 1.0 / np.where(mu > 0, mu, 1.0), np.inf)
            vec = vec / np.sqrt(np.abs(mu))[None, :]
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = True
        else:
            if solve is None:
                solve = factorize(K - sigma * M, settings.solver)
            lam, vec = spla.eigsh(K, k=nev, M=M, sigma=sigma, which="LM", OPinv=as_operator(solve, n), tol=0)
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = False
        omega = np.sqrt(np.abs(lam))
        rigid = omega < settings.rigid_tol * w_ref
        shapes = model.expand(vec)
        kinds = classify(model, shapes)
        elastic = [i for i in np.nonzero(~rigid)[0] if settings.kind is None or kinds[i] == settings.kind]
        if len(elastic) >= want or complete:
            break
        nev = min(n, 2 * nev)
    sel = np.array(elastic[:want], dtype=int)
    om = omega[sel]
    kinds_sel = [kinds[i] for i in sel]
    Om = np.array([o / _reference_omega(model, k) for o, k in zip(om, kinds_sel)])
    return ModalResult(
        omega=om,
        Omega=Om,
        kind=kinds_sel,
        shapes=shapes[:, sel],
        rigid_modes=int(rigid.sum()),
        dofs=n,
        rigid_omega=omega[rigid],
    )
