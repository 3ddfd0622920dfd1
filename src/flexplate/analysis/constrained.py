r"""Statics and modes of constrained systems: plates with rigid bodies and joints.

A system is anything with the interface of ``flexplate.analysis.dynamic.PlateSystem``
(``flexplate.multibody.Multibody`` for plates, bodies and joints): coordinates ``q``,
``forces(q, v, t, want_tangent, load_factor)``, ``mass(q)``, ``constraints(q, t)``, ``fixed``,
``rebase``, ``state``. Neither analysis knows the element.

Equilibrium (load factor ``lam`` on every load of the system, gravity included)::

    f(q) - lam f_ext(q) + G(q)^T mu = 0,    Phi(q) = 0

solved by Newton on the coordinates and the multipliers ``mu`` together, with the exact
tangent ``[[K + H(mu), G^T], [G, 0]]``, ``H(mu) = sum_k mu_k d2 Phi_k / dq2``: the joints'
geometric stiffness (a hanging pendulum's restoring stiffness is all in it).

Modes about an equilibrium at rest::

    (K + H(mu)) phi = omega^2 M phi,    G phi = 0

on the null space of the constraint Jacobian: densely through an orthonormal basis of
that null space, or (large systems) by shift-invert Lanczos whose operator solves the
saddle-point system ``[[K + H - sigma M, G^T], [G, 0]] [x, y] = [M v, 0]``; its range lies
in the null space, so every Krylov vector satisfies the constraints.

Seen in a turning frame (``Multibody(spin=...)``) the Coriolis matrix ``C`` makes the modes
complex, ``(K + H + lam C + lam^2 M) phi = 0`` with ``G phi = 0``: densely on the null-space
basis, or by shift-invert Arnoldi on its first-order form whose operator solves the sparse
saddle point ``[[K + H + sigma C + sigma^2 M, G^T], [G, 0]]`` (one LU).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .. import solvers
from ..errors import FlexplateError, InputError
from ..solvers import factorize_lu
from .newton import NewtonSettings, StaticPath, _load_control


class SingularSystemError(FlexplateError):
    """The constrained equilibrium equations are singular (a free rigid motion, redundant joints)."""


class _ConstrainedProblem:
    """Unknowns ``x = [q; mu]``; the residual and tangent of the equilibrium on the free ones."""

    saddle_point = True  # multipliers among the unknowns

    def __init__(self, system, t: float = 0.0):
        self.system, self.t = system, t
        self.n = system.n
        con = system.constraints(system.q0, t)
        self.m = 0 if con is None else len(con[0])
        self.red = system.reduction
        self.nq = self.red.n_free
        X = system.model.mesh.nodes if hasattr(system, "model") else np.zeros((1, 3))
        # largest step of a regularized iteration: a quarter of the size, and of a radian
        self._cap = 0.25 * max(1.0, float(np.ptp(X, axis=0).max()))

    def parts(self, q, lam, tangent=True):
        """``(f - lam f_ext, K_total, constraints)`` of the system at ``q`` (at rest)."""
        sysm = self.system
        f, K, _ = sysm.forces(q, np.zeros_like(q), self.t, tangent, load_factor=lam)
        return f, K, sysm.constraints(q, self.t)

    def residual_and_tangent(self, x, lam, tangent=True):
        n, red = self.n, self.red
        q, mu = x[:n], x[n:]
        self._q = q
        f, K, con = self.parts(q, lam, tangent)
        if con is None:
            return red.vector(f), (red.matrix(K) if tangent else None), None
        Phi, G, H = con[:3]
        r = np.concatenate([red.vector(f + G.T @ mu), Phi])
        A = None
        if tangent:
            Kt = red.matrix(K + H(mu))
            Gf = red.columns(G)
            A = sp.bmat([[Kt, Gf.T], [Gf, None]], format="csc")
        return r, A, None

    def update(self, x, dx):
        """``[q + B dq; mu + dmu]``."""
        n, nq = self.n, self.nq
        return np.concatenate([x[:n] + self.red.expand(dx[:nq]), x[n:] + dx[nq:]])

    def multipliers(self, q, lam):
        """Least-squares multipliers of the load ``lam`` at ``q``: the joints carry the load
        from the first iteration on, so their geometric stiffness H(mu) is there too (a
        tilted pendulum has no other stiffness)."""
        if not self.m:
            return np.zeros(0)
        f, _, con = self.parts(q, lam, False)
        Gf = self.red.columns(con[1])
        return spla.lsqr(Gf.T, -self.red.vector(f), atol=1e-14, btol=1e-14, iter_lim=10 * (self.m + 10))[0]

    def external(self, q):
        """The loads at unit load factor on the free coordinates."""
        return self.red.vector(self.parts(q, 0.0, False)[0] - self.parts(q, 1.0, False)[0])

    def factorize(self, A, solver):
        """``solve(r)`` of the saddle point ``A`` (indefinite, zero diagonal block): LU with
        partial pivoting, one factorization kept for every right-hand side; a regularized one
        for the right-hand sides it cannot solve (``_regularized``)."""
        A = sp.csc_matrix(A)
        nq, q = self.nq, self._q
        try:
            lu = solvers.factorize_lu(A)
        except RuntimeError:
            lu = None

        def solve(r):
            if lu is not None:
                du = lu(r)
                # a zero pivot hidden by round-off solves "exactly" with garbage along the neutral
                # direction: a step of ten sizes is that garbage, not a Newton step
                if np.all(np.isfinite(du)) and np.linalg.norm(A @ du - r) <= 1e-8 * np.linalg.norm(r) \
                        and np.abs(du[:nq]).max(initial=0.0) <= 10.0 * self._cap:
                    return du
            return self._regularized(A, r, q)

        return solve

    def solve(self, A, r, solver):
        return self.factorize(A, solver)(r)

    def _regularized(self, A, r, q):
        """The neutral directions (a hanging pendulum's spin about the vertical, a body not yet
        loaded): a step regularized by a small mass-proportional stiffness, which leaves the
        unloaded neutral directions alone and converges on the others."""
        nq = self.nq
        Mq = self.red.matrix(self.system.mass(q))
        d = np.abs(A.diagonal()[:nq])
        scale = max(float(d.max(initial=0.0)), 1e-300) / max(float(Mq.diagonal().max(initial=0.0)), 1e-300)
        for rel in (1e-10, 1e-7, 1e-4):
            D = sp.block_diag([rel * scale * Mq, sp.csr_matrix((A.shape[0] - nq, A.shape[0] - nq))], format="csc")
            try:
                du = solvers.factorize_lu(A + D)(r)
            except RuntimeError:
                continue
            if np.all(np.isfinite(du)):
                # a loaded direction without stiffness yet (a tilted pendulum before its
                # joint carries the weight): a bounded step, Newton takes over once it does
                big = np.abs(du[:nq]).max(initial=0.0)
                return du if big <= self._cap else du * (self._cap / big)
        raise RuntimeError("singular constrained tangent")

    def rebase(self, x):
        n = self.n
        z = np.zeros(n)
        q = self.system.rebase(x[:n], z, z, z)[0]
        return np.concatenate([q, x[n:]])

    def state(self):
        return self.system.state()

    def inadmissible(self, x):
        return self.system.inadmissible(x[:self.n])


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A constrained equilibrium path.

    Attributes
    ----------
    load_factors : list of float
    states : list of (n,) coordinates (plate, then 12 per body)
    multipliers : list of (m,) constraint multipliers mu (the joints' reaction forces, in
        the constraint rows' units; ``-G^T mu`` is the generalized reaction)
    frames : list of the system's extra state per configuration (DKT triads)
    residuals : list of the Newton residual histories per increment
    """

    load_factors: list
    states: list
    multipliers: list
    frames: list
    residuals: list = field(default_factory=list)

    @property
    def q(self) -> np.ndarray:
        return self.states[-1]

    @property
    def mu(self) -> np.ndarray:
        return self.multipliers[-1]


