"""Issue 17, nonlinear statics: CPU seconds of full against modified Newton
(``NewtonSettings.newton``) on Sze's slit annular plate and the DKT roll-up.

    python bench/statics_newton.py          # run, write bench/statics_newton.json and the docs block
    python bench/statics_newton.py --docs   # only the docs block from the JSON

Cases: ``flexplate example slit-plate`` (dkt-batoz, mesh 10: 1600 triangles, the path stopped at
Table 4a's levels, the line search as the retry of a failed increment) and the roll-up of
``flexplate example rollup`` (dkt-batoz, mesh 32, 16 increments, by load control and by arc
length). Each run in this process after one small run that loads the compiled kernels; CPU seconds
are process time; factorizations are counted by wrapping ``flexplate.solvers.factorize``. One BLAS
and one Numba thread. docs/benchmarks.md (the statics-newton block) renders the table from the
JSON; tests/test_docs_figures.py checks the rendering.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

#: (label, example, keyword arguments)
CASES = [
    ("slit plate, load control", "slit-plate", {"element": "dkt-batoz", "mesh": 10}),
    ("roll-up, load control", "rollup", {"element": "dkt-batoz", "mesh": 32}),
    ("roll-up, arc length", "rollup", {"element": "dkt-batoz", "mesh": 32, "arc_length": True}),
]


def run(label: str, name: str, kw: dict, newton: str) -> dict:
    from flexplate import solvers
    from flexplate.examples import registry

    seen = {"n": 0}
    orig = solvers.factorize

    def counted(*args, **kwargs):
        seen["n"] += 1
        return orig(*args, **kwargs)

    solvers.factorize = counted
    try:
        c0 = time.process_time()
        res = registry()[name].run(**kw, newton=newton)
        cpu = time.process_time() - c0
    finally:
        solvers.factorize = orig
    lam = res["series"]["load_factor"]
    ser = res["series"]
    iters = sum(ser["iterations"]) if "iterations" in ser else sum(len(h) for h in ser["residual_history"])
    return {"case": label, "newton": newton, "cpu_s": round(cpu, 2), "factorizations": seen["n"],
            "increments": len(lam) - 1, "residuals": iters,
            "checks": [{"what": c["what"], "measured": c["measured"], "passed": c["passed"]} for c in res["checks"]]}


def profile(label: str, name: str, kw: dict, newton: str) -> dict:
    """Calls and CPU seconds of the residual alone, the force and tangent pass, the factorizations
    and the back-solves of one run (wrapping ``_Problem.residual_and_tangent`` and
    ``flexplate.solvers.factorize``)."""
    from flexplate import solvers
    from flexplate.analysis import nonlinear
    from flexplate.examples import registry

    acc = {k: [0, 0.0] for k in ("residual", "tangent", "factorize", "solve")}
    rt, fz = nonlinear._Problem.residual_and_tangent, solvers.factorize

    def timed(key, fn, *args, **kwargs):
        c0 = time.process_time()
        out = fn(*args, **kwargs)
        acc[key][0] += 1
        acc[key][1] += time.process_time() - c0
        return out

    def residual_and_tangent(self, q, lam, tangent=True):
        return timed("tangent" if tangent else "residual", rt, self, q, lam, tangent)

    def factorize(*args, **kwargs):
        solve = timed("factorize", fz, *args, **kwargs)
        return lambda b: timed("solve", solve, b)

    nonlinear._Problem.residual_and_tangent, solvers.factorize = residual_and_tangent, factorize
    try:
        c0 = time.process_time()
        registry()[name].run(**kw, newton=newton)
        cpu = time.process_time() - c0
    finally:
        nonlinear._Problem.residual_and_tangent, solvers.factorize = rt, fz
    return {"case": label, "newton": newton, "cpu_s": round(cpu, 2),
            **{k: {"calls": v[0], "cpu_s": round(v[1], 2)} for k, v in acc.items()}}


def profile_table(data: dict) -> str:
    out = ["| case | Newton | residuals alone | force and tangent | factorizations | back-solves | total CPU s |",
           "|---|---|---|---|---|---|---:|"]
    for r in data.get("profile", []):
        cells = " | ".join(f"{r[k]['calls']} ({r[k]['cpu_s']:.2f} s)" for k in ("residual", "tangent", "factorize", "solve"))
        out.append(f"| {r['case']} | {r['newton']} | {cells} | {r['cpu_s']:.2f} |")
    return "\n".join(out)


def table(data: dict) -> str:
    out = ["| case | Newton | CPU s | modified / full | factorizations | increments | residual evaluations | checks |",
           "|---|---|---:|---:|---:|---:|---:|---|"]
    full = {r["case"]: r["cpu_s"] for r in data["runs"] if r["newton"] == "full"}
    for r in data["runs"]:
        ratio = f"{r['cpu_s'] / full[r['case']]:.2f}" if r["newton"] == "modified" else ""
        ok = "pass" if all(c["passed"] for c in r["checks"]) else "FAIL: " + "; ".join(
            f"{c['what']} {c['measured']:.3g}" for c in r["checks"] if not c["passed"])
        out.append(f"| {r['case']} | {r['newton']} | {r['cpu_s']:.1f} | {ratio} | {r['factorizations']} | "
                   f"{r['increments']} | {r['residuals']} | {ok} |")
    return "\n".join(out)


def block(data: dict) -> str:
    return (data["machine"] + f"\n- command: `{data['command']}`\n\n" + table(data)
            + "\n\nProfile (a second run of each case, timed per call):\n\n" + profile_table(data))


def main(argv=None) -> int:
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / "statics_newton.json"))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs:
        from flexplate.examples import registry

        registry()["rollup"].run(element="dkt-batoz", mesh=8, n_steps=16)  # loads the compiled kernels
        runs = []
        for label, name, kw in CASES:
            for newton in ("full", "modified"):
                runs.append(run(label, name, kw, newton))
                print(runs[-1], flush=True)
        prof = [profile(label, name, kw, newton) for label, name, kw in CASES[:2] for newton in ("full", "modified")]
        data = {"machine": _common.machine(), "command": "python bench/statics_newton.py", "runs": runs,
                "profile": prof}
    return _common.publish(args.json, None if args.docs else data, "benchmarks.md", "statics-newton", block, table)


if __name__ == "__main__":
    sys.exit(main())
