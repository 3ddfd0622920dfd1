"""Increments Newton gives up: the DKT's spurious branch (docs/elements.md#directors), a director
tilted past 45 degrees from its cell, measured (``Directors.director_tilt``, against closed forms),
refused as a converged increment (``system.inadmissible``) and cut by load control and
arc length; and an increment whose residual has diverged (``newton.DIVERGED``)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexplate import system as static
from flexplate.analysis.newton import ConvergenceError, NewtonSettings, StaticPath, _arc_length, _load_control
from flexplate.elements.base import Directors
from flexplate.elements.dkt.batoz import DKTBatoz
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.model import Model

SEC = Section(Material(1.0e6, 0.3, 1.0), 0.01)


def _model():
    return Model(rectangle_triangles(3, 2, 1.0, 0.6, pattern="diamond"), "dkt-batoz", SEC, "CFFF", "full")


def test_the_triangles_declare_directors_and_the_ancf_plates_do_not():
    from flexplate.elements.base import element_class

    assert isinstance(DKTBatoz, Directors) and isinstance(element_class("dkt-spacar"), Directors)
    assert not any(isinstance(element_class(n), Directors) for n in ("ancf-tp", "ancf-fp", "ancf-tp48"))
    m = Model(rectangle_triangles(2, 2), "dkt-batoz", SEC, "CFFF", "full")
    assert static.inadmissible(m, m.q0) is None


@pytest.mark.parametrize("angle", [0.3, 1.0, 2.0])
def test_the_tilt_of_one_turned_triad_is_its_angle(angle):
    """One node's triad turned by ``angle`` about an in-plane axis: its tilt against every cell
    of the still flat plate is ``angle``; the other nodes' tilt is zero; a rigid rotation of the
    whole adds none."""
    m = _model()
    el = m.kernel
    node = 5
    q = m.q0.reshape(-1, 6).copy()
    q[node, 3:] = angle * np.array([0.6, 0.8, 0.0])  # rotation vector in the plate frame
    q = q.ravel()
    t = el.director_tilt(q)
    at = m.mesh.cells == node
    assert at.any()
    np.testing.assert_allclose(t[at], angle, rtol=1e-12)
    np.testing.assert_allclose(t[~at], 0.0, atol=1e-7)
    Q = Rotation.from_rotvec((0.4, -2.0, 1.1)).as_matrix()
    np.testing.assert_allclose(el.director_tilt(el.rigid_transform(q, Q, (1.0, 2.0, 3.0))), t, atol=1e-7)
    why = static.inadmissible(m, q)
    if angle > np.pi / 4:
        assert why is not None and f"{np.degrees(angle):.3g} degrees off its cell's facet" in why
    else:
        assert why is None


class _Line:
    """``r = x - lam`` (tangent 1): every increment converges in one iteration; a state beyond
    ``bad`` is on a 'spurious branch'."""

    saddle_point = False

    def __init__(self, bad):
        self.bad = bad

    def residual_and_tangent(self, x, lam, tangent=True):
        import scipy.sparse as sp

        return x - lam, sp.identity(1, format="csc"), np.ones(1)

    def update(self, x, dx):
        return x + dx

    def factorize(self, A, solver):
        return lambda r: r / A.diagonal()

    def solve(self, A, r, solver):
        return self.factorize(A, solver)(r)

    def rebase(self, x):
        return x

    def state(self):
        return None

    def inadmissible(self, x):
        return "a spurious branch" if x[0] > self.bad else None


class _WrongTangent(_Line):
    """``r = x - lam`` with the tangent 1e-3: every correction overshoots a thousandfold."""

    def residual_and_tangent(self, x, lam, tangent=True):
        import scipy.sparse as sp

        self.calls = getattr(self, "calls", 0) + 1
        return x - lam, 1e-3 * sp.identity(1, format="csc"), np.ones(1)


def test_a_diverged_increment_is_cut_at_once():
    """The residual grows a thousandfold an iteration: the increment is given up once it passes
    ``DIVERGED`` (1e10) times its start, after 5 residuals, not after ``max_iter`` (25)."""
    from flexplate.analysis import newton

    prob = _WrongTangent(np.inf)
    s = NewtonSettings(n_steps=1, max_cuts=0, line_search=False, extrapolate=False)
    x0 = np.zeros(1)
    with pytest.raises(ConvergenceError):
        _load_control(prob, x0, s, 1.0, _path(x0), 0.0)
    assert prob.calls == 5 and newton.DIVERGED == 1e10


def _path(x0):
    return StaticPath([0.0], [x0.copy()], [[]], [None], [[]], [[]])


def test_load_control_cuts_an_inadmissible_increment_and_reports_it():
    s = NewtonSettings(n_steps=4, max_cuts=3, line_search=False, extrapolate=False)
    x0 = np.zeros(1)
    path = _load_control(_Line(np.inf), x0, s, 1.0, _path(x0), 0.0)
    assert path.load_factors == [0.0, 0.25, 0.5, 0.75, 1.0]
    with pytest.raises(ConvergenceError, match="the last increment converged to a spurious branch") as exc:
        _load_control(_Line(0.6), x0, s, 1.0, _path(x0), 0.0)
    lam = exc.value.partial.load_factors
    # 0.25, 0.5, then 0.75 refused and cut to 0.625 (refused), 0.5625, 0.59375 and 0.609 (refused)
    assert lam[:3] == [0.0, 0.25, 0.5] and max(lam) <= 0.6 and lam[-1] == pytest.approx(0.59375)


def test_arc_length_cuts_an_inadmissible_increment_and_reports_it():
    s = NewtonSettings(n_steps=4, max_cuts=3, line_search=False, arc_length=True)
    x0 = np.zeros(1)
    path = _arc_length(_Line(np.inf), x0, s, 1.0, _path(x0))
    assert path.load_factors[-1] == pytest.approx(1.0)
    with pytest.raises(ConvergenceError, match="the last increment converged to a spurious branch") as exc:
        _arc_length(_Line(0.6), x0, s, 1.0, _path(x0))
    assert max(exc.value.partial.load_factors) <= 0.6


def _rollup(n, settings):
    """Sze's strip on ``n`` x 2 cells (dkt-batoz, Eq. 2) under the end moment of two turns:
    ``(model, path)``."""
    from flexplate.analysis import nonlinear
    from flexplate.examples.sze import _edge, _strip
    from flexplate.loads import NodalMoment
    from flexplate.reference import sze2004 as ref

    p = ref.END_MOMENT
    model, sec = _strip("dkt-batoz", n, p["L"], p["b"], p["h"], p["E"], p["nu"])
    M = 2 * 2 * np.pi * sec.D * p["b"] / p["L"]
    edge, w = _edge(model)
    loads = [NodalMoment(edge[i:i + 1], (0.0, -M * w[i], 0.0)) for i in range(len(edge))]
    return model, nonlinear.solve_static(model, loads, settings)


def _tilt(model, q):
    return np.degrees(model.max_cells(q, lambda el, qc: el.director_tilt(qc)))


@pytest.mark.slow
def test_the_arc_length_roll_up_stays_off_the_spurious_branch(monkeypatch):
    """dkt-batoz, 24 x 2 cells, rolled two turns by arc length in 8 initial increments: without the
    check the path ends with a director 77 degrees off its cells (measured); with it, every
    director stays within the cells' turning (4 pi / 24 rad an element: 15 degrees at the most)."""

    def run():
        model, path = _rollup(24, NewtonSettings(n_steps=8, arc_length=True, line_search=False, max_increments=2000))
        assert path.load_factors[-1] >= 1.0
        return _tilt(model, path.states[-1])

    assert run() < 16.0
    monkeypatch.setattr(static, "inadmissible", lambda model, q: None)
    assert run() > 45.0


