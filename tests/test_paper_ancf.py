"""The ANCFtp and ANCFfp columns of Tables 1, 2, 4-8 and 10 against the printed values.

Each printed value counts as reproduced when ours is within half a unit of its
last digit. Where the print is not reproduced, the tests pin exactly which
entries are (so nothing is loosened and any change is noticed); docs/ancf.md
gives the evidence for every entry that is not.
"""

import math
from functools import cache

import numpy as np
import pytest

from flexplate.paper import load_tables, table_column
from flexplate.paper.cases import cantilever, tangential_director_fixed
from flexplate.paper.normalization import Omega
from flexplate.paper.reproduce import MODAL_OPTIONS, UNCLASSIFIED_TABLES, modal_column

MESHES = (1, 2, 4, 8, 16)
#: the paper's ANCFfp eigenvalue runs: mass with 3 x 3 Gauss points in the plane (docs/ancf.md#quadrature)
MASS3 = (("mass_rule", 3),)
EXACT = (("mass_rule", "exact"),)


def close(ours, printed, decimals):
    return ours is not None and abs(ours - printed) <= 0.5 * 10**-decimals * (1 + 1e-9)


def reproduced(vals, printed, decimals):
    return {m + 1 for m, (v, p) in enumerate(zip(vals, printed)) if p is not None and close(v, p, decimals)}


@cache
def column(element, n, bc, sub, options=(), classified=True):
    vals, model = modal_column(element, n, bc, sub, element_options=dict(options), classified=classified)
    return tuple(vals), model.n_subproblem_dofs


def test_reproduction_uses_the_3x3_mass_for_ancf_fp_and_lists_table5_unclassified():
    assert MODAL_OPTIONS == {"ANCFfp": dict(MASS3)} and UNCLASSIFIED_TABLES == (5,)


# --- ANCF thin plate ---------------------------------------------------------------------------------
@pytest.mark.parametrize("table,load", [(1, "moment"), (2, "force")])
@pytest.mark.parametrize("n", MESHES)
def test_cantilever_ancf_tp_is_exact(table, load, n):
    r = cantilever("ancf-tp", n, load)
    data = load_tables()[str(table)]["data"]
    assert close(r.w, data["w"][f"{n}x{n}"]["ANCFtp"], 6)
    assert close(r.phi, data["phi"][f"{n}x{n}"]["ANCFtp"], 6)
    assert r.w == pytest.approx(1.0, abs=1e-9) and r.phi == pytest.approx(1.0, abs=1e-9)


#: Table 4 entries not reproduced (docs/ancf.md): 2x2 modes 6, 9, 10 (off by 5.0e-5 .. 7.3e-5,
#: independent of the quadrature); 16x16 mode 3 is printed truncated (Table 6 prints 2.460272)
TABLE4_OFF = {2: {6, 9, 10}}
TABLE4_TRUNCATED = {(16, 3)}


@pytest.mark.parametrize("col,n", list(enumerate(MESHES)))
def test_table4_ancf_tp_ffff(col, n):
    vals, dofs = column("ancf-tp", n, "FFFF", "transverse")
    spec = load_tables()["4"]
    assert dofs == spec["columns"][col]["dofs"]
    printed = table_column(4, col)
    truncated = {m for (nn, m) in TABLE4_TRUNCATED if nn == n}
    expected = {m for m in range(1, 11) if printed[m - 1] is not None} - TABLE4_OFF.get(n, set()) - truncated
    assert reproduced(vals, printed, 4) == expected
    for m in truncated:
        assert math.floor(vals[m - 1] * 1e4) / 1e4 == pytest.approx(printed[m - 1], abs=1e-12)
    for m in TABLE4_OFF.get(n, set()):
        assert abs(vals[m - 1] - printed[m - 1]) < 1e-4  # one unit of the last printed digit


@pytest.mark.parametrize("table,bc", [(6, "FFFF"), (7, "SSSS"), (8, "CCCC")])
def test_16x16_ancf_tp_transverse(table, bc):
    vals, dofs = column("ancf-tp", 16, bc, "transverse")
    assert dofs == load_tables()[str(table)]["columns"][1]["dofs"] == 2601
    assert reproduced(vals, table_column(table, 1), 6) == set(range(1, 11))


