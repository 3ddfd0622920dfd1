"""Joints to driven bodies eliminated from the time integration (``WeldElimination``).

A joint between the plate and a body whose motion is prescribed makes the plate coordinates it
holds known functions of time: a fixed joint (weld) fixes a node's position and its orientation
(ANCF: position and both gradients, 9 linear rows; DKT: position, 3 linear rows, and triad, 3
rows nonlinear in the rotation vector), a spherical joint the position. Instead of multipliers
(a saddle-point matrix, its pivoting LU, the velocity projection), the integrator may treat those
coordinates as prescribed::

    C_P q_P + C_b q_b + e = 0   =>   q_P = -C_P^-1 (C_b q_b + e),  v_P = -C_P^-1 C_b v_b,
                                     a_P = -C_P^-1 C_b a_b                     (linear rows)

    R_node = D(t) c,  c = R_b0^T T_0   =>   psi = log(R_frame^T D c),
    psi' = J_r(psi)^-1 w,  psi'' = J_r(psi)^-1 (w' - (dJ_r/dt) psi')          (a DKT weld)

with ``q_b = (x, d_1, d_2, d_3)`` the driven body's coordinates, ``D = [d_1 d_2 d_3]``, ``R_frame``
the node's current frame, ``w = c^T vee(D^T D')`` the node's angular velocity in its own axes and
``w' = c^T vee(skew(D^T D''))`` (``d/dt (R^T omega) = R^T alpha``). The step's matrix is then the
plain one on the remaining free coordinates. The reactions stay those of the joints: the
residual ``r_P`` of the equations of motion on the eliminated coordinates is the joint's force
on them, ``r_P = -G_P^T mu``, so the multipliers of the eliminated rows are
``mu = -G_P^-T r_P`` (``G_P`` the rows' Jacobian on ``q_P``, square and regular), and the result
carries the multipliers of every row of ``Multibody.constraints`` as before.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..elements.base import NodeRotations
from ..reduction import Reduction
from .joints import Fixed, Spherical


def _joint_columns(system, rows, G):
    """The plate coordinates the rows ``rows`` act on (sorted), or None when the rows also act
    on a coordinate that is free and not the plate's (a body that is not driven)."""
    sub = G[rows].tocoo()
    cols = np.unique(sub.col[sub.data != 0.0])
    free = ~system.fixed
    others = cols[cols >= system.n_plate]
    if np.any(free[others]):
        return None
    return cols[cols < system.n_plate]


