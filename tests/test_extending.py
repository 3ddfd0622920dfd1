"""Adding an element, as docs/architecture.md describes it: a toy constant-strain membrane
triangle written here, registered, and run by the unchanged analyses.

The toy is linear (small strain, no rotation invariance: enough for linear analyses). It is
checked against closed forms: the uniaxial patch test (a uniform stress state is exact on any
mesh: u_x = p x / (E h), u_y = -nu p y / (E h)), the finite differences of its energy, and the
in-plane rigid modes of a free plate.
"""

import numpy as np
import pytest

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.static import linear_static
from flexplate.elements import ELEMENTS, Element, element_class, register
from flexplate.elements.base import RigidMotionsFromTransform
from flexplate.loads import EdgeLoad, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model


class ToyMembrane(RigidMotionsFromTransform, Element):
    """Constant-strain triangle, membrane only (three translations per node, z without stiffness).

    ::

        3
        | \\      u = sum_a N_a u_a,  N linear;  eps = B u (eps_xx, eps_yy, gamma_xy)
        |   \\    W = 1/2 h A eps^T D eps  (plane stress D)
        1 --- 2
    """

    name = "toy-cst"
    cell_type = "triangle"
    dof_names = ("x", "y", "z")
    subproblems = {"transverse": ("x", "y"), "inplane": ("z",), "full": ()}
    edge_conditions = {"S": {"x": ("y",), "y": ("x",)}, "C": {"x": ("x", "y", "z"), "y": ("x", "y", "z")},
                       "M": {"x": ("y",), "y": ("x",)}}

    def __init__(self, mesh, section):
        super().__init__(mesh, section)
        X = mesh.nodes[mesh.cells][:, :, :2]  # plate-plane coordinates (n, 3, 2)
        d1, d2 = X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]
        self.area = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        # gradients of the linear shape functions (n, 3, 2)
        J = np.stack([d1, d2], axis=2)  # columns d1, d2
        Jinv = np.linalg.inv(J)
        dN_ref = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
        G = dN_ref @ Jinv  # (n, 3, 2)
        B = np.zeros((mesh.n_cells, 3, 9))
        B[:, 0, 0::3] = G[:, :, 0]
        B[:, 1, 1::3] = G[:, :, 1]
        B[:, 2, 0::3] = G[:, :, 1]
        B[:, 2, 1::3] = G[:, :, 0]
        # in plate axes: the plate's frame rotates the cell's translations
        T = np.kron(np.eye(3), mesh.frame.T)
        self.B = B @ T
        m = section.material
        D = m.E / (1 - m.nu**2) * np.array([[1, m.nu, 0], [m.nu, 1, 0], [0, 0, (1 - m.nu) / 2]])
        self.K = section.thickness * self.area[:, None, None] * np.einsum("nai,ab,nbj->nij", self.B, D, self.B)
        Mn = m.rho * section.thickness * self.area[:, None, None] / 12.0 * (np.ones((3, 3)) + np.eye(3))
        self.M = np.einsum("nab,ij->naibj", Mn, np.eye(3)).reshape(-1, 9, 9)

    def initial_coordinates(self):
        return np.asarray(self.mesh.points, float).ravel().copy()

    def _u(self, q):
        return self.gather(q) - self.gather(self.initial_coordinates())

    def strains(self, q):
        return np.einsum("nai,ni->na", self.B, self._u(q))

    def strain_energy(self, q):
        u = self._u(q)
        return 0.5 * np.einsum("ni,nij,nj->n", u, self.K, u)

    def internal_force(self, q):
        return np.einsum("nij,nj->ni", self.K, self._u(q))

    def tangent(self, q):
        return self.K.copy()

    def mass(self, q):
        return self.M.copy()

    def edge_load(self, nodes, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0)):
        f = np.zeros((self.mesh.n_nodes, 3))
        p = self.mesh.frame @ np.asarray(force, float)
        X = self.mesh.points[nodes]
        for a, b, L in zip(nodes[:-1], nodes[1:], np.linalg.norm(np.diff(X, axis=0), axis=1)):
            f[a] += 0.5 * L * p
            f[b] += 0.5 * L * p
        return f.ravel()

    def node_slopes(self, q):
        return np.zeros((self.mesh.n_nodes, 2))

    def linear_slopes(self, dq):
        return np.zeros((self.mesh.n_nodes, 2))

    def rigid_transform(self, q, Q, t):
        x = np.asarray(q, float).reshape(-1, 3)
        return (x @ np.asarray(Q, float).T + t).ravel()


@pytest.fixture(scope="module", autouse=True)
def toy():
    register(ToyMembrane)
    yield ToyMembrane
    ELEMENTS.pop(ToyMembrane.name, None)


