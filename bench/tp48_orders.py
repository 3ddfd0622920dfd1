"""Measured convergence orders of ancf-tp48 (beside ancf-tp) against Rayleigh-Ritz: the eight
lowest transverse frequencies of the SSSS, CCCC, FFFF and CFFF squares and of two 2:1
rectangles, and the centre deflection of the uniformly loaded SSSS (Navier) and CCCC
(``reference.closed_form.clamped_square_centre``: Ritz, 0.00126531908755 p a^4 / D) squares, on n x n meshes (2n x n for 2:1), n = 4, 8, 16, 32.

The eigenvalue error ``e = (omega / omega_ref)^2 - 1`` (Ritz degree 25) and the order
``p = log2(e(n) / e(2n))``; the table gives, per case, the largest |e| over the modes at
n = 16 and 32 and the least order over the modes at 16 -> 32 (modes whose error changes sign
there, or is below 5 % of the largest, left out: near-cancellations, not rates).

    python bench/tp48_orders.py [--json bench/tp48_orders.json] [--docs]

A large deflection (the clamped square, in plane too, under a dead uniform load
``p a^4 / (D h) = 2000``: w = 1.31 h) on ancf-tp48's meshes n = 4 ... 32 and ancf-tp's 8 ... 64,
with the CPU seconds of each nonlinear solve (block ``tp48-large``).

``--docs`` renders the blocks ``tp48-orders`` and ``tp48-large`` of docs/elements.md from the JSON;
tests/test_docs_figures.py checks the block and recomputes the coarsest meshes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import ROOT, render_block, table  # noqa: E402

from flexplate.analysis.modal import ModalSettings, modal  # noqa: E402
from flexplate.analysis.static import linear_static  # noqa: E402
from flexplate.loads import Gravity, evaluate_loads  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.mesh import rectangle_quads  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.reference import navier  # noqa: E402
from flexplate.reference.closed_form import clamped_square_centre  # noqa: E402
from flexplate.reference.ritz import ritz_transverse  # noqa: E402

SECTION = Section(Material(1.0, 0.3, 1.0), 0.01)
LEVELS = (4, 8, 16, 32)
N_MODES = 8
ELEMENTS = ("ancf-tp", "ancf-tp48")
#: (boundary conditions, a, b)
MODAL = (("SSSS", 1, 1), ("CCCC", 1, 1), ("FFFF", 1, 1), ("CFFF", 1, 1), ("SCSF", 2, 1), ("CCCC", 2, 1))
DEFAULT_JSON = ROOT / "bench" / "tp48_orders.json"
#: errors below this fraction of the case's largest (at n = 32) are near-cancellations, not rates
SMALL = 0.05


def frequencies(element: str, bc: str, a: int, b: int, n: int) -> list[float]:
    mesh = rectangle_quads(n * a, n * b, float(a), float(b))
    return modal(Model(mesh, element, SECTION, bc), ModalSettings(n_modes=N_MODES)).omega.tolist()


def centre_deflection(element: str, bc: str, n: int) -> float:
    """w at the centre over p a^4 / D under a uniform load p (the weight, rho = 1)."""
    model = Model(rectangle_quads(n), element, SECTION, bc)
    f, _ = evaluate_loads(model, [Gravity((0.0, 0.0, -1.0 / SECTION.thickness))], model.q0)
    u = linear_static(model, f)
    c = int(np.argmin(np.linalg.norm(model.mesh.nodes - 0.5, axis=1)))
    return float(-model.kernel.node_translations(u)[c, 2] * SECTION.D)


#: the large deflection: the clamped square (in plane too, ``full``) under a dead uniform load
#: ``p a^4 / (D h) = LOAD``: the centre deflection about 1.31 h, membrane action dominant
LOAD = 2000.0
LARGE = {"ancf-tp48": (4, 8, 16, 32), "ancf-tp": (8, 16, 32, 64)}


def large_deflection(element: str, n: int) -> dict:
    """The centre deflection over h of the clamped square under ``LOAD`` (8 load steps) and the CPU seconds."""
    import time

    from flexplate.analysis.nonlinear import NewtonSettings, solve_static

    t0 = time.process_time()
    model = Model(rectangle_quads(n), element, SECTION, "CCCC", "full")
    p = LOAD * SECTION.D * SECTION.thickness
    path = solve_static(model, [Gravity((0.0, 0.0, -p / SECTION.thickness))], NewtonSettings(n_steps=8))
    c = int(np.argmin(np.linalg.norm(model.mesh.nodes - 0.5, axis=1)))
    w = float(-model.kernel.node_translations(path.q)[c, 2] / SECTION.thickness)
    return {"n": n, "free": model.n_free, "w_over_h": w, "cpu_s": time.process_time() - t0}


def compute() -> dict:
    cases = []
    for bc, a, b in MODAL:
        ref = np.asarray(ritz_transverse(bc, aspect=b / a, n_modes=N_MODES, degree=25).omega(1.0, 0.3, 1.0, 0.01, a))
        for el in ELEMENTS:
            om = [frequencies(el, bc, a, b, n) for n in LEVELS]
            e = (np.asarray(om) / ref) ** 2 - 1
            cases.append({"kind": "modal", "element": el, "bc": bc, "a": a, "b": b, "omega": om,
                          "reference": ref.tolist(), "errors": e.tolist()})
    for bc, ref in (("SSSS", navier.centre_deflection(1.0, 1.0, 1.0)), ("CCCC", clamped_square_centre())):
        for el in ELEMENTS:
            w = [centre_deflection(el, bc, n) for n in LEVELS]
            cases.append({"kind": "static", "element": el, "bc": bc, "a": 1, "b": 1, "w": w, "reference": ref,
                          "errors": [[x / ref - 1] for x in w]})
    large = {el: [large_deflection(el, n) for n in ns] for el, ns in LARGE.items()}
    return {"levels": list(LEVELS), "cases": cases, "large": large}


def render_large(data: dict) -> str:
    """The large-deflection table: w/h per mesh, the change to the next mesh, the order of the
    changes, and the limit of each element by Richardson's extrapolation of its last two changes."""
    rows, limits = [], {}
    for el, runs in data["large"].items():
        w = np.array([r["w_over_h"] for r in runs])
        d = np.abs(np.diff(w))
        p = np.log2(d[-2] / d[-1])
        limits[el] = w[-1] + (w[-1] - w[-2]) / (2**p - 1)
        for r in runs:
            rows.append([el, f"{r['n']} x {r['n']}", r["free"], f"{r['w_over_h']:.6f}", f"{r['cpu_s']:.2f}"])
    out = table(["element", "mesh", "free coordinates", "w / h at the centre", "CPU s"], rows)
    lim = ", ".join(f"{el} {v:.5f}" for el, v in limits.items())
    return out + f"\n\nRichardson limits of the last three meshes: {lim}."


