"""The SPACAR columns of Tables 1-3 and 6-10 against the printed values."""

import math

import numpy as np
import pytest

from flexplate.paper import load_tables
from flexplate.paper.cases import cantilever
from flexplate.paper.reproduce import modal_column

MESHES = (1, 2, 4, 8, 16)
# printed values that agree only if the paper truncated instead of rounding
# (docs/reproduction.md): (table, mesh, mode)
TRUNCATED = {(3, 4, 3), (3, 4, 10), (9, 2, 5)}


def check(ours, printed, decimals, truncated=False):
    if truncated:
        assert math.floor(ours * 10**decimals) / 10**decimals == pytest.approx(printed, abs=1e-12)
        assert abs(ours - printed) > 0.5 * 10**-decimals  # rounding would not reproduce it
    else:
        assert abs(ours - printed) <= 0.5 * 10**-decimals * (1 + 1e-9), (ours, printed)


@pytest.mark.parametrize("table,load", [(1, "moment"), (2, "force")])
@pytest.mark.parametrize("n", MESHES)
def test_cantilever_spacar(table, load, n):
    r = cantilever("dkt-spacar", n, load)
    data = load_tables()[str(table)]["data"]
    check(r.w, data["w"][f"{n}x{n}"]["SPACAR"], 6)
    check(r.phi, data["phi"][f"{n}x{n}"]["SPACAR"], 6)


def test_cantilever_clean_variant_differs_by_the_documented_amount():
    """Without the extra node constraint the values move by at most 5.6e-4 (NOTES)."""
    devs = []
    for n in (2, 4, 8, 16):
        a, b = cantilever("dkt-spacar", n, "moment"), cantilever("dkt-spacar", n, "moment", slip_node=False)
        devs.append(max(abs(a.w - b.w), abs(a.phi - b.phi)))
    assert 1e-5 < max(devs) < 6e-4


def _modal_case(table, bc, sub, col, n, decimals):
    vals, model = modal_column("dkt-spacar", n, bc, sub)
    spec = load_tables()[str(table)]
    assert model.n_subproblem_dofs == spec["columns"][col]["dofs"]
    for m in range(1, 11):
        printed = spec["modes"][str(m)][col]
        if printed is None:
            assert vals[m - 1] is None
            continue
        check(vals[m - 1], printed, decimals, truncated=(table, n, m) in TRUNCATED)


@pytest.mark.parametrize("col,n", list(enumerate(MESHES)))
def test_table3_ffff_transverse(col, n):
    _modal_case(3, "FFFF", "transverse", col, n, 4)


@pytest.mark.parametrize("col,n", list(enumerate(MESHES)))
def test_table9_ffff_inplane(col, n):
    _modal_case(9, "FFFF", "inplane", col, n, 4)


@pytest.mark.parametrize("table,bc,sub", [(6, "FFFF", "transverse"), (7, "SSSS", "transverse"),
                                          (8, "CCCC", "transverse"), (10, "FFFF", "inplane")])
def test_16x16_spacar_column(table, bc, sub):
    _modal_case(table, bc, sub, 0, 16, 6)


def test_ssss_split_pair_of_the_paper():
    """SSSS (1,3)/(3,1): 9.905330 and 9.932462 on the nested-diamond mesh (Sec. 4)."""
    vals, _ = modal_column("dkt-spacar", 16, "SSSS", "transverse")
    np.testing.assert_allclose(vals[4:6], [9.905330, 9.932462], atol=5e-7)
