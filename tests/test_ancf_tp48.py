"""The conforming ANCF thin plate ancf-tp48 (bicubic Hermite with the twist slot), each check
against an independent value: exact rational interpolation conditions, polynomial fields
reproduced, patch tests, finite differences of the energy, rigid motions, placement in space,
C1 continuity across a shared side, Rayleigh-Ritz frequencies (with the measured order),
Navier's series and Timoshenko's clamped-plate coefficient, a Ritz solution of a clamped
parallelogram written here."""

from fractions import Fraction

import numpy as np
import pytest
from _fd import assert_energy_derivatives

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.static import linear_static
from flexplate.elements.ancf.shape import BICUBIC_KINDS, BICUBIC_MONOMIALS, CORNERS, bicubic_coefficients
from flexplate.elements.ancf.thin import ANCFThinPlate
from flexplate.elements.ancf.thin48 import ANCFThinPlate48
from flexplate.elements.base import DiscreteGradient, KirchhoffStrains, RigidKinematics, Slopes, element_class
from flexplate.errors import ElementMeshError, InputError
from flexplate.loads import Gravity, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import Mesh, from_arrays, rectangle_quads
from flexplate.model import Model
from flexplate.reference import navier
from flexplate.reference.ritz import ritz_transverse
from flexplate.rotations import expmap

SEC = Section(Material(1.0, 0.3, 1.0), 0.01)
PARALLELOGRAM = ((0.0, 0.0), (1.3, 0.0), (1.6, 0.9), (0.3, 0.9))


def _one(nodes=PARALLELOGRAM, cls=ANCFThinPlate48, **kw):
    return cls(from_arrays(nodes, [[0, 1, 2, 3]]), Section(Material(2.0, 0.3, 1.5), 0.05), **kw)


def _skewed(nx, ny=None, shear=0.3, a=1.0, b=1.0):
    base = rectangle_quads(nx, ny or nx, a, b)
    X = base.nodes.copy()
    X[:, 0] += shear * X[:, 1]
    return Mesh(X, base.cells, dict(base.node_sets), structured=base.structured, pattern="quad")


# --- layout and shape functions ----------------------------------------------------------------
def test_registered_with_twelve_coordinates_per_node_and_the_capabilities():
    cls = element_class("ancf-tp48")
    assert cls is ANCFThinPlate48 and element_class("ancftp48") is cls
    assert cls.dof_names[9:] == ("x_xy", "y_xy", "z_xy") and len(cls.dof_names) * 4 == 48
    for cap in (Slopes, RigidKinematics, KirchhoffStrains, DiscreteGradient):
        assert isinstance(cls, cap)
    assert cls.options == {"mass_rule": "exact", "curvature": "eq39"}


def test_shape_functions_satisfy_the_sixteen_nodal_conditions_exactly():
    C = bicubic_coefficients()
    for i, (xi, eta) in enumerate(CORNERS):
        for kind, (dx, dy) in enumerate(BICUBIC_KINDS):
            for k in range(16):
                v = sum(C[m][k] * (p if dx else 1) * (q if dy else 1) * Fraction(xi) ** (p - dx)
                        * Fraction(eta) ** (q - dy) for m, (p, q) in enumerate(BICUBIC_MONOMIALS) if p >= dx and q >= dy)
                assert v == (1 if k == 4 * i + kind else 0)
    # the tensor product of the 1-D cubic Hermite functions: N_(i, twist) = h1(xi) h1(eta) at corner 1
    assert C[BICUBIC_MONOMIALS.index((3, 3))][3] == Fraction(1, 16)


