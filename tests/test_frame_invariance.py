"""A plate placed anywhere in space gives the flat plate's results, with vectors rotated.

Every element, every edge letter and sub-problem, every analysis: the boundary
conditions name components in the plate's own axes, so the same plate under
random rotations, off the origin, must reproduce the plate in the x-y plane to
1e-9 relative (frequencies, load factors, and displacement fields rotated).
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexplate.analysis.constrained import SystemModalSettings, equilibrium, system_modal
from flexplate.analysis.dynamic import DynamicSettings, integrate, rigid_velocity
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.nonlinear import NewtonSettings, linear_buckling, solve_static
from flexplate.analysis.static import linear_static
from flexplate.loads import EdgeLoad, NodalForce, Pressure, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import Fixed, Multibody, Revolute, RigidBody

SEC = Section(Material(1.0e5, 0.3, 1.0), 0.01)
ORIGIN = np.array([0.3, -1.2, 2.0])
ROTATIONS = Rotation.random(3, random_state=20261223).as_matrix()
ELEMENTS = ["dkt-spacar", "dkt-batoz", "ancf-tp", "ancf-tp48", "ancf-fp", "ancf-fp-nl"]


def _mesh(element, nx=4, ny=None, a=1.0, b=None):
    if element.startswith("dkt"):
        return rectangle_triangles(nx, ny, a, b, pattern="diamond")
    return rectangle_quads(nx, ny, a, b)


def _pair(element, bc, sub, R, nx=4, ny=None, a=1.0, b=None, **kw):
    mesh = _mesh(element, nx, ny, a, b)
    return (Model(mesh, element, SEC, bc, sub, **kw),
            Model(mesh.placed(R, ORIGIN), element, SEC, bc, sub, **kw))


def _disp(model, q):
    el = model.layout
    return el.node_translations(q) - el.node_translations(model.q0)


def _assert_rotated(u_flat, u_placed, R, rtol=1e-9):
    """Node vectors of the placed plate equal the flat plate's rotated by R."""
    scale = max(np.abs(u_flat).max(), 1e-300)
    assert np.abs(u_placed - u_flat @ R.T).max() <= rtol * scale


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("bc,sub", [("SSSS", "transverse"), ("CCCC", "transverse"), ("CMFM", "transverse"),
                                    ("SCSF", "full"), ("FFFF", "full"), ("CFSF", "inplane")])
def test_modes_do_not_depend_on_the_placement(element, bc, sub):
    kind = "inplane" if sub == "inplane" else "transverse"
    settings = ModalSettings(n_modes=4, kind=kind)
    for R in ROTATIONS:
        flat, placed = _pair(element, bc, sub, R)
        r0, r1 = modal(flat, settings), modal(placed, settings)
        assert r1.rigid_modes == r0.rigid_modes
        np.testing.assert_allclose(r1.omega, r0.omega, rtol=1e-9)
        assert r1.kind == r0.kind
        # the first mode is simple: its shape rotated, up to its sign
        u0, u1 = _disp(flat, flat.q0 + r0.shapes[:, 0]), _disp(placed, placed.q0 + r1.shapes[:, 0])
        u1 *= np.sign(np.sum(u1 * (u0 @ R.T)))
        _assert_rotated(u0, u1, R, 1e-8)


@pytest.mark.parametrize("element", ELEMENTS)
def test_node_set_letters_act_in_plate_axes(element):
    """``S`` on a named node set fixes the normal displacement, whatever the placement."""
    for R in ROTATIONS[:2]:
        flat, placed = _pair(element, "FFFF", "full", R, node_set_bcs={"x0": "S", "x1": "S", "y0": "C"})
        np.testing.assert_allclose(modal(placed, ModalSettings(n_modes=3)).omega,
                                   modal(flat, ModalSettings(n_modes=3)).omega, rtol=1e-9)


@pytest.mark.parametrize("element", ELEMENTS)
def test_linear_static_under_plate_and_global_loads(element):
    """A clamped-free plate under an edge load in plate axes plus a nodal force given in
    global axes (rotated with the plate): the displacement field rotated."""
    F = np.array([0.2, -0.1, 1.0])
    for R in ROTATIONS:
        flat, placed = _pair(element, "CFFF", "full", R)
        tip = int(flat.mesh.node_set("x1")[0])
        u = []
        for m, force in ((flat, F), (placed, R @ F)):
            f, _ = evaluate_loads(m, [EdgeLoad("x1", force=(0.0, 0.1, 0.5)), NodalForce([tip], tuple(force))], m.q0)
            u.append(_disp(m, m.q0 + linear_static(m, f)))
        _assert_rotated(u[0], u[1], R)