def render(data: dict) -> str:
    rows = []
    for c in data["cases"]:
        signed = np.asarray(c["errors"])
        e = np.abs(signed)
        # a mode whose error changes sign, or is below SMALL of the largest, is no rate
        rate = (np.sign(signed[-2]) == np.sign(signed[-1])) & (e[-1] >= SMALL * e[-1].max())
        order = np.log2(e[-2] / e[-1])[rate].min()
        what = f"mode 1-{N_MODES}" if c["kind"] == "modal" else "centre deflection"
        rows.append([f"{c['bc']} {c['a']}:{c['b']}", what, c["element"], f"{e[-2].max():.2g}", f"{e[-1].max():.2g}",
                     f"{order:.2f}"])
    return table(["case", "quantity", "element", "max error n = 16", "n = 32", "least order 16 -> 32"], rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    p.add_argument("--docs", action="store_true", help="only render docs/elements.md from the JSON")
    args = p.parse_args(argv)
    if not args.docs:
        args.json.write_text(json.dumps(compute(), indent=1) + "\n")
    data = json.loads(args.json.read_text())
    render_block(ROOT / "docs" / "elements.md", "tp48-orders", render(data))
    render_block(ROOT / "docs" / "elements.md", "tp48-large", render_large(data))
    print(render(data))
    print(render_large(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())
