"""The drilling energy of the large-rotation triangles (beyond the paper; ``spacar.py``'s module
docstring): per cell node the angle ``phi_i = arg z_i``, ``z_i = sum_a w_a (X_a + i Y_a) (ex_i -
i ey_i) . l_a``, the rotation of the node's triad about the normal relative to the polar rotation
of the cell's in-plane deformation, and the energy ``k/2 sum_i phi_i^2`` with its force and
tangent (the compiled form in ``elements.compiled.dkt``)."""

from __future__ import annotations

import numpy as np

# edge e = r[_EDGE_PLUS[e]] - r[_EDGE_MINUS[e]] (as spacar.py); S[a, p] = +1 / -1 when node p is
# the head / tail of edge a
_EDGE_PLUS = np.array([2, 0, 1])
_EDGE_MINUS = np.array([1, 2, 0])
_EDGE_INCIDENCE = np.zeros((3, 3))
_EDGE_INCIDENCE[np.arange(3), _EDGE_PLUS] = 1.0
_EDGE_INCIDENCE[np.arange(3), _EDGE_MINUS] = -1.0
_I3 = np.arange(3)


class DrillingEnergy:
    """The drilling angles and energy of a ``DKTSpacar``: it provides ``drill_reference``,
    ``drill_weights``, ``drill_stiffness``, ``_split``, ``_triad`` and ``_edges``."""

    def _drill_weights(self):
        """``w_a (X_ia + i Y_ia)``: complex edge weights per cell node, (n, node, edge)."""
        Z = self.drill_reference[..., 0] + 1j * self.drill_reference[..., 1]
        return self.drill_weights[:, None, :] * Z

    def drilling_strains(self, q):
        """Drilling angle per cell node (n_cells, 3) [rad]: the node triad's rotation
        about the normal relative to the cell's polar rotation,
        ``phi_i = arg z_i``, ``z_i = sum_a w_a (X_ia + i Y_ia) (ex_i - i ey_i) . l_a``."""
        r, _ = self._split(q)
        (ex, _, _), (ey, _, _) = self._triad(q, axes=(0, 1), order=1)
        z = np.einsum("nia,nic,nac->ni", self._drill_weights(), ex - 1j * ey, self._edges(r))
        return np.angle(z)

    def _drill_geometry(self, q, r, l, order):
        """``(phi, Dz, geometry)``: the drilling angles (n, 3), ``dz_i / z_i`` (n, 3, 18; its
        imaginary part is ``dphi_i``) and what :meth:`_drill_hessian` needs.

        ``z_i`` is bilinear in the triad (ex_i, ey_i) and the edges, so with ``phi = Im log z``:
        ``dphi = Im(dz / z)``, ``d2phi = Im(d2z / z - dz dz^T / z^2)``."""
        (ex, dex, ddex), (ey, dey, ddey) = self._triad(q, axes=(0, 1), order=order)
        W = self._drill_weights()  # (n, i, a)
        t = ex - 1j * ey  # (n, i, 3)
        z = np.einsum("nia,nic,nac->ni", W, t, l)
        n = len(r)
        # dz_i: positions of node p through the edges (A_ip = sum_a W_ia S_ap, S the incidence),
        # rotations of node i through its triad
        A = W @ _EDGE_INCIDENCE  # (n, i, p)
        dt = dex - 1j * dey  # (n, i, 3, 3): dt / dpsi_i
        Wl = np.einsum("nia,nac->nic", W, l)  # sum_a W_ia l_a
        Dz = np.zeros((n, 3, 3, 6), complex)
        Dz[..., :3] = A[..., None] * t[:, :, None, :]
        Dz[:, _I3, _I3, 3:] = np.einsum("nic,nicj->nij", Wl, dt)
        # z = 0 only at a degenerate iterate (a triad turned a quarter turn from its cell): the
        # non-finite force that follows fails the Newton step, which is cut; no warning needed
        with np.errstate(divide="ignore", invalid="ignore"):
            Dz = Dz.reshape(n, 3, 18) / z[..., None]  # dz / z
        return np.angle(z), Dz, (z, A, dt, Wl, None if order < 2 else ddex - 1j * ddey)

    @staticmethod
    def _drill_hessian(c, Dz, geometry):
        """``sum_i c_i d2phi_i / dx2`` (n, 18, 18) for the weights ``c`` (n, 3)."""
        z, A, dt, Wl, ddt = geometry
        n = len(z)
        K = -(np.swapaxes(Dz * c[..., None], 1, 2) @ Dz).imag
        # sum_i (c_i / z_i) d2z_i: position-rotation and rotation-rotation blocks
        with np.errstate(divide="ignore", invalid="ignore"):  # z = 0: see _drill_geometry
            cz = c / z  # (n, i)
        Hz = np.zeros((n, 3, 6, 3, 6))
        B = np.einsum("ni,nip,nicj->npcij", cz, A, dt).imag  # d2 / dr_pc dpsi_ij
        Hz[:, :, :3, :, 3:] = B
        Hz[:, :, 3:, :, :3] = B.transpose(0, 3, 4, 1, 2)
        # (the two index arrays are not adjacent: numpy puts their axis first)
        Hz[:, _I3, 3:, _I3, 3:] += np.einsum("ni,nic,nicjk->injk", cz, Wl, ddt).imag
        return K + Hz.reshape(n, 18, 18)

    def _drilling(self, q, r, l, want_tangent, du=None):
        """Force (n, 18) and tangent (n, 18, 18) of ``W = k/2 sum_i phi_i^2``. With ``du`` (cell
        coordinates, n x 18): only the terms of ``k phi`` (the geometric part), ``phi`` replaced by
        its linearization ``dphi . du``."""
        phi, Dz, geometry = self._drill_geometry(q, r, l, 2 if want_tangent else 1)
        Dphi = Dz.imag
        k = self.drill_stiffness[:, None]
        kphi = k * (phi if du is None else np.einsum("nix,nx->ni", Dphi, du))
        f = np.einsum("ni,nix->nx", kphi, Dphi)
        if not want_tangent:
            return f, None
        K = self._drill_hessian(kphi, Dz, geometry)
        if du is None:
            K += np.swapaxes(Dphi * k[..., None], 1, 2) @ Dphi
        return f, K
