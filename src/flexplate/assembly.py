"""Batched element arrays to sparse matrices with a reusable pattern.

The sparsity pattern is computed once per mesh; every later assembly is one
ordered scatter-add of the element entries into the CSR data array, which
may be done on consecutive chunks of cells (the result is the same to the
last bit, since every slot receives its contributions in cell order).

Memory: the pattern is built at the level of *node pairs*. A cell of ``nn``
nodes with ``nd`` coordinates per node stores ``nn * nn`` int32 pair indices
(not ``(nn nd)^2`` slot indices); the CSR slot of an element entry is
computed per chunk from the pair index and a few per-node arrays. With a
``keep`` mask the assembler produces the matrix on the kept coordinates only
(the free coordinates of a model), without forming the full matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

_I32 = np.iinfo(np.int32).max
#: bytes of CSR slot maps an assembler keeps between assemblies
SLOT_CACHE_BYTES = 64 << 20


def _index_dtype(maxval: int):
    return np.int32 if maxval < _I32 else np.int64


#: patterns of at least this many entries are built by the compiled loop (when Numba imports and
#: ``FLEXPLATE_KERNELS`` allows): below it, loading Numba costs more than the NumPy gathers
COMPILED_PATTERN_NNZ = 1 << 22


def _columns(rp, pJ, w, first, nf, row_start, cw, row_node, indptr, nnz: int, idt) -> np.ndarray:
    """The column index of every CSR entry, (nnz,) of ``idt``: a node's kept rows share the
    columns of its node pairs (docs/performance.md#note-on-reference-state-assembly)."""
    from .elements import compiled

    if nnz >= COMPILED_PATTERN_NNZ and compiled.enabled():
        from .elements.compiled.pattern import csr_columns

        out = np.empty(nnz, dtype=idt)
        csr_columns(rp, pJ.astype(np.int64), w.astype(np.int64), first.astype(np.int64), nf, row_start, out)
        return out
    return _columns_numpy(pJ, w, first, cw, rp, row_node, indptr, nnz, idt)


def _columns_numpy(pJ, w, first, cw, rp, row_node, indptr, nnz: int, idt) -> np.ndarray:
    """The NumPy reference of :func:`_columns`: the column pattern of each node's rows, gathered
    once per kept coordinate."""
    pattern = np.repeat(first[pJ] - cw[:-1], w) + np.arange(cw[-1])
    seg = np.repeat(cw[rp[row_node]] - indptr[:-1].astype(np.int64), np.diff(indptr).astype(np.int64))
    seg += np.arange(nnz)
    return pattern[seg].astype(idt)


class Assembler:
    """Scatter ``(n_cells, k, k)`` element matrices into one CSR matrix.

    Parameters
    ----------
    cell_dofs : (n_cells, k) int array
        Global coordinate indices of each cell.
    n_dofs : int
        Number of global coordinates.
    keep : (n_dofs,) bool array, optional
        Assemble only the rows and columns of these coordinates (numbered in
        order); default all.

    ``Assembler.from_cells(cells, n_nodes, n_dofs_per_node, keep)`` is the
    memory-lean form for node-major coordinates (``node * nd + k``).
    """

    def __init__(self, cell_dofs: np.ndarray, n_dofs: int, keep=None):
        self._setup(np.asarray(cell_dofs, dtype=np.int64), int(n_dofs), 1, keep)

    @classmethod
    def from_cells(cls, cells: np.ndarray, n_nodes: int, n_dofs_per_node: int, keep=None) -> Assembler:
        obj = cls.__new__(cls)
        obj._setup(np.asarray(cells, dtype=np.int64), int(n_nodes), int(n_dofs_per_node), keep)
        return obj

    def _setup(self, cells, n_nodes, nd, keep):
        nc, nn = cells.shape
        self.cells, self.n_nodes, self.nd = cells, n_nodes, nd
        self.n_cells, self.k = nc, nn * nd
        n_full = n_nodes * nd
        keep = np.ones(n_full, bool) if keep is None else np.asarray(keep, bool).reshape(n_full)
        km = keep.reshape(n_nodes, nd)
        nf = km.sum(axis=1).astype(np.int64)  # kept coordinates per node
        self.n_full = n_full
        self.n_dofs = int(nf.sum())  # size of the assembled matrix
        idt = _index_dtype(max(self.n_dofs, n_full) + 1)
        # local index of each coordinate among its node's kept ones, -1 dropped
        local = np.where(km, np.cumsum(km, axis=1) - 1, -1).astype(idt)
        first = np.cumsum(nf) - nf  # reduced index of a node's first kept coordinate
        index = np.where(km, first[:, None] + local, -1).ravel().astype(idt)
        # node pairs coupled by a cell, sorted by (row node, column node)
        key = (cells[:, :, None] * n_nodes + cells[:, None, :]).ravel()
        uniq, inv = np.unique(key, return_inverse=True)
        del key
        pI, pJ = uniq // n_nodes, uniq % n_nodes
        del uniq
        self._pair = inv.reshape(nc, nn, nn).astype(_index_dtype(len(pI)))
        del inv
        w = nf[pJ]  # columns each pair contributes to a row of its row node
        rp = np.searchsorted(pI, np.arange(n_nodes + 1))
        cw = np.concatenate([[0], np.cumsum(w)])
        L = cw[rp[1:]] - cw[rp[:-1]]  # row length of every kept row of a node
        off = cw[:-1] - cw[rp[pI]]  # column offset of a pair within its row
        start = np.concatenate([[0], np.cumsum(nf * L)])
        self.nnz = nnz = int(start[-1])
        pdt = _index_dtype(nnz + 1)
        # CSR rows (kept coordinates, node-major)
        row_node = np.repeat(np.arange(n_nodes), nf)
        row_a = np.arange(self.n_dofs) - np.repeat(first, nf)
        indptr = np.empty(self.n_dofs + 1, dtype=pdt)
        indptr[:-1] = start[row_node] + row_a * L[row_node]
        indptr[-1] = nnz
        self._indices = _columns(rp, pJ, w, first, nf, start[:-1], cw, row_node, indptr, nnz, idt)
        self._indptr = indptr
        self._start = start[:-1].astype(pdt)
        self._rowlen = L.astype(pdt)
        self._off = off.astype(pdt)
        self._local = local
        self._index = index

    @property
    def cell_dofs(self) -> np.ndarray:
        """Global (unreduced) coordinate indices of each cell, (n_cells, k)."""
        return (self.cells[:, :, None] * self.nd + np.arange(self.nd)).reshape(self.n_cells, -1)

    # -- slots -----------------------------------------------------------------
    def slots(self, cells=slice(None)) -> np.ndarray:
        """CSR slot of every element entry of the cells ``cells`` (a slice),
        ``(m, k, k)``; dropped entries get the slot ``nnz``. Kept for the next call while the
        kept slots stay below ``SLOT_CACHE_BYTES`` (a time step assembles the same matrices
        again and again; a model too large for that computes them chunk by chunk)."""
        key = cells.indices(self.n_cells)
        cache = self.__dict__.setdefault("_slot_cache", {})
        if key in cache:
            return cache[key]
        s = self._slots(cells)
        if sum(a.nbytes for a in cache.values()) + s.nbytes <= SLOT_CACHE_BYTES:
            s.setflags(write=False)
            cache[key] = s
        return s

    def _slots(self, cells) -> np.ndarray:
        c = self.cells[cells]
        m, nn, nd = len(c), c.shape[1], self.nd
        loc = self._local[c].astype(np.int64)  # (m, nn, nd)
        row = self._start[c].astype(np.int64)[:, :, None] + loc * self._rowlen[c].astype(np.int64)[:, :, None]
        s = row[:, :, :, None, None] + self._off[self._pair[cells]].astype(np.int64)[:, :, None, :, None]
        s = s + loc[:, None, None, :, :]
        bad = (loc < 0)[:, :, :, None, None] | (loc < 0)[:, None, None, :, :]
        s[bad] = self.nnz
        return s.reshape(m, nn * nd, nn * nd)

    def dof_slots(self, cells=slice(None)) -> np.ndarray:
        """Assembled-vector index of every cell coordinate, ``(m, k)``; dropped ones get ``n_dofs``
        (kept like :meth:`slots`)."""
        key = ("dofs",) + cells.indices(self.n_cells)
        cache = self.__dict__.setdefault("_slot_cache", {})
        if key not in cache:
            d = self._dof_slots(cells)
            if sum(a.nbytes for a in cache.values()) + d.nbytes > SLOT_CACHE_BYTES:
                return d
            d.setflags(write=False)
            cache[key] = d
        return cache[key]

    def _dof_slots(self, cells) -> np.ndarray:
        c = self.cells[cells]
        d = self._index[(c[:, :, None] * self.nd + np.arange(self.nd)).reshape(len(c), -1)].astype(np.int64)
        d[d < 0] = self.n_dofs
        return d

    # -- assembly ----------------------------------------------------------------
    def new_data(self) -> np.ndarray:
        """A zero CSR data array (with the dump slot for dropped entries)."""
        return np.zeros(self.nnz + 1)

    def add_matrices(self, data: np.ndarray, element_matrices: np.ndarray, cells=slice(None)) -> None:
        """Add the element matrices of the cells ``cells`` (a slice) into ``data``, in cell order."""
        np.add.at(data, self.slots(cells).ravel(), np.asarray(element_matrices, dtype=float).ravel())

    def add_class_matrices(self, data: np.ndarray, class_matrices: np.ndarray, classes: np.ndarray,
                           cells=slice(None)) -> None:
        """:meth:`add_matrices` of cells that share their element matrices: cell ``c`` adds
        ``class_matrices[classes[c]]`` (the translation classes of a reference state). Large patterns
        (``COMPILED_PATTERN_NNZ``) scatter by the compiled loop without forming the cells' slots
        or matrices; the same additions in the same order."""
        from .elements import compiled

        if self.nnz >= COMPILED_PATTERN_NNZ and compiled.enabled():
            from .elements.compiled.scatter import scatter_classes

            lo, hi, _ = cells.indices(self.n_cells)
            scatter_classes(data, self.cells, self._local, self._start, self._rowlen, self._off, self._pair, lo, hi,
                            np.ascontiguousarray(class_matrices, dtype=float), np.asarray(classes))
            return
        self.add_matrices(data, class_matrices[classes[cells]], cells)

    def add_class_vectors(self, out: np.ndarray, class_vectors: np.ndarray, classes: np.ndarray,
                          cells=slice(None)) -> None:
        """:meth:`add_vectors` of cell ``c``'s vector ``class_vectors[classes[c]]``."""
        self.add_vectors(out, class_vectors[classes[cells]], cells)

    def add_vectors(self, out: np.ndarray, element_vectors: np.ndarray, cells=slice(None)) -> None:
        """Add the element vectors ``(m, k)`` of the cells ``cells`` into ``out`` (n_dofs + 1,), in cell
        order; or several at once, ``(m, k, j)`` into ``out`` (n_dofs + 1, j)."""
        idx = self.dof_slots(cells).ravel()
        np.add.at(out, idx, np.asarray(element_vectors, dtype=float).reshape((idx.size,) + out.shape[1:]))

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        """The CSR matrix of assembled ``data`` (from :meth:`new_data`)."""
        return sp.csr_matrix(
            (data[: self.nnz], self._indices.copy(), self._indptr.copy()), shape=(self.n_dofs, self.n_dofs)
        )

    def matrix(self, element_matrices: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices of all cells into a CSR matrix of the shared pattern."""
        data = self.new_data()
        self.add_matrices(data, element_matrices)
        return self.csr(data)

    def vector(self, element_vectors: np.ndarray) -> np.ndarray:
        """Sum element vectors ``(n_cells, k)`` into a global vector."""
        out = np.zeros(self.n_dofs + 1)
        self.add_vectors(out, element_vectors)
        return out[: self.n_dofs]

    @property
    def memory(self) -> int:
        """Bytes held by the pattern and the slot map."""
        return sum(a.nbytes for a in (self._pair, self._indices, self._indptr, self._start, self._rowlen,
                                      self._off, self._local, self._index))
