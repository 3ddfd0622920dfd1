"""Element-level tests of the ANCF plates (Sec. 3), each against an independent value."""

from fractions import Fraction

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from _fd import assert_energy_derivatives

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.elements.ancf.full import ANCFFullPlate, ANCFFullPlateNL
from flexplate.elements.ancf.shape import CORNERS, MONOMIALS, cubic_coefficients, cubic_reference, mapped_cubic
from flexplate.elements.ancf.thin import ANCFThinPlate
from flexplate.elements.base import element_class
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_quads
from flexplate.model import Model
from flexplate.rotations import expmap

ELEMENTS = (ANCFThinPlate, ANCFFullPlate, ANCFFullPlateNL)


class UnitNormalThinPlate(ANCFThinPlate):
    """ancf-tp with the option curvature = "unit-normal" (not registered)."""

    def __init__(self, mesh, section):
        super().__init__(mesh, section, curvature="unit-normal")


def _one(cls, nodes=((0.0, 0.0), (1.3, 0.0), (1.3, 0.7), (0.0, 0.7)), E=2.0, nu=0.3, rho=1.5, h=0.05):
    return cls(from_arrays(nodes, [[0, 1, 2, 3]]), Section(Material(E, nu, rho), h))


# --- layout and registration -------------------------------------------------------------------
def test_registered_with_paper_columns_and_dof_counts():
    from flexplate.paper.reproduce import ELEMENT_OF_COLUMN

    assert element_class("ancf-tp") is ANCFThinPlate and ELEMENT_OF_COLUMN["ANCFtp"] == "ancf-tp"
    assert element_class("ancf-fp") is ANCFFullPlate and ELEMENT_OF_COLUMN["ANCFfp"] == "ancf-fp"
    assert element_class("ancf-fp-nl") is ANCFFullPlateNL
    assert ANCFThinPlate.dof_names == ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "y_y", "z_y")
    assert ANCFFullPlate.dof_names[9:] == ("x_z", "y_z", "z_z")
    # Table 10: 16 x 16 (289 nodes) in-plane counts 1734 and 2023
    for cls, count in ((ANCFThinPlate, 1734), (ANCFFullPlate, 2023)):
        assert 289 * (len(cls.dof_names) - len(cls.subproblems["inplane"])) == count


# --- shape functions ---------------------------------------------------------------------------
def test_shape_functions_interpolate_nodal_values_and_slopes_exactly():
    """The rational coefficients satisfy the 12 interpolation conditions exactly."""
    C = cubic_coefficients()
    for i, (xi, eta) in enumerate(CORNERS):
        for kind, (dx, dy) in enumerate(((0, 0), (1, 0), (0, 1))):
            for k in range(12):
                v = sum(
                    C[m][k] * (p if dx else 1) * (q if dy else 1) * Fraction(xi) ** (p - dx) * Fraction(eta) ** (q - dy)
                    for m, (p, q) in enumerate(MONOMIALS)
                    if p >= dx and q >= dy
                )
                assert v == (1 if k == 3 * i + kind else 0)


def test_partition_of_unity_and_linear_completeness(rng):
    pts = rng.uniform(-1, 1, size=(50, 2))
    R = cubic_reference(pts)
    np.testing.assert_allclose(R[0][..., 0].sum(-1), 1.0, atol=1e-14)
    # xi = sum xi_i N_i + sum N_xi,i (slope 1): linear fields are reproduced
    ci = np.array(CORNERS, float)
    np.testing.assert_allclose(R[0][..., 0] @ ci[:, 0] + R[0][..., 1].sum(-1), pts[:, 0], atol=1e-14)
    np.testing.assert_allclose(R[0][..., 0] @ ci[:, 1] + R[0][..., 2].sum(-1), pts[:, 1], atol=1e-14)


