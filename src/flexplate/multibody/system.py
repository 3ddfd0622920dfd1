"""The multibody system: a plate model with rigid bodies and joints (``Multibody``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..system import PlateSystem
from .joints import ConstraintRows, Joint


@dataclass(frozen=True)
class RigidBody:
    """A rigid body.

    Parameters
    ----------
    mass : float
        Mass [kg], > 0.
    inertia : (3,) float
        Principal moments of inertia about the centre of mass [kg m^2], along
        the body axes; they must satisfy the triangle inequality.
    position : (3,) float
        Centre of mass [m].
    orientation : (3, 3) float
        Body axes as columns (a rotation matrix).
    """

    mass: float
    inertia: tuple
    position: tuple = (0.0, 0.0, 0.0)
    orientation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self):
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise InputError(f"rigid body mass = {self.mass!r} is not allowed; allowed: > 0")
        J = np.asarray(self.inertia, float)
        if J.shape != (3,) or np.any(J <= 0):
            raise InputError(f"inertia = {self.inertia!r} is not allowed; allowed: three positive principal moments")
        if np.any(self.second_moments < -1e-12 * J.max()):
            raise InputError(f"inertia = {self.inertia!r} violates the triangle inequality J_i <= J_j + J_k")
        R = np.asarray(self.orientation, float)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-10) or np.linalg.det(R) < 0:
            raise InputError("orientation must be a rotation matrix (orthonormal columns, det = +1)")

    @property
    def second_moments(self) -> np.ndarray:
        """The second moments of mass ``int x_i^2 dm`` along the body axes [kg m^2], from the principal moments."""
        J = np.asarray(self.inertia, float)
        return 0.5 * (J.sum() - 2 * J)

    def coordinates(self) -> np.ndarray:
        """The body's 12 coordinates: centre of mass and the axes d_1, d_2, d_3 (global)."""
        R = np.asarray(self.orientation, float)
        return np.concatenate([np.asarray(self.position, float), R[:, 0], R[:, 1], R[:, 2]])


class _Hessian:
    """Second derivatives of the constraint rows, as COO triplets tagged by their row.

    ``H(lam)`` is ``sum_k lam_k H_k`` and ``quadratic(v)`` the vector ``v^T H_k v``,
    both one vectorized pass over the triplets.
    """

    def __init__(self, n, m, owner=(), rows=(), cols=(), vals=()):
        self.n, self.m = n, m
        self.owner = np.asarray(owner, dtype=np.int64)
        self.rows = np.asarray(rows, dtype=np.int64)
        self.cols = np.asarray(cols, dtype=np.int64)
        self.vals = np.asarray(vals, dtype=float)

    @classmethod
    def from_blocks(cls, blocks, n):
        """From one sparse matrix (or None) per row."""
        parts = [(k, sp.coo_matrix(b)) for k, b in enumerate(blocks) if b is not None]
        if not parts:
            return cls(n, len(blocks))
        return cls(n, len(blocks), np.concatenate([np.full(b.nnz, k) for k, b in parts]),
                   np.concatenate([b.row for _, b in parts]), np.concatenate([b.col for _, b in parts]),
                   np.concatenate([b.data for _, b in parts]))

    def stacked(self, other):
        """The rows of ``self`` followed by those of ``other``."""
        return _Hessian(self.n, self.m + other.m, np.concatenate([self.owner, other.owner + self.m]),
                        np.concatenate([self.rows, other.rows]), np.concatenate([self.cols, other.cols]),
                        np.concatenate([self.vals, other.vals]))

    def __call__(self, lam):
        lam = np.asarray(lam, dtype=float)
        return sp.csr_matrix((lam[self.owner] * self.vals, (self.rows, self.cols)), shape=(self.n, self.n))

    def quadratic(self, v):
        """``v^T H_k v`` for every row k."""
        return np.bincount(self.owner, weights=v[self.rows] * self.vals * v[self.cols], minlength=self.m)

    def times(self, q):
        """The sparse matrix whose row k is ``(H_k q)^T``."""
        return sp.csr_matrix((self.vals * q[self.cols], (self.owner, self.rows)), shape=(self.m, self.n))


