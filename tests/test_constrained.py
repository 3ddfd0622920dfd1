"""Statics and modes of plates with rigid bodies and joints (flexplate.analysis.constrained)."""

import numpy as np
import pytest

from flexplate.analysis.constrained import SystemModalSettings, equilibrium, system_modal
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.nonlinear import NewtonSettings, solve_static
from flexplate.errors import InputError
from flexplate.loads import Gravity, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import BodyPoint, Fixed, Ground, Multibody, Revolute, RigidBody, Spherical
from flexplate.rotations import expmap

G = 9.81
SEC = Section(Material(1.0e5, 0.3, 1.0), 0.01)


def _pendulum(R=None):
    """A rigid body on a spherical joint, its centre of mass d below the pivot when R = I
    (the plate is a fully clamped carrier that takes no part)."""
    R = np.eye(3) if R is None else R
    carrier = Model(rectangle_quads(1, 1, 0.1, 0.1), "ancf-tp", SEC, "CCCC", "full")
    m, d, J = 2.0, 0.5, (0.1, 0.12, 0.05)
    pivot = np.array([0.0, 0.0, 0.0])
    body = RigidBody(m, J, position=tuple(pivot - R @ np.array([0, 0, d])), orientation=R)
    mb = Multibody(carrier, bodies=[body], joints=[Spherical(BodyPoint(0, (0, 0, d)), Ground(tuple(pivot)))],
                   gravity=(0, 0, -G))
    return mb, m, d, J


def test_hanging_pendulum_swings_at_its_closed_form_frequencies():
    """The restoring stiffness of a pendulum is all in the joints' geometric stiffness
    H(mu): omega^2 = m g d / (J_i + m d^2) about the two horizontal axes, a free spin
    about the vertical, and the joint carries the weight."""
    mb, m, d, J = _pendulum()
    eq = equilibrium(mb, NewtonSettings(n_steps=1))
    modes = system_modal(mb, eq.q, eq.mu)
    expected = np.sort([np.sqrt(m * G * d / (J[i] + m * d * d)) for i in (0, 1)])
    assert modes.omega[:2] == pytest.approx(expected, rel=1e-10)
    assert modes.rigid_modes == 1 and modes.unstable_modes == 0 and modes.dofs == 3
    Phi, Gm, *_ = mb.constraints(eq.q, 0.0)
    reaction = -(Gm.T @ eq.mu)[mb.body_slice(0)][:3]
    assert reaction == pytest.approx([0.0, 0.0, m * G], abs=1e-9)
    # every mode shape keeps the joints: G phi = 0
    assert np.abs(Gm @ modes.shapes).max() < 1e-10


def test_tilted_pendulum_comes_to_rest_hanging():
    """From 0.6 rad off the vertical, load control brings the body to hang below the pivot."""
    mb, m, d, J = _pendulum(expmap([0.6, 0.2, 0.0]))
    eq = equilibrium(mb, NewtonSettings(n_steps=4))
    x, d3 = eq.q[mb.body_slice(0)][:3], eq.q[mb.body_slice(0)][9:12]
    assert x == pytest.approx([0.0, 0.0, -d], abs=1e-9)
    assert np.abs(d3[:2]).max() < 1e-9 and abs(d3[2]) == pytest.approx(1.0, abs=1e-9)


def test_inverted_pendulum_is_unstable():
    mb, m, d, J = _pendulum(expmap([np.pi, 0.0, 0.0]))
    eq = equilibrium(mb, NewtonSettings(n_steps=1))  # balanced exactly above the pivot
    modes = system_modal(mb, eq.q, eq.mu)
    assert modes.unstable_modes == 2 and np.isnan(modes.omega[:2]).all()
    assert np.sort(modes.omega2[:2]) == pytest.approx(np.sort([-m * G * d / (J[i] + m * d * d) for i in (0, 1)]),
                                                     rel=1e-10)


def _strip(element):
    return rectangle_quads(4, 1, 1.0, 0.1) if element.startswith("ancf") else \
        rectangle_triangles(4, 1, 1.0, 0.1, pattern="/")


