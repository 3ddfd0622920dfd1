r"""Figures 4 and 5 of DETC2007-34754 and a convergence plot.

- :func:`chladni_figure` -- Fig. 4: nodal lines (w = 0) of the first 32
  elastic transverse modes of the free (FFFF) square plate, SPACAR DKT,
  20x20 nested-diamond mesh.
- :func:`inplane_figure` -- Fig. 5: the first 10 elastic in-plane modes of
  the free square plate, SPACAR DKT, 16x16 nested-diamond mesh, as deformed
  meshes.
- :func:`convergence_figure` / :func:`convergence_data` -- relative error of
  the transverse Omega against the number of coordinates, FFFF/SSSS/CCCC.
- :func:`write_figures` -- all three PNGs and a ``figures.json`` with the
  Omega of every panel.

Drawing uses matplotlib's object API on an Agg canvas (no pyplot, no global
backend switch, no display). PNGs are written atomically
(:func:`flexplate.io.write_text`).

Smooth nodal lines
------------------
The element's transverse field is a cubic in each triangle, fixed by the
nodal w and the nodal slopes (dw/dx, dw/dy) = ``linear_slopes``. The zero
contour is drawn on a uniformly refined triangulation
(:class:`matplotlib.tri.UniformTriRefiner`) of a C1 cubic
(:class:`matplotlib.tri.CubicTriInterpolator`, Clough-Tocher) that takes the
element's own nodal values *and* slopes (``kind="user"``), so the curves are
smooth across element edges. Values below ``1e-12`` of the mode's maximum
are set to exactly zero, so a nodal line on a symmetry line of the mesh is
drawn as one straight line, not as round-off.

Degenerate pairs
----------------
Equal Omega (the pairs of the square's symmetry group) span a
two-dimensional eigenspace; any basis of it is a correct answer and the
eigensolver returns an arbitrary one. To make the figures deterministic,
each cluster of equal Omega (relative tolerance ``1e-6``) is rotated to the
eigenbasis of the mirror x -> a - x (then, where that leaves a tie, of
y -> b - y, then of the diagonal mirror), the mirror-symmetric member first,
and every mode gets the sign that makes its correlation with a fixed generic
weight positive. On a mesh that is mirror symmetric (the diamond pattern is
symmetric under the whole group of the square) each drawn field is then
projected exactly onto its parities; mirrors under which the mesh is not
symmetric (node set and cells) are skipped.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..io import write_json
from .convergence import CONVERGENCE_ELEMENTS, ELEMENT_LABELS, convergence_data, convergence_figure
from .normalization import Omega

#: the boundary conditions of the convergence study, a figure each
CONVERGENCE_BCS = ("FFFF", "SSSS", "CCCC")
from .plotting import new_figure as _figure
from .plotting import save_png as _save_png

if TYPE_CHECKING:
    from ..model import Model

#: Fig. 4 and Fig. 5 use the nested-diamond pattern (NOTES.md; the 20x20
#: diamond run reproduces the four Omega quoted in Sec. 4 to every digit).
FIG_PATTERN = "diamond"
#: Sec. 4: the SPACAR 20x20 values of the modes symmetric about the
#: mid-lines and antisymmetric about the diagonals (Iguchi's family).
PAPER_IGUCHI_20x20 = (1.98168, 11.85936, 16.29010, 29.78484)

_CLUSTER_RTOL = 1e-6
_PARITY_TOL = 1e-3
_SNAP = 1e-12

# -- layout (inches); panels are placed with add_axes, no tight bbox, so
# panel_boxes() gives their exact place in the PNG ----------------------------
_CELL_W = 1.30
_CELL_H = 1.55
_PANEL = 1.10
_MARGIN_L = 0.10
_MARGIN_B = 0.05
_MARGIN_T = 0.10


# ---------------------------------------------------------------------------
# modes
# ---------------------------------------------------------------------------
def _paper_section():
    from ..material import Material, Section

    return Section(Material(1.0, 0.3, 1.0), 0.01)


def _model(n: int, subproblem: str, pattern: str = FIG_PATTERN):
    from ..mesh import rectangle_triangles
    from ..model import Model

    return Model(rectangle_triangles(n, pattern=pattern), "dkt-spacar", _paper_section(), "FFFF", subproblem)


def mirror_maps(nodes: np.ndarray, cells: np.ndarray | None = None, tol: float = 1e-9) -> dict[str, np.ndarray | None]:
    """Node permutations of the mirrors of the bounding box.

    Returns ``{"x": p, "y": p, "d": p}`` with ``nodes[p[i]]`` the image of
    node i under x -> a - x, y -> b - y and (for a square) x <-> y, or None
    where the mesh is not symmetric under that mirror (the node set, and
    the cells when ``cells`` is given: the "/" pattern is symmetric only
    under x <-> y, the diamond pattern under all three).
    """
    nodes = np.asarray(nodes, float)
    lo, hi = nodes.min(0), nodes.max(0)
    size = hi - lo
    xi = (nodes - lo) / np.where(size > 0, size, 1.0)
    key = np.round(xi / tol).astype(np.int64)
    index = {tuple(k): i for i, k in enumerate(key)}

    def perm(img):
        p = np.empty(len(nodes), np.int64)
        for i, k in enumerate(np.round(img / tol).astype(np.int64)):
            j = index.get(tuple(k))
            if j is None:
                return None
            p[i] = j
        return p

    out = {"x": perm(np.column_stack([1 - xi[:, 0], xi[:, 1]])), "y": perm(np.column_stack([xi[:, 0], 1 - xi[:, 1]]))}
    square = abs(size[0] - size[1]) <= tol * max(size)
    out["d"] = perm(xi[:, ::-1]) if square else None
    if cells is not None:
        cells = np.asarray(cells)
        ref = {tuple(c) for c in np.sort(cells, axis=1)}
        for k, p in out.items():
            if p is not None and {tuple(c) for c in np.sort(p[cells], axis=1)} != ref:
                out[k] = None
    return out


# how each mirror acts on the components of a field sampled at the nodes
# (columns: w, dw/dx, dw/dy for transverse; u, v for in-plane)
_ACTION = {
    "transverse": {"x": (np.array([1, -1, 1.0]), [0, 1, 2]), "y": (np.array([1, 1, -1.0]), [0, 1, 2]),
                   "d": (np.array([1, 1, 1.0]), [0, 2, 1])},
    "inplane": {"x": (np.array([-1, 1.0]), [0, 1]), "y": (np.array([1, -1.0]), [0, 1]),
                "d": (np.array([1, 1.0]), [1, 0])},
}


def _mirror(field: np.ndarray, perm: np.ndarray, kind: str, which: str) -> np.ndarray:
    sign, cols = _ACTION[kind][which]
    return field[perm][:, cols] * sign


def _fields(model, shapes: np.ndarray, kind: str) -> list[np.ndarray]:
    """Per mode, the nodal field: (n, 3) [w, w_x, w_y] or (n, 2) [u, v], plate axes."""
    el = model.kernel
    F = model.mesh.frame
    out = []
    for s in shapes.T:
        u = el.node_translations(s) @ F
        if kind == "transverse":
            out.append(np.column_stack([u[:, 2], el.linear_slopes(s)]))
        else:
            out.append(u[:, :2].copy())
    return out


def _weight(nodes: np.ndarray, ncomp: int) -> np.ndarray:
    """A fixed generic weight without any mirror symmetry (sign convention)."""
    x, y = nodes[:, 0], nodes[:, 1]
    w = np.zeros((len(nodes), ncomp))
    w[:, 0] = np.cos(2.3 * x + 1.7 * y + 0.4) + 0.6 * x * y**2 + 0.3 * x
    if ncomp == 2:
        w[:, 1] = np.sin(1.9 * x - 2.6 * y + 0.9) + 0.4 * x**2 * y
    return w


def _split(model, shapes, kind, maps, order=("x", "y", "d")):
    """Rotate a degenerate cluster to the eigenbases of the mirrors (sequentially)."""
    k = shapes.shape[1]
    if k == 1 or not order:
        return shapes
    which, rest = order[0], order[1:]
    p = maps.get(which)
    if p is None:
        return _split(model, shapes, kind, maps, rest)
    X = np.column_stack([f.ravel() for f in _fields(model, shapes, kind)])
    PX = np.column_stack([_mirror(f, p, kind, which).ravel() for f in _fields(model, shapes, kind)])
    A, *_ = np.linalg.lstsq(X, PX, rcond=None)
    if np.linalg.norm(X @ A - PX) > 1e-6 * np.linalg.norm(PX):  # cluster not invariant under this mirror
        return _split(model, shapes, kind, maps, rest)
    lam, V = np.linalg.eigh(0.5 * (A + A.T))
    V = V[:, np.argsort(-lam, kind="stable")]
    lam = np.sort(lam)[::-1]
    S = shapes @ V
    out = []
    for sgn in (1.0, -1.0):
        sel = np.nonzero(np.abs(lam - sgn) < 1e-3)[0]
        if sel.size:
            out.append(_split(model, S[:, sel], kind, maps, rest))
    other = np.nonzero(np.min(np.abs(lam[:, None] - np.array([1.0, -1.0])[None]), axis=1) >= 1e-3)[0]
    if other.size:
        out.append(S[:, other])
    return np.column_stack(out)


def parities(field: np.ndarray, maps: dict, kind: str) -> dict[str, int]:
    """+1 / -1 where the field is symmetric / antisymmetric under a mirror, 0 otherwise."""
    out = {}
    nrm = np.sum(field**2)
    for which in ("x", "y", "d"):
        p = maps.get(which)
        if p is None or nrm == 0:
            out[which] = 0
            continue
        c = np.sum(field * _mirror(field, p, kind, which)) / nrm
        out[which] = int(np.sign(c)) if abs(abs(c) - 1) < _PARITY_TOL else 0
    return out


@dataclass(frozen=True, eq=False)
class ModeSet:
    """Canonical elastic modes of one kind, ascending.

    Attributes
    ----------
    model : Model
    Omega : (k,) dimensionless frequencies of the modal run
    shapes : (n_dofs, k) mode shapes, degenerate clusters rotated to the
        mirror eigenbases, signs fixed (still M-orthonormal)
    fields : list of (n_nodes, 3) [w, w_x, w_y] or (n_nodes, 2) [u, v]
        nodal fields in plate axes, projected onto their parities
    parity : list of dicts ``{"x", "y", "d"} -> +1/-1/0``
    """

    model: Model
    Omega: np.ndarray
    shapes: np.ndarray
    fields: list
    parity: list
    kind: str


def canonical_modes(model, n_modes: int, kind: str) -> ModeSet:
    """The modal run of ``model`` with deterministic bases of degenerate clusters."""
    from ..analysis.modal import ModalSettings, modal

    res = modal(model, ModalSettings(n_modes=n_modes, kind=kind))
    Om = np.asarray(Omega(model, res), float)
    shapes = np.array(res.shapes, float)
    maps = mirror_maps(model.mesh.nodes, model.mesh.cells)
    i = 0
    while i < len(Om):
        j = i + 1
        while j < len(Om) and abs(Om[j] - Om[i]) <= _CLUSTER_RTOL * Om[i]:
            j += 1
        if j - i > 1:
            shapes[:, i:j] = _split(model, shapes[:, i:j], kind, maps)
        i = j
    fields = _fields(model, shapes, kind)
    wgt = _weight(model.mesh.nodes, 1 if kind == "transverse" else 2)
    par = []
    for k, f in enumerate(fields):
        g = f[:, :1] if kind == "transverse" else f
        if np.sum(g * wgt) < 0:
            shapes[:, k] *= -1
            f *= -1
        pk = parities(f, maps, kind)
        for which, s in pk.items():  # exact projection (removes round-off asymmetry)
            if s:
                perm = maps[which]
                assert perm is not None  # a nonzero parity only where the mirror exists
                f[:] = 0.5 * (f + s * _mirror(f, perm, kind, which))
        par.append(pk)
        fields[k] = f
    return ModeSet(model, Om, shapes, fields, par, kind)


def transverse_modes(n: int = 20, n_modes: int = 32, pattern: str = FIG_PATTERN) -> ModeSet:
    """Fig. 4's modal run: FFFF, SPACAR DKT, n x n mesh, transverse."""
    return canonical_modes(_model(n, "transverse", pattern), n_modes, "transverse")


