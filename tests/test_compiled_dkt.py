"""The compiled (Numba) kernels of the large-rotation triangles equal the NumPy reference kernels.

``dkt-spacar`` and ``dkt-batoz``: energy, force and tangent per cell, to 1e-12 relative, for every
drilling option, at random states about the reference, at large rotations (near pi, and in
re-based frames) and at rotation vectors beyond the series limit of the exponential map; the
result does not depend on the thread count; ``FLEXPLATE_KERNELS`` selects the path. The NumPy
kernels are checked against finite differences of the energy (tests/test_dkt_element.py), so
this closes the chain.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexplate.elements import compiled
from flexplate.elements.dkt.batoz import DKTBatoz
from flexplate.elements.dkt.spacar import DKTSpacar
from flexplate.material import Material, Section
from flexplate.mesh import Mesh, rectangle_triangles

pytest.importorskip("numba")

SEC = Section(Material(2.0e5, 0.3, 7.8), 0.02)
ELEMENTS = [DKTSpacar, DKTBatoz]
DRILLING = [1.0, 0.0, 0.01]


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(a).max()


def _kernels(el, q, monkeypatch, choice):
    monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
    f, K = el.force_and_tangent(q)
    return el.strain_energy(q), f, K, el.internal_force(q)


def _states(el, rng):
    """A perturbed reference; a large rigid rotation of a deformed state; a rotation by nearly pi;
    rotation vectors of 2.5-3 rad (beyond the series limit 2 of the exponential map)."""
    q0 = el.initial_coordinates()
    deformed = q0 + 0.05 * rng.standard_normal(q0.shape)
    axis = rng.standard_normal(3)
    near_pi = Rotation.from_rotvec(3.1 * axis / np.linalg.norm(axis)).as_matrix()
    big = q0 + 0.02 * rng.standard_normal(q0.shape)
    psi = big.reshape(-1, 6)[:, 3:]
    psi += 2.75 * (v := rng.standard_normal(psi.shape)) / np.linalg.norm(v, axis=1, keepdims=True)
    return {"perturbed": q0 + 0.02 * rng.standard_normal(q0.shape),
            "rotated": el.rigid_transform(deformed, Rotation.from_rotvec(2.0 * axis).as_matrix(), (3.0, -1.0, 2.0)),
            "near pi": el.rigid_transform(deformed, near_pi, (0.0, 0.0, 0.0)),
            "beyond the series": big}


def _assert_equal(el, q, monkeypatch, label):
    ref = _kernels(el, q, monkeypatch, "numpy")
    out = _kernels(el, q, monkeypatch, "compiled")
    for what, a, b in zip(("energy", "force", "tangent", "force alone"), ref, out):
        assert _rel(a, b) < 1e-12, (el.name, el.drilling, label, what, _rel(a, b))
    assert np.abs(ref[0]).max() > 0 and np.abs(ref[1]).max() > 0  # a state that strains


@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("cls", ELEMENTS)
@pytest.mark.parametrize("drilling", DRILLING)
def test_compiled_dkt_kernel_equals_the_numpy_kernel(monkeypatch, cls, drilling, bending_strain):
    el = cls(rectangle_triangles(3, 2, 1.0, 0.7, pattern="/"), SEC, drilling=drilling, bending_strain=bending_strain)
    for label, q in _states(el, np.random.default_rng(11)).items():
        _assert_equal(el, q, monkeypatch, label)


@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("cls", ELEMENTS)
def test_compiled_opt_membrane_equals_the_numpy_one(monkeypatch, cls, bending_strain):
    """``membrane = "andes"`` (elements/dkt/andes.py): every state of the kernel test, and after a
    re-base."""
    el = cls(rectangle_triangles(3, 2, 1.0, 0.7, pattern="diamond"), SEC, bending_strain=bending_strain,
             membrane="andes")
    states = _states(el, np.random.default_rng(19))
    for label, q in states.items():
        _assert_equal(el, q, monkeypatch, label)
    q1, frames = el.rebase(states["rotated"])
    el.set_state(frames)
    _assert_equal(el, q1 + 0.01, monkeypatch, "rebased")


@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("cls", ELEMENTS)
def test_compiled_dkt_kernel_equals_the_numpy_kernel_in_rebased_frames(monkeypatch, cls, bending_strain):
    """``NodeRotations``: after a re-base (frames turned, rotation vectors zeroed) both kernels
    read the element's current frames."""
    el = cls(rectangle_triangles(2, 3, 0.8, 1.0, pattern="diamond"), SEC, bending_strain=bending_strain)
    rng = np.random.default_rng(5)
    q0 = el.initial_coordinates()
    q = el.rigid_transform(q0 + 0.05 * rng.standard_normal(q0.shape), Rotation.from_rotvec((1.0, -2.0, 0.5)).as_matrix(),
                           (1.0, 1.0, 0.0))
    q1, frames = el.rebase(q)
    el.set_state(frames)
    assert not np.allclose(el.frames, el.frames0)
    _assert_equal(el, q1, monkeypatch, "rebased")
    _assert_equal(el, q1 + 0.02 * rng.standard_normal(q1.shape), monkeypatch, "rebased, perturbed")


