r"""Compiled kernel of the ANCF fully parametrized plates (``elements.ancf.full``: ancf-fp,
ancf-fp-nl): energy, force, tangent.

The same energy as the NumPy kernel, Eqs. (36)-(37) of DETC2007-34754, point by point: with
the rows ``X = (r_x, r_y, r_z)`` of ``F^T`` at a Gauss point (of the plane and the thickness),
``C = X X^T`` and the Green strains in Voigt order
``eps = (E_xx, E_yy, E_zz, 2 E_yz, 2 E_xz, 2 E_xy) = ((C_00 - 1)/2, (C_11 - 1)/2, (C_22 - 1)/2,
C_12, C_02, C_01)``::

    w   = wt eps^T D eps / 2,        s = D eps,  S the symmetric tensor of s
    dw  = wt S X                                  (d w / d X_ai = wt sum_b S_ab X_bi)
    d2w = wt (B^T D B + S (x) I3),   B_k,(a i) = d eps_k / d X_ai

The cell arrays are ``f_(b i) = sum_p sum_a Phi_ab dw_ai`` and
``K = sum_p B_p^T (wt D) B_p + sum_p wt Phi^T S Phi (x) I3`` with ``B_p = B (Phi_p (x) I3)``
on the cell coordinates ``3 b + i`` (nodal vector b, component i): the stacked points' product
is one matrix product.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .ancf_thin import _fields


@njit(cache=True, fastmath=False, error_model="numpy")
def _stress(X, D, eps, s, S):
    """Green strains ``eps`` (Voigt), ``s = D eps`` and the symmetric tensor ``S`` of ``s``."""
    c00 = X[0, 0] * X[0, 0] + X[0, 1] * X[0, 1] + X[0, 2] * X[0, 2]
    c11 = X[1, 0] * X[1, 0] + X[1, 1] * X[1, 1] + X[1, 2] * X[1, 2]
    c22 = X[2, 0] * X[2, 0] + X[2, 1] * X[2, 1] + X[2, 2] * X[2, 2]
    eps[0], eps[1], eps[2] = 0.5 * (c00 - 1.0), 0.5 * (c11 - 1.0), 0.5 * (c22 - 1.0)
    eps[3] = X[1, 0] * X[2, 0] + X[1, 1] * X[2, 1] + X[1, 2] * X[2, 2]
    eps[4] = X[0, 0] * X[2, 0] + X[0, 1] * X[2, 1] + X[0, 2] * X[2, 2]
    eps[5] = X[0, 0] * X[1, 0] + X[0, 1] * X[1, 1] + X[0, 2] * X[1, 2]
    for k in range(6):
        acc = 0.0
        for m in range(6):
            acc += D[k, m] * eps[m]
        s[k] = acc
    S[0, 0], S[1, 1], S[2, 2] = s[0], s[1], s[2]
    S[1, 2] = S[2, 1] = s[3]
    S[0, 2] = S[2, 0] = s[4]
    S[0, 1] = S[1, 0] = s[5]


@njit(cache=True, fastmath=False, error_model="numpy")
def _strain_rows(X, Ph, B, r0):
    """``B[r0:r0 + 6]``: the derivatives of the six strains on the cell coordinates ``3 b + i``."""
    A = Ph.shape[1]
    # (strain, first row a, second row a'): d eps_k / d X_ai = X_a'i (a diagonal strain: a' = a)
    pairs = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
    for k in range(6):
        a, c = pairs[k]
        for b in range(A):
            pa, pc = Ph[a, b], Ph[c, b]
            for i in range(3):
                if a == c:
                    B[r0 + k, 3 * b + i] = pa * X[a, i]
                else:
                    B[r0 + k, 3 * b + i] = pa * X[c, i] + pc * X[a, i]


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def cells(Phi, e, weights, D, want_tangent, W, f, K, nt=1):
    """Energy ``W`` (n,), force ``f`` (n, 3 A) and, with ``want_tangent``, tangent ``K``
    (n, 3 A, 3 A) of every cell, written in place: ``Phi`` (n, P, 3, A) the gradient rows of the
    shape functions, ``e`` (n, A, 3) the nodal vectors, ``weights`` (n, P). The cells are split
    into ``nt`` contiguous ranges (one per thread) with their own work arrays; every cell is
    evaluated alone, so the result does not depend on the thread count."""
    n, P, _, A = Phi.shape
    k = 3 * A
    nt = max(1, min(nt, n))
    for t in prange(nt):
        X = np.empty((3, 3))
        eps = np.empty(6)
        s = np.empty(6)
        S = np.empty((3, 3))
        g = np.empty((3, 3))
        m_t = 6 * P if want_tangent else 0
        B = np.empty((m_t, k))
        C = np.empty((m_t, k))
        Gs = np.empty((A, A))
        T = np.empty((3, A))
        for c in range(t * n // nt, (t + 1) * n // nt):
            W[c] = _cell(Phi[c], e[c], weights[c], D, want_tangent, f[c], K[c] if want_tangent else K[0],
                         X, eps, s, S, g, B, C, Gs, T)


@njit(cache=True, fastmath=False, error_model="numpy")
def _point_force(Ph, X, S, wt, g, fc):
    """Add the point's ``sum_a Phi_ab (wt S X)_ai`` to the cell force ``fc``."""
    A = Ph.shape[1]
    for a in range(3):
        for i in range(3):
            g[a, i] = wt * (S[a, 0] * X[0, i] + S[a, 1] * X[1, i] + S[a, 2] * X[2, i])
    for b in range(A):
        for i in range(3):
            fc[3 * b + i] += Ph[0, b] * g[0, i] + Ph[1, b] * g[1, i] + Ph[2, b] * g[2, i]


