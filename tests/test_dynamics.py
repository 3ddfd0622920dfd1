"""Implicit dynamics against exact discrete solutions, conservation laws and closed forms."""

import numpy as np
import pytest

from flexplate.analysis.dynamic import DynamicsError, DynamicSettings, integrate, rigid_velocity
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.nonlinear import NewtonSettings, solve_static
from flexplate.errors import InputError
from flexplate.examples import dynamics
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model


def _assert_checks(result):
    failed = [c for c in result["checks"] if not c["passed"]]
    assert not failed, failed


def test_coefficients():
    assert DynamicSettings(dt=1, t_end=1, rho_inf=1.0).coefficients() == pytest.approx((0.5, 0.5, 0.5, 0.25))
    am, af, g, b = DynamicSettings(dt=1, t_end=1, rho_inf=0.0).coefficients()
    assert (am, af, g, b) == pytest.approx((-1.0, 0.0, 1.5, 1.0))
    assert DynamicSettings(dt=1, t_end=1, method="newmark").coefficients() == (0.0, 0.0, 0.5, 0.25)


@pytest.mark.parametrize("element,mesh", [("dkt-spacar", rectangle_triangles(4, pattern="diamond")),
                                          ("ancf-tp", rectangle_quads(3)), ("ancf-tp48", rectangle_quads(3))])
def test_linear_mode_oscillates_with_the_trapezoidal_discrete_frequency(element, mesh):
    """Started in mode 1 with a tiny amplitude, the response is cos(w_h t) with
    w_h = (2/h) atan(w h / 2): the exact solution of the trapezoidal rule."""
    model = Model(mesh, element, Section(Material(1.0e3, 0.3, 1.0), 0.01), "CCCC", "transverse")
    res = modal(model, ModalSettings(1, kind="transverse"))
    w, phi = res.omega[0], res.shapes[:, 0]
    amp = 1e-7 / np.abs(phi).max()
    h = 0.2 / w
    r = integrate(model, DynamicSettings(dt=h, t_end=40 * h, rho_inf=1.0), q0=model.q0 + amp * phi)
    # project the translations (the DKT re-bases its rotations into its frames every step)
    el = model.kernel
    u_phi = el.node_translations(phi).ravel()
    coord = np.array([u_phi @ (el.node_translations(q) - el.node_translations(model.q0)).ravel()
                      / (amp * u_phi @ u_phi) for q in r.q])
    wh = 2 / h * np.arctan(w * h / 2)
    np.testing.assert_allclose(coord, np.cos(wh * np.array(r.t)), atol=2e-6)


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_spinning_free_plate(element):
    _assert_checks(dynamics.spinning(element))


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_pendulum(element):
    _assert_checks(dynamics.pendulum(element))


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_hub_centrifugal_stiffening(element):
    _assert_checks(dynamics.hub(element, mesh=8, dt=0.02, t_end=8.0))


def _steady_spin(element, dt, W=2 * np.pi):
    """A free square plate (centre on the z axis) in steady spin W about its normal: the
    stretched state from a static solve with the centrifugal load in the co-rotating
    frame, then the dynamics from that state with the rigid spin velocity."""
    from flexplate.loads import Centrifugal

    mesh = (rectangle_triangles(4, pattern="diamond") if element.startswith("dkt") else rectangle_quads(4))
    mesh = mesh.placed(origin=np.array([-0.5, -0.5, 0.0]))
    sec = Section(Material(1.0e4, 0.3, 1.0), 0.01)
    centre = int(np.argmin(np.linalg.norm(mesh.points, axis=1)))
    corner = int(np.argmin(np.linalg.norm(mesh.points - [0.5, 0.5, 0.0], axis=1)))
    held = Model(mesh, element, sec, "FFFF", "full", tuple((centre, d) for d in "xyz") + ((corner, "z"),))
    q = solve_static(held, [Centrifugal(W)], NewtonSettings(n_steps=1)).q
    free = Model(mesh, element, sec, "FFFF", "full")
    free.kernel.set_state(held.kernel.state())
    return free, integrate(free, DynamicSettings(dt=dt, t_end=0.5, rho_inf=1.0), q0=q,
                           v0=rigid_velocity(free, q, (0.0, 0.0, W)))


@pytest.mark.slow
@pytest.mark.parametrize("element", ["dkt-spacar", "dkt-batoz", "ancf-tp"])
def test_steady_spin_about_the_normal_keeps_its_stretched_shape(element):
    """A relative equilibrium: the strain energy stays constant (to the integrator's
    error, which vanishes faster than dt^2 here); for the DKT the triads turn with the
    plate (the drilling angles keep their static values)."""
    model, r = _steady_spin(element, 0.01)
    S = np.array(r.strain)
    change = np.abs(S - S[0]).max() / S[0]
    if element == "ancf-tp":
        assert change < 1e-8
        return
    assert change < 2e-4
    _, r2 = _steady_spin(element, 0.005)
    S2 = np.array(r2.strain)
    assert np.abs(S2 - S2[0]).max() / S2[0] < change / 4
    el = model.kernel
    drill = []
    for q, frames in zip(r.q, r.frames):
        el.set_state(frames)
        drill.append(np.abs(el.drilling_strains(q)).max())
    assert drill[0] < 1e-3 and max(drill) < drill[0] * 1.01  # the triads lag by less than 1 mrad, steadily


@pytest.mark.slow
@pytest.mark.parametrize("element", ["dkt-spacar", "dkt-batoz"])
def test_triangle_thrown_spinning_about_its_normal(element):
    """Thrown unstressed, spinning about the normal: momentum, energy and the undeformed
    shape as for the in-plane axis; the triads stay with their cells."""
    r = dynamics.spinning(element, axis="z")
    _assert_checks(r)
    assert r["series"]["max_drilling_angle"] < 1e-3


