"""Issue 21: the DKT's energy-conserving scheme with rigid bodies and joints, against
generalized-alpha (rho_inf = 1).

    python bench/ec_joints.py [--json bench/ec_joints.json] [--docs]

Two systems of a DKT strip (dkt-batoz, 1 x 0.1 x 0.01 m, 6 triangles) and one rigid body:

* ``hub``: the strip welded (``Fixed`` at its two root nodes: their triads' rows are nonlinear in
  the rotation vectors) to a hub on a ``Revolute`` joint about z through its centre, turning at
  2 rad/s, under gravity along -z: the strip sags and swings; no moment about the joint's axis.
* ``thrown``: the strip welded to a free body, no ground and no loads, thrown tumbling.
* ``spin-up``: examples/multibody/hub.toml with dkt-spacar on 6 x 1 cells to 4 s: the hub's
  spin prescribed (spun up to 3 rad/s in 3 s), a dead tip load; the prescribed motion's work and
  the load's enter the balance.

Recorded over ``T_END``: the largest energy error ``max |E - E0 - W| / scale`` (``W`` the work
of the loads and the prescribed motion; gravity is in the potential, the joints' reactions do
no work), the drift of the linear
momentum (thrown) or of the angular momentum about the joint's axis (hub), the joints' largest
residual at the end, Newton iterations and CPU seconds. docs/dynamics.md renders the table
(block ``ec-joints``); tests/test_energy_conserving_joints.py builds its systems from here.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from flexplate.analysis.dynamic import DynamicSettings, integrate  # noqa: E402
from flexplate.material import Material, Section  # noqa: E402
from flexplate.mesh import rectangle_triangles  # noqa: E402
from flexplate.model import Model  # noqa: E402
from flexplate.multibody import Multibody, RigidBody  # noqa: E402
from flexplate.multibody.joints import Fixed, Revolute  # noqa: E402
from flexplate.system import rigid_velocity  # noqa: E402

HUB = np.array([-0.1, 0.05, 0.0])
T_END = 2.0
#: (system, dt [s])
CASES = (("hub", 0.02), ("thrown", 0.01))


def _strip(E: float):
    mesh = rectangle_triangles(3, 1, 1.0, 0.1, pattern="/")
    return mesh, Model(mesh, "dkt-batoz", Section(Material(E, 0.0, 1.0), 0.01), "FFFF", "full")


def hub(gravity=(0.0, 0.0, -9.81)):
    """``(Multibody, v0)``: the strip on its hub, turning at 2 rad/s about z."""
    mesh, plate = _strip(1.0e5)
    body = RigidBody(1.0, (0.05, 0.05, 0.1), position=tuple(HUB))
    joints = [Revolute(0, (0, 0, 0), (0, 0, 1))] + [Fixed(int(n), 0) for n in mesh.node_set("x0")]
    mb = Multibody(plate, bodies=[body], joints=joints, gravity=gravity)
    v0 = np.zeros(mb.n)
    v0[: plate.kernel.n_dofs] = rigid_velocity(plate, plate.q0, [0, 0, 2.0], origin=HUB)
    v0[mb.body_slice(0)] = mb.body_motion(0, HUB, np.eye(3), omega=(0, 0, 2.0))[1]
    return mb, v0


def thrown():
    """``(Multibody, v0)``: the strip welded to a free body, both in one rigid tumbling motion."""
    mesh, plate = _strip(1.0e4)
    body = RigidBody(0.2, (0.01, 0.01, 0.02), position=tuple(HUB))
    mb = Multibody(plate, bodies=[body], joints=[Fixed(int(n), 0) for n in mesh.node_set("x0")])
    o, w, vo = np.array([0.4, 0.05, 0.0]), np.array([0.5, 3.0, 1.0]), np.array([0.3, -0.2, 0.1])
    v0 = np.zeros(mb.n)
    v0[: plate.kernel.n_dofs] = rigid_velocity(plate, plate.q0, w, vo, o)
    v0[mb.body_slice(0)] = mb.body_motion(0, HUB, np.eye(3), v=vo + np.cross(w, HUB - o), omega=w)[1]
    return mb, v0


def drift(x, scale) -> float:
    """``max |x - x0| / scale`` of a record (vectors: their largest component)."""
    x = np.asarray(x)
    return float(np.abs(x - x[0]).max() / scale)


def momentum_drift(name: str, res) -> float:
    """The conserved momentum's drift: the linear (thrown), the angular about the joint's axis (hub)."""
    P, L = np.array(res.momentum), np.array(res.angular_momentum)
    if name == "thrown":
        return drift(P, np.linalg.norm(P[0]))
    La = (L - np.cross(HUB, P))[:, 2]
    return drift(La, abs(La[0]))


def _counted(scheme: str):
    """The run's step function wrapped to count its attempts and failures (cut steps)."""
    import flexplate.analysis.dynamic as dyn

    attr = "ec_step" if scheme == "energy-conserving" else "_generalized_alpha_step"
    step, count = getattr(dyn, attr), [0, 0]

    def counted(*args, **kw):
        out = step(*args, **kw)
        count[0] += 1
        count[1] += out is None
        return out

    return dyn, attr, step, counted, count


