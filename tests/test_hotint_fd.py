"""HOTINT's finite-difference ANCFfp stiffness (flexplate.paper.hotint) against the print.

Layers: the emulated difference quotient tends to flexplate's analytic tangent at first
order in the step (an independent strain form, ``F^T F / 2 - I / 2``); at the paper's tiny
steps its round-off acts on the bending modes as a stiffer in-plane normal block of the
elastic law, the same in SSSS and CCCC; and with the paper's steps it reproduces the
printed ANCFfp eigenvalues of Tables 5-8 (docs/reproduction.md#hotint-fd).
"""

from functools import cache

import numpy as np
import pytest

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.elements.ancf.full import ANCFFullPlate
from flexplate.elements.base import element_class
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.model import Model
from flexplate.paper import load_tables, table_column
from flexplate.paper.cases import PAPER_THICKNESS, paper_mesh, tangential_director_fixed
from flexplate.paper.hotint import GAUSS, NUMDIFFEPSI, RUNS, fd_stiffness, stiffness_correction
from flexplate.paper.normalization import Omega
from flexplate.paper.reproduce import EXTRA_COLUMNS, EXTRA_FIXED, modal_column

FP = element_class("ancf-fp")
SEC = Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS)
MASS3 = {"mass_rule": 3}


def close(ours, printed, decimals):
    return abs(ours - printed) <= 0.5 * 10**-decimals * (1 + 1e-9)


def test_difference_quotient_tends_to_the_analytic_tangent_at_first_order():
    mesh = paper_mesh(FP, 2)
    model = Model(mesh, FP, SEC, "FFFF", "transverse")
    el = ANCFFullPlate(mesh, SEC, gauss=GAUSS)
    K = el.tangent(model.q0)
    err = [np.abs(fd_stiffness(el, el.gather(model.q0), s) - K).max() / np.abs(K).max() for s in (1e-5, 1e-6, 1e-7)]
    assert err[2] < 1e-6
    assert err[0] / err[1] == pytest.approx(10, rel=0.01) and err[1] / err[2] == pytest.approx(10, rel=0.02)


@cache
def _supported(bc):
    mesh = paper_mesh(FP, 16)
    fixed = tangential_director_fixed(mesh) if bc == "SSSS" else ()
    model = Model(mesh, FP, SEC, bc, "transverse", fixed, element_options=MASS3)
    settings = ModalSettings(n_modes=10, kind="transverse")
    exact = Omega(model, modal(model, settings))
    fd = Omega(model, modal(model, settings, extra_stiffness=stiffness_correction(model, NUMDIFFEPSI[bc])))
    el = model.kernel
    D = el.D.copy()
    el.D = np.zeros_like(D)
    el.D[:2, :2] = D[:2, :2]  # the in-plane normal block (lambda + 2 mu, lambda) alone
    K_normal = model.assembler.matrix(el.tangent(model.q0))
    el.D = D
    normal = Omega(model, modal(model, settings, extra_stiffness=1e-5 * K_normal))
    return exact, fd, normal


def test_round_off_acts_as_a_stiffer_in_plane_normal_block_alike_in_ssss_and_cccc():
    """The fitted 'material factor' of the supported runs is the finite differences' round-off."""
    factors = []
    for bc in ("SSSS", "CCCC"):
        exact, fd, normal = _supported(bc)
        s, s_n = fd / exact - 1, normal / exact - 1
        c = s @ s_n / (s_n @ s_n)
        assert np.abs(s - c * s_n).max() < 0.01 * np.abs(s).max()
        factors.append(c * 1e-5)
    assert factors[0] == pytest.approx(factors[1], rel=0.003)
    assert 3.04e-5 < factors[0] < 3.08e-5  # the print asks for 3.06e-5 (test_paper_ancf)


@pytest.mark.parametrize("table,bc", [(7, "SSSS"), (8, "CCCC")])
def test_supported_tables_reproduced_with_hotints_steps(table, bc):
    exact, fd, _ = _supported(bc)
    printed = table_column(table, 2)
    assert all(close(v, p, 6) for v, p in zip(fd, printed)), fd
    assert not any(close(v, p, 6) for v, p in zip(exact, printed))


