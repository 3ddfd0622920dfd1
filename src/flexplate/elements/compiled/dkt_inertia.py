r"""Compiled inertia terms of the large-rotation triangles (``elements.dkt.inertia``).

Per cell, with ``C = dq/dx`` of Eq. (24) as one 3 x 3 block per slot (a node's position: the
identity; its two edge tangents (21): their derivatives in the node's rotation vector) and the
slot weights ``W`` of Eq. (27)::

    M   = C^T W C                               Eq. (26)
    h   = C^T W (d2q/dx2 [v, v])                Eq. (28)
    dh/dv = 2 C^T W d2q/dx2 [v, .]
    f_g = C^T W g_slots,   K_g = sum (W g_slots) . d2t/dpsi2

on the nodal axes of :func:`flexplate.elements.compiled.dkt.axes` (shared with the stiffness
kernel at one state); the cells in ``prange`` over one contiguous range per thread.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .dkt import _arrays, axes, cells, options


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _slot_blocks(nd, dE, ddE, TC, order, Cb, ddt):
    """``C = dq/dx`` of Eq. (24) as one 3 x 3 block per slot ``3 i + s`` (node i; s = 0 its
    position: identity on its position, s = 1, 2 the edge tangents (21): ``dt`` on its rotation)
    into ``Cb`` (9, 3, 3); with ``order`` 2 the tangents' second derivatives ``ddt`` (3, 2, 3, 3, 3)."""
    Cb[:] = 0.0
    for i in range(3):
        v = nd[i]
        for d in range(3):
            Cb[3 * i, d, d] = 1.0
        for s in range(2):
            al, be = TC[i, s, 0], TC[i, s, 1]
            for c in range(3):
                for j in range(3):
                    Cb[3 * i + 1 + s, c, j] = al * dE[v, 0, c, j] + be * dE[v, 1, c, j]
                    if order > 1:
                        for k in range(3):
                            ddt[i, s, c, j, k] = al * ddE[v, 0, c, j, k] + be * ddE[v, 1, c, j, k]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _slot_product(Wm, A, B, out):
    """``out = sum_ab W_ab A_a^T B_b`` (18 x 18, overwritten) over the slots' 3 x 3 blocks, slot
    ``3 i + s`` on the coordinates ``6 i`` (s = 0) or ``6 i + 3`` (s = 1, 2)."""
    out[:] = 0.0
    for a in range(9):
        oa = 6 * (a // 3) + (0 if a % 3 == 0 else 3)
        for b in range(9):
            w = Wm[a, b]
            ob = 6 * (b // 3) + (0 if b % 3 == 0 else 3)
            for k in range(3):
                for m in range(3):
                    acc = A[a, 0, k] * B[b, 0, m] + A[a, 1, k] * B[b, 1, m] + A[a, 2, k] * B[b, 2, m]
                    out[oa + k, ob + m] += w * acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _mass_product(Wm, C, out):
    """``out = sum_ab W_ab C_a^T C_b`` (18 x 18, overwritten): :func:`_slot_product` of the mass,
    symmetric, with the identity blocks of the position slots."""
    out[:] = 0.0
    for a in range(9):
        oa, ka = 6 * (a // 3) + (0 if a % 3 == 0 else 3), a % 3
        for b in range(a, 9):
            w = Wm[a, b]
            ob, kb = 6 * (b // 3) + (0 if b % 3 == 0 else 3), b % 3
            for k in range(3):
                for m in range(3):
                    if ka == 0 and kb == 0:
                        v = w if k == m else 0.0
                    elif ka == 0:
                        v = w * C[b, k, m]
                    elif kb == 0:
                        v = w * C[a, m, k]
                    else:
                        v = w * (C[a, 0, k] * C[b, 0, m] + C[a, 1, k] * C[b, 1, m] + C[a, 2, k] * C[b, 2, m])
                    out[oa + k, ob + m] += v
                    if b != a:
                        out[ob + m, oa + k] += v


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _slot_force(Wm, A, qs, out):
    """``out = sum_ab W_ab A_a^T qs_b`` (18,), overwritten: slot vectors ``qs`` (9, 3)."""
    out[:] = 0.0
    for a in range(9):
        oa = 6 * (a // 3) + (0 if a % 3 == 0 else 3)
        for c in range(3):
            acc = 0.0
            for b in range(9):
                acc += Wm[a, b] * qs[b, c]
            for k in range(3):
                out[oa + k] += A[a, c, k] * acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _convective_slots(ddt, wc, qs, Qb):
    """The tangents' accelerations ``qs = d2t[w, w]`` of the rates ``wc`` (3 nodes, 3) per slot
    (zero on the positions), and their w-derivative blocks ``Qb = 2 d2t[w, .]``."""
    qs[:] = 0.0
    Qb[:] = 0.0
    for i in range(3):
        for s in range(2):
            for cc in range(3):
                acc = 0.0
                for j in range(3):
                    r = 0.0
                    for k in range(3):
                        r += ddt[i, s, cc, j, k] * wc[i, k]
                    Qb[3 * i + 1 + s, cc, j] = 2.0 * r
                    acc += r * wc[i, j]
                qs[3 * i + 1 + s, cc] = acc


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _loads(Wm, Cb, ddt, qs, fc, Kc):
    """``fc = C^T W qs`` for slot vectors ``qs`` (9, 3) and its stiffness through the tangents'
    second derivatives, ``sum (W qs)_slot . d2t_slot``, added to ``Kc``."""
    _slot_force(Wm, Cb, qs, fc)
    for i in range(3):
        for s in range(2):
            a = 3 * i + 1 + s
            for cc in range(3):
                acc = 0.0
                for b in range(9):
                    acc += Wm[a, b] * qs[b, cc]
                for j in range(3):
                    for k in range(3):
                        Kc[6 * i + 3 + j, 6 * i + 3 + k] += acc * ddt[i, s, cc, j, k]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _gravity(Wm, Cb, ddt, g, qs, fc, Kc, stiffness=True):
    """``fc = C^T W g_slots`` and (``stiffness``) its stiffness ``Kc`` (overwritten)."""
    qs[:] = 0.0
    for i in range(3):
        for d in range(3):
            qs[3 * i, d] = g[d]
    if not stiffness:
        _slot_force(Wm, Cb, qs, fc)
        return
    Kc[:] = 0.0
    _loads(Wm, Cb, ddt, qs, fc, Kc)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _mass_times(Wm, Cb, nd, y, ys, out):
    """``out = M y = C^T W (C y)`` (18,) of the cell coordinates' rates ``y`` (18,): the slots'
    rates ``ys = C y`` (9, 3), then :func:`_slot_force` (no 18 x 18 mass formed)."""
    for i in range(3):
        for d in range(3):
            ys[3 * i, d] = y[6 * i + d]
        for s in range(2):
            a = 3 * i + 1 + s
            for d in range(3):
                ys[a, d] = Cb[a, d, 0] * y[6 * i + 3] + Cb[a, d, 1] * y[6 * i + 4] + Cb[a, d, 2] * y[6 * i + 5]
    _slot_force(Wm, Cb, ys, out)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _potential(c, nd, x, E, TC, Wm, g, qs):
    """``-sum_ab (W_ab g_b) . q_a`` of the cell: minus the work of gravity on the field (20), the
    slots' values ``q_a`` (positions, edge tangents) into ``qs``."""
    _slot_values(c, nd, x, E, TC, qs)
    V = 0.0
    for a in range(9):
        for d in range(3):
            acc = 0.0
            for i in range(3):
                acc += Wm[a, 3 * i] * g[d]
            V += acc * qs[a, d]
    return -V


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def inertia(cells_nodes, E, dE, ddE, TC, Wm, x, w, av, vv, g, want, M, h, dh, fg, Kg, Ma, Mv, Vg, R, nt=1):
    """The DKT's inertia terms of every cell, written in place, those asked for by ``want``
    (mass, convective force, convective tangent, gravity force, mass times ``av``, mass times ``vv``,
    gravity potential, gravity stiffness, the residual's inertia), in one pass: the mass
    ``M = C^T W C`` (26), the convective force ``h = C^T W (d2q/dx2 [v, v])`` (28) and its velocity
    tangent ``dh/dv = 2 C^T W d2q/dx2 [v, .]``, the gravity force ``fg = C^T W g_slots`` and its
    stiffness ``Kg``, the products ``Ma = M av`` and ``Mv = M vv`` of the cells' rates (n, 18)
    without the matrix, the cells' gravity potential ``Vg`` (n,) at their coordinates ``x``
    (n, 18) and nodal axes ``E``, and ``R = M av + h - fg`` as one product
    ``C^T W (C av + d2q/dx2 [v, v] - g_slots)`` (18,) per cell. ``w`` (n, 3, 3) the rotation rates
    per cell node, ``g`` (3,) the gravity; ``TC`` (n, 3, 2, 2) the tangent coefficients (21),
    ``Wm`` (n, 9, 9) the slot weights (27). An input or output not needed may be a one-cell dummy."""
    n = cells_nodes.shape[0]
    nt = max(1, min(nt, n))
    order = 2 if (want[1] or want[2] or want[7] or want[8]) else 1
    for t in prange(nt):
        Cb = np.empty((9, 3, 3))
        Qb = np.empty((9, 3, 3))
        ddt = np.empty((3, 2, 3, 3, 3))
        qs = np.empty((9, 3))
        ys = np.empty((9, 3))
        for c in range(t * n // nt, (t + 1) * n // nt):
            nd = cells_nodes[c]
            _slot_blocks(nd, dE, ddE, TC[c], order, Cb, ddt)
            if want[0]:
                _mass_product(Wm[c], Cb, M[c])
            if want[1] or want[2] or want[8]:
                _convective_slots(ddt, w[c], qs, Qb)
                if want[1]:
                    _slot_force(Wm[c], Cb, qs, h[c])
                if want[2]:
                    _slot_product(Wm[c], Cb, Qb, dh[c])
                if want[8]:
                    _residual_slots(Cb, av[c], g, qs)
                    _slot_force(Wm[c], Cb, qs, R[c])
            if want[3] or want[7]:
                _gravity(Wm[c], Cb, ddt, g, qs, fg[c if want[3] else 0], Kg[c if want[7] else 0], want[7])
            if want[4]:
                _mass_times(Wm[c], Cb, nd, av[c], ys, Ma[c])
            if want[5]:
                _mass_times(Wm[c], Cb, nd, vv[c], ys, Mv[c])
            if want[6]:
                Vg[c] = _potential(c, nd, x, E, TC, Wm[c], g, ys)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _residual_slots(Cb, y, g, qs):
    """``qs += C y - g_slots``: the slots' accelerations of the cell rates ``y`` (18,) (a node's
    position: its own; an edge tangent: ``dt y_psi``) added to the convective ones, gravity off the
    positions."""
    for i in range(3):
        for d in range(3):
            qs[3 * i, d] += y[6 * i + d] - g[d]
        for s in range(2):
            a = 3 * i + 1 + s
            for d in range(3):
                qs[a, d] += Cb[a, d, 0] * y[6 * i + 3] + Cb[a, d, 1] * y[6 * i + 4] + Cb[a, d, 2] * y[6 * i + 5]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _times_blocks(A, Cb, out):
    """``out_b = A Cb_b`` (9, 3, 3) for a 3 x 3 ``A``."""
    for b in range(9):
        for r in range(3):
            for m in range(3):
                out[b, r, m] = A[r, 0] * Cb[b, 0, m] + A[r, 1] * Cb[b, 1, m] + A[r, 2] * Cb[b, 2, m]


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _slot_values(c, nd, x, E, TC, qs):
    """The slots' values of cell ``c`` (9, 3): a node's position, its two edge tangents (21)."""
    for i in range(3):
        v = nd[i]
        for d in range(3):
            qs[3 * i, d] = x[c, 6 * i + d]
        for s in range(2):
            al, be = TC[c, i, s, 0], TC[c, i, s, 1]
            for d in range(3):
                qs[3 * i + 1 + s, d] = al * E[v, 0, d] + be * E[v, 1, d]


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def rotating(cells_nodes, x, E, dE, ddE, TC, Wm, S, P, want, G, V, fq, Kq, nt=1):
    """The terms of a rotating frame per cell, written in place, those asked for by ``want``
    (Coriolis, field quadratic): ``G = 2 C^T (W (x) S) C`` with ``S = [omega]x``, and
    ``V = 1/2 q_s^T (W (x) P) q_s`` of the field (20) with its gradient ``fq`` and Hessian ``Kq``
    (``P`` symmetric); ``x`` (n, 18) the cells' coordinates, ``E`` the nodal axes (the slots'
    values: the positions and the edge tangents (21)). Outputs not asked for may be dummies."""
    n = cells_nodes.shape[0]
    nt = max(1, min(nt, n))
    order = 2 if want[1] else 1
    for t in prange(nt):
        Cb = np.empty((9, 3, 3))
        Ab = np.empty((9, 3, 3))
        ddt = np.empty((3, 2, 3, 3, 3))
        qs = np.empty((9, 3))
        qP = np.empty((9, 3))
        for c in range(t * n // nt, (t + 1) * n // nt):
            nd = cells_nodes[c]
            _slot_blocks(nd, dE, ddE, TC[c], order, Cb, ddt)
            if want[0]:
                _times_blocks(S, Cb, Ab)
                Gc = G[c]
                _slot_product(Wm[c], Cb, Ab, Gc)
                for a in range(18):
                    for b in range(18):
                        Gc[a, b] *= 2.0
            if want[1]:
                _slot_values(c, nd, x, E, TC, qs)
                for a in range(9):
                    for d in range(3):
                        qP[a, d] = qs[a, 0] * P[0, d] + qs[a, 1] * P[1, d] + qs[a, 2] * P[2, d]
                Vc = 0.0
                for a in range(9):
                    for d in range(3):
                        acc = 0.0
                        for b in range(9):
                            acc += Wm[c, a, b] * qP[b, d]
                        Vc += acc * qs[a, d]
                V[c] = 0.5 * Vc
                _times_blocks(P, Cb, Ab)
                Kc = Kq[c]
                _slot_product(Wm[c], Cb, Ab, Kc)
                _loads(Wm[c], Cb, ddt, qP, fq[c], Kc)


def inertia_terms(el, q, want, v=None, g=None, a=None, vv=None):
    """The inertia terms of ``elements.dkt.inertia`` asked for by ``want`` (mass, convective
    force, convective tangent, gravity force with its stiffness; then optionally the mass times
    ``a``, the mass times ``vv``, the gravity potential, and the gravity stiffness when not with
    the force): ``(M, h, dh/dv, (fg, Kg or None), Ma, Mv, Vg)`` per cell, None where not asked."""
    from . import threads_for

    want = tuple(want) + (False,) * (7 - len(want))
    want = want[:7] + (want[3] if len(want) < 8 else want[7],)
    cn = _arrays(el)[0]
    TC, Wm = _inertia_arrays(el)
    n = len(cn)
    order = 2 if (want[1] or want[2] or want[7]) else 1
    E, dE, ddE = axes(el, q, order)

    def cells(y, on):
        return np.ascontiguousarray(el.gather(y)) if on else np.zeros((1, 18))

    w = np.zeros((1, 3, 3)) if v is None else np.ascontiguousarray(el.gather(v).reshape(-1, 3, 6)[..., 3:])
    gv = np.zeros(3) if g is None else np.asarray(g, dtype=float).reshape(3)
    out = [np.empty((n if on else 1,) + shape) for on, shape in ((want[0], (18, 18)), (want[1], (18,)),
                                                                  (want[2], (18, 18)), (want[3], (18,)),
                                                                  (want[7], (18, 18)), (want[4], (18,)),
                                                                  (want[5], (18,)), (want[6], ()))]
    inertia(cn, E, dE, ddE, TC, Wm, cells(q, want[6]), w, cells(a, want[4]), cells(vv, want[5]), gv,
            np.array(want + (False,), dtype=np.bool_), *out, np.zeros((1, 18)), threads_for(n))
    M, h, dh, fg, Kg, Ma, Mv, Vg = out
    return (M if want[0] else None, h if want[1] else None, dh if want[2] else None,
            (fg, Kg if want[7] else None) if want[3] else None, Ma if want[4] else None,
            Mv if want[5] else None, Vg if want[6] else None)


def motion_terms(el, q, v, a, g, tangent, split=True):
    """``DKTInertia.motion_terms`` compiled: the nodal axes once (second order), then the cell pass of
    the inertia terms (:func:`inertia`: with ``split`` the convective force, gravity, ``M a``,
    ``M v`` and the gravity potential, else ``M a + h - f_g`` as one product; with ``tangent`` the
    mass, the convective tangent and the gravity stiffness) and that of the stiffness
    (``dkt.cells``: energy, force, tangent) on the cells' coordinates gathered once."""
    from . import threads_for

    cn, L, Sm, Sb, kd, Wr, Wi = _arrays(el)
    TC, Wm = _inertia_arrays(el)
    n = len(cn)
    E, dE, ddE = axes(el, q, 2)
    x, vc, ac = (np.ascontiguousarray(el.gather(y)) for y in (q, v, a))
    w = np.ascontiguousarray(vc.reshape(-1, 3, 6)[..., 3:])
    has_g = g is not None
    gv = np.zeros(3) if g is None else np.asarray(g, dtype=float).reshape(3)
    sg = split and has_g
    want = np.array([tangent, split, tangent, sg, split, split, sg, has_g and tangent, not split], dtype=np.bool_)
    big, one = (n, 18, 18), (1, 18, 18)
    M, dh, Kg = (np.empty(big if on else one) for on in (tangent, tangent, has_g and tangent))
    h, fg, Ma, Mv, R = (np.empty((n if on else 1, 18)) for on in (split, sg, split, split, not split))
    Vg = np.empty(n if sg else 1)
    nt = threads_for(n)
    inertia(cn, E, dE, ddE, TC, Wm, x, w, ac, vc, gv, want, M, h, dh, fg, Kg, Ma, Mv, Vg, R, nt)
    W, f = np.empty(n), np.empty((n, 18))
    K = np.empty(big if tangent else one)
    cells(cn, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, bool(el.drilling), tangent, W, f, K, nt, *options(el))
    pick = lambda arr, on: arr if on else None  # noqa: E731
    return {"energy": W, "force": f, "convective": pick(h, split), "mass_a": pick(Ma, split),
            "mass_v": pick(Mv, split), "gravity": pick(fg, sg), "gravity_potential": pick(Vg, sg),
            "inertia": pick(R, not split), "tangent": pick(K, tangent), "convective_tangent": pick(dh, tangent),
            "mass": pick(M, tangent), "gravity_stiffness": pick(Kg, has_g and tangent)}


def mass_times(el, q, y):
    """``M(q) y`` per cell (n, 18) of the cells' rates of ``y``, without the mass matrix."""
    return inertia_terms(el, q, (False,) * 4 + (True, False, False, False), a=y)[4]


def _inertia_arrays(el):
    a = el.__dict__.get("_compiled_inertia")
    if a is None:
        a = (np.ascontiguousarray(el.tangent_coefficients, dtype=float),
             np.ascontiguousarray(el.mass_coefficients, dtype=float))
        el._compiled_inertia = a
    return a


def rotating_terms(el, q, omega=None, P=None):
    """``G`` (the Coriolis matrix at ``omega``) and ``(V, f, K)`` (the field quadratic of ``P``)
    per cell, by :func:`rotating`; None for the one not asked for."""
    from . import threads_for

    cn = _arrays(el)[0]
    TC, Wm = _inertia_arrays(el)
    n = len(cn)
    want = np.array([omega is not None, P is not None], dtype=np.bool_)
    E, dE, ddE = axes(el, q, 2 if P is not None else 1)
    S = np.zeros((3, 3))
    if omega is not None:
        w = np.asarray(omega, dtype=float).reshape(3)
        S = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    Pm = np.zeros((3, 3)) if P is None else np.ascontiguousarray(P, dtype=float).reshape(3, 3)
    x = np.ascontiguousarray(el.gather(q)) if P is not None else np.zeros((1, 18))
    G = np.empty((n if want[0] else 1, 18, 18))
    V, fq, Kq = (np.empty((m,) + sh) for m, sh in ((n if want[1] else 1, ()), (n if want[1] else 1, (18,)),
                                                   (n if want[1] else 1, (18, 18))))
    rotating(cn, x, E, dE, ddE, TC, Wm, S, Pm, want, G, V, fq, Kq, threads_for(n))
    return (G if want[0] else None), ((V, fq, Kq) if want[1] else None)
