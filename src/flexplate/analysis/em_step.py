r"""One step of the energy-momentum scheme (``DynamicSettings(scheme="energy-momentum")``): the
midpoint rule with the discrete gradient of the strain energy (Gonzalez 1996; Simo and
Tarnow 1992 for the membrane part),

    q1 = q0 + h (v0 + v1) / 2
    M (v1 - v0) / h + f_dg(q0, q1) + C0 (v0 + v1) / 2 - lam f_ext(q_mid, t_mid) + G(q_mid)^T mu = 0
    Phi(q1) = 0

for elements of constant mass whose force has a discrete gradient (``elements.base.
DiscreteGradient``: the ANCF thin plate). Free of loads and damping, the step keeps the energy
``v^T M v / 2 + V(q)`` to the solver tolerance, and linear and angular momentum too: the
discrete gradient is orthogonal to the rigid motions of ``q_mid``, and the rows of the joints
are quadratic in the coordinates, so ``G(q_mid) (q1 - q0) = Phi(q1) - Phi(q0)`` and their
forces do no work. Newton's matrix ``2 M / h^2 + (K(q_mid) + H(mu)) / 2 + C0 / h`` is the
first-order part of the exact one (the discrete gradient's own derivative left out).

The step returns what ``alpha_step._step`` returns: the accelerations are the step's mean
``(v1 - v0) / h``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import DynamicsError
from ..solvers import NEWTON_SYMMETRIZE_RTOL, factorize
from .alpha_step import _FLOOR, _non_finite_report, _stagnated

if TYPE_CHECKING:
    from .dynamic import DynamicSettings


def _em_matrix(red, M, S, con, lam, h, C0, s: DynamicSettings):
    """The factorized Newton matrix on the free coordinates: ``solve(r, Phi) -> (dq, dmu)``."""
    A = (2.0 / h**2) * M + S
    if C0 is not None:
        A = A + C0 / h
    if con is not None and con[2] is not None:
        A = A + 0.5 * con[2](lam)
    A = red.matrix(A)
    if con is None:
        lu = factorize(A, s.solver, NEWTON_SYMMETRIZE_RTOL)
        return lambda r, _: (-lu(r), None)
    from ..solvers import factorize_kkt

    try:
        kkt = factorize_kkt(A.tocsc(), red.columns(con[1]))
    except RuntimeError:
        raise DynamicsError("the constraint equations are singular: redundant or conflicting joints") from None
    return lambda r, Phi: kkt(-r, -Phi)


def em_step(sysm, red, prescribe, q, v, a, abar, t, h, coef, s: DynamicSettings, jac=None, full: bool = False):
    """One step from ``(q, v)`` at ``t`` to ``t + h``: ``(q1, v1, a1, a1, iterations, M, support
    work, constraints at q1, multipliers)``, or None when Newton does not converge (the step is
    cut). ``coef``, ``abar``, ``jac`` and ``full`` belong to generalized-alpha and are unused."""
    t1, tm = t + h, t + 0.5 * h
    M = sysm.mass(q)
    q1 = q + h * v + 0.5 * h * h * a
    v1 = 2.0 * (q1 - q) / h - v
    a1 = (v1 - v) / h
    prescribe(t1, q1, v1, a1)
    lam = None
    scale = None
    hist: list[float] = []
    C0 = sysm.C0
    for it in range(1, s.max_iter + 1):
        with np.errstate(over="ignore", invalid="ignore"):
            qm = 0.5 * (q + q1)
            f, S = sysm.mean_forces(q, q1, v, v1, tm, True)
            con_m = sysm.constraints(qm, tm)
            con = sysm.constraints(q1, t1)
            r_full = M @ ((v1 - v) / h) + f
            if con is not None:
                if lam is None:
                    lam = np.zeros(con[1].shape[0])
                r_full = r_full + con_m[1].T @ lam
            r = red.vector(r_full)
            if scale is None:
                scale = max(np.linalg.norm(red.vector(M @ ((v1 - v) / h))), np.linalg.norm(red.vector(f)),
                            np.linalg.norm(red.vector(M @ v1)) / h, 1e-300)
            nr = np.linalg.norm(r)
            nc = 0.0 if con is None else np.linalg.norm(con[0]) / max(1.0, np.abs(q1).max())
        if not np.isfinite(nr + nc):
            sysm.last_failure = _non_finite_report(sysm, q1, t1)
            return None
        hist.append(nr / scale + nc)
        a1 = (v1 - v) / h
        if (nr <= s.tol * scale and nc <= s.tol) or _stagnated(hist):
            return (q1.copy(), v1.copy(), a1.copy(), a1.copy(), it, M, red.support_power(r_full, 0.5 * h * (v + v1)), con,
                    None if lam is None else lam.copy())
        con_mat = None if con is None else (con[0], con_m[1], con_m[2])
        try:
            solve = _em_matrix(red, M, S, con_mat, lam, h, C0, s)
        except (RuntimeError, DynamicsError):
            return None
        dq, dl = solve(r, None if con is None else con[0])
        if not np.all(np.isfinite(dq)):
            return None
        if hist[-1] <= 1e-4 and np.abs(dq).max() <= _FLOOR * np.abs(q1).max():
            # the correction is round-off of the positions: this iterate is as good as the next
            return (q1.copy(), v1.copy(), a1.copy(), a1.copy(), it, M, red.support_power(r_full, 0.5 * h * (v + v1)), con,
                    None if lam is None else lam.copy())
        if dl is not None:
            lam = lam + dl
        q1 = q1 + red.expand(dq)
        v1 = 2.0 * (q1 - q) / h - v
        a1 = (v1 - v) / h
        prescribe(t1, q1, v1, a1)
    return None