def test_table10_ancf_tp_inplane_print_carries_solver_noise():
    """Not reproduced (docs/ancf.md): ours differ by 3e-6 .. 1.1e-5. The print cannot come
    from an exactly integrated conforming model: it splits the symmetric pairs 2/3 and 7/8 by
    1.7e-5 and 5e-6 and lies below the Ritz upper bound (Analytic) in modes 1, 2, 4-8; ours
    keep the pairs degenerate and lie above the bound."""
    vals, dofs = column("ancf-tp", 16, "FFFF", "inplane")
    assert dofs == 1734
    printed, analytic = table_column(10, 1), table_column(10, 3)
    assert reproduced(vals, printed, 6) == set()
    assert max(abs(v - p) for v, p in zip(vals, printed)) < 1.2e-5
    assert vals[1] == pytest.approx(vals[2], abs=1e-9) and vals[6] == pytest.approx(vals[7], abs=1e-9)
    assert printed[2] - printed[1] > 1.5e-5
    assert all(v >= a - 0.5e-6 for v, a in zip(vals, analytic))
    assert sum(p < a for p, a in zip(printed, analytic)) >= 6


# --- ANCF fully parametrized ----------------------------------------------------------------------------
def test_cantilever_ancf_fp_poisson_locking_and_gap_to_print():
    """Not reproduced to 6 digits (docs/ancf.md). What is reproduced: the plane-strain
    locking factor (1-2nu)/(1-nu)^2 = 0.8163 at nu = 0.3 and ~1 at nu = 0; the print is
    softer than our model by at most 1e-2 (growing ~ n: a clamp boundary layer)."""
    factor = (1 - 2 * 0.3) / (1 - 0.3) ** 2
    data1, data2 = load_tables()["1"]["data"], load_tables()["2"]["data"]
    gaps = []
    for n in (1, 2, 4, 8, 16):
        for nu, col in ((0.3, "ANCFfp_nu0.3"), (0.0, "ANCFfp_nu0.0")):
            for data, load in ((data1, "moment"), (data2, "force")):
                r = cantilever("ancf-fp", n, load, nu=nu)
                pw, pp = data["w"][f"{n}x{n}"][col], data["phi"][f"{n}x{n}"][col]
                gaps += [pw - r.w, pp - r.phi]
                if load == "moment":
                    assert r.w == pytest.approx(factor if nu else 1.0, rel=2e-3)
    gaps = np.array(gaps)
    assert np.abs(gaps).max() < 1e-2
    assert np.sum(np.abs(gaps) <= 0.5e-6) == 0


#: printed Table 5 entries we reproduce (4 decimals), per mesh, with the paper's 3 x 3 in-plane mass
#: rule and the spectrum unclassified (1x1 modes 6-10 are in-plane modes); docs/ancf.md for the rest
TABLE5_REPRODUCED = {1: {1, 6}, 2: {1, 6, 7, 8}, 4: {1, 2, 4, 5, 8, 9}, 8: {1, 2, 8}, 16: set(range(1, 11))}
#: ... and with the exactly integrated mass (1x1 modes 6-10 off by 0.3-2 %, 2x2 mode 8 by 0.14 %)
TABLE5_REPRODUCED_EXACT_MASS = {1: {1}, 2: {1}, 4: {1, 2, 4, 5}, 8: {1, 2, 8}, 16: set(range(1, 11))}


@pytest.mark.parametrize("col,n", list(enumerate(MESHES)))
def test_table5_ancf_fp_ffff(col, n):
    vals, dofs = column("ancf-fp", n, "FFFF", "transverse", MASS3, classified=False)
    assert dofs == load_tables()["5"]["columns"][col]["dofs"]
    printed = table_column(5, col)
    assert reproduced(vals, printed, 4) == TABLE5_REPRODUCED[n]
    # the rest is off by at most 4.4e-5 relative, ours always above the print (not explained)
    rel = [v / p - 1 for v, p in zip(vals, printed)]
    assert max(abs(r) for r in rel) < 4.5e-5
    assert all(rel[m - 1] > 0 for m in set(range(1, 11)) - TABLE5_REPRODUCED[n])


def test_table5_1x1_inplane_modes_need_the_3x3_mass():
    """1x1: the printed modes 6-10 (85.2672, 93.5137, 93.5144, 93.7379, 124.9953) are in-plane
    modes in omega_0 units; the 3x3 mass gives them to <= 8.2e-6 relative (mode 6 to the printed
    digits), the exact mass 0.3-2 % lower. Classified by shape, ours would list transverse ones."""
    printed = table_column(5, 0)
    m3, _ = column("ancf-fp", 1, "FFFF", "transverse", MASS3, classified=False)
    ex, _ = column("ancf-fp", 1, "FFFF", "transverse", EXACT, classified=False)
    tr, _ = column("ancf-fp", 1, "FFFF", "transverse", MASS3)
    for m in range(5, 10):
        assert abs(m3[m] / printed[m] - 1) < 8.5e-6
        assert -2.1e-2 < ex[m] / printed[m] - 1 < -3e-3
        assert tr[m] > 6000  # the transverse spectrum's modes 6-10: not what the paper printed
    assert m3[:5] == tr[:5]


