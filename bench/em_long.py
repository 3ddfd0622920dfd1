"""Issue 21: the pendulum and free hub examples run 100 periods by the energy-momentum scheme.

    python bench/em_long.py [--json bench/em_long.json] [--case NAME ...] [--docs]

examples/pendulum.toml (a plate pinned at a corner, falling from horizontal: the period of its
swing) and examples/multibody/free_hub.toml (a strip welded to a hub turning freely on its axle:
the period of the hub's turn), each run with ``scheme = "energy-momentum"`` (all else as shipped)
to ``PERIODS`` periods, estimated from a first run of ``t_end``, then counted in the long run
(pendulum: sign changes of the swing's x velocity at the far corner, two per period; hub: turns of
the tip about the axle). Recorded: the periods run, the largest energy the integration created
``max |E - E0 - W| / scale`` (the run's own balance, docs/dynamics.md#long-runs), the largest
drift of the conserved angular momentum (about the vertical axis through the pin or the hub's
joint), CPU seconds. ``--case`` runs only the named cases and keeps the others' records in the
JSON. docs/dynamics.md#long-runs-by-the-energy-momentum-scheme renders the table.
"""

from __future__ import annotations

import csv
import json
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from flexplate import modelfile  # noqa: E402

PERIODS = 100
#: (example, name of its analysis, estimated period [s], a point [m] of the vertical axis about which
#: no moment acts: the pendulum's pin, the hub's revolute joint through its centre)
CASES = (("examples/pendulum.toml", "pendulum", 2.3, (0.0, 0.0)),
         ("examples/multibody/free_hub.toml", "free_hub", np.pi, (-0.1, 0.05)))


def _run(path: str, name: str, t_end: float) -> tuple[dict, dict, float]:
    text = (ROOT / path).read_text()
    text = re.sub(r"^t_end\s*=.*$", f"t_end = {t_end!r}\nscheme = \"energy-momentum\"", text, count=1, flags=re.M)
    text = re.sub(r"^rho_inf\s*=.*\n", "", text, count=1, flags=re.M)
    text = re.sub(r'^output\s*=.*$', 'output = ["json", "csv"]', text, count=1, flags=re.M)
    t0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / Path(path).name
        model.write_text(text)
        modelfile.run_file(model, Path(tmp) / "out", quiet=True, echo=lambda s: None)
        doc = json.loads((Path(tmp) / "out" / f"{name}.json").read_text())
        rows = list(csv.DictReader(open(Path(tmp) / "out" / f"{name}.csv")))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return doc, cols, time.process_time() - t0


def periods(name: str, cols: dict) -> float:
    """Periods in the record: the pendulum's swings (sign changes of the far corner's x velocity,
    two per period), the hub's turns (the tip's angle about the axle)."""
    nodes = [k[:-2] for k in cols if k.startswith("node") and k.endswith("_x")]
    if name == "pendulum":
        # the plate's centre (the second recorded node) swings along the diagonal through the pin
        c = nodes[1]
        d = (cols[c + "_x"] + cols[c + "_y"]) / np.sqrt(2.0)
        return float(np.sum(np.sign(d[1:]) != np.sign(d[:-1])) / 2)
    x, y = cols[nodes[0] + "_x"], cols[nodes[0] + "_y"]
    return float(abs(np.unwrap(np.arctan2(y, x))[-1] - np.arctan2(y[0], x[0])) / (2 * np.pi))


def axial_momentum(cols: dict, point) -> np.ndarray:
    """The angular momentum about the vertical axis through ``point`` [N m s]: the record's ``Lz``
    is about the origin, ``L_a = L_o - a x p``. The hub's joint takes a varying reaction, so its
    ``Lz`` about the origin swings with ``p`` (1.3e-3 of itself, whatever the step)."""
    return cols["Lz"] - (point[0] * cols["py"] - point[1] * cols["px"])


def run(path: str, name: str, period: float, point=(0.0, 0.0)) -> dict:
    doc, cols, cpu = _run(path, name, round(PERIODS * period, 2))
    e = doc["energy"]
    L = axial_momentum(cols, point)
    # relative to the largest angular momentum of the run: the pendulum's L_z about its pin is 0
    scale = float(np.sqrt(cols["Lx"] ** 2 + cols["Ly"] ** 2 + cols["Lz"] ** 2).max())
    return {"example": path, "t_end": round(PERIODS * period, 2), "periods": periods(name, cols), "steps": doc["n_steps"],
            "created_max": e["created_max"], "energy_scale": e["scale"],
            "Lz_drift": float(np.abs(L - L[0]).max() / max(scale, 1e-300)), "cpu_seconds": round(cpu, 1)}


def table(data: dict) -> str:
    out = ["| example | t_end | steps | periods run | energy created at most (of its scale) | "
           "largest drift of L_z (of the largest norm of L) | CPU s |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in data["runs"]:
        L = f"{r['Lz_drift']:.2g}"
        out.append(f"| `{r['example']}` | {r['t_end']:.4g} s | {r['steps']} | {r['periods']:.1f} | "
                   f"{r['created_max']:.2g} | {L} | {r['cpu_seconds']:g} |")
    return "\n".join(out)


def main(argv=None) -> int:
    import _common

    ap = _common.parser(__doc__, "em_long")
    ap.add_argument("--case", action="append", choices=[c[1] for c in CASES], help="run only these")
    args = ap.parse_args(argv)
    if not args.docs:
        old = {r["example"]: r for r in json.loads(Path(args.json).read_text())["runs"]} if args.case else {}
        runs = [run(*c) if not args.case or c[1] in args.case else old[c[0]] for c in CASES]
        data = {"runs": runs}
    return _common.publish(args.json, None if args.docs else data, "dynamics.md", "em-long", table)


if __name__ == "__main__":
    sys.exit(main())
