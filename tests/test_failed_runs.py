"""No silent wrong answers in time integration and nonlinear statics, and no lost steps.

- Newton's spurious roots: a flexible plate pendulum (ancf-tp 2 x 2, E = 1e5, h = 0.01,
  dt = 0.04) reaches at t = 1.2 s a step whose equations have a solution with the corner
  folded through the thickness; accepting it creates 14.2 J in a 0.1 J pendulum. The
  energy monitor rejects that step and cuts it: the run ends with its energy balance
  within 2 %. With the check switched off the run stops at the energy bound instead of
  reporting success.
- A run that leaves its energy bound, or whose Newton fails, exits 1 with one line and
  writes every step (increment) that converged, marked failed in summary.json.
"""

import json

import numpy as np
import pytest

from flexplate.analysis.dynamic import DynamicsError, DynamicSettings, integrate
from flexplate.analysis.nonlinear import ConvergenceError, NewtonSettings, solve_static
from flexplate.cli import main
from flexplate.loads import EdgeLoad
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads
from flexplate.model import Model


def _pendulum():
    return Model(rectangle_quads(2), "ancf-tp", Section(Material(1e5, 0.3, 1.0), 0.01), "FFFF", "full",
                 extra_fixed=tuple((0, d) for d in "xyz"))


@pytest.mark.slow
def test_spurious_roots_are_rejected_and_cut():
    s = DynamicSettings(dt=0.04, t_end=1.4, rho_inf=1.0)
    r = integrate(_pendulum(), s, gravity=(0, 0, -9.81))
    assert r.t[-1] == pytest.approx(1.4)
    assert np.abs(r.energy_balance).max() < 0.02
    released = r.gravity[0] - min(r.gravity)
    assert max(r.kinetic) < 1.01 * released  # no energy out of nothing
    with pytest.raises(DynamicsError, match=r"energy balance left its bound at t = 1.2 s") as info:
        integrate(_pendulum(), DynamicSettings(dt=0.04, t_end=1.4, rho_inf=1.0, energy_step_tol=1e9),
                  gravity=(0, 0, -9.81))
    partial = info.value.result
    assert len(partial.t) == 31 and partial.t[-1] == pytest.approx(1.2)  # every step up to the blow-up kept
    assert info.value.exit_code == 1


def test_the_energy_balance_counts_the_work_of_loads_and_supports():
    """A cantilever pushed by a constant tip load from rest: E - E0 equals the load's work
    (the trapezoidal rule, rho_inf = 1), so the balance stays at the integrator's error."""
    m = Model(rectangle_quads(4, 1, 1.0, 0.1), "ancf-tp", Section(Material(1e5, 0.0, 1.0), 0.01), "CFFF", "full")
    r = integrate(m, DynamicSettings(dt=0.01, t_end=0.5), loads=[EdgeLoad("x1", force=(0.0, 0.0, 1e-3))])
    E = r.energy
    assert E.max() > 1e-6 and np.array(r.work).max() > 1e-6
    assert np.abs(E - E[0] - np.array(r.work)).max() < 1e-3 * E.max()
    assert np.abs(r.energy_balance).max() < 1e-3


PENDULUM = """
title = "plate pendulum, one step of 1 s"
element = "ancf-tp"
thickness = 0.01
[geometry]
type = "rectangle"
a = 1.0
nx = 2
[material]
E = 1.0e5
nu = 0.3
rho = 1.0
[[analysis]]
type = "dynamic"
name = "pendulum"
dt = 1.0
t_end = 5.0
rho_inf = 1.0
gravity = [0.0, 0.0, -9.81]
pin = [0.0, 0.0]
output = ["json", "csv", "vtu"]
"""


def test_a_diverging_dynamic_run_exits_1_and_keeps_its_steps(tmp_path, capsys):
    (tmp_path / "m.toml").write_text(PENDULUM)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "m.toml"), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "m.toml:14: analysis[0].type: the dynamic analysis 'pendulum' failed: the " \
        "energy balance left its bound at t = 1 s" in err and "the 1 steps to t = 1 s are written" in err, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    (a,) = summary["analyses"]
    assert a["status"] == "failed" and "energy balance" in a["error"] and a["steps"] == 1
    rows = (out / "pendulum.csv").read_text().splitlines()
    assert len(rows) == 3  # header, t = 0, t = 1
    doc = json.loads((out / "pendulum.json").read_text())
    assert doc["status"] == "failed" and doc["energy"]["created_max"] > 0.1
    assert {"pendulum_0000.vtu", "pendulum_0001.vtu", "pendulum.pvd"} <= {p.name for p in out.iterdir()}


CANTILEVER = """
title = "cantilever strip, large deflection, too few arc-length increments"
element = "dkt-batoz"
thickness = 0.01
subproblem = "full"
[geometry]
type = "rectangle"
nx = 6
ny = 1
b = 0.2
pattern = "/"
[material]
E = 1.0e7
nu = 0.0
rho = 1.0
[boundary]
x0 = "C"
[[load]]
type = "edge"
edge = "x1"
force = [0.0, 0.0, -0.5]
[[analysis]]
type = "nonlinear_static"
n_steps = 4
arc_length = true
max_increments = 3
output = ["json", "csv", "vtu"]
"""


def test_a_nonlinear_static_short_of_its_target_exits_1_and_keeps_its_increments(tmp_path, capsys):
    """Arc length out of increments used to return the path below the target as a success."""
    (tmp_path / "m.toml").write_text(CANTILEVER)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "m.toml"), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "arc length reached load factor" in err and "3 converged increments" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and len(summary["analyses"][0]["load_factors"]) == 4
    lam = [float(r.split(",")[1]) for r in (out / "nonlinear_static.csv").read_text().splitlines()[1:]]
    assert len(lam) == 4 and 0 < lam[-1] < 1
    assert len(list(out.glob("nonlinear_static_*.vtu"))) == 4


def test_solve_static_keeps_the_converged_path_on_failure():
    m = Model(rectangle_quads(4, 1, 1.0, 0.1), "ancf-tp", Section(Material(1e5, 0.0, 1.0), 0.01), "CFFF", "full")
    loads = [EdgeLoad("x1", force=(0.0, 0.0, 0.05))]
    with pytest.raises(ConvergenceError) as info:
        solve_static(m, loads, NewtonSettings(n_steps=8, arc_length=True, max_increments=2))
    path = info.value.partial
    assert len(path.load_factors) == 3 and 0 < path.load_factors[-1] < 1
    assert info.value.exit_code == 1
