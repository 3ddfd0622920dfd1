"""One modal analysis, timed: ``python bench/modal_case.py ELEMENT BC N [SOLVER]``; prints JSON."""

import json
import sys
import time

import _common  # noqa: F401  (puts src/ on the path)
from _common import peak_rss_mb


def main(element, bc, n, solver="auto", modes=10):
    from flexplate.analysis.modal import ModalSettings, modal
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads, rectangle_triangles
    from flexplate.model import Model

    t0, c0 = time.perf_counter(), time.process_time()
    mesh = rectangle_triangles(n, pattern="/") if element.startswith("dkt") else rectangle_quads(n)
    model = Model(mesh, element, Section(Material(1.0, 0.3, 1.0), 0.01), bc)
    t_mesh = time.perf_counter() - t0
    r = modal(model, ModalSettings(n_modes=modes, kind="transverse", solver=solver))
    out = {"element": element, "bc": bc, "n": n, "dofs": model.n_free, "mesh": t_mesh,
           "wall": time.perf_counter() - t0, "cpu_total": time.process_time() - c0,
           "rss_mb": peak_rss_mb(), "Omega": [float(x) / model.section.bending_frequency(1.0) for x in r.omega]}
    out.update({k: v for k, v in r.timings.items()})
    print(json.dumps(out))


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], a[1], int(a[2]), *(a[3:4] or ["auto"]))
