"""The compiled (Numba) element kernels equal the NumPy reference kernels.

Energy, force and tangent per cell, to 1e-12 relative, at random states about the reference and
at large rotations, for every option of the element; ``FLEXPLATE_KERNELS`` selects the path; the
result does not depend on the thread count. The NumPy kernels are themselves checked against
finite differences of the energy (tests/test_ancf_elements.py), so this closes the chain.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flexplate.elements import compiled
from flexplate.elements.ancf.thin import ANCFThinPlate
from flexplate.errors import InputError
from flexplate.material import Material, Section
from flexplate.mesh import rectangle_quads

pytest.importorskip("numba")

SEC = Section(Material(2.0e5, 0.3, 7.8), 0.02)


def _both(el, q, monkeypatch, want_tangent=True):
    monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
    ref = el._kernel(q, want_tangent)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    return ref, el._kernel(q, want_tangent)


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(a).max()


def _states(el, rng):
    """A perturbed reference, and a large rigid rotation and translation of a deformed state."""
    q0 = el.initial_coordinates()
    small = q0 + 0.02 * rng.standard_normal(q0.shape)
    Q = Rotation.from_rotvec(rng.standard_normal(3) * 2.0).as_matrix()
    big = el.rigid_transform(q0 + 0.05 * rng.standard_normal(q0.shape), Q, (3.0, -1.0, 2.0))
    return {"perturbed": small, "rotated": big}


def _assert_kernels_equal(el, monkeypatch, seed):
    """Compiled = NumPy (energy, force, tangent) at the states of ``_states``; the force-only
    call gives the same energy and force bit for bit."""
    for name, q in _states(el, np.random.default_rng(seed)).items():
        (W0, f0, K0), (W1, f1, K1) = _both(el, q, monkeypatch)
        for what, a, b in (("energy", W0, W1), ("force", f0, f1), ("tangent", K0, K1)):
            assert _rel(a, b) < 1e-12, (name, what, _rel(a, b))
        (W2, f2, K2) = el._kernel(q, want_tangent=False)
        assert K2 is None and np.array_equal(W2, W1) and np.array_equal(f2, f1)


@pytest.mark.parametrize("curvature", ["eq39", "unit-normal"])
@pytest.mark.parametrize("gauss", [None, 3])
def test_ancf_tp_compiled_kernel_equals_the_numpy_kernel(monkeypatch, curvature, gauss):
    _assert_kernels_equal(ANCFThinPlate(rectangle_quads(4, 3, 1.0, 0.7), SEC, gauss=gauss, curvature=curvature),
                          monkeypatch, 7)


@pytest.mark.parametrize("element", ["ancf-fp", "ancf-fp-nl"])
@pytest.mark.parametrize("gauss", [None, (3, 2)])
def test_ancf_fp_compiled_kernel_equals_the_numpy_kernel(monkeypatch, element, gauss):
    """The fully parametrized plates (the isotropic 3-D law and the decoupled plane-stress one),
    with the default 4 x 4 x 3 points and a reduced rule; and their rigid motions strain free."""
    from flexplate.elements.base import element_class

    el = element_class(element)(rectangle_quads(4, 3, 1.0, 0.7), SEC, gauss=gauss)
    _assert_kernels_equal(el, monkeypatch, 11)
    Q = Rotation.from_rotvec((0.3, -1.2, 2.0)).as_matrix()
    W, f, _ = el._kernel(el.rigid_transform(el.initial_coordinates(), Q, (1.0, 2.0, 3.0)))
    K0 = el._kernel(el.initial_coordinates())[2]
    assert np.abs(W).max() < 1e-25 and np.abs(f).max() < 1e-10 * np.abs(K0).max()


def test_the_compiled_kernel_keeps_rigid_motions_strain_free(monkeypatch):
    """An invariance of its own: a rigid motion of the reference has zero energy and force."""
    el = ANCFThinPlate(rectangle_quads(3, 2, 1.0, 0.5), SEC)
    Q = Rotation.from_rotvec((0.3, -1.2, 2.0)).as_matrix()
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    W, f, _ = el._kernel(el.rigid_transform(el.initial_coordinates(), Q, (1.0, 2.0, 3.0)))
    W0, f0, K0 = el._kernel(el.initial_coordinates())
    assert np.abs(W).max() < 1e-25 and np.abs(f).max() < 1e-10 * np.abs(K0).max()


def test_the_result_does_not_depend_on_the_thread_count():
    from flexplate.elements.compiled import ancf_thin as jit

    el = ANCFThinPlate(rectangle_quads(6, 5), SEC)
    q = _states(el, np.random.default_rng(3))["rotated"]
    e, n, k = np.ascontiguousarray(el._vectors(q)), el.mesh.n_cells, 3 * el.n_vectors
    out = []
    for nt in (1, 2, 7):
        W, f, K = np.empty(n), np.empty((n, k)), np.empty((n, k, k))
        jit.cells(el.Phi, e, np.ascontiguousarray(el.weights), el.D_membrane, el.D_bending, 3.0, True, W, f, K, nt)
        out.append((W, f, K))
    for other in out[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(out[0], other))


def test_a_non_finite_state_gives_non_finite_cells_quietly(monkeypatch):
    """The callers name the element whose force is not finite (analysis.dynamic)."""
    el = ANCFThinPlate(rectangle_quads(2, 2), SEC)
    q = el.initial_coordinates()
    q[5] = np.nan
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    _, f, _ = el._kernel(q)
    bad = ~np.all(np.isfinite(f), axis=1)
    assert bad.any() and not bad.all()


def test_a_degenerate_surface_gives_non_finite_cells_not_an_exception(monkeypatch):
    """Every coordinate zero: r_x = r_y = 0, |r_x x r_y| = 0 at every point; the compiled kernel
    divides by it as NumPy does (inf/nan, no ZeroDivisionError: error_model numpy), so that a
    diverging Newton iterate fails its step quietly and the step is cut."""
    el = ANCFThinPlate(rectangle_quads(2, 2), SEC)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    with np.errstate(all="ignore"):
        _, f, K = el._kernel(np.zeros(el.n_dofs))
    assert not np.isfinite(f).any() and not np.isfinite(K).all()


def test_flexplate_kernels_selects_the_path(monkeypatch):
    monkeypatch.setenv("FLEXPLATE_KERNELS", "numpy")
    assert not compiled.enabled()
    monkeypatch.setenv("FLEXPLATE_KERNELS", "compiled")
    assert compiled.enabled() and compiled.enabled(1)
    monkeypatch.delenv("FLEXPLATE_KERNELS")  # auto: the NumPy kernel for calls over fewer cells
    assert compiled.enabled(compiled.MIN_CELLS) and not compiled.enabled(compiled.MIN_CELLS - 1)
    monkeypatch.setenv("FLEXPLATE_KERNELS", "fortran")
    with pytest.raises(InputError, match=r"FLEXPLATE_KERNELS = 'fortran' is not allowed; allowed: auto, compiled, numpy"):
        compiled.enabled()


def test_strain_energy_after_a_force_evaluation_is_that_states():
    """The energy a time step records comes from the force evaluation of the same state when
    there was one: equal to a fresh evaluation, and recomputed for any other state (the memo
    is keyed by the coordinates' values, not by the array)."""
    from flexplate.material import Material, Section
    from flexplate.mesh import rectangle_quads
    from flexplate.model import Model

    el = Model(rectangle_quads(3, 2, 1.0, 0.5), "ancf-tp", Section(Material(1e5, 0.3, 1.0), 0.01), "FFFF", "full").kernel
    rng = np.random.default_rng(5)
    q0 = el.initial_coordinates()
    qa, qb = q0 + 1e-2 * rng.standard_normal(q0.shape), q0 + 1e-2 * rng.standard_normal(q0.shape)
    fresh_a, fresh_b = el._kernel(qa, False)[0], el._kernel(qb, False)[0]
    el.internal_force(qa)
    assert np.array_equal(el.strain_energy(qa), fresh_a)
    assert np.array_equal(el.strain_energy(qb), fresh_b)
    q = qa.copy()
    el.force_and_tangent(q)
    q[0] += 1e-3  # the caller's array changed in place after the evaluation
    assert np.array_equal(el.strain_energy(q), el._kernel(q, False)[0])
    assert not np.array_equal(el.strain_energy(q), fresh_a)


@pytest.mark.parametrize("element,pattern", [("ancf-tp", None), ("dkt-spacar", "/"), ("dkt-batoz", "diamond")])
def test_a_uniform_modal_analysis_does_not_load_numba(element, pattern):
    """The reference state of a uniform mesh is one cell per translation class (one for quads, two
    to four for the triangle patterns), evaluated by NumPy (``compiled.few_cells``): a one-shot
    modal analysis, and `flexplate reproduce`, neither load nor compile the kernels; the
    frequencies are those of the compiled path."""
    import subprocess
    import sys

    # above REFERENCE_NUMPY_CELLS, so that cell by cell the reference state runs compiled
    mesh = "rectangle_quads(17)" if pattern is None else f"rectangle_triangles(12, pattern={pattern!r})"
    code = ("import sys\nfrom flexplate.material import Material, Section\n"
            "from flexplate.mesh import rectangle_quads, rectangle_triangles\nfrom flexplate.model import Model\n"
            "from flexplate.analysis.modal import modal, ModalSettings\n"
            f"m = Model({mesh}, {element!r}, Section(Material(1.0, 0.3, 1.0), 0.01), 'CCCC', 'transverse', "
            "congruent_cells={congruent})\n"
            "print(repr(list(modal(m, ModalSettings(3)).omega)), 'numba' in sys.modules)\n")
    out = {}
    for congruent in (True, False):
        r = subprocess.run([sys.executable, "-c", code.format(congruent=congruent)], capture_output=True, text=True,
                           check=True, env={**__import__("os").environ, "FLEXPLATE_KERNELS": "auto"})
        omega, loaded = r.stdout.strip().rsplit(" ", 1)
        out[congruent] = (np.array(eval(omega)), loaded == "True")
    assert out[True][1] is False and out[False][1] is True  # cell by cell, 288 cells or more: compiled
    np.testing.assert_allclose(out[True][0], out[False][0], rtol=1e-10)


@pytest.mark.slow
def test_reproduce_neither_loads_nor_compiles_the_kernels(tmp_path):
    """`flexplate reproduce` evaluates small meshes at their reference state (and the HOTINT
    emulation's finite differences about it) once per table: by NumPy, so that a fresh install's
    main job does not compile the kernels (Tables 1 and 2 are the ancf-fp ones)."""
    import subprocess
    import sys

    code = ("import sys\nfrom flexplate.cli import main\n"
            f"rc = main(['reproduce', '--quick', '--tables', '1,2', '--out', {str(tmp_path / 'r')!r}])\n"
            "print(rc, 'numba' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                       env={**__import__("os").environ, "FLEXPLATE_KERNELS": "auto"})
    assert r.stdout.strip().splitlines()[-1] == "0 False"


@pytest.mark.parametrize("kind", ["triangles", "quads"])
def test_the_compiled_class_scatter_equals_the_numpy_one(kind, monkeypatch):
    """``Assembler.add_class_matrices`` (a reference state's translation classes) by the compiled
    loop and by ``np.add.at`` over the gathered cell matrices: the same data to the last bit, by
    chunks and whole, with a keep mask that drops single coordinates and whole nodes."""
    from flexplate import assembly
    from flexplate.mesh import rectangle_triangles

    mesh = rectangle_triangles(7, 5, 1.0, 1.0) if kind == "triangles" else rectangle_quads(7, 5, 1.0, 1.0)
    nd = 6 if kind == "triangles" else 9
    rng = np.random.default_rng(5)
    keep = rng.random(len(mesh.nodes) * nd) > 0.2
    keep[:nd] = False
    k = mesh.cells.shape[1] * nd
    classes = rng.integers(0, 3, len(mesh.cells))
    Kc = rng.standard_normal((3, k, k))
    monkeypatch.setattr(assembly, "COMPILED_PATTERN_NNZ", 0)
    A = assembly.Assembler.from_cells(mesh.cells, len(mesh.nodes), nd, keep)
    out = {}
    for choice in ("numpy", "compiled"):
        monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
        whole, chunks = A.new_data(), A.new_data()
        A.add_class_matrices(whole, Kc, classes)
        for c0 in range(0, len(mesh.cells), 7):
            A.add_class_matrices(chunks, Kc, classes, slice(c0, min(c0 + 7, len(mesh.cells))))
        assert np.array_equal(whole[:-1], chunks[:-1])
        out[choice] = whole[:-1]
    assert np.array_equal(out["numpy"], out["compiled"])
    ref = A.matrix(Kc[classes])
    assert np.array_equal(ref.data, out["compiled"]) and np.abs(ref.data).max() > 1.0


@pytest.mark.parametrize("kind", ["triangles", "quads"])
def test_the_compiled_csr_pattern_equals_the_numpy_one(kind, monkeypatch):
    """The assembler's column indices by the compiled loop and by the NumPy gathers, with a keep
    mask that drops single coordinates and whole nodes; and the assembled matrix against a COO
    sum of the same element matrices."""
    import scipy.sparse as sp

    from flexplate import assembly
    from flexplate.mesh import rectangle_triangles

    mesh = rectangle_triangles(7, 5, 1.0, 1.0) if kind == "triangles" else rectangle_quads(7, 5, 1.0, 1.0)
    nd = 6 if kind == "triangles" else 9
    rng = np.random.default_rng(3)
    keep = rng.random(len(mesh.nodes) * nd) > 0.2
    keep[:nd] = False
    out = {}
    for choice in ("numpy", "compiled"):
        monkeypatch.setenv("FLEXPLATE_KERNELS", choice)
        monkeypatch.setattr(assembly, "COMPILED_PATTERN_NNZ", 0)
        A = assembly.Assembler.from_cells(mesh.cells, len(mesh.nodes), nd, keep)
        out[choice] = (A._indices.copy(), A._indptr.copy())
    assert np.array_equal(out["numpy"][0], out["compiled"][0])
    assert np.array_equal(out["numpy"][1], out["compiled"][1])
    k = mesh.cells.shape[1] * nd
    Ke = rng.standard_normal((len(mesh.cells), k, k))
    dofs = (mesh.cells[:, :, None] * nd + np.arange(nd)).reshape(len(mesh.cells), -1)
    rows, cols = np.broadcast_to(dofs[:, :, None], Ke.shape), np.broadcast_to(dofs[:, None, :], Ke.shape)
    full = sp.coo_matrix((Ke.ravel(), (rows.ravel(), cols.ravel())), shape=(keep.size,) * 2).tocsr()
    ref = full[keep][:, keep].toarray()
    assert np.abs(A.matrix(Ke).toarray() - ref).max() <= 1e-12 * np.abs(ref).max()
