"""The convergent large-rotation triangle ``dkt-batoz``: element checks and convergence on general meshes."""

import numpy as np
import pytest
from conftest import assert_force_and_tangent_match_energy

from flexplate import meshgen
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.elements.base import default_triangle, element_class
from flexplate.elements.dkt.batoz import DKTBatoz, dkt_curvature_nodal, strains_to_nodal
from flexplate.elements.dkt.spacar import DKTSpacar
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_triangles
from flexplate.model import Model
from flexplate.paper import table_column
from flexplate.paper.normalization import Omega, omega0
from flexplate.reference.closed_form import clamped_disk_lambdas
from flexplate.rotations import expmap

SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)
NODES = ((0.0, 0.0), (1.1, 0.2), (0.3, 0.9))


def _one(nodes=NODES, E=2.0, nu=0.3, rho=1.5, h=0.1):
    return DKTBatoz(from_arrays(nodes, [[0, 1, 2]]), Section(Material(E, nu, rho), h))


def test_registered_names_and_default_choice():
    assert element_class("dkt-batoz") is DKTBatoz
    assert element_class("dkt-lr") is DKTBatoz
    for mesh in (
        rectangle_triangles(4, pattern="/"),  # dkt-spacar converges only without free edges here (docs/elements.md)
        rectangle_triangles(4, pattern="\\"),
        rectangle_triangles(4, pattern="diamond"),
        meshgen.structured_triangles(4, pattern="unionjack"),
        meshgen.perturbed(meshgen.structured_triangles(4), 0.2),
        meshgen.delaunay_rectangle(4),
        meshgen.disk(2),
    ):
        assert default_triangle(mesh) == "dkt-batoz"


# --- the DKT field on the nine nodal parameters ----------------------------------------
def test_dkt_reproduces_every_quadratic_exactly(rng):
    P = np.array(NODES)[None]
    pts = rng.dirichlet(np.ones(3), size=7)
    B = dkt_curvature_nodal(P, pts)[0]  # (7, 3, 9)
    for _ in range(3):
        c = rng.normal(size=6)  # w = c0 + c1 x + c2 y + c3 x^2/2 + c4 y^2/2 + c5 x y
        x, y = P[0].T
        dof = np.column_stack([c[0] + c[1] * x + c[2] * y + c[3] * x * x / 2 + c[4] * y * y / 2 + c[5] * x * y,
                               c[1] + c[3] * x + c[5] * y, c[2] + c[4] * y + c[5] * x]).ravel()
        np.testing.assert_allclose(B @ dof, np.broadcast_to([c[3], c[4], 2 * c[5]], (7, 3)), atol=1e-12)


def test_strain_map_inverse_and_rigid_modes():
    """X maps eps_4..eps_9 to nodal gradients of wbar with T X = I; T (the
    linearized Eq. (2) on w, w_x, w_y) annihilates the three rigid modes."""
    el = _one()
    q0 = el.initial_coordinates()
    T = np.zeros((6, 9))
    t = 1e-6
    for node in range(3):
        for k, (dof, sign) in enumerate(((2, 1.0), (4, -1.0), (3, 1.0))):  # w, w_x = -ry, w_y = rx
            d = np.zeros(18)
            d[6 * node + dof] = sign * t
            T[:, 3 * node + k] = (el.strains(q0 + d) - el.strains(q0 - d))[0, 3:] / (2 * t)
    X = strains_to_nodal(el.mesh.nodes[el.mesh.cells])[0]
    np.testing.assert_allclose(T @ X, np.eye(6), atol=1e-9)
    x, y = el.mesh.nodes.T
    one, zero = np.ones(3), np.zeros(3)
    for w, wx, wy in ((one, zero, zero), (x, one, zero), (y, zero, one)):  # w = 1, x, y
        np.testing.assert_allclose(T @ np.column_stack([w, wx, wy]).ravel(), 0.0, atol=1e-9)
    # hence S_b = X^T K9 X reproduces the nine-parameter DKT stiffness K9 on (w, w_x, w_y)
    B9 = dkt_curvature_nodal(el.mesh.nodes[el.mesh.cells])[0]
    Ebar = el.section.D * np.array([[1, 0.3, 0], [0.3, 1, 0], [0, 0, 0.35]])
    K9 = np.einsum("gai,ab,gbj->ij", B9, Ebar, B9) * el.area[0] / 3
    np.testing.assert_allclose(T.T @ el.S_bending[0] @ T, K9, atol=1e-8 * np.abs(K9).max())


def test_bending_stiffness_symmetric_positive_definite():
    el = DKTBatoz(meshgen.delaunay_rectangle(4), SECTION)
    S = el.S_bending
    np.testing.assert_allclose(S, np.swapaxes(S, 1, 2), atol=1e-14 * np.abs(S).max())
    assert np.linalg.eigvalsh(S).min(axis=1).min() > 0


def test_everything_but_the_bending_stiffness_is_the_spacar_element(rng):
    mesh = meshgen.delaunay_rectangle(3)
    a, b = DKTBatoz(mesh, SECTION), DKTSpacar(mesh, SECTION)
    q = a.initial_coordinates() + rng.normal(size=a.n_dofs) * 0.3
    np.testing.assert_array_equal(a.S_membrane, b.S_membrane)
    np.testing.assert_array_equal(a.strains(q), b.strains(q))
    np.testing.assert_array_equal(a.mass(q), b.mass(q))
    assert not np.allclose(a.S_bending, b.S_bending)


