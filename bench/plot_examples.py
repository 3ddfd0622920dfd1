"""Run every example (``flexplate example NAME``) and draw its plot: docs/img/dyn_<name>.png.

    python bench/plot_examples.py                     # every example, its default element
    python bench/plot_examples.py rollup pendulum     # some of them
    python bench/plot_examples.py --from DIR          # reuse DIR/<name>-<element>.json
                                                      # (written by flexplate example --json)
    python bench/plot_examples.py --table [--from DIR] [--json bench/examples.json]
        # every example with every element it supports: a markdown table of
        # measured vs reference and pass/fail (docs/dynamics.md), no plots;
        # --json keeps the checks (tests/test_docs_figures.py compares both)

The buckling plot runs every element (the locking of ancf-fp is the point).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from flexplate.examples import registry  # noqa: E402

IMG = ROOT / "docs" / "img"


def result(name: str, element: str, src: Path | None, mesh: int | None = None) -> dict:
    """The example's result dict: from ``src/<name>-<element>.json`` when there, else run it."""
    if src is not None:
        f = src / f"{name}-{element}{f'-{mesh}' if mesh else ''}.json"
        if f.is_file():
            return json.loads(f.read_text())
    ex = registry()[name]
    t0 = time.perf_counter()
    r = ex.run(element=element, mesh=mesh or ex.default_mesh)
    r["seconds"] = time.perf_counter() - t0
    if src is not None:
        src.mkdir(parents=True, exist_ok=True)
        (src / f"{name}-{element}{f'-{mesh}' if mesh else ''}.json").write_text(json.dumps(r, default=float))
    return r


def _title(ax, r, extra=""):
    m = r["mesh"]
    ax.set_title(f"{r['name']}: {r['element']}, {m['nx']} x {m['ny']} cells{extra}", fontsize=10)


def plot_rollup(r, ax):
    s = r["series"]
    lam = np.array(s["load_factor"])
    tip, ex = np.array(s["tip"]), np.array(s["exact_tip"])
    ll = np.linspace(1e-6, 1, 400)
    k = 2 * np.pi * ll
    ax[0].plot(np.sin(k) / k, (1 - np.cos(k)) / k, "k-", lw=1, label="exact: tip on the arc of curvature 2 pi lam / L")
    ax[0].plot(tip[:, 0], tip[:, 2], "o", ms=4, label="computed, one per load increment")
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("tip x / L")
    ax[0].set_ylabel("tip z / L")
    ax[0].legend(fontsize=8, loc="center")
    _title(ax[0], r)
    err = np.linalg.norm(tip - ex, axis=1)
    ax[1].semilogy(lam[1:], err[1:], "o-", ms=4)
    ax[1].set_xlabel("load factor lam (M = lam 2 pi EI / L)")
    ax[1].set_ylabel("|tip - exact| / L")
    ax[1].grid(True, which="both", alpha=0.3)
    ax[1].set_title("tip error along the path", fontsize=10)


def plot_elastica(r, ax):
    from flexplate.reference.closed_form import elastica_tip

    s = r["series"]
    kk = np.linspace(0.01, 10, 200)
    xz = np.array([elastica_tip(k)[:2] for k in kk])
    ax[0].plot(kk, xz[:, 1], "k-", lw=1, label="elastica z/L")
    ax[0].plot(kk, xz[:, 0], "k--", lw=1, label="elastica x/L")
    tip = np.array(s["tip"])
    ax[0].plot(s["k"], tip[:, 2], "o", label="computed z/L")
    ax[0].plot(s["k"], tip[:, 0], "s", label="computed x/L")
    ax[0].set_xlabel("k = P L^2 / EI")
    ax[0].set_ylabel("tip position / L")
    ax[0].legend(fontsize=8)
    _title(ax[0], r)
    ex = np.array(s["exact"])
    ax[1].semilogy(s["k"], np.abs(tip[:, 2] / ex[:, 1] - 1), "o-", label="z")
    ax[1].semilogy(s["k"], np.abs(tip[:, 0] / ex[:, 0] - 1), "s-", label="x")
    ax[1].axhline(1e-2, color="r", lw=0.8, ls=":", label="tolerance 1 %")
    ax[1].set_xlabel("k")
    ax[1].set_ylabel("relative tip error")
    ax[1].legend(fontsize=8)
    ax[1].grid(True, which="both", alpha=0.3)
    ax[1].set_title("against the elastica", fontsize=10)


