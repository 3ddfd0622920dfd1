"""Stress resultants and surface stresses (flexplate.results.resultants).

References: the energy identity (the strain energy is int (N . eps + M . kappa) / 2 dA at any
state: the resultants are the energy-conjugate ones), the Navier series of a simply supported
square (centre moment, written here), the exact cubic deflection of a cantilever strip under a
tip load (M(x) = F (l - x) / b), and the invariance under a placement in space and a rigid
motion of a deformed state.
"""

from pathlib import Path

import numpy as np
import pytest

from flexplate.analysis.static import linear_static
from flexplate.errors import InputError
from flexplate.loads import EdgeLoad, Gravity, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.reference import navier
from flexplate.results.resultants import linear_resultants, plate_resultants, polar
from flexplate.rotations import expmap

E, NU, H = 1.0e5, 0.3, 0.01
SEC = Section(Material(E, NU, 1.0), H)
D = E * H**3 / (12 * (1 - NU**2))
KIRCHHOFF = ["ancf-tp", "ancf-tp48", "dkt-spacar", "dkt-batoz"]


def _mesh(element, nx, ny=None, a=1.0, b=None):
    return (rectangle_quads if element.startswith("ancf") else rectangle_triangles)(nx, ny or nx, a, b or a)


def _static(model, loads):
    f, _ = evaluate_loads(model, loads, model.q0)
    return linear_static(model, f)


def navier_centre_moment(p, a, nu):
    return navier.centre_moment(p, D, nu, a)


def test_navier_series_against_the_textbook_values():
    """Timoshenko & Woinowsky-Krieger, Table 8 (nu = 0.3): 0.00406 p a^4 / D, 0.0479 p a^2."""
    assert navier_centre_moment(1.0, 1.0, 0.3) == pytest.approx(0.0479, abs=1e-4)
    assert navier.centre_deflection(1.0, D, 1.0) * D == pytest.approx(0.00406, abs=1e-5)


@pytest.mark.parametrize("element", KIRCHHOFF)
def test_resultants_carry_the_strain_energy_at_a_large_deformation(element):
    """int (N . eps + M . kappa) / 2 dA = the element's strain energy, to round-off, at a state far
    from the reference (the resultants are the energy-conjugate ones, at any deformation)."""
    model = Model(_mesh(element, 4), element, SEC, "FFFF", "full", element_options={"drilling": 0.0}
                  if element.startswith("dkt") else {})
    rng = np.random.default_rng(3)
    q = model.q0 + 0.02 * rng.standard_normal(model.n_dofs)
    r = plate_resultants(model, q)
    W = float(np.sum(r.strain_energy_density() * r.weights.sum(axis=1)))
    assert W == pytest.approx(float(model.kernel.strain_energy(q).sum()), rel=1e-12)
    assert np.abs(r.N).max() > 1e-3 * E * H * np.abs(r.eps).max()  # not a zero state


@pytest.mark.parametrize("element, rel32, order", [("ancf-tp", 3e-3, 1.8), ("dkt-batoz", 6e-3, 1.6)])
def test_centre_moment_of_a_simply_supported_square_converges_to_navier(element, rel32, order):
    """Nodal recovered M_xx = M_yy at the centre against Navier at 8, 16, 32 per side (measured:
    ancf-tp 2.2e-2, 5.4e-3, 1.3e-3, O(h^2); dkt-batoz 5.0e-2, 1.5e-2, 4.3e-3, order 1.75, both
    from above: the cells' fits extrapolated to the nodes). dkt-spacar's moments converge to
    0.0454 p a^2 instead (5 % low, docs/results.md)."""
    p = 1.0e-3
    exact = navier_centre_moment(p, 1.0, NU)
    errs = []
    for nx in (8, 16, 32):
        mesh = _mesh(element, nx)
        model = Model(mesh, element, SEC, "SSSS", "transverse")
        u = _static(model, [Gravity((0.0, 0.0, -p / H))])
        r = linear_resultants(model, u)
        c = int(np.argmin(np.linalg.norm(mesh.nodes - 0.5, axis=1)))
        M = r.bending_moment("nodal")[c]
        assert M[0] == pytest.approx(M[1], rel=1e-9)
        errs.append(abs(M[0] / exact - 1))
        # linear theory: the energy of the resultants is u K u / 2 (to the probe's 1e-9)
        W = float(np.sum(r.strain_energy_density() * r.weights.sum(axis=1)))
        assert W == pytest.approx(0.5 * u @ (model.stiffness() @ u), rel=1e-11)
    assert errs[-1] < rel32
    assert np.log2(errs[0] / errs[1]) > order and np.log2(errs[1] / errs[2]) > order, errs


