"""One peer modal analysis, timed: ``python bench/peer_case.py PEER BC N``; prints JSON.

PEER: ``skfem-morley``, ``skfem-bfs`` (scikit-fem's own pipeline: assemble,
``condense``, ``solver_eigen_scipy_sym`` shift-invert) or ``exudyn-ancf``
(Exudyn's ShellMesh + ObjectANCFThinPlate, ``ComputeODE2Eigenvalues``, sparse).
Plate 1 x 1, E = 1, nu = 0.3, rho = 1, h = 0.01; Omega = omega / omega_0.
"""

import json
import sys
import time

import numpy as np
from _common import peak_rss_mb

E, NU, RHO, H = 1.0, 0.3, 1.0, 0.01
D = E * H**3 / (12 * (1 - NU**2))
OMEGA0 = np.pi**2 * np.sqrt(D / (RHO * H))


def skfem_case(kind, bc, n, modes=10):
    import skfem as fem
    from skfem.helpers import dd, ddot, trace

    t0 = time.perf_counter()
    x = np.linspace(0, 1, n + 1)
    if kind == "morley":
        mesh, el = fem.MeshTri.init_tensor(x, x), fem.ElementTriMorley()
    else:
        mesh, el = fem.MeshQuad.init_tensor(x, x), fem.ElementQuadBFS()
    basis = fem.Basis(mesh, el)

    @fem.BilinearForm
    def bending(u, v, w):
        return D * ((1 - NU) * ddot(dd(u), dd(v)) + NU * trace(dd(u)) * trace(dd(v)))

    @fem.BilinearForm
    def mass(u, v, w):
        return RHO * H * u * v

    K, M = bending.assemble(basis), mass.assemble(basis)
    t_asm = time.perf_counter() - t0
    rigid = 3 if bc == "FFFF" else 0
    k = modes + rigid
    sigma = -0.5 * OMEGA0**2
    t1 = time.perf_counter()
    if bc == "CCCC":
        lam, _ = fem.solve(*fem.condense(K, M, D=basis.get_dofs()), solver=fem.solver_eigen_scipy_sym(k=k, sigma=sigma))
    else:
        lam, _ = fem.solve(K, M, solver=fem.solver_eigen_scipy_sym(k=k, sigma=sigma))
    t_eig = time.perf_counter() - t1
    om = np.sort(np.sqrt(np.abs(lam))) / OMEGA0
    return {"dofs": int(K.shape[0] - (len(basis.get_dofs()) if bc == "CCCC" else 0)), "assembly": t_asm,
            "eigensolve": t_eig, "Omega": [float(v) for v in om[rigid:rigid + modes]]}


def exudyn_case(bc, n, modes=10):
    import exudyn as exu
    from exudyn.shells import ShellMesh

    t0 = time.perf_counter()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    sm = ShellMesh(vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], numberOfElementsX=n, numberOfElementsY=n,
                   youngsModulus=E, poissonsRatio=NU, density=RHO, thickness=H)
    sm.CreateANCFThinPlateElements(mbs)
    mbs.Assemble()
    t_asm = time.perf_counter() - t0
    rigid = 6 if bc == "FFFF" else 0
    cons = [] if bc == "FFFF" else [9 * k + j for k in sm.boundaryNodeNumbers["all"] for j in range(9)]
    t1 = time.perf_counter()
    ev, _ = mbs.ComputeODE2Eigenvalues(useSparseSolver=True, numberOfEigenvalues=modes + rigid,
                                       constrainedCoordinates=cons)
    t_eig = time.perf_counter() - t1
    om = np.sort(np.sqrt(np.abs(ev))) / OMEGA0
    return {"dofs": int(9 * (n + 1) ** 2 - len(cons)), "assembly": t_asm, "eigensolve": t_eig,
            "Omega": [float(v) for v in om[rigid:rigid + modes]]}


if __name__ == "__main__":
    peer, bc, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    t0, c0 = time.perf_counter(), time.process_time()
    out = exudyn_case(bc, n) if peer == "exudyn-ancf" else skfem_case(peer.split("-")[1], bc, n)
    out.update({"element": peer, "bc": bc, "n": n, "wall": time.perf_counter() - t0,
                "cpu_total": time.process_time() - c0, "rss_mb": peak_rss_mb()})
    print(json.dumps(out))
