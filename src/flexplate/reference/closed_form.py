"""Closed-form reference values and the Iguchi mode family.

* :func:`ssss_omega` -- simply supported rectangle, Navier solution.
* :func:`cantilever_exact` -- cylindrical bending of a cantilever strip,
  Eq. (44) of DETC2007-34754.
* :func:`iguchi_family` -- free square plate, modes symmetric about both
  mid-lines and antisymmetric about the diagonals (Iguchi 1953), computed with
  the Rayleigh-Ritz machinery restricted to that class.
* :func:`clamped_disk_lambdas` -- clamped circular plate, Bessel-function
  frequency parameters.
"""

from __future__ import annotations

import numpy as np

from .ritz_studies import square_diagonal_classes

__all__ = ["ssss_omega", "cantilever_exact", "iguchi_family", "clamped_disk_lambdas"]


def ssss_omega(n_modes: int = 10, aspect: float = 1.0) -> np.ndarray:
    """Dimensionless eigenfrequencies of a simply supported rectangular plate.

    ``omega_mn = pi^2 (m^2/a^2 + n^2/b^2) sqrt(D/(rho h))``, hence with
    ``omega0 = pi^2 sqrt(D/(rho h a^4))``: ``Omega = m^2 + n^2 (a/b)^2``.

    Parameters
    ----------
    n_modes : int
        Number of modes.
    aspect : float
        ``b/a`` [-].

    Returns
    -------
    numpy.ndarray
        ``(n_modes,)`` Omega [-], ascending, repeated values kept
        (multiplicities).
    """
    if not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes={n_modes!r} must be a positive integer")
    if not (np.isfinite(aspect) and aspect > 0):
        raise ValueError(f"aspect={aspect!r} must be positive")
    r = 1.0 / float(aspect) ** 2
    # enough half-waves: the n_modes lowest values have m^2 <= cutoff, n^2 r <= cutoff
    mmax = n_modes
    while True:
        m = np.arange(1, mmax + 1)
        vals = np.sort((m[:, None] ** 2 + r * m[None, :] ** 2).ravel())
        cut = vals[n_modes - 1]
        if (mmax + 1) ** 2 > cut and r * (mmax + 1) ** 2 > cut:
            return vals[:n_modes]
        mmax *= 2


def cantilever_exact(M: float, F: float, l: float, E: float, nu: float, h: float, shear_factor: float | None = None):
    """Tip deflection and rotation of a cantilever strip, Eq. (44).

    Cylindrical bending of a plate strip of length ``l`` clamped at ``x = 0``
    (infinitely wide, i.e. plate bending stiffness per unit width), loaded at
    the free edge by a distributed moment ``M`` and a distributed force ``F``.
    With ``shear_factor`` the deflection also holds the transverse shear
    deflection of a Mindlin strip, ``F l / (kappa G h)``: the reference the
    paper's ANCFfp entries of Table 2 are normalized by
    (docs/reproduction.md#ancffp-cantilever).

    Parameters
    ----------
    M : float
        Edge moment per unit edge length [N m / m].
    F : float
        Edge transverse force per unit edge length [N / m].
    l : float
        Length of the strip [m].
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson ratio [-].
    h : float
        Thickness [m].
    shear_factor : float or None
        Shear correction factor kappa [-] of the Mindlin shear deflection (5/6 for
        the paper's ANCFfp normalization); None: Kirchhoff, Eq. (44) as printed.

    Returns
    -------
    w : float
        Tip deflection ``M l^2/(2D) + F l^3/(3D)`` (``+ F l/(kappa G h)``) [m].
    phi : float
        Tip rotation ``M l/D + F l^2/(2D)`` [rad].
    """
    if not (-1.0 < nu < 0.5):
        raise ValueError(f"nu={nu!r} out of range: need -1 < nu < 0.5")
    if min(l, E, h) <= 0:
        raise ValueError("l, E and h must be positive")
    if shear_factor is not None and not shear_factor > 0:
        raise ValueError(f"shear_factor={shear_factor!r} out of range: need a positive factor or None")
    D = E * h**3 / (12.0 * (1.0 - nu**2))
    w = M * l**2 / (2.0 * D) + F * l**3 / (3.0 * D)
    if shear_factor is not None:
        w += F * l / (shear_factor * E / (2.0 * (1.0 + nu)) * h)
    phi = M * l / D + F * l**2 / (2.0 * D)
    return w, phi


