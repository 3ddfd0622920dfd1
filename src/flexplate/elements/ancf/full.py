r"""ANCF fully parametrized plate element ("ANCFfp"), Sec. 3 of DETC2007-34754,
and a variant without Poisson thickness locking ("ancf-fp-nl").

4-node rectangle, 12 coordinates per node (Eq. 30): position and the three
slopes, global components::

            zeta = +1
       4 o-----------o 3       e^(i) = [r, r_x, r_y, r_z]^(i)                  (30)
       |  r_z ^      |         r(xi, eta, zeta) = S_fp e                        (29)
       |      |      |           = sum S_a(xi, eta) e_a                        (cubic, ancf/shape.py)
       1 o-----------o 2           + zeta h/2 sum_i L_i(xi, eta) r_z^(i)       (bilinear L_i)
            zeta = -1          z = zeta h/2 over the thickness h

Strain energy Eq. (37) with the full Green strain (36) of the 3-D
deformation gradient ``F = [r_x, r_y, r_z]`` (material axes = plate axes):

    eps = (E_xx, E_yy, E_zz, 2 E_yz, 2 E_xz, 2 E_xy),   E = (F^T F - I) / 2   (36)
    W = 1/2 int_V eps^T D eps dV                                              (37)

``ancf-fp``: D is the isotropic 3-D law (Lame lambda, mu). The thickness strain
E_zz is constant through the thickness (r_z does not depend on zeta), so under
bending the plate cannot contract/expand across the thickness: the bending
stiffness tends to the plane-strain value, too stiff by
(1 - nu)^2 / (1 - 2 nu) (Poisson thickness locking, Sec. 4).

``ancf-fp-nl``: the in-plane strains (E_xx, E_yy, 2 E_xy) carry the plane-stress
law D2 of Eq. (41) and are decoupled from the thickness strain, which carries
the uniaxial modulus E; transverse shear keeps mu. This is the decoupled /
plane-stress-reduced law used against Poisson locking in the ANCF literature
(the "nu = 0 for the thickness coupling" idea of Sopanen & Mikkola [14],
made consistent for plates: the in-plane response is exactly plane stress;
cf. the split of the elastic forces by Gerstmayr & Shabana [15, 16] for beams).
The kernel is the same Green-strain kernel with another D, so its force and
tangent are exact as well.

Integration: ``gauss = (n, nz)``: n x n Gauss points in the plane and nz
through the thickness (the energy is quartic in zeta: nz = 3 is exact; the
tables, all linear about the flat state, need only nz >= 2). docs/ancf.md
records which rule reproduces Tables 1, 2, 5-8 and 10. Mass Eq. (35):
``rho [h int S^T S dA  (+) h^3/12 int L^T L dA]`` (the zeta terms
integrate analytically; the coupling int z dz vanishes), in the plane exact
by default; option ``mass_rule=n``: n x n Gauss points in the plane (the
paper's ANCFfp eigenvalue tables need ``mass_rule=3``, docs/ancf.md).
"""

from __future__ import annotations

import numpy as np

from .. import compiled
from ..base import register
from .green import add_geometric, field_kernel, green_kernel, green_strains, isotropic_voigt, linear_green_stress
from .shape import ANCFPlate, gauss_square, mapped_bilinear, mapped_cubic
from .shape import gauss as gauss_rule

_ALL = ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "y_y", "z_y", "x_z", "y_z", "z_z")


