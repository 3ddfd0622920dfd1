"""Tests of the Rayleigh-Ritz reference solutions (the "Analytic" columns).

Every test compares against an independent value: the printed paper tables,
closed forms, literature values, a literal-monomial computation in 50-digit
arithmetic, or a structural property (Ritz upper bound, symmetry split).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from flexplate.paper import load_tables, table_column
from flexplate.reference import (
    RitzResult,
    cantilever_exact,
    convergence,
    iguchi_family,
    paper_degree,
    ritz_inplane,
    ritz_transverse,
    square_diagonal_classes,
    ssss_omega,
)
from flexplate.reference.ritz import _transverse_eigs, parse_bc

# --------------------------------------------------------------------------
# printed Analytic columns
# --------------------------------------------------------------------------
_PROBLEM = {3: ("transverse", "FFFF"), 4: ("transverse", "FFFF"), 5: ("transverse", "FFFF"),
            6: ("transverse", "FFFF"), 7: ("transverse", "SSSS"), 8: ("transverse", "CCCC"),
            9: ("inplane", "FFFF"), 10: ("inplane", "FFFF")}

# Printed entries no trial space of the paper's kind reproduces (see
# docs/ritz.md and test_cccc_modes_9_10_below_ritz_bound): CCCC modes 9/10.
_DEVIATIONS = {(8, 9), (8, 10)}


def _analytic_column(table: int) -> np.ndarray:
    col = len(load_tables()[str(table)]["columns"]) - 1
    return np.array(table_column(table, col), dtype=float)


def _decimals(values) -> int:
    """Decimals printed in a column (JSON drops trailing zeros: take the max)."""
    d = 0
    for v in values:
        s = repr(float(v))
        if "e" in s:
            raise AssertionError(f"unexpected exponent format {s}")
        frac = s.split(".")[1].rstrip("0")
        d = max(d, len(frac))
    return d


def _tolerance(table: int) -> float:
    d = _decimals(_analytic_column(table))
    return 0.5 * 10.0**-d if d > 0 else 1e-8


def _solve(table: int, degree: int, n_modes: int = 10) -> RitzResult:
    kind, bc = _PROBLEM[table]
    fun = ritz_transverse if kind == "transverse" else ritz_inplane
    return fun(bc, nu=0.3, aspect=1.0, degree=degree, n_modes=n_modes)


def test_tolerances_from_print():
    assert [_decimals(_analytic_column(t)) for t in range(3, 11)] == [4, 4, 4, 6, 0, 6, 4, 6]


_ENTRIES = []
for _t in range(3, 11):
    for _m in range(1, 11):
        marks = ()
        if (_t, _m) in _DEVIATIONS:
            marks = pytest.mark.xfail(
                strict=True,
                reason="printed CCCC modes 9/10 lie below the Ritz upper bound of the "
                       "paper's trial space (round-off in the print); see docs/ritz.md")
        _ENTRIES.append(pytest.param(_t, _m, marks=marks, id=f"T{_t}-mode{_m}"))


@pytest.mark.parametrize("table,mode", _ENTRIES)
def test_analytic_column_every_digit(table, mode):
    printed = _analytic_column(table)[mode - 1]
    ours = _solve(table, paper_degree(table)).Omega[mode - 1]
    tol = _tolerance(table)
    assert abs(ours - printed) <= tol * (1 + 1e-12), (table, mode, ours, printed, tol)


def test_table6_requires_degree_13():
    """Table 6 (6 decimals) pins the FFFF space: i, j <= 13, neither 12 nor 15."""
    printed = _analytic_column(6)
    tol = _tolerance(6)
    ok = {p: bool(np.all(np.abs(_solve(6, p).Omega - printed) <= tol)) for p in (12, 13, 14, 15)}
    assert ok == {12: False, 13: True, 14: False, 15: False}


def test_cccc_modes_9_10_below_ritz_bound():
    """Evidence that the printed CCCC 21.330322 is not a Ritz value of degree <= 15.

    The Ritz value of the degree-15 space (the paper's x^2(1-x)^2 x^i,
    i <= 11 per direction) is an upper bound for the Ritz values of every
    subspace; the printed value, even at the top of its rounding interval,
    lies below it.  It agrees with the converged value instead.
    """
    printed = _analytic_column(8)
    tol = _tolerance(8)
    r15 = ritz_transverse("CCCC", degree=15).Omega
    conv = ritz_transverse("CCCC", degree=29).Omega
    for m in (9, 10):
        assert printed[m - 1] + tol < r15[m - 1]
        assert r15[m - 1] - printed[m - 1] < 2e-6  # round-off sized, not a different mode
        assert abs(conv[m - 1] - printed[m - 1]) <= tol
    # and the degree-15 space does reproduce modes 1..8 but not the converged 4, 6, 7, 8
    for m in (4, 6, 7, 8):
        assert abs(conv[m - 1] - printed[m - 1]) > tol


def test_paper_degree_values_and_errors():
    assert [paper_degree(t) for t in range(3, 11)] == [13, 13, 13, 13, 15, 15, 15, 15]
    for bad in (1, 2, 11, "x"):
        with pytest.raises(ValueError):
            paper_degree(bad)


# --------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------
def test_ssss_closed_form_square():
    assert np.array_equal(ssss_omega(10), [2, 5, 5, 8, 10, 10, 13, 13, 17, 17])


def test_ssss_square_ritz_equals_n2_plus_m2():
    exact = ssss_omega(10)
    # modes with at most two half-waves per direction (modes 1-4) from degree 13
    for p in (13, 15, 17, 19, 21):
        r = ritz_transverse("SSSS", degree=p)
        assert np.max(np.abs(r.Omega[:4] - exact[:4])) < 1e-9
    # all ten modes (up to four half-waves) from degree 17
    for p in (17, 19, 21):
        r = ritz_transverse("SSSS", degree=p)
        assert np.max(np.abs(r.Omega - exact)) < 1e-9


@pytest.mark.parametrize("aspect", [2.0, 0.5])
def test_ssss_rectangle_closed_form(aspect):
    exact = ssss_omega(10, aspect=aspect)
    # b = 2a: Omega = m^2 + n^2/4
    if aspect == 2.0:
        assert np.allclose(exact, [1.25, 2, 3.25, 4.25, 5, 5, 6.25, 7.25, 8, 9.25])
    r = ritz_transverse("SSSS", aspect=aspect, degree=21)
    assert np.max(np.abs(r.Omega - exact)) < 1e-8


def test_clamped_single_term_rayleigh():
    """Degree 4 CCCC: w = x^2(1-x)^2 y^2(1-y)^2, Rayleigh quotient omega a^2 sqrt(rho h/D) = 36."""
    r = ritz_transverse("CCCC", degree=4, n_modes=1)
    assert r.Omega[0] == pytest.approx(36.0 / math.pi**2, rel=1e-13)


def test_cantilever_plate_literature():
    """CFFF square, nu = 0.3: Leissa (1969) lambda = 3.471, 8.507, 21.29, 27.20, 30.96."""
    r = ritz_transverse("CFFF", degree=21, n_modes=5)
    lam = r.Omega * math.pi**2
    assert np.allclose(lam, [3.471, 8.507, 21.29, 27.20, 30.96], rtol=1e-3)
    assert r.rigid_modes == 0


def test_cantilever_exact_eq44():
    E, nu, h, l = 2.1e11, 0.3, 0.01, 2.0
    D = E * h**3 / (12 * (1 - nu**2))
    w, phi = cantilever_exact(M=5.0, F=0.0, l=l, E=E, nu=nu, h=h)
    assert w == pytest.approx(5.0 * l**2 / (2 * D)) and phi == pytest.approx(5.0 * l / D)
    w, phi = cantilever_exact(M=0.0, F=3.0, l=l, E=E, nu=nu, h=h)
    assert w == pytest.approx(3.0 * l**3 / (3 * D)) and phi == pytest.approx(3.0 * l**2 / (2 * D))
    with pytest.raises(ValueError):
        cantilever_exact(1.0, 0.0, 1.0, 1.0, 0.5, 0.1)


# --------------------------------------------------------------------------
# structural properties
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kind,bc", [("transverse", "FFFF"), ("transverse", "CCCC"),
                                     ("transverse", "CFFF"), ("inplane", "FFFF")])
def test_monotone_convergence_from_above(kind, bc):
    conv = convergence(bc, kind=kind, degrees=range(7, 26))
    degs = sorted(conv)
    for p, q in zip(degs, degs[1:]):
        # nested spaces: every eigenvalue is non-increasing (up to round-off)
        assert np.all(conv[q] <= conv[p] * (1 + 1e-13)), (bc, p, q)
    assert np.all(conv[degs[0]] > conv[degs[-1]])


@pytest.mark.parametrize("bc", ["FFFF", "CCCC", "SSSS", "CFCF", "SFFF"])
def test_symmetry_split_equals_unsplit_space(bc):
    k = parse_bc(bc)
    lam_s, lab = _transverse_eigs(k, 1.3, 0.3, 11, split=True)
    lam_u, _ = _transverse_eigs(k, 1.3, 0.3, 11, split=False)
    lam_s, lam_u = np.sort(lam_s), np.sort(lam_u)
    scale = np.abs(lam_u).max()
    assert lam_s.shape == lam_u.shape
    assert np.allclose(lam_s[:40], lam_u[:40], rtol=1e-9, atol=1e-10 * scale)


def test_rigid_modes_and_labels():
    assert ritz_transverse("FFFF", degree=7).rigid_modes == 3
    assert ritz_transverse("SFFF", degree=7).rigid_modes == 1   # rotation about x = 0
    assert ritz_transverse("SFSF", degree=7).rigid_modes == 0
    assert ritz_transverse("CCCC", degree=7).rigid_modes == 0
    assert ritz_inplane("FFFF", degree=7).rigid_modes == 3
    assert ritz_inplane("CFFF", degree=7).rigid_modes == 0
    r = ritz_transverse("FFFF", degree=13)
    # mode 1 of the free square is the twisting mode (nodal lines = mid-lines)
    assert r.symmetry[0] == "AA" and set(r.symmetry) <= {"SS", "SA", "AS", "AA"}
    assert sorted(r.symmetry[3:5]) == ["AS", "SA"]  # degenerate pair 3.526
    assert all(s == "-S" or s == "-A" for s in ritz_transverse("CFFF", degree=9).symmetry)
    assert all(s == "" for s in ritz_transverse("SSFF", degree=9, n_modes=3).symmetry)


def test_aspect_swap_invariance():
    """Same plate described with x and y swapped: a x 2a clamped on a long edge.

    CFFF with b/a = 2 (clamped edge x = 0 of length 2a) is FCFF with a' = 2a,
    b'/a' = 1/2; omega0 scales with 1/a^2, so Omega_1 = Omega_2 / 4.
    """
    r1 = ritz_transverse("CFFF", aspect=2.0, degree=15, n_modes=6)
    r2 = ritz_transverse("FCFF", aspect=0.5, degree=15, n_modes=6)
    assert np.allclose(r1.Omega, r2.Omega / 4.0, rtol=1e-10)


def test_dimensional_frequencies():
    E, nu, rho, h, a = 70e9, 0.3, 2700.0, 0.002, 0.5
    r = ritz_transverse("SSSS", degree=17, n_modes=1)
    D = E * h**3 / (12 * (1 - nu**2))
    w11 = math.pi**2 * (2 / a**2) * math.sqrt(D / (rho * h))
    assert r.omega(E, nu, rho, h, a)[0] == pytest.approx(w11, rel=1e-10)
    assert r.f(E, nu, rho, h, a)[0] == pytest.approx(w11 / (2 * math.pi), rel=1e-10)
    ri = ritz_inplane("FFFF", degree=9, n_modes=1)
    assert ri.omega(E, nu, rho, h, a)[0] == pytest.approx(
        ri.Omega[0] * math.sqrt(E / (rho * a**2 * (1 - nu**2))))
    with pytest.raises(ValueError):
        r.omega(E, 0.25, rho, h, a)


# --------------------------------------------------------------------------
# literal monomials in 50-digit arithmetic
# --------------------------------------------------------------------------
def _poly_mul(p, q):
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def _poly_der(p, m):
    for _ in range(m):
        p = [i * c for i, c in enumerate(p)][1:] or [Fraction(0)]
    return p


def _gram_1d(kL, kR, degree, L, dm, dn):
    """int_0^L phi_i^(dm) phi_j^(dn) dx for phi_i = x^kL (L - x)^kR x^i, exact."""
    fac = [Fraction(1)]
    for _ in range(kL):
        fac = _poly_mul(fac, [Fraction(0), Fraction(1)])
    for _ in range(kR):
        fac = _poly_mul(fac, [L, Fraction(-1)])
    funcs = [_poly_mul(fac, [Fraction(0)] * i + [Fraction(1)]) for i in range(degree - kL - kR + 1)]
    n = len(funcs)
    G = [[Fraction(0)] * n for _ in range(n)]
    for i in range(n):
        pi = _poly_der(funcs[i], dm)
        for j in range(n):
            pr = _poly_mul(pi, _poly_der(funcs[j], dn))
            G[i][j] = sum(c * L ** (e + 1) / (e + 1) for e, c in enumerate(pr))
    return G


def _mp_generalized_eigs(mp, K, M):
    Km, Mm = mp.matrix(K), mp.matrix(M)
    Lc = mp.cholesky(Mm)
    Li = mp.inverse(Lc)
    A = Li * Km * Li.T
    A = (A + A.T) / 2
    ev = mp.eigsy(A, eigvals_only=True)
    return sorted(float(e) for e in ev)


def _kron(A, B):
    na, nb = len(A), len(B)
    return [[A[i // nb][j // nb] * B[i % nb][j % nb] for j in range(na * nb)] for i in range(na * nb)]


def test_monomials_high_precision_transverse():
    mp = pytest.importorskip("mpmath").mp
    mp.dps = 50
    bc, degree, beta, nu = "CSFF", 6, Fraction(3, 2), Fraction(3, 10)
    k = parse_bc(bc)
    X = {(m, n): _gram_1d(k[0], k[2], degree, Fraction(1), m, n) for m in range(3) for n in range(3)}
    Y = {(m, n): _gram_1d(k[1], k[3], degree, beta, m, n) for m in range(3) for n in range(3)}
    A = _kron(X[2, 2], Y[0, 0])
    B = _kron(X[0, 0], Y[2, 2])
    C = _kron(X[2, 0], Y[0, 2])       # int w_xx w_yy
    E = _kron(X[1, 1], Y[1, 1])
    N = len(A)
    to = lambda v: mp.mpf(v.numerator) / v.denominator
    K = [[to(A[i][j] + B[i][j] + nu * (C[i][j] + C[j][i]) + 2 * (1 - nu) * E[i][j])
          for j in range(N)] for i in range(N)]
    Mx = _kron(X[0, 0], Y[0, 0])
    M = [[to(Mx[i][j]) for j in range(N)] for i in range(N)]
    lam = _mp_generalized_eigs(mp, K, M)
    Om_mp = np.sqrt(np.array(lam[:8])) / math.pi**2
    r = ritz_transverse(bc, aspect=float(beta), nu=0.3, degree=degree, n_modes=8)
    assert r.rigid_modes == 0
    assert np.allclose(r.Omega, Om_mp, rtol=1e-11, atol=0)


@pytest.mark.parametrize("bc,degree,beta,rigid", [("FFFF", 4, Fraction(1), 3),
                                                   ("CFCF", 4, Fraction(4, 5), 0)])
def test_monomials_high_precision_inplane(bc, degree, beta, rigid):
    mp = pytest.importorskip("mpmath").mp
    mp.dps = 50
    nu = Fraction(3, 10)
    k = [1 if ch == "C" else 0 for ch in bc]   # u = v = 0: factor x (a - x) per clamped edge
    X = {(m, n): _gram_1d(k[0], k[2], degree, Fraction(1), m, n) for m in range(2) for n in range(2)}
    Y = {(m, n): _gram_1d(k[1], k[3], degree, beta, m, n) for m in range(2) for n in range(2)}
    g = (1 - nu) / 2
    n1 = len(X[0, 0]) * len(Y[0, 0])
    Kuu = [[a + g * b for a, b in zip(ra, rb)] for ra, rb in zip(_kron(X[1, 1], Y[0, 0]), _kron(X[0, 0], Y[1, 1]))]
    Kvv = [[a + g * b for a, b in zip(ra, rb)] for ra, rb in zip(_kron(X[0, 0], Y[1, 1]), _kron(X[1, 1], Y[0, 0]))]
    # nu int u_x v_y + g int u_y v_x
    Kuv = [[nu * a + g * b for a, b in zip(ra, rb)] for ra, rb in zip(_kron(X[1, 0], Y[0, 1]), _kron(X[0, 1], Y[1, 0]))]
    M0 = _kron(X[0, 0], Y[0, 0])
    N = 2 * n1
    K = [[Fraction(0)] * N for _ in range(N)]
    M = [[Fraction(0)] * N for _ in range(N)]
    for i in range(n1):
        for j in range(n1):
            K[i][j], K[n1 + i][n1 + j] = Kuu[i][j], Kvv[i][j]
            K[i][n1 + j] = K[n1 + j][i] = Kuv[i][j]
            M[i][j] = M[n1 + i][n1 + j] = M0[i][j]
    to = lambda F: [[mp.mpf(v.numerator) / v.denominator for v in row] for row in F]
    lam = _mp_generalized_eigs(mp, to(K), to(M))
    assert max((abs(x) for x in lam[:rigid]), default=0.0) < 1e-30  # rigid modes, exactly
    assert lam[rigid] > 0.1
    Om_mp = np.sqrt(np.array(lam[rigid:rigid + 8]))
    r = ritz_inplane(bc, aspect=float(beta), degree=degree, n_modes=8)
    assert r.rigid_modes == rigid
    assert np.allclose(r.Omega, Om_mp, rtol=1e-11, atol=0)


# --------------------------------------------------------------------------
# Iguchi's family
# --------------------------------------------------------------------------
def test_iguchi_family():
    fam = iguchi_family(n_modes=5, degree=21)
    iguchi = [1.98550, 6.62316, 11.86565, 16.36387, 29.75996]
    # four of Iguchi's five values are modes of the class ...
    assert np.allclose(fam[:4], [iguchi[0], iguchi[2], iguchi[3], iguchi[4]], rtol=1e-5)
    # ... and the class has no mode anywhere near 6.62316
    assert not np.any(np.abs(fam - 6.62316) < 1.0)
    cls = square_diagonal_classes("FFFF", degree=21, n_modes=10)
    # the mode 8 of the full spectrum (6.4528, Table 6) is diagonal-symmetric
    assert np.min(np.abs(cls["SS+"] - 6.452757)) < 1e-5
    assert np.min(np.abs(cls["SS-"] - 6.452757)) > 1.0
    # and the union of the two diagonal classes is the doubly symmetric class
    assert np.allclose(np.sort(np.r_[cls["SS+"], cls["SS-"]])[:10], cls["SS"][:10], rtol=1e-10)


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------
@pytest.mark.parametrize("bc", ["FFF", "XFFF", "FFFFF", "ffff", "", None, 4])
def test_bad_bc(bc):
    with pytest.raises(ValueError, match="boundary condition"):
        ritz_transverse(bc)


def test_bad_bc_message_names_string():
    with pytest.raises(ValueError, match=r"'XFFF'.*'F'.*'S'.*'C'"):
        ritz_transverse("XFFF")


@pytest.mark.parametrize("nu", [0.5, 0.6, -1.0])
def test_bad_nu(nu):
    with pytest.raises(ValueError, match="nu"):
        ritz_transverse("FFFF", nu=nu)
    with pytest.raises(ValueError, match="nu"):
        ritz_inplane("FFFF", nu=nu)


def test_degree_too_low():
    with pytest.raises(ValueError, match="degree"):
        ritz_transverse("CCCC", degree=3)
    with pytest.raises(ValueError, match="degree"):
        ritz_transverse("FFFF", degree=1)
    with pytest.raises(ValueError, match="degree"):
        ritz_transverse("FFFF", degree=2, n_modes=10)   # 9 - 3 rigid < 10
    with pytest.raises(ValueError, match="degree"):
        ritz_inplane("CCCC", degree=1)


def test_inplane_rejects_simple_support_and_bad_kind():
    with pytest.raises(ValueError, match="in-plane"):
        ritz_inplane("SSSS")
    with pytest.raises(ValueError, match="kind"):
        convergence("FFFF", kind="axial")