SEC = Section(Material(2.0e5, 0.3, 1.0), 0.01)


def test_the_toy_is_found_by_name():
    assert element_class("toy-cst") is ToyMembrane


@pytest.mark.parametrize("pattern", ["diamond", "/"])
def test_the_toy_passes_the_uniaxial_patch_test(pattern):
    mesh = rectangle_triangles(4, 3, 1.0, 0.75, pattern=pattern)
    # rollers: x fixed on x0, y fixed on y0; a tension p [N/m] on x1
    model = Model(mesh, "toy-cst", SEC, "SSFF", "inplane")
    p = 3.0
    f, _ = evaluate_loads(model, [EdgeLoad("x1", (p, 0.0, 0.0))], model.q0)
    u = linear_static(model, f).reshape(-1, 3)
    X = mesh.points
    E, nu, h = 2.0e5, 0.3, 0.01
    np.testing.assert_allclose(u[:, 0], p * X[:, 0] / (E * h), rtol=0, atol=1e-12 * p / (E * h))
    np.testing.assert_allclose(u[:, 1], -nu * p * X[:, 1] / (E * h), rtol=0, atol=1e-12 * p / (E * h))


def test_the_toy_force_is_the_gradient_of_its_energy():
    mesh = rectangle_triangles(2, pattern="diamond")
    el = ToyMembrane(mesh, SEC)
    rng = np.random.default_rng(3)
    q = el.initial_coordinates() + 1e-3 * rng.standard_normal(el.n_dofs)
    f = np.zeros(el.n_dofs)
    np.add.at(f, el.cell_dofs.ravel(), el.internal_force(q).ravel())
    eps = 1e-6
    for i in rng.choice(el.n_dofs, 8, replace=False):
        e = np.zeros(el.n_dofs)
        e[i] = eps
        fd = (el.strain_energy(q + e).sum() - el.strain_energy(q - e).sum()) / (2 * eps)
        assert fd == pytest.approx(f[i], rel=1e-7, abs=1e-12)


def test_a_free_toy_plate_has_three_inplane_rigid_modes():
    model = Model(rectangle_triangles(3, pattern="diamond"), "toy-cst", SEC, "FFFF", "inplane")
    res = modal(model, ModalSettings(n_modes=2, kind="inplane"))
    assert res.rigid_modes == 3 and np.all(res.omega > 0)


# -- adding a joint --------------------------------------------------------------------
from dataclasses import dataclass  # noqa: E402

import scipy.sparse as sp  # noqa: E402

from flexplate.multibody import Joint, Multibody  # noqa: E402


@dataclass(frozen=True)
class Rod(Joint):
    """A rigid rod from a plate node to a fixed anchor: ``|x - p|^2 - L^2 = 0`` with L the
    reference distance, one quadratic row ``1/2 q^T H q + c . q + e``."""

    node: int
    anchor: tuple

    def add_rows(self, system, rows):
        el = system.model.kernel
        k = system.node_index(self.node)
        idx = [k * el.n_dofs_per_node + d for d in el.position_dofs]
        p = np.asarray(self.anchor, float)
        x0 = system.model.q0[idx]
        H = sp.csr_matrix((np.full(3, 2.0), (idx, idx)), shape=(system.n, system.n))
        rows.add({i: -2.0 * p[c] for c, i in enumerate(idx)}, e=float(p @ p - (x0 - p) @ (x0 - p)), H=H)


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-batoz"])
def test_a_toy_joint_supports_like_the_support_it_linearizes_to(element):
    """Vertical rods at the tip of a cantilever strip: in the linear problem they fix the tips'
    transverse displacement exactly, like ``extra_fixed``; in the nonlinear one the tips stay
    on their circles."""
    from flexplate.analysis.constrained import equilibrium, linear_equilibrium
    from flexplate.analysis.nonlinear import NewtonSettings
    from flexplate.loads import NodalForce

    mesh = rectangle_quads(8, 1, 1.0, 0.1) if element.startswith("ancf") else \
        rectangle_triangles(8, 1, 1.0, 0.1, pattern="diamond")
    sec = Section(Material(1.0e5, 0.0, 1.0), 0.01)
    tips = [int(n) for n in mesh.node_set("x1")]
    mid = int(np.argmin(np.linalg.norm(mesh.points - [0.5, 0.0, 0.0], axis=1)))
    load = [NodalForce(np.array([mid]), (0.0, 0.0, -1e-4))]
    plate = Model(mesh, element, sec, "CFFF", "full")
    rods = [Rod(n, tuple(mesh.points[n] + [0.0, 0.0, 1.0])) for n in tips]
    system = Multibody(plate, joints=rods, loads=load)
    u_all, _ = linear_equilibrium(system)
    ref = Model(mesh, element, sec, "CFFF", "full", extra_fixed=tuple((n, "z") for n in tips))
    f, _ = evaluate_loads(ref, load, ref.q0)
    u_ref = linear_static(ref, f)
    u = u_all[: plate.n_dofs]
    assert np.abs(u - u_ref).max() <= 1e-9 * np.abs(u_ref).max() and np.abs(u_ref).max() > 0
    big = Multibody(plate, joints=rods, loads=[NodalForce(np.array([mid]), (0.0, 0.0, -2e-2))])
    qn = equilibrium(big, NewtonSettings(n_steps=4)).q
    x = plate.kernel.node_translations(qn[: plate.n_dofs])
    for rod in rods:
        assert np.linalg.norm(x[rod.node] - rod.anchor) == pytest.approx(1.0, abs=1e-10)