def test_bicubic_fields_in_skew_coordinates_are_reproduced_with_their_derivatives(rng):
    """f(u, v) = u^3 v^3 - 2 u^2 v + v^3 u with (u, v) the coordinates along the parallelogram's
    sides: in the bicubic space; the nodal data f, f_x, f_y, f_uv give f and its derivatives."""
    el = _one()
    d = el.side_directions
    np.testing.assert_allclose(d, [[1.0, 0.0], np.array([0.3, 0.9]) / np.hypot(0.3, 0.9)], atol=1e-15)
    B = np.linalg.inv(d.T)  # (u, v) = B X: X = u d1 + v d2

    def derivs(X):
        u, v = X @ B.T
        f = u**3 * v**3 - 2 * u**2 * v + v**3 * u
        fu, fv = 3 * u**2 * v**3 - 4 * u * v + v**3, 3 * u**3 * v**2 - 2 * u**2 + 3 * v**2 * u
        fuu, fvv, fuv = 6 * u * v**3 - 4 * v, 6 * u**3 * v + 6 * v * u, 9 * u**2 * v**2 - 4 * u + 3 * v**2
        grad = B.T @ np.array([fu, fv])  # d/dX = B^T d/d(u, v)
        hess = B.T @ np.array([[fuu, fuv], [fuv, fvv]]) @ B
        return f, grad, hess, fuv

    X = el.mesh.nodes
    e = np.array([[derivs(x)[0], *derivs(x)[1], derivs(x)[3]] for x in X]).ravel()
    pts = rng.uniform(-1, 1, size=(15, 2))
    N, G, H = el.shape(pts)
    P = el.maps.centre[0] + pts @ el.maps.J[0].T
    for k, x in enumerate(P):
        f, g, h, _ = derivs(x)
        assert N[0, k] @ e == pytest.approx(f, abs=1e-12)
        np.testing.assert_allclose(G[0, k].T @ e, g, atol=1e-12)
        np.testing.assert_allclose(H[0, k].T @ e, [h[0, 0], h[1, 1], 2 * h[0, 1]], atol=1e-11)


def test_a_mesh_whose_cells_do_not_share_side_directions_is_refused_in_one_line():
    """A chevron of two parallelograms: the twist slots of the two cells would be different
    derivatives (no C1 conformity)."""
    nodes = ((0, 0), (1, 0), (1.3, 1), (0.3, 1), (2, 0.2), (2.3, 1.2))
    mesh = from_arrays(nodes, [[0, 1, 2, 3], [1, 4, 5, 2]])
    with pytest.raises(ElementMeshError, match=r"^element 'ancf-tp48' needs every cell's sides along .* cell 1 "
                                               r"\(nodes \[1, 4, 5, 2\]\) is not; use ancf-tp on this mesh$"):
        _ = Model(mesh, "ancf-tp48", SEC).kernel
    assert issubclass(ElementMeshError, InputError)
    assert Model(mesh, "ancf-tp", SEC).kernel.n_dofs == 54  # the incomplete cubic has no twist slot: it runs


def test_chunks_give_the_twist_the_same_meaning():
    """The side directions are canonical: a chunked model equals the whole one."""
    mesh = _skewed(6, 4, shear=-0.4)
    a = Model(mesh, "ancf-tp48", SEC, "CFFF").reduced_matrices()
    b = Model(mesh, "ancf-tp48", SEC, "CFFF", chunk_cells=5, congruent_cells=False).reduced_matrices()
    for A, B in zip(a, b):
        assert abs(A - B).max() < 1e-12 * abs(A).max()


# --- patch tests ---------------------------------------------------------------------------------
def _field(el, kind):
    """Exact nodal coordinates of a constant membrane strain or a constant curvature."""
    q = el.initial_coordinates().reshape(-1, 4, 3).copy()
    X = el.mesh.nodes
    d1, d2 = el.side_directions
    if kind == "membrane":
        F = np.array([[1e-3, 4e-4], [-2e-4, 6e-4]])
        q[:, 0, :2] += X @ F.T
        q[:, 1, :2] += F[:, 0]
        q[:, 2, :2] += F[:, 1]
    else:
        Hw = np.array([[1e-3, 4e-4], [4e-4, -6e-4]])
        q[:, 0, 2] += 0.5 * np.einsum("ni,ij,nj->n", X, Hw, X)
        q[:, 1:3, 2] += X @ Hw
        q[:, 3, 2] = d1 @ Hw @ d2
    return q.ravel()