def _welded(element, free_hub=False, gravity=None):
    """A strip welded along x = 0 to a hub: held still (prescribed), or free to spin on a
    ground revolute about z. Also the same strip clamped by eliminating those coordinates."""
    mesh = _strip(element)
    plate = Model(mesh, element, SEC, "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    joints = [Fixed(int(n), 0) for n in mesh.node_set("x0")]
    if free_hub:
        joints.insert(0, Revolute(0, (0, 0, 0), (0, 0, 1)))
    mb = Multibody(plate, bodies=[hub], joints=joints, gravity=gravity,
                   prescribed_bodies=() if free_hub else {0})
    # ANCF-tp: position and both gradients; DKT: position and triad; ancf-tp48: a weld holds the
    # node's position and gradients, its twist r_xy (a rate of the gradients) stays free
    names = [nm for nm in plate.kernel.dof_names if not nm.endswith("_xy")]
    clamped = Model(mesh, element, SEC, "FFFF", "full", tuple((int(p), nm) for p in mesh.node_set("x0") for nm in names))
    return mb, plate, clamped


@pytest.mark.parametrize("element", ["ancf-tp", "ancf-tp48", "dkt-spacar"])
def test_welded_strip_vibrates_like_the_clamped_strip(element):
    """Weld rows (constraint null space) against elimination: the same 10 modes; with the
    hub free on its axle the out-of-plane modes stay, and the spin is one rigid mode."""
    mb, plate, clamped = _welded(element)
    sys_modes = system_modal(mb, mb.q0, settings=SystemModalSettings(n_modes=10))
    ref = modal(clamped, ModalSettings(n_modes=10))
    assert sys_modes.rigid_modes == 0
    assert sys_modes.omega == pytest.approx(ref.omega, rel=1e-8)
    sparse = system_modal(mb, mb.q0, settings=SystemModalSettings(n_modes=10, dense_limit=0))
    assert sparse.omega == pytest.approx(ref.omega, rel=1e-8) and sparse.dofs == sys_modes.dofs
    mb_free, _, _ = _welded(element, free_hub=True)
    free = system_modal(mb_free, mb_free.q0, settings=SystemModalSettings(n_modes=12))
    assert free.rigid_modes == 1
    free_sparse = system_modal(mb_free, mb_free.q0, settings=SystemModalSettings(n_modes=12, dense_limit=0))
    assert free_sparse.omega == pytest.approx(free.omega, rel=1e-8) and free_sparse.rigid_modes == 1
    Gm = mb_free.constraints(mb_free.q0, 0.0)[1]
    assert np.abs(Gm @ free_sparse.shapes).max() < 1e-9
    out = ref.omega[np.array(ref.kind) == "transverse"]
    found = [np.min(np.abs(free.omega - w)) / w for w in out]
    assert max(found) < 1e-8


@pytest.mark.parametrize("element", ["ancf-tp", "ancf-tp48", "dkt-spacar"])
def test_welded_strip_sags_like_the_clamped_strip_and_vibrates_alike_about_the_sag(element):
    """Gravity large enough for a nonlinear sag (tip about 10 % of the length): the
    constrained equilibrium equals the clamped static solution, the multipliers carry the
    weight, and the modes about the sagged state (weld Hessians times multipliers included)
    equal the clamped model's modes about the same state."""
    g = (0.0, 0.0, -0.6)
    mb, plate, clamped = _welded(element, gravity=g)
    eq = equilibrium(mb, NewtonSettings(n_steps=4))
    path = solve_static(clamped, [Gravity(g)], NewtonSettings(n_steps=4))
    n = plate.kernel.n_dofs
    wp = plate.kernel.node_translations(eq.q[:n])[:, 2]
    wc = clamped.kernel.node_translations(path.q)[:, 2]
    tip = np.abs(wc).max()
    assert 0.05 < tip < 0.2
    assert np.abs(wp - wc).max() < 1e-8 * tip
    Phi, Gm, *_ = mb.constraints(eq.q, 0.0)
    weight = (abs(g[2]) * 1.0 * SEC.thickness * 1.0 * 0.1)  # rho h A
    reaction = -(Gm.T @ eq.mu)[mb.body_slice(0)][:3]
    assert reaction[2] == pytest.approx(-weight, rel=1e-8)
    clamped.kernel.set_state(plate.kernel.state())
    qs = eq.q[:n]
    _, Ke = evaluate_loads(clamped, [Gravity(g)], qs)  # the DKT's weight turns with its triads
    ref = modal(clamped, ModalSettings(n_modes=6), q=qs, extra_stiffness=None if Ke is None else -Ke)
    sysm = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=6))
    assert sysm.omega == pytest.approx(ref.omega, rel=1e-7)


