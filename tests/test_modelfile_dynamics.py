"""Dynamic analyses in model files (``type = "dynamic"``), checkpoints and ``--resume``,
the new load and boundary forms, and the example model files of every example."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import model_file_error

from flexplate import modelfile
from flexplate.cli import main
from flexplate.reference.closed_form import elastica_tip

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

PENDULUM = '''title = "small pendulum"
element = "{element}"
thickness = 0.01

[geometry]
type = "rectangle"
nx = 2
{pattern}
[material]
E = 1.0e5
nu = 0.3
rho = 1.0

[[analysis]]
type = "dynamic"
name = "swing"
dt = 0.01
t_end = {t_end}
gravity = [0.0, 0.0, -9.81]
pin = [0.0, 0.0]
record_nodes = [[1.0, 1.0]]
checkpoint_every = 5
output = ["json", "csv", "vtu"]
'''


def _pendulum(tmp_path, element="ancf-tp", t_end=0.2, name="pend.toml"):
    pattern = 'pattern = "/"\n' if element.startswith("dkt") else ""
    f = tmp_path / name
    f.write_text(PENDULUM.format(element=element, pattern=pattern, t_end=t_end))
    return f


def _run(model, out, *extra):
    return main(["run", str(model), "--out", str(out), "--quiet", *extra])


def test_pendulum_model_file_writes_every_output_and_balances_energy(tmp_path, capsys):
    f = _pendulum(tmp_path)
    out = tmp_path / "out"
    assert _run(f, out) == 0
    line = capsys.readouterr().out
    assert "swing: dynamic (generalized-alpha, rho_inf = 1), 20 steps of dt = 0.01 s" in line
    doc = json.loads((out / "swing.json").read_text())
    assert doc["subproblem"] == "full" and doc["n_steps"] == 20
    assert doc["pins"] == [{"node": 0, "position": [0.0, 0.0, 0.0]}]
    e = doc["energy"]
    assert e["gravity_released"] > 0 and e["balance"] < 1e-2, e
    assert e["max_drift"] == pytest.approx(e["balance"] * e["gravity_released"])
    rows = (out / "swing.csv").read_text().splitlines()
    assert rows[0] == ("t,kinetic,strain,gravity,energy,px,py,pz,Lx,Ly,Lz,newton_iterations,"
                       "node8_x,node8_y,node8_z")
    data = np.loadtxt(out / "swing.csv", delimiter=",", skiprows=1)
    assert data.shape == (21, 15)
    np.testing.assert_allclose(data[:, 4], data[:, 1] + data[:, 2] + data[:, 3], atol=1e-12)
    assert data[-1, -1] < -0.05  # the far corner falls
    pvd = (out / "swing.pvd").read_text()
    assert pvd.count("<DataSet") == 21 and 'timestep="0.2"' in pvd.replace("0.20000000000000004", "0.2")
    assert len(list(out.glob("swing_*.vtu"))) == 21
    assert (out / "swing.ckpt").is_file() and (out / "swing.ckpt.json").is_file()
    summary = json.loads((out / "summary.json").read_text())
    for fn in summary["analyses"][0]["files"]:
        assert (out / fn).is_file()
    assert not list(out.glob(".*tmp"))


class Interrupt(Exception):
    pass


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_interrupted_run_resumed_gives_the_same_final_state(tmp_path, monkeypatch, element):
    f = _pendulum(tmp_path, element)
    full = tmp_path / "full"
    assert _run(f, full) == 0
    part = tmp_path / "part"
    from flexplate.progress import Progress

    orig = Progress.step

    def step(self, what=""):
        orig(self, what)
        if self.done == 13:  # after the checkpoint at step 10
            raise Interrupt

    monkeypatch.setattr(Progress, "step", step)
    with pytest.raises(Interrupt):
        _run(f, part)
    monkeypatch.setattr(Progress, "step", orig)
    assert (part / "swing.ckpt").is_file() and not (part / "swing.json").exists()
    assert _run(f, part, "--resume") == 0
    a, b = (json.loads((d / "swing.json").read_text()) for d in (full, part))
    assert b["resumed_from_step"] == 10 and a["resumed_from_step"] is None
    np.testing.assert_allclose(b["final_displacement"], a["final_displacement"], rtol=0, atol=1e-13)
    assert (part / "swing.csv").read_text() == (full / "swing.csv").read_text()


def test_resume_extends_a_shorter_run_and_refuses_another_model(tmp_path, capsys):
    short = _pendulum(tmp_path, t_end=0.1)
    out = tmp_path / "out"
    assert _run(short, out) == 0
    longer = _pendulum(tmp_path, t_end=0.2)  # same file name, t_end changed: may go on
    assert _run(longer, out, "--resume") == 0
    ref = tmp_path / "ref"
    assert _run(longer, ref) == 0
    assert (out / "swing.csv").read_text() == (ref / "swing.csv").read_text()
    assert json.loads((out / "swing.json").read_text())["resumed_from_step"] == 10
    # a changed model cannot resume from that checkpoint
    longer.write_text(longer.read_text().replace("E = 1.0e5", "E = 2.0e5"))
    capsys.readouterr()
    assert _run(longer, out, "--resume") == 2
    err = capsys.readouterr().err
    assert "was written by a different model or block" in err and err.count("\n") == 1
    # going back in time neither
    assert _run(_pendulum(tmp_path, t_end=0.05), ref, "--resume") == 2
    assert "beyond t_end = 0.05" in capsys.readouterr().err


_error = model_file_error


def test_bad_dynamic_blocks_give_one_line_errors(tmp_path, capsys):
    base = PENDULUM.format(element="ancf-tp", pattern="", t_end=0.2)
    line = base.splitlines().index("dt = 0.01") + 1
    msg = _error(tmp_path, capsys, base.replace("dt = 0.01", "dt = 0"))
    assert msg == f"flexplate: error: {tmp_path / 'bad.toml'}:{line}: analysis[0].dt: 0.0 is not allowed; allowed: a number > 0"
    msg = _error(tmp_path, capsys, base.replace("dt = 0.01", "dt = 0.01\nrho_inf = 2"))
    assert msg.endswith(f"bad.toml:{line + 1}: analysis[0].rho_inf: 2.0 is not allowed; allowed: 0 <= rho_inf <= 1")
    msg = _error(tmp_path, capsys, base.replace("dt = 0.01", "dtt = 0.01"))
    assert f"bad.toml:{line}: analysis[0].dtt: unknown key 'dtt'; allowed here: dt, t_end, rho_inf" in msg
    cases = {
        "t_end = 0.2": ("t_end = 0.205", "analysis[0].t_end: 0.205 is not allowed; allowed: a whole number of time steps"),
        "pin = [0.0, 0.0]": ("pin = [2.0, 0.0]", "analysis[0].pin: [2.0, 0.0] lies outside the plate's bounding box"),
        "gravity = [0.0, 0.0, -9.81]": ("gravity = [0.0, -9.81]", "analysis[0].gravity: [0.0, -9.81] is not allowed"),
        "record_nodes = [[1.0, 1.0]]": ("record_nodes = [[1.0, 1.0], [0.99, 1.0]]",
                                       "analysis[0].record_nodes[1]: [0.99, 1.0] selects node 8 again"),
        "checkpoint_every = 5": ("checkpoint_every = 5\nload_factor = \"ramp\"",
                                 "analysis[0].load_factor: 'ramp' needs ramp_time"),
        "t_end = 0.2\n": ("t_end = 0.2\nmethod = \"newmark\"\nrho_inf = 0.5\n",
                          "analysis[0].rho_inf: rho_inf applies to method = 'generalized-alpha' only"),
        "pin = [0.0, 0.0]\n": ("pin = [0.0, 0.0]\ninitial_velocity = { omega = [1.0, 0.0, 0.0] , origin = [0.5, 0.5, 0.0] }\n",
                               "analysis[0].initial_velocity: the rigid velocity moves fixed coordinates ['z'] of 1 node(s)"),
    }
    for old, (new, expected) in cases.items():
        assert expected in _error(tmp_path, capsys, base.replace(old, new)), (old, new)
    bad_iv = base.replace("pin = [0.0, 0.0]", "initial_velocity = { spin = [1.0, 0.0, 0.0] }")
    assert "analysis[0].initial_velocity.spin: unknown key 'spin'; allowed here: omega, v, origin" in _error(
        tmp_path, capsys, bad_iv)
    # with drilling = 0 the DKT cannot spin about its normal (drilling rotation fixed)
    dkt = PENDULUM.format(element="dkt-spacar", pattern='pattern = "/"\n', t_end=0.2).replace(
        "pin = [0.0, 0.0]", "initial_velocity = { omega = [0.0, 0.0, 1.0] }")
    assert "drilling = 0 fixes the DKT's drilling rotation rz" in _error(tmp_path, capsys, "drilling = 0.0\n" + dkt)
    assert "drilling: -1.0 is not allowed; allowed: a number >= 0" in _error(tmp_path, capsys, "drilling = -1.0\n" + dkt)
    anc = PENDULUM.format(element="ancf-tp", pattern="", t_end=0.2)
    assert "element 'ancf-tp' has no drilling rotation" in _error(tmp_path, capsys, "drilling = 0.1\n" + anc)
    # the DKT's bending strain: two values, and only on the triangles
    assert ("bad.toml:1: bending_strain: 'unit' is not allowed; allowed: 'eq2', 'unit-edge'"
            in _error(tmp_path, capsys, 'bending_strain = "unit"\n' + dkt))
    assert "bad.toml:1: bending_strain: element 'ancf-tp' has no bending_strain option" in _error(
        tmp_path, capsys, 'bending_strain = "unit-edge"\n' + anc)
    assert "bad.toml:1: membrane: element 'ancf-tp' has no membrane option" in _error(
        tmp_path, capsys, 'membrane = "andes"\n' + anc)
    assert "bad.toml:1: membrane: 'opt' is not allowed; allowed: 'cst', 'andes'" in _error(
        tmp_path, capsys, 'membrane = "opt"\n' + dkt)
    assert "bad.toml:1: drilling: drilling = 0.5 is not allowed with membrane = 'andes'" in _error(
        tmp_path, capsys, 'drilling = 0.5\nmembrane = "andes"\n' + dkt)
    # rigid bodies are checked like every other table (tests/test_modelfile_multibody.py)
    assert "rigid_body[0]: missing key 'name'" in _error(tmp_path, capsys, base + "\n[[rigid_body]]\nmass = 1.0\n")


def test_new_boundary_and_load_forms_are_checked(tmp_path, capsys):
    text = (EXAMPLES / "buckling.toml").read_text().replace("nx = 16", "nx = 4")
    assert "boundary.x0[1]: 'z_x' is not a coordinate of element 'dkt-batoz'; allowed: x, y, z, rx, ry, rz" in _error(
        tmp_path, capsys, text.replace('x0 = ["z", "rx", "x"]', 'x0 = ["z", "z_x", "x"]'))
    assert "boundary.x1: lists a coordinate twice" in _error(
        tmp_path, capsys, text.replace('x1 = ["z", "rx"]', 'x1 = ["z", "z"]'))
    roll = (EXAMPLES / "rollup.toml").read_text().replace("nx = 32", "nx = 4")
    assert "load[0].edge: an edge_moment bends the plate in the x-z plane: it needs an edge along y" in _error(
        tmp_path, capsys, roll.replace('edge = "x1"', 'edge = "y1"'))
    assert "analysis[0].stops[0]: -0.5 is not allowed" in _error(
        tmp_path, capsys, roll.replace("stops = [0.5]", "stops = [-0.5]"))


def test_every_example_has_a_model_file_or_a_reason():
    from flexplate.examples import registry

    reasons = {n: ex.no_model_file for n, ex in registry().items() if ex.no_model_file}
    names = set(registry()) - set(reasons)
    # the multibody examples (rigid bodies and joints) are in examples/multibody/
    files = {p.stem for p in EXAMPLES.glob("*.toml")} | {p.stem for p in (EXAMPLES / "multibody").glob("*.toml")}
    assert names <= files
    assert not set(reasons) & files and all(len(r) > 20 for r in reasons.values())
    assert set(reasons) == set()  # a new one needs a model file, or its reason reviewed here
    assert "examples/multibody/hub.toml" in (Path(__file__).resolve().parent.parent / "docs" / "model-format.md").read_text()


def _run_example(name, tmp_path, replace=()):
    text = (EXAMPLES / f"{name}.toml").read_text()
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    out = tmp_path / name
    assert _run(f, out) == 0
    return out


def test_example_pendulum_toml(tmp_path):
    out = _run_example("pendulum", tmp_path, [("t_end = 1.2", "t_end = 0.4")])
    doc = json.loads((out / "pendulum.json").read_text())
    assert doc["energy"]["balance"] < 1e-2
    data = np.loadtxt(out / "pendulum.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == 11  # t = 0, 0.04, ..., 0.4 (save_every = 4)


def test_example_spinning_toml(tmp_path):
    out = _run_example("spinning", tmp_path)
    data = np.loadtxt(out / "spinning.csv", delimiter=",", skiprows=1)
    t, E, P, L, centre = data[:, 0], data[:, 4], data[:, 5:8], data[:, 8:11], data[:, 12:15]
    assert np.abs(P - P[0]).max() / np.linalg.norm(P[0]) < 1e-8
    assert np.abs(L - L[0]).max() / np.linalg.norm(L[0]) < 5e-3
    assert np.abs(E - E[0]).max() / E[0] < 1e-2
    # the centre node moves uniformly with v = (0.1, 0, 0.2) (it is the plate's centre of mass)
    np.testing.assert_allclose(centre, np.array([0.5, 0.5, 0.0]) + np.outer(t, [0.1, 0.0, 0.2]), atol=1e-8)


def test_example_rollup_toml(tmp_path):
    out = _run_example("rollup", tmp_path)
    doc = json.loads((out / "nonlinear_static.json").read_text())
    lam = doc["load_factors"]
    assert lam[-1] == pytest.approx(1.0) and 0.5 in lam
    u = np.asarray(doc["final_displacement"])
    tip = np.array([1.0, 0.0, 0.0]) + u[np.isclose(_nodes_x(doc, out), 1.0)].mean(axis=0)
    assert np.linalg.norm(tip) < 2e-2  # rolled up: the tip is back at the root (1.2e-2 measured)


def _nodes_x(doc, out):
    import meshio

    m = meshio.read(out / "nonlinear_static_0000.vtu")
    return m.points[:, 0]


def test_example_elastica_toml(tmp_path):
    out = _run_example("elastica", tmp_path)
    doc = json.loads((out / "nonlinear_static.json").read_text())
    lam = np.array(doc["load_factors"])
    import meshio

    x = meshio.read(out / "nonlinear_static_0000.vtu").points[:, 0]
    for k in (1.0, 2.0, 5.0, 10.0):
        i = int(np.argmin(np.abs(lam - k / 10)))
        assert lam[i] == pytest.approx(k / 10)
        u = meshio.read(out / f"nonlinear_static_{i:04d}.vtu").point_data["displacement"]
        tip = np.array([1.0, 0.0, 0.0]) + u[np.isclose(x, 1.0)].mean(axis=0)
        xe, ze, _ = elastica_tip(k)
        assert tip[2] == pytest.approx(ze, rel=1e-2) and tip[0] == pytest.approx(xe, rel=1e-2)


def test_example_buckling_toml(tmp_path):
    out = _run_example("buckling", tmp_path)
    doc = json.loads((out / "buckling.json").read_text())
    D = 1e3 * 0.01**3 / (12 * (1 - 0.3**2))
    assert doc["modes"][0]["load_factor"] == pytest.approx(4 * np.pi**2 * D, rel=1e-2)


def test_example_files_load_with_any_element_of_their_family():
    """rollup's edge_moment is element-independent: the same file runs ANCF on quads."""
    text = (EXAMPLES / "rollup.toml").read_text().replace('element = "dkt-batoz"', 'element = "ancf-tp"')
    text = text.replace('pattern = "diamond"', "").replace("ny = 2", "ny = 1").replace("nx = 32", "nx = 4")
    spec = modelfile.load_text(text, "rollup_ancf.toml")
    (p, term), = spec.load_terms
    from flexplate.loads import evaluate_loads

    f, _ = evaluate_loads(spec.model("full"), [term], spec.model("full").q0)
    assert np.isclose(f.sum(), 0.5235987755982988 * 0.1)  # the slope moments add up to M


