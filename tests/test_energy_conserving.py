"""The energy-conserving scheme (``DynamicSettings(scheme="energy-conserving")``,
``analysis.ec_step``): its identities on random states of the DKT (configuration-dependent mass),
the flying DKT plate against undamped generalized-alpha, a cantilever's period against its modal
one, ancf-tp against the energy-momentum scheme, the model-file key and the refusals, and the
docs block (docs/dynamics.md#the-energy-conserving-scheme-for-the-dkt).
"""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from flexplate.analysis import ec_step
from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.cli import main
from flexplate.errors import InputError
from flexplate.examples.flying import _thrown
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.model import Model
from flexplate.system import PlateSystem

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_docs_figures import ROOT, _bench, _block  # noqa: E402

EXAMPLES = ROOT / "examples"


def _drifts(res):
    E, P, L = res.energy, np.array(res.momentum), np.array(res.angular_momentum)
    return (float(np.abs(E - E[0]).max() / E[0]), float(np.linalg.norm(P - P[0], axis=1).max() / np.linalg.norm(P[0])),
            float(np.linalg.norm(L - L[0], axis=1).max() / np.linalg.norm(L[0])))


def _random_step(seed=0, h=0.01, gravity=None):
    """A DKT plate in a random deformed, rotated state ``q0`` (rotation coordinates not zero), a
    random velocity and a random end ``q1`` of a step of length h (no solve: any iterate)."""
    rng = np.random.default_rng(seed)
    m = Model(rectangle_triangles(2, pattern="diamond"), "dkt-batoz", Section(Material(1.0e5, 0.3, 1.0), 0.02),
              "FFFF", "full")
    sysm = PlateSystem(m, gravity=gravity)
    q0 = m.q0 + 0.05 * rng.standard_normal(m.q0.size)
    v0 = rng.standard_normal(m.q0.size)
    q1 = q0 + h * (v0 + 0.3 * rng.standard_normal(m.q0.size))
    return sysm, q0, v0, q1


def _energy(sysm, q, v):
    return 0.5 * v @ (sysm.mass(q) @ v) + sysm.strain_energy(q) + sysm.gravity_potential(q)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_discrete_convective_term_on_random_states(seed):
    """``dq . g = D``, and ``D`` is what the kinetic energy changes beyond ``vbar^T Mbar dv``
    (computed from ``v^T M(q) v / 2`` at both ends); ``g0`` is a consistent midpoint force:
    ``D - dq . g0`` falls as h^3 (the step shrunk at a fixed mean velocity)."""
    sysm, q0, v0, q1 = _random_step(seed)
    start = ec_step.StepEnds(sysm, q0, v0)
    h = 0.01
    g, g0, D = ec_step.discrete_convective(sysm, start, q1, h)
    v1 = 2 * (q1 - q0) / h - v0
    M0, M1 = sysm.mass(q0), sysm.mass(q1)
    T_change = 0.5 * v1 @ (M1 @ v1) - 0.5 * v0 @ (M0 @ v0)
    vbar, Mbar = 0.5 * (v0 + v1), 0.5 * (M0 + M1)
    assert abs(D) > 1e-6 * abs(T_change) and abs(D) > 0
    assert D == pytest.approx(T_change - vbar @ (Mbar @ (v1 - v0)), rel=1e-9)
    assert (q1 - q0) @ g == pytest.approx(D, rel=1e-10)
    # consistency: a step of the smooth motion q(t) = q0 + t v + t^2 a / 2 at two lengths
    a = np.random.default_rng(seed + 10).standard_normal(q0.size)
    errs = []
    for hh in (0.02, 0.01):
        qe = q0 + hh * v0 + 0.5 * hh * hh * a
        _, g0h, Dh = ec_step.discrete_convective(sysm, start, qe, hh)
        errs.append(abs(Dh - (qe - q0) @ g0h))
    assert 6.0 < errs[0] / errs[1] < 10.0, errs