def test_bad_input():
    mb, *_ = _pendulum()
    with pytest.raises(InputError, match="q0 has shape"):
        equilibrium(mb, q0=np.zeros(3))
    with pytest.raises(InputError, match="violates the constraints"):
        equilibrium(mb, q0=mb.q0 + 0.1)
    with pytest.raises(InputError, match="arc_length"):
        equilibrium(mb, NewtonSettings(arc_length=True))
    with pytest.raises(InputError, match="mu has shape"):
        system_modal(mb, mb.q0, np.zeros(2))
    with pytest.raises(InputError, match="n_modes"):
        SystemModalSettings(n_modes=0)


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_linear_equilibrium_of_the_welded_strip_is_the_clamped_linear_static(element):
    from flexplate.analysis.constrained import SingularSystemError, linear_equilibrium
    from flexplate.analysis.static import linear_static

    g = (0.0, 0.0, -0.6)
    mb, plate, clamped = _welded(element, gravity=g)
    u, mu = linear_equilibrium(mb)
    f, _ = evaluate_loads(clamped, [Gravity(g)], clamped.q0)
    uc = linear_static(clamped, f)
    n = plate.kernel.n_dofs
    assert np.abs(u[:n] - uc).max() < 1e-10 * np.abs(uc).max()
    # a pendulum has no stiffness before it carries its weight
    pend, *_ = _pendulum()
    with pytest.raises(SingularSystemError, match="mechanism"):
        linear_equilibrium(pend)


def test_hinged_strip_vibrates_like_the_strip_with_its_hinge_rotation_free():
    """A DKT strip hinged along x = 0 about y to a held body: the hinge rows against
    elimination of x, y, z and the rotations about x and z there (the one about y free)."""
    from flexplate.multibody import Hinge

    mesh = _strip("dkt-spacar")
    plate = Model(mesh, "dkt-spacar", SEC, "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    mb = Multibody(plate, bodies=[hub], joints=[Hinge(int(p), 0, (0, 1, 0)) for p in mesh.node_set("x0")],
                   prescribed_bodies={0})
    free_y = Model(mesh, "dkt-spacar", SEC, "FFFF", "full",
                   tuple((int(p), nm) for p in mesh.node_set("x0") for nm in ("x", "y", "z", "rx", "rz")))
    ref = modal(free_y, ModalSettings(n_modes=8))
    sysm = system_modal(mb, mb.q0, settings=SystemModalSettings(n_modes=8))
    assert sysm.omega == pytest.approx(ref.omega, rel=1e-8)


@pytest.mark.parametrize("element", ["ancf-tp", "ancf-tp48", "ancf-fp"])
def test_ancf_strip_hinged_along_an_edge_vibrates_like_its_eliminated_twin(element):
    """An ANCF strip hinged along x = 0 about y to a held body: the gradient hinge rows (the fibre
    r_y stays along the body's y) against elimination of x, y, z and the fibre's x, z components
    x_y, z_y there (the gradient r_x, and for ancf-fp the director, stay free)."""
    from flexplate.multibody import Hinge

    mesh = _strip(element)
    plate = Model(mesh, element, SEC, "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    mb = Multibody(plate, bodies=[hub], joints=[Hinge(int(p), 0, (0, 1, 0)) for p in mesh.node_set("x0")],
                   prescribed_bodies={0})
    twin = Model(mesh, element, SEC, "FFFF", "full",
                 tuple((int(p), nm) for p in mesh.node_set("x0") for nm in ("x", "y", "z", "x_y", "z_y")))
    ref = modal(twin, ModalSettings(n_modes=8))
    sysm = system_modal(mb, mb.q0, settings=SystemModalSettings(n_modes=8))
    assert sysm.omega == pytest.approx(ref.omega, rel=1e-8)


def _hanging_from_one_hinged_node(element, mesh, E, axis):
    """A plate hinged at the middle of its top edge to a held body, gravity -y: its two lowest
    modes about the hanging equilibrium."""
    from flexplate.multibody import Hinge

    a, b = mesh.size
    plate = Model(mesh, element, Section(Material(E, 0.3, 1.0), 0.01), "FFFF", "full")
    top = mesh.node_set("y1")
    pivot = int(top[np.argmin(np.abs(mesh.nodes[top, 0] - a / 2))])
    holder = RigidBody(1.0, (0.1, 0.1, 0.1), position=(a / 2, b, 0.0))
    mb = Multibody(plate, bodies=[holder], joints=[Hinge(pivot, 0, axis)], prescribed_bodies={0},
                   gravity=(0.0, -G, 0.0))
    eq = equilibrium(mb, NewtonSettings(n_steps=1))
    return mb, plate, holder, pivot, system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=2))


