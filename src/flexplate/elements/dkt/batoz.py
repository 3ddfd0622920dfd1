r"""Large-rotation triangle with the Batoz DKT bending field: passes the patch test on any mesh.

The SPACAR triangle of Sec. 2 (:class:`~flexplate.elements.dkt.spacar.DKTSpacar`)
interpolates the transverse displacement with the Bazeley-Cheung-Irons-
Zienkiewicz cubic, Eq. (3). That field passes the (equilibrium) patch test
only on meshes made of three families of parallel lines; on other meshes
interior nodes carry O(1) spurious forces under a constant-curvature state
and the element does not converge (see ``docs/elements.md``).

This element keeps everything else of Sec. 2 -- nodes with position and
rotation ``(x, y, z, rx, ry, rz)``, the rigid-motion invariant generalized
strains (1)-(2), the rotation machinery, the analytic force (17) and tangent
(18), the membrane stiffness (9)-(10), the mass (26)-(27) and the convective
forces (28) -- and only replaces the bending stiffness ``S_b`` (6 x 6) on the
strains ``eps_4..eps_9``. Because the nonlinear kernel only sees ``S_b``, the
geometric part ``D_{i,kl} sigma_i`` of the tangent is that of Sec. 2.

What eps_4..eps_9 carry
-----------------------
Linearized about the flat reference, ``e_zi ~ (-w_x, -w_y, 1)_i`` and
``l_j ~ L_j + (w_+ - w_-) e_z``, so ``e_zi . l_j = -(grad w_i - grad w_lin) . L_j``
where ``w_lin`` is the plane through the three nodal displacements. With
``wbar = w - w_lin`` (zero at the nodes)::

    node 1:  grad wbar_1 . (x2 - x1) = eps_8,   grad wbar_1 . (x3 - x1) = eps_7
    node 2:  grad wbar_2 . (x3 - x2) = eps_4,   grad wbar_2 . (x1 - x2) = eps_9
    node 3:  grad wbar_3 . (x1 - x3) = eps_6,   grad wbar_3 . (x2 - x3) = eps_5

i.e. the six strains are the slopes of ``wbar`` along both edges at every
corner (times the edge length); two edge directions fix the nodal gradient,
so the six strains are exactly the nodal gradients of ``wbar``. A nine-
parameter Kirchhoff triangle on (w, w_x, w_y) per node reproduces linear
fields with zero curvature, so its curvature of ``w`` equals that of
``wbar`` -- it is a function of eps_4..eps_9 alone, ``kappa = B eps``.

Bending field: Batoz, Bathe & Ho (1980), DKT
--------------------------------------------
The slope field ``beta ~ grad w`` is quadratic on the six-node triangle,
``beta = sum N_i g_i + sum M_k beta_k`` with ``N_i = L_i (2 L_i - 1)``,
``M_k = 4 L_p L_q`` (edge k between p and q), and the Kirchhoff constraints

- at the corners ``beta_i = g_i = grad w_i``;
- at the mid-side of edge k (unit tangent s, normal n, length l), from the
  cubic w along the edge: ``beta_k . s = 3 (w_q - w_p) / (2 l) - (g_p + g_q) . s / 4``;
- the normal slope varies linearly along the edge: ``beta_k . n = (g_p + g_q) . n / 2``.

Curvatures ``kappa = (beta_x,x, beta_y,y, beta_x,y + beta_y,x)`` are linear;
``S_b = int B^T Ebar B dA`` is integrated exactly by the edge-midpoint rule.
The DKT reproduces every quadratic w exactly, hence constant curvature on
any mesh, and it passes the patch test on arbitrary meshes (Batoz et al.
1980); the tests in ``tests/test_patch.py`` verify this on one-way,
diamond, union-jack, herringbone, perturbed and Delaunay meshes.

Mass: Eq. (27) on the interpolation (20) of Sec. 2, unchanged (the mass only
needs to be consistent with rigid motions and to converge; it does not
enter the patch test). The frequencies converge at O(h^2) on every mesh
family measured (``docs/elements.md``).
"""

from __future__ import annotations

import numpy as np

from ..base import register
from .spacar import _MIDPOINTS, DKTSpacar

# strain index (0..5 for eps_4..eps_9) of the slope at corner i along the edge
# to the next corner (i -> i+1) and to the previous corner (i -> i-1)
_EPS_NEXT = np.array([4, 0, 2])
_EPS_PREV = np.array([3, 5, 1])
# edge k joins corners p = k+1 and q = k+2 (edge k opposite corner k)
_EDGE_P = np.array([1, 2, 0])
_EDGE_Q = np.array([2, 0, 1])


