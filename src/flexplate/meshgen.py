"""Triangle mesh generators beyond the paper's structured patterns.

Every generator returns a :class:`flexplate.mesh.Mesh` with counter-clockwise
cells and a node set ``"boundary"``; rectangles also carry ``x0``, ``y0``,
``x1``, ``y1``.

* :func:`structured_triangles` -- the patterns of
  :func:`flexplate.mesh.rectangle_triangles` (``"/"``, ``"\\\\"``,
  ``"diamond"``, ``"star"``) plus::

      "unionjack"    diagonal "/" in cell (i, j) when i + j is even, "\\" otherwise:
                     every 2 x 2 block is a union jack (diagonals meet at its centre)
      "herringbone"  diagonal "/" in even columns i, "\\" in odd ones

* :func:`perturbed` -- a mesh with its interior nodes moved randomly (seeded)
  by up to a fraction of the element size;
* :func:`delaunay_rectangle` -- an unstructured Delaunay mesh of a rectangle
  (boundary points at spacing h, jittered hexagonal interior points, seeded,
  minimum-angle checked);
* :func:`disk` -- a circular plate: rings of nodes, Delaunay, boundary nodes
  exactly on the circle;
* :func:`quarter_plate_with_hole` -- a quarter of a strip with a central circular hole,
  graded towards the hole (the stress concentration benchmark).

:func:`node_set_dofs` turns a node set and coordinate names into the
``extra_fixed`` tuple of :class:`flexplate.model.Model` (e.g. the clamped
edge of the disk).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from .errors import InputError, MeshError
from .mesh import PATTERNS, Mesh, rectangle_triangles

EXTRA_PATTERNS = ("unionjack", "herringbone")
ALL_PATTERNS = PATTERNS + EXTRA_PATTERNS


def _boundary_of_rectangle(sets):
    return np.unique(np.concatenate([sets[k] for k in ("x0", "y0", "x1", "y1")]))


def _with_sets(mesh: Mesh, extra: dict) -> Mesh:
    sets = dict(mesh.node_sets)
    sets.update(extra)
    return Mesh(mesh.nodes, mesh.cells, sets, mesh.frame, mesh.origin, mesh.structured, mesh.pattern)


def structured_triangles(
    nx: int, ny: int | None = None, a: float = 1.0, b: float | None = None, pattern: str = "/"
) -> Mesh:
    """Structured rectangle mesh, any of :data:`ALL_PATTERNS`, with node set ``"boundary"``."""
    ny = nx if ny is None else ny
    b = a if b is None else b
    if pattern not in EXTRA_PATTERNS:
        m = rectangle_triangles(nx, ny, a, b, pattern)
        return _with_sets(m, {"boundary": _boundary_of_rectangle(m.node_sets)})
    base = rectangle_triangles(nx, ny, a, b, "/")  # validates the counts and sizes
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    n00, n10 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    n11, n01 = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    grid_i, grid_j = np.meshgrid(np.arange(nx), np.arange(ny))
    I, J = grid_i.ravel(), grid_j.ravel()
    slash = (I + J) % 2 == 0 if pattern == "unionjack" else I % 2 == 0
    t_slash = np.stack([np.column_stack([n00, n10, n11]), np.column_stack([n00, n11, n01])], 1)
    t_back = np.stack([np.column_stack([n00, n10, n01]), np.column_stack([n10, n11, n01])], 1)
    tri = np.where(slash[:, None, None], t_slash, t_back).reshape(-1, 3)
    sets = dict(base.node_sets)
    sets["boundary"] = _boundary_of_rectangle(sets)
    return Mesh(base.nodes, tri, sets, structured=(nx, ny), pattern=pattern)


def min_angle(mesh: Mesh) -> float:
    """Smallest interior angle of the mesh's triangles [degrees]."""
    P = mesh.nodes[mesh.cells]
    out = np.inf
    for i in range(3):
        u = P[:, (i + 1) % 3] - P[:, i]
        v = P[:, (i + 2) % 3] - P[:, i]
        c = np.einsum("ni,ni->n", u, v) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        out = min(out, float(np.degrees(np.arccos(np.clip(c, -1, 1))).min()))
    return out


def element_size(mesh: Mesh) -> float:
    """Mean edge length of the mesh [m]."""
    P = mesh.nodes[mesh.cells]
    return float(np.mean(np.linalg.norm(P - P[:, [1, 2, 0]], axis=2)))


