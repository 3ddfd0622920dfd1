r"""The ANCF thin plate's strain energy as a function of the Gram matrix of its fields, and
its discrete gradient: the internal force of the energy-momentum scheme.

At a Gauss point the energy (40) depends on the fields ``X = (a, b, c_1, c_2, c_3)`` =
``(r_x, r_y, r_xx, r_yy, 2 r_xy)`` (each linear in the coordinates) only through their dot
products, the Gram matrix ``Pi = X X^T`` (5 x 5)::

    A = a.a, B = b.b, C = a.b,  alpha_k = c_k.a,  beta_k = c_k.b,  gamma_kl = c_k.c_l
    eps = ((A - 1)/2, (B - 1)/2, C)                               membrane strains (38)
    g = |a x b|^2 = A B - C^2
    (c_k.n)(c_l.n) = gamma_kl g - B alpha_k alpha_l + C (alpha_k beta_l + beta_k alpha_l)
                     - A beta_k beta_l                              (a Gram determinant)
    kappa_k kappa_l = (c_k.n)(c_l.n) / g^p     p = 1 unit normal, p = 3 Eq. (39)
    W = w [ eps^T D_m eps + sum_kl (D_b)_kl kappa_k kappa_l ] / 2

With ``dW = sigma : dPi`` (sigma symmetric), ``dW/dX = 2 sigma X``.

The discrete gradient (Gonzalez 1996, in the invariants): for two states with Gram matrices
``Pi_0``, ``Pi_1`` and ``Pi_bar`` their mean,

    sigma_bar = sigma(Pi_bar) + (W(Pi_1) - W(Pi_0) - sigma(Pi_bar) : dPi) / (dPi : dPi) dPi
    f = sum_p Phi_p^T 2 sigma_bar X_mid,     X_mid = (X_0 + X_1) / 2

Because ``Pi`` is quadratic in the coordinates, ``Pi_1 - Pi_0 = X_mid dX^T + dX X_mid^T``
exactly, so ``f . (q_1 - q_0) = sigma_bar : dPi = W_1 - W_0`` (energy), and ``f`` is a
combination of ``dPi / dX`` at ``X_mid``, orthogonal to the rigid motions of the midpoint
configuration (linear and angular momentum). The membrane energy is quadratic in ``Pi``: its
correction vanishes and its part is Simo and Tarnow's mean stress, so only the bending energy's
excess is formed (``membrane_energy``, ``bending_energy``).
"""

from __future__ import annotations

import numpy as np

#: a relative change of the invariants below this: the correction (of order |dPi|) is left out
_SMALL = 1e-7


def gram(X: np.ndarray) -> np.ndarray:
    """``X X^T`` over the last two axes: (..., 5, 3) -> (..., 5, 5)."""
    return X @ np.swapaxes(X, -1, -2)


def gram_energy(Pi: np.ndarray, wt: np.ndarray, Dm: np.ndarray, Db: np.ndarray, p: float):
    """``(W, sigma)``: the energy per point (..,) and ``sigma = dW/dPi`` (..., 5, 5), symmetric,
    of the Gram matrices ``Pi`` (..., 5, 5) with the points' weights ``wt`` (..,) [J]."""
    (Wm, sm), (Wb, sb) = membrane_energy(Pi, wt, Dm), bending_energy(Pi, wt, Db, p)
    return Wm + Wb, sm + sb


def membrane_energy(Pi: np.ndarray, wt: np.ndarray, Dm: np.ndarray):
    """``(W_m, sigma_m)`` of the membrane strains (38): quadratic in ``Pi``, so its midpoint
    stress is its exact discrete gradient [J]."""
    A, B, C = Pi[..., 0, 0], Pi[..., 1, 1], Pi[..., 0, 1]
    eps = np.stack([(A - 1.0) / 2.0, (B - 1.0) / 2.0, C], -1)
    Deps = eps @ Dm.T
    W = 0.5 * wt * np.einsum("...s,...s->...", eps, Deps)
    sig = np.zeros(Pi.shape)
    sig[..., 0, 0] = 0.5 * wt * Deps[..., 0]
    sig[..., 1, 1] = 0.5 * wt * Deps[..., 1]
    sig[..., 0, 1] = sig[..., 1, 0] = 0.5 * wt * Deps[..., 2]
    return W, sig


