"""The column indices of an assembler's CSR pattern in one pass (``assembly.Assembler``).

Every kept coordinate of a node has the same columns: those of the node pairs of its row node,
in column-node order, each pair contributing the kept coordinates of its column node. The NumPy
reference (``assembly._columns_numpy``) gathers them through index arrays of the pattern's size;
this loop writes them straight into the result, a node's first row once and its other rows as
copies.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True, fastmath=False)
def csr_columns(rp, pJ, w, first, nf, row_start, out):  # pragma: no cover - compiled
    """Fill ``out`` (nnz,) with the column of every CSR entry.

    ``rp`` (n_nodes + 1,): the node pairs of each row node (sorted by column node); ``pJ`` the
    pairs' column nodes, ``w`` their kept coordinates; ``first`` a node's first kept
    coordinate, ``nf`` its kept count; ``row_start`` a node's first entry in ``out``."""
    for i in range(len(nf)):
        if nf[i] == 0:
            continue
        pos = row_start[i]
        k = pos
        for p in range(rp[i], rp[i + 1]):
            c0 = first[pJ[p]]
            for c in range(w[p]):
                out[k] = c0 + c
                k += 1
        L = k - pos
        for r in range(1, nf[i]):
            for j in range(L):
                out[pos + r * L + j] = out[pos + j]