# -- a modal initial velocity: initial_velocity = { mode = k, amplitude = A } ---------------------
CANTILEVER = '''title = "cantilever started in a mode"
element = "ancf-tp"
thickness = 0.01

[geometry]
type = "rectangle"
a = 1.0
b = 0.5
nx = 2
ny = 1

[material]
E = 1.0e5
nu = 0.3
rho = 1.0

[boundary]
x0 = "C"

[[analysis]]
type = "dynamic"
name = "vib"
dt = {dt!r}
t_end = {t_end!r}
initial_velocity = {{ mode = 1, amplitude = {amplitude!r} }}
record_nodes = [[1.0, 0.0]]
checkpoint_every = 1000
output = ["json", "csv"]
'''


def _cantilever_modes(n_modes=1, kind=None, bc="CFFF", subproblem="full", extra_fixed=()):
    """The modes of the cantilever, from a Model built here (not by the model file)."""
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.material import Material, Section
    from flexplate.model import Model

    mesh = modelfile.load_text(CANTILEVER.format(dt=0.1, t_end=0.1, amplitude=1.0), "m.toml").mesh
    model = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.3, 1.0), 0.01), bc, subproblem,
                  extra_fixed=tuple(extra_fixed))
    return model, modal(model, ModalSettings(n_modes=n_modes, kind=kind))


