r"""Compiled kernels of the large-rotation triangles ``dkt-spacar`` and ``dkt-batoz``.

The same energy as the NumPy kernel of ``elements.dkt.spacar`` (Sec. 2 of DETC2007-34754)::

    W = eps^T S eps / 2 + k/2 sum_i phi_i^2
    eps = ((l_e.l_e - L_e^2) / (2 L_e), s_k ez_nd(k) . l_e(k))     Eqs. (1), (2)
    f   = D^T S eps + k sum_i phi_i dphi_i                          Eq. (17)
    K   = D^T S D + sum_i s_i d2eps_i + (drilling)                  Eq. (18)

with the drilling angle ``phi_i = arg z_i``, ``z_i = (ex_i - i ey_i) . sum_a w_ia l_a`` and
``dphi = Im(dz / z)``, ``d2phi = Im(d2z / z - dz dz^T / z^2)`` (the NumPy kernel's
``_drilling``). The two elements differ only in ``S_bending``, an input here.

Two passes: :func:`node_axes` rotates the three base axes of every node and differentiates them
twice in its rotation vector (``rotations.rotate_with_derivatives`` with the base frame applied),
once per node rather than once per cell node; :func:`cells` evaluates each cell alone, in
``prange`` over one contiguous range of cells per thread, so the result does not depend on the
thread count. :func:`inertia` does the mass (26), the convective force (28) and its velocity
tangent of ``elements.dkt.inertia`` in one pass.
"""

from __future__ import annotations

import math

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
                    for j in range(3):
                        dg2j = (pv if k == j else 0.0) + (psi[k] if j == m else 0.0) - \
                            (2.0 * psi[j] if k == m else 0.0)
                        dij = 1.0 if i == j else 0.0
                        ddg2 = ((1.0 if (k == i and j == m) else 0.0)
                                + (1.0 if (k == j and i == m) else 0.0) - (2.0 * dij if k == m else 0.0))
                        ddy[k, i, j] = ((e * psi[i] * psi[j] + c * dij) * g1[k]
                                        + c * (dg1[k, i] * psi[j] + dg1[k, j] * psi[i])
                                        + (f * psi[i] * psi[j] + d * dij) * g2
                                        + d * (dg2 * psi[j] + dg2j * psi[i]) + b * ddg2)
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
                    for j in range(3):
                        acc = 0.0
                        for k in range(3):
                            acc += Rb[r, k] * ddy[k, i, j]
                        ddE[m, r, i, j] = acc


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


@njit(cache=True, fastmath=False, error_model="numpy")
def _strains(nd, x, E, L, r, l, eps):
    """Positions ``r``, edges ``l`` and strains ``eps`` (9,) of the cell of nodes ``nd``."""
    for p in range(3):
        for d in range(3):
            r[p, d] = x[6 * p + d]
    for e in range(3):
        ll = 0.0
        for d in range(3):
            l[e, d] = r[_PLUS[e], d] - r[_MINUS[e], d]
            ll += l[e, d] * l[e, d]
        eps[e] = (ll - L[e] * L[e]) / (2 * L[e])
    for k in range(6):
        ez = E[nd[_NODE[k]], 2]
        eps[3 + k] = _SIGN[k] * (ez[0] * l[_EDGE[k], 0] + ez[1] * l[_EDGE[k], 1] + ez[2] * l[_EDGE[k], 2])


@njit(cache=True, fastmath=False, error_model="numpy")
def _jacobian(nd, dE, E, L, l, D):
    """``D = d eps / dx`` (9, 18), coordinates ``6 node + dof``."""
    D[:] = 0.0
    for e in range(3):
        p, m = 6 * _PLUS[e], 6 * _MINUS[e]
        for d in range(3):
            g = l[e, d] / L[e]
            D[e, p + d] += g
            D[e, m + d] -= g
    for k in range(6):
        e, c, s = _EDGE[k], _NODE[k], _SIGN[k]
        p, m = 6 * _PLUS[e], 6 * _MINUS[e]
        ez, G = E[nd[c], 2], dE[nd[c], 2]
        for d in range(3):
            D[3 + k, p + d] += s * ez[d]
            D[3 + k, m + d] -= s * ez[d]
            D[3 + k, 6 * c + 3 + d] += s * (l[e, 0] * G[0, d] + l[e, 1] * G[1, d] + l[e, 2] * G[2, d])