@njit(cache=True, fastmath=False, error_model="numpy")
def _point_tangent(X, Ph, D, S, wt, B, C, Gs, T, r0):
    """The point's strain rows ``B[r0:r0 + 6]``, ``C = wt D B`` there, and its geometric part
    ``sum_ab wt S_ab Phi_a,b1 Phi_b,b2`` added to ``Gs``."""
    A = Ph.shape[1]
    _strain_rows(X, Ph, B, r0)
    for r in range(6):
        for j in range(B.shape[1]):
            acc = 0.0
            for m in range(6):
                acc += D[r, m] * B[r0 + m, j]
            C[r0 + r, j] = wt * acc
    for a in range(3):
        for b2 in range(A):
            T[a, b2] = wt * (S[a, 0] * Ph[0, b2] + S[a, 1] * Ph[1, b2] + S[a, 2] * Ph[2, b2])
    for b1 in range(A):
        p0, p1, p2 = Ph[0, b1], Ph[1, b1], Ph[2, b1]
        for b2 in range(A):
            Gs[b1, b2] += p0 * T[0, b2] + p1 * T[1, b2] + p2 * T[2, b2]


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell(Phc, ec, wts, D, want_tangent, fc, Kc, X, eps, s, S, g, B, C, Gs, T):
    """One cell: returns its energy, writes its force ``fc`` and (``want_tangent``) tangent ``Kc``."""
    P, _, A = Phc.shape
    fc[:] = 0.0
    Gs[:] = 0.0
    Wc = 0.0
    for q in range(P):
        Ph = Phc[q]
        wt = wts[q]
        _fields(Ph, ec, X)  # X = Ph ec: the rows r_x, r_y, r_z at the point
        _stress(X, D, eps, s, S)
        acc = 0.0
        for m in range(6):
            acc += eps[m] * s[m]
        Wc += 0.5 * wt * acc
        _point_force(Ph, X, S, wt, g, fc)
        if want_tangent:
            _point_tangent(X, Ph, D, S, wt, B, C, Gs, T, 6 * q)
    if not want_tangent:
        return Wc
    np.dot(B.T, C, Kc)
    for a in range(A):
        for b in range(A):
            for d in range(3):
                Kc[3 * a + d, 3 * b + d] += Gs[a, b]
    return Wc
