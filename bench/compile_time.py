"""First-call cost of the compiled kernels: compiling (a fresh install) and loading the cache.

``python bench/compile_time.py [--only ancf-tp,dkt]`` runs, in fresh processes with an empty Numba
cache folder (``NUMBA_CACHE_DIR``, so the install's own cache is left alone), the first kernel call
of each compiled element (the DKT: its stiffness and inertia kernels) twice: the first compiles
and writes the cache, the second loads it. Prints JSON rows (wall seconds of the first call, and
of ``import flexplate`` for scale).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

import _common

PROBE_ANCF = """
import time
t0 = time.perf_counter()
import numpy as np
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads
from flexplate.elements.ancf.thin import ANCFThinPlate
t1 = time.perf_counter()
el = ANCFThinPlate(rectangle_quads(2), Section(Material(1.0, 0.3, 1.0), 0.01))
el._kernel(el.initial_coordinates())
el._kernel(el.initial_coordinates(), want_tangent=False)
print(t1 - t0, time.perf_counter() - t1)
"""

# the DKT's kernels: stiffness (energy, force, tangent) and inertia (mass, convective, gravity)
PROBE_DKT = """
import os
import time
t0 = time.perf_counter()
import numpy as np
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.elements.dkt.spacar import DKTSpacar
t1 = time.perf_counter()
os.environ["FLEXPLATE_KERNELS"] = "compiled"
el = DKTSpacar(rectangle_triangles(2), Section(Material(1.0, 0.3, 1.0), 0.01))
q = el.initial_coordinates()
el.force_and_tangent(q)
el.internal_force(q)
el.mass(q)
el.convective_force(q, q)
el.convective_tangent(q, q)
el.gravity_force(q, (0.0, 0.0, -1.0))
print(t1 - t0, time.perf_counter() - t1)
"""

PROBES = {"ancf-tp": PROBE_ANCF, "dkt": PROBE_DKT}


def main() -> int:
    names = sys.argv[sys.argv.index("--only") + 1].split(",") if "--only" in sys.argv else list(PROBES)
    unknown = [e for e in names if e not in PROBES]
    if unknown:
        sys.exit(f"--only: unknown element {unknown[0]!r}; allowed: {', '.join(PROBES)}")
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(_common.ROOT / "src")}
            for what in ("compile (empty cache)", "load (cached)"):
                out = subprocess.run([sys.executable, "-c", PROBES[name]], capture_output=True, text=True, env=env,
                                     check=True)
                imp, first = map(float, out.stdout.split())
                rows.append({"element": name, "first call": what, "import_s": imp, "first_call_s": first})
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