def _part_translations(system):
    """Unit translations of every connected part of the plate and of every rigid body:
    ``(labels, Z)`` with Z (n, 3 k) global coordinate rates, three columns per part."""
    from .static import connected_parts, part_label

    model = system.model
    el = model.layout
    n_plate = model.n_dofs
    parts = connected_parts(model.mesh)
    q0 = model.q0
    labels, cols = [], []
    nd = el.n_dofs_per_node
    for i, nodes in enumerate(parts):
        mask = np.zeros((model.mesh.n_nodes, nd), bool)
        mask[nodes] = True
        for e in np.eye(3):
            z = np.zeros(system.n)
            z[:n_plate] = np.where(mask.ravel(), el.rigid_rates(q0, np.zeros(3), e), 0.0)
            cols.append(z)
        labels.append(part_label(model.mesh, nodes, i, len(parts)))
    for k in range(len(getattr(system, "bodies", ()))):
        s0 = system.body_slice(k).start
        for c in range(3):
            z = np.zeros(system.n)
            z[s0 + c] = 1.0
            cols.append(z)
        labels.append(f"rigid body {k}")
    return labels, np.array(cols).T


def check_loaded_translations(system, t: float = 0.0, tol: float = 1e-8) -> None:
    """Refuse a system in which some parts (of the plate, or bodies) may translate together,
    as the supports and joints allow, along a direction their loads push: no equilibrium
    exists. (A free rotation under load may still find one, a pendulum's; a free translation
    under a load along it never does.)"""
    labels, Z = _part_translations(system)
    red = system.reduction
    con = system.constraints(system.q0, t)
    rows = [red.to_plate(Z)[red.fixed]]
    if con is not None:
        rows.append(con[1] @ Z)
    A = np.vstack(rows) if rows else np.zeros((0, Z.shape[1]))
    scale = max(float(np.abs(A).max(initial=0.0)), 1.0)
    null = sl.null_space(A / scale, rcond=tol) if A.size else np.eye(Z.shape[1])
    if null.size == 0:
        return
    f = external_load(system, t=t)
    T = red.vector(Z @ null)  # admissible translations on the free coordinates
    work = f @ T
    fn = max(float(np.linalg.norm(f)), 1e-300)
    for j in np.flatnonzero(np.abs(work) > tol * fn * np.linalg.norm(T, axis=0)):
        c = null[:, j]
        weights = np.linalg.norm(c.reshape(-1, 3), axis=1)
        moving = [labels[i] for i in np.flatnonzero(weights > 1e-6 * weights.max())]
        d = c.reshape(-1, 3)[int(np.argmax(weights))]
        d = d / np.linalg.norm(d)
        raise SingularSystemError(
            f"no equilibrium: {', '.join(moving)} may translate freely along ({d[0]:.3g}, {d[1]:.3g}, "
            f"{d[2]:.3g}) (global axes), and the loads push that way; support or join them")


