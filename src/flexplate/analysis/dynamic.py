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

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..errors import FlexplateError, InputError
from ..loads import evaluate_loads
from ..model import Model
from ..solvers import factorize


class DynamicsError(FlexplateError):
    """A time step failed even after cutting it; names the time and what failed."""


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

    def __post_init__(self):
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise InputError(f"dt = {self.dt!r} is not allowed; allowed: a time step > 0")
        if not (self.t_end > 0 and np.isfinite(self.t_end)):
            raise InputError(f"t_end = {self.t_end!r} is not allowed; allowed: > 0")
        if not 0.0 <= self.rho_inf <= 1.0:
            raise InputError(f"rho_inf = {self.rho_inf!r} is not allowed; allowed: 0 <= rho_inf <= 1")
        if self.method not in ("generalized-alpha", "newmark"):
            raise InputError(f"method = {self.method!r} is not allowed; allowed: generalized-alpha, newmark")

    def coefficients(self):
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
    frames: list = field(default_factory=list)
    kinetic: list = field(default_factory=list)
    strain: list = field(default_factory=list)
    gravity: list = field(default_factory=list)
    momentum: list = field(default_factory=list)
    angular_momentum: list = field(default_factory=list)
    iterations: list = field(default_factory=list)

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy per step [J]."""
        return np.array(self.kinetic) + np.array(self.strain) + np.array(self.gravity)


def rigid_velocity(model: Model, q, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0), eps=1e-7):
    """Coordinate velocity of the rigid motion ``v = v_origin + omega x (x - origin)`` at ``q``."""
    from ..rotations import expmap

    el = model.kernel
    omega = np.asarray(omega, float)
    c = np.asarray(origin, float)
    Qp, Qm = expmap((omega * eps)[None])[0], expmap((-omega * eps)[None])[0]
    vt = np.asarray(v_origin, float) * eps
    qp = el.rigid_transform(q, Qp, c - Qp @ c + vt)
    qm = el.rigid_transform(q, Qm, c - Qm @ c - vt)
    return (qp - qm) / (2 * eps)


def momenta(model: Model, q, v, M=None):
    """Linear and angular momentum (about the origin) of the state, global axes."""
    el = model.kernel
    M = model.mass(q) if M is None else M
    Mv = M @ v
    p = np.array([rigid_velocity(model, q, np.zeros(3), e) @ Mv for e in np.eye(3)])
    L = np.array([rigid_velocity(model, q, e) @ Mv for e in np.eye(3)])
    return p, L


def integrate(
    model: Model,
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
) -> DynamicResult:
    """Integrate the model's equations of motion from ``(q0, v0)``.

    With ``checkpoint`` (a file path), the full state (time, step, q, v, a,
    abar, the element's frames and the history so far) is written atomically
    every ``checkpoint_every`` steps and at the end; ``resume=True`` continues
    from that file when it exists, giving the same result as an
    uninterrupted run.

    Parameters
    ----------
    loads : sequence of load terms (flexplate.loads), scaled by ``load_factor(t)``.
    gravity : (3,) or None
        Gravity acceleration [m/s^2] (a load with its potential in the energy).
    prescribed : callable ``t -> (q, v, a)`` of full-length vectors or None
        Values of the fixed coordinates at time t (default: held at ``q0``).
    progress : callable ``t -> None`` called after each step.
    """
    from ..loads import Gravity

    el = model.kernel
    free = model.free
    fixed = model.fixed_mask
    q = (model.q0 if q0 is None else np.asarray(q0, float)).copy()
    v = np.zeros_like(q) if v0 is None else np.asarray(v0, float).copy()
    lam_t = load_factor or (lambda t: 1.0)
    terms = list(loads) + ([Gravity(tuple(gravity))] if gravity is not None else [])
    am, af, gamma, beta = settings.coefficients()
    alpha_r, beta_r = settings.rayleigh
    C0 = None
    if alpha_r or beta_r:
        C0 = (alpha_r * model.mass() + beta_r * model.stiffness()).tocsr()
    rot = getattr(el, "rotation_dofs", None)
    constant_mass = el.constant_mass
    M_const = model.mass(q) if constant_mass else None

    def mass(qq):
        return M_const if constant_mass else model.mass(qq)

    def forces(qq, vv, t, want_tangent):
        fe, Ke = evaluate_loads(model, terms, qq) if terms else (np.zeros_like(qq), None)
        lt = lam_t(t)
        if want_tangent:
            fi_e, Ki_e = el.force_and_tangent(qq)
            K = model.assembler.matrix(Ki_e)
            if Ke is not None:
                K = K - lt * Ke
        else:
            fi_e, K = el.internal_force(qq), None
        f = model.assembler.vector(fi_e) - lt * fe
        hv = model.assembler.vector(el.convective_force(qq, vv))
        Ct = el.convective_tangent(qq, vv) if want_tangent else None
        Ct = None if Ct is None else model.assembler.matrix(Ct)
        if C0 is not None:
            f = f + C0 @ vv
            Ct = C0 if Ct is None else Ct + C0
        return f + hv, K, Ct

    def prescribe(t, qq, vv, aa):
        if prescribed is None:
            return
        qp, vp, ap = prescribed(t)
        qq[fixed], vv[fixed], aa[fixed] = qp[fixed], vp[fixed], ap[fixed]

    t = 0.0
    a = np.zeros_like(q)
    prescribe(0.0, q, v, a)
    M = mass(q)
    f, _, _ = forces(q, v, 0.0, False)
    Mff = model.reduce(M)
    a[free] = factorize(Mff, settings.solver)(-(f + M @ a)[free])
    abar = a.copy()
    res = DynamicResult()

    def record(qq, vv, MM, iters):
        res.t.append(t)
        Wi = float(el.strain_energy(qq).sum())
        res.kinetic.append(0.5 * float(vv @ (MM @ vv)))
        res.strain.append(Wi)
        res.gravity.append(el.gravity_potential(qq, gravity) if gravity is not None else 0.0)
        p, L = momenta(model, qq, vv, MM)
        res.momentum.append(p)
        res.angular_momentum.append(L)
        res.iterations.append(iters)
        if (len(res.t) - 1) % settings.save_every == 0:
            res.q.append(qq.copy())
            res.v.append(vv.copy())
            res.frames.append(el.state())

    record(q, v, M, 0)
    dt = settings.dt
    n_steps = int(round(settings.t_end / dt))
    step = 0
    if checkpoint is not None and resume:
        loaded = _load_checkpoint(checkpoint, el, res)
        if loaded is not None:
            t, step, q, v, a, abar = loaded
    while step < n_steps:
        h = dt
        stepper = _step
        for _cut in range(settings.max_cuts + 1):
            out = stepper(model, forces, mass, prescribe, q, v, a, abar, t, h, (am, af, gamma, beta), settings)
            if out is not None:
                break
            h /= 2
        else:
            raise DynamicsError(
                f"time step from t = {t:.6g} s failed after {settings.max_cuts} cuts of dt = {dt:g} s "
                "(Newton did not converge or produced NaN)"
            )
        qn, vn, an, abn, iters = out
        # sub-steps after a cut: continue with the small step up to the grid time
        t_target = t + dt
        while True:
            t += h
            q, v, a, abar = qn, vn, an, abn
            if rot is not None:
                q, v, a, abar = _rebase(el, q, v, a, abar, rot)
            if t >= t_target - 1e-12 * dt:
                break
            out = stepper(model, forces, mass, prescribe, q, v, a, abar, t, h, (am, af, gamma, beta), settings)
            if out is None:
                raise DynamicsError(f"time step at t = {t:.6g} s failed with the cut step {h:g} s")
            qn, vn, an, abn, iters = out
        t = t_target
        step += 1
        record(q, v, mass(q), iters)
        if checkpoint is not None and (step % checkpoint_every == 0 or step == n_steps):
            _save_checkpoint(checkpoint, t, step, q, v, a, abar, el, res)
        if progress is not None:
            progress(t)
    return res


_HISTORY = ("t", "kinetic", "strain", "gravity", "momentum", "angular_momentum", "iterations")


def _save_checkpoint(path, t, step, q, v, a, abar, el, res):
    import io as _io

    from ..io import write_text

    buf = _io.BytesIO()
    state = el.state()
    arrays = {f"h_{k}": np.asarray(getattr(res, k), dtype=float) for k in _HISTORY}
    arrays.update({f"s_{k}": np.asarray(getattr(res, k)) for k in ("q", "v")})
    if state is not None:
        arrays["frames"] = state
        arrays["s_frames"] = np.asarray([f for f in res.frames])
    np.savez(buf, t=t, step=step, q=q, v=v, a=a, abar=abar, **arrays)
    write_text(path, buf.getvalue())


def _load_checkpoint(path, el, res):
    import os

    if not os.path.exists(path):
        return None
    try:
        d = np.load(path)
        for k in _HISTORY:
            vals = d[f"h_{k}"]
            setattr(res, k, [x if np.ndim(x) else float(x) for x in vals] if k != "iterations"
                    else [int(x) for x in vals])
        res.q = list(d["s_q"])
        res.v = list(d["s_v"])
        if "frames" in d:
            el.set_state(d["frames"])
            res.frames = list(d["s_frames"])
        else:
            res.frames = [None] * len(res.q)
        return float(d["t"]), int(d["step"]), d["q"].copy(), d["v"].copy(), d["a"].copy(), d["abar"].copy()
    except (OSError, KeyError, ValueError) as exc:
        raise DynamicsError(f"checkpoint {path} cannot be read ({exc}); delete it to start over") from None


def _stagnated(hist) -> bool:
    """The residual stopped falling far below the force scale: its round-off
    floor (positions are stored, so stiff membranes limit the absolute force
    precision; see analysis.nonlinear)."""
    if len(hist) < 4 or hist[-1] > 1e-4:
        return False
    return max(hist[-3:]) <= 2.0 * min(hist[-3:])


def _step(model, forces, mass, prescribe, q, v, a, abar, t, h, coef, s: DynamicSettings):
    am, af, gamma, beta = coef
    free = model.free
    t1 = t + h
    bp = h * h * beta * (1 - af) / (1 - am)
    gp = h * gamma * (1 - af) / (1 - am)
    a1 = a.copy()
    q1 = np.empty_like(q)
    v1 = np.empty_like(v)

    def update(a1):
        ab1 = ((1 - af) * a1 + af * a - am * abar) / (1 - am)
        q1[:] = q + h * v + h * h * (0.5 - beta) * abar + h * h * beta * ab1
        v1[:] = v + h * (1 - gamma) * abar + h * gamma * ab1
        return ab1

    prescribe(t1, q1, v1, a1)
    ab1 = update(a1)
    prescribe(t1, q1, v1, a1)
    scale = None
    hist = []
    for it in range(1, s.max_iter + 1):
        M = mass(q1)
        f, K, Ct = forces(q1, v1, t1, True)
        r = (M @ a1 + f)[free]
        if scale is None:
            scale = max(np.linalg.norm((M @ a1)[free]), np.linalg.norm(f[free]), 1e-300)
        nr = np.linalg.norm(r)
        if not np.isfinite(nr):
            return None
        hist.append(nr / scale)
        if nr <= s.tol * scale or _stagnated(hist):
            return q1.copy(), v1.copy(), a1.copy(), ab1.copy(), it
        S = M + bp * K
        if Ct is not None:
            S = S + gp * Ct
        S = S[free][:, free]
        try:
            da = -factorize(S, s.solver)(r)
        except RuntimeError:
            return None
        if not np.all(np.isfinite(da)):
            return None
        a1[free] += da
        ab1 = update(a1)
        prescribe(t1, q1, v1, a1)
    return None


def _rebase(el, q, v, a, abar, rot):
    """Absorb the rotations into the frames; carry rates over with ``J_r(psi)``."""
    from ..rotations import moment_to_generalized

    nd = el.n_dofs_per_node
    Q = q.reshape(-1, nd)
    psi = Q[:, list(rot)].copy()
    out = []
    for vec in (v, a, abar):
        V = vec.reshape(-1, nd).copy()
        w = V[:, list(rot)]
        out.append((V, w))
    vv = out[0][1]
    # body angular velocity omega_b = J_r(psi) psi_dot; its rate adds dJ_r/dt psi_dot
    g_v, dg_v = moment_to_generalized(psi, vv, follower=False)
    corr = np.einsum("nki,ni->nk", dg_v, vv)
    new = []
    for k, (V, w) in enumerate(out):
        g, _ = moment_to_generalized(psi, w, follower=False)
        V[:, list(rot)] = g + (corr if k > 0 else 0.0)
        new.append(V.ravel())
    q = el.rebase(q)
    return q, new[0], new[1], new[2]