@pytest.mark.parametrize("bending_strain", ["eq2", "unit-edge"])
@pytest.mark.parametrize("cls", ELEMENTS)
def test_the_compiled_dkt_kernel_keeps_rigid_motions_strain_free(monkeypatch, cls, bending_strain):
    """An invariance of its own: a rigid motion of the reference has no energy and no force."""
    el = cls(rectangle_triangles(3, 3, pattern="/"), SEC, bending_strain=bending_strain)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    Q = Rotation.from_rotvec((0.3, -1.2, 2.9)).as_matrix()
    q = el.rigid_transform(el.initial_coordinates(), Q, (1.0, 2.0, 3.0))
    _, K0 = el.force_and_tangent(el.initial_coordinates())
    assert np.abs(el.strain_energy(q)).max() < 1e-20 * np.abs(K0).max()
    assert np.abs(el.internal_force(q)).max() < 1e-10 * np.abs(K0).max()


def test_the_dkt_result_does_not_depend_on_the_thread_count():
    """Stiffness and inertia kernels, bit for bit, on 1, 2 and 7 threads."""
    from flexplate.elements.compiled import dkt, dkt_inertia

    el = DKTSpacar(rectangle_triangles(5, 4, pattern="/"), SEC)
    q = _states(el, np.random.default_rng(3))["rotated"]
    cn, L, Sm, Sb, kd, Wr, Wi = dkt._arrays(el)
    x, n, m = np.ascontiguousarray(el.gather(q)), el.mesh.n_cells, el.mesh.n_nodes
    psi = np.ascontiguousarray(q.reshape(-1, 6)[:, 3:])
    out = []
    for nt in (1, 2, 7):
        E, dE, ddE = np.empty((m, 3, 3)), np.empty((m, 3, 3, 3)), np.empty((m, 3, 3, 3, 3))
        dkt.node_axes(psi, el.frames, dkt.COEFFS, dkt.LIMIT, 2, E, dE, ddE, nt)
        W, f, K = np.empty(n), np.empty((n, 18)), np.empty((n, 18, 18))
        dkt.cells(cn, x, E, dE, ddE, L, Sm, Sb, kd, Wr, Wi, True, True, W, f, K, nt, False, False, dkt._NO_ANDES)
        TC, Wm = dkt_inertia._inertia_arrays(el)
        inertia = [np.empty((n, 18, 18)), np.empty((n, 18)), np.empty((n, 18, 18)), np.empty((n, 18)),
                   np.empty((n, 18, 18)), np.empty((n, 18)), np.empty((n, 18)), np.empty(n), np.empty((n, 18))]
        w = np.ascontiguousarray(x.reshape(-1, 3, 6)[..., 3:])
        dkt_inertia.inertia(cn, E, dE, ddE, TC, Wm, x, w, np.cos(x), np.sin(x), np.array([0.0, 1.0, -9.81]),
                            np.ones(9, dtype=np.bool_), *inertia, nt)
        out.append((E, dE, ddE, W, f, K, *inertia))
    for other in out[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(out[0], other))


