"""Rigid bodies and joints in model files (``[[rigid_body]]``, ``[[joint]]``): the hub and
free-hub examples against the elimination and the invariants, prescribed motions, resume,
and the one-line errors."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import model_file_error

from flexplate import modelfile
from flexplate.cli import main

MULTIBODY = Path(__file__).resolve().parent.parent / "examples" / "multibody"


def _run(model, out, *extra):
    return main(["run", str(model), "--out", str(out), "--quiet", *extra])


def _example(tmp_path, name, replace=()):
    text = (MULTIBODY / f"{name}.toml").read_text()
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    return f


def _csv(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def test_every_multibody_example_is_run_by_a_test():
    assert {p.stem for p in MULTIBODY.glob("*.toml")} == {"hub", "free_hub", "hanging_plate"}


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_free_hub_on_a_revolute_joint_conserves_angular_momentum_about_its_axis(tmp_path, element):
    """tests/test_multibody.py test_strip_welded_to_a_free_hub_on_a_revolute_joint as a model file."""
    rep = [] if element == "ancf-tp" else [('element = "ancf-tp"', 'element = "dkt-spacar"'),
                                           ("ny = 1\n", 'ny = 1\npattern = "/"\n')]
    f = _example(tmp_path, "free_hub", rep)
    out = tmp_path / "out"
    assert _run(f, out) == 0
    d = _csv(out / "free_hub.csv")
    c = np.array([-0.1, 0.05, 0.0])
    Lz = d["Lz"] - (c[0] * d["py"] - c[1] * d["px"])  # about the joint's axis through the hub centre
    assert np.abs(Lz - Lz[0]).max() < 1e-3 * abs(Lz[0])
    E = d["energy"]
    assert np.abs(E - E[0]).max() < 1e-4 * E[0]
    assert d["joint_residual"].max() < 1e-12
    assert d["strain"].max() < 1e-5 * d["kinetic"][0]  # centrifugal strain rho w^2 L^2 / E = 4e-5
    # the hub turned by about 2 rad about z and stayed on its axis
    assert np.abs(d["hub_d1z"]).max() < 1e-10
    assert np.abs(np.c_[d["hub_x"], d["hub_y"], d["hub_z"]] - c).max() < 1e-12
    assert np.arctan2(d["hub_d1y"][-1], d["hub_d1x"][-1]) == pytest.approx(2.0, rel=2e-2)
    doc = json.loads((out / "free_hub.json").read_text())
    assert doc["joints"]["max_residual"] < 1e-12 and doc["rigid_bodies"][0]["name"] == "hub"
    np.testing.assert_allclose(doc["rigid_bodies"][0]["final"]["axes"][2], [0, 0, 1], atol=1e-10)


@pytest.mark.slow
def test_hub_model_file_equals_the_clamped_hub_example(tmp_path):
    """The hub example's setup, shortened to t = 1 s (in the spin-up): the prescribed hub with the
    root edge welded to it by fixed joints (multipliers) gives the example's elimination (the edge
    clamped and moved by Element.rigid_configuration) to round-off, once the elimination clamps all
    nine ANCF coordinates as the fixed joint does ("C" leaves the axial gradient x_x free); the
    hub's axes follow the angle theta(t) to round-off."""
    from flexplate.analysis.dynamic import DynamicSettings, integrate, rigid_velocity
    from flexplate.loads import NodalForce
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads
    from flexplate.model import Model
    from flexplate.rotations import expmap

    f = _example(tmp_path, "hub", [("t_end = 8.0", "t_end = 1.0")])
    out = tmp_path / "out"
    assert _run(f, out) == 0
    d = _csv(out / "hub.csv")
    t = d["t"]
    assert len(t) == 51 and d["joint_residual"].max() < 1e-12
    from flexplate.multibody import PrescribedMotion

    spin = PrescribedMotion(axis=(0.0, 0.0, 1.0), rate=3.0, spin_up=3.0)
    ang = np.array([spin.angle(tk)[0] for tk in t])
    np.testing.assert_allclose(np.c_[d["hub_d1x"], d["hub_d1y"]], np.c_[np.cos(ang), np.sin(ang)], atol=1e-13)
    # the elimination, as flexplate.examples.dynamics.hub runs it (with the file's tip load)
    mesh = rectangle_quads(16, 1, 1.0, 0.1)
    model = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "CFFF", "full",
                  tuple((int(n), "x_x") for n in mesh.node_set("x0")))
    el, ez = model.kernel, np.array([0.0, 0.0, 1.0])

    def spun(a):
        return el.rigid_configuration(expmap((ez * a)[None])[0], np.zeros(3))

    def prescribed(tk):
        a, rate, acc = spin.angle(tk)
        q = spun(a)
        w1 = rigid_velocity(model, q, ez)
        w2 = (rigid_velocity(model, spun(a + 1e-5), ez) - rigid_velocity(model, spun(a - 1e-5), ez)) / 2e-5
        return q, rate * w1, acc * w1 + rate**2 * w2

    tip = mesh.node_set("x1")
    r = integrate(model, DynamicSettings(dt=0.02, t_end=1.0, rho_inf=0.9), prescribed=prescribed,
                  loads=[NodalForce(tip, (0.0, 0.0, 5.0e-6))])
    z_ref = np.array([el.node_translations(q)[tip, 2] for q in r.q])
    z = np.c_[d["node16_z"], d["node33_z"]]
    assert np.abs(z_ref).max() > 1e-4  # the tip load has set the strip vibrating
    assert np.abs(z - z_ref).max() < 1e-11  # 7e-13 measured (the CSV has 12 digits)
    xy_ref = np.array([el.node_translations(q)[tip, :2] for q in r.q])
    np.testing.assert_allclose(np.c_[d["node16_x"], d["node16_y"]], xy_ref[:, 0], atol=1e-10)  # 6e-12 measured


SLIDE = """title = "strip welded to a hub that slides uniformly"
element = "ancf-tp"
thickness = 0.01

[geometry]
type = "rectangle"
a = 1.0
b = 0.1
nx = 3
ny = 1

[material]
E = 1.0e5
nu = 0.3
rho = 1.0

[[rigid_body]]
name = "hub"
mass = 1.0
inertia = [0.1, 0.1, 0.1]
position = [0.0, 0.05, 0.0]
prescribed = { velocity = [0.3, -0.1, 0.2] }

[[joint]]
type = "fixed"
node_set = "x0"
body = "hub"

[[analysis]]
type = "dynamic"
name = "slide"
dt = 0.05
t_end = 1.0
initial_velocity = { v = [0.3, -0.1, 0.2] }
record_nodes = [[1.0, 0.0]]
output = ["json", "csv"]
"""


