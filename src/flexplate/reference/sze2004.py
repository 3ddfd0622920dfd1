"""Tabulated load-deflection curves of Sze, Liu & Lo (2004), "Popular benchmark problems for
geometric nonlinear analysis of shells", Finite Elements in Analysis and Design 40(11),
1551-1569, doi:10.1016/j.finel.2003.11.001: the three initially flat plates.

Each table is ``(load / load_max, deflection, deflection)`` as printed; the set-ups are the
paper's figures (lengths and forces in the paper's consistent units):

- Sec. 3.1, Fig. 2a, Table 2a (p. 1556): cantilever strip under an end shear force of fixed
  direction. ``L = 10, b = 1, h = 0.1, E = 1.2e6, nu = 0``, ``P_max = 4`` (``P L^2/EI = 4``);
  columns ``P/P_max, -U_tip, W_tip`` (16 x 1 S4R elements).
- Sec. 3.2, Fig. 3a, Table 3a (p. 1557): cantilever strip rolled up by an end moment.
  ``L = 12, b = 1, h = 0.1, E = 1.2e6, nu = 0``, ``M_max = 50 pi / 3 = 2 pi EI / L`` (one full
  turn); columns ``M/M_max, -U_tip, W_tip`` (16 x 1 S4R elements). The exact curve is the
  circle of radius ``EI / M`` (:func:`rollup_tip`).
- Sec. 3.3, Fig. 4a, Table 4a (p. 1558): slit annular plate lifted by a line force on one face
  of the slit, the other face clamped. ``R_i = 6, R_o = 10, h = 0.03, E = 21e6, nu = 0``,
  ``P_max = 0.8`` per unit length; columns ``P/P_max, W_A, W_B`` (A on the inner, B on the
  outer radius of the loaded face; 10 x 80 S4R elements).

The numbers are the paper's tables as transcribed, with table and page, in pyfe3d's tests of
the same paper (the paper itself was not at hand). Cross-checks: Tables 2a and 3a against their
closed forms (the elastica, the circle: within the S4R mesh's 0.2 %, ``tests/test_sze2004.py``);
Table 4a's end values against the slit plate's set-up described by the PENGoLINS and NGSolve
(TDNNS) demos (the same geometry, material and load; they print no table).
"""

from __future__ import annotations

import numpy as np

#: Sec. 3.1 (Fig. 2a): the strip under an end shear force
END_SHEAR = {"L": 10.0, "b": 1.0, "h": 0.1, "E": 1.2e6, "nu": 0.0, "P_max": 4.0}
#: Table 2a, p. 1556: P/P_max, -U_tip, W_tip
TABLE_2A = np.array([
    [0.05, 0.026, 0.663], [0.10, 0.103, 1.309], [0.15, 0.224, 1.922], [0.20, 0.381, 2.493],
    [0.25, 0.563, 3.015], [0.30, 0.763, 3.488], [0.35, 0.971, 3.912], [0.40, 1.184, 4.292],
    [0.45, 1.396, 4.631], [0.50, 1.604, 4.933], [0.55, 1.807, 5.202], [0.60, 2.002, 5.444],
    [0.65, 2.190, 5.660], [0.70, 2.370, 5.855], [0.75, 2.541, 6.031], [0.80, 2.705, 6.190],
    [0.85, 2.861, 6.335], [0.90, 3.010, 6.467], [0.95, 3.151, 6.588], [1.00, 3.286, 6.698]])

#: Sec. 3.2 (Fig. 3a): the strip rolled up by an end moment (M_max: one full turn)
END_MOMENT = {"L": 12.0, "b": 1.0, "h": 0.1, "E": 1.2e6, "nu": 0.0, "M_max": 50.0 * np.pi / 3.0}
#: Table 3a, p. 1557, the S4R columns: M/M_max, -U_tip, W_tip
TABLE_3A_S4R = np.array([
    [0.05, 0.196, 1.870], [0.10, 0.773, 3.648], [0.15, 1.698, 5.249], [0.20, 2.916, 6.600],
    [0.25, 4.357, 7.643], [0.30, 5.942, 8.338], [0.35, 7.582, 8.671], [0.40, 9.191, 8.646],
    [0.45, 10.687, 8.291], [0.50, 12.000, 7.652], [0.55, 13.075, 6.788], [0.60, 13.875, 5.772],
    [0.65, 14.384, 4.678], [0.70, 14.603, 3.583], [0.75, 14.556, 2.556], [0.80, 14.280, 1.656],
    [0.85, 13.826, 0.931], [0.90, 13.254, 0.407], [0.95, 12.625, 0.099], [1.00, 12.000, 0.000]])

