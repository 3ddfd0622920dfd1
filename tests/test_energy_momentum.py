"""The energy-momentum scheme (``DynamicSettings(scheme="energy-momentum")``): the ANCF thin
plate's discrete gradient (``elements.ancf.gram``) against the element's own energy, force and
tangent, its invariants, and the scheme on free motions, joints, a driven hub and model files.
"""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.cli import main
from flexplate.elements.ancf import gram
from flexplate.elements.ancf.thin import ANCFThinPlate
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.rotations import expmap

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SEC = Section(Material(1.0e5, 0.3, 1.0), 0.05)


def _pair(curvature, seed=0, size=0.1):
    rng = np.random.default_rng(seed)
    el = ANCFThinPlate(rectangle_quads(2, 2, 1.0, 0.7), SEC, curvature=curvature)
    q0 = el.initial_coordinates() + 0.05 * rng.standard_normal(el.n_dofs)
    return el, q0, q0 + size * rng.standard_normal(el.n_dofs)


def _dg(el, q0, q1, tangent=False):
    f, K = el.discrete_gradient(q0, q1, tangent)
    return f, K


@pytest.mark.parametrize("curvature", ["eq39", "unit-normal"])
def test_the_gram_form_is_the_element_energy_and_force(curvature):
    el, q, _ = _pair(curvature)
    X = el.Phi @ el._vectors(q)[:, None]
    W, _ = gram.gram_energy(gram.gram(X), el.weights, el.D_membrane, el.D_bending, el.power)
    np.testing.assert_allclose(W.sum(1), el.strain_energy(q), rtol=1e-12)
    f, _ = _dg(el, q, q)
    fr = el.internal_force(q)
    assert np.abs(f - fr).max() <= 1e-12 * np.abs(fr).max()


@pytest.mark.parametrize("curvature", ["eq39", "unit-normal"])
def test_the_discrete_gradient_gives_the_energy_change_and_keeps_the_momenta(curvature):
    el, q0, q1 = _pair(curvature)
    f, _ = _dg(el, q0, q1)
    dV = el.strain_energy(q1) - el.strain_energy(q0)
    work = np.einsum("ni,ni->n", f, el.gather(q1 - q0))
    assert np.abs(work - dV).max() <= 1e-12 * np.abs(dV).max()
    # orthogonal to the rigid motions of the mean state: no net force on the positions (the slots
    # 0, 3, 6, 9 of a cell's 12 vectors), no net moment of all vector coordinates about any point
    F = f.reshape(-1, 12, 3)
    em = el._vectors(0.5 * (q0 + q1))
    assert np.abs(F[:, 0::3].sum(1)).max() <= 1e-12 * np.abs(F).max()
    assert np.abs(np.cross(em, F).sum(1)).max() <= 1e-12 * np.abs(F).max() * np.abs(em).max()


def test_the_discrete_gradient_is_frame_invariant():
    """Both states turned by Q and moved by t: the forces turn by Q."""
    el, q0, q1 = _pair("unit-normal", seed=3)
    Q, t = expmap(np.array([[0.4, -1.2, 2.0]]))[0], np.array([1.0, -2.0, 0.5])
    f, _ = _dg(el, q0, q1)
    g, _ = _dg(el, el.rigid_transform(q0, Q, t), el.rigid_transform(q1, Q, t))
    np.testing.assert_allclose(g.reshape(-1, 12, 3), f.reshape(-1, 12, 3) @ Q.T, atol=1e-12 * np.abs(f).max())


@pytest.mark.parametrize("curvature", ["eq39", "unit-normal"])
def test_the_discrete_gradient_tangent(curvature):
    """Half the tangent stiffness when the states coincide; the central differences of the
    discrete gradient in q1 otherwise, to the order of the step (the Gonzalez correction's own
    derivative is left out)."""
    el, q0, _ = _pair(curvature, seed=5)
    _, K = _dg(el, q0, q0, True)
    Kt = el.tangent(q0)
    assert np.abs(K - 0.5 * Kt).max() <= 1e-9 * np.abs(Kt).max()
    rng = np.random.default_rng(1)
    step, d = rng.standard_normal(el.n_dofs), 1e-7 * rng.standard_normal(el.n_dofs)
    errs = []
    for size in (0.02, 0.01):
        q1 = q0 + size * step
        _, K = _dg(el, q0, q1, True)
        fd = (_dg(el, q0, q1 + d)[0] - _dg(el, q0, q1 - d)[0]) / 2
        errs.append(np.abs(fd - np.einsum("nij,nj->ni", K, el.gather(d))).max() / np.abs(fd).max())
    assert errs[0] < 2e-2 and errs[0] / errs[1] > 1.8, errs  # of the order of the step (or faster)


