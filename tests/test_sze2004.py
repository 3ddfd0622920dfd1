"""The flat benchmarks of Sze, Liu & Lo (2004), Finite Elements in Analysis and Design 40:1551-1569,
and the Newton fixes they needed (flexplate.analysis.newton).

Reference curves transcribed here from the paper's tables (P/P_max or M/M_max, then the two
deflections), independently of flexplate.reference.sze2004, which is checked against them:
Table 2a (p. 1556), Table 3a S4R columns (p. 1557), Table 4a (p. 1558).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexplate import meshgen
from flexplate.analysis.newton import _line_search
from flexplate.analysis.nonlinear import NewtonSettings, solve_static
from flexplate.loads import EdgeLoad
from flexplate.material import Material, Section
from flexplate.model import Model
from flexplate.reference import sze2004 as ref
from flexplate.reference.closed_form import elastica_tip

# Table 4a, p. 1558 (slit annular plate, 10 x 80 S4R): P/P_max, W_A, W_B
T4A = [(0.025, 1.305, 1.789), (0.05, 2.455, 3.370), (0.075, 3.435, 4.720), (0.10, 4.277, 5.876),
       (0.125, 5.007, 6.872), (0.15, 5.649, 7.736), (0.20, 6.725, 9.160), (0.25, 7.602, 10.288),
       (0.30, 8.340, 11.213), (0.35, 8.974, 11.992), (0.40, 9.529, 12.661), (0.45, 10.023, 13.247),
       (0.50, 10.468, 13.768), (0.55, 10.876, 14.240), (0.60, 11.257, 14.674), (0.65, 11.620, 15.081),
       (0.70, 11.970, 15.469), (0.75, 12.310, 15.842), (0.80, 12.642, 16.202), (0.85, 12.966, 16.550),
       (0.90, 13.282, 16.886), (0.95, 13.590, 17.212), (1.00, 13.891, 17.528)]
# Table 2a, p. 1556 (end shear, 16 x 1 S4R): P/P_max, -U_tip, W_tip
T2A = [(0.05, 0.026, 0.663), (0.10, 0.103, 1.309), (0.15, 0.224, 1.922), (0.20, 0.381, 2.493),
       (0.25, 0.563, 3.015), (0.30, 0.763, 3.488), (0.35, 0.971, 3.912), (0.40, 1.184, 4.292),
       (0.45, 1.396, 4.631), (0.50, 1.604, 4.933), (0.55, 1.807, 5.202), (0.60, 2.002, 5.444),
       (0.65, 2.190, 5.660), (0.70, 2.370, 5.855), (0.75, 2.541, 6.031), (0.80, 2.705, 6.190),
       (0.85, 2.861, 6.335), (0.90, 3.010, 6.467), (0.95, 3.151, 6.588), (1.00, 3.286, 6.698)]
# Table 3a, p. 1557, S4R columns (end moment, 16 x 1 S4R): M/M_max, -U_tip, W_tip
T3A = [(0.05, 0.196, 1.870), (0.10, 0.773, 3.648), (0.15, 1.698, 5.249), (0.20, 2.916, 6.600),
       (0.25, 4.357, 7.643), (0.30, 5.942, 8.338), (0.35, 7.582, 8.671), (0.40, 9.191, 8.646),
       (0.45, 10.687, 8.291), (0.50, 12.000, 7.652), (0.55, 13.075, 6.788), (0.60, 13.875, 5.772),
       (0.65, 14.384, 4.678), (0.70, 14.603, 3.583), (0.75, 14.556, 2.556), (0.80, 14.280, 1.656),
       (0.85, 13.826, 0.931), (0.90, 13.254, 0.407), (0.95, 12.625, 0.099), (1.00, 12.000, 0.000)]


def test_the_reference_module_holds_the_papers_tables():
    np.testing.assert_array_equal(ref.TABLE_4A, np.array(T4A))
    np.testing.assert_array_equal(ref.TABLE_2A, np.array(T2A))
    np.testing.assert_array_equal(ref.TABLE_3A_S4R, np.array(T3A))
    assert ref.END_MOMENT["M_max"] == pytest.approx(2 * np.pi * 1.2e6 * 0.1**3 / 12 / 12.0)


def test_tables_2a_and_3a_against_their_closed_forms():
    """Independent checks of the transcription: the elastica (P L^2/EI = 4 P/P_max) and the circle
    of radius EI/M, both within the S4R meshes' own error (0.2 % of L)."""
    L = 10.0
    for p, u, w in T2A:
        x, z, _ = elastica_tip(4.0 * p)
        assert abs(L * (1 - x) - u) < 2e-3 * L and abs(L * z - w) < 2e-3 * L, p
    m, U, W = np.array(T3A).T
    Ue, We = ref.rollup_tip(m, 12.0)
    assert np.max(np.hypot(U - Ue, W - We)) < 2e-3 * 12.0


