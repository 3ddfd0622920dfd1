"""Observed convergence order of the natural frequencies in the mesh size h.

For every element x mesh pattern x boundary-condition family the lowest
transverse frequencies are computed on meshes of ``n = 4, 8, 16, 32, 64``
cells per unit length (h = 1/n) and compared with a Rayleigh-Ritz reference
of high degree (``flexplate.reference.ritz.ritz_transverse``; docs/ritz.md).
The observed order of mode k between the meshes n and 2n is

    p_k = log2(|e_k(n)| / |e_k(2n)|),   e_k = omega_k(h) / omega_k,ref - 1.

Run from the repository root::

    python bench/convergence_orders.py [--quick] [--json bench/convergence_orders.json]

``--quick`` uses n = 4, 8, 16 and a lower Ritz degree (a smoke test, about a
minute); the full run takes a few minutes on two cores. The JSON holds the
frequencies, the signed relative errors per mesh and mode, the orders, a
reference-free three-mesh order per mode and the reference of every case.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import platform
import sys
import time
from dataclasses import asdict, dataclass
from functools import lru_cache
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
TRIANGLES = ("dkt-spacar", "dkt-batoz")
PATTERNS = ("/", "\\", "diamond", "star")
FAMILIES = (("SSSS", 1.0), ("CCCC", 1.0), ("CFFF", 1.0), ("FFFF", 1.0), ("FFFF", 2.0))
FULL = {"levels": (4, 8, 16, 32, 64), "degree": 60, "check_degree": 50}
QUICK = {"levels": (4, 8, 16), "degree": 30, "check_degree": 25}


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


@lru_cache(maxsize=None)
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
        Lower degree; ``|Omega(degree) / Omega(check_degree) - 1|`` bounds the
        reference's own relative error (nested spaces: the values decrease
        monotonically with the degree towards the exact ones).

    Returns
    -------
    dict
        ``Omega`` (dimensionless, ``omega / omega0`` with the length ``a``),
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


def fe_frequencies(case: Case, n: int) -> dict:
    """Lowest elastic transverse frequencies of a case on one mesh.

    Parameters
    ----------
    case : Case
    n : int
        Cells per unit length.

    Returns
    -------
    dict
        ``omega`` [rad/s] (ascending, rigid modes excluded), ``dofs`` (free
        coordinates) and ``seconds`` (wall time of model and solve).
    """
    t0 = time.perf_counter()
    model = Model(make_mesh(case, n), case.element, SECTION, bc=case.bc, subproblem="transverse")
    res = modal(model, ModalSettings(n_modes=N_MODES, kind="transverse"))
    if len(res.omega) < N_MODES:
        raise RuntimeError(f"{case.label}, n={n}: only {len(res.omega)} transverse modes found")
    return {"omega": res.omega.tolist(), "dofs": int(res.dofs), "seconds": time.perf_counter() - t0}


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

    ``p = log2((w(n) - w(2n)) / (w(2n) - w(4n)))``: it needs no reference and
    agrees with :func:`observed_orders` once the error behaves like ``C h^p``;
    a large disagreement shows a pre-asymptotic mesh or a limited reference.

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
        p = np.log2(np.where(ratio > 0, ratio, np.nan))
    return p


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


def twisting_modes(ref: dict) -> list[int]:
    """1-based numbers of the twisting modes of a free plate (class AA).

    Parameters
    ----------
    ref : dict
        As returned by :func:`reference`.

    Returns
    -------
    list of int
        Modes antisymmetric about both mid-lines (empty for unsplit classes).
    """
    return [k + 1 for k, s in enumerate(ref["symmetry"]) if s == "AA"]


def worst_order(orders: np.ndarray, crossed: np.ndarray) -> dict:
    """Minimum order over the modes at the finest pair of meshes.

    Parameters
    ----------
    orders, crossed : numpy.ndarray
        ``(levels - 1, modes)`` orders and sign-change flags.

    Returns
    -------
    dict
        ``order`` and its 1-based ``mode``, ``not_second_order`` (order below
        ``SECOND_ORDER``) and ``sign_change`` (the error of that mode crossed
        zero between the two meshes).
    """
    last = orders[-1]
    k = int(np.nanargmin(last))
    return {"order": float(last[k]), "mode": k + 1, "not_second_order": bool(last[k] < SECOND_ORDER),
            "sign_change": bool(crossed[-1, k])}


def run_case(case: Case, levels: tuple[int, ...], ref: dict) -> dict:
    """Frequencies, errors and orders of one case on all meshes.

    Parameters
    ----------
    case : Case
    levels : tuple of int
        Cells per unit length, each twice the previous.
    ref : dict
        Reference of the case's plate (:func:`reference`).

    Returns
    -------
    dict
        The JSON record of the case.
    """
    runs = [fe_frequencies(case, n) for n in levels]
    omega = np.array([r["omega"] for r in runs])
    errors = omega / reference_omega(case, ref)[None, :] - 1.0
    orders, crossed = observed_orders(errors), sign_changes(errors)
    return {**asdict(case), "family": case.family, "levels": list(levels), "reference": ref,
            "twisting_modes": twisting_modes(ref), "dofs": [r["dofs"] for r in runs],
            "seconds": [round(r["seconds"], 3) for r in runs], "omega": omega.tolist(),
            "rel_error": errors.tolist(), "orders": _nan_to_none(orders),
            "sign_change": crossed.tolist(), "self_orders": _nan_to_none(self_orders(omega)),
            "worst": worst_order(orders, crossed)}


def _nan_to_none(a: np.ndarray) -> list:
    """Nested list of ``a`` with NaN as None (valid JSON)."""
    return [[None if math.isnan(x) else float(x) for x in row] for row in a]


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
    lines = [f"{rec['element']} {rec['pattern']} {rec['family']}  (t: twisting mode; *: error changes sign)", head]
    levels = rec["levels"]
    for i, row in enumerate(rec["orders"]):
        cells = [_fmt(p) + ("*" if rec["sign_change"][i][k] else " ") for k, p in enumerate(row)]
        lines.append(f"{levels[i]:>3}-{levels[i + 1]:<3}  " + "".join(cells))
    err = " ".join(f"{e:+.1e}" for e in rec["rel_error"][-1])
    lines.append(f"  rel. error at n={levels[-1]}: {err}")
    return "\n".join(lines)


def summary_table(records: list[dict]) -> str:
    """Worst order at the finest pair per element x pattern (rows) x family (columns).

    Parameters
    ----------
    records : list of dict
        Records from :func:`run_case`.

    Returns
    -------
    str
        A Markdown table; ``(k)`` is the mode attaining the minimum, ``!`` marks
        an order below ``SECOND_ORDER`` and ``~`` a sign change of that mode.
    """
    families = list(dict.fromkeys(r["family"] for r in records))
    rows = list(dict.fromkeys((r["element"], r["pattern"]) for r in records))
    cell = {(r["element"], r["pattern"], r["family"]): r["worst"] for r in records}
    out = ["| element | pattern | " + " | ".join(families) + " | all >= 1.8 |",
           "|---|---|" + "---:|" * len(families) + ":---:|"]
    for el, pat in rows:
        ws = [cell.get((el, pat, f)) for f in families]
        txt = [_worst_txt(w) for w in ws]
        ok = all(w is not None and not w["not_second_order"] for w in ws)
        out.append(f"| {el} | `{pat}` | " + " | ".join(txt) + f" | {'yes' if ok else 'no'} |")
    return "\n".join(out)


def _worst_txt(w: dict | None) -> str:
    if w is None:
        return "-"
    flag = ("!" if w["not_second_order"] else "") + ("~" if w["sign_change"] else "")
    return f"{w['order']:.2f} ({w['mode']}){flag}"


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
    ap.add_argument("--quick", action="store_true", help="n = 4, 8, 16 and Ritz degree 30 (smoke test)")
    ap.add_argument("--json", type=Path, default=None, help="write the results to this JSON file")
    ap.add_argument("--levels", type=int, nargs="+", default=None,
                    help="cells per unit length, each twice the previous (overrides --quick)")
    ap.add_argument("--only", default=None,
                    help="run only the cases whose label contains this text, e.g. 'dkt-spacar / FFFF 2:1'")
    ap.add_argument("--threads", type=int, default=1, help="BLAS threads (needs threadpoolctl; default 1)")
    return ap.parse_args(argv)


def blas_threads(n: int):
    """Context limiting the BLAS threads to ``n`` (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=n, user_api="blas")