def _scaled(model, phi, A):
    """phi scaled to the largest nodal translation speed A (sign free)."""
    return phi * A / np.linalg.norm(model.kernel.node_translations(phi), axis=1).max()


def test_cantilever_started_in_mode_1_vibrates_at_its_frequency_in_its_shape(tmp_path):
    """A clamped-free strip started with v0 = mode 1 (largest nodal speed A = 1 mm/s), dt = T/100,
    3.25 periods. Linear free vibration u = v0 sin(w t) / w: the tip's zero crossings give the
    frequency of the trapezoidal rule (rho_inf = 1), 2/dt atan(w dt/2) = w (1 - 3.3e-4): measured
    within 3e-7 of it; the initial kinetic energy is 1/2 v0^T M v0; the final state (at a peak) is
    mode 1, with the other bending modes below 1e-6 of it; the rest (1.6e-4 of it) is the in-plane
    shortening of the geometric nonlinearity, second order: O(u/L) = 3e-4 relative."""
    model, r = _cantilever_modes(6)
    w, phi, A = float(r.omega[0]), r.shapes[:, 0], 1e-3
    dt = 2 * np.pi / w / 100
    f = tmp_path / "vib.toml"
    f.write_text(CANTILEVER.format(dt=dt, t_end=325 * dt, amplitude=A))
    out = tmp_path / "out"
    assert _run(f, out) == 0
    doc = json.loads((out / "vib.json").read_text())
    m = doc["initial_mode"]
    assert m["mode"] == 1 and m["kind"] == "transverse" and m["amplitude"] == A
    assert m["omega"] == pytest.approx(w, rel=1e-10) and m["period"] == pytest.approx(100 * dt, rel=1e-10)
    assert doc["initial_velocity"] == {"omega": [0.0, 0.0, 0.0], "v": [0.0, 0.0, 0.0], "origin": [0.0, 0.0, 0.0],
                                       "mode": 1, "amplitude": A, "kind": "any"}
    d = np.loadtxt(out / "vib.csv", delimiter=",", skiprows=1)
    assert d.shape[0] == 326
    el = model.kernel
    n = int(np.argmin(np.linalg.norm(model.mesh.nodes - [1.0, 0.0], axis=1)))  # the recorded tip node
    v0 = _scaled(model, phi, A)
    v0 *= np.sign(v0.reshape(-1, el.n_dofs_per_node)[n, el.position_dofs[2]])  # the file's sign: tip up
    M = model.mass()
    assert d[0, 1] == pytest.approx(0.5 * v0 @ (M @ v0), rel=1e-9)  # kinetic energy at t = 0
    assert d[0, 1] == pytest.approx(0.5 * (A / np.linalg.norm(model.kernel.node_translations(phi), axis=1).max())**2,
                                    rel=1e-9)  # phi^T M phi = 1
    E = d[:, 4]
    assert np.abs(E - E[0]).max() < 1e-6 * E[0]  # 1e-9 measured
    # the tip's zero crossings: every half period
    t, z = d[:, 0], d[:, -1]
    tip = v0.reshape(-1, el.n_dofs_per_node)[n, el.position_dofs[2]]  # its initial speed (z)
    assert z[0] == 0.0 and z[1] > 0  # the largest translation component of v0 is positive: the tip's
    i = np.nonzero(np.sign(z[2:]) != np.sign(z[1:-1]))[0] + 1
    tc = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    assert len(tc) == 6
    w_measured = np.pi / np.polyfit(np.arange(len(tc)), tc, 1)[0]
    w_trapezoidal = 2 / dt * np.arctan(w * dt / 2)
    assert abs(w_measured / w - 1) < 4e-4  # 3.29e-4: the period error of the trapezoidal rule at T/100
    assert abs(w_measured / w_trapezoidal - 1) < 3e-6  # 2.5e-7 measured
    # the tip's amplitude: its v0 / w (both tip nodes move alike, at the largest speed A)
    assert tip == pytest.approx(A, rel=1e-9)
    assert np.abs(z).max() == pytest.approx(A / w, rel=1e-4)
    # the shape: the final state (3.25 periods, a peak) projected on the modes
    q = np.load(out / "vib.ckpt")["q"]
    u = q - model.q0
    _, rt = _cantilever_modes(8, "transverse")
    c = rt.shapes.T @ (M @ u)
    assert abs(c[0]) == pytest.approx(np.sqrt(v0 @ (M @ v0)) / w, rel=1e-3)
    assert np.abs(c[1:]).max() < 1e-6 * abs(c[0])  # 1.2e-7 measured
    residual = u - (u @ (M @ phi)) * phi  # all the other modes: the in-plane shortening, O(u/L) = 3e-4
    assert np.sqrt(residual @ (M @ residual)) < 1e-3 * np.sqrt(u @ (M @ u))  # 1.6e-4 measured


