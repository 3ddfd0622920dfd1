"""The energy-conserving scheme with rigid bodies and joints (``analysis.ec_step``, its joints
paragraph): the discrete gradient of the constraints on random states, a DKT strip on a free hub
under gravity (revolute and fixed joints) against generalized-alpha, a DKT plate welded to a free
body thrown tumbling (both systems from bench/ec_joints.py), the model-file key on
examples/multibody/free_hub.toml and the docs block (docs/dynamics.md#with-rigid-bodies-and-joints).
"""

import json
import re

import numpy as np
import pytest
from test_docs_figures import ROOT, _bench, _block

from flexplate.analysis import ec_step
from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.cli import main

EC = _bench("ec_joints")
_hub, _thrown = EC.hub, EC.thrown


def _example(tmp_path, name: str, edits, drop_loads: bool = False):
    """examples/multibody/<name> with the regular-expression ``edits`` (each must match), without
    its [[load]] tables if asked, written to ``tmp_path``."""
    text = (ROOT / "examples" / "multibody" / name).read_text()
    if drop_loads:
        text = text[: text.index("[[load]]")] + text[text.index("[[analysis]]"):]
    for old, new in edits:
        assert re.search(old, text, flags=re.M), old
        text = re.sub(old, new, text, count=1, flags=re.M)
    path = tmp_path / name
    path.write_text(text)
    return path


def _drift(x, scale):
    x = np.asarray(x)
    return float(np.abs(x - x[0]).max() / scale)


def test_the_constraints_discrete_gradient_on_random_states():
    """``Gt (q1 - q0) = Phi(q1) - Phi(q0)`` on any pair of states (the rows of the triads of the
    welded nodes included, where ``G(q_mid)`` alone misses it), and ``Gt - G(q_mid)`` is of second
    order in the step (a consistent midpoint Jacobian): a quarter when ``q1 - q0`` is halved."""
    mb, _ = _hub()
    rng = np.random.default_rng(4)
    q0 = mb.q0 + 0.1 * rng.standard_normal(mb.n)
    start = ec_step.StepEnds(mb, q0, np.zeros(mb.n))
    dq = 0.2 * rng.standard_normal(mb.n)
    gaps = []
    for s in (1.0, 0.5):
        q1 = q0 + s * dq
        con1 = mb.constraints(q1, 0.0)
        Gt, _ = ec_step.discrete_constraint_gradient(mb, start, q1, con1, 0.0, 0.01)
        jump = con1[0] - start.Phi
        np.testing.assert_allclose(Gt @ (q1 - q0), jump, rtol=0, atol=1e-13 * np.abs(jump).max())
        Gm = mb.constraints(0.5 * (q0 + q1), 0.005)[1]
        miss = np.abs(Gm @ (q1 - q0) - jump)
        m_q = mb.quadratic_rows()
        assert miss[:m_q].max() <= 1e-13 * np.abs(jump).max()  # the quadratic rows: exact at q_mid
        assert miss[m_q:].max() > 1e-4 * np.abs(jump).max()  # the triads' rows: not
        gaps.append(abs(Gt - Gm).max())
    assert gaps[1] / gaps[0] == pytest.approx(0.25, abs=0.03)


def test_a_dkt_strip_on_a_free_hub_keeps_its_energy():
    """The hub under gravity (no moment about the joint's axis, no work of the joints): the
    energy is kept to the Newton tolerance (it follows ``tol``), generalized-alpha with rho_inf = 1
    drifts by the trapezoidal rule's O(dt^2); the joints hold."""
    mb, v0 = _hub()
    runs = {}
    for name, s in (("ec", DynamicSettings(dt=0.02, t_end=0.4, scheme="energy-conserving", tol=1e-9)),
                    ("ec-loose", DynamicSettings(dt=0.02, t_end=0.4, scheme="energy-conserving", tol=1e-6)),
                    ("alpha", DynamicSettings(dt=0.02, t_end=0.4, rho_inf=1.0))):
        mb, v0 = _hub()
        r = integrate(mb, s, v0=v0)
        runs[name] = (_drift(r.energy, r.energy_scale), r, mb)
    ec, r, mb = runs["ec"]
    assert max(r.strain) > 1e-3 * r.energy_scale  # the strip swings: a real elastic motion
    assert ec <= 2e-9
    assert runs["ec-loose"][0] >= 100 * ec  # the error is Newton's, not the scheme's
    assert runs["alpha"][0] >= 1e-6
    assert np.abs(mb.constraints(r.q[-1], r.t[-1])[0]).max() <= 1e-10


def test_a_dkt_plate_welded_to_a_free_body_keeps_energy_and_linear_momentum():
    """Thrown tumbling, free of loads: energy and linear momentum kept to the Newton tolerance
    (at tol = 1e-11: 3.6e-12 and 1.8e-11 of their scales; 3.1e-10 and 3.6e-9 at the default
    1e-9), the angular momentum to O(dt^2) (the DKT's scheme), the weld to round-off."""
    mb, v0 = _thrown()
    r = integrate(mb, DynamicSettings(dt=0.01, t_end=0.3, scheme="energy-conserving", tol=1e-11), v0=v0)
    P, L = np.array(r.momentum), np.array(r.angular_momentum)
    assert max(r.strain) > 1e-5 * r.energy_scale
    assert _drift(r.energy, r.energy_scale) <= 1e-10
    assert np.abs(P - P[0]).max() <= 1e-10 * np.linalg.norm(P[0])
    assert np.abs(L - L[0]).max() <= 1e-3 * np.linalg.norm(L[0])
    assert np.abs(mb.constraints(r.q[-1], r.t[-1])[0]).max() <= 1e-10


