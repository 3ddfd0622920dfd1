"""Joints to driven bodies eliminated from the time integration (multibody.elimination): the
prescribed coordinates against the joint rows and their time derivatives, the histories and
reactions against the run with multipliers (DynamicSettings(eliminate_joints=False))."""

import numpy as np
import pytest

from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.loads import NodalForce
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import BodyPoint, Fixed, Multibody, PlateNode, PrescribedMotion, RigidBody, Spherical
from flexplate.multibody.elimination import WeldElimination, eliminable_joints
from flexplate.rotations import expmap

SEC = Section(Material(1.0e5, 0.0, 1.0), 0.01)


def _strip(element, nx=8, ny=1):
    mesh = rectangle_quads(nx, ny, 1.0, 0.1) if element.startswith("ancf") else rectangle_triangles(nx, ny, 1.0, 0.1)
    return Model(mesh, element, SEC, "FFFF", "full")


def _hub(plate, extra=(), bodies=()):
    """The strip's root edge welded to a driven hub (body 0), with ``extra`` joints and bodies."""
    hub = RigidBody(1.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0), np.eye(3))
    welds = [Fixed(int(n), 0) for n in plate.mesh.node_set("x0")]
    return Multibody(plate, [hub, *bodies], welds + list(extra), loads=[NodalForce("x1", (0.0, 0.0, 5.0e-6))],
                     prescribed_bodies={0})


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar", "dkt-batoz"])
def test_eliminated_coordinates_satisfy_the_joint_rows_and_their_rates(element):
    """A hub spun up about a tilted axis while it translates: the welded nodes' prescribed
    coordinates satisfy the weld rows (Phi = 0), their rates the velocity rows (G v = 0) and their
    accelerations the acceleration rows (G a + v^T H v = 0), and the rates are the central
    differences of the coordinates in time; the DKT's about frames turned away from the reference
    (as a step's re-basing leaves them)."""
    plate = _strip(element, 4)
    mb = _hub(plate)
    motion = PrescribedMotion(velocity=(0.2, -0.1, 0.05), axis=(0.3, -0.4, 1.0), rate=2.0, spin_up=1.0)
    view = WeldElimination(mb, eliminable_joints(mb), mb.prescribed({0: motion}))
    per_node = 6 if element.startswith("dkt") else 9
    assert view.n_eliminated == per_node * len(plate.mesh.node_set("x0")) == mb.n_constraints
    assert view.constraints(mb.q0, 0.0) is None
    P = np.concatenate([c for _, c in view._eliminated])
    if element.startswith("dkt"):
        rng = np.random.default_rng(3)
        kernel = plate.kernel
        kernel.set_state(kernel.frames0 @ expmap(0.3 * rng.standard_normal((plate.mesh.n_nodes, 3))))
    for t in (0.3, 0.77, 1.6):
        q, v, a = view.prescribed(t)
        Phi, G, H, _, _ = mb.constraints(q, t)
        assert np.abs(Phi).max() < 1e-13
        assert np.abs(G @ v).max() < 1e-12 * np.abs(v).max()
        assert np.abs(G @ a + H.quadratic(v)).max() < 1e-11 * (np.abs(a).max() + np.abs(v).max() ** 2)
        d = 1e-5
        (qp, vp, _), (qm, vm, _) = view.prescribed(t + d), view.prescribed(t - d)
        np.testing.assert_allclose((qp - qm)[P] / (2 * d), v[P], rtol=0, atol=1e-8 * np.abs(v[P]).max())
        np.testing.assert_allclose((vp - vm)[P] / (2 * d), a[P], rtol=0, atol=1e-7 * np.abs(a[P]).max())


def _tip_and_mu(element, eliminate, dt, t_end=0.6, nx=8):
    plate = _strip(element, nx)
    mb = _hub(plate)
    spin = PrescribedMotion(axis=(0.0, 0.0, 1.0), rate=3.0, spin_up=3.0)
    res = integrate(mb, DynamicSettings(dt=dt, t_end=t_end, rho_inf=0.9, eliminate_joints=eliminate),
                    prescribed=mb.prescribed({0: spin}))
    n, tip = plate.kernel.n_dofs, int(plate.mesh.node_set("x1")[0])
    z = np.array([plate.kernel.node_translations(q[:n])[tip] for q in res.q])
    return z, np.array(res.mu), mb


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-batoz"])
def test_elimination_keeps_the_history_of_the_multipliers_run(element):
    """The spin-up of examples/multibody/hub.toml (coarser): the tip's motion with the welds
    eliminated is the run with multipliers to the Newton tolerance. The multipliers of the weld
    rows, recovered from the residual on the welded coordinates, differ from the run's by the
    integrator's error in the welded nodes' accelerations (generalized-alpha's there, the hub's
    exact ones here): at most a hundredth of the time discretization's error of either (estimated
    by the change from dt to dt/2)."""
    z1, mu1, mb = _tip_and_mu(element, True, 0.04)
    z0, mu0, _ = _tip_and_mu(element, False, 0.04)
    assert np.abs(z1[:, 2]).max() > 1e-4
    assert np.abs(z1 - z0).max() < 1e-8 * np.abs(z1).max()
    assert mu1.shape == mu0.shape == (len(z1), mb.n_constraints)
    rows = mb.joint_rows()[0][:3]  # the position rows of the first weld: the force on the hub [N]
    _, mu_half, _ = _tip_and_mu(element, False, 0.02)
    discretization = np.abs(mu_half[::2][:, rows] - mu0[:, rows]).max()
    assert discretization > 1e-4 * np.abs(mu0[:, rows]).max()
    assert np.abs(mu1[:, rows] - mu0[:, rows]).max() < 1e-2 * discretization


