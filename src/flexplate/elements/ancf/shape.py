r"""Shared machinery of the ANCF plate elements (Sec. 3 of DETC2007-34754).

Reference element and nodal coordinates::

        eta
         ^
     4 o-----------o 3        corners (xi_i, eta_i) = (-1,-1), (1,-1), (1,1), (-1,1),
       |           |          counter-clockwise as in mesh.rectangle_quads
       |     +---> xi         per node: r, r_x, r_y   (thin plate, Eq. 31)
       |           |                    r, r_x, r_y, r_z (fully parametrized, Eq. 30)
     1 o-----------o 2

**In-plane field.** Each component of r is interpolated with the 12-term
incomplete cubic (the Adini/ACM space of refs. [12], [18])::

    {1, xi, eta, xi^2, xi eta, eta^2, xi^3, xi^2 eta, xi eta^2, eta^3, xi^3 eta, xi eta^3}

The shape functions are *derived* here, in rational arithmetic, from the 12
nodal interpolation conditions on the reference square: at each corner the
value and the two reference slopes r_xi, r_eta. The physical slopes enter
through the (affine) cell map X = X_c + J xi, Eq. (33)-(34):
``r_xi = J00 r_x + J10 r_y``, ``r_eta = J01 r_x + J11 r_y``; for a rectangle of
size a x b, ``J = diag(a/2, b/2)``, so ``r_x = r_xi * 2/a``. Derivatives with
respect to the plate coordinates use ``d/dX = J^-T d/dxi``.

**Transverse field** (fully parametrized element only): ``zeta h/2 * sum_i
L_i(xi, eta) r_z^(i)`` with the bilinear L_i, zeta in [-1, 1], so the nodal
``r_z`` is the gradient with respect to the physical thickness coordinate z.

Every interpolated quantity is a sum ``sum_a N_a(X) e_a`` of scalar shape
functions times nodal *vectors* e_a (3 global components each); vector
``a = node * n_slots + slot`` with slots (r, r_x, r_y[, r_z]), so the cell
coordinate index is ``3 a + component``: exactly the node-major layout of
``dof_names`` = (x, y, z, x_x, y_x, z_x, ...).

This module also holds the parts the two elements share: the Green-strain
kernel for a linear law in Voigt notation (energy density, gradient and
Hessian including the geometric part, per Gauss point and with respect to the
interpolated gradients), the assembly of such point kernels into element
energy, force and tangent (``field_kernel``: every field is ``sum_a Phi_a e_a``,
so the tangent has the Kronecker structure ``Phi^T d2w Phi`` per component),
the constant mass Eq. (35), consistent edge loads, slopes and rigid motions.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np

from ...errors import InputError, MeshError
from ..base import Element, RigidMotionsFromTransform
from .green import field_kernel

#: exponents (p, q) of xi^p eta^q, in the order of the paper's list
MONOMIALS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3), (3, 1), (1, 3))
#: reference corners, counter-clockwise
CORNERS = ((-1, -1), (1, -1), (1, 1), (-1, 1))


def _falling(p: int, d: int) -> int:
    """p (p-1) ... (p-d+1): the coefficient of d/dx^d x^p."""
    out = 1
    for k in range(d):
        out *= p - k
    return out


def _solve_rational(A, B):
    """Solve A X = B exactly (Gauss-Jordan over Fractions)."""
    n = len(A)
    M = [list(map(Fraction, A[i])) + list(map(Fraction, B[i])) for i in range(n)]
    for c in range(n):
        piv = next(r for r in range(c, n) if M[r][c] != 0)
        M[c], M[piv] = M[piv], M[c]
        pv = M[c][c]
        M[c] = [v / pv for v in M[c]]
        for r in range(n):
            if r != c and M[r][c] != 0:
                f = M[r][c]
                M[r] = [a - f * b for a, b in zip(M[r], M[c])]
    return [row[n:] for row in M]


def hermite_coefficients(monomials, kinds) -> tuple[tuple[Fraction, ...], ...]:
    """Monomial coefficients of the reference shape functions of the nodal conditions ``kinds``
    (derivative orders ``(d_xi, d_eta)`` at each corner), exact.

    Row ``m`` (monomial) and column ``k`` (nodal condition ``len(kinds) i + kind`` at corner i):
    ``N_k = sum_m C[m][k] P_m``. Built from the interpolation conditions V C = I with
    ``V[len(kinds) i + kind][m] = (d^kind P_m)(corner i)``.
    """
    V = []
    for xi, eta in CORNERS:
        for dx, dy in kinds:
            V.append(
                [
                    _falling(p, dx) * _falling(q, dy) * Fraction(xi) ** max(p - dx, 0) * Fraction(eta) ** max(q - dy, 0)
                    if p >= dx and q >= dy
                    else Fraction(0)
                    for p, q in monomials
                ]
            )
    n = len(monomials)
    I = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    C = _solve_rational(V, I)
    return tuple(tuple(r) for r in C)


#: nodal conditions of the incomplete cubic: value, d/dxi, d/deta
CUBIC_KINDS = ((0, 0), (1, 0), (0, 1))
#: the bicubic (tensor Hermite) space of ancf-tp48: xi^p eta^q, p, q <= 3
BICUBIC_MONOMIALS = tuple((p, q) for p in range(4) for q in range(4))
#: its nodal conditions: value, d/dxi, d/deta and the twist d2/dxi deta
BICUBIC_KINDS = ((0, 0), (1, 0), (0, 1), (1, 1))


@lru_cache(maxsize=1)
def cubic_coefficients() -> tuple[tuple[Fraction, ...], ...]:
    """Monomial coefficients of the 12 reference shape functions, exact (``hermite_coefficients``
    of ``MONOMIALS`` with the kinds value, d/dxi, d/deta: column ``3 i + kind``)."""
    return hermite_coefficients(MONOMIALS, CUBIC_KINDS)


@lru_cache(maxsize=1)
def bicubic_coefficients() -> tuple[tuple[Fraction, ...], ...]:
    """Monomial coefficients of the 16 bicubic Hermite shape functions, exact (columns
    ``4 i + kind``, kinds value, d/dxi, d/deta, d2/dxi deta at corner i)."""
    return hermite_coefficients(BICUBIC_MONOMIALS, BICUBIC_KINDS)


_C_CUBIC = np.array(cubic_coefficients(), dtype=float)  # (12 monomials, 12 functions)
_C_BICUBIC = np.array(bicubic_coefficients(), dtype=float)  # (16 monomials, 16 functions)
#: derivative orders evaluated: value, xi, eta, xixi, xieta, etaeta
DERIVS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))


def _reference(pts, derivs, monomials, C, kinds):
    pts = np.asarray(pts, dtype=float)
    xi, eta = pts[..., 0], pts[..., 1]
    out = []
    for dx, dy in derivs:
        P = np.stack(
            [
                _falling(p, dx) * _falling(q, dy) * xi ** max(p - dx, 0) * eta ** max(q - dy, 0)
                if p >= dx and q >= dy
                else np.zeros_like(xi)
                for p, q in monomials
            ],
            -1,
        )
        out.append((P @ C).reshape(pts.shape[:-1] + (4, kinds)))
    return np.stack(out)


def cubic_reference(pts: np.ndarray, derivs=DERIVS) -> np.ndarray:
    """Reference cubic shape functions and derivatives at points.

    Returns ``(len(derivs), ..., 4 nodes, 3 kinds)``; kinds: value, xi-slope,
    eta-slope functions of each corner.
    """
    return _reference(pts, derivs, MONOMIALS, _C_CUBIC, 3)


def bicubic_reference(pts: np.ndarray, derivs=DERIVS) -> np.ndarray:
    """Reference bicubic Hermite shape functions and derivatives at points:
    ``(len(derivs), ..., 4 nodes, 4 kinds)``; kinds: value, xi-slope, eta-slope, twist."""
    return _reference(pts, derivs, BICUBIC_MONOMIALS, _C_BICUBIC, 4)


def bilinear_reference(pts: np.ndarray) -> np.ndarray:
    """Bilinear L_i and derivatives (value, xi, eta): ``(3, ..., 4)``."""
    pts = np.asarray(pts, dtype=float)
    xi, eta = pts[..., 0, None], pts[..., 1, None]
    ci = np.array(CORNERS, dtype=float)
    a, b = 1 + xi * ci[:, 0], 1 + eta * ci[:, 1]
    return np.stack([a * b / 4, ci[:, 0] * b / 4, a * ci[:, 1] / 4])


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [-1, 1]."""
    return np.polynomial.legendre.leggauss(int(n))


