"""Linear buckling with the stress stiffness K_sigma.

- ``Element.stress_stiffness`` against finite differences of the element's own strains:
  ``phi^T K_sigma(u) phi = sum_points wt (D eps'[u]) . eps''[phi, phi]``;
- a plate in pure tension has no positive critical load factor (the former
  directional derivative of the tangent gave ancf-tp 0.58, dkt-batoz about 14);
- the factor is exactly proportional to E (the former finite-difference K_sigma of
  ancf-tp drifted by 4e-5);
- the simply supported square in uniaxial compression against N_cr = 4 pi^2 D / b^2.
"""

import numpy as np
import pytest

from flexplate.analysis.buckling import linear_buckling
from flexplate.loads import EdgeLoad
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model

ELEMENTS = ["dkt-spacar", "dkt-batoz", "ancf-tp", "ancf-tp48", "ancf-fp", "ancf-fp-nl"]


def _cells(element, rng):
    mesh = rectangle_triangles(1, pattern="/") if element.startswith("dkt") else rectangle_quads(1)
    sec = Section(Material(2.0, 0.3, 1.0), 0.05)
    m = Model(mesh, element, sec, "FFFF", "full")
    el = m.kernel
    q = el.initial_coordinates() + 0.05 * rng.standard_normal(el.n_dofs)  # a deformed state
    return el, q


def _frozen_stress_energy_hessian(el, q, du, phi, h=1e-4):
    """sum wt sigma(u) . eps''[phi, phi], sigma(u) = D eps'[u], by central differences of strains()."""
    def d1(f, v):
        return (f(q + h * v) - f(q - h * v)) / (2 * h)

    def d2(f, v):
        return (f(q + h * v) - 2 * f(q) + f(q - h * v)) / h**2

    if el.name.startswith("dkt"):
        total = np.einsum("ni,ni->", el._stress(d1(el.strains, du)), d2(el.strains, phi))
        if el.drilling:
            total += np.einsum("n,ni,ni->", el.drill_stiffness, d1(el.drilling_strains, du),
                               d2(el.drilling_strains, phi))
        return total
    if el.name in ("ancf-tp", "ancf-tp48"):
        e1, e2 = d1(el.strains, du), d2(el.strains, phi)
        s = np.concatenate([e1[..., :3] @ el.D_membrane.T, e1[..., 3:] @ el.D_bending.T], -1)
        return np.einsum("np,nps,nps->", el.weights, s, e2)
    return np.einsum("np,nps,nps->", el.weights, d1(el.strains, du) @ el.D.T, d2(el.strains, phi))


@pytest.mark.parametrize("element", ELEMENTS)
def test_stress_stiffness_is_the_frozen_stress_hessian_of_the_strains(element, rng):
    el, q = _cells(element, rng)
    du, phi = rng.standard_normal(el.n_dofs), rng.standard_normal(el.n_dofs)
    Ks = el.stress_stiffness(q, du)
    x = el.gather(phi)
    ref = _frozen_stress_energy_hessian(el, q, du, phi)
    assert abs(np.einsum("ni,nij,nj->", x, Ks, x) - ref) <= 1e-5 * abs(ref)
    np.testing.assert_allclose(Ks, np.swapaxes(Ks, 1, 2), atol=1e-12 * np.abs(Ks).max())
    # linear in du
    np.testing.assert_allclose(el.stress_stiffness(q, 2.5 * du), 2.5 * Ks, rtol=1e-12, atol=1e-14 * np.abs(Ks).max())


def _square(element, E=1.0e5, nu=0.3, n=6):
    """The buckling example's square: transverse simple supports on every edge; in plane x
    held on x = 0 and y on y = 0, so a load on x = a gives a uniform membrane state."""
    from flexplate.elements.base import element_class
    from flexplate.examples.statics import _transverse_support_dofs, in_plane_holds

    mesh = rectangle_triangles(n, pattern="diamond") if element.startswith("dkt") else rectangle_quads(n)
    sec = Section(Material(E, nu, 1.0), 0.01)
    probe = element_class(element)(mesh, sec)
    sup = _transverse_support_dofs(probe)
    extra = [(int(k), d) for e, di in (("x0", "y"), ("x1", "y"), ("y0", "x"), ("y1", "x"))
             for k in mesh.node_set(e) for d in sup[di]]
    extra += in_plane_holds(probe, mesh)
    return Model(mesh, element, sec, "FFFF", "full", tuple(extra)), sec


@pytest.mark.slow
@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("nu", [0.0, 0.3])
def test_a_plate_in_tension_does_not_buckle(element, nu):
    model, sec = _square(element, nu=nu)
    res = linear_buckling(model, [EdgeLoad("x1", force=(1.0, 0.0, 0.0))], n_modes=3)
    assert not res.buckles and len(res.load_factors) == 0
    assert res.message.startswith("no buckling under a positive load factor")
    # the reversed load compresses it: the compressed plate's factor
    comp = linear_buckling(model, [EdgeLoad("x1", force=(-1.0, 0.0, 0.0))], n_modes=3)
    assert comp.buckles
    if not element.startswith("ancf-fp"):  # the fully parametrized plates lock (shear) at 6 x 6
        assert abs(comp.load_factors[0] / (4 * np.pi**2 * sec.D) - 1) < 0.05
    np.testing.assert_allclose(res.reversed_factors[0], comp.load_factors[0], rtol=1e-9)


@pytest.mark.parametrize("element", ELEMENTS)
def test_critical_factor_scales_exactly_with_E(element):
    loads = [EdgeLoad("x1", force=(-1.0, 0.0, 0.0))]
    lam = [linear_buckling(_square(element, E=E)[0], loads, n_modes=1).load_factors[0] / E for E in (1.0, 1.0e6)]
    assert abs(lam[1] / lam[0] - 1) < 1e-10


@pytest.mark.parametrize("element", ["dkt-batoz", "ancf-tp", "ancf-tp48"])  # dkt-spacar does not converge on diamond meshes
def test_simply_supported_square_in_compression(element):
    """N_cr = 4 pi^2 D / b^2 (Timoshenko & Gere, k = 4 for a square) within the mesh's accuracy."""
    model, sec = _square(element, nu=0.3, n=8)
    lam = linear_buckling(model, [EdgeLoad("x1", force=(-1.0, 0.0, 0.0))], n_modes=1).load_factors[0]
    assert abs(lam / (4 * np.pi**2 * sec.D) - 1) < 0.02
