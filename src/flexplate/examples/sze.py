"""The flat large-deformation benchmarks of Sze, Liu & Lo (2004) (``flexplate.reference.sze2004``).

- ``slit-plate``: the slit annular plate lifted by a line force on one face of the slit (Sec.
  3.3, Table 4a), on ``meshgen.slit_annulus(mesh, 8 mesh)`` (the paper's 10 x 80 at mesh = 10;
  the example runs 12 x 96 with the OPT membrane, ``membrane = "andes"``; ``--option
  membrane=cst`` for the paper's)::

            outer (R_o = 10)            A = inner end, B = outer end of the loaded face
          .-----------.                 slit_start: clamped      slit_end: P (z) per length
        /    .-----.    \\
       |    (  R_i  )    |
        \\    '-----'    /
          '-----A==B--'   <- the slit along theta = 0: A..B lifted, the face below clamped

- ``sze-shear``: the cantilever strip under an end shear force of fixed direction (Sec. 3.1,
  Table 2a), load control at the tabulated levels.
- ``sze-rollup``: the strip rolled up by an end moment (Sec. 3.2) to two full turns by arc
  length, without rotation restraints, against the circle of radius EI / M along the whole path
  (and Table 3a's S4R columns on the first turn). The DKTs run with the unit-edge bending strain
  (``bending_strain = "unit-edge"``; ``flexplate example sze-rollup --option bending_strain=eq2``
  for the paper's Eq. 2, whose radius converges 0.275 % inside the circle).

The ANCF plates need parallelogram cells (``CellMaps``): they cannot mesh the annulus; they run
the strips.
"""

from __future__ import annotations

import numpy as np

from ..reference import sze2004 as ref
from . import Example, check
from .statics import _lam


def _strip(element: str, n: int, L: float, b: float, h: float, E: float, nu: float, options: dict | None = None):
    from ..elements.base import element_class
    from ..material import Material, Section
    from ..mesh import rectangle_quads, rectangle_triangles
    from ..model import Model

    cls = element_class(element)
    mesh = rectangle_triangles(n, 2, L, b, pattern="diamond") if cls.cell_type == "triangle" \
        else rectangle_quads(n, 1, L, b)
    sec = Section(Material(E, nu, 1.0), h)
    return Model(mesh, cls, sec, "CFFF", "full", element_options=dict(options or {})), sec


def _edge(model):
    """The tip edge's nodes and their lumped shares of its width [m]."""
    edge = model.mesh.node_set("x1")
    seg = np.diff(model.mesh.nodes[edge, 1])
    w = np.zeros(len(edge))
    w[:-1] += seg / 2
    w[1:] += seg / 2
    return edge, w / w.sum()


def _tip(model, q):
    edge = model.mesh.node_set("x1")
    return model.kernel.node_translations(q)[edge].mean(axis=0) - model.mesh.points[edge].mean(axis=0)


def _deviation(got, table):
    """Largest relative deviation over the tabulated points (each column against its own value)."""
    return float(np.max(np.abs(got - table) / np.abs(table)))