def test_prescribed_translation_carries_a_welded_strip_rigidly(tmp_path):
    """cf. tests/test_multibody.py test_prescribed_body_carries_a_welded_strip_rigidly."""
    text = SLIDE
    f = tmp_path / "slide.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert _run(f, out) == 0
    d = _csv(out / "slide.csv")
    vel = np.array([0.3, -0.1, 0.2])
    np.testing.assert_allclose(np.c_[d["node3_x"], d["node3_y"], d["node3_z"]],
                               np.array([1.0, 0.0, 0.0]) + np.outer(d["t"], vel), atol=1e-10)
    np.testing.assert_allclose(np.c_[d["hub_x"], d["hub_y"], d["hub_z"]],
                               np.array([0.0, 0.05, 0.0]) + np.outer(d["t"], vel), atol=1e-14)
    assert d["strain"].max() < 1e-20
    np.testing.assert_allclose(d["px"], 0.3 * (1.0 + 0.1 * 0.01), rtol=1e-12)  # hub + strip


class Interrupt(Exception):
    pass


def test_multibody_run_resumes_to_the_same_csv(tmp_path, monkeypatch):
    f = _example(tmp_path, "free_hub", [("t_end = 1.0", "t_end = 0.3"), ("output = [\"json\", \"csv\"]",
                                                                         "output = [\"json\", \"csv\"]\ncheckpoint_every = 10")])
    full = tmp_path / "full"
    assert _run(f, full) == 0
    from flexplate.progress import Progress

    orig = Progress.step

    def step(self, what=""):
        orig(self, what)
        if self.done == 13:
            raise Interrupt

    monkeypatch.setattr(Progress, "step", step)
    part = tmp_path / "part"
    with pytest.raises(Interrupt):
        _run(f, part)
    monkeypatch.setattr(Progress, "step", orig)
    assert _run(f, part, "--resume") == 0
    assert json.loads((part / "free_hub.json").read_text())["resumed_from_step"] == 10
    assert (part / "free_hub.csv").read_text() == (full / "free_hub.csv").read_text()


def test_orientation_as_rows_or_rotation_vector():
    base = (MULTIBODY / "free_hub.toml").read_text().replace("nx = 4", "nx = 1")
    c, s_ = float(np.cos(0.3)), float(np.sin(0.3))
    rows = base.replace("inertia = [0.05, 0.05, 0.1]",
                        f"inertia = [0.05, 0.05, 0.1]\norientation = [[{c!r}, {-s_!r}, 0.0], [{s_!r}, {c!r}, 0.0], "
                        "[0.0, 0.0, 1.0]]")
    vec = base.replace("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\norientation = [0.0, 0.0, 0.3]")
    R = [modelfile.load_text(t, "o.toml").analyses[0].runner.bodies[0]["orientation"] for t in (rows, vec)]
    np.testing.assert_allclose(R[0], R[1], atol=1e-15)
    np.testing.assert_allclose(R[0][:, 0], [c, s_, 0.0], atol=1e-15)


_error = model_file_error


