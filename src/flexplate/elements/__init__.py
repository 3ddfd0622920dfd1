"""The plate elements: one module per formulation, each registered by its name.

=============  ==================  =====================================================
name           module              formulation
=============  ==================  =====================================================
dkt-spacar     ``dkt/spacar.py``   discrete Kirchhoff triangle, co-rotated (the paper's)
dkt-batoz      ``dkt/batoz.py``    discrete Kirchhoff triangle with Batoz's shape functions
ancf-tp        ``ancf/thin.py``    ANCF thin plate (Kirchhoff, slopes as coordinates)
ancf-tp48      ``ancf/thin48.py``  conforming ANCF thin plate (bicubic Hermite, with the twist)
ancf-fp        ``ancf/full.py``    ANCF fully parameterized plate (with thickness slopes)
ancf-fp-nl     ``ancf/full.py``    ancf-fp with the nonlinear thickness strain
=============  ==================  =====================================================

Importing the package registers every built-in element (as scikit-fem's ``skfem.element``
imports its elements). A third-party element registers through the entry-point group
``flexplate.elements`` (``name = "package.module:Class"`` in its pyproject.toml), loaded the
first time a name is not found; or by calling :func:`register` on its class.
"""

from .ancf import full, thin, thin48  # noqa: F401  (each registers its classes)
from .base import ELEMENTS, Element, NodeRotations, StressStiffness, element_class, register
from .dkt import batoz, spacar  # noqa: F401

__all__ = ["ELEMENTS", "Element", "NodeRotations", "StressStiffness", "element_class", "register"]