def test_bad_settings_and_failing_steps():
    with pytest.raises(InputError, match="dt"):
        DynamicSettings(dt=0.0, t_end=1.0)
    with pytest.raises(InputError, match="rho_inf"):
        DynamicSettings(dt=0.1, t_end=1.0, rho_inf=1.5)
    model = Model(rectangle_quads(2), "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.01), "CFFF", "full")
    # an absurd initial velocity: Newton cannot converge, the step is cut, then a clear error
    v0 = np.zeros_like(model.q0)
    v0[model.free] = 1e9
    with pytest.raises(DynamicsError, match="t = 0"):
        integrate(model, DynamicSettings(dt=1.0, t_end=2.0, max_iter=3, max_cuts=1), v0=v0)


def test_example_cli_writes_checks(tmp_path, capsys):
    import json

    from flexplate.cli import main

    assert main(["example", "--list"]) == 0
    assert "pendulum" in capsys.readouterr().out
    out = tmp_path / "b.json"
    assert main(["example", "buckling", "--element", "dkt-batoz", "--mesh", "8", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert set(d) == {"name", "element", "mesh", "options", "checks", "series"} and d["options"] == {}
    assert all(set(c) >= {"what", "measured", "reference", "tolerance", "passed"} for c in d["checks"])
    assert main(["example", "nope"]) == 2
    assert "unknown example" in capsys.readouterr().err
    # element options: only the examples that take them, and the element's own
    assert main(["example", "elastica", "--mesh", "8", "--option", "bending_strain=eq2"]) == 2
    assert "example 'elastica' takes no element options" in capsys.readouterr().err
    assert main(["example", "rollup", "--mesh", "8", "--option", "bending_strain=unit", "--quiet"]) == 2
    assert "bending_strain = 'unit' is not allowed; allowed: 'eq2', 'unit-edge'" in capsys.readouterr().err
    assert main(["example", "rollup", "--element", "ancf-tp", "--mesh", "4", "--option", "bending_strain=eq2",
                 "--quiet"]) == 2
    assert "has no option 'bending_strain'" in capsys.readouterr().err


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_interrupted_run_resumes_to_the_same_result(tmp_path, element):
    from flexplate.analysis.dynamic import rigid_velocity

    mesh = rectangle_triangles(2, pattern="/") if element.startswith("dkt") else rectangle_quads(2)
    model = Model(mesh, element, Section(Material(1.0e4, 0.3, 1.0), 0.01), "FFFF", "full")
    v0 = rigid_velocity(model, model.q0, [3.0, 1.0, 0.0], (0.1, 0.0, 0.0))
    s = DynamicSettings(dt=0.01, t_end=0.2)
    full = integrate(model, s, v0=v0)
    ck = tmp_path / "run.ckpt"

    class Stop(Exception):
        pass

    def stop_at(t):
        if t > 0.125:
            raise Stop

    model2 = Model(mesh, element, Section(Material(1.0e4, 0.3, 1.0), 0.01), "FFFF", "full")
    with pytest.raises(Stop):
        integrate(model2, s, v0=v0, checkpoint=ck, checkpoint_every=5, progress=stop_at)
    assert ck.exists()
    model3 = Model(mesh, element, Section(Material(1.0e4, 0.3, 1.0), 0.01), "FFFF", "full")
    resumed = integrate(model3, s, v0=v0, checkpoint=ck, checkpoint_every=5, resume=True)
    assert len(resumed.t) == len(full.t)
    np.testing.assert_allclose(resumed.q[-1], full.q[-1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(resumed.energy, full.energy, rtol=1e-13)
    assert not list(tmp_path.glob(".*tmp"))


def test_nan_during_a_run_names_the_element():
    """A state the kernel cannot evaluate stops with the time and the element named, not a
    NumPy traceback: here one node starts absurdly far away (the strain energy overflows)."""
    model = Model(rectangle_quads(2), "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "full")
    q0 = model.q0.copy()
    q0[8 * model.kernel.n_dofs_per_node] = 1e200  # x of the corner node 8
    with pytest.raises(DynamicsError, match=r"element 3 \(ancf-tp"):
        integrate(model, DynamicSettings(dt=0.01, t_end=0.02, max_cuts=1), q0=q0)
    # NaN appearing during the run (a load that turns NaN) stops at that step
    from flexplate.loads import NodalForce

    with pytest.raises(DynamicsError, match="t = 0.01"):
        integrate(model, DynamicSettings(dt=0.01, t_end=0.05, max_cuts=1), loads=[NodalForce(0, (0, 0, 1.0))],
                  load_factor=lambda t: np.nan if t > 0.015 else 1.0)


def test_singular_mass_is_a_clear_error():
    from flexplate.multibody import Multibody

    plate = Model(rectangle_quads(1), "ancf-tp", Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "full")

    class Massless(Multibody):
        def mass(self, q):
            return 0.0 * super().mass(q)

    with pytest.raises(DynamicsError, match="singular"):
        integrate(Massless(plate), DynamicSettings(dt=0.01, t_end=0.02))


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_campbell_diagram(element):
    r = dynamics.campbell(element, mesh=8 if element.startswith("ancf") else 16)  # CST in-plane: finer
    _assert_checks(r)
    s = r["series"]
    assert s["chordwise_coriolis"][-1] < s["chordwise"][-1] and s["flapwise"][-1] > 1.6 * s["flapwise"][0]
