"""Modified Newton in nonlinear statics (``NewtonSettings(newton="modified")``) against full Newton.

The same equilibrium to the Newton tolerance, with fewer factorizations (counted by wrapping
``flexplate.solvers.factorize``, ``factorize_lu`` and ``factorize_kkt``): an ANCF cantilever
under a dead end load (large deflection, against the elastica), a DKT strip rolled up by an end
moment (the arc of radius EI/M) by load control and by arc length, and a strip welded to a hub
(``equilibrium``, the saddle-point matrix kept).
"""

import numpy as np
import pytest

from flexplate import solvers
from flexplate.analysis.constrained import equilibrium
from flexplate.analysis.nonlinear import NewtonSettings, solve_static
from flexplate.cli import main
from flexplate.errors import InputError
from flexplate.examples import statics
from flexplate.loads import Gravity, NodalForce
from flexplate.reference.closed_form import elastica_tip

L, B = statics.L, statics.B


@pytest.fixture
def factorizations(monkeypatch):
    """Counts the factorizations made through flexplate.solvers."""
    seen = {"n": 0}
    for name in ("factorize", "factorize_lu", "factorize_kkt"):
        orig = getattr(solvers, name)

        def counted(*args, _orig=orig, **kw):
            seen["n"] += 1
            return _orig(*args, **kw)

        monkeypatch.setattr(solvers, name, counted)
    return seen


def _runs(factorizations, solve):
    """``{newton: (result, factorizations)}`` of ``solve(newton)`` for full and modified Newton."""
    out = {}
    for newton in ("full", "modified"):
        factorizations["n"] = 0
        out[newton] = (solve(newton), factorizations["n"])
    return out


def _end_load(model, P):
    edge, w = statics._edge_weights(model)
    return [NodalForce(edge[i : i + 1], (0.0, 0.0, P * w[i] / B)) for i in range(len(edge))]


def test_ancf_cantilever_under_an_end_load(factorizations):
    """k = P L^2 / EI = 5: the tip at 0.66 L below the root line; both reach the elastica to the
    discretization error (8 cells) and each other to 1e-7 of the deflection (tol = 1e-9)."""
    k = 5.0

    def solve(newton):
        model, sec = statics._strip("ancf-tp", 8)
        path = solve_static(model, _end_load(model, k * sec.D * B / L**2),
                            NewtonSettings(n_steps=8, line_search=False, newton=newton))
        return statics._tip(model, path.q)

    runs = _runs(factorizations, solve)
    (tf, nf), (tm, nm) = runs["full"], runs["modified"]
    x, z, _ = elastica_tip(k)
    assert tf[2] > 0.5 * L
    assert np.hypot(tf[0] - x * L, tf[2] - z * L) < 1e-2 * L
    assert np.abs(tm - tf).max() < 1e-7 * tf[2]
    assert nm < 0.7 * nf, (nm, nf)  # measured 36 against 64


def _rollup_tip(lam):
    """The tip of the strip rolled into the arc of radius EI/M = L / (2 pi lam)."""
    kappa = 2 * np.pi * lam / L
    return np.array([np.sin(kappa * L) / kappa, B / 2, (1 - np.cos(kappa * L)) / kappa])


