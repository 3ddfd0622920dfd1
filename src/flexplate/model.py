"""A model: mesh + element + section + boundary conditions -> free coordinates.

Boundary conditions are four letters for the edges ``x0``, ``y0``, ``x1``, ``y1`` (x = 0, y = 0,
x = a, y = b), each

- ``F`` free,
- ``S`` simply supported (element-specific: transverse displacement and the
  rotation about the edge-normal axis for the DKT, Eq. (43) for ANCF),
- ``C`` clamped,
- ``M`` mirror symmetry of the transverse field (zero normal slope; the
  cantilever test's side edges, ``"CMFM"``).

Constraints are imposed by elimination: the analyses work on the free coordinates ``free``;
``expand`` puts a reduced vector back. Every letter and sub-problem names components in the plate's
own axes (``z`` is the normal), whatever the plate's placement in space: the free coordinates are
the columns of the basis ``Model.reduction`` (``flexplate.reduction``).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
import scipy.sparse as sp

from .assembly import Assembler
from .elements.base import Element, StressStiffness, element_class
from .elements.compiled import adders  # the assembler's scatter, compiled with the kernels
from .errors import ElementMeshError, InputError
from .material import Section
from .mesh import Mesh
from .reduction import Reduction

EDGE_NAMES = ("x0", "y0", "x1", "y1")
EDGE_DIRECTION = {"x0": "y", "x1": "y", "y0": "x", "y1": "x"}
SUBPROBLEMS = ("transverse", "inplane", "full")
#: the kernel outputs that are vectors (the others are matrices)
VECTORS = ("force", "convective")
#: letters allowed for a node set other than the four edges (no edge direction there)
NODE_SET_LETTERS = "FSC"


def parse_bc(bc: str) -> dict[str, str]:
    """Map the four-letter string to edge names, with a clear error."""
    if not isinstance(bc, str) or len(bc) != 4 or any(c not in "FSCM" for c in bc.upper()):
        raise InputError(
            f"boundary conditions {bc!r} are not allowed; allowed: four letters of F, S, C (and M for a "
            "mirror-symmetry edge) for the edges x=0, y=0, x=a, y=b, e.g. 'FFFF', 'SSSS', 'CCCC'"
        )
    return dict(zip(EDGE_NAMES, bc.upper()))


#: at the reference state (``q`` None: a linear analysis) a mesh of at most this many cells whose
#: cells are not translates of few classes is evaluated by the NumPy kernels: once per analysis,
#: about 16-60 us a cell, against loading Numba's cached kernels (0.3-1 s a process)
REFERENCE_NUMPY_CELLS = 256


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
    node_set_bcs : dict of str to str
        Conditions on any named node set of the mesh (e.g. ``{"boundary": "C"}``
        for a clamped disk), where no edge direction is defined: ``"C"`` fixes
        every coordinate of the set's nodes, ``"S"`` the transverse
        displacement ``z`` only, ``"F"`` nothing.
    chunk_cells : int, optional
        Cells per kernel call (default: about 32 MB of element matrices).
    congruent_cells : bool
        At the reference state, evaluate the element once per class of cells that are translates
        of each other (node offsets equal to 2^-40 of the mesh size) and copy the result to the
        others: a structured mesh has one or two classes, so K and M of a linear analysis cost one
        element evaluation, not one per cell. The matrices agree with the cell-by-cell evaluation
        to round-off. The classes are evaluated by an element built afresh from mesh, section and
        options, so attributes changed on ``Model.kernel`` by hand are not seen (its state is: a
        DKT with re-based frames is evaluated cell by cell); set False for that.
    element_options : dict
        Options of the element's constructor (``Element.options``), e.g. ``{"drilling": 0.0}``
        for a DKT whose drilling rotation stays fixed in the ``"full"`` problem; the element sets
        them per sub-problem (``Element.options_for``).
    """

    mesh: Mesh
    element: str | type[Element]
    section: Section
    bc: str = "FFFF"
    subproblem: str = "transverse"
    extra_fixed: tuple = ()
    node_set_bcs: dict = field(default_factory=dict)
    chunk_cells: int | None = None
    element_options: dict = field(default_factory=dict)
    congruent_cells: bool = True

    @property
    def element_type(self) -> type[Element]:
        """The element class (a name given as ``element`` is resolved by ``__post_init__``)."""
        return cast("type[Element]", self.element)

    def __post_init__(self):
        cls = element_class(self.element) if isinstance(self.element, str) else self.element
        object.__setattr__(self, "element", cls)
        if self.mesh.cell_type != cls.cell_type:
            raise ElementMeshError(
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
        if not isinstance(self.node_set_bcs, dict):
            raise InputError(f"node_set_bcs = {self.node_set_bcs!r} is not allowed; allowed: a dict of node-set name to F, S or C")
        bcs = {}
        for name, letter in self.node_set_bcs.items():
            if name not in self.mesh.node_sets:
                raise InputError(
                    f"boundary condition on unknown node set {name!r}; this mesh has {sorted(self.mesh.node_sets)}"
                )
            if not isinstance(letter, str) or letter.upper() not in tuple(NODE_SET_LETTERS):
                raise InputError(
                    f"boundary condition {letter!r} on node set {name!r} is not allowed; allowed: F, S or C "
                    "(M needs an edge direction: use bc for the edges x0, y0, x1, y1)"
                )
            bcs[name] = letter.upper()
        object.__setattr__(self, "node_set_bcs", bcs)
        if not isinstance(self.element_options, dict):
            raise InputError(f"element_options = {self.element_options!r} is not allowed; allowed: a dict of option "
                             f"name to value ({', '.join(sorted(cls.options)) or 'none'} for {cls.name!r})")
        object.__setattr__(self, "element_options", cls.options_for(self.subproblem, self.element_options))
        self._check_scales(cls)
        if self.chunk_cells is not None and (
            isinstance(self.chunk_cells, bool) or not isinstance(self.chunk_cells, (int, np.integer))
            or self.chunk_cells < 1
        ):
            raise InputError(f"chunk_cells = {self.chunk_cells!r} is not allowed; allowed: an integer >= 1 or None")

    def _check_scales(self, cls) -> None:
        """A plate, not a block or a film beyond round-off: the thickness against the plate's
        size, the frequency scale representable, the memory the analyses will need."""
        from .limits import check_model_size

        size = max(self.mesh.size)
        h, m = self.section.thickness, self.section.material
        ratio = h / size
        if not 1e-7 <= ratio <= 10.0:
            raise InputError(f"thickness = {h!r} is {ratio:.3g} of the plate's size {size:.3g}; allowed: 1e-7 <= "
                             "thickness / size <= 10 (a plate)")
        w2 = self.section.D / (m.rho * h * size**4)
        if not 1e-250 <= w2 <= 1e250:
            raise InputError(f"the frequency scale D / (rho h a^4) = {w2:.3g} 1/s^2 of E = {m.E!r}, rho = {m.rho!r}, "
                             f"thickness = {h!r} and size {size:.3g} is beyond floating point; allowed: values whose "
                             "scale lies within 1e-250 ... 1e250")
        check_model_size(self.mesh.n_nodes, len(cls.dof_names), f"{cls.name} on {self.mesh.n_cells} cells")

    @cached_property
    def kernel(self) -> Element:
        """The element evaluated on this mesh (reference data computed once)."""
        return self.element_type(self.mesh, self.section, **self.element_options)

    @cached_property
    def layout(self) -> Element:
        """The element for layout queries (coordinate names and counts, ``cell_dofs``,
        ``node_translations``): the kernel itself, or, on a chunked model whose
        kernel is not built, a bare instance on the mesh without per-cell data."""
        if "kernel" in self.__dict__ or not self.chunked:
            return self.kernel
        el = object.__new__(self.element_type)
        el.mesh, el.section = self.mesh, self.section
        return el

    def __repr__(self) -> str:
        m = self.mesh
        sets = "".join(f", {k}={v}" for k, v in dict(self.node_set_bcs).items())
        return (f"Model({self.element_type.name}, {m.n_cells} {m.cell_type}s, bc={self.bc!r}{sets}, "
                f"{self.subproblem}, h = {self.section.thickness:g} m, {self.n_free} free dofs)")

    @property
    def n_dofs(self) -> int:
        """All coordinates (free and fixed)."""
        return self.mesh.n_nodes * len(self.element_type.dof_names)

    @cached_property
    def assembler(self) -> Assembler:
        return Assembler.from_cells(self.mesh.cells, self.mesh.n_nodes, len(self.element_type.dof_names))

    def _in_plate_axes(self, asm) -> bool:
        """``asm`` works on the free coordinates of a plate out of the x-y plane (without building
        the full-coordinate assembler when it is not in use: its pattern costs as much again)."""
        return self.rotated and asm is not self.__dict__.get("assembler")

    @cached_property
    def reduced_assembler(self) -> Assembler:
        """Assembles directly on the free coordinates (no full matrix formed)."""
        return Assembler.from_cells(self.mesh.cells, self.mesh.n_nodes, len(self.element_type.dof_names), ~self.fixed_mask)

    @cached_property
    def q0(self) -> np.ndarray:
        if not self.chunked or "kernel" in self.__dict__:
            return self.kernel.initial_coordinates()
        nd = len(self.element_type.dof_names)
        q = np.zeros((self.mesh.n_nodes, nd))
        for _, nodes, ck in self._chunks():
            q[nodes] = ck.initial_coordinates().reshape(-1, nd)
        return q.ravel()

    @cached_property
    def fixed_mask(self) -> np.ndarray:
        """Fixed coordinates, as components in the plate's axes (n_dofs,) bool."""
        el = self.layout
        nd = el.n_dofs_per_node
        mask = np.zeros((self.mesh.n_nodes, nd), bool)
        for name in self.element_type.fixed_names(self.subproblem, self.element_options):
            mask[:, el.dof_index(name)] = True
        for edge, letter in parse_bc(self.bc).items():
            if letter == "F":
                continue
            nodes = self.mesh.node_set(edge)
            for name in el.edge_conditions[letter][EDGE_DIRECTION[edge]]:
                mask[nodes, el.dof_index(name)] = True
        for set_name, letter in self.node_set_bcs.items():
            names = {"F": (), "S": ("z",), "C": el.dof_names}[letter]
            nodes = self.mesh.node_set(set_name)
            for name in names:
                mask[nodes, el.dof_index(name)] = True
        for node, name in self.extra_fixed:
            mask[node, el.dof_index(name)] = True
        return mask.ravel()

    @cached_property
    def reduction(self) -> Reduction:
        """The free coordinates as a basis in the plate's axes (``fixed_mask`` names
        components there)."""
        nd = len(self.element_type.dof_names)
        tri = np.asarray(self.element_type.spatial_vectors, np.int64).reshape(-1, 3)
        triples = (np.arange(self.mesh.n_nodes)[:, None, None] * nd + tri[None]).reshape(-1, 3)
        return Reduction(self.fixed_mask, self.mesh.frame, triples)

    @property
    def rotated(self) -> bool:
        """The plate is not in the global x-y plane: plate axes differ from global ones."""
        return self.reduction.rotated

    @cached_property
    def free(self) -> np.ndarray:
        """Indices of the free coordinates among the components in plate axes."""
        return self.reduction.free

    @property
    def n_free(self) -> int:
        """Free coordinates (after the sub-problem and the boundary conditions)."""
        return len(self.free)

    @property
    def n_subproblem_dofs(self) -> int:
        """Coordinates of the sub-problem before the boundary conditions (what the paper's tables
        count as an element's degrees of freedom)."""
        el = self.layout
        return self.mesh.n_nodes * (el.n_dofs_per_node - len(self.element_type.fixed_names(self.subproblem,
                                                                                       self.element_options)))

    # -- chunked evaluation ------------------------------------------------
    @property
    def chunk_size(self) -> int:
        """Cells per kernel call: ``chunk_cells``, or about 2^22 element-matrix entries (32 MB) a chunk."""
        if self.chunk_cells is not None:
            return int(self.chunk_cells)
        k = self.mesh.cells.shape[1] * len(self.element_type.dof_names)
        return max(256, 2**22 // (k * k))

    @property
    def chunked(self) -> bool:
        """True when the assembly runs chunk by chunk (more cells than ``chunk_size``)."""
        return self.mesh.n_cells > self.chunk_size

    def _chunks(self, cells: slice = slice(None)):
        """``(cell slice, nodes, kernel)`` per chunk of the cells ``cells``: the element built on a sub-mesh
        of the chunk's cells and nodes, so its per-cell data are one chunk's (built once, then cached)."""
        lo, hi, _ = cells.indices(self.mesh.n_cells)
        cache = self.__dict__.setdefault("_chunk_cache", {})
        if (lo, hi) in cache:
            return cache[(lo, hi)]
        from .mesh import Mesh

        mesh, out = self.mesh, []
        for c0 in range(lo, hi, self.chunk_size):
            sl = slice(c0, min(c0 + self.chunk_size, hi))
            nodes, local = np.unique(mesh.cells[sl], return_inverse=True)
            sub = Mesh(mesh.nodes[nodes], local.reshape(-1, mesh.cells.shape[1]), frame=mesh.frame,
                       origin=mesh.origin, pattern=mesh.pattern)
            out.append((sl, nodes, self.element_type(sub, self.section, **self.element_options)))
        cache[(lo, hi)] = out
        return out

    def _pieces(self, q, *nodal, cells: slice | None = None):
        """``(cell slice, kernel, q, nodal arrays)`` per piece of the model: the whole kernel, or
        chunk by chunk (the chunk's element with the kernel's state of its nodes, ``q`` and the
        arrays ``nodal`` (all coordinates, or None) restricted to its nodes) when the model is
        chunked or ``cells`` names a part. Every kernel evaluation of every analysis and load
        goes through here."""
        state = self.kernel.state() if "kernel" in self.__dict__ else None
        node_state = state is None or (isinstance(state, np.ndarray) and len(state) == self.mesh.n_nodes)
        if cells is None and (not self.chunked or not node_state):
            yield slice(None), self.kernel, q, nodal
            return
        if not node_state:
            raise InputError(f"element {self.element_type.name!r} keeps a state that cannot be split by cells")
        nd = len(self.element_type.dof_names)
        qn = q.reshape(self.mesh.n_nodes, nd)
        arrays = [None if a is None else np.asarray(a, dtype=float).reshape(self.mesh.n_nodes, nd) for a in nodal]
        for sl, nodes, ck in self._chunks(slice(None) if cells is None else cells):
            if state is not None:
                ck.set_state(state[nodes])
            yield sl, ck, qn[nodes].ravel(), tuple(None if a is None else a[nodes].ravel() for a in arrays)

    def _evaluate(self, q, what: tuple[str, ...], reduced: bool = False, cells: slice | None = None, du=None,
                  v=None):
        """Assemble kernel outputs ``what`` (``"tangent"``, ``"mass"``, ``"force"``, ``"stress"``:
        the stress stiffness along the increment ``du``, ``"convective"`` and
        ``"convective_tangent"``: the velocity-quadratic inertia force at the velocity ``v`` and
        its v-derivative) at ``q``, chunk by chunk when the model is chunked; with ``cells`` (a
        slice) only those cells' contributions (one rank's part of a distributed model)."""
        asm = self.reduced_assembler if reduced else self.assembler
        if q is None and du is None and v is None and self.congruent_cells and self._congruence is not None:
            done = self._evaluate_congruent(asm, what, cells)
            if done is not None:
                return done
        from .elements import compiled

        q = self.q0 if q is None else np.asarray(q, dtype=float)
        # the reference state of a small mesh is evaluated once: NumPy, not Numba's load (or
        # compile); however it is given (None or q0), by the same kernel, so that two analyses
        # of one system agree to the last digit (an eigenproblem with a light body amplifies the
        # two kernels' 1e-16 differences to 1e-8)
        reference = self.mesh.n_cells <= REFERENCE_NUMPY_CELLS and du is None and v is None and \
            q.shape == self.q0.shape and np.array_equal(q, self.q0)
        few = compiled.few_cells() if reference else contextlib.nullcontext()
        acc = self._assemble_all(asm, None, None, what, None, None) if cells is not None else None
        with few:
            for sl, el, qc, (duc, vc) in self._pieces(q, du, v, cells=cells):
                acc = self._assemble_all(asm, el, qc, what, sl, acc, duc, vc)
        return acc

    def assemble_cells(self, q, evaluate, v=None) -> tuple[np.ndarray, sp.csr_matrix | None]:
        """A vector and a matrix on all coordinates from per-cell terms: ``evaluate(element, q)``
        (or ``evaluate(element, q, v)`` with the velocity ``v``) returns the cells' vectors
        ``(n_cells, k)`` and matrices ``(n_cells, k, k)`` (either may be None) of the element it
        is given, which is the whole kernel or one chunk's. The loads (gravity, pressure,
        centrifugal) are assembled here, through the same pieces as the element's own terms."""
        asm = self.assembler
        f, K = np.zeros(asm.n_dofs + 1), None
        q = np.asarray(q, dtype=float)
        for sl, el, qc, (vc,) in self._pieces(q, v):
            fe, Ke = evaluate(el, qc) if v is None else evaluate(el, qc, vc)
            if fe is not None:
                asm.add_vectors(f, fe, sl)
            if Ke is not None:
                K = asm.new_data() if K is None else K
                asm.add_matrices(K, Ke, sl)
        return f[: asm.n_dofs], None if K is None else asm.csr(K)

    def discrete_gradient(self, q0, q1, tangent: bool = False):
        """``(f, K)``: the element's discrete-gradient internal force between ``q0`` and ``q1`` on
        all coordinates (``elements.base.DiscreteGradient``) and, with ``tangent``, its derivative
        in ``q1`` (else None), assembled piece by piece."""
        from .elements.base import DiscreteGradient, require

        require(self.layout, DiscreteGradient, "the energy-momentum scheme")
        return self.assemble_cells(q0, lambda el, a, b: el.discrete_gradient(a, b, tangent), v=q1)

    def max_cells(self, q, evaluate) -> float:
        """The largest over the cells of ``evaluate(element, q)`` (NaN wins), piece by piece."""
        return float(np.max([np.max(evaluate(el, qc)) for _, el, qc, _ in self._pieces(np.asarray(q, float))]))

    def sum_cells(self, q, evaluate) -> float:
        """The sum over the cells of ``evaluate(element, q)`` (per-cell values, e.g. the strain
        energy), piece by piece like :meth:`assemble_cells`."""
        q = np.asarray(q, dtype=float)
        return float(sum(float(np.sum(evaluate(el, qc))) for _, el, qc, _ in self._pieces(q)))

    def motion_forces(self, q, v, tangent: bool = True):
        """``(f_int(q) + h(q, v), K_t, dh/dv)`` on all coordinates, in one pass: the internal
        force, the velocity-quadratic inertia force ``h`` and, with ``tangent``, the tangent
        stiffness and the convective tangent (None for an element of constant mass, whose ``h``
        vanishes; the tangent None without ``tangent``)."""
        what: tuple[str, ...] = ("force", "tangent") if tangent else ("force",)
        moving = not self.element_type.constant_mass
        if moving:
            what += ("convective", "convective_tangent") if tangent else ("convective",)
        out = dict(zip(what, self._finish(self._evaluate(q, what, v=v), what, False)))
        f = out["force"] + out["convective"] if moving else out["force"]
        return f, out.get("tangent"), out.get("convective_tangent")

    def motion_terms(self, q, v, a, gravity=None, load_factor: float = 1.0, tangent: bool = False,
                     split: bool = True) -> dict:
        """A time step's iteration at ``(q, v)``, one pass over the cells (``elements.base.MotionTerms``): with
        ``split`` ``f = f_int + h(q, v) - lam f_g`` (gravity [m/s^2] at the load factor ``lam``), ``Ma = M(q) a``,
        ``Mv = M(q) v`` (no mass matrix), the gravity potential [J], else ``r = M(q) a + f``; ``strain`` [J] or
        None; with ``tangent`` ``K = K_t - lam K_g``, ``Ct = dh/dv``, ``M``. The rest None; all coordinates."""
        if "_motion_layout" not in self.__dict__:
            from .elements.base import MotionTerms, require

            self.__dict__["_motion_layout"] = require(self.layout, MotionTerms, "the one-pass motion terms")
        add_vectors, add_matrices = adders(self.assembler, self.mesh.n_cells)
        g = None if gravity is None else (np.asarray(gravity, float) * (1.0 if split else load_factor))
        lam = load_factor if split else 1.0  # (the cells' inertia of ``split=False`` has lam g in it)
        keys = ("f", "Ma", "Mv") if split else ("r",)
        vec = np.zeros((self.assembler.n_dofs + 1, len(keys)))
        mats = [self.assembler.new_data() for _ in range(3)] if tangent else None
        W: float | None = 0.0
        Vg = 0.0
        for sl, el, qc, (vc, ac) in self._pieces(np.asarray(q, dtype=float), v, a):
            p = el.motion_terms(qc, vc, ac, g, tangent, split)
            W = None if W is None or p["energy"] is None else W + float(np.sum(p["energy"]))
            if split:
                f = p["force"] + p["convective"] - (0.0 if g is None else lam * p["gravity"])
                Vg += 0.0 if g is None else float(np.sum(p["gravity_potential"]))
            cols = [f, p["mass_a"], p["mass_v"]] if split else [p["force"] + p["inertia"]]
            add_vectors(vec, np.stack(cols, -1), sl)
            if mats is not None:
                K = p["tangent"]  # the kernel's own array: K_g subtracted in place (no 18 x 18 x n temporaries)
                if g is not None:
                    K -= p["gravity_stiffness"] if lam == 1.0 else lam * p["gravity_stiffness"]
                for data, A in zip(mats, (K, p["convective_tangent"], p["mass"])):
                    add_matrices(data, A, sl)
        out = {**dict.fromkeys(("f", "Ma", "Mv", "r", "K", "Ct", "M")), "gravity_potential": Vg if split else None}
        out.update(zip(keys, np.ascontiguousarray(vec[:-1].T)), strain=W)
        out.update(zip(("K", "Ct", "M"), (self.assembler.csr(d) for d in mats or ())))
        return out

    def mass_times(self, q, y) -> np.ndarray:
        """``M(q) y`` on all coordinates without the mass matrix (``MotionTerms.mass_times``)."""
        add_vectors = adders(self.assembler, self.mesh.n_cells)[0]
        out = np.zeros((self.assembler.n_dofs + 1, 1))
        for sl, el, qc, (yc,) in self._pieces(np.asarray(q, dtype=float), y):
            add_vectors(out, el.mass_times(qc, yc)[..., None], sl)
        return out[:-1, 0].copy()

    @cached_property
    def _congruence(self):
        """``(representative cells, class of every cell)`` of the cells' translation classes,
        or None when they are too many to gain (more than a quarter of the cells)."""
        mesh = self.mesh
        X = mesh.nodes[mesh.cells]  # (n, k, dim)
        size = float(np.ptp(mesh.nodes, axis=0).max()) or 1.0
        key = np.round((X - X[:, :1]) / (size * 2.0**-40)).astype(np.int64).reshape(len(X), -1)
        rows = np.ascontiguousarray(key).view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
        _, rep, inverse = np.unique(rows, return_index=True, return_inverse=True)
        if len(rep) > max(1, mesh.n_cells // 4):
            return None
        return rep, inverse.ravel()

    def _evaluate_congruent(self, asm, what, cells):
        """The reference-state outputs, one element evaluation per translation class."""
        from .mesh import Mesh

        rep, inverse = self._congruence
        mesh = self.mesh
        nodes, local = np.unique(mesh.cells[rep], return_inverse=True)
        sub = Mesh(mesh.nodes[nodes], local.reshape(-1, mesh.cells.shape[1]), frame=mesh.frame, origin=mesh.origin,
                   pattern=mesh.pattern)
        el = self.element_type(sub, self.section, **self.element_options)
        if "kernel" in self.__dict__:
            # a kernel moved away from its reference state (the DKT's re-based frames) is not
            # the reference any more: evaluate cell by cell
            now, ref = self.kernel.state(), el.state()
            if now is not None and not (isinstance(now, np.ndarray) and np.array_equal(now, np.broadcast_to(
                    ref[:1], now.shape))):
                return None
        from .elements import compiled

        with compiled.few_cells():
            parts = self._assemble_parts(el, el.initial_coordinates(), what)
        if self._in_plate_axes(asm):
            parts = self._to_plate_axes(parts)
        acc = self._assemble_all(asm, None, None, what, None, None)
        lo, hi, _ = (slice(None) if cells is None else cells).indices(mesh.n_cells)
        for c0 in range(lo, hi, self.chunk_size):
            sl = slice(c0, min(c0 + self.chunk_size, hi))
            for a, w in zip(acc, what):
                (asm.add_class_vectors if w in VECTORS else asm.add_class_matrices)(a, parts[w], inverse, sl)
        return acc

    @staticmethod
    def _assemble_parts(el, q, what, du=None, v=None):
        parts = {}
        if "force" in what and "tangent" in what:
            parts["force"], parts["tangent"] = el.force_and_tangent(q)
        elif "force" in what:
            parts["force"] = el.internal_force(q)
        elif "tangent" in what:
            parts["tangent"] = el.tangent(q)
        if "mass" in what:
            parts["mass"] = el.mass(q)
        if "stress" in what:
            if not isinstance(el, StressStiffness):
                raise InputError(f"element {el.name!r} provides no stress stiffness (linear buckling)")
            parts["stress"] = el.stress_stiffness(q, du)
        if "convective" in what:
            parts["convective"] = el.convective_force(q, v)
        if "convective_tangent" in what:
            parts["convective_tangent"] = el.convective_tangent(q, v)
        return parts

    def _assemble_all(self, asm, el, q, what, sl, acc, du=None, v=None):
        if acc is None:
            acc = [np.zeros(asm.n_dofs + 1) if w in VECTORS else asm.new_data() for w in what]
        if el is None:
            return acc
        parts = Model._assemble_parts(el, q, what, du, v)
        if self._in_plate_axes(asm):
            parts = self._to_plate_axes(parts)
        for a, w in zip(acc, what):
            (asm.add_vectors if w in VECTORS else asm.add_matrices)(a, parts[w], sl)
        return acc

    def _to_plate_axes(self, parts):
        """Cell vectors and matrices in plate-axes components: ``Te^T f``, ``Te^T K Te``."""
        nd = len(self.element_type.dof_names)
        Tn = np.eye(nd)
        for tri in self.element_type.spatial_vectors:
            Tn[np.ix_(tri, tri)] = self.mesh.frame
        out = {}
        for w, A in parts.items():
            n, k = A.shape[0], A.shape[1] // nd
            if w in VECTORS:
                out[w] = (A.reshape(n, k, nd) @ Tn).reshape(A.shape)
            else:
                B = A.reshape(n, k, nd, k, nd)
                out[w] = np.einsum("pi,capbq,qj->caibj", Tn, B, Tn, optimize=True).reshape(A.shape)
        return out

    def _finish(self, acc, what, reduced):
        asm = self.reduced_assembler if reduced else self.assembler
        return [a[: asm.n_dofs] if w in VECTORS else asm.csr(a) for a, w in zip(acc, what)]

    # -- global matrices ----------------------------------------------------
    def stiffness(self, q=None) -> sp.csr_matrix:
        """The tangent stiffness at ``q`` (default: the reference), all coordinates, global components."""
        return self._finish(self._evaluate(q, ("tangent",)), ("tangent",), False)[0]

    def mass(self, q=None) -> sp.csr_matrix:
        """The mass matrix at ``q`` (default: the reference), all coordinates."""
        return self._finish(self._evaluate(q, ("mass",)), ("mass",), False)[0]

    def internal_force(self, q) -> np.ndarray:
        """The internal force ``dU/dq`` at ``q`` (n_dofs,), global components."""
        return self._finish(self._evaluate(q, ("force",)), ("force",), False)[0]

    def gyroscopic(self, omega, q=None) -> sp.csr_matrix:
        """The Coriolis matrix in a frame turning at ``omega`` [rad/s] (``Element.gyroscopic``),
        at ``q`` (default: the reference), on all coordinates; chunk by chunk when chunked."""
        q = self.q0 if q is None else np.asarray(q, float)
        _, G = self.assemble_cells(q, lambda el, qc: (None, el.gyroscopic(qc, omega)))
        assert G is not None
        return G

    def stress_stiffness(self, du, q=None) -> sp.csr_matrix:
        """The stress (geometric) stiffness ``K_sigma`` on the free coordinates (plate axes) of
        the stresses of the strains linearized at ``q`` (default: the reference) along the
        increment ``du`` (all coordinates, global components): linear in ``du``."""
        q = self.q0 if q is None else np.asarray(q, float)
        return self._finish(self._evaluate(q, ("stress",), reduced=True, du=du), ("stress",), True)[0]

    def force_and_tangent(self, q):
        """Internal force vector and tangent stiffness at ``q`` in one (chunked) pass."""
        return tuple(self._finish(self._evaluate(q, ("force", "tangent")), ("force", "tangent"), False))

    def reduced_matrices(self, q=None, what=("tangent", "mass")):
        """The tangent and mass (or ``what``) on the free coordinates, assembled
        directly: equal to ``reduce(stiffness(q))`` etc. to the last bit."""
        return self._finish(self._evaluate(q, tuple(what), reduced=True), tuple(what), True)

    def reduce(self, A):
        """Restrict a global matrix (``B^T A B``) or vector (``B^T v``) to the free coordinates."""
        if sp.issparse(A):
            return self.reduction.matrix(A).tocsc()
        return self.reduction.vector(A)

    def expand(self, v_free) -> np.ndarray:
        """A global vector (or block of columns) ``B u`` from free values (fixed ones zero)."""
        return self.reduction.expand(v_free)
