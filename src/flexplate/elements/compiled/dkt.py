r"""Compiled kernels of the large-rotation triangles ``dkt-spacar`` and ``dkt-batoz``.

The same energy as the NumPy kernel of ``elements.dkt.spacar`` (Sec. 2 of DETC2007-34754)::

    W = eps^T S eps / 2 + k/2 sum_i phi_i^2
    eps = ((l_e.l_e - L_e^2) / (2 L_e), s_k c_k ez_nd(k) . l_e(k))     Eqs. (1), (2)
    f   = D^T S eps + k sum_i phi_i dphi_i                          Eq. (17)
    K   = D^T S D + sum_i s_i d2eps_i + (drilling)                  Eq. (18)

with the drilling angle ``phi_i = arg z_i``, ``z_i = (ex_i - i ey_i) . sum_a w_ia l_a`` and
``dphi = Im(dz / z)``, ``d2phi = Im(d2z / z - dz dz^T / z^2)`` (the NumPy kernel's
``_drilling``), and ``c_k = 1`` (Eq. 2) or ``L_e / |l_e|`` (``bending_strain = "unit-edge"``).
The two elements differ only in ``S_bending``, an input here.

Two passes: :func:`node_axes` rotates the three base axes of every node and differentiates them
twice in its rotation vector (``rotations.rotate_with_derivatives`` with the base frame applied),
once per node rather than once per cell node; :func:`cells` evaluates each cell alone, in
``prange`` over one contiguous range of cells per thread, so the result does not depend on the
thread count. The inertia terms are in ``compiled.dkt_inertia``.
"""

from __future__ import annotations

import math
import weakref

import numpy as np
from numba import njit, prange

from ...rotations import _COEFFS, _SERIES_LIMIT

COEFFS = np.ascontiguousarray(np.array(_COEFFS, dtype=float))  # (6, terms): a, b, c, d, e, f
LIMIT = float(_SERIES_LIMIT)

# edge e = r[PLUS[e]] - r[MINUS[e]]; bending strain k = SIGN[k] ez[NODE[k]] . l[EDGE[k]]
_PLUS = np.array([2, 0, 1])
_MINUS = np.array([1, 2, 0])
_EDGE = np.array([0, 0, 1, 1, 2, 2])
_NODE = np.array([1, 2, 2, 0, 0, 1])
_SIGN = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])


@njit(cache=True, fastmath=False, error_model="numpy")
def _coefficients(phi, coef, limit, out):
    """``(a, b, c, d, e, f)`` of the exponential map at the angle ``phi`` into ``out`` (6,): the
    Taylor series below ``limit`` (Horner, as ``rotations.coefficient_functions``), else closed forms."""
    if phi < limit:
        x = phi * phi
        m = coef.shape[1]
        for r in range(6):
            acc = 0.0
            for j in range(m - 1, -1, -1):
                acc = acc * x + coef[r, j]
            out[r] = acc
    else:
        s, co = math.sin(phi), math.cos(phi)
        p2 = phi * phi
        out[0] = s / phi
        out[1] = (1 - co) / p2
        out[2] = (phi * co - s) / (p2 * phi)
        out[3] = (phi * s + 2 * co - 2) / (p2 * p2)
        out[4] = (-p2 * s - 3 * phi * co + 3 * s) / (p2 * p2 * phi)
        out[5] = (p2 * co - 5 * phi * s - 8 * co + 8) / (p2 * p2 * p2)


