r"""One step of the energy-conserving scheme (``DynamicSettings(scheme="energy-conserving")``): a
midpoint rule for elements of configuration-dependent mass (the DKT, whose rotation rows of the
mass depend on the nodal tangents), formulated in the step's coordinates ``q`` (the DKT re-bases
its frames between steps; within a step everything is a function of ``q``), for every element.

With ``T(q, v) = v^T M(q) v / 2``, ``V(q)`` the strain energy plus the potential of gravity,
``dq = q1 - q0 = h vbar``, ``vbar = (v0 + v1) / 2``, ``Mbar = (M0 + M1) / 2``, ``dM = M1 - M0``::

    Mbar (v1 - v0) / h + g + f_V + C0 vbar - lam f_ext(q_mid, t_mid) = 0

    f_V = fbar + (dV - fbar . dq) / (dq . w) w,   fbar = (f(q0) + f(q1)) / 2   (Gonzalez 1996)
    g   = g0   + (D  - g0 . dq)   / (dq . w) w,   D = (v1^T dM v1 + v0^T dM v0) / 4
    w   = P Mbar P dq
    g0  = (I - Q) (h(q0, v0) + h(q1, v1)) / 2 + Q dM vbar / h

``h(q, v)`` is the element's convective force (``Model.motion_forces``: ``M a + h + f_int = f``,
``h = dM/dt v - dT/dq``), ``f = f_int - lam f_gravity`` the potential's gradient, ``Q`` the
Euclidean projector onto the rigid translations of ``q_mid`` and ``P = I - Q``. Since ``T1 - T0
= vbar^T Mbar (v1 - v0) + D`` (an identity), the step gives ``E1 - E0 = dq . (lam f_ext - C0
vbar)`` plus the supports' work: free of loads the energy is kept to the Newton tolerance, at
any step size. The linear momentum is kept too: the translations' rows of the step are ``p1 -
p0 = t^T (M1 v1 - M0 v0) = t^T (Mbar dv + dM vbar)``, the internal force and both corrections
have none, and ``g0`` gives them ``t^T dM vbar / h`` (the plain ``h`` would leave an O(h^3)
error per step: the DKT's tangents are not quadratic in the rotations). The angular momentum is
kept to O(h^2) only (the corrections' direction ``w`` has a rotation part). The two
corrections share the direction ``w``, so the step uses their sum; in a pure translation
(``dq . w = 0``) both numerators vanish and the trapezoidal values are used.

Why the trapezoidal ``fbar`` and not Gonzalez's ``f(q_mid)``: the chord midpoint of a rotated
plate is shrunk by ``1 - theta^2 / 8``, and its membrane force is large (on the flying DKT plate
at dt = 0.01 s, 0.41 N against an inertia of 0.02 N), so the midpoint step is far from the motion
and Newton finds a spurious root (4.6 times the strain energy after the first step); the ends
are unstrained.

Newton's matrix ``2 M1 / h^2 + K_t(q1) / 2 + C_t(q1, v1) / h - lam K_ext / 2 + C0 / h + c Mbar +
w grad c^T`` (``C_t`` the convective tangent, ``c w`` the correction; the rank-one term by
Sherman and Morrison; the mass's derivative left out) is factorized at the step's first iterate
and kept while the residual contracts; the residual is the exact equation.

Rigid bodies and joints. A body's coordinates (its centre and axes, ``Multibody``) have a
constant mass and no convective force: its rows are those of the midpoint rule. The joints add
``Gt^T mu`` to the residual and ``Phi(q1) = 0`` to the step, with ``Gt`` a discrete gradient of
the constraints, ``Gt dq = Phi(q1) - Phi(q0)``: for the rows quadratic in the coordinates (the
bodies' axes, the point joints) ``G(q_mid)``; for the rows of a DKT node's triad (fixed joints,
hinges: nonlinear in its rotation vector) ``G(q_mid)`` corrected along ``dq`` on the row's own
coordinates (Gonzalez's construction, row by row). So the reactions do no work over a step
(``mu . Gt dq = 0``), whatever their size, and the energy is kept to the Newton tolerance with
joints too. The triad rows' coordinates are rotations and axes, not positions: the correction
leaves the linear momentum of a free system. Newton's matrix adds ``H(mu) / 2`` (the quadratic
rows' Hessian at ``q_mid``) and the saddle point ``[[A, Gt^T], [G(q1), 0]]`` (not symmetric:
``Phi(q1)``'s Jacobian where the reactions take ``Gt``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..elements.base import RigidKinematics, require
from ..errors import DynamicsError
from ..loads import Gravity, evaluate_loads
from ..solvers import NEWTON_SYMMETRIZE_RTOL, factorize, factorize_kkt, factorize_lu
from .alpha_step import _FLOOR, _non_finite_report
from .em_step import _FLOOR_TOLS, warm_multipliers
from .newton import _at_round_off_floor

#: the largest residual ratio of two iterations that keeps the factorized matrix (an iteration
#: costs a mass, a force and two energies: on the flying DKT plate 0.02 spends 12 % less CPU
#: than em_step's 0.1)
_KEEP = 0.02
#: the relative residual to which the first stage (without the energy correction) is solved
_STAGE_TOL = 1e-6

#: ``dq . w`` below this fraction of ``dq . Mbar dq``: a pure translation (its translations
#: removed, ``P dq`` is round-off), where both numerators vanish and the correction is left out
_PURE = 1e-24

if TYPE_CHECKING:
    from .dynamic import DynamicSettings


def check_system(sysm) -> None:
    """Refuse in one line what the scheme does not run: an element without rigid motions."""
    require(sysm.el, RigidKinematics, "the energy-conserving scheme")


def translations(sysm, q) -> np.ndarray:
    """An orthonormal basis (n, 3) of the rigid translations of ``q`` (Euclidean)."""
    return np.linalg.qr(sysm.translations(q))[0]


def _on_system(sysm, x):
    """A plate's vector or matrix (None: None) on the system's coordinates, the bodies' rows zero."""
    nb = sysm.n - sysm.model.kernel.n_dofs
    if x is None or nb == 0:
        return x
    if np.ndim(x) == 1:
        return np.concatenate([x, np.zeros(nb)])
    from ..multibody.system import block_diag

    return block_diag(x, None, nb)


