"""Loads: dead and follower, each a global vector and its q-derivative.

Every load term implements ``evaluate(model, q) -> (f, K)`` with ``f`` the
global generalized load (n_dofs,) and ``K = df/dq`` (sparse, or None when
the load does not depend on the configuration). Analyses scale the sum of
the terms by a load factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .elements.base import Loadable, NodeRotations, PressureLoads, require
from .errors import InputError


def _node_array(model, nodes):
    if isinstance(nodes, str):
        return model.mesh.node_set(nodes)
    nodes = np.atleast_1d(np.asarray(nodes, dtype=np.int64))
    if nodes.size and (nodes.min() < 0 or nodes.max() >= model.mesh.n_nodes):
        raise InputError(f"node index out of range 0..{model.mesh.n_nodes - 1}: {nodes.tolist()}")
    return nodes


@dataclass(frozen=True)
class DeadVector:
    """A fixed global load vector (n_dofs,)."""

    f: np.ndarray

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        return np.asarray(self.f, dtype=float), None


@dataclass(frozen=True)
class NodalForce:
    """Dead forces on nodes (global axes) [N]."""

    nodes: object
    force: tuple

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        el = model.kernel
        f = np.zeros((model.mesh.n_nodes, el.n_dofs_per_node))
        f[np.ix_(_node_array(model, self.nodes), list(el.position_dofs))] += np.asarray(self.force, float)
        return f.ravel(), None


@dataclass(frozen=True)
class EdgeLoad:
    """A uniform line load along a named edge (element-consistent, dead).

    ``force`` per length in plate axes [N/m]; ``moment`` per length about the
    plate axes [N m/m] in the small-rotation sense of ``Element.edge_load``.
    """

    edge: str
    force: tuple = (0.0, 0.0, 0.0)
    moment: tuple = (0.0, 0.0, 0.0)

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        el = require(model.kernel, Loadable, "edge loads")
        return el.edge_load(model.mesh.node_set(self.edge), self.force, self.moment), None


@dataclass(frozen=True)
class NodalMoment:
    """Moments on rotation-carrying nodes (DKT) [N m].

    ``follower=False``: fixed in space (global axes); ``True``: fixed in the
    node's rotating triad (components in its base frame).
    """

    nodes: object
    moment: tuple
    follower: bool = False

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        from .rotations import moment_to_generalized

        el = model.kernel
        if not isinstance(el, NodeRotations):
            raise InputError(f"element {el.name!r} has no rotation coordinates; apply moments as edge loads")
        nodes = _node_array(model, self.nodes)
        nd = el.n_dofs_per_node
        Q = np.asarray(q, dtype=float).reshape(-1, nd)
        rot = el.rotation_dofs
        psi = Q[nodes][:, list(rot)]
        m = np.broadcast_to(np.asarray(self.moment, float), (len(nodes), 3))
        if not self.follower:
            m = np.einsum("nji,nj->ni", el.frames[nodes], m)  # base-frame components
        g, dg = moment_to_generalized(psi, m, self.follower)
        f = np.zeros((model.mesh.n_nodes, nd))
        f[np.ix_(nodes, list(rot))] = g
        idx = nodes[:, None] * nd + np.asarray(rot)[None, :]
        rows = np.repeat(idx, 3, axis=1).ravel()
        cols = np.tile(idx, (1, 3)).ravel()
        K = sp.csr_matrix((dg.ravel(), (rows, cols)), shape=(el.n_dofs, el.n_dofs))
        return f.ravel(), K


@dataclass(frozen=True)
class Gravity:
    """Gravity acceleration g (global axes) [m/s^2] on the consistent mass."""

    g: tuple = (0.0, 0.0, -9.81)

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        return model.assemble_cells(q, lambda el, qc: el.gravity_force(qc, self.g))


@dataclass(frozen=True)
class Centrifugal:
    """Centrifugal load of a steady spin Omega [rad/s] about ``axis`` through the point
    ``centre`` [m], seen in the co-rotating frame: ``f = Omega^2 dV/dq`` with
    ``V = 1/2 int rho (x - c)^T P (x - c) dV``, ``P = I - a a^T``, on the element's own
    inertia field (``Element.field_quadratic``; the part linear in x is the generalized
    force of the uniform acceleration ``P c``, ``Element.gravity_force``); its derivative
    is the spin softening."""

    Omega: float
    axis: tuple = (0.0, 0.0, 1.0)
    centre: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        a, c = np.asarray(self.axis, float), np.asarray(self.centre, float)
        ok = (isinstance(self.Omega, (int, float, np.floating, np.integer)) and np.isfinite(self.Omega)
              and abs(self.Omega) <= 1e150 and a.shape == (3,) and np.all(np.isfinite(a)) and np.linalg.norm(a) > 0
              and c.shape == (3,) and np.all(np.isfinite(c)))
        if not ok:
            raise InputError(f"centrifugal load Omega = {self.Omega!r}, axis = {self.axis!r}, centre = "
                             f"{self.centre!r} is not allowed; allowed: a finite spin rate (|Omega| <= 1e150 "
                             "rad/s), a non-zero axis and a point on it (3 numbers each)")

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        a = np.asarray(self.axis, float) / np.linalg.norm(self.axis)
        P = np.eye(3) - np.outer(a, a)
        f, K = model.assemble_cells(q, lambda el, qc: el.field_quadratic(qc, P)[1:])
        c = np.asarray(self.centre, float)
        if np.any(c):
            fg, Kg = model.assemble_cells(q, lambda el, qc: el.gravity_force(qc, P @ c))
            f = f - fg
            if Kg is not None:
                K = K - Kg
        w2 = self.Omega**2
        return w2 * f, w2 * K


@dataclass(frozen=True)
class Pressure:
    """Follower pressure p [Pa] along the deformed mid-surface normal."""

    p: float

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        require(model.layout, PressureLoads, "pressure loads")
        return model.assemble_cells(q, lambda el, qc: el.pressure_force(qc, self.p))


@dataclass(frozen=True)
class SlopeMoment:
    """A moment per node on gradient coordinates (ANCF), conservative in plane bending.

    The moment M [N m] about the plate's -y axis rotates the fibre ``r_x``, with
    components ``(X, Z)`` along the plate's x axis and normal: work ``M theta`` with
    ``theta = atan2(Z, X)``; forces ``M dtheta/dr_x`` and their derivative.
    """

    nodes: object
    moment: float

    def evaluate(self, model, q):
        """``(f, K)``: the generalized load (n_dofs,) at ``q`` and ``df/dq`` (None for a dead load)."""
        el = model.kernel
        try:
            ix = [el.dof_index(f"{c}_x") for c in "xyz"]
        except InputError:
            raise InputError(f"element {el.name!r} has no slope coordinates; use NodalMoment") from None
        nodes = _node_array(model, self.nodes)
        w = np.broadcast_to(np.asarray(self.moment, float), nodes.shape)
        nd = el.n_dofs_per_node
        e1, e3 = model.mesh.frame[:, 0], model.mesh.frame[:, 2]
        rx = np.asarray(q, dtype=float).reshape(-1, nd)[nodes][:, ix]  # (k, 3)
        X, Z = rx @ e1, rx @ e3
        r2 = X * X + Z * Z
        f = np.zeros((model.mesh.n_nodes, nd))
        f[np.ix_(nodes, ix)] = (w / r2)[:, None] * (X[:, None] * e3 - Z[:, None] * e1)
        # Hessian of theta in (X, Z), mapped to r_x through the plate axes (e1, e3)
        hxx, hxz = w * 2 * X * Z / r2**2, w * (Z * Z - X * X) / r2**2
        E = np.stack([e1, e3])  # (2, 3)
        H = np.stack([np.stack([hxx, hxz], -1), np.stack([hxz, -hxx], -1)], -2)  # (k, 2, 2)
        Kn = np.einsum("ai,kab,bj->kij", E, H, E)
        idx = nodes[:, None] * nd + np.asarray(ix)[None, :]
        rows = np.repeat(idx, 3, axis=1).ravel()
        cols = np.tile(idx, (1, 3)).ravel()
        K = sp.csr_matrix((Kn.ravel(), (rows, cols)), shape=(el.n_dofs, el.n_dofs))
        return f.ravel(), K


def evaluate_loads(model, loads, q):
    """Sum of load terms: (f, K or None)."""
    f = np.zeros(model.kernel.n_dofs)
    K = None
    for term in loads:
        fi, Ki = term.evaluate(model, q)
        f += fi
        if Ki is not None:
            K = Ki if K is None else K + Ki
    return f, K
