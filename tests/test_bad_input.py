"""Bad input: every mistake is one line ``flexplate: error: ...`` and exit status 2.

Also property-based: random documents fed to the model loader and random
valid geometries fed to the element kernels never raise anything but a
FlexplateError, and never leave a partial result behind.
"""


import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from flexplate import modelfile
from flexplate.cli import main
from flexplate.elements.base import element_class
from flexplate.errors import FlexplateError, MeshError
from flexplate.material import Material, Section
from flexplate.mesh import Mesh, from_arrays, rectangle_quads
from flexplate.outdir import MANIFEST
from flexplate.rotations import expmap

meshio = pytest.importorskip("meshio")

BASE = """\
title = "bad input base"
thickness = 0.01

[geometry]
type = "rectangle"
nx = 2
ny = 2
pattern = "/"

[material]
E = 1.0
nu = 0.3
rho = 1.0

[boundary]
x0 = "C"

[[load]]
type = "edge"
edge = "x1"
force = [0.0, 0.0, -1.0]

[[analysis]]
type = "modal"
n_modes = 2
"""


def _run(tmp_path, text, name="model.toml"):
    f = tmp_path / name
    f.write_text(text)
    return main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"])


def _expect(capsys, rc, *fragments):
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert err.startswith("flexplate: error: "), err
    assert "\n" not in err, err
    for frag in fragments:
        assert frag in err, (frag, err)
    return err


def _mesh_file(tmp_path, points, cells, ctype="triangle", name="m.vtu", **kw):
    path = tmp_path / name
    pts = np.column_stack([np.asarray(points, float), np.zeros(len(points))])
    meshio.write(str(path), meshio.Mesh(pts, [(ctype, np.asarray(cells))], **kw))
    return path


def _mesh_model(path, extra=""):
    return BASE.replace('type = "rectangle"\nnx = 2\nny = 2\npattern = "/"',
                        f'type = "mesh"\nfile = "{path}"').replace('[boundary]\nx0 = "C"\n', "").replace(
        '[[load]]\ntype = "edge"\nedge = "x1"\nforce = [0.0, 0.0, -1.0]\n', "") + extra


SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


@pytest.mark.parametrize(
    "old, new, fragments",
    [
        ("E = 1.0", 'E = "stiff"', ("model.toml:11: material.E", "'stiff' is a string, not a number", "E > 0")),
        ("E = 1.0", "E = -2.0", ("material.E", "-2.0 is not allowed", "E > 0")),
        ("rho = 1.0", "rho = 0", ("material.rho", "rho > 0")),
        ("nu = 0.3", "nu = 0.5", ("model.toml:12: material.nu", "0.5 is not allowed; allowed: -1 < nu < 0.5")),
        ("nu = 0.3", "nu = 0.7", ("material.nu", "-1 < nu < 0.5")),
        ("nu = 0.3", "nu = nan", ("material.nu", "nan is not allowed")),
        ("thickness = 0.01", "thickness = 0.0", ("model.toml:2: thickness", "0.0 is not allowed; allowed: a number > 0")),
        ("thickness = 0.01", "thickness = -0.01", ("thickness", "-0.01 is not allowed")),
        ("nx = 2", "nx = -4", ("model.toml:6: geometry.nx", "allowed: an integer >= 1")),
        ("nx = 2", "nx = 2.5", ("geometry.nx", "2.5 is a number; allowed: an integer")),
        ("n_modes = 2", "n_modes = 0", ("analysis[0].n_modes", "allowed: an integer >= 1")),
        ('x0 = "C"', 'x2 = "C"', ("model.toml:16: boundary.x2", "unknown edge or node set 'x2'", "x0, x1, y0, y1")),
        ('x0 = "C"', 'x0 = "X"', ("boundary.x0", "'X' is not allowed", "'F', 'S', 'C', 'M'")),
        ('edge = "x1"', 'edge = "tip"', ("load[0].edge", "unknown node set 'tip'")),
        ('force = [0.0, 0.0, -1.0]', "force = [0.0, -1.0]", ("load[0].force", "an array of 3 numbers")),
        ("n_modes = 2", "n_modes = 2\nn_mods = 3", ("model.toml:26: analysis[0].n_mods", "unknown key 'n_mods'",
                                                    "allowed here: name")),
        ("[material]", "[material]\ncolour = 1", ("material.colour", "unknown key 'colour'", "allowed here: E, nu, rho")),
        ('title = "bad input base"', 'titel = "x"', ("model.toml:1: titel", "unknown key 'titel'")),
        ('type = "rectangle"', 'type = "hexagon"', ("geometry.type", "'hexagon' is not allowed", "'rectangle'")),
        ('type = "modal"', 'type = "eigen"', ("analysis[0].type", "'modal', 'static', 'nonlinear_static'")),
        # dynamic blocks have their own keys (tests/test_modelfile_dynamics.py)
        ('type = "modal"', 'type = "dynamic"', ("analysis[0].n_modes", "unknown key 'n_modes'", "dt, t_end")),
        ("nx = 2", "nx = = 2", ("model.toml:6: malformed TOML",)),
        ('title = "bad input base"', 'title = "unterminated', ("model.toml:1: malformed TOML",)),
        ("[material]", "[material]\n[material]", ("malformed TOML",)),
        ("[geometry]", "geometry = 3\n[geometry2]", ("unknown key 'geometry2'",)),
    ],
)
def test_bad_model_values(tmp_path, capsys, old, new, fragments):
    assert old in BASE
    rc = _run(tmp_path, BASE.replace(old, new, 1))
    _expect(capsys, rc, *fragments)
    assert not (tmp_path / "out").exists(), "nothing may be written for a rejected model"


