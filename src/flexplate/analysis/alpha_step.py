"""One generalized-alpha step of :func:`flexplate.analysis.dynamic.integrate`: the Newton
iteration on the new acceleration (with the joints' multipliers and the kept iteration matrix of
modified Newton), and the projections onto the joints' velocity constraint."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import DynamicsError
from ..solvers import NEWTON_SYMMETRIZE_RTOL, factorize
from ..system import Motion
from .newton import _at_round_off_floor, _Jacobian, _slow  # the kept matrix of modified Newton, shared with statics

if TYPE_CHECKING:
    from .dynamic import DynamicSettings


def _kkt_solve(S, G, rhs_dyn, rhs_con):
    """Solve [[S, G^T], [G, 0]] [x; y] = [rhs_dyn; rhs_con] (``solvers.factorize_kkt``)."""
    from ..solvers import factorize_kkt

    try:
        return factorize_kkt(S, G)(rhs_dyn, rhs_con)
    except RuntimeError:
        raise DynamicsError("the constraint equations are singular: redundant or conflicting joints") from None


def _project_velocity(M, con, v, red):
    """The free part of the M-closest velocity to ``v`` with ``G v + Phi_t = 0`` (consistent
    initial rates)."""
    Phi, G, _, Phi_t, _ = con
    Gf = red.columns(G)
    Mf = red.matrix(M)
    vf = red.vector(v)
    rhs_c = -(Phi_t + G @ v) + Gf @ vf
    dv, _ = _kkt_solve(Mf, Gf, Mf @ vf, rhs_c)
    return dv


def _on_velocity_constraint(sysm, red, out, tol):
    """The step's result with its velocity projected onto the velocity constraint when it has
    left it by more than ``tol |v|`` (systems with joints; the others unchanged); None (the step
    fails and is cut) when the projection is singular."""
    qn, vn, an, abn, it, mt, power, con, lam = out
    if con is None:
        return out
    _, G, _, Phi_t, _ = con
    if np.linalg.norm(G @ vn + Phi_t) <= tol * max(np.linalg.norm(vn), 1e-300):
        return out
    M = sysm.mass(qn) if mt.M is None else mt.M
    try:
        vf = _project_velocity(M, con, vn, red)
    except DynamicsError as exc:
        sysm.last_failure = f"the velocity projection onto the joints failed: {exc}"
        return None
    vn = vn + red.expand(vf - red.vector(vn))
    return (qn, vn, an, abn, it, Motion(mt.r, mt.f, mt.Ma, M @ vn, M, mt.K, mt.Ct), power, con, lam)


def _initial_acceleration(M, f, con, v, a, red):
    """The free part of the initial acceleration that satisfies the constraints."""
    Phi, G, H, _, Phi_tt = con
    Gf = red.columns(G)
    # acceleration-level constraint: G a + v^T H_k v + Phi_tt = 0
    quad = H.quadratic(v) if H is not None else 0.0
    rhs_c = -(quad + Phi_tt) - (G @ a - Gf @ red.vector(a))
    af_, lam = _kkt_solve(red.matrix(M), Gf, -red.vector(f + M @ a), rhs_c)
    return af_, lam


def _non_finite_report(sysm, q, t) -> str:
    """Which cell produced NaN or Inf, for the error message."""
    el = getattr(sysm, "el", None)
    if el is None:
        return "NaN or Inf in the equations"
    n = getattr(sysm, "n_plate", len(q))
    qp = q[:n]
    if not np.all(np.isfinite(qp)):
        node = int(np.nonzero(~np.isfinite(qp))[0][0]) // el.n_dofs_per_node
        return f"NaN or Inf in the coordinates of node {node} at t = {t:.6g} s"
    with np.errstate(all="ignore"):
        f = el.internal_force(qp)
    bad = np.nonzero(~np.all(np.isfinite(f), axis=1))[0]
    if bad.size:
        return (f"NaN or Inf in the internal forces of element {int(bad[0])} ({el.name}, nodes "
                f"{el.mesh.cells[bad[0]].tolist()}) at t = {t:.6g} s")
    return f"NaN or Inf in the inertia or load terms at t = {t:.6g} s"


#: a Newton correction of the positions below this fraction of their magnitude is their round-off
#: (measured: 2e-15 to 5e-15 at the residual's floor on an ANCF cantilever of steel, 1e-13 one
#: iteration before it)
_FLOOR = 64 * np.finfo(float).eps


def _stagnated(hist) -> bool:
    """The residual stopped falling far below the force scale: its round-off
    floor (positions are stored, so stiff membranes limit the absolute force
    precision; see analysis.newton)."""
    return _at_round_off_floor(hist, 1e-4)


def _predicted(s: DynamicSettings, coef, a, abar):
    """Newton's first guess of the step's acceleration (``DynamicSettings.predictor``)."""
    am, af, gamma, beta = coef
    if s.predictor == "acceleration":
        return a.copy()
    # q' = q + h v: (1/2 - beta) abar + beta abar' = 0, and abar' = ((1 - af) a' + af a - am abar) / (1 - am)
    ab1 = -(0.5 - beta) / beta * abar
    return ((1 - am) * ab1 - af * a + am * abar) / (1 - af)


def _multipliers(sysm, q, t, r_full, lam):
    """The converged step's multipliers: ``lam``, or with joints eliminated
    (``multibody.elimination.WeldElimination``) those of every row of the system's."""
    from ..multibody.elimination import WeldElimination

    if isinstance(sysm, WeldElimination):
        return sysm.multipliers(q, t, r_full, lam)
    return None if lam is None else np.array(lam, float)


