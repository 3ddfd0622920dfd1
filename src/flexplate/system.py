"""The system an analysis runs: a plate model with its loads, gravity and damping.

``PlateSystem`` is the interface every time integration and constrained analysis uses (``mass``,
``forces``, ``constraints``, ``reduction``, the energies and momenta, ``rebase``, ``state``);
``flexplate.multibody.Multibody`` extends it with rigid bodies and joints. Neither imports
``flexplate.analysis``. ``Problem`` is what the Newton solvers of ``flexplate.analysis.newton``
drive: the plate's statics and the constrained statics each provide one.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from .elements.base import Directors, MotionTerms, NodeRotations, RigidKinematics, require
from .loads import evaluate_loads
from .model import Model


@runtime_checkable
class Problem(Protocol):
    """An equilibrium problem ``r(x, lam) = 0`` on its unknowns ``x`` (a plate's coordinates; a
    constrained system's coordinates and multipliers), as the load control and arc length of
    ``flexplate.analysis.newton`` use it. ``saddle_point``: the unknowns include multipliers, so
    ``du . r`` is no energy slope (the line search backtracks on ``|r|`` instead)."""

    saddle_point: bool

    def residual_and_tangent(self, x, lam: float, tangent: bool = True) -> tuple[np.ndarray, Any, Any]:
        """``(r, A, f_ext)`` at ``x`` and load factor ``lam`` on the free unknowns: the residual,
        its tangent (None without ``tangent``) and the load at unit factor (None where unused)."""
        ...

    def update(self, x, dx) -> np.ndarray:
        """``x`` moved by the correction ``dx`` of the free unknowns."""
        ...

    def solve(self, A, r, solver: str) -> np.ndarray:
        """``A^-1 r`` through ``flexplate.solvers``."""
        ...

    def factorize(self, A, solver: str) -> Any:
        """``solve(r) -> A^-1 r`` of one factorization through ``flexplate.solvers`` (kept by
        modified Newton across iterations and increments)."""
        ...

    def rebase(self, x) -> np.ndarray:
        """``x`` after a converged increment, with the element's frames re-based to it."""
        ...

    def inadmissible(self, x) -> str | None:
        """Why the converged ``x`` lies on a spurious branch of the element (Newton then cuts the
        increment), or None (``system.inadmissible``)."""
        ...

    def state(self) -> Any:
        """The element state that goes with ``x`` (the DKT's frames), or None."""
        ...


def inadmissible(model: Model, q) -> str | None:
    """Why a converged state ``q`` is not on the plate's path but on a spurious branch of the
    element (a DKT director tilted past ``max_director_tilt`` from its cell: ``Directors``), or
    None. Newton cuts such an increment, and a time step is cut, rather than take it."""
    if not isinstance(model.element_type, Directors):
        return None
    tilt = model.max_cells(q, lambda el, qc: el.director_tilt(qc))
    if tilt <= model.element_type.max_director_tilt:
        return None
    return (f"a nodal director {np.degrees(tilt):.3g} degrees off its cell's facet (allowed: up to "
            f"{np.degrees(model.element_type.max_director_tilt):.3g}, where the bending strain stops resisting): a "
            "spurious branch of the element")


def scaled_to_speed(phi, u, A):
    """``phi`` (a mode shape) scaled so that the fastest row of its translations ``u`` (n, 3) moves
    at speed A [m/s], the largest translation component positive; and that row. ``(None, None)``
    if nothing moves. A mode's initial velocity of a given amplitude (model files'
    ``initial_velocity = {mode = k, amplitude = A}``)."""
    speed = np.linalg.norm(u, axis=1)
    at = int(np.argmax(speed))
    if not speed[at] > 0:
        return None, None
    c = u.flat[int(np.argmax(np.abs(u)))]
    return phi * (A / speed[at]) * (1.0 if c > 0 else -1.0), at


def rigid_velocity(model: Model, q, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)):
    """Coordinate velocity of the rigid motion ``v = v_origin + omega x (x - origin)`` at ``q``."""
    return require(model.kernel, RigidKinematics, "rigid velocities").rigid_rates(q, omega, v_origin, origin)


def momenta(model: Model, q, v, M=None, Mv=None):
    """Linear and angular momentum (about the origin) of the state, global axes; from the product
    ``Mv = M(q) v`` when given (else of the mass ``M``, or the model's at ``q``)."""
    if Mv is None:
        Mv = (model.mass(q) if M is None else M) @ v
    rates = require(model.kernel, RigidKinematics, "rigid velocities").rigid_rates  # (the protocol test once)
    p = np.array([rates(q, np.zeros(3), e) @ Mv for e in np.eye(3)])
    L = np.array([rates(q, e) @ Mv for e in np.eye(3)])
    return p, L