def _v0(text, name="iv.toml"):
    """The initial velocity a model file's first (dynamic) block starts from, and the mode's data."""
    spec = modelfile.load_text(text, name)
    runner = spec.analyses[0].runner
    return runner.prepared[0][3], runner.modes.get(0)


def test_modal_initial_velocity_takes_the_blocks_pins_and_adds_the_rigid_field():
    """A free strip pinned at a corner (its model: the pin's translations fixed), started in its
    2nd transverse elastic mode (the three rigid turns about the pin are not counted) plus a rigid
    turn about the pin: v0 = rigid + A phi_2 / max_n |u_n(phi_2)|, phi_2 of a Model built here with
    the same fixed coordinates; the modal part's largest translation component is positive."""
    from flexplate.analysis.dynamic import rigid_velocity

    text = CANTILEVER.format(dt=0.01, t_end=0.01, amplitude=0.02).replace('[boundary]\nx0 = "C"\n', "")
    text = text.replace("{ mode = 1, amplitude = 0.02 }", '{ mode = 2, kind = "transverse", amplitude = 0.02, '
                        'omega = [0.3, -0.2, 0.0] }\npin = [0.0, 0.0]')
    v0, info = _v0(text)
    model, r = _cantilever_modes(2, "transverse", bc="FFFF", extra_fixed=[(0, "x"), (0, "y"), (0, "z")])
    assert r.rigid_modes == 3
    assert info["mode"] == 2 and info["kind"] == "transverse" and info["omega"] == pytest.approx(r.omega[1], rel=1e-10)
    rigid = rigid_velocity(model, model.q0, (0.3, -0.2, 0.0))
    modal_part = v0 - rigid
    el = model.kernel
    u = el.node_translations(modal_part)
    assert np.linalg.norm(u, axis=1).max() == pytest.approx(0.02, rel=1e-12)
    assert u.flat[np.argmax(np.abs(u))] > 0 and np.abs(u[0]).max() == 0.0  # the pinned node does not move
    expected = _scaled(model, r.shapes[:, 1], 0.02)
    expected *= np.sign(expected @ modal_part)
    np.testing.assert_allclose(modal_part, expected, rtol=0, atol=1e-9 * 0.02)
    # the rigid form alone is unchanged (no modal part, no mode data)
    v_rigid, none = _v0(text.replace('mode = 2, kind = "transverse", amplitude = 0.02, ', ""))
    assert none is None
    np.testing.assert_allclose(v_rigid, rigid, rtol=0, atol=1e-15)