def test_bad_bodies_and_joints_give_one_line_errors(tmp_path, capsys):
    base = (MULTIBODY / "free_hub.toml").read_text()
    lines = base.splitlines()
    line = lines.index("mass = 1.0") + 1
    msg = _error(tmp_path, capsys, base.replace("mass = 1.0", "mass = 0.0"))
    assert msg == (f"flexplate: error: {tmp_path / 'bad.toml'}:{line}: rigid_body[0].mass: 0.0 is not allowed; "
                   "allowed: a mass > 0 [kg]")
    hub_joint = 'type = "fixed"                       # the strip\'s root edge welded to the hub\nnode_set = "x0"\n' \
        'body = "hub"'
    assert hub_joint in base
    cases = [
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.2]",
         "rigid_body[0].inertia: [0.05, 0.05, 0.2] is not allowed; allowed: three principal moments [J1, J2, J3] > 0 "
         "[kg m^2] about the centre of mass, with J_i <= J_j + J_k (triangle inequality) (here J3 = 0.2 > J1 + J2 = 0.1)"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, -0.05, 0.1]",
         "rigid_body[0].inertia[1]: -0.05 is not allowed; allowed: a number > 0 [kg m^2]"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.1]", "rigid_body[0].inertia: [0.05, 0.1] is not allowed"),
        ("mass = 1.0", "mass = 1.0\ncolour = 3", "rigid_body[0].colour: unknown key 'colour'; allowed here: name, "
         "mass, inertia, position, orientation, prescribed"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\norientation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]",
         "rigid_body[0].orientation: [[1, 0, 0], [0, 1, 0], [0, 0, -1]] is not a rotation (det = -1 (a reflection))"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\norientation = [[1, 0, 0], [0, 2, 0], [0, 0, 1]]",
         "is not a rotation (R^T R differs from I by 3)"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\nprescribed = { spin = { axis = [0, 0, 0], "
         "rate = 1.0 } }", "rigid_body[0].prescribed.spin.axis: [0.0, 0.0, 0.0] is not allowed; allowed: an array of 3 "
         "numbers [x, y, z], not all zero"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\nprescribed = { spin = { axis = [0, 0, 1] } }",
         "rigid_body[0].prescribed.spin: missing key 'rate'"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\nprescribed = { turn = 1 }",
         "rigid_body[0].prescribed.turn: unknown key 'turn'; allowed here: spin, velocity"),
        ("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\nprescribed = { spin = { axis = [0, 0, 1], "
         "rate = 1.0, spin_up = -1.0 } }", "rigid_body[0].prescribed.spin.spin_up: -1.0 is not allowed; allowed: a time >= 0"),
        ('type = "revolute"', 'type = "ball"', "joint[0].type: 'ball' is not allowed; allowed: 'spherical', "
         "'revolute', 'fixed', 'hinge'"),
        (hub_joint, hub_joint.replace('body = "hub"', 'body = "hbu"'),
         "joint[1].body: unknown body 'hbu'; allowed: the [[rigid_body]] names 'hub'"),
        (hub_joint, hub_joint.replace('node_set = "x0"', 'node_set = "root"'),
         "joint[1].node_set: unknown node set 'root'; this mesh has x0, x1, y0, y1"),
        (hub_joint, hub_joint.replace('node_set = "x0"', 'node = [2.0, 0.0]'),
         "joint[1].node: [2.0, 0.0] lies outside the plate's bounding box [0, 1] x [0, 0.1]"),
        (hub_joint, hub_joint.replace('node_set = "x0"\n', ""),
         "joint[1]: a fixed joint welds plate nodes to body: give node = [x, y] or node_set = \"name\""),
        (hub_joint, hub_joint.replace('node_set = "x0"', 'node_set = "x0"\npoint = [0, 0, 0]'),
         "joint[1].point: unknown key 'point'; allowed here: node, node_set, body, type"),
        ("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 1.0]\nground = [0.0, 0.0, 0.0]",
         "joint[0]: the joint's ends are 0.111803 m apart in the initial configuration (body 'hub' point "
         "[0.0, 0.0, 0.0] and ground [0.0, 0.0, 0.0]); a joint must be assembled"),
        ("axis = [0.0, 0.0, 1.0]\n", "", "joint[0]: missing key 'axis'"),
    ]
    for old, new, expected in cases:
        assert old in base, old
        assert expected in _error(tmp_path, capsys, base.replace(old, new)), (old, new)
    # spherical joints: two ends, assembled
    sph = base.replace('[[joint]]\ntype = "fixed"', '[[joint]]\ntype = "spherical"\nnode = [1.0, 0.0]\n{end}\n\n'
                       '[[joint]]\ntype = "fixed"')
    assert "joint[1]: a spherical joint joins two ends; this one names 1 (node)" in _error(
        tmp_path, capsys, sph.replace("{end}", ""))
    assert "joint[1]: a spherical joint joins two ends; this one names 3 (node, body, ground)" in _error(
        tmp_path, capsys, sph.replace("{end}", 'body = "hub"\nground = [1.0, 0.0, 0.0]'))
    assert ("joint[1]: the joint's ends are 0.5 m apart in the initial configuration (node 4 at [1.0, 0.0, 0.0] and "
            "ground [1.0, 0.0, 0.5])") in _error(tmp_path, capsys, sph.replace("{end}", "ground = [1.0, 0.0, 0.5]"))
    assert "joint[1].point: point is a point of body (in its body axes); this joint has no body" in _error(
        tmp_path, capsys, sph.replace("{end}", "ground = [1.0, 0.0, 0.0]\npoint = [0, 0, 0]"))
    # a joint on a support is redundant
    assert ("joint[1].node_set: node 0 at [0.0, 0.0, 0.0] has fixed coordinates ['x', 'y', 'z'] ([boundary] or pin); "
            "a joint on it would be redundant") in _error(tmp_path, capsys, base.replace(
                "rho_inf = 1.0", "rho_inf = 1.0\npin = [0.0, 0.0]").replace("initial_velocity", "# initial_velocity"))
    # the DKT with its drilling rotation fixed cannot carry a fixed joint
    dkt = base.replace('element = "ancf-tp"', 'drilling = 0.0\nelement = "dkt-spacar"').replace(
        "ny = 1\n", 'ny = 1\npattern = "/"\n').replace("initial_velocity", "# initial_velocity")
    assert ("joint[1].type: a fixed joint turns its nodes about the plate normal, but element 'dkt-spacar' has its "
            "drilling rotation rz fixed (drilling = 0); allowed: drilling > 0") in _error(tmp_path, capsys, dkt)
    # prescribed bodies: a joint to the ground holds nothing
    presc = base.replace("inertia = [0.05, 0.05, 0.1]", "inertia = [0.05, 0.05, 0.1]\nprescribed = { velocity = "
                         "[1.0, 0.0, 0.0] }")
    assert "joint[0].body: both ends of the joint are prescribed or ground (body 'hub' is prescribed)" in _error(
        tmp_path, capsys, presc)
    # rigid bodies need the full problem and dynamic analyses only
    assert "analysis[0].subproblem: 'transverse' is not allowed with rigid bodies and joints; allowed: 'full'" in \
        _error(tmp_path, capsys, base.replace("rho_inf = 1.0", 'rho_inf = 1.0\nsubproblem = "transverse"'))
    assert ("rigid_body[0]: [[rigid_body]] tables are not yet supported by this version of flexplate in buckling "
            "analyses (analysis[1]); rigid bodies and joints enter the dynamic, nonlinear_static, static, modal analyses "
            "only: put the buckling analysis in a model file of its own") in _error(
                tmp_path, capsys, base + '\n[[analysis]]\ntype = "buckling"\n')
    assert "rigid_body[1].name: 'hub' is used by an earlier rigid body; names must be unique" in _error(
        tmp_path, capsys, base.replace("[[joint]]", '[[rigid_body]]\nname = "hub"\nmass = 1.0\n'
                                       'inertia = [1.0, 1.0, 1.0]\n\n[[joint]]', 1))
    assert "rigid_body: must be an array of tables [[rigid_body]]" in _error(
        tmp_path, capsys, "rigid_body = 3\n" + base.split("[[rigid_body]]")[0] + "[[analysis]]" + base.split(
            "[[analysis]]")[1])


# -- statics and modes with rigid bodies and joints (analysis.constrained) ------------------------
G = 9.81
ANCF_ALL = '["x", "y", "z", "x_x", "y_x", "z_x", "x_y", "y_y", "z_y"]'

#: a tiny carrier plate, every coordinate fixed: it takes no part (a model file needs a plate)
CARRIER = """element = "ancf-tp"
thickness = 0.01
subproblem = "full"                  # the statics and modes of bodies and joints (dynamic blocks: the default)

[geometry]
type = "rectangle"
a = 0.1
nx = 1

[material]
E = 1.0e5
nu = 0.3
rho = 1.0

[boundary]
x0 = {all}
x1 = {all}
"""
PENDULUM = 'title = "a rigid body on a spherical joint"\n' + CARRIER + """
[[rigid_body]]
name = "bob"
mass = 2.0
inertia = [0.1, 0.12, 0.05]
position = {position}
orientation = {orientation}

[[joint]]
type = "spherical"                   # the pivot; the body point is placed where the ground point is
body = "bob"
ground = [0.0, 0.0, 0.0]
"""
HANG_AND_SWING = """
[[analysis]]
type = "nonlinear_static"
name = "hang"
gravity = [0.0, 0.0, -9.81]
n_steps = {n_steps}
output = ["json", "csv"]

[[analysis]]
type = "modal"
name = "swing"
gravity = [0.0, 0.0, -9.81]
output = ["json", "csv"]
"""
M_BOB, D_BOB, J_BOB = 2.0, 0.5, (0.1, 0.12, 0.05)


