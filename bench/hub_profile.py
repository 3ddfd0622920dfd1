"""Issue 17, target 4a: where a time step of the plate on a spinning hub goes (bench/hub_step.py's case).

    python bench/hub_profile.py [--element dkt-batoz] [--newton full modified] [--steps 20] [--docs]

bench/hub_step.py's run (the steps from t = 0, one BLAS and one Numba thread), once timed, with
the CPU seconds of each phase of the generalized-alpha steps (``alpha_step._step``, timed by
wrappers while a step runs, without the profiler) as a share of the steps' total: the terms of
the equations of motion (the residual, with the mass and the tangent where the matrix is
refreshed), the iteration matrix and its factorization, the solves, the constraint rows left, the prescribed coordinates and the eliminated rows' multipliers;
then once more under cProfile, for the functions' own times.
docs/performance.md (the hub-profile block) renders bench/hub_profile.json;
tests/test_hub_step_docs.py checks the rendering.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import hub_step  # noqa: E402

#: phase -> (module, class or None, function) timed while a generalized-alpha step runs
PHASES = {
    "the equations of motion: residual, forces, and mass and tangent where refreshed (Multibody.motion_terms)":
        ("flexplate.multibody.system", "Multibody", "motion_terms"),
    "the iteration matrix and its factorization (alpha_step._factorize_step)": ("flexplate.analysis.alpha_step",
                                                                               None, "_factorize_step"),
    "the solves with the factorized matrix": (None, None, "solve"),
    "the constraint rows left (WeldElimination.constraints)": ("flexplate.multibody.elimination", "WeldElimination",
                                                              "constraints"),
    "the prescribed coordinates (WeldElimination.prescribed)": ("flexplate.multibody.elimination", "WeldElimination",
                                                               "prescribed"),
    "the eliminated rows' multipliers (WeldElimination.multipliers)": ("flexplate.multibody.elimination",
                                                                      "WeldElimination", "multipliers"),
}


class _Timer:
    """CPU seconds per phase while ``alpha_step._step`` runs (a phase called outside a step, e.g. by
    the recorder or the reactions, is not counted)."""

    def __init__(self):
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.step, self.attempts, self.inside = 0.0, 0, False

    def wrap(self, name, fn):
        def timed(*args, **kw):
            if not self.inside:
                return fn(*args, **kw)
            c = time.process_time()
            try:
                return fn(*args, **kw)
            finally:
                self.seconds[name] += time.process_time() - c
        return timed


def profile(element: str, newton: str, steps: int) -> dict:
    import importlib

    import flexplate.analysis.alpha_step as A

    hub_step.run(element, newton, 2)  # the compiled kernels loaded
    T = _Timer()
    saved = []
    for name, (mod, cls, fn) in PHASES.items():
        if mod is None:
            continue
        owner = importlib.import_module(mod) if cls is None else getattr(importlib.import_module(mod), cls)
        saved.append((owner, fn, getattr(owner, fn)))
        setattr(owner, fn, T.wrap(name, getattr(owner, fn)))
    factorize_step, step = A._factorize_step, A._step
    solve_name = next(k for k, v in PHASES.items() if v[0] is None)

    def factorized(*args, **kw):
        return T.wrap(solve_name, factorize_step(*args, **kw))

    def timed_step(*args, **kw):
        T.inside, c = True, time.process_time()
        try:
            return step(*args, **kw)
        finally:
            T.inside = False
            T.step += time.process_time() - c
            T.attempts += 1

    A._factorize_step, A._step = factorized, timed_step
    dyn_step = hub_step.dyn._step
    hub_step.dyn._step = timed_step
    try:
        r = hub_step.run(element, newton, steps)
    finally:
        A._factorize_step, A._step, hub_step.dyn._step = factorize_step, step, dyn_step
        for owner, fn, orig in saved:
            setattr(owner, fn, orig)
    prof = cProfile.Profile()  # a second run, unwrapped, for the functions' own times
    prof.enable()
    hub_step.run(element, newton, steps)
    prof.disable()
    st = pstats.Stats(prof)
    top = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:6]  # type: ignore[attr-defined]
    return {"element": element, "newton": newton, "steps": steps, "grid_steps": round(1.0 / 0.02) + steps,
            "step_attempts": T.attempts, "step_seconds": T.step, "phases": T.seconds, "iterations": r["iterations"],
            "top": [[f"{Path(f).name}:{name}" if f != "~" else name, v[1], v[2]] for (f, _, name), v in top]}


def table(data: dict) -> str:
    total = data["step_seconds"]
    out = [f"| phase ({data['element']}, {data['newton']} Newton, {data['grid_steps']} grid steps, "
           f"{data['step_attempts']} step attempts) | CPU s | share of the steps |", "|---|---:|---:|"]
    rest = total - sum(data["phases"].values())
    for k, v in list(data["phases"].items()) + [("the rest (vectors, residual, convergence tests)", rest)]:
        out.append(f"| {k} | {v:.2f} | {100 * v / total:.0f} % |")
    out.append(f"| the steps (alpha_step._step) | {total:.2f} | 100 % |")
    top = ", ".join(f"`{name}` {t:.2f} s ({n} calls)" for name, n, t in data["top"])
    return "\n".join(out) + f"\n\nThe largest own times of the whole run (a second run under cProfile): {top}."


def block(data: dict) -> str:
    return data["machine"] + f"\n- command: `{data['command']}` (cProfile)\n\n" + \
        "\n\n".join(table(r) for r in data["runs"])


def main(argv=None) -> int:
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--element", default="dkt-batoz")
    ap.add_argument("--newton", nargs="+", default=["full", "modified"])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--json", default=str(ROOT / "bench" / "hub_profile.json"))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs:
        data = {"runs": [profile(args.element, nw, args.steps) for nw in args.newton], "machine": _common.machine(),
                "command": f"python bench/hub_profile.py --element {args.element} --newton {' '.join(args.newton)} "
                           f"--steps {args.steps}"}
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n")
    data = json.loads(Path(args.json).read_text())
    _common.render_block(ROOT / "docs" / "performance.md", "hub-profile", block(data))
    print("\n\n".join(table(r) for r in data["runs"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