def external_load(system, q=None, t: float = 0.0) -> np.ndarray:
    """The system's loads and weights at unit load factor on its free coordinates, at ``q``
    (default: the reference); all zero when nothing loads what may move."""
    prob = _ConstrainedProblem(system, t)
    return prob.external(system.q0 if q is None else np.asarray(q, float))


def linear_equilibrium(system, t: float = 0.0):
    """The constrained problem linearized about the reference state, at load factor 1:
    ``[[K0, G0^T], [G0, 0]] [u, mu] = [f_ext, -Phi0]`` with the material tangent ``K0``
    (no load stiffness). Returns the displacement ``u`` (all coordinates, fixed ones zero)
    and the multipliers ``mu``.

    Raises
    ------
    SingularSystemError
        For a mechanism without stiffness in the unloaded reference state (a pendulum,
        whose stiffness is the weight it carries: use :func:`equilibrium`), or
        redundant joints.
    """
    check_loaded_translations(system, t)
    prob = _ConstrainedProblem(system, t)
    q0, red = system.q0, prob.red
    f, _, con = prob.parts(q0, 1.0, tangent=False)  # f_int(q0) - f_ext
    K0 = red.matrix(prob.parts(q0, 0.0, tangent=True)[1])
    if con is None:
        A, r = K0.tocsc(), red.vector(f)
    else:
        Gf = red.columns(con[1])
        A, r = sp.bmat([[K0, Gf.T], [Gf, None]], format="csc"), np.concatenate([red.vector(f), con[0]])
    try:
        lu_solve = factorize_lu(A)
        x = lu_solve(-r)
        ok = bool(np.all(np.isfinite(x))) and np.linalg.norm(A @ x + r) <= 1e-8 * np.linalg.norm(r)
        # a singular A whose round-off hides a zero pivot (a mechanism the load does not move)
        # still solves; a known solution comes back with O(1) garbage along the mechanism
        z = np.random.default_rng(0).standard_normal(A.shape[0])
        ok = ok and np.linalg.norm(lu_solve(A @ z) - z) <= 1e-3 * np.linalg.norm(z)
    except RuntimeError:
        ok = False
    if not ok:
        raise SingularSystemError("the constrained linear static problem is singular: a mechanism without stiffness "
                                  "in the unloaded reference state, or redundant joints")
    return red.expand(x[: red.n_free]), x[red.n_free:]


