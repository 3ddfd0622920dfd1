"""Observed convergence order of the natural frequencies in the mesh size h.

For every element x mesh pattern x boundary-condition family the eight lowest
transverse frequencies are computed on meshes of ``n = 4, 8, 16, 32, 64``
cells per unit length (h = 1/n) and compared with a Rayleigh-Ritz reference
of high degree (``flexplate.reference.ritz.ritz_transverse``, docs/ritz.md).
The observed order of mode k between the meshes n and 2n is

    p_k = log2(|e_k(n)| / |e_k(2n)|),   e_k = omega_k(h) / omega_k,ref - 1.

A case whose worst order at the finest pair is below 1.8 is re-run on one more
mesh (``--extend-to``, default 128) to tell a pre-asymptotic dip from a lower
rate. At the finest mesh of every case the frequencies are solved a second
time with another shift of the eigensolver; their difference estimates the
round-off floor below which an error (and its order) means nothing.

Run from the repository root::

    python bench/convergence_orders.py [--quick] [--json bench/convergence_orders.json]

``--quick`` (n = 4, 8, 16, Ritz degree 30, no extension) takes seconds; the
full run takes several minutes on two cores. The JSON holds, per case, the
frequencies and signed relative errors per mesh and mode, the orders, a
reference-free three-mesh order, the reference, the round-off estimate and
the worst orders.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from functools import cache
from itertools import pairwise
from pathlib import Path

import numpy as np
import scipy

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.reference.ritz import ritz_transverse

E, NU, RHO, THICKNESS = 1.0, 0.3, 1.0, 0.01
SECTION = Section(Material(E=E, nu=NU, rho=RHO), thickness=THICKNESS)
N_MODES = 8
SECOND_ORDER = 1.8
#: a mode whose |error| is below this fraction of the case's largest one is a
#: near-cancellation of error terms: its "order" is not a rate
SMALL_ERROR = 0.05
#: errors below this multiple of the round-off (or reference) uncertainty are not rates
NOISE_FACTOR = 10.0
#: second eigensolver shift (units of omega0^2) for the round-off estimate (default -0.5)
CHECK_SHIFT = -2.0
TRIANGLES = ("dkt-spacar", "dkt-batoz")
PATTERNS = ("/", "\\", "diamond", "star")
FAMILIES = (("SSSS", 1.0), ("CCCC", 1.0), ("CFFF", 1.0), ("FFFF", 1.0), ("FFFF", 2.0))
#: symmetry class of the twisting modes per boundary condition (Ritz labels, docs/ritz.md):
#: free plate antisymmetric about both mid-lines; cantilever antisymmetric about y = b/2 (torsion)
TWIST_CLASS = {"FFFF": "AA", "CFFF": "-A"}
FULL = {"levels": (4, 8, 16, 32, 64), "degree": 60, "check_degree": 50, "extend_to": 128}
QUICK = {"levels": (4, 8, 16), "degree": 30, "check_degree": 25, "extend_to": 0}


@dataclass(frozen=True)
class Case:
    """One convergence study: an element on a pattern, a boundary condition, a plate.

    Attributes
    ----------
    element : str
        Element name (``"dkt-spacar"``, ``"dkt-batoz"``, ``"ancf-tp"``).
    pattern : str
        Triangle pattern (``"/"``, ``"\\\\"``, ``"diamond"``, ``"star"``) or ``"quad"``.
    bc : str
        Four letters for the edges x=0, y=0, x=a, y=b.
    a, b : float
        Plate lengths in x and y [m].
    """

    element: str
    pattern: str
    bc: str
    a: float = 1.0
    b: float = 1.0

    @property
    def family(self) -> str:
        """Boundary-condition family with the plate shape, e.g. ``"FFFF 2:1"``."""
        return f"{self.bc} {self.a / self.b:g}:1"

    @property
    def label(self) -> str:
        """Human-readable name of the case."""
        return f"{self.element} {self.pattern} {self.family}"


def build_cases() -> list[Case]:
    """All cases of the study, triangles first, then the ANCF quadrilateral.

    Returns
    -------
    list of Case
        Every triangle element on every pattern and ``ancf-tp`` on quads, each
        for SSSS, CCCC, CFFF and FFFF on the unit square and FFFF on the 2:1 plate.
    """
    combos = [(el, pat) for el in TRIANGLES for pat in PATTERNS] + [("ancf-tp", "quad")]
    return [Case(el, pat, bc, a, 1.0) for el, pat in combos for bc, a in FAMILIES]


# ---------------------------------------------------------------------------
# reference and finite-element frequencies
# ---------------------------------------------------------------------------
@cache
def reference(bc: str, aspect: float, degree: int, check_degree: int) -> dict:
    """Ritz reference frequencies of one plate, with an error estimate.

    Parameters
    ----------
    bc : str
        Boundary conditions.
    aspect : float
        ``b/a`` [-].
    degree : int
        Ritz degree of the reference values.
    check_degree : int
        Lower degree; ``|Omega(check_degree) / Omega(degree) - 1|`` estimates
        the reference's own relative error (nested spaces: the values decrease
        monotonically with the degree towards the exact ones).

    Returns
    -------
    dict
        ``Omega`` (``omega / omega0``, ``omega0`` with the length ``a``),
        ``symmetry`` classes, ``uncertainty`` (relative) and the degrees.
    """
    hi = ritz_transverse(bc, aspect=aspect, nu=NU, degree=degree, n_modes=N_MODES)
    lo = ritz_transverse(bc, aspect=aspect, nu=NU, degree=check_degree, n_modes=N_MODES)
    return {"method": "ritz", "degree": degree, "check_degree": check_degree,
            "Omega": hi.Omega.tolist(), "symmetry": list(hi.symmetry),
            "uncertainty": np.abs(lo.Omega / hi.Omega - 1.0).tolist()}


def reference_omega(case: Case, ref: dict) -> np.ndarray:
    """Reference circular frequencies [rad/s] of a case.

    Parameters
    ----------
    case : Case
    ref : dict
        As returned by :func:`reference`.

    Returns
    -------
    numpy.ndarray
        ``(N_MODES,)`` frequencies, ``Omega * pi^2 sqrt(D / (rho h a^4))``.
    """
    omega0 = math.pi**2 * math.sqrt(SECTION.D / (RHO * THICKNESS * case.a**4))
    return np.asarray(ref["Omega"]) * omega0


def make_mesh(case: Case, n: int):
    """Structured mesh with ``n`` cells per unit length (h = 1/n) in both directions.

    Parameters
    ----------
    case : Case
    n : int
        Cells per unit length.

    Returns
    -------
    flexplate.mesh.Mesh
    """
    nx, ny = round(n * case.a), round(n * case.b)
    if case.pattern == "quad":
        return rectangle_quads(nx, ny, case.a, case.b)
    return rectangle_triangles(nx, ny, case.a, case.b, pattern=case.pattern)


def fe_frequencies(case: Case, n: int, check_roundoff: bool = False) -> dict:
    """Lowest elastic transverse frequencies of a case on one mesh.

    Parameters
    ----------
    case : Case
    n : int
        Cells per unit length.
    check_roundoff : bool, optional
        Solve a second time with the shift ``CHECK_SHIFT`` and record
        ``|omega' / omega - 1|`` per mode as ``roundoff``.

    Returns
    -------
    dict
        ``omega`` [rad/s] (ascending, rigid modes excluded), ``dofs`` (free
        coordinates), ``seconds`` (wall time of model and solve) and, if
        asked, ``roundoff``.
    """
    t0 = time.perf_counter()
    model = Model(make_mesh(case, n), case.element, SECTION, bc=case.bc, subproblem="transverse")
    omega = _solve(model, None)
    out = {"omega": omega.tolist(), "dofs": int(model.n_free), "seconds": time.perf_counter() - t0}
    if check_roundoff:
        out["roundoff"] = np.abs(_solve(model, CHECK_SHIFT) / omega - 1.0).tolist()
    return out


def _solve(model: Model, shift: float | None) -> np.ndarray:
    """The ``N_MODES`` lowest transverse circular frequencies of a model."""
    res = modal(model, ModalSettings(n_modes=N_MODES, kind="transverse", shift=shift))
    if len(res.omega) < N_MODES:
        raise RuntimeError(f"only {len(res.omega)} transverse modes found")
    return res.omega


# ---------------------------------------------------------------------------
# orders
# ---------------------------------------------------------------------------
def observed_orders(errors: np.ndarray) -> np.ndarray:
    """Orders ``log2(|e(n)| / |e(2n)|)`` of successive meshes.

    Parameters
    ----------
    errors : numpy.ndarray
        ``(levels, modes)`` signed relative errors on meshes n, 2n, 4n, ...

    Returns
    -------
    numpy.ndarray
        ``(levels - 1, modes)`` orders; NaN where an error is exactly zero.
    """
    e = np.abs(errors)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.log2(e[:-1] / e[1:])
    return np.where(np.isfinite(p), p, np.nan)


def self_orders(omega: np.ndarray) -> np.ndarray:
    """Reference-free orders from three successive meshes (Richardson).

    ``p = log2((w(n) - w(2n)) / (w(2n) - w(4n)))`` needs no reference and
    agrees with :func:`observed_orders` once the error behaves like ``C h^p``;
    a disagreement shows a pre-asymptotic mesh or a limited reference.

    Parameters
    ----------
    omega : numpy.ndarray
        ``(levels, modes)`` frequencies.

    Returns
    -------
    numpy.ndarray
        ``(levels - 2, modes)``; NaN where the differences change sign.
    """
    d = omega[:-1] - omega[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = d[:-1] / d[1:]
        return np.log2(np.where(ratio > 0, ratio, np.nan))


def sign_changes(errors: np.ndarray) -> np.ndarray:
    """Where the error changes sign between successive meshes.

    Parameters
    ----------
    errors : numpy.ndarray
        ``(levels, modes)`` signed errors.

    Returns
    -------
    numpy.ndarray
        ``(levels - 1, modes)`` booleans; an order across a sign change
        measures a crossing of the reference, not a rate.
    """
    return np.sign(errors[:-1]) * np.sign(errors[1:]) < 0


def unreliable_modes(errors: np.ndarray, crossed: np.ndarray, noise: np.ndarray) -> dict[int, str]:
    """Modes whose order at the finest pair is not a convergence rate, with the reason.

    Parameters
    ----------
    errors : numpy.ndarray
        ``(levels, modes)`` signed errors.
    crossed : numpy.ndarray
        ``(levels - 1, modes)`` sign changes (:func:`sign_changes`).
    noise : numpy.ndarray
        ``(modes,)`` relative uncertainty of the finest error (round-off plus reference).

    Returns
    -------
    dict of int to str
        1-based mode -> ``"sign change"`` (the error crossed zero between the
        two finest meshes), ``"small"`` (|error| below ``SMALL_ERROR`` times the
        largest of the case: cancelling error terms) or ``"noise"`` (below
        ``NOISE_FACTOR`` times the uncertainty).
    """
    last = np.abs(errors[-1])
    out = {}
    for k in range(last.size):
        if crossed[-1, k]:
            out[k + 1] = "sign change"
        elif last[k] < NOISE_FACTOR * noise[k]:
            out[k + 1] = "noise"
        elif last[k] < SMALL_ERROR * last.max():
            out[k + 1] = "small"
    return out


def worst_order(orders_last: np.ndarray, skip: dict[int, str] | None = None) -> dict:
    """Minimum order over the modes of one pair of meshes.

    Parameters
    ----------
    orders_last : numpy.ndarray
        ``(modes,)`` orders of the pair.
    skip : dict of int to str, optional
        1-based modes to leave out (:func:`unreliable_modes`).

    Returns
    -------
    dict
        ``order``, its 1-based ``mode`` and ``not_second_order`` (order below
        ``SECOND_ORDER``); ``order`` None if every mode was skipped.
    """
    p = np.array(orders_last, dtype=float)
    p[[k - 1 for k in (skip or {})]] = np.nan
    if np.all(np.isnan(p)):
        return {"order": None, "mode": None, "not_second_order": None}
    k = int(np.nanargmin(p))
    return {"order": float(p[k]), "mode": k + 1, "not_second_order": bool(p[k] < SECOND_ORDER)}


def twisting_modes(bc: str, ref: dict) -> list[int]:
    """1-based numbers of the twisting modes (``TWIST_CLASS``) of a plate.

    Parameters
    ----------
    bc : str
        Boundary conditions.
    ref : dict
        As returned by :func:`reference`.

    Returns
    -------
    list of int
        Empty for boundary conditions without free edges.
    """
    cls = TWIST_CLASS.get(bc)
    return [k + 1 for k, s in enumerate(ref["symmetry"]) if s == cls]


# ---------------------------------------------------------------------------
# one case
# ---------------------------------------------------------------------------
def run_levels(case: Case, levels: tuple[int, ...], check_roundoff: bool) -> list[dict]:
    """FE frequencies of a case on the given meshes, round-off checked on the finest."""
    return [fe_frequencies(case, n, check_roundoff and n == levels[-1]) for n in levels]


def analyse(case: Case, runs: list[dict], levels: tuple[int, ...], ref: dict, base_pairs: int) -> dict:
    """Errors, orders and worst orders of a case from its FE runs.

    Parameters
    ----------
    case : Case
    runs : list of dict
        :func:`fe_frequencies` per mesh of ``levels``.
    levels : tuple of int
        Cells per unit length, each twice the previous.
    ref : dict
        Reference of the case's plate (:func:`reference`).
    base_pairs : int
        Number of mesh pairs of the base study (the rest is the extension).

    Returns
    -------
    dict
        The JSON record of the case.
    """
    omega = np.array([r["omega"] for r in runs])
    errors = omega / reference_omega(case, ref)[None, :] - 1.0
    orders, crossed = observed_orders(errors), sign_changes(errors)
    roundoff = np.asarray(runs[-1].get("roundoff", np.zeros(N_MODES)))
    skip = unreliable_modes(errors, crossed, roundoff + np.asarray(ref["uncertainty"]))
    return {**asdict(case), "family": case.family, "levels": list(levels), "reference": ref,
            "twisting_modes": twisting_modes(case.bc, ref), "dofs": [r["dofs"] for r in runs],
            "seconds": [round(r["seconds"], 3) for r in runs], "omega": omega.tolist(),
            "rel_error": errors.tolist(), "orders": _nan_to_none(orders),
            "sign_change": crossed.tolist(), "self_orders": _nan_to_none(self_orders(omega)),
            "roundoff_finest": roundoff.tolist(), "base_pairs": base_pairs,
            "worst": worst_order(orders[base_pairs - 1]),
            "worst_finest": {**worst_order(orders[-1], skip), "pair": list(levels[-2:]),
                             "skipped": {str(k): v for k, v in skip.items()}}}


def run_case(case: Case, settings: dict, check_roundoff: bool) -> dict:
    """Run one case on the base meshes and, if it is not second order, on finer ones.

    Parameters
    ----------
    case : Case
    settings : dict
        ``levels``, ``degree``, ``check_degree`` and ``extend_to``.
    check_roundoff : bool
        Estimate the round-off at the finest mesh.

    Returns
    -------
    dict
        The JSON record of the case (:func:`analyse`).
    """
    ref = reference(case.bc, case.b / case.a, settings["degree"], settings["check_degree"])
    levels = tuple(settings["levels"])
    runs = run_levels(case, levels, check_roundoff)
    rec = analyse(case, runs, levels, ref, len(levels) - 1)
    extra = _extension(levels[-1], settings["extend_to"])
    if rec["worst"]["not_second_order"] and extra:
        if check_roundoff:
            runs[-1].pop("roundoff", None)
        runs += run_levels(case, extra, check_roundoff)
        rec = analyse(case, runs, levels + extra, ref, len(levels) - 1)
    return rec


def _extension(finest: int, extend_to: int) -> tuple[int, ...]:
    """Mesh levels above ``finest`` up to ``extend_to`` (doubling)."""
    out, n = [], 2 * finest
    while extend_to and n <= extend_to:
        out.append(n)
        n *= 2
    return tuple(out)


def _nan_to_none(a: np.ndarray) -> list:
    """Nested list of ``a`` with NaN as None (valid JSON)."""
    return [[None if math.isnan(x) else float(x) for x in row] for row in a]


# ---------------------------------------------------------------------------
# printing
# ---------------------------------------------------------------------------
def _fmt(x) -> str:
    return "   nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:6.2f}"


def format_case(rec: dict) -> str:
    """Per-case block: the orders of every mode for each mesh pair.

    Parameters
    ----------
    rec : dict
        A record from :func:`run_case`.

    Returns
    -------
    str
    """
    twist = set(rec["twisting_modes"])
    head = "   pair  " + " ".join(f"{k:>5}{'t' if k in twist else ' '}" for k in range(1, N_MODES + 1))
    lines = [f"{rec['element']} {rec['pattern']} {rec['family']}  (t: twisting mode; *: error changes sign)",
             head]
    levels = rec["levels"]
    for i, row in enumerate(rec["orders"]):
        cells = [_fmt(p) + ("*" if rec["sign_change"][i][k] else " ") for k, p in enumerate(row)]
        lines.append(f"{levels[i]:>3}-{levels[i + 1]:<3}  " + "".join(cells))
    lines.append(f"  rel. error at n={levels[-1]}: " + " ".join(f"{e:+.1e}" for e in rec["rel_error"][-1]))
    lines.append("  round-off estimate:   " + " ".join(f"{e:.1e}" for e in rec["roundoff_finest"]))
    return "\n".join(lines)


def summary_table(records: list[dict], key: str) -> str:
    """Worst orders per element x pattern (rows) x family (columns), Markdown.

    Parameters
    ----------
    records : list of dict
        Records from :func:`run_case`.
    key : str
        ``"worst"`` (all modes, finest base pair) or ``"worst_finest"``
        (finest pair computed, unreliable modes left out).

    Returns
    -------
    str
        ``(k)`` is the mode attaining the minimum, ``!`` marks an order below
        ``SECOND_ORDER``; for ``worst_finest`` the pair is given where it is
        not the base one.
    """
    families = list(dict.fromkeys(r["family"] for r in records))
    rows = list(dict.fromkeys((r["element"], r["pattern"]) for r in records))
    cell = {(r["element"], r["pattern"], r["family"]): r for r in records}
    out = ["| element | pattern | " + " | ".join(families) + " | all >= 1.8 |",
           "|---|---|" + "---:|" * len(families) + ":---:|"]
    for el, pat in rows:
        recs = [cell.get((el, pat, f)) for f in families]
        ok = all(r is not None and r[key]["not_second_order"] is False for r in recs)
        txt = " | ".join(_worst_txt(r, key) for r in recs)
        out.append(f"| {el} | `{pat}` | {txt} | {'yes' if ok else 'no'} |")
    return "\n".join(out)


def _worst_txt(rec: dict | None, key: str) -> str:
    if rec is None:
        return "-"
    w = rec[key]
    if w["order"] is None:
        return "n/a"
    txt = f"{w['order']:.2f} ({w['mode']}){'!' if w['not_second_order'] else ''}"
    if key == "worst_finest" and len(rec["levels"]) - 1 > rec["base_pairs"]:
        txt += f" @{w['pair'][0]}-{w['pair'][1]}"
    return txt


def twisting_table(records: list[dict]) -> str:
    """Orders of the twisting modes at the last two mesh pairs of each case, Markdown."""
    out = ["| element | pattern | family | mode (class) | orders (pairs) | rel. error finest |",
           "|---|---|---|---|---|---:|"]
    for r in records:
        for k in r["twisting_modes"]:
            lv, pairs = r["levels"], range(max(0, len(r["orders"]) - 3), len(r["orders"]))
            ords = ", ".join(f"{_fmt(r['orders'][i][k - 1]).strip()} ({lv[i]}-{lv[i + 1]})" for i in pairs)
            out.append(f"| {r['element']} | `{r['pattern']}` | {r['family']} | {k} "
                       f"({r['reference']['symmetry'][k - 1]}) | {ords} | {r['rel_error'][-1][k - 1]:+.1e} |")
    return "\n".join(out)


# ---------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    argparse.Namespace
    """
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="n = 4, 8, 16, Ritz degree 30, no extension")
    ap.add_argument("--json", type=Path, default=None, help="write the results to this JSON file")
    ap.add_argument("--levels", type=int, nargs="+", default=None,
                    help="cells per unit length, each twice the previous (overrides --quick)")
    ap.add_argument("--extend-to", type=int, default=None,
                    help="finest mesh of the re-run of cases below 1.8 (0: none; full default 128)")
    ap.add_argument("--only", default=None,
                    help="run only the cases whose label contains this text, e.g. 'dkt-spacar / FFFF 2:1'")
    ap.add_argument("--no-roundoff", action="store_true", help="skip the round-off check (one solve less per case)")
    ap.add_argument("--threads", type=int, default=1, help="BLAS threads (needs threadpoolctl; default 1)")
    return ap.parse_args(argv)