def test_reserved_multibody_tables(tmp_path, capsys):
    rc = _run(tmp_path, BASE + "\n[[rigid_body]]\nmass = 1.0\n")
    _expect(capsys, rc, "rigid_body[0]", "not yet supported by this version")
    rc = _run(tmp_path, BASE + "\n[[joint]]\ntype = 'revolute'\n")
    _expect(capsys, rc, "joint[0]", "not yet supported")


def test_missing_tables_and_keys(tmp_path, capsys):
    _expect(capsys, _run(tmp_path, BASE.split("[geometry]")[0]), "missing table [geometry]")
    _expect(capsys, _run(tmp_path, BASE.replace("thickness = 0.01\n", "")), "missing key 'thickness'")
    _expect(capsys, _run(tmp_path, BASE.replace("rho = 1.0\n", "")), "model.toml:10: material", "missing key 'rho'")
    _expect(capsys, _run(tmp_path, BASE.split("[[analysis]]")[0]), "missing [[analysis]]")


def test_static_problem_with_free_rigid_motions(tmp_path, capsys):
    text = BASE.replace('x0 = "C"', 'x0 = "F"').replace('type = "modal"\nn_modes = 2', 'type = "static"')
    err = _expect(capsys, _run(tmp_path, text), "analysis[0].type", "not restrained", "translation z")
    assert "fix more edges" in err
    # the same through the library: SingularModelError from linear_static
    text = BASE.replace('type = "modal"\nn_modes = 2', 'type = "static"\nsubproblem = "full"').replace(
        'x0 = "C"', 'x0 = "S"')
    _expect(capsys, _run(tmp_path, text), "not restrained")


def test_static_without_loads(tmp_path, capsys):
    text = BASE.replace('[[load]]\ntype = "edge"\nedge = "x1"\nforce = [0.0, 0.0, -1.0]\n', "").replace(
        'type = "modal"\nn_modes = 2', 'type = "static"')
    _expect(capsys, _run(tmp_path, text), "needs loads")


def test_ancf_element_on_triangles_and_bad_quads(tmp_path, capsys):
    text = BASE.replace('pattern = "/"\n', "").replace("thickness = 0.01", 'thickness = 0.01\nelement = "ancf-tp"')
    assert _run(tmp_path, text) == 0
    capsys.readouterr()
    trap = _mesh_file(tmp_path, [(0, 0), (2, 0), (1.5, 1), (0, 1)], [[0, 1, 2, 3]], "quad", "trap.vtu")
    text = _mesh_model(trap).replace("thickness = 0.01", 'thickness = 0.01\nelement = "ancf-tp"')
    _expect(capsys, _run(tmp_path, text), "element", "is not a parallelogram")
    tri = _mesh_file(tmp_path, SQUARE, [[0, 1, 2], [0, 2, 3]], name="tri.vtu")
    text = _mesh_model(tri).replace("thickness = 0.01", 'thickness = 0.01\nelement = "ancf-fp"')
    _expect(capsys, _run(tmp_path, text), "needs a quad mesh")


@pytest.mark.parametrize(
    "points, cells, fragments",
    [
        (SQUARE, [[0, 1, 2], [0, 3, 2]], ("cell 1", "inverted")),
        ([(0, 0), (1, 0), (2, 0), (1, 1)], [[0, 1, 3], [0, 2, 1]], ("zero-area",)),
        (SQUARE + [(0, 0), (1, 1)], [[0, 1, 2], [4, 5, 3]], ("are duplicates", "merge them")),
        (SQUARE + [(5, 5)], [[0, 1, 2], [0, 2, 3]], ("node 4 is not connected",)),
        ([(0, 0), (1, 0), (0.5, 1), (0.5, -1), (1.5, 0.5)], [[0, 1, 2], [1, 0, 3], [1, 4, 2], [0, 1, 4]],
         ("edge (0, 1) is shared by 3 cells", "non-manifold")),
    ],
    ids=["inverted", "zero-area", "duplicate-nodes", "unconnected-node", "non-manifold"],
)
def test_bad_meshes(tmp_path, capsys, points, cells, fragments):
    path = _mesh_file(tmp_path, points, cells)
    _expect(capsys, _run(tmp_path, _mesh_model(path)), "model.toml:6: geometry.file", *fragments)
    _expect(capsys, main(["modal", "--paper-units", "--mesh", str(path), "--modes", "1"]), *fragments)