def test_modal_initial_velocity_of_a_kind():
    """kind = "inplane": the k-th in-plane mode, = the mode of that rank among all the modes
    (kind = "any", the default), in the plane."""
    text = CANTILEVER.format(dt=0.01, t_end=0.01, amplitude=0.5).replace(
        "mode = 1, amplitude = 0.5", 'mode = 2, amplitude = 0.5, kind = "inplane"')
    v0, info = _v0(text)
    model, r = _cantilever_modes(2, "inplane")
    assert info["kind"] == "inplane" and info["omega"] == pytest.approx(r.omega[1], rel=1e-10)
    assert info["displacement_amplitude"] == pytest.approx(0.5 / r.omega[1], rel=1e-12)
    expected = _scaled(model, r.shapes[:, 1], 0.5)
    np.testing.assert_allclose(v0, expected * np.sign(expected @ v0), rtol=0, atol=1e-9 * 0.5)
    assert np.abs(model.kernel.node_translations(v0)[:, 2]).max() < 1e-9 * 0.5  # in the plane
    # counted among all the modes, the 2nd in-plane one is the 14th
    _, any_kind = _cantilever_modes(14)
    assert [i for i, k in enumerate(any_kind.kind) if k == "inplane"] == [8, 13]
    v14, info14 = _v0(text.replace('mode = 2, amplitude = 0.5, kind = "inplane"', "mode = 14, amplitude = 0.5"))
    assert info14["kind"] == "inplane" and info14["omega"] == pytest.approx(r.omega[1], rel=1e-10)
    np.testing.assert_allclose(v14, v0 * np.sign(v0 @ v14), rtol=0, atol=1e-9 * 0.5)