@pytest.mark.parametrize("element", KIRCHHOFF)
def test_cantilever_strip_moment_is_linear_in_x(element):
    """nu = 0 strip l x b clamped at x0, tip line load F/b up: w = F/(EI) (l x^2/2 - x^3/6) is the
    plate's exact solution (free sides load-free for nu = 0), so M_xx(x) = F (l - x)/b > 0 (the strip
    curves towards its normal), M_yy = M_xy = 0. Cell averages against it at the cells' centroids,
    away from the loaded cells (where the consistent edge load bends the tip across); the surface
    stresses are -+6 M/h^2.

    Measured (max over the cells, of F l / b): ancf-tp, whose cubic field holds w, 5e-12 at 16 x 2
    and M_yy, M_xy 2.7e-3 (from the tip); dkt-batoz 9.2e-3, 6.3e-3, 3.3e-3 at 8 x 2, 16 x 4, 32 x 8
    (first order); dkt-spacar 2.1e-2, 2.0e-2, 1.8e-2 (it hardly converges with free edges,
    docs/elements.md#orders)."""
    l, b, F = 1.0, 0.2, 1.0e-5
    sec = Section(Material(E, 0.0, 1.0), H)
    errs = []
    for nx, ny in ((8, 2), (16, 4), (32, 8)) if not element.startswith("ancf-tp") else ((16, 2),):
        model = Model(_mesh(element, nx, ny, l, b), element, sec, "CFFF", "transverse")
        r = linear_resultants(model, _static(model, [EdgeLoad("x1", force=(0.0, 0.0, F / b))]))
        M = r.bending_moment("cell")
        x = r.centroids()[:, 0]
        inner = x < l - 1.0 / nx
        errs.append(np.abs(M[inner, 0] - F * (l - x[inner]) / b).max() / (F * l / b))
        others = np.abs(M[inner, 1:]).max() / (F * l / b)
    if element.startswith("ancf-tp"):
        assert errs[0] < 1e-9 and others < 4e-3  # measured 4.6e-12 and 2.7e-3
    elif element == "dkt-batoz":
        assert errs[-1] < 4e-3 and errs[0] / errs[-1] > 2.4 and others < 4e-3, errs
    else:
        assert errs[-1] < 2.5e-2, errs
    top, bottom = r.stresses("top", "cell"), r.stresses("bottom", "cell")
    assert np.allclose(top, -6 * M / H**2, rtol=1e-12, atol=1e-12 * np.abs(top).max())
    assert np.allclose(bottom, -top, rtol=1e-12, atol=1e-12 * np.abs(top).max())
    assert np.allclose(r.stresses("middle", "cell"), r.membrane_force("cell") / H, atol=1e-12 * np.abs(top).max())
    s = top[inner]
    vm = np.sqrt(s[:, 0] ** 2 - s[:, 0] * s[:, 1] + s[:, 1] ** 2 + 3 * s[:, 2] ** 2)
    assert np.allclose(r.von_mises("top", "cell")[inner], vm, rtol=1e-12)
    p1, p2 = r.principal("top", "cell").T
    assert np.allclose(p1 + p2, top[:, 0] + top[:, 1], rtol=1e-12, atol=1e-12 * np.abs(top).max())
    assert np.allclose(p1 * p2, top[:, 0] * top[:, 1] - top[:, 2] ** 2, rtol=1e-9, atol=1e-9 * np.abs(top).max() ** 2)