def perturbed(mesh: Mesh, fraction: float = 0.2, seed: int = 0, h: float | None = None) -> Mesh:
    """The mesh with every node not in ``"boundary"`` moved randomly.

    Each interior node moves by a vector drawn uniformly from the disk of
    radius ``fraction * h`` (``h``: the cell size ``a / nx`` of a structured
    mesh, else the shortest edge). ``fraction <= 0.3`` keeps structured
    right-triangle meshes valid. The result is unstructured (``structured``
    is None, ``pattern = "perturbed-<pattern>"``).
    """
    if not (0.0 <= fraction < 0.5):
        raise InputError(f"fraction = {fraction!r} is not allowed; allowed: 0 <= fraction < 0.5")
    if "boundary" not in mesh.node_sets:
        raise InputError("perturbed() needs the node set 'boundary' (use the generators of this module)")
    if h is None:
        if mesh.structured is not None:
            h = min(mesh.size[0] / mesh.structured[0], mesh.size[1] / mesh.structured[1])
        else:
            P = mesh.nodes[mesh.cells]
            h = float(np.linalg.norm(P - P[:, [1, 2, 0]], axis=2).min())
    rng = np.random.default_rng(seed)
    inner = np.setdiff1d(np.arange(mesh.n_nodes), mesh.node_set("boundary"))
    r = fraction * h * np.sqrt(rng.uniform(size=len(inner)))
    t = rng.uniform(0, 2 * np.pi, size=len(inner))
    nodes = np.array(mesh.nodes)
    nodes[inner] += np.column_stack([r * np.cos(t), r * np.sin(t)])
    return Mesh(nodes, mesh.cells, dict(mesh.node_sets), mesh.frame, mesh.origin, None, f"perturbed-{mesh.pattern}")


def _delaunay_cells(points: np.ndarray, h: float) -> np.ndarray:
    tri = Delaunay(points).simplices
    P = points[tri]
    area = 0.5 * ((P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1]) - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0]))
    keep = np.abs(area) > 1e-10 * h * h  # drop degenerate hull slivers of collinear boundary points
    tri, area = tri[keep], area[keep]
    tri[area < 0] = tri[area < 0][:, [0, 2, 1]]
    return tri


def delaunay_rectangle(
    n: int,
    a: float = 1.0,
    b: float | None = None,
    jitter: float = 0.2,
    seed: int = 0,
    min_angle_deg: float = 18.0,
    tries: int = 20,
) -> Mesh:
    """Unstructured Delaunay triangulation of ``[0, a] x [0, b]``, element size ``h = a / n``.

    Boundary points are equally spaced (``n`` segments along x, ``round(n b / a)``
    along y). Interior points form a hexagonal lattice, rows ``h sqrt(3)/2``
    apart with alternate rows offset by ``h/2``, each moved randomly within
    ``jitter * h`` (seeded). The triangulation is rejected and re-drawn (next
    seed, at most ``tries`` times) while its smallest angle is below
    ``min_angle_deg``.
    """
    b = a if b is None else b
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise InputError(f"n = {n!r} is not allowed; allowed: an integer >= 2")
    h = a / n
    ny = max(2, int(round(n * b / a)))
    xs, ys = a * np.arange(n + 1) / n, b * np.arange(ny + 1) / ny
    bnd = np.vstack(
        [
            np.column_stack([xs, np.zeros_like(xs)]),
            np.column_stack([xs, np.full_like(xs, b)]),
            np.column_stack([np.zeros(ny - 1), ys[1:-1]]),
            np.column_stack([np.full(ny - 1, a), ys[1:-1]]),
        ]
    )
    rows = max(2, int(round(b / (h * np.sqrt(3) / 2))))
    lattice_rows = []
    for j in range(1, rows):
        y = b * j / rows
        if j % 2:
            x = a * (np.arange(n) + 0.5) / n
        else:
            x = a * np.arange(1, n) / n
        lattice_rows.append(np.column_stack([x, np.full_like(x, y)]))
    lattice = np.vstack(lattice_rows)
    for k in range(tries):
        rng = np.random.default_rng(seed + k)
        r = jitter * h * np.sqrt(rng.uniform(size=len(lattice)))
        t = rng.uniform(0, 2 * np.pi, size=len(lattice))
        inner = lattice + np.column_stack([r * np.cos(t), r * np.sin(t)])
        inner[:, 0] = np.clip(inner[:, 0], 0.35 * h, a - 0.35 * h)
        inner[:, 1] = np.clip(inner[:, 1], 0.35 * h, b - 0.35 * h)
        pts = np.vstack([bnd, inner])
        cells = _delaunay_cells(pts, h)
        nb = len(bnd)
        tol = 1e-9 * max(a, b)
        sets = {
            "x0": np.nonzero(np.abs(pts[:nb, 0]) <= tol)[0],
            "x1": np.nonzero(np.abs(pts[:nb, 0] - a) <= tol)[0],
            "y0": np.nonzero(np.abs(pts[:nb, 1]) <= tol)[0],
            "y1": np.nonzero(np.abs(pts[:nb, 1] - b) <= tol)[0],
            "boundary": np.arange(nb),
        }
        mesh = Mesh(pts, cells, sets, pattern="delaunay")
        if min_angle(mesh) >= min_angle_deg:
            return mesh
    raise MeshError(f"no Delaunay mesh with smallest angle >= {min_angle_deg} degrees in {tries} draws")