def test_slopes_map_with_the_element_size(rng):
    """Nodal data of f = x^3 y + 2 x y^2 - y^3 (in the 12-term space) on a 1.3 x 0.7 cell
    with physical slopes f_x, f_y are interpolated exactly, derivatives included."""
    el = _one(ANCFThinPlate)
    f = lambda x, y: x**3 * y + 2 * x * y**2 - y**3  # noqa: E731
    fx = lambda x, y: 3 * x**2 * y + 2 * y**2  # noqa: E731
    fy = lambda x, y: x**3 + 4 * x * y - 3 * y**2  # noqa: E731
    X = el.mesh.nodes
    e = np.column_stack([f(*X.T), fx(*X.T), fy(*X.T)]).ravel()  # per node: f, f_x, f_y
    pts = rng.uniform(-1, 1, size=(20, 2))
    N, G, H = mapped_cubic(el.maps, pts)
    x, y = 0.65 + 0.65 * pts[:, 0], 0.35 + 0.35 * pts[:, 1]
    np.testing.assert_allclose(N[0] @ e, f(x, y), atol=1e-13)
    np.testing.assert_allclose(G[0, :, :, 0] @ e, fx(x, y), atol=1e-13)
    np.testing.assert_allclose(G[0, :, :, 1] @ e, fy(x, y), atol=1e-13)
    np.testing.assert_allclose(H[0, :, :, 0] @ e, 6 * x * y, atol=1e-12)
    np.testing.assert_allclose(H[0, :, :, 2] @ e, 2 * (3 * x**2 + 4 * y), atol=1e-12)


# --- rigid motions -----------------------------------------------------------------------------
@pytest.mark.parametrize("cls", ELEMENTS)
def test_rigid_motions_give_zero_strain_and_force(cls, rng):
    el = _one(cls)
    q0 = el.initial_coordinates()
    for _ in range(5):
        Q = expmap(rng.normal(size=(1, 3)) * 2.5)[0]
        q = el.rigid_transform(q0, Q, rng.normal(size=3) * 3)
        assert np.abs(el.strains(q)).max() < 1e-13
        f, K = el.force_and_tangent(q)
        assert np.abs(f).max() < 1e-12 * np.abs(K).max()
        assert np.abs(el.internal_force(q)).max() < 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("cls", ELEMENTS)
def test_placed_mesh_is_stress_free_and_strains_are_invariant(cls, rng):
    Q = expmap(np.array([[0.4, -2.1, 1.3]]))[0]
    mesh = rectangle_quads(2, 1, 1.0, 0.6)
    sec = Section(Material(1.0, 0.3, 1.0), 0.02)
    el, elp = cls(mesh, sec), cls(mesh.placed(Q, np.array([1.0, -2.0, 0.5])), sec)
    assert np.abs(elp.strains(elp.initial_coordinates())).max() < 1e-13
    q = el.initial_coordinates() + rng.normal(size=el.n_dofs) * 0.1
    qp = el.rigid_transform(q, Q, np.array([1.0, -2.0, 0.5]))
    np.testing.assert_allclose(elp.strains(qp), el.strains(q), atol=1e-12)
    np.testing.assert_allclose(elp.strain_energy(qp), el.strain_energy(q), rtol=1e-11)


# --- force and tangent = exact derivatives of the energy ----------------------------------------------
@pytest.mark.parametrize("cls", ELEMENTS + (UnitNormalThinPlate,))
def test_force_and_tangent_match_finite_differences_at_large_deformation(cls, rng):
    el = _one(cls, nodes=((0.0, 0.0), (1.3, 0.2), (1.5, 0.9), (0.2, 0.7)))  # a parallelogram
    n = el.cell_dofs.shape[1]
    Q = expmap(np.array([[1.1, -0.4, 2.0]]))[0]
    q = el.rigid_transform(el.initial_coordinates() + rng.normal(size=n) * 0.3, Q, np.ones(3))
    assert np.abs(el.strains(q)).max() > 0.2  # large strains, large rotation
    assert_energy_derivatives(el, q)
    np.testing.assert_allclose(el.internal_force(q), el.force_and_tangent(q)[0], rtol=0, atol=0)


def test_thin_plate_curvature_and_bending_energy_of_constant_curvature():
    """w = k x^2 / 2 (small k): kappa_xx = k, energy D k^2 / 2 * area (Eq. 40)."""
    mesh = rectangle_quads(3, 2, 1.5, 1.0)
    sec = Section(Material(3.0, 0.25, 1.0), 0.2)
    el = ANCFThinPlate(mesh, sec)
    q = el.initial_coordinates().reshape(-1, 3, 3)
    k = 1e-5
    X = mesh.nodes
    q[:, 0, 2] = k * X[:, 0] ** 2 / 2
    q[:, 1, 2] = k * X[:, 0]
    s = el.strains(q.ravel())
    np.testing.assert_allclose(s[..., 3], k, rtol=1e-9)
    assert el.strain_energy(q.ravel()).sum() == pytest.approx(0.5 * sec.D * k**2 * 1.5, rel=1e-4)


