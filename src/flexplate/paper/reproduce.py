"""Recompute the paper's Tables 1-10 and put them beside the printed values.

:func:`compute_reproduction` returns two dicts:

- ``tables``: our values in exactly the schema of the paper's ``tables.json``
  (same tables, keys, columns and mode keys; a column's ``dofs`` is the
  count of our model, ``None`` where a column was not computed), so a
  program can diff it against the print;
- ``extras``: the project's additional columns (the cantilever's clean
  SPACAR variant, the converged Rayleigh-Ritz values, the locking-free
  ``ancf-fp-nl``, ANCFfp with the exact mass beside the paper's 3x3-rule
  mass, ANCFfp with the tangential director fixed on SSSS edges, the ANCFfp
  cantilever with the director clamp), in a schema of their own (``extras.json``).

Which element, mesh pattern and boundary conditions reproduce each table is
documented in docs/reproduction.md; :data:`TABLE_SETUP` says it in one line.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, cast

from ..progress import Progress
from . import load_tables
from .cases import PAPER_THICKNESS, cantilever, paper_mesh, tangential_director_fixed
from .hotint import RUNS as HOTINT_RUNS
from .normalization import Omega, omega0, omega_n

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
#: Rayleigh-Ritz degree of the "converged" column (p = 30: modes 1-10 within 1e-8 of p = 60, docs/ritz.md)
RITZ_CONVERGED_DEGREE = 30
#: ... and with --quick (p = 21: within 1e-7 of p = 60)
RITZ_QUICK_DEGREE = 21
#: tables that get an ancf-fp-nl column beside ANCFfp
NL_TABLES = (1, 2, 6, 7, 8)
#: element options of the paper columns' *eigenvalue* runs: the ANCFfp tables were computed with the
#: consistent mass integrated by 3 x 3 Gauss points in the plane (thickness exact; docs/ancf.md#quadrature).
#: The static Tables 1, 2 do not involve the mass.
MODAL_OPTIONS = {"ANCFfp": {"mass_rule": 3}}
#: modal tables whose columns list the spectrum as computed, not classified by shape (all modes
#: normalized by omega_0): Table 5's 1x1 column prints in-plane modes 6-10 (docs/reproduction.md#table-5)
UNCLASSIFIED_TABLES = (5,)
#: tables that get the exact-mass ANCFfp column beside ANCFfp (beside each mesh column in Table 5)
EXACT_MASS_TABLES = (5, 6, 7, 8, 10)
#: named ``extra_fixed`` of the extra columns (a function of the mesh; the name keeps extras.json JSON)
EXTRA_FIXED = {"tangential_director": tangential_director_fixed}
#: Poisson's ratios of the per-nu cantilever extra columns (named '<key>_nu0.3', '<key>_nu0.0')
CANTILEVER_NUS = (0.3, 0.0)
#: shear factor of the Mindlin deflection in the normalization of the printed ANCFfp w of Table 2
#: (docs/reproduction.md#ancffp-cantilever)
CANTILEVER_SHEAR_FACTOR = 5.0 / 6.0
#: the cantilever as the paper's ANCFfp runs had it (cases.cantilever options;
#: docs/reproduction.md#ancffp-cantilever)
CANTILEVER_CASE: dict[str, Any] = {"clamp_free": ["x_z", "y_z"], "moment_on": "director", "phi_from": "rotation",
                   "edge_points": "nodes+midpoints", "shear_factor": CANTILEVER_SHEAR_FACTOR}

#: one line per table: how it is computed (docs/reproduction.md has the details)
TABLE_SETUP = {
    1: "cantilever (clamped x=0, side edges zero normal slope 'CMFM'), one-way '/' triangles or quads, "
       "unit edge moment; SPACAR with the extra constraint at (l, l-h) (slip_node)",
    2: "as Table 1, unit transverse edge force",
    3: "dkt-spacar, FFFF transverse, one-way '/' triangles, 3 dofs/node",
    4: "ancf-tp, FFFF transverse, quads, 9 dofs/node",
    5: "ancf-fp (h/l = 0.01, mass 3x3 Gauss in-plane), FFFF transverse, quads, 12 dofs/node, the lowest "
       "elastic modes of any shape, all normalized by omega_0 (1x1: modes 6-10 are in-plane)",
    6: "16x16, FFFF transverse: dkt-spacar one-way '/' (3/node), ancf-tp (9/node), ancf-fp (12/node, "
       "mass 3x3 Gauss in-plane)",
    7: "16x16, SSSS: dkt-spacar nested diamonds (3/node), ancf-tp (9/node), ancf-fp (12/node, mass 3x3 Gauss in-plane)",
    8: "16x16, CCCC: dkt-spacar nested diamonds (3/node), ancf-tp (9/node), ancf-fp (12/node, mass 3x3 Gauss in-plane)",
    9: "dkt-spacar, FFFF in-plane, nested diamonds, 2 dofs/node",
    10: "16x16, FFFF in-plane: dkt-spacar nested diamonds (2/node), ancf-tp (6/node), ancf-fp (7/node, "
        "mass 3x3 Gauss in-plane)",
}

#: the extra columns of extras.json and the report: name -> description
EXTRA_COLUMNS: dict[str, dict[str, Any]] = {
    "SPACAR_clean": {
        "tables": [1, 2], "element": "dkt-spacar", "beside": "SPACAR", "compare": "SPACAR",
        "description": "SPACAR without the extra loaded-edge node constraint (slip_node=False): side edges only",
    },
    "ANCFfp-nl_nu0.3": {
        "tables": [1, 2], "element": "ancf-fp-nl", "beside": "ANCFfp_nu0.3", "compare": "exact",
        "description": "ancf-fp-nl (fully parametrized ANCF without Poisson thickness locking), nu = 0.3; "
                       "deviation from the exact value 1",
    },
    "Ritz_converged": {
        "tables": [3, 4, 5, 6, 7, 8, 9, 10], "element": "ritz", "degree": RITZ_CONVERGED_DEGREE,
        "beside": "Analytic", "compare": "Analytic",
        "description": f"Rayleigh-Ritz, degree {RITZ_CONVERGED_DEGREE} (converged); deviation from the printed Analytic",
    },
    "ANCFfp-nl": {
        "tables": [6, 7, 8], "element": "ancf-fp-nl", "mesh": "16x16", "beside": "ANCFfp", "compare": "Ritz_converged",
        "description": "ancf-fp-nl, 16x16 (locking-free variant of ANCFfp); deviation from the converged Ritz value",
    },
    "ANCFfp_exact_mass": {
        "tables": list(EXACT_MASS_TABLES), "element": "ancf-fp", "options": {"mass_rule": "exact"},
        "beside": "ANCFfp", "compare": "ANCFfp",
        "description": "ancf-fp with the exactly integrated mass (the element's default) instead of the 3x3 "
                       "in-plane rule of the ANCFfp column; deviation from the printed ANCFfp value (Table 5: "
                       "one such column beside each mesh, named 'ANCFfp_exact_mass NxN')",
    },
    "ANCFtp48": {
        "tables": [4, 6, 7, 8], "element": "ancf-tp48", "beside": "ANCFtp", "compare": "Ritz_converged",
        "description": "ancf-tp48 (the conforming ANCF thin plate with the twist slope, not in the paper; "
                       "docs/elements.md) on the ANCFtp column's mesh; deviation from the converged Ritz value "
                       "(Table 4: one such column beside each mesh, named 'ANCFtp48 NxN')",
    },
    "ANCFfp_rxz": {
        "tables": [7], "element": "ancf-fp", "mesh": "16x16", "options": {"mass_rule": 3},
        "extra_fixed": "tangential_director", "beside": "ANCFfp", "compare": "ANCFfp",
        "description": "ancf-fp as the ANCFfp column (mass 3x3), SSSS with the tangential director also fixed on "
                       "every edge node (x_z on y0, y1; y_z on x0, x1: Sec. 3.1's 'r_x,z' variant); deviation from "
                       "the printed ANCFfp value: every mode lies below the print by 1.07-1.42e-5 relative",
    },
    "ANCFfp_hotint": {
        "tables": [5, 6, 7, 8, 10], "element": "ancf-fp", "options": {"mass_rule": 3},
        "runs": {str(t): [nde, list(g)] for t, (nde, g) in HOTINT_RUNS.items()},
        "extra_fixed": {"7": "tangential_director"},
        "beside": "ANCFfp", "compare": "ANCFfp",
        "description": "ancf-fp as the ANCFfp column (mass 3x3), the stiffness as HOTINT computes it: forward "
                       "differences of the forces with the Green strain F^T F/2 - I/2, 4x4x2 Gauss points, step "
                       "2 numdiffepsi max(1e-2, |q|), numdiffepsi 1e-9 (FFFF) and 2e-9 (SSSS with the tangential "
                       "director fixed, CCCC); Table 10 (in-plane, suggestive only): 5x5x2 points and 2e-9; "
                       "flexplate.paper.hotint; deviation from the printed ANCFfp value (Table 5: one such column "
                       "beside each mesh, named 'ANCFfp_hotint NxN')",
    },
    "ANCFfp_director_clamp": {
        "tables": [1, 2], "element": "ancf-fp", "nu": list(CANTILEVER_NUS),
        "case": dict(CANTILEVER_CASE),
        "beside": "ANCFfp", "compare": "ANCFfp",
        "description": "ancf-fp cantilever as the print has it: the director's in-plane components x_z, y_z "
                       "left free at the clamp x = 0, the end moment working on the director instead of the "
                       "slope, phi the mean of slope and director tilt (the linearized rotation), w and phi "
                       "averaged over the loaded edge's nodes and midpoints, and Table 2's w normalized by Eq. "
                       "(44) plus the Mindlin shear deflection F l/(kappa G h), kappa = 5/6; exact tangent; one "
                       "column per nu ('ANCFfp_director_clamp_nu0.3', '_nu0.0', beside ANCFfp_nu0.3, "
                       "ANCFfp_nu0.0); deviation from the printed ANCFfp value: one factor per mesh, within 1e-4",
    },
    "ANCFfp_hotint_static": {
        "tables": [1, 2], "element": "ancf-fp", "nu": list(CANTILEVER_NUS),
        "case": {**CANTILEVER_CASE, "hotint_fd": True},
        "beside": "ANCFfp", "compare": "ANCFfp",
        "description": "ANCFfp_director_clamp solved as HOTINT solved it: its finite-difference Jacobian "
                       "(5x5x3 Gauss points, numdiffepsi 1e-9) and one Newton iteration per load increment, the "
                       "last increment 0.3 of the load (flexplate.paper.hotint.static_solve); one column per nu; "
                       "deviation from the printed ANCFfp value: 39 of 40 entries agree, the 40th on a rounding "
                       "boundary",
    },
}


def cantilever_extra_meta(name: str) -> dict:
    """The EXTRA_COLUMNS entry of a cantilever extra column, with its own beside/compare and nu.

    A per-nu column '<key>_nu0.3' of an entry with ``nu`` sits beside (and is compared with) the
    paper column '<beside>_nu0.3'; other columns are their EXTRA_COLUMNS entry as it is.
    """
    if name in EXTRA_COLUMNS:
        return dict(EXTRA_COLUMNS[name])
    base, _, nu = name.rpartition("_nu")
    meta = dict(EXTRA_COLUMNS.get(base, {}))
    if "nu" not in meta:
        return {}
    meta["nu"] = float(nu)
    for k in ("beside", "compare"):
        if k in meta:
            meta[k] = f"{meta[k]}_nu{nu}"
    return meta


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


def modal_column(element: str, n: int, bc: str, subproblem: str, n_modes: int = 10,
                 element_options: dict | None = None, classified: bool = True, extra_fixed=(),
                 numdiffepsi: float | None = None, hotint_gauss=None):
    """Omega of the lowest ``n_modes`` modes of the requested kind; None past the available modes.

    ``element_options`` go to the model (e.g. ``{"mass_rule": 3}`` for ancf-fp, :data:`MODAL_OPTIONS`).
    ``classified=False``: the lowest elastic modes whatever their shape, all normalized by the
    sub-problem's reference frequency (omega_0 transverse, omega_n in-plane), as Table 5 prints them.
    ``extra_fixed``: the model's further fixed coordinates, or a function of the mesh that returns
    them (e.g. :func:`flexplate.paper.cases.tangential_director_fixed`).
    ``numdiffepsi``: ancf-fp only, the stiffness as HOTINT's finite differences with this step
    (:mod:`flexplate.paper.hotint`) instead of the exact tangent; ``hotint_gauss`` their Gauss
    rule (default :data:`flexplate.paper.hotint.GAUSS`).
    """
    from ..analysis.modal import ModalSettings, modal
    from ..elements.base import element_class
    from ..material import Material, Section
    from ..model import Model

    cls = element_class(element)
    mesh = paper_mesh(cls, n, pattern_for(bc, subproblem))
    extra = tuple(extra_fixed(mesh) if callable(extra_fixed) else extra_fixed)
    model = Model(mesh, cls, Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS), bc, subproblem, extra,
                  element_options=dict(element_options or {}))
    kind = "inplane" if subproblem == "inplane" else "transverse"
    extra_stiffness = None
    if numdiffepsi is not None:
        from .hotint import GAUSS, stiffness_correction

        extra_stiffness = stiffness_correction(model, numdiffepsi, gauss=hotint_gauss or GAUSS)
    res = modal(model, ModalSettings(n_modes=n_modes, kind=kind if classified else None),
                extra_stiffness=extra_stiffness)
    om = Omega(model, res) if classified else res.omega / (omega_n(model) if kind == "inplane" else omega0(model))
    vals = [float(v) for v in om] + [None] * (n_modes - len(om))
    return vals, model


def ritz_column(bc: str, subproblem: str, degree: int, n_modes: int = 10) -> list[float]:
    from ..reference import ritz

    fn = ritz.ritz_inplane if subproblem == "inplane" else ritz.ritz_transverse
    return [float(v) for v in fn(bc, degree=degree, n_modes=n_modes).Omega]


def analytic_column(table: int, bc: str, subproblem: str, n_modes: int = 10):
    """The Analytic column: Rayleigh-Ritz with the trial space that reproduces the print (docs/ritz.md)."""
    from ..reference.ritz_studies import paper_degree

    return ritz_column(bc, subproblem, paper_degree(table), n_modes)


def _mesh_n(label: str) -> int:
    return int(label.split("x")[0])


def _jobs(tables, quick: bool, paper: dict):
    """(table, kind, key, column label, element, mesh n) of every run, in order."""
    jobs: list[tuple[int, str, Any, str, str, int | None]] = []
    for t in tables:
        spec = paper[str(t)]
        if t in (1, 2):
            for mesh in spec["data"]["w"]:
                n = _mesh_n(mesh)
                for col in spec["data"]["w"][mesh]:
                    jobs.append((t, "cantilever", mesh, col, ELEMENT_OF_COLUMN[col.split("_")[0]], n))
                jobs.append((t, "cantilever-extra", mesh, "SPACAR_clean", "dkt-spacar", n))
                jobs.append((t, "cantilever-extra", mesh, "ANCFfp-nl_nu0.3", "ancf-fp-nl", n))
                for name in ("ANCFfp_director_clamp", "ANCFfp_hotint_static"):
                    for nu in EXTRA_COLUMNS[name]["nu"]:
                        jobs.append((t, "cantilever-extra", mesh, f"{name}_nu{nu:.1f}", "ancf-fp", n))
            continue
        bc, sub, table_el = MODAL_TABLES[t]
        for ci, col in enumerate(spec["columns"]):
            # a column of a table without a table element (table_el None) names its own
            label = cast(str, col.get("element") or col.get("name") or table_el)
            if label == "Analytic":
                jobs.append((t, "analytic", ci, label, "ritz", None))
            else:
                jobs.append((t, "modal", ci, label, ELEMENT_OF_COLUMN[label], _mesh_n(col["mesh"])))
                if label == "ANCFfp" and t in EXACT_MASS_TABLES:
                    name = "ANCFfp_exact_mass" + (f" {col['mesh']}" if table_el == "ANCFfp" else "")
                    jobs.append((t, "modal-extra", ci, name, "ancf-fp", _mesh_n(col["mesh"])))
                if label == "ANCFfp" and t in EXTRA_COLUMNS["ANCFfp_hotint"]["tables"]:
                    name = "ANCFfp_hotint" + (f" {col['mesh']}" if table_el == "ANCFfp" else "")
                    jobs.append((t, "modal-extra", ci, name, "ancf-fp", _mesh_n(col["mesh"])))
                if label == "ANCFfp" and t in EXTRA_COLUMNS["ANCFfp_rxz"]["tables"]:
                    jobs.append((t, "modal-extra", ci, "ANCFfp_rxz", "ancf-fp", _mesh_n(col["mesh"])))
                if label == "ANCFtp" and t in EXTRA_COLUMNS["ANCFtp48"]["tables"]:
                    name = "ANCFtp48" + (f" {col['mesh']}" if table_el == "ANCFtp" else "")
                    jobs.append((t, "modal-extra", ci, name, "ancf-tp48", _mesh_n(col["mesh"])))
        jobs.append((t, "modal-extra", "Ritz_converged", "Ritz_converged", "ritz", None))
        if t in NL_TABLES:
            jobs.append((t, "modal-extra", "ANCFfp-nl", "ANCFfp-nl", "ancf-fp-nl", 16))
    return jobs


def _skipped(element: str, n, quick: bool) -> bool:
    if element == "ritz":
        return False
    return not available(element) or (quick and element.startswith("ancf-fp") and n is not None and n > 8)


def n_steps(tables=ALL_TABLES, quick: bool = False) -> int:
    """Number of progress steps of :func:`compute_reproduction`."""
    return len(_jobs(tuple(tables), quick, load_tables()))


@dataclass
class _Runs:
    """The model runs of one reproduction, each computed once (tables share runs)."""

    modal_cache: dict = field(default_factory=dict)
    ritz_cache: dict = field(default_factory=dict)

    def modal(self, el, n, bc, sub, options=None, classified=True, fixed=None, numdiffepsi=None, gauss=None):
        """(Omega of modes 1-10, sub-problem dofs) of a :func:`modal_column` run."""
        key = (el, n, bc, sub, tuple(sorted((options or {}).items())), classified, fixed, numdiffepsi,
               None if gauss is None else tuple(gauss))
        if key not in self.modal_cache:
            vals, model = modal_column(el, n, bc, sub, element_options=options, classified=classified,
                                       extra_fixed=EXTRA_FIXED[fixed] if fixed else (), numdiffepsi=numdiffepsi,
                                       hotint_gauss=gauss)
            self.modal_cache[key] = (vals, int(model.n_subproblem_dofs))
        return self.modal_cache[key]

    def ritz(self, bc, sub, degree):
        """Omega of modes 1-10 of a :func:`ritz_column` run."""
        key = (bc, sub, degree)
        if key not in self.ritz_cache:
            self.ritz_cache[key] = ritz_column(bc, sub, degree)
        return self.ritz_cache[key]


@dataclass(frozen=True)
class _Job:
    """One job of :func:`_jobs` with the table it fills (paper schema) and that table's extras."""

    t: int
    kind: str
    key: Any
    col: str
    el: str
    n: int | None
    skip: bool
    spec: dict
    ex: dict

    @property
    def bc(self) -> str:
        """The table's boundary conditions."""
        return MODAL_TABLES[self.t][0]

    @property
    def sub(self) -> str:
        """The table's sub-problem."""
        return MODAL_TABLES[self.t][1]

    @property
    def classified(self) -> bool:
        """Whether the table's modes are classified by shape."""
        return self.t not in UNCLASSIFIED_TABLES

    def modal(self, runs: _Runs, options=None, classified=True, fixed=None, numdiffepsi=None, gauss=None):
        """(values, dofs) of the job's modal run (:meth:`_Runs.modal`); no values when skipped."""
        if self.skip:
            return [None] * 10, None
        return runs.modal(self.el, self.n, self.bc, self.sub, options, classified, fixed, numdiffepsi, gauss)

    def run_columns(self, dofs) -> dict:
        """The keys every extra column run on a mesh starts with."""
        return {"name": self.col, "element": self.el, "mesh": f"{self.n}x{self.n}", "dofs": dofs}

    def beside(self) -> str:
        """The paper column an extra column sits beside: Table 5's mesh column, else the element's."""
        return self.spec["columns"][self.key].get("element") or self.spec["columns"][self.key]["mesh"]


