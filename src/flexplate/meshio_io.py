"""Mesh files: read and write plate meshes through meshio, generate meshes with gmsh.

meshio is a dependency; gmsh is optional (``pip install gmsh``) and imported only when
used: a missing one is a clear :class:`~flexplate.errors.InputError`.

Reading (:func:`read_mesh`) accepts every format meshio knows (Gmsh ``.msh``
2.2 and 4.1, VTK ``.vtk``/``.vtu``, XDMF, Abaqus ``.inp``, Nastran, Medit,
...) holding one planar surface mesh of linear triangles *or* linear
quadrilaterals:

- the plane may be any plane in space (it becomes the mesh's placement frame
  and origin; a mesh in ``z = const`` keeps the global axes);
- cells are oriented counter-clockwise about the plane's normal; a mesh whose
  cells are all clockwise is flipped as a whole, a cell turning against the
  others is an error (an inverted cell);
- named node sets come from Gmsh physical groups (line, point and surface
  elements with a physical tag: the nodes of the group's elements, named by
  ``$PhysicalNames``, else ``physical_<tag>``), from meshio ``point_sets`` and
  line ``cell_sets``, and from point-data arrays ``nodeset:<name>`` (what
  :func:`write_mesh` writes to formats without physical groups). The
  bounding-box edges ``x0``, ``y0``, ``x1``, ``y1`` (in the plane's frame)
  and ``boundary`` (nodes on edges of exactly one cell) are added unless the
  file names them.

Writing (:func:`write_mesh`) is atomic (temporary file in the same folder,
then ``os.replace``).

Generation (:func:`gmsh_mesh`): rectangle, circle, annulus and L-shape
triangle meshes of a given element size, with named node sets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError, MeshError
from .mesh import Mesh, boundary_edges

SURFACE_CELLS = ("triangle", "quad")
SET_CELLS = ("vertex", "line", "line3")
#: cell types that make a file unusable, with the reason
_UNSUPPORTED = {
    "triangle6": "quadratic triangles", "triangle7": "quadratic triangles", "quad8": "quadratic quadrilaterals",
    "quad9": "quadratic quadrilaterals", "polygon": "polygons",
}
_VOLUME = ("tetra", "tetra10", "hexahedron", "hexahedron20", "hexahedron27", "wedge", "wedge15", "pyramid", "pyramid13")
GMSH_SHAPES = ("rectangle", "circle", "annulus", "lshape")


def require_meshio():
    """The meshio module, or an InputError saying how to install it."""
    try:
        import meshio
    except ImportError:
        raise InputError(
            "mesh files and VTK/XDMF output need meshio (a dependency of flexplate that failed to import): "
            "pip install meshio"
        ) from None
    return meshio


def gmsh_available() -> bool:
    try:
        import gmsh  # noqa: F401
    except (ImportError, OSError):  # OSError: the wheel's shared library fails to load
        return False
    return True


# -- reading ---------------------------------------------------------------------
def read_mesh(path, file_format: str | None = None) -> Mesh:
    """Read a planar triangle or quadrilateral mesh file (any meshio format).

    ``file_format``: a meshio format name; default from the file extension
    (``.msh`` is tried as Gmsh first, then ANSYS).

    Raises
    ------
    InputError
        The file does not exist, its format is unknown, or meshio is missing.
    MeshError
        The file cannot be parsed (unreadable, truncated) or does not hold one
        valid planar mesh of linear triangles or quadrilaterals.
    """
    import contextlib
    import io

    from .io import check_readable

    path = check_readable(path, "mesh file")
    meshio = require_meshio()
    if file_format is None:
        formats, ext = [], ""
        for suffix in reversed(path.suffixes):
            ext = (suffix + ext).lower()
            formats += meshio.extension_to_filetypes.get(ext, [])
        formats.sort(key=lambda f: f != "gmsh")  # .msh: Gmsh before ANSYS
        if not formats:
            known = sorted(k for k in meshio.extension_to_filetypes if k.count(".") == 1)
            raise InputError(f"mesh file {str(path)!r}: unknown extension; allowed: {', '.join(known)}")
    else:
        formats = [file_format]
    first = None
    for fmt in formats:
        # meshio prints its failures and may call sys.exit: keep both inside
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                m = meshio.read(str(path), file_format=fmt)
        except (Exception, SystemExit) as exc:  # anything from ReadError to IndexError on truncated files
            if isinstance(exc, SystemExit):
                msg = " ".join(buf.getvalue().replace("Error:", "").split()) or "unreadable"
            else:
                msg = f"{type(exc).__name__}: " + (" ".join(str(exc).split()) or "unreadable")
            first = first or f"as {fmt}: {msg[:200]}"
            continue
        return mesh_from_meshio(m, str(path))
    raise MeshError(f"mesh file {str(path)!r} cannot be read ({first})")


def mesh_from_meshio(m, source: str = "mesh") -> Mesh:
    """A :class:`Mesh` from a ``meshio.Mesh`` (see the module docstring for the rules)."""
    points = np.asarray(m.points, dtype=float)
    if points.ndim != 2 or points.shape[1] not in (2, 3) or len(points) == 0:
        raise MeshError(f"{source}: no node coordinates (points of shape {points.shape})")
    if not np.all(np.isfinite(points)):
        raise MeshError(f"{source}: node coordinates contain NaN or infinite values")
    blocks = list(m.cells)
    types = sorted({b.type for b in blocks})
    vol = [t for t in types if t in _VOLUME]
    if vol:
        raise MeshError(f"{source}: holds volume cells ({', '.join(vol)}); a plate needs a surface mesh of triangles or quads")
    bad = [t for t in types if t in _UNSUPPORTED]
    if bad:
        raise MeshError(f"{source}: {_UNSUPPORTED[bad[0]]} ({bad[0]}) are not supported; allowed: linear triangles or quads")
    surf = [t for t in types if t in SURFACE_CELLS]
    if not surf:
        raise MeshError(f"{source}: no triangle or quad cells (cell types: {types or 'none'})")
    if len(surf) > 1:
        raise MeshError(f"{source}: mixes triangles and quads; one cell type per mesh is allowed")
    ctype = surf[0]
    cells = np.concatenate([np.asarray(b.data, dtype=np.int64) for b in blocks if b.type == ctype])
    if cells.min() < 0 or cells.max() >= len(points):
        raise MeshError(f"{source}: cells refer to node indices outside 0..{len(points) - 1}")

    sets = _node_sets(m, blocks, len(points))
    nodes2, frame, origin = _plane(points, source)
    cells = _orient(nodes2, cells, source)
    used = np.zeros(len(points), bool)
    used[cells.ravel()] = True
    if not used.all():
        i = int(np.argmin(used))
        raise MeshError(
            f"{source}: node {i} is not connected to any {ctype} cell ({int((~used).sum())} unconnected nodes)"
        )
    lo, hi = nodes2.min(0), nodes2.max(0)
    tol = 1e-9 * max(float(np.ptp(nodes2, axis=0).max()), 1e-300)
    for name, col, val in (("x0", 0, lo[0]), ("x1", 0, hi[0]), ("y0", 1, lo[1]), ("y1", 1, hi[1])):
        sets.setdefault(name, np.nonzero(np.abs(nodes2[:, col] - val) <= tol)[0])
    sets.setdefault("boundary", boundary_nodes(cells))
    return Mesh(nodes2, cells, sets, frame=frame, origin=origin)


def _node_sets(m, blocks, n_points) -> dict:
    """The named node sets of a ``meshio.Mesh``: ``{name: sorted node indices}``."""
    sets: dict[str, set] = {}
    # the sources are generators: the cell sets skip names taken so far, so each one must see
    # ``sets`` as filled by the sources before it
    for name, idx in _set_sources(m, blocks, n_points, sets):
        idx = np.asarray(idx, dtype=np.int64).ravel()
        if idx.size and (idx.min() < 0 or idx.max() >= n_points):
            raise MeshError(f"node set {name!r} refers to nodes outside 0..{n_points - 1}")
        sets.setdefault(str(name), set()).update(idx.tolist())
    return {k: np.array(sorted(v), dtype=np.int64) for k, v in sets.items()}


def _set_sources(m, blocks, n_points, taken):
    """``(name, node indices)`` of every node set source, in order of precedence."""
    yield from _physical_sets(m, blocks)
    yield from (getattr(m, "point_sets", None) or {}).items()
    yield from _cell_sets(m, blocks, taken)
    yield from _mask_sets(m, n_points)


def _physical_names(m) -> dict:
    """``{(dim, tag): name}`` of the Gmsh ``$PhysicalNames`` (dim -1: a name given without its dimension)."""
    names = {}
    for name, val in (getattr(m, "field_data", None) or {}).items():
        val = np.atleast_1d(np.asarray(val)).ravel()
        if len(val) >= 2:
            names[(int(val[1]), int(val[0]))] = name
        elif len(val) == 1:
            names.setdefault((-1, int(val[0])), name)
    return names


def _physical_sets(m, blocks):
    """``(name, element nodes)`` per Gmsh physical group and cell block."""
    names = _physical_names(m)
    dims = {"vertex": 0, "line": 1, "line3": 1, "triangle": 2, "quad": 2}
    phys = (getattr(m, "cell_data", None) or {}).get("gmsh:physical")
    if phys is None:
        return
    for b, tags in zip(blocks, phys):
        if b.type not in dims:
            continue
        tags = np.asarray(tags).ravel()
        data = np.asarray(b.data).reshape(len(tags), -1) if len(tags) else np.zeros((0, 1), int)
        for t in np.unique(tags):
            t = int(t)
            name = names.get((dims[b.type], t)) or names.get((-1, t)) or f"physical_{t}"
            yield name, data[tags == t]


def _cell_sets(m, blocks, taken):
    """``(name, element nodes)`` of the meshio cell sets on vertex and line blocks, but those
    named ``gmsh:...`` (meshio's copies of the physical groups) or in ``taken``."""
    for name, per_block in (getattr(m, "cell_sets", None) or {}).items():
        if str(name).startswith("gmsh:") or str(name) in taken:
            continue
        for b, idx in zip(blocks, per_block):
            if b.type in SET_CELLS and idx is not None and len(idx):
                yield name, np.asarray(b.data)[np.asarray(idx, dtype=np.int64)]


def _mask_sets(m, n_points):
    """``(name, nodes)`` of the point-data masks ``nodeset:<name>`` (what :func:`write_mesh` writes)."""
    for key, val in (getattr(m, "point_data", None) or {}).items():
        if str(key).startswith("nodeset:"):
            v = np.asarray(val).ravel()
            if len(v) == n_points:
                yield str(key)[len("nodeset:"):], np.nonzero(v)[0]


def _plane(points, source):
    """Plate coordinates (n, 2), frame and origin of a planar point cloud."""
    big = float(np.abs(points).max())
    if big > 1e100:
        raise MeshError(f"{source}: node coordinates up to {big:.3g}; allowed: |x| <= 1e100 [m]")
    if points.shape[1] == 2:
        return points.copy(), np.eye(3), np.zeros(3)
    size = max(float(np.ptp(points, axis=0).max()), 1e-300)
    if np.ptp(points[:, 2]) <= 1e-9 * size:
        z0 = float(points[:, 2].mean())
        return points[:, :2].copy(), np.eye(3), np.array([0.0, 0.0, z0])
    c = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - c, full_matrices=False)
    if s[2] > 1e-9 * size * np.sqrt(len(points)) or np.max(np.abs((points - c) @ vt[2])) > 1e-9 * size:
        raise MeshError(f"{source}: the nodes do not lie in one plane; a plate mesh must be planar")
    e1, n = vt[0], vt[2]
    e2 = np.cross(n, e1)
    frame = np.column_stack([e1, e2, n])
    return (points - c) @ frame[:, :2], frame, c