def test_bad_modal_initial_velocities_give_one_line_errors(tmp_path, capsys):
    base = CANTILEVER.format(dt=0.01, t_end=0.02, amplitude=0.001)
    line = base.splitlines().index("initial_velocity = { mode = 1, amplitude = 0.001 }") + 1
    where = f"bad.toml:{line}: analysis[0].initial_velocity"
    amp = "allowed: a number > 0 (the largest nodal translation speed [m/s])"
    cases = {
        "mode = 0, amplitude = 0.001": ".mode: 0 is not allowed; allowed: an integer >= 1 and <= 10000",
        "mode = 1.5, amplitude = 0.001": ".mode: 1.5 is a number; allowed: an integer >= 1",
        "mode = 60, amplitude = 0.001": ".mode: 60 is not allowed; the block's model (its supports and pins) has 38 "
                                        "free coordinates, hence fewer than 60 elastic modes",
        'mode = 13, amplitude = 0.001, kind = "transverse"': ".mode: 13 is not allowed; the block's model (its "
                                                             "supports and pins) has only 12 elastic transverse "
                                                             "mode(s) (allowed: mode <= 12)",
        "mode = 1, amplitude = 0.0": f".amplitude: 0.0 is not allowed; {amp}",
        "mode = 1, amplitude = -1.0": f".amplitude: -1.0 is not allowed; {amp}",
        "mode = 1, amplitude = inf": f".amplitude: inf is not allowed; {amp}",
        "mode = 1, amplitude = nan": f".amplitude: nan is not allowed; {amp}",
        'mode = 1, amplitude = "fast"': f".amplitude: 'fast' is a string, not a number; {amp}",
        "mode = 1": ": missing key 'amplitude' (a modal initial velocity needs its size",
        "amplitude = 0.001": ".amplitude: amplitude applies to a modal initial velocity only: give mode = k",
        'kind = "transverse"': ".kind: kind applies to a modal initial velocity only",
        'mode = 1, amplitude = 0.001, kind = "bending"': ".kind: 'bending' is not allowed; allowed: 'transverse', "
                                                         "'inplane', 'any'",
        "mode = 1, amplitude = 0.001, modes = 1": ".modes: unknown key 'modes'; allowed here: omega, v, origin, "
                                                  "mode, amplitude, kind",
        # the rigid part is checked as without a mode: it must vanish on the clamped edge
        "mode = 1, amplitude = 0.001, omega = [0.0, 0.0, 1.0]": ": the rigid velocity moves fixed coordinates",
    }
    for new, expected in cases.items():
        msg = _error(tmp_path, capsys, base.replace("mode = 1, amplitude = 0.001", new))
        assert f"{where}{expected}" in msg, (new, msg)
    # a kind the block's sub-problem does not have (one line lower: below the added subproblem)
    sub = base.replace('name = "vib"', 'name = "vib"\nsubproblem = "transverse"').replace(
        "amplitude = 0.001 }", 'amplitude = 0.001, kind = "inplane" }')
    assert (f"bad.toml:{line + 1}: analysis[0].initial_velocity.kind: 'inplane' modes do not exist in the "
            "'transverse' sub-problem; allowed: 'transverse' or 'any'") in _error(tmp_path, capsys, sub)
    # rigid bodies and joints: the modes of the whole system, not sorted by kind
    hub = base.replace("amplitude = 0.001 }", 'amplitude = 0.001, kind = "transverse" }') + (
        '\n[[rigid_body]]\nname = "hub"\nmass = 1.0\ninertia = [0.05, 0.05, 0.1]\nposition = [-0.1, 0.25, 0.0]\n')
    assert (f"{where}.kind: 'transverse' is not allowed with rigid bodies and joints (the modes of the whole "
            "system are not sorted by kind); allowed: 'any'") in _error(tmp_path, capsys, hub)