# --- mass ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("mass_rule", ("exact", 3, 2))
@pytest.mark.parametrize("cls", ELEMENTS)
def test_mass_total_and_spinning_kinetic_energy(cls, mass_rule, rng):
    """u^T M u = rho h A for a unit translation; a rigid spin omega about the centre has
    T = omega^T J omega / 2 with the plate's inertia tensor (thin plate: midplane only).
    Exact for the inexact in-plane rules too: a rigid velocity field is linear in the plate
    coordinates (the shape functions contain it exactly), so its kinetic energy density is
    quadratic, integrated exactly by 2 x 2 Gauss points and more."""
    a, b, h, rho = 1.2, 0.8, 0.1, 2.5
    Q = expmap(np.array([[0.3, 1.0, -0.7]]))[0]
    c = np.array([0.5, -1.0, 2.0])
    mesh = rectangle_quads(3, 2, a, b).placed(Q, c - Q @ np.array([a / 2, b / 2, 0.0]))
    model = Model(mesh, cls, Section(Material(1.0, 0.3, rho), h), "FFFF", "full",
                  element_options={"mass_rule": mass_rule})
    assert model.kernel.mass_rule == mass_rule
    M = model.mass()
    el = model.kernel
    m = rho * h * a * b
    u = el.rigid_transform(np.zeros(el.n_dofs), np.eye(3), Q[:, 2]) * 0 + el.rigid_transform(
        el.initial_coordinates(), np.eye(3), Q[:, 2]) - el.initial_coordinates()
    assert u @ (M @ u) == pytest.approx(m, rel=1e-13)
    w = rng.normal(size=3)
    x = el.initial_coordinates().reshape(mesh.n_nodes, -1, 3).copy()
    x[:, 0] -= c
    v = np.cross(w, x).ravel()  # d/dt of positions about c and of the gradients
    Jp = np.diag([b**2, a**2, a**2 + b**2]) * m / 12
    if cls is not ANCFThinPlate:
        Jp = Jp + np.diag([h**2, h**2, 0.0]) * m / 12
    J = Q @ Jp @ Q.T
    assert 0.5 * v @ (M @ v) == pytest.approx(0.5 * w @ J @ w, rel=1e-12)
    assert el.constant_mass
    np.testing.assert_array_equal(el.mass(el.initial_coordinates() + 1.0), el.mass(None))


def _rational_mass_unit_cell(slots):
    """rho = h = 1 scalar mass int N_a N_b dA on the cell [-1, 1]^2 (J = I: physical = reference
    functions), in exact rational arithmetic from the monomial coefficients; slot 3 (fp): the
    director block int L_i L_j dA / 12 (int z^2 dz = h^3 / 12)."""
    C = cubic_coefficients()

    def mono(p):
        return Fraction(2, p + 1) if p % 2 == 0 else Fraction(0)

    def cubic(k, l):
        return sum(C[i][k] * C[j][l] * mono(MONOMIALS[i][0] + MONOMIALS[j][0]) * mono(MONOMIALS[i][1] + MONOMIALS[j][1])
                   for i in range(12) for j in range(12))

    def bilinear(i, j):
        (xi, yi), (xj, yj) = CORNERS[i], CORNERS[j]
        fx = Fraction(2) + Fraction(2, 3) * xi * xj  # int (1 + x xi)(1 + x xj) dx
        fy = Fraction(2) + Fraction(2, 3) * yi * yj
        return fx * fy / 16

    A = 4 * slots
    M = np.zeros((A, A))
    for a in range(A):
        for b in range(A):
            (na, sa), (nb, sb) = divmod(a, slots), divmod(b, slots)
            if sa < 3 and sb < 3:
                M[a, b] = float(cubic(3 * na + sa, 3 * nb + sb))
            elif sa == 3 and sb == 3:
                M[a, b] = float(bilinear(na, nb) / 12)
    return M


