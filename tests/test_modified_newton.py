"""Modified Newton (``DynamicSettings(newton="modified")``) against full Newton.

The same trajectory to the Newton tolerance, with far fewer tangents: for a plate alone
(ANCF, and the DKT whose frames are re-based every step), for a system with joints (the
saddle-point iteration matrix kept), and resumed from a checkpoint to the same result.
"""

import numpy as np
import pytest

from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.elements.base import Element
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model
from flexplate.multibody import Fixed, Multibody, Revolute, RigidBody

STEEL = Section(Material(2.1e11, 0.3, 7800.0), 0.01)


@pytest.fixture
def tangents(monkeypatch):
    """Counts the element tangent evaluations: ``Element.force_and_tangent`` and the one-pass
    ``motion_terms(..., tangent=True)`` (the DKT's time step; its NumPy path evaluates the tangent
    without ``force_and_tangent``), an evaluation inside another not counted again."""
    seen = {"n": 0, "depth": 0}

    def counting(orig, wants_tangent):
        def counted(self, *args, **kw):
            outer = seen["depth"] == 0 and wants_tangent(*args, **kw)
            seen["n"] += int(outer)
            seen["depth"] += 1
            try:
                return orig(self, *args, **kw)
            finally:
                seen["depth"] -= 1

        return counted

    for cls in {b for c in _subclasses(Element) for b in c.__mro__}:  # the mixins that define them too
        if "force_and_tangent" in cls.__dict__:
            monkeypatch.setattr(cls, "force_and_tangent", counting(cls.__dict__["force_and_tangent"], lambda *a, **k: True))
        if "motion_terms" in cls.__dict__:
            def wants(q, v, a, g=None, tangent=False, split=True):
                return bool(tangent)

            monkeypatch.setattr(cls, "motion_terms", counting(cls.__dict__["motion_terms"], wants))
    return seen


def _subclasses(cls):
    out = {cls}
    for c in cls.__subclasses__():
        out |= _subclasses(c)
    return out


def _cantilever(element, n=4):
    mesh = rectangle_quads(n) if element.startswith("ancf") else rectangle_triangles(n, pattern="diamond")
    return Model(mesh, element, STEEL, "CFFF", "full")


def _tip(model, r):
    tip = int(np.argmax(model.mesh.points @ (1.0, 1.0, 0.0)))
    return np.array([model.kernel.node_translations(q)[tip] for q in r.q])


@pytest.mark.slow
@pytest.mark.parametrize("element", ["ancf-tp", "dkt-batoz"])
def test_modified_newton_follows_full_newton_with_fewer_tangents(element, tangents):
    """A steel cantilever released under gravity, 60 steps of 0.5 ms: the tip histories agree
    to 1e-7 of the tip's travel (the Newton tolerance is 1e-9 of the step's force scale)."""
    runs = {}
    for newton in ("full", "modified"):
        tangents["n"] = 0
        model = _cantilever(element)
        r = integrate(model, DynamicSettings(dt=5e-4, t_end=0.03, newton=newton), gravity=(0.0, 0.0, -9.81))
        runs[newton] = (_tip(model, r), tangents["n"], np.sum(r.iterations))
    (tf, nf, itf), (tm, nm, _) = runs["full"], runs["modified"]
    travel = np.abs(tf[-1] - tf[0]).max()
    assert travel > 1e-3
    assert np.abs(tm - tf).max() < 1e-7 * travel
    assert nf >= itf - 60  # full Newton: a tangent every iteration but the converged ones
    assert nm <= nf / 5, (nm, nf)


def test_modified_newton_with_a_joint_follows_full_newton():
    """The saddle-point matrix of a hub on a revolute joint, a strip welded to it, swung by
    gravity about a horizontal axis: the kept matrix includes the joints' rows. At tol = 1e-12 the
    two agree to 1e-9 of the travel (measured 2e-10); at the default 1e-9 each is within 5e-7 of
    that converged motion (full 2.0e-7, modified 3.7e-7)."""
    mesh = rectangle_quads(3, 1, 1.0, 0.1)
    out = {}
    for newton in ("full", "modified"):
        plate = Model(mesh, "ancf-tp", Section(Material(1.0e5, 0.0, 1.0), 0.01), "FFFF", "full")
        hub = RigidBody(1.0, (0.05, 0.05, 0.1), position=(-0.1, 0.05, 0.0))
        joints = [Revolute(0, (0, 0, 0), (0, 1, 0))] + [Fixed(int(n), 0) for n in mesh.node_set("x0")]
        mb = Multibody(plate, bodies=[hub], joints=joints, gravity=(0.0, 0.0, -9.81))
        r = integrate(mb, DynamicSettings(dt=0.01, t_end=0.3, newton=newton, tol=1e-12))
        out[newton] = np.array([q[: plate.kernel.n_dofs] for q in r.q])
    travel = np.abs(out["full"][-1] - out["full"][0]).max()
    assert travel > 0.1
    assert np.abs(out["modified"] - out["full"]).max() < 1e-9 * travel


def test_modified_newton_resumes_to_the_same_result(tmp_path):
    """The kept matrix is dropped every ``checkpoint_every`` steps, so a resumed run repeats the
    uninterrupted one (to round-off, as with full Newton: tests/test_dynamics.py)."""
    settings = DynamicSettings(dt=5e-4, t_end=0.01, newton="modified")
    full = integrate(_cantilever("ancf-tp", 3), settings, gravity=(0.0, 0.0, -9.81), checkpoint_every=5)
    ck = tmp_path / "run.ckpt"
    integrate(_cantilever("ancf-tp", 3), DynamicSettings(dt=5e-4, t_end=0.005, newton="modified"),
              gravity=(0.0, 0.0, -9.81), checkpoint=ck, checkpoint_every=5)
    resumed = integrate(_cantilever("ancf-tp", 3), settings, gravity=(0.0, 0.0, -9.81), checkpoint=ck,
                        checkpoint_every=5, resume=True)
    np.testing.assert_allclose(resumed.q[-1], full.q[-1], rtol=0, atol=1e-13)


def test_newton_settings_are_checked():
    with pytest.raises(InputError, match=r"newton = 'quasi' is not allowed; allowed: modified, full"):
        DynamicSettings(dt=0.1, t_end=1.0, newton="quasi")
    with pytest.raises(InputError, match=r"contraction = 1.5 is not allowed; allowed: 0 < contraction < 1"):
        DynamicSettings(dt=0.1, t_end=1.0, contraction=1.5)