def _pendulum_text(psi=(0.0, 0.0, 0.0), n_steps=1, blocks=None):
    """The body's centre of mass D_BOB from the pivot (the origin) along -R e3, R = exp(psi)."""
    from flexplate.rotations import expmap

    R = expmap(np.array([psi], float))[0]
    x = -R @ np.array([0.0, 0.0, D_BOB])
    text = PENDULUM.format(all=ANCF_ALL, position=[float(c) for c in x], orientation=[float(c) for c in psi])
    return text + (HANG_AND_SWING.format(n_steps=n_steps) if blocks is None else blocks)


def _json(path):
    return json.loads(Path(path).read_text())


def _pendulum_omega2(sign=1.0):
    return np.sort([sign * M_BOB * G * D_BOB / (J_BOB[i] + M_BOB * D_BOB**2) for i in (0, 1)])


def test_pendulum_model_file_swings_at_the_closed_form_frequencies(tmp_path):
    """tests/test_constrained.py's hanging pendulum as a model file: the equilibrium block finds the
    joint carrying the weight, the modal block (about that equilibrium: the restoring stiffness is all
    the joint's geometric stiffness) omega^2 = m g d / (J_i + m d^2) about the two horizontal axes and
    the free spin about the vertical; the bodies' mode components are a rotation theta about the pivot,
    translation theta x (-d e3), M-normalized: m |u|^2 + J theta . theta = 1."""
    f = tmp_path / "pendulum.toml"
    f.write_text(_pendulum_text())
    out = tmp_path / "out"
    assert _run(f, out) == 0
    hang = _json(out / "hang.json")
    assert hang["load_factors"] == [0.0, 1.0]
    bob = hang["rigid_bodies"][0]
    np.testing.assert_allclose(bob["final"]["position"], [0.0, 0.0, -D_BOB], atol=1e-12)
    (reaction,) = hang["joints"]["reactions"]
    assert reaction["joint"] == "joint[0]" and reaction["on"] == "body 'bob'"
    np.testing.assert_allclose(reaction["force"], [0.0, 0.0, M_BOB * G], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(reaction["moment"], [0.0, 0.0, 0.0], atol=1e-12)  # the pivot is above the centre
    assert hang["system"]["constraint_equations"] == 9 and hang["system"]["free_coordinates"] == 12
    assert _csv(out / "hang.csv")["joint_residual"].max() < 1e-12
    swing = _json(out / "swing.json")
    assert swing["state"]["about"] == "equilibrium" and swing["state"]["load_factor"] == pytest.approx(1.0)
    assert swing["rigid_modes"] == 1 and swing["unstable_modes"] == 0 and swing["dofs"] == 3
    modes = swing["modes"]
    assert len(modes) == 2
    np.testing.assert_allclose([m["omega2"] for m in modes], _pendulum_omega2(), rtol=1e-10)
    np.testing.assert_allclose([m["f"] for m in modes], np.sqrt(_pendulum_omega2()) / (2 * np.pi), rtol=1e-10)
    for m, axis in zip(modes, (1, 0)):  # the lower frequency swings about y (J2 = 0.12 > J1)
        u, th = np.array(m["bodies"]["bob"]["translation"]), np.array(m["bodies"]["bob"]["rotation"])
        assert abs(th[axis]) > 1 and np.abs(np.delete(th, axis)).max() < 1e-9
        np.testing.assert_allclose(u, np.cross(th, [0.0, 0.0, -D_BOB]), atol=1e-9)
        assert M_BOB * u @ u + np.dot(J_BOB, th**2) == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(_csv(out / "swing.csv")["omega2"], _pendulum_omega2(), rtol=1e-10)
    summary = _json(out / "summary.json")
    assert [a["name"] for a in summary["analyses"]] == ["hang", "swing"]


def test_tilted_pendulum_comes_to_rest_hanging_and_swings_alike(tmp_path):
    """From 0.63 rad off the vertical the equilibrium block's load control brings the body to hang
    below the pivot (d3 vertical); the modes about that equilibrium are the closed-form ones (the
    spin about the vertical is rigid up to the equilibrium's residual, omega^2 ~ 1e-8: rigid_tol)."""
    f = tmp_path / "tilted.toml"
    text = _pendulum_text((0.6, 0.2, 0.0), n_steps=4)
    f.write_text(text.replace('name = "swing"', 'name = "swing"\nrigid_tol = 1e-7'))
    out = tmp_path / "out"
    assert _run(f, out) == 0
    bob = _json(out / "hang.json")["rigid_bodies"][0]
    assert np.linalg.norm(bob["initial"]["position"][:2]) > 0.25
    np.testing.assert_allclose(bob["final"]["position"], [0.0, 0.0, -D_BOB], atol=1e-9)
    d3 = np.array(bob["final"]["axes"])[:, 2]
    assert np.abs(d3[:2]).max() < 1e-9 and abs(d3[2]) == pytest.approx(1.0, abs=1e-9)
    swing = _json(out / "swing.json")
    assert swing["rigid_modes"] == 1
    np.testing.assert_allclose([m["omega2"] for m in swing["modes"]], _pendulum_omega2(), rtol=1e-8)
    np.testing.assert_allclose(swing["state"]["joint_reactions"][0]["force"], [0.0, 0.0, M_BOB * G], atol=1e-9)


def test_inverted_pendulum_modes_are_unstable(tmp_path):
    """Balanced above the pivot: the equilibrium holds, and its two swings are unstable,
    omega^2 = -m g d / (J_i + m d^2) (omega and f null in the results)."""
    f = tmp_path / "inverted.toml"
    f.write_text(_pendulum_text((np.pi, 0.0, 0.0)))
    out = tmp_path / "out"
    assert _run(f, out) == 0
    swing = _json(out / "swing.json")
    assert swing["unstable_modes"] == 2 and swing["rigid_modes"] == 1
    np.testing.assert_allclose([m["omega2"] for m in swing["modes"]], _pendulum_omega2(-1.0), rtol=1e-10)
    assert all(m["omega"] is None and m["f"] is None for m in swing["modes"])
    assert [a["f"] for a in _json(out / "summary.json")["analyses"] if a["name"] == "swing"] == [[None, None]]


STRIP = """title = "a strip {how}"
element = "{element}"
thickness = 0.01
subproblem = "full"

[geometry]
type = "rectangle"
a = 1.0
b = 0.1
nx = 4
ny = 1
{pattern}
[material]
E = 1.0e5
nu = 0.3
rho = 1.0
"""
HUB = """
[[rigid_body]]
name = "hub"
mass = 1.0
inertia = [0.05, 0.05, 0.1]
position = [-0.1, 0.05, 0.0]
prescribed = { velocity = [0.0, 0.0, 0.0] }   # held still: at rest, a prescribed body keeps its initial pose

[[joint]]
type = "fixed"
node_set = "x0"
body = "hub"
"""
STRIP_BLOCKS = """
[[analysis]]
type = "nonlinear_static"
name = "sag"
n_steps = 4
{gravity}
[[analysis]]
type = "static"
name = "linear"
{gravity}
[[analysis]]
type = "modal"
name = "modes"
n_modes = 10
"""
SAGGED = """
[[analysis]]
type = "modal"
name = "sagged"
n_modes = 6
gravity = [0.0, 0.0, -0.6]
"""
NAMES = {"ancf-tp": ("", ANCF_ALL), "dkt-spacar": ('pattern = "/"\n', '["x", "y", "z", "rx", "ry", "rz"]')}


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_strip_welded_to_a_held_hub_equals_the_clamped_strip(tmp_path, element):
    """tests/test_constrained.py's welded strip as model files: a strip welded along x0 to a prescribed
    (held) hub, under the block's gravity, against a plate-only file with the same strip clamped by
    eliminating every coordinate of x0 under a [[load]] gravity: the same nonlinear sag (tip ~9 % of
    the length), the same linear static solution, the same modes about the reference; the weld carries
    the strip's weight W = rho h A g and, in the linear static, its moment 0.6 W about the hub's centre
    (the strip's centroid is 0.6 m from it). The modes about the sag equal the clamped model's about
    its own sagged state (flexplate API, the load stiffness of the DKT's turning weight included)."""
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.loads import Gravity, evaluate_loads

    pattern, names = NAMES[element]
    welded = tmp_path / "welded.toml"
    welded.write_text(STRIP.format(how="welded to a hub", element=element, pattern=pattern) + HUB
                      + STRIP_BLOCKS.format(gravity="gravity = [0.0, 0.0, -0.6]\n") + SAGGED)
    clamped = tmp_path / "clamped.toml"
    clamped.write_text(STRIP.format(how="clamped", element=element, pattern=pattern)
                       + f'\n[boundary]\nx0 = {names}\n\n[[load]]\ntype = "gravity"\ng = [0.0, 0.0, -0.6]\n'
                       + STRIP_BLOCKS.format(gravity=""))
    assert _run(welded, tmp_path / "w") == 0 and _run(clamped, tmp_path / "c") == 0
    W = 0.6 * 1.0 * 0.01 * 0.1
    w, c = _json(tmp_path / "w" / "sag.json"), _json(tmp_path / "c" / "sag.json")
    uw, uc = np.array(w["final_displacement"]), np.array(c["final_displacement"])
    tip = np.abs(uc[:, 2]).max()
    assert 0.05 < tip < 0.2
    assert np.abs(uw - uc).max() < 1e-9 * tip
    assert w["load_factors"] == c["load_factors"]
    (weld,) = w["joints"]["reactions"]
    assert weld["on"] == "body 'hub'" and weld["type"] == "fixed"
    np.testing.assert_allclose(weld["force"], [0.0, 0.0, -W], rtol=1e-10, atol=1e-14)
    assert w["joints"]["max_residual"] < 1e-12
    assert w["rigid_bodies"][0]["prescribed"] and w["rigid_bodies"][0]["displacement"] == [0.0, 0.0, 0.0]
    w, c = _json(tmp_path / "w" / "linear.json"), _json(tmp_path / "c" / "linear.json")
    uw, uc = np.array(w["displacement"]), np.array(c["displacement"])
    assert np.abs(uw - uc).max() < 1e-10 * np.abs(uc).max()
    (weld,) = w["joints"]["reactions"]
    np.testing.assert_allclose(weld["force"], [0.0, 0.0, -W], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(weld["moment"], [0.0, 0.6 * W, 0.0], rtol=1e-10, atol=1e-10 * W)
    w, c = _json(tmp_path / "w" / "modes.json"), _json(tmp_path / "c" / "modes.json")
    assert w["state"] == {"about": "reference"} and w["rigid_modes"] == 0
    np.testing.assert_allclose([m["omega"] for m in w["modes"]], [m["omega"] for m in c["modes"]], rtol=1e-8)
    # about the sag: the clamped model's own equilibrium and modes
    spec = modelfile.load(clamped)
    model = spec.model("full")
    g = [Gravity((0.0, 0.0, -0.6))]
    path = solve_static(model, g, NewtonSettings(n_steps=4))
    _, Ke = evaluate_loads(model, g, path.q)
    ref = modal(model, ModalSettings(n_modes=6), q=path.q, extra_stiffness=None if Ke is None else -Ke)
    sagged = _json(tmp_path / "w" / "sagged.json")
    assert sagged["state"]["about"] == "equilibrium"
    np.testing.assert_allclose([m["omega"] for m in sagged["modes"]], ref.omega, rtol=1e-7)


def test_plate_loads_in_a_linear_static_with_a_held_hub(tmp_path):
    """[[load]] tables act on the plate of a file with rigid bodies too: a tip force on the welded
    strip gives the clamped strip's linear static solution; the weld passes the load and its moment
    about the hub's centre to the hub."""
    text = STRIP.format(how="welded to a hub", element="ancf-tp", pattern="") + HUB + (
        '\n[[load]]\ntype = "nodal_force"\nnodes = "x1"\nforce = [0.0, 0.0, -1.0e-4]\n\n[[analysis]]\n'
        'type = "static"\noutput = ["json", "csv"]\n')
    welded = tmp_path / "welded.toml"
    welded.write_text(text)
    clamped = tmp_path / "clamped.toml"
    clamped.write_text(text.replace(HUB, f"\n[boundary]\nx0 = {ANCF_ALL}\n"))
    assert _run(welded, tmp_path / "w") == 0 and _run(clamped, tmp_path / "c") == 0
    w, c = _csv(tmp_path / "w" / "static.csv"), _csv(tmp_path / "c" / "static.csv")
    assert np.abs(c["uz"]).max() > 1e-3
    np.testing.assert_allclose(w["uz"], c["uz"], rtol=1e-10, atol=1e-14)
    (weld,) = _json(tmp_path / "w" / "static.json")["joints"]["reactions"]
    np.testing.assert_allclose(weld["force"], [0.0, 0.0, -2.0e-4], rtol=1e-10, atol=1e-16)
    # sum over the tip nodes (1, 0, 0) and (1, 0.1, 0) of (x - c) x f, c = (-0.1, 0.05, 0)
    # the zero components to round-off of the solve, 1e-12 of the moment (measured 1.0e-16 with the
    # compiled kernels, whose sums run in another order than NumPy's)
    np.testing.assert_allclose(weld["moment"], [0.0, 2.2e-4, 0.0], rtol=1e-10, atol=1e-12 * 2.2e-4)


def test_hanging_plate_example_is_a_plate_pendulum(tmp_path):
    """examples/multibody/hanging_plate.toml: the joint carries the weight of plate and bar; the swing
    in the plate's plane is the rigid pendulum's omega^2 = g m d / J_pivot, the one out of the plane a
    little below its rigid value (the plate bends); one rigid mode, the spin about the vertical."""
    out = tmp_path / "out"
    assert _run(MULTIBODY / "hanging_plate.toml", out) == 0
    mp, mb, dp, db = 0.3 * 0.2 * 0.002 * 2700.0, 0.5, 0.15, 0.04
    hang = _json(out / "hanging.json")
    pivot, weld = hang["joints"]["reactions"]
    np.testing.assert_allclose(pivot["force"], [0.0, (mp + mb) * G, 0.0], rtol=1e-10, atol=1e-12)
    assert weld["on"] == "body 'bar'" and weld["force"][1] == pytest.approx(-mp * G, rel=1e-10)
    assert hang["joints"]["max_residual"] < 1e-12
    swing = _json(out / "swing.json")
    assert swing["rigid_modes"] == 1 and swing["unstable_modes"] == 0
    md = mb * db + mp * dp
    Jz = 0.004 + mb * db**2 + mp * (0.3**2 + 0.2**2) / 12 + mp * dp**2
    Jx = 0.0002 + mb * db**2 + mp * 0.2**2 / 12 + mp * dp**2
    inplane, outofplane = swing["modes"][:2]
    th = np.array(inplane["bodies"]["bar"]["rotation"])
    assert np.abs(th[:2]).max() < 1e-4 * abs(th[2])  # about z, the plate's normal
    assert inplane["omega"] == pytest.approx(np.sqrt(G * md / Jz), rel=1e-5)
    th = np.array(outofplane["bodies"]["bar"]["rotation"])
    assert np.abs(th[1:]).max() < 1e-4 * abs(th[0])  # about x, along the bar
    assert 0.999 * np.sqrt(G * md / Jx) < outofplane["omega"] < np.sqrt(G * md / Jx)
    assert swing["modes"][2]["f"] > 50


def test_statics_and_modes_with_bodies_give_one_line_errors(tmp_path, capsys):
    base = _pendulum_text()
    hang = 'type = "nonlinear_static"\nname = "hang"'
    swing = 'type = "modal"\nname = "swing"'
    assert hang in base and swing in base
    cases = [
        (hang, hang + "\narc_length = true", "analysis[0].arc_length: true is not allowed with rigid bodies and "
         "joints (arc length on a constrained system is not yet supported by this version of flexplate"),
        (hang, hang + '\nsolver = "cholmod"', "analysis[0].solver: 'cholmod' is not allowed with rigid bodies and "
         "joints (the constrained saddle-point systems are factorized by scipy's SuperLU); allowed: 'auto', 'scipy'"),
        (swing, swing + '\nkind = "transverse"', "analysis[1].kind: 'transverse' is not allowed with rigid bodies "
         "and joints (modes of a constrained system sorted by kind are not yet supported by this version of "
         "flexplate); allowed: 'any' (or no kind)"),
        (swing, swing + "\nshift = -1.0", "analysis[1].shift: -1.0 is not allowed with rigid bodies and joints"),
        (hang + "\ngravity = [0.0, 0.0, -9.81]", hang, "analysis[0].type: a nonlinear_static analysis needs loads; "
         "add [[load]] tables, or gravity = [gx, gy, gz] to the block (it weighs the rigid bodies too)"),
        (hang + "\ngravity = [0.0, 0.0, -9.81]", hang + "\ngravity = [0.0, 0.0, 0.0]", "analysis[0].type: the loads "
         "do nothing on the free coordinates of the 'full' sub-problem"),
        (hang + "\ngravity = [0.0, 0.0, -9.81]", hang + "\ngravity = [0.0, -9.81]", "analysis[0].gravity: [0.0, "
         "-9.81] is not allowed; allowed: an array of 3 numbers [x, y, z]"),
        (swing, swing + "\nn_mdoes = 2", "analysis[1].n_mdoes: unknown key 'n_mdoes'; allowed here: name, "
         "subproblem, output, output_fields, n_modes, kind, shift, rigid_tol, dense_limit, solver, spin, gravity, "
         "type"),
        ('subproblem = "full"', 'subproblem = "transverse"', "rigid_body[0]: [[rigid_body]] tables are not yet "
         "supported by this version of flexplate in 'transverse' nonlinear_static analyses (analysis[0], the file's "
         "subproblem); rigid bodies and joints move the plate in 3-D: allowed: subproblem = 'full' (at the top of the "
         "file or in the block)"),
        (swing, swing + '\nsubproblem = "inplane"', "in 'inplane' modal analyses (analysis[1], its subproblem)"),
        ('subproblem = "full"', "", "in 'transverse' nonlinear_static analyses (analysis[0], the default sub-problem)"),
        (hang, 'type = "buckling"', "rigid_body[0]: [[rigid_body]] tables are not yet supported by this version of "
         "flexplate in buckling analyses (analysis[0]); rigid bodies and joints enter the dynamic, nonlinear_static, "
         "static, modal analyses only"),
    ]
    for old, new, expected in cases:
        assert old in base, old
        assert expected in _error(tmp_path, capsys, base.replace(old, new, 1)), (old, new)
    # a linear static of a mechanism: the pendulum has no stiffness before it carries its weight
    static = _pendulum_text(blocks='\n[[analysis]]\ntype = "static"\ngravity = [0.0, 0.0, -9.81]\n')
    assert ("analysis[0].type: the static analysis 'static' failed: RuntimeError: the constrained linear static "
            "problem is singular: a mechanism without stiffness in the unloaded reference state (a pendulum's "
            "stiffness is the weight it carries); use type = 'nonlinear_static'") in _error(tmp_path, capsys, static)
    # the same when round-off hides the zero pivot (the hanging plate's swing, which the load does not move)
    hanging = (MULTIBODY / "hanging_plate.toml").read_text().replace('type = "nonlinear_static"', 'type = "static"')
    assert "the static analysis 'hanging' failed: RuntimeError: the constrained linear static problem is singular" in \
        _error(tmp_path, capsys, hanging.replace("n_steps = 2\n", ""))
    # without rigid bodies and joints a block has no gravity key: [[load]] type = "gravity" is the plate's
    plate = STRIP.format(how="clamped", element="ancf-tp", pattern="") + (
        '\n[boundary]\nx0 = "C"\n\n[[analysis]]\ntype = "nonlinear_static"\ngravity = [0.0, 0.0, -1.0]\n')
    assert "analysis[0].gravity: unknown key 'gravity'" in _error(tmp_path, capsys, plate)


def test_strip_hinged_to_a_held_hub_equals_the_strip_free_to_turn_about_the_hinge(tmp_path):
    """type = "hinge": a DKT strip hinged along x0 about y to a held hub has the modes of the same
    strip with x, y, z and the rotations about x and z of x0 eliminated (the one about y left free:
    one rigid mode in both); on an ancf-tp strip the same with the fibre r_y's x and z components
    eliminated instead of the rotations; an axis normal to an ancf-tp plate is refused."""
    pattern = 'pattern = "/"\n'
    modes = '\n[[analysis]]\ntype = "modal"\nname = "modes"\nn_modes = 8\n'
    hub = HUB.replace('type = "fixed"', 'type = "hinge"\naxis = [0.0, 1.0, 0.0]')
    hinged = tmp_path / "hinged.toml"
    hinged.write_text(STRIP.format(how="hinged to a hub", element="dkt-spacar", pattern=pattern) + hub + modes)
    free = tmp_path / "free.toml"
    free.write_text(STRIP.format(how="free to turn about y at x0", element="dkt-spacar", pattern=pattern)
                    + '\n[boundary]\nx0 = ["x", "y", "z", "rx", "rz"]\n' + modes)
    assert _run(hinged, tmp_path / "h") == 0 and _run(free, tmp_path / "f") == 0
    h, f = _json(tmp_path / "h" / "modes.json"), _json(tmp_path / "f" / "modes.json")
    assert h["rigid_modes"] == 1
    np.testing.assert_allclose([m["omega"] for m in h["modes"]], [m["omega"] for m in f["modes"]], rtol=1e-8)
    ancf = tmp_path / "ancf.toml"
    ancf.write_text(STRIP.format(how="hinged", element="ancf-tp", pattern="") + hub + modes)
    twin = tmp_path / "twin.toml"
    twin.write_text(STRIP.format(how="free to turn about y at x0", element="ancf-tp", pattern="")
                    + '\n[boundary]\nx0 = ["x", "y", "z", "x_y", "z_y"]\n' + modes)
    assert _run(ancf, tmp_path / "a") == 0 and _run(twin, tmp_path / "t") == 0
    a, t = _json(tmp_path / "a" / "modes.json"), _json(tmp_path / "t" / "modes.json")
    np.testing.assert_allclose([m["omega"] for m in a["modes"]], [m["omega"] for m in t["modes"]], rtol=1e-8)
    normal = tmp_path / "normal.toml"
    normal.write_text(STRIP.format(how="hinged", element="ancf-tp", pattern="")
                      + hub.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 0.0, 1.0]") + modes)
    assert _run(normal, tmp_path / "n") != 0


TOP = 'title = "a symmetric top in its turning frame"\n' + CARRIER + """
[[rigid_body]]
name = "top"
mass = 2.0
inertia = [0.1, 0.1, 0.16]
position = [0.0, 0.0, 1.0]
orientation = [0.0, 0.0, 0.4]

[[joint]]
type = "spherical"
body = "top"
point = [0.0, 0.0, 0.0]
ground = [0.0, 0.0, 1.0]

[[analysis]]
type = "modal"
name = "spin"
n_modes = 4
spin = {{ rate = 2.0, n_steps = 1 }}
output = ["json", "csv"]

[[analysis]]
type = "modal"
name = "plain"
n_modes = 4
spin = {{ rate = 2.0, coriolis = false, n_steps = 1 }}
output = ["json"]
"""


def test_spinning_modal_block_with_a_body_is_the_symmetric_top(tmp_path):
    """tests/test_constrained.py's symmetric top as a model file: held at its centre and seen in the
    frame turning with its spin W, its modes are the torque-free nutation (J3 - J)/J W and W, the spin
    a rigid mode; without the Coriolis coupling omega^2 = (J3 - J)/J W^2 twice."""
    f = tmp_path / "top.toml"
    f.write_text(TOP.format(all=ANCF_ALL))
    out = tmp_path / "out"
    assert _run(f, out) == 0
    J, J3, W = 0.1, 0.16, 2.0
    spin = _json(out / "spin.json")
    assert spin["spin"] == {"rate": W, "axis": [0.0, 0.0, 1.0], "coriolis": True}
    assert spin["state"]["about"] == "equilibrium" and spin["rigid_modes"] == 1 and spin["dofs"] == 3
    np.testing.assert_allclose([m["omega"] for m in spin["modes"]], [(J3 - J) / J * W, W], rtol=1e-9)
    np.testing.assert_allclose(_csv(out / "spin.csv")["omega"], [(J3 - J) / J * W, W], rtol=1e-9)
    plain = _json(out / "plain.json")
    np.testing.assert_allclose([m["omega2"] for m in plain["modes"]], [(J3 - J) / J * W**2] * 2, rtol=1e-9)
    assert "Coriolis" not in plain["note"] and "complex" in spin["note"]


TIP_MASS = """title = "a strip with a tip mass, started in its first mode"
element = "ancf-tp"
thickness = 0.01
subproblem = "full"

[geometry]
type = "rectangle"
a = 1.0
b = 0.1
nx = 8
ny = 1

[material]
E = 1.0e5
nu = 0.0
rho = 1.0                            # strip mass 1e-3 kg

[boundary]
x0 = "C"

[[rigid_body]]
name = "tip"
mass = 0.0005                        # half the strip's mass, its centre on the tip edge
inertia = [1.0e-10, 1.0e-10, 1.0e-10]
position = [1.0, 0.05, 0.0]

[[joint]]
type = "fixed"
node_set = "x1"
body = "tip"

[[analysis]]
type = "dynamic"
name = "vib"
dt = {dt!r}
t_end = {t_end!r}
initial_velocity = {{ mode = 1, amplitude = 0.001 }}
record_nodes = [[1.0, 0.0]]
checkpoint_every = 1000
output = ["json", "csv"]
"""


@pytest.mark.slow
def test_modal_initial_velocity_with_a_body_starts_the_systems_mode(tmp_path):
    """A clamped strip with a point mass welded to its tip, started in the first mode of strip, body
    and joint together: its frequency is the Euler-Bernoulli closed form of a cantilever with a tip
    mass, 1 + cos bL cosh bL + (m_t / m L) bL (cos bL sinh bL - sin bL cosh bL) = 0 (to 1e-6); the
    velocity satisfies the weld (residual at round-off), and the tip vibrates at the trapezoidal
    rule's frequency 2/dt atan(w dt/2) (to 3e-6)."""
    from scipy.optimize import brentq

    EI, rho_a, ratio = 1.0e5 * 0.1 * 0.01**3 / 12, 1.0e-3, 0.5
    eq = lambda b: 1 + np.cos(b) * np.cosh(b) + ratio * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b))  # noqa
    w_exact = brentq(eq, 0.5, 1.875) ** 2 * np.sqrt(EI / rho_a)
    from flexplate.cli import _blas_threads
    from flexplate.solvers.threads import limit_blas_threads

    # the BLAS threads of the command below (its light body's eigenproblem carries BLAS's summation
    # order to 1e-8): the two computations of the mode must be the same one
    with limit_blas_threads(_blas_threads()):
        spec = modelfile.load_text(TIP_MASS.format(dt=0.1, t_end=0.1), "tip.toml")
    w = spec.analyses[0].runner.modes[0]["omega"]
    assert w == pytest.approx(w_exact, rel=1e-6)  # 2.9e-7 measured
    dt = 2 * np.pi / w / 100
    f = tmp_path / "tip.toml"
    f.write_text(TIP_MASS.format(dt=dt, t_end=325 * dt))
    out = tmp_path / "out"
    assert _run(f, out) == 0
    m = _json(out / "vib.json")["initial_mode"]
    assert m["mode"] == 1 and m["omega"] == pytest.approx(w, rel=1e-12) and m["amplitude"] == 1e-3
    d = _csv(out / "vib.csv")
    assert d["joint_residual"].max() < 1e-12
    assert np.abs(d["energy"] - d["energy"][0]).max() < 1e-6 * d["energy"][0]
    t, z = d["t"], d["tip_z"]
    assert z[1] > 0 and np.abs(z).max() == pytest.approx(1e-3 / w, rel=1e-3)  # the body moves fastest here
    i = np.nonzero(np.sign(z[2:]) != np.sign(z[1:-1]))[0] + 1
    tc = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])
    assert len(tc) == 6
    w_measured = np.pi / np.polyfit(np.arange(len(tc)), tc, 1)[0]
    assert w_measured / (2 / dt * np.arctan(w * dt / 2)) == pytest.approx(1.0, abs=3e-6)


