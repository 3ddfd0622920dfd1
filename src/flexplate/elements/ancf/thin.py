r"""ANCF thin plate element ("ANCFtp"), Sec. 3 of DETC2007-34754.

4-node rectangle, 9 coordinates per node (Eq. 31): position and the two
in-plane slopes, global components::

     4 o-----------o 3      e^(i) = [r, r_x, r_y]^(i)              (31)
       |           |        r(xi, eta) = S_tp(xi, eta) e            (29)
       |  midplane |        S_tp: 12-term incomplete cubic, ancf/shape.py
     1 o-----------o 2

Strain energy Eq. (40), the midplane only (Kirchhoff): membrane Green strains
(38) and curvatures (39)

    eps_m = (E_xx, E_yy, 2 E_xy)|_(zeta=0),    E = (F^T F - I) / 2, F = [r_x, r_y]
    kappa_ab = n . r_,ab / |n|^3,  n = r_x x r_y,  kappa = (k_xx, k_yy, 2 k_xy)
    W = int_A [ h/2 eps_m^T D2 eps_m + h^3/24 kappa^T D2 kappa ] dA        (40), (41)

integrated with ``gauss`` x ``gauss`` Gauss points (5 x 5: reproduces Table 4
to every printed digit, docs/ancf.md). Force and tangent are the exact
gradient and Hessian of W (HOTINT differentiated the force numerically,
Eq. 42). For the bending part we use that kappa is linear in the second
derivatives: with the bending moments ``M = h^3/12 D2 kappa`` held fixed,
``sum_k M_k kappa_k = phi(n, mbar) = n . mbar / |n|^3``, ``mbar = sum_k M_k r_,k``,
so the geometric stiffness is the Hessian of one scalar function phi of n
(bilinear in r_x, r_y) and of mbar (linear in e).

Option ``curvature``: ``"eq39"`` (default, as printed: ``n . r_,ab / |n|^3``) or
``"unit-normal"`` (``n . r_,ab / |n|``, the second fundamental form with the
unit normal). They agree to first order about the flat reference (the paper's
tables are the same), but under in-plane stretch Eq. (39) scales the
curvature by ``|n|^-2``: a strip rolled up by an end moment then carries a
mesh-independent 0.5 % tip error that the unit normal removes
(docs/dynamics.md). Both use ``phi = n . mbar / |n|^p`` below with p = 3 or 1.

Mass Eq. (35): ``rho h int S^T S dA``, constant, exact by default (option
``mass_rule=n``: n x n Gauss points, shape.ANCFPlate).
"""

from __future__ import annotations

from functools import cached_property
from typing import ClassVar

import numpy as np

from ...errors import InputError
from .. import compiled
from ..base import register
from . import gram
from .green import add_geometric, field_kernel, green_parts, green_strains, isotropic_voigt, linear_green_stress
from .shape import ANCFPlate, gauss_square


def _skew(v, out=None):
    """[v]x with [v]x w = v x w, (..., 3, 3); written into ``out`` if given."""
    S = np.zeros(v.shape + (3,)) if out is None else out
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


