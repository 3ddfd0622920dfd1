"""Rayleigh-Ritz reference solutions for rectangular thin plates.

These are the "Analytic" columns of Tables 3-10 of Schwab, Gerstmayr &
Meijaard, DETC2007-34754: Rayleigh-Ritz with polynomial trial functions
``x^i y^j`` (tensor product, exponents per direction), times boundary factors.

Plate and nondimensionalisation
-------------------------------
The plate occupies ``0 <= x <= a``, ``0 <= y <= b``.  All computations are
done on the scaled plate ``xbar = x/a in [0, 1]``, ``ybar = y/a in [0, b/a]``.

* Transverse (Kirchhoff) vibration: bending stiffness
  ``D = E h^3 / (12 (1 - nu^2))`` [N m], strain energy
  ``U = D/2 int [w_xx^2 + w_yy^2 + 2 nu w_xx w_yy + 2 (1 - nu) w_xy^2] dA``,
  kinetic energy ``T = rho h / 2 int wdot^2 dA``.  Result
  ``Omega = omega / omega0`` with ``omega0 = pi^2 sqrt(D / (rho h a^4))``.
* In-plane (plane stress) vibration: strain energy
  ``U = E h / (2 (1 - nu^2)) int [u_x^2 + v_y^2 + 2 nu u_x v_y
  + (1 - nu)/2 (u_y + v_x)^2] dA``, kinetic energy
  ``T = rho h / 2 int (udot^2 + vdot^2) dA``.  Result
  ``Omega = omega / omega_n`` with ``omega_n = sqrt(E / (rho a^2 (1 - nu^2)))``.

Trial space
-----------
Per direction the space is ``{x^kL (a - x)^kR q(x) : deg q <= p - kL - kR}``
where ``p`` is the ``degree`` (maximal exponent of the full polynomial,
factor included) and ``k = 0, 1, 2`` for a free (F), simply supported (S) or
clamped (C) edge.  The 2-D space is the tensor product of the two 1-D spaces
(exponents ``i, j <= p`` separately, *not* total degree).

Numerically the space is spanned by ``factor(xi) * P_k(xi)`` with Legendre
polynomials ``P_k`` on ``xi in [-1, 1]`` (the same space as the monomials,
but well conditioned).  The 1-D integrals are exact Gauss-Legendre sums and
the 2-D matrices are Kronecker products of 1-D matrices.  Where the boundary
conditions of opposite edges agree, the problem is split into the classes
symmetric (S) / antisymmetric (A) about the mid-lines; the Legendre basis
times a symmetric factor has definite parity, so the split is a selection of
basis functions and the union of the classes equals the unsplit space.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import product
from typing import cast

import numpy as np
from numpy.polynomial import legendre as npleg
from scipy.linalg import eigh

__all__ = [
    "RitzResult",
    "ritz_transverse",
    "ritz_inplane",
    "parse_bc",
]

_BC_ORDER = {"F": 0, "S": 1, "C": 2}
_MAX_DEGREE = 60


# ---------------------------------------------------------------------------
# result container
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RitzResult:
    """Dimensionless Rayleigh-Ritz eigenfrequencies of a rectangular plate.

    Attributes
    ----------
    Omega : numpy.ndarray
        ``(n_modes,)`` dimensionless eigenfrequencies [-], ascending, rigid
        modes excluded.  ``Omega = omega/omega0`` (transverse) or
        ``omega/omega_n`` (in-plane), see the module docstring.
    kind : str
        ``"transverse"`` or ``"inplane"``.
    bc : str
        Boundary conditions, edges x=0, y=0, x=a, y=b.
    degree : int
        Maximal polynomial exponent per direction (factor included).
    aspect : float
        ``b/a`` [-].
    nu : float
        Poisson ratio [-].
    rigid_modes : int
        Number of zero-frequency modes found and excluded.
    symmetry : list of str
        Per mode the symmetry class: first letter about the mid-line
        ``x = a/2``, second about ``y = b/2``; ``S`` symmetric, ``A``
        antisymmetric, ``-`` if that direction was not split (opposite edges
        differ); ``""`` if neither direction was split.  For in-plane modes
        "symmetric about x = a/2" means ``u(a-x, y) = -u(x, y)``,
        ``v(a-x, y) = v(x, y)`` (mirror-symmetric displacement field).
    """

    Omega: np.ndarray
    kind: str
    bc: str
    degree: int
    aspect: float
    nu: float
    rigid_modes: int
    symmetry: list[str] = field(default_factory=list)

    def omega(self, E: float, nu: float, rho: float, h: float, a: float) -> np.ndarray:
        """Dimensional circular eigenfrequencies.

        Parameters
        ----------
        E : float
            Young's modulus [Pa].
        nu : float
            Poisson ratio [-]; must equal the ``nu`` the result was computed
            with (``Omega`` depends on it).
        rho : float
            Density [kg/m^3].
        h : float
            Thickness [m] (cancels for in-plane vibration).
        a : float
            Plate length in x [m] (the reference length of ``Omega``).

        Returns
        -------
        numpy.ndarray
            ``omega`` [rad/s] of the modes in ``Omega``.
        """
        if not math.isclose(nu, self.nu, rel_tol=0.0, abs_tol=1e-12):
            raise ValueError(
                f"nu={nu!r} differs from the nu={self.nu!r} this RitzResult was "
                "computed with; Omega depends on nu, recompute instead"
            )
        if min(E, rho, h, a) <= 0:
            raise ValueError("E, rho, h and a must be positive")
        from ..material import Material, Section

        sec = Section(Material(E=E, nu=nu, rho=rho), h)
        ref = sec.frequency_scale(a, self.kind)
        return np.asarray(self.Omega) * ref

    def f(self, E: float, nu: float, rho: float, h: float, a: float) -> np.ndarray:
        """Eigenfrequencies in Hz, ``omega / (2 pi)``; arguments as :meth:`omega`."""
        return self.omega(E, nu, rho, h, a) / (2.0 * math.pi)


# ---------------------------------------------------------------------------
# input validation
# ---------------------------------------------------------------------------
def parse_bc(bc: str) -> tuple[int, int, int, int]:
    """Boundary-factor exponents of a four-letter boundary-condition string.

    Parameters
    ----------
    bc : str
        Four letters for the edges x=0, y=0, x=a, y=b, each ``F`` (free),
        ``S`` (simply supported) or ``C`` (clamped), e.g. ``"CFFF"``.

    Returns
    -------
    tuple of int
        ``(k_x0, k_y0, k_xa, k_yb)`` with ``k = 0, 1, 2`` for F, S, C.

    Raises
    ------
    ValueError
        If ``bc`` is not a string of exactly four of the letters F, S, C.
    """
    if not isinstance(bc, str) or len(bc) != 4 or any(ch not in _BC_ORDER for ch in bc):
        raise ValueError(
            f"invalid boundary condition string {bc!r}: expected exactly four "
            "letters from 'F' (free), 'S' (simply supported), 'C' (clamped) "
            "for the edges x=0, y=0, x=a, y=b, e.g. 'FFFF', 'SSSS', 'CFFF'"
        )
    return tuple(_BC_ORDER[ch] for ch in bc)  # type: ignore[return-value]


def _check_common(nu: float, aspect: float, degree: int, n_modes: int) -> None:
    if not (isinstance(nu, (int, float, np.floating)) and -1.0 < float(nu) < 0.5):
        raise ValueError(f"nu={nu!r} out of range: need -1 < nu < 0.5")
    if not (np.isfinite(aspect) and aspect > 0):
        raise ValueError(f"aspect={aspect!r} must be a positive finite number (b/a)")
    if not isinstance(degree, (int, np.integer)) or isinstance(degree, bool):
        raise ValueError(f"degree={degree!r} must be an integer")
    if degree > _MAX_DEGREE:
        raise ValueError(f"degree={degree} too high (maximum {_MAX_DEGREE})")
    if not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes={n_modes!r} must be a positive integer")


# ---------------------------------------------------------------------------
# 1-D building blocks
# ---------------------------------------------------------------------------
@lru_cache(maxsize=256)
def _basis_1d(kL: int, kR: int, degree: int, length: float, parity: int):
    """1-D trial functions on [0, length] and their exact Gram integrals.

    The functions are ``phi_n(x) = ((1 + xi)/2)^kL ((1 - xi)/2)^kR P_n(xi)``,
    ``xi = 2 x / length - 1``, ``n = 0 .. degree - kL - kR``, scaled to unit
    mass diagonal.  ``parity`` 0 keeps all ``n``; +1 / -1 (only allowed for
    ``kL == kR``) keeps the even / odd functions about the mid-point.

    Returns
    -------
    dict
        ``"n"``: Legendre indices kept; integrals over [0, length] of products
        of derivatives: ``"00"`` = int phi_i phi_j, ``"11"`` = int phi_i' phi_j',
        ``"22"`` = int phi_i'' phi_j'', ``"10"`` = int phi_i' phi_j,
        ``"20"`` = int phi_i'' phi_j.
    """
    nmax = degree - kL - kR
    idx = np.arange(nmax + 1)
    if parity:
        if kL != kR:
            raise ValueError("parity split needs equal factors at both ends")
        idx = idx[(idx % 2 == 0) == (parity > 0)]
    if idx.size == 0:
        empty = np.zeros((0, 0))
        empty.setflags(write=False)
        return {"n": idx, "00": empty, "11": empty, "22": empty, "10": empty, "20": empty}
    # Gauss-Legendre: products have degree <= 2*degree -> degree+1 points exact
    ng = degree + 3
    xi, wq = npleg.leggauss(ng)
    J = 0.5 * length  # dx/dxi
    # factor f(xi) and its derivatives (w.r.t. xi), exact polynomial
    fpoly = np.polynomial.Polynomial([0.5, 0.5]) ** kL * np.polynomial.Polynomial([0.5, -0.5]) ** kR
    f = [fpoly(xi), fpoly.deriv(1)(xi), fpoly.deriv(2)(xi)]
    vals = []
    for n in idx:
        c = np.zeros(n + 1)
        c[n] = 1.0
        p0 = npleg.legval(xi, c)
        p1 = npleg.legval(xi, npleg.legder(c, 1)) if n >= 1 else np.zeros_like(xi)
        p2 = npleg.legval(xi, npleg.legder(c, 2)) if n >= 2 else np.zeros_like(xi)
        d0 = f[0] * p0
        d1 = (f[1] * p0 + f[0] * p1) / J
        d2 = (f[2] * p0 + 2.0 * f[1] * p1 + f[0] * p2) / J**2
        vals.append((d0, d1, d2))
    B = [np.array([v[m] for v in vals]) for m in range(3)]  # (nfun, ng)
    wJ = wq * J
    M00 = (B[0] * wJ) @ B[0].T
    s = 1.0 / np.sqrt(np.diag(M00))
    B = [b * s[:, None] for b in B]
    out: dict[str, np.ndarray] = {"n": idx}
    for key, (i, j) in {"00": (0, 0), "11": (1, 1), "22": (2, 2), "10": (1, 0), "20": (2, 0)}.items():
        mat = (B[i] * wJ) @ B[j].T
        mat.setflags(write=False)
        out[key] = mat
    return out


def _parities(kL: int, kR: int) -> list[tuple[int, str]]:
    """Symmetry classes of one direction: [(parity, label), ...]."""
    if kL == kR:
        return [(1, "S"), (-1, "A")]
    return [(0, "-")]


def _shift(kind: str, beta: float) -> float:
    """Spectral shift sigma of the inverted eigenproblem, near the lowest elastic lambda."""
    s = min(beta, 1.0 / beta)
    return 100.0 * s**4 if kind == "transverse" else 1.0 * s**2


def _split_eig(K: np.ndarray, M: np.ndarray, sigma: float) -> np.ndarray:
    """Eigenvalues lambda of ``K c = lambda M c``, accurate at the low end.

    Solved in inverted, shifted form ``M c = mu (K + sigma M) c``,
    ``lambda = 1/mu - sigma``: the low modes are then the *largest*
    eigenvalues mu, which a symmetric eigensolver returns to full relative
    precision, whereas ``eigh(K, M)`` has an absolute error of order
    ``eps * lambda_max`` (lambda_max grows like degree^8), i.e. 1e-9 relative
    noise in the low Omega at degree 21.  ``K + sigma M`` is positive definite
    also with rigid-body modes.
    """
    if K.shape[0] == 0:
        return np.zeros(0)
    mu = eigh(M, K + sigma * M, eigvals_only=True, check_finite=False)
    with np.errstate(divide="ignore"):
        return np.where(mu > 0, 1.0 / mu - sigma, np.inf)


def _min_degree(kind: str, k: tuple[int, int, int, int]) -> int:
    """Smallest admissible degree: one trial function per direction (the factor
    itself), and at least quadratic for bending (linear w has no strain)."""
    need = max(k[0] + k[2], k[1] + k[3])
    return max(need, 2 if kind == "transverse" else 1)


def _rigid_count_expected(kind: str, k: tuple[int, int, int, int]) -> int:
    """Dimension of the rigid-body motions admitted by the constraints."""
    if kind == "transverse":
        # w = c0 + c1 x + c2 y, constraints w = 0 (S, C) and w_n = 0 (C) on edges
        pts = []
        for e, ke in enumerate(k):
            if ke == 0:
                continue
            # sample w at two points of the edge (w linear -> enough)
            for t in (0.0, 1.0):
                x, y = [(0.0, t), (t, 0.0), (1.0, t), (t, 1.0)][e]
                pts.append([1.0, x, y])
            if ke == 2:
                pts.append([0.0, 1.0, 0.0] if e in (0, 2) else [0.0, 0.0, 1.0])
        A = np.array(pts) if pts else np.zeros((0, 3))
    else:
        # u = c0 - c2 y, v = c1 + c2 x; u = v = 0 on clamped edges
        rows = []
        for e, ke in enumerate(k):
            if ke == 0:
                continue
            for t in (0.0, 1.0):
                x, y = [(0.0, t), (t, 0.0), (1.0, t), (t, 1.0)][e]
                rows.append([1.0, 0.0, -y])
                rows.append([0.0, 1.0, x])
        A = np.array(rows) if rows else np.zeros((0, 3))
    rank = np.linalg.matrix_rank(A) if A.size else 0
    return 3 - rank


# ---------------------------------------------------------------------------
# transverse
# ---------------------------------------------------------------------------
def _transverse_blocks(kx: tuple[int, int], ky: tuple[int, int], beta: float, nu: float,
                       degree: int, px: int, py: int):
    """Stiffness and mass of one symmetry class (scaled: a = 1, D = rho h = 1)."""
    X = _basis_1d(kx[0], kx[1], degree, 1.0, px)
    Y = _basis_1d(ky[0], ky[1], degree, float(beta), py)
    B = np.kron(X["20"], Y["20"].T)  # int w_xx * w_yy  (row: d2x, d0y; col: d0x, d2y)
    K = (np.kron(X["22"], Y["00"]) + np.kron(X["00"], Y["22"])
         + nu * (B + B.T) + 2.0 * (1.0 - nu) * np.kron(X["11"], Y["11"]))
    M = np.kron(X["00"], Y["00"])
    return 0.5 * (K + K.T), M, X, Y


def _transverse_eigs(k, aspect, nu, degree, split=True):
    kx, ky = (k[0], k[2]), (k[1], k[3])
    lam_all, lab_all = [], []
    cls_x = _parities(*kx) if split else [(0, "")]
    cls_y = _parities(*ky) if split else [(0, "")]
    for (px, lx), (py, ly) in product(cls_x, cls_y):
        K, M, _, _ = _transverse_blocks(kx, ky, aspect, nu, degree, px, py)
        lam = _split_eig(K, M, _shift("transverse", aspect))
        lam_all.append(lam)
        lab = lx + ly
        lab_all += [lab if lab != "--" else ""] * len(lam)
    return np.concatenate(lam_all), lab_all


def _finish(lam: np.ndarray, labels: list[str], n_modes: int, expected_rigid: int,
            scale_to_Omega, what: str, sigma: float):
    order = np.argsort(lam, kind="stable")
    lam = lam[order]
    labels = [labels[i] for i in order]
    # numerically zero eigenvalues (absolute error ~ eps * sigma)
    tol = 1e-10 * sigma
    n_rigid = int(np.sum(lam < tol))
    if n_rigid != expected_rigid:
        warnings.warn(
            f"{what}: found {n_rigid} near-zero eigenvalues, expected "
            f"{expected_rigid} rigid-body modes", RuntimeWarning, stacklevel=3)
    avail = lam.size - n_rigid
    if avail < n_modes:
        raise ValueError(
            f"{what}: degree too low, the trial space gives only {avail} elastic "
            f"modes but n_modes={n_modes} were requested; increase degree")
    sel = slice(n_rigid, n_rigid + n_modes)
    return scale_to_Omega(lam[sel]), labels[sel], n_rigid


def ritz_transverse(bc: str = "FFFF", *, aspect: float = 1.0, nu: float = 0.3,
                    degree: int = 15, n_modes: int = 10) -> RitzResult:
    """Rayleigh-Ritz transverse (Kirchhoff) eigenfrequencies of a rectangular plate.

    Parameters
    ----------
    bc : str, optional
        Boundary conditions of the edges x=0, y=0, x=a, y=b: ``F`` free,
        ``S`` simply supported (w = 0), ``C`` clamped (w = 0, normal slope 0).
    aspect : float, optional
        ``b/a`` [-].
    nu : float, optional
        Poisson ratio [-], ``-1 < nu < 0.5``.
    degree : int, optional
        Maximal exponent per direction of the trial polynomials, boundary
        factor included (e.g. 13: ``x^i y^j``, ``i, j <= 13`` for FFFF; 15:
        ``x^2 (1-x)^2 x^i``, ``i <= 11`` per direction for CCCC).
    n_modes : int, optional
        Number of elastic modes returned.

    Returns
    -------
    RitzResult
        ``Omega = omega / omega0``, ``omega0 = pi^2 sqrt(D / (rho h a^4))``.

    Raises
    ------
    ValueError
        Invalid ``bc``, ``nu``, ``aspect``, or a ``degree`` too low for the
        boundary conditions / the number of modes requested.
    """
    k = parse_bc(bc)
    _check_common(nu, aspect, degree, n_modes)
    dmin = _min_degree("transverse", k)
    if degree < dmin:
        raise ValueError(f"degree={degree} too low for bc {bc!r}: need degree >= {dmin}")
    lam, labels = _transverse_eigs(k, float(aspect), float(nu), int(degree))
    Om, lab, nr = _finish(lam, labels, n_modes, _rigid_count_expected("transverse", k),
                          lambda l: np.sqrt(np.maximum(l, 0.0)) / np.pi**2,
                          f"ritz_transverse({bc!r})", _shift("transverse", float(aspect)))
    return RitzResult(Omega=Om, kind="transverse", bc=bc, degree=int(degree),
                      aspect=float(aspect), nu=float(nu), rigid_modes=nr, symmetry=lab)


# ---------------------------------------------------------------------------
# in-plane
# ---------------------------------------------------------------------------
def _inplane_blocks(kx, ky, beta, nu, degree, px, py):
    """Stiffness/mass of one in-plane symmetry class (scaled a = 1, E/(1-nu^2) = rho = 1).

    ``px``/``py`` are the field symmetries; u has x-parity ``-px`` and
    y-parity ``py``, v has x-parity ``px`` and y-parity ``-py``.
    """
    Xu = _basis_1d(kx[0], kx[1], degree, 1.0, -px)
    Yu = _basis_1d(ky[0], ky[1], degree, float(beta), py)
    Xv = _basis_1d(kx[0], kx[1], degree, 1.0, px)
    Yv = _basis_1d(ky[0], ky[1], degree, float(beta), -py)
    g = 0.5 * (1.0 - nu)
    Kuu = np.kron(Xu["11"], Yu["00"]) + g * np.kron(Xu["00"], Yu["11"])
    Kvv = np.kron(Xv["00"], Yv["11"]) + g * np.kron(Xv["11"], Yv["00"])
    # cross integrals between the u- and v-bases (different parity subsets)
    Cx = _cross_1d(kx, degree, 1.0, -px, px)      # int Xu' Xv, int Xu Xv'
    Cy = _cross_1d(ky, degree, float(beta), py, -py)
    # nu int u_x v_y + g int u_y v_x
    Kuv = nu * np.kron(Cx["10"], Cy["01"]) + g * np.kron(Cx["01"], Cy["10"])
    K = np.block([[Kuu, Kuv], [Kuv.T, Kvv]])
    M = np.block([[np.kron(Xu["00"], Yu["00"]), np.zeros((Kuu.shape[0], Kvv.shape[0]))],
                  [np.zeros((Kvv.shape[0], Kuu.shape[0])), np.kron(Xv["00"], Yv["00"])]])
    return 0.5 * (K + K.T), M


@lru_cache(maxsize=256)
def _cross_1d(k: tuple[int, int], degree: int, length: float, p1: int, p2: int):
    """int phi_i' psi_j ("10") and int phi_i psi_j' ("01") for two parity subsets."""
    full = _basis_1d(k[0], k[1], degree, length, 0)
    n = full["n"]
    sel = lambda p: np.arange(n.size) if p == 0 else np.nonzero((n % 2 == 0) == (p > 0))[0]
    i, j = sel(p1), sel(p2)
    D10 = full["10"]
    return {"10": D10[np.ix_(i, j)], "01": D10.T[np.ix_(i, j)]}


def ritz_inplane(bc: str = "FFFF", *, aspect: float = 1.0, nu: float = 0.3,
                 degree: int = 15, n_modes: int = 10) -> RitzResult:
    """Rayleigh-Ritz in-plane (plane stress) eigenfrequencies of a rectangular plate.

    Parameters
    ----------
    bc : str, optional
        Edges x=0, y=0, x=a, y=b: ``F`` free or ``C`` clamped (u = v = 0).
        ``S`` is not defined for in-plane motion and is rejected.
    aspect : float, optional
        ``b/a`` [-].
    nu : float, optional
        Poisson ratio [-], ``-1 < nu < 0.5``.
    degree : int, optional
        Maximal exponent per direction of u and v, boundary factor included.
    n_modes : int, optional
        Number of elastic modes returned.

    Returns
    -------
    RitzResult
        ``Omega = omega / omega_n``, ``omega_n = sqrt(E / (rho a^2 (1 - nu^2)))``;
        ``rigid_modes`` counts the excluded in-plane rigid motions (3 for FFFF).

    Raises
    ------
    ValueError
        Invalid ``bc`` (including ``S``), ``nu``, ``aspect`` or ``degree``.
    """
    k = parse_bc(bc)
    if 1 in k:
        raise ValueError(
            f"in-plane boundary condition string {bc!r}: only 'F' (free) and "
            "'C' (clamped, u = v = 0) are supported for in-plane vibration")
    k = cast("tuple[int, int, int, int]", tuple(1 if ke == 2 else 0 for ke in k))  # u = v = 0: first-order factor
    _check_common(nu, aspect, degree, n_modes)
    dmin = _min_degree("inplane", k)
    if degree < dmin:
        raise ValueError(f"degree={degree} too low for bc {bc!r}: need degree >= {dmin}")
    kx, ky = (k[0], k[2]), (k[1], k[3])
    lam_all, lab_all = [], []
    for (px, lx), (py, ly) in product(_parities(*kx), _parities(*ky)):
        K, M = _inplane_blocks(kx, ky, float(aspect), float(nu), int(degree), px, py)
        lam = _split_eig(K, M, _shift("inplane", float(aspect)))
        lam_all.append(lam)
        lab = lx + ly
        lab_all += [lab if lab != "--" else ""] * len(lam)
    lam = np.concatenate(lam_all)
    rig = _rigid_count_expected("inplane", cast("tuple[int, int, int, int]", tuple(2 * ke for ke in k)))
    Om, lab, nr = _finish(lam, lab_all, n_modes, rig,
                          lambda l: np.sqrt(np.maximum(l, 0.0)), f"ritz_inplane({bc!r})",
                          _shift("inplane", float(aspect)))
    return RitzResult(Omega=Om, kind="inplane", bc=bc, degree=int(degree),
                      aspect=float(aspect), nu=float(nu), rigid_modes=nr, symmetry=lab)