@njit(cache=True, fastmath=False, error_model="numpy")
def _geometric(nd, dE, ddE, L, l, sig, Kc):
    """``K += sum_i s_i d2 eps_i / dx2`` (the second term of Eq. 18)."""
    for e in range(3):
        c = sig[e] / L[e]
        p, m = 6 * _PLUS[e], 6 * _MINUS[e]
        for d in range(3):
            Kc[p + d, p + d] += c
            Kc[m + d, m + d] += c
            Kc[p + d, m + d] -= c
            Kc[m + d, p + d] -= c
    for k in range(6):
        e, c, sk = _EDGE[k], _NODE[k], _SIGN[k] * sig[3 + k]
        p, m, rc = 6 * _PLUS[e], 6 * _MINUS[e], 6 * c + 3
        G, H = dE[nd[c], 2], ddE[nd[c], 2]
        for a in range(3):
            for i in range(3):
                g = sk * G[a, i]
                Kc[p + a, rc + i] += g
                Kc[m + a, rc + i] -= g
                Kc[rc + i, p + a] += g
                Kc[rc + i, m + a] -= g
        for i in range(3):
            for j in range(3):
                Kc[rc + i, rc + j] += sk * (l[e, 0] * H[0, i, j] + l[e, 1] * H[1, i, j] + l[e, 2] * H[2, i, j])


