"""One assembly path: every kernel evaluation of every analysis and load goes through ``Model``.

Each kernel method of each element class is wrapped to record who called it (the first frame
outside ``flexplate/elements``). Every analysis is run on a small model, chunked and not, plate
alone and with a body and joints; every call must come from ``flexplate/model.py``, and a
chunked model must give the unchunked one's numbers (the pieces add up to the whole).
"""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from flexplate.analysis.buckling import linear_buckling
from flexplate.analysis.constrained import equilibrium
from flexplate.analysis.dynamic import DynamicSettings, integrate, rigid_velocity
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.nonlinear import NewtonSettings, solve_static
from flexplate.analysis.spinning import spinning_modes
from flexplate.analysis.static import linear_static
from flexplate.elements.base import ELEMENTS, element_class
from flexplate.loads import EdgeLoad, Gravity, NodalForce, Pressure, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import Fixed, Multibody, Revolute, RigidBody

KERNEL = ("force_and_tangent", "internal_force", "tangent", "mass", "convective_force", "convective_tangent",
          "strain_energy", "gravity_force", "gravity_potential", "pressure_force", "field_quadratic",
          "gyroscopic", "stress_stiffness", "motion_terms", "gravity_potentials")
SEC = Section(Material(1.0e5, 0.3, 1.0), 0.01)
import flexplate.elements.base as _base  # noqa: E402

ELEMENTS_DIR = str(Path(_base.__file__).parent)


@pytest.fixture
def calls(monkeypatch):
    """Counter of (method, calling module) for every kernel call."""
    import sys

    for name in ("dkt-spacar", "ancf-tp", "ancf-fp"):
        element_class(name)  # registers every element module
    seen: Counter = Counter()
    classes = {c for c in ELEMENTS.values()} | {b for c in ELEMENTS.values() for b in c.__mro__}
    for cls in classes:
        for meth in KERNEL:
            if meth not in vars(cls):
                continue
            fn = vars(cls)[meth]

            def wrapped(*args, _fn=fn, _meth=meth, **kw):
                f = sys._getframe(1)
                while f is not None and (f.f_code.co_filename.startswith(ELEMENTS_DIR) or f.f_code is _code):  # noqa: B023 (one code object)
                    f = f.f_back
                if f is not None and f.f_code.co_name == "<lambda>":  # a term handed to Model.assemble_cells
                    f = f.f_back
                seen[(_meth, Path(f.f_code.co_filename).name if f is not None else "?")] += 1
                return _fn(*args, **kw)

            monkeypatch.setattr(cls, meth, wrapped)
            _code = wrapped.__code__
    return seen


def _mesh(element, n=3):
    return rectangle_triangles(n, pattern="diamond") if element.startswith("dkt") else rectangle_quads(n)


def _outside_model(seen):
    return {k: n for k, n in seen.items() if k[1] != "model.py"}


@pytest.mark.parametrize("element", ["dkt-batoz", "ancf-tp"])
@pytest.mark.parametrize("chunk", [None, 5])
def test_every_analysis_assembles_through_the_model(calls, element, chunk):
    mesh = _mesh(element)
    model = Model(mesh, element, SEC, "CFFF", "full", chunk_cells=chunk)
    f, _ = evaluate_loads(model, [NodalForce(mesh.node_set("x1"), (0.0, 0.0, 1e-3))], model.q0)
    linear_static(model, f)
    modal(model, ModalSettings(n_modes=3))
    solve_static(model, [Pressure(1e-3)] if element.startswith("dkt") else [Gravity((0, 0, -1e-2))],
                 NewtonSettings(n_steps=2))
    linear_buckling(model, [EdgeLoad("x1", (-1e-3, 0.0, 0.0))], n_modes=2)
    integrate(model, DynamicSettings(dt=0.01, t_end=0.03), gravity=(0.0, 0.0, -9.81))
    free = Model(mesh, element, SEC, "FFFF", "full", chunk_cells=chunk)
    spinning_modes(free, 1.0, n_modes=3)
    assert sum(calls.values()) > 20 and _outside_model(calls) == {}


@pytest.mark.parametrize("element", ["dkt-spacar", "ancf-tp"])
def test_multibody_analyses_assemble_through_the_model(calls, element):
    mesh = rectangle_quads(3, 1, 1.0, 0.1) if element.startswith("ancf") else \
        rectangle_triangles(3, 1, 1.0, 0.1, pattern="/")
    plate = Model(mesh, element, Section(Material(1.0e5, 0.0, 1.0), 0.01), "FFFF", "full")
    hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
    joints = [Revolute(0, (0, 0, 0), (0, 0, 1))] + [Fixed(int(n), 0) for n in mesh.node_set("x0")]
    mb = Multibody(plate, bodies=[hub], joints=joints, gravity=(0.0, 0.0, -1.0))
    equilibrium(mb, NewtonSettings(n_steps=1))
    v0 = np.zeros(mb.n)
    v0[: plate.kernel.n_dofs] = rigid_velocity(plate, plate.q0, [0, 0, 1.0], origin=(-0.1, 0.05, 0.0))
    v0[mb.body_slice(0)] = mb.body_motion(0, (-0.1, 0.05, 0.0), np.eye(3), omega=(0, 0, 1.0))[1]
    integrate(mb, DynamicSettings(dt=0.01, t_end=0.03), v0=v0)
    assert sum(calls.values()) > 10 and _outside_model(calls) == {}


@pytest.mark.parametrize("element", ["dkt-batoz", "ancf-tp"])
def test_the_pieces_add_up_to_the_whole(element):
    """A chunked model's forces, tangents, energies and loads equal the unchunked model's."""
    mesh = _mesh(element, 4)
    whole = Model(mesh, element, SEC, "FFFF", "full")
    parts = Model(mesh, element, SEC, "FFFF", "full", chunk_cells=7)
    assert parts.chunked and not whole.chunked
    rng = np.random.default_rng(7)
    q = whole.q0 + 1e-2 * rng.standard_normal(whole.n_dofs)
    v = rng.standard_normal(whole.n_dofs)
    for a, b in zip(whole.motion_forces(q, v), parts.motion_forces(q, v)):
        if a is None:
            assert b is None
            continue
        a, b = (a.toarray(), b.toarray()) if hasattr(a, "toarray") else (a, b)
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
    e = [m.sum_cells(q, lambda el, qc: el.strain_energy(qc)) for m in (whole, parts)]
    assert e[1] == pytest.approx(e[0], rel=1e-13) and e[0] > 0
    for load in (Gravity((0.0, 0.0, -9.81)), Pressure(1.0)) if element.startswith("dkt") else (Gravity(),):
        (fa, Ka), (fb, Kb) = load.evaluate(whole, q), load.evaluate(parts, q)
        assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max() and np.abs(fa).max() > 0
        assert (Ka is None and Kb is None) or abs(Ka - Kb).max() <= 1e-12 * abs(Ka).max()
