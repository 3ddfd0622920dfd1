"""The search behind docs/reproduction.md#hotint-fd, by hand (not a test; a few minutes on 2 cores).

    python bench/hotint_scan.py scan       # Gauss rule x step x scheme: printed ANCFfp entries of Tables 5-8 matched
    python bench/hotint_scan.py controls   # random steps with the 4x4x2 forward rule: how often they match
    python bench/hotint_scan.py cantilever           # Tables 1, 2 at nu = 0: Gauss rule x step, last increment 0.3
    python bench/hotint_scan.py cantilever-controls  # random steps with 5x5x3: how often they match

Eigenvalues under HOTINT's finite-difference stiffness are computed to first order in the
perturbation, in the subspace of the exact model's lowest modes (Rayleigh-Ritz), so that one
setting costs a fraction of a second. The estimate is good to about 1e-7, so entries that
close to a rounding boundary may count differently from the full solve of
tests/test_hotint_fd.py (Table 6 with numdiffepsi 1e-9: 7 here, 9 there).
"""

from __future__ import annotations

import sys

import numpy as np

from flexplate.analysis.modal import ModalSettings, modal
from flexplate.elements.ancf.full import ANCFFullPlate
from flexplate.elements.base import element_class
from flexplate.material import Material, Section
from flexplate.model import Model
from flexplate.paper import table_column
from flexplate.paper.cases import PAPER_THICKNESS, paper_mesh, tangential_director_fixed
from flexplate.paper.hotint import fd_stiffness
from flexplate.paper.normalization import omega0

FP = element_class("ancf-fp")
SEC = Section(Material(1.0, 0.3, 1.0), PAPER_THICKNESS)
#: (key, mesh, bc, table, column, decimals, classified)
CASES = [(f"T5 {n}x{n}", n, "FFFF", 5, c, 4, False) for c, n in enumerate((1, 2, 4, 8, 16))] + [
    ("T6", 16, "FFFF", 6, 2, 6, True), ("T7", 16, "SSSS", 7, 2, 6, True), ("T8", 16, "CCCC", 8, 2, 6, True)]


def _cases():
    out = {}
    for key, n, bc, table, col, dec, classified in CASES:
        mesh = paper_mesh(FP, n)
        fixed = tangential_director_fixed(mesh) if bc == "SSSS" else ()
        model = Model(mesh, FP, SEC, bc, "transverse", fixed, element_options={"mass_rule": 3})
        res = modal(model, ModalSettings(n_modes=14, kind="transverse" if classified else None))
        out[key] = dict(model=model, omega=res.omega, shapes=res.shapes, printed=np.array(table_column(table, col)),
                        dec=dec, w0=omega0(model), n=n, bc=bc)
    return out


def _matched(case, D):
    A = case["shapes"].T @ (case["model"].assembler.matrix(D) @ case["shapes"])
    lam = np.sort(np.linalg.eigvalsh(0.5 * (A + A.T) + np.diag(case["omega"] ** 2)))[:10]
    om = np.sqrt(lam) / case["w0"]
    return int(np.sum(np.abs(om - case["printed"]) <= 0.5 * 10.0 ** -case["dec"] * (1 + 1e-9)))


def _corrections(cases, ng, nz, numdiffepsi, scheme, els):
    out = {}
    for n in {c["n"] for c in cases.values()}:
        if (ng, nz, n) not in els:
            mesh = paper_mesh(FP, n)
            el = ANCFFullPlate(mesh, SEC, gauss=(ng, nz))
            q = el.initial_coordinates()
            els[ng, nz, n] = (el, el.gather(q), el.tangent(q))
        el, q0, K = els[ng, nz, n]
        out[n] = fd_stiffness(el, q0, numdiffepsi, scheme) - K
    return out


