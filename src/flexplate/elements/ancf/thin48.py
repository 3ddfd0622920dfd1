r"""Conforming ANCF thin plate with the twist slope ("ancf-tp48"), Dmitrochenko & Pogorelov
(2003), ref. [18] of DETC2007-34754: the large-deformation counterpart of the Bogner-Fox-Schmit
rectangle.

4-node parallelogram, 12 coordinates per node, 48 per element::

     4 o-----------o 3      e^(i) = [r, r_x, r_y, r_xy]^(i)
       |           |        r(xi, eta) = sum_i sum_kind N_(i,kind)(xi, eta) e_kind^(i)
       |  midplane |        N: bicubic Hermite, xi^p eta^q with p, q <= 3 (16 terms)
     1 o-----------o 2

**Shape functions.** Derived in rational arithmetic (``shape.bicubic_coefficients``) from the
16 nodal conditions on the reference square: value, r_xi, r_eta and the twist r_xi_eta at each
corner. The cell map is the affine X = X_c + J xi of ``shape.CellMaps``; the slopes map as in
ancf-tp (Eq. 33-34): ``r_xi = J00 r_x + J10 r_y``, ``r_eta = J01 r_x + J11 r_y``.

**The twist slot on parallelograms.** ``r_xi_eta = sum_ab J_a0 J_b1 r_,ab`` involves r_xx and r_yy
unless the cell's sides are the coordinate axes, so a Cartesian r_xy slot is conforming only on
rectangular meshes. The fourth slot is therefore the mixed derivative along the mesh's two side
directions ``d1``, ``d2`` (unit vectors in the plate plane, common to every cell)::

    r_uv = d1 . (grad grad r) d2 ,     r_xi_eta = s1 s2 r_uv,    J[:, 0] = s1 d1, J[:, 1] = s2 d2

(or the two columns swapped; the signed side lengths s1, s2 per cell). On a rectangular mesh
``d1 = e1``, ``d2 = e2`` and r_uv is r_xy; the coordinates keep the names ``x_xy, y_xy, z_xy``.
A parallelogram mesh whose cells do not all share two side directions (a rotated patch, a
disk) is refused with one line (``ElementMeshError``): there the twists of neighbouring cells
are different derivatives, and C1 conformity is lost. The directions are made canonical (angle
in [0, pi), ordered) so that every chunk of a mesh gives its coordinates the same meaning.

**Conformity.** On a side along d2 the trace of r is the cubic Hermite interpolant of (r, r_v) at
its two nodes, and the trace of the cross derivative r_u that of (r_u, r_uv): both cells see the
same nodal data, so r and its gradient are continuous (C1) on the mesh.

**Energy.** The Kirchhoff-Love energy of ancf-tp, Eqs. (38)-(41), with its curvature variants
(option ``curvature``: ``"eq39"`` ``n . r_,ab / |n|^3``, ``"unit-normal"`` ``/ |n|``); its kernels
(NumPy ``ANCFThinPlate._point_kernel``, compiled ``elements.compiled.ancf_thin``, the Gram form
of ``gram.py`` for the energy-momentum scheme) are generic in the field rows ``Phi`` (n, P, 5, A)
and take A = 16 here. 4 x 4 Gauss points integrate the linear stiffness exactly (integrand degree
6 per direction); the mass (35) is exact with 4 x 4 as well.

**Boundaries** (plate axes, as ancf-tp; an edge along x, by analogy along y):

- ``S``: ``y, z, y_x, z_x`` (v = w = 0 along the edge); the twist stays free: w_,xy = d/dx w_,y
  is the rate along the edge of the free rotation about it (nonzero at a simply supported
  corner: sin sin has w_,xy != 0 there).
- ``C``: everything except the stretch across the edge (y_y), and of the twist the tangential
  derivatives of what is fixed: ``x_xy`` (= d/dx u_,y) and ``z_xy`` (= d/dx w_,y, the normal
  component); ``y_xy`` = d/dx v_,y stays free with y_y.
- ``M``: the normal slope and its rate along the edge, ``z_y, z_xy``.

**Sub-problems.** ``transverse`` holds the in-plane coordinates (x, y and their slopes and
twists), as the DKT's holds x, y, rz: about the flat reference the transverse and in-plane
problems decouple exactly, so the transverse modes are those of the full problem with a third
of the coordinates (4 per node, as the Bogner-Fox-Schmit rectangle's w, w_x, w_y, w_xy).
ancf-tp keeps all 9 there (the paper's coordinate counts).
"""

from __future__ import annotations

import numpy as np

from ...errors import ElementMeshError
from ..base import register
from .shape import DERIVS, bicubic_reference, map_reference
from .thin import ANCFThinPlate

_ALL = ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "y_y", "z_y", "x_xy", "y_xy", "z_xy")
#: relative tolerance of "parallel" for the cells' sides
_PARALLEL = 1e-10


def _canonical(d: np.ndarray) -> tuple[np.ndarray, float]:
    """The unit direction ``d`` (2,) with its sign chosen so that its angle lies in [0, pi)."""
    ang = np.arctan2(d[1], d[0])
    if ang < 0 or ang >= np.pi * (1 - 1e-14):
        d, ang = -d, ang - np.pi if ang > 0 else ang + np.pi
    return d, float(ang % np.pi)