@pytest.mark.parametrize("skew", [0.0, 0.3])
@pytest.mark.parametrize("kind", ["membrane", "bending"])
def test_patch(kind, skew):
    from flexplate.assembly import Assembler

    el = ANCFThinPlate48(_skewed(3, shear=skew), SEC)
    q0 = el.initial_coordinates()
    K = Assembler(el.cell_dofs, el.n_dofs).matrix(el.tangent(q0)).toarray()
    dq = _field(el, kind) - q0
    mesh = el.mesh
    boundary = np.unique(np.concatenate([mesh.node_set(e) for e in ("x0", "x1", "y0", "y1")]))
    interior = np.setdiff1d(np.arange(mesh.n_nodes), boundary)
    rows = (interior[:, None] * 12 + np.arange(12)).ravel()
    assert np.abs((K @ dq)[rows]).max() < 1e-10 * np.abs(K).max() * np.abs(dq).max()
    fixed = np.setdiff1d(np.arange(el.n_dofs), rows)
    u = np.linalg.solve(K[np.ix_(rows, rows)], -K[np.ix_(rows, fixed)] @ dq[fixed])
    np.testing.assert_allclose(u, dq[rows], atol=1e-9 * np.abs(dq).max())
    if kind == "membrane":  # the nonlinear strains of the homogeneous deformation: its Green strains
        F = np.eye(2) + np.array([[1e-3, 4e-4], [-2e-4, 6e-4]])
        C = F.T @ F
        exact = [(C[0, 0] - 1) / 2, (C[1, 1] - 1) / 2, C[0, 1], 0, 0, 0]
        np.testing.assert_allclose(el.strains(_field(el, kind)), np.broadcast_to(exact, (9, 16, 6)), atol=1e-15)


# --- energy, force, tangent -----------------------------------------------------------------------
@pytest.mark.parametrize("curvature", ["eq39", "unit-normal"])
def test_force_and_tangent_are_the_derivatives_of_the_energy_at_large_deformation(curvature, rng):
    el = _one(curvature=curvature)
    n = 48
    Q = expmap(np.array([[1.1, -0.4, 2.0]]))[0]
    q = el.rigid_transform(el.initial_coordinates() + rng.normal(size=n) * 0.3, Q, np.ones(3))
    assert np.abs(el.strains(q)).max() > 0.2
    assert_energy_derivatives(el, q)


def test_compiled_kernel_equals_the_numpy_reference(rng, monkeypatch):
    pytest.importorskip("numba")
    el = ANCFThinPlate48(_skewed(3, 2), SEC)
    q = el.initial_coordinates() + 0.05 * rng.normal(size=el.n_dofs)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
    ref = el._kernel(q)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    out = el._kernel(q)
    for a, b in zip(out, ref):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_rigid_motions_give_zero_strain_and_force(rng):
    el = _one()
    q0 = el.initial_coordinates()
    for _ in range(4):
        q = el.rigid_transform(q0, expmap(rng.normal(size=(1, 3)) * 2.5)[0], rng.normal(size=3) * 3)
        assert np.abs(el.strains(q)).max() < 1e-13
        f, K = el.force_and_tangent(q)
        assert np.abs(f).max() < 1e-12 * np.abs(K).max()


def test_discrete_gradient_gives_the_energy_change_and_is_the_force_at_one_state(rng):
    el = _one()
    q0 = el.initial_coordinates() + 0.1 * rng.normal(size=48)
    q1 = q0 + 0.05 * rng.normal(size=48)
    f, _ = el.discrete_gradient(q0, q1)
    assert f[0] @ (q1 - q0) == pytest.approx(el.strain_energy(q1)[0] - el.strain_energy(q0)[0], rel=1e-10)
    np.testing.assert_allclose(el.discrete_gradient(q0, q0)[0], el.internal_force(q0), rtol=1e-12,
                               atol=1e-13 * np.abs(el.internal_force(q0)).max())


def test_mass_total_and_spin_inertia():
    a, b, rho, h = 1.2, 0.8, 2.5, 0.1
    model = Model(rectangle_quads(3, 2, a, b), "ancf-tp48", Section(Material(1.0, 0.3, rho), h), "FFFF", "full")
    M, el = model.mass(), model.kernel
    u = np.zeros((el.mesh.n_nodes, 4, 3))
    u[:, 0, 2] = 1.0
    assert u.ravel() @ M @ u.ravel() == pytest.approx(rho * h * a * b, rel=1e-13)
    w = np.array([0.3, -0.7, 1.1])
    x = el.initial_coordinates().reshape(-1, 4, 3).copy()
    x[:, 0] -= (a / 2, b / 2, 0)
    v = np.cross(w, x).ravel()
    J = np.diag([b**2, a**2, a**2 + b**2]) * rho * h * a * b / 12
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * w @ J @ w, rel=1e-12)