def _new_extras(tables: tuple, quick: bool) -> dict:
    """The extras of a reproduction before any run: the columns' metadata, each table empty."""
    extras: dict = {
        "source": "flexplate reproduction of DETC2007-34754: columns beside the paper's",
        "columns": {k: v for k, v in copy.deepcopy(EXTRA_COLUMNS).items() if set(v["tables"]) & set(tables)},
        "tables": {},
        "not_computed": [],
        "quick": bool(quick),
    }
    for t in tables:
        ex = extras["tables"].setdefault(str(t), {})
        if t in (1, 2):
            ex["data"] = {"w": {}, "phi": {}}
            ex["free_dofs"] = {}
        else:
            ex["columns"] = []
            ex["modes"] = {str(m): [] for m in range(1, 11)}
    return extras


def _not_computed(t: int, col: str, el: str, n) -> dict:
    """The extras' record of a skipped run, with why."""
    return {"table": t, "column": col, "mesh": f"{n}x{n}" if n else None,
            "reason": "--quick" if available(el) else f"element {el} not available"}


def _cantilever_run(job: _Job):
    """The cantilever of a paper column or an extra column; None when skipped."""
    if job.skip:
        return None
    n = cast(int, job.n)  # every cantilever job has a mesh
    if job.kind == "cantilever":
        return cantilever(job.el, n, job.spec["load"], nu=0.0 if job.col.endswith("nu0.0") else 0.3)
    meta = cantilever_extra_meta(job.col)
    # extras.json keeps the case's tuples as JSON lists
    case: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in meta.get("case", {}).items()}
    return cantilever(job.el, n, job.spec["load"], nu=meta.get("nu", 0.3), slip_node=job.col != "SPACAR_clean",
                      **case)