def test_ancf_plate_hanging_from_one_hinged_node_swings_like_a_rigid_pendulum():
    """A stiff ancf-tp plate hinged at the middle of its top edge about the in-plane x axis,
    gravity -y in its plane: it swings out of its plane as the compound pendulum about x,
    omega^2 = g d / (b^2/12 + d^2), d = b/2 (the element's mass has no rotary inertia), up to its
    flexibility; a normal axis is refused (the thin plate has no normal gradient).

    E = 1e8: stiff enough that the flexibility is below 1e-6 (E = 1e7: -3.0e-6), soft enough that the
    prestress of the plate's weight, which carries the swing, is far above the round-off floor of
    the membrane forces (E = 1e9: the NumPy and compiled kernels, summing in other orders, are
    3e-6 and 1.6e-5 off; E = 1e8: 1.2e-7 and 4.9e-7)."""
    from flexplate.multibody import Hinge

    a, b = 0.2, 0.3
    mb, plate, holder, pivot, modes = _hanging_from_one_hinged_node("ancf-tp", rectangle_quads(4, 6, a, b), 1.0e8,
                                                                    (1, 0, 0))
    d = b / 2
    assert modes.omega[0] == pytest.approx(np.sqrt(G * d / (b * b / 12 + d * d)), rel=1e-5)
    assert modes.rigid_modes == 0 and modes.unstable_modes == 0
    with pytest.raises(InputError, match=r"hinge axis = \(0, 0, 1\) is not allowed for element 'ancf-tp'"):
        Multibody(plate, bodies=[holder], joints=[Hinge(pivot, 0, (0, 0, 1))], prescribed_bodies={0})


def test_plate_hanging_from_one_hinged_node_swings_like_a_rigid_pendulum():
    """A stiff DKT plate hinged at the middle of its top edge about its normal, gravity in its
    plane: the swing is the compound pendulum's, omega^2 = m g d / J_O (d = b/2, J_O =
    m (a^2 + b^2)/12 + m d^2), up to the plate's flexibility (its stretch under its own
    weight, rho g b / E = 3e-6)."""
    a, b = 0.2, 0.3
    *_, modes = _hanging_from_one_hinged_node("dkt-spacar", rectangle_triangles(4, 6, a, b, pattern="diamond"), 1.0e6,
                                              (0, 0, 1))
    d = b / 2
    J = (a * a + b * b) / 12 + d * d  # per unit mass
    assert modes.omega[0] == pytest.approx(np.sqrt(G * d / J), rel=1e-5)
    assert modes.rigid_modes == 0 and modes.unstable_modes == 0


def test_symmetric_top_in_its_turning_frame_nutates_at_the_closed_form_rate():
    """A symmetric body (J, J, J3) held at its centre by a spherical joint and seen in the frame
    turning with its spin Omega: the centrifugal load on its axes (carried by their orthonormality
    multipliers) and the Coriolis coupling give the torque-free nutation (J3 - J)/J Omega and
    Omega (a spin axis fixed in space, seen turning), the spin itself a rigid mode; without the
    Coriolis coupling omega^2 = (J3 - J)/J Omega^2 instead."""
    carrier = Model(rectangle_quads(1, 1, 0.1, 0.1), "ancf-tp", SEC, "CCCC", "full")
    J, J3, W = 0.1, 0.16, 2.0
    body = RigidBody(2.0, (J, J, J3), position=(0.0, 0.0, 1.0), orientation=expmap([0.0, 0.0, 0.4]))
    mb = Multibody(carrier, bodies=[body], joints=[Spherical(BodyPoint(0, (0, 0, 0)), Ground((0, 0, 1.0)))],
                   spin=(W, (0, 0, 1)))
    eq = equilibrium(mb, NewtonSettings(n_steps=1))
    r = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=4))
    assert r.omega == pytest.approx([(J3 - J) / J * W, W], rel=1e-9)
    assert r.rigid_modes == 1 and r.unstable_modes == 0 and r.dofs == 3
    G = mb.gyroscopic(eq.q).toarray()
    assert np.abs(G + G.T).max() <= 1e-15 * np.abs(G).max()
    plain = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=4, coriolis=False))
    assert plain.omega2 == pytest.approx([(J3 - J) / J * W**2] * 2, rel=1e-9)