@pytest.mark.slow
def test_load_control_in_large_steps_no_longer_ends_on_the_spurious_branch(monkeypatch):
    """dkt-batoz, 128 x 2 cells, Eq. (2), two turns by load control in 16 steps: without the check
    the path ends with a director 92 degrees off its cells and the tip 2.5e-2 L off the circle
    (measured); with it, at Eq. (2)'s own error (3.5e-3 L, its arc-length value: radius 0.275 %
    inside the circle and the mesh's 0.13 %, docs/benchmarks.md#rollup)."""
    from flexplate.examples.sze import _tip
    from flexplate.reference import sze2004 as ref

    def run():
        model, path = _rollup(128, NewtonSettings(n_steps=16, line_search=False))
        q = path.states[-1]
        U, W = ref.rollup_tip(np.array([path.load_factors[-1]]), 12.0, 2.0)
        tip = _tip(model, q)
        return np.hypot(-tip[0] - U[0], tip[2] - W[0]) / 12.0, _tilt(model, q)

    err, tilt = run()
    assert tilt < 10.0 and 3e-3 < err < 4e-3
    monkeypatch.setattr(static, "inadmissible", lambda model, q: None)
    err, tilt = run()
    assert tilt > 45.0 and err > 2e-2


@pytest.mark.parametrize("scheme", ["generalized-alpha", "energy-conserving"])
def test_a_time_step_on_the_spurious_branch_is_cut(monkeypatch, scheme):
    """A converged time step whose state the element refuses (``PlateSystem.inadmissible``) is cut
    like a failed one: refused once, the run goes on at half the step; refused always, it stops
    with the reason after ``max_cuts`` cuts."""
    from flexplate import system
    from flexplate.analysis.dynamic import DynamicsError, DynamicSettings, integrate

    model = Model(rectangle_triangles(2, 1, 1.0, 0.5, pattern="/"), "dkt-batoz", SEC, "CFFF", "full")
    settings = DynamicSettings(dt=0.01, t_end=0.03, scheme=scheme, max_cuts=2)
    v0 = np.zeros_like(model.q0)
    v0[model.free] = 1e-3
    calls = []

    def once(model, q):
        calls.append(1)
        return "a spurious branch" if len(calls) == 1 else None

    monkeypatch.setattr(system, "inadmissible", once)
    res = integrate(model, settings, v0=v0)
    assert res.t[-1] == pytest.approx(0.03) and len(calls) == 5  # refused, its two halves, the next two steps
    monkeypatch.setattr(system, "inadmissible", lambda model, q: "a spurious branch")
    with pytest.raises(DynamicsError, match="failed after 2 cuts of dt = 0.01 s: a spurious branch"):
        integrate(model, settings, v0=v0)