def slit_plate(element: str = "dkt-batoz", mesh: int = 10, progress=None, levels: bool = True, n_steps: int = 20,
               line_search: bool = True, newton: str = "full", **options) -> dict:
    """Sze's slit annular plate (Table 4a) on ``mesh x 8 mesh`` cells, the path stopped at every
    tabulated load level (default Newton settings otherwise: line search on the energy slope,
    the rotation-carrying secant predictor). ``levels = False``: no stops, the full load only
    (the table's end values checked), in ``n_steps`` increments; ``newton``: ``NewtonSettings.newton``;
    ``options``: the element's, e.g. ``membrane="andes"``."""
    from .. import meshgen
    from ..analysis.nonlinear import NewtonSettings, solve_static
    from ..loads import EdgeLoad
    from ..material import Material, Section
    from ..model import Model

    p = ref.SLIT_PLATE
    m = meshgen.slit_annulus(mesh, 8 * mesh, p["R_i"], p["R_o"])
    sec = Section(Material(p["E"], p["nu"], 1.0), p["h"])
    model = Model(m, element, sec, bc="FFFF", subproblem="full", node_set_bcs={"slit_start": "C"},
                  element_options=dict(options))
    table = ref.TABLE_4A if levels else ref.TABLE_4A[-1:]
    levels_ = table[:, 0]
    path = solve_static(model, [EdgeLoad("slit_end", force=(0.0, 0.0, p["P_max"]))],
                        NewtonSettings(n_steps=n_steps, stops=tuple(levels_[:-1]), line_search=line_search,
                                       newton=newton),
                        progress=_lam(progress))
    lam = np.array(path.load_factors)
    face = m.node_set("slit_end")
    A, B = face[0], face[-1]
    W = np.array([model.kernel.node_translations(q)[[A, B], 2] for q in path.states])
    at = [int(np.argmin(np.abs(lam - v))) for v in levels_]
    got = W[at]
    # the goal, 0.5 %; measured at P_max: the CST membrane on 10 x 80 (the paper's grid) W_A
    # 3.7 %, W_B 3.0 % low, converging from below (it fails); the OPT membrane ("andes") 0.53 % and
    # 0.42 % low, on 12 x 96 0.46 % and 0.36 %
    tol = 5e-3
    checks = [
        check("W_A at P_max (Table 4a: 13.891)", got[-1, 0], ref.TABLE_4A[-1, 1], tol, relative=True),
        check("W_B at P_max (Table 4a: 17.528)", got[-1, 1], ref.TABLE_4A[-1, 2], tol, relative=True),
    ]
    if levels:
        checks += [
            check("largest relative deviation from Table 4a over its 23 load levels", _deviation(got, table[:, 1:]),
                  0.0, 2 * tol),
            check("load factors of the path hit every tabulated level", float(np.max(np.abs(lam[at] - levels_))), 0.0,
                  1e-12),
        ]
    return {"name": "slit-plate", "element": model.kernel.name, "mesh": {"n_radial": mesh, "n_theta": 8 * mesh},
            "checks": checks,
            "series": {"load_factor": lam.tolist(), "W_A": W[:, 0].tolist(), "W_B": W[:, 1].tolist(),
                       "table": ref.TABLE_4A.tolist(), "iterations": [len(h) for h in path.residuals]}}


def shear(element: str = "dkt-batoz", mesh: int = 16, progress=None) -> dict:
    """Sze's cantilever under an end shear force (Table 2a), stopped at the tabulated levels,
    against the table and the elastica (``closed_form.elastica_tip`` at ``k = 4 P/P_max``)."""
    from ..analysis.nonlinear import NewtonSettings, solve_static
    from ..loads import NodalForce
    from ..reference.closed_form import elastica_tip

    p = ref.END_SHEAR
    model, sec = _strip(element, mesh, p["L"], p["b"], p["h"], p["E"], p["nu"])
    edge, w = _edge(model)
    loads = [NodalForce(edge[i:i + 1], (0.0, 0.0, p["P_max"] * w[i])) for i in range(len(edge))]
    levels = ref.TABLE_2A[:, 0]
    path = solve_static(model, loads, NewtonSettings(n_steps=20, stops=tuple(levels[:-1]), line_search=False),
                        progress=_lam(progress))
    lam = np.array(path.load_factors)
    at = [int(np.argmin(np.abs(lam - v))) for v in levels]
    tips = np.array([_tip(model, path.states[i]) for i in at])
    got = np.column_stack([-tips[:, 0], tips[:, 2]])
    EI = sec.D * p["b"]
    k = p["P_max"] * p["L"] ** 2 / EI
    ela = np.array([elastica_tip(k * v)[:2] for v in levels])  # (x/L, z/L)
    exact = np.column_stack([p["L"] * (1 - ela[:, 0]), p["L"] * ela[:, 1]])
    checks = [
        check("W_tip at P_max (Table 2a: 6.698)", got[-1, 1], ref.TABLE_2A[-1, 2], 1e-2, relative=True),
        check("-U_tip at P_max (Table 2a: 3.286)", got[-1, 0], ref.TABLE_2A[-1, 1], 2e-2, relative=True),
        check("largest deviation from Table 2a over its 20 levels, over L", float(np.max(np.abs(got - ref.TABLE_2A[:, 1:])))
              / p["L"], 0.0, 5e-3),
        check("largest deviation from the elastica over the 20 levels, over L", float(np.max(np.abs(got - exact)))
              / p["L"], 0.0, 5e-3),
    ]
    return {"name": "sze-shear", "element": model.kernel.name, "mesh": {"nx": mesh, "ny": model.mesh.structured[1]},
            "checks": checks,
            "series": {"load_factor": levels.tolist(), "U": got[:, 0].tolist(), "W": got[:, 1].tolist(),
                       "table": ref.TABLE_2A.tolist(), "elastica": exact.tolist()}}


