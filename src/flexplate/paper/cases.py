"""The paper's analyses as functions: each table is a set of runs.

Sec. 4 of DETC2007-34754 and NOTES on what the tables imply: mesh patterns,
boundary conditions and the cantilever's side-edge constraint.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ..analysis.static import linear_static
from ..elements.base import Loadable, require
from ..material import Material, Section
from ..mesh import rectangle_quads, rectangle_triangles
from ..model import EDGE_DIRECTION, Model
from ..reference.closed_form import cantilever_exact

#: thickness of the paper's runs: only the ANCF fully parametrized element depends on it (h/l)
PAPER_THICKNESS = 0.01


def paper_mesh(element_cls, n: int, pattern: str = "/", size=(1.0, 1.0)):
    """The structured mesh of an element: triangles with a pattern, or quads."""
    a, b = size
    if element_cls.cell_type == "triangle":
        return rectangle_triangles(n, n, a, b, pattern=pattern)
    return rectangle_quads(n, n, a, b)


def tangential_director_fixed(mesh) -> tuple:
    """``extra_fixed`` that also fixes the tangential director component on every edge node.

    ``x_z`` on the edges along x (node sets y0, y1), ``y_z`` on the edges along y
    (x0, x1): Sec. 3.1's "r_x,z" alternative for a supported ancf-fp edge. With it
    (and SSSS) every printed ANCFfp mode of Table 7 lies above ours by a uniform
    1.07-1.42e-5 relative (docs/reproduction.md#ancffp-tables-7-8).
    """
    return tuple((int(n), "x_z" if e in ("y0", "y1") else "y_z") for e in ("x0", "y0", "x1", "y1")
                 for n in mesh.node_set(e))


@dataclass(frozen=True)
class CantileverResult:
    """Mean normalized tip displacement and rotation (Tables 1, 2)."""

    w: float
    phi: float
    w_raw: float
    phi_raw: float
    dofs: int
    #: the solved model, its displacement and load vector (for output files)
    model: Any = field(default=None, repr=False, compare=False)
    u: Any = field(default=None, repr=False, compare=False)
    load: Any = field(default=None, repr=False, compare=False)


def cantilever(
    element: str,
    n: int,
    load: str = "moment",
    nu: float = 0.3,
    thickness: float = PAPER_THICKNESS,
    slip_node: bool = True,
    E: float = 1.0,
    clamp_free: tuple = (),
    moment_on: str = "slope",
    phi_from: str = "slope",
    shear_factor: float | None = None,
    hotint_fd: bool | dict = False,
    edge_points: str = "nodes",
) -> CantileverResult:
    """The static test of Sec. 4: square plate clamped at x = 0, loaded at x = l.

    Side edges y = 0 and y = l carry the cylindrical-bending condition (zero
    normal slope, letter ``M``). ``slip_node`` also fixes the normal slope at
    the loaded-edge node next to the corner (l, l): the printed SPACAR values
    need it (an off-by-one in the original model's node range, NOTES.md);
    ``slip_node=False`` gives the clean variant.

    Parameters
    ----------
    load : "moment" or "force"
        Unit distributed edge moment or transverse edge force [per length].
    clamp_free : tuple of coordinate names
        Coordinates of the clamp condition ``C`` left free at x = 0 (e.g.
        ``("x_z",)``: the normal director component of ancf-fp).
    moment_on : "slope" or "director"
        Where the edge moment does its work (``edge_load``'s ``moment_on``;
        "director" only for an element with a director, ancf-fp).
    phi_from : "slope", "director" or "rotation"
        What the measured edge rotation phi is: the midplane slope dw/dx (default), the
        director's tilt -e1 . r_z (ancf-fp), or their mean (ancf-fp), the linearized
        rotation of the material line element (the skew part of the deformation gradient).
    shear_factor : float or None
        Normalize w by Eq. (44) plus the Mindlin shear deflection ``F l/(kappa G h)`` with this
        kappa (the paper's ANCFfp entries of Table 2: 5/6); None: Eq. (44) as printed.
    hotint_fd : bool or dict
        Solve as HOTINT did (ancf-fp only): its finite-difference Jacobian and incremental
        load factors, :func:`flexplate.paper.hotint.static_solve`, instead of the exact
        tangent; a dict: that function's keyword arguments (default: the paper's settings).
    edge_points : "nodes" or "nodes+midpoints"
        Where w and phi are averaged along the loaded edge (equal weights): its nodes, or its
        nodes and the midpoints between them, 2n + 1 equally spaced points (ANCF elements; the
        paper's ANCFfp entries, docs/reproduction.md#ancffp-cantilever).
    """
    from ..elements.base import element_class
    from ..errors import InputError

    cls = element_class(element)
    mesh = paper_mesh(cls, n, "/")
    sec = Section(Material(E, nu, 1.0), thickness)
    extra: tuple[tuple[int, str], ...] = ()
    edge = mesh.node_set("x1")
    if slip_node and cls.cell_type == "triangle":
        # the node (l, l - h) on the loaded edge, for pattern "/"
        extra = ((int(edge[-2]), cls.edge_conditions["M"]["x"][0]),)
    bc = "CMFM"
    if clamp_free:
        clamp = cls.edge_conditions["C"][EDGE_DIRECTION["x0"]]
        unknown = sorted(set(clamp_free) - set(clamp))
        if unknown:
            raise InputError(f"clamp_free = {tuple(clamp_free)!r}: {unknown} are not fixed by the clamp of "
                             f"{cls.name!r}; allowed: {', '.join(clamp)}")
        bc = "FMFM"  # the clamp as extra_fixed, without the freed coordinates
        extra += tuple((int(p), name) for p in mesh.node_set("x0") for name in clamp if name not in clamp_free)
    if moment_on not in ("slope", "director") or (moment_on == "director" and "x_z" not in cls.dof_names):
        raise InputError(f"moment_on = {moment_on!r} is not allowed for {cls.name!r}; allowed: slope"
                         + (", director" if "x_z" in cls.dof_names else ""))
    if phi_from not in ("slope", "director", "rotation") or (phi_from != "slope" and "x_z" not in cls.dof_names):
        raise InputError(f"phi_from = {phi_from!r} is not allowed for {cls.name!r}; allowed: slope"
                         + (", director, rotation" if "x_z" in cls.dof_names else ""))
    if edge_points not in ("nodes", "nodes+midpoints") or (edge_points != "nodes" and cls.cell_type != "quad"):
        raise InputError(f"edge_points = {edge_points!r} is not allowed for {cls.name!r}; allowed: nodes"
                         + (", nodes+midpoints" if cls.cell_type == "quad" else ""))
    model = Model(mesh, cls, sec, bc, "transverse", extra)
    el = model.kernel
    # moment_on, slots, edge_trace exist on the ANCF element classes, not on the Element base
    # class; the option checks above allow the options that reach them only for those
    ancf = cast(Any, el)
    if moment_on != "slope":
        ancf.moment_on = moment_on
    if load == "moment":
        f = require(el, Loadable, "edge loads").edge_load(edge, moment=(0.0, -1.0, 0.0))
        M, F = 1.0, 0.0
    elif load == "force":
        f = require(el, Loadable, "edge loads").edge_load(edge, force=(0.0, 0.0, 1.0))
        M, F = 0.0, 1.0
    else:
        raise InputError(f"load = {load!r} is not allowed; allowed: moment, force")
    if hotint_fd:
        from . import hotint

        u = hotint.static_solve(model, f, **(hotint_fd if isinstance(hotint_fd, dict) else {}))
    else:
        u = linear_static(model, f)
    e1, e3 = mesh.frame[:, 0], mesh.frame[:, 2]
    if edge_points == "nodes":
        w = (el.node_translations(u) @ mesh.frame)[edge, 2]
        slope = el.linear_slopes(u)[edge, 0]
        director = np.asarray(u).reshape(mesh.n_nodes, ancf.slots, 3)[edge, 3] if phi_from != "slope" else None
    else:
        r, r_x, _, r_z = ancf.edge_trace(u, edge, (0.0, 0.5))
        last = ancf.edge_trace(u, edge[-2:], (1.0,))
        w = np.append((r @ e3).ravel(), last[0] @ e3)
        slope = np.append((r_x @ e3).ravel(), last[1] @ e3)
        director = None if r_z is None else np.concatenate([r_z.reshape(-1, 3), last[3].reshape(-1, 3)])
    w = w.mean()
    if phi_from == "slope":
        phi = slope.mean()
    else:
        tilt = -(director @ e1)
        phi = (tilt if phi_from == "director" else (slope + tilt) / 2).mean()
    w_ex, phi_ex = cantilever_exact(M, F, mesh.size[0], E, nu, thickness, shear_factor)
    return CantileverResult(w / w_ex, phi / phi_ex, float(w), float(phi), model.n_free, model, u, f)