@pytest.mark.parametrize("col,n", list(enumerate(MESHES)))
def test_table5_ancf_fp_ffff_exact_mass(col, n):
    """The exact-mass variant (the report's ANCFfp_exact_mass columns) reproduces fewer entries."""
    vals, _ = column("ancf-fp", n, "FFFF", "transverse", EXACT, classified=False)
    printed = table_column(5, col)
    assert reproduced(vals, printed, 4) == TABLE5_REPRODUCED_EXACT_MASS[n]
    m = 5 if n == 1 else 10
    assert max(abs(v - p) / p for v, p in zip(vals[:m], printed[:m])) < 2e-3


#: 16x16 ANCFfp (3 x 3 mass), 6 decimals: (table, bc, sub) -> reproduced modes; max |ours - printed|
FP16 = {
    6: ("FFFF", "transverse", {4, 5}, 2.1e-6),
    7: ("SSSS", "transverse", set(), 1.42e-2),
    8: ("CCCC", "transverse", set(), 3.6e-4),
    10: ("FFFF", "inplane", {1, 4, 5, 9}, 6e-6),
}
#: ... reproduced with the exact mass (Table 10 mode 9: 4.30313607 against the printed 4.303137)
FP16_EXACT_MASS = {6: {4, 5}, 7: set(), 8: set(), 10: {1, 4, 5}}


@pytest.mark.parametrize("table", sorted(FP16))
def test_16x16_ancf_fp(table):
    bc, sub, expected, gap = FP16[table]
    vals, dofs = column("ancf-fp", 16, bc, sub, MASS3)
    spec = load_tables()[str(table)]
    assert dofs == spec["columns"][2]["dofs"]
    printed = table_column(table, 2)
    assert reproduced(vals, printed, 6) == expected
    assert max(abs(v - p) for v, p in zip(vals, printed)) < gap
    exact, _ = column("ancf-fp", 16, bc, sub, EXACT)
    assert reproduced(exact, printed, 6) == FP16_EXACT_MASS[table]
    # at 16x16 the mass rule changes the lowest ten modes by at most 2.5e-9 (FFFF), 5.2e-9 (SSSS),
    # 9.2e-8 (CCCC), 7.8e-7 (in-plane)
    bound = {6: 3e-9, 7: 6e-9, 8: 1e-7, 10: 8e-7}[table]
    assert 0 < max(abs(a - b) for a, b in zip(vals, exact)) < bound


def test_supported_ancf_fp_prints_share_one_uniform_offset():
    """SSSS with the tangential director also fixed (Sec. 3.1's "r_x,z" variant) and CCCC:
    every printed mode lies above ours by the same 1.1-1.4e-5 relative, FFFF agrees to
    4.4e-7 (docs/reproduction.md#ancffp-tables-7-8)."""
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.elements.base import element_class
    from flexplate.material import Material, Section
    from flexplate.model import Model
    from flexplate.paper.reproduce import PAPER_THICKNESS, paper_mesh, pattern_for

    cls = element_class("ancf-fp")
    sec = Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS)
    for table, bc in ((7, "SSSS"), (8, "CCCC")):
        mesh = paper_mesh(cls, 16, pattern_for(bc, "transverse"))
        extra = tangential_director_fixed(mesh) if bc == "SSSS" else ()
        model = Model(mesh, cls, sec, bc, "transverse", extra, element_options=dict(MASS3))
        om = Omega(model, modal(model, ModalSettings(10, kind="transverse")))[:10]
        ratio = np.array(table_column(table, 2)) / om - 1
        assert 1.0e-5 < ratio.min() and ratio.max() < 1.5e-5, (table, ratio)