def _cantilever_job(job: _Job) -> None:
    """Tables 1, 2: w and phi into the table (paper column) or its extras, the free dofs into the extras."""
    r = _cantilever_run(job)
    w, phi = (None, None) if r is None else (r.w, r.phi)
    if job.kind == "cantilever":
        job.spec["data"]["w"][job.key][job.col] = w
        job.spec["data"]["phi"][job.key][job.col] = phi
    else:
        job.ex["data"]["w"].setdefault(job.key, {})[job.col] = w
        job.ex["data"]["phi"].setdefault(job.key, {})[job.col] = phi
    job.ex["free_dofs"].setdefault(job.key, {})[job.col] = None if r is None else r.dofs


def _set_column(spec: dict, key, vals) -> None:
    """Modes 1-10 of the paper column ``key``."""
    for m in range(10):
        spec["modes"][str(m + 1)][key] = vals[m]


def _analytic_job(job: _Job, runs: _Runs) -> None:
    """The Analytic column: Rayleigh-Ritz of the degree that reproduces the print."""
    from ..reference.ritz_studies import paper_degree

    _set_column(job.spec, job.key, runs.ritz(job.bc, job.sub, paper_degree(job.t)))


def _modal_job(job: _Job, runs: _Runs) -> None:
    """A paper column of a modal table: its values and its model's dofs."""
    vals, dofs = job.modal(runs, MODAL_OPTIONS.get(job.col), job.classified)
    job.spec["columns"][job.key]["dofs"] = dofs
    _set_column(job.spec, job.key, vals)


