"""Free coordinates in the plate's own frame.

A plate placed in space by a rotation ``R`` (``Mesh.frame``) keeps its
coordinates in space: positions and ANCF gradients are global vectors. Its
boundary conditions, however, name components in the plate's axes ("``z``"
is the normal). The free coordinates are therefore the columns of an
orthonormal basis ``B``::

    q = q_fixed + B u,      B = T[:, free],      T = diag(R, R, ..., 1, 1, ...)

with ``T`` rotating every triple of coordinates that is a vector in space
(``Element.spatial_vectors``; the DKT's rotation vectors are in the node's
own triad already) and ``free`` the unfixed components in plate axes. For a
plate in the x-y plane ``T = I`` and every operation is plain indexing,
exactly as before; otherwise one 3 x 3 product per triple.

Every analysis reduces and expands through this object, never by indexing
global vectors itself, so a tilted plate solves the same equations as a flat
one.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Reduction:
    """The free-coordinate basis ``B`` of ``n`` coordinates.

    Parameters
    ----------
    fixed : (n,) bool
        Fixed coordinates, as components in the rotated (plate) axes.
    rotation : (3, 3) array or None
        The plate frame ``R`` (columns: plate axes in space); None or the
        identity for no rotation.
    triples : (k, 3) int array
        Coordinates that form vectors in space and are rotated by ``R``.
    """

    def __init__(self, fixed: np.ndarray, rotation=None, triples=None):
        self.fixed = np.asarray(fixed, bool)
        self.n = len(self.fixed)
        self.free = np.flatnonzero(~self.fixed)
        R = None if rotation is None else np.asarray(rotation, float)
        if R is not None and np.array_equal(R, np.eye(3)):
            R = None
        self.R, self._T = R, None
        self.triples = np.zeros((0, 3), np.int64) if triples is None else np.asarray(triples, np.int64).reshape(-1, 3)
        if self.R is None or len(self.triples) == 0:
            self.R, self._T = None, None

    @property
    def rotated(self) -> bool:
        return self.R is not None

    @property
    def n_free(self) -> int:
        return len(self.free)

    @property
    def T(self) -> sp.csr_matrix:
        """The rotation ``T`` (n x n, orthogonal): plate-axes components to global ones."""
        if self._T is None:
            if self.R is None:
                self._T = sp.identity(self.n, format="csr")
            else:
                keep = np.ones(self.n, bool)
                keep[self.triples.ravel()] = False
                rows, cols, vals = [np.flatnonzero(keep)], [np.flatnonzero(keep)], [np.ones(int(keep.sum()))]
                tri = self.triples
                rows.append(np.repeat(tri, 3, axis=1).ravel())
                cols.append(np.tile(tri, (1, 3)).ravel())
                vals.append(np.tile(self.R.ravel(), len(tri)))
                self._T = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                        shape=(self.n, self.n))
        return self._T

    # -- components: global <-> plate axes ------------------------------------------------
    def to_plate(self, v: np.ndarray) -> np.ndarray:
        """``T^T v``: the components of global ``v`` (n,) or (n, k) in plate axes."""
        v = np.asarray(v)
        if self.R is None:
            return v
        out = v.copy() if np.issubdtype(v.dtype, np.inexact) else v.astype(float)
        out[self.triples] = np.einsum("ji,tj...->ti...", self.R, v[self.triples])
        return out

    def to_space(self, u: np.ndarray) -> np.ndarray:
        """``T u``: global components of ``u`` given in plate axes."""
        u = np.asarray(u)
        if self.R is None:
            return u
        out = u.copy() if np.issubdtype(u.dtype, np.inexact) else u.astype(float)
        out[self.triples] = np.einsum("ij,tj...->ti...", self.R, u[self.triples])
        return out

    # -- the basis B ----------------------------------------------------------------------
    def vector(self, v: np.ndarray) -> np.ndarray:
        """``B^T v`` of a global vector (n,) or block of columns (n, k)."""
        return self.to_plate(v)[self.free]

    def matrix(self, A) -> sp.csr_matrix:
        """``B^T A B`` of a global (sparse) matrix."""
        A = sp.csr_matrix(A)
        if self.R is not None:
            A = (self.T.T @ A @ self.T).tocsr()
        return self._free_block(A)

    def _free_block(self, A: sp.csr_matrix) -> sp.csr_matrix:
        """``A[free][:, free]``; for the sparsity pattern of the last call (a time step's iteration
        matrices share one) by a kept map of the entries, the same matrix without the two
        fancy-indexing passes (0.8 ms of a 3000-coordinate step's 10 ms factorization)."""
        c = getattr(self, "_block_map", None)
        if c is not None and c[0] == A.shape and len(A.indices) == len(c[2]) and np.array_equal(c[1], A.indptr) \
                and np.array_equal(c[2], A.indices):
            take, indptr, indices = c[3:]
            return sp.csr_matrix((A.data[take], indices.copy(), indptr.copy()), shape=(self.n_free, self.n_free))
        sub = A[self.free][:, self.free]
        if not A.has_canonical_format:
            return sub
        tag = sp.csr_matrix((np.arange(1, A.nnz + 1, dtype=float), A.indices, A.indptr), shape=A.shape)
        t = tag[self.free][:, self.free]
        if t.nnz != sub.nnz or not (np.array_equal(t.indptr, sub.indptr) and np.array_equal(t.indices, sub.indices)):
            return sub
        self._block_map = (A.shape, A.indptr.copy(), A.indices.copy(), t.data.astype(np.int64) - 1,
                           sub.indptr.copy(), sub.indices.copy())
        return sub

    def columns(self, G) -> sp.csr_matrix:
        """``G B`` of a (sparse) matrix with n columns (constraint Jacobians)."""
        G = sp.csr_matrix(G)
        if self.R is not None:
            G = (G @ self.T).tocsr()
        return G[:, self.free]

    def expand(self, u_free: np.ndarray) -> np.ndarray:
        """``B u`` (fixed coordinates zero): a global vector (n,) or block (n, k)."""
        u_free = np.asarray(u_free)
        out = np.zeros((self.n,) + u_free.shape[1:], dtype=np.result_type(u_free.dtype, float))
        out[self.free] = u_free
        return self.to_space(out)

    def impose(self, q: np.ndarray, values: np.ndarray) -> None:
        """Set the fixed components (plate axes) of ``q`` in place to those of ``values``."""
        if self.R is None:
            q[self.fixed] = values[self.fixed]
            return
        u, w = self.to_plate(q), self.to_plate(values)
        u[self.fixed] = w[self.fixed]
        q[:] = self.to_space(u)

    def support_power(self, r: np.ndarray, v: np.ndarray) -> float:
        """``r . v`` over the fixed coordinates (plate axes): the power of the reactions ``r``
        (the residual of the equations of motion) at the supports and prescribed coordinates."""
        if self.R is None:
            return float(r[self.fixed] @ v[self.fixed])
        return float(r @ v - self.vector(r) @ self.vector(v))

    def stacked(self, other: Reduction) -> Reduction:
        """This basis followed by ``other`` (a block-diagonal basis; same rotation)."""
        R = self.R if self.R is not None else other.R
        tri = np.concatenate([self.triples, other.triples + self.n]) if R is not None else None
        return Reduction(np.concatenate([self.fixed, other.fixed]), R, tri)