class WeldElimination:
    """The system ``system`` (a ``Multibody``) with its eliminable joints (module docstring) held
    as prescribed coordinates: what ``analysis.dynamic.integrate`` steps by generalized-alpha.

    Every attribute it does not define is the system's. ``reduction`` fixes the eliminated
    coordinates too, ``constraints`` gives the remaining rows only, ``prescribed(t)`` the values
    of every fixed coordinate, and ``multipliers(q, r, lam)`` the multipliers of all the system's
    rows from the remaining rows' ``lam`` and the residual ``r`` of the equations of motion.
    """

    def __init__(self, system, joints, prescribed=None):
        self._system = system
        self.last_failure = None
        self._base = prescribed
        m = system.n_constraints
        con = system.constraints(system.q0, 0.0)
        G = con[1].tocsr()
        fixed = system.fixed.copy()
        self._linear, self._triads, gone, inv = [], [], [], []
        jrows = system.joint_rows()
        kernel = system.model.kernel
        nd = kernel.n_dofs_per_node
        C, e, H = system._Q.C.tocsr(), system._Q.offset, system._hess
        quadratic = np.zeros(m, bool)
        quadratic[np.unique(H.owner)] = True
        for j in joints:
            rows = jrows[j]
            cols = _joint_columns(system, rows, G)
            J = system.joints[j]
            rot = np.array([J.node * nd + i for i in kernel.rotation_dofs], np.int64) \
                if isinstance(kernel, NodeRotations) and isinstance(J, Fixed) else np.zeros(0, np.int64)
            lin = rows[rows < system._Q.m]
            lin_cols = np.setdiff1d(cols, rot) if cols is not None else None
            if cols is None or len(rows) != len(cols) or len(lin) != len(lin_cols) or np.any(quadratic[lin]) \
                    or np.any(fixed[cols]) or not np.all(np.isin(rot, cols)):
                continue  # not a regular map onto free plate coordinates: kept as rows
            B = C[lin][:, lin_cols].toarray()
            if np.linalg.cond(B) > 1e8:
                continue
            # q_P = -B^-1 (C_rest q + e): the rows' other columns (the driven body's) zeroed on P
            Crest = C[lin].tolil()
            Crest[:, lin_cols] = 0.0
            Binv = np.linalg.inv(B)
            self._linear.append((lin_cols, sp.csr_matrix(-Binv @ Crest.toarray()), -Binv @ e[lin]))
            inv.append((lin, Binv))
            if len(rot):
                B0 = np.asarray(system.bodies[J.body].orientation, float)
                self._triads.append((rot, system.body_slice(J.body).start, B0.T @ kernel.frames0[J.node]))
            fixed[cols] = True
            gone.append((rows, cols))
        self._eliminated = gone
        # the multipliers' maps: the linear rows' B^-T; the triad rows (in the triad block) and their nodes'
        # rotation coordinates, node by node
        self._linear_mu = [(cols, lin, Binv.T) for (cols, _, _), (lin, Binv) in zip(self._linear, inv)]
        trows = [r[r >= system._Q.m] - system._Q.m for r, _ in gone if np.any(r >= system._Q.m)]
        self._triad_mu = (np.concatenate(trows), np.concatenate([r for r, _, _ in self._triads])) \
            if self._triads else None
        self.n_eliminated = sum(len(r) for r, _ in gone)
        out = np.concatenate([r for r, _ in gone]) if gone else np.zeros(0, np.int64)
        self._keep = np.setdiff1d(np.arange(m), out)
        red = system.reduction
        self.reduction = Reduction(fixed, red.R, red.triples if red.R is not None else None)
        self.fixed = fixed
        self._cache: tuple | None = None
        nd = kernel.n_dofs_per_node
        self._triad_nodes = np.array([r[0] // nd for r, _, _ in self._triads], np.int64)

    def __getattr__(self, name):
        return getattr(self._system, name)

    @property
    def system(self):
        """The ``Multibody`` itself."""
        return self._system

    # -- the prescribed coordinates --------------------------------------------------------
    def prescribed(self, t):
        """``(q, v, a)`` at ``t``: the system's prescribed values (its bodies' motion; the
        reference at rest without one) with the eliminated coordinates from them."""
        sysm = self._system
        # a step asks once per Newton iteration at the same time and frames: computed once
        frames = sysm.model.kernel.frames[self._triad_nodes] if self._triads else None
        c = self._cache
        if c is not None and c[0] == t and (frames is None or np.array_equal(c[1], frames)):
            return tuple(x.copy() for x in c[2])
        if self._base is None:
            q, v, a = sysm.q0, np.zeros(sysm.n), np.zeros(sysm.n)
        else:
            q, v, a = (np.array(x, float) for x in self._base(t))
        for cols, A, e in self._linear:
            q[cols] = A @ q + e
            v[cols] = A @ v
            a[cols] = A @ a
        if self._triads:
            self._rotations(q, v, a)
        self._cache = (t, None if frames is None else frames.copy(), (q.copy(), v.copy(), a.copy()))
        return q, v, a

    def _rotations(self, q, v, a):
        """The rotation vectors of the welded DKT nodes and their rates (module docstring)."""
        from ..rotations import logmap, moment_to_generalized, right_jacobian_inverse, vee

        idx = np.stack([r for r, _, _ in self._triads])  # (k, 3)
        nodes = self._triad_nodes
        ib = np.array([sb for _, sb, _ in self._triads])[:, None] + 3 + np.arange(9)
        c = np.stack([cc for _, _, cc in self._triads])
        D, Dv, Da = (np.swapaxes(x[ib].reshape(-1, 3, 3), 1, 2) for x in (q, v, a))  # columns d_i
        frames = self._system.model.kernel.frames[nodes]
        psi = logmap(np.swapaxes(frames, 1, 2) @ D @ c)
        ct = np.swapaxes(c, 1, 2)
        W, A = np.swapaxes(D, 1, 2) @ Dv, np.swapaxes(D, 1, 2) @ Da
        w = np.einsum("kij,kj->ki", ct, vee(0.5 * (W - np.swapaxes(W, 1, 2))))
        dw = np.einsum("kij,kj->ki", ct, vee(0.5 * (A - np.swapaxes(A, 1, 2))))
        Jinv = right_jacobian_inverse(psi)
        pd = np.einsum("kij,kj->ki", Jinv, w)
        _, dg = moment_to_generalized(psi, pd, follower=False)
        pdd = np.einsum("kij,kj->ki", Jinv, dw - np.einsum("kji,ki->kj", dg, pd))
        q[idx], v[idx], a[idx] = psi, pd, pdd

    # -- the remaining rows and the multipliers of all ---------------------------------------
    def constraints(self, q, t):
        """The system's constraint rows that are not eliminated (None when none is left)."""
        if len(self._keep) == 0:
            return None
        Phi, G, H, Pt, Ptt = self._system.constraints(q, t)
        k = self._keep
        pos = np.full(len(Phi), -1)
        pos[k] = np.arange(len(k))
        sel = pos[H.owner] >= 0
        H2 = type(H)(H.n, len(k), pos[H.owner[sel]], H.rows[sel], H.cols[sel], H.vals[sel])
        return Phi[k], G[k], H2, Pt[k], Ptt[k]

    def multipliers(self, q, t, r, lam):
        """The multipliers of every row of ``Multibody.constraints`` at ``q``: the remaining rows'
        ``lam`` (None when none is left), the eliminated rows' from the residual ``r`` of the
        equations of motion on their coordinates, ``mu = -G_P^-T r_P`` (``G_P`` constant for the
        linear rows; for the DKT's triad rows their Jacobian on the node's rotation vector at ``q``)."""
        sysm = self._system
        mu = np.zeros(sysm.n_constraints)
        if lam is not None:
            mu[self._keep] = lam
        for cols, rows, BinvT in self._linear_mu:
            mu[rows] = -BinvT @ r[cols]
        if self._triads:
            _, Gt, _ = sysm._triad_constraints(q)
            rows, cols = self._triad_mu
            blocks = Gt[rows][:, cols].toarray()  # block-diagonal, 3 x 3 per node
            k = len(self._triads)
            B = blocks.reshape(k, 3, k, 3)[np.arange(k), :, np.arange(k)]  # (k, 3, 3)
            mu[sysm._Q.m + rows] = np.linalg.solve(np.swapaxes(B, 1, 2), -r[cols].reshape(k, 3, 1)).ravel()
        return mu


def eliminable_joints(system) -> list[int]:
    """The joints of ``system`` between a plate node and a driven body that ``WeldElimination``
    may eliminate: fixed joints, and spherical joints of a plate node and a body point."""
    from .joints import BodyPoint, PlateNode

    out = []
    for j, J in enumerate(system.joints):
        if isinstance(J, Fixed) and J.body in system.prescribed_bodies:
            out.append(j)
        elif isinstance(J, Spherical):
            ends = {type(J.a), type(J.b)}
            body = J.b.body if isinstance(J.b, BodyPoint) else getattr(J.a, "body", None)
            if ends == {PlateNode, BodyPoint} and body in system.prescribed_bodies:
                out.append(j)
    return out
