"""Issue 17, target 4a: the hub's histories of this version against an earlier one (the same results?).

    git worktree add /tmp/hubold e166959
    python bench/hub_histories.py --baseline /tmp/hubold [--docs]

Runs examples/multibody/hub.toml as shipped (ancf-tp, 400 steps to 8 s) and bench/hub_step.py's
case (dkt-batoz on 48 x 9, 200 steps to 4 s, full and modified Newton) with the baseline's
flexplate and with this one, each in a fresh process, and compares the files: the largest
difference of the tip's and the hub's coordinates, of the energies and of the joints' reactions
(force and moment of every node set and joint) over the whole history, against the largest value.
docs/performance.md (the hub-histories block) renders bench/hub_histories.json;
tests/test_hub_step_docs.py checks the rendering.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (name, element, mesh (nx, ny) or None: the file's, t_end, newton)
CASES = [("examples/multibody/hub.toml", "ancf-tp", None, 8.0, "full"),
         ("bench/hub_step.py's case", "dkt-batoz", (48, 9), 4.0, "full"),
         ("bench/hub_step.py's case", "dkt-batoz", (48, 9), 4.0, "modified")]


def _text(element, mesh, t_end, newton) -> str:
    text = (ROOT / "examples" / "multibody" / "hub.toml").read_text()
    text = re.sub(r'^element\s*=.*$', f'element = "{element}"', text, count=1, flags=re.M)
    if mesh is not None:
        text = re.sub(r"^nx\s*=.*$", f"nx = {mesh[0]}", text, count=1, flags=re.M)
        text = re.sub(r"^ny\s*=.*$", f"ny = {mesh[1]}", text, count=1, flags=re.M)
    return re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}\nnewton = \"{newton}\"", text, count=1, flags=re.M)


def _run(src: Path, model: Path, out: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(src), OPENBLAS_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    code = ("import sys; from pathlib import Path; import flexplate; from flexplate import modelfile; "
            f"assert flexplate.__file__.startswith({str(src)!r}), flexplate.__file__; "
            f"modelfile.run_file(Path({str(model)!r}), Path({str(out)!r}), quiet=True, echo=lambda s: None)")
    subprocess.run([sys.executable, "-c", code], env=env, check=True)


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path) as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    return rows[0], rows[1:]


def _groups(column: str) -> str | None:
    if re.match(r"node\d+_z$", column):
        return "tip deflection (z) [m]"
    if re.match(r"node\d+_[xy]$", column):
        return "tip in-plane positions [m]"
    if column.startswith("hub_"):
        return "hub coordinates"
    if column in ("kinetic", "strain", "energy"):
        return "energies [J]"
    return None


def compare(a: Path, b: Path) -> dict:
    """The largest differences of ``hub.csv`` and ``hub_reactions.csv`` of two runs, per group."""
    out: dict = {}
    (h1, r1), (h2, r2) = _rows(a / "hub.csv"), _rows(b / "hub.csv")
    assert h1 == h2 and len(r1) == len(r2)
    for j, col in enumerate(h1):
        g = _groups(col)
        if g is None:
            continue
        d = max(abs(float(x[j]) - float(y[j])) for x, y in zip(r1, r2))
        v = max(abs(float(x[j])) for x in r1)
        dd, vv = out.get(g, (0.0, 0.0))
        out[g] = (max(dd, d), max(vv, v))
    (h1, r1), (h2, r2) = _rows(a / "hub_reactions.csv"), _rows(b / "hub_reactions.csv")
    assert h1 == h2 and len(r1) == len(r2)
    ns = h1.index("node_set")
    for x, y in zip(r1, r2):
        assert x[ns] == y[ns]
        for j, col in enumerate(h1):
            if col[0] in "FM" and len(col) == 2:
                g = f"reactions, {'force [N]' if col[0] == 'F' else 'moment [N m]'}"
                dd, vv = out.get(g, (0.0, 0.0))
                out[g] = (max(dd, abs(float(x[j]) - float(y[j]))), max(vv, abs(float(x[j]))))
    return {g: {"max_difference": d, "max_value": v} for g, (d, v) in out.items()}


def table(data: dict) -> str:
    out = [f"| case | element | Newton | quantity | largest difference, {data['baseline']} / this version | "
           "largest value |", "|---|---|---|---|---:|---:|"]
    for c in data["cases"]:
        for g, r in c["differences"].items():
            out.append(f"| {c['case']} | {c['element']} | {c['newton']} | {g} | {r['max_difference']:.2g} | "
                       f"{r['max_value']:.2g} |")
    return "\n".join(out)


def block(data: dict) -> str:
    return data["machine"] + f"\n- command: `{data['command']}`\n\n" + table(data)


def main(argv=None) -> int:
    sys.path.insert(0, str(ROOT / "bench"))
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", help="a checkout of an earlier version")
    ap.add_argument("--json", default=str(ROOT / "bench" / "hub_histories.json"))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args(argv)
    if not args.docs:
        base = Path(args.baseline)
        label = subprocess.run(["git", "-C", str(base), "rev-parse", "--short", "HEAD"], capture_output=True,
                               text=True).stdout.strip()
        cases = []
        with tempfile.TemporaryDirectory() as tmp:
            for k, (name, element, mesh, t_end, newton) in enumerate(CASES):
                model = Path(tmp) / f"hub{k}.toml"
                model.write_text(_text(element, mesh, t_end, newton))
                _run(base / "src", model, Path(tmp) / f"old{k}")
                _run(ROOT / "src", model, Path(tmp) / f"new{k}")
                cases.append({"case": name, "element": element, "newton": newton, "t_end": t_end,
                              "differences": compare(Path(tmp) / f"old{k}", Path(tmp) / f"new{k}")})
        data = {"machine": _common.machine(), "baseline": label, "cases": cases,
                "command": f"git worktree add /tmp/hubold {label}; python bench/hub_histories.py --baseline /tmp/hubold"}
    return _common.publish(args.json, None if args.docs else data, "performance.md", "hub-histories", block, table)


if __name__ == "__main__":
    sys.exit(main())