def scan():
    cases = _cases()
    print("exact tangent:", {k: _matched(c, np.zeros((c["model"].mesh.n_cells, 48, 48))) for k, c in cases.items()})
    els = {}
    for ng in (4, 5, 6, 7):
        for nz in (2, 3, 4):
            for eps in (a * 10.0**k for k in range(-9, -13, -1) for a in (1, 2, 5)):
                for scheme in ("forward", "central"):
                    D = _corrections(cases, ng, nz, eps / 1e-2, scheme, els)
                    got = {k: _matched(c, D[c["n"]]) for k, c in cases.items()}
                    free = sum(v for k, v in got.items() if k.startswith(("T5", "T6")))
                    supported = got["T7"] + got["T8"]
                    print(f"{ng}x{ng}x{nz} numdiffepsi {eps / 1e-2:.0e} {scheme:8s} free {free:2d}/60 "
                          f"supported {supported:2d}/20", flush=True)


def controls(n_free=400, n_supported=3000, seed=0):
    cases = _cases()
    rng = np.random.default_rng(seed)
    els = {}
    free, sup = [], []
    for i in range(max(n_free, n_supported)):
        eps = 10 ** rng.uniform(-12, -10)
        D = _corrections(cases, 4, 2, eps / 1e-2, "forward", els)
        if i < n_supported:
            sup.append(_matched(cases["T7"], D[16]) + _matched(cases["T8"], D[16]))
        if i < n_free:
            free.append(sum(_matched(c, D[c["n"]]) for k, c in cases.items() if k.startswith(("T5", "T6"))))
    print(f"random steps, 4x4x2 forward: supported (of 20) max {max(sup)} over {len(sup)}; "
          f"free (of 60) max {max(free)} over {len(free)}")


def _cantilever_matched(numdiffepsi, gauss, last=0.3):
    """Printed nu = 0 ANCFfp entries of Tables 1, 2 matched by HOTINT's static solve (20 at most)."""
    from flexplate.paper import load_tables
    from flexplate.paper.cases import cantilever

    t1, t2 = (load_tables()[k]["data"] for k in ("1", "2"))
    solve = {"numdiffepsi": numdiffepsi, "gauss": gauss, "load_factors": (1.0 - last, 1.0) if last < 1 else (1.0,)}
    hits = 0
    for n in (1, 2, 4, 8, 16):
        m = f"{n}x{n}"
        for load, t in (("moment", t1), ("force", t2)):
            r = cantilever("ancf-fp", n, load, nu=0.0, clamp_free=("x_z",), moment_on="director",
                           phi_from="rotation", shear_factor=5 / 6, hotint_fd=solve)
            hits += sum(abs(round(v, 6) - t[q][m]["ANCFfp_nu0.0"]) < 1e-9 for q, v in (("w", r.w), ("phi", r.phi)))
    return hits


def cantilever_scan():
    for gauss in ((4, 2), (5, 2), (4, 3), (5, 3), (6, 2), (6, 3), (5, 4), (4, 4)):
        for nde in (1e-10, 2e-10, 5e-10, 1e-9, 2e-9, 5e-9, 1e-8):
            print(f"gauss {gauss} numdiffepsi {nde:.0e}: {_cantilever_matched(nde, gauss)} of 20", flush=True)
    for last in (0.2, 0.28, 0.3, 0.32, 0.5, 1.0):
        print(f"5x5x3, 1e-9, last increment {last}: {_cantilever_matched(1e-9, (5, 3), last)} of 20", flush=True)


def cantilever_controls(n=300, seed=7):
    rng = np.random.default_rng(seed)
    counts = np.array([_cantilever_matched(10 ** rng.uniform(-10, -8), (5, 3)) for _ in range(n)])
    print(f"{n} random steps (5x5x3, last increment 0.3): matched", dict(zip(*np.unique(counts, return_counts=True))))


if __name__ == "__main__":
    {"scan": scan, "controls": controls, "cantilever": cantilever_scan,
     "cantilever-controls": cantilever_controls}[sys.argv[1] if len(sys.argv) > 1 else "scan"]()