@pytest.mark.parametrize("element", ELEMENTS)
def test_nonlinear_static_large_deflection(element):
    """A cantilever strip bent by an end load into a large deflection (a dead load in plate
    axes, and a follower pressure)."""
    loads = [EdgeLoad("x1", force=(0.0, 0.0, 0.01)), Pressure(0.005)]
    for R in ROTATIONS[:2]:
        flat, placed = _pair(element, "CFFF", "full", R, nx=4, ny=1, a=1.0, b=0.25)
        s = NewtonSettings(n_steps=4)
        u = [_disp(m, solve_static(m, loads, s).q) for m in (flat, placed)]
        assert np.abs(u[0][:, 2]).max() > 0.2  # large: a fifth of the length
        _assert_rotated(u[0], u[1], R)


@pytest.mark.parametrize("element", ELEMENTS)
def test_buckling_factors_do_not_depend_on_the_placement(element):
    """A wide column: the edges y = 0, b simply supported, x = 0, a compressed, pinned in plane."""
    for R in ROTATIONS:
        flat, placed = _pair(element, "FSFS", "full", R, extra_fixed=((0, "x"), (0, "y"), (4, "y")))
        loads = [EdgeLoad("x0", force=(1.0, 0.0, 0.0)), EdgeLoad("x1", force=(-1.0, 0.0, 0.0))]
        lam0, _ = linear_buckling(flat, loads, n_modes=2)
        lam1, _ = linear_buckling(placed, loads, n_modes=2)
        np.testing.assert_allclose(lam1, lam0, rtol=1e-9)


@pytest.mark.parametrize("element", ELEMENTS)
def test_dynamics_under_gravity_and_a_rigid_spin(element):
    """A cantilever released under gravity and a free plate thrown spinning, both seen
    rotated: the gravity vector and the initial velocity rotate with the plate."""
    g = np.array([0.0, -2.0, -9.81])
    s = DynamicSettings(dt=0.01, t_end=0.05)
    for R in ROTATIONS[:2]:
        flat, placed = _pair(element, "CFFF", "full", R, nx=3)
        u = [_disp(m, integrate(m, s, gravity=tuple(gg)).q[-1]) for m, gg in ((flat, g), (placed, R @ g))]
        _assert_rotated(u[0], u[1], R)
        flat, placed = _pair(element, "FFFF", "full", R, nx=2)
        w, v = np.array([0.3, 1.0, 2.0]), np.array([0.1, 0.0, 0.2])
        u = []
        for m, RR, c in ((flat, np.eye(3), np.zeros(3)), (placed, R, ORIGIN)):
            v0 = rigid_velocity(m, m.q0, RR @ w, RR @ v, c)
            r = integrate(m, s, v0=v0)
            u.append(_disp(m, r.q[-1]))
        _assert_rotated(u[0], u[1], R)


