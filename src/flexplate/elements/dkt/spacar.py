r"""SPACAR discrete Kirchhoff triangle with large displacements and rotations.

Sec. 2 of Schwab, Gerstmayr & Meijaard (DETC2007-34754)::

                 3
                 o            nodes 1, 2, 3: position r_i and triad
                / \             (e_x, e_y, e_z)_i = R_i (e_x, e_y, e_z)_base
          l_2  /   \  l_1     edges l_1 = r3 - r2, l_2 = r1 - r3, l_3 = r2 - r1
              /     \         L_i = 0 on edge i, 1 at node i
             o-------o
             1  l_3  2

Nodal coordinates (6 per node): ``x, y, z`` (position, global axes) and
``rx, ry, rz``, the rotation vector ``psi`` of ``R = R_base exp(skew(psi))``
in the node's base frame (the plate frame), so ``rz`` is the drilling
rotation. The paper's sub-problems (transverse, in-plane) fix it (Sec. 2.1).
In the ``"full"`` problem it is free and carries a small drilling energy, so
the triads (and with them the tangents of the mass, Eq. 21) turn with the
plate about its normal: a plate may spin in its own plane, be welded to a
rigid body or clamped to a rotating hub (``drilling = 0`` keeps the paper's
constraint there too).

Generalized strains, invariant under any rigid motion:

- in-plane, Eq. (1): ``e_i = (l_i.l_i - L_i^2) / (2 L_i)``, i = 1..3;
- bending, Eq. (2): ``e4 = -ez2.l1, e5 = ez3.l1, e6 = -ez3.l2,
  e7 = ez1.l2, e8 = -ez1.l3, e9 = ez2.l3``.

Option ``bending_strain`` (beyond the paper): ``"eq2"`` (default) is Eq. (2); ``"unit-edge"``
takes the edge's direction instead of the edge, ``e_k = s_k L_e ez.l_e / |l_e|``. Both are equal
to first order about the flat reference (so are the linear stiffness and the linear buckling
loads), but Eq. (2)'s strain grows with the edge's stretch ``lam``: on a strip bent by a moment
it is ``lam phi`` (``phi`` the turning per unit of reference length), the energy couples the
stretch to the bending and a pure moment shortens the strip by ``(h phi)^2 / 12``
(``reference.sze2004.rollup_stretched``). The unit-edge strain is ``phi`` itself
(``L sin`` of the angle between the normal and the edge), with no such coupling: the strip
rolls into the circle of radius ``EI / M``.

Drilling (beyond the paper): per cell node i the angle ``phi_i = arg z_i``,
``z_i = sum_a w_a (X_a + i Y_a) (ex_i - i ey_i) . l_a`` (``X_a, Y_a`` the
edge's reference components in the node's reference triad; real weights
``w_a`` with ``sum w_a = 1`` and ``sum w_a e^{2 i theta_a} = 0``), which is
exactly the rotation angle of the polar decomposition of the cell's in-plane
deformation gradient seen in the node's triad: zero in any rigid motion and
under any stretch, blind to the triad's tilt (bending), ``phi_i - omega`` in
the linear range. Energy ``alpha G h A / 6 sum_i phi_i^2`` (option
``drilling = alpha``, default 1, the Hughes-Brezzi choice of a drilling
modulus G): it adds O(alpha (h_e / lambda)^2) to the in-plane stiffness
(FFFF in-plane modes at 16x16 within 0.85 % of the rz-fixed ones), while a
softer drilling lets the triads lag their cells (alpha = 0.01: in-plane modes
up to 20 % low, drilling angles of 0.02 rad in a steady spin).

Option ``membrane`` (beyond the paper): ``"cst"`` (default) is the constant-strain membrane
below; ``"andes"`` is Felippa's optimal membrane triangle with drilling freedoms, its corner
rotations the drilling angles, in place of the drilling penalty (``andes.py``).

Stiffness: in-plane ``S = F^-1`` with the flexibility of Eq. (9); bending
``S_b = int B^T Ebar B dA`` (Eqs. 11-16) from the curvatures of the cubic
field Eq. (3), integrated exactly by the edge-midpoint rule (the curvature
is linear). Energy ``W = e^T S e / 2``; force ``f = D^T S e`` (17); tangent
``K = D^T S D + sum_i s_i d2e_i/dx2`` (18), all derivatives analytic.

Mass: ``M = C^T W C`` (26) with the mass coefficients W of Eq. (27) on the
cubic interpolation (20) of positions and edge tangents (21); ``C`` depends
on the rotations, hence the convective forces of Eq. (28):
``h = C^T W (d2q/dx2 [xdot, xdot])``.
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...rotations import rotate_with_derivatives
from .. import compiled
from ..base import Element, register
from .andes import AndesMembrane
from .drilling import DrillingEnergy
from .inertia import DKTInertia

# Eq. (27): integer mass coefficients, factor rho h A / 10080, on
# q = (x1, t13, t12, x2, t21, t23, x3, t32, t31)
_W27_UPPER = [
    [1936, 208, 208, 712, 76, 136, 712, 136, 76],
    [0, 31, 19, 136, 13, 25, 76, 13, 11],
    [0, 0, 31, 76, 11, 13, 136, 25, 13],
    [0, 0, 0, 1936, 208, 208, 712, 76, 136],
    [0, 0, 0, 0, 31, 19, 136, 13, 25],
    [0, 0, 0, 0, 0, 31, 76, 11, 13],
    [0, 0, 0, 0, 0, 0, 1936, 208, 208],
    [0, 0, 0, 0, 0, 0, 0, 31, 19],
    [0, 0, 0, 0, 0, 0, 0, 0, 31],
]
_u = np.array(_W27_UPPER, dtype=float)
W27 = _u + np.triu(_u, 1).T

# bending strains (2): (edge, node, sign), 0-based
_BEND_EDGE = np.array([0, 0, 1, 1, 2, 2])
_BEND_NODE = np.array([1, 2, 2, 0, 0, 1])
_BEND_SIGN = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
# edge e = r[_EDGE_PLUS[e]] - r[_EDGE_MINUS[e]]
_EDGE_PLUS = np.array([2, 0, 1])
_EDGE_MINUS = np.array([1, 2, 0])

# Eq. (3): each bending shape function as L_p^2 L_s + L1 L2 L3 / 2, (p, s) 0-based
_BEND_SHAPE = [(1, 2), (2, 1), (2, 0), (0, 2), (0, 1), (1, 0)]


def _bending_hessians(L):
    """Hessians in (L1, L2, L3) of the six functions of Eq. (3) at a point L."""
    H = np.zeros((6, 3, 3))
    prod = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            if i != j:
                prod[i, j] = L[3 - i - j]
    for k, (p, s) in enumerate(_BEND_SHAPE):
        H[k, p, p] += 2.0 * L[s]
        H[k, p, s] += 2.0 * L[p]
        H[k, s, p] += 2.0 * L[p]
        H[k] += 0.5 * prod
    return H


_MIDPOINTS = np.array([[0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.5, 0.5, 0.0]])
_HESS_AT_MIDPOINTS = np.stack([_bending_hessians(L) for L in _MIDPOINTS])  # (3, 6, 3, 3)


@register
class DKTSpacar(DKTInertia, DrillingEnergy, AndesMembrane, Element):
    """SPACAR discrete Kirchhoff triangle (Sec. 2, Eqs. 1-28).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    section : Section
        Material and thickness.
    frames : (n_nodes, 3, 3) array, optional
        Base frames of the nodal rotations; default the mesh's plate frame.
    """

    name = "dkt-spacar"
    aliases = ("dkt", "spacar")
    cell_type = "triangle"
    dof_names = ("x", "y", "z", "rx", "ry", "rz")
    position_dofs = (0, 1, 2)
    rotation_dofs = (3, 4, 5)
    subproblems = {
        "transverse": ("x", "y", "rz"),
        "inplane": ("z", "rx", "ry", "rz"),
        "full": (),
    }
    options = {"drilling": 1.0, "bending_strain": "eq2", "membrane": "cst"}
    #: values of the option ``bending_strain``: Eq. (2) or its unit-edge form (module docstring)
    BENDING_STRAINS = ("eq2", "unit-edge")
    #: values of the option ``membrane``: Sec. 2's constant strain, or Felippa's OPT (``andes.py``)
    MEMBRANES = ("cst", "andes")
    edge_conditions = {
        "S": {"x": ("z", "ry"), "y": ("z", "rx")},
        "C": {"x": ("x", "y", "z", "rx", "ry", "rz"), "y": ("x", "y", "z", "rx", "ry", "rz")},
        "M": {"x": ("rx",), "y": ("ry",)},
    }
    quadrature = "bending: 3-point edge-midpoint rule (exact); mass: closed form Eq. (27)"
    #: Eq. (3)'s curvature, not conforming, varies from cell to cell more than within one:
    #: extrapolated to the nodes it is 43 % off on a simply supported square (docs/results.md)
    nodal_recovery = "average"

    @classmethod
    def options_for(cls, subproblem, given=None):
        opts = super().options_for(subproblem, given)
        a = opts["drilling"]
        if isinstance(a, bool) or not isinstance(a, (int, float, np.floating, np.integer)) or not (
                np.isfinite(a) and a >= 0):
            raise InputError(f"drilling = {a!r} is not allowed; allowed: a factor >= 0 of G h A (0 keeps the "
                             "drilling rotation fixed)")
        if opts["bending_strain"] not in cls.BENDING_STRAINS:
            raise InputError(f"bending_strain = {opts['bending_strain']!r} is not allowed; allowed: "
                             f"{', '.join(map(repr, cls.BENDING_STRAINS))}")
        if opts["membrane"] not in cls.MEMBRANES:
            raise InputError(f"membrane = {opts['membrane']!r} is not allowed; allowed: "
                             f"{', '.join(map(repr, cls.MEMBRANES))}")
        if opts["membrane"] == "andes" and a not in (0, cls.options["drilling"]):
            raise InputError(f"drilling = {a!r} is not allowed with membrane = 'andes', whose drilling stiffness is "
                             "Felippa's OPT element's own; allowed: the default (1, rz free) or 0 (rz fixed)")
        if subproblem != "full":
            opts["drilling"] = 0.0  # the paper's sub-problems fix rz (Sec. 2.1)
        return opts

    @classmethod
    def fixed_names(cls, subproblem, options):
        names = cls.subproblems[subproblem]
        if subproblem == "full" and not options.get("drilling", cls.options["drilling"]):
            names = names + ("rz",)
        return names

    def __init__(self, mesh, section, frames=None, drilling=None, bending_strain="eq2", membrane="cst"):
        super().__init__(mesh, section)
        given = {"bending_strain": bending_strain, "membrane": membrane}
        if drilling is not None:
            given["drilling"] = drilling
        opts = self.options_for("full", given)
        self.bending_strain, self.membrane = opts["bending_strain"], opts["membrane"]
        #: Eq. (2) on the edges' unit vectors (option ``bending_strain = "unit-edge"``)
        self.unit_edge = self.bending_strain == "unit-edge"
        #: Felippa's OPT membrane (option ``membrane = "andes"``): it replaces the drilling penalty
        self.andes = self.membrane == "andes"
        self.drilling = float(opts["drilling"])
        P = mesh.nodes[mesh.cells]  # (n, 3, 2) plate coordinates
        xb, yb = P[..., 0], P[..., 1]
        # Eq. (22): a_i = x_k - x_j, b_i = y_k - y_j for (i, j, k) cyclic
        self.a = xb[:, [2, 0, 1]] - xb[:, [1, 2, 0]]
        self.b = yb[:, [2, 0, 1]] - yb[:, [1, 2, 0]]
        self.area = 0.5 * (self.a[:, 1] * self.b[:, 2] - self.a[:, 2] * self.b[:, 1])
        self.length = np.hypot(self.a, self.b)  # L_i of edge i
        mat, h = section.material, section.thickness
        # Eq. (9)-(10): in-plane flexibility and its inverse
        cos = (self.a[:, :, None] * self.a[:, None, :] + self.b[:, :, None] * self.b[:, None, :]) / (
            self.length[:, :, None] * self.length[:, None, :]
        )
        F = (
            self.length[:, :, None]
            * self.length[:, None, :]
            * ((1 + mat.nu) * cos**2 - mat.nu)
            / (mat.E * self.area * h)[:, None, None]
        )
        self.S_membrane = np.linalg.inv(F)
        # Eqs. (11)-(16): curvature of Eq. (3); dL_i/dx = -b_i/2A, dL_i/dy = a_i/2A
        Dx = -self.b / (2 * self.area[:, None])
        Dy = self.a / (2 * self.area[:, None])
        H = _HESS_AT_MIDPOINTS
        kx = np.einsum("ni,gkij,nj->ngk", Dx, H, Dx)
        ky = np.einsum("ni,gkij,nj->ngk", Dy, H, Dy)
        kxy2 = 2.0 * np.einsum("ni,gkij,nj->ngk", Dx, H, Dy)
        self.B_curvature = np.stack([kx, ky, kxy2], 2)  # (n, 3 points, 3, 6)
        Ebar = section.D * np.array([[1, mat.nu, 0], [mat.nu, 1, 0], [0, 0, (1 - mat.nu) / 2]])
        self.S_bending = np.einsum("n,ngai,ab,ngbj->nij", self.area / 3.0, self.B_curvature, Ebar, self.B_curvature)
        self.mass_coefficients = (mat.rho * h * self.area / 10080.0)[:, None, None] * W27
        # tangent coefficients (alpha, beta) of Eq. (21): t = alpha e_x + beta e_y, slots A and B per node
        n0 = np.arange(3)
        tA = np.stack([self.a[:, (n0 + 2) % 3], self.b[:, (n0 + 2) % 3]], -1)
        tB = -np.stack([self.a[:, (n0 + 1) % 3], self.b[:, (n0 + 1) % 3]], -1)
        self.tangent_coefficients = np.stack([tA, tB], 2)  # (n, 3 nodes, 2 slots, 2)
        if frames is None:
            frames = np.broadcast_to(mesh.frame, (mesh.n_nodes, 3, 3))
        self.frames = np.array(frames, dtype=float)
        self.frames0 = self.frames.copy()  # the reference triads (frames are re-based later)
        # drilling: stiffness per cell node, the edges' reference components in each
        # node's reference triad, and the weights that cancel the constant strains
        G = mat.E / (2 * (1 + mat.nu))
        self.drill_stiffness = self.drilling * G * h * self.area / 3.0
        l0 = np.einsum("ij,nej->nei", mesh.frame[:, :2], np.stack([self.a, self.b], -1))  # (n, 3 edges, 3)
        T = self.frames[mesh.cells][..., :2]  # (n, 3 nodes, 3, 2): ex, ey of the reference triads
        self.drill_reference = np.einsum("nica,nec->niea", T, l0)  # (n, node, edge, (X, Y))
        c2 = (self.a**2 - self.b**2) / self.length**2
        s2 = 2 * self.a * self.b / self.length**2
        A3 = np.stack([np.ones_like(c2), s2, c2], 1)  # (n, 3 equations, 3 edges)
        self.drill_weights = np.linalg.solve(A3, np.broadcast_to([1.0, 0.0, 0.0], (len(A3), 3))[..., None])[..., 0] \
            / self.length**2
        if self.andes:
            self._andes_setup(mesh, section)

    # -- configuration ------------------------------------------------------
    def initial_coordinates(self):
        q = np.zeros((self.mesh.n_nodes, 6))
        q[:, :3] = self.mesh.points
        return q.ravel()

    def _split(self, q):
        x = self.gather(q).reshape(-1, 3, 6)
        return x[..., :3], x[..., 3:]

    def node_axes(self, q, axes=(2,), order=2, nodes=None):
        """Rotated base axes of the nodes (all, or ``nodes``) and their derivatives
        in the node's rotation vector: per axis ``(e (m, 3), de (m, 3, 3), dde (m, 3, 3, 3))``."""
        psi = np.asarray(q, dtype=float).reshape(-1, 6)[:, 3:]
        Rb = self.frames
        if nodes is not None:
            psi, Rb = psi[nodes], Rb[nodes]
        y, dy, ddy = rotate_with_derivatives(psi, np.eye(3)[list(axes)])
        return [(np.einsum("nij,nj->ni", Rb, y[:, m]), np.einsum("nij,njk->nik", Rb, dy[:, m]),
                 np.einsum("nij,njkl->nikl", Rb, ddy[:, m]) if order > 1 else None) for m in range(len(axes))]

    def _triad(self, q, axes=(2,), order=2):
        """Rotated base axes and derivatives per cell node: lists over ``axes``."""
        cells = self.mesh.cells
        return [tuple(None if x is None else x[cells] for x in ax) for ax in self.node_axes(q, axes, order)]

    # -- strains ------------------------------------------------------------
    def _edges(self, r):
        return r[:, _EDGE_PLUS] - r[:, _EDGE_MINUS]  # (n, 3, 3)

    def strains(self, q):
        """Generalized strains (n_cells, 9): Eq. (1) then Eq. (2)."""
        r, _ = self._split(q)
        (ez, _, _), = self._triad(q, order=1)
        l = self._edges(r)
        em = (np.einsum("nek,nek->ne", l, l) - self.length**2) / (2 * self.length)
        return np.concatenate([em, self._bending(ez, l)[0]], axis=1)

    def _bending(self, ez, l):
        """Bending strains ``eps_4..9`` (n, 6), Eq. (2) or its unit-edge form, with their factors:
        ``u = ez.l`` (n, 6), the scale ``c = L / |l|`` (1 for Eq. 2) and ``1 / |l|^2`` of each
        strain's edge (n, 6; 0 for Eq. 2), so that ``eps = s c u``."""
        u = np.einsum("nbk,nbk->nb", ez[:, _BEND_NODE], l[:, _BEND_EDGE])
        if not self.unit_edge:
            return _BEND_SIGN * u, u, np.ones_like(u), np.zeros_like(u)
        rho2 = np.einsum("nbk,nbk->nb", l[:, _BEND_EDGE], l[:, _BEND_EDGE])
        c = self.length[:, _BEND_EDGE] / np.sqrt(rho2)
        return _BEND_SIGN * c * u, u, c, 1.0 / rho2

    def plate_strains(self, q):
        """``KirchhoffStrains`` at the edge midpoints (the exact rule of ``S_b``, area / 3 each):
        the constant membrane Green strain that stretches the edges as Eq. (1) does
        (``eps_i / L_i = t_i^T E t_i``) and the curvatures ``B_curvature eps_4..9`` whose energy
        is ``S_b``'s (Eq. (3)'s field here, the Batoz DKT field in ``dkt-batoz``). With the OPT
        membrane the membrane strain is its basic part's mean strain ``eps_CST + B phi``."""
        eps = self.strains(q)
        t = np.stack([self.a, self.b], -1) / self.length[..., None]  # (n, edge, 2) unit tangents
        A = np.stack([t[..., 0] ** 2, t[..., 1] ** 2, t[..., 0] * t[..., 1]], -1)
        em = np.linalg.solve(A, (eps[:, :3] / self.length)[..., None])[..., 0]
        if self.andes:
            em = em + np.einsum("nij,nj->ni", self.B_opt, self.drilling_strains(q))
        kappa = np.einsum("ngcj,nj->ngc", self.B_curvature, eps[:, 3:])
        P = self.mesh.nodes[self.mesh.cells]
        mid = 0.5 * (P[:, [1, 2, 0]] + P[:, [2, 0, 1]])
        n = len(eps)
        return (np.broadcast_to(em[:, None], (n, 3, 3)), kappa,
                np.broadcast_to(self.area[:, None] / 3.0, (n, 3)), mid)

    #: ``Directors``: a bending strain ``L sin theta`` resists the tilt ``theta`` of a director
    #: against its cell with a moment of ``sin 2 theta``, largest at 45 degrees and falling beyond
    max_director_tilt = np.pi / 4

    def director_tilt(self, q):
        """Angle per cell node (n_cells, 3) [rad] between the node's director ``ez`` and the
        normal of the cell's facet (NaN for a collapsed facet). The bending strains (2) are the
        same for the director mirrored about an edge: Newton's path can land on that branch."""
        r, _ = self._split(q)
        (ez, _, _), = self._triad(q, order=1)
        n = np.cross(r[:, 1] - r[:, 0], r[:, 2] - r[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            n = n / np.linalg.norm(n, axis=1, keepdims=True)
        return np.arccos(np.clip(np.einsum("nic,nc->ni", ez, n), -1.0, 1.0))

    def _stress(self, eps):
        return np.concatenate(
            [
                np.einsum("nij,nj->ni", self.S_membrane, eps[:, :3]),
                np.einsum("nij,nj->ni", self.S_bending, eps[:, 3:]),
            ],
            axis=1,
        )

    def strain_energy(self, q):
        if compiled.enabled(self.mesh.n_cells):
            from ..compiled import dkt

            return dkt.kernel(self, q, False)[0]
        eps = self.strains(q)
        W = 0.5 * np.einsum("ni,ni->n", eps, self._stress(eps))
        if self.andes:
            W = W + self._andes_energy(eps[:, :3], self.drilling_strains(q))
        elif self.drilling:
            W = W + 0.5 * self.drill_stiffness * np.einsum("ni,ni->n", *(2 * [self.drilling_strains(q)]))
        return W

    def _strain_jacobian(self, r, ez, G, l, bend):
        """D = d eps / d x, (n, 9, 3 nodes, 6); ``bend`` is :meth:`_bending`'s."""
        n = len(r)
        Dm = np.zeros((n, 9, 3, 6))
        for e in range(3):
            g = l[:, e] / self.length[:, e, None]
            Dm[:, e, _EDGE_PLUS[e], :3] += g
            Dm[:, e, _EDGE_MINUS[e], :3] -= g
        _, u, c, ir2 = bend
        for k in range(6):
            e, nd, s = _BEND_EDGE[k], _BEND_NODE[k], _BEND_SIGN[k]
            sc = (s * c[:, k])[:, None]
            # d(c u)/dl = c (ez - u l / |l|^2): the scale's derivative (zero for Eq. 2)
            g = sc * (ez[:, nd] - (u[:, k] * ir2[:, k])[:, None] * l[:, e])
            Dm[:, 3 + k, _EDGE_PLUS[e], :3] += g
            Dm[:, 3 + k, _EDGE_MINUS[e], :3] -= g
            Dm[:, 3 + k, nd, 3:] += sc * np.einsum("nc,nci->ni", l[:, e], G[:, nd])
        return Dm

    def _kernel(self, q, want_tangent=True):
        if compiled.enabled(self.mesh.n_cells):  # the same, compiled (elements.compiled.dkt)
            from ..compiled import dkt

            return dkt.kernel(self, q, want_tangent)[1:]
        r, _ = self._split(q)
        (ez, G, H), = self._triad(q, order=2 if want_tangent else 1)
        l = self._edges(r)
        em = (np.einsum("nek,nek->ne", l, l) - self.length**2) / (2 * self.length)
        bend = self._bending(ez, l)
        eps = np.concatenate([em, bend[0]], axis=1)
        sig = self._stress(eps)
        n = len(r)
        D = self._strain_jacobian(r, ez, G, l, bend).reshape(n, 9, 18)
        Kd = None
        if self.andes:  # the OPT membrane's coupling to the drilling angles, its stresses in sig
            dsig, fd, Kd = self._andes(q, r, l, em, D[:, :3], want_tangent)
            sig[:, :3] += dsig
        elif self.drilling:
            fd, Kd = self._drilling(q, r, l, want_tangent)
        f = np.einsum("nix,ni->nx", D, sig)
        if self.andes or self.drilling:
            f = f + fd
        if not want_tangent:
            return f, None
        # D^T S D as batched matmuls (a three-operand einsum is several times slower here)
        Dm, Db = D[:, :3], D[:, 3:]
        K = np.swapaxes(Dm, 1, 2) @ (self.S_membrane @ Dm)
        K += np.swapaxes(Db, 1, 2) @ (self.S_bending @ Db)
        K = K + self._geometric(sig, l, ez, G, H, bend)
        return f, (K if Kd is None else K + Kd)

    def _geometric(self, sig, l, ez, G, H, bend):
        """``sum_i s_i d2e_i/dx2`` (the second term of Eq. 18) for the stresses ``sig`` (n, 9);
        ``bend`` is :meth:`_bending`'s."""
        n = len(sig)
        Kg = np.zeros((n, 3, 6, 3, 6))
        I3 = np.eye(3)
        for e in range(3):
            c = (sig[:, e] / self.length[:, e])[:, None, None] * I3
            p, m = _EDGE_PLUS[e], _EDGE_MINUS[e]
            Kg[:, p, :3, p, :3] += c
            Kg[:, m, :3, m, :3] += c
            Kg[:, p, :3, m, :3] -= c
            Kg[:, m, :3, p, :3] -= c
        _, u, cu, ir2 = bend
        for k in range(6):
            e, nd, s = _BEND_EDGE[k], _BEND_NODE[k], _BEND_SIGN[k]
            sk = (s * sig[:, 3 + k] * cu[:, k])[:, None, None]
            p, m = _EDGE_PLUS[e], _EDGE_MINUS[e]
            Gs = sk * G[:, nd]  # d ez / d psi, (n, 3, 3)
            if self.unit_edge:
                # the scale L / |l|: d2/dl2 of c u and the part of d2/dl dpsi it adds
                le, ezk, uk, r2 = l[:, e], ez[:, nd], u[:, k, None, None], ir2[:, k, None, None]
                Hll = sk * r2 * (-(ezk[:, :, None] * le[:, None, :] + le[:, :, None] * ezk[:, None, :])
                                 - uk * I3 + 3.0 * uk * r2 * le[:, :, None] * le[:, None, :])
                Kg[:, p, :3, p, :3] += Hll
                Kg[:, m, :3, m, :3] += Hll
                Kg[:, p, :3, m, :3] -= Hll
                Kg[:, m, :3, p, :3] -= Hll
                Gs = Gs - sk * r2 * le[:, :, None] * np.einsum("nc,nci->ni", le, G[:, nd])[:, None, :]
            Kg[:, p, :3, nd, 3:] += Gs
            Kg[:, m, :3, nd, 3:] -= Gs
            Kg[:, nd, 3:, p, :3] += np.swapaxes(Gs, 1, 2)
            Kg[:, nd, 3:, m, :3] -= np.swapaxes(Gs, 1, 2)
            Kg[:, nd, 3:, nd, 3:] += sk * np.einsum("nc,ncij->nij", l[:, e], H[:, nd])
        return Kg.reshape(n, 18, 18)

    def stress_stiffness(self, q, du):
        """The geometric stiffness at ``q`` of the stresses of the linearized strain increment
        along ``du``: ``sum_i s_i d2e_i/dx2`` with ``s = S (de/dx) du`` (and the drilling's
        ``k phi`` term with ``phi`` linearized), per cell (n, 18, 18). About the stress-free
        reference it is the ``K_sigma`` of linear buckling, linear in ``du``."""
        r, _ = self._split(q)
        (ez, G, H), = self._triad(q, order=2)
        l = self._edges(r)
        n = len(r)
        bend = self._bending(ez, l)
        D = self._strain_jacobian(r, ez, G, l, bend).reshape(n, 9, 18)
        dx = self.gather(du)
        de = (D @ dx[..., None])[..., 0]
        sig = self._stress(de)
        if self.andes:
            dsig, _, Kd = self._andes(q, r, l, de[:, :3], D[:, :3], True, du=dx)
            sig[:, :3] += dsig
            return self._geometric(sig, l, ez, G, H, bend) + Kd
        K = self._geometric(sig, l, ez, G, H, bend)
        if self.drilling:
            K = K + self._drilling(q, r, l, True, du=dx)[1]
        return K

    def internal_force(self, q):
        return self._kernel(q, want_tangent=False)[0]

    def tangent(self, q):
        return self._kernel(q)[1]

    def force_and_tangent(self, q):
        return self._kernel(q)

    # -- inertia ------------------------------------------------------------
    def _tangent_vectors(self, q, order):
        """Edge tangents (21) per cell node and slot with psi-derivatives."""
        (ex, dex, ddex), (ey, dey, ddey) = self._triad(q, axes=(0, 1), order=order)
        al = self.tangent_coefficients[..., 0]  # (n, 3, 2)
        be = self.tangent_coefficients[..., 1]
        t = al[..., None] * ex[:, :, None] + be[..., None] * ey[:, :, None]
        dt = al[..., None, None] * dex[:, :, None] + be[..., None, None] * dey[:, :, None]
        ddt = None
        if order > 1:
            ddt = al[..., None, None, None] * ddex[:, :, None] + be[..., None, None, None] * ddey[:, :, None]
        return t, dt, ddt

    # -- loads and results ------------------------------------------------------
    def edge_load(self, nodes, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0)):
        """Lumped line load: each node takes half of its adjacent segments' lengths."""
        nodes = np.asarray(nodes)
        P = self.mesh.nodes[nodes]
        seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
        w = np.zeros(len(nodes))
        w[:-1] += seg / 2
        w[1:] += seg / 2
        out = np.zeros((self.mesh.n_nodes, 6))
        out[nodes, :3] += w[:, None] * (self.mesh.frame @ np.asarray(force, float))
        out[nodes, 3:] += w[:, None] * np.asarray(moment, float)
        return out.ravel()

    def node_slopes(self, q):
        psi = np.asarray(q, dtype=float).reshape(-1, 6)[:, 3:]
        y, _, _ = rotate_with_derivatives(psi, np.eye(3)[[2]])
        n = np.einsum("nij,nj->ni", self.frames, y[:, 0]) @ self.mesh.frame  # normal in plate axes
        return np.column_stack([-n[:, 0] / n[:, 2], -n[:, 1] / n[:, 2]])

    def rebase(self, q):
        """``(q', frames')``: the frames turned by the rotation vectors, which ``q'`` zeroes
        (``NodeRotations.rebase``; ``self.frames`` unchanged)."""
        x = np.array(q, dtype=float).reshape(-1, 6)
        frames = self._rate_maps(x[:, 3:])[0].copy()  # R = R_b exp(psi), kept from the momenta at q
        x[:, 3:] = 0.0
        return x.ravel(), frames

    def rigid_rates(self, q, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)):
        """Closed form: positions ``v_origin + omega x (x - origin)``, rotation vectors
        ``psi_dot = J_r(psi)^-1 R^T omega`` (``R = R_b exp(psi)`` the node triad)."""
        x = np.asarray(q, dtype=float).reshape(-1, 6)
        w = np.asarray(omega, float)
        out = np.empty_like(x)
        out[:, :3] = np.asarray(v_origin, float) + np.cross(w, x[:, :3] - np.asarray(origin, float))
        R, Jinv = self._rate_maps(x[:, 3:])
        out[:, 3:] = np.einsum("nij,nj->ni", Jinv, np.einsum("nji,j->ni", R, w))
        return out.ravel()

    def _rate_maps(self, psi):
        """``(R, J_r(psi)^-1)`` of the rotation vectors ``psi`` in the current frames; those of the
        last call again at the same ``psi`` and frames (the six rigid motions of the momenta)."""
        from ...rotations import expmap, right_jacobian_inverse

        last = self.__dict__.get("_last_rate_maps")
        if last is not None and np.array_equal(last[0], psi) and np.array_equal(last[1], self.frames):
            return last[2]
        maps = (self.frames @ expmap(psi), right_jacobian_inverse(psi))
        self._last_rate_maps = (psi.copy(), np.array(self.frames), maps)
        return maps

    def rigid_motions(self):
        """At the reference (psi = 0, reference triads ``frames0``, the plate frame on a bare
        layout instance): positions ``omega x (x - c)`` or a translation, ``psi_dot = R0^T omega``."""
        R0 = getattr(self, "frames0", None)
        if R0 is None:
            R0 = np.broadcast_to(self.mesh.frame, (self.mesh.n_nodes, 3, 3))
        x = self.mesh.points - self.mesh.points.mean(axis=0)
        out = np.zeros((6, self.mesh.n_nodes, 6))
        for k, e in enumerate(self.mesh.frame.T):
            out[k, :, :3] = e
            out[3 + k, :, :3] = np.cross(e, x)
            out[3 + k, :, 3:] = np.einsum("nji,j->ni", R0, e)
        return out.reshape(6, -1)

    def rigid_configuration(self, Q, t):
        """The reference configuration after ``x -> Q x + t``, in the current frames."""
        from ...rotations import logmap

        x = np.zeros((self.mesh.n_nodes, 6))
        x[:, :3] = self.mesh.points @ np.asarray(Q, float).T + t
        x[:, 3:] = logmap(np.swapaxes(self.frames, 1, 2) @ np.asarray(Q, float) @ self.frames0)
        return x.ravel()

    def state(self):
        return self.frames.copy()

    def reference_state(self):
        return self.frames0.copy()

    def set_state(self, state):
        self.frames = np.array(state, dtype=float)

    def rigid_transform(self, q, Q, t):
        from ...rotations import expmap, logmap

        x = np.array(q, dtype=float).reshape(-1, 6)
        x[:, :3] = x[:, :3] @ np.asarray(Q).T + t
        Rb = self.frames
        x[:, 3:] = logmap(np.swapaxes(Rb, 1, 2) @ Q @ Rb @ expmap(x[:, 3:]))
        return x.ravel()

    def linear_slopes(self, dq):
        """Slopes (dw/dx, dw/dy) of a small increment ``dq`` about the reference state."""
        psi = np.asarray(dq, dtype=float).reshape(-1, 6)[:, 3:]
        return np.column_stack([-psi[:, 1], psi[:, 0]])