def _ritz_converged_column(job: _Job, runs: _Runs, quick: bool) -> tuple[list, dict]:
    """Rayleigh-Ritz of the converged degree (lower with ``quick``)."""
    deg = RITZ_QUICK_DEGREE if quick else RITZ_CONVERGED_DEGREE
    return runs.ritz(job.bc, job.sub, deg), {"name": job.col, "degree": deg}


def _exact_mass_column(job: _Job, runs: _Runs) -> tuple[list, dict]:
    """ANCFfp with the exactly integrated mass."""
    meta = EXTRA_COLUMNS["ANCFfp_exact_mass"]
    vals, dofs = job.modal(runs, meta["options"], job.classified)
    # Table 5: beside (and compared with) its mesh's column; Tables 6-8, 10: the ANCFfp column
    beside = job.beside()
    return vals, {**job.run_columns(dofs), "options": dict(meta["options"]), "beside": beside, "compare": beside}


def _hotint_column(job: _Job, runs: _Runs) -> tuple[list, dict]:
    """ANCFfp with HOTINT's finite-difference stiffness."""
    meta = EXTRA_COLUMNS["ANCFfp_hotint"]
    fixed = meta["extra_fixed"].get(str(job.t))
    nde, gauss = meta["runs"][str(job.t)]
    vals, dofs = job.modal(runs, meta["options"], job.classified, fixed, nde, gauss)
    beside = job.beside()
    return vals, {**job.run_columns(dofs), "options": dict(meta["options"]), "numdiffepsi": nde,
                  "gauss": list(gauss), "extra_fixed": fixed, "beside": beside, "compare": beside}


