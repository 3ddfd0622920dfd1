"""Analyses and constraints, element-agnostic checks, on the DKT."""

import numpy as np
import pytest

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.static import free_rigid_motions, linear_static
from flexplate.errors import InputError, MeshError, SingularModelError
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.reference.closed_form import ssss_omega
from flexplate.rotations import expmap


def test_free_3d_plate_has_exactly_six_zero_frequencies(section):
    model = Model(rectangle_triangles(3, pattern="/"), "dkt-spacar", section, "FFFF", "full")
    K = model.reduce(model.stiffness()).toarray()
    M = model.reduce(model.mass()).toarray()
    import scipy.linalg as sla

    lam = np.sort(sla.eigh(K, M, eigvals_only=True))
    scale = model.section.bending_frequency(model.mesh.size[0])**2
    assert np.all(np.abs(lam[:6]) < 1e-9 * scale)
    assert lam[6] > 1e-2 * scale


def _perturbed_unionjack():
    from flexplate import meshgen

    return meshgen.perturbed(meshgen.structured_triangles(4, pattern="unionjack"), 0.2, seed=5)


@pytest.mark.parametrize("element,make_mesh", [("dkt-spacar", lambda: rectangle_triangles(4, pattern="/")),
                                               ("dkt-batoz", _perturbed_unionjack)])
def test_rotated_model_gives_the_same_frequencies(section, element, make_mesh):
    mesh = make_mesh()
    Q = expmap(np.array([[0.3, -1.1, 0.7]]))[0]
    base = modal(Model(mesh, element, section, "FFFF", "full"), ModalSettings(12))
    rot = modal(Model(mesh.placed(Q, [1.0, -2.0, 0.5]), element, section, "FFFF", "full"), ModalSettings(12))
    np.testing.assert_allclose(rot.omega, base.omega, rtol=1e-9)
    assert rot.kind == base.kind
    assert base.rigid_modes == rot.rigid_modes == 6


def test_ssss_converges_towards_navier(section):
    errs = []
    for n in (4, 8, 16):
        r = modal(Model(rectangle_triangles(n, pattern="diamond"), "dkt-spacar", section, "SSSS"), ModalSettings(1))
        errs.append(abs(r.omega[0] / section.bending_frequency(1.0) - ssss_omega(1)[0]))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 2e-2


def test_modal_units(section):
    model = Model(rectangle_triangles(4, 4, 2.0, 1.0), "dkt-spacar", section, "CCCC")
    r = modal(model, ModalSettings(3))
    # the frequency scale of a plate 2 m long: pi^2 sqrt(D / (rho h a^4))
    D = section.material.E * section.thickness**3 / (12 * (1 - section.material.nu**2))
    assert section.bending_frequency(2.0) == pytest.approx(np.pi**2 * np.sqrt(D / (section.material.rho
                                                                                   * section.thickness * 16)), rel=1e-14)
    np.testing.assert_allclose(r.f, r.omega / (2 * np.pi))
    # mass-orthonormal shapes
    M = model.mass()
    np.testing.assert_allclose(r.shapes.T @ M @ r.shapes, np.eye(3), atol=1e-9)


def test_sparse_and_dense_paths_agree(section):
    model = Model(rectangle_triangles(10, pattern="/"), "dkt-spacar", section, "FFFF")
    a = modal(model, ModalSettings(8, dense_limit=10_000))
    b = modal(model, ModalSettings(8, dense_limit=0))
    np.testing.assert_allclose(a.omega, b.omega, rtol=1e-10)


def test_static_unrestrained_names_free_motions(section):
    model = Model(rectangle_triangles(2), "dkt-spacar", section, "FFFF")
    assert free_rigid_motions(model) == ["translation z", "rotation about x", "rotation about y"]
    with pytest.raises(SingularModelError, match="translation z"):
        linear_static(model, np.zeros(model.kernel.n_dofs))
    model = Model(rectangle_triangles(2), "dkt-spacar", section, "SFFF")
    assert free_rigid_motions(model) == ["rotation about y"]  # the hinge x = 0
    assert free_rigid_motions(Model(rectangle_triangles(2), "dkt-spacar", section, "CFFF")) == []