def disk(n_rings: int, radius: float = 1.0, jitter: float = 0.15, seed: int = 0, min_angle_deg: float = 20.0) -> Mesh:
    """Delaunay mesh of the disk of ``radius`` centred at the origin, element size ``radius / n_rings``.

    Node rings at radii ``k R / n`` (k = 1..n) with ``6 k`` nodes each and a
    random angular offset per ring (seeded), plus the centre; interior
    nodes are further moved within ``jitter`` times the element size.
    Boundary nodes lie exactly on the circle (node set ``"boundary"``, in
    angular order).
    """
    if isinstance(n_rings, bool) or not isinstance(n_rings, (int, np.integer)) or n_rings < 1:
        raise InputError(f"n_rings = {n_rings!r} is not allowed; allowed: an integer >= 1")
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius = {radius!r} is not allowed; allowed: a length > 0")
    h = radius / n_rings
    rng = np.random.default_rng(seed)
    rings = [np.zeros((1, 2))]
    for k in range(1, n_rings + 1):
        m = 6 * k
        off = 0.0 if k == n_rings else rng.uniform(0, 2 * np.pi / m)
        t = off + 2 * np.pi * np.arange(m) / m
        rings.append(radius * k / n_rings * np.column_stack([np.cos(t), np.sin(t)]))
    pts = np.vstack(rings)
    nb = 6 * n_rings
    bnd = np.arange(len(pts) - nb, len(pts))
    inner = np.arange(1, len(pts) - nb)
    if jitter > 0 and len(inner):
        r = jitter * h * np.sqrt(rng.uniform(size=len(inner)))
        t = rng.uniform(0, 2 * np.pi, size=len(inner))
        pts[inner] += np.column_stack([r * np.cos(t), r * np.sin(t)])
    cells = _delaunay_cells(pts, h)
    mesh = Mesh(pts, cells, {"boundary": bnd}, pattern="disk")
    if min_angle(mesh) < min_angle_deg:
        raise MeshError(f"disk mesh has smallest angle {min_angle(mesh):.1f} < {min_angle_deg} degrees; lower jitter")
    return mesh


