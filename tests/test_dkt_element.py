"""Element-level tests of the SPACAR DKT (Sec. 2), each against an independent value."""

from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from conftest import assert_force_and_tangent_match_energy

from flexplate.elements.dkt.spacar import W27, DKTSpacar
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_triangles
from flexplate.rotations import expmap, logmap, rotate_with_derivatives


def _one(nodes=((0.0, 0.0), (1.1, 0.2), (0.3, 0.9)), E=2.0, nu=0.3, rho=1.5, h=0.1, drilling=0.0,
         bending_strain="eq2"):
    """One cell; ``drilling = 0``: the paper's element (Sec. 2) without the drilling energy."""
    return DKTSpacar(from_arrays(nodes, [[0, 1, 2]]), Section(Material(E, nu, rho), h), drilling=drilling,
                     bending_strain=bending_strain)


# --- Eq. (27) from Eq. (20) and (15), in rational arithmetic ----------------------------
def _poly_mul(p, q):
    out = {}
    for (a, ca) in p.items():
        for (b, cb) in q.items():
            k = tuple(x + y for x, y in zip(a, b))
            out[k] = out.get(k, 0) + ca * cb
    return out


def _integrate(p):
    # Eq. (15): int L1^a L2^b L3^c dA = 2 a! b! c! / (a+b+c+2)! A
    return sum(c * Fraction(2 * factorial(a) * factorial(b) * factorial(d), factorial(a + b + d + 2))
               for (a, b, d), c in p.items())


def _shape_functions_20():
    """Rows of Eq. (20) as corrected in NOTES: node i, next j, previous k."""
    half = Fraction(1, 2)
    rows = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3

        e = lambda *pairs: tuple(sum(p for (n, p) in pairs if n == m) for m in range(3))  # noqa: E731
        P = (1, 1, 1)
        pos = {e((i, 3)): 1, e((i, 2), (j, 1)): 3, e((i, 2), (k, 1)): 3}
        pos[P] = pos.get(P, 0) + 2
        tj = {e((i, 2), (j, 1)): 1, P: half}
        tk = {e((i, 2), (k, 1)): 1, P: half}
        rows += [pos, tj, tk]
    return rows


def test_mass_coefficients_eq27_from_shape_functions():
    N = _shape_functions_20()
    W = [[_integrate(_poly_mul(a, b)) * 10080 for b in N] for a in N]
    assert [[int(w) for w in row] for row in W] == W27.astype(int).tolist()
    assert all(w.denominator == 1 for row in W for w in row)


def test_shape_functions_partition_of_unity():
    N = _shape_functions_20()
    total = {}
    for row in N[0::3]:
        for k, c in row.items():
            total[k] = total.get(k, 0) + c
    # sum of the position functions equals (L1 + L2 + L3)^3 = 1
    cube = {}
    for a in range(4):
        for b in range(4 - a):
            c = 3 - a - b
            cube[(a, b, c)] = Fraction(factorial(3), factorial(a) * factorial(b) * factorial(c))
    assert {k: v for k, v in total.items() if v} == cube


# --- rigid-motion invariance ------------------------------------------------------------
@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
def test_rigid_motion_gives_zero_strain_and_force(rng, bending_strain):
    el = _one(bending_strain=bending_strain)
    q0 = el.initial_coordinates()
    for _ in range(5):
        Q = expmap(rng.normal(size=(1, 3)) * 2.0)[0]
        q = el.rigid_transform(q0, Q, rng.normal(size=3) * 3)
        assert np.abs(el.strains(q)).max() < 1e-13
        assert np.abs(el.internal_force(q)).max() < 1e-13