@pytest.mark.slow
@pytest.mark.parametrize("element", ["dkt-spacar", "ancf-tp", "ancf-fp"])
def test_multibody_with_joints_does_not_depend_on_the_placement(element):
    """A strip welded to a hub that turns on a revolute joint about the plate's y axis, under
    gravity along its normal: its dynamics, its equilibrium (it swings a quarter turn to hang
    below the axle) and the system's modes about it, all rotated. Each analysis on a model
    of its own.

    The modes about the equilibrium carry the round-off of absolute coordinates: moving the
    system by a pure translation (no rotation: the plate axes are the global ones, so no
    frame handling is involved) changes ancf-fp's slowest mode by 1e-5 relative. The rotated
    systems must agree as well as that control does (and to 1e-9 where it does better)."""
    g = np.array([0.0, 0.0, -9.81])

    def system(RR, c):
        mesh = _mesh(element, 4, 1, 1.0, 0.1).placed(RR, c)
        plate = Model(mesh, element, SEC, "FFFF", "full")
        hub = RigidBody(1.0, (0.05, 0.06, 0.1), position=tuple(c + RR @ [-0.1, 0.05, 0.0]), orientation=RR)
        joints = [Revolute(0, (0, 0, 0), (0, 1, 0))] + [Fixed(int(n), 0) for n in mesh.node_set("x0")]
        return plate, Multibody(plate, bodies=[hub], joints=joints, gravity=tuple(RR @ g))

    def run(RR, c):
        plate, mb = system(RR, c)
        r = integrate(mb, DynamicSettings(dt=0.01, t_end=0.05))
        plate, mb = system(RR, c)
        eq = equilibrium(mb, NewtonSettings(n_steps=2))
        modes = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=3))
        n = plate.n_dofs
        return _disp(plate, r.q[-1][:n]), _disp(plate, eq.q[:n]), modes.omega, r.q[-1][n:n + 3] - c

    d0, e0, w0, x0 = run(np.eye(3), np.zeros(3))
    control = np.abs(run(np.eye(3), ORIGIN)[2] / w0 - 1)
    for R in ROTATIONS[:2]:
        d1, e1, w1, x1 = run(R, ORIGIN)
        _assert_rotated(d0, d1, R)
        _assert_rotated(e0, e1, R)
        assert np.all(np.abs(w1 / w0 - 1) <= np.maximum(1e-9, 10 * control)), (w1 / w0 - 1, control)
        np.testing.assert_allclose(x1, R @ x0, atol=1e-9 * np.abs(x0).max())


@pytest.mark.parametrize("bc", ["x0=C", "boundary=C", "boundary=S"])
def test_tilted_mesh_file_on_the_command_line(tmp_path, bc):
    """``flexplate modal --mesh FILE --set-bc ...`` on a mesh file tilted 30 degrees about y and
    moved off the origin gives the flat file's modes (the audit's case printed an empty
    table, and Omega_1 = 62.76 instead of 3.616 for the clamped square)."""
    import json

    meshio = pytest.importorskip("meshio")
    from flexplate.cli import main

    m = rectangle_triangles(8, pattern="diamond")
    R = Rotation.from_euler("y", 30, degrees=True).as_matrix()
    omegas = []
    for name, pts in (("flat", np.c_[m.nodes, np.zeros(m.n_nodes)]), ("tilted", m.nodes @ R[:, :2].T + ORIGIN)):
        path = tmp_path / f"{name}.vtu"
        meshio.write(path, meshio.Mesh(pts, [("triangle", m.cells)]))
        out = tmp_path / f"{name}.json"
        assert main(["modal", "--paper-units", "--mesh", str(path), "--set-bc", bc, "--modes", "4", "--json", str(out)]) == 0
        omegas.append([mode["omega"] for mode in json.loads(out.read_text())["modes"]])
    assert len(omegas[1]) == 4
    np.testing.assert_allclose(omegas[1], omegas[0], rtol=1e-9)
    if bc == "boundary=C":  # the clamped square: lambda_1 = 35.985 (Leissa), omega = lambda sqrt(D / (rho h)) / a^2
        D = 1.0 * 0.01**3 / (12 * (1 - 0.3**2))  # the command line's E = rho = 1, nu = 0.3, h = 0.01
        assert abs(omegas[1][0] / (35.985 * np.sqrt(D / 0.01)) - 1) < 0.015


@pytest.mark.parametrize("element", ELEMENTS)
def test_end_moment_rolls_the_placed_strip_alike(element):
    """The roll-up's end moments (the DKT's nodal moments in global axes, rotated with the
    plate; ANCF's slope moments about the plate's -y axis) bend the placed strip into the
    flat strip's half circle."""
    from flexplate.loads import NodalMoment, SlopeMoment

    M = np.pi * SEC.D * 0.25  # half the roll-up moment of the strip's width
    for R in ROTATIONS[:2]:
        flat, placed = _pair(element, "CFFF", "full", R, nx=6, ny=1, a=1.0, b=0.25)
        u = []
        for m, RR in ((flat, np.eye(3)), (placed, R)):
            edge = m.mesh.node_set("x1")
            if element.startswith("dkt"):
                loads = [NodalMoment(edge, tuple(RR @ [0.0, -M / len(edge), 0.0]))]
            else:
                loads = [SlopeMoment(edge, M / len(edge))]
            u.append(_disp(m, solve_static(m, loads, NewtonSettings(n_steps=4, line_search=False)).q))
        assert np.abs(u[0][:, 2]).max() > 0.3
        _assert_rotated(u[0], u[1], R)