def equilibrium(system, settings: NewtonSettings | None = None, q0=None, t: float = 0.0,
                progress=None) -> Equilibrium:
    """Static equilibrium of a constrained system under ``lam`` times its loads and gravity,
    followed from ``lam = 0`` (configuration ``q0``, default the system's reference) to
    ``settings.target`` by load control; ``progress(lam)`` after every converged increment.

    Raises
    ------
    ConvergenceError
        When an increment cannot be cut further (e.g. a free rigid motion under load).
    InputError
        When ``q0`` does not satisfy the constraints.
    """
    settings = NewtonSettings() if settings is None else settings
    if settings.arc_length:
        raise InputError("arc_length = True is not available for constrained systems; allowed: load control")
    if q0 is None and system.reference_state() is not None:
        system.set_state(system.reference_state())  # from the reference: the DKT's frames too
    prob = _ConstrainedProblem(system, t)
    q = (system.q0 if q0 is None else np.asarray(q0, float)).copy()
    if q.shape != (system.n,):
        raise InputError(f"q0 has shape {q.shape}; the system has {system.n} coordinates")
    con = system.constraints(q, t)
    if con is not None and np.abs(con[0]).max(initial=0.0) > 1e-8 * max(1.0, np.abs(q).max()):
        raise InputError(f"q0 violates the constraints by {np.abs(con[0]).max():.3g}; start from a consistent "
                         "configuration")
    check_loaded_translations(system, t)
    x = np.concatenate([q, prob.multipliers(q, settings.target / settings.n_steps)])
    ref = max(np.linalg.norm(prob.external(q)) * abs(settings.target), 1e-300)
    # the path's first state with the multipliers of load factor 0 (x: those of the first increment,
    # Newton's starting guess)
    x_start = np.concatenate([q, prob.multipliers(q, 0.0)])
    path = StaticPath([0.0], [x_start], [[]], [prob.state()], [[]], [[]])
    path = _load_control(prob, x, settings, ref, path, 0.0, progress)
    n = system.n
    return Equilibrium(path.load_factors, [s[:n] for s in path.states], [s[n:] for s in path.states],
                       path.frames, path.residuals)


@dataclass(frozen=True)
class SystemModalSettings:
    """Settings of a modal analysis of a constrained system.

    Parameters
    ----------
    n_modes : int
        Elastic (non-rigid) modes wanted.
    load_factor : float
        The load factor at which the state is in equilibrium (the load stiffness and, with
        the multipliers, the joints' geometric stiffness depend on it).
    shift : float or None
        Shift sigma [rad^2/s^2] of the sparse shift-invert solve; default below zero by
        1e-3 of the diagonal stiffness scale, so rigid modes do not make it singular. With
        the Coriolis coupling the eigenvalue shift is ``-sqrt(|shift|)`` [1/s].
    rigid_tol : float
        Modes with ``|omega^2| <= rigid_tol * max_i(K_ii / M_ii)`` are rigid (the default is a
        few thousand times the round-off of that scale: a pendulum hanging from a stiff plate
        keeps its swing; a free motion that an equilibrium solved to a looser tolerance
        leaves at omega^2 ~ tol may need a larger value).
    dense_limit : int
        Up to this many free coordinates, solve densely on a null-space basis.
    coriolis : bool
        For a system seen in a turning frame (``Multibody(spin=...)``): with its Coriolis
        coupling (``Multibody.gyroscopic``), a quadratic eigenproblem whose modes are complex;
        False: without it.
    gyroscopic_dense_limit : int
        With the Coriolis coupling, up to this many free coordinates solve densely (the
        first-order pencil is twice the size and not symmetric); above, sparse shift-invert
        Arnoldi about ``-omega_1 / 2``, ``omega_1`` the lowest elastic frequency without the
        coupling.
    """

    n_modes: int = 10
    load_factor: float = 1.0
    shift: float | None = None
    rigid_tol: float = 1e-12
    dense_limit: int = 1500
    coriolis: bool = True
    gyroscopic_dense_limit: int = 400

    def __post_init__(self):
        if isinstance(self.n_modes, bool) or not isinstance(self.n_modes, (int, np.integer)) or self.n_modes < 1:
            raise InputError(f"n_modes = {self.n_modes!r} is not allowed; allowed: an integer >= 1")


