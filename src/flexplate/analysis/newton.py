"""Newton's method for equilibrium paths, shared by the plate's statics
(:mod:`flexplate.analysis.nonlinear`) and the constrained statics of rigid bodies and joints
(:mod:`flexplate.analysis.constrained`): load control with step cutting, a line search on the
energy slope, and Crisfield's cylindrical arc-length method, each by full or modified Newton. They
know no element and no system: they drive a :class:`flexplate.system.Problem`.

Modified Newton keeps the factorized matrix (:class:`_Jacobian`, shared with the time step of
:mod:`flexplate.analysis.alpha_step`) across iterations and increments, and refreshes it at the
current iterate when an iteration reduces the residual by less than ``contraction``
(:func:`_slow`); an increment that fails with a kept matrix is tried again by full Newton before
it is cut.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import AnalysisFailure, InputError
from ..system import Problem

#: Newton gives an increment up once its relative residual exceeds this times its start (or 1):
#: on the slit annular plate (12 x 96, OPT membrane) a first increment of 0.1 P_max climbed to 1e14
#: and stayed above 1e11 for its 25 iterations; the increments that converge peak below 1e5 (the
#: secant predictor's stretched membrane)
DIVERGED = 1e10


class ConvergenceError(AnalysisFailure):
    """Newton's method failed even after cutting the step to the minimum; ``partial`` is the
    equilibrium path up to the last converged increment (a StaticPath)."""


@dataclass(frozen=True)
class NewtonSettings:
    """Settings of the nonlinear static solver.

    Parameters
    ----------
    n_steps : int
        Initial number of equal load increments up to ``target``.
    target : float
        Final load factor.
    tol : float
        Converged when ``|r| <= tol * |f_ext|`` on the free coordinates.
    max_iter : int
        Newton iterations per increment before the increment is cut.
    max_cuts : int
        Halvings of an increment before giving up.
    line_search : bool
        An increment that fails with full Newton steps is tried again with a line search on
        the energy slope (``_line_search``) before it is cut.
    arc_length : bool
        Follow the path by arc length (limit points) instead of load control.
    arc_length_radius : float or None
        Arc-length increment [m-like]; default from the first load step.
    max_increments : int
        Bound on arc-length increments.
    extrapolate : bool
        Start each increment from the secant extrapolation of the last two
        converged states (load control).
    energy_tol : float
        Also converged when the energy norm ``|du . r|`` of a correction has
        fallen below ``energy_tol`` times that of the first one (the residual's
        round-off floor for small loads).
    floor_tol : float
        A residual that stagnates below this (relative) is at its round-off
        floor and counts as converged.
    stops : tuple of float
        Load factors the path must hit exactly (load control), e.g. to record
        the states at given load levels.
    solver : str
        Factorization backend.
    newton : str
        ``"full"`` (the default): a fresh tangent and factorization every iteration.
        ``"modified"``: the factorized tangent is kept across iterations and increments, and
        refreshed at the current iterate when an iteration reduces the residual by less than
        ``contraction``; an increment that fails with a kept matrix is tried again by full Newton
        before it is cut (load control and arc length, whose two solves per iteration share the
        kept factorization). It spends residuals (the internal force alone) instead of tangents
        and factorizations, and stops just below ``tol`` where full Newton lands far below it.
    contraction : float
        Modified Newton: the largest ratio of two successive residuals that keeps the matrix
        (0 < contraction < 1). 0.25, not the time step's 0.5: a DKT strip rolled to a half circle
        (16 x 2 cells, 4 increments) took 44 factorizations at 0.5 and 32 at 0.25 by load control
        (full Newton 63), 56 and 28 by arc length (full 43): at 0.5 the kept matrix crawls far from
        the path and its increments fail into full Newton.
    """

    n_steps: int = 10
    target: float = 1.0
    tol: float = 1e-9
    max_iter: int = 25
    max_cuts: int = 10
    line_search: bool = True
    arc_length: bool = False
    arc_length_radius: float | None = None
    max_increments: int = 500
    extrapolate: bool = True
    stops: tuple = ()
    energy_tol: float = 1e-16
    floor_tol: float = 1e-4
    solver: str = "auto"
    newton: str = "full"
    contraction: float = 0.25

    def __post_init__(self):
        if self.n_steps < 1 or self.max_iter < 1:
            raise InputError("n_steps and max_iter must be >= 1")
        if self.newton not in ("full", "modified"):
            raise InputError(f"newton = {self.newton!r} is not allowed; allowed: full, modified")
        if isinstance(self.contraction, bool) or not (isinstance(self.contraction, (int, float))
                                                      and 0.0 < self.contraction < 1.0):
            raise InputError(f"contraction = {self.contraction!r} is not allowed; allowed: 0 < contraction < 1")


@dataclass
class StaticPath:
    """Equilibrium path: load factors, configurations and Newton residual histories.

    ``residuals[k]`` are the relative residual norms of the Newton iterations
    of increment k, ``energies[k]`` the energy norms ``|du . r|`` of its
    corrections, ``corrections[k]`` the norms ``|du|`` of the corrections. ``frames`` holds the element's extra state per configuration (the DKT's
    nodal frames after re-basing; None for ANCF): ``q`` and its frames together
    define a configuration.
    """

    load_factors: list = field(default_factory=list)
    states: list = field(default_factory=list)
    residuals: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    energies: list = field(default_factory=list)
    corrections: list = field(default_factory=list)

    @property
    def q(self) -> np.ndarray:
        """The last configuration of the path."""
        return self.states[-1]

    def __repr__(self) -> str:
        lam = f", load factor 0..{self.load_factors[-1]:.6g}" if self.load_factors else ""
        return f"StaticPath({max(len(self.states) - 1, 0)} increments{lam})"


def _check_finite(vec, what):
    if not np.all(np.isfinite(vec)):
        raise ConvergenceError(f"{what} is not finite (NaN or Inf)")


class _Jacobian:
    """The factorized iteration matrix of modified Newton, kept across iterations and increments
    (statics) or time steps (dynamics: ``key`` is the step size it was made for).

    ``solve(r) -> A^-1 r``; ``kept``: the iteration in progress runs on a matrix made before it
    (at an earlier increment or step), so that a failure is retried with a fresh one.
    """

    def __init__(self):
        self.solve = None
        self.key = None
        self.kept = False

    def clear(self):
        self.solve, self.key, self.kept = None, None, False


def _slow(hist, contraction: float, tol: float) -> bool:
    """The last iteration reduced the (relative) residual by less than ``contraction``: the kept
    matrix of modified Newton is refreshed. Not within ``100 tol`` of the tolerance, where a flat
    residual is its round-off floor (:func:`_at_round_off_floor`), not a stale matrix."""
    return len(hist) >= 2 and hist[-1] > contraction * hist[-2] and hist[-1] > 100 * tol


def _at_round_off_floor(hist, floor_tol: float) -> bool:
    """The residual has stopped falling at a level far below the load.

    Positions are stored, not displacements, so the internal forces of a
    thin plate carry a round-off floor of about ``eps (l/h)^2`` times the
    membrane force scale; for small loads the relative residual cannot reach
    ``tol``. Three iterations within a factor of two below ``floor_tol``
    count as converged.
    """
    if len(hist) < 4 or hist[-1] > floor_tol:
        return False
    last = hist[-3:]
    return max(last) <= 2.0 * min(last)


def _slope(prob: Problem, q, du, lam, alpha):
    """``(du . r(q + alpha du), |r|)``: the slope of the energy along the correction."""
    rt, _, _ = prob.residual_and_tangent(prob.update(q, alpha * du), lam, tangent=False)
    return float(du @ rt), float(np.linalg.norm(rt))


def _backtrack(prob: Problem, q, du, r, lam, max_evals: int = 6) -> float:
    """The first of 1, 1/2, 1/4, ... that lowers ``|r|`` (1 when none does in ``max_evals``)."""
    nr, a = float(np.linalg.norm(r)), 1.0
    for _ in range(max_evals):
        rt, _, _ = prob.residual_and_tangent(prob.update(q, a * du), lam, tangent=False)
        if np.isfinite(np.linalg.norm(rt)) and np.linalg.norm(rt) < nr:
            return a
        a *= 0.5
    return 1.0


def _line_search(prob: Problem, q, du, r, lam, max_evals: int = 6) -> float:
    """Step length along the Newton correction ``du``: 1 unless the energy has passed its
    minimum along it, else a root of the slope ``s(alpha) = du . r(q + alpha du)`` (regula
    falsi, Illinois variant) to ``|s| <= s(0)/2``.

    Why the slope and not ``|r|``: on a thin plate far from equilibrium the full Newton step
    that halves the energy error may raise ``|r|`` a hundredfold through the membrane forces
    (stiffness ``(L/h)^2`` times that of bending); backtracking on ``|r|`` then takes steps of
    1/64 that stall (the slit annular plate: 26 iterations at a relative residual of 1e-2,
    and increments cut to 1e-6 of the load). A step is shortened only when the slope says the
    energy rises again before ``alpha = 1``.
    """
    if prob.saddle_point:
        # the multipliers of a constrained system: no energy along du; backtrack on |r| (a
        # mechanism's first step, a hub swinging a quarter turn under gravity, overshoots)
        return _backtrack(prob, q, du, r, lam, max_evals)
    s0 = float(du @ r)
    if not np.isfinite(s0) or s0 >= 0.0:
        return 1.0  # not a descent direction of the energy (e.g. past a limit point): Newton's own step
    s1, n1 = _slope(prob, q, du, lam, 1.0)
    if np.isfinite(s1) and (s1 <= 0.5 * abs(s0) or n1 < np.linalg.norm(r)):
        return 1.0
    if not np.isfinite(s1):
        # the full step leaves the element's range (a degenerate cell): halve until finite
        a = 1.0
        for _ in range(max_evals):
            a *= 0.5
            s1, _ = _slope(prob, q, du, lam, a)
            if np.isfinite(s1):
                break
        else:
            return a
        if s1 <= 0.5 * abs(s0):
            return a
        hi, s_hi = a, s1
    else:
        hi, s_hi = 1.0, s1
    lo, s_lo = 0.0, s0
    a, side = hi, 0
    for _ in range(max_evals):
        a = (lo * s_hi - hi * s_lo) / (s_hi - s_lo)
        sa, _ = _slope(prob, q, du, lam, a)
        if not np.isfinite(sa):
            hi, s_hi, side = a, abs(s0), 0
            continue
        if abs(sa) <= 0.5 * abs(s0):
            break
        if sa > 0:
            hi, s_hi = a, sa
            if side == 1:
                s_lo /= 2
            side = 1
        else:
            lo, s_lo = a, sa
            if side == -1:
                s_hi /= 2
            side = -1
    return a


def _matrix(prob: Problem, q, lam, hist, s: NewtonSettings, jac: _Jacobian | None, K):
    """``(solve, fresh)``: the factorized matrix of this iteration and whether it is the tangent
    at ``q``. ``K`` (the tangent at ``q``, or None) by full Newton and for a first or refreshed
    matrix, else the kept one, refreshed at ``q`` when convergence is slow (:func:`_slow`)."""
    if jac is not None and jac.solve is not None and K is None:
        if not _slow(hist, s.contraction, s.tol):
            return jac.solve, False
        K = prob.residual_and_tangent(q, lam)[1]
    solve = prob.factorize(K, s.solver)
    if jac is not None:
        jac.solve, jac.kept = solve, False
    return solve, True


def _newton(prob: Problem, q, lam, s: NewtonSettings, ref, line_search: bool = False,
            jac: _Jacobian | None = None):
    """Newton at fixed load factor (with the slope line search when ``line_search``; modified
    Newton on the kept matrix ``jac`` unless it is None); returns (q, history) or (None, history).

    A correction by a kept matrix that raises the residual is undone, and the iteration goes on
    from the iterate it started from with that iterate's tangent: the secant predictor of a thin
    plate starts at relative residuals of 1e2-1e3 (stretched chords), where the matrix of the last
    increment's end throws the first iterate to 1e6-1e13 (an ANCF cantilever under an end load).
    """
    hist: list[float] = []
    energy: list[float] = []
    steps: list[float] = []
    if jac is not None:
        jac.kept = jac.solve is not None
    fresh = True  # the last correction came from the tangent of its iterate
    back = None  # the iterate a kept matrix's correction started from
    for _ in range(s.max_iter):
        r, K, _ = prob.residual_and_tangent(q, lam, tangent=jac is None or jac.solve is None)
        nr = np.linalg.norm(r)
        if back is not None and not nr <= hist[-1] * ref:
            q = back
            r, K, _ = prob.residual_and_tangent(q, lam)
            nr = np.linalg.norm(r)
        else:
            hist.append(nr / ref)
        if not np.isfinite(nr) or (fresh and nr > DIVERGED * max(1.0, hist[0]) * ref):
            return None, hist
        # a kept matrix converges linearly: a flat residual is its round-off floor only after a
        # correction by the iterate's own tangent
        if nr <= s.tol * ref or (fresh and _at_round_off_floor(hist, s.floor_tol)):
            return q, (hist, energy, steps)
        try:
            solve, fresh = _matrix(prob, q, lam, hist, s, jac, K)
            du = -solve(r)
        except RuntimeError:
            return None, hist
        back = None if fresh else q
        if not np.all(np.isfinite(du)):
            return None, hist
        energy.append(abs(du @ r))
        steps.append(float(np.linalg.norm(du)))
        if fresh and len(energy) > 1 and energy[-1] <= s.energy_tol * energy[0] and nr <= 1e-4 * ref:
            # at the round-off floor of the residual: positions carry ~1e-16 |X|,
            # so tiny loads cannot reach a relative residual of tol
            return prob.update(q, du), (hist, energy, steps)
        alpha = _line_search(prob, q, du, r, lam) if line_search else 1.0
        q = prob.update(q, alpha * du)
    r, _, _ = prob.residual_and_tangent(q, lam, tangent=False)
    hist.append(np.linalg.norm(r) / ref)
    return (q, (hist, energy, steps)) if hist[-1] <= s.tol else (None, hist)


def _load_control(prob: Problem, q, settings: NewtonSettings, ref, path: StaticPath, lam0: float,
                  progress=None) -> StaticPath:
    """Load-controlled increments with step cutting, from ``q`` at ``lam0`` to the target.

    ``prob`` is any problem with ``residual_and_tangent``, ``update``, ``solve``,
    ``rebase`` and ``state`` (the plate's, or a constrained system's).
    """
    lam = lam0
    dlam = (settings.target - lam0) / settings.n_steps
    cuts = 0
    # the last increment as a correction of the configuration it started from, in that
    # configuration's coordinates: for elements with nodal frames, re-basing zeroes the stored
    # rotations, so the difference of two stored states would move the positions and leave the
    # triads behind (drilling and bending strains of membrane stiffness: a relative residual of
    # order 1-10 at every start, whatever the step)
    secant: tuple | None = None
    jac = _Jacobian() if settings.newton == "modified" else None
    while lam < settings.target - 1e-14 * abs(settings.target):
        nxt = min([t for t in tuple(settings.stops) + (settings.target,) if t > lam + 1e-14 * abs(settings.target)])
        step = min(dlam, nxt - lam)
        start = q
        if settings.extrapolate and secant is not None:
            # secant predictor along the path: far better than the tangent
            # predictor for large rotations, which stretches every chord; the rotation
            # coordinates of the last increment, in the frames it started from, are also its
            # rotation in the re-based frames (a rotation vector is fixed by its rotation)
            k = step / secant[1]
            start = q + k * secant[0]
        # by full Newton a constrained system backtracks on |r| in every iteration (its mechanisms'
        # first steps overshoot); a plate, and modified Newton, take full steps first (below)
        every = settings.line_search and prob.saddle_point and jac is None
        qn, hist = _newton(prob, start, lam + step, settings, ref, line_search=every, jac=jac)
        if qn is None and jac is not None:
            # a fresh tangent before the increment is given up: full Newton from the same start
            jac.clear()
            qn, hist = _newton(prob, start, lam + step, settings, ref)
        if qn is None and settings.line_search:
            # full Newton steps first, the line search as the fallback of a failed increment: on
            # the slit annular plate the line search on every iteration tripled the run (the
            # energy minimum along an overshooting step is a short step, and Newton on a
            # stiffening plate recovers from the overshoot in fewer iterations: 31 s against 11 s)
            qn, hist = _newton(prob, start, lam + step, settings, ref, line_search=True)
        why = None if qn is None else prob.inadmissible(qn)
        if why is not None:  # converged, on a branch of the element that is not the plate's
            qn, hist = None, hist[0]
        if qn is None:
            cuts += 1
            if cuts > settings.max_cuts:
                raise ConvergenceError(
                    f"Newton failed at load factor {lam + step:.6g} (last converged {lam:.6g}) after "
                    f"{settings.max_cuts} step cuts; " + (f"the last increment converged to {why}" if why else
                                                          f"residual history {[f'{h:.2e}' for h in hist[-5:]]}"), path
                )
            dlam = step / 2
            continue
        lam = lam + step
        secant = (qn - q, step)
        q = prob.rebase(qn)
        hist, energy, steps = hist
        path.load_factors.append(lam)
        path.states.append(q.copy())
        path.residuals.append(hist)
        path.energies.append(energy)
        path.corrections.append(steps)
        path.frames.append(prob.state())
        if progress is not None:
            progress(lam)
        if len(hist) <= max(8, settings.max_iter // 2):
            # an increment within half the iteration budget: grow back towards the initial step
            # size (a bound of 8 kept thin plates, whose increments take 9-12 iterations from
            # the chord-stretching secant predictor, at the cut size for the rest of the path)
            dlam = min(step * 2.0, (settings.target - lam0) / settings.n_steps)
        cuts = 0
    return path


def _arc_increment(prob: Problem, q, lam, dl, prev, s: NewtonSettings, ref, jac: _Jacobian | None):
    """One increment of arc length ``dl`` from the equilibrium ``(q, lam)`` along the side of the
    last one (``prev``): ``(q_t, Dq, Dlam, history)``, ``q_t`` None when it fails. Modified Newton
    (``jac``) solves for the residual and the load with the same kept factorization."""
    if jac is None or jac.solve is None:
        r, K, fe = prob.residual_and_tangent(q, lam)
        solve = prob.factorize(K, s.solver)
        if jac is not None:
            jac.solve, jac.kept = solve, False
    else:
        r, _, fe = prob.residual_and_tangent(q, lam, tangent=False)
        solve, jac.kept = jac.solve, True
    dq_t = solve(fe)
    sign = 1.0 if dq_t @ prev >= 0 else -1.0
    Dlam = sign * dl / np.linalg.norm(dq_t)
    Dq = Dlam * dq_t
    hist: list[float] = []
    fresh = True
    back = None  # the increment a kept matrix's correction started from (undone if it raises |r|)
    for _it in range(s.max_iter):
        qt = prob.update(q, Dq)
        r, K, fe = prob.residual_and_tangent(qt, lam + Dlam, tangent=jac is None)
        nr = np.linalg.norm(r) / ref
        if back is not None and not nr <= hist[-1]:
            Dq, Dlam = back
            qt = prob.update(q, Dq)
            r, K, fe = prob.residual_and_tangent(qt, lam + Dlam)
        else:
            hist.append(nr)
        if hist[-1] <= s.tol or (fresh and _at_round_off_floor(hist, s.floor_tol)):
            return qt, Dq, Dlam, hist
        solve, fresh = _matrix(prob, qt, lam + Dlam, hist, s, jac, K)
        step = _on_cylinder(Dq, -solve(r), solve(fe), dl)
        if step is None and not fresh:
            # the kept matrix's correction misses the cylinder: this iterate's own tangent
            solve, fresh = _matrix(prob, qt, lam + Dlam, hist, s, jac, prob.residual_and_tangent(qt, lam + Dlam)[1])
            step = _on_cylinder(Dq, -solve(r), solve(fe), dl)
        if step is None:
            break
        back = None if fresh else (Dq, Dlam)
        Dq, Dlam = step[0], Dlam + step[1]
    return None, Dq, Dlam, hist


def _on_cylinder(Dq, dq_r, dq_t, dl):
    """The corrected increment ``(Dq + dq_r + x dq_t, x)`` on the cylinder ``|.| = dl``, the root
    ``x`` closer to the direction of ``Dq``; None when the corrected line misses the cylinder."""
    a = dq_t @ dq_t
    b = 2 * dq_t @ (Dq + dq_r)
    c = (Dq + dq_r) @ (Dq + dq_r) - dl**2
    disc = b * b - 4 * a * c
    if not disc >= 0:
        return None
    roots = ((-b + np.sqrt(disc)) / (2 * a), (-b - np.sqrt(disc)) / (2 * a))
    cand = [Dq + dq_r + x * dq_t for x in roots]
    k = int(np.argmax([cd @ Dq for cd in cand]))
    return cand[k], roots[k]


def _arc_length(prob: Problem, q, s: NewtonSettings, ref, path, progress=None):
    """Crisfield's cylindrical arc length: ``|dq|^2 = dl^2`` on the free coordinates."""
    lam = 0.0
    jac = _Jacobian() if s.newton == "modified" else None
    r, K, fe = prob.residual_and_tangent(q, lam)
    solve = prob.factorize(K, s.solver)
    if jac is not None:
        jac.solve = solve
    dq_t = solve(fe)
    dl = dl0 = s.arc_length_radius or np.linalg.norm(dq_t) * s.target / s.n_steps
    prev = dq_t / np.linalg.norm(dq_t)
    for _ in range(s.max_increments):
        if lam >= s.target:
            break
        why = None
        for _cut in range(s.max_cuts + 1):
            qt, Dq, Dlam, hist = _arc_increment(prob, q, lam, dl, prev, s, ref, jac)
            if qt is None and jac is not None:
                # a fresh tangent before the radius is cut: full Newton from the same start
                jac.clear()
                qt, Dq, Dlam, hist = _arc_increment(prob, q, lam, dl, prev, s, ref, None)
            # a DKT strip rolled by arc length (128 x 2 cells, 32 increments for two turns) landed
            # on a tip node whose director had turned 94 degrees off its cells, and stayed there
            why = None if qt is None else prob.inadmissible(qt)
            if qt is not None and why is None:
                break
            dl /= 2
        else:
            raise ConvergenceError(f"arc length failed after load factor {lam:.6g}"
                                   + (f": the last increment converged to {why}" if why else ""), path)
        q = prob.rebase(qt)
        lam = lam + Dlam
        prev = Dq / np.linalg.norm(Dq)
        if len(hist) <= max(8, s.max_iter // 2):
            # grow back towards the initial radius after cuts (without it one hard increment
            # left the rest of the path at the cut radius: 2000 increments for 1 % of a roll-up)
            dl = min(2.0 * dl, dl0)
        path.load_factors.append(lam)
        path.states.append(q.copy())
        path.residuals.append(hist)
        path.frames.append(prob.state())
        if progress is not None:
            progress(lam)
    if lam < s.target:
        raise ConvergenceError(f"arc length reached load factor {lam:.6g} of the target {s.target:.6g} in "
                               f"max_increments = {s.max_increments} increments; allowed: a larger "
                               "max_increments or arc_length_radius", path)
    return path


from .buckling import BucklingResult, linear_buckling  # noqa: E402,F401  (its former home)