def _rxz_column(job: _Job, runs: _Runs) -> tuple[list, dict]:
    """ANCFfp, SSSS with the tangential director fixed on the edges."""
    meta = EXTRA_COLUMNS[job.col]
    vals, dofs = job.modal(runs, meta["options"], job.classified, meta["extra_fixed"])
    return vals, {**job.run_columns(dofs), "options": dict(meta["options"]), "extra_fixed": meta["extra_fixed"]}


def _extra_modal_column(job: _Job, runs: _Runs, quick: bool) -> tuple[list, dict]:
    """An extra column of a modal table: its values and its extras.json entry."""
    if job.col == "Ritz_converged":
        return _ritz_converged_column(job, runs, quick)
    if job.col.startswith("ANCFfp_exact_mass"):
        return _exact_mass_column(job, runs)
    if job.col.startswith("ANCFfp_hotint"):
        return _hotint_column(job, runs)
    if job.col == "ANCFfp_rxz":
        return _rxz_column(job, runs)
    vals, dofs = job.modal(runs)
    return vals, job.run_columns(dofs)


def _run_job(job: _Job, runs: _Runs, quick: bool) -> str:
    """Run one job into its table or its extras; returns the progress label."""
    t, col = job.t, job.col
    if job.kind.startswith("cantilever"):
        _cantilever_job(job)
        return f"Table {t} {col} {job.key}"
    if job.kind == "analytic":
        _analytic_job(job, runs)
        return f"Table {t} Analytic"
    if job.kind == "modal":
        _modal_job(job, runs)
        return f"Table {t} {col} {job.spec['columns'][job.key].get('mesh', '')}"
    vals, column = _extra_modal_column(job, runs, quick)
    job.ex["columns"].append(column)
    for m in range(10):
        job.ex["modes"][str(m + 1)].append(vals[m])
    return f"Table {t} {col}"


