r"""Compiled kernel of the ANCF thin plate (``elements.ancf_thin``): energy, force, tangent.

The same energy as the NumPy kernel, Eq. (40) of DETC2007-34754, point by point: with the
fields ``X = (r_x, r_y, r_xx, r_yy, 2 r_xy)`` at a Gauss point, ``n = r_x x r_y``,
``kappa_k = n . m_k / |n|^p`` (p = 3: Eq. (39); p = 1: the unit normal) and the membrane
Green strains ``eps = ((r_x.r_x - 1)/2, (r_y.r_y - 1)/2, r_x.r_y)``::

    w  = wt (eps^T D_m eps + kappa^T D_b kappa) / 2
    dw = wt (J^T sigma + J_k^T M),                          sigma = D_m eps, M = D_b kappa
    d2w = Z^T mid Z + wt (S (x) I3 + pbar . d2n/dX2)

with the rows ``Z = (d kappa/dX, dn/dX, d mbar/dX, J)`` (12 x 15), ``mbar = sum_k M_k m_k``,
``pbar = d phi/dn (n, mbar)`` and ``mid = wt [[D_b], [phi_nn, phi_nm], [phi_nm, 0], [D_m]]``:
the derivation is the NumPy kernel's (``ANCFThinPlate._point_kernel``). The cell arrays are
``f_ad = sum_p sum_m Phi_ma dw_md`` and ``K_(a d),(b e) = sum_p sum_ml Phi_ma d2w_(m d),(l e) Phi_lb``,
coordinates ``3 a + d`` (nodal vector a, component d).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, fastmath=False, error_model="numpy")
def _point(X, r, wt, Dm, Db, p, g, sc):
    """Energy density at the point of rows ``X[r:r + 5]`` (r_x, r_y, m_1..3) and its gradient
    into ``g[r:r + 5]``; the point's bending quantities into the scratch ``sc`` (9, 3): rows n,
    g = n/|n|^p, kappa, M, mbar, pbar (its rows 6-8, the p_k, are ``_slopes``'s). Returns (w, sig0, sig1, sig2, |n|).
    Scalars, not small arrays: they stay in registers."""
    a0, a1, a2 = X[r, 0], X[r, 1], X[r, 2]  # r_x
    b0, b1, b2 = X[r + 1, 0], X[r + 1, 1], X[r + 1, 2]  # r_y
    e0 = 0.5 * (a0 * a0 + a1 * a1 + a2 * a2 - 1.0)
    e1 = 0.5 * (b0 * b0 + b1 * b1 + b2 * b2 - 1.0)
    e2 = a0 * b0 + a1 * b1 + a2 * b2
    s0 = Dm[0, 0] * e0 + Dm[0, 1] * e1 + Dm[0, 2] * e2
    s1 = Dm[1, 0] * e0 + Dm[1, 1] * e1 + Dm[1, 2] * e2
    s2 = Dm[2, 0] * e0 + Dm[2, 1] * e1 + Dm[2, 2] * e2
    n0 = a1 * b2 - a2 * b1
    n1 = a2 * b0 - a0 * b2
    n2 = a0 * b1 - a1 * b0
    s = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    isp = 1.0 / (s * s * s) if p == 3 else 1.0 / s**p  # |n|^-p
    isp2 = isp / (s * s)
    g0, g1, g2 = n0 * isp, n1 * isp, n2 * isp
    k0 = X[r + 2, 0] * g0 + X[r + 2, 1] * g1 + X[r + 2, 2] * g2
    k1 = X[r + 3, 0] * g0 + X[r + 3, 1] * g1 + X[r + 3, 2] * g2
    k2 = X[r + 4, 0] * g0 + X[r + 4, 1] * g1 + X[r + 4, 2] * g2
    M0 = Db[0, 0] * k0 + Db[0, 1] * k1 + Db[0, 2] * k2
    M1 = Db[1, 0] * k0 + Db[1, 1] * k1 + Db[1, 2] * k2
    M2 = Db[2, 0] * k0 + Db[2, 1] * k1 + Db[2, 2] * k2
    w = 0.5 * wt * (e0 * s0 + e1 * s1 + e2 * s2 + k0 * M0 + k1 * M1 + k2 * M2)
    # mbar = sum M_k m_k; pbar = d phi/dn (n, mbar) = mbar / |n|^p - p (n . mbar) n / |n|^(p+2)
    m0 = M0 * X[r + 2, 0] + M1 * X[r + 3, 0] + M2 * X[r + 4, 0]
    m1 = M0 * X[r + 2, 1] + M1 * X[r + 3, 1] + M2 * X[r + 4, 1]
    m2 = M0 * X[r + 2, 2] + M1 * X[r + 3, 2] + M2 * X[r + 4, 2]
    cm = p * (n0 * m0 + n1 * m1 + n2 * m2) * isp2
    p0, p1, p2 = m0 * isp - cm * n0, m1 * isp - cm * n1, m2 * isp - cm * n2
    # d kappa/dr_x = r_y x p, d kappa/dr_y = p x r_x
    g[r, 0] = wt * (s0 * a0 + s2 * b0 + b1 * p2 - b2 * p1)
    g[r, 1] = wt * (s0 * a1 + s2 * b1 + b2 * p0 - b0 * p2)
    g[r, 2] = wt * (s0 * a2 + s2 * b2 + b0 * p1 - b1 * p0)
    g[r + 1, 0] = wt * (s1 * b0 + s2 * a0 + p1 * a2 - p2 * a1)
    g[r + 1, 1] = wt * (s1 * b1 + s2 * a1 + p2 * a0 - p0 * a2)
    g[r + 1, 2] = wt * (s1 * b2 + s2 * a2 + p0 * a1 - p1 * a0)
    g[r + 2, 0], g[r + 2, 1], g[r + 2, 2] = wt * M0 * g0, wt * M0 * g1, wt * M0 * g2
    g[r + 3, 0], g[r + 3, 1], g[r + 3, 2] = wt * M1 * g0, wt * M1 * g1, wt * M1 * g2
    g[r + 4, 0], g[r + 4, 1], g[r + 4, 2] = wt * M2 * g0, wt * M2 * g1, wt * M2 * g2
    sc[0, 0], sc[0, 1], sc[0, 2] = n0, n1, n2
    sc[1, 0], sc[1, 1], sc[1, 2] = g0, g1, g2
    sc[2, 0], sc[2, 1], sc[2, 2] = k0, k1, k2
    sc[3, 0], sc[3, 1], sc[3, 2] = M0, M1, M2
    sc[4, 0], sc[4, 1], sc[4, 2] = m0, m1, m2
    sc[5, 0], sc[5, 1], sc[5, 2] = p0, p1, p2
    return w, s0, s1, s2, s


@njit(cache=True, fastmath=False, error_model="numpy")
def _slopes(X, r, s, p, sc):
    """p_k = d kappa_k / dn into ``sc[6:9]`` (the tangent's rows)."""
    n0, n1, n2 = sc[0, 0], sc[0, 1], sc[0, 2]
    isp = 1.0 / s**p
    isp2 = isp / (s * s)
    for k in range(3):
        c = p * (X[r + 2 + k, 0] * n0 + X[r + 2 + k, 1] * n1 + X[r + 2 + k, 2] * n2) * isp2
        sc[6 + k, 0] = X[r + 2 + k, 0] * isp - c * n0
        sc[6 + k, 1] = X[r + 2 + k, 1] * isp - c * n1
        sc[6 + k, 2] = X[r + 2 + k, 2] * isp - c * n2


@njit(cache=True, fastmath=False, error_model="numpy")
def _rows(X, sc, Z):
    """The rows ``Z = (d kappa/dX, dn/dX, d mbar/dX, J)`` (12 x 15, columns ``3 field + component``)."""
    rx, ry, gv, Mb = X[0], X[1], sc[1], sc[3]
    Z[:] = 0.0
    for k in range(3):
        q = sc[6 + k]
        Z[k, 0] = ry[1] * q[2] - ry[2] * q[1]
        Z[k, 1] = ry[2] * q[0] - ry[0] * q[2]
        Z[k, 2] = ry[0] * q[1] - ry[1] * q[0]
        Z[k, 3] = q[1] * rx[2] - q[2] * rx[1]
        Z[k, 4] = q[2] * rx[0] - q[0] * rx[2]
        Z[k, 5] = q[0] * rx[1] - q[1] * rx[0]
        for d in range(3):
            Z[k, 3 * (2 + k) + d] = gv[d]
    # dn/dr_x = -[r_y]x, dn/dr_y = [r_x]x
    Z[3, 1], Z[3, 2], Z[4, 0], Z[4, 2], Z[5, 0], Z[5, 1] = ry[2], -ry[1], -ry[2], ry[0], ry[1], -ry[0]
    Z[3, 4], Z[3, 5], Z[4, 3], Z[4, 5], Z[5, 3], Z[5, 4] = -rx[2], rx[1], rx[2], -rx[0], -rx[1], rx[0]
    for k in range(3):
        for i in range(3):
            Z[6 + i, 3 * (2 + k) + i] = Mb[k]
    for d in range(3):
        Z[9, d] = rx[d]
        Z[10, 3 + d] = ry[d]
        Z[11, d] = ry[d]
        Z[11, 3 + d] = rx[d]


@njit(cache=True, fastmath=False, error_model="numpy")
def _middle(sc, s, p, wt, Dm, Db, mid):
    """``mid`` (12 x 12): wt D_b on kappa, wt d2 phi/d(n, mbar)^2 on (n, mbar), wt D_m on eps."""
    n, mbar = sc[0], sc[4]
    sp = s**p
    sp2 = sp * s * s
    nmb = n[0] * mbar[0] + n[1] * mbar[1] + n[2] * mbar[2]
    c4 = p * (p + 2) * nmb / (sp2 * s * s)
    mid[:] = 0.0
    for i in range(3):
        for j in range(3):
            mid[i, j] = wt * Db[i, j]
            mid[9 + i, 9 + j] = wt * Dm[i, j]
            nn = n[i] * n[j]
            mid[3 + i, 3 + j] = wt * (-p / sp2 * (mbar[i] * n[j] + n[i] * mbar[j]) + c4 * nn)
            mid[3 + i, 6 + j] = wt * (-p * nn / sp2)
            mid[6 + i, 3 + j] = wt * (-p * nn / sp2)
        mid[3 + i, 3 + i] -= wt * p * nmb / sp2
        mid[3 + i, 6 + i] += wt / sp
        mid[6 + i, 3 + i] += wt / sp


@njit(cache=True, fastmath=False, error_model="numpy")
def _fields(Pc, ec, X):
    """``X = Pc ec``: (R, A) @ (A, 3), three accumulators per row (vectorizable, no BLAS call)."""
    R, A = Pc.shape
    for r in range(R):
        x0 = x1 = x2 = 0.0
        for a in range(A):
            v = Pc[r, a]
            x0 += v * ec[a, 0]
            x1 += v * ec[a, 1]
            x2 += v * ec[a, 2]
        X[r, 0], X[r, 1], X[r, 2] = x0, x1, x2


@njit(cache=True, fastmath=False, error_model="numpy")
def _gather(Pc, g, out):
    """``out[3 a + d] = sum_r Pc[r, a] g[r, d]``: the cell force of the point gradients."""
    R, A = Pc.shape
    for a in range(A):
        y0 = y1 = y2 = 0.0
        for r in range(R):
            v = Pc[r, a]
            y0 += v * g[r, 0]
            y1 += v * g[r, 1]
            y2 += v * g[r, 2]
        out[3 * a], out[3 * a + 1], out[3 * a + 2] = y0, y1, y2


# the two tangent helpers are inlined into _cell at Numba IR level: called as separate functions
# they made a 16x16 mesh's tangent about 25 % slower
@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _expand_rows(Z, Ph, B, r0):
    """``B[r0:r0 + 12] = Z (Phi (x) I3)``: the point's rows on the cell coordinates ``3 a + d``."""
    A = Ph.shape[1]
    for r in range(12):
        for a in range(A):
            for d in range(3):
                B[r0 + r, 3 * a + d] = Z[r, d] * Ph[0, a] + Z[r, 3 + d] * Ph[1, a] + \
                    Z[r, 6 + d] * Ph[2, a] + Z[r, 9 + d] * Ph[3, a] + Z[r, 12 + d] * Ph[4, a]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _times_middle(mid, B, C, r0):
    """``C[r0:r0 + 12] = mid B[r0:r0 + 12]`` over the nonzero blocks of ``mid`` only: rows 0-2
    (kappa) couple to 0-2, rows 3-8 (n, mbar) to 3-8, rows 9-11 (eps) to 9-11."""
    k = B.shape[1]
    for r in range(12):
        lo = 0 if r < 3 else (3 if r < 9 else 9)
        hi = 3 if r < 3 else (9 if r < 9 else 12)
        for j in range(k):
            acc = 0.0
            for t in range(lo, hi):
                acc += mid[r, t] * B[r0 + t, j]
            C[r0 + r, j] = acc


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def cells(Phi, e, weights, Dm, Db, p, want_tangent, W, f, K, nt=1):
    """Energy ``W`` (n,), force ``f`` (n, 3 A) and, with ``want_tangent``, tangent ``K``
    (n, 3 A, 3 A) of every cell, written in place: ``Phi`` (n, P, 5, A) the field rows,
    ``e`` (n, A, 3) the nodal vectors, ``weights`` (n, P) the |J| dA weights. The cells are
    split into ``nt`` contiguous ranges (one per thread), whose work arrays are allocated once;
    every cell is evaluated alone, so the result does not depend on the thread count."""
    n, P, M, A = Phi.shape
    k = 3 * A
    nt = max(1, min(nt, n))
    for t in prange(nt):
        Xall = np.empty((P * M, 3))
        gall = np.empty((P * M, 3))
        sc = np.empty((9, 3))
        Z = np.empty((12, 3 * M))
        mid = np.empty((12, 12))
        m_t = P * 12 if want_tangent else 0
        B = np.empty((m_t, k))
        C = np.empty((m_t, k))
        Gs = np.empty((A, A))
        Gp = np.empty((A, A, 3))
        for c in range(t * n // nt, (t + 1) * n // nt):
            W[c] = _cell(Phi[c], e[c], weights[c], Dm, Db, p, want_tangent, f[c], K[c] if want_tangent else K[0],
                         Xall, gall, sc, Z, mid, B, C, Gs, Gp)


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell(Phc, ec, wts, Dm, Db, p, want_tangent, fc, Kc, Xall, gall, sc, Z, mid, B, C, Gs, Gp):
    """One cell: returns its energy, writes its force ``fc`` and (``want_tangent``) tangent ``Kc``.

    The tangent is ``B^T C`` over the stacked points (one matrix product), with
    ``B_p = Z_p (Phi_p (x) I3)`` and ``C_p = mid_p B_p``, plus the geometric terms: the
    membrane stresses ``S (x) I3`` and ``pbar . d2n`` (the cross product of the moments'
    normal derivative), summed over the points as scalar and vector A x A arrays."""
    P, M, A = Phc.shape
    Pc = Phc.reshape(P * M, A)
    _fields(Pc, ec, Xall)
    Gs[:] = 0.0  # sum wt (S_ij Phi_ia Phi_jb), i, j in (r_x, r_y)
    Gp[:] = 0.0  # sum wt pbar Phi_0a Phi_1b
    Wc = 0.0
    for q in range(P):
        Ph = Phc[q]
        wt = wts[q]
        w, s0, s1, s2, s = _point(Xall, M * q, wt, Dm, Db, p, gall, sc)
        Wc += w
        if not want_tangent:
            continue
        X = Xall[M * q:M * (q + 1)]
        _slopes(Xall, M * q, s, p, sc)
        _rows(X, sc, Z)
        _middle(sc, s, p, wt, Dm, Db, mid)
        _expand_rows(Z, Ph, B, 12 * q)
        _times_middle(mid, B, C, 12 * q)
        pb = sc[5]
        for a in range(A):
            pa0, pa1 = wt * Ph[0, a], wt * Ph[1, a]
            for b in range(A):
                Gs[a, b] += s0 * pa0 * Ph[0, b] + s1 * pa1 * Ph[1, b] + s2 * (pa0 * Ph[1, b] + pa1 * Ph[0, b])
                for i in range(3):
                    Gp[a, b, i] += pb[i] * pa0 * Ph[1, b]
    _gather(Pc, gall, fc)
    if not want_tangent:
        return Wc
    np.dot(B.T, C, Kc)
    for a in range(A):
        for b in range(A):
            x = Gp[a, b, 0] - Gp[b, a, 0]
            y = Gp[a, b, 1] - Gp[b, a, 1]
            z = Gp[a, b, 2] - Gp[b, a, 2]
            # -[Gp_ab]x + [Gp_ba]x: the pbar . d2n/(dr_x dr_y) pair
            Kc[3 * a, 3 * b + 1] += z
            Kc[3 * a, 3 * b + 2] -= y
            Kc[3 * a + 1, 3 * b] -= z
            Kc[3 * a + 1, 3 * b + 2] += x
            Kc[3 * a + 2, 3 * b] += y
            Kc[3 * a + 2, 3 * b + 1] -= x
            for d in range(3):
                Kc[3 * a + d, 3 * b + d] += Gs[a, b]
    return Wc
