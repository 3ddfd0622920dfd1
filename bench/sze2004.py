"""The flat benchmarks of Sze, Liu & Lo (2004): accuracy against CPU time per element, their
load-deflection plots beside the paper's tables (docs/benchmarks.md, docs/img/sze_*.png).

    python bench/sze2004.py            # run every case, write bench/sze2004.json, the plots, the table
    python bench/sze2004.py --table    # only the table from bench/sze2004.json (docs/benchmarks.md's block)
    python bench/sze2004.py --add      # run only the cases the JSON does not have, keep the others
    python bench/sze2004.py --add --rerun sze-rollup/dkt-batoz   # and those of a changed element

Each case is ``flexplate example NAME --element EL --mesh N``; CPU seconds are process time of
the example's run, after the first case of the run has loaded the compiled kernels (one thread
when run as ``OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python bench/sze2004.py``, as the
command recorded in the JSON says; the machine was shared, see docs/performance.md).
"""

from __future__ import annotations

import argparse
import json
import time

from _common import IMG, ROOT, machine

FULL = {"levels": False, "n_steps": 10}
CASES = [("slit-plate", "dkt-batoz", 10, {}), ("slit-plate", "dkt-spacar", 10, {}), ("slit-plate", "dkt-batoz", 5, {}),
         ("slit-plate", "dkt-batoz", 10, FULL), ("slit-plate", "dkt-batoz", 10, {**FULL, "line_search": False}),
         ("slit-plate", "dkt-batoz", 10, {**FULL, "n_steps": 5, "line_search": False}),
         ("sze-shear", "dkt-batoz", 16, {}), ("sze-shear", "dkt-spacar", 16, {}), ("sze-shear", "ancf-tp", 16, {}),
         ("sze-shear", "ancf-fp", 16, {}), ("sze-rollup", "dkt-batoz", 64, {}), ("sze-rollup", "dkt-batoz", 128, {}),
         ("sze-rollup", "dkt-spacar", 128, {}), ("sze-rollup", "ancf-tp", 64, {}),
         # the elements added later (--add): the 48-coordinate thin plate and the nonlinear full plate
         ("sze-shear", "ancf-tp48", 8, {}), ("sze-shear", "ancf-fp-nl", 16, {}), ("sze-rollup", "ancf-tp48", 16, {}),
         ("sze-rollup", "ancf-tp48", 32, {}), ("sze-rollup", "ancf-fp-nl", 64, {}), ("sze-rollup", "ancf-fp-nl", 128, {}),
         # the DKTs' unit-edge bending strain (the example's default for them)
         ("sze-rollup", "dkt-batoz", 128, {"bending_strain": "unit-edge"}),
         ("sze-rollup", "dkt-batoz", 256, {"bending_strain": "unit-edge"}),
         ("sze-rollup", "dkt-spacar", 256, {"bending_strain": "unit-edge"}),
         # the OPT membrane (the example's default for the slit plate)
         ("slit-plate", "dkt-batoz", 12, {"membrane": "andes"}),
         ("slit-plate", "dkt-batoz", 10, {**FULL, "line_search": False, "membrane": "andes"}),
         ("slit-plate", "dkt-batoz", 12, {**FULL, "line_search": False, "membrane": "andes"}),
         ("slit-plate", "dkt-batoz", 12, {**FULL, "n_steps": 5, "line_search": False, "membrane": "andes"}),
         ("slit-plate", "dkt-batoz", 5, {**FULL, "line_search": False, "membrane": "andes"}),
         ("slit-plate", "dkt-batoz", 16, {**FULL, "line_search": False, "membrane": "andes"})]
JSON = ROOT / "bench" / "sze2004.json"


def run_all(kept=()) -> tuple[list, list]:
    """Every case of ``CASES`` in order: a record of ``kept`` (the stored runs) where it has the
    case, else a fresh run; and the fresh runs' cases."""
    from flexplate.examples import registry

    reg, out, fresh = registry(), [], []
    for el in sorted({e for n, e, _, _ in CASES if n == "sze-shear"}):  # load the compiled kernels once
        reg["sze-shear"].run(element=el, mesh=2)
    reg["slit-plate"].run(element="dkt-batoz", mesh=2, levels=False, n_steps=2, membrane="andes")
    old = {(r["name"], r["element"], r["mesh"], json.dumps(r["options"], sort_keys=True)): r for r in kept}
    for name, el, mesh, opts in CASES:
        if (rec := old.get((name, el, mesh, json.dumps(opts, sort_keys=True)))) is not None:
            out.append(rec)
            continue
        t = time.process_time()
        res = reg[name].run(element=el, mesh=mesh, **opts)
        cpu = time.process_time() - t
        out.append({"name": name, "element": el, "mesh": mesh, "options": opts, "cpu_s": round(cpu, 2),
                    "checks": res["checks"], "series": res["series"]})
        fresh.append(f"{name} {el} {mesh}" + "".join(f" {k}={v}" for k, v in opts.items()))
        print(name, el, mesh, f"{cpu:.1f} s", [f"{c['measured']:.4g}" for c in res["checks"]], flush=True)
    return out, fresh


