"""Recompute the paper's Tables 1-10 and put them beside the printed values."""

from __future__ import annotations

import copy
import sys
import time
from dataclasses import dataclass

import numpy as np

from . import load_tables
from .cases import PAPER_THICKNESS, cantilever, paper_mesh

#: paper column label -> flexplate element name
ELEMENT_OF_COLUMN = {"SPACAR": "dkt-spacar", "ANCFtp": "ancf-tp", "ANCFfp": "ancf-fp"}
#: modal tables: (boundary conditions, sub-problem, element of a mesh-refinement table)
MODAL_TABLES = {
    3: ("FFFF", "transverse", "SPACAR"),
    4: ("FFFF", "transverse", "ANCFtp"),
    5: ("FFFF", "transverse", "ANCFfp"),
    6: ("FFFF", "transverse", None),
    7: ("SSSS", "transverse", None),
    8: ("CCCC", "transverse", None),
    9: ("FFFF", "inplane", "SPACAR"),
    10: ("FFFF", "inplane", None),
}
ALL_TABLES = tuple(range(1, 11))


def pattern_for(bc: str, subproblem: str) -> str:
    """The triangle pattern that reproduces each table (docs/reproduction.md)."""
    return "/" if (bc == "FFFF" and subproblem == "transverse") else "diamond"


def available(element: str) -> bool:
    from ..elements.base import element_class
    from ..errors import InputError

    try:
        element_class(element)
        return True
    except InputError:
        return False


def modal_column(element: str, n: int, bc: str, subproblem: str, n_modes: int = 10):
    """Omega of the lowest ``n_modes`` modes of the requested kind; None past the available modes."""
    from ..analysis.modal import ModalSettings, modal
    from ..elements.base import element_class
    from ..material import Material, Section
    from ..model import Model

    cls = element_class(element)
    mesh = paper_mesh(cls, n, pattern_for(bc, subproblem))
    model = Model(mesh, cls, Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS), bc, subproblem)
    kind = "inplane" if subproblem == "inplane" else "transverse"
    res = modal(model, ModalSettings(n_modes=n_modes, kind=kind))
    vals = [float(v) for v in res.Omega] + [None] * (n_modes - len(res.Omega))
    return vals, model


def analytic_column(table: int, bc: str, subproblem: str, n_modes: int = 10):
    from ..reference import ritz

    deg = ritz.paper_degree(table)
    if subproblem == "inplane":
        r = ritz.ritz_inplane(bc, degree=deg, n_modes=n_modes)
    else:
        r = ritz.ritz_transverse(bc, degree=deg, n_modes=n_modes)
    return [float(v) for v in r.Omega]


def _mesh_n(label: str) -> int:
    return int(label.split("x")[0])


@dataclass
class Progress:
    total: int
    quiet: bool = False
    done: int = 0
    t0: float = 0.0

    def step(self, what: str):
        self.done += 1
        if self.quiet:
            return
        width = 28
        k = int(width * self.done / max(self.total, 1))
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\r[{'#' * k}{'.' * (width - k)}] {self.done}/{self.total} {el:5.1f}s {what:<34}")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def compute_tables(tables=ALL_TABLES, quick: bool = False, quiet: bool = False) -> dict:
    """Our values in the schema of the paper's ``tables.json``.

    Entries of columns not computed (element not available) are ``None``.
    ``quick`` skips the 16x16 runs of the ANCF fully parametrized element.
    """
    paper = load_tables()
    out = {}
    jobs = []
    for t in tables:
        spec = paper[str(t)]
        if t in (1, 2):
            for mesh in spec["data"]["w"]:
                for col in spec["data"]["w"][mesh]:
                    jobs.append((t, mesh, col))
        else:
            for ci, col in enumerate(spec["columns"]):
                jobs.append((t, ci, col.get("element") or col.get("name") or MODAL_TABLES[t][2]))
    prog = Progress(len(jobs), quiet, t0=time.perf_counter())
    for t in tables:
        out[str(t)] = copy.deepcopy(paper[str(t)])
        out[str(t)].pop("title", None)
    for t, key, col in jobs:
        spec = out[str(t)]
        if t in (1, 2):
            el = ELEMENT_OF_COLUMN[col.split("_")[0]]
            nu = 0.0 if col.endswith("nu0.0") else 0.3
            skip = not available(el) or (quick and el == "ancf-fp" and _mesh_n(key) > 8)
            r = None if skip else cantilever(el, _mesh_n(key), spec["load"], nu=nu)
            spec["data"]["w"][key][col] = None if r is None else r.w
            spec["data"]["phi"][key][col] = None if r is None else r.phi
            prog.step(f"Table {t} {col} {key}")
            continue
        bc, sub, table_el = MODAL_TABLES[t]
        colspec = spec["columns"][key]
        if col == "Analytic":
            try:
                vals = analytic_column(t, bc, sub)
            except ImportError:
                vals = [None] * 10
        else:
            el = ELEMENT_OF_COLUMN[col]
            n = _mesh_n(colspec["mesh"])
            if not available(el) or (quick and el == "ancf-fp" and n > 8):
                vals = [None] * 10
            else:
                vals, model = modal_column(el, n, bc, sub)
                colspec["dofs_computed"] = model.n_dofs_paper
        for m in range(10):
            spec["modes"][str(m + 1)][key] = vals[m]
        prog.step(f"Table {t} {col} {colspec.get('mesh', '')}")
    return out
