"""The ``rotation`` arrays of the state and mode files (elements with rotation coordinates: the
DKTs): a rigid rotation everywhere, the slope of a cantilever strip's exact deflection, and the
mode files' rotations as written."""

import numpy as np
import pytest

from flexplate.analysis.static import linear_static
from flexplate.loads import EdgeLoad, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.results.fields import increment_rotations, node_rotations, series_fields
from flexplate.rotations import expmap

E, H = 1.0e5, 0.01
DKT = ["dkt-spacar", "dkt-batoz"]


@pytest.mark.parametrize("element", DKT)
def test_a_rigid_rotation_is_the_same_rotation_at_every_node(element):
    """The reference turned rigidly by Q (about an axis off the origin) and a deformed state moved
    so: ``rotation`` is log Q at every node, and the deformed state's rotations are Q's composed
    with its own (``log(Q exp(r))`` with ``r`` the unmoved state's), with or without the element's
    frames rebased to the state."""
    from flexplate.rotations import logmap

    model = Model(rectangle_triangles(3, 2, 1.0, 0.5), element, Section(Material(E, 0.3, 1.0), H), "FFFF", "full")
    el = model.kernel
    Q = expmap(np.array([[0.3, -0.9, 0.5]]))[0]
    moved = el.rigid_transform(model.q0, Q, np.array([1.0, -2.0, 0.5]))
    np.testing.assert_allclose(node_rotations(model, moved), np.tile(logmap(Q), (model.mesh.n_nodes, 1)),
                               atol=1e-12)
    q = model.q0 + 0.05 * np.random.default_rng(1).standard_normal(model.n_dofs)
    r = node_rotations(model, q)
    assert np.abs(r).max() > 0.02
    rq = node_rotations(model, el.rigid_transform(q, Q, np.zeros(3)))
    np.testing.assert_allclose(rq, logmap(Q @ expmap(r)), atol=1e-12)
    # the same state after the element's frames are re-based to it (its rotation coordinates zeroed)
    keep = el.state()
    qb, frames = el.rebase(q)
    np.testing.assert_array_equal(el.state(), keep)  # rebase returns the new frames, the kernel keeps its own
    np.testing.assert_allclose(node_rotations(model, qb, frames), r, atol=1e-12)


@pytest.mark.parametrize("element, tol", [("dkt-batoz", 1e-3), ("dkt-spacar", 2e-2)])
def test_cantilever_strip_rotation_is_the_exact_slope(element, tol):
    """nu = 0 strip l x b clamped at x0 under a tip line load F/b: the exact deflection
    w = F/(EI) (l x^2/2 - x^3/6) turns each section by -w'(x) about y, w'(l) = F l^2 / (2 EI) at
    the tip. Linear theory: ``increment_rotations`` of the static solution at every node, and the
    series writer's ``rotation`` (``node_rotations``) of q0 + u to first order."""
    l, b, F = 1.0, 0.2, 1.0e-6
    model = Model(rectangle_triangles(16, 4, l, b), element, Section(Material(E, 0.0, 1.0), H), "CFFF", "transverse")
    f, _ = evaluate_loads(model, [EdgeLoad("x1", force=(0.0, 0.0, F / b))], model.q0)
    u = linear_static(model, f)
    rot = increment_rotations(model, u)
    x = model.mesh.points[:, 0]
    EI = E * b * H**3 / 12
    slope = F / EI * (l * x - x**2 / 2)
    scale = F * l**2 / (2 * EI)
    assert np.abs(rot[:, 1] + slope).max() < tol * scale
    assert np.abs(rot[:, [0, 2]]).max() < tol * scale
    point, _ = series_fields(model, [model.q0 + u], None)(0)
    np.testing.assert_allclose(point["rotation"], rot, atol=1e-3 * scale)  # second order in u/l ~ 1e-3


def test_slopes_carry_no_rotation_array():
    model = Model(rectangle_quads(2, 2, 1.0, 1.0), "ancf-tp", Section(Material(E, 0.3, 1.0), H), "CFFF", "full")
    assert node_rotations(model, model.q0) is None and increment_rotations(model, model.q0) is None


@pytest.mark.parametrize("element", DKT)
def test_mode_files_carry_each_modes_rotation_as_written(tmp_path, element):
    """A clamped strip's first bending mode written with a largest displacement of 1: its
    ``mode_1_rotation`` about y at the tip is -w'(l) of that shape, within the DKT's accuracy of
    the cantilever mode (w'(l)/w(l) = 1.3765 / l for the first beam mode)."""
    import meshio

    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.post import vtk

    l, b = 1.0, 0.1
    model = Model(rectangle_triangles(16, 2, l, b), element, Section(Material(E, 0.0, 1.0), H), "CFFF", "transverse")
    res = modal(model, ModalSettings(n_modes=1))
    path = vtk.write_modes(tmp_path / "m.vtu", model, res.shapes)
    m = meshio.read(path)
    tip = np.isclose(m.points[:, 0], l)
    w = m.point_data["mode_1"][tip, 2].mean()  # the tip nodes differ by 1e-5 (the strip bends across a little)
    th = m.point_data["mode_1_rotation"][tip, 1].mean()
    # beam mode 1: beta l = 1.8751, w'(l)/w(l) = beta (sinh bl sin bl ... ) evaluated in closed form
    bl = 1.8751040687
    s = (np.cosh(bl) + np.cos(bl)) / (np.sinh(bl) + np.sin(bl))
    wl = np.cosh(bl) - np.cos(bl) - s * (np.sinh(bl) - np.sin(bl))
    dwl = bl * (np.sinh(bl) + np.sin(bl) - s * (np.cosh(bl) - np.cos(bl)))
    assert np.abs(m.point_data["mode_1"]).max() == pytest.approx(1.0, rel=1e-12)
    assert abs(-th / w - dwl / wl / l) < 2e-2 * dwl / wl