@dataclass(frozen=True, eq=False)
class SystemModes:
    """Modes of a constrained system about an equilibrium, ascending in omega^2.

    Attributes
    ----------
    omega2 : (k,) eigenvalues omega^2 [rad^2/s^2] of the elastic modes; negative ones are
        unstable directions of the equilibrium (counted in ``unstable_modes``)
    omega : (k,) sqrt(omega^2) [rad/s], NaN for the unstable ones
    shapes : (n, k) mode shapes on all coordinates (fixed ones zero), M-orthonormal, each
        satisfying ``G phi = 0``
    rigid_modes : int
        Zero-frequency motions the joints leave free (e.g. a hub's spin about its axle).
    unstable_modes : int
    dofs : int
        Dimension of the constrained configuration space (free coordinates minus
        independent constraint rows).
    """

    omega2: np.ndarray
    omega: np.ndarray
    shapes: np.ndarray
    rigid_modes: int
    unstable_modes: int
    dofs: int

    @property
    def f(self) -> np.ndarray:
        """Frequencies [Hz]."""
        return self.omega / (2 * np.pi)


def system_modal(system, q, mu=None, settings: SystemModalSettings = SystemModalSettings(),
                 t: float = 0.0) -> SystemModes:
    """Modes of a constrained system about the state ``q`` at rest with multipliers ``mu``
    (from :func:`equilibrium`; None or zeros for an unloaded reference state)."""
    prob = _ConstrainedProblem(system, t)
    q = np.asarray(q, float)
    f, K, con = prob.parts(q, settings.load_factor)
    M = sp.csr_matrix(system.mass(q))
    red = prob.red
    if con is not None:
        G, H = con[1], con[2]
        mu = np.zeros(prob.m) if mu is None else np.asarray(mu, float)
        if mu.shape != (prob.m,):
            raise InputError(f"mu has shape {mu.shape}; the system has {prob.m} constraint rows")
        K = K + H(mu)
        Gf = red.columns(G)
    else:
        Gf = sp.csr_matrix((0, red.n_free))
    Kf, Mf = red.matrix(K), red.matrix(M)
    Kf = ((Kf + Kf.T) / 2).tocsr()
    dM = Mf.diagonal()
    scale = float(np.max(np.abs(Kf.diagonal()) / np.where(dM > 0, dM, np.inf)))
    tol = settings.rigid_tol * scale
    if getattr(system, "spin", None) is not None and settings.coriolis:
        return _gyroscopic_modes(system, q, red, Kf, Mf, Gf, settings, scale, tol)
    if red.n_free <= settings.dense_limit:
        Z = sl.null_space(Gf.toarray()) if Gf.shape[0] else np.eye(red.n_free)
        A, B = Z.T @ (Kf @ Z), Z.T @ (Mf @ Z)
        lam, V = sl.eigh((A + A.T) / 2, (B + B.T) / 2)
        vecs = Z @ V
        dofs = Z.shape[1]
    else:
        lam, vecs, dofs = _sparse_modes(Kf, Mf, Gf, settings, scale, tol)
    rigid = np.abs(lam) <= tol
    keep = np.flatnonzero(~rigid)[: settings.n_modes]
    shapes = red.expand(vecs[:, keep])
    w2 = lam[keep]
    with np.errstate(invalid="ignore"):
        omega = np.where(w2 >= 0, np.sqrt(np.abs(w2)), np.nan)
    return SystemModes(w2, omega, shapes, int(rigid.sum()), int((w2 < 0).sum()), dofs)


def _gyroscopic_modes(system, q, red, Kf, Mf, Gf, settings, scale, tol):
    """``(K + lam C + lam^2 M) phi = 0`` on the constraint surface ``G phi = 0``, ``lam = i omega``:
    ``omega2`` are ``-lam^2`` of the upper half plane (complex shapes)."""
    from .modal import quadratic_eig_dense, upper_half_modes

    C = red.matrix(system.gyroscopic(q))
    if red.n_free <= settings.gyroscopic_dense_limit:
        Z = sl.null_space(Gf.toarray()) if Gf.shape[0] else np.eye(red.n_free)
        A, B, Cz = Z.T @ (Kf @ Z), Z.T @ (Mf @ Z), Z.T @ (C @ Z)
        B = (B + B.T) / 2
        lam, V = quadratic_eig_dense((A + A.T) / 2, Cz, B)
        V, dofs = Z @ V, Z.shape[1]  # B-normal V: Z V is M-normal
    else:
        lam, V, dofs = _sparse_gyroscopic(Kf, Mf, C, Gf, settings, scale, tol)
    wtol = np.sqrt(max(tol, 0.0)) + 1e3 * np.sqrt(np.finfo(float).eps) * np.sqrt(max(np.abs(lam).max(initial=0.0), 1.0))
    lam, V, n_rigid = upper_half_modes(lam, V, Mf, wtol, settings.n_modes)
    shapes = red.expand(V)
    omega = np.abs(lam.imag)
    unstable = int(np.sum(lam.real > wtol))
    return SystemModes(omega**2, np.where(lam.real > wtol, np.nan, omega), shapes, n_rigid, unstable, dofs)


