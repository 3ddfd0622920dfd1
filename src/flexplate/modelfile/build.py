"""Building a validated spec: the mesh, the loads and the model, with the model-level checks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..elements.base import Loadable, NodeRotations, require
from ..errors import ElementMeshError, FlexplateError, InputError
from .checks import _check_loads, _check_output_packages
from .document import check_document
from .schema import ModelSpec
from .source import ModelFileError, parse, parse_text


# -- building (still before any computation) ------------------------------------------------
def _mesh(spec: ModelSpec):
    from ..errors import MeshError

    src, kind = spec.source, spec.geometry["type"]
    try:
        if kind == "rectangle":
            return _rectangle_mesh(spec)
        if kind == "mesh":
            return _file_mesh(spec)
        if kind == "slit_annulus":
            return _slit_annulus_mesh(spec)
        return _generated_mesh(spec)
    except ModelFileError:
        raise
    except (FlexplateError, MeshError) as exc:
        raise src.error("geometry", str(exc)) from None


def _rectangle_mesh(spec: ModelSpec):
    """The structured mesh of a rectangle: quadrilaterals for the element's cells, else triangles."""
    from .. import meshgen
    from ..limits import check_mesh_size
    from ..mesh import rectangle_quads

    src, g = spec.source, spec.geometry
    nx = g["nx"]
    ny = g["ny"] or nx
    try:
        check_mesh_size((nx + 1) * (ny + 1), 2 * nx * ny, f"nx * ny = {nx * ny} cells")
    except InputError as exc:
        raise src.error("geometry.nx", str(exc)) from None
    cell = "triangle"
    if spec.element:
        from ..elements.base import element_class

        cell = element_class(spec.element).cell_type
    if cell == "quad":
        if g["pattern"] is not None:
            raise src.error("geometry.pattern", f"element {spec.element!r} uses quadrilaterals; a triangle "
                            "pattern is not allowed here")
        return rectangle_quads(nx, ny, g["a"], g["b"])
    from ..mesh import DEFAULT_PATTERN

    return meshgen.structured_triangles(nx, ny, g["a"], g["b"], g["pattern"] or DEFAULT_PATTERN)


def _slit_annulus_mesh(spec: ModelSpec):
    """``meshgen.slit_annulus``: the annulus cut along theta = 0 (Sze's slit plate by default)."""
    from .. import meshgen
    from ..limits import check_mesh_size

    src, g = spec.source, spec.geometry
    if g["inner_radius"] >= g["radius"]:
        raise src.error("geometry.inner_radius", f"{g['inner_radius']!r} is not allowed; allowed: "
                        f"0 < inner_radius < radius = {g['radius']!r}")
    nr, nt = g["n_radial"], g["n_theta"]
    try:
        check_mesh_size((nr + 1) * (nt + 1), 2 * nr * nt, f"n_radial * n_theta = {nr * nt} cells")
    except InputError as exc:
        raise src.error("geometry.n_radial", str(exc)) from None
    return meshgen.slit_annulus(nr, nt, g["inner_radius"], g["radius"])


def _file_mesh(spec: ModelSpec):
    """The mesh of ``geometry.file`` (relative to the model file's folder)."""
    from ..meshio_io import read_mesh

    src, g = spec.source, spec.geometry
    f = Path(g["file"])
    f = f if f.is_absolute() else spec.folder / f
    try:
        mesh = read_mesh(f, g["format"])
    except FlexplateError as exc:
        raise src.error("geometry.file", str(exc)) from None
    return mesh


def _generated_mesh(spec: ModelSpec):
    """The unstructured mesh of a circle, an annulus or an L-shape of element size ``size``."""
    src, g = spec.source, spec.geometry
    kind = g["type"]
    _check_generated_size(spec)
    from ..meshio_io import gmsh_available, gmsh_mesh

    if kind == "circle":
        return _circle_mesh(spec)
    if not gmsh_available():
        raise src.error("geometry.type", f"{kind!r} meshes are generated with the optional package gmsh: "
                        "pip install gmsh (the extra: pip install 'flexplate[gmsh]', from a clone pip install "
                        "'.[gmsh]')")
    if kind == "annulus":
        if g["inner_radius"] >= g["radius"]:
            raise src.error("geometry.inner_radius", f"{g['inner_radius']!r} is not allowed; allowed: "
                            f"0 < inner_radius < radius = {g['radius']!r}")
        return gmsh_mesh("annulus", g["size"], radius=g["radius"], inner_radius=g["inner_radius"])
    return gmsh_mesh("lshape", g["size"], a=g["a"])