@pytest.mark.parametrize("element", KIRCHHOFF + ["ancf-fp", "ancf-fp-nl"])
def test_resultants_do_not_depend_on_where_the_plate_is(element):
    """The same plate placed in space (rotation and offset), and a rigid motion of a deformed
    state: the same resultants (plate axes) to 1e-9."""
    p = 1.0e-3
    Rm = expmap(np.array([[0.7, -0.2, 1.1]]))[0]
    flat = Model(_mesh(element, 6), element, SEC, "SSSS", "transverse")
    placed = Model(_mesh(element, 6).placed(Rm, np.array([1.0, 2.0, -3.0])), element, SEC, "SSSS", "transverse")
    r0 = linear_resultants(flat, _static(flat, [Gravity((0.0, 0.0, -p / H))]))
    r1 = linear_resultants(placed, _static(placed, [Gravity(tuple(-p / H * Rm[:, 2]))]))
    # measured: M to 3e-10, N to 5e-10 of the bending stress scale 6 M / h (zero on the flat
    # plate; the placed one's in-plane round-off, amplified by the membrane stiffness), Q to 8e-10
    scale = np.abs(r0.M).max()
    assert np.allclose(r1.M, r0.M, rtol=0, atol=1e-9 * scale)
    assert np.allclose(r1.N, r0.N, rtol=0, atol=1e-8 * 6 * scale / H)
    # a deformed state moved rigidly
    model = Model(_mesh(element, 4), element, SEC, "FFFF", "full")
    q = model.q0 + 0.01 * np.random.default_rng(5).standard_normal(model.n_dofs)
    qr = model.kernel.rigid_transform(q, Rm, np.array([0.3, -0.1, 2.0]))
    a, b = plate_resultants(model, q), plate_resultants(model, qr)
    assert np.allclose(b.M, a.M, rtol=0, atol=1e-9 * np.abs(a.M).max())
    assert np.allclose(b.N, a.N, rtol=0, atol=1e-9 * np.abs(a.N).max())
    if a.Q is not None:
        assert np.allclose(b.Q, a.Q, rtol=0, atol=1e-9 * np.abs(a.Q).max())
        assert np.allclose(r1.Q, r0.Q, rtol=0, atol=1e-8 * np.abs(r0.Q).max())


def test_kirchhoff_sections_say_they_carry_no_shear_force():
    model = Model(_mesh("dkt-batoz", 2), "dkt-batoz", SEC, "FFFF", "full")
    r = plate_resultants(model, model.q0)
    assert r.Q is None and "shear_force" not in r.resultants("cell")
    with pytest.raises(InputError, match="shear"):
        r.shear_force()


@pytest.mark.parametrize("element", ["ancf-fp", "ancf-fp-nl"])
def test_solid_sections_carry_their_strain_energy_at_a_large_deformation(element):
    model = Model(_mesh(element, 3), element, SEC, "FFFF", "full")
    q = model.q0 + 0.02 * np.random.default_rng(4).standard_normal(model.n_dofs)
    r = plate_resultants(model, q)
    W = float(np.sum(r.strain_energy_density() * r.weights.sum(axis=1)))
    assert W == pytest.approx(float(model.kernel.strain_energy(q).sum()), rel=1e-12)
    assert r.Q is not None and np.abs(r.Q).max() > 0


@pytest.mark.parametrize("element", ["ancf-fp", "ancf-fp-nl"])
def test_solid_section_cantilever_moment_and_shear(element):
    """nu = 0 strip under a tip line load F/b (as for the Kirchhoff elements): M_xx = F (l - x)/b
    and Q_x = F/b away from the clamp and the loaded cells, by the through-thickness integrals
    of the 3-D stresses (measured at 32 x 4, both elements: M_xx to 9.9e-6 of F l/b, Q_x to
    5.0e-3 of F/b); linear theory's resultants carry u K u / 2."""
    l, b, F = 1.0, 0.2, 1.0e-5
    sec = Section(Material(E, 0.0, 1.0), H)
    model = Model(_mesh(element, 32, 4, l, b), element, sec, "CFFF", "transverse")
    r = linear_resultants(model, _static(model, [EdgeLoad("x1", force=(0.0, 0.0, F / b))]))
    M, Q = r.bending_moment("cell"), r.shear_force("cell")
    x = r.centroids()[:, 0]
    inner = (x > 2.0 / 32) & (x < l - 2.0 / 32)
    err_m = np.abs(M[inner, 0] - F * (l - x[inner]) / b).max() / (F * l / b)
    err_q = np.abs(Q[inner, 0] - F / b).max() / (F / b)
    assert err_m < 1e-4 and err_q < 1e-2
    W = float(np.sum(r.strain_energy_density() * r.weights.sum(axis=1)))
    u = _static(model, [EdgeLoad("x1", force=(0.0, 0.0, F / b))])
    assert W == pytest.approx(0.5 * u @ (model.stiffness() @ u), rel=1e-9)


def test_bad_kind_and_surface_are_input_errors():
    model = Model(_mesh("ancf-tp", 2), "ancf-tp", SEC, "FFFF", "full")
    r = plate_resultants(model, model.q0)
    with pytest.raises(InputError, match="kind"):
        r.bending_moment("corner")
    with pytest.raises(InputError, match="surface"):
        r.stresses("inside")


