"""Nonlinear static benchmarks with closed-form answers.

- ``rollup``: a cantilever strip rolled into a full circle by an end moment
  ``M = 2 pi EI / L``; at load factor ``lam`` the strip is an arc of
  curvature ``2 pi lam / L``.
- ``elastica``: a cantilever strip under a dead transverse end load against
  the Euler elastica (``flexplate.reference.closed_form.elastica_tip``).
- ``buckling``: a simply supported square plate under uniform compression,
  ``N_cr = 4 pi^2 D / b^2``.

Strip: L = 1, b = 0.1, h = 0.01, E = 1e6, nu = 0 (so EI = D b exactly).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..elements.base import NodeRotations
from . import Example, check

L, B, H, E_MOD = 1.0, 0.1, 0.01, 1.0e6


def _strip(element: str, n: int, nu: float = 0.0, **options):
    from ..elements.base import element_class
    from ..material import Material, Section
    from ..mesh import rectangle_quads, rectangle_triangles
    from ..model import Model

    cls = element_class(element)
    if cls.cell_type == "triangle":
        # two rows mirrored about the strip's mid-line: no spurious twist coupling
        mesh = rectangle_triangles(n, 2, L, B, pattern="diamond")
    else:
        mesh = rectangle_quads(n, 1, L, B)
    sec = Section(Material(E_MOD, nu, 1.0), H)
    return Model(mesh, cls, sec, "CFFF", "full", element_options=options), sec


def _edge_weights(model):
    edge = model.mesh.node_set("x1")
    y = model.mesh.nodes[edge, 1]
    seg = np.diff(y)
    w = np.zeros(len(edge))
    w[:-1] += seg / 2
    w[1:] += seg / 2
    return edge, w


def _end_moment_loads(model, M):
    """End moment M [N m] about the plate's -y axis, spread along the tip edge."""
    from ..loads import NodalMoment, SlopeMoment

    edge, w = _edge_weights(model)
    el = model.kernel
    if isinstance(el, NodeRotations):
        return [NodalMoment(edge[i : i + 1], (0.0, -M * w[i] / B, 0.0)) for i in range(len(edge))]
    return [SlopeMoment(edge[i : i + 1], M * w[i] / B) for i in range(len(edge))]


def _tip(model, q):
    edge = model.mesh.node_set("x1")
    return model.kernel.node_translations(q)[edge].mean(axis=0)


def newton_order(path) -> float:
    """Observed order of Newton's method: ``log(d3/d2) / log(d2/d1)`` from the last
    three correction norms ``|du|`` of each increment, the best over the increments.

    The first iterations of an increment with large rotations are far from the
    solution (the tangent predictor stretches every chord); the last ones show
    the asymptotic order, 2 for an exact tangent and 1 for an inexact one.
    """
    orders = []
    for d in path.corrections[1:]:
        if len(d) >= 3 and min(d[-3:]) > 0:
            d1, d2, d3 = d[-3:]
            if d3 < d2 < d1:
                orders.append(np.log(d3 / d2) / np.log(d2 / d1))
    return float(max(orders)) if orders else float("nan")


def _lam(progress):
    """``solve_static``'s ``progress(lam)`` as a step of the example's progress (or None)."""
    return None if progress is None else (lambda lam: progress(f"load factor {lam:.4g}"))