def gauss_square(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss rule on [-1, 1]^2: points (n^2, 2), weights (n^2,)."""
    x, w = gauss(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel()]), np.outer(w, w).ravel()


class CellMaps:
    """Affine maps X = X_c + J xi of parallelogram cells (rectangles in the paper).

    Attributes: ``J`` (n, 2, 2) with ``J[:, alpha, k] = dX_alpha/dxi_k``,
    ``Jinv``, ``detJ`` (n,), ``centre`` (n, 2).
    """

    def __init__(self, mesh):
        P = mesh.nodes[mesh.cells]  # (n, 4, 2)
        skew = P[:, 0] + P[:, 2] - P[:, 1] - P[:, 3]
        scale = np.max(np.ptp(mesh.nodes, axis=0))
        bad = np.nonzero(np.abs(skew).max(axis=1) > 1e-10 * scale)[0]
        if bad.size:
            raise MeshError(
                f"cell {bad[0]} (nodes {mesh.cells[bad[0]].tolist()}) is not a parallelogram; the ANCF plate "
                "elements need rectangular (at least parallelogram) cells"
            )
        self.J = np.stack([(P[:, 1] - P[:, 0]) / 2, (P[:, 3] - P[:, 0]) / 2], axis=2)
        self.detJ = np.linalg.det(self.J)
        self.Jinv = np.linalg.inv(self.J)
        self.centre = P.mean(axis=1)

    def slot_map(self, cells=slice(None)) -> np.ndarray:
        """T (n, 3 slots, 3 kinds): physical slot functions from reference kinds.

        ``N_r = N_val``; ``N_{r_x} = J00 N_xi + J01 N_eta``; ``N_{r_y} = J10 N_xi + J11 N_eta``.
        """
        J = self.J[cells]
        T = np.zeros(J.shape[:1] + (3, 3))
        T[:, 0, 0] = 1.0
        T[:, 1, 1:] = J[:, 0, :]
        T[:, 2, 1:] = J[:, 1, :]
        return T


def mapped_cubic(maps: CellMaps, pts: np.ndarray, cells=slice(None), second: bool = True):
    """Physical shape functions of the 12 nodal vectors (node-major, slots r, r_x, r_y).

    ``pts``: (P, 2) common to all cells or (n, P, 2) per cell.
    Returns N (n, P, 12), G (n, P, 12, 2) = dN/dX, and if ``second``
    H (n, P, 12, 3) = (N_xx, N_yy, 2 N_xy).
    """
    R = cubic_reference(pts, DERIVS if second else DERIVS[:3])  # (d, [n,] P, 4, 3)
    return map_reference(R, maps.slot_map(cells), maps.Jinv[cells], second)


def map_reference(R: np.ndarray, T: np.ndarray, Ji: np.ndarray, second: bool = True):
    """Physical shape functions from reference ones: ``R`` (d, [n,] P, 4, kinds) the reference
    functions and derivatives (value, xi, eta[, xixi, xieta, etaeta]), ``T`` (n, slots, kinds) the
    slot map (physical slot functions as combinations of the reference kinds), ``Ji`` (n, 2, 2)
    the inverse Jacobians. Returns N (n, P, A), G (n, P, A, 2), H (n, P, A, 3) or None,
    A = 4 slots, node-major."""
    # products written out (broadcast matmul and elementwise 2 x 2 maps): einsum's contractions
    # over five axes cost more than the rest of a modal analysis of a uniform mesh
    Tt = np.swapaxes(T, 1, 2)  # (n, kinds, slots)
    phys = (R[:, None] if R.ndim == 4 else R) @ Tt[None, :, None]  # (d, n, P, 4, slots)
    n, P = phys.shape[1], phys.shape[2]
    A = 4 * T.shape[1]
    phys = phys.reshape(len(R), n, P, A)
    N = phys[0]
    J = Ji[:, None, None]  # (n, 1, 1, 2, 2)
    G = np.stack([phys[1] * J[..., 0, 0] + phys[2] * J[..., 1, 0],
                  phys[1] * J[..., 0, 1] + phys[2] * J[..., 1, 1]], -1)  # d/dX_q = Jinv[k, q] d/dxi_k
    if not second:
        return N, G, None
    # d2/dX_q dX_r = Jinv[k, q] Jinv[l, r] d2/dxi_k dxi_l
    a, b, c = phys[3], phys[4], phys[5]

    def second_derivative(q, r):
        return (a * J[..., 0, q] * J[..., 0, r] + b * (J[..., 0, q] * J[..., 1, r] + J[..., 1, q] * J[..., 0, r])
                + c * J[..., 1, q] * J[..., 1, r])

    H = np.stack([second_derivative(0, 0), second_derivative(1, 1), 2.0 * second_derivative(0, 1)], -1)
    return N, G, H


def mapped_bilinear(maps: CellMaps, pts: np.ndarray, cells=slice(None)):
    """Bilinear L_i (n, P, 4) and dL/dX (n, P, 4, 2)."""
    R = bilinear_reference(pts)  # (3, [n,] P, 4)
    Ji = maps.Jinv[cells]
    n = Ji.shape[0]
    if R.ndim == 3:
        R = np.broadcast_to(R[:, None], (3, n) + R.shape[1:])
    dref = np.stack([R[1], R[2]], -1)
    return np.array(R[0]), np.einsum("npik,nkq->npiq", dref, Ji)


# --- the shared element base ---------------------------------------------------------------------
class ANCFPlate(RigidMotionsFromTransform, Element):
    """Common part of the ANCF plate elements: layout, mass, loads, slopes, rigid motions.

    Subclasses set ``slots`` (number of nodal vectors per node: 3 or 4) and
    implement the strain energy.
    """

    cell_type = "quad"
    position_dofs = (0, 1, 2)
    #: the in-plane gradients x_x, y_x, z_x, x_y, y_y, z_y (``Slopes``), after the position
    slope_dofs = (3, 4, 5, 6, 7, 8)
    constant_mass = True
    slots: int = 3
    #: the slots of the midplane field (the others: the fully parametrized plate's director r_z)
    field_slots: int = 3
    #: Gauss points per direction of the exact mass integration (integrand degree 6 per direction)
    mass_gauss = 4
    #: ``mass_rule``: in-plane integration of the mass Eq. (35), "exact" (``mass_gauss`` x ``mass_gauss``
    #: Gauss points, exact for the bicubic products) or an int n >= 2 (n x n Gauss points, inexact for
    #: n < 4; a single 1x1 element's mass is singular for n = 3, rank 36 of 48, docs/ancf.md);
    #: the thickness is integrated exactly in both cases. ``mass_rule=3`` is the rule that reproduces the
    #: ANCFfp eigenvalue tables of the paper (docs/ancf.md#quadrature)
    options = {"mass_rule": "exact"}

    @classmethod
    def options_for(cls, subproblem, given=None):
        opts = super().options_for(subproblem, given)
        opts["mass_rule"] = cls.check_mass_rule(opts["mass_rule"])
        return opts

    @staticmethod
    def check_mass_rule(rule):
        """The validated ``mass_rule``: "exact" or an integer n >= 2 (returned as int).

        One point is refused: it gives a rigid rotation about the plate normal no kinetic
        energy (the velocity vanishes at the centre), so ``K - sigma M`` would be singular.
        """
        if isinstance(rule, str) and rule == "exact":
            return rule
        if isinstance(rule, (int, np.integer)) and not isinstance(rule, (bool, np.bool_)) and rule >= 2:
            return int(rule)
        raise InputError(f"mass_rule = {rule!r} is not allowed; allowed: 'exact' (the default) or an integer "
                         "n >= 2 (n x n Gauss points in the plane, the thickness exact)")

    def shape(self, pts, cells=slice(None), second=True):
        """The midplane field's physical shape functions at reference points ``pts``: N (n, P, A),
        dN/dX (n, P, A, 2) and, with ``second``, (N_xx, N_yy, 2 N_xy) (n, P, A, 3) of the
        ``A = 4 field_slots`` nodal vectors of a cell (the 12-term incomplete cubic here)."""
        return mapped_cubic(self.maps, pts, cells, second)

    @property
    def director(self) -> bool:
        """The nodes carry a director r_z beside the midplane field's slots."""
        return self.slots > self.field_slots

    # energy, force and tangent come together from one kernel ``_kernel(q, want_tangent)``
    # returning (W, f, K) per cell, so that the three derive from one expression
    def strain_energy(self, q):
        # a time step records the energy of the iterate whose force it evaluated last: that
        # evaluation computed it already (one kernel pass in five of a modified-Newton step)
        last = self.__dict__.get("_last_energy")
        if last is not None and last[0].shape == np.shape(q) and np.array_equal(last[0], q):
            return last[1].copy()
        return self._kernel(q, want_tangent=False)[0]

    def internal_force(self, q):
        return self._remember(q, self._kernel(q, want_tangent=False))[1]

    def tangent(self, q):
        return self._remember(q, self._kernel(q))[2]

    def force_and_tangent(self, q):
        _, f, K = self._remember(q, self._kernel(q))
        return f, K

    def _remember(self, q, out):
        """``out`` of ``_kernel(q)``, its cells' energies kept with a copy of ``q``."""
        self.__dict__["_last_energy"] = (np.array(q, dtype=float, copy=True), out[0])
        return out

    def __init__(self, mesh, section, mass_rule="exact"):
        super().__init__(mesh, section)
        self.mass_rule = self.check_mass_rule(mass_rule)
        self.maps = CellMaps(mesh)
        self._mass_cells = None

    # -- layout -----------------------------------------------------------------------------
    @property
    def n_vectors(self) -> int:
        return 4 * self.slots

    def _vectors(self, q) -> np.ndarray:
        """Nodal vectors per cell, (n_cells, 4 * slots, 3)."""
        return self.gather(q).reshape(self.mesh.n_cells, self.n_vectors, 3)

    def stress_stiffness(self, q, du):
        """The geometric stiffness at ``q`` of the stresses of the strains linearized along ``du``
        (stresses and moments of the increment held fixed, the material part left out), per cell:
        about the stress-free reference the ``K_sigma`` of linear buckling, linear in ``du``."""
        de = self._vectors(du)

        def point_kernel(cells, X, want_tangent):
            return self._stress_point_kernel(cells, X, self.Phi[cells] @ de[cells, None])

        return field_kernel(self.Phi, self._vectors(q), point_kernel, True)[2]

    def initial_coordinates(self):
        fr = self.mesh.frame
        q = np.zeros((self.mesh.n_nodes, self.slots, 3))
        q[:, 0] = self.mesh.points
        for s in range(1, self.slots):
            q[:, s] = fr[:, s - 1]
        return q.ravel()

    def rigid_transform(self, q, Q, t):
        x = np.array(q, dtype=float).reshape(self.mesh.n_nodes, self.slots, 3) @ np.asarray(Q, float).T
        x[:, 0] += np.asarray(t, float)
        return x.ravel()

    def rigid_rates(self, q, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)):
        """Closed form: ``v_origin + omega x (r - origin)`` for positions, ``omega x g`` for gradients."""
        x = np.asarray(q, dtype=float).reshape(self.mesh.n_nodes, self.slots, 3)
        w = np.asarray(omega, float)
        out = np.empty_like(x)  # omega x x, by components (np.cross costs more than the products here)
        out[..., 0] = w[1] * x[..., 2] - w[2] * x[..., 1]
        out[..., 1] = w[2] * x[..., 0] - w[0] * x[..., 2]
        out[..., 2] = w[0] * x[..., 1] - w[1] * x[..., 0]
        out[:, 0] += np.asarray(v_origin, float) - np.cross(w, np.asarray(origin, float))
        return out.ravel()

    # -- mass, Eq. (35) ----------------------------------------------------------------------
    def _scalar_mass(self) -> np.ndarray:
        """rho int N_a N_b dV per cell, (n, A, A), computed once for all cells: in-plane with
        ``mass_rule`` ("exact": ``mass_gauss`` x ``mass_gauss`` Gauss points; n: n x n), z analytically."""
        if self._mass_cells is None:
            rho, h = self.section.material.rho, self.section.thickness
            pts, w = gauss_square(self.mass_gauss if self.mass_rule == "exact" else self.mass_rule)
            N, _, _ = self.shape(pts, second=False)
            wa = w[None, :] * self.maps.detJ[:, None]
            n, fs = self.mesh.n_cells, self.field_slots
            m = np.zeros((n, 4, self.slots, 4, self.slots))
            m[:, :, :fs, :, :fs] = rho * h * np.einsum("np,npa,npb->nab", wa, N, N).reshape(n, 4, fs, 4, fs)
            if self.director:
                # r_z enters as z L_i(xi, eta): int z^2 dz = h^3 / 12, int z dz = 0
                L, _ = mapped_bilinear(self.maps, pts)
                m[:, :, 3, :, 3] = rho * h**3 / 12 * np.einsum("np,npi,npj->nij", wa, L, L)
            self._mass_cells = m.reshape(n, self.n_vectors, self.n_vectors)
        return self._mass_cells

    def mass(self, q=None):
        m = self._scalar_mass()
        n, A = m.shape[0], m.shape[1]
        return np.einsum("nab,cd->nacbd", m, np.eye(3)).reshape(n, 3 * A, 3 * A)

    # -- loads and results ------------------------------------------------------------------
    def _edge_segments(self, nodes):
        """(cell, local i, local j) of each consecutive node pair along an edge."""
        index = {}
        cells = self.mesh.cells
        for c in range(len(cells)):
            for k in range(4):
                index[(int(cells[c, k]), int(cells[c, (k + 1) % 4]))] = (c, k, (k + 1) % 4)
                index[(int(cells[c, (k + 1) % 4]), int(cells[c, k]))] = (c, (k + 1) % 4, k)
        out = []
        for p, q in zip(nodes[:-1], nodes[1:]):
            try:
                out.append(index[(int(p), int(q))])
            except KeyError:
                raise InputError(f"nodes {p} and {q} are not joined by a cell edge; give the edge's nodes in order") from None
        return out

    def _edge_points(self, nodes, t):
        """Cells (s,) and reference points (s, k, 2) at parameters ``t`` in [0, 1] along each segment."""
        segs = self._edge_segments(nodes)
        ci = np.array(CORNERS, dtype=float)
        t = np.asarray(t, dtype=float)
        a, b = ci[[s[1] for s in segs]], ci[[s[2] for s in segs]]
        return np.array([s[0] for s in segs]), a[:, None] * (1 - t[None, :, None]) + b[:, None] * t[None, :, None]

    #: where a bending moment on an edge does its work: "slope" (the midplane slopes, theta_y = -dw/dx)
    #: or "director" (the transverse gradient r_z of the fully parametrized element)
    moment_on = "slope"

    def edge_load(self, nodes, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0)):
        """Consistent uniform line load along a straight edge (nodes in order).

        Virtual work per length: ``f . delta r + m . delta theta`` with, in plate
        axes (e1, e2, e3) and the linearized rotation of the midplane,
        ``delta theta_x = e3 . delta r_y``, ``delta theta_y = -e3 . delta r_x``,
        ``delta theta_z = (e2 . delta r_x - e1 . delta r_y) / 2``; integrated
        along the edge with the element's own shape functions (4 Gauss points,
        exact for the cubic edge traces). With ``moment_on = "director"`` the
        bending moments work on the director: ``delta theta_x = -e2 . delta r_z``,
        ``delta theta_y = e1 . delta r_z`` (a through-thickness linear traction).
        """
        nodes = np.asarray(nodes, dtype=int)
        t, w = gauss(4)
        cells, pts = self._edge_points(nodes, (1 + t) / 2)
        P = self.mesh.nodes
        length = np.linalg.norm(P[nodes[1:]] - P[nodes[:-1]], axis=1)
        wt = w[None, :] * length[:, None] / 2
        N, G, _ = self.shape(pts, cells, second=False)
        fr = self.mesh.frame
        e1, e2, e3 = fr[:, 0], fr[:, 1], fr[:, 2]
        f_glob = fr @ np.asarray(force, float)
        mx, my, mz = np.asarray(moment, float)
        ns = len(cells)
        vec = np.zeros((ns, 4, self.slots, 3))
        pos = np.einsum("sp,spa->sa", wt, N)[..., None] * f_glob
        gx = np.einsum("sp,spa->sa", wt, G[..., 0])[..., None]
        gy = np.einsum("sp,spa->sa", wt, G[..., 1])[..., None]
        pos = pos + mz * 0.5 * (gx * e2 - gy * e1)
        if self.moment_on == "director" and self.director:
            L, _ = mapped_bilinear(self.maps, pts, cells)
            lw = np.einsum("sp,spi->si", wt, L)[..., None]
            vec[:, :, 3] += lw * (-mx * e2 + my * e1)
        else:
            pos = pos + mx * gy * e3 - my * gx * e3
        fs = self.field_slots
        vec[:, :, :fs] += pos.reshape(ns, 4, fs, 3)
        out = np.zeros((self.mesh.n_nodes, self.slots, 3))
        np.add.at(out, self.mesh.cells[cells], vec)
        return out.ravel()

    #: Gauss points per direction of the follower pressure: ``N (r_x x r_y)`` has degree 8 per
    #: direction on the bicubic field, integrated exactly by 5
    pressure_gauss = 5

    def pressure_force(self, q, p):
        """``PressureLoads``: a follower pressure ``p`` [Pa] on the deformed midplane, along
        ``n = r_x x r_y`` (``n dA_0`` is the deformed area element: ``p > 0`` pushes along the
        normal of the counter-clockwise cells). Per cell ``f_a = int p N_a (r_x x r_y) dA_0`` and its
        derivative ``df_a/de_b = int p N_a (-[r_y]x N_b,x + [r_x]x N_b,y) dA_0`` (not symmetric: a
        follower load), for the midplane slots (the director's rows and columns zero)."""
        from ...rotations import skew

        pts, w = gauss_square(self.pressure_gauss)
        N, G, _ = self.shape(pts, second=False)  # (n, P, A), (n, P, A, 2)
        n, fs, S = self.mesh.n_cells, self.field_slots, self.slots
        e = self._vectors(q).reshape(n, 4, S, 3)[:, :, :fs].reshape(n, 4 * fs, 3)
        rx, ry = G[..., 0] @ e, G[..., 1] @ e  # (n, P, 3)
        wt = p * w[None, :] * self.maps.detJ[:, None]
        f = np.einsum("np,npa,npi->nai", wt, N, np.cross(rx, ry))
        K = (np.einsum("np,npa,npb,npij->naibj", wt, N, G[..., 0], -skew(ry))
             + np.einsum("np,npa,npb,npij->naibj", wt, N, G[..., 1], skew(rx)))
        fo = np.zeros((n, 4, S, 3))
        fo[:, :, :fs] = f.reshape(n, 4, fs, 3)
        Ko = np.zeros((n, 4, S, 3, 4, S, 3))
        Ko[:, :, :fs, :, :, :fs] = K.reshape(n, 4, fs, 3, 4, fs, 3)
        k = 12 * S
        return fo.reshape(n, k), Ko.reshape(n, k, k)

    def edge_trace(self, q, nodes, t):
        """The interpolated fields at points along a straight edge.

        Parameters
        ----------
        q : (n_dofs,) coordinates (or a displacement increment: the fields are linear in q)
        nodes : the edge's nodes in order
        t : (k,) parameters in [0, 1] along each segment between consecutive nodes

        Returns
        -------
        r, r_x, r_y : (n_segments, k, 3) position and its derivatives along the plate axes
            e1, e2 [m, -]; and r_z : (n_segments, k, 3) the director (the fully parametrized
            element) or None.
        """
        cells, pts = self._edge_points(np.asarray(nodes, dtype=int), t)
        N, G, _ = self.shape(pts, cells, second=False)
        X = np.asarray(q, dtype=float).reshape(self.mesh.n_nodes, self.slots, 3)[self.mesh.cells[cells]]
        fs = self.field_slots
        pos = X[:, :, :fs].reshape(len(cells), 4 * fs, 3)
        r, r_x, r_y = (np.einsum("ska,sai->ski", S, pos) for S in (N, G[..., 0], G[..., 1]))
        r_z = None
        if self.director:
            L, _ = mapped_bilinear(self.maps, pts, cells)
            r_z = np.einsum("ska,sai->ski", L, X[:, :, 3])
        return r, r_x, r_y, r_z

    def node_slopes(self, q):
        """(dw/dx, dw/dy) at the nodes: plate-normal components of r_x and r_y."""
        x = np.asarray(q, dtype=float).reshape(self.mesh.n_nodes, self.slots, 3)
        e3 = self.mesh.frame[:, 2]
        return np.column_stack([x[:, 1] @ e3, x[:, 2] @ e3])

    def linear_slopes(self, dq):
        return self.node_slopes(dq)
