"""Implicit dynamics: the generalized-alpha method of Chung and Hulbert.

Equations of motion on the free coordinates,
``M(q) a + h(q, v) + C v + f_int(q) = lam(t) f_ext(q)``, with the fixed
coordinates either held or prescribed as functions of time (e.g. a clamped
edge driven by a hub). The algorithm (in the form of Arnold and Bruls, with
the auxiliary acceleration ``abar``)::

    (1 - am) abar' + am abar = (1 - af) a' + af a
    q' = q + dt v + dt^2 (1/2 - beta) abar + dt^2 beta abar'
    v' = v + dt (1 - gamma) abar + dt gamma abar'

with ``am = (2 rho - 1)/(rho + 1)``, ``af = rho/(rho + 1)``,
``gamma = 1/2 + af - am``, ``beta = (gamma + 1/2)^2 / 4`` for the spectral
radius ``rho = rho_inf`` in [0, 1]: ``rho_inf = 1`` is the trapezoidal rule
(no numerical dissipation), smaller values damp the high frequencies.
Newmark's average acceleration is ``method="newmark"``.

Newton iterates on ``a'`` with the matrix ``M + gamma' (C + dh/dv) + beta' K_t``;
elements with a constant mass (ANCF) skip the mass assembly after the first
step. Elements with rotation coordinates (the DKT) are re-based after every
step, and their rotation rates are carried over exactly through the right
Jacobian of the exponential map.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..elements.base import DiscreteGradient, capable
from ..errors import DynamicsError, InputError
from ..solvers import factorize
from ..system import PlateSystem, _rebase, mass_velocity, momenta, rigid_velocity  # noqa: F401  (re-exported)
from .alpha_step import (
    _initial_acceleration,
    _Jacobian,
    _multipliers,
    _non_finite_report,
    _on_velocity_constraint,
    _project_velocity,
    _step,
)
from .checkpoint import _load_checkpoint, _save_checkpoint
from .ec_step import check_system, ec_step
from .em_step import em_step
from .energy_balance import EnergyMonitor

#: the time integration schemes (``DynamicSettings.scheme``)
SCHEMES = ("generalized-alpha", "energy-momentum", "energy-conserving")
#: the midpoint schemes: no velocity projection, the supports' work over the step
MIDPOINT = ("energy-momentum", "energy-conserving")


@dataclass(frozen=True)
class DynamicSettings:
    """Settings of the time integration.

    Parameters
    ----------
    dt : float
        Time step [s].
    t_end : float
        End time [s].
    rho_inf : float
        Spectral radius at infinite frequency, 0 <= rho_inf <= 1.
    method : str
        ``"generalized-alpha"`` or ``"newmark"`` (average acceleration).
    tol : float
        Newton tolerance on the residual, relative to the inertia/load scale.
    max_iter : int
        Newton iterations per step before the step is cut.
    max_cuts : int
        Halvings of a failing step.
    rayleigh : (float, float)
        Damping ``C = alpha M0 + beta K0`` (reference mass and stiffness).
    save_every : int
        Keep every k-th state in the result.
    solver : str
        Factorization backend.
    energy_tol : float
        The run stops (``DynamicsError``) when the energy balance ``E - E0 - W`` (W: the work
        of the loads, the supports' reactions and the damping) has grown beyond this fraction
        of the run's energy scale: energy created by the integration, a blow-up. Numerical
        dissipation (rho_inf < 1) lowers E and is not bounded.
    energy_step_tol : float
        A step that would create more than this fraction of the energy scale (and most of the
        step's energy flow) is rejected and cut: Newton has found a spurious root (for a thin,
        flexible plate typically a corner folded through its thickness) rather than the motion.
        The same test keeps the undamped trapezoidal rule (rho_inf = 1) stable: in a nonlinear
        elastic motion it is not unconditionally stable, and a step that gains energy is where it
        starts to diverge; cutting that step (the default 1 %) bounds the balance (bench/long_runs.py).
    predictor : str
        Newton's first guess of a step: ``"acceleration"`` (the previous acceleration, the
        default) or ``"velocity"`` (the acceleration that keeps the velocity: ``q' = q + dt v``).
        Without numerical dissipation (rho_inf = 1) the modes the step does not resolve (ANCF
        slopes of small inertia) can keep accelerations that alternate in sign from step to step;
        then the previous acceleration is the worst guess (examples/multibody/hub.toml after its
        spin-up: Newton needs many iterations and cuts). For a large, smooth motion of a very
        flexible plate the previous acceleration is the better guess (the undamped pendulum
        example with "velocity" stops: bench/long_runs.py).
    velocity_tol : float
        Systems with joints: when a step's velocity leaves the velocity constraint,
        ``|G v + Phi_t| > velocity_tol |v|``, it is projected back onto it (the M-closest velocity
        that satisfies it). Index-3 generalized-alpha satisfies the constraints on positions only;
        without numerical dissipation (rho_inf = 1) the velocity error grows exponentially (free_hub:
        x2.7 per 0.5 s, until Newton fails at t = 10 s); the projection removes it, and only takes
        energy out of the motion, ``dv^T M dv / 2``.
    newton : str
        ``"full"`` (the default): a fresh tangent and factorization every iteration. ``"modified"``:
        the factorized iteration matrix is kept across iterations and steps, and refreshed at the
        current iterate when an iteration reduces the residual by less than ``contraction`` or the
        step size changes, and every ``checkpoint_every`` steps of ``integrate`` (so that a run
        resumed from a checkpoint repeats the uninterrupted one); a step whose kept matrix fails is
        retried by full Newton. It spends
        residuals (cheap) instead of tangents and factorizations (dear): 1 tangent in about 10 steps
        on a falling cantilever (bench/dynamics_peer.py), to the same tolerance ``tol``. It stops
        just below ``tol`` where full Newton's last iteration lands far below it, and on coarse
        steps of a large motion it can take another root of the step's equations: a cantilever
        strip vibrating at 5 thicknesses, 16 steps per period, keeps its energy to 8.6e-4 (ANCF)
        and 1.8e-3 (DKT) against 4.0e-4 by full Newton (32 steps: the same 1.1e-4 for both).
    contraction : float
        Modified Newton: the largest residual ratio of two iterations that keeps the matrix.
    scheme : str
        ``"generalized-alpha"`` (the default; ``method``, ``rho_inf``, ``predictor`` and ``newton``
        apply to it) or ``"energy-momentum"``: the midpoint rule with the discrete gradient of the
        strain energy (``analysis.em_step``), which keeps the energy and the linear and angular
        momentum of a free motion to the Newton tolerance at any step size, and the joints' rows
        exactly. For elements of constant mass with a discrete gradient (ancf-tp); without
        numerical dissipation, so the modes a step does not resolve keep their energy (bounded).
        ``"energy-conserving"``: a midpoint rule for every element, the DKT's configuration-dependent
        mass included (``analysis.ec_step``): it keeps the energy and the linear momentum of a free
        motion to the Newton tolerance, the angular momentum to O(dt^2); with rigid bodies and
        joints too, whose reactions do no work over a step (a discrete gradient of the
        constraints).
    eliminate_joints : bool
        Generalized-alpha with a ``Multibody``: the joints between plate nodes and driven bodies
        (welds, and spherical joints to a body point) are eliminated, their plate coordinates
        prescribed from the body's motion instead of held by multipliers
        (``multibody.elimination``): the step's matrix is the plain one, without the saddle point
        and the velocity projection of those rows; the multipliers of the result are those of every
        row, recovered from the residual on the eliminated coordinates. False: every row by its
        multiplier.
    """

    dt: float
    t_end: float
    rho_inf: float = 1.0
    method: str = "generalized-alpha"
    tol: float = 1e-9
    max_iter: int = 30
    max_cuts: int = 6
    rayleigh: tuple = (0.0, 0.0)
    save_every: int = 1
    solver: str = "auto"
    energy_tol: float = 0.1
    energy_step_tol: float = 0.01
    velocity_tol: float = 1e-8
    predictor: str = "acceleration"
    newton: str = "full"
    contraction: float = 0.5
    scheme: str = "generalized-alpha"
    eliminate_joints: bool = True

    def __post_init__(self):
        for name in ("energy_tol", "energy_step_tol", "velocity_tol"):
            val = getattr(self, name)
            if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise InputError(f"{name} = {val!r} is not allowed; allowed: a number > 0 (a fraction of the "
                                 "energy scale)")
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise InputError(f"dt = {self.dt!r} is not allowed; allowed: a time step > 0")
        if not (self.t_end > 0 and np.isfinite(self.t_end)):
            raise InputError(f"t_end = {self.t_end!r} is not allowed; allowed: > 0")
        if not 0.0 <= self.rho_inf <= 1.0:
            raise InputError(f"rho_inf = {self.rho_inf!r} is not allowed; allowed: 0 <= rho_inf <= 1")
        if self.predictor not in ("acceleration", "velocity"):
            raise InputError(f"predictor = {self.predictor!r} is not allowed; allowed: acceleration, velocity")
        if self.newton not in ("modified", "full"):
            raise InputError(f"newton = {self.newton!r} is not allowed; allowed: modified, full")
        if not (isinstance(self.contraction, (int, float)) and 0.0 < self.contraction < 1.0):
            raise InputError(f"contraction = {self.contraction!r} is not allowed; allowed: 0 < contraction < 1")
        if self.scheme not in SCHEMES:
            raise InputError(f"scheme = {self.scheme!r} is not allowed; allowed: {', '.join(SCHEMES)}")
        if self.method not in ("generalized-alpha", "newmark"):
            raise InputError(f"method = {self.method!r} is not allowed; allowed: generalized-alpha, newmark")

    def coefficients(self):
        """``(alpha_m, alpha_f, gamma, beta)`` of the method and ``rho_inf``."""
        if self.method == "newmark":
            return 0.0, 0.0, 0.5, 0.25
        r = self.rho_inf
        am = (2 * r - 1) / (r + 1)
        af = r / (r + 1)
        gamma = 0.5 + af - am
        beta = 0.25 * (gamma + 0.5) ** 2
        return am, af, gamma, beta


@dataclass
class DynamicResult:
    """Time history: times, saved states and the per-step invariants."""

    t: list = field(default_factory=list)
    q: list = field(default_factory=list)
    v: list = field(default_factory=list)
    #: accelerations of the saved states (None where a checkpoint of an earlier version had none)
    a: list = field(default_factory=list)
    #: the joints' Lagrange multipliers of the saved states (None without joints, or where a
    #: checkpoint of an earlier version had none): the constraint force on the coordinates is
    #: ``-G(q)^T mu``
    mu: list = field(default_factory=list)
    #: the times of the saved states [s] (None where a checkpoint of an earlier version had none)
    saved_t: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    kinetic: list = field(default_factory=list)
    strain: list = field(default_factory=list)
    gravity: list = field(default_factory=list)
    momentum: list = field(default_factory=list)
    angular_momentum: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    work: list = field(default_factory=list)
    energy_scale: float = 0.0
    #: the system integrated (its forces give the supports' reactions of a saved state)
    system: object = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        span = f"t = 0..{self.t[-1]:.6g} s" if self.t else "empty"
        return f"DynamicResult({len(self.t) - 1 if self.t else 0} steps, {span}, {len(self.q)} saved states)"

    def plot(self, nodes=()):
        """Energies, momenta and the positions of ``nodes`` over time, a matplotlib ``Figure``
        (``post.plots.history_figure``)."""
        from ..post.plots import history_figure

        return history_figure(self, nodes)

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy per step [J]."""
        return np.array(self.kinetic) + np.array(self.strain) + np.array(self.gravity)

    @property
    def energy_balance(self) -> np.ndarray:
        """``(E - E0 - W) / energy_scale`` per step: the energy the integration created (> 0) or
        dissipated (< 0), W the work of loads, supports and damping since the start."""
        E = self.energy
        return (E - E[0] - np.array(self.work)) / max(self.energy_scale, 1e-300)


def integrate(
    model,
    settings: DynamicSettings,
    q0=None,
    v0=None,
    loads=(),
    gravity=None,
    load_factor: Callable[[float], float] | None = None,
    prescribed: Callable[[float], tuple] | None = None,
    progress: Callable[[float], None] | None = None,
    checkpoint=None,
    checkpoint_every: int = 50,
    resume: bool = False,
    checkpoint_tag: str | None = None,
) -> DynamicResult:
    """Integrate the equations of motion from ``(q0, v0)``.

    Parameters
    ----------
    model : Model or PlateSystem (e.g. a flexplate.multibody.Multibody)
        A Model is wrapped in a :class:`PlateSystem` with ``loads``,
        ``gravity``, ``load_factor`` and the Rayleigh damping of ``settings``.
    loads : sequence of load terms (flexplate.loads), scaled by ``load_factor(t)``.
    gravity : (3,) or None
        Gravity acceleration [m/s^2] (a load with its potential in the energy).
    prescribed : callable ``t -> (q, v, a)`` of full-length vectors or None
        Values of the fixed coordinates at time t (default: held at ``q0``).
    progress : callable ``t -> None`` called after each step.
    checkpoint, checkpoint_every, resume :
        With ``checkpoint`` (a file path), the full state (time, step, q, v, a,
        abar, the element's frames and the history so far) is written
        atomically every ``checkpoint_every`` steps and at the end;
        ``resume=True`` continues from that file when it exists, giving the
        same result as an uninterrupted run.
    checkpoint_tag : str, optional
        Stored in the checkpoint (e.g. a fingerprint of the model); ``resume`` refuses a
        checkpoint whose tag differs (another model's), with a clear error.
    """
    sysm = _plate_system(model, settings, loads, gravity, load_factor)
    system = sysm
    if settings.scheme == "energy-momentum" and not isinstance(sysm.model.layout, DiscreteGradient):
        name = sysm.model.element_type.name
        raise InputError(f"element {name!r} does not provide DiscreteGradient (the energy-momentum scheme); "
                         f"allowed: the elements that do: {capable(DiscreteGradient)}, or scheme = "
                         "'energy-conserving' (every element, the DKT's rotation-dependent mass included)")
    if settings.scheme == "energy-conserving":
        check_system(sysm)
    if settings.scheme == "generalized-alpha" and settings.eliminate_joints:
        sysm, prescribed = _eliminated(sysm, prescribed)
    red = sysm.reduction
    if q0 is None and sysm.reference_state() is not None:
        # from the reference: the element's reference state too (an earlier analysis of the
        # same model may have left its re-based DKT frames)
        sysm.set_state(sysm.reference_state())
    q = (sysm.q0 if q0 is None else np.asarray(q0, float)).copy()
    v = np.zeros_like(q) if v0 is None else np.asarray(v0, float).copy()
    prescribe = _prescriber(red, prescribed)
    t = 0.0
    a = np.zeros_like(q)
    prescribe(0.0, q, v, a)
    M = sysm.mass(q)
    v, a, r0, mu = _initial_state(sysm, red, settings, q, v, a, M)
    abar = a.copy()
    mu = _multipliers(sysm, q, 0.0, r0, mu)
    res = DynamicResult(system=system)
    mon = EnergyMonitor(sysm, settings, q, v, M, red.support_power(r0, v), res, settings.scheme in MIDPOINT)
    record = _Recorder(res, sysm, mon, settings.save_every)
    record(t, q, v, a, sysm.momenta(q, v, M), 0, mu)
    n_steps = int(round(settings.t_end / settings.dt))
    step = 0
    if checkpoint is not None and resume:
        loaded = _load_checkpoint(checkpoint, sysm, res, checkpoint_tag, len(q))
        if loaded is not None:
            t, step, q, v, a, abar, monitor = loaded
            mon.restore(monitor, q, v, sysm.mass(q))
    coef = settings.coefficients()
    jac = _Jacobian()
    while step < n_steps:
        t, q, v, a, abar, iters, mu, pL = _grid_step(sysm, red, prescribe, mon, settings, coef, jac, res,
                                                     t, q, v, a, abar, mu)
        step += 1
        record(t, q, v, a, pL, iters, mu)
        _check_energy(mon, settings, t, res)
        if checkpoint is not None and (step % checkpoint_every == 0 or step == n_steps):
            _save_checkpoint(checkpoint, t, step, q, v, a, abar, sysm, res, mon.state(), checkpoint_tag)
        if step % checkpoint_every == 0:
            jac.clear()  # a run resumed from a checkpoint starts without a kept matrix: so does every run
        if progress is not None:
            progress(t)
    return res


def _plate_system(model, settings: DynamicSettings, loads, gravity, load_factor) -> PlateSystem:
    """The system to integrate: ``model`` itself (a ``PlateSystem``, a ``Multibody``) or a Model
    wrapped with the loads, gravity and Rayleigh damping."""
    sysm = model if isinstance(model, PlateSystem) else PlateSystem(model, loads, gravity, load_factor,
                                                                     settings.rayleigh)
    if getattr(sysm, "spin", None) is not None:
        raise InputError("a system seen in a turning frame (Multibody(spin=...)) is for statics and modes; the "
                         "time integration runs in the inertial frame: prescribe the spin of a body instead")
    return sysm


def _eliminated(sysm, prescribed):
    """``(system, prescribed)`` to integrate: a ``Multibody``'s joints to driven bodies eliminated
    (``multibody.elimination.WeldElimination``, its ``prescribed`` places them too), or as given."""
    from ..multibody import Multibody
    from ..multibody.elimination import WeldElimination, eliminable_joints

    if not isinstance(sysm, Multibody):
        return sysm, prescribed
    joints = eliminable_joints(sysm)
    if not joints:
        return sysm, prescribed
    view = WeldElimination(sysm, joints, prescribed)
    return (view, view.prescribed) if view.n_eliminated else (sysm, prescribed)


def _prescriber(red, prescribed):
    """``prescribe(t, q, v, a)``: the fixed coordinates set to their prescribed motion at t (in
    place; nothing without ``prescribed``)."""

    def prescribe(t, qq, vv, aa):
        if prescribed is None:
            return
        qp, vp, ap = prescribed(t)
        red.impose(qq, qp)
        red.impose(vv, vp)
        red.impose(aa, ap)

    return prescribe


def _initial_state(sysm, red, settings: DynamicSettings, q, v, a, M):
    """The initial velocity (projected onto the joints' velocity constraint), the acceleration
    of the free coordinates in equilibrium with the forces at t = 0, the generalized force
    ``r0`` on the fixed ones and the joints' multipliers (None without joints)."""
    f, _, _ = sysm.forces(q, v, 0.0, False)
    con = sysm.constraints(q, 0.0)
    if not np.all(np.isfinite(f)):
        raise DynamicsError(f"initial state: {_non_finite_report(sysm, q, 0.0)}")
    if con is None:
        try:
            a = a + red.expand(factorize(red.matrix(M), settings.solver)(-red.vector(f + M @ a)))
        except RuntimeError:
            raise DynamicsError("the mass matrix of the free coordinates is singular: some coordinates carry "
                                "no inertia (fix them, or check the density and the rigid bodies)") from None
        if not np.all(np.isfinite(a)):
            raise DynamicsError("the mass matrix of the free coordinates is singular (non-finite accelerations)")
        return v, a, M @ a + f, None
    v = v + red.expand(_project_velocity(M, con, v, red) - red.vector(v))
    af0, lam0 = _initial_acceleration(M, f, con, v, a, red)
    a = a + red.expand(af0 - red.vector(a))
    return v, a, M @ a + f + con[1].T @ lam0, lam0


class _Recorder:
    """Appends a step's time, energies, work, momenta and iterations to the result, and every
    ``save_every``-th state (coordinates, velocities, accelerations, multipliers, frames)."""

    def __init__(self, res: DynamicResult, sysm, mon, save_every: int):
        self.res, self.sysm, self.mon, self.save_every = res, sysm, mon, save_every

    def __call__(self, t, qq, vv, aa, pL, iters, mu):
        """The state at ``t`` with its linear and angular momentum ``pL = (p, L)``."""
        res, energies = self.res, self.mon.E
        res.t.append(t)
        res.kinetic.append(energies[0])
        res.strain.append(energies[1])
        res.gravity.append(energies[2])
        res.work.append(self.mon.W)
        p, L = pL
        res.momentum.append(p)
        res.angular_momentum.append(L)
        res.iterations.append(iters)
        res.energy_scale = self.mon.scale
        if (len(res.t) - 1) % self.save_every == 0:
            res.q.append(qq.copy())
            res.v.append(vv.copy())
            res.a.append(aa.copy())
            res.mu.append(None if mu is None else np.array(mu, float))
            res.frames.append(self.sysm.state())
            res.saved_t.append(t)


def _grid_step(sysm, red, prescribe, mon, settings: DynamicSettings, coef, jac, res, t, q, v, a, abar, mu):
    """From t to the next grid time t + dt, cutting the step (and its sub-steps) in halves as
    needed, at most ``max_cuts`` times: ``(t, q, v, a, abar, iterations, mu, (p, L))`` at the grid time,
    the momenta of the last sub-step's converged state (before its re-base: the same motion)."""
    dt = settings.dt
    t_target, h = t + dt, dt
    h_min = dt / 2**settings.max_cuts
    iters = 0
    while t < t_target - 1e-12 * dt:
        h = min(h, t_target - t)
        if settings.scheme == "energy-momentum":
            # the joints' rows hold on the positions, and the scheme keeps their forces workless:
            # no velocity projection (it would take energy out)
            out = em_step(sysm, red, prescribe, q, v, a, t, h, settings, mu)
        elif settings.scheme == "energy-conserving":
            out = ec_step(sysm, red, prescribe, q, v, a, t, h, settings, mu)
        else:
            out = _generalized_alpha_step(sysm, red, prescribe, q, v, a, abar, t, h, coef, settings, jac)
        why = (sysm.last_failure or "Newton did not converge") if out is None else \
            (sysm.inadmissible(out[0]) or mon.try_accept(out, t + h, h))
        if why is not None:
            sysm.last_failure = None
            if h / 2 < h_min * (1 - 1e-9):
                raise DynamicsError(f"time step from t = {t:.6g} s failed after {settings.max_cuts} cuts of "
                                    f"dt = {dt:g} s: {why}", res)
            h /= 2
            continue
        qn, vn, an, abn, iters, Mn, *_, mu = out
        t += h
        pL = sysm.momenta(qn, vn, Mv=mass_velocity(Mn, vn))
        q, v, a, abar = sysm.rebase(qn, vn, an, abn)
        mon.accept()
    return t_target, q, v, a, abar, iters, mu, pL


def _generalized_alpha_step(sysm, red, prescribe, q, v, a, abar, t, h, coef, settings: DynamicSettings, jac):
    """One generalized-alpha step (retried by full Newton when a kept matrix failed), its
    velocity projected onto the joints' velocity constraint; None when it failed."""
    out = _step(sysm, red, prescribe, q, v, a, abar, t, h, coef, settings, jac)
    if out is None and jac.kept:
        # the kept matrix may have been too far from the tangent: once more by full Newton
        # (from the same first guess a fresh tangent each iteration keeps to the root that
        # full Newton finds; a modified iteration from there may wander to another one)
        jac.clear()
        out = _step(sysm, red, prescribe, q, v, a, abar, t, h, coef, settings, jac, full=True)
    if out is not None:
        out = _on_velocity_constraint(sysm, red, out, settings.velocity_tol)
    return out


def _check_energy(mon, settings: DynamicSettings, t, res) -> None:
    """Stop the run (``DynamicsError`` carrying what converged) when the energy balance leaves
    its bound: the integration created energy, it diverged."""
    bal = mon.balance()
    if bal > settings.energy_tol:
        raise DynamicsError(
            f"the energy balance left its bound at t = {t:.6g} s: E - E0 - W = {bal * mon.scale:.3g} J, "
            f"{bal:.3g} of the energy scale {mon.scale:.3g} J (energy_tol = {settings.energy_tol:g}); the "
            "integration created that energy: it diverged (a smaller dt, or rho_inf < 1)", res)