def test_unreadable_and_truncated_mesh_files(tmp_path, capsys):
    from flexplate import meshgen
    from flexplate.meshio_io import write_mesh

    good = write_mesh(meshgen.disk(3), tmp_path / "disk.msh")
    text = good.read_text()
    (tmp_path / "trunc.msh").write_text(text[: len(text) // 2])
    (tmp_path / "noise.vtu").write_bytes(b"\x00\x01not a mesh at all\xff")
    (tmp_path / "empty.msh").write_text("")
    (tmp_path / "mesh.xyz").write_text("1 2 3\n")
    for name, frag in (("trunc.msh", "cannot be read"), ("noise.vtu", "cannot be read"),
                       ("empty.msh", "cannot be read"), ("mesh.xyz", "unknown extension"),
                       ("missing.msh", "does not exist")):
        rc = _run(tmp_path, _mesh_model(tmp_path / name))
        _expect(capsys, rc, "geometry.file", frag)
        rc = main(["modal", "--paper-units", "--mesh", str(tmp_path / name)])
        _expect(capsys, rc, frag)
    (tmp_path / "dir.msh").mkdir()
    _expect(capsys, main(["modal", "--paper-units", "--mesh", str(tmp_path / "dir.msh")]), "is a folder")


def test_unreadable_model_file(tmp_path, capsys):
    _expect(capsys, main(["run", str(tmp_path / "nope.toml")]), "model file does not exist")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    _expect(capsys, main(["run", str(tmp_path / "bin.toml")]), "cannot be read")


def test_mesh_checks_in_the_library():
    with pytest.raises(MeshError, match="duplicates"):
        from_arrays(SQUARE + [(1e-14, 0.0), (1.0, 1.0 - 1e-14)], [[0, 1, 2], [4, 5, 3]])
    with pytest.raises(MeshError, match="shared by 3 cells"):
        Mesh(np.array([(0, 0), (1, 0), (0.5, 1), (0.5, -1), (1.5, 0.5)], float),
             [[0, 1, 2], [1, 0, 3], [1, 4, 2], [0, 1, 4]])
    with pytest.raises(MeshError, match="same direction"):
        Mesh(np.array([(0, 0), (1, 0), (0.5, 1), (0.6, 0.5)], float), [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(MeshError, match="not used by any cell"):
        from_arrays(SQUARE + [(3, 3)], [[0, 1, 2], [0, 2, 3]])


def test_cli_static_refuses_a_mesh_file(tmp_path, capsys):
    _expect(capsys, main(["static", "--mesh", str(tmp_path / "x.msh")]), "write a model file", "flexplate run")


# -- property-based ------------------------------------------------------------------
_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                     st.text(max_size=8))
_keys = st.sampled_from(["type", "geometry", "material", "analysis", "load", "boundary", "thickness", "E", "nu",
                         "rho", "nx", "file", "n_modes", "output", "x0", "edge", "force", "rigid_body", "size"]) | st.text(max_size=6)
_values = st.recursive(_scalars, lambda c: st.lists(c, max_size=4) | st.dictionaries(_keys, c, max_size=5),
                       max_leaves=20)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=st.dictionaries(_keys, _values, max_size=8))
def test_random_documents_only_raise_flexplate_errors(doc):
    doc = _strip_none(doc)
    src = modelfile.Source("random.toml")
    try:
        modelfile.build(modelfile.check_document(doc, src))
    except FlexplateError as exc:
        assert str(exc).startswith("random.toml")


def _strip_none(v):
    """TOML has no null: drop None values the way a TOML writer must."""
    if isinstance(v, dict):
        return {k: _strip_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_strip_none(x) for x in v if x is not None]
    return v


_TEMPLATE = modelfile.parse_text(BASE.replace("n_modes = 2", 'n_modes = 2\noutput = ["json", "csv", "vtu"]'))[0]
_PATHS = [("thickness",), ("geometry", "nx"), ("geometry", "ny"), ("geometry", "pattern"), ("geometry", "type"),
          ("geometry", "a"), ("material", "E"), ("material", "nu"), ("material", "rho"), ("boundary", "x0"),
          ("boundary", "y1"), ("load", 0, "type"), ("load", 0, "edge"), ("load", 0, "force"), ("analysis", 0, "type"),
          ("analysis", 0, "n_modes"), ("analysis", 0, "output"), ("analysis", 0, "kind"), ("element",)]
_small = st.one_of(st.booleans(), st.integers(-3, 12), st.floats(-2.0, 2.0), st.sampled_from(
    ["C", "S", "F", "M", "x1", "y0", "boundary", "modal", "static", "buckling", "nonlinear_static", "mesh", "circle",
     "diamond", "/", "dkt-batoz", "ancf-tp", "transverse", "inplane", "json", "", "nodal_force", "pressure"]),
    st.lists(st.floats(-2, 2), max_size=4), st.lists(st.sampled_from(["json", "csv", "vtu", "pdf"]), max_size=3))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(changes=st.lists(st.tuples(st.sampled_from(_PATHS), _small), min_size=1, max_size=3))
def test_mutated_models_run_or_fail_cleanly(tmp_path_factory, changes):
    import copy

    doc = copy.deepcopy(_TEMPLATE)
    for path, value in changes:
        d = doc
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
    out = tmp_path_factory.mktemp("out")
    src = modelfile.Source("mutated.toml")
    try:
        spec = modelfile.build(modelfile.check_document(doc, src))
        summary = modelfile.run(spec, out, quiet=True, echo=lambda s: None)
    except FlexplateError as exc:
        if exc.exit_code == 2:
            assert not any(out.iterdir()), "a rejected model must not leave partial results"
            return
        # a run that failed (diverged, did not converge) keeps what converged and says so
        import json

        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "failed" and summary["analyses"][-1]["status"] == "failed"
        files = {p.name for p in out.iterdir()}
        for a in summary["analyses"]:
            assert set(a["files"]) <= files
        return
    files = {p.name for p in out.iterdir()}
    assert not [f for f in files if f.startswith(".") and f != MANIFEST], files  # no temporary files left
    for a in summary["analyses"]:
        assert set(a["files"]) <= files


@settings(max_examples=50, deadline=None)
@given(pts=st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=3, max_size=3),
       rot=st.tuples(*[st.floats(-3, 3)] * 3), shift=st.tuples(*[st.floats(-5, 5)] * 3))
def test_dkt_rigid_motions_have_zero_strain(pts, rot, shift):
    P = np.array(pts, float)
    e = P[[1, 2, 0]] - P
    area = 0.5 * (e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0])
    size = np.linalg.norm(e, axis=1).max()
    assume(size > 1e-3 and abs(area) > 0.05 * size**2)
    if area < 0:
        P = P[[0, 2, 1]]
    section = Section(Material(2.0, 0.3, 1.5), 0.05 * size)
    Q = expmap(np.array([rot]))[0]
    for name in ("dkt-spacar", "dkt-batoz"):
        el = element_class(name)(from_arrays(P, [[0, 1, 2]]), section)
        q = el.rigid_transform(el.initial_coordinates(), Q, np.array(shift))
        strain = el.strains(q)
        assert np.all(np.isfinite(strain))
        assert np.abs(strain).max() < 1e-9 * max(1.0, 1.0 / size), (name, strain)


