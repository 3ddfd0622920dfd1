"""Patch tests of every triangle element on structured, perturbed and unstructured meshes.

A patch is a mesh whose node set ``"boundary"`` is prescribed. Two exact
states, with the matching nodal rotations (``rx = w_y``, ``ry = -w_x``):

- constant membrane strain: ``u = ex x + g/2 y``, ``v = g/2 x + ey y``;
- constant curvature: ``w = (kx x^2 + ky y^2 + 2 kxy x y) / 2``.

(a) Equilibrium: the nodal forces ``K u_exact`` vanish at the interior nodes
    (to round-off, relative to the boundary reactions).
(b) Solve: with the boundary prescribed and the interior free, ``K u = 0``
    returns the exact interior values, and every cell the exact strains /
    curvatures.

The paper's element (``dkt-spacar``, Eq. (3), the BCIZ cubic) passes the
membrane test everywhere and the bending test only on one-way meshes; on
the others the test asserts the measured O(1) spurious forces
(expected failure, documented in docs/elements.md).
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from flexplate import meshgen
from flexplate.elements.base import ELEMENTS, element_class
from flexplate.material import Material, Section
from flexplate.model import Model
from flexplate.rotations import expmap

SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)
CENTRE = np.array([0.37, 0.21])  # off-centre origin of the exact fields: no symmetry helps
STRAIN = (1.0, -0.4, 0.7)  # ex, ey, gamma_xy
CURVATURE = (1.0, -0.6, 0.45)  # kx, ky, kxy

element_class("dkt-spacar")  # import the element modules (registers them)
TRIANGLES = sorted({c.name for c in ELEMENTS.values() if c.cell_type == "triangle"})

MESHES = {
    "one-way": lambda: meshgen.structured_triangles(5, 4, 1.0, 0.8, "/"),
    "one-way-back": lambda: meshgen.structured_triangles(4, pattern="\\"),
    "diamond": lambda: meshgen.structured_triangles(6, pattern="diamond"),
    "unionjack": lambda: meshgen.structured_triangles(6, pattern="unionjack"),
    "herringbone": lambda: meshgen.structured_triangles(6, pattern="herringbone"),
    "perturbed-one-way": lambda: meshgen.perturbed(meshgen.structured_triangles(6, pattern="/"), 0.25, seed=3),
    "perturbed-unionjack": lambda: meshgen.perturbed(meshgen.structured_triangles(6, pattern="unionjack"), 0.25, 4),
    "delaunay": lambda: meshgen.delaunay_rectangle(6, seed=1),
    "disk": lambda: meshgen.disk(3, seed=2),
}
ONE_WAY = ("one-way", "one-way-back")
# measured spurious interior force / largest boundary reaction of dkt-spacar
# under constant curvature (these meshes, these fields): 1.17 diamond,
# 1.17 union jack, 0.15 herringbone, 0.82 perturbed one-way, 1.8 perturbed
# union jack, 0.67 Delaunay, 1.3 disk; dkt-batoz: < 3e-11 on all of them
SPACAR_BENDING_FAILS_ABOVE = 0.1


def exact_field(mesh, kind):
    x, y = (mesh.nodes - CENTRE).T
    u = np.zeros((mesh.n_nodes, 6))
    if kind == "membrane":
        ex, ey, g = STRAIN
        u[:, 0] = ex * x + 0.5 * g * y
        u[:, 1] = 0.5 * g * x + ey * y
    else:
        kx, ky, kxy = CURVATURE
        u[:, 2] = 0.5 * (kx * x * x + ky * y * y + 2 * kxy * x * y)
        u[:, 3] = ky * y + kxy * x  # rx = w_y
        u[:, 4] = -(kx * x + kxy * y)  # ry = -w_x
    return u.ravel()


DOFS = {"membrane": [0, 1], "bending": [2, 3, 4]}


def _interior(mesh):
    return np.setdiff1d(np.arange(mesh.n_nodes), mesh.node_set("boundary"))


def spurious_force(model, kind):
    """max |interior nodal force| / max |boundary reaction| of the exact field."""
    mesh = model.mesh
    f = (model.stiffness() @ exact_field(mesh, kind)).reshape(mesh.n_nodes, -1)[:, DOFS[kind]]
    return np.abs(f[_interior(mesh)]).max() / np.abs(f[mesh.node_set("boundary")]).max()


def _passes(element, mesh_name, kind):
    return not (element == "dkt-spacar" and kind == "bending" and mesh_name not in ONE_WAY)


@pytest.fixture(scope="module")
def models():
    cache = {}

    def get(element, mesh_name):
        key = (element, mesh_name)
        if key not in cache:
            cache[key] = Model(MESHES[mesh_name](), element, SECTION, "FFFF", "full")
        return cache[key]

    return get


@pytest.mark.parametrize("mesh_name", list(MESHES))
@pytest.mark.parametrize("element", TRIANGLES)
@pytest.mark.parametrize("kind", ["membrane", "bending"])
def test_equilibrium_patch_test(models, element, mesh_name, kind):
    r = spurious_force(models(element, mesh_name), kind)
    if _passes(element, mesh_name, kind):
        assert r < 1e-10, f"{element} on {mesh_name}: spurious {kind} force {r:.3g}"
    else:
        # expected failure of the BCIZ cubic, Eq. (3): O(1) spurious forces
        assert r > SPACAR_BENDING_FAILS_ABOVE, f"{element} on {mesh_name}: {r:.3g}"


def _linear_strains(el, u, t=1e-6):
    q0 = el.initial_coordinates()
    return (el.strains(q0 + t * u) - el.strains(q0 - t * u)) / (2 * t)


@pytest.mark.parametrize("mesh_name", list(MESHES))
@pytest.mark.parametrize("element", TRIANGLES)
@pytest.mark.parametrize("kind", ["membrane", "bending"])
def test_patch_solve_recovers_the_exact_field(models, element, mesh_name, kind):
    model = models(element, mesh_name)
    mesh, el = model.mesh, model.kernel
    u_exact = exact_field(mesh, kind)
    K = model.stiffness().tocsr()
    nd = el.n_dofs_per_node
    inner = _interior(mesh)
    free = (inner[:, None] * nd + np.array(DOFS[kind])).ravel()
    fixed = np.setdiff1d(np.arange(el.n_dofs), free)
    u = u_exact.copy()
    u[free] = spla.spsolve(K[free][:, free].tocsc(), -(K[free][:, fixed] @ u_exact[fixed]))
    err = np.abs(u[free] - u_exact[free]).max() / np.abs(u_exact).max()
    eps = _linear_strains(el, u)
    if kind == "membrane":
        # constant strain: edge elongation eps_i = L_i^T E L_i / L_i
        ex, ey, g = STRAIN
        E = np.array([[ex, g / 2], [g / 2, ey]])
        P = mesh.nodes[mesh.cells]
        l = P[:, [2, 0, 1]] - P[:, [1, 2, 0]]
        expected = np.einsum("nei,ij,nej->ne", l, E, l) / el.length
        got = eps[:, :3]
    else:
        kappa = np.einsum("ngcj,nj->ngc", el.B_curvature, eps[:, 3:])
        expected = np.broadcast_to(np.array([CURVATURE[0], CURVATURE[1], 2 * CURVATURE[2]]), kappa.shape)
        got = kappa
    strain_err = np.abs(got - expected).max() / np.abs(expected).max()
    if _passes(element, mesh_name, kind):
        assert err < 1e-9, f"interior values off by {err:.3g}"
        assert strain_err < 1e-7, f"strains/curvatures off by {strain_err:.3g}"
    else:
        # the spurious forces drive the interior away from the exact field
        assert err > 1e-3 and strain_err > 1e-2


@pytest.mark.parametrize("element", TRIANGLES)
def test_exact_nodal_curvature_field_gives_exact_cell_curvatures(models, element):
    """Both bending fields contain the complete quadratic: exact nodal data,
    exact curvature in every cell, on any mesh (the BCIZ failure is one of
    equilibrium between cells, not of the element's interpolation)."""
    model = models(element, "delaunay")
    el = model.kernel
    eps = _linear_strains(el, exact_field(model.mesh, "bending"))
    kappa = np.einsum("ngcj,nj->ngc", el.B_curvature, eps[:, 3:])
    np.testing.assert_allclose(kappa, np.broadcast_to([1.0, -0.6, 0.9], kappa.shape), atol=1e-7)


@pytest.mark.parametrize("element", TRIANGLES)
@pytest.mark.parametrize("mesh_name", ["delaunay", "perturbed-unionjack"])
def test_membrane_patch_at_large_strain_and_rotation(models, element, mesh_name):
    """Homogeneous finite in-plane stretch then a large rigid rotation: the
    strains (1) are the exact Green strains, the bending strains (2) vanish,
    and with the nodal triads turned by the polar rotation of F the drilling
    measure vanishes too, so the interior nodal forces of the nonlinear kernel
    vanish exactly."""
    model = models(element, mesh_name)
    mesh, el = model.mesh, model.kernel
    assert el.drilling > 0
    F = np.array([[1.25, 0.2], [-0.1, 0.85]])
    q = el.initial_coordinates().reshape(-1, 6)
    q[:, :2] = mesh.nodes @ F.T
    q[:, 5] = np.arctan2(F[1, 0] - F[0, 1], F[0, 0] + F[1, 1])  # rotation of the polar decomposition
    Q = expmap(np.array([[0.9, -1.7, 0.6]]))[0]
    q = el.rigid_transform(q.ravel(), Q, np.array([0.3, -2.0, 1.0]))
    f = model.assembler.vector(el.internal_force(q)).reshape(-1, 6)
    inner, bnd = _interior(mesh), mesh.node_set("boundary")
    assert np.abs(f[inner]).max() < 1e-12 * np.abs(f[bnd]).max()
    assert np.abs(el.strains(q)[:, 3:]).max() < 1e-13
    assert np.abs(el.drilling_strains(q)).max() < 1e-13


@pytest.mark.parametrize("mesh_name", ["delaunay", "herringbone", "disk"])
def test_bending_patch_with_the_nonlinear_kernel(models, mesh_name):
    """The convergent elements' nonlinear internal force, linearized by central
    differences, passes the bending patch test too. The cubic term of f(t u)
    is amplified by the membrane/bending ratio 12/h^2, so the t^2 error of
    the central difference is removed by Richardson extrapolation."""
    for name in [e for e in TRIANGLES if e != "dkt-spacar"]:
        model = models(name, mesh_name)
        mesh, el = model.mesh, model.kernel
        u = exact_field(mesh, "bending")
        q0 = el.initial_coordinates()

        def central(t, model=model, el=el, q0=q0, u=u):
            fp = model.assembler.vector(el.internal_force(q0 + t * u))
            fm = model.assembler.vector(el.internal_force(q0 - t * u))
            return (fp - fm) / (2 * t)

        t = 1e-5
        f = ((4 * central(t / 2) - central(t)) / 3).reshape(-1, 6)
        inner, bnd = _interior(mesh), mesh.node_set("boundary")
        ratio = np.abs(f[inner]).max() / np.abs(f[bnd]).max()
        assert ratio < 1e-9, ratio