def _signed_area(nodes, cells):
    x = nodes[cells]
    nxt = np.roll(x, -1, axis=1)
    return 0.5 * np.sum(x[..., 0] * nxt[..., 1] - nxt[..., 0] * x[..., 1], axis=1)


def _orient(nodes, cells, source):
    area = _signed_area(nodes, cells)
    scale = float(np.max(np.ptp(nodes, axis=0))) ** 2
    tiny = np.abs(area) <= 1e-12 * scale
    if np.all(tiny):
        raise MeshError(f"{source}: every cell has zero area")
    pos, neg = int(np.sum(area > 0)), int(np.sum(area < 0))
    if neg > pos:
        cells = cells[:, ::-1].copy()
        area = -area
    against = np.nonzero((area < 0) & ~tiny)[0]
    if against.size:
        c = int(against[0])
        raise MeshError(
            f"{source}: cell {c} (nodes {cells[c].tolist()}) is inverted: it turns against the other cells "
            f"({against.size} inverted cell(s))"
        )
    return np.ascontiguousarray(cells)


def boundary_nodes(cells) -> np.ndarray:
    """Nodes on edges that belong to exactly one cell."""
    cells = np.asarray(cells)
    e = np.sort(np.stack([cells, np.roll(cells, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    u, c = np.unique(e, axis=0, return_counts=True)
    return np.unique(u[c == 1].ravel())


# -- writing -----------------------------------------------------------------------
def atomic_meshio_write(path, mesh_obj, file_format: str, **kwargs) -> Path:
    """``meshio.write`` to a temporary file in the target folder, then ``os.replace``. A VTU
    gets the mesh's ``field_data`` as VTK ``FieldData`` (meshio 5 leaves it out)."""
    meshio = require_meshio()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    from .io import atomic_target

    with atomic_target(path) as tmp:
        meshio.write(tmp, mesh_obj, file_format=file_format, **kwargs)
        if file_format == "vtu" and mesh_obj.field_data:
            _vtu_field_data(Path(tmp), mesh_obj.field_data)
        if file_format == "xdmf" and mesh_obj.field_data and kwargs.get("data_format") == "XML":
            _xdmf_field_data(Path(tmp), mesh_obj.field_data)
    return path


def _xdmf_field_data(path: Path, field_data: dict) -> None:
    """Append to the grid one ``<Attribute Center="Grid">`` per entry: XDMF's field data (ParaView's
    reader shows it as such; meshio's refuses it: ``read_xdmf_field_data`` takes it out first)."""
    from xml.sax.saxutils import quoteattr

    items = []
    for name, value in field_data.items():
        v = np.atleast_1d(np.asarray(value, float)).ravel()
        items.append(f'<Attribute Name={quoteattr(str(name))} AttributeType="Scalar" Center="Grid">'
                     f'<DataItem DataType="Float" Dimensions="{v.size}" Format="XML" Precision="8">'
                     f'{" ".join(repr(float(x)) for x in v)}</DataItem></Attribute>')
    text = path.read_text()
    k = text.rfind("</Grid>")
    path.write_text(text[:k] + "".join(items) + text[k:])


def split_xdmf_field_data(text: str) -> tuple[str, dict]:
    """The XDMF text without its grid-centred attributes, and those as ``{name: array}``."""
    import re

    fields = {}
    pattern = re.compile(r'<Attribute Name="([^"]*)" AttributeType="Scalar" Center="Grid">'
                         r'<DataItem[^>]*>([^<]*)</DataItem></Attribute>')
    for name, values in pattern.findall(text):
        try:
            fields[name] = np.array([float(x) for x in values.split()])
        except ValueError:
            continue
    return pattern.sub("", text), fields


def _vtu_field_data(path: Path, field_data: dict) -> None:
    """Insert ``<FieldData>`` (one Float64 array per entry, ASCII) before the grid's piece."""
    from xml.sax.saxutils import quoteattr

    arrays = []
    for name, value in field_data.items():
        v = np.atleast_1d(np.asarray(value, float)).ravel()
        arrays.append(f'<DataArray type="Float64" Name={quoteattr(str(name))} NumberOfTuples="{v.size}" '
                      f'format="ascii">{" ".join(repr(float(x)) for x in v)}</DataArray>')
    text = path.read_text()
    text = text.replace("<Piece ", "<FieldData>\n" + "\n".join(arrays) + "\n</FieldData>\n<Piece ", 1)
    path.write_text(text)


def _format_of(path: Path, file_format):
    if file_format:
        return file_format
    suffix = "".join(path.suffixes[-2:]) if path.name.endswith(".gz") else path.suffix
    fmt = {".msh": "gmsh22", ".vtu": "vtu", ".vtk": "vtk", ".xdmf": "xdmf", ".xmf": "xdmf", ".inp": "abaqus",
           ".mesh": "medit", ".obj": "obj", ".ply": "ply", ".stl": "stl", ".off": "off"}.get(suffix.lower())
    if fmt is None:
        raise InputError(f"cannot tell the mesh format of {str(path)!r}; give file_format (a meshio format name)")
    return fmt


def write_mesh(mesh: Mesh, path, file_format: str | None = None) -> Path:
    """Write ``mesh`` with its node sets, atomically.

    Gmsh (``.msh``, written as ASCII 2.2): the cells as physical surface
    ``plate``; each node set as a physical group of boundary line elements
    when its nodes are exactly covered by boundary edges, else of point
    elements. Other formats: each node set as a point-data mask
    ``nodeset:<name>``. Points are written in space (``mesh.points``).
    """
    meshio = require_meshio()
    path = Path(path)
    fmt = _format_of(path, file_format)
    ctype = mesh.cell_type
    if fmt.startswith("gmsh"):
        blocks = [(ctype, np.asarray(mesh.cells))]
        phys = [np.full(mesh.n_cells, 1, dtype=np.int64)]
        field_data = {"plate": np.array([1, 2])}
        edges = boundary_edges(mesh.cells)
        for k, (name, idx) in enumerate(sorted(mesh.node_sets.items()), start=2):
            idx = np.asarray(idx)
            if idx.size == 0:
                continue
            inset = np.isin(edges, idx).all(axis=1)
            lines = edges[inset]
            if lines.size and np.array_equal(np.unique(lines), np.unique(idx)):
                blocks.append(("line", lines))
                phys.append(np.full(len(lines), k, dtype=np.int64))
                field_data[name] = np.array([k, 1])
            else:
                blocks.append(("vertex", idx.reshape(-1, 1)))
                phys.append(np.full(len(idx), k, dtype=np.int64))
                field_data[name] = np.array([k, 0])
        m = meshio.Mesh(
            mesh.points, blocks,
            cell_data={"gmsh:physical": phys, "gmsh:geometrical": [p.copy() for p in phys]},
            field_data=field_data,
        )
        kwargs: dict[str, bool | str] = {"binary": False} if fmt == "gmsh22" else {}
        return atomic_meshio_write(path, m, fmt, **kwargs)
    point_data = {}
    for name, idx in mesh.node_sets.items():
        mask = np.zeros(mesh.n_nodes, dtype=np.int32)
        mask[np.asarray(idx)] = 1
        point_data[f"nodeset:{name}"] = mask
    m = meshio.Mesh(mesh.points, [(ctype, np.asarray(mesh.cells))], point_data=point_data)
    kwargs = {"data_format": "XML"} if fmt == "xdmf" else {}
    return atomic_meshio_write(path, m, fmt, **kwargs)


# -- generation with gmsh ------------------------------------------------------------
def _require_gmsh():
    try:
        import gmsh
    except (ImportError, OSError):
        raise InputError("generating meshes needs the optional package gmsh: pip install gmsh (the extra: "
                         "pip install 'flexplate[gmsh]', from a clone pip install '.[gmsh]')") from None
    return gmsh


def gmsh_mesh(shape: str, size: float, *, a: float = 1.0, b: float | None = None, radius: float = 1.0,
              inner_radius: float = 0.5, path=None) -> Mesh:
    """A triangle mesh of a simple shape generated by gmsh, element size ``size``.

    Shapes and their node sets (besides ``x0``/``y0``/``x1``/``y1`` of the
    bounding box and ``boundary``):

    - ``"rectangle"``: ``[0, a] x [0, b]``;
    - ``"circle"``: the disk of ``radius`` about the origin;
    - ``"annulus"``: ``inner_radius <= r <= radius``, sets ``outer`` and ``inner``;
    - ``"lshape"``: ``[0, a]^2`` minus ``(a/2, a]^2`` (``b`` ignored).

    ``path``: also write the mesh as gmsh wrote it (``.msh``), atomically.
    """
    b = a if b is None else b
    _check_gmsh_arguments(shape, size, a, b, radius, inner_radius)
    gmsh = _require_gmsh()
    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(f"flexplate-{shape}")
        s = _gmsh_surface(gmsh.model.occ, shape, a, b, radius, inner_radius)
        gmsh.model.occ.synchronize()
        groups = _gmsh_curve_groups(gmsh, s, shape, a, b, radius, inner_radius)
        gmsh.model.addPhysicalGroup(2, [s], name="plate")
        for name, cs in groups.items():
            if cs:
                gmsh.model.addPhysicalGroup(1, cs, name=name)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        pts, cells, sets = _gmsh_nodes_cells_sets(gmsh, shape)
        if path is not None:
            from .io import atomic_target

            with atomic_target(path, suffix=".msh") as tmp:
                gmsh.write(tmp)
        gmsh.model.remove()
    finally:
        if own:
            gmsh.finalize()
    return _plate_of_gmsh(pts, cells, sets, shape)


def _check_gmsh_arguments(shape, size, a, b, radius, inner_radius) -> None:
    """Raise an InputError for an unknown shape or a length that is not allowed."""
    if shape not in GMSH_SHAPES:
        raise InputError(f"shape = {shape!r} is not known; allowed: {', '.join(GMSH_SHAPES)}")
    for name, v in (("size", size), ("a", a), ("b", b), ("radius", radius), ("inner_radius", inner_radius)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise InputError(f"{name} = {v!r} is not allowed; allowed: a length > 0")
    if shape == "annulus" and inner_radius >= radius:
        raise InputError(f"inner_radius = {inner_radius!r} is not allowed; allowed: 0 < inner_radius < radius = {radius!r}")


def _gmsh_surface(occ, shape, a, b, radius, inner_radius) -> int:
    """The tag of the shape's surface, built with gmsh's OpenCASCADE kernel (not yet synchronized)."""
    if shape == "rectangle":
        return occ.addRectangle(0, 0, 0, a, b)
    if shape == "circle":
        return occ.addDisk(0, 0, 0, radius, radius)
    if shape == "annulus":
        out, _ = occ.cut([(2, occ.addDisk(0, 0, 0, radius, radius))], [(2, occ.addDisk(0, 0, 0, inner_radius, inner_radius))])
    else:
        out, _ = occ.cut([(2, occ.addRectangle(0, 0, 0, a, a))], [(2, occ.addRectangle(a / 2, a / 2, 0, a, a))])
    return out[0][1]


def _gmsh_curve_groups(gmsh, s, shape, a, b, radius, inner_radius) -> dict:
    """``{name: boundary curve tags}`` of surface ``s``: ``boundary``, and the straight edges
    (rectangle, L-shape) or the two circles (annulus)."""
    curves = [t for _, t in gmsh.model.getBoundary([(2, s)], oriented=False)]
    groups = {"boundary": curves}
    ext = max(a, b, 2 * radius)
    tol = 1e-9 * ext
    if shape in ("rectangle", "lshape"):
        bb = {c: gmsh.model.getBoundingBox(1, c) for c in curves}
        hi_x, hi_y = (a, b) if shape == "rectangle" else (a, a)
        groups["x0"] = [c for c, v in bb.items() if abs(v[0]) < tol and abs(v[3]) < tol]
        groups["y0"] = [c for c, v in bb.items() if abs(v[1]) < tol and abs(v[4]) < tol]
        groups["x1"] = [c for c, v in bb.items() if abs(v[0] - hi_x) < tol and abs(v[3] - hi_x) < tol]
        groups["y1"] = [c for c, v in bb.items() if abs(v[1] - hi_y) < tol and abs(v[4] - hi_y) < tol]
    if shape == "annulus":
        bb = {c: gmsh.model.getBoundingBox(1, c) for c in curves}
        groups["outer"] = [c for c, v in bb.items() if v[3] - v[0] > 2 * (radius + inner_radius) / 2]
        groups["inner"] = [c for c in curves if c not in groups["outer"]]
    return groups


def _gmsh_nodes_cells_sets(gmsh, shape):
    """The generated mesh: node coordinates (n, 3), triangles (indices into them) and
    ``{physical line group: sorted node indices}``."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    pts = np.asarray(coords).reshape(-1, 3)
    index = {int(t): i for i, t in enumerate(tags)}
    etypes, _, enodes = gmsh.model.mesh.getElements(2)
    tri = [np.asarray(n, dtype=np.int64).reshape(-1, 3) for et, n in zip(etypes, enodes) if et == 2]
    if not tri:
        raise MeshError(f"gmsh produced no triangles for the {shape}")
    cells = np.vectorize(index.__getitem__)(np.concatenate(tri))
    sets = {}
    for dim, tag in gmsh.model.getPhysicalGroups(1):
        name = gmsh.model.getPhysicalName(dim, tag)
        ntags, _ = gmsh.model.mesh.getNodesForPhysicalGroup(dim, tag)
        sets[name] = np.array(sorted(index[int(t)] for t in ntags), dtype=np.int64)
    return pts, cells, sets


def _plate_of_gmsh(pts, cells, sets, shape) -> Mesh:
    """The :class:`Mesh` of gmsh's nodes, triangles and node sets: oriented cells, bounding-box sets added."""
    # keep only the nodes of the triangles (gmsh numbers every node it made)
    used = np.unique(cells)
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    sets = {k: remap[v][remap[v] >= 0] for k, v in sets.items()}
    nodes = pts[used, :2]
    cells = _orient(nodes, remap[cells], f"gmsh {shape}")
    lo, hi = nodes.min(0), nodes.max(0)
    tol = 1e-9 * float(np.ptp(nodes, axis=0).max())
    for name, col, val in (("x0", 0, lo[0]), ("x1", 0, hi[0]), ("y0", 1, lo[1]), ("y1", 1, hi[1])):
        sets.setdefault(name, np.nonzero(np.abs(nodes[:, col] - val) <= tol)[0])
    return Mesh(nodes, cells, sets, pattern=f"gmsh-{shape}")
