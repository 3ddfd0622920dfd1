"""Issue 17, target 4: CPU seconds per time step of a plate of 2940 coordinates on a spinning hub.

    python bench/hub_step.py [--element dkt-batoz] [--steps 40] [--json bench/hub_step.json] [--docs]

examples/multibody/hub.toml with a triangle element on a 48 x 9 mesh (490 nodes, 6 coordinates
each: 2940, the audit's case) and a hub spun up to 3 rad/s over 3 s; the steps from t = 1 s
(spinning up, the strip swinging behind the hub), run in one process after one step that loads the
compiled kernels. Generalized-alpha as shipped (rho_inf = 0.9) with full and with modified Newton.
One BLAS thread and one Numba thread. docs/performance.md (the hub-step block) renders the table
from the JSON; tests/test_docs_figures.py checks the rendering.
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
sys.path.insert(0, str(ROOT / "src"))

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


def table(data: dict) -> str:
    out = ["| element | Newton | CPU ms per step | iterations per step |", "|---|---|---:|---:|"]
    for r in data["runs"]:
        out.append(f"| {r['element']} | {r['newton']} | {r['ms_per_step']:.1f} | {r['iterations']:.2f} |")
    return "\n".join(out)


def block(data: dict) -> str:
    return data["machine"] + f"\n- command: `{data['command']}`\n\n" + table(data)


def main(argv=None) -> int:
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elements", nargs="+", default=["dkt-batoz", "dkt-spacar"])
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--json", default=str(ROOT / "bench" / "hub_step.json"))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs:
        runs = [run(el, nw, args.steps) for el in args.elements for nw in ("full", "modified")]
        data = {"machine": _common.machine(), "command": "python bench/hub_step.py", "runs": runs}
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n")
    data = json.loads(Path(args.json).read_text())
    _common.render_block(ROOT / "docs" / "performance.md", "hub-step", block(data))
    print(table(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())
