"""Finite differences of a one-cell element's energy: the force, and of its force: the tangent."""

import numpy as np


def assert_energy_derivatives(el, q, h: float = 1e-6, rtol: float = 1e-6) -> None:
    """Central differences (step ``h``) of the cell's strain energy equal its internal force, those
    of its force its tangent, to ``rtol`` of their largest entries; the tangent is symmetric and
    ``tangent`` returns ``force_and_tangent``'s."""
    n = len(q)
    f, K = el.force_and_tangent(q)
    fd, Kfd = np.zeros(n), np.zeros((n, n))
    for i in range(n):
        d = np.zeros(n)
        d[i] = h
        fd[i] = (el.strain_energy(q + d) - el.strain_energy(q - d))[0] / (2 * h)
        Kfd[:, i] = (el.internal_force(q + d) - el.internal_force(q - d))[0] / (2 * h)
    assert np.abs(fd - f[0]).max() < rtol * np.abs(f).max()
    assert np.abs(Kfd - K[0]).max() < rtol * np.abs(K).max()
    np.testing.assert_allclose(K[0], K[0].T, atol=1e-13 * np.abs(K).max())
    np.testing.assert_allclose(el.tangent(q), K, rtol=0, atol=0)
