"""Coincident-node search of mesh validation (flexplate.mesh.close_pairs)."""

import numpy as np


def test_close_pairs_are_the_brute_force_pairs():
    """The sweep that finds coincident nodes against all pairwise distances: random points in 2-D
    and 3-D with injected near-duplicates, a structured grid with repeated nodes (many equal
    coordinates), and a run of 80 coincident points (handed to the k-d tree)."""
    from flexplate.mesh import close_pairs

    rng = np.random.default_rng(3)

    def brute(pts, tol):
        d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
        i, j = np.nonzero(np.triu(d <= tol, 1))
        return {(int(a), int(b)) for a, b in zip(i, j)}

    g = np.stack(np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 2, 7)), -1).reshape(-1, 2)
    sets = [np.concatenate([g, g[[3, 10, 10, 40]]]), np.concatenate([np.zeros((80, 3)), rng.random((20, 3))])]
    for dim in (2, 3, 3, 2):
        p = rng.random((150, dim))
        p[rng.integers(0, 150, 6)] = p[rng.integers(0, 150, 6)] + 1e-14 * rng.standard_normal((6, dim))
        sets.append(p)
    for pts in sets:
        tol = 1e-12 * float(np.max(np.ptp(pts, axis=0)))
        got = close_pairs(pts, tol)
        assert {(int(a), int(b)) for a, b in got} == brute(pts, tol) and len(got) == len(brute(pts, tol))
    assert close_pairs(g, 1e-12).shape == (0, 2)
