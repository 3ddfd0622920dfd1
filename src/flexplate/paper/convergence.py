"""The convergence study of the paper's Sec. 4 as a figure: the relative error of each element's
transverse Omega against the converged Rayleigh-Ritz reference, per mesh and boundary condition
(``convergence_FFFF.png``, ``_SSSS``, ``_CCCC``: one figure per boundary condition).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .plotting import new_figure as _figure
from .plotting import save_png as _save_png


def _reference_transverse(bc: str, n_modes: int = 10) -> list[float]:
    ritz_transverse: Callable[..., Any] | None
    try:
        from ..reference.ritz import ritz_transverse
    except ImportError:
        ritz_transverse = None
    if ritz_transverse is not None:
        return [float(v) for v in ritz_transverse(bc, degree=17, n_modes=n_modes).Omega]
    if bc == "SSSS":
        from ..reference.closed_form import ssss_omega

        return [float(v) for v in ssss_omega(n_modes)]
    raise RuntimeError(
        f"no reference for {bc!r}: flexplate.reference.ritz.ritz_transverse is not available "
        "(only SSSS has a closed form)"
    )


#: elements of the convergence study of write_figures: the paper's three, then the
#: project's improved variants (docs/elements.md, docs/ancf.md)
CONVERGENCE_ELEMENTS = ("dkt-spacar", "ancf-tp", "ancf-fp", "dkt-batoz", "ancf-fp-nl", "ancf-tp48")
#: legend labels of the convergence plot
ELEMENT_LABELS = {
    "dkt-spacar": "dkt-spacar (paper: SPACAR)",
    "ancf-tp": "ancf-tp (paper: ANCFtp)",
    "ancf-fp": "ancf-fp (paper: ANCFfp)",
    "dkt-batoz": "dkt-batoz (improved DKT, Batoz-Bathe-Ho)",
    "ancf-fp-nl": "ancf-fp-nl (ANCFfp without Poisson locking)",
    "ancf-tp48": "ancf-tp48 (conforming ANCF thin plate, fourth order)",
}


def convergence_data(elements=("dkt-spacar",), meshes=(2, 4, 8, 16), bcs=("FFFF", "SSSS", "CCCC"),
                     progress=None) -> dict:
    """Omega of the transverse modes 1..10 per boundary condition, element and mesh.

    Returns ``results[bc][element] = [(dofs, [Omega_1..Omega_10]), ...]`` (dofs
    as the paper's tables count them, ``Model.n_subproblem_dofs``) and
    ``results[bc]["reference"] = [Omega_1..Omega_10]`` (Rayleigh-Ritz, degree
    17). Elements that are not available are left out. ``progress``, if given,
    is called with a short text after each (boundary condition, element).
    """
    from ..elements.base import element_class
    from ..errors import InputError
    from ..paper.reproduce import modal_column

    usable = []
    for el in elements:
        try:
            element_class(el)
        except InputError:
            continue
        usable.append(el)
    out: dict = {}
    for bc in bcs:
        out[bc] = {"reference": _reference_transverse(bc)}
        for el in usable:
            rows = []
            for n in meshes:
                vals, model = modal_column(el, n, bc, "transverse")
                rows.append((int(model.n_subproblem_dofs), vals))
            out[bc][el] = rows
            if progress is not None:
                progress(f"convergence {bc} {el}")
    return out


def relative_errors(rows, reference) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dofs, mean over modes of |Omega - ref| / ref, mode-1 error); None entries ignored."""
    ref = np.asarray(reference, float)
    dofs, mean, first = [], [], []
    for d, vals in rows:
        v = np.array([np.nan if x is None else x for x in vals], float)[: len(ref)]
        e = np.abs(v - ref[: len(v)]) / ref[: len(v)]
        dofs.append(d)
        mean.append(np.nanmean(e) if np.any(np.isfinite(e)) else np.nan)
        first.append(e[0] if len(e) else np.nan)
    return np.asarray(dofs, float), np.asarray(mean), np.asarray(first)


def convergence_figure(path, results: dict, *, dpi: int = 150, per_mode: bool = False) -> None:
    """Log-log relative error against coordinates, one panel per boundary condition.

    ``results`` as returned by :func:`convergence_data`. Solid: mean over the
    modes of ``|Omega - Omega_ref| / Omega_ref``; dashed: mode 1. Points with
    zero error (exact) are not drawn on the log axis.

    ``per_mode=True`` draws instead one panel per boundary condition (rows)
    and mode (columns), one line per element (:data:`ELEMENT_LABELS`; the
    paper's elements solid, the improved variants dashed), with one legend.
    """
    if per_mode:
        return _convergence_per_mode(path, results, dpi)
    bcs = [bc for bc in ("FFFF", "SSSS", "CCCC") if bc in results] + [
        bc for bc in results if bc not in ("FFFF", "SSSS", "CCCC")]
    fig = _figure(4.0 * max(len(bcs), 1), 3.6)
    colors = ["C0", "C1", "C2", "C3", "C4", "C5"]
    axes = [fig.add_subplot(1, max(len(bcs), 1), i + 1) for i in range(len(bcs))]
    for ax, bc in zip(axes, bcs):
        data = results[bc]
        ref = data["reference"]
        els = [e for e in data if e != "reference"]
        for i, el in enumerate(els):
            d, mean, first = relative_errors(data[el], ref)
            c = colors[i % len(colors)]
            mean = np.where(mean > 0, mean, np.nan)
            first = np.where(first > 0, first, np.nan)
            ax.plot(d, mean, "-o", color=c, ms=3, lw=1.2, label=f"{el}: mean, modes 1–{len(ref)}")
            ax.plot(d, first, "--s", color=c, ms=3, lw=1.0, label=f"{el}: mode 1")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{bc}, transverse", fontsize=10)
        ax.set_xlabel("degrees of freedom")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.tick_params(labelsize=8)
        if els:
            ax.legend(fontsize=7, loc="lower left")
    if axes:
        axes[0].set_ylabel("relative error of Ω")
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.15, top=0.9, wspace=0.28)
    _save_png(fig, path, dpi)