@pytest.mark.slow
def test_rolled_up_strip_carries_the_end_moment_everywhere(tmp_path):
    """examples/rollup.toml (dkt-batoz, nu = 0): at the full circle the moment is uniform and equal
    to the applied m = 2 pi D / L, converging at O(h^2) (measured 2.1e-2 at 16 cells, 5.2e-3 at
    32); the membrane force is the element's own coupling N_xx = -D kappa^2 (its bending
    deformations scale with the stretched edges: measured 3.43 and 3.33 N/m against
    D kappa^2 = 3.29), 1 % of the bending stress at kappa h = 0.063; N_yy = N_xy = 0. The nodes'
    ``rotation`` (the example's output_fields) turns them by 2 pi x / L about y, to O(h^2) as the
    curvature converges (measured 2.8e-2 and 7.2e-3 of 2 pi at the tip)."""
    import meshio

    from flexplate import modelfile

    text = (Path(__file__).resolve().parent.parent / "examples" / "rollup.toml").read_text()
    m = 2 * np.pi * 1.0e6 * 0.01**3 / 12  # 2 pi D / L
    kappa = 2 * np.pi
    errs, rot_errs = [], []
    for nx in (16, 32):
        model = tmp_path / f"rollup{nx}.toml"
        model.write_text(text.replace("nx = 32", f"nx = {nx}").replace("n_steps = 16", "n_steps = 8"))
        out = tmp_path / f"out{nx}"
        modelfile.run_file(model, out, quiet=True, echo=lambda s: None)
        last = sorted(out.glob("*_[0-9][0-9][0-9][0-9].vtu"))[-1]
        vtu = meshio.read(last)
        M, N = vtu.cell_data["bending_moment"][0], vtu.cell_data["membrane_force"][0]
        assert np.ptp(M[:, 0]) < 1e-9 * m and np.abs(M[:, 1:]).max() < 1e-9 * m
        errs.append(abs(M[:, 0].mean() / m - 1))
        assert N[:, 0] == pytest.approx(-(m / (2 * np.pi)) * kappa**2, rel=0.05)  # -D kappa^2
        assert np.abs(N[:, 1:]).max() < 1e-9 * abs(N[:, 0]).max()
        # the example's output_fields; the nodes turned by 2 pi x / L about y (the circle), log's
        # angle in [0, pi]
        assert set(vtu.point_data) == {"displacement", "membrane_force", "bending_moment", "von_mises_top",
                                       "von_mises_bottom", "rotation"}
        theta = np.mod(2 * np.pi * vtu.points[:, 0], 2 * np.pi)
        angle = np.linalg.norm(vtu.point_data["rotation"], axis=1)
        rot_errs.append(np.abs(angle - np.minimum(theta, 2 * np.pi - theta)).max() / (2 * np.pi))
    assert errs[0] < 0.025 and errs[0] / errs[1] > 3.5, errs
    assert rot_errs[0] < 0.03 and rot_errs[0] / rot_errs[1] > 3.5, rot_errs


def test_dynamic_snapshots_carry_the_resultants(tmp_path):
    """A dynamic block's VTU series carries each snapshot's resultants: the plate at rest is
    stress-free, and the last snapshot's strain energy density integrates to the strain energy
    the CSV reports for that state (examples/pendulum.toml, ancf-tp, shortened)."""
    import csv

    import meshio

    from flexplate import modelfile

    text = (Path(__file__).resolve().parent.parent / "examples" / "pendulum.toml").read_text()
    model = tmp_path / "p.toml"
    model.write_text(text.replace("t_end = 1.2", "t_end = 0.2"))
    out = tmp_path / "out"
    modelfile.run_file(model, out, quiet=True, echo=lambda s: None)
    series = sorted(out.glob("*_[0-9][0-9][0-9][0-9].vtu"))
    assert len(series) >= 3
    first, last = meshio.read(series[0]), meshio.read(series[-1])
    assert np.abs(first.cell_data["bending_moment"][0]).max() == 0.0
    assert np.abs(last.cell_data["bending_moment"][0]).max() > 0.0
    with open(next(out.glob("*.csv"))) as fh:
        rows = list(csv.DictReader(fh))
    pts, quads = last.points, last.cells[0].data
    areas = np.linalg.norm(np.cross(pts[quads[:, 1]] - pts[quads[:, 0]], pts[quads[:, 3]] - pts[quads[:, 0]]), axis=1)
    W_vtu = float(np.sum(last.cell_data["strain_energy_density"][0] * areas))
    assert W_vtu == pytest.approx(float(rows[-1]["strain"]), rel=1e-9)