class Motion:
    """The terms of the equations of motion at one iterate ``(q, v, a)`` (``PlateSystem.motion_terms``):
    the residual ``r = M(q) a + f`` of the forces ``f`` (internal, convective, damping, minus the
    loads) and, where asked, ``f`` and ``Ma = M(q) a`` apart, the mass ``M``, the tangent ``K`` and
    the velocity tangent ``Ct`` (else None); ``Mv = M(q) v``, given or computed on first use
    (``mass_times``, at the element state of the evaluation)."""

    def __init__(self, r, f=None, Ma=None, Mv=None, M=None, K=None, Ct=None, mass_times=None):
        self.r, self.f, self.Ma, self.M, self.K, self.Ct = r, f, Ma, M, K, Ct
        self._Mv, self._mass_times = Mv, mass_times

    @property
    def Mv(self):
        """``M(q) v`` [kg m/s per coordinate]: the momenta and the kinetic energy of the iterate."""
        if self._Mv is None:
            assert self._mass_times is not None
            self._Mv, self._mass_times = self._mass_times(), None
        return self._Mv

    @classmethod
    def of(cls, M, f, a, v, K=None, Ct=None) -> Motion:
        """The terms of an assembled mass ``M`` (``a`` None: no residual)."""
        Ma = None if a is None else M @ a
        return cls(None if Ma is None else Ma + f, f, Ma, M @ v, M, K, Ct)


def mass_velocity(m, v):
    """``M v`` of a step's mass terms ``m``: a :class:`Motion`'s ``Mv`` (at its own velocity), or a
    mass matrix times ``v`` (the midpoint schemes' steps carry the matrix)."""
    return m.Mv if isinstance(m, Motion) else m @ v