def run(name: str, scheme: str, dt: float, t_end: float = T_END, tol: float = 1e-9) -> dict:
    mb, v0 = hub() if name == "hub" else thrown()
    extra = {"rho_inf": 1.0} if scheme == "generalized-alpha" else {}
    dyn, attr, step, counted, count = _counted(scheme)
    setattr(dyn, attr, counted)
    t0 = time.process_time()
    try:
        res = integrate(mb, DynamicSettings(dt=dt, t_end=t_end, scheme=scheme, tol=tol, **extra), v0=v0)
    finally:
        setattr(dyn, attr, step)
    cpu = time.process_time() - t0
    return {"system": name, "scheme": scheme, "dt": dt, "steps": len(res.t) - 1, "failed_attempts": count[1],
            "energy_error": drift(np.asarray(res.energy) - np.asarray(res.work), res.energy_scale),
            "momentum_drift": momentum_drift(name, res),
            "strain_max": float(max(res.strain) / res.energy_scale),
            "joints": float(np.abs(mb.constraints(res.q[-1], res.t[-1])[0]).max()),
            "iterations": int(sum(res.iterations)), "cpu_seconds": round(cpu, 1)}


def spin_up(scheme: str, dt: float = 0.02) -> dict:
    """The ``spin-up`` row: examples/multibody/hub.toml run by the model file (its energy record)."""
    import json
    import re
    import tempfile

    from flexplate import modelfile

    text = (ROOT / "examples" / "multibody" / "hub.toml").read_text()
    edits = ((r'^element\s*=.*$', 'element = "dkt-spacar"'), (r"^nx\s*=.*$", "nx = 6"), (r"^t_end\s*=.*$", "t_end = 4.0"),
             (r"^rho_inf\s*=.*$", 'scheme = "energy-conserving"' if scheme == "energy-conserving" else "rho_inf = 1.0"),
             (r"^output\s*=.*$", 'output = ["json"]'), (r"^dt\s*=.*$", f"dt = {dt!r}"))
    for old, new in edits:
        text = re.sub(old, new, text, count=1, flags=re.M)
    dyn, attr, step, counted, count = _counted(scheme)
    setattr(dyn, attr, counted)
    t0 = time.process_time()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            (Path(tmp) / "hub.toml").write_text(text)
            modelfile.run_file(Path(tmp) / "hub.toml", Path(tmp) / "out", quiet=True, echo=lambda s: None)
            doc = json.loads((Path(tmp) / "out" / "hub.json").read_text())
    finally:
        setattr(dyn, attr, step)
    e = doc["energy"]
    return {"system": "spin-up", "scheme": scheme, "dt": doc["settings"]["dt"], "steps": doc["n_steps"],
            "failed_attempts": count[1], "energy_error": e["created_max"], "momentum_drift": None,
            "strain_max": None, "joints": None, "iterations": doc["newton_iterations"]["total"],
            "cpu_seconds": round(time.process_time() - t0, 1)}


def _g(x, fmt: str) -> str:
    return "" if x is None else format(x, fmt)


def table(data: dict) -> str:
    out = ["| system | scheme | dt [s] | steps | energy error E - E0 - W (of its scale) | momentum drift | largest strain "
           "energy (of the scale) | joints' residual | Newton iterations | failed attempts (cut) | CPU s |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in data["rows"]:
        what = {"thrown": " (linear)", "hub": " (L about the axis)"}.get(r["system"], "")
        scheme = r["scheme"] + (", rho_inf = 1" if r["scheme"] == "generalized-alpha" else "")
        out.append(f"| {r['system']} | {scheme} | {r['dt']:g} | {r['steps']} | {r['energy_error']:.2g} | "
                   f"{_g(r['momentum_drift'], '.2g')}{what} | {_g(r['strain_max'], '.2g')} | {_g(r['joints'], '.1g')} | "
                   f"{r['iterations']} | {r['failed_attempts']} | {r['cpu_seconds']:g} |")
    out.append("")
    out.append(f"t = 0..{data['t_end']:g} s (spin-up: 4 s), Newton tolerance 1e-9; `python bench/ec_joints.py`. CPU seconds on "
               f"{data['machine']}, {data['date']}.")
    return "\n".join(out)


def main(argv=None) -> int:
    import _common

    args = _common.parser(__doc__, "ec_joints").parse_args(argv)

    data = None
    if not args.docs:
        schemes = ("energy-conserving", "generalized-alpha")
        rows = [run(name, scheme, dt) for name, dt in CASES for scheme in schemes] + [spin_up(s) for s in schemes] + [
            spin_up("energy-conserving", 0.01)]
        data = {"t_end": T_END, **_common.stamp(), "rows": rows}
    return _common.publish(args.json, data, "dynamics.md", "ec-joints", table)


if __name__ == "__main__":
    sys.exit(main())