def _check_generated_size(spec: ModelSpec):
    """The mesh size limits, on the estimated size before a generator runs."""
    from ..limits import check_mesh_size

    src, g = spec.source, spec.geometry
    kind = g["type"]
    ext = {"circle": 2 * g.get("radius", 1.0), "annulus": 2 * g.get("radius", 1.0), "lshape": g.get("a", 1.0)}[kind]
    n_est = 2.0 * (ext / g["size"]) ** 2  # triangles of a mesh of element size ``size``
    try:
        check_mesh_size(int(min(n_est, 1e30)), int(min(2 * n_est, 1e30)), f"size = {g['size']!r} on a plate of extent {ext:g}")
    except InputError as exc:
        raise src.error("geometry.size", str(exc)) from None


def _circle_mesh(spec: ModelSpec):
    """A disk: gmsh's if asked for (or, with ``generator = 'auto'``, if installed), else meshgen's."""
    from .. import meshgen
    from ..meshio_io import gmsh_available, gmsh_mesh

    src, g = spec.source, spec.geometry
    use_gmsh = g["generator"] == "gmsh" or (g["generator"] == "auto" and gmsh_available())
    if not use_gmsh:
        n = max(1, int(round(g["radius"] / g["size"])))
        return meshgen.disk(n, g["radius"], jitter=0.1, seed=0)
    if not gmsh_available():
        raise src.error("geometry.generator", "'gmsh' needs the optional package gmsh: "
                        "pip install gmsh (or generator = 'meshgen')")
    return gmsh_mesh("circle", g["size"], radius=g["radius"])


def _ordered_edge(mesh, nodes, src, path):
    """A node set sorted along its straight line (an edge load needs the order)."""
    P = mesh.nodes[nodes]
    if len(nodes) < 2:
        raise src.error(path, f"the edge has {len(nodes)} node(s); an edge load needs at least 2")
    c = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - c, full_matrices=False)
    size = max(mesh.size)
    if np.max(np.abs((P - c) @ vt[1])) > 1e-9 * size:
        raise src.error(path, "the node set is not a straight line; an edge load needs a straight edge")
    return nodes[np.argsort((P - c) @ vt[0])]


def _load_terms(spec: ModelSpec):
    from .. import loads as L

    src, mesh = spec.source, spec.mesh
    out: list[tuple[str, object]] = []

    def nodes_of(ref, path):
        if isinstance(ref, str):
            if ref not in mesh.node_sets:
                raise src.error(path, f"unknown node set {ref!r}; this mesh has {sorted(mesh.node_sets)}")
            return ref
        bad = [i for i in ref if i >= mesh.n_nodes]
        if bad:
            raise src.error(path, f"node {bad[0]} does not exist; allowed: 0..{mesh.n_nodes - 1}")
        return np.array(ref, dtype=np.int64)

    for ld in spec.loads:
        p, t = ld["path"], ld["type"]
        if t == "edge":
            if ld["edge"] not in mesh.node_sets:
                raise src.error(f"{p}.edge", f"unknown node set {ld['edge']!r}; this mesh has {sorted(mesh.node_sets)}")
            nodes = _ordered_edge(mesh, mesh.node_set(ld["edge"]), src, f"{p}.edge")
            out.append((p, _EdgeLoadOnNodes(nodes, ld["force"], ld["moment"])))
        elif t == "nodal_force":
            out.append((p, L.NodalForce(nodes_of(ld["nodes"], f"{p}.nodes"), ld["force"])))
        elif t == "nodal_moment":
            out.append((p, L.NodalMoment(nodes_of(ld["nodes"], f"{p}.nodes"), ld["moment"], ld["follower"])))
        elif t == "gravity":
            out.append((p, L.Gravity(ld["g"])))
        elif t == "pressure":
            out.append((p, L.Pressure(ld["p"])))
        elif t == "edge_moment":
            if ld["edge"] not in mesh.node_sets:
                raise src.error(f"{p}.edge", f"unknown node set {ld['edge']!r}; this mesh has {sorted(mesh.node_sets)}")
            nodes = _ordered_edge(mesh, mesh.node_set(ld["edge"]), src, f"{p}.edge")
            P = mesh.nodes[nodes]
            if np.ptp(P[:, 0]) > 1e-9 * max(mesh.size):
                raise src.error(f"{p}.edge", "an edge_moment bends the plate in the x-z plane: it needs an edge "
                                "along y (x = const), e.g. x1")
            seg = np.abs(np.diff(P[:, 1]))
            w = np.zeros(len(nodes))
            w[:-1] += seg / 2
            w[1:] += seg / 2
            out.append((p, _EdgeMoment(nodes, ld["moment"] * w)))
        else:
            out.append((p, L.SlopeMoment(nodes_of(ld["nodes"], f"{p}.nodes"), ld["moment"])))
    return out