def test_joints_that_stay_rows_beside_eliminated_welds():
    """A bob hung from the strip's tip by a spherical joint (a free body: its rows and its axes'
    rows stay multipliers) beside the eliminated welds: the same motion as with every row a
    multiplier, and the remaining rows hold."""
    plate = _strip("ancf-tp", 6)
    tip = int(plate.mesh.node_set("x1")[0])
    p_tip = plate.mesh.points[tip]
    bob = RigidBody(1e-4, (1e-7, 1e-7, 1e-7), tuple(p_tip), np.eye(3))
    extra = [Spherical(PlateNode(tip), BodyPoint(1, (0.0, 0.0, 0.0)))]
    out = []
    for eliminate in (True, False):
        mb = _hub(plate, extra, [bob])
        spin = PrescribedMotion(axis=(0.0, 0.0, 1.0), rate=3.0, spin_up=3.0)
        res = integrate(mb, DynamicSettings(dt=0.02, t_end=0.4, rho_inf=0.9, eliminate_joints=eliminate),
                        prescribed=mb.prescribed({0: spin}))
        out.append(np.array([q[mb.body_slice(1)][:3] for q in res.q]))
        assert np.abs(mb.constraints(res.q[-1], 0.4)[0]).max() < 1e-10
    view = WeldElimination(mb, eliminable_joints(mb))
    assert len(view._keep) == 6 + 3  # the bob's axes and its joint
    assert np.abs(out[0] - out[1]).max() < 1e-9 * np.abs(out[1]).max()
    assert np.abs(out[0][-1] - out[0][0]).max() > 1e-3  # the bob moved with the turning strip


def test_spherical_joints_to_the_driven_hub_are_eliminated_too():
    """The strip's root nodes pinned to the driven hub by spherical joints (positions held, the
    slopes free): eliminated (3 rows a node), the same motion as with their multipliers."""
    plate = _strip("ancf-tp", 6)
    hub = RigidBody(1.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0), np.eye(3))
    pins = [Spherical(PlateNode(int(n)), BodyPoint(0, tuple(plate.mesh.points[n]))) for n in plate.mesh.node_set("x0")]
    out = []
    for eliminate in (True, False):
        mb = Multibody(plate, [hub], pins, loads=[NodalForce("x1", (0.0, 0.0, 5.0e-6))], prescribed_bodies={0})
        spin = PrescribedMotion(axis=(0.0, 0.0, 1.0), rate=3.0, spin_up=3.0)
        res = integrate(mb, DynamicSettings(dt=0.02, t_end=0.4, rho_inf=0.9, eliminate_joints=eliminate),
                        prescribed=mb.prescribed({0: spin}))
        out.append(np.array([plate.kernel.node_translations(q[: plate.kernel.n_dofs]) for q in res.q]))
    view = WeldElimination(mb, eliminable_joints(mb))
    assert view.n_eliminated == 3 * len(pins) == mb.n_constraints
    assert np.abs(out[0][:, :, 2]).max() > 1e-5
    assert np.abs(out[0] - out[1]).max() < 1e-9 * np.abs(out[1]).max()


@pytest.mark.parametrize("element", ["dkt-batoz", "dkt-spacar"])
def test_the_systems_motion_terms_in_one_pass_equal_the_assembled_ones(element):
    """Multibody.motion_terms with the plate's one pass (the DKT: no mass assembled for M a) and the
    bodies appended: the residual, its parts, M v and, with the tangent, M, K and the velocity
    tangent equal the assembled mass's and forces' at a deformed, moving state (and gravity)."""
    plate = _strip(element, 4)
    hub = RigidBody(1.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0), np.eye(3))
    mb = Multibody(plate, [hub], [Fixed(int(n), 0) for n in plate.mesh.node_set("x0")],
                   loads=[NodalForce("x1", (0.0, 0.0, 5.0e-6))], gravity=(0.0, 0.0, -9.81), prescribed_bodies={0})
    rng = np.random.default_rng(7)
    q = mb.q0 + 1e-2 * rng.standard_normal(mb.n)
    v, a = rng.standard_normal(mb.n), rng.standard_normal(mb.n)
    for tangent in (False, True):
        one = mb.motion_terms(q, v, a, 0.3, tangent)
        ref = mb._assembled_motion_terms(q, v, a, 0.3, tangent)
        for x, y in ((one.r, ref.r), (one.f, ref.f), (one.Ma, ref.Ma), (one.Mv, ref.Mv)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max())
        if tangent:
            for X, Y in ((one.M, ref.M), (one.K, ref.K), (one.Ct, ref.Ct)):
                assert X.shape == Y.shape == (mb.n, mb.n)
                assert abs(X - Y).max() <= 1e-12 * abs(Y).max()
