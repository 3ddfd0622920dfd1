r"""The optimal membrane triangle with drilling freedoms (ANDES "OPT", Felippa 2003) on the
large-rotation triangles: option ``membrane = "andes"`` (beyond the paper; the default ``"cst"``
is Sec. 2's constant-strain membrane, Eqs. 9-10).

The linear element (Felippa, CMAME 192 (2003) 2125-2168, and Felippa & Militello 1992) has the
corner rotations ``theta_i`` about the normal as freedoms and the stiffness ``K_b + K_h``:

- the basic part ``K_b = L E L^T / (A h)``: the mean strain of Allman's field,
  ``eps = eps_CST + B theta`` with ``B`` the rotation rows of ``L`` (``alpha_b = 3/2``); ``B``
  annihilates a uniform rotation;
- the higher-order part ``K_h = 3 beta_0 A h / 4 sum_{k=4..6} Q_k^T Te^T E Te Q_k`` on the
  deviatoric corner rotations ``theta_i - theta_0`` (``theta_0`` the CST's rotation), with the
  OPT signature ``beta_1..9 = 1, 2, 1, 0, 1, -1, -1, -1, -2`` and, for an isotropic material,
  ``beta_0 = max((1 - 4 nu^2) / 2, 0.01)``.

Large rotations. The drilling angles ``phi_i`` of ``drilling.py`` are the node triads' rotations
about the normal relative to the polar rotation of the cell: invariant, and ``theta_i - theta_0``
to first order. ``B`` sees only differences of the corner rotations, so ``B theta = B phi``. With
the edge strains ``e`` of Eq. (1), ``eps_CST = T_c e`` (``e_a / L_a = t_a^T eps t_a``) and::

    W = 1/2 e^T S e + e^T S_ep phi + 1/2 phi^T S_pp phi
    S = A h T_c^T E T_c (Eq. 10's),  S_ep = A h T_c^T E B,  S_pp = A h B^T E B + K_h

in place of the CST energy and the drilling penalty. It is zero in any rigid motion, equal to
OPT's ``K_b + K_h`` about the flat state, and its force and tangent follow from ``e`` and
``phi`` as the other terms of the kernel do. In-plane bending of a cantilever (10 x 1 cells) is
0.8 % stiff against beam theory, where the constant-strain membrane is 5 times too stiff
(tests/test_andes_membrane.py).
"""

from __future__ import annotations

import numpy as np

#: Felippa's OPT signature: alpha_b and beta_1..beta_9
ALPHA_B = 1.5
BETA = (1.0, 2.0, 1.0, 0.0, 1.0, -1.0, -1.0, -1.0, -2.0)
# the rows of beta per Q_1, Q_2, Q_3 (1-based, as Felippa's Q matrices)
_Q_PATTERN = (((1, 2, 3), (4, 5, 6), (7, 8, 9)), ((9, 7, 8), (3, 1, 2), (6, 4, 5)),
              ((5, 6, 4), (8, 9, 7), (2, 3, 1)))


def opt_matrices(P: np.ndarray, E: np.ndarray, h: float, nu: float):
    """OPT's matrices of every cell.

    Parameters
    ----------
    P : (n, 3, 2) corner coordinates [m], counter-clockwise.
    E : (3, 3) plane-stress stiffness per unit thickness [Pa] (Voigt, engineering shear).
    h : thickness [m].
    nu : Poisson's ratio (for ``beta_0``).

    Returns
    -------
    area (n,) [m^2], B (n, 3 strains, 3 corners) [1/rad], K_h (n, 3, 3) [N m / rad^2].
    """
    x, y = P[..., 0], P[..., 1]

    def d(v, i, j):
        return v[:, i] - v[:, j]

    x12, x21, x13, x31, x23, x32 = d(x, 0, 1), d(x, 1, 0), d(x, 0, 2), d(x, 2, 0), d(x, 1, 2), d(x, 2, 1)
    y12, y21, y13, y31, y23, y32 = d(y, 0, 1), d(y, 1, 0), d(y, 0, 2), d(y, 2, 0), d(y, 1, 2), d(y, 2, 1)
    A = 0.5 * (x21 * y31 - x31 * y21)
    a = ALPHA_B
    rows = np.stack([  # the rotation rows of Felippa's L, without their factor h / 2
        np.stack([a * y23 * (y13 - y21) / 6, a * x32 * (x31 - x12) / 6, a * (x31 * y13 - x12 * y21) / 3], -1),
        np.stack([a * y31 * (y21 - y32) / 6, a * x13 * (x12 - x23) / 6, a * (x12 * y21 - x23 * y32) / 3], -1),
        np.stack([a * y12 * (y32 - y13) / 6, a * x21 * (x23 - x31) / 6, a * (x23 * y32 - x31 * y13) / 3], -1)], 1)
    B = np.swapaxes(rows, 1, 2) / (2 * A)[:, None, None]  # eps = L^T v / (A h)
    l21, l32, l13 = x21**2 + y21**2, x32**2 + y32**2, x13**2 + y13**2
    Te = np.stack([
        np.stack([y23 * y13 * l21, y31 * y21 * l32, y12 * y32 * l13], -1),
        np.stack([x23 * x13 * l21, x31 * x21 * l32, x12 * x32 * l13], -1),
        np.stack([(y23 * x31 + x32 * y13) * l21, (y31 * x12 + x13 * y21) * l32, (y12 * x23 + x21 * y32) * l13], -1)],
        1) / (4 * A**2)[:, None, None]
    inv = np.stack([1 / l21, 1 / l32, 1 / l13], -1)[:, :, None]
    Q = [(2 * A / 3)[:, None, None] * inv * np.array([[BETA[i - 1] for i in row] for row in pat])[None]
         for pat in _Q_PATTERN]
    beta0 = max(0.5 * (1 - 4 * nu**2), 0.01)
    Cn = np.swapaxes(Te, 1, 2) @ E @ Te
    Kh = sum(np.swapaxes(Qk, 1, 2) @ Cn @ Qk for Qk in ((Q[0] + Q[1]) / 2, (Q[1] + Q[2]) / 2, (Q[2] + Q[0]) / 2))
    return A, B, (3 * beta0 * h * A / 4)[:, None, None] * Kh


