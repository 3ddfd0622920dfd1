"""Meshes with slits and cracks: coincident nodes on two boundary edges, not joined by a cell, are
a cut in the plate (``Mesh.slit_pairs``); coincident nodes elsewhere stay refused.

The slit annulus is checked against the same annulus opened by a tiny angular gap instead
(1e-7 rad: an independent mesh without coincident nodes), in modes and in a static lift.
"""

import numpy as np
import pytest

from flexplate import meshgen
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.static import linear_static
from flexplate.errors import MeshError
from flexplate.material import Material, Section
from flexplate.mesh import Mesh, rectangle_triangles
from flexplate.model import Model

SEC = Section(Material(2.1e11, 0.3, 7800.0), 0.03)


def _gap_annulus(n_r, n_t, gap=1e-7, inner=6.0, outer=10.0):
    """The slit annulus's grid with its end face turned back by ``gap`` [rad]: no coincident nodes."""
    m = meshgen.slit_annulus(n_r, n_t, inner, outer)
    x = np.array(m.nodes, float)
    r, t = np.hypot(x[:, 0], x[:, 1]), np.linspace(0.0, 2 * np.pi - gap, n_t + 1)
    x = np.column_stack([(r.reshape(n_r + 1, -1) * np.cos(t)).ravel(), (r.reshape(n_r + 1, -1) * np.sin(t)).ravel()])
    return Mesh(x, m.cells, dict(m.node_sets), pattern="gap-annulus")


def test_the_slit_annulus_has_a_slit():
    m = meshgen.slit_annulus(4, 24)
    assert m.slit_pairs.shape == (5, 2)
    a, b = m.slit_pairs.T
    np.testing.assert_array_equal(m.nodes[a], m.nodes[b])
    assert {frozenset(p) for p in m.slit_pairs.tolist()} == {
        frozenset(p) for p in zip(m.node_set("slit_start").tolist(), m.node_set("slit_end").tolist(), strict=True)}
    r = np.hypot(*m.nodes.T)
    assert r.min() == pytest.approx(6.0) and r.max() == pytest.approx(10.0)
    assert len(_gap_annulus(4, 24).slit_pairs) == 0


def test_the_slit_annulus_vibrates_as_the_annulus_with_a_tiny_gap():
    """Clamped on its inner edge: the cut opens the annulus (its torsion-like modes drop far
    below those of the closed ring); the gap mesh gives the same modes to the gap's size."""
    slit, gap = meshgen.slit_annulus(3, 36), _gap_annulus(3, 36)
    w = [modal(Model(m, "dkt-batoz", SEC, bc="FFFF", subproblem="full", node_set_bcs={"inner": "C"}), ModalSettings(n_modes=6)).omega for m in (slit, gap)]
    np.testing.assert_allclose(w[0], w[1], rtol=1e-5)
    assert np.all(w[0] > 0)


def test_a_slit_face_lifted_as_with_a_tiny_gap():
    """Sze, Liu and Lo's set-up, linear: one face of the slit clamped, the other lifted by a line
    force of 1 N/m; the lift equals the gap mesh's, and the clamped face does not move."""
    out = []
    for m in (meshgen.slit_annulus(4, 40), _gap_annulus(4, 40)):
        model = Model(m, "dkt-batoz", SEC, bc="FFFF", subproblem="full", node_set_bcs={"slit_start": "C"})
        f = model.kernel.edge_load(m.node_set("slit_end"), force=(0.0, 0.0, 1.0))
        u = linear_static(model, f).reshape(-1, 6)
        out.append((u[m.node_set("slit_end"), 2], u[m.node_set("slit_start"), 2]))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-5)
    assert np.abs(out[0][1]).max() == 0.0 and out[0][0].min() > 0


def test_a_duplicate_inside_the_plate_is_refused():
    """A node coinciding with an interior node (an extra cell attached there) joins nothing: refused."""
    m = rectangle_triangles(2, pattern="diamond")
    centre = int(np.argmin(np.hypot(*(m.nodes - 0.5).T)))
    x = np.vstack([m.nodes, m.nodes[centre], [[2.0, 0.5], [2.0, 0.6]]])
    n = len(m.nodes)
    cells = np.vstack([m.cells, [[n, n + 1, n + 2]]])
    with pytest.raises(MeshError, match=rf"nodes {centre} and {n} are duplicates .* not both on the boundary"):
        Mesh(x, cells)


def test_a_seam_between_parts_meshed_apart_is_refused():
    """Two triangles meeting along a diagonal whose nodes are doubled: two parts, not a slit."""
    x = np.array([(0, 0), (1, 0), (1, 1), (0, 1), (0, 0), (1, 1)], float)
    with pytest.raises(MeshError, match="on two parts of the mesh that meet only there.*merge them"):
        Mesh(x, [[0, 1, 2], [4, 5, 3]])