def inplane_modes(n: int = 16, n_modes: int = 10, pattern: str = FIG_PATTERN) -> ModeSet:
    """Fig. 5's modal run: FFFF, SPACAR DKT, n x n mesh, in-plane."""
    return canonical_modes(_model(n, "inplane", pattern), n_modes, "inplane")


def iguchi_family(modes: ModeSet) -> list[int]:
    """Indices of the modes symmetric about both mid-lines and antisymmetric about the diagonals."""
    return [k for k, p in enumerate(modes.parity) if p["x"] == 1 and p["y"] == 1 and p["d"] == -1]


# ---------------------------------------------------------------------------
# nodal lines
# ---------------------------------------------------------------------------
def refined_field(mesh, field: np.ndarray, subdiv: int = 3):
    """(Triangulation, z) of the C1 cubic through the nodal w and slopes, refined ``subdiv`` times."""
    import matplotlib.tri as mtri

    tri = mtri.Triangulation(mesh.nodes[:, 0], mesh.nodes[:, 1], mesh.cells)
    w = np.asarray(field, float)
    if w.ndim == 2 and w.shape[1] == 3:
        interp = mtri.CubicTriInterpolator(tri, w[:, 0], kind="user", dz=(w[:, 1], w[:, 2]))
        z = w[:, 0]
    else:
        z = w.reshape(-1) if w.ndim == 1 else w[:, 0]
        interp = mtri.CubicTriInterpolator(tri, z, kind="geom")
    rtri, rz = mtri.UniformTriRefiner(tri).refine_field(z, triinterpolator=interp, subdiv=subdiv)
    rz = np.array(rz, float)
    scale = np.max(np.abs(rz)) if rz.size else 0.0
    rz[np.abs(rz) <= _SNAP * scale] = 0.0
    return rtri, rz