#: entries of Tables 5, 6 the emulation misses, each within 0.005 units of a rounding boundary:
#: (table, mesh, mode) -> the boundary
ON_BOUNDARY = {(5, 4, 2): 2.07605, (6, 16, 1): 1.3738805}


@pytest.mark.parametrize("ci,n", list(enumerate((1, 2, 4, 8, 16))))
def test_table5_reproduced_with_hotints_step(ci, n):
    vals, _ = modal_column("ancf-fp", n, "FFFF", "transverse", element_options=MASS3, classified=False,
                           numdiffepsi=NUMDIFFEPSI["FFFF"])
    printed = table_column(5, ci)
    for m, (v, p) in enumerate(zip(vals, printed), start=1):
        if (5, n, m) in ON_BOUNDARY:
            assert not close(v, p, 4) and abs(v - ON_BOUNDARY[5, n, m]) < 0.005e-4
        else:
            assert close(v, p, 4), (m, v, p)


def test_table6_reproduced_with_hotints_step():
    vals, _ = modal_column("ancf-fp", 16, "FFFF", "transverse", element_options=MASS3,
                           numdiffepsi=NUMDIFFEPSI["FFFF"])
    for m, (v, p) in enumerate(zip(vals, table_column(6, 2)), start=1):
        if (6, 16, m) in ON_BOUNDARY:
            assert not close(v, p, 6) and abs(v - ON_BOUNDARY[6, 16, m]) < 0.005e-6
        else:
            assert close(v, p, 6), (m, v, p)


def test_the_1x1_print_splits_the_symmetric_pair_as_the_round_off_does():
    """Table 5, 1x1, modes 7/8 (in-plane, degenerate by symmetry): printed 93.5137 / 93.5144."""
    exact, _ = modal_column("ancf-fp", 1, "FFFF", "transverse", element_options=MASS3, classified=False)
    fd, _ = modal_column("ancf-fp", 1, "FFFF", "transverse", element_options=MASS3, classified=False,
                         numdiffepsi=NUMDIFFEPSI["FFFF"])
    assert exact[7] - exact[6] < 1e-9 * exact[6]
    assert [round(v, 4) for v in fd[6:8]] == table_column(5, 0)[6:8] == [93.5137, 93.5144]


def test_table10_in_plane_with_a_5x5_rule_and_the_supported_step():
    """Table 10's in-plane ANCFfp column: 10 of 10 with 5 x 5 in-plane points and numdiffepsi 2e-9
    (4 with the exact tangent); suggestive only: a different rule from Tables 5-8, and random
    steps with it give at most 9 (1 of 80) and typically 5 (docs/reproduction.md#hotint-fd)."""
    nde, gauss = RUNS[10]
    assert (nde, gauss) == (2e-9, (5, 2))
    printed = table_column(10, 2)
    exact, _ = modal_column("ancf-fp", 16, "FFFF", "inplane", element_options=MASS3)
    fd, _ = modal_column("ancf-fp", 16, "FFFF", "inplane", element_options=MASS3, numdiffepsi=nde,
                         hotint_gauss=gauss)
    assert sum(close(v, p, 6) for v, p in zip(exact, printed)) == 4
    assert all(close(v, p, 6) for v, p in zip(fd, printed)), fd
    assert fd[2] - fd[1] == pytest.approx(printed[2] - printed[1], abs=2e-6)  # the split pair 2/3


def test_report_column_ancf_fp_hotint():
    meta = EXTRA_COLUMNS["ANCFfp_hotint"]
    assert meta["tables"] == [5, 6, 7, 8, 10] and meta["options"] == MASS3
    assert {int(t): (nde, tuple(g)) for t, (nde, g) in meta["runs"].items()} == RUNS
    assert all(RUNS[t][0] == NUMDIFFEPSI[bc] and RUNS[t][1] == GAUSS
               for t, bc in ((5, "FFFF"), (6, "FFFF"), (7, "SSSS"), (8, "CCCC")))
    assert EXTRA_FIXED[meta["extra_fixed"]["7"]] is tangential_director_fixed
    assert load_tables()["7"]["columns"][2]["element"] == "ANCFfp"


