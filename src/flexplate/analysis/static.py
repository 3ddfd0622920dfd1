"""Linear static analysis on the free coordinates."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..elements.base import RigidKinematics, require
from ..errors import SingularModelError
from ..model import Model
from ..solvers import factorize, resolve

RIGID_NAMES = ("translation x", "translation y", "translation z", "rotation about x", "rotation about y", "rotation about z")


def rigid_null_combinations(R: np.ndarray, fixed_mask: np.ndarray, tol: float = 1e-8) -> np.ndarray:
    """Combinations ``c`` (rows) of the unit rigid motions ``R`` (6, n) that vanish on every
    fixed coordinate, from the 6 x 6 Gram matrix (never an n x n factor)."""
    fixed = R[:, fixed_mask]
    if fixed.size == 0:
        return np.eye(len(R))
    w, V = np.linalg.eigh(fixed @ fixed.T)
    return V[:, w <= tol**2].T


def plate_axes_rigid_motions(model: Model) -> np.ndarray:
    """The six unit rigid motions (plate axes, rows) as components in plate axes, where
    ``fixed_mask`` names the fixed coordinates."""
    R = require(model.layout, RigidKinematics, "the rigid motions of its supports").rigid_motions()  # (6, n_dofs), global
    R = model.reduction.to_plate(R.T).T
    return R / np.linalg.norm(R, axis=1, keepdims=True)


def free_rigid_motions(model: Model, tol: float = 1e-8) -> list[str]:
    """Names of the rigid motions (plate axes) that the constraints leave free.

    A combination ``c`` of the six infinitesimal rigid motions ``R`` that
    vanishes on every fixed coordinate is a zero-energy motion of the
    reduced problem.
    """
    R = plate_axes_rigid_motions(model)
    null = rigid_null_combinations(R, model.fixed_mask, tol)
    names = [RIGID_NAMES[int(np.argmax(np.abs(c)))] for c in null]
    return sorted(set(names), key=RIGID_NAMES.index)


def connected_parts(mesh) -> list[np.ndarray]:
    """The nodes of each connected part of the mesh (cells sharing a node are connected),
    ordered by their lowest node."""
    from scipy.sparse.csgraph import connected_components

    cells = mesh.cells
    k = cells.shape[1]
    rows = np.repeat(cells[:, :1], k - 1, axis=1).ravel()
    adj = sp.csr_matrix((np.ones(rows.size), (rows, cells[:, 1:].ravel())), shape=(mesh.n_nodes,) * 2)
    n, label = connected_components(adj, directed=False)
    if n == 1:
        return [np.arange(mesh.n_nodes)]
    order = np.argsort(label, kind="stable")
    parts = np.split(order, np.cumsum(np.bincount(label, minlength=n))[:-1])
    return sorted(parts, key=lambda p: int(p[0]))


def part_label(mesh, nodes: np.ndarray, index: int, count: int) -> str:
    """A name for a part: the node sets that hold exactly its nodes, or its lowest node."""
    names = [nm for nm, idx in mesh.node_sets.items()
             if len(idx) == len(nodes) and np.array_equal(np.sort(idx), np.sort(nodes))]
    where = f"node set {names[0]!r}" if names else f"node {int(nodes.min())} and {len(nodes) - 1} others"
    return f"part {index + 1} of {count} ({where})" if count > 1 else "the plate"


def unrestrained_parts(model: Model, tol: float = 1e-8, load=None) -> list[tuple[str, list[str]]]:
    """``(part, free rigid motions)`` for every connected part of the mesh that the
    constraints leave free to move rigidly (names in plate axes). A part with a clamped
    neighbour elsewhere in the mesh but no support of its own is found too.

    With ``load`` (a global load vector) only the motions along which it does work: a
    nonlinear equilibrium under a self-balanced load (a centrifugal one) may leave a neutral
    rigid motion free, a loaded one never."""
    f = None if load is None else model.reduction.to_plate(np.asarray(load, float))
    mesh = model.mesh
    R = model.reduction.to_plate(require(model.layout, RigidKinematics, "the rigid motions of its parts").rigid_motions().T).T
    c = mesh.nodes.mean(axis=0)
    nd = model.layout.n_dofs_per_node
    parts = connected_parts(mesh)
    out = []
    for i, nodes in enumerate(parts):
        cols = (nodes[:, None] * nd + np.arange(nd)).ravel()
        Rp = R[:, cols].copy()
        # rotations about the part's own centre (plate coordinates), so that each motion is named
        # by its own axis: rot_p = rot_c + (e x (c - c_p)) . translations
        d = np.append(c - mesh.nodes[nodes].mean(axis=0), 0.0)
        for k, e in enumerate(np.eye(3)):
            Rp[3 + k] += np.cross(e, d) @ Rp[:3]
        Rp = Rp / np.maximum(np.linalg.norm(Rp, axis=1, keepdims=True), 1e-300)
        null = rigid_null_combinations(Rp, model.fixed_mask[cols], tol)
        if f is not None and len(null):
            motions = null @ Rp
            work = np.abs(motions @ f[cols])
            null = null[work > tol * max(float(np.linalg.norm(f[cols])), 1e-300) * np.linalg.norm(motions, axis=1)]
        if len(null):
            names = sorted({RIGID_NAMES[int(np.argmax(np.abs(c)))] for c in null}, key=RIGID_NAMES.index)
            out.append((part_label(model.mesh, nodes, i, len(parts)), names))
    return out


def check_restrained(model: Model, what: str = "static", load=None) -> None:
    """Raise :class:`SingularModelError` naming every part that may move rigidly (with
    ``load``: along a direction the load pushes)."""
    bad = unrestrained_parts(model, load=load)
    if bad:
        parts = "; ".join(f"{label}: {', '.join(names)} free" for label, names in bad)
        raise SingularModelError(
            f"the {what} problem is not restrained: {parts} (boundary conditions {model.bc!r}, sub-problem "
            f"{model.subproblem!r}); fix more edges or node sets"
        )


def linear_static(model: Model, load: np.ndarray, solver: str = "auto") -> np.ndarray:
    """Solve ``K u = f`` about the reference configuration.

    Parameters
    ----------
    load : (n_dofs,) array
        Global generalized load vector (e.g. from ``Element.edge_load``).

    Returns
    -------
    u : (n_dofs,) displacement increment on all coordinates (fixed ones zero).

    Raises
    ------
    SingularModelError
        When the constraints leave rigid motions free, naming them and the part of the
        mesh that moves.
    """
    check_restrained(model)
    f = model.reduce(load)
    if resolve(solver) == "slepc":
        from ..solvers.slepc import distributed_solve

        return model.expand(distributed_solve(model, f))
    (K,) = model.reduced_matrices(None, ("tangent",))
    u = factorize(K, solver)(f)
    return model.expand(u)