def _motion_forces(sysm, q, v, want_tangent):
    """The plate's ``f_int + h`` and its tangents on the system's coordinates: a body's rows have
    neither (constant mass; its weight is in the potential)."""
    n = sysm.model.kernel.n_dofs
    return tuple(_on_system(sysm, x) for x in sysm.model.motion_forces(q[:n], v[:n], want_tangent))


class StepEnds:
    """What the step needs of its start ``q0, v0`` (fixed during the step): the mass, the
    energies, the forces ``f_int + h - lam_g f_g`` (gravity at unit factor: ``gravity``), the
    constraints' values."""

    def __init__(self, sysm, q0, v0, t=0.0):
        self.q, self.v = q0, v0
        self.M = sysm.mass(q0)
        self.V = (sysm.strain_energy(q0), sysm.gravity_potential(q0))
        self.f = _motion_forces(sysm, q0, v0, False)[0]
        self.fg = _gravity(sysm, q0)[0]
        con = sysm.constraints(q0, t)
        self.Phi = None if con is None else con[0]


def _direction(Mbar, dq, U):
    """The corrections' direction ``w = P Mbar P dq`` (``P`` removes the translations ``U``):
    ``dq . w > 0`` unless the step is a pure translation. The mass metric makes the correction a
    uniform change of the step's inertia; in the Euclidean one, ``c P dq``, the light rotation
    coordinates take most of it: on the flying DKT plate at dt = 0.01 s Newton then diverged in
    some steps (from a relative residual of 2e-2 after the first stage), the angular momentum
    drifted 10 times more (6.8e-3 against 6.4e-4 over 2 s), and the run took 4 times the CPU."""
    Pdq = dq - U @ (U.T @ dq)
    w = Mbar @ Pdq
    return w - U @ (U.T @ w)


def _gravity(sysm, q):
    """The generalized force of gravity at ``q`` on plate and bodies, and its derivative (None:
    constant)."""
    if sysm.gravity is None:
        return np.zeros_like(q), None
    n = sysm.model.kernel.n_dofs
    f, K = evaluate_loads(sysm.model, [Gravity(sysm.gravity)], q[:n])
    return np.concatenate([f, -sysm.body_weights(1.0)]), _on_system(sysm, K)