class PlateSystem:
    """The equations of motion of a model: what the integrator needs.

    ``Multibody`` (flexplate.multibody) extends it with rigid bodies and
    joints; the integrator only uses this interface.
    """

    def __init__(self, model: Model, loads=(), gravity=None, load_factor=None, rayleigh=(0.0, 0.0)):
        from .loads import Gravity

        self.model = model
        self.el = model.kernel
        self.gravity = None if gravity is None else tuple(gravity)
        self.terms = list(loads) + ([Gravity(self.gravity)] if self.gravity is not None else [])
        #: why the last step's Newton failed, when it knows better than "did not converge"
        self.last_failure: str | None = None
        self.loads = list(loads)
        self.lam_t = load_factor or (lambda t: 1.0)
        alpha_r, beta_r = rayleigh
        self.C0 = None
        if alpha_r or beta_r:
            self.C0 = (alpha_r * model.mass() + beta_r * model.stiffness()).tocsr()
        self._M = model.mass() if self.el.constant_mass else None
        # gravity on a constant mass is a constant generalized force: evaluated once
        steady = [t for t in self.terms if isinstance(t, Gravity) and self.el.constant_mass]
        self._f_steady = evaluate_loads(model, steady, model.q0)[0] if steady else None
        self._moving_terms = [t for t in self.terms if not any(t is u for u in steady)]
        self._f_gravity = (evaluate_loads(model, [Gravity(self.gravity)], model.q0)[0]
                           if self.gravity is not None and self.el.constant_mass else None)
        # a configuration-dependent mass evaluated in one pass per iteration (Model.motion_terms):
        # gravity in the pass, the other loads as terms
        self._one_pass = not self.el.constant_mass and isinstance(self.el, MotionTerms)
        self._pass_loads = [t for t in self._moving_terms if not isinstance(t, Gravity)]
        #: (q, element state, strain energy, gravity potential) of the last one-pass evaluation
        self._energies_at: tuple | None = None

    # layout
    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.model.kernel.n_dofs

    @property
    def fixed(self) -> np.ndarray:
        """Fixed coordinates, as components in the plate's axes (``reduction``)."""
        return self.model.fixed_mask

    @property
    def reduction(self):
        """The free coordinates (``flexplate.reduction.Reduction``): every reduction and
        expansion of the integrator goes through it."""
        return self.model.reduction

    @property
    def q0(self) -> np.ndarray:
        """The reference coordinates."""
        return self.model.q0

    # dynamics
    def mass(self, q):
        return self._M if self._M is not None else self.model.mass(q)

    def forces(self, q, v, t, want_tangent, load_factor=None):
        """``(f_int + convective + damping - lam f_ext, tangent, velocity tangent)`` at time t;
        ``load_factor`` overrides the factor ``lam = load_factor(t)`` of the loads (statics)."""
        model = self.model
        fe, Ke = evaluate_loads(model, self._moving_terms, q) if self._moving_terms else (np.zeros_like(q), None)
        if self._f_steady is not None:
            fe = fe + self._f_steady
        lt = self.lam_t(t) if load_factor is None else float(load_factor)
        f, K, Ct = model.motion_forces(q, v, want_tangent)
        f = f - lt * fe
        if K is not None and Ke is not None:
            K = K - lt * Ke
        if self.C0 is not None:
            f = f + self.C0 @ v
            Ct = self.C0 if Ct is None else Ct + self.C0
        return f, K, Ct

    def motion_terms(self, q, v, a, t, want_tangent, split=True) -> Motion:
        """The terms of the equations of motion at ``(q, v, a)`` and time ``t``: the residual
        ``M(q) a + f`` of ``forces(q, v, t, want_tangent)``, with ``split`` its two parts apart, and
        ``M(q) v``; the mass matrix only with ``want_tangent``. An element of configuration-dependent
        mass with ``MotionTerms`` evaluates its cells once (``Model.motion_terms``: no mass assembled
        for the products; without ``split`` the inertia terms of a cell in one product, and ``M v``
        on first use), and the strain energy and the gravity potential of ``q`` are kept for
        :meth:`strain_energy` and :meth:`gravity_potential`."""
        if not self._one_pass:
            return self._assembled_motion_terms(q, v, a, t, want_tangent)
        model = self.model
        lt = self.lam_t(t)
        out = model.motion_terms(q, v, a, self.gravity, lt, want_tangent, split)
        r, f, K, Ct = out["r"], out["f"], out["K"], out["Ct"]
        extra = 0.0
        if self._pass_loads:
            fe, Ke = evaluate_loads(model, self._pass_loads, q)
            extra = -lt * fe
            if K is not None and Ke is not None:
                K = K - lt * Ke
        if self.C0 is not None:
            extra = extra + self.C0 @ v
            Ct = self.C0 if Ct is None else Ct + self.C0
        if split:
            f = f + extra
            r = out["Ma"] + f
        else:
            r = r + extra
        qc, vc, state = np.array(q, dtype=float), np.array(v, dtype=float), self.el.state()
        self._energies_at = (qc, state, out["strain"], out["gravity_potential"])
        return Motion(r, f, out["Ma"], out["Mv"], out["M"], K, Ct, lambda: self._mass_times(qc, vc, state))

    def _mass_times(self, q, v, state):
        """``M(q) v`` at the element state ``state`` (restored afterwards)."""
        now = self.el.state()
        if state is None or np.array_equal(now, state):
            return self.model.mass_times(q, v)
        self.el.set_state(state)
        try:
            return self.model.mass_times(q, v)
        finally:
            self.el.set_state(now)

    def _assembled_motion_terms(self, q, v, a, t, want_tangent, split=True) -> Motion:
        """:meth:`motion_terms` from the assembled mass and :meth:`forces` (always split)."""
        M = self.mass(q)
        f, K, Ct = self.forces(q, v, t, want_tangent)
        return Motion.of(M, f, a, v, K, Ct)

    def _kept_energy(self, q, k: int):
        """The strain energy (k = 2) or the gravity potential (k = 3) of ``q`` from the last one-pass
        evaluation, when it was at ``q`` and the element's current state; else None."""
        at = self._energies_at
        if at is None or not np.array_equal(at[0], q):
            return None
        state = self.el.state()
        same = (at[1] is None and state is None) or (at[1] is not None and state is not None
                                                    and np.array_equal(at[1], state))
        return at[k] if same else None

    def mean_forces(self, q0, q1, v0, v1, t, want_tangent):
        """The forces of one step of the energy-momentum scheme from ``q0`` to ``q1``: ``(f, S)``,
        ``f`` the discrete gradient of the strain energy plus the damping at the mean velocity
        minus the loads at the mean state and the mid time ``t``; with ``want_tangent`` its
        derivative ``S`` in ``q1`` (the discrete gradient's, without its correction's, and
        ``-lam K_ext(q_mid) / 2``), else None. The damping's ``C0 / h`` is the caller's."""
        model = self.model
        qm = 0.5 * (q0 + q1)
        fe, Ke = evaluate_loads(model, self._moving_terms, qm) if self._moving_terms else (np.zeros_like(qm), None)
        if self._f_steady is not None:
            fe = fe + self._f_steady
        lt = self.lam_t(t)
        f, S = model.discrete_gradient(q0, q1, want_tangent)
        f = f - lt * fe
        if self.C0 is not None:
            f = f + self.C0 @ (0.5 * (v0 + v1))
        if S is not None and Ke is not None:
            S = S - 0.5 * lt * Ke
        return f, S

    def constraints(self, q, t):
        """Holonomic constraints ``Phi(q, t) = 0`` solved with multipliers:
        ``(Phi, G = dPhi/dq, Hessian(lam) -> sparse, Phi_t, Phi_tt)``, or None."""
        return None

    def load_power(self, q, v, t) -> float:
        """Power of the loads (gravity excluded: its potential is in the energy) minus the
        damping's dissipation at the state ``(q, v)`` [W]."""
        P = 0.0
        if self.loads:
            fe, _ = evaluate_loads(self.model, self.loads, q)
            P += self.lam_t(t) * float(fe @ v)
        if self.C0 is not None:
            P -= float(v @ (self.C0 @ v))
        return P

    # invariants
    def strain_energy(self, q) -> float:
        """The strain energy at ``q`` [J]."""
        if (kept := self._kept_energy(q, 2)) is not None:
            return kept
        return self.model.sum_cells(q, lambda el, qc: el.strain_energy(qc))

    def gravity_potential(self, q) -> float:
        g = self.gravity
        if g is None:
            return 0.0
        if self._f_gravity is not None:  # a constant mass: V = -f_g . q (Element.gravity_potential)
            return -float(self._f_gravity @ q)
        if (kept := self._kept_energy(q, 3)) is not None:
            return kept
        return self.model.sum_cells(q, lambda el, qc: el.gravity_potential(qc, g))

    def momenta(self, q, v, M=None, Mv=None):
        """Linear and angular momentum (about the origin) of the state, global axes (from the product
        ``Mv = M(q) v`` when given)."""
        return momenta(self.model, q, v, M, Mv)

    def translations(self, q) -> np.ndarray:
        """(n, 3): the coordinates' rates in the rigid translations along x, y and z at ``q``."""
        return np.array([rigid_velocity(self.model, q, np.zeros(3), e) for e in np.eye(3)]).T

    def damping_matrix(self):
        """The Rayleigh damping matrix ``C0`` on the system's coordinates, or None."""
        return self.C0

    def body_weights(self, lt: float) -> np.ndarray:
        """The generalized force of the rigid bodies' weight at load factor ``lt`` (their
        coordinates follow the plate's): a plate alone has none."""
        return np.zeros(0)

    # rotations
    def rebase(self, q, v, a, abar):
        """The state re-based to the element's current frames (rotation coordinates zeroed, their rates carried over); unchanged for elements without rotations."""
        if not isinstance(self.el, NodeRotations):
            return q, v, a, abar
        return _rebase(self.el, q, v, a, abar, self.el.rotation_dofs)

    def inadmissible(self, q) -> str | None:
        """Why the state ``q`` (the plate's coordinates first) lies on a spurious branch of the
        element (:func:`inadmissible`), or None: the integrator cuts such a step."""
        return inadmissible(self.model, np.asarray(q)[:self.el.n_dofs])

    def state(self):
        return self.el.state()

    def reference_state(self):
        return self.el.reference_state()

    def set_state(self, state):
        self.el.set_state(state)


def _rebase(el, q, v, a, abar, rot):
    """Absorb the rotations into the frames; carry rates over with ``J_r(psi)``."""
    from .rotations import moment_maps

    nd = el.n_dofs_per_node
    Q = q.reshape(-1, nd)
    psi = Q[:, list(rot)].copy()
    out = []
    for vec in (v, a, abar):
        V = vec.reshape(-1, nd).copy()
        w = V[:, list(rot)]
        out.append((V, w))
    vv = out[0][1]
    # body angular velocity omega_b = J_r(psi) psi_dot (rotations.moment_to_generalized's map, once
    # for the three rates); its rate adds dJ_r/dt psi_dot
    y, dy = moment_maps(psi, follower=False)
    corr = np.einsum("nki,ni->nk", np.einsum("nmki,nm->nki", dy, vv), vv)
    new = []
    for k, (V, w) in enumerate(out):
        g = np.einsum("nmk,nm->nk", y, w)
        V[:, list(rot)] = g + (corr if k > 0 else 0.0)
        new.append(V.ravel())
    q, frames = el.rebase(q)
    el.set_state(frames)
    return q, new[0], new[1], new[2]
