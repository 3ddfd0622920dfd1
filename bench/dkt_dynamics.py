"""DKT dynamics on the 16 x 16 cantilever of issue 17 (target 2), CPU ms per time step.

The case of ``bench/dynamics_peer.py`` (l = 1 m, h = 0.01 m, steel, clamped at x = 0, released
under gravity -z, trapezoidal rule, dt = 0.5 ms) meshed by ``dkt-spacar`` triangles: 16 x 16
squares, ``/`` pattern, 512 triangles, the full problem (drilling 1).

    python bench/dkt_dynamics.py run KERNELS STEPS [full|modified]   # one run, prints JSON
    python bench/dkt_dynamics.py all [STEPS]                          # numpy / compiled x full / modified
    python bench/dkt_dynamics.py profile KERNELS STEPS [full|modified] # cProfile of the run (not the warm-up)
    python bench/dkt_dynamics.py phases STEPS [full|modified]          # CPU ms per step of each phase, compiled
    python bench/dkt_dynamics.py compare OTHER_SRC LABEL [STEPS] [ROUNDS]
        # this version against another one's src (e.g. a worktree of an earlier commit), compiled
        # kernels, modified and full Newton, alternating runs in one sitting; writes
        # bench/dkt_dynamics.json and the docs block (docs/performance.md, dkt-dynamics)
    python bench/dkt_dynamics.py render                               # that block again from the JSON

``all`` and ``compare`` run each case in a fresh process with one BLAS and one Numba thread
(``FLEXPLATE_KERNELS=KERNELS``: ``numpy`` is the reference path, the DKT's previous kernels).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one BLAS and one Numba thread (``phases``, ``profile`` run in this process)

import _common  # noqa: E402
import numpy as np  # noqa: E402

if os.environ.get("DKT_DYNAMICS_SRC"):  # a ``compare`` run of another version (_common put this one first)
    sys.path.insert(0, os.environ["DKT_DYNAMICS_SRC"])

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
    history = [float(m.kernel.node_translations(q)[tip, 2]) for q in r.q]
    import flexplate

    return {"cpu": cpu, "wall": wall, "ms_per_step": 1e3 * cpu / steps, "iterations": float(np.mean(r.iterations[1:])),
            "tip_w": history[-1], "tip_history": history, "cells": m.mesh.n_cells,
            "src": str(Path(flexplate.__file__).parents[1])}


def _child(kernels: str, steps: int, newton: str, src: str | None = None) -> dict:
    """One run in a fresh process, of this version's ``src`` or of ``src``."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1", "FLEXPLATE_KERNELS": kernels, "PYTHONPATH": src or str(_common.ROOT / "src"),
           "DKT_DYNAMICS_SRC": src or ""}
    res = subprocess.run([sys.executable, __file__, "run", kernels, str(steps), newton], capture_output=True, text=True,
                         env=env, cwd=_common.ROOT, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


JSON = Path(__file__).with_suffix(".json")


def compare(other_src: str, label: str, steps: int, rounds: int) -> dict:
    """This version against ``other_src`` (``label``), compiled kernels, modified and full Newton:
    ``rounds`` rounds of alternating runs, each in a fresh process."""
    runs, histories = [], {}
    for k in range(rounds):
        for newton in ("modified", "full"):
            for version, src in (("this", None), (label, other_src)):
                r = _child("compiled", steps, newton, src)
                histories[(version, newton)] = r.pop("tip_history")
                runs.append({"version": version, "newton": newton, "round": k + 1, **r})
                print(f"{version} {newton} {r['ms_per_step']:.2f} ms/step", file=sys.stderr, flush=True)
    diff = {}
    for newton in ("modified", "full"):
        a, b = np.array(histories[("this", newton)]), np.array(histories[(label, newton)])
        diff[newton] = float(np.abs(a - b).max() / np.abs(b).max())
    return {"machine": _common.machine(), "command": f"python bench/dkt_dynamics.py compare {other_src} {label} "
            f"{steps} {rounds}", "label": label, "steps": steps, "runs": runs,
            "tip_history": histories[("this", "modified")], "tip_difference": diff}


def block(data: dict) -> str:
    """The docs block of a ``compare`` run: CPU ms per step of each version and Newton (each round,
    and their median), iterations, the tip deflection, and how far the tip histories differ."""
    out = [data["machine"], f"- command: `{data['command']}` ({data['steps']} steps, the rounds alternate the "
           "versions)", "", "| version | Newton | CPU ms / step (each round) | median | iterations / step | "
           "tip w at the end [m] |", "|---|---|---|---:|---:|---:|"]
    for newton in ("modified", "full"):
        for version in ("this", data["label"]):
            rs = [r for r in data["runs"] if (r["version"], r["newton"]) == (version, newton)]
            each = ", ".join(f"{r['ms_per_step']:.1f}" for r in rs)
            med = statistics.median(r["ms_per_step"] for r in rs)
            out.append(f"| {version} | {newton} | {each} | {med:.1f} | {rs[0]['iterations']:.2f} | "
                       f"{rs[0]['tip_w']:.9e} |")
    d = data["tip_difference"]
    out += ["", f"The tip histories of the two versions (all {data['steps'] + 1} states) differ by at most "
            f"{d['modified']:.1e} (modified Newton) and {d['full']:.1e} (full) of the largest deflection."]
    return "\n".join(out)


def write_block(data: dict) -> None:
    """``block(data)`` between the ``<!-- dkt-dynamics:begin/end -->`` lines of docs/performance.md."""
    text = _common.PERF.read_text()
    begin, end = "<!-- dkt-dynamics:begin -->", "<!-- dkt-dynamics:end -->"
    head, rest = text.split(begin, 1)
    _common.PERF.write_text(head + begin + "\n" + block(data) + "\n" + end + rest.split(end, 1)[1])


#: the phases of a step timed by ``phases``: (label, module, object, attribute); nested ones indented
PHASES = (
    ("motion terms (system)", "flexplate.system", "PlateSystem", "motion_terms"),
    ("  nodal axes (compiled)", "flexplate.elements.compiled.dkt", None, "node_axes"),
    ("  stiffness cells (compiled)", "flexplate.elements.compiled.dkt_inertia", None, "cells"),
    ("  inertia cells (compiled)", "flexplate.elements.compiled.dkt_inertia", None, "inertia"),
    ("  vector scatter (compiled)", "flexplate.elements.compiled.scatter", None, "scatter_rows"),
    ("iteration matrix and its LU", "flexplate.analysis.alpha_step", None, "_factorize_step"),
    ("LU solves", "flexplate.solvers", None, "_superlu"),
    ("energy check (try_accept)", "flexplate.analysis.energy_balance", "EnergyMonitor", "try_accept"),
    ("momenta", "flexplate.system", "PlateSystem", "momenta"),
    ("re-base", "flexplate.system", "PlateSystem", "rebase"),
)


def phases(steps: int, newton: str) -> list[tuple[str, float, float]]:
    """``(label, CPU ms per step, calls per step)`` of each of ``PHASES`` in a compiled run, and the
    whole step (wrappers of process time around the functions; the solves through SuperLU's)."""
    import importlib

    from flexplate.analysis.dynamic import DynamicSettings, integrate

    extra: dict = {} if newton == "full" else {"newton": newton}
    integrate(_model(), DynamicSettings(dt=DT, t_end=DT, **extra), gravity=(0, 0, -G))  # compile / load caches
    acc: dict = {label: [0.0, 0] for label, *_ in PHASES}

    def timed(fn, label):
        def wrapper(*args, **kw):
            c0 = time.process_time()
            try:
                return fn(*args, **kw)
            finally:
                acc[label][0] += time.process_time() - c0
                acc[label][1] += 1
        return wrapper

    for label, module, owner, name in PHASES:
        target = importlib.import_module(module)
        target = getattr(target, owner) if owner else target
        fn = getattr(target, name)
        if name == "_superlu":  # time the solves of each factorization, not the factorization
            fn = (lambda real: lambda A: timed(real(A), "LU solves"))(fn)
            setattr(target, name, fn)
            continue
        setattr(target, name, timed(fn, label))
    m = _model()
    c0 = time.process_time()
    integrate(m, DynamicSettings(dt=DT, t_end=steps * DT, **extra), gravity=(0, 0, -G))
    total = time.process_time() - c0
    return [("step", 1e3 * total / steps, 1.0)] + [(label, 1e3 * t / steps, n / steps) for label, (t, n) in acc.items()]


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
        from flexplate.analysis.dynamic import DynamicSettings, integrate

        extra: dict = {} if (argv[3] if len(argv) > 3 else "full") == "full" else {"newton": argv[3]}
        integrate(_model(), DynamicSettings(dt=DT, t_end=DT, **extra), gravity=(0, 0, -G))  # compile / load caches
        m, prof = _model(), cProfile.Profile()
        prof.runcall(integrate, m, DynamicSettings(dt=DT, t_end=int(argv[2]) * DT, **extra), gravity=(0, 0, -G))
        pstats.Stats(prof).sort_stats("tottime").print_stats(30)
        return 0
    if argv[:1] == ["phases"]:
        os.environ["FLEXPLATE_KERNELS"] = "compiled"
        rows = phases(int(argv[1]), argv[2] if len(argv) > 2 else "modified")
        print("| phase | CPU ms / step | share | calls / step |\n|---|---:|---:|---:|")
        for label, ms, calls in rows:
            print(f"| {label} | {ms:.2f} | {100 * ms / rows[0][1]:.0f} % | {calls:.2f} |")
        return 0
    if argv[:1] == ["render"]:  # the docs block again from bench/dkt_dynamics.json
        write_block(json.loads(JSON.read_text()))
        return 0
    if argv[:1] == ["compare"]:
        data = compare(argv[1], argv[2], int(argv[3]) if len(argv) > 3 else 100, int(argv[4]) if len(argv) > 4 else 2)
        JSON.write_text(json.dumps(data, indent=1) + "\n")
        write_block(data)
        print(block(data))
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
