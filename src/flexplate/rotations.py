"""Rotation vector parametrization and its exact first and second derivatives.

A node's orientation is ``R = R_base @ exp(skew(psi))``: ``R_base`` is a
per-node reference frame (the undeformed plate frame, or a frame the
dynamics re-bases to) and ``psi`` the rotation vector, expressed in the
body frame, that the analyses update additively. The map is smooth for
``|psi| < 2 pi``; re-basing keeps ``psi`` small in long runs.

``exp(skew(psi)) = I + a(phi) S + b(phi) S^2`` with ``S = skew(psi)`` and
``phi = |psi|``. Derivatives of the coefficient functions are written with
``c = a'/phi``, ``d = b'/phi``, ``e = c'/phi``, ``f = d'/phi``; all six are
even, entire functions of ``phi``, evaluated by their Taylor series where
the closed forms would cancel digits.
"""

from __future__ import annotations

from math import factorial

import numpy as np

_NTERMS = 14
_SERIES_LIMIT = 2.0


def _series_coefficients():
    k = np.arange(_NTERMS + 2)
    sign = (-1.0) ** k
    f1 = np.array([1.0 / factorial(2 * j + 1) for j in k])
    f2 = np.array([1.0 / factorial(2 * j + 2) for j in k])
    # coefficients of x**m, x = phi**2
    a = sign * f1
    b = sign * f2
    c = (sign * 2 * k * f1)[1:]
    d = (sign * 2 * k * f2)[1:]
    e = (sign * 2 * k * (2 * k - 2) * f1)[2:]
    f = (sign * 2 * k * (2 * k - 2) * f2)[2:]
    return [s[:_NTERMS] for s in (a, b, c, d, e, f)]


_COEFFS = _series_coefficients()


def _horner(coef, x):
    out = np.zeros_like(x)
    for cm in coef[::-1]:
        out = out * x + cm
    return out


def coefficient_functions(phi):
    """Return ``(a, b, c, d, e, f)`` of the exponential map at angles ``phi``."""
    shape = np.shape(phi)
    phi = np.atleast_1d(np.asarray(phi, dtype=float))  # a scalar angle too (item assignment below)
    x = phi * phi
    small = phi < _SERIES_LIMIT
    with np.errstate(over="ignore", invalid="ignore"):
        # the series is only used below the limit; elsewhere it may overflow harmlessly
        out = [np.array(_horner(cf, x), dtype=float) for cf in _COEFFS]
    if np.any(~small):
        p = phi[~small]
        s, co = np.sin(p), np.cos(p)
        with np.errstate(over="ignore", under="ignore"):
            closed = _closed_forms(p, s, co)
        for o, cval in zip(out, closed):
            o[~small] = cval
    return tuple(o.reshape(shape) for o in out)


def _closed_forms(p, s, co):
    return (
        s / p,
        (1 - co) / p**2,
        (p * co - s) / p**3,
        (p * s + 2 * co - 2) / p**4,
        (-(p**2) * s - 3 * p * co + 3 * s) / p**5,
        (p**2 * co - 5 * p * s - 8 * co + 8) / p**6,
    )