def bending_energy(Pi: np.ndarray, wt: np.ndarray, Db: np.ndarray, p: float):
    """``(W_b, sigma_b)`` of the curvatures (39): a rational function of ``Pi`` [J]."""
    A, B, C = Pi[..., 0, 0], Pi[..., 1, 1], Pi[..., 0, 1]
    al, be, ga = Pi[..., 0, 2:], Pi[..., 1, 2:], Pi[..., 2:, 2:]
    g = A * B - C * C
    Da, Db_ = al @ Db.T, be @ Db.T
    aDa = np.einsum("...k,...k->...", al, Da)
    bDb = np.einsum("...k,...k->...", be, Db_)
    aDb = np.einsum("...k,...k->...", al, Db_)
    trDG = np.einsum("kl,...kl->...", Db, ga)
    T = g * trDG - B * aDa + 2.0 * C * aDb - A * bDb
    gp = g**-p
    W = 0.5 * wt * T * gp
    # dW_b = wt/2 (dT g^-p - p T g^-(p+1) dg); dg = B dA + A dB - 2 C dC
    hb = 0.5 * wt * gp
    c = -p * T * gp / g * 0.5 * wt
    sig = np.zeros(Pi.shape)
    sig[..., 0, 0] = hb * (B * trDG - bDb) + c * B
    sig[..., 1, 1] = hb * (A * trDG - aDa) + c * A
    sig[..., 0, 1] = sig[..., 1, 0] = 0.5 * (hb * (-2.0 * C * trDG + 2.0 * aDb) - 2.0 * c * C)
    s0k = 0.5 * hb[..., None] * (-2.0 * B[..., None] * Da + 2.0 * C[..., None] * Db_)
    s1k = 0.5 * hb[..., None] * (2.0 * C[..., None] * Da - 2.0 * A[..., None] * Db_)
    sig[..., 0, 2:] = s0k
    sig[..., 2:, 0] = s0k
    sig[..., 1, 2:] = s1k
    sig[..., 2:, 1] = s1k
    sig[..., 2:, 2:] = (hb * g)[..., None, None] * Db
    return W, sig


def discrete_gradient(Phi: np.ndarray, e0: np.ndarray, e1: np.ndarray, wt: np.ndarray, Dm: np.ndarray,
                      Db: np.ndarray, p: float) -> np.ndarray:
    """The cells' discrete-gradient forces (n, 3 A) between the nodal vectors ``e0`` and ``e1``
    (n, A, 3), fields ``X = Phi e`` (Phi (n, P, 5, A)), weights ``wt`` (n, P)."""
    X0, X1 = Phi @ e0[:, None], Phi @ e1[:, None]
    P0, P1 = gram(X0), gram(X1)
    dP = P1 - P0
    # the membrane's midpoint stress is exact; only the bending energy gets Gonzalez's correction,
    # whose excess W1 - W0 - sigma : dPi is a difference of nearly equal numbers: with the far
    # larger membrane energy in it, its round-off divided by |dPi|^2 was the scheme's force noise
    Pm = 0.5 * (P0 + P1)
    _, sig = membrane_energy(Pm, wt, Dm)
    (W0, W1, _), (_, _, sig_b) = bending_energy(np.stack([P0, P1, Pm]), wt[None], Db, p)
    dd = np.einsum("...ij,...ij->...", dP, dP)
    size = np.einsum("...ij,...ij->...", P0 + P1, P0 + P1)
    big = dd > (_SMALL**2) * size
    excess = W1 - W0 - np.einsum("...ij,...ij->...", sig_b, dP)
    coef = np.where(big, excess / np.where(big, dd, 1.0), 0.0)
    sig = sig + sig_b
    sig = sig + coef[..., None, None] * dP
    dX = 2.0 * sig @ (0.5 * (X0 + X1))  # (n, P, 5, 3)
    n, P, M, A = Phi.shape
    return (np.swapaxes(Phi.reshape(n, P * M, A), 1, 2) @ dX.reshape(n, P * M, 3)).reshape(n, 3 * A)