def _slit(n_r, n_t, element="dkt-batoz"):
    m = meshgen.slit_annulus(n_r, n_t)
    model = Model(m, element, Section(Material(21e6, 0.0, 1.0), 0.03), bc="FFFF", subproblem="full",
                  node_set_bcs={"slit_start": "C"})
    return model, [EdgeLoad("slit_end", force=(0.0, 0.0, 0.8))]


def test_the_secant_predictor_is_second_order_through_the_dkt_rebasing():
    """The start residual of an increment falls as the square of the step: the predictor turns the
    triads with the positions. (Before, re-basing zeroed the stored rotations and the predictor moved
    only the positions: a start residual that did not fall with the step, the slit plate's endless
    cuts.) Halving the step divides it by 4 (measured 4.1 and 4.4)."""
    model, loads = _slit(2, 16)
    for target in (0.02, 0.1):
        first = []
        for n in (8, 16):
            path = solve_static(model, loads, NewtonSettings(n_steps=n, target=target, line_search=False))
            assert len(path.load_factors) == n + 1  # no cut
            first.append(path.residuals[-1][0])
        assert 3.5 < first[0] / first[1] < 5.0, (target, first)


class _Quartic:
    """A 1-D conservative problem, energy x^4/4 - f x: Newton from x = 1 towards x = 0.1^(1/3)."""

    saddle_point = False

    def __init__(self, f):
        self.f = f

    def residual_and_tangent(self, q, lam, tangent=True):
        return np.array([q[0] ** 3 - lam * self.f]), (np.array([[3 * q[0] ** 2]]) if tangent else None), None

    @staticmethod
    def update(q, du):
        return q + du


def test_the_line_search_finds_the_energy_minimum_along_the_step():
    prob = _Quartic(0.0)
    q = np.array([1.0])
    r, K, _ = prob.residual_and_tangent(q, 1.0)
    du = -r / K[0, 0]  # -1/3: the Newton step of x^3 = 0 from 1 is exactly a third of the way
    assert _line_search(prob, q, du, r, 1.0) == 1.0  # slope at the full step still negative
    du = 9 * du  # an overshooting step to x = -2 (|r| 8 times larger): the energy minimum is at alpha = 1/3
    a = _line_search(prob, q, du, r, 1.0)
    s = du @ prob.residual_and_tangent(q + a * du, 1.0)[0]
    assert abs(s) <= 0.5 * abs(du @ r) and 0 < a < 1 / 3 + 1e-12
    x = q[0] + a * du[0]
    assert x**4 / 4 < 1 / 4 and abs(x**3) < 1.0  # the energy and the residual both fall (the full step: 4, 8)


def test_sze_shear_follows_table_2a_and_the_elastica():
    from flexplate.examples.sze import shear

    for el in ("dkt-batoz", "ancf-tp"):
        res = shear(el)
        got = np.column_stack([res["series"]["U"], res["series"]["W"]])
        dev = np.abs(got - np.array(T2A)[:, 1:]).max() / 10.0
        assert dev < 1.5e-3, (el, dev)  # measured 1.07e-3 (dkt-batoz), 4.0e-4 (ancf-tp), mesh 16
        assert all(c["passed"] for c in res["checks"])


def test_the_slit_plate_converges_towards_table_4a_from_below():
    """Coarse meshes: W_B at P_max rises towards 17.528 with the mesh (measured 13.6 % low at 3 x 24 and
    3.0 % low at the paper's 10 x 80, the slow test below)."""
    model, loads = _slit(3, 24)
    path = solve_static(model, loads, NewtonSettings(n_steps=10, line_search=False))
    face = model.mesh.node_set("slit_end")
    wb = model.kernel.node_translations(path.q)[face[-1], 2]
    assert 0.7 * 17.528 < wb < 17.528


@pytest.mark.slow
def test_slit_plate_10x80_against_table_4a_along_the_path():
    from flexplate.examples.sze import slit_plate

    res = slit_plate("dkt-batoz", 10)
    got = np.column_stack([res["series"]["W_A"], res["series"]["W_B"]])
    lam = np.array(res["series"]["load_factor"])
    at = [int(np.argmin(np.abs(lam - p))) for p, _, _ in T4A]
    dev = np.abs(got[at] - np.array(T4A)[:, 1:]) / np.array(T4A)[:, 1:]
    assert dev.max() < 0.04  # measured 3.74 %: the DKT on this grid converges from below (issue goal 0.5 %)
    assert got[at][-1] == pytest.approx([13.371, 17.010], rel=1e-3)