def test_modal_initial_velocity_with_bodies_takes_no_kind(tmp_path, capsys):
    text = TIP_MASS.format(dt=0.1, t_end=0.1).replace("amplitude = 0.001 }", 'amplitude = 0.001, kind = "transverse" }')
    err = model_file_error(tmp_path, capsys, text)
    assert "initial_velocity.kind: 'transverse' is not allowed with rigid bodies and joints" in err
    text = TIP_MASS.format(dt=0.1, t_end=0.1).replace("mode = 1,", "mode = 400,")
    err = model_file_error(tmp_path, capsys, text)
    assert "initial_velocity.mode: 400 is not allowed; the block's system (plate, bodies and joints) has only" in err


@pytest.mark.slow
def test_free_hub_runs_undamped_to_twelve_seconds(tmp_path):
    """The audit's case: with rho_inf = 1 the velocity-constraint error of index-3 generalized-alpha
    grew x2.7 per 0.5 s and Newton failed at t = 10.2 s. With the velocity projected back onto the
    constraint the run completes, conserving the energy and the angular momentum about the axis
    (a free rotation: both exact invariants of the motion)."""
    f = _example(tmp_path, "free_hub", [("t_end = 1.0", "t_end = 12.0")])
    out = tmp_path / "out"
    assert _run(f, out) == 0
    d = _csv(out / "free_hub.csv")
    assert d["t"][-1] == pytest.approx(12.0)
    E = d["energy"]
    assert np.abs(E - E[0]).max() < 1e-4 * E[0]
    c = np.array([-0.1, 0.05, 0.0])
    Lz = d["Lz"] - (c[0] * d["py"] - c[1] * d["px"])
    assert np.abs(Lz - Lz[0]).max() < 1e-3 * abs(Lz[0])
    assert d["joint_residual"].max() < 1e-10


