"""ANCF thin-plate dynamics, flexplate against Exudyn, CPU seconds per time step (issue 17, target 1).

The case: a square cantilever plate l = 1 m, h = 0.01 m, steel (E = 2.1e11 Pa, nu = 0.3,
rho = 7800 kg/m^3), clamped at x = 0 (every coordinate of the edge's nodes but the stretch
across it), released under gravity -z, the trapezoidal rule (generalized-alpha, rho_inf = 1),
dt = 0.5 ms; n x n elements. The tip is the node at (1, 1, 0).

    python bench/dynamics_peer.py run flexplate N STEPS [full|modified]   # one run, prints JSON
    /path/to/exudyn-venv/bin/python bench/dynamics_peer.py run exudyn N STEPS [full|modified]
    python bench/dynamics_peer.py all --peer-python P [--old SRC] [--json]  # every run, one sitting
    python bench/dynamics_peer.py docs                                       # table -> docs/performance.md

``all`` runs each case in a fresh process with one BLAS thread and one Numba thread (``--old``: a
``src`` folder of the previous version, run the same way), and with ``--json`` writes
bench/dynamics_peer.json; ``docs`` renders it into docs/performance.md (tests/test_docs_figures.py
checks the two agree). Exudyn is driven through its public Python API only.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import _common
import numpy as np

L, H, E, NU, RHO, G, DT = 1.0, 0.01, 2.1e11, 0.3, 7800.0, 9.81, 5e-4
CASES = ((8, 500), (16, 200))
JSON = Path(__file__).with_suffix(".json")
EVERY = 10  # tip samples every EVERY steps


def flexplate_run(n: int, steps: int, newton: str, tol: float | None = None) -> dict:
    from flexplate.analysis.dynamic import DynamicSettings, integrate
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads
    from flexplate.model import Model

    def model():
        return Model(rectangle_quads(n, n, L, L), "ancf-tp", Section(Material(E, NU, RHO), H), "CFFF", "full")

    extra: dict = {} if newton == "full" else {"newton": newton}
    if tol is not None:
        extra["tol"] = tol
    integrate(model(), DynamicSettings(dt=DT, t_end=DT, **extra), gravity=(0, 0, -G))  # compile / load caches
    m = model()
    t0, c0 = time.perf_counter(), time.process_time()
    r = integrate(m, DynamicSettings(dt=DT, t_end=steps * DT, **extra), gravity=(0, 0, -G))
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    tip = int(np.argmax(m.mesh.points @ (1.0, 1.0, 0.0)))
    w = [float(m.kernel.node_translations(q)[tip, 2]) for q in r.q[::EVERY]]
    return {"cpu": cpu, "wall": wall, "iterations": float(np.mean(r.iterations[1:])), "tip_w": w}


def exudyn_run(n: int, steps: int, newton: str, tol: float | None = None) -> dict:
    import exudyn as exu
    from exudyn.shells import AddClampToGround, ShellMesh
    from exudyn.utilities import LoadMassProportional, MarkerBodyMass, SensorNode

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    sm = ShellMesh(vertices=[[0, 0, 0], [L, 0, 0], [L, L, 0], [0, L, 0]], numberOfElementsX=n, numberOfElementsY=n,
                   youngsModulus=E, poissonsRatio=NU, density=RHO, thickness=H)
    sm.CreateANCFThinPlateElements(mbs)
    for node in sm.boundaryNodeNumbers["left"]:  # flexplate's C on an edge along y: all but the stretch x_x
        AddClampToGround(mbs, node, [1, 1, 1, 0, 1, 1, 1, 1, 1])
    for el in sm.elementNumbers:
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=el)),
                                         loadVector=[0, 0, -G]))
    tip = max(sm.nodeNumbers, key=lambda k: sum(mbs.GetNode(k)["referenceCoordinates"][:2]))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=tip, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = steps
    s.timeIntegration.endTime = steps * DT
    s.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    s.timeIntegration.newton.useModifiedNewton = newton == "modified"
    # the tolerances of the audit's runs (../shared/notes/peers.md): with Exudyn's defaults (1e-8) its
    # Newton does not converge on the steel plate (the round-off of the stiff membrane) and keeps
    # recomputing Jacobians (8x8: more than 300 s for 5 steps)
    s.timeIntegration.newton.relativeTolerance = 1e-6
    s.timeIntegration.newton.absoluteTolerance = 1e-4
    # its sparse solver (the default is dense: 16x16 took 681 ms per step on it)
    s.linearSolverType = exu.LinearSolverType.EigenSparse
    s.timeIntegration.verboseMode = 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = DT
    t0, c0 = time.perf_counter(), time.process_time()
    mbs.SolveDynamic(s)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    data = np.asarray(mbs.GetSensorStoredData(sensor))
    stats = mbs.sys["dynamicSolver"].it if "dynamicSolver" in mbs.sys else None
    iters = None if stats is None else float(stats.newtonStepsCount) / steps
    return {"cpu": cpu, "wall": wall, "iterations": iters, "tip_w": [float(x) for x in data[::EVERY, 3]]}


def run(code: str, n: int, steps: int, newton: str, tol: float | None = None) -> dict:
    out = (flexplate_run if code == "flexplate" else exudyn_run)(n, steps, newton, tol)
    out.update({"code": code, "n": n, "steps": steps, "newton": newton, "tol": tol,
                "ms_per_step": 1e3 * out["cpu"] / steps})
    return out


def _child(python: str, code: str, n: int, steps: int, newton: str, src: str | None = None,
           tol: float | None = None) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    if src is not None:
        env["PYTHONPATH"] = src
    cmd = [python, __file__, "run", code, str(n), str(steps), newton] + ([] if tol is None else [repr(tol)])
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=_common.ROOT, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def run_all(peer_python: str, old_src: str | None) -> dict:
    rows = []
    for n, steps in CASES:
        # Exudyn's full Newton differentiates its element automatically every iteration (0.3 k
        # Jacobians/s, ../shared/notes/peers.md): 10 minutes for these cases, so only its modified one
        rows.append(_child(peer_python, "exudyn", n, steps, "modified"))
        if old_src is not None:
            old = _child(sys.executable, "flexplate", n, steps, "full", old_src)
            old["code"] = "flexplate (previous)"
            rows.append(old)
        for newton in ("full", "modified"):
            rows.append(_child(sys.executable, "flexplate", n, steps, newton, str(_common.ROOT / "src")))
        # at Exudyn's relative tolerance (the two measure the residual differently)
        rows.append(_child(sys.executable, "flexplate", n, steps, "modified", str(_common.ROOT / "src"), 1e-6))
    return {"machine": _common.machine(), "command": " ".join(["python", "bench/dynamics_peer.py"] + sys.argv[1:]),
            "rows": rows}


def table(data: dict) -> str:
    """The docs table: ms of CPU per step, the ratio to Exudyn's modified Newton, tip agreement."""
    lines = ["| mesh | code | Newton (tol) | CPU ms / step | iterations / step | Exudyn (modified) / this | "
             "max tip difference / tip travel |", "|---|---|---|---:|---:|---:|---:|"]
    for n, _ in CASES:
        rows = [r for r in data["rows"] if r["n"] == n]
        ref = next(r for r in rows if r["code"] == "exudyn" and r["newton"] == "modified")
        w_ref = np.array(ref["tip_w"])
        for r in rows:
            w = np.array(r["tip_w"])
            k = min(len(w), len(w_ref))
            diff = np.abs(w[:k] - w_ref[:k]).max() / np.abs(w_ref[:k]).max()
            it = "-" if r["iterations"] is None else f"{r['iterations']:.2f}"
            tol = "Exudyn 1e-6" if r["code"] == "exudyn" else f"{r['tol'] or 1e-9:g}"
            lines.append(f"| {n}x{n} | {r['code']} | {r['newton']} ({tol}) | {r['ms_per_step']:.1f} | {it} | "
                         f"{ref['ms_per_step'] / r['ms_per_step']:.2f} | {diff:.1e} |")
    return "\n".join(lines)


def block(data: dict) -> str:
    """docs/performance.md#dynamics-against-exudyn: machine, command and table (tests/test_docs_figures.py)."""
    return f"{data['machine']}\n- command: `{data['command']}`\n\n{table(data)}"


def main(argv: list[str]) -> int:
    if argv[:1] == ["run"]:
        tol = float(argv[5]) if len(argv) > 5 else None
        print(json.dumps(run(argv[1], int(argv[2]), int(argv[3]), argv[4] if len(argv) > 4 else "full", tol)))
        return 0
    if argv[:1] == ["all"]:
        peer = argv[argv.index("--peer-python") + 1]
        old = argv[argv.index("--old") + 1] if "--old" in argv else None
        data = run_all(peer, old)
        print(table(data))
        if "--json" in argv:
            JSON.write_text(json.dumps(data, indent=1) + "\n")
        return 0
    if argv[:1] == ["docs"]:
        _common.render_block(_common.PERF, "dynamics-peer", block(json.loads(JSON.read_text())))
        return 0
    sys.exit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