# --- rigid-motion invariance at large rotations -------------------------------------
def test_rigid_motion_gives_zero_strain_and_force(rng):
    for el in (_one(), DKTBatoz(meshgen.disk(2), SECTION)):
        q0 = el.initial_coordinates()
        for _ in range(4):
            Q = expmap(rng.normal(size=(1, 3)) * 2.0)[0]
            q = el.rigid_transform(q0, Q, rng.normal(size=3) * 3)
            scale = np.abs(q).max()  # round-off of the edge vectors l_i
            assert np.abs(el.strains(q)).max() < 1e-13 * scale
            assert np.abs(el.internal_force(q)).max() < 1e-13 * scale * el.section.material.E


def test_strains_energy_force_of_a_deformed_element_are_rotation_invariant(rng):
    el = _one()
    q = el.initial_coordinates() + rng.normal(size=18) * 0.2
    Q = expmap(np.array([[0.4, -2.1, 1.3]]))[0]
    qr = el.rigid_transform(q, Q, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(el.strains(qr), el.strains(q), atol=1e-12)
    np.testing.assert_allclose(el.strain_energy(qr), el.strain_energy(q), rtol=1e-12)
    # nodal forces rotate with the positions
    f, fr = el.internal_force(q)[0].reshape(3, 6), el.internal_force(qr)[0].reshape(3, 6)
    np.testing.assert_allclose(fr[:, :3], f[:, :3] @ Q.T, atol=1e-11 * np.abs(f).max())


@pytest.mark.parametrize("scale", [0.05, 0.5])
def test_force_and_tangent_match_finite_differences(rng, scale):
    el = _one()
    q = el.initial_coordinates() + rng.normal(size=18) * scale
    assert_force_and_tangent_match_energy(el, q)


# --- global behaviour ----------------------------------------------------------------
def test_free_3d_plate_has_exactly_six_zero_frequencies():
    model = Model(meshgen.delaunay_rectangle(3), "dkt-batoz", SECTION, "FFFF", "full")
    import scipy.linalg as sla

    lam = np.sort(sla.eigh(model.reduce(model.stiffness()).toarray(), model.reduce(model.mass()).toarray(),
                           eigvals_only=True))
    scale = omega0(model)**2
    assert np.all(np.abs(lam[:6]) < 1e-9 * scale)
    assert lam[6] > 1e-2 * scale


def test_clamped_disk_reference_values():
    lam = clamped_disk_lambdas(8)
    np.testing.assert_allclose(lam, [10.2158, 21.2604, 21.2604, 34.8770, 34.8770, 39.7711, 51.0300, 51.0300],
                               atol=1e-4)


SSSS = np.array([2.0, 5.0, 5.0, 8.0, 10.0, 10.0])
CCCC = np.array(table_column(8, 3)[:6], dtype=float)  # Table 8, Analytic: 3.646062, 7.436351, ...


def _rect(family, n):
    if family == "perturbed":
        return meshgen.perturbed(meshgen.structured_triangles(n, pattern="/"), 0.25, seed=n)
    return meshgen.delaunay_rectangle(n, seed=n)


def _errors(element, family, bc, levels):
    ref = SSSS if bc == "SSSS" else CCCC
    out = []
    for n in levels:
        model = Model(_rect(family, n), element, SECTION, bc, "transverse")
        r = modal(model, ModalSettings(n_modes=6, kind="transverse"))
        out.append(np.abs(Omega(model, r) / ref - 1))
    return np.array(out)


def _disk_errors(element, levels):
    ref = clamped_disk_lambdas(6)
    out = []
    for n in levels:
        mesh = meshgen.disk(n, seed=n)
        fixed = meshgen.node_set_dofs(mesh, "boundary", ("z", "rx", "ry"))
        model = Model(mesh, element, SECTION, "FFFF", "transverse", extra_fixed=fixed)
        r = modal(model, ModalSettings(n_modes=6, kind="transverse"))
        R = 1.0
        lam = r.omega * R**2 * np.sqrt(SECTION.material.rho * SECTION.thickness / SECTION.D)
        out.append(np.abs(lam / ref - 1))
    return np.array(out)


@pytest.mark.parametrize("family", ["perturbed", "delaunay"])
@pytest.mark.parametrize("bc", ["SSSS", "CCCC"])
def test_square_frequencies_converge_at_second_order(family, bc):
    e = _errors("dkt-batoz", family, bc, (8, 16, 32))
    rate_first = np.log2(e[-2, 0] / e[-1, 0])
    rate_worst = np.log2(e[-2].max() / e[-1].max())
    assert rate_first > 1.7 and rate_worst > 1.7, (rate_first, rate_worst)
    assert e[-1].max() < 4e-3


def test_clamped_disk_frequencies_converge_at_second_order():
    e = _disk_errors("dkt-batoz", (4, 8, 16))
    rates = np.log2(e[-2] / e[-1])
    assert rates.min() > 1.7, rates
    assert e[-1].max() < 3e-3


def test_spacar_triangle_stalls_on_perturbed_meshes():
    """Documented failure: with its patch-test failure the BCIZ field (3)
    stalls near 0.75 % error on perturbed meshes (observed rate ~0.1-0.2 for
    16 -> 32), while dkt-batoz on the same meshes is at 0.04 %."""
    e = _errors("dkt-spacar", "perturbed", "SSSS", (16, 32))
    assert np.log2(e[0, 0] / e[1, 0]) < 1.0
    assert e[1, 0] > 5e-3
