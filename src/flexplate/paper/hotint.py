r"""HOTINT's numerically differentiated ANCFfp stiffness, emulated (docs/reproduction.md#hotint-fd).

The paper's ANCFfp eigenvalues come from HOTINT, which does not differentiate the
internal forces analytically (Eq. 42): its element Jacobian is a forward difference
of the forces, column by column, and the forces evaluate the Green strain of
the 3-D deformation gradient as ``E = F^T F / 2 - I / 2``::

    eps_i = numdiffepsi * max(1e-2, |q_i|)           HOTINT's step rule (q: absolute coordinates)
    K[:, i] = (f(q + 2 eps_i e_i) - f(q)) / (2 eps_i)
    F = I + grad u,   u = (q + 2 eps_i e_i) - q0
    E_jj = (F_1j^2 + F_2j^2 + F_3j^2) / 2 - 1/2      <- 1 + a is rounded to the grid of 1

About the reference state the perturbation of a normal strain is ``a ~ 1e-13 ... 1e-10``:
``fl(1 + a) - 1`` keeps only a few thousand units of round-off of it, so each column
carries a relative error of up to 1e-4 in its *normal* strains (never in the shear
strains, which are products without the subtraction). The error is a fixed,
deterministic function of the step, the Gauss points and the cell size: it shifts the
bending eigenvalues as a small change of the in-plane normal block of the elastic law
would, by up to 1e-4 and with a sign that jumps with the step.

:func:`stiffness_correction` computes that matrix the way HOTINT computes it (double
precision, the same operations where the rounding happens) and returns
``K_fd - K_exact`` for :func:`flexplate.analysis.modal.modal`'s ``extra_stiffness``.
With 4 x 4 x 2 Gauss points and ``numdiffepsi`` 1e-9 for the free plate and 2e-9 for
the supported ones (:data:`NUMDIFFEPSI`) it reproduces 78 of the 80 printed ANCFfp
eigenvalues of Tables 5-8; the other two lie on a rounding boundary. With a 5 x 5 rule
and 2e-9 it reproduces the 10 in-plane ones of Table 10 (:data:`RUNS`).

The static runs (Tables 1, 2) carry the same round-off through HOTINT's incremental
Newton solve: :func:`static_solve` (5 x 5 x 3 points, 1e-9, last load increment 0.3),
with the cantilever the print has (:mod:`flexplate.paper.reproduce`'s ``CANTILEVER_CASE``),
reproduces 39 of the 40 printed ANCFfp entries, the 40th on a rounding boundary.

This module is for the reproduction only: flexplate's own tangent is exact.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import InputError

#: Gauss points (in-plane per direction, through the thickness) of the emulated stiffness
GAUSS = (4, 2)
#: HOTINT's ``numdiffepsi`` that reproduces each group of the paper's transverse ANCFfp eigenvalue
#: runs (Tables 5, 6: FFFF; Tables 7, 8: SSSS with the tangential director fixed, CCCC), with GAUSS
NUMDIFFEPSI = {"FFFF": 1e-9, "SSSS": 2e-9, "CCCC": 2e-9}
#: (numdiffepsi, Gauss rule) per table: Table 10 (in-plane) is reproduced with a 5 x 5 in-plane
#: rule and the supported runs' step (suggestive only: docs/reproduction.md#hotint-fd)
RUNS = {5: (1e-9, GAUSS), 6: (1e-9, GAUSS), 7: (2e-9, GAUSS), 8: (2e-9, GAUSS), 10: (2e-9, (5, 2))}
#: cells per batch: the perturbed states of 64 cells (16 MB per array) stay in cache; 256 ran 4x slower
CHUNK = 64
#: the cantilever (Tables 1, 2): HOTINT's static solve, emulated by :func:`static_solve`. Its
#: element's own 5 x 5 x 3 Gauss points, ``numdiffepsi`` 1e-9, and load factors whose last
#: increment is 0.3 of the load (an initial increment of 0.1, doubled after each step, the last
#: one cut to the load); only that last increment matters to first order in the round-off
STATIC_GAUSS = (5, 3)
STATIC_NUMDIFFEPSI = 1e-9
LOAD_FACTORS = (0.1, 0.3, 0.7, 1.0)


def green_forces(Phi: np.ndarray, weights: np.ndarray, lam: float, mu: float, U: np.ndarray) -> np.ndarray:
    """HOTINT's internal forces of displacements ``U`` (St. Venant-Kirchhoff, Eq. 37).

    Parameters
    ----------
    Phi : (c, P, 3, 16) — d/dX_k of the 16 nodal vectors' shape functions at the points
    weights : (c, P) — Gauss weights times the volume Jacobian [m^3]
    lam, mu : float — Lame constants [Pa]
    U : (c, L, 16, 3) — L displacement states of each cell's 16 nodal vectors [m]

    Returns
    -------
    (c, L, 48) internal forces [N], the strain evaluated as ``F^T F / 2 - I / 2``.
    """
    c, P = Phi.shape[:2]
    # batched products (BLAS); a one-hot U of a difference quotient gives F exactly as the sum would
    F = np.swapaxes((Phi.reshape(c, 1, P * 3, -1) @ U).reshape(c, -1, P, 3, 3), 3, 4)
    F[..., 0, 0] += 1.0
    F[..., 1, 1] += 1.0
    F[..., 2, 2] += 1.0
    # F^T F summed in the order k = 0, 1, 2 (as einsum sums it: the round-off is the point)
    E = 0.5 * (F[..., 0, :, None] * F[..., 0, None, :] + F[..., 1, :, None] * F[..., 1, None, :]
               + F[..., 2, :, None] * F[..., 2, None, :])
    for d in range(3):
        E[..., d, d] -= 0.5
    S = 2.0 * mu * E
    tr = lam * (E[..., 0, 0] + E[..., 1, 1] + E[..., 2, 2])
    for d in range(3):
        S[..., d, d] += tr
    A = np.swapaxes((weights[:, :, None, None] * Phi).reshape(c, 1, P * 3, -1), 2, 3)  # (c, 1, 16, 3P)
    f = A @ np.swapaxes(F @ S, 3, 4).reshape(c, -1, P * 3, 3)  # sum over the points and k
    return f.reshape(c, f.shape[1], -1)


def fd_stiffness(element, q0: np.ndarray, numdiffepsi: float, scheme: str = "forward") -> np.ndarray:
    """HOTINT's finite-difference element stiffness about the reference state ``q0``.

    Parameters
    ----------
    element : an ``ancf-fp`` element (its ``Phi``, ``weights`` and section)
    q0 : (n_cells, 48) — the cells' reference coordinates (absolute, as HOTINT stores them)
    numdiffepsi : float — HOTINT's relative step (``eps = numdiffepsi * max(1e-2, |q|)``)
    scheme : "forward" (HOTINT's unsymmetric mode: ``f(q + 2 eps)``, the paper's runs) or
        "central" (its symmetric mode: ``f(q + eps) - f(q - eps)``)

    Returns
    -------
    (n_cells, 48, 48) stiffness [N/m], column i the difference quotient of coordinate i.
    """
    if not numdiffepsi > 0:
        raise InputError(f"numdiffepsi = {numdiffepsi!r} is not allowed; allowed: a positive step")
    if scheme not in ("forward", "central"):
        raise InputError(f"scheme = {scheme!r} is not allowed; allowed: 'forward', 'central'")
    m = element.section.material
    n_cells, nq = q0.shape
    K = np.empty((n_cells, nq, nq))
    eye = np.eye(nq)
    for s in range(0, n_cells, CHUNK):
        c = slice(s, min(s + CHUNK, n_cells))
        x = q0[c]
        eps = numdiffepsi * np.maximum(1e-2, np.abs(x))

        def forces(step, x=x, c=c):
            du = (x + step) - x  # the step as the absolute coordinates see it (rounded to their grid)
            U = (eye[None] * du[:, :, None]).reshape(x.shape[0], nq, nq // 3, 3)
            return green_forces(element.Phi[c], element.weights[c], m.lame_lambda, m.G, U)

        f = forces(2.0 * eps) if scheme == "forward" else forces(eps) - forces(-eps)  # f(q0) = 0 exactly
        K[c] = np.swapaxes(f, 1, 2) / (2.0 * eps[:, None, :])
    return K


def stiffness_correction(model, numdiffepsi: float, symmetric: bool = True, gauss=GAUSS) -> sp.csr_matrix:
    """``K_fd - K_exact`` of an ``ancf-fp`` model about its reference state (global, sparse).

    Both parts use the Gauss rule ``gauss`` (in-plane points per direction, through the
    thickness; the exact part is exact for any rule from 4 x 4 x 2 up), so
    ``model.stiffness() + correction`` is HOTINT's finite-difference stiffness.
    ``symmetric``: its symmetric part (the eigenvalues are the same to 1e-9).
    """
    from ..elements import compiled
    from ..elements.ancf.full import ANCFFullPlate

    if model.element.name != "ancf-fp":
        raise InputError(f"the HOTINT finite-difference emulation is for ancf-fp; the model has {model.element.name!r}")
    ng, nz = (int(g) for g in gauss)
    if ng < 4 or nz < 2:
        raise InputError(f"gauss = {tuple(gauss)!r} is not allowed; allowed: at least 4 points in the plane and 2 "
                         "through the thickness (the exact part must be exact)")
    el = ANCFFullPlate(model.mesh, model.section, gauss=(ng, nz))
    q0 = el.gather(model.q0)
    # the paper's small meshes, evaluated once per table: NumPy, not Numba's load (or its compile
    # in a fresh install's first `flexplate reproduce`)
    with compiled.few_cells():
        D = fd_stiffness(el, q0, numdiffepsi) - el.tangent(model.q0)
    if symmetric:
        D = 0.5 * (D + np.swapaxes(D, 1, 2))
    return model.assembler.matrix(D)


def static_solve(model, load: np.ndarray, numdiffepsi: float = STATIC_NUMDIFFEPSI, gauss=STATIC_GAUSS,
                 load_factors=LOAD_FACTORS) -> np.ndarray:
    """A small-load static solution the way HOTINT's incremental Newton solver reaches it.

    Each load factor ``lambda_k`` gets one Newton iteration with the finite-difference
    Jacobian of the reference state (:func:`fd_stiffness`, kept for all increments),
    ``u_k = u_{k-1} + K_fd^-1 (lambda_k f - K u_{k-1})``; the internal forces of the small load
    are linear (``K u``, exact). The result carries ``1 - lambda_{N-1}`` times the error of a
    single solve with ``K_fd``: with the defaults 0.3 of it, which reproduces 39 of the 40
    printed ANCFfp entries of Tables 1 and 2 (docs/reproduction.md#ancffp-cantilever).

    Parameters
    ----------
    model : an ``ancf-fp`` Model
    load : (n_dofs,) global load vector [N]
    numdiffepsi : float — HOTINT's relative step
    gauss : (in-plane points per direction, through the thickness) of the emulated Jacobian
    load_factors : increasing factors ending at 1

    Returns
    -------
    (n_dofs,) displacement increment on all coordinates (fixed ones zero) [m].
    """
    lam = np.asarray(load_factors, dtype=float)
    if lam.ndim != 1 or lam.size == 0 or not np.all(np.diff(lam) > 0) or lam[0] <= 0 or lam[-1] != 1.0:
        raise InputError(f"load_factors = {tuple(load_factors)!r} is not allowed; allowed: increasing positive "
                         "factors ending at 1.0")
    K, solve = _fd_system(model, float(numdiffepsi), tuple(int(g) for g in gauss))
    f = model.reduce(load)
    u = np.zeros_like(f)
    for lk in lam:
        u = u + solve(lk * f - K @ u)
    return model.expand(u)


#: the last few factorized finite-difference systems: Tables 1 and 2 solve two loads on each of
#: 10 models (5 meshes x 2 nu), about 30 MB in all
FD_CACHE = 12
_FD_SYSTEMS: dict = {}


def _fd_system(model, numdiffepsi: float, gauss: tuple):
    """(K, solve with K_fd) on the free coordinates, cached by the model's geometry, law and constraints."""
    import hashlib

    import scipy.sparse.linalg as sla

    m = model.section.material
    h = hashlib.sha1()
    for a in (model.mesh.nodes, model.mesh.cells, model.mesh.frame, model.fixed_mask):
        h.update(np.ascontiguousarray(a).tobytes())
    key = (model.element.name, h.hexdigest(), m.E, m.nu, model.section.thickness, numdiffepsi, gauss)
    if key not in _FD_SYSTEMS:
        (K,) = model.reduced_matrices(None, ("tangent",))
        K = K.tocsr()
        K_fd = (K + model.reduce(stiffness_correction(model, numdiffepsi, symmetric=False, gauss=gauss))).tocsc()
        if len(_FD_SYSTEMS) >= FD_CACHE:
            _FD_SYSTEMS.pop(next(iter(_FD_SYSTEMS)))
        _FD_SYSTEMS[key] = (K, sla.splu(K_fd).solve)  # unsymmetric: HOTINT's forward differences
    return _FD_SYSTEMS[key]