def test_docs_modal_initial_velocity_snippet_and_errors(tmp_path, capsys):
    """docs/model-format.md: the modal initial_velocity example file loads, with the period and
    amplitude it states, and its error lines are what flexplate prints."""
    docs = (Path(__file__).resolve().parent.parent / "docs" / "model-format.md").read_text()
    text = docs.split("<!-- modal-initial-velocity -->\n```toml\n", 1)[1].split("```", 1)[0]
    spec = modelfile.load_text(text, "vib.toml")
    info = spec.analyses[0].runner.modes[0]
    assert spec.analyses[0].runner.blocks[0]["n_steps"] == 300
    model, r = _cantilever_modes(1)
    assert info["period"] == pytest.approx(1.91, abs=5e-3) and info["omega"] == pytest.approx(r.omega[0], rel=1e-10)
    assert info["displacement_amplitude"] == pytest.approx(3.04e-4, abs=5e-7) and info["node"] in (2, 5)  # the tip
    iv = "initial_velocity = { mode = 1, amplitude = 0.001 }"
    hub = '\n[[rigid_body]]\nname = "hub"\nmass = 1.0\ninertia = [0.05, 0.05, 0.1]\nposition = [-0.1, 0.25, 0.0]\n'
    cases = [text.replace(iv, iv.replace("mode = 1", "mode = 0")),
             text.replace(iv, iv.replace("mode = 1", 'mode = 13, kind = "transverse"')),
             text.replace(iv, iv.replace("0.001", "0.0")),
             text.replace(iv, iv.replace(", amplitude = 0.001", "")),
             text.replace(iv, iv.replace("0.001", '0.001, kind = "transverse"')) + hub]
    for bad in cases:
        msg = _error(tmp_path, capsys, bad, name="vib.toml")
        line = msg.replace(str(tmp_path / "vib.toml"), "vib.toml")
        assert line in docs, line


SPIN_STRIP = """title = "strip on a spinning hub"
element = "{element}"
thickness = 0.01
subproblem = "{sub}"

[geometry]
type = "rectangle"
a = 1.0
b = 0.1
nx = 8
ny = {ny}
{pattern}
[material]
E = 1.0e5
nu = 0.0
rho = 1.0

[boundary]
x0 = "C"

[[analysis]]
type = "modal"
name = "rest"
n_modes = 6

[[analysis]]
type = "modal"
name = "plain"
n_modes = 6
spin = {{ rate = 3.0, coriolis = false }}

[[analysis]]
type = "modal"
name = "coriolis"
n_modes = 6
spin = {{ rate = 3.0 }}
"""


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_spinning_modal_blocks_equal_the_api(tmp_path, element):
    """modal blocks with spin = {rate, coriolis}: the centrifugal equilibrium and the modes about it,
    without and with the Coriolis coupling, equal flexplate's API on the same model; the block after
    them sees the reference frames again (the DKT's)."""
    from flexplate.analysis.modal import ModalSettings, gyroscopic_modal, modal
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.loads import Centrifugal

    tri = element.startswith("dkt")
    text = SPIN_STRIP.format(element=element, sub="full", ny=2 if tri else 1,
                             pattern='pattern = "diamond"\n' if tri else "")
    f = tmp_path / "spin.toml"
    f.write_text(text + '\n[[analysis]]\ntype = "modal"\nname = "again"\nn_modes = 6\n')
    out = tmp_path / "out"
    assert _run(f, out) == 0
    res = {n: json.loads((out / f"{n}.json").read_text()) for n in ("rest", "plain", "coriolis", "again")}
    model = modelfile.load(f).model("full")
    cen = Centrifugal(3.0)
    q = solve_static(model, [cen], NewtonSettings(n_steps=4)).q
    _, Kc = cen.evaluate(model, q)
    plain = modal(model, ModalSettings(6), q=q, extra_stiffness=-Kc)
    gyro = gyroscopic_modal(model, (0.0, 0.0, 3.0), n_modes=6, q=q, extra_stiffness=-Kc)
    np.testing.assert_allclose([m["omega"] for m in res["plain"]["modes"]], plain.omega, rtol=1e-9)
    np.testing.assert_allclose([m["omega"] for m in res["coriolis"]["modes"]], gyro.omega, rtol=1e-9)
    assert res["plain"]["modes"][0]["omega"] > 1.4 * res["rest"]["modes"][0]["omega"]  # centrifugal stiffening
    np.testing.assert_allclose([m["omega"] for m in res["again"]["modes"]], [m["omega"] for m in res["rest"]["modes"]],
                               rtol=1e-12)
    spin = res["coriolis"]["spin"]
    assert {k: spin[k] for k in ("rate", "axis", "centre", "coriolis")} == {"rate": 3.0, "axis": [0.0, 0.0, 1.0],
                                                                             "centre": [0.0, 0.0, 0.0], "coriolis": True}
    assert 0 < spin["stretch"] < 1e-3