def _in_plane_static(mesh, extra, loads, element="dkt-batoz", rho=1.0):
    sec = Section(Material(E, NU, rho), H)
    model = Model(mesh, element, sec, "FFFF", "inplane", extra_fixed=extra)
    return model, linear_resultants(model, _static(model, loads))


def test_spinning_disk_membrane_stresses_against_the_closed_form():
    """A free disk spinning at W (radius R, plane stress): sigma_r = (3 + nu)/8 rho W^2 (R^2 - r^2),
    sigma_t = rho W^2/8 ((3 + nu) R^2 - (1 + 3 nu) r^2) (Timoshenko & Goodier, Sec. 32). The cells'
    membrane stresses (constant strain triangles) converge at O(h) in L2 on the unstructured disk
    (measured 2.0e-2, 9.8e-3 at 8 and 16 rings, of (3 + nu)/8 rho W^2 R^2) and the nodal average
    at the centre at O(h^2) (7.3e-3, 1.9e-3). Held at the centre (x, y) and at (R, 0) (y), where
    the exact solution does not move: those reactions are small."""
    from flexplate.loads import Centrifugal
    from flexplate.meshgen import disk
    from flexplate.results.reactions import support_reactions

    R, W = 1.0, 1.0
    scale = (3 + NU) / 8 * W**2 * R**2
    l2, centre = [], []
    for n in (8, 16):
        mesh = disk(n, R)
        edge = int(np.flatnonzero((np.abs(mesh.nodes[:, 1]) < 1e-12) & (mesh.nodes[:, 0] > R - 1e-9))[0])
        loads = [Centrifugal(W)]
        model, r = _in_plane_static(mesh, ((0, "x"), (0, "y"), (edge, "y")), loads)
        c = r.centroids()
        rr = np.linalg.norm(c, axis=1)
        s_r, s_t, _ = polar(r.stresses("middle", "cell"), c).T
        e_r = (3 + NU) / 8 * W**2 * (R**2 - rr**2)
        e_t = W**2 / 8 * ((3 + NU) * R**2 - (1 + 3 * NU) * rr**2)
        l2.append(np.sqrt(np.sum(r.weights.sum(axis=1) * ((s_r - e_r) ** 2 + (s_t - e_t) ** 2)) / np.pi) / scale)
        centre.append(abs(r.stresses("middle", "nodal")[0, 0] / scale - 1))
        u = _static(model, loads)
        reac = support_reactions(model, model.q0, loads, f_int=model.stiffness() @ u)
        # the centrifugal load of half the disk is 2/3 rho h W^2 R^3; the holds carry only the net
        # force of the jittered mesh's centroid off the axis (measured 2e-4 of it at 16 rings)
        assert np.abs(reac).max() < 1e-3 * 2 / 3 * W**2 * H * R**3
    assert l2[1] < 0.012 and l2[0] / l2[1] > 1.8, l2
    assert centre[1] < 0.003 and centre[0] / centre[1] > 3.0, centre


@pytest.mark.slow
def test_stress_concentration_at_a_hole_in_a_strip_converges_to_howlands_value():
    """A strip 2L x 2W (L = 4 W) under the remote tension s0 with a central hole of radius a = W/2
    (d/W = 0.5): the peak sigma_xx at the hole's edge over the net-section stress s0 W / (W - a) is
    Howland's K_t = 2.16 (Roark, Table 17.1, case 1a: 3 - 3.13 r + 3.66 r^2 - 1.53 r^3 at
    r = d/D = 0.5: 2.159). Quarter model (symmetry edges), dkt-batoz's constant strain membrane;
    the nodal average at the boundary node converges at first order (measured -12.5 %, -6.1 %,
    -2.5 % with 16, 32, 64 cells on the quarter hole); its Richardson extrapolation from 16 and
    32 is within 0.5 % of Howland's value."""
    from flexplate.meshgen import quarter_plate_with_hole

    a, Wd, L = 0.5, 1.0, 4.0
    kt = 3 - 3.13 * 0.5 + 3.66 * 0.25 - 1.53 * 0.125
    K = []
    for n in (16, 32):
        mesh = quarter_plate_with_hole(n, a, Wd, L)
        extra = tuple((int(i), "x") for i in mesh.node_set("x0")) + tuple((int(i), "y") for i in mesh.node_set("y0"))
        _, r = _in_plane_static(mesh, extra, [EdgeLoad("x1", force=(1.0 * H, 0.0, 0.0))])
        top = int(mesh.node_set("hole")[-1])
        assert np.allclose(mesh.nodes[top], [0.0, a], atol=1e-12)
        K.append(r.stresses("middle", "nodal")[top, 0] / (Wd / (Wd - a)))
    errs = [k / kt - 1 for k in K]
    assert -0.08 < errs[1] < 0 and errs[0] / errs[1] > 1.7, errs
    assert (2 * K[1] - K[0]) == pytest.approx(kt, rel=5e-3)


