"""The flying plate (flexplate.examples.flying) with the DKT (dkt-batoz, 4 x 4 diamond cells) by
the energy-conserving scheme and by undamped generalized-alpha: the drifts of energy and momenta,
CPU seconds, the angular momentum's drift at dt / 2 (its order), and their plot.

    python bench/flying_dkt.py [--json bench/flying_dkt.json] [--docs]

Writes docs/img/flying_dkt.png and the JSON; ``--docs`` renders the block
docs/dynamics.md#flying-dkt from the JSON (a test, tests/test_energy_conserving.py, compares
them).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

ELEMENT, MESH, T_END, DT, TOL = "dkt-batoz", 4, 2.0, 0.01, 1e-11


def drifts(res) -> dict:
    """The largest relative departures of energy, linear and angular momentum from their start."""
    E, P, L = res.energy, np.array(res.momentum), np.array(res.angular_momentum)
    return {"energy_drift": float(np.abs(E - E[0]).max() / E[0]),
            "linear_momentum_drift": float(np.linalg.norm(P - P[0], axis=1).max() / np.linalg.norm(P[0])),
            "angular_momentum_drift": float(np.linalg.norm(L - L[0], axis=1).max() / np.linalg.norm(L[0]))}


def run(scheme: str, dt: float = DT, t_end: float = T_END, element: str = ELEMENT, mesh: int = MESH):
    """``(result, cpu seconds)`` of the thrown plate by ``scheme`` (generalized-alpha: rho_inf = 1)."""
    from flexplate.analysis.dynamic import DynamicSettings, integrate
    from flexplate.examples.flying import _thrown

    model, v0 = _thrown(element, mesh)
    s = DynamicSettings(dt=dt, t_end=t_end, scheme=scheme, rho_inf=1.0, tol=TOL, energy_step_tol=1.0)
    t0 = time.process_time()
    res = integrate(model, s, v0=v0)
    return res, time.process_time() - t0


def measure() -> dict:
    rows, series = [], {}
    for scheme, dt in (("energy-conserving", DT), ("generalized-alpha", DT), ("energy-conserving", DT / 2),
                       ("generalized-alpha", DT / 2)):
        res, cpu = run(scheme, dt)
        rows.append({"scheme": scheme, "dt": dt, "steps": len(res.t) - 1, "cpu_seconds": round(cpu, 2),
                     "strain_over_kinetic": float(max(res.strain) / res.kinetic[0]), **drifts(res)})
        if dt == DT:
            series[scheme] = {"t": list(res.t), "energy": res.energy.tolist(),
                              "angular_momentum": np.array(res.angular_momentum).tolist()}
    import datetime

    import _common

    return {"element": ELEMENT, "mesh": MESH, "t_end": T_END, "tol": TOL, "rows": rows, "series": series,
            "machine": next((ln.split(":", 1)[1].strip() for ln in _common.machine().splitlines()
                             if ln.startswith("- CPU")), "?") + " (shared)", "date": datetime.date.today().isoformat(),
            "command": "python bench/flying_dkt.py"}


def table(data: dict) -> str:
    lines = [f"| scheme ({data['element']}, t = 0..{data['t_end']:g} s) | dt [s] | energy drift | "
             "linear momentum drift | angular momentum drift | CPU s |", "|---|---:|---:|---:|---:|---:|"]
    for r in data["rows"]:
        name = r["scheme"] + (", rho_inf = 1" if r["scheme"] == "generalized-alpha" else "")
        lines.append(f"| {name} | {r['dt']:g} | {r['energy_drift']:.1e} | {r['linear_momentum_drift']:.1e} | "
                     f"{r['angular_momentum_drift']:.1e} | {r['cpu_seconds']:.1f} |")
    rows = {(r["scheme"], r["dt"]): r for r in data["rows"]}
    dt = min(k[1] for k in rows)
    ec, ga, half = rows[("energy-conserving", 2 * dt)], rows[("generalized-alpha", 2 * dt)], rows[("energy-conserving", dt)]
    lines += ["", f"At dt = {2 * dt:g} s generalized-alpha's energy drift is {ga['energy_drift'] / ec['energy_drift']:.1e} "
              f"times the energy-conserving scheme's; halving dt divides the latter's angular momentum drift by "
              f"{ec['angular_momentum_drift'] / half['angular_momentum_drift']:.1f} (O(dt^2): 4); its CPU time is "
              f"{ec['cpu_seconds'] / ga['cpu_seconds']:.1f} times generalized-alpha's. The largest strain energy is "
              f"{100 * ec['strain_over_kinetic']:.0f} % of the initial kinetic energy. CPU seconds on "
              f"{data.get('machine', '?')}, {data.get('date', '?')}."]
    return "\n".join(lines)


def plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    for scheme, s in data["series"].items():
        t, E, L = np.array(s["t"]), np.array(s["energy"]), np.array(s["angular_momentum"])
        label = scheme + (", rho_inf = 1" if scheme == "generalized-alpha" else "")
        ax[0].plot(t, E / E[0] - 1, label=label)
        ax[1].plot(t, np.linalg.norm(L - L[0], axis=1) / np.linalg.norm(L[0]), label=label)
    ax[0].set(xlabel="t [s]", ylabel="E / E0 - 1", title=f"energy ({data['element']}, dt = {DT:g} s)")
    ax[1].set(xlabel="t [s]", ylabel="|L - L0| / |L0|", title="angular momentum")
    ax[0].legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=str(ROOT / "bench" / "flying_dkt.json"))
    ap.add_argument("--docs", action="store_true", help="render docs/dynamics.md#flying-dkt from --json")
    args = ap.parse_args(argv)
    if not args.docs:
        data = measure()
        plot(data, ROOT / "docs" / "img" / "flying_dkt.png")
    import _common

    return _common.publish(args.json, None if args.docs else data, "dynamics.md", "flying-dkt", table)


if __name__ == "__main__":
    sys.exit(main())