@settings(max_examples=30, deadline=None)
@given(a=st.floats(1e-2, 1e2), b=st.floats(1e-2, 1e2), rot=st.tuples(*[st.floats(-3, 3)] * 3))
def test_ancf_rigid_motions_have_zero_strain(a, b, rot):
    assume(max(a, b) / min(a, b) < 50)
    mesh = rectangle_quads(1, 1, a, b)
    Q = expmap(np.array([rot]))[0]
    for name in ("ancf-tp", "ancf-fp"):
        el = element_class(name)(mesh, Section(Material(1.0, 0.3, 1.0), 0.01 * min(a, b)))
        q = el.rigid_transform(el.initial_coordinates(), Q, np.array([0.3, -0.2, 1.0]))
        strain = el.strains(q)
        assert np.all(np.isfinite(strain))
        assert np.abs(strain).max() < 1e-9, (name, np.abs(strain).max())
        assert np.all(np.isfinite(el.internal_force(q)))


@pytest.mark.parametrize("delta", [1e-3, 1e-6, 1e-9, 0.0])
def test_dkt_rigid_rotation_close_to_pi(delta):
    el = element_class("dkt-spacar")(from_arrays([(0, 0), (1, 0), (0, 1)], [[0, 1, 2]]), Section(Material(), 0.05))
    axis = np.array([3.0, 0.8125, 0.453125]) / np.linalg.norm([3.0, 0.8125, 0.453125])
    Q = expmap(((np.pi - delta) * axis)[None])[0]
    q = el.rigid_transform(el.initial_coordinates(), Q, np.zeros(3))
    assert np.abs(el.strains(q)).max() < 1e-9
