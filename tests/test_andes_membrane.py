"""The OPT membrane on the large-rotation triangles (``membrane = "andes"``, elements/dkt/andes.py):
its matrices' invariants, the patch test, in-plane bending against beam theory, the energy's
derivatives and invariance, the options, and Sze's slit plate."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from conftest import assert_force_and_tangent_match_energy
from scipy.spatial.transform import Rotation

from flexplate.elements.dkt.andes import opt_matrices
from flexplate.elements.dkt.batoz import DKTBatoz
from flexplate.elements.dkt.spacar import DKTSpacar
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_triangles
from flexplate.model import Model

E_, NU = 1000.0, 0.25
SEC = Section(Material(E_, NU, 1.0), 0.1)
CELL = ((0.0, 0.0), (1.1, 0.2), (0.3, 0.9))


def _plane_stress(E, nu):
    return E / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])


def test_the_basic_part_sees_only_differences_of_the_corner_rotations():
    """``B`` (the rotation rows of Felippa's lumping matrix) annihilates a uniform rotation, and
    equals Allman's mean strain ``sum_edges (theta_head - theta_tail) l^2 n n^T alpha_b / (12 A)``."""
    P = np.array([CELL])
    A, B, Kh = opt_matrices(P, _plane_stress(E_, NU), 0.1, NU)
    np.testing.assert_allclose(B[0] @ np.ones(3), 0.0, atol=1e-14)
    ref = np.zeros((3, 3))
    X = P[0]
    for tail, head in ((0, 1), (1, 2), (2, 0)):
        d = X[head] - X[tail]
        n = np.array([d[1], -d[0]]) / np.hypot(*d)  # outward normal of a counter-clockwise cell
        voigt = np.array([n[0] ** 2, n[1] ** 2, 2 * n[0] * n[1]]) * (d @ d) * 1.5 / (12 * A[0])
        ref[:, head] += voigt
        ref[:, tail] -= voigt
    np.testing.assert_allclose(B[0], ref, rtol=1e-12, atol=1e-14)
    w = np.linalg.eigvalsh(Kh[0])
    assert w.min() > -1e-12 * w.max() and w.max() > 0  # the higher-order part is semi-definite


def _inplane_model(nx, ny, membrane, pattern="/"):
    return Model(rectangle_triangles(nx, ny, 10.0, 1.0, pattern=pattern), "dkt-batoz", SEC, "CFFF", "full",
                 element_options={"membrane": membrane})


def test_a_linear_field_passes_the_patch_test():
    """A linear in-plane displacement with each node's drilling rotation the field's rotation: no
    force on the interior nodes (the patch test), with the OPT membrane as with the CST."""
    for pattern in ("/", "\\", "diamond", "star"):
        m = Model(rectangle_triangles(4, 4, 2.0, 1.5, pattern=pattern), "dkt-batoz", SEC, "FFFF", "full",
                  element_options={"membrane": "andes"})
        X = m.mesh.nodes
        G = np.array([[1e-3, 4e-4], [-7e-4, 2e-3]])  # displacement gradient
        u = np.zeros((len(X), 6))
        u[:, :2] = X @ G.T
        u[:, 5] = 0.5 * (G[1, 0] - G[0, 1])
        f = (m.stiffness() @ u.ravel()).reshape(-1, 6)
        inner = (X[:, 0] > 1e-9) & (X[:, 0] < 2.0 - 1e-9) & (X[:, 1] > 1e-9) & (X[:, 1] < 1.5 - 1e-9)
        assert inner.sum() > 4
        assert np.abs(f[inner]).max() < 1e-10 * np.abs(f).max(), pattern


@pytest.mark.parametrize("nx,ny,pattern,tol", [(10, 1, "/", 0.01), (10, 2, "diamond", 1e-3), (20, 2, "/", 1e-3)])
def test_inplane_bending_of_a_cantilever_against_beam_theory(nx, ny, pattern, tol):
    """A 10 x 1 strip under an end moment in its plane (tractions M y / I): the tip deflection
    ``M L^2 / (2 E I)``. Measured: OPT 1.008, 1.0002 and 1.0008 of it; the CST (the paper's
    membrane) 0.19, 0.28, 0.48."""
    ratios = {}
    for membrane in ("andes", "cst"):
        m = _inplane_model(nx, ny, membrane, pattern)
        X = m.mesh.nodes
        tip = np.where(np.isclose(X[:, 0], 10.0))[0]
        tip = tip[np.argsort(X[tip, 1])]
        h, I = 0.1, 0.1 / 12
        f = np.zeros((len(X), 6))
        for a, b in zip(tip[:-1], tip[1:]):  # consistent nodal forces of the linear traction
            sa, sb = (X[a, 1] - 0.5) / I * h, (X[b, 1] - 0.5) / I * h
            d = X[b, 1] - X[a, 1]
            f[a, 0] += d * (2 * sa + sb) / 6
            f[b, 0] += d * (sa + 2 * sb) / 6
        u = m.expand(spla.spsolve(m.reduce(m.stiffness()).tocsc(), m.reduce(f.ravel()))).reshape(-1, 6)
        ratios[membrane] = u[tip, 1].mean() / (-100.0 / (2 * E_ * I))
    assert abs(ratios["andes"] - 1) < tol, ratios
    assert ratios["cst"] < 0.5


def test_the_resultants_see_the_opt_membrane_strain():
    """``plate_strains`` (the stress resultants' strains) of the in-plane bending strip, scaled to
    the linear range: with OPT each middle cell's mean strain ``eps_CST + B phi`` is 0.76-1.13 of
    beam theory's ``M y / (E I)`` at its centroid (measured); the CST's 0.42 or 0 (locked)."""
    ratio = {}
    for membrane in ("andes", "cst"):
        m = _inplane_model(10, 2, membrane, "diamond")
        X = m.mesh.nodes
        tip = np.where(np.isclose(X[:, 0], 10.0))[0]
        f = np.zeros((len(X), 6))
        f[tip, 0] = 12 * (X[tip, 1] - 0.5) / len(tip)  # a couple on the tip edge
        u = m.expand(spla.spsolve(m.reduce(m.stiffness()).tocsc(), m.reduce(f.ravel())))
        M = float(np.sum(f[tip, 0] * (0.5 - X[tip, 1])))  # its moment about the mid-line
        em, _, _, x = m.kernel.plate_strains(m.q0 + 1e-6 * u)
        c = x.mean(axis=1)
        mid = (c[:, 0] > 2) & (c[:, 0] < 8)
        ratio[membrane] = em[mid, 0, 0] / 1e-6 / (-M * (c[mid, 1] - 0.5) / (E_ * 0.1 / 12))
    assert 0.7 < ratio["andes"].min() and ratio["andes"].max() < 1.2, ratio["andes"]
    assert ratio["cst"].max() < 0.5


@pytest.mark.parametrize("cls", [DKTSpacar, DKTBatoz])
@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("scale", [0.05, 0.3])
def test_force_and_tangent_match_finite_differences(rng, cls, bending_strain, scale):
    el = cls(from_arrays(CELL, [[0, 1, 2]]), Section(Material(2.0, 0.3, 1.5), 0.1), bending_strain=bending_strain,
             membrane="andes")
    assert_force_and_tangent_match_energy(el, el.initial_coordinates() + rng.normal(size=18) * scale)


def test_rigid_motions_are_strain_free_and_the_energy_is_frame_invariant(rng):
    el = DKTBatoz(rectangle_triangles(2, 2, 1.0, 0.8, pattern="diamond"), SEC, membrane="andes")
    q0 = el.initial_coordinates()
    Q = Rotation.from_rotvec((0.3, -1.9, 2.4)).as_matrix()
    q = el.rigid_transform(q0, Q, (1.0, -2.0, 0.5))
    K0 = np.abs(el.tangent(q0)).max()
    assert np.abs(el.strain_energy(q)).max() < 1e-22 * K0 and np.abs(el.internal_force(q)).max() < 1e-11 * K0
    qd = q0 + 0.05 * rng.normal(size=q0.shape)
    np.testing.assert_allclose(el.strain_energy(el.rigid_transform(qd, Q, (3.0, 0.0, 1.0))), el.strain_energy(qd),
                               rtol=1e-10)


def test_linear_buckling_converges_to_the_closed_form_at_second_order():
    """The simply supported square under uniform compression (``flexplate example buckling``):
    ``N_cr -> 4 pi^2 D / b^2``. The OPT membrane's buckling loads are high by the geometric term of
    its drilling moments (``S_ep^T e``, nonzero in a constant-strain state, whose nodal sums cancel
    but whose second derivatives of ``phi`` do not): measured 2.49 % at 8 x 8 and 0.61 % at 16 x 16
    (the CST 0.20 % and 0.06 % low), a quarter at half the cell."""
    from flexplate.examples.statics import buckling

    err = [buckling("dkt-batoz", n, membrane="andes")["checks"][0]["measured"] - 1 for n in (8, 16)]
    assert 0.02 < err[0] < 0.03 and 0.005 < err[1] < 0.007
    assert 3.5 < err[0] / err[1] < 4.5


def test_the_options_are_checked():
    cell = from_arrays(CELL, [[0, 1, 2]])
    with pytest.raises(InputError, match="membrane = 'opt' is not allowed; allowed: 'cst', 'andes'"):
        DKTBatoz(cell, SEC, membrane="opt")
    with pytest.raises(InputError, match="drilling = 0.5 is not allowed with membrane = 'andes'"):
        DKTBatoz(cell, SEC, drilling=0.5, membrane="andes")
    # rz fixed (a sub-problem, or drilling = 0): the OPT membrane with zero corner rotations
    m = Model(rectangle_triangles(2, 2), "dkt-batoz", SEC, "CFFF", "inplane", element_options={"membrane": "andes"})
    assert m.kernel.andes and "rz" in m.element_type.fixed_names("inplane", m.element_options)


@pytest.mark.slow
def test_the_slit_plate_within_half_a_percent_of_table_4a():
    """Sze's slit annular plate on 12 x 96 cells (2304 triangles), full load in 10 steps: W_A and
    W_B within 0.5 % of Table 4a (measured -0.46 % and -0.36 %; the CST membrane on 10 x 80: -3.7 %
    and -3.0 %)."""
    from flexplate.examples.sze import slit_plate
    from flexplate.reference import sze2004 as ref

    res = slit_plate("dkt-batoz", 12, levels=False, n_steps=10, line_search=False, membrane="andes")
    WA, WB = res["series"]["W_A"][-1], res["series"]["W_B"][-1]
    assert abs(WA / ref.TABLE_4A[-1, 1] - 1) < 5e-3 and abs(WB / ref.TABLE_4A[-1, 2] - 1) < 5e-3
    assert WA == pytest.approx(13.8273, rel=1e-4) and WB == pytest.approx(17.4652, rel=1e-4)