def test_joint_velocities_stay_on_the_velocity_constraint():
    """Every step ends with |G v + Phi_t| <= velocity_tol |v| (the projection's bound)."""
    from flexplate.analysis.dynamic import DynamicSettings, integrate, rigid_velocity
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads
    from flexplate.model import Model
    from flexplate.multibody import Fixed, Multibody, Revolute, RigidBody

    mesh = rectangle_quads(4, 1, 1.0, 0.1)
    plate = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    mb = Multibody(plate, bodies=[hub], joints=[Revolute(0, (0, 0, 0), (0, 0, 1))]
                   + [Fixed(int(n), 0) for n in mesh.node_set("x0")])
    c = (-0.1, 0.05, 0.0)
    v0 = np.zeros(mb.n)
    v0[: plate.kernel.n_dofs] = rigid_velocity(plate, plate.q0, [0, 0, 2.0], origin=c)
    v0[mb.body_slice(0)] = mb.body_motion(0, c, np.eye(3), omega=(0, 0, 2.0))[1]
    tol = 1e-12
    r = integrate(mb, DynamicSettings(dt=0.01, t_end=0.5, velocity_tol=tol), v0=v0)
    for k, (q, v) in enumerate(zip(r.q, r.v)):
        _, G, _, Phi_t, _ = mb.constraints(q, r.t[k])
        assert np.linalg.norm(G @ v + Phi_t) <= 1.01 * tol * np.linalg.norm(v) + 1e-15