def test_supported_ancf_fp_prints_fit_one_stiffer_normal_block():
    """One parameter for all 20 supported entries: the in-plane normal block of D (lambda + 2 mu,
    lambda) 3.06e-5 stiffer, every shear modulus unchanged, brings SSSS (tangential director
    fixed) and CCCC within 1.05e-6 of every printed ANCFfp entry (FFFF's own agreement:
    1.5e-6); the same change moves FFFF off the print by up to 1e-4. It is the shape of the
    round-off of HOTINT's finite-difference tangent with the supported runs' step
    (tests/test_hotint_fd.py, docs/reproduction.md#hotint-fd)."""
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.elements.base import element_class
    from flexplate.material import Material, Section
    from flexplate.model import Model
    from flexplate.paper.reproduce import PAPER_THICKNESS, paper_mesh, pattern_for

    cls = element_class("ancf-fp")
    sec = Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS)
    delta = 3.06e-5
    dev = {}
    for table, bc in ((6, "FFFF"), (7, "SSSS"), (8, "CCCC")):
        mesh = paper_mesh(cls, 16, pattern_for(bc, "transverse"))
        extra = tangential_director_fixed(mesh) if bc == "SSSS" else ()
        # the law is changed on the model's own kernel: evaluate it cell by cell
        model = Model(mesh, cls, sec, bc, "transverse", extra, element_options=dict(MASS3), congruent_cells=False)
        D = model.kernel.D
        D[:2, :2] *= 1 + delta
        om = Omega(model, modal(model, ModalSettings(10, kind="transverse")))[:10]
        dev[table] = np.abs(np.array(table_column(table, 2)) - om)
    assert dev[7].max() < 1.05e-6 and dev[8].max() < 1.05e-6, (dev[7], dev[8])
    assert dev[6].max() > 5e-5


def test_tangential_director_fixed_on_every_edge_node():
    from flexplate.mesh import rectangle_quads

    mesh = rectangle_quads(2, 2, 1.0, 1.0)
    fixed = tangential_director_fixed(mesh)
    assert len(fixed) == 12 and len(set(fixed)) == 12  # 8 edge nodes; the 4 corners get both components
    assert {p for p, name in fixed if name == "x_z"} == set(mesh.node_set("y0")) | set(mesh.node_set("y1"))
    assert {p for p, name in fixed if name == "y_z"} == set(mesh.node_set("x0")) | set(mesh.node_set("x1"))


def test_report_column_ancf_fp_rxz():
    """The report's ANCFfp_rxz column (Table 7): every printed ANCFfp mode above ours by 1.07-1.42e-5."""
    from flexplate.paper.reproduce import EXTRA_COLUMNS, EXTRA_FIXED

    meta = EXTRA_COLUMNS["ANCFfp_rxz"]
    assert meta["tables"] == [7] and meta["options"] == dict(MASS3)
    vals, model = modal_column("ancf-fp", 16, "SSSS", "transverse", element_options=meta["options"],
                               extra_fixed=EXTRA_FIXED[meta["extra_fixed"]])
    base, _ = column("ancf-fp", 16, "SSSS", "transverse", MASS3)
    assert len(set(model.extra_fixed)) == 4 * 16 + 4  # 64 edge nodes, the 4 corners with both components
    ratio = np.array(table_column(7, 2)) / np.array(vals) - 1
    assert 1.0e-5 < ratio.min() and ratio.max() < 1.5e-5, ratio
    assert all(v > b for v, b in zip(vals, base))  # stiffer than the paper's SSSS


#: the print's cantilever, exact tangent: largest |ours - printed| (the factor of HOTINT's round-off)
DIRECTOR_CLAMP_GAP = 1.0e-4


@pytest.mark.parametrize("table,load", [(1, "moment"), (2, "force")])
@pytest.mark.parametrize("nu", [0.3, 0.0])
def test_cantilever_ancf_fp_director_clamp(table, load, nu):
    """The report's ANCFfp_director_clamp columns: all 40 entries within 1e-4 of the print
    (the baseline clamp: up to 1e-2, test_cantilever_ancf_fp_poisson_locking_and_gap_to_print;
    the rest is HOTINT's round-off, tests/test_hotint_fd.py)."""
    from flexplate.paper.reproduce import EXTRA_COLUMNS, cantilever_extra_meta

    name = f"ANCFfp_director_clamp_nu{nu:.1f}"
    meta = cantilever_extra_meta(name)
    assert meta["nu"] == nu and meta["beside"] == meta["compare"] == f"ANCFfp_nu{nu:.1f}"
    assert table in EXTRA_COLUMNS["ANCFfp_director_clamp"]["tables"]
    case = {k: tuple(v) if isinstance(v, list) else v for k, v in meta["case"].items()}
    assert case == {"clamp_free": ("x_z", "y_z"), "moment_on": "director", "phi_from": "rotation",
                    "edge_points": "nodes+midpoints", "shear_factor": 5 / 6}
    data = load_tables()[str(table)]["data"]
    for n in MESHES:
        r = cantilever("ancf-fp", n, load, nu=nu, **case)
        assert r.dofs == cantilever("ancf-fp", n, load, nu=nu).dofs + 2 * (n + 1)  # x_z, y_z at the clamp
        for q, v in (("w", r.w), ("phi", r.phi)):
            assert abs(v - data[q][f"{n}x{n}"][f"ANCFfp_nu{nu:.1f}"]) < DIRECTOR_CLAMP_GAP, (n, q, v)
    if (table, nu) == (1, 0.0):  # the independent re-implementation's values (docs/reproduction.md)
        assert r.w == pytest.approx(1.004492, abs=1e-6) and r.phi == pytest.approx(1.002263, abs=1e-6)


