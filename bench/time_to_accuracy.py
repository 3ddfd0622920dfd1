"""Time to accuracy: the CPU seconds each element needs for mode 10 of a square plate to a
relative frequency error of 1e-4 and 1e-5 (issue 20).

Cases: the clamped (CCCC) and the free (FFFF) unit square, h = 0.01, nu = 0.3, E = rho = 1.
Reference: Rayleigh-Ritz of degree 29 (``flexplate.reference.ritz.ritz_transverse``; it changes by
6e-10 (CCCC) and 1.2e-9 (FFFF) from degree 25). Elements: every flexplate element (``--elements``)
in its transverse sub-problem on the structured meshes of ``Model``'s defaults (triangles: the
default pattern), and scikit-fem's Bogner-Fox-Schmit rectangle (``skfem-bfs``: w, w_x, w_y, w_xy
per node, conforming) and Morley triangle (``skfem-morley``), assembled by scikit-fem with the
Kirchhoff energy ``D [(1 - nu) dd(w):dd(v) + nu tr dd(w) tr dd(v)]``, the clamp as every
boundary coordinate (value, slopes, twist; Morley: values and normal slopes) fixed, and solved by
the same eigensolver as flexplate's modal analysis (shift-invert Lanczos about -0.5 omega_0^2,
``flexplate.solvers.factorize``), so that the elements, not the solvers, are compared.

Each element runs the meshes n x n of ``MESHES`` in turn until mode 10 is within 1e-5 (or a run
exceeds ``--max-seconds`` CPU seconds, or ``--max-dofs`` coordinates, or the error stalls: a
shear-deformable element converges to its own, different, frequency). A run's CPU seconds
(``time.process_time``: all threads of the process) cover the mesh, the assembly and the
eigensolve; modules are loaded and the kernels compiled by a small run before. The time to an
accuracy is that of the first mesh whose error is within it.

    python bench/time_to_accuracy.py [--json bench/time_to_accuracy.json] [--docs]
    python bench/time_to_accuracy.py --elements ancf-tp48 skfem-bfs --cases CCCC   (a subset)
    python bench/time_to_accuracy.py --elements dkt-batoz --merge   (these studies anew in the JSON)

``--docs`` writes the table into docs/performance.md (section time-to-accuracy) from the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import ROOT, machine, table, write_section  # noqa: E402

from flexplate.analysis.modal import ModalSettings, modal  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.mesh import rectangle_quads, rectangle_triangles  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.reference.ritz import ritz_transverse  # noqa: E402

E, NU, RHO, H = 1.0, 0.3, 1.0, 0.01
SECTION = Section(Material(E, NU, RHO), H)
MODE = 10
TARGETS = (1e-4, 1e-5)
CASES = ("CCCC", "FFFF")
MESHES = (4, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128, 160, 192, 256, 320, 384, 448, 512)
FLEXPLATE = ("dkt-spacar", "dkt-batoz", "ancf-tp", "ancf-tp48", "ancf-fp", "ancf-fp-nl")
SKFEM = ("skfem-bfs", "skfem-morley")
DEFAULT_JSON = ROOT / "bench" / "time_to_accuracy.json"


def reference(bc: str) -> np.ndarray:
    """The first ``MODE`` elastic frequencies [rad/s] of the unit square (Ritz, degree 29)."""
    return ritz_transverse(bc, n_modes=MODE, degree=29).omega(E, NU, RHO, H, 1.0)


def _omega_ref() -> float:
    return np.pi**2 * np.sqrt(SECTION.D / (RHO * H))


def flexplate_run(element: str, bc: str, n: int, assemble_only: bool = False) -> tuple[np.ndarray, int]:
    """The elastic frequencies of flexplate's ``element`` on the n x n mesh, and the free coordinates
    (``assemble_only``: the reduced K and M only, no frequencies)."""
    from flexplate.elements.base import element_class

    quad = element_class(element).cell_type == "quad"
    mesh = rectangle_quads(n) if quad else rectangle_triangles(n)
    model = Model(mesh, element, SECTION, bc, "transverse")
    if assemble_only:
        model.reduced_matrices()
        return np.zeros(0), model.n_free
    return np.asarray(modal(model, ModalSettings(n_modes=MODE, kind="transverse")).omega), model.n_free


def skfem_run(element: str, bc: str, n: int, assemble_only: bool = False) -> tuple[np.ndarray, int]:
    """The elastic frequencies of scikit-fem's BFS rectangle or Morley triangle, n x n cells, by
    the eigensolver of flexplate's modal analysis (its Jacobi scaling, shift, factorization,
    Lanczos vectors and tolerance)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    import skfem
    from skfem.helpers import dd, ddot, trace

    from flexplate.solvers import as_operator, factorize

    x = np.linspace(0.0, 1.0, n + 1)
    if element == "skfem-bfs":
        mesh, elem = skfem.MeshQuad.init_tensor(x, x), skfem.ElementQuadBFS()
    else:
        mesh, elem = skfem.MeshTri.init_tensor(x, x), skfem.ElementTriMorley()
    basis = skfem.Basis(mesh, elem)
    D = SECTION.D

    @skfem.BilinearForm
    def bending(u, v, _):
        return D * ((1.0 - NU) * ddot(dd(u), dd(v)) + NU * trace(dd(u)) * trace(dd(v)))

    @skfem.BilinearForm
    def inertia(u, v, _):
        return RHO * H * u * v

    K, M = bending.assemble(basis), inertia.assemble(basis)
    if bc == "CCCC":
        free = np.setdiff1d(np.arange(basis.N), basis.get_dofs().all())
        K, M = K[free][:, free], M[free][:, free]
    if assemble_only:
        return np.zeros(0), K.shape[0]
    w0 = _omega_ref()
    sigma = -0.5 * w0**2
    rigid = 3 if bc == "FFFF" else 0
    nev = MODE + rigid + 3  # as flexplate's modal analysis: three more Lanczos vectors, the shapes too
    d = np.abs(K.diagonal() - sigma * M.diagonal())
    S = sp.diags(1.0 / np.sqrt(np.where(d > 0, d, 1.0)))
    K, M = (S @ K @ S).tocsr(), (S @ M @ S).tocsr()
    solve = factorize((K - sigma * M).tocsc(), "auto")
    lam, _ = spla.eigsh(K, k=nev, M=M, sigma=sigma, which="LM", OPinv=as_operator(solve, K.shape[0]), tol=0)
    lam = np.sort(lam)[rigid:rigid + MODE]
    return np.sqrt(np.maximum(lam, 0.0)), K.shape[0]