@njit(cache=True, fastmath=False, error_model="numpy")
def _node(psi, Rb, coef, limit, order, cf, g1, dg1, y, dy, ddy, E, dE, ddE):
    """Base axes ``m`` of one node, ``E[m] = Rb exp(psi) e_m``, and their psi-derivatives
    ``dE[m][:, i]``, ``ddE[m][:, i, j]`` (``order`` 2), written into ``E``, ``dE``, ``ddE``."""
    p0, p1, p2 = psi[0], psi[1], psi[2]
    pp = p0 * p0 + p1 * p1 + p2 * p2
    _coefficients(math.sqrt(pp), coef, limit, cf)
    a, b, c, d, e, f = cf[0], cf[1], cf[2], cf[3], cf[4], cf[5]
    for m in range(3):
        pv = psi[m]
        # g1 = psi x e_m, g2 = psi (psi . e_m) - e_m pp
        g1[:] = 0.0
        g1[(m + 1) % 3] = psi[(m + 2) % 3]
        g1[(m + 2) % 3] = -psi[(m + 1) % 3]
        dg1[:] = 0.0  # d g1 / d psi = -[e_m]x
        dg1[(m + 1) % 3, (m + 2) % 3] = 1.0
        dg1[(m + 2) % 3, (m + 1) % 3] = -1.0
        for k in range(3):
            g2 = psi[k] * pv - (pp if k == m else 0.0)
            y[k] = (1.0 if k == m else 0.0) + a * g1[k] + b * g2
            for i in range(3):
                dg2 = (pv if k == i else 0.0) + (psi[k] if i == m else 0.0) - (2.0 * psi[i] if k == m else 0.0)
                dy[k, i] = c * psi[i] * g1[k] + a * dg1[k, i] + d * psi[i] * g2 + b * dg2
                if order > 1:
                    for j in range(i, 3):  # symmetric in (i, j)
                        dg2j = (pv if k == j else 0.0) + (psi[k] if j == m else 0.0) - \
                            (2.0 * psi[j] if k == m else 0.0)
                        dij = 1.0 if i == j else 0.0
                        ddg2 = ((1.0 if (k == i and j == m) else 0.0)
                                + (1.0 if (k == j and i == m) else 0.0) - (2.0 * dij if k == m else 0.0))
                        ddy[k, i, j] = ((e * psi[i] * psi[j] + c * dij) * g1[k]
                                        + c * (dg1[k, i] * psi[j] + dg1[k, j] * psi[i])
                                        + (f * psi[i] * psi[j] + d * dij) * g2
                                        + d * (dg2 * psi[j] + dg2j * psi[i]) + b * ddg2)
                        ddy[k, j, i] = ddy[k, i, j]
        for r in range(3):
            acc = 0.0
            for k in range(3):
                acc += Rb[r, k] * y[k]
            E[m, r] = acc
            for i in range(3):
                acc = 0.0
                for k in range(3):
                    acc += Rb[r, k] * dy[k, i]
                dE[m, r, i] = acc
                if order > 1:
                    for j in range(i, 3):
                        acc = 0.0
                        for k in range(3):
                            acc += Rb[r, k] * ddy[k, i, j]
                        ddE[m, r, i, j] = acc
                        ddE[m, r, j, i] = acc


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def node_axes(psi, frames, coef, limit, order, E, dE, ddE, nt=1):
    """The rotated base axes of every node (m, 3 axes, 3), their first (m, 3, 3, 3) and, with
    ``order`` 2, second (m, 3, 3, 3, 3) psi-derivatives, written in place (``ddE`` may be a
    one-node dummy for ``order`` 1). ``nt`` contiguous ranges of nodes, one per thread."""
    n = psi.shape[0]
    nt = max(1, min(nt, n))
    for t in prange(nt):
        cf = np.empty(6)
        g1 = np.empty(3)
        dg1 = np.empty((3, 3))
        y = np.empty(3)
        dy = np.empty((3, 3))
        ddy = np.empty((3, 3, 3))
        for v in range(t * n // nt, (t + 1) * n // nt):
            _node(psi[v], frames[v], coef, limit, order, cf, g1, dg1, y, dy, ddy, E[v], dE[v], ddE[v] if order > 1 else ddE[0])


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _strains(c, cn, x, E, L, unit, r, l, eps, ub):
    """Positions ``r``, edges ``l`` and strains ``eps`` (9,) of cell ``c`` (nodes ``cn[c]``); with
    ``unit``, per bending strain ``ub[k] = (ez.l, c_k, 1 / |l|^2)`` (not written otherwise)."""
    for p in range(3):
        for d in range(3):
            r[p, d] = x[c, 6 * p + d]
    for e in range(3):
        ll = 0.0
        for d in range(3):
            l[e, d] = r[_PLUS[e], d] - r[_MINUS[e], d]
            ll += l[e, d] * l[e, d]
        eps[e] = (ll - L[c, e] * L[c, e]) / (2 * L[c, e])
    for k in range(6):
        v, e = cn[c, _NODE[k]], _EDGE[k]
        u = E[v, 2, 0] * l[e, 0] + E[v, 2, 1] * l[e, 1] + E[v, 2, 2] * l[e, 2]
        if unit:
            r2 = l[e, 0] * l[e, 0] + l[e, 1] * l[e, 1] + l[e, 2] * l[e, 2]
            ub[k, 0], ub[k, 1], ub[k, 2] = u, L[c, e] / math.sqrt(r2), 1.0 / r2
            u *= ub[k, 1]
        eps[3 + k] = _SIGN[k] * u


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _rows(c, cn, E, dE, L, l, unit, ub, gm, gb, hb):
    """The strain gradients in the edge and rotation coordinates ``y = (l_0, l_1, l_2, psi_0,
    psi_1, psi_2)``: ``d eps_e / d l_e = gm[e]``, ``d eps_3+k / d l_EDGE[k] = gb[k]`` and
    ``d eps_3+k / d psi_NODE[k] = hb[k]`` (every other entry zero)."""
    for e in range(3):
        for d in range(3):
            gm[e, d] = l[e, d] / L[c, e]
    for k in range(6):
        e, s = _EDGE[k], _SIGN[k]
        w = 0.0
        if unit:  # the scale's share: d(c u)/dl = c (ez - u l / |l|^2)
            s, w = s * ub[k, 1], ub[k, 0] * ub[k, 2]
        v = cn[c, _NODE[k]]  # (indices, not views: a view costs Numba a reference count)
        for d in range(3):
            gb[k, d] = s * (E[v, 2, d] - w * l[e, d])
            hb[k, d] = s * (l[e, 0] * dE[v, 2, 0, d] + l[e, 1] * dE[v, 2, 1, d] + l[e, 2] * dE[v, 2, 2, d])


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _material(c, Sm, Sb, gm, gb, hb, SV, Ky):
    """``Ky = D^T S D`` in the coordinates ``y`` (18 x 18, overwritten): the membrane rows have
    three entries, the bending rows six, so ``SV = S D`` (a 9 x 18 scratch) and then
    ``D^T SV`` row by row over the nonzero entries only."""
    SV[:] = 0.0
    for a in range(3):
        for b in range(3):
            s = Sm[c, a, b]
            for d in range(3):
                SV[a, 3 * b + d] += s * gm[b, d]
    for a in range(6):
        for b in range(6):
            s = Sb[c, a, b]
            eb, rb = 3 * _EDGE[b], 9 + 3 * _NODE[b]
            for d in range(3):
                SV[3 + a, eb + d] += s * gb[b, d]
                SV[3 + a, rb + d] += s * hb[b, d]
    Ky[:] = 0.0
    for a in range(3):
        for d in range(3):
            g = gm[a, d]
            for y in range(9):
                Ky[3 * a + d, y] += g * SV[a, y]
    for a in range(6):
        ea, ra = 3 * _EDGE[a], 9 + 3 * _NODE[a]
        for d in range(3):
            g, h = gb[a, d], hb[a, d]
            for y in range(18):
                v = SV[3 + a, y]
                Ky[ea + d, y] += g * v
                Ky[ra + d, y] += h * v


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _geometric(c0, cn, E, dE, ddE, L, l, ub, unit, sig, Ky):
    """``Ky += sum_i s_i d2 eps_i / dy2`` (the second term of Eq. 18) in the coordinates ``y``;
    ``unit``: with the terms of the unit-edge scale ``c_k = L_e / |l_e|``."""
    for e in range(3):
        c = sig[e] / L[c0, e]
        for d in range(3):
            Ky[3 * e + d, 3 * e + d] += c
    for k in range(6):
        e, sk = 3 * _EDGE[k], _SIGN[k] * sig[3 + k]
        rc = 9 + 3 * _NODE[k]
        v, b = cn[c0, _NODE[k]], _EDGE[k]
        l0, l1, l2 = l[b, 0], l[b, 1], l[b, 2]
        if unit:
            sk *= ub[k, 1]
            u, r2 = ub[k, 0], ub[k, 2]
            for a in range(3):
                for d in range(3):
                    # d2(c u)/dl2 = c / |l|^2 (-(ez l^T + l ez^T) - u I + 3 u l l^T / |l|^2)
                    val = -(E[v, 2, a] * l[b, d] + l[b, a] * E[v, 2, d]) + 3.0 * u * r2 * l[b, a] * l[b, d]
                    if a == d:
                        val -= u
                    Ky[e + a, e + d] += sk * r2 * val
        for i in range(3):
            if unit:  # the scale's part of d2(c u)/dl dpsi: -c l (l . dez/dpsi) / |l|^2
                lg = ub[k, 2] * (l0 * dE[v, 2, 0, i] + l1 * dE[v, 2, 1, i] + l2 * dE[v, 2, 2, i])
                for a in range(3):
                    g = sk * (dE[v, 2, a, i] - lg * l[b, a])
                    Ky[e + a, rc + i] += g
                    Ky[rc + i, e + a] += g
            else:
                for a in range(3):
                    g = sk * dE[v, 2, a, i]
                    Ky[e + a, rc + i] += g
                    Ky[rc + i, e + a] += g
            for j in range(3):
                Ky[rc + i, rc + j] += sk * (l0 * ddE[v, 2, 0, i, j] + l1 * ddE[v, 2, 1, i, j] + l2 * ddE[v, 2, 2, i, j])


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _drill_node(c, i, v, E, dE, l, Wr, Wi, zr, zi):
    """``z_i`` of cell node ``i`` (node ``v``) and ``dz_i / dy / z_i`` into ``zr + i zi`` (18,):
    the edges ``dz_i / dl_a = w_ia t_i``, the node's rotation ``dz_i / dpsi_i = Wl . dt_i``
    (``t = ex - i ey``, ``Wl = sum_a w_ia l_a``). Returns ``(z, 1 / z, Wl_0, Wl_1, Wl_2)``."""
    w0 = 0.0 + 0.0j
    w1 = 0.0 + 0.0j
    w2 = 0.0 + 0.0j
    for a in range(3):
        w = Wr[c, i, a] + 1j * Wi[c, i, a]
        w0 += w * l[a, 0]
        w1 += w * l[a, 1]
        w2 += w * l[a, 2]
    z = (E[v, 0, 0] - 1j * E[v, 1, 0]) * w0 + (E[v, 0, 1] - 1j * E[v, 1, 1]) * w1 + (E[v, 0, 2] - 1j * E[v, 1, 2]) * w2
    # 1 / z by its conjugate (Numba's complex division guards against overflow, at several
    # times the cost); z = 0 at a degenerate iterate only: non-finite, the Newton step is cut
    zz = z.real * z.real + z.imag * z.imag
    u = z.real / zz - 1j * (z.imag / zz)
    for a in range(3):
        w = (Wr[c, i, a] + 1j * Wi[c, i, a]) * u
        for d in range(3):
            g = w * (E[v, 0, d] - 1j * E[v, 1, d])
            zr[3 * a + d], zi[3 * a + d] = g.real, g.imag
    for j in range(3):
        g = (w0 * (dE[v, 0, 0, j] - 1j * dE[v, 1, 0, j]) + w1 * (dE[v, 0, 1, j] - 1j * dE[v, 1, 1, j])
             + w2 * (dE[v, 0, 2, j] - 1j * dE[v, 1, 2, j])) * u
        zr[9 + 3 * i + j], zi[9 + 3 * i + j] = g.real, g.imag
    return z, u, w0, w1, w2


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _drilling(c, cn, E, dE, ddE, l, kd, Wr, Wi, want_tangent, fy, Ky, zr, zi, idx):
    """Drilling energy ``kd/2 sum_i phi_i^2`` of the cell (returned); its force added to ``fy``
    and, with ``want_tangent``, its tangent ``kd dphi dphi^T + kd phi d2phi`` to ``Ky``,
    ``d2phi = Im(d2z / z - dz dz^T / z^2)``, over the 12 coordinates each ``z_i`` depends on."""
    Wc = 0.0
    for i in range(3):
        v = cn[c, i]
        z, u, w0, w1, w2 = _drill_node(c, i, v, E, dE, l, Wr, Wi, zr, zi)
        phi = math.atan2(z.imag, z.real)
        Wc += 0.5 * kd * phi * phi
        kphi = kd * phi
        for t in range(9):
            idx[t] = t
        for j in range(3):
            idx[9 + j] = 9 + 3 * i + j
        for t in range(12):
            fy[idx[t]] += kphi * zi[idx[t]]
        if not want_tangent:
            continue
        # kd Im_x Im_y - kphi Im(g_x g_y) = Im_x (kd Im_y - kphi Re_y) - Re_x (kphi Im_y), symmetric
        for s in range(12):
            x = idx[s]
            a, b = zi[x], zr[x]
            for t in range(s, 12):
                y = idx[t]
                val = a * (kd * zi[y] - kphi * zr[y]) - b * (kphi * zi[y])
                Ky[x, y] += val
                if t != s:
                    Ky[y, x] += val
        _d2z(c, i, v, dE, ddE, Wr, Wi, kphi * u, w0, w1, w2, Ky)
    return Wc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _d2z(c, i, v, dE, ddE, Wr, Wi, cz, w0, w1, w2, Ky):
    """``Ky += Im(cz d2z_i)`` (``cz = s_i / z_i``): the edge-rotation and rotation-rotation blocks
    of ``s_i d2phi_i`` that come from the second derivative of ``z_i``."""
    ri = 9 + 3 * i
    # Im(c x) = c.re x.im + c.im x.re, with t = ex - i ey: the real arithmetic of the blocks
    for a in range(3):
        ca = cz * (Wr[c, i, a] + 1j * Wi[c, i, a])
        cr, ci = ca.real, ca.imag
        for cc in range(3):
            for j in range(3):
                B = ci * dE[v, 0, cc, j] - cr * dE[v, 1, cc, j]
                Ky[3 * a + cc, ri + j] += B
                Ky[ri + j, 3 * a + cc] += B
    c0, c1, c2 = cz * w0, cz * w1, cz * w2
    for j in range(3):
        for k in range(j, 3):
            val = (c0.imag * ddE[v, 0, 0, j, k] - c0.real * ddE[v, 1, 0, j, k]
                   + c1.imag * ddE[v, 0, 1, j, k] - c1.real * ddE[v, 1, 1, j, k]
                   + c2.imag * ddE[v, 0, 2, j, k] - c2.real * ddE[v, 1, 2, j, k])
            Ky[ri + j, ri + k] += val
            if k != j:
                Ky[ri + k, ri + j] += val


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _andes_angles(c, cn, E, dE, l, Wr, Wi, zr, zi, za, zw):
    """The drilling angles of the cell into ``za[:, 24]`` and, per node, ``dz_i / z_i`` on its 12
    coordinates (9 edges, its 3 rotations) into ``za[i, :12] + i za[i, 12:24]``; ``zw[i] = (1 / z_i,
    Wl_i)`` (3, 4, complex) for :func:`_d2z`."""
    for i in range(3):
        v = cn[c, i]
        z, u, w0, w1, w2 = _drill_node(c, i, v, E, dE, l, Wr, Wi, zr, zi)
        za[i, 24] = math.atan2(z.imag, z.real)
        zw[i, 0], zw[i, 1], zw[i, 2], zw[i, 3] = u, w0, w1, w2
        for t in range(9):
            za[i, t], za[i, 12 + t] = zr[t], zi[t]
        for j in range(3):
            za[i, 9 + j], za[i, 21 + j] = zr[9 + 3 * i + j], zi[9 + 3 * i + j]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _yi(i, t):
    """The coordinate ``y`` of entry ``t`` (0..11) of node ``i``'s drilling gradient."""
    return t if t < 9 else 9 + 3 * i + (t - 9)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _andes(c, cn, dE, ddE, Wr, Wi, Sop, eps, gm, za, zw, want_tangent, fy, Ky):
    """The OPT membrane's drilling terms (``elements.dkt.andes``): energy ``e^T S_ep phi +
    phi^T S_pp phi / 2`` (returned), force ``dphi^T sphi`` (``sphi = S_ep^T e + S_pp phi``) into
    ``fy`` and, with ``want_tangent``, ``dphi^T S_pp dphi``, the coupling ``De^T S_ep dphi`` and its
    transpose, and ``sum_i sphi_i d2phi_i`` into ``Ky``. The membrane stresses' share ``S_ep phi``
    is the caller's."""
    W = 0.0
    for i in range(3):
        acc = 0.0
        for e in range(3):
            W += eps[e] * Sop[c, 0, e, i] * za[i, 24]
            acc += Sop[c, 0, e, i] * eps[e]
        for j in range(3):
            W += 0.5 * za[i, 24] * Sop[c, 1, i, j] * za[j, 24]
            acc += Sop[c, 1, i, j] * za[j, 24]
        for t in range(12):
            fy[_yi(i, t)] += acc * za[i, 12 + t]
        if not want_tangent:
            continue
        for s in range(12):  # -Im(sphi_i dz dz^T / z^2)
            x = _yi(i, s)
            for t in range(12):
                Ky[x, _yi(i, t)] -= acc * (za[i, s] * za[i, 12 + t] + za[i, 12 + s] * za[i, t])
        _d2z(c, i, cn[c, i], dE, ddE, Wr, Wi, acc * zw[i, 0], zw[i, 1], zw[i, 2], zw[i, 3], Ky)
        for j in range(3):
            k = Sop[c, 1, i, j]
            for s in range(12):
                x, a = _yi(i, s), k * za[i, 12 + s]
                for t in range(12):
                    Ky[x, _yi(j, t)] += a * za[j, 12 + t]
        for e in range(3):
            k = Sop[c, 0, e, i]
            for d in range(3):
                g = k * gm[e, d]
                for t in range(12):
                    y = _yi(i, t)
                    Ky[3 * e + d, y] += g * za[i, 12 + t]
                    Ky[y, 3 * e + d] += g * za[i, 12 + t]
    return W


# the coordinates of y per element coordinate 6 node + dof: a node's position enters the edge
# it heads (+) and the edge it tails (-); a rotation is its own coordinate (second index -1)
_Y_PLUS = np.array([3 * 1 + 0, 3 * 1 + 1, 3 * 1 + 2, 9, 10, 11, 3 * 2 + 0, 3 * 2 + 1, 3 * 2 + 2, 12, 13, 14,
                    0, 1, 2, 15, 16, 17])
_Y_MINUS = np.array([3 * 2 + 0, 3 * 2 + 1, 3 * 2 + 2, -1, -1, -1, 0, 1, 2, -1, -1, -1, 3, 4, 5, -1, -1, -1])


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _to_nodes(c, fy, Ky, want_tangent, f, K, Kx):
    """``f = T^T fy``, ``K = T^T Ky T``: from the coordinates ``y`` to the cell's, ``l_a = r_PLUS[a]
    - r_MINUS[a]``; ``Kx`` an 18 x 18 scratch."""
    for x in range(18):
        p, m = _Y_PLUS[x], _Y_MINUS[x]
        f[c, x] = fy[p] - fy[m] if m >= 0 else fy[p]
    if not want_tangent:
        return
    for x in range(18):
        p, m = _Y_PLUS[x], _Y_MINUS[x]
        if m >= 0:
            for y in range(18):
                Kx[x, y] = Ky[p, y] - Ky[m, y]
        else:
            for y in range(18):
                Kx[x, y] = Ky[p, y]
    for x in range(18):
        for y in range(18):
            p, m = _Y_PLUS[y], _Y_MINUS[y]
            K[c, x, y] = Kx[x, p] - Kx[x, m] if m >= 0 else Kx[x, p]


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def cells(cells_nodes, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, drilling, want_tangent, W, f, K, nt, unit, andes, Sop):
    """Energy ``W`` (n,), force ``f`` (n, 18) and, with ``want_tangent``, tangent ``K``
    (n, 18, 18) of every cell, written in place. ``cells_nodes`` (n, 3) the cells' nodes into
    the nodal axes ``E``, ``dE``, ``ddE`` of :func:`node_axes`; ``x`` (n, 18) the cells'
    coordinates; ``L`` (n, 3) the reference edge lengths, ``Sm`` (n, 3, 3) and ``Sb`` (n, 6, 6)
    the stiffnesses, ``kd`` (n,) the drilling stiffness and ``Wr + i Wi`` (n, 3, 3) its complex
    edge weights; ``unit`` the unit-edge bending strain; ``andes`` the OPT membrane with its
    matrices ``Sop = (S_ep, S_pp)`` (n, 2, 3, 3; ``elements.dkt.andes``) in place of the drilling penalty. The
    cells are split into ``nt`` contiguous ranges, one per thread."""
    n = x.shape[0]
    nt = max(1, min(nt, n))
    for t in prange(nt):
        r, l, gm = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
        gb, hb = np.empty((6, 3)), np.empty((6, 3))
        eps, sig = np.empty(9), np.empty(9)
        ub = np.empty((6, 3))
        za = np.empty((3, 25))
        zw = np.empty((3, 4), dtype=np.complex128)
        fy = np.empty(18)
        zr, zi = np.empty(18), np.empty(18)
        idx = np.empty(12, dtype=np.int64)
        SV = np.empty((9, 18))
        Ky = np.empty((18, 18))
        Kx = np.empty((18, 18))
        for c in range(t * n // nt, (t + 1) * n // nt):
            W[c] = _cell(c, cells_nodes, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, drilling, want_tangent, f, K,
                         r, l, gm, gb, hb, eps, sig, fy, zr, zi, idx, SV, Ky, Kx, unit, ub, andes, Sop, za, zw)


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell(c, cn, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, drilling, want_tangent, f, K, r, l, gm, gb, hb, eps, sig, fy,
          zr, zi, idx, SV, Ky, Kx, unit, ub, andes, Sop, za, zw):
    """Cell ``c``: returns its energy, writes its force ``f[c]`` and (``want_tangent``) tangent
    ``K[c]``, computed in the edge and rotation coordinates ``y`` (each strain depends on one
    edge). Indices, not views (``x[c]``): a view costs Numba a reference count."""
    _strains(c, cn, x, E, L, unit, r, l, eps, ub)
    for a in range(3):
        sig[a] = Sm[c, a, 0] * eps[0] + Sm[c, a, 1] * eps[1] + Sm[c, a, 2] * eps[2]
    for a in range(6):
        acc = 0.0
        for b in range(6):
            acc += Sb[c, a, b] * eps[3 + b]
        sig[3 + a] = acc
    Wc = 0.0
    for a in range(9):
        Wc += eps[a] * sig[a]
    Wc *= 0.5
    if andes:  # the OPT membrane: the drilling angles' share of the membrane stresses first
        _andes_angles(c, cn, E, dE, l, Wr, Wi, zr, zi, za, zw)
        for a in range(3):
            sig[a] += Sop[c, 0, a, 0] * za[0, 24] + Sop[c, 0, a, 1] * za[1, 24] + Sop[c, 0, a, 2] * za[2, 24]
    _rows(c, cn, E, dE, L, l, unit, ub, gm, gb, hb)
    fy[:] = 0.0
    for d in range(3):
        for e in range(3):
            fy[3 * e + d] += sig[e] * gm[e, d]
        for k in range(6):
            fy[3 * _EDGE[k] + d] += sig[3 + k] * gb[k, d]
            fy[9 + 3 * _NODE[k] + d] += sig[3 + k] * hb[k, d]
    if want_tangent:
        _material(c, Sm, Sb, gm, gb, hb, SV, Ky)
        _geometric(c, cn, E, dE, ddE, L, l, ub, unit, sig, Ky)
    if andes:
        Wc += _andes(c, cn, dE, ddE, Wr, Wi, Sop, eps, gm, za, zw, want_tangent, fy, Ky)
    elif drilling:
        Wc += _drilling(c, cn, E, dE, ddE, l, kd[c], Wr, Wi, want_tangent, fy, Ky, zr, zi, idx)
    _to_nodes(c, fy, Ky, want_tangent, f, K, Kx)
    return Wc


# -- the element's side ------------------------------------------------------------------------
def _arrays(el):
    """The element's constant cell arrays, contiguous, made on its first compiled call."""
    a = el.__dict__.get("_compiled_arrays")
    if a is None:
        Wd = el._drill_weights()
        c = np.ascontiguousarray
        a = (c(el.mesh.cells, dtype=np.int64), c(el.length, dtype=float), c(el.S_membrane, dtype=float),
             c(el.S_bending, dtype=float), c(el.drill_stiffness, dtype=float), c(Wd.real), c(Wd.imag))
        el._compiled_arrays = a
    return a


_NO_ANDES = np.zeros((1, 2, 3, 3))  # the OPT matrices' placeholder for the other membrane

#: nodes up to which the axes of the last state are kept (a Newton iteration evaluates the
#: stiffness, the mass, the convective and the gravity terms of one element, or one chunk, at one
#: state): one state of one element only, 650 bytes a node
CACHED_NODES = 20000
_LAST: list = [None]


def axes(el, q, order):
    """``(E, dE, ddE)``: the rotated base axes of the element's nodes at ``q`` and their
    psi-derivatives (``ddE`` a dummy for ``order`` 1), in the element's current frames; those
    of the last call again when it was the same element, ``q`` and frames (read-only)."""
    from . import threads_for

    x = np.asarray(q, dtype=float).reshape(-1, 6)
    m = len(x)
    last = _LAST[0]
    if last is not None and last[0]() is el and last[1] >= order and last[3] is el.frames and \
            np.array_equal(last[2], x) and np.array_equal(last[4], el.frames):
        return last[5]
    psi = np.ascontiguousarray(x[:, 3:])
    E, dE = np.empty((m, 3, 3)), np.empty((m, 3, 3, 3))
    ddE = np.empty((m if order > 1 else 1, 3, 3, 3, 3))
    frames = np.ascontiguousarray(el.frames, dtype=float)
    node_axes(psi, frames, COEFFS, LIMIT, order, E, dE, ddE, threads_for(m))
    _LAST[0] = (weakref.ref(el), order, x.copy(), el.frames, np.array(el.frames, dtype=float), (E, dE, ddE)) \
        if m <= CACHED_NODES else None
    return E, dE, ddE


def options(el) -> tuple:
    """The element options' arguments of :func:`cells`: ``(unit, andes, Sop)``."""
    return bool(el.unit_edge), bool(el.andes), el.S_opt if el.andes else _NO_ANDES


def kernel(el, q, want_tangent):
    """``(W, f, K)`` of a ``DKTSpacar`` (or ``DKTBatoz``) at ``q``: per-cell energy (n,), force
    (n, 18) and tangent (n, 18, 18), or None without ``want_tangent``."""
    from . import threads_for

    cn, L, Sm, Sb, kd, Wr, Wi = _arrays(el)
    E, dE, ddE = axes(el, q, 2 if want_tangent else 1)
    n = len(cn)
    x = np.ascontiguousarray(el.gather(q))
    W, f = np.empty(n), np.empty((n, 18))
    K = np.empty((n if want_tangent else 1, 18, 18))
    cells(cn, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, bool(el.drilling), want_tangent, W, f, K, threads_for(n),
          *options(el))
    return W, f, K if want_tangent else None
