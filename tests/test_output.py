"""Result output: VTU/XDMF/PVD through meshio (atomic), JSON/CSV, PNG views, and the progress helper."""

import io
import json
from pathlib import Path

import numpy as np
import pytest

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.cli import main
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.model import Model
from flexplate.outdir import MANIFEST
from flexplate.progress import Progress

ROOT = Path(__file__).resolve().parent.parent

meshio = pytest.importorskip("meshio", reason="the optional package meshio is not installed")

from flexplate.post import vtk  # noqa: E402
from flexplate.post.view import render  # noqa: E402

SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)


@pytest.fixture(scope="module")
def modes():
    model = Model(rectangle_triangles(4, pattern="/"), "dkt-spacar", SECTION, "CFFF")
    return model, modal(model, ModalSettings(n_modes=3))


def _no_temporaries(folder):
    return not [p for p in folder.rglob("*") if p.name.startswith(".") and p.name != MANIFEST]


def test_modes_as_point_data(tmp_path, modes):
    model, res = modes
    for fmt in ("vtu", "xdmf"):
        path = vtk.write_modes(tmp_path / f"m.{fmt}", model, res.shapes)
        m = meshio.read(str(path))
        assert sorted(k for k in m.point_data if k.count("_") < 2) == ["fixed", "mode_1", "mode_2", "mode_3"]
        assert "mode_3_bending_moment" in m.point_data  # each mode's resultants (tests/test_resultants.py)
        u = m.point_data["mode_2"]
        assert u.shape == (model.mesh.n_nodes, 3)
        assert np.linalg.norm(u, axis=1).max() == pytest.approx(1.0)
        expect = vtk.normalized(model.kernel.node_translations(res.shapes[:, 1]))
        np.testing.assert_allclose(u, expect, atol=1e-12)
        np.testing.assert_allclose(m.points, model.mesh.points)
    assert _no_temporaries(tmp_path)


def test_series_vtu_pvd_and_xdmf(tmp_path, modes):
    model, res = modes
    states = [model.q0 + s * res.shapes[:, 0] for s in (0.0, 0.1, 0.2)]
    files = vtk.write_series(tmp_path, "path", model, states, [0.0, 0.5, 1.0], "vtu")
    assert [f.name for f in files] == ["path_0000.vtu", "path_0001.vtu", "path_0002.vtu", "path.pvd"]
    pvd = (tmp_path / "path.pvd").read_text()
    assert 'timestep="0.5"' in pvd and 'file="path_0002.vtu"' in pvd
    last = meshio.read(str(tmp_path / "path_0002.vtu")).point_data["displacement"]
    np.testing.assert_allclose(last, 0.2 * model.kernel.node_translations(res.shapes[:, 0]), atol=1e-12)
    (xdmf,) = vtk.write_series(tmp_path, "path", model, states, [0.0, 0.5, 1.0], "xdmf")
    with meshio.xdmf.TimeSeriesReader(str(xdmf)) as r:
        r.read_points_cells()
        times = [r.read_data(k)[0] for k in range(r.num_steps)]
    assert times == [0.0, 0.5, 1.0]
    assert not list(tmp_path.glob("*.h5")) and _no_temporaries(tmp_path)


def test_a_failing_writer_leaves_no_file(tmp_path, modes, monkeypatch):
    model, res = modes

    def broken(*args, **kwargs):
        with open(args[0], "w") as fh:
            fh.write("<VTKFile half written")
        raise OSError("disk full")

    monkeypatch.setattr(meshio, "write", broken)
    with pytest.raises(OSError, match="disk full"):
        vtk.write_modes(tmp_path / "m.vtu", model, res.shapes)
    assert list(tmp_path.iterdir()) == []


