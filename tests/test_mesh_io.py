"""Mesh files through meshio, Gmsh physical groups, gmsh-generated shapes, and the clamped disk from a file."""

import numpy as np
import pytest

from flexplate import meshgen
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.cli import main
from flexplate.elements.base import default_triangle
from flexplate.errors import InputError, MeshError
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads
from flexplate.model import Model
from flexplate.reference.closed_form import clamped_disk_lambdas

meshio = pytest.importorskip("meshio", reason="the optional package meshio is not installed")

from flexplate.meshio_io import gmsh_available, gmsh_mesh, read_mesh, write_mesh  # noqa: E402

SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)
needs_gmsh = pytest.mark.skipif(not gmsh_available(), reason="the optional package gmsh is not installed")


def _disk_lambdas(mesh, n=6):
    model = Model(mesh, default_triangle(mesh), SECTION, node_set_bcs={"boundary": "C"})
    r = modal(model, ModalSettings(n_modes=n))
    return r.omega * np.sqrt(SECTION.material.rho * SECTION.thickness / SECTION.D)


@pytest.mark.parametrize("ext", ["msh", "vtu", "vtk", "xdmf", "inp"])
def test_round_trip_keeps_nodes_cells_and_node_sets(tmp_path, ext):
    mesh = meshgen.disk(3, seed=4)
    path = write_mesh(mesh, tmp_path / f"disk.{ext}")
    back = read_mesh(path)
    np.testing.assert_allclose(back.nodes, mesh.nodes, atol=1e-12)
    assert np.array_equal(back.cells, mesh.cells)
    assert np.array_equal(back.node_set("boundary"), np.sort(mesh.node_set("boundary")))
    assert back.structured is None and default_triangle(back) == "dkt-batoz"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_gmsh_physical_lines_become_node_sets(tmp_path):
    """A hand-made Gmsh 2.2 file: a square of two triangles, physical lines 'left' and 'clamp'."""
    text = """$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
1 7 "left"
1 8 "clamp"
2 9 "plate"
$EndPhysicalNames
$Nodes
4
1 0 0 0
2 2 0 0
3 2 1 0
4 0 1 0
$EndNodes
$Elements
5
1 1 2 7 1 4 1
2 1 2 8 2 1 2
3 1 2 8 2 2 3
4 2 2 9 1 1 2 3
5 2 2 9 1 1 3 4
$EndElements
"""
    (tmp_path / "sq.msh").write_text(text)
    m = read_mesh(tmp_path / "sq.msh")
    assert m.node_set("left").tolist() == [0, 3]
    assert m.node_set("clamp").tolist() == [0, 1, 2]
    assert m.node_set("plate").tolist() == [0, 1, 2, 3]
    assert m.node_set("x1").tolist() == [1, 2] and m.size == (2.0, 1.0)
    assert sorted(m.node_set("boundary").tolist()) == [0, 1, 2, 3]


def test_clockwise_and_tilted_meshes(tmp_path):
    pts = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], float)
    cw = [[0, 2, 1], [0, 3, 2]]
    meshio.write(str(tmp_path / "cw.vtu"), meshio.Mesh(pts, [("triangle", np.array(cw))]))
    m = read_mesh(tmp_path / "cw.vtu")
    assert np.array_equal(m.cells, np.array(cw)[:, ::-1])
    # a plane tilted in space becomes the mesh's frame
    R = np.array([[1, 0, 0], [0, np.cos(0.7), -np.sin(0.7)], [0, np.sin(0.7), np.cos(0.7)]])
    tilted = pts @ R.T + [0.5, -1.0, 2.0]
    meshio.write(str(tmp_path / "tilt.vtu"), meshio.Mesh(tilted, [("triangle", np.array([[0, 1, 2], [0, 2, 3]]))]))
    t = read_mesh(tmp_path / "tilt.vtu")
    np.testing.assert_allclose(t.points, tilted, atol=1e-12)
    np.testing.assert_allclose(sorted(np.linalg.norm(np.diff(t.nodes[[0, 1, 2, 3, 0]], axis=0), axis=1)), [1] * 4)
    bent = tilted.copy()
    bent[2] += 0.3 * R[:, 2]
    meshio.write(str(tmp_path / "bent.vtu"), meshio.Mesh(bent, [("triangle", np.array([[0, 1, 2], [0, 2, 3]]))]))
    with pytest.raises(MeshError, match="do not lie in one plane"):
        read_mesh(tmp_path / "bent.vtu")