MSH = """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
7
1 0 0 0
2 1 0 0
3 1 1 0
4 0 1 0
5 0.5 0.5 0
6 0 0.5 0
7 0 0.5 0
$EndNodes
$Elements
6
1 2 2 1 1 1 2 5
2 2 2 1 1 2 3 5
3 2 2 1 1 3 4 5
4 2 2 1 1 4 7 5
5 2 2 1 1 6 1 5
6 1 2 2 2 6 1
$EndElements
"""


def test_a_hand_written_msh_with_a_crack(tmp_path):
    """A square cut from the middle of its left edge to its centre: nodes 6 and 7 coincide on the
    crack's two faces (4 -> 7 -> 5 above it, 5 -> 6 -> 1 below)."""
    from flexplate.meshio_io import read_mesh

    path = tmp_path / "crack.msh"
    path.write_text(MSH)
    m = read_mesh(path)
    assert m.slit_pairs.shape == (1, 2)
    (a, b), = m.slit_pairs
    np.testing.assert_array_equal(m.nodes[a], m.nodes[b])
    np.testing.assert_allclose(m.nodes[a][:2], [0.0, 0.5])


def test_a_slit_mesh_is_noted_in_a_model_files_output(tmp_path):
    import json

    from flexplate.cli import main
    from flexplate.meshio_io import write_mesh

    write_mesh(meshgen.slit_annulus(2, 24), tmp_path / "annulus.vtu")
    (tmp_path / "m.toml").write_text("""element = "dkt-batoz"
thickness = 0.03
[geometry]
type = "mesh"
file = "annulus.vtu"
[material]
E = 2.1e11
nu = 0.3
rho = 7800.0
[boundary]
inner = "C"
[[analysis]]
type = "modal"
name = "modes"
n_modes = 3
subproblem = "transverse"
""")
    assert main(["run", str(tmp_path / "m.toml"), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "out" / "modes.json").read_text())
    assert len(doc["mesh"]["slit_pairs"]) == 3 and "a slit or crack" in doc["mesh"]["note"]


def _gmsh_cracked_square(path):
    """A unit square with an edge crack from (0, 0.5) to (0.5, 0.5), opened by Gmsh's Crack
    plugin (its mouth, a point on the boundary, opened too)."""
    import gmsh

    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("crack")
        occ = gmsh.model.occ
        square, line = occ.addRectangle(0, 0, 0, 1, 1), occ.addLine(occ.addPoint(0, 0.5, 0), occ.addPoint(0.5, 0.5, 0))
        occ.fragment([(2, square)], [(1, line)])
        occ.synchronize()
        com = {c: occ.getCenterOfMass(1, c) for _, c in gmsh.model.getEntities(1)}
        crack = [c for c, x in com.items() if abs(x[1] - 0.5) < 1e-9 and x[0] < 0.3]
        mouth = [p for _, p in gmsh.model.getEntities(0) if np.allclose(gmsh.model.getValue(0, p, [])[:2], [0, 0.5])]
        g_crack = gmsh.model.addPhysicalGroup(1, crack, name="crack")
        g_mouth = gmsh.model.addPhysicalGroup(0, mouth, name="mouth")
        gmsh.model.addPhysicalGroup(2, [s for _, s in gmsh.model.getEntities(2)], name="plate")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.1)
        gmsh.model.mesh.generate(2)
        gmsh.plugin.setNumber("Crack", "Dimension", 1)
        gmsh.plugin.setNumber("Crack", "PhysicalGroup", g_crack)
        gmsh.plugin.setNumber("Crack", "OpenBoundaryPhysicalGroup", g_mouth)
        gmsh.plugin.run("Crack")
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def test_a_crack_from_gmsh_opens_under_tension(tmp_path):
    """Gmsh's Crack plugin: its duplicated nodes are the slit's pairs, all on the crack; pulled
    apart across it (y0 held, a tension on y1) the crack's faces open, the tip (not duplicated)
    excepted, and more towards the mouth."""
    pytest.importorskip("gmsh")
    from flexplate.loads import EdgeLoad, evaluate_loads
    from flexplate.meshio_io import read_mesh

    _gmsh_cracked_square(tmp_path / "crack.msh")
    m = read_mesh(tmp_path / "crack.msh")
    assert len(m.slit_pairs) >= 4
    a, b = m.slit_pairs.T
    np.testing.assert_array_equal(m.nodes[a], m.nodes[b])
    assert np.allclose(m.nodes[a, 1], 0.5) and m.nodes[a, 0].max() < 0.5
    model = Model(m, "dkt-batoz", SEC, bc="FFFF", subproblem="inplane", node_set_bcs={"y0": "C"})
    f, _ = evaluate_loads(model, [EdgeLoad("y1", (0.0, 1.0e6, 0.0))], model.q0)
    u = linear_static(model, f).reshape(-1, 6)
    opening = np.abs(u[a, 1] - u[b, 1])
    assert np.all(opening > 0) and opening[np.argmin(m.nodes[a, 0])] == opening.max()
