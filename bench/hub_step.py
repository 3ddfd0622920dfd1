"""Issue 17, target 4: CPU seconds per time step of a plate of 2940 coordinates on a spinning hub.

    python bench/hub_step.py [--elements dkt-batoz ...] [--steps 40] [--json bench/hub_step.json] [--docs]
    python bench/hub_step.py --baseline /tmp/hubold [--rounds 2]    # against an earlier version


examples/multibody/hub.toml with a triangle element on a 48 x 9 mesh (490 nodes, 6 coordinates
each: 2940, the audit's case) and a hub spun up to 3 rad/s over 3 s; the steps from t = 1 s
(spinning up, the strip swinging behind the hub), run in one process after one step that loads the
compiled kernels. Generalized-alpha as shipped (rho_inf = 0.9) with full and with modified Newton.
One BLAS thread and one Numba thread. docs/performance.md (the hub-step block) renders the table
from the JSON; tests/test_docs_figures.py checks the rendering.

With ``--baseline DIR`` (a checkout of an earlier version, e.g. ``git worktree add /tmp/hubold
e166959``) every configuration runs alternately with DIR's flexplate and this one, each run in a
fresh process, ``--rounds`` times: the same sitting, the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
#: the flexplate to measure (``HUB_STEP_SRC``: an earlier version's src, for ``--baseline``)
SRC = Path(os.environ.get("HUB_STEP_SRC", ROOT / "src"))
sys.path.insert(0, str(SRC))

import flexplate.analysis.dynamic as dyn  # noqa: E402
from flexplate import modelfile  # noqa: E402


def model_text(element: str, t_end: float, newton: str) -> str:
    text = (ROOT / "examples" / "multibody" / "hub.toml").read_text()
    text = re.sub(r'^element\s*=.*$', f'element = "{element}"', text, count=1, flags=re.M)
    text = re.sub(r"^nx\s*=.*$", "nx = 48", text, count=1, flags=re.M)
    text = re.sub(r"^ny\s*=.*$", "ny = 9", text, count=1, flags=re.M)
    text = re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}\nnewton = \"{newton}\"", text, count=1, flags=re.M)
    return text.replace('record_nodes = [[1.0, 0.0], [1.0, 0.1]]', 'record_nodes = [[1.0, 0.0]]')


def run(element: str, newton: str, steps: int) -> dict:
    """CPU seconds per step of the steps after t = 1 s (the grid steps are timed one by one)."""
    times: list[float] = []
    iters: list[int] = []
    grid = dyn._grid_step

    def timed(*args):
        c0 = time.process_time()
        out = grid(*args)
        times.append(time.process_time() - c0)
        iters.append(out[5])
        return out

    dyn._grid_step = timed
    t_end = 1.0 + steps * 0.02
    try:
        with tempfile.TemporaryDirectory() as tmp:
            model = Path(tmp) / "hub.toml"
            model.write_text(model_text(element, t_end, newton))
            modelfile.run_file(model, Path(tmp) / "out", quiet=True, echo=lambda s: None)
            n = json.loads((Path(tmp) / "out" / "summary.json").read_text())
    finally:
        dyn._grid_step = grid
    last = times[-steps:]
    return {"element": element, "newton": newton, "steps": steps, "ms_per_step": 1e3 * sum(last) / len(last),
            "iterations": sum(iters[-steps:]) / steps, "mesh": n.get("mesh")}


def _ms(values) -> str:
    return ", ".join(f"{x:.1f}" for x in values)


def table(data: dict) -> str:
    if "baseline" not in data:
        out = ["| element | Newton | CPU ms per step | iterations per step |", "|---|---|---:|---:|"]
        for r in data["runs"]:
            out.append(f"| {r['element']} | {r['newton']} | {r['ms_per_step']:.1f} | {r['iterations']:.2f} |")
        return "\n".join(out)
    b = data["baseline"]
    out = [f"| element | Newton | CPU ms per step, {b} | CPU ms per step, this version | ratio | "
           f"iterations per step, {b} / this version |", "|---|---|---:|---:|---:|---:|"]
    for r in data["runs"]:
        ratio = min(r["before_ms"]) / min(r["ms"])
        out.append(f"| {r['element']} | {r['newton']} | {_ms(r['before_ms'])} | {_ms(r['ms'])} | {ratio:.2f} | "
                   f"{r['before_iterations']:.2f} / {r['iterations']:.2f} |")
    return "\n".join(out)


def block(data: dict) -> str:
    return data["machine"] + f"\n- command: `{data['command']}`\n\n" + table(data)


def _one(src: Path, element: str, newton: str, steps: int) -> dict:
    """One run in a fresh process with the flexplate of ``src``."""
    import subprocess

    env = dict(os.environ, HUB_STEP_SRC=str(src), PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, __file__, "--one", element, newton, "--steps", str(steps)], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def compare(baseline: Path, elements, steps: int, rounds: int) -> list[dict]:
    """Every configuration alternately with ``baseline``'s flexplate and this one, ``rounds`` times."""
    runs = []
    for el in elements:
        for nw in ("full", "modified"):
            r: dict = {"element": el, "newton": nw, "steps": steps, "ms": [], "before_ms": []}
            for _ in range(rounds):
                old = _one(baseline / "src", el, nw, steps)
                new = _one(ROOT / "src", el, nw, steps)
                assert old["source"].startswith(str(baseline)) and new["source"].startswith(str(ROOT)), (old, new)
                r["before_ms"].append(old["ms_per_step"])
                r["ms"].append(new["ms_per_step"])
                r["before_iterations"], r["iterations"], r["mesh"] = old["iterations"], new["iterations"], new["mesh"]
            runs.append(r)
    return runs


def main(argv=None) -> int:
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elements", nargs="+", default=["dkt-batoz", "dkt-spacar"])
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--json", default=str(ROOT / "bench" / "hub_step.json"))
    ap.add_argument("--docs", action="store_true")
    ap.add_argument("--baseline", help="a checkout of an earlier version to run alternately with this one")
    ap.add_argument("--label", default=None, help="the baseline's name in the table (default: its commit)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--one", nargs=2, metavar=("ELEMENT", "NEWTON"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(dict(run(args.one[0], args.one[1], args.steps), source=dyn.__file__)))
        return 0
    if not args.docs:
        if args.baseline:
            import subprocess

            base = Path(args.baseline)
            label = args.label or subprocess.run(["git", "-C", str(base), "rev-parse", "--short", "HEAD"],
                                                 capture_output=True, text=True).stdout.strip()
            runs = compare(base, args.elements, args.steps, args.rounds)
            data = {"machine": _common.machine(), "baseline": label, "runs": runs,
                    "command": f"git worktree add /tmp/hubold {label}; python bench/hub_step.py --baseline "
                               f"/tmp/hubold --rounds {args.rounds}"}
        else:
            runs = [run(el, nw, args.steps) for el in args.elements for nw in ("full", "modified")]
            data = {"machine": _common.machine(), "command": "python bench/hub_step.py", "runs": runs}
    return _common.publish(args.json, None if args.docs else data, "performance.md", "hub-step", block, table)


if __name__ == "__main__":
    sys.exit(main())