def block_diag(A, B, n_b: int) -> sp.csr_matrix:
    """``diag(A, B)`` of a square sparse ``A`` and ``B`` (None: a zero block of size ``n_b``), CSR,
    by joining the index arrays (``sp.block_diag`` goes through COO: 1 ms for a 3000-coordinate
    plate, a tenth of a time step's iteration)."""
    A = sp.csr_matrix(A)
    n = A.shape[0]
    if B is None:
        indptr = np.concatenate([A.indptr, np.full(n_b, A.indptr[-1])])
        return sp.csr_matrix((A.data, A.indices, indptr), shape=(n + n_b, n + n_b))
    B = sp.csr_matrix(B)
    indptr = np.concatenate([A.indptr, A.indptr[-1] + B.indptr[1:]])
    return sp.csr_matrix((np.concatenate([A.data, B.data]), np.concatenate([A.indices, B.indices + n]), indptr),
                         shape=(n + n_b, n + n_b))


class Multibody(PlateSystem):
    """A plate model with rigid bodies and joints.

    Coordinates: the plate's, then 12 per body (x, d1, d2, d3).
    """

    def __init__(self, model, bodies=(), joints=(), loads=(), gravity=None, load_factor=None,
                 rayleigh=(0.0, 0.0), prescribed_bodies=None, spin=None):
        """``spin = (Omega, axis)``: seen in a frame turning steadily at Omega [rad/s] about
        ``axis`` through the origin, the centrifugal load on the plate (``loads.Centrifugal``)
        and on the bodies, scaled by the load factor; ``gyroscopic`` gives the Coriolis matrix."""
        from ..loads import Centrifugal

        self.spin = None
        if spin is not None:
            W, axis = spin
            cen = Centrifugal(float(W), tuple(axis))  # validates both
            a = np.asarray(cen.axis, float) / np.linalg.norm(cen.axis)
            self.spin = (cen.Omega, a)
            loads = list(loads) + [cen]
        super().__init__(model, loads, gravity, load_factor, rayleigh)
        self.bodies = list(bodies)
        self.joints = list(joints)
        self.n_plate = model.kernel.n_dofs
        self.prescribed_bodies = set(prescribed_bodies or ())
        for k in self.prescribed_bodies:
            if not 0 <= k < len(self.bodies):
                raise InputError(f"prescribed body {k} does not exist (there are {len(self.bodies)})")
        self._build_constraints()
        blocks = []
        for b in self.bodies:
            T = b.second_moments
            blocks.append(sp.diags(np.concatenate([[b.mass] * 3, [T[0]] * 3, [T[1]] * 3, [T[2]] * 3])))
        self._Mb = sp.block_diag(blocks, format="csr") if blocks else None
        self._M_full = None  # (the plate's mass, the system's) of the last call of ``mass``
        # per body the scalar mass of (x, d1, d2, d3): the velocity field x' + sum s_i d_i'
        self._Mb_scalar = sp.diags(np.concatenate([[b.mass, *b.second_moments] for b in self.bodies])) \
            if self.bodies else None

    # -- layout ------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of coordinates: the plate's, then 12 per body."""
        return self.n_plate + 12 * len(self.bodies)

    def body_slice(self, k) -> slice:
        """The coordinates of body ``k`` in the system's vector."""
        s = self.n_plate + 12 * k
        return slice(s, s + 12)

    @property
    def fixed(self) -> np.ndarray:
        """Fixed coordinates: the plate's supports and every coordinate of a prescribed body."""
        f = np.concatenate([self.model.fixed_mask, np.zeros(12 * len(self.bodies), bool)])
        for k in self.prescribed_bodies:
            f[self.body_slice(k)] = True
        return f

    @property
    def reduction(self):
        """The plate's free coordinates (plate axes) followed by the bodies' (global)."""
        from ..reduction import Reduction

        if getattr(self, "_reduction", None) is None:
            self._reduction = self.model.reduction.stacked(Reduction(self.fixed[self.n_plate:]))
        return self._reduction

    @property
    def q0(self) -> np.ndarray:
        """The reference coordinates: the plate's, then each body's."""
        return np.concatenate([self.model.q0] + [b.coordinates() for b in self.bodies])

    def body_motion(self, k, x, R, v=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), a=(0.0, 0.0, 0.0),
                    alpha=(0.0, 0.0, 0.0)):
        """Coordinates, rates and accelerations of body k in a given rigid motion:
        ``d_i = R e_i``, ``d_i' = omega x d_i``, ``d_i'' = alpha x d_i + omega x (omega x d_i)``.

        Returns three 12-vectors, to place at ``body_slice(k)`` of the
        ``prescribed`` callable's output for a body in ``prescribed_bodies``.
        """
        R = np.asarray(R, float)
        w, al = np.asarray(omega, float), np.asarray(alpha, float)
        d = [R[:, i] for i in range(3)]
        q = np.concatenate([np.asarray(x, float)] + d)
        vv = np.concatenate([np.asarray(v, float)] + [np.cross(w, di) for di in d])
        aa = np.concatenate([np.asarray(a, float)] + [np.cross(al, di) + np.cross(w, np.cross(w, di)) for di in d])
        return q, vv, aa

    def prescribed(self, motions: dict):
        """``integrate(prescribed=...)`` for the prescribed bodies' motions (body index ->
        ``PrescribedMotion``): ``multibody.prescribed.prescribed_callable``."""
        from .prescribed import prescribed_callable

        return prescribed_callable(self, motions)

    # -- dynamics --------------------------------------------------------------
    def mass(self, q):
        """The mass matrix: the plate's and the bodies' (constant, block-diagonal)."""
        Mp = super().mass(q[: self.n_plate])
        if self._Mb is None:
            return Mp
        if self._M_full is not None and self._M_full[0] is Mp:
            return self._M_full[1]  # a constant plate mass (ANCF): joined once
        M = block_diag(Mp, self._Mb, self._Mb.shape[0])
        self._M_full = (Mp, M)
        return M

    def forces(self, q, v, t, want_tangent, load_factor=None):
        qp, vp = q[: self.n_plate], v[: self.n_plate]
        f, K, Ct = super().forces(qp, vp, t, want_tangent, load_factor)
        nb = 12 * len(self.bodies)
        fb = self.body_weights(self.lam_t(t) if load_factor is None else float(load_factor))
        Kb = None
        if self.spin is not None and self.bodies:
            # centrifugal load on the bodies: V = 1/2 Omega^2 q^T (Mb (x) P) q on (x, d1, d2, d3)
            W, a = self.spin
            lt = self.lam_t(t) if load_factor is None else float(load_factor)
            Kb = -lt * W**2 * sp.kron(self._Mb_scalar, np.eye(3) - np.outer(a, a), format="csr")
            fb = fb + Kb @ q[self.n_plate:]
        f = np.concatenate([f, fb])
        if K is not None:
            K = block_diag(K, Kb, nb)
        return f, K, None if Ct is None else block_diag(Ct, None, nb)

    def body_weights(self, lt: float) -> np.ndarray:
        """The generalized force of the bodies' weight (on their positions) at load factor ``lt``,
        the plate's."""
        fb = np.zeros(12 * len(self.bodies))
        if self.gravity is not None:
            for k, b in enumerate(self.bodies):
                fb[12 * k : 12 * k + 3] = -lt * b.mass * np.asarray(self.gravity)
        return fb

    def mean_forces(self, q0, q1, v0, v1, t, want_tangent):
        """``PlateSystem.mean_forces`` of the plate, with the bodies' weight (constant: exact)."""
        n = self.n_plate
        f, S = super().mean_forces(q0[:n], q1[:n], v0[:n], v1[:n], t, want_tangent)
        nb = 12 * len(self.bodies)
        fb = self.body_weights(self.lam_t(t))
        if S is not None:
            S = sp.block_diag([S, sp.csr_matrix((nb, nb))], format="csr")
        return np.concatenate([f, fb]), S

    def gyroscopic(self, q=None):
        """The Coriolis matrix of plate and bodies in the frame of ``spin`` (antisymmetric):
        the plate's ``Model.gyroscopic``, each body's ``2 diag(m, T1, T2, T3) (x) [Omega x]``."""
        from ..rotations import skew

        if self.spin is None:
            raise InputError("gyroscopic() needs a turning frame: Multibody(..., spin=(Omega, axis))")
        W, a = self.spin
        q = self.q0 if q is None else np.asarray(q, float)
        Gp = self.model.gyroscopic(tuple(W * a), q[: self.n_plate])
        if not self.bodies:
            return Gp
        return sp.block_diag([Gp, 2.0 * sp.kron(self._Mb_scalar, skew(W * a))], format="csr")

    def strain_energy(self, q) -> float:
        """The plate's strain energy at ``q`` [J] (the bodies are rigid)."""
        return super().strain_energy(q[: self.n_plate])

    def load_power(self, q, v, t) -> float:
        """The plate's loads and damping (the bodies carry only their weight, whose potential
        is in the energy)."""
        return super().load_power(q[: self.n_plate], v[: self.n_plate], t)

    def gravity_potential(self, q) -> float:
        """The potential of gravity of plate and bodies at ``q`` [J]."""
        Vp = super().gravity_potential(q[: self.n_plate])
        if self.gravity is None:
            return Vp
        g = np.asarray(self.gravity)
        return Vp - sum(b.mass * g @ q[self.body_slice(k)][:3] for k, b in enumerate(self.bodies))

    def motion_terms(self, q, v, a, t, want_tangent, split=True):
        """``PlateSystem.motion_terms``: the plate's in one pass where its element can (the DKT's
        rotation-dependent mass is then formed only with ``want_tangent``), the bodies' constant
        mass and weight appended; from the assembled mass of plate and bodies otherwise (the
        bodies' centrifugal load of a turning frame)."""
        from ..system import Motion

        if not self._one_pass or self.spin is not None or not self.bodies:
            return self._assembled_motion_terms(q, v, a, t, want_tangent, split)
        n, nb = self.n_plate, 12 * len(self.bodies)
        mp = super().motion_terms(q[:n], v[:n], a[:n], t, want_tangent, split)
        fb = self.body_weights(self.lam_t(t))
        Mab = self._Mb @ a[n:]
        join = lambda x, y: None if x is None else np.concatenate([x, y])  # noqa: E731
        M = None if mp.M is None else block_diag(mp.M, self._Mb, nb)
        K = None if mp.K is None else block_diag(mp.K, None, nb)
        Ct = None if mp.Ct is None else block_diag(mp.Ct, None, nb)
        vb = np.array(v[n:], dtype=float)
        return Motion(np.concatenate([mp.r, Mab + fb]), join(mp.f, fb), join(mp.Ma, Mab), None, M, K, Ct,
                      lambda: np.concatenate([mp.Mv, self._Mb @ vb]))

    def momenta(self, q, v, M=None, Mv=None):
        """Linear and angular momentum (about the origin) of plate and bodies, global axes (from the
        product ``Mv = M(q) v`` when given)."""
        from ..system import momenta

        n = self.n_plate
        if Mv is not None:
            p, L = momenta(self.model, q[:n], v[:n], Mv=Mv[:n])
        else:
            Mp = (self.mass(q) if M is None else M)[:n][:, :n]
            p, L = momenta(self.model, q[:n], v[:n], Mp)
        for k, b in enumerate(self.bodies):
            s = self.body_slice(k)
            x, d = q[s][:3], q[s][3:].reshape(3, 3)
            vx, vd = v[s][:3], v[s][3:].reshape(3, 3)
            T = b.second_moments
            p = p + b.mass * vx
            L = L + b.mass * np.cross(x, vx) + sum(T[i] * np.cross(d[i], vd[i]) for i in range(3))
        return p, L

    def translations(self, q) -> np.ndarray:
        """(n, 3): the rigid translations' rates, the plate's then the bodies' (their centres)."""
        U = np.zeros((self.n, 3))
        U[: self.n_plate] = super().translations(q[: self.n_plate])
        for k in range(len(self.bodies)):
            U[self.body_slice(k)][:3] = np.eye(3)
        return U

    def damping_matrix(self):
        """The plate's Rayleigh damping on the system's coordinates (the bodies undamped), or None."""
        return None if self.C0 is None else block_diag(self.C0, None, 12 * len(self.bodies))

    def quadratic_rows(self) -> int:
        """The first rows of ``constraints``, quadratic in the coordinates (the bodies' axes and the
        point joints: ``G(q_mid) (q1 - q0) = Phi(q1) - Phi(q0)``); the DKT's triad rows follow."""
        return self._Q.m

    def rebase(self, q, v, a, abar):
        """The state with the plate's rotations absorbed into its frames (``PlateSystem.rebase``); the bodies unchanged."""
        n = self.n_plate
        qp, vp, ap, abp = super().rebase(q[:n], v[:n], a[:n], abar[:n])
        return (np.concatenate([qp, q[n:]]), np.concatenate([vp, v[n:]]), np.concatenate([ap, a[n:]]),
                np.concatenate([abp, abar[n:]]))

    # -- constraints -----------------------------------------------------------
    def body_index(self, k) -> int:
        """``k`` as a body's index, or an error naming it."""
        if not isinstance(k, (int, np.integer)) or not 0 <= k < len(self.bodies):
            raise InputError(f"body {k!r} does not exist (there are {len(self.bodies)})")
        return int(k)

    def node_index(self, k) -> int:
        """``k`` as a plate node's index, or an error naming it."""
        if not isinstance(k, (int, np.integer)) or not 0 <= k < self.model.mesh.n_nodes:
            raise InputError(f"plate node {k} does not exist")
        return int(k)

    def _build_constraints(self):
        rows = ConstraintRows(self.n)
        for k in range(len(self.bodies)):
            if k not in self.prescribed_bodies:
                rows.add_axes_orthonormal(self, k)
        marks = []  # (first linear/quadratic row, first triad row) of each joint
        for J in self.joints:
            if not isinstance(J, Joint):
                raise InputError(f"unknown joint {J!r}; allowed: Spherical, Revolute, Fixed, Hinge (flexplate.multibody"
                                 ".Joint)")
            marks.append((len(rows.rows_c), len(rows.triad)))
            J.add_rows(self, rows)
        marks.append((len(rows.rows_c), len(rows.triad)))
        rows.build()
        self._Q = rows
        self._triad_rows = tr = rows.triad
        # the triad rows follow all the others in constraints()
        self._joint_rows = [np.concatenate([np.arange(a0, a1), rows.m + np.arange(t0, t1)]).astype(np.int64)
                            for (a0, t0), (a1, t1) in zip(marks[:-1], marks[1:])]
        self._hess = _Hessian.from_blocks(rows.H, self.n)
        self._triad_arrays = (np.array([r[0] for r in tr], dtype=np.int64), np.array([r[1] for r in tr], dtype=np.int64),
                              np.array([r[2] for r in tr], dtype=float).reshape(len(tr), 3),
                              np.array([r[3] for r in tr], dtype=float).reshape(len(tr), 3))

    def body_point_world(self, b, s):
        """The point ``s`` (body axes) of body ``b`` in the reference configuration [m]."""
        B = self.bodies[b]
        return tuple(np.asarray(B.position, float) + np.asarray(B.orientation, float) @ np.asarray(s, float))

    def joint_rows(self) -> list:
        """The rows of ``constraints(q, t)`` that belong to each joint of ``joints``, in order
        (index arrays); the other rows keep the bodies' axes orthonormal."""
        return [r.copy() for r in self._joint_rows]

    @property
    def n_constraints(self) -> int:
        """Number of constraint rows (bodies' axes and joints)."""
        return self._Q.m + len(self._triad_rows)

    def _triad_constraints(self, q):
        """The orientation rows of fixed joints and hinges, ``(sum_a beta_a e_a(psi_node)) . u_k(d)``: values, sparse
        Jacobian and Hessians (nonlinear in the node's rotation vector), all rows at once."""
        el, n, nd = self.model.kernel, self.n, self.model.kernel.n_dofs_per_node
        node, sb, beta, c = self._triad_arrays
        K = len(node)
        axes = el.node_axes(q[: self.n_plate], axes=(0, 1, 2), order=2, nodes=node)
        # the node-fixed direction sum_a beta_a e_a(psi) and its psi-derivatives
        e, de, dde = (sum(beta[:, a].reshape((K,) + (1,) * (x[a].ndim - 1)) * x[a] for a in range(3))
                      for x in zip(*axes))
        idd = sb[:, None] + 3 + np.arange(9)  # (K, 9) the body axes d_1, d_2, d_3
        ip = node[:, None] * nd + 3 + np.arange(3)  # (K, 3) the node's rotation vector
        u = np.einsum("ki,kic->kc", c, q[idd].reshape(K, 3, 3))
        vals = np.einsum("kc,kc->k", e, u)
        g = np.concatenate([np.einsum("kcj,kc->kj", de, u), (c[:, :, None] * e[:, None, :]).reshape(K, 9)], axis=1)
        cols = np.concatenate([ip, idd], axis=1)
        G = sp.csr_matrix((g.ravel(), (np.repeat(np.arange(K), 12), cols.ravel())), shape=(K, n))
        Hpp = np.einsum("kc,kcjl->kjl", u, dde)  # (K, 3, 3)
        Hdp = (c[:, :, None, None] * de[:, None]).reshape(K, 9, 3)  # d2/dd_ic dpsi_j = c_i de_cj
        own = np.concatenate([np.repeat(np.arange(K), 9), np.repeat(np.arange(K), 27), np.repeat(np.arange(K), 27)])
        rows = np.concatenate([np.repeat(ip, 3, axis=1).ravel(), np.repeat(idd, 3, axis=1).ravel(),
                               np.tile(ip, (1, 9)).ravel()])
        cols_h = np.concatenate([np.tile(ip, (1, 3)).ravel(), np.tile(ip, (1, 9)).ravel(),
                                 np.repeat(idd, 3, axis=1).ravel()])
        hv = np.concatenate([Hpp.ravel(), Hdp.ravel(), Hdp.ravel()])
        return vals, G, _Hessian(n, K, own, rows, cols_h, hv)

    def constraints(self, q, t):
        Q = self._Q
        if Q.m == 0 and not self._triad_rows:
            return None
        H = self._hess
        Phi = Q.C @ q + 0.5 * H.quadratic(q) + Q.offset
        G = (Q.C + H.times(q)).tocsr()
        if self._triad_rows:
            Pn, Gn, Hn = self._triad_constraints(q)
            Phi, G, H = np.concatenate([Phi, Pn]), sp.vstack([G, Gn]).tocsr(), H.stacked(Hn)
        # every row is scleronomic (prescribed bodies are not constrained but driven)
        zeros = np.zeros(len(Phi))
        return Phi, G, H, zeros, zeros.copy()