def dkt_slope_field(nodes: np.ndarray) -> np.ndarray:
    """Quadratic DKT slope field on the nine nodal parameters.

    Parameters
    ----------
    nodes : (n, 3, 2) corner coordinates per cell, counter-clockwise.

    Returns
    -------
    (n, 6, 2, 9) array: ``beta`` (2 components) at the six nodes of the
    quadratic triangle (corners 1-3, then mid-sides of edges 1-3) as linear
    functions of ``(w, w_x, w_y)`` per corner, corner-major.
    """
    n = len(nodes)
    beta = np.zeros((n, 6, 2, 3, 3))  # node, comp, corner, (w, gx, gy)
    for i in range(3):
        beta[:, i, 0, i, 1] = 1.0
        beta[:, i, 1, i, 2] = 1.0
    I2 = np.eye(2)
    for k in range(3):
        p, q = _EDGE_P[k], _EDGE_Q[k]
        d = nodes[:, q] - nodes[:, p]
        ell = np.linalg.norm(d, axis=1)
        s = d / ell[:, None]
        ss = s[:, :, None] * s[:, None, :]
        # beta_k = s s^T 3 (w_q - w_p) / (2 l) + (I/2 - 3 s s^T / 4) (g_p + g_q)
        c = 1.5 * s / ell[:, None]
        beta[:, 3 + k, :, q, 0] += c
        beta[:, 3 + k, :, p, 0] -= c
        G = 0.5 * I2 - 0.75 * ss
        beta[:, 3 + k, :, p, 1:] += G
        beta[:, 3 + k, :, q, 1:] += G
    return beta.reshape(n, 6, 2, 9)


def _quadratic_gradients(L):
    """d/dL_m of the six quadratic shape functions at L, (6, 3)."""
    dN = np.zeros((6, 3))
    for i in range(3):
        dN[i, i] = 4.0 * L[i] - 1.0
    for k in range(3):
        p, q = _EDGE_P[k], _EDGE_Q[k]
        dN[3 + k, p] = 4.0 * L[q]
        dN[3 + k, q] = 4.0 * L[p]
    return dN


_DN_AT_MIDPOINTS = np.stack([_quadratic_gradients(L) for L in _MIDPOINTS])  # (3, 6, 3)


def dkt_curvature_nodal(nodes: np.ndarray, points=_MIDPOINTS) -> np.ndarray:
    """DKT curvatures ``(kappa_x, kappa_y, 2 kappa_xy)`` on the nine nodal parameters.

    Parameters
    ----------
    nodes : (n, 3, 2) corner coordinates.
    points : (g, 3) area coordinates of the evaluation points (default: edge midpoints).

    Returns
    -------
    (n, g, 3, 9) array, corner-major ``(w, w_x, w_y)``.
    """
    x, y = nodes[..., 0], nodes[..., 1]
    a = x[:, [2, 0, 1]] - x[:, [1, 2, 0]]
    b = y[:, [2, 0, 1]] - y[:, [1, 2, 0]]
    area = 0.5 * (a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1])
    Dx = -b / (2 * area[:, None])
    Dy = a / (2 * area[:, None])
    dN = _DN_AT_MIDPOINTS if points is _MIDPOINTS else np.stack([_quadratic_gradients(L) for L in points])
    Nx = np.einsum("gam,nm->nga", dN, Dx)
    Ny = np.einsum("gam,nm->nga", dN, Dy)
    beta = dkt_slope_field(nodes)
    kx = np.einsum("nga,naj->ngj", Nx, beta[:, :, 0])
    ky = np.einsum("nga,naj->ngj", Ny, beta[:, :, 1])
    kxy2 = np.einsum("nga,naj->ngj", Ny, beta[:, :, 0]) + np.einsum("nga,naj->ngj", Nx, beta[:, :, 1])
    return np.stack([kx, ky, kxy2], 2)


def strains_to_nodal(nodes: np.ndarray) -> np.ndarray:
    """X (n, 9, 6): nodal parameters ``(w = 0, grad wbar)`` from eps_4..eps_9.

    ``T X = I`` for the linearized strain map T of Eq. (2) restricted to the
    transverse parameters, and ``X T`` removes the plane through the nodes.
    """
    n = len(nodes)
    X = np.zeros((n, 3, 3, 6))
    for i in range(3):
        E = np.stack([nodes[:, (i + 1) % 3] - nodes[:, i], nodes[:, (i + 2) % 3] - nodes[:, i]], 1)  # (n, 2, 2)
        Einv = np.linalg.inv(E)  # grad = Einv @ (eps_next, eps_prev)
        X[:, i, 1:, _EPS_NEXT[i]] = Einv[:, :, 0]
        X[:, i, 1:, _EPS_PREV[i]] = Einv[:, :, 1]
    return X.reshape(n, 9, 6)


@register
class DKTBatoz(DKTSpacar):
    """Large-rotation triangle of Sec. 2 with the Batoz DKT bending stiffness.

    Same nodes, coordinates, strains (1)-(2), nonlinear kernel, mass and
    loads as ``dkt-spacar``; only ``B_curvature`` and ``S_bending`` differ.
    Passes the constant-curvature patch test on any mesh.
    """

    name = "dkt-batoz"
    aliases = ("dkt-lr", "kirchhoff-tri")
    quadrature = "bending: 3-point edge-midpoint rule (exact, DKT curvature linear); mass: closed form Eq. (27)"
    nodal_recovery = "extrapolate"

    def __init__(self, mesh, section, frames=None, drilling=None, bending_strain="eq2", membrane="cst"):
        super().__init__(mesh, section, frames, drilling, bending_strain, membrane)
        P = mesh.nodes[mesh.cells]
        self.B_curvature = np.einsum("ngcj,nje->ngce", dkt_curvature_nodal(P), strains_to_nodal(P))
        mat = section.material
        Ebar = section.D * np.array([[1, mat.nu, 0], [mat.nu, 1, 0], [0, 0, (1 - mat.nu) / 2]])
        self.S_bending = np.einsum("n,ngai,ab,ngbj->nij", self.area / 3.0, self.B_curvature, Ebar, self.B_curvature)
