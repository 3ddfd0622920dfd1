"""No silent wrong answers: a part that nothing restrains is named, never solved to 1e22 m.

The audit's case: two disconnected squares, one clamped, the other loaded. The whole mesh
has no free rigid motion (the clamped square holds it), but the second square does; every
static analysis must refuse it and name the part and the motion.
"""

import numpy as np
import pytest

from flexplate.analysis.constrained import SingularSystemError, equilibrium, linear_equilibrium
from flexplate.analysis.nonlinear import NewtonSettings, linear_buckling, solve_static
from flexplate.analysis.static import connected_parts, linear_static, unrestrained_parts
from flexplate.errors import SingularModelError
from flexplate.loads import NodalForce, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import from_arrays, rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import BodyPoint, Fixed, Multibody, PlateNode, RigidBody, Spherical

SEC = Section(Material(1.0e5, 0.3, 1.0), 0.01)


def _two_squares(element):
    one = rectangle_triangles(2, pattern="diamond") if element.startswith("dkt") else rectangle_quads(2)
    n = one.n_nodes
    nodes = np.vstack([one.nodes, one.nodes + [2.0, 0.0]])
    cells = np.vstack([one.cells, one.cells + n])
    sets = {"left": one.node_set("x0"), "square2": np.arange(n, 2 * n), "tip": one.node_set("x1") + n}
    return from_arrays(nodes, cells, sets)


@pytest.mark.parametrize("element", ["dkt-spacar", "dkt-batoz", "ancf-tp", "ancf-fp"])
def test_a_loaded_part_without_supports_is_refused_and_named(element):
    mesh = _two_squares(element)
    assert [len(p) for p in connected_parts(mesh)] == [mesh.n_nodes // 2] * 2
    model = Model(mesh, element, SEC, "FFFF", "full", node_set_bcs={"left": "C"})
    bad = unrestrained_parts(model)
    assert len(bad) == 1
    label, motions = bad[0]
    assert label == "part 2 of 2 (node set 'square2')"
    assert motions == ["translation x", "translation y", "translation z", "rotation about x", "rotation about y",
                       "rotation about z"]
    loads = [NodalForce("tip", (0.0, 0.0, 1.0))]
    f, _ = evaluate_loads(model, loads, model.q0)
    for run in (lambda: linear_static(model, f), lambda: solve_static(model, loads, NewtonSettings(n_steps=1)),
                lambda: linear_buckling(model, loads)):
        with pytest.raises(SingularModelError, match=r"part 2 of 2 \(node set 'square2'\): [a-z ,]*translation z"):
            run()


def test_each_unsupported_part_is_named_with_its_own_motions():
    """The second square simply supported on one edge keeps the motions that support allows."""
    mesh = _two_squares("dkt-batoz")
    sets = dict(mesh.node_sets)
    sets["right_edge"] = sets["tip"]
    mesh = from_arrays(mesh.nodes, mesh.cells, sets)
    model = Model(mesh, "dkt-batoz", SEC, "FFFF", "transverse", node_set_bcs={"left": "C", "right_edge": "S"})
    ((label, motions),) = unrestrained_parts(model)
    assert label.startswith("part 2 of 2")
    assert motions == ["rotation about y"]  # about the supported line x = const
    # both supported: nothing left
    model = Model(mesh, "dkt-batoz", SEC, "FFFF", "transverse", node_set_bcs={"left": "C", "square2": "C"})
    assert unrestrained_parts(model) == []


def test_a_model_file_with_an_unsupported_part_exits_2(tmp_path, capsys):
    meshio = pytest.importorskip("meshio")
    from flexplate.cli import main

    mesh = _two_squares("dkt-batoz")
    pts = np.c_[mesh.nodes, np.zeros(mesh.n_nodes)]
    meshio.write(tmp_path / "two.vtu", meshio.Mesh(pts, [("triangle", mesh.cells)]))
    (tmp_path / "m.toml").write_text(f"""
thickness = 0.01
[geometry]
type = "mesh"
file = "two.vtu"
[material]
E = 1.0e5
nu = 0.3
rho = 1.0
[boundary]
x0 = "C"
[[load]]
type = "nodal_force"
nodes = [{mesh.n_nodes - 1}]
force = [0.0, 0.0, 1.0]
[[analysis]]
type = "static"
""")
    assert main(["run", str(tmp_path / "m.toml"), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not restrained: part 2 of 2 (node 9 and 8 others): translation z" in err, err


def test_a_free_body_under_gravity_is_named():
    """A clamped plate and a rigid body joined to nothing: no equilibrium under gravity."""
    mesh = rectangle_quads(2)
    plate = Model(mesh, "ancf-tp", SEC, "CFFF", "full")
    body = RigidBody(1.0, (0.1, 0.1, 0.1), position=(2.0, 0.5, 0.0))
    mb = Multibody(plate, bodies=[body], gravity=(0.0, 0.0, -9.81))
    for run in (lambda: equilibrium(mb), lambda: linear_equilibrium(mb)):
        with pytest.raises(SingularSystemError, match=r"rigid body 0 may translate freely along \(0, 0, -?1\)"):
            run()
    # joined to the plate's tip by a spherical joint, it hangs from it
    tip = int(mesh.node_set("x1")[0])
    mb = Multibody(plate, bodies=[RigidBody(1e-4, (1e-6, 1e-6, 1e-6), position=tuple(mesh.points[tip]))],
                   joints=[Spherical(PlateNode(tip), BodyPoint(0))], gravity=(0.0, 0.0, -9.81))
    assert equilibrium(mb).q[plate.n_dofs + 2] < 0.0


def test_a_free_plate_part_welded_to_a_free_body_moves_with_it():
    """Parts linked by joints are one constrained system: a square welded to a body that
    nothing holds is named together with the body."""
    mesh = _two_squares("ancf-tp")
    plate = Model(mesh, "ancf-tp", SEC, "FFFF", "full", node_set_bcs={"left": "C"})
    n0 = int(mesh.node_set("tip")[0])
    body = RigidBody(1.0, (0.1, 0.1, 0.1), position=tuple(mesh.points[n0] + [0.5, 0.0, 0.0]))
    mb = Multibody(plate, bodies=[body], joints=[Fixed(int(n), 0) for n in mesh.node_set("tip")],
                   gravity=(0.0, 0.0, -9.81))
    with pytest.raises(SingularSystemError, match=r"part 2 of 2 \(node set 'square2'\), rigid body 0 may translate"):
        equilibrium(mb)