def test_edge_load_resultants():
    mesh = rectangle_quads(3, 2, 1.5, 1.0)
    el = ANCFThinPlate48(mesh, SEC)
    edge = mesh.node_set("x1")
    f = el.edge_load(edge, force=(0.2, -0.3, 1.0))
    t = el.rigid_transform(el.initial_coordinates(), np.eye(3), np.array([1.0, 2.0, 3.0])) - el.initial_coordinates()
    assert f @ t == pytest.approx(0.2 - 0.6 + 3.0)
    R = el.rigid_motions()
    np.testing.assert_allclose(R[3:] @ el.edge_load(edge, moment=(0.4, -1.0, 0.3)), [0.4, -1.0, 0.3], rtol=1e-6)


# --- C1 conformity ----------------------------------------------------------------------------------
@pytest.mark.parametrize("skew", [0.0, 0.4])
def test_position_and_gradient_are_continuous_across_a_shared_side(skew, rng):
    """Two cells sharing the side x = 1 (skewed: along d2): at points along it, r, r_x and r_y
    of a random state agree from both sides (C1); ancf-tp's cross slope does not."""
    t = np.linspace(-1, 1, 7)
    for cls, conforming in ((ANCFThinPlate48, True), (ANCFThinPlate, False)):
        el = cls(_skewed(2, 1, shear=skew), SEC)
        e = el._vectors(el.initial_coordinates() + 0.2 * rng.normal(size=el.n_dofs))
        left, right = np.column_stack([np.ones(7), t]), np.column_stack([-np.ones(7), t])
        (NL, GL, _), (NR, GR, _) = el.shape(left, slice(0, 1), False), el.shape(right, slice(1, 2), False)
        fs = el.field_slots
        eL, eR = e[0].reshape(4, -1, 3)[:, :fs].reshape(-1, 3), e[1].reshape(4, -1, 3)[:, :fs].reshape(-1, 3)
        np.testing.assert_allclose(NL[0] @ eL, NR[0] @ eR, atol=1e-14)
        jump = np.abs(np.einsum("pak,ai->pki", GL[0], eL) - np.einsum("pak,ai->pki", GR[0], eR)).max()
        assert (jump < 1e-13) if conforming else (jump > 1e-3), (cls.name, jump)


# --- placement in space ---------------------------------------------------------------------------
def test_a_plate_placed_anywhere_has_the_same_frequencies(rng):
    Q = expmap(rng.normal(size=(1, 3)) * 2.0)[0]
    mesh = _skewed(3, 2, shear=0.2)
    s = ModalSettings(n_modes=10)
    a = modal(Model(mesh, "ancf-tp48", SEC, "CFSF", "full"), s)
    b = modal(Model(mesh.placed(Q, rng.normal(size=3) * 5), "ancf-tp48", SEC, "CFSF", "full"), s)
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-9)
    free = modal(Model(mesh.placed(Q, np.ones(3)), "ancf-tp48", SEC, "FFFF", "full"), s)
    assert free.rigid_modes == 6


# --- convergence against Rayleigh-Ritz --------------------------------------------------------------
def _errors(bc, a, b, meshes, n_modes=8):
    ref = ritz_transverse(bc, aspect=b / a, n_modes=n_modes, degree=21).omega(1.0, 0.3, 1.0, 0.01, a)
    out = []
    for n in meshes:
        r = modal(Model(rectangle_quads(round(n * a), round(n * b), a, b), "ancf-tp48", SEC, bc),
                  ModalSettings(n_modes=n_modes))
        out.append(np.abs((r.omega / ref) ** 2 - 1))  # eigenvalue errors
    return np.array(out)


