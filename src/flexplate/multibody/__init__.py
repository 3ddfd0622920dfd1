"""Rigid bodies and joints: plates in multibody systems (``system.py``: the system; ``joints.py``: the joints).

A rigid body carries natural (fully Cartesian) coordinates: the position
``x`` of its centre of mass and its three body axes ``d1, d2, d3`` (12
coordinates). Its mass matrix is then constant, like the ANCF plates',
``M = diag(m I, T1 I, T2 I, T3 I)`` with the second moments
``T_i = (J_j + J_k - J_i) / 2`` of the principal inertias ``J``; the axes stay
orthonormal through six quadratic constraints ``d_i . d_j = delta_ij``.

Joints are constraints with Lagrange multipliers, linear or quadratic in the
coordinates (so their Jacobians and Hessians are exact and cheap):

- ``Spherical(a, b)``: two points coincide; a point is a plate node
  ``PlateNode(k)``, a body point ``BodyPoint(body, s)`` (``s`` in body axes)
  or a fixed point ``Ground(p)``;
- ``Revolute(body, point, axis, other=None)``: a spherical joint plus the body
  axis ``axis`` (body frame) kept perpendicular to two directions fixed in the
  other body (or the ground): rotation about the axis only;
- ``Fixed(node, body)``: a plate node welded to a body: its position and
  both in-plane gradients (ANCF: 9 linear equations) or its triad (DKT:
  three orthogonality conditions ``e_a . u_k = 0`` between the node's axes and
  their body-fixed images, nonlinear in the rotation vector) follow the body.

Prescribed motion of a body is by elimination: ``Multibody(...,
prescribed_bodies={k})`` marks its coordinates fixed, and the integrator's
``prescribed`` callable supplies them (``Multibody.body_motion`` builds them
from a rigid motion). In the time integration (generalized-alpha) the joints between plate nodes
and such a body are eliminated too (``elimination.py``): the plate coordinates they hold follow
the body's motion, and their multipliers are recovered from the residual.
"""

from .joints import BodyPoint, ConstraintRows, Fixed, Ground, Hinge, Joint, PlateNode, Revolute, Spherical
from .prescribed import PrescribedMotion, prescribed_callable
from .system import Multibody, RigidBody

__all__ = ["BodyPoint", "ConstraintRows", "Fixed", "Ground", "Hinge", "Joint", "Multibody", "PlateNode",
           "PrescribedMotion", "Revolute", "RigidBody", "Spherical", "prescribed_callable"]
