"""Batched element arrays to sparse matrices with a reusable pattern.

The sparsity pattern and the map from element entries to CSR slots are
computed once per mesh; every later assembly is one ``bincount``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Assembler:
    """Scatter ``(n_cells, k, k)`` element matrices into one CSR matrix.

    Parameters
    ----------
    cell_dofs : (n_cells, k) int array
        Global coordinate indices of each cell.
    n_dofs : int
        Number of global coordinates.
    """

    def __init__(self, cell_dofs: np.ndarray, n_dofs: int):
        self.cell_dofs = np.asarray(cell_dofs, dtype=np.int64)
        self.n_dofs = int(n_dofs)
        n, k = self.cell_dofs.shape
        rows = np.broadcast_to(self.cell_dofs[:, :, None], (n, k, k)).ravel()
        cols = np.broadcast_to(self.cell_dofs[:, None, :], (n, k, k)).ravel()
        key = rows * self.n_dofs + cols
        uniq, self._slot = np.unique(key, return_inverse=True)
        self._indptr = np.searchsorted(uniq // self.n_dofs, np.arange(self.n_dofs + 1)).astype(np.int64)
        self._indices = (uniq % self.n_dofs).astype(np.int64)
        self.nnz = len(uniq)

    def matrix(self, element_matrices: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices into a CSR matrix of the shared pattern."""
        data = np.bincount(self._slot, weights=np.asarray(element_matrices).ravel(), minlength=self.nnz)
        return sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()), shape=(self.n_dofs, self.n_dofs))

    def vector(self, element_vectors: np.ndarray) -> np.ndarray:
        """Sum element vectors ``(n_cells, k)`` into a global vector."""
        return np.bincount(
            self.cell_dofs.ravel(), weights=np.asarray(element_vectors).ravel(), minlength=self.n_dofs
        )