@pytest.mark.parametrize("arc_length", [False, True], ids=["load-control", "arc-length"])
def test_dkt_rollup_by_an_end_moment(factorizations, arc_length):
    """Half of M = 2 pi EI / L rolls the strip into a half circle; at the last load factor the tip
    is on the arc of radius EI/M to the discretization error (16 x 2 diamond cells: measured
    7.5e-3 L) by both, and the two agree to 1e-6 L (the arc length's cylinder crosses the path once)."""

    def solve(newton):
        model, sec = statics._strip("dkt-batoz", 16)
        M = 2 * np.pi * sec.D * B / L
        path = solve_static(model, statics._end_moment_loads(model, M),
                            NewtonSettings(n_steps=4, target=0.5, line_search=False, arc_length=arc_length,
                                           newton=newton))
        return path.load_factors[-1], statics._tip(model, path.q), len(path.states)

    runs = _runs(factorizations, solve)
    ((lf, tf, kf), nf), ((lm, tm, km), nm) = runs["full"], runs["modified"]
    assert lf >= 0.5 and lm >= 0.5
    assert np.linalg.norm(tf - _rollup_tip(lf)) < 1e-2 * L
    assert np.linalg.norm(tm - _rollup_tip(lm)) < 1e-2 * L
    if not arc_length:
        assert lf == lm == 0.5
        assert np.linalg.norm(tm - tf) < 1e-6 * L
    elif kf == km:
        assert abs(lm - lf) < 1e-6 and np.linalg.norm(tm - tf) < 1e-6 * L
    assert nm < nf, (nm, nf)


def test_welded_strip_sags_alike_by_modified_newton(factorizations):
    """A strip welded along x = 0 to a held hub (tests/test_constrained.py), sagging under gravity
    to a tip of about 10 % of its length: the kept saddle-point matrix (weld rows included) reaches
    the clamped strip's equilibrium to 1e-8 of the tip, as full Newton does."""
    from test_constrained import _welded

    g = (0.0, 0.0, -0.6)
    mb, plate, clamped = _welded("ancf-tp", gravity=g)
    ref = solve_static(clamped, [Gravity(g)], NewtonSettings(n_steps=4))
    wc = clamped.kernel.node_translations(ref.q)[:, 2]
    n = plate.kernel.n_dofs

    def solve(newton):
        eq = equilibrium(mb, NewtonSettings(n_steps=4, newton=newton))
        return plate.kernel.node_translations(eq.q[:n])[:, 2]

    runs = _runs(factorizations, solve)
    (wf, nf), (wm, nm) = runs["full"], runs["modified"]
    tip = np.abs(wc).max()
    assert 0.05 < tip < 0.2
    assert np.abs(wf - wc).max() < 1e-8 * tip
    assert np.abs(wm - wc).max() < 1e-8 * tip
    assert nm < nf, (nm, nf)


def test_settings_are_checked():
    with pytest.raises(InputError, match="newton = 'x' is not allowed; allowed: full, modified"):
        NewtonSettings(newton="x")
    for c in (0.0, 1.0, True):
        with pytest.raises(InputError, match="contraction"):
            NewtonSettings(contraction=c)


def test_bad_newton_in_a_model_file_is_one_line_exit_2(tmp_path, capsys):
    from test_modelfile import EXAMPLES

    text = (EXAMPLES / "cantilever_nonlinear.toml").read_text().replace("n_steps = 4", 'n_steps = 4\nnewton = "x"')
    f = tmp_path / "m.toml"
    f.write_text(text)
    line = text.splitlines().index('newton = "x"') + 1
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"m.toml:{line}" in err and "newton" in err and "'full'" in err and "'modified'" in err, err


def test_modified_newton_through_a_model_file(tmp_path):
    """``newton = "modified"`` in the block reaches full Newton's tip (the example's cantilever)."""
    import json

    from test_modelfile import EXAMPLES

    tips = {}
    for newton in ("full", "modified"):
        text = (EXAMPLES / "cantilever_nonlinear.toml").read_text().replace(
            "n_steps = 4", f'n_steps = 4\nnewton = "{newton}"').replace('"json", "csv", "vtu"', '"json"')
        f = tmp_path / f"{newton}.toml"
        f.write_text(text)
        assert main(["run", str(f), "--out", str(tmp_path / newton), "--quiet"]) == 0
        tips[newton] = json.loads((tmp_path / newton / "nonlinear_static.json").read_text())
    a, b = tips["full"], tips["modified"]
    assert a.keys() == b.keys()
    wa, wb = np.asarray(a["max_displacement"]), np.asarray(b["max_displacement"])
    assert wa[-1] > 0.1
    np.testing.assert_allclose(wb, wa, rtol=1e-7)
