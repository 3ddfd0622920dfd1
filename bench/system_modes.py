"""Issue 17, target 4: the modes of a spinning plate with joints, dense against sparse.

    python bench/system_modes.py [--json bench/system_modes.json] [--docs]

A soft strip (1 m x 0.1 m, h = 10 mm, E = 1e5 Pa, rho = 1, ancf-tp, nx x 1 cells) welded along
x = 0 to a hub held in the frame turning at 3 rad/s about z: the six lowest complex modes with
the Coriolis coupling about the centrifugal equilibrium (``system_modal``). The dense path (the
previous version's only one: a null-space basis and the 2n first-order pencil) against the sparse
shift-invert Arnoldi on the saddle point; CPU seconds of ``system_modal`` alone, and the largest
relative difference of the frequencies to those of the strip clamped by elimination
(``gyroscopic_modal``). docs/performance.md (the system-modes block) renders the table from the JSON;
tests/test_docs_figures.py checks the rendering and re-computes the largest case's frequencies.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from flexplate.analysis.constrained import SystemModalSettings, equilibrium, system_modal  # noqa: E402
from flexplate.analysis.modal import gyroscopic_modal  # noqa: E402
from flexplate.analysis.nonlinear import NewtonSettings  # noqa: E402
from flexplate.loads import Centrifugal  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.mesh import rectangle_quads  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.multibody import Fixed, Multibody, RigidBody  # noqa: E402

W = 3.0
#: (cells along the strip, paths run): the dense path is cubic in n, run where it takes minutes at most
CASES = ((18, ("dense", "sparse")), (38, ("dense", "sparse")), (75, ("dense", "sparse")))


def systems(nx: int):
    """The welded strip on the held hub, and the strip clamped by elimination."""
    sec = Section(Material(1.0e5, 0.0, 1.0), 0.01)
    mesh = rectangle_quads(nx, 1, 1.0, 0.1)
    plate = Model(mesh, "ancf-tp", sec, "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    mb = Multibody(plate, bodies=[hub], joints=[Fixed(int(n), 0) for n in mesh.node_set("x0")],
                   prescribed_bodies={0}, spin=(W, (0, 0, 1)))
    names = plate.kernel.dof_names
    clamped = Model(mesh, "ancf-tp", sec, "FFFF", "full",
                    tuple((int(p), nm) for p in mesh.node_set("x0") for nm in names))
    return mb, clamped


def modes(nx: int, path: str):
    """``(omega, CPU seconds, coordinates)`` of the welded strip by one path."""
    mb, _ = systems(nx)
    eq = equilibrium(mb, NewtonSettings(n_steps=2))
    limit = 10**9 if path == "dense" else 0
    t0 = time.process_time()
    r = system_modal(mb, eq.q, eq.mu, SystemModalSettings(n_modes=6, gyroscopic_dense_limit=limit))
    return r.omega, time.process_time() - t0, len(eq.q)


def reference(nx: int) -> np.ndarray:
    _, clamped = systems(nx)
    from flexplate.multibody import Multibody as MB

    eq = equilibrium(MB(clamped, spin=(W, (0, 0, 1))), NewtonSettings(n_steps=2))
    _, Kc = Centrifugal(W).evaluate(clamped, eq.q)
    return gyroscopic_modal(clamped, (0.0, 0.0, W), n_modes=6, q=eq.q, extra_stiffness=-Kc).omega


def table(data: dict) -> str:
    out = ["| cells | coordinates | path | CPU s | max rel. difference to the eliminated strip |",
           "|---:|---:|---|---:|---:|"]
    for r in data["runs"]:
        out.append(f"| {r['nx']} x 1 | {r['coordinates']} | {r['path']} | {r['cpu_seconds']:.2f} | {r['max_rel_diff']:.1e} |")
    return "\n".join(out)


def block(data: dict) -> str:
    """The docs block: the machine, the command and the table."""
    return data["machine"] + f"\n- command: `{data['command']}`\n\n" + table(data)


def main(argv=None) -> int:
    import _common

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / "system_modes.json"))
    ap.add_argument("--docs", action="store_true", help="render the docs from --json and stop")
    args = ap.parse_args(argv)
    if not args.docs:
        runs = []
        for nx, paths in CASES:
            ref = reference(nx)
            for path in paths:
                om, cpu, n = modes(nx, path)
                runs.append({"nx": nx, "coordinates": n, "path": path, "cpu_seconds": round(cpu, 3),
                             "omega": om.tolist(), "max_rel_diff": float(np.max(np.abs(om / ref - 1)))})
                print(runs[-1], flush=True)
        data = {"machine": _common.machine(), "command": "python bench/system_modes.py", "runs": runs}
    return _common.publish(args.json, None if args.docs else data, "performance.md", "system-modes", block, table)


if __name__ == "__main__":
    sys.exit(main())