def test_a_weld_on_an_element_without_rotations_or_slopes_is_refused():
    """The toy membrane declares neither NodeRotations nor Slopes: a Fixed joint (which holds a
    node's orientation) says so in one line; the ANCF and DKT elements declare theirs."""
    from flexplate.elements.ancf.thin import ANCFThinPlate
    from flexplate.elements.base import NodeRotations, Slopes
    from flexplate.elements.dkt.spacar import DKTSpacar
    from flexplate.errors import InputError
    from flexplate.multibody import Fixed, Multibody, RigidBody

    assert isinstance(ANCFThinPlate, Slopes) and not isinstance(ANCFThinPlate, NodeRotations)
    assert isinstance(DKTSpacar, NodeRotations) and not isinstance(DKTSpacar, Slopes)
    assert not isinstance(ToyMembrane, Slopes) and not isinstance(ToyMembrane, NodeRotations)
    mesh = rectangle_triangles(2, pattern="diamond")
    plate = Model(mesh, "toy-cst", SEC, "FFFF", "inplane")
    hub = RigidBody(1.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="has neither rotation coordinates nor slopes"):
        Multibody(plate, [hub], [Fixed(0, 0)])


def test_capabilities_are_declared_and_an_element_without_one_is_refused_in_one_line():
    """Rigid kinematics and loads are protocols: the built-in elements declare them (the toy
    takes no pressure), the toy takes its rigid motions from the mixin, and an element without
    rigid kinematics (the toy's methods on a bare Element) is refused by the free-part check of
    a static solve with the protocol's name, not an AttributeError."""
    from flexplate.elements.base import Loadable, PressureLoads, RigidKinematics, capable
    from flexplate.errors import InputError
    from flexplate.loads import Pressure

    assert {"ancf-tp", "ancf-fp", "ancf-fp-nl", "dkt-spacar", "dkt-batoz", "toy-cst"} <= set(capable(RigidKinematics))
    assert set(capable(Loadable)) >= {"ancf-tp", "ancf-fp", "dkt-spacar", "dkt-batoz", "toy-cst"}
    assert capable(PressureLoads) == ["ancf-fp", "ancf-fp-nl", "ancf-tp", "ancf-tp48", "dkt-batoz", "dkt-spacar"]
    plate = Model(rectangle_triangles(2, pattern="diamond"), "dkt-spacar", SEC, "CFFF")
    f, _ = evaluate_loads(plate, [Pressure(2.0)], plate.q0)
    assert abs(f.reshape(-1, 6)[:, 2].sum()) == pytest.approx(2.0, rel=1e-12)  # p times the 1 m^2 plate
    toy = Model(rectangle_triangles(2, pattern="diamond"), "toy-cst", SEC, "FFFF", "inplane")
    with pytest.raises(InputError, match=r"'toy-cst' does not provide PressureLoads \(pressure loads\); allowed: "
                                         r".*dkt-spacar"):
        evaluate_loads(toy, [Pressure(2.0)], toy.q0)

    def init(self, mesh, section):  # the toy's arrays, on an Element without the mixin
        self.__dict__.update(ToyMembrane(mesh, section).__dict__)

    body = {k: v for k, v in ToyMembrane.__dict__.items() if k not in ("__dict__", "__weakref__", "__init__")}
    bare = type("ToyBare", (Element,), body | {"name": "toy-bare", "__init__": init})
    assert not isinstance(bare, RigidKinematics) and isinstance(ToyMembrane, RigidKinematics)
    register(bare)
    try:
        model = Model(rectangle_triangles(2, pattern="diamond"), "toy-bare", SEC, "FFFF", "inplane")
        with pytest.raises(InputError, match=r"'toy-bare' does not provide RigidKinematics"):
            linear_static(model, np.ones(model.n_dofs))
    finally:
        ELEMENTS.pop("toy-bare", None)