@dataclass(frozen=True, eq=False)
class _EdgeMoment:
    """A moment per length about -y on an edge along y, lumped to its nodes (``moments``: N m per node),
    as ``examples.statics`` applies end moments: ``NodalMoment`` (dead, global) on elements with rotation
    coordinates, ``SlopeMoment`` (conservative in x-z bending) on the ANCF ones."""

    nodes: np.ndarray
    moments: np.ndarray

    def evaluate(self, model, q):
        from ..loads import NodalMoment, SlopeMoment

        if isinstance(model.kernel, NodeRotations):
            m = np.zeros((len(self.nodes), 3))
            m[:, 1] = -self.moments
            return NodalMoment(self.nodes, m).evaluate(model, q)
        return SlopeMoment(self.nodes, self.moments).evaluate(model, q)


@dataclass(frozen=True)
class _EdgeLoadOnNodes:
    """``loads.EdgeLoad`` on an explicit, ordered node list (node sets of mesh files are unordered)."""

    nodes: np.ndarray
    force: tuple
    moment: tuple

    def evaluate(self, model, q):
        return require(model.kernel, Loadable, "edge loads").edge_load(self.nodes, self.force, self.moment), None


def build(spec: ModelSpec) -> ModelSpec:
    """Mesh, section, models and loads, with every check that needs them."""
    from ..elements.base import default_triangle
    from ..material import Material, Section

    src = spec.source
    spec.mesh = _mesh(spec)
    mesh = spec.mesh
    if spec.element is None:
        spec.element_name = default_triangle(mesh) if mesh.cell_type == "triangle" else "ancf-tp"
    else:
        spec.element_name = spec.element
    try:
        spec.section = Section(Material(**spec.material), spec.thickness)
    except InputError as exc:
        raise src.error("material", str(exc)) from None
    from ..elements.base import element_class

    dof_names = element_class(spec.element_name).dof_names
    if spec.drilling is not None and "drilling" not in element_class(spec.element_name).options:
        raise src.error("drilling", f"element {spec.element_name!r} has no drilling rotation; drilling applies to "
                        "the triangles (dkt-spacar, dkt-batoz)")
    for key in ("bending_strain", "membrane"):
        if getattr(spec, key) is not None and key not in element_class(spec.element_name).options:
            raise src.error(key, f"element {spec.element_name!r} has no {key} option; it applies to the triangles "
                            "(dkt-spacar, dkt-batoz)")
    given = {k: getattr(spec, k) for k in ("drilling", "bending_strain", "membrane") if getattr(spec, k) is not None}
    try:  # the element's own rules of its options together (e.g. no drilling factor with OPT)
        element_class(spec.element_name).options_for("full", given)
    except InputError as exc:
        raise src.error(next((k for k in given if str(exc).startswith(k)), "element"), str(exc)) from None
    _check_boundary(spec, dof_names)
    spec.load_terms = _load_terms(spec)
    for a in spec.analyses:
        if a.type == "dynamic" or a.runner is not None:
            if a.runner is not None:
                a.runner.check(spec, a)
            continue
        _check_plate_block(spec, a)
    return spec


