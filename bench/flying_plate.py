"""The flying plate (flexplate.examples.flying) by the energy-momentum scheme and by undamped
generalized-alpha: the drifts of energy and momenta, and their plot.

    python bench/flying_plate.py [--json bench/flying_plate.json] [--docs]

Writes docs/img/flying_plate.png (energy and angular momentum against time, both schemes) and
the JSON; ``--docs`` renders docs/dynamics.md#energy-momentum from the JSON (the table a test
compares with it).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))


def measure(mesh: int = 4, t_end: float = 5.0, dt: float = 0.01) -> dict:
    from flexplate.examples.flying import flying_plate

    t0 = time.process_time()
    out = flying_plate(mesh=mesh, t_end=t_end, dt=dt)
    checks = {c["what"].split(" (")[0]: c["measured"] for c in out["checks"]}
    return {"mesh": mesh, "t_end": t_end, "dt": dt, "steps": int(round(t_end / dt)),
            "cpu_seconds_both": round(time.process_time() - t0, 1),
            "energy_momentum": {"energy_drift": checks["energy drift"],
                                "linear_momentum_drift": checks["linear momentum drift"],
                                "angular_momentum_drift": checks["angular momentum drift"],
                                "strain_over_kinetic": checks["largest strain energy / initial kinetic energy"]},
            "generalized_alpha": out["generalized_alpha"], "series": out["series"]}


def table(data: dict) -> str:
    em, ga = data["energy_momentum"], data["generalized_alpha"]
    return "\n".join([
        f"| scheme ({data['steps']} steps of dt = {data['dt']:g} s) | energy drift | angular momentum drift |",
        "|---|---:|---:|",
        f"| energy-momentum (Newton tolerance 1e-11) | {em['energy_drift']:.1e} | {em['angular_momentum_drift']:.1e} |",
        f"| generalized-alpha, rho_inf = 1 | {ga['energy_drift']:.1e} | {ga['angular_momentum_drift']:.1e} |",
    ])


def plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    s = data["series"]
    t, E, L = np.array(s["t"]), np.array(s["energy"]), np.array(s["angular_momentum"])
    tg, Eg = np.array(s["generalized_alpha_t"]), np.array(s["generalized_alpha_energy"])
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    ax[0].plot(t, E / E[0] - 1, label="energy-momentum")
    if len(tg):
        ax[0].plot(tg, Eg / Eg[0] - 1, label="generalized-alpha, rho_inf = 1")
    ax[0].set(xlabel="t [s]", ylabel="E / E0 - 1", title="energy")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, np.linalg.norm(L - L[0], axis=1) / np.linalg.norm(L[0]))
    ax[1].set(xlabel="t [s]", ylabel="|L - L0| / |L0|", title="angular momentum, energy-momentum")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / "flying_plate.json"))
    ap.add_argument("--docs", action="store_true", help="render docs/dynamics.md#energy-momentum from --json")
    args = ap.parse_args(argv)
    if not args.docs:
        data = measure()
        plot(data, ROOT / "docs" / "img" / "flying_plate.png")
    import _common

    return _common.publish(args.json, None if args.docs else data, "dynamics.md", "energy-momentum", table)


if __name__ == "__main__":
    sys.exit(main())