def test_polar_components_of_a_uniaxial_stress():
    """sigma_xx = 1 seen at 30 degrees: s_rr = cos^2, s_tt = sin^2, s_rt = -sin cos (Mohr)."""
    a = np.pi / 6
    out = polar(np.array([[1.0, 0.0, 0.0]]), np.array([[2 * np.cos(a), 2 * np.sin(a)]]))
    np.testing.assert_allclose(out[0], [np.cos(a) ** 2, np.sin(a) ** 2, -np.sin(a) * np.cos(a)], rtol=1e-15)


def test_navier_moment_field_at_the_centre_is_the_centre_moment():
    assert navier.moment_xx(1.0, D, NU, 1.0, np.array([0.5]), np.array([0.5]))[0] == pytest.approx(
        navier_centre_moment(1.0, 1.0, NU), rel=1e-6)


def test_nodal_moments_converge_on_unstructured_meshes():
    """dkt-batoz on Delaunay meshes of the simply supported square: the RMS error of the nodal
    M_xx against Navier's field at the nodes falls at order ~1.4 (measured 3.6e-2, 1.3e-2,
    5.0e-3 at n = 8, 16, 32 of the centre moment; with the plain average of the cell averages
    8.7e-2, 3.5e-2, 1.5e-2)."""
    from flexplate.meshgen import delaunay_rectangle

    p = 1.0e-3
    errs = []
    for n in (8, 16, 32):
        mesh = delaunay_rectangle(n)
        model = Model(mesh, "dkt-batoz", SEC, "SSSS", "transverse")
        r = linear_resultants(model, _static(model, [Gravity((0.0, 0.0, -p / H))]))
        exact = navier.moment_xx(p, D, NU, 1.0, mesh.nodes[:, 0], mesh.nodes[:, 1])
        errs.append(np.sqrt(np.mean((r.bending_moment("nodal")[:, 0] - exact) ** 2)) / navier_centre_moment(p, 1.0, NU))
    assert errs[-1] < 0.008 and np.log2(errs[0] / errs[1]) > 1.2 and np.log2(errs[1] / errs[2]) > 1.2, errs


@pytest.mark.parametrize("element, edge_tol", [("ancf-tp", 5e-3), ("dkt-batoz", 2.5e-2)])
def test_clamped_square_centre_and_edge_moments(element, edge_tol):
    """A clamped square under uniform p (nu = 0.3) against Timoshenko & Woinowsky-Krieger,
    Table 35: w = 0.00126 p a^4/D at the centre, M_xx = 0.0231 p a^2 at the centre and
    -0.0513 p a^2 at the middle of an edge x = const (here M_yy at (a/2, 0)). The nodal
    moments are the cells' fits extrapolated to the nodes (the element's recovery); averaging
    the cell averages instead leaves the edge moment 13 % low at 32 x 32. Measured at 32 x 32:
    centre 0.02298 (ancf-tp), 0.02303 (dkt-batoz), the table's three digits being 0.6 % above
    the converged 0.0229; edge -0.05126, -0.05053."""
    p = 1.0e-3
    mesh = _mesh(element, 32)
    model = Model(mesh, element, SEC, "CCCC", "transverse")
    u = _static(model, [Gravity((0.0, 0.0, -p / H))])
    r = linear_resultants(model, u)
    centre = int(np.argmin(np.linalg.norm(mesh.nodes - 0.5, axis=1)))
    edge = int(np.argmin(np.linalg.norm(mesh.nodes - [0.5, 0.0], axis=1)))
    assert np.abs(model.kernel.node_translations(u)[:, 2]).max() * D / p == pytest.approx(0.00126, rel=8e-3)
    M = r.bending_moment("nodal")
    assert M[centre, 0] / p == pytest.approx(0.0231, rel=1.2e-2)
    assert M[edge, 1] / p == pytest.approx(-0.0513, rel=edge_tol)
    plain = r.bending_moment("nodal-average")[edge, 1] / p
    assert -0.047 < plain < -0.040  # the plain average, first order at the boundary


