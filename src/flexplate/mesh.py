"""Plate meshes: frozen dataclasses of arrays with named node sets.

A mesh is planar: node coordinates ``(x, y)`` in the plate's own frame,
placed in space by an orthonormal ``frame`` (columns: the plate's x, y and
normal axes in global coordinates) and an ``origin``. Named node sets
(``x0``, ``y0``, ``x1``, ``y1`` for the edges x = 0, y = 0, x = a, y = b of
a rectangle) carry boundary conditions and loads by name.

Triangle patterns for structured rectangles (cell (i, j) has corners
``(x0, y0)`` at lower left and ``(x1, y1)`` at upper right)::

    "/"        diagonal (x0, y0)-(x1, y1) in every cell    |/|/|
    "\\"        diagonal (x0, y1)-(x1, y0) in every cell    |\\|\\|
    "diamond"  each diagonal perpendicular to the ray from the plate centre:
               the diagonals form the nested squares |x-a/2|/a + |y-b/2|/b = const
    "star"     each diagonal along the ray from the plate centre (mirror of
               "/" about both mid-lines)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from .errors import InputError, MeshError

PATTERNS = ("/", "\\", "diamond", "star")
#: the pattern of a generated triangle mesh when none is named: with dkt-batoz the
#: combination that converges at O(h^2) for every boundary condition (docs/elements.md#orders)
DEFAULT_PATTERN = "diamond"
_PATTERN_ALIASES = {"one-way": "/", "right": "/", "left": "\\", "one-way-back": "\\", "backslash": "\\"}


@dataclass(frozen=True, eq=False)
class Mesh:
    """A planar plate mesh.

    Parameters
    ----------
    nodes : (n_nodes, 2) array
        Node coordinates in the plate plane [m].
    cells : (n_cells, 3 or 4) int array
        Counter-clockwise connectivity (triangles or quadrilaterals).
    node_sets : mapping of str to int arrays
        Named node sets, e.g. the edges ``x0``, ``y0``, ``x1``, ``y1``.
    frame : (3, 3) array
        Orthonormal placement of the plate axes in space (columns).
    origin : (3,) array
        Position of the plate's (0, 0) in space [m].
    structured : (nx, ny) or None
        Cell counts when the mesh is a structured rectangle.
    pattern : str
        Triangle pattern name, or ``"quad"``, or ``"unstructured"``.
    """

    nodes: np.ndarray
    cells: np.ndarray
    node_sets: Mapping[str, np.ndarray] = field(default_factory=dict)
    frame: np.ndarray = field(default_factory=lambda: np.eye(3))
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    structured: tuple[int, int] | None = None
    pattern: str = "unstructured"
    #: coincident boundary node pairs (``slit_pairs``), found by the validation
    _slits: np.ndarray = field(init=False, repr=False, compare=False, default_factory=lambda: np.zeros((0, 2), int))

    def __post_init__(self):
        nodes = np.ascontiguousarray(self.nodes, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 2 or len(nodes) == 0:
            raise MeshError(f"nodes must be an (n, 2) array of plate coordinates, got shape {nodes.shape}")
        if not np.all(np.isfinite(nodes)):
            raise MeshError("nodes contain NaN or infinite coordinates")
        big = float(np.abs(nodes).max())
        if big > 1e100:
            raise MeshError(f"node coordinates up to {big:.3g} are not allowed; allowed: |x| <= 1e100 [m]")
        extent = float(np.ptp(nodes, axis=0).max())
        if not extent > 1e-100 * max(big, 1.0):
            raise MeshError(f"the mesh has no extent (all nodes within {extent:.3g} of each other); allowed: a "
                            "plate of positive size")
        raw = np.asarray(self.cells)
        if raw.dtype.kind == "f" and raw.size and not np.all(np.isfinite(raw) & (raw == np.round(raw))):
            bad = raw.ravel()[~(np.isfinite(raw.ravel()) & (raw.ravel() == np.round(raw.ravel())))][0]
            raise MeshError(f"cells hold the node index {float(bad)!r}, not an integer; allowed: integer node indices")
        try:
            cells = np.ascontiguousarray(raw, dtype=np.int64)
        except (TypeError, ValueError, OverflowError):
            raise MeshError("cells must be an integer connectivity array") from None
        if cells.ndim != 2 or cells.shape[1] not in (3, 4) or len(cells) == 0:
            raise MeshError(f"cells must be an (n, 3) or (n, 4) array, got shape {cells.shape}")
        if cells.min() < 0 or cells.max() >= len(nodes):
            raise MeshError(f"cells refer to node indices outside 0..{len(nodes) - 1}")
        frame = np.asarray(self.frame, dtype=float)
        if frame.shape != (3, 3) or not np.allclose(frame.T @ frame, np.eye(3), atol=1e-10) or np.linalg.det(frame) < 0:
            raise InputError("frame must be a proper rotation matrix (orthonormal columns, det = +1)")
        sets = {}
        for name, idx in dict(self.node_sets).items():
            idx = np.asarray(idx, dtype=np.int64)
            if idx.size and (idx.min() < 0 or idx.max() >= len(nodes)):
                raise MeshError(f"node set {name!r} refers to nodes outside 0..{len(nodes) - 1}")
            idx.setflags(write=False)
            sets[name] = idx
        for arr in (nodes, cells, frame):
            arr.setflags(write=False)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "frame", frame)
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=float).reshape(3))
        object.__setattr__(self, "node_sets", MappingProxyType(sets))
        self._check_cells()

    # -- validation -------------------------------------------------------
    def _check_cells(self):
        x = self.nodes[self.cells]  # (n, k, 2)
        k = self.cells.shape[1]
        if k == 3:
            area = 0.5 * _cross2(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
            corner = area[:, None]
        else:
            # every corner must turn left for a convex, counter-clockwise quad
            corner = np.stack(
                [0.5 * _cross2(x[:, (i + 1) % 4] - x[:, i], x[:, (i + 3) % 4] - x[:, i]) for i in range(4)], 1
            )
        scale = np.max(np.ptp(self.nodes, axis=0)) ** 2
        bad = np.nonzero(np.min(corner, axis=1) <= 1e-12 * scale)[0]
        if bad.size:
            c = bad[0]
            what = "zero-area" if abs(np.min(corner[c])) <= 1e-12 * scale else "inverted (clockwise)"
            raise MeshError(
                f"cell {c} (nodes {self.cells[c].tolist()}) is {what}: signed area {np.min(corner[c]):.3g}; "
                f"cells must be counter-clockwise with positive area ({bad.size} bad cell(s) in all)"
            )
        used = np.zeros(len(self.nodes), bool)
        used[self.cells.ravel()] = True
        if not used.all():
            raise MeshError(f"node {int(np.argmin(used))} is not used by any cell ({int((~used).sum())} unused nodes)")
        self._check_duplicate_nodes()
        self._check_edges()

    def _check_duplicate_nodes(self):
        """Nodes closer than 1e-12 times the mesh size: a slit (or crack) when both lie on boundary
        edges of one connected part and no cell edge joins them (kept, ``slit_pairs``); otherwise
        duplicates, refused: an unjoined seam between parts meshed apart, or a node inside."""
        tol = 1e-12 * float(np.max(np.ptp(self.nodes, axis=0)))
        pairs = close_pairs(self.nodes, tol)
        slits = np.zeros((0, 2), dtype=np.int64)
        if len(pairs):
            pairs = np.sort(pairs, axis=1)
            on_boundary = np.zeros(len(self.nodes), bool)
            on_boundary[boundary_edges(self.cells).ravel()] = True
            a, b = self.cells.ravel(), np.roll(self.cells, -1, axis=1).ravel()
            n = np.int64(len(self.nodes))
            joined = np.isin(pairs[:, 0] * n + pairs[:, 1], np.minimum(a, b) * n + np.maximum(a, b))
            part = _node_parts(self.cells, len(self.nodes))
            same = part[pairs[:, 0]] == part[pairs[:, 1]]
            ok = on_boundary[pairs[:, 0]] & on_boundary[pairs[:, 1]] & ~joined & same
            if not ok.all():
                k = int(np.argmin(ok))
                i, j = (int(v) for v in pairs[k])
                if joined[k]:
                    where = "an edge of a cell joins them"
                elif not (on_boundary[i] and on_boundary[j]):
                    where = "not both on the boundary"
                else:
                    where = "on two parts of the mesh that meet only there"
                raise MeshError(
                    f"nodes {i} and {j} are duplicates (distance {np.linalg.norm(self.nodes[i] - self.nodes[j]):.3g} "
                    f"<= 1e-12 x mesh size, {where}; {int((~ok).sum())} such pair(s) in all): merge them so that the "
                    "cells are joined (coincident nodes on two boundary edges are a slit, and allowed)")
            slits = pairs
        slits.setflags(write=False)
        object.__setattr__(self, "_slits", slits)

    @property
    def slit_pairs(self) -> np.ndarray:
        """``(k, 2)`` node pairs that coincide on the boundary without sharing a cell edge: the two
        faces of a slit or crack (not joined: the plate is cut there)."""
        return self._slits

    def _check_edges(self):
        """Every edge borders at most two cells, traversed in opposite directions (no overlap)."""
        k = self.cells.shape[1]
        n = np.int64(len(self.nodes))
        a, b = self.cells.ravel(), np.roll(self.cells, -1, axis=1).ravel()
        und = np.minimum(a, b) * n + np.maximum(a, b)  # one integer key per edge
        keys, inv, count = np.unique(und, return_inverse=True, return_counts=True)
        if count.max() > 2:
            e = int(np.argmax(count > 2))
            cells = np.nonzero(inv.ravel() == e)[0] // k
            raise MeshError(
                f"edge ({int(keys[e] // n)}, {int(keys[e] % n)}) is shared by {int(count[e])} cells {cells.tolist()}: "
                "a non-manifold mesh; a plate edge may border at most two cells"
            )
        directed = a * n + b
        dkeys, dcount = np.unique(directed, return_counts=True)
        if dcount.max() > 1:
            d = dkeys[np.argmax(dcount > 1)]
            cells = np.nonzero(directed == d)[0] // k
            raise MeshError(
                f"cells {cells.tolist()} both run along edge ({int(d // n)}, {int(d % n)}) in the same direction: "
                "the cells overlap (a folded mesh)"
            )

    def __repr__(self) -> str:
        a, b = self.size
        sets = ", ".join(list(self.node_sets)[:6]) + (", ..." if len(self.node_sets) > 6 else "")
        return (f"Mesh({self.n_nodes} nodes, {self.n_cells} {self.cell_type}s, {self.pattern}, {a:.6g} x {b:.6g} m, "
                f"node sets: {sets or 'none'})")

    # -- properties -------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.nodes)

    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return len(self.cells)

    @property
    def cell_type(self) -> str:
        """``"triangle"`` or ``"quad"``."""
        return "triangle" if self.cells.shape[1] == 3 else "quad"

    @property
    def size(self) -> tuple[float, float]:
        """Bounding-box lengths (a, b) in the plate plane [m]."""
        lo, hi = self.nodes.min(0), self.nodes.max(0)
        return float(hi[0] - lo[0]), float(hi[1] - lo[1])

    @property
    def points(self) -> np.ndarray:
        """Node positions in space, (n_nodes, 3) [m]."""
        return self.origin + self.nodes @ self.frame[:, :2].T

    def node_set(self, name: str) -> np.ndarray:
        """Nodes of a named set; unknown names are an error listing the known ones."""
        try:
            return self.node_sets[name]
        except KeyError:
            raise InputError(f"unknown node set {name!r}; this mesh has {sorted(self.node_sets)}") from None

    def placed(self, frame=None, origin=None) -> Mesh:
        """The same mesh placed with another frame and origin (a rigid motion)."""
        return Mesh(
            self.nodes,
            self.cells,
            dict(self.node_sets),
            np.eye(3) if frame is None else frame,
            np.zeros(3) if origin is None else origin,
            self.structured,
            self.pattern,
        )


def _cross2(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _check_counts(nx, ny):
    for name, n in (("nx", nx), ("ny", ny)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"{name} = {n!r} is not allowed; allowed: an integer >= 1")


def _rect_nodes(nx, ny, a, b):
    from .limits import check_mesh_size

    for name, v in (("a", a), ("b", b)):
        if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v) and 1e-30 <= v <= 1e30):
            raise InputError(f"plate size {name} = {v!r} is not allowed; allowed: a length, 1e-30 <= {name} <= 1e30 "
                             "[m]")
    if not 1e-6 <= a / b <= 1e6:
        raise InputError(f"plate size a / b = {a / b:.3g} is not allowed; allowed: 1e-6 <= a / b <= 1e6")
    check_mesh_size((nx + 1) * (ny + 1), nx * ny * 2, f"a {nx} x {ny} mesh")
    # exact fractions so that mid-lines and edges are hit exactly
    x = a * np.arange(nx + 1) / nx
    y = b * np.arange(ny + 1) / ny
    X, Y = np.meshgrid(x, y)
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    sets = {"x0": idx[:, 0], "x1": idx[:, -1], "y0": idx[0, :], "y1": idx[-1, :]}
    return nodes, idx, sets


def rectangle_quads(nx: int, ny: int | None = None, a: float = 1.0, b: float | None = None) -> Mesh:
    """Structured mesh of ``nx`` x ``ny`` quadrilaterals on [0, a] x [0, b]."""
    ny = nx if ny is None else ny
    b = a if b is None else b
    _check_counts(nx, ny)
    nodes, idx, sets = _rect_nodes(nx, ny, a, b)
    c = np.column_stack(
        [idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()]
    )
    return Mesh(nodes, c, sets, structured=(nx, ny), pattern="quad")


def rectangle_triangles(
    nx: int, ny: int | None = None, a: float = 1.0, b: float | None = None, pattern: str = DEFAULT_PATTERN
) -> Mesh:
    """Structured triangle mesh: each of ``nx`` x ``ny`` cells split by one diagonal.

    Parameters
    ----------
    pattern : str
        ``"/"``, ``"\\\\"``, ``"diamond"`` or ``"star"`` (see the module docstring).
    """
    ny = nx if ny is None else ny
    b = a if b is None else b
    _check_counts(nx, ny)
    pattern = _PATTERN_ALIASES.get(pattern, pattern)
    if pattern not in PATTERNS:
        raise InputError(f"pattern = {pattern!r} is not known; allowed: {', '.join(PATTERNS)}")
    nodes, idx, sets = _rect_nodes(nx, ny, a, b)
    n00, n10 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    n11, n01 = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    I, J = np.meshgrid(np.arange(nx), np.arange(ny))
    # signs of the cell centre relative to the plate centre (0 on a mid-line)
    sx = np.sign(2 * I.ravel() + 1 - nx)
    sy = np.sign(2 * J.ravel() + 1 - ny)
    if pattern == "/":
        slash = np.ones(nx * ny, bool)
    elif pattern == "\\":
        slash = np.zeros(nx * ny, bool)
    elif pattern == "diamond":
        slash = sx * sy < 0
    else:  # star
        slash = sx * sy >= 0
    t_slash = np.stack([np.column_stack([n00, n10, n11]), np.column_stack([n00, n11, n01])], 1)
    t_back = np.stack([np.column_stack([n00, n10, n01]), np.column_stack([n10, n11, n01])], 1)
    tri = np.where(slash[:, None, None], t_slash, t_back).reshape(-1, 3)
    return Mesh(nodes, tri, sets, structured=(nx, ny), pattern=pattern)


def from_arrays(nodes, cells, node_sets: Mapping[str, np.ndarray] | None = None, tol: float = 1e-9) -> Mesh:
    """A mesh from node and connectivity arrays.

    The bounding-box edges ``x0``, ``y0``, ``x1``, ``y1`` are added as node
    sets (nodes within ``tol`` times the plate size of the edge) unless given.
    """
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim == 2 and nodes.shape[1] == 3:
        if np.ptp(nodes[:, 2]) > tol * max(np.ptp(nodes[:, :2]), 1e-300):
            raise MeshError("nodes with 3 coordinates must lie in the plane z = const")
        nodes = nodes[:, :2]
    sets = dict(node_sets or {})
    if nodes.ndim == 2 and nodes.shape[1] == 2 and len(nodes):
        lo, hi = nodes.min(0), nodes.max(0)
        t = tol * max(np.ptp(nodes, axis=0).max(), 1e-300)
        for name, col, val in (("x0", 0, lo[0]), ("x1", 0, hi[0]), ("y0", 1, lo[1]), ("y1", 1, hi[1])):
            sets.setdefault(name, np.nonzero(np.abs(nodes[:, col] - val) <= t)[0])
    return Mesh(nodes, cells, sets)


#: a direction no structured grid is aligned with (the sweep's groups stay small)
_SWEEP = np.array([0.7548776662466927, 0.5698402909980532, 0.3239635045390787])
_SWEEP /= np.linalg.norm(_SWEEP)


def close_pairs(points, tol: float) -> np.ndarray:
    """Index pairs ``(i, j)``, ``i < j``, of points at most ``tol`` apart (Euclidean), ``(m, 2)``.

    A sweep along one direction: two points within ``tol`` are within ``tol`` along it, so each
    pair lies in a run of the sorted projections whose consecutive gaps are at most ``tol``; those
    runs are checked pairwise. Without ``scipy.spatial`` (a tenth of a second to import, more than
    the check of a mesh of thousands of nodes); a run of more than 64 points (an adversarial
    layout) is handed to its k-d tree.
    """
    pts = np.asarray(points, float)
    p = pts @ _SWEEP[: pts.shape[1]]
    order = np.argsort(p, kind="stable")
    gap = np.diff(p[order]) <= tol
    if not gap.any():
        return np.zeros((0, 2), dtype=np.int64)
    # runs of consecutive sorted points joined by small gaps
    edge = np.diff(np.concatenate([[0], gap.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1) + 1
    if (ends - starts).max() > 64:
        from scipy.spatial import cKDTree

        return np.asarray(cKDTree(pts).query_pairs(tol, output_type="ndarray"), dtype=np.int64).reshape(-1, 2)
    out = []
    for a, b in zip(starts, ends):
        idx = order[a:b]
        d = np.linalg.norm(pts[idx, None, :] - pts[None, idx, :], axis=-1)
        i, j = np.nonzero(np.triu(d <= tol, 1))
        out.append(np.sort(np.stack([idx[i], idx[j]], axis=1), axis=1))
    return np.concatenate(out).astype(np.int64)


def boundary_edges(cells) -> np.ndarray:
    """Edges (as node pairs, in cell order) that belong to exactly one cell."""
    cells = np.asarray(cells)
    d = np.stack([cells, np.roll(cells, -1, axis=1)], axis=2).reshape(-1, 2)
    _, inv, c = np.unique(np.sort(d, axis=1), axis=0, return_inverse=True, return_counts=True)
    return d[c[inv.ravel()] == 1]


def _node_parts(cells, n_nodes: int) -> np.ndarray:
    """The connected part (a label) of every node, through the cells' edges."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    a, b = np.asarray(cells).ravel(), np.roll(cells, -1, axis=1).ravel()
    graph = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n_nodes, n_nodes))
    return connected_components(graph, directed=False)[1]