def _loads(sysm, q):
    """The plate's other loads at ``q`` (unit factor) on the system's coordinates, and their derivative."""
    if not sysm.loads:
        return np.zeros_like(q), None
    n = sysm.model.kernel.n_dofs
    f, K = evaluate_loads(sysm.model, sysm.loads, q[:n])
    return _on_system(sysm, f), _on_system(sysm, K)


def _convective(sysm, q, v):
    """The convective force ``h(q, v)`` alone (``motion_forces`` less the internal force)."""
    n = sysm.model.kernel.n_dofs
    return _on_system(sysm, sysm.model.motion_forces(q[:n], v[:n], False)[0] - sysm.model.internal_force(q[:n]))


def discrete_constraint_gradient(sysm, start: StepEnds, q1, con1, t: float, h: float):
    """``(Gt, H)``: a discrete gradient of the constraints on the step from ``start`` to ``q1``
    (``Gt (q1 - q0) = Phi(q1) - Phi(q0)``, ``con1 = constraints(q1)``) and the Hessian (a function
    of the multipliers) of its quadratic rows at ``q_mid`` (the module's joints paragraph)."""
    q0 = start.q
    dq = q1 - q0
    _, G, H, *_ = sysm.constraints(0.5 * (q0 + q1), t + 0.5 * h)
    m_q = sysm.quadratic_rows()
    if G.shape[0] == m_q:
        return G, H
    G = G.tocsr()
    Gt = G[m_q:]
    num = con1[0][m_q:] - start.Phi[m_q:] - Gt @ dq
    # the row's own coordinates in the step: Gt's pattern, valued dq
    P = sp.csr_matrix((dq[Gt.indices], Gt.indices, Gt.indptr), shape=Gt.shape)
    den = np.asarray(P.multiply(P).sum(axis=1)).ravel()
    # a row whose coordinates do not move leaves num = O(|dq|^3): below round-off of q, left out
    keep = den > (1e-9 * max(1.0, float(np.abs(q1).max()))) ** 2
    coef = np.where(keep, num / np.where(keep, den, 1.0), 0.0)
    return sp.vstack([G[:m_q], Gt + sp.diags(coef) @ P]).tocsr(), H


def discrete_convective(sysm, start: StepEnds, q1, h: float):
    """``(g, g0, D)`` of the step of length ``h`` from ``start`` to ``q1`` (``v1 = 2 (q1 - q0) / h
    - v0``): the discrete convective term, its trapezoidal part and ``D`` (the module's formulas),
    with ``dq . g = D``. For the tests and the docs: the step adds it to the potential's
    correction (the same direction)."""
    q0, v0 = start.q, start.v
    v1 = 2.0 * (q1 - q0) / h - v0
    qm, vbar, dq = 0.5 * (q0 + q1), 0.5 * (v0 + v1), q1 - q0
    M1 = sysm.mass(q1)
    dM = M1 - start.M
    h_conv = 0.5 * (_convective(sysm, q0, v0) + _convective(sysm, q1, v1))
    U = translations(sysm, qm)
    g0 = h_conv + U @ (U.T @ (dM @ vbar / h - h_conv))
    D = 0.25 * (v1 @ (dM @ v1) + v0 @ (dM @ v0))
    Mbar = 0.5 * (start.M + M1)
    w = _direction(Mbar, dq, U)
    den = float(dq @ w)
    g = g0 if den <= _PURE * float(dq @ (Mbar @ dq)) else g0 + ((D - float(g0 @ dq)) / den) * w
    return g, g0, D


