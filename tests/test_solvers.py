"""Solver backends, chunked assembly and the scaled eigenproblem."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flexplate import solvers
from flexplate.analysis.modal import ModalSettings, modal
from flexplate.analysis.static import linear_static
from flexplate.assembly import Assembler
from flexplate.errors import InputError
from flexplate.mesh import rectangle_quads, rectangle_triangles
from flexplate.model import Model

CONCRETE = [b for b in solvers.BACKENDS if b != "auto"]


def _same(A, B):
    A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    return (A.shape == B.shape and np.array_equal(A.indptr, B.indptr) and np.array_equal(A.indices, B.indices)
            and np.array_equal(A.data, B.data))


@pytest.fixture(scope="module")
def models():
    from flexplate.material import Material, Section

    sec = Section(Material(E=1.0, nu=0.3, rho=1.0), thickness=0.01)
    return {
        ("dkt-spacar", "FFFF"): Model(rectangle_triangles(10, pattern="/"), "dkt-spacar", sec, "FFFF"),
        ("ancf-tp", "CCCC"): Model(rectangle_quads(8), "ancf-tp", sec, "CCCC"),
    }


@pytest.fixture(scope="module")
def reference(models):
    return {k: modal(m, ModalSettings(n_modes=10, solver="scipy", scale=False)) for k, m in models.items()}


@pytest.mark.parametrize("backend", CONCRETE)
def test_backend_gives_the_same_frequencies(backend, models, reference):
    if not solvers.available(backend):
        pytest.skip(f"solver backend {backend!r} is not installed here")
    for key, m in models.items():
        r = modal(m, ModalSettings(n_modes=10, solver=backend))
        assert r.timings["backend"] == backend
        assert r.rigid_modes == reference[key].rigid_modes
        np.testing.assert_allclose(r.omega, reference[key].omega, rtol=1e-9)


@pytest.mark.parametrize("backend", CONCRETE)
def test_backend_solves_matrices_and_blocks(backend, models):
    if not solvers.available(backend):
        pytest.skip(f"solver backend {backend!r} is not installed here")
    m = models[("ancf-tp", "CCCC")]
    K, M = m.reduced_matrices()
    A = (K + M).tocsc()
    b = np.random.default_rng(1).standard_normal((A.shape[0], 3))
    solve = solvers.factorize(A, backend)
    x = solve(b)
    assert x.shape == b.shape
    np.testing.assert_allclose(A @ x, b, atol=1e-8 * np.abs(b).max())
    np.testing.assert_allclose(solve(b[:, 1]), x[:, 1], rtol=1e-10, atol=1e-14)


def test_auto_is_the_best_installed_and_default_overrides():
    best = solvers.resolve("auto")
    assert best == solvers.installed()[0] if solvers.installed()[0] != "slepc" else True
    assert best in solvers.AUTO_ORDER
    try:
        solvers.set_default("scipy")
        assert solvers.resolve("auto") == "scipy"
    finally:
        solvers.set_default("auto")
    assert solvers.resolve("auto") == best


def test_unknown_and_missing_backends_are_named():
    with pytest.raises(InputError, match="allowed"):
        solvers.factorize(sp.eye(3, format="csc"), "umfpack")
    missing = [b for b in CONCRETE if not solvers.available(b)]
    if not missing:
        pytest.skip("every backend is installed here")
    with pytest.raises(InputError, match="not installed"):
        solvers.factorize(sp.eye(3, format="csc"), missing[0])


def test_auto_falls_back_on_an_indefinite_matrix():
    A = sp.diags([2.0, -1.0, 3.0], format="csc")
    x = solvers.factorize(A, "auto")(np.ones(3))
    np.testing.assert_allclose(A @ x, np.ones(3))
    chol = [b for b in ("cholmod", "cholespy", "pardiso") if solvers.available(b)]
    B = sp.diags([2.0, -1.0, 3.0] * 20, format="csc")
    for b in chol:  # a named Cholesky backend either says so or (CHOLMOD's LDL') solves correctly
        try:
            x = solvers.factorize(B, b)(np.ones(60))
        except solvers.NotPositiveDefiniteError:
            continue
        np.testing.assert_allclose(B @ x, np.ones(60))


def test_unsymmetric_matrices_never_reach_a_cholesky_backend(monkeypatch):
    """A stand-in Cholesky backend that, like CHOLMOD, reads one triangle: under auto an unsymmetric
    matrix (a follower load's tangent, a gyroscopic dynamic step) goes to SuperLU and is solved
    exactly; a named Cholesky backend refuses it; a symmetric matrix still reaches the backend."""
    import scipy.sparse.linalg as spla

    calls = []

    def lower_triangle_only(A):
        calls.append(A.shape)
        return spla.factorized(sp.csc_matrix(sp.tril(A) + sp.tril(A, -1).T))

    monkeypatch.setitem(solvers._FACTORIZERS, "cholmod", lower_triangle_only)
    monkeypatch.setattr(solvers, "available", lambda b: b in ("scipy", "cholmod"))
    A = sp.csc_matrix(np.array([[4.0, 1.0, 0.0], [0.5, 3.0, 0.2], [0.0, 0.0, 2.0]]))
    b = np.array([1.0, 2.0, 3.0])
    assert solvers.resolve("auto") == "cholmod" and solvers.asymmetry(A) == pytest.approx(0.125)
    np.testing.assert_allclose(A @ solvers.factorize(A, "auto")(b), b, rtol=1e-14)
    assert calls == []
    with pytest.raises(solvers.NotSymmetricError, match="the cholmod backend factorizes symmetric matrices only"):
        solvers.factorize(A, "cholmod")
    S = sp.csc_matrix(A + A.T)
    np.testing.assert_allclose(S @ solvers.factorize(S, "auto")(b), b, rtol=1e-14)
    assert calls == [(3, 3)]


def test_a_nearly_symmetric_newton_tangent_reaches_a_named_cholesky_backend(monkeypatch):
    """Newton's tangents (symmetrize_below): a named Cholesky backend factorizes the symmetric part
    of a matrix whose asymmetry is at most the bound, and still refuses a larger one; auto keeps
    SuperLU on the matrix itself."""
    import scipy.sparse.linalg as spla

    calls = []

    def lower_triangle_only(A):
        calls.append(solvers.asymmetry(A))
        return spla.factorized(sp.csc_matrix(sp.tril(A) + sp.tril(A, -1).T))

    monkeypatch.setitem(solvers._FACTORIZERS, "cholmod", lower_triangle_only)
    monkeypatch.setattr(solvers, "available", lambda b: b in ("scipy", "cholmod"))
    S = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.2], [0.0, 0.2, 2.0]])
    E = np.zeros((3, 3))
    E[0, 1], E[1, 0] = 1e-7, -1e-7  # relative asymmetry 5e-8: the rotation-vector DKT tangent's order
    A = sp.csc_matrix(S + E)
    b = np.array([1.0, 2.0, 3.0])
    x = solvers.factorize(A, "cholmod", symmetrize_below=solvers.NEWTON_SYMMETRIZE_RTOL)(b)
    np.testing.assert_allclose(S @ x, b, rtol=1e-14)  # the symmetric part's solution
    assert calls == [0.0]
    with pytest.raises(solvers.NotSymmetricError):
        solvers.factorize(A, "cholmod")
    with pytest.raises(solvers.NotSymmetricError):
        solvers.factorize(sp.csc_matrix(S + 1e3 * E), "cholmod", symmetrize_below=solvers.NEWTON_SYMMETRIZE_RTOL)
    np.testing.assert_allclose(A @ solvers.factorize(A, "auto", solvers.NEWTON_SYMMETRIZE_RTOL)(b), b, rtol=1e-14)
    assert calls == [0.0]


@pytest.mark.skipif(not any(solvers.available(b) for b in ("cholmod", "cholespy")),
                    reason="no Cholesky backend installed (CHOLMOD or cholespy)")
def test_nonlinear_dkt_rollup_with_a_named_cholesky_backend():
    """The rotation-vector DKT tangent is unsymmetric away from equilibrium (1e-7): with a named
    Cholesky backend the roll-up converges to the same path as with SuperLU."""
    from flexplate.examples.statics import rollup

    backend = next(b for b in ("cholmod", "cholespy") if solvers.available(b))
    ref = rollup("dkt-spacar", 8, 4)
    solvers.set_default(backend)
    try:
        ours = rollup("dkt-spacar", 8, 4)
    finally:
        solvers.set_default("auto")
    for a, b in zip(ref["checks"], ours["checks"]):
        if a["what"].startswith("observed Newton order"):
            assert b["measured"] >= 2.0, b
        else:
            assert b["measured"] == pytest.approx(a["measured"], abs=1e-9), a["what"]


# -- assembly ------------------------------------------------------------------------
@pytest.mark.parametrize("element, mesh", [
    ("dkt-spacar", rectangle_triangles(7, 5, pattern="/")),
    ("ancf-tp", rectangle_quads(5, 4)),
])
def test_chunked_assembly_equals_unchunked_exactly(element, mesh, section, rng):
    m = Model(mesh, element, section, "CSFF", "full")
    q = m.q0 + 1e-2 * rng.standard_normal(m.q0.shape)
    Ke, Me, fe = m.kernel.tangent(q), m.kernel.mass(q), m.kernel.internal_force(q)
    for asm in (m.assembler, m.reduced_assembler):
        whole = asm.matrix(Ke)
        data = asm.new_data()
        for c0 in range(0, mesh.n_cells, 3):  # the same element matrices, added in chunks
            sl = slice(c0, min(c0 + 3, mesh.n_cells))
            asm.add_matrices(data, Ke[sl], sl)
        assert _same(whole, asm.csr(data))
        v = np.zeros(asm.n_dofs + 1)
        for c0 in range(0, mesh.n_cells, 4):
            sl = slice(c0, min(c0 + 4, mesh.n_cells))
            asm.add_vectors(v, fe[sl], sl)
        assert np.array_equal(v[:-1], asm.vector(fe))
    # a model evaluating its kernel on chunks of cells (sub-meshes)
    mc = Model(mesh, element, section, "CSFF", "full", chunk_cells=4)
    assert mc.chunked and not m.chunked
    assert np.array_equal(mc.q0, m.q0)
    assert "kernel" not in mc.__dict__  # the full kernel is never built
    Kc, Mc = mc.stiffness(q), mc.mass(q)
    if element == "dkt-spacar":  # its kernel is batch-invariant to the last bit
        assert _same(Kc, m.assembler.matrix(Ke))
        assert np.array_equal(mc.internal_force(q), m.internal_force(q))
    else:  # einsum(optimize=True) sums in a batch-size-dependent order
        assert abs(Kc - m.assembler.matrix(Ke)).max() <= 1e-14 * abs(Kc).max()
    assert _same(Mc, m.assembler.matrix(Me))


def test_reduced_assembly_equals_reduce_of_full(section, rng):
    m = Model(rectangle_triangles(6, 4, pattern="\\"), "dkt-spacar", section, "CFSF")
    q = m.q0 + 1e-2 * rng.standard_normal(m.q0.shape)
    K, M = m.reduced_matrices(q)
    assert _same(K, m.reduce(m.stiffness(q)))
    assert _same(M, m.reduce(m.mass(q)))
    assert K.indices.dtype == np.int32 and K.indptr.dtype == np.int32


def test_generic_assembler_matches_node_block_form(section, rng):
    m = Model(rectangle_quads(3, 2), "ancf-tp", section)
    Ke = m.kernel.tangent(m.q0 + 1e-2 * rng.standard_normal(m.q0.shape))
    A = Assembler(m.kernel.cell_dofs, m.kernel.n_dofs).matrix(Ke)
    assert _same(A, m.assembler.matrix(Ke))
    assert m.assembler._pair.dtype == np.int32


def test_chunked_modal_and_static_agree(section):
    mesh = rectangle_triangles(8, pattern="/")
    a = modal(Model(mesh, "dkt-spacar", section, "FFFF"), ModalSettings(n_modes=6))
    b = modal(Model(mesh, "dkt-spacar", section, "FFFF", chunk_cells=17), ModalSettings(n_modes=6))
    np.testing.assert_allclose(a.omega, b.omega, rtol=1e-12)
    m = Model(mesh, "dkt-spacar", section, "CFFF")
    mc = Model(mesh, "dkt-spacar", section, "CFFF", chunk_cells=10)
    f = m.kernel.edge_load(mesh.node_set("x1"), force=(0.0, 0.0, 1.0))
    np.testing.assert_allclose(linear_static(mc, f), linear_static(m, f), rtol=1e-12, atol=1e-300)


# -- scaling ---------------------------------------------------------------------
@pytest.mark.parametrize("bc", ["FFFF", "CCCC", "SSSS"])
@pytest.mark.parametrize("element", ["dkt-spacar", "ancf-tp"])
def test_scaled_and_unscaled_modal_agree(element, bc, section):
    mesh = rectangle_triangles(9, pattern="/") if element == "dkt-spacar" else rectangle_quads(7)
    m = Model(mesh, element, section, bc)
    a = modal(m, ModalSettings(n_modes=10, scale=False))
    b = modal(m, ModalSettings(n_modes=10, scale=True))
    assert a.rigid_modes == b.rigid_modes
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-9)
    # the shapes stay M-orthonormal after scaling back
    M = m.reduce(m.mass()).toarray()
    S = b.shapes[m.free]
    np.testing.assert_allclose(S.T @ M @ S, np.eye(S.shape[1]), atol=1e-9)


def test_cli_solver_option(tmp_path, capsys):
    import json

    from flexplate.cli import main

    out = tmp_path / "m.json"
    assert main(["modal", "--paper-units", "--mesh", "8", "--bc", "CCCC", "--modes", "3", "--solver", "scipy", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["solver"] == "scipy"
    assert main(["static", "--mesh", "4", "--solver", "scipy"]) == 0
    assert "w/w_exact" in capsys.readouterr().out
    solvers.set_default("auto")


def test_the_reproduction_limits_the_blas_of_the_solver_backend_too():
    """limit_blas_threads (flexplate reproduce) loads the backend auto picks first: CHOLMOD brings the
    system's OpenBLAS, which a later import left at its default threads (8 s of spinning per run)."""
    from threadpoolctl import threadpool_info

    from flexplate.solvers.threads import limit_blas_threads

    n = 40
    A = sp.diags([-1.0, 2.5, -1.0], [-1, 0, 1], shape=(n, n)).tocsc()
    with limit_blas_threads(1):
        x = solvers.factorize(A, "auto")(np.ones(n))
        counts = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    np.testing.assert_allclose(A @ x, np.ones(n), rtol=1e-12)
    if not counts:
        pytest.skip("no OpenBLAS loaded (nothing to limit)")
    assert counts == [1] * len(counts), counts


def test_cholmod_keeps_the_symbolic_analysis_of_a_pattern(monkeypatch):
    """CHOLMOD analyses a sparsity pattern once (its ordering and supernodes, kept for the last
    few patterns) and refactorizes numerically for new values on it: the solves equal SuperLU's
    for every matrix, and three matrices on two patterns take two analyses."""
    pytest.importorskip("sksparse")
    from sksparse import cholmod

    calls = []
    analyze = cholmod.analyze
    monkeypatch.setattr(cholmod, "analyze", lambda A, *a, **k: calls.append(A.shape) or analyze(A, *a, **k))
    monkeypatch.setattr(solvers, "_CHOLMOD_SYMBOLIC", {})
    n = 30
    L = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    A1 = sp.kron(L, sp.eye(n)) + sp.kron(sp.eye(n), L) + 0.1 * sp.eye(n * n)
    A2 = (A1 + sp.diags(np.linspace(1.0, 2.0, n * n))).tocsc()  # the same pattern, other values
    A3 = (A1 + sp.diags(np.ones(n * n - 7), 7) + sp.diags(np.ones(n * n - 7), -7)).tocsc()  # another pattern
    b = np.random.default_rng(2).standard_normal(n * n)
    for A in (A1, A2, A3, A1):
        x = solvers.factorize(A, "cholmod")(b)
        np.testing.assert_allclose(x, spla.spsolve(sp.csc_matrix(A), b), rtol=1e-10, atol=1e-12)
    assert calls == [(n * n, n * n)] * 2