def test_state_results_gathers_reactions_and_resultants():
    """StateResults of a linear static (cantilever with a tip line load, nu = 0) and of a nonlinear
    state: the clamp's reaction is F l about y and F up, the moments are those of
    linear_resultants, and a state of nonlinear theory gives plate_resultants'."""
    from flexplate.results import StateResults

    l, b, F = 1.0, 0.2, 1.0e-5
    sec = Section(Material(E, 0.0, 1.0), H)
    model = Model(_mesh("ancf-tp", 8, 2, l, b), "ancf-tp", sec, "CFFF", "transverse")
    loads = [EdgeLoad("x1", force=(0.0, 0.0, F / b))]
    u = _static(model, loads)
    res = StateResults(model, loads, u=u)
    assert res.reactions("x0").moment_plate == pytest.approx([0.0, F * l, 0.0], abs=1e-9 * F * l)
    assert res.reactions("x0").force_plate == pytest.approx([0.0, 0.0, -F], abs=1e-9 * F)
    assert set(res.reactions()) >= {"x0", "all"}
    np.testing.assert_allclose(res.resultants("cell")["bending_moment"],
                               linear_resultants(model, u).bending_moment("cell"), rtol=1e-14)
    assert res.stresses("top", "cell").shape == (model.mesh.n_cells, 3)
    q = model.q0 + u
    np.testing.assert_allclose(StateResults(model, loads, q=q).plate.M, plate_resultants(model, q).M, rtol=1e-14)
    with pytest.raises(InputError):
        StateResults(model, loads)


@pytest.mark.parametrize("element, tol", [("dkt-batoz", 0.015), ("ancf-tp", 0.005)])
def test_mode_files_carry_each_modes_resultants_as_written(tmp_path, element, tol):
    """A modal block of the simply supported square (examples/square_ssss_static.toml's plate):
    mode 1 is w = sin(pi x/a) sin(pi y/a), written with a largest displacement of 1 m, so its
    moments at the centre are M_xx = M_yy = D (pi/a)^2 (1 + nu) per metre (closed form), and its
    largest membrane force is round-off of the flat plate's (no membrane strain, linear). Measured
    at 16 x 16: 1.08 % high (dkt-batoz), 0.32 % high (ancf-tp); dkt-spacar's moments are 7 % low
    (its documented moment defect, docs/results.md)."""
    import meshio

    from flexplate.cli import main

    text = (Path(__file__).resolve().parent.parent / "examples" / "square_ssss_static.toml").read_text()
    text = text.replace('element = "dkt-batoz"', f'element = "{element}"').split("[[load]]")[0]
    text += '[[analysis]]\ntype = "modal"\nname = "modes"\nn_modes = 2\nkind = "transverse"\noutput = ["json", "vtu"]\n'
    f = tmp_path / "m.toml"
    f.write_text(text)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    m = meshio.read(tmp_path / "out" / "modes.vtu")
    centre = int(np.argmin(np.linalg.norm(m.points[:, :2] - 0.5, axis=1)))
    Mc = m.point_data["mode_1_bending_moment"][centre]
    Dp = 70.0e9 * 0.01**3 / (12 * (1 - 0.09))
    exact = Dp * np.pi**2 * 1.3
    assert abs(abs(Mc[0]) - exact) < tol * exact and abs(abs(Mc[1]) - exact) < tol * exact
    assert np.sign(Mc[0]) == np.sign(Mc[1]) and abs(Mc[2]) < 1e-6 * exact  # no twist at the centre
    assert np.abs(m.point_data["mode_1_membrane_force"]).max() < 1e-6 * exact / 0.01
    assert m.point_data["mode_2_von_mises_top"].max() > 0
    assert m.field_data["mode_1_frequency"][0] > 0