def test_bad_input():
    mesh = paper_mesh(FP, 1)
    model = Model(mesh, FP, SEC, "FFFF", "transverse")
    with pytest.raises(InputError, match="numdiffepsi = 0"):
        stiffness_correction(model, 0.0)
    with pytest.raises(InputError, match=r"gauss = \(3, 2\) is not allowed"):
        stiffness_correction(model, 1e-9, gauss=(3, 2))
    tp = element_class("ancf-tp")
    with pytest.raises(InputError, match="for ancf-fp"):
        stiffness_correction(Model(paper_mesh(tp, 1), tp, SEC, "FFFF", "transverse"), 1e-9)


# --- the cantilever, Tables 1 and 2 (docs/reproduction.md#ancffp-cantilever) ------------------
#: the print's cantilever: director free at the clamp, moment on the director, phi the linearized
#: rotation, w and phi averaged over the loaded edge's nodes and midpoints
PRINT_CASE = dict(clamp_free=("x_z", "y_z"), moment_on="director", phi_from="rotation", edge_points="nodes+midpoints")
CANTILEVER_MESHES = (1, 2, 4, 8, 16)


def _printed_cantilever(n, nu):
    t1, t2 = (load_tables()[k]["data"] for k in ("1", "2"))
    m, col = f"{n}x{n}", f"ANCFfp_nu{nu:.1f}"
    return np.array([t1["w"][m][col], t1["phi"][m][col], t2["w"][m][col], t2["phi"][m][col]])


@cache
def _cantilever(n, nu, **kw):
    from flexplate.paper.cases import cantilever

    kw = {**PRINT_CASE, **kw}
    if isinstance(kw.get("hotint_fd"), tuple):  # static_solve's keywords, hashable for the cache
        kw["hotint_fd"] = dict(kw["hotint_fd"])
    a, b = (cantilever("ancf-fp", n, load, nu=nu, **kw) for load in ("moment", "force"))
    return np.array([a.w, a.phi, b.w, b.phi])


def test_mindlin_normalization_closed_form():
    """Eq. (44) plus the shear deflection of a Mindlin strip: F l^3/(3D) (1 + h^2/(2 (1 - nu) kappa l^2))."""
    from flexplate.reference.closed_form import cantilever_exact

    for nu in (0.0, 0.3):
        w_k, phi_k = cantilever_exact(0.0, 2.0, 1.5, 3.0, nu, 0.02)
        w_m, phi_m = cantilever_exact(0.0, 2.0, 1.5, 3.0, nu, 0.02, shear_factor=5 / 6)
        assert w_m / w_k - 1 == pytest.approx(0.02**2 / (2 * (1 - nu) * 5 / 6 * 1.5**2), rel=1e-12)
        assert phi_m == phi_k  # the shear deflection does not rotate the section
        assert cantilever_exact(1.0, 0.0, 1.5, 3.0, nu, 0.02, 5 / 6) == cantilever_exact(1.0, 0.0, 1.5, 3.0, nu, 0.02)
    with pytest.raises(ValueError, match="shear_factor=0"):
        cantilever_exact(0.0, 1.0, 1.0, 1.0, 0.3, 0.01, shear_factor=0)