def _fmt(c) -> str:
    return f"{c['measured']:.3g}" + ("" if c["passed"] else " (fails)")


def table(runs: list) -> str:
    """The markdown table of docs/benchmarks.md: accuracy against CPU seconds per case."""
    rows = ["| benchmark | element | mesh | options | increments | CPU s | accuracy (each check: measured) |",
            "|---|---|---|---|---|---|---|"]
    for r in runs:
        acc = "; ".join(f"{c['what']}: {_fmt(c)}" for c in r["checks"])
        opts = ", ".join(f"{k} = {v}" for k, v in r["options"].items()) or "default"
        n = len(r["series"]["load_factor"]) - 1 if r["name"] != "sze-shear" else len(r["series"]["load_factor"])
        rows.append(f"| {r['name']} | {r['element']} | {r['mesh']} | {opts} | {n} | {r['cpu_s']:.1f} | {acc} |")
    return "\n".join(rows)


def plots(runs: list) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from flexplate.reference import sze2004 as ref

    fig, ax = plt.subplots(figsize=(6, 4))
    T = ref.TABLE_4A
    ax.plot(T[:, 1], T[:, 0], "ko", mfc="none", label="Sze Table 4a, $W_A$")
    ax.plot(T[:, 2], T[:, 0], "ks", mfc="none", label="Sze Table 4a, $W_B$")
    for r in runs:
        if r["name"] == "slit-plate" and r["options"] in ({}, {"membrane": "andes"}) and r["mesh"] in (10, 12):
            s, grid = r["series"], f"{r['mesh']}x{8 * r['mesh']}" + "".join(f", {v}" for v in r["options"].values())
            ax.plot(s["W_A"], s["load_factor"], "-", label=f"{r['element']} {grid}, $W_A$")
            ax.plot(s["W_B"], s["load_factor"], "--", label=f"{r['element']} {grid}, $W_B$")
    ax.set(xlabel="deflection", ylabel="$P/P_{max}$", title="slit annular plate")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "sze_slit_plate.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    T = ref.TABLE_2A
    ax.plot(T[:, 1], T[:, 0], "ko", mfc="none", label="Sze Table 2a, $-U$")
    ax.plot(T[:, 2], T[:, 0], "ks", mfc="none", label="Sze Table 2a, $W$")
    for r in runs:
        if r["name"] == "sze-shear":
            s = r["series"]
            ax.plot(s["U"], s["load_factor"], "-", label=f"{r['element']} $-U$")
            ax.plot(s["W"], s["load_factor"], "--", label=f"{r['element']} $W$")
    ax.set(xlabel="tip deflection", ylabel="$P/P_{max}$", title="cantilever under end shear")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "sze_shear.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    m = np.linspace(0, 1, 401)
    U, W = ref.rollup_tip(m, 12.0, 2.0)
    ax.plot(U, 2 * m, "k-", lw=0.8, label="circle of radius EI/M")
    for r in runs:
        if r["name"] == "sze-rollup" and (r["mesh"], bool(r["options"])) in ((128, False), (256, True)):
            s = r["series"]
            extra = "".join(f", {v}" for v in r["options"].values())
            ax.plot(s["U"], 2 * np.array(s["load_factor"]), ".", ms=4, label=f"{r['element']} {r['mesh']}{extra}, $-U$")
    ax.set(xlabel="$-U$ of the tip", ylabel="$M/M_{max}$ (turns)", title="strip rolled up two turns")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "sze_rollup.png", dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--add", action="store_true", help="run only the cases bench/sze2004.json does not have")
    ap.add_argument("--rerun", nargs="*", default=[], metavar="NAME/ELEMENT",
                    help="with --add: run these cases again too (after a change of the element)")
    a = ap.parse_args()
    if a.table:
        print(table(json.loads(JSON.read_text())["runs"]))
        return
    stored = json.loads(JSON.read_text()) if a.add else {}
    kept = [r for r in stored.get("runs", ()) if f"{r['name']}/{r['element']}" not in a.rerun]
    runs, fresh = run_all(kept)
    import os

    env = "".join(f"{k}={os.environ[k]} " for k in ("OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS") if k in os.environ)
    meta = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), "command": env + "python bench/sze2004.py"}
    if a.add:  # the first run's machine and date, and those of each later --add
        before = stored.get("added", [])
        meta = {**{k: stored[k] for k in ("machine", "date", "command")},
                "added": [*(before if isinstance(before, list) else [before]),
                          {**meta, "command": env + " ".join(["python bench/sze2004.py --add",
                                                                *(["--rerun", *a.rerun] if a.rerun else [])]),
                           "cases": fresh}]}
    JSON.write_text(json.dumps({**meta, "runs": runs}, indent=1) + "\n")
    plots(runs)
    print(table(runs))


if __name__ == "__main__":
    main()
