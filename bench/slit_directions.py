"""Issue 21: which direction of the slit annular plate's mesh limits the DKT's accuracy.

    python bench/slit_directions.py [--json bench/slit_directions.json] [--docs]

Sze's slit annular plate (Table 4a, ``flexplate.examples.sze``'s set-up: dkt-batoz, the face
``slit_start`` clamped, 0.8 per unit length lifting ``slit_end``) to the full load in 10 load
steps without line search, on ``meshgen.slit_annulus(n_radial, n_theta)`` grids refined in one
direction at a time from the paper's 10 x 80. Recorded: W_A and W_B at P_max, their deviation
from Table 4a, CPU seconds. docs/benchmarks.md#what-is-not-reached renders the table (block
``slit-directions``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from flexplate import meshgen  # noqa: E402
from flexplate.analysis.nonlinear import NewtonSettings, solve_static  # noqa: E402
from flexplate.loads import EdgeLoad  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.reference import sze2004 as ref  # noqa: E402

#: (n_radial, n_theta)
GRIDS = ((10, 40), (10, 80), (10, 160), (5, 80), (20, 80))


def run(n_radial: int, n_theta: int) -> dict:
    p = ref.SLIT_PLATE
    t0 = time.process_time()
    mesh = meshgen.slit_annulus(n_radial, n_theta, p["R_i"], p["R_o"])
    model = Model(mesh, "dkt-batoz", Section(Material(p["E"], p["nu"], 1.0), p["h"]), bc="FFFF", subproblem="full",
                  node_set_bcs={"slit_start": "C"})
    path = solve_static(model, [EdgeLoad("slit_end", force=(0.0, 0.0, p["P_max"]))],
                        NewtonSettings(n_steps=10, line_search=False))
    face = mesh.node_set("slit_end")
    W = model.kernel.node_translations(path.states[-1])[[face[0], face[-1]], 2]
    return {"n_radial": n_radial, "n_theta": n_theta, "triangles": int(mesh.n_cells), "W_A": float(W[0]), "W_B": float(W[1]),
            "dev_A": float(W[0] / ref.TABLE_4A[-1, 1] - 1), "dev_B": float(W[1] / ref.TABLE_4A[-1, 2] - 1),
            "load_factor": float(path.load_factors[-1]), "cpu_seconds": round(time.process_time() - t0, 1)}


def table(data: dict) -> str:
    out = ["| grid (radial x around) | triangles | W_A (Table 4a: 13.891) | W_B (17.528) | W_A off | W_B off | CPU s |",
           "|---|---:|---:|---:|---:|---:|---:|"]
    for r in data["rows"]:
        out.append(f"| {r['n_radial']} x {r['n_theta']} | {r['triangles']} | {r['W_A']:.3f} | {r['W_B']:.3f} | "
                   f"{100 * r['dev_A']:+.2f} % | {100 * r['dev_B']:+.2f} % | {r['cpu_seconds']:g} |")
    out += ["", f"dkt-batoz, 10 load steps to P_max, no line search; `python bench/slit_directions.py`. CPU seconds on "
            f"{data['machine']}, {data['date']}."]
    return "\n".join(out)


def main(argv=None) -> int:
    import _common

    args = _common.parser(__doc__, "slit_directions").parse_args(argv)

    data = None if args.docs else {**_common.stamp(), "rows": [run(*g) for g in GRIDS]}
    return _common.publish(args.json, data, "benchmarks.md", "slit-directions", table)


if __name__ == "__main__":
    sys.exit(main())