def test_cantilever_print_is_the_model_times_one_factor_per_mesh():
    """The print's cantilever with Table 2's w normalized with the Mindlin shear deflection
    (kappa 5/6): the four printed entries of a mesh are the model's times one factor, to the
    print's rounding (1.2e-6), and the factor is the same at nu = 0 and 0.3 (to 1.2e-6: it is
    the solver's round-off, not the model's). Without the shear term T2 w's factor is off by
    h^2/(2 (1 - nu) kappa l^2) = 6.0e-5 (nu = 0) and 8.6e-5 (nu = 0.3); with the nodal mean
    instead of nodes and midpoints, or y_z fixed at the clamp, nu = 0.3 has no common factor."""
    for n in CANTILEVER_MESHES:
        r = {nu: _printed_cantilever(n, nu) / _cantilever(n, nu, shear_factor=5 / 6) for nu in (0.0, 0.3)}
        assert np.ptp(r[0.0]) < 1.2e-6 and np.ptp(r[0.3]) < 1.2e-6, (n, r)
        assert abs(r[0.0].mean() - r[0.3].mean()) < 1.2e-6, n
        for nu in (0.0, 0.3):
            r_k = _printed_cantilever(n, nu) / _cantilever(n, nu)
            assert r_k[2] / r_k[[0, 1, 3]].mean() - 1 == pytest.approx(-1e-4 / (2 * (1 - nu) * 5 / 6), abs=1.5e-6)
        if n > 1:  # at 1x1 the solution does not vary along the edge
            nodal = _printed_cantilever(n, 0.3) / _cantilever(n, 0.3, shear_factor=5 / 6, edge_points="nodes")
            assert np.ptp(nodal) > 2e-5, n
    one = _printed_cantilever(1, 0.3) / _cantilever(1, 0.3, shear_factor=5 / 6)
    clamped = _printed_cantilever(1, 0.3) / _cantilever(1, 0.3, shear_factor=5 / 6, clamp_free=("x_z",))
    assert abs(clamped.mean() - one.mean()) > 1e-5  # y_z fixed: 1.6e-5 stiffer at nu = 0.3


@pytest.mark.slow
def test_cantilever_hotint_static_reproduces_the_print():
    """HOTINT's static solve emulated (finite-difference Jacobian 5x5x3, numdiffepsi 1e-9, last load
    increment 0.3): 39 of the 40 printed ANCFfp entries of Tables 1 and 2 agree, the 40th (nu = 0.3,
    1x1, T1 phi) lies 0.12 units of the last digit past the rounding boundary; the exact solve
    agrees with none."""
    misses = []
    for nu in (0.0, 0.3):
        for n in CANTILEVER_MESHES:
            printed = _printed_cantilever(n, nu)
            fd = _cantilever(n, nu, shear_factor=5 / 6, hotint_fd=True)
            misses += [(nu, n, k, fd[k] - printed[k]) for k in range(4) if not close(fd[k], printed[k], 6)]
            assert not any(close(v, p, 6) for v, p in zip(_cantilever(n, nu, shear_factor=5 / 6), printed)), n
    assert [m[:3] for m in misses] == [(0.3, 1, 1)], misses
    assert -0.63e-6 < misses[0][3] < -0.5e-6


def test_cantilever_hotint_static_is_specific():
    """The agreement needs the paper's step and a last increment of 0.3 (0.5 and a 5 % larger
    step lose it); the emulated error is 0.3 of the single-solve round-off."""
    exact, printed = _cantilever(2, 0.0), _printed_cantilever(2, 0.0)
    paper = _cantilever(2, 0.0, hotint_fd=True)
    one = _cantilever(2, 0.0, hotint_fd=(("load_factors", (1.0,)),))
    assert close(paper[0], printed[0], 6) and not close(exact[0], printed[0], 6)
    assert paper / exact - 1 == pytest.approx(0.3 * (one / exact - 1), rel=1e-3)
    for other in ((("load_factors", (0.5, 1.0)),), (("numdiffepsi", 1.05e-9),)):
        assert not close(_cantilever(2, 0.0, hotint_fd=other)[0], printed[0], 6), other
    with pytest.raises(InputError, match="load_factors"):
        _cantilever(2, 0.0, hotint_fd=(("load_factors", (0.5, 0.4, 1.0)),))


def test_cantilever_edge_points_checked():
    from flexplate.paper.cases import cantilever

    with pytest.raises(InputError, match="edge_points = 'gauss' is not allowed for 'ancf-fp'"):
        cantilever("ancf-fp", 1, edge_points="gauss")
    with pytest.raises(InputError, match="allowed: nodes$"):
        cantilever("dkt-spacar", 1, edge_points="nodes+midpoints")
