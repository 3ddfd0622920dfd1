"""TOML model files: key-path lines, schema, node-set boundary conditions, and every example."""

import json
from pathlib import Path

import numpy as np
import pytest

from flexplate import meshgen, modelfile
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.cli import main
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.meshio_io import gmsh_available
from flexplate.model import Model
from flexplate.reference.closed_form import clamped_disk_lambdas, ssss_omega

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)


def test_key_lines_follow_tables_arrays_and_multiline_values():
    text = '''title = "x"   # comment
a.b = 1
[geometry]
type = "rectangle"
nx = [
  1,
  2, ]
s = """
fake = 3
"""
"quoted key" = 4
[[analysis]]
type = "modal"
[[analysis]]
type = "static"
output = ["json",
          "csv"]
[analysis.extra]
k = 1
[[load]]
p = { x = 1 }
'''
    lines = modelfile.key_lines(text)
    assert lines["title"] == 1 and lines["a.b"] == 2 and lines["a"] == 2
    assert lines["geometry"] == 3 and lines["geometry.type"] == 4 and lines["geometry.nx"] == 5
    assert lines["geometry.s"] == 8 and "geometry.fake" not in lines and "fake" not in lines
    assert lines["geometry.quoted key"] == 11
    assert lines["analysis[0]"] == 12 and lines["analysis[0].type"] == 13
    assert lines["analysis[1]"] == 14 and lines["analysis[1].output"] == 16
    assert lines["analysis[1].extra.k"] == 19
    assert lines["load[0].p"] == 21
    assert modelfile.line_of(lines, "analysis[1].output[1]") == 16
    assert modelfile.line_of(lines, "load[0].p.x") == 21
    assert modelfile.line_of(lines, "geometry.missing") == 3
    assert modelfile.line_of(lines, "nothing.here") is None


def test_node_set_bcs_clamp_a_disk_like_extra_fixed():
    mesh = meshgen.disk(4, seed=2)
    a = Model(mesh, "dkt-batoz", SECTION, node_set_bcs={"boundary": "C"})
    b = Model(mesh, "dkt-batoz", SECTION, extra_fixed=meshgen.node_set_dofs(mesh, "boundary", ("z", "rx", "ry")))
    assert np.array_equal(a.fixed_mask, b.fixed_mask)
    s = Model(mesh, "dkt-batoz", SECTION, node_set_bcs={"boundary": "s"})
    el = s.kernel
    fixed = s.fixed_mask.reshape(mesh.n_nodes, -1)
    nodes = mesh.node_set("boundary")
    assert fixed[nodes, el.dof_index("z")].all() and not fixed[nodes, el.dof_index("rx")].any()
    free = Model(mesh, "dkt-batoz", SECTION, node_set_bcs={"boundary": "F"})
    assert free.n_free == Model(mesh, "dkt-batoz", SECTION).n_free
    r = modal(a, ModalSettings(n_modes=1))
    lam = r.omega[0] * np.sqrt(SECTION.material.rho * SECTION.thickness / SECTION.D)
    assert abs(lam / clamped_disk_lambdas(1)[0] - 1) < 0.03
    with pytest.raises(InputError, match="unknown node set 'rim'"):
        Model(mesh, "dkt-batoz", SECTION, node_set_bcs={"rim": "C"})
    with pytest.raises(InputError, match="M needs an edge direction"):
        Model(mesh, "dkt-batoz", SECTION, node_set_bcs={"boundary": "M"})


def test_clamped_disk_lambdas_public():
    np.testing.assert_allclose(clamped_disk_lambdas(6), [10.2158, 21.2604, 21.2604, 34.8770, 34.8770, 39.7711],
                               atol=1e-4)