def test_run_outputs_json_csv_vtu_and_view(tmp_path, capsys):
    model = tmp_path / "plate.toml"
    model.write_text("""
thickness = 0.01
[geometry]
type = "rectangle"
nx = 4
[material]
E = 1.0
nu = 0.3
rho = 1.0
[boundary]
x0 = "C"
[[load]]
type = "gravity"
[[analysis]]
type = "modal"
n_modes = 3
output = ["json", "csv", "vtu"]
[[analysis]]
type = "static"
output = ["json", "vtu"]
""")
    out = tmp_path / "res"
    assert main(["run", str(model), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "modal: dkt-batoz" in captured.out  # default pattern for CFFF: diamond and "static: linear static" in captured.out
    doc = json.loads((out / "modal.json").read_text())
    rows = (out / "modal.csv").read_text().splitlines()
    assert len(rows) == 4 and float(rows[1].split(",")[2]) == pytest.approx(doc["modes"][0]["f"])
    static = json.loads((out / "static.json").read_text())
    assert len(static["displacement"]) == doc["mesh"]["nodes"] and static["max_displacement"] > 0
    assert _no_temporaries(out)

    assert main(["view", str(out / "modal.vtu"), "--mode", "2"]) == 0
    png = out / "modal-mode2.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(png) in capsys.readouterr().out
    target = tmp_path / "pics" / "state.png"
    assert main(["view", str(out / "static.vtu"), "--out", str(target)]) == 0
    assert target.stat().st_size > 1000

    assert main(["view", str(out / "modal.vtu"), "--mode", "7"]) == 2
    assert "has no mode 7; it has modes 1..3" in capsys.readouterr().err
    assert main(["view", str(out / "static.vtu"), "--mode", "1"]) == 2
    assert "no mode shapes" in capsys.readouterr().err
    assert main(["view", str(out / "modal.json")]) == 2
    assert "allowed: a .vtu" in capsys.readouterr().err
    (out / "broken.vtu").write_text("<VTKFile")
    assert main(["view", str(out / "broken.vtu")]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_render_title_uses_the_json_beside(tmp_path, modes):
    model, res = modes
    vtk.write_modes(tmp_path / "m.vtu", model, res.shapes)
    (tmp_path / "m.json").write_text(json.dumps({"modes": [{"f": 1.25}, {"f": 2.5}, {"f": 3.75}]}))
    png = render(tmp_path / "m.vtu", 2)
    assert png.name == "m-mode2.png" and png.stat().st_size > 1000
    with pytest.raises(InputError, match="allowed: an integer >= 1"):
        render(tmp_path / "m.vtu", 0)


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_progress_lines_off_a_terminal_are_throttled_and_a_bar_on_one():
    """Off a terminal: plain lines (no carriage returns), with an ETA, at most one per
    ``interval`` and always the last; on a terminal a tqdm bar that ends with a newline."""
    s = _Stream(False)
    p = Progress(3, stream=s, label="modal", interval=0.0)
    for w in ("a", "b", "c"):
        p.step(w)
    lines = s.getvalue().splitlines()
    assert len(lines) == 3 and lines[0].startswith("modal: 1/3") and "eta" in lines[0] and "\r" not in s.getvalue()
    s = _Stream(False)
    p = Progress(1000, stream=s, label="dyn")  # the default interval: 5 s
    for k in range(1000):
        p.step(f"t = {k}")
    lines = s.getvalue().splitlines()
    assert [line.split()[1] for line in lines] == ["1/1000", "1000/1000"]
    t = _Stream(True)
    p = Progress(2, stream=t)
    p.step("x")
    p.step("y")
    assert "\r" in t.getvalue() and t.getvalue().endswith("\n") and "2/2" in t.getvalue()
    q = _Stream(False)
    p = Progress(2, quiet=True, stream=q)
    p.step("x")
    assert q.getvalue() == "" and p.done == 1
    d = _Stream(False)
    p = Progress(0, stream=d, delay=60.0)  # short runs print nothing
    p.step("x")
    p.close()
    assert d.getvalue() == ""
    u = _Stream(True)
    p = Progress(0, stream=u)  # unknown total: a counter, ended by close()
    p.step("x")
    p.close()
    assert "1it" in u.getvalue() and u.getvalue().endswith("\n")


def test_modal_vtu_on_the_command_line_holds_the_frequencies_and_the_supports(tmp_path, capsys):
    """flexplate modal --vtu: the shapes, each mode's frequency as field data (equal to --json's),
    and the point array ``fixed`` (the simply supported edges' z)."""
    vtu, js = tmp_path / "m.vtu", tmp_path / "m.json"
    assert main(["modal", "--paper-units", "--mesh", "4", "--bc", "SSSS", "--modes", "3", "--vtu", str(vtu), "--json", str(js)]) == 0
    m = meshio.read(vtu)
    f = [mode["f"] for mode in json.loads(js.read_text())["modes"]]
    assert [float(m.field_data[f"mode_{k + 1}_frequency"][0]) for k in range(3)] == pytest.approx(f, rel=1e-15)
    fixed = m.point_data["fixed"]
    on_edge = (np.abs(m.points[:, :2] - 0.5).max(axis=1) > 0.5 - 1e-12)
    # z (the third coordinate) fixed on the edges only; the transverse problem fixes x, y, rz everywhere
    assert np.all(fixed[on_edge, 2] == 1) and np.all(fixed[~on_edge, 2] == 0)
    assert np.all(fixed[:, [0, 1, 5]] == 1) and np.all(fixed[~on_edge, 3:5] == 0)
    # XDMF: the frequencies as grid-centred attributes (field data), read back by read_result
    xdmf = tmp_path / "m.xdmf"
    assert main(["modal", "--paper-units", "--mesh", "4", "--bc", "SSSS", "--modes", "3", "--vtu", str(xdmf)]) == 0
    assert xdmf.read_text().count('Center="Grid"') == 3
    x = vtk.read_result(xdmf)
    assert [float(x.field_data[f"mode_{k + 1}_frequency"][0]) for k in range(3)] == pytest.approx(f, rel=1e-15)
    np.testing.assert_allclose(x.point_data["mode_2"], m.point_data["mode_2"], rtol=0, atol=1e-15)
    assert main(["view", str(xdmf), "--mode", "2"]) == 0


def test_static_vtu_on_the_command_line_holds_the_resultants(tmp_path, capsys):
    """flexplate static --vtu: the paper's cantilever under a unit edge moment (Table 1, nu = 0.3,
    mirror sides): M_xx = 1 and M_yy = nu in every cell, the clamp's reaction balancing it."""
    vtu = tmp_path / "s.vtu"
    assert main(["static", "--element", "dkt-batoz", "--mesh", "4", "--vtu", str(vtu)]) == 0
    m = meshio.read(vtu)
    M = m.cell_data["bending_moment"][0]
    assert np.allclose(M[:, 0], 1.0, rtol=1e-9) and np.allclose(M[:, 1], 0.3, rtol=1e-9)
    assert m.point_data["reaction_force"].shape == (len(m.points), 3)


@pytest.mark.parametrize("bad", ["s.txt", "s"])
def test_a_vtu_path_without_a_mesh_suffix_is_refused_before_the_run(tmp_path, capsys, bad):
    assert main(["static", "--mesh", "4", "--vtu", str(tmp_path / bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--vtu" in err[0] and ".vtu or .xdmf" in err[0]


def test_view_colours_by_any_array(tmp_path, capsys):
    """flexplate view --field: point arrays averaged over each triangle's corners, cell arrays per
    cell (a quad's two triangles carry its value), vector components by index, magnitudes
    without; an unknown array or component is one line, exit 2."""
    from flexplate import modelfile
    from flexplate.post.view import _field_values, _triangles

    text = (ROOT / "examples" / "square_ssss_static.toml").read_text().replace("nx = 16\nny = 16", "nx = 4\nny = 4")
    model = tmp_path / "sq.toml"
    model.write_text(text)
    modelfile.run_file(model, tmp_path / "out", quiet=True, echo=lambda s: None)
    vtu = tmp_path / "out" / "static.vtu"
    m = meshio.read(vtu)
    tri = _triangles(m)
    vm, label = _field_values(m, "von_mises_bottom", tri)
    assert label == "von_mises_bottom"
    np.testing.assert_allclose(vm, m.point_data["von_mises_bottom"][tri].mean(axis=1), rtol=1e-15)
    mx, label = _field_values(m, "bending_moment:0", tri)
    np.testing.assert_allclose(mx, m.point_data["bending_moment"][tri, 0].mean(axis=1), rtol=1e-15)
    w, _ = _field_values(m, "strain_energy_density", tri)
    np.testing.assert_allclose(w, m.cell_data["strain_energy_density"][0], rtol=1e-15)
    r, label = _field_values(m, "reaction_force", tri)
    assert label == "|reaction_force|"
    np.testing.assert_allclose(r, np.linalg.norm(m.point_data["reaction_force"], axis=1)[tri].mean(axis=1))
    assert main(["view", str(vtu), "--field", "von_mises_top"]) == 0
    assert (tmp_path / "out" / "static-von_mises_top.png").stat().st_size > 1000
    for bad in ("nope", "bending_moment:3", "bending_moment:x"):
        capsys.readouterr()
        assert main(["view", str(vtu), "--field", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--field" in err[0]


@pytest.mark.parametrize("element", ["ancf-tp", "ancf-fp", "dkt-spacar", "dkt-batoz"])
def test_elastic_displacement_vanishes_for_a_rigid_motion_and_keeps_the_deformation(element):
    """post.vtk.elastic_displacements: zero (to round-off) for the reference moved rigidly, the
    same for a deformed state and that state moved rigidly (a random rotation and offset), and for
    a bending w = 1e-3 (x - 1/2)^2 of the flat plate (symmetric about its centre: the fit neither
    tilts nor turns it) w minus its mean, along the normal."""
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads, rectangle_triangles
    from flexplate.model import Model
    from flexplate.post.vtk import best_fit_motion, elastic_displacements
    from flexplate.rotations import expmap

    mesh = (rectangle_quads if element.startswith("ancf") else rectangle_triangles)(4, 2, 1.0, 0.5)
    model = Model(mesh, element, Section(Material(1e5, 0.3, 1.0), 0.01), "FFFF", "full")
    el = model.kernel
    R = expmap(np.array([[0.4, -1.1, 0.7]]))[0]
    c = np.array([2.0, -3.0, 0.5])
    q0 = model.q0
    moved = el.rigid_transform(q0, R, c)
    assert np.abs(elastic_displacements(model, moved)).max() < 1e-13
    X = el.node_translations(q0)
    Rf, _, _ = best_fit_motion(X, el.node_translations(moved))
    np.testing.assert_allclose(Rf, R, atol=1e-13)
    q = q0 + 0.01 * np.random.default_rng(3).standard_normal(model.n_dofs)
    np.testing.assert_allclose(elastic_displacements(model, el.rigid_transform(q, R, c)),
                               elastic_displacements(model, q), atol=1e-13)
    w = 1e-3 * (X[:, 0] - 0.5) ** 2
    qd = q0.copy().reshape(mesh.n_nodes, -1)
    qd[:, list(el.position_dofs)[2]] += w
    ue = elastic_displacements(model, qd.ravel())
    np.testing.assert_allclose(ue[:, 2], w - w.mean(), atol=1e-12)
    assert np.abs(ue[:, :2]).max() < 1e-8  # second order in w: the fit's slight turn of the ends


@pytest.mark.slow
def test_view_animates_a_series_into_a_gif(tmp_path, capsys):
    """flexplate view SERIES.pvd: one GIF frame per DataSet of the collection (a swinging
    pendulum's saved states), the frames differing as the plate swings; --field colours them by
    an array; a .mp4 without ffmpeg, --mode with a series, a broken or missing collection, a step
    file without the plate (the rigid bodies' series): one line, exit 2."""
    from PIL import Image, ImageChops

    text = (ROOT / "examples" / "pendulum.toml").read_text().replace("t_end = 1.2", "t_end = 0.4")
    assert '"vtu"]' in text
    model = tmp_path / "p.toml"
    model.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(model), "--out", str(out), "--quiet"]) == 0
    pvd = out / "pendulum.pvd"
    n = pvd.read_text().count("<DataSet")
    assert n >= 5
    capsys.readouterr()
    assert main(["view", str(pvd)]) == 0
    gif = out / "pendulum.gif"
    assert capsys.readouterr().out.strip() == str(gif)
    im = Image.open(gif)
    assert im.n_frames == n
    im.seek(0)
    first = im.convert("RGB")
    im.seek(n - 1)
    assert ImageChops.difference(first, im.convert("RGB")).getbbox() is not None
    assert main(["view", str(pvd), "--field", "von_mises_top", "--fps", "5"]) == 0
    assert Image.open(out / "pendulum-von_mises_top.gif").n_frames == n
    (out / "broken.pvd").write_text("<VTKFile><Collection><DataSet")
    (out / "empty.pvd").write_text("<VTKFile><Collection/></VTKFile>")
    (out / "missing.pvd").write_text('<VTKFile><Collection><DataSet timestep="0" file="gone.vtu"/></Collection>'
                                     "</VTKFile>")
    import matplotlib.animation as animation

    b0 = np.array([[0.0, 0.0, 0.0, 1, 0, 0, 0, 1, 0, 0, 0, 1]], float)
    vtk.write_body_series(out, "bodies", b0, [b0, b0], [0.0, 1.0])
    bad = [[str(out / "bodies.pvd")], [str(pvd), "--mode", "1"], [str(out / "broken.pvd")], [str(out / "empty.pvd")],
           [str(out / "missing.pvd")], [str(pvd), "--out", str(tmp_path / "x.png")], [str(pvd), "--fps", "0"]]
    if not animation.writers.is_available("ffmpeg"):
        bad.append([str(pvd), "--out", str(tmp_path / "x.mp4")])
    for args in bad:
        capsys.readouterr()
        assert main(["view", *args]) == 2, args
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0], (args, err)
    assert not (tmp_path / "x.mp4").exists() and not (tmp_path / "x.png").exists()
    # the default output beside the series is flexplate's: a second view replaces it; a user's file
    # of that name is left alone (one line, exit 2), and an --out given is the user's choice
    assert main(["view", str(pvd)]) == 0
    mine = out / "pendulum-curvature.gif"
    mine.write_bytes(b"the user's own file")
    capsys.readouterr()
    assert main(["view", str(pvd), "--field", "curvature"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists and was not written by flexplate; it is left alone" in err[0]
    assert mine.read_bytes() == b"the user's own file"
    assert main(["view", str(pvd), "--field", "curvature", "--out", str(mine)]) == 0
    assert mine.read_bytes()[:3] == b"GIF"


def test_view_writes_an_mp4_where_ffmpeg_is_installed(tmp_path):
    """With ffmpeg on the PATH, --out SERIES.mp4 writes an ISO media file (its 'ftyp' box)."""
    import matplotlib.animation as animation

    if not animation.writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is not installed (the .mp4 refusal is tested with the GIF)")
    text = (ROOT / "examples" / "pendulum.toml").read_text().replace("t_end = 1.2", "t_end = 0.2")
    model = tmp_path / "p.toml"
    model.write_text(text)
    assert main(["run", str(model), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    mp4 = tmp_path / "swing.mp4"
    assert main(["view", str(tmp_path / "out" / "pendulum.pvd"), "--out", str(mp4)]) == 0
    assert mp4.read_bytes()[4:8] == b"ftyp"


def test_progress_during_a_long_solve_says_it_still_runs():
    """Progress.during: a unit of work longer than the delay gets a line every ``every`` seconds
    (off a terminal), then counts as one step; a short one says nothing; quiet says nothing."""
    import time

    s = _Stream(False)
    p = Progress(0, stream=s, label="modal", delay=0.0, interval=0.0)
    with p.during("eigensolve", every=0.2, first=0.2):
        time.sleep(1.5)
    lines = s.getvalue().splitlines()
    assert len(lines) >= 3 and lines[0].startswith("modal: eigensolve: ") and lines[0].endswith("s ...")
    assert lines[-1].startswith("modal: 1 ") and p.done == 1
    s = _Stream(False)
    p = Progress(0, stream=s, delay=5.0)
    with p.during("quick"):
        pass
    assert s.getvalue() == "" and p.done == 1
    s = _Stream(False)
    with Progress(0, quiet=True, stream=s, delay=0.0).during("x", every=0.1, first=0.1):
        time.sleep(1.2)
    assert s.getvalue() == ""