def settings_of(args: argparse.Namespace) -> dict:
    """Mesh levels, Ritz degrees and extension of a run from the options."""
    settings = dict(QUICK if args.quick else FULL)
    if args.levels:
        levels = tuple(args.levels)
        if len(levels) < 2 or any(b != 2 * a for a, b in pairwise(levels)):
            raise SystemExit("--levels: give at least two sizes, each twice the previous")
        settings["levels"] = levels
    if args.extend_to is not None:
        settings["extend_to"] = args.extend_to
    return settings


def blas_threads(n: int):
    """Context limiting the BLAS threads to ``n`` (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=n, user_api="blas")


def run_all(cases: list[Case], settings: dict, check_roundoff: bool) -> list[dict]:
    """Run every case, printing its block as soon as it is done."""
    records = []
    for case in cases:
        t0 = time.perf_counter()
        rec = run_case(case, settings, check_roundoff)
        records.append(rec)
        print(format_case(rec), f"\n  [{time.perf_counter() - t0:.1f} s]\n", flush=True)
    return records


def _git_version() -> str:
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "src"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+modified src" if dirty else "")


def metadata(settings: dict, seconds: float, threads: int) -> dict:
    """Description of the run stored with the results."""
    return {"E": E, "nu": NU, "rho": RHO, "thickness": THICKNESS, "n_modes": N_MODES,
            "levels": list(settings["levels"]), "extend_to": settings["extend_to"],
            "h": "1/n (n cells per unit length in x and y)",
            "error": "omega_h / omega_ref - 1 (signed, relative)",
            "order": "log2(|e(n)| / |e(2n)|) per mode; self_orders: log2((w(n)-w(2n))/(w(2n)-w(4n)))",
            "reference": f"Ritz (flexplate.reference.ritz.ritz_transverse) at degree {settings['degree']}, "
                         f"uncertainty |Omega(p={settings['check_degree']})/Omega(p={settings['degree']}) - 1|",
            "roundoff": f"|omega(shift={CHECK_SHIFT}) / omega(default shift) - 1| at the finest mesh",
            "worst": "min order over the modes at the finest base pair, all modes",
            "worst_finest": ("min order at the finest pair computed, leaving out modes whose error changed "
                             f"sign, is below {NOISE_FACTOR} x (round-off + reference uncertainty) or below "
                             f"{SMALL_ERROR} x the case's largest error"),
            "twisting": TWIST_CLASS, "second_order_threshold": SECOND_ORDER,
            "total_seconds": round(seconds, 1), "blas_threads": threads, "flexplate": _git_version(),
            "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "machine": platform.platform()}


def report(records: list[dict], settings: dict, seconds: float) -> None:
    """Print the summary tables."""
    lv = settings["levels"]
    print(f"Worst observed order over modes 1-{N_MODES} at n = {lv[-2]} -> {lv[-1]}, all modes "
          f"(k): mode, !: below {SECOND_ORDER}\n")
    print(summary_table(records, "worst"))
    print(f"\nWorst order at the finest pair computed (cases below {SECOND_ORDER} re-run up to "
          f"n = {settings['extend_to']}), modes with a sign change, noise-level or small error left out\n")
    print(summary_table(records, "worst_finest"))
    print("\nTwisting modes (FFFF: class AA, CFFF: class -A, torsion)\n")
    print(twisting_table(records))
    print(f"\ntotal {seconds:.1f} s")


def main(argv: list[str] | None = None) -> int:
    """Run the study, print the tables and optionally write the JSON."""
    args = parse_args(argv)
    settings = settings_of(args)
    cases = [c for c in build_cases() if args.only is None or args.only in c.label]
    if not cases:
        raise SystemExit(f"--only {args.only!r} matches no case")
    t0 = time.perf_counter()
    with blas_threads(args.threads):
        records = run_all(cases, settings, not args.no_roundoff)
    seconds = time.perf_counter() - t0
    report(records, settings, seconds)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"meta": metadata(settings, seconds, args.threads), "cases": records}
        args.json.write_text(json.dumps(payload, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