@pytest.mark.parametrize("gravity", [None, (0.3, -1.0, -9.81)])
def test_any_iterate_changes_energy_and_momentum_by_its_residual(gravity):
    """Free of loads, every iterate q1 of a step (converged or not) satisfies
    ``E1 - E0 = dq . r`` and ``p1 - p0 = h t^T r + h m g`` (r: the step's residual on all coordinates,
    t: the translations): a converged step keeps the energy and the linear momentum. Energies from
    the element's ``v^T M v / 2``, strain energy and gravity potential, independently of the step."""
    sysm, q0, v0, q1 = _random_step(3, gravity=gravity)
    h = 0.01
    start = ec_step.StepEnds(sysm, q0, v0)
    it = ec_step._Iterate(sysm, sysm.reduction, lambda *a: None, start, 0.0, h, q1, None, False)
    v1 = it.v1
    dE = _energy(sysm, q1, v1) - _energy(sysm, q0, v0)
    assert abs(dE) > 1e-3  # an iterate far from the root: the identity is not trivially zero
    assert (q1 - q0) @ it.r_full == pytest.approx(dE, rel=1e-9)
    U = np.array([sysm.el.rigid_rates(q0, np.zeros(3), e) for e in np.eye(3)])
    p = lambda q, v: U @ (sysm.mass(q) @ v)  # noqa: E731
    mass = U[0] @ (sysm.mass(q0) @ U[0])
    weight = np.zeros(3) if gravity is None else mass * np.asarray(gravity)
    np.testing.assert_allclose(p(q1, v1) - p(q0, v0), h * (U @ it.r_full) + h * weight, rtol=1e-9,
                               atol=1e-12 * np.abs(p(q0, v0)).max())


def test_the_flying_dkt_plate_short():
    """50 steps of the flying DKT plate (2 x 2 diamond cells): energy and linear momentum to the
    Newton tolerance, where generalized-alpha rho_inf = 1 drifts."""
    m, v0 = _thrown("dkt-batoz", 2)
    ec = integrate(m, DynamicSettings(dt=0.01, t_end=0.5, scheme="energy-conserving", tol=1e-12), v0=v0)
    ga = integrate(m, DynamicSettings(dt=0.01, t_end=0.5, rho_inf=1.0, tol=1e-12, energy_step_tol=1.0), v0=v0)
    dE, dP, _ = _drifts(ec)
    assert dE <= 1e-9 and dP <= 1e-10
    assert _drifts(ga)[0] >= 100 * dE
    assert max(ec.strain) > 0.01 * ec.kinetic[0]  # it deforms


@pytest.mark.slow
def test_the_flying_dkt_plate():
    """The flying plate with dkt-batoz (4 x 4 diamond cells) thrown tumbling at large deformation,
    200 steps: energy drift <= 1e-9 and linear momentum <= 1e-10 (generalized-alpha's energy drift
    at least 100 times larger); the angular momentum's drift falls ~4x when dt halves (O(dt^2))."""
    fd = _bench("flying_dkt")
    ec, _ = fd.run("energy-conserving", 0.01, 2.0)
    ga, _ = fd.run("generalized-alpha", 0.01, 2.0)
    d, g = fd.drifts(ec), fd.drifts(ga)
    assert d["energy_drift"] <= 1e-9 and d["linear_momentum_drift"] <= 1e-10, d
    assert g["energy_drift"] >= 100 * d["energy_drift"], (d, g)
    assert max(ec.strain) > 0.05 * ec.kinetic[0]
    half, _ = fd.run("energy-conserving", 0.005, 2.0)
    ratio = d["angular_momentum_drift"] / fd.drifts(half)["angular_momentum_drift"]
    assert 3.0 < ratio < 5.5, ratio