# measured (n = 8 -> 16, modes 1-8): the least order 3.8 (SSSS 3.97, CCCC 3.80, FFFF 3.76, 2:1
# SCSF 3.88, 2:1 CCCC 3.87); errors at n = 16 below 5e-4
@pytest.mark.parametrize("bc,a,b", [("SSSS", 1, 1), ("CCCC", 1, 1), ("FFFF", 1, 1), ("SCSF", 2, 1), ("CCCC", 2, 1)])
def test_frequencies_converge_at_fourth_order(bc, a, b):
    e = _errors(bc, a, b, (8, 16))
    order = np.log2(e[0] / e[1])
    assert order.min() > 3.6, order
    assert e[1].max() < 5e-4, e[1]


@pytest.mark.slow
def test_cantilever_converges_at_the_rate_of_its_corner_singularities():
    """CFFF: the moments are singular at the two clamped-free corners, so the eigenvalue error
    falls at about h^2-h^3 only (a property of the solution, not of the element: the Ritz
    reference itself converges algebraically in its degree, 17 -> 21 -> 25 changes mode 1 by
    2.4e-6 and 0.7e-6, while SSSS's is exact at degree 5). Measured n = 8 -> 16, modes 1-8: orders
    1.8-3.8 against Ritz, the same between meshes; the largest error at n = 16 (2.4e-4) 14x below ancf-tp's (3.4e-3)."""
    e = _errors("CFFF", 1, 1, (8, 16))
    order = np.log2(e[0] / e[1])
    assert 1.7 < order.min() < 2.5 and np.median(order) < 3.0, order
    ref = ritz_transverse("CFFF", n_modes=8, degree=21).omega(1.0, 0.3, 1.0, 0.01, 1.0)
    tp = modal(Model(rectangle_quads(16), "ancf-tp", SEC, "CFFF"), ModalSettings(n_modes=8)).omega
    assert e[1].max() < 0.1 * np.abs((tp / ref) ** 2 - 1).max()


# --- static deflections ---------------------------------------------------------------------------
def _centre_deflection(bc, n, p=1.0):
    model = Model(rectangle_quads(n), "ancf-tp48", SEC, bc)
    f, _ = evaluate_loads(model, [Gravity((0.0, 0.0, -p / SEC.thickness))], model.q0)  # rho = 1
    u = linear_static(model, f)
    centre = np.argmin(np.linalg.norm(model.mesh.nodes - 0.5, axis=1))
    return -u.reshape(-1, 12)[centre, 2] * SEC.D / p


def test_uniformly_loaded_squares_against_navier_and_the_clamped_ritz_solution():
    """SSSS: Navier's series; CCCC: the Ritz solution of reference.closed_form (0.00126531908755,
    converged in its degree; Timoshenko & Woinowsky-Krieger's Table 35: 0.00126). Measured errors
    at n = 4, 8, 16: SSSS 7.3e-4, 4.3e-5, 2.6e-6; CCCC 1.1e-3, 8.8e-5, 6.8e-6 (order 4.1, 3.7)."""
    from flexplate.reference.closed_form import clamped_square_centre

    clamped = clamped_square_centre()
    assert clamped == pytest.approx(clamped_square_centre(degree=21), rel=1e-12)
    assert clamped == pytest.approx(0.00126, abs=1e-5)  # the table's three digits
    for bc, ref in (("SSSS", navier.centre_deflection(1.0, 1.0, 1.0)), ("CCCC", clamped)):
        e = np.array([abs(_centre_deflection(bc, n) / ref - 1) for n in (4, 8, 16)])
        assert e[-1] < 1e-5 and np.log2(e[1] / e[2]) > 3.5, (bc, e)