def test_cantilever_ancf_fp_director_clamp_reproduces_the_printed_differences():
    """nu = 0: with x_z free at the clamp, the moment on the director and phi the linearized
    rotation, the print's T1 phi - T1 w and T2 phi - T1 w are reproduced at every mesh (to
    1.2e-6; the entries themselves only to 1.1e-4): what is left is one common factor
    1 + eps(n) on the three entries, eps = +9.3e-5, -5.4e-5, +1.5e-5, -8.4e-6, -1.4e-5
    (docs/reproduction.md#ancffp-cantilever)."""
    case = dict(clamp_free=("x_z",), moment_on="director", phi_from="rotation")
    t1, t2 = (load_tables()[k]["data"] for k in ("1", "2"))
    eps = []
    for n in MESHES:
        m = f"{n}x{n}"
        a, b = cantilever("ancf-fp", n, "moment", nu=0.0, **case), cantilever("ancf-fp", n, "force", nu=0.0, **case)
        p1w, p1p, p2p = (t[q][m]["ANCFfp_nu0.0"] for t, q in ((t1, "w"), (t1, "phi"), (t2, "phi")))
        assert abs((p1p - p1w) - (a.phi - a.w)) < 1.2e-6 and abs((p2p - p1w) - (b.phi - a.w)) < 1.2e-6, n
        eps.append(p1w - a.w)
    assert np.abs(eps).max() > 5e-5  # the entries themselves are not reproduced
    # slope or director alone do not give the printed differences
    for phi_from in ("slope", "director"):
        a = cantilever("ancf-fp", 4, "moment", nu=0.0, clamp_free=("x_z",), moment_on="director", phi_from=phi_from)
        b = cantilever("ancf-fp", 4, "force", nu=0.0, clamp_free=("x_z",), moment_on="director", phi_from=phi_from)
        assert abs((t2["phi"]["4x4"]["ANCFfp_nu0.0"] - t1["w"]["4x4"]["ANCFfp_nu0.0"]) - (b.phi - a.w)) > 1e-5


def test_cantilever_clamp_options_are_checked():
    from flexplate.errors import InputError

    with pytest.raises(InputError, match="clamp_free"):
        cantilever("ancf-fp", 1, clamp_free=("x_x",))  # free in the clamp already
    with pytest.raises(InputError, match="moment_on"):
        cantilever("ancf-tp", 1, moment_on="director")
    with pytest.raises(InputError, match="phi_from = 'rotation' is not allowed for 'ancf-tp'"):
        cantilever("ancf-tp", 1, phi_from="rotation")
    with pytest.raises(InputError, match="phi_from = 'tilt'"):
        cantilever("ancf-fp", 1, phi_from="tilt")


def test_table5_16x16_equals_table6_column():
    """Table 5's 16x16 column is Table 6's ANCFfp column rounded: same run."""
    vals, _ = column("ancf-fp", 16, "FFFF", "transverse", MASS3)
    unclassified, _ = column("ancf-fp", 16, "FFFF", "transverse", MASS3, classified=False)
    assert max(abs(a - b) for a, b in zip(vals, unclassified)) < 1e-10  # Lanczos round-off ~1e-12
    for v, p5, p6 in zip(vals, table_column(5, 4), table_column(6, 2)):
        assert close(v, p5, 4) and round(p6, 4) == pytest.approx(p5, abs=1e-12)


# --- the locking-free variant against the analytic columns ---------------------------------------------------
@pytest.mark.parametrize("table,bc,least", [(6, "FFFF", 0.75), (7, "SSSS", 0.8), (8, "CCCC", 0.65)])
def test_ancf_fp_nl_closes_most_of_the_gap(table, bc, least):
    """Share of the gap |ANCFfp - Analytic| that ancf-fp-nl closes, per mode (docs/ancf.md);
    the rest is shear locking, largest for the clamped plate's higher modes."""
    fp, _ = column("ancf-fp", 16, bc, "transverse", MASS3)
    nl, _ = column("ancf-fp-nl", 16, bc, "transverse")
    analytic = table_column(table, 3)
    closed = [1 - (b - a) / (f - a) for f, b, a in zip(fp, nl, analytic)]
    assert min(closed) > least
    assert all(b > a - 1e-9 for b, a in zip(nl, analytic))  # still an upper bound
