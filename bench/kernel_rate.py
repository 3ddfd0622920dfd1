"""Internal force + tangent evaluations per second, per element (one process).

``python bench/kernel_rate.py [--whatif] [--only ELEMENT[,ELEMENT...]]`` prints JSON rows. The kernel is
evaluated the way ``Model`` evaluates it (chunks of cells), at a deformed state. ``--only`` times the
named elements only (e.g. ``--only ancf-tp,ancf-fp``; same sizes as the full run); ``--force`` times
the internal force alone; ``--drilling A`` the DKT with the drilling factor A (default 1).
``FLEXPLATE_KERNELS=numpy`` times the NumPy reference kernels where an element has a compiled one.
``--whatif`` also times the DKT with its two three-operand ``einsum`` calls
(``D^T S D``) routed through ``einsum(..., optimize=True)``: a measurement of
the recommended change, made by wrapping ``numpy`` inside the benchmark only.
"""

import json
import sys
import time

import _common  # noqa: F401
import numpy as np


def rate(element, n, repeat=2, module_patch=None, force_only=False, options=None):
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads, rectangle_triangles
    from flexplate.model import Model

    mesh = rectangle_triangles(n, pattern="/") if element.startswith("dkt") else rectangle_quads(n)
    m = Model(mesh, element, Section(Material(1.0, 0.3, 1.0), 0.01), "FFFF", "full",
              element_options=options if element.startswith("dkt") and options else {})
    q = m.q0 + 1e-3 * np.random.default_rng(0).standard_normal(m.q0.shape)
    nd = len(m.element.dof_names)
    chunks = m._chunks() if m.chunked else [(slice(None), np.arange(mesh.n_nodes), m.kernel)]
    best_w = best_c = np.inf
    for k in range(repeat):
        # a new state every repeat: a kernel may keep what it computed for the last state (the DKT's axes)
        qn = (q + 1e-9 * k).reshape(-1, nd)
        t, c = time.perf_counter(), time.process_time()
        for _, nodes, ck in chunks:
            (ck.internal_force if force_only else ck.force_and_tangent)(qn[nodes].ravel())
        best_w, best_c = min(best_w, time.perf_counter() - t), min(best_c, time.process_time() - c)
    return {"element": element, "cells": mesh.n_cells, "chunk": m.chunk_size, "wall_rate": mesh.n_cells / best_w,
            "cpu_rate": mesh.n_cells / best_c}


class _NumpyOptimized:
    """``numpy`` with ``einsum(optimize=True)`` for three or more operands."""

    def __getattr__(self, name):
        return getattr(np, name)

    @staticmethod
    def einsum(*args, **kw):
        if isinstance(args[0], str) and args[0].count(",") >= 2:
            kw.setdefault("optimize", True)
        return np.einsum(*args, **kw)


if __name__ == "__main__":
    sizes = {"dkt-spacar": 256, "dkt-batoz": 128, "ancf-tp": 64, "ancf-fp": 32}
    if "--only" in sys.argv:
        names = sys.argv[sys.argv.index("--only") + 1].split(",")
        unknown = [e for e in names if e not in sizes]
        if unknown:
            sys.exit(f"--only: unknown element {unknown[0]!r}; allowed: {', '.join(sizes)}")
        sizes = {e: sizes[e] for e in names}
    force_only = "--force" in sys.argv
    options = {"drilling": float(sys.argv[sys.argv.index("--drilling") + 1])} if "--drilling" in sys.argv else None
    rows = [rate(e, n, force_only=force_only, options=options) for e, n in sizes.items()]
    if options:
        for r in rows:
            r.update(options)
    if "--whatif" in sys.argv:
        from flexplate.elements.dkt import spacar as dkt_spacar

        dkt_spacar.np = _NumpyOptimized()
        r = rate("dkt-spacar", 256)
        r["element"] = "dkt-spacar (einsum optimize=True, what-if)"
        rows.append(r)
        dkt_spacar.np = np
    print(json.dumps(rows))