def iguchi_family(n_modes: int = 5, degree: int = 21, nu: float = 0.3) -> np.ndarray:
    """Free square plate: modes symmetric about the mid-lines, antisymmetric about the diagonals.

    Rayleigh-Ritz restricted to the class "SS" (symmetric about ``x = a/2``
    and ``y = a/2``) and, within it, antisymmetric under the swap ``x <-> y``
    (both diagonals are nodal lines).  Iguchi (1953) reports for this family
    Omega = 1.98550, 6.62316, 11.86565, 16.36387, 29.75996.

    Parameters
    ----------
    n_modes : int
        Number of modes of the family.
    degree : int
        Maximal exponent per direction (21 is converged to ~1e-9 for the
        first five).
    nu : float
        Poisson ratio [-] (Iguchi and the paper: 0.3).

    Returns
    -------
    numpy.ndarray
        ``(n_modes,)`` Omega = omega/omega0 [-], ascending.
    """
    return square_diagonal_classes("FFFF", nu=nu, degree=degree, n_modes=n_modes)["SS-"]




def elastica_tip(k: float, n: int = 2001):
    """Tip of an inextensible cantilever (Euler elastica) under a dead transverse end load.

    ``EI theta'' + P cos(theta) = 0`` on ``0 <= s <= L`` with ``theta(0) = 0``
    (clamped) and ``theta'(L) = 0`` (no end moment), ``k = P L^2 / EI``.
    Solved by shooting on the root curvature ``theta'(0)`` [1/L] to 1e-13.

    Returns
    -------
    x, z : float
        Tip coordinates over L (x along the undeformed axis, z along the load).
    theta : float
        Tip rotation [rad].
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    if not (np.isfinite(k) and k >= 0):
        raise ValueError(f"k = {k!r} must be a non-negative load parameter P L^2/EI")
    if k == 0:
        return 1.0, 0.0, 0.0

    def rhs(s, y):
        th, dth, x, z = y
        return [dth, -k * np.cos(th), np.cos(th), np.sin(th)]

    def shoot(c0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, c0, 0.0, 0.0], rtol=1e-12, atol=1e-13)
        return sol.y[:, -1]

    # the root curvature lies in (0, k]: the bending moment at the root is at most P L
    c0 = brentq(lambda c: shoot(c)[1], 1e-14, k, xtol=1e-14, rtol=1e-14)
    th, _, x, z = shoot(c0)
    return float(x), float(z), float(th)


def clamped_disk_lambdas(n_modes: int = 6) -> np.ndarray:
    """Frequency parameters of the clamped circular plate, with their multiplicities.

    ``lambda = omega R^2 sqrt(rho h / D)`` for a plate of radius ``R``; the
    roots ``k`` of ``J_n(k) I_{n+1}(k) + I_n(k) J_{n+1}(k) = 0`` (n nodal
    diameters) give ``lambda = k^2``, counted once for ``n = 0`` and twice
    (the sine and cosine modes) for ``n >= 1``. The lowest are 10.2158,
    21.2604 (x2), 34.8770 (x2), 39.7711, 51.0300 (x2).

    Returns
    -------
    (n_modes,) ascending array.
    """
    from scipy import optimize, special

    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes = {n_modes!r} must be an integer >= 1")

    def f(k, n):
        return special.jv(n, k) * special.iv(n + 1, k) + special.iv(n, k) * special.jv(n + 1, k)

    lam = []
    ks = np.linspace(0.5, 3.0 + np.sqrt(4 * n_modes + 60), 4000)
    for n in range(n_modes):
        v = f(ks, n)
        for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]:
            k = optimize.brentq(f, ks[i], ks[i + 1], args=(n,), xtol=1e-14)
            lam += [k * k] * (1 if n == 0 else 2)
    return np.sort(lam)[:n_modes]


def extensible_rollup(M: float, EI: float, EA: float, L: float):
    """A straight strip of length L clamped at one end, under an end moment M that works on
    the tangent's angle, for the energy ``int [EA/2 e^2 + EI/2 kappa^2] dx - M theta`` with the
    Green strain ``e = (lam^2 - 1)/2`` (lam the stretch) and ``kappa = n . r''`` (the unit-normal
    curvature of ancf-tp, measured per reference length: ``lam^2 rho`` for an arc of current
    curvature rho): the exact solution is a uniformly stretched arc with

        rho = M / (EI lam^3),    (lam^2 - 1)/2 = -M^2 / (EA EI lam^4),

    not the inextensible arc rho = M/EI (the bending energy falls as the axis shortens). For
    M = 2 pi EI / L the axis therefore turns by 2 pi / lam^2, a little more than a full turn.

    Returns
    -------
    lam : float
        Stretch of the axis.
    theta : float
        End rotation [rad], ``lam rho L``.
    tip : (2,) float
        End position relative to the root, along the axis and across it (in the plane of
        bending) [m].
    """
    lam = 1.0
    for _ in range(100):  # the fixed point contracts by about 4 M^2/(EA EI) per sweep
        new = np.sqrt(max(1.0 - 2.0 * M**2 / (EA * EI * lam**4), 1e-300))
        if abs(new - lam) <= 1e-16:
            break
        lam = new
    rho = M / (EI * lam**3)
    theta = lam * rho * L
    return float(lam), float(theta), np.array([np.sin(theta), 1.0 - np.cos(theta)]) / rho


def clamped_square_centre(nu: float = 0.3, degree: int = 25) -> float:
    """Centre deflection of a clamped square under a uniform load, over ``p a^4 / D`` (Kirchhoff):
    Rayleigh-Ritz with ``w = sum c_ij g_i(x) g_j(y)``, ``g_i = x^2 (1 - x)^2 P_i(2x - 1)`` (Legendre,
    evaluated directly: well conditioned to high degree) on the unit square.

    Converged to 1e-13 relative from degree 21 (0.00126531908755 at nu = 0.3; Timoshenko &
    Woinowsky-Krieger's Table 35 gives 0.00126, Taylor & Govindjee (2004) 0.0012653191)."""
    from numpy.polynomial import legendre as leg

    xg, wg = leg.leggauss(degree + 12)
    u, wq = (xg + 1) / 2, wg / 2
    bub = (u**2 * (1 - u) ** 2, 2 * u - 6 * u**2 + 4 * u**3, 2 - 12 * u + 12 * u**2)  # the factor, d/dx, d2/dx2
    eye = np.eye(degree + 1)
    # P_i(2x - 1) and its x-derivatives (d/dx = 2 d/dxi)
    P = [2.0**k * np.array([leg.legval(xg, leg.legder(eye[i], k) if k else eye[i]) for i in range(degree + 1)])
         for k in range(3)]
    V = (bub[0] * P[0], bub[1] * P[0] + bub[0] * P[1], bub[2] * P[0] + 2 * bub[1] * P[1] + bub[0] * P[2])

    def inner(a, b):
        return (V[a] * wq) @ V[b].T

    A0, A1, A2, B = inner(0, 0), inner(1, 1), inner(2, 2), inner(2, 0)
    K = (np.kron(A2, A0) + np.kron(A0, A2) + nu * (np.kron(B, B.T) + np.kron(B.T, B))
         + 2 * (1 - nu) * np.kron(A1, A1))
    load = V[0] @ wq
    c = np.linalg.solve(K, np.kron(load, load))
    centre = leg.legval(0.0, eye.T) / 16.0  # g_i(1/2) = (1/16) P_i(0)
    return float(np.kron(centre, centre) @ c)