def test_free_dof_counts_of_the_tables(section):
    mesh = rectangle_triangles(16, pattern="diamond")
    for sub, per_node in (("transverse", 3), ("inplane", 2)):
        assert Model(mesh, "dkt-spacar", section, "FFFF", sub).n_subproblem_dofs == 289 * per_node


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Material(E=-1.0), "E = -1.0"),
        (lambda: Material(nu=0.5), "nu = 0.5"),
        (lambda: Material(nu="a"), "not a number"),
        (lambda: Material(rho=0.0), "rho"),
        (lambda: Section(Material(), -0.1), "thickness = -0.1"),
        (lambda: Section(Material(), 0.0), "thickness"),
        (lambda: rectangle_triangles(0), "nx = 0"),
        (lambda: rectangle_triangles(2, pattern="zigzag"), "pattern"),
        (lambda: Model(rectangle_triangles(2), "dkt-spacar", Section(Material(), 0.1), "FFF"), "four letters"),
        (lambda: Model(rectangle_triangles(2), "dkt-spacar", Section(Material(), 0.1), "XFFF"), "four letters"),
        (lambda: Model(rectangle_triangles(2), "nope", Section(Material(), 0.1)), "unknown element"),
        (lambda: Model(rectangle_quads(2), "dkt-spacar", Section(Material(), 0.1)), "triangle mesh"),
    ],
)
def test_bad_input_has_a_clear_message(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_degenerate_and_inverted_cells_are_rejected():
    with pytest.raises(MeshError, match="zero-area"):
        from_arrays([[0, 0], [1, 0], [2, 0], [0, 1]], [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(MeshError, match="inverted"):
        from_arrays([[0, 0], [1, 0], [0, 1]], [[0, 2, 1]])
    with pytest.raises(MeshError, match="not used"):
        from_arrays([[0, 0], [1, 0], [0, 1], [5, 5]], [[0, 1, 2]])


def test_rigid_modes_are_found_by_their_shape_whatever_their_eigenvalue(section):
    """With the frequency threshold switched off, the rigid modes of a free plate are
    still recognized (they lie in the span of the admissible rigid motions)."""
    model = Model(rectangle_triangles(6, pattern="/"), "dkt-spacar", section, "FFFF")
    strict = modal(model, ModalSettings(5, rigid_tol=1e-300))
    default = modal(model, ModalSettings(5))
    assert strict.rigid_modes == default.rigid_modes == 3
    np.testing.assert_allclose(strict.omega, default.omega, rtol=1e-10)
    inplane = modal(Model(rectangle_triangles(6, pattern="/"), "dkt-spacar", section, "FFFF", "inplane"),
                    ModalSettings(3, rigid_tol=1e-300))
    assert inplane.rigid_modes == 3


@pytest.mark.parametrize("element", ["dkt-spacar", "ancf-tp"])
def test_rigid_motions_from_the_mesh_alone(element):
    """The six rigid motions equal central differences of rigid_transform about the
    reference, and a chunked modal analysis finds them without building the whole-mesh
    kernel (its per-cell data is what the chunks avoid)."""
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.mesh import rectangle_quads
    from flexplate.rotations import expmap

    mesh = rectangle_triangles(6) if element.startswith("dkt") else rectangle_quads(6)
    model = Model(mesh, element, Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "full", chunk_cells=20)
    R = model.layout.rigid_motions()
    assert "kernel" not in model.__dict__
    el = model.kernel
    q0, c, eps = el.initial_coordinates(), mesh.points.mean(axis=0), 1e-6
    fd = []
    for k in range(6):
        e = np.eye(3)[k % 3] * eps
        Qp, Qm = (expmap(e[None])[0], expmap(-e[None])[0]) if k >= 3 else (np.eye(3), np.eye(3))
        tp, tm = (c - Qp @ c, c - Qm @ c) if k >= 3 else (e, -e)
        fd.append((el.rigid_transform(q0, Qp, tp) - el.rigid_transform(q0, Qm, tm)) / (2 * eps))
    np.testing.assert_allclose(R, np.array(fd), atol=1e-8)
    chunked = Model(mesh, element, Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "full", chunk_cells=20)
    res = modal(chunked, ModalSettings(3))
    assert "kernel" not in chunked.__dict__ and res.rigid_modes == 6


@pytest.mark.parametrize("dense_limit", [10_000, 50])
def test_extra_stiffness_shifts_every_eigenvalue(section, dense_limit):
    """K + alpha M has the eigenvalues omega^2 + alpha and the same shapes (dense and sparse paths)."""
    model = Model(rectangle_triangles(4), "dkt-spacar", section, "CCCC")
    s = ModalSettings(n_modes=5, dense_limit=dense_limit)
    base = modal(model, s)
    alpha = 0.3 * base.omega[0] ** 2
    shifted = modal(model, s, extra_stiffness=alpha * model.mass())
    assert shifted.omega**2 == pytest.approx(base.omega**2 + alpha, rel=1e-9)


@pytest.mark.parametrize("element, make", [
    ("dkt-spacar", lambda: rectangle_triangles(8, 6, 1.0, 0.7, pattern="diamond")),
    ("dkt-batoz", lambda: rectangle_triangles(6, 6, pattern="star")),
    ("ancf-tp", lambda: rectangle_quads(6, 5, 1.0, 0.8)),
    ("ancf-fp", lambda: rectangle_quads(4, 4)),
])
def test_congruent_cells_give_the_cell_by_cell_matrices(section, element, make):
    """One evaluation per translation class of cells (the reference-state shortcut) against
    every cell on its own, also chunked: K and M equal to round-off, and the classes are few."""
    mesh = make()
    for chunk in (None, 7):
        fast = Model(mesh, element, section, "CSFC", "full", chunk_cells=chunk)
        slow = Model(mesh, element, section, "CSFC", "full", chunk_cells=chunk, congruent_cells=False)
        for A, B in zip(fast.reduced_matrices(), slow.reduced_matrices()):
            assert abs(A - B).max() <= 1e-13 * abs(B).max()
        assert len(fast._congruence[0]) <= 4


def test_congruent_cells_are_not_used_off_the_reference(section):
    """A perturbed mesh has no classes to share; a DKT whose frames were re-based is
    evaluated cell by cell (its state is not the reference any more)."""
    from flexplate.meshgen import perturbed, structured_triangles

    mesh = perturbed(structured_triangles(6, 6, pattern="/"), 0.2)
    assert Model(mesh, "dkt-spacar", section, "FFFF")._congruence is None
    tri = rectangle_triangles(4, pattern="/")
    m = Model(tri, "dkt-spacar", section, "FFFF", "full")
    ref = m.stiffness()
    el = m.kernel
    q = m.q0.copy()
    rng = np.random.default_rng(3)
    q[np.arange(tri.n_nodes) * 6 + 3] += 0.3 * rng.standard_normal(tri.n_nodes)  # turn the nodes about x
    q, frames = el.rebase(q)  # the turns go into the frames: now node by node different
    el.set_state(frames)
    turned = m.stiffness()  # at q = None: the reference coordinates, but in the new frames
    assert abs(turned - ref).max() > 1e-3 * abs(ref).max()
    slow = Model(tri, "dkt-spacar", section, "FFFF", "full", congruent_cells=False)
    slow.kernel.set_state(el.state())
    assert abs(turned - slow.stiffness()).max() <= 1e-13 * abs(ref).max()