# --- a clamped parallelogram against a Ritz solution written here -------------------------------------
def _ritz_clamped_parallelogram(shear, degree=11, n_modes=4):
    """omega^2 rho h / D of the clamped plate x = u + shear v, y = v, (u, v) in [0, 1]^2:
    w = sum c_ij g_i(u) g_j(v), g_i = u^2 (1 - u)^2 P_i(2u - 1) (Legendre), and the chain rule
    w_x = w_u, w_y = w_v - s w_u (Jacobian determinant 1), Gauss quadrature of 24 points."""
    from numpy.polynomial import Legendre, Polynomial
    from scipy.linalg import eigh

    xg, wg = np.polynomial.legendre.leggauss(24)
    u, w = (xg + 1) / 2, wg / 2
    bub = Polynomial([0, 0, 1, -2, 1])
    g = [bub * Legendre.basis(i, domain=[0, 1]).convert(kind=Polynomial, domain=[-1, 1], window=[-1, 1])
         for i in range(degree + 1)]
    V = np.array([[p.deriv(k)(u) if k else p(u) for p in g] for k in range(3)]).transpose(0, 2, 1)  # (3, nq, nb)
    s = shear

    def field(ku, kv):
        return np.einsum("pi,qj->pqij", V[ku], V[kv]).reshape(len(u), len(u), -1)

    wuu, wvv, wuv, w0 = field(2, 0), field(0, 2), field(1, 1), field(0, 0)
    wxx, wxy, wyy = wuu, wuv - s * wuu, wvv - 2 * s * wuv + s * s * wuu
    nu = 0.3
    W = np.outer(w, w)[..., None, None]

    def dot(A, B):
        return (W * A[..., :, None] * B[..., None, :]).sum((0, 1))

    K = dot(wxx, wxx) + dot(wyy, wyy) + nu * (dot(wxx, wyy) + dot(wyy, wxx)) + 2 * (1 - nu) * dot(wxy, wxy)
    return eigh(K, dot(w0, w0), eigvals_only=True)[:n_modes]


def test_clamped_parallelogram_converges_at_fourth_order_to_its_ritz_solution():
    """Sides 1 and 1.118 at 63.4 degrees (x = u + v / 2). Measured eigenvalue errors at n = 16:
    7.8e-5 ... 4.0e-4, orders 3.8-3.9 (n = 8 -> 16); ancf-tp on the same meshes: 0.9-2.5e-2."""
    shear = 0.5
    lam = _ritz_clamped_parallelogram(shear, degree=13)
    assert _ritz_clamped_parallelogram(shear, degree=11) == pytest.approx(lam, rel=1e-6)  # converged
    errs = []
    for n in (8, 16):
        r = modal(Model(_skewed(n, shear=shear), "ancf-tp48", SEC, "CCCC"), ModalSettings(n_modes=4))
        errs.append(np.abs(r.omega**2 * SEC.material.rho * SEC.thickness / SEC.D / lam - 1))
    order = np.log2(errs[0] / errs[1])
    assert order.min() > 3.7 and errs[1].max() < 5e-4, (errs, order)
    tp = modal(Model(_skewed(16, shear=shear), "ancf-tp", SEC, "CCCC"), ModalSettings(n_modes=4)).omega
    assert (np.abs(tp**2 * SEC.material.rho * SEC.thickness / SEC.D / lam - 1) > 10 * errs[1]).all()


# --- the analyses and the model files accept it ----------------------------------------------------
MODEL_FILE = """
element = "ancf-tp48"
thickness = 0.01
[geometry]
type = "rectangle"
nx = 4
[material]
E = 1.0e5
nu = 0.3
rho = 1.0
[boundary]
x0 = "C"
[[load]]
type = "gravity"
[[analysis]]
type = "modal"
n_modes = 4
output = ["json", "vtu"]
[[analysis]]
type = "static"
output = ["json", "vtu"]
[[analysis]]
type = "dynamic"
name = "swing"
dt = 0.01
t_end = 0.1
scheme = "energy-momentum"
output = ["json", "csv", "vtu"]
"""


