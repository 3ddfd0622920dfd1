"""The inertia and the loads of the field of the DKT (Eq. 20): consistent mass, velocity-quadratic
(convective) force and its velocity tangent (Eq. 28), gravity with its potential, the centrifugal
field, the Coriolis matrix and a lumped follower pressure.

Every term is ``C = dq/dx`` (Eq. 24) of the cell's slots (a node's position and its two edge
tangents) against the slot weights ``mass_coefficients``; the rotation rows depend on the tangents,
so gravity and the centrifugal field have a configuration-dependent stiffness.
"""

from __future__ import annotations

import numpy as np

from .. import compiled


def _jit(el, q, want, v=None, g=None):
    """The terms of ``want`` (mass, convective force, its tangent, gravity) by the compiled
    kernel (elements.compiled.dkt_inertia), or None: the NumPy path."""
    if not compiled.enabled(el.mesh.n_cells):
        return None
    from ..compiled import dkt_inertia

    return dkt_inertia.inertia_terms(el, q, want, v, g)


class DKTInertia:
    """The inertia and load terms of :class:`~flexplate.elements.dkt.spacar.DKTSpacar` (a mixin:
    it uses the element's ``_tangent_vectors``, ``_split``, ``gather`` and ``mass_coefficients``)."""

    def _C(self, dt):
        """C = dq/dx of Eq. (24): (n, 9 slots, 3, 3 nodes, 6)."""
        n = len(dt)
        C = np.zeros((n, 3, 3, 3, 3, 6))  # node slot, {r, tA, tB}, comp, node, dof
        for i in range(3):
            C[:, i, 0, :, i, :3] = np.eye(3)
            C[:, i, 1, :, i, 3:] = dt[:, i, 0]
            C[:, i, 2, :, i, 3:] = dt[:, i, 1]
        return C.reshape(n, 9, 3, 18)

    def _slot_product(self, A, B):
        """``sum A[s, c, k] W[s, t] B[t, c, l]`` over slots and components: (n, 18, 18),
        as batched matmuls (a three-operand einsum is several times slower)."""
        n = len(A)
        WB = (self.mass_coefficients @ B.reshape(n, 9, -1)).reshape(n, 27, -1)
        return np.swapaxes(A.reshape(n, 27, -1), 1, 2) @ WB

    def mass(self, q):
        if (jit := _jit(self, q, (True, False, False, False))) is not None:
            return jit[0]
        _, dt, _ = self._tangent_vectors(q, order=1)
        C = self._C(dt)
        return self._slot_product(C, C)

    def convective_force(self, q, v):
        """Eq. (28) as ``C^T W (d2q/dx2 [v, v])``, (n_cells, 18)."""
        if (jit := _jit(self, q, (False, True, False, False), v)) is not None:
            return jit[1]
        _, dt, ddt = self._tangent_vectors(q, order=2)
        C = self._C(dt)
        w = self.gather(v).reshape(-1, 3, 6)[..., 3:]  # psi-dot per cell node
        qc = np.zeros((len(w), 3, 3, 3))
        qc[:, :, 1:] = np.einsum("nsmcij,nsi,nsj->nsmc", ddt, w, w)
        qc = qc.reshape(len(w), 9, 3)
        return np.einsum("nsck,nst,ntc->nk", C, self.mass_coefficients, qc)

    def gravity_force(self, q, g):
        """``f = C^T W g_slots``: the rotation rows depend on the tangents (21)."""
        if (jit := _jit(self, q, (False, False, False, True), g=g)) is not None:
            return jit[3]
        _, dt, ddt = self._tangent_vectors(q, order=2)
        C = self._C(dt)
        gs = np.zeros((len(dt), 3, 3, 3))
        gs[:, :, 0] = np.asarray(g, dtype=float)
        Wg = np.einsum("nst,ntc->nsc", self.mass_coefficients, gs.reshape(len(dt), 9, 3))
        f = np.einsum("nsck,nsc->nk", C, Wg)
        K = np.zeros((len(dt), 3, 6, 3, 6))
        Wt = Wg.reshape(len(dt), 3, 3, 3)[:, :, 1:]  # (n, node, slot, comp)
        for i in range(3):
            K[:, i, 3:, i, 3:] = np.einsum("nmc,nmcij->nij", Wt[:, i], ddt[:, i])
        return f, K.reshape(len(dt), 18, 18)

    def field_quadratic(self, q, P):
        """``V = 1/2 int rho x^T P x dA`` of the field (20) (P a symmetric 3x3), with its
        gradient and Hessian per cell: ``-V`` with ``P`` the projection normal to a spin
        axis times Omega^2 is the centrifugal potential."""
        if compiled.enabled(self.mesh.n_cells):
            from ..compiled import dkt_inertia

            return dkt_inertia.rotating_terms(self, q, P=P)[1]
        t, dt, ddt = self._tangent_vectors(q, order=2)
        r, _ = self._split(q)
        n = len(r)
        C = self._C(dt)
        slots = np.concatenate([r[:, :, None], t], axis=2).reshape(n, 9, 3)
        WPq = np.einsum("nst,ntc,cd->nsd", self.mass_coefficients, slots, np.asarray(P, float))
        V = 0.5 * np.einsum("nsc,nsc->n", WPq, slots)
        f = np.einsum("nsck,nsc->nk", C, WPq)
        K = self._slot_product(C, np.einsum("cd,ntdl->ntcl", np.asarray(P, float), C))
        Kr = np.zeros((n, 3, 6, 3, 6))
        Wt = WPq.reshape(n, 3, 3, 3)[:, :, 1:]
        for i in range(3):
            Kr[:, i, 3:, i, 3:] = np.einsum("nmc,nmcij->nij", Wt[:, i], ddt[:, i])
        return V, f, K + Kr.reshape(n, 18, 18)

    def gyroscopic(self, q, omega):
        """Coriolis matrix of the field (20): ``2 C^T (W (x) [omega x]) C`` per cell (C = dq/dx
        of Eq. 24 at q), antisymmetric."""
        if compiled.enabled(self.mesh.n_cells):
            from ..compiled import dkt_inertia

            return dkt_inertia.rotating_terms(self, q, omega=omega)[0]
        from ...rotations import skew

        _, dt, _ = self._tangent_vectors(q, order=1)
        C = self._C(dt)
        return 2.0 * self._slot_product(C, np.einsum("cd,ntdl->ntcl", skew(np.asarray(omega, dtype=float)), C))

    def gravity_potential(self, q, g):
        """``-sum_slots (W g_slots) . q_slots``: minus the work of gravity on the field (20)."""
        return float(np.sum(self.gravity_potentials(q, g)))

    def gravity_potentials(self, q, g):
        """The gravity potential of every cell (n_cells,) [J]: :meth:`gravity_potential` per cell."""
        if (jit := _jit(self, q, (False,) * 6 + (True, False), g=g)) is not None:
            return jit[6]
        t, _, _ = self._tangent_vectors(q, order=1)
        r, _ = self._split(q)
        n = len(r)
        slots = np.concatenate([r[:, :, None], t], axis=2).reshape(n, 9, 3)
        gs = np.zeros((n, 3, 3, 3))
        gs[:, :, 0] = np.asarray(g, dtype=float)
        Wg = np.einsum("nst,ntc->nsc", self.mass_coefficients, gs.reshape(n, 9, 3))
        return -np.einsum("nsc,nsc->n", Wg, slots)

    def motion_terms(self, q, v, a, g=None, tangent=False, split=True):
        """Every cell term of one iteration of a time step at ``(q, v)``, in one pass over the cells
        (``elements.base.MotionTerms``): a dict of the strain energy ``energy`` (n,; None on the NumPy
        path, where it is a kernel evaluation of its own), the internal force ``force`` and, with ``split``, the convective force ``convective`` (28), the products
        ``mass_a = M(q) a`` and ``mass_v = M(q) v`` (n, 18) without the mass matrix, with the
        gravity ``g`` (3,) its force ``gravity`` and the potential ``gravity_potential`` (n,); without
        ``split`` in their place ``inertia = M(q) a + h - f_g`` (one product per cell); with
        ``tangent`` the matrices (n, 18, 18) ``tangent``, ``convective_tangent``, ``mass`` and
        ``gravity_stiffness`` (None without gravity). What is not asked for is None."""
        if compiled.enabled(self.mesh.n_cells):
            from ..compiled import dkt_inertia

            return dkt_inertia.motion_terms(self, q, v, a, g, tangent, split)
        f, K = self._kernel(q, tangent)  # (the energy left to strain_energy: once a step, not per iteration)
        h = self.convective_force(q, v)
        Mc = self.mass(q)
        Ma = np.einsum("nij,nj->ni", Mc, self.gather(a))
        grav = None if g is None else self.gravity_force(q, g)
        fg, Kg = (None, None) if grav is None else grav
        out = {"energy": None, "force": f, "convective": None, "mass_a": None, "mass_v": None, "gravity": None,
               "gravity_potential": None, "inertia": None, "tangent": K,
               "convective_tangent": self.convective_tangent(q, v) if tangent else None,
               "mass": Mc if tangent else None, "gravity_stiffness": Kg if tangent else None}
        if split:
            out.update(convective=h, mass_a=Ma, mass_v=np.einsum("nij,nj->ni", Mc, self.gather(v)), gravity=fg,
                       gravity_potential=None if g is None else self.gravity_potentials(q, g))
        else:
            out["inertia"] = Ma + h - (0.0 if fg is None else fg)
        return out

    def mass_times(self, q, y):
        """``M(q) y`` per cell (n_cells, 18) of the cells' rates of ``y``, without the mass matrix."""
        if compiled.enabled(self.mesh.n_cells):
            from ..compiled import dkt_inertia

            return dkt_inertia.mass_times(self, q, y)
        return np.einsum("nij,nj->ni", self.mass(q), self.gather(y))

    def convective_tangent(self, q, v):
        """dh/dv = 2 C^T W d2q/dx2[v, .] (the gyroscopic matrix), (n_cells, 18, 18)."""
        if (jit := _jit(self, q, (False, False, True, False), v)) is not None:
            return jit[2]
        _, dt, ddt = self._tangent_vectors(q, order=2)
        C = self._C(dt)
        w = self.gather(v).reshape(-1, 3, 6)[..., 3:]
        n = len(w)
        Q = np.zeros((n, 3, 3, 3, 3, 6))  # slot node, kind, comp, node, dof
        for i in range(3):
            Q[:, i, 1:, :, i, 3:] = 2.0 * np.einsum("nmcij,nj->nmci", ddt[:, i], w[:, i])
        Q = Q.reshape(n, 9, 3, 18)
        return self._slot_product(C, Q)

    def pressure_force(self, q, p):
        """Lumped follower pressure: each node takes p/6 (r2 - r1) x (r3 - r1)."""
        r, _ = self._split(q)
        u, v = r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]
        a = np.cross(u, v) * (p / 6.0)
        n = len(r)
        f = np.zeros((n, 3, 6))
        f[:, :, :3] = a[:, None, :]
        # d(u x v) = du x v - dv x u; du/dr = (-1, 1, 0), dv/dr = (-1, 0, 1)
        from ...rotations import skew

        Sv, Su = skew(v), skew(u)
        du = np.array([-1.0, 1.0, 0.0])
        dv = np.array([-1.0, 0.0, 1.0])
        K = np.zeros((n, 3, 6, 3, 6))
        blocks = (p / 6.0) * (-du[:, None, None, None] * Sv[None] + dv[:, None, None, None] * Su[None])
        for j in range(3):
            K[:, :, :3, j, :3] = blocks[j][:, None]
        return f.reshape(n, 18), K.reshape(n, 18, 18)
