"""Patch tests of the ANCF plates: constant membrane strain and constant curvature on
structured and on skewed (parallelogram) meshes, linear about the reference state.

The exact polynomial field is imposed at every node (positions and slopes); the
interior rows of K (q_exact - q0) must vanish (equilibrium patch test), and the
solve with only the boundary prescribed must return the exact interior values.
"""

import numpy as np
import pytest

from flexplate.elements.base import element_class
from flexplate.material import Material, Section
from flexplate.mesh import Mesh, rectangle_quads

SEC = Section(Material(2.0e3, 0.3, 1.0), 0.02)


def _skewed(n, shear=0.3):
    base = rectangle_quads(n, n, 1.0, 1.0)
    X = base.nodes.copy()
    X[:, 0] += shear * X[:, 1]  # parallelograms
    return Mesh(X, base.cells, dict(base.node_sets), structured=base.structured, pattern="quad")


def _field(el, kind):
    """Exact nodal coordinates of a constant-strain / constant-curvature field."""
    nd = el.n_dofs_per_node
    X = el.mesh.nodes
    q = el.initial_coordinates().reshape(-1, nd).copy()
    idx = {name: el.dof_index(name) for name in el.dof_names}
    if kind == "membrane":
        F = np.array([[1e-3, 4e-4], [-2e-4, 6e-4]])  # displacement gradient, constant
        q[:, idx["x"]] += X @ F[0]
        q[:, idx["y"]] += X @ F[1]
        q[:, idx["x_x"]] += F[0, 0]
        q[:, idx["x_y"]] += F[0, 1]
        q[:, idx["y_x"]] += F[1, 0]
        q[:, idx["y_y"]] += F[1, 1]
        if el.name == "ancf-fp":
            # the 3-D law: plane stress sigma_zz = 0 needs the Poisson thickness strain
            nu = el.section.material.nu
            q[:, idx["z_z"]] += -nu / (1 - nu) * (F[0, 0] + F[1, 1])
    else:
        kx, ky, kxy = 1e-3, -6e-4, 4e-4
        x, y = X[:, 0], X[:, 1]
        q[:, idx["z"]] += 0.5 * (kx * x * x + ky * y * y) + kxy * x * y
        q[:, idx["z_x"]] += kx * x + kxy * y
        q[:, idx["z_y"]] += ky * y + kxy * x
    return q.ravel()


def _boundary_nodes(mesh):
    return np.unique(np.concatenate([mesh.node_set(e) for e in ("x0", "x1", "y0", "y1")]))


# the fully parametrized elements' bending patch needs the director field: tested below
CASES = [(e, m, k) for e in ("ancf-tp", "ancf-fp", "ancf-fp-nl") for m in ("structured", "skewed")
         for k in ("membrane", "bending") if not (e.startswith("ancf-fp") and k == "bending")]


@pytest.mark.parametrize("element,mesh_name,kind", CASES)
def test_ancf_patch(element, mesh_name, kind):
    from flexplate.assembly import Assembler

    mesh = rectangle_quads(3) if mesh_name == "structured" else _skewed(3)
    el = element_class(element)(mesh, SEC)
    asm = Assembler(el.cell_dofs, el.n_dofs)
    q0 = el.initial_coordinates()
    K = asm.matrix(el.tangent(q0)).toarray()
    dq = _field(el, kind) - q0
    nd = el.n_dofs_per_node
    interior = np.setdiff1d(np.arange(mesh.n_nodes), _boundary_nodes(mesh))
    rows = (interior[:, None] * nd + np.arange(nd)).ravel()
    r = K @ dq
    scale = np.abs(K).max() * np.abs(dq).max()
    assert np.abs(r[rows]).max() < 1e-10 * scale  # equilibrium
    fixed = np.setdiff1d(np.arange(el.n_dofs), rows)
    u = np.zeros(el.n_dofs)
    u[fixed] = dq[fixed]
    u[rows] = np.linalg.solve(K[np.ix_(rows, rows)], -K[np.ix_(rows, fixed)] @ dq[fixed])
    np.testing.assert_allclose(u[rows], dq[rows], atol=1e-9 * np.abs(dq).max())


@pytest.mark.parametrize("element", ["ancf-fp", "ancf-fp-nl"])
def test_fully_parametrized_bending_patch_with_directors(element):
    """Constant curvature with the Kirchhoff director d = (-w_x, -w_y, 1) at every node:
    the interior equilibrium holds (the field is in the element's space)."""
    from flexplate.assembly import Assembler

    mesh = rectangle_quads(3)
    el = element_class(element)(mesh, SEC)
    q0 = el.initial_coordinates()
    dq = _field(el, "bending") - q0
    nd = el.n_dofs_per_node
    d = dq.reshape(-1, nd)
    d[:, el.dof_index("x_z")] = -d[:, el.dof_index("z_x")]
    d[:, el.dof_index("y_z")] = -d[:, el.dof_index("z_y")]
    asm = Assembler(el.cell_dofs, el.n_dofs)
    K = asm.matrix(el.tangent(q0)).toarray()
    interior = np.setdiff1d(np.arange(mesh.n_nodes), _boundary_nodes(mesh))
    rows = (interior[:, None] * nd + np.arange(nd)).ravel()
    r = K @ d.ravel()
    assert np.abs(r[rows]).max() < 1e-9 * np.abs(K).max() * np.abs(dq).max()
