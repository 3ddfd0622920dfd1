"""The one-pass terms of a time step's iteration (``Model.motion_terms``, ``PlateSystem.motion_terms``)
against the separately assembled mass, forces and loads, and a DKT run through them against the same
run through the assembled mass matrix (``PlateSystem._assembled_motion_terms``)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexplate.analysis.dynamic import DynamicSettings, integrate
from flexplate.loads import Gravity, NodalForce, evaluate_loads
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_triangles
from flexplate.model import Model
from flexplate.system import PlateSystem

SEC = Section(Material(2.1e11, 0.3, 7800.0), 0.01)
G = (0.4, -1.0, -9.81)


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(a).max()


def _state(model, seed):
    """A deformed state turned by a large rigid rotation, with random rates."""
    el = model.kernel
    rng = np.random.default_rng(seed)
    q0 = el.initial_coordinates()
    q = el.rigid_transform(q0 + 0.01 * rng.standard_normal(q0.shape), Rotation.from_rotvec((0.9, -1.7, 0.6)).as_matrix(),
                           (0.2, 0.0, -0.1))
    return q, rng.standard_normal(q.shape), rng.standard_normal(q.shape)


@pytest.mark.parametrize("choice", ["numpy", "compiled"])
@pytest.mark.parametrize("chunk", [None, 7])
def test_model_motion_terms_equal_the_assembled_terms(monkeypatch, choice, chunk):
    """``f = f_int + h - lam f_g``, ``M a``, ``M v``, the strain energy and the gravity potential, and
    with the tangent ``K_t - lam K_g``, ``dh/dv`` and ``M``, equal to the assembled matrices and the
    loads' terms (``Model.mass``, ``motion_forces``, ``loads.Gravity``) to 1e-12; chunk by chunk too."""
    pytest.importorskip("numba") if choice == "compiled" else None
    monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
    model = Model(rectangle_triangles(4, 3, 1.0, 0.6, pattern="diamond"), "dkt-spacar", SEC, "CFFF", "full",
                  chunk_cells=chunk)
    q, v, a = _state(model, 3)
    lam = 0.7
    out = model.motion_terms(q, v, a, G, lam, tangent=True)
    M = model.mass(q)
    f, K, Ct = model.motion_forces(q, v, True)
    fg, Kg = evaluate_loads(model, [Gravity(G)], q)
    assert _rel(f - lam * fg, out["f"]) < 1e-12
    assert _rel(M @ a, out["Ma"]) < 1e-12 and _rel(M @ v, out["Mv"]) < 1e-12
    for ref, got in ((K - lam * Kg, out["K"]), (Ct, out["Ct"]), (M, out["M"])):
        assert _rel(ref.toarray(), got.toarray()) < 1e-12
    sysm = PlateSystem(model, gravity=G)
    if choice == "compiled":  # (the NumPy path leaves the energy to strain_energy: None)
        assert out["strain"] == pytest.approx(sysm.strain_energy(q), rel=1e-12) and out["strain"] > 0
    else:
        assert out["strain"] is None
    assert out["gravity_potential"] == pytest.approx(model.sum_cells(q, lambda el, x: el.gravity_potential(x, G)),
                                                     rel=1e-12)
    bare = model.motion_terms(q, v, a, None, 1.0, tangent=False)
    assert bare["K"] is None and bare["M"] is None and _rel(f, bare["f"]) < 1e-12


def test_plate_system_motion_terms_keep_the_energies_of_their_state(monkeypatch):
    """``PlateSystem.motion_terms`` with a nodal load and Rayleigh damping equals ``mass`` and
    ``forces``; the strain energy and gravity potential it keeps (compiled kernels) serve only its
    own state and frames."""
    pytest.importorskip("numba")
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    model = Model(rectangle_triangles(3, 3, 1.0, 1.0, pattern="/"), "dkt-spacar", SEC, "CFFF", "full")
    q, v, a = _state(model, 5)
    tip = int(np.argmax(model.mesh.points @ (1.0, 1.0, 0.0)))
    sysm = PlateSystem(model, [NodalForce([tip], (0.0, 3.0, -20.0))], G, lambda t: 1.0 + t, (0.5, 1e-4))
    mt = sysm.motion_terms(q, v, a, 0.25, True)
    M = sysm.mass(q)
    f, K, Ct = sysm.forces(q, v, 0.25, True)
    assert _rel(f, mt.f) < 1e-12 and _rel(M @ a, mt.Ma) < 1e-12 and _rel(M @ v, mt.Mv) < 1e-12
    for ref, got in ((K, mt.K), (Ct, mt.Ct), (M, mt.M)):
        assert _rel(ref.toarray(), got.toarray()) < 1e-12
    U = model.sum_cells(q, lambda el, x: el.strain_energy(x))
    assert sysm._kept_energy(q, 2) == pytest.approx(U, rel=1e-12) and sysm._kept_energy(q, 3) is not None
    q2 = q.copy()
    q2[3] += 1e-3
    assert sysm._kept_energy(q2, 2) is None  # another state
    sysm.set_state(model.kernel.rebase(q)[1])
    assert sysm._kept_energy(q, 2) is None  # the same coordinates in other frames


@pytest.mark.parametrize("newton", ["full", "modified"])
def test_a_dkt_run_through_the_one_pass_terms_equals_the_assembled_run(monkeypatch, newton):
    """A cantilever of 32 triangles falling under gravity, 12 steps: positions, energies and momenta
    through ``motion_terms`` (no mass assembled for the residual, the records from the converged
    iterate) equal those through the assembled mass matrix to 1e-10."""
    def run():
        model = Model(rectangle_triangles(4, 4, 1.0, 1.0, pattern="/"), "dkt-spacar", SEC, "CFFF", "full")
        return integrate(model, DynamicSettings(dt=5e-4, t_end=6e-3, newton=newton), gravity=(0, 0, -9.81))

    one = run()
    monkeypatch.setattr(PlateSystem, "motion_terms", PlateSystem._assembled_motion_terms)
    ref = run()
    assert one.iterations == ref.iterations
    assert _rel(np.array(ref.q), np.array(one.q)) < 1e-10
    for key in ("kinetic", "strain", "gravity", "momentum", "angular_momentum"):
        a, b = np.array(getattr(ref, key)), np.array(getattr(one, key))
        assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max(), key
    assert np.abs(np.array(ref.q[-1]) - np.array(ref.q[0])).max() > 1e-6  # it moved