@pytest.mark.parametrize(
    "cells, match",
    [
        ([("triangle", [[0, 1, 2]]), ("quad", [[0, 1, 2, 3]])], "mixes triangles and quads"),
        ([("tetra", [[0, 1, 2, 3]])], "volume cells"),
        ([("triangle6", [[0, 1, 2, 3, 3, 3]])], "quadratic triangles"),
        ([("line", [[0, 1]])], "no triangle or quad cells"),
    ],
)
def test_unsupported_cell_types(tmp_path, cells, match):
    pts = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], float)
    if cells[0][0] == "tetra":
        pts[3, 2] = 1.0
    meshio.write(str(tmp_path / "bad.vtu"), meshio.Mesh(pts, [(t, np.array(c)) for t, c in cells]))
    with pytest.raises(MeshError, match=match):
        read_mesh(tmp_path / "bad.vtu")


def test_quad_mesh_file_runs_ancf_and_rejects_non_parallelograms(tmp_path):
    q = rectangle_quads(3, 2, 1.5, 1.0)
    path = write_mesh(q, tmp_path / "quads.msh")
    back = read_mesh(path)
    assert back.cell_type == "quad" and np.array_equal(back.node_set("x0"), q.node_set("x0"))
    r = modal(Model(back, "ancf-tp", SECTION, "CFFF"), ModalSettings(n_modes=2))
    ref = modal(Model(q, "ancf-tp", SECTION, "CFFF"), ModalSettings(n_modes=2))
    np.testing.assert_allclose(r.omega, ref.omega, rtol=1e-10)
    nodes = np.array(q.nodes)
    nodes[5] += (0.1, 0.05)
    pts = np.column_stack([nodes, np.zeros(len(nodes))])
    meshio.write(str(tmp_path / "skew.vtu"), meshio.Mesh(pts, [("quad", np.asarray(q.cells))]))
    with pytest.raises(MeshError, match="not a parallelogram"):
        _ = Model(read_mesh(tmp_path / "skew.vtu"), "ancf-tp", SECTION).kernel


