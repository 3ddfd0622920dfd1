"""Nonlinear statics: Newton-Raphson with load stepping, line search,
adaptive step cutting, and Crisfield's cylindrical arc-length method.

Equilibrium of the free coordinates: ``r(q, lam) = f_int(q) - lam f_ext(q) = 0``
with the exact tangent ``K_t(q) - lam df_ext/dq``. The solver knows no element.
"""

from __future__ import annotations

import numpy as np

from .. import solvers
from ..elements.base import NodeRotations
from ..loads import evaluate_loads
from ..model import Model
from ..solvers import NEWTON_SYMMETRIZE_RTOL
from .newton import ConvergenceError, NewtonSettings, StaticPath, _arc_length, _load_control  # noqa: F401  (re-exported)


class _Problem:
    """A plate under loads: residual and tangent on the free coordinates (plate axes),
    assembled by ``Model`` in one chunked, reduced pass."""

    saddle_point = False  # the plate's coordinates: du . r is the energy's slope

    def __init__(self, model: Model, loads, solver):
        self.model, self.loads, self.solver = model, list(loads), solver

    def residual_and_tangent(self, q, lam, tangent=True):
        m = self.model
        fe, Ke = evaluate_loads(m, self.loads, q)
        if tangent:
            fi, K = m.reduced_matrices(q, ("force", "tangent"))
            if Ke is not None:
                K = (K - lam * m.reduce(Ke)).tocsr()
        else:
            (fi,), K = m.reduced_matrices(q, ("force",)), None
        fe = m.reduce(fe)
        return fi - lam * fe, K, fe

    def update(self, q, du):
        """``q + B du``: a correction of the free coordinates added to the configuration."""
        return q + self.model.expand(du)

    @staticmethod
    def factorize(K, solver):
        """``solve(r) -> K^-1 r``, one factorization (through the module, so that it can be counted)."""
        return solvers.factorize(K, solver, NEWTON_SYMMETRIZE_RTOL)

    def solve(self, K, r, solver):
        return self.factorize(K, solver)(r)

    def rebase(self, q):
        """The configuration re-based to new nodal frames, which the kernel takes on (elements
        with rotation coordinates); ``q`` itself for the others."""
        el = self.model.kernel
        if not isinstance(el, NodeRotations):
            return q
        q, frames = el.rebase(q)
        el.set_state(frames)
        return q

    def state(self):
        return self.model.kernel.state()

    def inadmissible(self, q):
        from ..system import inadmissible

        return inadmissible(self.model, q)


def solve_static(model: Model, loads, settings: NewtonSettings = NewtonSettings(), q0=None,
                 lam0: float = 0.0, progress=None) -> StaticPath:
    """Follow the equilibrium path from ``q0`` (default: reference) under ``lam * loads``,
    from the load factor ``lam0`` (the factor at which ``q0`` is in equilibrium) to
    ``settings.target``; ``progress(lam)`` is called after every converged increment.

    Raises
    ------
    ConvergenceError
        With the load factor reached, when an increment cannot be cut further.
    SingularModelError
        When a part of the mesh may move rigidly along a direction the loads push (no
        support restrains it).
    """
    from .static import check_restrained

    prob = _Problem(model, loads, settings.solver)
    if q0 is None and model.kernel.reference_state() is not None:
        model.kernel.set_state(model.kernel.reference_state())  # from the reference: its frames too
    q = (model.q0 if q0 is None else np.asarray(q0, float)).copy()
    check_restrained(model, "nonlinear static", load=evaluate_loads(model, prob.loads, q)[0])
    r0, _, fe = prob.residual_and_tangent(q, 0.0, tangent=False)
    ref = max(np.linalg.norm(fe) * abs(settings.target), 1e-300)
    path = StaticPath([lam0], [q.copy()], [[]], [prob.state()], [[]], [[]])
    if not np.any(fe) and not np.any(r0):
        # no load on the free coordinates (or one below the floating-point range) and q in
        # equilibrium: q is the solution at every load factor
        path.load_factors.append(settings.target)
        path.states.append(q.copy())
        path.residuals.append([0.0])
        path.frames.append(prob.state())
        path.energies.append([])
        path.corrections.append([])
        return path
    if settings.arc_length:
        return _arc_length(prob, q, settings, ref, path, progress)
    return _load_control(prob, q, settings, ref, path, lam0, progress)
from .buckling import BucklingResult, linear_buckling  # noqa: E402,F401  (its former home)
