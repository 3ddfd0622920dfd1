"""Compiled scatter-add of cell arrays into an assembled array (``Model.motion_terms``).

The same additions in the same order as ``np.add.at(out, slots, values)`` (``Assembler``'s
ordered scatter: every slot receives its contributions in cell order), so the result is equal to
the last bit; ``np.add.at`` spends about 30 ns an entry on its general indexing, this loop a few.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, error_model="numpy")
def scatter_rows(out, slots, values):
    """``out[slots[i]] += values[i]`` in order of ``i``: ``out`` (N, j), ``slots`` (m,), ``values`` (m, j)."""
    for i in range(slots.shape[0]):
        s = slots[i]
        for k in range(values.shape[1]):
            out[s, k] += values[i, k]


@njit(cache=True, fastmath=False, error_model="numpy")
def scatter(out, slots, values):
    """``out[slots[i]] += values[i]`` in order of ``i``: ``out`` (N,), ``slots`` and ``values`` (m,)."""
    for i in range(slots.shape[0]):
        out[slots[i]] += values[i]


@njit(cache=True, fastmath=False, error_model="numpy")
def scatter_classes(data, cells, local, start, rowlen, off, pair, lo, hi, values, classes):
    """``Assembler.add_class_matrices`` of the cells ``lo:hi`` without their slot map: the CSR slot of
    each entry from the pattern's per-node arrays, in the order of ``np.add.at`` over the slots
    (cell, row node, row coordinate, column node, column coordinate); dropped entries skipped."""
    nn, nd = cells.shape[1], local.shape[1]
    for c in range(lo, hi):
        v = values[classes[c]]
        for a in range(nn):
            na = cells[c, a]
            for i in range(nd):
                la = local[na, i]
                if la < 0:
                    continue
                row = start[na] + la * rowlen[na]
                for b in range(nn):
                    nb = cells[c, b]
                    base = row + off[pair[c, a, b]]
                    for j in range(nd):
                        lb = local[nb, j]
                        if lb >= 0:
                            data[base + lb] += v[a * nd + i, b * nd + j]


def add_vectors(asm, out, element_vectors, cells=slice(None)):
    """``Assembler.add_vectors`` of ``(m, k, j)`` cell vectors into ``out`` (n_dofs + 1, j), compiled."""
    idx = asm.dof_slots(cells).ravel()
    scatter_rows(out, idx, np.ascontiguousarray(element_vectors, dtype=float).reshape(idx.size, -1))


def add_matrices(asm, data, element_matrices, cells=slice(None)):
    """``Assembler.add_matrices`` (into the CSR data array of the pattern computed once), compiled."""
    scatter(data, asm.slots(cells).ravel(), np.ascontiguousarray(element_matrices, dtype=float).ravel())

