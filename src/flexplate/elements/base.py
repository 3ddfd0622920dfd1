"""The interface every plate element implements.

An element class describes one formulation declaratively (cell type, nodal
coordinates and their names, quadrature, which coordinates a boundary
condition fixes) and, instantiated on a mesh and a section, evaluates its
kernels batched over all cells at once: arrays ``(n_cells, ...)``, with the
reference data (mapped shape-function derivatives, weights, constant
matrices) computed once in ``__init__``.

The analyses only use what is declared here; they never know which
element they run.

Global coordinates ``q`` are an ``(n_nodes * n_dofs_per_node,)`` vector,
node-major: ``q[node * n + k]`` is coordinate ``dof_names[k]`` of ``node``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from ..errors import ElementMeshError, InputError
from ..material import Section
from ..mesh import Mesh


class Element(ABC):
    """Base class of the plate elements.

    Class attributes (declarative)
    ------------------------------
    name : str
        Name used on the command line (``--element``).
    cell_type : str
        ``"triangle"`` or ``"quad"``.
    dof_names : tuple of str
        Names of the coordinates of one node.
    position_dofs : tuple of int
        Indices of the three position (translation) coordinates in a node.
    spatial_vectors : tuple of index triples
        The triples of a node's coordinates that are vectors in space, in global
        components (positions, ANCF gradients); a plate placed in space rotates
        them into its own axes, where the boundary conditions and sub-problems
        name their components (``flexplate.reduction``). Coordinates outside
        them (the DKT's rotation vector, in the node's own triad) are in plate
        axes already.
    subproblems : dict
        For ``"transverse"``, ``"inplane"`` and ``"full"``: the coordinates
        fixed at every node in that sub-problem.
    edge_conditions : dict
        For each boundary letter (``"S"``, ``"C"``, ``"M"``) and each edge
        direction (``"x"``: an edge along x, ``"y"``: along y): the
        coordinates fixed at the edge's nodes. ``"F"`` fixes nothing.
    nodal_recovery : str
        How ``flexplate.results.resultants`` gives nodal stress resultants: ``"extrapolate"``
        (each cell's least-squares linear/bilinear fit of its point values, evaluated at its
        nodes, then averaged over the cells around a node) or ``"average"`` (the cell averages
        averaged), for fields whose in-cell variation is not worth extrapolating.
    """

    name: ClassVar[str]
    cell_type: ClassVar[str]
    dof_names: ClassVar[tuple[str, ...]]
    position_dofs: ClassVar[tuple[int, int, int]] = (0, 1, 2)
    spatial_vectors: ClassVar[tuple[tuple[int, int, int], ...]] = ((0, 1, 2),)
    subproblems: ClassVar[dict[str, tuple[str, ...]]]
    edge_conditions: ClassVar[dict[str, dict[str, tuple[str, ...]]]]
    constant_mass: ClassVar[bool] = False
    nodal_recovery: ClassVar[str] = "extrapolate"
    #: constructor options and their defaults (``Model(element_options=...)``)
    options: ClassVar[dict] = {}

    @classmethod
    def options_for(cls, subproblem: str, given: dict | None = None) -> dict:
        """The constructor options of a model of ``subproblem``: the defaults,
        updated with ``given``; unknown names are refused."""
        given = dict(given or {})
        unknown = sorted(set(given) - set(cls.options))
        if unknown:
            allowed = ", ".join(sorted(cls.options)) or "none"
            raise InputError(f"element {cls.name!r} has no option {unknown[0]!r}; allowed: {allowed}")
        return {**cls.options, **given}

    @classmethod
    def fixed_names(cls, subproblem: str, options: dict) -> tuple[str, ...]:
        """Coordinates fixed at every node in ``subproblem`` with ``options``."""
        return cls.subproblems[subproblem]

    def __init__(self, mesh: Mesh, section: Section):
        if not isinstance(mesh, Mesh):
            raise InputError(f"mesh must be a flexplate Mesh, got {type(mesh).__name__}")
        if mesh.cell_type != self.cell_type:
            raise ElementMeshError(
                f"element {self.name!r} needs a {self.cell_type} mesh; this mesh has {mesh.cell_type}s"
            )
        self.mesh = mesh
        self.section = section

    # -- layout -------------------------------------------------------------
    @property
    def n_dofs_per_node(self) -> int:
        return len(self.dof_names)

    @property
    def n_dofs(self) -> int:
        return self.mesh.n_nodes * self.n_dofs_per_node

    @property
    def cell_dofs(self) -> np.ndarray:
        """Global coordinate indices of each cell, (n_cells, dofs per cell), read-only (kept: every
        :meth:`gather` of a time step's iteration reads it)."""
        kept = self.__dict__.get("_cell_dofs")
        if kept is not None and kept[0] is self.mesh:
            return kept[1]
        n = self.n_dofs_per_node
        idx = (self.mesh.cells[:, :, None] * n + np.arange(n)).reshape(self.mesh.n_cells, -1)
        idx.setflags(write=False)
        self.__dict__["_cell_dofs"] = (self.mesh, idx)
        return idx

    def dof_index(self, name: str) -> int:
        try:
            return self.dof_names.index(name)
        except ValueError:
            raise InputError(f"element {self.name!r} has no coordinate {name!r}; it has {self.dof_names}") from None

    def gather(self, q: np.ndarray) -> np.ndarray:
        """Cell coordinate arrays ``(n_cells, dofs per cell)`` from global ``q``."""
        return np.asarray(q, dtype=float)[self.cell_dofs]

    # -- kernels ---------------------------------------------------------
    @abstractmethod
    def initial_coordinates(self) -> np.ndarray:
        """Global coordinates of the undeformed reference configuration."""

    @abstractmethod
    def strains(self, q: np.ndarray) -> np.ndarray:
        """Generalized strains per cell (and Gauss point), zero in any rigid configuration."""

    @abstractmethod
    def strain_energy(self, q: np.ndarray) -> np.ndarray:
        """Strain energy per cell, (n_cells,) [J]."""

    @abstractmethod
    def internal_force(self, q: np.ndarray) -> np.ndarray:
        """Gradient of the strain energy per cell, (n_cells, dofs per cell)."""

    @abstractmethod
    def tangent(self, q: np.ndarray) -> np.ndarray:
        """Hessian of the strain energy per cell, (n_cells, dofs per cell, dofs per cell)."""

    def force_and_tangent(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Both at once (elements override this to share the work)."""
        return self.internal_force(q), self.tangent(q)

    @abstractmethod
    def mass(self, q: np.ndarray) -> np.ndarray:
        """Consistent mass matrices per cell, (n_cells, dofs per cell, dofs per cell)."""

    def convective_force(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Velocity-quadratic inertia forces per cell (zero for a constant mass)."""
        return np.zeros(self.cell_dofs.shape)

    def state(self):
        """Extra configuration state beyond ``q`` (the DKT's nodal frames), or None."""
        return None

    def reference_state(self):
        """The state of the reference configuration (:meth:`initial_coordinates`): an analysis
        that starts from the reference restores it first, so one model serves any sequence
        of analyses."""
        return None

    def set_state(self, state) -> None:  # noqa: B027 (stateless elements have nothing to restore)
        """Restore what :meth:`state` returned."""

    # -- loads and results ---------------------------------------------------
    def gravity_force(self, q: np.ndarray, g) -> tuple[np.ndarray, np.ndarray | None]:
        """Generalized gravity force per cell and its q-derivative (None: constant).

        ``f = M(q) t_g`` with ``t_g`` the uniform translation ``g`` [m/s^2]: exact
        for any consistent mass; elements whose mass depends on ``q`` override
        this to add the derivative.
        """
        t = np.zeros((self.mesh.n_nodes, self.n_dofs_per_node))
        t[:, list(self.position_dofs)] = np.asarray(g, dtype=float)
        return np.einsum("nij,nj->ni", self.mass(q), self.gather(t.ravel())), None

    def gravity_potential(self, q: np.ndarray, g) -> float:
        """Potential energy of gravity [J] whose gradient is :meth:`gravity_force`.

        Linear in q for an element whose position field is linear in its
        coordinates (ANCF): ``-f . q``. Elements with rotations override it.
        """
        f, _ = self.gravity_force(q, g)
        return -float(np.sum(f * self.gather(q)))

    def convective_tangent(self, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """d(convective force)/dv per cell, or None when the mass is constant."""
        return None

    @abstractmethod
    def node_slopes(self, q: np.ndarray) -> np.ndarray:
        """Transverse slopes (dw/dx, dw/dy) at the nodes, (n_nodes, 2), in plate axes."""

    @abstractmethod
    def linear_slopes(self, dq: np.ndarray) -> np.ndarray:
        """Slopes (dw/dx, dw/dy), (n_nodes, 2), of a small increment ``dq`` about the reference state."""

    def field_quadratic(self, q: np.ndarray, P: np.ndarray):
        """``V = 1/2 int rho x^T P x dV`` (P a symmetric 3x3) per cell with its gradient
        and Hessian: the centrifugal potential is ``-Omega^2 V`` with P the projection
        normal to the spin axis. Default: a mass constant in the coordinates, each a
        position or gradient component."""
        M = self.mass(q)
        nd = self.n_dofs_per_node
        parts = [nm.split("_", 1) for nm in self.dof_names]
        comp = np.array(["xyz".index(p[0]) for p in parts])
        # the coordinate of the same node and gradient, x component: M between those is the scalar mass
        first = np.array([self.dof_names.index("_".join(["x"] + p[1:])) for p in parts])
        k = M.shape[1] // nd
        i0 = (np.arange(k)[:, None] * nd + first[None, :]).ravel()
        c = np.tile(comp, k)
        K = M[:, i0[:, None], i0[None, :]] * np.asarray(P, float)[c[:, None], c[None, :]]
        x = self.gather(q)
        f = np.einsum("nij,nj->ni", K, x)
        return 0.5 * np.einsum("ni,ni->n", f, x), f, K

    def gyroscopic(self, q: np.ndarray, omega) -> np.ndarray:
        """Coriolis matrix per cell in a frame turning at the angular velocity ``omega``
        [rad/s] (3 numbers): ``G = 2 int rho (dx/dq)^T [omega x] (dx/dq) dV``,
        antisymmetric, so that the motion seen in the frame obeys ``M a + G v + ... = f``.
        Default: a mass constant in the coordinates, each a position or gradient
        component (the field is linear in them)."""
        from ..rotations import skew

        return 2.0 * self.field_quadratic(q, skew(np.asarray(omega, dtype=float)))[2]

    def node_translations(self, q: np.ndarray) -> np.ndarray:
        """Node positions (n_nodes, 3) contained in the coordinates ``q``."""
        q = np.asarray(q, dtype=float).reshape(self.mesh.n_nodes, self.n_dofs_per_node)
        return q[:, list(self.position_dofs)]


@runtime_checkable
class NodeRotations(Protocol):
    """Elements whose nodes carry rotation coordinates (the DKT's psi_x, psi_y, psi_z about nodal
    frames that :meth:`rebase` moves between steps); the others (ANCF) carry slopes.

    ``isinstance(element_or_class, NodeRotations)`` is how analyses, loads and joints ask."""

    #: the positions of the rotation coordinates among a node's coordinates
    rotation_dofs: tuple[int, int, int]

    def node_axes(self, q, axes=(2,), order=2, nodes=None) -> list:
        """Nodal axes (frame columns ``axes``) at ``q`` and their derivatives up to ``order``."""

    def drilling_strains(self, q) -> np.ndarray:
        """Drilling angle per cell node (n_cells, 3) [rad]: the rotation of the nodal frame about
        the normal relative to the cell's own rotation."""

    def rebase(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``(q', frames')``: the current rotations absorbed into new nodal frames, ``q'`` with
        zero rotation coordinates, so that rotation increments and the drilling constraint refer
        to the current triads. The element is unchanged: its frames become ``frames'`` only
        when the caller passes them to :meth:`set_state` (the analyses' systems do)."""

    def state(self):
        """The nodal frames the kernels evaluate at, (n_nodes, 3, 3)."""

    def set_state(self, state) -> None:
        """Restore the nodal frames (what ``state()`` or ``rebase`` returned)."""


@runtime_checkable
class Directors(Protocol):
    """Elements whose bending strains see a nodal director against the edges of its cells (the
    DKTs' ``ez . l``, Eq. 2): they resist a director's turn relative to its cell only up to
    ``max_director_tilt``, where the restoring moment of ``sin`` peaks; a state beyond it is on a
    spurious branch of the element, not on the plate's path."""

    #: the largest admissible angle between a director and the facet normal of a cell [rad]
    max_director_tilt: float

    def director_tilt(self, q) -> np.ndarray:
        """Angle per cell node (n_cells, 3) [rad] between the node's director and the normal of
        the cell's facet through its three nodes (NaN for a collapsed facet)."""


@runtime_checkable
class Slopes(Protocol):
    """Elements whose nodes carry the position gradients ``r_,x = (x_x, y_x, z_x)`` and
    ``r_,y = (x_y, y_y, z_y)`` as coordinates (the ANCF plates): a node's orientation is that of
    its gradients, which welds and hinges constrain linearly and slope moments load.

    ``isinstance(element_or_class, Slopes)`` is how joints and loads ask."""

    #: the positions of ``x_x, y_x, z_x, x_y, y_y, z_y`` among a node's coordinates
    slope_dofs: tuple[int, int, int, int, int, int]


@runtime_checkable
class StressStiffness(Protocol):
    """Elements that give the stress (geometric) stiffness of linear buckling."""

    def stress_stiffness(self, q: np.ndarray, du: np.ndarray) -> np.ndarray:
        """Per cell (n_cells, k, k): the geometric part of the tangent at ``q`` for the stresses of
        the strains linearized along ``du`` (the material part left out)."""


@runtime_checkable
class KirchhoffStrains(Protocol):
    """Elements whose strain energy is that of a Kirchhoff-Love section: membrane strains and
    curvatures of the mid-surface at integration points, in the plate's reference axes,
    ``W = int (eps^T D_m eps + kappa^T D_b kappa) / 2 dA`` (``flexplate.results.resultants``
    turns them into membrane forces, moments and surface stresses)."""

    def plate_strains(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(eps, kappa, weights, points)``: membrane strains ``(E_xx, E_yy, 2 E_xy)`` (n, P, 3),
        curvatures ``(k_xx, k_yy, 2 k_xy)`` (n, P, 3) [1/m], positive where the mid-surface curves
        towards its normal (``w_,xx > 0`` in a small deflection), the points' areas (n, P) [m^2]
        and their reference positions (n, P, 2) in plate coordinates [m]."""


@runtime_checkable
class SolidSection(Protocol):
    """Elements whose strain energy integrates 3-D second Piola-Kirchhoff stresses through the
    thickness (the fully parametrized ANCF plates): ``flexplate.results.resultants`` integrates
    them into membrane forces, moments and transverse shear forces."""

    def section_stresses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(S, E, z, dz, (areas, points))`` at the points of the stiffness: the stresses and
        Green strains (n, P2, nz, 6), Voigt order (xx, yy, zz, yz, xz, xy), in the plate's
        reference axes; the points' distances z (nz,) from the mid-surface and thickness
        weights dz (nz,) [m]; their in-plane areas (n, P2) [m^2] and reference positions
        (n, P2, 2)."""


@runtime_checkable
class RigidKinematics(Protocol):
    """Elements that know their rigid motions: what mechanism detection (unrestrained parts),
    the rigid modes of modal analysis, spinning frames, prescribed rigid motion, joints'
    reactions and the frame-invariance tests use. :class:`RigidMotionsFromTransform` gives
    the last three from ``rigid_transform``."""

    def rigid_transform(self, q: np.ndarray, Q: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Coordinates after the rigid motion ``x -> Q x + t`` of configuration ``q``."""

    def rigid_rates(self, q: np.ndarray, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Coordinate rates of the rigid motion ``v = v_origin + omega x (x - origin)`` at ``q``."""

    def rigid_configuration(self, Q: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The reference configuration after ``x -> Q x + t``, in the element's current state."""

    def rigid_motions(self) -> np.ndarray:
        """The six infinitesimal rigid motions at the reference, (6, n_dofs)."""


class RigidMotionsFromTransform:
    """:class:`RigidKinematics` from a ``rigid_transform`` of the element's own (a mixin placed
    before :class:`Element`): the rates by central differences, the configuration and the six
    unit motions from them. Elements override what they have in closed form."""

    # ``self: Any``: a mixin of an Element that has ``rigid_transform``, ``mesh`` and
    # ``initial_coordinates``
    def rigid_rates(self: Any, q: np.ndarray, omega, v_origin=(0.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0),
                    eps: float = 1e-7) -> np.ndarray:
        """Coordinate rates of the rigid motion ``v = v_origin + omega x (x - origin)`` at
        ``q`` (central differences of :meth:`rigid_transform`; elements override it
        with the closed form)."""
        from ..rotations import expmap

        omega = np.asarray(omega, float)
        c = np.asarray(origin, float)
        Qp, Qm = expmap((omega * eps)[None])[0], expmap((-omega * eps)[None])[0]
        vt = np.asarray(v_origin, float) * eps
        qp = self.rigid_transform(q, Qp, c - Qp @ c + vt)
        qm = self.rigid_transform(q, Qm, c - Qm @ c - vt)
        return (qp - qm) / (2 * eps)

    def rigid_configuration(self: Any, Q: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The reference configuration after the rigid motion ``x -> Q x + t``, as
        coordinates of the element's current state (prescribed rigid motion)."""
        return self.rigid_transform(self.initial_coordinates(), Q, t)

    def rigid_motions(self: Any) -> np.ndarray:
        """The six infinitesimal rigid motions (translations along, rotations about the
        plate axes through the centre) at the reference configuration, (6, n_dofs).
        Needs only the mesh (no per-cell data: a chunked model's ``layout`` will do)."""
        q0 = self.initial_coordinates()
        c = self.mesh.points.mean(axis=0)
        zero = np.zeros(3)
        return np.array([self.rigid_rates(q0, zero, e) for e in self.mesh.frame.T]
                        + [self.rigid_rates(q0, e, zero, c) for e in self.mesh.frame.T])


@runtime_checkable
class DiscreteGradient(Protocol):
    """Elements of constant mass whose internal force has a discrete gradient: the energy-momentum
    scheme (``DynamicSettings(scheme="energy-momentum")``) uses it."""

    def discrete_gradient(self, q0: np.ndarray, q1: np.ndarray, tangent: bool = False):
        """``(f, K)`` per cell: a force ``f`` (n_cells, k) with ``sum_cells f . (q1 - q0) = V(q1) -
        V(q0)`` (the strain energy V), orthogonal to the rigid motions of ``(q0 + q1) / 2``, equal to
        the internal force at ``q`` when ``q0 = q1 = q``; with ``tangent`` its derivative in ``q1``
        (n_cells, k, k) to first order in the step (half the tangent stiffness when q0 = q1), else
        None."""


@runtime_checkable
class MotionTerms(Protocol):
    """Elements of a configuration-dependent mass that evaluate every cell term of one iteration of
    a time step in one pass (``Model.motion_terms``: the residual ``M(q) a + f`` without the mass
    matrix, which is formed only where the iteration matrix is refreshed)."""

    def motion_terms(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, g=None, tangent: bool = False,
                     split: bool = True) -> dict:
        """Per cell at ``(q, v)``: ``energy`` (n,) or None, ``force``; with ``split`` ``convective``, ``mass_a``
        (``M(q) a``), ``mass_v`` (``M(q) v``), ``gravity`` (of the acceleration ``g``, or None)
        (n, k), ``gravity_potential`` (n,) or None, else ``inertia = M(q) a + h - f_g`` (n, k); with
        ``tangent`` the matrices ``tangent``, ``convective_tangent``, ``mass``, ``gravity_stiffness``
        (n, k, k). What is not asked for is None."""

    def mass_times(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``M(q) y`` per cell (n, k), without the mass matrix."""


@runtime_checkable
class Loadable(Protocol):
    """Elements that take line loads along their edges (``flexplate.loads.EdgeLoad``, the model
    files' ``edge`` loads)."""

    def edge_load(self, nodes: np.ndarray, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Global load vector of a uniform line load along a straight edge.

        Parameters
        ----------
        nodes : int array
            The edge's nodes, in order along the edge.
        force : (3,) float
            Force per unit length in plate axes [N/m].
        moment : (3,) float
            Moment per unit length about the plate axes [N m/m].
        """


@runtime_checkable
class PressureLoads(Protocol):
    """Elements that take a follower pressure on their deformed mid-surface
    (``flexplate.loads.Pressure``)."""

    def pressure_force(self, q: np.ndarray, p: float) -> tuple[np.ndarray, np.ndarray]:
        """Follower pressure ``p`` [Pa] along the deformed mid-surface normal: force per cell
        and its q-derivative."""


def require(element, capability, needed_for: str):
    """``element`` (an instance or class) when it declares ``capability`` (a protocol of this
    module); otherwise an :class:`~flexplate.errors.InputError` in one line naming both."""
    if isinstance(element, capability):
        return element
    name = getattr(element, "name", type(element).__name__)
    raise InputError(f"element {name!r} does not provide {capability.__name__} ({needed_for}); "
                     f"allowed: the elements that do: {capable(capability)}")


def capable(capability) -> list[str]:
    """The registered element names that declare ``capability``."""
    return sorted(n for n, c in ELEMENTS.items() if isinstance(c, capability) and n == c.name)


ELEMENTS: dict[str, type[Element]] = {}


def register(cls: type[Element]) -> type[Element]:
    ELEMENTS[cls.name] = cls
    for alias in getattr(cls, "aliases", ()):
        ELEMENTS[alias] = cls
    return cls


#: the entry-point group of third-party elements
ENTRY_POINTS = "flexplate.elements"
_plugins_loaded = False


def _load_plugins() -> None:
    """Register the elements of the ``flexplate.elements`` entry points (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINTS):
        try:
            cls = ep.load()
        except Exception as exc:  # a broken plugin must not hide the built-in elements
            raise InputError(f"the element plugin {ep.name!r} ({ep.value}) cannot be loaded: "
                             f"{type(exc).__name__}: {exc}") from None
        if not (isinstance(cls, type) and issubclass(cls, Element)):
            raise InputError(f"the element plugin {ep.name!r} ({ep.value}) is not an Element subclass")
        if cls.name not in ELEMENTS:
            register(cls)


def element_class(name: str) -> type[Element]:
    """Element class by its command-line name (built-in, registered, or an entry point's)."""
    from .. import elements  # noqa: F401  (the package registers the built-in elements)

    if name not in ELEMENTS:
        _load_plugins()
    try:
        return ELEMENTS[name]
    except KeyError:
        raise InputError(f"unknown element {name!r}; allowed: {', '.join(sorted(ELEMENTS))}") from None


ONE_WAY_PATTERNS = ("/", "\\")


def default_triangle(mesh: Mesh) -> str:
    """Triangle element to use on ``mesh`` when the user names none: ``"dkt-batoz"``.

    It is the one triangle that converges at O(h^2) for every boundary-condition family
    (SSSS, CCCC, CFFF, FFFF, the free plates' twisting modes included), on every pattern
    (bench/convergence_orders.py, docs/elements.md#orders). The paper's ``"dkt-spacar"``
    converges at O(h^2) only on one-way meshes and only without free edges (first order in
    the free plates' twisting modes and the cantilever's, first order or stalling on
    diamond meshes): it stays the paper reproduction's element, chosen there by name.
    """
    return "dkt-batoz"