def test_missing_file_and_unknown_extension(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_mesh(tmp_path / "none.msh")
    (tmp_path / "a.unknownext").write_text("x")
    with pytest.raises(InputError, match="unknown extension"):
        read_mesh(tmp_path / "a.unknownext")


def test_clamped_disk_from_a_meshio_file(tmp_path):
    path = write_mesh(meshgen.disk(8, seed=3), tmp_path / "disk.vtu")
    lam = _disk_lambdas(read_mesh(path))
    np.testing.assert_allclose(lam, clamped_disk_lambdas(6), rtol=1.5e-2)


def test_cli_modal_accepts_a_mesh_file(tmp_path, capsys):
    import json

    path = write_mesh(meshgen.disk(4, seed=1), tmp_path / "disk.msh")
    out = tmp_path / "r.json"
    assert main(["modal", "--paper-units", "--mesh", str(path), "--set-bc", "boundary=C", "--modes", "2", "--json", str(out)]) == 0
    assert "dkt-batoz" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["mesh"]["file"] == str(path) and doc["node_set_bcs"] == {"boundary": "C"}
    assert main(["modal", "--paper-units", "--mesh", str(path), "--nx", "3"]) == 2
    assert "not allowed with a mesh file" in capsys.readouterr().err


@needs_gmsh
@pytest.mark.parametrize("shape, sets", [("rectangle", {"x0", "y0", "x1", "y1"}), ("circle", set()),
                                         ("annulus", {"inner", "outer"}), ("lshape", set())])
def test_gmsh_shapes(tmp_path, shape, sets):
    m = gmsh_mesh(shape, 0.25, path=tmp_path / f"{shape}.msh")
    assert m.cell_type == "triangle" and sets | {"boundary"} <= set(m.node_sets)
    u, v = m.nodes[m.cells[:, 1]] - m.nodes[m.cells[:, 0]], m.nodes[m.cells[:, 2]] - m.nodes[m.cells[:, 0]]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    expect = {"rectangle": 1.0, "circle": np.pi, "annulus": np.pi * (1 - 0.25), "lshape": 0.75}[shape]
    assert area == pytest.approx(expect, rel=0.03)
    back = read_mesh(tmp_path / f"{shape}.msh")  # the file gmsh wrote (MSH 4.1)
    assert back.n_cells == m.n_cells and set(m.node_sets) <= set(back.node_sets)
    for k in sets | {"boundary"}:
        assert len(back.node_set(k)) == len(m.node_set(k))


@needs_gmsh
def test_clamped_disk_from_a_gmsh_file(tmp_path):
    gmsh_mesh("circle", 0.1, path=tmp_path / "disk.msh")
    lam = _disk_lambdas(read_mesh(tmp_path / "disk.msh"))
    np.testing.assert_allclose(lam, clamped_disk_lambdas(6), rtol=1e-2)


def test_gmsh_argument_checks():
    with pytest.raises(InputError, match="allowed: rectangle, circle, annulus, lshape"):
        gmsh_mesh("hexagon", 0.1)
    with pytest.raises(InputError, match="size = -1"):
        gmsh_mesh("circle", -1)
    with pytest.raises(InputError, match="inner_radius"):
        gmsh_mesh("annulus", 0.1, radius=1.0, inner_radius=2.0)


def test_missing_optional_packages_are_clear_errors(tmp_path, monkeypatch):
    import sys

    from flexplate import modelfile

    path = write_mesh(meshgen.disk(2), tmp_path / "d.msh")
    monkeypatch.setitem(sys.modules, "gmsh", None)
    assert not gmsh_available()
    with pytest.raises(InputError, match=r"pip install gmsh"):  # right for a clone and a wheel alike
        gmsh_mesh("circle", 0.2)
    text = ('thickness = 0.01\n[geometry]\ntype = "lshape"\nsize = 0.2\n[material]\nE = 1.0\nnu = 0.3\nrho = 1.0\n'
            '[[analysis]]\ntype = "modal"\n')
    with pytest.raises(modelfile.ModelFileError, match=r"l.toml:3: geometry.type: 'lshape' meshes .* gmsh"):
        modelfile.load_text(text, "l.toml")
    monkeypatch.setitem(sys.modules, "meshio", None)
    with pytest.raises(InputError, match=r"need meshio \(a dependency of flexplate that failed to import\): pip install meshio"):
        read_mesh(path)


def test_a_mesh_files_modal_header_names_its_supports_and_prints_no_omega(tmp_path, capsys):
    """For a mesh file the paper's Omega (normalized by a rectangle's edge) means nothing: the
    table and the JSON leave it out, and the header names the node-set conditions given, not
    the rectangle's edge letters."""
    import json

    path = write_mesh(meshgen.disk(4, seed=1), tmp_path / "disk.msh")
    out = tmp_path / "r.json"
    assert main(["modal", "--paper-units", "--mesh", str(path), "--set-bc", "boundary=C", "--modes", "2", "--json", str(out)]) == 0
    text = capsys.readouterr().out.splitlines()
    assert "boundary=C" in text[0] and "FFFF" not in text[0]
    assert "Omega" not in text[1] and text[1].split()[:2] == ["No.", "omega"]
    assert all("Omega" not in m for m in json.loads(out.read_text())["modes"])
    assert main(["modal", "--paper-units", "--mesh", "4", "--bc", "SSSS", "--modes", "1"]) == 0
    text = capsys.readouterr().out.splitlines()
    assert ", SSSS, " in text[0] and "Omega" in text[1]