def _thrown(n=2, E=1.0e5):
    from flexplate.system import rigid_velocity

    mesh = rectangle_quads(n, n, 1.0, 1.0)
    m = Model(mesh, "ancf-tp", Section(Material(E, 0.3, 1.0), 0.02), "FFFF", "full")
    v0 = rigid_velocity(m, m.q0, (0.5, 2.0, 3.0), (0.2, -0.1, 0.3), origin=mesh.points.mean(axis=0)).reshape(-1, 9)
    X = mesh.points
    v0[:, 2] += (2 * X[:, 0] - 1) * (2 * X[:, 1] - 1)
    return m, v0.ravel()


def _drift(res):
    E, P, L = res.energy, np.array(res.momentum), np.array(res.angular_momentum)
    return (np.abs(E - E[0]).max() / E[0], np.abs(P - P[0]).max() / np.linalg.norm(P[0]),
            np.abs(L - L[0]).max() / np.linalg.norm(L[0]))


@pytest.mark.slow
def test_a_free_plate_keeps_energy_and_momenta_where_generalized_alpha_drifts():
    m, v0 = _thrown()
    em = integrate(m, DynamicSettings(dt=0.01, t_end=3.0, scheme="energy-momentum", tol=1e-11), v0=v0)
    dE, dP, dL = _drift(em)
    assert dE < 1e-9 and dP < 1e-10 and dL < 1e-9, (dE, dP, dL)
    assert max(em.strain) > 0.01 * em.kinetic[0]  # it deforms while it tumbles
    ga = integrate(m, DynamicSettings(dt=0.01, t_end=3.0, rho_inf=1.0, tol=1e-11, energy_step_tol=1.0), v0=v0)
    gE, gP, gL = _drift(ga)
    assert gE > 1e3 * dE and gL > 1e3 * dL and gP < 1e-10


@pytest.mark.slow
def test_ten_thousand_steps_keep_energy_and_momenta():
    """10^4 steps at the Newton tolerance 1e-12: energy and both momenta within 1e-10 of their
    initial values (the issue's bound; measured 1.3e-11, 2.3e-14, 7.0e-13). Before Newton iterated
    on the step's increment (em_step._Iterate) the angular momentum walked off by 4.7e-10: the
    plate flies 37 m in the 100 s, and velocities formed from stored positions lost their digits."""
    m, v0 = _thrown()
    em = integrate(m, DynamicSettings(dt=0.01, t_end=100.0, scheme="energy-momentum", tol=1e-12), v0=v0)
    assert len(em.t) == 10001
    dE, dP, dL = _drift(em)
    assert dE <= 1e-10 and dP <= 1e-10 and dL <= 1e-10, (dE, dP, dL)


def test_the_momenta_do_not_depend_on_where_the_plate_flies():
    """The thrown plate started 37 m from the origin (along its flight, so that its angular momentum
    about the origin is the same): its momenta are kept as at the origin. Velocities formed from
    the stored positions, ``2 (q1 - q) / h - v``, lost ``eps |q| / (h |v|)`` a step there (the
    angular momentum drifted 1.9e-10 in 300 steps against 2.5e-13 at the origin)."""
    m, v0 = _thrown()
    drifts = []
    for s in (0.0, 37.0):
        q0 = m.q0.copy().reshape(-1, 9)
        q0[:, :3] += s * np.array([0.2, -0.1, 0.3]) / np.linalg.norm([0.2, -0.1, 0.3])
        r = integrate(m, DynamicSettings(dt=0.01, t_end=1.0, scheme="energy-momentum", tol=1e-12),
                      q0=q0.ravel(), v0=v0)
        drifts.append(_drift(r))
    for dE, dP, dL in drifts:
        assert dE <= 1e-11 and dP <= 1e-12 and dL <= 1e-12, drifts