def _convergence_per_mode(path, results: dict, dpi: int) -> None:
    from matplotlib.ticker import LogLocator, NullLocator

    bcs = [bc for bc in ("FFFF", "SSSS", "CCCC") if bc in results] + [
        bc for bc in results if bc not in ("FFFF", "SSSS", "CCCC")]
    n_modes = max((len(results[bc]["reference"]) for bc in bcs), default=1)
    els = []
    for bc in bcs:
        els += [e for e in results[bc] if e != "reference" and e not in els]
    # one boundary condition: its modes in two rows, readable at page width; several: a row each
    single = len(bcs) == 1
    nrow, ncol = (2, (n_modes + 1) // 2) if single else (max(len(bcs), 1), n_modes)
    scale = 1.35 if single else 1.0
    fig = _figure(0.4 + 1.75 * scale * ncol, 0.9 + 1.6 * scale * nrow)
    colors = {el: f"C{i % 10}" for i, el in enumerate(els)}
    marks = "osD^vP*X"
    handles: dict[str, Any] = {}
    for r, bc in enumerate(bcs):
        ref = np.asarray(results[bc]["reference"], float)
        for m in range(n_modes):
            ax = fig.add_subplot(nrow, ncol, m + 1 if single else r * ncol + m + 1)
            for i, el in enumerate(e for e in els if e in results[bc]):
                rows = results[bc][el]
                d = np.array([dd for dd, _ in rows], float)
                v = np.array([np.nan if (m >= len(vals) or vals[m] is None) else vals[m] for _, vals in rows], float)
                e = np.abs(v - ref[m]) / ref[m] if m < len(ref) else np.full_like(v, np.nan)
                e = np.where(e > 0, e, np.nan)
                ls = "-" if el in ("dkt-spacar", "ancf-tp", "ancf-fp") else "--"
                (h,) = ax.plot(d, e, ls, marker=marks[i % len(marks)], color=colors[el], ms=2.5, lw=1.0)
                handles.setdefault(el, h)
            ax.set_xscale("log")
            ax.set_yscale("log")
            # few ticks: tick creation dominates the drawing time of 30 log panels
            ax.xaxis.set_major_locator(LogLocator(numticks=4))
            ax.yaxis.set_major_locator(LogLocator(numticks=5))
            ax.xaxis.set_minor_locator(NullLocator())
            ax.yaxis.set_minor_locator(NullLocator())
            ax.grid(True, which="major", lw=0.3, alpha=0.5)
            ax.tick_params(labelsize=8 if single else 6, pad=1)
            Om = f", Ω = {ref[m]:.4f}" if m < len(ref) else ""
            ax.set_title(f"{bc} mode {m + 1}{Om}", fontsize=9 if single else 7, pad=2)
            if m % ncol == 0 if single else m == 0:
                ax.set_ylabel("relative error of Ω", fontsize=9 if single else 7)
            if (m >= ncol) if single else r == nrow - 1:
                ax.set_xlabel("degrees of freedom", fontsize=9 if single else 7)
    fig.legend([handles[e] for e in els if e in handles], [ELEMENT_LABELS.get(e, e) for e in els if e in handles],
               loc="upper center", ncol=min(len(els), 5), fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.05 if single else 0.035, right=0.995, bottom=0.1 if single else 0.09,
                        top=1 - 0.55 / (0.9 + 1.6 * scale * nrow), wspace=0.35, hspace=0.45)
    _save_png(fig, path, dpi)