@pytest.mark.slow
def test_the_dkt_cantilevers_period_is_second_order_in_dt():
    """A DKT cantilever strip's small first bending vibration: its period against the linear
    modal one at dt = T/20 and T/40 (the midpoint rule's phase error ~ (omega dt)^2 / 12)."""
    from flexplate.analysis.modal import ModalSettings, modal

    mesh = rectangle_triangles(8, 1, 1.0, 0.1)
    m = Model(mesh, "dkt-batoz", Section(Material(1.0e5, 0.0, 1.0), 0.01), "CFFF", "full")
    mode = modal(m, ModalSettings(n_modes=1, kind="transverse"))
    w, shape = mode.omega[0], mode.shapes[:, 0]
    T = 2 * np.pi / w
    v0 = 1e-4 * w * shape / np.abs(shape).max()
    tip = mesh.node_set("x1")[0] * 6 + 2
    errs = []
    for n in (20, 40):
        r = integrate(m, DynamicSettings(dt=T / n, t_end=3 * T, scheme="energy-conserving", tol=1e-12), v0=v0)
        z = np.array([q[tip] for q in r.q]) - m.q0[tip]
        t = np.array(r.t)
        up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0))[0]
        tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
        errs.append(abs((tc[1] - tc[0]) / T - 1))
    order = np.log2(errs[0] / errs[1])
    assert 1.8 < order < 2.2, (errs, order)
    x = w * T / 40 / 2
    assert errs[1] == pytest.approx(x / np.arctan(x) - 1, rel=0.1)


def test_ancf_tp_conserves_energy_like_the_energy_momentum_scheme():
    """For ancf-tp (constant mass) the scheme is Gonzalez's coordinate discrete gradient: the
    energy of the flying plate (2 x 2 cells, 100 steps) to the Newton tolerance, as the
    energy-momentum scheme keeps it, and the same motion to O(dt^2)."""
    m, v0 = _thrown("ancf-tp", 2)
    ec = integrate(m, DynamicSettings(dt=0.01, t_end=1.0, scheme="energy-conserving", tol=1e-12), v0=v0)
    em = integrate(m, DynamicSettings(dt=0.01, t_end=1.0, scheme="energy-momentum", tol=1e-12), v0=v0)
    dE, dP, dL = _drifts(ec)
    assert dE <= 1e-9 and _drifts(em)[0] <= 1e-9 and dP <= 1e-10
    assert dL < 1e-2  # O(dt^2) only (the energy-momentum scheme keeps it to the tolerance)
    # both second order in dt: their positions agree to a small fraction of the motion
    assert np.abs(ec.q[-1] - em.q[-1]).max() < 0.02 * np.abs(em.q[-1] - em.q[0]).max()


def test_the_settings_and_the_refusals_are_one_line():
    with pytest.raises(InputError, match="scheme = 'midpoint' is not allowed; allowed: generalized-alpha, "
                                         "energy-momentum, energy-conserving"):
        DynamicSettings(dt=0.01, t_end=0.02, scheme="midpoint")
    m = Model(rectangle_triangles(2, pattern="diamond"), "dkt-spacar", Section(Material(1.0e5, 0.3, 1.0), 0.02),
              "FFFF", "full")
    with pytest.raises(InputError, match=r"^element 'dkt-spacar' does not provide DiscreteGradient \(the "
                                         r"energy-momentum scheme\); allowed: .*ancf-tp.*, or scheme = "
                                         r"'energy-conserving' \(every element[^\n]*$"):
        integrate(m, DynamicSettings(dt=0.01, t_end=0.02, scheme="energy-momentum"))


def _model_file(tmp_path, name, edits, t_end=None):
    text = (EXAMPLES / name).read_text()
    if t_end is not None:
        text = re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}", text, count=1, flags=re.M)
    for old, new in edits.items():
        assert re.search(old, text, flags=re.M), old
        text = re.sub(old, new, text, count=1, flags=re.M)
    path = tmp_path / Path(name).name
    path.write_text(text)
    return path