#: Sec. 3.3 (Fig. 4a): the slit annular plate
SLIT_PLATE = {"R_i": 6.0, "R_o": 10.0, "h": 0.03, "E": 21e6, "nu": 0.0, "P_max": 0.8}
#: Table 4a, p. 1558: P/P_max, W_A, W_B
TABLE_4A = np.array([
    [0.025, 1.305, 1.789], [0.05, 2.455, 3.370], [0.075, 3.435, 4.720], [0.10, 4.277, 5.876],
    [0.125, 5.007, 6.872], [0.15, 5.649, 7.736], [0.20, 6.725, 9.160], [0.25, 7.602, 10.288],
    [0.30, 8.340, 11.213], [0.35, 8.974, 11.992], [0.40, 9.529, 12.661], [0.45, 10.023, 13.247],
    [0.50, 10.468, 13.768], [0.55, 10.876, 14.240], [0.60, 11.257, 14.674], [0.65, 11.620, 15.081],
    [0.70, 11.970, 15.469], [0.75, 12.310, 15.842], [0.80, 12.642, 16.202], [0.85, 12.966, 16.550],
    [0.90, 13.282, 16.886], [0.95, 13.590, 17.212], [1.00, 13.891, 17.528]])


def rollup_tip(m, L: float, turns_max: float = 1.0):
    """``(-U, W)`` of the tip of an inextensible strip of length ``L`` under ``m`` times the
    moment that rolls it ``turns_max`` full turns: an arc of curvature ``2 pi turns_max m / L``.

    ``-U = L - sin(k L) / k``, ``W = (1 - cos(k L)) / k`` with ``k = M / EI``; exact at ``m = 0``.
    """
    m = np.atleast_1d(np.asarray(m, float))
    k = 2.0 * np.pi * turns_max * m / L
    safe = np.where(k == 0.0, 1.0, k)
    U = np.where(k == 0.0, 0.0, L - np.sin(k * L) / safe)
    W = np.where(k == 0.0, 0.0, (1.0 - np.cos(k * L)) / safe)
    return U, W


def rollup_stretched(m, L: float, h: float, turns_max: float = 1.0, nu: float = 0.0):
    """``(lam, phi)`` of the strip of the Kirchhoff elements' strain measures under ``m`` times the
    moment that rolls an inextensible strip ``turns_max`` turns: the axial stretch ``lam`` and the
    turning per unit of reference length ``phi`` [1/m].

    With the Green membrane strain ``(lam^2 - 1) / 2`` and the bending strain ``r_xx . n`` =
    ``lam phi`` (the curvature of the deformed line times the stretch squared: Eq. (2)'s ``e_z . l``
    of the DKT, Eq. (39) with the unit normal of ANCF), the energy per unit reference length and
    width under the end moment ``M`` (per width)

        Pi = E h / 8 (lam^2 - 1)^2 + D / 2 lam^2 phi^2 - M phi,      D = E h^3 / (12 (1 - nu^2))

    is stationary at ``phi = M / (D lam^2)`` and ``lam^2 = 1 - 2 D phi^2 / (E h)``: a pure moment
    shortens the strip by ``(h phi)^2 / 12`` and turns it further, where an inextensible strip keeps
    ``lam = 1`` and ``phi = M / D``. The circle's radius is ``lam / phi``: 0.274 % below EI/M for
    Sze's strip at two turns (h phi = 0.105), a model error of the strain measures, not of a mesh."""
    m = np.asarray(m, float)
    phi0 = 2.0 * np.pi * turns_max * m / L  # M / D
    ratio = h * h / (6.0 * (1.0 - nu * nu))  # 2 D / (E h)
    lam2 = np.ones_like(phi0)
    for _ in range(100):  # a contraction of factor ~ (h phi)^2 / 3
        lam2 = 1.0 - ratio * (phi0 / lam2) ** 2
    return np.sqrt(lam2), phi0 / lam2
