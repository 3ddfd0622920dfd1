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
and kept while the residual contracts; the residual is the exact equation. Joints and
rigid bodies are refused (the DKT's triad rows are not quadratic in the step's coordinates:
their forces would work).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..elements.base import RigidKinematics, require
from ..errors import InputError
from ..loads import Gravity, evaluate_loads
from ..solvers import NEWTON_SYMMETRIZE_RTOL, factorize, factorize_lu
from .alpha_step import _FLOOR, _non_finite_report, _stagnated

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
    """Refuse in one line what the scheme does not run: joints and rigid bodies."""
    if sysm.n != sysm.model.kernel.n_dofs or sysm.constraints(sysm.q0, 0.0) is not None:
        raise InputError("scheme = 'energy-conserving' runs a plate without joints or rigid bodies (its supports "
                         "and pins allowed); allowed for joints: scheme = 'energy-momentum' (ancf-tp) or "
                         "'generalized-alpha'")
    require(sysm.el, RigidKinematics, "the energy-conserving scheme")


def translations(model, q) -> np.ndarray:
    """An orthonormal basis (n, 3) of the rigid translations of ``q`` (Euclidean)."""
    el = require(model.kernel, RigidKinematics, "the energy-conserving scheme")
    U = np.array([el.rigid_rates(q, np.zeros(3), e) for e in np.eye(3)]).T
    return np.linalg.qr(U)[0]


class StepEnds:
    """What the step needs of its start ``q0, v0`` (fixed during the step): the mass, the
    energies, the forces ``f_int + h - lam_g f_g`` (gravity at unit factor: ``gravity``)."""

    def __init__(self, sysm, q0, v0):
        self.q, self.v = q0, v0
        self.M = sysm.mass(q0)
        self.V = (sysm.strain_energy(q0), sysm.gravity_potential(q0))
        self.f = sysm.model.motion_forces(q0, v0, False)[0]
        self.fg = _gravity(sysm, q0)[0]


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
    """The generalized force of gravity at ``q`` and its derivative (None: constant)."""
    if sysm.gravity is None:
        return np.zeros_like(q), None
    return evaluate_loads(sysm.model, [Gravity(sysm.gravity)], q)


def _convective(model, q, v):
    """The convective force ``h(q, v)`` alone (``motion_forces`` less the internal force)."""
    return model.motion_forces(q, v, False)[0] - model.internal_force(q)


def discrete_convective(sysm, start: StepEnds, q1, h: float):
    """``(g, g0, D)`` of the step of length ``h`` from ``start`` to ``q1`` (``v1 = 2 (q1 - q0) / h
    - v0``): the discrete convective term, its trapezoidal part and ``D`` (the module's formulas),
    with ``dq . g = D``. For the tests and the docs: the step adds it to the potential's
    correction (the same direction)."""
    model, q0, v0 = sysm.model, start.q, start.v
    v1 = 2.0 * (q1 - q0) / h - v0
    qm, vbar, dq = 0.5 * (q0 + q1), 0.5 * (v0 + v1), q1 - q0
    M1 = sysm.mass(q1)
    dM = M1 - start.M
    h_conv = 0.5 * (_convective(model, q0, v0) + _convective(model, q1, v1))
    U = translations(model, qm)
    g0 = h_conv + U @ (U.T @ (dM @ vbar / h - h_conv))
    D = 0.25 * (v1 @ (dM @ v1) + v0 @ (dM @ v0))
    Mbar = 0.5 * (start.M + M1)
    w = _direction(Mbar, dq, U)
    den = float(dq @ w)
    g = g0 if den <= _PURE * float(dq @ (Mbar @ dq)) else g0 + ((D - float(g0 @ dq)) / den) * w
    return g, g0, D


class _Iterate:
    """The step's equations at one iterate ``q1``: the residual on all and on the free
    coordinates, its norm; with ``want_tangent`` the parts of Newton's matrix."""

    def __init__(self, sysm, red, prescribe, start: StepEnds, t, h, q1, want_tangent, corrected=True):
        t1, tm = t + h, t + 0.5 * h
        self.t1, self.corrected = t1, corrected
        q0, v0 = start.q, start.v
        v1 = 2.0 * (q1 - q0) / h - v0
        prescribe(t1, q1, v1, np.empty_like(v1))
        self.q1, self.v1, self.a1 = q1, v1, (v1 - v0) / h
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            self._evaluate(sysm, start, tm, h, want_tangent)
            self.r = red.vector(self.r_full)
            self.nr = float(np.linalg.norm(self.r))

    def _evaluate(self, sysm, start, tm, h, want_tangent):
        model, q0, v0, q1, v1 = sysm.model, start.q, start.v, self.q1, self.v1
        qm, vbar, dq = 0.5 * (q0 + q1), 0.5 * (v0 + v1), q1 - q0
        self.dq = dq
        self.M1 = sysm.mass(q1)
        Mbar, dM = 0.5 * (start.M + self.M1), self.M1 - start.M
        lt = sysm.lam_t(tm)
        # f_int + h at the step's end (the tangent and the convective tangent for Newton's matrix)
        f1, K, Ct = model.motion_forces(q1, v1, want_tangent)
        fg1, Kg = _gravity(sysm, q1)
        f = 0.5 * (start.f + f1)
        U = translations(model, qm)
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
        fe, Ke = evaluate_loads(model, sysm.loads, qm) if sysm.loads else (np.zeros_like(qm), None)
        r_full = Mbar @ self.a1 + F - lt * fe
        if sysm.C0 is not None:
            r_full = r_full + sysm.C0 @ vbar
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