@pytest.mark.slow
def test_the_period_error_is_second_order_in_dt():
    """A cantilever strip's small first bending vibration: the period against the modal one,
    at two steps (the midpoint rule's phase error ~ (omega dt)^2 / 12)."""
    from flexplate.analysis.modal import ModalSettings, modal

    mesh = rectangle_quads(8, 1, 1.0, 0.1)
    sec = Section(Material(1.0e5, 0.0, 1.0), 0.01)
    m = Model(mesh, "ancf-tp", sec, "CFFF", "full")
    mode = modal(m, ModalSettings(n_modes=1, kind="transverse"))
    w, shape = mode.omega[0], mode.shapes[:, 0]
    T = 2 * np.pi / w
    v0 = 1e-4 * w * shape / np.abs(shape).max()  # a tip amplitude 1e-4 m (0.01 h): linear
    tip = mesh.node_set("x1")[0] * 9 + 2
    errs = []
    for n in (20, 40):
        r = integrate(m, DynamicSettings(dt=T / n, t_end=3 * T, scheme="energy-momentum", tol=1e-12), v0=v0)
        z = np.array([q[tip] for q in r.q]) - m.q0[tip]
        t = np.array(r.t)
        up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0))[0]  # upward zero crossings, interpolated
        tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
        errs.append(abs((tc[1] - tc[0]) / T - 1))
    order = np.log2(errs[0] / errs[1])
    assert 1.8 < order < 2.2, (errs, order)
    # the midpoint rule turns omega into 2 / dt atan(omega dt / 2): T_h / T - 1 = x / atan(x) - 1, x = omega dt / 2
    x = w * T / 40 / 2
    assert errs[1] == pytest.approx(x / np.arctan(x) - 1, rel=0.05)


def test_resume_gives_the_uninterrupted_run(tmp_path):
    m, v0 = _thrown()
    s = DynamicSettings(dt=0.01, t_end=0.4, scheme="energy-momentum")
    full = integrate(m, s, v0=v0)
    ck = tmp_path / "em.ckpt"
    part = DynamicSettings(dt=0.01, t_end=0.2, scheme="energy-momentum")
    integrate(m, part, v0=v0, checkpoint=ck, checkpoint_every=10)
    res = integrate(m, s, v0=v0, checkpoint=ck, checkpoint_every=10, resume=True)
    np.testing.assert_allclose(res.q[-1], full.q[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.energy, full.energy, rtol=1e-12)


def test_an_element_without_a_discrete_gradient_is_refused():
    m = Model(rectangle_triangles(2, pattern="diamond"), "dkt-batoz", SEC, "FFFF", "full")
    with pytest.raises(InputError, match=r"'dkt-batoz' does not provide DiscreteGradient \(the energy-momentum "
                                         r"scheme\); allowed: .*ancf-tp"):
        integrate(m, DynamicSettings(dt=0.01, t_end=0.02, scheme="energy-momentum"))
    with pytest.raises(InputError, match="scheme = 'midpoint' is not allowed; allowed: generalized-alpha, "
                                         "energy-momentum"):
        DynamicSettings(dt=0.01, t_end=0.02, scheme="midpoint")


def _model_file(tmp_path, name, t_end, **edits):
    text = (EXAMPLES / name).read_text()
    text = re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}", text, count=1, flags=re.M)
    for old, new in edits.items():
        text = re.sub(old, new, text, count=1, flags=re.M)
    path = tmp_path / Path(name).name
    path.write_text(text)
    return path


@pytest.mark.slow
def test_free_hub_with_joints_keeps_its_energy_over_four_times_its_t_end(tmp_path, capsys):
    """examples/multibody/free_hub.toml (a hub on a revolute joint, a strip welded to it, no loads)
    by the energy-momentum scheme to 4 s: the joints' rows are quadratic, their forces workless."""
    path = _model_file(tmp_path, "multibody/free_hub.toml", 4.0, **{r"^rho_inf\s*=.*$": 'scheme = "energy-momentum"'})
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    assert "dynamic (energy-momentum), 400 steps" in capsys.readouterr().out
    doc = json.loads((tmp_path / "out" / "free_hub.json").read_text())
    assert doc["settings"]["scheme"] == "energy-momentum"
    assert doc["energy"]["max_drift"] <= 1e-7 * doc["energy"]["initial"]  # at the default tol 1e-9
    assert doc["energy"]["initial"] > 0.1
    # no moment acts about the joint's axis (vertical, through the hub's centre a): its angular
    # momentum L_o - a x p is conserved; L_o about the origin swings with the reaction's momentum p
    rows = list(csv.DictReader(open(tmp_path / "out" / "free_hub.csv")))
    Lo, px, py = (np.array([float(r[k]) for r in rows]) for k in ("Lz", "px", "py"))
    La = Lo - (-0.1 * py - 0.05 * px)
    assert np.abs(La - La[0]).max() <= 2e-8 * abs(La[0])
    assert np.abs(Lo - Lo[0]).max() >= 1e-4 * abs(Lo[0])