def test_the_model_file_key(tmp_path, capsys):
    """examples/flying-plate.toml with dkt-batoz and scheme = "energy-conserving" to 0.2 s: the run
    says so, its energy constant to the tolerance; the key's bad values and the refusals in one
    line with exit status 2."""
    edits = {r'^element\s*=.*$': 'element = "dkt-batoz"', r'^scheme\s*=.*$': 'scheme = "energy-conserving"'}
    path = _model_file(tmp_path, "flying-plate.toml", edits, 0.2)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    assert "dynamic (energy-conserving), 20 steps" in capsys.readouterr().out
    doc = json.loads((tmp_path / "out" / "flight.json").read_text())
    assert doc["settings"]["scheme"] == "energy-conserving"
    assert doc["energy"]["max_drift"] <= 1e-9 * doc["energy"]["initial"]
    bad = _model_file(tmp_path, "flying-plate.toml", {r'^scheme\s*=.*$': 'scheme = "conserving"'}, 0.2)
    assert main(["run", str(bad), "--out", str(tmp_path / "o1")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and re.search(r"flying-plate\.toml:\d+: analysis\[0\]\.scheme", err)
    assert "energy-conserving" in err
    em = _model_file(tmp_path, "flying-plate.toml", {r'^element\s*=.*$': 'element = "dkt-batoz"'}, 0.2)
    assert main(["run", str(em), "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'energy-momentum' is not allowed for element 'dkt-batoz'" in err
    assert "'energy-conserving'" in err


def test_the_flying_dkt_block_in_the_docs_is_the_benchmark():
    """docs/dynamics.md#the-energy-conserving-scheme-for-the-dkt: the table is bench/flying_dkt.py's
    of bench/flying_dkt.json, whose figures meet the scheme's claims."""
    fd = _bench("flying_dkt")
    data = json.loads((ROOT / "bench" / "flying_dkt.json").read_text())
    assert _block("dynamics.md", "flying-dkt") == fd.table(data)
    rows = {(r["scheme"], r["dt"]): r for r in data["rows"]}
    ec, ga = rows[("energy-conserving", 0.01)], rows[("generalized-alpha", 0.01)]
    assert ec["energy_drift"] <= 1e-9 and ec["linear_momentum_drift"] <= 1e-10
    assert ga["energy_drift"] >= 100 * ec["energy_drift"]
    ratio = ec["angular_momentum_drift"] / rows[("energy-conserving", 0.005)]["angular_momentum_drift"]
    assert 3.0 < ratio < 5.5


@pytest.mark.slow
def test_the_flying_dkt_benchmark_matches_the_code():
    """The JSON's energy-conserving row at dt = 0.01 s re-run: the angular momentum's drift (the
    scheme's O(dt^2) error, not round-off) and the largest strain energy to 1e-6; energy and
    linear momentum within their bounds."""
    fd = _bench("flying_dkt")
    data = json.loads((ROOT / "bench" / "flying_dkt.json").read_text())
    rec = next(r for r in data["rows"] if r["scheme"] == "energy-conserving" and r["dt"] == 0.01)
    res, _ = fd.run("energy-conserving", 0.01, data["t_end"])
    got = fd.drifts(res)
    assert got["angular_momentum_drift"] == pytest.approx(rec["angular_momentum_drift"], rel=1e-6)
    assert max(res.strain) / res.kinetic[0] == pytest.approx(rec["strain_over_kinetic"], rel=1e-6)
    assert got["energy_drift"] <= 1e-9 and got["linear_momentum_drift"] <= 1e-10


def test_the_pinned_dkt_pendulum_under_gravity(tmp_path, capsys):
    """examples/pendulum.toml with dkt-batoz (a corner pinned: its reaction works nothing) under
    gravity to 0.6 s: the energy balance closes to 1e-9 of the potential released, where
    generalized-alpha rho_inf = 1 leaves 1e-3 (gravity is in V: the DKT's potential depends on
    its rotations through the mass)."""
    out = {}
    for scheme, edit in (("energy-conserving", 'scheme = "energy-conserving"'), ("generalized-alpha", "rho_inf = 1.0")):
        path = _model_file(tmp_path, "pendulum.toml", {r'^element\s*=.*$': 'element = "dkt-batoz"',
                                                       r"^rho_inf\s*=.*$": edit,
                                                       r"^output\s*=.*$": 'output = ["json"]'}, 0.6)
        assert main(["run", str(path), "--out", str(tmp_path / scheme), "--quiet"]) == 0
        out[scheme] = json.loads((tmp_path / scheme / "pendulum.json").read_text())["energy"]
    capsys.readouterr()
    ec, ga = out["energy-conserving"], out["generalized-alpha"]
    assert ec["gravity_released"] > 0.05  # it swings (0.069 J of 0.5 m g L)
    assert abs(ec["balance"]) <= 1e-9 and abs(ga["balance"]) >= 100 * abs(ec["balance"]) + 1e-4


def test_a_thrown_dkt_plate_falls_with_its_weights_impulse():
    """The flying DKT plate under gravity g (30 steps of 0.01 s): the linear momentum grows by
    ``m g t`` exactly (the correction has no translation rows), the energy with its potential
    is kept."""
    m, v0 = _thrown("dkt-batoz", 2)
    g = np.array([0.5, -2.0, -9.81])
    r = integrate(m, DynamicSettings(dt=0.01, t_end=0.3, scheme="energy-conserving", tol=1e-12), v0=v0,
                  gravity=tuple(g))
    mass = 1.0 * 0.02 * 1.0 * 1.0  # rho h a b
    P = np.array(r.momentum)
    np.testing.assert_allclose(P - P[0], mass * np.outer(r.t, g), rtol=0, atol=1e-10 * mass * 9.81 * 0.3 * 10)
    E = r.energy
    assert np.abs(E - E[0]).max() <= 1e-9 * (abs(r.gravity[-1] - r.gravity[0]) + r.kinetic[0])
    assert r.gravity[-1] < r.gravity[0] - 0.01  # it has fallen


def test_resume_gives_the_uninterrupted_run(tmp_path):
    m, v0 = _thrown("dkt-batoz", 2)
    s = DynamicSettings(dt=0.01, t_end=0.2, scheme="energy-conserving")
    full = integrate(m, s, v0=v0)
    ck = tmp_path / "ec.ckpt"
    integrate(m, DynamicSettings(dt=0.01, t_end=0.1, scheme="energy-conserving"), v0=v0, checkpoint=ck,
              checkpoint_every=5)
    res = integrate(m, s, v0=v0, checkpoint=ck, checkpoint_every=5, resume=True)
    np.testing.assert_allclose(res.q[-1], full.q[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.energy, full.energy, rtol=1e-12)


def test_a_pure_translation_takes_the_guard():
    """A DKT plate thrown without rotation or deformation: ``dq . w = 0`` (both numerators
    vanish), the step is the trapezoidal one and the plate moves rigidly at its velocity."""
    from flexplate.system import rigid_velocity

    m = Model(rectangle_triangles(2, pattern="diamond"), "dkt-batoz", Section(Material(1.0e5, 0.3, 1.0), 0.02),
              "FFFF", "full")
    v0 = rigid_velocity(m, m.q0, np.zeros(3), (0.3, -0.2, 0.5))
    r = integrate(m, DynamicSettings(dt=0.05, t_end=0.5, scheme="energy-conserving"), v0=v0)
    np.testing.assert_allclose(r.q[-1], m.q0 + 0.5 * v0, rtol=0, atol=1e-13)
    assert np.abs(r.energy - r.energy[0]).max() <= 1e-13 * r.energy[0] and max(r.strain) <= 1e-20  # round-off