def test_spinning_modal_block_errors(tmp_path, capsys):
    base = SPIN_STRIP.format(element="ancf-tp", sub="full", ny=1, pattern="")
    err = model_file_error(tmp_path, capsys, SPIN_STRIP.format(element="ancf-tp", sub="transverse", ny=1, pattern=""))
    assert "analysis[1].spin: a spinning plate moves in 3-D" in err
    err = model_file_error(tmp_path, capsys, base.replace("spin = { rate = 3.0 }", 'spin = { rate = 3.0 }\nkind = "transverse"'))
    assert "analysis[2].spin: the modes with the Coriolis coupling are complex" in err
    err = model_file_error(tmp_path, capsys, base.replace("spin = { rate = 3.0 }", "spin = { rate = 3.0, axle = [0, 0, 1] }"))
    assert "analysis[2].spin.axle: unknown key 'axle'; allowed here: rate, axis, coriolis, n_steps" in err
    err = model_file_error(tmp_path, capsys, base.replace("spin = { rate = 3.0 }", "spin = 3.0"))
    assert "analysis[2].spin: 3.0 is not allowed; allowed: a table" in err
    err = model_file_error(tmp_path, capsys, base.replace("spin = { rate = 3.0 }", "spin = { axis = [0, 0, 1] }"))
    assert "analysis[2].spin" in err and "rate" in err


@pytest.mark.slow
def test_example_campbell_toml(tmp_path):
    """examples/campbell.toml against flexplate example campbell: the same flapwise and lead-lag
    (Coriolis) frequencies at 2 and 4 rad/s."""
    from flexplate.examples.dynamics import campbell

    out = _run_example("campbell", tmp_path)
    ref = campbell("ancf-tp", 16, rates=(0.0, 2.0, 4.0))["series"]
    for k, name in ((1, "spin2"), (2, "spin4")):
        om = [m["omega"] for m in json.loads((out / f"{name}.json").read_text())["modes"]]
        assert min(abs(w - ref["flapwise_coriolis"][k]) for w in om) < 1e-9 * ref["flapwise_coriolis"][k]
        assert min(abs(w - ref["chordwise_coriolis"][k]) for w in om) < 1e-9 * ref["chordwise_coriolis"][k]


def test_newton_key_runs_the_modified_iteration_and_is_checked(tmp_path, capsys):
    """``newton = "modified"`` in a dynamic block: the run's JSON records it, its final state is
    full Newton's to the tolerance, and a bad value is a one-line error."""
    full = _pendulum(tmp_path, name="full.toml")
    modified = tmp_path / "modified.toml"
    modified.write_text(full.read_text().replace("checkpoint_every = 5", 'checkpoint_every = 5\nnewton = "modified"'))
    assert _run(full, tmp_path / "f") == 0 and _run(modified, tmp_path / "m") == 0
    doc_f = json.loads((tmp_path / "f" / "swing.json").read_text())
    doc_m = json.loads((tmp_path / "m" / "swing.json").read_text())
    assert doc_f["settings"]["newton"] == "full" and doc_m["settings"]["newton"] == "modified"
    a = np.genfromtxt(tmp_path / "f" / "swing.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "m" / "swing.csv", delimiter=",", names=True)
    assert b["newton_iterations"][1:].sum() > a["newton_iterations"][1:].sum()  # more, cheaper iterations
    for name in set(a.dtype.names) - {"newton_iterations"}:
        np.testing.assert_allclose(b[name], a[name], rtol=1e-6, atol=1e-9, err_msg=name)
    base = PENDULUM.format(element="ancf-tp", pattern="", t_end=0.2)
    msg = _error(tmp_path, capsys, base.replace("dt = 0.01", 'dt = 0.01\nnewton = "quasi"'))
    assert "analysis[0].newton: 'quasi' is not allowed; allowed: 'full', 'modified'" in msg