def run(element: str, bc: str, n: int, assemble_only: bool = False) -> tuple[np.ndarray, int]:
    return (skfem_run if element.startswith("skfem") else flexplate_run)(element, bc, n, assemble_only)


#: runs shorter than this many CPU seconds are repeated (``REPEATS`` times, the least counts)
SHORT = 3.0
REPEATS = 5


def cpu_seconds(element: str, bc: str, n: int, assemble_only: bool = False):
    """``(seconds, omega, dofs)``: the least CPU seconds of up to ``REPEATS`` runs (one if long)."""
    best, out = np.inf, None
    for _ in range(REPEATS):
        t0 = time.process_time()
        out = run(element, bc, n, assemble_only)
        best = min(best, time.process_time() - t0)
        if best > SHORT:
            break
    return best, out[0], out[1]


def timed(element: str, bc: str, n: int) -> dict:
    t, omega, dofs = cpu_seconds(element, bc, n)
    return {"n": n, "dofs": int(dofs), "cpu_s": t, "omega": omega.tolist()}


def study(element: str, bc: str, ref: np.ndarray, max_seconds: float, max_dofs: int) -> dict:
    """The meshes of ``MESHES`` in turn until mode 10 is within the last target (or a cap)."""
    run(element, bc, 4)  # modules loaded, kernels compiled
    runs, stop = [], "reached"
    for n in MESHES:
        nodes = (n + 1) ** 2
        if nodes * 4 > max_dofs:
            stop = f"mesh {n} x {n} beyond --max-dofs {max_dofs}"
            break
        r = timed(element, bc, n)
        r["error"] = float(abs(r["omega"][MODE - 1] / ref[MODE - 1] - 1.0))
        runs.append(r)
        print(f"  {element} {bc} n = {n}: error {r['error']:.3g}, {r['cpu_s']:.2f} CPU s, {r['dofs']} dofs",
              flush=True)
        if len(runs) >= 2 and max(runs[-1]["error"], runs[-2]["error"]) <= TARGETS[-1]:
            break  # two meshes in a row within the last target: no error passing through zero
        last, before = [x["error"] for x in runs[-3:]], [x["error"] for x in runs[-6:-3]]
        if len(runs) >= 6 and n >= 64 and min(last) > 0.8 * sorted(before)[1]:
            # three refinements without progress on the median (an error passing through zero has
            # one small value, which does not stop the study)
            stop = f"the error stalls at {r['error']:.2g} (another limit model)"
            break
        if r["cpu_s"] > max_seconds:
            stop = f"a run took more than --max-seconds {max_seconds:g}"
            break
    else:
        stop = "the largest mesh"
    rec = {"element": element, "bc": bc, "runs": runs, "reached": {}, "stop": stop}
    return settle(rec)


def first_within(runs: list[dict], target: float) -> dict | None:
    """The first run from which on every run of the sequence is within ``target`` (an error that
    passes through zero on its way does not count)."""
    for k, r in enumerate(runs):
        if all(x["error"] <= target for x in runs[k:]):
            return r
    return None


