"""A model: mesh + element + section + boundary conditions -> free coordinates.

Boundary conditions are four letters for the edges ``x0``, ``y0``, ``x1``,
``y1`` (x = 0, y = 0, x = a, y = b), each

- ``F`` free,
- ``S`` simply supported (element-specific: transverse displacement and the
  rotation about the edge-normal axis for the DKT, Eq. (43) for ANCF),
- ``C`` clamped,
- ``M`` mirror symmetry of the transverse field (zero normal slope; the
  cantilever test's side edges, ``"CMFM"``).

Constraints are imposed by elimination: the analyses work on the free
coordinates ``free``; ``expand`` puts a reduced vector back.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .assembly import Assembler
from .elements.base import Element, element_class
from .errors import InputError
from .material import Section
from .mesh import Mesh

EDGE_NAMES = ("x0", "y0", "x1", "y1")
EDGE_DIRECTION = {"x0": "y", "x1": "y", "y0": "x", "y1": "x"}
SUBPROBLEMS = ("transverse", "inplane", "full")


def parse_bc(bc: str) -> dict[str, str]:
    """Map the four-letter string to edge names, with a clear error."""
    if not isinstance(bc, str) or len(bc) != 4 or any(c not in "FSCM" for c in bc.upper()):
        raise InputError(
            f"boundary conditions {bc!r} are not allowed; allowed: four letters of F, S, C (and M for a "
            "mirror-symmetry edge) for the edges x=0, y=0, x=a, y=b, e.g. 'FFFF', 'SSSS', 'CCCC'"
        )
    return dict(zip(EDGE_NAMES, bc.upper()))


@dataclass(frozen=True, eq=False)
class Model:
    """A discretized plate problem with its constraints.

    Parameters
    ----------
    mesh : Mesh
    element : str or Element class
        ``"dkt-spacar"``, ``"ancf-tp"``, ``"ancf-fp"``, ...
    section : Section
    bc : str
        Four letters for the edges x0, y0, x1, y1.
    subproblem : str
        ``"transverse"``, ``"inplane"`` or ``"full"`` (3-D).
    extra_fixed : tuple of (node, dof name)
        Further coordinates to fix.
    """

    mesh: Mesh
    element: str | type[Element]
    section: Section
    bc: str = "FFFF"
    subproblem: str = "transverse"
    extra_fixed: tuple = ()

    def __post_init__(self):
        cls = element_class(self.element) if isinstance(self.element, str) else self.element
        object.__setattr__(self, "element", cls)
        if self.mesh.cell_type != cls.cell_type:
            raise InputError(
                f"element {cls.name!r} needs a {cls.cell_type} mesh; this mesh has {self.mesh.cell_type}s"
            )
        object.__setattr__(self, "bc", self.bc.upper() if isinstance(self.bc, str) else self.bc)
        parse_bc(self.bc)
        if self.subproblem not in SUBPROBLEMS:
            raise InputError(f"subproblem = {self.subproblem!r} is not allowed; allowed: {', '.join(SUBPROBLEMS)}")
        if self.bc != "FFFF":
            missing = [e for e in EDGE_NAMES if e not in self.mesh.node_sets]
            if missing:
                raise InputError(f"boundary conditions need the node sets {missing}, which this mesh does not have")

    @cached_property
    def kernel(self) -> Element:
        """The element evaluated on this mesh (reference data computed once)."""
        return self.element(self.mesh, self.section)

    @cached_property
    def assembler(self) -> Assembler:
        return Assembler(self.kernel.cell_dofs, self.kernel.n_dofs)

    @cached_property
    def q0(self) -> np.ndarray:
        return self.kernel.initial_coordinates()

    @cached_property
    def fixed_mask(self) -> np.ndarray:
        el = self.kernel
        nd = el.n_dofs_per_node
        mask = np.zeros((self.mesh.n_nodes, nd), bool)
        for name in el.subproblems[self.subproblem]:
            mask[:, el.dof_index(name)] = True
        for edge, letter in parse_bc(self.bc).items():
            if letter == "F":
                continue
            nodes = self.mesh.node_set(edge)
            for name in el.edge_conditions[letter][EDGE_DIRECTION[edge]]:
                mask[nodes, el.dof_index(name)] = True
        for node, name in self.extra_fixed:
            mask[node, el.dof_index(name)] = True
        return mask.ravel()

    @cached_property
    def free(self) -> np.ndarray:
        return np.nonzero(~self.fixed_mask)[0]

    @property
    def n_free(self) -> int:
        """Free coordinates, counted as the paper's tables count them."""
        return len(self.free)

    @property
    def n_dofs_paper(self) -> int:
        """Coordinates of the sub-problem before the edge constraints (the tables' count)."""
        el = self.kernel
        return self.mesh.n_nodes * (el.n_dofs_per_node - len(el.subproblems[self.subproblem]))

    # -- global matrices ----------------------------------------------------
    def stiffness(self, q=None) -> sp.csr_matrix:
        return self.assembler.matrix(self.kernel.tangent(self.q0 if q is None else q))

    def mass(self, q=None) -> sp.csr_matrix:
        return self.assembler.matrix(self.kernel.mass(self.q0 if q is None else q))

    def internal_force(self, q) -> np.ndarray:
        return self.assembler.vector(self.kernel.internal_force(q))

    def reduce(self, A):
        """Restrict a global matrix or vector to the free coordinates."""
        if sp.issparse(A):
            return A[self.free][:, self.free].tocsc()
        return np.asarray(A)[self.free]

    def expand(self, v_free, fill=0.0) -> np.ndarray:
        """A global vector from free values (fixed coordinates get ``fill``)."""
        v_free = np.asarray(v_free)
        out = np.full((self.kernel.n_dofs,) + v_free.shape[1:], fill, dtype=v_free.dtype)
        out[self.free] = v_free
        return out

    # -- scales ------------------------------------------------------------
    @property
    def omega_transverse(self) -> float:
        """omega_0 = pi^2 sqrt(D / (rho h a^4)) with a the plate's x-length [rad/s]."""
        a = self.mesh.size[0]
        s = self.section
        return np.pi**2 * np.sqrt(s.D / (s.material.rho * s.thickness * a**4))

    @property
    def omega_inplane(self) -> float:
        """omega_n = sqrt(E / (rho a^2 (1 - nu^2))) [rad/s]."""
        a = self.mesh.size[0]
        m = self.section.material
        return np.sqrt(m.E / (m.rho * a**2 * (1 - m.nu**2)))