def test_flexplate_kernels_selects_the_dkt_path(monkeypatch):
    """``numpy`` never calls the compiled kernel; ``auto`` calls it from ``MIN_CELLS`` cells on."""
    from flexplate.elements.compiled import dkt

    calls = []
    real = dkt.kernel
    monkeypatch.setattr(dkt, "kernel", lambda *a: calls.append(1) or real(*a))
    one = DKTSpacar(Mesh(np.array([[0.0, 0.0], [1.0, 0.0], [0.2, 0.9]]), np.array([[0, 1, 2]])), SEC)
    two = DKTSpacar(rectangle_triangles(1, pattern="/"), SEC)
    assert two.mesh.n_cells == compiled.MIN_CELLS
    for el, choice, expected in ((one, "auto", 0), (two, "auto", 1), (two, "numpy", 0), (one, "compiled", 1)):
        monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
        calls.clear()
        el.force_and_tangent(el.initial_coordinates() + 1e-3)
        assert len(calls) == expected, (el.mesh.n_cells, choice)


def _inertia(el, q, v, g, monkeypatch, choice):
    monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
    return (el.mass(q), el.convective_force(q, v), el.convective_tangent(q, v), *el.gravity_force(q, g))


@pytest.mark.parametrize("cls", ELEMENTS)
def test_compiled_dkt_inertia_equals_the_numpy_inertia(monkeypatch, cls):
    """Mass (26), convective force (28) and its velocity tangent, gravity force and its stiffness,
    at every state of the kernel test and in re-based frames."""
    el = cls(rectangle_triangles(3, 2, 1.0, 0.7, pattern="diamond"), SEC)
    rng = np.random.default_rng(13)
    states = _states(el, rng)
    q1, frames = el.rebase(states["rotated"])
    for label, q in [*states.items(), ("rebased", q1)]:
        if label == "rebased":
            el.set_state(frames)
        v = rng.standard_normal(q.shape)
        ref = _inertia(el, q, v, (0.3, -1.0, -9.81), monkeypatch, "numpy")
        out = _inertia(el, q, v, (0.3, -1.0, -9.81), monkeypatch, "compiled")
        for what, a, b in zip(("mass", "convective", "convective tangent", "gravity", "gravity stiffness"), ref, out):
            assert np.abs(a).max() > 0 and _rel(a, b) < 1e-12, (label, what, _rel(a, b))


@pytest.mark.parametrize("cls", ELEMENTS)
def test_compiled_dkt_rotating_frame_terms_equal_the_numpy_ones(monkeypatch, cls):
    """The Coriolis matrix and the field quadratic (the centrifugal potential with its gradient
    and Hessian) of a spinning frame, at large rotations and in re-based frames."""
    el = cls(rectangle_triangles(2, 3, 0.7, 1.0, pattern="/"), SEC)
    rng = np.random.default_rng(17)
    omega = np.array([0.4, -1.3, 2.2])
    n = omega / np.linalg.norm(omega)
    P = 4.84 * (np.eye(3) - np.outer(n, n))  # Omega^2 times the projection normal to the spin axis
    states = _states(el, rng)
    q1, frames = el.rebase(states["near pi"])
    for label, q in [*states.items(), ("rebased", q1)]:
        if label == "rebased":
            el.set_state(frames)
        ref, out = [], []
        for choice, res in (("numpy", ref), ("compiled", out)):
            monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
            res.extend([el.gyroscopic(q, omega), *el.field_quadratic(q, P)])
        for what, a, b in zip(("coriolis", "potential", "gradient", "hessian"), ref, out):
            assert np.abs(a).max() > 0 and _rel(a, b) < 1e-12, (label, what, _rel(a, b))


def test_the_kept_axes_follow_the_state(monkeypatch):
    """The axes kept for the last state are used again only for the same element, coordinates and
    frames: a coordinate changed in place, frames changed in place or re-set, another element at
    the same coordinates, each give the NumPy kernel's force."""
    mesh = rectangle_triangles(2, 2, pattern="/")
    el, other = DKTSpacar(mesh, SEC), DKTBatoz(mesh, SEC)
    q = _states(el, np.random.default_rng(23))["rotated"]

    def check(e):
        monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
        f = e.internal_force(q)
        monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
        assert _rel(e.internal_force(q), f) < 1e-12

    check(el)
    q[9] += 0.3  # a rotation coordinate, in place
    check(el)
    el.frames[0] = Rotation.from_rotvec((0.0, 0.4, 0.0)).as_matrix() @ el.frames[0]  # in place
    check(el)
    el.set_state(el.rebase(q)[1])
    check(el)
    check(other)


