"""Studies on the Rayleigh-Ritz solutions of :mod:`.ritz`: the square's modes split into the
classes of its diagonal symmetry (Iguchi's family), the degree that reproduces each table's printed
"Analytic" column, and the convergence of the Ritz values with the degree.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from .ritz import (
    _MAX_DEGREE,
    _check_common,
    _min_degree,
    _shift,
    _split_eig,
    _transverse_blocks,
    parse_bc,
    ritz_inplane,
    ritz_transverse,
)

# Degree (maximal exponent per direction, boundary factor included) that
# reproduces each printed "Analytic" column.  See docs/ritz.md for the search.
_PAPER_DEGREE = {3: 13, 4: 13, 5: 13, 6: 13, 7: 15, 8: 15, 9: 15, 10: 15}


# ---------------------------------------------------------------------------
# diagonal split of the square (Iguchi's family)
# ---------------------------------------------------------------------------
def square_diagonal_classes(bc: str = "FFFF", *, nu: float = 0.3, degree: int = 19,
                            n_modes: int = 10) -> dict[str, np.ndarray]:
    """Transverse Omega of a square plate, doubly-symmetric class split by x<->y.

    The class "SS" (symmetric about both mid-lines) of a square plate whose
    four edges have the same condition is split further by the swap
    ``x <-> y`` (reflection about a diagonal; in class SS both diagonals act
    alike): ``"SS+"`` symmetric, ``"SS-"`` antisymmetric about the diagonals
    (diagonals are nodal lines).  Also returned: ``"SS"`` (both together).

    Parameters
    ----------
    bc : str
        Four equal letters, e.g. ``"FFFF"``, ``"CCCC"``.
    nu : float
        Poisson ratio [-].
    degree : int
        Maximal exponent per direction.
    n_modes : int
        Number of elastic modes per class.

    Returns
    -------
    dict
        ``{"SS": ..., "SS+": ..., "SS-": ...}``, Omega arrays (rigid modes
        excluded), ascending.
    """
    k = parse_bc(bc)
    if len(set(bc)) != 1:
        raise ValueError(f"bc {bc!r}: the diagonal split needs four equal edge conditions")
    _check_common(nu, 1.0, degree, n_modes)
    dmin = _min_degree("transverse", k)
    if degree < dmin:
        raise ValueError(f"degree={degree} too low for bc {bc!r}: need degree >= {dmin}")
    K, M, X, _ = _transverse_blocks((k[0], k[2]), (k[1], k[3]), 1.0, float(nu), int(degree), 1, 1)
    n = X["00"].shape[0]
    pairs_sym, pairs_anti = [], []
    for i in range(n):
        for j in range(i, n):
            v = np.zeros(n * n)
            if i == j:
                v[i * n + i] = 1.0
                pairs_sym.append(v)
                continue
            v[i * n + j], v[j * n + i] = 1.0, 1.0
            pairs_sym.append(v / math.sqrt(2))
            w = np.zeros(n * n)
            w[i * n + j], w[j * n + i] = 1.0, -1.0
            pairs_anti.append(w / math.sqrt(2))
    out = {}
    for name, Q in (("SS", np.eye(n * n)), ("SS+", np.array(pairs_sym).T),
                    ("SS-", np.array(pairs_anti).T)):
        sigma = _shift("transverse", 1.0)
        lam = _split_eig(Q.T @ K @ Q, Q.T @ M @ Q, sigma)
        lam = np.sort(lam[lam >= 1e-10 * sigma])
        out[name] = np.sqrt(lam[:n_modes]) / np.pi**2
    return out


# ---------------------------------------------------------------------------
# tables and convergence
# ---------------------------------------------------------------------------
def paper_degree(table: int) -> int:
    """Degree that reproduces the printed "Analytic" column of a table.

    Parameters
    ----------
    table : int
        Table number 3..10 of DETC2007-34754.

    Returns
    -------
    int
        Maximal exponent per direction, boundary factor included: 13 for the
        FFFF transverse Tables 3-6 (``x^i y^j``, ``i, j <= 13``), 15 for SSSS
        (Table 7), CCCC (Table 8, ``x^2 (1-x)^2 x^i``, ``i <= 11``) and the
        in-plane FFFF Tables 9 and 10.
    """
    try:
        return _PAPER_DEGREE[int(table)]
    except (KeyError, ValueError, TypeError):
        raise ValueError(f"table={table!r}: only Tables 3..10 have an Analytic column") from None


def convergence(bc: str, *, kind: str = "transverse", degrees=range(5, 22, 2),
                nu: float = 0.3, n_modes: int = 10, aspect: float = 1.0) -> dict[int, np.ndarray]:
    """Omega of the first ``n_modes`` modes for a sequence of degrees.

    Parameters
    ----------
    bc : str
        Boundary conditions (see :func:`ritz_transverse`).
    kind : {"transverse", "inplane"}
        Which problem.
    degrees : iterable of int
        Degrees to evaluate.  Degrees whose trial space is too small for the
        boundary conditions or for ``n_modes`` elastic modes (e.g. 5 for
        CCCC) are left out of the result.
    nu : float
        Poisson ratio [-].
    n_modes : int
        Number of elastic modes.
    aspect : float
        ``b/a`` [-].

    Returns
    -------
    dict
        ``{degree: Omega}``.  For nested spaces each mode decreases
        monotonically with the degree (Ritz upper bound).
    """
    if kind == "transverse":
        fun = ritz_transverse
    elif kind == "inplane":
        fun = ritz_inplane
    else:
        raise ValueError(f"kind={kind!r}: expected 'transverse' or 'inplane'")
    k = parse_bc(bc)
    if kind == "inplane":
        if 1 in k:
            fun(bc)  # raises the in-plane bc error
        k = cast("tuple[int, int, int, int]", tuple(1 if ke == 2 else 0 for ke in k))
    nx, ny = (k[0] + k[2]), (k[1] + k[3])
    out: dict[int, np.ndarray] = {}
    for p in degrees:
        p = int(p)
        if p < _min_degree(kind, k) or p > _MAX_DEGREE:
            continue
        ncomp = 1 if kind == "transverse" else 2
        if ncomp * (p - nx + 1) * (p - ny + 1) - 3 < n_modes:
            continue  # certainly too small (at most 3 rigid modes)
        try:
            out[p] = fun(bc, aspect=aspect, nu=nu, degree=p, n_modes=n_modes).Omega
        except ValueError as exc:
            if "degree too low" not in str(exc):
                raise
    return out
