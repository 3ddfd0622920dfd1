"""DKT dynamics on the 16 x 16 cantilever of issue 17 (target 2), CPU ms per time step.

The case of ``bench/dynamics_peer.py`` (l = 1 m, h = 0.01 m, steel, clamped at x = 0, released
under gravity -z, trapezoidal rule, dt = 0.5 ms) meshed by ``dkt-spacar`` triangles: 16 x 16
squares, ``/`` pattern, 512 triangles, the full problem (drilling 1).

    python bench/dkt_dynamics.py run KERNELS STEPS [full|modified]   # one run, prints JSON
    python bench/dkt_dynamics.py all [STEPS]                          # numpy / compiled x full / modified
    python bench/dkt_dynamics.py profile KERNELS STEPS [full|modified] # cProfile, top functions

``all`` runs each case in a fresh process with one BLAS and one Numba thread
(``FLEXPLATE_KERNELS=KERNELS``: ``numpy`` is the reference path, the DKT's previous kernels).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

import _common

L, H, E, NU, RHO, G, DT, N = 1.0, 0.01, 2.1e11, 0.3, 7800.0, 9.81, 5e-4, 16


def _model():
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_triangles
    from flexplate.model import Model

    return Model(rectangle_triangles(N, N, L, L, pattern="/"), "dkt-spacar", Section(Material(E, NU, RHO), H), "CFFF",
                 "full")


def flexplate_run(steps: int, newton: str) -> dict:
    from flexplate.analysis.dynamic import DynamicSettings, integrate

    extra: dict = {} if newton == "full" else {"newton": newton}
    integrate(_model(), DynamicSettings(dt=DT, t_end=DT, **extra), gravity=(0, 0, -G))  # compile / load caches
    m = _model()
    t0, c0 = time.perf_counter(), time.process_time()
    r = integrate(m, DynamicSettings(dt=DT, t_end=steps * DT, **extra), gravity=(0, 0, -G))
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    tip = int(np.argmax(m.mesh.points @ (1.0, 1.0, 0.0)))
    return {"cpu": cpu, "wall": wall, "ms_per_step": 1e3 * cpu / steps, "iterations": float(np.mean(r.iterations[1:])),
            "tip_w": float(m.kernel.node_translations(r.q[-1])[tip, 2]), "cells": m.mesh.n_cells}


def _child(kernels: str, steps: int, newton: str) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1", "FLEXPLATE_KERNELS": kernels, "PYTHONPATH": str(_common.ROOT / "src")}
    res = subprocess.run([sys.executable, __file__, "run", kernels, str(steps), newton], capture_output=True, text=True,
                         env=env, cwd=_common.ROOT, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str]) -> int:
    if argv[:1] == ["run"]:
        os.environ["FLEXPLATE_KERNELS"] = argv[1]
        out = flexplate_run(int(argv[2]), argv[3] if len(argv) > 3 else "full")
        print(json.dumps({"kernels": argv[1], "newton": argv[3] if len(argv) > 3 else "full", **out}))
        return 0
    if argv[:1] == ["profile"]:
        import cProfile
        import pstats

        os.environ["FLEXPLATE_KERNELS"] = argv[1]
        cProfile.runctx("flexplate_run(int(argv[2]), argv[3] if len(argv) > 3 else 'full')", globals(),
                        {"argv": argv, "flexplate_run": flexplate_run}, "/tmp/dkt_dynamics.prof")
        pstats.Stats("/tmp/dkt_dynamics.prof").sort_stats("tottime").print_stats(25)
        return 0
    if argv[:1] == ["all"]:
        steps = int(argv[1]) if len(argv) > 1 else 100
        print(_common.machine())
        print(f"- command: `python bench/dkt_dynamics.py all {steps}`\n")
        print("| kernels | Newton | CPU ms / step | iterations / step | tip w at the end [m] |")
        print("|---|---|---:|---:|---:|")
        for kernels in ("numpy", "compiled"):
            for newton in ("full", "modified"):
                r = _child(kernels, steps, newton)
                print(f"| {kernels} | {newton} | {r['ms_per_step']:.1f} | {r['iterations']:.2f} | {r['tip_w']:.6e} |",
                      flush=True)
        return 0
    sys.exit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