def rollup(element: str = "dkt-batoz", mesh: int = 32, n_steps: int = 16, progress=None, newton: str = "full",
           arc_length: bool = False, **options) -> dict:
    """Cantilever strip rolled into a full circle by M = 2 pi EI / L (``options``: the
    element's, e.g. ``curvature="unit-normal"`` for ancf-tp; ``newton`` and ``arc_length``:
    ``NewtonSettings``'; by arc length the path ends at the first load factor past 1, and the
    checks are against the circle of that factor)."""
    from ..analysis.nonlinear import NewtonSettings, solve_static

    model, sec = _strip(element, mesh, **options)
    EI = sec.D * B
    M = 2 * np.pi * EI / L
    path = solve_static(model, _end_moment_loads(model, M),
                        NewtonSettings(n_steps=n_steps, line_search=False, newton=newton, arc_length=arc_length),
                        progress=_lam(progress))
    lam = np.array(path.load_factors)
    tips = np.array([_tip(model, q) for q in path.states])
    kappa = 2 * np.pi * np.maximum(lam, 1e-300) / L
    exact = np.column_stack([np.where(lam > 0, np.sin(kappa * L) / kappa, L), np.full(len(lam), B / 2),
                             np.where(lam > 0, (1 - np.cos(kappa * L)) / kappa, 0.0)])
    err = np.linalg.norm(tips - exact, axis=1) / L
    i_half = int(np.argmin(np.abs(lam - 0.5)))
    # measured at mesh = 32: 1.2e-2 (dkt-spacar), 7.2e-3 (dkt-batoz), 5.0e-3 (ancf-tp,
    # mesh-independent: Eq. (39) divides by |n|^3, so widening the strip lowers the
    # bending energy; docs/dynamics.md), 1.4e-2 (ancf-fp, nu = 0)
    tol = {"ancf-tp": 1e-2}.get(model.kernel.name, 2e-2)
    order = newton_order(path)
    checks = [
        check("tip distance from the root at M = 2 pi EI/L, over L", err[-1], 0.0, tol),
        check("tip error on the half circle (lam = 0.5), over L", err[i_half], 0.0, tol),
        check("largest tip error along the path, over L", err.max(), 0.0, 1.5 * tol),
    ]
    if newton == "full" and not arc_length:
        # modified Newton converges linearly by design; the arc length records no corrections
        checks.append(check("observed Newton order (at least)", order, 2.0, 0.3, at_least=True))
    return {
        "name": "rollup",
        "element": model.kernel.name,
        "mesh": {"nx": mesh, "ny": model.mesh.structured[1]},
        "checks": checks,
        "series": {
            "load_factor": lam.tolist(),
            "tip": tips.tolist(),
            "exact_tip": exact.tolist(),
            "residual_history": [list(map(float, h)) for h in path.residuals],
            "newton_corrections": [list(map(float, d)) for d in path.corrections],
        },
    }


def elastica(element: str = "dkt-batoz", mesh: int = 16, k_values=(1.0, 2.0, 5.0, 10.0), progress=None) -> dict:
    """Cantilever strip under a dead tip load P, against the elastica at k = P L^2/EI."""
    from ..analysis.nonlinear import NewtonSettings, solve_static
    from ..loads import NodalForce
    from ..reference.closed_form import elastica_tip

    model, sec = _strip(element, mesh)
    EI = sec.D * B
    edge, w = _edge_weights(model)
    kmax = max(k_values)
    P = kmax * EI / L**2
    loads = [NodalForce(edge[i : i + 1], (0.0, 0.0, P * w[i] / B)) for i in range(len(edge))]
    stops = tuple(k / kmax for k in sorted(k_values))
    path = solve_static(model, loads, NewtonSettings(n_steps=16, stops=stops, line_search=False),
                        progress=_lam(progress))
    checks = []
    series: dict[str, list[Any]] = {"k": [], "tip": [], "exact": [], "residual_history": []}
    lam = np.array(path.load_factors)
    for k in sorted(k_values):
        i = int(np.argmin(np.abs(lam - k / kmax)))
        tip = _tip(model, path.states[i]) - np.array([0.0, B / 2, 0.0])
        x, z, _ = elastica_tip(k)
        series["k"].append(k)
        series["tip"].append(tip.tolist())
        series["exact"].append([x, z])
        checks.append(check(f"tip deflection z/L at k = {k:g}", tip[2] / L, z, 1e-2, relative=True))
        checks.append(check(f"tip position x/L at k = {k:g}", tip[0] / L, x, 1e-2, relative=True))
    series["residual_history"] = [list(map(float, h)) for h in path.residuals]
    series["newton_corrections"] = [list(map(float, d)) for d in path.corrections]
    checks.append(check("observed Newton order (at least)", newton_order(path), 2.0, 0.3, at_least=True))
    return {"name": "elastica", "element": model.kernel.name, "mesh": {"nx": mesh, "ny": model.mesh.structured[1]},
            "checks": checks, "series": series}