class AndesMembrane:
    """The OPT membrane's coupling of the edge strains and the drilling angles, for a
    ``DKTSpacar`` (which provides ``_drill_geometry``, ``_drill_hessian`` and the strains)."""

    def _andes_setup(self, mesh, section):
        """``S_ep`` and ``S_pp`` (n, 3, 3) of the module docstring, from the reference cells."""
        mat, h = section.material, section.thickness
        E = mat.E / (1 - mat.nu**2) * np.array([[1, mat.nu, 0], [mat.nu, 1, 0], [0, 0, (1 - mat.nu) / 2]])
        A, B, Kh = opt_matrices(mesh.nodes[mesh.cells], E, h, mat.nu)
        t = np.stack([self.a, self.b], -1) / self.length[..., None]  # (n, edge, 2) unit tangents
        Tc = np.linalg.inv(np.stack([t[..., 0] ** 2, t[..., 1] ** 2, t[..., 0] * t[..., 1]], -1)) \
            / self.length[:, None, :]
        Ah = (A * h)[:, None, None]
        self.B_opt = B  # the basic part's strain per drilling angle (n, 3, 3)
        self.S_ep = Ah * np.swapaxes(Tc, 1, 2) @ E @ B
        self.S_pp = Ah * np.swapaxes(B, 1, 2) @ E @ B + Kh
        #: both, packed for the compiled kernel (n, 2, 3, 3)
        self.S_opt = np.ascontiguousarray(np.stack([self.S_ep, self.S_pp], 1))

    def _andes_energy(self, em, phi):
        """The coupling and drilling energy per cell: ``e^T S_ep phi + phi^T S_pp phi / 2``."""
        return np.einsum("ni,nij,nj->n", em, self.S_ep, phi) + 0.5 * np.einsum("ni,nij,nj->n", phi, self.S_pp, phi)

    def _andes(self, q, r, l, em, Dm, want_tangent, du=None):
        """``(dsig, f, K)``: the membrane stresses' share ``S_ep phi`` (n, 3; the caller adds it to
        the membrane stresses, whose force and geometric tangent then carry it), and the force
        ``dphi^T (S_ep^T e + S_pp phi)`` and tangent of the drilling angles' terms, with the
        coupling to ``e`` (its Jacobian ``Dm``, n x 3 x 18). With ``du``: the geometric part
        only, at the stresses of the linearized increment ``du`` (``em`` is then ``Dm du``)."""
        phi, Dz, geometry = self._drill_geometry(q, r, l, 2 if want_tangent else 1)
        Dphi = Dz.imag
        if du is not None:
            phi = np.einsum("nix,nx->ni", Dphi, du)
        dsig = np.einsum("nij,nj->ni", self.S_ep, phi)
        sphi = np.einsum("nji,nj->ni", self.S_ep, em) + np.einsum("nij,nj->ni", self.S_pp, phi)
        f = np.einsum("nix,ni->nx", Dphi, sphi)
        if not want_tangent:
            return dsig, f, None
        K = self._drill_hessian(sphi, Dz, geometry)
        if du is None:
            C = np.swapaxes(Dm, 1, 2) @ (self.S_ep @ Dphi)
            K += C + np.swapaxes(C, 1, 2) + np.swapaxes(Dphi, 1, 2) @ (self.S_pp @ Dphi)
        return dsig, f, K