MOTION_KEYS = ("energy", "force", "convective", "mass_a", "mass_v", "gravity", "gravity_potential", "inertia",
               "tangent", "convective_tangent", "mass", "gravity_stiffness")


@pytest.mark.parametrize("options", [{}, {"bending_strain": "unit-edge"}, {"membrane": "andes"}])
@pytest.mark.parametrize("cls", ELEMENTS)
def test_compiled_dkt_motion_terms_equal_the_numpy_ones(monkeypatch, cls, options):
    """The one-pass terms of a time step's iteration (``motion_terms``: energy, internal and
    convective force, ``M a`` and ``M v`` without the mass, gravity with its potential and, with the
    tangent, the matrices), compiled = NumPy to 1e-12 at every state of the kernel test (large
    rotations, beyond the series) and in re-based frames, with and without gravity, for each
    element option that changes the stiffness kernel."""
    el = cls(rectangle_triangles(3, 2, 1.0, 0.7, pattern="diamond"), SEC, **options)
    rng = np.random.default_rng(29)
    states = _states(el, rng)
    q1, frames = el.rebase(states["near pi"])
    for label, q in [*states.items(), ("rebased", q1)]:
        if label == "rebased":
            el.set_state(frames)
        v, a = rng.standard_normal(q.shape), rng.standard_normal(q.shape)
        for g, tangent, split in (((0.3, -1.0, -9.81), True, True), ((0.3, -1.0, -9.81), False, True),
                                  ((0.3, -1.0, -9.81), True, False), (None, False, False), (None, True, True)):
            res = {}
            for choice in ("numpy", "compiled"):
                monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
                res[choice] = el.motion_terms(q, v, a, g, tangent, split)
            monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
            assert res["numpy"]["energy"] is None  # (the NumPy path leaves it to strain_energy)
            res["numpy"]["energy"] = el.strain_energy(q)
            for key in MOTION_KEYS:
                ref, out = res["numpy"][key], res["compiled"][key]
                if ref is None:
                    assert out is None, (label, key, g, tangent, split)
                    continue
                assert np.abs(ref).max() > 0 and _rel(ref, out) < 1e-12, (label, key, g, tangent, _rel(ref, out))
            if not split:  # the residual's inertia in one product: M a + h - f_g of the separate terms
                monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
                sep = el.motion_terms(q, v, a, g, False, True)
                want = sep["mass_a"] + sep["convective"] - (0.0 if g is None else sep["gravity"])
                assert _rel(want, res["compiled"]["inertia"]) < 1e-12
            monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
            assert _rel(el.mass(q) @ el.gather(v)[..., None], el.mass_times(q, v)[..., None]) < 1e-12


@pytest.mark.parametrize("choice", ["numpy", "compiled"])
def test_the_dkt_gravity_potential_per_cell_has_the_gravity_force_as_gradient(monkeypatch, choice):
    """``gravity_potentials`` (per cell, for the energy balance of a step) against central
    differences: ``dV/dq . dq = -f_g . dq`` along a random direction at a large rotation, and the
    cells sum to ``gravity_potential``."""
    monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
    el = DKTSpacar(rectangle_triangles(3, 3, 1.0, 0.8, pattern="/"), SEC)
    rng = np.random.default_rng(31)
    q = _states(el, rng)["rotated"]
    dq, g, eps = rng.standard_normal(q.shape), (0.5, 2.0, -9.81), 1e-6
    V = lambda x: float(np.sum(el.gravity_potentials(x, g)))  # noqa: E731
    slope = (V(q + eps * dq) - V(q - eps * dq)) / (2 * eps)
    f = el.gravity_force(q, g)[0]
    work = float(np.sum(f * el.gather(dq)))
    assert abs(slope + work) < 1e-7 * abs(work)
    assert el.gravity_potential(q, g) == pytest.approx(V(q), rel=1e-14)