@register
class ANCFFullPlate(ANCFPlate):
    """ANCF fully parametrized plate (Eqs. 29, 30, 32-37), Mikkola-Shabana type."""

    name = "ancf-fp"
    aliases = ("ancffp",)
    slots = 4
    dof_names = _ALL
    spatial_vectors = ((0, 1, 2), (3, 4, 5), (6, 7, 8), (9, 10, 11))
    subproblems = {
        "transverse": (),
        # Sec. 3.1 last paragraph, with the subscripts of Eq. (43): z, z_x, z_y and x_z, y_z
        "inplane": ("z", "z_x", "z_y", "x_z", "y_z"),
        "full": (),
    }
    edge_conditions = {
        "S": {"x": ("y", "z", "y_x", "z_x"), "y": ("x", "z", "x_y", "z_y")},
        # Sec. 3.1: all but the stretch perpendicular to the edge and the thickness stretch r_z,z
        "C": {"x": tuple(n for n in _ALL if n not in ("y_y", "z_z")),
              "y": tuple(n for n in _ALL if n not in ("x_x", "z_z"))},
        "M": {"x": ("z_y",), "y": ("z_x",)},
    }
    #: Gauss points (in-plane per direction, through the thickness)
    gauss = (4, 3)
    quadrature = ("stiffness: 4 x 4 x 3 Gauss; mass: 4 x 4 Gauss in-plane (exact; option mass_rule = n: n x n), "
                  "thickness analytic (exact)")

    def __init__(self, mesh, section, gauss=None, mass_rule="exact"):
        super().__init__(mesh, section, mass_rule)
        if gauss is not None:
            self.gauss = tuple(int(g) for g in gauss)
        ng, nz = self.gauss
        pts, w = gauss_square(ng)
        zeta, wz = gauss_rule(nz)
        h = section.thickness
        N, G2, _ = mapped_cubic(self.maps, pts, second=False)  # (n, P2, 12[, 2])
        L, GL = mapped_bilinear(self.maps, pts)  # (n, P2, 4[, 2])
        n, P2 = N.shape[:2]
        z = zeta * h / 2  # (nz,)
        G = np.zeros((n, P2, nz, 4, 4, 3))
        G[..., :3, :2] = G2.reshape(n, P2, 1, 4, 3, 2)
        G[..., 3, :2] = z[None, None, :, None, None] * GL[:, :, None]
        G[..., 3, 2] = L[:, :, None]
        #: (n, P, 3, 16): d/dx, d/dy, d/dz of the 16 nodal vectors' shape functions (rows of F^T);
        #: ``G`` (n, P, 16, 3) is the transposed view
        self.Phi = np.ascontiguousarray(np.swapaxes(G.reshape(n, P2 * nz, 16, 3), 2, 3))
        self.G = np.swapaxes(self.Phi, 2, 3)
        self.weights = (w[None, :, None] * wz[None, None, :] * (h / 2) * self.maps.detJ[:, None, None]).reshape(n, -1)
        self.points = np.column_stack([np.repeat(pts, nz, axis=0), np.tile(zeta, P2)])
        self.D = self.material_matrix(section)

    @staticmethod
    def material_matrix(section) -> np.ndarray:
        """Isotropic 3-D law on (E_xx, E_yy, E_zz, 2E_yz, 2E_xz, 2E_xy)."""
        m = section.material
        return isotropic_voigt(m.lame_lambda, m.G, 3)

    def _F(self, q):
        """Deformation gradient (n, P, 3, 3): global component, material direction."""
        return np.swapaxes(self.Phi @ self._vectors(q)[:, None], 2, 3)

    def strains(self, q):
        """Green strains (n_cells, n_points, 6), Voigt order of Eq. (36)."""
        return green_strains(self._F(q))

    def section_stresses(self, q):
        """``SolidSection``: Eq. (36)'s strains and ``D`` times them at the stiffness' Gauss points."""
        ng, nz = self.gauss
        n = self.mesh.n_cells
        E = self.strains(q).reshape(n, ng * ng, nz, 6)
        pts, w = gauss_square(ng)
        zeta, wz = gauss_rule(nz)
        h = self.section.thickness
        xy = self.maps.centre[:, None, :] + np.einsum("nak,pk->npa", self.maps.J, pts)
        return E @ self.D.T, E, zeta * h / 2, wz * h / 2, (w[None, :] * self.maps.detJ[:, None], xy)

    def _kernel(self, q, want_tangent=True):
        if compiled.enabled(self.mesh.n_cells):
            return self._compiled_kernel(q, want_tangent)
        return field_kernel(self.Phi, self._vectors(q), self._point_kernel, want_tangent)

    def _compiled_kernel(self, q, want_tangent):
        """``_kernel`` by the compiled kernel (elements.compiled.ancf_full), equal to round-off."""
        from ..compiled import ancf_full as jit

        n, k = self.mesh.n_cells, 3 * self.n_vectors
        W, f = np.empty(n), np.empty((n, k))
        K = np.empty((n, k, k)) if want_tangent else np.empty((1, k, k))
        jit.cells(self.Phi, np.ascontiguousarray(self._vectors(q)), np.ascontiguousarray(self.weights),
                  np.ascontiguousarray(self.D, dtype=float), want_tangent, W, f, K, compiled.threads_for(n))
        return W, f, K if want_tangent else None

    def _point_kernel(self, cells, X, want_tangent):
        """Eq. (37) at the points: X = (r_x, r_y, r_z) rows."""
        return green_kernel(X, self.weights[cells], self.D, want_tangent)

    def _stress_point_kernel(self, cells, X, dX):
        """The geometric part ``S_ij I3`` of the Hessian for the stresses of the strains linearized along dX."""
        hess = np.zeros(X.shape[:2] + (9, 9))
        add_geometric(hess, linear_green_stress(X, dX, self.weights[cells], self.D))
        return np.zeros(X.shape[:2]), np.zeros(X.shape), hess



@register
class ANCFFullPlateNL(ANCFFullPlate):
    """ANCF fully parametrized plate with the decoupled plane-stress law (no Poisson thickness locking)."""

    name = "ancf-fp-nl"
    aliases = ("ancffp-nl",)

    @staticmethod
    def material_matrix(section) -> np.ndarray:
        """Plane stress D2 (41) on (E_xx, E_yy, 2E_xy), E on E_zz, mu on the transverse shears."""
        m = section.material
        D = np.zeros((6, 6))
        c = m.E / (1 - m.nu**2)
        D[:2, :2] = c * np.array([[1.0, m.nu], [m.nu, 1.0]])
        D[5, 5] = m.G
        D[2, 2] = m.E
        D[3, 3] = D[4, 4] = m.G
        return D