def settings_of(args: argparse.Namespace) -> dict:
    """Mesh levels and Ritz degrees of a run from the options."""
    settings = dict(QUICK if args.quick else FULL)
    if args.levels:
        levels = tuple(args.levels)
        if any(b != 2 * a for a, b in zip(levels, levels[1:])) or len(levels) < 2:
            raise SystemExit("--levels: give at least two sizes, each twice the previous")
        settings["levels"] = levels
    return settings


def run_all(cases: list[Case], settings: dict) -> list[dict]:
    """Run every case, printing its block as soon as it is done."""
    records = []
    for case in cases:
        t0 = time.perf_counter()
        ref = reference(case.bc, case.b / case.a, settings["degree"], settings["check_degree"])
        rec = run_case(case, settings["levels"], ref)
        records.append(rec)
        print(format_case(rec), f"\n  [{time.perf_counter() - t0:.1f} s]\n", flush=True)
    return records


def metadata(settings: dict, seconds: float, threads: int) -> dict:
    """Description of the run stored with the results."""
    return {"E": E, "nu": NU, "rho": RHO, "thickness": THICKNESS, "n_modes": N_MODES,
            "levels": list(settings["levels"]), "h": "1/n (n cells per unit length in x and y)",
            "error": "omega_h / omega_ref - 1 (signed, relative)",
            "order": "log2(|e(n)| / |e(2n)|) per mode; self_orders: log2((w(n)-w(2n))/(w(2n)-w(4n)))",
            "reference": f"Ritz (flexplate.reference.ritz.ritz_transverse) at degree {settings['degree']}, "
                         f"uncertainty |Omega(p={settings['check_degree']})/Omega(p={settings['degree']}) - 1|",
            "second_order_threshold": SECOND_ORDER, "total_seconds": round(seconds, 1),
            "blas_threads": threads, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "machine": platform.platform()}


def main(argv: list[str] | None = None) -> int:
    """Run the study, print the tables and optionally write the JSON."""
    args = parse_args(argv)
    settings = settings_of(args)
    cases = [c for c in build_cases() if args.only is None or args.only in c.label]
    if not cases:
        raise SystemExit(f"--only {args.only!r} matches no case")
    t0 = time.perf_counter()
    with blas_threads(args.threads):
        records = run_all(cases, settings)
    seconds = time.perf_counter() - t0
    print(f"Worst observed order over modes 1-{N_MODES} at n = {settings['levels'][-2]} -> "
          f"{settings['levels'][-1]}  ((k): mode, !: below {SECOND_ORDER}, ~: sign change)\n")
    print(summary_table(records))
    print(f"\ntotal {seconds:.1f} s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"meta": metadata(settings, seconds, args.threads), "cases": records}
        args.json.write_text(json.dumps(payload, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