def skew(v):
    """Skew-symmetric matrices of vectors ``v`` (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def vee(A):
    """The axial vector of the skew part of matrices ``A`` (..., 3, 3): ``skew(vee(A)) = (A - A^T) / 2``."""
    A = np.asarray(A, dtype=float)
    return 0.5 * np.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]], -1)


def expmap(psi):
    """Rotation matrices ``exp(skew(psi))`` for rotation vectors (..., 3)."""
    psi = np.asarray(psi, dtype=float)
    a, b, *_ = coefficient_functions(np.linalg.norm(psi, axis=-1))
    S = skew(psi)
    return np.eye(3) + a[..., None, None] * S + b[..., None, None] * (S @ S)


def right_jacobian_inverse(psi):
    """``J_r(psi)^-1 = I + S/2 + c S^2`` (S = skew(psi), angle theta <= pi), with
    ``c = 1/theta^2 - cot(theta/2) / (2 theta)``: maps the body angular velocity
    to the rate of the rotation vector, ``psi_dot = J_r^-1 omega_b``."""
    psi = np.asarray(psi, dtype=float)
    th = np.linalg.norm(psi, axis=-1)
    small = th < 1e-3
    t = np.where(small, 1.0, th)
    c = np.where(small, 1.0 / 12 + th**2 / 720, 1.0 / t**2 - np.cos(t / 2) / (2 * t * np.sin(t / 2)))
    S = skew(psi)
    return np.eye(3) + 0.5 * S + c[..., None, None] * (S @ S)


def logmap(R):
    """Rotation vectors of rotation matrices (..., 3, 3), angle in [0, pi].

    The angle comes from ``atan2(|w|/2, (tr R - 1)/2)`` (full precision at any
    angle, unlike ``arccos``); beyond 2.5 rad the axis comes from the symmetric
    part ``(R + R^T)/2 - cos(phi) I = (1 - cos(phi)) n n^T``, which stays
    well conditioned up to pi, with its sign from the skew part.
    """
    R = np.asarray(R, dtype=float)
    shape = R.shape[:-2]
    R = R.reshape(-1, 3, 3)
    w = 2.0 * vee(R)
    cos = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    sin = 0.5 * np.linalg.norm(w, axis=-1)
    phi = np.arctan2(sin, cos)
    a = coefficient_functions(phi)[0]
    out = w / (2.0 * np.where(a > 1e-300, a, 1.0))[:, None]
    big = phi > 2.5
    if np.any(big):
        B = 0.5 * (R[big] + np.swapaxes(R[big], 1, 2)) - cos[big, None, None] * np.eye(3)
        col = np.argmax(np.einsum("nii->ni", B), axis=-1)
        n = B[np.arange(len(col)), :, col]
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        sgn = np.sign(np.einsum("ni,ni->n", n, w[big]))
        sgn[sgn == 0] = 1.0
        out[big] = n * (phi[big] * sgn)[:, None]
    return out.reshape(shape + (3,))


def _gc_hc(phi):
    """``gc = (phi - sin phi)/phi^3`` and ``hc = gc'/phi``, for the Jacobian."""
    phi = np.asarray(phi, dtype=float)
    x = phi * phi
    k = np.arange(_NTERMS + 1)
    f3 = np.array([1.0 / factorial(2 * j + 3) for j in k])
    gc = _horner(((-1.0) ** k * f3)[:_NTERMS], x)
    hc = _horner(((-1.0) ** k * 2 * k * f3)[1:], x)
    big = phi >= _SERIES_LIMIT
    if np.any(big):
        p = phi[big]
        gc[big] = (p - np.sin(p)) / p**3
        hc[big] = (p * (1 - np.cos(p)) - 3 * (p - np.sin(p))) / p**5
    return gc, hc


def _apply_series(psi, v, a, b, c, d, e=None, f=None, order=2):
    """``y = v + a psi x v + b psi x (psi x v)`` for coefficient functions
    ``a(phi), b(phi)`` with ``c = a'/phi``, ``d = b'/phi`` (``e = c'/phi``,
    ``f = d'/phi`` for the second derivatives), and its psi-derivatives."""
    a, b, c, d = (x[:, None] for x in (a, b, c, d))
    P = psi[:, None, :]  # (n, 1, 3)
    V = np.broadcast_to(v[None, :, :], (len(psi), len(v), 3))
    pv = np.einsum("nmk,nmk->nm", np.broadcast_to(P, V.shape), V)
    pp = np.einsum("nk,nk->n", psi, psi)[:, None]
    g1 = np.cross(P, V)  # psi x v
    g2 = P * pv[..., None] - V * pp[..., None]  # psi x (psi x v)
    y = V + a[..., None] * g1 + b[..., None] * g2
    I = np.eye(3)
    dg1 = -skew(v)[None]  # d(psi x v)/dpsi
    dg2 = pv[..., None, None] * I + P[..., :, None] * V[..., None, :] - 2.0 * V[..., :, None] * P[..., None, :]
    Pc = P[..., None, :]
    dy = (
        (c[..., None, None] * Pc) * g1[..., :, None]
        + a[..., None, None] * dg1
        + (d[..., None, None] * Pc) * g2[..., :, None]
        + b[..., None, None] * dg2
    )
    if order < 2:
        return y, dy
    e, f = e[:, None], f[:, None]
    # second derivatives, index order [..., component, i, j]
    ddg2 = (
        I[None, None, :, :, None] * V[..., None, None, :]
        + I[None, None, :, None, :] * V[..., None, :, None]
        - 2.0 * V[..., :, None, None] * I[None, None, None, :, :]
    )
    Pi = P[..., None, :, None]
    Pj = P[..., None, None, :]
    dij = I[None, None, None]
    sym = lambda T: T + np.swapaxes(T, -1, -2)  # noqa: E731
    ddy = (
        (e[..., None, None, None] * Pi * Pj + c[..., None, None, None] * dij) * g1[..., :, None, None]
        + c[..., None, None, None] * sym(dg1[..., :, :, None] * Pj)
        + (f[..., None, None, None] * Pi * Pj + d[..., None, None, None] * dij) * g2[..., :, None, None]
        + d[..., None, None, None] * sym(dg2[..., :, :, None] * Pj)
        + b[..., None, None, None] * ddg2
    )
    return y, dy, ddy