def side_directions(maps, mesh) -> tuple[np.ndarray, np.ndarray]:
    """``(d, s)``: the mesh's two side directions ``d`` (2, 2), rows d1, d2 (canonical: angles in
    [0, pi), increasing), and per cell the factor ``s`` (n,) with ``r_xi_eta = s r_uv``.

    Raises ElementMeshError when a cell's sides are not along d1 and d2."""
    J = maps.J  # (n, 2 alpha, 2 k)
    c0, c1 = J[:, :, 0], J[:, :, 1]
    d1, a1 = _canonical(c0[0] / np.linalg.norm(c0[0]))
    d2, a2 = _canonical(c1[0] / np.linalg.norm(c1[0]))
    if a2 < a1:
        d1, d2 = d2, d1
    d = np.array([d1, d2])

    def along(c, u):
        return np.abs(c[:, 0] * u[1] - c[:, 1] * u[0]) <= _PARALLEL * np.linalg.norm(c, axis=1)

    straight = along(c0, d1) & along(c1, d2)
    swapped = along(c0, d2) & along(c1, d1)
    bad = np.flatnonzero(~(straight | swapped))
    if bad.size:
        c = int(bad[0])
        raise ElementMeshError(
            f"element 'ancf-tp48' needs every cell's sides along the mesh's two side directions "
            f"({d1[0]:.6g}, {d1[1]:.6g}) and ({d2[0]:.6g}, {d2[1]:.6g}) (its twist slot r_uv is the mixed "
            f"derivative along them); cell {c} (nodes {mesh.cells[c].tolist()}) is not; use ancf-tp on this mesh")
    s = np.where(straight, (c0 @ d1) * (c1 @ d2), (c0 @ d2) * (c1 @ d1))
    return d, s


@register
class ANCFThinPlate48(ANCFThinPlate):
    """Conforming ANCF thin plate: bicubic Hermite with the twist, 48 coordinates per cell."""

    name = "ancf-tp48"
    aliases = ("ancftp48",)
    slots = 4
    field_slots = 4
    dof_names = _ALL
    spatial_vectors = ((0, 1, 2), (3, 4, 5), (6, 7, 8), (9, 10, 11))
    #: the transverse problem holds the in-plane coordinates, as the DKT's does (about the flat
    #: reference the two decouple exactly: the same transverse modes with a third of the coordinates)
    subproblems = {
        "transverse": ("x", "y", "x_x", "y_x", "x_y", "y_y", "x_xy", "y_xy"),
        "inplane": ("z", "z_x", "z_y", "z_xy"),
        "full": (),
    }
    edge_conditions = {
        "S": {"x": ("y", "z", "y_x", "z_x"), "y": ("x", "z", "x_y", "z_y")},
        "C": {"x": ("x", "y", "z", "x_x", "y_x", "z_x", "x_y", "z_y", "x_xy", "z_xy"),
              "y": ("x", "y", "z", "y_x", "z_x", "x_y", "y_y", "z_y", "y_xy", "z_xy")},
        "M": {"x": ("z_y", "z_xy"), "y": ("z_x", "z_xy")},
    }
    gauss = 4
    quadrature = "stiffness: 4 x 4 Gauss (exact for the linear stiffness); mass: 4 x 4 Gauss (exact)"

    def __init__(self, mesh, section, gauss=None, mass_rule="exact", curvature="eq39"):
        super().__init__(mesh, section, gauss, mass_rule, curvature)
        self._twist()  # a mesh without two common side directions is refused here, in one line

    def _twist(self):
        if "_side" not in self.__dict__:
            self._side = side_directions(self.maps, self.mesh)
        return self._side

    @property
    def side_directions(self) -> np.ndarray:
        """The mesh's side directions d1, d2 (2, 2) in plate coordinates: the twist slot is
        ``d1 . (grad grad r) d2`` (r_xy on a rectangular mesh)."""
        return self._twist()[0]

    def slot_map(self, cells=slice(None)) -> np.ndarray:
        """T (n, 4 slots, 4 kinds): ``N_r = N_val``, ``N_{r_x} = J00 N_xi + J01 N_eta``,
        ``N_{r_y} = J10 N_xi + J11 N_eta``, ``N_{r_uv} = s1 s2 N_xi_eta``."""
        J = self.maps.J[cells]
        T = np.zeros(J.shape[:1] + (4, 4))
        T[:, 0, 0] = 1.0
        T[:, 1, 1:3] = J[:, 0, :]
        T[:, 2, 1:3] = J[:, 1, :]
        T[:, 3, 3] = self._twist()[1][cells]
        return T

    def shape(self, pts, cells=slice(None), second=True):
        """The bicubic Hermite functions of the 16 nodal vectors (slots r, r_x, r_y, r_uv)."""
        R = bicubic_reference(pts, DERIVS if second else DERIVS[:3])
        return map_reference(R, self.slot_map(cells), self.maps.Jinv[cells], second)

    def initial_coordinates(self):
        fr = self.mesh.frame
        q = np.zeros((self.mesh.n_nodes, 4, 3))
        q[:, 0] = self.mesh.points
        q[:, 1], q[:, 2] = fr[:, 0], fr[:, 1]
        return q.ravel()