def plot_buckling(results, ax):
    names = [r["element"] for r in results]
    ratio = [r["series"]["lambda"][0] / r["series"]["exact"] for r in results]
    colors = ["tab:green" if abs(x - 1) <= 1e-2 else "tab:red" for x in ratio]
    ax[0].bar(names, ratio, color=colors)
    ax[0].axhline(1.0, color="k", lw=0.8)
    for i, x in enumerate(ratio):
        ax[0].text(i, x + 0.01, f"{x:.4f}", ha="center", fontsize=8)
    ax[0].set_ylabel("N_cr / (4 pi^2 D / b^2)")
    ax[0].set_ylim(0, max(ratio) * 1.15)
    ax[0].set_title(f"buckling of the SSSS square, {results[0]['mesh']['nx']} x {results[0]['mesh']['ny']} "
                    "cells (red: fails 1 %)", fontsize=10)
    ax[0].tick_params(axis="x", labelsize=8)
    lam = [np.array(r["series"]["lambda"]) / r["series"]["exact"] for r in results]
    for n, v in zip(names, lam):
        ax[1].plot(range(1, len(v) + 1), v, "o-", label=n)
    ax[1].set_xlabel("mode")
    ax[1].set_ylabel("load factor / exact N_cr")
    ax[1].set_xticks(range(1, len(lam[0]) + 1))
    ax[1].legend(fontsize=8)
    ax[1].set_title("first two critical loads (2nd: m = 2, 6.25/4 of the 1st)", fontsize=10)


def plot_spinning(r, ax):
    s = r["series"]
    t = np.array(s["t"])
    E, P, L = np.array(s["energy"]), np.array(s["momentum"]), np.array(s["angular_momentum"])
    ax[0].plot(t, (E - E[0]) / E[0], label="energy (E - E0) / E0")
    ax[0].plot(t, np.linalg.norm(L - L[0], axis=1) / np.linalg.norm(L[0]), label="angular momentum |L - L0| / |L0|")
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("relative drift")
    ax[0].legend(fontsize=8)
    _title(ax[0], r, ", dt = 0.01 s")
    dP = np.linalg.norm(P - P[0], axis=1) / np.linalg.norm(P[0])
    ax[1].semilogy(t[1:], np.maximum(dP[1:], 1e-18), "o-", ms=3, label="linear momentum |P - P0| / |P0|")
    ax[1].axhline(1e-8, color="r", lw=0.8, ls=":", label="tolerance 1e-8")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    ax[1].grid(True, which="both", alpha=0.3)
    ax[1].set_title("linear momentum: solver tolerance", fontsize=10)


def plot_pendulum(r, ax):
    s = r["series"]
    t = np.array(s["t"])
    zc = np.array(s["centre_z"])
    ax[0].plot(t[: len(zc)], zc, "-")
    ax[0].axhline(-1 / np.sqrt(2), color="k", lw=0.8, ls="--", label="-a / sqrt 2 (centre below the pin)")
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("centre z [m]")
    ax[0].legend(fontsize=8)
    _title(ax[0], r, ", dt = 0.01 s")
    E1, E8 = np.array(s["energy"]), np.array(s["energy_rho0.8"])
    drop = -zc.min() * 1.0 * 9.81 * 0.01  # rho h a^2 g * drop of the centre: the potential released
    ax[1].plot(t, (E1 - E1[0]) / drop, label="rho_inf = 1 (trapezoidal)")
    ax[1].plot(t, (E8 - E8[0]) / drop, label="rho_inf = 0.8")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("(E - E0) / potential released")
    ax[1].legend(fontsize=8)
    ax[1].set_title("energy balance and numerical dissipation", fontsize=10)


def plot_hub(r, ax):
    s = r["series"]
    t, z = np.array(s["t"]), np.array(s["tip_z"])
    ax[0].plot(t, z, lw=0.8)
    ax[0].axvspan(0, 3.0, color="0.9", label="spin-up to Omega = 3 rad/s")
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("tip z [m]")
    ax[0].legend(fontsize=8)
    _title(ax[0], r)
    names = ["at rest", "simulation", "modal, rotating", "Southwell"]
    vals = [s["omega_rest"], s["omega_simulated"], s["omega_rotating"], s["southwell"]]
    ax[1].bar(names, vals, color=["0.6", "tab:blue", "tab:orange", "tab:green"])
    for i, v in enumerate(vals):
        ax[1].text(i, v + 0.05, f"{v:.4f}", ha="center", fontsize=8)
    ax[1].set_ylabel("first flapwise frequency [rad/s]")
    ax[1].set_title("centrifugal stiffening", fontsize=10)


