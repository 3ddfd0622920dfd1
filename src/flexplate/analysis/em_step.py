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
forces do no work. Newton's matrix ``2 M / h^2 + dDG/dq1 + H(mu) / 2 + C0 / h`` (the discrete
gradient's derivative without that of its Gonzalez correction, ``elements.ancf.gram``) is
factorized at the step's first iterate and kept while the residual contracts.

The step returns what ``alpha_step._step`` returns, with the step's mean acceleration
``(v1 - v0) / h`` and, in the place of the supports' power, their work over the step (the mean
reaction times the mean velocity times h: ``EnergyMonitor(step_work=True)``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import DynamicsError
from ..solvers import NEWTON_SYMMETRIZE_RTOL, factorize
from .alpha_step import _FLOOR, _non_finite_report
from .newton import _at_round_off_floor

if TYPE_CHECKING:
    from .dynamic import DynamicSettings

#: the largest residual ratio of two iterations that keeps the factorized matrix
_KEEP = 0.1
#: a flat residual counts as the round-off floor only below this multiple of ``tol``: the step's
#: residual is the energy it creates (``r . (q1 - q0)``), and generalized-alpha's floor of 1e-4
#: took steps still converging slowly (from 1e-4 to 5e-5 in three iterations) far into the
#: pendulum's run, whose energy balance they walked off to 0.1 by t = 70 s (bench/em_long.py)
_FLOOR_TOLS = 100.0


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


def warm_multipliers(mu0, m: int) -> np.ndarray:
    """The first guess of a step's ``m`` multipliers: the last step's when they fit, else zero."""
    if mu0 is not None and np.shape(mu0) == (m,) and np.all(np.isfinite(mu0)):
        return np.array(mu0, float)
    return np.zeros(m)


class _Iterate:
    """The step's equations at one iterate ``q1 = q + d``: the residual on all and on the free
    coordinates, its norm relative to the step's scale, the constraints.

    Newton iterates on the increment ``d``, not on ``q1``: positions are stored, and a velocity
    ``2 (q1 - q) / h - v`` of a plate 37 m from the origin loses ``eps |q| / (h |v|)`` (1e-12) of
    its digits a step, which walked the angular momentum off by 2e-10 in 300 steps; from ``d``
    it keeps them."""

    def __init__(self, sysm, red, prescribe, M, q, v, t, h, d, lam, want_tangent):
        t1, tm = t + h, t + 0.5 * h
        self.d = d
        q1 = q + d
        v1 = 2.0 * d / h - v
        # the prescribed coordinates' positions and rates at t1 (their accelerations are the mean's)
        prescribe(t1, q1, v1, np.empty_like(v1))
        self.q1, self.v1, self.a1 = q1, v1, (v1 - v) / h
        # a diverging iterate may overflow or degenerate: the isfinite test of the caller fails the step
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            self.f, self.S = sysm.mean_forces(q, q1, v, self.v1, tm, want_tangent)
            self.con_m = sysm.constraints(0.5 * (q + q1), tm)
            self.con = sysm.constraints(q1, t1)
            r_full = M @ self.a1 + self.f
            if self.con is not None:
                r_full = r_full + self.con_m[1].T @ lam
            self.r_full, self.r = r_full, red.vector(r_full)
            self.nr = float(np.linalg.norm(self.r))
            self.nc = 0.0 if self.con is None else float(np.linalg.norm(self.con[0]) / max(1.0, np.abs(q1).max()))


def _rigid_polish(sysm, red, prescribe, M, q, v, t, h, it_):
    """The converged iterate of a free system with the residual's components along the six rigid
    motions of the mean state removed: a step changes the momenta by ``h R(q_mid) r`` (the discrete
    gradient is orthogonal to ``R``), so Newton's tolerance on ``r`` alone lets them walk off by
    1e-12 a step (4.7e-10 of the angular momentum in 10^4 steps, tests/test_energy_momentum.py).
    One Galerkin correction on that subspace, ``R (R 2M/h^2 R^T)^-1 R r``, a rigid motion of the
    end state (it leaves the strain energy), takes them to the residual's round-off."""
    from ..system import rigid_velocity

    qm = 0.5 * (q + it_.q1)
    zero = np.zeros(3)
    R = np.array([rigid_velocity(sysm.model, qm, zero, e) for e in np.eye(3)]
                 + [rigid_velocity(sysm.model, qm, e) for e in np.eye(3)])
    A = (2.0 / h**2) * (R @ (M @ R.T))
    try:
        c = np.linalg.solve(A, -(R @ it_.r_full))
    except np.linalg.LinAlgError:
        return it_
    return _Iterate(sysm, red, prescribe, M, q, v, t, h, it_.d + R.T @ c, None, False)