def _run_example(name, tmp_path):
    out = tmp_path / name
    assert main(["run", str(EXAMPLES / f"{name}.toml"), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for a in summary["analyses"]:
        for f in a["files"]:
            assert (out / f).is_file(), f
    return out, summary


def _lam(omega, E=1.0, nu=0.3, rho=1.0, h=0.01, R=1.0):
    D = E * h**3 / (12 * (1 - nu**2))
    return np.asarray(omega) * R**2 * np.sqrt(rho * h / D)


def test_every_example_is_run_by_a_test():
    tested = {"clamped_disk", "square_ssss_modal", "ancf_square_cccc", "cantilever_static", "cantilever_nonlinear",
              "column_buckling", "annulus_gmsh", "square_ssss_static",
              # run by tests/test_modelfile_dynamics.py
              "pendulum", "spinning", "rollup", "elastica", "buckling", "campbell",
              # run by tests/test_energy_momentum.py
              "flying-plate",
              # run by tests/test_sze2004.py
              "slit-plate", "sze-shear", "sze-rollup"}
    assert {p.stem for p in EXAMPLES.glob("*.toml")} == tested


def test_example_square_ssss_static_against_navier(tmp_path):
    """examples/square_ssss_static.toml (dkt-batoz 16 x 16, 1 kPa): centre deflection, centre
    moment and the reactions against Navier's series (flexplate.reference.navier)."""
    from flexplate.reference import navier

    out, summary = _run_example("square_ssss_static", tmp_path)
    doc = json.loads((out / "static.json").read_text())
    D = 70.0e9 * 0.01**3 / (12 * (1 - 0.3**2))
    p = 2700.0 * 0.01 * 37.037037037037035
    assert doc["max_displacement"] == pytest.approx(navier.centre_deflection(p, D, 1.0), rel=1e-2)  # 0.5 %
    total = summary["analyses"][0]["reactions"]["boundary"]["force"]
    assert total == pytest.approx([0.0, 0.0, p], abs=1e-9 * p)
    import meshio

    vtu = meshio.read(out / "static.vtu")
    centre = int(np.argmin(np.linalg.norm(vtu.points[:, :2] - 0.5, axis=1)))
    m = navier.centre_moment(p, D, 0.3, 1.0)
    # at the centre sigma_xx = sigma_yy = 6 M / h^2 at the bottom, and so is the von Mises stress
    # (dkt-batoz at 16 x 16: the nodal moment 1.5 % high, docs/results.md)
    assert vtu.point_data["von_mises_bottom"][centre] == pytest.approx(6 * m / 0.01**2, rel=2e-2)
    assert vtu.point_data["stress_bottom"][centre, :2] == pytest.approx([6 * m / 0.01**2] * 2, rel=2e-2)
    vm = doc["extremes"]["von_mises_bottom"]
    assert vm["value"] == pytest.approx(float(vtu.point_data["von_mises_bottom"].max()), rel=1e-12)


def test_example_clamped_disk_bessel_frequencies(tmp_path):
    out, _ = _run_example("clamped_disk", tmp_path)
    doc = json.loads((out / "modal.json").read_text())
    assert doc["element"] == "dkt-batoz" and doc["node_set_bcs"] == {"boundary": "C"}
    lam = _lam([m["omega"] for m in doc["modes"]])
    np.testing.assert_allclose(lam, clamped_disk_lambdas(6), rtol=1e-2)  # 10 rings: 0.1-0.7 %
    assert (out / "modal.csv").read_text().splitlines()[0] == "mode,omega,f,kind"
    assert (out / "modal.vtu").is_file()


def test_example_square_ssss(tmp_path, capsys):
    out, _ = _run_example("square_ssss_modal", tmp_path)
    assert "ssss: dkt-batoz" in capsys.readouterr().out
    doc = json.loads((out / "ssss.json").read_text())
    w0 = Section(Material(doc["material"]["E"], doc["material"]["nu"], doc["material"]["rho"]), doc["thickness"]).bending_frequency(1.0)
    np.testing.assert_allclose([m["omega"] / w0 for m in doc["modes"]], ssss_omega(6), rtol=1.5e-2)


def test_example_ancf_cccc(tmp_path):
    out, _ = _run_example("ancf_square_cccc", tmp_path)
    doc = json.loads((out / "modal.json").read_text())
    assert doc["element"] == "ancf-tp" and doc["mesh"]["cell_type"] == "quad"
    w0 = Section(Material(doc["material"]["E"], doc["material"]["nu"], doc["material"]["rho"]), doc["thickness"]).bending_frequency(1.0)
    Omega = np.array([m["omega"] for m in doc["modes"]]) / w0
    analytic = np.array([3.646062, 7.436351, 7.436351, 10.964625])  # Table 8, Analytic
    # 8 x 8 quads: from below, within 5 % (the paper's 16 x 16 ANCFtp column is 0.4-1.2 % low)
    assert np.all(Omega < analytic) and np.all(Omega > 0.95 * analytic), Omega


def test_example_cantilever_static_tip_moment(tmp_path):
    out, _ = _run_example("cantilever_static", tmp_path)
    doc = json.loads((out / "static.json").read_text())
    D = 0.01**3 / (12 * (1 - 0.3**2))
    w = 1e-8 * 1.0**2 / (2 * D)  # circular bending, curvature M / D
    np.testing.assert_allclose(doc["max_displacement"], w, rtol=2e-2)
    rows = (out / "static.csv").read_text().splitlines()
    assert rows[0] == "node,x,y,z,ux,uy,uz" and len(rows) == 1 + doc["mesh"]["nodes"]
    assert (out / "static.xdmf").is_file() and (out / "static.vtu").is_file()


def test_example_nonlinear_cantilever_series(tmp_path):
    out, summary = _run_example("cantilever_nonlinear", tmp_path)
    doc = json.loads((out / "nonlinear_static.json").read_text())
    lam = doc["load_factors"]
    assert lam[0] == 0.0 and lam[-1] == pytest.approx(1.0)
    assert np.all(np.diff(doc["max_displacement"]) > 0)
    steps = sorted(out.glob("nonlinear_static_*.vtu"))
    assert len(steps) == len(lam)
    pvd = (out / "nonlinear_static.pvd").read_text()
    assert pvd.count("<DataSet") == len(lam) and 'file="nonlinear_static_0000.vtu"' in pvd


def test_example_column_buckling_euler_load(tmp_path):
    out, _ = _run_example("column_buckling", tmp_path)
    doc = json.loads((out / "buckling.json").read_text())
    D = 1e6 * 0.01**3 / 12
    np.testing.assert_allclose(doc["modes"][0]["load_factor"], np.pi**2 * D / 4, rtol=1e-2)


@pytest.mark.skipif(not gmsh_available(), reason="the optional package gmsh is not installed")
def test_example_annulus_gmsh(tmp_path):
    out, _ = _run_example("annulus_gmsh", tmp_path)
    doc = json.loads((out / "modal.json").read_text())
    f = [m["f"] for m in doc["modes"]]
    assert np.all(np.diff(f) >= 0) and f[0] > 0


def test_analysis_names_and_defaults(tmp_path):
    text = (EXAMPLES / "square_ssss_modal.toml").read_text().replace("nx = 16\nny = 16", "nx = 4\nny = 4")
    text = text.replace('name = "ssss"\n', "") + '\n[[analysis]]\ntype = "modal"\nn_modes = 2\n'
    spec = modelfile.load_text(text, "two.toml")
    assert [a.name for a in spec.analyses] == ["modal1", "modal2"]
    assert spec.element_name == "dkt-batoz" and spec.mesh.pattern == "diamond"
    dup = text.replace('type = "modal"\nn_modes = 2', 'type = "modal"\nname = "modal1"\nn_modes = 2')
    with pytest.raises(modelfile.ModelFileError, match="used by an earlier analysis"):
        modelfile.load_text(dup, "dup.toml")


def test_dynamics_hook_is_the_one_plug(monkeypatch, tmp_path):
    text = (EXAMPLES / "square_ssss_modal.toml").read_text().replace("nx = 16\nny = 16", "nx = 2\nny = 2")
    text += '\n[[rigid_body]]\nmass = 2.0\n\n[[analysis]]\ntype = "dynamic"\nname = "swing"\nt_end = 1.0\n'
    with pytest.raises(modelfile.ModelFileError, match="not yet supported"):
        modelfile.load_text(text, "dyn.toml")
    calls = []

    class Runner:  # a modelfile.runners.HookRunner
        def block(self, src, path, kind, settings, table):
            return Runner()  # the runner of the file's other blocks (here the modal one)

        def check(self, spec, a):
            calls.append("checked")

        def __call__(self, spec, a, out, prog):
            calls.append(a.settings)
            return {"name": a.name, "type": a.type, "files": []}

    def hook(doc, src, spec):
        assert doc["rigid_body"][0]["mass"] == 2.0
        return Runner()

    from flexplate.modelfile import document

    monkeypatch.setattr(document, "dynamics_hook", hook)
    spec = modelfile.load_text(text, "dyn.toml")
    summary = modelfile.run(spec, tmp_path, quiet=True, echo=lambda s: None)
    assert calls[:2] == ["checked", "checked"] and calls[-1] == {"t_end": 1.0} and len(calls) == 4
    assert [a["name"] for a in summary["analyses"]] == ["ssss", "swing"]


def test_circle_geometry_without_gmsh_uses_meshgen(tmp_path):
    text = (EXAMPLES / "clamped_disk.toml").read_text().replace(
        'type = "mesh"\nfile = "clamped_disk.msh"', 'type = "circle"\nsize = 0.25\ngenerator = "meshgen"')
    spec = modelfile.load_text(text, "circle.toml")
    assert spec.mesh.pattern == "disk" and "boundary" in spec.mesh.node_sets