def _step(sysm, red, prescribe, q, v, a, abar, t, h, coef, s: DynamicSettings, jac: _Jacobian | None = None,
          full: bool = False):
    am, af, gamma, beta = coef
    jac = _Jacobian() if jac is None else jac
    full = full or s.newton == "full"
    if jac.key != h or full:
        jac.clear()
    jac.kept = jac.solve is not None
    t1 = t + h
    bp = h * h * beta * (1 - af) / (1 - am)
    gp = h * gamma * (1 - af) / (1 - am)
    a1 = _predicted(s, coef, a, abar)
    q1 = np.empty_like(q)
    v1 = np.empty_like(v)
    lam = None

    def update(a1):
        ab1 = ((1 - af) * a1 + af * a - am * abar) / (1 - am)
        q1[:] = q + h * v + h * h * (0.5 - beta) * abar + h * h * beta * ab1
        v1[:] = v + h * (1 - gamma) * abar + h * gamma * ab1
        return ab1

    prescribe(t1, q1, v1, a1)
    ab1 = update(a1)
    prescribe(t1, q1, v1, a1)
    scale = None
    hist: list[float] = []
    for it in range(1, s.max_iter + 1):
        # modified Newton evaluates the tangent only where the kept matrix is refreshed
        # near the tolerance a flat residual is its round-off floor (``_stagnated``), not a stale matrix
        slow = _slow(hist, s.contraction, s.tol)
        if slow and jac.kept and hist[-1] > hist[-2]:
            # the matrix of an earlier step drove the first iterates away: retried afresh (integrate)
            return None
        fresh = full or jac.solve is None or slow
        # a diverging iterate may overflow: the isfinite test below fails the step (it is cut), quietly
        with np.errstate(over="ignore", invalid="ignore"):
            # M(q1) a1 without the mass matrix where the element can (formed when fresh); the first
            # iteration's inertia and forces apart, for the scale
            mt = sysm.motion_terms(q1, v1, a1, t1, fresh, split=scale is None)
            K, Ct = mt.K, mt.Ct
            con = sysm.constraints(q1, t1)
            r_full = mt.r
            if con is not None:
                Phi, G, H, _, _ = con
                if lam is None:
                    lam = np.zeros(G.shape[0])
                r_full = r_full + G.T @ lam
            r = red.vector(r_full)
            if scale is None:
                # |M v| / h: the force that would stop the motion within the step, a floor for
                # a (near-)rigid motion whose inertia and elastic forces both vanish
                scale = max(np.linalg.norm(red.vector(mt.Ma)), np.linalg.norm(red.vector(mt.f)),
                            np.linalg.norm(red.vector(mt.Mv)) / h, 1e-300)
            nr = np.linalg.norm(r)
            nc = 0.0 if con is None else np.linalg.norm(Phi) / max(1.0, np.abs(q1).max())
        if not np.isfinite(nr + nc):
            sysm.last_failure = _non_finite_report(sysm, q1, t1)
            jac.clear()
            return None
        hist.append(nr / scale + nc)
        if (nr <= s.tol * scale and nc <= s.tol) or _stagnated(hist):
            # con: the constraints at the converged q1 (the velocity projection's)
            return (q1.copy(), v1.copy(), a1.copy(), ab1.copy(), it, mt, red.support_power(r_full, v1), con,
                    _multipliers(sysm, q1, t1, r_full, lam))
        if fresh:
            try:
                jac.solve = _factorize_step(red, mt.M, K, Ct, con, lam, bp, gp, s)
            except (RuntimeError, DynamicsError):
                jac.clear()
                return None
            jac.key, jac.kept = h, False
        da, dl = jac.solve(r, None if con is None else Phi)
        if fresh and hist[-1] <= 1e-4 and bp * np.abs(da).max() <= _FLOOR * np.abs(q1).max():
            # the correction is round-off of the positions: this iterate is as good as the next (only
            # with the tangent of this iterate: a kept matrix may map a residual onto stiff directions)
            return (q1.copy(), v1.copy(), a1.copy(), ab1.copy(), it, mt, red.support_power(r_full, v1), con,
                    _multipliers(sysm, q1, t1, r_full, lam))
        if not np.all(np.isfinite(da)):
            jac.clear()
            return None
        if dl is not None:
            lam = lam + dl * bp
        a1 += red.expand(da)
        ab1 = update(a1)
        prescribe(t1, q1, v1, a1)
    return None


def _factorize_step(red, M, K, Ct, con, lam, bp, gp, s: DynamicSettings):
    """The factorized iteration matrix ``M + gp (C + dh/dv) + bp (K + H(lam))`` on the free
    coordinates (with the joints' rows ``bp G``): ``solve(r, Phi) -> (da, dlam / bp or None)``."""
    S = M + bp * K
    if Ct is not None:
        S = S + gp * Ct
    if con is not None and con[2] is not None:
        S = S + bp * con[2](lam)
    S = red.matrix(S)
    if con is None:
        lu = factorize(S, s.solver, NEWTON_SYMMETRIZE_RTOL)
        return lambda r, _: (-lu(r), None)
    from ..solvers import factorize_kkt

    try:
        kkt = factorize_kkt(S.tocsc(), red.columns(con[1]) * bp)
    except RuntimeError:
        raise DynamicsError("the constraint equations are singular: redundant or conflicting joints") from None
    return lambda r, Phi: kkt(-r, -Phi)