def quarter_plate_with_hole(n: int, radius: float = 0.5, half_width: float = 1.0, half_length: float = 4.0) -> Mesh:
    """The quarter ``[0, L] x [0, W]`` of a strip ``2L x 2W`` with a central circular hole of
    ``radius`` (the symmetry planes x = 0 and y = 0 are edges of the mesh), Delaunay.

    ``n`` cells along the hole's quarter circle; the cells grow with the distance from the
    centre (size ``h0 sqrt(rho / radius)``, ``h0 = radius pi / (2 n)``) on rings up to
    ``half_width``, then a square grid. Node sets: ``hole`` (in angular order), ``x0``, ``y0``
    (the symmetry edges), ``x1`` (the far end, in y order), ``y1`` (the strip's free side).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise InputError(f"n = {n!r} is not allowed; allowed: an integer >= 2")
    a, W, L = float(radius), float(half_width), float(half_length)
    if not (0 < a < W <= L and np.isfinite(L)):
        raise InputError(f"radius = {radius!r}, half_width = {half_width!r}, half_length = {half_length!r} are not "
                         "allowed; allowed: 0 < radius < half_width <= half_length")
    h0 = a * np.pi / 2 / n
    rings, rho = [], a
    while rho < W - 1e-9 * W:
        t = np.linspace(0, np.pi / 2, max(int(np.ceil(rho * np.pi / 2 / (h0 * np.sqrt(rho / a)))), 2) + 1)
        rings.append(rho * np.column_stack([np.cos(t), np.sin(t)]))
        rho += h0 * np.sqrt(rho / a)
    hf = h0 * np.sqrt(W / a)
    X, Y = np.meshgrid(np.linspace(0, L, int(np.ceil(L / hf)) + 1), np.linspace(0, W, int(np.ceil(W / hf)) + 1),
                       indexing="ij")
    grid = np.column_stack([X.ravel(), Y.ravel()])
    pts = np.vstack(rings + [grid[np.hypot(grid[:, 0], grid[:, 1]) > rho - 0.5 * hf]])
    tri = _delaunay_cells(pts, h0)
    c = pts[tri].mean(axis=1)
    tri = tri[np.hypot(c[:, 0], c[:, 1]) > a]  # the hole
    used = np.unique(tri)
    index = np.full(len(pts), -1)
    index[used] = np.arange(len(used))
    pts, tri = pts[used], index[tri]
    tol = 1e-9 * L

    def on(col, val):
        return np.flatnonzero(np.abs(pts[:, col] - val) < tol)

    hole = np.flatnonzero(np.abs(np.hypot(pts[:, 0], pts[:, 1]) - a) < tol)
    x1 = on(0, L)
    sets = {"hole": hole[np.argsort(np.arctan2(pts[hole, 1], pts[hole, 0]))], "x0": on(0, 0.0), "y0": on(1, 0.0),
            "x1": x1[np.argsort(pts[x1, 1])], "y1": on(1, W)}
    sets["boundary"] = np.unique(np.concatenate(list(sets.values())))
    return Mesh(pts, tri, sets, pattern="plate-with-hole")


def slit_annulus(n_radial: int, n_theta: int, inner: float = 6.0, outer: float = 10.0) -> Mesh:
    """The annulus ``inner <= r <= outer`` cut open along the ray theta = 0: a slit whose two
    faces coincide but are not joined (the slit annular plate of Sze, Liu and Lo 2004 with the
    defaults, radii 6 and 10).

    A polar grid of ``n_radial x n_theta`` cells, each split along its diagonal from (r_i,
    theta_j) to (r_i+1, theta_j+1) into two triangles. Node sets: ``inner``, ``outer`` (in
    angular order), ``slit_start`` (theta = 0) and ``slit_end`` (theta = 2 pi), each from the
    inner radius out, and ``boundary``. ``Mesh.slit_pairs`` are the pairs of the slit's faces.
    """
    for name, v, least in (("n_radial", n_radial, 1), ("n_theta", n_theta, 3)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < least:
            raise InputError(f"{name} = {v!r} is not allowed; allowed: an integer >= {least}")
    if not (np.isfinite(outer) and 0 < inner < outer):
        raise InputError(f"inner = {inner!r}, outer = {outer!r} are not allowed; allowed: 0 < inner < outer")
    r = np.linspace(inner, outer, n_radial + 1)
    t = np.linspace(0.0, 2 * np.pi, n_theta + 1)
    R, T = np.meshgrid(r, t, indexing="ij")  # node (i, j) = i (n_theta + 1) + j
    pts = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    pts[np.isclose(T.ravel(), 2 * np.pi), 1] = -0.0  # the end face exactly on the ray, as the start
    m = n_theta + 1
    i, j = np.meshgrid(np.arange(n_radial), np.arange(n_theta), indexing="ij")
    a, b = (i * m + j).ravel(), ((i + 1) * m + j).ravel()
    c, d = b + 1, a + 1
    cells = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    node = np.arange(len(pts)).reshape(n_radial + 1, m)
    sets = {"inner": node[0], "outer": node[-1], "slit_start": node[:, 0], "slit_end": node[:, -1]}
    sets["boundary"] = np.unique(np.concatenate(list(sets.values())))
    return Mesh(pts, cells, sets, pattern="slit-annulus")


def node_set_dofs(mesh: Mesh, name: str, dof_names) -> tuple:
    """``((node, dof), ...)`` for every node of a set: the ``extra_fixed`` of a Model.

    Example: a clamped disk in the transverse sub-problem of the triangles,
    ``Model(mesh, el, sec, "FFFF", "transverse", extra_fixed=node_set_dofs(mesh, "boundary", ("z", "rx", "ry")))``
    (``x``, ``y`` and the drilling ``rz`` are already fixed by the sub-problem).
    """
    return tuple((int(i), d) for i in mesh.node_set(name) for d in dof_names)