def _ec_matrix(red, it_, h, C0, s: DynamicSettings):
    """The factorized Newton matrix on the free coordinates: ``solve(r) -> [dq, ...]`` (with and
    without the correction's rank-one term)."""
    S, Ct, rank_one = it_.parts
    A = (2.0 / h**2) * it_.M1 + S
    if rank_one is not None:  # the correction's c dw/dq1 = c P Mbar P: to first order c Mbar
        A = A + rank_one[2] * it_.Mbar
    if C0 is not None:
        A = A + C0 / h
    if Ct is None:
        lu = factorize(red.matrix(A), s.solver, NEWTON_SYMMETRIZE_RTOL)
    else:  # the gyroscopic part is not symmetric
        lu = factorize_lu(red.matrix(A + Ct / h))
    if rank_one is None:
        return lambda r: [-lu(r)]
    # (A + u z^T)^-1 by Sherman and Morrison
    u, z = red.vector(rank_one[0]), red.vector(rank_one[1])
    Au = lu(u)
    den = 1.0 + float(z @ Au)
    if not abs(den) > 1e-12:
        return lambda r: [-lu(r)]

    def solve(r):
        x = lu(r)
        return [-(x - Au * (float(z @ x) / den)), -x]

    return solve


def _advance(new, it_, dqs, scale, last):
    """The next iterate: the first correction of ``dqs`` (with the rank-one term, then without)
    that lowers the residual; else the last, halved (up to six times) until the residual grows
    at most tenfold. Far from the root the correction's linearization can throw Newton away (the
    flying DKT plate: 1.8 -> 46 in one iteration), near it the rank-one term is what contracts."""
    for d in dqs:
        nxt = new(it_.q1 + d)
        if np.isfinite(nxt.nr) and nxt.nr / scale < last:
            return nxt
    step = 1.0
    for _ in range(6):
        if np.isfinite(nxt.nr) and nxt.nr / scale <= 10.0 * last:
            break
        step *= 0.5
        nxt = new(it_.q1 + step * dqs[-1])
    return nxt


def ec_step(sysm, red, prescribe, q, v, a, t, h, s: DynamicSettings):
    """One step from ``(q, v)`` at ``t`` to ``t + h`` (``a``: the last step's mean acceleration,
    for the first guess): ``(q1, v1, a1, a1, iterations, M(q1), support work, None, None)`` as
    ``em_step`` returns, or None when Newton does not converge (the step is cut).

    Newton runs twice: first without the energy correction (the trapezoidal forces: a smooth
    equation) to ``_STAGE_TOL``, then from there with it, whose ``c`` (a quotient of energy
    errors) is far from linear away from the root. A safeguard: with the Euclidean direction
    ``P dq`` Newton on the full equation diverged in one step in three of the flying DKT plate
    at dt = 0.01 s; with the mass metric (:func:`_direction`) one stage runs it too, without a
    cut and 13 % faster, and the safeguard costs that.
    """
    start = StepEnds(sysm, q, v)
    q1 = q + h * v + 0.5 * h * h * a
    it_ = _Iterate(sysm, red, prescribe, start, t, h, q1, True, False)
    scale = max(np.linalg.norm(red.vector(start.M @ it_.a1)), np.linalg.norm(red.vector(it_.f)),
                np.linalg.norm(red.vector(start.M @ it_.v1)) / h, 1e-300)
    total = 0
    for corrected, tol in ((False, max(s.tol, _STAGE_TOL)), (True, s.tol)):
        def make(q1, tangent, corrected=corrected):
            return _Iterate(sysm, red, prescribe, start, t, h, q1, tangent, corrected)

        got = _newton(sysm, red, make, it_ if not corrected else make(it_.q1, True), scale, tol, h, s)
        if got is None:
            return None
        it_, n = got
        total += n
    return (it_.q1.copy(), it_.v1.copy(), it_.a1.copy(), it_.a1.copy(), total, it_.M1,
            red.support_power(it_.r_full, 0.5 * h * (v + it_.v1)), None, None)


def _newton(sysm, red, make, it_, scale, tol, h, s: DynamicSettings):
    """Newton from the iterate ``it_`` (``make(q1, tangent)`` builds one) to the tolerance ``tol``
    of ``scale``: ``(iterate, iterations)`` or None. The matrix is kept while the residual
    contracts by ``_KEEP``; a correction goes through :func:`_advance`."""
    hist: list[float] = []
    solve = None
    last_fresh = False
    for it in range(1, s.max_iter + 1):
        if not np.isfinite(it_.nr):
            sysm.last_failure = _non_finite_report(sysm, it_.q1, it_.t1)
            return None
        hist.append(it_.nr / scale)
        done = it_.nr <= tol * scale or (last_fresh and _stagnated(hist))
        fresh = solve is None or (len(hist) >= 2 and hist[-1] > _KEEP * hist[-2])
        if not done and fresh:
            if it_.parts is None:
                it_ = make(it_.q1, True)
            try:
                solve = _ec_matrix(red, it_, h, sysm.C0, s)
            except RuntimeError:
                return None
        if not done and solve is not None:
            dqs = [red.expand(d) for d in solve(it_.r)]
            if not all(np.all(np.isfinite(d)) for d in dqs):
                return None
            done = fresh and hist[-1] <= 1e-4 and np.abs(dqs[0]).max() <= _FLOOR * np.abs(it_.q1).max()
        if done:
            return it_, it
        last_fresh = fresh
        it_ = _advance(lambda q1: make(q1, False), it_, dqs, scale, hist[-1])
    return None
