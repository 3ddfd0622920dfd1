"""The roll-up's radius against the inextensible circle and against the closed form of the
elements' strain measures (``flexplate.reference.sze2004.rollup_stretched``), for three thicknesses,
with Eq. (2)'s bending strain and with its unit-edge form (whose closed form is the circle).

    python bench/rollup_model_error.py [--json bench/rollup_model_error.json] [--docs]

Sze's strip (L = 12, b = 1, E = 1.2e6, nu = 0) by dkt-batoz on a diamond mesh (``N`` x 2),
rolled two full turns by the end moment ``4 pi EI / L`` in load control (32 steps); the radius of
the rolled strip is the mean distance of its nodes from their centroid (on a circle wound twice,
its centre). ``--docs`` renders docs/benchmarks.md#rollup-model-error from the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

#: (thickness [m], elements along the strip, bending strain)
CASES = ((0.05, 256, "eq2"), (0.1, 128, "eq2"), (0.1, 256, "eq2"), (0.2, 256, "eq2"),
         (0.1, 128, "unit-edge"), (0.1, 256, "unit-edge"), (0.2, 256, "unit-edge"))


def measure(h: float, n: int, bending_strain: str = "eq2") -> dict:
    from flexplate.analysis.nonlinear import NewtonSettings, solve_static
    from flexplate.examples.sze import _edge, _strip
    from flexplate.loads import NodalMoment
    from flexplate.reference import sze2004 as ref

    p = ref.END_MOMENT
    t0 = time.process_time()
    model, sec = _strip("dkt-batoz", n, p["L"], p["b"], h, p["E"], p["nu"], {"bending_strain": bending_strain})
    EI = sec.D * p["b"]
    M = 2 * 2 * np.pi * EI / p["L"]
    edge, w = _edge(model)
    loads = [NodalMoment(edge[i:i + 1], (0.0, -M * w[i], 0.0)) for i in range(len(edge))]
    path = solve_static(model, loads, NewtonSettings(n_steps=32, line_search=False))
    x = model.kernel.node_translations(path.states[-1])
    xz = x[:, [0, 2]]
    radius = float(np.linalg.norm(xz - xz.mean(axis=0), axis=1).mean())
    # the unit-edge strain does not couple the stretch to the bending: its closed form is lam = 1
    lam, phi = ref.rollup_stretched(1.0, p["L"], h, 2.0, p["nu"]) if bending_strain == "eq2" else (1.0, M / EI)
    return {"h": h, "n": n, "bending_strain": bending_strain, "load_factor": float(path.load_factors[-1]),
            "radius": radius, "inextensible": EI / M, "closed_form": float(lam / phi),
            "cpu_s": round(time.process_time() - t0, 1)}


def table(data: dict) -> str:
    rows = ["| bending strain | h [m] | elements | radius (dkt-batoz) | EI / M | below EI/M | closed form lam/phi "
            "| below EI/M | CPU s |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in data["runs"]:
        inext = r["inextensible"]
        rows.append(f"| {r['bending_strain']} | {r['h']:g} | {r['n']} | {r['radius']:.5f} | {inext:.5f} "
                    f"| {100 * (1 - r['radius'] / inext):.3f} % "
                    f"| {r['closed_form']:.5f} | {100 * (1 - r['closed_form'] / inext):.3f} % | {r['cpu_s']:.1f} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=str(ROOT / "bench" / "rollup_model_error.json"))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args()
    path = Path(args.json)
    if not args.docs or not path.exists():
        from _common import machine

        data = {"machine": machine(), "date": time.strftime("%Y-%m-%dT%H:%M"),
                "command": "python bench/rollup_model_error.py", "runs": [measure(*c) for c in CASES]}
        path.write_text(json.dumps(data, indent=1) + "\n")
    data = json.loads(path.read_text())
    print(table(data))
    if args.docs:
        import _common

        _common.render_block(ROOT / "docs" / "benchmarks.md", "rollup-model-error", table(data))

if __name__ == "__main__":
    main()