@pytest.mark.parametrize("cls", (ANCFThinPlate, ANCFFullPlate))
def test_mass_rule_exact_equals_the_rational_integral_and_3x3_differs(cls):
    """The default mass is the exact integral (rational arithmetic); mass_rule=4 is the same
    rule; the 3 x 3 in-plane rule of the paper's ANCFfp eigenvalue tables differs in the
    bicubic products (degree 6 per direction > 5) but keeps every entry's order and the
    director block (bilinear products: degree 2, exact)."""
    mesh = from_arrays(((-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)), [[0, 1, 2, 3]])
    sec = Section(Material(1.0, 0.3, 1.0), 1.0)
    exact = cls(mesh, sec).mass(None)[0][0::3, 0::3]
    np.testing.assert_allclose(exact, _rational_mass_unit_cell(cls.slots), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(cls(mesh, sec, mass_rule=4).mass(None), cls(mesh, sec).mass(None))
    m3 = cls(mesh, sec, mass_rule=3).mass(None)[0][0::3, 0::3]
    pos = np.arange(4 * cls.slots) % cls.slots < 3
    diff = np.abs(m3 - exact)[np.ix_(pos, pos)]
    assert diff.max() > 1e-3 * np.abs(exact).max()
    if cls.slots == 4:
        np.testing.assert_allclose(m3[np.ix_(~pos, ~pos)], exact[np.ix_(~pos, ~pos)], rtol=1e-13)
    # the total mass rho h A = 4 (sum over the position functions' value kinds: partition of unity)
    val = np.arange(4 * cls.slots) % cls.slots == 0
    assert m3[np.ix_(val, val)].sum() == pytest.approx(4.0, rel=1e-14)
    assert exact[np.ix_(val, val)].sum() == pytest.approx(4.0, rel=1e-14)


def test_mass_rule_3_on_one_element_is_singular_and_modal_drops_infinite_eigenvalues():
    """One 1x1 ancf-fp element with the 3 x 3 mass: rank 36 of 48. The modal analysis reports
    only finite eigenvalues (12 infinite ones dropped), 6 rigid modes, and the finite spectrum
    of an independent QZ solve of the pencil (K, M)."""
    import scipy.linalg as sla

    sec = Section(Material(1.0, 0.3, 1.0), 0.01)
    model = Model(rectangle_quads(1, 1), "ancf-fp", sec, "FFFF", "full", element_options={"mass_rule": 3})
    K, M = (A.toarray() for A in model.reduced_matrices())
    assert np.linalg.matrix_rank(M) == 36
    res = modal(model, ModalSettings(n_modes=48))
    assert res.infinite_modes == 12 and res.rigid_modes == 6 and len(res.omega) == 30
    assert np.all(np.isfinite(res.omega)) and np.all(np.isfinite(res.shapes))
    alpha, beta = sla.eig(K, M, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-13 * np.abs(alpha).max()
    assert finite.sum() == 36
    qz = np.sort(np.sqrt(np.abs((alpha[finite] / beta[finite]).real)))[6:]
    np.testing.assert_allclose(res.omega, qz, rtol=1e-7)
    # M-orthonormal shapes (the stiff thickness modes next to the dropped ones less accurately)
    phi = res.shapes[model.free]
    G = phi.T @ M @ phi
    np.testing.assert_allclose(G[:10, :10], np.eye(10), atol=1e-10)
    np.testing.assert_allclose(G, np.eye(30), atol=1e-7)
    # the exact mass is regular: nothing dropped
    exact = modal(Model(rectangle_quads(1, 1), "ancf-fp", sec, "FFFF", "full"), ModalSettings(n_modes=42))
    assert exact.infinite_modes == 0 and len(exact.omega) == 42


@pytest.mark.parametrize("name", ("ancf-tp", "ancf-fp", "ancf-fp-nl"))
@pytest.mark.parametrize("bad", (1, 0, -3, 3.0, "3", "Exact", True, None, (3, 3)))
def test_mass_rule_is_validated(name, bad):
    sec = Section(Material(1.0, 0.3, 1.0), 0.01)
    with pytest.raises(InputError, match=r"mass_rule = .* is not allowed; allowed: 'exact'.*integer n >= 2"):
        Model(rectangle_quads(1, 1), name, sec, element_options={"mass_rule": bad})
    with pytest.raises(InputError, match=r"mass_rule"):
        element_class(name)(rectangle_quads(1, 1), sec, mass_rule=bad)


def test_mass_rule_is_an_option_of_the_ancf_elements_only():
    for name in ("ancf-tp", "ancf-fp", "ancf-fp-nl"):
        assert element_class(name).options["mass_rule"] == "exact"
        assert element_class(name).options_for("transverse", {"mass_rule": np.int64(3)})["mass_rule"] == 3
    assert element_class("ancf-tp").options == {"mass_rule": "exact", "curvature": "eq39"}
    with pytest.raises(InputError, match="curvature = 'gauss' is not allowed; allowed: 'eq39', 'unit-normal'"):
        element_class("ancf-tp").options_for("full", {"curvature": "gauss"})
    with pytest.raises(InputError, match="has no option 'curvature'"):
        element_class("ancf-fp").options_for("full", {"curvature": "eq39"})
    with pytest.raises(InputError, match="has no option 'mass_rule'"):
        element_class("dkt-batoz").options_for("transverse", {"mass_rule": 3})


# --- edge loads -----------------------------------------------------------------------------------
@pytest.mark.parametrize("cls", (ANCFThinPlate, ANCFFullPlate))
def test_edge_load_resultants(cls):
    """Resultant force = f * length; virtual work of a rigid rotation = m . theta * length."""
    mesh = rectangle_quads(3, 2, 1.5, 1.0)
    el = cls(mesh, Section(Material(1.0, 0.3, 1.0), 0.01))
    edge = mesh.node_set("x1")
    f = el.edge_load(edge, force=(0.2, -0.3, 1.0))
    t = el.rigid_transform(el.initial_coordinates(), np.eye(3), np.array([1.0, 2.0, 3.0])) - el.initial_coordinates()
    assert f @ t == pytest.approx(1.0 * (0.2 - 0.6 + 3.0))
    R = el.rigid_motions()  # translations, then rotations about the plate axes
    fm = el.edge_load(edge, moment=(0.4, -1.0, 0.3))
    np.testing.assert_allclose(R[3:] @ fm, np.array([0.4, -1.0, 0.3]) * 1.0, rtol=1e-6)


# --- nonlinear statics: Newton converges quadratically ------------------------------------------------
def test_newton_large_tip_load_converges_quadratically():
    """Cantilever strip, tip load 1.5 D: four load steps; the energy-norm increment
    d_k = sqrt|du_k . r_k| obeys d_(k+1) = C d_k^2 with one constant C at the end."""
    mesh = rectangle_quads(4, 2, 1.0, 0.5)
    model = Model(mesh, "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.02), "CFFF", "full")
    el = model.kernel
    load = el.edge_load(mesh.node_set("x1"), force=(0.0, 0.0, 1.5 * model.section.D))
    q = model.q0.copy()
    for step in (0.25, 0.5, 0.75, 1.0):
        d = []
        for _ in range(12):
            r = model.reduce(model.internal_force(q) - step * load)
            du = spla.spsolve(model.reduce(model.stiffness(q)), r)
            d.append(np.sqrt(abs(du @ r)))
            if d[-1] < 1e-14:
                break
            q = q - model.expand(du)
        assert d[-1] < 1e-14, d
        c1, c2 = d[-2] / d[-3] ** 2, d[-1] / d[-2] ** 2
        assert 0.05 < c2 / c1 < 20, d  # the same constant: quadratic, not linear, convergence
        assert d[-1] < 1e-3 * d[-2]
    tip = el.node_translations(q)[mesh.node_set("x1"), 2].mean()
    assert tip > 0.3  # a large deflection of the unit-length strip


# --- modal: a rotated plate has the same frequencies ----------------------------------------------------
@pytest.mark.parametrize("name", ("ancf-tp", "ancf-fp", "ancf-fp-nl"))
def test_rotated_plate_has_the_same_eigenfrequencies(name):
    mesh = rectangle_quads(3, 3)
    sec = Section(Material(1.0, 0.3, 1.0), 0.05)
    Q = expmap(np.array([[0.9, -0.5, 2.2]]))[0]
    s = ModalSettings(n_modes=12)
    a = modal(Model(mesh, name, sec, "FFFF", "full"), s)
    b = modal(Model(mesh.placed(Q, np.array([3.0, -1.0, 2.0])), name, sec, "FFFF", "full"), s)
    assert a.rigid_modes == b.rigid_modes == 6
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-8)
    assert a.kind == b.kind


# --- the locking-free variant -----------------------------------------------------------------------
def test_nl_variant_has_no_poisson_thickness_locking():
    """Pure bending (edge moment) with nu = 0.3: ancf-fp is too stiff by ~(1-nu)^2/(1-2nu),
    ancf-fp-nl is not."""
    from flexplate.paper.cases import cantilever

    fp, nl = cantilever("ancf-fp", 2, "moment"), cantilever("ancf-fp-nl", 2, "moment")
    assert fp.w == pytest.approx((1 - 2 * 0.3) / (1 - 0.3) ** 2, rel=2e-3)
    assert nl.w == pytest.approx(1.0, abs=2e-4)


@pytest.mark.parametrize("name", ["ancf-tp", "ancf-fp"])
def test_rigid_rates_closed_form_equals_differences_of_the_rigid_transform(name, rng):
    from flexplate.elements.base import RigidMotionsFromTransform, element_class

    el = element_class(name)(rectangle_quads(2), Section(Material(1.0, 0.3, 1.0), 0.01))
    q = el.initial_coordinates() + rng.normal(size=el.n_dofs)
    args = (q, (0.3, -1.1, 0.7), (0.1, 0.2, -0.3), (0.5, 0.1, 0.2))
    np.testing.assert_allclose(el.rigid_rates(*args), RigidMotionsFromTransform.rigid_rates(el, *args), atol=1e-7)


def test_curvature_variants_agree_about_the_flat_plate_and_differ_under_stretch():
    """Eq. (39) divides by |n|^3, the unit-normal variant by |n|: the same tangent at the
    flat reference (the paper's tables), curvatures in the ratio |n|^-2 under stretch."""
    mesh, sec = rectangle_quads(2), Section(Material(1.0, 0.3, 1.0), 0.01)
    a, b = ANCFThinPlate(mesh, sec), UnitNormalThinPlate(mesh, sec)
    q0 = a.initial_coordinates()
    np.testing.assert_allclose(b.tangent(q0), a.tangent(q0), atol=1e-14 * np.abs(a.tangent(q0)).max())
    # uniform stretch 1.2 x 1.1 and a bend w = x^2 / 2: |n| = 1.32 (to first order in the bend)
    Q = q0.reshape(mesh.n_nodes, 3, 3).copy()
    X = mesh.nodes[:, 0]
    Q[:, 0, 0] *= 1.2
    Q[:, 0, 1] *= 1.1
    Q[:, 1, 0] = 1.2
    Q[:, 2, 1] = 1.1
    Q[:, 0, 2] = 1e-4 * X**2 / 2
    Q[:, 1, 2] = 1e-4 * X
    ka, kb = a.strains(Q.ravel())[..., 3], b.strains(Q.ravel())[..., 3]
    np.testing.assert_allclose(ka / kb, 1.32**-2, rtol=1e-6)


def test_unit_normal_curvature_halves_the_rollup_error():
    """The roll-up by M = 2 pi EI / L: Eq. (39)'s mesh-independent 0.5 % tip error
    (docs/dynamics.md) drops to 0.23 % with the unit normal at 16 cells."""
    from flexplate.examples import statics

    e39 = statics.rollup("ancf-tp", 16)["checks"][0]["measured"]
    eun = statics.rollup("ancf-tp", 16, curvature="unit-normal")["checks"][0]["measured"]
    assert 4.5e-3 < e39 < 5.5e-3
    assert eun < 0.5 * e39


@pytest.mark.slow
def test_unit_normal_rollup_converges_to_the_extensible_closed_form():
    """The roll-up's remaining tip error is no discretization error: with cells no longer
    than wide (32 x 4) ancf-tp (unit-normal curvature) converges to the exact solution of its
    own continuum model, the uniformly compressed arc (reference.closed_form.extensible_rollup:
    tip 6.60e-4 L from the root, stretch 1 - 3.29e-4); the 1-cell-wide strips of the example
    (aspect 0.6 at 16 cells) keep a mesh-dependent 0.24 % (docs/dynamics.md)."""
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.examples import statics as S
    from flexplate.reference.closed_form import extensible_rollup

    sec = Section(Material(S.E_MOD, 0.0, 1.0), S.H)
    EI, EA = sec.D * S.B, S.E_MOD * S.H * S.B
    M = 2 * np.pi * EI / S.L
    lam, theta, tip = extensible_rollup(M, EI, EA, S.L)
    assert 2 * np.pi < theta < 2 * np.pi * 1.001 and abs(lam - 1 + 3.29e-4) < 1e-6
    model = Model(rectangle_quads(32, 4, S.L, S.B), "ancf-tp", sec, "CFFF", "full",
                  element_options={"curvature": "unit-normal"})
    q = solve_static(model, S._end_moment_loads(model, M), NewtonSettings(n_steps=16, line_search=False)).q
    ours = S._tip(model, q)[[0, 2]]
    assert np.linalg.norm(ours - tip) < 0.03 * np.linalg.norm(tip)
    stretch = np.median(np.linalg.norm(q.reshape(model.mesh.n_nodes, -1)[:, 3:6], axis=1))
    assert abs(stretch - lam) < 0.05 * (1 - lam)