def test_state_results_of_a_path_and_of_a_motion(tmp_path):
    """StateResults.of_path: every state of the rolled-up strip's path (dkt-batoz, its nodal frames
    turning up to a full circle) has the clamp carrying the couple lam m b about y and M_xx = lam m
    to the element's accuracy; StateResults.of_motion: a plate pinned at a corner swinging under
    gravity (examples/pendulum.toml), its pin force (all its reactions, inertia included) is
    dp/dt - m g (central differences of the saved momenta; O(dt))."""
    from flexplate import modelfile
    from flexplate.analysis.dynamic import DynamicSettings, integrate
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.results import StateResults

    root = Path(__file__).resolve().parent.parent / "examples"
    f = tmp_path / "rollup.toml"
    f.write_text((root / "rollup.toml").read_text().replace("nx = 32", "nx = 16"))
    spec = modelfile.load(f)
    model = spec.model("full")
    loads = [t for _, t in spec.load_terms]
    path = solve_static(model, loads, NewtonSettings(n_steps=8, line_search=False))
    m, b = 2 * np.pi * 1.0e6 * 0.01**3 / 12, float(np.ptp(model.mesh.points[:, 1]))
    for k in (2, 5, len(path.states) - 1):
        lam = float(path.load_factors[k])
        res = StateResults.of_path(model, path, loads, k)
        clamp = res.reactions("x0")
        assert abs(clamp.moment_plate[1] - lam * m * b) < 1e-8 * m * b and np.abs(clamp.force).max() < 1e-9 * m
        Mxx = res.resultants("cell")["bending_moment"][:, 0]
        assert Mxx.mean() == pytest.approx(lam * m, rel=0.03)  # 2.1 % at the full circle (O(h^2))
    f = tmp_path / "pendulum.toml"
    f.write_text((root / "pendulum.toml").read_text())
    spec = modelfile.load(f)
    probe = spec.new_model("full")
    corner = int(np.argmin(np.linalg.norm(spec.mesh.points, axis=1)))  # the block's pin = [0, 0]
    model = spec.new_model("full", [(corner, probe.element.dof_names[k]) for k in probe.element.position_dofs])
    g = (0.0, 0.0, -9.81)
    run = integrate(model, DynamicSettings(dt=0.005, t_end=0.2, rho_inf=0.8, save_every=1), gravity=g)
    t, p = np.array(run.saved_t), np.array(run.momentum)
    assert len(t) == len(run.q) == len(p)
    dpdt = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    weight = 1.0 * spec.thickness * 1.0 * 1.0 * np.array(g)  # rho h a b g
    for j in (5, 20, 39):
        F = StateResults.of_motion(model, run, j).reactions()["all"].force
        assert np.abs(F - (dpdt[j - 1] - weight)).max() < 0.02 * np.abs(weight).max(), (j, F)
    assert np.abs(StateResults.of_motion(model, run, 39).reactions()["all"].force).max() > 0.3 * np.abs(weight).max()


@pytest.mark.parametrize("element", KIRCHHOFF + ["ancf-fp", "ancf-fp-nl"])
def test_cantilever_strip_curvature_and_membrane_strain(element):
    """nu = 0 strip clamped at x0, tip line load F/b (exact w = F/(EI) (l x^2/2 - x^3/6)): the
    curvature k_xx(x) = F (l - x) / (b D), D = E h^3 / 12, the mid-surface strain zero to first
    order (cell averages away from the loaded cells; shear-deformable sections: the moment of their
    Green strains through the thickness). Measured (of F l / (b D)) at 16 x 4: ancf-tp 1.1e-4 (the
    consistent tip load bends the strip across its width), dkt-batoz 6.3e-3, dkt-spacar 2.0e-2,
    ancf-fp and ancf-fp-nl 7.6e-6; the membrane strain zero to round-off."""
    l, b, F = 1.0, 0.2, 1.0e-6
    sec = Section(Material(E, 0.0, 1.0), H)
    model = Model(_mesh(element, 16, 4, l, b), element, sec, "CFFF", "full" if element.startswith("ancf-fp")
                  else "transverse")
    r = linear_resultants(model, _static(model, [EdgeLoad("x1", force=(0.0, 0.0, F / b))]))
    k = r.curvature("cell")
    x = r.centroids()[:, 0]
    inner = x < l - 1.0 / 16
    Dp = E * H**3 / 12
    scale = F * l / (b * Dp)
    err = np.abs(k[inner, 0] - F * (l - x[inner]) / (b * Dp)).max() / scale
    tol = {"ancf-tp": 2e-4, "dkt-batoz": 1e-2, "dkt-spacar": 3e-2}.get(element, 2e-5)
    assert err < tol, err
    assert np.abs(r.membrane_strain("cell")).max() < 1e-6 * scale * H / 2
    assert r.curvature("nodal").shape == (model.mesh.n_nodes, 3)