def test_a_model_file_runs_modal_static_and_dynamics_and_writes_vtu(tmp_path, capsys):
    """The cantilever's modes against the element's own modal analysis, its sag, a dynamic run
    (energy-momentum) whose energy is the work of its load; VTU files of each."""
    import json

    meshio = pytest.importorskip("meshio")
    from flexplate.cli import main

    f = tmp_path / "plate.toml"
    f.write_text(MODEL_FILE)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "modal.json").read_text())
    model = Model(rectangle_quads(4), "ancf-tp48", Section(Material(1.0e5, 0.3, 1.0), 0.01), "CFFF")
    ref = modal(model, ModalSettings(n_modes=4)).omega
    np.testing.assert_allclose([m["omega"] for m in doc["modes"]], ref, rtol=1e-9)
    vtu = meshio.read(str(out / "modal.vtu"))
    assert vtu.points.shape == (25, 3) and "mode_4" in vtu.point_data
    static = json.loads((out / "static.json").read_text())
    assert static["max_displacement"] > 0
    swing = json.loads((out / "swing.json").read_text())
    # the gravity load's work becomes kinetic and strain energy to round-off (energy-momentum scheme)
    e = swing["energy"]
    assert e["work"] > 0 and e["created_max"] < 1e-9, e
    assert e["kinetic_final"] + e["strain_final"] == pytest.approx(e["work"], rel=1e-9)
    assert len(list(out.glob("swing_*.vtu"))) == 11


def test_nonlinear_cantilever_under_a_consistent_tip_load_agrees_with_ancf_tp():
    """A strip 1 x 0.5 under a dead consistent tip line load of 1.5 D / b: a large deflection (tip
    0.608 L); ancf-tp48 and ancf-tp on the same 8 x 4 mesh agree to 1.2e-4 L (measured; both
    converge slowly here, the clamped-free corners being singular)."""
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.loads import EdgeLoad

    sec = Section(Material(1.0, 0.3, 1.0), 0.02)
    tips = []
    for el in ("ancf-tp48", "ancf-tp"):
        model = Model(rectangle_quads(8, 4, 1.0, 0.5), el, sec, "CFFF", "full")
        path = solve_static(model, [EdgeLoad("x1", force=(0.0, 0.0, 1.5 * sec.D / 0.5))], NewtonSettings(n_steps=4))
        tips.append(model.kernel.node_translations(path.q)[model.mesh.node_set("x1"), 2].mean())
    assert tips[0] > 0.6 and abs(tips[0] - tips[1]) < 3e-4, tips


# --- follower pressure (all ANCF plates) -------------------------------------------------------------
@pytest.mark.parametrize("name", ["ancf-tp48", "ancf-tp", "ancf-fp"])
def test_follower_pressure_derivative_is_the_finite_difference_of_its_force(name, rng):
    el = element_class(name)(from_arrays(PARALLELOGRAM, [[0, 1, 2, 3]]), SEC)
    q = el.initial_coordinates() + 0.2 * rng.normal(size=el.n_dofs)
    f, K = el.pressure_force(q, 2.5)
    h = 1e-6
    fd = np.column_stack([(el.pressure_force(q + h * d, 2.5)[0] - el.pressure_force(q - h * d, 2.5)[0])[0] / (2 * h)
                          for d in np.eye(el.n_dofs)])
    assert np.abs(fd - K[0]).max() < 1e-7 * np.abs(K).max()
    # flat: p times the area along the normal, the resultant of a uniform load
    f0, _ = el.pressure_force(el.initial_coordinates(), 2.5)
    t = el.rigid_transform(el.initial_coordinates(), np.eye(3), np.array([0.0, 0.0, 1.0])) - el.initial_coordinates()
    assert f0[0] @ t == pytest.approx(2.5 * 1.3 * 0.9, rel=1e-13)


def test_linear_response_to_a_pressure_is_navier_s():
    """About the flat state the follower pressure is a uniform load: the SSSS square's centre
    deflection within 3e-6 of Navier's series at 16 x 16 (as under the equal weight)."""
    from flexplate.loads import Pressure

    model = Model(rectangle_quads(16), "ancf-tp48", SEC, "SSSS")
    f, _ = evaluate_loads(model, [Pressure(-1.0)], model.q0)
    fg, _ = evaluate_loads(model, [Gravity((0.0, 0.0, -1.0 / SEC.thickness))], model.q0)
    np.testing.assert_allclose(f, fg, atol=1e-14)
    u = linear_static(model, f)
    centre = np.argmin(np.linalg.norm(model.mesh.nodes - 0.5, axis=1))
    w = -u.reshape(-1, 12)[centre, 2] * SEC.D
    assert w == pytest.approx(navier.centre_deflection(1.0, 1.0, 1.0), rel=3e-6)
