"""Limits checked before anything is allocated: the memory a model will need.

A model's analyses factorize matrices whose size grows with its coordinates. Measured
here (docs/performance.md): the 1024 x 1024 DKT modal, 3.15 M coordinates, peaks at
9.3 GB, about 3 kB per coordinate; ancf-tp 384 x 384 (1.3 M coordinates) at 7 GB, about
5.4 kB. ``BYTES_PER_COORDINATE`` per coordinate of a node (6 for the DKT, 9 for ancf-tp)
reproduces both: 600 x 6 = 3.6 kB, 600 x 9 = 5.4 kB. A model whose estimate exceeds the
machine's memory is refused with both numbers, instead of dying with MemoryError (or
being killed) half-way.
"""

from __future__ import annotations

import os

from .errors import InputError

#: estimated peak bytes of an analysis, per coordinate and per coordinate of a node
BYTES_PER_COORDINATE = 600
#: bytes of a mesh's arrays per node (coordinates, connectivity, node sets, cell checks)
MESH_BYTES_PER_NODE = 400


def machine_memory() -> int:
    """Physical memory of this machine [bytes] (MemTotal), or a large number when unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def _gb(n: float) -> str:
    return f"{n / 2**30:.3g} GB"


def check_mesh_size(n_nodes: int, n_cells: int, what: str = "the mesh") -> None:
    """Refuse a mesh whose arrays alone would not fit in memory."""
    need = MESH_BYTES_PER_NODE * (int(n_nodes) + int(n_cells))
    have = machine_memory()
    if need > 0.8 * have:
        raise InputError(f"{what}: {n_cells} cells and {n_nodes} nodes need about {_gb(need)} for the mesh alone; "
                         f"this machine has {_gb(have)}; allowed: a coarser mesh")


def check_model_size(n_nodes: int, dofs_per_node: int, what: str = "the model") -> None:
    """Refuse a model whose analyses would need more memory than the machine has."""
    n = int(n_nodes) * int(dofs_per_node)
    need = BYTES_PER_COORDINATE * dofs_per_node * n
    have = machine_memory()
    if need > 0.9 * have:
        raise InputError(f"{what}: {n} coordinates need about {_gb(need)} to solve (estimated, "
                         f"docs/performance.md); this machine has {_gb(have)}; allowed: a coarser mesh")