class _Iterate:
    """The step's equations at one iterate ``(q1, mu)``: the residual on all and on the free
    coordinates, its norm, the constraints' norm ``nc``; with ``want_tangent`` the parts of
    Newton's matrix."""

    r_full: np.ndarray

    def __init__(self, sysm, red, prescribe, start: StepEnds, t, h, q1, mu, want_tangent, corrected=True):
        t1, tm = t + h, t + 0.5 * h
        self.t1, self.corrected, self.mu = t1, corrected, mu
        q0, v0 = start.q, start.v
        v1 = 2.0 * (q1 - q0) / h - v0
        prescribe(t1, q1, v1, np.empty_like(v1))
        self.q1, self.v1, self.a1 = q1, v1, (v1 - v0) / h
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            self._evaluate(sysm, start, tm, h, want_tangent)
            self.con = None
            self.nc = 0.0
            if mu is not None:
                con1 = sysm.constraints(q1, t1)
                Gt, H = discrete_constraint_gradient(sysm, start, q1, con1, t, h)
                self.r_full = self.r_full + Gt.T @ mu
                self.con = (con1[0], Gt, H, con1[1])
                self.nc = float(np.linalg.norm(con1[0]) / max(1.0, np.abs(q1).max()))
            self.r = red.vector(self.r_full)
            self.nr = float(np.linalg.norm(self.r))

    def error(self, scale: float) -> float:
        """The iterate's residual relative to ``scale``, and its constraints'."""
        return self.nr / scale + self.nc

    def _evaluate(self, sysm, start, tm, h, want_tangent):
        q0, v0, q1, v1 = start.q, start.v, self.q1, self.v1
        qm, vbar, dq = 0.5 * (q0 + q1), 0.5 * (v0 + v1), q1 - q0
        self.dq = dq
        self.M1 = sysm.mass(q1)
        Mbar, dM = 0.5 * (start.M + self.M1), self.M1 - start.M
        lt = sysm.lam_t(tm)
        # f_int + h at the step's end (the tangent and the convective tangent for Newton's matrix)
        f1, K, Ct = _motion_forces(sysm, q1, v1, want_tangent)
        fg1, Kg = _gravity(sysm, q1)
        f = 0.5 * (start.f + f1)
        U = translations(sysm, qm)
        # the translations' rows of f: those of h, replaced by dM vbar / h (f_int has none)
        f = f + U @ (U.T @ (dM @ vbar / h - f))
        F = f - (0.5 * lt) * (start.fg + fg1)
        V1 = (sysm.strain_energy(q1), sysm.gravity_potential(q1))
        dV = (V1[0] - start.V[0]) + lt * (V1[1] - start.V[1])
        D = 0.25 * (v1 @ (dM @ v1) + v0 @ (dM @ v0))
        w = _direction(Mbar, dq, U)
        den = float(dq @ w)
        Fb, c = F, None
        if self.corrected and den > _PURE * float(dq @ (Mbar @ dq)):  # else a pure translation
            c = (D + dV - float(F @ dq)) / den
            F = F + c * w
        fe, Ke = _loads(sysm, qm)
        r_full = Mbar @ self.a1 + F - lt * fe
        C0 = sysm.damping_matrix()
        if C0 is not None:
            r_full = r_full + C0 @ vbar
        self.r_full, self.f = r_full, F - lt * fe
        self.Mbar = Mbar
        self.parts = None
        if want_tangent:
            S = 0.5 * K
            for Kx in (Kg, Ke):
                if Kx is not None:
                    S = S - 0.5 * lt * Kx
            self.parts = (S, Ct, None if c is None else self._rank_one(S, Ct, Fb, c, w, den, f1, fg1, dM, lt, h))

    def _rank_one(self, S, Ct, Fb, c, w, den, f1, fg1, dM, lt, h):
        """``(w, grad c, c)``: the correction ``c w``'s derivative in ``q1`` is ``c P + w grad c^T`` (without it Newton contracts linearly, by ~0.03 per iteration on the flying
        plate). ``grad (D + dV - F . dq)``: ``dM v1 / h``, the potential's force at ``q1``
        (``f_int(q1) = f(q1) - C_t v1 / 2``: ``h`` is quadratic in v), less ``F + J^T dq`` (``J =
        S + C_t / h``); ``grad den = 2 w``."""
        dq, v1 = self.dq, self.v1
        f_int1 = f1 if Ct is None else f1 - 0.5 * (Ct @ v1)
        JTdq = S.T @ dq if Ct is None else S.T @ dq + (Ct.T @ dq) / h
        grad = dM @ v1 / h + f_int1 - lt * fg1 - Fb - JTdq
        return w, (grad - 2.0 * c * w) / den, c


