"""Run the benchmarks by hand and write docs/performance.md and docs/img/perf_*.png.

    python bench/run_all.py run [modal peers kernel reproduce]   # append to bench/results.json
    python bench/run_all.py render                               # tables, plots, targets

Each case runs in its own process (its own peak RSS). Peers run with the
Python given by ``--peer-python`` (default: this one) where scikit-fem and
exudyn are installed; they are not project dependencies.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _common import IMG, ROOT, machine, run_json, table, write_section

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
SIZES = (16, 32, 64, 128, 256, 512)


def _load():
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {"modal": [], "peers": [], "kernel": [], "reproduce": []}


def _save(res):
    RESULTS.write_text(json.dumps(res, indent=1))


def _add(res, key, row):
    print(key, {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items() if k != "Omega"}, flush=True)
    res[key] = [r for r in res[key] if not (r.get("element") == row.get("element") and r.get("bc") == row.get("bc")
                                            and r.get("n") == row.get("n"))] + [row]
    _save(res)


def run(what, peer_python):
    res = _load()
    if "kernel" in what:
        rows = json.loads(subprocess.run([sys.executable, str(HERE / "kernel_rate.py"), "--whatif"],
                                         capture_output=True, text=True).stdout.strip().splitlines()[-1])
        res["kernel"] = rows
        _save(res)
    if "peers" in what:
        for peer, sizes in (("exudyn-ancf", (16, 32)), ("skfem-morley", SIZES[:-1]), ("skfem-bfs", SIZES[:-1])):
            for bc in ("FFFF", "CCCC"):
                for n in sizes:
                    row = run_json([str(HERE / "peer_case.py"), peer, bc, str(n)], python=peer_python, timeout=1800)
                    row.update({"element": peer, "bc": bc, "n": n})
                    _add(res, "peers", row)
    if "modal" in what:
        cases = [("dkt-spacar", bc, n) for bc in ("FFFF", "CCCC") for n in SIZES + (1024,)]
        cases += [("ancf-tp", bc, n) for bc in ("FFFF", "CCCC") for n in SIZES]
        for el, bc, n in cases:
            if n == 1024 and bc == "CCCC":
                continue  # one 1024 x 1024 run (free plate) is enough on this machine
            row = run_json([str(HERE / "modal_case.py"), el, bc, str(n)], timeout=5400)
            row.update({"element": el, "bc": bc, "n": n})
            _add(res, "modal", row)
    if "reproduce" in what:
        t, c0 = time.perf_counter(), _children_cpu()
        p = subprocess.run([sys.executable, "-m", "flexplate.cli", "reproduce", "--out", "/tmp/flexplate-bench-x",
                            "--quiet"], capture_output=True, text=True, env=_env())
        res["reproduce"] = [{"wall": time.perf_counter() - t, "cpu": _children_cpu() - c0, "rc": p.returncode}]
        _save(res)


def _env():
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _children_cpu():
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _ref():
    from flexplate.reference.ritz import ritz_transverse

    return {bc: np.asarray(ritz_transverse(bc, degree=21).Omega[:10]) for bc in ("FFFF", "CCCC")}


def _err(row, ref):
    om = np.asarray(row.get("Omega", []))
    if len(om) < 10:
        return np.nan, np.nan
    e = np.abs(om / ref[row["bc"]] - 1)
    return float(e[9]), float(e.max())


def render():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, ref = _load(), _ref()
    parts = ["## Machine\n\n" + machine()]
    # (1) modal
    rows = []
    for r in sorted(res["modal"], key=lambda r: (r["element"], r["bc"], r["n"])):
        if "error" in r:
            rows.append([r["element"], r["bc"], r["n"], "failed: " + " ".join(r["error"])] + [""] * 9)
            continue
        e10, emax = _err(r, ref)
        fs = r["factorization"] + r["solve"]
        rows.append([r["element"], r["bc"], f"{r['n']}", r["dofs"], r["backend"], f"{r['assembly']:.2f}",
                     f"{r['factorization']:.2f}", f"{r['eigensolve']:.2f}", f"{r['wall']:.1f}", f"{r['cpu_total']:.1f}",
                     f"{r['rss_mb'] / 1024:.2f}", f"{(r['total'] - r['assembly']) / fs:.2f}" if fs > 0 else "",
                     f"{e10:.1e}"])
    parts.append("## (1) Modal analysis, 10 transverse modes\n\nSeconds (wall) of assembly (kernel + scatter, "
                 "stiffness and mass, on the free coordinates), factorization of K - sigma M, eigensolve (ARPACK "
                 "shift-invert with the factorization reused); total wall and CPU seconds of the whole process; "
                 "peak RSS; ratio = (modal - assembly) / (factorization + solves); error = relative error of "
                 "the 10th mode against Rayleigh-Ritz degree 21. Meshes: DKT on the one-way pattern `/`.\n\n"
                 + table(["element", "bc", "N", "DOFs", "backend", "assembly", "factor", "eigensolve", "wall",
                          "CPU", "peak GB", "ratio", "err 10th"], rows))
    # (2) peers
    prow = []
    ours = {(r["element"], r["bc"], r["n"]): r for r in res["modal"] if "error" not in r}
    for r in sorted(res["peers"], key=lambda r: (r["element"], r["bc"], r["n"])):
        if "error" in r:
            prow.append([r["element"], r["bc"], r["n"], "failed: " + " ".join(r["error"])] + [""] * 6)
            continue
        e10, _ = _err(r, ref)
        mine = ours.get(("ancf-tp" if r["element"] == "exudyn-ancf" else "dkt-spacar", r["bc"], r["n"]))
        ratio = f"{r['wall'] / mine['wall']:.1f}x ({mine['element']})" if mine else ""
        prow.append([r["element"], r["bc"], r["n"], r["dofs"], f"{r['assembly']:.2f}", f"{r['eigensolve']:.2f}",
                     f"{r['wall']:.1f}", f"{r['rss_mb'] / 1024:.2f}", f"{e10:.1e}", ratio])
    parts.append("## (2) Peers in the same run\n\nscikit-fem 12.0.2 (its own pipeline: assemble, condense, "
                 "`solver_eigen_scipy_sym` shift-invert), Exudyn 1.13.6 (ShellMesh + ObjectANCFThinPlate, "
                 "`ComputeODE2Eigenvalues`, sparse). Ratio = peer wall / flexplate wall on the same N "
                 "(flexplate ANCF-TP against Exudyn's ANCF plate; DKT against scikit-fem).\n\n"
                 + table(["peer", "bc", "N", "DOFs", "assembly", "eigensolve", "wall", "peak GB", "err 10th",
                          "peer / flexplate"], prow))
    # equal-DOF comparison against Morley
    eq = []
    for bc in ("FFFF", "CCCC"):
        mor = sorted([r for r in res["peers"] if r["element"] == "skfem-morley" and r["bc"] == bc and "error" not in r],
                     key=lambda r: r["dofs"])
        dkt = sorted([r for r in res["modal"] if r["element"] == "dkt-spacar" and r["bc"] == bc and "error" not in r],
                     key=lambda r: r["dofs"])
        if len(mor) > 1 and len(dkt) > 1:
            for d in dkt:
                if mor[0]["dofs"] <= d["dofs"] <= mor[-1]["dofs"]:
                    tm = np.exp(np.interp(np.log(d["dofs"]), np.log([m["dofs"] for m in mor]),
                                          np.log([m["wall"] for m in mor])))
                    eq.append([bc, d["dofs"], f"{d['wall']:.2f}", f"{tm:.2f}", f"{tm / d['wall']:.1f}x"])
    parts.append("### End to end at equal DOFs: DKT against scikit-fem Morley (Morley's wall interpolated "
                 "log-log in DOFs)\n\n" + table(["bc", "DOFs", "DKT wall", "Morley wall", "Morley / DKT"], eq))
    # time to 1e-5 on the 10th free-plate mode
    t15 = []
    for name, src in (("dkt-spacar", res["modal"]), ("ancf-tp", res["modal"]), ("skfem-morley", res["peers"]),
                      ("skfem-bfs", res["peers"]), ("exudyn-ancf", res["peers"])):
        rr = sorted([r for r in src if r["element"] == name and r["bc"] == "FFFF" and "error" not in r],
                    key=lambda r: r["n"])
        hit = [r for r in rr if _err(r, ref)[0] <= 1e-5]
        best = min((_err(r, ref)[0] for r in rr), default=np.nan)
        t15.append([name, f"{hit[0]['wall']:.1f} s (N = {hit[0]['n']})" if hit else f"not reached (best {best:.1e})"])
    parts.append("### Time to 1e-5 relative error on the 10th free-plate mode\n\n" + table(["element", "time"], t15))
    # (3) kernel
    krow = [[k["element"], k["cells"], k["chunk"], f"{k['cpu_rate']:,.0f}", f"{k['wall_rate']:,.0f}"]
            for k in res["kernel"]]
    parts.append("## (3) Internal force + tangent evaluation rate\n\n`force_and_tangent(q)` at a deformed state, "
                 "chunked as `Model` evaluates it, one process (NumPy single-threaded element kernels).\n\n"
                 + table(["element", "cells", "chunk", "elements/s (CPU)", "elements/s (wall)"], krow))
    if res["reproduce"]:
        r = res["reproduce"][0]
        parts.append(f"## (4) `flexplate reproduce --out /tmp/x` end to end\n\nwall {r['wall']:.0f} s, "
                     f"CPU {r['cpu']:.0f} s, exit code {r['rc']}.")
    write_section("results", "\n\n".join(parts))
    # plots
    IMG.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, src in (("dkt-spacar", res["modal"]), ("ancf-tp", res["modal"]), ("skfem-morley", res["peers"]),
                      ("skfem-bfs", res["peers"]), ("exudyn-ancf", res["peers"])):
        for bc, ls in (("FFFF", "-"), ("CCCC", "--")):
            rr = sorted([r for r in src if r["element"] == name and r["bc"] == bc and "error" not in r],
                        key=lambda r: r["dofs"])
            if not rr:
                continue
            ax[0].loglog([r["dofs"] for r in rr], [r["wall"] for r in rr], ls, marker="o", label=f"{name} {bc}")
            e = [(_err(r, ref)[0], r["wall"]) for r in rr]
            ax[1].loglog([w for _, w in e], [max(x, 1e-16) for x, _ in e], ls, marker="o", label=f"{name} {bc}")
    ax[0].set(xlabel="DOFs", ylabel="wall time [s]", title="modal analysis, 10 modes")
    ax[1].set(xlabel="wall time [s]", ylabel="rel. error, 10th mode", title="error against time")
    ax[0].legend(fontsize=7)
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(IMG / "perf_modal.png", dpi=110)


if __name__ == "__main__":
    args = sys.argv[1:]
    peer_python = sys.executable
    if "--peer-python" in args:
        i = args.index("--peer-python")
        peer_python = args[i + 1]
        del args[i:i + 2]
    if args[0] == "run":
        run(set(args[1:]) or {"modal", "peers", "kernel", "reproduce"}, peer_python)
    render()