def rotate_with_derivatives(psi, v):
    """Rotate body vectors and differentiate with respect to psi.

    Parameters
    ----------
    psi : (n, 3) array
        Rotation vectors [rad].
    v : (m, 3) array
        Body-fixed vectors to rotate (e.g. the unit triad).

    Returns
    -------
    y : (n, m, 3)
        ``exp(skew(psi)) @ v``.
    dy : (n, m, 3, 3)
        ``dy[..., :, i] = d y / d psi_i``.
    ddy : (n, m, 3, 3, 3)
        ``ddy[..., :, i, j] = d^2 y / d psi_i d psi_j``.
    """
    psi = np.asarray(psi, dtype=float)
    coeff = coefficient_functions(np.linalg.norm(psi, axis=-1))
    return _apply_series(psi, np.asarray(v, dtype=float), *coeff, order=2)


def moment_to_generalized(psi, m_body, follower: bool):
    """Generalized force on ``psi`` of a nodal moment, and its psi-derivative.

    With ``R = R_base exp(skew(psi))`` a virtual rotation is
    ``delta theta_body = J_r(psi) delta psi`` (right Jacobian
    ``J_r(psi) = J_l(-psi)``, ``J_l = I + b S + gc S^2``). A follower
    moment fixed in the body, ``m_body``, does the work
    ``m_body . J_r dpsi``: ``g = J_l(psi) m_body``; a dead moment ``m``
    (spatial) has ``m_body0 = R_base^T m`` and, since ``J_l`` commutes with
    ``exp``, ``g = J_r(psi) m_body0 = J_l(-psi) m_body0``.

    Parameters
    ----------
    psi : (n, 3) rotation vectors
    m_body : (n, 3) moments in the base frame [N m]
    follower : bool

    Returns
    -------
    g : (n, 3), dg : (n, 3, 3) with ``dg[:, :, i] = dg/dpsi_i``
    """
    y, dy = moment_maps(psi, follower)
    # y[n, m] = J_l(s psi) e_m: apply to m_body by linearity
    g = np.einsum("nmk,nm->nk", y, m_body)
    dg = np.einsum("nmki,nm->nki", dy, m_body)
    return g, dg


def moment_maps(psi, follower: bool):
    """``(y, dy)``: ``y[n, m] = J_l(s psi) e_m`` (s = 1 follower, -1 dead) and its psi-derivatives,
    the linear maps of :func:`moment_to_generalized` (``g = sum_m y[:, m] m_m``), to apply to several
    moments at one ``psi``."""
    psi = np.asarray(psi, dtype=float)
    phi = np.linalg.norm(psi, axis=-1)
    _, b, _, d, _, _ = coefficient_functions(phi)
    gc, hc = _gc_hc(phi)
    s = 1.0 if follower else -1.0
    return _apply_series(psi, np.eye(3), s * b, gc, s * d, hc, order=1)