def _ec_matrix(sysm, red, it_, h, s: DynamicSettings):
    """The factorized Newton matrix on the free coordinates: ``solve(r, Phi) -> [(dq, dmu),
    ...]`` (with and without the correction's rank-one term; ``dmu`` None without joints)."""
    S, Ct, rank_one = it_.parts
    A = (2.0 / h**2) * it_.M1 + S
    if rank_one is not None:  # the correction's c dw/dq1 = c P Mbar P: to first order c Mbar
        A = A + rank_one[2] * it_.Mbar
    C0 = sysm.damping_matrix()
    if C0 is not None:
        A = A + C0 / h
    if Ct is not None:  # the gyroscopic part is not symmetric
        A = A + Ct / h
    if it_.con is not None:
        A = A + 0.5 * it_.con[2](it_.mu)
        try:
            kkt = factorize_kkt(red.matrix(A).tocsc(), red.columns(it_.con[1]), red.columns(it_.con[3]))
        except RuntimeError:
            raise DynamicsError("the constraint equations are singular: redundant or conflicting joints") from None
        m = it_.con[1].shape[0]

        def lu(r, Phi=None):
            x, y = kkt(r, np.zeros(m) if Phi is None else Phi)
            return np.concatenate([x, y])
    else:
        m = 0
        plain = factorize(red.matrix(A), s.solver, NEWTON_SYMMETRIZE_RTOL) if Ct is None \
            else factorize_lu(red.matrix(A))

        def lu(r, Phi=None):
            return plain(r)

    nf = red.n_free

    def split(x):
        return -x[:nf], (None if m == 0 else -x[nf:])

    if rank_one is None:
        return lambda r, Phi: [split(lu(r, Phi))]
    # (A + u z^T)^-1 by Sherman and Morrison, on the saddle point's first block
    u, z = red.vector(rank_one[0]), red.vector(rank_one[1])
    Au = lu(u)
    den = 1.0 + float(z @ Au[:nf])
    if not abs(den) > 1e-12:
        return lambda r, Phi: [split(lu(r, Phi))]

    def solve(r, Phi):
        x = lu(r, Phi)
        return [split(x - Au * (float(z @ x[:nf]) / den)), split(x)]

    return solve


def _advance(new, it_, steps, scale, last):
    """The next iterate: the first correction of ``steps`` (with the rank-one term, then
    without) that lowers the error; else the last, halved (up to six times) until the error
    grows at most tenfold. Far from the root the correction's linearization can throw Newton
    away (the flying DKT plate: 1.8 -> 46 in one iteration), near it the rank-one term is what
    contracts. ``new(q1, mu)`` builds an iterate."""
    def at(d, dmu, f=1.0):
        return new(it_.q1 + f * d, None if dmu is None else it_.mu + dmu)

    for d, dmu in steps:
        nxt = at(d, dmu)
        if np.isfinite(nxt.error(scale)) and nxt.error(scale) < last:
            return nxt
    step = 1.0
    for _ in range(6):
        if np.isfinite(nxt.error(scale)) and nxt.error(scale) <= 10.0 * last:
            break
        step *= 0.5
        nxt = at(steps[-1][0], steps[-1][1], step)
    return nxt