@register
class ANCFThinPlate(ANCFPlate):
    """ANCF thin plate (Eqs. 29-31, 33-35, 38-41), Dmitrochenko-Pogorelov/Dufva-Shabana type."""

    name = "ancf-tp"
    aliases = ("ancftp",)
    slots = 3
    dof_names: ClassVar[tuple[str, ...]] = ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "y_y", "z_y")
    spatial_vectors: ClassVar[tuple[tuple[int, int, int], ...]] = ((0, 1, 2), (3, 4, 5), (6, 7, 8))
    subproblems = {
        "transverse": (),
        "inplane": ("z", "z_x", "z_y"),
        "full": (),
    }
    edge_conditions = {
        # Eq. (43) for an edge along x, by analogy along y
        "S": {"x": ("y", "z", "y_x", "z_x"), "y": ("x", "z", "x_y", "z_y")},
        # Sec. 3.1: everything except the stretch perpendicular to the edge
        "C": {"x": ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "z_y"),
              "y": ("x", "y", "z", "y_x", "z_x", "x_y", "y_y", "z_y")},
        # mirror symmetry of the transverse field: zero normal slope
        "M": {"x": ("z_y",), "y": ("z_x",)},
    }
    #: Gauss points per direction of the stiffness integration
    gauss = 5
    quadrature = "stiffness: 5 x 5 Gauss; mass: 4 x 4 Gauss (exact; option mass_rule = n: n x n)"

    options = {**ANCFPlate.options, "curvature": "eq39"}
    _CURVATURE_POWER = {"eq39": 3, "unit-normal": 1}

    @classmethod
    def options_for(cls, subproblem, given=None):
        opts = super().options_for(subproblem, given)
        if opts["curvature"] not in cls._CURVATURE_POWER:
            raise InputError(f"curvature = {opts['curvature']!r} is not allowed; allowed: "
                             f"{', '.join(map(repr, cls._CURVATURE_POWER))}")
        return opts

    def __init__(self, mesh, section, gauss=None, mass_rule="exact", curvature="eq39"):
        super().__init__(mesh, section, mass_rule)
        self.curvature = self.options_for("full", {"curvature": curvature})["curvature"]
        self.power = self._CURVATURE_POWER[self.curvature]
        if gauss is not None:
            self.gauss = int(gauss)
        self.points, _ = gauss_square(self.gauss)
        m = section.material
        h = section.thickness
        self.D_membrane = h * section.plane_stress()
        self.D_bending = h**3 / 12.0 * section.plane_stress()
        lam = m.E * m.nu / (1 - m.nu**2)
        assert np.allclose(isotropic_voigt(lam, m.G, 2) * h, self.D_membrane)

    # -- the points' shape functions, built when a kernel first needs them (a modal analysis of a
    # uniform mesh evaluates one cell of another instance: this one serves the layout only)
    @cached_property
    def _point_data(self):
        pts, w = gauss_square(self.gauss)
        N, G, H = self.shape(pts)  # (n, P, A[, 2 | 3]), A = 12 (16 for ancf-tp48)
        Phi = np.ascontiguousarray(np.concatenate([np.swapaxes(G, 2, 3), np.swapaxes(H, 2, 3)], 2))
        return N, Phi, w[None, :] * self.maps.detJ[:, None]

    @property
    def N(self) -> np.ndarray:
        """(n, P, A): the shape functions at the stiffness's points."""
        return self._point_data[0]

    @property
    def Phi(self) -> np.ndarray:
        """(n, P, 5, A): shape-function rows of the fields r_x, r_y, r_xx, r_yy, 2 r_xy."""
        return self._point_data[1]

    @property
    def G(self) -> np.ndarray:
        """(n, P, A, 2): dN/dX, a transposed view of ``Phi``."""
        return np.swapaxes(self.Phi[:, :, :2], 2, 3)

    @property
    def H(self) -> np.ndarray:
        """(n, P, A, 3): (N_xx, N_yy, 2 N_xy), a transposed view of ``Phi``."""
        return np.swapaxes(self.Phi[:, :, 2:], 2, 3)

    @property
    def weights(self) -> np.ndarray:
        """(n, P): the points' weights |J| dA [m^2]."""
        return self._point_data[2]

    # -- kinematics ---------------------------------------------------------------------------
    def _fields(self, q):
        """X (n, P, 5, 3): rows r_x, r_y (F^T) and r_xx, r_yy, 2 r_xy at the points."""
        return self.Phi @ self._vectors(q)[:, None]

    def _curvature(self, rx, ry, m):
        n = np.cross(rx, ry)
        s = np.sqrt(np.einsum("...i,...i->...", n, n))
        g = n / (s**self.power)[..., None]  # n / |n|^p
        kappa = (m @ g[..., None])[..., 0]
        return n, s, g, kappa

    def strains(self, q):
        """(n_cells, n_points, 6): (E_xx, E_yy, 2 E_xy, k_xx, k_yy, 2 k_xy), Eqs. (38), (39)."""
        X = self._fields(q)
        return np.concatenate([green_strains(np.swapaxes(X[:, :, :2], 2, 3)),
                               self._curvature(X[:, :, 0], X[:, :, 1], X[:, :, 2:])[3]], -1)

    def plate_strains(self, q):
        """``KirchhoffStrains``: the Green membrane strains (38) and curvatures (39) at the Gauss
        points of the stiffness, their areas ``w |J|`` and reference positions."""
        eps = self.strains(q)
        pts = self.maps.centre[:, None, :] + np.einsum("nak,pk->npa", self.maps.J, self.points)
        return eps[..., :3], eps[..., 3:], self.weights, pts

    def discrete_gradient(self, q0, q1, tangent=False):
        """``DiscreteGradient``: the cells' internal forces (n_cells, 36) of the energy-momentum
        scheme between ``q0`` and ``q1`` (``elements.ancf.gram``): ``f . (q1 - q0)`` is the change
        of the strain energy, and ``f`` is orthogonal to the rigid motions of the mean state; with
        ``tangent`` also their derivative in ``q1`` (n_cells, 36, 36), else None."""
        args = (self.Phi, self._vectors(q0), self._vectors(q1), self.weights, self.D_membrane, self.D_bending,
                float(self.power))
        return gram.discrete_gradient(*args), gram.discrete_gradient_tangent(*args) if tangent else None

    # -- energy, force, tangent ---------------------------------------------------------------
    def _kernel(self, q, want_tangent=True):
        if compiled.enabled(self.mesh.n_cells):
            return self._compiled_kernel(q, want_tangent)
        return field_kernel(self.Phi, self._vectors(q), self._point_kernel, want_tangent)

    def _compiled_kernel(self, q, want_tangent):
        """``_kernel`` by the compiled kernel (elements.compiled.ancf_thin), equal to round-off."""
        from ..compiled import ancf_thin as jit

        n, k = self.mesh.n_cells, 3 * self.n_vectors
        W, f = np.empty(n), np.empty((n, k))
        K = np.empty((n, k, k)) if want_tangent else np.empty((1, k, k))
        jit.cells(self.Phi, np.ascontiguousarray(self._vectors(q)), np.ascontiguousarray(self.weights),
                  self.D_membrane, self.D_bending, float(self.power), want_tangent, W, f, K, compiled.threads_for(n))
        return W, f, K if want_tangent else None

    def _point_kernel(self, cells, X, want_tangent):
        """Eq. (40) at the points and its derivatives with respect to the fields X = (r_x, r_y, m_k).

        Membrane: the Green-strain kernel on (r_x, r_y) (``green_parts``: factor rows ``Y = Lt J``
        with ``D_m = Lt^T diag(sgn) Lt`` and ``wt S``). Bending, with ``phi(n, m) = n . m / |n|^p``,
        ``kappa_k = phi(n, m_k)``, ``n = r_x x r_y``, the moments ``M = D_b kappa`` and
        ``mbar = sum_k M_k m_k``: ``sum_k M_k kappa_k = phi(n, mbar)``, so by the chain rule through
        ``Z = (d kappa/dX, dn/dX, d mbar/dX, Y)`` (12 x 15 per point)

            dw = wt (S_ij r_j)_i + wt M^T d kappa/dX,
            d kappa_k/d(r_x, r_y, m_l) = (r_y x p_k, p_k x r_x, delta_kl g)
            d2w = Z^T wt [[D_b, 0, 0], [0, d2 phi/d(n, mbar)^2, 0], [0, 0, diag(sgn)]] Z
                  + wt (S_ij I3 + pbar . d2n/dX^2)

        with ``p_k = d phi/dn (n, m_k)``, ``g = n / |n|^p``, ``pbar = d phi/dn (n, mbar)``; the last two
        terms (stresses and moments held fixed: the geometric part) live in the (r_x, r_y) block,
        ``pbar . d2n/dr_x dr_y = -[pbar]x``.
        """
        wt = self.weights[cells]
        w, dw_m, wS, Ym, wsgn = green_parts(X[:, :, :2], wt, self.D_membrane, want_tangent)
        rx, ry, m = X[:, :, 0], X[:, :, 1], X[:, :, 2:]
        nvec, s, g, kappa = self._curvature(rx, ry, m)
        Mb = kappa @ self.D_bending.T  # bending moments
        w = w + 0.5 * wt * np.einsum("...s,...s->...", kappa, Mb)
        pk, Z = self._curvature_rows(rx, ry, nvec, s, g, m)
        dw = np.swapaxes(((wt[..., None] * Mb)[..., None, :] @ Z[..., :3, :]).reshape(s.shape + (3, 5)), -1, -2)
        dw[:, :, :2] += dw_m
        if not want_tangent:
            return w, dw, None
        return w, dw, self._hessian(Z, wt, Mb, m, pk, nvec, s, wS, (Ym, wsgn))

    def _stress_point_kernel(self, cells, X, dX):
        """The geometric part of the Hessian (stresses and moments held fixed) for the membrane
        stresses and bending moments of the strains linearized along dX: ``K_sigma``."""
        wt = self.weights[cells]
        wS = linear_green_stress(X[:, :, :2], dX[:, :, :2], wt, self.D_membrane)
        rx, ry, m = X[:, :, 0], X[:, :, 1], X[:, :, 2:]
        nvec, s, g, _ = self._curvature(rx, ry, m)
        pk, Z = self._curvature_rows(rx, ry, nvec, s, g, m)
        dkappa = Z[..., :3, :] @ np.swapaxes(dX, -1, -2).reshape(s.shape + (15, 1))  # columns (c, field)
        Mb = dkappa[..., 0] @ self.D_bending.T
        return np.zeros(s.shape), np.zeros(X.shape), self._hessian(Z, wt, Mb, m, pk, nvec, s, wS, None)

    def _curvature_rows(self, rx, ry, nvec, s, g, m):
        """``d phi/dn`` of each curvature (``p_k``) and the rows ``Z = (d kappa/dX, dn/dX, d mbar/dX, Y)``
        (..., 12, 15) with the kappa and n rows filled; columns ``5 c + field``."""
        p = self.power
        sp, sp2 = s**p, s ** (p + 2)  # |n|^p, |n|^(p+2)
        nm = (m @ nvec[..., None])[..., 0]
        pk = m / sp[..., None, None] - p * (nm / sp2[..., None])[..., None] * nvec[..., None, :]  # d kappa_k / dn
        Z = np.zeros(s.shape + (12, 3, 5))  # rows kappa_k, n, mbar, Y; columns (component, field)
        _skew(-ry, out=Z[..., 3:6, :, 0])  # dn/dr_x
        _skew(rx, out=Z[..., 3:6, :, 1])  # dn/dr_y
        Z[..., :3, :, :2] = (pk @ Z[..., 3:6, :, :2].reshape(s.shape + (3, 6))).reshape(s.shape + (3, 3, 2))
        for k in range(3):
            Z[..., k, :, 2 + k] = g
        return pk, Z.reshape(s.shape + (12, 15))

    def _hessian(self, Z, wt, Mb, m, pk, nvec, s, wS, material):
        """``Z^T mid Z`` plus the geometric terms, for moments ``Mb`` and membrane stresses ``wS``;
        ``material = (Ym, wsgn)`` adds the material part (the bending law on the kappa rows, the
        membrane factor rows Y), None leaves it out (``K_sigma``)."""
        p = self.power
        sp, sp2 = s**p, s ** (p + 2)
        I3 = np.eye(3)
        Z4 = Z.reshape(s.shape + (12, 3, 5))
        for c in range(3):
            Z4[..., 6 + c, c, 2:] = Mb  # d mbar_c / d m_k,c = M_k
        mbar = (Mb[..., None, :] @ m)[..., 0, :]
        pbar = (Mb[..., None, :] @ pk)[..., 0, :]  # d phi/dn at mbar
        nmbar = np.einsum("...i,...i->...", nvec, mbar)
        nn = nvec[..., :, None] * nvec[..., None, :]
        mn = mbar[..., :, None] * nvec[..., None, :]
        wpp = wt[..., None, None]
        mid = np.zeros(s.shape + (12, 12))
        mid[..., 3:6, 3:6] = wpp * (  # d2 phi / dn2
            -p / sp2[..., None, None] * (mn + np.swapaxes(mn, -1, -2))
            - p * (nmbar / sp2)[..., None, None] * I3
            + p * (p + 2) * (nmbar / s ** (p + 4))[..., None, None] * nn
        )
        mid[..., 3:6, 6:9] = wpp * (I3 / sp[..., None, None] - p * nn / sp2[..., None, None])  # d2 phi / dn dmbar
        mid[..., 6:9, 3:6] = mid[..., 3:6, 6:9]
        if material is not None:
            Ym, wsgn = material
            Z4[..., 9:, :, :2] = Ym.reshape(s.shape + (3, 3, 2))
            mid[..., :3, :3] = wpp * self.D_bending
            mid[..., range(9, 12), range(9, 12)] = wsgn
        hess = np.swapaxes(Z, -1, -2) @ (mid @ Z)  # (nb, P, 15, 15), index 5 c + field
        add_geometric(hess, wS)
        h4 = hess.reshape(s.shape + (3, 5, 3, 5))
        Pb = wpp * _skew(pbar)
        h4[..., 0, :, 1] -= Pb
        h4[..., 1, :, 0] += Pb
        return hess