def _sparse_gyroscopic(Kf, Mf, C, Gf, settings, scale, tol):
    """Shift-invert Arnoldi on ``[[0, I], [-K, -C]] z = lam [[I, 0], [0, M]] z`` restricted to
    ``G z_1 = G z_2 = 0``: ``(lam, phi, dofs)``. The operator's solve is the saddle point of
    ``P(sigma) = K + sigma C + sigma^2 M`` and ``G``; its first block lies on the constraint
    surface, so after two applications every Krylov vector does (the start vector is taken
    there), and the directions off it are mapped to zero (infinite eigenvalues, never wanted)."""
    n, m = Kf.shape[0], Gf.shape[0]
    if settings.shift is not None:
        sigma = -np.sqrt(abs(float(settings.shift)))
    else:
        # the lowest elastic frequency without the coupling sets the scale of the wanted ones
        w2, _, _ = _sparse_modes(Kf, Mf, Gf, SystemModalSettings(n_modes=1), scale, tol)
        w2 = w2[np.abs(w2) > tol]
        sigma = -0.5 * np.sqrt(np.abs(w2[0])) if w2.size else -1.0
    P = (Kf + sigma * C + sigma**2 * Mf).tocsc()
    A = sp.bmat([[P, Gf.T], [Gf, None]], format="csc") if m else P
    try:
        lu_solve = factorize_lu(A)
    except RuntimeError:
        raise SingularSystemError("the constrained pencil K + H + sigma C + sigma^2 M is singular on the "
                                  "constraint surface: redundant joints, or choose another shift") from None
    CsM = (C + sigma * Mf).tocsr()

    def op(y):
        y1, y2 = y[:n], y[n:]
        z1 = -lu_solve(np.concatenate([Mf @ y2 + CsM @ y1, np.zeros(m)]))[:n]
        return np.concatenate([z1, y1 + sigma * z1])

    L = spla.LinearOperator((2 * n, 2 * n), matvec=op, dtype=float)
    v0 = op(op(np.random.default_rng(0).standard_normal(2 * n)))
    rank = _rank(Gf)
    k = min(2 * (n - rank) - 2, 2 * (settings.n_modes + 8))
    theta, Zv = spla.eigs(L, k=k, which="LM", v0=v0)
    ok = np.abs(theta) > 1e-12 * np.abs(theta).max()
    return sigma + 1.0 / theta[ok], Zv[:n, ok], n - rank


def _rank(Gf) -> int:
    """The number of independent constraint rows (dense rank where affordable, else all rows)."""
    m, n = Gf.shape
    return int(np.linalg.matrix_rank(Gf.toarray())) if m and m * n <= 4e7 else m


def _sparse_modes(Kf, Mf, Gf, settings, scale, tol):
    """Shift-invert Lanczos on the saddle-point operator (its range satisfies G x = 0)."""
    n, m = Kf.shape[0], Gf.shape[0]
    sigma = -1e-3 * scale if settings.shift is None else float(settings.shift)
    A = sp.bmat([[Kf - sigma * Mf, Gf.T], [Gf, None]], format="csc") if m else sp.csc_matrix(Kf - sigma * Mf)
    try:
        lu_solve = factorize_lu(A)
    except RuntimeError:
        raise SingularSystemError("the constrained stiffness K + H - sigma M is singular on the constraint "
                                  "surface: redundant joints, or choose another shift") from None

    def opinv(b):
        return lu_solve(np.concatenate([b, np.zeros(m)]))[:n]

    op = spla.LinearOperator((n, n), matvec=opinv, dtype=float)
    rng = np.random.default_rng(0)
    v0 = opinv(Mf @ rng.standard_normal(n))
    k = min(n - m - 1, settings.n_modes + 12)
    lam, vecs = spla.eigsh(Kf, k=k, M=Mf, sigma=sigma, OPinv=op, v0=v0, which="LM")
    order = np.argsort(lam)
    lam, vecs = lam[order], vecs[:, order]
    vecs = vecs / np.sqrt(np.einsum("ik,ik->k", vecs, Mf @ vecs))
    return lam, vecs, n - _rank(Gf)