def ec_step(sysm, red, prescribe, q, v, a, t, h, s: DynamicSettings, mu0=None):
    """One step from ``(q, v)`` at ``t`` to ``t + h`` (``a``: the last step's mean acceleration,
    and ``mu0``, the last step's multipliers, for the first guess): ``(q1, v1, a1, a1, iterations,
    M(q1), support work, constraints at q1, multipliers)`` as ``em_step`` returns, or None when
    Newton does not converge (the step is cut). From ``mu = 0`` a step must find the joints'
    whole reactions (a hub's weight), and more of the hub's steps (bench/ec_joints.py, in a trial
    at dt = 0.01 s) failed that way.

    Newton runs twice: first without the energy correction (the trapezoidal forces: a smooth
    equation) to ``_STAGE_TOL``, then from there with it, whose ``c`` (a quotient of energy
    errors) is far from linear away from the root. A safeguard: with the Euclidean direction
    ``P dq`` Newton on the full equation diverged in one step in three of the flying DKT plate
    at dt = 0.01 s; with the mass metric (:func:`_direction`) one stage runs it too, without a
    cut and 13 % faster, and the safeguard costs that.
    """
    start = StepEnds(sysm, q, v, t)
    mu = None if start.Phi is None else warm_multipliers(mu0, start.Phi.size)
    q1 = q + h * v + 0.5 * h * h * a
    it_ = _Iterate(sysm, red, prescribe, start, t, h, q1, mu, True, False)
    scale = max(np.linalg.norm(red.vector(start.M @ it_.a1)), np.linalg.norm(red.vector(it_.f)),
                np.linalg.norm(red.vector(start.M @ it_.v1)) / h, 1e-300)
    total = 0
    for corrected, tol in ((False, max(s.tol, _STAGE_TOL)), (True, s.tol)):
        def make(q1, mu, tangent, corrected=corrected):
            return _Iterate(sysm, red, prescribe, start, t, h, q1, mu, tangent, corrected)

        got = _newton(sysm, red, make, it_ if not corrected else make(it_.q1, it_.mu, True), scale, tol, h, s)
        if got is None:
            return None
        it_, n = got
        total += n
    # the constraints at q1 as the iterate evaluated them: (Phi, G(q1))
    con = None if it_.con is None else (it_.con[0], it_.con[3])
    return (it_.q1.copy(), it_.v1.copy(), it_.a1.copy(), it_.a1.copy(), total, it_.M1,
            red.support_power(it_.r_full, 0.5 * h * (v + it_.v1)), con, None if it_.mu is None else it_.mu.copy())


def _newton(sysm, red, make, it_, scale, tol, h, s: DynamicSettings):
    """Newton from the iterate ``it_`` (``make(q1, mu, tangent)`` builds one) to the tolerance
    ``tol`` of ``scale``: ``(iterate, iterations)`` or None. The matrix is kept while the
    residual contracts by ``_KEEP``; a correction goes through :func:`_advance`.

    A flat residual counts as converged only below ``_FLOOR_TOLS`` times ``tol`` (the
    energy-momentum scheme's rule: above it the step's energy error would be the residual's; on
    bench/flying_dkt.py and bench/ec_joints.py no final-stage step stalled between that and the
    1e-4 of generalized-alpha, four first-stage ones did, at 1.5e-5 to 9e-5, where the bound is
    1e-4 either way). A fresh matrix's correction below the positions' round-off ends Newton: at once below 1e-4
    of the scale, and above it once the residual has stopped falling (a floating-point fixed
    point). A motion that starts from rest has a tiny scale: the first step of a hub spun up from
    rest (examples/multibody/hub.toml with dkt-spacar and no tip load) has a scale of 2e-10 N,
    the internal force's round-off is 8e-14 N, and without the second clause every cut failed."""
    hist: list[float] = []
    solve = None
    last_fresh = False
    for it in range(1, s.max_iter + 1):
        if not np.isfinite(it_.error(scale)):
            sysm.last_failure = _non_finite_report(sysm, it_.q1, it_.t1)
            return None
        hist.append(it_.error(scale))
        done = (it_.nr <= tol * scale and it_.nc <= tol) or (
            last_fresh and _at_round_off_floor(hist, min(1e-4, _FLOOR_TOLS * tol)))
        fresh = solve is None or (len(hist) >= 2 and hist[-1] > _KEEP * hist[-2])
        if not done and fresh:
            if it_.parts is None:
                it_ = make(it_.q1, it_.mu, True)
            try:
                solve = _ec_matrix(sysm, red, it_, h, s)
            except (RuntimeError, DynamicsError):
                return None
        if not done and solve is not None:
            steps = [(red.expand(d), dmu) for d, dmu in solve(it_.r, None if it_.con is None else it_.con[0])]
            if not all(np.all(np.isfinite(d)) for d, _ in steps):
                return None
            done = fresh and np.abs(steps[0][0]).max() <= _FLOOR * np.abs(it_.q1).max() and (
                hist[-1] <= 1e-4 or (len(hist) >= 3 and hist[-1] >= 0.5 * hist[-3]))
        if done:
            return it_, it
        last_fresh = fresh
        it_ = _advance(lambda q1, mu: make(q1, mu, False), it_, steps, scale, hist[-1])
    return None