PLOTS = {"rollup": plot_rollup, "elastica": plot_elastica, "buckling": plot_buckling, "spinning": plot_spinning,
         "pendulum": plot_pendulum, "hub": plot_hub}


def draw(name: str, src: Path | None) -> Path:
    ex = registry()[name]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    if name == "buckling":
        plot_buckling([result(name, e, src) for e in ex.elements], ax)
    else:
        PLOTS[name](result(name, ex.elements[0], src), ax)
    fig.tight_layout()
    IMG.mkdir(parents=True, exist_ok=True)
    out = IMG / f"dyn_{name}.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def checks(src: Path | None, names=None) -> dict:
    """Every example (or those named) with every element it supports: ``{name: {element: [check, ...]}}``
    (or, when the run fails, ``{"error": "..."}`` in place of the list)."""
    out: dict = {}
    for name, ex in registry().items():
        if names and name not in names:
            continue
        out[name] = {}
        for el in ex.elements:
            try:
                out[name][el] = result(name, el, src)["checks"]
            except Exception as exc:  # noqa: BLE001  (report, do not stop the table)
                out[name][el] = {"error": f"{type(exc).__name__}: {exc}"}
    return out


def table(data: dict) -> str:
    """The markdown table of :func:`checks` (docs/dynamics.md, between its ``checks`` markers)."""
    rows = ["| example | element | check | measured | reference | tolerance | pass |", "|---|---|---|---|---|---|---|"]
    for name, per_element in data.items():
        for el, cs in per_element.items():
            if isinstance(cs, dict):
                rows.append(f"| {name} | {el} | {cs['error']} | | | | error |")
                continue
            for c in cs:
                tol = f"{c['tolerance']:.2g}{' rel.' if c['relative'] else ''}"
                rows.append(f"| {name} | {el} | {c['what']} | {c['measured']:.6g} | {c['reference']:.6g} | {tol} | "
                            f"{'yes' if c['passed'] else '**no**'} |")
    return "\n".join(rows)


def example_table(data: dict, name: str) -> str:
    """One example's checks, a row per element (docs/dynamics.md, its ``checks:NAME`` block)."""
    per_element = {el: cs for el, cs in data[name].items() if not isinstance(cs, dict)}
    first = next(iter(per_element.values()))
    head = [f"{c['what']} (ref. {c['reference']:.6g}, tol. {c['tolerance']:.2g}{' rel.' if c['relative'] else ''})"
            for c in first]
    rows = ["| element | " + " | ".join(head) + " | pass |", "|---|" + "---|" * (len(head) + 1)]
    for el, cs in data[name].items():
        if isinstance(cs, dict):
            rows.append(f"| {el} | {cs['error']} |" + " |" * len(head))
            continue
        vals = " | ".join(f"{c['measured']:.6g}" for c in cs)
        rows.append(f"| {el} | {vals} | {'yes' if all(c['passed'] for c in cs) else '**no**'} |")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="examples (default all; with --table --json: re-run these, keep the others)")
    ap.add_argument("--from", dest="src", default=None, help="folder of <name>-<element>.json results to reuse")
    ap.add_argument("--table", action="store_true", help="print the markdown table of every example and element")
    ap.add_argument("--docs", action="store_true", help="render docs/dynamics.md's checks blocks from --json and stop")
    ap.add_argument("--json", default=None, help="with --table: also write the checks to this file "
                    "(bench/examples.json, which docs/dynamics.md's table is made from)")
    args = ap.parse_args(argv)
    src = Path(args.src) if args.src else None
    if args.docs:
        import _common

        data = json.loads(Path(args.json or ROOT / "bench" / "examples.json").read_text())
        doc = ROOT / "docs" / "dynamics.md"
        _common.render_block(doc, "checks:all", table(data))
        for name in data:
            _common.render_block(doc, f"checks:{name}", example_table(data, name))
        return 0
    if args.table:
        data = checks(src, args.names)
        if args.names and args.json and Path(args.json).exists():
            # the named examples re-run, the others kept, in the registry's order
            old = json.loads(Path(args.json).read_text())
            data = {n: data.get(n, old.get(n)) for n in registry() if n in data or n in old}
        if args.json:
            Path(args.json).write_text(json.dumps(data, indent=1, default=float) + "\n")
        print(table(data))
        return 0
    for name in args.names or list(PLOTS):
        t0 = time.perf_counter()
        print(f"{draw(name, src)} ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