def _transverse_support_dofs(el):
    """Coordinates a transverse simple support fixes on edges along x and along y."""
    if "rx" in el.dof_names:
        return {"x": ("z", "ry"), "y": ("z", "rx")}
    return {"x": ("z", "z_x"), "y": ("z", "z_y")}


def in_plane_holds(probe, mesh) -> list:
    """x held on x = 0 and y on y = 0: ``(node, coordinate)`` pairs. On an element with slope
    coordinates the held component's slope along the edge is held too (x_y on x = 0, y_x on
    y = 0), so the edge stays straight and a load on x = a gives the exactly uniform membrane
    state (a nodal hold alone lets the edge's Hermite field bend between the nodes)."""
    out = []
    for edge, comp, along in (("x0", "x", "y"), ("y0", "y", "x")):
        names = [comp] + ([f"{comp}_{along}"] if f"{comp}_{along}" in probe.dof_names else [])
        out += [(int(n), d) for n in mesh.node_set(edge) for d in names]
    return out


def buckling(element: str = "dkt-batoz", mesh: int = 16, progress=None, **options) -> dict:
    """Simply supported square plate under uniform compression N in x: N_cr = 4 pi^2 D / b^2
    (``options``: the element's).

    The edges carry transverse simple supports only; in-plane, x is held on
    x = 0 and y on y = 0 (``in_plane_holds``), so the membrane state is the uniform
    N of the load on x = a (free lateral expansion).
    """
    from ..analysis.buckling import linear_buckling
    from ..elements.base import element_class
    from ..loads import EdgeLoad
    from ..material import Material, Section
    from ..mesh import rectangle_quads, rectangle_triangles
    from ..model import Model

    cls = element_class(element)
    a = 1.0
    msh = rectangle_triangles(mesh, pattern="diamond") if cls.cell_type == "triangle" else rectangle_quads(mesh)
    sec = Section(Material(1.0e3, 0.3, 1.0), 0.01)
    probe = cls(msh, sec, **options)
    sup = _transverse_support_dofs(probe)
    extra = []
    for edge, direction in (("x0", "y"), ("x1", "y"), ("y0", "x"), ("y1", "x")):
        extra += [(int(n), d) for n in msh.node_set(edge) for d in sup[direction]]
    extra += in_plane_holds(probe, msh)
    model = Model(msh, cls, sec, "FFFF", "full", tuple(extra), element_options=dict(options))
    lam, shapes = linear_buckling(model, [EdgeLoad("x1", force=(-1.0, 0.0, 0.0))], n_modes=2)
    exact = 4 * np.pi**2 * sec.D / a**2
    return {"name": "buckling", "element": model.kernel.name, "mesh": {"nx": mesh, "ny": mesh},
            "checks": [check("critical N over 4 pi^2 D/b^2", lam[0] / exact, 1.0, 1e-2, relative=True)],
            "series": {"lambda": lam.tolist(), "exact": exact}}


EXAMPLES = (
    Example("rollup", "cantilever strip rolled into a circle by an end moment", rollup,
            ("dkt-batoz", "dkt-spacar", "ancf-tp", "ancf-fp"), 32, options={}),
    Example("elastica", "cantilever strip under a tip load against the Euler elastica", elastica,
            ("dkt-batoz", "dkt-spacar", "ancf-tp", "ancf-fp"), 16),
    Example("buckling", "simply supported square plate under uniform compression", buckling,
            ("dkt-batoz", "dkt-spacar", "ancf-tp", "ancf-fp", "ancf-fp-nl"), 16, options={}),
)