@pytest.mark.slow
def test_the_driven_hub_runs_undamped_to_four_times_its_t_end(tmp_path):
    """examples/multibody/hub.toml without numerical dissipation: generalized-alpha at rho_inf = 1
    stalls after ~8 s (docs/dynamics.md#long-runs); the energy-momentum scheme runs it to 32 s,
    its balance closed to 1e-5 of the spin's energy."""
    path = _model_file(tmp_path, "multibody/hub.toml", 32.0, **{r"^rho_inf\s*=.*$": 'scheme = "energy-momentum"'})
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "out" / "hub.json").read_text())
    assert doc["status"] == "completed" and doc["energy"]["created_max"] < 1e-5
    # the spin's kinetic energy 1/2 (I_hub + I_strip) Omega^2 with I_strip = m L^2 / 3 (thin strip about its root)
    I = 0.1 + 1.0 * 0.1 * 0.01 * 1.0**2 / 3 + 1.0 * 0.1 * 0.01 * 0.1**2 / 3
    assert doc["energy"]["kinetic_final"] == pytest.approx(0.5 * I * 9.0, rel=2e-3)


def test_model_file_scheme_errors_are_one_line(tmp_path, capsys):
    path = _model_file(tmp_path, "pendulum.toml", 0.05, **{r"^rho_inf\s*=.*$": 'rho_inf = 1.0\nscheme = "energy-momentum"'})
    assert main(["run", str(path), "--out", str(tmp_path / "o1")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "rho_inf applies to scheme = 'generalized-alpha' only" in err
    assert re.search(r"pendulum\.toml:\d+: analysis\[0\]\.rho_inf", err)
    path = _model_file(tmp_path, "pendulum.toml", 0.05, **{r"^rho_inf\s*=.*$": 'scheme = "energy-momentum"',
                                                           r'^element\s*=.*$': 'element = "dkt-batoz"'})
    assert main(["run", str(path), "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'energy-momentum' is not allowed for element 'dkt-batoz'" in err


def test_the_flying_plate_model_file(tmp_path):
    """examples/flying-plate.toml to 1 s: its energy and momenta (the CSV's columns) constant to
    the Newton tolerance, the same motion as ``flexplate example flying-plate``'s first run."""
    import csv

    from flexplate.examples.flying import _thrown as thrown

    path = _model_file(tmp_path, "flying-plate.toml", 1.0)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    rows = list(csv.DictReader((tmp_path / "out" / "flight.csv").open()))
    E = np.array([float(r["energy"]) for r in rows])
    P = np.array([[float(r[k]) for k in ("px", "py", "pz")] for r in rows])
    L = np.array([[float(r[k]) for k in ("Lx", "Ly", "Lz")] for r in rows])
    assert len(rows) == 101 and np.abs(E / E[0] - 1).max() < 1e-10
    assert np.abs(P - P[0]).max() < 1e-10 * np.linalg.norm(P[0]) and np.abs(L - L[0]).max() < 1e-10 * np.linalg.norm(L[0])
    model, v0 = thrown("ancf-tp", 4)
    M = model.mass()
    assert E[0] == pytest.approx(0.5 * v0 @ (M @ v0), rel=1e-12)  # the example's initial velocity


@pytest.mark.parametrize("noise, converges", [(5e-5, False), (1e-13, True)])
def test_a_step_stalled_above_the_round_off_floor_is_not_taken(noise, converges):
    """A residual that stops falling counts as round-off only below 100 x tol (em_step._FLOOR_TOLS).
    The step's force is given a noise of ``noise`` times the step's scale, fresh at every call: at
    5e-5 the residual stalls there (three iterations within a factor of two, below
    generalized-alpha's 1e-4), and the step must be refused (it would create that energy; the
    earlier floor took such steps on the pendulum until its balance left energy_tol); at 1e-13
    the step is taken."""
    from flexplate.analysis.em_step import em_step
    from flexplate.system import PlateSystem, rigid_velocity

    m = Model(rectangle_quads(2), "ancf-tp", Section(Material(1.0e5, 0.3, 1.0), 0.01), "FFFF", "full")
    sysm, h = PlateSystem(m), 0.01
    red = sysm.reduction
    v = rigid_velocity(m, m.q0, (0.3, 1.0, 0.2))
    scale = np.linalg.norm(red.vector(sysm.mass(m.q0) @ v)) / h
    rng = np.random.default_rng(0)
    clean = sysm.mean_forces

    def noisy(*args, **kw):
        f, S = clean(*args, **kw)
        return f + noise * scale * rng.standard_normal(f.shape) / np.sqrt(f.size), S

    sysm.mean_forces = noisy
    out = em_step(sysm, red, lambda *a: None, m.q0.copy(), v, np.zeros_like(v), 0.0, h,
                  DynamicSettings(dt=h, t_end=h, scheme="energy-momentum"))
    assert (out is not None) == converges