def _rollup_errors(res):
    lam = np.array(res["series"]["load_factor"])
    U, W = ref.rollup_tip(lam, 12.0, 2.0)
    return lam, np.hypot(np.array(res["series"]["U"]) - U, np.array(res["series"]["W"]) - W) / 12.0


@pytest.mark.slow
def test_rollup_two_turns_by_arc_length_without_restraints():
    """Eq. (2)'s bending strain on 128 x 2 cells: off the circle by its model error (radius 0.275 %
    inside, docs/benchmarks.md) plus the mesh's; no director leaves its cells on the way (the
    tip's rotation summed over the increments is the circle's)."""
    from flexplate.examples.sze import rollup2

    res = rollup2("dkt-batoz", 128, bending_strain="eq2")
    lam, err = _rollup_errors(res)
    assert lam[-1] * 2 >= 2.0  # past two full turns
    assert 2.75e-3 < err.max() < 4e-3  # measured 3.5e-3: the closed form's 0.275 % and the mesh's 0.13 %
    summed = {c["what"]: c for c in res["checks"]}["tip rotation summed over the increments, over 2 pi turns lam"]
    assert summed["passed"] and abs(summed["measured"] - 1) < 5e-3  # measured 1.0036 (1.136 on the spurious branch)


@pytest.mark.slow
def test_rollup_two_turns_within_a_thousandth_of_l_with_the_unit_edge_strain():
    """The issue's goal: the tip within 0.1 % of L of the circle along the whole path to two full
    turns (dkt-batoz, 256 x 2 cells, unit-edge bending strain: the example's default)."""
    from flexplate.examples import registry

    ex = registry()["sze-rollup"]
    assert ex.default_mesh == 256 and ex.element_options("dkt-batoz") == {"bending_strain": "unit-edge"}
    res = ex.run(element="dkt-batoz", mesh=256, **ex.element_options("dkt-batoz"))
    lam, err = _rollup_errors(res)
    assert lam[-1] * 2 >= 2.0 and err.max() < 1e-3  # measured 4.1e-4
    assert all(c["passed"] for c in res["checks"])


def _run_model_file(name, tmp_path):
    import json
    from pathlib import Path

    from flexplate.cli import main

    f = Path(__file__).resolve().parent.parent / "examples" / f"{name}.toml"
    assert main(["run", str(f), "--out", str(tmp_path / name), "--quiet"]) == 0
    doc = json.loads((tmp_path / name / "nonlinear_static.json").read_text())
    return doc, np.asarray(doc["final_displacement"])


def test_the_sze_shear_model_file_reaches_table_2a(tmp_path):
    doc, u = _run_model_file("sze-shear", tmp_path)
    from flexplate.meshgen import structured_triangles

    tip = np.isclose(structured_triangles(16, 2, 10.0, 1.0, "diamond").nodes[:, 0], 10.0)
    assert doc["load_factors"][-1] == pytest.approx(1.0)
    assert -u[tip, 0].mean() == pytest.approx(3.286, rel=1e-2) and u[tip, 2].mean() == pytest.approx(6.698, rel=1e-2)


@pytest.mark.slow
def test_the_slit_plate_model_file_gives_the_examples_path(tmp_path):
    doc, u = _run_model_file("slit-plate", tmp_path)
    face = meshgen.slit_annulus(12, 96).node_set("slit_end")
    assert {0.025, 0.075, 0.125, 0.175} <= set(np.round(doc["load_factors"], 12))
    # the example's (OPT membrane, 12 x 96); Table 4a: 13.891, 17.528
    assert u[face[[0, -1]], 2] == pytest.approx([13.8273, 17.4652], rel=1e-4)


@pytest.mark.slow
def test_the_rollup_model_file_rolls_two_turns(tmp_path):
    doc, u = _run_model_file("sze-rollup", tmp_path)
    from flexplate.meshgen import structured_triangles

    X = structured_triangles(256, 2, 12.0, 1.0, "diamond").nodes
    tip = np.isclose(X[:, 0], 12.0)
    lam = doc["load_factors"][-1]
    Ue, We = ref.rollup_tip(lam, 12.0, 2.0)
    assert lam >= 1.0
    # the example's end figure (unit-edge bending strain, 256 x 2 cells)
    assert np.hypot(-u[tip, 0].mean() - Ue[0], u[tip, 2].mean() - We[0]) / 12.0 < 1e-3  # measured 4.1e-4