def compute_reproduction(tables=ALL_TABLES, quick: bool = False, quiet: bool = False,
                         progress: Progress | None = None) -> tuple[dict, dict]:
    """Our values in the paper's schema, and the extra columns.

    Entries of columns not computed (element not available, or skipped by
    ``quick``: the 16x16 runs of ``ancf-fp`` and ``ancf-fp-nl``) are ``None``.
    Runs shared by several tables (e.g. Table 3's 16x16 column and Table 6's
    SPACAR column) are computed once.
    """
    tables = tuple(tables)
    paper = load_tables()
    jobs = _jobs(tables, quick, paper)
    prog = progress if progress is not None else Progress(len(jobs), quiet)
    extras = _new_extras(tables, quick)
    out = {str(t): copy.deepcopy(paper[str(t)]) for t in tables}
    runs = _Runs()
    for t, kind, key, col, el, n in jobs:
        skip = _skipped(el, n, quick)
        if skip:
            extras["not_computed"].append(_not_computed(t, col, el, n))
        job = _Job(t, kind, key, col, el, n, skip, out[str(t)], extras["tables"][str(t)])
        prog.step(_run_job(job, runs, quick))
    return out, extras


def compute_tables(tables=ALL_TABLES, quick: bool = False, quiet: bool = False) -> dict:
    """Our values in the schema of the paper's ``tables.json`` (see :func:`compute_reproduction`)."""
    return compute_reproduction(tables, quick=quick, quiet=quiet)[0]