def rollup2(element: str = "dkt-batoz", mesh: int = 128, turns: float = 2.0, progress=None, **options) -> dict:
    """Sze's strip (Sec. 3.2) rolled ``turns`` full turns by ``M = turns M_max`` (arc length),
    against the circle of radius ``EI / M`` at every converged point of the path (``options``:
    the element's, e.g. ``bending_strain="unit-edge"`` for the DKTs)."""
    from ..analysis.nonlinear import NewtonSettings, solve_static
    from .statics import NodeRotations

    p = ref.END_MOMENT
    model, sec = _strip(element, mesh, p["L"], p["b"], p["h"], p["E"], p["nu"], options)
    EI = sec.D * p["b"]
    M = turns * 2 * np.pi * EI / p["L"]
    edge, w = _edge(model)
    if isinstance(model.kernel, NodeRotations):
        from ..loads import NodalMoment

        loads: list = [NodalMoment(edge[i:i + 1], (0.0, -M * w[i], 0.0)) for i in range(len(edge))]
    else:
        from ..loads import SlopeMoment

        loads = [SlopeMoment(edge[i:i + 1], M * w[i]) for i in range(len(edge))]
    path = solve_static(model, loads, NewtonSettings(n_steps=int(16 * turns), arc_length=True, line_search=False,
                                                     max_increments=2000), progress=_lam(progress))
    lam = np.array(path.load_factors)
    tips = np.array([_tip(model, q) for q in path.states])
    U, W = ref.rollup_tip(lam, p["L"], turns)
    err = np.hypot(-tips[:, 0] - U, tips[:, 2] - W) / p["L"]
    one = lam * turns <= 1.0 + 1e-12
    U1, W1 = ref.rollup_tip(ref.TABLE_3A_S4R[:, 0], p["L"], 1.0)
    checks = [
        check(f"tip distance from the circle at M = {turns:g} M_max, over L", err[-1], 0.0, 1e-3),
        *_rotation_checks(model, path, lam, turns, edge),
        check("largest tip distance from the circle along the path, over L", err.max(), 0.0, 2e-3),
        check("turns rolled (the path's last load factor times the turns)", lam[-1] * turns, turns, 0.05 * turns,
              at_least=True),
        check("Table 3a (S4R) against the circle over its 20 levels, over L",
              float(np.max(np.hypot(ref.TABLE_3A_S4R[:, 1] - U1, ref.TABLE_3A_S4R[:, 2] - W1))) / p["L"], 0.0, 5e-3),
    ]
    return {"name": "sze-rollup", "element": model.kernel.name, "mesh": {"nx": mesh, "ny": model.mesh.structured[1]},
            "checks": checks,
            "series": {"load_factor": lam.tolist(), "U": (-tips[:, 0]).tolist(), "W": tips[:, 2].tolist(),
                       "exact_U": U.tolist(), "exact_W": W.tolist(), "first_turn": one.tolist()}}


def _rotation_checks(model, path, lam, turns, edge) -> list:
    """Elements with nodal frames: the rotation of one increment stays far below 2 pi (the frames
    are re-based after every increment, so the rotation-vector map is never near its singularity),
    and the tip's rotation summed over the increments is the circle's ``2 pi turns lam``."""
    from ..elements.base import NodeRotations
    from ..rotations import logmap

    if not isinstance(model.kernel, NodeRotations):
        return []
    F = np.asarray(path.frames)  # (k, n_nodes, 3, 3) after each increment
    inc = np.linalg.norm(logmap(np.einsum("knji,knjl->knil", F[:-1], F[1:]).reshape(-1, 3, 3)), axis=-1)
    inc = inc.reshape(len(F) - 1, -1)
    tip = float(inc[:, edge].mean(axis=1).sum())
    # a smooth path sums to 1.00-1.01 (the curvature's own 0.3-0.8 %, docs/benchmarks.md); a node
    # whose triad jumps within one arc-length increment to the other root of e_z . l (the bending
    # strains see sin of the angle between a normal and an edge) sums to 1.1-1.3
    return [check("largest rotation of a node in one increment [rad] (below pi)", float(inc.max()), 0.0, np.pi),
            check("tip rotation summed over the increments, over 2 pi turns lam", tip / (2 * np.pi * turns * lam[-1]),
                  1.0, 2e-2, relative=True)]


EXAMPLES = (
    Example("slit-plate", "Sze's slit annular plate lifted by a line force (Table 4a)", slit_plate,
            ("dkt-batoz", "dkt-spacar"), 12, options={"membrane": "andes"}),
    Example("sze-shear", "Sze's cantilever strip under an end shear force (Table 2a)", shear,
            ("dkt-batoz", "dkt-spacar", "ancf-tp", "ancf-fp"), 16),
    Example("sze-rollup", "Sze's strip rolled two full turns by an end moment, by arc length", rollup2,
            ("dkt-batoz", "dkt-spacar", "ancf-tp", "ancf-fp"), 256, options={"bending_strain": "unit-edge"}),
)