def _contour(ax, rtri, rz, **kw):
    kw.setdefault("colors", "k")
    kw.setdefault("linewidths", 0.8)
    return ax.tricontour(rtri, rz, levels=[0.0], **kw)


def _split_paths(cs) -> list[tuple[np.ndarray, bool]]:
    from matplotlib.path import Path as MPath

    lines = []
    for path in cs.get_paths():
        v, c = path.vertices, path.codes
        if len(v) == 0:
            continue
        if c is None:
            lines.append((v.copy(), False))
            continue
        starts = list(np.nonzero(c == MPath.MOVETO)[0]) + [len(v)]
        for a, b in zip(starts[:-1], starts[1:]):
            seg_codes = c[a:b]
            closed = bool(seg_codes[-1] == MPath.CLOSEPOLY)
            pts = v[a:b - 1] if closed else v[a:b]
            lines.append((pts.copy(), closed))
    return lines


def nodal_lines(mesh, field: np.ndarray, subdiv: int = 3) -> list[tuple[np.ndarray, bool]]:
    """The zero contour of a transverse field as polylines ``(points (m, 2), closed)``."""
    from matplotlib.figure import Figure

    rtri, rz = refined_field(mesh, field, subdiv)
    fig = Figure()
    return _split_paths(_contour(fig.add_subplot(), rtri, rz))


