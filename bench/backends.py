"""Factorization backends on one problem: ``python bench/backends.py [N]`` (DKT, CCCC, N x N).

Times the factorization of K - sigma M and 20 solves per installed backend, and the whole
modal analysis (10 modes); writes the "backends" section of docs/performance.md. The
slepc rows need a Python with petsc4py (``--mpi-python``) and run ``mpiexec -n 1`` and ``-n 2``.
"""

import json
import os
import subprocess
import sys
import time

import numpy as np
from _common import ROOT, table, write_section


def main(n=256, mpi_python=None):
    from flexplate import solvers
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_triangles
    from flexplate.model import Model

    m = Model(rectangle_triangles(n, pattern="/"), "dkt-spacar", Section(Material(1.0, 0.3, 1.0), 0.01), "CCCC")
    K, M = m.reduced_matrices()
    A = (K + 0.5 * m.section.bending_frequency(1.0)**2 * M).tocsc()
    b = np.random.default_rng(0).standard_normal((A.shape[0], 20))
    rows, ref = [], None
    for be in [x for x in solvers.installed() if x != "slepc"]:
        t, c = time.perf_counter(), time.process_time()
        s = solvers.factorize(A, be)
        tf, cf = time.perf_counter() - t, time.process_time() - c
        t = time.perf_counter()
        for j in range(20):
            s(b[:, j])
        ts = (time.perf_counter() - t) / 20
        r = modal(m, ModalSettings(n_modes=10, solver=be))
        ref = r.omega if ref is None else ref
        rows.append([be, A.shape[0], f"{tf:.2f} ({cf:.2f} CPU)", f"{ts * 1e3:.0f}", f"{r.timings['total']:.1f}",
                     f"{r.timings['cpu']:.1f}", f"{np.abs(r.omega / ref - 1).max():.1e}"])
    if mpi_python:
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                   PYTHONPATH=str(ROOT / "src"))
        for k in (1, 2):
            t = time.perf_counter()
            p = subprocess.run(["mpiexec", "-n", str(k), mpi_python, "-m", "flexplate.cli", "modal", "--paper-units", "--mesh", str(n),
                                "--bc", "CCCC", "--pattern", "/", "--solver", "slepc", "--json", "/tmp/_slepc.json"],
                               env=env, capture_output=True, text=True)
            wall = time.perf_counter() - t
            if p.returncode:
                rows.append([f"slepc, {k} rank(s)", A.shape[0], "failed", "", "", "", p.stderr[-200:]])
                continue
            om = np.array([x["Omega"] for x in json.load(open("/tmp/_slepc.json"))["modes"]])
            rows.append([f"slepc (MUMPS), mpiexec -n {k}", A.shape[0], "in EPS setup", "", f"{wall:.1f} (process)", "",
                         f"{np.abs(om / ref - 1).max():.1e}"])
    write_section("backends", f"## Solver backends (DKT, CCCC, {n} x {n}, shifted K - sigma M)\n\n"
                  "factorization wall (CPU) seconds, one solve in ms, whole modal analysis (10 modes) wall and CPU "
                  "seconds, largest relative difference of the 10 frequencies to the first backend.\n\n"
                  + table(["backend", "DOFs", "factorization [s]", "solve [ms]", "modal wall [s]", "modal CPU [s]",
                           "max rel. diff"], rows))
    print("\n".join(str(r) for r in rows))


if __name__ == "__main__":
    a = sys.argv[1:]
    mp = None
    if "--mpi-python" in a:
        i = a.index("--mpi-python")
        mp = a[i + 1]
        del a[i:i + 2]
    main(int(a[0]) if a else 256, mp)