def settle(rec: dict) -> dict:
    """``rec["reached"]`` from its runs (``first_within``), with the assembly's CPU seconds of each
    reached mesh (measured unless known for that mesh)."""
    for target in TARGETS:
        key = f"{target:g}"
        hit = first_within(rec["runs"], target)
        old = rec["reached"].get(key)
        if hit is None:
            rec["reached"][key] = None
        elif old is None or old["n"] != hit["n"]:
            rec["reached"][key] = {"n": hit["n"], "cpu_s": hit["cpu_s"], "dofs": hit["dofs"], "assembly_cpu_s":
                                   cpu_seconds(rec["element"], rec["bc"], hit["n"], assemble_only=True)[0]}
    if all(v is not None for v in rec["reached"].values()):
        rec["stop"] = "reached"
    return rec


def render(data: dict) -> str:
    """The docs/performance.md section from the JSON."""
    rows = []
    for bc in data["cases"]:
        for rec in [r for r in data["studies"] if r["bc"] == bc]:
            cells = []
            for target in TARGETS:
                hit = rec["reached"][f"{target:g}"]
                cells.append("not reached" if hit is None else
                             f"{hit['cpu_s']:.3g} s ({hit['n']} x {hit['n']}, {hit['dofs']} dofs; "
                             f"assembly {hit['assembly_cpu_s']:.2g} s)")
            last = rec["runs"][-1]
            note = "" if rec["stop"] == "reached" else f"{rec['stop']}; at {last['n']} x {last['n']}: {last['error']:.2g}"
            rows.append([bc, rec["element"], *cells, note])
    body = [
        "## Time to accuracy (issue 20)",
        "",
        f"CPU seconds (model, assembly and eigensolve) for mode {MODE} of the unit square (h = 0.01, nu = 0.3) "
        "to a relative frequency error of 1e-4 and 1e-5 against Rayleigh-Ritz of degree 29, each element on "
        "n x n structured meshes (triangles: the default pattern) in its transverse sub-problem; scikit-fem's "
        "elements assembled by scikit-fem and solved by the same shift-invert Lanczos (Jacobi scaling, shift, "
        "factorization, Lanczos vectors and tolerance of flexplate's modal analysis). The first mesh of the "
        "sequence from which on every mesh is within the target counts (a study stops after two in a row "
        "within 1e-5); runs under 3 s: the least of five. \"assembly\": the CPU seconds of "
        "the same run without the eigensolve (mesh, model, reduced K and M).",
        "",
        table(["case", "element", "to 1e-4", "to 1e-5", "note"], rows),
        "",
    ]
    ratios = []
    for bc in data["cases"]:
        by = {r["element"]: r["reached"]["1e-05"] for r in data["studies"] if r["bc"] == bc}
        if by.get("ancf-tp48") and by.get("skfem-bfs"):
            ratios.append(f"{bc} {by['skfem-bfs']['cpu_s'] / by['ancf-tp48']['cpu_s']:.1f}x")
    if ratios:
        body += [f"ancf-tp48 against scikit-fem's BFS to 1e-5 (BFS's CPU seconds over ancf-tp48's): {', '.join(ratios)}.",
                 ""]
    body += [data["machine"], f"- command: `{data['command']}`"]
    return "\n".join(body)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--elements", nargs="+", default=list(FLEXPLATE + SKFEM))
    p.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    p.add_argument("--max-seconds", type=float, default=150.0)
    p.add_argument("--max-dofs", type=int, default=2_000_000)
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    p.add_argument("--docs", action="store_true", help="only render docs/performance.md from the JSON")
    p.add_argument("--merge", action="store_true",
                   help="replace the studies of --elements and --cases in the JSON, settle the others again")
    args = p.parse_args(argv)
    if args.docs:
        write_section("time-to-accuracy", render(json.loads(args.json.read_text())))
        return 0
    studies = []
    for bc in args.cases:
        ref = reference(bc)
        for element in args.elements:
            studies.append(study(element, bc, ref, args.max_seconds, args.max_dofs))
    command = "python bench/time_to_accuracy.py " + " ".join(argv or sys.argv[1:])
    if args.merge:
        data = json.loads(args.json.read_text())
        new = {(s["element"], s["bc"]): s for s in studies}
        data["studies"] = [new.pop((s["element"], s["bc"]), None) or settle(s) for s in data["studies"]]
        data["studies"] += list(new.values())
        data["command"] += f"`, then `{command}"
        data["machine"] = machine()
        args.json.write_text(json.dumps(data, indent=1) + "\n")
        print(render(data))
        return 0
    data = {"machine": machine(), "command": command,
            "cases": args.cases, "mode": MODE, "targets": list(TARGETS),
            "reference": {bc: reference(bc).tolist() for bc in args.cases}, "studies": studies}
    args.json.write_text(json.dumps(data, indent=1) + "\n")
    print(render(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())