def boundary_crossings(lines, size=(1.0, 1.0), tol: float = 1e-6) -> tuple[int, int]:
    """(end points on the boundary, end points inside) of the open nodal lines."""
    a, b = size
    on = inside = 0
    for pts, closed in lines:
        if closed or len(pts) < 2:
            continue
        for p in (pts[0], pts[-1]):
            d = min(abs(p[0]), abs(p[1]), abs(a - p[0]), abs(b - p[1]))
            if d <= tol * max(a, b):
                on += 1
            else:
                inside += 1
    return on, inside


# ---------------------------------------------------------------------------
# figure helpers
# ---------------------------------------------------------------------------
def grid_size(n_panels: int, ncols: int) -> tuple[float, float]:
    """Figure size (inches) of a grid of ``n_panels`` panels."""
    nrows = -(-n_panels // ncols)
    return _MARGIN_L + ncols * _CELL_W, _MARGIN_B + nrows * _CELL_H + _MARGIN_T


def panel_boxes(n_panels: int, ncols: int) -> list[tuple[float, float, float, float]]:
    """Each panel's box (x0, y0, x1, y1) as fractions of the figure, y up.

    The PNGs of :func:`chladni_figure` and :func:`inplane_figure` are saved
    without a tight bounding box, so these are their exact pixel places.
    """
    W, H = grid_size(n_panels, ncols)
    nrows = -(-n_panels // ncols)
    out = []
    for k in range(n_panels):
        r, c = divmod(k, ncols)
        x0 = _MARGIN_L + c * _CELL_W + 0.5 * (_CELL_W - _PANEL)
        y0 = _MARGIN_B + (nrows - 1 - r) * _CELL_H + (_CELL_H - _PANEL) - 0.05
        out.append((x0 / W, y0 / H, (x0 + _PANEL) / W, (y0 + _PANEL) / H))
    return out


def _label(ax, Om: float):
    ax.text(0.5, -0.06, f"Ω = {Om:.4f}", transform=ax.transAxes, ha="center", va="top", fontsize=8)


def _panel_axes(fig, box):
    x0, y0, x1, y1 = box
    ax = fig.add_axes((x0, y0, x1 - x0, y1 - y0))
    ax.set_xticks([])
    ax.set_yticks([])
    return ax


# ---------------------------------------------------------------------------
# Fig. 4
# ---------------------------------------------------------------------------
def chladni_figure(path, n: int = 20, n_modes: int = 32, ncols: int = 8, *, subdiv: int = 3,
                   dpi: int = 150, pattern: str = FIG_PATTERN) -> list[float]:
    """Fig. 4: Chladni figures of the free square plate, written to ``path`` (PNG).

    Parameters
    ----------
    path : path of the PNG (written atomically)
    n : mesh divisions per side (paper: 20)
    n_modes : elastic transverse modes drawn (paper: 32)
    ncols : panels per row (paper: 8)
    subdiv : uniform refinements of each triangle for the contouring (4**subdiv sub-triangles)
    pattern : triangle pattern (default the nested diamonds of the paper's 20x20 run)

    Returns
    -------
    list of float
        Omega of the panels, in order (the modal run's values).
    """
    return [float(v) for v in _chladni(path, n, n_modes, ncols, subdiv, dpi, pattern).Omega]


def _chladni(path, n, n_modes, ncols, subdiv, dpi, pattern) -> ModeSet:
    modes = transverse_modes(n, n_modes, pattern)
    mesh = modes.model.mesh
    a, b = mesh.size
    lo = mesh.nodes.min(0)
    fig = _figure(*grid_size(len(modes.Omega), ncols))
    for k, box in enumerate(panel_boxes(len(modes.Omega), ncols)):
        ax = _panel_axes(fig, box)
        rtri, rz = refined_field(mesh, modes.fields[k], subdiv)
        _contour(ax, rtri, rz, linewidths=0.9)
        ax.set_xlim(lo[0], lo[0] + a)
        ax.set_ylim(lo[1], lo[1] + b)
        ax.set_aspect("equal")
        for s in ax.spines.values():
            s.set_linewidth(0.5)
        _label(ax, modes.Omega[k])
    _save_png(fig, path, dpi)
    return modes


# ---------------------------------------------------------------------------
# Fig. 5
# ---------------------------------------------------------------------------
def mesh_edges(cells: np.ndarray) -> np.ndarray:
    """Unique undirected edges (m, 2) of a cell connectivity."""
    k = cells.shape[1]
    e = np.concatenate([cells[:, [i, (i + 1) % k]] for i in range(k)])
    return np.unique(np.sort(e, axis=1), axis=0)


def boundary_loop(mesh) -> np.ndarray:
    """Corner points of the rectangle's outline, closed."""
    lo = mesh.nodes.min(0)
    a, b = mesh.size
    return lo + np.array([[0, 0], [a, 0], [a, b], [0, b], [0, 0]], float)


def inplane_figure(path, n: int = 16, n_modes: int = 10, ncols: int = 5, *, amplitude: float = 0.12,
                   dpi: int = 150, pattern: str = FIG_PATTERN) -> list[float]:
    """Fig. 5: in-plane modes of the free square plate as deformed meshes, written to ``path``.

    Each mode's displacement (u, v) is scaled so that its largest nodal
    magnitude is ``amplitude`` times the plate size; the undeformed outline
    is light grey, the deformed triangle edges black.

    Returns
    -------
    list of float
        Omega of the panels (omega / omega_n), in order.
    """
    from matplotlib.collections import LineCollection

    modes = inplane_modes(n, n_modes, pattern)
    mesh = modes.model.mesh
    a, b = mesh.size
    L = max(a, b)
    lo = mesh.nodes.min(0)
    edges = mesh_edges(mesh.cells)
    outline = boundary_loop(mesh)
    pad = 0.2 * L
    fig = _figure(*grid_size(len(modes.Omega), ncols))
    for k, box in enumerate(panel_boxes(len(modes.Omega), ncols)):
        ax = _panel_axes(fig, box)
        u = modes.fields[k]
        umax = np.max(np.linalg.norm(u, axis=1))
        x = mesh.nodes + (amplitude * L / umax) * u if umax > 0 else mesh.nodes
        ax.plot(outline[:, 0], outline[:, 1], color="0.75", lw=0.8)
        ax.add_collection(LineCollection(x[edges], colors="k", linewidths=0.35))
        ax.set_xlim(lo[0] - pad, lo[0] + a + pad)
        ax.set_ylim(lo[1] - pad, lo[1] + b + pad)
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.text(0.5, 0.0, f"Ω = {modes.Omega[k]:.4f}", transform=ax.transAxes, ha="center", va="top", fontsize=8)
    _save_png(fig, path, dpi)
    return [float(v) for v in modes.Omega]


# ---------------------------------------------------------------------------
# all at once
# ---------------------------------------------------------------------------
def write_figures(out_dir, quick: bool = False, *, elements=CONVERGENCE_ELEMENTS, progress=None) -> dict[str, Path]:
    """Write ``fig4_chladni.png``, ``fig5_inplane.png``, ``convergence_FFFF.png``,
    ``convergence_SSSS.png``, ``convergence_CCCC.png`` and ``figures.json``.

    ``quick`` limits the convergence study to the meshes 2, 4, 8 and draws
    Fig. 4's nodal lines with 2 instead of 3 refinements (Figs. 4 and 5 are
    always at the paper's meshes).
    Every registered element of ``elements`` (default
    :data:`CONVERGENCE_ELEMENTS`: the paper's dkt-spacar, ancf-tp, ancf-fp and
    the improved dkt-batoz, ancf-fp-nl and the conforming ancf-tp48) enters the convergence plot, one
    panel per boundary condition and mode. ``progress``, if given, is called
    with a short text after each figure and each convergence run.

    Returns
    -------
    dict
        ``{"fig4": path, "fig5": path, "convergence_FFFF": path, ..., "json": path}``.
        ``figures.json`` holds ``fig4_Omega`` and ``fig5_Omega`` (the labels
        of the panels, full precision), ``fig4_iguchi`` (the Omega of the
        modes symmetric about the mid-lines and antisymmetric about the
        diagonals) and the convergence data.
    """
    out = Path(out_dir)
    paths = {
        "fig4": out / "fig4_chladni.png",
        "fig5": out / "fig5_inplane.png",
        "json": out / "figures.json",
    }
    m4 = _chladni(paths["fig4"], 20, 32, 8, 2 if quick else 3, 150, FIG_PATTERN)
    om4 = [float(v) for v in m4.Omega]
    if progress is not None:
        progress("Fig. 4 (Chladni, 20x20)")
    om5 = inplane_figure(paths["fig5"])
    if progress is not None:
        progress("Fig. 5 (in-plane, 16x16)")
    meshes = (2, 4, 8) if quick else (2, 4, 8, 16)
    kw = {"progress": progress} if progress is not None else {}
    conv = convergence_data(elements=tuple(elements), meshes=meshes, **kw)
    for bc in (b for b in CONVERGENCE_BCS if b in conv):  # a figure per boundary condition: readable
        paths[f"convergence_{bc}"] = out / f"convergence_{bc}.png"
        convergence_figure(paths[f"convergence_{bc}"], {bc: conv[bc]}, per_mode=True)
    if progress is not None:
        progress("convergence plot")
    fam = iguchi_family(m4)
    write_json(paths["json"], {
        "fig4_Omega": om4,
        "fig5_Omega": om5,
        "fig4_iguchi": [om4[k] for k in fam],
        "fig4_mesh": "20x20 diamond, dkt-spacar, FFFF",
        "fig5_mesh": "16x16 diamond, dkt-spacar, FFFF in-plane",
        "convergence": {bc: {el: v for el, v in d.items()} for bc, d in conv.items()},
        "convergence_meshes": list(meshes),
        "convergence_labels": {el: ELEMENT_LABELS.get(el, el) for d in conv.values() for el in d if el != "reference"},
    })
    return paths
