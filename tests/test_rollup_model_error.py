"""The roll-up's model error (docs/benchmarks.md): the closed form of Eq. (2)'s strain measures
against an independent minimization, and the DKT's radii of bench/rollup_model_error.json
converging to it, not to the inextensible EI / M; with the unit-edge bending strain, to EI / M."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from flexplate.reference import sze2004 as ref

ROOT = Path(__file__).resolve().parents[1]
L, E = 12.0, 1.2e6


def _data():
    return json.loads((ROOT / "bench" / "rollup_model_error.json").read_text())


@pytest.mark.parametrize("h", [0.05, 0.1, 0.2])
def test_the_closed_form_is_the_minimum_of_the_strip_energy(h):
    """Pi(lam, phi) = E h/8 (lam^2 - 1)^2 + D/2 lam^2 phi^2 - M phi minimized numerically."""
    D = E * h**3 / 12
    M = 2 * 2 * np.pi * D / L  # two turns of the inextensible strip

    def Pi(x):
        lam, phi = x
        return E * h / 8 * (lam**2 - 1) ** 2 + D / 2 * lam**2 * phi**2 - M * phi

    res = minimize(Pi, [1.0, M / D], method="Nelder-Mead", options={"xatol": 1e-13, "fatol": 1e-20, "maxiter": 20000})
    lam, phi = ref.rollup_stretched(1.0, L, h, 2.0)
    assert lam == pytest.approx(res.x[0], abs=1e-9) and phi == pytest.approx(res.x[1], rel=1e-8)
    # leading order: the strip shortens by (h phi)^2 / 12
    assert 1 - lam == pytest.approx((h * phi) ** 2 / 12, rel=0.02)


def test_the_dkt_radius_converges_to_the_closed_form_not_to_ei_over_m():
    runs = {(r["h"], r["n"]): r for r in _data()["runs"] if r["bending_strain"] == "eq2"}
    for (h, n), r in runs.items():
        lam, phi = ref.rollup_stretched(1.0, L, h, 2.0)
        assert r["closed_form"] == pytest.approx(lam / phi, rel=1e-12)
        assert r["load_factor"] == pytest.approx(1.0)
        if n == 256:
            # the mesh's share, 0.03-0.04 % at every thickness, far below the model error's
            assert abs(r["radius"] / r["closed_form"] - 1) < 5e-4
    coarse, fine = runs[(0.1, 128)], runs[(0.1, 256)]
    ratio = (coarse["radius"] - coarse["closed_form"]) / (fine["radius"] - fine["closed_form"])
    assert 3.0 < ratio < 5.0  # second order towards lam / phi
    assert 1 - fine["radius"] / fine["inextensible"] > 0.003  # and 0.3 % away from EI / M


def test_the_unit_edge_radius_converges_to_ei_over_m_at_every_thickness():
    """No stretch in the bending strain: the circle of radius EI / M (h = 0.1 and 0.2 alike)."""
    runs = {(r["h"], r["n"]): r for r in _data()["runs"] if r["bending_strain"] == "unit-edge"}
    for (h, n), r in runs.items():
        assert r["inextensible"] == pytest.approx(L / (4 * np.pi), rel=1e-12)  # EI / M, whatever D
        assert r["closed_form"] == pytest.approx(r["inextensible"], rel=1e-14) and r["load_factor"] == pytest.approx(1.0)
        if n == 256:
            assert abs(r["radius"] / r["inextensible"] - 1) < 5e-4, (h, r["radius"])
    coarse, fine = runs[(0.1, 128)], runs[(0.1, 256)]
    ratio = (coarse["radius"] - coarse["inextensible"]) / (fine["radius"] - fine["inextensible"])
    assert 3.0 < ratio < 5.0  # second order towards EI / M


def test_the_docs_table_is_the_benchmark():
    import importlib.util

    spec = importlib.util.spec_from_file_location("rme", ROOT / "bench" / "rollup_model_error.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    a, b = "<!-- rollup-model-error:begin -->\n", "<!-- rollup-model-error:end -->"
    assert text[text.index(a) + len(a):text.index(b)].strip() == mod.table(_data())


@pytest.mark.slow
@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
def test_the_benchmark_case_reruns(bending_strain):
    import importlib.util

    spec = importlib.util.spec_from_file_location("rme", ROOT / "bench" / "rollup_model_error.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    want = next(r for r in _data()["runs"] if (r["h"], r["n"], r["bending_strain"]) == (0.1, 128, bending_strain))
    got = mod.measure(0.1, 128, bending_strain)
    assert got["radius"] == pytest.approx(want["radius"], rel=1e-8)