def _check_boundary(spec: ModelSpec, dof_names):
    """Every [boundary] key a node set of the mesh, every listed coordinate one of the element's."""
    src, mesh = spec.source, spec.mesh
    for name, v in spec.boundary.items():
        if name not in mesh.node_sets:
            raise src.error(f"boundary.{name}", f"unknown edge or node set {name!r}; this mesh has "
                            f"{', '.join(sorted(mesh.node_sets))}")
        if not isinstance(v, str):
            for i, c in enumerate(v):
                if c not in dof_names:
                    raise src.error(f"boundary.{name}[{i}]", f"{c!r} is not a coordinate of element "
                                    f"{spec.element_name!r}; allowed: {', '.join(dof_names)}")


def _check_plate_block(spec: ModelSpec, a):
    """The model-level checks of a block of the plate-only analyses (no runner of its own)."""
    src = spec.source
    model = _block_model(spec, a)
    if a.settings.get("solver"):
        from ..solvers import resolve

        try:
            resolve(a.settings["solver"])
        except InputError as exc:
            raise src.error(f"{a.path}.solver", str(exc)) from None
    _check_output_packages(src, a.path, a.output)
    if a.type in ("static", "nonlinear_static", "buckling"):
        _check_loaded(spec, a, model)
    spin = a.settings.get("spin") if a.type == "modal" else None
    if spin is not None:
        _check_spin(spec, a, spin)
    if a.type == "modal" and a.settings["kind"] not in (None, "any"):
        if a.subproblem != "full" and a.settings["kind"] != a.subproblem:
            raise src.error(f"{a.path}.kind", f"{a.settings['kind']!r} modes do not exist in the "
                            f"{a.subproblem!r} sub-problem; allowed: {a.subproblem!r} or 'any'")


def _block_model(spec: ModelSpec, a):
    """The block's model, with its element data and supports built (their errors are the file's)."""
    src = spec.source
    where = "element" if spec.element else "geometry"
    try:
        model = spec.model(a.subproblem)
    except FlexplateError as exc:
        raise src.error(where if isinstance(exc, ElementMeshError) else "boundary", str(exc)) from None
    try:
        model.kernel  # noqa: B018  (element data: ANCF checks for parallelogram cells here)
        model.fixed_mask  # noqa: B018
    except FlexplateError as exc:
        raise src.error(where, str(exc)) from None
    return model


def _check_loaded(spec: ModelSpec, a, model):
    """A static, nonlinear_static or buckling problem needs loads that act on a restrained plate."""
    from ..analysis.static import unrestrained_parts
    from ..loads import evaluate_loads

    src = spec.source
    if not spec.load_terms:
        raise src.error(f"{a.path}.type", f"a {a.type} analysis needs loads; add [[load]] tables")
    bad = unrestrained_parts(model)
    if bad:
        parts = "; ".join(f"{label}: {', '.join(names)} free" for label, names in bad)
        raise src.error(f"{a.path}.type", f"the {a.type} problem is not restrained: {parts} "
                        f"(boundary conditions {model.bc!r}, sub-problem {model.subproblem!r}); "
                        "fix more edges in [boundary]")
    _check_loads(src, model, spec.load_terms)
    f, _ = evaluate_loads(model, [t for _, t in spec.load_terms], model.q0)
    if not np.any(model.reduce(f)):
        raise src.error(f"{a.path}.type", f"the loads do nothing on the free coordinates of the "
                        f"{a.subproblem!r} sub-problem")


def _check_spin(spec: ModelSpec, a, spin):
    """A spinning plate's modal block: the full sub-problem, and no kind, shift or solver with the
    Coriolis coupling (its modes are complex)."""
    src = spec.source
    if a.subproblem != "full":
        raise src.error(f"{a.path}.spin", f"a spinning plate moves in 3-D: the {a.subproblem!r} sub-problem "
                        "is not allowed with spin; allowed: subproblem = 'full'")
    if spin["coriolis"] and (a.settings["kind"] not in (None, "any") or a.settings["shift"] is not None
                             or a.settings["solver"] not in ("auto", "scipy")):
        raise src.error(f"{a.path}.spin", "the modes with the Coriolis coupling are complex: kind, shift and "
                        "solver are not available with them; allowed: coriolis = false for those keys")


def load(path) -> ModelSpec:
    """Parse, validate and build a model file; nothing is computed yet."""
    doc, src = parse(path)
    return build(check_document(doc, src, Path(path).resolve().parent))


def load_text(text: str, name: str = "<model>", folder=None) -> ModelSpec:
    doc, src = parse_text(text, name)
    return build(check_document(doc, src, Path(folder or ".")))