@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
def test_strains_of_a_deformed_element_are_rotation_invariant(rng, bending_strain):
    el = _one(bending_strain=bending_strain)
    q = el.initial_coordinates() + rng.normal(size=18) * 0.2
    Q = expmap(np.array([[0.4, -2.1, 1.3]]))[0]
    qr = el.rigid_transform(q, Q, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(el.strains(qr), el.strains(q), atol=1e-12)
    np.testing.assert_allclose(el.strain_energy(qr), el.strain_energy(q), rtol=1e-12)


# --- force and tangent from one energy ------------------------------------------------
@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("drilling", [0.0, 0.7])
@pytest.mark.parametrize("scale", [0.05, 0.5])
def test_force_and_tangent_match_finite_differences(rng, scale, drilling, bending_strain):
    el = _one(drilling=drilling, bending_strain=bending_strain)
    q = el.initial_coordinates() + rng.normal(size=18) * scale
    assert_force_and_tangent_match_energy(el, q)


# --- the unit-edge bending strain --------------------------------------------------------
def _bent(el, rng, stretch):
    """The cell stretched by ``stretch`` in its plane and its triads tilted at random."""
    x = el.initial_coordinates().reshape(-1, 6).copy()
    x[:, :3] *= stretch
    x[:, 3:5] = 0.2 * rng.normal(size=(3, 2))
    return x.ravel()


def test_the_unit_edge_bending_strain_is_eq2_without_the_stretch(rng):
    """Under an in-plane stretch ``lam`` every edge is ``lam`` times as long, so Eq. (2)'s
    ``ez . l`` is ``lam`` times the unit-edge ``L ez . l / |l|``; the membrane strains agree."""
    a, b = _one(), _one(bending_strain="unit-edge")
    for lam in (0.7, 1.0, 1.3):
        q = _bent(a, rng, lam)
        ea, eb = a.strains(q), b.strains(q)
        assert np.abs(ea[:, 3:]).min() > 1e-3
        np.testing.assert_allclose(ea[:, 3:], lam * eb[:, 3:], rtol=1e-13)
        np.testing.assert_array_equal(ea[:, :3], eb[:, :3])


def test_the_unit_edge_strain_keeps_the_linear_stiffness_and_the_inplane_stress_stiffness(rng):
    """Equal to first order about the flat reference: the same ``K(q0)``; and for an in-plane
    increment (no bending stress) the same stress stiffness, so the same linear buckling loads."""
    a, b = _one(drilling=0.5), _one(drilling=0.5, bending_strain="unit-edge")
    q0 = a.initial_coordinates()
    np.testing.assert_allclose(b.tangent(q0), a.tangent(q0), rtol=0, atol=1e-14 * np.abs(a.tangent(q0)).max())
    du = np.zeros((3, 6))
    du[:, :2] = rng.normal(size=(3, 2))
    Ka, Kb = a.stress_stiffness(q0, du.ravel()), b.stress_stiffness(q0, du.ravel())
    assert np.abs(Ka).max() > 0
    np.testing.assert_allclose(Kb, Ka, rtol=0, atol=1e-13 * np.abs(Ka).max())


def test_bending_strain_refuses_an_unknown_value():
    from flexplate.errors import InputError

    with pytest.raises(InputError, match="bending_strain = 'unit' is not allowed; allowed: 'eq2', 'unit-edge'"):
        _one(bending_strain="unit")


def test_inplane_stiffness_equals_constant_strain_triangle():
    """Eqs. (9)-(10) against the textbook CST stiffness (B^T D B A h)."""
    el = _one()
    K = el.tangent(el.initial_coordinates())[0]
    idx = [0, 1, 6, 7, 12, 13]
    x = el.mesh.nodes
    A = el.area[0]
    b = [x[1, 1] - x[2, 1], x[2, 1] - x[0, 1], x[0, 1] - x[1, 1]]
    c = [x[2, 0] - x[1, 0], x[0, 0] - x[2, 0], x[1, 0] - x[0, 0]]
    B = np.zeros((3, 6))
    for i in range(3):
        B[0, 2 * i], B[1, 2 * i + 1] = b[i], c[i]
        B[2, 2 * i], B[2, 2 * i + 1] = c[i], b[i]
    B /= 2 * A
    Kcst = B.T @ el.section.plane_stress() @ B * A * el.section.thickness
    np.testing.assert_allclose(K[np.ix_(idx, idx)], Kcst, atol=1e-12 * np.abs(Kcst).max())


def test_constant_curvature_energy_one_way_patch():
    """w = x^2/2 (kappa_x = 1) on a one-way mesh: energy D/2 * area exactly."""
    mesh = rectangle_triangles(3, 2, 1.5, 1.0, pattern="/")
    sec = Section(Material(3.0, 0.25, 1.0), 0.2)
    el = DKTSpacar(mesh, sec)
    q = el.initial_coordinates().reshape(-1, 6)
    X = mesh.nodes
    # small amplitude: the energy of the linearized state scales with amp^2
    amp = 1e-5
    q[:, 2] = amp * X[:, 0] ** 2 / 2
    q[:, 4] = -amp * X[:, 0]  # slope dw/dx = -ry
    W = el.strain_energy(q.ravel()).sum()
    assert W == pytest.approx(0.5 * sec.D * amp**2 * 1.5, rel=1e-6)


# --- mass and inertia -------------------------------------------------------------------
def test_mass_carries_plate_mass_and_is_rotation_invariant(rng):
    el = _one()
    q0 = el.initial_coordinates()
    M = el.mass(q0)[0]
    ones = np.zeros(18)
    ones[[2, 8, 14]] = 1.0  # unit translation along z
    assert ones @ M @ ones == pytest.approx(1.5 * 0.1 * el.area[0], rel=1e-14)
    # a rigid rotation of the configuration leaves the kinetic energy of a
    # co-rotated velocity unchanged
    Q = expmap(np.array([[0.7, -1.2, 2.0]]))[0]
    qr = el.rigid_transform(q0, Q, np.zeros(3))
    v = rng.normal(size=18)
    # velocities: positions rotate with Q; body-frame angular rates are unchanged by a left rotation
    vr = v.reshape(3, 6).copy()
    vr[:, :3] = vr[:, :3] @ Q.T
    psi0, psir = q0.reshape(3, 6)[:, 3:], qr.reshape(3, 6)[:, 3:]
    # map rotation-vector rates through the body angular velocity
    from flexplate.rotations import expmap as E

    def body_rate(psi, dpsi, h=1e-7):
        R1, R0 = E((psi + h * dpsi)[None])[0], E((psi - h * dpsi)[None])[0]
        W = E(psi[None])[0].T @ (R1 - R0) / (2 * h)
        return np.array([W[2, 1], W[0, 2], W[1, 0]])

    for i in range(3):
        w = body_rate(psi0[i], v.reshape(3, 6)[i, 3:])
        # solve for the rate at psir that gives the same body angular velocity
        J = np.column_stack([body_rate(psir[i], e) for e in np.eye(3)])
        vr[i, 3:] = np.linalg.solve(J, w)
    T0 = v @ M @ v
    Tr = vr.ravel() @ el.mass(qr)[0] @ vr.ravel()
    assert Tr == pytest.approx(T0, rel=1e-7)


def test_convective_forces_equal_eq28_by_finite_differences(rng):
    el = _one()
    q = el.initial_coordinates() + rng.normal(size=18) * 0.4
    v = rng.normal(size=18)
    h = 1e-6
    dM = np.zeros((18, 18, 18))  # dM[:, :, k] = dM/dx_k
    for k in range(18):
        d = np.zeros(18)
        d[k] = h
        dM[:, :, k] = (el.mass(q + d)[0] - el.mass(q - d)[0]) / (2 * h)
    h28 = np.einsum("ijk,j,k->i", dM, v, v) - 0.5 * np.einsum("jki,j,k->i", dM, v, v)
    hc = el.convective_force(q, v)[0]
    assert np.abs(hc - h28).max() < 1e-6 * np.abs(h28).max()


def test_rotation_derivatives_match_finite_differences(rng):
    psi = np.vstack([rng.normal(size=(4, 3)) * 2, [[1e-9, 0, 0], [0.0, 0.0, 0.0], [2.5, 1.0, -0.2]]])
    y, dy, ddy = rotate_with_derivatives(psi, np.eye(3))
    h = 1e-6
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        yp, dyp, _ = rotate_with_derivatives(psi + d, np.eye(3))
        ym, dym, _ = rotate_with_derivatives(psi - d, np.eye(3))
        assert np.abs((yp - ym) / (2 * h) - dy[..., i]).max() < 1e-8
        assert np.abs((dyp - dym) / (2 * h) - ddy[..., i]).max() < 1e-8
    R = expmap(psi)
    np.testing.assert_allclose(R[:, :, 2], y[:, 2], atol=1e-14)
    np.testing.assert_allclose(expmap(logmap(R)), R, atol=1e-13)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-14)


def test_rigid_rates_closed_form_equals_differences_of_the_rigid_transform(rng):
    """psi_dot = J_r(psi)^-1 R^T omega against central differences of rigid_transform
    (random base frames, rotation vectors up to 3 rad, where logmap has one branch)."""
    from flexplate.elements.base import RigidMotionsFromTransform

    el = DKTSpacar(rectangle_triangles(2), Section(Material(1.0, 0.3, 1.0), 0.1))
    q = el.initial_coordinates().reshape(-1, 6)
    p = rng.normal(size=(len(q), 3))
    q[:, 3:] = p * (rng.uniform(0.0, 3.0, len(q)) / np.linalg.norm(p, axis=1))[:, None]
    q[:, :3] += rng.normal(size=(len(q), 3))
    el.frames = expmap(rng.normal(size=(len(q), 3)))
    args = (q.ravel(), (0.3, -1.1, 0.7), (0.1, 0.2, -0.3), (0.5, 0.1, 0.2))
    np.testing.assert_allclose(el.rigid_rates(*args), RigidMotionsFromTransform.rigid_rates(el, *args), atol=1e-7)