@njit(cache=True, fastmath=False, error_model="numpy")
def _drilling(nd, E, dE, ddE, l, kd, Wr, Wi, want_tangent, fc, Kc, A, Wl, Dz):
    """Drilling energy ``kd/2 sum_i phi_i^2`` of the cell; its force into ``fc`` and (with
    ``want_tangent``) its tangent into ``Kc``, both added. Returns the energy."""
    Wc = 0.0
    for i in range(3):
        v = nd[i]
        for p in range(3):
            A[p] = 0.0
        for a in range(3):
            w = Wr[i, a] + 1j * Wi[i, a]
            A[_PLUS[a]] += w
            A[_MINUS[a]] -= w
        z = 0.0 + 0.0j
        for cc in range(3):
            acc = 0.0 + 0.0j
            for a in range(3):
                acc += (Wr[i, a] + 1j * Wi[i, a]) * l[a, cc]
            Wl[cc] = acc
            z += (E[v, 0, cc] - 1j * E[v, 1, cc]) * acc
        phi = math.atan2(z.imag, z.real)
        Wc += 0.5 * kd * phi * phi
        kphi = kd * phi
        for x in range(18):
            Dz[x] = 0.0
        for p in range(3):
            for d in range(3):
                Dz[6 * p + d] = A[p] * (E[v, 0, d] - 1j * E[v, 1, d]) / z
        for j in range(3):
            acc = 0.0 + 0.0j
            for cc in range(3):
                acc += Wl[cc] * (dE[v, 0, cc, j] - 1j * dE[v, 1, cc, j])
            Dz[6 * i + 3 + j] = acc / z
        for x in range(18):
            fc[x] += kphi * Dz[x].imag
        if not want_tangent:
            continue
        for x in range(18):
            for y in range(18):
                Kc[x, y] += kd * Dz[x].imag * Dz[y].imag - kphi * (Dz[x] * Dz[y]).imag
        cz = kphi / z
        ri = 6 * i + 3
        for p in range(3):
            for cc in range(3):
                for j in range(3):
                    B = (cz * A[p] * (dE[v, 0, cc, j] - 1j * dE[v, 1, cc, j])).imag
                    Kc[6 * p + cc, ri + j] += B
                    Kc[ri + j, 6 * p + cc] += B
        for j in range(3):
            for k in range(3):
                acc = 0.0 + 0.0j
                for cc in range(3):
                    acc += Wl[cc] * (ddE[v, 0, cc, j, k] - 1j * ddE[v, 1, cc, j, k])
                Kc[ri + j, ri + k] += (cz * acc).imag
    return Wc


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def cells(cells_nodes, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, drilling, want_tangent, W, f, K, nt=1):
    """Energy ``W`` (n,), force ``f`` (n, 18) and, with ``want_tangent``, tangent ``K``
    (n, 18, 18) of every cell, written in place. ``cells_nodes`` (n, 3) the cells' nodes into
    the nodal axes ``E``, ``dE``, ``ddE`` of :func:`node_axes`; ``x`` (n, 18) the cells'
    coordinates; ``L`` (n, 3) the reference edge lengths, ``Sm`` (n, 3, 3) and ``Sb`` (n, 6, 6)
    the stiffnesses, ``kd`` (n,) the drilling stiffness and ``Wr + i Wi`` (n, 3, 3) its complex
    edge weights. The cells are split into ``nt`` contiguous ranges, one per thread."""
    n = x.shape[0]
    nt = max(1, min(nt, n))
    for t in prange(nt):
        r = np.empty((3, 3))
        l = np.empty((3, 3))
        eps = np.empty(9)
        sig = np.empty(9)
        D = np.empty((9, 18))
        SD = np.empty((9, 18))
        A = np.empty(3, dtype=np.complex128)
        Wl = np.empty(3, dtype=np.complex128)
        Dz = np.empty(18, dtype=np.complex128)
        for c in range(t * n // nt, (t + 1) * n // nt):
            W[c] = _cell(cells_nodes[c], x[c], E, dE, ddE, L[c], Sm[c], Sb[c], kd[c], Wr[c], Wi[c], drilling,
                         want_tangent, f[c], K[c] if want_tangent else K[0], r, l, eps, sig, D, SD, A, Wl, Dz)


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell(nd, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, drilling, want_tangent, fc, Kc, r, l, eps, sig, D, SD, A, Wl, Dz):
    """One cell: returns its energy, writes its force ``fc`` and (``want_tangent``) tangent ``Kc``."""
    _strains(nd, x, E, L, r, l, eps)
    for a in range(3):
        acc = 0.0
        for b in range(3):
            acc += Sm[a, b] * eps[b]
        sig[a] = acc
    for a in range(6):
        acc = 0.0
        for b in range(6):
            acc += Sb[a, b] * eps[3 + b]
        sig[3 + a] = acc
    Wc = 0.0
    for a in range(9):
        Wc += eps[a] * sig[a]
    Wc *= 0.5
    _jacobian(nd, dE, E, L, l, D)
    for y in range(18):
        acc = 0.0
        for a in range(9):
            acc += D[a, y] * sig[a]
        fc[y] = acc
    if want_tangent:
        # D^T S D, the membrane and bending blocks of S apart
        for y in range(18):
            for a in range(3):
                acc = 0.0
                for b in range(3):
                    acc += Sm[a, b] * D[b, y]
                SD[a, y] = acc
            for a in range(6):
                acc = 0.0
                for b in range(6):
                    acc += Sb[a, b] * D[3 + b, y]
                SD[3 + a, y] = acc
        for u in range(18):
            for y in range(u, 18):
                acc = 0.0
                for a in range(9):
                    acc += D[a, u] * SD[a, y]
                Kc[u, y] = acc
                Kc[y, u] = acc
        _geometric(nd, dE, ddE, L, l, sig, Kc)
    if drilling:
        Wc += _drilling(nd, E, dE, ddE, l, kd, Wr, Wi, want_tangent, fc, Kc, A, Wl, Dz)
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


def axes(el, q, order):
    """``(E, dE, ddE)``: the rotated base axes of the element's nodes at ``q`` and their
    psi-derivatives (``ddE`` a dummy for ``order`` 1), in the element's current frames."""
    from . import threads_for

    psi = np.ascontiguousarray(np.asarray(q, dtype=float).reshape(-1, 6)[:, 3:])
    m = len(psi)
    E, dE = np.empty((m, 3, 3)), np.empty((m, 3, 3, 3))
    ddE = np.empty((m if order > 1 else 1, 3, 3, 3, 3))
    node_axes(psi, np.ascontiguousarray(el.frames, dtype=float), COEFFS, LIMIT, order, E, dE, ddE, threads_for(m))
    return E, dE, ddE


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
    cells(cn, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, bool(el.drilling), want_tangent, W, f, K, threads_for(n))
    return W, f, K if want_tangent else None