def test_spinning_strip_as_a_system_equals_gyroscopic_modal():
    """A plate-only Multibody with spin against gyroscopic_modal about the same centrifugal
    equilibrium (the plate's part of the Coriolis matrix and the centrifugal load)."""
    from flexplate.analysis.modal import gyroscopic_modal
    from flexplate.loads import Centrifugal

    mesh = rectangle_quads(6, 1, 1.0, 0.1)
    plate = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "CFFF", "full")
    W = 3.0
    mb = Multibody(plate, spin=(W, (0, 0, 1)))
    eq = equilibrium(mb, NewtonSettings(n_steps=2))
    sysm = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=5))
    _, Kc = Centrifugal(W).evaluate(plate, eq.q)
    ref = gyroscopic_modal(plate, (0.0, 0.0, W), n_modes=5, q=eq.q, extra_stiffness=-Kc)
    assert sysm.omega == pytest.approx(ref.omega, rel=1e-8)
    with pytest.raises(InputError, match="turning frame"):
        from flexplate.analysis.dynamic import DynamicSettings, integrate

        integrate(mb, DynamicSettings(dt=0.01, t_end=0.01))


@pytest.mark.parametrize("dense", [True, False])
def test_welded_strip_in_a_turning_frame_has_the_clamped_strips_gyroscopic_modes(dense):
    """A strip welded along x = 0 to a hub held in the frame turning at W about z, with its Coriolis
    coupling: the complex modes on the weld rows' constraint surface, dense on the null-space basis
    or by sparse shift-invert Arnoldi on the saddle point, equal those of the strip clamped by
    eliminating the same coordinates (gyroscopic_modal about its centrifugal equilibrium), and every
    shape satisfies the weld rows."""
    from flexplate.analysis.modal import gyroscopic_modal
    from flexplate.loads import Centrifugal

    mesh = rectangle_quads(6, 1, 1.0, 0.1)
    plate = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    W = 3.0
    mb = Multibody(plate, bodies=[hub], joints=[Fixed(int(n), 0) for n in mesh.node_set("x0")],
                   prescribed_bodies={0}, spin=(W, (0, 0, 1)))
    eq = equilibrium(mb, NewtonSettings(n_steps=2))
    r = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=6, gyroscopic_dense_limit=10**6 if dense else 0))
    names = plate.kernel.dof_names
    clamped = Model(mesh, "ancf-tp", plate.section, "FFFF", "full",
                    tuple((int(p), nm) for p in mesh.node_set("x0") for nm in names))
    eqc = equilibrium(Multibody(clamped, spin=(W, (0, 0, 1))), NewtonSettings(n_steps=2))
    _, Kc = Centrifugal(W).evaluate(clamped, eqc.q)
    ref = gyroscopic_modal(clamped, (0.0, 0.0, W), n_modes=6, q=eqc.q, extra_stiffness=-Kc)
    assert r.omega == pytest.approx(ref.omega, rel=1e-8)
    assert r.rigid_modes == 0 and r.unstable_modes == 0 and r.dofs == clamped.n_free
    G = mb.constraints(eq.q, 0.0)[1]
    assert np.abs(G @ r.shapes).max() <= 1e-10 * np.abs(r.shapes).max()


def test_turning_hub_free_on_its_axle_sparse_gyroscopic_modes_equal_the_dense_ones():
    """The same strip on a hub free to spin on its axle: the spin is one rigid mode, and the sparse
    shift-invert modes equal the dense null-space ones."""
    mesh = rectangle_quads(6, 1, 1.0, 0.1)
    plate = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1))
    joints = [Revolute(0, (0, 0, 0), (0, 0, 1))] + [Fixed(int(n), 0) for n in mesh.node_set("x0")]
    mb = Multibody(plate, bodies=[hub], joints=joints, spin=(3.0, (0, 0, 1)))
    eq = equilibrium(mb, NewtonSettings(n_steps=2))
    dense, sparse = (system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=6, gyroscopic_dense_limit=lim))
                     for lim in (10**6, 0))
    assert sparse.omega == pytest.approx(dense.omega, rel=1e-8)
    assert dense.rigid_modes == sparse.rigid_modes == 1 and dense.dofs == sparse.dofs