def em_step(sysm, red, prescribe, q, v, a, t, h, s: DynamicSettings, mu0=None):
    """One step from ``(q, v)`` at ``t`` to ``t + h`` (``a``: the last step's mean acceleration,
    and ``mu0``, the last step's multipliers, for the first guess): ``(q1, v1, a1, a1,
    iterations, M, support work, constraints at q1, multipliers)``, or None when Newton does not
    converge (the step is cut). The last step's multipliers spare the first iterations the
    joints' whole reactions; here they save little (about 1 % of the iterations of the free hub
    under gravity, in a trial), in the energy-conserving scheme they save cut steps (``ec_step``).

    A correction that makes the residual grow more than tenfold is halved (up to six times)
    before the iterate is taken: from the predictor of a fast deformation the stiff membrane
    of a thin plate can throw the first full corrections far away."""
    t1 = t + h
    M = sysm.mass(q)
    con0 = sysm.constraints(q, t)
    lam = None if con0 is None else warm_multipliers(mu0, con0[1].shape[0])
    it_ = _Iterate(sysm, red, prescribe, M, q, v, t, h, h * v + 0.5 * h * h * a, lam, True)
    scale = max(np.linalg.norm(red.vector(M @ it_.a1)), np.linalg.norm(red.vector(it_.f)),
                np.linalg.norm(red.vector(M @ it_.v1)) / h, 1e-300)
    hist: list[float] = []
    solve = None
    last_fresh = False  # the last correction came from the matrix of the iterate it corrected
    for it in range(1, s.max_iter + 1):
        if not np.isfinite(it_.nr + it_.nc):
            sysm.last_failure = _non_finite_report(sysm, it_.q1, t1)
            return None
        hist.append(it_.nr / scale + it_.nc)
        done = (it_.nr <= s.tol * scale and it_.nc <= s.tol) or (
            last_fresh and _at_round_off_floor(hist, min(1e-4, _FLOOR_TOLS * s.tol)))
        # factorized at the step's first iterate, again whenever an iteration contracts the
        # residual by less than a tenth (a kept matrix is cheap per iteration, a fresh one quadratic)
        fresh = solve is None or (len(hist) >= 2 and hist[-1] > _KEEP * hist[-2])
        if not done and fresh:
            if it_.S is None:
                it_ = _Iterate(sysm, red, prescribe, M, q, v, t, h, it_.d, lam, True)
            con_mat = None if it_.con is None else (it_.con[0], it_.con_m[1], it_.con_m[2])
            try:
                solve = _em_matrix(red, M, it_.S, con_mat, lam, h, sysm.damping_matrix(), s)
            except (RuntimeError, DynamicsError):
                return None
        if not done and solve is not None:
            dq, dl = solve(it_.r, None if it_.con is None else it_.con[0])
            if not np.all(np.isfinite(dq)):
                return None
            # the correction is round-off of the positions: this iterate is as good as the next
            done = fresh and hist[-1] <= 1e-4 and np.abs(dq).max() <= _FLOOR * np.abs(it_.q1).max()
        if done:
            if it_.con is None and red.n_free == red.n:
                it_ = _rigid_polish(sysm, red, prescribe, M, q, v, t, h, it_)
            return (it_.q1.copy(), it_.v1.copy(), it_.a1.copy(), it_.a1.copy(), it, M,
                    red.support_power(it_.r_full, 0.5 * h * (v + it_.v1)), it_.con, None if lam is None else lam.copy())
        last_fresh = fresh
        lam_new = lam if dl is None else lam + dl
        step = 1.0
        for _ in range(6):
            nxt = _Iterate(sysm, red, prescribe, M, q, v, t, h, it_.d + step * red.expand(dq), lam_new, False)
            if np.isfinite(nxt.nr) and nxt.nr / scale + nxt.nc <= 10.0 * hist[-1]:
                break
            step *= 0.5
        it_, lam = nxt, lam_new
    return None
