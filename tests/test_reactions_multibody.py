"""Reactions of files with rigid bodies and joints in the same tables as the plate's supports:
the joints' forces, the drives of prescribed bodies, at rest and in motion (``reactions`` of the
JSON, ``<name>_reactions.csv``), against statics and Newton's second law."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from test_modelfile_multibody import ANCF_ALL, D_BOB, HUB, M_BOB, NAMES, STRIP, G, _pendulum_text

from flexplate.cli import main


def _run(model, out):
    return main(["run", str(model), "--out", str(out), "--quiet"])


def _rows(path, name):
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r["node_set"] == name]


def _vec(d, key="force"):
    return np.array(d[key], float)


@pytest.mark.parametrize("element", ["ancf-tp", "dkt-spacar"])
def test_held_hub_drive_and_weld_balance_the_weights(tmp_path, element):
    """A strip welded along x0 to a held (prescribed) hub under gravity g = 0.6: the weld holds the
    strip's weight W = rho h A g (its force on the hub is -W e_z), the hub's drive holds both weights,
    W + m_hub g, in the nonlinear sag and in the linear static; in the linear static the drive's
    moment about the hub's centre balances the weld's, 0.6 W about y (the strip's centroid is 0.6 m
    from the hub's centre). Every state of the path is in the CSV."""
    pattern, _ = NAMES[element]
    blocks = ('\n[[analysis]]\ntype = "nonlinear_static"\nname = "sag"\nn_steps = 3\ngravity = [0.0, 0.0, -0.6]\n'
              'output = ["json", "csv"]\n'
              '\n[[analysis]]\ntype = "static"\nname = "linear"\ngravity = [0.0, 0.0, -0.6]\n')
    f = tmp_path / "welded.toml"
    f.write_text(STRIP.format(how="welded to a hub", element=element, pattern=pattern) + HUB + blocks)
    assert _run(f, tmp_path / "out") == 0
    W, Wh = 0.6 * 1.0 * 0.01 * 0.1, 0.6 * 1.0
    for name in ("sag", "linear"):
        doc = json.loads((tmp_path / "out" / f"{name}.json").read_text())
        r = doc["reactions"]
        np.testing.assert_allclose(_vec(r["joint[0]"]), [0.0, 0.0, -W], rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(_vec(r["joint[0]"]), doc["joints"]["reactions"][0]["force"], rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(_vec(r["body 'hub'"]), [0.0, 0.0, W + Wh], rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(_vec(r["body 'hub'"], "about"), [-0.1, 0.05, 0.0], atol=1e-14)
        assert "all" not in r  # the strip has no support of its own
    lin = json.loads((tmp_path / "out" / "linear.json").read_text())["reactions"]
    np.testing.assert_allclose(_vec(lin["joint[0]"], "moment"), [0.0, 0.6 * W, 0.0], rtol=1e-10, atol=1e-10 * W)
    np.testing.assert_allclose(_vec(lin["body 'hub'"], "moment"), [0.0, -0.6 * W, 0.0], rtol=1e-10, atol=1e-10 * W)
    sag = _rows(tmp_path / "out" / "sag_reactions.csv", "body 'hub'")
    assert [float(x["load_factor"]) for x in sag] == pytest.approx([0.0, 1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose([float(x["Fz"]) for x in sag], np.array([0.0, 1 / 3, 2 / 3, 1.0]) * (W + Wh),
                               rtol=1e-10, atol=1e-14)


def test_plate_supports_and_a_joint_share_a_load(tmp_path):
    """A strip clamped along x0 (eliminated coordinates) whose tip carries a welded bar under
    gravity: the clamp holds the strip's weight and the bar's, the weld the bar's weight (its force
    on the bar +m_bar g e_z, no moment about the bar's centre of mass, which sits on the tip's
    line); the clamp's moment about its centroid is the weights times their arms."""
    text = STRIP.format(how="clamped, a bar welded to its tip", element="ancf-tp", pattern="") + f"""
[boundary]
x0 = {ANCF_ALL}

[[rigid_body]]
name = "bar"
mass = 0.02
inertia = [1.0e-5, 1.0e-5, 1.0e-5]
position = [1.0, 0.05, 0.0]

[[joint]]
type = "fixed"
node_set = "x1"
body = "bar"

[[analysis]]
type = "static"
name = "linear"
gravity = [0.0, 0.0, -9.81]
output = ["json", "csv", "vtu"]
"""
    f = tmp_path / "tip.toml"
    f.write_text(text)
    assert _run(f, tmp_path / "out") == 0
    r = json.loads((tmp_path / "out" / "linear.json").read_text())["reactions"]
    W, Wb = 9.81 * 1.0 * 0.01 * 0.1, 9.81 * 0.02
    np.testing.assert_allclose(_vec(r["joint[0]"]), [0.0, 0.0, Wb], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(_vec(r["joint[0]"], "moment"), 0.0, atol=1e-12 * Wb)
    np.testing.assert_allclose(_vec(r["x0"]), [0.0, 0.0, W + Wb], rtol=1e-10, atol=1e-14)
    # about the clamp's centroid (0, 0.05, 0): the strip's weight at x = 0.5, the bar's at x = 1
    np.testing.assert_allclose(_vec(r["x0"], "moment"), [0.0, -(0.5 * W + 1.0 * Wb), 0.0], rtol=1e-9,
                               atol=1e-12 * Wb)
    rows = _rows(tmp_path / "out" / "linear_reactions.csv", "joint[0]")
    assert len(rows) == 1 and float(rows[0]["Fz"]) == pytest.approx(Wb, rel=1e-10)
    # the bar's own file: welded to the tip, it moves with the tip edge's midpoint and turns with it
    import meshio

    bar, plate = meshio.read(tmp_path / "out" / "linear_bodies.vtu"), meshio.read(tmp_path / "out" / "linear.vtu")
    tip = np.isclose(plate.points[:, 0], 1.0)
    uz = plate.point_data["displacement"][tip, 2].mean()
    assert uz < -1e-3
    np.testing.assert_allclose(bar.point_data["displacement"][0], [0.0, 0.0, uz], atol=1e-9 * abs(uz))
    assert bar.point_data["rotation"][0][1] > 0.5 * abs(uz)  # the tip's slope: dw/dx ~ 1.3 w / L
    # the plate's resultants as in a plate-only file: the root moment per unit width carries the
    # clamp's moment: at the first cells' centroids (1/8 from the clamp) the moment of the weights
    # beyond them, (W (l - x)^2 / (2 l) + Wb (l - x)) / b
    M = plate.cell_data["bending_moment"][0][:, 0]
    xc = plate.points[plate.cells_dict["quad"]][:, :, 0].mean(axis=1)
    root = xc < 0.25
    x = xc[root].mean()
    expected = -(W * (1 - x) ** 2 / 2 + Wb * (1 - x)) / 0.1  # hogging: curved away from the normal
    assert abs(M[root].mean() - expected) < 1e-3 * abs(expected), (M[root].mean(), expected)  # measured 1.5e-4
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["analyses"][0]
    assert summary["reactions"]["x0"]["force"][2] == pytest.approx(W + Wb, rel=1e-10)
    assert "von_mises_top" in summary["extremes"]


def test_swinging_pendulums_joint_force_is_its_rate_of_momentum_minus_its_weight(tmp_path):
    """A rigid body on a spherical joint, released 0.5 rad from hanging: at every saved state the
    joint's force on the body is m dv/dt - m g (Newton's second law; the body's momentum from the
    CSV by central differences). They differ by the integrator's O(dt) relation of velocities and
    accelerations at rho_inf = 0.8 and the difference's O(dt^2): measured 2.0e-3 and 1.0e-3 of m g
    at dt = 10 and 5 ms, while the force swings by more than 0.2 m g. The moment about the body's
    centre of mass is that of the force at the pivot, D_BOB along the body's axis d3."""
    errs = []
    for dt in (0.01, 0.005):
        blocks = (f'\n[[analysis]]\ntype = "dynamic"\nname = "swing"\ndt = {dt}\nt_end = 0.4\nrho_inf = 0.8\n'
                  'gravity = [0.0, 0.0, -9.81]\noutput = ["json", "csv"]\n')
        f = tmp_path / f"p{dt}.toml"
        f.write_text(_pendulum_text((0.5, 0.0, 0.0), blocks=blocks))
        out = tmp_path / str(dt)
        assert _run(f, out) == 0
        with open(out / "swing.csv") as fh:
            hist = list(csv.DictReader(fh))
        t = np.array([float(x["t"]) for x in hist])
        p = np.array([[float(x[k]) for k in ("px", "py", "pz")] for x in hist])
        F = np.array([[float(x[k]) for k in ("Fx", "Fy", "Fz")] for x in _rows(out / "swing_reactions.csv",
                                                                                  "joint[0]")])
        assert len(F) == len(t)
        dpdt = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
        expected = dpdt - [0.0, 0.0, -M_BOB * G]
        assert np.ptp(F[:, 2]) > 0.2 * M_BOB * G  # the swing, not only the weight
        errs.append(np.abs(F[1:-1] - expected).max() / (M_BOB * G))
        doc = json.loads((out / "swing.json").read_text())
        assert "joint[0]" in doc["reactions"]
        # about the body's centre of mass: the pivot's lever arm D_BOB along the body's axis d3
        d3 = np.array(doc["rigid_bodies"][0]["final"]["axes"])[:, 2]
        m = _vec(doc["reactions"]["joint[0]"], "moment")
        np.testing.assert_allclose(m, np.cross(D_BOB * d3, _vec(doc["reactions"]["joint[0]"])), atol=1e-9)
    assert errs[1] < 2e-3 and errs[0] / errs[1] > 1.8, errs


@pytest.mark.slow
def test_spun_up_hubs_drive_is_the_rate_of_momentum_and_the_bodies_are_written(tmp_path):
    """examples/multibody/hub.toml to t = 2 s (the hub spun up about z through the origin, a strip
    welded to it, a dead tip load f on the two tip nodes): nothing else acts on hub and strip, so
    the drive's force is dP/dt - 2 f and its moment about the hub's centre (the origin) dL/dt -
    sum x_tip x f (P, L and the tip positions from the CSV, central differences; O(dt) at
    rho_inf = 0.9: measured 1.3e-3 and 1.5e-4 of the largest force and torque). The bodies'
    series holds the hub turned by the prescribed angle 9 (s^2/2 + (cos 2 pi s - 1)/(4 pi^2)),
    s = t/3; the strip's elastic_displacement (best-fit rigid motion removed) is the flapwise
    deflection, far below its displacement, which the spin dominates."""
    import meshio

    src = Path(__file__).resolve().parent.parent / "examples" / "multibody" / "hub.toml"
    text = src.read_text().replace("t_end = 8.0", "t_end = 2.0").replace('output = ["json", "csv"]',
                                                                           'output = ["json", "csv", "vtu"]')
    f = tmp_path / "hub.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert _run(f, out) == 0
    with open(out / "hub.csv") as fh:
        hist = list(csv.DictReader(fh))
    t = np.array([float(x["t"]) for x in hist])
    P, L = (np.array([[float(x[k + c]) for c in ("x", "y", "z")] for x in hist]) for k in ("p", "L"))
    tips = [np.array([[float(x[f"node{n}_{c}"]) for c in "xyz"] for x in hist]) for n in (16, 33)]
    drive = _rows(out / "hub_reactions.csv", "body 'hub'")
    F, M = (np.array([[float(x[k + c]) for c in "xyz"] for x in drive]) for k in ("F", "M"))
    fz = np.array([0.0, 0.0, 5.0e-6])
    mid = slice(1, -1)
    dPdt, dLdt = ((Y[2:] - Y[:-2]) / (t[2:] - t[:-2])[:, None] for Y in (P, L))
    assert np.abs(F[mid] - (dPdt - 2 * fz)).max() < 2e-3 * np.abs(F).max()
    assert np.abs(M[mid] - (dLdt - sum(np.cross(x[mid], fz) for x in tips))).max() < 3e-4 * np.abs(M).max()
    assert np.abs(M[:, 2]).max() > 0.1  # the spin-up torque
    s = 2.0 / 3.0
    phi = 9.0 * (s * s / 2 + (np.cos(2 * np.pi * s) - 1) / (4 * np.pi**2))
    last = meshio.read(out / f"hub_bodies_{len(t) - 1:04d}.vtu")
    np.testing.assert_allclose(last.point_data["rotation"][0], [0.0, 0.0, phi], atol=1e-10)
    np.testing.assert_allclose(last.point_data["axis_1"][0], [np.cos(phi), np.sin(phi), 0.0], atol=1e-10)
    np.testing.assert_allclose(last.point_data["displacement"][0], 0.0, atol=1e-14)
    assert "hub_bodies.pvd" in (out / "hub_bodies.pvd").name and (out / "hub_bodies.pvd").read_text().count(
        "<DataSet") == len(t)
    plate = meshio.read(out / f"hub_{len(t) - 1:04d}.vtu")
    u, ue = plate.point_data["displacement"], plate.point_data["elastic_displacement"]
    assert np.abs(u).max() > 0.5 and 1e-4 < np.abs(ue).max() < 0.05
    files = json.loads((out / "summary.json").read_text())["analyses"][0]["files"]
    assert "hub_bodies.pvd" in files and f"hub_bodies_{len(t) - 1:04d}.vtu" in files


def test_a_block_named_like_another_blocks_bodies_is_refused():
    """Block "sag" writes its rigid bodies as sag_bodies_0000.vtu ...: a block "sag_bodies" would
    write over them."""
    from flexplate.modelfile.output import _name_clash

    assert "sag_bodies_0001.vtu" in _name_clash("sag_bodies", "dynamic", ["sag"])
    assert "sag_bodies_0001.vtu" in _name_clash("sag", "dynamic", ["sag_bodies"])
    assert _name_clash("sag2", "dynamic", ["sag"]) is None
