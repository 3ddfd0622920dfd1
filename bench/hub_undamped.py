"""Why examples/multibody/hub.toml does not get through 4 x its t_end undamped: the time steps
and the strip's width strain.

    python bench/hub_undamped.py [--json bench/hub_undamped.json] [--t-end 10] [--docs]

Runs the example to ``--t-end`` by generalized-alpha with rho_inf = 1, 0.99 and 0.9 (the shipped
value) and by the energy-momentum scheme (all else as shipped) and counts, per second of
simulated time, the Newton iterations of the accepted steps, the step attempts whose Newton
iteration failed (each then cut in half) and the largest width strain |E_yy| of the strip at the
grid times; it records the kinetic and strain energy at the end. docs/dynamics.md#long-runs
renders the table from the JSON (tests/test_docs_figures.py checks the rendering).
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import numpy as np  # noqa: E402

import flexplate.analysis.dynamic as dyn  # noqa: E402
from flexplate import modelfile  # noqa: E402

#: (scheme, rho_inf) of the runs; rho_inf None for the energy-momentum scheme
RUNS = (("generalized-alpha", 1.0), ("generalized-alpha", 0.99), ("generalized-alpha", 0.9), ("energy-momentum", None))


def _counted(stats):
    """The integrator's step and grid-step functions, counting (they are unchanged)."""
    step, grid = dyn._step, dyn._grid_step

    def counted(sysm, red, prescribe, q, v, a, abar, t, h, coef, s, jac=None, full=False):
        out = step(sysm, red, prescribe, q, v, a, abar, t, h, coef, s, jac, full)
        cell = stats[int(t + 1e-9)]
        if out is None:
            cell["failed"] += 1
        else:
            cell["accepted"] += 1
            cell["iterations"] += out[4]
        return out

    def em_counted(sysm, red, prescribe, q, v, a, t, h, s):
        out = em(sysm, red, prescribe, q, v, a, t, h, s)
        cell = stats[int(t + 1e-9)]
        cell["failed" if out is None else "accepted"] += 1
        cell["iterations"] += 0 if out is None else out[4]
        return out

    def grid_strain(sysm, red, prescribe, mon, settings, coef, jac, res, t, *rest):
        out = grid(sysm, red, prescribe, mon, settings, coef, jac, res, t, *rest)
        eyy = float(np.abs(sysm.el.strains(out[1][: sysm.n_plate])[..., 1]).max())
        cell = stats[int(t + 1e-9)]
        cell["eyy_max"] = max(cell.get("eyy_max", 0.0), eyy)
        return out

    em = dyn.em_step
    return step, grid, em, counted, grid_strain, em_counted


def run(scheme: str, rho: float | None, t_end: float) -> dict:
    """One run with its steps counted and its width strain measured at the grid times."""
    stats: dict = collections.defaultdict(lambda: {"accepted": 0, "iterations": 0, "failed": 0})
    step, grid, em, counted, grid_strain, em_counted = _counted(stats)
    text = (ROOT / "examples" / "multibody" / "hub.toml").read_text()
    text = re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}", text, count=1, flags=re.M)
    setting = f"rho_inf = {rho!r}" if rho is not None else f"scheme = {scheme!r}".replace("'", '"')
    text = re.sub(r"^rho_inf\s*=.*$", setting, text, count=1, flags=re.M)
    dyn._step, dyn._grid_step, dyn.em_step = counted, grid_strain, em_counted
    t0 = time.process_time()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            model = Path(tmp) / "hub.toml"
            model.write_text(text)
            modelfile.run_file(model, Path(tmp) / "out", quiet=True, echo=lambda s: None)
            doc = json.loads((Path(tmp) / "out" / "hub.json").read_text())
    finally:
        dyn._step, dyn._grid_step, dyn.em_step = step, grid, em
    seconds = [{"second": k, **v} for k, v in sorted(stats.items())]
    return {"scheme": scheme, "rho_inf": rho, "t_end": t_end, "cpu_seconds": round(time.process_time() - t0, 1),
            "seconds": seconds, "kinetic_final": doc["energy"]["kinetic_final"],
            "strain_final": doc["energy"]["strain_final"]}


def _label(r: dict) -> str:
    return "energy-momentum" if r["rho_inf"] is None else f"rho_inf = {r['rho_inf']:g}"


def table(data: dict) -> str:
    runs = data["runs"]
    out = ["| second | " + " | ".join(_label(r) for r in runs) + " |", "|---:|" + "---|" * len(runs)]
    for k in range(int(runs[0]["t_end"])):
        cells = []
        for r in runs:
            c = next((x for x in r["seconds"] if x["second"] == k), None)
            cells.append("-" if c is None else
                         f"{c['iterations'] / max(c['accepted'], 1):.1f}, {c['failed']}, {c['eyy_max'] * 1e6:.2g}")
        out.append(f"| {k}-{k + 1} s | " + " | ".join(cells) + " |")
    out.append("| energy at the end (kinetic, strain) | " + " | ".join(
        f"{r['kinetic_final']:.4g} J, {r['strain_final']:.3g} J ({r['cpu_seconds']:g} s CPU)" for r in runs) + " |")
    return "\n".join(out)


def render(data: dict) -> None:
    import _common

    _common.render_block(ROOT / "docs" / "dynamics.md", "hub-undamped", table(data))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / "hub_undamped.json"))
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--docs", action="store_true", help="render docs/dynamics.md#hub-undamped from --json and stop")
    args = ap.parse_args(argv)
    if not args.docs:
        data = {"runs": [run(scheme, rho, args.t_end) for scheme, rho in RUNS]}
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n")
    data = json.loads(Path(args.json).read_text())
    render(data)
    print(table(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())