def test_the_model_file_key_with_joints(tmp_path, capsys):
    """examples/multibody/free_hub.toml with dkt-batoz and scheme = "energy-conserving" to 0.2 s:
    the run says so, its energy constant to the tolerance."""
    path = _example(tmp_path, "free_hub.toml", ((r'^element\s*=.*$', 'element = "dkt-batoz"'),
                                                (r"^rho_inf\s*=.*$", 'scheme = "energy-conserving"'),
                                                (r"^t_end\s*=.*$", "t_end = 0.2")))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert "dynamic (energy-conserving), 20 steps" in capsys.readouterr().out
    doc = json.loads((tmp_path / "out" / "free_hub.json").read_text())
    assert doc["settings"]["scheme"] == "energy-conserving"
    assert doc["energy"]["max_drift"] <= 1e-8 * doc["energy"]["initial"]


def test_the_ec_joints_block_in_the_docs_is_the_benchmark():
    """The block renders bench/ec_joints.json, and the prose's figures are its figures."""
    data = json.loads((ROOT / "bench" / "ec_joints.json").read_text())
    assert _block("dynamics.md", "ec-joints") == EC.table(data)
    rows = {(r["system"], r["scheme"]): r for r in data["rows"]}
    for system in ("hub", "thrown"):
        ec, ga = rows[(system, "energy-conserving")], rows[(system, "generalized-alpha")]
        assert ec["energy_error"] <= 5e-9 and ec["joints"] <= 1e-12
        assert 3.5 <= np.log10(ga["energy_error"] / ec["energy_error"]) <= 4.5  # "about 4 orders"
    hub, hub_ga = rows[("hub", "energy-conserving")], rows[("hub", "generalized-alpha")]
    assert hub["momentum_drift"] > hub_ga["momentum_drift"] and hub_ga["failed_attempts"] > 0
    assert round(hub["cpu_seconds"] / hub_ga["cpu_seconds"]) == 8  # "about 8 times"
    assert rows[("thrown", "energy-conserving")]["momentum_drift"] <= 1e-8
    spin = [r for r in data["rows"] if r["system"] == "spin-up"]
    ec2, ga2, ec1 = (next(r for r in spin if (r["scheme"], r["dt"]) == k) for k in
                     (("energy-conserving", 0.02), ("generalized-alpha", 0.02), ("energy-conserving", 0.01)))
    assert ec2["energy_error"] / ec1["energy_error"] == pytest.approx(4.0, rel=0.1)  # O(dt^2)
    assert round(ga2["energy_error"] / ec2["energy_error"], -1) == 80  # "80 times closer"


def test_a_spin_up_from_rest_ends_at_the_round_off_floor(tmp_path, capsys):
    """examples/multibody/hub.toml with dkt-spacar, the energy-conserving scheme and no tip load:
    the first steps' force scale is 2e-10 N, the residual's floor 8e-14 N; the run completes and
    its balance is the O(dt^2) of the prescribed rows (bench/ec_joints.py, 4.5e-7 with the load)."""
    path = _example(tmp_path, "hub.toml", ((r'^element\s*=.*$', 'element = "dkt-spacar"'), (r"^nx\s*=.*$", "nx = 6"),
                                          (r"^t_end\s*=.*$", "t_end = 0.4"),
                                          (r"^rho_inf\s*=.*$", 'scheme = "energy-conserving"'),
                                          (r"^output\s*=.*$", 'output = ["json"]')), drop_loads=True)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    capsys.readouterr()
    e = json.loads((tmp_path / "out" / "hub.json").read_text())["energy"]
    assert e["final"] > 1e-4 and e["work"] == pytest.approx(e["final"], rel=1e-5)


@pytest.mark.slow
def test_the_ec_joints_benchmark_matches_the_code():
    """The thrown system's energy-conserving row re-run: its largest strain energy (a figure of
    the motion, not of round-off) to 1e-6, the same steps without a cut, the energy error and the
    linear momentum within their bounds."""
    data = json.loads((ROOT / "bench" / "ec_joints.json").read_text())
    rec = next(r for r in data["rows"] if r["system"] == "thrown" and r["scheme"] == "energy-conserving")
    got = EC.run("thrown", "energy-conserving", rec["dt"], data["t_end"])
    assert got["strain_max"] == pytest.approx(rec["strain_max"], rel=1e-6)
    assert got["steps"] == rec["steps"] and got["failed_attempts"] == 0
    assert got["energy_error"] <= 5e-9 and got["momentum_drift"] <= 1e-8


@pytest.mark.parametrize("element, scheme", [("ancf-tp", "energy-momentum"), ("dkt-batoz", "energy-conserving")])
def test_the_midpoint_schemes_damp_a_plate_with_bodies(tmp_path, capsys, element, scheme):
    """examples/multibody/free_hub.toml with Rayleigh damping by either midpoint scheme (the
    damping matrix on the plate's rows of the system: it once failed on the shapes, a traceback):
    the run completes and the energy lost is the damping's work to 1 %."""
    path = _example(tmp_path, "free_hub.toml", ((r'^element\s*=.*$', f'element = "{element}"'),
                                                (r"^rho_inf\s*=.*$", f'scheme = "{scheme}"\nrayleigh = [0.5, 1.0e-4]'),
                                                (r"^t_end\s*=.*$", "t_end = 0.3")))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    capsys.readouterr()
    e = json.loads((tmp_path / "out" / "free_hub.json").read_text())["energy"]
    lost = e["initial"] - e["final"]
    assert lost > 1e-3 * e["initial"]
    assert -e["work"] == pytest.approx(lost, rel=1e-2)