def _pairs() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The 15 symmetric unit perturbations ``E_kj`` of a 5 x 5 Gram matrix, (15, 5, 5), and the
    factor that turns ``d sigma`` along each into ``2 d sigma / d Pi_kj``; and the index pairs."""
    k, j = np.triu_indices(5)
    E = np.zeros((len(k), 5, 5))
    E[np.arange(len(k)), k, j] = E[np.arange(len(k)), j, k] = 1.0
    return E, np.where(k == j, 2.0, 1.0), k, j


_E, _FAC, _K, _J = _pairs()


def discrete_gradient_tangent(Phi, e0, e1, wt, Dm, Db, p) -> np.ndarray:
    """The cells' derivative (n, 3 A, 3 A) of :func:`discrete_gradient` in ``e1``, the Gonzalez
    correction's own derivative left out (it is of the order of the step): with
    ``f = sum_p Phi^T 2 sigma(Pi_bar) X_mid``,

        df/dX1 = sigma(Pi_bar) (x) I3  +  2 sum_lj C_mlkj X_mid[l] (x) X1[j],   C = d sigma / d Pi

    (C by central differences of sigma in the 15 invariants, step 1e-6 of their size)."""
    X0, X1 = Phi @ e0[:, None], Phi @ e1[:, None]
    Xm = 0.5 * (X0 + X1)
    Pb = 0.5 * (gram(X0) + gram(X1))
    step = 1e-6 * np.sqrt(np.einsum("...ij,...ij->...", Pb, Pb))[..., None, None]  # (n, P, 1, 1)
    Ep = _E[:, None, None] * step[None]  # (15, n, P, 5, 5)
    # the mean's stresses and the 2 x 15 perturbed ones in one batched evaluation
    _, s_all = gram_energy(np.concatenate([Pb[None], Pb[None] + Ep, Pb[None] - Ep]), wt[None], Dm, Db, p)
    sig, sp_, sm_ = s_all[0], s_all[1:16], s_all[16:]
    dsig = (sp_ - sm_) / (2.0 * step[None]) * _FAC[:, None, None, None, None]  # (15, n, P, 5, 5): 2 C_ml(kj)
    n, P, M, A = Phi.shape
    # the material part J[(m, c), (k, d)] = sum_l sum_j 2 C_mlkj Xm[l, c] X1[j, d]
    C2 = np.zeros((n, P, M, M, M, M))  # (m, l, k, j)
    C2[..., _K, _J] = C2[..., _J, _K] = np.moveaxis(dsig, 0, -1)
    # one (m k) x (l j) times (l j) x (c d) product per point (einsum over six indices, or
    # batches of 5 x 5 products, are far slower)
    Cr = np.swapaxes(C2, 3, 4).reshape(n, P, M * M, M * M)
    Z = (Xm[:, :, :, None, :, None] * X1[:, :, None, :, None, :]).reshape(n, P, M * M, 9)
    mat = np.swapaxes((Cr @ Z).reshape(n, P, M, M, 3, 3), 3, 4)  # (n, P, m, c, k, d)
    J = mat + sig[:, :, :, None, :, None] * np.eye(3)[None, None, None, :, None, :]
    # K[a, c, b, d] = sum_p sum_mk Phi[m, a] J[m, c, k, d] Phi[k, b]
    Y = np.swapaxes(Phi, 2, 3) @ J.reshape(n, P, M, 9 * M)  # (n, P, A, (c, k, d))
    Y = np.swapaxes(Y.reshape(n, P, A, 3, M, 3), 4, 5).reshape(n, P, 9 * A, M)  # (n, P, (a, c, d), k)
    K = np.swapaxes((Y @ Phi).sum(1).reshape(n, A, 3, 3, A), 3, 4)  # (n, a, c, d, b) -> (n, a, c, b, d)
    return K.reshape(n, 3 * A, 3 * A)
